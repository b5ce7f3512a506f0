//! The input layer: study and calibration files, resolved from the file as written into what
//! to run.
//!
//! Two stages: [`raw`] deserialises a study exactly as written and rejects unknown keys and
//! wrong types; [`resolve`] converts units, reads the vehicle and polyline files, expands lists
//! and ranges, checks every range and yields a [`Study`]. [`calibration`] does the same for a
//! calibration file. Both build on the same pieces: [`check`] (self-describing ranges, compact
//! numbers in messages), [`expand`] (grids and zip groups), [`csv_file`] (CSV inputs),
//! [`bump`], [`settings`] (settings, scale, and the time-step checks, among them
//! [`MAX_SAMPLES_PER_CASE`]), [`common`] (vehicle file, payload, speeds, references) and
//! [`spec`] (the `[optimize]` and `[sensitivity]` specs the `optimize` layer reads).
//!
//! Expansion order (so that `case` numbers are stable): vehicle file, then its override
//! variants (override paths in sorted order, the first slowest; a zip group counts once, at its
//! first path), then load state (each `[[load]]` in order, its swept values in order), then
//! model (each `[[model]]` in order; one when the study names none), then bump (each `[[bump]]`
//! in order, its dimensions height, width, ramp as a grid, the first slowest, zip groups once),
//! then speed, which varies fastest.

pub mod bump;
pub mod calibration;
pub mod check;
pub mod common;
pub mod copy;
pub mod csv_file;
pub mod drawn;
pub mod expand;
pub mod models;
pub mod overrides;
pub mod raw;
pub mod resolve;
pub mod road;
pub mod series;
pub mod settings;
pub mod source;
pub mod spec;
pub mod traffic;
pub mod values;
pub mod vehicle_file;

use std::path::PathBuf;

pub use calibration::{load_calibration, resolve_calibration};
pub use resolve::{MAX_CASES, load_study, load_study_with, resolve_study};
pub use settings::MAX_SAMPLES_PER_CASE;
pub use source::{InputError, ReadError, Source};
pub use vehicle_file::load_vehicle;

use crate::model::{Axle, Vehicle};
use crate::road::{Contact, Profile, ProfileError, RoadPath};
use crate::sim::{Settings, TyreLaw};

/// Why a study cannot be run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Read(#[from] ReadError),
}

/// A named load state.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadState {
    pub name: String,
    /// Payload, kg, resolved per vehicle (a fraction of the rated payload depends on it).
    pub payload: LoadAmount,
    /// Its share of the traffic as written (`[[load]] share`, split over a sweep's values).
    pub share: Option<f64>,
}

/// The traffic a study's vehicles and loads stand for (`traffic_shares`, `[[load]] share`):
/// the share of every crossing by each vehicle variant in each load state, normalised to 1
/// (docs/physics.md section 13).
#[derive(Debug, Clone, PartialEq)]
pub struct Traffic {
    /// `share[vehicle][load]`, summing to 1; a vehicle file's share is split evenly over its
    /// override variants, and a vehicle or load left out of the shares counts equally.
    pub share: Vec<Vec<f64>>,
    /// The vehicle file of each variant, and each file's name.
    pub file_of: Vec<usize>,
    pub files: Vec<String>,
}

/// How much a load state carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoadAmount {
    /// kg.
    Mass(f64),
    /// Fraction of the vehicle's rated payload.
    Fraction(f64),
}

impl LoadAmount {
    /// Payload in kg on vehicle `v`.
    pub fn kg(&self, v: &Vehicle) -> f64 {
        match *self {
            LoadAmount::Mass(m) => m,
            LoadAmount::Fraction(f) => f * v.payload_bay.rated,
        }
    }
}

/// How the tyres follow a bump, as a study file names it (docs/physics.md sections 2 and 10).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// The tyre follows the profile (the seed study's assumption).
    Point,
    /// A rigid wheel of each axle's tyre radius rolls over it.
    Rolling,
    /// Each axle's flexible tyre, its tandem elliptical cam (the default).
    Envelope,
}

