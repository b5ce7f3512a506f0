//! What a calibration leaves behind: the terminal summary, `calibration.md`, `calibration.csv`,
//! `residuals.csv`, a copy of the calibration file and the chart of measured against simulated.
//!
//! References: the calibration's method and fit quality are those of `optimize::calibrate`.

use std::fmt::Write;
use std::path::Path;

use super::ReportError;
use super::charts::{Axes, ChartError, Line, Marker, Panel, line_chart, panels_chart};
use super::output::{WriteError, write_folder};
use crate::optimize::calibrate::{
    Calibration, CalibrationResult, NoDistance, TargetFit, TrendCell, TrendPoint,
};
use crate::study::LoadAmount;

/// A number with 5 significant digits, plainly written in the usual range (`45012`, `0.012346`).
fn num(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return x.to_string();
    }
    let r: f64 = format!("{x:.4e}").parse().unwrap_or(x);
    if (1e-3..1e7).contains(&r.abs()) {
        r.to_string()
    } else {
        format!("{r:e}")
    }
}

/// A distance in m with 2 decimals, or why there is none.
fn metres(d: &Result<f64, NoDistance>) -> String {
    match d {
        Ok(d) => format!("{d:.2}"),
        Err(_) => "—".into(),
    }
}

fn percent(r: f64) -> String {
    format!("{:+.2} %", 100.0 * r)
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// SI unit of an output signal, by name.
fn unit(signal: &str) -> &'static str {
    match signal {
        "pitch" => "rad/s²",
        s if s.starts_with("tyre_force") => "N",
        s if s.starts_with("deflection") => "m",
        _ => "m/s²",
    }
}

/// Whether `values` grow at every step.
fn grows(values: &[f64]) -> bool {
    values.windows(2).all(|w| w[1] > w[0])
}

/// A few lines for the terminal: the fitted values, the residuals, the fit quality and the
/// trend.
pub fn summary(r: &CalibrationResult) -> String {
    let mut s = String::new();
    let n = r.parameters.len();
    let _ = writeln!(
        s,
        "{}: {n} parameter{} fitted in {} evaluations (scan {}, Nelder–Mead {} iterations: {})",
        r.name,
        if n == 1 { "" } else { "s" },
        r.evaluations,
        r.scan_evaluations,
        r.iterations,
        r.termination
    );
    for p in &r.parameters {
        let _ = writeln!(
            s,
            "  {} = {} (vehicle file {}; box {} to {}){}",
            p.path,
            num(p.value),
            num(p.nominal),
            num(p.min),
            num(p.max),
            if p.at_bound { "  at a bound" } else { "" }
        );
    }
    for t in &r.fit.targets {
        let _ = writeln!(
            s,
            "  target{} at {} km/h: simulated {} m, target {} m, residual {}",
            if t.label.is_empty() {
                String::new()
            } else {
                format!(" `{}`", t.label)
            },
            t.speed_kmh,
            metres(&t.simulated_m),
            t.target_m,
            percent(t.residual)
        );
    }
    for f in &r.fit.series {
        let _ = writeln!(
            s,
            "  series {} `{}` at {} km/h: RMS residual {:.4}, R² {}",
            f.measured,
            f.name,
            f.speed_kmh,
            f.rms_residual,
            f.r_squared.map_or("—".into(), |v| format!("{v:.4}"))
        );
    }
    let _ = writeln!(
        s,
        "  RMS of residuals {} (vehicle file {})",
        num(r.fit.rms),
        num(r.nominal.rms)
    );
    if let Some(why) = &r.fit.invalid {
        let _ = writeln!(s, "  the fitted set cannot be simulated: {why}");
    }
    if !r.trend.is_empty() {
        let cells: Vec<String> = r
            .trend
            .iter()
            .map(|p| {
                let flag = if p.fitted.flagged() { " ⚑" } else { "" };
                format!(
                    "{} km/h {} m{flag}",
                    p.speed_kmh,
                    metres(&p.fitted.distance_m)
                )
            })
            .collect();
        let _ = writeln!(s, "  trend (fitted): {}", cells.join(", "));
    }
    s
}

