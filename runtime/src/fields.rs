//! Field graphs that a material's textures come from. A preset names them
//! (`fields: [(field: "asphalt", size: 1024, textures: {"albedo":
//! "albedo"})]`); they are baked on the GPU when the material is bound,
//! once per graph, values, size and seed: kept in memory for the process
//! and in the bake cache on disk between runs ([`cache_dir`]).

use crate::gpu::Gpu;
use crate::gpu::RenderError;
pub use crate::material::FieldSource;
use crate::material::Material;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Where a field bake came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Baked on the GPU now.
    Baked,
    /// Read from the bake cache on disk.
    Disk,
    /// Already in memory (an earlier bind in this process).
    Memory,
}

impl Source {
    pub fn name(self) -> &'static str {
        match self {
            Source::Baked => "baked",
            Source::Disk => "disk cache",
            Source::Memory => "memory",
        }
    }
}

/// A field's outputs, each as an RGBA image at the bits it was baked at
/// (8 or 16 per channel, or 32-bit float).
#[derive(Debug)]
pub struct FieldTextures {
    pub outputs: BTreeMap<String, image::DynamicImage>,
}

/// What binding a material's fields did: per field, where its textures
/// came from and how long it took.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldReport {
    pub name: String,
    pub key: String,
    pub size: u32,
    pub seed: u32,
    pub source: Source,
    pub ms: f64,
}

/// The bake cache folder: `RAINFORGE_CACHE_DIR` (empty: no disk cache),
/// else `$XDG_CACHE_HOME/rainforge`, else `$HOME/.cache/rainforge`.
pub fn cache_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("RAINFORGE_CACHE_DIR") {
        return (!d.is_empty()).then(|| PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        return Some(PathBuf::from(d).join("rainforge"));
    }
    std::env::var_os("HOME")
        .filter(|d| !d.is_empty())
        .map(|h| PathBuf::from(h).join(".cache").join("rainforge"))
}

/// Bakes kept in memory, most recent last (a few: an editor session
/// switching between seeds or sizes).
static MEMORY: Mutex<Vec<(String, Arc<FieldTextures>)>> = Mutex::new(Vec::new());
const MEMORY_ENTRIES: usize = 6;

fn remember(key: &str, t: &Arc<FieldTextures>) {
    let mut m = MEMORY.lock().unwrap_or_else(|e| e.into_inner());
    m.retain(|(k, _)| k != key);
    m.push((key.to_string(), t.clone()));
    if m.len() > MEMORY_ENTRIES {
        m.remove(0);
    }
}

fn recall(key: &str) -> Option<Arc<FieldTextures>> {
    let m = MEMORY.lock().unwrap_or_else(|e| e.into_inner());
    m.iter().find(|(k, _)| k == key).map(|(_, t)| t.clone())
}

/// A field's textures if they were baked already (in memory, or in the
/// disk cache), without baking: for readers with no GPU of their own.
pub fn remembered(src: &FieldSource) -> Option<Arc<FieldTextures>> {
    recall(&src.key).or_else(|| {
        let entry = cache_dir()?.join("fields").join(&src.key);
        let t = Arc::new(read_cache(&entry, src)?);
        remember(&src.key, &t);
        Some(t)
    })
}

/// Forgets the bakes kept in memory (the disk cache stays).
pub fn forget_memory() {
    MEMORY.lock().unwrap_or_else(|e| e.into_inner()).clear();
}

/// The file of an output in a cache entry.
fn cache_file(entry: &Path, output: &crate::bake::Baked) -> PathBuf {
    let ext = match output.bits {
        crate::bake::Bits::Float => "exr",
        _ => "png",
    };
    entry.join(format!("{}.{ext}", output.name))
}

