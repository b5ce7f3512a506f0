//! The free segments of a fast crossing scanned for peaks and tyre-force minima, only for as
//! long as their envelope says a sample there could still beat what has been seen.
//!
//! On a free segment the bound on output `r` at sample `j` is `Σ |G_r,part|·|ζ_part|·e^{σ·j·dt}`,
//! which never rises. The scan steps the segment in modal form and evaluates only the outputs
//! whose bound still exceeds their peak (or, for a tyre force, its largest negative or positive
//! excursion);
//! once none does, the rest of the segment cannot change a reported extreme.
//!
//! References: docs/physics.md section 6.

use super::kernel::Lane;
use super::modal::ModalForm;
use super::record::{CHECK_EVERY, Extremes, FLUSH_EVERY, MARGIN, Record, Segment, chord_margin};

/// Most samples a block jumped whole may span.
const MAX_BLOCK: usize = 256;

/// Buffers of the scan, reused from case to case.
#[derive(Debug, Default)]
pub(super) struct ScanBuffers {
    active: Vec<usize>,
    y: Vec<Lane>,
    /// Each output at the last sample reached, the state after a jump and the outputs still
    /// scanned there.
    last: Vec<f64>,
    jumped: Vec<f64>,
    ends: Vec<f64>,
    /// Whether each output is a tyre force, and the bound of each output still scanned.
    tyre: Vec<bool>,
    bound: Vec<f64>,
}

/// Scans free segment `s` of `record` from its start for as long as its bound lets a sample
/// beat a peak or a tyre-force extreme. Outputs that can no longer beat theirs drop out of the
/// scan.
///
/// Samples go by in blocks of [`CHECK_EVERY`] to [`MAX_BLOCK`]. A block of `m` samples is first
/// tried whole: the state jumps to its last sample with `R(m)`, and the outputs still scanned
/// are evaluated there. No sample inside lies further above the chord between the block's ends
/// than [`chord_margin`], so where that cannot beat an output's extremes the samples inside are
/// not evaluated and the next block is twice as long; otherwise the block is tried again at
/// [`CHECK_EVERY`] samples, then stepped sample by sample. A jump rounds differently from `m` single steps, so
/// the extremes it sees may differ from stepping every sample in their last bits.
#[inline(always)]
pub(super) fn scan(
    form: &ModalForm,
    record: &mut Record,
    s: usize,
    ext: &mut Extremes,
    tyre_rows: &[usize],
    ws: &mut ScanBuffers,
) {
    let Segment::Free(seg) = record.segments[s] else {
        return;
    };
    let st = &record.stretches[seg.stretch];
    let base = seg.first - 1;
    let len = seg.len();
    ws.y.resize(form.g_cols.nb, [0.0; 4]);
    let zeta = &mut record.scratch.zeta;
    let norms = &mut record.scratch.norms;
    zeta.clear();
    zeta.extend_from_slice(&st.zeta);
    // Each output at the last sample reached, for the chord of the next block: the stretch's
    // own first sample to begin with.
    ws.last.clear();
    ws.last
        .extend((0..ext.peak.len()).map(|r| form.output(r, zeta)));
    ws.tyre.clear();
    ws.tyre.resize(ext.peak.len(), false);
    for &r in tyre_rows {
        ws.tyre[r] = true;
    }
    ws.active.clear();
    ws.active.extend(0..ext.peak.len());
    let mut j = 0;
    // Part norms at sample j + 1, the next to evaluate; the bound never rises after it.
    norms.clear();
    norms.extend_from_slice(&st.norm);
    form.shrink(norms, 1);
    let mut flush_at = 0;
    let mut block = CHECK_EVERY;
    while j < len {
        if !keep_active(form, norms, ext, ws) {
            return;
        }
        if j >= flush_at {
            form.flush_tiny(zeta);
            flush_at = j + FLUSH_EVERY;
        }
        // A block jumped whole doubles the next one, up to MAX_BLOCK; a block that is not
        // tried again at the least size, then stepped.
        let from = j;
        let mut jumped = false;
        let mut size = block.min(len - j);
        while size >= CHECK_EVERY {
            if jumped_block(form, zeta, norms, size, ext, ws) {
                j += size;
                for &r in &ws.active {
                    ext.see_row(r, base + j, ws.last[r]);
                }
                block = (2 * size).min(MAX_BLOCK);
                jumped = true;
                break;
            }
            size = if size > CHECK_EVERY { CHECK_EVERY } else { 0 };
        }
        if !jumped {
            block = CHECK_EVERY;
            let m = CHECK_EVERY.min(len - j);
            step_samples(form, zeta, (base + j, m), ext, ws);
            j += m;
        }
        form.shrink(norms, j - from);
    }
}

