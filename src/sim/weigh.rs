//! Weighing at the scale: how wrong the scale reads at a distance `d` past the bump, and the
//! shortest distance at which an accuracy class still holds.
//!
//! The platform has length `L_p`; its near edge is `d` past the bump's leading edge, so axle i is
//! on it while `d <= v·t - x_i <= d + L_p`. The weighed load `Ŵ_i(d)` is the mean of the axle's
//! total tyre force over that window, divided by g (the estimator; the mean is the one built in).
//! The errors are `(Ŵ - W)/W` for each axle, each axle group (the axles of a walking beam) and
//! the vehicle (all axles), against the static loads. Every distance comes from one simulation:
//! the window means are differences of a prefix integral of the force series (trapezoidal, with
//! the window ends interpolated linearly), not a run per distance, and the errors at any one
//! distance (the planned one, `v·t_s`) are taken there exactly. Before the first sample the
//! truck stands on level road at its static loads.
//!
//! `d_class` is the smallest `d` of the search grid such that every error stays within the
//! class's maximum permissible error at every distance from `d` to the end of the range,
//! between the grid points too: the error oscillates with the distance (the tandem's ringing has
//! a wavelength of a few decimetres), and a check at the grid points alone is optimistic. As the
//! platform moves by `δd`, axle i's window mean changes at `dŴ_i/dd = (F_i(t_b) - F_i(t_a))/L_p`,
//! bounded on a grid interval by the force's spread over the times its window's two ends sweep;
//! an error that is `a` and `b` at an interval's ends and changes at most at `R` stays below
//! `(|a| + |b| + R·δd)/2`. Where that bound does not prove the class, the interval is halved
//! (down to a micrometre) and the errors evaluated exactly at the midpoint.
//!
//! The dynamic load coefficient of a tyre is `DLC = std(F)/mean(F)` over `0 <= t <= t_s`.
//!
//! References: docs/physics.md section 9; OIML R 134-1:2006, *Automatic instruments for weighing road
//! vehicles in motion*, table 2 (vehicle-mass MPE at initial verification); D. Cebon, *Handbook
//! of Vehicle-Road Interaction*, 1999 (the DLC).

/// OIML R 134-1 accuracy classes for the vehicle mass and their maximum permissible errors at
/// initial verification, as a fraction of the vehicle mass.
pub const OIML_CLASSES: [(&str, f64); 6] = [
    ("0.2", 0.0010),
    ("0.5", 0.0025),
    ("1", 0.0050),
    ("2", 0.0100),
    ("5", 0.0250),
    ("10", 0.0500),
];

/// The MPE of a class by name, or `None`.
pub fn class_mpe(name: &str) -> Option<f64> {
    OIML_CLASSES.iter().find(|c| c.0 == name).map(|c| c.1)
}

/// The scale and the search for `d_class`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scale {
    /// Platform length `L_p`, m; > 0. Default 3.0 m (docs/physics.md section 9).
    pub platform: f64,
    /// Distances searched, `0, step, 2·step, ..., max`, m.
    pub d_max: f64,
    pub d_step: f64,
    /// The layout's bump-to-scale distance, m; `None`: each case's `v·t_s`.
    pub planned: Option<f64>,
    /// The accuracy class checked (an OIML R134 vehicle-mass class name).
    pub class: String,
    /// Limits for single axles and axle groups, as fractions; `None`: not checked.
    pub axle_limit: Option<f64>,
    pub group_limit: Option<f64>,
}

impl Scale {
    /// The search grid.
    pub fn grid(&self) -> Vec<f64> {
        let n = (self.d_max / self.d_step + 1e-9).floor() as usize;
        // Rounded to 1e-9 m so that grid distances print as written (7.05, not 7.050000000000001).
        (0..=n)
            .map(|k| (k as f64 * self.d_step * 1e9).round() / 1e9)
            .collect()
    }
}

