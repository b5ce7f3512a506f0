//! The figures of a run, from its study and the digest of its rows ([`Digest`]): time histories of the cases that kept their
//! series (the seed study's Figs. 6-11), required distance against speed (its main result),
//! design maps over bump height × width with the critical-speed contour, and peak
//! accelerations against speed. Each function returns the files it wrote, relative to `dir`.

use std::path::{Path, PathBuf};

use super::charts::{self, Axes, ChartError, HeatMap, Line, Marker, Panel};
use crate::digest::{Brief, Digest};
use crate::model::Signal;
use crate::model::statics::cheating_sweep;
use crate::road::{Contact, critical_contour, critical_contour_on_grid};
use crate::run::CaseRow;
use crate::sim::{CaseResult, DecayCriterion, Series};
use crate::study::{Bump, Case, ContactKind, Study};

/// Most lines a chart draws one by one; beyond it lines are reduced to one envelope per load.
pub const MAX_LINES: usize = 12;

/// A written figure: its file (relative to the results folder) and a caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub file: PathBuf,
    pub caption: String,
}

/// Draws every figure the run supports into `dir/plots/`.
pub fn draw_all(dir: &Path, study: &Study, d: &Digest) -> Result<Vec<Figure>, ChartError> {
    draw_all_on(dir, study, d, false)
}

/// Most cases whose charts are drawn side by side: a chart of more holds a point per case
/// while it is drawn, so those of a larger run are drawn one at a time.
pub const MAX_SIDE_BY_SIDE: usize = 100_000;

/// Most points the distance chart draws that it also writes as SVG
/// (`plots/distance_vs_speed.svg`, beside the PNG).
pub const MAX_SVG_POINTS: usize = 20_000;

/// [`draw_all`], the charts drawn on the current pool's threads if `parallel` and the run has
/// at most [`MAX_SIDE_BY_SIDE`] cases (each chart is drawn alone, so the files are the same
/// either way); the figures come back in the same order.
pub fn draw_all_on(
    dir: &Path,
    study: &Study,
    d: &Digest,
    parallel: bool,
) -> Result<Vec<Figure>, ChartError> {
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).map_err(|e| ChartError {
        file: plots.display().to_string(),
        message: e.to_string(),
    })?;
    let parallel = parallel && d.len() <= MAX_SIDE_BY_SIDE;
    let drawn = crate::run::map_items(parallel, &jobs(study, d), |job| job.draw(dir, study, d));
    drawn.into_iter().collect()
}

/// One chart of [`draw_all`].
enum Job<'a> {
    Distance,
    Vdv,
    Peaks,
    Map(MapSpec),
    History(&'a CaseRow),
    DClass,
    Cheating,
    Weighing(&'a CaseRow),
}

/// Every chart of the study, in the order the report lists them.
fn jobs<'a>(study: &Study, d: &'a Digest) -> Vec<Job<'a>> {
    let mut jobs = vec![Job::Distance];
    if study.comfort {
        jobs.push(Job::Vdv);
    }
    jobs.push(Job::Peaks);
    jobs.extend(design_maps(study).into_iter().map(Job::Map));
    jobs.extend(
        d.kept()
            .filter(|r| r.result.as_ref().is_some_and(|c| c.series.is_some()))
            .map(Job::History),
    );
    if study.settings.scale.is_some() {
        // A drawn study's answer per class is its exceedance chart (report::drawn): its cases
        // differ in more than the speed, so the worst per speed says little.
        if study.drawn.is_none() {
            jobs.push(Job::DClass);
        }
        jobs.push(Job::Cheating);
        jobs.extend(d.kept().filter(|r| curves(r).is_some()).map(Job::Weighing));
    }
    jobs
}

/// The weighing curves a case kept with its time series.
fn curves(r: &CaseRow) -> Option<&crate::sim::weigh::Weighing> {
    r.result
        .as_ref()
        .and_then(|c| c.weighing.as_ref())
        .and_then(|w| w.curves.as_ref())
}

impl Job<'_> {
    fn draw(&self, dir: &Path, study: &Study, d: &Digest) -> Result<Figure, ChartError> {
        match self {
            Job::Distance => distance_vs_speed(dir, study, d),
            Job::Vdv => vdv_vs_speed(dir, study, d),
            Job::Peaks => peaks_vs_speed(dir, study, d),
            Job::Map(spec) => design_map(dir, study, d, spec),
            Job::History(r) => time_histories(dir, study, r),
            Job::DClass => d_class_vs_speed(dir, study, d),
            Job::Cheating => cheating(dir, study),
            Job::Weighing(r) => {
                let scale = study.settings.scale.as_ref().expect("a scale weighs");
                weighing_errors(dir, study, scale, r, curves(r).expect("kept curves"))
            }
        }
    }
}

