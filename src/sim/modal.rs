//! The free motion in real modal form, for evaluating an input-free stretch at any sample without
//! stepping to it.
//!
//! With the eigen-decomposition of `A`, a complex pair `λ = σ ± iω` with eigenvector `v_r ± i·v_i`
//! spans the real plane `[v_r, v_i]`, on which `A` acts as `[[σ, ω], [-ω, σ]]`; a real eigenvalue
//! `λ` with a real eigenvector acts as `λ`. So `x = T·ζ`, `ζ = S·x` with `S = T⁻¹`, and after `n`
//! steps of `dt` each plane is scaled by `e^{σ·n·dt}` and turned by `ω·n·dt`:
//! `ζ_n = R(n)·ζ_0`, `x_n = T·R(n)·S·x_0 = Φⁿ·x_0`, `y_n = G·ζ_n` with `G = Cy·T`.
//!
//! The same form bounds each output: a plane contributes at most `|G_plane|·|ζ_plane|·e^{σ·n·dt}`.
//!
//! The form is only used when it reproduces `Φ` to [`RECONSTRUCTION_TOL`]; a model whose
//! eigenvectors are too ill-conditioned for that (a nearly defective `A`) is stepped instead.
//!
//! References: docs/physics.md section 6; G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed.,
//! 2013, section 7.4.1 (the real Schur and block-diagonal forms).

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, c64};

use super::decay_bound::Term;
use super::discretize::{Discretized, dot};
use super::kernel::{Cols, row_major};

/// Largest relative difference between `T·R(1)·S` and `Φ` (and between `T·S` and `I`) for which
/// the modal form is used.
pub const RECONSTRUCTION_TOL: f64 = 1e-10;

/// Powers `R(±2^k)` kept for jumps: up to `2^24` samples in 24 turns.
const POW_BITS: usize = 24;

/// An eigenvalue counts as real when `|Im λ| <= REAL_RTOL·|λ|`.
const REAL_RTOL: f64 = 1e-12;

/// One invariant subspace: a real mode or a plane of a complex pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Part {
    /// `ζ[at]` scales by `e^{λ·dt}` per step.
    Real { at: usize, lambda: f64 },
    /// `(ζ[at], ζ[at + 1])` scales by `e^{σ·dt}` and turns by `ω·dt` per step.
    Plane { at: usize, sigma: f64, omega: f64 },
}

impl Part {
    /// Decay rate `Re λ`, 1/s, clamped to `<= 0` (round-off can leave an undamped mode with a
    /// rate of 1e-15 of either sign).
    pub(crate) fn rate(&self) -> f64 {
        match *self {
            Part::Real { lambda, .. } => lambda.min(0.0),
            Part::Plane { sigma, .. } => sigma.min(0.0),
        }
    }
}

/// `(T, S, G)` and the parts of one plant.
#[derive(Debug, Clone)]
pub struct ModalForm {
    n: usize,
    pub(crate) parts: Vec<Part>,
    /// `S`, row-major `n × n`.
    s: Vec<f64>,
    /// `T`, row-major `n × n`.
    t: Vec<f64>,
    /// `G = Cy·T`, row-major `ny × n_pad`, zero beyond column n.
    g: Vec<f64>,
    /// `n` rounded up to whole lanes of four: the length of every modal state.
    pub(crate) n_pad: usize,
    /// One step as `ζ'_i = c_i·ζ_i + s_i·ζ_{i^1}`, in lanes: forward and back.
    fwd: Turn,
    bwd: Turn,
    /// `R(2^k)` and `R(-2^k)`, `k < POW_BITS`, for jumps of any length in a few turns.
    pow_fwd: Vec<Turn>,
    pow_bwd: Vec<Turn>,
    /// `e^{Re λ·2^k·dt}` of each part (rates clamped to `<= 0`): how part norms shrink.
    pow_norm: Vec<Vec<f64>>,
    /// `|G_row,part|`, row-major `ny × parts`.
    gain: Vec<f64>,
    /// `|R_part(1) + R_part(-1) - 2·I|`: the largest second difference of a part's
    /// coordinates, per unit of its norm.
    curvature: Vec<f64>,
    /// `S·Γ0` and `S·Γ1`: the first-order hold's input matrices in modal coordinates.
    pub(crate) sg0: Cols,
    pub(crate) sg1: Cols,
    /// Whether input column `c` is zero in `S·Γ0`, `S·Γ1` and `Dy` alike, so that its input
    /// moves nothing (an undamped tyre's rate).
    pub(crate) silent: Vec<bool>,
    /// `G` and `Dy` in lanes, for all outputs at once.
    pub(crate) g_cols: Cols,
    pub(crate) d_cols: Cols,
}

