//! The short texts the command line prints around the tables: the [`Headline`] a study run
//! ends with (its cases, how many are flagged and why, the valid cases' range of distances and
//! the worst case), one line each for the decisions ([`decision_lines`]), and what `check` says
//! of a study file ([`check_text`]).
//!
//! Flagged cases' distances are not valid figures, so the range and the worst case are those of
//! the cases whose outcome is `ok`.
//!
//! References: docs/physics.md sections 6 (the required distance) and 8 (the outcomes).

use std::fmt;
use std::path::Path;

use super::optimization::critical_speeds;
use crate::digest::Digest;
use crate::pipeline::Run;
use crate::run::CaseOutcome;
use crate::study::{Case, Study};

/// One line on a run's rows, as `speedbump study` ends with it:
/// `70 cases, 0 flagged; valid cases need 6.92 to 13.85 m; worst: case 195 (...)`.
#[derive(Debug, Clone)]
pub struct Headline<'r> {
    study: &'r Study,
    /// How many cases were run.
    pub cases: usize,
    /// How many are flagged.
    pub flagged: usize,
    /// How many are flagged by each outcome, in the order the outcomes first appear.
    pub by_outcome: Vec<(CaseOutcome, usize)>,
    /// The valid cases' distances; `None` when no valid case gave one.
    pub valid: Option<ValidRange>,
}

/// The range of the valid cases' required distances.
#[derive(Debug, Clone, Copy)]
pub struct ValidRange {
    /// The shortest required distance, m.
    pub shortest_m: f64,
    /// The longest required distance, m.
    pub longest_m: f64,
    /// The case that needs the longest (the last of equals).
    pub worst: Case,
}

impl<'r> Headline<'r> {
    /// The headline of a run of `study`'s cases, from its digest.
    pub fn new(study: &'r Study, d: &Digest) -> Self {
        Self {
            study,
            cases: d.len(),
            flagged: d.flagged(),
            by_outcome: d.by_outcome().to_vec(),
            valid: d
                .valid_range()
                .map(|(shortest_m, longest_m, worst)| ValidRange {
                    shortest_m,
                    longest_m,
                    worst,
                }),
        }
    }
}

impl fmt::Display for Headline<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let flagged = if self.flagged == 0 {
            "0 flagged".to_string()
        } else {
            let detail: Vec<String> = self
                .by_outcome
                .iter()
                .map(|(o, n)| format!("{n} {}", o.as_str()))
                .collect();
            format!("{} flagged ({})", self.flagged, detail.join(", "))
        };
        let cases = super::markdown::count(self.cases, "case");
        let Some(valid) = &self.valid else {
            return write!(f, "{cases}, {flagged}; no case gave a distance");
        };
        let study = self.study;
        let worst = &valid.worst;
        write!(
            f,
            "{cases}, {flagged}; valid cases need {:.2} to {:.2} m; worst: case {} ({}, {}, \
             {}bump `{}`, {} km/h)",
            valid.shortest_m,
            valid.longest_m,
            worst.index,
            study.vehicles[worst.vehicle].name,
            study.loads[worst.load].name,
            model_words(study, worst),
            study.bumps[worst.bump].name,
            // A drawn speed has every digit; a listed one is shown as written.
            if worst.draw.is_some() {
                format!("{:.2}", worst.speed_kmh)
            } else {
                worst.speed_kmh.to_string()
            },
        )
    }
}

/// `model `name`, ` when the study compares models, else nothing.
fn model_words(study: &Study, c: &crate::study::Case) -> String {
    if study.compares_models() {
        format!("model `{}`, ", study.models[c.model].name)
    } else {
        String::new()
    }
}

/// The traffic's distance at the fastest speed when the run has a traffic mix, and one line each
/// for the optimum of the run's `[optimize]` and the parameter its distance
/// hangs on most of its `[sensitivity]`, when it has them.
pub fn decision_lines(run: &Run<'_>) -> Vec<String> {
    let mut lines = Vec::new();
    if let Some(needs) = &run.traffic {
        lines.extend(super::traffic::traffic_lines(run.study, needs));
    }
    if let Some(groups) = &run.drawn {
        lines.extend(super::drawn::drawn_lines(run.study, groups));
    }
    if let Some(r) = &run.design {
        let dims: Vec<String> = r
            .best
            .params
            .iter()
            .map(|x| format!("{:.1} mm", x * 1e3))
            .collect();
        let objective = run
            .study
            .optimize
            .as_ref()
            .and_then(|spec| super::optimization::objective_value(spec.objective, &r.best));
        lines.push(format!(
            "optimum: {} ({}worst distance {}, critical speed {}{}; {} evaluations)",
            dims.join(" × "),
            objective.map_or(String::new(), |v| format!("{v}, ")),
            r.best
                .distance
                .map_or("none".into(), |d| format!("{d:.2} m")),
            critical_speeds(&r.best),
            if r.best.violations.is_empty() {
                ""
            } else {
                ", infeasible"
            },
            r.evaluations
        ));
    }
    if let Some(r) = &run.sensitivity
        && let Some(top) = r.elasticities.first()
    {
        lines.push(format!(
            "sensitivity: largest elasticity of the distance: {} ({})",
            top.factor.name,
            top.distance.map_or("—".into(), |e| format!("{e:+.3}"))
        ));
    }
    lines
}

/// What `speedbump check` prints of `study`, read from `file`: that it is usable, the cases it
/// expands to and of what, and its overrides, models and kept time series when it has them.
/// Each line ends with a newline.
pub fn check_text(file: &Path, study: &Study) -> String {
    let mut s = format!(
        "{}: ok, {}\n",
        file.display(),
        super::markdown::case_count(study, study.n_cases())
    );
    if !study.params.is_empty() {
        s.push_str(&format!("overrides: {}\n", study.params.join(", ")));
    }
    if study.compares_models() {
        let names: Vec<&str> = study.models.iter().map(|m| m.name.as_str()).collect();
        s.push_str(&format!("models: {}\n", names.join(", ")));
    }
    match study.series_cases.len() {
        0 => {}
        1 => s.push_str(&format!(
            "time series kept for case {}\n",
            study.series_cases[0]
        )),
        n => s.push_str(&format!("time series kept for {n} cases\n")),
    }
    s
}
