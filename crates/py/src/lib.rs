//! `househelper._native`: the pyo3 module behind the Python package `househelper`.
//!
//! Conversions and error mapping only: every rule lives in `househelper-core` and every
//! file format in `househelper-store`. The Python facade (`python/househelper`) re-exports
//! these classes with their stubs (`_native.pyi`).

mod convert;
mod errors;
mod house;
mod picture;
mod policy;
mod sim;
mod training;

use pyo3::prelude::*;

/// The native module. Its classes are documented in `python/househelper/_native.pyi`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<house::PyHouse>()?;
    m.add_class::<policy::PyPolicy>()?;
    m.add_class::<policy::Curves>()?;
    m.add_class::<sim::Simulator>()?;
    m.add_class::<sim::PyTransitions>()?;
    m.add_class::<training::TrainedRun>()?;
    m.add_class::<training::Training>()?;
    m.add_function(wrap_pyfunction!(training::train, m)?)?;
    m.add_function(wrap_pyfunction!(picture::render, m)?)?;
    Ok(())
}
