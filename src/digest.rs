//! What the charts, the report, the console and the decisions of a run read of its cases,
//! built case by case ([`Digest::add`]), so that a run need not hold its rows: a few numbers a
//! case (its place in the study, its outcome, its critical speed, its distances by both decay
//! criteria, the peaks the charts draw, its VDV and its `d_class` by each OIML class), the
//! rows that tables print in full (the first [`KEPT_FIRST`], those that kept time series, the
//! [`LONGEST`] valid cases needing the longest distance and the one needing the most), the
//! warnings' counts and first cases, the comfort ranking's worst per bump, and in a drawn study
//! what its analysis reads of each case ([`DrawnCase`]).
//!
//! A digest is the same whether it is built from every row at the end of a run or block by
//! block as the cases come: `add` takes the rows in case order, and every reduction keeps the
//! order's ties as a pass over all rows would.
//!
//! References: docs/physics.md section 8 (the summary's columns, of which this keeps a few).

use crate::model::Signal;
use crate::optimize::drawn::{DrawnCase, DrawnCases};
use crate::run::{CaseOutcome, CaseRow};
use crate::sim::weigh::OIML_CLASSES;
use crate::study::{Case, Study};

/// The rows kept whole from the start of a run: the console prints every row of a run of up to
/// this many cases, the report's tables up to `markdown::MAX_TABLE_ROWS`.
pub const KEPT_FIRST: usize = 200;
/// The valid cases needing the longest distance that are kept whole, for the report's summary
/// of a large run.
pub const LONGEST: usize = 20;
/// Most cases listed under each warning.
pub const MAX_LISTED: usize = 20;

/// Where a case is in its study, compactly: what [`Case`] holds but its speed (kept beside
/// it) and its draw (which a drawn study's case index gives).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Key {
    index: u32,
    vehicle: u32,
    load: u32,
    bump: u32,
    model: u16,
}

/// The cases of one kind of warning: how many, and the first [`MAX_LISTED`] with their reason.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Listing {
    pub count: usize,
    pub first: Vec<(usize, String)>,
}

impl Listing {
    fn push(&mut self, case: usize, why: impl FnOnce() -> String) {
        if self.first.len() < MAX_LISTED {
            self.first.push((case, why()));
        }
        self.count += 1;
    }
}

/// A bump's worst over its cases, for the comfort ranking: the largest distance (`None` once a
/// case has none), VDV and MTVV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BumpWorst {
    pub distance: Option<f64>,
    pub vdv: f64,
    pub mtvv: f64,
}

/// What a run keeps of its cases for everything but its tables (module docs).
#[derive(Debug, Clone)]
pub struct Digest {
    /// Draws of a drawn study's design (a case's draw is its index modulo this), 0 if listed.
    runs: usize,
    keys: Vec<Key>,
    speeds: Vec<f64>,
    outcomes: Vec<CaseOutcome>,
    /// Lowest critical speed of the case's paths, m/s; infinite without a result.
    critical: Vec<f64>,
    /// `v·t_s` by the study's decay criterion and by the other, m; NaN where none.
    distance: Vec<[f64; 2]>,
    /// VDV at the seat (comfort studies), NaN where none.
    vdv: Vec<f64>,
    /// Peak accelerations, [`PeakSlots::len`] a case in its order, NaN where none.
    peaks: Vec<f64>,
    slots: PeakSlots,
    /// Whether the study has a scale (and `d_class` is kept).
    scale: bool,
    /// `d_class` of the study's class, then of each OIML class (studies with a scale), m, NaN
    /// where not reached.
    d_class: Vec<f64>,
    first: Vec<CaseRow>,
    series: Vec<CaseRow>,
    longest: Vec<(f64, CaseRow)>,
    worst: Option<(f64, CaseRow)>,
    shortest: Option<f64>,
    flagged: Vec<(CaseOutcome, usize)>,
    warnings: [Listing; 4],
    airborne: Listing,
    unsettled: Vec<(String, usize, String)>,
    comfort: Vec<BumpWorst>,
    drawn: Option<DrawnCases>,
}

/// The outcomes the report warns of, in its order.
const WARNED: [CaseOutcome; 4] = [
    CaseOutcome::Jumps,
    CaseOutcome::LiftOff,
    CaseOutcome::NotSettled,
    CaseOutcome::Invalid,
];

