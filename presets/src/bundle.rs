//! Bundles: what the runtime loads. A folder with
//!
//! - `preset.ron` — the preset (textures pointing into `textures/`);
//! - `shader.wgsl` — the compiled, naga-validated material;
//! - `interface.ron` — uniform layout and texture bindings;
//! - `textures/NAME.png` — the textures the shader samples;
//! - `effects/NAME.ron`, `effects/NAME.wgsl`, `effects/NAME.interface.ron` —
//!   each effect the preset runs: its graph (the preset's parameter values
//!   as defaults), its compiled module and its interface;
//! - `scene/NAME.glb` — the scene the preset is drawn on, where it names one;
//! - `manifest.ron` — bundle version, tool version, and every file with its
//!   size and SHA-256.
//!
//! Export writes everything into a temporary folder beside the target and
//! renames it into place, so a failed export leaves nothing. Loading checks
//! the manifest, every path (relative, inside the bundle, no links), size and
//! hash, texture dimensions and the shader before it returns anything.

use crate::preset::{Preset, PresetError, PresetKind, TOOL_VERSION, hex, is_safe_relative_path};
use rainforge_codegen::Interface;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub const BUNDLE_VERSION: u32 = 1;
/// Largest file a bundle may hold, bytes.
pub const MAX_FILE_BYTES: u64 = 256 << 20;
/// Largest manifest, bytes.
pub const MAX_MANIFEST_BYTES: u64 = 1 << 20;
/// Largest texture side, pixels.
pub const MAX_TEXTURE_SIDE: u32 = 8192;

pub const MANIFEST: &str = "manifest.ron";
pub const PRESET: &str = "preset.ron";
pub const SHADER: &str = "shader.wgsl";
pub const INTERFACE: &str = "interface.ron";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileEntry {
    pub path: String,
    pub size: u64,
    pub sha256: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub bundle_version: u32,
    pub tool_version: String,
    pub preset_schema_version: u32,
    pub contract_version: u32,
    pub name: String,
    pub files: Vec<FileEntry>,
}

#[derive(Debug, thiserror::Error)]
pub enum BundleError {
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}: already exists (choose another folder, or replace it with --force)", .0.display())]
    Exists(PathBuf),
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
    #[error("{}: {error}", path.display())]
    Preset { path: PathBuf, error: PresetError },
    #[error("{}: {message}", path.display())]
    Compile { path: PathBuf, message: String },
}

impl BundleError {
    /// Whether the error is about the environment (files that cannot be read
    /// or written, a target in the way) rather than the content.
    pub fn is_io(&self) -> bool {
        matches!(self, BundleError::Io { .. } | BundleError::Exists(_))
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BundleError + '_ {
    move |error| BundleError::Io {
        path: path.to_path_buf(),
        error,
    }
}

fn invalid(path: &Path, message: impl Into<String>) -> BundleError {
    BundleError::Invalid {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn sha256(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Width and height of an image file, checked against the limits.
fn texture_dimensions(path: &Path) -> Result<(u32, u32), BundleError> {
    let reader = image::ImageReader::open(path)
        .map_err(io(path))?
        .with_guessed_format()
        .map_err(io(path))?;
    if reader.format() != Some(image::ImageFormat::Png) {
        return Err(invalid(path, "not a PNG image (textures must be PNG)"));
    }
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| invalid(path, format!("unreadable PNG: {e}")))?;
    if w == 0 || h == 0 || w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
        return Err(invalid(
            path,
            format!("texture is {w}x{h}; each side must be 1 to {MAX_TEXTURE_SIDE} pixels"),
        ));
    }
    Ok((w, h))
}

fn check_file_size(path: &Path, limit: u64) -> Result<u64, BundleError> {
    let meta = std::fs::symlink_metadata(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            invalid(path, "missing")
        } else {
            BundleError::Io {
                path: path.to_path_buf(),
                error: e,
            }
        }
    })?;
    if !meta.file_type().is_file() {
        return Err(invalid(
            path,
            "not a regular file (links and folders are refused)",
        ));
    }
    if meta.len() > limit {
        return Err(invalid(
            path,
            format!("{} bytes, more than the limit of {limit}", meta.len()),
        ));
    }
    Ok(meta.len())
}

