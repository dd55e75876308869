//! The content-addressed cache: `results/cache/<stage>/<key>/{out/, manifest.json}`.
//!
//! Invariants: a stage writes only into a scratch folder `results/cache/<stage>/.scratch-<key>-*`
//! while holding the key's lock; the manifest is written last into the scratch folder, then the
//! folder is renamed into place. An entry counts as a hit only if its manifest parses and names
//! its key, so a crash never leaves a hit with partial output.

use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::EngineError;
use super::key::KeyPreimage;
use super::lock::KeyLock;
use super::stage::Summary;

/// The action record of a committed cache entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The entry's key.
    pub key: String,
    /// What the key hashes.
    pub preimage: KeyPreimage,
    /// The instance id that computed it.
    pub instance: String,
    /// The experiment that computed it.
    pub experiment: String,
    /// Start time, seconds since the Unix epoch.
    pub started_unix_s: f64,
    /// Wall time of the stage's `run`.
    pub duration_s: f64,
    /// Output file (relative to `out/`) -> blake3 hex.
    pub outputs: BTreeMap<String, String>,
    /// The stage's summary.
    pub summary: Summary,
    /// `git rev-parse HEAD` of the working directory, if any.
    pub git_rev: Option<String>,
    /// Whether tracked files had uncommitted changes.
    pub git_dirty: Option<bool>,
    /// Host name.
    pub host: String,
    /// The command line of the run.
    pub command_line: Vec<String>,
}

/// The results folder (`results/` by default).
#[derive(Debug, Clone)]
pub struct Store {
    root: PathBuf,
}

impl Store {
    /// A store rooted at `root`; nothing is created until something is written.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// The results folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `results/cache`.
    pub fn cache_dir(&self) -> PathBuf {
        self.root.join("cache")
    }

    /// The committed entry folder of a key.
    pub fn entry_dir(&self, stage: &str, key: &str) -> PathBuf {
        self.cache_dir().join(stage).join(key)
    }

    /// The committed outputs of a key.
    pub fn out_dir(&self, stage: &str, key: &str) -> PathBuf {
        self.entry_dir(stage, key).join("out")
    }

    /// The lock file of a key.
    pub fn lock_path(&self, stage: &str, key: &str) -> PathBuf {
        self.cache_dir().join(stage).join(format!(".lock-{key}"))
    }

    /// The manifest of a committed entry, or `None` when absent or not a valid commit.
    pub fn manifest(&self, stage: &str, key: &str) -> Option<Manifest> {
        let text = fs::read_to_string(self.entry_dir(stage, key).join("manifest.json")).ok()?;
        let m: Manifest = serde_json::from_str(&text).ok()?;
        (m.key == key).then_some(m)
    }

    /// True when the key has a committed entry.
    pub fn is_committed(&self, stage: &str, key: &str) -> bool {
        self.manifest(stage, key).is_some()
    }

    /// Removes every scratch folder of this key. Call only while holding the key's lock.
    pub fn clear_scratch(&self, stage: &str, key: &str) -> Result<(), EngineError> {
        let dir = self.cache_dir().join(stage);
        let prefix = format!(".scratch-{key}-");
        let Ok(entries) = fs::read_dir(&dir) else {
            return Ok(());
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with(&prefix) || name.starts_with(&format!(".trash-{key}-")) {
                fs::remove_dir_all(e.path())
                    .map_err(EngineError::io("removing stale scratch", e.path()))?;
            }
        }
        Ok(())
    }