impl Digest {
    /// An empty digest of `study`'s cases; `drawn` keeps what a drawn study's analysis reads.
    pub fn new(study: &Study, drawn: bool) -> Self {
        let worst = BumpWorst {
            distance: Some(f64::NEG_INFINITY),
            vdv: f64::NEG_INFINITY,
            mtvv: f64::NEG_INFINITY,
        };
        Self {
            runs: study.drawn.as_ref().map_or(0, |d| d.n_runs()),
            keys: Vec::new(),
            speeds: Vec::new(),
            outcomes: Vec::new(),
            critical: Vec::new(),
            distance: Vec::new(),
            vdv: Vec::new(),
            peaks: Vec::new(),
            slots: PeakSlots::of(study),
            scale: study.settings.scale.is_some(),
            d_class: Vec::new(),
            first: Vec::new(),
            series: Vec::new(),
            longest: Vec::new(),
            worst: None,
            shortest: None,
            flagged: Vec::new(),
            warnings: Default::default(),
            airborne: Listing::default(),
            unsettled: Vec::new(),
            comfort: if study.comfort {
                vec![worst; study.bumps.len()]
            } else {
                Vec::new()
            },
            drawn: (drawn && study.drawn.is_some()).then(|| DrawnCases::new(study)),
        }
    }

    /// Makes room for `n` more cases, so that a digest of a known number of cases holds no
    /// more than it needs.
    pub fn reserve(&mut self, n: usize) {
        self.keys.reserve_exact(n);
        self.speeds.reserve_exact(n);
        self.outcomes.reserve_exact(n);
        self.critical.reserve_exact(n);
        self.distance.reserve_exact(n);
        self.peaks.reserve_exact(n * self.slots.len());
        if !self.comfort.is_empty() {
            self.vdv.reserve_exact(n);
        }
        if self.scale {
            self.d_class.reserve_exact(n * (1 + OIML_CLASSES.len()));
        }
        if let Some(d) = &mut self.drawn {
            d.reserve(n);
        }
    }

    /// The digest of `rows`, every case of a run in case order.
    pub fn of(study: &Study, rows: &[CaseRow], drawn: bool) -> Self {
        let mut d = Self::new(study, drawn);
        d.reserve(rows.len());
        for r in rows {
            d.add(study, r);
        }
        d
    }

    /// Adds the next case's row.
    pub fn add(&mut self, study: &Study, r: &CaseRow) {
        let c = &r.case;
        let at = self.keys.len();
        let small = |x: usize| u32::try_from(x).expect("fewer than 2³² cases and variants");
        self.keys.push(Key {
            index: small(c.index),
            vehicle: small(c.vehicle),
            load: small(c.load),
            bump: small(c.bump),
            // The models are the study's `[[model]]` tables.
            model: u16::try_from(c.model).expect("fewer than 65 536 models"),
        });
        self.speeds.push(c.speed_kmh);
        self.outcomes.push(r.outcome);
        let res = r.result.as_ref();
        self.critical
            .push(res.map_or(f64::INFINITY, |c| c.critical_speed));
        let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
        let required = res.and_then(|c| c.required_distance.clone().ok());
        let other = res.and_then(|c| {
            c.distance_by(study.settings.decay.other(), study.settings.criterion)
                .ok()
        });
        self.distance.push([nan(required), nan(other)]);
        if study.comfort {
            self.vdv
                .push(nan(res.and_then(|c| c.comfort.as_ref()).map(|x| x.vdv)));
        }
        for k in 0..self.slots.len() {
            let s = self.slots.signal(k);
            self.peaks
                .push(nan(res.and_then(|c| c.signal(s)).map(|x| x.peak)));
        }
        if self.scale {
            let w = res.and_then(|c| c.weighing.as_ref());
            self.d_class.push(nan(w.and_then(|w| w.d_class)));
            for k in 0..OIML_CLASSES.len() {
                self.d_class
                    .push(nan(w.and_then(|w| w.d_class_all.get(k).copied().flatten())));
            }
        }
        if let Some(drawn) = &mut self.drawn {
            drawn.push(DrawnCase::of(study, r));
        }
        self.keep(at, r, required);
        self.tally(r, required);
    }

    /// Keeps the row whole where a table prints it.
    fn keep(&mut self, at: usize, r: &CaseRow, required: Option<f64>) {
        let has_series = r.result.as_ref().is_some_and(|c| {
            c.series.is_some() || c.weighing.as_ref().is_some_and(|w| w.curves.is_some())
        });
        if at < KEPT_FIRST {
            self.first.push(r.clone());
        } else if has_series {
            self.series.push(r.clone());
        }
        if r.outcome != CaseOutcome::Ok {
            return;
        }
        // The first of equal distances stays ahead, as a stable sort of every row keeps it; a
        // valid case without a distance sorts last.
        let d = required.unwrap_or(f64::NEG_INFINITY);
        let pos = self.longest.partition_point(|(x, _)| *x >= d);
        if pos < LONGEST {
            self.longest.insert(pos, (d, bare(r)));
            self.longest.truncate(LONGEST);
        }
        let Some(d) = required else { return };
        // The last of equal distances is the worst, as `Iterator::max_by` gives it.
        if self.worst.as_ref().is_none_or(|(w, _)| d >= *w) {
            self.worst = Some((d, bare(r)));
        }
        if self.shortest.is_none_or(|s| d < s) {
            self.shortest = Some(d);
        }
    }

