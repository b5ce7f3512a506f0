"""Type hints of the extension module `speedbump._native`; `speedbump/__init__.py` is the public
face and documents each function."""

import os
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, SupportsIndex, Tuple, Union, final

__all__ = [
    "InputError",
    "MAX_THREADS",
    "Samples",
    "StudyRun",
    "__version__",
    "modes",
    "run_study",
    "simulate",
]

_Path = Union[str, "os.PathLike[str]"]

__version__: str
MAX_THREADS: int

class InputError(ValueError):
    """An input the engine cannot use. `str(e)` is the command line's message,
    `file:line: key `k`: why`, with the valid range."""

    file: Optional[str]
    line: Optional[int]
    key: Optional[str]

@final
class StudyRun:
    @property
    def name(self) -> str: ...
    @property
    def file(self) -> Path: ...
    @property
    def flagged(self) -> int: ...
    def summary_parquet(self) -> bytes: ...
    def series_parquet(self) -> Optional[bytes]: ...
    def tables_parquet(self) -> List[Tuple[str, bytes]]: ...
    def write(self, dir: Optional[_Path] = None) -> Path: ...
    def __len__(self) -> int: ...

@final
class Samples:
    """A case's samples, for `numpy.asarray` to view without a copy."""

    @property
    def __array_interface__(self) -> Dict[str, Any]: ...
    def __len__(self) -> int: ...

def run_study(
    path: _Path,
    threads: Optional[SupportsIndex] = None,
    progress: Optional[Callable[[int, int], Any]] = None,
    *,
    force: bool = False,
) -> StudyRun: ...
def simulate(
    vehicle: _Path,
    *,
    speed_kmh: Any,
    bump: Dict[str, Any],
    payload_kg: Any = None,
    contact: Any = None,
    tyre: Any = None,
    tyre_damping: Any = None,
    settings: Optional[Dict[str, Any]] = None,
    scale: Optional[Dict[str, Any]] = None,
) -> Tuple[Dict[str, Any], Samples, List[Tuple[str, Samples]]]: ...
def modes(vehicle: _Path, payload_kg: Any = None) -> Dict[str, Any]: ...
