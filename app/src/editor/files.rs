//! Documents on disk for the editor: opening graphs and presets, saving them
//! atomically, the recent-files list and the recovery file.

use crate::write_atomic;
use rainforge_graph::Graph;
use rainforge_presets::weather::Weather;
use rainforge_presets::{Preset, PresetError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What kind of file a document is saved as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DocKind {
    /// A bare graph (`format_version`, nodes, links).
    Graph,
    /// A preset: graph, weather, parameters, seed, textures.
    Preset,
}

/// The document being edited. The graph lives in `preset.graph`; a bare
/// graph file is edited as a preset with the default weather and saved back
/// as a bare graph.
#[derive(Debug, Clone, PartialEq)]
pub struct Doc {
    pub path: Option<PathBuf>,
    pub kind: DocKind,
    pub preset: Preset,
    /// For an instance: its parent's graph, whose parameter values it
    /// overrides (the document's graph holds the values it shows).
    pub base: Option<rainforge_graph::Graph>,
}

impl Doc {
    /// Whether its weather rains at some time (a rate, or a storm).
    pub fn has_rain(&self) -> bool {
        let w = &self.preset.weather;
        w.rain_rate > 0.0 || w.rain_timeline.is_some()
    }

    /// A new document: one material output with its defaults.
    pub fn untitled() -> Doc {
        let mut graph = Graph::new();
        graph.name = "untitled".into();
        let id = graph.next_id();
        graph.nodes.push(rainforge_graph::Node::new(
            id,
            rainforge_graph::MATERIAL_OUTPUT,
        ));
        graph
            .layout
            .insert(id, rainforge_graph::NodeLayout::at(400.0, 0.0));
        Doc::from_graph(None, graph)
    }

    /// A new effect graph: the four contexts, nothing in them yet.
    pub fn untitled_effect() -> Doc {
        let mut graph = Graph::new();
        graph.kind = rainforge_graph::document::GraphKind::Effect;
        graph.name = "untitled effect".into();
        for (i, (_, kind)) in rainforge_graph::library::EFFECT_CONTEXTS.iter().enumerate() {
            let id = graph.next_id();
            graph.nodes.push(rainforge_graph::Node::new(id, *kind));
            graph
                .layout
                .insert(id, rainforge_graph::NodeLayout::at(400.0, i as f32 * 220.0));
        }
        Doc::from_graph(None, graph)
    }

    /// A built-in effect graph (`rain`), as an untitled graph document.
    pub fn builtin_effect(name: &str) -> Option<Doc> {
        rainforge_presets::effects::builtin(name).map(|g| Doc::from_graph(None, g))
    }

    /// Whether the document is a field graph (baked to textures: no road,
    /// no weather).
    pub fn is_field(&self) -> bool {
        self.preset.graph.kind == rainforge_graph::document::GraphKind::Field
    }

    /// Whether the document is an effect graph.
    pub fn is_effect(&self) -> bool {
        self.preset.graph.kind == rainforge_graph::document::GraphKind::Effect
    }

    fn from_graph(path: Option<PathBuf>, graph: Graph) -> Doc {
        let name = if graph.name.is_empty() {
            "untitled".to_string()
        } else {
            graph.name.clone()
        };
        let mut preset = Preset::new(&name, graph, Weather::raining(10.0, 900.0));
        // a graph that samples the asphalt field's outputs previews on it
        preset.fields = rainforge_presets::fields::defaults_for(&preset.graph);
        // an effect previews where it shows: spray behind cars at motorway
        // speed, glows around the lamps at night
        let emitter = preset
            .graph
            .nodes
            .iter()
            .find(|n| n.kind == "effect.spawn")
            .and_then(|n| match n.settings.get("emitter") {
                Some(rainforge_graph::Setting::Text(t)) => Some(t.clone()),
                _ => None,
            });
        match emitter.as_deref() {
            Some("wheels") => preset.traffic.speed_kmh = 90.0,
            Some("lights") => preset.weather.sky = rainforge_presets::weather::Sky::Night,
            _ => {}
        }
        // drops on the glass: heavy rain at night, driven at motorway speed
        // (the lamps glint and refract in them, the air stream runs them up)
        if rainforge_graph::nodes::is_lens_effect(&preset.graph) {
            preset.weather = Weather::raining(25.0, 900.0);
            preset.weather.sky = rainforge_presets::weather::Sky::Night;
            preset.traffic.speed_kmh = 90.0;
        }
        Doc {
            path,
            kind: DocKind::Graph,
            preset,
            base: None,
        }
    }

    /// A built-in preset, as an untitled preset document.
    pub fn builtin(name: &str) -> Option<Doc> {
        rainforge_presets::library::get(name).map(|p| Doc::of_preset(None, p))
    }

    /// Exposed-parameter values of a preset are folded into the graph's
    /// defaults, so that the parameter panel shows one value per parameter.
    fn of_preset(path: Option<PathBuf>, mut preset: Preset) -> Doc {
        let base = preset.parent.is_some().then(|| preset.graph.clone());
        preset.graph = preset.graph_with_values();
        preset.parameters.clear();
        Doc {
            path,
            kind: DocKind::Preset,
            preset,
            base,
        }
    }

    /// For an instance: the parent's value of parameter `name`.
    pub fn parent_value(&self, name: &str) -> Option<rainforge_graph::Value> {
        self.base.as_ref()?.parameter(name).map(|p| p.default)
    }

    /// Whether an instance overrides parameter `name` of its parent.
    pub fn overrides(&self, name: &str) -> bool {
        let mine = self.preset.graph.parameter(name).map(|p| p.default);
        self.parent_value(name).is_some_and(|v| Some(v) != mine)
    }

    /// The preset as saved: an instance keeps only the values that differ
    /// from its parent's; one whose graph was changed is saved with its own
    /// graph (no longer an instance).
    pub fn saved_preset(&self) -> Preset {
        let mut p = self.preset.clone();
        if let Some(base) = &self.base {
            let key = |g: &rainforge_graph::Graph| {
                let mut g = g.clone();
                for q in &mut g.parameters {
                    q.default = rainforge_graph::Value::splat(q.ty, 0.0);
                }
                rainforge_graph::ops::structure_key(&g)
            };
            if key(base) == key(&self.preset.graph) {
                p.parameters = self
                    .preset
                    .graph
                    .parameters
                    .iter()
                    .filter(|q| self.overrides(&q.name))
                    .map(|q| (q.name.clone(), q.default))
                    .collect();
                p.graph = base.clone();
            } else {
                p.parent = None;
            }
        }
        p
    }

    pub fn graph(&self) -> &Graph {
        &self.preset.graph
    }

    /// The folder texture paths are relative to.
    pub fn base_dir(&self) -> PathBuf {
        self.path
            .as_ref()
            .and_then(|p| p.parent())
            .filter(|p| !p.as_os_str().is_empty())
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."))
    }

    /// The title shown in the window and the tabs.
    pub fn title(&self) -> String {
        match &self.path {
            Some(p) => p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| p.display().to_string()),
            None => format!("{} (not saved yet)", self.preset.name),
        }
    }

    /// The text the document is saved as.
    pub fn to_text(&self) -> String {
        match self.kind {
            DocKind::Graph => self.preset.graph.to_ron(),
            DocKind::Preset => self.saved_preset().to_ron(),
        }
    }

    /// Reads a document back from its saved text (see
    /// [`rainforge_presets::Document::from_text`]); `path` names it in
    /// errors.
    pub fn from_text(path: Option<PathBuf>, text: &str) -> Result<Doc, String> {
        use rainforge_presets::{Document, OpenError};
        let label = path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "document".into());
        match Document::from_text(text, path.as_deref()) {
            Ok(Document::Graph(g)) => Ok(Doc::from_graph(path, g)),
            Ok(Document::Preset(loaded, _)) => Ok(Doc::of_preset(path, loaded.preset)),
            Ok(
                other @ (Document::Bundle(_)
                | Document::DatasetSpec(_)
                | Document::SceneBinding(..)
                | Document::AugmentSpec(..)),
            ) => Err(format!(
                "{label}: {}, not a graph or preset",
                other.kind_name()
            )),
            Err(OpenError::Graph { error: e, .. }) => {
                Err(format!("{label}:{}:{}: {}", e.line, e.column, e.message))
            }
            Err(OpenError::Preset {
                error:
                    PresetError::Syntax {
                        line,
                        column,
                        message,
                    },
                ..
            }) => Err(format!("{label}:{line}:{column}: {message}")),
            Err(OpenError::Preset { error, .. }) => Err(format!("{label}: {error}")),
            Err(e) => Err(e.to_string()),
        }
    }

    /// Opens a graph or preset file (a problem of the functions it calls
    /// shows on the calling node).
    pub fn open(path: &Path) -> Result<Doc, String> {
        if path.is_dir() {
            return Err(format!(
                "{}: a folder (a bundle is run, not edited: open its preset.ron)",
                path.display()
            ));
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        let mut doc = Doc::from_text(Some(path.to_path_buf()), &text)?;
        let _ = doc.load_functions();
        Ok(doc)
    }

    /// Reads the functions the graph calls from beside the document.
    pub fn load_functions(&mut self) -> Result<(), rainforge_graph::function::FunctionError> {
        let own = (self.kind == DocKind::Graph)
            .then(|| self.path.clone())
            .flatten();
        let dir = self.base_dir();
        rainforge_graph::function::load(&mut self.preset.graph, &dir, own.as_deref())
    }

    /// Whether the document is a function graph.
    pub fn is_function(&self) -> bool {
        self.preset.graph.kind == rainforge_graph::document::GraphKind::Function
    }

    /// Saves to `path` atomically (temporary file, then rename).
    pub fn save_to(&self, path: &Path) -> Result<(), String> {
        write_atomic(path, self.to_text().as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))
    }
}

