//! End-to-end: the binary on study files written into a temporary folder.

mod common;
use common::*;

use std::path::{Path, PathBuf};

/// The CLI on `studies/paper.toml` writes `results/paper/summary.csv` with the docs/physics.md
/// section 8 columns; the paper's trend holds (distance grows with speed in each load state), and
/// each distance is v·t_s of the body's decay time.
#[test]
fn paper_study_end_to_end() {
    let dir = workdir();
    let out = run_in(dir.path(), ["study", "studies/paper.toml"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    // Exit 0 although four cases are flagged (tandem lift-off at 5.4 and 7.0 km/h under point
    // contact): the run completed and wrote its results, and the flags are in them.
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("wrote results/paper\n"), "{stdout}");
    for f in ["summary.csv", "summary.parquet", "study.toml"] {
        assert!(dir.path().join("results/paper").join(f).is_file(), "{f}");
    }
    let (header, rows) = read_csv(&dir.path().join("results/paper/summary.csv"));
    for c in [
        "case",
        "vehicle",
        "load",
        "payload_kg",
        "speed_kmh",
        "bump",
        "bump_height_m",
        "bump_width_m",
        "critical_speed_kmh",
        "jumps",
        "lift_off",
        "peak_acc_body_ms2",
        "peak_acc_pitch_rads2",
        "peak_acc_axle1_ms2",
        "peak_acc_axle2_ms2",
        "peak_acc_axle3_ms2",
        "decay_body_s",
        "decay_pitch_s",
        "decay_axle1_s",
        "decay_axle2_s",
        "decay_axle3_s",
        "required_distance_m",
        "outcome",
        "model",
        "contact",
        "tyre",
        "decay_definition",
        "required_distance_crossing_m",
        "required_distance_envelope_m",
        "airborne_s_axle2",
        "peak_tyre_force_axle2_n",
    ] {
        assert!(header.iter().any(|h| h == c), "missing column {c}");
    }
    // 2 loads × 2 models × 4 speeds, the model varying slower than the speed.
    assert_eq!(rows.len(), 16);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(col(&header, r, "case"), i.to_string());
        let paper = (i / 4) % 2 == 0;
        let v: f64 = col(&header, r, "speed_kmh").parse().unwrap();
        let t: f64 = col(&header, r, "decay_body_s").parse().unwrap();
        let d: f64 = col(&header, r, "required_distance_m").parse().unwrap();
        assert!((d - v / 3.6 * t).abs() < 1e-9 * d);
        // The study keeps the paper's decay definition.
        assert_eq!(col(&header, r, "decay_definition"), "crossing");
        let crossing: f64 = col(&header, r, "required_distance_crossing_m")
            .parse()
            .unwrap();
        let envelope: f64 = col(&header, r, "required_distance_envelope_m")
            .parse()
            .unwrap();
        assert_eq!(crossing, d);
        assert!(envelope >= crossing, "case {i}: {envelope} < {crossing}");
        let vc: f64 = col(&header, r, "critical_speed_kmh").parse().unwrap();
        assert_eq!(col(&header, r, "jumps"), "false");
        assert_eq!(col(&header, r, "bump"), "arc");
        if paper {
            assert_eq!(col(&header, r, "model"), "paper");
            assert_eq!(col(&header, r, "contact"), "point");
            assert_eq!(col(&header, r, "tyre"), "linear");
            // Type B's critical speed, sqrt(g·r) with r = 0.386 m: 7.0 km/h (docs/physics.md
            // section 2).
            assert!((vc - 7.0).abs() < 0.01, "{vc}");
            // With ct = 0 the tandem's anti-phase mode never decays: empty, never a number.
            assert_eq!(col(&header, r, "decay_axle2_s"), "");
            assert_eq!(col(&header, r, "decay_axle3_s"), "");
        } else {
            assert_eq!(col(&header, r, "model"), "realistic");
            assert_eq!(col(&header, r, "contact"), "envelope");
            assert_eq!(col(&header, r, "tyre"), "unilateral");
            // The cam swallows the crest: the effective road is flatter than the arc, so its
            // critical speed is above the profile's.
            assert!(vc > 7.5, "{vc}");
            // Damped tyres: every signal settles, and every speed has a valid answer.
            for s in ["decay_axle2_s", "decay_axle3_s"] {
                assert!(col(&header, r, s).parse::<f64>().is_ok(), "case {i} {s}");
            }
            assert_eq!(col(&header, r, "outcome"), "ok", "case {i}");
        }
    }
    // As in the paper, the distance grows with speed: by the crossing under the paper's model,
    // and by the envelope (which has no staircase) under the realistic one.
    for load in ["unladen", "laden"] {
        for (model, column) in [
            ("paper", "required_distance_m"),
            ("realistic", "required_distance_envelope_m"),
        ] {
            let d: Vec<f64> = rows
                .iter()
                .filter(|r| col(&header, r, "load") == load && col(&header, r, "model") == model)
                .map(|r| col(&header, r, column).parse().unwrap())
                .collect();
            assert_eq!(d.len(), 4);
            assert!(d.windows(2).all(|w| w[1] > w[0]), "{load}, {model}: {d:?}");
        }
    }
}

