//! What a drawn study answers (docs/physics.md section 14): for each combination of its listed
//! values (a group of `n_runs` consecutive cases), the quantiles of the distance, of `d_class`,
//! of the weighing error and of the comfort figures with their confidence intervals; the design
//! distance `d_p` of every OIML class at the study's probability `p`; the exceedance curves;
//! each quantile's convergence with the number of runs; and with a Saltelli design the Sobol
//! indices of the distance and of `d_class` for every drawn input.
//!
//! A case whose figure does not exist (a distance that never settles, a class never reached
//! within the search) counts as `+∞`: it is a crossing the distance does not serve. `d_p` is the
//! smallest distance of the search grid from which at least a fraction `p` of the crossings are
//! weighed within the class at every distance to the end of the search (the exceedance curve
//! has settled at or below `1 - p`), `+∞` if it never does. It does not decrease with `p`. It
//! is not the `p`-quantile of `d_class`, which asks each crossing to stay within its class from
//! `d` on and so, on a rough road whose errors never stop moving, grows with the search. Its two
//! intervals: from each distance's Wilson bounds, and from Clopper-Pearson bounds shared over
//! the grid's distances, which holds `d_p` with the stated confidence.
//!
//! References: docs/physics.md sections 9 and 14; `crate::uq` for the estimators.

use crate::run::CaseRow;
use crate::sim::weigh::{OIML_CLASSES, Scale, within_at};
use crate::study::{Case, Study};
use crate::uq::{Indices, Quantile, quantile, sobol_indices};

/// The probabilities of the quantiles reported.
pub const PROBABILITIES: [f64; 4] = [0.5, 0.9, 0.95, 0.99];
/// Confidence level of every interval.
pub const CONFIDENCE: f64 = 0.95;
/// Bootstrap resamples of the Sobol indices' intervals.
pub const RESAMPLES: usize = 500;

/// One output of a group's cases, sorted, with `+∞` for a case where it does not exist.
#[derive(Debug, Clone)]
pub struct Output {
    /// Column name of the summary.
    pub name: &'static str,
    /// The quantile at each of [`PROBABILITIES`] (and the study's `p`).
    pub quantiles: Vec<Quantile>,
    /// Each quantile against the number of runs: `(n, value)` at n = 2^k.
    pub convergence: Vec<(f64, Vec<(f64, f64)>)>,
}

/// `d_p` of one class.
#[derive(Debug, Clone)]
pub struct DesignDistance {
    pub class: &'static str,
    /// `d_p` with its interval from the pointwise Wilson bounds.
    pub quantile: Quantile,
    /// The interval from one-sided Clopper-Pearson bounds at `(1 - CONFIDENCE) / m` at each of
    /// the grid's `m` distances, which hold at every distance at once: it holds `d_p` with at
    /// least [`CONFIDENCE`] under independent draws (docs/physics.md section 14).
    pub band: (f64, f64),
}

/// The Sobol indices of one output for one input.
#[derive(Debug, Clone)]
pub struct SobolRow {
    pub output: &'static str,
    pub input: String,
    pub indices: Indices,
}

/// What one group of a drawn study answers.
#[derive(Debug, Clone)]
pub struct GroupResult {
    /// The group's listed values, such as `model default, bump type-B`.
    pub label: String,
    /// Cases in the group, and how many are not `ok`.
    pub n: usize,
    pub flagged: usize,
    pub outputs: Vec<Output>,
    /// `d_p` of every OIML class at the study's `p`.
    pub design: Vec<DesignDistance>,
    /// The fraction of crossings with some error beyond each class's limit at each of
    /// `distances` (a case without a weighing counts as beyond).
    pub distances: Vec<f64>,
    pub exceedance: Vec<(&'static str, Vec<f64>)>,
    /// Sobol indices, with a Saltelli design.
    pub sobol: Vec<SobolRow>,
    /// Why an output has no Sobol indices (a case where it does not exist).
    pub sobol_missing: Vec<String>,
}

/// What the analysis reads of one case: whether it was flagged, each of its figures (in the
/// order of [`figure_columns`], `None` where the case has none) and, with a scale, whether every
/// error is within each OIML class at each distance of the search grid
/// ([`crate::sim::weigh::WeighSummary::within`]'s bits). A whole run takes it from its rows;
/// `speedbump merge` takes the same from the shards' part files.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawnCase {
    pub flagged: bool,
    pub figures: Vec<Option<f64>>,
    pub within: Option<Vec<Vec<u64>>>,
}

