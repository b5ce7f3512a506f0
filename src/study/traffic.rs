//! A study's traffic: the share of the crossings each vehicle file and each load state stands
//! for (`traffic_shares = [...]` beside `vehicles`, `share` in each `[[load]]`), checked and
//! normalised into one share per (vehicle variant, load state).
//!
//! A vehicle file's share is split evenly over its override variants (overrides are design
//! alternatives, not traffic), a swept load's over its values; a study that gives load shares
//! and no vehicle shares counts every vehicle file alike, and the other way round.
//!
//! References: docs/physics.md section 13 (the traffic a scale weighs).

use super::check::Range;
use super::raw::RawStudy;
use super::source::{InputError, Source};
use super::{Study, Traffic};
use crate::keypath::KeyPath;
use crate::model::Vehicle;

/// The traffic of `study`, `None` when its file gives no shares.
pub fn resolve(
    src: &Source,
    raw: &RawStudy,
    files: &[Vehicle],
    study: &Study,
) -> Result<Option<Traffic>, InputError> {
    let any_load = study.loads.iter().any(|l| l.share.is_some());
    if raw.traffic_shares.is_none() && !any_load {
        return Ok(None);
    }
    let key = KeyPath::root().key("traffic_shares");
    let file_share = match &raw.traffic_shares {
        None => vec![1.0; files.len()],
        Some(s) if s.len() != files.len() => {
            return Err(src.error(
                key,
                format!(
                    "{} shares for {} vehicle files: give one share per file of `vehicles`, \
                     in its order",
                    s.len(),
                    files.len()
                ),
            ));
        }
        Some(s) => s
            .iter()
            .enumerate()
            .map(|(i, &x)| Range::at_least(0.0).check(src, key.index(i), x))
            .collect::<Result<Vec<_>, _>>()?,
    };
    if let Some(i) = study
        .loads
        .iter()
        .position(|l| l.share.is_none())
        .filter(|_| any_load)
    {
        return Err(src.error(
            KeyPath::root().key("load"),
            format!(
                "load `{}` has no `share`: give every `[[load]]` a share, or none",
                study.loads[i].name
            ),
        ));
    }
    let load_share: Vec<f64> = study.loads.iter().map(|l| l.share.unwrap_or(1.0)).collect();
    let variants_per_file = study.vehicles.len() / files.len().max(1);
    let file_of: Vec<usize> = (0..study.vehicles.len())
        .map(|v| v / variants_per_file.max(1))
        .collect();
    let total = total_share(src, key, &file_share, &load_share)?;
    let share = file_of
        .iter()
        .map(|&f| {
            load_share
                .iter()
                .map(|l| file_share[f] * l / (total * variants_per_file as f64))
                .collect()
        })
        .collect();
    Ok(Some(Traffic {
        share,
        file_of,
        files: files.iter().map(|v| v.name.clone()).collect(),
    }))
}

/// The product of the vehicle files' and the load states' share sums, each sum refused at its
/// key (`key` for the files, the first load's share for the loads) unless positive.
fn total_share(
    src: &Source,
    key: KeyPath,
    file_share: &[f64],
    load_share: &[f64],
) -> Result<f64, InputError> {
    let (files_total, loads_total) = (file_share.iter().sum::<f64>(), load_share.iter().sum());
    for (sum, key, what) in [
        (files_total, key, "vehicle files"),
        (
            loads_total,
            KeyPath::root().key("load").index(0).key("share"),
            "load states",
        ),
    ] {
        if !(sum.is_finite() && sum > 0.0) {
            return Err(src.error(
                key,
                format!("the {what}' shares add up to {sum}: give at least one a positive share"),
            ));
        }
    }
    Ok(files_total * loads_total)
}