/// Drops from `ws.active` the outputs whose bound from part norms `norms` can no longer beat
/// their extremes, keeping the bound of the others in `ws.bound`; whether any is left. An
/// output dropped stays dropped: its bound never rises and its extremes never fall.
#[inline(always)]
fn keep_active(form: &ModalForm, norms: &[f64], ext: &Extremes, ws: &mut ScanBuffers) -> bool {
    let up = 1.0 + MARGIN;
    ws.bound.clear();
    let mut kept = 0;
    for i in 0..ws.active.len() {
        let r = ws.active[i];
        let b = form.bound_from(r, norms);
        let u = b * up;
        if u > ext.peak[r] || (ws.tyre[r] && (u > ext.neg[r] || u > ext.pos[r])) {
            ws.active[kept] = r;
            ws.bound.push(b);
            kept += 1;
        }
    }
    ws.active.truncate(kept);
    !ws.active.is_empty()
}

/// Steps `zeta` `m` samples from sample `k`, the outputs still scanned seen at each of them
/// and the last kept in `ws.last`.
#[inline(always)]
fn step_samples(
    form: &ModalForm,
    zeta: &mut [f64],
    (k, m): (usize, usize),
    ext: &mut Extremes,
    ws: &mut ScanBuffers,
) {
    let all = ws.active.len() > 3;
    for i in 1..=m {
        form.step(zeta);
        if all {
            // Every output at once in lanes is cheaper than one dot product each.
            form.g_cols.mul(zeta, &mut ws.y);
            let y = ws.y.as_flattened();
            for &r in &ws.active {
                ext.see_row(r, k + i, y[r]);
                ws.last[r] = y[r];
            }
        } else {
            for &r in &ws.active {
                let y = form.output(r, zeta);
                ext.see_row(r, k + i, y);
                ws.last[r] = y;
            }
        }
    }
}

/// Tries the next block of `block` samples whole, from the state `zeta` at its first sample's
/// predecessor with part norms `norms` at its first sample: whether no sample inside it can
/// beat the extremes of the outputs still scanned (`ws.active`). If so, `zeta` is the state at
/// its last sample and `ws.last` the outputs there; otherwise both are as they were.
#[inline(always)]
fn jumped_block(
    form: &ModalForm,
    zeta: &mut Vec<f64>,
    norms: &[f64],
    block: usize,
    ext: &Extremes,
    ws: &mut ScanBuffers,
) -> bool {
    ws.jumped.clear();
    ws.jumped.extend_from_slice(zeta);
    form.advance(&mut ws.jumped, block);
    ws.ends.clear();
    for (&r, &bound) in ws.active.iter().zip(&ws.bound) {
        let (a, b) = (ws.last[r], form.output(r, &ws.jumped));
        let over = chord_margin(form, r, norms, block, bound);
        let top = a.max(b) + over;
        let bottom = (-a).max(-b) + over;
        if top.max(bottom) >= ext.peak[r]
            || (ws.tyre[r] && (bottom >= ext.neg[r] || top >= ext.pos[r]))
        {
            return false;
        }
        ws.ends.push(b);
    }
    for (&r, &b) in ws.active.iter().zip(&ws.ends) {
        ws.last[r] = b;
    }
    std::mem::swap(zeta, &mut ws.jumped);
    true
}