/// One step of the first-order hold with the later input folded in. With
/// `ξ_k = ζ_k - S·Γ1·w_k`, the step `ζ_{k+1} = R(1)·ζ_k + S·Γ0·w_k + S·Γ1·w_{k+1}` becomes
/// `ξ_{k+1} = R(1)·ξ_k + (R(1)·S·Γ1 + S·Γ0)·w_k`, and `y_k = G·ζ_k + Dy·w_k` becomes
/// `y_k = G·ξ_k + (G·S·Γ1 + Dy)·w_k`: one product with the inputs a step, not two.
#[derive(Debug, Clone)]
pub(crate) struct Held {
    /// `R(1)·S·Γ1 + S·Γ0`, `n_pad × nw`.
    pub input: Cols,
    /// `S·Γ1`, `n_pad × nw`: `ξ` from `ζ`.
    pub later: Cols,
    /// The wanted rows of `G` and of `G·S·Γ1 + Dy`.
    pub g: Cols,
    pub e: Cols,
}

/// The state of one input-free stretch in modal coordinates, with everything needed to bound and
/// evaluate its outputs.
#[derive(Debug, Clone, Default)]
pub(crate) struct Stretch {
    /// `ζ` at the stretch's base sample.
    pub zeta: Vec<f64>,
    /// `|ζ_part|` at the base sample.
    pub norm: Vec<f64>,
}

impl ModalForm {
    /// From the eigen-decomposition `(λ, V)` of `A`, the output map `(Cy, Dy)` and the
    /// discretisation; `None` if the form does not reproduce `Φ` to [`RECONSTRUCTION_TOL`].
    pub fn new(
        lambda: &[c64],
        v: MatRef<'_, c64>,
        cy: MatRef<'_, f64>,
        dy: MatRef<'_, f64>,
        disc: &Discretized,
    ) -> Option<Self> {
        let dt = disc.dt;
        let n = v.nrows();
        let ny = cy.nrows();
        let (planes, reals) = pair_eigenvalues(lambda)?;
        let (t, parts) = real_basis(lambda, v, &planes, &reals)?;
        let s = t.partial_piv_lu().solve(Mat::<f64>::identity(n, n));
        let g = cy * &t;
        let n_pad = n.div_ceil(4) * 4;
        let turns = Turns::new(&parts, dt, n_pad);
        let g_pad: Vec<f64> = (0..ny)
            .flat_map(|r| {
                let g = &g;
                (0..n_pad).map(move |c| if c < n { g[(r, c)] } else { 0.0 })
            })
            .collect();
        let nw = disc.n_inputs();
        let in_modal = |gamma: &[f64]| {
            Cols::from_fn(n, nw, |r, c| {
                (0..n).map(|k| s[(r, k)] * gamma[k * nw + c]).sum()
            })
        };
        let (sg0, sg1) = (in_modal(disc.gamma0()), in_modal(disc.gamma1()));
        let d_cols = Cols::from_fn(ny, nw, |r, c| dy[(r, c)]);
        let zero = |m: &Cols, c: usize| m.col(c).as_flattened().iter().all(|&v| v == 0.0);
        let silent = (0..nw)
            .map(|c| zero(&sg0, c) && zero(&sg1, c) && zero(&d_cols, c))
            .collect();
        let form = Self {
            n,
            gain: gains(&parts, g.as_ref()),
            curvature: curvatures(&parts, dt),
            parts,
            sg0,
            sg1,
            silent,
            g_cols: Cols::from_fn(ny, n, |r, c| g[(r, c)]),
            d_cols,
            s: row_major(s.as_ref()),
            t: row_major(t.as_ref()),
            g: g_pad,
            n_pad,
            fwd: turns.fwd,
            bwd: turns.bwd,
            pow_fwd: turns.pow_fwd,
            pow_bwd: turns.pow_bwd,
            pow_norm: turns.pow_norm,
        };
        form.reproduces(disc.phi()).then_some(form)
    }