/// The label of a case's line: what distinguishes it from the other lines of the study (a
/// vehicle's name only where the vehicles' names differ, not for variants of one vehicle).
fn line_label(study: &Study, c: &Case) -> String {
    let mut parts = Vec::new();
    if study.vehicles.len() > 1 {
        let name = &study.vehicles[c.vehicle].name;
        if study.vehicles.iter().any(|v| v.name != *name) {
            parts.push(name.clone());
        }
        for (p, v) in study.params.iter().zip(&study.param_values[c.vehicle]) {
            parts.push(format!("{p} = {v}"));
        }
    }
    if study.loads.len() > 1 {
        parts.push(study.loads[c.load].name.clone());
    }
    if study.compares_models() {
        parts.push(study.models[c.model].name.clone());
    }
    if study.bumps.len() > 1 {
        parts.push(study.bumps[c.bump].label());
    }
    if parts.is_empty() {
        parts.push(study.loads[c.load].name.clone());
    }
    parts.join(", ")
}

/// The number of lines [`speed_lines`] draws one by one: (vehicle, load, model, bump).
fn line_groups(study: &Study) -> usize {
    study.vehicles.len() * study.loads.len() * study.models.len() * study.bumps.len()
}

/// Lines of `value(row)` against speed, one per (vehicle, load, model, bump), or, past
/// [`MAX_LINES`], the largest value over everything but the load and the model.
fn speed_lines(study: &Study, d: &Digest, value: &dyn Fn(&Brief) -> Option<f64>) -> Vec<Line> {
    let groups = line_groups(study);
    let (nl, nm, nb) = (study.loads.len(), study.models.len(), study.bumps.len());
    let mut lines: Vec<(usize, Line)> = Vec::new();
    let key = |c: &Case| {
        if groups <= MAX_LINES {
            ((c.vehicle * nl + c.load) * nm + c.model) * nb + c.bump
        } else {
            c.load * nm + c.model
        }
    };
    for r in d.briefs() {
        let c = r.case();
        let k = key(&c);
        let at = match lines.iter().position(|(g, _)| *g == k) {
            Some(i) => i,
            None => {
                let label = if groups <= MAX_LINES {
                    line_label(study, &c)
                } else {
                    let model = if study.compares_models() {
                        format!(", {}", study.models[c.model].name)
                    } else {
                        String::new()
                    };
                    format!(
                        "{}{model}: largest over {} variants",
                        study.loads[c.load].name,
                        groups / (nl * nm)
                    )
                };
                lines.push((
                    k,
                    Line {
                        label,
                        ..Line::default()
                    },
                ));
                lines.len() - 1
            }
        };
        let line = &mut lines[at].1;
        line.points
            .push((c.speed_kmh, value(&r).unwrap_or(f64::NAN)));
        line.flagged.push(r.flagged());
    }
    // A drawn study's cases vary in more than the speed: its points are a scatter, not a curve.
    let scatter = study.drawn.is_some();
    lines
        .into_iter()
        .map(|(_, l)| Line {
            scatter,
            ..by_speed(l)
        })
        .collect()
}

/// A line's points in order of speed, one per speed: the largest value there (a NaN only where
/// every value is one), with its flag. A drawn study's speeds come in any order, and a listed
/// study's may repeat across the variants a line takes the largest over.
fn by_speed(mut line: Line) -> Line {
    let flags = std::mem::take(&mut line.flagged);
    let mut points: Vec<((f64, f64), bool)> = std::mem::take(&mut line.points)
        .into_iter()
        .zip(flags)
        .collect();
    // Stable, so that equal speeds keep their order of appearance.
    points.sort_by(|a, b| a.0.0.total_cmp(&b.0.0));
    // Merged in place: `kept` points are done, the next one merges into the last or follows.
    let mut kept: usize = 0;
    for k in 0..points.len() {
        let (p, f) = points[k];
        match kept.checked_sub(1).map(|i| &mut points[i]) {
            Some((q, g)) if q.0 == p.0 => {
                if p.1 > q.1 || q.1.is_nan() {
                    *q = p;
                    *g = f;
                }
            }
            _ => {
                points[kept] = (p, f);
                kept += 1;
            }
        }
    }
    points.truncate(kept);
    (line.points, line.flagged) = points.into_iter().unzip();
    line
}

