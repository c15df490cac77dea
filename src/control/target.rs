//! The impedance target (12) `Md γ̈ + Cd γ̇ + Gd γ = f` (`γ = x − x0`, `f` the force on the
//! tip), its factorisation into the filter matrices Υ, Ψ of (15), and the ideal response that
//! the closed loop should reproduce.
//!
//! Every type is generic over the task dimension `M` (default 2, the planar tip): m × m
//! matrices Md, Cd, Gd, m impedance axes. The planar constructors ([`ImpedanceTarget::new`],
//! [`ImpedanceTarget::isotropic`], [`ImpedanceTarget::diagonal`]) are those of `M = 2`; the
//! m-dimensional ones are [`ImpedanceTarget::from_matrices`], [`ImpedanceTarget::uniform`] and
//! [`ImpedanceTarget::from_diagonals`].
//!
//! The factorisation needs Md, Cd, Gd to be symmetric and simultaneously diagonalisable (one
//! orthonormal basis V in which all three are diagonal, i.e. they commute pairwise). In V the
//! target decouples into m scalar second-order systems, the "impedance axes", and on each
//! `Υ + Ψ = kd`, `ΨΥ = kp` (with Υ̇ = 0) makes υ, ψ the roots of `s² − kd s + kp = 0`.

use nalgebra::{Matrix2, SMatrix, SVector, Vector2};
use serde::{Deserialize, Serialize};

use super::gains::{Definiteness, Gain, check_symmetric};
use super::linalg::symmetric_eigen;
use super::{ControlError, fmt_sig};

/// The desired impedance of (12), world frame: inertia Md (kg), damping Cd (N s/m), stiffness
/// Gd (N/m), each `M × M` (rotational rows of a pose task in kg m², N m s/rad, N m/rad).
/// Constant; the paper's Cd(q, q̇), Gd(q) are not supported.
///
/// JSON: `{"md": …, "cd": …, "gd": …}`, each a [`Gain`] (number, diagonal or rows). Parsing
/// runs [`ImpedanceTarget::factorise`], so an unusable target is a parse error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TargetSpec", into = "TargetSpec")]
pub struct ImpedanceTarget<const M: usize = 2> {
    /// Desired inertia Md, kg; symmetric positive definite.
    pub md: SMatrix<f64, M, M>,
    /// Desired damping Cd, N s/m; symmetric, commuting with Md and Gd.
    pub cd: SMatrix<f64, M, M>,
    /// Desired stiffness Gd, N/m; symmetric, commuting with Md and Cd.
    pub gd: SMatrix<f64, M, M>,
}

/// The JSON form of [`ImpedanceTarget`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetSpec {
    md: Gain,
    cd: Gain,
    gd: Gain,
}

/// What a task gain's size error says the `M` values are: `(one per task coordinate x, y)`.
pub(crate) fn task_context(m: usize) -> String {
    match m {
        2 => "(one per task coordinate x, y)".to_owned(),
        3 => "(one per task coordinate x, y, z)".to_owned(),
        6 => "(one per task coordinate x, y, z, φx, φy, φz)".to_owned(),
        _ => format!("(one per task coordinate, {m} of them)"),
    }
}

impl<const M: usize> TryFrom<TargetSpec> for ImpedanceTarget<M> {
    type Error = ControlError;

    fn try_from(spec: TargetSpec) -> Result<Self, ControlError> {
        let context = task_context(M);
        let target = Self {
            md: spec
                .md
                .to_matrix::<M>("target.md", &context, Definiteness::Positive)?,
            cd: spec
                .cd
                .to_matrix::<M>("target.cd", &context, Definiteness::Positive)?,
            gd: spec
                .gd
                .to_matrix::<M>("target.gd", &context, Definiteness::Positive)?,
        };
        target.factorise()?;
        Ok(target)
    }
}

fn gain_of<const M: usize>(m: &SMatrix<f64, M, M>) -> Gain {
    let diagonal = (0..M).all(|i| (0..M).all(|j| i == j || m[(i, j)] == 0.0));
    if diagonal {
        if (1..M).all(|i| m[(i, i)] == m[(0, 0)]) {
            Gain::Scalar(m[(0, 0)])
        } else {
            Gain::Diagonal((0..M).map(|i| m[(i, i)]).collect())
        }
    } else {
        Gain::Full(
            (0..M)
                .map(|i| (0..M).map(|j| m[(i, j)]).collect())
                .collect(),
        )
    }
}

