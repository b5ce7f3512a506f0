//! Rough road profiles after ISO 8608:2016: random heights with a power-law displacement PSD.
//!
//! ISO 8608:2016 (*Mechanical vibration — Road surface profiles — Reporting of measured data*)
//! describes a road's unevenness by the one-sided displacement power spectral density
//! `G_d(n) = G_d(n_0)·(n/n_0)^(-w)` over the spatial frequency `n` (cycles/m), with the
//! reference frequency `n_0 = 0.1` cycles/m and the waviness `w = 2`. Its classes A to H are
//! bands of `G_d(n_0)` a factor 4 wide; a class is represented here by the band's geometric
//! mean, `G_d(n_0) = 16·4^k·1e-6` m³ for `k = 0` (A) to `k = 7` (H). The power-law form goes
//! back to Dodds & Robson (1973).
//!
//! A profile is realised as a sum of harmonics with deterministic amplitudes and independent
//! uniform random phases (the spectral representation used throughout vehicle-road studies;
//! Cebon 1999, chapter 4): on a periodic grid of `N` points, spacing `dx`, length `L = N·dx`,
//! harmonic `k` has the frequency `n_k = k/L`, the phase `φ_k` and the amplitude `A_k` that
//! carries the power of its cell of the frequency axis, `[(k - ½)·Δn, (k + ½)·Δn]` with
//! `Δn = 1/L`: `A_k²/2 = ∫ G_d(n) dn` over the cell clipped to the band `[n_lo, n_hi]` (0 for a
//! cell outside it). The height is `z(x_j) = Σ_k A_k·cos(2π·n_k·x_j + φ_k)`. One inverse real
//! FFT evaluates the sum at all `N` nodes at once. Since the phases are uniform and the
//! amplitudes fixed, every realisation's variance over the periodic grid is exactly
//! `Σ A_k²/2`, and since the cells tile the band that is the band integral `∫ G_d dn` itself;
//! what varies from one realisation to the next is the waveform, and the variance over a window
//! shorter than `L`. (The common alternative, `A_k = sqrt(2·G_d(n_k)·Δn)` for the bins inside
//! the band, is a rectangle rule whose error sits in the lowest bins, where the power is: every
//! road up to 163 m at the default band and spacing has `L = 163.84 m` and would get 5.7 % too
//! much variance, one of 164 to 327 m 7.0 % too little.)
//!
//! `N` is the smallest power of two that holds the requested profile and is at least
//! `1/(n_lo·dx)`, so that `L >= 1/n_lo` and the band's longest wavelength fits on the grid.
//! The harmonic at the Nyquist frequency `N/(2L)` is left out: on the nodes it degenerates to
//! `A·cos φ·(-1)^j`, whose power depends on its phase.
//!
//! Reproducibility: a realisation depends on (road, seed, case, grid) only. The phases come
//! from a `ChaCha8Rng` built by `seed_from_u64(seed)`, `set_stream(case)` and
//! `set_word_pos(`[`ROAD_WORD_POS`]`)`; `φ_k = 2π·u_k`, `u_k` the `k`-th `f64` drawn (uniform on
//! `[0, 1)`), one draw for every bin from `k = 1`, in band or not, so a bin's phase does not
//! depend on the band's lower end. The grid depends on the length: two lengths that give the
//! same `N` give profiles that agree on their common part, a length that needs a larger `N`
//! gives a different profile.
//!
//! References: ISO 8608:2016; C. J. Dodds, J. D. Robson, "The description of road surface
//! roughness", *Journal of Sound and Vibration* 31(2), 1973, 175–183; D. Cebon, *Handbook of
//! Vehicle-Road Interaction*, Swets & Zeitlinger, 1999.

use std::cell::RefCell;
use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use realfft::RealFftPlanner;
use realfft::num_complex::Complex;

/// ISO 8608 reference spatial frequency `n_0`, cycles/m.
pub const N0: f64 = 0.1;

/// Default band `(n_lo, n_hi)` over which a profile is realised, cycles/m: wavelengths from
/// 100 m down to 0.1 m.
pub const DEFAULT_BAND: (f64, f64) = (0.01, 10.0);

/// Default sample spacing of a realised profile, m: the default band's top (10 cycles/m) gets
/// 10 samples per wavelength, so the linear interpolant between them keeps its shape.
pub const DEFAULT_DX: f64 = 0.01;

/// Largest waviness `w` accepted (ISO 8608 uses 2; measured roads lie roughly between 1.5 and
/// 3.5).
pub const MAX_WAVINESS: f64 = 5.0;

/// Largest periodic grid the band's lower end may ask for, points (32 MiB of heights): it caps
/// the memory a band reaching very long wavelengths would take.
pub const MAX_GRID_POINTS: usize = 1 << 22;

/// Word position, in 32-bit words, at which the phases start in the `(seed, case)` ChaCha8
/// stream: half-way along its 2^68 words, so a generator for other per-case draws built the
/// same way from `(seed, case)` and read from its start never yields the road's numbers.
pub const ROAD_WORD_POS: u128 = 1 << 67;

/// The class letters in order of `k`, `G_d(n_0) = 16·4^k·1e-6` m³.
const CLASS_LETTERS: &str = "ABCDEFGH";

/// Relative slack when counting whole sample steps, so that a length (or wavelength) that is a
/// whole number of steps up to rounding, like 100 m / 0.01 m, does not gain a step.
const STEP_SLACK: f64 = 1e-9;

/// Relative slack on the Nyquist test, so that a band ending exactly at `1/(2·dx)` (say 10
/// cycles/m at 0.05 m) is not refused over the rounding of `1/(2·dx)`.
const NYQUIST_SLACK: f64 = 1e-12;