    /// `T·S = I` and `T·R(1)·S = Φ`, each to [`RECONSTRUCTION_TOL`] of the larger of 1 and the
    /// matrix's largest entry.
    fn reproduces(&self, phi: &[f64]) -> bool {
        let n = self.n;
        let mut col = vec![0.0; n];
        let mut zeta = vec![0.0; self.n_pad];
        let scale = phi.iter().fold(1.0f64, |a, b| a.max(b.abs()));
        for c in 0..n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            self.to_modal(&e, &mut zeta);
            self.to_state(&zeta, &mut col);
            let identity_ok = (0..n).all(|r| {
                let want = if r == c { 1.0 } else { 0.0 };
                (col[r] - want).abs() <= RECONSTRUCTION_TOL
            });
            self.advance(&mut zeta, 1);
            self.to_state(&zeta, &mut col);
            let phi_ok =
                (0..n).all(|r| (col[r] - phi[r * n + c]).abs() <= RECONSTRUCTION_TOL * scale);
            if !identity_ok || !phi_ok {
                return false;
            }
        }
        true
    }

    /// `ζ = S·x`.
    #[inline(always)]
    pub(crate) fn to_modal(&self, x: &[f64], zeta: &mut [f64]) {
        let n = self.n;
        for (r, z) in zeta[..n].iter_mut().enumerate() {
            *z = dot(&self.s[r * n..(r + 1) * n], x);
        }
    }

    /// `x = T·ζ`.
    #[inline(always)]
    pub(crate) fn to_state(&self, zeta: &[f64], x: &mut [f64]) {
        let n = self.n;
        for (r, v) in x[..n].iter_mut().enumerate() {
            *v = dot(&self.t[r * n..(r + 1) * n], zeta);
        }
    }

    /// `ζ ← R(m)·ζ`: `m` steps at once, as a product of the powers `R(2^k)`.
    #[inline(always)]
    pub(crate) fn advance(&self, zeta: &mut [f64], m: usize) {
        jump(zeta, m, &self.pow_fwd);
    }

    /// `ζ ← R(-m)·ζ`: `m` steps back at once.
    #[inline(always)]
    pub(crate) fn retreat(&self, zeta: &mut [f64], m: usize) {
        jump(zeta, m, &self.pow_bwd);
    }

    /// Part norms `m` steps after those in `norms`, in place.
    #[inline(always)]
    pub(crate) fn shrink(&self, norms: &mut [f64], m: usize) {
        let mut m = m;
        let mut k = 0;
        while m > 0 {
            let bit = if k + 1 < POW_BITS { m & 1 } else { m };
            for _ in 0..bit {
                for (n, f) in norms.iter_mut().zip(&self.pow_norm[k]) {
                    *n *= f;
                }
            }
            if k + 1 == POW_BITS {
                break;
            }
            m >>= 1;
            k += 1;
        }
    }

    /// Sets to zero the coordinates of parts that have decayed below `1e-200` of the largest:
    /// a fast mode followed for tens of seconds would otherwise sink into subnormal numbers,
    /// which the processor handles a hundred times slower. The change is below any rounding of
    /// a reported number. Call it every few hundred steps of a long stretch.
    #[inline(always)]
    pub(crate) fn flush_tiny(&self, zeta: &mut [f64]) {
        let big = zeta.iter().fold(0.0f64, |m, z| m.max(z.abs()));
        let tiny = big * 1e-200;
        for z in zeta.iter_mut() {
            if z.abs() < tiny {
                *z = 0.0;
            }
        }
    }

    /// `ζ ← R(1)·ζ`: one step. `zeta` holds `n_pad` values.
    #[inline(always)]
    pub(crate) fn step(&self, zeta: &mut [f64]) {
        turn(zeta, &self.fwd.0, &self.fwd.1);
    }

    /// The lanes `(c, s)` of one step, `ζ'_i = c_i·ζ_i + s_i·ζ_{i^1}`, as [`Self::step`]
    /// applies them.
    pub(crate) fn forward_turn(&self) -> (&[[f64; 4]], &[[f64; 4]]) {
        (&self.fwd.0, &self.fwd.1)
    }

    /// `ζ ← R(-1)·ζ`: one step back. Each part is scaled and turned on its own, so stepping
    /// back is as accurate as stepping forward: the relative error of every part grows by
    /// about one rounding per step.
    #[inline(always)]
    pub(crate) fn step_back(&self, zeta: &mut [f64]) {
        turn(zeta, &self.bwd.0, &self.bwd.1);
    }

    /// Output `row` of modal coordinates: `(G·ζ)_row`.
    #[inline(always)]
    pub(crate) fn output(&self, row: usize, zeta: &[f64]) -> f64 {
        let n = self.n_pad;
        let (g, _) = self.g[row * n..(row + 1) * n].as_chunks::<4>();
        let (z, _) = zeta[..n].as_chunks::<4>();
        let mut acc = [0.0; 4];
        for (g, z) in g.iter().zip(z) {
            for l in 0..4 {
                acc[l] += g[l] * z[l];
            }
        }
        (acc[0] + acc[1]) + (acc[2] + acc[3])
    }

    /// The first-order hold's step with the later input folded in, for an input that never
    /// stops (a rough road): see [`Held`]. `dy` is `Dy` row-major (`ny × nw`); `rows` are the
    /// outputs wanted.
    pub(crate) fn held(&self, dy: &[f64], rows: &[usize]) -> Held {
        let n_pad = self.n_pad;
        let nw = self.sg0.cols();
        let column = |m: &Cols, c: usize| m.col(c).as_flattened()[..n_pad].to_vec();
        let sg1: Vec<Vec<f64>> = (0..nw).map(|c| column(&self.sg1, c)).collect();
        let folded: Vec<Vec<f64>> = (0..nw)
            .map(|c| {
                let mut z = sg1[c].clone();
                self.step(&mut z);
                z.iter()
                    .zip(column(&self.sg0, c))
                    .map(|(a, b)| a + b)
                    .collect()
            })
            .collect();
        let g = |i: usize| &self.g[rows[i] * n_pad..(rows[i] + 1) * n_pad];
        Held {
            input: Cols::from_fn(n_pad, nw, |r, c| folded[c][r]),
            later: Cols::from_fn(n_pad, nw, |r, c| sg1[c][r]),
            g: Cols::from_fn(rows.len(), n_pad, |i, c| g(i)[c]),
            e: Cols::from_fn(rows.len(), nw, |i, c| {
                dot(g(i), &sg1[c]) + dy[rows[i] * nw + c]
            }),
        }
    }

    /// A stretch whose base modal state is `zeta` (its first `n` entries).
    #[inline(always)]
    pub(crate) fn stretch_from_modal(&self, zeta: &[f64], out: &mut Stretch) {
        out.zeta.clear();
        out.zeta.extend_from_slice(&zeta[..self.n_pad]);
        out.norm.clear();
        out.norm.extend(self.parts.iter().map(|p| match *p {
            Part::Real { at, .. } => zeta[at].abs(),
            Part::Plane { at, .. } => zeta[at].hypot(zeta[at + 1]),
        }));
    }

    /// The envelope terms of output `row` for a stretch: one per part, `|G_row,part|·|ζ_part|`
    /// with the part's eigenvalue (a pair's plane carries both conjugates' amplitudes), into
    /// `out`.
    pub(crate) fn terms(&self, row: usize, st: &Stretch, out: &mut Vec<Term>) {
        let np = self.parts.len();
        let gain = &self.gain[row * np..(row + 1) * np];
        out.clear();
        out.extend(
            self.parts
                .iter()
                .zip(gain)
                .zip(&st.norm)
                .map(|((p, g), z)| {
                    let (re, modulus) = match *p {
                        Part::Real { lambda, .. } => (lambda, lambda.abs()),
                        Part::Plane { sigma, omega, .. } => (sigma, sigma.hypot(omega)),
                    };
                    Term {
                        amplitude: g * z,
                        re,
                        modulus,
                    }
                }),
        );
    }

    /// Bound on `|y_row(k - 1) - 2·y_row(k) + y_row(k + 1)|` for every sample `k` at or after
    /// the one whose part norms are `norms`.
    #[inline(always)]
    pub(crate) fn curvature_bound(&self, row: usize, norms: &[f64]) -> f64 {
        let np = self.parts.len();
        self.gain[row * np..(row + 1) * np]
            .iter()
            .zip(norms)
            .zip(&self.curvature)
            .map(|((g, z), c)| g * z * c)
            .sum()
    }

    /// The bound of output `row` from part norms `norms`.
    #[inline(always)]
    pub(crate) fn bound_from(&self, row: usize, norms: &[f64]) -> f64 {
        let np = self.parts.len();
        dot(&self.gain[row * np..(row + 1) * np], norms)
    }
}