impl<const M: usize> From<ImpedanceTarget<M>> for TargetSpec {
    fn from(t: ImpedanceTarget<M>) -> Self {
        Self {
            md: gain_of(&t.md),
            cd: gain_of(&t.cd),
            gd: gain_of(&t.gd),
        }
    }
}

impl ImpedanceTarget<2> {
    /// From full 2 × 2 matrices (checked by [`ImpedanceTarget::factorise`]).
    pub fn new(md: Matrix2<f64>, cd: Matrix2<f64>, gd: Matrix2<f64>) -> Self {
        Self { md, cd, gd }
    }

    /// `Md = md I`, `Cd = cd I`, `Gd = gd I` (2 × 2).
    pub fn isotropic(md: f64, cd: f64, gd: f64) -> Self {
        Self::uniform(md, cd, gd)
    }

    /// Diagonal 2 × 2 matrices in the world x, y axes.
    pub fn diagonal(md: [f64; 2], cd: [f64; 2], gd: [f64; 2]) -> Self {
        Self::from_diagonals(md, cd, gd)
    }
}

impl<const M: usize> ImpedanceTarget<M> {
    /// From full `M × M` matrices (checked by [`ImpedanceTarget::factorise`]).
    pub fn from_matrices(
        md: SMatrix<f64, M, M>,
        cd: SMatrix<f64, M, M>,
        gd: SMatrix<f64, M, M>,
    ) -> Self {
        Self { md, cd, gd }
    }

    /// `Md = md I`, `Cd = cd I`, `Gd = gd I` (`M × M`).
    pub fn uniform(md: f64, cd: f64, gd: f64) -> Self {
        let i = SMatrix::<f64, M, M>::identity();
        Self::from_matrices(i * md, i * cd, i * gd)
    }

    /// Diagonal `M × M` matrices in the world task axes.
    pub fn from_diagonals(md: [f64; M], cd: [f64; M], gd: [f64; M]) -> Self {
        let d = |v: [f64; M]| SMatrix::<f64, M, M>::from_diagonal(&SVector::from(v));
        Self::from_matrices(d(md), d(cd), d(gd))
    }

    /// Checks the target and factorises it into Υ, Ψ (15); see [`TargetFactorisation::new`].
    pub fn factorise(&self) -> Result<TargetFactorisation<M>, ControlError> {
        TargetFactorisation::new(self)
    }
}

/// One impedance axis: the target restricted to a common eigenvector of Md, Cd, Gd.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisFactors<const M: usize = 2> {
    /// The axis direction (a column of V), unit vector, world frame.
    pub direction: SVector<f64, M>,
    /// Inertia along the axis, kg.
    pub md: f64,
    /// Damping along the axis, N s/m.
    pub cd: f64,
    /// Stiffness along the axis, N/m.
    pub gd: f64,
    /// kd = cd / md (Kd = Md⁻¹ Cd of (14)), 1/s.
    pub kd: f64,
    /// kp = gd / md (Kp = Md⁻¹ Gd of (14)), 1/s².
    pub kp: f64,
    /// kf = 1 / md (Kf = Md⁻¹ of (14)), 1/kg.
    pub kf: f64,
    /// υ, the larger root of `s² − kd s + kp` (Υ of (15)), 1/s.
    pub upsilon: f64,
    /// ψ, the smaller root (Ψ of (15)), 1/s.
    pub psi: f64,
}

impl<const M: usize> AxisFactors<M> {
    /// `e^{A t}` for the axis' companion matrix `A = [[0, 1], [−kp, −kd]]` (state [y, ẏ] of
    /// `ÿ + kd ẏ + kp y = 0`), in closed form by Putzer's algorithm with the eigenvalues
    /// λ1 = −υ, λ2 = −ψ: `e^{At} = e^{λ1 t} I + r(t) (A − λ1 I)`,
    /// `r(t) = (e^{λ1 t} − e^{λ2 t}) / (λ1 − λ2) = e^{λ2 t} expm1((λ1 − λ2) t) / (λ1 − λ2)`.
    /// The expm1 form is exact to round-off also for (nearly) equal roots, where it tends to
    /// `t e^{λ2 t}` (the critically damped case is taken exactly).
    pub fn companion_exp(&self, t: f64) -> Matrix2<f64> {
        let (u, p) = (self.upsilon, self.psi);
        let e1 = (-u * t).exp();
        let delta = p - u; // λ1 − λ2 ≤ 0
        let r = if delta == 0.0 {
            t * (-p * t).exp()
        } else {
            (-p * t).exp() * (delta * t).exp_m1() / delta
        };
        // A − λ1 I = [[υ, 1], [−kp, υ − kd]] = [[υ, 1], [−υψ, −ψ]].
        Matrix2::new(e1 + r * u, r, -r * u * p, e1 - r * p)
    }
}

