//! Charts and the report (README "Charts and report"): the PNG charts decode at their sizes,
//! the report names only files that exist, degenerate series draw without panicking, every
//! shipped study's committed results equal a fresh run, and the library's pipeline writes what
//! `speedbump study` writes.

mod common;
use common::*;

use std::path::{Path, PathBuf};

use polars::prelude::{ParquetReader, SerReader};
use speedbump::report::charts::{self, Axes, HeatMap, Line, Marker, Panel};

/// Runs a shipped study into a temporary folder; returns the folder and the results path.
fn run_shipped(study: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let status = bin()
        .args(["study", "-q", "--out"])
        .arg(&out)
        .arg(manifest().join("studies").join(study))
        .output()
        .unwrap();
    // Flagged cases are results: a study run exits 0 unless --strict.
    assert_eq!(
        status.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    (dir, out)
}

fn png_size(path: &Path) -> (u32, u32) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (img.width(), img.height())
}

/// Every chart of the paper study exists, decodes as PNG and has its documented size.
#[test]
fn paper_charts_decode_with_expected_sizes() {
    let (_dir, out) = run_shipped("paper.toml");
    let plots = out.join("plots");
    assert_eq!(png_size(&plots.join("distance_vs_speed.png")), (1200, 800));
    assert!(plots.join("distance_vs_speed.svg").is_file());
    // Five panels (body, pitch, three axles) of 340 px under a 60 px title and a legend of one
    // row (26 px and 12 px of space) for the four lines.
    assert_eq!(
        png_size(&plots.join("peak_acceleration_vs_speed.png")),
        (1200, 60 + 5 * 340 + 26 + 12)
    );
    // The paper's Figs. 6-11 are at 5.4 km/h: cases 2 (unladen) and 6 (laden); road input,
    // three axles, body and pitch: six panels of 300 px.
    for case in [2, 6] {
        let f = plots.join(format!("case{case}_time_histories.png"));
        assert_eq!(png_size(&f), (1400, 60 + 6 * 300));
    }
}

/// A study sweeping both bump dimensions gets one design map per speed.
#[test]
fn design_maps_for_a_height_width_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("map.toml");
    let vehicle = manifest().join("studies/vehicles/sx3255dr434c.toml");
    std::fs::write(
        &study,
        format!(
            "name = \"map\"\nvehicles = [\"{}\"]\nspeeds_kmh = [3.6, 7.0]\n\
             [[load]]\nname = \"laden\"\npayload_fraction = 1.0\n\
             [[bump]]\nname = \"arc\"\nkind = \"arc\"\nheight = [0.03, 0.05, 0.07]\nwidth = [0.30, 0.40]\n",
            vehicle.display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = bin()
        .args(["study", "-q", "--out"])
        .arg(&out)
        .arg(&study)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for v in ["3_6", "7"] {
        let f = out.join(format!("plots/design_map_arc_{v}kmh.png"));
        assert_eq!(png_size(&f), (1200, 900), "{}", f.display());
    }
}

/// Every file the report links to exists; every chart in plots/ is in the report.
#[test]
fn report_names_only_files_that_exist() {
    for study in ["paper.toml", "bumps.toml"] {
        let (_dir, out) = run_shipped(study);
        let report = std::fs::read_to_string(out.join("report.md")).unwrap();
        let links: Vec<&str> = report
            .split("](")
            .skip(1)
            .map(|rest| rest.split(')').next().unwrap())
            .collect();
        assert!(!links.is_empty());
        for l in &links {
            assert!(
                out.join(l).is_file(),
                "{study}: report links to missing {l}"
            );
        }
        for e in std::fs::read_dir(out.join("plots")).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name.ends_with(".png") {
                assert!(
                    links.iter().any(|l| l.ends_with(&name)),
                    "{study}: {name} not in the report"
                );
            }
        }
        for section in [
            "## What was run",
            "## Vehicles",
            "## Summary",
            "## Charts",
            "## Warnings",
        ] {
            assert!(report.contains(section), "{study}: no {section}");
        }
    }
}

