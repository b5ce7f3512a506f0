//! The cam's lift over a sampled surface, `max_i [h_i + z_e(|i - c|·δ)]`, found without
//! summing every sample under the cam.
//!
//! A cam position's lift is the largest sum of a surface sample and the cam's height at that
//! sample's offset from the cam's centre ([`super::cam`]). Under a truck tyre's cam (half-length
//! 0.65 m) that is some 1 300 samples at 1 mm, at every node of a road many metres long. The
//! cam falls away from its centre far faster than a road surface rises, so the search starts at
//! the centre and works outwards on each side in runs of [`BLOCK`] samples:
//!
//! - a run's largest height plus the cam's largest height at or beyond the run's nearest
//!   offset bounds every sum in it, and a run whose bound cannot beat the best sum found is
//!   skipped;
//! - once the largest height left on a side plus that cam height cannot beat it either, the
//!   side is done.
//!
//! The sums that are made are the ones the whole search makes, every sum skipped is at most the
//! best one found, and a maximum does not depend on the order it is taken in: the lift is the
//! same, bit for bit, as summing every sample.
//!
//! References: docs/physics.md section 10.

/// Samples per run of the search.
const BLOCK: usize = 16;

/// One surface sampled at the cam's spacing, with what the search needs of it and of the cam.
pub(super) struct Surface<'a> {
    h: &'a [f64],
    /// The largest `h` in each block of [`BLOCK`] samples, and over any range of blocks.
    block_max: Vec<f64>,
    blocks: RangeMax,
    /// The cam's height at offsets `0 ..= reach` steps from its centre, the same reversed, and
    /// the largest at or beyond each offset.
    zc: &'a [f64],
    zc_rev: Vec<f64>,
    zc_beyond: Vec<f64>,
}

impl<'a> Surface<'a> {
    /// The surface `h` under a cam of heights `zc` at offsets `0 ..= zc.len() - 1` steps.
    pub(super) fn new(h: &'a [f64], zc: &'a [f64]) -> Self {
        let block_max: Vec<f64> = h
            .chunks(BLOCK)
            .map(|b| b.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            .collect();
        let mut zc_beyond = zc.to_vec();
        for m in (0..zc.len().saturating_sub(1)).rev() {
            zc_beyond[m] = zc_beyond[m].max(zc_beyond[m + 1]);
        }
        Self {
            h,
            blocks: RangeMax::new(&block_max),
            block_max,
            zc,
            zc_rev: zc.iter().rev().copied().collect(),
            zc_beyond,
        }
    }

    /// `max(floor, max_{lo <= i <= hi} [h_i + zc_|i - centre|])`, with every offset
    /// `|i - centre|` within the cam's reach; `centre` may lie off the samples.
    #[inline(always)]
    pub(super) fn lift(&self, centre: i64, lo: usize, hi: usize, floor: f64) -> f64 {
        if lo > hi {
            return floor;
        }
        // The samples behind the centre (to `mid`) and ahead of it (from `mid + 1`).
        let mid = centre.clamp(lo as i64 - 1, hi as i64);
        let behind = (mid >= lo as i64).then_some((lo, mid as usize));
        let ahead = (mid < hi as i64).then_some(((mid + 1) as usize, hi));
        // The run next to the centre on each side first: the cam is highest there.
        let mut best = floor;
        if let Some((lo, b)) = behind {
            best = best.max(self.run(block_start(b).max(lo), b, centre));
        }
        if let Some((a, hi)) = ahead {
            best = best.max(self.run(a, block_end(a).min(hi), centre));
        }
        if let Some((lo, b)) = behind {
            let side = self.blocks.max(lo / BLOCK, b / BLOCK);
            let mut end = block_start(b);
            while end > lo {
                let (a, b) = (block_start(end - 1).max(lo), end - 1);
                let near = (centre - b as i64) as usize;
                if side + self.zc_beyond[near] <= best {
                    break;
                }
                if self.block_max[a / BLOCK] + self.zc_beyond[near] > best {
                    best = best.max(self.run(a, b, centre));
                }
                end = a;
            }
        }
        if let Some((a, hi)) = ahead {
            let side = self.blocks.max(a / BLOCK, hi / BLOCK);
            let mut start = block_end(a) + 1;
            while start <= hi {
                let (a, b) = (start, block_end(start).min(hi));
                let near = (a as i64 - centre) as usize;
                if side + self.zc_beyond[near] <= best {
                    break;
                }
                if self.block_max[a / BLOCK] + self.zc_beyond[near] > best {
                    best = best.max(self.run(a, b, centre));
                }
                start = b + 1;
            }
        }
        best
    }

    /// The largest sum over the run `a..=b`, which lies wholly on one side of `centre`.
    #[inline(always)]
    fn run(&self, a: usize, b: usize, centre: i64) -> f64 {
        let reach = self.zc.len() - 1;
        if (b as i64) <= centre {
            // Offsets centre - a down to centre - b.
            let far = (centre - a as i64) as usize;
            let near = (centre - b as i64) as usize;
            max_sum(&self.h[a..=b], &self.zc_rev[reach - far..=reach - near])
        } else {
            let near = (a as i64 - centre) as usize;
            max_sum(&self.h[a..=b], &self.zc[near..=near + (b - a)])
        }
    }
}

/// The first sample of the block holding sample `i`.
#[inline(always)]
fn block_start(i: usize) -> usize {
    i / BLOCK * BLOCK
}

/// The last sample of the block holding sample `i`.
#[inline(always)]
fn block_end(i: usize) -> usize {
    block_start(i) + BLOCK - 1
}

/// `max_i (a_i + b_i)` of two equal-length runs, in four interleaved partial maxima so that the
/// vector unit can keep them (a single running maximum is a serial chain).
#[inline(always)]
pub(super) fn max_sum(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let mut acc = [f64::NEG_INFINITY; 4];
    let (ac, ar) = a.as_chunks::<4>();
    let (bc, br) = b.as_chunks::<4>();
    for (x, y) in ac.iter().zip(bc) {
        for l in 0..4 {
            let c = x[l] + y[l];
            acc[l] = if c > acc[l] { c } else { acc[l] };
        }
    }
    let tail = ar
        .iter()
        .zip(br)
        .fold(f64::NEG_INFINITY, |m, (x, y)| m.max(x + y));
    acc.iter().fold(tail, |m, v| m.max(*v))
}

/// The largest value of a sequence over any index range, in two look-ups: level `j` holds the
/// maxima over runs of `2^j`.
struct RangeMax {
    levels: Vec<Vec<f64>>,
}

impl RangeMax {
    fn new(v: &[f64]) -> Self {
        let mut levels = vec![v.to_vec()];
        let mut span = 1;
        while 2 * span <= v.len() {
            let last = levels.last().expect("level 0");
            let next = (0..=v.len() - 2 * span)
                .map(|i| last[i].max(last[i + span]))
                .collect();
            levels.push(next);
            span *= 2;
        }
        Self { levels }
    }

