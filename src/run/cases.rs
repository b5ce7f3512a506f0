//! Runs a study's cases (all, or one [`Shard`](super::Shard)), sequentially or on a pool of a
//! given number of threads ([`Par`]), and reduces each to a row.
//!
//! The parts of a case's setup ([`super::setup`]) are built once and shared read-only by every
//! case: a plant (matrices, modes, bound, discretisation) per (vehicle, load, model) and a road
//! path per (vehicle, model, bump). One bad case never
//! stops the run: it becomes an outcome with a reason, the text of the model's or the profile's
//! error. Rows are identical for every thread count: each case is computed alone, and the rows
//! are collected in case order. A run can be stopped between cases ([`run_cases_until`]), for
//! callers that must answer an interrupt without waiting for the whole study.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::setup::{VehicleSetup, case_settings, road_paths};
use super::{Par, RunError, map_items};
use crate::model::ModelError;
use crate::road::{ProfileError, RoadPath};
use crate::sim::{CaseResult, Plant, Settings, TyreLaw, Workspace, run_case};
use crate::study::{Case, Study};

/// What became of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseOutcome {
    /// Every figure is valid.
    Ok,
    /// The speed is above the bump's critical speed: the linear model does not hold there.
    Jumps,
    /// A tyre's total force went below zero.
    LiftOff,
    /// The criterion signal never settles into its band.
    NotSettled,
    /// The case could not be simulated (an invalid parameter combination).
    Invalid,
}

impl CaseOutcome {
    /// Name as written in the `outcome` column.
    pub fn as_str(&self) -> &'static str {
        match self {
            CaseOutcome::Ok => "ok",
            CaseOutcome::Jumps => "jumps",
            CaseOutcome::LiftOff => "lift_off",
            CaseOutcome::NotSettled => "not_settled",
            CaseOutcome::Invalid => "invalid",
        }
    }
}

/// One case and what it gave.
#[derive(Debug, Clone)]
pub struct CaseRow {
    pub case: Case,
    /// Payload, kg.
    pub payload_kg: f64,
    pub outcome: CaseOutcome,
    /// Why the outcome is not `ok` (empty when it is).
    pub reason: String,
    /// The simulation, unless the case was invalid.
    pub result: Option<CaseResult>,
}

/// Rows whose outcome is not `ok` (jumps, lift_off, not_settled, invalid).
pub fn flagged(rows: &[CaseRow]) -> usize {
    rows.iter().filter(|r| r.outcome != CaseOutcome::Ok).count()
}

/// Runs every case of `study`. Rows come back in case order whatever `par` is, and are
/// identical for every thread count.
pub fn run_study(study: &Study, par: Par) -> Result<Vec<CaseRow>, RunError> {
    run_cases(study, &study.cases(), par, &|| {})
}

