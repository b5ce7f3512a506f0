//! Exact discretisation of `ẋ = A·x + B·w` under a first-order hold on `w`.
//!
//! With `w` linear between samples, `x_{k+1} = Φ·x_k + Γ0·w_k + Γ1·w_{k+1}`, where `Φ`, `Γ0`, `Γ1`
//! are read off the exponential of the block matrix
//! `E = expm([[A·dt, B·dt, 0], [0, 0, I], [0, 0, 0]])`: `Φ = E11`, `Γ1 = E13`, `Γ0 = E12 - E13`.
//! This is the method of `scipy.signal.lsim` with `interp=True`; it is exact for piecewise-linear
//! inputs, so its only error is the hold itself.
//!
//! References: docs/physics.md section 3; G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of
//! Dynamic Systems*, 3rd ed., 1998, section 6.3 (triangle hold equivalent).

use faer::{Mat, MatRef};

use super::expm::expm;
use super::kernel::{RowBlocks, block_dot, row_major, store_rows};

/// `Φ`, `Γ0`, `Γ1` for one model and time step, stored row-major for the stepping loop.
#[derive(Debug, Clone)]
pub struct Discretized {
    /// Time step, s.
    pub dt: f64,
    n: usize,
    m: usize,
    phi: Vec<f64>,
    gamma0: Vec<f64>,
    gamma1: Vec<f64>,
    /// The same in blocks of four rows, for the steps.
    blocks: [RowBlocks; 3],
}

impl Discretized {
    /// Builds the first-order-hold discretisation of `(A, B)` at step `dt` (s, > 0).
    pub fn new(a: MatRef<'_, f64>, b: MatRef<'_, f64>, dt: f64) -> Self {
        let n = a.nrows();
        let m = b.ncols();
        let size = n + 2 * m;
        let mut block = Mat::<f64>::zeros(size, size);
        for r in 0..n {
            for c in 0..n {
                block[(r, c)] = a[(r, c)] * dt;
            }
            for c in 0..m {
                block[(r, n + c)] = b[(r, c)] * dt;
            }
        }
        for i in 0..m {
            block[(n + i, n + m + i)] = 1.0;
        }
        let e = expm(block.as_ref());
        let phi = e.as_ref().submatrix(0, 0, n, n);
        let e12 = e.as_ref().submatrix(0, n, n, m);
        let e13 = e.as_ref().submatrix(0, n + m, n, m);
        let gamma0 = Mat::<f64>::from_fn(n, m, |r, c| e12[(r, c)] - e13[(r, c)]);
        let (phi, gamma0, gamma1) = (row_major(phi), row_major(gamma0.as_ref()), row_major(e13));
        let blocks = [
            RowBlocks::new(&phi, n, n),
            RowBlocks::new(&gamma0, n, m),
            RowBlocks::new(&gamma1, n, m),
        ];
        Self {
            dt,
            n,
            m,
            phi,
            gamma0,
            gamma1,
            blocks,
        }
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.m
    }

    /// `Φ` as a row-major slice.
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    /// `Γ0` as a row-major slice.
    pub fn gamma0(&self) -> &[f64] {
        &self.gamma0
    }

    /// `Γ1` as a row-major slice.
    pub fn gamma1(&self) -> &[f64] {
        &self.gamma1
    }

    /// One step: `next = Φ·x + Γ0·w0 + Γ1·w1`. No allocation.
    ///
    /// Each row is `dot(Φ_r, x) + dot(Γ0_r, w0) + dot(Γ1_r, w1)` (the crate's `dot`), four rows at
    /// a time (its `RowBlocks`): the same bits as row by row.
    #[inline(always)]
    pub fn step(&self, x: &[f64], w0: &[f64], w1: &[f64], next: &mut [f64]) {
        let [phi, g0, g1] = &self.blocks;
        for b in 0..phi.n_blocks() {
            let p = block_dot(phi.block(b), x);
            let (a, c) = (block_dot(g0.block(b), w0), block_dot(g1.block(b), w1));
            let v: [f64; 4] = std::array::from_fn(|l| p[l] + a[l] + c[l]);
            store_rows(&v, b, next, self.n);
        }
    }

    /// One input-free step: `next = Φ·x`, as [`Self::step`] takes its first term.
    #[inline]
    pub fn step_free(&self, x: &[f64], next: &mut [f64]) {
        self.blocks[0].mul(x, next);
    }
}

/// Dot product of two equal-length slices, in four interleaved partial sums so that the
/// compiler can keep them in vector registers (a single running sum is a serial dependency
/// chain that floating-point rules forbid it to reorder).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let chunks = n / 4;
    for k in 0..chunks {
        let i = 4 * k;
        acc[0] += a[i] * b[i];
        acc[1] += a[i + 1] * b[i + 1];
        acc[2] += a[i + 2] * b[i + 2];
        acc[3] += a[i + 3] * b[i + 3];
    }
    let mut tail = 0.0;
    for i in 4 * chunks..n {
        tail += a[i] * b[i];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}