/// Errors over the search grid, as fractions.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Weighing {
    pub d: Vec<f64>,
    /// `axle[i][k]`: axle i at `d[k]`.
    pub axle: Vec<Vec<f64>>,
    /// Axle groups: name, axles, errors.
    pub groups: Vec<(String, Vec<usize>, Vec<f64>)>,
    pub vehicle: Vec<f64>,
}

impl Weighing {
    /// Whether every error is within `lim` at each grid point, as bits (bit `k % 64` of word
    /// `k / 64` for point `k`).
    pub fn within(&self, lim: Limits) -> Vec<u64> {
        let mut bits = vec![0u64; self.d.len().div_ceil(64)];
        for k in (0..self.d.len()).filter(|&k| lim.admit_at(self, k)) {
            bits[k / 64] |= 1 << (k % 64);
        }
        bits
    }
}

/// The prefix integral of a sampled force and its evaluation at any time.
struct Integral<'a> {
    f: &'a [f64],
    t0: f64,
    dt: f64,
    /// Static load before the first sample.
    before: f64,
    prefix: Vec<f64>,
}

impl<'a> Integral<'a> {
    fn new(f: &'a [f64], t0: f64, dt: f64, before: f64) -> Self {
        let mut prefix = Vec::with_capacity(f.len());
        let mut acc = 0.0;
        prefix.push(0.0);
        for k in 1..f.len() {
            acc += 0.5 * (f[k - 1] + f[k]) * dt;
            prefix.push(acc);
        }
        Self {
            f,
            t0,
            dt,
            before,
            prefix,
        }
    }

    /// `∫_{t0}^{t} F`, negative before t0 (static load there); past the last sample the force
    /// is held at its last value (the caller simulates far enough that this is never used).
    fn at(&self, t: f64) -> f64 {
        if t <= self.t0 {
            return (t - self.t0) * self.before;
        }
        let last = self.f.len() - 1;
        let u = (t - self.t0) / self.dt;
        let k = (u.floor() as usize).min(last);
        if k == last {
            return self.prefix[last] + (t - (self.t0 + last as f64 * self.dt)) * self.f[last];
        }
        let frac = u - k as f64;
        let fk = self.f[k];
        let ft = fk + (self.f[k + 1] - fk) * frac;
        self.prefix[k] + 0.5 * (fk + ft) * frac * self.dt
    }

    fn mean(&self, ta: f64, tb: f64) -> f64 {
        (self.at(tb) - self.at(ta)) / (tb - ta)
    }

    /// The force at `t`: the static load before the first sample, linear between samples,
    /// held after the last.
    fn value(&self, t: f64) -> f64 {
        if t <= self.t0 {
            return self.before;
        }
        let last = self.f.len() - 1;
        let u = (t - self.t0) / self.dt;
        let k = (u.floor() as usize).min(last);
        if k == last {
            return self.f[last];
        }
        self.f[k] + (self.f[k + 1] - self.f[k]) * (u - k as f64)
    }

    /// The smallest and largest force over `[ta, tb]` (the force is linear between samples, so
    /// its extremes there are at the samples inside and the interval's ends).
    fn range(&self, ta: f64, tb: f64) -> (f64, f64) {
        let (a, b) = (self.value(ta), self.value(tb));
        let (mut lo, mut hi) = (a.min(b), a.max(b));
        let n = self.f.len();
        let first = ((ta - self.t0) / self.dt).ceil().max(0.0) as usize;
        let last = ((tb - self.t0) / self.dt).floor();
        if last >= 0.0 {
            let last = (last as usize + 1).min(n);
            for f in &self.f[first.min(last)..last] {
                lo = lo.min(*f);
                hi = hi.max(*f);
            }
        }
        (lo, hi)
    }
}

/// The total tyre force of every axle, `force[i][k]` at `t0 + k·dt` (N, s).
#[derive(Debug, Clone, Copy)]
pub struct Forces<'a> {
    pub force: &'a [Vec<f64>],
    pub t0: f64,
    pub dt: f64,
}

