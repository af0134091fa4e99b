//! Read-only numpy views over the simulation's field buffers, and the rule
//! that keeps them valid.
//!
//! A view's base is a `FieldBuffer` that holds the simulation object and a
//! slot shared by every view of that field fetched since the last change.
//! Before anything changes the simulation (a step), each field that a live
//! view still reads is moved into its slot and the simulation goes on with
//! a copy ([`Exports::release`]): a view keeps showing the values of the
//! state it was fetched at, its memory is never freed, moved or written
//! under it, and a field that no live view reads is never copied.

use crate::fields::{Buffer, Field, Kept};
use numpy::ndarray::{ArrayView1, ArrayView2};
use numpy::{Element, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sph_solve::Simulation;
use std::sync::{Arc, OnceLock, Weak};

/// Where a field's storage goes when the simulation changes while views
/// of it are alive.
#[derive(Default)]
pub struct Slot(OnceLock<Kept>);

/// The slots of the views handed out since the last change, per field.
#[derive(Default)]
pub struct Exports {
    slots: [Weak<Slot>; Field::ALL.len()],
}

impl Exports {
    /// The slot of `field` for a view fetched at the present state.
    pub fn slot(&mut self, field: Field) -> Arc<Slot> {
        let weak = &mut self.slots[field.index()];
        match weak.upgrade() {
            Some(slot) => slot,
            None => {
                let slot = Arc::new(Slot::default());
                *weak = Arc::downgrade(&slot);
                slot
            }
        }
    }

    /// Give every field that a live view reads to its views, leaving a copy
    /// in `sim`. Call before each change of `sim`.
    pub fn release(&mut self, sim: &mut Simulation) {
        for field in Field::ALL {
            let weak = std::mem::take(&mut self.slots[field.index()]);
            if let Some(slot) = weak.upgrade() {
                if let Some(kept) = field.keep(sim) {
                    // A slot is filled once: it is dropped from `slots` here.
                    let _ = slot.0.set(kept);
                }
            }
        }
    }
}

/// The base object of a view: keeps the simulation and the view's slot alive.
#[pyclass(frozen, module = "porous_sph")]
pub struct FieldBuffer {
    _simulation: Py<PyAny>,
    _slot: Arc<Slot>,
    field: &'static str,
}

#[pymethods]
impl FieldBuffer {
    fn __repr__(&self) -> String {
        format!("<porous_sph.FieldBuffer of {}>", self.field)
    }
}

/// A read-only numpy view of `buffer`, based on a `FieldBuffer` holding
/// `simulation` and `slot`.
///
/// # Safety
/// `buffer` must be storage of the simulation object `simulation` that is
/// neither written, moved nor freed until `slot` is filled with it (the
/// simulation calls [`Exports::release`] before every change).
pub unsafe fn view<'py>(
    simulation: &Bound<'py, PyAny>,
    slot: Arc<Slot>,
    field: &'static str,
    buffer: Buffer<'_>,
) -> PyResult<Bound<'py, PyAny>> {
    let py = simulation.py();
    let base = Bound::new(
        py,
        FieldBuffer {
            _simulation: simulation.clone().unbind(),
            _slot: slot,
            field,
        },
    )?
    .into_any();
    let array = match buffer {
        Buffer::Vectors(v) => {
            let view = ArrayView2::from_shape_ptr((v.len(), 3), v.as_ptr().cast::<f64>());
            PyArray2::borrow_from_array(&view, base).into_any()
        }
        Buffer::Scalars(v) => column(v, base),
        Buffer::Ids(v) => column(v, base),
    };
    let kwargs = PyDict::new(py);
    kwargs.set_item("write", false)?;
    array.call_method("setflags", (), Some(&kwargs))?;
    Ok(array)
}

unsafe fn column<'py, T: Element>(values: &[T], base: Bound<'py, PyAny>) -> Bound<'py, PyAny> {
    let view = ArrayView1::from_shape_ptr(values.len(), values.as_ptr());
    PyArray1::borrow_from_array(&view, base).into_any()
}
