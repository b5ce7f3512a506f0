//! Drawn studies (docs/physics.md section 14): the same seed gives the same cases on any number
//! of threads and over any sharding; under linear tyres the bump's decay on a rough road is its
//! decay on a flat road; the written quantiles and `d_p` are the order statistics of the
//! summary's own columns; an input that changes nothing has Sobol indices of zero; and every
//! bad drawn input is refused with its file, line, key and valid range.

mod common;

use std::path::Path;

use speedbump::run::{Par, Shard, run_cases, run_study};
use speedbump::study::Study;

/// A small drawn study of the 6x4 over type B under point contact and linear tyres: speed,
/// payload and tandem damping drawn, with the scale; `extra` is appended.
fn text(extra: &str) -> String {
    format!(
        r#"name = "d"
vehicles = ["vehicles/sx3255dr434c.toml"]
[[bump]]
name = "b"
kind = "arc"
height = 0.05
width = 0.38
contact = "point"
[settings]
tyre = "linear"
[scale]
platform_length = 3.0
class = "1"
[sampling]
n = 32
seed = 5
[[random]]
path = "speed_kmh"
dist = "uniform"
min = 2.0
max = 6.0
[[random]]
path = "payload_kg"
dist = "uniform"
min = 0.0
max = 12500.0
[[random]]
path = "tandem.damping"
dist = "normal"
mean = 30000.0
sd = 3000.0
min = 15000.0
{extra}"#
    )
}

fn distances(study: &Study, par: Par) -> Vec<Option<f64>> {
    run_study(study, par)
        .unwrap()
        .iter()
        .map(|r| {
            r.result
                .as_ref()
                .and_then(|x| x.required_distance.clone().ok())
        })
        .collect()
}

/// The same seed gives the same cases and rows on one thread, on two, and shard by shard.
#[test]
fn the_same_seed_gives_the_same_rows_on_any_threads_and_shards() {
    let study = common::study(&text(""));
    assert_eq!(study.n_cases(), 32);
    let seq = run_study(&study, Par::Seq).unwrap();
    let par = run_study(&study, Par::Threads(2)).unwrap();
    let mut sharded = Vec::new();
    for index in 0..3 {
        let shard = Shard::new(index, 3).unwrap();
        sharded.extend(run_cases(&study, &shard.cases(&study), Par::Seq, &|| {}).unwrap());
    }
    sharded.sort_by_key(|r| r.case.index);
    for ((a, b), c) in seq.iter().zip(&par).zip(&sharded) {
        assert_eq!(a.case, b.case);
        assert_eq!(a.case, c.case);
        assert_eq!(a.result, b.result);
        assert_eq!(a.result, c.result);
    }
    // The draws are what they say: every speed and payload inside its bounds, all different.
    let speeds: Vec<f64> = seq.iter().map(|r| r.case.speed_kmh).collect();
    assert!(speeds.iter().all(|v| (2.0..=6.0).contains(v)), "{speeds:?}");
    let mut unique = speeds.clone();
    unique.sort_by(f64::total_cmp);
    unique.dedup();
    assert_eq!(unique.len(), speeds.len());
    assert!(seq.iter().all(|r| (0.0..=12_500.0).contains(&r.payload_kg)));
}

/// Under linear tyres and point contact the bump's own response on a rough road is its response
/// on a flat road (superposition): the distance and every decay time are the flat road's, bit
/// for bit, on class A and on class C, while the weighing (the whole response) changes.
#[test]
fn the_bumps_decay_on_a_rough_road_is_its_decay_on_a_flat_road() {
    let flat = common::study(&text(""));
    let flat_rows = run_study(&flat, Par::Threads(0)).unwrap();
    for class in ["A", "C"] {
        let rough = common::study(&text(&format!("[road]\niso8608 = \"{class}\"\n")));
        let rows = run_study(&rough, Par::Threads(0)).unwrap();
        let mut weighing_moved = false;
        for (a, b) in flat_rows.iter().zip(&rows) {
            let (a, b) = (a.result.as_ref().unwrap(), b.result.as_ref().unwrap());
            assert_eq!(a.required_distance, b.required_distance, "class {class}");
            for (sa, sb) in a.signals.iter().zip(&b.signals) {
                assert_eq!(sa.decay, sb.decay, "class {class} {:?}", sa.signal);
                assert_eq!(sa.peak, sb.peak, "class {class} {:?}", sa.signal);
            }
            let (wa, wb) = (a.weighing.as_ref().unwrap(), b.weighing.as_ref().unwrap());
            weighing_moved |= wa.error_vehicle != wb.error_vehicle;
        }
        assert!(
            weighing_moved,
            "class {class}: the road must reach the scale"
        );
    }
    assert_eq!(
        distances(&flat, Par::Seq),
        distances(&flat, Par::Threads(2))
    );
}