/// Required distance against speed, a line per group by the study's decay criterion and, while
/// the lines stay few enough to read, a dashed line of the same colour by the other criterion
/// (docs/physics.md section 12).
fn distance_vs_speed(dir: &Path, study: &Study, d: &Digest) -> Result<Figure, ChartError> {
    let file = PathBuf::from("plots/distance_vs_speed.png");
    let chosen = study.settings.decay;
    let by = |criterion: DecayCriterion| {
        move |r: &Brief| {
            if criterion == chosen {
                r.distance()
            } else {
                r.other_distance()
            }
        }
    };
    let mut lines = speed_lines(study, d, &by(chosen));
    // A drawn study's scatter of one criterion is already dense.
    let both = 2 * line_groups(study) <= MAX_LINES && study.drawn.is_none();
    if both {
        let other = chosen.other();
        let dashed: Vec<Line> = speed_lines(study, d, &by(other))
            .into_iter()
            .enumerate()
            .map(|(i, l)| Line {
                label: format!("{} ({} criterion)", l.label, other.name()),
                dashed: true,
                color: Some(i),
                ..l
            })
            .collect();
        for l in &mut lines {
            l.label = format!("{} ({} criterion)", l.label, chosen.name());
        }
        lines.extend(dashed);
    }
    let markers: Vec<Marker> = study
        .reference_points
        .iter()
        .map(|p| Marker {
            label: format!(
                "{} ({:.2} m at {} km/h)",
                p.label, p.distance_m, p.speed_kmh
            ),
            x: p.speed_kmh,
            y: p.distance_m,
        })
        .collect();
    let title = format!(
        "{}: required bump-to-scale distance (decay of {} to {:.0} %{})",
        study.name,
        criterion_words(study),
        study.settings.epsilon * 100.0,
        if both {
            String::new()
        } else {
            format!(", {} criterion", chosen.name())
        }
    );
    let axes = Axes {
        title: &title,
        x: "speed (km/h)",
        y: "required distance d = v·t_s (m)",
    };
    // Every point is an element of the SVG: past MAX_SVG_POINTS the file would be tens of
    // megabytes (and as many again in memory while it is written), so the PNG stands alone.
    let points: usize = lines.iter().map(|l| l.points.len()).sum();
    let svg = points <= MAX_SVG_POINTS;
    charts::line_chart(&dir.join(&file), &axes, &lines, &markers, svg)?;
    let caption = if both {
        format!(
            "Required bump-to-scale distance against crossing speed: by the {} criterion \
             (solid, the study's), and by the {} criterion (dashed)",
            chosen.name(),
            chosen.other().name()
        )
    } else {
        format!(
            "Required bump-to-scale distance against crossing speed, by the {} criterion",
            chosen.name()
        )
    };
    Ok(Figure { file, caption })
}

/// The vibration dose value at the driver's seat against speed, a line per group
/// (docs/physics.md section 11).
fn vdv_vs_speed(dir: &Path, study: &Study, d: &Digest) -> Result<Figure, ChartError> {
    let file = PathBuf::from("plots/vdv_vs_speed.png");
    let lines = speed_lines(study, d, &|r| r.vdv());
    let title = format!(
        "{}: vibration dose value at the driver's seat (ISO 2631-1 Wk)",
        study.name
    );
    let axes = Axes {
        title: &title,
        x: "speed (km/h)",
        y: "VDV (m/s^1.75)",
    };
    charts::line_chart(&dir.join(&file), &axes, &lines, &[], false)?;
    Ok(Figure {
        file,
        caption: "Vibration dose value at the driver's seat against crossing speed".into(),
    })
}

fn criterion_words(study: &Study) -> String {
    match study.settings.criterion {
        Signal::BodyAcc => "body acceleration".into(),
        Signal::PitchAcc => "pitch acceleration".into(),
        s => format!("{} acceleration", s.name()),
    }
}

fn peaks_vs_speed(dir: &Path, study: &Study, d: &Digest) -> Result<Figure, ChartError> {
    let file = PathBuf::from("plots/peak_acceleration_vs_speed.png");
    let signals = peak_panels(study);
    // A panel at a time: each holds a point per case and speed.
    let panel = |i: usize| {
        let (s, title, y) = &signals[i];
        let lines = speed_lines(study, d, &|r| r.peak(*s));
        std::borrow::Cow::Owned(Panel {
            title: title.clone(),
            y: y.clone(),
            traces: lines.into_iter().map(|l| (l.label, l.points)).collect(),
            ..Panel::default()
        })
    };
    // Every panel holds the same lines, so one legend serves them all.
    let labels: Vec<String> = speed_lines(study, d, &|_| None)
        .into_iter()
        .map(|l| l.label)
        .collect();
    // Every case is a point of every panel.
    let speeds = d.briefs().map(|b| b.case().speed_kmh);
    let title = format!("{}: peak accelerations against speed", study.name);
    let stack = charts::Stack {
        title: &title,
        x: "speed (km/h)",
        legend: &labels,
    };
    charts::panels_chart_each(
        &dir.join(&file),
        &stack,
        (signals.len(), speeds),
        &panel,
        (1200, 340),
    )?;
    Ok(Figure {
        file,
        caption: "Peak absolute accelerations of every degree of freedom against speed".into(),
    })
}

/// The peaks chart's panels, `(signal, title, y axis)`: each body's bounce and pitch, then each
/// axle. With several bodies in the study, a body is numbered in file order and named by what
/// its vehicles call it ("tractor", "semitrailer").
fn peak_panels(study: &Study) -> Vec<(Signal, String, String)> {
    let bodies = study.max_bodies().max(1);
    let mut panels = Vec::new();
    for k in 0..bodies {
        let (bounce, pitch) = match k {
            0 => (Signal::BodyAcc, Signal::PitchAcc),
            k => (Signal::BodyAccOf(k), Signal::PitchAccOf(k)),
        };
        if bodies == 1 {
            panels.push((
                bounce,
                "peak body acceleration".into(),
                "body (m/s²)".into(),
            ));
            panels.push((
                pitch,
                "peak pitch acceleration".into(),
                "pitch (rad/s²)".into(),
            ));
            continue;
        }
        let names = body_names(study, k);
        let n = k + 1;
        panels.push((
            bounce,
            format!("peak body {n} acceleration ({names})"),
            format!("body {n} (m/s²)"),
        ));
        panels.push((
            pitch,
            format!("peak body {n} pitch acceleration ({names})"),
            format!("pitch {n} (rad/s²)"),
        ));
    }
    panels.extend((0..study.max_axles()).map(|i| {
        (
            Signal::AxleAcc(i),
            format!("peak axle {} acceleration", i + 1),
            format!("axle {} (m/s²)", i + 1),
        )
    }));
    panels
}

