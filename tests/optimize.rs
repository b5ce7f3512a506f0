//! Decisions built on the model (docs/physics.md sections A and B): bump design optimisation
//! against a brute-force grid, its penalties and constraints, the robust optimum, and the
//! sensitivity screening against hand finite differences.

mod common;
use common::*;

use proptest::prelude::*;
use speedbump::model::Signal;
use speedbump::optimize::OptimizeError;
use speedbump::optimize::design::{DesignProblem, optimize, optimize_until};
use speedbump::optimize::sensitivity::{screen, screen_until};
use speedbump::run::{Par, RunError};
use speedbump::sim::{Plant, Workspace, run_case};
use speedbump::study::{Source, resolve_study};

/// A small problem with a unique answer: laden preset, fixed crossing speed, coarse dt (only
/// the search is under test; both the optimiser and the grid see the same objective). Point
/// contact, whose arcs' critical speeds sqrt(g·r) put the enforcement limit inside the bounds.
fn problem_text(method: &str) -> String {
    format!(
        r#"{HEAD}
speeds_kmh = [3.6]
{LADEN_TYPE_B}
[settings]
dt = 0.002
[optimize]
kind = "arc"
contact = "point"
speeds_kmh = [3.6]
[optimize.constraints]
enforcement = true
scale_speed_kmh = 6.5
[optimize.solver]
{method}
"#
    )
}

/// The optimiser finds the optimum a fine brute-force grid finds, to within the grid spacing:
/// its cost is no worse than the grid's best, and the grid's best cost is reached within one
/// grid spacing of the optimiser's point.
#[test]
fn optimiser_matches_a_fine_brute_force_grid() {
    for method in [
        "method = \"particle_swarm\"\nparticles = 20\niterations = 15\nseed = 11",
        "method = \"grid_nelder_mead\"\ngrid = 5\niterations = 40",
    ] {
        let s = study(&problem_text(method));
        let spec = s.optimize.clone().unwrap();
        let problem = DesignProblem::new(&s, &spec);
        let n = 15;
        let (h0, h1) = spec.bounds[0];
        let (w0, w1) = spec.bounds[1];
        let mut best = (f64::INFINITY, vec![]);
        let mut grid = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let p = vec![
                    h0 + (h1 - h0) * i as f64 / (n - 1) as f64,
                    w0 + (w1 - w0) * j as f64 / (n - 1) as f64,
                ];
                let c = problem.evaluate(&p).cost;
                if c < best.0 {
                    best = (c, p.clone());
                }
                grid.push((p, c));
            }
        }
        let r = optimize(&s, &spec, Par::Threads(0)).unwrap();
        assert!(
            r.best.violations.is_empty(),
            "{method}: {:?}",
            r.best.violations
        );
        // No worse than the grid, beyond the objective's own resolution (a decay time moves in
        // steps of about one sample, dt = 2 ms, times the speed: 2e-3 m).
        assert!(
            r.best.cost <= best.0 + 2e-3,
            "{method}: {} vs grid {}",
            r.best.cost,
            best.0
        );
        let (dh, dw) = ((h1 - h0) / (n - 1) as f64, (w1 - w0) / (n - 1) as f64);
        let near: Vec<&(Vec<f64>, f64)> = grid
            .iter()
            .filter(|(p, _)| {
                (p[0] - r.best.params[0]).abs() <= dh && (p[1] - r.best.params[1]).abs() <= dw
            })
            .collect();
        let near_best = near.iter().map(|(_, c)| *c).fold(f64::INFINITY, f64::min);
        assert!(
            near_best <= best.0 + 0.05 * best.0.abs(),
            "{method}: grid best {} at {:?} is not within a spacing of the optimum {:?}",
            best.0,
            best.1,
            r.best.params
        );
        assert!(r.evaluations > 0);
        assert!(!r.history.is_empty());
    }
}

