//! Weighing at the scale (docs/physics.md section 9): the weighing error of the platform's
//! window mean, the distance each OIML R 134 class needs (`d_class`, proven between the grid
//! points too), and the load-transfer table of section 1.8.

mod common;

use speedbump::model::statics::cheating_errors;
use speedbump::model::{Signal, Vehicle, static_loads};
use speedbump::road::RoadPath;
use speedbump::samples::{sx3255dr434c, type_b};
use speedbump::sim::weigh::{Forces, OIML_CLASSES, Scale, grid_d_class, weigh};
use speedbump::sim::{CaseResult, Plant, Settings, Workspace, run_case};

fn scale() -> Scale {
    Scale {
        platform: 3.0,
        d_max: 30.0,
        d_step: 0.1,
        planned: None,
        class: "1".into(),
        axle_limit: None,
        group_limit: None,
    }
}

fn run(v: Vehicle, path: &RoadPath, kmh: f64, keep: bool) -> (Plant, CaseResult) {
    let s = Settings {
        scale: Some(scale()),
        keep_series: keep,
        ..common::linear()
    };
    let plant = Plant::new(v, s.dt).unwrap();
    let paths = vec![path.clone(); plant.vehicle.n_axles()];
    let r = run_case(&plant, &paths, kmh / 3.6, &s, &mut Workspace::default());
    (plant, r)
}

/// A nearly rigid, heavily damped truck: once every axle has left the bump its loads are static
/// again within microseconds, so every window that starts after that weighs static to 1e-6.
#[test]
fn rigid_damped_vehicle_weighs_static_past_the_bump() {
    let mut v = sx3255dr434c().with_payload(12_500.0);
    for a in &mut v.axles {
        a.tyre_stiffness = 1e10;
        a.tyre_damping = 1e7;
    }
    for s in &mut v.suspensions {
        s.stiffness = 1e10;
        s.damping = 1e8;
    }
    let (_, r) = run(v, &type_b(), 3.6, true);
    let w = r.weighing.unwrap().curves.unwrap();
    // The front axle's window starts at (d + 0)/v; the last axle leaves the bump at
    // (5.70 + 0.38)/v: from d = 6.08 m plus a margin every window is after the bump.
    for (k, d) in w.d.iter().enumerate() {
        if *d >= 6.6 {
            assert!(w.vehicle[k].abs() < 1e-6, "d = {d}: {}", w.vehicle[k]);
            for a in &w.axle {
                assert!(a[k].abs() < 1e-6, "d = {d}: axle {}", a[k]);
            }
        }
    }
}

/// With tyre damping every mode decays: far from the bump the scale reads static.
#[test]
fn errors_go_to_zero_far_from_the_bump() {
    let mut v = sx3255dr434c().with_payload(12_500.0);
    for a in &mut v.axles {
        a.tyre_damping = 3e3;
    }
    let (_, r) = run(v, &type_b(), 5.4, true);
    let w = r.weighing.unwrap().curves.unwrap();
    let last = w.d.len() - 1;
    assert!(w.vehicle[last].abs() < 1e-4, "{}", w.vehicle[last]);
    for a in &w.axle {
        assert!(a[last].abs() < 1e-4, "{}", a[last]);
    }
    // ... and near the bump it does not.
    let near = w
        .vehicle
        .iter()
        .take(20)
        .fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(near > 1e-3, "{near}");
}

/// The prefix-sum window mean equals a direct numerical mean of the same force series,
/// computed here by brute force on a 100x finer resampling.
#[test]
fn window_mean_matches_a_direct_mean() {
    let v = sx3255dr434c().with_payload(12_500.0);
    let (plant, r) = run(v, &type_b(), 3.6, true);
    let series = r.series.as_ref().unwrap();
    let w = &plant.static_loads.tyre_force;
    let force: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            let row = plant.outputs.row(Signal::TyreForce(i)).unwrap();
            series.outputs[row].iter().map(|f| f + w[i]).collect()
        })
        .collect();
    let speed = 1.0;
    let (t0, dt) = (series.time[0], series.time[1] - series.time[0]);
    let x = [0.0, 4.3, 5.7];
    let sc = scale();
    let forces = Forces {
        force: &force,
        t0,
        dt,
    };
    let curves = weigh(forces, &x, speed, w, &[], &sc);
    let interp = |f: &[f64], t: f64| -> f64 {
        let u = (t - t0) / dt;
        if u <= 0.0 {
            return f[0];
        }
        let k = u.floor() as usize;
        f[k] + (f[k + 1] - f[k]) * (u - k as f64)
    };
    for &d in &[0.5, 2.0, 7.3, 12.0] {
        let k = (d / sc.d_step).round() as usize;
        for i in 0..3 {
            let (ta, tb) = ((d + x[i]) / speed, (d + sc.platform + x[i]) / speed);
            let n = 300_000;
            let h = (tb - ta) / n as f64;
            let mean: f64 = (0..n)
                .map(|j| {
                    0.5 * (interp(&force[i], ta + j as f64 * h)
                        + interp(&force[i], ta + (j + 1) as f64 * h))
                })
                .sum::<f64>()
                / n as f64;
            let want = (mean - w[i]) / w[i];
            // The brute force resolves each 1 ms sample with 100 sub-steps of a linear
            // interpolant, which the trapezoid integrates exactly: only round-off remains.
            assert!(
                (curves.axle[i][k] - want).abs() < 1e-9,
                "d = {d}, axle {i}: {} vs {want}",
                curves.axle[i][k]
            );
        }
    }
}

