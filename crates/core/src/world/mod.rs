//! The world of the task: the grid and its cells, the layout file, the checked house
//! with its tables, the obstacles' bodies (SPEC §11), the obstacles' sets, situations and their dense state index, where
//! episodes start, sets of human cells, and the house as text.

pub(crate) mod body;
pub(crate) mod geometry;
pub(crate) mod grid;
pub(crate) mod house;
pub(crate) mod humans;
pub(crate) mod index;
pub(crate) mod layout;
pub(crate) mod moves;
pub(crate) mod obstacles;
pub(crate) mod sets;
pub(crate) mod start;
pub(crate) mod state;
pub(crate) mod text;
