//! Calibration of vehicle parameters to measurements: recovery of known parameters from
//! synthetic data made by the model itself with noise added, target figures, the shipped paper
//! calibration, finite penalties, and bad calibration files rejected with the key named.

mod common;
use common::*;

use std::fmt::Write as _;
use std::path::PathBuf;

use speedbump::model::Signal;
use speedbump::optimize::calibrate::{
    Calibration, INVALID_RESIDUAL, evaluate, load_calibration, run_calibration,
    run_calibration_with,
};
use speedbump::report::calibration::summary;
use speedbump::report::write_calibration;
use speedbump::road::{Contact, Profile, RoadPath};
use speedbump::run::Par;
use speedbump::sim::{Plant, Settings, Workspace, run_case};
use speedbump::study::{StudyError, load_vehicle};

/// Test time step: half the default is enough for a fit against data made at the same step,
/// and keeps the tests fast.
const DT: f64 = 2e-3;

/// The preset file's vehicle with `overrides` set, laden with its rated payload.
fn laden_preset(overrides: &[(&str, f64)]) -> Plant {
    let mut v = load_vehicle(&preset_file()).expect("preset");
    for (path, value) in overrides {
        v.set(path, *value).expect("path");
    }
    let rated = v.payload_bay.rated;
    Plant::new(v.with_payload(rated), DT).expect("valid vehicle")
}

fn type_b_paths() -> Vec<RoadPath> {
    let arc = Profile::Arc {
        height: 0.05,
        width: 0.38,
    };
    vec![RoadPath::new(arc, Contact::Point).expect("type B"); 3]
}

/// splitmix64 (Steele, Lea & Flood 2014): a tiny seeded generator, so the noise is the same on
/// every machine.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal, Box–Muller.
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// A synthetic rig measurement: the body acceleration of the laden preset over type B at
/// `speed_kmh` with `overrides`, sampled at 100 Hz from t = 0 to the end of the simulation, plus
/// Gaussian noise of standard deviation `noise` times the peak. Returns the CSV text and the
/// noise standard deviation.
fn synthetic_body_csv(overrides: &[(&str, f64)], speed_kmh: f64, noise: f64, seed: u64) -> String {
    let plant = laden_preset(overrides);
    let settings = Settings {
        dt: DT,
        keep_series: true,
        ..Settings::default()
    };
    let r = run_case(
        &plant,
        &type_b_paths(),
        speed_kmh / 3.6,
        &settings,
        &mut Workspace::default(),
    );
    let series = r.series.expect("kept");
    let row = plant.outputs.row(Signal::BodyAcc).expect("body row");
    let y = &series.outputs[row];
    let peak = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut rng = SplitMix64(seed);
    let mut csv = "t_s,body\n".to_owned();
    for (k, (&t, &v)) in series.time.iter().zip(y).enumerate() {
        // Every fifth sample of the 2 ms step: 100 Hz, a rig's usual rate.
        if t >= 0.0 && k % 5 == 0 {
            let _ = writeln!(csv, "{t},{}", v + noise * peak * rng.normal());
        }
    }
    csv
}

/// A calibration folder in a temporary directory: `cal.toml` with `body` after a header that
/// names the preset, and any extra files.
fn calibration_dir(body: &str, files: &[(&str, &str)]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("tempdir");
    for (name, text) in files {
        std::fs::write(dir.path().join(name), text).expect("write");
    }
    let text = format!(
        "name = \"t\"\nvehicle = '{}'\npayload_fraction = 1.0\n{body}",
        preset_file().display()
    );
    let path = dir.path().join("cal.toml");
    std::fs::write(&path, text).expect("write");
    (dir, path)
}

fn load(body: &str, files: &[(&str, &str)]) -> (tempfile::TempDir, Calibration) {
    let (dir, path) = calibration_dir(body, files);
    let c = load_calibration(&path).unwrap_or_else(|e| panic!("{e}"));
    (dir, c)
}

/// The bump and settings the synthetic data are made with: type B under point contact, as
/// [`type_b_paths`], and the default (unilateral) tyres.
const TYPE_B: &str = r#"
[bump]
kind = "arc"
height = 0.05
width = 0.38
contact = "point"
[settings]
dt = 0.002
"#;