/// Md, Cd, Gd decomposed on their common eigenbasis, with Υ, Ψ (15) and Kd, Kp, Kf (14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetFactorisation<const M: usize = 2> {
    target: ImpedanceTarget<M>,
    basis: SMatrix<f64, M, M>,
    axes: [AxisFactors<M>; M],
    upsilon: SMatrix<f64, M, M>,
    psi: SMatrix<f64, M, M>,
    kd: SMatrix<f64, M, M>,
    kp: SMatrix<f64, M, M>,
    kf: SMatrix<f64, M, M>,
}

fn fmt_dir<const M: usize>(v: &SVector<f64, M>) -> String {
    let parts: Vec<String> = v.iter().map(|&x| fmt_sig(x, 4)).collect();
    format!("[{}]", parts.join(", "))
}

/// Rotation angle θ of the orthonormal eigenbasis `[[cos θ, −sin θ], [sin θ, cos θ]]` of a
/// symmetric 2 × 2 matrix, folded into (−π/4, π/4] so that diagonal input gives V = I.
fn eigen_angle(s: &Matrix2<f64>) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    let b = 0.5 * (s[(0, 1)] + s[(1, 0)]);
    let mut theta = 0.5 * (2.0 * b).atan2(s[(0, 0)] - s[(1, 1)]);
    // A quarter turn only swaps (and flips) the eigenvectors.
    if theta > FRAC_PI_4 {
        theta -= FRAC_PI_2;
    } else if theta <= -FRAC_PI_4 {
        theta += FRAC_PI_2;
    }
    theta
}

/// The orthonormal eigenbasis of the symmetric `generic`: for m = 2 the closed-form rotation
/// (so that planar targets factorise exactly as they always have); otherwise V = I for a
/// diagonal matrix and the Jacobi eigenvectors, each column's largest entry made positive,
/// for any other.
fn common_basis<const M: usize>(generic: &SMatrix<f64, M, M>) -> SMatrix<f64, M, M> {
    if M == 2 {
        let (sin, cos) = eigen_angle(&super::linalg::to2(generic)).sin_cos();
        return super::linalg::from2(&Matrix2::new(cos, -sin, sin, cos));
    }
    let diagonal = (0..M).all(|i| (0..M).all(|j| i == j || generic[(i, j)] == 0.0));
    if diagonal {
        return SMatrix::identity();
    }
    let (_, mut v) = symmetric_eigen(generic);
    for mut c in v.column_iter_mut() {
        let k = c.iamax();
        if c[k] < 0.0 {
            c.neg_mut();
        }
    }
    v
}

