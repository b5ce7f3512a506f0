//! Sample quantiles of a drawn study's results with distribution-free confidence intervals.
//!
//! The results are per-case values (in the engine: bump-to-scale distances, m), sorted
//! ascending; a case whose value does not exist (the truck never settles) counts as +∞ and sorts
//! last. Nothing here assumes a law for the values.
//!
//! The point estimate of the `p`-quantile is the order statistic `x_(k)` with `k = ⌈p·n⌉`: the
//! smallest sample value whose empirical CDF reaches `p`. The interval `[x_(l), x_(u)]` rests on
//! the fact that the number `B` of sample values at or below the true quantile `ξ_p` of a
//! continuous law is Binomial(n, p), whatever the law, so that
//! `P(x_(l) <= ξ_p < x_(u)) = P(l <= B < u)` (Hahn & Meeker, *Statistical Intervals: A Guide
//! for Practitioners*, Wiley 1991, distribution-free intervals; David & Nagaraja, *Order
//! Statistics*). The binomial
//! probabilities are summed exactly (in floating point) from a log-space recurrence around the
//! mode, over the terms that matter only, so `n = 10⁷` takes a few milliseconds.

/// The `p`-quantile of a sample with the bounds of its confidence interval, in the units of the
/// sample (m for distances); any of them is +∞ where it lands on a case without a value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantile {
    /// The probability level, in (0, 1].
    pub p: f64,
    /// The point estimate `x_(k)`, `k = ⌈p·n⌉`.
    pub value: f64,
    /// Lower bound `x_(l)` of the interval (`x_(1)` when no order statistic is low enough).
    pub lo: f64,
    /// Upper bound `x_(u)` of the interval, +∞ when `u > n`.
    pub hi: f64,
}

/// Binomial terms below this fraction of the largest one are left out (their sum is below about
/// 1e-18 of the total even for n = 10⁷).
const CUT: f64 = -46.0; // ln(1e-20)

/// The 1-based rank `k`: the smallest `k` in `1..=n` with `k/n >= p`, the division done in
/// floating point (the same comparison an empirical CDF makes). `⌈p·n⌉` can be one off by
/// rounding (0.07·100 = 7.000000000000001), so it is only the start of the search.
fn rank(n: usize, p: f64) -> usize {
    let nf = n as f64;
    let mut k = ((p * nf).ceil() as usize).clamp(1, n);
    while k > 1 && (k - 1) as f64 / nf >= p {
        k -= 1;
    }
    while k < n && (k as f64) / nf < p {
        k += 1;
    }
    k
}

/// The Binomial(n, p) probabilities of `first..first + pmf.len()`, normalised over that window
/// (the terms outside are below `e^CUT` of the largest). `0 < p < 1`.
struct BinomialWindow {
    first: usize,
    pmf: Vec<f64>,
}

impl BinomialWindow {
    /// Walks out from the mode with `ln b(i+1) − ln b(i) = ln((n − i)/(i + 1)) + ln(p/q)`.
    fn new(n: usize, p: f64) -> Self {
        let q = 1.0 - p;
        let log_odds = (p / q).ln();
        let mode = (((n + 1) as f64 * p).floor() as usize).min(n);
        let mut down = Vec::new(); // ln b(mode − 1), ln b(mode − 2), ... relative to b(mode)
        let (mut i, mut lt) = (mode, 0.0);
        while i > 0 {
            lt += (i as f64 / (n - i + 1) as f64).ln() - log_odds;
            if lt < CUT {
                break;
            }
            down.push(lt);
            i -= 1;
        }
        let first = mode - down.len();
        let mut logs: Vec<f64> = down.into_iter().rev().collect();
        logs.push(0.0);
        let (mut i, mut lt) = (mode, 0.0);
        while i < n {
            lt += ((n - i) as f64 / (i + 1) as f64).ln() + log_odds;
            if lt < CUT {
                break;
            }
            logs.push(lt);
            i += 1;
        }
        let mut pmf: Vec<f64> = logs.iter().map(|l| l.exp()).collect();
        let total: f64 = pmf.iter().sum();
        pmf.iter_mut().for_each(|w| *w /= total);
        BinomialWindow { first, pmf }
    }

