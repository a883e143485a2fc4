//! Output sets that a reader sees whole or not at all.
//!
//! Every file of a run is written into a fresh, private staging directory
//! beside the target (unique name, created exclusively: an existing file or
//! a planted symlink there makes the creation fail instead of being
//! followed; files inside are created with `create_new`). At the end the
//! staging directory is exchanged with the target in one atomic step
//! (`renameat2(RENAME_EXCHANGE)` on Linux; a plain rename when there is no
//! target yet) and the previous set — now in the staging path — is removed,
//! so files of the old set that the new run does not produce do not
//! survive. Two runs into one `--out` never mix: each stages privately and
//! the later exchange wins. SIGINT/SIGTERM remove the staging directories
//! and exit 130/143 without touching the previous outputs
//! ([`install_signal_cleanup`]); once the swap has begun, a signal waits
//! for it and the process exits 130/143 with the new set whole.
//!
//! A target that exists must be a directory dronesim may replace: an empty
//! one, or one with the [`MARKER`] file that holds nothing but regular files
//! the marker lists. The marker is written when the set is committed and
//! lists every file the set's writers produced, so the list of dronesim's
//! own files is the writers' (a file a writer adds is known without a list
//! to update); a marker from before the list ([`LEGACY_NAMES`]) is read
//! with the names those versions wrote. Anything else — a subdirectory, a
//! file a user added (a `summary.csv` beside a run's outputs), an unmarked
//! directory — is refused before the run starts, so no user file is ever
//! deleted. `--out .` (or any path that is or contains the working
//! directory) is refused too.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Marks a directory as a dronesim output set.
pub const MARKER: &str = ".dronesim-output";

/// The marker's first line; the files of the set follow, one a line.
const MARKER_HEAD: &str = "dronesim output set; the whole directory is replaced by the next run";

/// The names a set written before the marker listed its files may hold:
/// every name those versions' run and bench writers produced.
pub const LEGACY_NAMES: &[&str] = &[
    "trajectory.csv",
    "summary.json",
    "paths.svg",
    "gamma.svg",
    "speeds.svg",
    "distances.svg",
    "paths3d.svg",
    "gamma_speeds.svg",
    "attitude.svg",
    "gains.svg",
    "replay.html",
    "trials.csv",
    "summary.csv",
    "summary.svg",
    "outcomes.svg",
    "rates.svg",
];

/// Largest marker dronesim reads (bytes).
const MAX_MARKER_BYTES: u64 = 64 * 1024;

/// The files a marked directory may hold: those its marker lists, or the
/// legacy names for a marker without a list. `None`: not a marker.
fn marker_names(marker: &Path) -> Option<Vec<String>> {
    use std::io::Read as _;
    let mut text = String::new();
    std::fs::File::open(marker)
        .ok()?
        .take(MAX_MARKER_BYTES)
        .read_to_string(&mut text)
        .ok()?;
    let mut lines = text.lines();
    if lines.next() != Some(MARKER_HEAD) {
        return None;
    }
    let listed: Vec<String> = lines.filter(|l| !l.is_empty()).map(String::from).collect();
    Some(if listed.is_empty() {
        LEGACY_NAMES.iter().map(|n| n.to_string()).collect()
    } else {
        listed
    })
}

/// Staging directories alive now (removed by the signal handler).
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn staging_list() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    STAGING.lock().unwrap_or_else(|e| e.into_inner())
}

/// The signal (SIGINT or SIGTERM) received, 0 before one: stored by the
/// signal handler itself, so it is set once the signal is delivered (the
/// cleanup thread below may not have woken yet).
static SIGNALLED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn signalled() -> Option<i32> {
    match SIGNALLED.load(std::sync::atomic::Ordering::SeqCst) {
        0 => None,
        s => i32::try_from(s).ok(),
    }
}