/// Under envelope contact the cam envelops road and bump together: on a road of vanishing
/// roughness the bump's own part is the flat road's effective road, so every distance is the
/// flat road's to within the tables' sampling (1e-6 relative); on a class C road the distances
/// move (the road under the bump changes what the cam sees).
#[test]
fn under_envelope_contact_a_level_road_gives_the_flat_roads_distances() {
    let envelope = |t: String| t.replace("contact = \"point\"", "contact = \"envelope\"");
    let flat = common::study(&envelope(text("")));
    let flat_d = distances(&flat, Par::Threads(0));
    let level = common::study(&envelope(text("[road]\ngd_n0 = 1e-24\n")));
    let level_d = distances(&level, Par::Threads(0));
    for (a, b) in flat_d.iter().zip(&level_d) {
        let (a, b) = (a.unwrap(), b.unwrap());
        assert!((a - b).abs() <= 1e-6 * a, "{a} vs {b}");
    }
    let rough = common::study(&envelope(text("[road]\niso8608 = \"C\"\n")));
    let rough_d = distances(&rough, Par::Threads(0));
    assert!(
        flat_d.iter().zip(&rough_d).any(|(a, b)| a != b),
        "a class C road must change the bump's own part under envelope contact"
    );
}

/// Rolling contact on a rough road envelops road and bump with each tyre's rigid circle: on a
/// road of vanishing roughness every distance is the flat road's closed-form rolling path's to
/// 1e-4 relative (the tabulated path interpolates its kink where the wheel leaves the ground
/// over a 1 mm grid; up to 1.1e-5 is seen), and a class C road moves them.
#[test]
fn under_rolling_contact_a_level_road_gives_the_flat_roads_distances() {
    let rolling = |t: String| t.replace("contact = \"point\"", "contact = \"rolling\"");
    let flat_d = distances(&common::study(&rolling(text(""))), Par::Threads(0));
    let level = common::study(&rolling(text("[road]\ngd_n0 = 1e-24\n")));
    let level_d = distances(&level, Par::Threads(0));
    for (a, b) in flat_d.iter().zip(&level_d) {
        let (a, b) = (a.unwrap(), b.unwrap());
        assert!((a - b).abs() <= 1e-4 * a, "{a} vs {b}");
    }
    let rough = common::study(&rolling(text("[road]\niso8608 = \"C\"\n")));
    let rough_d = distances(&rough, Par::Threads(0));
    assert!(
        flat_d.iter().zip(&rough_d).any(|(a, b)| a != b),
        "a class C road must change the bump's own part under rolling contact"
    );
}

/// Each case's distance by both criteria, `d_class`, vehicle error and whether a tyre left the
/// road.
fn outcomes(study: &Study) -> Vec<(f64, f64, Option<f64>, f64, bool)> {
    run_study(study, Par::Threads(0))
        .unwrap()
        .iter()
        .map(|r| {
            let x = r.result.as_ref().unwrap();
            let crossing = x.signals[0].decay_crossing.clone().unwrap();
            let w = x.weighing.as_ref().unwrap();
            (
                x.required_distance.clone().unwrap(),
                crossing,
                w.d_class,
                w.error_vehicle,
                x.lift_off.is_some(),
            )
        })
        .collect()
}

/// Under unilateral tyres the crossing on a rough road is run twice, on the road alone and on
/// road and bump, and the bump's own response is the difference. Where no tyre leaves the road
/// the unilateral law is the linear one, so every figure is the linear superposition's
/// (another computation: one run of the bump alone plus the road's forces stepped on their
/// own) to 1e-9.
#[test]
fn unilateral_tyres_that_stay_on_a_rough_road_give_the_linear_superposition() {
    let road = text("[road]\niso8608 = \"B\"\n")
        .replace("min = 2.0\nmax = 6.0", "min = 2.0\nmax = 4.0")
        .replace("min = 0.0\nmax = 12500.0", "min = 9000.0\nmax = 12500.0");
    let linear = outcomes(&common::study(&road));
    let unilateral = outcomes(&common::study(
        &road.replace("tyre = \"linear\"", "tyre = \"unilateral\""),
    ));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-6);
    for (a, b) in linear.iter().zip(&unilateral) {
        assert!(!b.4, "a laden truck keeps its tyres on a class B road");
        assert!(close(a.0, b.0) && close(a.1, b.1), "{a:?} vs {b:?}");
        assert_eq!(a.2, b.2, "d_class");
        assert!(close(100.0 * a.3, 100.0 * b.3), "{a:?} vs {b:?}");
    }
}