/// What the study's vehicles call their body `k`, each name once, in the vehicles' order; a
/// vehicle of one body is a "rigid body".
fn body_names(study: &Study, k: usize) -> String {
    let mut names: Vec<&str> = Vec::new();
    for v in &study.vehicles {
        let name = match v.bodies.get(k) {
            Some(_) if v.bodies.len() == 1 => "rigid body",
            Some(b) => b.name.as_str(),
            None => continue,
        };
        if !names.contains(&name) {
            names.push(name);
        }
    }
    names.join(", ")
}

/// The time histories of one case that kept its series: the road input under each axle, then
/// each acceleration with its band and decay time (the seed study's Figs. 6-11).
fn time_histories(dir: &Path, study: &Study, r: &CaseRow) -> Result<Figure, ChartError> {
    let c = r
        .result
        .as_ref()
        .expect("only cases with results are drawn");
    let s = c.series.as_ref().expect("only cases with series are drawn");
    let file = PathBuf::from(format!("plots/case{}_time_histories.png", r.case.index));
    let mut panels = vec![road_panel(study, r, c, s)];
    panels.extend(signal_panels(study, r, c, s));
    if let Some(end) = time_axis_end(&panels, c.t_exit) {
        for p in &mut panels {
            for (_, points) in &mut p.traces {
                points.retain(|q| q.0 <= end);
            }
        }
    }
    let title = format!(
        "case {}: {}, {}, {} at {} km/h",
        r.case.index,
        study.vehicles[r.case.vehicle].name,
        study.loads[r.case.load].name,
        study.bumps[r.case.bump].label(),
        r.case.speed_kmh,
    );
    charts::panels_chart(
        &dir.join(&file),
        &title,
        "time from the front tyre meeting the bump (s)",
        &panels,
        1400,
        300,
    )?;
    Ok(Figure {
        file,
        caption: format!(
            "Time histories of case {} with the ±ε·peak band and decay times",
            r.case.index
        ),
    })
}

/// How far past the last decay time drawn a time-history chart runs, as a fraction of it.
///
/// The horizon the free-response bound proves (32 s for the seed study's laden case at
/// 5.4 km/h) runs long after everything of interest is over (by 10 s there). A decay time is
/// measured from the front tyre meeting the bump, so a fraction of it scales with the
/// crossing: for the shipped time histories (last decay times 5 to 9 s) 15 % is 0.8 to 1.3 s,
/// one to two periods of the body's bounce (1.5 to 1.8 Hz), enough to see every signal stay in
/// its band after its line. A number of periods would need the modes, which a case's result
/// does not carry.
const TIME_AXIS_MARGIN: f64 = 0.15;

/// Where a time-history chart's traces end, s: [`TIME_AXIS_MARGIN`] past the largest finite
/// decay time its panels mark, and never before the last tyre leaves the bump (`t_exit`, s), so
/// no road input is cut. `None` (the whole horizon) when no signal drawn settles.
fn time_axis_end(panels: &[Panel], t_exit: f64) -> Option<f64> {
    let last_decay = panels
        .iter()
        .filter_map(|p| match p.decay {
            Some(Ok(t)) if t.is_finite() => Some(t),
            _ => None,
        })
        .reduce(f64::max)?;
    Some(((1.0 + TIME_AXIS_MARGIN) * last_decay).max(t_exit))
}

/// `(t, scale·y)` at each sample time `t`.
fn trace(t: &[f64], y: &[f64], scale: f64) -> Vec<(f64, f64)> {
    t.iter().zip(y).map(|(a, b)| (*a, b * scale)).collect()
}

/// The road input under each axle in mm, and, where the tyre does not follow the profile
/// itself, the profile under the front axle beside it.
fn road_panel(study: &Study, r: &CaseRow, c: &CaseResult, s: &Series) -> Panel {
    let t = &s.time;
    let contact = study.contact(&r.case);
    let bump = &study.bumps[r.case.bump];
    let road_title = match contact {
        ContactKind::Point => "road input under each axle: the bump's profile (point contact)",
        ContactKind::Rolling => "road input under each axle: the path of a rigid wheel (rolling)",
        ContactKind::Envelope => "effective road under each axle: its tyre's cam over the bump",
    };
    let mut traces: Vec<(String, Vec<(f64, f64)>)> = s
        .road
        .iter()
        .enumerate()
        .map(|(i, y)| (format!("axle {}", i + 1), trace(t, y, 1e3)))
        .collect();
    if contact != ContactKind::Point {
        // The profile under the front axle, for comparison with what its tyre follows.
        let profile: Vec<(f64, f64)> = t
            .iter()
            .map(|&ti| (ti, 1e3 * bump.profile.h(c.speed * ti)))
            .collect();
        traces.push(("bump profile under axle 1".into(), profile));
    }
    let model = &study.models[r.case.model];
    let named = if study.compares_models() {
        format!("model `{}`: ", model.name)
    } else {
        String::new()
    };
    Panel {
        title: format!("{road_title} ({named}{} tyres)", model.tyre.name()),
        y: "height (mm)".into(),
        traces,
        ..Panel::default()
    }
}

