//! Sweeps (README "Study files"): a study's grid expanded in its documented order, overrides
//! as a grid and `zip` groups that move together, parallel runs equal to sequential ones, an
//! invalid combination kept as an outcome, the Parquet table equal to the CSV, merged shards
//! equal to a single run, and a run killed or stopped part-way that leaves no partial file.

mod common;
use common::*;

use std::path::{Path, PathBuf};

use polars::prelude::*;
use speedbump::model::Signal;
use speedbump::report::summary;
use speedbump::run::{Par, run_study};

#[test]
fn expansion_sizes_and_order() {
    let s = study(&format!(
        r#"{HEAD}
speeds_kmh = {{ from = 2.0, to = 6.0, step = 2.0 }}
[[load]]
name = "empty"
payload = 0.0
[[load]]
name = "frac"
payload_fraction = [0.5, 1.0]
[[bump]]
name = "a"
kind = "arc"
height = [0.03, 0.05]
width = [0.30, 0.35, 0.40]
[[bump]]
name = "z"
kind = "cosine"
height = [0.02, 0.04]
width = [0.5, 0.6]
zip = ["height", "width"]
"#
    ));
    // 1 vehicle × 3 loads × (2·3 grid + 2 zipped) bumps × 3 speeds.
    assert_eq!(s.speeds_kmh, vec![2.0, 4.0, 6.0]);
    let loads: Vec<&str> = s.loads.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(loads, ["empty", "frac 50%", "frac 100%"]);
    assert_eq!(s.bumps.len(), 8);
    let dims: Vec<(f64, f64)> = s
        .bumps
        .iter()
        .map(|b| (b.profile.height(), b.profile.width()))
        .collect();
    assert_eq!(
        dims,
        [
            (0.03, 0.30),
            (0.03, 0.35),
            (0.03, 0.40),
            (0.05, 0.30),
            (0.05, 0.35),
            (0.05, 0.40),
            (0.02, 0.5),
            (0.04, 0.6),
        ]
    );
    let cases = s.cases();
    assert_eq!(cases.len(), 3 * 8 * 3);
    assert_eq!(s.n_cases(), cases.len());
    // Documented order: vehicle, load, bump, speed (fastest).
    for (i, c) in cases.iter().enumerate() {
        assert_eq!(c.index, i);
        assert_eq!(c.speed_kmh, s.speeds_kmh[i % 3]);
        assert_eq!(c.bump, (i / 3) % 8);
        assert_eq!(c.load, (i / 24) % 3);
    }
}

#[test]
fn overrides_expand_as_a_grid_and_zip_groups_move_together() {
    let s = study(&format!(
        r#"{HEAD}
speeds_kmh = 5.4
zip = [["front_suspension.damping", "tandem.damping"]]
[overrides]
tandem.damping = [20e3, 30e3, 40e3]
front_suspension.damping = [16e3, 24e3, 32e3]
body.mass = [9000.0, 10000.0]
{LADEN_TYPE_B}"#
    ));
    assert_eq!(
        s.params,
        ["body.mass", "front_suspension.damping", "tandem.damping"]
    );
    // body.mass (2) × the zip group (3): 6 variants, body.mass slowest.
    assert_eq!(
        s.param_values,
        [
            [9000.0, 16e3, 20e3],
            [9000.0, 24e3, 30e3],
            [9000.0, 32e3, 40e3],
            [10000.0, 16e3, 20e3],
            [10000.0, 24e3, 30e3],
            [10000.0, 32e3, 40e3],
        ]
    );
    for (v, vals) in s.vehicles.iter().zip(&s.param_values) {
        assert_eq!(v.bodies[0].mass, vals[0]);
        assert_eq!(v.suspensions[0].damping, vals[1]);
        assert_eq!(v.suspensions[1].damping, vals[2]);
    }
}

/// An override path quoted as one key (as `zip` writes it) means what the dotted keys mean, mixed
/// with them in one table.
#[test]
fn quoted_override_paths_mean_the_dotted_ones() {
    let text = |overrides: &str| {
        format!(
            r#"{HEAD}
speeds_kmh = 5.4
zip = [["front_suspension.damping", "tandem.damping"]]
[overrides]
{overrides}
{LADEN_TYPE_B}"#
        )
    };
    let dotted = study(&text(
        "tandem.damping = [20e3, 30e3]\nfront_suspension.damping = [16e3, 24e3]\nbody.mass = 9e3",
    ));
    let quoted = study(&text(
        "\"tandem.damping\" = [20e3, 30e3]\n\"front_suspension.damping\" = [16e3, 24e3]\n\
         body.mass = 9e3",
    ));
    assert_eq!(quoted.params, dotted.params);
    assert_eq!(quoted.param_values, dotted.param_values);
    assert_eq!(quoted.params.len(), 3);
    assert_eq!(quoted.param_values.len(), 2);
}

