//! The envelope of a free response: a sum of decaying exponentials that bounds a signal from above
//! for all later time, and when it falls to a threshold.
//!
//! After the last input, an output of a linear system is `y(τ) = Σ_j Re(α_j·e^{λ_j·τ})`, so
//! `|y(τ)| <= β(τ) = Σ_j |α_j|·e^{Re λ_j·τ}`. Each [`Term`] is one `(|α_j|, λ_j)`: a mode of the
//! complex eigen-decomposition, or a part (a real mode or the plane of a complex pair) of the
//! real modal form. `β` never rises, so once it is below `ε·P` the signal can never again leave
//! its band. A term with `Re λ = 0` (to within [`UNDAMPED_RTOL`]) never decays: if those terms
//! alone reach the threshold, the signal never settles, and the reason names the mode.
//!
//! The time it falls to the threshold solves `ln β(τ) = ln threshold` by Newton's method. `ln β` is a
//! log-sum-exp of lines in `τ`, hence convex and falling, so Newton's iterates rise
//! monotonically to the root from any start at or before it; the start is the latest time at
//! which one term alone still exceeds the threshold (`β` is at least each of its terms).
//!
//! References: docs/physics.md section 6; S. Boyd, L. Vandenberghe, *Convex Optimization*, 2004,
//! section 3.1.5 (log-sum-exp is convex).

/// A mode counts as undamped when `-Re λ <= UNDAMPED_RTOL·|λ|` (ζ below 1e-9): eigen-solvers
/// return such modes with `Re λ` of order 1e-15·|λ| and either sign.
pub const UNDAMPED_RTOL: f64 = 1e-9;

/// One exponential of the envelope: `amplitude·e^{rate·τ}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    /// `|α|`, in the signal's unit.
    pub amplitude: f64,
    /// `Re λ`, 1/s, as the eigen-solver gives it (round-off may leave a small positive value
    /// for an undamped mode; the envelope uses `min(Re λ, 0)`).
    pub re: f64,
    /// `|λ|`, 1/s.
    pub modulus: f64,
}

impl Term {
    /// The decay rate the envelope uses, `min(Re λ, 0)`, 1/s.
    pub fn rate(&self) -> f64 {
        self.re.min(0.0)
    }

    /// Whether the term counts as undamped ([`UNDAMPED_RTOL`]).
    pub fn is_undamped(&self) -> bool {
        -self.re <= UNDAMPED_RTOL * self.modulus
    }
}

/// Why a signal's envelope never falls below its band.
#[derive(Debug, Clone, PartialEq)]
pub enum Unsettled {
    /// Undamped modes the signal can see: the largest one's frequency and their total amplitude.
    UndampedMode { frequency_hz: f64, amplitude: f64 },
    /// The envelope decays, but too slowly for the horizon allowed, s.
    BeyondHorizon { horizon_s: f64 },
    /// A tyre still leaves the road at the end of the horizon allowed, s, so the motion never
    /// becomes the free response the envelope bounds.
    StillSwitching { horizon_s: f64 },
}

/// `β(τ) = Σ amplitude·e^{rate·τ}` over a list of terms.
#[derive(Debug, Clone, Copy)]
pub struct DecayBound<'a>(pub &'a [Term]);

