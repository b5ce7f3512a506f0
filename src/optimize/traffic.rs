//! The distance a traffic needs: for each model, bump and speed of a study with a traffic mix
//! (`traffic_shares`, `[[load]] share`), each vehicle's worst distance over its load states and
//! variants, and for the mix the distance that serves every crossing, the vehicle that sets
//! it, and the share of the traffic the distance of each vehicle alone would serve.
//!
//! Two distances, as everywhere (docs/physics.md sections 6, 9 and 13): `d = v·t_s`, the decay
//! criterion, is measured from the front tyre's first contact and so includes the time the
//! vehicle takes to drive its own length over the bump (a 13 m semitrailer's last axle meets
//! the bump 13 m after its first); `d_class` is the bump-to-scale distance from which the whole
//! vehicle (and, where the scale sets their limits, every axle and axle group, each vehicle unit
//! among them) is weighed within the class, each axle as it crosses the platform. The second is
//! the design answer.
//!
//! A crossing whose figure is missing (it never settles, the class is not reached within the
//! search, or the case is flagged) makes its vehicle's figure missing: no distance serves it.

use crate::study::{Case, Study, Traffic};

/// One vehicle file's figures at one (model, bump, speed).
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleNeed {
    /// Index into [`Traffic::files`].
    pub file: usize,
    /// Its share of the traffic.
    pub share: f64,
    /// Worst `v·t_s` over its load states and variants with a share, m; `None`: some crossing
    /// gives none.
    pub distance_m: Option<f64>,
    /// Worst `d_class`, m; `None`: some crossing is not weighed within the class in the search.
    pub d_class_m: Option<f64>,
    /// Its crossings that are flagged (outcome not `ok`).
    pub flagged: usize,
}

/// The mix's answer at one (model, bump, speed).
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficNeed {
    pub model: usize,
    pub bump: usize,
    pub speed_kmh: f64,
    /// One per vehicle file with a share, in file order.
    pub vehicles: Vec<VehicleNeed>,
    /// The largest `v·t_s` and `d_class` of the traffic, with the file that sets each; `None`
    /// where some vehicle has no figure.
    pub distance: Option<(f64, usize)>,
    pub d_class: Option<(f64, usize)>,
    /// For each vehicle (in `vehicles` order): the share of the traffic weighed within the
    /// class at that vehicle's own `d_class` (0 where it has none).
    pub served_at_own_d_class: Vec<f64>,
}

/// What the traffic's answer reads of one case: the case, whether it is flagged, and, for a
/// valid case, its `v·t_s` and `d_class`, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    pub case: Case,
    pub flagged: bool,
    pub distance: Option<f64>,
    pub d_class: Option<f64>,
}

/// The traffic's needs of every (model, bump, speed) of `study` from its crossings (every case
/// of a whole run), `None` without a traffic mix.
pub fn traffic_needs(study: &Study, crossings: &[Crossing]) -> Option<Vec<TrafficNeed>> {
    let traffic = study.traffic.as_ref()?;
    let mut out = Vec::new();
    for model in 0..study.models.len() {
        for bump in 0..study.bumps.len() {
            for &speed_kmh in &study.speeds_kmh {
                let at: Vec<&Crossing> = crossings
                    .iter()
                    .filter(|r| {
                        let c = &r.case;
                        c.model == model && c.bump == bump && c.speed_kmh == speed_kmh
                    })
                    .collect();
                out.push(need(traffic, model, bump, speed_kmh, &at));
            }
        }
    }
    Some(out)
}

/// The worst of `x` over `values`, `None` if any is `None`.
fn worst(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    values
        .map(|v| v.filter(|x| x.is_finite()))
        .try_fold(f64::NEG_INFINITY, |w, v| v.map(|x| w.max(x)))
        .filter(|w| w.is_finite())
}

fn need(
    traffic: &Traffic,
    model: usize,
    bump: usize,
    speed_kmh: f64,
    at: &[&Crossing],
) -> TrafficNeed {
    let share_of = |r: &Crossing| traffic.share[r.case.vehicle][r.case.load];
    let vehicles: Vec<VehicleNeed> = (0..traffic.files.len())
        .filter_map(|file| {
            let mine: Vec<&&Crossing> = at
                .iter()
                .filter(|r| traffic.file_of[r.case.vehicle] == file && share_of(r) > 0.0)
                .collect();
            let share: f64 = mine.iter().map(|r| share_of(r)).sum();
            (share > 0.0).then(|| VehicleNeed {
                file,
                share,
                distance_m: worst(mine.iter().map(|r| r.distance)),
                d_class_m: worst(mine.iter().map(|r| r.d_class)),
                flagged: mine.iter().filter(|r| r.flagged).count(),
            })
        })
        .collect();
    let setter = |f: fn(&VehicleNeed) -> Option<f64>| {
        vehicles
            .iter()
            .try_fold(None, |best: Option<(f64, usize)>, v| {
                let x = f(v)?;
                Some(match best {
                    Some((b, _)) if b >= x => best,
                    _ => Some((x, v.file)),
                })
            })?
    };
    let served_at_own_d_class = vehicles
        .iter()
        .map(|v| {
            let Some(d) = v.d_class_m else { return 0.0 };
            at.iter()
                .filter(|r| share_of(r) > 0.0 && r.d_class.is_some_and(|x| x <= d))
                .map(|r| share_of(r))
                .sum()
        })
        .collect();
    TrafficNeed {
        model,
        bump,
        speed_kmh,
        distance: setter(|v| v.distance_m),
        d_class: setter(|v| v.d_class_m),
        vehicles,
        served_at_own_d_class,
    }
}
