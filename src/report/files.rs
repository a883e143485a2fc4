//! Run output files: `trajectory.csv`, `summary.json`, the SVG figures and
//! `replay.html`,
//! written as one set ([`super::output_set`]): a reader sees the complete
//! previous set or the complete new one, never a mix or a half-written file.

use super::output_set::OutputSet;
use super::summary::RunReport;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Writes every output of a run into `set` and swaps it in; returns the
/// files written.
pub fn write_all(mut set: OutputSet, result: &RunReport) -> std::io::Result<Vec<PathBuf>> {
    let mut json = serde_json::to_string_pretty(&result.summary).map_err(std::io::Error::other)?;
    json.push('\n');
    // Everything is rendered before anything is written.
    let mut files = vec![("trajectory.csv", result.trajectory.to_csv()), ("summary.json", json)];
    files.extend(
        super::figures::render(&result.summary.name, &result.trajectory, &result.scene)
            .map_err(std::io::Error::other)?,
    );
    files.extend(replay(result));
    for (name, content) in files {
        set.write(name, content.as_bytes())?;
    }
    set.commit()
}

/// Finishes a streamed run's set (its `trajectory.csv` is already in it):
/// the summary and the figures (from the kept rows), then swaps it in.
pub fn finish_streamed(mut set: OutputSet, result: &RunReport) -> std::io::Result<Vec<PathBuf>> {
    if let Some(e) = &result.write_error {
        return Err(std::io::Error::new(e.kind(), format!("trajectory.csv: {e}")));
    }
    let mut json = serde_json::to_string_pretty(&result.summary).map_err(std::io::Error::other)?;
    json.push('\n');
    set.write("summary.json", json.as_bytes())?;
    let figures = if result.thinned {
        super::figures::render_thinned(&result.summary.name, &result.trajectory, &result.scene)
    } else {
        super::figures::render(&result.summary.name, &result.trajectory, &result.scene)
    };
    for (name, content) in figures
        .map_err(std::io::Error::other)?
        .into_iter()
        .chain(replay(result))
    {
        set.write(name, content.as_bytes())?;
    }
    set.commit()
}

/// `replay.html`, unless the run turned it off; inside the same output set,
/// so a killed run never leaves half a page.
fn replay(result: &RunReport) -> Option<(&'static str, String)> {
    result
        .scene
        .replay
        .then(|| super::replay::render(result))
        .flatten()
        .map(|page| ("replay.html", page))
}

/// Writes every output of a run into `dir` as one set.
pub fn write_dir(dir: &Path, result: &RunReport) -> std::io::Result<Vec<PathBuf>> {
    write_all(OutputSet::begin(dir)?, result)
}

/// Why `path` must not be replaced, if it must not: it exists and is not a
/// regular file (a FIFO, a device such as /dev/null, a socket, a directory,
/// or a symbolic link, which is never followed).
pub fn refuse_special(path: &Path) -> Result<(), String> {
    use std::os::unix::fs::FileTypeExt as _;
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(());
    };
    let t = meta.file_type();
    let what = if t.is_file() {
        return Ok(());
    } else if t.is_symlink() {
        "a symbolic link"
    } else if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a named pipe (FIFO)"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else {
        "not a regular file"
    };
    Err(format!(
        "is {what}; dronesim replaces only regular files it may rewrite"
    ))
}

/// One file, written atomically: to a fresh unique temporary name beside
/// it (created exclusively, never through a planted symlink), flushed, then
/// renamed over `path`. A path that is not a regular file is refused
/// ([`refuse_special`]); the temporary file is removed by SIGINT/SIGTERM
/// too.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    refuse_special(path).map_err(|why| std::io::Error::other(format!("{}: {why}", path.display())))?;
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.{}-{nanos}.tmp", std::process::id()));
    let result = (|| {
        let mut f = super::output_set::create_tracked(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        super::output_set::rename_tracked(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
        super::output_set::untrack(&tmp);
    }
    result
}
