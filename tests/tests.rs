//! End-to-end tests: the real `househelper` binary, the shared test vectors, and
//! the SPEC's reference figures.

mod cli;
mod common;
mod corpus;
mod eval;
mod examples;
mod goal;
mod maps;
mod on_demand;
mod parts;
mod pictures;
mod resume;
mod settings;
mod signals;
mod simulate;
mod train;
mod vectors;