impl ContactKind {
    /// `point`, `rolling` or `envelope`.
    pub fn name(&self) -> &'static str {
        match self {
            ContactKind::Point => "point",
            ContactKind::Rolling => "rolling",
            ContactKind::Envelope => "envelope",
        }
    }

    /// The contact of one axle's tyre: its radius rolling, its cam under envelope.
    pub fn of(&self, axle: &Axle) -> Result<Contact, ProfileError> {
        match self {
            ContactKind::Point => Ok(Contact::Point),
            ContactKind::Rolling => Ok(Contact::Rolling {
                radius: axle.tyre_radius,
            }),
            ContactKind::Envelope => {
                axle.cam
                    .map(|cam| Contact::Envelope { cam })
                    .ok_or_else(|| ProfileError::MissingCam {
                        axle: axle.name.clone(),
                    })
            }
        }
    }

    /// How far before and after a bump a tyre of `v` can start and stop following it, m: 0 for
    /// point contact, the tyre radius rolling, the cam's half-length plus half its spacing under
    /// envelope contact.
    pub fn reach(&self, v: &Vehicle) -> f64 {
        let each = |a: &Axle| match self {
            ContactKind::Point => 0.0,
            ContactKind::Rolling => a.tyre_radius,
            ContactKind::Envelope => a.cam.map_or(0.0, |c| c.a_e + 0.5 * c.l_s),
        };
        v.axles.iter().map(each).fold(0.0, f64::max)
    }
}

/// A bump of the study: its profile and how the tyres follow it.
#[derive(Debug, Clone, PartialEq)]
pub struct Bump {
    pub name: String,
    pub profile: Profile,
    pub contact: ContactKind,
}

impl Bump {
    /// `name A×B mm`, as tables and legends name a bump.
    pub fn label(&self) -> String {
        format!(
            "{} {:.0}×{:.0} mm",
            self.name,
            self.profile.height() * 1e3,
            self.profile.width() * 1e3
        )
    }

    /// The path every axle of `v` follows over this bump: the profile itself under point
    /// contact, each axle's own rolling path or effective road otherwise. Axles whose tyres are
    /// alike share one path (and its table).
    pub fn paths(&self, v: &Vehicle) -> Result<Vec<RoadPath>, ProfileError> {
        self.paths_under(self.contact, v)
    }

    /// As [`Bump::paths`], under the contact `kind` instead of the bump's own (a model's).
    pub fn paths_under(
        &self,
        kind: ContactKind,
        v: &Vehicle,
    ) -> Result<Vec<RoadPath>, ProfileError> {
        let mut out: Vec<(Contact, RoadPath)> = Vec::with_capacity(v.n_axles());
        for a in &v.axles {
            let contact = kind.of(a)?;
            let path = match out.iter().find(|(c, _)| *c == contact) {
                Some((_, p)) => p.clone(),
                None => RoadPath::new(self.profile.clone(), contact)?,
            };
            out.push((contact, path));
        }
        Ok(out.into_iter().map(|(_, p)| p).collect())
    }
}

/// One of a study's models of the tyre (`[[model]]`, docs/physics.md section 10): how the tyres
/// meet the road. A study that names none has one, [`Model::DEFAULT_NAME`], made of its bumps'
/// contact, `settings.tyre` and the vehicle files' tyre damping.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub name: String,
    /// The contact on every bump; `None`: each bump's own.
    pub contact: Option<ContactKind>,
    /// The tyre law.
    pub tyre: TyreLaw,
    /// The damping of every tyre, N·s/m; `None`: each axle's, from its vehicle file.
    pub tyre_damping: Option<f64>,
}

impl Model {
    /// The name of the one model of a study without `[[model]]`.
    pub const DEFAULT_NAME: &str = "default";

