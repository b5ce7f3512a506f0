//! What a loaded vehicle is before it meets a bump: its static axle loads ([`AxleLoads`]) and its
//! modes of vibration ([`ModeRow`]: natural frequency, damping ratio, damped frequency, dominant
//! coordinate, shape), the one set of rows that `speedbump modes` prints ([`modes_text`]),
//! `report.md` tabulates and the Python `modes()` returns; and which loaded vehicles a vehicle
//! or study file stands for ([`loaded_vehicles`]), each study vehicle with the tyres of each of
//! its models ([`tyre_groups`]).
//!
//! An undamped mode's eigenvalue comes back with a real part of round-off (`ζ` of ±1e-16): a
//! ratio below [`UNDAMPED`] is reported as the 0 it is, and the mode is called undamped.
//!
//! References: docs/physics.md sections 1.7 (static axle loads) and 5 (modes).

use std::fmt::Write;
use std::path::Path;

use crate::G;
use crate::model::{BodyMap, Mode, ModelError, StaticLoads, Vehicle, static_loads};
use crate::sim::Plant;
use crate::study::{self, Source, Study, StudyError};

/// Damping ratios of smaller magnitude are an undamped mode's round-off, reported as 0.
pub const UNDAMPED: f64 = 1e-9;

/// How a mode's motion dies away.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Damping {
    /// `|ζ| <` [`UNDAMPED`]: it does not.
    Undamped,
    /// `0 < ζ < 1`: it oscillates as it decays.
    Underdamped,
    /// `ζ >= 1`: it creeps back without oscillating (a real eigenvalue).
    Overdamped,
}

/// One row of the modes table.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeRow {
    /// Undamped natural frequency `f_n`, Hz.
    pub frequency_hz: f64,
    /// Damping ratio `ζ`, 0 for an undamped mode.
    pub damping_ratio: f64,
    /// Damped frequency `f_d`, Hz.
    pub damped_frequency_hz: f64,
    /// Index of the dominant coordinate, into [`coordinates`].
    pub dominant: usize,
    /// The body or axle that holds the largest share of the mode's kinetic energy, into
    /// [`parts`].
    pub dominant_part: usize,
    /// That share, 0 to 1.
    pub energy_share: f64,
    /// Displacement shape over the [`coordinates`], largest entry +1.
    pub shape: Vec<f64>,
    /// Whether and how the mode is damped.
    pub damping: Damping,
}

impl ModeRow {
    /// The row of mode `m`.
    ///
    /// ```
    /// use speedbump::report::modes::{Damping, ModeRow};
    /// use speedbump::samples::{paper_tyres, sx3255dr434c};
    /// let plant = speedbump::sim::Plant::new(paper_tyres(sx3255dr434c()), 1e-3).unwrap();
    /// let rows: Vec<ModeRow> = plant.modes.iter().map(|m| ModeRow::of(&plant.vehicle, m)).collect();
    /// // On undamped tyres the walking beam's anti-phase mode has no damper in it
    /// // (docs/physics.md section 1.5): its round-off ratio is reported as 0.
    /// let beam: Vec<&ModeRow> = rows.iter().filter(|r| r.damping == Damping::Undamped).collect();
    /// assert_eq!(beam.len(), 1);
    /// assert_eq!(beam[0].damping_ratio, 0.0);
    /// // Each tandem axle bounces on its own tyre: f = sqrt(kt/m)/2π, kt = 3.5 MN/m, m = 1100 kg.
    /// let f = (3.5e6_f64 / 1100.0).sqrt() / std::f64::consts::TAU;
    /// assert!((beam[0].frequency_hz - f).abs() < 1e-9 * f);
    /// // It moves the two tandem axles in anti-phase and nothing else: all its energy is in
    /// // them, half in each.
    /// assert!((beam[0].energy_share - 0.5).abs() < 1e-9);
    /// ```
    pub fn of(v: &Vehicle, m: &Mode) -> Self {
        let undamped = m.damping_ratio.abs() < UNDAMPED;
        let damping = if undamped {
            Damping::Undamped
        } else if m.damping_ratio >= 1.0 {
            Damping::Overdamped
        } else {
            Damping::Underdamped
        };
        let energy = kinetic_energy(v, &m.shape);
        let total: f64 = energy.iter().sum();
        let (dominant_part, top) = energy
            .iter()
            .copied()
            .enumerate()
            .fold((0, f64::MIN), |b, (i, e)| if e > b.1 { (i, e) } else { b });
        Self {
            frequency_hz: m.frequency_hz,
            damping_ratio: if undamped { 0.0 } else { m.damping_ratio },
            damped_frequency_hz: m.damped_frequency_hz,
            dominant: m.dominant_dof(),
            dominant_part,
            energy_share: if total > 0.0 { top / total } else { 0.0 },
            shape: m.shape.clone(),
            damping,
        }
    }
}