/// Removes every path of `list` (staging directories, tracked temporary
/// files) and exits with 128 + `sig`. Called with the list held, so no set
/// is begun or swapped in meanwhile.
fn clean_and_exit(list: &mut Vec<PathBuf>, sig: i32) -> ! {
    for dir in list.drain(..) {
        // A writer may still add a file: retry a few times.
        for _ in 0..20 {
            if dir.is_file() {
                let _ = std::fs::remove_file(&dir);
            }
            if std::fs::remove_dir_all(&dir).is_ok() || !dir.exists() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }
    std::process::exit(128 + sig);
}

/// On SIGINT or SIGTERM: remove every staging directory, then exit with
/// 130 or 143. The previous outputs are never touched. A signal that
/// arrives while a set is being swapped in (see [`OutputSet::commit`])
/// lets the swap finish: the new set is whole, and the commit exits with
/// 130 or 143 itself.
pub fn install_signal_cleanup() {
    use signal_hook::consts::signal::{SIGINT, SIGTERM};
    for sig in [SIGINT, SIGTERM] {
        // Registered before the iterator's action, so it runs first.
        let _ = signal_hook::flag::register_usize(sig, &SIGNALLED, sig as usize);
    }
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            // Held until exit: no set is begun or swapped in meanwhile.
            clean_and_exit(&mut staging_list(), sig);
        }
    });
}

/// The environment variable of [`test_pause`] (tests only).
const TEST_PAUSE_VAR: &str = "DRONESIM_TEST_PAUSE_IN_COMMIT";

/// What a test pause waits for.
#[derive(Clone, Copy)]
enum Until {
    /// The process to end (the signal handler exits it): a pause outside
    /// the staging list.
    Ended,
    /// A signal to have been delivered: a pause with the staging list held,
    /// so the handler waits for the commit.
    Signalled,
}

