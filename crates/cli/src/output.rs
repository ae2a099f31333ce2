//! Output files, written so that a failed or interrupted command leaves nothing.
//!
//! - [`write_atomically`] / [`write_json`]: one file through the workspace's atomic
//!   writer (`wisemove_host::atomic`), missing parent folders created first.
//! - [`Outputs`]: the outputs of one command, each checked *before* the work starts
//!   (not a folder, its folder writable, not named twice), then written to a staged
//!   sibling (`.NAME.tmp-PID`) and renamed into place together by
//!   [`Outputs::commit`] once everything succeeded. Dropped without a commit (an
//!   error), the staged files and the folders created for them are removed.
//! - [`install_signal_cleanup`]: on SIGINT, SIGTERM or SIGHUP, every staged file
//!   not yet committed (and the library's own temporary file beside it) is removed
//!   before the process exits with code 130.
//! - [`JsonTarget`]: the one `--json` convention of every command: `--json FILE`
//!   writes FILE, `--json -` (or a bare `--json`) prints to stdout, and then the
//!   human-readable summary goes to stderr so stdout stays one JSON document.

use std::collections::HashSet;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

use anyhow::{bail, Context};
use wisemove_host::atomic::temporary_path;

/// Exit code after a signal interrupted the command (as a shell reports SIGINT).
pub const EXIT_INTERRUPTED: i32 = 130;

/// Paths to remove if a signal ends the process: staged files and folders.
static PENDING: Mutex<Vec<Pending>> = Mutex::new(Vec::new());

#[derive(Clone, Debug, PartialEq)]
enum Pending {
    /// A file and the library's temporary sibling of it.
    File(PathBuf),
    /// A staged folder (removed with its contents).
    Dir(PathBuf),
    /// A folder created for an output (removed if still empty).
    Created(PathBuf),
}

fn remove(p: &Pending) {
    match p {
        Pending::File(path) => {
            let _ = fs::remove_file(path);
            if let Some(tmp) = temporary_path(path) {
                let _ = fs::remove_file(tmp);
            }
        }
        Pending::Dir(path) => {
            let _ = fs::remove_dir_all(path);
        }
        Pending::Created(path) => {
            let _ = fs::remove_dir(path);
        }
    }
}

