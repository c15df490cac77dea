//! [`SpatialChain`]: kinematics and rigid-body dynamics of a spatial serial chain of hinges,
//!
//! `M(q) q̈ + C(q, q̇) q̇ + g(q) + b∘q̇ = τ`,
//!
//! evaluated on fixed-size stack types (nothing allocates).
//!
//! # Notation (all vectors in the world frame)
//! Link i has rotation Rᵢ, origin pᵢ, hinge anchor aᵢ and unit axis zᵢ, centre of mass cᵢ,
//! mass mᵢ and inertia about the COM Iᵢ = Rᵢ Īᵢ Rᵢᵀ (Īᵢ in link axes). Its angular velocity is
//! ωᵢ = Σ_{j≤i} zⱼ q̇ⱼ, and żⱼ = ωⱼ × zⱼ = ωⱼ₋₁ × zⱼ. The Jacobian of a point x on link k has the
//! columns j ≤ k `[zⱼ × (x − aⱼ); zⱼ]` (linear rows first, world-aligned axes at x) and zero
//! columns j > k; its time derivative has the columns `[żⱼ × (x − aⱼ) + zⱼ × (ẋ − ȧⱼ); żⱼ]`.
//!
//! # M, C and g
//! `M = Σᵢ mᵢ Jvᵢᵀ Jvᵢ + Jωᵢᵀ Iᵢ Jωᵢ + diag(armature)` (Jvᵢ of cᵢ, Jωᵢ of link i), and the
//! Christoffel-consistent Coriolis matrix (issue 22; it equals pinocchio's
//! `computeCoriolisMatrix` to 3e-15 on the shipped arms, scripts/pinocchio-coriolis.py)
//!
//! `C = Σᵢ mᵢ Jvᵢᵀ J̇vᵢ + Jωᵢᵀ (Iᵢ J̇ωᵢ + Bᵢ Jωᵢ)`, `Bᵢ = ½([ωᵢ]× Iᵢ − Iᵢ [ωᵢ]× − [Iᵢ ωᵢ]×)`.
//!
//! Why this B: `d/dt Iᵢ = [ωᵢ]× Iᵢ − Iᵢ [ωᵢ]×`, so the rotational part of `Ṁ` is
//! `Jωᵀ İ Jω + J̇ωᵀ I Jω + Jωᵀ I J̇ω`, and with the B above `Ṁ − 2C` restricted to one link is
//! `J̇ωᵀ I Jω − Jωᵀ I J̇ω + Jωᵀ [Iω]× Jω`: a difference of a matrix and its transpose plus a skew
//! matrix, hence skew (`[Iω]×` is skew). `C q̇` is unchanged by the choice of B because
//! `Jω q̇ = ω` and `½(ω × Iω − I(ω × ω) − (Iω) × ω) = ω × Iω`, the gyroscopic torque; the
//! tempting `B = [ω]× I` gives that same `C q̇` but not a skew `Ṁ − 2C`. The linear part is the
//! planar chain's argument (see `crate::model::chain`) point by point.
//!
//! The sums over links are organised by the largest joint index m = max(k, j) each entry
//! needs: the rotational parts use the composite (outward-summed) `Σ_{i≥m} Iᵢ` and `Σ_{i≥m} Bᵢ`
//! because `Jωᵢ`'s columns do not depend on i; the linear parts are summed link by link over
//! the columns j ≤ i only. `g = −Σᵢ mᵢ Jvᵢᵀ g_vec` uses the outward sums of mᵢ and mᵢ cᵢ.
//!
//! # J̇ q̇ is the classical acceleration
//! The J̇ q̇ a task-space law needs is the point's classical acceleration at q̈ = 0,
//! `ẍ = a_{a_k} + α_k × r + ω_k × (ω_k × r)` with r = x − a_k and the anchor accelerations and
//! angular accelerations propagated outward (α_i = α_{i−1} + żᵢ q̇ᵢ). The spatial (Featherstone)
//! acceleration differs from it by ω × v.

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3, Vector6};

use super::params::{SpatialParamError, SpatialParams, inertia_matrix};
use crate::model::spd::SpdFactor;

/// Joint-space vector (q, q̇, τ, …).
pub type VecN<const N: usize> = SVector<f64, N>;
/// Joint-space square matrix (M, C).
pub type MatN<const N: usize> = SMatrix<f64, N, N>;
/// A 6 × N Jacobian: linear rows (m/rad) then angular rows (rad/rad), world-aligned.
pub type Mat6N<const N: usize> = SMatrix<f64, 6, N>;

