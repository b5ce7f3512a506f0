//! `report.md`: a Markdown report of a run, readable on any repository page: what was run and
//! how to reproduce it, the vehicles (static axle loads, modes), the summary table, the charts,
//! and the warnings (jumps, lift-offs, signals that never settle, invalid cases).

use std::fmt::Write;

use super::figures::Figure;
use super::modes::{AxleLoads, Damping, mode_rows, parts, tyre_groups};
use crate::digest::{Digest, Listing};
use crate::model::statics::cheating_sweep;
use crate::model::{Signal, Vehicle};
use crate::run::{CaseOutcome, CaseRow};
use crate::sim::{DecayCriterion, Plant, TyreLaw};
use crate::study::Study;
use crate::study::drawn::Target;

/// Most rows the summary table lists; a larger run lists its largest distances.
pub const MAX_TABLE_ROWS: usize = 60;
/// Most vehicle and load combinations described.
pub const MAX_VEHICLE_TABLES: usize = 12;
pub use crate::digest::MAX_LISTED;

/// The report's text. `command` is how the run was started; `sections` (optimisation,
/// sensitivity) go after the charts.
pub fn report(
    study: &Study,
    d: &Digest,
    figures: &[Figure],
    command: &str,
    sections: &[String],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}: speedbump report\n", study.name);
    if !study.description.is_empty() {
        let _ = writeln!(s, "{}\n", study.description);
    }
    what_was_run(&mut s, study, d.len(), command);
    vehicles(&mut s, study);
    summary_table(&mut s, study, d);
    if study.traffic.is_none() {
        two_distances(&mut s, study);
    }
    let _ = writeln!(s, "## Charts\n");
    for f in figures {
        let _ = writeln!(
            s,
            "**{}**\n\n![{}]({})\n",
            f.caption,
            f.caption,
            f.file.display()
        );
    }
    if let Some(scale) = &study.settings.scale {
        weighing(&mut s, study, scale, d);
    }
    if study.comfort {
        comfort(&mut s, study, d);
    }
    for section in sections {
        s.push_str(section);
    }
    warnings(&mut s, d);
    s
}

/// For a study of an articulated vehicle (a traffic's section says it for the traffic): how
/// `v·t_s`, which includes driving the vehicle's own length over the bump, relates to
/// `d_class`, the distance to build to (docs/physics.md section 13).
fn two_distances(s: &mut String, study: &Study) {
    let Some(longest) = study
        .vehicles
        .iter()
        .filter(|v| v.is_articulated())
        .max_by(|a, b| a.wheelbase().total_cmp(&b.wheelbase()))
    else {
        return;
    };
    let weighed = if study.settings.scale.is_some() {
        "`d_class` (the weighing section below) is measured from the bump's leading edge to the \
         scale's near edge, each axle weighed as it crosses the platform: it is the distance to \
         build to."
    } else {
        "A `[scale]` gives `d_class`, measured from the bump's leading edge to the scale's near \
         edge with each axle weighed as it crosses the platform: the distance to build to."
    };
    let _ = writeln!(
        s,
        "**Two distances.** `v·t_s` is measured from the instant the front tyre meets the bump, \
         so it includes the time the vehicle takes to drive its own length over it: the last \
         axle of `{}` meets the bump {:.1} m after its first, and its `v·t_s` is at least that \
         whenever that axle's crossing stirs the criterion's signal out of its band (it is \
         shorter only if the signal has settled before and stays settled). {weighed} (docs/physics.md section 13)\n",
        longest.name,
        longest.wheelbase()
    );
}

/// `n` things, in words: "1 case", "2 cases".
pub(crate) fn count(n: usize, one: &str) -> String {
    match n {
        1 => format!("1 {one}"),
        n => format!("{n} {one}s"),
    }
}

