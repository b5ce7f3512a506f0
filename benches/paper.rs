//! Benchmarks of the seed study: building the discretisation, one case under the paper's model
//! (point contact, linear undamped tyres, the crossing criterion) and under the realistic one
//! (envelope contact, unilateral damped tyres, the envelope criterion: the defaults), with and
//! without the seat's comfort filter, each as `run_case` runs it and by plain stepping for
//! reference, an articulated vehicle's case beside the 6x4's, the effective road's table, the
//! whole
//! study; and, for scale, the known-answer samples: the quarter car's discretisation and the
//! undamped oscillator's free steps; and a drawn study on a flat and on a rough road.
//!
//! Run: `cargo bench --bench paper`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};

/// The binary's allocator (`src/main.rs`), so that the figures are the command's.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
use speedbump::run::{Par, run_study};
use speedbump::samples::{
    Oscillator, QuarterCar, paper_tyres, sx3255dr434c, tractor_semitrailer, type_b,
};
use speedbump::sim::{
    DecayCriterion, Discretized, Plant, Settings, TyreLaw, Workspace, run_case, run_case_stepped,
};
use speedbump::study::{Bump, ContactKind, load_study};

fn benches(c: &mut Criterion) {
    let laden = sx3255dr434c().with_payload(12_500.0);
    let realistic = Settings::default();
    c.bench_function("build plant and discretisation (laden, dt = 1 ms)", |b| {
        b.iter(|| Plant::new(black_box(laden.clone()), realistic.dt).unwrap())
    });
    // The paper's model: its undamped tyres following the profile, bilateral, last crossing.
    let paper = Settings {
        tyre: TyreLaw::Linear,
        decay: DecayCriterion::Crossing,
        ..Settings::default()
    };
    let paper_plant = Plant::new(paper_tyres(laden.clone()), paper.dt).unwrap();
    let point = vec![type_b(); 3];
    let mut ws = Workspace::default();
    let mut g = c.benchmark_group("one case (laden, type B, 7.0 km/h, dt = 1 ms)");
    g.bench_function("paper's model: point, linear, ct = 0", |b| {
        b.iter(|| run_case(&paper_plant, black_box(&point), 7.0 / 3.6, &paper, &mut ws))
    });
    let plant = Plant::new(laden.clone(), realistic.dt).unwrap();
    let bump = Bump {
        name: "type-B".into(),
        profile: type_b().profile().clone(),
        contact: ContactKind::Envelope,
    };
    let envelope = bump.paths(&plant.vehicle).unwrap();
    g.bench_function("realistic: envelope, unilateral, damped", |b| {
        b.iter(|| run_case(&plant, black_box(&envelope), 7.0 / 3.6, &realistic, &mut ws))
    });
    // The same with the seat's ISO 2631-1 filter appended and its metrics taken.
    let comfort = Plant::with_comfort(laden.clone(), realistic.dt).unwrap();
    g.bench_function("realistic, with ride comfort at the seat", |b| {
        b.iter(|| {
            run_case(
                &comfort,
                black_box(&envelope),
                7.0 / 3.6,
                &realistic,
                &mut ws,
            )
        })
    });
    g.bench_function(
        "paper's model, plain stepping of every sample (the reference)",
        |b| {
            b.iter(|| run_case_stepped(&paper_plant, black_box(&point), 7.0 / 3.6, &paper, &mut ws))
        },
    );
    g.finish();
    // An articulated vehicle's case against the 6x4's, same bump, speed and model (the
    // defaults): five axles and a coupled mass matrix against three axles.
    let mut g =
        c.benchmark_group("one case, 5-axle tractor-semitrailer vs 6x4 (laden, type B, 7.0 km/h)");
    g.bench_function("6x4 (sx3255dr434c)", |b| {
        b.iter(|| run_case(&plant, black_box(&envelope), 7.0 / 3.6, &realistic, &mut ws))
    });
    let semi = Plant::new(tractor_semitrailer().with_payload(23_200.0), realistic.dt).unwrap();
    let semi_paths = bump.paths(&semi.vehicle).unwrap();
    g.bench_function("tractor_semitrailer", |b| {
        b.iter(|| {
            run_case(
                &semi,
                black_box(&semi_paths),
                7.0 / 3.6,
                &realistic,
                &mut ws,
            )
        })
    });
    g.finish();
    c.bench_function(
        "effective road tables of the preset's two cams over type B",
        |b| b.iter(|| bump.paths(black_box(&plant.vehicle)).unwrap()),
    );
    let study =
        load_study(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper.toml")).unwrap();
    c.bench_function("paper study (16 cases: 2 models, 1 thread)", |b| {
        b.iter(|| run_study(black_box(&study), Par::Seq).unwrap())
    });
    c.bench_function("paper study (16 cases: 2 models, all cores)", |b| {
        b.iter(|| run_study(black_box(&study), Par::Threads(0)).unwrap())
    });
}

fn samples(c: &mut Criterion) {
    let (a, b) = QuarterCar::truck_corner().state_space();
    c.bench_function(
        "quarter car: first-order-hold discretisation (dt = 1 ms)",
        |bench| bench.iter(|| Discretized::new(black_box(a.as_ref()), b.as_ref(), 1e-3)),
    );
    let o = Oscillator { omega: 9.4 };
    let zero = faer::Mat::<f64>::zeros(2, 1);
    let d = Discretized::new(o.a().as_ref(), zero.as_ref(), 1e-3);
    c.bench_function("undamped oscillator: 10 000 free steps", |bench| {
        bench.iter(|| {
            let (mut x, mut next) = (vec![1.0, 0.0], vec![0.0; 2]);
            for _ in 0..10_000 {
                d.step_free(black_box(&x), &mut next);
                std::mem::swap(&mut x, &mut next);
            }
            x
        })
    });
}

/// A drawn study of 32 crossings of the laden 6x4 over type B at 2-6 km/h under linear tyres
/// with a 3 m scale, on a flat road and on an ISO 8608 class B road under point and envelope
/// contact (docs/physics.md section 14), and under unilateral tyres on both, one thread: the cost
/// per case of a rough road.
fn rough(c: &mut Criterion) {
    let text = |contact: &str, road: &str| {
        format!(
            r#"name = "r"
vehicles = ["vehicles/sx3255dr434c.toml"]
[[load]]
name = "laden"
payload_fraction = 1.0
[[bump]]
name = "b"
kind = "arc"
height = 0.05
width = 0.38
contact = "{contact}"
[settings]
tyre = "linear"
[scale]
platform_length = 3.0
[sampling]
n = 32
seed = 1
[[random]]
path = "speed_kmh"
dist = "uniform"
min = 2.0
max = 6.0
{road}"#
        )
    };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let study = |contact: &str, road: &str| {
        let src = speedbump::study::Source::from_text("r.toml", text(contact, road));
        speedbump::study::resolve_study(&src, &dir, false).unwrap()
    };
    let unilateral = |road: &str| {
        let t = text("point", road).replace("tyre = \"linear\"", "tyre = \"unilateral\"");
        let src = speedbump::study::Source::from_text("r.toml", t);
        speedbump::study::resolve_study(&src, &dir, false).unwrap()
    };
    let mut g = c.benchmark_group("drawn study, 32 cases, 3 m scale, 1 thread");
    g.sample_size(10);
    for (name, contact, road) in [
        ("flat road, point contact, linear tyres", "point", ""),
        (
            "ISO 8608 class B, point contact, linear tyres",
            "point",
            "[road]\niso8608 = \"B\"\n",
        ),
        ("flat road, envelope contact, linear tyres", "envelope", ""),
        (
            "ISO 8608 class B, envelope contact, linear tyres",
            "envelope",
            "[road]\niso8608 = \"B\"\n",
        ),
    ] {
        let s = study(contact, road);
        g.bench_function(name, |b| {
            b.iter(|| run_study(black_box(&s), Par::Seq).unwrap())
        });
    }
    // Unilateral tyres: the flat road's crossing, and on the rough road two runs of the
    // unilateral law over the whole road (docs/physics.md section 14).
    for (name, road) in [
        ("flat road, point contact, unilateral tyres", ""),
        (
            "ISO 8608 class B, point contact, unilateral tyres",
            "[road]\niso8608 = \"B\"\n",
        ),
    ] {
        let s = unilateral(road);
        g.bench_function(name, |b| {
            b.iter(|| run_study(black_box(&s), Par::Seq).unwrap())
        });
    }
    g.finish();
}

criterion_group!(paper, benches, samples, rough);
criterion_main!(paper);
