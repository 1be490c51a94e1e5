//! From a preset (or bundle) and a weather state to what the renderer needs:
//! the material and the per-frame state, through the weather model.

use crate::frame::FrameState;
use crate::gpu::RenderError;
use crate::material::Material;
use crate::scene::{Camera, CameraPreset};
use glam::Vec3;
use rainforge_presets::weather::{Derived, Sky, Weather};
use rainforge_presets::{Bundle, Preset};
use std::collections::BTreeMap;
use std::path::Path;

/// A texture file: 16-bit PNGs keep their precision, the rest is RGBA8.
pub fn load_texture(path: &Path) -> Result<image::DynamicImage, RenderError> {
    image::open(path)
        .map(|i| match i {
            image::DynamicImage::ImageLuma16(_)
            | image::DynamicImage::ImageLumaA16(_)
            | image::DynamicImage::ImageRgb16(_)
            | image::DynamicImage::ImageRgba16(_) => {
                image::DynamicImage::ImageRgba16(i.to_rgba16())
            }
            other => image::DynamicImage::ImageRgba8(other.to_rgba8()),
        })
        .map_err(|e| RenderError::Material(format!("{}: {e}", path.display())))
}

/// The fields a preset bakes for its textures, compiled (files relative to
/// `base_dir`). Errors name the preset and the field.
pub fn fields_of_preset(
    preset: &Preset,
    base_dir: &Path,
) -> Result<Vec<crate::material::FieldSource>, RenderError> {
    preset
        .fields
        .iter()
        .enumerate()
        .map(|(i, r)| {
            crate::material::FieldSource::of(r, base_dir, preset.seed).map_err(|m| {
                RenderError::Material(format!("preset {:?}: fields[{i}]: {m}", preset.name))
            })
        })
        .collect()
}

/// The built-in wet layer, compiled once: the graph that draws a scene's
/// surfaces that no binding names.
pub fn wet_layer() -> Result<Material, RenderError> {
    static WET: std::sync::OnceLock<Result<Material, String>> = std::sync::OnceLock::new();
    WET.get_or_init(|| {
        let graph = rainforge_graph::Graph::from_ron(rainforge_presets::base::WET_LAYER)
            .map_err(|e| format!("the wet layer: {e}"))?;
        Material::of_graph(&graph).map_err(|e| format!("the wet layer: {e}"))
    })
    .clone()
    .map_err(RenderError::Material)
}

/// Compiles a preset's graph (with its parameter values) and loads its
/// textures, relative to `base_dir`.
pub fn material_of_preset(preset: &Preset, base_dir: &Path) -> Result<Material, RenderError> {
    // the functions it calls, from files beside the preset, unless read
    // with it already
    let graph = preset
        .graph_with_functions(base_dir)
        .map_err(|e| RenderError::Material(format!("preset {:?}: {e}", preset.name)))?;
    let compiled = rainforge_codegen::compile(&graph)
        .map_err(|e| RenderError::Material(format!("preset {:?}: {e}", preset.name)))?;
    let fields = fields_of_preset(preset, base_dir)?;
    let mut textures = BTreeMap::new();
    for t in &compiled.interface.textures {
        if fields.iter().any(|f| f.textures.contains_key(&t.name)) {
            continue;
        }
        let rel = preset.textures.get(&t.name).ok_or_else(|| {
            RenderError::Material(format!(
                "preset {:?}: the shader samples texture {:?} but the preset gives no file or field for it",
                preset.name, t.name
            ))
        })?;
        textures.insert(t.name.clone(), load_texture(&base_dir.join(rel))?);
    }
    Ok(Material {
        wgsl: compiled.wgsl,
        interface: compiled.interface,
        textures,
        fields,
        water: crate::material::WaterProbe::new(&graph).map(std::sync::Arc::new),
    })
}

/// Compiles the effects a preset runs (effect files relative to
/// `base_dir`). Errors name the preset and the effect.
pub fn effects_of_preset(
    preset: &Preset,
    base_dir: &Path,
) -> Result<Vec<crate::passes::effects::EffectModule>, RenderError> {
    let mut out = Vec::new();
    for r in &preset.effects {
        let resolved = rainforge_presets::effects::resolve(r, base_dir)
            .map_err(|m| RenderError::Material(format!("preset {:?}: {m}", preset.name)))?;
        let compiled = rainforge_codegen::compile(&resolved.graph).map_err(|e| {
            RenderError::Material(format!(
                "preset {:?}, effect {:?}: {e}",
                preset.name, r.effect
            ))
        })?;
        out.push(crate::passes::effects::EffectModule {
            name: resolved.name,
            wgsl: compiled.wgsl,
            interface: compiled.interface,
            parameters: BTreeMap::new(),
        });
    }
    Ok(out)
}