/// The eigenvalues sorted into complex pairs (the index of each pair's member with `ω > 0`)
/// and real ones; `None` if they do not pair up.
fn pair_eigenvalues(lambda: &[c64]) -> Option<(Vec<usize>, Vec<usize>)> {
    let n = lambda.len();
    let mut used = vec![false; n];
    let mut planes = Vec::new();
    let mut reals = Vec::new();
    for j in 0..n {
        if used[j] {
            continue;
        }
        let l = lambda[j];
        used[j] = true;
        if l.im.abs() <= REAL_RTOL * l.norm() {
            reals.push(j);
        } else {
            // Its conjugate partner is the unused eigenvalue nearest to conj(λ).
            let partner = (0..n).filter(|&k| !used[k]).min_by(|&a, &b| {
                (lambda[a] - l.conj())
                    .norm()
                    .total_cmp(&(lambda[b] - l.conj()).norm())
            })?;
            used[partner] = true;
            planes.push(if l.im > 0.0 { j } else { partner });
        }
    }
    (2 * planes.len() + reals.len() == n).then_some((planes, reals))
}

/// The real basis `T` of the modal form and its parts: planes first, so that each plane's two
/// coordinates share a lane of four, then the real modes.
fn real_basis(
    lambda: &[c64],
    v: MatRef<'_, c64>,
    planes: &[usize],
    reals: &[usize],
) -> Option<(Mat<f64>, Vec<Part>)> {
    let n = v.nrows();
    let mut t = Mat::<f64>::zeros(n, n);
    let mut parts = Vec::with_capacity(n);
    let mut at = 0;
    for &k in planes {
        // A·(v_r + i·v_i) = (σ + iω)(v_r + i·v_i) with ω > 0.
        for r in 0..n {
            t[(r, at)] = v[(r, k)].re;
            t[(r, at + 1)] = v[(r, k)].im;
        }
        parts.push(Part::Plane {
            at,
            sigma: lambda[k].re,
            omega: lambda[k].im,
        });
        at += 2;
    }
    for &j in reals {
        // Rotate the eigenvector so that its largest entry is real, then keep the real part.
        let big = (0..n)
            .map(|r| v[(r, j)])
            .max_by(|a, b| a.norm().total_cmp(&b.norm()))?;
        let phase = big.conj() * (1.0 / big.norm());
        for r in 0..n {
            t[(r, at)] = (v[(r, j)] * phase).re;
        }
        parts.push(Part::Real {
            at,
            lambda: lambda[j].re,
        });
        at += 1;
    }
    Some((t, parts))
}

