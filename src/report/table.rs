//! The console form of a run: for each vehicle, load, model and bump, a table of peak
//! accelerations and decay times of every body (bounce and pitch) and every axle and the required distance, by speed
//! (the layout of the seed study's Tables 3 and 4), with the distance by the other decay
//! criterion beside it (docs/physics.md section 12).

use std::fmt::Write;

use crate::model::Signal;
use crate::run::{CaseOutcome, CaseRow};
use crate::sim::CaseResult;
use crate::study::Study;

/// Renders the run as text tables.
pub fn render(study: &Study, rows: &[CaseRow]) -> String {
    let mut out = String::new();
    let mut start = 0;
    while start < rows.len() {
        let c = rows[start].case;
        let end = rows[start..]
            .iter()
            .position(|r| {
                (r.case.vehicle, r.case.load, r.case.model, r.case.bump)
                    != (c.vehicle, c.load, c.model, c.bump)
            })
            .map_or(rows.len(), |n| start + n);
        render_group(study, &rows[start..end], &mut out);
        start = end;
    }
    out
}

/// Narrowest width of a signal's column, characters.
const COLUMN: usize = 8;

/// Title of the block of peaks.
const PEAK_TITLE: &str = "peak acceleration (m/s², pitch rad/s²)";

/// Title of the block of decay times.
fn decay_title(study: &Study) -> String {
    let eps = study.settings.epsilon * 100.0;
    format!(
        "decay to {eps:.0} % of peak, {} (s)",
        study.settings.decay.name()
    )
}

/// Width of each signal's column for `n` signals: [`COLUMN`], or wider where a block's title
/// would not otherwise fit over its columns with a space to spare (a two-axle truck).
fn column_width(study: &Study, n: usize) -> usize {
    let title = PEAK_TITLE
        .chars()
        .count()
        .max(decay_title(study).chars().count());
    COLUMN.max((title + 1).div_ceil(n.max(1)))
}

/// One (vehicle, load, model, bump) group: its heading, the column headers, a line per speed,
/// and a note on the signals that never settle.
fn render_group(study: &Study, rows: &[CaseRow], out: &mut String) {
    let c = rows[0].case;
    heading(study, rows, out);
    let v = &study.vehicles[c.vehicle];
    let mut signals = vec![Signal::BodyAcc, Signal::PitchAcc];
    signals.extend((1..v.bodies.len()).flat_map(|k| [Signal::BodyAccOf(k), Signal::PitchAccOf(k)]));
    signals.extend((0..v.n_axles()).map(Signal::AxleAcc));
    let w = column_width(study, signals.len());
    column_headers(study, &signals, w, out);
    let mut unsettled = Vec::new();
    for r in rows {
        let line = speed_line(study, r, &signals, w, &mut unsettled);
        let _ = writeln!(out, "{line}");
    }
    if let Some(first) = unsettled.first() {
        let _ = writeln!(
            out,
            "  never = does not settle ({} signal-cases), e.g. {first}",
            unsettled.len()
        );
    }
}

/// What the group is: vehicle, load, model, bump, contact and tyres, and the overrides of its
/// vehicle variant.
fn heading(study: &Study, rows: &[CaseRow], out: &mut String) {
    let c = rows[0].case;
    let v = &study.vehicles[c.vehicle];
    let b = &study.bumps[c.bump];
    let model = &study.models[c.model];
    let named = if study.compares_models() {
        format!(" · model `{}`", model.name)
    } else {
        String::new()
    };
    let damping = match model.tyre_damping {
        Some(ct) => format!(", tyre damping {:.1} kN·s/m", ct * 1e-3),
        None => String::new(),
    };
    let _ = writeln!(
        out,
        "\n{} · {} ({:.0} kg payload){named} · bump `{}`: {} {:.0} × {:.0} mm, {} contact, {} \
         tyres{damping}",
        v.name,
        study.loads[c.load].name,
        rows[0].payload_kg,
        b.name,
        b.profile.kind(),
        b.profile.height() * 1e3,
        b.profile.width() * 1e3,
        study.contact(&c).name(),
        model.tyre.name(),
    );
    if !study.params.is_empty() {
        let set = study.overrides_of(c.vehicle);
        let _ = writeln!(out, "  overrides: {}", set.join(", "));
    }
}

/// The two header lines: the blocks (peaks, decay times, distances) and each column's name or
/// unit, the signals' columns `w` characters wide.
fn column_headers(study: &Study, signals: &[Signal], w: usize, out: &mut String) {
    let names: Vec<String> = signals.iter().map(Signal::name).collect();
    let block = names.len() * w;
    let chosen = study.settings.decay;
    let comfort = if study.comfort {
        format!(" {:>9} {:>9}", "VDV seat", "MTVV")
    } else {
        String::new()
    };
    let _ = writeln!(
        out,
        "{:>7} {:^block$} │{:^block$} │ {:>9} {:>9}{comfort}  outcome",
        "",
        PEAK_TITLE,
        decay_title(study),
        "distance",
        chosen.other().name(),
    );
    let mut header = format!("{:>7} ", "km/h");
    for _ in 0..2 {
        for name in &names {
            let _ = write!(header, "{name:>w$}");
        }
        header.push_str(" │");
    }
    let units = if study.comfort {
        format!(" {:>9} {:>9}", "m/s^1.75", "m/s²")
    } else {
        String::new()
    };
    let _ = writeln!(out, "{header} {:>9} {:>9}{units}", "m", "m");
}

/// One speed's line: peaks, decay times, the distance by both criteria, comfort, outcome, the
/// signals' columns `w` characters wide. A signal that never settles is written `never` and its
/// reason pushed onto `unsettled`.
fn speed_line(
    study: &Study,
    r: &CaseRow,
    signals: &[Signal],
    w: usize,
    unsettled: &mut Vec<String>,
) -> String {
    let mut line = format!("{:>7.2} ", r.case.speed_kmh);
    match &r.result {
        Some(res) => {
            for s in signals {
                let p = res.signal(*s).map_or(f64::NAN, |x| x.peak);
                let _ = write!(line, "{p:>w$.3}");
            }
            line.push_str(" │");
            for s in signals {
                match res.signal(*s).map(|x| &x.decay) {
                    Some(Ok(t)) => {
                        let _ = write!(line, "{t:>w$.3}");
                    }
                    Some(Err(e)) => {
                        let _ = write!(line, "{:>w$}", "never");
                        unsettled.push(format!("{} km/h: {e}", r.case.speed_kmh));
                    }
                    None => {
                        let _ = write!(line, "{:>w$}", "");
                    }
                }
            }
            line.push_str(" │");
            distances(study, res, &mut line);
            if let Some(c) = &res.comfort {
                let _ = write!(line, " {:>9.3} {:>9.3}", c.vdv, c.mtvv);
            }
        }
        None => {
            let block = signals.len() * w;
            let _ = write!(line, "{:^width$}", "", width = 2 * block + 24);
        }
    }
    let _ = write!(line, "  {}", r.outcome.as_str());
    if r.outcome != CaseOutcome::Ok {
        let _ = write!(line, ": {}", r.reason);
    }
    line
}

/// The required distance by the study's decay criterion and by the other, `—` where none.
fn distances(study: &Study, res: &CaseResult, line: &mut String) {
    let by_other = res.distance_by(study.settings.decay.other(), study.settings.criterion);
    for d in [&res.required_distance, &by_other] {
        match d {
            Ok(d) => {
                let _ = write!(line, " {d:>9.2}");
            }
            Err(_) => {
                let _ = write!(line, " {:>9}", "—");
            }
        }
    }
}
