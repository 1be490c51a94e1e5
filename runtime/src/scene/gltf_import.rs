//! glTF 2.0 scenes (`.gltf` with its buffers and images, or `.glb`) read
//! into a [`Scene`]: the default scene's node hierarchy with its
//! transforms; every triangle primitive a surface (normals flat where the
//! asset has none, as the specification says; uvs planar in metres where
//! it has none; tangents from the uvs where it has none); materials'
//! metallic-roughness inputs (base colour factor and texture, metallic,
//! roughness and their texture, normal map, emission and its strength);
//! perspective cameras; `KHR_lights_punctual` point and spot lights, whose
//! candela become the renderer's units ([`CANDELA_PER_UNIT`]).
//!
//! Errors name the file and the place in it as a JSON pointer
//! (`/meshes/3/primitives/0`); sizes past [`Limits`] are refused before
//! anything is drawn. What the asset uses and rainforge does not read is
//! listed in [`Imported::warnings`].

use crate::scene::{
    CANDELA_PER_UNIT, Camera, Light, RoadVertex, Scene, Surface, SurfaceMaterial, SurfaceTextures,
};
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use std::path::Path;
use std::sync::Arc;

/// The extensions rainforge reads.
pub const READ_EXTENSIONS: [&str; 2] = ["KHR_lights_punctual", "KHR_materials_emissive_strength"];

/// What a scene may hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub triangles: usize,
    /// The longest side of a texture, texels.
    pub texture_side: u32,
    pub nodes: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            triangles: 20_000_000,
            texture_side: 8192,
            nodes: 200_000,
        }
    }
}

/// A scene read from a file, with what was left out.
#[derive(Debug, Clone)]
pub struct Imported {
    pub scene: Scene,
    /// Optional extensions the asset uses that rainforge does not read, and
    /// parts it skipped (non-triangle primitives, directional lights).
    pub warnings: Vec<String>,
}

/// Why a scene cannot be read: the file, the place in it, what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {}{message}", if pointer.is_empty() { String::new() } else { format!("{pointer}: ") })]
pub struct ImportError {
    pub file: String,
    /// A JSON pointer into the asset ("" for the whole file).
    pub pointer: String,
    pub message: String,
}

/// `meshes[3].primitives[0]` as `/meshes/3/primitives/0`.
fn pointer_of(path: &str) -> String {
    let mut out = String::new();
    for part in path.split('.') {
        let mut rest = part;
        while let Some(open) = rest.find('[') {
            let (name, tail) = rest.split_at(open);
            if !name.is_empty() {
                out.push('/');
                out.push_str(name);
            }
            let close = tail.find(']').unwrap_or(tail.len() - 1);
            out.push('/');
            out.push_str(&tail[1..close]);
            rest = &tail[close + 1..];
        }
        if !rest.is_empty() {
            out.push('/');
            out.push_str(rest);
        }
    }
    out
}

/// Reads the scene of `path` under the default [`Limits`].
pub fn import(path: &Path) -> Result<Imported, ImportError> {
    import_with(path, &Limits::default())
}