/// docs/physics.md section 1, the paper's eqs. 1-8: the front axle loses, and the tandem gains,
/// m·a_x·h/x_t; the cheat moves the vehicle reading by the front's loss plus the tandem's.
#[test]
fn load_transfer_table_matches_the_closed_form() {
    let v = sx3255dr434c().with_payload(12_500.0);
    let w = static_loads(&v).tyre_force;
    for ax in [-3.0, -1.0, 2.0, 3.0] {
        let e = cheating_errors(&v, ax);
        let (axles, cheat) = (e.axles, e.vehicle);
        let dw = v.total_mass() * ax * v.cog_height() / 5.0;
        assert!((axles[0] - (-dw / w[0])).abs() < 1e-9);
        assert!((axles[1] - dw / 2.0 / w[1]).abs() < 1e-9);
        let total: f64 = w.iter().sum();
        assert!((cheat - (-dw - dw) / total).abs() < 1e-9, "{cheat}");
    }
}

/// A tighter class never needs a shorter distance.
#[test]
fn d_class_grows_as_the_class_tightens() {
    for kmh in [1.8, 3.6, 5.4, 7.0] {
        for payload in [0.0, 12_500.0] {
            let (_, r) = run(sx3255dr434c().with_payload(payload), &type_b(), kmh, false);
            let all = r.weighing.unwrap().d_class_all;
            assert_eq!(all.len(), OIML_CLASSES.len());
            // OIML_CLASSES runs from the tightest (0.2) to the loosest (10).
            for pair in all.windows(2) {
                let tight = pair[0].unwrap_or(f64::INFINITY);
                let loose = pair[1].unwrap_or(f64::INFINITY);
                assert!(tight >= loose, "{kmh} km/h {payload} kg: {all:?}");
            }
        }
    }
    // And d_class itself: the search from the end stops at the first failure.
    let w = speedbump::sim::weigh::Weighing {
        d: vec![0.0, 1.0, 2.0, 3.0],
        axle: vec![],
        groups: vec![],
        vehicle: vec![0.0, 0.02, 0.001, 0.0],
    };
    assert_eq!(grid_d_class(&w, 0.005, None, None), Some(2.0));
    assert_eq!(grid_d_class(&w, 0.05, None, None), Some(0.0));
}

/// A sampled force's running integral, by the trapezoidal rule, with the static load `w`
/// before the first sample: written here from the definition (docs/physics.md section 9),
/// independently of the engine's, to take window means with the ends interpolated linearly.
struct Running {
    f: Vec<f64>,
    sum: Vec<f64>,
    t0: f64,
    dt: f64,
    w: f64,
}

impl Running {
    fn new(f: Vec<f64>, t0: f64, dt: f64, w: f64) -> Self {
        let mut sum = vec![0.0; f.len()];
        for k in 1..f.len() {
            sum[k] = sum[k - 1] + 0.5 * (f[k - 1] + f[k]) * dt;
        }
        Self { f, sum, t0, dt, w }
    }

    /// `∫_{t0}^{t} F`.
    fn to(&self, t: f64) -> f64 {
        if t <= self.t0 {
            return self.w * (t - self.t0);
        }
        let u = (t - self.t0) / self.dt;
        let k = (u.floor() as usize).min(self.f.len() - 2);
        let s = (t - self.t0) - k as f64 * self.dt;
        let slope = (self.f[k + 1] - self.f[k]) / self.dt;
        self.sum[k] + self.f[k] * s + 0.5 * slope * s * s
    }

    fn mean(&self, ta: f64, tb: f64) -> f64 {
        (self.to(tb) - self.to(ta)) / (tb - ta)
    }
}