/// `|R_part(1) + R_part(-1) - 2·I|` of each part: the largest second difference of a part's
/// coordinates per unit of its norm.
fn curvatures(parts: &[Part], dt: f64) -> Vec<f64> {
    parts
        .iter()
        .map(|p| match *p {
            Part::Real { lambda, .. } => {
                let e = (lambda * dt).exp();
                (e + 1.0 / e - 2.0).abs()
            }
            Part::Plane { sigma, omega, .. } => {
                let (e, f) = ((sigma * dt).exp(), (-sigma * dt).exp());
                let (sn, cs) = (omega * dt).sin_cos();
                ((e + f) * cs - 2.0).hypot((e - f) * sn)
            }
        })
        .collect()
}

/// `|G_row,part|`, row-major `rows × parts`.
fn gains(parts: &[Part], g: MatRef<'_, f64>) -> Vec<f64> {
    (0..g.nrows())
        .flat_map(|r| {
            parts.iter().map(move |p| match *p {
                Part::Real { at, .. } => g[(r, at)].abs(),
                Part::Plane { at, .. } => g[(r, at)].hypot(g[(r, at + 1)]),
            })
        })
        .collect()
}

/// One step forward and back, and the powers `R(±2^k)` with the norms' shrink factors.
struct Turns {
    fwd: Turn,
    bwd: Turn,
    pow_fwd: Vec<Turn>,
    pow_bwd: Vec<Turn>,
    pow_norm: Vec<Vec<f64>>,
}

