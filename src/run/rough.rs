//! A case on the study's rough road: its realisation, reproducible from the study's seed and
//! the case's number alone, each axle's road under the case's contact, and the crossing on it
//! (docs/physics.md section 14).
//!
//! Under envelope contact each distinct cam of the vehicle's tyres envelops the road alone (on
//! the road's 1 cm grid: the input the road alone gives) and, near the bump, road and bump
//! together and the road alone on a 1 mm grid: their difference is the bump's own part of the
//! tyre's road, zero wherever the cam does not reach the bump. Rolling contact is the same with
//! each tyre's rigid circle as its cam ([`Cam::circle`]).

use super::CaseSetup;
use crate::road::iso8608::{DEFAULT_DX, RoughProfile};
use crate::road::{Cam, Contact, RoadPath, enveloped};
use crate::sim::{CaseResult, Plant, RoughCase, Settings, Workspace, run_case_on_road};
use crate::study::drawn::Target;
use crate::study::{Bump, Case, ContactKind, RoadSpec, Study};

/// The grid of the bump's own part of an effective road, m (as the flat road's tables, adjusted
/// so that the bump's width is a whole number of steps).
const FINE: f64 = 1e-3;

/// The study's road as one case meets it: with the case's drawn roughness, realised from the
/// study's seed and `stream` (the case's number, or the bits of its drawn realisation).
pub(super) struct CaseRoad {
    pub spec: RoadSpec,
    pub stream: u64,
}

impl CaseRoad {
    /// The road of case `case` of `study`, whose drawn values (if any) are `values`; `None`
    /// without a `[road]`.
    pub(super) fn of(study: &Study, case: &Case, values: &[f64]) -> Option<CaseRoad> {
        let mut spec = study.road.clone()?;
        let drawn = |t: Target| {
            let d = study.drawn.as_ref()?;
            values.get(d.index_of(&t)?).copied()
        };
        if let Some(gd) = drawn(Target::RoadGd) {
            spec.rough.gd_n0 = gd;
        }
        // A drawn realisation picks the road by its value's bits, so that the runs of a
        // Saltelli design that share it cross the same road; else each case crosses its own.
        let stream = drawn(Target::RoadRealisation).map_or(case.index as u64, f64::to_bits);
        Some(CaseRoad { spec, stream })
    }
}

/// A case's rough road as its runner sets it up, for `export`: the road's realisation and each
/// axle's own part of the bump. Under linear tyres the bump's own response, from which the
/// case's decay time, distance and peaks come, is exactly the crossing of `own` on a level road
/// (docs/physics.md section 14).
#[derive(Debug, Clone)]
pub struct RoughSetup {
    /// The road's realisation over the bump's coordinate (m from the bump's leading edge),
    /// before the fade-in over the first third of the approach.
    pub profile: RoughProfile,
    /// Road before the bump, m.
    pub approach: f64,
    /// Each axle's own part of the bump: the bump itself under point contact, else the
    /// effective road over road and bump less that over the road alone.
    pub own: Vec<RoadPath>,
}

/// [`RoughSetup`] of the case `setup` sets up over a level road (`None` without a `[road]`):
/// its settings' scale sets how far the road reaches, and so its realisation.
pub fn rough_setup(study: &Study, setup: &CaseSetup) -> Option<RoughSetup> {
    let case = &setup.case;
    let road = CaseRoad::of(study, case, &study.drawn_values(case))?;
    let ready = prepare(
        study,
        &road,
        case,
        &setup.plant,
        &setup.paths,
        &setup.settings,
    );
    Some(RoughSetup {
        profile: ready.profile,
        approach: road.spec.approach,
        own: ready.own.unwrap_or_else(|| setup.paths.clone()),
    })
}

/// What a case on a rough road is run with: the realised profile and, under envelope or
/// rolling contact, the bump's own part of each axle's effective road and the effective road of
/// the road alone under each distinct cam (`alone[which[i]]` for axle `i`).
struct Prepared {
    profile: RoughProfile,
    own: Option<Vec<RoadPath>>,
    alone: Vec<RoughProfile>,
    which: Vec<usize>,
}

impl Prepared {
    /// The road alone under each of `n` axles: the profile itself under point contact, else
    /// the effective road of the axle's cam.
    fn roads(&self, n: usize) -> Vec<&RoughProfile> {
        match self.own {
            None => vec![&self.profile; n],
            Some(_) => self.which.iter().map(|&k| &self.alone[k]).collect(),
        }
    }
}