pub fn import_with(path: &Path, limits: &Limits) -> Result<Imported, ImportError> {
    let file = path.display().to_string();
    let fail = |pointer: &str, message: String| ImportError {
        file: file.clone(),
        pointer: pointer.to_string(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|e| fail("", format!("cannot read: {e}")))?;
    let gltf = gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| {
        let cut = match &e {
            gltf::Error::Deserialize(j) => j.is_eof(),
            gltf::Error::Binary(_) => true,
            _ => false,
        };
        let hint = if cut {
            " (the file ends before its content does: cut short or damaged?)"
        } else {
            ""
        };
        fail("", format!("not a glTF 2.0 asset: {e}{hint}"))
    })?;
    let doc = &gltf.document;
    let mut warnings = Vec::new();
    for (i, ext) in doc.extensions_required().enumerate() {
        if !READ_EXTENSIONS.contains(&ext) {
            return Err(fail(
                &format!("/extensionsRequired/{i}"),
                format!(
                    "requires extension {ext}, which rainforge does not read (it reads {})",
                    READ_EXTENSIONS.join(", ")
                ),
            ));
        }
    }
    for ext in doc.extensions_used() {
        if !READ_EXTENSIONS.contains(&ext) {
            warnings.push(format!(
                "{file}: uses extension {ext}, which rainforge does not read: it is left out"
            ));
        }
    }
    let json = doc.clone().into_json();
    let value = serde_json::to_value(&json).map_err(|e| fail("", e.to_string()))?;
    if let Some((pointer, message)) = dangling_reference(&value) {
        return Err(fail(&pointer, message));
    }
    // the validator indexes what it checks: a reference past its array
    // that the check above missed must not take the program down
    let validated = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| validate(&json)))
        .map_err(|_| fail("", "an index refers past its array".into()))?;
    if let Err(gltf::Error::Validation(errors)) = validated {
        let (p, e) = &errors[0];
        return Err(fail(&pointer_of(&p.to_string()), e.to_string()));
    }
    if doc.nodes().len() > limits.nodes {
        return Err(fail(
            "/nodes",
            format!(
                "{} nodes, more than the {} a scene may hold",
                doc.nodes().len(),
                limits.nodes
            ),
        ));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = gltf::import_buffers(doc, Some(base), gltf.blob.clone()).map_err(|e| {
        let which = doc
            .buffers()
            .find(|b| match b.source() {
                gltf::buffer::Source::Bin => gltf.blob.is_none(),
                gltf::buffer::Source::Uri(uri) => {
                    !uri.starts_with("data:") && !base.join(uri).exists()
                }
            })
            .map(|b| format!("/buffers/{}", b.index()))
            .unwrap_or_else(|| "/buffers".into());
        fail(&which, format!("cannot read the buffer: {e}"))
    })?;
    for (i, (b, data)) in doc.buffers().zip(&buffers).enumerate() {
        if data.len() < b.length() {
            return Err(fail(
                &format!("/buffers/{i}"),
                format!(
                    "holds {} bytes of the {} it declares",
                    data.len(),
                    b.length()
                ),
            ));
        }
    }
    let materials = read_materials(doc, base, &buffers, limits, &fail)?;
    let default_material = materials.len();
    let mut scene = Scene {
        materials,
        ..Default::default()
    };
    scene.materials.push(SurfaceMaterial {
        metallic: 1.0,
        roughness: 1.0,
        ..SurfaceMaterial::plain("(default)", Vec3::ONE, 1.0)
    });
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => Vec::new(),
    };
    let mut triangles = 0usize;
    let mut todo: Vec<(gltf::Node, Mat4)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY))
        .collect();
    let mut visited = 0usize;
    // each camera node's parent transform and its camera's name and field
    // of view, for its animation
    let mut camera_nodes: std::collections::HashMap<usize, (Mat4, String, f32)> =
        Default::default();
    // the mesh and primitive each surface is an instance of
    let mut instance_of: Vec<(usize, usize)> = Vec::new();
    while let Some((node, parent)) = todo.pop() {
        visited += 1;
        if visited > limits.nodes {
            return Err(fail(
                "/nodes",
                "the node hierarchy has a cycle or is too deep".into(),
            ));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                let at = format!("/meshes/{}/primitives/{}", mesh.index(), prim.index());
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    warnings.push(format!(
                        "{file}: {at}: {:?} primitives are not drawn",
                        prim.mode()
                    ));
                    continue;
                }
                let (vertices, indices) =
                    read_primitive(&prim, &buffers, world).map_err(|m| fail(&at, m))?;
                triangles += indices.len() / 3;
                if triangles > limits.triangles {
                    return Err(fail(
                        &at,
                        format!(
                            "the scene passes {} triangles, the most it may hold",
                            limits.triangles
                        ),
                    ));
                }
                let name = mesh
                    .name()
                    .or(node.name())
                    .map(String::from)
                    .unwrap_or_else(|| format!("mesh.{}", mesh.index()));
                instance_of.push((mesh.index(), prim.index()));
                scene.surfaces.push(Surface {
                    name,
                    material: prim.material().index().unwrap_or(default_material),
                    vertices,
                    indices,
                });
            }
        }
        if let Some(points) = extras_value(node.extras(), "lane") {
            let at = format!("/nodes/{}/extras/lane", node.index());
            let name = node
                .name()
                .map(String::from)
                .unwrap_or_else(|| format!("lane.{}", node.index()));
            let lane = lane_of(&points, world, &name).map_err(|m| fail(&at, m))?;
            scene.lanes.push(lane);
        }
        if let Some(cam) = node.camera() {
            match cam.projection() {
                gltf::camera::Projection::Perspective(p) => {
                    let position = world.transform_point3(Vec3::ZERO);
                    let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
                    let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
                    let name = cam
                        .name()
                        .or(node.name())
                        .map(String::from)
                        .unwrap_or_else(|| format!("camera.{}", cam.index()));
                    let fov_y = p.yfov().to_degrees().clamp(1.0, 170.0);
                    camera_nodes.insert(node.index(), (parent, name.clone(), fov_y));
                    scene.cameras.push((
                        name,
                        Camera {
                            position,
                            target: position + forward,
                            up,
                            fov_y,
                            projection: None,
                        },
                    ));
                }
                gltf::camera::Projection::Orthographic(_) => warnings.push(format!(
                    "{file}: /cameras/{}: orthographic cameras are not read",
                    cam.index()
                )),
            }
        }
        if let Some(light) = node.light() {
            let at = format!("/extensions/KHR_lights_punctual/lights/{}", light.index());
            let color = Vec3::from(light.color()) * light.intensity() / CANDELA_PER_UNIT;
            let range = light
                .range()
                .unwrap_or_else(|| (color.max_element() / 0.05).sqrt())
                .max(0.1);
            let position = world.transform_point3(Vec3::ZERO);
            let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
            let night_only = extras_flag(light.extras(), "night_only");
            let spot = match light.kind() {
                gltf::khr_lights_punctual::Kind::Point => None,
                gltf::khr_lights_punctual::Kind::Spot {
                    outer_cone_angle, ..
                } => Some((direction, outer_cone_angle.cos())),
                gltf::khr_lights_punctual::Kind::Directional => {
                    warnings.push(format!(
                        "{file}: {at}: directional lights are not read (the weather sets the sun)"
                    ));
                    continue;
                }
            };
            scene.lights.push(Light {
                position,
                color,
                range,
                spot,
                night_only,
            });
        }
        // depth first, in the asset's order
        let children: Vec<gltf::Node> = node.children().collect();
        for child in children.into_iter().rev() {
            todo.push((child, world));
        }
    }
    scene.surfaces = batch_instances(std::mem::take(&mut scene.surfaces), &instance_of);
    scene.camera_paths = camera_animations(doc, &buffers, &camera_nodes, &mut warnings, &file)
        .map_err(|(pointer, message)| fail(&pointer, message))?;
    if scene
        .surfaces
        .iter()
        .all(|s| s.material != default_material)
    {
        scene.materials.pop();
    }
    Ok(Imported { scene, warnings })
}