impl Turns {
    fn new(parts: &[Part], dt: f64, n_pad: usize) -> Self {
        let step: Vec<(f64, f64)> = parts
            .iter()
            .map(|p| match *p {
                Part::Real { lambda, .. } => ((lambda * dt).exp(), 0.0),
                Part::Plane { sigma, omega, .. } => {
                    let e = (sigma * dt).exp();
                    (e * (omega * dt).cos(), e * (omega * dt).sin())
                }
            })
            .collect();
        // Back: scaled by e^{-σ·dt} and turned by -ω·dt.
        let back: Vec<(f64, f64)> = parts
            .iter()
            .map(|p| match *p {
                Part::Real { lambda, .. } => ((-lambda * dt).exp(), 0.0),
                Part::Plane { sigma, omega, .. } => {
                    let e = (-sigma * dt).exp();
                    (e * (omega * dt).cos(), -(e * (omega * dt).sin()))
                }
            })
            .collect();
        let lanes = |steps: &[(f64, f64)]| lanes_of(parts, steps, n_pad);
        let mut pow_fwd = Vec::with_capacity(POW_BITS);
        let mut pow_bwd = Vec::with_capacity(POW_BITS);
        let mut pow_norm = Vec::with_capacity(POW_BITS);
        for k in 0..POW_BITS {
            let m = (1u64 << k) as f64;
            pow_fwd.push(lanes(&steps_of(parts, m, dt)));
            pow_bwd.push(lanes(&steps_of(parts, -m, dt)));
            pow_norm.push(parts.iter().map(|p| (p.rate() * m * dt).exp()).collect());
        }
        Self {
            fwd: lanes(&step),
            bwd: lanes(&back),
            pow_fwd,
            pow_bwd,
            pow_norm,
        }
    }
}

/// Applies `m` steps as a product of the power turns `pows[k] = R(±2^k)`; beyond the last
/// power, the last one repeatedly.
#[inline(always)]
fn jump(zeta: &mut [f64], m: usize, pows: &[Turn]) {
    let mut m = m;
    let mut k = 0;
    while m > 0 {
        let times = if k + 1 < pows.len() { m & 1 } else { m };
        for _ in 0..times {
            turn(zeta, &pows[k].0, &pows[k].1);
        }
        if k + 1 == pows.len() {
            break;
        }
        m >>= 1;
        k += 1;
    }
}