struct Broken {
    /// File under the work dir to rewrite, and the text replacement to make.
    file: &'static str,
    from: &'static str,
    to: &'static str,
    /// What the message must name.
    key: &'static str,
    line: usize,
    hint: &'static str,
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

/// Runs `args` in `dir`, which must be refused as an input error: exit code 2 and no results
/// folder. Returns the error output for the caller's own checks.
fn refused<const N: usize>(dir: &Path, args: [&str; N]) -> String {
    let out = run_in(dir, args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        !dir.join("results").exists(),
        "results written despite the error: {err}"
    );
    err
}

fn assert_rejected(b: &Broken) {
    let dir = workdir();
    let path: PathBuf = dir.path().join(b.file);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(b.from), "{} has no `{}`", b.file, b.from);
    std::fs::write(&path, text.replacen(b.from, b.to, 1)).unwrap();
    let err = refused(dir.path(), ["study", "studies/paper.toml"]);
    let file_name = Path::new(b.file).file_name().unwrap().to_string_lossy();
    let loc = format!("{file_name}:{}:", b.line);
    assert!(err.contains(&loc), "expected `{loc}` in: {err}");
    assert!(
        err.contains(&format!("`{}`", b.key)),
        "expected key `{}` in: {err}",
        b.key
    );
    assert!(err.contains(b.hint), "expected `{}` in: {err}", b.hint);
}

/// Bad values in study and vehicle files: each gives exit code 2, names file, line and key and
/// the valid range, and writes nothing under results/.
#[test]
fn bad_inputs_are_rejected_with_file_line_key_and_range() {
    let study = shipped("paper.toml");
    let vehicle = shipped("vehicles/sx3255dr434c.toml");
    let cases = [
        Broken {
            file: "studies/vehicles/sx3255dr434c.toml",
            from: "mass = 9650.0",
            to: "mass = 0.0",
            key: "body.mass",
            line: line_of(&vehicle, "mass = 9650.0"),
            hint: "> 0",
        },
        Broken {
            file: "studies/vehicles/sx3255dr434c.toml",
            from: "stiffness = 2.6e6",
            to: "stiffness = -2.6e6",
            key: "suspension[1].stiffness",
            line: line_of(&vehicle, "stiffness = 2.6e6"),
            hint: "> 0",
        },
        Broken {
            file: "studies/vehicles/sx3255dr434c.toml",
            from: "x = 5.70",
            to: "x = 4.0",
            key: "axle[2].x",
            line: line_of(&vehicle, "x = 5.70"),
            hint: "front to rear",
        },
        Broken {
            file: "studies/paper.toml",
            from: "height = 0.05 ",
            to: "height = 0.25 ",
            key: "bump[0].height",
            line: line_of(&study, "height = 0.05"),
            hint: "width/2",
        },
        Broken {
            file: "studies/paper.toml",
            from: "[1.8, 3.6,",
            to: "[1.8, -3.6,",
            key: "speeds_kmh[1]",
            line: line_of(&study, "speeds_kmh"),
            hint: "0 < speed",
        },
        Broken {
            file: "studies/paper.toml",
            from: "height = 0.05 ",
            to: "heigth = 0.05 ",
            key: "bump[0].heigth",
            line: line_of(&study, "height = 0.05"),
            hint: "unknown field",
        },
        Broken {
            file: "studies/paper.toml",
            from: "width = 0.38 ",
            to: "# width = 0.38 ",
            key: "bump[0].width",
            line: line_of(&study, "[[bump]]"),
            hint: "needs `width`",
        },
        Broken {
            file: "studies/paper.toml",
            from: "epsilon = 0.05",
            to: "epsilon = \"5 %\"",
            key: "settings.epsilon",
            line: line_of(&study, "epsilon = 0.05"),
            hint: "invalid type",
        },
        Broken {
            file: "studies/vehicles/sx3255dr434c.toml",
            from: "pitch_inertia = 29550.0",
            to: "# pitch_inertia = 29550.0",
            key: "body.pitch_inertia",
            line: line_of(&vehicle, "[body]"),
            hint: "missing field",
        },
    ];
    for b in &cases {
        assert_rejected(b);
    }
}

