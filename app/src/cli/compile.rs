//! `rainforge compile`: a graph to a shader in one of five languages.

use super::common::*;
use crate::fsutil::write_atomic;
use rainforge_codegen::Target;
use std::path::Path;

pub(super) fn compile(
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
    let (_, compiled) = compile_file(io, path)?;
    // the graph is valid here: what the back-end refuses is the choice of
    // entry point, or a limit of the language (usage, exit 2)
    let bytes = compiled
        .emit_entry(target, entry)
        .map_err(|e| Failure::Usage(format!("{}: {e}", path.display())))?;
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
    write_output(io, output, &bytes)
}

/// `compile --module`: the material as a function for a host's shaders,
/// and the JSON of what it reads.
pub(super) fn compile_module(
    io: &mut Io,
    path: &Path,
    output: Option<&Path>,
    target: Target,
    interface: Option<&Path>,
    group: u32,
) -> Result<(), Failure> {
    let (_, compiled) = compile_file(io, path)?;
    let module = rainforge_codegen::host::host_module(&compiled, group).map_err(|e| {
        let _ = writeln!(io.err, "{}: error: {e}", path.display());
        Failure::Invalid
    })?;
    // what the language cannot hold is a usage error (exit 2)
    let bytes = module
        .emit(target)
        .map_err(|e| Failure::Usage(format!("{}: {e}", path.display())))?;
    let json_path = interface.map(Path::to_path_buf).or_else(|| {
        output.map(|o| {
            let mut name = o.as_os_str().to_owned();
            name.push(".json");
            name.into()
        })
    });
    // the module first: a JSON is never left beside no module
    write_output(io, output, &bytes)?;
    if let Some(j) = &json_path {
        write_atomic(j, module.interface_json().as_bytes())
            .map_err(|e| io_error("cannot write", j, e))?;
    }
    Ok(())
}

/// The shader into its file (atomically), or onto standard output.
fn write_output(io: &mut Io, output: Option<&Path>, bytes: &[u8]) -> Result<(), Failure> {
    match output {
        Some(out) => write_atomic(out, bytes).map_err(|e| io_error("cannot write", out, e)),
        None => io
            .out
            .write_all(bytes)
            .and_then(|_| io.out.flush())
            .map_err(|e| Failure::Usage(format!("cannot write to standard output: {e}"))),
    }
}