/// On a road of vanishing roughness the road alone leaves the truck at rest, so the run on road
/// and bump is the flat road's crossing, lift-offs and all: an empty truck fast enough for its
/// tyres to leave the road gives the flat road's unilateral distances (to 1e-9) and lift-offs.
#[test]
fn unilateral_tyres_on_a_level_road_give_the_flat_roads_lift_offs_and_distances() {
    let fast_empty = text("")
        .replace("tyre = \"linear\"", "tyre = \"unilateral\"")
        .replace("min = 2.0\nmax = 6.0", "min = 5.0\nmax = 7.0")
        .replace("min = 0.0\nmax = 12500.0", "min = 0.0\nmax = 500.0");
    let flat = outcomes(&common::study(&fast_empty));
    let level = outcomes(&common::study(&format!(
        "{fast_empty}[road]\ngd_n0 = 1e-24\n"
    )));
    assert!(flat.iter().any(|a| a.4), "some tyre leaves the road");
    for (a, b) in flat.iter().zip(&level) {
        assert_eq!(a.4, b.4, "lift-off");
        for (x, y) in [(a.0, b.0), (a.1, b.1)] {
            assert!((x - y).abs() <= 1e-9 * x, "{a:?} vs {b:?}");
        }
    }
}

/// The number in column `name` of every row of a CSV file, `inf` where empty.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let (header, rows) = common::read_csv(path);
    rows.iter()
        .map(|r| {
            common::col(&header, r, name)
                .parse()
                .unwrap_or(f64::INFINITY)
        })
        .collect()
}