/// A bundle's effects, as exported (no recompilation).
pub fn effects_of_bundle(bundle: &Bundle) -> Vec<crate::passes::effects::EffectModule> {
    bundle
        .effects
        .iter()
        .map(|e| crate::passes::effects::EffectModule {
            name: e.name.clone(),
            wgsl: e.wgsl.clone(),
            interface: e.interface.clone(),
            parameters: BTreeMap::new(),
        })
        .collect()
}

/// A bundle's material, as exported (no recompilation).
pub fn material_of_bundle(bundle: &Bundle) -> Result<Material, RenderError> {
    let mut textures = BTreeMap::new();
    for (name, path) in &bundle.textures {
        textures.insert(name.clone(), load_texture(path)?);
    }
    let mut interface = bundle.interface.clone();
    if interface.simulations.is_empty() {
        // a bundle exported before interfaces listed the simulations: the
        // compiled graph says which it samples
        if let Ok(c) = rainforge_codegen::compile(&bundle.preset.graph_with_values()) {
            interface.simulations = c.interface.simulations;
        }
    }
    Ok(Material {
        wgsl: bundle.wgsl.clone(),
        interface,
        textures,
        fields: Vec::new(),
        water: crate::material::WaterProbe::new(&bundle.preset.graph_with_values())
            .map(std::sync::Arc::new),
    })
}

/// Direction towards the sun for an azimuth (clockwise from +z) and altitude.
pub fn sun_direction(azimuth_deg: f32, altitude_deg: f32) -> Vec3 {
    let (az, alt) = (azimuth_deg.to_radians(), altitude_deg.to_radians());
    Vec3::new(az.sin() * alt.cos(), alt.sin(), az.cos() * alt.cos())
}

/// The weather at `time` seconds since the rain began, and what it derives.
pub fn weather_at(weather: &Weather, time: f32) -> (Weather, Derived) {
    let w = Weather {
        time,
        ..weather.clone()
    };
    let d = w.derive();
    (w, d)
}

/// What materials and effects read of a weather state: the rate falling
/// now, the derived wetness and water level, the wind. The renderer's frame
/// state and the editor's node previews both take it from here.
pub fn weather_block(weather: &Weather, derived: &Derived) -> rainforge_graph::WeatherBlock {
    rainforge_graph::WeatherBlock {
        rain_rate: derived.rain_rate_mm_h as f32,
        wetness: derived.wetness.value as f32,
        water_level: derived.water_level.value as f32,
        wind: weather.wind.velocity(),
        drop_scale: derived.drop_scale as f32,
        splash_probability: derived.splash_probability.value as f32,
    }
}

/// The renderer's per-frame state for a weather state and camera.
pub fn frame_state(
    weather: &Weather,
    derived: &Derived,
    camera: CameraPreset,
    reflections: bool,
) -> FrameState {
    let night = weather.sky == Sky::Night || weather.sun.altitude_deg < 0.0;
    let cloudiness = match weather.sky {
        Sky::Overcast => weather.cloudiness.max(0.85),
        _ => weather.cloudiness,
    };
    FrameState {
        camera: Camera::preset(camera),
        time: weather.time,
        weather: weather_block(weather, derived),
        sun_dir: sun_direction(weather.sun.azimuth_deg, weather.sun.altitude_deg.max(1.0)),
        night,
        cloudiness: cloudiness.clamp(0.0, 1.0),
        extinction: (derived.extinction_per_km.value / 1000.0) as f32,
        reflections,
        water_film_mm: derived.film_depth_mm.value.max(0.0) as f32,
        texture_water_mm: (rainforge_presets::weather::TEXTURE_MM * derived.wetness.value) as f32,
        puddle_depth_mm: weather.surface.puddle_depth_mm,
        car_speed_kmh: None,
        exposure: crate::frame::DEFAULT_EXPOSURE_S,
        camera_velocity: Vec3::ZERO,
        effects: true,
        full_rain_detail: false,
        simulation: true,
        // the ripples' drops: the flux, scaled by a pinned ripple rate
        drop_flux_m2_s: (derived.drop_flux_m2_s.value * derived.ripple_scale) as f32,
        labels: true,
        continuous: false,
    }
}

/// A weather state at a time, with what it derives and the frame it gives.
#[derive(Debug, Clone)]
pub struct WeatherFrame {
    /// The weather at the time.
    pub weather: Weather,
    pub derived: Derived,
    pub state: FrameState,
}

