//! Tests of `sim::expm`: closed forms, the identity `exp(A)² = exp(2A)`, an independent
//! implementation (nalgebra's `exp`, Al-Mohy & Higham 2009), and the first-order-hold block
//! matrix the discretisation builds.
//!
//! Tolerances are relative to the size of the result and pinned within about ten times the
//! largest error seen over the seeded cases (each test says what it saw), so losing a digit
//! fails.

use faer::{Mat, MatRef};
use speedbump::sim::expm::expm;

/// Unit roundoff of `f64`, `2⁻⁵³`.
const U: f64 = f64::EPSILON / 2.0;

/// Thresholds θ_m from Higham 2005, to put test cases on both sides of each branch.
const THETAS: [f64; 5] = [
    1.495_585_217_958_292e-2,
    2.539_398_330_063_23e-1,
    9.504_178_996_162_932e-1,
    2.097_847_961_257_068,
    5.371_920_351_148_152,
];

/// splitmix64 (Steele, Lea & Flood 2014): a tiny seeded generator, enough for test inputs.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[-1, 1)`.
    fn symmetric(&mut self) -> f64 {
        // The top 53 bits give every multiple of 2⁻⁵³ in [0, 1) with equal weight.
        let unit = (self.next_u64() >> 11) as f64 / (1_u64 << 53) as f64;
        2.0 * unit - 1.0
    }
}

/// Induced 1-norm `max_j Σ_i |a_ij|`.
fn one_norm(a: MatRef<'_, f64>) -> f64 {
    (0..a.ncols())
        .map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `n × n` matrix with uniform entries, scaled to 1-norm `norm`.
fn random_matrix(rng: &mut SplitMix64, n: usize, norm: f64) -> Mat<f64> {
    let raw = Mat::from_fn(n, n, |_, _| rng.symmetric());
    let scale = norm / one_norm(raw.as_ref());
    Mat::from_fn(n, n, |i, j| raw[(i, j)] * scale)
}

/// `‖x − reference‖_F / ‖reference‖_F` (faer's `norm_l2` of a matrix is the Frobenius norm).
fn relative_error(x: MatRef<'_, f64>, reference: MatRef<'_, f64>) -> f64 {
    (x - reference).norm_l2() / reference.norm_l2()
}

fn scaled(a: MatRef<'_, f64>, c: f64) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| c * a[(i, j)])
}

/// 1-norms of the random test matrices: each Padé degree alone, degree 13 unscaled (2.5, 4)
/// and with scaling.
const NORMS: [f64; 9] = [1e-3, 1e-2, 0.1, 0.5, 1.0, 2.5, 4.0, 10.0, 100.0];

/// Rotation angles on both sides of every θ_m and at 1.5·θ_m, plus large ones that need many
/// squarings. A θ₉ or θ₁₃ set 1.5 times too large leaves a visible truncation error there; for
/// the lower degrees the forward error stays below u even then, by the choice of the θ_m.
fn rotation_angles() -> Vec<f64> {
    let mut angles = vec![1e-8, 1e-3, 1.0, 3.0, 10.0, 50.0, 200.0, 1000.0];
    for theta in THETAS {
        angles.extend([theta * (1.0 - 1e-9), theta * (1.0 + 1e-9), theta * 1.5]);
    }
    angles
}

#[test]
fn oscillator_generator_integrates_to_a_rotation() {
    // Undamped oscillator x' = w·v, v' = −w·x: exp([[0, w],[−w, 0]]·t) is the rotation
    // [[cos wt, sin wt],[−sin wt, cos wt]] (any ODE text, e.g. Hirsch, Smale & Devaney,
    // "Differential Equations, Dynamical Systems").
    for w in [1.0, 2.0 * std::f64::consts::PI * 1.7, 37.0] {
        for angle in rotation_angles() {
            let wt = w * (angle / w);
            let a = faer::mat![[0.0, wt], [-wt, 0.0]];
            let e = expm(a.as_ref());
            let (c, s) = (wt.cos(), wt.sin());
            // A backward error of u·‖A‖₁ (Higham 2005) moves the angle by about u·wt; each of
            // the s ≈ log2(wt/θ₁₃) squarings doubles the Padé step's angle error, which keeps
            // the growth at wt·u. For small wt that is an error relative to sin wt ≈ wt,
            // while cos wt ≈ 1 cannot be rounded better than u. Seen: at most 0.22·wt·u.
            let sin_err = (e[(0, 1)] - s).abs().max((e[(1, 0)] + s).abs());
            let sin_tol = 8.0 * U * wt;
            assert!(
                sin_err <= sin_tol,
                "w = {w}, wt = {wt}: sin error {sin_err:e} > {sin_tol:e}"
            );
            let cos_err = (e[(0, 0)] - c).abs().max((e[(1, 1)] - c).abs());
            let cos_tol = 8.0 * U * wt.max(1.0);
            assert!(
                cos_err <= cos_tol,
                "w = {w}, wt = {wt}: cos error {cos_err:e} > {cos_tol:e}"
            );
        }
    }
}

#[test]
fn diagonal_matrix_gives_exp_of_each_entry() {
    // exp(diag(d)) = diag(exp(d)) since the power series acts entrywise on a diagonal.
    let cases: [&[f64]; 5] = [
        &[0.5],
        &[-3.0, 0.0, 1e-3],
        &[-50.0, -1.0, 0.1, 2.0, 20.0],
        &[1e-4, -1e-4, 3e-3],
        &[-700.0, -20.0, 5.0, 30.0],
    ];
    for d in cases {
        let n = d.len();
        let a = Mat::from_fn(n, n, |i, j| if i == j { d[i] } else { 0.0 });
        let e = expm(a.as_ref());
        let norm = one_norm(a.as_ref());
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    // Products and solves of diagonal matrices never fill in.
                    assert_eq!(e[(i, j)], 0.0, "d = {d:?}: off-diagonal ({i}, {j})");
                }
            }
            let exact = d[i].exp();
            let err = ((e[(i, i)] - exact) / exact).abs();
            // Scalar case of the squaring argument: a relative error ε of r₁₃(d/2ˢ) becomes
            // 2ˢ·ε < (2‖A‖₁/θ₁₃)·ε after s squarings; seen: at most 1.1·‖A‖₁·u, and 2u
            // for small ‖A‖₁ where `f64::exp` itself rounds.
            let tol = 8.0 * U * (1.0 + norm);
            assert!(
                err <= tol,
                "d = {d:?}, entry {i}: relative error {err:e} > {tol:e}"
            );
        }
    }
}