    /// Counts the row's outcome, warnings, flights, unsettled signals and comfort.
    fn tally(&mut self, r: &CaseRow, required: Option<f64>) {
        if r.outcome != CaseOutcome::Ok {
            match self.flagged.iter_mut().find(|(o, _)| *o == r.outcome) {
                Some((_, n)) => *n += 1,
                None => self.flagged.push((r.outcome, 1)),
            }
        }
        if let Some(k) = WARNED.iter().position(|o| *o == r.outcome) {
            self.warnings[k].push(r.case.index, || r.reason.clone());
        }
        let Some(c) = &r.result else {
            if let Some(b) = self.comfort.get_mut(r.case.bump) {
                b.distance = None;
            }
            return;
        };
        let longest_flight = c
            .airborne
            .iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((axle, t)) = longest_flight.filter(|(_, t)| *t > 0.0) {
            self.airborne.push(r.case.index, || {
                format!(
                    "{} switches; longest airborne: axle {} for {t:.3} s",
                    c.switches,
                    axle + 1
                )
            });
        }
        for x in &c.signals {
            if let Err(e) = &x.decay {
                let name = x.signal.name();
                match self.unsettled.iter_mut().find(|(n, _, _)| *n == name) {
                    Some(entry) => entry.1 += 1,
                    None => self.unsettled.push((name, 1, e.reason.clone())),
                }
            }
        }
        if let Some(b) = self.comfort.get_mut(r.case.bump) {
            b.distance = match (b.distance, required) {
                (Some(a), Some(x)) => Some(a.max(x)),
                _ => None,
            };
            if let Some(m) = &c.comfort {
                b.vdv = b.vdv.max(m.vdv);
                b.mtvv = b.mtvv.max(m.mtvv);
            }
        }
    }

    /// How many cases were added.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether no case was added.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// Every case, in the order added.
    pub fn briefs(&self) -> impl Iterator<Item = Brief<'_>> {
        (0..self.len()).map(move |i| self.brief(i))
    }

    /// The `i`-th case added (`i < len()`).
    pub fn brief(&self, i: usize) -> Brief<'_> {
        assert!(i < self.len(), "case {i} of {}", self.len());
        Brief { d: self, i }
    }

    /// The first `n` rows, whole (at most [`KEPT_FIRST`]).
    pub fn first(&self, n: usize) -> &[CaseRow] {
        &self.first[..n.min(self.first.len())]
    }

    /// Every row kept whole but the longest ones: the first [`KEPT_FIRST`] and every later one
    /// that kept its time series, in case order.
    pub fn kept(&self) -> impl Iterator<Item = &CaseRow> {
        self.first.iter().chain(&self.series)
    }

    /// The valid cases needing the longest distance (at most [`LONGEST`]), longest first, the
    /// first of equal distances first; their time series are not kept.
    pub fn longest(&self) -> impl Iterator<Item = &CaseRow> {
        self.longest.iter().map(|(_, r)| r)
    }

    /// The shortest and the longest distance of the valid cases, and the case of the longest
    /// (the last of equal ones); `None` when no valid case gave a distance.
    pub fn valid_range(&self) -> Option<(f64, f64, Case)> {
        let (longest, row) = self.worst.as_ref()?;
        Some((self.shortest?, *longest, row.case))
    }

    /// How many cases are flagged (any outcome but `ok`).
    pub fn flagged(&self) -> usize {
        self.flagged.iter().map(|(_, n)| n).sum()
    }

    /// How many cases are flagged by each outcome, in the order the outcomes first appear.
    pub fn by_outcome(&self) -> &[(CaseOutcome, usize)] {
        &self.flagged
    }

    /// The cases of `outcome`: one of jumps, lift-off, not settled and invalid, the outcomes
    /// the report warns of.
    pub fn warned(&self, outcome: CaseOutcome) -> &Listing {
        let k = WARNED.iter().position(|o| *o == outcome);
        &self.warnings[k.expect("an outcome the report warns of")]
    }

    /// The cases whose wheels left the road, each with its switches and longest flight.
    pub fn airborne(&self) -> &Listing {
        &self.airborne
    }

    /// Signals that never settle: name, in how many cases, and the first case's reason.
    pub fn unsettled(&self) -> &[(String, usize, String)] {
        &self.unsettled
    }

    /// Each bump's worst over its cases (comfort studies; empty otherwise).
    pub fn comfort(&self) -> &[BumpWorst] {
        &self.comfort
    }

    /// What a drawn study's analysis reads of each case, when the digest keeps it.
    pub fn drawn(&self) -> Option<&DrawnCases> {
        self.drawn.as_ref()
    }
}