/// Side of the squares (metres, over x and z) whose instances of a mesh
/// are drawn as one.
pub const BATCH_M: f32 = 32.0;

/// The instances of a mesh (nodes that share a mesh primitive, of one
/// material and name) joined into one surface per [`BATCH_M`] square their
/// centres stand in: one draw each, culled and made coarser square by
/// square. Surfaces no other shares a primitive with stay as they are, in
/// order; a batch takes the place of its first instance.
fn batch_instances(surfaces: Vec<Surface>, instance_of: &[(usize, usize)]) -> Vec<Surface> {
    use std::collections::HashMap;
    let mut count: HashMap<(usize, usize), usize> = HashMap::new();
    for k in instance_of {
        *count.entry(*k).or_default() += 1;
    }
    type Key = ((usize, usize), usize, String, (i64, i64));
    let mut batch_at: HashMap<Key, usize> = HashMap::new();
    let mut out: Vec<Surface> = Vec::new();
    for (s, k) in surfaces.into_iter().zip(instance_of) {
        if count[k] < 2 {
            out.push(s);
            continue;
        }
        let (lo, hi) = s.bounds();
        let c = (lo + hi) * 0.5;
        let square = (
            (c.x / BATCH_M).floor() as i64,
            (c.z / BATCH_M).floor() as i64,
        );
        let key = (*k, s.material, s.name.clone(), square);
        match batch_at.get(&key) {
            Some(&i) => {
                let b = &mut out[i];
                let first = b.vertices.len() as u32;
                b.vertices.extend_from_slice(&s.vertices);
                b.indices.extend(s.indices.iter().map(|i| first + i));
            }
            None => {
                batch_at.insert(key, out.len());
                out.push(s);
            }
        }
    }
    out
}

/// Keys of one animated property: times (s) and values.
struct Track<T> {
    times: Vec<f32>,
    values: Vec<T>,
    step: bool,
}

impl<T: Copy> Track<T> {
    /// The value at `t`: held before the first key and after the last,
    /// the last key's at or before `t` for a step track, `mix` between
    /// the two around it otherwise.
    fn at(&self, t: f32, mix: impl Fn(T, T, f32) -> T) -> T {
        let i = self.times.partition_point(|&k| k <= t);
        if i == 0 {
            return self.values[0];
        }
        if i == self.times.len() || self.step {
            return self.values[i - 1];
        }
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        mix(self.values[i - 1], self.values[i], (t - t0) / (t1 - t0))
    }
}