/// An override reaches the model: more tandem damping, a shorter body decay.
#[test]
fn override_changes_the_decay_time() {
    let s = study(&format!(
        r#"{HEAD}
speeds_kmh = 5.4
[overrides]
tandem.damping = [15e3, 30e3, 60e3]
{LADEN_TYPE_B}"#
    ));
    let rows = run_study(&s, Par::Seq).unwrap();
    let decay: Vec<f64> = rows
        .iter()
        .map(|r| {
            r.result
                .as_ref()
                .unwrap()
                .signal(Signal::BodyAcc)
                .unwrap()
                .decay
                .clone()
                .unwrap()
        })
        .collect();
    assert!(decay[0] > decay[1] && decay[1] > decay[2], "{decay:?}");
}

/// Variants that differ only in what does not enter the equations of motion (the payload's
/// CoG height) share one plant, and each gives exactly what its own study gives alone; a
/// variant that differs in a rate does not share, and its numbers move.
#[test]
fn variants_of_the_same_dynamics_give_their_own_results() {
    let with = |overrides: &str| {
        study(&format!(
            "{HEAD}\nspeeds_kmh = [3.6, 5.4]\n[overrides]\n{overrides}\n{LADEN_TYPE_B}"
        ))
    };
    let shared = run_study(&with("payload.cog_height = [1.0, 2.0, 3.0]"), Par::Seq).unwrap();
    for (k, h) in [1.0, 2.0, 3.0].iter().enumerate() {
        let alone = run_study(&with(&format!("payload.cog_height = {h}")), Par::Seq).unwrap();
        for (a, b) in alone.iter().zip(&shared[2 * k..2 * k + 2]) {
            assert_eq!(a.result, b.result, "cog_height {h}");
        }
    }
    assert_eq!(shared[0].result, shared[2].result);
    let rates = run_study(&with("tandem.damping = [15e3, 30e3]"), Par::Seq).unwrap();
    assert_ne!(rates[0].result, rates[2].result);
}

/// The same table whatever the thread count.
#[test]
fn parallel_run_equals_sequential_run() {
    let s = study(&format!(
        r#"{HEAD}
speeds_kmh = {{ from = 1.8, to = 7.0, n = 5 }}
[[load]]
name = "p"
payload_fraction = {{ from = 0.0, to = 1.0, n = 3 }}
[[bump]]
name = "a"
kind = "arc"
height = [0.03, 0.05]
width = 0.38
"#
    ));
    let seq = run_study(&s, Par::Seq).unwrap();
    for threads in [1, 2, 3] {
        let par = run_study(&s, Par::Threads(threads)).unwrap();
        assert_eq!(seq.len(), par.len());
        for (a, b) in seq.iter().zip(&par) {
            assert_eq!(a.case, b.case);
            assert_eq!(a.outcome, b.outcome);
            assert_eq!(a.result, b.result, "case {}", a.case.index);
        }
    }
}

/// An arc taller than half its width inside a sweep is an `invalid` case, not an abort.
#[test]
fn invalid_combination_is_an_outcome() {
    let s = study(&format!(
        r#"{HEAD}
speeds_kmh = 3.6
[[load]]
name = "laden"
payload_fraction = 1.0
[[bump]]
name = "a"
kind = "arc"
height = [0.05, 0.2]
width = 0.38
"#
    ));
    let rows = run_study(&s, Par::Threads(2)).unwrap();
    assert_eq!(rows[0].outcome.as_str(), "ok");
    assert_eq!(rows[1].outcome.as_str(), "invalid");
    assert!(rows[1].reason.contains("width/2"), "{}", rows[1].reason);
}

fn write_study(dir: &Path, name: &str, body: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let vehicles = studies_dir().join("vehicles/sx3255dr434c.toml");
    let text = format!(
        "name = \"{name}\"\nvehicles = [\"{}\"]\n{body}",
        vehicles.display()
    );
    std::fs::write(&path, text).unwrap();
    path
}

