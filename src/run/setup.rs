//! How a case is set up: the one place that turns a case of a study (or a perturbed variant of
//! one: a candidate bump, a screened parameter, a calibrated vehicle) into what the simulation
//! needs.
//!
//! Three steps, each with its own type so that callers that share work can share it:
//! 1. [`VehicleSetup`]: the vehicle variant (its file with the study's overrides) with its
//!    model's tyres and its load state's payload, and the plant built from it at the study's
//!    time step (with the ISO 2631-1 seat filter when the study measures comfort). This is
//!    where a vehicle is assembled for simulation, and the only place.
//! 2. [`road_paths`]: the path each axle follows over the bump under the model's contact.
//! 3. [`case_settings`]: the study's settings under the model's tyre law.
//!
//! [`case_setup`] puts the three together for one case; the runner builds the same parts once
//! per (vehicle, load, model) and (vehicle, model, bump) and shares them between cases.
//!
//! References: docs/physics.md sections 1 (the vehicle and its load state), 2 and 10 (contact),
//! 3 (the time step), 11 (the seat's filter).

use crate::model::{ModelError, Vehicle};
use crate::road::{ProfileError, RoadPath};
use crate::sim::{CaseResult, Plant, Settings, Workspace, run_case};
use crate::study::{Case, Study};

/// A vehicle made ready to simulate: which variant, which tyres, how much payload, at which
/// time step, with or without the seat's filter.
#[derive(Debug, Clone)]
pub struct VehicleSetup {
    /// The vehicle as its file and the study's overrides give it, without payload.
    pub variant: Vehicle,
    /// The damping of every tyre, N·s/m, when the model sets it; `None`: each axle's own.
    pub tyre_damping: Option<f64>,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Time step, s.
    pub dt: f64,
    /// Whether the plant carries the driver's seat and the ISO 2631-1 Wk filter.
    pub comfort: bool,
}

impl VehicleSetup {
    /// Vehicle variant `vehicle` of `study` in load state `load` under model `model`.
    pub fn of(study: &Study, vehicle: usize, load: usize, model: usize) -> Self {
        let variant = &study.vehicles[vehicle];
        Self {
            variant: variant.clone(),
            tyre_damping: study.models[model].tyre_damping,
            payload_kg: study.loads[load].payload.kg(variant),
            dt: study.settings.dt,
            comfort: study.comfort,
        }
    }

    /// The variant with the model's tyres, without payload.
    pub fn unladen(&self) -> Vehicle {
        with_tyre_damping(&self.variant, self.tyre_damping)
    }

    /// The same setup with the model's tyres written into the variant, so that the variant's
    /// parameters are the ones simulated (what a screening perturbs).
    pub fn with_tyres_in_variant(self) -> Self {
        Self {
            variant: self.unladen(),
            tyre_damping: None,
            ..self
        }
    }

    /// The vehicle as simulated: the model's tyres, the payload on its bed.
    pub fn vehicle(&self) -> Vehicle {
        self.unladen().with_payload(self.payload_kg)
    }

    /// The plant of [`VehicleSetup::vehicle`]: its matrices, modes, bound and discretisation.
    pub fn plant(&self) -> Result<Plant, ModelError> {
        let v = self.vehicle();
        if self.comfort {
            Plant::with_comfort(v, self.dt)
        } else {
            Plant::new(v, self.dt)
        }
    }
}

/// What a drawn case changes in its listed setup (docs/physics.md section 14).
#[derive(Debug, Clone, Default)]
pub struct DrawnChange {
    /// Whether the plant differs from the listed one (a drawn payload, or a parameter that
    /// enters the equations of motion).
    pub plant: bool,
    /// Whether the road paths differ (a drawn tyre radius or cam parameter).
    pub paths: bool,
}

