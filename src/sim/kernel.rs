//! Small dense matrices stored column by column in whole lanes of four, for the stepping loop:
//! `y += M[:, c]·s` over a column is a few independent lane operations that the compiler keeps
//! in vector registers, with no bounds checks inside.

use faer::MatRef;

/// A matrix's entries row by row, for the stepping loops' dot products.
pub(crate) fn row_major(a: MatRef<'_, f64>) -> Vec<f64> {
    (0..a.nrows())
        .flat_map(|r| (0..a.ncols()).map(move |c| a[(r, c)]))
        .collect()
}

/// Four consecutive rows of one column.
pub(crate) type Lane = [f64; 4];

/// A row-major matrix also kept in blocks of four rows, column by column, so that the dot
/// products of four rows with one vector run side by side in the lanes of one vector.
///
/// Lane `l` of a block does for its row exactly what [`super::discretize::dot`] does: the same
/// four partial sums over whole chunks of four columns, the same tail, added in the same
/// order. So every product `M·x` taken this way has the bits of the row-by-row dot products,
/// at a fraction of their instructions for the small matrices of a truck (a few dozen rows and
/// columns, where a dot product's loop overhead outweighs its arithmetic).
#[derive(Debug, Clone, Default)]
pub(crate) struct RowBlocks {
    rows: usize,
    cols: usize,
    /// Block `b`, column `j` at `b·cols + j`: rows `4b .. 4b + 4` (zeros past the last row).
    data: Vec<Lane>,
}

impl RowBlocks {
    /// From the `rows × cols` row-major entries `rm`.
    pub fn new(rm: &[f64], rows: usize, cols: usize) -> Self {
        debug_assert_eq!(rm.len(), rows * cols);
        let mut data = vec![[0.0; 4]; rows.div_ceil(4) * cols];
        for r in 0..rows {
            for j in 0..cols {
                data[(r / 4) * cols + j][r % 4] = rm[r * cols + j];
            }
        }
        Self { rows, cols, data }
    }

    /// Number of rows.
    #[inline(always)]
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of blocks of four rows.
    #[inline(always)]
    pub fn n_blocks(&self) -> usize {
        self.rows.div_ceil(4)
    }

    /// Block `b` of four rows, as its columns.
    #[inline(always)]
    pub fn block(&self, b: usize) -> &[Lane] {
        &self.data[b * self.cols..(b + 1) * self.cols]
    }

    /// `out[r] = dot(row r, x)` for every row, as the row-by-row dot products give them.
    #[inline(always)]
    pub fn mul(&self, x: &[f64], out: &mut [f64]) {
        for b in 0..self.n_blocks() {
            let v = block_dot(self.block(b), x);
            store_rows(&v, b, out, self.rows);
        }
    }
}

/// The dot products of a block's four rows (given as its columns) with `x`, lane by lane as
/// [`super::discretize::dot`] takes each: over the first `min(columns, x.len())` entries.
#[inline(always)]
pub(crate) fn block_dot(cols: &[Lane], x: &[f64]) -> Lane {
    let n = cols.len().min(x.len());
    let (cols, x) = (&cols[..n], &x[..n]);
    let (whole, tail_cols) = cols.as_chunks::<4>();
    let (xs, tail_x) = x.as_chunks::<4>();
    let mut acc = [[0.0f64; 4]; 4];
    for (c, s) in whole.iter().zip(xs) {
        for l in 0..4 {
            for r in 0..4 {
                acc[l][r] += c[l][r] * s[l];
            }
        }
    }
    let mut tail = [0.0f64; 4];
    for (c, &s) in tail_cols.iter().zip(tail_x) {
        for r in 0..4 {
            tail[r] += c[r] * s;
        }
    }
    std::array::from_fn(|r| (acc[0][r] + acc[1][r]) + (acc[2][r] + acc[3][r]) + tail[r])
}

/// Lanes `v` of block `b` into `out`, up to row `rows`.
#[inline(always)]
pub(crate) fn store_rows(v: &Lane, b: usize, out: &mut [f64], rows: usize) {
    let end = (4 * b + 4).min(rows);
    out[4 * b..end].copy_from_slice(&v[..end - 4 * b]);
}

/// Runs `$fixed` with the lane count `$nb` as the constant `$NB` (1 to 8 lanes, matrices of up
/// to 32 rows), `$other` for more.
macro_rules! by_lanes {
    ($nb:expr, $NB:ident => $fixed:expr, $other:expr) => {
        by_lanes!(@arms $nb, $NB, $fixed, $other; 1 2 3 4 5 6 7 8)
    };
    (@arms $nb:expr, $NB:ident, $fixed:expr, $other:expr; $($n:literal)*) => {
        match $nb {
            $($n => {
                const $NB: usize = $n;
                $fixed
            })*
            _ => $other,
        }
    };
}

