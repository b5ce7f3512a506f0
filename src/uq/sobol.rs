//! First- and total-order Sobol sensitivity indices from the runs of a Saltelli design, with
//! bootstrap confidence intervals, computed as SALib's `sobol.analyze(problem, Y,
//! calc_second_order=False)` computes them (SALib 1.4, 1.5).
//!
//! The first-order index `S_i` of input `i` is the share of the output variance explained by
//! `x_i` alone, `Var(E[Y | x_i]) / Var(Y)`; the total-order index `S_Ti` is the share left
//! unexplained when every input but `x_i` is known, `E[Var(Y | x_~i)] / Var(Y)`, which counts all
//! the interactions of `x_i`. Both are dimensionless, in [0, 1] up to sampling error.
//!
//! With `f(A)`, `f(B)`, `f(AB_i)` the outputs of the runs of [`crate::uq::design::Saltelli`]:
//!
//! * first order (Saltelli et al. 2010, "Variance based sensitivity analysis of model output.
//!   Design and estimator for the total sensitivity index", Comput. Phys. Commun. 181(2),
//!   table 2): `S_i = mean(f(B)·(f(AB_i) − f(A))) / V`;
//! * total order (Jansen 1999, "Analysis of variance designs for model output", Comput. Phys.
//!   Commun. 117, also in Saltelli et al. 2010 table 2): `S_Ti = ½·mean((f(A) − f(AB_i))²) / V`;
//!
//! where `V` is the population variance (`numpy.var`, ddof = 0) of the `2n` values
//! `[f(A); f(B)]`. Like SALib, the outputs are first centred on the mean `m` of all `n·(d + 2)`
//! of them (SALib standardises `Y ← (Y − mean Y) / std Y`; the scale cancels in every ratio, the
//! centring does not: it makes the first-order estimate `mean((f(B) − m)·(f(AB_i) − f(A))) / V`,
//! invariant to a constant added to the output).
//!
//! The intervals are SALib's bootstrap: `resamples` times, draw `n` base samples with
//! replacement (the same draw for every input), recompute both estimators on them, and report
//! `estimate ± z·s`, with `s` the sample standard deviation (ddof = 1, numpy's `.std(ddof=1)`)
//! of the resampled estimates and `z = Φ⁻¹((1 + conf)/2)`. The draws come from ChaCha8, not
//! numpy's generator, so the intervals agree with SALib's in distribution, not digit for digit;
//! the estimates themselves agree to rounding.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::dist::phi_inv;

/// The first- and total-order Sobol indices of one input (dimensionless), each with the bounds
/// of its bootstrap confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Indices {
    /// First-order index `S_i`.
    pub first: f64,
    /// Lower bound of the interval of `S_i`.
    pub first_lo: f64,
    /// Upper bound of the interval of `S_i`.
    pub first_hi: f64,
    /// Total-order index `S_Ti`.
    pub total: f64,
    /// Lower bound of the interval of `S_Ti`.
    pub total_lo: f64,
    /// Upper bound of the interval of `S_Ti`.
    pub total_hi: f64,
}

/// The estimates of every input on one set of base samples.
struct Estimates {
    first: Vec<f64>,
    total: Vec<f64>,
}

/// Checks the arguments of [`sobol_indices`]; returns the number of base samples `n`.
fn validate(y: &[f64], d: usize, resamples: usize, conf: f64) -> Result<usize, String> {
    if d == 0 {
        return Err("d must be >= 1 input, got 0".to_string());
    }
    let step = d + 2;
    if !y.len().is_multiple_of(step) || y.len() < 2 * step {
        return Err(format!(
            "a Saltelli study of d = {d} inputs has n·{step} outputs with n >= 2 complete base \
             samples, got {} outputs",
            y.len()
        ));
    }
    if let Some(k) = y.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "the output of run {k} (0-based) is {}: every output must be finite",
            y[k]
        ));
    }
    if resamples < 2 {
        return Err(format!("resamples must be >= 2, got {resamples}"));
    }
    if !(conf > 0.0 && conf < 1.0) {
        return Err(format!("conf must be in (0, 1), got {conf}"));
    }
    Ok(y.len() / step)
}