fn pending() -> std::sync::MutexGuard<'static, Vec<Pending>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Installs the handler that removes uncommitted outputs on SIGINT, SIGTERM or
/// SIGHUP and exits with [`EXIT_INTERRUPTED`]. Failing to install it is not an
/// error (the command still runs; only the clean-up after a signal is lost).
pub fn install_signal_cleanup() {
    let _ = ctrlc::set_handler(|| {
        // Files before the folders that hold them; twice, in case the working
        // thread renamed a temporary file between the two removals of a pair.
        for _ in 0..2 {
            let list = pending().clone();
            for p in list.iter().rev() {
                remove(p);
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        std::process::exit(EXIT_INTERRUPTED);
    });
}

/// Checks that `path` can be an output file: it is not a folder, it names a file,
/// and its nearest existing ancestor is a folder. Returns the folders that would
/// have to be created for it, outermost first.
fn check_file_path(path: &Path, what: &str) -> anyhow::Result<Vec<PathBuf>> {
    let shown = path.display();
    if path.as_os_str().is_empty() {
        bail!("{what}: the path is empty");
    }
    if path.is_dir() {
        bail!("{what} {shown}: is a folder, not a file");
    }
    if path.as_os_str().to_string_lossy().ends_with('/')
        || matches!(path.components().next_back(), Some(Component::ParentDir))
        || path.file_name().is_none()
    {
        bail!("{what} {shown}: names a folder, not a file");
    }
    let mut missing = Vec::new();
    let mut dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    while let Some(d) = dir {
        if d.exists() {
            if !d.is_dir() {
                bail!("{what} {shown}: {} is not a folder", d.display());
            }
            break;
        }
        missing.push(d.to_path_buf());
        dir = d.parent().filter(|p| !p.as_os_str().is_empty());
    }
    missing.reverse();
    Ok(missing)
}

/// Checks, before any work, that `path` can be written as an output file, without
/// leaving anything behind: the checks of [`Outputs::file`], then a probe file
/// created and removed beside it. Missing folders are not created.
pub fn check_writable(path: &Path, what: &str) -> anyhow::Result<()> {
    let missing = check_file_path(path, what)?;
    let probe_dir = match missing.first() {
        Some(first) => first.parent().map(Path::to_path_buf),
        None => path.parent().map(Path::to_path_buf),
    }
    .filter(|p| !p.as_os_str().is_empty())
    .unwrap_or_else(|| PathBuf::from("."));
    let probe = probe_dir.join(format!(".wisemove-probe-{}", std::process::id()));
    match fs::File::create(&probe) {
        Ok(_) => {
            let _ = fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(e).with_context(|| {
            format!(
                "{what} {}: cannot write in {}",
                path.display(),
                probe_dir.display()
            )
        }),
    }
}

/// Checks that `dir` can be an output folder (it is a folder or can be created in
/// a writable folder), without creating it.
pub fn check_dir_writable(dir: &Path, what: &str) -> anyhow::Result<()> {
    if dir.exists() && !dir.is_dir() {
        bail!("{what} {}: is a file, not a folder", dir.display());
    }
    let probe = if dir.is_dir() {
        dir.join(".wisemove-probe")
    } else {
        dir.join("probe")
    };
    check_writable(&probe, what)
        .with_context(|| format!("{what} {}: cannot write there", dir.display()))
}

/// The outputs of one command (see the module docs).
#[derive(Debug, Default)]
pub struct Outputs {
    /// (final path, staged path, is a folder).
    staged: Vec<(PathBuf, PathBuf, bool)>,
    /// Folders this command created, outermost first.
    created: Vec<PathBuf>,
    names: HashSet<PathBuf>,
    committed: bool,
}

impl Outputs {
    /// No outputs yet.
    pub fn new() -> Outputs {
        Outputs::default()
    }

    fn register(&mut self, p: Pending) {
        pending().push(p);
    }

    fn claim(&mut self, path: &Path, what: &str) -> anyhow::Result<()> {
        let key = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        if !self.names.insert(key) {
            bail!(
                "{what} {}: the same path is given for two outputs",
                path.display()
            );
        }
        Ok(())
    }

    fn create_parents(&mut self, missing: Vec<PathBuf>, what: &str) -> anyhow::Result<()> {
        for d in missing {
            fs::create_dir(&d)
                .with_context(|| format!("{what}: creating folder {}", d.display()))?;
            self.register(Pending::Created(d.clone()));
            self.created.push(d);
        }
        Ok(())
    }

    /// Registers the output file `path` (`what` names it in errors, e.g. `--gif`):
    /// checks it, creates its missing folders and an empty staged file beside it
    /// (which proves the folder writable), and returns the staged path to write to.
    pub fn file(&mut self, path: &Path, what: &str) -> anyhow::Result<PathBuf> {
        let missing = check_file_path(path, what)?;
        self.claim(path, what)?;
        self.create_parents(missing, what)?;
        let stage = temporary_path(path).context("an output path names no file")?;
        self.register(Pending::File(stage.clone()));
        fs::File::create(&stage).with_context(|| format!("{what} {}", path.display()))?;
        self.staged.push((path.to_path_buf(), stage.clone(), false));
        Ok(stage)
    }

    /// Registers the output folder `dir`: its files are written into a staged
    /// sibling folder (returned), moved into `dir` by [`Outputs::commit`].
    pub fn dir(&mut self, dir: &Path, what: &str) -> anyhow::Result<PathBuf> {
        if dir.exists() && !dir.is_dir() {
            bail!("{what} {}: is a file, not a folder", dir.display());
        }
        let as_file = dir.components().collect::<PathBuf>();
        let missing = if as_file.is_dir() {
            Vec::new()
        } else {
            check_file_path(&as_file, what)?
        };
        self.claim(dir, what)?;
        self.create_parents(missing, what)?;
        let stage = temporary_path(&as_file).context("an output path names no folder")?;
        self.register(Pending::Dir(stage.clone()));
        fs::create_dir(&stage).with_context(|| format!("{what} {}", dir.display()))?;
        self.staged.push((as_file, stage.clone(), true));
        Ok(stage)
    }

    /// Renames every staged output into place.
    pub fn commit(mut self) -> anyhow::Result<()> {
        for (path, stage, is_dir) in &self.staged {
            let context = || format!("writing {}", path.display());
            if !is_dir || !path.exists() {
                fs::rename(stage, path).with_context(context)?;
            } else {
                for entry in fs::read_dir(stage).with_context(context)? {
                    let entry = entry.with_context(context)?;
                    fs::rename(entry.path(), path.join(entry.file_name())).with_context(context)?;
                }
                fs::remove_dir(stage).with_context(context)?;
            }
        }
        self.committed = true;
        self.forget();
        Ok(())
    }

    fn forget(&self) {
        let mut list = pending();
        list.retain(|p| {
            !self.staged.iter().any(|(_, s, _)| match p {
                Pending::File(f) | Pending::Dir(f) => f == s,
                Pending::Created(_) => false,
            }) && !matches!(p, Pending::Created(d) if self.created.contains(d))
        });
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        for (_, stage, is_dir) in &self.staged {
            remove(&if *is_dir {
                Pending::Dir(stage.clone())
            } else {
                Pending::File(stage.clone())
            });
        }
        for d in self.created.iter().rev() {
            let _ = fs::remove_dir(d);
        }
        self.forget();
    }
}

/// Where `--json` sends its document.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum JsonTarget {
    /// Print it on stdout (`--json -` or a bare `--json`).
    Stdout,
    /// Write this file.
    File(PathBuf),
}

impl JsonTarget {
    /// The target of a `--json` argument (`-`: stdout).
    pub fn from_arg(arg: Option<&Path>) -> Option<JsonTarget> {
        arg.map(|p| {
            if p == Path::new("-") {
                JsonTarget::Stdout
            } else {
                JsonTarget::File(p.to_path_buf())
            }
        })
    }

    /// Checks a file target before the work starts.
    pub fn check(&self) -> anyhow::Result<()> {
        match self {
            JsonTarget::Stdout => Ok(()),
            JsonTarget::File(p) => check_writable(p, "--json"),
        }
    }

    /// Writes `value`: pretty JSON to the file (atomically), or one line on stdout.
    pub fn write(&self, value: &impl serde::Serialize) -> anyhow::Result<()> {
        match self {
            JsonTarget::Stdout => {
                println!("{}", serde_json::to_string(value)?);
                Ok(())
            }
            JsonTarget::File(p) => {
                write_json(p, value)?;
                eprintln!("wrote {}", p.display());
                Ok(())
            }
        }
    }
}

/// The stream for the human-readable summary: stdout, or stderr when the JSON
/// document goes to stdout.
pub fn summary_stream(json: Option<&JsonTarget>) -> Box<dyn Write> {
    if json == Some(&JsonTarget::Stdout) {
        Box::new(std::io::stderr())
    } else {
        Box::new(std::io::stdout())
    }
}

/// Writes `path` with `write`, atomically, through the workspace's one writer
/// ([`wisemove_host::atomic::write_with`]: temporary sibling, fsync, rename, fsync
/// of the folder); missing parent folders are created first. The temporary file is
/// registered for the signal clean-up while it exists.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<fs::File>) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    let context = || format!("writing {}", path.display());
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).with_context(context)?;
    }
    let tmp = temporary_path(path).with_context(context)?;
    let guard = Pending::File(tmp);
    pending().push(guard.clone());
    let done = wisemove_host::atomic::write_with(path, |e| e, write).with_context(context);
    pending().retain(|p| p != &guard);
    done
}

