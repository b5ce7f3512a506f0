"""What the Python path costs over the command line, measured on this machine.

1. The 2 420-case grid (studies/grid.toml), run and written: `speedbump study` as a process
   against `run_study(...).write(...)` in this interpreter (the import of the package, paid once
   per interpreter, is timed apart). The two alternate, in turns of both orders, and the ratio is
   taken pair by pair.
2. 1 000 calls of `simulate` (laden, type B, 7.0 km/h, the default model) against the same
   1 000 crossings as one study run by the command line on one thread.

Run from the repository's root after `pip install ./python` and `cargo build --release`:

    python python/bench/overhead.py [--pairs 7] [--calls 1000]

The binary is `SPEEDBUMP_BIN`, else `target/release/speedbump` (or under `CARGO_TARGET_DIR`).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

VEHICLE = "studies/vehicles/sx3255dr434c.toml"
TYPE_B = {"name": "type-B", "kind": "arc", "height": 0.05, "width": 0.38}


def binary() -> str:
    if os.environ.get("SPEEDBUMP_BIN"):
        return os.environ["SPEEDBUMP_BIN"]
    target = Path(os.environ.get("CARGO_TARGET_DIR", "target"))
    return str(target / "release" / "speedbump")


def timed(f) -> float:
    start = time.perf_counter()
    f()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=7)
    parser.add_argument("--calls", type=int, default=1000)
    args = parser.parse_args()
    cli = binary()

    t_import = timed(lambda: __import__("speedbump"))
    import speedbump

    print(f"import speedbump (numpy, polars and the engine): {t_import * 1e3:.0f} ms, once")

    work = Path(tempfile.mkdtemp(prefix="speedbump-overhead-"))
    try:
        grid(cli, work, args.pairs, speedbump)
        calls(cli, work, args.calls, speedbump)
    finally:
        shutil.rmtree(work)


def grid(cli: str, work: Path, pairs: int, speedbump) -> None:
    def by_cli() -> None:
        subprocess.run(
            [cli, "study", "studies/grid.toml", "--quiet", "--out", str(work / "cli")],
            check=True,
            stdout=subprocess.DEVNULL,
        )

    def by_python() -> None:
        speedbump.run_study("studies/grid.toml").write(work / "py")

    by_cli(), by_python()  # warm-up: file cache, thread pools
    c, p = [], []
    for i in range(pairs):
        # The order alternates (A B, B A, ...) so that neither always runs just after the other.
        if i % 2 == 0:
            c.append(timed(by_cli))
            p.append(timed(by_python))
        else:
            p.append(timed(by_python))
            c.append(timed(by_cli))
    ratios = [b / a for a, b in zip(c, p)]
    print(
        f"grid, 2 420 cases run and written, {pairs} pairs: command line {median_ms(c)}, "
        f"run_study().write() {median_ms(p)}; Python/CLI median {statistics.median(ratios):.3f} "
        f"(min {min(ratios):.3f}, max {max(ratios):.3f})"
    )


def calls(cli: str, work: Path, n: int, speedbump) -> None:
    def simulate_n() -> None:
        for _ in range(n):
            speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=TYPE_B, payload_kg=12500.0)

    # The same crossing n times as a study: n speeds a hair apart, so each is a case of its own.
    speeds = ", ".join(f"{7.0 - 1e-9 * i:.10f}" for i in range(n))
    study = work / "same_case.toml"
    study.write_text(
        f'name = "same_case"\nvehicles = ["{Path(VEHICLE).resolve()}"]\n'
        f"speeds_kmh = [{speeds}]\n"
        '[[load]]\nname = "laden"\npayload = 12500.0\n'
        '[[bump]]\nname = "type-B"\nkind = "arc"\nheight = 0.05\nwidth = 0.38\n'
    )

    def by_cli() -> None:
        subprocess.run(
            [cli, "study", str(study), "--quiet", "--threads", "1", "--out", str(work / "n")],
            check=True,
            stdout=subprocess.DEVNULL,
        )

    speedbump.simulate(VEHICLE, speed_kmh=7.0, bump=TYPE_B, payload_kg=12500.0)
    t_py = [timed(simulate_n) for _ in range(3)]
    t_cli = [timed(by_cli) for _ in range(3)]
    per_call = statistics.median(t_py) / n
    per_case = statistics.median(t_cli) / n
    print(
        f"{n} simulate() calls: {median_ms(t_py)} ({per_call * 1e6:.0f} µs a call, its series "
        f"as numpy arrays); the same {n} crossings as one study on one thread, written: "
        f"{median_ms(t_cli)} ({per_case * 1e6:.0f} µs a case)"
    )


def median_ms(xs: list[float]) -> str:
    return f"{statistics.median(xs) * 1e3:.0f} ms"


if __name__ == "__main__":
    sys.exit(main())