/// A step of every part, `(c, s)` per part, as lanes for [`turn`].
fn lanes_of(parts: &[Part], steps: &[(f64, f64)], n_pad: usize) -> Turn {
    let mut c = vec![[0.0; 4]; n_pad / 4];
    let mut sn = vec![[0.0; 4]; n_pad / 4];
    for (p, &(cp, sp)) in parts.iter().zip(steps) {
        match *p {
            Part::Real { at, .. } => c[at / 4][at % 4] = cp,
            Part::Plane { at, .. } => {
                // a' = c·a + s·b, b' = c·b - s·a.
                c[at / 4][at % 4] = cp;
                c[at / 4][at % 4 + 1] = cp;
                sn[at / 4][at % 4] = sp;
                sn[at / 4][at % 4 + 1] = -sp;
            }
        }
    }
    (c, sn)
}

/// `(c, s)` lanes of one linear map of the modal coordinates.
type Turn = (Vec<[f64; 4]>, Vec<[f64; 4]>);

/// `m` steps of every part, forward (`m > 0`) or back, from the exponentials:
/// `(e^{σ·m·dt}·cos ωm·dt, e^{σ·m·dt}·sin ωm·dt)` or `(e^{λ·m·dt}, 0)`.
fn steps_of(parts: &[Part], m: f64, dt: f64) -> Vec<(f64, f64)> {
    parts
        .iter()
        .map(|p| match *p {
            Part::Real { lambda, .. } => ((lambda * m * dt).exp(), 0.0),
            Part::Plane { sigma, omega, .. } => {
                let e = (sigma * m * dt).exp();
                let (sn, cs) = (omega * m * dt).sin_cos();
                (e * cs, e * sn)
            }
        })
        .collect()
}

/// `ζ'_i = c_i·ζ_i + s_i·ζ_{i^1}` lane by lane: every plane scaled and turned at once.
#[inline(always)]
fn turn(zeta: &mut [f64], c: &[[f64; 4]], s: &[[f64; 4]]) {
    let (z, _) = zeta.as_chunks_mut::<4>();
    for ((z, c), s) in z.iter_mut().zip(c).zip(s) {
        turn_lane(z, c, s);
    }
}

