//! The shortcuts of `run_case` (input-free gaps jumped, the free phase evaluated only where a
//! reported number can change, all in modal coordinates) against plain stepping of every
//! sample: every reported number within 1e-9 relative, on every case of the shipped studies
//! (with their scales where they have one), other vehicles, contacts, criteria and bands.

mod common;

use std::path::Path;

use speedbump::model::{Signal, Vehicle};
use speedbump::road::RoadPath;
use speedbump::samples::{sx3255dr434c, type_b};
use speedbump::sim::{CaseResult, Plant, Settings, Workspace, run_case, run_case_stepped};
use speedbump::study::{Study, load_study, load_vehicle};

const TOL: f64 = 1e-9;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= TOL * scale.abs().max(b.abs()).max(1e-300)
}

/// Every reported field of two results of the same case, to `TOL`.
fn compare(fast: &CaseResult, plain: &CaseResult) -> Result<(), String> {
    let fail = |what: &str| Err(format!("{what}: fast {fast:#?}\nplain {plain:#?}"));
    if fast.t_exit != plain.t_exit || fast.jumps != plain.jumps {
        return fail("t_exit or jumps");
    }
    if fast.critical_speed != plain.critical_speed {
        return fail("critical speed");
    }
    if !close(fast.t_end, plain.t_end, plain.t_end) {
        return fail("t_end");
    }
    let weight = plain
        .min_tyre_force
        .iter()
        .fold(0.0f64, |a, b| a.max(b.abs()));
    for (a, b) in fast.min_tyre_force.iter().zip(&plain.min_tyre_force) {
        if !close(*a, *b, weight) {
            return fail("min tyre force");
        }
    }
    for (a, b) in fast.peak_tyre_force.iter().zip(&plain.peak_tyre_force) {
        if !close(*a, *b, weight) {
            return fail("peak tyre force");
        }
    }
    match (&fast.lift_off, &plain.lift_off) {
        (None, None) => {}
        (Some(a), Some(b)) if a.axle == b.axle && close(a.time, b.time, 1.0) => {}
        _ => return fail("lift-off"),
    }
    for (a, b) in fast.signals.iter().zip(&plain.signals) {
        if a.signal != b.signal || !close(a.peak, b.peak, b.peak) {
            return fail(&format!("peak of {}", b.signal.name()));
        }
        if !close(a.peak_time, b.peak_time, 1.0) {
            return fail(&format!("peak time of {}", b.signal.name()));
        }
        for (x, y, which) in [
            (&a.decay, &b.decay, "decay"),
            (&a.decay_crossing, &b.decay_crossing, "crossing decay"),
            (&a.decay_envelope, &b.decay_envelope, "envelope decay"),
        ] {
            match (x, y) {
                (Ok(x), Ok(y)) if close(*x, *y, *y) => {}
                (Err(x), Err(y)) if x == y => {}
                _ => return fail(&format!("{which} of {}", b.signal.name())),
            }
        }
    }
    match (&fast.required_distance, &plain.required_distance) {
        (Ok(x), Ok(y)) if close(*x, *y, *y) => {}
        (Err(x), Err(y)) if x == y => {}
        _ => return fail("required distance"),
    }
    match (&fast.series, &plain.series) {
        (None, None) => {}
        (Some(a), Some(b)) => {
            if a.time.len() != b.time.len() || a.time.iter().zip(&b.time).any(|(x, y)| x != y) {
                return fail("series times");
            }
            for (x, y) in a.road.iter().zip(&b.road) {
                if x != y {
                    return fail("series road");
                }
            }
            // Each output sample within 1e-9 of the output's peak.
            for (r, (x, y)) in a.outputs.iter().zip(&b.outputs).enumerate() {
                let peak = plain.signals[r].peak;
                if x.len() != y.len() || x.iter().zip(y).any(|(u, v)| !close(*u, *v, peak)) {
                    return fail(&format!("series of output {r}"));
                }
            }
        }
        _ => return fail("series present"),
    }
    match (&fast.weighing, &plain.weighing) {
        (None, None) => Ok(()),
        (Some(a), Some(b)) => {
            // Errors are fractions of the static loads: 1e-9 of them is 1e-9 relative of the
            // weighed load. Distances are grid points or v·t_s.
            let near = |x: f64, y: f64| (x - y).abs() <= TOL || (x.is_nan() && y.is_nan());
            let same_d = |x: Option<f64>, y: Option<f64>| match (x, y) {
                (Some(x), Some(y)) => close(x, y, y),
                (None, None) => true,
                _ => false,
            };
            let curves = match (&a.curves, &b.curves) {
                (None, None) => true,
                (Some(x), Some(y)) => {
                    x.d == y.d
                        && x.vehicle.iter().zip(&y.vehicle).all(|(u, v)| near(*u, *v))
                        && x.axle
                            .iter()
                            .zip(&y.axle)
                            .all(|(p, q)| p.iter().zip(q).all(|(u, v)| near(*u, *v)))
                }
                _ => false,
            };
            let ok = curves
                && a.class == b.class
                && same_d(a.d_class, b.d_class)
                && a.d_class_all.len() == b.d_class_all.len()
                && a.d_class_all
                    .iter()
                    .zip(&b.d_class_all)
                    .all(|(x, y)| same_d(*x, *y))
                && same_d(a.planned, b.planned)
                && near(a.error_vehicle, b.error_vehicle)
                && a.error_axles
                    .iter()
                    .zip(&b.error_axles)
                    .all(|(x, y)| near(*x, *y))
                && near(a.error_at_decay_distance, b.error_at_decay_distance)
                && a.dlc.iter().zip(&b.dlc).all(|(x, y)| near(*x, *y));
            if ok { Ok(()) } else { fail("weighing") }
        }
        _ => fail("weighing present"),
    }
}

