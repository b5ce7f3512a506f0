//! The 2 420-case design grid (`studies/grid.toml`) end to end under the defaults (envelope
//! contact, unilateral damped tyres, the envelope criterion) and under the paper's model, with
//! and without writing the tables, and drawing its charts.
//!
//! Run: `cargo bench --bench sweep`. Cases per second = 2 420 / the time per iteration.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use speedbump::report::{figures, summary};
use speedbump::run::{Par, run_study};
use speedbump::sim::{DecayCriterion, TyreLaw};
use speedbump::study::{ContactKind, Model, load_study};

fn benches(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/grid.toml");
    let study = load_study(&path).unwrap();
    assert_eq!(study.n_cases(), 2420);
    let mut g = c.benchmark_group("grid (2 420 cases)");
    g.sample_size(10);
    g.bench_function("run, all cores", |b| {
        b.iter(|| run_study(black_box(&study), Par::Threads(0)).unwrap())
    });
    g.bench_function("run, 1 thread", |b| {
        b.iter(|| run_study(black_box(&study), Par::Threads(1)).unwrap())
    });
    // The same grid under the paper's model, for the cost of the realistic one (the defaults).
    let mut paper = study.clone();
    paper.models = vec![Model {
        name: "paper".into(),
        contact: Some(ContactKind::Point),
        tyre: TyreLaw::Linear,
        tyre_damping: Some(0.0),
    }];
    paper.settings.decay = DecayCriterion::Crossing;
    g.bench_function(
        "run under the paper's model (point, linear, ct = 0), all cores",
        |b| b.iter(|| run_study(black_box(&paper), Par::Threads(0)).unwrap()),
    );
    g.bench_function(
        "run and write summary.csv + summary.parquet (in memory)",
        |b| {
            b.iter(|| {
                let rows = run_study(black_box(&study), Par::Threads(0)).unwrap();
                let mut df = summary::summary_frame(&study, &rows).unwrap();
                let csv = summary::to_csv(&mut df).unwrap();
                let pq = summary::to_parquet(&mut df).unwrap();
                (csv.len(), pq.len())
            })
        },
    );
    let rows = run_study(&study, Par::Threads(0)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    g.bench_function("charts (distance, peaks, 4 design maps)", |b| {
        let digest = speedbump::digest::Digest::of(&study, &rows, true);
        b.iter(|| figures::draw_all(dir.path(), black_box(&study), &digest).unwrap())
    });
    g.finish();
}

criterion_group!(sweep, benches);
criterion_main!(sweep);