/// `Σ_{k<n} N^k / k!`, exact exp of an `n × n` strictly upper triangular `N` since `Nⁿ = 0`.
fn nilpotent_taylor(nil: MatRef<'_, f64>) -> Mat<f64> {
    let n = nil.nrows();
    let mut term = Mat::<f64>::identity(n, n);
    let mut sum = term.clone();
    for k in 1..n {
        term = scaled((&term * nil).as_ref(), 1.0 / k as f64);
        sum += &term;
    }
    sum
}

#[test]
fn nilpotent_matrix_gives_finite_taylor_series() {
    // A strictly upper triangular N has Nⁿ = 0, so the exponential series terminates
    // (Higham, "Functions of Matrices", SIAM 2008: the series with Nᵏ = 0 for k ≥ n).
    let mut rng = SplitMix64(0x5eed_0001);
    for n in [2, 4, 7, 12] {
        for norm in [1e-2, 1.0, 30.0] {
            let raw = random_matrix(&mut rng, n, 1.0);
            let strict = Mat::from_fn(n, n, |i, j| if j > i { raw[(i, j)] } else { 0.0 });
            let nil = scaled(strict.as_ref(), norm / one_norm(strict.as_ref()));
            let e = expm(nil.as_ref());
            let reference = nilpotent_taylor(nil.as_ref());
            for i in 0..n {
                for j in 0..i {
                    assert_eq!(e[(i, j)], 0.0, "n = {n}: lower entry ({i}, {j}) filled in");
                }
            }
            let err = relative_error(e.as_ref(), reference.as_ref());
            // Same squaring argument as for the diagonal; seen: at most 0.35·‖N‖₁·u.
            let tol = 4.0 * U * norm.max(1.0);
            assert!(
                err <= tol,
                "n = {n}, ‖N‖₁ = {norm}: relative error {err:e} > {tol:e}"
            );
        }
    }
}

#[test]
fn zero_matrix_gives_identity() {
    // exp(0) = I; with U = 0 and V = b₀I the quotient is V⁻¹V, exact up to the LU's rounding
    // of 1/b₀.
    for n in [1, 2, 10, 30] {
        let e = expm(Mat::<f64>::zeros(n, n).as_ref());
        let err = (&e - Mat::<f64>::identity(n, n)).norm_max();
        assert!(err <= U, "n = {n}: max error {err:e}");
    }
}