impl DecayBound<'_> {
    /// `β(τ)`.
    ///
    /// ```
    /// use speedbump::sim::decay_bound::{DecayBound, Term};
    /// let t = [Term { amplitude: 2.0, re: -1.0, modulus: 5.0 }];
    /// assert!((DecayBound(&t).at(1.0) - 2.0 * (-1.0f64).exp()).abs() < 1e-15);
    /// ```
    pub fn at(&self, tau: f64) -> f64 {
        self.with_slope(tau).0
    }

    /// `β(τ)` and `dβ/dτ`.
    fn with_slope(&self, tau: f64) -> (f64, f64) {
        let (mut b, mut db) = (0.0, 0.0);
        for t in self.0 {
            let term = t.amplitude * (t.rate() * tau).exp();
            b += term;
            db += t.rate() * term;
        }
        (b, db)
    }

    /// The undamped share of the envelope, which it never falls below: the total amplitude of
    /// the undamped terms and the frequency (Hz) of the largest one.
    pub fn floor(&self) -> (f64, f64) {
        let mut floor = 0.0;
        let mut worst = (0.0, 0.0);
        for t in self.0.iter().filter(|t| t.is_undamped()) {
            floor += t.amplitude;
            if t.amplitude > worst.0 {
                worst = (t.amplitude, t.modulus / std::f64::consts::TAU);
            }
        }
        (floor, worst.1)
    }

    /// The first `τ >= 0` beyond which `β <= threshold` for good: `Some(0.0)` if it starts
    /// there, `None` if the undamped floor stays above it.
    ///
    /// ```
    /// use speedbump::sim::decay_bound::{DecayBound, Term};
    /// // One damped mode: τ = ln(|α|/threshold)/ζω.
    /// let t = [Term { amplitude: 3.0, re: -0.5, modulus: 10.0 }];
    /// let tau = DecayBound(&t).falls_to(0.03).unwrap();
    /// assert!((tau - (100.0f64).ln() / 0.5).abs() < 1e-9);
    /// ```
    pub fn falls_to(&self, threshold: f64) -> Option<f64> {
        if self.floor().0 > threshold {
            return None;
        }
        self.newton(threshold)
    }

    /// The smallest `τ` in `[0, max_tau]` with `β(τ) <= threshold`, or why there is none.
    pub fn settle(&self, threshold: f64, max_tau: f64) -> Result<f64, Unsettled> {
        let (floor, frequency_hz) = self.floor();
        if floor >= threshold {
            return Err(Unsettled::UndampedMode {
                frequency_hz,
                amplitude: floor,
            });
        }
        if self.at(0.0) <= threshold {
            return Ok(0.0);
        }
        if self.at(max_tau) > threshold {
            return Err(Unsettled::BeyondHorizon { horizon_s: max_tau });
        }
        Ok(self.newton(threshold).map_or(max_tau, |t| t.min(max_tau)))
    }

    /// The latest time at which a single term alone still exceeds `threshold`: a start at or
    /// before the root, from which Newton's iterates rise to it.
    fn left_start(&self, threshold: f64) -> f64 {
        self.0
            .iter()
            .filter(|t| t.rate() < 0.0 && t.amplitude > threshold)
            .map(|t| (t.amplitude / threshold).ln() / -t.rate())
            .fold(0.0, f64::max)
    }

    /// Newton's method on `ln β(τ) = ln threshold` from [`Self::left_start`]; `None` where `β`
    /// levels off above the threshold.
    fn newton(&self, threshold: f64) -> Option<f64> {
        let mut tau = self.left_start(threshold);
        for _ in 0..200 {
            let (b, db) = self.with_slope(tau);
            if b <= threshold {
                return Some(tau);
            }
            if db >= 0.0 {
                return None;
            }
            // β/β' is the step in τ per unit of ln β.
            let step = (b.ln() - threshold.ln()) * b / -db;
            if !step.is_finite() {
                return None;
            }
            tau += step;
            if step <= 1e-12 * tau.max(1.0) {
                return Some(tau);
            }
        }
        Some(tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two modes: the crossing is where their sum meets the threshold (checked by evaluating
    /// the sum there), never before the single-term start.
    #[test]
    fn crossing_of_two_modes_is_where_their_sum_meets_the_threshold() {
        let t = [
            Term {
                amplitude: 1.0,
                re: -0.3,
                modulus: 9.0,
            },
            Term {
                amplitude: 4.0,
                re: -2.0,
                modulus: 60.0,
            },
        ];
        let e = DecayBound(&t);
        let tau = e.falls_to(0.01).unwrap();
        assert!((e.at(tau) - 0.01).abs() <= 1e-9 * 0.01);
        assert!(tau >= (1.0f64 / 0.01).ln() / 0.3);
        assert_eq!(e.settle(0.01, 1e3), Ok(tau));
        assert_eq!(
            e.settle(0.01, 1.0),
            Err(Unsettled::BeyondHorizon { horizon_s: 1.0 })
        );
        assert_eq!(e.settle(10.0, 1.0), Ok(0.0));
    }

    /// An undamped term (ζ below 1e-9) that alone reaches the threshold never settles; the
    /// reason names its frequency.
    #[test]
    fn an_undamped_term_never_settles() {
        let w = 56.4;
        let t = [
            Term {
                amplitude: 0.5,
                re: 1e-15,
                modulus: w,
            },
            Term {
                amplitude: 3.0,
                re: -1.0,
                modulus: 10.0,
            },
        ];
        let e = DecayBound(&t);
        assert_eq!(e.falls_to(0.1), None);
        assert_eq!(
            e.settle(0.1, 100.0),
            Err(Unsettled::UndampedMode {
                frequency_hz: w / std::f64::consts::TAU,
                amplitude: 0.5
            })
        );
        // Below the floor's reach the damped part decides.
        let tau = e.falls_to(0.6).unwrap();
        assert!((e.at(tau) - 0.6).abs() <= 1e-9);
    }
}