/// A `rows × cols` matrix, column-major, each column padded with zeros to whole lanes.
#[derive(Debug, Clone)]
pub(crate) struct Cols {
    /// Lanes per column.
    pub nb: usize,
    cols: usize,
    data: Vec<Lane>,
}

impl Cols {
    /// From `f(row, col)`.
    pub fn from_fn(rows: usize, cols: usize, f: impl Fn(usize, usize) -> f64) -> Self {
        let nb = rows.div_ceil(4);
        let mut data = vec![[0.0; 4]; nb * cols];
        for c in 0..cols {
            for r in 0..rows {
                data[c * nb + r / 4][r % 4] = f(r, c);
            }
        }
        Self { nb, cols, data }
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Column `c`.
    #[inline]
    pub fn col(&self, c: usize) -> &[Lane] {
        &self.data[c * self.nb..(c + 1) * self.nb]
    }

    /// The columns as arrays of `NB` lanes, for loops whose lane count is fixed at compile
    /// time. `NB` must be [`Self::nb`].
    #[inline(always)]
    pub fn fixed<const NB: usize>(&self) -> &[[Lane; NB]] {
        debug_assert_eq!(self.nb, NB);
        as_columns(&self.data)
    }

    /// `out = M·x`, `x` of length `cols`, `out` of `nb` lanes.
    #[inline(always)]
    pub fn mul(&self, x: &[f64], out: &mut [Lane]) {
        by_lanes!(self.nb, NB => mul_fixed::<NB>(self, x, out), {
            out.fill([0.0; 4]);
            for (c, &s) in x[..self.cols].iter().enumerate() {
                axpy(out, self.col(c), s);
            }
        })
    }

    /// `out = M·x + Σ_c D[:, c]·w[c]`, skipping the zero entries of `w`: [`Self::mul`] and then
    /// [`axpy`] of each column of `D` in turn, the same sums in the same order (so the same
    /// bits), with `out` kept in registers throughout.
    #[inline(always)]
    pub fn mul_add(&self, x: &[f64], d: &Cols, w: &[f64], out: &mut [Lane]) {
        debug_assert_eq!(self.nb, d.nb);
        by_lanes!(self.nb, NB => {
            mul_fixed::<NB>(self, x, out);
            add_fixed::<NB>(d, w, None, out);
        }, {
            self.mul(x, out);
            add_columns(d, w, None, out);
        })
    }

    /// `out += Σ_c (M[:, c]·a[c] + B[:, c]·b[c])`, term by term in that order, skipping zero
    /// entries of `a` and `b`: [`axpy`] of each column in turn, the same sums in the same order
    /// (so the same bits), with `out` kept in registers throughout.
    #[inline(always)]
    pub fn add_pairs(&self, a: &[f64], other: &Cols, b: &[f64], out: &mut [Lane]) {
        debug_assert_eq!(self.nb, other.nb);
        by_lanes!(self.nb, NB => add_fixed::<NB>(self, a, Some((other, b)), out), {
            add_columns(self, a, Some((other, b)), out)
        })
    }
}

/// `out += Σ_c (m[:, c]·a[c] + o[:, c]·b[c])` column by column with [`axpy`], zero entries
/// skipped; without `o`, `out += m·a`.
#[inline(always)]
fn add_columns(m: &Cols, a: &[f64], o: Option<(&Cols, &[f64])>, out: &mut [Lane]) {
    for (c, &s) in a[..m.cols].iter().enumerate() {
        if s != 0.0 {
            axpy(out, m.col(c), s);
        }
        if let Some((o, b)) = o
            && b[c] != 0.0
        {
            axpy(out, o.col(c), b[c]);
        }
    }
}

/// [`add_columns`] with the lane count known at compile time, so that `out` stays in
/// registers.
#[inline(always)]
fn add_fixed<const NB: usize>(m: &Cols, a: &[f64], o: Option<(&Cols, &[f64])>, out: &mut [Lane]) {
    let out: &mut [Lane; NB] = (&mut out[..NB]).try_into().expect("NB lanes");
    let mut acc = *out;
    let cols: &[[Lane; NB]] = as_columns(&m.data);
    let other = o.map(|(o, b)| (as_columns::<NB>(&o.data), b));
    for (c, (col, &s)) in cols.iter().zip(&a[..m.cols]).enumerate() {
        if s != 0.0 {
            lanes_axpy(&mut acc, col, s);
        }
        if let Some((ocols, b)) = other
            && b[c] != 0.0
        {
            lanes_axpy(&mut acc, &ocols[c], b[c]);
        }
    }
    *out = acc;
}

/// [`axpy`] with the lane count known at compile time, into a register accumulator.
#[inline(always)]
pub(crate) fn lanes_axpy<const NB: usize>(acc: &mut [Lane; NB], col: &[Lane; NB], s: f64) {
    for (a, c) in acc.iter_mut().zip(col) {
        for l in 0..4 {
            a[l] += c[l] * s;
        }
    }
}

/// `M·x` with the lane count known at compile time, so that the whole result stays in
/// registers.
#[inline(always)]
fn mul_fixed<const NB: usize>(m: &Cols, x: &[f64], out: &mut [Lane]) {
    let mut acc = [[0.0f64; 4]; NB];
    sum_columns(&mut acc, as_columns(&m.data), &x[..m.cols]);
    out[..NB].copy_from_slice(&acc);
}

/// `acc += Σ_c cols[c]·x[c]` over the first `min(cols.len(), x.len())` columns, one
/// [`lanes_axpy`] after another in column order, two columns a turn of the loop: with one,
/// the loop's own instructions are a third of the sum's for five lanes.
#[inline(always)]
pub(crate) fn sum_columns<const NB: usize>(acc: &mut [Lane; NB], cols: &[[Lane; NB]], x: &[f64]) {
    let n = cols.len().min(x.len());
    let (pairs, odd) = cols[..n].as_chunks::<2>();
    let (xs, x_odd) = x[..n].as_chunks::<2>();
    for (c, s) in pairs.iter().zip(xs) {
        lanes_axpy(acc, &c[0], s[0]);
        lanes_axpy(acc, &c[1], s[1]);
    }
    if let (Some(c), Some(&s)) = (odd.first(), x_odd.first()) {
        lanes_axpy(acc, c, s);
    }
}

fn as_columns<const NB: usize>(data: &[Lane]) -> &[[Lane; NB]] {
    let (cols, rest) = data.as_chunks::<NB>();
    debug_assert!(rest.is_empty());
    cols
}

/// `out += col·s`.
#[inline(always)]
pub(crate) fn axpy(out: &mut [Lane], col: &[Lane], s: f64) {
    for (o, c) in out.iter_mut().zip(col) {
        for l in 0..4 {
            o[l] += c[l] * s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fused sums against `axpy` of one column after another, the loop they replace: the
    /// same bits for every lane count (the fixed ones and the general one beyond 32 rows),
    /// with zero inputs skipped in both.
    #[test]
    fn fused_sums_are_the_column_by_column_sums_bit_for_bit() {
        for rows in [1, 3, 4, 5, 8, 10, 13, 19, 32, 33, 40] {
            let cols = 6;
            let f = |k: usize| {
                move |r: usize, c: usize| ((r * 37 + c * 11 + k) % 17) as f64 / 7.0 - 1.1
            };
            let (m, o, g) = (
                Cols::from_fn(rows, cols, f(0)),
                Cols::from_fn(rows, cols, f(3)),
                Cols::from_fn(rows, 9, f(5)),
            );
            let a = [0.3, 0.0, -1.7, 2.5e-3, 0.0, 9.0];
            let b = [0.0, 1.25, -0.5, 0.0, 4.0, -2.0e-4];
            let x: Vec<f64> = (0..9).map(|c| (c as f64 - 4.2) / 3.0).collect();
            let start: Vec<Lane> = (0..m.nb)
                .map(|i| [i as f64 + 0.5, -1.0, 2.0, 1e-3])
                .collect();

            let mut want = start.clone();
            for (c, (&ac, &bc)) in a.iter().zip(&b).enumerate() {
                if ac != 0.0 {
                    axpy(&mut want, m.col(c), ac);
                }
                if bc != 0.0 {
                    axpy(&mut want, o.col(c), bc);
                }
            }
            let mut got = start.clone();
            m.add_pairs(&a, &o, &b, &mut got);
            assert_eq!(got, want, "add_pairs, {rows} rows");

            let mut want = vec![[0.0; 4]; m.nb];
            g.mul(&x, &mut want);
            for (c, &ac) in a.iter().enumerate() {
                if ac != 0.0 {
                    axpy(&mut want, m.col(c), ac);
                }
            }
            let mut got = start;
            g.mul_add(&x, &m, &a, &mut got);
            assert_eq!(got, want, "mul_add, {rows} rows");
        }
    }

    #[test]
    fn product_matches_the_definition_for_every_lane_count() {
        for rows in [1, 3, 4, 5, 8, 10, 13, 17, 22] {
            let cols = 7;
            let m = Cols::from_fn(rows, cols, |r, c| (r * 31 + c * 7) as f64 * 0.25 - 3.0);
            let x: Vec<f64> = (0..cols).map(|c| 1.0 / (c as f64 + 1.5)).collect();
            let mut out = vec![[0.0; 4]; m.nb];
            m.mul(&x, &mut out);
            let flat = out.as_flattened();
            for (r, got) in flat[..rows].iter().enumerate() {
                let want: f64 = x
                    .iter()
                    .enumerate()
                    .map(|(c, xc)| ((r * 31 + c * 7) as f64 * 0.25 - 3.0) * xc)
                    .sum();
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{rows} {r}"
                );
            }
            assert!(flat[rows..].iter().all(|v| *v == 0.0));
        }
    }
}
