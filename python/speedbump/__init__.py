"""speedbump: where to put a speed bump in front of a truck scale.

The engine is the Rust crate of the same name; this package is its Python face. Three entry
points cover what a notebook needs:

- :func:`run_study` runs a study file exactly as ``speedbump study`` does and returns a
  :class:`StudyRun`: its summary as a ``polars.DataFrame`` (the columns and values of
  ``summary.csv``), its time series, and ``write()`` for the command line's results folder.
- :func:`simulate` runs one crossing without a study file and returns a :class:`Case`: the
  case's summary row as a dict and its time series as numpy arrays.
- :func:`modes` gives a vehicle's natural frequencies, damping ratios, mode shapes and static
  axle loads.

Every input is read by the engine's own readers, so a bad one raises :class:`InputError` (a
``ValueError``) with the command line's ``file:line: key`` message and its valid range. Studies,
single crossings and modes run with the interpreter lock released, so other Python threads keep
running. Ctrl-C stops a study with ``KeyboardInterrupt``: between cases, and in an optimisation
or a screening between candidate evaluations.

The physics, definitions and column names are in the repository's ``docs/physics.md`` and
``studies/README.md``.
"""

from __future__ import annotations

import io
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Optional, SupportsIndex, Union

import numpy as np
import polars as pl

from . import _native
from ._native import MAX_THREADS, InputError, __version__

__all__ = [
    "Case",
    "InputError",
    "MAX_THREADS",
    "Modes",
    "StudyRun",
    "__version__",
    "modes",
    "run_study",
    "simulate",
]

PathLike = Union[str, "os.PathLike[str]"]
Progress = Union[bool, Callable[[int, int], Any]]


class StudyRun:
    """A study that has run, held in memory until :meth:`write` writes its results folder.

    ``len(run)`` is the number of cases; :attr:`flagged` counts those whose outcome is not
    ``ok``. Nothing is on disk until :meth:`write` is called.
    """

    def __init__(self, native: _native.StudyRun) -> None:
        self._native = native
        self._summary: Optional[pl.DataFrame] = None
        self._series: Optional[pl.DataFrame] = None
        self._tables: Optional[Dict[str, pl.DataFrame]] = None

    @property
    def name(self) -> str:
        """The study's name: its results folder is ``results/<name>``."""
        return self._native.name

    @property
    def file(self) -> Path:
        """The study file, as given."""
        return Path(self._native.file)

    @property
    def flagged(self) -> int:
        """Cases whose outcome is not ``ok`` (jumps, lift_off, not_settled, invalid)."""
        return self._native.flagged

    @property
    def summary(self) -> pl.DataFrame:
        """One row per case: the columns and values of ``summary.csv`` (``studies/README.md``
        lists them). ``run.summary.to_pandas()`` gives a pandas frame (needs pandas and
        pyarrow)."""
        if self._summary is None:
            self._summary = pl.read_parquet(io.BytesIO(self._native.summary_parquet()))
        return self._summary

    @property
    def series(self) -> Optional[pl.DataFrame]:
        """The time series of the cases the study keeps (``[output] series_cases``), in long
        format: ``case``, ``t_s``, ``signal``, ``value`` (SI units), as ``series.parquet``; None
        when the study keeps none."""
        if self._series is None:
            data = self._native.series_parquet()
            if data is None:
                return None
            self._series = pl.read_parquet(io.BytesIO(data))
        return self._series

    @property
    def tables(self) -> Dict[str, pl.DataFrame]:
        """The decision tables beside the summary, by name: ``optimize_history`` and
        ``optimum`` (the optimum's summary rows) for a study with ``[optimize]``,
        ``sensitivity`` and ``morris`` for one with ``[sensitivity]``, ``traffic`` (each
        vehicle's and the mix's distances) for one with traffic shares, and for a drawn study
        ``quantiles`` (P50 to P99 of each output), ``design`` (``d_p`` per class with the
        interval from each distance's own bounds, ``lo_m`` and ``hi_m``, and the one that holds
        at every distance at once, ``band_lo_m`` and ``band_hi_m``) and, with ``sobol = true``,
        ``sobol`` (first-order and total indices); empty for a plain sweep. The results folder
        holds each as ``<name>.csv``; ``studies/README.md`` gives their columns."""
        if self._tables is None:
            self._tables = {
                name: pl.read_parquet(io.BytesIO(data))
                for name, data in self._native.tables_parquet()
            }
        return self._tables

    def write(self, dir: Optional[PathLike] = None) -> Path:
        """Writes the results folder as ``speedbump study`` does (summary, report, charts,
        series, decision files) and returns it.

        ``dir`` defaults to ``results/<name>`` below the working directory. The folder is
        replaced whole: a failed write leaves the previous complete folder or none.

        Raises:
            InputError: ``dir`` is a file, or a folder holding files that are not a results
                folder's (the write would delete them), as the command line refuses it.
            OSError: the folder cannot be written.
        """
        return Path(self._native.write(None if dir is None else os.fspath(dir)))

    def __len__(self) -> int:
        return len(self._native)

    def __repr__(self) -> str:
        return repr(self._native)