/// Case `case` of `study` on its `road`, with its plant, paths and settings.
pub(super) fn run(
    study: &Study,
    road: &CaseRoad,
    case: &Case,
    plant: &Plant,
    paths: &[RoadPath],
    settings: &Settings,
    ws: &mut Workspace,
) -> CaseResult {
    let ready = prepare(study, road, case, plant, paths, settings);
    let on = RoughCase {
        roads: ready.roads(paths.len()),
        approach: road.spec.approach,
    };
    let own = ready.own.as_deref().unwrap_or(paths);
    run_case_on_road(plant, own, case.speed_kmh / 3.6, settings, ws, &on)
}

/// The road of case `case` realised and, under envelope or rolling contact, enveloped.
fn prepare(
    study: &Study,
    road: &CaseRoad,
    case: &Case,
    plant: &Plant,
    paths: &[RoadPath],
    settings: &Settings,
) -> Prepared {
    let rough = road.spec.rough;
    let seed = study.drawn.as_ref().map_or(0, |d| d.seed);
    let x_last = plant.vehicle.axles.iter().map(|a| a.x).fold(0.0, f64::max);
    let far = settings
        .scale
        .as_ref()
        .map_or(0.0, |s| s.d_max + s.platform);
    // From behind the last axle at the approach's start to past the front axle at the search's
    // end, a metre spare at each end.
    let x0 = -(road.spec.approach + x_last) - 1.0;
    let length = far + x_last + 1.0 - x0;
    let profile = rough.realise(seed, road.stream, x0, length, DEFAULT_DX);
    if study.contact(case) == ContactKind::Point {
        return Prepared {
            profile,
            own: None,
            alone: Vec::new(),
            which: Vec::new(),
        };
    }
    let bump = &study.bumps[case.bump];
    let cams: Vec<(Cam, Contact)> = paths
        .iter()
        .map(|p| match p.contact() {
            Contact::Envelope { cam } => (cam, p.contact()),
            Contact::Rolling { radius } => (Cam::circle(radius), p.contact()),
            Contact::Point => unreachable!("point contact takes the road as it is"),
        })
        .collect();
    let mut distinct: Vec<(Cam, RoughProfile, RoadPath)> = Vec::new();
    for (cam, contact) in &cams {
        if !distinct.iter().any(|(c, _, _)| c == cam) {
            let n = profile.heights.len();
            let alone = RoughProfile {
                heights: enveloped(&|x| profile.height(x), profile.x0, profile.dx, n, *cam),
                ..profile.clone()
            };
            distinct.push((*cam, alone, bump_part(&profile, bump, *cam, *contact)));
        }
    }
    let of = |cam: &Cam| distinct.iter().position(|(c, _, _)| c == cam).unwrap_or(0);
    let which: Vec<usize> = cams.iter().map(|(c, _)| of(c)).collect();
    let own = which.iter().map(|&k| distinct[k].2.clone()).collect();
    Prepared {
        profile,
        own: Some(own),
        alone: distinct.into_iter().map(|(_, alone, _)| alone).collect(),
        which,
    }
}