/// How the cases are made: the product of the listed dimensions, in expansion order, and in a
/// drawn study its runs, a drawn vehicle or speed taking its listed dimension's place.
pub(crate) fn case_count(study: &Study, cases: usize) -> String {
    let mut dims = Vec::new();
    let draws = |t: &Target| study.draws(t);
    if !draws(&Target::Vehicle) {
        dims.push(count(study.vehicles.len(), "vehicle variant"));
    }
    dims.push(count(study.loads.len(), "load state"));
    dims.push(count(study.models.len(), "model"));
    dims.push(count(study.bumps.len(), "bump"));
    if !draws(&Target::Speed) {
        dims.push(count(study.speeds_kmh.len(), "speed"));
    }
    let fastest = match &study.drawn {
        Some(d) => {
            dims.push(count(d.n_runs(), "drawn run"));
            "the drawn run fastest"
        }
        None => "speed fastest",
    };
    format!(
        "{} = {}, in that order ({fastest})",
        count(cases, "case"),
        dims.join(" × ")
    )
}

fn what_was_run(s: &mut String, study: &Study, n_cases: usize, command: &str) {
    let st = &study.settings;
    let _ = writeln!(s, "## What was run\n");
    let _ = writeln!(s, "- Study file: `{}`", study.file.display());
    let _ = writeln!(s, "- Reproduce: `{command}`");
    let _ = writeln!(
        s,
        "- {}; `case` numbers rows from 0",
        case_count(study, n_cases)
    );
    models(s, study);
    let drawn_speed = (study.drawn.as_ref()).is_some_and(|d| d.draws(&Target::Speed));
    if drawn_speed {
        let _ = writeln!(s, "- Speeds: drawn (see \"Drawn cases\" below)");
    } else {
        let _ = writeln!(
            s,
            "- Speeds: {} km/h",
            study
                .speeds_kmh
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let decay_words = match st.decay {
        DecayCriterion::Crossing => {
            "the last instant the signal is outside the band (the paper's definition, a \
             staircase in every parameter; the envelope distance is reported beside it)"
        }
        DecayCriterion::Envelope => {
            "the instant the bound on the free response falls into the band (the signal is \
             proven inside the band after it, and the time is continuous in every parameter \
             while the signal is outside the band when the last tyre leaves the bump; the \
             paper's last crossing is reported beside it)"
        }
    };
    let _ = writeln!(
        s,
        "- Criterion: decay of the {} acceleration to ε = {} of its peak, by the {} criterion: \
         {decay_words} (docs/physics.md sections 6 and 12); dt = {} s; the run stops {}× past \
         where the free-response bound proves the band can no longer be left, at most {} s after \
         the last tyre leaves the bump",
        st.criterion.name(),
        st.epsilon,
        st.decay.name(),
        st.dt,
        st.horizon_safety,
        st.max_horizon
    );
    if !study.params.is_empty() {
        let _ = writeln!(s, "- Vehicle overrides: {}", study.params.join(", "));
    }
    let _ = writeln!(
        s,
        "- Files: `summary.csv` and `summary.parquet` (one row per case), `study.toml` (the \
         resolved study){}\n",
        if study.series_cases.is_empty() {
            ""
        } else {
            ", `series.parquet` (time series of the selected cases)"
        }
    );
}

/// The models of the study: how each meets the road (docs/physics.md section 10).
fn models(s: &mut String, study: &Study) {
    for m in &study.models {
        let contact = m
            .contact
            .map_or("each bump's own".to_string(), |c| c.name().to_string());
        let damping = m.tyre_damping.map_or_else(
            || "the vehicle file's tyre damping".to_string(),
            |ct| format!("tyre damping {} N·s/m on every axle", ct),
        );
        let _ = writeln!(
            s,
            "- Model `{}`: {contact} contact, {} tyres ({}), {damping}",
            m.name,
            m.tyre.name(),
            match m.tyre {
                TyreLaw::Linear => "they may pull: a negative tyre force is flagged `lift_off`",
                TyreLaw::Unilateral => "they push and never pull: a wheel may leave the road",
            }
        );
    }
}

/// Each vehicle variant with the tyres of each model (models whose tyres are alike share one),
/// named by its models when the study compares models.
fn tyred_vehicles(study: &Study, vi: usize) -> Vec<(String, Vehicle)> {
    let groups = tyre_groups(study, vi);
    let named = groups.len() > 1;
    groups
        .into_iter()
        .map(|g| {
            let label = if named {
                let quoted: Vec<String> = g.models.iter().map(|n| format!("`{n}`")).collect();
                format!(" · tyres of model {}", quoted.join(", "))
            } else {
                String::new()
            };
            (label, g.vehicle)
        })
        .collect()
}

fn vehicles(s: &mut String, study: &Study) {
    let _ = writeln!(s, "## Vehicles\n");
    let total = study.vehicles.len() * study.loads.len();
    let mut shown = 0;
    for vi in 0..study.vehicles.len() {
        for l in &study.loads {
            if shown == MAX_VEHICLE_TABLES {
                let _ = writeln!(
                    s,
                    "({} more vehicle and load combinations; `speedbump modes` prints any of them.)\n",
                    total - shown
                );
                return;
            }
            shown += 1;
            for (label, v) in tyred_vehicles(study, vi) {
                let loaded = v.with_payload(l.payload.kg(&v));
                vehicle_tables(s, study, vi, &l.name, &label, &loaded);
            }
        }
    }
}

/// The static loads and the modes of one loaded vehicle.
fn vehicle_tables(
    s: &mut String,
    study: &Study,
    vi: usize,
    load: &str,
    label: &str,
    loaded: &Vehicle,
) {
    if study.draws_payload() && load == "drawn" {
        // The load state each case replaces with its drawn payload.
        let _ = write!(
            s,
            "### {} · payload drawn, shown empty ({:.0} kg){label}",
            loaded.name, loaded.payload
        );
    } else {
        let _ = write!(
            s,
            "### {} · {} ({:.0} kg payload){label}",
            loaded.name, load, loaded.payload
        );
    }
    if !study.params.is_empty() {
        let set = study.overrides_of(vi);
        let _ = write!(s, " · {}", set.join(", "));
    }
    let _ = writeln!(s, "\n");
    let loads = AxleLoads::of(loaded);
    let _ = writeln!(s, "| axle | x (m) | static load (kg) | static load (kN) |");
    let _ = writeln!(s, "|---|---:|---:|---:|");
    for a in &loads.axles {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.1} | {:.2} |",
            a.name,
            a.x_m,
            a.kg(),
            a.kn()
        );
    }
    let _ = writeln!(
        s,
        "| total | | {:.1} | {:.2} |\n",
        loads.total_kg(),
        loads.total_kn()
    );
    modes_table(s, study, loaded);
}