proptest! {
    // A fixed seed, so that CI runs the same cases every time.
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_b0b5),
        ..ProptestConfig::default()
    })]

    /// The penalty never yields NaN or infinity, whatever the candidate: out of bounds,
    /// non-finite, or an arc taller than half its width.
    #[test]
    fn penalised_cost_is_always_finite(h in prop_oneof![-1.0f64..1.0, Just(f64::NAN), Just(f64::INFINITY)],
                                       w in prop_oneof![-1.0f64..1.0, Just(f64::NAN), Just(0.0)]) {
        let text = problem_text("method = \"particle_swarm\"")
            .replace("[optimize]\nkind = \"arc\"", "[optimize]\nkind = \"arc\"\nheight = { min = 0.01, max = 0.5 }\nwidth = { min = 0.05, max = 0.5 }");
        let s = study(&text);
        let spec = s.optimize.clone().unwrap();
        let problem = DesignProblem::new(&s, &spec);
        let e = problem.evaluate(&[h, w]);
        prop_assert!(e.cost.is_finite(), "{e:?}");
    }
}

/// An arc taller than half its width inside the bounds is infeasible, with a finite cost above
/// every feasible one.
#[test]
fn invalid_candidate_costs_more_than_any_feasible_one() {
    let text = problem_text("method = \"particle_swarm\"")
        .replace("[optimize]\nkind = \"arc\"", "[optimize]\nkind = \"arc\"\nheight = { min = 0.02, max = 0.3 }\nwidth = { min = 0.3, max = 0.4 }");
    let s = study(&text);
    let spec = s.optimize.clone().unwrap();
    let p = DesignProblem::new(&s, &spec);
    let bad = p.evaluate(&[0.25, 0.3]);
    let good = p.evaluate(&[0.05, 0.38]);
    assert!(
        bad.cost.is_finite() && bad.cost > good.cost + 100.0,
        "{} vs {}",
        bad.cost,
        good.cost
    );
    assert!(bad.violations.iter().any(|v| v.0.contains("invalid")));
}

/// Elasticities equal finite differences computed by hand for two parameters.
#[test]
fn elasticities_match_hand_finite_differences() {
    let s = study(&format!(
        r#"{HEAD}
speeds_kmh = [3.6]
{LADEN_TYPE_B}
[sensitivity]
case = 0
step = 0.05
"#
    ));
    let spec = s.sensitivity.clone().unwrap();
    let r = screen(&s, &spec, Par::Threads(0)).unwrap();
    let base_v = s.vehicles[0].clone();
    let by_hand = |path: &str, signal: Option<Signal>| -> f64 {
        let run = |factor: f64| -> f64 {
            let mut v = base_v.clone();
            let x0 = v.get(path).unwrap();
            v.set(path, x0 * factor).unwrap();
            let plant = Plant::new(v.with_payload(12_500.0), s.settings.dt).unwrap();
            // The study's own bump under its own (envelope) contact, as the screening runs it.
            let paths = s.bumps[0].paths(&plant.vehicle).unwrap();
            let c = run_case(&plant, &paths, 1.0, &s.settings, &mut Workspace::default());
            match signal {
                None => c.required_distance.unwrap(),
                Some(sig) => c.signal(sig).unwrap().peak,
            }
        };
        (run(1.05) - run(0.95)) / (2.0 * 0.05 * run(1.0))
    };
    for (path, sig, k) in [
        ("tandem.damping", None, None),
        ("body.mass", Some(Signal::BodyAcc), Some(0)),
    ] {
        let row = r
            .elasticities
            .iter()
            .find(|e| e.factor.name == path)
            .unwrap();
        let got = match k {
            None => row.distance.unwrap(),
            Some(k) => row.peaks[k].unwrap(),
        };
        let want = by_hand(path, sig);
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{path}: {got} vs {want}"
        );
    }
    // The smooth ones ranked by |E(distance)|, largest first, before any non-smooth one.
    let e: Vec<f64> = r
        .elasticities
        .iter()
        .filter(|x| x.smooth == Some(true))
        .filter_map(|x| x.distance)
        .map(f64::abs)
        .collect();
    assert!(e.windows(2).all(|w| w[0] >= w[1]));
    let smooth = r
        .elasticities
        .iter()
        .take_while(|x| x.smooth == Some(true))
        .count();
    assert_eq!(smooth, e.len());
    // The front axle sits at x = 0: no relative perturbation, said so.
    assert!(r.skipped.iter().any(|s| s.starts_with("front.x")));
}

