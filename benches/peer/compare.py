#!/usr/bin/env python3
"""Peer comparison: speedbump against scipy.signal.lsim (first-order hold) and python-control's
forced_response, on exactly the same input samples and time step.

    python3 benches/peer/compare.py [--study studies/paper.toml] [--case 11] [--repeats 5]
                                    [--seconds 15]
    python3 benches/peer/compare.py --grid [--sample 24] [--repeats 3] [--quick]
    python3 benches/peer/compare.py --realistic [--study FILE] [--sample 24] [--switching 2] [--quick]

It installs its own dependencies (numpy, scipy, control) into benches/peer/.venv on first use,
builds and runs `speedbump export`, checks that both peers' outputs agree with the engine's to
1e-6 of the peak, and prints each tool's time per case and the ratio. It exits non-zero when
they disagree.

One case (the default): the engine's time is the export's own median over the case; the peers
run first on the engine's own record (the horizon its bound proves), then on a fixed record of
--seconds, as a script without that bound would run them.

--grid: the engine's time per case is the whole command `speedbump study
benches/peer/grid_paper.toml` (the 2 420-case grid of studies/grid.toml under the paper's model,
every core, tables, charts and report written) over its cases, the median of --repeats runs;
the peers' is their mean over --sample cases spread evenly over the grid, each on its own
exported samples (the median of --repeats runs of each). --quick (for CI): 3 cases, 1 run.

--realistic [--study FILE]: the same against solve_ivp with an event per tyre, on
studies/grid.toml under the defaults (envelope contact, unilateral damped tyres) unless another
study is given, over --sample cases spread evenly and the --switching cases whose tyres switch
most. --quick (for CI): 2 cases and 1 switching, 1 run.
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time
import venv

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
VENV = HERE / ".venv"
TOLERANCE = 1e-6


def ensure_dependencies():
    try:
        import numpy  # noqa: F401
        import scipy  # noqa: F401
        import control  # noqa: F401
        return
    except ImportError:
        pass
    if os.environ.get("SPEEDBUMP_PEER_VENV") == "1":
        sys.exit("numpy, scipy and control do not import even after installing them")
    python = VENV / "bin" / "python"
    if not python.exists():
        venv.create(VENV, with_pip=True)
    subprocess.check_call([str(python), "-m", "pip", "install", "--quiet", "numpy", "scipy", "control"])
    env = dict(os.environ, SPEEDBUMP_PEER_VENV="1")
    os.execve(str(python), [str(python), __file__, *sys.argv[1:]], env)


def export(study, case, out):
    cmd = ["cargo", "run", "--quiet", "--release", "--", "export", study, "--case", str(case), "--out", str(out)]
    subprocess.check_call(cmd, cwd=ROOT)
    return json.loads(out.read_text())


def timed(fn, repeats):
    times = []
    result = None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times), result


def binary():
    """The release binary, built first: timing `cargo run` would time cargo as well."""
    subprocess.check_call(["cargo", "build", "--quiet", "--release"], cwd=ROOT)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return (target if target.is_absolute() else ROOT / target) / "release" / "speedbump"


def peer_runs(np, scipy, control):
    """Each peer as (name, version, run(abcd, u, tt)): the outputs of the system `abcd` (A, B,
    C, D as arrays) under the input samples `u` at times `tt` (from 0), from rest."""

    def run_scipy(abcd, u, tt):
        system = scipy.signal.StateSpace(*abcd)
        _, y, _ = scipy.signal.lsim(system, u, tt, X0=np.zeros(abcd[0].shape[0]), interp=True)
        return y

    def run_control(abcd, u, tt):
        system = control.ss(*abcd)
        response = control.forced_response(system, T=tt, U=u.T, X0=np.zeros(abcd[0].shape[0]))
        return np.asarray(response.outputs).T

    return (
        ("scipy.signal.lsim (interp=True)", scipy.__version__, run_scipy),
        ("control.forced_response", control.__version__, run_control),
    )


def grid(args, np, scipy, control):
    """The whole command on the paper-model grid against the peers on a sample of its cases."""
    exe = binary()
    study = "benches/peer/grid_paper.toml"
    work = ROOT / "target" / "peer"
    work.mkdir(parents=True, exist_ok=True)
    walls = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        subprocess.check_call([str(exe), "study", study, "--out", str(work / "grid"), "--quiet"],
                              cwd=ROOT, stdout=subprocess.DEVNULL)
        walls.append(time.perf_counter() - start)
    with open(work / "grid" / "summary.csv") as f:
        n = sum(1 for _ in f) - 1
    engine_ms = statistics.median(walls) * 1e3 / n
    k = max(2, min(args.sample, n))
    cases = sorted({round(i * (n - 1) / (k - 1)) for i in range(k)})
    per_peer = {}
    worst = 0.0
    samples = 0
    for case in cases:
        out = work / f"grid_case{case}.json"
        subprocess.check_call([str(exe), "export", study, "--case", str(case), "--out", str(out),
                               "--repeats", "1"], cwd=ROOT, stdout=subprocess.DEVNULL)
        e = json.loads(out.read_text())
        t, u, y_engine = (np.array(e[k]) for k in ("t", "u", "y"))
        abcd = tuple(np.array(e[k]) for k in ("a", "b", "c", "d"))
        samples += len(t)
        peak = np.max(np.abs(y_engine), axis=0)
        for name, version, fn in peer_runs(np, scipy, control):
            ms, y = timed(lambda: fn(abcd, u, t - t[0]), args.repeats)
            worst = max(worst, float(np.max(np.abs(y - y_engine) / peak)))
            per_peer.setdefault(f"{name} {version}", []).append(ms)
    print(f"{study}: {n} cases; the engine's whole command, every core: median of {args.repeats} "
          f"runs {statistics.median(walls):.3f} s (runs {min(walls):.3f} to {max(walls):.3f} s)")
    print(f"the peers on {len(cases)} of its cases spread evenly ({samples / len(cases):.0f} samples "
          f"a case on average), each the median of {args.repeats} runs")
    print(f"{'tool':<44} {'ms/case':>10} {'range over the sample':>24} {'engine faster by':>17}")
    print(f"{'speedbump (whole command / cases)':<44} {engine_ms:>10.3f}")
    for name, times in per_peer.items():
        mean = statistics.fmean(times)
        print(f"{name:<44} {mean:>10.3f} {min(times):>11.2f} to {max(times):>9.2f} "
              f"{mean / engine_ms:>16.1f}x")
    fastest = min(statistics.fmean(v) for v in per_peer.values())
    print(f"against the faster peer, the same samples: {fastest / engine_ms:.1f}x")
    if worst > TOLERANCE:
        sys.exit(f"the peers disagree with the engine by {worst:.2e} of the peak (> {TOLERANCE})")
    print(f"outputs agree to {worst:.2e} of the peak (tolerance {TOLERANCE})")


def unilateral_peer(np, solve_ivp, e, rtol=1e-10, atol=1e-10):
    """The engine's outputs under unilateral tyres as a scipy user would compute them: from
    rest, `solve_ivp` (DOP853) over each sample interval, where the engine's first-order hold
    makes the input linear, with an event for each tyre's contact (it leaves the road when the
    force it carries falls to zero, and lands when both its compression and the force it would
    carry are positive again, docs/physics.md section 10.2), restarted at every switch with the
    tyre's force taken out. Returns the outputs at the samples and the number of switches."""
    a, b, c, d = (np.array(e[k]) for k in ("a", "b", "c", "d"))
    t, u = np.array(e["t_model"]), np.array(e["u_model"])
    w_static, push = np.array(e["static_load"]), np.array(e["push"])
    cx, cw = np.array(e["contact_x"]), np.array(e["contact_w"])
    n = len(w_static)
    # The outputs' change per newton of tyre i's force: the road height enters only through it.
    kt = cw[:, 0, :n].diagonal()
    y_push = d[:, :n].T / kt[:, None]
    on = np.ones(n, bool)

    def force(i, f, x, w):
        return w_static[i] + cx[i, f] @ x + cw[i, f] @ w

    def outputs(x, w):
        y = c @ x + d @ w
        for i in np.flatnonzero(~on):
            y -= y_push[i] * force(i, 1, x, w)
        return y

    x = np.zeros(a.shape[0])
    y = np.empty((len(t), c.shape[0]))
    y[0] = outputs(x, u[0])
    switches = 0
    for k in range(len(t) - 1):
        ta, tb, w0 = t[k], t[k + 1], u[k]
        slope = (u[k + 1] - w0) / (tb - ta)
        start = ta
        while True:
            off = np.flatnonzero(~on)

            def rhs(tt, x, off=off):
                w = w0 + (tt - ta) * slope
                dx = a @ x + b @ w
                for i in off:
                    dx -= push[i] * force(i, 1, x, w)
                return dx

            def event(i, leaves):
                if leaves:
                    def g(tt, x):
                        return force(i, 1, x, w0 + (tt - ta) * slope)
                else:
                    def g(tt, x):
                        w = w0 + (tt - ta) * slope
                        return min(force(i, 0, x, w), force(i, 1, x, w))
                g.terminal, g.direction = True, -1 if leaves else 1
                return g

            sol = solve_ivp(rhs, (start, tb), x, method="DOP853", rtol=rtol, atol=atol,
                            events=[event(i, on[i]) for i in range(n)], first_step=tb - start)
            x = sol.y[:, -1]
            if sol.status != 1:
                break
            j = next(j for j, te in enumerate(sol.t_events) if len(te))
            start, x = sol.t_events[j][0], sol.y_events[j][0]
            on[j] = not on[j]
            switches += 1
        y[k + 1] = outputs(x, u[k + 1])
    return y, switches


