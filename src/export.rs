//! One case as plain data, for checking the engine against other tools: the continuous model
//! `(A, B)`, the acceleration output map `(C, D)`, the time step, the exact input samples
//! `w_k = [u; u̇]` the engine feeds its first-order hold, the engine's own accelerations at the
//! same samples, and the engine's time per case. `benches/peer/compare.py` runs
//! `scipy.signal.lsim` (first-order hold) and python-control's `forced_response` on it.
//!
//! The linear peers simulate one linear system, so `y` is the case under the linear tyre law
//! whatever its model says (under the unilateral law the two agree only while every tyre stays
//! on the road, docs/physics.md section 10); its contact and tyre damping are its model's, and
//! it is set up as the runner sets it up (`run::setup`), the seat's filter states included when
//! the study measures comfort. For a peer of the unilateral law the export adds each tyre's two
//! contact functions (its compression force and the force it would carry, linear in the state
//! and the input, plus its static load), the state's rate per newton of that tyre's force, and
//! the engine's outputs under the case's own tyre law at its own samples (`t_model`, `u_model`,
//! `y_model`), with its time per case.
//!
//! A case on a rough road (`[road]`) under linear tyres is exported as the engine judges it:
//! its decay time, distance and peaks are the bump's own response, exactly the crossing of each
//! axle's own part of the bump on a level road (superposition, docs/physics.md section 14), so
//! `u` is that part and `y` that response; `road` adds the road's realisation, as the case
//! drew it, for a peer that would cross the whole road. Under unilateral tyres road and bump do
//! not superpose (the engine runs the crossing twice over the whole road), and such a case is
//! refused.

use std::time::Instant;

use serde::Serialize;

use crate::model::Signal;
use crate::run::{CaseSetup, SetupError, case_setup, rough_setup};
use crate::sim::road_input;
use crate::sim::{Settings, TyreLaw, Workspace, run_case};
use crate::study::{Case, Study};

/// Why a case cannot be exported: each is the input's fault (exit code 2), a case on a rough
/// road under unilateral tyres included (what export cannot write yet is refused, never written
/// as something else).
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("case {case} is out of range: the study has {cases} cases")]
    CaseOutOfRange { case: usize, cases: usize },
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(
        "case {case} crosses the rough road of `[road]` under unilateral tyres, where road and \
         bump do not superpose and the engine runs the whole road twice, which export cannot \
         write yet: export it under `tyre = \"linear\"`"
    )]
    RoughRoad { case: usize },
}

impl ExportError {
    /// Whether the user's input caused the error: always (a case number, a vehicle or a bump
    /// of the study).
    pub fn is_input(&self) -> bool {
        true
    }
}

/// The exported case.
#[derive(Debug, Serialize)]
pub struct Exported {
    pub study: String,
    pub case: usize,
    pub description: String,
    pub dt: f64,
    /// Row-major matrices.
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
    /// Output names, one per row of `c`.
    pub outputs: Vec<String>,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Input samples, `u[k]` = w at `t[k]` (road heights then rates).
    pub u: Vec<Vec<f64>>,
    /// The engine's outputs, `y[k]` at `t[k]`.
    pub y: Vec<Vec<f64>>,
    /// Median wall time of one case over `repeats` runs, ms (the run, not this export).
    pub engine_ms: f64,
    pub repeats: usize,
    /// The case's own tyre law: `linear` or `unilateral`.
    pub tyre_law: String,
    /// Static load of each tyre `W_i`, N.
    pub static_load: Vec<f64>,
    /// Each tyre's contact functions as rows over the state and over `w`: `[compression,
    /// force]`, `kt_i·δ_i = W_i + kt_i·(u_i - z_i)` and `F_i = kt_i·δ_i + ct_i·(u̇_i - ż_i)`, each
    /// `W_i + row_x·x + row_w·w` (docs/physics.md section 10.2).
    pub contact_x: Vec<[Vec<f64>; 2]>,
    pub contact_w: Vec<[Vec<f64>; 2]>,
    /// `∂ẋ/∂F_i`, the state's rate per newton of tyre i's force: off the road, `ẋ = A·x + B·w -
    /// push_i·F_i`, the dynamic force `F_i - W_i` replaced by `-W_i`.
    pub push: Vec<Vec<f64>>,
    /// The engine under the case's own tyre law: sample times, inputs, outputs (the rows of
    /// `c`), and the median time per case over `repeats` runs, ms.
    pub t_model: Vec<f64>,
    pub u_model: Vec<Vec<f64>>,
    pub y_model: Vec<Vec<f64>>,
    pub engine_ms_model: f64,
    /// On a rough road, its realisation as the case drew it; `u` and `y` are then the bump's
    /// own part of each axle's road and the bump's own response.
    pub road: Option<Road>,
}

