//! `replay.html` in a real browser: headless Chromium opens the page of a
//! run, offline, and the page's status line (written by the page itself
//! once it has drawn) and screenshots are checked: ready with no console
//! message and no error; the picture has ink and changes between two
//! times; `#t=` and the slider move time.
//!
//! Needs Debian's `chromium` (`scripts/install-chromium.sh`, which `.ci/run`
//! calls). Without it the test prints that it was NOT run — straight to
//! stderr, past the test harness's capture — and passes, unless
//! `DRONESIM_BROWSER_TEST=1` (set by `.ci/run`), where a missing browser
//! fails. `DRONESIM_UPDATE_SCREENSHOT=1` also copies the screenshot to
//! `docs/img/replay.png` (the picture in docs/outputs-reference.md).

use crate::common::repo;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    // An explicit path (one that does not exist = no browser).
    if let Ok(p) = std::env::var("DRONESIM_CHROMIUM") {
        return Some(PathBuf::from(p)).filter(|p| p.is_file());
    }
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser"]
        .iter()
        .flat_map(|name| std::env::split_paths(&path).map(move |d| d.join(name)))
        .find(|p| p.is_file())
}

/// Whether `unshare -n` can give the browser a network namespace with no
/// interfaces but loopback (root in a container can).
fn can_unshare_net() -> bool {
    Command::new("unshare")
        .args(["-n", "true"])
        .output()
        .is_ok_and(|o| o.status.success())
}

struct Browser {
    exe: PathBuf,
    offline_ns: bool,
    profile: tempfile::TempDir,
}

