//! [`SpdFactor`]: the Cholesky factorisation of a small symmetric positive definite matrix of
//! compile-time size, for the mass matrix M (N × N) and the null-space inertia Mv (R × R).
//!
//! Why not `nalgebra::Cholesky`: its generic column-view code (axpy over dynamically ranged
//! views, a separate adjoint solve) is a quarter of a controller tick at N = 3; the same
//! factorisation on plain arrays with every bound a constant unrolls completely.
//!
//! The results are bit-for-bit those of `nalgebra::Cholesky::new(a)?.solve(b)` (0.35): the same
//! operations in the same order (running subtraction in the factorisation and the forward
//! substitution, a dot product subtracted at once in the back substitution, divisions by the
//! pivots rather than multiplications by their inverses), so swapping one for the other changes
//! no trajectory, not even one that chaos amplifies. The failure rule is nalgebra's too: a
//! pivot that is not > 0 (zero, negative or NaN) means "not positive definite".

use nalgebra::SMatrix;

/// `A = L Lᵀ` with L lower triangular, for a symmetric positive definite `N × N` matrix A. Only
/// the lower triangle of A is read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpdFactor<const N: usize> {
    /// `l[i][j]` = L_ij for j ≤ i (row-major; the strict upper part is unused).
    l: [[f64; N]; N],
}

impl<const N: usize> SpdFactor<N> {
    /// Factorises `a`; `None` unless every pivot is > 0 (so also for NaN entries).
    #[inline]
    pub fn new(a: &SMatrix<f64, N, N>) -> Option<Self> {
        let mut l = [[0.0; N]; N];
        for j in 0..N {
            let mut d = a[(j, j)];
            for x in &l[j][..j] {
                d -= x * x;
            }
            // NaN must fail too.
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            let s = d.sqrt();
            l[j][j] = s;
            for i in j + 1..N {
                let mut v = a[(i, j)];
                for (x, y) in l[i][..j].iter().zip(&l[j][..j]) {
                    v -= x * y;
                }
                l[i][j] = v / s;
            }
        }
        Some(Self { l })
    }

    /// L.
    pub fn l(&self) -> SMatrix<f64, N, N> {
        SMatrix::from_fn(|i, j| if j <= i { self.l[i][j] } else { 0.0 })
    }

    /// `X = A⁻¹ B`, by forward (L y = b) then back (Lᵀ x = y) substitution on each column.
    #[inline]
    pub fn solve<const C: usize>(&self, b: &SMatrix<f64, N, C>) -> SMatrix<f64, N, C> {
        let mut x = *b;
        for c in 0..C {
            for i in 0..N {
                let mut v = x[(i, c)];
                for k in 0..i {
                    v -= self.l[i][k] * x[(k, c)];
                }
                x[(i, c)] = v / self.l[i][i];
            }
            for i in (0..N).rev() {
                let mut dot = 0.0;
                for k in i + 1..N {
                    dot += self.l[k][i] * x[(k, c)];
                }
                x[(i, c)] = (x[(i, c)] - dot) / self.l[i][i];
            }
        }
        x
    }

    /// `A⁻¹`.
    #[inline]
    pub fn inverse(&self) -> SMatrix<f64, N, N> {
        self.solve(&SMatrix::<f64, N, N>::identity())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Cholesky, Matrix3, SMatrix};

    fn spd4() -> SMatrix<f64, 4, 4> {
        let b = SMatrix::<f64, 4, 4>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 1.7);
        b * b.transpose() + SMatrix::<f64, 4, 4>::identity() * 0.5
    }

    #[test]
    fn is_bit_for_bit_nalgebra() {
        let a = spd4();
        let ours = SpdFactor::new(&a).expect("SPD");
        let theirs = Cholesky::new(a).expect("SPD");
        assert_eq!(ours.l(), theirs.l());
        let b = SMatrix::<f64, 4, 2>::from_fn(|i, j| i as f64 - 2.0 * j as f64 + 0.3);
        assert_eq!(ours.solve(&b), theirs.solve(&b));
        assert_eq!(ours.inverse(), theirs.inverse());
        // A Table I mass matrix and a 3 × 2 right-hand side, as the controller solves them.
        let m = Matrix3::new(282.1, 143.6, 51.2, 143.6, 108.4, 50.9, 51.2, 50.9, 50.245);
        let jt = SMatrix::<f64, 3, 2>::new(-2.0, 0.4, -0.7, 1.3, -0.1, 0.7);
        let ours = SpdFactor::new(&m).expect("SPD");
        let theirs = Cholesky::new(m).expect("SPD");
        assert_eq!(ours.solve(&jt), theirs.solve(&jt));
        assert!((m * ours.inverse() - Matrix3::identity()).amax() < 1e-12);
    }

    #[test]
    fn rejects_what_nalgebra_rejects() {
        let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(SpdFactor::new(&indefinite).is_none());
        assert!(Cholesky::new(indefinite).is_none());
        let mut nan = Matrix3::identity();
        nan[(1, 1)] = f64::NAN;
        assert!(SpdFactor::new(&nan).is_none());
        assert!(Cholesky::new(nan).is_none());
        assert!(SpdFactor::new(&Matrix3::zeros()).is_none());
        let one = SMatrix::<f64, 1, 1>::new(4.0);
        let f = SpdFactor::new(&one).expect("4 > 0");
        assert_eq!(
            f.solve(&SMatrix::<f64, 1, 3>::new(2.0, 4.0, -8.0))
                .as_slice(),
            &[0.5, 1.0, -2.0]
        );
    }
}
