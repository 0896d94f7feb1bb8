//! Writing results: an output folder appears complete or not at all, files are written whole,
//! and errors are one paragraph.
//!
//! Every command writes into a [`Staged`] folder beside its `--out` (a hidden name in the
//! same parent, so the final rename stays on one file system) and renames it into place when
//! everything is written. A failed or interrupted run removes its staging folder, so `--out`
//! keeps what it held before. A folder that holds an earlier maxillo run (it has the marker
//! file [`MARKER`]) is replaced as a whole; any other non-empty folder is refused before any
//! work starts.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use anyhow::{bail, Context, Result};

/// The file that marks a folder as a maxillo output folder.
pub const MARKER: &str = ".maxillo-output";

/// The longest token of user input an error message repeats, in characters.
const ECHO_LIMIT: usize = 80;

/// Joins an error and its causes into one paragraph, each line break turned into a space and
/// any over-long token cut.
pub fn paragraph(err: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in err.chain() {
        let s = one_line(&cause.to_string());
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ")
}

/// One line of at most a few hundred characters: line breaks become spaces, runs of spaces
/// one space, and a word longer than [`ECHO_LIMIT`] is cut with an ellipsis.
fn one_line(s: &str) -> String {
    let mut out = String::with_capacity(s.len().min(1024));
    for word in s.split_whitespace() {
        if !out.is_empty() {
            out.push(' ');
        }
        if word.chars().count() > ECHO_LIMIT {
            out.extend(word.chars().take(ECHO_LIMIT));
            out.push_str("...");
        } else {
            out.push_str(word);
        }
    }
    out
}

/// Creates a directory (and its parents).
///
/// # Errors
/// It cannot be created, or the run is being interrupted (a folder made now could be a
/// staging folder the interrupt has just removed, made anew).
pub fn ensure_dir(dir: &Path) -> Result<()> {
    if INTERRUPTED.load(Ordering::SeqCst) {
        bail!("interrupted: {} not created", dir.display());
    }
    fs::create_dir_all(dir).with_context(|| format!("cannot create directory {}", dir.display()))
}

/// When an interrupt is being handled, waits for its handler, which removes the staging
/// folders and exits with code 130 (a run that failed because of the interrupt must not
/// exit first, with its folders half removed).
pub fn wait_if_interrupted() {
    while INTERRUPTED.load(Ordering::SeqCst) {
        std::thread::sleep(INTERRUPT_GRACE);
    }
}

/// Set when SIGINT/SIGTERM arrives: no folder is created after it.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);
/// How long the interrupt lets writes already under way finish before removing their
/// folders, and again before looking for folders they made anew.
const INTERRUPT_GRACE: std::time::Duration = std::time::Duration::from_millis(100);

/// Staging folders of this process still being written, removed on SIGINT/SIGTERM.
static ACTIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// What the process is doing, for the message an interrupt prints.
static PHASE: Mutex<String> = Mutex::new(String::new());
/// The staging folders being written and the folders they become: JSON written meanwhile
/// names the final folder, never a temporary one.
static RENAMES: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Names the phase now running, for the message an interrupt prints.
pub fn set_phase(phase: &str) {
    if let Ok(mut p) = PHASE.lock() {
        phase.clone_into(&mut p);
    }
}

/// Installs the SIGINT/SIGTERM handler: it removes every staging folder, says where the run
/// stopped, and exits with code 130.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        // no new folder from here on; writes under way finish or fail, then their
        // folders go, twice over for any a writer made anew in between
        INTERRUPTED.store(true, Ordering::SeqCst);
        for _ in 0..2 {
            std::thread::sleep(INTERRUPT_GRACE);
            let dirs = ACTIVE.lock().map(|d| d.clone()).unwrap_or_default();
            for d in &dirs {
                remove_while_written(d);
            }
        }
        let phase = PHASE.lock().map(|p| p.clone()).unwrap_or_default();
        if phase.is_empty() {
            eprintln!("interrupted: nothing was written");
        } else {
            eprintln!("interrupted while {phase}: nothing was written");
        }
        std::process::exit(130);
    });
}