/// A title longer than the chart is wide is set smaller rather than cut off: the image's first
/// and last columns stay background in the title's band. Beyond the palette's eight colours a
/// line repeats a colour but not its points: colour index 8 draws in index 0's colour, with
/// triangles for circles, so the same line covers other pixels of that colour.
#[test]
fn long_titles_fit_and_repeated_colours_change_their_points() {
    let dir = tempfile::tempdir().unwrap();
    let axes = Axes {
        title: "a study with a long name: required bump-to-scale distance (decay of body \
                acceleration to 5 %, envelope criterion)",
        x: "speed (km/h)",
        y: "d (m)",
    };
    let chart = |name: &str, color: usize| {
        let line = Line {
            label: "the line".into(),
            points: vec![(2.0, 8.0), (5.0, 10.0), (7.0, 11.3)],
            color: Some(color),
            ..Line::default()
        };
        let path = dir.path().join(name);
        charts::line_chart(&path, &axes, &[line], &[], false).unwrap();
        image::open(&path).unwrap().to_rgb8()
    };
    let (first, ninth) = (chart("first.png", 0), chart("ninth.png", 8));
    let w = first.width();
    for img in [&first, &ninth] {
        for y in 0..60 {
            for x in [0, 1, w - 2, w - 1] {
                assert_eq!(
                    img.get_pixel(x, y).0,
                    [255, 255, 255],
                    "title at ({x}, {y})"
                );
            }
        }
    }
    let c = charts::palette(0);
    let count = |img: &image::RgbImage| img.pixels().filter(|p| p.0 == [c.0, c.1, c.2]).count();
    assert_eq!(charts::palette(8), c);
    assert!(count(&first) > 0);
    assert_ne!(
        count(&first),
        count(&ninth),
        "index 8 drew index 0's circles"
    );
}

/// A panel leaves out a trace with no finite point (the fourth axle of a two-axle truck in a
/// fleet's chart of peaks): it draws nothing of it, in the legend neither, and the other traces
/// keep their colours. Before, such a trace was drawn as a line along the panel's foot.
#[test]
fn a_panel_leaves_out_a_trace_with_no_finite_point() {
    let dir = tempfile::tempdir().unwrap();
    let nan = vec![(3.0, f64::NAN), (5.0, f64::NAN), (7.0, f64::NAN)];
    let panel = Panel {
        title: "peak axle 4 acceleration".into(),
        y: "axle 4 (m/s²)".into(),
        traces: vec![
            ("truck_4x2".into(), nan),
            (
                "truck_8x4".into(),
                vec![(3.0, 9.0), (5.0, 11.0), (7.0, 18.0)],
            ),
        ],
        ..Panel::default()
    };
    let path = dir.path().join("peaks.png");
    charts::panels_chart(&path, "t", "speed (km/h)", &[panel], 1200, 340).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    let colour = |i: usize| {
        let c = charts::palette(i);
        img.pixels().filter(|p| p.0 == [c.0, c.1, c.2]).count()
    };
    assert_eq!(colour(0), 0, "the trace with no finite point was drawn");
    assert!(colour(1) > 0, "the other trace keeps its colour");
}