    /// The largest value over `lo..=hi`.
    #[inline(always)]
    fn max(&self, lo: usize, hi: usize) -> f64 {
        let j = (hi - lo + 1).ilog2() as usize;
        let level = &self.levels[j];
        level[lo].max(level[hi + 1 - (1 << j)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every sum under the cam, one at a time.
    fn every_sum(h: &[f64], zc: &[f64], centre: i64, lo: usize, hi: usize, floor: f64) -> f64 {
        (lo..=hi).fold(floor, |m, i| {
            m.max(h[i] + zc[(i as i64 - centre).unsigned_abs() as usize])
        })
    }

    /// The search against every sum, bit for bit: a truck tyre's cam over a smooth hump, over a
    /// rough surface, over a flat one (where every run ties) and over one with a tall spike far
    /// from the centre, centred on and off the samples, with and without a floor.
    #[test]
    fn the_search_is_the_largest_of_every_sum() {
        let reach = 650;
        let cam = super::super::Cam {
            a_e: 0.6506,
            b_e: 0.6423,
            c_e: 1.7359,
            l_s: 0.3,
        };
        let zc: Vec<f64> = (0..=reach).map(|m| cam.height(m as f64 * 1e-3)).collect();
        let hump: Vec<f64> = (0..400)
            .map(|i| 0.05 * (1.0 - ((i as f64 - 200.0) / 200.0).powi(2)))
            .collect();
        let mut state = 12345u64;
        let rough: Vec<f64> = (0..3000)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02
            })
            .collect();
        let flat = vec![0.0; 300];
        let mut spike = vec![0.0; 2000];
        spike[1500] = 0.6;
        for h in [&hump, &rough, &flat, &spike] {
            let surface = Surface::new(h, &zc);
            let len = h.len() as i64;
            for centre in (-(reach as i64)..len + reach as i64).step_by(5) {
                let lo = (centre - reach as i64).max(0);
                let hi = (centre + reach as i64).min(len - 1);
                if lo > hi {
                    continue;
                }
                let (lo, hi) = (lo as usize, hi as usize);
                for floor in [f64::NEG_INFINITY, cam.b_e] {
                    let want = every_sum(h, &zc, centre, lo, hi, floor);
                    let got = surface.lift(centre, lo, hi, floor);
                    assert_eq!(got.to_bits(), want.to_bits(), "centre {centre}");
                }
            }
        }
    }

    #[test]
    fn range_maxima_are_the_maxima_of_the_range() {
        let v: Vec<f64> = (0..37)
            .map(|i| ((i * 17) % 11) as f64 - 0.5 * i as f64)
            .collect();
        let table = RangeMax::new(&v);
        for lo in 0..v.len() {
            for hi in lo..v.len() {
                let want = v[lo..=hi].iter().copied().fold(f64::NEG_INFINITY, f64::max);
                assert_eq!(table.max(lo, hi), want, "{lo}..={hi}");
            }
        }
    }
}