/// The modes of one loaded vehicle: frequency, damping ratio, the dominant coordinate and the
/// part that holds most of the kinetic energy.
fn modes_table(s: &mut String, study: &Study, loaded: &Vehicle) {
    if let Ok(plant) = Plant::new(loaded.clone(), study.settings.dt) {
        let _ = writeln!(
            s,
            "| mode | f_n (Hz) | ζ | dominant | kinetic energy mostly in |"
        );
        let _ = writeln!(s, "|---:|---:|---:|---|---|");
        let parts = parts(loaded);
        let mut dofs = if loaded.is_articulated() {
            let mut d = vec![format!("bounce of `{}`", loaded.root().name)];
            d.extend(
                loaded
                    .bodies
                    .iter()
                    .map(|b| format!("pitch of `{}`", b.name)),
            );
            d
        } else {
            vec!["bounce z_b".to_string(), "pitch θ".to_string()]
        };
        dofs.extend(loaded.axles.iter().map(|a| format!("axle `{}`", a.name)));
        for (k, m) in mode_rows(loaded, &plant.modes).iter().enumerate() {
            let note = if m.damping == Damping::Undamped {
                " (undamped)"
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "| {} | {:.3} | {:.4}{note} | {} | {} |",
                k + 1,
                m.frequency_hz,
                m.damping_ratio,
                dofs[m.dominant],
                m.energy_text(&parts)
            );
        }
        let _ = writeln!(s);
    }
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".into(), |x| format!("{x:.digits$}"))
}