/// The frame of `weather` at `time` seconds since the rain began, from
/// camera preset `camera`: the one call from a preset's weather and a time
/// to what a frame draws and reports ([`weather_at`] then [`frame_state`]).
pub fn frame_at(
    weather: &Weather,
    time: f32,
    camera: CameraPreset,
    reflections: bool,
) -> WeatherFrame {
    let (w, d) = weather_at(weather, time);
    let state = frame_state(&w, &d, camera, reflections);
    WeatherFrame {
        weather: w,
        derived: d,
        state,
    }
}

/// What a render source gives: the preset (its scene's path made relative
/// to where the command runs), its material, its effects, the hash reports
/// name it by, and what opening it said (upgrades, notes).
pub struct Source {
    pub preset: Preset,
    pub material: Material,
    pub effects: Vec<crate::passes::effects::EffectModule>,
    pub hash: String,
    pub notes: Vec<String>,
}

/// Why a render source gives nothing.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// Not a file and no built-in preset, or a document that is no preset
    /// or bundle (usage).
    #[error("{0}")]
    Usage(String),
    /// The file could not be opened or read as a document.
    #[error(transparent)]
    Open(#[from] rainforge_presets::OpenError),
    /// Its material or effects do not compile (the message names the
    /// source).
    #[error("{name}: {error}")]
    Render { name: String, error: RenderError },
}

/// The preset, material and effects behind a render source: a built-in
/// preset's name, a preset file or a bundle folder.
pub fn resolve_source(source: &str) -> Result<Source, SourceError> {
    use rainforge_presets::Document;
    let render = |error: RenderError| SourceError::Render {
        name: source.to_string(),
        error,
    };
    let path = Path::new(source);
    if !path.exists() {
        let preset = rainforge_presets::library::get(source).ok_or_else(|| {
            SourceError::Usage(format!(
                "{source:?} is neither a file, a bundle folder nor a built-in preset ({})",
                rainforge_presets::library::names().join(", ")
            ))
        })?;
        let material = material_of_preset(&preset, Path::new(".")).map_err(render)?;
        let effects = effects_of_preset(&preset, Path::new(".")).map_err(render)?;
        let hash = preset.metadata.graph_hash.clone();
        return Ok(Source {
            preset,
            material,
            effects,
            hash,
            notes: Vec::new(),
        });
    }
    match Document::open(path)? {
        Document::Preset(mut loaded, base) => {
            // the scene it names, beside it
            loaded.preset.scene = loaded
                .preset
                .scene
                .map(|s| base.join(s).to_string_lossy().to_string());
            let material = material_of_preset(&loaded.preset, &base).map_err(render)?;
            let effects = effects_of_preset(&loaded.preset, &base).map_err(render)?;
            let hash = rainforge_presets::preset::graph_hash(&loaded.preset.graph);
            let notes = loaded
                .migrations
                .iter()
                .map(|m| format!("upgraded: {m}"))
                .chain(loaded.notes.iter().map(|n| format!("note: {n}")))
                .collect();
            Ok(Source {
                preset: loaded.preset,
                material,
                effects,
                hash,
                notes,
            })
        }
        Document::Bundle(b) => {
            let hash = b
                .manifest
                .files
                .iter()
                .find(|f| f.path == "preset.ron")
                .map(|f| f.sha256.clone())
                .unwrap_or_default();
            let material = material_of_bundle(&b).map_err(render)?;
            let effects = effects_of_bundle(&b);
            let mut preset = b.preset;
            preset.scene = preset
                .scene
                .map(|s| b.dir.join(s).to_string_lossy().to_string());
            Ok(Source {
                preset,
                material,
                effects,
                hash,
                notes: Vec::new(),
            })
        }
        Document::Graph(_) => Err(SourceError::Usage(format!(
            "{source} is a graph; render a preset or a bundle (`rainforge export {source} --out DIR` makes one)"
        ))),
        Document::DatasetSpec(_) => Err(SourceError::Usage(format!(
            "{source} is a dataset spec; render it with `rainforge dataset {source} --out DIR`"
        ))),
        Document::SceneBinding(..) => Err(SourceError::Usage(format!(
            "{source} is a scene binding; render a preset on it with `rainforge render PRESET --scene {source}`"
        ))),
        Document::AugmentSpec(..) => Err(SourceError::Usage(format!(
            "{source} is an augment spec; run it with `rainforge augment {source} --out DIR`"
        ))),
    }
}