thread_local! {
    /// One FFT planner per thread: it caches each grid length's plan and twiddle factors, so
    /// the many realisations of a study pay for planning once per length (a few power-of-two
    /// lengths in practice), without locking between worker threads.
    static PLANNER: RefCell<RealFftPlanner<f64>> = RefCell::new(RealFftPlanner::new());
}

/// An ISO 8608 road: the displacement PSD `G_d(n) = gd_n0·(n/N0)^(-w)` over `band`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoughRoad {
    /// `G_d(n_0)`, the PSD at `n_0 = 0.1` cycles/m, m³ (m² per cycle/m).
    pub gd_n0: f64,
    /// Waviness `w`, the PSD's negative log-log slope (dimensionless; ISO 8608: 2).
    pub w: f64,
    /// `(n_lo, n_hi)`, the spatial frequencies realised, cycles/m.
    pub band: (f64, f64),
}

impl RoughRoad {
    /// The ISO 8608 class `name`, "A" to "H" in either case, at its geometric-mean `G_d(n_0)`,
    /// `w = 2` and [`DEFAULT_BAND`]; `None` for any other name.
    pub fn class(name: &str) -> Option<RoughRoad> {
        let mut chars = name.chars();
        let (Some(letter), None) = (chars.next(), chars.next()) else {
            return None;
        };
        let k = CLASS_LETTERS.find(letter.to_ascii_uppercase())?;
        // 16·4^k µm³ as an integer over 1e6, so that class B is exactly the literal 64e-6.
        let micro = 16u64 << (2 * k);
        Some(RoughRoad {
            gd_n0: micro as f64 / 1e6,
            w: 2.0,
            band: DEFAULT_BAND,
        })
    }