/// [`turn`] of one lane: each part's pair of coordinates swapped and summed in one expression,
/// which the compiler keeps as vector operations.
#[inline(always)]
pub(crate) fn turn_lane(z: &mut [f64; 4], c: &[f64; 4], s: &[f64; 4]) {
    let w = *z;
    *z = [
        c[0] * w[0] + s[0] * w[1],
        c[1] * w[1] + s[1] * w[0],
        c[2] * w[2] + s[2] * w[3],
        c[3] * w[3] + s[3] * w[2],
    ];
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::decay_bound::DecayBound;

    fn form_of(a: &Mat<f64>, dt: f64) -> Option<ModalForm> {
        let n = a.nrows();
        let b = Mat::<f64>::from_fn(n, 1, |r, _| if r + 1 == n { 1.0 } else { 0.0 });
        let cy = Mat::<f64>::identity(n, n);
        let dy = Mat::<f64>::zeros(n, 1);
        let disc = Discretized::new(a.as_ref(), b.as_ref(), dt);
        let evd = a.eigen().expect("eigen-decomposition");
        let lambda: Vec<c64> = (0..n).map(|i| evd.S()[i]).collect();
        ModalForm::new(&lambda, evd.U(), cy.as_ref(), dy.as_ref(), &disc)
    }

    /// A damped oscillator's free response in closed form (any vibrations text, e.g. Rao,
    /// Mechanical Vibrations, 6th ed., section 2.6): with `ω_d = ω·sqrt(1 - ζ²)`,
    /// `x(t) = e^{-ζωt}·(x0·cos ω_d t + (v0 + ζω·x0)/ω_d·sin ω_d t)`.
    #[test]
    fn jumps_and_steps_follow_the_closed_form_free_response() {
        let (w, z) = (9.0f64, 0.07f64);
        let a = faer::mat![[0.0, 1.0], [-w * w, -2.0 * z * w]];
        let dt = 1e-3;
        let form = form_of(&a, dt).expect("a well-separated pair is accurate");
        let (x0, v0) = (0.02, -0.3);
        let wd = w * (1.0 - z * z).sqrt();
        let exact = |t: f64| {
            let e = (-z * w * t).exp();
            let (s, c) = (wd * t).sin_cos();
            let x = e * (x0 * c + (v0 + z * w * x0) / wd * s);
            let v = e * (v0 * c - (w * x0 + z * v0) * w / wd * s);
            [x, v]
        };
        let mut zeta = vec![0.0; form.n_pad];
        form.to_modal(&[x0, v0], &mut zeta);
        let start = zeta.clone();
        let mut stepped = zeta.clone();
        let mut x = [0.0; 2];
        for m in [1usize, 7, 64, 1000, 4097] {
            let mut jumped = start.clone();
            form.advance(&mut jumped, m);
            form.to_state(&jumped, &mut x);
            let want = exact(m as f64 * dt);
            for r in 0..2 {
                assert!(
                    (x[r] - want[r]).abs() <= 1e-12 * 0.3,
                    "m = {m}: {x:?} vs {want:?}"
                );
                // The outputs are the states here (Cy = I).
                assert!((form.output(r, &jumped) - want[r]).abs() <= 1e-12 * 0.3);
            }
            // Back again to the start.
            form.retreat(&mut jumped, m);
            for (u, v) in jumped.iter().zip(&start) {
                assert!((u - v).abs() <= 1e-12 * start.iter().fold(0.0f64, |a, b| a.max(b.abs())));
            }
        }
        // 4097 single steps land where one jump does.
        for _ in 0..4097 {
            form.step(&mut stepped);
        }
        form.to_state(&stepped, &mut x);
        let want = exact(4097.0 * dt);
        assert!((x[0] - want[0]).abs() <= 1e-12 * 0.3 && (x[1] - want[1]).abs() <= 1e-12 * 0.3);
    }

    /// The envelope holds at every sample, and its time is its crossing.
    #[test]
    fn the_envelope_holds_and_its_time_is_its_crossing() {
        let (w, z) = (9.0f64, 0.07f64);
        let a = faer::mat![[0.0, 1.0], [-w * w, -2.0 * z * w]];
        let dt = 1e-3;
        let form = form_of(&a, dt).unwrap();
        let mut zeta = vec![0.0; form.n_pad];
        form.to_modal(&[0.02, -0.3], &mut zeta);
        let mut st = Stretch::default();
        form.stretch_from_modal(&zeta, &mut st);
        let mut terms = [Vec::new(), Vec::new()];
        for (r, t) in terms.iter_mut().enumerate() {
            form.terms(r, &st, t);
        }
        let mut z = st.zeta.clone();
        for k in 0..5000 {
            let tau = k as f64 * dt;
            for (r, t) in terms.iter().enumerate() {
                assert!(form.output(r, &z).abs() <= DecayBound(t).at(tau) * (1.0 + 1e-12));
            }
            form.step(&mut z);
        }
        let e = DecayBound(&terms[0]);
        let threshold = 0.01 * e.at(0.0);
        let t = e.falls_to(threshold).unwrap();
        assert!((e.at(t) - threshold).abs() <= 1e-9 * threshold);
        // One undamped part that alone exceeds the threshold: never.
        let undamped = faer::mat![[0.0, 1.0], [-w * w, 0.0]];
        let form = form_of(&undamped, dt).unwrap();
        form.to_modal(&[0.02, -0.3], &mut zeta);
        form.stretch_from_modal(&zeta, &mut st);
        let mut t = Vec::new();
        form.terms(0, &st, &mut t);
        assert_eq!(DecayBound(&t).falls_to(1e-3), None);
    }

    /// A defective matrix (a Jordan block) has no basis of eigenvectors: the form is refused,
    /// and the plant steps plainly.
    #[test]
    fn a_defective_matrix_is_refused() {
        let a = faer::mat![[-2.0, 1.0], [0.0, -2.0]];
        assert!(form_of(&a, 1e-3).is_none());
    }
}
