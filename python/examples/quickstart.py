"""Quick start: the seed study from Python, its answer plotted, and one crossing on its own.

Run from the repository's root (this script names the study and the vehicle file from it; the
study names its own files relative to itself):

    python python/examples/quickstart.py

It writes `results/quickstart/distance_vs_speed.png` when matplotlib is installed.
"""

from pathlib import Path

import polars as pl

import speedbump

VEHICLE = "studies/vehicles/sx3255dr434c.toml"

# 1. The seed study (studies/paper.toml): the paper's tyre model beside a realistic one.
run = speedbump.run_study("studies/paper.toml")
print(run)
answer = run.summary.select(
    "model", "load", "speed_kmh", "outcome", "required_distance_m", "required_distance_envelope_m"
)
with pl.Config(tbl_rows=16):
    print(answer)

# 2. Distance against speed, a line per model and load.
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no chart (pip install matplotlib)")
else:
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for (model, load), rows in answer.group_by(["model", "load"], maintain_order=True):
        ax.plot(rows["speed_kmh"], rows["required_distance_m"], "o-", label=f"{model}, {load}")
        flagged = rows.filter(pl.col("outcome") != "ok")
        ax.plot(flagged["speed_kmh"], flagged["required_distance_m"], "kx", ms=9)
    ax.axhline(11.30, ls=":", c="grey", label="paper, simulated at 7.0 km/h: 11.30 m")
    ax.set(xlabel="speed (km/h)", ylabel="bump-to-scale distance (m)", title=run.name)
    ax.legend(fontsize=8)
    out = Path("results/quickstart")
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "distance_vs_speed.png", dpi=120, bbox_inches="tight")
    print(f"wrote {out / 'distance_vs_speed.png'} (x: flagged by the paper's model)")

# 3. One crossing without a study file: laden, 7.0 km/h, the type-B arc, the realistic model.
case = speedbump.simulate(
    VEHICLE,
    speed_kmh=7.0,
    bump={"kind": "arc", "height": 0.05, "width": 0.38},
    payload_kg=12500.0,
    settings={"comfort": True},
)
s = case.summary
print(
    f"laden at 7.0 km/h: distance {s['required_distance_m']:.2f} m, body peak "
    f"{s['peak_acc_body_ms2']:.2f} m/s², VDV at the seat {s['vdv_seat_ms175']:.2f} m/s^1.75, "
    f"airborne up to {max(s[f'airborne_s_axle{i}'] for i in (1, 2, 3)):.3f} s"
)
print(f"{case.t.size} samples of {len(case.signals)} signals, e.g. body: {case['body'][:3]}")

# 4. The truck's modes.
print(speedbump.modes(VEHICLE, payload_kg=12500.0).frame())