/// A stack of panels with one shared legend sets it in a band under the title, taller by its
/// rows, and no panel draws a legend box of its own over its traces; without one, each panel
/// draws its own (the box's grey border) and nothing is drawn in colour above the panels.
#[test]
fn a_shared_legend_stands_above_the_panels_and_none_inside_them() {
    let dir = tempfile::tempdir().unwrap();
    let labels: Vec<String> = ["4x2", "6x4", "8x4"].map(String::from).to_vec();
    let panel = |k: usize| Panel {
        title: format!("peak axle {k} acceleration"),
        y: "m/s²".into(),
        traces: (0..3)
            .map(|i| {
                let y = (k + i) as f64;
                (labels[i].clone(), vec![(3.0, y), (5.0, y + 1.0), (7.0, y)])
            })
            .collect(),
        ..Panel::default()
    };
    let panels = [panel(1), panel(2)];
    let draw = |name: &str, legend: &[String]| {
        let path = dir.path().join(name);
        let stack = charts::Stack {
            title: "t",
            x: "speed (km/h)",
            legend,
        };
        let xs = [3.0, 7.0].into_iter();
        let each = |i: usize| std::borrow::Cow::Borrowed(&panels[i]);
        charts::panels_chart_each(&path, &stack, (2, xs), &each, (1200, 340)).unwrap();
        image::open(&path).unwrap().to_rgb8()
    };
    let shared = draw("shared.png", &labels);
    let own = draw("own.png", &[]);
    assert_eq!(own.height(), 60 + 2 * 340);
    assert_eq!(
        shared.height(),
        60 + 2 * 340 + 26 + 12,
        "one row of three entries"
    );
    let count = |img: &image::RgbImage, rgb: [u8; 3], rows: std::ops::Range<u32>| {
        rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0 == rgb)
            .count()
    };
    // A legend box's top and bottom edges: long runs of its grey border along a row.
    let longest_border = |img: &image::RgbImage| {
        let mut longest = 0;
        for y in 0..img.height() {
            let mut run = 0;
            for x in 0..img.width() {
                run = if img.get_pixel(x, y).0 == [170, 170, 170] {
                    run + 1
                } else {
                    0
                };
                longest = longest.max(run);
            }
        }
        longest
    };
    assert!(longest_border(&shared) < 40, "a panel drew its legend");
    assert!(longest_border(&own) >= 60, "each panel draws its own");
    for i in 0..3 {
        let c = charts::palette(i);
        let rgb = [c.0, c.1, c.2];
        assert!(
            count(&shared, rgb, 0..80) > 0,
            "entry {i} missing from the band"
        );
        assert_eq!(count(&own, rgb, 0..60), 0, "colour {i} above the panels");
    }
}

/// A line chart's legend covers no data: with a free corner it stands there in a picture of
/// 1200 × 800; when lines fill every corner and edge, it stands right of the plot (the picture
/// wider, the entries' colours there); when its labels are too long for that, under the plot
/// (the picture taller), whole within the picture's width.
#[test]
fn a_line_charts_legend_stands_where_it_covers_no_data() {
    let dir = tempfile::tempdir().unwrap();
    let axes = Axes {
        title: "legend",
        x: "speed (km/h)",
        y: "d (m)",
    };
    // Eight lines zigzagging across the whole plot, or two lines low on the right.
    let filling = |label: &dyn Fn(usize) -> String| -> Vec<Line> {
        (0..8)
            .map(|i| Line {
                label: label(i),
                points: (0..=20)
                    .map(|k| {
                        (
                            k as f64,
                            (i as f64 + if k % 2 == 0 { 0.0 } else { 3.0 }) % 9.0,
                        )
                    })
                    .collect(),
                ..Line::default()
            })
            .collect()
    };
    let quiet: Vec<Line> = (0..2)
        .map(|i| Line {
            label: format!("line {i}"),
            points: vec![(0.0, 0.0), (10.0, 1.0 + i as f64), (20.0, 10.0)],
            ..Line::default()
        })
        .collect();
    let draw = |name: &str, lines: &[Line]| {
        let path = dir.path().join(name);
        charts::line_chart(&path, &axes, lines, &[], false).unwrap();
        image::open(&path).unwrap().to_rgb8()
    };
    let inside = draw("inside.png", &quiet);
    assert_eq!(inside.dimensions(), (1200, 800));
    let right = draw("right.png", &filling(&|i| format!("line {i}")));
    assert!(
        right.width() > 1200 && right.height() == 800,
        "{:?}",
        right.dimensions()
    );
    for i in 0..8 {
        let c = charts::palette(i);
        let beside = (1200..right.width())
            .flat_map(|x| (0..800).map(move |y| (x, y)))
            .any(|(x, y)| right.get_pixel(x, y).0 == [c.0, c.1, c.2]);
        assert!(beside, "entry {i} is not right of the plot");
    }
    let long = |i: usize| format!("line {i}: {}", "a long description of a variant ".repeat(4));
    let below = draw("below.png", &filling(&long));
    assert_eq!(below.width(), 1200);
    assert!(below.height() > 800 + 8 * 12, "{:?}", below.dimensions());
    // The legend's box, grey, closes on both sides within the picture.
    let grey_at = |x: u32| (800..below.height()).any(|y| below.get_pixel(x, y).0 == [160; 3]);
    let edges: Vec<u32> = (0..1200).filter(|x| grey_at(*x)).collect();
    assert!(
        edges.first().is_some_and(|x| *x > 0),
        "the legend is cut on the left"
    );
    assert!(
        edges.last().is_some_and(|x| *x < 1199),
        "the legend is cut on the right"
    );
}

