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

    /// `out = M·x`, `x` of length `cols`, `out` of `nb` lanes.
    #[inline(always)]
    pub fn mul(&self, x: &[f64], out: &mut [Lane]) {
        match self.nb {
            1 => mul_fixed::<1>(self, x, out),
            2 => mul_fixed::<2>(self, x, out),
            3 => mul_fixed::<3>(self, x, out),
            4 => mul_fixed::<4>(self, x, out),
            5 => mul_fixed::<5>(self, x, out),
            6 => mul_fixed::<6>(self, x, out),
            7 => mul_fixed::<7>(self, x, out),
            8 => mul_fixed::<8>(self, x, out),
            _ => {
                out.fill([0.0; 4]);
                for (c, &s) in x[..self.cols].iter().enumerate() {
                    axpy(out, self.col(c), s);
                }
            }
        }
    }
}

/// `M·x` with the lane count known at compile time, so that the whole result stays in
/// registers.
#[inline(always)]
fn mul_fixed<const NB: usize>(m: &Cols, x: &[f64], out: &mut [Lane]) {
    let mut acc = [[0.0f64; 4]; NB];
    let cols: &[[Lane; NB]] = as_columns(&m.data);
    for (col, &s) in cols.iter().zip(&x[..m.cols]) {
        for (a, c) in acc.iter_mut().zip(col) {
            for l in 0..4 {
                a[l] += c[l] * s;
            }
        }
    }
    out[..NB].copy_from_slice(&acc);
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