/// The file stem inside a bundle for the `i`-th effect or field named
/// `name`: letters, digits, `-` and `_` kept, the rest `_`; the index
/// appended where that is empty or `taken`.
pub fn file_stem(name: &str, i: usize, taken: impl Fn(&str) -> bool) -> String {
    let stem: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if stem.is_empty() || taken(&stem) {
        format!("{stem}{i}")
    } else {
        stem
    }
}

/// A field of the preset, baked for its bundle (the bake needs a GPU: the
/// runtime's `fields::bake_for_bundle` makes these).
#[derive(Debug, Clone)]
pub struct BakedField {
    /// File stem under `fields/` in the bundle.
    pub stem: String,
    /// The field graph as baked (RON, its parameter values as defaults).
    pub graph: String,
    /// What was baked: field, size, seed, cache key (JSON).
    pub record: String,
    /// Texture binding -> PNG bytes of the output that feeds it.
    pub textures: BTreeMap<String, Vec<u8>>,
    /// The pictures its `field.image` nodes read: file (relative to the
    /// graph) -> bytes, copied beside the graph (and hashed in the
    /// manifest with every file).
    pub images: BTreeMap<String, Vec<u8>>,
}

/// Exports `preset` (whose textures are relative to `base_dir`) as a bundle
/// folder `out`; `fields` are its fields, baked (one per entry of
/// `preset.fields`, in order). The bundle holds the baked textures as
/// files, so that it renders without baking.
pub fn export(
    preset: &Preset,
    base_dir: &Path,
    out: &Path,
    force: bool,
    fields: &[BakedField],
) -> Result<Manifest, BundleError> {
    let label = PathBuf::from(format!("preset {:?}", preset.name));
    let problems = preset.check();
    if !problems.is_empty() {
        return Err(BundleError::Preset {
            path: label,
            error: PresetError::Invalid(problems),
        });
    }
    if preset.kind != PresetKind::Material {
        return Err(invalid(
            &label,
            format!(
                "{:?} presets cannot be exported yet: only materials compile",
                preset.kind
            ),
        ));
    }
    if out.exists() && !force {
        return Err(BundleError::Exists(out.to_path_buf()));
    }
    // the functions the graph calls, read from beside the preset unless
    // they were read with it
    let graph = preset
        .graph_with_functions(base_dir)
        .map_err(|e| invalid(&label, e.to_string()))?;
    let compiled = rainforge_codegen::compile(&graph).map_err(|e| BundleError::Compile {
        path: label.clone(),
        message: e.to_string(),
    })?;

    // effects: resolved and compiled before anything is written
    let effects = compile_effects(preset, base_dir, &label)?;

    if fields.len() != preset.fields.len() {
        return Err(invalid(
            &label,
            format!(
                "the preset bakes {} field(s) but {} were baked for the bundle",
                preset.fields.len(),
                fields.len()
            ),
        ));
    }
    let (textures, baked) = texture_sources(preset, base_dir, &compiled, fields, &label)?;
    // the scene: a glTF binary is whole in one file, and travels as it is
    let scene = match &preset.scene {
        None => None,
        Some(rel) => {
            let src = base_dir.join(rel);
            let glb = src
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
            if !glb {
                return Err(invalid(
                    &label,
                    format!(
                        "scene {rel:?}: a bundle carries a scene as one .glb file (a .gltf's buffers and images, or a binding's graphs, would be left behind)"
                    ),
                ));
            }
            check_file_size(&src, MAX_FILE_BYTES)?;
            let file = src
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_else(|| "scene.glb".into());
            Some((format!("scene/{file}"), src))
        }
    };

    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = out
        .file_name()
        .ok_or_else(|| invalid(out, "names no folder"))?
        .to_string_lossy()
        .to_string();
    // the folders above the bundle are made as asked; errors name them, not
    // the temporary folder beside the bundle
    std::fs::create_dir_all(&parent).map_err(io(&parent))?;
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
        }
        std::fs::create_dir(&tmp).map_err(io(&tmp))?;
        let mut files = Vec::new();
        let mut write = |rel: &str, bytes: &[u8]| -> Result<(), BundleError> {
            let path = tmp.join(rel);
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir).map_err(io(dir))?;
            }
            std::fs::write(&path, bytes).map_err(io(&path))?;
            files.push(FileEntry {
                path: rel.into(),
                size: bytes.len() as u64,
                sha256: sha256(bytes),
            });
            Ok(())
        };
        let mut bundled = preset.clone();
        // a bundle carries its graph: an instance's is written out
        bundled.parent = None;
        // functions: one file each under functions/, named by content, the
        // calls pointing at them
        bundled.graph.functions = graph.functions.clone();
        for (rel, text) in bundle_functions(&mut bundled.graph, "functions/") {
            write(&rel, text.as_bytes())?;
        }
        bundled.graph.functions.clear();
        bundled.textures = BTreeMap::new();
        for (tex, src) in &textures {
            let rel = format!("textures/{tex}.png");
            let bytes = std::fs::read(src).map_err(io(src))?;
            write(&rel, &bytes)?;
            bundled.textures.insert(tex.clone(), rel);
        }
        // baked fields: their textures as files, the graphs and records beside
        for (tex, bytes) in &baked {
            let rel = format!("textures/{tex}.png");
            write(&rel, bytes)?;
            bundled.textures.insert(tex.clone(), rel);
        }
        for f in fields {
            write(&format!("fields/{}.ron", f.stem), f.graph.as_bytes())?;
            write(&format!("fields/{}.bake.json", f.stem), f.record.as_bytes())?;
            for (file, bytes) in &f.images {
                if !crate::common::is_safe_relative_path(file) {
                    return Err(BundleError::Preset {
                        path: label.clone(),
                        error: PresetError::Invalid(vec![format!(
                            "field {:?} reads the image {file:?}, which is no path inside its folder",
                            f.stem
                        )]),
                    });
                }
                write(&format!("fields/{file}"), bytes)?;
            }
        }
        bundled.fields = Vec::new();
        bundled.effects = Vec::new();
        for ((stem, resolved, compiled), r) in effects.iter().zip(&preset.effects) {
            let graph_rel = format!("effects/{stem}.ron");
            write(&graph_rel, resolved.graph.to_ron().as_bytes())?;
            write(&format!("effects/{stem}.wgsl"), compiled.wgsl.as_bytes())?;
            write(
                &format!("effects/{stem}.interface.ron"),
                compiled.interface.to_ron().as_bytes(),
            )?;
            bundled.effects.push(crate::effects::EffectRef {
                effect: graph_rel,
                parameters: r.parameters.clone(),
            });
        }
        if let Some((rel, src)) = &scene {
            let bytes = std::fs::read(src).map_err(io(src))?;
            write(rel, &bytes)?;
            bundled.scene = Some(rel.clone());
        }
        write(PRESET, bundled.to_ron().as_bytes())?;
        write(SHADER, compiled.wgsl.as_bytes())?;
        write(INTERFACE, compiled.interface.to_ron().as_bytes())?;
        files.sort_by(|a, b| a.path.cmp(&b.path));
        let manifest = Manifest {
            bundle_version: BUNDLE_VERSION,
            tool_version: TOOL_VERSION.into(),
            preset_schema_version: crate::preset::SCHEMA_VERSION,
            contract_version: compiled.interface.contract_version,
            name: preset.name.clone(),
            files,
        };
        let text = ron::ser::to_string_pretty(
            &manifest,
            ron::ser::PrettyConfig::new().indentor("    ".to_string()),
        )
        .expect("a manifest always serialises");
        std::fs::write(tmp.join(MANIFEST), text + "\n").map_err(io(&tmp))?;
        // swap into place
        if out.exists() {
            let old = parent.join(format!(".{name}.old-{}", std::process::id()));
            std::fs::rename(out, &old).map_err(io(out))?;
            if let Err(e) = std::fs::rename(&tmp, out) {
                let _ = std::fs::rename(&old, out);
                return Err(BundleError::Io {
                    path: out.to_path_buf(),
                    error: e,
                });
            }
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&tmp, out).map_err(io(out))?;
        }
        Ok(manifest)
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    result
}