/// `d_class` holds between the grid points too: on the paper study's cases (the laden and
/// unladen preset over type B at 1.8 to 7.0 km/h), the vehicle error computed independently
/// at 5 mm steps, ten times finer than the 50 mm search grid, stays within each class's MPE at
/// every distance from the engine's `d_class` on, and the engine's `d_class` is at most one
/// grid step past the fine scan's (the scan's local maxima refined by golden-section search,
/// since a near-tangent excursion can fall between its samples: the laden 5.4 km/h crossing
/// under the paper's model exceeds class 0.2's ±0.1 % by 5e-8 at 13.1845 m, between two). The errors at the planned distance are the exact window
/// means there.
#[test]
fn d_class_holds_between_grid_points() {
    let study = common::study_file("paper");
    let scale = study
        .settings
        .scale
        .clone()
        .expect("the paper study has a scale");
    for case in study.cases() {
        let (plant, paths, mut s) = common::case_setup(&study, &case);
        s.keep_series = true;
        let speed = case.speed_kmh / 3.6;
        let r = run_case(&plant, &paths, speed, &s, &mut Workspace::default());
        let (Some(series), Some(weighing)) = (&r.series, &r.weighing) else {
            panic!("series and weighing kept");
        };
        let w = &plant.static_loads.tyre_force;
        let total: f64 = w.iter().sum();
        let (t0, dt) = (series.time[0], plant.disc.dt);
        let forces: Vec<Running> = (0..w.len())
            .map(|i| {
                let row = plant.outputs.row(Signal::TyreForce(i)).unwrap();
                let f = series.outputs[row].iter().map(|y| w[i] + y).collect();
                Running::new(f, t0, dt, w[i])
            })
            .collect();
        let xs: Vec<f64> = plant.vehicle.axles.iter().map(|a| a.x).collect();
        let vehicle_error = |d: f64| -> f64 {
            let sum: f64 = (0..w.len())
                .map(|i| {
                    let (ta, tb) = ((d + xs[i]) / speed, (d + scale.platform + xs[i]) / speed);
                    forces[i].mean(ta, tb)
                })
                .sum();
            (sum - total) / total
        };
        let fine: Vec<(f64, f64)> = (0..=(scale.d_max / 0.005).round() as usize)
            .map(|k| {
                let d = k as f64 * 0.005;
                (d, vehicle_error(d))
            })
            .collect();
        // Each local maximum of |e| on the fine scan, refined by golden-section search between
        // its neighbours: a near-tangent excursion above the MPE can fall between 5 mm samples.
        let peaks: Vec<(f64, f64)> = (1..fine.len() - 1)
            .filter(|&k| {
                let a = |j: usize| fine[j].1.abs();
                a(k) >= a(k - 1) && a(k) >= a(k + 1)
            })
            .map(|k| golden_max(|d| vehicle_error(d).abs(), fine[k - 1].0, fine[k + 1].0))
            .collect();
        for ((class, mpe), got) in OIML_CLASSES.iter().zip(&weighing.d_class_all) {
            let last_sample = fine
                .iter()
                .rposition(|(_, e)| e.abs() > *mpe)
                .map(|k| fine[k].0);
            let last_peak = peaks
                .iter()
                .filter(|(_, e)| *e > *mpe)
                .map(|p| p.0)
                .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))));
            let last = match (last_sample, last_peak) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
            let fine_class = match last {
                None => Some(0.0),
                Some(x) => fine.iter().find(|p| p.0 > x).map(|p| p.0),
            };
            match (got, fine_class) {
                (Some(d), Some(f)) => {
                    assert!(
                        *d + 1e-9 >= f && *d <= f + scale.d_step + 1e-9,
                        "case {} class {class}: {d} vs fine {f}",
                        case.index
                    );
                    for (x, e) in fine.iter().filter(|(x, _)| *x >= *d) {
                        assert!(
                            e.abs() <= *mpe,
                            "case {} class {class}: {e} at {x}",
                            case.index
                        );
                    }
                }
                (None, _) => {}
                (Some(d), None) => panic!(
                    "case {} class {class}: {d}, but the fine scan fails at the end",
                    case.index
                ),
            }
        }
        if let Some(planned) = weighing.planned {
            let want = vehicle_error(planned);
            assert!(
                (weighing.error_vehicle - want).abs() <= 1e-9,
                "case {}: {} vs {want}",
                case.index,
                weighing.error_vehicle
            );
        }
    }
}

/// The maximum of a unimodal `f` on `[a, b]` by golden-section search, to 1e-7 m: `(x, f(x))`.
fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > 1e-7 {
        if fc > fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}