/// The weighing chart's panel of groups is named by what the groups are: the 6x4's walking
/// beam, the five-axle combination's two vehicle units (it has no beam), the six-axle one's beam
/// and units. Before, every such panel read "walking beams".
#[test]
fn the_weighing_groups_panel_says_what_its_groups_are() {
    use speedbump::report::figures::groups_title;
    let vehicle = |f: &str| speedbump::study::load_vehicle(&studies_dir().join(f)).unwrap();
    let cases = [
        (
            "vehicles/sx3255dr434c.toml",
            "axle groups (walking beams)",
            1,
        ),
        ("vehicles/tractor_semitrailer.toml", "vehicle units", 2),
        (
            "vehicles/tractor_semitrailer_6x4_49t.toml",
            "axle groups (walking beams) and vehicle units",
            3,
        ),
    ];
    for (file, title, groups) in cases {
        let v = vehicle(file);
        assert_eq!(groups_title(&v), title, "{file}");
        assert_eq!(speedbump::sim::axle_groups(&v).len(), groups, "{file}");
    }
}

/// A colour bar's labels carry one number of decimals, enough for every tick plotters puts on
/// it: each label reads back as its tick's value, over ranges of many sizes and offsets.
#[test]
fn colour_bar_labels_keep_every_ticks_digits() {
    use plotters::coord::ranged1d::Ranged;
    use plotters::coord::types::RangedCoordf64;
    for (z0, z1) in [
        (13.70, 14.05),
        (7.88, 8.43),
        (0.53, 1.17),
        (0.0, 20.0),
        (120.0, 480.0),
        (0.0012, 0.0047),
        (-3.0, 2.5),
    ] {
        let d = charts::colour_bar_decimals((z0, z1));
        let ticks = RangedCoordf64::from(z0..z1).key_points(10);
        assert!(ticks.len() >= 2, "{z0}..{z1}");
        for t in ticks {
            let back: f64 = format!("{t:.d$}").parse().unwrap();
            assert!(
                (back - t).abs() <= 1e-9 * (z1 - z0),
                "{z0}..{z1}: {t} labelled {back}"
            );
        }
    }
}