impl<const M: usize> TargetFactorisation<M> {
    /// Checks and factorises `target`:
    /// 1. all entries finite and each matrix symmetric to 1e-12 relative;
    /// 2. pairwise commuting, `‖AB − BA‖ ≤ 1e-9 ‖A‖ ‖B‖` (Frobenius);
    /// 3. V = the eigenbasis of the generic combination `Md/‖Md‖ + a Cd/‖Cd‖ + b Gd/‖Gd‖`
    ///    (a = √2 − 1, b = π − 3: irrational, so equal eigenvalues of the combination do not
    ///    arise by accident), and each matrix is diagonal in V to 1e-9 relative;
    /// 4. on each axis: md > 0, kd > 0, kp > 0 and `kd² ≥ 4 kp` (over- or critically damped,
    ///    with 1e-12 relative slack so that `Cd = 2 sqrt(Gd Md)` computed in floating point is
    ///    accepted as critical);
    /// 5. υ = (kd + sqrt(kd² − 4 kp)) / 2 (the larger root), ψ = kp / υ (no cancellation).
    ///
    /// The matrices are then rebuilt as `V diag(…) Vᵀ`, so Υ and Ψ commute exactly.
    pub fn new(target: &ImpedanceTarget<M>) -> Result<Self, ControlError> {
        let fail = |message: String| Err(ControlError::Target { message });
        let named = [("Md", &target.md), ("Cd", &target.cd), ("Gd", &target.gd)];
        for (name, m) in named {
            if let Some(v) = m.iter().find(|v| !v.is_finite()) {
                return fail(format!("{name} has the entry {v}: expected finite values"));
            }
            if let Err((i, j)) = check_symmetric(m) {
                return fail(format!(
                    "{name} is not symmetric ({name}[{i}][{j}] = {}, {name}[{j}][{i}] = {}): \
                     Md, Cd and Gd must be symmetric",
                    m[(i, j)],
                    m[(j, i)]
                ));
            }
        }
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            let (na, ma) = named[a];
            let (nb, mb) = named[b];
            let commutator = (ma * mb - mb * ma).norm();
            let tol = 1e-9 * ma.norm() * mb.norm();
            if commutator > tol {
                return fail(format!(
                    "{na} and {nb} do not commute (‖{na} {nb} − {nb} {na}‖ = {} > 1e-9·‖{na}‖·‖{nb}‖ = {}): \
                     Md, Cd and Gd must be diagonal in one common orthonormal basis",
                    fmt_sig(commutator, 4),
                    fmt_sig(tol, 4)
                ));
            }
        }
        let weights = [
            1.0,
            std::f64::consts::SQRT_2 - 1.0,
            std::f64::consts::PI - 3.0,
        ];
        let mut generic = SMatrix::<f64, M, M>::zeros();
        for ((_, m), w) in named.iter().zip(weights) {
            let n = m.norm();
            if n > 0.0 {
                generic += *m * (w / n);
            }
        }
        let basis = common_basis(&generic);
        let mut diag = [[0.0; M]; 3];
        for (k, (name, m)) in named.iter().enumerate() {
            let d = basis.transpose() * *m * basis;
            let mut off: f64 = 0.0;
            for i in 0..M {
                for j in i + 1..M {
                    off = off.max(0.5 * (d[(i, j)].abs() + d[(j, i)].abs()));
                }
            }
            if off > 1e-9 * m.norm() {
                return fail(format!(
                    "{name} is not diagonal in the common eigenbasis (off-diagonal {}): \
                     Md, Cd and Gd must be simultaneously diagonalisable",
                    fmt_sig(off, 4)
                ));
            }
            diag[k] = std::array::from_fn(|i| d[(i, i)]);
        }
        let mut axes = [AxisFactors {
            direction: SVector::zeros(),
            md: 0.0,
            cd: 0.0,
            gd: 0.0,
            kd: 0.0,
            kp: 0.0,
            kf: 0.0,
            upsilon: 0.0,
            psi: 0.0,
        }; M];
        for (i, axis) in axes.iter_mut().enumerate() {
            let direction = basis.column(i).into_owned();
            let (md, cd, gd) = (diag[0][i], diag[1][i], diag[2][i]);
            let label = format!("axis {} (direction {})", i + 1, fmt_dir(&direction));
            let s = |x: f64| fmt_sig(x, 4);
            if md.is_nan() || md <= 0.0 {
                return fail(format!(
                    "{label}: Md = {}: the desired inertia Md must be positive definite",
                    s(md)
                ));
            }
            let (kd, kp, kf) = (cd / md, gd / md, 1.0 / md);
            if kp.is_nan() || kp <= 0.0 {
                return fail(format!(
                    "{label}: kp = Gd/Md = {} (Gd = {}, Md = {}) is not > 0: ΨΥ = kp has no \
                     positive solution, so the stiffness Gd must be positive definite",
                    s(kp),
                    s(gd),
                    s(md)
                ));
            }
            if kd.is_nan() || kd <= 0.0 {
                return fail(format!(
                    "{label}: kd = Cd/Md = {} (Cd = {}, Md = {}) is not > 0: Υ + Ψ = kd has no \
                     positive solution, so the damping Cd must be positive definite",
                    s(kd),
                    s(cd),
                    s(md)
                ));
            }
            let disc = kd * kd - 4.0 * kp;
            if disc < -1e-12 * kd * kd {
                return fail(format!(
                    "{label}: kd² = {} < 4·kp = {} (Cd = {}, Md = {}, Gd = {}): the target is \
                     under-damped, so Υ and Ψ (roots of s² − kd s + kp) are complex; raise Cd to \
                     at least 2·sqrt(Gd·Md) = {}",
                    s(kd * kd),
                    s(4.0 * kp),
                    s(cd),
                    s(md),
                    s(gd),
                    s(2.0 * (gd * md).sqrt())
                ));
            }
            let upsilon = 0.5 * (kd + disc.max(0.0).sqrt());
            *axis = AxisFactors {
                direction,
                md,
                cd,
                gd,
                kd,
                kp,
                kf,
                upsilon,
                psi: kp / upsilon,
            };
        }
        let rebuild = |f: fn(&AxisFactors<M>) -> f64| {
            let d = SVector::<f64, M>::from_fn(|i, _| f(&axes[i]));
            basis * SMatrix::<f64, M, M>::from_diagonal(&d) * basis.transpose()
        };
        Ok(Self {
            target: *target,
            basis,
            axes,
            upsilon: rebuild(|a| a.upsilon),
            psi: rebuild(|a| a.psi),
            kd: rebuild(|a| a.kd),
            kp: rebuild(|a| a.kp),
            kf: rebuild(|a| a.kf),
        })
    }

    /// The target that was factorised.
    pub fn target(&self) -> &ImpedanceTarget<M> {
        &self.target
    }

    /// V: orthonormal, columns = the axis directions; every matrix here is `V diag(…) Vᵀ`.
    pub fn basis(&self) -> SMatrix<f64, M, M> {
        self.basis
    }

    /// The m impedance axes.
    pub fn axes(&self) -> &[AxisFactors<M>; M] {
        &self.axes
    }

    /// Υ of (15), 1/s: the larger root on each axis.
    pub fn upsilon(&self) -> SMatrix<f64, M, M> {
        self.upsilon
    }

    /// Ψ of (15), 1/s: the smaller root on each axis.
    pub fn psi(&self) -> SMatrix<f64, M, M> {
        self.psi
    }

    /// Kd = Md⁻¹ Cd of (14), 1/s.
    pub fn kd(&self) -> SMatrix<f64, M, M> {
        self.kd
    }

    /// Kp = Md⁻¹ Gd of (14), 1/s² (not the controller gain `kp_ctrl`).
    pub fn kp(&self) -> SMatrix<f64, M, M> {
        self.kp
    }

    /// Kf = Md⁻¹ of (14), 1/kg.
    pub fn kf(&self) -> SMatrix<f64, M, M> {
        self.kf
    }

    /// The steady displacement of (12) under a constant force f on the tip: `γ = Gd⁻¹ f`, m.
    pub fn steady_state_displacement(&self, f: &SVector<f64, M>) -> SVector<f64, M> {
        let mut d = SVector::zeros();
        for a in &self.axes {
            d += a.direction * (a.direction.dot(f) / a.gd);
        }
        d
    }
}

