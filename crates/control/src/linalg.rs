//! The few fixed-size products the online code needs. Plain loops over arrays: no
//! allocation, no bounds that depend on input.

/// y = M v for an R×C matrix stored as rows.
#[inline]
pub fn mat_vec<const R: usize, const C: usize>(m: &[[f32; C]; R], v: &[f32; C]) -> [f32; R] {
    let mut out = [0.0; R];
    for (o, row) in out.iter_mut().zip(m.iter()) {
        *o = dot(row, v);
    }
    out
}

/// Whether the R×C matrix M keeps the two axes of eq. 19 apart: the rows of its first half
/// read only the first half of the vector and the rows of its second half only the second
/// half (states [x, ẋ, y, ẏ], inputs and outputs [x, y]); every other entry is exactly 0.
pub fn is_decoupled<const R: usize, const C: usize>(m: &[[f32; C]; R]) -> bool {
    m.iter().enumerate().all(|(i, row)| {
        row.iter()
            .enumerate()
            .all(|(j, &a)| (i < R / 2) == (j < C / 2) || a == 0.0)
    })
}

/// [`mat_vec`] of a decoupled M ([`is_decoupled`]) without its zero entries, half the
/// products. The same sums but for the sign of a zero one: for a finite v each skipped term
/// 0·v is ±0, which leaves any other sum as it is.
#[inline]
pub fn mat_vec_decoupled<const R: usize, const C: usize>(
    m: &[[f32; C]; R],
    v: &[f32; C],
) -> [f32; R] {
    let mut out = [0.0; R];
    for (i, (o, row)) in out.iter_mut().zip(m.iter()).enumerate() {
        let columns = if i < R / 2 { 0..C / 2 } else { C / 2..C };
        // From −0.0, as in `dot`.
        let mut s = -0.0;
        for j in columns {
            s += row[j] * v[j];
        }
        *o = s;
    }
    out
}

/// M v, by axis when `decoupled` (which M then must be).
#[inline]
pub fn mat_vec_if<const R: usize, const C: usize>(
    m: &[[f32; C]; R],
    v: &[f32; C],
    decoupled: bool,
) -> [f32; R] {
    if decoupled {
        mat_vec_decoupled(m, v)
    } else {
        mat_vec(m, v)
    }
}

/// Σ a_i b_i.
#[inline]
pub fn dot<const N: usize>(a: &[f32; N], b: &[f32; N]) -> f32 {
    // −0.0 is the additive identity of IEEE-754, so the compiler drops the first addition
    // (from 0.0 it may not: 0.0 + −0.0 is +0.0). Only the sign of an all-zero sum differs.
    let mut s = -0.0;
    for i in 0..N {
        s += a[i] * b[i];
    }
    s
}

/// a + b.
#[inline]
pub fn add<const N: usize>(a: &[f32; N], b: &[f32; N]) -> [f32; N] {
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = a[i] + b[i];
    }
    out
}

/// a − b.
#[inline]
pub fn sub<const N: usize>(a: &[f32; N], b: &[f32; N]) -> [f32; N] {
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = a[i] - b[i];
    }
    out
}

/// True when every element is finite.
#[inline]
pub fn all_finite(v: &[f32]) -> bool {
    // 0·v is ±0 for a finite v and NaN for ±inf and NaN, so the sum is 0 exactly when all
    // are finite: one comparison instead of one per element.
    v.iter().fold(0.0f32, |s, &x| s + 0.0 * x) == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decoupled_products_equal_the_full_ones() {
        // A small LCG: deterministic, no dev-dependency.
        let mut s = 0x51ed_270bu32;
        let mut next = move || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            // Some exact zeros (and negative zeros) among values of every size.
            match s >> 28 {
                0 => 0.0,
                1 => -0.0,
                _ => ((s >> 8) as f32 / 65536.0 - 128.0) * 10f32.powi((s & 7) as i32 - 4),
            }
        };
        for _ in 0..10_000 {
            let mut a = [[0.0f32; 4]; 4];
            let mut b = [[0.0f32; 2]; 4];
            let mut k = [[0.0f32; 4]; 2];
            let v4 = [next(), next(), next(), next()];
            let v2 = [next(), next()];
            for (i, row) in a.iter_mut().enumerate() {
                for (j, e) in row.iter_mut().enumerate() {
                    *e = if (i < 2) == (j < 2) { next() } else { 0.0 };
                }
            }
            for (i, row) in b.iter_mut().enumerate() {
                row[i / 2] = next();
            }
            for (i, row) in k.iter_mut().enumerate() {
                row[2 * i] = next();
                row[2 * i + 1] = next();
            }
            assert!(is_decoupled(&a) && is_decoupled(&b) && is_decoupled(&k));
            let pairs = [
                (
                    mat_vec(&a, &v4).to_vec(),
                    mat_vec_decoupled(&a, &v4).to_vec(),
                ),
                (
                    mat_vec(&b, &v2).to_vec(),
                    mat_vec_decoupled(&b, &v2).to_vec(),
                ),
                (
                    mat_vec(&k, &v4).to_vec(),
                    mat_vec_decoupled(&k, &v4).to_vec(),
                ),
            ];
            for (full, by_axis) in pairs {
                for (f, d) in full.iter().zip(&by_axis) {
                    // Equal, and bit for bit unless zero (whose sign may differ).
                    assert!(
                        f == d && (*f == 0.0 || f.to_bits() == d.to_bits()),
                        "{f} {d}"
                    );
                }
            }
        }
    }

    #[test]
    fn all_finite_sees_every_non_finite_value() {
        assert!(all_finite(&[]));
        assert!(all_finite(&[
            1.0,
            -0.0,
            f32::MAX,
            -f32::MAX,
            f32::MIN_POSITIVE
        ]));
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            for i in 0..4 {
                let mut v = [1.0f32, -2.0, 0.0, 3e38];
                v[i] = bad;
                assert!(!all_finite(&v), "{v:?}");
            }
        }
    }

    #[test]
    fn a_coupling_entry_is_seen() {
        let mut a = [[1.0f32; 4]; 4];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                if (i < 2) != (j < 2) {
                    *e = 0.0;
                }
            }
        }
        assert!(is_decoupled(&a));
        a[1][2] = 1e-30;
        assert!(!is_decoupled(&a));
        assert!(!is_decoupled(&[[1.0f32, f32::NAN], [0.0, 1.0]]));
        assert!(is_decoupled(&[[1.0f32, -0.0], [0.0, 1.0]]));
    }
}