fn markdown(c: &Calibration, r: &CalibrationResult, charts: &[(&str, &str)]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}: calibration\n", c.name);
    if !c.description.is_empty() {
        let _ = writeln!(s, "{}\n", c.description);
    }
    what_was_fitted(&mut s, c, r);
    fitted_values(&mut s, r);
    residuals(&mut s, c, r);
    quality(&mut s, c, r);
    trend(&mut s, c, r);
    let _ = writeln!(s, "## Charts\n");
    for (file, caption) in charts {
        let _ = writeln!(s, "**{caption}**\n\n![{caption}]({file})\n");
    }
    s
}

fn what_was_fitted(s: &mut String, c: &Calibration, r: &CalibrationResult) {
    let st = &c.settings;
    let load = match c.load {
        LoadAmount::Mass(kg) => format!("payload {} kg", num(kg)),
        LoadAmount::Fraction(f) => format!(
            "payload {} % of rated ({} kg)",
            num(100.0 * f),
            num(f * c.vehicle.payload_bay.rated)
        ),
    };
    let _ = writeln!(s, "## What was fitted\n");
    let _ = writeln!(s, "- Calibration file: `{}`", c.file.display());
    let _ = writeln!(s, "- Reproduce: `speedbump calibrate {}`", c.file.display());
    let _ = writeln!(
        s,
        "- Vehicle: `{}` from `{}`, {load}",
        c.vehicle.name,
        c.vehicle_file.display()
    );
    let _ = writeln!(
        s,
        "- Bump: `{}`, {} of height {} m and width {} m, {} contact",
        c.bump.name,
        c.bump.profile.kind(),
        c.bump.profile.height(),
        c.bump.profile.width(),
        c.bump.contact.name()
    );
    let _ = writeln!(
        s,
        "- Criterion: decay of the {} acceleration to ε = {} of its peak; dt = {} s",
        st.criterion.name(),
        st.epsilon,
        st.dt
    );
    let _ = writeln!(
        s,
        "- Fit: least squares, `S = Σ w·r²` over the targets plus `Σ w·mean(r²)` over the \
         series, in the box of each parameter; a scan of {} grid point{} first, then \
         Nelder–Mead (argmin) in the unit box: {} iterations ({}), {} cost evaluations in all",
        r.scan_evaluations,
        if r.scan_evaluations == 1 { "" } else { "s" },
        r.iterations,
        r.termination,
        r.evaluations
    );
    let _ = writeln!(s);
}

fn fitted_values(s: &mut String, r: &CalibrationResult) {
    let _ = writeln!(s, "## Fitted values\n");
    let _ = writeln!(s, "| parameter | fitted | vehicle file | min | max | |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---|");
    for p in &r.parameters {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} |",
            p.path,
            num(p.value),
            num(p.nominal),
            num(p.min),
            num(p.max),
            if p.at_bound {
                "at a bound: the optimum may lie outside the box"
            } else {
                ""
            }
        );
    }
    let _ = writeln!(s);
}