type Vec3 = Vector3<f64>;
type Mat3 = Matrix3<f64>;

/// `[v]×`: the matrix of `v × ·`.
#[inline]
fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation by `angle` about the unit axis `k` (Rodrigues).
#[inline]
fn axis_angle(k: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::identity() * c + skew(k) * s + (k * k.transpose()) * (1.0 - c)
}

fn rotation_of(q: [f64; 4]) -> Mat3 {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
        .to_rotation_matrix()
        .into_inner()
}

/// A frame in the world: `world = position + rotation · local`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Origin, m.
    pub position: Vector3<f64>,
    /// Rotation from the frame to the world (columns: the frame's axes in world coordinates).
    pub rotation: Matrix3<f64>,
}

/// Everything a controller asks of the model at one state, computed in one pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialDynamics<const N: usize> {
    /// Pose of the tip site.
    pub tip: Pose,
    /// 6 × N Jacobian of the tip site (linear rows, then angular), world-aligned.
    pub jacobian: Mat6N<N>,
    /// Classical J̇ q̇ of the tip site: `[linear acceleration; angular acceleration]` at q̈ = 0.
    pub jacobian_dot_qd: Vector6<f64>,
    /// M(q), armature included; symmetric positive definite.
    pub mass_matrix: MatN<N>,
    /// Christoffel-consistent C(q, q̇) (see the module docs).
    pub coriolis: MatN<N>,
    /// g(q): the joint torque that holds the arm still against gravity.
    pub gravity: VecN<N>,
    /// Viscous damping coefficients b (the passive torque is −b∘q̇).
    pub damping: VecN<N>,
}

/// World placement of every link at one configuration.
#[derive(Clone, Copy)]
struct Frames<const N: usize> {
    rot: [Mat3; N],
    origin: [Vec3; N],
    anchor: [Vec3; N],
    axis: [Vec3; N],
    com: [Vec3; N],
}

/// Velocities at one state: ωᵢ, the anchors' velocities ȧᵢ and żᵢ.
#[derive(Clone, Copy)]
struct Motion<const N: usize> {
    omega: [Vec3; N],
    anchor_vel: [Vec3; N],
    axis_dot: [Vec3; N],
}

impl<const N: usize> Motion<N> {
    /// Velocity of the world point `x` moving with link `k`.
    #[inline]
    fn point_vel(&self, f: &Frames<N>, k: usize, x: &Vec3) -> Vec3 {
        self.anchor_vel[k] + self.omega[k].cross(&(x - f.anchor[k]))
    }
}

/// The analytic spatial chain with `N` hinges; parameters in fixed-size arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialChain<const N: usize> {
    rot0: [Mat3; N],
    pos0: [Vec3; N],
    joint_pos: [Vec3; N],
    axis: [Vec3; N],
    reference: [f64; N],
    mass: [f64; N],
    com: [Vec3; N],
    inertia: [Mat3; N],
    armature: VecN<N>,
    damping: VecN<N>,
    gravity: Vec3,
    tip_pos: Vec3,
    tip_rot: Mat3,
    params: SpatialParams,
}

impl<const N: usize> SpatialChain<N> {
    /// Builds the chain after validating `params`; `params.links.len()` must equal `N`.
    /// Quaternions and axes are normalised here.
    pub fn new(params: &SpatialParams) -> Result<Self, SpatialParamError> {
        params.validate()?;
        if params.links.len() != N {
            return Err(SpatialParamError::LinkCount {
                links: params.links.len(),
                n: N,
            });
        }
        let l = &params.links;
        Ok(Self {
            rot0: std::array::from_fn(|i| rotation_of(l[i].quat)),
            pos0: std::array::from_fn(|i| Vec3::from(l[i].pos)),
            joint_pos: std::array::from_fn(|i| Vec3::from(l[i].joint_pos)),
            axis: std::array::from_fn(|i| Vec3::from(l[i].axis).normalize()),
            reference: std::array::from_fn(|i| l[i].reference),
            mass: std::array::from_fn(|i| l[i].mass),
            com: std::array::from_fn(|i| Vec3::from(l[i].com)),
            inertia: std::array::from_fn(|i| inertia_matrix(&l[i].inertia)),
            armature: VecN::from_fn(|i, _| l[i].armature),
            damping: VecN::from_fn(|i, _| l[i].damping),
            gravity: Vec3::from(params.gravity),
            tip_pos: Vec3::from(params.tip.pos),
            tip_rot: rotation_of(params.tip.quat),
            params: params.clone(),
        })
    }

