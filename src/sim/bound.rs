//! A bound on the free response, so that no decay time depends on a horizon that happened to be
//! too short.
//!
//! After the last tyre leaves the bump the motion is free, `x(t_e + τ) = e^{Aτ}·x(t_e)`. With
//! `A = V·Λ·V⁻¹`, an output row `c` follows `y(τ) = Σ_j α_j·e^{λ_j τ}`,
//! `α_j = (c·V)_j·(V⁻¹·x(t_e))_j`, so `|y(τ)| <= β(τ) = Σ_j |α_j|·e^{Re λ_j·τ}` for every later
//! time. `β` never rises; once it is below `ε·P` the signal can never again exceed the band. A
//! mode with `Re λ = 0` keeps `β` above `β_∞ = Σ_{undamped} |α_j|`: if that is at least `ε·P`
//! the signal never settles, and the reason names the mode.
//!
//! References: MODEL.md section 6.

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, c64};

use super::modal::{left_start, newton_crossing};

/// A mode counts as undamped when `-Re λ <= UNDAMPED_RTOL·|λ|` (ζ below 1e-9): eigen-solvers
/// return such modes with `Re λ` of order 1e-15·|λ| and either sign.
pub(crate) const UNDAMPED_RTOL: f64 = 1e-9;

/// Modal data of `(A, Cy)` for bounding free responses.
#[derive(Debug, Clone)]
pub struct ModalBound {
    lambda: Vec<c64>,
    /// `Cy·V`, one row per output.
    cv: Mat<c64>,
    /// `V⁻¹`.
    vinv: Mat<c64>,
}

/// Why a signal's bound never falls below its band.
#[derive(Debug, Clone, PartialEq)]
pub enum Unsettled {
    /// An undamped mode the signal can see.
    UndampedMode { frequency_hz: f64, amplitude: f64 },
    /// The bound decays, but too slowly for the horizon allowed.
    BeyondHorizon { horizon_s: f64 },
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

    /// `|α_j|` of output `row` for modal coordinates `z`.
    fn amplitudes(&self, row: usize, z: &[c64]) -> Vec<f64> {
        (0..z.len())
            .map(|j| (self.cv[(row, j)] * z[j]).norm())
            .collect()
    }

    /// `β(τ)` for output `row` given modal coordinates `z`.
    pub fn bound(&self, row: usize, z: &[c64], tau: f64) -> f64 {
        envelope(&self.amplitudes(row, z), &self.lambda, tau)
    }

    /// The smallest `τ` in `[0, max_tau]` with `β(τ) <= threshold` (to 1e-12 relative, by
    /// Newton's method on `ln β`), or why there is none.
    pub fn settle_time(
        &self,
        row: usize,
        z: &[c64],
        threshold: f64,
        max_tau: f64,
    ) -> Result<f64, Unsettled> {
        let amps = self.amplitudes(row, z);
        let mut undamped = 0.0;
        let mut worst = (0.0, 0.0);
        for (a, l) in amps.iter().zip(&self.lambda) {
            if -l.re <= UNDAMPED_RTOL * l.norm() {
                undamped += a;
                if *a > worst.0 {
                    worst = (*a, l.norm() / std::f64::consts::TAU);
                }
            }
        }
        if undamped >= threshold {
            return Err(Unsettled::UndampedMode {
                frequency_hz: worst.1,
                amplitude: undamped,
            });
        }
        let beta = |tau: f64| envelope(&amps, &self.lambda, tau);
        if beta(0.0) <= threshold {
            return Ok(0.0);
        }
        if beta(max_tau) > threshold {
            return Err(Unsettled::BeyondHorizon { horizon_s: max_tau });
        }
        let with_slope = |tau: f64| {
            amps.iter()
                .zip(&self.lambda)
                .fold((0.0, 0.0), |(b, db), (a, l)| {
                    let rate = l.re.min(0.0);
                    let term = a * (rate * tau).exp();
                    (b + term, db + rate * term)
                })
        };
        let terms = amps
            .iter()
            .zip(&self.lambda)
            .map(|(a, l)| (*a, l.re.min(0.0)));
        let start = left_start(terms, threshold);
        Ok(newton_crossing(with_slope, threshold, start).map_or(max_tau, |t| t.min(max_tau)))
    }
}

/// `Σ_j |α_j|·e^{Re λ_j·τ}`; a mode with `Re λ > 0` from round-off counts as undamped.
fn envelope(amps: &[f64], lambda: &[c64], tau: f64) -> f64 {
    amps.iter()
        .zip(lambda)
        .map(|(a, l)| a * (l.re.min(0.0) * tau).exp())
        .sum()
}
