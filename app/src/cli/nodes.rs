//! `rainforge nodes`: the node library with its docs.

use super::common::*;

pub(super) fn nodes(io: &mut Io, query: &str) -> Result<(), Failure> {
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
