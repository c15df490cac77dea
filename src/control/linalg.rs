//! Small fixed-size linear algebra the m-dimensional laws need beyond nalgebra's generic
//! operators, written on `SMatrix<f64, M, M>` for any const `M` without trait bounds or
//! allocation: the eigen-decomposition of a symmetric matrix (cyclic Jacobi), and the
//! determinant and inverse of a general square matrix (LU with partial pivoting).
//!
//! The planar laws (m = 2) keep their closed-form 2 × 2 code paths, so their numbers are
//! bit-identical to what they were before the task dimension became a parameter; these
//! routines serve m ≠ 2.

use nalgebra::{Matrix2, SMatrix, SVector};

/// The `M × M` matrix as a 2 × 2 one (exact copies of the entries; `M` must be 2).
#[inline]
pub(crate) fn to2<const M: usize>(a: &SMatrix<f64, M, M>) -> Matrix2<f64> {
    Matrix2::from_fn(|i, j| a[(i, j)])
}

/// A 2 × 2 matrix as an `M × M` one (exact copies; `M` must be 2).
#[inline]
pub(crate) fn from2<const M: usize>(a: &Matrix2<f64>) -> SMatrix<f64, M, M> {
    SMatrix::from_fn(|i, j| a[(i, j)])
}

/// Eigenvalues and orthonormal eigenvectors (columns) of a symmetric matrix, by cyclic Jacobi
/// rotations until every off-diagonal entry is below `1e-15` of the Frobenius norm (at most 64
/// sweeps; for m ≤ 6 a handful suffice). Only the symmetric part of `a` is used. The
/// eigenvalues come unsorted, in the order of the columns.
pub(crate) fn symmetric_eigen<const M: usize>(
    a: &SMatrix<f64, M, M>,
) -> (SVector<f64, M>, SMatrix<f64, M, M>) {
    let mut s = (a + a.transpose()) * 0.5;
    let mut v = SMatrix::<f64, M, M>::identity();
    let scale = s.norm();
    if !scale.is_finite() || scale == 0.0 {
        return (s.diagonal(), v);
    }
    for _ in 0..64 {
        let mut off: f64 = 0.0;
        for p in 0..M {
            for q in p + 1..M {
                off = off.max(s[(p, q)].abs());
            }
        }
        if off <= 1e-15 * scale {
            break;
        }
        for p in 0..M {
            for q in p + 1..M {
                let apq = s[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                // The rotation that zeroes s[p][q] (Golub & Van Loan, Alg. 8.5.1).
                let tau = (s[(q, q)] - s[(p, p)]) / (2.0 * apq);
                let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let sn = t * c;
                for k in 0..M {
                    let (skp, skq) = (s[(k, p)], s[(k, q)]);
                    s[(k, p)] = c * skp - sn * skq;
                    s[(k, q)] = sn * skp + c * skq;
                }
                for k in 0..M {
                    let (spk, sqk) = (s[(p, k)], s[(q, k)]);
                    s[(p, k)] = c * spk - sn * sqk;
                    s[(q, k)] = sn * spk + c * sqk;
                }
                for k in 0..M {
                    let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vkp - sn * vkq;
                    v[(k, q)] = sn * vkp + c * vkq;
                }
            }
        }
    }
    (s.diagonal(), v)
}

/// λmax / λmin of a symmetric matrix that should be positive definite; ∞ if λmin is not > 0
/// or anything is NaN.
pub(crate) fn spd_condition<const M: usize>(a: &SMatrix<f64, M, M>) -> f64 {
    if a.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    let (values, _) = symmetric_eigen(a);
    let max = values.max();
    let min = values.min();
    if max > 0.0 && min > 0.0 {
        max / min
    } else {
        f64::INFINITY
    }
}

/// `(det A, A⁻¹)` by LU with partial pivoting; the inverse is `None` when a pivot is exactly
/// zero or anything is not finite (the determinant is then 0 or NaN).
pub(crate) fn det_and_inverse<const M: usize>(
    a: &SMatrix<f64, M, M>,
) -> (f64, Option<SMatrix<f64, M, M>>) {
    let mut lu = *a;
    let mut perm: [usize; M] = std::array::from_fn(|i| i);
    let mut det = 1.0;
    for k in 0..M {
        let mut pivot = k;
        for i in k + 1..M {
            if lu[(i, k)].abs() > lu[(pivot, k)].abs() {
                pivot = i;
            }
        }
        if pivot != k {
            lu.swap_rows(pivot, k);
            perm.swap(pivot, k);
            det = -det;
        }
        let d = lu[(k, k)];
        det *= d;
        if d == 0.0 || !d.is_finite() {
            return (if d.is_nan() { f64::NAN } else { 0.0 }, None);
        }
        for i in k + 1..M {
            let f = lu[(i, k)] / d;
            lu[(i, k)] = f;
            for j in k + 1..M {
                lu[(i, j)] -= f * lu[(k, j)];
            }
        }
    }
    // Solve L U X = P I column by column.
    let mut inv = SMatrix::<f64, M, M>::zeros();
    for c in 0..M {
        let mut y = SVector::<f64, M>::from_fn(|i, _| if perm[i] == c { 1.0 } else { 0.0 });
        for i in 0..M {
            for j in 0..i {
                y[i] -= lu[(i, j)] * y[j];
            }
        }
        for i in (0..M).rev() {
            for j in i + 1..M {
                y[i] -= lu[(i, j)] * y[j];
            }
            y[i] /= lu[(i, i)];
        }
        inv.set_column(c, &y);
    }
    if det.is_finite() && inv.iter().all(|v| v.is_finite()) {
        (det, Some(inv))
    } else {
        (det, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Matrix6};

    #[test]
    fn jacobi_recovers_a_rotated_spectrum() {
        let q = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        let d = Matrix3::from_diagonal(&nalgebra::Vector3::new(5.0, 0.5, 2.0));
        let a = q * d * q.transpose();
        let (values, v) = symmetric_eigen(&a);
        // Orthonormal V and A V = V Λ to round-off of O(5) numbers (~1e-15); 1e-12 has margin.
        assert!((v.transpose() * v - Matrix3::identity()).amax() < 1e-12);
        assert!((a * v - v * Matrix3::from_diagonal(&values)).amax() < 1e-12);
        let mut sorted: Vec<f64> = values.iter().copied().collect();
        sorted.sort_by(f64::total_cmp);
        assert!((sorted[0] - 0.5).abs() < 1e-12 && (sorted[2] - 5.0).abs() < 1e-12);
        assert!((spd_condition(&a) - 10.0).abs() < 1e-10);
        assert_eq!(
            spd_condition(&Matrix3::from_diagonal_element(-1.0)),
            f64::INFINITY
        );
    }

    #[test]
    fn lu_determinant_and_inverse() {
        let a =
            Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 + if i == j { 4.0 } else { 0.0 });
        let (det, inv) = det_and_inverse(&a);
        let inv = inv.expect("regular");
        // Products of O(10) numbers: round-off ~1e-14.
        assert!((a * inv - Matrix6::identity()).amax() < 1e-12);
        let reference = a.determinant();
        assert!(
            (det - reference).abs() < 1e-9 * reference.abs(),
            "{det} vs {reference}"
        );
        let singular = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        let (det, inv) = det_and_inverse(&singular);
        assert!(inv.is_none() || det.abs() < 1e-12, "{det}");
    }
}
