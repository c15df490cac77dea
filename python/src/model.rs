//! The controller's own analytic model for laws written in Python (`cosim.controller_model`,
//! the `model` a registered factory receives) and the ideal impedance x_imp they track
//! (`cosim.IdealImpedance`): the same Rust code the shipped laws call, so a NumPy law is written
//! from the same model as a Rust one. Vectors come in as NumPy arrays or sequences and go out as
//! NumPy arrays (matrices row-major, as NumPy prints them).

use cosim::control::{ImpedanceTarget, SingularityPolicy, TaskSpace};
use cosim::model::{MatN, PlanarChain, VecN};
use nalgebra::{Dim, Matrix, RawStorage, Vector2};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::Kind;
use crate::{Failure, json_to_py, py_to_json};

/// A planar chain of any size the harness runs (2 to 6 joints).
#[derive(Debug, Clone)]
pub enum AnyChain {
    /// 2 joints.
    C2(PlanarChain<2>),
    /// 3 joints.
    C3(PlanarChain<3>),
    /// 4 joints.
    C4(PlanarChain<4>),
    /// 5 joints.
    C5(PlanarChain<5>),
    /// 6 joints.
    C6(PlanarChain<6>),
}

/// Runs `$body` with `$c` bound to the chain and `N` to its size.
macro_rules! with_chain {
    ($chain:expr, $c:ident, $N:ident => $body:expr) => {
        match $chain {
            AnyChain::C2($c) => {
                const $N: usize = 2;
                $body
            }
            AnyChain::C3($c) => {
                const $N: usize = 3;
                $body
            }
            AnyChain::C4($c) => {
                const $N: usize = 4;
                $body
            }
            AnyChain::C5($c) => {
                const $N: usize = 5;
                $body
            }
            AnyChain::C6($c) => {
                const $N: usize = 6;
                $body
            }
        }
    };
}

/// A chain of size N, erased.
pub trait IntoAny {
    /// The erased chain.
    fn into_any(self) -> AnyChain;
}

macro_rules! into_any {
    ($($n:literal => $v:ident),*) => {$(
        impl IntoAny for PlanarChain<$n> {
            fn into_any(self) -> AnyChain {
                AnyChain::$v(self)
            }
        }
    )*};
}
into_any!(2 => C2, 3 => C3, 4 => C4, 5 => C5, 6 => C6);

/// A float vector argument of length `n`: a float64 NumPy array (read in place) or any
/// sequence of numbers.
pub fn vector(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = match obj.cast::<PyArray1<f64>>() {
        Ok(a) => {
            let r: PyReadonlyArray1<'_, f64> = a.readonly();
            match r.as_slice() {
                Ok(s) => s.to_vec(),
                Err(_) => r.as_array().to_vec(),
            }
        }
        Err(_) => obj.extract().map_err(|_| {
            PyValueError::new_err(format!("{name}: expected {n} numbers, got {obj}"))
        })?,
    };
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "{name}: expected {n} values (one per joint of the {n}-joint arm), got {}",
            v.len()
        )));
    }
    Ok(v)
}

fn vec_n<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<VecN<N>> {
    Ok(VecN::<N>::from_column_slice(&vector(obj, name, N)?))
}

/// A vector as a 1-D NumPy array.
pub fn array1<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    v: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_iter(py, v.iter().copied())
}

/// A matrix as a row-major 2-D NumPy array.
pub fn array2<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect();
    // Equal row lengths by construction.
    PyArray2::from_vec2(py, &rows).unwrap_or_else(|_| PyArray2::zeros(py, [0, 0], false))
}

/// The controller's analytic model of the arm (never the plant's): kinematics, the
/// Lagrangian dynamics M q̈ + C q̇ + g + b∘q̇ = τ − τe (7) and the task-space quantities of
/// (20), from the same code the shipped laws use.
#[pyclass(module = "cosim", frozen)]
#[derive(Debug)]
pub struct ControllerModel {
    chain: AnyChain,
}