/// Removes a staging folder that other threads may still be writing into: it is first
/// renamed out of their way (their next file then fails instead of landing in a folder being
/// removed, which made the removal fail), then removed, and the name is removed again
/// should a writer have made it anew meanwhile.
fn remove_while_written(dir: &Path) {
    let moved = sibling(dir, "removed");
    let target = if fs::rename(dir, &moved).is_ok() {
        moved
    } else {
        dir.to_path_buf()
    };
    for path in [target.as_path(), dir] {
        for _ in 0..50 {
            if fs::remove_dir_all(path).is_ok() || !path.exists() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }
}

/// A unique hidden name beside `path`: `.NAME.maxillo-KIND-PID-N`.
fn sibling(path: &Path, kind: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    path.with_file_name(format!(
        ".{name}.maxillo-{kind}-{}-{n}-{nanos}",
        std::process::id()
    ))
}

/// Creates a uniquely named hidden folder beside `path` (in the same parent, so renames stay
/// on one file system).
fn staging_dir(path: &Path) -> Result<PathBuf> {
    if INTERRUPTED.load(Ordering::SeqCst) {
        bail!("interrupted: no folder for {} created", path.display());
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let dir = tempfile::Builder::new()
        .prefix(&format!(".{name}.maxillo-partial-"))
        .tempdir_in(parent)
        .with_context(|| format!("cannot create a folder in {}", parent.display()))?;
    Ok(dir.keep())
}

/// An output folder being written: everything goes into a hidden folder beside the final one,
/// which [`Staged::commit`] renames into place. Dropped without a commit, it removes itself.
#[derive(Debug)]
pub struct Staged {
    target: PathBuf,
    work: PathBuf,
    committed: bool,
}

impl Staged {
    /// Starts writing the output folder `target`.
    ///
    /// # Errors
    /// `target` is a file, or a non-empty folder that holds no earlier maxillo output; the
    /// staging folder cannot be created.
    pub fn begin(target: &Path) -> Result<Staged> {
        let target = if target.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            target.to_path_buf()
        };
        if target.file_name().is_none() {
            bail!(
                "--out {}: name a folder to create (not . or ..)",
                target.display()
            );
        }
        if target.exists() {
            if !target.is_dir() {
                bail!("--out {}: exists and is not a folder", target.display());
            }
            if !is_empty_dir(&target) && !target.join(MARKER).exists() {
                bail!(
                    "--out {}: the folder holds files that maxillo did not write; \
                     name a new or empty folder (a folder of an earlier maxillo run is replaced whole)",
                    target.display()
                );
            }
        }
        if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
            ensure_dir(parent)?;
        }
        let work = staging_dir(&target)?;
        if let Ok(mut a) = ACTIVE.lock() {
            a.push(work.clone());
        }
        if let Ok(mut r) = RENAMES.lock() {
            r.push((work.display().to_string(), target.display().to_string()));
        }
        let staged = Staged {
            target,
            work,
            committed: false,
        };
        write_bytes(&staged.work.join(MARKER), b"maxillo output folder\n")
            .map_err(|e| staged.rename_error(e))?;
        Ok(staged)
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        &self.work
    }

    /// Turns an error that names the staging folder into one that names the final folder.
    pub fn rename_error(&self, e: anyhow::Error) -> anyhow::Error {
        unstage_error(e, &self.work, &self.target)
    }

    /// Puts the finished folder in place of `target` (an earlier maxillo output there is
    /// replaced whole).
    ///
    /// # Errors
    /// A rename fails; the staging folder is then removed and `target` keeps what it held.
    pub fn commit(mut self) -> Result<()> {
        // Another run into the same folder may put its own in place between the two renames:
        // try again, so the last run to finish wins and no run fails for it.
        let mut olds = Vec::new();
        let mut attempt = 0;
        loop {
            if self.target.exists() {
                let old = sibling(&self.target, "old");
                match fs::rename(&self.target, &old) {
                    Ok(()) => olds.push(old),
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(e) => {
                        return Err(e)
                            .with_context(|| format!("cannot replace {}", self.target.display()))
                    }
                }
            }
            match fs::rename(&self.work, &self.target) {
                Ok(()) => break,
                Err(_) if attempt < 50 && self.target.exists() => attempt += 1,
                Err(e) => {
                    return Err(e)
                        .with_context(|| format!("cannot write {}", self.target.display()))
                }
            }
        }
        self.committed = true;
        self.forget();
        for old in olds {
            let _ = fs::remove_dir_all(old);
        }
        Ok(())
    }

    fn forget(&self) {
        if let Ok(mut a) = ACTIVE.lock() {
            a.retain(|d| d != &self.work);
        }
        let work = self.work.display().to_string();
        if let Ok(mut r) = RENAMES.lock() {
            r.retain(|(w, _)| w != &work);
        }
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.work);
            self.forget();
        }
    }
}