/// Bad `[optimize]` and `[sensitivity]` sections: exit code 2 with the key named.
#[test]
fn bad_sections_name_the_key() {
    let cases = [
        (
            "[optimize]\nkind = \"arc\"",
            "[optimize]\nkind = \"arc\"\ndepth = { min = 0.1, max = 0.2 }",
            "optimize.depth",
        ),
        (
            "[optimize]\nkind = \"arc\"",
            "[optimize]\nkind = \"arc\"\nheight = { min = 0.05, max = 0.05 }",
            "optimize.height.max",
        ),
        (
            "[optimize]\nkind = \"arc\"",
            "[optimize]\nkind = \"arc\"\nwidth = { min = 0.4, max = 0.3 }",
            "optimize.width.max",
        ),
        (
            "method = \"particle_swarm\"",
            "method = \"annealing\"",
            "optimize.solver.method",
        ),
        (
            "[optimize]\nkind = \"arc\"",
            "[sensitivity]\ncase = 5\n\n[optimize]\nkind = \"arc\"",
            "sensitivity.case",
        ),
    ];
    for (from, to, key) in cases {
        let dir = tempfile::tempdir().unwrap();
        let text = problem_text("method = \"particle_swarm\"").replace(
            "vehicles/",
            &format!("{}/vehicles/", studies_dir().display()),
        );
        assert!(text.contains(from));
        let text = text.replacen(from, to, 1);
        std::fs::write(dir.path().join("bad.toml"), &text).unwrap();
        let out = run_in(dir.path(), ["study", "bad.toml"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{key}: {err}");
        assert!(
            err.contains(&format!("`{key}`")) && err.contains("bad.toml:"),
            "{key}: {err}"
        );
        assert!(!dir.path().join("results").exists());
    }
}

/// The weighing-class distance (docs/physics.md section 9) is an objective: the optimum needs
/// no longer a distance for the class than the study's own grid points do, and asking for it
/// without a scale names the key.
#[test]
fn d_class_is_an_optimisation_objective() {
    let text = problem_text("method = \"grid_nelder_mead\"\ngrid = 4\niterations = 10")
        .replace("[optimize]\nkind = \"arc\"", "[optimize]\nkind = \"arc\"\nobjective = \"d_class\"")
        .replace(
            "[[bump]]",
            "[scale]\nplatform_length = 3.0\nsearch_to = 20.0\nsearch_step = 0.1\nclass = \"2\"\n\n[[bump]]",
        );
    let s = study(&text);
    let spec = s.optimize.clone().unwrap();
    let r = optimize(&s, &spec, Par::Threads(0)).unwrap();
    let problem = DesignProblem::new(&s, &spec);
    let mut grid_best = f64::INFINITY;
    for h in [0.025, 0.04, 0.055, 0.07] {
        for w in [0.30, 0.3333, 0.3667, 0.40] {
            grid_best = grid_best.min(problem.evaluate(&[h, w]).cost);
        }
    }
    assert!(r.best.d_class.is_some());
    assert_eq!(r.best.objective, r.best.d_class);
    assert!(
        r.best.cost <= grid_best + 1e-9,
        "{} vs {grid_best}",
        r.best.cost
    );

    let no_scale = problem_text("method = \"particle_swarm\"").replace(
        "[optimize]\nkind = \"arc\"",
        "[optimize]\nkind = \"arc\"\nobjective = \"d_class\"",
    );
    let src = Source::from_text("opt.toml", no_scale);
    let e = resolve_study(&src, &studies_dir(), false).unwrap_err();
    assert_eq!(e.key.to_string(), "optimize.objective");
}

/// The preset (tyre radius 0.53 m) and a copy on 0.45 m tyres, `radii` in that order of
/// variants, laden, with an `[optimize]` of an arc under rolling contact crossed at `crossing`
/// and judged by `constraints`.
fn two_tyre_radii(radii: [f64; 2], crossing: &str, constraints: &str) -> speedbump::study::Study {
    let r = format!("[{}, {}]", radii[0], radii[1]);
    study(&format!(
        r#"{HEAD}
speeds_kmh = [3.6]
zip = [["front.tyre_radius", "middle.tyre_radius", "rear.tyre_radius"]]
[overrides]
front.tyre_radius = {r}
middle.tyre_radius = {r}
rear.tyre_radius = {r}
{LADEN_TYPE_B}
[optimize]
kind = "arc"
contact = "rolling"
speeds_kmh = {crossing}
[optimize.constraints]
{constraints}
"#
    ))
}

/// The critical speed of a rigid wheel of radius `radius` over the crest of an arc `h` tall and
/// `b` wide, km/h: its centre follows a circle of radius `r + R`, with the arc's own radius
/// `r = (h² + b²/4)/(2h)`, so `v_c = sqrt(g·(r + R))` (docs/physics.md section 2, rolling contact).
fn rolling_critical_kmh(h: f64, b: f64, radius: f64) -> f64 {
    let r = (h * h + b * b / 4.0) / (2.0 * h);
    (speedbump::G * (r + radius)).sqrt() * 3.6
}

fn violation(e: &speedbump::optimize::design::Candidate, name: &str) -> Option<f64> {
    e.violations.iter().find(|v| v.0 == name).map(|v| v.1)
}

/// Regression: the constraints were judged against the critical speed of the last vehicle
/// evaluated. Under rolling contact the 0.45 m tyres see type B's critical speed at
/// sqrt(9.81·0.836)·3.6 = 10.31 km/h, the preset's 0.53 m tyres at 10.79 km/h. A crossing at
/// 10.55 km/h makes the first jump, whichever vehicle comes last; a scale speed of 10.55 km/h
/// is not enforced on the second, whichever comes last.
#[test]
fn constraints_hold_for_every_vehicle_whatever_their_tyre_radii() {
    let (h, b) = (0.05, 0.38);
    let (low, high) = (
        rolling_critical_kmh(h, b, 0.45),
        rolling_critical_kmh(h, b, 0.53),
    );
    let between = 10.55;
    assert!(low < between && between < high, "{low} {between} {high}");

    // The low critical speed first: the last vehicle's is the high one.
    let s = two_tyre_radii([0.45, 0.53], &format!("[{between}]"), "enforcement = false");
    let spec = s.optimize.clone().unwrap();
    let e = DesignProblem::new(&s, &spec).evaluate(&[h, b]);
    assert!((e.critical_speed_kmh - low).abs() < 1e-9 * low, "{e:?}");
    assert!(
        (e.critical_speed_max_kmh - high).abs() < 1e-9 * high,
        "{e:?}"
    );
    assert_eq!(e.crossings.len(), 2);
    let jump = violation(&e, "no jump").expect("the 0.45 m tyres jump at 10.55 km/h");
    assert!((jump - (between - low) / low).abs() < 1e-9, "{jump}");

    // The high critical speed first: the last vehicle's is the low one.
    let s = two_tyre_radii(
        [0.53, 0.45],
        "[3.6]",
        &format!("no_jump = false\nscale_speed_kmh = {between}"),
    );
    let spec = s.optimize.clone().unwrap();
    let e = DesignProblem::new(&s, &spec).evaluate(&[h, b]);
    let over = violation(&e, "enforcement").expect("the 0.53 m tyres may cross faster");
    assert!((over - (high - between) / between).abs() < 1e-9, "{over}");
    assert!(violation(&e, "no jump").is_none());

    // Crossed at the critical speed, each vehicle crosses at its own: no jump at all.
    let s = two_tyre_radii([0.45, 0.53], "\"critical\"", "enforcement = false");
    let spec = s.optimize.clone().unwrap();
    let e = DesignProblem::new(&s, &spec).evaluate(&[h, b]);
    assert!(violation(&e, "no jump").is_none(), "{:?}", e.violations);
    for (x, vc) in e.crossings.iter().zip([low, high]) {
        assert!((x.critical_speed_kmh - vc).abs() < 1e-9 * vc);
        assert_eq!(x.speeds_kmh, [x.critical_speed_kmh]);
    }
    assert_eq!(e.crossing_kmh.len(), 2);
}

/// `--threads` holds for the decisions too: the optimisation (particle swarm and grid with
/// Nelder-Mead), its optimum's rows and the screening (elasticities and Morris) are the same
/// on this thread and on a pool of two.
#[test]
fn sequential_and_threaded_decisions_are_identical() {
    for method in [
        "method = \"particle_swarm\"\nparticles = 8\niterations = 4\nseed = 5",
        "method = \"grid_nelder_mead\"\ngrid = 3\niterations = 6",
    ] {
        let text = problem_text(method).replace(
            "[[bump]]",
            "[sensitivity]\ncase = 0\nmethod = \"morris\"\ntrajectories = 3\nseed = 2\n\n[[bump]]",
        );
        let s = study(&text);
        let spec = s.optimize.clone().unwrap();
        let a = optimize(&s, &spec, Par::Seq).unwrap();
        let b = optimize(&s, &spec, Par::Threads(2)).unwrap();
        assert_eq!(a.best, b.best, "{method}");
        assert_eq!(a.history, b.history, "{method}");
        assert_eq!(a.active, b.active);
        assert_eq!(a.evaluations, b.evaluations);
        assert_eq!(a.grid_best, b.grid_best);
        let (ra, rb) = (a.optimum_rows.unwrap(), b.optimum_rows.unwrap());
        assert_eq!(ra.rows.len(), rb.rows.len());
        for (x, y) in ra.rows.iter().zip(&rb.rows) {
            assert_eq!(x.result, y.result);
        }
        let spec = s.sensitivity.clone().unwrap();
        let a = screen(&s, &spec, Par::Seq).unwrap();
        let b = screen(&s, &spec, Par::Threads(2)).unwrap();
        assert!(!a.morris.is_empty());
        assert_eq!(a, b);
    }
}

/// Regression: an optimisation with no vehicle and load state that can be simulated (a payload
/// of 1e308 kg, past the limit of a body's mass, and which made the laden pitch inertia
/// overflow to infinity) exited 3, as if the machine had failed. It is the input's fault:
/// exit 2, naming the load, and nothing written.
#[test]
fn optimisation_without_a_valid_vehicle_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let text = problem_text("method = \"particle_swarm\"")
        .replace(
            "vehicles/",
            &format!("{}/vehicles/", studies_dir().display()),
        )
        .replace("payload_fraction = 1.0", "payload = 1e308");
    std::fs::write(dir.path().join("heavy.toml"), &text).unwrap();
    let out = run_in(dir.path(), ["study", "heavy.toml", "-q"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no valid vehicle and load state to optimise for")
            && err.contains("load `laden`")
            && err.contains("`body.mass` = 1e308 is out of range"),
        "{err}"
    );
    assert!(!dir.path().join("results").exists());
}

/// The crossing distance of the shipped screening's base case (laden, type B, 3.6 km/h) with one
/// factor scaled by `1 + rel`, computed here from the vehicle file, the payload, the speed and
/// the bump (a second implementation of what the screening runs).
fn crossing_distance(s: &speedbump::study::Study, factor: &str, rel: f64) -> Option<f64> {
    use speedbump::sim::{DecayCriterion, Settings};
    use speedbump::study::Bump;
    let case = s.cases()[1];
    let mut v = s.vehicles[case.vehicle].clone();
    if let Some(ct) = s.models[case.model].tyre_damping {
        for a in &mut v.axles {
            a.tyre_damping = ct;
        }
    }
    let mut payload = s.loads[case.load].payload.kg(&v);
    let mut kmh = case.speed_kmh;
    let mut profile = s.bumps[case.bump].profile.clone();
    match factor {
        "payload_kg" => payload *= 1.0 + rel,
        "speed_kmh" => kmh *= 1.0 + rel,
        "bump.height" | "bump.width" => {
            let dim = factor.trim_start_matches("bump.");
            let value = profile.dimensions().iter().find(|d| d.0 == dim).unwrap().1;
            profile = profile
                .with_dimensions(&[(dim, value * (1.0 + rel))])
                .unwrap();
        }
        path => {
            let x = v.get(path).unwrap();
            v.set(path, x * (1.0 + rel)).unwrap();
        }
    }
    let plant = Plant::new(v.with_payload(payload), s.settings.dt).ok()?;
    let bump = Bump {
        contact: s.contact(&case),
        profile,
        ..s.bumps[case.bump].clone()
    };
    let paths = bump.paths(&plant.vehicle).ok()?;
    let settings = Settings {
        decay: DecayCriterion::Crossing,
        tyre: s.models[case.model].tyre,
        ..s.settings.clone()
    };
    run_case(
        &plant,
        &paths,
        kmh / 3.6,
        &settings,
        &mut Workspace::default(),
    )
    .required_distance
    .ok()
}

/// On the crossing criterion the screening marks the stepped parameters non-smooth: a
/// brute-force scan of each factor over ±δ (41 points) finds where the crossing distance jumps,
/// by more than 0.1 m between neighbours 0.25 % apart (its smooth slopes move it by a few
/// centimetres there, its steps by a half period of the body's ringing, 0.2-0.3 m). Every
/// factor with such a jump inside ±δ has its central differences at ±δ and ±δ/2 pulled apart by
/// it, and must be marked.
#[test]
fn crossing_screening_marks_the_stepped_parameters_non_smooth() {
    let text = std::fs::read_to_string(studies_dir().join("sensitivity.toml")).unwrap();
    let crossing_text = text.replace("[sensitivity]", "[sensitivity]\ndecay = \"crossing\"");
    let s = study(&crossing_text);
    let spec = s.sensitivity.clone().unwrap();
    let one_at_a_time = speedbump::study::spec::SensitivitySpec {
        method: speedbump::study::spec::SensitivityMethod::OneAtATime,
        ..spec
    };
    let r = screen(&s, &one_at_a_time, Par::Threads(0)).unwrap();
    let mut stepped = Vec::new();
    for e in &r.elasticities {
        let d: Vec<Option<f64>> = (0..=40)
            .map(|k| crossing_distance(&s, &e.factor.name, spec.step * (k as f64 / 20.0 - 1.0)))
            .collect();
        let jumps = d
            .windows(2)
            .any(|w| matches!((w[0], w[1]), (Some(a), Some(b)) if (b - a).abs() > 0.1));
        if jumps {
            stepped.push(e.factor.name.clone());
            assert_eq!(
                e.smooth,
                Some(false),
                "{} jumps but is not marked",
                e.factor.name
            );
        }
    }
    println!("stepped: {stepped:?}");
    assert!(
        stepped.len() >= 3,
        "the base case sits near steps: {stepped:?}"
    );
    // Marked parameters come after every smooth one.
    let first_marked = r.elasticities.iter().position(|e| e.smooth == Some(false));
    let last_smooth = r.elasticities.iter().rposition(|e| e.smooth == Some(true));
    assert!(
        first_marked > last_smooth,
        "{first_marked:?} {last_smooth:?}"
    );
}

/// The worst required distance of an arc of `dims` (height, width) over the band: every
/// combination of height ± `tol[0]` and width ± `tol[1]` (and the nominal), at every speed of
/// `factors` times the nominal crossing speed `kmh`, for every load state. Computed here with
/// the public `run_case`, apart from the optimiser's own bookkeeping.
fn worst_over_band(
    s: &speedbump::study::Study,
    dims: &[f64],
    tol: [f64; 2],
    kmh: f64,
    factors: &[f64],
) -> f64 {
    use speedbump::road::{Contact, Profile, RoadPath};
    use speedbump::sim::{DecayCriterion, Settings};
    let settings = Settings {
        decay: DecayCriterion::Envelope,
        ..s.settings.clone()
    };
    let mut worst = f64::NEG_INFINITY;
    let v = &s.vehicles[0];
    for l in &s.loads {
        let plant = Plant::new(v.with_payload(l.payload.kg(v)), s.settings.dt).unwrap();
        for dh in [-tol[0], 0.0, tol[0]] {
            for dw in [-tol[1], 0.0, tol[1]] {
                let arc = Profile::Arc {
                    height: dims[0] + dh,
                    width: dims[1] + dw,
                };
                let path = RoadPath::new(arc, Contact::Point).unwrap();
                let paths = vec![path; plant.vehicle.n_axles()];
                for f in factors {
                    let mut ws = Workspace::default();
                    let r = run_case(&plant, &paths, kmh * f / 3.6, &settings, &mut ws);
                    worst = worst.max(r.required_distance.unwrap());
                }
            }
        }
    }
    worst
}

/// A robust optimisation (±10 % of the crossing speed, height ±2 mm, width ±5 mm): its
/// optimum's worst case over the band, recomputed independently, is no worse than the nominal
/// optimum's worst case over the same band, and both are the figures the result reports.
#[test]
fn robust_optimum_is_no_worse_over_the_band_than_the_nominal_one() {
    let text = problem_text("method = \"grid_nelder_mead\"\ngrid = 4\niterations = 15").replace(
        "[optimize.solver]",
        "[optimize.robust]\nspeed_band = 0.1\nspeed_points = 3\nheight_tolerance = 0.002\n\
         width_tolerance = 0.005\n[optimize.solver]",
    );
    let s = study(&text);
    let spec = s.optimize.clone().unwrap();
    let r = optimize(&s, &spec, Par::Threads(0)).unwrap();
    let robust = r.robust.as_ref().expect("asked for");
    let factors = [0.9, 1.0, 1.1];
    let tol = [0.002, 0.005];
    let nominal_worst = worst_over_band(&s, &r.best.params, tol, 3.6, &factors);
    let robust_worst = worst_over_band(&s, &robust.best.params, tol, 3.6, &factors);
    assert!(
        robust_worst <= nominal_worst + 1e-9,
        "robust {robust_worst} at {:?} vs nominal {nominal_worst} at {:?}",
        robust.best.params,
        r.best.params
    );
    let close = |a: f64, b: Option<f64>| (a - b.unwrap()).abs() <= 1e-9 * a;
    assert!(close(nominal_worst, robust.nominal_worst.robust_distance));
    assert!(close(robust_worst, robust.best.robust_distance));
    assert_eq!(robust.nominal_worst.params, r.best.params);
    // The nominal optimum is the better on its own terms.
    assert!(r.best.objective.unwrap() <= robust.best_nominal.objective.unwrap() + 1e-9);
}

/// A stop flag (Ctrl-C from Python) gives up an optimisation and a screening: once it is set a
/// candidate is not simulated, and the search and the screening end with `Stopped`, not with
/// a result made of what was skipped. Unset, the flag changes nothing.
#[test]
fn a_stop_flag_gives_up_the_optimisation_and_the_screening() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let s = study(&problem_text(
        "method = \"grid_nelder_mead\"\ngrid = 3\niterations = 5",
    ));
    let spec = s.optimize.clone().unwrap();
    let flag = AtomicBool::new(false);
    let problem = DesignProblem::new(&s, &spec).with_stop(&flag);
    let p = [0.05, 0.4];
    let simulated = problem.evaluate(&p);
    assert!(!simulated.crossings.is_empty() && simulated.cost < 1e9);
    assert_eq!(simulated, DesignProblem::new(&s, &spec).evaluate(&p));
    flag.store(true, Ordering::Relaxed);
    let skipped = problem.evaluate(&p);
    assert!(skipped.crossings.is_empty() && skipped.objective.is_none());
    assert!(matches!(
        optimize_until(&s, &spec, Par::Threads(2), &flag),
        Err(OptimizeError::Run(RunError::Stopped))
    ));
    let unset = AtomicBool::new(false);
    let a = optimize_until(&s, &spec, Par::Threads(2), &unset).unwrap();
    assert_eq!(a.best, optimize(&s, &spec, Par::Threads(2)).unwrap().best);

    let s = study(&format!(
        "{HEAD}\nspeeds_kmh = [3.6]\n{LADEN_TYPE_B}\n[sensitivity]\ncase = 0\nstep = 0.05\n"
    ));
    let spec = s.sensitivity.clone().unwrap();
    assert!(matches!(
        screen_until(&s, &spec, Par::Threads(2), &flag),
        Err(OptimizeError::Run(RunError::Stopped))
    ));
}