/// Recovery of one parameter from a noisy series. The data are the model's own body
/// acceleration at tandem.damping = 22 kN·s/m plus Gaussian noise of σ = 2 % of the peak, 999
/// samples at 100 Hz, point contact and the preset's damped unilateral tyres. The least-squares
/// estimate's standard error is σ/‖∂y/∂c‖ (y at the samples); over seeds 1 to 11 the errors had
/// a spread of 0.56 % and a mean of −0.31 %, within the spread of no bias (noise-free data give
/// the truth to 1.2e-6). A 2 % tolerance is over 3 spreads from that mean, while a fit on the
/// wrong plateau, or one stopped at the scan (cells of 1.9 kN·s/m, 8.5 % of the truth), fails
/// it.
#[test]
fn recovers_tandem_damping_from_a_noisy_series() {
    let truth = 22e3;
    let csv = synthetic_body_csv(&[("tandem.damping", truth)], 5.4, 0.02, 1);
    let (_dir, c) = load(
        &format!(
            r#"{TYPE_B}
[[parameter]]
path = "tandem.damping"
min = 5e3
max = 80e3
[[measured]]
file = "rig.csv"
speed_kmh = 5.4
"#
        ),
        &[("rig.csv", &csv)],
    );
    let r = run_calibration(&c).unwrap();
    let fitted = r.parameters[0].value;
    assert!(
        (fitted - truth).abs() / truth < 0.02,
        "fitted {fitted}, truth {truth}\n{}",
        summary(&r)
    );
    // Noise of 2 % of the peak over a signal whose RMS is a fraction of its peak: the residual
    // RMS is that noise over the RMS, and the fit explains nearly all of the signal.
    let s = &r.fit.series[0];
    assert!(s.r_squared.expect("simulated") > 0.95, "{}", summary(&r));
    assert!(r.fit.cost < r.nominal.cost, "{}", summary(&r));
    assert!(r.fit.cost.is_finite() && r.evaluations > r.scan_evaluations);
}

/// Recovery of two parameters at once, tandem and front damping, from one noisy series (as
/// above, σ = 2 % of the peak). The front damping moves the body less than the tandem's (the
/// front axle carries 7 of the 25 t) and the two are partly correlated, so the standard errors
/// from the Fisher information are 0.46 % (tandem) and 0.78 % (front). A 3 % tolerance is 6.5
/// and 3.8 standard errors, far outside chance and well inside a scan cell (7.5 kN·s/m, a third
/// of either value); noise-free data give both to 1e-6.
#[test]
fn recovers_two_dampings_from_a_noisy_series() {
    let (tandem, front) = (22e3, 18e3);
    let csv = synthetic_body_csv(
        &[
            ("tandem.damping", tandem),
            ("front_suspension.damping", front),
        ],
        5.4,
        0.02,
        2,
    );
    let (_dir, c) = load(
        &format!(
            r#"{TYPE_B}
[[parameter]]
path = "tandem.damping"
min = 5e3
max = 80e3
[[parameter]]
path = "front_suspension.damping"
min = 5e3
max = 80e3
[[measured]]
file = "rig.csv"
speed_kmh = 5.4
signals = ["body"]
"#
        ),
        &[("rig.csv", &csv)],
    );
    let r = run_calibration(&c).unwrap();
    let v = r.values();
    assert!(
        (v[0] - tandem).abs() / tandem < 0.03 && (v[1] - front).abs() / front < 0.03,
        "fitted {v:?}, truth {tandem}, {front}\n{}",
        summary(&r)
    );
}

/// A target figure the model itself produced at tandem.damping = 40 kN·s/m (5.4 km/h, laden)
/// is met. The distance is continuous in the damping within a step of the step-like curve, so
/// an exact fit exists near 40 kN·s/m; the residual must be below 1e-4 (1 mm in 10 m), far
/// below the 0.5 % a scan point alone would leave.
#[test]
fn target_figure_made_by_the_model_is_met() {
    let plant = laden_preset(&[("tandem.damping", 40e3)]);
    let settings = Settings {
        dt: DT,
        ..Settings::default()
    };
    let d = run_case(
        &plant,
        &type_b_paths(),
        5.4 / 3.6,
        &settings,
        &mut Workspace::default(),
    )
    .required_distance
    .expect("settles");
    let (_dir, c) = load(
        &format!(
            r#"{TYPE_B}
[[parameter]]
path = "tandem.damping"
min = 5e3
max = 80e3
[[target]]
speed_kmh = 5.4
distance_m = {d}
"#
        ),
        &[],
    );
    let r = run_calibration(&c).unwrap();
    let t = &r.fit.targets[0];
    assert!(t.residual.abs() < 1e-4, "{}", summary(&r));
    // The fitted value reproduces the distance when simulated directly.
    let refit = laden_preset(&[("tandem.damping", r.parameters[0].value)]);
    let d_fit = run_case(
        &refit,
        &type_b_paths(),
        5.4 / 3.6,
        &settings,
        &mut Workspace::default(),
    )
    .required_distance
    .expect("settles");
    assert!((d_fit - d).abs() / d < 1e-4, "{d_fit} vs {d}");
    // The trend defaults to the target's speed.
    assert_eq!(r.trend.len(), 1);
    assert_eq!(r.trend[0].speed_kmh, 5.4);
}

