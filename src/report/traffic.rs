//! What a traffic mix needs, written: `traffic.csv` (one row per vehicle and per mix at every
//! model, bump and speed), the report's section (a table per model and bump, which vehicle sets
//! the design distance, and how `v·t_s` relates to the weighing distance for a long vehicle)
//! and the console's lines.
//!
//! References: `optimize::traffic` for the figures; docs/physics.md sections 9 and 13.

use std::fmt::Write;

use polars::prelude::{Column, DataFrame};

use super::{ReportError, table_error};
use crate::optimize::traffic::TrafficNeed;
use crate::study::Study;

/// `x` with 2 decimals, or `—` where there is none.
fn m(x: Option<f64>) -> String {
    x.map_or("—".into(), |x| format!("{x:.2}"))
}

/// A share to 12 significant digits (the sum of a few shares carries round-off beyond).
fn share(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// The name of traffic file `f`.
fn name(study: &Study, f: usize) -> &str {
    study.traffic.as_ref().map_or("", |t| t.files[f].as_str())
}

/// `traffic.csv` and the Python package's `traffic` frame: `model, bump, speed_kmh, vehicle,
/// share, distance_m, d_class_m, served_at_own_d_class, flagged`, then a row `vehicle = mix` per
/// (model, bump, speed) with the traffic's design figures and the vehicle that sets each
/// (`sets_distance`, `sets_d_class`). A figure that does not exist is null (empty in the CSV).
pub fn traffic_table(study: &Study, needs: &[TrafficNeed]) -> Result<DataFrame, ReportError> {
    let mut t = Columns::default();
    for n in needs {
        let (model, bump) = (&study.models[n.model].name, study.bumps[n.bump].label());
        for (v, served) in n.vehicles.iter().zip(&n.served_at_own_d_class) {
            t.push(&Row {
                model,
                bump: &bump,
                speed_kmh: n.speed_kmh,
                vehicle: name(study, v.file),
                share: share(v.share),
                distance_m: v.distance_m,
                d_class_m: v.d_class_m,
                served: v.d_class_m.map(|_| share(*served)),
                flagged: v.flagged,
                sets: (None, None),
            });
        }
        let setter = |x: Option<(f64, usize)>| x.map(|x| name(study, x.1));
        t.push(&Row {
            model,
            bump: &bump,
            speed_kmh: n.speed_kmh,
            vehicle: "mix",
            share: 1.0,
            distance_m: n.distance.map(|d| d.0),
            d_class_m: n.d_class.map(|d| d.0),
            served: n.d_class.map(|_| 1.0),
            flagged: n.vehicles.iter().map(|v| v.flagged).sum(),
            sets: (setter(n.distance), setter(n.d_class)),
        });
    }
    t.frame()
}

/// One row of [`traffic_table`].
struct Row<'a> {
    model: &'a str,
    bump: &'a str,
    speed_kmh: f64,
    vehicle: &'a str,
    share: f64,
    distance_m: Option<f64>,
    d_class_m: Option<f64>,
    served: Option<f64>,
    flagged: usize,
    sets: (Option<&'a str>, Option<&'a str>),
}

/// The columns of [`traffic_table`], filled row by row.
#[derive(Default)]
struct Columns {
    text: [Vec<String>; 3],
    speed: Vec<f64>,
    share: Vec<f64>,
    figures: [Vec<Option<f64>>; 3],
    flagged: Vec<u32>,
    sets: [Vec<Option<String>>; 2],
}

impl Columns {
    fn push(&mut self, r: &Row<'_>) {
        for (col, v) in self.text.iter_mut().zip([r.model, r.bump, r.vehicle]) {
            col.push(v.to_owned());
        }
        self.speed.push(r.speed_kmh);
        self.share.push(r.share);
        for (col, v) in self
            .figures
            .iter_mut()
            .zip([r.distance_m, r.d_class_m, r.served])
        {
            col.push(v);
        }
        self.flagged
            .push(u32::try_from(r.flagged).unwrap_or(u32::MAX));
        for (col, v) in self.sets.iter_mut().zip([r.sets.0, r.sets.1]) {
            col.push(v.map(str::to_owned));
        }
    }

    fn frame(self) -> Result<DataFrame, ReportError> {
        let [model, bump, vehicle] = self.text;
        let [distance, d_class, served] = self.figures;
        let [sets_distance, sets_d_class] = self.sets;
        DataFrame::new_infer_height(vec![
            Column::new("model".into(), model),
            Column::new("bump".into(), bump),
            Column::new("speed_kmh".into(), self.speed),
            Column::new("vehicle".into(), vehicle),
            Column::new("share".into(), self.share),
            Column::new("distance_m".into(), distance),
            Column::new("d_class_m".into(), d_class),
            Column::new("served_at_own_d_class".into(), served),
            Column::new("flagged".into(), self.flagged),
            Column::new("sets_distance".into(), sets_distance),
            Column::new("sets_d_class".into(), sets_d_class),
        ])
        .map_err(table_error("traffic.csv"))
    }
}