    /// `P(B = b)`.
    fn at(&self, b: usize) -> f64 {
        b.checked_sub(self.first)
            .and_then(|i| self.pmf.get(i))
            .copied()
            .unwrap_or(0.0)
    }

    /// The last `b` of the window.
    fn last(&self) -> usize {
        self.first + self.pmf.len() - 1
    }
}

/// The ranks `(l, u)`, `0 <= l < k <= u <= n + 1`, of the equal-tailed interval: the largest
/// `l` with `P(B < l) <= (1 − conf)/2` and the smallest `u` with `P(B >= u) <= (1 − conf)/2`,
/// so that `P(l <= B < u) >= conf`; `l` is then capped at `k − 1` and `u` raised to `k`.
fn ranks(n: usize, p: f64, k: usize, conf: f64) -> (usize, usize) {
    if p >= 1.0 {
        // B = n surely: only u = n + 1 covers it.
        return (k - 1, n + 1);
    }
    let tail = 0.5 * (1.0 - conf);
    let w = BinomialWindow::new(n, p);
    // Lower tail, summed from the outside in: L(l) = P(B < l).
    let mut l = w.first.min(k - 1);
    let mut below = 0.0;
    while l < k - 1 && below + w.at(l) <= tail {
        below += w.at(l);
        l += 1;
    }
    // Upper tail: U(u) = P(B >= u).
    let mut u = (w.last() + 1).max(k);
    let mut above = 0.0;
    while u > k && above + w.at(u - 1) <= tail {
        above += w.at(u - 1);
        u -= 1;
    }
    (l, u)
}