impl ModeRow {
    /// `semitrailer (87 %)`: the part that holds most of the mode's kinetic energy, and its
    /// share.
    pub fn energy_text(&self, parts: &[String]) -> String {
        format!(
            "{} ({:.0} %)",
            parts[self.dominant_part],
            100.0 * self.energy_share
        )
    }
}

/// The rows of vehicle `v`'s `modes`, in their order.
pub fn mode_rows(v: &Vehicle, modes: &[Mode]) -> Vec<ModeRow> {
    modes.iter().map(|m| ModeRow::of(v, m)).collect()
}

/// The parts a mode's kinetic energy is shared among: each body by name, then each axle by
/// name.
pub fn parts(v: &Vehicle) -> Vec<String> {
    v.bodies
        .iter()
        .map(|b| b.name.clone())
        .chain(v.axles.iter().map(|a| a.name.clone()))
        .collect()
}

/// Each part's kinetic energy in a mode of shape `shape` (to a common factor `ω²/2`): body k's
/// `m_k·ż_k² + J_k·θ̇_k²` from its coordinates `r = L·φ` (docs/physics.md section 13), axle
/// i's `m_i·φ_i²`. The parts of a shape's energy sum to `φᵀ·M·φ`.
fn kinetic_energy(v: &Vehicle, shape: &[f64]) -> Vec<f64> {
    let map = BodyMap::new(v);
    let bodies = v.bodies.iter().enumerate().map(|(k, b)| {
        let r = |row: usize| -> f64 { (0..shape.len()).map(|c| map.l[(row, c)] * shape[c]).sum() };
        b.mass * r(2 * k).powi(2) + b.pitch_inertia * r(2 * k + 1).powi(2)
    });
    let axles = v
        .axles
        .iter()
        .enumerate()
        .map(|(i, a)| a.mass * shape[v.axle_dof(i)].powi(2));
    bodies.chain(axles).collect()
}

/// The names of a vehicle's coordinates, in the order of a mode's shape: `z_b`, `theta`, then
/// `z_<axle>` for each axle.
pub fn coordinates(v: &Vehicle) -> Vec<String> {
    v.dof_names()
}

/// One axle's static load.
#[derive(Debug, Clone, PartialEq)]
pub struct AxleLoad {
    /// The axle's name.
    pub name: String,
    /// Its distance behind the front axle, m.
    pub x_m: f64,
    /// Its static tyre force, N.
    pub force_n: f64,
}

impl AxleLoad {
    /// The load as a mass, kg (force / g).
    pub fn kg(&self) -> f64 {
        self.force_n / G
    }

    /// The load in kN.
    pub fn kn(&self) -> f64 {
        self.force_n / 1e3
    }
}

/// The static axle loads of a loaded vehicle, one row per axle and their total.
#[derive(Debug, Clone, PartialEq)]
pub struct AxleLoads {
    /// Each axle's load, front first.
    pub axles: Vec<AxleLoad>,
    /// The sum of the tyre forces, N.
    pub total_n: f64,
}

impl AxleLoads {
    /// The rows of `loads`, the static loads of `v`.
    pub fn new(v: &Vehicle, loads: &StaticLoads) -> Self {
        Self {
            axles: v
                .axles
                .iter()
                .zip(&loads.tyre_force)
                .map(|(a, f)| AxleLoad {
                    name: a.name.clone(),
                    x_m: a.x,
                    force_n: *f,
                })
                .collect(),
            total_n: loads.total(),
        }
    }

    /// The static axle loads of `v` (`model::static_loads`).
    pub fn of(v: &Vehicle) -> Self {
        Self::new(v, &static_loads(v))
    }

    /// The total as a mass, kg.
    pub fn total_kg(&self) -> f64 {
        self.total_n / G
    }

    /// The total in kN.
    pub fn total_kn(&self) -> f64 {
        self.total_n / 1e3
    }
}

/// The text block `speedbump modes` prints for `v` in the load state named `load`: its mass and
/// centre of gravity, its static axle loads and its modes, with the model built at time step
/// `dt` (s; the modes do not depend on it).
pub fn modes_text(v: &Vehicle, load: &str, dt: f64) -> Result<String, ModelError> {
    let plant = Plant::new(v.clone(), dt)?;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n{} · {load}: payload {:.0} kg, total {:.0} kg, CoG {:.3} m behind the front axle, {:.2} m high",
        v.name,
        v.payload,
        v.total_mass(),
        cog_x(v),
        v.cog_height()
    );
    let loads = AxleLoads::new(v, &plant.static_loads);
    let _ = writeln!(s, "  static axle loads:");
    for a in &loads.axles {
        let _ = writeln!(
            s,
            "    {:<10} x = {:>5.2} m  {:>9.1} kg  {:>7.2} kN",
            a.name,
            a.x_m,
            a.kg(),
            a.kn()
        );
    }
    let _ = writeln!(s, "    {:<10} {:>22.1} kg", "total", loads.total_kg());
    modes_lines(&mut s, v, &mode_rows(v, &plant.modes));
    Ok(s)
}