fn check(plant: &Plant, paths: &[RoadPath], speed: f64, settings: &Settings, what: &str) {
    assert!(plant.modal.is_some(), "{what}: the modal form is accurate");
    let mut ws = Workspace::default();
    let fast = run_case(plant, paths, speed, settings, &mut ws);
    let plain = run_case_stepped(plant, paths, speed, settings, &mut ws);
    if let Err(e) = compare(&fast, &plain) {
        panic!("{what} at {:.3} km/h: {e}", speed * 3.6);
    }
}

fn study(name: &str) -> Study {
    load_study(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("studies")
            .join(name),
    )
    .unwrap()
}

/// Every `every`-th case of a shipped study, with the study's own settings.
fn check_study(name: &str, every: usize) {
    check_study_with(name, every, false);
}

/// The same, keeping every case's time series (and weighing curves) if `series`.
fn check_study_with(name: &str, every: usize, series: bool) {
    let s = study(name);
    let settings = Settings {
        keep_series: series,
        ..s.settings.clone()
    };
    let mut checked = 0;
    for case in s.cases().iter().step_by(every) {
        let v = &s.vehicles[case.vehicle];
        let kg = s.loads[case.load].payload.kg(v);
        let plant = Plant::new(v.with_payload(kg), settings.dt).unwrap();
        let paths = s.bumps[case.bump].paths(v).unwrap();
        let what = format!("{name} case {}", case.index);
        check(&plant, &paths, case.speed_kmh / 3.6, &settings, &what);
        checked += 1;
    }
    assert!(checked > 0);
}

#[test]
fn paper_study_matches_plain_stepping() {
    // With its scale: the weighing errors, d_class of every class and the DLCs too.
    assert!(study("paper.toml").settings.scale.is_some());
    check_study("paper.toml", 1);
}

#[test]
fn time_series_match_plain_stepping() {
    // Every sample of every output and road input, and the weighing curves.
    check_study_with("paper.toml", 1, true);
    check_study_with("bumps.toml", 1, true);
}

#[test]
fn paper_study_without_scale_matches_plain_stepping() {
    let s = study("paper.toml");
    let settings = Settings {
        scale: None,
        keep_series: false,
        ..s.settings.clone()
    };
    for case in s.cases() {
        let v = &s.vehicles[case.vehicle];
        let plant = Plant::new(
            v.with_payload(s.loads[case.load].payload.kg(v)),
            settings.dt,
        )
        .unwrap();
        let paths = s.bumps[case.bump].paths(v).unwrap();
        check(
            &plant,
            &paths,
            case.speed_kmh / 3.6,
            &settings,
            "paper without scale",
        );
    }
}

#[test]
fn sweep_study_matches_plain_stepping() {
    check_study("sweep.toml", 1);
}

#[test]
fn grid_study_matches_plain_stepping() {
    check_study("grid.toml", 11);
}

#[test]
fn damping_bump_optimize_and_sensitivity_studies_match_plain_stepping() {
    for name in [
        "damping.toml",
        "bumps.toml",
        "optimize.toml",
        "sensitivity.toml",
    ] {
        check_study(name, 1);
    }
}

