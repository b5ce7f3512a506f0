//! What a drawn study writes beside its summary (docs/physics.md section 14): `quantiles.csv`
//! (`group, output, p, value, lo, hi`), `design.csv` (`group, class, p, d_p_m, lo_m, hi_m,
//! band_lo_m, band_hi_m`),
//! with a Saltelli design `sobol.csv` (`group, output, input, first, first_lo, first_hi, total,
//! total_lo, total_hi`); the charts of the exceedance curves, of each quantile's convergence and
//! of the Sobol indices; the report's section and the console's lines. `+∞` (a figure that does
//! not exist in enough cases) is written as `inf`.

use std::fmt::Write;
use std::path::Path;

use polars::prelude::{Column, DataFrame};

use super::charts::{self, Axes, Line, TornadoBar};
use super::{ReportError, table_error};
use crate::optimize::drawn::{CONFIDENCE, GroupResult};
use crate::study::Study;
use crate::study::drawn::{Drawn, Target};
use crate::uq::Law;

/// The drawn study's tables, by name.
pub fn drawn_tables(groups: &[GroupResult]) -> Result<Vec<(&'static str, DataFrame)>, ReportError> {
    let mut q: [Vec<f64>; 4] = Default::default();
    let (mut qg, mut qo) = (Vec::new(), Vec::new());
    for g in groups {
        for o in &g.outputs {
            for x in &o.quantiles {
                qg.push(g.label.clone());
                qo.push(o.name.to_string());
                for (col, v) in q.iter_mut().zip([x.p, x.value, x.lo, x.hi]) {
                    col.push(v);
                }
            }
        }
    }
    let [p, value, lo, hi] = q;
    let quantiles = DataFrame::new_infer_height(vec![
        Column::new("group".into(), qg),
        Column::new("output".into(), qo),
        Column::new("p".into(), p),
        Column::new("value".into(), value),
        Column::new("lo".into(), lo),
        Column::new("hi".into(), hi),
    ])
    .map_err(table_error("quantiles.csv"))?;
    let mut tables = vec![("quantiles", quantiles)];
    if groups.iter().any(|g| !g.design.is_empty()) {
        tables.push(("design", design_frame(groups)?));
    }
    if groups.iter().any(|g| !g.sobol.is_empty()) {
        tables.push(("sobol", sobol_frame(groups)?));
    }
    Ok(tables)
}

fn design_frame(groups: &[GroupResult]) -> Result<DataFrame, ReportError> {
    let (mut g_, mut c_) = (Vec::new(), Vec::new());
    let mut cols: [Vec<f64>; 6] = Default::default();
    for g in groups {
        for d in &g.design {
            g_.push(g.label.clone());
            c_.push(d.class.to_string());
            let q = &d.quantile;
            let values = [q.p, q.value, q.lo, q.hi, d.band.0, d.band.1];
            for (col, v) in cols.iter_mut().zip(values) {
                col.push(v);
            }
        }
    }
    let [p, d, lo, hi, band_lo, band_hi] = cols;
    DataFrame::new_infer_height(vec![
        Column::new("group".into(), g_),
        Column::new("class".into(), c_),
        Column::new("p".into(), p),
        Column::new("d_p_m".into(), d),
        Column::new("lo_m".into(), lo),
        Column::new("hi_m".into(), hi),
        Column::new("band_lo_m".into(), band_lo),
        Column::new("band_hi_m".into(), band_hi),
    ])
    .map_err(table_error("design.csv"))
}

fn sobol_frame(groups: &[GroupResult]) -> Result<DataFrame, ReportError> {
    let (mut g_, mut o_, mut i_) = (Vec::new(), Vec::new(), Vec::new());
    let mut cols: [Vec<f64>; 6] = Default::default();
    for g in groups {
        for s in &g.sobol {
            g_.push(g.label.clone());
            o_.push(s.output.to_string());
            i_.push(s.input.clone());
            let x = &s.indices;
            let values = [
                x.first, x.first_lo, x.first_hi, x.total, x.total_lo, x.total_hi,
            ];
            for (col, v) in cols.iter_mut().zip(values) {
                col.push(v);
            }
        }
    }
    let names = [
        "first", "first_lo", "first_hi", "total", "total_lo", "total_hi",
    ];
    let mut columns = vec![
        Column::new("group".into(), g_),
        Column::new("output".into(), o_),
        Column::new("input".into(), i_),
    ];
    columns.extend(
        names
            .iter()
            .zip(cols)
            .map(|(n, v)| Column::new((*n).into(), v)),
    );
    DataFrame::new_infer_height(columns).map_err(table_error("sobol.csv"))
}