    /// The contact this model puts on `bump`.
    pub fn contact_on(&self, bump: &Bump) -> ContactKind {
        self.contact.unwrap_or(bump.contact)
    }
}

/// One case of a study's expansion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// 0-based index in expansion order.
    pub index: usize,
    pub vehicle: usize,
    pub load: usize,
    pub model: usize,
    pub bump: usize,
    /// Speed, km/h, as written or drawn.
    pub speed_kmh: f64,
    /// The run of a drawn study's design this case is (`Study::drawn`), `None` in a listed
    /// study.
    pub draw: Option<usize>,
}

/// A resolved study.
#[derive(Debug, Clone)]
pub struct Study {
    pub name: String,
    pub description: String,
    /// The study file.
    pub file: PathBuf,
    /// Vehicle variants: each vehicle file with each combination of its override values.
    pub vehicles: Vec<Vehicle>,
    /// Override paths set by the study (`tandem.damping`), sorted.
    pub params: Vec<String>,
    /// The value of each override path for each vehicle variant, `param_values[v][p]`.
    pub param_values: Vec<Vec<f64>>,
    pub loads: Vec<LoadState>,
    /// The tyre models, at least one.
    pub models: Vec<Model>,
    pub bumps: Vec<Bump>,
    /// Speeds, km/h.
    pub speeds_kmh: Vec<f64>,
    pub settings: Settings,
    /// Whether every case measures ride comfort at the seat (`settings.comfort`, or a
    /// comfort constraint or objective of `[optimize]`): its plants carry the ISO 2631-1 filter.
    pub comfort: bool,
    /// Cases whose time series are written, in case order.
    pub series_cases: Vec<usize>,
    /// Reference distances drawn beside the computed ones.
    pub reference_points: Vec<ReferencePoint>,
    /// Bump design optimisation, when the study asks for it.
    pub optimize: Option<spec::DesignSpec>,
    /// Sensitivity screening, when the study asks for it.
    pub sensitivity: Option<spec::SensitivitySpec>,
    /// The traffic mix, when the study gives shares.
    pub traffic: Option<Traffic>,
    /// The drawn inputs and their design, when the study draws its cases.
    pub drawn: Option<drawn::Drawn>,
    /// The rough road every case crosses, when the study gives `[road]`.
    pub road: Option<RoadSpec>,
}

/// `[road]`: an ISO 8608 rough road from `approach` m before the bump to the end of the
/// scale's search (docs/physics.md section 14).
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSpec {
    /// The roughness (a drawn `road.gd_n0` replaces its `gd_n0` case by case).
    pub rough: crate::road::iso8608::RoughRoad,
    /// Rough road before the bump, m.
    pub approach: f64,
}

/// A published or measured distance at a speed.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferencePoint {
    pub label: String,
    pub speed_kmh: f64,
    pub distance_m: f64,
}

impl Study {
    /// The drawn value of every input of `case`'s run, in the order of the drawn inputs
    /// ([`drawn::Drawn::values`]); empty for a listed case.
    pub fn drawn_values(&self, case: &Case) -> Vec<f64> {
        match (&self.drawn, case.draw) {
            (Some(d), Some(run)) => d.values(run),
            _ => Vec::new(),
        }
    }

    /// Most axles of any vehicle (the number of `axle{i}` columns).
    pub fn max_axles(&self) -> usize {
        self.vehicles
            .iter()
            .map(Vehicle::n_axles)
            .max()
            .unwrap_or(0)
    }

    /// Most bodies of any vehicle (`body{k}`, `pitch{k}` columns for k >= 2).
    pub fn max_bodies(&self) -> usize {
        self.vehicles
            .iter()
            .map(|v| v.bodies.len())
            .max()
            .unwrap_or(0)
    }

    /// Number of cases.
    pub fn n_cases(&self) -> usize {
        let (vehicles, speeds, runs) = self.drawn_dims();
        vehicles * self.loads.len() * self.models.len() * self.bumps.len() * speeds * runs
    }