/// Test-only hook, inert unless [`TEST_PAUSE_VAR`] names `stage`: then it
/// says so on stderr (`dronesim: test pause in commit at STAGE`) and waits
/// (at most 60 s) for `until`, so a test can signal or kill the process at
/// a chosen point of the commit (tests/it/interrupted_commit.rs).
fn test_pause(stage: &str, until: Until) {
    if std::env::var_os(TEST_PAUSE_VAR).is_none_or(|v| v != stage) {
        return;
    }
    eprintln!("dronesim: test pause in commit at {stage}");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::time::Instant::now() < deadline {
        if matches!(until, Until::Signalled) && signalled().is_some() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// Creates `tmp` exclusively and registers it, so SIGINT/SIGTERM remove it
/// (a temporary file of [`super::files::write_atomic`]).
pub fn create_tracked(tmp: &Path) -> std::io::Result<std::fs::File> {
    let mut list = staging_list();
    let f = std::fs::OpenOptions::new().write(true).create_new(true).open(tmp)?;
    list.push(tmp.to_path_buf());
    Ok(f)
}

/// Renames a tracked temporary file over `path` and forgets it, with the
/// signal handler held off meanwhile.
pub fn rename_tracked(tmp: &Path, path: &Path) -> std::io::Result<()> {
    let mut list = staging_list();
    let r = std::fs::rename(tmp, path);
    list.retain(|p| p != tmp);
    r
}

/// Forgets a tracked temporary file (already removed).
pub fn untrack(tmp: &Path) {
    staging_list().retain(|p| p != tmp);
}

/// Why a target cannot take an output set, if it cannot.
fn refuse(target: &Path) -> Option<String> {
    refuse_unless(target, None)
}

/// [`refuse`], where an unmarked directory holding only `adopt`'s names
/// (and nothing else) may be replaced too: a directory an older dronesim
/// wrote whose own index (a golden manifest) names its files.
fn refuse_unless(target: &Path, adopt: Option<&[String]>) -> Option<String> {
    if target.file_name().is_none() {
        return Some(format!(
            "{} is not a directory name (give e.g. out/run1)",
            target.display()
        ));
    }
    if let (Ok(cwd), Some(abs)) = (std::env::current_dir(), resolved(target)) {
        if cwd.starts_with(&abs) {
            return Some(format!("{} is or contains the working directory", target.display()));
        }
    }
    let meta = std::fs::symlink_metadata(target).ok()?;
    if let Some(why) = mount_point(target, &meta) {
        return Some(why);
    }
    if meta.file_type().is_symlink() {
        return Some(format!(
            "{} is a symbolic link; give the directory itself",
            target.display()
        ));
    }
    if !meta.is_dir() {
        return Some(format!("{} exists and is not a directory", target.display()));
    }
    let rd = match std::fs::read_dir(target) {
        Ok(rd) => rd,
        Err(e) => return Some(format!("cannot read {}: {e}", target.display())),
    };
    let marker = target.join(MARKER);
    let own = std::fs::symlink_metadata(&marker)
        .ok()
        .filter(|m| m.is_file())
        .and_then(|_| marker_names(&marker))
        .or_else(|| adopt.map(|a| a.to_vec()));
    let (mut marked, mut foreign, mut any) = (false, None, false);
    for e in rd.flatten() {
        any = true;
        let name = e.file_name().to_string_lossy().into_owned();
        let regular = e.file_type().is_ok_and(|t| t.is_file());
        if name == MARKER && regular && own.is_some() {
            marked = true;
        } else if !(regular
            && own
                .as_ref()
                .map_or(LEGACY_NAMES.contains(&name.as_str()), |o| o.contains(&name)))
            && foreign.is_none()
        {
            foreign = Some(name);
        }
    }
    if !any {
        return None;
    }
    match (marked, foreign) {
        (true, None) => None,
        (false, None) if adopt.is_some() => None,
        (_, Some(name)) => Some(format!(
            "{} holds `{name}`, which dronesim did not write (it replaces the whole directory)",
            target.display()
        )),
        (false, None) => Some(format!(
            "{} has no {MARKER} marker (an output of an older dronesim, or someone's files)",
            target.display()
        )),
    }
}

/// `target` with `..` resolved through the file system (its nearest
/// existing ancestor canonicalised), so `../here` is seen as `here`.
fn resolved(target: &Path) -> Option<PathBuf> {
    let abs = std::path::absolute(target).ok()?;
    let mut base = abs.as_path();
    let mut rest = Vec::new();
    loop {
        if let Ok(c) = base.canonicalize() {
            let mut out = c;
            for r in rest.iter().rev() {
                out.push(r);
            }
            return Some(out);
        }
        rest.push(base.file_name()?.to_os_string());
        base = base.parent()?;
    }
}

/// A directory on another file system than its parent (a Docker volume, a
/// bind mount) cannot be replaced by a rename: say so before the run.
fn mount_point(target: &Path, meta: &std::fs::Metadata) -> Option<String> {
    use std::os::unix::fs::MetadataExt as _;
    if !meta.is_dir() {
        return None;
    }
    let abs = resolved(target)?;
    let parent = abs.parent()?.to_path_buf();
    let pm = std::fs::metadata(&parent).ok()?;
    if pm.dev() != meta.dev() {
        return Some(format!(
            "{} is a mount point (another file system than {}): dronesim swaps the whole directory in by a rename, which a mount point cannot take",
            target.display(),
            parent.display()
        ));
    }
    // A bind mount of the same file system has its parent's device: only
    // the mount table tells.
    let table = std::fs::read_to_string("/proc/self/mountinfo").ok()?;
    mounted_at(&table, &abs).then(|| {
        format!(
            "{} is a mount point (a bind mount or volume): dronesim swaps the whole directory in by a rename, which a mount point cannot take",
            target.display()
        )
    })
}

/// Whether `path` (absolute, symlinks resolved) is the mount point of an
/// entry of `mountinfo`, the text of `/proc/self/mountinfo` (fifth field;
/// `\040`-style octal escapes for spaces, tabs, newlines and backslashes).
pub fn mounted_at(mountinfo: &str, path: &Path) -> bool {
    use std::os::unix::ffi::OsStringExt as _;
    let unescape = |field: &str| {
        let b = field.as_bytes();
        let mut out = Vec::with_capacity(b.len());
        let mut i = 0;
        while i < b.len() {
            let octal = b
                .get(i + 1..i + 4)
                .filter(|d| b[i] == b'\\' && d.iter().all(|c| (b'0'..=b'7').contains(c)))
                .map(|d| d.iter().fold(0u32, |v, c| v * 8 + u32::from(c - b'0')))
                .and_then(|v| u8::try_from(v).ok());
            match octal {
                Some(byte) => {
                    out.push(byte);
                    i += 4;
                }
                None => {
                    out.push(b[i]);
                    i += 1;
                }
            }
        }
        PathBuf::from(std::ffi::OsString::from_vec(out))
    };
    mountinfo
        .lines()
        .filter_map(|l| l.split(' ').nth(4))
        .any(|m| unescape(m) == path)
}

/// Checks, without leaving a trace, that an output set could be written to
/// `target`: it is replaceable and its parent is writable.
pub fn probe(shown: &Path) -> Result<(), String> {
    if let Some(why) = refuse(shown) {
        return Err(why);
    }
    let target = &std::path::absolute(shown).map_err(|e| e.to_string())?;
    if let Some(why) = refuse(target) {
        return Err(why);
    }
    let parent = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    // The nearest existing ancestor must take a new directory.
    let mut anc = parent;
    while !anc.exists() {
        match anc.parent() {
            Some(p) if !p.as_os_str().is_empty() => anc = p,
            _ => {
                anc = Path::new(".");
                break;
            }
        }
    }
    let probe = unique(anc, ".dronesim-probe");
    std::fs::create_dir(&probe).map_err(|e| format!("cannot write in {}: {e}", anc.display()))?;
    let _ = std::fs::remove_dir(&probe);
    Ok(())
}

/// Removes the staging directories of killed runs into `parent/name`
/// (`.NAME.staging-PID-…` whose process no longer exists; SIGKILL gives no
/// chance to clean up). A staging directory of a live process is left alone.
fn clean_abandoned(parent: &Path, name: &str) {
    let prefix = format!(".{name}.staging-");
    let Ok(rd) = std::fs::read_dir(parent) else { return };
    for e in rd.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix(&prefix) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<i32>().ok()) else {
            continue;
        };
        if pid <= 0 || pid == std::process::id() as i32 || !e.file_type().is_ok_and(|t| t.is_dir()) {
            continue;
        }
        // SAFETY: signal 0 only asks whether the process exists.
        let gone =
            unsafe { libc::kill(pid, 0) } != 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH);
        if gone {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

fn unique(parent: &Path, stem: &str) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    parent.join(format!("{stem}-{}-{nanos}-{n}", std::process::id()))
}

/// A set being written.
#[derive(Debug)]
pub struct OutputSet {
    /// As the user gave it (for the paths reported).
    shown: PathBuf,
    /// Absolute, with `.` components removed (for the file operations).
    target: PathBuf,
    staging: PathBuf,
    names: Vec<String>,
    committed: bool,
    /// Unmarked names the target may hold (see [`Self::begin_adopting`]).
    adopt: Option<Vec<String>>,
}

impl OutputSet {
    /// Creates the staging directory beside `target` (and `target`'s
    /// parents): fails early, before any work, if the place cannot take it.
    pub fn begin(shown: &Path) -> std::io::Result<Self> {
        Self::begin_adopting(shown, None)
    }

    /// [`Self::begin`], where an unmarked `shown` holding only `adopt`'s
    /// names may be replaced too (see `refuse_unless`).
    pub fn begin_adopting(shown: &Path, adopt: Option<&[String]>) -> std::io::Result<Self> {
        if let Some(why) = refuse_unless(shown, adopt) {
            return Err(std::io::Error::other(why));
        }
        let target = &std::path::absolute(shown)?;
        if let Some(why) = refuse_unless(target, adopt) {
            return Err(std::io::Error::other(why));
        }
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent)?;
        let name = target
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        clean_abandoned(parent, &name);
        let staging = unique(parent, &format!(".{name}.staging"));
        {
            // Created and registered together, so a signal cannot leak it.
            let mut list = staging_list();
            std::fs::create_dir(&staging)?;
            list.push(staging.clone());
        }
        let set = Self {
            shown: shown.to_path_buf(),
            target: target.to_path_buf(),
            staging,
            names: Vec::new(),
            committed: false,
            adopt: adopt.map(|a| a.to_vec()),
        };
        Ok(set)
    }

    fn create(&self, name: &str, bytes: &[u8]) -> std::io::Result<()> {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(self.staging.join(name))?;
        f.write_all(bytes)?;
        f.sync_all()
    }

    /// A file of the set to be written as the run goes (e.g. the streamed
    /// `trajectory.csv`).
    pub fn create_stream(&mut self, name: &str) -> std::io::Result<std::fs::File> {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(self.staging.join(name))?;
        self.names.push(name.to_string());
        Ok(f)
    }

    /// Writes one file of the set.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> std::io::Result<()> {
        self.create(name, bytes)?;
        self.names.push(name.to_string());
        Ok(())
    }

    /// Swaps the set in; returns the final paths of its files.
    pub fn commit(mut self) -> std::io::Result<Vec<PathBuf>> {
        // The marker lists what the writers produced: the next run may
        // replace exactly these.
        let mut marker = format!("{MARKER_HEAD}\n");
        for n in &self.names {
            marker.push_str(n);
            marker.push('\n');
        }
        self.create(MARKER, marker.as_bytes())?;
        // A signal before this point removes the staging directory: the
        // previous set stays.
        test_pause("staged", Until::Ended);
        // Swapped in while holding the staging list, so a signal handler
        // never deletes a path that has just become the target (nor a
        // staging directory half way through the swap).
        let list = staging_list();
        test_pause("locked", Until::Signalled);
        if let Some(why) = refuse_unless(&self.target, self.adopt.as_deref()) {
            return Err(std::io::Error::other(why));
        }
        if self.target.exists() {
            exchange(&self.staging, &self.target)?;
            // The staging path now holds the previous set.
            test_pause("swapped", Until::Signalled);
            std::fs::remove_dir_all(&self.staging)?;
        } else {
            std::fs::rename(&self.staging, &self.target).or_else(|e| {
                // Another run created the target meanwhile: swap with it.
                if self.target.is_dir() {
                    exchange(&self.staging, &self.target).and_then(|_| std::fs::remove_dir_all(&self.staging))
                } else {
                    Err(e)
                }
            })?;
        }
        self.committed = true;
        let mut list = list;
        list.retain(|p| p != &self.staging);
        test_pause("cleaned", Until::Signalled);
        // A signal during the swap waited for it: the new set is whole; end
        // as the handler would have (exit 130/143), not with the run's code.
        if let Some(sig) = signalled() {
            clean_and_exit(&mut list, sig);
        }
        Ok(self.names.iter().map(|n| self.shown.join(n)).collect())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
            staging_list().retain(|p| p != &self.staging);
        }
    }
}

