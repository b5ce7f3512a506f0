//! Matrix exponential `exp(A) = I + A + A²/2! + A³/3! + …` of a small dense real matrix.
//!
//! Scaling and squaring with diagonal Padé approximants (Higham 2005): if
//! `‖A‖₁ ≤ θ_m` for a Padé degree `m ∈ {3, 5, 7, 9}`, `exp(A) ≈ r_m(A) = q_m(A)⁻¹ p_m(A)`;
//! otherwise `A` is scaled by `2⁻ˢ`, with `s ≥ 0` the smallest integer that gives
//! `‖2⁻ˢA‖₁ ≤ θ₁₃`, and `exp(A) ≈ r₁₃(2⁻ˢA)^(2ˢ)` by `s` squarings. `θ_m` is the largest norm for
//! which the backward error of `r_m` is at most the unit roundoff `u = 2⁻⁵³`, so in exact
//! arithmetic the result is `exp(A + ΔA)` with `‖ΔA‖₁ ≤ u ‖A‖₁`. The rational function is
//! evaluated as `r_m = (V − U)⁻¹ (V + U)`, `U` and `V` its odd and even parts, with an LU
//! factorisation with partial pivoting.
//!
//! References: N. J. Higham, "The scaling and squaring method for the matrix exponential
//! revisited", SIAM J. Matrix Anal. Appl. 26(4):1179–1193, 2005.

use faer::linalg::matmul::matmul;
use faer::linalg::solvers::Solve;
use faer::{Accum, Mat, MatRef, Par};

/// `θ₁₃`: the scaled matrix is brought below this 1-norm (Higham 2005).
const THETA_13: f64 = 5.371_920_351_148_152;

/// Coefficients `b_0 … b_m` of the degree-`m` Padé numerator `p_m(x) = Σ b_j x^j`; the
/// denominator is `q_m(x) = p_m(−x)` (Higham 2005).
const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const B5: [f64; 6] = [30_240.0, 15_120.0, 3_360.0, 420.0, 30.0, 1.0];
const B7: [f64; 8] = [
    17_297_280.0,
    8_648_640.0,
    1_995_840.0,
    277_200.0,
    25_200.0,
    1_512.0,
    56.0,
    1.0,
];
const B9: [f64; 10] = [
    17_643_225_600.0,
    8_821_612_800.0,
    2_075_673_600.0,
    302_702_400.0,
    30_270_240.0,
    2_162_160.0,
    110_880.0,
    3_960.0,
    90.0,
    1.0,
];
const B13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];

/// `(θ_m, b_m)` for the Padé degrees `m = 3, 5, 7, 9` tried before scaling, cheapest first
/// (Higham 2005).
const PADE_LOW: [(f64, &[f64]); 4] = [
    (1.495_585_217_958_292e-2, &B3),
    (2.539_398_330_063_23e-1, &B5),
    (9.504_178_996_162_932e-1, &B7),
    (2.097_847_961_257_068, &B9),
];

/// exp(A) of a square real matrix.
///
/// Accuracy: the Padé step has a backward error of at most `u·‖A‖₁` (`u = 2⁻⁵³`), and the
/// squarings can amplify rounding, so the relative error grows with `‖A‖₁` and with the
/// conditioning of `exp` at `A`. In the crate's tests (random, diagonal, rotation and
/// nilpotent matrices up to `‖A‖₁ = 1000`) it stays below about `2u·max(1, ‖A‖₁)`.
///
/// Non-finite input: if any entry of `a` is NaN or ±∞, or its 1-norm overflows `f64`, the
/// result is the matrix of the same size filled with NaN (the scaling exponent would be
/// meaningless and there is no exponential to approximate).
///
/// # Panics
/// If `a` is not square: that is a programming error of the caller, not a property of the data.
///
/// # Example
/// The generator of an undamped oscillator of angular frequency `w` integrates to a rotation:
/// ```
/// use speedbump::sim::expm::expm;
///
/// let (w, t) = (2.0_f64, 0.7);
/// let a = faer::mat![[0.0, w * t], [-w * t, 0.0]];
/// let e = expm(a.as_ref());
/// let (c, s) = ((w * t).cos(), (w * t).sin());
/// assert!((e[(0, 0)] - c).abs() < 1e-15 && (e[(0, 1)] - s).abs() < 1e-15);
/// assert!((e[(1, 0)] + s).abs() < 1e-15 && (e[(1, 1)] - c).abs() < 1e-15);
/// ```
pub fn expm(a: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    assert!(
        a.ncols() == n,
        "expm needs a square matrix, got {}x{}",
        n,
        a.ncols()
    );
    let norm = one_norm(a);
    if !norm.is_finite() {
        return Mat::full(n, n, f64::NAN);
    }

    if let Some(&(_, b)) = PADE_LOW.iter().find(|&&(theta, _)| norm <= theta) {
        let (u, v) = pade_low_parts(a, b);
        return pade_quotient(u, v);
    }

    let s = scaling_exponent(norm);
    let factor = pow2(-s);
    let scaled = Mat::from_fn(n, n, |i, j| a[(i, j)] * factor);
    let (u, v) = pade13_parts(scaled.as_ref());
    let mut x = pade_quotient(u, v);
    square_in_place(&mut x, s);
    x
}

