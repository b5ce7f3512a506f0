//! Files, charts and report sections of an optimisation and of a sensitivity screening, written
//! into a results folder being staged: `optimize_history.csv`, `optimum.csv` and the
//! convergence chart; `sensitivity.csv`, `morris.csv` and the tornado chart.

use std::fmt::Write;
use std::path::Path;

use polars::prelude::*;

use super::charts::{self, Axes, Line, TornadoBar};
use super::output::WriteError;
use super::{ReportError, summary, table_error};
use crate::optimize::design::{Candidate, DesignResult};
use crate::optimize::sensitivity::{Elasticity, Sensitivity};
use crate::pipeline::Run;
use crate::study::Study;
use crate::study::spec::{DesignSpec, Objective};

/// `df` as CSV at `path`.
pub(super) fn write_csv(path: &Path, mut df: DataFrame) -> Result<(), ReportError> {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let bytes = summary::to_csv(&mut df).map_err(table_error(name))?;
    std::fs::write(path, bytes).map_err(WriteError::at(path))?;
    Ok(())
}

/// A table of `columns` (all of one height).
fn frame(what: &str, columns: Vec<Column>) -> Result<DataFrame, ReportError> {
    DataFrame::new_infer_height(columns).map_err(table_error(what))
}

fn dims(spec: &DesignSpec, p: &[f64]) -> String {
    spec.kind
        .dimensions()
        .iter()
        .zip(p)
        .map(|(n, x)| format!("{n} {:.1} mm", x * 1e3))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What the search minimises, in words.
fn objective_words(o: Objective) -> &'static str {
    match o {
        Objective::Distance => "the worst required distance",
        Objective::DClass => "the worst weighing-class distance",
        Objective::Vdv => "the worst vibration dose value at the seat",
    }
}

/// The objective's value at `e` in words, when the objective is not the distance itself
/// (which every candidate's description gives): the weighing-class distance, or the VDV.
pub fn objective_value(o: Objective, e: &Candidate) -> Option<String> {
    let value = e.objective.map_or("none".into(), |x| match o {
        Objective::Vdv => format!("{x:.3} m/s^1.75"),
        _ => format!("{x:.2} m"),
    });
    match o {
        Objective::Distance => None,
        Objective::DClass => Some(format!("worst weighing-class distance {value}")),
        Objective::Vdv => Some(format!("worst VDV at the seat {value}")),
    }
}

/// The bump's critical speed at `e`: one figure, or the lowest and the highest over the
/// vehicles when their tyres make them differ.
pub fn critical_speeds(e: &Candidate) -> String {
    if e.critical_speed_max_kmh == e.critical_speed_kmh {
        format!("{:.2} km/h", e.critical_speed_kmh)
    } else {
        format!(
            "{:.2} to {:.2} km/h over the vehicles",
            e.critical_speed_kmh, e.critical_speed_max_kmh
        )
    }
}

fn describe(spec: &DesignSpec, e: &Candidate) -> String {
    format!(
        "{}; {}critical speed {}; crossing at {} km/h; worst distance {}; peak body {:.3} m/s²{}{}{}",
        dims(spec, &e.params),
        objective_value(spec.objective, e).map_or(String::new(), |v| format!("{v}; ")),
        critical_speeds(e),
        e.crossing_kmh
            .iter()
            .map(|v| format!("{v:.2}"))
            .collect::<Vec<_>>()
            .join(", "),
        e.distance.map_or("none".into(), |d| format!("{d:.2} m")),
        e.peak_body_ms2,
        if e.lift_off { "; a tyre lifts off" } else { "" },
        if e.airborne_s > 0.0 {
            format!(" (airborne up to {:.3} s)", e.airborne_s)
        } else {
            String::new()
        },
        match (e.vdv_ms175, e.mtvv_ms2, e.seat_aw_peak_ms2) {
            (Some(v), Some(m), Some(p)) => format!(
                "; at the seat VDV {v:.3} m/s^1.75, MTVV {m:.3} m/s², peak weighted {p:.3} m/s²"
            ),
            _ => String::new(),
        },
    )
}