/// The modes part of [`modes_text`].
fn modes_lines(s: &mut String, v: &Vehicle, rows: &[ModeRow]) {
    let (dofs, parts) = (coordinates(v), parts(v));
    let _ = writeln!(s, "  modes:");
    let _ = writeln!(
        s,
        "    {:>8} {:>9} {:>9}  {:<14} {:<22} shape [{}]",
        "f_n Hz",
        "ζ",
        "f_d Hz",
        "dominant",
        "energy mostly in",
        dofs.join(", ")
    );
    for r in rows {
        let shape: Vec<String> = r.shape.iter().map(|x| format!("{x:+.3}")).collect();
        let note = match r.damping {
            Damping::Undamped => "  undamped",
            Damping::Overdamped => "  overdamped",
            Damping::Underdamped => "",
        };
        let _ = writeln!(
            s,
            "    {:>8.3} {:>9.4} {:>9.3}  {:<14} {:<22} [{}]{note}",
            r.frequency_hz,
            r.damping_ratio,
            r.damped_frequency_hz,
            dofs[r.dominant],
            r.energy_text(&parts),
            shape.join(", ")
        );
    }
}

/// The whole vehicle's centre of gravity behind the front axle, m: the bodies' and the axles'
/// masses (the payload is in its body's) about the front axle.
fn cog_x(v: &Vehicle) -> f64 {
    v.cog_x()
}

/// A vehicle in one load state, and the words that name the state.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedVehicle {
    /// The vehicle, carrying the state's payload.
    pub vehicle: Vehicle,
    /// The state, such as `curb`, `laden` or `laden, tyres of model paper, stiff`.
    pub label: String,
}

/// The loaded vehicles `speedbump modes` describes for `file`: a study file's
/// ([`study_states`]) or a vehicle file's ([`vehicle_states`]). A file is a study when one of
/// its lines starts with `vehicles`, the key a vehicle file never has.
pub fn loaded_vehicles(file: &Path) -> Result<Vec<LoadedVehicle>, StudyError> {
    let src = Source::read(file)?;
    let is_study = src
        .text
        .lines()
        .any(|l| l.trim_start().starts_with("vehicles"));
    if is_study {
        Ok(study_states(&study::load_study(file)?))
    } else {
        let v = study::vehicle_file::vehicle_from_source(&src)?;
        Ok(vehicle_states(&v))
    }
}

/// Every vehicle variant of `study` in every load state, under the tyres of each tyre group
/// ([`tyre_groups`]), named by the group's models when the variant has more than one.
pub fn study_states(study: &Study) -> Vec<LoadedVehicle> {
    let mut out = Vec::new();
    for vi in 0..study.vehicles.len() {
        let groups = tyre_groups(study, vi);
        let named = groups.len() > 1;
        for l in &study.loads {
            // The load state a drawn payload replaces case by case, shown empty.
            let load = if study.draws_payload() && l.name == "drawn" {
                "payload drawn, shown empty".to_string()
            } else {
                l.name.clone()
            };
            // A variant of the study's overrides is named by its values.
            let set = study.overrides_of(vi);
            let load = if set.is_empty() {
                load
            } else {
                format!("{load}, {}", set.join(", "))
            };
            for g in &groups {
                let label = if named {
                    format!("{load}, tyres of model {}", g.models.join(", "))
                } else {
                    load.clone()
                };
                out.push(LoadedVehicle {
                    vehicle: g.vehicle.with_payload(l.payload.kg(&g.vehicle)),
                    label,
                });
            }
        }
    }
    out
}

/// A vehicle file's vehicle with no payload (`curb`) and with its rated payload.
pub fn vehicle_states(v: &Vehicle) -> Vec<LoadedVehicle> {
    vec![
        LoadedVehicle {
            vehicle: v.clone(),
            label: "curb".into(),
        },
        LoadedVehicle {
            vehicle: v.with_payload(v.payload_bay.rated),
            label: "rated payload".into(),
        },
    ]
}

/// A study's vehicle variant under the tyres of some of its models.
#[derive(Debug, Clone, PartialEq)]
pub struct TyreGroup<'s> {
    /// The models whose tyres make this vehicle, in model order.
    pub models: Vec<&'s str>,
    /// The variant with those tyres, without payload.
    pub vehicle: Vehicle,
}

/// Vehicle variant `vi` of `study` under each model's tyres, models whose tyres make the same
/// vehicle sharing one group, in the order of their first model: the vehicles worth
/// describing, since a model's contact or tyre law changes no mode.
pub fn tyre_groups(study: &Study, vi: usize) -> Vec<TyreGroup<'_>> {
    let mut groups: Vec<TyreGroup<'_>> = Vec::new();
    for (mi, m) in study.models.iter().enumerate() {
        let v = crate::run::setup::tyred_vehicle(study, vi, mi);
        match groups.iter_mut().find(|g| g.vehicle == v) {
            Some(g) => g.models.push(&m.name),
            None => groups.push(TyreGroup {
                models: vec![&m.name],
                vehicle: v,
            }),
        }
    }
    groups
}
