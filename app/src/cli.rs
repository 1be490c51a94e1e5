//! Command-line parsing and the subcommands.

use crate::fsutil::write_atomic;
use clap::{Parser, Subcommand, ValueEnum};
use rainforge_codegen::{CompileError, Target};
use rainforge_graph::{Graph, NodeId};
use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};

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

#[derive(Parser, Debug)]
#[command(
    name = "rainforge",
    version,
    about = "Build rain looks for driving simulation as node graphs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Compile a material or effect graph (.ron) to a shader.
    Compile {
        /// The graph file.
        file: PathBuf,
        /// Where to write the shader; standard output when left out (text targets only).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// The shader language to write.
        #[arg(long, value_enum, default_value_t = TargetArg::Wgsl)]
        target: TargetArg,
        /// Also write the interface (uniform layout, textures) as RON.
        #[arg(long, value_name = "OUT")]
        interface: Option<PathBuf>,
        /// Write only this entry point (GLSL takes one per file; an effect
        /// has several: cs_spawn, cs_initialize, cs_update, cs_scan,
        /// cs_compact, vs_effect, fs_effect).
        #[arg(long, value_name = "NAME")]
        entry: Option<String>,
        /// Print compilation statistics on standard error.
        #[arg(long)]
        stats: bool,
    },
    /// Check graphs, presets and bundles: structure, types, cycles, values,
    /// hashes, and naga validation.
    Validate {
        /// Graph or preset files, or bundle folders.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// The built-in preset library.
    Presets {
        #[command(subcommand)]
        command: crate::presets_cli::PresetsCommand,
    },
    /// Export a preset (or a bare graph) file as a bundle folder for the runtime.
    Export {
        /// A preset or graph file.
        file: PathBuf,
        /// The bundle folder to create.
        #[arg(long)]
        out: PathBuf,
        /// Replace the folder if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Print what the weather model derives from a rain rate and its history.
    Weather(crate::presets_cli::WeatherArgs),
    /// Render a preset or bundle on the road scene to PNG frames with metadata.
    Render(crate::render_cli::RenderArgs),
    /// Bake a field graph to textures (one per output) and bake.json.
    Bake(crate::bake_cli::BakeArgs),
    /// Measure frame times of the road scene on the adapter found.
    Bench(crate::render_cli::BenchArgs),
    /// Open the node editor with a live preview.
    Edit(crate::gui::EditArgs),
    /// List the node library with docs.
    Nodes {
        /// Show only kinds whose name, category or doc contain these words.
        query: Vec<String>,
    },
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum TargetArg {
    Wgsl,
    Spirv,
    Glsl,
    Hlsl,
    Msl,
}

impl From<TargetArg> for Target {
    fn from(t: TargetArg) -> Target {
        match t {
            TargetArg::Wgsl => Target::Wgsl,
            TargetArg::Spirv => Target::SpirV,
            TargetArg::Glsl => Target::Glsl,
            TargetArg::Hlsl => Target::Hlsl,
            TargetArg::Msl => Target::Msl,
        }
    }
}

/// Standard output and error of a command run.
pub struct Io<'a> {
    pub out: &'a mut dyn Write,
    pub err: &'a mut dyn Write,
}

/// Runs the command line `args` (program name first) and returns the exit
/// code: 0 ok, 1 invalid input, 2 usage or I/O.
pub fn run(args: impl IntoIterator<Item = OsString>, io: &mut Io) -> u8 {
    match dispatch(args, io) {
        Ok(()) => 0,
        Err(e) => {
            e.report(io);
            e.code()
        }
    }
}

fn dispatch(args: impl IntoIterator<Item = OsString>, io: &mut Io) -> Result<(), Failure> {
    let cli = Cli::try_parse_from(args).map_err(Failure::Clap)?;
    match cli.command {
        Command::Compile {
            file,
            output,
            target,
            interface,
            entry,
            stats,
        } => compile(
            io,
            &file,
            output.as_deref(),
            target.into(),
            interface.as_deref(),
            entry.as_deref(),
            stats,
        ),
        Command::Validate { files } => validate(io, &files),
        Command::Nodes { query } => nodes(io, &query.join(" ")),
        Command::Presets { command } => crate::presets_cli::presets(io, command),
        Command::Export { file, out, force } => {
            crate::presets_cli::export_file(io, &file, &out, force)
        }
        Command::Weather(args) => crate::presets_cli::weather(io, &args),
        Command::Render(args) => crate::render_cli::render(io, &args),
        Command::Bench(args) => crate::render_cli::bench(io, &args),
        Command::Bake(args) => crate::bake_cli::bake(io, &args),
        Command::Edit(args) => crate::gui::edit(io, &args),
    }
}

/// Reads and parses a graph file; syntax errors are printed with line and
/// column.
pub(crate) fn load(io: &mut Io, path: &Path) -> Result<Graph, Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| io_error("cannot read", path, e))?;
    Graph::from_ron(&text).map_err(|e| {
        let _ = writeln!(
            io.err,
            "{}:{}:{}: error: {}",
            path.display(),
            e.line,
            e.column,
            e.message
        );
        Failure::Invalid
    })
}

fn node_label(graph: &Graph, id: NodeId) -> String {
    match graph.node(id) {
        Some(n) => format!("{id} ({})", n.kind),
        None => id.to_string(),
    }
}