/// Where the editor keeps its own state: `RAINFORGE_STATE_DIR`, else
/// `$XDG_STATE_HOME/rainforge`, else `~/.local/state/rainforge`.
pub fn state_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("RAINFORGE_STATE_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_STATE_HOME") {
        return PathBuf::from(d).join("rainforge");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".local/state/rainforge");
    }
    std::env::temp_dir().join("rainforge-state")
}

/// Most recently opened or saved files, newest first.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Recent {
    pub files: Vec<PathBuf>,
}

const RECENT_MAX: usize = 10;

impl Recent {
    pub fn load(dir: &Path) -> Recent {
        std::fs::read_to_string(dir.join("recent.ron"))
            .ok()
            .and_then(|t| ron::from_str(&t).ok())
            .unwrap_or_default()
    }

    pub fn add(&mut self, dir: &Path, path: &Path) {
        let path = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        self.files.retain(|p| *p != path);
        self.files.insert(0, path);
        self.files.truncate(RECENT_MAX);
        if let Ok(text) = ron::to_string(self) {
            let _ = std::fs::create_dir_all(dir);
            let _ = write_atomic(&dir.join("recent.ron"), text.as_bytes());
        }
    }
}

/// The editor's own settings, kept beside the recent files: what the user
/// set once and expects back next time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The scale of the whole interface (Ctrl + / Ctrl - / Ctrl 0), 1 for
    /// 100 %.
    pub ui_scale: f32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings { ui_scale: 1.0 }
    }
}