fn summary_table(s: &mut String, study: &Study, d: &Digest) {
    let _ = writeln!(s, "## Summary\n");
    let listed = listed_rows(s, d);
    summary_header(s, study);
    for r in listed {
        summary_row(s, study, r);
    }
    let _ = writeln!(s);
}

/// The rows the summary lists: every row, or past [`MAX_TABLE_ROWS`] the 20 valid cases that
/// need the longest distance, with a line saying so.
fn listed_rows<'a>(s: &mut String, d: &'a Digest) -> Vec<&'a CaseRow> {
    if d.len() <= MAX_TABLE_ROWS {
        return d.first(MAX_TABLE_ROWS).iter().collect();
    }
    let _ = writeln!(
        s,
        "{} cases; the 20 valid cases needing the longest distance are listed. Every case is \
         in `summary.csv`.\n",
        d.len()
    );
    d.longest().collect()
}

/// The summary's header and alignment lines.
fn summary_header(s: &mut String, study: &Study) {
    let models = study.compares_models();
    let (chosen, other) = (study.settings.decay, study.settings.decay.other());
    let comfort = study.comfort;
    let _ = writeln!(
        s,
        "| case | vehicle | load |{} bump | speed (km/h) | v_c (km/h) | peak body (m/s²) | peak \
         pitch (rad/s²) | decay body (s) | distance, {} (m) | distance, {} (m) | longest \
         airborne (s) |{} outcome |",
        if models { " model |" } else { "" },
        chosen.name(),
        other.name(),
        if comfort {
            " VDV seat (m/s^1.75) |"
        } else {
            ""
        }
    );
    let _ = writeln!(
        s,
        "|---:|---|---|{}---|---:|---:|---:|---:|---:|---:|---:|---:|{}---|",
        if models { "---|" } else { "" },
        if comfort { "---:|" } else { "" }
    );
}

/// One case's line of the summary.
fn summary_row(s: &mut String, study: &Study, r: &CaseRow) {
    let other = study.settings.decay.other();
    let b = &study.bumps[r.case.bump];
    let res = r.result.as_ref();
    let peak = |sig| res.and_then(|c| c.signal(sig)).map(|x| x.peak);
    let decay = res
        .and_then(|c| c.signal(Signal::BodyAcc))
        .and_then(|x| x.decay.clone().ok());
    let model = if study.compares_models() {
        format!(" {} |", study.models[r.case.model].name)
    } else {
        String::new()
    };
    let by_other = res.and_then(|c| c.distance_by(other, study.settings.criterion).ok());
    let airborne = res.map(|c| c.airborne.iter().copied().fold(0.0, f64::max));
    let vdv = if study.comfort {
        let v = res.and_then(|c| c.comfort.as_ref()).map(|c| c.vdv);
        format!(" {} |", fmt_opt(v, 3))
    } else {
        String::new()
    };
    let _ = writeln!(
        s,
        "| {} | {} | {} |{model} {} | {} | {} | {} | {} | {} | {} | {} | {} |{vdv} {} |",
        r.case.index,
        study.vehicles[r.case.vehicle].name,
        study.loads[r.case.load].name,
        b.label(),
        kmh(r.case.speed_kmh),
        fmt_opt(res.map(|c| c.critical_speed * 3.6), 2),
        fmt_opt(peak(Signal::BodyAcc), 3),
        fmt_opt(peak(Signal::PitchAcc), 3),
        fmt_opt(decay, 3),
        fmt_opt(res.and_then(|c| c.required_distance.clone().ok()), 2),
        fmt_opt(by_other, 2),
        fmt_opt(airborne, 3),
        r.outcome.as_str()
    );
}