/// The ideal response `x_imp` of the target (12), `Md ẍ + Cd ẋ + Gd (x − x0) = f`, world frame,
/// x0 fixed, advanced by an exact zero-order-hold discretisation: on each impedance axis
/// (coordinate y = uᵀ(x − x0)) the state [y − y_ss, ẏ], y_ss = uᵀf / gd, is multiplied by the
/// closed-form matrix exponential [`AxisFactors::companion_exp`]. For a force held constant over
/// the step the result is exact to round-off, whatever dt.
#[derive(Debug, Clone, Copy)]
pub struct IdealImpedance<const M: usize = 2> {
    /// Position x_imp, m.
    pub x: SVector<f64, M>,
    /// Velocity ẋ_imp, m/s.
    pub xd: SVector<f64, M>,
    x0: SVector<f64, M>,
    axes: [AxisFactors<M>; M],
    /// The step `exp` was computed for (NaN: none yet).
    exp_dt: f64,
    /// `companion_exp(exp_dt)` per axis: the loop steps with one dt, so the exp/expm1 calls
    /// per step are made once.
    exp: [Matrix2<f64>; M],
}

/// Equal state and target; the cached matrix exponentials are not part of the value.
impl<const M: usize> PartialEq for IdealImpedance<M> {
    fn eq(&self, other: &Self) -> bool {
        self.x == other.x && self.xd == other.xd && self.x0 == other.x0 && self.axes == other.axes
    }
}

impl<const M: usize> IdealImpedance<M> {
    /// Starts at `x`, `xd`, with the target's rest position `x0`.
    pub fn new(
        factors: &TargetFactorisation<M>,
        x0: SVector<f64, M>,
        x: SVector<f64, M>,
        xd: SVector<f64, M>,
    ) -> Self {
        Self {
            x,
            xd,
            x0,
            axes: factors.axes,
            exp_dt: f64::NAN,
            exp: [Matrix2::zeros(); M],
        }
    }

    /// Starts at rest at x0.
    pub fn at_rest(factors: &TargetFactorisation<M>, x0: SVector<f64, M>) -> Self {
        Self::new(factors, x0, x0, SVector::zeros())
    }

    /// The rest position x0, m.
    pub fn x0(&self) -> SVector<f64, M> {
        self.x0
    }