#[test]
fn other_vehicles_match_plain_stepping() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/vehicles");
    for file in ["truck_4x2.toml", "truck_8x4.toml"] {
        let v: Vehicle = load_vehicle(&dir.join(file)).unwrap();
        for fraction in [0.0, 1.0] {
            let kg = fraction * v.payload_bay.rated;
            let plant = Plant::new(v.with_payload(kg), 1e-3).unwrap();
            let paths = vec![type_b(); plant.vehicle.n_axles()];
            for kmh in [1.8, 4.0, 7.0, 15.0] {
                let what = format!("{file} payload {kg} kg");
                check(&plant, &paths, kmh / 3.6, &common::linear(), &what);
            }
        }
    }
}

#[test]
fn every_criterion_band_and_step_matches_plain_stepping() {
    let v = sx3255dr434c().with_payload(12_500.0);
    for dt in [2.5e-4, 1e-3, 4e-3] {
        let plant = Plant::new(v.clone(), dt).unwrap();
        let paths = vec![type_b(); 3];
        for epsilon in [0.01, 0.05, 0.2] {
            for criterion in [Signal::BodyAcc, Signal::PitchAcc, Signal::AxleAcc(0)] {
                let s = Settings {
                    dt,
                    epsilon,
                    criterion,
                    ..common::linear()
                };
                let what = format!("dt {dt}, ε {epsilon}, {}", criterion.name());
                check(&plant, &paths, 7.0 / 3.6, &s, &what);
            }
        }
    }
}

#[test]
fn damped_tandem_matches_plain_stepping() {
    // With tandem damping every mode decays, so every signal settles and every decay time goes
    // through the backward search.
    let mut v = sx3255dr434c().with_payload(12_500.0);
    for s in &mut v.suspensions {
        s.damping = s.damping.max(20e3);
    }
    let plant = Plant::new(v, 1e-3).unwrap();
    let paths = vec![type_b(); 3];
    for kmh in [1.0, 1.8, 3.6, 5.4, 7.0, 10.0, 20.0] {
        check(
            &plant,
            &paths,
            kmh / 3.6,
            &common::linear(),
            "damped tandem",
        );
    }
}

proptest::proptest! {
    // Fixed seed: CI sees the same vehicles on every run.
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: 48,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x0fa5_7ba7),
        ..proptest::prelude::ProptestConfig::default()
    })]

    /// Random vehicles (every mass, stiffness and damping of the 6x4 scaled by 0.3 to 3, and in
    /// half of them all damping ten times heavier, so that some modes are overdamped and real),
    /// random arcs
    /// under point or rolling contact, speeds, steps and bands: the fast path stays within 1e-9
    /// of plain stepping, or the modal form is refused and the case is stepped plainly.
    #[test]
    fn random_vehicles_and_bumps_match_plain_stepping(
        scale in proptest::collection::vec(0.3f64..3.0, 12),
        tyre_damping in 0.0f64..6e3,
        heavy in proptest::bool::ANY,
        height in 0.02f64..0.08,
        width in 0.3f64..0.6,
        rolling in proptest::bool::ANY,
        kmh in 1.0f64..25.0,
        dt in 2e-4f64..3e-3,
        epsilon in 0.02f64..0.2,
        payload in 0.0f64..1.0,
    ) {
        // Heavy damping makes some modes overdamped, with real eigenvalues.
        let damping = if heavy { 10.0 } else { 1.0 };
        let mut v = sx3255dr434c();
        v.bodies[0].mass *= scale[0];
        v.bodies[0].pitch_inertia *= scale[1];
        for (i, a) in v.axles.iter_mut().enumerate() {
            a.mass *= scale[2 + i];
            a.tyre_stiffness *= scale[5 + i];
            a.tyre_damping = tyre_damping * scale[8 + i % 2] * damping;
        }
        for (j, s) in v.suspensions.iter_mut().enumerate() {
            s.stiffness *= scale[10 + j % 2];
            s.damping = s.damping.max(2e3) * scale[2 + j] * damping;
        }
        let v = v.with_payload(payload * v.payload_bay.rated);
        let contact = if rolling {
            speedbump::road::Contact::Rolling { radius: 0.53 }
        } else {
            speedbump::road::Contact::Point
        };
        let path = RoadPath::new(speedbump::road::Profile::Arc { height, width }, contact).unwrap();
        let settings = Settings { dt, epsilon, ..common::linear() };
        let plant = Plant::new(v, dt).unwrap();
        let paths = vec![path; plant.vehicle.n_axles()];
        let mut ws = Workspace::default();
        let fast = run_case(&plant, &paths, kmh / 3.6, &settings, &mut ws);
        let plain = run_case_stepped(&plant, &paths, kmh / 3.6, &settings, &mut ws);
        if let Err(e) = compare(&fast, &plain) {
            proptest::prop_assert!(false, "{kmh:.3} km/h, dt {dt}: {e}");
        }
    }
}
