//! Ride comfort after ISO 2631-1 (docs/physics.md section 11): the Wk filter appended to the
//! model, against the standard's gains; the metrics against the closed forms of a steady sine;
//! the seat metrics of a crossing converged in dt, linear in the bump's height, the same on
//! every path; the comfort-constrained optimum.

mod common;
use common::*;

use faer::linalg::solvers::Solve;
use faer::{Mat, c64};
use speedbump::model::Signal;
use speedbump::model::comfort::{WK_TABLE, append_seat, band_centre, wk_magnitude};
use speedbump::optimize::design::optimize;
use speedbump::road::{Contact, Profile, RoadPath};
use speedbump::run::Par;
use speedbump::samples::sx3255dr434c;
use speedbump::sim::metrics::{mtvv, vdv};
use speedbump::sim::{Discretized, Plant, Settings, Workspace, run_case, run_case_stepped};

/// A stand-in for the vehicle whose body acceleration is its first input and whose pitch is
/// still: two degrees of freedom, `A = 0`, `B` putting input 0 on `z̈_b`. Appended to it, the
/// seat acceleration is the input itself, so the model from input 0 to `a_w` is the filter as
/// the engine appends it.
fn filter_as_appended() -> speedbump::model::comfort::Augmented {
    let nd = 2;
    let a = Mat::<f64>::zeros(2 * nd, 2 * nd);
    let b = Mat::<f64>::from_fn(2 * nd, 1, |r, _| if r == nd { 1.0 } else { 0.0 });
    let c = Mat::<f64>::zeros(1, 2 * nd);
    let d = Mat::<f64>::zeros(1, 1);
    append_seat(&a, &b, &c, &d, nd, 0.7)
}

/// |Wk| at the nine one-third-octave centres of docs/physics.md section 11, to 0.1 %, from the
/// appended model's own frequency response `|C·(iω - A)⁻¹·B + D|` (input 0 to the `a_w` row).
#[test]
fn appended_filter_has_the_standard_gain() {
    let m = filter_as_appended();
    let n = m.a.nrows();
    for (listed, want) in WK_TABLE {
        let w = std::f64::consts::TAU * band_centre(listed);
        let lhs = Mat::<c64>::from_fn(n, n, |r, k| {
            let diag = if r == k {
                c64::new(0.0, w)
            } else {
                c64::new(0.0, 0.0)
            };
            diag - c64::new(m.a[(r, k)], 0.0)
        });
        let rhs = Mat::<c64>::from_fn(n, 1, |r, _| c64::new(m.b[(r, 0)], 0.0));
        let x = lhs.partial_piv_lu().solve(&rhs);
        let row = m.rows.weighted;
        let y = (0..n).fold(c64::new(m.d[(row, 0)], 0.0), |acc, k| {
            acc + x[(k, 0)] * m.c[(row, k)]
        });
        let got = y.norm();
        assert!(
            (got - want).abs() <= 1e-3 * want,
            "{listed} Hz: {got} vs {want}"
        );
    }
}

/// The weighted output of a steady sine of amplitude 1 at `f` Hz stepped through the appended
/// model's exact first-order-hold discretisation at `dt`, after `settle` s.
fn stepped_sine(f: f64, dt: f64, settle: f64, periods: usize) -> Vec<f64> {
    let m = filter_as_appended();
    let disc = Discretized::new(m.a.as_ref(), m.b.as_ref(), dt);
    let n = m.a.nrows();
    let row = m.rows.weighted;
    let total = settle + periods as f64 / f;
    let steps = (total / dt).round() as usize;
    let first = (settle / dt).round() as usize;
    let u = |k: usize| (std::f64::consts::TAU * f * k as f64 * dt).sin();
    let (mut x, mut next) = (vec![0.0; n], vec![0.0; n]);
    let mut out = Vec::new();
    for k in 0..steps {
        if k >= first {
            let y: f64 = (0..n).map(|j| m.c[(row, j)] * x[j]).sum::<f64>() + m.d[(row, 0)] * u(k);
            out.push(y);
        }
        disc.step(&x, &[u(k)], &[u(k + 1)], &mut next);
        std::mem::swap(&mut x, &mut next);
    }
    out
}

/// The same gains from a steady sine stepped through the discretised model (dt = 0.1 ms, so
/// that the hold's linear interpolation of even the 63 Hz sine errs by 2e-4), its amplitude read
/// over whole periods after the 0.4 Hz high-pass has settled, each to 0.1 %.
#[test]
fn stepped_sine_has_the_standard_gain() {
    for (listed, want) in WK_TABLE {
        let f = band_centre(listed);
        let y = stepped_sine(f, 1e-4, 40.0, 4);
        let amplitude = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(
            (amplitude - want).abs() <= 1e-3 * want,
            "{listed} Hz: {amplitude} vs {want}"
        );
    }
}