/// Every error of a case at any distance, from the prefix integrals of its tyre forces.
pub struct Weigher<'a> {
    integrals: Vec<Integral<'a>>,
    x: Vec<f64>,
    speed: f64,
    w: Vec<f64>,
    groups: Vec<(String, Vec<usize>)>,
    platform: f64,
    /// [`Weigher::rates`] of every interval asked for, by its ends' bits: each class's search
    /// for `d_class` walks the same intervals, and the rates do not depend on the class.
    rates: std::cell::RefCell<std::collections::HashMap<(u64, u64), Vec<f64>>>,
}

/// The signed errors at one distance, as fractions.
#[derive(Debug, Clone, PartialEq)]
pub struct Errors {
    pub axles: Vec<f64>,
    /// One per axle group, in the order of the groups.
    pub groups: Vec<f64>,
    pub vehicle: f64,
}

/// Which errors a class bounds, and by how much (fractions): the vehicle's always, the axles'
/// and groups' when the study sets limits for them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub vehicle: f64,
    pub axle: Option<f64>,
    pub group: Option<f64>,
}

impl Limits {
    /// Whether every error of grid point `k` of `w` is within the limits.
    fn admit_at(&self, w: &Weighing, k: usize) -> bool {
        w.vehicle[k].abs() <= self.vehicle
            && self
                .axle
                .is_none_or(|l| w.axle.iter().all(|a| a[k].abs() <= l))
            && self
                .group
                .is_none_or(|l| w.groups.iter().all(|g| g.2[k].abs() <= l))
    }

    fn admit(&self, e: &Errors) -> bool {
        e.vehicle.abs() <= self.vehicle
            && self
                .axle
                .is_none_or(|l| e.axles.iter().all(|a| a.abs() <= l))
            && self
                .group
                .is_none_or(|l| e.groups.iter().all(|g| g.abs() <= l))
    }
}

impl<'a> Weigher<'a> {
    /// `x` are the axle positions (m), `w` the static tyre loads (N), `groups` the axle groups
    /// by name; the forces from `forces`, the platform from `scale`.
    pub fn new(
        forces: Forces<'a>,
        x: &[f64],
        speed: f64,
        w: &[f64],
        groups: &[(String, Vec<usize>)],
        scale: &Scale,
    ) -> Self {
        let Forces { force, t0, dt } = forces;
        Self {
            integrals: force
                .iter()
                .zip(w)
                .map(|(f, wi)| Integral::new(f, t0, dt, *wi))
                .collect(),
            x: x.to_vec(),
            speed,
            w: w.to_vec(),
            groups: groups.to_vec(),
            platform: scale.platform,
            rates: Default::default(),
        }
    }

    /// When axle i's window on the platform at distance `d` opens and closes, s.
    fn window(&self, i: usize, d: f64) -> (f64, f64) {
        (
            (d + self.x[i]) / self.speed,
            (d + self.platform + self.x[i]) / self.speed,
        )
    }

    /// Every error at distance `d`, exactly: the window means from the prefix integrals.
    pub fn errors_at(&self, d: f64) -> Errors {
        let weighed: Vec<f64> = (0..self.x.len())
            .map(|i| {
                let (ta, tb) = self.window(i, d);
                self.integrals[i].mean(ta, tb)
            })
            .collect();
        let rel = |sum: f64, stat: f64| (sum - stat) / stat;
        Errors {
            axles: weighed
                .iter()
                .zip(&self.w)
                .map(|(m, wi)| (m - wi) / wi)
                .collect(),
            groups: self
                .groups
                .iter()
                .map(|(_, ax)| {
                    let sum: f64 = ax.iter().map(|i| weighed[*i]).sum();
                    rel(sum, ax.iter().map(|i| self.w[*i]).sum())
                })
                .collect(),
            vehicle: rel(weighed.iter().sum(), self.w.iter().sum()),
        }
    }

