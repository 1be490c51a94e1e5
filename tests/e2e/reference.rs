//! The reference path tracer against closed forms (a diffuse plane under a
//! uniform sky, a water mirror's Fresnel reflectance), the realtime frame
//! against the same Fresnel, and the reference's determinism.

use crate::render::{gpu, lock, preset_state};
use glam::Vec3;
use rainforge_graph::Graph;
use rainforge_runtime::reference::{ReferenceOptions, render_reference};
use rainforge_runtime::scene::{Camera, Meshes, Scene, SurfaceMaterial};
use rainforge_runtime::{CameraPreset, FrameState, Material, Renderer};

const W: u32 = 32;
const H: u32 = 18;

/// A material graph of constant outputs.
fn constant_material(albedo: f32, roughness: f32, wetness: f32, water: f32) -> Material {
    let text = format!(
        r#"(
    format_version: 1,
    name: "constant",
    nodes: [
        (id: 1, kind: "output.material", inputs: {{
            "base_color": Vec3(({albedo:?}, {albedo:?}, {albedo:?})),
            "roughness": F32({roughness:?}),
            "wetness": F32({wetness:?}),
            "water_depth": F32({water:?}),
        }}),
    ],
    links: [],
)"#
    );
    Material::of_graph(&Graph::from_ron(&text).unwrap()).unwrap()
}

/// A road plane (its top at y = 0) and nothing else.
fn plane() -> Scene {
    let mut m = Meshes::default();
    m.cuboid(
        Vec3::new(-500.0, -1.0, -500.0),
        Vec3::new(500.0, 0.0, 500.0),
        SurfaceMaterial::plain("Road", Vec3::splat(0.5), 0.5),
    );
    let (surfaces, materials) = m.into_surfaces();
    Scene {
        surfaces,
        materials,
        ..Default::default()
    }
}

/// A narrow view of the plane's point (0, 0, 0) from `theta` degrees off
/// its normal, looking along +x (away from the day's sun).
fn view_at(theta: f32) -> FrameState {
    let mut f = preset_state("dry-asphalt", CameraPreset::Driver);
    let t = theta.to_radians();
    f.camera = Camera {
        position: Vec3::new(-t.sin(), t.cos(), 0.0) * 10.0,
        target: Vec3::ZERO,
        up: if theta < 1.0 { Vec3::Z } else { Vec3::Y },
        fov_y: 3.0,
        projection: None,
    };
    f.extinction = 0.0;
    f.effects = false;
    f
}

fn mean(pixels: impl Iterator<Item = [f32; 3]>) -> [f64; 3] {
    let mut s = [0.0f64; 3];
    let mut n = 0.0;
    for p in pixels {
        for k in 0..3 {
            s[k] += p[k] as f64;
        }
        n += 1.0;
    }
    s.map(|v| v / n)
}

/// Fresnel reflectance of water (n = 1.33) seen `theta` degrees off the
/// normal, both polarisations averaged.
fn fresnel_water(theta: f64) -> f64 {
    let c = theta.to_radians().cos();
    let n = 1.33f64;
    let ct = (1.0 - (1.0 - c * c) / (n * n)).sqrt();
    let rs = (c - n * ct) / (c + n * ct);
    let rp = (n * c - ct) / (n * c + ct);
    0.5 * (rs * rs + rp * rp)
}

/// The realtime BRDF (`brdf` of common.wgsl) times the cosine, dry
/// dielectric: GGX, Smith, Schlick at f0 0.04, and the diffuse light the
/// Fresnel term leaves.
fn brdf_cos(n: Vec3, v: Vec3, l: Vec3, albedo: f64, roughness: f64) -> f64 {
    let nl = n.dot(l) as f64;
    let nv = (n.dot(v) as f64).max(1e-3);
    if nl <= 0.0 {
        return 0.0;
    }
    let h = (v + l).normalize();
    let nh = (n.dot(h) as f64).max(0.0);
    let a = roughness * roughness;
    let a2 = a * a;
    let d = nh * nh * (a2 - 1.0) + 1.0;
    let dggx = a2 / (std::f64::consts::PI * d * d);
    let k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
    let g = (nv / (nv * (1.0 - k) + k)) * (nl / (nl * (1.0 - k) + k));
    let f = 0.04 + 0.96 * (1.0 - (h.dot(v) as f64).clamp(0.0, 1.0)).powi(5);
    let spec = dggx * g * f / (4.0 * nv * nl + 1e-4);
    ((1.0 - f) * albedo / std::f64::consts::PI + spec) * nl
}