/// Runs the given cases of `study` (a shard, say), calling `done` after each. Cases listed in
/// `study.series_cases` keep their time series; no other case keeps anything per sample.
pub fn run_cases(
    study: &Study,
    cases: &[Case],
    par: Par,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<CaseRow>, RunError> {
    run_cases_until(study, cases, par, done, &AtomicBool::new(false))
}

/// As [`run_cases`], but a case that starts after `stop` is set is skipped, and the run then
/// ends with [`RunError::Stopped`] once the cases already running have finished: a caller
/// answering an interrupt sets the flag from another thread (or from `done`). The rows of a
/// run that is not stopped are those of [`run_cases`].
pub fn run_cases_until(
    study: &Study,
    cases: &[Case],
    par: Par,
    done: &(dyn Fn() + Sync),
    stop: &AtomicBool,
) -> Result<Vec<CaseRow>, RunError> {
    let mut rows = Vec::new();
    let mut one = std::iter::once(cases.to_vec());
    run_blocks::<RunError>(study, &mut one, par, done, stop, &mut |block| {
        rows = block;
        Ok(())
    })?;
    Ok(rows)
}

/// Cases a block of [`run_blocks`] holds at most.
pub const BLOCK: usize = 4_096;

/// Most cases a thread runs as one piece of a block. A case at a walking pace under the
/// defaults costs some ten times one at 7 km/h, and a piece, once begun, is not shared: with
/// rayon's own pieces (a few hundred cases each on two threads) one thread could be left with
/// a slow piece while the other waited; pieces this small leave it at most a few cases' wait.
/// Each piece takes a workspace a finished one gave back (`Shared::spare`), so the buffers are
/// grown once per thread, not once per piece.
const CHUNK: usize = 8;

/// Runs the blocks of cases `blocks` gives, one after another on one pool of threads and with
/// one setup shared by them all (a plant per vehicle, load and model, a path per bump), handing
/// each block's rows to `each` in case order before the next block starts, so that the run
/// holds one block's rows at a time. The rows are those [`run_cases`] gives of the same cases.
/// A case that starts after `stop` is set is skipped, and the run ends with
/// [`RunError::Stopped`]; an error of `each` ends it at once.
pub fn run_blocks<E: From<RunError> + Send>(
    study: &Study,
    blocks: &mut (dyn Iterator<Item = Vec<Case>> + Send),
    par: Par,
    done: &(dyn Fn() + Sync),
    stop: &AtomicBool,
    each: &mut (dyn FnMut(Vec<CaseRow>) -> Result<(), E> + Send),
) -> Result<(), E> {
    par.install(|parallel| {
        let shared = Shared::new(study, parallel);
        for cases in blocks {
            each(shared.run_all(study, &cases, parallel, done, stop)?)?;
        }
        Ok(())
    })?
}

/// What the cases of a study share, built once: the plant of every (vehicle, load, model), the
/// paths of every (vehicle, model, bump), each with why it cannot be built until a case's row
/// says so, and the settings of every model.
struct Shared {
    /// For `(vehicle · loads + load) · models + model`: its payload (kg) and its plant in
    /// `built`. Variants whose dynamics are the same (they differ only in what does not enter
    /// the equations of motion: a CoG height, a pin's height, the rated payload, a tyre's
    /// radius or cam) share one plant.
    plants: Vec<(f64, usize)>,
    built: Vec<Result<Plant, ModelError>>,
    /// `paths[(vehicle · models + model) · bumps + bump]`, one path per axle (variants whose
    /// tyres meet the bump alike share the tables).
    paths: Vec<Result<Vec<RoadPath>, ProfileError>>,
    /// The settings of each model, and the same with the time series kept (for `series_cases`).
    settings: Vec<(Settings, Settings)>,
    /// Workspaces of finished pieces of a block, lent to the next (their buffers already grown
    /// to the cases' sizes).
    spare: Mutex<Vec<Workspace>>,
}

/// A workspace lent to one piece of a block, given back when the piece ends.
struct Lent<'a> {
    ws: Workspace,
    home: &'a Mutex<Vec<Workspace>>,
}

impl<'a> Lent<'a> {
    /// A spare workspace of `home`, or a new one when none is spare.
    fn take_from(home: &'a Mutex<Vec<Workspace>>) -> Self {
        let ws = home.lock().map(|mut s| s.pop()).ok().flatten();
        Self {
            ws: ws.unwrap_or_default(),
            home,
        }
    }
}

impl Drop for Lent<'_> {
    fn drop(&mut self) {
        if let Ok(mut spare) = self.home.lock() {
            spare.push(std::mem::take(&mut self.ws));
        }
    }
}

