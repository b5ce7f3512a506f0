"""Shared fixtures: the repository's root as the working directory (the tests name the studies,
vehicle files and committed results from it; a study names its own files relative to the study
file, as on the command line), and the command line's binary for comparisons."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def at_root(monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(ROOT)
    return ROOT


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `speedbump` binary: `SPEEDBUMP_BIN`, else the release build in the cargo target
    folder. Missing, the tests that compare with it are skipped, except in CI, where they fail."""
    candidates = []
    if os.environ.get("SPEEDBUMP_BIN"):
        candidates.append(Path(os.environ["SPEEDBUMP_BIN"]))
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    candidates.append(target / "release" / "speedbump")
    on_path = shutil.which("speedbump")
    if on_path:
        candidates.append(Path(on_path))
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    message = "the speedbump binary is not built (cargo build --release, or set SPEEDBUMP_BIN)"
    if os.environ.get("CI"):
        pytest.fail(message)
    pytest.skip(message)