impl DrawnCase {
    /// From a case's row.
    pub fn of(study: &Study, row: &CaseRow) -> Self {
        Self {
            flagged: row.outcome != crate::run::CaseOutcome::Ok,
            figures: figures(study).iter().map(|f| (f.of)(row)).collect(),
            within: row
                .result
                .as_ref()
                .and_then(|r| r.weighing.as_ref())
                .map(|w| w.within.clone()),
        }
    }
}

/// What the analysis reads of every case of a drawn study, in case order, kept column by
/// column: a flag and each figure a case, and the class verdicts of a study with a scale,
/// with nothing allocated a case but the verdicts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DrawnCases {
    flagged: Vec<bool>,
    /// `figures[i][case]`, in the order of [`figure_columns`].
    figures: Vec<Vec<Option<f64>>>,
    /// Each case's verdicts ([`DrawnCase::within`]); empty for a study without a scale.
    within: Vec<Option<Vec<Vec<u64>>>>,
}

impl DrawnCases {
    /// None yet, of a study with `study`'s figures.
    pub fn new(study: &Study) -> Self {
        Self {
            figures: vec![Vec::new(); figures(study).len()],
            ..Self::default()
        }
    }

    /// Room for `n` cases more.
    pub fn reserve(&mut self, n: usize) {
        self.flagged.reserve_exact(n);
        for f in &mut self.figures {
            f.reserve_exact(n);
        }
    }

    /// Adds the next case.
    pub fn push(&mut self, c: DrawnCase) {
        self.flagged.push(c.flagged);
        if self.figures.len() < c.figures.len() {
            self.figures
                .resize(c.figures.len(), vec![None; self.flagged.len() - 1]);
        }
        for (column, x) in self.figures.iter_mut().zip(c.figures) {
            column.push(x);
        }
        if c.within.is_some() || !self.within.is_empty() {
            self.within.resize(self.flagged.len() - 1, None);
            self.within.push(c.within);
        }
    }

    /// How many cases there are.
    pub fn len(&self) -> usize {
        self.flagged.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.flagged.is_empty()
    }

    /// Cases `range`, one group of the design's runs.
    fn group(&self, range: std::ops::Range<usize>) -> Group<'_> {
        Group { all: self, range }
    }
}

impl FromIterator<DrawnCase> for DrawnCases {
    fn from_iter<I: IntoIterator<Item = DrawnCase>>(iter: I) -> Self {
        let mut out = DrawnCases::default();
        for c in iter {
            out.push(c);
        }
        out
    }
}

/// The cases of one group of a drawn study (one listed combination's runs).
struct Group<'a> {
    all: &'a DrawnCases,
    range: std::ops::Range<usize>,
}

impl Group<'_> {
    fn len(&self) -> usize {
        self.range.len()
    }

    /// Figure `i` of each case.
    fn figure(&self, i: usize) -> &[Option<f64>] {
        &self.all.figures[i][self.range.clone()]
    }

    fn flagged(&self) -> usize {
        self.all.flagged[self.range.clone()]
            .iter()
            .filter(|f| **f)
            .count()
    }

    /// How many cases have every error within built-in class `class` at grid point `k`.
    fn within(&self, class: usize, k: usize) -> usize {
        self.range
            .clone()
            .filter(|&c| {
                let w = self.all.within.get(c).and_then(Option::as_ref);
                w.is_some_and(|w| within_at(w, class, k))
            })
            .count()
    }
}

/// The analysis of a drawn study's cases, in case order, `None` for a listed study. Its
/// groups are the design's runs of each listed combination, `n_runs` consecutive cases each;
/// `case(i)` is case `i` (only each group's first is asked for).
pub fn analyse_cases(
    study: &Study,
    case: &dyn Fn(usize) -> Case,
    drawn: &DrawnCases,
) -> Option<Vec<GroupResult>> {
    let d = study.drawn.as_ref()?;
    let n_runs = d.n_runs();
    Some(
        (0..drawn.len())
            .step_by(n_runs.max(1))
            .map(|start| {
                let group = drawn.group(start..(start + n_runs).min(drawn.len()));
                analyse_group(study, &case(start), &group)
            })
            .collect(),
    )
}

