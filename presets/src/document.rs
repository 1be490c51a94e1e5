//! Opening a document: a graph file, a preset file (any schema version,
//! its parent resolved) or a bundle folder, with the functions its graph
//! calls. The command line, the editor and the runtime's loaders all open
//! files through [`Document::open`] (or [`Document::read`] and
//! [`Document::load_functions`] where a missing function is shown rather
//! than refused); a preset already in memory reads its functions with
//! [`Preset::graph_with_functions`].

use crate::bundle::{self, Bundle, BundleError};
use crate::preset::{Loaded, Preset, PresetError};
use rainforge_graph::Graph;
use rainforge_graph::document::ParseError;
use rainforge_graph::function::FunctionError;
use std::path::{Path, PathBuf};

/// What a path holds.
// one value per opening: its size does not matter
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Document {
    /// A bare graph file.
    Graph(Graph),
    /// A preset and the folder its relative paths start from.
    Preset(Loaded, PathBuf),
    /// An exported bundle folder (its functions are read with it).
    Bundle(Box<Bundle>),
    /// A dataset spec (`rainforge dataset`), checked.
    DatasetSpec(Box<crate::dataset::Spec>),
    /// A scene binding (`--scene`): the glTF it names and what it binds,
    /// with the folder its paths start from.
    SceneBinding(crate::scene_binding::SceneSpec, PathBuf),
    /// An augment spec (`rainforge augment`), checked, with the folder its
    /// paths start from.
    AugmentSpec(Box<crate::augment::AugmentSpec>, PathBuf),
}

/// Why a document could not be opened; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    #[error("{}: cannot read: {error}", path.display())]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    /// A graph file that does not parse.
    #[error("{}:{}:{}: {}", path.display(), error.line, error.column, error.message)]
    Graph { path: PathBuf, error: ParseError },
    #[error("{}: {error}", path.display())]
    Preset { path: PathBuf, error: PresetError },
    #[error(transparent)]
    Bundle(BundleError),
    /// A function the graph calls is missing, broken or recursive.
    #[error("{}: {error}", path.display())]
    Functions { path: PathBuf, error: FunctionError },
    /// A dataset spec or scene binding that does not parse or check: the
    /// message names the line or the field.
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
}

impl Document {
    /// Opens a graph file, a preset file or a bundle folder, with the
    /// functions its graph calls.
    pub fn open(path: &Path) -> Result<Document, OpenError> {
        let mut doc = Document::read(path)?;
        doc.load_functions(path)
            .map_err(|error| OpenError::Functions {
                path: path.to_path_buf(),
                error,
            })?;
        Ok(doc)
    }

    /// Opens a file that must hold a bare graph (a preset's text is a
    /// graph with fields it does not know), with the functions it calls.
    pub fn open_graph(path: &Path) -> Result<Graph, OpenError> {
        let text = std::fs::read_to_string(path).map_err(|error| OpenError::Read {
            path: path.to_path_buf(),
            error,
        })?;
        let mut graph = Graph::from_ron(&text).map_err(|error| OpenError::Graph {
            path: path.to_path_buf(),
            error,
        })?;
        rainforge_graph::function::load(&mut graph, &folder_of(path), Some(path)).map_err(
            |error| OpenError::Functions {
                path: path.to_path_buf(),
                error,
            },
        )?;
        Ok(graph)
    }

    /// Reads a document without the functions its graph calls (a bundle's
    /// are read with it).
    pub fn read(path: &Path) -> Result<Document, OpenError> {
        if path.is_dir() {
            return bundle::load(path)
                .map(|b| Document::Bundle(Box::new(b)))
                .map_err(OpenError::Bundle);
        }
        let text = std::fs::read_to_string(path).map_err(|error| OpenError::Read {
            path: path.to_path_buf(),
            error,
        })?;
        Document::from_text(&text, Some(path))
    }