/// A panel per acceleration the case measured: each axle's, the body's, the pitch's, and on a
/// comfort plant the seat's, each but the seat's with its band and decay time.
fn signal_panels(study: &Study, r: &CaseRow, c: &CaseResult, s: &Series) -> Vec<Panel> {
    let eps = study.settings.epsilon;
    let v = &study.vehicles[r.case.vehicle];
    let mut signals: Vec<Signal> = (0..v.n_axles()).map(Signal::AxleAcc).collect();
    // Every body, the root's first: a semitrailer's bounce and pitch beside the tractor's.
    signals.extend([Signal::BodyAcc, Signal::PitchAcc]);
    for k in 1..v.bodies.len() {
        signals.extend([Signal::BodyAccOf(k), Signal::PitchAccOf(k)]);
    }
    signals.extend([Signal::SeatAcc, Signal::SeatWeighted]);
    signals
        .into_iter()
        .filter_map(|sig| {
            let res = c.signal(sig)?;
            let row = c
                .signals
                .iter()
                .position(|x| x.signal == sig)
                .expect("signal row");
            let seat = matches!(sig, Signal::SeatAcc | Signal::SeatWeighted);
            Some(Panel {
                title: format!(
                    "{} (peak {:.3} {})",
                    signal_words(sig, c, v),
                    res.peak,
                    sig.unit()
                ),
                y: sig.unit().to_string(),
                traces: vec![(sig.name(), trace(&s.time, &s.outputs[row], 1.0))],
                // The seat's band and decay are not a criterion of the distance.
                band: (!seat).then_some(eps * res.peak),
                decay: (!seat).then(|| res.decay.clone().map_err(|e| short_reason(&e.reason))),
                ..Panel::default()
            })
        })
        .collect()
}

/// What a signal's panel shows, in words; the weighted seat's with its VDV and MTVV.
fn signal_words(sig: Signal, c: &CaseResult, v: &crate::model::Vehicle) -> String {
    let body = |k: usize| {
        v.bodies
            .get(k)
            .map_or(String::new(), |b| format!("{} ", b.name))
    };
    match sig {
        Signal::BodyAcc if v.is_articulated() => format!("{}vertical acceleration", body(0)),
        Signal::PitchAcc if v.is_articulated() => format!("{}pitch angular acceleration", body(0)),
        Signal::BodyAccOf(k) => format!("{}vertical acceleration", body(k)),
        Signal::PitchAccOf(k) => format!("{}pitch angular acceleration", body(k)),
        Signal::BodyAcc => "body vertical acceleration".to_string(),
        Signal::PitchAcc => "pitch angular acceleration".to_string(),
        Signal::AxleAcc(i) => format!("axle {} vertical acceleration", i + 1),
        Signal::SeatAcc => "seat vertical acceleration a_s".to_string(),
        Signal::SeatWeighted => match &c.comfort {
            Some(m) => format!(
                "weighted seat acceleration a_w, ISO 2631-1 Wk (VDV {:.3} m/s^1.75, MTVV {:.3} \
                 m/s²)",
                m.vdv, m.mtvv
            ),
            None => "weighted seat acceleration a_w".to_string(),
        },
        _ => sig.name(),
    }
}

/// What a vehicle's weighing groups are (`sim::axle_groups`): its walking beams, then for
/// several bodies each vehicle unit (a tractor's axles, a semitrailer's).
pub fn groups_title(v: &crate::model::Vehicle) -> &'static str {
    let beams = v
        .suspensions
        .iter()
        .any(|s| matches!(s.mount, crate::model::Mount::WalkingBeam(..)));
    match (beams, v.is_articulated()) {
        (true, true) => "axle groups (walking beams) and vehicle units",
        (false, true) => "vehicle units",
        _ => "axle groups (walking beams)",
    }
}

/// A not-settled reason short enough for a legend: the undamped mode, or the horizon.
fn short_reason(reason: &str) -> String {
    if let Some(at) = reason.find("undamped mode at ")
        && let Some(hz) = reason[at..].find(" Hz")
    {
        return reason[at..at + hz + 3].to_string();
    }
    "still outside the band at the horizon".into()
}

/// Distinct sorted values.
fn distinct(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1.0));
    v
}

