//! JSON files: the one reader ([`read`]), the one writer ([`write_pretty`], pretty
//! JSON and a newline, through [`crate::atomic`], so a crash leaves the old file or
//! the new one), the writer of a document already serialised ([`write_text`], the
//! Python sweep's files), and the one check that a document of named fields is a
//! JSON object ([`from_object_str`]: serde would read an array positionally), and
//! the one deep merge of overrides into a document ([`merge`]).
//!
//! Errors name the file. The folder of a written file must exist (as for
//! [`crate::atomic`]: creating folders is the caller's choice).

use std::io;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::atomic::{self, WriteError};

/// A JSON file that could not be read: shown as `PATH: ERROR`.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The file is not JSON of the type wanted.
    #[error("{path}: {source}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// serde's error.
        source: serde_json::Error,
    },
}

/// Why a text is not the JSON object wanted.
#[derive(Debug, thiserror::Error)]
pub enum ObjectError {
    /// The document is not a JSON object (it does not start with `{`). Callers
    /// usually replace this message with one saying what the object is.
    #[error("the JSON must be an object")]
    NotAnObject,
    /// The object does not parse as the type wanted.
    #[error(transparent)]
    Parse(#[from] serde_json::Error),
}

/// Reads the JSON file `path` as a `T`.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<T, ReadError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| ReadError::Parse {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses `text`, which must be a JSON object (leading whitespace allowed), as a
/// `T`. Only an object names its fields: serde would read an array into a struct
/// positionally, past its unknown-field check.
pub fn from_object_str<T: DeserializeOwned>(text: &str) -> Result<T, ObjectError> {
    if !text.trim_start().starts_with('{') {
        return Err(ObjectError::NotAnObject);
    }
    Ok(serde_json::from_str(text)?)
}

/// `value` as the files hold it: pretty JSON (two-space indent) and a newline.
pub fn pretty(value: &impl Serialize) -> serde_json::Result<String> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    Ok(text)
}

/// Writes `value` to `path` as [`pretty`] JSON, atomically; a value that cannot be
/// serialised is an error of kind `Other` and leaves `path` as it was.
pub fn write_pretty(path: &Path, value: &impl Serialize) -> Result<(), WriteError> {
    let text = pretty(value).map_err(|e| WriteError {
        path: path.to_path_buf(),
        source: io::Error::other(e),
    })?;
    atomic::write_bytes(path, text.as_bytes()).map_err(WriteError::at(path))
}

/// Writes `text`, one JSON document serialised by the caller, to `path` as it is,
/// atomically; a text that is not JSON is an error of kind `InvalidData` and leaves
/// `path` as it was.
pub fn write_text(path: &Path, text: &str) -> Result<(), WriteError> {
    serde_json::from_str::<serde::de::IgnoredAny>(text).map_err(|e| WriteError {
        path: path.to_path_buf(),
        source: io::Error::new(io::ErrorKind::InvalidData, format!("not JSON: {e}")),
    })?;
    atomic::write_bytes(path, text.as_bytes()).map_err(WriteError::at(path))
}

/// Writes `overrides` over `base`: objects merge key by key, recursively; anything
/// else (numbers, strings, lists, an object over a non-object) replaces whole. A
/// key `base` lacks is added, for serde to accept or refuse by name. Scenario
/// files, learner settings and Python's keyword overrides all merge through this.
pub fn merge(base: &mut serde_json::Value, overrides: serde_json::Value) {
    match (base, overrides) {
        (serde_json::Value::Object(b), serde_json::Value::Object(o)) => {
            for (key, value) in o {
                match b.get_mut(&key) {
                    Some(slot) => merge(slot, value),
                    None => {
                        b.insert(key, value);
                    }
                }
            }
        }
        (slot, value) => *slot = value,
    }
}

/// What `value` changes over `base`: the inverse of [`merge`], so that merging the
/// result over `base` gives `value` back. Objects keep only the keys whose values
/// differ (recursively, and keys `base` lacks); anything else that differs is kept
/// whole. `None` when nothing differs.
pub fn diff(base: &serde_json::Value, value: &serde_json::Value) -> Option<serde_json::Value> {
    match (base, value) {
        (serde_json::Value::Object(b), serde_json::Value::Object(v)) => {
            let changed: serde_json::Map<String, serde_json::Value> = v
                .iter()
                .filter_map(|(key, item)| match b.get(key) {
                    Some(old) => diff(old, item).map(|d| (key.clone(), d)),
                    None => Some((key.clone(), item.clone())),
                })
                .collect();
            (!changed.is_empty()).then_some(serde_json::Value::Object(changed))
        }
        (b, v) if b == v => None,
        (_, v) => Some(v.clone()),
    }
}