    /// The class names [`class`](RoughRoad::class) accepts, for error messages.
    pub fn class_names() -> &'static str {
        "A, B, C, D, E, F, G or H"
    }

    /// `G_d(n)`, m³ (m² per cycle/m), at the spatial frequency `n > 0`, cycles/m (the power
    /// law, whether or not `n` lies in the band).
    pub fn psd(&self, n: f64) -> f64 {
        self.gd_n0 * (n / N0).powf(-self.w)
    }

    /// `∫ G_d(n) dn` over the band, m²: the variance of the heights the band describes.
    ///
    /// Closed form `G_d(n_0)·n_0·(n_lo/n_0)^(1-w)·(r^(1-w) - 1)/(1-w)` with `r = n_hi/n_lo`,
    /// which is `G_d(n_0)·n_0·ln r` at `w = 1`.
    pub fn band_variance(&self) -> f64 {
        let (lo, hi) = self.band;
        self.integral(lo, hi)
    }

    /// The power of harmonic `k` of a grid whose bins are `dn` apart, m²: `∫ G_d(n) dn` over its
    /// cell `[(k - ½)·dn, (k + ½)·dn]` clipped to the band (0 for a cell outside it). The cells
    /// tile the frequency axis, so the powers of the bins `0 < k < N/2` add up to the band
    /// integral ([`band_variance`](RoughRoad::band_variance)) for any band below the Nyquist
    /// bin's cell.
    pub fn cell_power(&self, k: usize, dn: f64) -> f64 {
        let (lo, hi) = self.band;
        let a = ((k as f64 - 0.5) * dn).max(lo);
        let b = ((k as f64 + 0.5) * dn).min(hi);
        if a < b { self.integral(a, b) } else { 0.0 }
    }

    /// `∫ G_d(n) dn` from `lo` to `hi`, `0 < lo < hi`, m².
    fn integral(&self, lo: f64, hi: f64) -> f64 {
        let a = 1.0 - self.w;
        let log_ratio = (hi / lo).ln();
        // (r^a - 1)/a through expm1: no cancellation as w nears 1, and exactly ln r at w = 1.
        let shape = if a == 0.0 {
            log_ratio
        } else {
            (a * log_ratio).exp_m1() / a
        };
        self.gd_n0 * N0 * (lo / N0).powf(a) * shape
    }

    /// Checks the road and the sample spacing `dx` (m) it is to be realised at: `G_d(n_0)`
    /// positive and finite, `w` in `(0, 5]`, `0 < n_lo < n_hi` finite, `dx` positive and
    /// finite, `n_hi` at most the Nyquist frequency `1/(2·dx)`, and a band whose lower end
    /// needs at most [`MAX_GRID_POINTS`] grid points. The message names the valid range.
    pub fn validate(&self, dx: f64) -> Result<(), String> {
        let (lo, hi) = self.band;
        if !(self.gd_n0 > 0.0 && self.gd_n0.is_finite()) {
            return Err(format!(
                "the road's G_d(n0) must be positive and finite, in m³ (class A is 16e-6, \
                 class H 262144e-6), got {}",
                self.gd_n0
            ));
        }
        if !(self.w > 0.0 && self.w <= MAX_WAVINESS) {
            return Err(format!(
                "the waviness w must be in (0, {MAX_WAVINESS}] (ISO 8608: 2), got {}",
                self.w
            ));
        }
        if !(dx > 0.0 && dx.is_finite()) {
            return Err(format!(
                "the road's sample spacing must be positive and finite, in m (default \
                 {DEFAULT_DX}), got {dx}"
            ));
        }
        let nyquist = 0.5 / dx;
        if !(lo > 0.0 && lo < hi && hi.is_finite()) {
            return Err(format!(
                "the band must satisfy 0 < n_lo < n_hi <= {}, in cycles/m (default {} to {}), \
                 got {lo} to {hi}",
                num(nyquist),
                DEFAULT_BAND.0,
                DEFAULT_BAND.1
            ));
        }
        if hi > nyquist * (1.0 + NYQUIST_SLACK) {
            return Err(format!(
                "the band's upper end {hi} cycles/m is finer than a {dx} m sample spacing can \
                 represent: at most {} cycles/m",
                num(nyquist)
            ));
        }
        if 1.0 / (lo * dx) > MAX_GRID_POINTS as f64 {
            return Err(format!(
                "the band's lower end {lo} cycles/m (a wavelength of {} m) needs a periodic \
                 grid of more than {MAX_GRID_POINTS} points at a {dx} m sample spacing: at \
                 least {} cycles/m",
                num(1.0 / lo),
                num(1.0 / (MAX_GRID_POINTS as f64 * dx))
            ));
        }
        Ok(())
    }

    /// One realisation for `(seed, case)`: heights (m) at `x0 + j·dx` (m), `j = 0..=ceil(length
    /// / dx)`, the first part of the periodic harmonic sum described in the module docs.
    ///
    /// The heights do not depend on `x0`, which only places them. Costs one inverse FFT of the
    /// grid (16384 points for 100 m at 0.01 m) and `8·N` bytes while it runs; the returned
    /// vector holds the requested samples only.
    ///
    /// # Panics
    ///
    /// If [`validate(dx)`](RoughRoad::validate) fails, or `length` (m) is negative or not
    /// finite: call `validate` on user input first.
    pub fn realise(&self, seed: u64, case: u64, x0: f64, length: f64, dx: f64) -> RoughProfile {
        if let Err(why) = self.validate(dx) {
            panic!("RoughRoad::realise on an invalid road: {why}");
        }
        assert!(
            length >= 0.0 && length.is_finite(),
            "RoughRoad::realise: the length must be finite and at least 0 m, got {length}"
        );
        let points = whole_steps(length / dx) + 1;
        let grid = self.grid_len(points, dx);
        let mut heights = self.periodic(seed, case, grid, dx);
        heights.truncate(points);
        heights.shrink_to_fit();
        RoughProfile { x0, dx, heights }
    }

    /// Periodic grid length `N` for `points` samples at spacing `dx` (m): the smallest power of
    /// two holding them and at least `1/(n_lo·dx)`, so that the period is at least `1/n_lo`.
    fn grid_len(&self, points: usize, dx: f64) -> usize {
        let band_points = whole_steps(1.0 / (self.band.0 * dx));
        points
            .max(band_points)
            .max(2)
            .checked_next_power_of_two()
            .expect("the road is too long for a periodic grid in memory")
    }

    /// The full periodic realisation, `grid` heights (m) at spacing `dx` (m), one period.
    fn periodic(&self, seed: u64, case: u64, grid: usize, dx: f64) -> Vec<f64> {
        let inverse = PLANNER.with(|planner| planner.borrow_mut().plan_fft_inverse(grid));
        let mut spectrum = inverse.make_input_vec();
        self.fill_spectrum(seed, case, dx, &mut spectrum);
        let mut heights = inverse.make_output_vec();
        // The buffers come from the plan itself and the DC and Nyquist bins are exactly zero,
        // so neither a length nor an imaginary-part error can arise.
        inverse
            .process(&mut spectrum, &mut heights)
            .expect("inverse FFT of a well-formed half spectrum");
        heights
    }

    /// Fills the half spectrum (`N/2 + 1` bins, zeroed) of an `N`-point grid at spacing `dx`
    /// (m): bin `k`, `0 < k < N/2`, whose cell meets the band gets `(A_k/2)·e^(iφ_k)` with
    /// `A_k²/2` its [`cell_power`](RoughRoad::cell_power). The unnormalised inverse real FFT adds
    /// each bin and its Hermitian mirror, `2·Re[(A_k/2)·e^(i(2πkj/N + φ_k))]`, which is
    /// `A_k·cos(2π·n_k·x_j + φ_k)` at `x_j = j·dx`.
    fn fill_spectrum(&self, seed: u64, case: u64, dx: f64, spectrum: &mut [Complex<f64>]) {
        let nyquist_bin = spectrum.len() - 1;
        let period = 2.0 * nyquist_bin as f64 * dx;
        let dn = 1.0 / period;
        let hi = self.band.1;
        let mut rng = phase_rng(seed, case);
        // DC (n = 0 is below any band) and Nyquist (see the module docs) stay zero.
        for (k, bin) in spectrum.iter_mut().enumerate().take(nyquist_bin).skip(1) {
            if (k as f64 - 0.5) * dn >= hi {
                break;
            }
            // Drawn below the band too, so that bin k always takes the k-th draw.
            let phase = TAU * rng.random::<f64>();
            let power = self.cell_power(k, dn);
            if power > 0.0 {
                *bin = Complex::from_polar(0.5 * (2.0 * power).sqrt(), phase);
            }
        }
    }
}

/// The phase generator of `(seed, case)`: `ChaCha8Rng::seed_from_u64(seed)`, stream `case`,
/// from word [`ROAD_WORD_POS`].
fn phase_rng(seed: u64, case: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(case);
    rng.set_word_pos(ROAD_WORD_POS);
    rng
}

/// `ceil(steps)` for `steps >= 0`, less a relative [`STEP_SLACK`] so that rounding of a whole
/// number does not add one.
fn whole_steps(steps: f64) -> usize {
    // The float-to-int cast saturates; the callers pass finite, non-negative values.
    (steps * (1.0 - STEP_SLACK)).ceil() as usize
}