/// An effect of a preset as a bundle writes it: its file stem, its graph
/// and its compiled module.
type CompiledEffect = (
    String,
    crate::effects::ResolvedEffect,
    rainforge_codegen::CompiledShader,
);

/// The preset's effects, resolved (files relative to `base_dir`) and
/// compiled, each with a file stem of its own.
fn compile_effects(
    preset: &Preset,
    base_dir: &Path,
    label: &Path,
) -> Result<Vec<CompiledEffect>, BundleError> {
    let mut effects: Vec<CompiledEffect> = Vec::new();
    for (i, r) in preset.effects.iter().enumerate() {
        let resolved = crate::effects::resolve(r, base_dir).map_err(|m| invalid(label, m))?;
        let compiled =
            rainforge_codegen::compile(&resolved.graph).map_err(|e| BundleError::Compile {
                path: PathBuf::from(format!("preset {:?}, effect {:?}", preset.name, r.effect)),
                message: e.to_string(),
            })?;
        let stem = file_stem(&resolved.name, i, |s| {
            effects.iter().any(|(t, _, _)| t == s)
        });
        effects.push((stem, resolved, compiled));
    }

    Ok(effects)
}

/// The texture files a bundle copies and the baked field textures it
/// writes: every binding the shader samples needs a file or a field.
#[allow(clippy::type_complexity)]
fn texture_sources<'f>(
    preset: &Preset,
    base_dir: &Path,
    compiled: &rainforge_codegen::CompiledShader,
    fields: &'f [BakedField],
    label: &Path,
) -> Result<(Vec<(String, PathBuf)>, Vec<(String, &'f [u8])>), BundleError> {
    let mut textures: Vec<(String, PathBuf)> = Vec::new();
    let mut baked: Vec<(String, &[u8])> = Vec::new();
    for t in &compiled.interface.textures {
        if let Some(bytes) = fields.iter().find_map(|f| f.textures.get(&t.name)) {
            baked.push((t.name.clone(), bytes));
            continue;
        }
        let rel = preset.textures.get(&t.name).ok_or_else(|| {
            invalid(
                label,
                format!(
                    "the shader samples texture {:?} but the preset gives no file or field for it",
                    t.name
                ),
            )
        })?;
        let src = base_dir.join(rel);
        check_file_size(&src, MAX_FILE_BYTES)?;
        texture_dimensions(&src)?;
        textures.push((t.name.clone(), src));
    }

    Ok((textures, baked))
}

/// Points the calls of `graph` (and of the functions it calls) at files
/// named after their functions' WGSL names, under `prefix` for the top
/// graph and beside each other for the functions; returns each function
/// file once (bundle path, text).
fn bundle_functions(graph: &mut rainforge_graph::Graph, prefix: &str) -> BTreeMap<String, String> {
    let mut files = BTreeMap::new();
    let functions = std::mem::take(&mut graph.functions);
    for node in graph.nodes.iter_mut() {
        let Some(f) = rainforge_graph::function::path_of(node).and_then(|p| functions.get(p))
        else {
            continue;
        };
        let mut f = f.clone();
        let file = format!("{}.ron", rainforge_graph::function::wgsl_name(&f));
        files.extend(bundle_functions(&mut f, ""));
        files.insert(format!("functions/{file}"), f.to_ron());
        node.settings.insert(
            "path".into(),
            rainforge_graph::Setting::Text(format!("{prefix}{file}")),
        );
    }
    files
}

/// A bundle that passed every check, loaded into memory.
#[derive(Debug, Clone)]
pub struct Bundle {
    pub dir: PathBuf,
    pub manifest: Manifest,
    pub preset: Preset,
    pub wgsl: String,
    pub interface: Interface,
    /// Texture binding name -> file inside the bundle.
    pub textures: BTreeMap<String, PathBuf>,
    /// The effects, compiled, in the preset's order.
    pub effects: Vec<BundledEffect>,
}

/// An effect inside a bundle, as exported (no recompilation).
#[derive(Debug, Clone)]
pub struct BundledEffect {
    pub name: String,
    pub wgsl: String,
    pub interface: Interface,
}

/// The manifest of a bundle folder, of a bundle and contract version this
/// build reads, and its path.
fn read_manifest(dir: &Path) -> Result<(PathBuf, Manifest), BundleError> {
    let manifest_path = dir.join(MANIFEST);
    check_file_size(&manifest_path, MAX_MANIFEST_BYTES)?;
    let bytes = std::fs::read(&manifest_path).map_err(io(&manifest_path))?;
    // damaged content is the bundle's fault, not the disk's
    let text = String::from_utf8(bytes).map_err(|_| invalid(&manifest_path, "not UTF-8 text"))?;
    #[derive(Deserialize)]
    struct Peek {
        bundle_version: u32,
    }
    let peek: Peek = ron::from_str(&text).map_err(|e| {
        invalid(
            &manifest_path,
            format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code),
        )
    })?;
    if peek.bundle_version != BUNDLE_VERSION {
        return Err(invalid(
            &manifest_path,
            format!(
                "bundle version {} is not supported (this rainforge reads version {BUNDLE_VERSION})",
                peek.bundle_version
            ),
        ));
    }
    let manifest: Manifest = ron::from_str(&text).map_err(|e| {
        invalid(
            &manifest_path,
            format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code),
        )
    })?;
    if !(1..=rainforge_codegen::contract::CONTRACT_VERSION).contains(&manifest.contract_version) {
        return Err(invalid(
            &manifest_path,
            format!(
                "shader contract version {} is not supported (this rainforge reads versions 1 to {})",
                manifest.contract_version,
                rainforge_codegen::contract::CONTRACT_VERSION
            ),
        ));
    }

    Ok((manifest_path, manifest))
}