/// Closed forms of MODEL.md section 11 for a steady sine of amplitude A through Wk: MTVV =
/// A·|Wk(f)|/√2, and over a whole number of periods T, VDV = A·|Wk(f)|·(3T/8)^(1/4). The sine is
/// stepped through the discretised filter (dt = 0.1 ms) and the engine's metrics are taken on
/// the steady part: whole seconds of whole periods (f a whole number of Hz, so that the 1 s
/// running window holds whole periods), to 0.1 %.
#[test]
fn metrics_of_a_steady_sine_are_the_closed_forms() {
    let dt = 1e-4;
    for f in [1.0, 2.0, 4.0, 8.0, 16.0] {
        let seconds = 4;
        let y = stepped_sine(f, dt, 40.0, seconds * f as usize);
        let y: Vec<f64> = y.iter().map(|v| 2.5 * v).collect();
        let g = wk_magnitude(f);
        let want_mtvv = 2.5 * g / 2f64.sqrt();
        let got = mtvv(&y, dt, 1.0);
        assert!(
            (got - want_mtvv).abs() <= 1e-3 * want_mtvv,
            "{f} Hz MTVV {got} vs {want_mtvv}"
        );
        let t = seconds as f64;
        let want_vdv = 2.5 * g * (3.0 * t / 8.0).powf(0.25);
        let got = vdv(&y, dt);
        assert!(
            (got - want_vdv).abs() <= 1e-3 * want_vdv,
            "{f} Hz VDV {got} vs {want_vdv}"
        );
    }
}

/// The seed study's laden preset over a 0.38 m wide bump of `height` (type B's arc, or a cosine
/// bump, whose profile scales with its height), under the paper's point contact and linear
/// tyres, with the seat: the comfort plant at `dt`.
fn seed_case(height: f64, cosine: bool, dt: f64, kmh: f64) -> speedbump::sim::CaseResult {
    let plant = Plant::with_comfort(sx3255dr434c().with_payload(12_500.0), dt).unwrap();
    let profile = if cosine {
        Profile::Cosine {
            height,
            width: 0.38,
        }
    } else {
        Profile::Arc {
            height,
            width: 0.38,
        }
    };
    let paths = vec![RoadPath::new(profile, Contact::Point).unwrap(); 3];
    let s = Settings { dt, ..linear() };
    run_case(&plant, &paths, kmh / 3.6, &s, &mut Workspace::default())
}

/// dt/4 changes VDV and MTVV by less than 0.1 % on the seed study's crossings (laden, type B,
/// 1.8 to 7.0 km/h).
#[test]
fn seat_metrics_converge_with_dt() {
    for kmh in [1.8, 3.6, 5.4, 7.0] {
        let a = seed_case(0.05, false, 1e-3, kmh).comfort.unwrap();
        let b = seed_case(0.05, false, 2.5e-4, kmh).comfort.unwrap();
        for (name, x, y) in [("VDV", a.vdv, b.vdv), ("MTVV", a.mtvv, b.mtvv)] {
            assert!((x - y).abs() <= 1e-3 * y, "{kmh} km/h {name}: {x} vs {y}");
        }
    }
}

/// The model is linear while no tyre leaves the road (linear tyres, point contact): twice the
/// height of a cosine bump, whose profile is its height times a fixed shape, gives twice the
/// weighted peak, MTVV and VDV.
#[test]
fn seat_metrics_are_linear_in_the_bump_height() {
    let a = seed_case(0.02, true, 1e-3, 3.6);
    let b = seed_case(0.04, true, 1e-3, 3.6);
    assert!(a.lift_off.is_none() && b.lift_off.is_none());
    let (a, b) = (a.comfort.unwrap(), b.comfort.unwrap());
    for (name, x, y) in [
        ("peak", a.aw_peak, b.aw_peak),
        ("MTVV", a.mtvv, b.mtvv),
        ("VDV", a.vdv, b.vdv),
    ] {
        assert!((2.0 * x - y).abs() <= 1e-9 * y, "{name}: {x} vs {y}");
    }
}