/// One figure whose quantiles are reported: its name, how a row gives it, and how it is read
/// back from the summary's columns.
struct Figure {
    name: &'static str,
    of: fn(&CaseRow) -> Option<f64>,
    read: Read,
}

/// How a figure is read back from the summary (`speedbump merge`).
#[derive(Debug, Clone, PartialEq)]
pub enum Read {
    /// One column, or its magnitude where `abs`.
    Column { name: &'static str, abs: bool },
    /// The largest magnitude over these columns where they are not empty (`None` where all
    /// are): the largest axle error of a crossing, whatever its vehicle's number of axles.
    LargestAbs(Vec<String>),
}

/// The figures whose quantiles are reported.
fn figures(study: &Study) -> Vec<Figure> {
    let mut out = vec![Figure {
        name: "required_distance_m",
        of: |r| r.result.as_ref()?.required_distance.clone().ok(),
        read: Read::Column {
            name: "required_distance_m",
            abs: false,
        },
    }];
    if study.settings.scale.is_some() {
        out.push(Figure {
            name: "d_class_m",
            of: |r| r.result.as_ref()?.weighing.as_ref()?.d_class,
            read: Read::Column {
                name: "d_class_m",
                abs: false,
            },
        });
        out.push(Figure {
            name: "abs_error_vehicle_pct",
            of: |r| {
                let e = r.result.as_ref()?.weighing.as_ref()?.error_vehicle;
                e.is_finite().then(|| 100.0 * e.abs())
            },
            read: Read::Column {
                name: "error_vehicle_pct",
                abs: true,
            },
        });
        let axles = study.vehicles.iter().map(|v| v.axles.len()).max();
        out.push(Figure {
            name: "abs_error_axle_max_pct",
            of: |r| {
                let w = r.result.as_ref()?.weighing.as_ref()?;
                largest_abs(w.error_axles.iter().map(|e| Some(100.0 * e)))
            },
            read: Read::LargestAbs(
                (1..=axles.unwrap_or(0))
                    .map(|i| format!("error_axle{i}_pct"))
                    .collect(),
            ),
        });
    }
    if study.comfort {
        out.push(Figure {
            name: "vdv_seat_ms175",
            of: |r| Some(r.result.as_ref()?.comfort.as_ref()?.vdv),
            read: Read::Column {
                name: "vdv_seat_ms175",
                abs: false,
            },
        });
        out.push(Figure {
            name: "mtvv_seat_ms2",
            of: |r| Some(r.result.as_ref()?.comfort.as_ref()?.mtvv),
            read: Read::Column {
                name: "mtvv_seat_ms2",
                abs: false,
            },
        });
    }
    out
}

/// How the figures of [`DrawnCase::figures`] are read back from the summary, in their order.
pub fn figure_columns(study: &Study) -> Vec<Read> {
    figures(study).into_iter().map(|f| f.read).collect()
}

/// The largest magnitude of the finite values given, `None` if there is none.
pub fn largest_abs(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    values
        .flatten()
        .filter(|x| x.is_finite())
        .map(f64::abs)
        .reduce(f64::max)
}

fn sorted(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v
}

/// The words that tell case `c`'s group of runs from the study's other groups: each listed
/// value the study has more than one of (the vehicle variant with its overrides, the load
/// state, the model, the speed), and the bump by its name, with its dimensions when another
/// bump has that name too (a swept height).
fn group_label(study: &Study, c: &Case) -> String {
    let mut parts = Vec::new();
    use crate::study::drawn::Target;
    if study.vehicles.len() > 1 && !study.draws(&Target::Vehicle) {
        let v = &study.vehicles[c.vehicle];
        let set = study.overrides_of(c.vehicle);
        parts.push(if set.is_empty() {
            format!("vehicle {}", v.name)
        } else {
            format!("vehicle {} ({})", v.name, set.join(", "))
        });
    }
    if study.loads.len() > 1 {
        parts.push(format!("load {}", study.loads[c.load].name));
    }
    if study.compares_models() {
        parts.push(format!("model {}", study.models[c.model].name));
    }
    let bump = &study.bumps[c.bump];
    let shared = study.bumps.iter().filter(|b| b.name == bump.name).count() > 1;
    parts.push(if shared {
        let (h, w) = (bump.profile.height(), bump.profile.width());
        format!("bump {} {:.0} × {:.0} mm", bump.name, h * 1e3, w * 1e3)
    } else {
        format!("bump {}", bump.name)
    });
    if study.speeds_kmh.len() > 1 && !study.draws(&Target::Speed) {
        parts.push(format!("{} km/h", c.speed_kmh));
    }
    parts.join(", ")
}

fn analyse_group(study: &Study, c: &Case, group: &Group<'_>) -> GroupResult {
    let d = study.drawn.as_ref().expect("a drawn study");
    let label = group_label(study, c);
    let mut probabilities = PROBABILITIES.to_vec();
    if !probabilities.contains(&d.p) {
        probabilities.push(d.p);
        probabilities.sort_by(f64::total_cmp);
    }
    let outputs = figures(study)
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let values: Vec<f64> = group
                .figure(i)
                .iter()
                .map(|x| x.unwrap_or(f64::INFINITY))
                .collect();
            output(f.name, &values, &probabilities)
        })
        .collect();
    let mut result = GroupResult {
        label,
        n: group.len(),
        flagged: group.flagged(),
        outputs,
        design: Vec::new(),
        distances: Vec::new(),
        exceedance: Vec::new(),
        sobol: Vec::new(),
        sobol_missing: Vec::new(),
    };
    if let Some(scale) = &study.settings.scale {
        weighing(&mut result, group, d.p, scale);
    }
    if d.is_saltelli() {
        sobol(study, &mut result, group);
    }
    result
}