/// The optimisation's tables, each named by its file without `.csv`: `optimize_history` (the
/// convergence) and `optimum` (the optimum's full summary rows, when it was re-run).
pub fn design_tables(
    spec: &DesignSpec,
    r: &DesignResult,
) -> Result<Vec<(&'static str, DataFrame)>, ReportError> {
    let mut tables = vec![("optimize_history", history_frame(spec, r)?)];
    if let Some(at) = &r.optimum_rows {
        let df = summary::summary_frame(&at.study, &at.rows)
            .map_err(table_error("the optimum's summary"))?;
        tables.push(("optimum", df));
    }
    Ok(tables)
}

/// The screening's tables, each named by its file without `.csv`: `sensitivity` (the
/// elasticities) and `morris` (when the study asks for Morris screening).
pub fn sensitivity_tables(r: &Sensitivity) -> Result<Vec<(&'static str, DataFrame)>, ReportError> {
    let mut tables = vec![("sensitivity", elasticity_frame(r)?)];
    if !r.morris.is_empty() {
        tables.push(("morris", morris_frame(r)?));
    }
    Ok(tables)
}

/// Every decision table of a run, as [`design_tables`], [`sensitivity_tables`] and
/// `traffic::traffic_table` give them: what its results folder holds beside the summary, as
/// `<name>.csv`.
pub fn decision_tables(run: &Run<'_>) -> Result<Vec<(&'static str, DataFrame)>, ReportError> {
    let mut tables = Vec::new();
    if let (Some(spec), Some(r)) = (&run.study.optimize, &run.design) {
        tables.extend(design_tables(spec, r)?);
    }
    if let Some(r) = &run.sensitivity {
        tables.extend(sensitivity_tables(r)?);
    }
    if let Some(needs) = &run.traffic {
        tables.push(("traffic", super::traffic::traffic_table(run.study, needs)?));
    }
    if let Some(groups) = &run.drawn {
        tables.extend(super::drawn::drawn_tables(groups)?);
    }
    Ok(tables)
}

/// Writes `tables` into `dir` as `<name>.csv`.
fn write_tables(dir: &Path, tables: Vec<(&'static str, DataFrame)>) -> Result<(), ReportError> {
    for (name, df) in tables {
        write_csv(&dir.join(format!("{name}.csv")), df)?;
    }
    Ok(())
}

/// Writes `optimize_history.csv`, `optimum.csv` (the optimum's full summary rows) and
/// `plots/optimize_convergence.png` into `dir`; returns the report section.
pub fn design_outputs(
    dir: &Path,
    study: &Study,
    spec: &DesignSpec,
    r: &DesignResult,
) -> Result<String, ReportError> {
    write_tables(dir, design_tables(spec, r)?)?;
    convergence_chart(dir, study, r)?;
    Ok(design_section(spec, r))
}

/// The convergence history: iteration, best cost and the best point's dimensions.
fn history_frame(spec: &DesignSpec, r: &DesignResult) -> Result<DataFrame, ReportError> {
    let mut cols = vec![
        Column::new(
            "iteration".into(),
            r.history.iter().map(|h| h.iteration).collect::<Vec<_>>(),
        ),
        Column::new(
            "best_cost_m".into(),
            r.history.iter().map(|h| h.best_cost).collect::<Vec<_>>(),
        ),
    ];
    for (i, v) in spec.kind.dimensions().iter().enumerate() {
        let values: Vec<f64> = r
            .history
            .iter()
            .map(|h| h.best_params.get(i).copied().unwrap_or(f64::NAN))
            .collect();
        cols.push(Column::new(format!("{v}_m").into(), values));
    }
    frame("optimize_history.csv", cols)
}

fn convergence_chart(dir: &Path, study: &Study, r: &DesignResult) -> Result<(), ReportError> {
    let line = Line {
        label: "best cost so far (distance + penalties)".into(),
        points: r
            .history
            .iter()
            .map(|h| (h.iteration as f64, h.best_cost))
            .collect(),
        ..Line::default()
    };
    let title = format!("{}: optimisation convergence", study.name);
    let axes = Axes {
        title: &title,
        x: "iteration",
        y: "best cost (m)",
    };
    charts::line_chart(
        &dir.join("plots/optimize_convergence.png"),
        &axes,
        &[line],
        &[],
        false,
    )?;
    Ok(())
}

/// The report's optimisation section.
fn design_section(spec: &DesignSpec, r: &DesignResult) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Optimisation\n");
    let feasible = r.best.violations.is_empty();
    let _ = writeln!(
        s,
        "- Optimum: **{}**{}",
        describe(spec, &r.best),
        if feasible { "" } else { " — **infeasible**" }
    );
    for (name, amount) in &r.best.violations {
        let _ = writeln!(s, "  - violates {name} by {:.1} %", amount * 100.0);
    }
    let active = if r.active.is_empty() {
        "none".to_string()
    } else {
        r.active.join("; ")
    };
    let _ = writeln!(s, "- Active constraints: {active}");
    let _ = writeln!(
        s,
        "- Constraints are judged for every vehicle and load: no jump at each one's crossing \
         speeds against its own critical speed; enforcement by the highest critical speed, which \
         must be at most the scale's speed"
    );
    let _ = writeln!(s, "- Cost evaluations: {}", r.evaluations);
    if let Some(g) = &r.grid_best {
        let _ = writeln!(
            s,
            "- Best point of the study's own grid: {}",
            describe(spec, g)
        );
        if let (Some(a), Some(b)) = (r.best.objective, g.objective) {
            let unit = match spec.objective {
                Objective::Vdv => "m/s^1.75",
                Objective::Distance | Objective::DClass => "m",
            };
            let _ = writeln!(
                s,
                "- Optimum vs grid, by the objective ({}): {:+.3} {unit} ({:+.1} %)",
                objective_words(spec.objective),
                a - b,
                100.0 * (a - b) / b
            );
        }
    }
    if let Some(free) = &r.without_comfort {
        let _ = writeln!(
            s,
            "- Without the ride-comfort limits the optimum would be: {}",
            describe(spec, free)
        );
        if let (Some(a), Some(b)) = (r.best.distance, free.distance) {
            let _ = writeln!(
                s,
                "- What the comfort limits cost: {:+.2} m of approach ({:+.1} %)",
                a - b,
                100.0 * (a - b) / b
            );
        }
    }
    let _ = writeln!(
        s,
        "- Distances by the {} criterion (docs/physics.md section 12)",
        spec.decay.name()
    );
    let _ = writeln!(
        s,
        "- Files: `optimum.csv` (the optimum's summary rows), `optimize_history.csv` (convergence)\n"
    );
    let _ = writeln!(s, "![Convergence](plots/optimize_convergence.png)\n");
    if let (Some(rb), Some(r)) = (&spec.robust, &r.robust) {
        robust_section(&mut s, spec, rb, r);
    }
    s
}