/// Empty and one-point series draw a frame and never panic.
#[test]
fn empty_and_one_point_series_do_not_panic() {
    let dir = tempfile::tempdir().unwrap();
    let axes = Axes {
        title: "t",
        x: "x",
        y: "y",
    };
    let one = Line {
        label: "one".into(),
        points: vec![(7.0, 11.3)],
        flagged: vec![true],
        ..Line::default()
    };
    let nan = Line {
        label: "nan".into(),
        points: vec![(1.0, f64::NAN)],
        flagged: vec![false],
        dashed: true,
        color: Some(0),
        ..Line::default()
    };
    let marker = Marker {
        label: "m".into(),
        x: 7.0,
        y: 10.68,
    };
    charts::line_chart(&dir.path().join("empty.png"), &axes, &[], &[], true).unwrap();
    charts::line_chart(&dir.path().join("one.png"), &axes, &[one], &[marker], false).unwrap();
    charts::line_chart(&dir.path().join("nan.png"), &axes, &[nan], &[], false).unwrap();
    charts::panels_chart(&dir.path().join("p0.png"), "t", "x", &[], 800, 200).unwrap();
    let panel = Panel {
        title: "one".into(),
        y: "y".into(),
        traces: vec![("a".into(), vec![(0.0, 1.0)])],
        band: Some(0.05),
        decay: Some(Ok(0.0)),
        ..Panel::default()
    };
    charts::panels_chart(
        &dir.path().join("p1.png"),
        "t",
        "x",
        &[panel, Panel::default()],
        800,
        200,
    )
    .unwrap();
    charts::heatmap_chart(&dir.path().join("h0.png"), &axes, "z", &HeatMap::default()).unwrap();
    let single = HeatMap {
        xs: vec![0.38],
        ys: vec![0.05],
        values: vec![vec![Some(11.3)]],
        flagged: vec![vec![true]],
        ..HeatMap::default()
    };
    charts::heatmap_chart(&dir.path().join("h1.png"), &axes, "z", &single).unwrap();
    for f in [
        "empty.png",
        "one.png",
        "nan.png",
        "p0.png",
        "p1.png",
        "h0.png",
        "h1.png",
    ] {
        let (w, h) = png_size(&dir.path().join(f));
        assert!(w > 0 && h > 0, "{f}");
    }
}

/// The committed summary of shipped study `name` (and its decision tables: traffic, drawn
/// quantiles, design distances, Sobol indices) is what a fresh run gives (so results never go
/// stale): same columns and rows, same text cells, numbers within 1e-9 relative (last-bit
/// differences between processors' SIMD paths are allowed, nothing more).
fn assert_committed_results_are_fresh(name: &str) {
    let rerun = format!(
        "rerun `cargo run --release -- study studies/{name}.toml` and commit results/{name}"
    );
    let (_dir, out) = run_shipped(&format!("{name}.toml"));
    for file in [
        "summary.csv",
        "traffic.csv",
        "quantiles.csv",
        "design.csv",
        "sobol.csv",
    ] {
        let committed = manifest().join("results").join(name).join(file);
        let fresh = out.join(file);
        assert_eq!(
            committed.exists(),
            fresh.exists(),
            "{name}: {file} committed or written alone: {rerun}"
        );
        if !committed.exists() {
            continue;
        }
        let a = std::fs::read_to_string(&committed).unwrap();
        let b = std::fs::read_to_string(&fresh).unwrap();
        let ((ha, ra), (hb, rb)) = (parse_csv(&a), parse_csv(&b));
        assert_eq!(ha, hb, "{name}/{file}: columns differ: {rerun}");
        assert_eq!(
            ra.len(),
            rb.len(),
            "{name}/{file}: row count differs: {rerun}"
        );
        for (ca, cb) in ra.iter().zip(&rb) {
            assert_eq!(ca.len(), cb.len());
            for (x, y) in ca.iter().zip(cb) {
                match (x.parse::<f64>(), y.parse::<f64>()) {
                    (Ok(p), Ok(q)) => assert!(
                        p == q || (p - q).abs() <= 1e-9 * p.abs().max(q.abs()).max(1e-300),
                        "{name}/{file}: {p} vs {q}: {rerun}"
                    ),
                    _ => assert_eq!(x, y, "{name}/{file}: {rerun}"),
                }
            }
        }
    }
}

/// One freshness test per shipped study, so that they run side by side, and the list of the
/// studies they check.
macro_rules! committed_results_are_fresh {
    ($($test:ident: $name:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                assert_committed_results_are_fresh($name);
            }
        )*
        const FRESHNESS_CHECKED: &[&str] = &[$($name),*];
    };
}

