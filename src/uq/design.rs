//! The unit-cube points of a drawn study, and the Saltelli arrangement of them that Sobol
//! sensitivity indices need.
//!
//! A [`Design`] is a set of `n` points in `[0, 1)^dims`; the study maps coordinate `j` of each
//! point through the quantile function of input `j` (see [`crate::uq::dist`]). Every point is a
//! pure function of `(method, n, dims, seed, i)`, so any thread or shard can compute any point on
//! its own and get the same bits.
//!
//! Two methods:
//!
//! * **Sobol**: the Sobol low-discrepancy sequence (Joe & Kuo direction numbers) with Owen's
//!   nested uniform scrambling (Owen 1998, "Scrambling Sobol' and Niederreiter-Xing points"),
//!   in the hash-based form of Burley 2020, "Practical Hash-based Owen Scrambling" (JCGT 9(4)),
//!   as implemented by the `sobol_burley` crate. Scrambling keeps the net structure of the
//!   sequence (every margin has exactly one point in each of the `n` equal strata when `n` is a
//!   power of two) while making every point uniformly distributed, so that estimates are
//!   unbiased and their error can be judged from replicates or a bootstrap.
//! * **LHS**: Latin hypercube sampling (McKay, Beckman & Conover 1979, "A comparison of three
//!   methods for selecting values of input variables in the analysis of output from a computer
//!   code", Technometrics 21(2)): in each dimension the `n` points occupy the `n` equal strata
//!   once each, in a random order, at a random position within their stratum.
//!
//! [`Saltelli`] arranges a base design of `2·d` dimensions into the `n·(d + 2)` runs of the
//! Saltelli 2010 scheme, in the order SALib uses.

use std::str::FromStr;

use rand::RngCore;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// The most points of a Sobol design: `sobol_burley` provides Owen-scrambled sequences of at most
/// 2¹⁶ points (larger indices alias smaller ones).
pub const MAX_SOBOL_POINTS: usize = 1 << 16;

/// The most dimensions of a Sobol design: the number of direction-number sets in `sobol_burley`.
pub const MAX_SOBOL_DIMS: usize = sobol_burley::NUM_DIMENSIONS as usize;

/// The most entries `n·dims` of the permutation table of an LHS design (4 bytes each, 4 GiB).
pub const MAX_LHS_ENTRIES: usize = 1 << 30;

/// The largest `f64` below 1.
const ONE_BELOW: f64 = 1.0 - f64::EPSILON / 2.0;

/// Key tag of the ChaCha8 generator of the LHS permutations (stream = dimension).
const TAG_PERM: u64 = 0x4c48_535f_5045_524d; // "LHS_PERM"
/// Key tag of the ChaCha8 generator of the LHS offsets within strata (stream = point index).
const TAG_OFFSET: u64 = 0x4c48_535f_4f46_4653; // "LHS_OFFS"

/// How the points of a design are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Owen-scrambled Sobol points (Burley 2020); `n` a power of two.
    Sobol,
    /// Latin hypercube (McKay, Beckman & Conover 1979).
    Lhs,
}

impl Method {
    /// The name used in study files: `"sobol"` or `"lhs"`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Sobol => "sobol",
            Method::Lhs => "lhs",
        }
    }
}

impl FromStr for Method {
    type Err = String;

    /// Parses `"sobol"` or `"lhs"`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sobol" => Ok(Method::Sobol),
            "lhs" => Ok(Method::Lhs),
            _ => Err(format!("method must be \"sobol\" or \"lhs\", got \"{s}\"")),
        }
    }
}

/// `n` points in `[0, 1)^dims`, each computable on its own from `(method, n, dims, seed, i)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    method: Method,
    n: usize,
    dims: usize,
    seed: u64,
    /// The seed of the Sobol scramble: `seed` folded to 32 bits.
    sobol_seed: u32,
    /// LHS only: stratum of point `i` in dimension `j` at `perms[j·n + i]`.
    perms: Vec<u32>,
}