/// The dotted path (`train.steps`) of the first place where `a` and `b` differ,
/// objects compared key by key (`a`'s keys first, then those only `b` has; a key
/// one lacks counts as `null`); `None` when they are equal. The empty path: they
/// differ at the top.
pub fn first_difference(a: &serde_json::Value, b: &serde_json::Value) -> Option<String> {
    use serde_json::Value::{Null, Object};
    match (a, b) {
        (Object(x), Object(y)) => x
            .keys()
            .chain(y.keys().filter(|k| !x.contains_key(*k)))
            .find_map(|key| {
                let inner =
                    first_difference(x.get(key).unwrap_or(&Null), y.get(key).unwrap_or(&Null))?;
                Some(if inner.is_empty() {
                    key.clone()
                } else {
                    format!("{key}.{inner}")
                })
            }),
        _ => (a != b).then(String::new),
    }
}

/// The value at the dotted `path` of `doc` (`null` where a key is missing).
pub fn value_at<'a>(doc: &'a serde_json::Value, path: &str) -> &'a serde_json::Value {
    path.split('.')
        .filter(|part| !part.is_empty())
        .fold(doc, |v, part| {
            v.get(part).unwrap_or(&serde_json::Value::Null)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merge_writes_objects_key_by_key_and_replaces_everything_else_whole() {
        let mut base = serde_json::json!({
            "traffic": {"max_others": 6, "rates": [0.1, 0.2]},
            "dt": 0.1,
            "name": "a"
        });
        merge(
            &mut base,
            serde_json::json!({
                "traffic": {"max_others": 2, "rates": [0.5], "new": true},
                "name": {"nested": 1}
            }),
        );
        assert_eq!(
            base,
            serde_json::json!({
                "traffic": {"max_others": 2, "rates": [0.5], "new": true},
                "dt": 0.1,
                "name": {"nested": 1}
            })
        );
    }
    use std::collections::BTreeMap;

    #[test]
    fn only_an_object_is_read_as_an_object() {
        let m: BTreeMap<String, u32> = from_object_str(" \n{\"a\": 1}").unwrap();
        assert_eq!(m["a"], 1);
        let err = from_object_str::<(u32, u32)>("[1, 2]").unwrap_err();
        assert!(matches!(err, ObjectError::NotAnObject), "{err}");
        assert_eq!(err.to_string(), "the JSON must be an object");
        let err = from_object_str::<BTreeMap<String, u32>>("{\"a\": true}").unwrap_err();
        assert!(matches!(err, ObjectError::Parse(_)), "{err}");
    }

    #[test]
    fn written_files_are_pretty_with_a_newline_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_pretty(&path, &serde_json::json!({"x": [1, 2]})).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "{\n  \"x\": [\n    1,\n    2\n  ]\n}\n"
        );
        let back: serde_json::Value = read(&path).unwrap();
        assert_eq!(back["x"][1], 2);
    }

    #[test]
    fn errors_name_the_file_and_a_refused_text_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        let err = read::<serde_json::Value>(&path).unwrap_err();
        assert!(matches!(err, ReadError::Io { .. }));
        assert!(err.to_string().starts_with(&path.display().to_string()));
        write_text(&path, "[1]\n").unwrap();
        let err = write_text(&path, "{\"half\": ").unwrap_err();
        assert_eq!(err.source.kind(), io::ErrorKind::InvalidData);
        assert!(err.to_string().contains("out.json: not JSON"), "{err}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "[1]\n");
        std::fs::write(&path, "not json").unwrap();
        let err = read::<serde_json::Value>(&path).unwrap_err();
        assert!(matches!(err, ReadError::Parse { .. }), "{err}");
        let err = write_pretty(&dir.path().join("no/such.json"), &1).unwrap_err();
        assert!(err.path.ends_with("no/such.json"), "{err}");
    }

    #[test]
    fn diff_keeps_what_differs_and_merging_it_back_restores_the_value() {
        let base = serde_json::json!({
            "traffic": {"max_others": 6, "rates": [0.1, 0.2]},
            "dt": 0.1,
            "name": "a"
        });
        let value = serde_json::json!({
            "traffic": {"max_others": 6, "rates": [0.1, 0.3], "new": true},
            "dt": 0.1,
            "name": {"nested": 1}
        });
        let d = diff(&base, &value).unwrap();
        assert_eq!(
            d,
            serde_json::json!({"traffic": {"rates": [0.1, 0.3], "new": true}, "name": {"nested": 1}})
        );
        let mut back = base.clone();
        merge(&mut back, d);
        assert_eq!(back, value);
        assert_eq!(diff(&base, &base), None);
    }

    #[test]
    fn the_first_difference_is_named_by_its_dotted_path() {
        let a = serde_json::json!({"seed": 0, "train": {"steps": 300, "options": ["Stop"]}});
        let mut b = a.clone();
        assert_eq!(first_difference(&a, &b), None);
        b["train"]["steps"] = 400.into();
        assert_eq!(first_difference(&a, &b).as_deref(), Some("train.steps"));
        assert_eq!(value_at(&b, "train.steps"), &serde_json::json!(400));
        b["extra"] = true.into();
        b["train"]["steps"] = 300.into();
        assert_eq!(first_difference(&a, &b).as_deref(), Some("extra"));
        assert_eq!(value_at(&a, "extra"), &serde_json::Value::Null);
        assert_eq!(
            first_difference(&serde_json::json!(1), &serde_json::json!(2)).as_deref(),
            Some("")
        );
    }
}