    /// The parameters the chain was built from.
    pub fn params(&self) -> &SpatialParams {
        &self.params
    }

    /// Gravitational acceleration in the world frame, m/s².
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The viscous damping coefficients b.
    pub fn damping(&self) -> VecN<N> {
        self.damping
    }

    fn frames(&self, q: &VecN<N>) -> Frames<N> {
        let mut f = Frames {
            rot: [Mat3::identity(); N],
            origin: [Vec3::zeros(); N],
            anchor: [Vec3::zeros(); N],
            axis: [Vec3::zeros(); N],
            com: [Vec3::zeros(); N],
        };
        let (mut r_prev, mut p_prev) = (Mat3::identity(), Vec3::zeros());
        for i in 0..N {
            // The body frame before its hinge turns (MuJoCo: parent pose ∘ body_pos/quat),
            // then the rotation by q − reference about the axis through the anchor.
            let rb = r_prev * self.rot0[i];
            let pb = p_prev + r_prev * self.pos0[i];
            let a = pb + rb * self.joint_pos[i];
            let r = rb * axis_angle(&self.axis[i], q[i] - self.reference[i]);
            let p = a - r * self.joint_pos[i];
            f.axis[i] = rb * self.axis[i];
            f.anchor[i] = a;
            f.rot[i] = r;
            f.origin[i] = p;
            f.com[i] = p + r * self.com[i];
            (r_prev, p_prev) = (r, p);
        }
        f
    }

    fn motion(f: &Frames<N>, qd: &VecN<N>) -> Motion<N> {
        let mut m = Motion {
            omega: [Vec3::zeros(); N],
            anchor_vel: [Vec3::zeros(); N],
            axis_dot: [Vec3::zeros(); N],
        };
        let mut w_prev = Vec3::zeros();
        for i in 0..N {
            if i > 0 {
                m.anchor_vel[i] =
                    m.anchor_vel[i - 1] + w_prev.cross(&(f.anchor[i] - f.anchor[i - 1]));
            }
            m.axis_dot[i] = w_prev.cross(&f.axis[i]);
            w_prev += f.axis[i] * qd[i];
            m.omega[i] = w_prev;
        }
        m
    }

    fn tip_world(&self, f: &Frames<N>) -> Pose {
        let k = N - 1;
        Pose {
            position: f.origin[k] + f.rot[k] * self.tip_pos,
            rotation: f.rot[k] * self.tip_rot,
        }
    }

    fn jacobian_at(f: &Frames<N>, link: usize, x: &Vec3) -> Mat6N<N> {
        let mut j = Mat6N::<N>::zeros();
        for c in 0..=link.min(N - 1) {
            let lin = f.axis[c].cross(&(x - f.anchor[c]));
            j.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
            j.fixed_view_mut::<3, 1>(3, c).copy_from(&f.axis[c]);
        }
        j
    }

    /// Classical acceleration at q̈ = 0 of the world point `x` moving with `link`:
    /// `[linear; angular]`.
    fn jdot_qd_at(
        f: &Frames<N>,
        m: &Motion<N>,
        link: usize,
        x: &Vec3,
        qd: &VecN<N>,
    ) -> Vector6<f64> {
        let (mut acc, mut alpha) = (Vec3::zeros(), Vec3::zeros());
        for i in 0..=link {
            if i > 0 {
                let d = f.anchor[i] - f.anchor[i - 1];
                let w = m.omega[i - 1];
                acc += alpha.cross(&d) + w.cross(&w.cross(&d));
            }
            alpha += m.axis_dot[i] * qd[i];
        }
        let r = x - f.anchor[link];
        let w = m.omega[link];
        let lin = acc + alpha.cross(&r) + w.cross(&w.cross(&r));
        Vector6::new(lin.x, lin.y, lin.z, alpha.x, alpha.y, alpha.z)
    }