/// The robust optimum beside the nominal one: each one's nominal distance and its worst case
/// over the band and the tolerances.
fn robust_section(
    s: &mut String,
    spec: &DesignSpec,
    rb: &crate::study::spec::Robust,
    r: &crate::optimize::design::RobustResult,
) {
    let names = spec.kind.dimensions();
    let tolerances: Vec<String> = names
        .iter()
        .zip(&rb.tolerances)
        .filter(|(_, t)| **t > 0.0)
        .map(|(n, t)| format!("{n} ±{:.0} mm", t * 1e3))
        .collect();
    let _ = writeln!(s, "### Robust optimum\n");
    let _ = writeln!(
        s,
        "Each candidate judged by its worst distance over a band of ±{:.0} % about each crossing \
         speed ({} speeds) and over {} (as built and as worn); the constraints stay on the \
         nominal design. {} cost evaluations.\n",
        rb.speed_band * 100.0,
        rb.speed_points,
        if tolerances.is_empty() {
            "the nominal dimensions".to_string()
        } else {
            tolerances.join(", ")
        },
        r.evaluations
    );
    let m = |x: Option<f64>| x.map_or("—".into(), |d| format!("{d:.2}"));
    let _ = writeln!(
        s,
        "| design | dimensions | nominal distance (m) | worst over the band (m) |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|");
    let _ = writeln!(
        s,
        "| nominal optimum | {} | {} | {} |",
        dims(spec, &r.nominal_worst.params),
        m(r.nominal_objective),
        m(r.nominal_worst.robust_distance)
    );
    let _ = writeln!(
        s,
        "| robust optimum | {} | {} | {} |",
        dims(spec, &r.best.params),
        m(r.best_nominal.objective),
        m(r.best.robust_distance)
    );
    if r.nominal_is_robust {
        let _ = writeln!(
            s,
            "\nThe robust search found no point whose worst case beats the nominal optimum's: \
             the nominal optimum is robust too."
        );
    }
    for (name, amount) in &r.best.violations {
        let _ = writeln!(
            s,
            "- the robust optimum violates {name} by {:.1} %",
            amount * 100.0
        );
    }
    let _ = writeln!(s);
}