/// A camera's name and its keys (seconds, camera).
type CameraPath = (String, Vec<(f32, Camera)>);

/// Keys between which the camera's path is linear: each animation key and
/// this many points between two (a turn is a slerp in glTF).
const CAMERA_SUBKEYS: usize = 8;

/// The camera paths of animations that move camera nodes (translation and
/// rotation; the node's other transforms and its parents' as they stand),
/// by camera name. An error is a JSON pointer and a message.
fn camera_animations(
    doc: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    cameras: &std::collections::HashMap<usize, (Mat4, String, f32)>,
    warnings: &mut Vec<String>,
    file: &str,
) -> Result<Vec<CameraPath>, (String, String)> {
    use glam::Quat;
    use gltf::animation::util::ReadOutputs;
    use gltf::animation::{Interpolation, Property};
    type Tracks = (Option<Track<Vec3>>, Option<Track<Quat>>);
    let mut moved: std::collections::BTreeMap<usize, Tracks> = Default::default();
    for anim in doc.animations() {
        for channel in anim.channels() {
            let node = channel.target().node().index();
            if !cameras.contains_key(&node) {
                continue;
            }
            let sampler = channel.sampler();
            let at = format!("/animations/{}/samplers/{}", anim.index(), sampler.index());
            let reader = channel.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let times: Vec<f32> = reader
                .read_inputs()
                .ok_or((
                    format!("{at}/input"),
                    "cannot read the key times".to_string(),
                ))?
                .collect();
            if times.is_empty() || times.windows(2).any(|w| !(w[1] > w[0])) || !times[0].is_finite()
            {
                return Err((
                    format!("{at}/input"),
                    "key times must be finite and rise strictly".into(),
                ));
            }
            let cubic = sampler.interpolation() == Interpolation::CubicSpline;
            if cubic {
                warnings.push(format!(
                    "{file}: {at}: cubic-spline keys are read as linear between their values"
                ));
            }
            let step = sampler.interpolation() == Interpolation::Step;
            // a cubic spline's outputs are (in-tangent, value, out-tangent)
            fn pick<T: Copy>(v: Vec<T>, cubic: bool) -> Vec<T> {
                if cubic {
                    v.chunks(3).filter_map(|c| c.get(1).copied()).collect()
                } else {
                    v
                }
            }
            let wrong = || {
                (
                    format!("{at}/output"),
                    format!(
                        "holds another number of keys than its {} times",
                        times.len()
                    ),
                )
            };
            let entry = moved.entry(node).or_insert((None, None));
            match (channel.target().property(), reader.read_outputs()) {
                (Property::Translation, Some(ReadOutputs::Translations(t))) => {
                    let values: Vec<Vec3> = pick(t.map(Vec3::from).collect(), cubic);
                    if values.len() != times.len() {
                        return Err(wrong());
                    }
                    entry.0 = Some(Track {
                        times,
                        values,
                        step,
                    });
                }
                (Property::Rotation, Some(ReadOutputs::Rotations(r))) => {
                    let values: Vec<Quat> = pick(
                        r.into_f32()
                            .map(|q| Quat::from_array(q).normalize())
                            .collect(),
                        cubic,
                    );
                    if values.len() != times.len() {
                        return Err(wrong());
                    }
                    entry.1 = Some(Track {
                        times,
                        values,
                        step,
                    });
                }
                (Property::Scale, _) => {}
                (p, _) => warnings.push(format!(
                    "{file}: {at}: a camera's {p:?} animation is not read"
                )),
            }
        }
    }
    let mut paths = Vec::new();
    for (node, (translation, rotation)) in moved {
        if translation.is_none() && rotation.is_none() {
            continue;
        }
        let (parent, name, fov_y) = &cameras[&node];
        let (scale, r0, t0) = doc
            .nodes()
            .nth(node)
            .map(|n| {
                let (t, r, s) = n.transform().decomposed();
                (Vec3::from(s), Quat::from_array(r), Vec3::from(t))
            })
            .unwrap_or((Vec3::ONE, Quat::IDENTITY, Vec3::ZERO));
        let mut keys: Vec<f32> = translation
            .iter()
            .flat_map(|t| t.times.iter().copied())
            .chain(rotation.iter().flat_map(|r| r.times.iter().copied()))
            .collect();
        keys.sort_by(f32::total_cmp);
        keys.dedup();
        let mut times = Vec::new();
        for w in keys.windows(2) {
            for k in 0..=CAMERA_SUBKEYS {
                times.push(w[0] + (w[1] - w[0]) * k as f32 / (CAMERA_SUBKEYS + 1) as f32);
            }
        }
        times.push(*keys.last().unwrap());
        let path = times
            .into_iter()
            .map(|t| {
                let p = translation
                    .as_ref()
                    .map_or(t0, |tr| tr.at(t, |a, b, s| a.lerp(b, s)));
                let q = rotation
                    .as_ref()
                    .map_or(r0, |tr| tr.at(t, |a, b, s| a.slerp(b, s)));
                let world = *parent * Mat4::from_scale_rotation_translation(scale, q, p);
                let position = world.transform_point3(Vec3::ZERO);
                let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
                let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
                (
                    t,
                    Camera {
                        position,
                        target: position + forward,
                        up,
                        fov_y: *fov_y,
                        projection: None,
                    },
                )
            })
            .collect();
        paths.push((name.clone(), path));
    }
    Ok(paths)
}