impl ControllerModel {
    /// Wraps a chain.
    pub fn new(chain: AnyChain) -> Self {
        ControllerModel { chain }
    }
}

fn policy(singularity: Option<&Bound<'_, PyAny>>) -> PyResult<SingularityPolicy> {
    match singularity {
        None => Ok(SingularityPolicy::default()),
        Some(s) => serde_json::from_value(py_to_json(s)?)
            .map_err(|e| PyValueError::new_err(format!("singularity: {e}"))),
    }
}

fn control(e: cosim::control::ControlError) -> PyErr {
    Failure::of(Kind::Controller, &e).into()
}

#[pymethods]
impl ControllerModel {
    /// Number of joints N.
    #[getter]
    fn n(&self) -> usize {
        with_chain!(&self.chain, _c, N => N)
    }

    /// The model's parameters (the `controller_model` JSON: links, gravity, base), as a dict.
    fn params(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let p = with_chain!(&self.chain, c, _N => c.params().clone());
        let text = serde_json::to_string(&p)
            .map_err(|e| PyValueError::new_err(format!("parameters: {e}")))?;
        json_to_py(py, &text)
    }

    /// Tip position x(q), m (2,).
    fn tip<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_chain!(&self.chain, c, N => Ok(array1(py, &c.tip_position(&vec_n::<N>(q, "q")?))))
    }

    /// Tip Jacobian J(q) = ∂x/∂q (2, N).
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        with_chain!(&self.chain, c, N => Ok(array2(py, &c.jacobian(&vec_n::<N>(q, "q")?))))
    }

    /// Tip velocity ẋ = J q̇, m/s (2,).
    fn tip_velocity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_chain!(&self.chain, c, N => {
            let k = c.kinematics(&vec_n::<N>(q, "q")?, &vec_n::<N>(qd, "qd")?);
            Ok(array1(py, &k.xd))
        })
    }

    /// J̇ q̇, m/s² (2,).
    fn jdot_qd<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_chain!(&self.chain, c, N => {
            let qd = vec_n::<N>(qd, "qd")?;
            let k = c.kinematics(&vec_n::<N>(q, "q")?, &qd);
            Ok(array1(py, &(k.jacobian_dot * qd)))
        })
    }

    /// Mass matrix M(q), kg m² (N, N).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        with_chain!(&self.chain, c, N => Ok(array2(py, &c.mass_matrix(&vec_n::<N>(q, "q")?))))
    }

    /// Christoffel-form Coriolis matrix C(q, q̇) (N, N).
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        with_chain!(&self.chain, c, N => Ok(array2(
            py,
            &c.coriolis_matrix(&vec_n::<N>(q, "q")?, &vec_n::<N>(qd, "qd")?)
        )))
    }

    /// Gravity torque g(q), N m (N,).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_chain!(&self.chain, c, N => Ok(array1(py, &c.gravity_torque(&vec_n::<N>(q, "q")?))))
    }

    /// Bias C(q, q̇) q̇ + g(q), N m (N,) (without the viscous damping b∘q̇, see `damping`).
    fn bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_chain!(&self.chain, c, N => {
            let qd = vec_n::<N>(qd, "qd")?;
            let d = c.dynamics(&vec_n::<N>(q, "q")?, &qd);
            Ok(array1(py, &(d.coriolis * qd + d.gravity)))
        })
    }

    /// The joints' viscous damping coefficients b, N m s/rad (N,): the passive torque is −b∘q̇.
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        with_chain!(&self.chain, c, N => {
            let d = c.dynamics(&VecN::<N>::zeros(), &VecN::<N>::zeros());
            array1(py, &d.damping)
        })
    }

    /// Everything at one state in one call (what a law needs per tick): a dict with `x`, `xd`,
    /// `jacobian`, `jacobian_dot`, `jdot_qd`, `mass_matrix`, `coriolis`, `gravity`, `bias`
    /// (C q̇ + g) and `damping`.
    fn dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        with_chain!(&self.chain, c, N => {
            let qd = vec_n::<N>(qd, "qd")?;
            let d = c.dynamics(&vec_n::<N>(q, "q")?, &qd);
            let out = PyDict::new(py);
            out.set_item("x", array1(py, &d.kin.x))?;
            out.set_item("xd", array1(py, &d.kin.xd))?;
            out.set_item("jacobian", array2(py, &d.kin.jacobian))?;
            out.set_item("jacobian_dot", array2(py, &d.kin.jacobian_dot))?;
            out.set_item("jdot_qd", array1(py, &(d.kin.jacobian_dot * qd)))?;
            out.set_item("mass_matrix", array2(py, &d.mass_matrix))?;
            out.set_item("coriolis", array2(py, &d.coriolis))?;
            out.set_item("gravity", array1(py, &d.gravity))?;
            out.set_item("bias", array1(py, &(d.coriolis * qd + d.gravity)))?;
            out.set_item("damping", array1(py, &d.damping))?;
            Ok(out)
        })
    }

    /// The task-space quantities of (20)-(21) at one state, as the shipped laws compute them:
    /// a dict with `lambda` (Mx = Λ = (J M⁻¹ Jᵀ)⁻¹, kg), `lambda_inv`, `condition`
    /// (cond(J M⁻¹ Jᵀ)), `j_sharp` (J# = M⁻¹ Jᵀ Λ, N × 2), `null_projector` (Nᵀ = I − Jᵀ J#ᵀ),
    /// `mu_x`, `g_x`, `c_x`. `singularity` is the laws' policy (`{"policy": "stop", ...}` or
    /// `{"policy": "damp", "lambda": 0.05}`; default stop); a state past it raises
    /// `cosim.ControllerError`.
    #[pyo3(signature = (q, qd, singularity=None))]
    fn task_space<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        singularity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let policy = policy(singularity)?;
        with_chain!(&self.chain, c, N => {
            let (q, qd) = (vec_n::<N>(q, "q")?, vec_n::<N>(qd, "qd")?);
            let d = c.dynamics(&q, &qd);
            let t = TaskSpace::new(&d, &q, &qd, &policy).map_err(control)?;
            let nt = MatN::<N>::identity() - d.kin.jacobian.transpose() * t.j_sharp.transpose();
            let out = PyDict::new(py);
            out.set_item("lambda", array2(py, &t.mx))?;
            out.set_item("lambda_inv", array2(py, &t.lambda_inv))?;
            out.set_item("condition", t.condition)?;
            out.set_item("j_sharp", array2(py, &t.j_sharp))?;
            out.set_item("null_projector", array2(py, &nt))?;
            out.set_item("mu_x", array1(py, &t.mu_x))?;
            out.set_item("g_x", array1(py, &t.g_x))?;
            out.set_item("c_x", array2(py, &t.c_x))?;
            Ok(out)
        })
    }

    /// Inverse dynamics τ = M q̈ + C q̇ + g + b∘q̇, N m (N,).
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        with_chain!(&self.chain, c, N => Ok(array1(py, &c.inverse_dynamics(
            &vec_n::<N>(q, "q")?,
            &vec_n::<N>(qd, "qd")?,
            &vec_n::<N>(qdd, "qdd")?,
        ))))
    }

    fn __repr__(&self) -> String {
        with_chain!(&self.chain, _c, N => format!("<cosim.ControllerModel: {N}-joint planar arm>"))
    }
}