#[test]
fn empty_matrix_gives_empty_matrix() {
    let e = expm(Mat::<f64>::zeros(0, 0).as_ref());
    assert_eq!((e.nrows(), e.ncols()), (0, 0));
}

#[test]
fn square_of_exp_is_exp_of_double() {
    // exp(A)·exp(A) = exp(2A) because A commutes with itself (Higham, "Functions of
    // Matrices", SIAM 2008, ch. 10).
    let mut rng = SplitMix64(0x5eed_0002);
    for n in [2, 3, 5, 10, 20, 30] {
        for norm in NORMS {
            let a = random_matrix(&mut rng, n, norm);
            let e = expm(a.as_ref());
            let square = &e * &e;
            let double = expm(scaled(a.as_ref(), 2.0).as_ref());
            if one_norm(a.as_ref()) > THETAS[4] / 2.0 {
                // 2A needs one more halving than A, and 2A/2ˢ⁺¹ = A/2ˢ exactly, so exp(2A) is
                // exp(A) followed by one more squaring, bit for bit (Higham 2005).
                assert_eq!(square, double, "n = {n}, ‖A‖₁ = {norm}: squaring count");
                continue;
            }
            // Here the two sides take different Padé degrees, so a wrong coefficient or
            // threshold shows. Both carry the conditioning of exp at 2A, which grows like
            // ‖2A‖ (as in `matches_nalgebra`); seen: at most 7u for ‖A‖₁ ≤ 1, 33u at 2.5.
            let err = relative_error(square.as_ref(), double.as_ref());
            let tol = 16.0 * U * (2.0 * norm).max(1.0);
            assert!(
                err <= tol,
                "n = {n}, ‖A‖₁ = {norm}: relative error {err:e} > {tol:e}"
            );
        }
    }
}

#[test]
fn matches_nalgebra() {
    // nalgebra 0.35's `DMatrix::exp` implements Al-Mohy & Higham, SIAM J. Matrix Anal. Appl.
    // 31(3), 2009 (the scipy algorithm), with its own Padé evaluation and LU: an independent
    // implementation that often picks a different degree and scaling.
    let mut rng = SplitMix64(0x5eed_0003);
    for n in 2..=30 {
        for norm in NORMS {
            let a = random_matrix(&mut rng, n, norm);
            let e = expm(a.as_ref());
            let reference = nalgebra::DMatrix::from_fn(n, n, |i, j| a[(i, j)]).exp();
            let reference = Mat::from_fn(n, n, |i, j| reference[(i, j)]);
            let err = relative_error(e.as_ref(), reference.as_ref());
            // Two backward-stable algorithms differ by about cond(exp, A)·u, and the relative
            // condition number of exp grows like ‖A‖; seen: at most 5u for ‖A‖₁ ≤ 4, 22u at
            // 10, 193u at 100.
            let tol = 16.0 * U * norm.max(1.0);
            assert!(
                err <= tol,
                "n = {n}, ‖A‖₁ = {norm}: relative error {err:e} > {tol:e}"
            );
        }
    }
}

/// `A = R − (‖R‖₁ + 0.5)·I`: every eigenvalue has real part ≤ −0.5, since the spectral radius
/// of `R` is at most `‖R‖₁`.
fn stable_matrix(rng: &mut SplitMix64, n: usize, norm: f64) -> Mat<f64> {
    let r = random_matrix(rng, n, norm);
    let shift = norm + 0.5;
    Mat::from_fn(n, n, |i, j| r[(i, j)] - if i == j { shift } else { 0.0 })
}

