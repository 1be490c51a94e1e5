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