/// Files that go into an existing folder together: each is written into a hidden staging
/// folder there, and [`FileSet::commit`] renames them into place one after another (each
/// rename atomic). Dropped without a commit, the staging folder and its files are removed.
#[derive(Debug)]
pub struct FileSet {
    dir: PathBuf,
    work: PathBuf,
    names: Vec<String>,
    committed: bool,
}

impl FileSet {
    /// Starts a set of files for `dir` (created if missing).
    ///
    /// # Errors
    /// The folder cannot be created.
    pub fn begin(dir: &Path) -> Result<FileSet> {
        let dir = if dir.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            dir.to_path_buf()
        };
        ensure_dir(&dir)?;
        let work = staging_dir(&dir.join("files"))?;
        if let Ok(mut a) = ACTIVE.lock() {
            a.push(work.clone());
        }
        Ok(FileSet {
            dir,
            work,
            names: Vec::new(),
            committed: false,
        })
    }

    /// Where to write the file (or folder) `name` of the set.
    pub fn path(&mut self, name: &str) -> PathBuf {
        self.names.push(name.to_string());
        self.work.join(name)
    }

    /// Turns an error that names the staging folder into one that names the final folder.
    pub fn rename_error(&self, e: anyhow::Error) -> anyhow::Error {
        unstage_error(e, &self.work, &self.dir)
    }

    /// Moves every file of the set into place, in the order they were named (a folder that
    /// exists under a name is replaced).
    ///
    /// # Errors
    /// A rename fails.
    pub fn commit(mut self) -> Result<()> {
        for name in &self.names {
            let (from, to) = (self.work.join(name), self.dir.join(name));
            if to.is_dir() {
                let old = sibling(&to, "old");
                fs::rename(&to, &old)
                    .with_context(|| format!("cannot replace {}", to.display()))?;
                let _ = fs::remove_dir_all(old);
            }
            fs::rename(&from, &to).with_context(|| format!("cannot write {}", to.display()))?;
        }
        self.committed = true;
        let _ = fs::remove_dir_all(&self.work);
        if let Ok(mut a) = ACTIVE.lock() {
            a.retain(|d| d != &self.work);
        }
        Ok(())
    }
}

impl Drop for FileSet {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.work);
        if let Ok(mut a) = ACTIVE.lock() {
            a.retain(|d| d != &self.work);
        }
    }
}

/// An error naming the staging folder `work`, reworded to name `target` (no temporary name is
/// ever shown).
fn unstage_error(e: anyhow::Error, work: &Path, target: &Path) -> anyhow::Error {
    let msg = paragraph(&e);
    let work = work.display().to_string();
    if msg.contains(&work) {
        anyhow::anyhow!("{}", msg.replace(&work, &target.display().to_string()))
    } else {
        e
    }
}

fn is_empty_dir(dir: &Path) -> bool {
    fs::read_dir(dir).is_ok_and(|mut d| d.next().is_none())
}

/// A failure after which the output folder is still put in place: a numerical failure whose
/// partial results and `summary.json` ("completed": false) describe what happened.
#[derive(Debug)]
pub struct KeptFailure(pub String);

impl std::fmt::Display for KeptFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for KeptFailure {}

/// "DIR (N files, X MB)": what a finished run left in its folder.
pub fn describe_folder(dir: &Path) -> String {
    let (mut files, mut bytes) = (0usize, 0u64);
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).into_iter().flatten().flatten() {
            let path = entry.path();
            match entry.metadata() {
                Ok(m) if m.is_dir() => stack.push(path),
                Ok(m) if entry.file_name() != MARKER => {
                    files += 1;
                    bytes += m.len();
                }
                _ => {}
            }
        }
    }
    format!(
        "{} ({files} files, {:.1} MB)",
        dir.display(),
        bytes as f64 / 1e6
    )
}

/// Refuses to write results that are not finite numbers.
///
/// # Errors
/// Naming `what` and the first non-finite value's index.
pub fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => bail!(
            "{what} are not finite (value {i} is {}): the inputs are outside what the model can represent; nothing was written",
            values[i]
        ),
        None => Ok(()),
    }
}