/// The shipped calibration: the tandem damping that makes the laden preset's type-B distance
/// at 7.0 km/h equal the paper's 11.30 m. A scan of the preset (2.5 kN·s/m steps) puts 11.30 m
/// on a continuous part of the curve near 45 kN·s/m, so the target is met to 0.1 %; and, as in
/// the paper, the distance grows with speed over 1.8, 3.6, 5.4 and 7.0 km/h.
#[test]
fn shipped_paper_calibration() {
    let c = load_calibration(&studies_dir().join("calibrate_paper.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(c.name(), "calibrate_paper");
    let r = run_calibration(&c).unwrap();
    println!("{}", summary(&r));
    let t = &r.fit.targets[0];
    assert!(t.residual.abs() < 1e-3, "{}", summary(&r));
    let damping = r.parameters[0].value;
    assert!((30e3..150e3).contains(&damping), "{damping}");
    let trend: Vec<f64> = r
        .trend
        .iter()
        .map(|p| p.fitted.distance_m.clone().expect("settles"))
        .collect();
    assert_eq!(trend.len(), 4);
    assert!(trend.windows(2).all(|w| w[1] > w[0]), "{trend:?}");
    assert!((trend[3] - 11.30).abs() < 0.0113 + 1e-12, "{trend:?}");

    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().join("calibrate_paper");
    write_calibration(&c, &r, &dir).expect("written");
    let md = std::fs::read_to_string(dir.join("calibration.md")).expect("md");
    assert!(
        md.contains("tandem.damping") && md.contains("paper, measured"),
        "{md}"
    );
    let (header, rows) = read_csv(&dir.join("calibration.csv"));
    assert_eq!(header, ["path", "fitted", "min", "max", "nominal"]);
    assert_eq!(col(&header, &rows[0], "path"), "tandem.damping");
    let fitted: f64 = col(&header, &rows[0], "fitted").parse().expect("number");
    assert_eq!(fitted, damping);
    assert!(dir.join("plots/calibration_fit.png").is_file());
    assert!(dir.join("calibration.toml").is_file());
}

/// Sequential and parallel scans give the same fit, to the bit.
#[test]
fn sequential_and_parallel_fits_are_identical() {
    let (_dir, c) = load(
        &format!(
            r#"{TYPE_B}
[[parameter]]
path = "tandem.damping"
min = 5e3
max = 80e3
[[target]]
speed_kmh = 3.6
distance_m = 10.0
[solver]
scan = 9
max_iters = 30
"#
        ),
        &[],
    );
    let a = run_calibration_with(&c, Par::Seq).unwrap();
    let b = run_calibration_with(&c, Par::Threads(3)).unwrap();
    assert_eq!(a.values(), b.values());
    assert_eq!(a.fit, b.fit);
    assert_eq!(a.evaluations, b.evaluations);
}

/// A parameter set that makes the vehicle invalid (a negative spring) costs a finite penalty,
/// never NaN or infinity, and a fit whose box reaches into such sets still lands on a valid one.
#[test]
fn penalty_is_finite_for_an_invalid_vehicle() {
    let csv = synthetic_body_csv(&[], 5.4, 0.0, 3);
    let (_dir, c) = load(
        &format!(
            r#"{TYPE_B}
[[parameter]]
path = "tandem.stiffness"
min = -1e6
max = 5e6
[[target]]
speed_kmh = 5.4
distance_m = 11.0
[[measured]]
file = "rig.csv"
speed_kmh = 5.4
[solver]
scan = 5
max_iters = 20
"#
        ),
        &[("rig.csv", &csv)],
    );
    for k in [-1e6, -1.0, 0.0] {
        let e = evaluate(&c, &[k]);
        assert!(e.invalid.is_some(), "{k}");
        assert!(e.cost.is_finite() && e.cost > 0.0, "{k}: {}", e.cost);
        assert!(e.rms.is_finite());
        assert_eq!(e.targets[0].residual, INVALID_RESIDUAL);
        assert!(e.series[0].residuals.iter().all(|r| *r == INVALID_RESIDUAL));
    }
    let valid = evaluate(&c, &[2.6e6]);
    assert!(valid.invalid.is_none() && valid.cost < evaluate(&c, &[-1.0]).cost);
    let r = run_calibration(&c).unwrap();
    assert!(r.fit.invalid.is_none(), "{}", summary(&r));
    assert!(r.parameters[0].value > 0.0 && r.fit.cost.is_finite());
}

/// Bad calibration files: each is an input error (exit code 2) whose one-line message names
/// the file, a line and the key.
#[test]
fn bad_sections_name_the_key_and_a_line() {
    let param = |path: &str, min: &str, max: &str| {
        format!(
            "{TYPE_B}\n[[parameter]]\npath = \"{path}\"\nmin = {min}\nmax = {max}\n\
             [[target]]\nspeed_kmh = 7.0\ndistance_m = 11.3\n"
        )
    };
    let csv = "t_s,body,colour\n0,0.1,1\n0.01,0.2,1\n0.02,0.1,1\n";
    let cases: Vec<(String, &str, &str)> = vec![
        (
            param("tandem.colour", "5e3", "80e3"),
            "parameter[0].path",
            "no field",
        ),
        (
            param("trailer.damping", "5e3", "80e3"),
            "parameter[0].path",
            "no element",
        ),
        (
            param("tandem.damping", "5e3", "5e3"),
            "parameter[0].min",
            "empty",
        ),
        (
            param("tandem.damping", "80e3", "5e3"),
            "parameter[0].min",
            "above",
        ),
        (
            param("tandem.damping", "5e3", "80e3") + "start = 1.0\n",
            "target[0].start",
            "unknown field",
        ),
        (
            param("tandem.damping", "5e3", "80e3").replace("speed_kmh = 7.0", "speed_kmh = 0.0"),
            "target[0].speed_kmh",
            "0 < speed",
        ),
        (
            format!("{TYPE_B}\n[[parameter]]\npath = \"tandem.damping\"\nmin = 5e3\nmax = 8e4\n"),
            "target",
            "nothing to fit",
        ),
        (
            format!(
                "{TYPE_B}\n[[parameter]]\npath = \"tandem.damping\"\nmin = 5e3\nmax = 8e4\n\
                 [[measured]]\nfile = \"rig.csv\"\nspeed_kmh = 5.4\nsignals = [\"axle9\"]\n"
            ),
            "measured[0].signals[0]",
            "not a signal",
        ),
        (
            format!(
                "{TYPE_B}\n[[parameter]]\npath = \"tandem.damping\"\nmin = 5e3\nmax = 8e4\n\
                 [[measured]]\nfile = \"rig.csv\"\nspeed_kmh = 5.4\nsignals = [\"pitch\"]\n"
            ),
            "measured[0].signals[0]",
            "not a column",
        ),
        (
            param("tandem.damping", "5e3", "80e3").replace("[settings]", "[settings]\nsize = 1"),
            "settings.size",
            "unknown field",
        ),
    ];
    for (body, key, words) in &cases {
        let (_dir, path) = calibration_dir(body, &[("rig.csv", csv)]);
        let e = match load_calibration(&path) {
            Err(StudyError::Input(e)) => e,
            Err(other) => panic!("{key}: not an input error: {other}"),
            Ok(_) => panic!("{key}: accepted"),
        };
        let text = e.to_string();
        assert_eq!(e.key.to_string(), *key, "{text}");
        assert!(text.contains(&format!("key `{key}`")), "{text}");
        assert!(text.contains(words), "{key}: {text}");
        assert!(e.line.is_some(), "{text}");
        assert!(text.starts_with(&format!("{}:", path.display())), "{text}");
    }

    // A column of the measured CSV that is not a signal: the CSV and its header line are named,
    // with the key of the file that brought it in.
    let (_dir, path) = calibration_dir(
        &format!(
            "{TYPE_B}\n[[parameter]]\npath = \"tandem.damping\"\nmin = 5e3\nmax = 8e4\n\
             [[measured]]\nfile = \"rig.csv\"\nspeed_kmh = 5.4\n"
        ),
        &[("rig.csv", csv)],
    );
    let Err(StudyError::Input(e)) = load_calibration(&path) else {
        panic!("accepted an unknown column");
    };
    assert_eq!(e.key.to_string(), "measured[0].file");
    assert!(e.file.ends_with("rig.csv") && e.line == Some(1), "{e}");
    assert!(e.message.contains("`colour`"), "{e}");
}
