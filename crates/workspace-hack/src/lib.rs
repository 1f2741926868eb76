//! No code: a dependency of the Python module that asks the features the workspace's
//! tests unify on shared dependencies (see this package's manifest).