/// Folds a 64-bit seed to the 32 bits `sobol_burley` takes: the exclusive or of its halves.
fn fold_seed(seed: u64) -> u32 {
    (seed as u32) ^ ((seed >> 32) as u32)
}

/// A ChaCha8 generator keyed by `(seed, tag)`, positioned at the start of `stream`.
fn keyed_rng(seed: u64, tag: u64, stream: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&tag.to_le_bytes());
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(stream);
    rng
}

/// A uniform number in [0, 1) from the top 53 bits of a 64-bit word.
fn unit_f64(word: u64) -> f64 {
    (word >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Checks `n` and `dims` for a Sobol design.
fn check_sobol(n: usize, dims: usize) -> Result<(), String> {
    if dims > MAX_SOBOL_DIMS {
        return Err(format!(
            "a Sobol design has at most {MAX_SOBOL_DIMS} dimensions, got {dims}; \
             use method = \"lhs\""
        ));
    }
    if n > MAX_SOBOL_POINTS {
        return Err(format!(
            "n must be at most {MAX_SOBOL_POINTS} (2^16, the longest scrambled Sobol sequence \
             available) for a Sobol design, got {n}; use method = \"lhs\" for more points"
        ));
    }
    if n < 2 || !n.is_power_of_two() {
        let hint = n.max(2).next_power_of_two();
        return Err(format!(
            "n must be a power of two >= 2 for a Sobol design, got {n}; use {hint} or \
             method = \"lhs\""
        ));
    }
    Ok(())
}

/// Checks `n` and `dims` for an LHS design.
fn check_lhs(n: usize, dims: usize) -> Result<(), String> {
    if n < 2 {
        return Err(format!("n must be >= 2 for an LHS design, got {n}"));
    }
    if n as u64 > 1u64 << 32 {
        return Err(format!("n must be at most 2^32 for an LHS design, got {n}"));
    }
    if n.checked_mul(dims).is_none_or(|e| e > MAX_LHS_ENTRIES) {
        return Err(format!(
            "an LHS design keeps n·dims permutation entries, at most 2^30; got n = {n} and \
             dims = {dims}; use fewer points or dimensions"
        ));
    }
    Ok(())
}

impl Design {
    /// Builds a design of `n` points in `dims` dimensions (dimensionless unit-cube coordinates).
    ///
    /// Valid ranges: `dims >= 1`; Sobol: `n` a power of two in `[2, 2^16]` and
    /// `dims <= 256` ([`MAX_SOBOL_DIMS`]); LHS: `n` in `[2, 2^32]` with `n·dims <= 2^30`
    /// ([`MAX_LHS_ENTRIES`]). An LHS design draws its `dims` permutations here (memory
    /// `4·n·dims` bytes); a Sobol design stores nothing.
    pub fn new(method: Method, n: usize, dims: usize, seed: u64) -> Result<Self, String> {
        if dims == 0 {
            return Err("dims must be >= 1, got 0".to_string());
        }
        match method {
            Method::Sobol => check_sobol(n, dims)?,
            Method::Lhs => check_lhs(n, dims)?,
        }
        let mut perms = Vec::new();
        if method == Method::Lhs {
            perms.reserve_exact(n * dims);
            for j in 0..dims {
                let start = perms.len();
                // n <= 2^32 was checked, so every stratum index fits in a u32.
                perms.extend((0..n).map(|k| k as u32));
                let mut rng = keyed_rng(seed, TAG_PERM, j as u64);
                perms[start..].shuffle(&mut rng);
            }
        }
        Ok(Design {
            method,
            n,
            dims,
            seed,
            sobol_seed: fold_seed(seed),
            perms,
        })
    }

    /// How the points are chosen.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The number of points.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The number of dimensions of each point.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// The seed the design was built from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Writes point `i` (0-based) into `out`, each coordinate in `[0, 1)`.
    ///
    /// Sobol: coordinate `j` is `sobol_burley::sample(i, j, seed folded to 32 bits)` widened
    /// exactly to `f64` (a multiple of 2⁻²³). LHS: coordinate `j` is
    /// `(perm_j[i] + U_ij)/n`, with `U_ij` the `j`-th 64-bit word of the ChaCha8 stream `i`
    /// (key: seed and an offset tag) mapped to [0, 1).
    ///
    /// # Panics
    ///
    /// If `i >= n` or `out.len() != dims` (programming errors).
    pub fn point(&self, i: usize, out: &mut [f64]) {
        self.check_call(i, out.len());
        match self.method {
            Method::Sobol => {
                for (j, x) in out.iter_mut().enumerate() {
                    *x = self.sobol_coord(i, j);
                }
            }
            Method::Lhs => {
                let mut rng = keyed_rng(self.seed, TAG_OFFSET, i as u64);
                for (j, x) in out.iter_mut().enumerate() {
                    *x = self.lhs_coord(i, j, rng.next_u64());
                }
            }
        }
    }

    /// Coordinate `j` of point `i`: the same number as `point(i)[j]`, without computing the
    /// others.
    ///
    /// # Panics
    ///
    /// If `i >= n` or `j >= dims` (programming errors).
    pub fn coord(&self, i: usize, j: usize) -> f64 {
        assert!(j < self.dims, "dimension {j} of a {}-d design", self.dims);
        self.check_call(i, self.dims);
        match self.method {
            Method::Sobol => self.sobol_coord(i, j),
            Method::Lhs => {
                let mut rng = keyed_rng(self.seed, TAG_OFFSET, i as u64);
                rng.set_word_pos(2 * j as u128);
                self.lhs_coord(i, j, rng.next_u64())
            }
        }
    }

    /// Asserts the documented preconditions of [`Design::point`].
    fn check_call(&self, i: usize, len: usize) {
        assert!(i < self.n, "point {i} of a design of {} points", self.n);
        assert_eq!(len, self.dims, "output length vs design dimensions");
    }

    /// Sobol coordinate; `i < n <= 2^16` and `j < 256` were checked.
    fn sobol_coord(&self, i: usize, j: usize) -> f64 {
        f64::from(sobol_burley::sample(i as u32, j as u32, self.sobol_seed))
    }

    /// LHS coordinate from its stratum and the offset word.
    fn lhs_coord(&self, i: usize, j: usize, word: u64) -> f64 {
        let stratum = f64::from(self.perms[j * self.n + i]);
        // Rounding can carry the top of the last stratum to 1 when n is large.
        ((stratum + unit_f64(word)) / self.n as f64).min(ONE_BELOW)
    }
}

/// The runs of a Saltelli 2010 design for first- and total-order Sobol indices of `d` inputs.
///
/// Base point `j` (of `2·d` dimensions) gives `A_j` (its first `d` coordinates) and `B_j` (its
/// last `d`); base sample `j` occupies the `d + 2` consecutive runs `j·(d + 2) + r`:
/// `r = 0` is `A_j`, `r = 1..=d` is `AB^(r)_j` (`A_j` with column `r` taken from `B_j`, 1-based
/// `r`), and `r = d + 1` is `B_j`.
///
/// This is exactly the layout of SALib's `saltelli.sample(problem, N, calc_second_order=False)`
/// (`sobol.sample` in SALib 1.4 and later), so SALib's
/// `sobol.analyze(problem, Y, calc_second_order=False)` accepts the engine's output column in
/// case (run) order. The points themselves differ from SALib's (another scrambled sequence).
#[derive(Debug, Clone, PartialEq)]
pub struct Saltelli {
    /// The base design, of `2·d` dimensions.
    pub base: Design,
    /// The number of inputs.
    pub d: usize,
}

impl Saltelli {
    /// A Saltelli design of `n` base samples (`n·(d + 2)` runs) for `d >= 1` inputs; the base
    /// design has `2·d` dimensions, so a Sobol base allows `d <= 128`. Other limits as
    /// [`Design::new`].
    pub fn new(method: Method, n: usize, d: usize, seed: u64) -> Result<Self, String> {
        if d == 0 {
            return Err("a Saltelli design needs d >= 1 inputs, got 0".to_string());
        }
        if method == Method::Sobol && 2 * d > MAX_SOBOL_DIMS {
            return Err(format!(
                "a Saltelli design of d inputs uses 2·d Sobol dimensions: d must be <= {}, got {d}",
                MAX_SOBOL_DIMS / 2
            ));
        }
        let dims = d
            .checked_mul(2)
            .ok_or_else(|| format!("d = {d} inputs is too many"))?;
        if n.checked_mul(d + 2).is_none() {
            return Err(format!("n·(d + 2) runs overflow: n = {n}, d = {d}"));
        }
        let base = Design::new(method, n, dims, seed)?;
        Ok(Saltelli { base, d })
    }

    /// The number of runs (model evaluations): `n·(d + 2)`.
    pub fn n_runs(&self) -> usize {
        self.base.n() * (self.d + 2)
    }

    /// Writes the `d` unit-cube inputs of run `run` (0-based) into `out`, in the order above.
    ///
    /// # Panics
    ///
    /// If `run >= n_runs()`, `out.len() != d` or `base.dims() != 2·d` (programming errors;
    /// [`Saltelli::new`] guarantees the last).
    pub fn point(&self, run: usize, out: &mut [f64]) {
        let d = self.d;
        assert_eq!(self.base.dims(), 2 * d, "base dimensions vs 2·d");
        assert!(run < self.n_runs(), "run {run} of {}", self.n_runs());
        assert_eq!(out.len(), d, "output length vs d");
        let (j, r) = (run / (d + 2), run % (d + 2));
        for (k, x) in out.iter_mut().enumerate() {
            let from_b = r == d + 1 || r == k + 1;
            let col = if from_b { d + k } else { k };
            *x = self.base.coord(j, col);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design(method: Method, n: usize, dims: usize, seed: u64) -> Design {
        match Design::new(method, n, dims, seed) {
            Ok(d) => d,
            Err(e) => panic!("valid design refused: {e}"),
        }
    }

    fn points(d: &Design) -> Vec<Vec<f64>> {
        (0..d.n())
            .map(|i| {
                let mut p = vec![0.0; d.dims()];
                d.point(i, &mut p);
                p
            })
            .collect()
    }

    /// Every margin has exactly one point in each of the n strata [k/n, (k+1)/n).
    fn assert_latin(pts: &[Vec<f64>], dims: usize) {
        let n = pts.len();
        for j in 0..dims {
            let mut seen = vec![false; n];
            for p in pts {
                assert!(
                    (0.0..1.0).contains(&p[j]),
                    "coordinate {} out of [0, 1)",
                    p[j]
                );
                let k = (p[j] * n as f64) as usize;
                assert!(!seen[k], "dimension {j}: stratum {k} twice");
                seen[k] = true;
            }
        }
    }

    #[test]
    fn sobol_margins_are_stratified() {
        let d = design(Method::Sobol, 256, 7, 42);
        assert_latin(&points(&d), 7);
    }

    #[test]
    fn sobol_first_two_dimensions_form_a_net() {
        // The first two Sobol dimensions are a (0, m, 2)-net, which Owen scrambling keeps: with
        // n = 256, every 16 x 16 box and every 4 x 64 box holds exactly one point.
        let d = design(Method::Sobol, 256, 2, 7);
        for (cols, rows) in [(16usize, 16usize), (4, 64), (64, 4)] {
            let mut count = vec![0u32; cols * rows];
            for p in points(&d) {
                let (a, b) = ((p[0] * cols as f64) as usize, (p[1] * rows as f64) as usize);
                count[a * rows + b] += 1;
            }
            assert!(count.iter().all(|c| *c == 1), "{cols} x {rows} boxes");
        }
    }

    #[test]
    fn lhs_margins_are_stratified() {
        let d = design(Method::Lhs, 1000, 5, 3);
        assert_latin(&points(&d), 5);
    }

    #[test]
    fn points_depend_only_on_their_arguments() {
        for method in [Method::Sobol, Method::Lhs] {
            let a = design(method, 64, 6, 11);
            let b = design(method, 64, 6, 11);
            let c = design(method, 64, 6, 12);
            let (pa, pb, pc) = (points(&a), points(&b), points(&c));
            // Same arguments, computed in reverse order: the same bits.
            for i in (0..64).rev() {
                let mut p = vec![0.0; 6];
                b.point(i, &mut p);
                assert_eq!(p, pa[i]);
                for (j, x) in pa[i].iter().enumerate() {
                    assert_eq!(a.coord(i, j).to_bits(), x.to_bits());
                }
            }
            assert_eq!(pa, pb);
            assert_ne!(pa, pc, "{method:?}: another seed gives other points");
        }
    }

    #[test]
    fn sobol_points_are_the_widened_library_samples() {
        let d = design(Method::Sobol, 8, 3, (5u64 << 32) | 9);
        let mut p = [0.0; 3];
        d.point(5, &mut p);
        for (j, x) in p.iter().enumerate() {
            assert_eq!(*x, f64::from(sobol_burley::sample(5, j as u32, 5 ^ 9)));
        }
    }

    #[test]
    fn bad_sizes_are_refused() {
        let err = |m, n, dims| Design::new(m, n, dims, 0).err().unwrap_or_default();
        assert_eq!(
            err(Method::Sobol, 1000, 3),
            "n must be a power of two >= 2 for a Sobol design, got 1000; use 1024 or method = \"lhs\""
        );
        assert!(err(Method::Sobol, 1, 3).contains("got 1; use 2 or"));
        assert!(err(Method::Sobol, 1 << 17, 3).contains("at most 65536"));
        assert!(err(Method::Sobol, 1024, 257).contains("at most 256 dimensions, got 257"));
        assert_eq!(
            err(Method::Lhs, 1, 3),
            "n must be >= 2 for an LHS design, got 1"
        );
        assert_eq!(err(Method::Lhs, 10, 0), "dims must be >= 1, got 0");
        assert!(err(Method::Lhs, 1 << 20, 1 << 11).contains("at most 2^30"));
        assert!(Design::new(Method::Sobol, 1 << 16, 256, 0).is_ok());
        assert!(Design::new(Method::Lhs, 1000, 3, 0).is_ok());
        assert_eq!("lhs".parse::<Method>(), Ok(Method::Lhs));
        assert_eq!(
            "mc".parse::<Method>(),
            Err("method must be \"sobol\" or \"lhs\", got \"mc\"".to_string())
        );
    }

    #[test]
    fn saltelli_runs_follow_the_salib_layout() {
        for method in [Method::Sobol, Method::Lhs] {
            let d = 3;
            let s = match Saltelli::new(method, 16, d, 5) {
                Ok(s) => s,
                Err(e) => panic!("{e}"),
            };
            assert_eq!(s.n_runs(), 16 * 5);
            let mut base = vec![0.0; 2 * d];
            let mut run = vec![0.0; d];
            for j in 0..16 {
                s.base.point(j, &mut base);
                let (a, b) = (&base[..d], &base[d..]);
                s.point(j * 5, &mut run);
                assert_eq!(run, a);
                for i in 0..d {
                    s.point(j * 5 + 1 + i, &mut run);
                    let mut ab = a.to_vec();
                    ab[i] = b[i];
                    assert_eq!(run, ab);
                }
                s.point(j * 5 + 4, &mut run);
                assert_eq!(run, b);
            }
        }
        let e = Saltelli::new(Method::Sobol, 16, 129, 0)
            .err()
            .unwrap_or_default();
        assert!(e.contains("d must be <= 128, got 129"), "{e}");
    }
}