    /// The errors over the search grid of `scale`.
    pub fn curves(&self, scale: &Scale) -> Weighing {
        let d = scale.grid();
        let at: Vec<Errors> = d.iter().map(|dk| self.errors_at(*dk)).collect();
        Weighing {
            axle: (0..self.x.len())
                .map(|i| at.iter().map(|e| e.axles[i]).collect())
                .collect(),
            groups: self
                .groups
                .iter()
                .enumerate()
                .map(|(g, (name, ax))| {
                    let e = at.iter().map(|e| e.groups[g]).collect();
                    (name.clone(), ax.clone(), e)
                })
                .collect(),
            vehicle: at.iter().map(|e| e.vehicle).collect(),
            d,
        }
    }

    /// How fast each axle's weighed load can change with the distance over `[lo, hi]`, N/m:
    /// `dŴ_i/dd = (F_i(t_b) - F_i(t_a))/L_p`, at most the spread of the force between the
    /// window's two ends as they sweep their time intervals.
    fn rates(&self, lo: f64, hi: f64) -> Vec<f64> {
        let key = (lo.to_bits(), hi.to_bits());
        if let Some(r) = self.rates.borrow().get(&key) {
            return r.clone();
        }
        let r = self.rates_of(lo, hi);
        self.rates.borrow_mut().insert(key, r.clone());
        r
    }

    /// [`Weigher::rates`], computed.
    fn rates_of(&self, lo: f64, hi: f64) -> Vec<f64> {
        (0..self.x.len())
            .map(|i| {
                let ((a0, b0), (a1, b1)) = (self.window(i, lo), self.window(i, hi));
                let (fa_lo, fa_hi) = self.integrals[i].range(a0, a1);
                let (fb_lo, fb_hi) = self.integrals[i].range(b0, b1);
                (fb_hi - fa_lo).max(fa_hi - fb_lo).abs() / self.platform
            })
            .collect()
    }

    /// Whether every bounded error stays within its limit at every distance of `[lo, hi]`,
    /// given the errors at its ends: an error of rate at most `R` that is `a` and `b` at the ends
    /// stays below `(|a| + |b| + R·(hi - lo))/2`. Where that does not prove it, the interval is
    /// halved, down to a micrometre, below which it counts as failing (a safe answer).
    fn holds(&self, lo: f64, hi: f64, ends: (&Errors, &Errors), lim: Limits) -> bool {
        let (a, b) = ends;
        if !lim.admit(a) || !lim.admit(b) {
            return false;
        }
        let rates = self.rates(lo, hi);
        let len = hi - lo;
        let under =
            |x: f64, y: f64, rate: f64, limit: f64| 0.5 * (x.abs() + y.abs() + rate * len) <= limit;
        let total: f64 = self.w.iter().sum();
        let vehicle = under(
            a.vehicle,
            b.vehicle,
            rates.iter().sum::<f64>() / total,
            lim.vehicle,
        );
        let axles = lim.axle.is_none_or(|l| {
            (0..self.x.len()).all(|i| under(a.axles[i], b.axles[i], rates[i] / self.w[i], l))
        });
        let groups = lim.group.is_none_or(|l| {
            self.groups.iter().enumerate().all(|(g, (_, ax))| {
                let rate: f64 = ax.iter().map(|i| rates[*i]).sum();
                let stat: f64 = ax.iter().map(|i| self.w[*i]).sum();
                under(a.groups[g], b.groups[g], rate / stat, l)
            })
        });
        if vehicle && axles && groups {
            return true;
        }
        if len <= 1e-6 {
            return false;
        }
        let mid = 0.5 * (lo + hi);
        let m = self.errors_at(mid);
        self.holds(lo, mid, (a, &m), lim) && self.holds(mid, hi, (&m, b), lim)
    }

    /// The smallest distance of the search grid from which every bounded error stays within its
    /// limit at every distance to the end of the range, between the grid points too; `None` if
    /// the last grid point already fails.
    pub fn d_class(&self, curves: &Weighing, lim: Limits) -> Option<f64> {
        let d = &curves.d;
        let at = |k: usize| Errors {
            axles: curves.axle.iter().map(|a| a[k]).collect(),
            groups: curves.groups.iter().map(|g| g.2[k]).collect(),
            vehicle: curves.vehicle[k],
        };
        let n = d.len();
        let mut upper = at(n.checked_sub(1)?);
        if !lim.admit(&upper) {
            return None;
        }
        let mut first = n - 1;
        for k in (0..n - 1).rev() {
            let lower = at(k);
            if !self.holds(d[k], d[k + 1], (&lower, &upper), lim) {
                break;
            }
            first = k;
            upper = lower;
        }
        Some(d[first])
    }
}