    /// J̇ of the world point `x` moving with `link` (columns j ≤ link
    /// `[żⱼ × (x − aⱼ) + zⱼ × (ẋ − ȧⱼ); żⱼ]`, see the module docs); `J̇ q̇` is the classical
    /// acceleration of [`Self::jdot_qd_at`].
    fn jacobian_dot_at(f: &Frames<N>, m: &Motion<N>, link: usize, x: &Vec3) -> Mat6N<N> {
        let mut jd = Mat6N::<N>::zeros();
        let xdot = m.point_vel(f, link, x);
        for c in 0..=link.min(N - 1) {
            let lin = m.axis_dot[c].cross(&(x - f.anchor[c]))
                + f.axis[c].cross(&(xdot - m.anchor_vel[c]));
            jd.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
            jd.fixed_view_mut::<3, 1>(3, c).copy_from(&m.axis_dot[c]);
        }
        jd
    }

    /// M and (if `WITH_C`) C; see the module docs for how the sums are organised.
    fn mass_coriolis<const WITH_C: bool>(
        &self,
        f: &Frames<N>,
        mo: &Motion<N>,
    ) -> (MatN<N>, MatN<N>) {
        let mut mm = MatN::<N>::zeros();
        let mut cc = MatN::<N>::zeros();
        let (mut ic, mut bc) = (Mat3::zeros(), Mat3::zeros());
        let mut jv = [Vec3::zeros(); N];
        let mut jvd = [Vec3::zeros(); N];
        for i in (0..N).rev() {
            let iw = f.rot[i] * self.inertia[i] * f.rot[i].transpose();
            ic += iw;
            let zi = f.axis[i];
            let ic_zi = ic * zi;
            // Rotational part, the entries whose larger index is i.
            for j in 0..=i {
                let v = ic_zi.dot(&f.axis[j]);
                mm[(i, j)] += v;
                if j < i {
                    mm[(j, i)] += v;
                }
            }
            if WITH_C {
                let w = mo.omega[i];
                let iw_w = iw * w;
                bc += (skew(&w) * iw - iw * skew(&w) - skew(&iw_w)) * 0.5;
                // Row i: z_iᵀ (Ic ż_j + Bc z_j) for j ≤ i; column i: z_kᵀ (Ic ż_i + Bc z_i).
                let bct_zi = bc.transpose() * zi;
                for j in 0..=i {
                    cc[(i, j)] += ic_zi.dot(&mo.axis_dot[j]) + bct_zi.dot(&f.axis[j]);
                }
                let wi = ic * mo.axis_dot[i] + bc * zi;
                for k in 0..i {
                    cc[(k, i)] += f.axis[k].dot(&wi);
                }
            }
            // Linear part of link i: columns j ≤ i of its COM Jacobian (and its derivative).
            let m = self.mass[i];
            if m == 0.0 {
                continue;
            }
            let c = f.com[i];
            let cdot = if WITH_C {
                mo.point_vel(f, i, &c)
            } else {
                Vec3::zeros()
            };
            for j in 0..=i {
                let r = c - f.anchor[j];
                jv[j] = f.axis[j].cross(&r);
                if WITH_C {
                    jvd[j] = mo.axis_dot[j].cross(&r) + f.axis[j].cross(&(cdot - mo.anchor_vel[j]));
                }
            }
            for k in 0..=i {
                let mk = jv[k] * m;
                for j in 0..=k {
                    let v = mk.dot(&jv[j]);
                    mm[(k, j)] += v;
                    if j < k {
                        mm[(j, k)] += v;
                    }
                }
                if WITH_C {
                    for j in 0..=i {
                        cc[(k, j)] += mk.dot(&jvd[j]);
                    }
                }
            }
        }
        for i in 0..N {
            mm[(i, i)] += self.armature[i];
        }
        (mm, cc)
    }

    fn gravity_from(&self, f: &Frames<N>) -> VecN<N> {
        let mut g = VecN::<N>::zeros();
        let (mut m_out, mut mc_out) = (0.0, Vec3::zeros());
        for i in (0..N).rev() {
            m_out += self.mass[i];
            mc_out += f.com[i] * self.mass[i];
            g[i] = -f.axis[i]
                .cross(&(mc_out - f.anchor[i] * m_out))
                .dot(&self.gravity);
        }
        g
    }