committed_results_are_fresh! {
    committed_paper_results_are_fresh: "paper",
    committed_sweep_results_are_fresh: "sweep",
    committed_grid_results_are_fresh: "grid",
    committed_bumps_results_are_fresh: "bumps",
    committed_damping_results_are_fresh: "damping",
    committed_sensitivity_results_are_fresh: "sensitivity",
    committed_staircase_results_are_fresh: "staircase",
    committed_comfort_results_are_fresh: "comfort",
    committed_optimize_comfort_results_are_fresh: "optimize_comfort",
    committed_optimize_results_are_fresh: "optimize",
    committed_fleet_results_are_fresh: "fleet",
    committed_traffic_results_are_fresh: "traffic",
    committed_sobol_results_are_fresh: "sobol",
}

/// Every study in `studies/` has its freshness test above (a new study needs its line).
#[test]
fn every_shipped_study_is_checked_for_freshness() {
    let mut shipped: Vec<String> = std::fs::read_dir(manifest().join("studies"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            let stem = p.file_stem()?.to_str()?.to_owned();
            (p.extension()? == "toml" && !stem.starts_with("calibrate")).then_some(stem)
        })
        .collect();
    shipped.sort();
    let mut checked: Vec<String> = FRESHNESS_CHECKED.iter().map(|s| s.to_string()).collect();
    checked.sort();
    assert_eq!(shipped, checked);
}

/// A run of more cases than a block, written as it goes (`report::run_into`, as `speedbump
/// study` writes it), is the same folder byte for byte as the whole run held in memory and
/// written at its end (`pipeline::run`, `report::write_results`): the summary in row groups of
/// a block, the time series of a case in each block, the charts and the report, whose tables
/// list the longest distances of both blocks.
#[test]
fn a_run_written_as_it_goes_is_the_run_written_at_its_end() {
    use speedbump::run::{BLOCK, Par};
    use speedbump::{pipeline, report};
    let dir = tempfile::tempdir().unwrap();
    let series = "[output]\nseries_cases = [5, 16390]\n";
    let file = common::crossings_file(dir.path(), "blocks", 8200, series);
    let study = speedbump::study::load_study(&file).unwrap();
    assert!(study.n_cases() > BLOCK);
    let streamed = dir.path().join("streamed");
    let never = std::sync::atomic::AtomicBool::new(false);
    let (run, written) =
        report::run_into(&streamed, &study, None, Par::Threads(2), &|| {}, &never).unwrap();
    assert!(run.rows.is_empty());
    assert_eq!(run.digest.len(), study.n_cases());
    let whole = pipeline::run(&study, Par::Threads(2)).unwrap();
    let held = dir.path().join("held");
    let held_files = report::write_results(&held, &whole).unwrap();
    let rel = |root: &Path, files: &[PathBuf]| -> Vec<PathBuf> {
        files
            .iter()
            .map(|f| f.strip_prefix(root).unwrap().to_owned())
            .collect()
    };
    let files = rel(&streamed, &written.files);
    assert_eq!(files, rel(&held, &held_files.files));
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("case16390_time_histories.png"))
    );
    for f in &files {
        let (a, b) = (std::fs::read(streamed.join(f)), std::fs::read(held.join(f)));
        assert!(a.unwrap() == b.unwrap(), "{} differs", f.display());
    }
    let mut reader =
        ParquetReader::new(std::fs::File::open(streamed.join("summary.parquet")).unwrap());
    assert_eq!(reader.get_metadata().unwrap().row_groups.len(), 2);
}

