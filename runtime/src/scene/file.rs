//! A scene as a user names it: a glTF file (`.gltf`, `.glb`), or a scene
//! binding (`.ron`) that names one and binds its surfaces to material
//! graphs by glTF material or mesh name:
//!
//! ```ron
//! (
//!     gltf: "street.glb",
//!     surfaces: [
//!         (match: "Road*", material: "wet-asphalt"),
//!         (match: "Facade*", material: "porous_wet.ron"),
//!     ],
//!     lanes: [
//!         (name: "north", points: [(1.75, 0.0, 9.0), (1.75, 0.0, 120.0), (30.0, 0.0, 150.0)]),
//!     ],
//! )
//! ```
//!
//! Lanes are paths on the road's surface in metres, driven from the first
//! point to the last ([`super::traffic::Lane`]); any given take the place
//! of the lanes the glTF holds (nodes whose extras hold `"lane": [[x, y, z],
//! ...]`).
//!
//! A material is a built-in preset's name, or a graph, preset or bundle
//! file relative to the binding. Surfaces no binding names go to the
//! preset's material where they are named like a road and to the wet layer
//! otherwise ([`super::binding`]).

use crate::material::Material;
use crate::scene::Scene;
use crate::scene::binding::Binding;
use crate::scene::gltf_import::{ImportError, import};
use std::path::Path;

pub use rainforge_presets::scene_binding::{LaneSpec, SceneSpec, SurfaceSpec};

/// A scene read from a file with its bindings and their compiled graphs.
#[derive(Clone)]
pub struct LoadedScene {
    pub scene: Scene,
    pub bindings: Vec<Binding>,
    pub bound: Vec<Material>,
    pub warnings: Vec<String>,
}

/// Why a scene file cannot be used: the message names the file and the
/// place in it.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SceneError {
    #[error("{0}")]
    Import(#[from] ImportError),
    #[error("{file}: {message}")]
    Binding { file: String, message: String },
    #[error("{file}: cannot read: {message}")]
    Read { file: String, message: String },
}

/// Reads a `.gltf`/`.glb` scene, or a `.ron` scene binding and its glTF
/// and graphs.
pub fn load(path: &Path) -> Result<LoadedScene, SceneError> {
    let file = path.display().to_string();
    let is_ron = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    if !is_ron {
        let imported = import(path)?;
        return Ok(LoadedScene {
            scene: imported.scene,
            bindings: Vec::new(),
            bound: Vec::new(),
            warnings: imported.warnings,
        });
    }
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Read {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let spec = SceneSpec::from_ron(&text).map_err(|message| SceneError::Binding {
        file: file.clone(),
        message,
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut imported = import(&base.join(&spec.gltf))?;
    if !spec.lanes.is_empty() {
        imported.scene.lanes = spec
            .lanes
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let points = l
                    .points
                    .iter()
                    .map(|&(x, y, z)| glam::Vec3::new(x, y, z))
                    .collect();
                super::traffic::Lane::new(&l.name, points).map_err(|m| SceneError::Binding {
                    file: file.clone(),
                    message: format!("lanes[{i}]: {m}"),
                })
            })
            .collect::<Result<_, _>>()?;
    }
    let mut bindings = Vec::new();
    let mut bound = Vec::new();
    for (i, s) in spec.surfaces.iter().enumerate() {
        let fail = |message: String| SceneError::Binding {
            file: file.clone(),
            message: format!("surfaces[{i}] (match {:?}): {message}", s.pattern),
        };
        let hits = imported.scene.surfaces.iter().any(|surface| {
            let material = imported
                .scene
                .materials
                .get(surface.material)
                .map_or("", |m| m.name.as_str());
            super::binding::matches(&s.pattern, &surface.name)
                || super::binding::matches(&s.pattern, material)
        });
        if !hits {
            return Err(fail(format!(
                "no material or mesh of {} is named so",
                spec.gltf
            )));
        }
        let material = material_named(&s.material, base).map_err(fail)?;
        bindings.push(Binding {
            pattern: s.pattern.clone(),
            graph: bound.len(),
        });
        bound.push(material);
    }
    Ok(LoadedScene {
        scene: imported.scene,
        bindings,
        bound,
        warnings: imported.warnings,
    })
}

/// A built-in preset by name, or a graph, preset or bundle file.
fn material_named(name: &str, base: &Path) -> Result<Material, String> {
    if let Some(p) = rainforge_presets::library::get(name) {
        return crate::preset::material_of_preset(&p, Path::new(".")).map_err(|e| e.to_string());
    }
    let path = base.join(name);
    if !path.exists() {
        return Err(format!(
            "material {name:?} is neither a file beside the binding nor a built-in preset ({})",
            rainforge_presets::library::names().join(", ")
        ));
    }
    use rainforge_presets::document::Document;
    match Document::open(&path).map_err(|e| format!("material {name:?}: {e}"))? {
        Document::Graph(g) => {
            if g.kind != rainforge_graph::document::GraphKind::Material {
                return Err(format!(
                    "material {name:?} is a graph of another kind than material"
                ));
            }
            Material::of_graph(&g).map_err(|e| format!("material {name:?}: {e}"))
        }
        Document::Preset(loaded, dir) => {
            crate::preset::material_of_preset(&loaded.preset, &dir).map_err(|e| e.to_string())
        }
        Document::Bundle(b) => crate::preset::material_of_bundle(&b).map_err(|e| e.to_string()),
        other => Err(format!(
            "material {name:?} is {}, not a graph, preset or bundle",
            other.kind_name()
        )),
    }
}

/// The scene a frame draws: the file at `path` (a glTF or a binding, read
/// with [`load`]) or the built-in street, with `traffic`'s cars on its
/// lanes (none: no cars), its bindings and the graphs they bind.
pub fn scene_for(
    path: Option<&Path>,
    seed: u64,
    traffic: Option<&crate::scene::traffic::Traffic>,
) -> Result<LoadedScene, SceneError> {
    match path {
        Some(path) => {
            let mut loaded = load(path)?;
            // the traffic drives the scene's lanes
            loaded.scene.drive(seed, traffic);
            Ok(loaded)
        }
        None => Ok(LoadedScene {
            scene: crate::scene::build(&crate::scene::SceneOptions {
                seed,
                cars: traffic.is_some(),
                traffic: traffic.copied().unwrap_or_default(),
            }),
            bindings: Vec::new(),
            bound: Vec::new(),
            warnings: Vec::new(),
        }),
    }
}