fn residuals(s: &mut String, c: &Calibration, r: &CalibrationResult) {
    let _ = writeln!(s, "## Residuals\n");
    if !r.fit.targets.is_empty() {
        let _ = writeln!(
            s,
            "Targets, `r = (d_sim - d_target)/d_target`:\n\n\
             | target | speed km/h | target m | fitted: simulated m | fitted: residual | \
             vehicle file: simulated m | vehicle file: residual |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|");
        let sim = |t: &TargetFit| {
            let flag = if t.lift_off || t.jumps { " ⚑" } else { "" };
            format!("{}{flag}", metres(&t.simulated_m))
        };
        for (t, t0) in r.fit.targets.iter().zip(&r.nominal.targets) {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                t.label,
                t.speed_kmh,
                t.target_m,
                sim(t),
                percent(t.residual),
                sim(t0),
                percent(t0.residual)
            );
        }
        let _ = writeln!(s);
        for t in &r.fit.targets {
            if let Err(why) = &t.simulated_m {
                let _ = writeln!(s, "- {} km/h: no distance: {why}", t.speed_kmh);
            }
        }
    }
    if !r.fit.series.is_empty() {
        let _ = writeln!(
            s,
            "Series, `r_k = (y_sim(t_k) - y_meas(t_k)) / rms(y_meas)` at every measured sample \
             (all in `residuals.csv`):\n\n\
             | series | file | signal | speed km/h | samples | fitted: RMS residual | fitted: R² \
             | vehicle file: RMS residual | vehicle file: R² |"
        );
        let _ = writeln!(s, "|---:|---|---|---:|---:|---:|---:|---:|---:|");
        let r2 = |v: Option<f64>| v.map_or("—".into(), |v| format!("{v:.4}"));
        for (f, f0) in r.fit.series.iter().zip(&r.nominal.series) {
            let m = &c.measured[f.measured];
            let _ = writeln!(
                s,
                "| {} | `{}` | {} | {} | {} | {:.4} | {} | {:.4} | {} |",
                f.measured,
                file_name(&m.file),
                f.name,
                f.speed_kmh,
                m.time.len(),
                f.rms_residual,
                r2(f.r_squared),
                f0.rms_residual,
                r2(f0.r_squared)
            );
        }
        let _ = writeln!(s);
    }
}

fn quality(s: &mut String, c: &Calibration, r: &CalibrationResult) {
    let _ = writeln!(s, "## Fit quality\n");
    let _ = writeln!(
        s,
        "- RMS of residuals `sqrt(S / Σ w)`: **{}** fitted, {} with the vehicle file's values \
         (S = {} and {}, Σ w = {})",
        num(r.fit.rms),
        num(r.nominal.rms),
        num(r.fit.cost),
        num(r.nominal.cost),
        num(c.total_weight())
    );
    if let Some(why) = &r.fit.invalid {
        let _ = writeln!(
            s,
            "- The fitted set cannot be simulated ({why}): no point of the box gave a valid \
             vehicle"
        );
    }
    let missed = r
        .fit
        .targets
        .iter()
        .filter(|t| t.residual.abs() > 1e-3)
        .count();
    if missed > 0 {
        let why = match c.settings.decay {
            crate::sim::DecayCriterion::Crossing => {
                "Under the crossing criterion a required distance is a step-like function of \
                 every parameter: the decay time jumps by half a period when an oscillation peak \
                 crosses the ε·peak band, so a target inside a jump cannot be met; the residual \
                 above is what the best point of the box achieves, usually at the edge of a jump."
            }
            crate::sim::DecayCriterion::Envelope => {
                "Under the envelope criterion a required distance is continuous in the \
                 parameters while the criterion signal is outside its band when the last tyre \
                 leaves the bump (docs/physics.md section 12), so a target missed lies beyond \
                 what the box can reach, or where its points cannot be simulated (a vehicle \
                 that tips, say) or the signal settles before the last axle crosses; the \
                 residual above is what the best point of the box achieves."
            }
        };
        let _ = writeln!(
            s,
            "- {missed} target{} not met to 0.1 %. {why}",
            if missed == 1 { " is" } else { "s are" }
        );
    } else if !r.fit.targets.is_empty() {
        let _ = writeln!(s, "- Every target is met to 0.1 %.");
    }
    let _ = writeln!(s);
}

