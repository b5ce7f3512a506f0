//! What a traffic mix needs, written: `traffic.csv` (one row per vehicle and per mix at every
//! model, bump and speed), the report's section (a table per model and bump, which vehicle sets
//! the design distance, and how `v·t_s` relates to the weighing distance for a long vehicle)
//! and the console's lines.
//!
//! References: `optimize::traffic` for the figures; docs/physics.md sections 9 and 13.

use std::fmt::Write;

use crate::optimize::traffic::TrafficNeed;
use crate::study::Study;

/// `x` with 2 decimals, or `—` where there is none.
fn m(x: Option<f64>) -> String {
    x.map_or("—".into(), |x| format!("{x:.2}"))
}

/// A share to 12 significant digits (the sum of a few shares carries round-off beyond).
fn share(x: f64) -> String {
    let r: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    r.to_string()
}

/// The name of traffic file `f`.
fn name(study: &Study, f: usize) -> &str {
    study.traffic.as_ref().map_or("", |t| t.files[f].as_str())
}

/// `traffic.csv`: `model, bump, speed_kmh, vehicle, share, distance_m, d_class_m,
/// served_at_own_d_class, flagged`, then a row `vehicle = mix` per (model, bump, speed) with the
/// traffic's design figures and the vehicle that sets each (`sets_distance`, `sets_d_class`).
pub fn traffic_csv(study: &Study, needs: &[TrafficNeed]) -> String {
    let mut s = String::from(
        "model,bump,speed_kmh,vehicle,share,distance_m,d_class_m,served_at_own_d_class,flagged,\
         sets_distance,sets_d_class\n",
    );
    let f = |x: Option<f64>| x.map_or(String::new(), |x| x.to_string());
    for n in needs {
        let (model, bump) = (&study.models[n.model].name, study.bumps[n.bump].label());
        for (v, served) in n.vehicles.iter().zip(&n.served_at_own_d_class) {
            let _ = writeln!(
                s,
                "{model},{bump},{},{},{},{},{},{},{},,",
                n.speed_kmh,
                name(study, v.file),
                share(v.share),
                f(v.distance_m),
                f(v.d_class_m),
                share(*served),
                v.flagged
            );
        }
        let setter = |x: Option<(f64, usize)>| x.map_or(String::new(), |x| name(study, x.1).into());
        let _ = writeln!(
            s,
            "{model},{bump},{},mix,1,{},{},{},{},{},{}",
            n.speed_kmh,
            f(n.distance.map(|d| d.0)),
            f(n.d_class.map(|d| d.0)),
            if n.d_class.is_some() { "1" } else { "" },
            n.vehicles.iter().map(|v| v.flagged).sum::<usize>(),
            setter(n.distance),
            setter(n.d_class)
        );
    }
    s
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
    s.push_str(LENGTH_NOTE);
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
            "| {} | {}{flagged} | {:.0} % | {} | {} | {:.0} % |",
            n.speed_kmh,
            name(study, v.file),
            100.0 * v.share,
            m(v.distance_m),
            m(v.d_class_m),
            100.0 * served
        );
    }
    let setter = |x: Option<(f64, usize)>| {
        x.map_or("none: some vehicle has no figure".into(), |x| {
            format!("{:.2} m, set by {}", x.0, name(study, x.1))
        })
    };
    let _ = writeln!(
        s,
        "| {} | **the traffic** | 100 % | {} | **{}** | |",
        n.speed_kmh,
        setter(n.distance),
        setter(n.d_class)
    );
}

/// How the two distances relate for a long vehicle, said once in the section.
const LENGTH_NOTE: &str = "`v·t_s` is measured from the instant the front tyre meets the bump, \
so it includes the time the vehicle takes to drive its own length over it: a 13.2 m \
tractor-semitrailer's last axle meets the bump 13.2 m after its first, and its `v·t_s` can never \
be shorter than that, while a scale placed closer weighs its front axles long before its rear \
axles have crossed the bump. `d_class` is the distance from the bump's leading edge to the \
scale's near edge at which every axle, axle group, vehicle unit and the whole vehicle is \
weighed within the class, each axle as it crosses the platform (docs/physics.md sections 9 and \
13): it is the distance to build to. `v·t_s` answers the paper's question for the body alone.\n";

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
        let answer = match n.d_class {
            Some((d, f)) => format!("d_class {d:.2} m, set by {}", name(study, f)),
            None => "no d_class: some vehicle is not weighed within the class".into(),
        };
        out.push(format!(
            "traffic: {models}bump `{}` at {} km/h: {answer}",
            study.bumps[n.bump].name, n.speed_kmh
        ));
    }
    out
}