/// The first index of the asset that refers past the array it indexes.
fn dangling_reference(root: &serde_json::Value) -> Option<(String, String)> {
    let len = |key: &str| {
        root.get(key)
            .and_then(|v| v.as_array())
            .map_or(0, |a| a.len())
    };
    let check = |at: String, v: Option<&serde_json::Value>, target: &str| {
        let i = v?.as_u64()? as usize;
        (i >= len(target)).then(|| {
            (
                at,
                format!("refers to {target} {i}, and the asset has {}", len(target)),
            )
        })
    };
    let items = |key: &str| {
        root.get(key)
            .and_then(|v| v.as_array())
            .cloned()
            .unwrap_or_default()
            .into_iter()
            .enumerate()
    };
    for (i, m) in items("meshes") {
        let prims = m
            .get("primitives")
            .and_then(|p| p.as_array())
            .cloned()
            .unwrap_or_default();
        for (j, p) in prims.iter().enumerate() {
            let at = format!("/meshes/{i}/primitives/{j}");
            if let Some(attrs) = p.get("attributes").and_then(|a| a.as_object()) {
                for (name, v) in attrs {
                    if let Some(e) = check(format!("{at}/attributes/{name}"), Some(v), "accessors")
                    {
                        return Some(e);
                    }
                }
            }
            for (key, target) in [("indices", "accessors"), ("material", "materials")] {
                if let Some(e) = check(format!("{at}/{key}"), p.get(key), target) {
                    return Some(e);
                }
            }
        }
    }
    for (i, a) in items("accessors") {
        if let Some(e) = check(
            format!("/accessors/{i}/bufferView"),
            a.get("bufferView"),
            "bufferViews",
        ) {
            return Some(e);
        }
    }
    for (i, v) in items("bufferViews") {
        if let Some(e) = check(
            format!("/bufferViews/{i}/buffer"),
            v.get("buffer"),
            "buffers",
        ) {
            return Some(e);
        }
    }
    for (i, img) in items("images") {
        if let Some(e) = check(
            format!("/images/{i}/bufferView"),
            img.get("bufferView"),
            "bufferViews",
        ) {
            return Some(e);
        }
    }
    for (i, t) in items("textures") {
        if let Some(e) = check(format!("/textures/{i}/source"), t.get("source"), "images") {
            return Some(e);
        }
    }
    for (i, m) in items("materials") {
        let pbr = m.get("pbrMetallicRoughness");
        let slots = [
            (
                "pbrMetallicRoughness/baseColorTexture",
                pbr.and_then(|p| p.get("baseColorTexture")),
            ),
            (
                "pbrMetallicRoughness/metallicRoughnessTexture",
                pbr.and_then(|p| p.get("metallicRoughnessTexture")),
            ),
            ("normalTexture", m.get("normalTexture")),
            ("occlusionTexture", m.get("occlusionTexture")),
            ("emissiveTexture", m.get("emissiveTexture")),
        ];
        for (key, t) in slots {
            if let Some(e) = check(
                format!("/materials/{i}/{key}/index"),
                t.and_then(|t| t.get("index")),
                "textures",
            ) {
                return Some(e);
            }
        }
    }
    for (i, n) in items("nodes") {
        for (key, target) in [("mesh", "meshes"), ("camera", "cameras")] {
            if let Some(e) = check(format!("/nodes/{i}/{key}"), n.get(key), target) {
                return Some(e);
            }
        }
        let children = n
            .get("children")
            .and_then(|c| c.as_array())
            .cloned()
            .unwrap_or_default();
        for (k, c) in children.iter().enumerate() {
            if let Some(e) = check(format!("/nodes/{i}/children/{k}"), Some(c), "nodes") {
                return Some(e);
            }
        }
    }
    for (i, sc) in items("scenes") {
        let nodes = sc
            .get("nodes")
            .and_then(|c| c.as_array())
            .cloned()
            .unwrap_or_default();
        for (k, c) in nodes.iter().enumerate() {
            if let Some(e) = check(format!("/scenes/{i}/nodes/{k}"), Some(c), "nodes") {
                return Some(e);
            }
        }
    }
    check("/scene".into(), root.get("scene"), "scenes")
}

