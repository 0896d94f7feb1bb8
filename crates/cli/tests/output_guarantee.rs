//! The output guarantee: an output folder is complete or absent. A run that fails (disk full,
//! bad input), is interrupted, or races another run into the same folder leaves either the
//! folder's earlier contents or a complete new set, never a mix, and no hidden staging files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

fn maxillo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args(args)
        .output()
        .expect("the maxillo binary runs")
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 temp path")
}

/// Every entry of `dir` (names only), sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// A deck whose NLGEOM step fails at its second increment (two Newton iterations allowed
/// for a 60% stretch), after writing the first.
const FAILING_DECK: &str = "*NODE, NSET=NALL\n\
    1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 1, 1, 0\n5, 0, 0, 1\n6, 1, 0, 1\n7, 0, 1, 1\n8, 1, 1, 1\n\
    *ELEMENT, TYPE=C3D8, ELSET=EALL\n1, 1, 2, 4, 3, 5, 6, 8, 7\n\
    *NSET, NSET=FIX\n1, 3, 5, 7\n*NSET, NSET=TIP\n2, 4, 6, 8\n\
    *MATERIAL, NAME=M\n*ELASTIC\n1.0, 0.3\n\
    *SOLID SECTION, ELSET=EALL, MATERIAL=M\n*BOUNDARY\nFIX, 1, 3\n\
    *STEP\n*STATIC\n*BOUNDARY\nTIP, 1, 1, 0.01\n*END STEP\n";

#[test]
fn a_failed_run_keeps_the_earlier_results_of_the_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let deck = tmp.path().join("deck.inp");
    std::fs::write(&deck, FAILING_DECK).unwrap();
    let out = tmp.path().join("out");
    let o = maxillo(&["solve", p(&deck), "--out", p(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = std::fs::read(out.join("displacements.csv")).unwrap();
    // The same folder, a deck that is bad from line 2: nothing of the failed run is seen.
    std::fs::write(&deck, "*NODE\n1, 0, 0, x\n").unwrap();
    let o = maxillo(&["solve", p(&deck), "--out", p(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        std::fs::read(out.join("displacements.csv")).unwrap(),
        before
    );
    assert_eq!(entries(tmp.path()), ["deck.inp", "out"]);
}

#[test]
fn a_folder_of_other_files_is_refused_before_any_work() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("notes.txt"), "mine").unwrap();
    let o = maxillo(&["face", "atlas", "--out", p(tmp.path())]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("did not write"), "{err}");
    assert_eq!(entries(tmp.path()), ["notes.txt"]);
}

/// Mounts a tmpfs of `kb` kilobytes at `dir` (root only); `None` where mounting is refused.
fn small_filesystem(dir: &Path, kb: usize) -> Option<Mount> {
    std::fs::create_dir_all(dir).ok()?;
    let ok = Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={kb}k"), "tmpfs", p(dir)])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then(|| Mount(dir.to_path_buf()))
}

struct Mount(PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_leaves_no_output_and_names_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let mnt = tmp.path().join("small");
    let Some(_mount) = small_filesystem(&mnt, 200) else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI must be able to mount a small tmpfs for this test"
        );
        eprintln!("skipped: cannot mount a small file system here (needs root)");
        return;
    };
    // The atlas's deck, VTU and renders take about 2 MB: the disk fills partway.
    for args in [
        vec!["face", "atlas", "--out"],
        vec!["example", "square-block", "--out"],
        vec!["airway", "simulate", "--out"],
    ] {
        let out = mnt.join("run");
        let mut a = args.clone();
        a.push(p(&out));
        let o = maxillo(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
        assert_eq!(errors.len(), 1, "one error paragraph: {err}");
        let err = errors[0];
        assert!(
            err.contains(&format!("{}/", p(&out))),
            "the file is named: {err}"
        );
        assert!(
            !err.contains("maxillo-partial"),
            "no staging name shown: {err}"
        );
        assert!(entries(&mnt).is_empty(), "{args:?}: {:?}", entries(&mnt));
    }
}

#[test]
fn an_interrupted_run_leaves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo");
    let child = Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args(["demo", "--out", p(&out)])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let pid = child.id().to_string();
    Command::new("kill").args(["-INT", &pid]).status().unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("interrupted"), "{err}");
    assert!(entries(tmp.path()).is_empty(), "{:?}", entries(tmp.path()));
}

#[test]
fn concurrent_runs_into_one_folder_all_succeed_and_leave_one_complete_set() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("atlas");
    let children: Vec<_> = (0..6)
        .map(|_| {
            Command::new(env!("CARGO_BIN_EXE_maxillo"))
                .args(["face", "atlas", "--out", p(&out)])
                .stderr(Stdio::piped())
                .stdout(Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(entries(tmp.path()), ["atlas"]);
    for f in ["atlas.inp", "atlas.vtu", "summary.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}