#[test]
fn first_order_hold_block_contains_exp_of_a_dt() {
    // The exact first-order-hold discretisation takes the exponential of
    // M = [[A·dt, B·dt, 0], [0, 0, I], [0, 0, 0]] (Franklin, Powell & Workman, "Digital
    // Control of Dynamic Systems", 3rd ed.). M is block upper triangular, so its
    // top-left block is exp(A·dt), its top-middle block is Γ = A⁻¹(exp(A·dt) − I)·B, and its
    // bottom-right 2×2 block is exp([[0, I], [0, 0]]) = [[I, I], [0, I]].
    let mut rng = SplitMix64(0x5eed_0004);
    let (n, m) = (10, 3);
    for dt in [1e-4, 1e-3, 1e-2, 0.1] {
        for norm in [1.0, 50.0, 1000.0] {
            let a = stable_matrix(&mut rng, n, norm);
            let b = Mat::from_fn(n, m, |_, _| rng.symmetric());
            let size = n + 2 * m;
            let big = Mat::from_fn(size, size, |i, j| match (i < n, j) {
                (true, j) if j < n => a[(i, j)] * dt,
                (true, j) if j < n + m => b[(i, j - n)] * dt,
                (false, j) if i < n + m && j == i + m => 1.0,
                _ => 0.0,
            });
            let e = expm(big.as_ref());
            // ‖A·dt‖₁ and ‖M‖₁ set the number of squarings, which sets the rounding error.
            let x = one_norm(a.as_ref()) * dt;
            let big_norm = one_norm(big.as_ref());

            let phi = expm(scaled(a.as_ref(), dt).as_ref());
            let top_left = e.as_ref().submatrix(0, 0, n, n);
            let err = relative_error(top_left, phi.as_ref());
            // Same block, different scaling (M has the larger norm): both sides carry a few u
            // per factor 2 of scaling; seen: at most 3u for x ≤ 1, 24u at x = 200.
            let tol = 8.0 * U * x.max(1.0);
            assert!(
                err <= tol,
                "dt = {dt}, ‖A‖₁ = {norm}: Φ error {err:e} > {tol:e}"
            );

            // A·Γ = (Φ − I)·B checks Γ without inverting A. The reference is the weak side:
            // Φ − I cancels to size about min(x, 1), so Φ's error u·max(x, 1) grows by
            // 1/min(x, 1); seen: at most 0.12/min(x, 1)·max(x, 1)·u.
            let gamma = e.as_ref().submatrix(0, n, n, m);
            let lhs = &a * gamma;
            let rhs = (&phi - Mat::<f64>::identity(n, n)) * &b;
            let err = relative_error(lhs.as_ref(), rhs.as_ref());
            let tol = 8.0 * U * x.max(1.0) / x.min(1.0);
            assert!(
                err <= tol,
                "dt = {dt}, ‖A‖₁ = {norm}: Γ error {err:e} > {tol:e}"
            );

            // The hold block only sees rounding of the LU (1/b₀) amplified by the squarings;
            // seen: at most 0.3·‖M‖₁·u.
            let tail = e.as_ref().submatrix(n, n, 2 * m, 2 * m);
            let hold = Mat::from_fn(
                2 * m,
                2 * m,
                |i, j| {
                    if i == j || j == i + m { 1.0 } else { 0.0 }
                },
            );
            let err = (tail - &hold).norm_max();
            let tol = 4.0 * U * big_norm.max(1.0);
            assert!(
                err <= tol,
                "dt = {dt}, ‖A‖₁ = {norm}: hold block error {err:e} > {tol:e}"
            );
        }
    }
}

#[test]
fn non_finite_input_gives_nan() {
    // Documented contract of `expm`: NaN, ±∞ or a 1-norm that overflows gives all NaN.
    let huge = f64::MAX / 2.0;
    let cases = [
        faer::mat![[1.0, f64::NAN], [0.0, 1.0]],
        faer::mat![[f64::INFINITY, 0.0], [0.0, 1.0]],
        faer::mat![[0.0, 0.0], [f64::NEG_INFINITY, 1.0]],
        faer::mat![[huge, 0.0], [huge, 0.0]],
    ];
    for a in cases {
        let e = expm(a.as_ref());
        assert_eq!((e.nrows(), e.ncols()), (2, 2));
        assert!(
            (0..2).all(|i| (0..2).all(|j| e[(i, j)].is_nan())),
            "a = {a:?} gave {e:?}"
        );
    }
}

#[test]
fn huge_finite_norm_terminates() {
    // exp(−x) underflows to 0 for x > 745; s ≈ log2(x/θ₁₃) squarings, about 1000 for 1e300.
    for x in [1e3, 1e10, 1e300] {
        let a = faer::mat![[-x, 0.0], [0.0, -2.0 * x]];
        let e = expm(a.as_ref());
        assert_eq!(e, Mat::<f64>::zeros(2, 2), "x = {x}");
    }
}

#[test]
#[should_panic(expected = "square")]
fn non_square_input_panics() {
    let _ = expm(Mat::<f64>::zeros(2, 3).as_ref());
}