/// Atomically exchanges two directories.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let ca = CString::new(a.as_os_str().as_bytes()).map_err(std::io::Error::other)?;
    let cb = CString::new(b.as_os_str().as_bytes()).map_err(std::io::Error::other)?;
    // SAFETY: both paths are valid NUL-terminated strings for the call's duration.
    let rc = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Without an atomic exchange: move the old set aside, then the new one in
/// (a reader may see no directory for an instant, never a mixed one).
#[cfg(not(target_os = "linux"))]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    let aside = unique(b.parent().unwrap_or(Path::new(".")), ".dronesim-old");
    std::fs::rename(b, &aside)?;
    std::fs::rename(a, b)?;
    std::fs::rename(&aside, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 25 finding 8: a bind mount has its parent's device number, so
    /// only the mount table shows it; paths with spaces are octal-escaped.
    #[test]
    fn a_mount_point_is_found_in_the_mount_table() {
        let table = "22 1 254:0 / / rw,relatime - ext4 /dev/vda rw\n\
                     46 28 254:0 /tmp/src /tmp/my\\040volume rw,relatime - ext4 /dev/vda rw\n\
                     47 28 0:52 / /data/out rw - tmpfs tmpfs rw\n";
        assert!(mounted_at(table, Path::new("/tmp/my volume")));
        assert!(mounted_at(table, Path::new("/data/out")));
        assert!(mounted_at(table, Path::new("/")));
        assert!(!mounted_at(table, Path::new("/tmp/src")));
        assert!(!mounted_at(table, Path::new("/data")));
        assert!(!mounted_at(table, Path::new("/data/out/run1")));
        assert!(!mounted_at("", Path::new("/data/out")));
        assert!(!mounted_at("1 2 3 4 /x\\777y 5", Path::new("/x")));
    }

    #[test]
    fn a_set_replaces_the_previous_one_whole() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("run");
        let mut a = OutputSet::begin(&out).unwrap();
        a.write("trajectory.csv", b"old").unwrap();
        a.write("distances.svg", b"old").unwrap();
        a.commit().unwrap();
        let mut b = OutputSet::begin(&out).unwrap();
        b.write("trajectory.csv", b"new").unwrap();
        // Before the commit the reader still sees the old set.
        assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), b"old");
        b.commit().unwrap();
        assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), b"new");
        assert!(!out.join("distances.svg").exists(), "a file of the old set survived");
        // Nothing staged is left beside it.
        let left: Vec<_> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("run")]);
    }

    #[test]
    fn a_dropped_set_leaves_nothing_and_foreign_directories_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("run");
        {
            let mut a = OutputSet::begin(&out).unwrap();
            a.write("summary.json", b"{}").unwrap();
        }
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("notes.txt"), b"mine").unwrap();
        let e = OutputSet::begin(&out).unwrap_err().to_string();
        assert!(e.contains("holds `notes.txt`, which dronesim did not write"), "{e}");
        assert!(probe(&out).is_err());
        assert_eq!(std::fs::read(out.join("notes.txt")).unwrap(), b"mine");
    }

    /// Only empty or marked directories of plain dronesim outputs are
    /// replaced: a user's subdirectory or an unmarked set is refused.
    #[test]
    fn nothing_but_dronesim_outputs_is_ever_replaced() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("u");
        std::fs::create_dir_all(out.join("trajectory.csv")).unwrap();
        std::fs::write(out.join("trajectory.csv/notes.txt"), b"mine").unwrap();
        assert!(OutputSet::begin(&out).is_err());
        std::fs::remove_dir_all(&out).unwrap();
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("summary.csv"), b"mine").unwrap();
        let e = OutputSet::begin(&out).unwrap_err().to_string();
        assert!(e.contains("no .dronesim-output marker"), "{e}");
        assert_eq!(std::fs::read(out.join("summary.csv")).unwrap(), b"mine");
        // A marked set the user added a file to is refused too.
        let run = d.path().join("run");
        let mut a = OutputSet::begin(&run).unwrap();
        a.write("summary.json", b"{}").unwrap();
        a.commit().unwrap();
        std::fs::write(run.join("mine.txt"), b"x").unwrap();
        assert!(OutputSet::begin(&run).is_err());
        assert!(OutputSet::begin(Path::new(".")).is_err());
    }

    /// Issue 25 finding 3: the marker lists the files the writers produced,
    /// so a set holding a name no fixed list knew (`rates.svg`) is replaced,
    /// and a user's file with a dronesim name (a `summary.csv` beside a
    /// run's outputs) is not.
    #[test]
    fn issue_25_the_marker_lists_the_sets_own_files() {
        let d = tempfile::tempdir().unwrap();
        let run = d.path().join("run");
        let mut a = OutputSet::begin(&run).unwrap();
        a.write("brand_new_figure.svg", b"x").unwrap();
        a.commit().unwrap();
        let mut b = OutputSet::begin(&run).unwrap();
        b.write("trajectory.csv", b"y").unwrap();
        b.commit().unwrap();
        std::fs::write(run.join("summary.csv"), b"mine").unwrap();
        let e = OutputSet::begin(&run).unwrap_err().to_string();
        assert!(e.contains("holds `summary.csv`, which dronesim did not write"), "{e}");
        // A marker from before the list: the names those versions wrote.
        let old = d.path().join("old");
        std::fs::create_dir(&old).unwrap();
        std::fs::write(old.join(MARKER), format!("{MARKER_HEAD}\n")).unwrap();
        std::fs::write(old.join("rates.svg"), b"x").unwrap();
        OutputSet::begin(&old).unwrap().commit().unwrap();
        // A marker that is not ours does not make a directory replaceable.
        let fake = d.path().join("fake");
        std::fs::create_dir(&fake).unwrap();
        std::fs::write(fake.join(MARKER), b"notes.txt\n").unwrap();
        assert!(OutputSet::begin(&fake).is_err());
    }

    /// A staging directory of a killed run (its process gone) is removed
    /// by the next run into the same place; a live one is not.
    #[test]
    fn abandoned_staging_directories_are_cleaned() {
        let d = tempfile::tempdir().unwrap();
        // pid_max is at most 2^22 on Linux: this process cannot exist.
        let dead = d.path().join(".run.staging-2147483600-1-0");
        let live = d
            .path()
            .join(format!(".run.staging-{}-1-0", std::os::unix::process::parent_id()));
        for p in [&dead, &live] {
            std::fs::create_dir(p).unwrap();
            std::fs::write(p.join("trajectory.csv"), b"x").unwrap();
        }
        OutputSet::begin(&d.path().join("run")).unwrap().commit().unwrap();
        assert!(!dead.exists());
        assert!(live.exists());
    }
}
