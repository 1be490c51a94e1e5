//! A scene binding file's document: the glTF it names, the bindings of its
//! surfaces to material graphs and the lanes it gives (the runtime's
//! `scene::file` reads the glTF and compiles the graphs).
//!
//! ```ron
//! (
//!     gltf: "street.glb",
//!     surfaces: [(match: "Road*", material: "wet-asphalt")],
//!     lanes: [(name: "north", points: [(1.75, 0.0, 9.0), (1.75, 0.0, 120.0)])],
//! )
//! ```

/// One binding of a scene file.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    #[serde(rename = "match")]
    pub pattern: String,
    pub material: String,
}

/// A lane of a scene binding.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneSpec {
    pub name: String,
    pub points: Vec<(f32, f32, f32)>,
}

/// A scene binding file.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub gltf: String,
    #[serde(default)]
    pub surfaces: Vec<SurfaceSpec>,
    /// Empty: the glTF's own lanes.
    #[serde(default)]
    pub lanes: Vec<LaneSpec>,
}

impl SceneSpec {
    /// Parses a binding's text; the message gives the line and column.
    pub fn from_ron(text: &str) -> Result<SceneSpec, String> {
        ron::from_str(text)
            .map_err(|e| format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code))
    }
}
