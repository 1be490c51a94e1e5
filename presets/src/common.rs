//! What presets, effects, fields and bundles share: the tool's version,
//! graph hashes, safe relative paths, parameter values applied to a graph.

use rainforge_graph::Graph;
use sha2::{Digest, Sha256};

/// The version of rainforge that wrote a document.
pub const TOOL_VERSION: &str = env!("CARGO_PKG_VERSION");

/// SHA-256 of the graph's semantic content, as lowercase hex.
pub fn graph_hash(graph: &Graph) -> String {
    let mut g = graph.clone();
    g.layout.clear();
    hex(&Sha256::digest(g.to_ron().as_bytes()))
}

/// Bytes as lowercase hex.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Whether a texture reference stays inside the folder it is relative to.
pub fn is_safe_relative_path(p: &str) -> bool {
    use std::path::{Component, Path};
    if p.is_empty() || p.contains('\\') || p.contains(':') || p.contains('\0') {
        return false;
    }
    let path = Path::new(p);
    !path.is_absolute()
        && path
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

/// Sets a graph's parameter defaults to `values` (of an `effect` or `field`
/// reference `what`); an undeclared parameter or a value of another type
/// is an error naming both.
pub(crate) fn apply_parameters(
    graph: &mut Graph,
    values: &std::collections::BTreeMap<String, rainforge_graph::Value>,
    kind: &str,
    what: &str,
) -> Result<(), String> {
    for (name, v) in values {
        match graph.parameters.iter_mut().find(|p| &p.name == name) {
            None => {
                return Err(format!(
                    "{kind} {what:?}: parameters.{name}: the {kind} declares no such parameter"
                ));
            }
            Some(p) if p.ty != v.ty() => {
                return Err(format!(
                    "{kind} {what:?}: parameters.{name}: a {} but the parameter is a {}",
                    v.ty(),
                    p.ty
                ));
            }
            Some(p) => p.default = *v,
        }
    }
    Ok(())
}
