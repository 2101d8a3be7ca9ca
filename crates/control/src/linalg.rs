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
    v.iter().all(|x| x.is_finite())
}
