//! What the subcommands share: standard output and error, the failure
//! type and its exit code (0 ok, 1 invalid input, 2 usage or I/O),
//! loading graphs, presets and bundles, and reporting their errors naming
//! the file, line and node.

use rainforge_codegen::CompileError;
use rainforge_graph::{Graph, NodeId};
use rainforge_presets::bundle::BundleError;
use rainforge_presets::{OpenError, Preset, PresetError, library};
use std::io::Write;
use std::path::Path;

/// A failed command: what to print, and the exit code.
#[derive(Debug)]
pub enum Failure {
    /// The input is invalid (exit 1). The diagnostics were printed already.
    Invalid,
    /// Usage or I/O problem (exit 2).
    Usage(String),
    /// clap's own message (help, version, usage errors).
    Clap(clap::Error),
}

impl Failure {
    pub fn code(&self) -> u8 {
        match self {
            Failure::Invalid => 1,
            Failure::Usage(_) => 2,
            Failure::Clap(e) => {
                if e.use_stderr() {
                    2
                } else {
                    0
                }
            }
        }
    }

    pub fn report(&self, io: &mut Io) {
        match self {
            Failure::Invalid => {}
            Failure::Usage(m) => {
                let _ = writeln!(io.err, "error: {m}");
            }
            Failure::Clap(e) => {
                let text = e.render().to_string();
                if e.use_stderr() {
                    let _ = write!(io.err, "{text}");
                } else {
                    let _ = write!(io.out, "{text}");
                }
            }
        }
    }
}

pub(crate) fn io_error(what: &str, path: &Path, e: std::io::Error) -> Failure {
    Failure::Usage(format!("{what} {}: {e}", path.display()))
}

/// Standard output and error of a command run.
pub struct Io<'a> {
    pub out: &'a mut dyn Write,
    pub err: &'a mut dyn Write,
}

/// Reads a graph file with the functions it calls; errors are printed
/// naming the file (syntax errors with line and column).
pub(crate) fn load(io: &mut Io, path: &Path) -> Result<Graph, Failure> {
    Document::open_graph(path).map_err(|e| report_open_error(io, path, e))
}

pub(crate) fn node_label(graph: &Graph, id: NodeId) -> String {
    match graph.node(id) {
        Some(n) => format!("{id} ({})", n.kind),
        None => id.to_string(),
    }
}

/// Prints a compile error naming the file, nodes and port.
pub(crate) fn report_compile_error(io: &mut Io, path: &Path, graph: &Graph, e: &CompileError) {
    let file = path.display();
    match e {
        CompileError::Graph(errors) => {
            for err in errors {
                let _ = writeln!(io.err, "{file}: error: {err}");
                let nodes = err.nodes();
                let labels: Vec<String> = nodes.iter().map(|n| node_label(graph, *n)).collect();
                match (err.port(), labels.split_first()) {
                    (Some(port), Some((first, rest))) => {
                        let _ = writeln!(io.err, "  --> {first}, port {port:?}");
                        if !rest.is_empty() {
                            let _ = writeln!(io.err, "  --> {}", rest.join(", "));
                        }
                    }
                    (None, Some(_)) => {
                        let _ = writeln!(io.err, "  --> {}", labels.join(", "));
                    }
                    _ => {}
                }
            }
        }
        CompileError::Shader {
            nodes,
            message,
            rendered,
        } => {
            let _ = writeln!(
                io.err,
                "{file}: error: the generated shader is invalid: {message}"
            );
            if !nodes.is_empty() {
                let labels: Vec<String> = nodes.iter().map(|n| node_label(graph, *n)).collect();
                let _ = writeln!(io.err, "  --> {}", labels.join(", "));
            }
            let _ = writeln!(io.err, "{rendered}");
        }
        CompileError::Backend { .. } => drop(writeln!(io.err, "{file}: error: {e}")),
    }
}

pub(crate) fn compile_file(
    io: &mut Io,
    path: &Path,
) -> Result<(Graph, rainforge_codegen::CompiledShader), Failure> {
    let doc = load_document(io, path)?;
    let graph = match graph_of_document(doc) {
        Ok(g) => g,
        Err(kind) => {
            let _ = writeln!(
                io.err,
                "{}: error: {kind}, not a graph or preset: nothing to compile",
                path.display()
            );
            return Err(Failure::Invalid);
        }
    };
    compile_graph(io, path, graph)
}

/// The graph a graph, preset or bundle holds (with the preset's values);
/// what the document is where it holds none.
pub(crate) fn graph_of_document(doc: Document) -> Result<Graph, &'static str> {
    match doc {
        Document::Graph(g) => Ok(g),
        Document::Preset(loaded, _) => Ok(loaded.preset.graph_with_values()),
        Document::Bundle(b) => Ok(b.preset.graph_with_values()),
        other => Err(other.kind_name()),
    }
}