const SMALL: &str = r#"
speeds_kmh = [1.8, 3.6, 5.4, 7.0]
[[load]]
name = "p"
payload_fraction = [0.0, 1.0]
[[bump]]
name = "a"
kind = "arc"
height = [0.03, 0.05]
width = 0.38
"#;

fn run_ok(dir: &Path, args: &[&str]) {
    let out = run_in(dir, args);
    // Flagged cases are results: a study run exits 0 unless --strict.
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Cells as text, null and "" alike, for comparing a Parquet table with its CSV.
fn cells(df: &DataFrame, name: &str) -> Vec<String> {
    let c = df.column(name).unwrap().cast(&DataType::String).unwrap();
    c.str()
        .unwrap()
        .iter()
        .map(|v| v.unwrap_or("").to_owned())
        .collect()
}

#[test]
fn parquet_summary_reads_back_equal_to_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let study = write_study(dir.path(), "small", SMALL);
    run_ok(dir.path(), &["study", study.to_str().unwrap(), "-q"]);
    let out = dir.path().join("results/small");
    let pq = ParquetReader::new(std::fs::File::open(out.join("summary.parquet")).unwrap())
        .finish()
        .unwrap();
    let csv = CsvReadOptions::default()
        .with_has_header(true)
        .try_into_reader_with_file_path(Some(out.join("summary.csv")))
        .unwrap()
        .finish()
        .unwrap();
    assert_eq!(pq.height(), 16);
    assert_eq!(pq.get_column_names(), csv.get_column_names());
    for name in pq.get_column_names() {
        assert_eq!(cells(&pq, name), cells(&csv, name), "column {name}");
    }
}

/// A scratch folder where the small study has run whole (`whole/`) and as three shards
/// (`sharded/parts/`).
fn whole_and_shards() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let study = write_study(dir.path(), "small", SMALL);
    let s = study.to_str().unwrap();
    run_ok(dir.path(), &["study", s, "-q", "--out", "whole"]);
    for k in 0..3 {
        let shard = format!("{k}/3");
        run_ok(
            dir.path(),
            &["study", s, "-q", "--out", "sharded", "--shard", &shard],
        );
    }
    dir
}