impl Settings {
    /// The scales the interface takes (as egui's keyboard zoom).
    pub const SCALES: std::ops::RangeInclusive<f32> = 0.5..=3.0;

    /// The settings saved in `dir` (the defaults where there are none or
    /// they do not read).
    pub fn load(dir: &Path) -> Settings {
        let s: Settings = std::fs::read_to_string(dir.join("settings.ron"))
            .ok()
            .and_then(|t| ron::from_str(&t).ok())
            .unwrap_or_default();
        Settings {
            ui_scale: if s.ui_scale.is_finite() {
                s.ui_scale.clamp(*Self::SCALES.start(), *Self::SCALES.end())
            } else {
                1.0
            },
        }
    }

    /// Writes the settings into `dir` (atomically).
    pub fn save(&self, dir: &Path) -> Result<(), String> {
        let text = ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .map_err(|e| e.to_string())?;
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let path = dir.join("settings.ron");
        write_atomic(&path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Unsaved work, written every few seconds while the document has changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recovery {
    /// The file the work belongs to, if it has one.
    pub path: Option<PathBuf>,
    pub kind: DocKind,
    /// Seconds since the Unix epoch when it was written.
    pub saved_at: u64,
    /// The document's text, as it would be saved.
    pub text: String,
}

impl Recovery {
    pub fn file(dir: &Path) -> PathBuf {
        dir.join("recovery.ron")
    }

    pub fn of(doc: &Doc) -> Recovery {
        Recovery {
            path: doc.path.clone(),
            kind: doc.kind,
            saved_at: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0),
            text: doc.to_text(),
        }
    }

    pub fn write(&self, dir: &Path) -> Result<(), String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let text = ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .map_err(|e| e.to_string())?;
        let file = Recovery::file(dir);
        write_atomic(&file, text.as_bytes()).map_err(|e| format!("{}: {e}", file.display()))
    }

    /// The recovery file left by a session that did not end cleanly.
    pub fn find(dir: &Path) -> Option<Recovery> {
        let text = std::fs::read_to_string(Recovery::file(dir)).ok()?;
        ron::from_str(&text).ok()
    }

    pub fn clear(dir: &Path) {
        let _ = std::fs::remove_file(Recovery::file(dir));
    }

    /// The document it holds.
    pub fn document(&self) -> Result<Doc, String> {
        let mut doc = Doc::from_text(self.path.clone(), &self.text)?;
        doc.kind = self.kind;
        Ok(doc)
    }
}

/// One entry of a folder listing in the path prompt.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    pub is_dir: bool,
    pub name: String,
}