/// Compiles a graph read from `path`, printing its warnings, or its errors
/// naming the file and nodes.
pub(crate) fn compile_graph(
    io: &mut Io,
    path: &Path,
    graph: Graph,
) -> Result<(Graph, rainforge_codegen::CompiledShader), Failure> {
    let options = rainforge_codegen::Options {
        source_name: Some(format!("{} (generated WGSL)", path.display())),
    };
    match rainforge_codegen::compile_with(&graph, rainforge_graph::library(), &options) {
        Ok(c) => {
            for w in &c.warnings {
                let _ = writeln!(
                    io.err,
                    "{}: warning: {w} (the output does not use this node)",
                    path.display()
                );
            }
            Ok((graph, c))
        }
        Err(e) => {
            report_compile_error(io, path, &graph, &e);
            Err(Failure::Invalid)
        }
    }
}

pub(crate) use rainforge_presets::Document;

pub(crate) fn report_preset_error(io: &mut Io, path: &Path, e: &PresetError) {
    let _ = match e {
        PresetError::Syntax {
            line,
            column,
            message,
        } => {
            writeln!(
                io.err,
                "{}:{line}:{column}: error: {message}",
                path.display()
            )
        }
        PresetError::Invalid(problems) => {
            for p in problems {
                let _ = writeln!(io.err, "{}: error: {p}", path.display());
            }
            Ok(())
        }
        other => writeln!(io.err, "{}: error: {other}", path.display()),
    };
}

/// Prints a bundle error; `source` is the preset file being exported, if any.
pub(crate) fn report_bundle_error(io: &mut Io, e: &BundleError, source: Option<&Path>) -> Failure {
    let prefix = source
        .map(|p| format!("{}: ", p.display()))
        .unwrap_or_default();
    // a file that cannot be read or written is said once, naming it and
    // the system's reason (exit 2); a bundle whose content is wrong names
    // the file and what is wrong with it (exit 1)
    if e.is_io() {
        return Failure::Usage(format!("{prefix}{e}"));
    }
    match e {
        BundleError::Preset { path, error } => report_preset_error(io, path, error),
        other => {
            let _ = writeln!(io.err, "{prefix}error: {other}");
        }
    }
    Failure::Invalid
}

/// Opens a graph file, a preset file (any schema version) or a bundle
/// folder with [`Document::open`], printing its upgrades and notes, or its
/// error naming the file.
pub(crate) fn load_document(io: &mut Io, path: &Path) -> Result<Document, Failure> {
    let doc = Document::open(path).map_err(|e| report_open_error(io, path, e))?;
    if let Document::Preset(loaded, _) = &doc {
        for m in &loaded.migrations {
            let _ = writeln!(io.err, "{}: upgraded: {m}", path.display());
        }
        for n in &loaded.notes {
            let _ = writeln!(io.err, "{}: note: {n}", path.display());
        }
    }
    Ok(doc)
}

/// The scene a frame draws ([`rainforge_runtime::scene::file::scene_for`]),
/// its warnings printed; an invalid scene exits 1 naming the file and the
/// place in it, a missing one 2.
pub(crate) fn scene_of(
    io: &mut Io,
    path: Option<&Path>,
    seed: u64,
    traffic: Option<&rainforge_runtime::traffic::Traffic>,
) -> Result<rainforge_runtime::scene::file::LoadedScene, Failure> {
    if let Some(p) = path
        && !p.exists()
    {
        return Err(Failure::Usage(format!("no scene file {}", p.display())));
    }
    let loaded = rainforge_runtime::scene::file::scene_for(path, seed, traffic).map_err(|e| {
        let _ = writeln!(io.err, "error: {e}");
        Failure::Invalid
    })?;
    for w in &loaded.warnings {
        let _ = writeln!(io.err, "warning: {w}");
    }
    Ok(loaded)
}

/// How camera `camera` of `scene` moves (`path` instead where given):
/// [`rainforge_runtime::scene::rig::rig_of`], its message as `--camera`'s.
pub(crate) fn camera_rig(
    scene: &rainforge_runtime::Scene,
    camera: &str,
    path: Option<&rainforge_runtime::scene::rig::CameraRig>,
    speed_kmh: f32,
    start: f32,
) -> Result<rainforge_runtime::scene::rig::CameraRig, Failure> {
    match path {
        Some(path) => Ok(path.clone()),
        None => rainforge_runtime::scene::rig::rig_of(scene, camera, speed_kmh, start)
            .map_err(|m| Failure::Usage(format!("--camera: {m}"))),
    }
}

/// What a render source gives: the preset, its material, its effects and
/// the hash reports name it by.
pub(crate) type Resolved = (
    Preset,
    rainforge_runtime::Material,
    Vec<rainforge_runtime::passes::effects::EffectModule>,
    String,
);

