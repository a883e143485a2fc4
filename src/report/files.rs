//! Run output files: `trajectory.csv`, `summary.json` and the SVG figures.
//! Files are written to a temporary name and renamed into place, so an
//! interrupted or failed write never leaves a half-written output.

use super::summary::RunReport;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Writes every output of a run into `dir` (created if needed): the CSV,
/// the JSON summary and the SVG figures; returns the files written.
pub fn write_all(dir: &Path, result: &RunReport) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut json = serde_json::to_string_pretty(&result.summary).map_err(std::io::Error::other)?;
    json.push('\n');
    // Everything is rendered before anything is written.
    let mut files = vec![("trajectory.csv", result.trajectory.to_csv()), ("summary.json", json)];
    files.extend(super::figures::render(&result.summary.name, &result.trajectory).map_err(std::io::Error::other)?);
    let mut written = Vec::new();
    for (name, content) in files {
        let path = dir.join(name);
        write_atomic(&path, content.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

/// Write to `path.tmp`, flush to disk, then rename over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