/// A rough road's realisation: heights `heights[j]` at `x0 + j·dx` (m from the bump's leading
/// edge, linear between), as drawn, before the fade-in over the first third of the `approach`
/// (m of road before the bump, at whose start the vehicle stands at rest).
#[derive(Debug, Serialize)]
pub struct Road {
    pub x0: f64,
    pub dx: f64,
    pub approach: f64,
    pub heights: Vec<f64>,
}

fn rows(m: &faer::Mat<f64>, rows: &[usize]) -> Vec<Vec<f64>> {
    rows.iter()
        .map(|&r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// Exports case `index` of `study` (vibration only: a `[scale]` is left out, so the horizon is
/// the engine's own), timing `repeats` runs of it.
pub fn export(study: &Study, index: usize, repeats: usize) -> Result<Exported, ExportError> {
    let cases = study.cases();
    let case: Case = *cases.get(index).ok_or(ExportError::CaseOutOfRange {
        case: index,
        cases: cases.len(),
    })?;
    let mut setup = case_setup(study, &case)?;
    if study.road.is_some() && setup.settings.tyre == TyreLaw::Unilateral {
        return Err(ExportError::RoughRoad { case: index });
    }
    let road = on_rough_road(study, &mut setup);
    let bump = &study.bumps[case.bump];
    let plant = &setup.plant;
    let base = Settings {
        scale: None,
        keep_series: false,
        tyre: TyreLaw::Linear,
        ..setup.settings.clone()
    };
    let own = Settings {
        tyre: setup.settings.tyre,
        ..base.clone()
    };
    let n = plant.vehicle.n_axles();
    let signals = Signal::peaks_of(plant.vehicle.bodies.len(), n);
    let out_rows: Vec<usize> = signals
        .iter()
        .map(|s| plant.outputs.row(*s).expect("acceleration rows"))
        .collect();
    let mut ws = Workspace::default();
    let linear = Sampled::run(&setup, &base, &out_rows, repeats, &mut ws);
    let model = Sampled::run(&setup, &own, &out_rows, repeats, &mut ws);
    let all_a: Vec<usize> = (0..plant.state_space.a.nrows()).collect();
    let contact = Contact::of(plant);
    let law = match setup.settings.tyre {
        TyreLaw::Linear => "linear",
        TyreLaw::Unilateral => "unilateral",
    };
    Ok(Exported {
        study: study.name.clone(),
        case: index,
        description: format!(
            "{}, {}, model `{}` ({} contact, {} tyres), bump `{}`, {} km/h{}",
            plant.vehicle.name,
            study.loads[case.load].name,
            study.models[case.model].name,
            study.contact(&case).name(),
            law,
            bump.name,
            case.speed_kmh,
            if road.is_some() {
                ", on the rough road of `[road]` (u and y: the bump's own part)"
            } else {
                ""
            }
        ),
        dt: plant.disc.dt,
        a: rows(&plant.state_space.a, &all_a),
        b: rows(&plant.state_space.b, &all_a),
        c: rows(&plant.outputs.c, &out_rows),
        d: rows(&plant.outputs.d, &out_rows),
        outputs: signals.iter().map(Signal::name).collect(),
        t: linear.t,
        u: linear.u,
        y: linear.y,
        engine_ms: linear.ms,
        repeats: repeats.max(1),
        tyre_law: law.into(),
        static_load: plant.static_loads.tyre_force.clone(),
        contact_x: contact.x,
        contact_w: contact.w,
        push: contact.push,
        t_model: model.t,
        u_model: model.u,
        y_model: model.y,
        engine_ms_model: model.ms,
        road,
    })
}

/// On a rough road, the case's road as it drew it, its paths made each axle's own part of the
/// bump (what the bump's own response is the crossing of); `None` without a `[road]`.
fn on_rough_road(study: &Study, setup: &mut CaseSetup) -> Option<Road> {
    let r = rough_setup(study, setup)?;
    setup.paths = r.own;
    Some(Road {
        x0: r.profile.x0,
        dx: r.profile.dx,
        approach: r.approach,
        heights: r.profile.heights,
    })
}

/// One case under some settings, sampled: its sample times, inputs and outputs (the rows
/// `out_rows`), and the median time of `repeats` runs of it without the series, ms.
struct Sampled {
    t: Vec<f64>,
    u: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    ms: f64,
}

impl Sampled {
    fn run(
        setup: &crate::run::CaseSetup,
        settings: &Settings,
        out_rows: &[usize],
        repeats: usize,
        ws: &mut Workspace,
    ) -> Self {
        let (plant, paths, speed) = (&setup.plant, &setup.paths, setup.speed());
        let ms = median_ms(repeats, || run_case(plant, paths, speed, settings, ws));
        let with_series = Settings {
            keep_series: true,
            ..settings.clone()
        };
        let r = run_case(plant, paths, speed, &with_series, ws);
        let series = r.series.expect("the series was asked for");
        let x: Vec<f64> = plant.vehicle.axles.iter().map(|a| a.x).collect();
        let mut w = vec![0.0; 2 * x.len()];
        let u = (series.time.iter())
            .map(|&t| {
                road_input(paths, &x, speed, t, &mut w);
                w.clone()
            })
            .collect();
        let y = (0..series.time.len())
            .map(|k| out_rows.iter().map(|&r| series.outputs[r][k]).collect())
            .collect();
        Sampled {
            t: series.time,
            u,
            y,
            ms,
        }
    }
}

/// Median wall time of `repeats` runs (at least one) of `run`, ms.
fn median_ms<T>(repeats: usize, mut run: impl FnMut() -> T) -> f64 {
    let mut times: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(run());
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Each tyre's contact functions and the state's rate per newton of its force.
struct Contact {
    x: Vec<[Vec<f64>; 2]>,
    w: Vec<[Vec<f64>; 2]>,
    push: Vec<Vec<f64>>,
}

impl Contact {
    fn of(plant: &crate::sim::Plant) -> Self {
        let v = &plant.vehicle;
        let (n, nd) = (v.n_axles(), v.n_dof());
        let (a, b) = (&plant.state_space.a, &plant.state_space.b);
        let nx = a.nrows();
        let mut out = Contact {
            x: Vec::new(),
            w: Vec::new(),
            push: Vec::new(),
        };
        for (i, axle) in v.axles.iter().enumerate() {
            let (kt, ct) = (axle.tyre_stiffness, axle.tyre_damping);
            let (mut cx, mut cw) = (vec![0.0; nx], vec![0.0; 2 * n]);
            cx[v.axle_dof(i)] = -kt;
            cw[i] = kt;
            let compression = (cx.clone(), cw.clone());
            cx[nd + v.axle_dof(i)] = -ct;
            cw[n + i] = ct;
            out.x.push([compression.0, cx]);
            out.w.push([compression.1, cw]);
            // The road height under tyre i enters only through its force, `kt_i` a metre.
            out.push.push((0..nx).map(|r| b[(r, i)] / kt).collect());
        }
        out
    }
}