/// The report's section on the traffic.
pub fn traffic_section(study: &Study, needs: &[TrafficNeed]) -> String {
    let mut s = String::from("## What the traffic needs\n\n");
    s.push_str(
        "Each vehicle's worst distance over its load states, and the traffic's: the distance \
         that serves every crossing, the vehicle that sets it, and the share of the traffic \
         weighed within the class at the distance each vehicle alone would need. Shares are \
         the study's (`traffic_shares`, `[[load]] share`).\n\n",
    );
    s.push_str(&length_note(study));
    if study.settings.scale.is_none() {
        s.push_str(NO_SCALE_NOTE);
    }
    let mut keys: Vec<(usize, usize)> = needs.iter().map(|n| (n.model, n.bump)).collect();
    keys.dedup();
    for (model, bump) in keys {
        let _ = writeln!(
            s,
            "\n### Model `{}`, bump {}\n",
            study.models[model].name,
            study.bumps[bump].label()
        );
        s.push_str(
            "| speed km/h | vehicle | share | v·t_s m | d_class m | traffic served at its d_class |\n\
             |---|---|---|---|---|---|\n",
        );
        for n in needs.iter().filter(|n| (n.model, n.bump) == (model, bump)) {
            write_speed_rows(&mut s, study, n);
        }
    }
    s.push('\n');
    s
}

fn write_speed_rows(s: &mut String, study: &Study, n: &TrafficNeed) {
    for (v, served) in n.vehicles.iter().zip(&n.served_at_own_d_class) {
        let flagged = if v.flagged > 0 {
            format!(" ({} flagged)", v.flagged)
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "| {} | {}{flagged} | {:.0} % | {} | {} | {} |",
            n.speed_kmh,
            name(study, v.file),
            100.0 * v.share,
            m(v.distance_m),
            m(v.d_class_m),
            v.d_class_m
                .map_or("—".into(), |_| format!("{:.0} %", 100.0 * served))
        );
    }
    let setter = |x: Option<(f64, usize)>| {
        x.map_or("none: some vehicle has no figure".into(), |x| {
            format!("{:.2} m, set by {}", x.0, name(study, x.1))
        })
    };
    let d_class = if study.settings.scale.is_some() {
        setter(n.d_class)
    } else {
        "— (no scale)".into()
    };
    let _ = writeln!(
        s,
        "| {} | **the traffic** | 100 % | {} | **{d_class}** | |",
        n.speed_kmh,
        setter(n.distance),
    );
}

/// How the two distances relate for a long vehicle, said once in the section, with the
/// study's longest vehicle (front to last axle) as the example.
fn length_note(study: &Study) -> String {
    let longest = study
        .vehicles
        .iter()
        .max_by(|a, b| a.wheelbase().total_cmp(&b.wheelbase()));
    let example = longest.map_or(String::new(), |v| {
        format!(
            ": the last axle of `{}`, the longest vehicle here, is {wb:.2} m behind its first \
             and meets the bump {wb:.2} m after it, so that vehicle's `v·t_s` is at least \
             {wb:.2} m whenever that axle's crossing stirs the criterion's signal out of its \
             band (shorter only if the signal has settled before and stays settled)",
            v.name,
            wb = v.wheelbase()
        )
    });
    format!(
        "`v·t_s` is measured from the instant the front tyre meets the bump, so it includes the \
         time the vehicle takes to drive its own length over it{example}; a scale placed closer \
         weighs a long vehicle's front axles long before its rear axles have crossed the bump. \
         `d_class` is the distance from the bump's leading edge to the scale's near edge from \
         which the whole vehicle is weighed within the class (and, where the study's `[scale]` \
         sets their limits, every axle and every axle group, each vehicle unit among them), \
         each axle as it crosses the platform (docs/physics.md sections 9 and 13): it is the \
         distance to build to. `v·t_s` answers the paper's question for the body alone.\n"
    )
}

/// Said in the section of a study without a scale, whose `d_class` columns are empty.
const NO_SCALE_NOTE: &str = "\nThis study has no `[scale]`, so no crossing is weighed and \
there is no `d_class`: give a `[scale]` (studies/README.md) for the distance to build to.\n";

/// One line per model and bump for the console: the traffic's `d_class` at the fastest speed
/// and which vehicle sets it.
pub fn traffic_lines(study: &Study, needs: &[TrafficNeed]) -> Vec<String> {
    let mut out = Vec::new();
    let fastest = study
        .speeds_kmh
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    for n in needs.iter().filter(|n| n.speed_kmh == fastest) {
        let models = if study.compares_models() {
            format!("model `{}`, ", study.models[n.model].name)
        } else {
            String::new()
        };
        let answer = match (n.d_class, n.distance) {
            (Some((d, f)), _) => format!("d_class {d:.2} m, set by {}", name(study, f)),
            (None, _) if study.settings.scale.is_some() => {
                "no d_class: some vehicle is not weighed within the class".into()
            }
            (None, Some((d, f))) => format!(
                "v·t_s {d:.2} m, set by {}; no [scale], so no d_class",
                name(study, f)
            ),
            (None, None) => "no distance: some vehicle has none; no [scale], so no d_class".into(),
        };
        out.push(format!(
            "traffic: {models}bump `{}` at {} km/h: {answer}",
            study.bumps[n.bump].name, n.speed_kmh
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The note on long vehicles takes its example from the study's own vehicles: the fleet's
    /// longest is the five-axle preset, its last axle 13.22 m behind its first (docs/physics.md
    /// section 13); a study of rigid trucks alone names its longest rigid truck, and no
    /// tractor-semitrailer.
    #[test]
    fn the_length_note_names_the_studys_longest_vehicle() {
        let load = |f: &str| crate::study::load_study(std::path::Path::new(f)).unwrap();
        let fleet = length_note(&load("studies/fleet.toml"));
        assert!(
            fleet.contains("`tractor_semitrailer`, the longest vehicle here, is 13.22 m"),
            "{fleet}"
        );
        let study = load("studies/sweep.toml");
        let v = &study.vehicles[0];
        let rigid = length_note(&study);
        assert!(
            rigid.contains(&format!("`{}`", v.name))
                && rigid.contains(&format!("{:.2} m", v.wheelbase()))
                && !rigid.contains("semitrailer"),
            "{rigid}"
        );
    }
}