/// The seat's outputs are the same on the fast path as by plain stepping, sample by sample;
/// the metrics are the engine's over the samples it stores; the seat acceleration is
/// `z̈_b + (a - x_s)·θ̈` of the body's own outputs.
#[test]
fn seat_outputs_agree_on_every_path() {
    let plant = Plant::with_comfort(sx3255dr434c().with_payload(12_500.0), 1e-3).unwrap();
    assert!(
        plant.modal.is_some(),
        "the comfort plant takes the fast path"
    );
    let paths = vec![speedbump::samples::type_b(); 3];
    let s = Settings {
        keep_series: true,
        ..linear()
    };
    let fast = run_case(&plant, &paths, 1.0, &s, &mut Workspace::default());
    let plain = run_case_stepped(&plant, &paths, 1.0, &s, &mut Workspace::default());
    let (fs, ps) = (
        fast.series.as_ref().unwrap(),
        plain.series.as_ref().unwrap(),
    );
    assert_eq!(fs.time.len(), ps.time.len());
    let row = |sig| plant.outputs.row(sig).unwrap();
    for sig in [Signal::SeatAcc, Signal::SeatWeighted] {
        let p = fast.signal(sig).unwrap().peak;
        for (a, b) in fs.outputs[row(sig)].iter().zip(&ps.outputs[row(sig)]) {
            assert!((a - b).abs() <= 1e-9 * p, "{sig:?}");
        }
    }
    let (fc, pc) = (fast.comfort.unwrap(), plain.comfort.unwrap());
    assert!((fc.vdv - pc.vdv).abs() <= 1e-9 * pc.vdv);
    assert!((fc.mtvv - pc.mtvv).abs() <= 1e-9 * pc.mtvv);
    let lever = plant.vehicle.bodies[0].cog_x - 0.2;
    for k in 0..fs.time.len() {
        let want =
            fs.outputs[row(Signal::BodyAcc)][k] + lever * fs.outputs[row(Signal::PitchAcc)][k];
        let got = fs.outputs[row(Signal::SeatAcc)][k];
        assert!((got - want).abs() <= 1e-9 * fc.seat_peak);
    }
    // The run went on until the weighted signal's bound was below 1e-3 of its peak: its last
    // samples are far inside.
    let aw = &fs.outputs[row(Signal::SeatWeighted)];
    assert!(aw.last().unwrap().abs() < 1e-3 * fc.aw_peak);
}

/// A comfort-constrained optimum meets its VDV limit, and the constraint is active where the
/// unconstrained optimum violates it. Trucks cross each candidate at its own critical speed and
/// the bump must hold them to 7 km/h (enforcement), so a taller bump slows them more and
/// shortens the approach but shakes the seat harder: the limit, 90 % of the unconstrained
/// optimum's VDV, binds.
#[test]
fn comfort_constraint_binds_the_optimum() {
    let base = format!(
        "{HEAD}speeds_kmh = [3.6]\n{LADEN_TYPE_B}[settings]\ndt = 0.002\n[optimize]\nkind = \
         \"arc\"\ncontact = \"point\"\nspeeds_kmh = \"critical\"\n[optimize.constraints]\n\
         COMFORT\n[optimize.solver]\nmethod = \"grid_nelder_mead\"\ngrid = 5\niterations = 30\n"
    );
    let free = study(&base.replace("COMFORT", "max_seat_aw_peak_ms2 = 1e3"));
    let spec = free.optimize.clone().unwrap();
    let unconstrained = optimize(&free, &spec, Par::Threads(0)).unwrap().best;
    let vdv = unconstrained.vdv_ms175.unwrap();
    let limit = 0.9 * vdv;
    let bound = study(&base.replace("COMFORT", &format!("max_vdv_ms175 = {limit}")));
    let spec = bound.optimize.clone().unwrap();
    let r = optimize(&bound, &spec, Par::Threads(0)).unwrap();
    let got = r.best.vdv_ms175.unwrap();
    assert!(r.best.violations.is_empty(), "{:?}", r.best.violations);
    assert!(got <= limit * (1.0 + 1e-9), "{got} > {limit}");
    assert!(
        r.active.iter().any(|a| a.starts_with("VDV")),
        "active: {:?} (VDV {got}, limit {limit})",
        r.active
    );
    // Comfort costs distance: the constrained optimum needs at least as long an approach.
    assert!(r.best.distance.unwrap() >= unconstrained.distance.unwrap() - 1e-9);
}

