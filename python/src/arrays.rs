//! The arrays a Python law reads at each tick (`s.q`, `s.qd`, `s.f`, `s.tau_e`), refilled in
//! place while nothing outside holds them. This is the Python crate's only `unsafe`: the
//! in-place write, without rust-numpy's dynamic borrow tracking, which cost as much as
//! allocating a fresh array (about 900 instructions per array and tick, measured with
//! callgrind on scenarios/paper.json).
//!
//! After a tick, an object whose only reference is ours (reference count 1) was not kept by the
//! law: storing it, taking a view of it, wrapping it in `np.asarray` or exporting its buffer
//! each hold a reference. The `s` object ([`Sensed`], which holds the only reference to its
//! arrays) and each array are then refilled at the next tick; one still referenced is left to
//! the law, unchanged for good, and replaced by a fresh one (a fresh `s` gets fresh arrays).

use numpy::npyffi::{NPY_ARRAY_C_CONTIGUOUS, NPY_ARRAY_OWNDATA, NPY_ARRAY_WRITEABLE};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// What a Python law is given at a control tick (the Rust `Sensed`): `t`, `dt` in s and
/// `q`, `qd`, `f`, `tau_e` as NumPy arrays (rad, rad/s, N, N m). A law may keep `s` or any of
/// its arrays: what it keeps is never written again (see the module docs). Read-only from
/// Python.
#[pyclass(module = "cosim")]
#[derive(Debug)]
pub struct Sensed {
    /// Time at the tick, s.
    #[pyo3(get)]
    t: f64,
    /// Control period, s.
    #[pyo3(get)]
    dt: f64,
    /// Measured joint angles, rad.
    #[pyo3(get)]
    q: Py<PyArray1<f64>>,
    /// Measured joint velocities, rad/s.
    #[pyo3(get)]
    qd: Py<PyArray1<f64>>,
    /// The measured force the target impedance responds to, N.
    #[pyo3(get)]
    f: Py<PyArray1<f64>>,
    /// The measured external joint torque, N m.
    #[pyo3(get)]
    tau_e: Py<PyArray1<f64>>,
}

#[pymethods]
impl Sensed {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Sensed(t={}, dt={}, q={}, qd={}, f={}, tau_e={})",
            self.t,
            self.dt,
            self.q.bind(py),
            self.qd.bind(py),
            self.f.bind(py),
            self.tau_e.bind(py)
        )
    }
}

/// The last `s` handed to the law, reused while nothing outside holds it.
#[derive(Debug, Default)]
pub struct SensedCache {
    last: Option<Py<Sensed>>,
}

impl SensedCache {
    /// This tick's `s`: the last one refilled when the law kept no reference to it (each of its
    /// arrays refilled when the law kept none to that array, else replaced by a fresh one), or
    /// a fresh one.
    ///
    /// # Errors
    /// Python could not allocate the object.
    pub fn next(
        &mut self,
        py: Python<'_>,
        t: f64,
        dt: f64,
        values: [&[f64]; 4],
    ) -> PyResult<Py<Sensed>> {
        if let Some(obj) = self.last.as_ref()
            && obj.get_refcnt(py) == 1
            && let Ok(mut s) = obj.bind(py).try_borrow_mut()
        {
            s.t = t;
            s.dt = dt;
            let Sensed {
                q, qd, f, tau_e, ..
            } = &mut *s;
            for (a, v) in [q, qd, f, tau_e].into_iter().zip(values) {
                if !(a.get_refcnt(py) == 1 && overwrite(a.bind(py), v)) {
                    *a = PyArray1::from_slice(py, v).unbind();
                }
            }
            return Ok(obj.clone_ref(py));
        }
        let [q, qd, f, tau_e] = values.map(|v| PyArray1::from_slice(py, v).unbind());
        let obj = Py::new(
            py,
            Sensed {
                t,
                dt,
                q,
                qd,
                f,
                tau_e,
            },
        )?;
        self.last = Some(obj.clone_ref(py));
        Ok(obj)
    }
}

/// Writes `v` into `a` if `a` is a writeable, C-contiguous 1-D array of `v.len()` f64 that owns
/// its data; returns whether it did.
#[allow(unsafe_code)]
fn overwrite(a: &Bound<'_, PyArray1<f64>>, v: &[f64]) -> bool {
    // Re-checks what the typed handle promised when the array was made: 1-D, f64.
    let Ok(a) = a.as_any().cast::<PyArray1<f64>>() else {
        return false;
    };
    if a.ndim() != 1 || a.len() != v.len() {
        return false;
    }
    let need = NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_OWNDATA | NPY_ARRAY_WRITEABLE;
    // SAFETY: `as_array_ptr` is the live PyArrayObject of `a` (we hold a reference and the GIL,
    // `a.py()` proves it), so reading its flags is a read of initialised memory. The write
    // through `as_slice_mut` aliases nothing: the caller checked that the slot's reference is
    // the only one (no Python object, view or buffer export can observe or alias the data, and
    // none can appear while we hold the GIL), this crate holds no rust-numpy borrow of it across
    // ticks, and the flags say the array owns a contiguous, writeable buffer of `v.len()` f64
    // (checked above), so the slice covers exactly that buffer.
    unsafe {
        if (*a.as_array_ptr()).flags & need != need {
            return false;
        }
        match a.as_slice_mut() {
            Ok(dst) => {
                dst.copy_from_slice(v);
                true
            }
            Err(_) => false,
        }
    }
}