/// `quantiles.csv` holds the order statistics of the summary's own columns (the errors' as
/// magnitudes, the largest axle error of each crossing over its axles' columns): the
/// `ceil(p·n)`-th smallest (1-based), found here by sorting, inside its interval.
#[test]
fn written_quantiles_are_the_summarys_order_statistics() {
    let dir = common::workdir();
    std::fs::write(dir.path().join("studies/d.toml"), text("")).unwrap();
    let out = common::run_in(dir.path(), ["study", "studies/d.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let results = dir.path().join("results/d");
    let (qh, qrows) = common::read_csv(&results.join("quantiles.csv"));
    let summary = results.join("summary.csv");
    let magnitude =
        |name: &str| -> Vec<f64> { column(&summary, name).iter().map(|x| x.abs()).collect() };
    // The largest axle error of each crossing: the 6x4's three axles.
    let axles: Vec<Vec<f64>> = (1..=3)
        .map(|i| magnitude(&format!("error_axle{i}_pct")))
        .collect();
    let largest: Vec<f64> = (0..axles[0].len())
        .map(|c| axles.iter().map(|a| a[c]).fold(0.0, f64::max))
        .collect();
    for (output, values) in [
        (
            "required_distance_m",
            column(&summary, "required_distance_m"),
        ),
        ("d_class_m", column(&summary, "d_class_m")),
        ("abs_error_vehicle_pct", magnitude("error_vehicle_pct")),
        ("abs_error_axle_max_pct", largest),
    ] {
        let mut values = values;
        values.sort_by(f64::total_cmp);
        assert!(
            qrows
                .iter()
                .any(|r| common::col(&qh, r, "output") == output),
            "no quantiles of {output}"
        );
        for r in qrows
            .iter()
            .filter(|r| common::col(&qh, r, "output") == output)
        {
            let p: f64 = common::col(&qh, r, "p").parse().unwrap();
            let want = values[(p * values.len() as f64).ceil() as usize - 1];
            let got: f64 = common::col(&qh, r, "value").parse().unwrap();
            assert_eq!(got, want, "{output} at p = {p}");
            let (lo, hi): (f64, f64) = (
                common::col(&qh, r, "lo").parse().unwrap(),
                common::col(&qh, r, "hi").parse().unwrap(),
            );
            assert!(lo <= got && got <= hi, "{output} p = {p}: [{lo}, {hi}]");
        }
    }
    assert!(results.join("plots/exceedance.png").exists());
    assert!(results.join("plots/convergence.png").exists());
}

/// `d_p` from each case's pointwise verdicts, by the rule written out here: the smallest grid
/// distance from which at least a fraction `p` of the crossings are within class 1 at every
/// distance on; it does not decrease with `p`, and at it the exceedance curve is at most
/// `1 - p`.
#[test]
fn the_design_distance_follows_the_cases_pointwise_verdicts() {
    let mut last = 0.0;
    for p in [0.5, 0.8, 0.95] {
        let study = common::study(
            &text("[road]\niso8608 = \"A\"\n").replace("seed = 5", &format!("seed = 5\np = {p}")),
        );
        let run = speedbump::pipeline::run(&study, Par::Threads(0)).unwrap();
        let class = 2; // "1" in OIML_CLASSES order
        let g = &run.drawn.as_ref().unwrap()[0];
        let n = run.rows.len();
        let mut want = f64::INFINITY;
        for (j, d) in g.distances.iter().enumerate().rev() {
            let within = run
                .rows
                .iter()
                .filter(|r| {
                    let w = r.result.as_ref().unwrap().weighing.as_ref().unwrap();
                    w.is_within(class, j)
                })
                .count();
            if (within as f64) < p * n as f64 {
                break;
            }
            want = *d;
        }
        let got = g.design.iter().find(|x| x.class == "1").unwrap().quantile;
        assert_eq!(got.value, want, "p = {p}");
        assert!(got.value >= last, "p = {p}: {} < {last}", got.value);
        last = got.value;
        if want.is_finite() {
            let j = g.distances.iter().position(|d| *d == want).unwrap();
            let beyond = g.exceedance.iter().find(|e| e.0 == "1").unwrap().1[j];
            assert!(beyond <= 1.0 - p + 1e-12, "p = {p}: {beyond}");
        }
    }
}

/// An input that changes nothing the decay depends on (the payload's CoG height moves only
/// load transfer) has first-order and total indices of zero, within their intervals, while the
/// speed's are not.
#[test]
fn an_input_that_changes_nothing_has_zero_sobol_indices() {
    let study = common::study(&format!(
        "{}\n[sensitivity]\nsobol = true\n[[random]]\npath = \"payload.cog_height\"\ndist = \
         \"uniform\"\nmin = 1.6\nmax = 2.4\n",
        text("")
    ));
    let run = speedbump::pipeline::run(&study, Par::Threads(0)).unwrap();
    assert_eq!(run.rows.len(), 32 * (4 + 2));
    let groups = run.drawn.as_ref().unwrap();
    let rows = &groups[0].sobol;
    let of = |input: &str| {
        rows.iter()
            .find(|r| r.output == "required_distance_m" && r.input == input)
            .unwrap()
            .indices
    };
    let cog = of("payload.cog_height");
    assert_eq!(cog.total, 0.0);
    assert!(cog.first_lo <= 0.0 && 0.0 <= cog.first_hi, "{cog:?}");
    assert!(cog.total_lo <= 0.0 && 0.0 <= cog.total_hi, "{cog:?}");
    let speed = of("speed_kmh");
    assert!(speed.total > 0.1 && speed.total_lo > 0.0, "{speed:?}");
}

/// On a rough road whose realisation is one of the inputs, the runs of a Saltelli design that
/// share it cross the same road: an input that changes nothing (the payload's CoG height) has
/// total indices of exactly zero for every output, `d_class` included, which the road moves;
/// the road's own total index for `d_class` is not zero. (Were each run to cross its own road,
/// the roads' differences would show in every total index, the CoG height's among them.)
#[test]
fn on_a_rough_road_the_realisation_is_an_input_and_nothing_else_carries_it() {
    let study = common::study(&format!(
        "{}\n[road]\niso8608 = \"B\"\napproach = 10.0\n[sensitivity]\nsobol = true\n\
         [[random]]\npath = \"payload.cog_height\"\ndist = \"uniform\"\nmin = 1.6\nmax = 2.4\n\
         [[random]]\npath = \"road.realisation\"\ndist = \"uniform\"\n",
        text("").replace("n = 32", "n = 16")
    ));
    let run = speedbump::pipeline::run(&study, Par::Threads(0)).unwrap();
    assert_eq!(run.rows.len(), 16 * (5 + 2));
    let rows = &run.drawn.as_ref().unwrap()[0].sobol;
    let of = |output: &str, input: &str| {
        rows.iter()
            .find(|r| r.output == output && r.input == input)
            .unwrap_or_else(|| panic!("no {output} × {input}"))
            .indices
    };
    for output in ["required_distance_m", "d_class_m"] {
        let cog = of(output, "payload.cog_height");
        assert_eq!(cog.total, 0.0, "{output}: {cog:?}");
    }
    let road = of("d_class_m", "road_realisation");
    assert!(road.total > 0.05, "{road:?}");
}

/// Three shards of a drawn study with a scale and a Saltelli design, merged, give the whole
/// run's summary and its quantiles, `d_p` and Sobol tables, byte for byte: the merge analyses
/// what the shards' parts carry as the whole run analyses its rows. Without the study the
/// merge of drawn parts is refused, with exit code 2 and nothing written.
#[test]
fn merged_shards_of_a_drawn_study_give_the_whole_runs_tables() {
    let dir = common::workdir();
    let file = "studies/d.toml";
    std::fs::write(
        dir.path().join(file),
        text("[sensitivity]\nsobol = true\n").replace("n = 32", "n = 16"),
    )
    .unwrap();
    let ok = |args: &[&str]| {
        let out = common::run_in(dir.path(), args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    ok(&["study", file, "--out", "whole", "--quiet"]);
    // The shards run at once, as a job array runs them: each records the study file, and none
    // may trip over another's writing of it.
    let shards: Vec<_> = (0..3)
        .map(|k| {
            let shard = format!("{k}/3");
            common::bin()
                .current_dir(dir.path())
                .args([
                    "study", file, "--out", "sharded", "--shard", &shard, "--quiet",
                ])
                .args(["--threads", "1"])
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for shard in shards {
        let out = shard.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
    }
    // A shard, like a run, does not write into a folder of other files (the run after it
    // would take the folder for its own and replace it whole).
    std::fs::create_dir(dir.path().join("mine")).unwrap();
    std::fs::write(dir.path().join("mine/notes.txt"), "mine").unwrap();
    let out = common::run_in(
        dir.path(),
        ["study", file, "--out", "mine", "--shard", "0/3"],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.path().join("mine/parts").exists());
    // The recorded study file is used when none is given; a moved one must be named.
    let record = dir.path().join("sharded/parts/study-file.txt");
    let recorded = std::fs::read_to_string(&record).unwrap();
    std::fs::write(&record, "/nowhere/d.toml").unwrap();
    let out = common::run_in(dir.path(), ["merge", "sharded"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--study"), "{err}");
    assert!(
        err.contains("/nowhere/d.toml, which is no longer there"),
        "{err}"
    );
    assert!(!dir.path().join("sharded/summary.csv").exists());
    std::fs::write(&record, recorded).unwrap();
    let said = ok(&["merge", "sharded"]);
    assert!(said.contains("merged 3 parts"), "{said}");
    for name in ["summary.csv", "quantiles.csv", "design.csv", "sobol.csv"] {
        let read = |folder: &str| std::fs::read_to_string(dir.path().join(folder).join(name));
        let whole = read("whole").unwrap();
        assert_eq!(read("sharded").unwrap(), whole, "{name}");
        assert!(whole.lines().count() > 2, "{name}");
    }
    // Read a few cases at a time, in ranges across the shards, the merge analyses the same.
    let study = speedbump::study::load_study(&dir.path().join(file)).unwrap();
    let sharded = dir.path().join("sharded");
    let merge_by = |stop: bool| {
        let stop = std::sync::atomic::AtomicBool::new(stop);
        speedbump::report::merge::merge_by(&sharded, Some(&study), 5, &stop)
    };
    merge_by(false).unwrap();
    for name in ["summary.csv", "quantiles.csv", "design.csv", "sobol.csv"] {
        let read = |folder: &str| std::fs::read_to_string(dir.path().join(folder).join(name));
        assert_eq!(read("sharded").unwrap(), read("whole").unwrap(), "{name}");
    }
    // A merge that is stopped, or cannot write one of its tables, leaves every file as it was
    // and no temporary file beside them: the summary is not put in place without the tables.
    let listing = || {
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&sharded)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_file())
            .map(|p| {
                (
                    p.file_name().unwrap().to_string_lossy().into(),
                    std::fs::read(&p).unwrap(),
                )
            })
            .collect();
        files.sort();
        files
    };
    let before = listing();
    let err = merge_by(true).unwrap_err();
    assert!(
        matches!(err, speedbump::report::merge::MergeError::Stopped { .. }),
        "{err}"
    );
    assert_eq!(listing(), before);
    let summary = sharded.join("summary.csv");
    std::fs::write(&summary, "stale").unwrap();
    let before = listing();
    let blocker = sharded.join(format!(".sobol.csv.tmp{}", std::process::id()));
    std::fs::create_dir(&blocker).unwrap();
    let err = merge_by(false).unwrap_err();
    assert!(format!("{err:#}").contains("sobol.csv"), "{err:#}");
    std::fs::remove_dir(&blocker).unwrap();
    assert_eq!(listing(), before);
    // Once its files are in place, the merge makes the folder whole: an earlier run's files
    // beside the parts, which would contradict the merged summary, are gone.
    std::fs::write(sharded.join("report.md"), "stale").unwrap();
    std::fs::create_dir_all(sharded.join("plots")).unwrap();
    merge_by(false).unwrap();
    assert!(!sharded.join("report.md").exists() && !sharded.join("plots").exists());
    assert!(sharded.join("parts").is_dir() && sharded.join("sobol.csv").is_file());
    // Another study's draws are not analysed as these.
    let other = "studies/other.toml";
    let text = std::fs::read_to_string(dir.path().join(file)).unwrap();
    std::fs::write(dir.path().join(other), text.replace("seed = 5", "seed = 6")).unwrap();
    let out = common::run_in(dir.path(), ["merge", "sharded", "--study", other]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not run from"), "{err}");
}

/// Runs `text` as `studies/bad.toml` in a scratch folder: refused with exit code 2 and nothing
/// written; returns the error output.
fn refused(text: &str) -> String {
    let dir = common::workdir();
    std::fs::write(dir.path().join("studies/bad.toml"), text).unwrap();
    let out = common::run_in(dir.path(), ["study", "studies/bad.toml"]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!dir.path().join("results").exists(), "wrote results: {err}");
    err
}

/// Every bad drawn input names the file, its line, the key and what is allowed, a key its law
/// does not take included.
#[test]
fn bad_drawn_inputs_are_refused_with_file_line_key_and_range() {
    let base = text("");
    // The base study on a class B road with one more drawn input, `random[3]`.
    let on_road = |random: &str| format!("{base}[road]\niso8608 = \"B\"\n[[random]]\n{random}");
    let cases: Vec<(String, &str, &str)> = vec![
        (
            base.replace("sd = 3000.0", "sd = -1.0"),
            "random[2].sd",
            "> 0",
        ),
        (
            base.replace("min = 15000.0", "min = 90000.0\nmax = 95000.0"),
            "random[2].max",
            "probability",
        ),
        (
            base.replace("dist = \"normal\"", "dist = \"gamma\""),
            "random[2].dist",
            "uniform",
        ),
        (
            base.replace("tandem.damping", "tandem.dampening"),
            "random[2].path",
            "path",
        ),
        (
            base.replace("max = 6.0", "max = 6.0\nmean = 4.0"),
            "random[0].mean",
            "takes no `mean`",
        ),
        (
            base.replace("n = 32", "n = 1000"),
            "sampling.n",
            "power of two",
        ),
        (base.replace("n = 32", "n = 1"), "sampling.n", "2"),
        (
            base.replace("n = 32", "method = \"lhs\"\nn = 2000000"),
            "sampling.n",
            "1 listed combination (of vehicles, loads, models, bumps, speeds) × 2000000 drawn runs",
        ),
        // A drawn study's traffic is its draws: listed shares would weigh its groups of runs.
        (
            base.replace("[[bump]]", "traffic_shares = [1.0]\n[[bump]]"),
            "traffic_shares",
            "drawn `vehicle`",
        ),
        (
            base.replace("seed = 5", "seed = 4294967297"),
            "sampling.seed",
            "4294967295",
        ),
        (
            format!("{base}[road]\niso8608 = \"B\"\nband = [0.5, 0.2]\n"),
            "road.band",
            "0 < n_lo < n_hi <= 50, in cycles/m",
        ),
        (
            format!("{base}[[random]]\npath = \"vehicle\"\ndist = \"discrete\"\nshares = [-1.0]\n"),
            "random[3].shares",
            "must be >= 0",
        ),
        (
            format!("{base}[road]\niso8608 = \"B\"\nband = [0.01, 80.0]\n"),
            "road.band",
            "cycles/m",
        ),
        (
            format!("{base}[[random]]\npath = \"vehicle\"\ndist = \"discrete\"\nshares = [0.0]\n"),
            "random[3].shares",
            "positive sum",
        ),
        (
            format!("{base}[road]\niso8608 = \"B\"\n[sensitivity]\nsobol = true\n"),
            "sensitivity.sobol",
            "road.realisation",
        ),
        (
            format!("{base}[[random]]\npath = \"road.realisation\"\ndist = \"uniform\"\n"),
            "random[3].path",
            "needs `[road]`",
        ),
        (
            on_road("path = \"road.realisation\"\ndist = \"uniform\"\nmax = 0.5\n"),
            "random[3].max",
            "uniformly on [0, 1)",
        ),
        (
            on_road("path = \"road.realisation\"\ndist = \"normal\"\n"),
            "random[3].dist",
            "uniformly on [0, 1)",
        ),
        // A drawn payload or roughness keeps the range of its listed form: the ends of its
        // law, or a truncation where the law has none.
        (
            base.replace(
                "path = \"payload_kg\"\ndist = \"uniform\"\nmin = 0.0\nmax = 12500.0",
                "path = \"payload_fraction\"\ndist = \"uniform\"\nmin = 0.0\nmax = 3.0",
            ),
            "random[1].max",
            "0 <= payload_fraction <= 2",
        ),
        (
            base.replace("min = 0.0\nmax = 12500.0", "min = -100.0\nmax = 12500.0"),
            "random[1].min",
            "payload >= 0 kg",
        ),
        (
            on_road("path = \"road.gd_n0\"\ndist = \"discrete\"\nvalues = [0.0, 64e-6]\n"),
            "random[3].values",
            "gd_n0 > 0 m³",
        ),
        (
            on_road("path = \"road.gd_n0\"\ndist = \"normal\"\nmean = 16e-6\nsd = 16e-6\n"),
            "random[3].min",
            "give `min` to truncate",
        ),
        (
            on_road("path = \"road.gd_n0\"\ndist = \"discrete\"\nvalues = [nan, 64e-6]\n"),
            "random[3].values",
            "finite number",
        ),
    ];
    for (study, key, words) in cases {
        let err = refused(&study);
        assert!(
            err.contains("bad.toml:"),
            "{key}: no file and line in: {err}"
        );
        assert!(
            err.contains(&format!("key `{key}`")),
            "{key}: not at its key: {err}"
        );
        assert!(err.contains(words), "{key}: `{words}` not in: {err}");
    }
}

/// `speedbump export` of a drawn case is the case as its run drew it: the payload and the
/// tandem damping of its row (the static loads add up to the curb vehicle and that payload, and
/// the engine's body acceleration peaks where the summary says). A case on a rough road is
/// refused: export writes the bump on a level road only.
#[test]
fn export_of_a_drawn_case_is_the_case_its_run_drew() {
    let dir = common::workdir();
    std::fs::write(dir.path().join("studies/d.toml"), text("")).unwrap();
    let out = common::run_in(dir.path(), ["study", "studies/d.toml", "-q"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = dir.path().join("results/d/summary.csv");
    let payloads = column(&summary, "payload_kg");
    let peaks = column(&summary, "peak_acc_body_ms2");
    let file = dir.path().join("studies/vehicles/sx3255dr434c.toml");
    let curb = speedbump::study::load_vehicle(&file).unwrap().total_mass();
    for case in [3usize, 17] {
        let json = dir.path().join(format!("case{case}.json"));
        let out = common::run_in(
            dir.path(),
            [
                "export",
                "studies/d.toml",
                "--case",
                &case.to_string(),
                "--out",
                json.to_str().unwrap(),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let e: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        let weight: f64 = e["static_load"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_f64().unwrap())
            .sum();
        let want = curb + payloads[case];
        assert!(payloads[case] > 0.0, "case {case} draws no payload");
        assert!(
            (weight / speedbump::G - want).abs() < 1e-6 * want,
            "case {case}: {} kg against {want} kg",
            weight / speedbump::G
        );
        let peak = common::exported_body_peak(&e);
        assert!(
            (peak - peaks[case]).abs() < 1e-3 * peaks[case],
            "case {case}: peak {peak} against the summary's {}",
            peaks[case]
        );
    }
}

/// A case on a rough road under linear tyres is exported as the engine judges it: its `u` is
/// each axle's own part of the bump and its `y` the bump's own response, whose body peak is the
/// summary's. Under point contact that part is the bump itself, so `u` is the level road's,
/// sample for sample, for the same drawn case; under envelope contact the road under the cam
/// changes it. The realisation comes with it. Under unilateral tyres, where road and bump do
/// not superpose, the case is refused and nothing is written.
#[test]
fn export_of_a_rough_road_case_is_the_bumps_own_part() {
    let dir = common::workdir();
    let export = |study: &str, case: usize, json: &std::path::Path| {
        common::run_in(
            dir.path(),
            [
                "export",
                study,
                "--case",
                &case.to_string(),
                "--out",
                json.to_str().unwrap(),
            ],
        )
    };
    let read = |json: &std::path::Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(json).unwrap()).unwrap()
    };
    let road = "[road]\niso8608 = \"B\"\n";
    std::fs::write(dir.path().join("studies/d.toml"), text("")).unwrap();
    for (name, contact) in [("p", "point"), ("e", "envelope")] {
        let t = text(road)
            .replace("name = \"d\"", &format!("name = \"{name}\""))
            .replace("contact = \"point\"", &format!("contact = \"{contact}\""));
        std::fs::write(dir.path().join(format!("studies/{name}.toml")), t).unwrap();
        let out = common::run_in(dir.path(), ["study", &format!("studies/{name}.toml"), "-q"]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for case in [3usize, 17] {
        let flat = dir.path().join(format!("flat{case}.json"));
        assert!(export("studies/d.toml", case, &flat).status.success());
        let flat = read(&flat);
        for name in ["p", "e"] {
            let json = dir.path().join(format!("{name}{case}.json"));
            let out = export(&format!("studies/{name}.toml"), case, &json);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let e = read(&json);
            let peaks = column(
                &dir.path().join(format!("results/{name}/summary.csv")),
                "peak_acc_body_ms2",
            );
            let peak = common::exported_body_peak(&e);
            assert!(
                (peak - peaks[case]).abs() < 1e-3 * peaks[case],
                "{name} case {case}: peak {peak} against the summary's {}",
                peaks[case]
            );
            assert_eq!(e["u"] == flat["u"], name == "p", "{name} case {case}");
            let heights = e["road"]["heights"].as_array().unwrap();
            let rms = (heights
                .iter()
                .map(|h| h.as_f64().unwrap().powi(2))
                .sum::<f64>()
                / heights.len() as f64)
                .sqrt();
            // Class B's band holds an rms of 8 mm (docs/physics.md section 14); one realisation
            // of some 60 m, whose longest waves are longer than the road, lies about it.
            assert!(
                (1e-3..3e-2).contains(&rms),
                "{name} case {case}: rms {rms} m"
            );
        }
    }
    let unilateral = text(road).replace("tyre = \"linear\"", "tyre = \"unilateral\"");
    std::fs::write(dir.path().join("studies/u.toml"), unilateral).unwrap();
    let json = dir.path().join("u.json");
    let out = export("studies/u.toml", 0, &json);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("rough road") && err.contains("unilateral"),
        "{err}"
    );
    assert!(!json.exists());
}

/// Each group of runs of a drawn study is named by what tells it from the others: two listed
/// vehicle files, and one bump swept over two heights under one name, give four groups with
/// four labels (they gave one, `bump b`, four times), each naming its vehicle and its bump's
/// dimensions.
#[test]
fn each_group_of_a_drawn_study_has_a_label_of_its_own() {
    let dir = common::workdir();
    let body = text("")
        .replace(
            "vehicles = [\"vehicles/sx3255dr434c.toml\"]",
            "vehicles = [\"vehicles/sx3255dr434c.toml\", \"vehicles/truck_8x4.toml\"]",
        )
        .replace("height = 0.05", "height = [0.04, 0.05]")
        .replace(
            "[[random]]\npath = \"tandem.damping\"\ndist = \"normal\"\nmean = 30000.0\n\
             sd = 3000.0\nmin = 15000.0\n",
            "",
        )
        .replace("n = 32", "n = 8");
    std::fs::write(dir.path().join("studies/d.toml"), body).unwrap();
    let out = common::run_in(dir.path(), ["study", "studies/d.toml", "-q"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (head, rows) = common::read_csv(&dir.path().join("results/d/design.csv"));
    let at = head.iter().position(|h| h == "group").unwrap();
    let mut labels: Vec<&str> = rows.iter().map(|r| r[at].as_str()).collect();
    labels.dedup();
    let want = [
        "vehicle sx3255dr434c, bump b 40 × 380 mm",
        "vehicle sx3255dr434c, bump b 50 × 380 mm",
        "vehicle truck_8x4, bump b 40 × 380 mm",
        "vehicle truck_8x4, bump b 50 × 380 mm",
    ];
    assert_eq!(labels, want);
}