/// One design map per bump name that sweeps both height and width, per model and per speed: the
/// largest valid distance over the other parameters in each cell, grey where any case is
/// flagged. The distance is by the study's decay criterion, which the title names when it is the
/// crossing (docs/physics.md section 12: its maps show the staircase as bands).
fn design_maps(study: &Study) -> Vec<MapSpec> {
    let mut out = Vec::new();
    let mut names: Vec<&str> = study.bumps.iter().map(|b| b.name.as_str()).collect();
    names.dedup();
    for name in names {
        let idx: Vec<usize> = (0..study.bumps.len())
            .filter(|&i| study.bumps[i].name == name)
            .collect();
        let hs = distinct(
            idx.iter()
                .map(|&i| study.bumps[i].profile.height())
                .collect(),
        );
        let ws = distinct(
            idx.iter()
                .map(|&i| study.bumps[i].profile.width())
                .collect(),
        );
        if hs.len() < 2 || ws.len() < 2 {
            continue;
        }
        let quantities: &[MapQuantity] = if study.comfort {
            &[MapQuantity::Distance, MapQuantity::Vdv]
        } else {
            &[MapQuantity::Distance]
        };
        for model in 0..study.models.len() {
            for &v in &study.speeds_kmh {
                for &quantity in quantities {
                    out.push(MapSpec {
                        name: name.to_string(),
                        idx: idx.clone(),
                        hs: hs.clone(),
                        ws: ws.clone(),
                        model,
                        speed_kmh: v,
                        quantity,
                    });
                }
            }
        }
    }
    out
}

/// One design map: the bumps `idx` named `name` over heights `hs` × widths `ws`, under one
/// model at one speed, of one quantity.
struct MapSpec {
    name: String,
    idx: Vec<usize>,
    hs: Vec<f64>,
    ws: Vec<f64>,
    model: usize,
    speed_kmh: f64,
    quantity: MapQuantity,
}

/// What a design map shows: the required distance, or the vibration dose value at the seat
/// beside it (the trade-off between comfort and distance).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MapQuantity {
    Distance,
    Vdv,
}

impl MapQuantity {
    fn value(self, r: &Brief) -> Option<f64> {
        match self {
            MapQuantity::Distance => r.distance(),
            MapQuantity::Vdv => r.vdv(),
        }
    }
}

/// One design map: the grid's cells coloured by their quantity, crossed where a case is
/// flagged, under the critical-speed contour at the map's speed.
fn design_map(dir: &Path, study: &Study, d: &Digest, g: &MapSpec) -> Result<Figure, ChartError> {
    let name = g.name.as_str();
    let v = g.speed_kmh;
    let cells = MapCells::gather(study, d, g);
    let bump = &study.bumps[g.idx[0]];
    let contact = study.models[g.model].contact_on(bump);
    let contour = map_contour(
        study,
        bump,
        contact,
        v / 3.6,
        (&g.hs, &g.ws),
        &cells.critical,
    );
    let map = HeatMap {
        xs: g.ws.iter().map(|w| w * 1e3).collect(),
        ys: g.hs.iter().map(|h| h * 1e3).collect(),
        values: cells.values,
        flagged: cells.flagged,
        flagged_label: "a case of this cell is flagged (lift-off, jump, not settled)".into(),
        contour: contour.iter().map(|(w, h)| (w * 1e3, h * 1e3)).collect(),
        contour_label: format!("critical speed = {v} km/h: taller bumps make trucks jump"),
    };
    let text = MapText::new(study, name, g);
    let axes = Axes {
        title: &text.title,
        x: "bump width B (mm)",
        y: "bump height A (mm)",
    };
    charts::heatmap_chart(&dir.join(&text.file), &axes, text.scale, &map)?;
    Ok(Figure {
        file: text.file,
        caption: text.caption,
    })
}

/// What the cases of a design map give each cell, `[height][width]`.
struct MapCells {
    /// The largest value of the map's quantity over the cell's cases.
    values: Vec<Vec<Option<f64>>>,
    /// Whether any case of the cell is flagged.
    flagged: Vec<Vec<bool>>,
    /// The lowest critical speed of the cell's cases, m/s (infinite without a result).
    critical: Vec<Vec<f64>>,
}

impl MapCells {
    /// The cells of grid `g` from the rows of its bumps, model and speed.
    fn gather(study: &Study, d: &Digest, g: &MapSpec) -> MapCells {
        let (hs, ws) = (&g.hs, &g.ws);
        let find = |x: f64, grid: &[f64]| {
            grid.iter()
                .position(|g| (g - x).abs() <= 1e-12 * g.abs().max(1.0))
        };
        let mut cells = MapCells {
            values: vec![vec![None; ws.len()]; hs.len()],
            flagged: vec![vec![false; ws.len()]; hs.len()],
            critical: vec![vec![f64::INFINITY; ws.len()]; hs.len()],
        };
        for r in d.briefs() {
            let c = r.case();
            if !(g.idx.contains(&c.bump) && c.model == g.model && c.speed_kmh == g.speed_kmh) {
                continue;
            }
            let p = &study.bumps[c.bump].profile;
            let (Some(iy), Some(ix)) = (find(p.height(), hs), find(p.width(), ws)) else {
                continue;
            };
            let d = g.quantity.value(&r);
            let cell = &mut cells.values[iy][ix];
            *cell = match (*cell, d) {
                (Some(old), Some(d)) => Some(old.max(d)),
                (old, d) => old.or(d),
            };
            cells.flagged[iy][ix] |= r.flagged();
            cells.critical[iy][ix] = cells.critical[iy][ix].min(r.critical_speed());
        }
        cells
    }
}