fn trend(s: &mut String, c: &Calibration, r: &CalibrationResult) {
    if r.trend.is_empty() {
        return;
    }
    let _ = writeln!(s, "## Trend\n");
    let refs = &c.report.references;
    let labels: Vec<&str> = {
        let mut l: Vec<&str> = refs.iter().map(|p| p.label.as_str()).collect();
        l.dedup();
        l
    };
    let mut head = "| speed km/h | fitted: distance m | vehicle file: distance m |".to_owned();
    let mut rule = "|---:|---:|---:|".to_owned();
    for l in &labels {
        let _ = write!(head, " {l} m |");
        rule.push_str("---:|");
    }
    let _ = writeln!(s, "{head}\n{rule}");
    let cell = |c: &TrendCell| {
        let flag = if c.flagged() { " ⚑" } else { "" };
        format!("{}{flag}", metres(&c.distance_m))
    };
    for p in &r.trend {
        let mut row = format!(
            "| {} | {} | {} |",
            p.speed_kmh,
            cell(&p.fitted),
            cell(&p.nominal)
        );
        for l in &labels {
            let v = refs
                .iter()
                .find(|q| q.label == *l && (q.speed_kmh - p.speed_kmh).abs() < 1e-9)
                .map_or(String::new(), |q| format!("{:.2}", q.distance_m));
            let _ = write!(row, " {v} |");
        }
        let _ = writeln!(s, "{row}");
    }
    let _ = writeln!(s);
    if r.trend
        .iter()
        .any(|p| p.fitted.flagged() || p.nominal.flagged())
    {
        let _ = writeln!(
            s,
            "⚑ a tyre lifts off, the speed is above the bump's critical speed, or the decay never \
             settles: the linear model's figure does not hold as it stands.\n"
        );
    }
    let fitted: Vec<f64> = r
        .trend
        .iter()
        .filter_map(|p| p.fitted.distance_m.clone().ok())
        .collect();
    if fitted.len() == r.trend.len() && fitted.len() > 1 {
        let _ = writeln!(
            s,
            "- With the fitted values the distance {} with speed over these speeds.",
            if grows(&fitted) {
                "grows"
            } else {
                "does not grow at every step"
            }
        );
    }
    if !c.report.reference_trend.is_empty() {
        let _ = writeln!(s, "- Reference: {}", c.report.reference_trend);
    }
    for p in &r.trend {
        if let Err(why) = &p.fitted.distance_m {
            let _ = writeln!(s, "- {} km/h, fitted: no distance: {why}", p.speed_kmh);
        }
    }
    let _ = writeln!(s);
}

/// `calibration.csv`: one row per parameter.
fn parameters_csv(r: &CalibrationResult) -> String {
    let mut s = "path,fitted,min,max,nominal\n".to_owned();
    for p in &r.parameters {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            p.path, p.value, p.min, p.max, p.nominal
        );
    }
    s
}

/// `residuals.csv`: every series sample, long format.
fn residuals_csv(c: &Calibration, r: &CalibrationResult) -> String {
    let mut s = "series,signal,t_s,measured,simulated,residual\n".to_owned();
    for f in &r.fit.series {
        let m = &c.measured[f.measured];
        let y = &m.signals[f.signal].values;
        for (k, t) in m.time.iter().enumerate() {
            let sim = f.simulated.get(k).map_or(String::new(), |v| v.to_string());
            let _ = writeln!(
                s,
                "{},{},{t},{},{sim},{}",
                f.measured, f.name, y[k], f.residuals[k]
            );
        }
    }
    s
}

/// Distances against speed: the fitted and the vehicle file's trend, the targets and the
/// references.
fn distance_chart(path: &Path, c: &Calibration, r: &CalibrationResult) -> Result<(), ChartError> {
    let line = |label: &str, get: &dyn Fn(&TrendPoint) -> &TrendCell| Line {
        label: label.to_owned(),
        points: r
            .trend
            .iter()
            .map(|p| (p.speed_kmh, get(p).distance_m.clone().unwrap_or(f64::NAN)))
            .collect(),
        flagged: r.trend.iter().map(|p| get(p).flagged()).collect(),
        ..Line::default()
    };
    let lines = [
        line("simulated, fitted", &|p| &p.fitted),
        line("simulated, vehicle file", &|p| &p.nominal),
    ];
    let markers: Vec<Marker> = c
        .targets
        .iter()
        .map(|t| Marker {
            label: if t.label.is_empty() {
                format!("target {} m at {} km/h", t.distance_m, t.speed_kmh)
            } else {
                format!("target: {}", t.label)
            },
            x: t.speed_kmh,
            y: t.distance_m,
        })
        .chain(c.report.references.iter().map(|p| Marker {
            label: p.label.clone(),
            x: p.speed_kmh,
            y: p.distance_m,
        }))
        .collect();
    let title = format!("{}: required distance, fitted and vehicle file", c.name);
    let axes = Axes {
        title: &title,
        x: "speed, km/h",
        y: "required bump-to-scale distance, m",
    };
    line_chart(path, &axes, &lines, &markers, false)
}