impl VehicleSetup {
    /// The setup of drawn case `case` whose run drew `values` (in the order of the study's
    /// drawn inputs) applied to its listed setup, and what that changed; an error names a drawn
    /// parameter value the vehicle cannot take.
    pub fn drawn(
        study: &Study,
        case: &Case,
        values: &[f64],
    ) -> Result<(Self, DrawnChange), ModelError> {
        use crate::study::drawn::Target;
        let mut setup = Self::of(study, case.vehicle, case.load, case.model);
        let mut change = DrawnChange::default();
        let Some(d) = &study.drawn else {
            return Ok((setup, change));
        };
        for (inp, &v) in d.inputs.iter().zip(values) {
            match &inp.target {
                Target::PayloadKg => setup.payload_kg = v,
                Target::PayloadFraction => {
                    setup.payload_kg = crate::study::LoadAmount::Fraction(v).kg(&setup.variant)
                }
                Target::Parameter(path) => {
                    let id = setup
                        .variant
                        .locate(path)
                        .map_err(|e| ModelError::Invalid {
                            key: crate::keypath::KeyPath::root().key(path),
                            reason: format!("drawn value {v}: {e}"),
                        })?;
                    setup.variant.set_value(id, v);
                    change.paths |= id.shapes_the_road();
                    change.plant |= id.is_dynamic();
                    continue;
                }
                Target::Speed | Target::Vehicle | Target::RoadGd | Target::RoadRealisation => {
                    continue;
                }
            }
            change.plant = true;
        }
        Ok((setup, change))
    }
}

/// Vehicle variant `vehicle` of `study` with the tyres of model `model`, without payload.
pub fn tyred_vehicle(study: &Study, vehicle: usize, model: usize) -> Vehicle {
    with_tyre_damping(&study.vehicles[vehicle], study.models[model].tyre_damping)
}

/// `v` with every tyre's damping `ct` (N·s/m), or as it is for `None`.
fn with_tyre_damping(v: &Vehicle, ct: Option<f64>) -> Vehicle {
    let mut out = v.clone();
    if let Some(ct) = ct {
        for a in &mut out.axles {
            a.tyre_damping = ct;
        }
    }
    out
}

/// The road path of every axle of vehicle variant `vehicle` over bump `bump` of `study`, under
/// the contact model `model` puts on it.
pub fn road_paths(
    study: &Study,
    vehicle: usize,
    model: usize,
    bump: usize,
) -> Result<Vec<RoadPath>, ProfileError> {
    let b = &study.bumps[bump];
    b.paths_under(study.models[model].contact_on(b), &study.vehicles[vehicle])
}

/// The settings of every case under model `model`: the study's, under its tyre law.
pub fn case_settings(study: &Study, model: usize) -> Settings {
    Settings {
        tyre: study.models[model].tyre,
        ..study.settings.clone()
    }
}

/// Why a case cannot be set up: its vehicle cannot be simulated, or its bump cannot be crossed
/// under its contact. Either is the case's outcome (`invalid`), never a failed run.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SetupError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Profile(#[from] ProfileError),
}

/// Everything one crossing simulates.
#[derive(Debug, Clone)]
pub struct CaseSetup {
    pub case: Case,
    pub vehicle: VehicleSetup,
    pub plant: Plant,
    /// One path per axle.
    pub paths: Vec<RoadPath>,
    pub settings: Settings,
}

impl CaseSetup {
    /// Crossing speed, m/s.
    pub fn speed(&self) -> f64 {
        self.case.speed_kmh / 3.6
    }

    /// Simulates the crossing.
    pub fn run(&self, ws: &mut Workspace) -> CaseResult {
        run_case(&self.plant, &self.paths, self.speed(), &self.settings, ws)
    }
}

/// Case `case`'s road paths over its bump under its model's contact for `vehicle`, its own
/// setup: where a drawn tyre radius or cam shapes them, not the shared ones.
pub(crate) fn own_paths(
    study: &Study,
    case: &Case,
    vehicle: &VehicleSetup,
) -> Result<Vec<RoadPath>, ProfileError> {
    let b = &study.bumps[case.bump];
    b.paths_under(study.models[case.model].contact_on(b), &vehicle.unladen())
}

/// Case `case` of `study` set up as the study's runner simulates it: in a drawn study with
/// its run's values (payload, vehicle parameters, the cams' road tables they shape). The road
/// before the bump is not part of the setup: a study with a `[road]` crosses it on top
/// (`run::rough`).
pub fn case_setup(study: &Study, case: &Case) -> Result<CaseSetup, SetupError> {
    let (vehicle, change) = match (&study.drawn, case.draw) {
        (Some(d), Some(run)) => VehicleSetup::drawn(study, case, &d.values(run))?,
        _ => (
            VehicleSetup::of(study, case.vehicle, case.load, case.model),
            DrawnChange::default(),
        ),
    };
    let plant = vehicle.plant()?;
    let paths = if change.paths {
        own_paths(study, case, &vehicle)?
    } else {
        road_paths(study, case.vehicle, case.model, case.bump)?
    };
    Ok(CaseSetup {
        case: *case,
        vehicle,
        plant,
        paths,
        settings: case_settings(study, case.model),
    })
}