/// glTF's own validation of a document, as its importer runs it.
fn validate(json: &gltf::json::Root) -> Result<(), gltf::Error> {
    let mut errors = Vec::new();
    gltf::json::validation::Validate::validate(
        json,
        json,
        gltf::json::Path::new,
        &mut |path, error| errors.push((path(), error)),
    );
    if errors.is_empty() {
        Ok(())
    } else {
        Err(gltf::Error::Validation(errors))
    }
}

fn extras_flag(extras: &gltf::json::Extras, key: &str) -> bool {
    extras_value(extras, key)
        .and_then(|b| b.as_bool())
        .unwrap_or(false)
}

fn extras_value(extras: &gltf::json::Extras, key: &str) -> Option<serde_json::Value> {
    extras
        .as_ref()
        .and_then(|raw| serde_json::from_str::<serde_json::Value>(raw.get()).ok())
        .and_then(|mut v| v.get_mut(key).map(serde_json::Value::take))
}

/// A lane from a node's extras: `"lane": [[x, y, z], ...]`, points on the
/// road's surface in the node's space, driven from the first to the last.
fn lane_of(
    points: &serde_json::Value,
    world: Mat4,
    name: &str,
) -> Result<crate::scene::traffic::Lane, String> {
    let list = points
        .as_array()
        .ok_or("a lane is a list of [x, y, z] points")?;
    let mut out = Vec::with_capacity(list.len());
    for (i, p) in list.iter().enumerate() {
        let xyz: Option<Vec<f32>> = p.as_array().filter(|a| a.len() == 3).map(|a| {
            a.iter()
                .filter_map(|v| v.as_f64())
                .map(|v| v as f32)
                .collect()
        });
        match xyz {
            Some(v) if v.len() == 3 => {
                out.push(world.transform_point3(Vec3::new(v[0], v[1], v[2])))
            }
            _ => return Err(format!("point {i} is not [x, y, z] in metres")),
        }
    }
    crate::scene::traffic::Lane::new(name, out)
}