/// `x` to 2 decimals, `∞` for infinity.
fn m(x: f64) -> String {
    if x.is_infinite() {
        "∞".into()
    } else {
        format!("{x:.2}")
    }
}

/// The charts of a drawn study into `dir/plots`: per group, the exceedance curves, the
/// convergence of each quantile of the distance, and the Sobol indices.
pub fn drawn_charts(dir: &Path, study: &Study, groups: &[GroupResult]) -> Result<(), ReportError> {
    for (k, g) in groups.iter().enumerate() {
        let tag = if groups.len() > 1 {
            format!("_{}", k + 1)
        } else {
            String::new()
        };
        let path = |name: &str| dir.join(format!("plots/{name}{tag}.png"));
        exceedance_chart(&path("exceedance"), study, g)?;
        convergence_chart(&path("convergence"), study, g)?;
        sobol_chart(&path("sobol"), study, g)?;
    }
    Ok(())
}

/// Each class's fraction of crossings weighed outside it, against the distance.
fn exceedance_chart(path: &Path, study: &Study, g: &GroupResult) -> Result<(), ReportError> {
    if g.exceedance.is_empty() {
        return Ok(());
    }
    let lines: Vec<Line> = g
        .exceedance
        .iter()
        .map(|(class, p)| Line {
            label: format!("class {class}"),
            points: g
                .distances
                .iter()
                .copied()
                .zip(p.iter().map(|x| 100.0 * x))
                .collect(),
            ..Line::default()
        })
        .collect();
    let title = format!(
        "{} ({}): crossings weighed outside each class at each distance",
        study.name, g.label
    );
    let axes = Axes {
        title: &title,
        x: "bump-to-scale distance d (m)",
        y: "P(some |error| > class limit) (%)",
    };
    charts::line_chart(path, &axes, &lines, &[], false)?;
    Ok(())
}

/// Each quantile of the first output (the distance) against the number of runs.
fn convergence_chart(path: &Path, study: &Study, g: &GroupResult) -> Result<(), ReportError> {
    let Some(o) = g.outputs.first() else {
        return Ok(());
    };
    let lines: Vec<Line> = o
        .convergence
        .iter()
        .map(|(p, pts)| Line {
            label: format!("P{:.0}", 100.0 * p),
            points: pts.clone(),
            ..Line::default()
        })
        .collect();
    let title = format!(
        "{} ({}): quantiles of {} against the runs",
        study.name, g.label, o.name
    );
    let axes = Axes {
        title: &title,
        x: "runs",
        y: "distance v·t_s (m)",
    };
    charts::line_chart(path, &axes, &lines, &[], false)?;
    Ok(())
}

/// The first-order and total Sobol indices of the distance, largest total on top.
fn sobol_chart(path: &Path, study: &Study, g: &GroupResult) -> Result<(), ReportError> {
    let mut bars: Vec<TornadoBar> = g
        .sobol
        .iter()
        .filter(|s| s.output == "required_distance_m")
        .map(|s| TornadoBar {
            label: s.input.clone(),
            // A first-order estimate of a null input can come out a round-off below 0.
            low: s.indices.first.max(0.0),
            high: s.indices.total.max(0.0),
            marked: false,
        })
        .collect();
    if bars.is_empty() {
        return Ok(());
    }
    bars.sort_by(|a, b| b.high.total_cmp(&a.high));
    let title = format!("{} ({}): Sobol indices of v·t_s", study.name, g.label);
    let axes = Axes {
        title: &title,
        x: "share of the variance of v·t_s",
        y: "",
    };
    charts::tornado_chart(
        path,
        &axes,
        &bars,
        ["first-order index S_i", "total index S_Ti"],
    )?;
    Ok(())
}

/// What an infinite `d_p` means, for the classes that have one: the fraction of crossings
/// within the class never stays at `p` to the end of the search; the most it reaches, and where.
fn unreached(s: &mut String, p: f64, g: &GroupResult) {
    let Some(end) = g.distances.last() else {
        return;
    };
    let most: Vec<String> = (g.design.iter())
        .filter(|x| x.quantile.value.is_infinite())
        .filter_map(|x| {
            let (_, beyond) = g.exceedance.iter().find(|(c, _)| *c == x.class)?;
            let (within, at) = (beyond.iter().zip(&g.distances))
                .map(|(b, d)| (1.0 - b, *d))
                .fold(
                    (f64::NEG_INFINITY, 0.0),
                    |m, c| if c.0 > m.0 { c } else { m },
                );
            Some(format!(
                "class {} at most {:.1} % (at {at:.2} m)",
                x.class,
                100.0 * within
            ))
        })
        .collect();
    if !most.is_empty() {
        let _ = writeln!(
            s,
            "\n∞: the fraction of crossings within the class does not stay at p = {p} or more \
             to the end of the search ({end:.2} m); the most it reaches: {}.",
            most.join(", ")
        );
    }
}