/// The words of a design map: its file, title, colour scale and caption.
struct MapText {
    file: PathBuf,
    title: String,
    scale: &'static str,
    caption: String,
}

impl MapText {
    fn new(study: &Study, name: &str, g: &MapSpec) -> MapText {
        let v = g.speed_kmh;
        let model = &study.models[g.model];
        let (model_slug, model_words) = if study.compares_models() {
            (
                format!("_{}", slug(&model.name)),
                format!(", model `{}`", model.name),
            )
        } else {
            (String::new(), String::new())
        };
        let vdv = g.quantity == MapQuantity::Vdv;
        let file = PathBuf::from(format!(
            "plots/design_map_{}{model_slug}_{}kmh{}.png",
            slug(name),
            slug(&v.to_string()),
            if vdv { "_vdv" } else { "" }
        ));
        let criterion = match (vdv, study.settings.decay) {
            (false, DecayCriterion::Crossing) => ", crossing criterion (stepped)",
            _ => "",
        };
        let what = if vdv {
            "seat VDV (ISO 2631-1)"
        } else {
            "distance"
        };
        let title = format!(
            "{}: {what} over bump size at {v} km/h{model_words}{criterion}",
            study.name
        );
        let scale = if vdv {
            "vibration dose value at the seat (m/s^1.75), largest over loads"
        } else {
            "required distance (m), largest over loads"
        };
        let caption = if vdv {
            format!(
                "Comfort map of bump `{name}` at {v} km/h{model_words}: largest vibration dose \
                 value at the driver's seat (ISO 2631-1 Wk) over the other parameters, beside the \
                 distance map; a cross marks a cell with a flagged case"
            )
        } else {
            format!(
                "Design map of bump `{name}` at {v} km/h{model_words}, by the {} criterion: \
                 largest required distance over the other parameters; a cross marks a cell with \
                 a flagged case, grey a cell with no distance",
                study.settings.decay.name()
            )
        };
        MapText {
            file,
            title,
            scale,
            caption,
        }
    }
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Widths at which a design map's closed-form contour is evaluated, less one: fine enough for a
/// smooth curve across the map.
const CONTOUR_INTERVALS: usize = 100;

/// The curve over the map where the bump's critical speed equals `v` (m/s): the closed form of
/// [`critical_contour`] where the contact has one, else interpolated between the map's own
/// cells, `vc[height][width]` (m/s).
fn map_contour(
    study: &Study,
    bump: &Bump,
    kind: ContactKind,
    v: f64,
    (hs, ws): (&[f64], &[f64]),
    vc: &[Vec<f64>],
) -> Vec<(f64, f64)> {
    let contact = match kind {
        ContactKind::Point => Some(Contact::Point),
        ContactKind::Rolling => Some(Contact::Rolling {
            radius: smallest_tyre_radius(study),
        }),
        ContactKind::Envelope => None,
    };
    let heights = (hs[0], hs[hs.len() - 1]);
    let widths = (ws[0], ws[ws.len() - 1]);
    contact
        .and_then(|c| critical_contour(&bump.profile, c, v, heights, widths, CONTOUR_INTERVALS))
        .unwrap_or_else(|| critical_contour_on_grid(vc, v, hs, ws))
}

/// The smallest tyre radius of the study's vehicles, m: its rolling path has the tightest crest,
/// so the contour marks the lowest bump on which any of the study's trucks jumps.
fn smallest_tyre_radius(study: &Study) -> f64 {
    study
        .vehicles
        .iter()
        .flat_map(|veh| veh.axles.iter().map(|a| a.tyre_radius))
        .fold(f64::INFINITY, f64::min)
}

/// `d_class` against speed, a line per OIML class (largest over the other parameters), beside
/// the paper's criterion `v·t_s`.
fn d_class_vs_speed(dir: &Path, study: &Study, d: &Digest) -> Result<Figure, ChartError> {
    let file = PathBuf::from("plots/d_class_vs_speed.png");
    let mut lines = Vec::new();
    for (k, (class, _)) in crate::sim::weigh::OIML_CLASSES.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for &v in &study.speeds_kmh {
            let worst = d
                .briefs()
                .filter(|r| r.case().speed_kmh == v)
                .map(|r| r.d_class_of(k).unwrap_or(f64::NAN))
                .fold(f64::NEG_INFINITY, |a, b| {
                    if b.is_nan() || a.is_nan() {
                        f64::NAN
                    } else {
                        a.max(b)
                    }
                });
            pts.push((v, worst));
        }
        lines.push(Line {
            label: format!(
                "class {class} (±{} %)",
                crate::sim::weigh::OIML_CLASSES[k].1 * 100.0
            ),
            points: pts,
            flagged: Vec::new(),
            ..Line::default()
        });
    }
    let decay = speed_lines(study, d, &|r| r.distance());
    let mut criterion = Line {
        label: "the paper's criterion v·t_s (largest)".into(),
        ..Line::default()
    };
    for &v in &study.speeds_kmh {
        let y = decay
            .iter()
            .filter_map(|l| l.points.iter().find(|p| p.0 == v).map(|p| p.1))
            .fold(f64::NEG_INFINITY, f64::max);
        criterion.points.push((v, y));
    }
    lines.push(criterion);
    let title = format!(
        "{}: distance each OIML R134 class needs (gaps: not reached within the search)",
        study.name
    );
    let axes = Axes {
        title: &title,
        x: "speed (km/h)",
        y: "bump-to-scale distance (m)",
    };
    charts::line_chart(&dir.join(&file), &axes, &lines, &[], false)?;
    Ok(Figure {
        file,
        caption:
            "Distance each weighing class needs against speed, beside the paper's decay criterion"
                .into(),
    })
}