/// An output's quantiles and their convergence over the first 2^k runs.
fn output(name: &'static str, values: &[f64], probabilities: &[f64]) -> Output {
    let mut sizes = Vec::new();
    let mut n = 16;
    while n < values.len() {
        sizes.push(n);
        n *= 2;
    }
    sizes.push(values.len());
    // Every prefix's quantiles read off it before the next is made from it, the last prefix
    // being every run: one sorted prefix held at a time, not all of them and a sorted copy of
    // the whole besides (some 24 MB at a million runs, for each output in turn).
    let mut convergence: Vec<(f64, Vec<(f64, f64)>)> =
        probabilities.iter().map(|&p| (p, Vec::new())).collect();
    let mut prefix = Vec::with_capacity(values.len());
    for &n in &sizes {
        let have = prefix.len();
        extend_sorted(&mut prefix, &values[have..n]);
        for (p, points) in &mut convergence {
            if let Some(q) = quantile(&prefix, *p, CONFIDENCE)
                && q.value.is_finite()
            {
                points.push((n as f64, q.value));
            }
        }
    }
    let quantiles = probabilities
        .iter()
        .filter_map(|&p| quantile(&prefix, p, CONFIDENCE))
        .collect();
    Output {
        name,
        quantiles,
        convergence,
    }
}

/// `sorted` (in `f64::total_cmp`'s order) with `more` merged in, in that order. The order is
/// total, so the result is the whole sorted anew, bit for bit: the runs added sorted on their
/// own and merged from the back into the room after `sorted`.
fn extend_sorted(sorted: &mut Vec<f64>, more: &[f64]) {
    let more = self::sorted(more.iter().copied());
    let mut i = sorted.len();
    sorted.resize(i + more.len(), 0.0);
    let mut j = more.len();
    for out in (0..sorted.len()).rev() {
        if j == 0 {
            break;
        }
        if i > 0 && sorted[i - 1].total_cmp(&more[j - 1]).is_gt() {
            i -= 1;
            sorted[out] = sorted[i];
        } else {
            j -= 1;
            sorted[out] = more[j];
        }
    }
}

/// `d_p` and the pointwise exceedance curve of every class: at each distance of the search
/// grid, the fraction of the crossings with some error beyond the class's limit there.
fn weighing(result: &mut GroupResult, group: &Group<'_>, p: f64, scale: &Scale) {
    // The grid every case's verdicts are on.
    result.distances = scale.grid();
    let n = group.len();
    for (k, (class, _)) in OIML_CLASSES.iter().enumerate() {
        let within: Vec<usize> = (0..result.distances.len())
            .map(|j| group.within(k, j))
            .collect();
        let quantile = design_distance(&result.distances, &within, n, p);
        let band = design_band(&result.distances, &within, n, p);
        result.design.push(DesignDistance {
            class,
            quantile,
            band,
        });
        let beyond = within
            .iter()
            .map(|w| (n - w) as f64 / n.max(1) as f64)
            .collect();
        result.exceedance.push((class, beyond));
    }
}