fn list_cases(s: &mut String, title: &str, cases: &Listing) {
    if cases.count == 0 {
        return;
    }
    let _ = writeln!(s, "**{title}: {} cases.**\n", cases.count);
    for (c, why) in cases.first.iter().take(MAX_LISTED) {
        let _ = writeln!(s, "- case {c}: {why}");
    }
    if cases.count > MAX_LISTED {
        let _ = writeln!(
            s,
            "- … and {} more (see the `outcome` and `reason` columns)",
            cases.count - MAX_LISTED
        );
    }
    let _ = writeln!(s);
}

fn warnings(s: &mut String, d: &Digest) {
    let _ = writeln!(s, "## Warnings\n");
    let jumps = d.warned(CaseOutcome::Jumps);
    let lifts = d.warned(CaseOutcome::LiftOff);
    let unsettled_criterion = d.warned(CaseOutcome::NotSettled);
    let invalid = d.warned(CaseOutcome::Invalid);
    list_cases(
        s,
        "Jumps: the speed is above the bump's critical speed, the linear model does not hold",
        jumps,
    );
    list_cases(
        s,
        "Lift-off: a tyre's total force went below zero, the linear model does not hold",
        lifts,
    );
    list_cases(
        s,
        "Criterion signal never settles: no distance",
        unsettled_criterion,
    );
    list_cases(s, "Invalid cases: could not be simulated", invalid);
    list_cases(
        s,
        "Wheels that leave the road (simulated under the unilateral tyre law, not a fault)",
        d.airborne(),
    );
    let signals = d.unsettled();
    if !signals.is_empty() {
        let _ = writeln!(
            s,
            "**Signals that never settle** (their decay cells are empty):\n"
        );
        for (name, n, why) in signals {
            let _ = writeln!(s, "- `{name}` in {n} cases: {why}");
        }
        let _ = writeln!(s);
    }
    if jumps.count == 0
        && lifts.count == 0
        && unsettled_criterion.count == 0
        && invalid.count == 0
        && signals.is_empty()
    {
        let _ = writeln!(s, "None: every case is valid and every signal settles.\n");
    }
}

/// Most bumps the comfort ranking lists.
pub const MAX_RANKED: usize = 30;

/// Ride comfort at the seat: each bump's worst distance and worst VDV over its cases, ranked by
/// both, so that a designer sees what a shorter approach costs in comfort.
fn comfort(s: &mut String, study: &Study, d: &Digest) {
    let _ = writeln!(s, "## Ride comfort at the driver's seat\n");
    let _ = writeln!(
        s,
        "ISO 2631-1:1997 at the seat (docs/physics.md section 11): the seat-base acceleration \
         `a_s = z̈_b + (a - x_s)·θ̈`, weighted by Wk into `a_w`, integrated from the first input \
         until the bound on `a_w` has fallen below 1e-3 of its peak. VDV `(∫ a_w⁴ dt)^(1/4)`, \
         MTVV the largest 1 s running r.m.s., each bump's worst over its cases (every speed, \
         load and model).\n"
    );
    // Per bump: worst distance, VDV, MTVV.
    let by_bump: Vec<(usize, Option<f64>, f64, f64)> = d
        .comfort()
        .iter()
        .enumerate()
        .map(|(b, w)| (b, w.distance.filter(|x| x.is_finite()), w.vdv, w.mtvv))
        .collect();
    let mut vdv_rank: Vec<usize> = (0..by_bump.len()).collect();
    vdv_rank.sort_by(|a, b| by_bump[*a].2.total_cmp(&by_bump[*b].2));
    let rank_of = |i: usize| vdv_rank.iter().position(|x| *x == i).unwrap_or(0) + 1;
    let mut order: Vec<usize> = (0..by_bump.len()).collect();
    order.sort_by(|a, b| {
        let d = |i: usize| by_bump[i].1.unwrap_or(f64::INFINITY);
        d(*a).total_cmp(&d(*b))
    });
    let _ = writeln!(
        s,
        "| rank by distance | bump | worst distance (m) | worst VDV (m/s^1.75) | worst MTVV (m/s²) | rank by VDV |"
    );
    let _ = writeln!(s, "|---:|---|---:|---:|---:|---:|");
    for (k, &i) in order.iter().enumerate().take(MAX_RANKED) {
        let (b, d, vdv, mtvv) = by_bump[i];
        let _ = writeln!(
            s,
            "| {} | {} | {} | {vdv:.3} | {mtvv:.3} | {} |",
            k + 1,
            study.bumps[b].label(),
            fmt_opt(d, 2),
            rank_of(i)
        );
    }
    if order.len() > MAX_RANKED {
        let _ = writeln!(
            s,
            "\n({} more bumps; every case's comfort columns are in `summary.csv`.)",
            order.len() - MAX_RANKED
        );
    }
    let _ = writeln!(s);
}