/// Both estimators for every input over the base samples `rows` (with repeats), on outputs
/// centred by `m`. A resample whose `[f(A); f(B)]` does not vary gives 0, as in SALib.
fn estimate<I>(y: &[f64], d: usize, m: f64, rows: I) -> Estimates
where
    I: Iterator<Item = usize> + Clone,
{
    let step = d + 2;
    let a = |j: usize| y[j * step] - m;
    let b = |j: usize| y[j * step + d + 1] - m;
    let mut count = 0usize;
    let (mut sum, mut lowest, mut highest) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
    for j in rows.clone() {
        count += 1;
        sum += a(j) + b(j);
        lowest = lowest.min(a(j)).min(b(j));
        highest = highest.max(a(j)).max(b(j));
    }
    let mean = sum / (2 * count) as f64;
    let mut sq = 0.0;
    let mut first = vec![0.0; d];
    let mut total = vec![0.0; d];
    for j in rows {
        let (fa, fb) = (a(j), b(j));
        sq += (fa - mean).powi(2) + (fb - mean).powi(2);
        for i in 0..d {
            let fab = y[j * step + 1 + i] - m;
            first[i] += fb * (fab - fa);
            total[i] += (fa - fab).powi(2);
        }
    }
    if lowest == highest {
        return Estimates {
            first: vec![0.0; d],
            total: vec![0.0; d],
        };
    }
    let var = sq / (2 * count) as f64;
    for i in 0..d {
        first[i] /= count as f64 * var;
        total[i] *= 0.5 / (count as f64 * var);
    }
    Estimates { first, total }
}

/// Sample standard deviation (ddof = 1).
fn std_ddof1(v: &[f64]) -> f64 {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let ss: f64 = v.iter().map(|x| (x - mean).powi(2)).sum();
    (ss / (v.len() - 1) as f64).sqrt()
}

