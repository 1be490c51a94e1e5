//! A dataset's folder: `dataset.json`, a folder per split with each
//! sample's files and (after a merge) its `metadata.jsonl`, and
//! `.rainforge/records/NNNNNN.json`, a sample's metadata row written
//! (atomically) after all its files. A sample is complete when its record
//! is there and names files of the sizes it recorded; a run skips complete
//! samples, a merge joins the records, a verify re-checks every file.

use rainforge_presets::fsutil::write_atomic;
use serde_json::Value;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a folder's files could not be read or written; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    #[error("{}: cannot read: {error}", path.display())]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}: cannot write: {error}", path.display())]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}: {message}", path.display())]
    Parse { path: PathBuf, message: String },
}

/// Whether `name` may name a split's folder: letters, digits, `-`, `_`.
pub fn is_plain(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// Lower-case hexadecimal of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 of `bytes`, in hexadecimal.
pub fn sha256(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Where sample `id`'s record is.
pub fn record_path(out: &Path, id: u64) -> PathBuf {
    out.join(".rainforge")
        .join("records")
        .join(format!("{id:06}.json"))
}

/// A sample's record, where it is written and reads.
pub fn record(out: &Path, id: u64) -> Option<Value> {
    let text = std::fs::read_to_string(record_path(out, id)).ok()?;
    serde_json::from_str(&text).ok()
}

/// The files a record names: (path, bytes, sha256).
pub fn recorded_files(out: &Path, row: &Value) -> Vec<(PathBuf, u64, String)> {
    let split = row["split"].as_str().unwrap_or_default();
    row["files"]
        .as_object()
        .into_iter()
        .flatten()
        .map(|(_, f)| {
            (
                out.join(split).join(f["path"].as_str().unwrap_or_default()),
                f["bytes"].as_u64().unwrap_or(u64::MAX),
                f["sha256"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect()
}

/// Whether sample `id` is complete: its record, and the files it names
/// at the sizes it recorded.
pub fn complete(out: &Path, id: u64) -> bool {
    let Some(row) = record(out, id) else {
        return false;
    };
    is_plain(row["split"].as_str().unwrap_or_default())
        && recorded_files(out, &row)
            .iter()
            .all(|(p, bytes, _)| std::fs::metadata(p).is_ok_and(|m| m.len() == *bytes))
}

/// The folder's `dataset.json`.
pub fn dataset_json(out: &Path) -> Result<Value, FolderError> {
    let path = out.join("dataset.json");
    let text = std::fs::read_to_string(&path).map_err(|error| FolderError::Read {
        path: path.clone(),
        error,
    })?;
    serde_json::from_str(&text).map_err(|e| FolderError::Parse {
        path,
        message: e.to_string(),
    })
}

/// Writes sample `id`'s files (name, bytes) into `split`'s folder, then its
/// record `row`; on a failure the files written are removed again.
pub fn write_sample(
    out: &Path,
    split: &str,
    id: u64,
    files: &[(String, Vec<u8>)],
    row: &Value,
) -> Result<(), FolderError> {
    let dir = out.join(split);
    let mut written = Vec::new();
    let fail = |written: &[PathBuf], path: &Path, error: std::io::Error| {
        for p in written {
            let _ = std::fs::remove_file(p);
        }
        FolderError::Write {
            path: path.to_path_buf(),
            error,
        }
    };
    for (name, bytes) in files {
        let path = dir.join(name);
        write_atomic(&path, bytes).map_err(|e| fail(&written, &path, e))?;
        written.push(path);
    }
    let record = record_path(out, id);
    let text = serde_json::to_string(row).expect("a row serialises") + "\n";
    write_atomic(&record, text.as_bytes()).map_err(|e| fail(&written, &record, e))
}

/// What a merge found: the samples it looked for, the complete ones per
/// split, the ids missing.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    pub samples: u64,
    pub counts: BTreeMap<String, usize>,
    pub missing: Vec<u64>,
    /// The columns whose type differs between splits as a table reader
    /// infers it (a split none of whose samples has a car holds `cars: []`
    /// in every row), each as `column: split type, split type`.
    pub differing: Vec<String>,
}

/// The columns of the splits' rows (JSON text) whose table types differ
/// between splits ([`super::columns::table_type`], unified over a split).
fn differing_columns(rows: &BTreeMap<String, Vec<String>>) -> Vec<String> {
    use super::columns::{table_type, unify};
    let mut types: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    for (split, lines) in rows.iter().filter(|(_, l)| !l.is_empty()) {
        for line in lines {
            let Ok(Value::Object(row)) = serde_json::from_str::<Value>(line) else {
                continue;
            };
            for (column, v) in row {
                let t = table_type(&v);
                let at = types.entry(column).or_default();
                let merged = match at.get(split) {
                    Some(old) => unify(old, &t).unwrap_or_else(|| format!("{old} | {t}")),
                    None => t,
                };
                at.insert(split.clone(), merged);
            }
        }
    }
    types
        .into_iter()
        .filter(|(_, by_split)| {
            let mut ts = by_split.values();
            let first = ts.next();
            ts.any(|t| Some(t) != first)
        })
        .map(|(column, by_split)| {
            let each: Vec<String> = by_split.iter().map(|(s, t)| format!("{s} {t}")).collect();
            format!("{column}: {}", each.join(", "))
        })
        .collect()
}

/// Joins the records of the first `samples` ids (the dataset's count where
/// none is given) into `metadata.jsonl` per split, sorted by id, where none
/// is missing; where any is, the `metadata.jsonl` there is stays as it
/// was (an index is only written whole).
pub fn merge(out: &Path, samples: Option<u64>) -> Result<Merged, FolderError> {
    let doc = dataset_json(out)?;
    let samples = samples.unwrap_or(doc["spec"]["samples"].as_u64().unwrap_or(0));
    let splits: Vec<String> = doc["spec"]["splits"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|s| s["name"].as_str().map(String::from))
        .filter(|s| is_plain(s))
        .collect();
    let mut rows: BTreeMap<String, Vec<String>> =
        splits.iter().map(|s| (s.clone(), Vec::new())).collect();
    let mut missing = Vec::new();
    for id in 0..samples {
        match record(out, id).filter(|_| complete(out, id)) {
            Some(row) => {
                let split = row["split"].as_str().unwrap_or_default().to_string();
                rows.entry(split)
                    .or_default()
                    .push(serde_json::to_string(&row).expect("a row serialises"));
            }
            None => missing.push(id),
        }
    }
    for (split, lines) in rows.iter().filter(|_| missing.is_empty()) {
        if lines.is_empty() && !out.join(split).exists() {
            continue;
        }
        let path = out.join(split).join("metadata.jsonl");
        let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
        write_atomic(&path, text.as_bytes()).map_err(|error| FolderError::Write { path, error })?;
    }
    Ok(Merged {
        samples,
        counts: rows.iter().map(|(s, l)| (s.clone(), l.len())).collect(),
        missing,
        differing: differing_columns(&rows),
    })
}

/// What a verify found: the files it checked, of how many samples, and
/// each missing or changed one.
#[derive(Debug, Clone, PartialEq)]
pub struct Verified {
    pub files: usize,
    pub samples: u64,
    pub problems: Vec<String>,
}

/// Re-checks every recorded file's size and hash.
pub fn verify(out: &Path) -> Result<Verified, FolderError> {
    let doc = dataset_json(out)?;
    let samples = doc["spec"]["samples"].as_u64().unwrap_or(0);
    let mut problems = Vec::new();
    let mut files = 0;
    for id in 0..samples {
        let Some(row) = record(out, id) else {
            problems.push(format!("sample {id}: missing"));
            continue;
        };
        for (path, bytes, sha) in recorded_files(out, &row) {
            files += 1;
            match std::fs::read(&path) {
                Err(_) => problems.push(format!("{}: missing", path.display())),
                Ok(b) if b.len() as u64 != bytes => problems.push(format!(
                    "{}: changed ({} bytes, recorded {bytes})",
                    path.display(),
                    b.len()
                )),
                Ok(b) if sha256(&b) != sha => {
                    problems.push(format!("{}: changed (its hash differs)", path.display()))
                }
                Ok(_) => {}
            }
        }
    }
    Ok(Verified {
        files,
        samples,
        problems,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder of `n` samples in split `train`, each with one file.
    fn folder(n: u64) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        let doc = serde_json::json!({"spec": {"samples": n, "splits": [{"name": "train"}]}});
        std::fs::write(dir.path().join("dataset.json"), doc.to_string()).unwrap();
        for id in 0..n {
            let name = format!("{id:06}.png");
            let bytes = vec![id as u8; 10];
            let row = serde_json::json!({
                "id": id, "split": "train",
                "files": {"rainy": {"path": name, "bytes": 10, "sha256": sha256(&bytes)}},
            });
            write_sample(dir.path(), "train", id, &[(name, bytes)], &row).unwrap();
        }
        dir
    }

    #[test]
    fn a_merge_writes_the_index_whole_or_not_at_all() {
        let dir = folder(3);
        let m = merge(dir.path(), None).unwrap();
        assert!(m.missing.is_empty() && m.counts["train"] == 3);
        let index = dir.path().join("train/metadata.jsonl");
        let before = std::fs::read(&index).unwrap();
        assert_eq!(String::from_utf8_lossy(&before).lines().count(), 3);
        std::fs::remove_file(record_path(dir.path(), 1)).unwrap();
        let m = merge(dir.path(), None).unwrap();
        assert_eq!(m.missing, vec![1]);
        assert_eq!(
            std::fs::read(&index).unwrap(),
            before,
            "the index was rewritten"
        );
    }

    #[test]
    fn a_column_typed_differently_in_two_splits_is_named() {
        let row = |cars: &str| format!(r#"{{"id": 1, "cars": {cars}, "rate": 2.5}}"#);
        let rows: BTreeMap<String, Vec<String>> = [
            ("train".to_string(), vec![row(r#"[{"id": 0}]"#), row("[]")]),
            ("validation".to_string(), vec![row("[]")]),
        ]
        .into_iter()
        .collect();
        let d = differing_columns(&rows);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(
            d[0].starts_with("cars: train list<struct<id: int>>, validation list<null>"),
            "{d:?}"
        );
        let same: BTreeMap<String, Vec<String>> = [
            ("train".to_string(), vec![row("[]")]),
            ("test".to_string(), vec![row("[]")]),
        ]
        .into_iter()
        .collect();
        assert!(differing_columns(&same).is_empty());
    }

    #[test]
    fn verify_names_what_changed_and_what_is_missing() {
        let dir = folder(2);
        assert!(verify(dir.path()).unwrap().problems.is_empty());
        let f = dir.path().join("train/000000.png");
        std::fs::write(&f, vec![9u8; 10]).unwrap();
        std::fs::remove_file(dir.path().join("train/000001.png")).unwrap();
        let v = verify(dir.path()).unwrap();
        assert_eq!(v.files, 2);
        assert!(
            v.problems[0].ends_with("000000.png: changed (its hash differs)"),
            "{v:?}"
        );
        assert!(v.problems[1].ends_with("000001.png: missing"), "{v:?}");
        assert!(!complete(dir.path(), 1) && complete(dir.path(), 0));
    }
}