/// Longitudinal accelerations of the cheating table, m/s².
pub const CHEAT_AX: [f64; 7] = [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0];

fn weighing(s: &mut String, study: &Study, scale: &crate::sim::weigh::Scale, d: &Digest) {
    let _ = writeln!(s, "## Weighing at the scale\n");
    let _ = writeln!(
        s,
        "A {} m platform; each axle's weighed load is the mean of its tyre force while it is on \
         the platform, for every bump-to-scale distance d from 0 to {} m in steps of {} m. \
         `d_class` is the shortest d from which the vehicle error stays within the class's MPE \
         (OIML R134-1, vehicle mass, initial verification) to the end of the search; errors are \
         taken at the planned distance ({}).\n",
        scale.platform,
        scale.d_max,
        scale.d_step,
        scale
            .planned
            .map_or("each case's v·t_s".to_string(), |d| format!("{d} m"))
    );
    weighing_header(s, study);
    for r in d.first(MAX_TABLE_ROWS) {
        weighing_row(s, study, r);
    }
    let _ = writeln!(s);
    cheating(s, study);
}

/// A crossing speed as the tables print it: as listed (`1.8`, `7`), or a drawn speed's many
/// digits rounded to two decimals.
fn kmh(v: f64) -> String {
    if (v * 1000.0).round() / 1000.0 == v {
        format!("{v}")
    } else {
        format!("{v:.2}")
    }
}

/// The weighing table's header and alignment lines: a `d_class` column per OIML class.
fn weighing_header(s: &mut String, study: &Study) {
    use crate::sim::weigh::OIML_CLASSES;
    let models = study.compares_models();
    let vehicles = study.vehicles.len() > 1;
    let _ = write!(
        s,
        "| case |{} load |{} bump | km/h | v·t_s (m) |",
        if vehicles { " vehicle |" } else { "" },
        if models { " model |" } else { "" }
    );
    for (c, _) in OIML_CLASSES {
        let _ = write!(s, " d_class {c} (m) |");
    }
    let _ = writeln!(s, " vehicle error at planned d (%) | DLC front |");
    let _ = writeln!(
        s,
        "|---:|{}---|{}---|---:|---:|{}---:|---:|",
        if vehicles { "---|" } else { "" },
        if models { "---|" } else { "" },
        "---:|".repeat(OIML_CLASSES.len())
    );
}

/// One case's line of the weighing table; nothing for a case without a weighing.
fn weighing_row(s: &mut String, study: &Study, r: &CaseRow) {
    let Some(c) = &r.result else { return };
    let Some(w) = &c.weighing else { return };
    let model = if study.compares_models() {
        format!(" {} |", study.models[r.case.model].name)
    } else {
        String::new()
    };
    let vehicle = if study.vehicles.len() > 1 {
        format!(" {} |", study.vehicles[r.case.vehicle].name)
    } else {
        String::new()
    };
    let _ = write!(
        s,
        "| {} |{vehicle} {} |{model} {} | {} | {} |",
        r.case.index,
        study.loads[r.case.load].name,
        study.bumps[r.case.bump].name,
        kmh(r.case.speed_kmh),
        fmt_opt(c.required_distance.clone().ok(), 2)
    );
    for d in &w.d_class_all {
        let _ = write!(
            s,
            " {} |",
            d.map_or("> search".into(), |d| format!("{d:.2}"))
        );
    }
    let _ = writeln!(
        s,
        " {} | {} |",
        fmt_opt(Some(100.0 * w.error_vehicle).filter(|x| x.is_finite()), 3),
        fmt_opt(w.dlc.first().copied().filter(|x| x.is_finite()), 4)
    );
}