/// `x` to six significant digits, printed without an exponent or trailing zeros, for computed
/// limits in messages (so that `1/(2·0.02)` prints as 25, not 25.000000000000004).
fn num(x: f64) -> String {
    match format!("{x:.5e}").parse::<f64>() {
        Ok(rounded) => format!("{rounded}"),
        Err(_) => format!("{x}"),
    }
}

/// A realised rough profile: `heights[j]` (m) at `x0 + j·dx` (m), linearly interpolated
/// between the samples and held at the end values outside them.
#[derive(Debug, Clone, PartialEq)]
pub struct RoughProfile {
    /// Position of the first sample, m.
    pub x0: f64,
    /// Sample spacing, m (positive).
    pub dx: f64,
    /// Heights at `x0 + j·dx`, m; an empty vector reads as a flat road at 0.
    pub heights: Vec<f64>,
}

/// [`RoughProfile::eval`] of the profile `heights` at `x0 + j·dx`, with the slope of segment
/// `j` (rising `rise`) from `slope(j, rise)`.
#[inline(always)]
fn interpolate(
    x0: f64,
    dx: f64,
    heights: &[f64],
    x: f64,
    slope: impl Fn(usize, f64) -> f64,
) -> (f64, f64) {
    let (Some(&first), Some(&last)) = (heights.first(), heights.last()) else {
        return (0.0, 0.0);
    };
    let last_index = heights.len() - 1;
    let t = (x - x0) / dx;
    if t < 0.0 {
        return (first, 0.0);
    }
    if t >= last_index as f64 {
        return (last, 0.0);
    }
    // 0 <= t < last_index here (a NaN `t` falls through to j = 0 and yields NaN), so the
    // truncation is the floor.
    let j = t as usize;
    let (h0, h1) = (heights[j], heights[j + 1]);
    let rise = h1 - h0;
    (h0 + (t - j as f64) * rise, slope(j, rise))
}

/// A [`RoughProfile`] with its segments' slopes at hand ([`RoughProfile::with_slopes`]).
#[derive(Debug, Clone)]
pub struct Sloped {
    x0: f64,
    dx: f64,
    heights: Vec<f64>,
    slopes: Vec<f64>,
}

impl Sloped {
    /// [`RoughProfile::eval`], bit for bit.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        interpolate(self.x0, self.dx, &self.heights, x, |j, _| self.slopes[j])
    }

    /// [`Self::eval`] at every point of `xs`, which do not decrease, into the heights `h` and
    /// slopes `dh` (of the same length), bit for bit. Where every point lies inside the
    /// samples, an x86-64 processor with AVX2 evaluates four at a time.
    pub fn eval_rising(&self, xs: &[f64], h: &mut [f64], dh: &mut [f64]) {
        assert!(h.len() == xs.len() && dh.len() == xs.len());
        #[cfg(target_arch = "x86_64")]
        {
            if self.inside(xs) && std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor has AVX2, and every point's segment `j` has
                // `j + 1 < heights.len() <= i32::MAX` (`inside`), so every gather is in bounds.
                return unsafe { self.eval_inside_avx2(xs, h, dh) };
            }
        }
        for ((x, h), dh) in xs.iter().zip(h).zip(dh) {
            (*h, *dh) = self.eval(*x);
        }
    }

    /// Whether `interpolate` takes every point of the non-decreasing `xs` inside the samples
    /// (`0 <= t < last_index`), with every index fitting an `i32`.
    fn inside(&self, xs: &[f64]) -> bool {
        let (Some(&first), Some(&last)) = (xs.first(), xs.last()) else {
            return false;
        };
        let last_index = self.heights.len().saturating_sub(1);
        let t = |x: f64| (x - self.x0) / self.dx;
        self.heights.len() <= i32::MAX as usize && t(first) >= 0.0 && t(last) < last_index as f64
    }

    /// `interpolate`'s arithmetic four points at a time: `t = (x - x0)/dx`, `j = ⌊t⌋` (the
    /// truncation, as `t >= 0`), `h = h_j + (t - j)·(h_{j+1} - h_j)`, the slope of segment `j`.
    ///
    /// # Safety
    /// The processor has AVX2, and [`Self::inside`] holds for `xs`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn eval_inside_avx2(&self, xs: &[f64], h: &mut [f64], dh: &mut [f64]) {
        use std::arch::x86_64::*;
        let (x0, dx) = (_mm256_set1_pd(self.x0), _mm256_set1_pd(self.dx));
        let (heights, slopes) = (self.heights.as_ptr(), self.slopes.as_ptr());
        let (xs4, rest) = xs.as_chunks::<4>();
        let (h4, _) = h.as_chunks_mut::<4>();
        let (dh4, _) = dh.as_chunks_mut::<4>();
        for ((x, h), dh) in xs4.iter().zip(h4).zip(dh4) {
            // SAFETY: four values read from and written to arrays of four.
            let x = unsafe { _mm256_loadu_pd(x.as_ptr()) };
            let t = _mm256_div_pd(_mm256_sub_pd(x, x0), dx);
            let jf = _mm256_floor_pd(t);
            let j = _mm256_cvttpd_epi32(jf);
            // SAFETY: every `j` is a segment of the profile (`inside`).
            let (h0, h1, slope) = unsafe {
                (
                    _mm256_i32gather_pd::<8>(heights, j),
                    _mm256_i32gather_pd::<8>(heights.add(1), j),
                    _mm256_i32gather_pd::<8>(slopes, j),
                )
            };
            let v = _mm256_add_pd(
                h0,
                _mm256_mul_pd(_mm256_sub_pd(t, jf), _mm256_sub_pd(h1, h0)),
            );
            // SAFETY: as the load.
            unsafe {
                _mm256_storeu_pd(h.as_mut_ptr(), v);
                _mm256_storeu_pd(dh.as_mut_ptr(), slope);
            }
        }
        let done = xs.len() - rest.len();
        for ((x, h), dh) in rest.iter().zip(&mut h[done..]).zip(&mut dh[done..]) {
            (*h, *dh) = self.eval(*x);
        }
    }
}

