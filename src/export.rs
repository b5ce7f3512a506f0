//! One case as plain data, for checking the engine against other tools: the continuous model
//! `(A, B)`, the acceleration output map `(C, D)`, the time step, the exact input samples
//! `w_k = [u; u̇]` the engine feeds its first-order hold, the engine's own accelerations at the
//! same samples, and the engine's time per case. `benches/peer/compare.py` runs
//! `scipy.signal.lsim` (first-order hold) and python-control's `forced_response` on it.
//!
//! The peer tools simulate one linear system, so the case is exported under the linear tyre law
//! whatever its model says (under the unilateral law the two agree only while every tyre stays
//! on the road, docs/physics.md section 10); its contact and tyre damping are its model's, and
//! it is set up as the runner sets it up (`run::setup`), the seat's filter states included when
//! the study measures comfort.

use std::time::Instant;

use serde::Serialize;

use crate::model::Signal;
use crate::run::{SetupError, case_setup};
use crate::sim::road_input;
use crate::sim::{Settings, TyreLaw, Workspace, run_case};
use crate::study::{Case, Study};

/// Why a case cannot be exported: each is the input's fault (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("case {case} is out of range: the study has {cases} cases")]
    CaseOutOfRange { case: usize, cases: usize },
    #[error(transparent)]
    Setup(#[from] SetupError),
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
    let setup = case_setup(study, &case)?;
    let bump = &study.bumps[case.bump];
    let speed = setup.speed();
    let (plant, paths) = (&setup.plant, &setup.paths);
    let base = Settings {
        scale: None,
        keep_series: false,
        tyre: TyreLaw::Linear,
        ..setup.settings.clone()
    };
    let mut ws = Workspace::default();
    let mut times = Vec::with_capacity(repeats.max(1));
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        std::hint::black_box(run_case(plant, paths, speed, &base, &mut ws));
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let engine_ms = times[times.len() / 2];
    let with_series = Settings {
        keep_series: true,
        ..base
    };
    let r = run_case(plant, paths, speed, &with_series, &mut ws);
    let series = r.series.expect("the series was asked for");
    let n = plant.vehicle.n_axles();
    let mut signals = vec![Signal::BodyAcc, Signal::PitchAcc];
    signals.extend((0..n).map(Signal::AxleAcc));
    let out_rows: Vec<usize> = signals
        .iter()
        .map(|s| plant.outputs.row(*s).expect("acceleration rows"))
        .collect();
    let x: Vec<f64> = plant.vehicle.axles.iter().map(|a| a.x).collect();
    let mut w = vec![0.0; 2 * n];
    let u: Vec<Vec<f64>> = series
        .time
        .iter()
        .map(|&t| {
            road_input(paths, &x, speed, t, &mut w);
            w.clone()
        })
        .collect();
    let y: Vec<Vec<f64>> = (0..series.time.len())
        .map(|k| out_rows.iter().map(|&r| series.outputs[r][k]).collect())
        .collect();
    let all_a: Vec<usize> = (0..plant.state_space.a.nrows()).collect();
    Ok(Exported {
        study: study.name.clone(),
        case: index,
        description: format!(
            "{}, {}, model `{}` ({} contact, linear tyres), bump `{}`, {} km/h",
            plant.vehicle.name,
            study.loads[case.load].name,
            study.models[case.model].name,
            study.contact(&case).name(),
            bump.name,
            case.speed_kmh
        ),
        dt: plant.disc.dt,
        a: rows(&plant.state_space.a, &all_a),
        b: rows(&plant.state_space.b, &all_a),
        c: rows(&plant.outputs.c, &out_rows),
        d: rows(&plant.outputs.d, &out_rows),
        outputs: signals.iter().map(Signal::name).collect(),
        t: series.time,
        u,
        y,
        engine_ms,
        repeats: repeats.max(1),
    })
}