impl Shared {
    fn new(study: &Study, parallel: bool) -> Self {
        let (nl, nm, nb) = (study.loads.len(), study.models.len(), study.bumps.len());
        let triples: Vec<(usize, usize, usize)> = (0..study.vehicles.len())
            .flat_map(|v| (0..nl).flat_map(move |l| (0..nm).map(move |m| (v, l, m))))
            .collect();
        let setups: Vec<VehicleSetup> = triples
            .iter()
            .map(|&(v, l, m)| VehicleSetup::of(study, v, l, m))
            .collect();
        let (plants, distinct) = shared_dynamics(&setups);
        let built = map_items(parallel, &distinct, |&i| setups[i].plant());
        // An effective road's tables take about 0.4 ms per cam: built on the pool too.
        let path_keys: Vec<(usize, usize, usize)> = (0..study.vehicles.len())
            .flat_map(|v| (0..nm).flat_map(move |m| (0..nb).map(move |b| (v, m, b))))
            .collect();
        // Variants whose tyres meet the bump alike (the same contact on every axle) share
        // their paths.
        let keys: Vec<String> = path_keys
            .iter()
            .map(|&(v, m, b)| {
                let bump = &study.bumps[b];
                let kind = study.models[m].contact_on(bump);
                let contacts: Vec<_> = study.vehicles[v].axles.iter().map(|a| kind.of(a)).collect();
                format!("{b} {contacts:?}")
            })
            .collect();
        let (of, distinct) = first_of_each(&keys);
        let built_paths = map_items(parallel, &distinct, |&i| {
            let (v, m, b) = path_keys[i];
            road_paths(study, v, m, b)
        });
        let paths = of.iter().map(|&k| built_paths[k].clone()).collect();
        let settings = (0..nm)
            .map(|m| {
                let s = case_settings(study, m);
                let with_series = Settings {
                    keep_series: true,
                    ..s.clone()
                };
                (s, with_series)
            })
            .collect();
        Self {
            plants,
            built,
            paths,
            settings,
            spare: Mutex::new(Vec::new()),
        }
    }

    /// Every case of `cases`, in their order, on the current pool if `parallel`; `Stopped`
    /// once `stop` is set.
    fn run_all(
        &self,
        study: &Study,
        cases: &[Case],
        parallel: bool,
        done: &(dyn Fn() + Sync),
        stop: &AtomicBool,
    ) -> Result<Vec<CaseRow>, RunError> {
        let run = |ws: &mut Workspace, case: &Case| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let row = self.run(study, ws, case);
            done();
            Some(row)
        };
        let rows: Vec<Option<CaseRow>> = if parallel {
            cases
                .par_iter()
                .with_max_len(CHUNK)
                .map_init(
                    || Lent::take_from(&self.spare),
                    |lent, case| run(&mut lent.ws, case),
                )
                .collect()
        } else {
            let mut ws = Workspace::default();
            cases.iter().map(|c| run(&mut ws, c)).collect()
        };
        rows.into_iter()
            .collect::<Option<_>>()
            .ok_or(RunError::Stopped)
    }

    /// The plant of case `case`'s (vehicle, load, model), with its payload.
    fn plant_of(&self, study: &Study, case: &Case) -> (f64, &Result<Plant, ModelError>) {
        let nm = study.models.len();
        let (payload_kg, at) =
            self.plants[(case.vehicle * study.loads.len() + case.load) * nm + case.model];
        (payload_kg, &self.built[at])
    }

    /// One case: the shared plant and paths of its (vehicle, load, model) and (vehicle, model,
    /// bump), or in a drawn study its own where its run's values change them; on the study's
    /// rough road when it has one.
    fn run(&self, study: &Study, ws: &mut Workspace, case: &Case) -> CaseRow {
        let (plain, with_series) = &self.settings[case.model];
        let settings = if study.series_cases.binary_search(&case.index).is_ok() {
            with_series
        } else {
            plain
        };
        let (nm, nb) = (study.models.len(), study.bumps.len());
        let (mut payload_kg, mut plant) = self.plant_of(study, case);
        let mut paths = &self.paths[(case.vehicle * nm + case.model) * nb + case.bump];
        let invalid = |payload_kg: f64, reason: String| CaseRow {
            case: *case,
            payload_kg,
            outcome: CaseOutcome::Invalid,
            reason,
            result: None,
        };
        let values = study.drawn_values(case);
        let (own_plant, own_paths);
        if case.draw.is_some() {
            let (setup, change) = match VehicleSetup::drawn(study, case, &values) {
                Ok(x) => x,
                Err(e) => return invalid(f64::NAN, e.to_string()),
            };
            payload_kg = setup.payload_kg;
            if change.plant {
                own_plant = setup.plant();
                plant = &own_plant;
            }
            if change.paths {
                own_paths = super::setup::own_paths(study, case, &setup);
                paths = &own_paths;
            }
        }
        match (plant, paths) {
            (Ok(plant), Ok(paths)) => {
                let r = match super::rough::CaseRoad::of(study, case, &values) {
                    Some(road) => super::rough::run(study, &road, case, plant, paths, settings, ws),
                    None => run_case(plant, paths, case.speed_kmh / 3.6, settings, ws),
                };
                row(*case, payload_kg, r)
            }
            (Err(e), _) => invalid(payload_kg, e.to_string()),
            (_, Err(e)) => invalid(payload_kg, e.to_string()),
        }
    }
}