    /// The listed vehicles and speeds a case runs over (one slot each when drawn), and the
    /// runs of the drawn design (1 in a listed study).
    fn drawn_dims(&self) -> (usize, usize, usize) {
        let Some(d) = &self.drawn else {
            return (self.vehicles.len(), self.speeds_kmh.len(), 1);
        };
        let vehicles = if d.draws(&drawn::Target::Vehicle) {
            1
        } else {
            self.vehicles.len()
        };
        let speeds = if d.draws(&drawn::Target::Speed) {
            1
        } else {
            self.speeds_kmh.len()
        };
        (vehicles, speeds, d.n_runs())
    }

    /// The cases in expansion order: vehicle variant, load, model, bump variant, speed, and in
    /// a drawn study the design's run (fastest). A drawn vehicle or speed takes its listed
    /// dimension's place.
    pub fn cases(&self) -> Vec<Case> {
        (0..self.n_cases()).map(|i| self.case(i)).collect()
    }

    /// Case number `index` of [`Study::cases`] (`index < n_cases()`), without the others.
    pub fn case(&self, index: usize) -> Case {
        let (vehicles, speeds, runs) = self.drawn_dims();
        let dims = [
            vehicles,
            self.loads.len(),
            self.models.len(),
            self.bumps.len(),
            speeds,
            runs,
        ];
        let mut at = [0; 6];
        let mut rest = index;
        for k in (0..dims.len()).rev() {
            at[k] = rest % dims[k];
            rest /= dims[k];
        }
        self.case_at(index, [at[0], at[1], at[2], at[3], at[4]], at[5])
    }

    /// Case number `index`: listed dimensions `[vehicle, load, model, bump, speed]`, drawn run
    /// `run`.
    fn case_at(&self, index: usize, at: [usize; 5], run: usize) -> Case {
        let [vehicle, load, model, bump, speed] = at;
        let mut case = Case {
            index,
            vehicle,
            load,
            model,
            bump,
            speed_kmh: self.speeds_kmh.get(speed).copied().unwrap_or(f64::NAN),
            draw: None,
        };
        if let Some(d) = &self.drawn {
            case.draw = Some(run);
            let values = d.values(run);
            for (inp, v) in d.inputs.iter().zip(values) {
                match inp.target {
                    drawn::Target::Speed => case.speed_kmh = v,
                    // A discrete law's value is exactly one of the indices it was given.
                    drawn::Target::Vehicle => case.vehicle = v as usize,
                    _ => {}
                }
            }
        }
        case
    }

    /// Whether a drawn input of the study sets `target`.
    pub fn draws(&self, target: &drawn::Target) -> bool {
        self.drawn.as_ref().is_some_and(|d| d.draws(target))
    }

    /// Whether a drawn input sets the payload (`payload_kg` or `payload_fraction`): its one load
    /// state, `drawn`, stands for a payload each case draws, and is shown empty.
    pub fn draws_payload(&self) -> bool {
        use drawn::Target;
        self.draws(&Target::PayloadKg) || self.draws(&Target::PayloadFraction)
    }

    /// The override values of vehicle variant `vehicle`, each as `path = value` (none for a
    /// study without `[overrides]`).
    pub fn overrides_of(&self, vehicle: usize) -> Vec<String> {
        self.params
            .iter()
            .zip(&self.param_values[vehicle])
            .map(|(p, x)| format!("{p} = {x}"))
            .collect()
    }

    /// Whether the study runs more than one model (tables and charts then name each).
    pub fn compares_models(&self) -> bool {
        self.models.len() > 1
    }

    /// The contact of case `c`: its model's, or its bump's.
    pub fn contact(&self, c: &Case) -> ContactKind {
        self.models[c.model].contact_on(&self.bumps[c.bump])
    }
}