#[test]
fn merged_shards_equal_a_single_run() {
    let dir = whole_and_shards();
    let out = run_in(dir.path(), ["merge", "sharded"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let read = |p: &str| {
        ParquetReader::new(std::fs::File::open(dir.path().join(p)).unwrap())
            .finish()
            .unwrap()
    };
    let whole = read("whole/summary.parquet");
    let merged = read("sharded/summary.parquet");
    assert!(whole.equals_missing(&merged));
    let csv = |p: &str| std::fs::read(dir.path().join(p)).unwrap();
    assert_eq!(csv("whole/summary.csv"), csv("sharded/summary.csv"));
    // A missing shard is refused, naming what is missing.
    std::fs::remove_file(dir.path().join("sharded/parts/part-1-of-3.parquet")).unwrap();
    let out = run_in(dir.path(), ["merge", "sharded"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing shards: 1"));
    // Parts of a run split another way beside them are named as such.
    std::fs::copy(
        dir.path().join("sharded/parts/part-0-of-3.parquet"),
        dir.path().join("sharded/parts/part-1-of-3.parquet"),
    )
    .unwrap();
    std::fs::copy(
        dir.path().join("sharded/parts/part-0-of-3.parquet"),
        dir.path().join("sharded/parts/part-0-of-2.parquet"),
    )
    .unwrap();
    let out = run_in(dir.path(), ["merge", "sharded"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("split 2 and 3 ways"), "{err}");
}

/// Regression: a part of another study with the same number of cases (its speeds 0.1 km/h
/// higher) was merged without a word, giving a summary of mixed speeds; and `merge --study`
/// with another study file was accepted. Each shard writes the study it resolved beside its
/// part (`study-K-of-N.toml`), and the merge holds the parts, and a study given, to one: both
/// are refused with exit code 2, naming the parts. The same study run from another folder
/// (its `source` path differs) still merges.
#[test]
fn parts_of_different_studies_are_not_merged() {
    let dir = whole_and_shards();
    let other = write_study(
        dir.path(),
        "small",
        &SMALL.replace("[1.8, 3.6, 5.4, 7.0]", "[1.9, 3.7, 5.5, 7.1]"),
    );
    let sub = dir.path().join("elsewhere");
    std::fs::create_dir_all(&sub).unwrap();
    let same = write_study(&sub, "small", SMALL);
    // Shard 1 of 3 of `study` into `sharded/`, over the one there.
    let shard_1 = |study: &Path| {
        let args = [
            "study",
            study.to_str().unwrap(),
            "-q",
            "--out",
            "sharded",
            "--shard",
            "1/3",
        ];
        run_ok(dir.path(), &args);
    };
    shard_1(&same);
    run_ok(dir.path(), &["merge", "sharded"]);
    shard_1(&other);
    let out = run_in(dir.path(), ["merge", "sharded"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("parts 0 and 1 were run from different studies"),
        "{err}"
    );
    shard_1(&same);
    let paper = studies_dir().join("paper.toml");
    let out = run_in(
        dir.path(),
        ["merge", "sharded", "--study", paper.to_str().unwrap()],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("resolves to another study"), "{err}");
}

/// `Study::case(i)` is case `i` of the expansion order (vehicle, load, model, bump, speed, the
/// speed fastest), worked out here from each dimension's place.
#[test]
fn a_case_by_its_number_is_that_case_of_the_expansion() {
    let study = study_file("grid");
    let (nl, nm, nb, ns) = (
        study.loads.len(),
        study.models.len(),
        study.bumps.len(),
        study.speeds_kmh.len(),
    );
    assert!(nl > 1 && nb > 1 && ns > 1);
    let cases = study.cases();
    assert_eq!(cases.len(), study.n_cases());
    for (i, c) in cases.iter().enumerate() {
        let s = study
            .speeds_kmh
            .iter()
            .position(|v| *v == c.speed_kmh)
            .unwrap();
        let at = (((c.vehicle * nl + c.load) * nm + c.model) * nb + c.bump) * ns + s;
        assert_eq!((c.index, at), (i, i));
        assert_eq!(study.case(i), *c);
    }
}

/// The summary written a few rows at a time is the whole table: the same CSV bytes, and a
/// Parquet file of one row group per range whose rows are the table's.
#[test]
fn tables_written_in_row_groups_are_the_whole_tables() {
    let dir = tempfile::tempdir().unwrap();
    let study = speedbump::study::load_study(&write_study(dir.path(), "small", SMALL)).unwrap();
    let rows = run_study(&study, Par::Seq).unwrap();
    assert_eq!(rows.len(), 16);
    let mut whole = summary::summary_frame(&study, &rows).unwrap();
    let csv = summary::to_csv(&mut whole).unwrap();
    let (pq, cs) = (dir.path().join("t.parquet"), dir.path().join("t.csv"));
    let mut ranges = Vec::new();
    summary::write_tables(Some(&pq), Some(&cs), rows.len(), 5, &mut |r| {
        ranges.push(r.clone());
        summary::summary_frame(&study, &rows[r])
    })
    .unwrap();
    assert_eq!(ranges, [0..5, 5..10, 10..15, 15..16]);
    assert_eq!(std::fs::read(&cs).unwrap(), csv);
    let mut reader = ParquetReader::new(std::fs::File::open(&pq).unwrap());
    assert_eq!(reader.get_metadata().unwrap().row_groups.len(), 4);
    assert!(reader.finish().unwrap().equals_missing(&whole));
}

/// A merge that reads the parts a few cases at a time, in ranges that do not line up with the
/// shards, gives the same summary as one that reads them at once, and as a single run.
#[test]
fn a_merge_in_ranges_is_the_whole_merge() {
    let dir = whole_and_shards();
    let merged = speedbump::report::merge::merge_by(
        &dir.path().join("sharded"),
        None,
        4,
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(merged.cases, 16);
    let csv = |p: &str| std::fs::read(dir.path().join(p)).unwrap();
    assert_eq!(csv("whole/summary.csv"), csv("sharded/summary.csv"));
    // A part that holds a case too few is not one of the set.
    let part = dir.path().join("sharded/parts/part-2-of-3.parquet");
    let df = ParquetReader::new(std::fs::File::open(&part).unwrap())
        .finish()
        .unwrap();
    let mut short = df.slice(0, df.height() - 1);
    ParquetWriter::new(std::fs::File::create(&part).unwrap())
        .finish(&mut short)
        .unwrap();
    let err = speedbump::report::merge::merge_by(
        &dir.path().join("sharded"),
        None,
        4,
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap_err();
    assert!(err.is_input(), "{err}");
}

/// Killed at any moment, a run leaves the previous complete results or none: every summary
/// file present parses and holds every case.
#[test]
fn interrupted_run_leaves_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let body = r#"
speeds_kmh = { from = 1.8, to = 7.0, n = 40 }
[[load]]
name = "p"
payload_fraction = { from = 0.0, to = 1.0, n = 5 }
[[bump]]
name = "a"
kind = "arc"
height = [0.03, 0.04, 0.05]
width = 0.38
"#;
    let study = write_study(dir.path(), "big", body);
    let s = study.to_str().unwrap();
    let results = dir.path().join("results/big");
    let check = |results: &Path| {
        if !results.exists() {
            return;
        }
        let csv = std::fs::read_to_string(results.join("summary.csv")).unwrap();
        assert_eq!(csv.lines().count(), 601, "summary.csv truncated");
        let pq = ParquetReader::new(std::fs::File::open(results.join("summary.parquet")).unwrap())
            .finish()
            .unwrap();
        assert_eq!(pq.height(), 600);
    };
    run_ok(dir.path(), &["study", s, "-q"]);
    check(&results);
    for (i, ms) in [5u64, 60, 250, 600, 1200].iter().enumerate() {
        let mut child = bin()
            .current_dir(dir.path())
            .args(["study", s, "-q"])
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(*ms));
        let _ = child.kill();
        let _ = child.wait();
        check(&results);
        // Nothing visible but complete results: staging folders are hidden.
        for e in std::fs::read_dir(dir.path().join("results"))
            .into_iter()
            .flatten()
        {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(name == "big" || name.starts_with('.'), "round {i}: {name}");
        }
    }
    run_ok(dir.path(), &["study", s, "-q"]);
    check(&results);
    assert!(results.exists());
}

/// `Par::Seq` runs on the calling thread, `Par::Threads(n)` inside a pool of `n` threads, which
/// every rayon iterator of the run then uses.
#[test]
fn par_runs_where_it_says() {
    let seq = Par::Seq
        .install(|parallel| (parallel, rayon::current_thread_index()))
        .unwrap();
    assert_eq!(seq, (false, None));
    let pool = Par::Threads(3)
        .install(|parallel| (parallel, rayon::current_num_threads()))
        .unwrap();
    assert_eq!(pool, (true, 3));
}

/// A stop flag set part-way ends the run between cases with `RunError::Stopped`: under
/// `Par::Seq` no case starts after the one whose `done` set it, on a pool at most the cases
/// already running finish; a flag that is never set changes no row.
#[test]
fn a_stopped_run_ends_between_cases() {
    use speedbump::pipeline::{self, PipelineError};
    use speedbump::run::RunError;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let s = study(&format!(
        r#"{HEAD}
speeds_kmh = {{ from = 1.8, to = 7.0, n = 8 }}
{LADEN_TYPE_B}
"#
    ));
    let n = s.n_cases();
    for (par, most) in [(Par::Seq, 3), (Par::Threads(2), 3 + 2)] {
        let stop = AtomicBool::new(false);
        let count = AtomicUsize::new(0);
        let done = || {
            if count.fetch_add(1, Ordering::SeqCst) + 1 == 3 {
                stop.store(true, Ordering::SeqCst);
            }
        };
        let r = pipeline::run_until(&s, None, par, &done, &stop);
        assert!(
            matches!(r, Err(PipelineError::Cases(RunError::Stopped))),
            "{par:?}: {r:?}"
        );
        let ran = count.load(Ordering::SeqCst);
        assert!(
            (3..=most).contains(&ran) && ran < n,
            "{par:?}: {ran} of {n} cases ran"
        );
    }
    let never = AtomicBool::new(false);
    let until = pipeline::run_until(&s, None, Par::Threads(2), &|| {}, &never).unwrap();
    let plain = pipeline::run(&s, Par::Seq).unwrap();
    assert_eq!(until.rows.len(), n);
    for (a, b) in until.rows.iter().zip(&plain.rows) {
        assert_eq!((a.case, &a.result), (b.case, &b.result));
    }
}