/// Writes a file whole or not at all: the content goes to a unique hidden name beside the
/// target, which is renamed over the target once complete. Errors name the target file.
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    if let Some(parent) = path.parent() {
        if !parent.as_os_str().is_empty() {
            ensure_dir(parent)?;
        }
    }
    // The one atomic writer is maxillo_io's; the error of `fill` is kept whole so that
    // its innermost cause names what went wrong.
    let mut failed: Option<anyhow::Error> = None;
    maxillo_io::atomic::write_with(path, |w| {
        fill(w).map_err(|e| {
            let cause = root_cause(&e);
            failed = Some(e);
            std::io::Error::other(cause)
        })
    })
    .map_err(|e| {
        let cause = failed
            .as_ref()
            .map_or_else(|| one_line(&e.to_string()), root_cause);
        anyhow::anyhow!("cannot write {}: {cause}", path.display())
    })
}

/// The innermost cause of an error, as one line.
fn root_cause(e: &anyhow::Error) -> String {
    one_line(&e.root_cause().to_string())
}

/// Writes bytes whole or not at all.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| w.write_all(bytes).map_err(Into::into))
}

/// Writes pretty JSON whole or not at all.
pub fn write_json<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    if let Ok(renames) = RENAMES.lock() {
        let escaped = |p: &str| serde_json::to_string(p).map(|q| q[1..q.len() - 1].to_string());
        for (work, target) in renames.iter().rev() {
            let (work, target) = (escaped(work)?, escaped(target)?);
            if text.contains(&work) {
                text = text.replace(&work, &target);
            }
        }
    }
    text.push('\n');
    write_bytes(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn staged(
        target: &Path,
        _keep: fn(&anyhow::Error) -> bool,
        work: impl FnOnce(&Path) -> Result<()>,
    ) -> Result<()> {
        let stage = Staged::begin(target)?;
        work(stage.path())?;
        stage.commit()
    }

    #[test]
    fn json_written_while_staging_names_the_final_folder() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let stage = Staged::begin(&out).unwrap();
        let input = stage.path().join("ct").join("head.nii.gz");
        let v = serde_json::json!({ "ct": input.display().to_string() });
        write_json(&stage.path().join("summary.json"), &v).unwrap();
        stage.commit().unwrap();
        let text = fs::read_to_string(out.join("summary.json")).unwrap();
        let want = out.join("ct").join("head.nii.gz").display().to_string();
        assert!(text.contains(&want), "{text}");
        assert!(!text.contains("maxillo-partial"), "{text}");
    }

    #[test]
    fn long_tokens_are_cut_and_lines_joined() {
        let long = "x".repeat(5000);
        let e = anyhow::anyhow!("deck.inp:3: bad field {long}\nsecond line");
        let p = paragraph(&e);
        assert!(p.len() < 200, "{p}");
        assert!(!p.contains('\n'));
        assert!(p.ends_with("... second line"), "{p}");
    }

    #[test]
    fn a_failed_run_leaves_nothing_and_a_good_one_replaces_the_old() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let r: Result<()> = staged(
            &out,
            |_| false,
            |d| {
                write_bytes(&d.join("a.csv"), b"1")?;
                bail!("failed")
            },
        );
        assert!(r.is_err());
        assert!(!out.exists());
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 0);
        staged(&out, |_| false, |d| write_bytes(&d.join("a.csv"), b"1")).unwrap();
        staged(&out, |_| false, |d| write_bytes(&d.join("b.csv"), b"2")).unwrap();
        assert!(!out.join("a.csv").exists() && out.join("b.csv").exists());
        let r: Result<()> = staged(
            &out,
            |_| false,
            |d| {
                write_bytes(&d.join("c.csv"), b"3")?;
                bail!("failed")
            },
        );
        assert!(r.is_err());
        assert!(out.join("b.csv").exists() && !out.join("c.csv").exists());
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_foreign_folder_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        fs::write(tmp.path().join("notes.txt"), "mine").unwrap();
        let err = Staged::begin(tmp.path()).unwrap_err();
        assert!(paragraph(&err).contains("did not write"));
        assert!(tmp.path().join("notes.txt").exists());
    }
}
