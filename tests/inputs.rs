//! The input layer: ranges that describe themselves with compact numbers, CSV files with quoted
//! fields, and the time step refused when a case would store more samples than the limit.

mod common;
use common::*;

use speedbump::optimize::calibrate::resolve_calibration;
use speedbump::road::Profile;
use speedbump::study::{MAX_SAMPLES_PER_CASE, Source, resolve_study};

/// A study of the preset at `speeds_kmh` over a polyline read from `hump.csv` in a temporary
/// folder holding `csv`.
fn polyline_study(csv: &str) -> (tempfile::TempDir, Source) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("hump.csv"), csv).unwrap();
    let text = format!(
        "name = \"p\"\nvehicles = ['{}']\nspeeds_kmh = 3.6\n\
         [[load]]\nname = \"curb\"\npayload = 0.0\n\
         [[bump]]\nname = \"hump\"\nkind = \"polyline\"\nfile = \"hump.csv\"\n",
        preset_file().display()
    );
    let src = Source::from_text(dir.path().join("p.toml"), text);
    (dir, src)
}

/// Quoted fields read as their contents: a quoted header and a quoted number (RFC 4180), which
/// splitting lines on commas misread.
#[test]
fn polyline_csv_with_quoted_fields_is_read() {
    let csv = "\"s_m\",\"h_m\"\n0.0,0.0\n\"0.1\",0.05\n# a comment\n\n0.2,\"0.0\"\n";
    let (dir, src) = polyline_study(csv);
    let s = resolve_study(&src, dir.path(), false).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        s.bumps[0].profile,
        Profile::Polyline {
            points: vec![(0.0, 0.0), (0.1, 0.05), (0.2, 0.0)]
        }
    );
}

/// A bad row names the CSV file and its line, with the study key that brought the file in; a
/// bad point names the line it was read from, past blank and comment lines.
#[test]
fn bad_polyline_rows_name_the_file_and_line() {
    let (dir, src) = polyline_study("\"s_m\",\"h_m\"\n0.0,0.0\n\"0.1\",\"five\"\n0.2,0.0\n");
    let e = resolve_study(&src, dir.path(), false).unwrap_err();
    assert!(e.file.ends_with("hump.csv") && e.line == Some(3), "{e}");
    assert_eq!(e.key.to_string(), "bump[0].file");
    assert!(e.message.contains("`0.1,five`"), "{e}");

    // The third point goes back in s; it is on line 5, after a comment and a blank line.
    let (dir, src) = polyline_study("s_m,h_m\n0.0,0.0\n# c\n\n0.1,0.05\n0.05,0.0\n0.2,0.0\n");
    let e = resolve_study(&src, dir.path(), false).unwrap_err();
    assert!(e.file.ends_with("hump.csv") && e.line == Some(6), "{e}");
}

/// A polyline given inline (`points`) is the profile its CSV gives; a bad inline point names
/// `points[i]` in the study file; `points` and `file` together, or `points` on an arc, are
/// refused at their key.
#[test]
fn inline_polyline_points_are_the_csvs_profile() {
    let (dir, src) = polyline_study("s_m,h_m\n0.0,0.0\n0.1,0.05\n0.2,0.0\n");
    let from_csv = resolve_study(&src, dir.path(), false).unwrap_or_else(|e| panic!("{e}"));
    let inline = |points: &str, extra: &str| {
        let text = src.text.replace(
            "file = \"hump.csv\"\n",
            &format!("points = {points}\n{extra}"),
        );
        resolve_study(&Source::from_text("p.toml", text), dir.path(), false)
    };
    let s = inline("[[0.0, 0.0], [0.1, 0.05], [0.2, 0.0]]", "").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.bumps[0].profile, from_csv.bumps[0].profile);

    let e = inline("[[0.0, 0.0], [0.1, 0.05], [0.05, 0.0], [0.2, 0.0]]", "").unwrap_err();
    assert_eq!(e.key.to_string(), "bump[0].points[2].s", "{e}");
    assert!(
        e.file == std::path::Path::new("p.toml") && e.line.is_some(),
        "{e}"
    );

    let e = inline(
        "[[0.0, 0.0], [0.1, 0.05], [0.2, 0.0]]",
        "file = \"hump.csv\"\n",
    )
    .unwrap_err();
    assert_eq!(e.key.to_string(), "bump[0].points", "{e}");

    // A point of three numbers, or of one, is refused at its place, as a CSV row of three is.
    for (points, at, n) in [
        ("[[0.0, 0.0], [0.1, 0.05, 9.0], [0.2, 0.0]]", 1, "length 3"),
        ("[[0.0, 0.0], [0.1, 0.05], [0.2]]", 2, "length 1"),
    ] {
        let e = inline(points, "").unwrap_err();
        assert_eq!(e.key.to_string(), format!("bump[0].points[{at}]"), "{e}");
        let text = e.to_string();
        assert!(text.contains(n) && text.contains("two numbers"), "{e}");
    }

    let arc = format!("{HEAD}speeds_kmh = 3.6\n{LADEN_TYPE_B}points = [[0.0, 0.0], [0.1, 0.0]]\n");
    let e = resolve_study(&Source::from_text("t.toml", arc), &studies_dir(), false).unwrap_err();
    assert_eq!(e.key.to_string(), "bump[0].points", "{e}");
}

