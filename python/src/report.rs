//! A finished run as Python sees it: `summary.json` as a dict, and the
//! CLI's output files.

use dronesim::report::files;
use dronesim::report::output_set::OutputSet;
use dronesim::report::summary::{RunReport, Summary};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use std::path::Path;

/// `summary.json`'s content as a dict (through the same serializer, so
/// the keys, order and nulls are the file's).
pub fn summary_dict<'py>(py: Python<'py>, summary: &Summary) -> PyResult<Bound<'py, PyAny>> {
    json_value(py, summary)
}

/// Any part of the summary as Python values, through its serializer.
pub fn json_value<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_string(value).map_err(|e| PyOSError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (json,))
}

/// Opens `dir` as an output set before any work (as the CLI does), so a
/// place that cannot take the outputs fails before the run.
pub fn begin(dir: &Path) -> PyResult<OutputSet> {
    OutputSet::begin(dir).map_err(|e| {
        PyOSError::new_err(format!(
            "cannot write outputs to {}: {e}\n  help: choose a new or empty directory, or a previous output of \
             this dronesim",
            dir.display()
        ))
    })
}

/// Writes a run whose rows are all in memory into `set`.
pub fn write_kept(set: OutputSet, dir: &Path, report: &RunReport) -> PyResult<Vec<String>> {
    let written = files::write_all(set, report).map_err(|e| output_error(dir, &e))?;
    Ok(written.iter().map(|p| p.display().to_string()).collect())
}

/// Finishes a run whose `trajectory.csv` streamed into `set`.
pub fn write_streamed(set: OutputSet, dir: &Path, report: &RunReport) -> PyResult<Vec<String>> {
    let written = files::finish_streamed(set, report).map_err(|e| output_error(dir, &e))?;
    Ok(written.iter().map(|p| p.display().to_string()).collect())
}

pub fn output_error(dir: &Path, e: &std::io::Error) -> PyErr {
    PyOSError::new_err(format!("cannot write outputs to {}: {e}", dir.display()))
}