    /// Parses the text of a graph or preset file that is (or was) at
    /// `path`, whose folder its relative paths start from (none: a
    /// document not saved yet, named by an empty path in errors).
    pub fn from_text(text: &str, path: Option<&Path>) -> Result<Document, OpenError> {
        let named = path.map(Path::to_path_buf).unwrap_or_default();
        let invalid = |message: String| OpenError::Invalid {
            path: named.clone(),
            message,
        };
        match kind_of_text(text) {
            TextKind::DatasetSpec => {
                let spec =
                    crate::dataset::Spec::from_ron(text).map_err(|e| invalid(e.to_string()))?;
                spec.check().map_err(|e| invalid(e.to_string()))?;
                return Ok(Document::DatasetSpec(Box::new(spec)));
            }
            TextKind::AugmentSpec => {
                let spec = crate::augment::AugmentSpec::from_ron(text)
                    .map_err(|e| invalid(e.to_string()))?;
                return Ok(Document::AugmentSpec(
                    Box::new(spec),
                    path.map(folder_of).unwrap_or_else(|| PathBuf::from(".")),
                ));
            }
            TextKind::SceneBinding => {
                let spec = crate::scene_binding::SceneSpec::from_ron(text).map_err(invalid)?;
                return Ok(Document::SceneBinding(
                    spec,
                    path.map(folder_of).unwrap_or_else(|| PathBuf::from(".")),
                ));
            }
            TextKind::Other => {}
        }
        if !crate::preset::is_preset_text(text) {
            return Graph::from_ron(text)
                .map(Document::Graph)
                .map_err(|error| OpenError::Graph { path: named, error });
        }
        let dir = path.map(folder_of);
        match Preset::from_ron_in(text, dir.as_deref()) {
            Ok(loaded) => {
                let base = path
                    .and_then(Path::parent)
                    .map(Path::to_path_buf)
                    .unwrap_or_else(|| PathBuf::from("."));
                Ok(Document::Preset(loaded, base))
            }
            Err(error) => Err(OpenError::Preset { path: named, error }),
        }
    }

    /// Reads the functions the graph of the document at `path` calls, from
    /// beside it (a graph file calling itself is refused).
    pub fn load_functions(&mut self, path: &Path) -> Result<(), FunctionError> {
        let dir = folder_of(path);
        match self {
            Document::Graph(g) => rainforge_graph::function::load(g, &dir, Some(path)),
            Document::Preset(loaded, _) => {
                rainforge_graph::function::load(&mut loaded.preset.graph, &dir, None)
            }
            Document::Bundle(_)
            | Document::DatasetSpec(_)
            | Document::SceneBinding(..)
            | Document::AugmentSpec(..) => Ok(()),
        }
    }

    /// What the document is, for messages ("a dataset spec").
    pub fn kind_name(&self) -> &'static str {
        match self {
            Document::Graph(_) => "a graph",
            Document::Preset(..) => "a preset",
            Document::Bundle(_) => "a bundle",
            Document::DatasetSpec(_) => "a dataset spec",
            Document::SceneBinding(..) => "a scene binding",
            Document::AugmentSpec(..) => "an augment spec",
        }
    }
}

/// What a document's text holds, told by its top-level fields: a dataset
/// spec has `presets` and `splits`, an augment spec `frames` and
/// `intrinsics`, a scene binding `gltf`; anything else is a graph or a
/// preset (whose own readers give their errors).
enum TextKind {
    DatasetSpec,
    AugmentSpec,
    SceneBinding,
    Other,
}

fn kind_of_text(text: &str) -> TextKind {
    let Ok(ron::Value::Map(fields)) = ron::from_str::<ron::Value>(text) else {
        return TextKind::Other;
    };
    let has = |name: &str| {
        fields
            .keys()
            .any(|k| matches!(k, ron::Value::String(s) if s == name))
    };
    if has("nodes") || has("schema_version") {
        TextKind::Other
    } else if has("presets") && has("splits") {
        TextKind::DatasetSpec
    } else if has("frames") && has("intrinsics") {
        TextKind::AugmentSpec
    } else if has("gltf") {
        TextKind::SceneBinding
    } else {
        TextKind::Other
    }
}

/// The folder a file's relative paths start from.
pub fn folder_of(path: &Path) -> PathBuf {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}