#[test]
fn a_dry_plane_under_a_uniform_sky_returns_the_light_its_brdf_says() {
    let (albedo, roughness) = (0.5, 0.6);
    let m = constant_material(albedo as f32, roughness as f32, 0.0, 0.0);
    let scene = plane();
    let theta = 45.0f32;
    let state = view_at(theta);
    let _g = lock();
    let r = Renderer::new(gpu(), &m, &scene, W, H).unwrap();
    let opts = ReferenceOptions {
        spp: 256,
        uniform_sky: Some([1.0, 1.0, 1.0]),
        ..Default::default()
    };
    let img = render_reference(gpu(), &r, &scene, &state, &opts, &mut |_, _| {}).unwrap();
    let got = mean(img.radiance.iter().copied());
    // the rendering equation for a plane alone under a sky of radiance 1:
    // the BRDF's cosine-weighted integral over the hemisphere
    let n = Vec3::Y;
    let t = theta.to_radians();
    let v = Vec3::new(-t.sin(), t.cos(), 0.0);
    let (steps_t, steps_p) = (600, 1200);
    let mut want = 0.0;
    for i in 0..steps_t {
        let th = (i as f64 + 0.5) / steps_t as f64 * std::f64::consts::FRAC_PI_2;
        for j in 0..steps_p {
            let ph = (j as f64 + 0.5) / steps_p as f64 * std::f64::consts::TAU;
            let l = Vec3::new(
                (th.sin() * ph.cos()) as f32,
                th.cos() as f32,
                (th.sin() * ph.sin()) as f32,
            );
            want += brdf_cos(n, v, l, albedo, roughness)
                * th.sin()
                * (std::f64::consts::FRAC_PI_2 / steps_t as f64)
                * (std::f64::consts::TAU / steps_p as f64);
        }
    }
    for (k, g) in got.iter().enumerate() {
        assert!(
            (g / want - 1.0).abs() < 0.02,
            "channel {k}: traced {g:.4}, the integral {want:.4}"
        );
    }
    assert_eq!(img.spp, 256);
    assert!(img.noise.is_some_and(|n| n < 0.05), "{:?}", img.noise);
}

#[test]
fn standing_water_mirrors_as_fresnel_says_in_both_renderers() {
    let m = constant_material(0.0, 0.02, 1.0, 1.0);
    let scene = plane();
    let _g = lock();
    let r = Renderer::new(gpu(), &m, &scene, W, H).unwrap();
    let centre = |pixels: &dyn Fn(u32, u32) -> [f32; 3]| {
        mean(
            (H / 2 - 3..H / 2 + 3)
                .flat_map(|y| (W / 2 - 4..W / 2 + 4).map(move |x| (x, y)))
                .map(|(x, y)| pixels(x, y)),
        )
    };
    for theta in [0.0, 60.0, 75.0, 85.0] {
        let state = view_at(theta as f32);
        let want = fresnel_water(theta);
        // the reference, under a sky of radiance 1
        let opts = ReferenceOptions {
            spp: 64,
            uniform_sky: Some([1.0; 3]),
            ..Default::default()
        };
        let img = render_reference(gpu(), &r, &scene, &state, &opts, &mut |_, _| {}).unwrap();
        let got = centre(&|x, y| img.radiance[(y * W + x) as usize]);
        assert!(
            (got[1] / want - 1.0).abs() < 0.1,
            "reference at {theta} degrees: {:.4}, Fresnel {want:.4}",
            got[1]
        );
        // the realtime frame: what the water shows over the sky it mirrors
        r.render(gpu(), &state).unwrap();
        let hdr = r.read_hdr(gpu()).unwrap();
        let got = centre(&|x, y| {
            let p = hdr[(y * W + x) as usize];
            [p[0], p[1], p[2]]
        });
        let t = (theta as f32).to_radians();
        let mirrored = Vec3::new(t.sin(), t.cos(), 0.0);
        let (mode, cloud, sun) = rainforge_runtime::uniforms::sky_params(&state);
        let sky = rainforge_runtime::uniforms::sky_radiance(mirrored, mode, cloud, sun);
        let ratio = got[1] / sky.y as f64;
        assert!(
            (ratio / want - 1.0).abs() < 0.1,
            "realtime at {theta} degrees: {ratio:.4} of the sky, Fresnel {want:.4}"
        );
    }
}