def run_study(
    path: PathLike,
    threads: Optional[SupportsIndex] = None,
    progress: Progress = False,
    *,
    force: bool = False,
) -> StudyRun:
    """Runs the study file ``path`` exactly as ``speedbump study`` does.

    Args:
        path: the study file (TOML), e.g. ``"studies/paper.toml"``, from the working
            directory. Paths inside it (vehicle and polyline files) are taken from the study
            file's folder, as on the command line.
        threads: worker threads, a whole number (numpy integers too) from 0 to
            ``MAX_THREADS`` (1024); None or 0 uses every core. The results do not depend on it.
        progress: True prints ``done/total cases`` to stderr while the study runs; a callable
            is called as ``progress(done, total)`` about 20 times a second.
        force: run a study that expands to more cases than the limit (1 000 000), as the
            command line's ``--force`` does.

    Returns:
        The run, with ``.summary``, ``.series``, ``.tables`` and ``.write()``.

    Raises:
        InputError: the study (or a file it names) cannot be read or is out of range, it
            expands to more cases than the limit without ``force=True``, or ``threads`` is out
            of range.
        KeyboardInterrupt: Ctrl-C; the cases already running finish, an optimisation or a
            screening stops at its next candidate evaluation, and nothing is written.
    """
    native = _native.run_study(os.fspath(path), threads, _progress(progress), force=force)
    return StudyRun(native)


@dataclass(frozen=True)
class Case:
    """One crossing: its summary row and its time series.

    Attributes:
        summary: the case's row of the summary table, column name to value (``None`` for an
            empty cell), as ``run_study(...).summary`` would hold it.
        t: sample times, s.
        signals: signal name to samples, SI units: ``road_axle{i}`` (the road input under
            axle i, m), ``body`` (m/s²), ``pitch`` (rad/s²), for a vehicle of several bodies
            (a tractor and semitrailer) ``body{k}`` and ``pitch{k}`` of each further body k
            (``body2``, ``pitch2``), ``axle{i}`` (m/s²), ``tyre_force_axle{i}`` (dynamic tyre
            force, N), ``deflection{s}`` (m), and with ``settings={"comfort": True}`` ``seat``
            and ``seat_weighted`` (m/s²). The arrays are the engine's own samples, not copies.
    """

    summary: Dict[str, Any]
    t: np.ndarray
    signals: Dict[str, np.ndarray] = field(repr=False)

    def __getitem__(self, name: str) -> np.ndarray:
        """The samples of signal ``name``; ``case["t"]`` is the time."""
        if name == "t":
            return self.t
        return self.signals[name]

    def frame(self) -> pl.DataFrame:
        """The time series as one wide frame: ``t_s`` then a column per signal."""
        return pl.DataFrame({"t_s": self.t, **self.signals})


def simulate(
    vehicle: PathLike,
    *,
    speed_kmh: float,
    bump: Mapping[str, Any],
    payload_kg: float = 0.0,
    contact: Optional[str] = None,
    tyre: Optional[str] = None,
    tyre_damping: Optional[float] = None,
    settings: Optional[Mapping[str, Any]] = None,
    scale: Optional[Mapping[str, Any]] = None,
) -> Case:
    """Runs one crossing without a study file.

    The arguments are the keys of a study of one case (``studies/README.md``), read by the
    engine's study reader, so defaults, checks and messages are the command line's.

    Args:
        vehicle: a vehicle file, e.g. ``"studies/vehicles/sx3255dr434c.toml"``, from the
            working directory.
        speed_kmh: crossing speed, km/h.
        bump: the bump's keys, e.g. ``{"kind": "arc", "height": 0.05, "width": 0.38}``; kinds
            ``arc`` and ``cosine`` (``height``, ``width``), ``trapezoid`` (``height``,
            ``width`` and ``ramp``, each ramp's length) and ``polyline`` (``file``, a CSV of
            ``s_m,h_m`` from the working directory, or ``points``, a sequence of
            ``(s_m, h_m)`` pairs); lengths in m.
        payload_kg: payload, kg.
        contact: ``"point"``, ``"rolling"`` (a rigid wheel of each axle's tyre radius) or
            ``"envelope"`` (each axle's flexible tyre; the default).
        tyre: ``"linear"`` or ``"unilateral"`` (default: unilateral).
        tyre_damping: one tyre damping for every axle, N·s/m (default: the vehicle file's).
        settings: ``[settings]`` keys, e.g. ``{"dt": 0.0005, "decay": "crossing",
            "comfort": True}``.
        scale: ``[scale]`` keys, for the weighing columns.

    Returns:
        The case's summary row and its time series.

    Raises:
        InputError: an argument or the vehicle file is out of range; the message names the
            argument (``bump.height``, ``speed_kmh``) and the valid range. Lists and dicts may
            nest at most 64 levels in an argument, and none may hold itself.
    """
    if not isinstance(bump, Mapping):
        raise _input_error(
            "simulate()", "bump", f"expected a dict of the bump's keys, got {type(bump).__name__}"
        )
    row, t, signals = _native.simulate(
        os.fspath(vehicle),
        speed_kmh=speed_kmh,
        bump=dict(bump),
        payload_kg=payload_kg,
        contact=contact,
        tyre=tyre,
        tyre_damping=tyre_damping,
        settings=None if settings is None else dict(settings),
        scale=None if scale is None else dict(scale),
    )
    return Case(
        summary=row,
        t=_array(t),
        signals={name: _array(samples) for name, samples in signals},
    )