/// For each setup its payload and the index, into the returned list of setups to build, of
/// the first setup with the same dynamics: the same vehicle as simulated once every parameter
/// that does not enter the equations of motion is set aside, the same payload, time step and
/// seat filter.
fn shared_dynamics(setups: &[VehicleSetup]) -> (Vec<(f64, usize)>, Vec<usize>) {
    let keys: Vec<String> = setups
        .iter()
        .map(|s| {
            let mut v = s.vehicle();
            for p in v.parameters().iter().filter(|p| !p.dynamic) {
                v.set_value(p.id, 0.0);
            }
            format!("{v:?} {} {} {}", s.payload_kg, s.dt, s.comfort)
        })
        .collect();
    let (of, distinct) = first_of_each(&keys);
    let plants = setups
        .iter()
        .zip(of)
        .map(|(s, k)| (s.payload_kg, k))
        .collect();
    (plants, distinct)
}

/// For each key the index of its first occurrence among the distinct keys, and the position
/// of each distinct key's first occurrence.
fn first_of_each(keys: &[String]) -> (Vec<usize>, Vec<usize>) {
    let mut first: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    let mut distinct = Vec::new();
    let of = keys
        .iter()
        .enumerate()
        .map(|(i, k)| {
            *first.entry(k.as_str()).or_insert_with(|| {
                distinct.push(i);
                distinct.len() - 1
            })
        })
        .collect();
    (of, distinct)
}

/// A case's row. Under the linear tyre law a jump or a lift-off puts the case outside the model;
/// under the unilateral law both are simulated events and the case keeps its figures.
fn row(case: Case, payload_kg: f64, r: CaseResult) -> CaseRow {
    let events = r.tyre == TyreLaw::Unilateral;
    let (outcome, reason) = if r.jumps && !events {
        (
            CaseOutcome::Jumps,
            format!(
                "{:.2} km/h is above the bump's critical speed {:.2} km/h: the wheel leaves the \
                 crest, the linear model does not hold",
                r.speed * 3.6,
                r.critical_speed * 3.6
            ),
        )
    } else if let Some(l) = r.lift_off.filter(|_| !events) {
        (
            CaseOutcome::LiftOff,
            format!(
                "tyre of axle {} lifts off at t = {:.3} s",
                l.axle + 1,
                l.time
            ),
        )
    } else if let Err(e) = &r.required_distance {
        (CaseOutcome::NotSettled, e.to_string())
    } else {
        (CaseOutcome::Ok, String::new())
    };
    CaseRow {
        case,
        payload_kg,
        outcome,
        reason,
        result: Some(r),
    }
}
