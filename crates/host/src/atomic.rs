//! The one atomic file writer of the workspace: a file is written to a temporary
//! sibling (`.NAME.tmp-PID`, in the same folder so that the rename stays on one file
//! system), flushed and fsynced, renamed over the target, and the folder is fsynced
//! so that the rename itself is durable. The folder must exist (a missing one is an
//! error naming the path: creating folders is the caller's choice, e.g. the command
//! line's outputs). After a crash or a kill at any moment the target is either the old file or the
//! new one, never a torn one; on an error the temporary file is removed and the
//! target is left as it was.
//!
//! The renderer's outputs, the command line's outputs, the JSON files of
//! [`crate::json`] and the training runs' checkpoints, metrics and policy files all
//! go through [`write_with`].

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary sibling through which `path` is written: `.NAME.tmp-PID` in the
/// same folder; `None` when `path` names no file. A caller that must clean up after
/// an interrupted process (a signal handler) removes this path.
pub fn temporary_path(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    Some(path.with_file_name(tmp_name))
}

/// The folder that holds `path` (`.` for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes `path` atomically (see the module docs): `write` fills the temporary
/// file; an I/O error of the writer itself becomes the caller's error through
/// `io_error`. On any error the temporary file is removed and `path` is unchanged.
pub fn write_with<E>(
    path: &Path,
    io_error: impl Fn(io::Error) -> E,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), E>,
) -> Result<(), E> {
    let tmp =
        temporary_path(path).ok_or_else(|| io_error(io::Error::other("the path names no file")))?;
    let folder = folder_of(path);
    let result = (|| {
        let mut out = BufWriter::new(File::create(&tmp).map_err(&io_error)?);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| io_error(e.into_error()))?;
        file.sync_all().map_err(&io_error)?;
        fs::rename(&tmp, path).map_err(&io_error)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
        return result;
    }
    File::open(folder)
        .and_then(|d| d.sync_all())
        .map_err(io_error)
}

/// Writes `bytes` to `path` atomically (see [`write_with`]).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_with(path, |e| e, |out| out.write_all(bytes))
}

/// A file that could not be written: the file and the I/O error, shown as
/// `PATH: ERROR`.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct WriteError {
    /// The file (or the folder that could not be created for it).
    pub path: PathBuf,
    /// The I/O error.
    pub source: io::Error,
}

impl WriteError {
    /// The conversion of an I/O error about `path` into a [`WriteError`], for
    /// `map_err`.
    pub fn at(path: &Path) -> impl Fn(io::Error) -> WriteError + '_ {
        move |source| WriteError {
            path: path.to_path_buf(),
            source,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_through_a_sibling_and_replaces_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        write_bytes(&path, b"one").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"one");
        write_bytes(&path, b"two").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(path.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out.txt")]);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        write_bytes(&path, b"old").unwrap();
        let err = write_with(
            &path,
            |e| e.to_string(),
            |out| {
                out.write_all(b"half").map_err(|e| e.to_string())?;
                Err("disk full".to_string())
            },
        )
        .unwrap_err();
        assert_eq!(err, "disk full");
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert!(!temporary_path(&path).unwrap().exists());
    }

    #[test]
    fn a_missing_folder_is_an_error_and_nothing_is_created() {
        let dir = tempfile::tempdir().unwrap();
        assert!(write_bytes(&dir.path().join("no/such/out.txt"), b"x").is_err());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_path_naming_no_file_is_an_error() {
        assert!(write_bytes(Path::new(".."), b"x").is_err());
        assert!(write_bytes(Path::new(""), b"x").is_err());
    }
}
