"""Type hints of the extension module `speedbump._native`; `speedbump/__init__.py` is the public
face and documents each function."""

from typing import Any, Callable, Dict, List, Optional, Tuple

__version__: str

class InputError(ValueError):
    """An input the engine cannot use. `str(e)` is the command line's message,
    `file:line: key `k`: why`, with the valid range."""

    file: Optional[str]
    line: Optional[int]
    key: Optional[str]

class StudyRun:
    @property
    def name(self) -> str: ...
    @property
    def file(self) -> str: ...
    @property
    def flagged(self) -> int: ...
    def summary_parquet(self) -> bytes: ...
    def series_parquet(self) -> Optional[bytes]: ...
    def tables_parquet(self) -> List[Tuple[str, bytes]]: ...
    def write(self, dir: Optional[str] = None) -> str: ...
    def __len__(self) -> int: ...

def run_study(
    path: str, threads: int = 0, progress: Optional[Callable[[int, int], Any]] = None
) -> StudyRun: ...
def simulate(
    vehicle: str,
    *,
    speed_kmh: Any,
    bump: Dict[str, Any],
    payload_kg: Any = None,
    contact: Any = None,
    tyre: Any = None,
    tyre_damping: Any = None,
    settings: Optional[Dict[str, Any]] = None,
    scale: Optional[Dict[str, Any]] = None,
) -> Tuple[Dict[str, Any], bytearray, List[Tuple[str, bytearray]]]: ...
def modes(vehicle: str, payload_kg: float = 0.0) -> Dict[str, Any]: ...