/// The report's section on a drawn study.
pub fn drawn_section(study: &Study, groups: &[GroupResult]) -> String {
    let d = study.drawn.as_ref().expect("a drawn study");
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## Drawn cases: the design distance and how sure it is\n"
    );
    let method = match d.method {
        crate::uq::Method::Sobol => "scrambled Sobol points",
        crate::uq::Method::Lhs => "a Latin hypercube",
    };
    let _ = writeln!(
        s,
        "{} runs per group from {method} (n = {}, seed {}), every input drawn independently:\n",
        d.n_runs(),
        d.n,
        d.seed
    );
    inputs_and_road(&mut s, study, d);
    for (k, g) in groups.iter().enumerate() {
        group_section(&mut s, d.p, g);
        let tag = if groups.len() > 1 {
            format!("_{}", k + 1)
        } else {
            String::new()
        };
        if !g.exceedance.is_empty() {
            let _ = writeln!(
                s,
                "\n![Crossings weighed outside each class at each distance](plots/exceedance{tag}.png)"
            );
        }
        let _ = writeln!(
            s,
            "\n![Quantiles of the distance against the number of runs](plots/convergence{tag}.png)"
        );
        if g.sobol.iter().any(|x| x.output == "required_distance_m") {
            let _ = writeln!(
                s,
                "\n![Sobol indices of the distance](plots/sobol{tag}.png)"
            );
        }
    }
    s.push('\n');
    s
}

/// The drawn inputs' laws and the road, one line each.
fn inputs_and_road(s: &mut String, study: &Study, d: &Drawn) {
    for inp in &d.inputs {
        let law = match (&inp.target, &inp.dist.law) {
            (Target::Vehicle, Law::Discrete { values, shares }) => {
                let total: f64 = shares.iter().sum();
                let each: Vec<String> = values
                    .iter()
                    .zip(shares)
                    .map(|(v, w)| {
                        let name = &study.vehicles[*v as usize].name;
                        format!("{name} {:.0} %", 100.0 * w / total)
                    })
                    .collect();
                format!("one of the vehicles: {}", each.join(", "))
            }
            _ => inp.dist.describe(),
        };
        let _ = writeln!(s, "- `{}`: {law}", inp.target.column());
    }
    if let Some(road) = &study.road {
        let gd = if d.draws(&Target::RoadGd) {
            "G_d(n0) drawn".to_string()
        } else {
            format!("G_d(n0) = {:.3e} m³", road.rough.gd_n0)
        };
        let realisation = if d.draws(&Target::RoadRealisation) {
            "the realisation drawn (`road_realisation`): runs that share it cross the same road"
        } else {
            "one realisation per case"
        };
        let _ = writeln!(
            s,
            "- road: ISO 8608, {gd}, w = {}, band {}–{} cycles/m, {} m before the bump; \
             {realisation}",
            road.rough.w, road.rough.band.0, road.rough.band.1, road.approach
        );
    }
}

/// One group's part of the section: its quantiles, `d_p` per class, and Sobol indices.
fn group_section(s: &mut String, p: f64, g: &GroupResult) {
    let conf = 100.0 * CONFIDENCE;
    let entered = ": they enter with their figures, docs/physics.md section 14";
    let note = if g.flagged > 0 { entered } else { "" };
    let _ = writeln!(
        s,
        "\n### {} ({} cases, {} flagged{note})\n",
        g.label, g.n, g.flagged
    );
    let _ = writeln!(
        s,
        "| output | p | value | {conf:.0} % interval |\n|---|---:|---:|---|"
    );
    for o in &g.outputs {
        for q in &o.quantiles {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} – {} |",
                o.name,
                q.p,
                m(q.value),
                m(q.lo),
                m(q.hi)
            );
        }
    }
    if !g.design.is_empty() {
        let _ = writeln!(
            s,
            "\nThe design distance d_p: from it on, at least p = {} of the crossings are weighed \
             within each OIML R134 class at every distance. Its pointwise interval comes from \
             the Wilson bounds of that fraction at each distance; the interval held at every \
             distance at once, from Clopper-Pearson bounds shared over the search's distances \
             (Bonferroni), holds d_p with at least {conf:.0} % confidence when the crossings are \
             drawn independently (and is expected to under Sobol or Latin hypercube points, \
             which spread more evenly): its upper end is a distance that serves p of the \
             crossings with that confidence, and more crossings bring it towards d_p.\n\n| class | \
             d_p (m) | {conf:.0} % interval, pointwise (m) | {conf:.0} % interval, at every \
             distance at once (m) |\n|---|---:|---|---|",
            p
        );
        for x in &g.design {
            let q = &x.quantile;
            let _ = writeln!(
                s,
                "| {} | {} | {} – {} | {} – {} |",
                x.class,
                m(q.value),
                m(q.lo),
                m(q.hi),
                m(x.band.0),
                m(x.band.1)
            );
        }
        unreached(s, p, g);
    }
    if !g.sobol.is_empty() {
        let _ = writeln!(
            s,
            "\nSobol indices (Saltelli sampling; first-order by Saltelli 2010, total by \
             Jansen 1999; {conf:.0} % bootstrap intervals):\n\n| output | input | first | \
             total |\n|---|---|---|---|"
        );
        for x in &g.sobol {
            let i = &x.indices;
            let _ = writeln!(
                s,
                "| {} | `{}` | {:.3} ({:.3} – {:.3}) | {:.3} ({:.3} – {:.3}) |",
                x.output, x.input, i.first, i.first_lo, i.first_hi, i.total, i.total_lo, i.total_hi
            );
        }
    }
    for why in &g.sobol_missing {
        let _ = writeln!(s, "\n- No Sobol indices of {why}.");
    }
}