/// An output as an RGBA image at its bits: grey fills the colour channels,
/// alpha is 1 where the output has none.
pub fn image_of(o: &crate::bake::Baked) -> image::DynamicImage {
    let n = o.size;
    // the RGBA texels from channel `c` of texel `i` (none: alpha)
    fn expand<T: Copy>(o: &crate::bake::Baked, one: T, read: impl Fn(usize) -> T) -> Vec<T> {
        let k = o.channels;
        let texels = (o.size * o.size) as usize;
        let mut data = Vec::with_capacity(texels * 4);
        for i in 0..texels {
            for c in 0..4 {
                data.push(match (k, c) {
                    (1, 3) | (3, 3) => one,
                    (1, _) => read(i),
                    _ => read(i * k + c),
                });
            }
        }
        data
    }
    let d = &o.data;
    let fits = "the size matches";
    match o.bits {
        crate::bake::Bits::Eight => image::DynamicImage::ImageRgba8(
            image::RgbaImage::from_raw(n, n, expand(o, 255u8, |at| d[at])).expect(fits),
        ),
        crate::bake::Bits::Sixteen => image::DynamicImage::ImageRgba16(
            image::ImageBuffer::from_raw(
                n,
                n,
                expand(o, u16::MAX, |at| {
                    u16::from_le_bytes([d[2 * at], d[2 * at + 1]])
                }),
            )
            .expect(fits),
        ),
        crate::bake::Bits::Float => image::DynamicImage::ImageRgba32F(
            image::ImageBuffer::from_raw(
                n,
                n,
                expand(o, 1.0f32, |at| {
                    f32::from_le_bytes([d[4 * at], d[4 * at + 1], d[4 * at + 2], d[4 * at + 3]])
                }),
            )
            .expect(fits),
        ),
    }
}

/// Reads a cache entry: every output the interface declares, at its size.
fn read_cache(entry: &Path, src: &FieldSource) -> Option<FieldTextures> {
    let field = src.interface.field.as_ref()?;
    if !entry.join("complete").is_file() {
        return None;
    }
    let mut outputs = BTreeMap::new();
    for o in &field.outputs {
        let ext = if o.bits == "float" { "exr" } else { "png" };
        let img = image::open(entry.join(format!("{}.{ext}", o.name))).ok()?;
        if img.width() != src.size || img.height() != src.size {
            return None;
        }
        outputs.insert(o.name.clone(), img);
    }
    Some(FieldTextures { outputs })
}

/// Writes a cache entry as a whole (a temporary folder renamed into place;
/// another process that wrote it first wins). Failures leave no entry.
fn write_cache(entry: &Path, bake: &crate::bake::Bake, images: &FieldTextures) {
    let Some(parent) = entry.parent() else { return };
    let tmp = parent.join(format!(
        ".{}.tmp-{}",
        entry.file_name().unwrap_or_default().to_string_lossy(),
        std::process::id()
    ));
    let ok = (|| -> Option<()> {
        std::fs::create_dir_all(&tmp).ok()?;
        for o in &bake.outputs {
            images
                .outputs
                .get(&o.name)?
                .save(cache_file(&tmp, o))
                .ok()?;
        }
        std::fs::write(tmp.join("complete"), b"").ok()?;
        std::fs::rename(&tmp, entry).ok()
    })();
    if ok.is_none() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
}

/// The textures of a field: from memory, the disk cache ([`cache_dir`]),
/// or a bake now.
pub fn textures_of(
    gpu: &Gpu,
    src: &FieldSource,
) -> Result<(Arc<FieldTextures>, FieldReport), RenderError> {
    textures_in(gpu, src, cache_dir().as_deref())
}

/// [`textures_of`] with the disk cache in `cache` (none: no disk cache).
pub fn textures_in(
    gpu: &Gpu,
    src: &FieldSource,
    cache: Option<&Path>,
) -> Result<(Arc<FieldTextures>, FieldReport), RenderError> {
    let t0 = Instant::now();
    let report = |source| FieldReport {
        name: src.name.clone(),
        key: src.key.clone(),
        size: src.size,
        seed: src.seed,
        source,
        ms: t0.elapsed().as_secs_f64() * 1000.0,
    };
    if let Some(t) = recall(&src.key) {
        return Ok((t, report(Source::Memory)));
    }
    let entry = cache.map(|d| d.join("fields").join(&src.key));
    if let Some(t) = entry.as_deref().and_then(|e| read_cache(e, src)) {
        let t = Arc::new(t);
        remember(&src.key, &t);
        return Ok((t, report(Source::Disk)));
    }
    let bake = crate::bake::bake_with(
        gpu,
        &src.wgsl,
        &src.interface,
        src.size,
        src.seed,
        &BTreeMap::new(),
        &src.images,
    )
    .map_err(|e| RenderError::Material(format!("field {:?}: {e}", src.name)))?;
    let images = FieldTextures {
        outputs: bake
            .outputs
            .iter()
            .map(|o| (o.name.clone(), image_of(o)))
            .collect(),
    };
    if let Some(e) = &entry {
        write_cache(e, &bake, &images);
    }
    let t = Arc::new(images);
    remember(&src.key, &t);
    Ok((t, report(Source::Baked)))
}

