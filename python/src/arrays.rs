//! The arrays a Python law reads at each tick (`s.q`, `s.qd`, `s.f`, `s.tau_e`), refilled in
//! place while nothing outside holds them. This is the Python crate's only `unsafe`: the
//! in-place write, without rust-numpy's dynamic borrow tracking, which cost as much as
//! allocating a fresh array (about 900 instructions per array and tick, measured with
//! callgrind on scenarios/paper.json).
//!
//! After a tick, an array whose only reference is its slot here (reference count 1) was not
//! kept by the law: storing it, taking a view of it, wrapping it in `np.asarray` or exporting
//! its buffer each hold a reference. It is overwritten at the next tick. One still referenced
//! is left to the law, unchanged for good, and replaced by a fresh array.

use numpy::npyffi::{NPY_ARRAY_C_CONTIGUOUS, NPY_ARRAY_OWNDATA, NPY_ARRAY_WRITEABLE};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// Four slots, one per array of `Sensed`.
#[derive(Debug, Default)]
pub struct Reuse {
    slots: [Option<Py<PyArray1<f64>>>; 4],
}

impl Reuse {
    /// Slot `i` holding `v`: its array rewritten when nothing else holds it and it is still
    /// what it was made as (a law may have reshaped it, changed its dtype or cleared its
    /// `writeable` flag; then, or when it is held elsewhere, a fresh array takes the slot).
    pub fn fill(&mut self, py: Python<'_>, i: usize, v: &[f64]) -> Py<PyArray1<f64>> {
        let slot = &mut self.slots[i];
        if let Some(a) = slot.as_ref()
            && a.get_refcnt(py) == 1
            && overwrite(a.bind(py), v)
        {
            return a.clone_ref(py);
        }
        let a = PyArray1::from_slice(py, v).unbind();
        *slot = Some(a.clone_ref(py));
        a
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