/// The cheating tables: for the study's first vehicle in each load state, each axle's error and
/// the vehicle's under the cheat at each acceleration of [`CHEAT_AX`].
fn cheating(s: &mut String, study: &Study) {
    let _ = writeln!(
        s,
        "**Cheating, shown.** A steady longitudinal acceleration a_x on the platform moves load \
         between the axles (docs/physics.md section 1; the paper's eqs. 1-8). Axle columns: each axle \
         weighed under a_x. Vehicle: the front axle weighed accelerating at a_x, the rest braking \
         at -a_x.{}\n",
        match study.vehicles.first() {
            Some(v) if study.vehicles.len() > 1 =>
                format!(" Shown for the study's first vehicle, `{}`.", v.name),
            _ => String::new(),
        }
    );
    for v in study.vehicles.iter().take(1) {
        for l in &study.loads {
            let loaded = v.with_payload(l.payload.kg(v));
            let _ = writeln!(s, "{} · {}:\n", v.name, l.name);
            let _ = write!(s, "| a_x (m/s²) |");
            for a in &loaded.axles {
                let _ = write!(s, " axle `{}` (%) |", a.name);
            }
            let _ = writeln!(s, " vehicle, cheat (%) |");
            let _ = writeln!(s, "|---:|{}---:|", "---:|".repeat(loaded.n_axles()));
            let sweep = cheating_sweep(&loaded, CHEAT_AX);
            for (ax, e) in sweep.ax.iter().zip(sweep.errors) {
                let _ = write!(s, "| {ax:+.1} |");
                for a in e.axles {
                    let _ = write!(s, " {:+.2} |", 100.0 * a);
                }
                let _ = writeln!(s, " {:+.2} |", 100.0 * e.vehicle);
            }
            let _ = writeln!(s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A drawn payload's vehicle tables say that the payload is drawn and the tables are of the
    /// empty vehicle; a listed load's say its name and payload.
    #[test]
    fn a_drawn_payload_is_said_to_be_drawn() {
        for (file, drawn) in [("traffic", true), ("fleet", false)] {
            let path = format!("studies/{file}.toml");
            let study = crate::study::load_study(std::path::Path::new(&path)).unwrap();
            let mut s = String::new();
            vehicles(&mut s, &study);
            assert_eq!(
                s.contains("· payload drawn, shown empty (0 kg)"),
                drawn,
                "{file}"
            );
            assert!(!s.contains("· drawn ("), "{file}");
        }
    }

    /// The case count the report and `check` print is a product of its factors that gives the
    /// number of cases the study expands to, listed or drawn.
    #[test]
    fn the_case_count_is_the_product_of_its_factors() {
        for file in ["paper", "grid", "fleet", "traffic", "sobol"] {
            let path = format!("studies/{file}.toml");
            let study = crate::study::load_study(std::path::Path::new(&path)).unwrap();
            let text = case_count(&study, study.n_cases());
            let (total, rest) = text
                .split_once(" cases = ")
                .expect("a count and its factors");
            let factors = rest.split(", in that order").next().unwrap();
            let product: usize = factors
                .split(" × ")
                .map(|f| f.split(' ').next().unwrap().parse::<usize>().unwrap())
                .product();
            assert_eq!(
                total.parse::<usize>().unwrap(),
                study.cases().len(),
                "{file}"
            );
            assert_eq!(product, study.cases().len(), "{file}: {text}");
            assert!(
                !text.contains(" 1 models") && !text.contains(" 1 bumps"),
                "{text}"
            );
        }
    }
}