    /// Everything at one state in one pass: tip pose, J, J̇ q̇, M, C, g and b.
    pub fn dynamics(&self, q: &VecN<N>, qd: &VecN<N>) -> SpatialDynamics<N> {
        let f = self.frames(q);
        let mo = Self::motion(&f, qd);
        let (mass_matrix, coriolis) = self.mass_coriolis::<true>(&f, &mo);
        let tip = self.tip_world(&f);
        SpatialDynamics {
            tip,
            jacobian: Self::jacobian_at(&f, N - 1, &tip.position),
            jacobian_dot_qd: Self::jdot_qd_at(&f, &mo, N - 1, &tip.position, qd),
            mass_matrix,
            coriolis,
            gravity: self.gravity_from(&f),
            damping: self.damping,
        }
    }

    /// [`Self::dynamics`] and the tip Jacobian's time derivative J̇ (6 × N, world-aligned,
    /// along q̇) from the same pass: what the task-space terms Cx and Cv of the paper's (21)
    /// and (26) need beyond J̇ q̇.
    pub fn dynamics_with_jacobian_dot(
        &self,
        q: &VecN<N>,
        qd: &VecN<N>,
    ) -> (SpatialDynamics<N>, Mat6N<N>) {
        let f = self.frames(q);
        let mo = Self::motion(&f, qd);
        let (mass_matrix, coriolis) = self.mass_coriolis::<true>(&f, &mo);
        let tip = self.tip_world(&f);
        let d = SpatialDynamics {
            tip,
            jacobian: Self::jacobian_at(&f, N - 1, &tip.position),
            jacobian_dot_qd: Self::jdot_qd_at(&f, &mo, N - 1, &tip.position, qd),
            mass_matrix,
            coriolis,
            gravity: self.gravity_from(&f),
            damping: self.damping,
        };
        (d, Self::jacobian_dot_at(&f, &mo, N - 1, &tip.position))
    }

    /// J̇ of the tip site (6 × N, world-aligned, along q̇).
    pub fn tip_jacobian_dot(&self, q: &VecN<N>, qd: &VecN<N>) -> Mat6N<N> {
        let f = self.frames(q);
        let mo = Self::motion(&f, qd);
        Self::jacobian_dot_at(&f, &mo, N - 1, &self.tip_world(&f).position)
    }

    /// Pose of the tip site.
    pub fn tip_pose(&self, q: &VecN<N>) -> Pose {
        self.tip_world(&self.frames(q))
    }

    /// 6 × N Jacobian of the tip site (linear rows first, world-aligned).
    pub fn tip_jacobian(&self, q: &VecN<N>) -> Mat6N<N> {
        let f = self.frames(q);
        Self::jacobian_at(&f, N - 1, &self.tip_world(&f).position)
    }

    /// Classical J̇ q̇ of the tip site, `[linear (m/s²); angular (rad/s²)]`.
    pub fn tip_jacobian_dot_qd(&self, q: &VecN<N>, qd: &VecN<N>) -> Vector6<f64> {
        let f = self.frames(q);
        let mo = Self::motion(&f, qd);
        Self::jdot_qd_at(&f, &mo, N - 1, &self.tip_world(&f).position, qd)
    }

    /// Pose of link `link`'s frame (0-based); `None` past the last link.
    pub fn link_pose(&self, link: usize, q: &VecN<N>) -> Option<Pose> {
        (link < N).then(|| {
            let f = self.frames(q);
            Pose {
                position: f.origin[link],
                rotation: f.rot[link],
            }
        })
    }

    /// World position of the point `local` (link frame, m) of `link`; `None` past the last link.
    pub fn point_position(
        &self,
        link: usize,
        local: &Vector3<f64>,
        q: &VecN<N>,
    ) -> Option<Vector3<f64>> {
        self.link_pose(link, q)
            .map(|p| p.position + p.rotation * local)
    }

    /// 6 × N Jacobian of the point `local` (link frame) of `link`; `None` past the last link.
    pub fn point_jacobian(
        &self,
        link: usize,
        local: &Vector3<f64>,
        q: &VecN<N>,
    ) -> Option<Mat6N<N>> {
        (link < N).then(|| {
            let f = self.frames(q);
            let x = f.origin[link] + f.rot[link] * local;
            Self::jacobian_at(&f, link, &x)
        })
    }

    /// Classical J̇ q̇ of the point `local` (link frame) of `link`; `None` past the last link.
    pub fn point_jacobian_dot_qd(
        &self,
        link: usize,
        local: &Vector3<f64>,
        q: &VecN<N>,
        qd: &VecN<N>,
    ) -> Option<Vector6<f64>> {
        (link < N).then(|| {
            let f = self.frames(q);
            let mo = Self::motion(&f, qd);
            let x = f.origin[link] + f.rot[link] * local;
            Self::jdot_qd_at(&f, &mo, link, &x, qd)
        })
    }