/// Induced 1-norm `max_j Σ_i |a_ij|`, the norm the θ_m are stated in.
///
/// faer's `norm_l1` is the entrywise sum of all `|a_ij|`, not this.
fn one_norm(a: MatRef<'_, f64>) -> f64 {
    (0..a.ncols())
        .map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, |acc, col| {
            // `f64::max` ignores NaN; the caller must see it to refuse the input.
            if col.is_nan() || col > acc { col } else { acc }
        })
}

/// Smallest `s ≥ 0` with `2⁻ˢ ‖A‖₁ ≤ θ₁₃`, for finite `norm`.
///
/// `log2` can round across an integer, so the estimate is corrected with exact tests: scaling
/// by a power of two is exact, the same operation that is later applied to `A`.
fn scaling_exponent(norm: f64) -> i32 {
    // `norm < 2¹⁰²⁴` keeps the estimate below 1024, so the cast cannot saturate.
    let mut s = (norm / THETA_13).log2().ceil().max(0.0) as i32;
    while s > 0 && norm * pow2(-(s - 1)) <= THETA_13 {
        s -= 1;
    }
    while norm * pow2(-s) > THETA_13 {
        s += 1;
    }
    s
}

/// `2^k`, exact for the `|k| ≤ 1023` used here.
fn pow2(k: i32) -> f64 {
    2.0_f64.powi(k)
}

/// `c₀ I + Σ c_k P_k` for square `P_k` of order `n`.
fn combine(n: usize, identity: f64, terms: &[(f64, MatRef<'_, f64>)]) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| {
        let diag = if i == j { identity } else { 0.0 };
        terms.iter().fold(diag, |acc, &(c, p)| acc + c * p[(i, j)])
    })
}

/// Odd part `U = A Σ_k b_{2k+1} A^{2k}` and even part `V = Σ_k b_{2k} A^{2k}` of `p_m(A)` for
/// `m ≤ 9`, with `b` the `m + 1` coefficients.
///
/// `(m − 1)/2` products for the even powers `A², …, A^{m−1}` and one for `U`, the cost
/// Higham 2005 counts for these degrees.
fn pade_low_parts(a: MatRef<'_, f64>, b: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let half = (b.len() - 1) / 2;
    let a2 = a * a;
    let mut evens = vec![a2];
    while evens.len() < half {
        let next = evens[evens.len() - 1].as_ref() * evens[0].as_ref();
        evens.push(next);
    }
    // `evens[k - 1]` is A^{2k}.
    let odd_terms: Vec<_> = (1..=half)
        .map(|k| (b[2 * k + 1], evens[k - 1].as_ref()))
        .collect();
    let even_terms: Vec<_> = (1..=half)
        .map(|k| (b[2 * k], evens[k - 1].as_ref()))
        .collect();
    let u = a * combine(n, b[1], &odd_terms);
    let v = combine(n, b[0], &even_terms);
    (u, v)
}

/// `U` and `V` of `p₁₃(A)` in Higham's six-product form (Higham 2005):
/// `U = A [A⁶(b₁₃A⁶ + b₁₁A⁴ + b₉A²) + b₇A⁶ + b₅A⁴ + b₃A² + b₁I]`,
/// `V = A⁶(b₁₂A⁶ + b₁₀A⁴ + b₈A²) + b₆A⁶ + b₄A⁴ + b₂A² + b₀I`.
fn pade13_parts(a: MatRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let b = &B13;
    let a2 = a * a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let (a2, a4, a6) = (a2.as_ref(), a4.as_ref(), a6.as_ref());

    let high_odd = combine(n, 0.0, &[(b[13], a6), (b[11], a4), (b[9], a2)]);
    let mut inner_odd = combine(n, b[1], &[(b[7], a6), (b[5], a4), (b[3], a2)]);
    matmul(&mut inner_odd, Accum::Add, a6, &high_odd, 1.0, Par::Seq);
    let u = a * &inner_odd;

    let high_even = combine(n, 0.0, &[(b[12], a6), (b[10], a4), (b[8], a2)]);
    let mut v = combine(n, b[0], &[(b[6], a6), (b[4], a4), (b[2], a2)]);
    matmul(&mut v, Accum::Add, a6, &high_even, 1.0, Par::Seq);
    (u, v)
}

/// `r_m = (V − U)⁻¹ (V + U)`, since `p_m(A) = V + U` and `q_m(A) = p_m(−A) = V − U`.
///
/// `V − U` is well conditioned for `‖A‖₁ ≤ θ_m` (Higham 2005 bounds its condition
/// number), so partial pivoting suffices.
fn pade_quotient(u: Mat<f64>, v: Mat<f64>) -> Mat<f64> {
    let denominator = &v - &u;
    let mut x = v + u;
    denominator.partial_piv_lu().solve_in_place(&mut x);
    x
}

/// `X ← X^(2ˢ)` by `s` squarings, ping-ponging two buffers so the loop allocates once.
fn square_in_place(x: &mut Mat<f64>, s: i32) {
    let mut scratch = Mat::zeros(x.nrows(), x.ncols());
    for _ in 0..s {
        // The sweep runner parallelises across cases; these products are small.
        matmul(&mut scratch, Accum::Replace, &*x, &*x, 1.0, Par::Seq);
        core::mem::swap(x, &mut scratch);
    }
}
