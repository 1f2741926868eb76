//! The one training pipeline of the command line, Python and the Ray layer: a
//! training as a front-end asks for it ([`TrainRequest`], every combination rule checked
//! in `request.rs`), made into a [`Pipeline`] that checks its output and memory, trains
//! the runs, evaluates each, chooses the default run and saves the policy file
//! (`run.rs`). It lives beside the policy file it reads (to resume) and writes.

pub(crate) mod request;
pub(crate) mod run;