#[test]
fn the_same_seed_and_samples_give_the_same_reference() {
    let m = constant_material(0.3, 0.4, 0.5, 0.0);
    let scene = plane();
    let state = view_at(60.0);
    let _g = lock();
    let r = Renderer::new(gpu(), &m, &scene, 16, 9).unwrap();
    let run = |seed: u64| {
        let opts = ReferenceOptions {
            spp: 8,
            seed,
            ..Default::default()
        };
        render_reference(gpu(), &r, &scene, &state, &opts, &mut |_, _| {})
            .unwrap()
            .radiance
    };
    let a = run(7);
    assert_eq!(a, run(7));
    assert_ne!(a, run(8));
    // traced a range of pixels at a time (as a frame too large for the
    // buffers is), the image is the same
    let opts = ReferenceOptions {
        spp: 8,
        seed: 7,
        paths: 100,
        ..Default::default()
    };
    let ranged = render_reference(gpu(), &r, &scene, &state, &opts, &mut |_, _| {})
        .unwrap()
        .radiance;
    assert_eq!(a, ranged);
}

/// The built-in street (no cars) under `preset` with its rain at `rate`
/// mm/h, effects off, at 64 x 36: a renderer that labels its frames, and
/// the frame.
fn street(preset: &str, rate: f32) -> (Scene, Renderer, FrameState) {
    use rainforge_runtime::preset::{frame_state, material_of_preset, weather_at};
    let p = rainforge_presets::library::get(preset).unwrap();
    let m = material_of_preset(&p, std::path::Path::new(".")).unwrap();
    let scene = rainforge_runtime::scene::build(&rainforge_runtime::SceneOptions {
        cars: false,
        ..Default::default()
    });
    let mut r = Renderer::new(gpu(), &m, &scene, 64, 36).unwrap();
    r.set_labels(gpu(), true).unwrap();
    let mut weather = p.weather.clone();
    weather.rain_rate = rate;
    let (w, d) = weather_at(&weather, weather.time);
    let mut f = frame_state(&w, &d, CameraPreset::Driver, true);
    f.effects = false;
    (scene, r, f)
}

/// Per class: (realtime, reference) mean luminance.
fn by_class(
    r: &Renderer,
    img: &rainforge_runtime::reference::ReferenceImage,
) -> Vec<(&'static str, f64, f64)> {
    let hdr = r.read_hdr(gpu()).unwrap();
    let labels = r.read_labels(gpu()).unwrap();
    rainforge_runtime::reference::luminance_by_class(&labels.ids, &hdr, &img.radiance, 20)
        .iter()
        .map(|c| (c.class, c.realtime, c.reference))
        .collect()
}

#[test]
fn the_wet_street_agrees_with_its_reference_surface_by_surface() {
    let _g = lock();
    let (scene, r, f) = street("heavy-rain", 25.0);
    let opts = ReferenceOptions {
        spp: 64,
        ..Default::default()
    };
    let img = render_reference(gpu(), &r, &scene, &f, &opts, &mut |_, _| {}).unwrap();
    let table = by_class(&r, &img);
    for class in ["road", "pavement", "building"] {
        let (rt, re) = table
            .iter()
            .find(|c| c.0 == class)
            .map(|c| (c.1, c.2))
            .unwrap_or_else(|| panic!("no {class} in {table:?}"));
        let ratio = rt / re;
        assert!(
            (0.8..1.25).contains(&ratio),
            "{class}: realtime {rt:.4}, reference {re:.4} ({ratio:.2}x); {table:?}"
        );
    }
}