/// The material with the textures its fields feed filled in (baked or
/// cached), and its water probe reading its textures (files and fields).
/// A material with nothing to bake and no probe comes back as it is.
pub fn bind<'m>(
    gpu: &Gpu,
    material: &'m Material,
) -> Result<(Cow<'m, Material>, Vec<FieldReport>), RenderError> {
    // nothing to bake, and no probe to give the textures to
    if material.fields.is_empty() && (material.textures.is_empty() || material.water.is_none()) {
        return Ok((Cow::Borrowed(material), Vec::new()));
    }
    let mut m = material.clone();
    let mut reports = Vec::new();
    for src in &material.fields {
        let (t, report) = textures_of(gpu, src)?;
        for (binding, output) in &src.textures {
            let img = t.outputs.get(output).ok_or_else(|| {
                RenderError::Material(format!(
                    "field {:?} has no output {output:?} for texture {binding:?}",
                    src.name
                ))
            })?;
            m.textures.insert(binding.clone(), img.clone());
        }
        reports.push(report);
    }
    m.fields.clear();
    m.water = material
        .water
        .as_ref()
        .map(|w| Arc::new(w.with_textures(&m.textures)));
    Ok((Cow::Owned(m), reports))
}

/// A baked output as PNG bytes in its channels (`grey`, `rgb`, `rgba`):
/// 8 bits per channel as they are, 16 bits and float as 16-bit (floats
/// clamped to [0, 1]).
pub fn png_bytes(img: &image::DynamicImage, channels: &str) -> Result<Vec<u8>, RenderError> {
    use image::DynamicImage as D;
    let mut out = std::io::Cursor::new(Vec::new());
    let eight = matches!(img, D::ImageRgba8(_));
    let img = match (channels, eight) {
        ("grey", true) => D::ImageLuma8(img.to_luma8()),
        ("grey", false) => D::ImageLuma16(img.to_luma16()),
        ("rgb", true) => D::ImageRgb8(img.to_rgb8()),
        ("rgb", false) => D::ImageRgb16(img.to_rgb16()),
        (_, true) => img.clone(),
        (_, false) => D::ImageRgba16(img.to_rgba16()),
    };
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| RenderError::Material(format!("encoding a baked texture: {e}")))?;
    Ok(out.into_inner())
}

/// A preset's fields baked for its bundle (from the caches where they are
/// there): each field's textures as PNG, its graph and a record of the bake.
pub fn bake_for_bundle(
    gpu: &Gpu,
    preset: &rainforge_presets::Preset,
    base_dir: &Path,
) -> Result<Vec<rainforge_presets::bundle::BakedField>, RenderError> {
    let sources = crate::preset::fields_of_preset(preset, base_dir)?;
    let mut out = Vec::new();
    for (i, src) in sources.iter().enumerate() {
        let (t, _) = textures_of(gpu, src)?;
        let mut textures = BTreeMap::new();
        for (binding, output) in &src.textures {
            let img = t.outputs.get(output).ok_or_else(|| {
                RenderError::Material(format!(
                    "field {:?} has no output {output:?} for texture {binding:?}",
                    src.name
                ))
            })?;
            let channels = src
                .interface
                .field
                .as_ref()
                .and_then(|f| f.outputs.iter().find(|o| &o.name == output))
                .map_or("rgba", |o| o.channels.as_str());
            textures.insert(binding.clone(), png_bytes(img, channels)?);
        }
        let stem = rainforge_presets::bundle::file_stem(&src.name, i, |s| {
            out.iter()
                .any(|f: &rainforge_presets::bundle::BakedField| f.stem == s)
        });
        let bindings: Vec<String> = src
            .textures
            .iter()
            .map(|(b, o)| format!("{b:?}: {o:?}"))
            .collect();
        // what was baked, not how (the same preset gives the same bundle)
        let record = format!(
            "{{\n  \"field\": {:?},\n  \"size\": {},\n  \"seed\": {},\n  \"key\": {:?},\n  \"textures\": {{{}}}\n}}\n",
            src.name,
            src.size,
            src.seed,
            src.key,
            bindings.join(", "),
        );
        let mut images = BTreeMap::new();
        for (file, path) in &src.image_files {
            let bytes = std::fs::read(path).map_err(|e| {
                RenderError::Material(format!("{}: cannot read: {e}", path.display()))
            })?;
            images.insert(file.clone(), bytes);
        }
        out.push(rainforge_presets::bundle::BakedField {
            stem,
            graph: src.graph.to_ron(),
            record,
            textures,
            images,
        });
    }
    Ok(out)
}
