//! Command-line parsing and the subcommands.

use crate::fsutil::write_atomic;
use clap::{Parser, Subcommand, ValueEnum};
use rainforge_codegen::{CompileError, Target};
use rainforge_graph::{Graph, NodeId};
use std::ffi::OsString;
use std::io::Write as _;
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

    pub fn report(&self) {
        match self {
            Failure::Invalid => {}
            Failure::Usage(m) => eprintln!("error: {m}"),
            Failure::Clap(e) => {
                let _ = e.print();
            }
        }
    }
}

fn io_error(what: &str, path: &Path, e: std::io::Error) -> Failure {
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
    /// Compile a material graph (.ron) to a shader.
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
        /// Print compilation statistics on standard error.
        #[arg(long)]
        stats: bool,
    },
    /// Check graph files: structure, types, cycles, and naga validation.
    Validate {
        /// Graph files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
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

pub fn run(args: impl IntoIterator<Item = OsString>) -> Result<(), Failure> {
    let cli = Cli::try_parse_from(args).map_err(Failure::Clap)?;
    match cli.command {
        Command::Compile {
            file,
            output,
            target,
            interface,
            stats,
        } => compile(
            &file,
            output.as_deref(),
            target.into(),
            interface.as_deref(),
            stats,
        ),
        Command::Validate { files } => validate(&files),
        Command::Nodes { query } => nodes(&query.join(" ")),
    }
}

/// Reads and parses a graph file; syntax errors are printed with line and
/// column.
fn load(path: &Path) -> Result<Graph, Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| io_error("cannot read", path, e))?;
    Graph::from_ron(&text).map_err(|e| {
        eprintln!(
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
fn report_compile_error(path: &Path, graph: &Graph, e: &CompileError) {
    let file = path.display();
    match e {
        CompileError::Graph(errors) => {
            for err in errors {
                eprintln!("{file}: error: {err}");
                let nodes = err.nodes();
                if !nodes.is_empty() {
                    let labels: Vec<String> = nodes.iter().map(|n| node_label(graph, *n)).collect();
                    match err.port() {
                        Some(port) => eprintln!("  --> {}, port {port:?}", labels.join(", ")),
                        None => eprintln!("  --> {}", labels.join(", ")),
                    }
                }
            }
        }
        CompileError::Shader {
            nodes,
            message,
            rendered,
        } => {
            eprintln!("{file}: error: the generated shader is invalid: {message}");
            if !nodes.is_empty() {
                let labels: Vec<String> = nodes.iter().map(|n| node_label(graph, *n)).collect();
                eprintln!("  --> {}", labels.join(", "));
            }
            eprintln!("{rendered}");
        }
        CompileError::Backend { .. } => eprintln!("{file}: error: {e}"),
    }
}

fn compile_file(path: &Path) -> Result<(Graph, rainforge_codegen::CompiledShader), Failure> {
    let graph = load(path)?;
    let options = rainforge_codegen::Options {
        source_name: Some(path.display().to_string()),
    };
    match rainforge_codegen::compile_with(&graph, rainforge_graph::library(), &options) {
        Ok(c) => {
            for w in &c.warnings {
                eprintln!(
                    "{}: warning: {w} (the output does not use this node)",
                    path.display()
                );
            }
            Ok((graph, c))
        }
        Err(e) => {
            report_compile_error(path, &graph, &e);
            Err(Failure::Invalid)
        }
    }
}

fn compile(
    path: &Path,
    output: Option<&Path>,
    target: Target,
    interface: Option<&Path>,
    stats: bool,
) -> Result<(), Failure> {
    if target == Target::SpirV && output.is_none() {
        return Err(Failure::Usage(
            "SPIR-V is binary: name an output file with -o".into(),
        ));
    }
    let (graph, compiled) = compile_file(path)?;
    let bytes = compiled.emit(target).map_err(|e| {
        report_compile_error(path, &graph, &e);
        Failure::Invalid
    })?;
    if stats {
        let s = &compiled.stats;
        let t = &compiled.timings;
        eprintln!(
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
    }
    if let Some(ipath) = interface {
        write_atomic(ipath, compiled.interface.to_ron().as_bytes())
            .map_err(|e| io_error("cannot write", ipath, e))?;
    }
    match output {
        Some(out) => write_atomic(out, &bytes).map_err(|e| io_error("cannot write", out, e))?,
        None => {
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(&bytes)
                .and_then(|_| stdout.flush())
                .map_err(|e| Failure::Usage(format!("cannot write to standard output: {e}")))?;
        }
    }
    Ok(())
}

fn validate(files: &[PathBuf]) -> Result<(), Failure> {
    let (mut invalid, mut unreadable) = (0, 0);
    for f in files {
        match compile_file(f) {
            Ok((_, c)) => eprintln!(
                "{}: ok ({} nodes, {} naga expressions)",
                f.display(),
                c.stats.nodes,
                c.stats.naga_expressions
            ),
            Err(Failure::Invalid) => invalid += 1,
            Err(e) => {
                e.report();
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
        eprintln!("{invalid} of {} files are invalid", files.len());
        Err(Failure::Invalid)
    } else {
        Ok(())
    }
}

fn nodes(query: &str) -> Result<(), Failure> {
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
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(out.trim_start().as_bytes())
        .map_err(|e| Failure::Usage(format!("cannot write to standard output: {e}")))
}
