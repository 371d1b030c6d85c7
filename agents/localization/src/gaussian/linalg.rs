//! Small fixed-size linear algebra for the Gaussian filters: 3×3 covariances of
//! (x, y, θ), 2×2 innovation covariances of (range, bearing), and the guards that keep a
//! covariance symmetric positive-definite and finite. Plain arrays, no allocation.

// index loops read like the formulas they implement
#![allow(clippy::needless_range_loop)]

/// A 3×3 matrix, row-major.
pub(crate) type M3 = [[f64; 3]; 3];
/// A 2×2 matrix, row-major.
pub(crate) type M2 = [[f64; 2]; 2];

/// The zero 3×3 matrix.
pub(crate) const ZERO3: M3 = [[0.0; 3]; 3];

/// A diagonal 3×3 matrix.
#[inline]
pub(crate) fn diag3(a: f64, b: f64, c: f64) -> M3 {
    [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]]
}

/// `a · b`.
#[inline]
pub(crate) fn mul3(a: &M3, b: &M3) -> M3 {
    let mut o = ZERO3;
    for (i, row) in o.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    o
}

/// `aᵀ`.
#[inline]
pub(crate) fn transpose3(a: &M3) -> M3 {
    let mut o = ZERO3;
    for (i, row) in a.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            o[j][i] = *v;
        }
    }
    o
}

/// `a · b · aᵀ`.
#[inline]
pub(crate) fn sandwich3(a: &M3, b: &M3) -> M3 {
    mul3(&mul3(a, b), &transpose3(a))
}

/// `a + b`.
#[inline]
pub(crate) fn add3(a: &M3, b: &M3) -> M3 {
    let mut o = *a;
    for (i, row) in o.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v += b[i][j];
        }
    }
    o
}

/// Lower Cholesky factor `L` with `L·Lᵀ = a`, or `None` when `a` is not (numerically)
/// positive-definite or not finite.
pub(crate) fn cholesky3(a: &M3) -> Option<M3> {
    let mut l = ZERO3;
    for i in 0..3 {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if !(s.is_finite() && s > 1e-300) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// Inverse of a symmetric positive-definite 3×3 matrix (via its Cholesky factor), or
/// `None` when it is not positive-definite.
pub(crate) fn inverse_spd3(a: &M3) -> Option<M3> {
    let l = cholesky3(a)?;
    // inverse of the lower triangle
    let mut li = ZERO3;
    for i in 0..3 {
        li[i][i] = 1.0 / l[i][i];
        for j in 0..i {
            let mut s = 0.0;
            for k in j..i {
                s -= l[i][k] * li[k][j];
            }
            li[i][j] = s / l[i][i];
        }
    }
    // a⁻¹ = L⁻ᵀ L⁻¹
    let mut o = ZERO3;
    for (i, row) in o.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            let mut s = 0.0;
            for k in i.max(j)..3 {
                s += li[k][i] * li[k][j];
            }
            *v = s;
        }
    }
    let out = symmetrised3(&o);
    out.iter().flatten().all(|v| v.is_finite()).then_some(out)
}

/// `(a + aᵀ) / 2`.
#[inline]
pub(crate) fn symmetrised3(a: &M3) -> M3 {
    let mut o = *a;
    for i in 0..3 {
        for j in (i + 1)..3 {
            let m = 0.5 * (a[i][j] + a[j][i]);
            o[i][j] = m;
            o[j][i] = m;
        }
    }
    o
}

/// Bounds on a pose covariance's diagonal: variances of x and y, and of θ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct VarBounds {
    /// Smallest variance of x and y, m².
    pub min_xy: f64,
    /// Largest variance of x and y, m².
    pub max_xy: f64,
    /// Smallest variance of θ, rad².
    pub min_theta: f64,
    /// Largest variance of θ, rad².
    pub max_theta: f64,
}