/// Writes `value` as pretty JSON and a newline ([`wisemove_host::json::pretty`]) to
/// `path`, atomically.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    let text = wisemove_host::json::pretty(value)?;
    write_atomically(path, |out| out.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_are_created_and_a_failed_write_leaves_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("a/b/out.json");
        write_json(&path, &serde_json::json!({"x": 1})).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "{\n  \"x\": 1\n}\n");
        let failed = tmp.path().join("failed.json");
        let err = write_atomically(&failed, |out| {
            out.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(format!("{err:#}").contains("failed.json"), "{err:#}");
        assert_eq!(
            fs::read_dir(tmp.path()).unwrap().count(),
            1,
            "only a/ remains"
        );
    }

    #[test]
    fn outputs_are_checked_first_and_removed_without_a_commit() {
        let tmp = tempfile::tempdir().unwrap();
        let file = tmp.path().join("plain.txt");
        fs::write(&file, "x").unwrap();
        let mut outs = Outputs::new();
        assert!(outs.file(tmp.path(), "--gif").is_err(), "a folder");
        assert!(
            outs.file(&file.join("x.gif"), "--gif").is_err(),
            "under a file"
        );
        let staged = outs
            .file(&tmp.path().join("new/dir/a.gif"), "--gif")
            .unwrap();
        assert!(staged.exists());
        assert!(outs
            .file(&tmp.path().join("new/dir/a.gif"), "--html")
            .is_err());
        let frames = outs.dir(&tmp.path().join("frames"), "--png-dir").unwrap();
        fs::write(frames.join("f.png"), "png").unwrap();
        drop(outs);
        let left: Vec<_> = fs::read_dir(tmp.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "only plain.txt: {left:?}");

        let mut outs = Outputs::new();
        let a = outs.file(&tmp.path().join("a.json"), "--trace").unwrap();
        fs::write(&a, "done").unwrap();
        let d = outs.dir(&tmp.path().join("frames"), "--png-dir").unwrap();
        fs::write(d.join("f.png"), "png").unwrap();
        outs.commit().unwrap();
        assert_eq!(
            fs::read_to_string(tmp.path().join("a.json")).unwrap(),
            "done"
        );
        assert!(tmp.path().join("frames/f.png").exists());
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 3);
        assert!(!pending().iter().any(|p| match p {
            Pending::File(f) | Pending::Dir(f) | Pending::Created(f) => f.starts_with(tmp.path()),
        }));
    }

    #[test]
    fn check_writable_leaves_nothing_and_refuses_folders() {
        let tmp = tempfile::tempdir().unwrap();
        check_writable(&tmp.path().join("x/y/out.json"), "--json").unwrap();
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 0);
        let err = check_writable(tmp.path(), "--json").unwrap_err();
        assert!(err.to_string().contains("is a folder"), "{err}");
        assert!(check_writable(Path::new("/proc/wisemove-out.json"), "--json").is_err());
        assert_eq!(
            JsonTarget::from_arg(Some(Path::new("-"))),
            Some(JsonTarget::Stdout)
        );
    }
}