/// The triangles of a primitive in world space: its vertices shared as the
/// asset shares them where it gives every attribute the vertex stage reads
/// (normals, uvs, tangents), three of their own a triangle where the flat
/// normals, planar uvs or tangents are made here. Degenerate triangles are
/// left out.
fn read_primitive(
    prim: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
    world: Mat4,
) -> Result<(Vec<RoadVertex>, Vec<u32>), String> {
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or("the primitive has no POSITION")?
        .map(Vec3::from)
        .collect();
    let n = positions.len();
    let normals: Option<Vec<Vec3>> = reader.read_normals().map(|r| r.map(Vec3::from).collect());
    let uvs: Option<Vec<Vec2>> = reader
        .read_tex_coords(0)
        .map(|r| r.into_f32().map(Vec2::from).collect());
    let tangents: Option<Vec<Vec4>> = reader.read_tangents().map(|r| r.map(Vec4::from).collect());
    for (what, len) in [
        ("NORMAL", normals.as_ref().map(|v| v.len())),
        ("TEXCOORD_0", uvs.as_ref().map(|v| v.len())),
        ("TANGENT", tangents.as_ref().map(|v| v.len())),
    ] {
        if let Some(len) = len
            && len != n
        {
            return Err(format!("{what} has {len} elements, POSITION {n}"));
        }
    }
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if let Some(bad) = indices.iter().find(|&&i| i as usize >= n) {
        return Err(format!("index {bad} is past the {n} vertices"));
    }
    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    // a mirroring transform turns the winding
    let flip = Mat3::from_mat4(world).determinant() < 0.0;
    if let (Some(normals), Some(uvs), Some(tangents)) = (&normals, &uvs, &tangents) {
        let p: Vec<Vec3> = positions
            .iter()
            .map(|q| world.transform_point3(*q))
            .collect();
        let vertices = (0..n)
            .map(|i| {
                let normal = (normal_matrix * normals[i]).normalize_or_zero();
                let d = (Mat3::from_mat4(world) * tangents[i].truncate()).normalize_or_zero();
                RoadVertex {
                    position: p[i].to_array(),
                    normal: normal.to_array(),
                    uv: uvs[i].to_array(),
                    tangent: [d.x, d.y, d.z, tangents[i].w],
                }
            })
            .collect();
        let mut kept = Vec::with_capacity(indices.len());
        for tri in indices.chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]];
            let (pa, pb, pc) = (p[a as usize], p[b as usize], p[c as usize]);
            if (pb - pa).cross(pc - pa).normalize_or_zero() == Vec3::ZERO {
                continue;
            }
            kept.extend(if flip { [a, c, b] } else { [a, b, c] });
        }
        return Ok((vertices, kept));
    }
    let mut out = Vec::with_capacity(indices.len());
    for tri in indices.chunks_exact(3) {
        let mut tri = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        if flip {
            tri.swap(1, 2);
        }
        let p = tri.map(|i| world.transform_point3(positions[i]));
        let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        if face == Vec3::ZERO {
            continue;
        }
        // flat normals where the asset has none; planar uvs in metres
        // across the face's two largest axes
        let planar = |q: Vec3| {
            let a = face.abs();
            if a.y >= a.x && a.y >= a.z {
                Vec2::new(q.x, q.z)
            } else if a.x >= a.z {
                Vec2::new(q.z, q.y)
            } else {
                Vec2::new(q.x, q.y)
            }
        };
        let uv = tri.map(|i| uvs.as_ref().map_or(Vec2::ZERO, |u| u[i]));
        let uv = if uvs.is_some() {
            uv
        } else {
            [planar(p[0]), planar(p[1]), planar(p[2])]
        };
        let face_tangent = triangle_tangent(p, uv, face);
        for k in 0..3 {
            let i = tri[k];
            let normal = normals
                .as_ref()
                .map(|v| (normal_matrix * v[i]).normalize_or_zero())
                .filter(|v| *v != Vec3::ZERO)
                .unwrap_or(face);
            let tangent = tangents
                .as_ref()
                .map(|t| {
                    let d = Mat3::from_mat4(world) * t[i].truncate();
                    (d.normalize_or_zero(), t[i].w)
                })
                .filter(|(d, _)| *d != Vec3::ZERO)
                .unwrap_or(face_tangent);
            out.push(RoadVertex {
                position: p[k].to_array(),
                normal: normal.to_array(),
                uv: uv[k].to_array(),
                tangent: [tangent.0.x, tangent.0.y, tangent.0.z, tangent.1],
            });
        }
    }
    let indices = (0..out.len() as u32).collect();
    Ok((out, indices))
}

/// A triangle's tangent along +u and the sign of its bitangent (+v).
fn triangle_tangent(p: [Vec3; 3], uv: [Vec2; 3], n: Vec3) -> (Vec3, f32) {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let det = d1.x * d2.y - d2.x * d1.y;
    if det.abs() < 1e-12 {
        let t = n.any_orthonormal_vector();
        return (t, 1.0);
    }
    let r = 1.0 / det;
    let t = ((e1 * d2.y - e2 * d1.y) * r).normalize_or_zero();
    let b = (e2 * d1.x - e1 * d2.x) * r;
    let t = (t - n * n.dot(t)).normalize_or_zero();
    let w = if n.cross(t).dot(b) < 0.0 { -1.0 } else { 1.0 };
    (
        if t == Vec3::ZERO {
            n.any_orthonormal_vector()
        } else {
            t
        },
        w,
    )
}

type Fail<'a> = dyn Fn(&str, String) -> ImportError + 'a;