/// A missing vehicle file is an input error naming the study's key.
#[test]
fn missing_vehicle_file_is_an_input_error() {
    let dir = workdir();
    std::fs::remove_file(dir.path().join("studies/vehicles/sx3255dr434c.toml")).unwrap();
    let err = refused(dir.path(), ["study", "studies/paper.toml"]);
    assert!(
        err.contains("paper.toml:") && err.contains("`vehicles[0]`"),
        "{err}"
    );
}

/// A study file that does not exist: exit 2, the file named, the system's reason said once.
#[test]
fn missing_study_file_names_the_file_and_its_reason_once() {
    let dir = workdir();
    let err = refused(dir.path(), ["study", "studies/nope.toml"]);
    assert!(err.contains("cannot read studies/nope.toml"), "{err}");
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
}

/// The README's main command exits 0 on the paper study, whose four flagged cases are data (in
/// the table and the summary line), so `cargo run` does not report a failure; `--strict` gives
/// scripts exit 1 for them, with the same results written.
#[test]
fn flagged_cases_exit_0_and_1_under_strict() {
    let dir = workdir();
    let out = run_in(dir.path(), ["study", "studies/paper.toml", "--quiet"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Under the paper's model the tandem lifts off at 5.4 and 7.0 km/h, unladen and laden: cases
    // 2, 3, 10 and 11. The realistic model's tyres may leave the road: never flagged.
    assert!(
        stdout.contains("16 cases, 4 flagged (4 lift_off); valid cases need"),
        "{stdout}"
    );
    assert!(!stdout.contains("failed"), "{stdout}");
    let csv = dir.path().join("results/paper/summary.csv");
    let relaxed = std::fs::read(&csv).unwrap();
    std::fs::remove_dir_all(dir.path().join("results")).unwrap();

    let out = run_in(
        dir.path(),
        ["study", "studies/paper.toml", "--quiet", "--strict"],
    );
    let strict_stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{strict_stdout}");
    assert_eq!(strict_stdout, stdout);
    assert_eq!(std::fs::read(&csv).unwrap(), relaxed);

    // A study without flagged cases exits 0 under --strict: both load states and both models at
    // 1.8 and 3.6 km/h.
    let path = dir.path().join("studies/paper.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replace("[1.8, 3.6, 5.4, 7.0]", "[1.8, 3.6]")).unwrap();
    let out = run_in(
        dir.path(),
        ["study", "studies/paper.toml", "-q", "--strict"],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("8 cases, 0 flagged; "), "{stdout}");

    // Above type B's critical speed of 7.0 km/h every case of the paper's model jumps, outside
    // it; the realistic model's wheels leave the crest and land, a simulated event.
    std::fs::write(&path, text.replace("[1.8, 3.6, 5.4, 7.0]", "[10.0, 12.0]")).unwrap();
    let out = run_in(dir.path(), ["study", "studies/paper.toml", "-q"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains("8 cases, 4 flagged (4 jumps); valid cases need"),
        "{stdout}"
    );
    // With both models on the paper's assumptions, no valid distance is left.
    let paper_only = text
        .replace("[1.8, 3.6, 5.4, 7.0]", "[10.0, 12.0]")
        .replace(
            "name = \"realistic\"",
            "name = \"realistic\"\ntyre_damping = 0.0",
        );
    let paper_only = paper_only.replace(
        "contact = \"envelope\"\ntyre = \"unilateral\"",
        "contact = \"point\"\ntyre = \"linear\"",
    );
    std::fs::write(&path, paper_only).unwrap();
    let out = run_in(dir.path(), ["study", "studies/paper.toml", "-q"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("8 cases, 8 flagged (8 jumps); no case gave a distance\n"),
        "{stdout}"
    );
}

#[test]
fn modes_prints_frequencies_and_static_loads() {
    let dir = workdir();
    let out = run_in(dir.path(), ["modes", "studies/vehicles/sx3255dr434c.toml"]);
    assert_eq!(out.status.code(), Some(0));
    let s = String::from_utf8_lossy(&out.stdout);
    // The tandem's anti-phase mode, each axle alone on its tyre: f_n = sqrt(kt/m)/2π =
    // sqrt(3.5e6/1100)/2π = 8.978 Hz, and ζ = ct/(2·sqrt(kt·m)) = 3e3/(2·sqrt(3.5e6·1100)) =
    // 0.0242 with the vehicle file's tyre damping.
    assert!(s.contains("8.978    0.0242"), "{s}");
    assert!(s.contains("7000.1 kg"), "{s}");
    let out = run_in(dir.path(), ["modes", "studies/paper.toml"]);
    assert_eq!(out.status.code(), Some(0));
    let s = String::from_utf8_lossy(&out.stdout);
    // The study's two models have different tyres: each load state twice, the paper's (ct = 0)
    // leaving the anti-phase mode undamped.
    for block in [
        "unladen, tyres of model paper",
        "unladen, tyres of model realistic",
        "laden, tyres of model paper",
        "laden, tyres of model realistic",
    ] {
        assert!(s.contains(block), "{block}: {s}");
    }
    assert!(s.contains("undamped") && s.contains("0.0242"), "{s}");
}

#[test]
fn every_command_has_help() {
    for args in [
        vec!["--help"],
        vec!["study", "--help"],
        vec!["modes", "--help"],
    ] {
        let out = bin().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
}

/// Every profile kind runs from a study file, including a polyline read from CSV.
#[test]
fn bump_kinds_study_runs_every_profile() {
    let dir = workdir();
    let out = run_in(dir.path(), ["study", "studies/bumps.toml", "-q"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = read_csv(&dir.path().join("results/bumps/summary.csv"));
    assert_eq!(rows.len(), 16);
    let kinds: Vec<&str> = rows.iter().map(|r| col(&header, r, "bump")).collect();
    for k in ["arc", "cosine", "trapezoid", "polyline"] {
        assert_eq!(kinds.iter().filter(|x| **x == k).count(), 4, "{k}");
    }
    let poly = rows
        .iter()
        .find(|r| col(&header, r, "bump") == "polyline")
        .unwrap();
    // The CSV's last point is at 0.650 m and its highest at 0.050 m.
    assert_eq!(col(&header, poly, "bump_width_m"), "0.65");
    assert_eq!(col(&header, poly, "bump_height_m"), "0.05");
    assert_eq!(col(&header, poly, "contact"), "rolling");
}

/// A bad point in a polyline CSV is reported against the CSV file and its line.
#[test]
fn bad_polyline_point_names_the_csv_line() {
    let dir = workdir();
    let csv = dir.path().join("studies/bumps/measured_hump.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(&csv, text.replacen("0.150,0.034", "0.090,0.034", 1)).unwrap();
    let err = refused(dir.path(), ["study", "studies/bumps.toml"]);
    // Line 5 of the file (header on line 1) holds the point that breaks the order of s.
    assert!(err.contains("measured_hump.csv:5:"), "{err}");
    assert!(err.contains("`bump[3].file`"), "{err}");
}

/// Bad sweeps (ranges, `zip` groups, overrides): exit code 2, file, line and key, no results
/// folder.
#[test]
fn bad_sweeps_are_rejected_with_file_line_and_key() {
    let study = shipped("paper.toml");
    let speeds = "[1.8, 3.6, 5.4, 7.0]";
    let speeds_line = line_of(&study, "speeds_kmh");
    let cases = [
        Broken {
            file: "studies/paper.toml",
            from: speeds,
            to: "[]",
            key: "speeds_kmh",
            line: speeds_line,
            hint: "empty",
        },
        Broken {
            file: "studies/paper.toml",
            from: speeds,
            to: "{ from = 1.8, to = 7.0, step = 0.0 }",
            key: "speeds_kmh.step",
            line: speeds_line,
            hint: "non-zero",
        },
        Broken {
            file: "studies/paper.toml",
            from: speeds,
            to: "{ from = 7.0, to = 1.8, step = 0.4 }",
            key: "speeds_kmh.step",
            line: speeds_line,
            hint: "point from",
        },
        Broken {
            file: "studies/paper.toml",
            from: speeds,
            to: "{ from = 1.0, to = 7.0, n = 100000 }\n[overrides]\nbody.mass = [9e3, 9.2e3, 9.4e3, 9.6e3, 9.8e3, 1e4]\n",
            key: "speeds_kmh",
            line: speeds_line,
            hint: "--force",
        },
        Broken {
            file: "studies/paper.toml",
            from: "height = 0.05 ",
            to: "height = [0.04, 0.05]\nzip = [\"height\", \"width\"]\n",
            key: "bump[0].zip",
            line: line_of(&study, "height = 0.05") + 1,
            hint: "equal lengths",
        },
        Broken {
            // A top-level key left out: the key alone, not the first key of the file before it.
            file: "studies/paper.toml",
            from: "name = \"paper\"\n",
            to: "",
            key: "name",
            line: 1,
            hint: "missing field `name`",
        },
        Broken {
            file: "studies/paper.toml",
            from: "[[load]]",
            to: "[overrides]\n\"tandem.damping\" = [1.0, 2.0]\ntandem.damping = 3.0\n\n[[load]]",
            // The line of the table: the message names the path given twice.
            key: "overrides",
            line: line_of(&study, "[[load]]"),
            hint: "`tandem.damping` is given twice",
        },
        Broken {
            file: "studies/paper.toml",
            from: "[[load]]",
            to: "[overrides]\ntandme.damping = [1.0, 2.0]\n\n[[load]]",
            key: "overrides.tandme.damping",
            line: line_of(&study, "[[load]]") + 1,
            hint: "no element `tandme`",
        },
        Broken {
            file: "studies/paper.toml",
            from: speeds,
            to: "\"fast\"",
            key: "speeds_kmh",
            line: speeds_line,
            hint: "a range",
        },
    ];
    for b in &cases {
        assert_rejected(b);
    }
}

/// The case limit gives way to --force; `check` counts without running.
#[test]
fn check_counts_cases_and_force_lifts_the_limit() {
    let dir = workdir();
    let path = dir.path().join("studies/paper.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replace("[1.8, 3.6, 5.4, 7.0]", "{ from = 1.0, to = 7.0, n = 100000 }\n[overrides]\nbody.mass = [9e3, 9.2e3, 9.4e3, 9.6e3, 9.8e3, 1e4]\n")).unwrap();
    let out = run_in(dir.path(), ["check", "studies/paper.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let out = run_in(dir.path(), ["check", "--force", "studies/paper.toml"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 6 vehicle variants × 2 loads × 2 models × 1 bump × 100 000 speeds.
    assert!(String::from_utf8_lossy(&out.stdout).contains("2400000 cases"));
    assert!(!dir.path().join("results").exists());
}

/// A study of one case says so in the singular, in `check` and in the run's summary line:
/// "1 case", "1 vehicle variant", "time series kept for case 0".
#[test]
fn one_case_reads_in_the_singular() {
    let dir = tempfile::tempdir().unwrap();
    let file = crossings_file(dir.path(), "one", 2, "[output]\nseries_cases = [0]\n");
    let text = std::fs::read_to_string(&file).unwrap();
    // Only the laden load state, at one speed: one case.
    let one = text
        .replacen("[[load]]\nname = \"empty\"\npayload = 0.0\n", "", 1)
        .replacen("{ from = 1.8, to = 7.0, n = 2 }", "7.0", 1);
    std::fs::write(&file, one).unwrap();
    let check = run_in(dir.path(), ["check", "one.toml"]);
    let stdout = String::from_utf8_lossy(&check.stdout);
    assert!(
        stdout.contains("1 case = 1 vehicle variant × 1 load state × 1 model × 1 bump × 1 speed"),
        "{stdout}"
    );
    assert!(stdout.contains("time series kept for case 0\n"), "{stdout}");
    let run = run_in(dir.path(), ["study", "one.toml", "--out", "out"]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("\n1 case, 0 flagged; "), "{stdout}");
}

/// A polyline file that is not there names the study's key.
#[test]
fn missing_polyline_file_is_an_input_error() {
    let dir = workdir();
    std::fs::remove_file(dir.path().join("studies/bumps/measured_hump.csv")).unwrap();
    let err = refused(dir.path(), ["study", "studies/bumps.toml"]);
    assert!(
        err.contains("bumps.toml:") && err.contains("`bump[3].file`"),
        "{err}"
    );
}

/// `speedbump calibrate` (docs/physics.md section C) on the shipped file meets the paper's
/// 11.30 m, and a bad parameter path is an input error naming its key.
#[test]
fn calibrate_command_fits_and_rejects_bad_files() {
    let dir = workdir();
    let out = run_in(dir.path(), ["calibrate", "studies/calibrate_paper.toml"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("tandem.damping"), "{stdout}");
    for f in [
        "calibration.md",
        "calibration.csv",
        "plots/calibration_fit.png",
    ] {
        assert!(
            dir.path().join("results/calibrate_paper").join(f).is_file(),
            "{f}"
        );
    }
    let path = dir.path().join("studies/calibrate_paper.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(
        &path,
        text.replacen("\"tandem.damping\"", "\"tandem.dampng\"", 1),
    )
    .unwrap();
    std::fs::remove_dir_all(dir.path().join("results")).unwrap();
    let err = refused(dir.path(), ["calibrate", "studies/calibrate_paper.toml"]);
    assert!(
        err.contains("calibrate_paper.toml:") && err.contains("parameter[0].path"),
        "{err}"
    );
}

/// `speedbump export` writes the case as plain data: consistent shapes, and the engine's own
/// accelerations, whose peak is the summary's.
#[test]
fn export_writes_the_case_for_peer_tools() {
    let dir = workdir();
    let json = dir.path().join("case.json");
    let out = bin()
        .current_dir(dir.path())
        .args([
            "export",
            "studies/paper.toml",
            "--case",
            "9",
            "--repeats",
            "2",
            "--out",
        ])
        .arg(&json)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let e: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let len = |k: &str| e[k].as_array().unwrap().len();
    assert_eq!(len("a"), 10);
    assert_eq!(e["a"][0].as_array().unwrap().len(), 10);
    assert_eq!(e["b"][0].as_array().unwrap().len(), 6);
    assert_eq!(len("c"), 5);
    assert_eq!(len("t"), len("u"));
    assert_eq!(len("t"), len("y"));
    let peak = common::exported_body_peak(&e);
    // Case 9 of the paper study: laden, the paper's model, 3.6 km/h; its body peak is 2.842 m/s²
    // (summary.csv).
    assert!((peak - 2.842).abs() < 1e-3, "{peak}");
    let out = bin()
        .current_dir(dir.path())
        .args(["export", "studies/paper.toml", "--case", "99", "--out"])
        .arg(&json)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// Regression: `settings.dt = 1e-9` was accepted, then the run aborted allocating 109 GB for one
/// case (exit 134). It is an input error at `settings.dt` naming the samples a case would store
/// and the limit, with exit code 2 and nothing written.
#[test]
fn time_step_too_small_for_memory_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "name = \"tiny\"\nvehicles = ['{}']\nspeeds_kmh = [1.8, 7.0]\n{LADEN_TYPE_B}\
         [settings]\ndt = 1e-9\n",
        preset_file().display()
    );
    std::fs::write(dir.path().join("tiny.toml"), text).unwrap();
    let err = refused(dir.path(), ["study", "tiny.toml"]);
    assert!(
        err.contains("tiny.toml:") && err.contains("`settings.dt`"),
        "{err}"
    );
    assert!(
        err.contains("1e-9 s is out of range") && err.contains("limit of 1e7"),
        "{err}"
    );
}

/// Results that cannot be written (the results folder would sit under a plain file) exit 3,
/// naming what could not be written: the machine's fault, not the input's.
#[test]
fn results_that_cannot_be_written_exit_3() {
    let dir = workdir();
    std::fs::write(dir.path().join("taken"), "a file, not a folder").unwrap();
    let out = run_in(
        dir.path(),
        ["study", "studies/paper.toml", "-q", "--out", "taken/paper"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("error: writing taken/paper"), "{err}");
}

/// Every console table keeps its columns under their titles: on the title line, the column
/// names and each speed's line, the block separators `│` stand at the same character, for a
/// two-axle truck (whose four columns are narrower than a block's title) as for a five-axle
/// tractor-semitrailer.
#[test]
fn console_tables_keep_their_columns_under_their_titles() {
    let dir = tempfile::tempdir().unwrap();
    let vehicles = studies_dir().join("vehicles");
    let text = format!(
        "name = \"columns\"\nvehicles = ['{}', '{}']\nspeeds_kmh = [3.0, 7.0]\n{LADEN_TYPE_B}\
         contact = \"point\"\n[settings]\ntyre = \"linear\"\n",
        vehicles.join("truck_4x2.toml").display(),
        vehicles.join("tractor_semitrailer.toml").display()
    );
    std::fs::write(dir.path().join("columns.toml"), text).unwrap();
    let out = run_in(dir.path(), ["study", "columns.toml", "--out", "out"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let bars = |line: &str| -> Vec<usize> {
        line.chars()
            .enumerate()
            .filter_map(|(i, c)| (c == '│').then_some(i))
            .collect()
    };
    let tables: Vec<Vec<&str>> = text
        .split("\n\n")
        .map(|t| t.lines().filter(|l| l.contains('│')).collect::<Vec<_>>())
        .filter(|t| !t.is_empty())
        .collect();
    assert_eq!(tables.len(), 2, "{text}");
    for table in tables {
        assert_eq!(table.len(), 4, "titles, names and two speeds: {table:#?}");
        let first = bars(table[0]);
        assert_eq!(first.len(), 2, "{}", table[0]);
        for line in &table[1..] {
            assert_eq!(bars(line), first, "\n{}\n{line}", table[0]);
        }
    }
}

/// A bad point of an inline polyline is reported on the point's own line, under its index.
#[test]
fn a_bad_polyline_point_names_its_own_line() {
    let dir = workdir();
    let text = r#"name = "poly"
vehicles = ["vehicles/sx3255dr434c.toml"]
speeds_kmh = [5.0]
[[load]]
name = "laden"
payload_fraction = 1.0
[[bump]]
name = "hump"
kind = "polyline"
points = [
  [0.0, 0.0],
  [0.1, -0.01],
  [0.2, 0.0],
]
"#;
    std::fs::write(dir.path().join("studies/poly.toml"), text).unwrap();
    let err = refused(dir.path(), ["study", "studies/poly.toml"]);
    let line = line_of(text, "[0.1, -0.01]");
    assert!(
        err.contains(&format!("poly.toml:{line}: key `bump[0].points[1].h`"))
            && err.contains("0 <= h"),
        "{err}"
    );
}

/// Regression: `--out` named a folder of the user's own (here the study's folder, holding the
/// study and a note), and the run replaced it whole with its results, deleting them. A run now
/// replaces only a new or empty folder or a results folder of its own: anything else, a plain
/// file included, is refused with exit code 2 before the study runs, and nothing is touched.
/// A results folder of its own (the second run of the same command) is still replaced.
#[test]
fn out_never_replaces_a_folder_that_is_not_a_results_folder() {
    let dir = workdir();
    std::fs::write(dir.path().join("studies/note.txt"), "keep").unwrap();
    std::fs::write(dir.path().join("afile"), "keep").unwrap();
    for out in ["studies", "afile"] {
        let got = bin()
            .current_dir(dir.path())
            .args(["study", "studies/paper.toml", "-q", "--out", out])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&got.stderr);
        assert_eq!(got.status.code(), Some(2), "{out}: {err}");
        assert!(err.contains(out) && err.contains("--out"), "{out}: {err}");
    }
    assert_eq!(
        std::fs::read_to_string(dir.path().join("studies/note.txt")).unwrap(),
        "keep"
    );
    assert!(dir.path().join("studies/paper.toml").is_file());
    assert_eq!(
        std::fs::read_to_string(dir.path().join("afile")).unwrap(),
        "keep"
    );
    for _ in 0..2 {
        let got = bin()
            .current_dir(dir.path())
            .args(["study", "studies/paper.toml", "-q", "--out", "mine"])
            .output()
            .unwrap();
        assert_eq!(
            got.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&got.stderr)
        );
    }
    assert!(dir.path().join("mine/summary.csv").is_file());
}

/// Regression: `modes --dt` took any number (0, -1, NaN, 1e9) and printed the same modes. It is
/// checked as a study's `settings.dt` is, `0 < dt <= 0.01` s, with exit code 2 outside.
#[test]
fn modes_dt_outside_its_range_is_refused() {
    let vehicle = preset_file();
    for dt in ["0", "-1", "NaN", "0.5"] {
        let out = bin()
            .args(["modes", vehicle.to_str().unwrap(), &format!("--dt={dt}")])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--dt {dt}: {err}");
        assert!(err.contains("0 < dt <= 0.01"), "--dt {dt}: {err}");
    }
}

/// `modes` on a study whose payload is drawn shows its one load state as what it is, the vehicle
/// empty (it read "drawn: payload 0 kg"); `export --repeats 0`, which quietly ran once, is
/// refused with exit code 2.
#[test]
fn modes_of_a_drawn_payload_and_export_repeats_say_what_they_are() {
    let dir = workdir();
    let out = bin()
        .current_dir(dir.path())
        .args(["modes", "studies/traffic.toml"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("· payload drawn, shown empty: payload 0 kg"),
        "{text}"
    );
    assert!(!text.contains("· drawn:"), "{text}");
    let json = dir.path().join("case.json");
    let out = bin()
        .current_dir(dir.path())
        .args(["export", "studies/paper.toml", "--repeats=0", "--out"])
        .arg(&json)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("repeats >= 1") && !json.exists(), "{err}");
}

/// A file of the wrong kind (a calibration file to `check`, a study file to `calibrate`, a
/// vehicle file to `check`) is refused with the parser's message and what the file reads as,
/// with the command that reads it; it read "invalid type: map, expected a sequence" alone.
#[test]
fn a_file_of_another_kind_is_named_as_such() {
    let dir = workdir();
    for (args, says) in [
        (
            ["check", "studies/calibrate_paper.toml"],
            "reads as a calibration file, not a study file: `speedbump calibrate` reads it",
        ),
        (
            ["calibrate", "studies/paper.toml"],
            "reads as a study file, not a calibration file",
        ),
        (
            ["check", "studies/vehicles/truck_4x2.toml"],
            "reads as a vehicle file, not a study file: `speedbump modes` reads it",
        ),
    ] {
        let err = refused(dir.path(), args);
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

/// Ctrl-C during a study run stops it between cases: exit 130, the message says nothing was
/// written, the results folder is as it was and no staging folder is left behind. The signal
/// is sent once the run's staging folder exists (the run is under way); the study takes some
/// seconds whole, so a run that ignored the signal would end with 0 and a new folder.
#[cfg(unix)]
#[test]
fn ctrl_c_stops_a_study_and_leaves_the_folder_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("traffic");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("study.toml"), "# an earlier run's\n").unwrap();
    let staging = dir.path().join(".traffic.partial");
    let mut child = bin()
        .args(["study", "--quiet", "--out"])
        .arg(&out)
        .arg(studies_dir().join("traffic.toml"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    while !staging.exists() {
        assert!(child.try_wait().unwrap().is_none(), "the run ended first");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // SAFETY: kill(2) on the child's own pid.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
    let end = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&end.stderr);
    assert_eq!(end.status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("interrupted: no results written"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("study.toml")).unwrap(),
        "# an earlier run's\n"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["traffic"], "{left:?}");
}

/// `--threads` above 1 024 is refused before anything starts (a pool of 20 000 threads took
/// minutes to start, and could not be stopped meanwhile), naming the range.
#[test]
fn too_many_threads_are_refused() {
    let dir = workdir();
    for cmd in ["study", "calibrate"] {
        let file = match cmd {
            "study" => "studies/paper.toml",
            _ => "studies/calibrate_paper.toml",
        };
        let out = run_in(dir.path(), [cmd, file, "--threads", "5000"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {stderr}");
        assert!(
            stderr.contains("5000 is out of range") && stderr.contains("threads <= 1024"),
            "{cmd}: {stderr}"
        );
    }
}