/// `d_p`: the smallest distance of the grid from which, at every distance to the end of the
/// search, at least a fraction `p` of the `n` crossings are weighed within the class
/// (`within[j]` of them at `distances[j]`); `+∞` if the fraction never stays at `p`. Its
/// interval takes the same rule with the fraction's Wilson score bounds at the confidence
/// level: `lo` where the upper bound first stays at `p`, `hi` where the lower bound does.
fn design_distance(distances: &[f64], within: &[usize], n: usize, p: f64) -> Quantile {
    let z = crate::uq::dist::phi_inv(0.5 + 0.5 * CONFIDENCE);
    let frac = |w: usize| w as f64 / n.max(1) as f64;
    Quantile {
        p,
        value: settled(distances, within, &|w| frac(w) >= p),
        lo: settled(distances, within, &|w| wilson(frac(w), n, z).1 >= p),
        hi: settled(distances, within, &|w| wilson(frac(w), n, z).0 >= p),
    }
}

/// The smallest of `distances` from which `holds(within[j])` at every later one, `+∞` if it
/// does not hold at the last.
fn settled(distances: &[f64], within: &[usize], holds: &dyn Fn(usize) -> bool) -> f64 {
    let mut first = f64::INFINITY;
    for j in (0..distances.len()).rev() {
        if !holds(within[j]) {
            break;
        }
        first = distances[j];
    }
    first
}

/// The interval of `d_p` from bounds that hold at every distance of the grid at once: the same
/// rule as [`design_distance`]'s with one-sided Clopper-Pearson bounds of the fraction at each
/// of the grid's `m` distances, each at level `(1 - CONFIDENCE) / m`. It holds `d_p` with at
/// least [`CONFIDENCE`] when the crossings are drawn independently (docs/physics.md section 14):
/// `lo` lies beyond `d_p` only if an upper bound falls below the true fraction at a distance
/// from `d_p` on, and `hi` before it only if a lower bound rises above the true fraction at a
/// distance where that is below `p`; the two kinds of failure are at different distances, one
/// side each, so that their chance is at most `m` times the level, `1 - CONFIDENCE`.
fn design_band(distances: &[f64], within: &[usize], n: usize, p: f64) -> (f64, f64) {
    let level = (1.0 - CONFIDENCE) / distances.len().max(1) as f64;
    (
        settled(distances, within, &|w| clopper_pearson(w, n, level).1 >= p),
        settled(distances, within, &|w| clopper_pearson(w, n, level).0 >= p),
    )
}

/// The one-sided Clopper-Pearson bounds of a proportion with `k` successes in `n` trials, each
/// at level `a`: the lower one is the fraction `f` at which `P(X >= k) = a` for
/// `X ~ Binomial(n, f)`, the upper one where `P(X <= k) = a`; the quantiles of the beta
/// distributions `Beta(k, n - k + 1)` at `a` and `Beta(k + 1, n - k)` at `1 - a` (Clopper and
/// Pearson, 1934).
fn clopper_pearson(k: usize, n: usize, a: f64) -> (f64, f64) {
    use statrs::distribution::{Beta, ContinuousCDF};
    let beta = |s: usize, f: usize, q: f64| {
        Beta::new(s as f64, f as f64).map_or(f64::NAN, |b| b.inverse_cdf(q))
    };
    let lo = if k == 0 { 0.0 } else { beta(k, n - k + 1, a) };
    let hi = if k >= n {
        1.0
    } else {
        beta(k + 1, n - k, 1.0 - a)
    };
    (lo, hi)
}