    /// Removes scratch folders left by dead runs: those whose key lock nobody holds.
    /// Returns how many were removed.
    pub fn sweep_stale_scratch(&self) -> Result<usize, EngineError> {
        let mut removed = 0;
        let Ok(stages) = fs::read_dir(self.cache_dir()) else {
            return Ok(0);
        };
        for s in stages.flatten() {
            if !s.path().is_dir() {
                continue;
            }
            let stage = s.file_name().to_string_lossy().into_owned();
            let Ok(entries) = fs::read_dir(s.path()) else {
                continue;
            };
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                let Some(rest) = name
                    .strip_prefix(".scratch-")
                    .or_else(|| name.strip_prefix(".trash-"))
                else {
                    continue;
                };
                let Some(key) = rest.split('-').next() else {
                    continue;
                };
                if let Some(_lock) = KeyLock::try_acquire(&self.lock_path(&stage, key))? {
                    if e.path().exists() {
                        fs::remove_dir_all(e.path())
                            .map_err(EngineError::io("removing stale scratch", e.path()))?;
                        removed += 1;
                    }
                }
            }
        }
        Ok(removed)
    }

    /// A fresh, empty scratch folder for a key (with an empty `out/` inside).
    pub fn new_scratch(&self, stage: &str, key: &str) -> Result<PathBuf, EngineError> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let dir = self
            .cache_dir()
            .join(stage)
            .join(format!(".scratch-{key}-{}-{nanos}", std::process::id()));
        fs::create_dir_all(dir.join("out"))
            .map_err(EngineError::io("creating scratch folder", &dir))?;
        Ok(dir)
    }

    /// Commits a scratch folder: writes the manifest last (fsynced), then renames the folder to
    /// the entry. An existing entry (a `--force` recompute) is moved aside first.
    pub fn commit(&self, scratch: &Path, manifest: &Manifest) -> Result<PathBuf, EngineError> {
        let stage = &manifest.preimage.stage;
        let path = scratch.join("manifest.json");
        let text = serde_json::to_string_pretty(manifest).map_err(|e| EngineError::Encode {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let mut f = fs::File::create(&path).map_err(EngineError::io("writing manifest", &path))?;
        f.write_all(text.as_bytes())
            .map_err(EngineError::io("writing manifest", &path))?;
        f.sync_all()
            .map_err(EngineError::io("syncing manifest", &path))?;
        drop(f);
        let entry = self.entry_dir(stage, &manifest.key);
        if entry.exists() {
            let trash = self.cache_dir().join(stage).join(format!(
                ".trash-{}-{}",
                manifest.key,
                std::process::id()
            ));
            fs::rename(&entry, &trash)
                .map_err(EngineError::io("moving old entry aside", &entry))?;
            fs::rename(scratch, &entry).map_err(EngineError::io("committing", &entry))?;
            fs::remove_dir_all(&trash).map_err(EngineError::io("removing old entry", &trash))?;
        } else {
            fs::rename(scratch, &entry).map_err(EngineError::io("committing", &entry))?;
        }
        if let Ok(d) = fs::File::open(entry.parent().unwrap_or(&entry)) {
            let _ = d.sync_all();
        }
        Ok(entry)
    }

    /// Every committed or broken entry folder: (stage, key, path).
    pub fn entries(&self) -> Vec<(String, String, PathBuf)> {
        let mut out = Vec::new();
        let Ok(stages) = fs::read_dir(self.cache_dir()) else {
            return out;
        };
        for s in stages.flatten() {
            let stage = s.file_name().to_string_lossy().into_owned();
            if stage == "index" || stage.starts_with('.') || !s.path().is_dir() {
                continue;
            }
            let Ok(entries) = fs::read_dir(s.path()) else {
                continue;
            };
            for e in entries.flatten() {
                let key = e.file_name().to_string_lossy().into_owned();
                if !key.starts_with('.') && e.path().is_dir() {
                    out.push((stage.clone(), key, e.path()));
                }
            }
        }
        out.sort();
        out
    }
}

/// blake3 of every file under `dir`, by `/`-separated relative path.
pub fn digest_tree(dir: &Path) -> Result<BTreeMap<String, String>, EngineError> {
    fn walk(
        base: &Path,
        dir: &Path,
        out: &mut BTreeMap<String, String>,
    ) -> Result<(), EngineError> {
        let entries = fs::read_dir(dir).map_err(EngineError::io("listing outputs", dir))?;
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out)?;
            } else {
                let bytes = fs::read(&p).map_err(EngineError::io("hashing output", &p))?;
                let rel = p.strip_prefix(base).unwrap_or(&p);
                let rel: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                out.insert(rel.join("/"), blake3::hash(&bytes).to_hex().to_string());
            }
        }
        Ok(())
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out)?;
    Ok(out)
}

/// Writes `text` to `path` atomically (temp file in the same folder, then rename).
pub fn write_atomic(path: &Path, text: &str) -> Result<(), EngineError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(EngineError::io("creating folder", dir))?;
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}-{nanos}.tmp", std::process::id()));
    fs::write(&tmp, text).map_err(EngineError::io("writing", &tmp))?;
    fs::rename(&tmp, path).map_err(EngineError::io("renaming into place", path))
}