/// Makes `a` a usable covariance: symmetric, diagonal clamped into the bounds (a
/// non-finite diagonal becomes the largest allowed variance), correlations clamped to
/// |ρ| ≤ 0.99, and, if the result still has no Cholesky factor, the correlations halved
/// until it has (at worst the diagonal alone). The result is always symmetric
/// positive-definite and finite.
pub(crate) fn make_pd3(a: &M3, b: &VarBounds) -> M3 {
    let mut o = symmetrised3(a);
    let lo = [b.min_xy, b.min_xy, b.min_theta];
    let hi = [b.max_xy, b.max_xy, b.max_theta];
    for i in 0..3 {
        let d = o[i][i];
        o[i][i] = if d.is_finite() {
            d.clamp(lo[i], hi[i])
        } else {
            hi[i]
        };
    }
    for i in 0..3 {
        for j in (i + 1)..3 {
            let lim = 0.99 * (o[i][i] * o[j][j]).sqrt();
            let v = o[i][j];
            let v = if v.is_finite() {
                v.clamp(-lim, lim)
            } else {
                0.0
            };
            o[i][j] = v;
            o[j][i] = v;
        }
    }
    for _ in 0..8 {
        if cholesky3(&o).is_some() {
            return o;
        }
        for i in 0..3 {
            for j in 0..3 {
                if i != j {
                    o[i][j] *= 0.5;
                }
            }
        }
    }
    diag3(o[0][0], o[1][1], o[2][2])
}

/// Inverse of a 2×2 matrix and its determinant, or `None` when the determinant is not a
/// positive finite number (the matrices inverted here are covariances).
#[inline]
pub(crate) fn inverse2(a: &M2) -> Option<(M2, f64)> {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    if !(det.is_finite() && det > 1e-300) {
        return None;
    }
    let inv = [
        [a[1][1] / det, -a[0][1] / det],
        [-a[1][0] / det, a[0][0] / det],
    ];
    Some((inv, det))
}

/// `vᵀ · a · v` for a 2-vector.
#[inline]
pub(crate) fn quad2(a: &M2, v: [f64; 2]) -> f64 {
    v[0] * (a[0][0] * v[0] + a[0][1] * v[1]) + v[1] * (a[1][0] * v[0] + a[1][1] * v[1])
}

/// True when `a` is finite, symmetric to a relative 1e-9 and has a Cholesky factor.
#[cfg(test)]
pub(crate) fn is_spd3(a: &M3) -> bool {
    for i in 0..3 {
        for j in 0..3 {
            let tol = 1e-9 * (a[i][i].abs() + a[j][j].abs()) + 1e-300;
            if !a[i][j].is_finite() || (a[i][j] - a[j][i]).abs() > tol {
                return false;
            }
        }
    }
    cholesky3(a).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    const B: VarBounds = VarBounds {
        min_xy: 1e-6,
        max_xy: 100.0,
        min_theta: 1e-6,
        max_theta: 40.0,
    };

    #[test]
    fn spd_inverse_round_trips() {
        let a = [[2.0, 0.3, 0.1], [0.3, 1.0, -0.2], [0.1, -0.2, 0.5]];
        let i = inverse_spd3(&a).unwrap();
        let p = mul3(&a, &i);
        for (r, row) in p.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-12, "{p:?}");
            }
        }
    }

    #[test]
    fn make_pd_repairs_indefinite_and_nan() {
        let bad = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        assert!(!is_spd3(&bad));
        assert!(is_spd3(&make_pd3(&bad, &B)));
        let nan = [
            [f64::NAN, 0.0, 0.0],
            [0.0, 1.0, f64::INFINITY],
            [0.0, 1.0, 1.0],
        ];
        assert!(is_spd3(&make_pd3(&nan, &B)));
        let corr = [[1.0, 0.98, 0.98], [0.98, 1.0, -0.98], [0.98, -0.98, 1.0]];
        assert!(cholesky3(&corr).is_none());
        assert!(is_spd3(&make_pd3(&corr, &B)));
    }
}