/// The folder a typed path points into: the path itself when it is a folder,
/// else its parent; the current folder when empty.
pub fn folder_of(typed: &str) -> PathBuf {
    let p = Path::new(typed.trim());
    if typed.trim().is_empty() {
        return PathBuf::from(".");
    }
    if p.is_dir() {
        return p.to_path_buf();
    }
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Sub-folders and `.ron` files of `dir` (folders first, by name; hidden
/// entries left out; `files` false lists folders only), at most `max`.
pub fn listing(dir: &Path, files: bool, max: usize) -> Vec<Entry> {
    listing_of(dir, files.then_some(".ron"), max)
}

/// The folders in `dir`, and its files ending in `ext` when one is given.
pub fn listing_of(dir: &Path, ext: Option<&str>, max: usize) -> Vec<Entry> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<Entry> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                return None;
            }
            let is_dir = e.path().is_dir();
            let wanted = is_dir || ext.is_some_and(|x| name.to_lowercase().ends_with(x));
            wanted.then_some(Entry { is_dir, name })
        })
        .collect();
    v.sort_by(|a, b| b.is_dir.cmp(&a.is_dir).then_with(|| a.name.cmp(&b.name)));
    v.truncate(max);
    v
}

/// `path` relative to the folder `base` (both as given, made absolute from
/// the working folder): what a preset records for a texture file.
pub fn relative_to(path: &Path, base: &Path) -> PathBuf {
    let abs = |p: &Path| {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        }
    };
    let clean = |p: PathBuf| {
        let mut out = PathBuf::new();
        for c in p.components() {
            match c {
                std::path::Component::CurDir => {}
                std::path::Component::ParentDir => {
                    out.pop();
                }
                other => out.push(other.as_os_str()),
            }
        }
        out
    };
    let (p, b) = (clean(abs(path)), clean(abs(base)));
    let common = p
        .components()
        .zip(b.components())
        .take_while(|(x, y)| x == y)
        .count();
    let mut rel = PathBuf::new();
    for _ in b.components().skip(common) {
        rel.push("..");
    }
    for c in p.components().skip(common) {
        rel.push(c.as_os_str());
    }
    rel
}