/// The files the manifest lists, read and checked.
fn read_listed(
    dir: &Path,
    manifest_path: &Path,
    manifest: &Manifest,
) -> Result<BTreeMap<String, Vec<u8>>, BundleError> {
    // every listed file: safe path, present, right size and hash
    let mut contents: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    for f in &manifest.files {
        if !is_safe_relative_path(&f.path) {
            return Err(invalid(
                manifest_path,
                format!("file {:?} is not a relative path inside the bundle", f.path),
            ));
        }
        if contents.contains_key(&f.path) {
            return Err(invalid(
                manifest_path,
                format!("file {:?} is listed twice", f.path),
            ));
        }
        let path = dir.join(&f.path);
        // no link anywhere on the way
        let mut p = dir.to_path_buf();
        for c in Path::new(&f.path).components() {
            p.push(c);
            if std::fs::symlink_metadata(&p).is_ok_and(|m| m.file_type().is_symlink()) {
                return Err(invalid(&p, "is a link; bundles may not contain links"));
            }
        }
        let size = check_file_size(&path, MAX_FILE_BYTES)?;
        if size != f.size {
            return Err(invalid(
                &path,
                format!("{size} bytes, the manifest says {}", f.size),
            ));
        }
        let bytes = std::fs::read(&path).map_err(io(&path))?;
        if sha256(&bytes) != f.sha256 {
            return Err(invalid(
                &path,
                "content does not match its SHA-256 in the manifest (the file changed or is damaged)",
            ));
        }
        contents.insert(f.path.clone(), bytes);
    }
    Ok(contents)
}

