//! Output files: written through a temporary file in the same folder and a rename,
//! so a failed or interrupted write never leaves a partial file; missing parent
//! folders are created.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;

/// Writes `path` with `write`, atomically (temporary file, fsync, rename).
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<fs::File>) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    let context = || format!("writing {}", path.display());
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).with_context(context)?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let result = (|| {
        let mut out = BufWriter::new(fs::File::create(&tmp)?);
        write(&mut out)?;
        out.into_inner().map_err(|e| e.into_error())?.sync_all()
    })();
    match result {
        Ok(()) => fs::rename(&tmp, path).with_context(context),
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(e).with_context(context)
        }
    }
}

/// Writes `value` as pretty JSON and a newline to `path`, atomically.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    write_atomically(path, |out| {
        out.write_all(text.as_bytes())?;
        out.write_all(b"\n")
    })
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
}