/// Weighing error against distance for one case: each axle, each group and the vehicle, with
/// the class's MPE band shaded.
fn weighing_errors(
    dir: &Path,
    study: &Study,
    scale: &crate::sim::weigh::Scale,
    r: &CaseRow,
    w: &crate::sim::weigh::Weighing,
) -> Result<Figure, ChartError> {
    let file = PathBuf::from(format!("plots/case{}_weighing_error.png", r.case.index));
    let pct = |e: &[f64]| -> Vec<(f64, f64)> {
        w.d.iter().zip(e).map(|(d, e)| (*d, 100.0 * e)).collect()
    };
    let mpe = crate::sim::weigh::class_mpe(&scale.class).unwrap_or(f64::NAN) * 100.0;
    let summary = r.result.as_ref().and_then(|c| c.weighing.as_ref());
    let marker = |d: Option<f64>| d.ok_or_else(|| "not reached within the search".to_string());
    let d_class = summary.and_then(|s| s.d_class);
    let vehicle = Panel {
        title: "vehicle (sum of the axles)".into(),
        y: "error (%)".into(),
        traces: vec![("vehicle".into(), pct(&w.vehicle))],
        band: Some(mpe),
        band_label: Some(format!("class {} MPE ±{mpe} %", scale.class)),
        decay: Some(marker(d_class)),
        marker_label: d_class.map(|d| format!("d_class = {d:.2} m")),
    };
    let axles = Panel {
        title: "each axle".into(),
        y: "error (%)".into(),
        traces: w
            .axle
            .iter()
            .enumerate()
            .map(|(i, e)| (format!("axle {}", i + 1), pct(e)))
            .collect(),
        ..Panel::default()
    };
    let mut panels = vec![vehicle, axles];
    if !w.groups.is_empty() {
        panels.push(Panel {
            title: groups_title(&study.vehicles[r.case.vehicle]).into(),
            y: "error (%)".into(),
            traces: w
                .groups
                .iter()
                .map(|(n, _, e)| (n.clone(), pct(e)))
                .collect(),
            ..Panel::default()
        });
    }
    let b = &study.bumps[r.case.bump];
    let title = format!(
        "case {}: weighing error on a {} m platform, {} {} at {} km/h",
        r.case.index, scale.platform, study.loads[r.case.load].name, b.name, r.case.speed_kmh
    );
    charts::panels_chart(
        &dir.join(&file),
        &title,
        "bump-to-scale distance d (m)",
        &panels,
        1400,
        380,
    )?;
    Ok(Figure {
        file,
        caption: format!("Weighing error against distance, case {}", r.case.index),
    })
}

/// The cheating chart: each axle's error under a steady `a_x`, and the vehicle's under the cheat,
/// for the study's first vehicle in its heaviest load state.
fn cheating(dir: &Path, study: &Study) -> Result<Figure, ChartError> {
    let file = PathBuf::from("plots/cheating.png");
    let v = &study.vehicles[0];
    let heaviest = study
        .loads
        .iter()
        .map(|l| l.payload.kg(v))
        .fold(0.0, f64::max);
    let loaded = v.with_payload(heaviest);
    let sweep = cheating_sweep(&loaded, (0..=24).map(|k| -3.0 + 0.25 * k as f64));
    let percent = |points: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        points.into_iter().map(|(a, e)| (a, 100.0 * e)).collect()
    };
    let mut lines: Vec<Line> = loaded
        .axles
        .iter()
        .enumerate()
        .map(|(i, a)| Line {
            label: format!("axle `{}` weighed at a_x", a.name),
            points: percent(sweep.axle(i)),
            ..Line::default()
        })
        .collect();
    lines.push(Line {
        label: "vehicle: front at +a_x, the rest at -a_x".into(),
        points: percent(sweep.vehicle()),
        ..Line::default()
    });
    let title = format!(
        "{} ({:.0} kg payload): weighing error from load transfer",
        v.name, heaviest
    );
    let axes = Axes {
        title: &title,
        x: "longitudinal acceleration on the platform a_x (m/s²)",
        y: "weighing error (%)",
    };
    charts::line_chart(&dir.join(&file), &axes, &lines, &[], false)?;
    Ok(Figure {
        file,
        caption: "Cheating, shown: the weighing error a driver causes by accelerating or braking on the platform".into(),
    })
}