impl RoughProfile {
    /// Height at `x` (m), m: linear interpolation, the end values outside the samples.
    pub fn height(&self, x: f64) -> f64 {
        self.eval(x).0
    }

    /// `(height m, slope m/m)` at `x` (m). The slope is the interpolant's: the slope of the
    /// segment starting at `x` on a node (the right derivative), 0 outside the samples and at
    /// the last one.
    pub fn eval(&self, x: f64) -> (f64, f64) {
        interpolate(self.x0, self.dx, &self.heights, x, |_, rise| rise / self.dx)
    }

    /// The profile with each segment's slope worked out once, for evaluating it at many more
    /// points than it has samples; it gives [`Self::eval`]'s values bit for bit.
    pub fn with_slopes(&self) -> Sloped {
        Sloped {
            x0: self.x0,
            dx: self.dx,
            heights: self.heights.clone(),
            slopes: self
                .heights
                .windows(2)
                .map(|h| (h[1] - h[0]) / self.dx)
                .collect(),
        }
    }

    /// Population variance of the heights, m² (0 for no samples).
    pub fn variance(&self) -> f64 {
        let count = self.heights.len() as f64;
        if self.heights.is_empty() {
            return 0.0;
        }
        let mean = self.heights.iter().sum::<f64>() / count;
        self.heights.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Evaluating a rising run of points at once gives each point's own evaluation, bit for
    /// bit, inside the samples (four at a time where the processor allows) and across their
    /// ends.
    #[test]
    fn a_rising_run_evaluates_as_each_point() {
        let road = RoughRoad::class("C")
            .unwrap()
            .realise(5, 1, -2.0, 4.0, DEFAULT_DX);
        let sloped = road.with_slopes();
        for (from, step) in [(-1.9, 0.0013), (-2.1, 0.0011), (1.5, 0.0017)] {
            let xs: Vec<f64> = (0..1003).map(|j| from + j as f64 * step).collect();
            let (mut h, mut dh) = (vec![0.0; xs.len()], vec![0.0; xs.len()]);
            sloped.eval_rising(&xs, &mut h, &mut dh);
            for ((x, h), dh) in xs.iter().zip(&h).zip(&dh) {
                let (eh, edh) = road.eval(*x);
                assert_eq!(
                    (h.to_bits(), dh.to_bits()),
                    (eh.to_bits(), edh.to_bits()),
                    "at {x}"
                );
            }
        }
    }

    /// Population variance of `z`, m².
    fn population_variance(z: &[f64]) -> f64 {
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        z.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / z.len() as f64
    }

    /// `∫ G_d dn` over the band by composite Simpson in `u = ln n` (`dn = n du`), m².
    fn simpson_log(road: &RoughRoad, intervals: usize) -> f64 {
        let (a, b) = (road.band.0.ln(), road.band.1.ln());
        let h = (b - a) / intervals as f64;
        let f = |u: f64| road.psd(u.exp()) * u.exp();
        let inner: f64 = (1..intervals)
            .map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
            .sum();
        (f(a) + inner + f(b)) * h / 3.0
    }

    /// The closed form against Simpson's rule (error ~ h⁴ ≈ 1e-11 relative here) for slopes on
    /// both sides of, at, and just off the `w = 1` special case.
    #[test]
    fn band_variance_matches_a_numerical_integral() {
        for w in [2.0, 2.5, 1.0, 1.0 + 1e-9, 0.5, 4.0] {
            for band in [DEFAULT_BAND, (0.05, 3.0)] {
                let road = RoughRoad {
                    gd_n0: 256e-6,
                    w,
                    band,
                };
                let (exact, numeric) = (road.band_variance(), simpson_log(&road, 4000));
                let rel = (exact / numeric - 1.0).abs();
                assert!(rel < 1e-9, "w = {w}, band {band:?}: {exact} vs {numeric}");
            }
        }
        // An independent hand value: class A, w = 2, default band: 16e-6·0.01·(100 - 0.1).
        let a = RoughRoad::class("A").expect("class A");
        assert!((a.band_variance() / (16e-6 * 0.01 * 99.9) - 1.0).abs() < 1e-12);
    }

    /// The contract's check (docs/physics.md section 14): on the periodic grid the realised
    /// variance is the band integral `∫ G_d dn` (the closed form, itself held to Simpson's rule
    /// above) for every seed, to rounding (1e-9 relative), on grids whose bins fall on either
    /// side of the band's lower end; and the mean is 0 (no DC bin).
    #[test]
    fn periodic_variance_is_the_band_integral() {
        for (name, points, grid_len) in [
            ("A", 10_001, 16_384),
            ("B", 10_001, 16_384),
            ("C", 10_001, 16_384),
            ("B", 20_001, 32_768),
            ("D", 100_001, 131_072),
        ] {
            let road = RoughRoad::class(name).expect("a class");
            let grid = road.grid_len(points, DEFAULT_DX);
            assert_eq!(grid, grid_len);
            let expected = road.band_variance();
            for (seed, case) in [(0, 0), (1, 0), (42, 7), (u64::MAX - 3, 123_456)] {
                let z = road.periodic(seed, case, grid, DEFAULT_DX);
                let mean = z.iter().sum::<f64>() / grid as f64;
                let variance = population_variance(&z);
                assert!((variance / expected - 1.0).abs() < 1e-9, "{name} {seed}");
                assert!(
                    mean.abs() < 1e-12 * expected.sqrt(),
                    "{name} {seed}: mean {mean}"
                );
            }
        }
    }

    /// The road with its band replaced by `band`.
    fn with_band(road: &RoughRoad, band: (f64, f64)) -> RoughRoad {
        RoughRoad { band, ..*road }
    }

    /// Each harmonic's power is `∫ G_d` over its cell clipped to the band: against Simpson's
    /// rule on that cell, for the cells at both ends of the band (one straddling `n_lo`, one
    /// `n_hi`), every cell below it (0) and some inside; and the powers of all bins add up to
    /// the band integral, on grids of 7 m to 2 km and a band whose ends fall mid-cell.
    #[test]
    fn harmonic_powers_tile_the_band_integral() {
        let odd = RoughRoad {
            gd_n0: 256e-6,
            w: 2.5,
            band: (0.0137, 3.3),
        };
        let roads = [
            (RoughRoad::class("B").expect("class B"), 100.0),
            (RoughRoad::class("C").expect("class C"), 2000.0),
            (RoughRoad::class("A").expect("class A"), 7.0),
            (odd, 300.0),
        ];
        for (road, length) in roads {
            let points = whole_steps(length / DEFAULT_DX) + 1;
            let grid = road.grid_len(points, DEFAULT_DX);
            let dn = 1.0 / (grid as f64 * DEFAULT_DX);
            let (lo, hi) = road.band;
            let powers: Vec<f64> = (1..grid / 2).map(|k| road.cell_power(k, dn)).collect();
            let sum: f64 = powers.iter().sum();
            let whole = road.band_variance();
            assert!(
                (sum / whole - 1.0).abs() < 1e-12,
                "{length} m: {sum} vs {whole}"
            );
            let first = (lo / dn + 0.5).floor() as usize;
            let last = (hi / dn + 0.5).floor() as usize;
            for k in (1..first).chain([first, first + 1, first + 7, last - 1, last]) {
                let (a, b) = ((k as f64 - 0.5) * dn, (k as f64 + 0.5) * dn);
                let want = if b <= lo {
                    0.0
                } else {
                    simpson_log(&with_band(&road, (a.max(lo), b.min(hi))), 200)
                };
                let got = powers[k - 1];
                assert!(
                    (got - want).abs() <= 1e-10 * want,
                    "{length} m, bin {k}: {got} vs {want}"
                );
            }
            assert_eq!(powers[last..].iter().copied().fold(0.0, f64::max), 0.0);
        }
    }

    /// The FFT synthesis is the documented harmonic sum, phases drawn as the docs say: a
    /// direct cosine sum on a small grid (128 points) agrees to rounding.
    #[test]
    fn fft_synthesis_is_the_documented_harmonic_sum() {
        let road = RoughRoad {
            gd_n0: 1e-3,
            w: 2.0,
            band: (0.5, 20.0),
        };
        let (seed, case, dx) = (99, 5, 0.02);
        let profile = road.realise(seed, case, 3.0, 1.0, dx);
        let grid = road.grid_len(profile.heights.len(), dx);
        assert_eq!((profile.heights.len(), grid), (51, 128));
        let period = grid as f64 * dx;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(case);
        rng.set_word_pos(1 << 67);
        let mut direct = vec![0.0; grid];
        let (lo, hi) = road.band;
        for k in 1..grid / 2 {
            let n = k as f64 / period;
            let (a, b) = ((n - 0.5 / period).max(lo), (n + 0.5 / period).min(hi));
            if n - 0.5 / period >= hi {
                break;
            }
            let phase = TAU * rng.random::<f64>();
            if a < b {
                let power = simpson_log(&with_band(&road, (a, b)), 200);
                let amplitude = (2.0 * power).sqrt();
                for (j, z) in direct.iter_mut().enumerate() {
                    *z += amplitude * (TAU * n * j as f64 * dx + phase).cos();
                }
            }
        }
        let fft = road.periodic(seed, case, grid, dx);
        let scale = population_variance(&direct).sqrt();
        for (j, (a, b)) in direct.iter().zip(&fft).enumerate() {
            assert!((a - b).abs() < 1e-12 * scale, "node {j}: {a} vs {b}");
        }
        assert_eq!(&fft[..51], &profile.heights[..]);
    }

    /// Over the returned 100 m window (shorter than the 163.84 m period) the variance is random.
    /// Its expectation is exact: `Σ (A_k²/2)·(1 - D_k²)` with `D_k = sin(πMθ)/(M sin πθ)`,
    /// `θ = k/N`, the window mean's share of harmonic k. The mean over 64 seeds must lie within
    /// 4 standard errors of it.
    #[test]
    fn window_variance_matches_its_expectation() {
        let road = RoughRoad::class("B").expect("class B");
        let (points, dx) = (10_001, DEFAULT_DX);
        let grid = road.grid_len(points, dx);
        let period = grid as f64 * dx;
        let m = points as f64;
        let expected: f64 = (1..grid / 2)
            .map(|k| {
                let theta = k as f64 / grid as f64;
                let d = (std::f64::consts::PI * m * theta).sin()
                    / (m * (std::f64::consts::PI * theta).sin());
                road.cell_power(k, 1.0 / period) * (1.0 - d * d)
            })
            .sum();
        let seeds = 64;
        let vars: Vec<f64> = (0..seeds)
            .map(|s| road.realise(s, 3, 0.0, 100.0, dx).variance())
            .collect();
        let mean = vars.iter().sum::<f64>() / seeds as f64;
        let spread = population_variance(&vars).sqrt() / (seeds as f64 - 1.0).sqrt();
        let z = (mean - expected) / spread;
        assert!(
            z.abs() < 4.0,
            "mean {mean} vs expected {expected}: {z} standard errors"
        );
    }

    /// One-sided Welch PSD of `z` (Hann window, `seg` points, 50 % overlap, each segment's mean
    /// removed), m³ (m² per cycle/m), at `k/(seg·dx)` cycles/m for `k = 0..=seg/2`.
    fn welch(z: &[f64], dx: f64, seg: usize) -> Vec<f64> {
        let forward = RealFftPlanner::<f64>::new().plan_fft_forward(seg);
        let window: Vec<f64> = (0..seg)
            .map(|j| 0.5 * (1.0 - (TAU * j as f64 / seg as f64).cos()))
            .collect();
        let energy: f64 = window.iter().map(|w| w * w).sum();
        let mut input = forward.make_input_vec();
        let mut output = forward.make_output_vec();
        let mut sum = vec![0.0; seg / 2 + 1];
        let mut count = 0;
        for start in (0..=z.len() - seg).step_by(seg / 2) {
            let part = &z[start..start + seg];
            let mean = part.iter().sum::<f64>() / seg as f64;
            for ((x, h), w) in input.iter_mut().zip(part).zip(&window) {
                *x = (h - mean) * w;
            }
            forward
                .process(&mut input, &mut output)
                .expect("buffers from the plan");
            for (s, c) in sum.iter_mut().zip(&output) {
                *s += c.norm_sqr();
            }
            count += 1;
        }
        sum.iter()
            .map(|s| 2.0 * dx * s / (energy * count as f64))
            .collect()
    }

    /// The realised PSD against `G_d` over the band's interior, 0.05 to 5 cycles/m: Welch over
    /// 2 km (16384-point segments, 23 per road) for 16 seeds (368 segments), 5 log bins per
    /// decade. Each bin's median of `P/G_d` must be within 15 % of 1 (per-frequency sampling
    /// error about 6 %, the lowest bin holds 4 frequencies; Hann's bias 1/k² is 1.5 % at bin
    /// 8), and the least-squares slope of log P vs log n over the bins within 0.1 of `-w`.
    #[test]
    fn welch_psd_follows_the_iso_spectrum() {
        let (dx, seg) = (DEFAULT_DX, 16_384);
        let steep = RoughRoad {
            gd_n0: 256e-6,
            w: 2.5,
            band: DEFAULT_BAND,
        };
        for road in [RoughRoad::class("B").expect("class B"), steep] {
            let mut mean = vec![0.0; seg / 2 + 1];
            let seeds = 16;
            for seed in 0..seeds {
                let z = road.realise(seed, 11, 0.0, 2000.0, dx).heights;
                for (m, p) in mean.iter_mut().zip(welch(&z, dx, seg)) {
                    *m += p / seeds as f64;
                }
            }
            let df = 1.0 / (seg as f64 * dx);
            let (mut log_n, mut log_p) = (Vec::new(), Vec::new());
            for b in 0..10 {
                let (lo, hi) = (
                    0.05 * 10f64.powf(b as f64 / 5.0),
                    0.05 * 10f64.powf((b + 1) as f64 / 5.0),
                );
                let mut ratios: Vec<f64> = (1..seg / 2)
                    .filter(|&k| (lo..hi).contains(&(k as f64 * df)))
                    .map(|k| mean[k] / road.psd(k as f64 * df))
                    .collect();
                ratios.sort_by(f64::total_cmp);
                let median = ratios[ratios.len() / 2];
                assert!(
                    (median - 1.0).abs() < 0.15,
                    "w {}: bin {lo}..{hi}: {median}",
                    road.w
                );
                let centre = (lo * hi).sqrt();
                log_n.push(centre.ln());
                log_p.push((median * road.psd(centre)).ln());
            }
            let slope = fit_slope(&log_n, &log_p);
            assert!((slope + road.w).abs() < 0.1, "w {}: slope {slope}", road.w);
        }
    }

    /// Least-squares slope of `y` on `x`.
    fn fit_slope(x: &[f64], y: &[f64]) -> f64 {
        let (mx, my) = (
            x.iter().sum::<f64>() / x.len() as f64,
            y.iter().sum::<f64>() / y.len() as f64,
        );
        let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
        sxy / sxx
    }

    /// Same (seed, case): the same bits, wherever the profile is placed; another case or seed:
    /// another profile; two lengths on the same grid share their common part, a length on a
    /// larger grid does not.
    #[test]
    fn realisations_are_reproducible_and_distinct() {
        let road = RoughRoad::class("C").expect("class C");
        let bits = |p: &RoughProfile| p.heights.iter().map(|h| h.to_bits()).collect::<Vec<_>>();
        let base = road.realise(7, 2, 0.0, 100.0, DEFAULT_DX);
        assert_eq!(base.heights.len(), 10_001);
        assert_eq!(
            bits(&base),
            bits(&road.realise(7, 2, 0.0, 100.0, DEFAULT_DX))
        );
        assert_eq!(
            bits(&base),
            bits(&road.realise(7, 2, -35.5, 100.0, DEFAULT_DX))
        );
        let sigma = base.variance().sqrt();
        for other in [
            road.realise(7, 3, 0.0, 100.0, DEFAULT_DX),
            road.realise(8, 2, 0.0, 100.0, DEFAULT_DX),
        ] {
            let diff: Vec<f64> = base
                .heights
                .iter()
                .zip(&other.heights)
                .map(|(a, b)| a - b)
                .collect();
            let rms = (diff.iter().map(|d| d * d).sum::<f64>() / diff.len() as f64).sqrt();
            assert!(rms > 0.5 * sigma, "rms difference {rms} vs sigma {sigma}");
        }
        let longer = road.realise(7, 2, 0.0, 150.0, DEFAULT_DX);
        assert_eq!(bits(&base), bits(&longer)[..10_001]);
        let much_longer = road.realise(7, 2, 0.0, 200.0, DEFAULT_DX);
        assert_ne!(bits(&base), bits(&much_longer)[..10_001]);
    }

    /// The sample count is `ceil(length/dx) + 1`, with a whole number of steps not gaining one.
    #[test]
    fn realise_covers_the_length() {
        let road = RoughRoad::class("A").expect("class A");
        for (length, points) in [(100.0, 10_001), (0.015, 3), (0.0, 1), (0.3, 31)] {
            assert_eq!(
                road.realise(0, 0, 0.0, length, DEFAULT_DX).heights.len(),
                points
            );
        }
    }

    /// `validate` refuses bad roads and spacings and names the valid range.
    #[test]
    fn validate_names_the_valid_range() {
        let b = RoughRoad::class("B").expect("class B");
        assert_eq!(b.validate(DEFAULT_DX), Ok(()));
        assert_eq!(
            RoughRoad {
                band: (0.01, 25.0),
                ..b
            }
            .validate(0.02),
            Ok(())
        );
        let fine = RoughRoad {
            band: (0.01, 30.0),
            ..b
        }
        .validate(0.02);
        assert_eq!(
            fine,
            Err(
                "the band's upper end 30 cycles/m is finer than a 0.02 m sample spacing can \
                 represent: at most 25 cycles/m"
                    .to_string()
            )
        );
        let err = |road: RoughRoad, dx: f64| road.validate(dx).expect_err("refused");
        for band in [
            (0.5, 0.5),
            (1.0, 0.1),
            (0.0, 1.0),
            (-1.0, 1.0),
            (0.1, f64::INFINITY),
        ] {
            let message = err(RoughRoad { band, ..b }, DEFAULT_DX);
            assert!(message.contains("0 < n_lo < n_hi"), "{message}");
        }
        for gd_n0 in [-64e-6, 0.0, f64::NAN, f64::INFINITY] {
            let message = err(RoughRoad { gd_n0, ..b }, DEFAULT_DX);
            assert!(message.contains("positive and finite"), "{message}");
        }
        for w in [0.0, 5.5, f64::NAN] {
            assert!(err(RoughRoad { w, ..b }, DEFAULT_DX).contains("(0, 5]"));
        }
        assert!(err(b, 0.0).contains("sample spacing must be positive"));
        let long = err(
            RoughRoad {
                band: (1e-6, 10.0),
                ..b
            },
            DEFAULT_DX,
        );
        assert!(long.contains("at least 0.0000238419 cycles/m"), "{long}");
    }

    /// Class letters in either case map to 16·4^k·1e-6 m³; anything else is refused.
    #[test]
    fn classes_are_the_iso_geometric_means() {
        assert_eq!(RoughRoad::class("b").map(|r| r.gd_n0), Some(64e-6));
        let levels = [
            16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6, 16384e-6, 65536e-6, 262144e-6,
        ];
        for (letter, level) in "ABCDEFGH".chars().zip(levels) {
            let road = RoughRoad::class(&letter.to_string()).expect("a class");
            assert_eq!((road.gd_n0, road.w, road.band), (level, 2.0, DEFAULT_BAND));
            let lower = RoughRoad::class(&letter.to_ascii_lowercase().to_string());
            assert_eq!(lower, Some(road));
        }
        for name in ["", "I", "AB", "é", " a"] {
            assert_eq!(RoughRoad::class(name), None, "{name:?}");
        }
        assert_eq!(RoughRoad::class_names(), "A, B, C, D, E, F, G or H");
        // The PSD at n0 is the level itself, and falls as n^-2 (a factor 4 per octave).
        let c = RoughRoad::class("C").expect("class C");
        assert_eq!(c.psd(N0), 256e-6);
        assert!((c.psd(0.2) / c.psd(0.1) - 0.25).abs() < 1e-15);
    }

    /// Interpolation, right-derivative slopes at nodes, clamping, and the variance.
    #[test]
    fn profile_interpolates_and_clamps() {
        let p = RoughProfile {
            x0: 1.0,
            dx: 0.5,
            heights: vec![0.0, 1.0, 3.0],
        };
        assert_eq!(p.eval(1.25), (0.5, 2.0));
        assert_eq!(p.eval(1.0), (0.0, 2.0));
        assert_eq!(p.eval(1.5), (1.0, 4.0));
        assert_eq!(p.eval(1.75), (2.0, 4.0));
        assert_eq!(p.eval(2.0), (3.0, 0.0));
        assert_eq!(p.eval(0.0), (0.0, 0.0));
        assert_eq!(p.eval(9.0), (3.0, 0.0));
        assert!((p.height(1.6) - 1.4).abs() < 1e-15);
        assert!((p.variance() - 14.0 / 9.0).abs() < 1e-15);
        let empty = RoughProfile {
            x0: 0.0,
            dx: 1.0,
            heights: Vec::new(),
        };
        assert_eq!((empty.eval(0.3), empty.variance()), ((0.0, 0.0), 0.0));
    }
}