/// The bump's own part of the effective road of `cam` over `road`: the effective road over
/// road and bump less that over the road alone, on a grid of about 1 mm reaching twice the cam's
/// reach beyond the bump on each side (outside it both agree, bit for bit). `contact` is the
/// contact the cam stands for (the envelope of a tyre, or a rigid wheel's circle).
fn bump_part(road: &RoughProfile, bump: &Bump, cam: Cam, contact: Contact) -> RoadPath {
    let width = bump.profile.width();
    // The flat road's grid (a whole number of steps across the bump), so that on a level road
    // the part is the flat road's table.
    let step = width / (width / FINE).ceil().max(1.0);
    let lead = ((2.0 * (cam.a_e + 0.5 * cam.l_s) + 0.02) / step).ceil();
    let x0 = -lead * step;
    let n = (2.0 * lead + width / step).round() as usize + 1;
    let alone = enveloped(&|x| road.height(x), x0, step, n, cam);
    let with = enveloped(&|x| road.height(x) + bump.profile.h(x), x0, step, n, cam);
    let part = with.iter().zip(&alone).map(|(b, a)| b - a).collect();
    RoadPath::from_nodes(bump.profile.clone(), contact, x0, step, part)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::Profile;
    use crate::road::iso8608::RoughRoad;
    use crate::study::ContactKind;

    /// The preset's front tyre cam (studies/vehicles/sx3255dr434c.toml).
    fn cam() -> Cam {
        crate::samples::sx3255dr434c().axles[0]
            .cam
            .expect("the preset's tyres have cams")
    }

    fn type_b() -> Bump {
        Bump {
            name: "b".into(),
            profile: Profile::Arc {
                height: 0.05,
                width: 0.38,
            },
            contact: ContactKind::Envelope,
        }
    }

    /// On a level road the bump's own part is the flat road's effective road, tabulated
    /// independently from the profile (`RoadPath::new`): within the sampled cam's error (the
    /// cam's drop over a grid step, below 2 µm) at every point.
    #[test]
    fn on_a_level_road_the_bump_part_is_the_flat_effective_road() {
        let level = RoughProfile {
            x0: -5.0,
            dx: DEFAULT_DX,
            heights: vec![0.0; 1001],
        };
        let part = bump_part(&level, &type_b(), cam(), Contact::Envelope { cam: cam() });
        let flat = RoadPath::new(type_b().profile, Contact::Envelope { cam: cam() }).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..4000 {
            let s = -1.0 + k as f64 * 6e-4;
            worst = worst.max((part.eval(s).0 - flat.eval(s).0).abs());
        }
        assert!(worst < 5e-6, "{worst} m");
    }

    /// A rigid wheel's circle as a cam, on a level road, gives the closed-form rolling path over
    /// the arc (`src/road/contact.rs`): at the table's nodes within a micrometre (the best of
    /// the 1 mm grid's candidate contacts misses the true one by at most
    /// `(1/r + 1/R)/2·(step/2)²`, 0.56 µm for the arc's r = 0.386 m and R = 0.53 m), and between
    /// them within the linear interpolation of the path's kink where it leaves the ground (its
    /// slope there, below 0.5, times half a step).
    #[test]
    fn on_a_level_road_a_circle_cam_gives_the_rolling_path() {
        let level = RoughProfile {
            x0: -5.0,
            dx: DEFAULT_DX,
            heights: vec![0.0; 1001],
        };
        let radius = 0.53;
        let rolling = Contact::Rolling { radius };
        let part = bump_part(&level, &type_b(), Cam::circle(radius), rolling);
        let flat = RoadPath::new(type_b().profile, rolling).unwrap();
        let gap = |s: f64| (part.eval(s).0 - flat.eval(s).0).abs();
        let at_nodes = (-1000..1400)
            .map(|k| gap(k as f64 * 1e-3))
            .fold(0.0, f64::max);
        assert!(at_nodes < 1e-6, "{at_nodes} m at the nodes");
        let between = (0..5000)
            .map(|k| gap(-1.0 + k as f64 * 5e-4 + 1.7e-4))
            .fold(0.0, f64::max);
        assert!(between < 0.5 * 0.5e-3, "{between} m between them");
        assert!(
            (part.critical_speed() - flat.critical_speed()).abs() < 1e-2 * flat.critical_speed(),
            "{} vs {}",
            part.critical_speed(),
            flat.critical_speed()
        );
    }

    /// On a rough road the bump's part is zero, exactly, wherever the cam cannot reach the bump,
    /// and it is not the flat road's where it can (the cam envelops road and bump together).
    #[test]
    fn on_a_rough_road_the_bump_part_is_zero_beyond_the_cams_reach() {
        let road = RoughRoad::class("C")
            .unwrap()
            .realise(3, 1, -10.0, 20.0, DEFAULT_DX);
        let c = cam();
        let part = bump_part(&road, &type_b(), c, Contact::Envelope { cam: c });
        let reach = c.a_e + 0.5 * c.l_s + 2e-3;
        for k in 0..2000 {
            let s = -3.0 + k as f64 * 3e-3;
            if s < -reach || s > 0.38 + reach {
                assert_eq!(part.eval(s).0, 0.0, "at {s} m");
            }
        }
        let flat = RoadPath::new(type_b().profile, Contact::Envelope { cam: c }).unwrap();
        let moved = (0..400).any(|k| {
            let s = k as f64 * 1e-3;
            (part.eval(s).0 - flat.eval(s).0).abs() > 1e-5
        });
        assert!(
            moved,
            "a class C road under the bump changes what the cam sees"
        );
    }
}