fn read_materials(
    doc: &gltf::Document,
    base: &Path,
    buffers: &[gltf::buffer::Data],
    limits: &Limits,
    fail: &Fail,
) -> Result<Vec<SurfaceMaterial>, ImportError> {
    // images decoded once, when a material uses them
    let mut images: Vec<Option<Arc<image::RgbaImage>>> = vec![None; doc.images().len()];
    let mut image = |tex: gltf::Texture,
                     at: String|
     -> Result<Arc<image::RgbaImage>, ImportError> {
        let src = tex.source();
        let i = src.index();
        if let Some(img) = &images[i] {
            return Ok(img.clone());
        }
        let at_image = format!("/images/{i}");
        let bytes: Vec<u8> = match src.source() {
            gltf::image::Source::View { view, .. } => {
                let data = &buffers[view.buffer().index()].0;
                let (start, end) = (view.offset(), view.offset() + view.length());
                data.get(start..end)
                    .ok_or_else(|| fail(&at_image, "its buffer view is past its buffer".into()))?
                    .to_vec()
            }
            gltf::image::Source::Uri { uri, .. } => {
                if uri.starts_with("data:") {
                    let comma = uri
                        .find(',')
                        .ok_or_else(|| fail(&at_image, "a data uri without data".into()))?;
                    base64_decode(&uri[comma + 1..])
                        .ok_or_else(|| fail(&at_image, "bad base64 data".into()))?
                } else {
                    let file = base.join(percent_decode(uri));
                    std::fs::read(&file).map_err(|e| {
                        fail(&at_image, format!("cannot read {}: {e}", file.display()))
                    })?
                }
            }
        };
        let reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .map_err(|e| fail(&at_image, e.to_string()))?;
        let (w, h) = reader
            .into_dimensions()
            .map_err(|e| fail(&at_image, format!("cannot decode the image: {e}")))?;
        if w.max(h) > limits.texture_side {
            return Err(fail(
                &at_image,
                format!(
                    "{w}x{h} texels, past the {} a texture side may have ({at} uses it)",
                    limits.texture_side
                ),
            ));
        }
        let img = image::load_from_memory(&bytes)
            .map_err(|e| fail(&at_image, format!("cannot decode the image: {e}")))?
            .to_rgba8();
        let img = Arc::new(img);
        images[i] = Some(img.clone());
        Ok(img)
    };
    let mut out = Vec::new();
    for m in doc.materials() {
        let i = m.index().unwrap_or(out.len());
        let at = format!("/materials/{i}");
        let pbr = m.pbr_metallic_roughness();
        let strength = m.emissive_strength().unwrap_or(1.0);
        let mut textures = SurfaceTextures::default();
        if let Some(t) = pbr.base_color_texture() {
            textures.base_color = Some(image(t.texture(), at.clone())?);
        }
        if let Some(t) = pbr.metallic_roughness_texture() {
            textures.metallic_roughness = Some(image(t.texture(), at.clone())?);
        }
        if let Some(t) = m.normal_texture() {
            textures.normal = Some(image(t.texture(), at.clone())?);
        }
        if let Some(t) = m.emissive_texture() {
            textures.emissive = Some(image(t.texture(), at.clone())?);
        }
        out.push(SurfaceMaterial {
            name: m
                .name()
                .map(String::from)
                .unwrap_or_else(|| format!("material.{i}")),
            base_color: pbr.base_color_factor(),
            metallic: pbr.metallic_factor(),
            roughness: pbr.roughness_factor(),
            emissive: m.emissive_factor().map(|e| e * strength),
            night_only: extras_flag(m.extras(), "night_only"),
            normal_scale: m.normal_texture().map_or(1.0, |t| t.scale()),
            textures,
        });
    }
    Ok(out)
}

fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        // on bytes: a '%' before a multi-byte character is left as it is
        if b[i] == b'%'
            && i + 2 < b.len()
            && let Ok(hex) = std::str::from_utf8(&b[i + 1..i + 3])
            && let Ok(v) = u8::from_str_radix(hex, 16)
        {
            out.push(v);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    };
    let clean: Vec<u8> = s
        .bytes()
        .filter(|c| !c.is_ascii_whitespace() && *c != b'=')
        .collect();
    let mut out = Vec::with_capacity(clean.len() * 3 / 4);
    for chunk in clean.chunks(4) {
        let mut acc = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            acc |= val(c)? << (18 - 6 * k);
        }
        let bytes = acc.to_be_bytes();
        out.extend(&bytes[1..chunk.len()]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_paths_become_json_pointers() {
        assert_eq!(
            pointer_of("meshes[3].primitives[0]"),
            "/meshes/3/primitives/0"
        );
        assert_eq!(
            pointer_of("meshes[3].primitives[0].attributes"),
            "/meshes/3/primitives/0/attributes"
        );
        assert_eq!(pointer_of("nodes[12]"), "/nodes/12");
    }

    #[test]
    fn uris_decode_without_panicking_on_any_text() {
        assert_eq!(percent_decode("a%20b.png"), "a b.png");
        assert_eq!(percent_decode("%é.png"), "%é.png");
        assert_eq!(percent_decode("x%4"), "x%4");
        // a multi-byte character inside the two digits
        assert_eq!(percent_decode("%aé"), "%aé");
    }

    #[test]
    fn base64_decodes() {
        assert_eq!(base64_decode("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64_decode("aGk=").unwrap(), b"hi");
    }
}