/// The `p`-quantile of the ascending sample `sorted` (which may end in +∞) with its
/// distribution-free confidence interval at level `conf`.
///
/// The estimate is `x_(k)`, `k = ⌈p·n⌉` (1-based): the smallest sample value `x` whose empirical
/// CDF `#{x_i <= x}/n` is at least `p`. That is what "the distance at which at least a fraction
/// `p` of the cases are served" means, it is always a value of the sample (no interpolation
/// between a finite distance and a case that never settles), and it is non-decreasing in `p`.
///
/// The interval is `[x_(l), x_(u)]` with the equal-tailed ranks: `l` the largest with
/// `P(B < l) <= (1 − conf)/2`, `u` the smallest with `P(B >= u) <= (1 − conf)/2`, for
/// `B ~ Binomial(n, p)`; its coverage `P(l <= B < u)` is at least `conf` for a continuous law
/// (more with ties). Where no order statistic is low enough (`l = 0`, small samples) the lower
/// bound is `x_(1)` and the lower side covers less than `(1 + conf)/2`; where none is high
/// enough (`u = n + 1`) the upper bound is +∞.
///
/// Returns `None` for an empty sample, `p` outside (0, 1], `conf` outside (0, 1), or a sample
/// that is not ascending (NaN included).
pub fn quantile(sorted: &[f64], p: f64, conf: f64) -> Option<Quantile> {
    let n = sorted.len();
    if n == 0 || !(p > 0.0 && p <= 1.0) || !(conf > 0.0 && conf < 1.0) {
        return None;
    }
    if sorted[0].is_nan() || !sorted.windows(2).all(|w| w[0] <= w[1]) {
        return None;
    }
    let k = rank(n, p);
    let (l, u) = ranks(n, p, k, conf);
    Some(Quantile {
        p,
        value: sorted[k - 1],
        lo: sorted[l.max(1) - 1],
        hi: if u > n { f64::INFINITY } else { sorted[u - 1] },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn q(sorted: &[f64], p: f64, conf: f64) -> Quantile {
        match quantile(sorted, p, conf) {
            Some(x) => x,
            None => panic!("no quantile for p {p}"),
        }
    }

    fn uniform_sample(n: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let mut v: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
        v.sort_by(f64::total_cmp);
        v
    }

    /// Smallest sample value whose empirical CDF, counted by comparisons, reaches p.
    fn brute_force(sorted: &[f64], p: f64) -> f64 {
        let n = sorted.len() as f64;
        for x in sorted {
            let at_or_below = sorted.iter().filter(|v| *v <= x).count();
            if at_or_below as f64 / n >= p {
                return *x;
            }
        }
        panic!("p {p} above 1");
    }

    #[test]
    fn estimate_is_the_first_value_reaching_p() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for n in [1usize, 2, 3, 7, 10, 100, 1000] {
            // Rounded values, so that the sample has ties.
            let mut v: Vec<f64> = (0..n)
                .map(|_| (rng.random::<f64>() * 20.0).round())
                .collect();
            v.sort_by(f64::total_cmp);
            for p in [
                1e-9, 0.01, 0.07, 0.1, 0.29, 0.5, 0.57, 0.9, 0.95, 0.999, 1.0,
            ] {
                assert_eq!(q(&v, p, 0.95).value, brute_force(&v, p), "n {n}, p {p}");
            }
        }
    }

    #[test]
    fn estimate_is_monotone_in_p() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let v = uniform_sample(137, &mut rng);
        let mut prev = f64::NEG_INFINITY;
        for i in 1..=2000 {
            let x = q(&v, i as f64 / 2000.0, 0.9);
            assert!(x.value >= prev);
            assert!(x.lo <= x.value && x.value <= x.hi);
            prev = x.value;
        }
    }

    #[test]
    fn median_of_twenty_has_the_tabulated_ranks() {
        // Binomial(20, 1/2): P(B <= 5) = 0.0207 <= 0.025 < P(B <= 6) = 0.0577, so the 95 %
        // interval of the median is [x_(6), x_(15)].
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        let m = q(&v, 0.5, 0.95);
        assert_eq!((m.value, m.lo, m.hi), (10.0, 6.0, 15.0));
    }

    /// The equal-tailed ranks from the binomial pmf summed directly (ln-gamma coefficients).
    fn direct_ranks(n: usize, p: f64, conf: f64) -> (usize, usize) {
        let lg = statrs::function::gamma::ln_gamma;
        let pmf = |b: usize| {
            let (bf, nf) = (b as f64, n as f64);
            (lg(nf + 1.0) - lg(bf + 1.0) - lg(nf - bf + 1.0)
                + bf * p.ln()
                + (nf - bf) * (1.0 - p).ln())
            .exp()
        };
        let tail = (1.0 - conf) / 2.0;
        let below = |l: usize| (0..l).map(pmf).sum::<f64>();
        let above = |u: usize| (u..=n).map(pmf).sum::<f64>();
        let l = (0..=n).filter(|&l| below(l) <= tail).max().unwrap_or(0);
        let u = (1..=n + 1)
            .filter(|&u| above(u) <= tail)
            .min()
            .unwrap_or(n + 1);
        (l, u)
    }

    #[test]
    fn ranks_match_a_direct_binomial_sum() {
        for (n, p, conf) in [
            (50, 0.9, 0.95),
            (200, 0.5, 0.9),
            (300, 0.05, 0.99),
            (80, 0.75, 0.8),
        ] {
            let v: Vec<f64> = (1..=n).map(|i| i as f64).collect();
            let x = q(&v, p, conf);
            let (l, u) = direct_ranks(n, p, conf);
            let hi = if u > n { f64::INFINITY } else { u as f64 };
            assert_eq!(
                (x.lo, x.hi),
                (l.max(1) as f64, hi),
                "n {n}, p {p}, conf {conf}"
            );
        }
    }

    #[test]
    fn median_interval_of_a_thousand_uniforms() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let v = uniform_sample(1000, &mut rng);
        let m = q(&v, 0.5, 0.95);
        assert!(m.lo <= 0.5 && 0.5 <= m.hi, "{m:?}");
        let expected = 2.0 * 1.96 * 0.5 / 1000f64.sqrt();
        assert!(
            ((m.hi - m.lo) / expected - 1.0).abs() < 0.2,
            "width {}",
            m.hi - m.lo
        );
    }

    #[test]
    fn interval_covers_the_true_quantile_as_promised() {
        // Exponential(1) samples of n = 200: the 0.9-quantile is ln 10.
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let truth = 10f64.ln();
        let mut covered = 0;
        for _ in 0..400 {
            let mut v: Vec<f64> = (0..200)
                .map(|_| -(1.0 - rng.random::<f64>()).ln())
                .collect();
            v.sort_by(f64::total_cmp);
            let x = q(&v, 0.9, 0.95);
            if x.lo <= truth && truth <= x.hi {
                covered += 1;
            }
        }
        assert!(covered >= 372, "covered {covered} of 400"); // 93 %
    }

    #[test]
    fn cases_without_a_value_sort_last_as_infinity() {
        let mut v: Vec<f64> = (1..=8).map(f64::from).collect();
        v.extend([f64::INFINITY, f64::INFINITY]);
        assert_eq!(q(&v, 0.8, 0.95).value, 8.0);
        assert_eq!(q(&v, 0.81, 0.95).value, f64::INFINITY);
        // n = 10, p = 1/2: P(B >= 9) = 11/1024 <= 0.025 < P(B >= 8), so hi = x_(9) = +inf.
        let m = q(&v, 0.5, 0.95);
        assert_eq!((m.value, m.lo, m.hi), (5.0, 2.0, f64::INFINITY));
        let top = q(&v, 1.0, 0.95);
        assert_eq!(
            (top.value, top.lo, top.hi),
            (f64::INFINITY, f64::INFINITY, f64::INFINITY)
        );
        // p = 1 on finite values: the maximum, with l = k − 1 = n − 1 and u = n + 1.
        let top = q(&v[..8], 1.0, 0.95);
        assert_eq!((top.value, top.lo, top.hi), (8.0, 7.0, f64::INFINITY));
        // Too few cases for a lower order statistic: x_(1) stands in.
        let tiny = q(&[3.0, 4.0], 0.5, 0.95);
        assert_eq!((tiny.value, tiny.lo, tiny.hi), (3.0, 3.0, f64::INFINITY));
    }

    #[test]
    fn ten_million_cases_are_quick() {
        let n = 10_000_000usize;
        let v: Vec<f64> = (1..=n).map(|i| i as f64).collect();
        let m = q(&v, 0.5, 0.95);
        // Normal approximation: ranks n/2 ± 1.96·sqrt(n)/2 = 5e6 ± 3099.
        assert!(
            (m.lo - 4_996_901.0).abs() <= 3.0 && (m.hi - 5_003_100.0).abs() <= 3.0,
            "{m:?}"
        );
    }

    #[test]
    fn bad_arguments_give_none() {
        assert!(quantile(&[], 0.5, 0.95).is_none());
        assert!(quantile(&[1.0], 0.0, 0.95).is_none());
        assert!(quantile(&[1.0], 1.1, 0.95).is_none());
        assert!(quantile(&[1.0], f64::NAN, 0.95).is_none());
        assert!(quantile(&[1.0], 0.5, 1.0).is_none());
        assert!(quantile(&[2.0, 1.0], 0.5, 0.9).is_none());
        assert!(quantile(&[1.0, f64::NAN], 0.5, 0.9).is_none());
        assert!(quantile(&[1.0], 1.0, 0.9).is_some());
    }
}