    /// M(q), armature included.
    pub fn mass_matrix(&self, q: &VecN<N>) -> MatN<N> {
        let f = self.frames(q);
        let still = Self::motion(&f, &VecN::zeros());
        self.mass_coriolis::<false>(&f, &still).0
    }

    /// The Christoffel-consistent Coriolis matrix C(q, q̇).
    pub fn coriolis_matrix(&self, q: &VecN<N>, qd: &VecN<N>) -> MatN<N> {
        let f = self.frames(q);
        let mo = Self::motion(&f, qd);
        self.mass_coriolis::<true>(&f, &mo).1
    }

    /// g(q).
    pub fn gravity_torque(&self, q: &VecN<N>) -> VecN<N> {
        self.gravity_from(&self.frames(q))
    }

    /// Passive joint torque of the damping, −b∘q̇ (N m).
    pub fn passive_torque(&self, qd: &VecN<N>) -> VecN<N> {
        -self.damping.component_mul(qd)
    }

    /// Kinetic energy ½ q̇ᵀ M q̇ (armature included).
    pub fn kinetic_energy(&self, q: &VecN<N>, qd: &VecN<N>) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd))
    }

    /// Potential energy −Σ mᵢ g_vec · cᵢ (zero with every COM at the world origin).
    pub fn potential_energy(&self, q: &VecN<N>) -> f64 {
        let f = self.frames(q);
        -(0..N)
            .map(|i| self.mass[i] * self.gravity.dot(&f.com[i]))
            .sum::<f64>()
    }

    /// Inverse dynamics by recursive Newton-Euler, independent of M and C:
    /// `τ = M q̈ + C q̇ + g` (armature included, damping not: add `b∘q̇` for the motor torque).
    pub fn inverse_dynamics(&self, q: &VecN<N>, qd: &VecN<N>, qdd: &VecN<N>) -> VecN<N> {
        let f = self.frames(q);
        let mo = Self::motion(&f, qd);
        // Outward: angular accelerations and the anchors' classical accelerations, with the
        // base accelerating at −g_vec so that gravity enters as an inertial force.
        let mut force = [Vec3::zeros(); N];
        let mut moment = [Vec3::zeros(); N];
        let (mut acc, mut alpha) = (-self.gravity, Vec3::zeros());
        for i in 0..N {
            if i > 0 {
                let d = f.anchor[i] - f.anchor[i - 1];
                let w = mo.omega[i - 1];
                acc += alpha.cross(&d) + w.cross(&w.cross(&d));
            }
            alpha += mo.axis_dot[i] * qd[i] + f.axis[i] * qdd[i];
            let w = mo.omega[i];
            let r = f.com[i] - f.anchor[i];
            let acc_c = acc + alpha.cross(&r) + w.cross(&w.cross(&r));
            let iw = f.rot[i] * self.inertia[i] * f.rot[i].transpose();
            force[i] = acc_c * self.mass[i];
            // Newton-Euler moment about the anchor.
            moment[i] = iw * alpha + w.cross(&(iw * w)) + r.cross(&force[i]);
        }
        // Inward: each link carries what is outboard of it.
        let mut tau = VecN::<N>::zeros();
        let (mut f_out, mut n_out) = (Vec3::zeros(), Vec3::zeros());
        for i in (0..N).rev() {
            if i + 1 < N {
                n_out += (f.anchor[i + 1] - f.anchor[i]).cross(&f_out);
            }
            f_out += force[i];
            n_out += moment[i];
            tau[i] = f.axis[i].dot(&n_out) + self.armature[i] * qdd[i];
        }
        tau
    }

    /// Forward dynamics q̈ = M⁻¹(τ − C q̇ − g − b∘q̇); `None` if M is not positive definite
    /// (Cholesky fails, also for non-finite entries).
    pub fn forward_dynamics(&self, q: &VecN<N>, qd: &VecN<N>, tau: &VecN<N>) -> Option<VecN<N>> {
        let d = self.dynamics(q, qd);
        let rhs = tau - d.coriolis * qd - d.gravity - d.damping.component_mul(qd);
        SpdFactor::new(&d.mass_matrix).map(|chol| chol.solve(&rhs))
    }
}