/// Under the unilateral law, with wheels leaving the road (the unladen preset over type B at 1.3
/// times its critical speed, point contact), the comfort plant's vehicle outputs are those of
/// the plant without the filter (the filter never feeds back), and its weighted seat
/// acceleration is its seat acceleration run through the Wk filter on its own: the filter
/// discretised exactly apart from the vehicle and driven by the stored `a_s`, taken as linear
/// between samples. The engine integrates `a_s` between samples as the vehicle's state moves,
/// so the two differ at second order in `ω·dt`: within 1e-3 of the peak.
#[test]
fn seat_filter_rides_along_the_unilateral_path() {
    use speedbump::model::comfort::WkFilter;
    use speedbump::sim::TyreLaw;
    let v = sx3255dr434c();
    let plain = Plant::new(v.clone(), 1e-3).unwrap();
    let comfort = Plant::with_comfort(v, 1e-3).unwrap();
    let paths = vec![speedbump::samples::type_b(); 3];
    let s = Settings {
        keep_series: true,
        tyre: TyreLaw::Unilateral,
        ..Settings::default()
    };
    let speed = 1.3 * paths[0].critical_speed();
    let a = run_case(&plain, &paths, speed, &s, &mut Workspace::default());
    let b = run_case(&comfort, &paths, speed, &s, &mut Workspace::default());
    assert!(b.switches > 0, "wheels leave the road");
    assert_eq!(a.switches, b.switches);
    let (sa, sb) = (a.series.as_ref().unwrap(), b.series.as_ref().unwrap());
    for sig in [Signal::BodyAcc, Signal::PitchAcc, Signal::AxleAcc(1)] {
        let (ra, rb) = (
            plain.outputs.row(sig).unwrap(),
            comfort.outputs.row(sig).unwrap(),
        );
        let p = a.signal(sig).unwrap().peak;
        let n = sa.time.len().min(sb.time.len());
        for k in 0..n {
            assert!(
                (sa.outputs[ra][k] - sb.outputs[rb][k]).abs() <= 1e-9 * p,
                "{sig:?} at {k}"
            );
        }
    }
    let f = WkFilter::new();
    let disc = Discretized::new(f.a.as_ref(), f.b.as_ref(), 1e-3);
    let a_s = &sb.outputs[comfort.outputs.row(Signal::SeatAcc).unwrap()];
    let body = &sb.outputs[comfort.outputs.row(Signal::BodyAcc).unwrap()];
    let pitch = &sb.outputs[comfort.outputs.row(Signal::PitchAcc).unwrap()];
    let lever = comfort.vehicle.bodies[0].cog_x - 0.2;
    let seat_peak = b.comfort.as_ref().unwrap().seat_peak;
    for k in 0..a_s.len() {
        assert!((a_s[k] - body[k] - lever * pitch[k]).abs() <= 1e-9 * seat_peak);
    }
    let a_w = &sb.outputs[comfort.outputs.row(Signal::SeatWeighted).unwrap()];
    let peak = b.comfort.as_ref().unwrap().aw_peak;
    let (mut x, mut next) = (vec![0.0; 8], vec![0.0; 8]);
    for k in 0..a_s.len() {
        let y: f64 = (0..8).map(|j| f.c[(0, j)] * x[j]).sum::<f64>() + f.d * a_s[k];
        assert!(
            (y - a_w[k]).abs() <= 1e-3 * peak,
            "sample {k}: {y} vs {}",
            a_w[k]
        );
        if k + 1 < a_s.len() {
            disc.step(&x, &[a_s[k]], &[a_s[k + 1]], &mut next);
            std::mem::swap(&mut x, &mut next);
        }
    }
}

/// A comfort study's time series carry the seat's two signals, `seat` and `seat_weighted`, by
/// name and sample for sample, beside the mechanical ones; the weighted one's peak is the
/// summary's `seat_aw_peak_ms2`.
#[test]
fn comfort_series_carry_the_seat_signals() {
    let text = format!(
        "{HEAD}speeds_kmh = [5.4]\n{LADEN_TYPE_B}\n[settings]\ncomfort = true\n\
         [output]\nseries_cases = [0]\n"
    );
    let s = study(&text);
    let run = speedbump::pipeline::run(&s, Par::Seq).unwrap();
    let df = speedbump::report::summary::series_frame(&run.rows).unwrap();
    let c = run.rows[0].result.as_ref().unwrap();
    let series = c.series.as_ref().unwrap();
    let signal = df.column("signal").unwrap().str().unwrap();
    let value = df.column("value").unwrap().f64().unwrap();
    let samples = |name: &str| -> Vec<f64> {
        signal
            .iter()
            .zip(value.iter())
            .filter(|(s, _)| *s == Some(name))
            .map(|(_, v)| v.unwrap())
            .collect()
    };
    for (sig, name) in [
        (Signal::SeatAcc, "seat"),
        (Signal::SeatWeighted, "seat_weighted"),
    ] {
        let row = c.signals.iter().position(|r| r.signal == sig).unwrap();
        assert_eq!(samples(name), series.outputs[row], "{name}");
    }
    let aw = samples("seat_weighted");
    let peak = aw.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    assert_eq!(peak, c.comfort.as_ref().unwrap().aw_peak);
    assert_eq!(samples("body").len(), series.time.len());
}