#[test]
fn porous_surfaces_are_darker_wet_than_dry_in_both_renderers() {
    let _g = lock();
    // the same sky, sun and exposure, no haze: only the water differs
    let (scene, r, mut wet) = street("heavy-rain", 25.0);
    wet.extinction = 0.0;
    let mut dry = wet;
    dry.weather.rain_rate = 0.0;
    dry.weather.wetness = 0.0;
    dry.weather.water_level = 0.0;
    dry.water_film_mm = 0.0;
    dry.texture_water_mm = 0.0;
    let opts = ReferenceOptions {
        spp: 32,
        ..Default::default()
    };
    let mut means = Vec::new();
    for f in [&dry, &wet] {
        let img = render_reference(gpu(), &r, &scene, f, &opts, &mut |_, _| {}).unwrap();
        means.push(by_class(&r, &img));
    }
    for class in ["road", "pavement"] {
        let at = |k: usize| *means[k].iter().find(|c| c.0 == class).unwrap();
        let (d, w) = (at(0), at(1));
        assert!(
            w.1 < d.1,
            "realtime {class}: wet {:.4}, dry {:.4}",
            w.1,
            d.1
        );
        assert!(
            w.2 < d.2,
            "reference {class}: wet {:.4}, dry {:.4}",
            w.2,
            d.2
        );
    }
}

#[test]
fn render_reference_writes_the_traced_frame_its_hdr_and_its_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ref");
    let o = out.to_str().unwrap();
    let r = crate::cli::run(&[
        "render",
        "heavy-rain",
        "--reference",
        "--spp",
        "2",
        "--compare",
        "--size",
        "16x9",
        "--out",
        o,
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(
        r.err.contains("realtime") && r.err.contains("reference"),
        "{}",
        r.err
    );
    for f in ["frame_0000.png", "frame_0000.exr", "frame_0000.json"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("frame_0000.json")).unwrap())
            .unwrap();
    assert_eq!(meta["reference"]["spp"], 2, "{meta}");
    assert!(meta["reference"]["samples_per_s"].as_f64().unwrap() > 0.0);
    assert!(!meta["compare"].as_array().unwrap().is_empty(), "{meta}");
    // bad samples are refused before anything is rendered
    let bad = dir.path().join("bad");
    let r = crate::cli::run(&[
        "render",
        "heavy-rain",
        "--reference",
        "--spp",
        "0",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.err);
    assert!(r.err.contains("--spp"), "{}", r.err);
    assert!(!bad.exists());
}

#[test]
fn the_reference_tone_maps_as_the_realtime_frame_does() {
    // the realtime frame's own radiance through the reference's tone map
    // gives the realtime frame's pixels
    let _g = lock();
    let (_, r, f) = street("heavy-rain", 25.0);
    r.render(gpu(), &f).unwrap();
    let hdr = r.read_hdr(gpu()).unwrap();
    let img = rainforge_runtime::reference::ReferenceImage {
        width: 64,
        height: 36,
        radiance: hdr.iter().map(|p| [p[0], p[1], p[2]]).collect(),
        surfaces: Vec::new(),
        spp: 1,
        noise: None,
        exposure: rainforge_runtime::uniforms::exposure_of(&f),
        seconds: 0.0,
        triangles: 0,
        effects: false,
    };
    let ours = img.to_rgba();
    let theirs = r.read_rgba(gpu()).unwrap();
    let worst = ours
        .pixels()
        .zip(theirs.pixels())
        .flat_map(|(a, b)| (0..3).map(move |k| a[k].abs_diff(b[k])))
        .max()
        .unwrap();
    assert!(worst <= 2, "{worst} levels apart");
}