def realistic(args, np):
    """The whole command on a study under the unilateral law (by default the grid under the
    defaults: envelope contact, unilateral damped tyres) against solve_ivp with events on a
    sample of its cases."""
    from scipy.integrate import solve_ivp
    import scipy

    exe = binary()
    study = args.study or "studies/grid.toml"
    work = ROOT / "target" / "peer"
    work.mkdir(parents=True, exist_ok=True)
    results = work / ("realistic_" + pathlib.Path(study).stem)
    walls = []
    for _ in range(args.repeats):
        begin = time.perf_counter()
        subprocess.check_call([str(exe), "study", study, "--out", str(results), "--quiet"],
                              cwd=ROOT, stdout=subprocess.DEVNULL)
        walls.append(time.perf_counter() - begin)
    with open(results / "summary.csv") as f:
        import csv
        rows = list(csv.DictReader(f))
    n = len(rows)
    engine_ms = statistics.median(walls) * 1e3 / n
    k = max(2, min(args.sample, n))
    spread = sorted({round(i * (n - 1) / (k - 1)) for i in range(k)})
    # The cases whose tyres switch most, so that the events are checked too.
    switching = [int(r["case"]) for r in sorted(rows, key=lambda r: -int(r["switches"] or 0))
                 if int(r["switches"] or 0) > 0][: args.switching]
    print(f"{study}: {n} cases; the engine's whole command, every core: median of "
          f"{args.repeats} runs {statistics.median(walls):.3f} s, {engine_ms:.3f} ms a case")
    print(f"the peer: scipy {scipy.__version__} solve_ivp (DOP853, rtol = atol = 1e-10) over each "
          f"sample interval, an event per tyre, restarted at every switch")
    print(f"{'case':>6} {'samples':>8} {'switches':>8} {'engine ms':>10} {'peer ms':>10} {'ratio':>9} "
          f"{'max |Δy|/peak':>14}")
    worst, peer_spread, engine_spread = 0.0, [], []
    for case in spread + [c for c in switching if c not in spread]:
        out = work / f"realistic_case{case}.json"
        subprocess.check_call([str(exe), "export", study, "--case", str(case), "--out", str(out),
                               "--repeats", "5"], cwd=ROOT, stdout=subprocess.DEVNULL)
        e = json.loads(out.read_text())
        begin = time.perf_counter()
        y, switches = unilateral_peer(np, solve_ivp, e)
        ms = (time.perf_counter() - begin) * 1e3
        y_engine = np.array(e["y_model"])
        err = float(np.max(np.abs(y - y_engine) / np.max(np.abs(y_engine), axis=0)))
        worst = max(worst, err)
        if case in spread:
            peer_spread.append(ms)
            engine_spread.append(e["engine_ms_model"])
        tag = "" if case in spread else "  (most switches)"
        print(f"{case:>6} {len(e['t_model']):>8} {switches:>8} {e['engine_ms_model']:>10.3f} {ms:>10.1f} "
              f"{ms / e['engine_ms_model']:>8.0f}x {err:>14.2e}{tag}")
    mean_peer = statistics.fmean(peer_spread)
    print(f"over the {len(spread)} cases spread evenly: the peer {mean_peer:.1f} ms a case; the engine "
          f"{statistics.fmean(engine_spread):.3f} ms a case alone ({mean_peer / statistics.fmean(engine_spread):.0f}x), "
          f"{engine_ms:.3f} ms a case in its whole command ({mean_peer / engine_ms:.0f}x)")
    if worst > TOLERANCE:
        sys.exit(f"the peer disagrees with the engine by {worst:.2e} of the peak (> {TOLERANCE})")
    print(f"outputs agree to {worst:.2e} of the peak (tolerance {TOLERANCE})")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", action="store_true",
                    help="the whole command on the paper-model grid against the peers on a sample of its cases")
    ap.add_argument("--realistic", action="store_true",
                    help="the whole command on the grid under the defaults against solve_ivp with events")
    ap.add_argument("--sample", type=int, default=24, help="--grid, --realistic: cases spread evenly")
    ap.add_argument("--switching", type=int, default=2,
                    help="--realistic: also the cases whose tyres switch most")
    ap.add_argument("--quick", action="store_true",
                    help="--grid: 3 cases, 1 run; --realistic: 2 cases and 1 switching, 1 run (for CI)")
    ap.add_argument("--study", default=None,
                    help="one case: studies/paper.toml unless given; --realistic: studies/grid.toml unless given")
    ap.add_argument("--case", type=int, default=11, help="case number (paper study: 11 = laden, 7.0 km/h, the paper's model)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=15.0,
                    help="also time the peers on a record this long, the input padded with zeros: the "
                         "fixed horizon a script would simulate without the engine's proven one")
    args = ap.parse_args()
    ensure_dependencies()

    import numpy as np
    import scipy
    import scipy.signal
    import control

    if args.grid:
        if args.quick:
            args.sample, args.repeats = 3, 1
        return grid(args, np, scipy, control)
    if args.realistic:
        if args.quick:
            args.sample, args.switching, args.repeats = 2, 1, 1
        return realistic(args, np)
    args.study = args.study or "studies/paper.toml"

    out = ROOT / "target" / "peer" / f"case{args.case}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    e = export(args.study, args.case, out)
    abcd = tuple(np.array(e[k]) for k in ("a", "b", "c", "d"))
    t = np.array(e["t"])
    u = np.array(e["u"])
    y_engine = np.array(e["y"])
    # lsim wants times from 0; the system is time invariant, so shifting the clock changes nothing.
    tt = t - t[0]
    peers = peer_runs(np, scipy, control)

    # The same case on a fixed record of --seconds: the input is zero after the engine's record.
    n_long = max(len(tt), int(round(args.seconds / e["dt"])) + 1)
    tt_long = np.arange(n_long) * e["dt"]
    u_long = np.zeros((n_long, u.shape[1]))
    u_long[: len(u)] = u

    peak = np.max(np.abs(y_engine), axis=0)
    rows = []
    worst = 0.0
    for name, version, fn in peers:
        ms, y = timed(lambda: fn(abcd, u, tt), args.repeats)
        err = float(np.max(np.abs(y - y_engine) / peak))
        worst = max(worst, err)
        rows.append((f"{name} {version}", ms, err))

    print(f"case {e['case']} of {e['study']}: {e['description']}, dt = {e['dt']} s, "
          f"{len(t)} samples ({t[-1] - t[0]:.2f} s)")
    print(f"{'tool':<44} {'ms/case':>10} {'engine faster by':>17} {'max |Δy|/peak':>14}")
    print(f"{'speedbump (median of ' + str(e['repeats']) + ')':<44} {e['engine_ms']:>10.3f} {'':>17} {'':>14}")
    for name, ms, err in rows:
        print(f"{name:<44} {ms:>10.3f} {ms / e['engine_ms']:>16.1f}x {err:>14.2e}")
    fastest = min(ms for _, ms, _ in rows)
    print(f"against the faster peer, same samples: {fastest / e['engine_ms']:.1f}x")
    long_rows = []
    for name, version, fn in peers:
        ms, y = timed(lambda: fn(abcd, u_long, tt_long), args.repeats)
        err = float(np.max(np.abs(y[: len(t)] - y_engine) / peak))
        worst = max(worst, err)
        long_rows.append((f"{name} {version}", ms, err))
    print(f"the peers on a fixed {tt_long[-1]:.2f} s record ({n_long} samples), the engine on its own:")
    for name, ms, err in long_rows:
        print(f"{name:<44} {ms:>10.3f} {ms / e['engine_ms']:>16.1f}x {err:>14.2e}")
    fastest_long = min(ms for _, ms, _ in long_rows)
    print(f"against the faster peer, {tt_long[-1]:.0f} s record: {fastest_long / e['engine_ms']:.1f}x")
    if worst > TOLERANCE:
        sys.exit(f"the peers disagree with the engine by {worst:.2e} of the peak (> {TOLERANCE})")
    print(f"outputs agree to {worst:.2e} of the peak (tolerance {TOLERANCE})")


if __name__ == "__main__":
    main()