/// One panel per measured signal: measured, fitted and vehicle-file simulations.
fn series_chart(path: &Path, c: &Calibration, r: &CalibrationResult) -> Result<(), ChartError> {
    let panels: Vec<Panel> = r
        .fit
        .series
        .iter()
        .zip(&r.nominal.series)
        .map(|(f, f0)| {
            let m = &c.measured[f.measured];
            let pts = |y: &[f64]| -> Vec<(f64, f64)> {
                m.time.iter().copied().zip(y.iter().copied()).collect()
            };
            Panel {
                title: format!(
                    "{} at {} km/h ({}): R² {}",
                    f.name,
                    f.speed_kmh,
                    file_name(&m.file),
                    f.r_squared.map_or("—".into(), |v| format!("{v:.3}"))
                ),
                y: format!("{}, {}", f.name, unit(&f.name)),
                traces: vec![
                    ("measured".into(), pts(&m.signals[f.signal].values)),
                    ("simulated, fitted".into(), pts(&f.simulated)),
                    ("simulated, vehicle file".into(), pts(&f0.simulated)),
                ],
                ..Panel::default()
            }
        })
        .collect();
    let title = format!("{}: measured against simulated", c.name);
    panels_chart(
        path,
        &title,
        "t from the front tyre meeting the bump, s",
        &panels,
        1400,
        360,
    )
}

/// Replaces `out_dir` (the CLI gives `results/<name>/`) whole with the calibration's files:
/// `calibration.md`, `calibration.csv`, `calibration.toml`, `residuals.csv` (with series) and
/// `plots/calibration_fit.png` (and `plots/calibration_trend.png` with series and a trend).
pub fn write_calibration(
    c: &Calibration,
    r: &CalibrationResult,
    out_dir: &Path,
) -> Result<(), ReportError> {
    let has_series = !r.fit.series.is_empty();
    let mut charts: Vec<(&str, &str)> = Vec::new();
    if has_series {
        charts.push(("plots/calibration_fit.png", "Measured against simulated"));
        if !r.trend.is_empty() {
            charts.push((
                "plots/calibration_trend.png",
                "Required distance against speed",
            ));
        }
    } else {
        charts.push((
            "plots/calibration_fit.png",
            "Target and simulated distance against speed",
        ));
    }
    let mut files = vec![
        (
            "calibration.md".to_owned(),
            markdown(c, r, &charts).into_bytes(),
        ),
        ("calibration.csv".to_owned(), parameters_csv(r).into_bytes()),
        ("calibration.toml".to_owned(), c.text.clone().into_bytes()),
    ];
    if has_series {
        files.push(("residuals.csv".to_owned(), residuals_csv(c, r).into_bytes()));
    }
    write_folder(out_dir, &files, |staging| -> Result<(), ReportError> {
        std::fs::create_dir_all(staging.join("plots"))
            .map_err(WriteError::at(&out_dir.join("plots")))?;
        for (file, _) in &charts {
            let path = staging.join(file);
            if has_series && file.ends_with("calibration_fit.png") {
                series_chart(&path, c, r)?;
            } else {
                distance_chart(&path, c, r)?;
            }
        }
        Ok(())
    })?;
    Ok(())
}
