//! The effects a preset runs: built-in effect graphs by name, or effect
//! graph files relative to the preset, each with parameter values.

use rainforge_graph::{Graph, Value};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The built-in effect graphs, by name (the files under `examples/effects/`).
pub const BUILTIN: &[(&str, &str)] = &[
    ("rain", include_str!("../../examples/effects/rain.ron")),
    ("splash", include_str!("../../examples/effects/splash.ron")),
    ("spray", include_str!("../../examples/effects/spray.ron")),
    (
        "spray_mist",
        include_str!("../../examples/effects/spray_mist.ron"),
    ),
    ("glow", include_str!("../../examples/effects/glow.ron")),
    (
        "windscreen",
        include_str!("../../examples/effects/windscreen.ron"),
    ),
    (
        "lens_drops",
        include_str!("../../examples/effects/lens_drops.ron"),
    ),
];

/// The built-in effect every built-in preset runs, and that presets of
/// schema 2 gain when they are upgraded.
pub const RAIN: &str = "rain";

/// One effect of a preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectRef {
    /// A built-in effect's name ([`BUILTIN`]), or an effect graph file
    /// (`.ron`) relative to the preset.
    pub effect: String,
    /// Values of the effect graph's exposed parameters; missing ones take
    /// the declared default.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, Value>,
}

impl EffectRef {
    pub fn builtin(name: &str) -> EffectRef {
        EffectRef {
            effect: name.into(),
            parameters: BTreeMap::new(),
        }
    }

    /// Whether the reference names a built-in effect rather than a file.
    pub fn is_builtin(&self) -> bool {
        BUILTIN.iter().any(|(n, _)| *n == self.effect)
    }
}

/// A built-in effect graph by name.
pub fn builtin(name: &str) -> Option<Graph> {
    BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| Graph::from_ron(text).expect("built-in effect graphs parse"))
}

/// An effect of a preset, resolved: its name (the graph's, or the file
/// stem) and its graph with the preset's parameter values as defaults.
#[derive(Debug, Clone)]
pub struct ResolvedEffect {
    pub name: String,
    pub graph: Graph,
}

/// The graph behind an effect reference (files relative to `base_dir`),
/// with the reference's parameter values applied. Errors name the file.
pub fn resolve(r: &EffectRef, base_dir: &Path) -> Result<ResolvedEffect, String> {
    let mut graph = match builtin(&r.effect) {
        Some(g) => g,
        None => {
            if !crate::common::is_safe_relative_path(&r.effect) {
                return Err(format!(
                    "effect {:?} is neither a built-in effect ({}) nor a relative path to an effect graph",
                    r.effect,
                    BUILTIN
                        .iter()
                        .map(|(n, _)| *n)
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            let path = base_dir.join(&r.effect);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("effect file {}: {e}", path.display()))?;
            Graph::from_ron(&text).map_err(|e| format!("effect file {}:{e}", path.display()))?
        }
    };
    if graph.kind != rainforge_graph::document::GraphKind::Effect {
        return Err(format!(
            "effect {:?} is a {} graph, not an effect",
            r.effect, graph.kind
        ));
    }
    crate::common::apply_parameters(&mut graph, &r.parameters, "effect", &r.effect)?;
    let name = if graph.name.is_empty() {
        Path::new(&r.effect)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| r.effect.clone())
    } else {
        graph.name.clone()
    };
    Ok(ResolvedEffect { name, graph })
}
