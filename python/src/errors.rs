//! Rust errors as Python exceptions: bad input is `dronesim.InputError` (a
//! `ValueError`) carrying the CLI's message — `file:line:col: what` and a
//! `help:` line — and its parts as attributes.

use dronesim::error::InputError as CoreInputError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pyo3::create_exception!(
    dronesim,
    InputError,
    PyValueError,
    "Bad input (a world file, a command array, a control law's output): the message is the CLI's, \
     `file:line:col: what` then `  help: what to do`; attributes `file`, `line`, `col` (None when \
     there is no place in a file), `message` and `hint`."
);

/// The Python exception for a core input error.
pub fn input_error(e: CoreInputError) -> PyErr {
    Python::attach(|py| {
        let err = InputError::new_err(e.to_string());
        let value = err.value(py);
        let (file, line, col) = match &e.location {
            Some(l) => (Some(l.file.display().to_string()), Some(l.line), Some(l.col)),
            None => (e.missing_file.as_ref().map(|p| p.display().to_string()), None, None),
        };
        // Setting attributes on a fresh exception instance cannot fail.
        let _ = value.setattr("file", file);
        let _ = value.setattr("line", line);
        let _ = value.setattr("col", col);
        let _ = value.setattr("message", e.message.clone());
        let _ = value.setattr("hint", e.hint.clone());
        err
    })
}

/// A bad value handed in from Python (no file to point into).
pub fn bad_value(message: impl Into<String>, hint: &str) -> PyErr {
    input_error(CoreInputError::new(message).hint(hint))
}