/// Errors over the grid. `x` are the axle positions, `w` the static tyre loads (N), `groups`
/// the axle groups by name.
pub fn weigh(
    forces: Forces<'_>,
    x: &[f64],
    speed: f64,
    w: &[f64],
    groups: &[(String, Vec<usize>)],
    scale: &Scale,
) -> Weighing {
    Weigher::new(forces, x, speed, w, groups, scale).curves(scale)
}

/// The smallest grid distance from which every error stays within its limit at every grid
/// point to the end of the range; `None` if the last grid point already fails. This looks at
/// the grid points only: [`Weigher::d_class`] holds between them too.
pub fn grid_d_class(
    w: &Weighing,
    vehicle_mpe: f64,
    axle_limit: Option<f64>,
    group_limit: Option<f64>,
) -> Option<f64> {
    let lim = Limits {
        vehicle: vehicle_mpe,
        axle: axle_limit,
        group: group_limit,
    };
    let n = w.d.len();
    let mut first = None;
    for k in (0..n).rev() {
        if lim.admit_at(w, k) {
            first = Some(k);
        } else {
            break;
        }
    }
    first.map(|k| w.d[k])
}

/// `std(F)/mean(F)` of the samples at `t0 + k·dt` within `[0, t_end]`.
pub fn dlc(f: &[f64], t0: f64, dt: f64, t_end: f64) -> f64 {
    let sel: Vec<f64> = f
        .iter()
        .enumerate()
        .filter(|(k, _)| {
            let t = t0 + *k as f64 * dt;
            (0.0..=t_end).contains(&t)
        })
        .map(|(_, v)| *v)
        .collect();
    if sel.is_empty() {
        return f64::NAN;
    }
    let n = sel.len() as f64;
    let mean = sel.iter().sum::<f64>() / n;
    let var = sel.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    var.sqrt() / mean
}

/// What a case reports of its weighing.
#[derive(Debug, Clone, PartialEq)]
pub struct WeighSummary {
    /// The class checked and its `d_class`, m.
    pub class: String,
    pub d_class: Option<f64>,
    /// `d_class` of every built-in class, in [`OIML_CLASSES`] order.
    pub d_class_all: Vec<Option<f64>>,
    /// The distance the errors below are taken at, m.
    pub planned: Option<f64>,
    /// Signed errors at the planned distance, fractions.
    pub error_vehicle: f64,
    pub error_axles: Vec<f64>,
    /// The vehicle error at the paper's distance `v·t_s`.
    pub error_at_decay_distance: f64,
    /// DLC of each tyre over `0 <= t <= t_s`.
    pub dlc: Vec<f64>,
    /// The curves, kept with the time series.
    pub curves: Option<Weighing>,
    /// For every built-in class, in [`OIML_CLASSES`] order, whether every error is within the
    /// class at each distance of the search grid: bit `k % 64` of word `k / 64` for grid point
    /// `k` (the pointwise exceedance of a drawn study, docs/physics.md section 14).
    pub within: Vec<Vec<u64>>,
}

impl WeighSummary {
    /// Whether every error is within built-in class `class` at grid point `k`.
    pub fn is_within(&self, class: usize, k: usize) -> bool {
        within_at(&self.within, class, k)
    }
}

/// Whether the verdicts `within` ([`WeighSummary::within`]'s words) hold every error within
/// built-in class `class` at grid point `k`.
pub fn within_at(within: &[Vec<u64>], class: usize, k: usize) -> bool {
    within
        .get(class)
        .and_then(|w| w.get(k / 64))
        .is_some_and(|word| word >> (k % 64) & 1 == 1)
}