/// First- and total-order Sobol indices of the `d` inputs, with bootstrap intervals at
/// confidence `conf`, from the outputs `y` of a [`crate::uq::design::Saltelli`] design in run
/// order (length `n·(d + 2)`, `n >= 2` complete base samples).
///
/// `resamples >= 2` bootstrap resamples are drawn from a ChaCha8 generator seeded with `seed`
/// (`seed_from_u64`): resample after resample, `n` base-sample indices, each by
/// `random_range(0..n)`. `conf` must lie in (0, 1).
///
/// If the outputs `[f(A); f(B)]` do not vary at all, every index is 0 with a zero-width
/// interval (SALib warns and returns 0 too).
///
/// Errors: `d = 0`, a length that is not a multiple of `d + 2` or below `2·(d + 2)`, a
/// non-finite output, `resamples < 2`, `conf` outside (0, 1).
pub fn sobol_indices(
    y: &[f64],
    d: usize,
    resamples: usize,
    conf: f64,
    seed: u64,
) -> Result<Vec<Indices>, String> {
    let n = validate(y, d, resamples, conf)?;
    let m = y.iter().sum::<f64>() / y.len() as f64;
    let point = estimate(y, d, m, 0..n);
    let mut boot_first = vec![Vec::with_capacity(resamples); d];
    let mut boot_total = vec![Vec::with_capacity(resamples); d];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut rows = vec![0usize; n];
    for _ in 0..resamples {
        for r in rows.iter_mut() {
            *r = rng.random_range(0..n);
        }
        let e = estimate(y, d, m, rows.iter().copied());
        for i in 0..d {
            boot_first[i].push(e.first[i]);
            boot_total[i].push(e.total[i]);
        }
    }
    let z = phi_inv(0.5 * (1.0 + conf));
    let out = (0..d)
        .map(|i| {
            let (hf, ht) = (z * std_ddof1(&boot_first[i]), z * std_ddof1(&boot_total[i]));
            Indices {
                first: point.first[i],
                first_lo: point.first[i] - hf,
                first_hi: point.first[i] + hf,
                total: point.total[i],
                total_lo: point.total[i] - ht,
                total_hi: point.total[i] + ht,
            }
        })
        .collect();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uq::design::{Method, Saltelli};
    use std::f64::consts::PI;

    /// Runs `f` on every run of a Sobol-based Saltelli design (inputs in the unit cube).
    fn run(n: usize, d: usize, seed: u64, f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
        let s = match Saltelli::new(Method::Sobol, n, d, seed) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let mut x = vec![0.0; d];
        (0..s.n_runs())
            .map(|r| {
                s.point(r, &mut x);
                f(&x)
            })
            .collect()
    }

    fn indices(y: &[f64], d: usize) -> Vec<Indices> {
        match sobol_indices(y, d, 200, 0.95, 1) {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        }
    }

    /// The Ishigami function with a = 7, b = 0.1 on [-π, π]³, from unit-cube inputs.
    fn ishigami(u: &[f64]) -> f64 {
        let x: Vec<f64> = u.iter().map(|v| -PI + 2.0 * PI * v).collect();
        x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
    }

    /// The exact Ishigami indices (first, total) from its variance decomposition.
    fn ishigami_exact() -> ([f64; 3], [f64; 3]) {
        let (a, b) = (7.0f64, 0.1f64);
        let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
        let v2 = a * a / 8.0;
        let v13 = 8.0 * b * b * PI.powi(8) / 225.0;
        let v = v1 + v2 + v13;
        ([v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v])
    }

    #[test]
    fn ishigami_indices_match_the_known_values() {
        let (s, st) = ishigami_exact();
        // The closed forms agree with the published rounded values.
        for (x, r) in s
            .iter()
            .chain(&st)
            .zip([0.3139, 0.4424, 0.0, 0.5576, 0.4424, 0.2437])
        {
            assert!((x - r).abs() < 1e-4);
        }
        let got = indices(&run(8192, 3, 2024, ishigami), 3);
        for i in 0..3 {
            let g = got[i];
            assert!((g.first - s[i]).abs() < 0.02, "S{} = {}", i + 1, g.first);
            assert!((g.total - st[i]).abs() < 0.02, "ST{} = {}", i + 1, g.total);
            assert!(
                g.first_lo <= s[i] && s[i] <= g.first_hi,
                "S{}: {g:?}",
                i + 1
            );
            assert!(
                g.total_lo <= st[i] && st[i] <= g.total_hi,
                "ST{}: {g:?}",
                i + 1
            );
        }
    }

    #[test]
    fn a_dummy_input_gets_zero() {
        let got = indices(&run(8192, 4, 3, |u| ishigami(&u[..3])), 4);
        let g = got[3];
        assert_eq!(g.total, 0.0);
        assert!(g.first_lo <= 0.0 && 0.0 <= g.first_hi, "{g:?}");
        assert!(g.total_lo <= 0.0 && 0.0 <= g.total_hi, "{g:?}");
        assert!(got[0].total > 0.5);
    }

    #[test]
    fn linear_function_splits_its_variance() {
        // y = 2 x1 + x2 on [0, 1]²: variances 4/12 and 1/12, so S = ST = (0.8, 0.2).
        let got = indices(&run(4096, 2, 9, |u| 2.0 * u[0] + u[1]), 2);
        for (g, want) in got.iter().zip([0.8, 0.2]) {
            assert!((g.first - want).abs() < 0.01, "{g:?}");
            assert!((g.total - want).abs() < 0.01, "{g:?}");
        }
    }

    /// SALib's computation, written out with loops on the standardised outputs: returns the
    /// first and total estimates of input i over the base samples `rows`.
    fn salib_like(ys: &[f64], d: usize, i: usize, rows: &[usize]) -> (f64, f64) {
        let step = d + 2;
        let (mut ab_a, mut sq, mut pooled) = (0.0, 0.0, Vec::new());
        for &j in rows {
            let (a, ab, b) = (ys[j * step], ys[j * step + 1 + i], ys[j * step + step - 1]);
            ab_a += b * (ab - a);
            sq += (a - ab) * (a - ab);
            pooled.push(a);
        }
        for &j in rows {
            pooled.push(ys[j * step + step - 1]);
        }
        let mean = pooled.iter().sum::<f64>() / pooled.len() as f64;
        let var = pooled.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / pooled.len() as f64;
        let k = rows.len() as f64;
        (ab_a / k / var, 0.5 * sq / k / var)
    }

    #[test]
    fn estimators_equal_the_salib_formulas_on_a_tiny_case() {
        // d = 2, n = 3: runs A, AB1, AB2, B per base sample.
        let y = [
            1.0, 2.5, 0.5, 3.0, //
            -1.0, 0.0, 4.0, 2.0, //
            7.0, 1.0, 6.5, -2.0,
        ];
        let mean = y.iter().sum::<f64>() / 12.0;
        let sd = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 12.0).sqrt();
        let ys: Vec<f64> = y.iter().map(|v| (v - mean) / sd).collect();
        let got = match sobol_indices(&y, 2, 50, 0.9, 77) {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        };
        // The bootstrap draws, repeated here: 50 resamples of 3 indices each.
        let mut rng = ChaCha8Rng::seed_from_u64(77);
        let draws: Vec<Vec<usize>> = (0..50)
            .map(|_| (0..3).map(|_| rng.random_range(0..3usize)).collect())
            .collect();
        let z90 = 1.644_853_626_951_472_2;
        let sd_ddof1 = |v: &[f64]| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let ss = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>();
            (ss / (v.len() - 1) as f64).sqrt()
        };
        for (i, g) in got.iter().enumerate() {
            let (s, st) = salib_like(&ys, 2, i, &[0, 1, 2]);
            assert!((g.first - s).abs() < 1e-12, "{} vs {s}", g.first);
            assert!((g.total - st).abs() < 1e-12, "{} vs {st}", g.total);
            let (bf, bt): (Vec<f64>, Vec<f64>) =
                draws.iter().map(|r| salib_like(&ys, 2, i, r)).unzip();
            assert!(
                (g.first_hi - s - z90 * sd_ddof1(&bf)).abs() < 1e-9,
                "S{}",
                i + 1
            );
            assert!(
                (g.total_hi - st - z90 * sd_ddof1(&bt)).abs() < 1e-9,
                "ST{}",
                i + 1
            );
        }
        // The intervals are centred on the estimates.
        for g in &got {
            assert!(((g.first_lo + g.first_hi) / 2.0 - g.first).abs() < 1e-12);
            assert!(((g.total_lo + g.total_hi) / 2.0 - g.total).abs() < 1e-12);
        }
    }

    #[test]
    fn a_constant_added_to_the_output_changes_nothing() {
        let y = run(256, 3, 4, ishigami);
        let shifted: Vec<f64> = y.iter().map(|v| v + 1000.0).collect();
        for (a, b) in indices(&y, 3).iter().zip(indices(&shifted, 3)) {
            assert!((a.first - b.first).abs() < 1e-9 && (a.total - b.total).abs() < 1e-9);
            assert!((a.first_hi - b.first_hi).abs() < 1e-9);
        }
    }

    #[test]
    fn constant_output_gives_zero_indices() {
        let got = indices(&[3.5; 40], 2);
        for g in got {
            assert_eq!([g.first, g.first_lo, g.first_hi], [0.0; 3]);
            assert_eq!([g.total, g.total_lo, g.total_hi], [0.0; 3]);
        }
    }

    #[test]
    fn bad_inputs_are_refused() {
        let e = sobol_indices(&[1.0; 12], 3, 100, 0.95, 0)
            .err()
            .unwrap_or_default();
        assert!(
            e.contains("n·5 outputs with n >= 2") && e.contains("got 12 outputs"),
            "{e}"
        );
        let e = sobol_indices(&[1.0; 5], 3, 100, 0.95, 0)
            .err()
            .unwrap_or_default();
        assert!(e.contains("got 5 outputs"), "{e}");
        let mut y = vec![1.0; 10];
        y[6] = f64::NAN;
        let e = sobol_indices(&y, 3, 100, 0.95, 0).err().unwrap_or_default();
        assert_eq!(
            e,
            "the output of run 6 (0-based) is NaN: every output must be finite"
        );
        let e = sobol_indices(&[1.0; 8], 2, 1, 0.95, 0)
            .err()
            .unwrap_or_default();
        assert_eq!(e, "resamples must be >= 2, got 1");
        let e = sobol_indices(&[1.0; 8], 2, 10, 1.0, 0)
            .err()
            .unwrap_or_default();
        assert_eq!(e, "conf must be in (0, 1), got 1");
        let e = sobol_indices(&[1.0; 8], 0, 10, 0.9, 0)
            .err()
            .unwrap_or_default();
        assert_eq!(e, "d must be >= 1 input, got 0");
    }
}
