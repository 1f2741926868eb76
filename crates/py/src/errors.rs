//! Rust errors as Python exceptions: the exception classes are defined in
//! `househelper._errors` (Python), so that they can subclass both `ValueError` and
//! `KeyError`; this maps each error kind to one of them or to a built-in `OSError`.

use pyo3::exceptions::{PyFileExistsError, PyFileNotFoundError, PyOSError, PyPermissionError, PyValueError};
use pyo3::{PyErr, import_exception};

import_exception!(househelper._errors, PolicyFileError);
import_exception!(househelper._errors, UnknownRunError);
import_exception!(househelper._errors, LayoutError);
import_exception!(househelper._errors, SituationError);

/// An error of a layout (a house that cannot be built).
pub fn layout(e: &househelper_core::Error) -> PyErr {
    LayoutError::new_err(e.to_string())
}

/// An error of a situation or a state given to a lookup, an encoding or the model.
pub fn situation(e: &househelper_core::Error) -> PyErr {
    SituationError::new_err(e.to_string())
}

/// A training setting out of range.
pub fn config(e: &househelper_core::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An I/O error on `what`, as the `OSError` subclass of its kind.
pub fn io(e: &std::io::Error, message: String) -> PyErr {
    match e.kind() {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// A policy-file error. SQLite failures count as a damaged file when `reading`, as an
/// `OSError` (disk full, ...) when writing.
pub fn store(e: &househelper_store::Error, reading: bool) -> PyErr {
    use househelper_store::Error as E;
    let message = e.to_string();
    match e {
        E::Missing(_) => PyFileNotFoundError::new_err(message),
        E::Exists(path) => {
            PyFileExistsError::new_err(format!("`{}` already exists; pass force=True to replace it", path.display()))
        }
        E::UnknownRun { .. } => UnknownRunError::new_err(message),
        E::Io { source, .. } => io(source, message),
        E::Output(_) => PyOSError::new_err(message),
        E::Sqlite { .. } if !reading => PyOSError::new_err(message),
        _ => PolicyFileError::new_err(message),
    }
}