/// Numbers in range messages are compact: `1e308`, not its 309 digits.
#[test]
fn out_of_range_messages_write_numbers_compactly() {
    let src = Source::from_text(
        "t.toml",
        format!("{HEAD}speeds_kmh = 3.6\n{LADEN_TYPE_B}[settings]\nmax_horizon = 1e308\n"),
    );
    let e = resolve_study(&src, &studies_dir(), false).unwrap_err();
    assert_eq!(e.key.to_string(), "settings.max_horizon");
    assert_eq!(
        e.message,
        "1e308 is out of range: 0 < max_horizon <= 3600 s"
    );
    let src = Source::from_text(
        "t.toml",
        format!("{HEAD}speeds_kmh = 3.6\n{LADEN_TYPE_B}[settings]\ndt = 0.02\n"),
    );
    let e = resolve_study(&src, &studies_dir(), false).unwrap_err();
    assert_eq!(e.message, "0.02 is out of range: 0 < dt <= 0.01 s");
}

/// The samples a case stores (docs/physics.md section 4): at 1.8 km/h the preset's 5.7 m wheelbase
/// and type B's 0.38 m, widened each side by the reach of the widest cam under envelope contact
/// (the front tyre's a_e + l_s/2 = 0.6506 + 0.3303/2 = 0.81575 m, docs/physics.md section 10),
/// 7.7115 m in all, take 15.423 s to cross; the default horizon 1.1 · 120 = 132 s follows:
/// 147.423 s. At dt = 1e-5 s that is 1.474e7 samples, over the limit of 1e7; at 2e-5 s, 7.4e6.
#[test]
fn time_step_that_would_store_too_many_samples_is_refused() {
    let text =
        |dt: &str| format!("{HEAD}speeds_kmh = [1.8, 7.0]\n{LADEN_TYPE_B}[settings]\ndt = {dt}\n");
    let src = Source::from_text("t.toml", text("1e-5"));
    let e = resolve_study(&src, &studies_dir(), false).unwrap_err();
    assert_eq!(e.key.to_string(), "settings.dt");
    assert_eq!(MAX_SAMPLES_PER_CASE, 1e7);
    assert!(
        e.message.starts_with(
            "1e-5 s is out of range: a case at 1.8 km/h would store 1.474e7 samples \
             (15.423 s crossing + 132 s horizon_safety·max_horizon), more than the limit of 1e7 \
             per case: use dt >= 1.47423e-5 s"
        ),
        "{e}"
    );
    let ok = Source::from_text("t.toml", text("2e-5"));
    resolve_study(&ok, &studies_dir(), false).unwrap_or_else(|e| panic!("{e}"));
}

/// A calibration's settings meet the same limit.
#[test]
fn calibration_time_step_meets_the_sample_limit() {
    let text = format!(
        "name = \"c\"\nvehicle = '{}'\n[bump]\nkind = \"arc\"\nheight = 0.05\nwidth = 0.38\n\
         [settings]\ndt = 1e-9\n[[parameter]]\npath = \"tandem.damping\"\nmin = 5e3\nmax = 8e4\n\
         [[target]]\nspeed_kmh = 7.0\ndistance_m = 11.3\n",
        preset_file().display()
    );
    let e = resolve_calibration(&Source::from_text("c.toml", text), &studies_dir()).unwrap_err();
    assert_eq!(e.key.to_string(), "settings.dt");
    assert!(
        e.message.contains("samples") && e.message.contains("1e7"),
        "{e}"
    );
}

/// An optimisation at a fraction of each candidate's critical speed: the slowest candidate
/// crossing is bounded too. Under point contact the JT/T bounds' sharpest arc (70 × 300 mm,
/// r = 0.196 m) has v_c = sqrt(g·r) = 4.988 km/h; at 1e-4 of it the 6.1 m crossing (the 5.7 m
/// wheelbase and the widest candidate, 0.40 m) takes 4.4e4 s, 4.4e7 samples of 1 ms.
#[test]
fn slowest_critical_crossing_of_a_design_meets_the_sample_limit() {
    let text = |margin: &str| {
        format!(
            "{HEAD}speeds_kmh = 3.6\n{LADEN_TYPE_B}[optimize]\nkind = \"arc\"\n\
             contact = \"point\"\nspeeds_kmh = \"critical\"\ncritical_margin = {margin}\n"
        )
    };
    let e = resolve_study(
        &Source::from_text("t.toml", text("1e-4")),
        &studies_dir(),
        false,
    )
    .unwrap_err();
    assert_eq!(e.key.to_string(), "settings.dt");
    assert!(e.message.contains("a case at 0.0004988 km/h"), "{e}");
    resolve_study(
        &Source::from_text("t.toml", text("0.5")),
        &studies_dir(),
        false,
    )
    .unwrap_or_else(|e| panic!("{e}"));
}

/// Envelope contact, the default, needs a tyre cam on every axle: a vehicle file without one is
/// an input error at the bump's `contact`, naming the axle and the vehicle, until the study
/// chooses another contact.
#[test]
fn envelope_contact_without_a_cam_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let preset = std::fs::read_to_string(preset_file()).unwrap();
    let without: String = preset
        .lines()
        .filter(|l| !l.starts_with("cam ="))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.path().join("v.toml"), without).unwrap();
    let study = |contact: &str| {
        let text = format!(
            "name = \"e\"\nvehicles = [\"v.toml\"]\nspeeds_kmh = 3.6\n\
             [[load]]\nname = \"curb\"\npayload = 0.0\n\
             [[bump]]\nname = \"b\"\nkind = \"arc\"\nheight = 0.05\nwidth = 0.38\n{contact}"
        );
        let src = Source::from_text(dir.path().join("e.toml"), text);
        resolve_study(&src, dir.path(), false)
    };
    let e = study("").unwrap_err();
    assert_eq!(e.key.to_string(), "bump[0].contact", "{e}");
    assert!(
        e.message.contains("axle `front` of vehicle `sx3255dr434c`"),
        "{e}"
    );
    assert!(study("contact = \"point\"\n").is_ok());
    assert!(study("contact = \"rolling\"\n").is_ok());
}
