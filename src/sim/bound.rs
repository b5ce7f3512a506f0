//! A bound on the free response from the complex eigen-decomposition of `A`, for plain stepping.
//!
//! After the last tyre leaves the bump the motion is free, `x(t_e + τ) = e^{Aτ}·x(t_e)`. With
//! `A = V·Λ·V⁻¹`, an output row `c` follows `y(τ) = Σ_j α_j·e^{λ_j τ}`,
//! `α_j = (c·V)_j·(V⁻¹·x(t_e))_j`: one [`Term`] per eigenvalue, whose [`DecayBound`](super::decay_bound::DecayBound) bounds `|y|`
//! for every later time. The fast path bounds the same response from the real modal form
//! ([`super::modal::ModalForm`]); this form serves every plant, including those whose
//! eigenvectors are too ill-conditioned for that.
//!
//! References: docs/physics.md section 6.

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, c64};

use super::decay_bound::Term;

/// Modal data of `(A, Cy)` for bounding free responses.
#[derive(Debug, Clone)]
pub struct ModalBound {
    lambda: Vec<c64>,
    /// `Cy·V`, one row per output.
    cv: Mat<c64>,
    /// `V⁻¹`.
    vinv: Mat<c64>,
}

impl ModalBound {
    /// From the eigen-decomposition `(λ, V)` of `A` and the output map `Cy`.
    pub fn new(lambda: Vec<c64>, v: MatRef<'_, c64>, cy: MatRef<'_, f64>) -> Self {
        let n = v.nrows();
        let cyc = Mat::<c64>::from_fn(cy.nrows(), cy.ncols(), |r, c| c64::new(cy[(r, c)], 0.0));
        let cv = &cyc * v;
        let vinv = v.partial_piv_lu().solve(Mat::<c64>::identity(n, n));
        Self { lambda, cv, vinv }
    }

    /// Modal coordinates `V⁻¹·x` of a state.
    pub fn modal_coordinates(&self, x: &[f64]) -> Vec<c64> {
        let n = x.len();
        (0..n)
            .map(|j| (0..n).map(|k| self.vinv[(j, k)] * x[k]).sum())
            .collect()
    }

    /// The envelope terms `(|α_j|, λ_j)` of output `row` for modal coordinates `z`.
    pub fn terms(&self, row: usize, z: &[c64]) -> Vec<Term> {
        (0..z.len())
            .map(|j| Term {
                amplitude: (self.cv[(row, j)] * z[j]).norm(),
                re: self.lambda[j].re,
                modulus: self.lambda[j].norm(),
            })
            .collect()
    }
}