/// The controller's model of a scenario (its `controller_model`: Table I, a parameter file or
/// read out of the plant), as `cosim run` builds it for the law.
#[pyfunction]
#[pyo3(signature = (scenario, *, model=None, controller_model=None))]
pub fn controller_model(
    py: Python<'_>,
    scenario: std::path::PathBuf,
    model: Option<std::path::PathBuf>,
    controller_model: Option<String>,
) -> PyResult<ControllerModel> {
    let chain = py.detach(|| -> Result<AnyChain, Failure> {
        let resolved = cosim::runner::resolve_all_with(
            &scenario,
            model.as_deref(),
            controller_model.as_deref(),
            false,
            None,
        )?;
        let (_, r) = resolved
            .into_iter()
            .next()
            .ok_or_else(|| Failure::new(Kind::Scenario, "the scenario resolved to no run"))?;
        cosim::with_chain_size!(r.n(), N => cosim::cosim::controller_chain::<N>(&r)
            .map(IntoAny::into_any)
            .map_err(|e| Failure::of(Kind::Model, &e)),
            _ => Err(Failure::new(Kind::Model, format!(
                "{}: the arm has {} joints; the harness runs planar arms with 2 to 6 joints",
                scenario.display(), r.n()))))
    })?;
    Ok(ControllerModel::new(chain))
}