/// The library's pipeline writes what `speedbump study` writes: `study::load_study`,
/// `pipeline::run`, `report::write_results` give the same summary byte for byte and the same
/// files; a shard writes its part file alone.
#[test]
fn library_pipeline_writes_what_the_command_writes() {
    use speedbump::run::{Par, Shard};
    use speedbump::study::load_study;
    use speedbump::{pipeline, report};
    let (_cli_dir, cli_out) = run_shipped("paper.toml");
    let dir = tempfile::tempdir().unwrap();
    let study = load_study(&manifest().join("studies/paper.toml")).unwrap();
    let run = pipeline::run(&study, Par::Seq).unwrap();
    assert_eq!((run.rows.len(), run.flagged()), (16, 4));
    let out = dir.path().join("paper");
    let written = report::write_results(&out, &run).unwrap();
    assert_eq!(written.path, out);
    let names = |root: &Path, files: &[PathBuf]| -> Vec<String> {
        files
            .iter()
            .map(|f| f.strip_prefix(root).unwrap().display().to_string())
            .collect()
    };
    let mut cli_files: Vec<PathBuf> = Vec::new();
    let mut folders = vec![cli_out.clone()];
    while let Some(f) = folders.pop() {
        for e in std::fs::read_dir(&f).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                folders.push(p);
            } else {
                cli_files.push(p);
            }
        }
    }
    cli_files.sort();
    assert_eq!(names(&out, &written.files), names(&cli_out, &cli_files));
    for f in [
        "summary.csv",
        "summary.parquet",
        "study.toml",
        "series.parquet",
        "report.md",
    ] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(cli_out.join(f)).unwrap(),
            "{f}"
        );
    }

    let shard = Shard::new(1, 3).unwrap();
    let part = pipeline::run_with(&study, Some(shard), Par::Threads(2), &|| {}).unwrap();
    let cases: Vec<usize> = part.rows.iter().map(|r| r.case.index).collect();
    assert_eq!(cases, [1, 4, 7, 10, 13]);
    let written = report::write_results(&out, &part).unwrap();
    assert_eq!(written.path, out.join("parts/part-1-of-3.parquet"));
    // The part, and the study as the shard resolved it, which the merge holds the other
    // shards to.
    let ran = out.join("parts/study-1-of-3.toml");
    assert_eq!(written.files, [written.path.clone(), ran.clone()]);
    assert!(written.path.is_file());
    assert_eq!(
        std::fs::read_to_string(&ran).unwrap(),
        std::fs::read_to_string(out.join("study.toml")).unwrap()
    );
}

/// A stop that comes after the last case, while the results are being written, still leaves
/// the previous folder (or part file) as it was and nothing beside it: the flag is set by the
/// last case's own `done`, so no case can see it and only the check before the swap does.
#[test]
fn a_stop_after_the_last_case_leaves_the_previous_results() {
    use speedbump::run::{Par, RunError, Shard};
    use speedbump::{pipeline::PipelineError, report};
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let dir = tempfile::tempdir().unwrap();
    let study = speedbump::study::load_study(&studies_dir().join("paper.toml")).unwrap();
    let out = dir.path().join("paper");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("study.toml"), "# before\n").unwrap();
    for shard in [None, Some(Shard::new(0, 2).unwrap())] {
        let n = shard.map_or(study.n_cases(), |s| s.cases(&study).len());
        let (stop, done) = (AtomicBool::new(false), AtomicUsize::new(0));
        let last = || {
            if done.fetch_add(1, Ordering::SeqCst) + 1 == n {
                stop.store(true, Ordering::SeqCst);
            }
        };
        let e = report::run_into(&out, &study, shard, Par::Threads(2), &last, &stop).unwrap_err();
        assert!(
            matches!(
                e,
                report::ReportError::Run(PipelineError::Cases(RunError::Stopped))
            ),
            "{e:?}"
        );
        assert_eq!(done.load(Ordering::SeqCst), n, "every case ran");
        let mut left: Vec<_> = walk(dir.path());
        left.sort();
        assert_eq!(left, [out.join("study.toml")], "{shard:?}");
        assert_eq!(
            std::fs::read_to_string(out.join("study.toml")).unwrap(),
            "# before\n"
        );
    }
}

/// Every file under `root`, hidden ones included.
fn walk(root: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for e in std::fs::read_dir(root).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files.extend(walk(&p));
        } else {
            files.push(p);
        }
    }
    files
}