/// Writes `sensitivity.csv` (and `morris.csv`) and `plots/sensitivity_tornado.png` into `dir`;
/// returns the report section.
pub fn sensitivity_outputs(
    dir: &Path,
    study: &Study,
    step: f64,
    case: usize,
    r: &Sensitivity,
) -> Result<String, ReportError> {
    write_tables(dir, sensitivity_tables(r)?)?;
    tornado(dir, study, step, case, r)?;
    let mut s = elasticity_section(step, case, r);
    if !r.morris.is_empty() {
        morris_section(&mut s, step, r);
    }
    Ok(s)
}

/// One row per factor: its base value, the elasticities, the distances at `±δ`.
fn elasticity_frame(r: &Sensitivity) -> Result<DataFrame, ReportError> {
    let e = &r.elasticities;
    let mut cols = vec![
        Column::new(
            "parameter".into(),
            e.iter().map(|x| x.factor.name.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "base".into(),
            e.iter().map(|x| x.factor.base).collect::<Vec<_>>(),
        ),
        Column::new(
            "elasticity_distance".into(),
            e.iter().map(|x| x.distance).collect::<Vec<_>>(),
        ),
        Column::new(
            "elasticity_distance_half_step".into(),
            e.iter().map(|x| x.distance_half).collect::<Vec<_>>(),
        ),
        Column::new(
            "smooth".into(),
            e.iter().map(|x| x.smooth).collect::<Vec<_>>(),
        ),
    ];
    for (k, name) in r.peak_names.iter().enumerate() {
        cols.push(Column::new(
            format!("elasticity_peak_{name}").into(),
            e.iter()
                .map(|x| x.peaks.get(k).copied().flatten())
                .collect::<Vec<_>>(),
        ));
    }
    cols.push(Column::new(
        "distance_minus_m".into(),
        e.iter().map(|x| x.minus.distance).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "distance_plus_m".into(),
        e.iter().map(|x| x.plus.distance).collect::<Vec<_>>(),
    ));
    frame("sensitivity.csv", cols)
}

/// One row per factor: μ* and σ of the distance's and the body peak's elementary effects.
fn morris_frame(r: &Sensitivity) -> Result<DataFrame, ReportError> {
    let m = &r.morris;
    let cols = vec![
        Column::new(
            "parameter".into(),
            m.iter().map(|x| x.factor.name.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "base".into(),
            m.iter().map(|x| x.factor.base).collect::<Vec<_>>(),
        ),
        Column::new(
            "distance_mu_star_m".into(),
            m.iter().map(|x| x.distance_mu_star).collect::<Vec<_>>(),
        ),
        Column::new(
            "distance_sigma_m".into(),
            m.iter().map(|x| x.distance_sigma).collect::<Vec<_>>(),
        ),
        Column::new(
            "body_mu_star_ms2".into(),
            m.iter().map(|x| x.body_mu_star).collect::<Vec<_>>(),
        ),
        Column::new(
            "body_sigma_ms2".into(),
            m.iter().map(|x| x.body_sigma).collect::<Vec<_>>(),
        ),
    ];
    frame("morris.csv", cols)
}

/// The change of the distance at `±δ` of the 15 factors it hangs on most.
fn tornado(
    dir: &Path,
    study: &Study,
    step: f64,
    case: usize,
    r: &Sensitivity,
) -> Result<(), ReportError> {
    let base_d = r.base.distance.unwrap_or(f64::NAN);
    let pct = |d: Option<f64>| d.map_or(0.0, |d| 100.0 * (d - base_d) / base_d);
    // The 15 largest |E| whatever their smoothness, so that a non-smooth parameter shows where
    // it would rank, marked.
    let mut ranked: Vec<&Elasticity> = r
        .elasticities
        .iter()
        .filter(|x| x.distance.is_some())
        .collect();
    ranked.sort_by(|a, b| {
        let m = |e: &Elasticity| e.distance.map_or(-1.0, f64::abs);
        m(b).total_cmp(&m(a))
    });
    let bars: Vec<TornadoBar> = ranked
        .into_iter()
        .take(15)
        .map(|x| {
            let marked = x.smooth == Some(false);
            let label = if marked {
                format!(
                    "{} ⚠ non-smooth: E {:+.2}, at ±δ/2 {:+.2}",
                    x.factor.name,
                    x.distance.unwrap_or(f64::NAN),
                    x.distance_half.unwrap_or(f64::NAN)
                )
            } else {
                x.factor.name.clone()
            };
            TornadoBar {
                label,
                low: pct(x.minus.distance),
                high: pct(x.plus.distance),
                marked,
            }
        })
        .collect();
    let title = format!(
        "{}: required distance ({} criterion), ±{:.0} % on each parameter (case {case})",
        study.name,
        r.decay.name(),
        step * 100.0
    );
    let axes = Axes {
        title: &title,
        x: "change of the required distance (%)",
        y: "",
    };
    charts::tornado_chart(
        &dir.join("plots/sensitivity_tornado.png"),
        &axes,
        &bars,
        ["parameter at -δ", "parameter at +δ"],
    )?;
    Ok(())
}

/// The report's sensitivity section: the elasticities and the tornado chart.
fn elasticity_section(step: f64, case: usize, r: &Sensitivity) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Sensitivity\n");
    let _ = writeln!(
        s,
        "Around case {case} (required distance {}, by the {} criterion), every parameter moved by \
         ±{:.0} %; elasticity = relative change of the output / relative change of the parameter \
         (central difference), ranked by its effect on the distance. Each distance elasticity is \
         also taken at ±{:.1} %: a parameter whose two values disagree is marked ⚠ non-smooth \
         (the distance moves in steps there, so neither value is its derivative) and listed \
         after the smooth ones. {} simulations.\n",
        r.base
            .distance
            .map_or("none".into(), |d| format!("{d:.2} m")),
        r.decay.name(),
        step * 100.0,
        step * 50.0,
        r.evaluations
    );
    let _ = write!(
        s,
        "| parameter | base | E(distance) | E(distance), ±δ/2 | smooth |"
    );
    for n in &r.peak_names {
        let _ = write!(s, " E(peak {n}) |");
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "|---|---:|---:|---:|---|{}",
        "---:|".repeat(r.peak_names.len())
    );
    let f = |v: Option<f64>| v.map_or("—".into(), |x| format!("{x:+.3}"));
    for x in &r.elasticities {
        let smooth = match x.smooth {
            Some(true) => "yes",
            Some(false) => "⚠ non-smooth",
            None => "—",
        };
        let _ = write!(
            s,
            "| `{}` | {} | {} | {} | {smooth} |",
            x.factor.name,
            x.factor.base,
            f(x.distance),
            f(x.distance_half)
        );
        for p in &x.peaks {
            let _ = write!(s, " {} |", f(*p));
        }
        let _ = writeln!(s);
    }
    let blank: Vec<String> = r
        .elasticities
        .iter()
        .filter(|x| x.distance.is_none())
        .map(|x| format!("`{}`", x.factor.name))
        .collect();
    if !blank.is_empty() {
        let _ = writeln!(
            s,
            "\n—: no elasticity of the distance for {}: at ±δ the case gives no distance (the \
             moved vehicle cannot stand, or its signal never settles), so no difference can be \
             taken.",
            blank.join(", ")
        );
    }
    if !r.skipped.is_empty() {
        let _ = writeln!(s, "\nLeft out: {}.", r.skipped.join("; "));
    }
    let _ = writeln!(s, "\n![Tornado](plots/sensitivity_tornado.png)\n");
    s
}

/// The Morris table, after the elasticities.
fn morris_section(s: &mut String, step: f64, r: &Sensitivity) {
    let _ = writeln!(
        s,
        "Morris screening (elementary effects over each parameter's ±{:.0} % range, distances by \
         the {} criterion):\n",
        step * 100.0,
        r.decay.name()
    );
    let _ = writeln!(
        s,
        "| parameter | μ* distance (m) | σ distance (m) | μ* body (m/s²) | σ body (m/s²) |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|");
    for m in &r.morris {
        let _ = writeln!(
            s,
            "| `{}` | {:.3} | {:.3} | {:.4} | {:.4} |",
            m.factor.name, m.distance_mu_star, m.distance_sigma, m.body_mu_star, m.body_sigma
        );
    }
    let _ = writeln!(s);
}