/// Loads and checks a bundle folder.
pub fn load(dir: &Path) -> Result<Bundle, BundleError> {
    let meta = std::fs::metadata(dir).map_err(io(dir))?;
    if !meta.is_dir() {
        return Err(invalid(dir, "not a bundle folder"));
    }
    let (manifest_path, manifest) = read_manifest(dir)?;
    let contents = read_listed(dir, &manifest_path, &manifest)?;
    for required in [PRESET, SHADER, INTERFACE] {
        if !contents.contains_key(required) {
            return Err(invalid(&manifest_path, format!("lists no {required}")));
        }
    }
    let text_of = |name: &str| -> Result<String, BundleError> {
        String::from_utf8(contents[name].clone())
            .map_err(|_| invalid(&dir.join(name), "not UTF-8 text"))
    };
    let preset_path = dir.join(PRESET);
    let mut loaded = Preset::from_ron(&text_of(PRESET)?).map_err(|error| BundleError::Preset {
        path: preset_path.clone(),
        error,
    })?;
    // the functions its graph calls, from the bundle's functions/
    rainforge_graph::function::load(&mut loaded.preset.graph, dir, None)
        .map_err(|e| invalid(&preset_path, e.to_string()))?;
    let wgsl = text_of(SHADER)?;
    rainforge_codegen::validate_wgsl(&wgsl)
        .map_err(|e| invalid(&dir.join(SHADER), format!("invalid shader:\n{e}")))?;
    let interface_path = dir.join(INTERFACE);
    let interface: Interface = ron::from_str(&text_of(INTERFACE)?).map_err(|e| {
        invalid(
            &interface_path,
            format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code),
        )
    })?;
    let mut textures = BTreeMap::new();
    for t in &interface.textures {
        let rel = loaded.preset.textures.get(&t.name).ok_or_else(|| {
            invalid(
                &preset_path,
                format!(
                    "the shader samples texture {:?} but the preset gives no file for it",
                    t.name
                ),
            )
        })?;
        if !contents.contains_key(rel) {
            return Err(invalid(
                &manifest_path,
                format!("texture {:?} ({rel}) is not listed", t.name),
            ));
        }
        let path = dir.join(rel);
        texture_dimensions(&path)?;
        textures.insert(t.name.clone(), path);
    }
    if let Some(rel) = &loaded.preset.scene
        && !contents.contains_key(rel)
    {
        return Err(invalid(
            &manifest_path,
            format!("the scene {rel:?} the preset names is not listed"),
        ));
    }
    let mut effects = Vec::new();
    for (i, r) in loaded.preset.effects.iter().enumerate() {
        let Some(stem) = r
            .effect
            .strip_prefix("effects/")
            .and_then(|s| s.strip_suffix(".ron"))
        else {
            return Err(invalid(
                &preset_path,
                format!(
                    "effects[{i}]: {:?} is not an effect file of the bundle (effects/NAME.ron)",
                    r.effect
                ),
            ));
        };
        let (graph_rel, wgsl_rel, iface_rel) = (
            r.effect.clone(),
            format!("effects/{stem}.wgsl"),
            format!("effects/{stem}.interface.ron"),
        );
        for f in [&graph_rel, &wgsl_rel, &iface_rel] {
            if !contents.contains_key(f.as_str()) {
                return Err(invalid(
                    &manifest_path,
                    format!("effect {:?} needs {f}, which is not listed", r.effect),
                ));
            }
        }
        let graph = rainforge_graph::Graph::from_ron(&text_of(&graph_rel)?)
            .map_err(|e| invalid(&dir.join(&graph_rel), e.to_string()))?;
        let wgsl = text_of(&wgsl_rel)?;
        rainforge_codegen::validate_wgsl(&wgsl)
            .map_err(|e| invalid(&dir.join(&wgsl_rel), format!("invalid shader:\n{e}")))?;
        let iface_path = dir.join(&iface_rel);
        let interface: Interface = ron::from_str(&text_of(&iface_rel)?).map_err(|e| {
            invalid(
                &iface_path,
                format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code),
            )
        })?;
        if interface.effect.is_none()
            || !(1..=rainforge_codegen::effect_contract::CONTRACT_VERSION)
                .contains(&interface.contract_version)
        {
            return Err(invalid(
                &iface_path,
                format!(
                    "not an interface of effect contract version 1 to {}",
                    rainforge_codegen::effect_contract::CONTRACT_VERSION
                ),
            ));
        }
        let name = if graph.name.is_empty() {
            stem.to_string()
        } else {
            graph.name.clone()
        };
        effects.push(BundledEffect {
            name,
            wgsl,
            interface,
        });
    }
    Ok(Bundle {
        dir: dir.to_path_buf(),
        manifest,
        preset: loaded.preset,
        wgsl,
        interface,
        textures,
        effects,
    })
}