impl Browser {
    /// Runs headless Chromium on `url` with `extra` flags; returns stdout
    /// and the console lines the page logged.
    fn run(&self, url: &str, extra: &[&str]) -> (String, Vec<String>) {
        let mut cmd = if self.offline_ns {
            let mut c = Command::new("unshare");
            c.arg("-n").arg(&self.exe);
            c
        } else {
            Command::new(&self.exe)
        };
        cmd.args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
            // Offline even without a namespace: no DNS, no proxy that answers.
            "--host-resolver-rules=MAP * ~NOTFOUND",
            "--proxy-server=http://127.0.0.1:9",
            "--window-size=1200,800",
            "--virtual-time-budget=4000",
        ])
        .arg(format!("--user-data-dir={}", self.profile.path().display()))
        .args(extra)
        .arg(url);
        let out = cmd.output().expect("start chromium");
        let stderr = String::from_utf8_lossy(&out.stderr);
        // The page's own console lines (Chromium's internal chrome:// pages
        // log too, e.g. "Slow network is detected" on a loaded machine).
        let console = stderr
            .lines()
            .filter(|l| l.contains(":CONSOLE") && l.contains("source: file://"))
            .map(String::from)
            .collect();
        assert!(out.status.success(), "chromium failed on {url}: {stderr}");
        (String::from_utf8_lossy(&out.stdout).into_owned(), console)
    }

    /// The page's status line (`ready=1 t=… hash=… errors=…`) as pairs.
    fn status(&self, page: &Path, fragment: &str) -> std::collections::BTreeMap<String, String> {
        let url = format!("file://{}#{fragment}", page.display());
        let (dom, console) = self.run(&url, &["--dump-dom"]);
        assert!(console.is_empty(), "console output at {fragment}: {console:#?}");
        let line = dom
            .split("<pre id=\"status\">")
            .nth(1)
            .and_then(|s| s.split('<').next())
            .unwrap_or_else(|| panic!("no status element at {fragment}"));
        line.split_whitespace()
            .filter_map(|kv| kv.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    fn screenshot(&self, page: &Path, fragment: &str, png: &Path) -> Vec<u8> {
        let url = format!("file://{}#{fragment}", page.display());
        let (_, console) = self.run(&url, &[&format!("--screenshot={}", png.display())]);
        assert!(console.is_empty(), "console output: {console:#?}");
        std::fs::read(png).expect("screenshot written")
    }
}

fn not_run(why: &str) {
    let required = std::env::var("DRONESIM_BROWSER_TEST").is_ok_and(|v| v == "1");
    assert!(!required, "DRONESIM_BROWSER_TEST=1 but {why}");
    // Past the harness's capture: a skipped browser test must be visible.
    let _ = writeln!(
        std::io::stderr(),
        "\n*** browser test NOT RUN: {why}; install Chromium (scripts/install-chromium.sh) or run .ci/run ***\n"
    );
}

fn run_world(world: &str, out: &Path) -> PathBuf {
    let o = Command::new(env!("CARGO_BIN_EXE_dronesim"))
        .args([world, "--quiet", "--out", out.to_str().unwrap()])
        .current_dir(repo())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out.join("replay.html")
}

fn num(s: &std::collections::BTreeMap<String, String>, k: &str) -> f64 {
    s.get(k)
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{k} in {s:?}"))
}

#[test]
fn replay_page_in_headless_chromium_offline() {
    let Some(exe) = chromium() else {
        return not_run("chromium is not installed");
    };
    let b = Browser {
        exe,
        offline_ns: can_unshare_net(),
        profile: tempfile::tempdir().unwrap(),
    };
    let dir = tempfile::tempdir().unwrap();
    for (world, rigid) in [("worlds/octahedron.ron", false), ("worlds/octahedron_rigid.ron", true)] {
        let page = run_world(world, &dir.path().join(if rigid { "rigid" } else { "int" }));
        let early = b.status(&page, "t=0.5");
        let late = b.status(&page, "t=8");
        for (s, t) in [(&early, 0.5), (&late, 8.0)] {
            assert_eq!(s.get("ready").map(String::as_str), Some("1"), "{world}: {s:?}");
            assert_eq!(s.get("errors").map(String::as_str), Some("0"), "{world}: {s:?}");
            assert_eq!(s.get("via").map(String::as_str), Some("fragment"), "{world}: {s:?}");
            assert!(
                (num(s, "t") - t).abs() < 1e-9,
                "{world}: the fragment did not set t: {s:?}"
            );
            // Not blank: more than 0.5 % of the pixels differ from the background.
            assert!(num(s, "ink") > 0.005, "{world}: blank canvas {s:?}");
        }
        assert_ne!(early["hash"], late["hash"], "{world}: the picture did not change");
        // The slider, moved as a user would (its input event), moves time.
        let slid = b.status(&page, "t=0.5&slider=6");
        assert_eq!(slid.get("via").map(String::as_str), Some("slider"), "{slid:?}");
        assert!((num(&slid, "t") - 6.0).abs() < 0.011, "{slid:?}");
        assert_eq!(slid["errors"], "0");

        let shot_a = b.screenshot(&page, "t=0.5&scale=3", &dir.path().join("a.png"));
        let shot_b = b.screenshot(&page, "t=3&scale=3", &dir.path().join("b.png"));
        assert!(shot_a.starts_with(b"\x89PNG") && shot_b.starts_with(b"\x89PNG"));
        assert_ne!(shot_a, shot_b, "{world}: screenshots at two times are equal");
        // A blank 1200×800 PNG compresses to a few KB; a drawn one does not.
        assert!(
            shot_a.len() > 20_000 && shot_b.len() > 20_000,
            "{} {}",
            shot_a.len(),
            shot_b.len()
        );
        if !rigid && std::env::var("DRONESIM_UPDATE_SCREENSHOT").is_ok_and(|v| v == "1") {
            std::fs::write(repo().join("docs/img/replay.png"), &shot_b).unwrap();
        }
    }
    let _ = writeln!(
        std::io::stderr(),
        "browser test ran ({}): {}",
        if b.offline_ns {
            "network namespace without network"
        } else {
            "no DNS, dead proxy"
        },
        b.exe.display()
    );
}