/// The preset, material and effects behind a render source
/// ([`rainforge_runtime::preset::resolve_source`]), printing what opening
/// it said, or its error naming the source.
pub(crate) fn resolve(io: &mut Io, source: &str) -> Result<Resolved, Failure> {
    use rainforge_runtime::preset::{SourceError, resolve_source};
    match resolve_source(source) {
        Ok(s) => {
            for n in &s.notes {
                let _ = writeln!(io.err, "{source}: {n}");
            }
            Ok((s.preset, s.material, s.effects, s.hash))
        }
        Err(SourceError::Usage(m)) => Err(Failure::Usage(m)),
        Err(SourceError::Open(e)) => Err(report_open_error(io, Path::new(source), e)),
        Err(SourceError::Render { error, .. }) => {
            let _ = writeln!(io.err, "{source}: error: {error}");
            Err(Failure::Invalid)
        }
    }
}

/// Prints why a document could not be opened, naming the file (and the
/// line and column of a syntax error).
fn report_open_error(io: &mut Io, path: &Path, e: OpenError) -> Failure {
    match e {
        OpenError::Read { error, .. } => return io_error("cannot read", path, error),
        OpenError::Graph { error: e, .. } => {
            let _ = writeln!(
                io.err,
                "{}:{}:{}: error: {}",
                path.display(),
                e.line,
                e.column,
                e.message
            );
        }
        OpenError::Preset { error, .. } => report_preset_error(io, path, &error),
        OpenError::Bundle(e) => return report_bundle_error(io, &e, None),
        OpenError::Functions { error, .. } => {
            let _ = writeln!(io.err, "{}: error: {error}", path.display());
        }
        OpenError::Invalid { message, .. } => {
            let _ = writeln!(io.err, "{}: error: {message}", path.display());
        }
    }
    Failure::Invalid
}

pub(crate) fn builtin(name: &str) -> Result<Preset, Failure> {
    library::get(name).ok_or_else(|| {
        Failure::Usage(format!(
            "no built-in preset {name:?} (see `rainforge presets list`: {})",
            library::names().join(", ")
        ))
    })
}

pub(crate) fn write_out(io: &mut Io, text: &str) -> Result<(), Failure> {
    io.out
        .write_all(text.as_bytes())
        .and_then(|_| io.out.flush())
        .map_err(|e| Failure::Usage(format!("cannot write to standard output: {e}")))
}

/// Writes a rendered image atomically; failures name the file.
pub(crate) fn write_image(
    path: &Path,
    image: image::DynamicImage,
    format: image::ImageFormat,
) -> Result<(), Failure> {
    crate::fsutil::write_image_atomic(path, image, format).map_err(|e| match e {
        crate::fsutil::ImageWriteError::Encode(m) => {
            Failure::Usage(format!("encoding {}: {m}", path.display()))
        }
        crate::fsutil::ImageWriteError::Io(e) => io_error("cannot write", path, e),
    })
}

/// Runs `once`, then again after each change to the files of `folders`
/// (leaving out what lies under `out`, which `once` writes): a line per
/// run naming what changed; a run that fails is reported and the next
/// change waited for (what it wrote last stays). Stops after `limit`
/// runs that succeeded, where one is given.
pub(super) fn repeat_on_change(
    io: &mut Io,
    what: &str,
    folders: &[std::path::PathBuf],
    out: &Path,
    limit: Option<u32>,
    mut once: impl FnMut(&mut Io) -> Result<(), Failure>,
) -> Result<(), Failure> {
    let watch = crate::watch::Watch::new(folders, &[out.to_path_buf()]).map_err(Failure::Usage)?;
    let watched: Vec<String> = folders.iter().map(|f| f.display().to_string()).collect();
    let _ = writeln!(io.err, "watching {}", watched.join(", "));
    let mut runs = 0u32;
    let mut cause = String::new();
    loop {
        let started = std::time::Instant::now();
        match once(io) {
            Ok(()) => {
                runs += 1;
                let _ = writeln!(
                    io.err,
                    "{what} {runs}: {} in {:.1} s{cause}",
                    out.display(),
                    started.elapsed().as_secs_f64()
                );
            }
            Err(e) => {
                e.report(io);
                let _ = writeln!(
                    io.err,
                    "what the last {what} wrote stays in {}; waiting for the next change",
                    out.display()
                );
            }
        }
        if limit.is_some_and(|n| runs >= n) {
            return Ok(());
        }
        let changed = loop {
            if let Some(c) = watch.next(std::time::Duration::from_secs(3600)) {
                break c;
            }
        };
        let names: Vec<String> = changed.iter().map(|p| p.display().to_string()).collect();
        cause = format!(" (after a change to {})", names.join(", "));
    }
}
