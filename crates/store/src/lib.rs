//! The househelper policy file: a SQLite database that plain SQL, the command line
//! and the Python bindings all read. [`save`] writes one atomically; [`PolicyFile`]
//! opens one and reads its runs and Q tables back (or, for a policy planned on demand,
//! its law and slices: [`PolicyFile::slice_policy`]; [`plan_slices`] adds slices, [`add_slices`] those other processes planned). The `pipeline` module is the one
//! training pipeline of every front-end: [`TrainRequest`] is a training as the command
//! line or Python asks for it, checked in one place into a [`Pipeline`] (train,
//! evaluate, choose the default run, save). The schema is
//! [`schema_sql`],
//! documented in `docs/policy-file.md`. [`write_experience`] writes an experience log
//! of simulated episodes (JSON lines, `docs/commands.md`), atomically too.
#![deny(missing_docs)]

mod btree;
mod check;
mod error;
mod exact;
mod experience;
mod lookup;
mod merge;
mod pipeline;
mod read;
mod schema;
mod slice_writer;
mod slices;
mod write;

pub use error::Error;
pub use exact::ExactRecord;
pub use experience::{Simulation, Written, check_experience_output, write_experience};
pub use lookup::{action_sql, action_sql_parameters};
pub use merge::{Merged, merge};
pub use pipeline::request::TrainRequest;
pub use pipeline::run::{OnStop, Pipeline, Silent, TrainError, Trained, Watch};
pub use read::{PolicyFile, RunInfo};
pub use schema::{FORMAT, SCHEMA_VERSION, obstacle_columns, obstacle_key_columns, schema_sql, schema_sql_with};
pub use slices::{PlanProgress, SlicesPlanned, add_slices, plan_slices, plan_slices_watched};
pub use write::{RunRecord, check_output, save};

/// A `Result` whose error is this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests;