/// The console's lines: per group the design distance of the study's class and the median and
/// P95 of the distance.
pub fn drawn_lines(study: &Study, groups: &[GroupResult]) -> Vec<String> {
    let class = study.settings.scale.as_ref().map(|s| s.class.clone());
    groups
        .iter()
        .map(|g| {
            let dist = g.outputs.first();
            let at = |p: f64| {
                dist.and_then(|o| o.quantiles.iter().find(|q| q.p == p))
                    .map_or("—".into(), |q| m(q.value))
            };
            let mut line = format!(
                "drawn ({}, {} cases): v·t_s median {} m, P95 {} m",
                g.label,
                g.n,
                at(0.5),
                at(0.95)
            );
            if let Some(x) = class
                .as_ref()
                .and_then(|c| g.design.iter().find(|d| d.class == c.as_str()))
            {
                let q = &x.quantile;
                if q.value.is_finite() {
                    let _ = write!(
                        line,
                        "; d_p at p = {} for class {}: {} m ({} – {} m; {} – {} m at every \
                         distance at once)",
                        q.p,
                        x.class,
                        m(q.value),
                        m(q.lo),
                        m(q.hi),
                        m(x.band.0),
                        m(x.band.1)
                    );
                } else {
                    let _ = write!(
                        line,
                        "; class {} holds for a fraction {} of the crossings at no distance of \
                         the search",
                        x.class, q.p
                    );
                    // The most accurate class that does hold, if any.
                    if let Some(y) = g.design.iter().find(|d| d.quantile.value.is_finite()) {
                        let q = &y.quantile;
                        let _ = write!(
                            line,
                            "; class {} from {} m ({} – {} m; {} – {} m at every distance at \
                             once)",
                            y.class,
                            m(q.value),
                            m(q.lo),
                            m(q.hi),
                            m(y.band.0),
                            m(y.band.1)
                        );
                    }
                }
            }
            line
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::drawn::DesignDistance;
    use crate::uq::quantile::Quantile;

    /// An infinite `d_p` is explained by the most the within-class fraction reaches, worked out
    /// here by hand: beyond the class at 60 %, 10 % and 30 % of the crossings at 1, 2 and 3 m
    /// is at most 90 % within, at 2 m; a finite `d_p` says nothing.
    #[test]
    fn an_infinite_design_distance_says_the_most_that_is_reached() {
        let q = |value: f64| Quantile {
            p: 0.95,
            value,
            lo: value,
            hi: value,
        };
        let g = GroupResult {
            label: String::new(),
            n: 10,
            flagged: 0,
            outputs: Vec::new(),
            design: vec![
                DesignDistance {
                    class: "1",
                    quantile: q(f64::INFINITY),
                    band: (f64::INFINITY, f64::INFINITY),
                },
                DesignDistance {
                    class: "2",
                    quantile: q(1.0),
                    band: (1.0, 1.0),
                },
            ],
            distances: vec![1.0, 2.0, 3.0],
            exceedance: vec![("1", vec![0.6, 0.1, 0.3]), ("2", vec![0.0, 0.0, 0.0])],
            sobol: Vec::new(),
            sobol_missing: Vec::new(),
        };
        let mut s = String::new();
        unreached(&mut s, 0.95, &g);
        assert!(s.contains("(3.00 m)"), "{s}");
        assert!(s.contains("class 1 at most 90.0 % (at 2.00 m)"), "{s}");
        assert!(!s.contains("class 2"), "{s}");
    }
}