/// Where a case's peaks stand among its [`PeakSlots::len`]: the root body's bounce and pitch,
/// each axle (as many as the study's vehicle with most), then each further body's bounce and
/// pitch.
#[derive(Debug, Clone, Copy)]
struct PeakSlots {
    axles: usize,
    bodies: usize,
}

impl PeakSlots {
    fn of(study: &Study) -> Self {
        Self {
            axles: study.max_axles(),
            bodies: study.max_bodies().max(1),
        }
    }

    fn len(self) -> usize {
        2 + self.axles + 2 * (self.bodies - 1)
    }

    fn signal(self, k: usize) -> Signal {
        match k {
            0 => Signal::BodyAcc,
            1 => Signal::PitchAcc,
            i if i < 2 + self.axles => Signal::AxleAcc(i - 2),
            i => {
                let j = i - 2 - self.axles;
                let body = 1 + j / 2;
                if j.is_multiple_of(2) {
                    Signal::BodyAccOf(body)
                } else {
                    Signal::PitchAccOf(body)
                }
            }
        }
    }

    fn slot(self, s: Signal) -> Option<usize> {
        let further = |k: usize, pitch: usize| {
            (k >= 1 && k < self.bodies).then(|| 2 + self.axles + 2 * (k - 1) + pitch)
        };
        match s {
            Signal::BodyAcc => Some(0),
            Signal::PitchAcc => Some(1),
            Signal::AxleAcc(i) => (i < self.axles).then_some(2 + i),
            Signal::BodyAccOf(k) => further(k, 0),
            Signal::PitchAccOf(k) => further(k, 1),
            _ => None,
        }
    }
}

/// A copy of `r` without its time series and weighing curves.
fn bare(r: &CaseRow) -> CaseRow {
    let mut r = r.clone();
    if let Some(c) = &mut r.result {
        c.series = None;
        if let Some(w) = &mut c.weighing {
            w.curves = None;
        }
    }
    r
}

/// One case of a [`Digest`].
#[derive(Clone, Copy)]
pub struct Brief<'d> {
    d: &'d Digest,
    i: usize,
}

impl Brief<'_> {
    /// The case.
    pub fn case(&self) -> Case {
        let k = self.d.keys[self.i];
        let index = k.index as usize;
        Case {
            index,
            vehicle: k.vehicle as usize,
            load: k.load as usize,
            model: k.model as usize,
            bump: k.bump as usize,
            speed_kmh: self.d.speeds[self.i],
            draw: (self.d.runs > 0).then(|| index % self.d.runs),
        }
    }

    pub fn outcome(&self) -> CaseOutcome {
        self.d.outcomes[self.i]
    }

    /// Whether the outcome is not `ok`.
    pub fn flagged(&self) -> bool {
        self.outcome() != CaseOutcome::Ok
    }

    /// The lowest critical speed of the case's paths, m/s; infinite without a result.
    pub fn critical_speed(&self) -> f64 {
        self.d.critical[self.i]
    }

    /// `v·t_s` by the study's decay criterion (`required_distance`), m.
    pub fn distance(&self) -> Option<f64> {
        some(self.d.distance[self.i][0])
    }

    /// `v·t_s` by the other decay criterion, m.
    pub fn other_distance(&self) -> Option<f64> {
        some(self.d.distance[self.i][1])
    }

    /// VDV at the seat, m/s^1.75 (comfort studies).
    pub fn vdv(&self) -> Option<f64> {
        self.d.vdv.get(self.i).copied().and_then(some)
    }

    /// The peak of `s`: any body's bounce or pitch, or an axle's; `None` for other signals.
    pub fn peak(&self, s: Signal) -> Option<f64> {
        let k = self.d.slots.slot(s)?;
        some(self.d.peaks[self.i * self.d.slots.len() + k])
    }

    /// `d_class` of the study's class (studies with a scale), m.
    pub fn d_class(&self) -> Option<f64> {
        self.d_class_at(0)
    }

    /// `d_class` of OIML class `k` (studies with a scale), m.
    pub fn d_class_of(&self, k: usize) -> Option<f64> {
        self.d_class_at(1 + k)
    }

    fn d_class_at(&self, j: usize) -> Option<f64> {
        let stride = 1 + OIML_CLASSES.len();
        self.d
            .d_class
            .get(self.i * stride + j)
            .copied()
            .and_then(some)
    }
}

/// `x`, or `None` for NaN (the digest's mark of a missing value).
fn some(x: f64) -> Option<f64> {
    (!x.is_nan()).then_some(x)
}