/// Prints a compile error naming the file, nodes and port.
fn report_compile_error(io: &mut Io, path: &Path, graph: &Graph, e: &CompileError) {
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

fn compile_file(
    io: &mut Io,
    path: &Path,
) -> Result<(Graph, rainforge_codegen::CompiledShader), Failure> {
    let graph = match crate::presets_cli::load_document(io, path)? {
        crate::presets_cli::Document::Graph(g) => g,
        crate::presets_cli::Document::Preset(loaded, _) => loaded.preset.graph_with_values(),
        crate::presets_cli::Document::Bundle(b) => b.preset.graph_with_values(),
    };
    compile_graph(io, path, graph)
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

fn compile(
    io: &mut Io,
    path: &Path,
    output: Option<&Path>,
    target: Target,
    interface: Option<&Path>,
    entry: Option<&str>,
    stats: bool,
) -> Result<(), Failure> {
    if target == Target::SpirV && output.is_none() {
        return Err(Failure::Usage(
            "SPIR-V is binary: name an output file with -o".into(),
        ));
    }
    let (graph, compiled) = compile_file(io, path)?;
    let bytes = compiled.emit_entry(target, entry).map_err(|e| {
        report_compile_error(io, path, &graph, &e);
        Failure::Invalid
    })?;
    if stats {
        let s = &compiled.stats;
        let t = &compiled.timings;
        let _ = writeln!(
            io.err,
            "{}: {} nodes, {} values, {} naga expressions, {} texture samples, {} lines; passes {:.3} ms, naga parse {:.3} ms, validate {:.3} ms",
            path.display(),
            s.nodes,
            s.values,
            s.naga_expressions,
            s.texture_samples,
            s.lines,
            t.passes.as_secs_f64() * 1e3,
            t.naga_parse.as_secs_f64() * 1e3,
            t.naga_validate.as_secs_f64() * 1e3
        );
        // a field's pass plan: the outputs each pass writes
        if let Some(f) = &compiled.interface.field {
            for p in &f.passes {
                let mut names: Vec<String> = p
                    .outputs
                    .iter()
                    .map(|&i| f.outputs[i].name.clone())
                    .collect();
                let mid = |k: usize| {
                    let m = &f.intermediates[k];
                    format!("#{}.{}", m.node, m.port)
                };
                names.extend(
                    p.writes
                        .iter()
                        .map(|&k| format!("{} (for a filter)", mid(k))),
                );
                let reads: Vec<String> = p.reads.iter().map(|&k| mid(k)).collect();
                let _ = write!(io.err, "  pass {}: {}", p.entry, names.join(", "));
                if !reads.is_empty() {
                    let _ = write!(io.err, "; reads {}", reads.join(", "));
                }
                let _ = writeln!(io.err);
            }
        }
    }

    if let Some(ipath) = interface {
        write_atomic(ipath, compiled.interface.to_ron().as_bytes())
            .map_err(|e| io_error("cannot write", ipath, e))?;
    }
    match output {
        Some(out) => write_atomic(out, &bytes).map_err(|e| io_error("cannot write", out, e))?,
        None => {
            io.out
                .write_all(&bytes)
                .and_then(|_| io.out.flush())
                .map_err(|e| Failure::Usage(format!("cannot write to standard output: {e}")))?;
        }
    }
    Ok(())
}

fn validate(io: &mut Io, files: &[PathBuf]) -> Result<(), Failure> {
    let (mut invalid, mut unreadable) = (0, 0);
    for f in files {
        match compile_file(io, f) {
            Ok((_, c)) => drop(writeln!(
                io.out,
                "{}: ok ({} nodes, {} naga expressions)",
                f.display(),
                c.stats.nodes,
                c.stats.naga_expressions
            )),
            Err(Failure::Invalid) => invalid += 1,
            Err(e) => {
                e.report(io);
                unreadable += 1;
            }
        }
    }
    if unreadable > 0 {
        Err(Failure::Usage(format!(
            "{unreadable} of {} files could not be read",
            files.len()
        )))
    } else if invalid > 0 {
        let _ = writeln!(io.err, "{invalid} of {} files are invalid", files.len());
        Err(Failure::Invalid)
    } else {
        Ok(())
    }
}

fn nodes(io: &mut Io, query: &str) -> Result<(), Failure> {
    use rainforge_graph::library::{OutputType, PortType};
    let lib = rainforge_graph::library();
    let mut out = String::new();
    let mut category = None;
    let defs: Vec<_> = lib.search(query).collect();
    if defs.is_empty() {
        return Err(Failure::Usage(format!("no node matches {query:?}")));
    }
    for d in defs {
        if category != Some(d.category) {
            category = Some(d.category);
            out.push_str(&format!("\n{}\n", d.category.name()));
        }
        out.push_str(&format!(
            "  {:<22} {} (v{}): {}\n",
            d.kind, d.name, d.version, d.doc
        ));
        for i in &d.inputs {
            let ty = match i.ty {
                PortType::Fixed(t) => t.to_string(),
                PortType::Generic => "T".into(),
            };
            out.push_str(&format!(
                "      in  {:<14} {:<5} = {:<18} {}\n",
                i.name,
                ty,
                i.default.to_string(),
                i.doc
            ));
        }
        for o in &d.outputs {
            let ty = match o.ty {
                OutputType::Fixed(t) => t.to_string(),
                OutputType::Generic => "T".into(),
                OutputType::Parameter => "param".into(),
            };
            out.push_str(&format!("      out {:<14} {:<5}   {}\n", o.name, ty, o.doc));
        }
        for s in &d.settings {
            out.push_str(&format!(
                "      set {:<14} {:<5} = {:<18} {}\n",
                s.name,
                "",
                s.default.to_string(),
                s.doc
            ));
        }
    }
    out.push_str("\nT: the node's generic type, the widest of its generic inputs (f32 splats to vectors, vectors truncate to narrower ones).\n");
    io.out
        .write_all(out.trim_start().as_bytes())
        .map_err(|e| Failure::Usage(format!("cannot write to standard output: {e}")))
}