/// A results folder's `study.toml` records the scale, the road and the draws the run used,
/// defaults filled in: the traffic study's search to 40 m in steps of 0.05 m (its `[scale]`
/// leaves both to their defaults, studies/README.md), class A's `G_d(n_0)` of 16e-6 m³ (ISO
/// 8608's geometric mean) on a 30 m approach, and its 512 Sobol runs with seed 7 and four
/// drawn inputs.
#[test]
fn the_run_record_holds_the_scale_the_road_and_the_draws() {
    let study = speedbump::study::load_study(&studies_dir().join("traffic.toml")).unwrap();
    let text = speedbump::study::copy::resolved_toml(&study);
    let doc: toml::Table = text.parse().unwrap();
    let f = |section: &str, key: &str| doc[section][key].as_float().unwrap();
    assert_eq!(
        (f("scale", "search_to"), f("scale", "search_step")),
        (40.0, 0.05)
    );
    assert_eq!(f("scale", "platform_length"), 3.0);
    assert!((f("road", "gd_n0") - 16e-6).abs() < 1e-18);
    assert_eq!(f("road", "approach"), 30.0);
    let sampling = &doc["sampling"];
    assert_eq!(sampling["method"].as_str(), Some("sobol"));
    assert_eq!(sampling["n"].as_integer(), Some(512));
    assert_eq!(sampling["seed"].as_integer(), Some(7));
    assert_eq!(sampling["random"].as_array().map(Vec::len), Some(4));
    // The speed and the payload are drawn: each case's own, not the bounds nor an empty load.
    let drawn = |v: &toml::Value| v.as_str().is_some_and(|s| s.starts_with("drawn"));
    assert!(drawn(&doc["speeds_kmh"]), "{}", doc["speeds_kmh"]);
    assert!(drawn(&doc["load"][0]["payload"]), "{}", doc["load"][0]);
}

/// The run record's `[optimize]` and `[sensitivity]`, put back into their study files in place
/// of the sections written, resolve to the same optimisation and screening: the record holds
/// every setting the run used, defaults included. The traffic's shares are the products of the
/// vehicle files' and the load states' shares (studies/fleet.toml).
#[test]
fn the_run_record_holds_the_optimisation_the_screening_and_the_traffic() {
    let dir = tempfile::tempdir().unwrap();
    for (file, section) in [
        ("optimize.toml", "optimize"),
        ("sensitivity.toml", "sensitivity"),
    ] {
        let path = studies_dir().join(file);
        let study = speedbump::study::load_study(&path).unwrap();
        let record: toml::Table = speedbump::study::copy::resolved_toml(&study)
            .parse()
            .unwrap();
        let mut input: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
        let vehicles = input["vehicles"].as_array().unwrap().iter();
        let absolute: Vec<toml::Value> = vehicles
            .map(|v| {
                let p = studies_dir().join(v.as_str().unwrap());
                toml::Value::String(p.display().to_string())
            })
            .collect();
        input.insert("vehicles".into(), toml::Value::Array(absolute));
        input.insert(section.into(), record[section].clone());
        let again = dir.path().join(file);
        std::fs::write(&again, toml::to_string(&input).unwrap()).unwrap();
        let again = speedbump::study::load_study(&again).unwrap();
        assert_eq!(again.optimize, study.optimize, "{file}");
        assert_eq!(again.sensitivity, study.sensitivity, "{file}");
        assert!(
            study.optimize.is_some() || study.sensitivity.is_some(),
            "{file}"
        );
    }
    let study = speedbump::study::load_study(&studies_dir().join("fleet.toml")).unwrap();
    let record: toml::Table = speedbump::study::copy::resolved_toml(&study)
        .parse()
        .unwrap();
    let share: Vec<Vec<f64>> = record["traffic"]["share"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_float().unwrap())
                .collect()
        })
        .collect();
    let vehicles = [0.40, 0.15, 0.20, 0.10, 0.15];
    let loads = [0.4, 0.6];
    assert_eq!(share.len(), vehicles.len());
    for (row, v) in share.iter().zip(vehicles) {
        for (s, l) in row.iter().zip(loads) {
            assert!((s - v * l).abs() < 1e-15, "{s} against {}", v * l);
        }
    }
}