    /// Advances by `dt` with the force `f` (ON the tip, N) held constant over the step.
    pub fn step(&mut self, f: &SVector<f64, M>, dt: f64) -> Result<(), ControlError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::InvalidPeriod { dt });
        }
        if !f.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFiniteForce {
                f: f.iter().copied().collect(),
            });
        }
        if self.exp_dt != dt {
            for (e, a) in self.exp.iter_mut().zip(&self.axes) {
                *e = a.companion_exp(dt);
            }
            self.exp_dt = dt;
        }
        let gamma = self.x - self.x0;
        let mut x = self.x0;
        let mut xd = SVector::zeros();
        for (a, exp) in self.axes.iter().zip(&self.exp) {
            let u = a.direction;
            let y_ss = u.dot(f) / a.gd;
            let e = exp * Vector2::new(u.dot(&gamma) - y_ss, u.dot(&self.xd));
            x += u * (y_ss + e.x);
            xd += u * e.y;
        }
        self.x = x;
        self.xd = xd;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target_err(t: &ImpedanceTarget) -> String {
        match t.factorise() {
            Ok(f) => panic!("expected an error, got {f:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn section_iv_roots() {
        let f = ImpedanceTarget::isotropic(0.1, 10.0, 200.0)
            .factorise()
            .expect("over-damped");
        for a in f.axes() {
            // kd = 100, kp = 2000: roots 50 ± sqrt(500) = 72.3607, 27.6393.
            assert!((a.upsilon - 72.36).abs() < 1e-2, "{a:?}");
            assert!((a.psi - 27.64).abs() < 1e-2, "{a:?}");
            assert!((a.upsilon - (50.0 + 500f64.sqrt())).abs() < 1e-12);
            // Υ + Ψ = kd and ΨΥ = kp to round-off of numbers ~100, ~2000.
            assert!((a.upsilon + a.psi - a.kd).abs() < 1e-12);
            assert!((a.upsilon * a.psi - a.kp).abs() < 1e-9);
            assert_eq!((a.kf, a.kd), (10.0, 100.0));
        }
        assert_eq!(f.basis(), Matrix2::identity());
        let sum = f.upsilon() + f.psi() - f.kd();
        let prod = f.psi() * f.upsilon() - f.kp();
        assert!(sum.amax() < 1e-12 && prod.amax() < 1e-9);
        let d = f.steady_state_displacement(&Vector2::new(20.0, 10.0));
        // Two divisions: exact to an ulp.
        assert!((d - Vector2::new(0.1, 0.05)).amax() < 1e-16);
    }

    #[test]
    fn the_literal_paper_set_factorises_but_is_far_too_soft() {
        // Gd = 0.1 I: roots 99.99 and 0.01 (docs/equations.md), steady displacement 200 m.
        let f = ImpedanceTarget::isotropic(0.1, 10.0, 0.1)
            .factorise()
            .expect("over-damped");
        let a = f.axes()[0];
        assert!((a.upsilon - 99.99).abs() < 1e-4 && (a.psi - 0.010001).abs() < 1e-6);
        let d = f.steady_state_displacement(&Vector2::new(20.0, 10.0));
        assert!((d - Vector2::new(200.0, 100.0)).amax() < 1e-12);
    }

    #[test]
    fn under_damped_target_is_rejected_with_the_reason() {
        let msg = target_err(&ImpedanceTarget::diagonal(
            [0.1, 0.1],
            [5.0, 10.0],
            [200.0, 200.0],
        ));
        assert_eq!(
            msg,
            "impedance target: axis 1 (direction [1, 0]): kd² = 2500 < 4·kp = 8000 \
             (Cd = 5, Md = 0.1, Gd = 200): the target is under-damped, so Υ and Ψ (roots of \
             s² − kd s + kp) are complex; raise Cd to at least 2·sqrt(Gd·Md) = 8.944"
        );
        // Second axis.
        let msg = target_err(&ImpedanceTarget::diagonal(
            [0.1, 0.1],
            [10.0, 1.0],
            [200.0, 200.0],
        ));
        assert!(
            msg.contains("axis 2 (direction [0, 1]): kd² = 100 < 4·kp = 8000"),
            "{msg}"
        );
    }

    #[test]
    fn critically_damped_target_is_accepted() {
        let (md, gd) = (0.1, 200.0);
        let cd = 2.0 * f64::sqrt(gd * md);
        let f = ImpedanceTarget::isotropic(md, cd, gd)
            .factorise()
            .expect("critical damping is allowed");
        let a = f.axes()[0];
        // Double root kd/2 = sqrt(kp) = 44.72; round-off in kd² − 4kp ~ 1e-12·kd² gives a
        // sqrt term up to ~1e-4 of kd, hence the loose 1e-3.
        assert!((a.upsilon - 44.72136).abs() < 1e-3 && (a.psi - 44.72136).abs() < 1e-3);
    }

    #[test]
    fn zero_or_negative_stiffness_damping_and_inertia_are_rejected() {
        let msg = target_err(&ImpedanceTarget::isotropic(0.1, 10.0, 0.0));
        assert!(
            msg.contains("kp = Gd/Md = 0 (Gd = 0, Md = 0.1) is not > 0"),
            "{msg}"
        );
        let msg = target_err(&ImpedanceTarget::diagonal(
            [0.1, 0.1],
            [10.0, 10.0],
            [200.0, -1.0],
        ));
        assert!(
            msg.contains("axis 2") && msg.contains("kp = Gd/Md = -10"),
            "{msg}"
        );
        let msg = target_err(&ImpedanceTarget::isotropic(0.1, -10.0, 200.0));
        assert!(msg.contains("kd = Cd/Md = -100"), "{msg}");
        let msg = target_err(&ImpedanceTarget::isotropic(-0.1, 10.0, 200.0));
        assert!(msg.contains("Md = -0.1: the desired inertia Md must be positive definite"));
        let msg = target_err(&ImpedanceTarget::isotropic(f64::NAN, 10.0, 200.0));
        assert!(msg.contains("Md has the entry NaN"), "{msg}");
    }

    #[test]
    fn non_commuting_and_asymmetric_targets_are_rejected() {
        let md = Matrix2::new(0.2, 0.0, 0.0, 0.1);
        let cd = Matrix2::new(10.0, 2.0, 2.0, 10.0);
        let gd = Matrix2::identity() * 200.0;
        let msg = target_err(&ImpedanceTarget::new(md, cd, gd));
        assert!(
            msg.starts_with("impedance target: Md and Cd do not commute"),
            "{msg}"
        );
        let msg = target_err(&ImpedanceTarget::new(
            Matrix2::identity() * 0.1,
            cd,
            Matrix2::new(300.0, 0.0, 0.0, 200.0),
        ));
        assert!(
            msg.starts_with("impedance target: Cd and Gd do not commute"),
            "{msg}"
        );
        let msg = target_err(&ImpedanceTarget::new(
            Matrix2::identity() * 0.1,
            Matrix2::new(10.0, 1.0, 2.0, 10.0),
            gd,
        ));
        assert!(
            msg.starts_with("impedance target: Cd is not symmetric (Cd[0][1] = 1, Cd[1][0] = 2)")
        );
    }

    #[test]
    fn rotated_target_is_diagonalised() {
        // Md, Cd, Gd diagonal in a basis rotated by 0.3 rad, with distinct axes.
        let (s, c) = 0.3f64.sin_cos();
        let v = Matrix2::new(c, -s, s, c);
        let rot = |a: f64, b: f64| v * Matrix2::new(a, 0.0, 0.0, b) * v.transpose();
        let t = ImpedanceTarget::new(rot(0.1, 0.2), rot(10.0, 30.0), rot(200.0, 500.0));
        let f = t.factorise().expect("simultaneously diagonalisable");
        // The basis is recovered up to the order and sign of its columns.
        let a = f.axes();
        let along = |d: &Vector2<f64>, u: Vector2<f64>| d.dot(&u).abs();
        let first = Vector2::new(c, s);
        let (ax, other) = if along(&a[0].direction, first) > 0.5 {
            (a[0], a[1])
        } else {
            (a[1], a[0])
        };
        // One atan2 and a few products: round-off ~1e-15.
        assert!((along(&ax.direction, first) - 1.0).abs() < 1e-12);
        assert!((ax.md - 0.1).abs() < 1e-12 && (other.md - 0.2).abs() < 1e-12);
        assert!((ax.kd - 100.0).abs() < 1e-9 && (other.kd - 150.0).abs() < 1e-9);
        // Υ + Ψ = Kd and ΨΥ = Kp as matrices.
        assert!((f.upsilon() + f.psi() - f.kd()).amax() < 1e-9);
        assert!((f.psi() * f.upsilon() - f.kp()).amax() < 1e-7);
        assert!((f.kp() - t.md.try_inverse().expect("Md invertible") * t.gd).amax() < 1e-7);
        let force = Vector2::new(20.0, 10.0);
        let d = f.steady_state_displacement(&force);
        assert!((t.gd * d - force).amax() < 1e-10);
    }

    #[test]
    fn ideal_impedance_matches_the_closed_form_step_response() {
        let f = ImpedanceTarget::isotropic(0.1, 10.0, 200.0)
            .factorise()
            .expect("valid");
        let x0 = Vector2::new(0.4, 2.0);
        let force = Vector2::new(20.0, 10.0);
        let mut imp = IdealImpedance::at_rest(&f, x0);
        let (u, p) = (f.axes()[0].upsilon, f.axes()[0].psi);
        let ss = f.steady_state_displacement(&force);
        let dt = 1e-3;
        let mut worst: f64 = 0.0;
        for k in 1..=500 {
            imp.step(&force, dt).expect("valid step");
            let t = k as f64 * dt;
            // y(t) = y_ss (1 − (υ e^{−ψt} − ψ e^{−υt}) / (υ − ψ)) from rest.
            let shape = 1.0 - (u * (-p * t).exp() - p * (-u * t).exp()) / (u - p);
            worst = worst.max((imp.x - x0 - ss * shape).amax());
        }
        // 500 products with a contraction: round-off accumulates to ~1e-16 · 500 · 0.1 m.
        assert!(worst < 1e-14, "worst {worst}");
        // After 0.5 s the slow mode e^{−27.6·0.5} ≈ 1e-6 is gone.
        assert!((imp.x - x0 - ss).amax() < 1e-6 && imp.xd.amax() < 1e-4);
        assert!(imp.step(&force, 0.0).is_err() && imp.step(&force, f64::NAN).is_err());
    }

    #[test]
    fn ideal_impedance_critically_damped_and_rotated_against_fine_rk4() {
        let (s, c) = 0.7f64.sin_cos();
        let v = Matrix2::new(c, -s, s, c);
        let rot = |a: f64, b: f64| v * Matrix2::new(a, 0.0, 0.0, b) * v.transpose();
        // Axis 1 critically damped: cd = 2 sqrt(gd md) = 2 sqrt(100·1) = 20.
        let t = ImpedanceTarget::new(rot(1.0, 0.5), rot(20.0, 30.0), rot(100.0, 50.0));
        let f = t.factorise().expect("valid");
        let x0 = Vector2::new(0.1, -0.2);
        let mut imp = IdealImpedance::new(&f, x0, Vector2::new(0.3, 0.0), Vector2::new(-1.0, 2.0));
        let force = Vector2::new(-5.0, 8.0);
        let md_inv = t.md.try_inverse().expect("invertible");
        let acc =
            |x: &Vector2<f64>, xd: &Vector2<f64>| md_inv * (force - t.cd * xd - t.gd * (x - x0));
        let (mut x, mut xd) = (imp.x, imp.xd);
        let h = 1e-5;
        for _ in 0..10 {
            imp.step(&force, 0.05).expect("valid");
        }
        for _ in 0..50_000 {
            let a1 = acc(&x, &xd);
            let a2 = acc(&(x + xd * (h / 2.0)), &(xd + a1 * (h / 2.0)));
            let a3 = acc(
                &(x + (xd + a1 * (h / 2.0)) * (h / 2.0)),
                &(xd + a2 * (h / 2.0)),
            );
            let a4 = acc(&(x + (xd + a2 * (h / 2.0)) * h), &(xd + a3 * h));
            x += (xd * 6.0 + (a1 + a2 + a3) * h) * (h / 6.0);
            xd += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        }
        // RK4 at h = 1e-5 with rates ≤ 60 1/s: truncation ~(60h)⁴ per unit time ≈ 1e-14; the
        // ZOH result is exact, so both agree to round-off of 5e4 steps (~1e-12).
        assert!((imp.x - x).amax() < 1e-10, "{} vs {}", imp.x, x);
        assert!((imp.xd - xd).amax() < 1e-9, "{} vs {}", imp.xd, xd);
    }

    #[test]
    fn json_forms_of_the_target() {
        let t: ImpedanceTarget =
            serde_json::from_str(r#"{"md": 0.1, "cd": [10, 12], "gd": [[200, 0], [0, 250]]}"#)
                .expect("valid");
        assert_eq!(
            t,
            ImpedanceTarget::diagonal([0.1, 0.1], [10.0, 12.0], [200.0, 250.0])
        );
        let text = serde_json::to_string(&t).expect("serialize");
        assert_eq!(text, r#"{"md":0.1,"cd":[10.0,12.0],"gd":[200.0,250.0]}"#);
        let err = serde_json::from_str::<ImpedanceTarget>(r#"{"md": 0.1, "cd": 5, "gd": 200}"#)
            .expect_err("under-damped");
        assert!(err.to_string().contains("under-damped"), "{err}");
        let err = serde_json::from_str::<ImpedanceTarget>(r#"{"md": [0.1], "cd": 5, "gd": 200}"#)
            .expect_err("size");
        assert!(
            err.to_string()
                .contains("target.md: expected 2 values (one per task coordinate x, y), got 1"),
            "{err}"
        );
    }
}
