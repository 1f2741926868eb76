//! `househelper._native`: the pyo3 module behind the Python package `househelper`.
//!
//! Conversions and error mapping only: every rule lives in `househelper-core` and every
//! file format in `househelper-store`. The Python facade (`python/househelper`) re-exports
//! these classes with their stubs (`_native.pyi`).

mod args;
mod convert;
mod errors;
mod experience;
mod house;
mod picture;
mod planner;
mod policy;
mod results;
mod sim;
mod slices;
mod training;

use househelper_core::{LearnerKind, Named as _};
use pyo3::prelude::*;

/// The native module. Its classes are documented in `python/househelper/_native.pyi`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<house::PyHouse>()?;
    m.add_class::<policy::PyPolicy>()?;
    m.add_class::<planner::PyPlanner>()?;
    m.add_class::<policy::Curves>()?;
    m.add_class::<sim::Simulator>()?;
    m.add_class::<sim::PyTransitions>()?;
    m.add_class::<training::TrainedRun>()?;
    m.add_class::<training::Training>()?;
    m.add_function(wrap_pyfunction!(training::train, m)?)?;
    m.add_function(wrap_pyfunction!(training::check_training, m)?)?;
    m.add_function(wrap_pyfunction!(training::check_parts, m)?)?;
    m.add_function(wrap_pyfunction!(training::merge, m)?)?;
    m.add_function(wrap_pyfunction!(training::training_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(slices::slices_of, m)?)?;
    m.add_function(wrap_pyfunction!(slices::plan_slices, m)?)?;
    m.add_function(wrap_pyfunction!(slices::add_slices, m)?)?;
    m.add_function(wrap_pyfunction!(experience::read_experience, m)?)?;
    m.add_function(wrap_pyfunction!(experience::simulate, m)?)?;
    // The project's defaults, for the Python parts (`HouseEnv`): the horizon and SPEC
    // §4's rewards, as the trainer has them.
    m.add("DEFAULT_MAX_STEPS", househelper_core::Settings::DEFAULT.max_steps)?;
    let rewards = pyo3::types::PyDict::new(m.py());
    let spec = househelper_core::Rewards::SPEC;
    for (name, value) in [
        ("success", spec.success),
        ("collision", spec.collision),
        ("empty_handed", spec.empty_handed),
        ("step", spec.step),
    ] {
        rewards.set_item(name, value)?;
    }
    m.add("SPEC_REWARDS", rewards)?;
    // The learners' names, from the core's table of them (`LearnerKind`), for the
    // Python parts that name a learner (`distributed`, `sweep`).
    let learners: Vec<&str> = LearnerKind::ALL.iter().map(|l| l.name()).collect();
    m.add("LEARNERS", pyo3::types::PyTuple::new(m.py(), learners)?)?;
    m.add("DEFAULT_LEARNER", LearnerKind::default().name())?;
    m.add_function(wrap_pyfunction!(picture::render, m)?)?;
    Ok(())
}