/// The ideal impedance response x_imp of the target (12), Md ẍ + Cd ẋ + Gd (x − x0) = f,
/// stepped exactly over each period with the force held (the trajectory every law is measured
/// against, and the one computed-torque tracks). `target` is the scenario's
/// `controller.target` (`{"md": .., "cd": .., "gd": ..}`: numbers, diagonals or rows).
#[pyclass(module = "cosim")]
#[derive(Debug)]
pub struct IdealImpedance {
    ideal: cosim::control::IdealImpedance,
    factors: cosim::control::TargetFactorisation,
}

#[pymethods]
impl IdealImpedance {
    /// Starts at rest at x0 (or at `x`, `xd`).
    #[new]
    #[pyo3(signature = (target, x0, x=None, xd=None))]
    fn new(
        target: &Bound<'_, PyAny>,
        x0: &Bound<'_, PyAny>,
        x: Option<&Bound<'_, PyAny>>,
        xd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let target: ImpedanceTarget = serde_json::from_value(py_to_json(target)?)
            .map_err(|e| PyValueError::new_err(format!("target: {e}")))?;
        let factors = target.factorise().map_err(control)?;
        let pair = |o: &Bound<'_, PyAny>, name: &str| -> PyResult<Vector2<f64>> {
            Ok(Vector2::from_column_slice(&vector(o, name, 2)?))
        };
        let x0 = pair(x0, "x0")?;
        let x = x.map(|v| pair(v, "x")).transpose()?.unwrap_or(x0);
        let xd = xd
            .map(|v| pair(v, "xd"))
            .transpose()?
            .unwrap_or_else(Vector2::zeros);
        Ok(IdealImpedance {
            ideal: cosim::control::IdealImpedance::new(&factors, x0, x, xd),
            factors,
        })
    }

    /// x_imp, m.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.ideal.x)
    }

    /// ẋ_imp, m/s.
    #[getter]
    fn xd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.ideal.xd)
    }

    /// The rest position x0, m.
    #[getter]
    fn x0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.ideal.x0())
    }

    /// Kf = Md⁻¹ (14), 1/kg.
    #[getter]
    fn kf<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array2(py, &self.factors.kf())
    }

    /// Kd = Md⁻¹ Cd (14), 1/s.
    #[getter]
    fn kd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array2(py, &self.factors.kd())
    }

    /// Kp = Md⁻¹ Gd (14), 1/s².
    #[getter]
    fn kp<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array2(py, &self.factors.kp())
    }

    /// Sets the state (x_imp, ẋ_imp), e.g. to the measured tip at `start`.
    fn reset(&mut self, x: &Bound<'_, PyAny>, xd: &Bound<'_, PyAny>) -> PyResult<()> {
        self.ideal.x = Vector2::from_column_slice(&vector(x, "x", 2)?);
        self.ideal.xd = Vector2::from_column_slice(&vector(xd, "xd", 2)?);
        Ok(())
    }

    /// Advances by `dt` (s) with the force `f` (on the tip, N) held over the step.
    fn step(&mut self, f: &Bound<'_, PyAny>, dt: f64) -> PyResult<()> {
        let f = Vector2::from_column_slice(&vector(f, "f", 2)?);
        self.ideal.step(&f, dt).map_err(control)
    }
}
