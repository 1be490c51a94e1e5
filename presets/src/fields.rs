//! The built-in field graphs (`examples/fields/`), shipped in the binary,
//! and the fields a preset bakes for the textures its material samples.

use rainforge_graph::{Graph, Value};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Smallest and largest side of a field bake, texels.
pub const MIN_SIZE: u32 = 16;
pub const MAX_SIZE: u32 = 8192;

/// A field graph a preset bakes, and which of its outputs feed which of
/// the material's texture bindings (`texture.sample`'s `texture`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldRef {
    /// A built-in field (`asphalt`, `cobblestones`) or a field graph file
    /// relative to the preset.
    pub field: String,
    /// Side of the bake, texels: a power of two, 16 to 8192.
    #[serde(default = "FieldRef::default_size")]
    pub size: u32,
    /// Seed of the bake; none: the preset's seed (which `render --seed`
    /// replaces), so each seed of a dataset gets its own surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u32>,
    /// Values of the field's exposed parameters (others keep their default).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, Value>,
    /// Texture binding -> the field's output that feeds it.
    pub textures: BTreeMap<String, String>,
}

impl FieldRef {
    fn default_size() -> u32 {
        1024
    }

    /// The bake's seed under a preset seed.
    pub fn seed_under(&self, preset_seed: u64) -> u32 {
        self.seed
            .unwrap_or((preset_seed ^ (preset_seed >> 32)) as u32)
    }
}

/// A field reference resolved: its name and graph, with the reference's
/// parameter values as the graph's defaults.
#[derive(Debug, Clone)]
pub struct ResolvedField {
    pub name: String,
    pub graph: Graph,
}

/// The texture bindings a graph's `texture.sample` nodes name.
pub fn sampled_textures(graph: &Graph) -> Vec<String> {
    graph
        .nodes
        .iter()
        .filter(|n| n.kind == "texture.sample")
        .filter_map(|n| match n.settings.get("texture") {
            Some(rainforge_graph::document::Setting::Text(t)) => Some(t.clone()),
            _ => None,
        })
        .collect()
}

/// The names of a field graph's outputs.
pub fn output_names(graph: &Graph) -> Vec<String> {
    graph
        .nodes
        .iter()
        .filter(|n| n.kind == rainforge_graph::library::FIELD_OUTPUT)
        .map(|n| match n.settings.get("name") {
            Some(rainforge_graph::document::Setting::Text(t)) => t.clone(),
            _ => "out".to_string(),
        })
        .collect()
}

/// The graph behind a field reference (files relative to `base_dir`), its
/// parameter values applied; checks the size and that every output it
/// names exists. Errors name the field and the entry.
pub fn resolve(r: &FieldRef, base_dir: &Path) -> Result<ResolvedField, String> {
    let names = || {
        BUILTIN
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut graph = match builtin(&r.field) {
        Some(g) => g,
        None => {
            if !crate::common::is_safe_relative_path(&r.field) {
                return Err(format!(
                    "field {:?} is neither a built-in field ({}) nor a relative path to a field graph",
                    r.field,
                    names()
                ));
            }
            let path = base_dir.join(&r.field);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("field file {}: {e}", path.display()))?;
            Graph::from_ron(&text).map_err(|e| format!("field file {}:{e}", path.display()))?
        }
    };
    if graph.kind != rainforge_graph::document::GraphKind::Field {
        return Err(format!(
            "field {:?} is a {} graph, not a field",
            r.field, graph.kind
        ));
    }
    if !r.size.is_power_of_two() || !(MIN_SIZE..=MAX_SIZE).contains(&r.size) {
        return Err(format!(
            "field {:?}: size {} is not a power of two from {MIN_SIZE} to {MAX_SIZE}",
            r.field, r.size
        ));
    }
    crate::common::apply_parameters(&mut graph, &r.parameters, "field", &r.field)?;
    let outputs = output_names(&graph);
    for (binding, output) in &r.textures {
        if !outputs.contains(output) {
            return Err(format!(
                "field {:?}: textures.{binding}: the field has no output {output:?} (it has {})",
                r.field,
                outputs.join(", ")
            ));
        }
    }
    let name = if graph.name.is_empty() {
        Path::new(&r.field)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| r.field.clone())
    } else {
        graph.name.clone()
    };
    Ok(ResolvedField { name, graph })
}

/// (name, RON text) of each built-in field graph.
pub const BUILTIN: &[(&str, &str)] = &[
    ("asphalt", include_str!("../../examples/fields/asphalt.ron")),
    (
        "cobblestones",
        include_str!("../../examples/fields/cobblestones.ron"),
    ),
];

/// The built-in field graph `name`, parsed.
pub fn builtin(name: &str) -> Option<Graph> {
    BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .and_then(|(_, text)| Graph::from_ron(text).ok())
}

/// The bake cache's key of a resolved field at a size and seed: the tool's
/// version, the graph's semantic content (with the parameter values as its
/// defaults), the size and the seed.
pub fn cache_key(graph: &Graph, size: u32, seed: u32) -> String {
    use sha2::{Digest, Sha256};
    let text = format!(
        "rainforge {}\nfield {}\nsize {size}\nseed {seed}\n",
        crate::common::TOOL_VERSION,
        crate::common::graph_hash(graph)
    );
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The field a preset around a bare graph bakes (the library's presets,
/// the editor and `export` of a graph file): the built-in
/// asphalt, feeding every texture binding the graph samples that is named
/// after one of its outputs (`albedo`, `height`, `normal`, `roughness`,
/// `puddle_map`), at 1024 x 1024 and the preset's seed; none where the
/// graph samples no such texture.
pub fn defaults_for(graph: &Graph) -> Vec<FieldRef> {
    let Some(asphalt) = builtin("asphalt") else {
        return Vec::new();
    };
    let outputs = output_names(&asphalt);
    let textures: BTreeMap<String, String> = sampled_textures(graph)
        .into_iter()
        .filter(|t| outputs.contains(t))
        .map(|t| (t.clone(), t))
        .collect();
    if textures.is_empty() {
        return Vec::new();
    }
    vec![FieldRef {
        field: "asphalt".into(),
        size: FieldRef::default_size(),
        seed: None,
        parameters: BTreeMap::new(),
        textures,
    }]
}