@dataclass(frozen=True)
class Modes:
    """A vehicle's modes and static axle loads at one payload.

    Attributes:
        vehicle: the vehicle's name.
        payload_kg: the payload, kg.
        total_mass_kg: sprung and unsprung mass with the payload, kg.
        axles: axle names, front first.
        static_load_n: static tyre force of each axle, N.
        static_load_kg: the same as a mass, kg.
        dofs: the degrees of freedom, in the order of a mode shape's entries.
        frequency_hz: undamped natural frequency of each mode, Hz, ascending.
        damping_ratio: damping ratio of each mode (0 for an undamped mode).
        damped_frequency_hz: damped natural frequency of each mode, Hz.
        shapes: mode shapes, one row per mode (``shapes[i][j]`` is dof j in mode i).
        dominant: the degree of freedom each mode moves most.
        energy_in: the body or axle that holds most of each mode's kinetic energy.
        energy_share: that part's share of the mode's kinetic energy, 0 to 1.
    """

    vehicle: str
    payload_kg: float
    total_mass_kg: float
    axles: List[str]
    static_load_n: np.ndarray
    static_load_kg: np.ndarray
    dofs: List[str]
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    damped_frequency_hz: np.ndarray
    shapes: np.ndarray
    dominant: List[str]
    energy_in: List[str]
    energy_share: np.ndarray

    def frame(self) -> pl.DataFrame:
        """One row per mode: frequency, damping ratio, damped frequency, dominant dof, and the
        part holding most of its kinetic energy with its share."""
        return pl.DataFrame(
            {
                "frequency_hz": self.frequency_hz,
                "damping_ratio": self.damping_ratio,
                "damped_frequency_hz": self.damped_frequency_hz,
                "dominant": self.dominant,
                "energy_in": self.energy_in,
                "energy_share": self.energy_share,
            }
        )


def modes(vehicle: PathLike, payload_kg: float = 0.0) -> Modes:
    """The natural frequencies, damping ratios, mode shapes and static axle loads of the
    vehicle file ``vehicle`` carrying ``payload_kg``, as ``speedbump modes`` prints them.

    ``payload_kg`` is taken as :func:`simulate` takes it: a number (numpy scalars too), not a
    bool or a string.

    Raises:
        InputError: the vehicle file cannot be read, or ``payload_kg`` is not a number >= 0.
    """
    d = _native.modes(os.fspath(vehicle), payload_kg)
    return Modes(
        vehicle=d["vehicle"],
        payload_kg=d["payload_kg"],
        total_mass_kg=d["total_mass_kg"],
        axles=list(d["axles"]),
        static_load_n=np.asarray(d["static_load_n"], dtype=np.float64),
        static_load_kg=np.asarray(d["static_load_kg"], dtype=np.float64),
        dofs=list(d["dofs"]),
        frequency_hz=np.asarray(d["frequency_hz"], dtype=np.float64),
        damping_ratio=np.asarray(d["damping_ratio"], dtype=np.float64),
        damped_frequency_hz=np.asarray(d["damped_frequency_hz"], dtype=np.float64),
        shapes=np.asarray(d["shapes"], dtype=np.float64),
        dominant=list(d["dominant"]),
        energy_in=list(d["energy_in"]),
        energy_share=np.asarray(d["energy_share"], dtype=np.float64),
    )


def _array(samples: Any) -> np.ndarray:
    """A float64 array over the engine's samples, without a copy: the array keeps ``samples``
    (the owner of the engine's memory) alive as its base."""
    return np.asarray(samples)


def _progress(progress: Progress) -> Optional[Callable[[int, int], Any]]:
    if progress is False or progress is None:
        return None
    if progress is True:
        return _StderrProgress()
    if callable(progress):
        return progress
    raise _input_error(
        "run_study()",
        "progress",
        f"expected True, False or a callable(done, total), got {progress!r}",
    )


def _input_error(call: str, key: str, why: str) -> InputError:
    """An :class:`InputError` for an argument, in the engine's ``file: key `k`: why`` form."""
    e = InputError(f"{call}: key `{key}`: {why}")
    e.file, e.line, e.key = call, None, key
    return e


class _StderrProgress:
    """``done/total cases`` on one line of stderr, rewritten as it changes."""

    def __init__(self) -> None:
        self._last = -1

    def __call__(self, done: int, total: int) -> None:
        if done == self._last:
            return
        self._last = done
        end = "\n" if done >= total else ""
        sys.stderr.write(f"\rspeedbump: {done}/{total} cases{end}")
        sys.stderr.flush()