/// The Wilson score interval of a proportion `f` of `n` at the normal quantile `z`.
fn wilson(f: f64, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n = n as f64;
    let z2 = z * z;
    let centre = (f + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (f * (1.0 - f) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Sobol indices of the distance and of `d_class` for every drawn input.
fn sobol(study: &Study, result: &mut GroupResult, group: &Group<'_>) {
    let d = study.drawn.as_ref().expect("a drawn study");
    let dims = d.inputs.len();
    for (i, f) in figures(study).iter().enumerate().take(2) {
        let name = f.name;
        let y: Option<Vec<f64>> = group.figure(i).iter().copied().collect();
        let Some(y) = y else {
            result.sobol_missing.push(format!(
                "{name}: some cases have none (not settled, or the class not reached within the \
                 search), so its variance is not defined"
            ));
            continue;
        };
        match sobol_indices(&y, dims, RESAMPLES, CONFIDENCE, d.seed) {
            Ok(indices) => {
                for (inp, ix) in d.inputs.iter().zip(indices) {
                    result.sobol.push(SobolRow {
                        output: name,
                        input: inp.target.column(),
                        indices: ix,
                    });
                }
            }
            Err(e) => result.sobol_missing.push(format!("{name}: {e}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Wilson interval of 50 of 100 at z = 1.96: 0.5 ± 0.0962 (Wilson 1927; Agresti and
    /// Coull 1998, table 1's form), and its ends stay in [0, 1].
    /// Prefixes grown by merging are the prefixes sorted whole, bit for bit: ties, signed
    /// zeros and infinities (the cases without a figure) included, and an empty run added.
    #[test]
    fn a_prefix_grown_by_merging_is_the_prefix_sorted() {
        // A scrambled order (7919 is prime to 700), with ties, both zeros and infinities.
        let values: Vec<f64> = (0..700)
            .map(|k| match k % 11 {
                0 => f64::INFINITY,
                1 => -0.0,
                2 => 0.0,
                3 => 2.5,
                _ => ((k * 7919) % 700) as f64 / 17.0 - 12.0,
            })
            .collect();
        let mut grown = Vec::new();
        for n in [0, 16, 32, 33, 64, 128, 256, 512, 700, 700] {
            let have = grown.len();
            extend_sorted(&mut grown, &values[have..n]);
            let whole = sorted(values[..n].iter().copied());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&grown), bits(&whole), "first {n}");
        }
    }

    #[test]
    fn wilson_interval_matches_the_closed_form() {
        let (lo, hi) = wilson(0.5, 100, 1.96);
        assert!(
            (lo - 0.403_8).abs() < 1e-4 && (hi - 0.596_2).abs() < 1e-4,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson(1.0, 20, 1.96);
        assert!(hi == 1.0 && (lo - 0.838_9).abs() < 1e-4, "{lo}");
    }

    /// `P(X >= k)` for `X ~ Binomial(n, f)`, summed term by term in logarithms: the definition
    /// the Clopper-Pearson bounds invert, written apart from the beta quantiles.
    fn binomial_upper_tail(k: usize, n: usize, f: f64) -> f64 {
        let lg = statrs::function::gamma::ln_gamma;
        let ln_choose =
            |j: usize| lg(n as f64 + 1.0) - lg(j as f64 + 1.0) - lg((n - j) as f64 + 1.0);
        (k..=n)
            .map(|j| (ln_choose(j) + j as f64 * f.ln() + (n - j) as f64 * (1.0 - f).ln()).exp())
            .sum()
    }

    /// The bounds against their closed forms at no and at every success (`1 - a^(1/n)` and
    /// `a^(1/n)`), and elsewhere against the binomial tails they are defined by, from a few
    /// trials to a hundred thousand and from the 95 % level to a thousandth of it.
    #[test]
    fn clopper_pearson_bounds_invert_the_binomial_tails() {
        for (n, a) in [(10, 0.025), (512, 0.05 / 800.0), (100_000, 1e-5)] {
            let (lo, hi) = clopper_pearson(0, n, a);
            let closed = 1.0 - a.powf(1.0 / n as f64);
            assert!(
                lo == 0.0 && (hi - closed).abs() <= 1e-9 * closed,
                "{n}: {hi} {closed}"
            );
            let (lo, hi) = clopper_pearson(n, n, a);
            let closed = a.powf(1.0 / n as f64);
            assert!(
                hi == 1.0 && (lo - closed).abs() <= 1e-9,
                "{n}: {lo} {closed}"
            );
        }
        for (k, n, a) in [
            (3, 10, 0.025),
            (480, 512, 0.05 / 800.0),
            (500, 512, 0.05 / 800.0),
            (95_000, 100_000, 1e-5),
        ] {
            let (lo, hi) = clopper_pearson(k, n, a);
            assert!(0.0 < lo && lo < k as f64 / n as f64 && (k as f64 / n as f64) < hi);
            let at_lo = binomial_upper_tail(k, n, lo);
            let at_hi = 1.0 - binomial_upper_tail(k + 1, n, hi);
            // The level met to 0.01 % of itself: the sum above, in logarithms of factorials
            // near 10^6, carries no more digits than that at a hundred thousand trials.
            assert!(
                (at_lo / a - 1.0).abs() < 1e-4,
                "{k}/{n}: P(X >= k) = {at_lo}, not {a}"
            );
            assert!(
                (at_hi / a - 1.0).abs() < 1e-4,
                "{k}/{n}: P(X <= k) = {at_hi}, not {a}"
            );
        }
        // And against SciPy's beta quantiles (`scipy.stats.beta.ppf`, SciPy 1.x).
        for (k, n, a, lo, hi) in [
            (
                95_000,
                100_000,
                1e-5,
                0.946_999_285_760_875,
                0.952_888_310_959_332_2,
            ),
            (480, 512, 0.05 / 800.0, 0.886_496_398_153_543_9, f64::NAN),
            (500, 512, 0.05 / 800.0, f64::NAN, 0.994_177_876_717_964_5),
        ] {
            let got = clopper_pearson(k, n, a);
            for (g, w) in [(got.0, lo), (got.1, hi)] {
                assert!(
                    w.is_nan() || (g - w).abs() < 1e-12,
                    "{k}/{n}: {g} against {w}"
                );
            }
        }
    }

    /// The band's interval holds the true `d_p` in at least 95 % of repeated studies, here
    /// where the pointwise interval cannot: the true fraction within the class sits at exactly
    /// `p` over a long stretch before rising above it, so that `d_p` is the stretch's start and
    /// the pointwise upper bounds, each below `p` with some 2.5 % chance, fall below it
    /// somewhere in the stretch far more often than 5 % of the time. 400 studies of 200
    /// independent crossings, drawn from a seeded generator; a crossing's verdict at distance
    /// `d` is `u <= F(d)` for a uniform `u` of its own at each distance, so that every
    /// distance's count is binomial and the counts move from one distance to the next as a
    /// rough road's keep moving.
    #[test]
    fn the_band_holds_the_design_distance_where_the_pointwise_interval_does_not() {
        use rand::{Rng, SeedableRng};
        let (m, n, p) = (60, 200, 0.95);
        let d: Vec<f64> = (0..m).map(|j| 0.5 * j as f64).collect();
        // Below p to 5 m, at p from there to 25 m, then above it.
        let truth = |x: f64| match x {
            x if x < 5.0 => 0.5 + 0.08 * x,
            x if x < 25.0 => p,
            _ => 0.99,
        };
        let d_p = 5.0;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let (mut band_holds, mut pointwise_holds) = (0, 0);
        let reps = 400;
        for _ in 0..reps {
            let within: Vec<usize> = (d.iter())
                .map(|&x| (0..n).filter(|_| rng.random::<f64>() <= truth(x)).count())
                .collect();
            let (lo, hi) = design_band(&d, &within, n, p);
            band_holds += usize::from(lo <= d_p && d_p <= hi);
            let q = design_distance(&d, &within, n, p);
            pointwise_holds += usize::from(q.lo <= d_p && d_p <= q.hi);
        }
        let share = |k: usize| k as f64 / reps as f64;
        assert!(share(band_holds) >= 0.95, "band: {}", share(band_holds));
        assert!(
            share(pointwise_holds) < 0.9,
            "pointwise: {}",
            share(pointwise_holds)
        );
    }

    /// `d_p` is where the fraction weighed within the class settles at or above `p` for good,
    /// not its first visit there; never settling is `+∞`; a larger `p` never gives a shorter
    /// distance.
    #[test]
    fn design_distance_is_where_the_fraction_settles() {
        let d: Vec<f64> = (0..8).map(|k| k as f64).collect();
        let within = [10, 96, 90, 97, 98, 99, 99, 100];
        let q = design_distance(&d, &within, 100, 0.95);
        assert_eq!(q.value, 3.0);
        assert!(q.lo <= q.value && q.value <= q.hi);
        assert_eq!(design_distance(&d, &within, 100, 0.995).value, 7.0);
        assert_eq!(design_distance(&d, &[0; 8], 100, 0.5).value, f64::INFINITY);
        let mut last = 0.0;
        for p in [0.1, 0.5, 0.9, 0.95, 0.99, 1.0] {
            let v = design_distance(&d, &within, 100, p).value;
            assert!(v >= last, "{p}: {v} < {last}");
            last = v;
        }
    }
}
