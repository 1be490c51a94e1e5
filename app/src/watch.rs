//! Files that change on disk: one watcher (`notify-debouncer-full`, with the
//! 300 ms debounce Bevy's asset server uses) over the folders a document
//! reads from, telling which of their files changed.
//!
//! Folders are watched rather than files: an editor that saves by writing
//! a temporary file and renaming it over the old one replaces the file a
//! watch on it would follow.

use notify_debouncer_full::notify::RecursiveMode;
use notify_debouncer_full::{DebounceEventResult, new_debouncer};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

/// How long changes settle before they are told.
pub const DEBOUNCE: Duration = Duration::from_millis(300);

/// The kinds of file a look is made of: graphs, presets, functions, specs
/// and bindings (RON), textures and field inputs (PNG, JPEG, EXR), scenes
/// (glTF).
const WATCHED: [&str; 8] = ["ron", "png", "jpg", "jpeg", "exr", "gltf", "glb", "bin"];

/// A watcher over some folders, and the paths it ignores (what a render
/// writes itself).
pub struct Watch {
    changes: mpsc::Receiver<Vec<PathBuf>>,
    _debouncer: Box<dyn std::any::Any>,
}

impl Watch {
    /// Watches `folders` (each alone, not what is below it) for changes to
    /// the files a look is made of, leaving out what lies under `ignored`.
    pub fn new(folders: &[PathBuf], ignored: &[PathBuf]) -> Result<Watch, String> {
        let (tx, rx) = mpsc::channel();
        let ignored: Vec<PathBuf> = ignored.iter().map(|p| canonical(p)).collect();
        let mut debouncer = new_debouncer(DEBOUNCE, None, move |result: DebounceEventResult| {
            let Ok(events) = result else { return };
            let mut paths = BTreeSet::new();
            for event in events {
                if event.kind.is_access() {
                    continue;
                }
                for p in &event.paths {
                    let kind = p
                        .extension()
                        .and_then(|e| e.to_str())
                        .is_some_and(|e| WATCHED.contains(&e.to_ascii_lowercase().as_str()));
                    let hidden = p
                        .file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with('.'));
                    let under_ignored = ignored.iter().any(|i| p.starts_with(i));
                    if kind && !hidden && !under_ignored {
                        paths.insert(p.clone());
                    }
                }
            }
            if !paths.is_empty() {
                let _ = tx.send(paths.into_iter().collect());
            }
        })
        .map_err(|e| format!("cannot watch for changes: {e}"))?;
        for f in folders {
            debouncer
                .watch(f, RecursiveMode::NonRecursive)
                .map_err(|e| format!("{}: cannot watch: {e}", f.display()))?;
        }
        Ok(Watch {
            changes: rx,
            _debouncer: Box::new(debouncer),
        })
    }

    /// The files changed since the last call, waiting up to `timeout` for
    /// a first change (none: nothing changed, or the watcher stopped).
    pub fn next(&self, timeout: Duration) -> Option<Vec<PathBuf>> {
        let mut all: BTreeSet<PathBuf> = self
            .changes
            .recv_timeout(timeout)
            .ok()?
            .into_iter()
            .collect();
        while let Ok(more) = self.changes.try_recv() {
            all.extend(more);
        }
        Some(all.into_iter().collect())
    }
}

/// A path made absolute and resolved where it exists (so that a watched
/// folder's events, which are absolute, compare with it).
pub fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| {
        std::env::current_dir()
            .map(|d| d.join(p))
            .unwrap_or_else(|_| p.to_path_buf())
    })
}

/// The folders a render source reads from: a bundle folder; a preset or
/// graph file's folder, its `functions/` and the folders of the textures,
/// fields and effects it names; a scene's folder. A built-in preset has
/// none.
pub fn folders_of(source: &str, scene: Option<&Path>) -> Vec<PathBuf> {
    let mut out: BTreeSet<PathBuf> = BTreeSet::new();
    let path = Path::new(source);
    if path.is_dir() {
        out.insert(canonical(path));
    } else if path.is_file() {
        let base = rainforge_presets::document::folder_of(path);
        out.insert(canonical(&base));
        let functions = base.join("functions");
        if functions.is_dir() {
            out.insert(canonical(&functions));
        }
        if let Ok(rainforge_presets::Document::Preset(loaded, _)) =
            rainforge_presets::Document::open(path)
        {
            let p = &loaded.preset;
            let named = p
                .textures
                .values()
                .cloned()
                .chain(p.effects.iter().map(|e| e.effect.clone()))
                .chain(p.fields.iter().map(|f| f.field.clone()))
                .chain(p.scene.clone());
            for rel in named.filter(|r| r.ends_with(".ron") || r.contains('.')) {
                let file = base.join(&rel);
                if file.exists() {
                    out.insert(canonical(&rainforge_presets::document::folder_of(&file)));
                }
            }
        }
    }
    if let Some(s) = scene {
        out.insert(canonical(&rainforge_presets::document::folder_of(s)));
    }
    out.into_iter().collect()
}
