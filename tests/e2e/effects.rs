//! Effect graphs end to end: the built-in rainfall against the physics it
//! claims (Marshall-Palmer counts, Gunn-Kinzer speeds), its streaks at
//! night, frame-rate independence, determinism, golden WGSL, and the bad
//! input an effect can get.

use crate::cli::run;
use crate::render::{gpu, lock};
use rainforge_graph::Graph;
use rainforge_presets::{library, physics};
use rainforge_runtime::passes::effects::ParticleData;
use rainforge_runtime::preset::{effects_of_preset, frame_state, material_of_preset, weather_at};
use rainforge_runtime::{CameraPreset, FrameState, Renderer, SceneOptions, scene};
use std::path::Path;

const W: u32 = 320;
const H: u32 = 180;

fn rain_graph() -> Graph {
    let text = std::fs::read_to_string(crate::root().join("examples/effects/rain.ron")).unwrap();
    Graph::from_ron(&text).unwrap()
}

/// A renderer of a built-in preset with its effects, and the preset's frame
/// state at `rain_rate` (wind as given).
fn rain_renderer(preset: &str, cars: bool, w: u32, h: u32) -> Renderer {
    let scene = scene::build(&SceneOptions {
        seed: 1,
        cars,
        ..SceneOptions::default()
    });
    rain_renderer_on(preset, &scene, w, h)
}

/// The street without its buildings: a crosswind's rain reaches the road
/// (with them, the buildings upwind shelter it from the slanting drops).
fn open_street() -> rainforge_runtime::Scene {
    open_street_with(false)
}

fn open_street_with(cars: bool) -> rainforge_runtime::Scene {
    let mut s = scene::build(&SceneOptions {
        seed: 1,
        cars,
        ..SceneOptions::default()
    });
    s.surfaces
        .retain(|x| !x.name.starts_with("Facade") && !x.name.starts_with("Window"));
    s
}

fn rain_renderer_on(preset: &str, scene: &rainforge_runtime::Scene, w: u32, h: u32) -> Renderer {
    let p = library::get(preset).unwrap();
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let mut r = Renderer::new(gpu(), &m, scene, w, h).unwrap();
    // the rain alone (the presets' splashes, spray and glows have tests of
    // their own)
    let rain: Vec<_> = effects_of_preset(&p, Path::new("."))
        .unwrap()
        .into_iter()
        .filter(|e| e.name == "rain")
        .collect();
    r.set_effects(gpu(), &rain).unwrap();
    r
}

fn state(preset: &str, rain_rate: f32, wind: (f32, f32), time: f32) -> FrameState {
    let p = library::get(preset).unwrap();
    let mut weather = p.weather.clone();
    weather.rain_rate = rain_rate;
    weather.stopped_after = None;
    weather.wind.speed = wind.0;
    weather.wind.direction_deg = wind.1;
    let (w, d) = weather_at(&weather, time);
    frame_state(&w, &d, CameraPreset::Driver, true)
}

/// The rain graph's container parameter, by name (its default).
fn param(g: &Graph, name: &str) -> f64 {
    g.parameter(name).unwrap().default.components()[0] as f64
}

/// Drops the rain container holds at `rate` by Marshall-Palmer: N(D)
/// integrated over the drawn sizes, times the box's density-weighted volume.
fn marshall_palmer_count(rate: f64) -> f64 {
    let g = rain_graph();
    let (lo, hi) = (param(&g, "min_diameter"), param(&g, "max_diameter"));
    let per_m3 = physics::drops_per_m3_above(rate, lo) - physics::drops_per_m3_above(rate, hi);
    let (w, d, top, far) = (
        param(&g, "container_width"),
        param(&g, "container_depth"),
        param(&g, "container_top"),
        param(&g, "far_density"),
    );
    per_m3 * w * d * (1.0 + far) / 2.0 * top
}

/// The drops of the whole rain box: its particles, the drops its layer
/// stands for and those out of the view.
fn live(r: &Renderer) -> f64 {
    let stats = r.effect_stats(gpu()).unwrap();
    let (name, s) = &stats[0];
    assert!(name.contains("rain"), "{name}");
    s.live as f64 + s.layer_drops as f64 + s.unseen_drops as f64
}

#[test]
fn live_drops_follow_marshall_palmer_at_2_10_and_25_mm_h() {
    let _g = lock();
    let r = rain_renderer("heavy-rain", false, 64, 36);
    let mut counts = Vec::new();
    for rate in [2.0f32, 10.0, 25.0] {
        // a fresh start at each rate: the prewarm reaches the steady state
        r.render(gpu(), &state("heavy-rain", rate, (0.0, 0.0), 100.0 + rate))
            .unwrap();
        r.render(
            gpu(),
            &state("heavy-rain", rate, (0.0, 0.0), 100.0 + rate - 1.0),
        )
        .unwrap();
        let n = live(&r);
        let want = marshall_palmer_count(rate as f64);
        eprintln!("{rate} mm/h: {n} live drops, Marshall-Palmer {want:.0}");
        assert!(
            (n - want).abs() <= 0.1 * want,
            "{rate} mm/h: {n} live drops, Marshall-Palmer gives {want:.0}"
        );
        counts.push(n);
    }
    assert!(counts[2] >= 280_000.0, "{counts:?}");
    // the count follows the rate continuously, not in classes
    r.render(gpu(), &state("heavy-rain", 11.0, (0.0, 0.0), 300.0))
        .unwrap();
    let n11 = live(&r);
    assert!(
        n11 > counts[1] * 1.02 && n11 < counts[2],
        "{n11} vs {counts:?}"
    );
    // no rain, no drops
    r.render(gpu(), &state("heavy-rain", 0.0, (0.0, 0.0), 400.0))
        .unwrap();
    assert_eq!(live(&r), 0.0);
    // drawn drop by drop all the way, the particles alone are the count
    let mut s = state("heavy-rain", 25.0, (0.0, 0.0), 500.0);
    s.full_rain_detail = true;
    r.render(gpu(), &s).unwrap();
    let stats = r.effect_stats(gpu()).unwrap();
    let full = stats[0].1.live as f64;
    assert_eq!(stats[0].1.layer_drops, 0.0);
    assert_eq!(stats[0].1.unseen_drops, 0.0);
    assert!(
        (full - counts[2]).abs() <= 0.03 * counts[2],
        "25 mm/h: {full} particles at full detail, {} particles and layer drops",
        counts[2]
    );
}

fn alive(r: &Renderer) -> Vec<ParticleData> {
    r.effect_particles(gpu(), 0)
        .unwrap()
        .into_iter()
        .filter(|p| p.alive != 0)
        .collect()
}

#[test]
fn drops_fall_at_gunn_kinzer_speeds_with_marshall_palmer_sizes_and_end_at_the_surfaces() {
    let _g = lock();
    let r = rain_renderer("heavy-rain", true, 64, 36);
    let rate = 10.0;
    // wind along the road at 5 m/s (across it, the buildings upwind would
    // shelter the street from the slanting rain)
    let mut s = state("heavy-rain", rate, (5.0, 0.0), 50.0);
    // every drop a particle: the whole box
    s.full_rain_detail = true;
    r.render(gpu(), &s).unwrap();
    let drops = alive(&r);
    assert!(drops.len() > 100_000, "{}", drops.len());
    let g = rain_graph();
    let (lo, hi) = (param(&g, "min_diameter"), param(&g, "max_diameter"));
    let mut mean_d = 0.0;
    for p in &drops {
        let d = p.custom[0] as f64;
        assert!((lo - 1e-4..=hi + 1e-4).contains(&d), "diameter {d}");
        let v = physics::terminal_velocity(d);
        assert!(
            (-p.velocity[1] as f64 - v).abs() <= 0.01 * v + 1e-3,
            "a {d} mm drop falls at {} m/s, Gunn-Kinzer gives {v}",
            -p.velocity[1]
        );
        assert!(p.velocity[0].abs() < 1e-3 && (p.velocity[2].abs() - 5.0).abs() < 1e-3);
        // above the road and pavements, below the box's top
        assert!(
            p.position[1] > -0.35 && p.position[1] <= 6.0 + 1e-3,
            "{:?}",
            p.position
        );
        mean_d += d / drops.len() as f64;
    }
    // the drops in the air are distributed as N(D) on [lo, hi]
    let l = physics::lambda(rate as f64);
    let (mut s0, mut s1) = (0.0, 0.0);
    for k in 0..10_000 {
        let d = lo + (k as f64 + 0.5) * (hi - lo) / 10_000.0;
        let n = (-l * d).exp();
        s0 += n;
        s1 += n * d;
    }
    let want = s1 / s0;
    assert!(
        (mean_d - want).abs() < 0.02 * want,
        "mean diameter {mean_d:.4} mm, Marshall-Palmer {want:.4} mm"
    );
    // no drops inside or under a car
    let cars = r.cars_at(s.time, s.water_film_mm);
    assert!(!cars.is_empty());
    for c in &cars {
        let under = drops
            .iter()
            .filter(|p| {
                (p.position[0] - c.position.x).abs() < 0.8
                    && (p.position[2] - c.position.z).abs() < 2.0
                    && p.position[1] < 0.9
            })
            .count();
        assert_eq!(under, 0, "drops under the car at {:?}", c.position);
    }
}

#[test]
fn thirty_and_sixty_fps_reach_the_same_particle_state() {
    let _g = lock();
    let a = rain_renderer("heavy-rain", true, 32, 18);
    let b = rain_renderer("heavy-rain", true, 32, 18);
    let t0 = 20.0f32;
    // every drop a particle: the whole box's state
    let at = |t: f32| {
        let mut s = state("heavy-rain", 10.0, (3.0, 45.0), t);
        s.full_rain_detail = true;
        s
    };
    for k in 0..=10 {
        a.render(gpu(), &at(t0 + k as f32 / 30.0)).unwrap();
    }
    for k in 0..=20 {
        b.render(gpu(), &at(t0 + k as f32 / 60.0)).unwrap();
    }
    let (pa, pb) = (
        a.effect_particles(gpu(), 0).unwrap(),
        b.effect_particles(gpu(), 0).unwrap(),
    );
    assert_eq!(pa.len(), pb.len());
    let differ = pa.iter().zip(&pb).filter(|(x, y)| x != y).count();
    assert_eq!(differ, 0, "{differ} particles differ between 30 and 60 fps");
    assert_eq!(
        a.effect_stats(gpu()).unwrap()[0].1.steps,
        b.effect_stats(gpu()).unwrap()[0].1.steps
    );
    assert!(alive(&a).len() > 100_000);
}

/// Luminance (0..1) of a pixel.
fn luma(p: &image::Rgba<u8>) -> f64 {
    (0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64) / 255.0
}

/// Where the rain frame is brighter than the frame without effects, and the
/// orientation of those differences: (fraction of pixels changed, coherence
/// of the structure tensor 0..1, tilt of the streaks from vertical in
/// degrees, positive when their tops lean right).
fn streaks(on: &image::RgbaImage, off: &image::RgbaImage) -> (f64, f64, f64) {
    let (w, h) = on.dimensions();
    let d: Vec<f64> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| (luma(on.get_pixel(x, y)) - luma(off.get_pixel(x, y))).max(0.0))
        .collect();
    let at = |x: u32, y: u32| d[(y * w + x) as usize];
    let changed = d.iter().filter(|v| **v > 2.0 / 255.0).count() as f64 / d.len() as f64;
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    assert!(
        mean < 0.08,
        "the rain is a veil over the frame, not streaks: mean change {mean}"
    );
    let (mut jxx, mut jyy, mut jxy) = (0.0, 0.0, 0.0);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let gx = at(x + 1, y) - at(x - 1, y);
            let gy = at(x, y + 1) - at(x, y - 1);
            jxx += gx * gx;
            jyy += gy * gy;
            jxy += gx * gy;
        }
    }
    let coherence = ((jxx - jyy).powi(2) + 4.0 * jxy * jxy).sqrt() / (jxx + jyy).max(1e-12);
    // the dominant gradient direction; streaks run across it
    let theta = 0.5 * (2.0 * jxy).atan2(jxx - jyy);
    // streak direction (image y down): theta + 90 degrees; tilt from vertical
    let (sx, sy) = (
        (theta + std::f64::consts::FRAC_PI_2).cos(),
        (theta + std::f64::consts::FRAC_PI_2).sin(),
    );
    // orient it pointing up the image (sy < 0) and measure its lean
    let (sx, sy) = if sy > 0.0 { (-sx, -sy) } else { (sx, sy) };
    let tilt = sx.atan2(-sy).to_degrees();
    (changed, coherence, tilt)
}

#[test]
fn rain_at_night_is_thin_streaks_along_the_fall_tilted_by_the_wind_and_the_camera_motion() {
    let _g = lock();
    let (w, h) = (480, 270);
    let r = rain_renderer_on("wet-night-road", &open_street(), w, h);
    // each frame a fresh start (more than the effects' gap apart), so the
    // rain of each wind is simulated from its own prewarm
    let at = std::cell::Cell::new(3600.0f32);
    let frame = |wind: (f32, f32), effects: bool| {
        at.set(at.get() + 100.0);
        let mut s = state("wet-night-road", 25.0, wind, at.get());
        s.effects = effects;
        // the streaks of the particles (the rain layer's lean against
        // theirs has a test of its own)
        s.full_rain_detail = true;
        // still water: the frames lie 100 s apart, and the rings in the
        // puddles would differ too
        s.simulation = false;
        r.render(gpu(), &s).unwrap();
        r.read_rgba(gpu()).unwrap()
    };
    let off = frame((0.0, 0.0), false);
    let calm = frame((0.0, 0.0), true);
    let (changed, coherence, tilt) = streaks(&calm, &off);
    eprintln!("calm: {changed:.3} changed, coherence {coherence:.2}, tilt {tilt:.1}");
    assert!(changed > 0.05, "no rain to see: {changed}");
    assert!(
        coherence > 0.35,
        "the differences are not streaks: coherence {coherence}"
    );
    assert!(tilt.abs() < 8.0, "calm rain leans {tilt} degrees");
    // wind towards +x: the camera looks along +z, so +x is to the left of
    // the image; drops drift left as they fall, the streaks' tops lean right
    let (_, c_left, tilt_left) = streaks(&frame((8.0, 90.0), true), &off);
    let (_, c_right, tilt_right) = streaks(&frame((8.0, 270.0), true), &off);
    eprintln!(
        "wind +x: tilt {tilt_left:.1} (coherence {c_left:.2}); wind -x: tilt {tilt_right:.1}"
    );
    assert!(c_left > 0.3 && c_right > 0.3, "{c_left} {c_right}");
    assert!(
        tilt_left > 10.0 && tilt_right < -10.0,
        "{tilt_left} {tilt_right}"
    );
    // a camera that moves sees the drops move against it (thesis 4.3.4):
    // moving towards +x (left in the image) in calm air, the streaks lean
    // as in a wind towards -x, and the other way moving to -x
    let moving = |vx: f32| {
        at.set(at.get() + 100.0);
        let mut s = state("wet-night-road", 25.0, (0.0, 0.0), at.get());
        s.simulation = false;
        s.full_rain_detail = true;
        s.camera_velocity = glam::Vec3::new(vx, 0.0, 0.0);
        r.render(gpu(), &s).unwrap();
        r.read_rgba(gpu()).unwrap()
    };
    let (_, c_plus, tilt_plus) = streaks(&moving(8.0), &off);
    let (_, c_minus, tilt_minus) = streaks(&moving(-8.0), &off);
    eprintln!(
        "camera to +x: tilt {tilt_plus:.1} (coherence {c_plus:.2}); to -x: tilt {tilt_minus:.1}"
    );
    assert!(c_plus > 0.3 && c_minus > 0.3, "{c_plus} {c_minus}");
    assert!(
        tilt_plus < -10.0 && tilt_minus > 10.0,
        "camera moving: {tilt_plus} {tilt_minus}"
    );
    // the same frame on another renderer is the same image
    let t = at.get() + 100.0;
    let image = |r: &Renderer| {
        r.render(gpu(), &state("wet-night-road", 25.0, (8.0, 90.0), t))
            .unwrap();
        r.read_rgba(gpu()).unwrap()
    };
    let other = rain_renderer_on("wet-night-road", &open_street(), w, h);
    assert_eq!(image(&r), image(&other));
}

#[test]
fn heavy_rain_by_day_has_rain_in_the_air() {
    let _g = lock();
    let r = rain_renderer("heavy-rain", true, W, H);
    let p = library::get("heavy-rain").unwrap();
    let (wk, d) = weather_at(&p.weather, p.weather.time);
    let mut s = frame_state(&wk, &d, CameraPreset::Driver, true);
    r.render(gpu(), &s).unwrap();
    let on = r.read_rgba(gpu()).unwrap();
    s.effects = false;
    r.render(gpu(), &s).unwrap();
    let off = r.read_rgba(gpu()).unwrap();
    let (changed, coherence, _) = streaks(&on, &off);
    eprintln!("heavy rain by day: {changed:.3} changed, coherence {coherence:.2}");
    assert!(changed > 0.01, "heavy-rain shows no rain: {changed}");
}

/// A frame: its image and its linear radiance.
type Shot = (image::RgbaImage, Vec<[f32; 4]>);

/// The mean of `on - off` in linear luminance (the radiance the rain
/// adds, before tone mapping and 8 bits round the faint far drops away),
/// over the image and over 8 horizontal bands.
fn contribution(on: &Shot, off: &Shot) -> (f64, Vec<f64>) {
    let (w, h) = on.0.dimensions();
    let y = |p: &[f32; 4]| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
    let mut bands = vec![0.0; 8];
    for (i, (a, b)) in on.1.iter().zip(&off.1).enumerate() {
        let row = i as u32 / w;
        bands[(row * 8 / h) as usize] += (y(a) - y(b)) / (w as f64 * (h as f64 / 8.0));
    }
    (bands.iter().sum::<f64>() / 8.0, bands)
}

/// The rain effect with its layer's slices set (0: no layer).
fn rain_with_slices(slices: i64) -> rainforge_runtime::passes::effects::EffectModule {
    let mut g = rain_graph();
    let layer = g.nodes.iter_mut().find(|n| n.kind == "rain.layer").unwrap();
    layer.settings.insert(
        "slices".into(),
        rainforge_graph::document::Setting::Int(slices),
    );
    let c = rainforge_codegen::compile(&g).unwrap();
    rainforge_runtime::passes::effects::EffectModule {
        name: "rain".into(),
        wgsl: c.wgsl,
        interface: c.interface,
        parameters: Default::default(),
    }
}

/// A frame of the rain effect alone at 25 mm/h in a crosswind, at full
/// detail or layered (or without effects), and the rain's figures.
fn rain_frame(
    r: &Renderer,
    preset: &str,
    t: f32,
    effects: bool,
    full: bool,
) -> (Shot, rainforge_runtime::passes::effects::EffectStats) {
    let mut s = state(preset, 25.0, (6.0, 90.0), t);
    s.effects = effects;
    s.full_rain_detail = full;
    s.simulation = false;
    r.render(gpu(), &s).unwrap();
    let stats = r.effect_stats(gpu()).unwrap();
    (
        (r.read_rgba(gpu()).unwrap(), r.read_hdr(gpu()).unwrap()),
        stats[0].1,
    )
}

#[test]
fn the_rain_layer_draws_the_rain_full_detail_draws_with_fewer_particles() {
    let _g = lock();
    let (w, h) = (320, 180);
    for preset in ["heavy-rain", "wet-night-road"] {
        // an open street (a crosswind's drops reach the road) with its
        // cars: they and the kerbs hide the rain behind them
        let r = rain_renderer_on(preset, &open_street_with(true), w, h);
        let t = 1000.0;
        let (off, _) = rain_frame(&r, preset, t, false, false);
        let (full, full_stats) = rain_frame(&r, preset, t, true, true);
        let (layered, stats) = rain_frame(&r, preset, t, true, false);
        let (c_full, bands_full) = contribution(&full, &off);
        let (c_layer, bands_layer) = contribution(&layered, &off);
        eprintln!(
            "{preset}: the rain adds {c_full:.5} at full detail ({} particles), {c_layer:.5} layered ({} particles, {:.0} in the layer)",
            full_stats.live, stats.live, stats.layer_drops
        );
        eprintln!("  bands full    {bands_full:.5?}\n  bands layered {bands_layer:.5?}");
        let (_, _, tilt_full) = streaks(&full.0, &off.0);
        let (_, coherence, tilt_layer) = streaks(&layered.0, &off.0);
        eprintln!(
            "  tilt: full {tilt_full:.1}, layered {tilt_layer:.1} (coherence {coherence:.2})"
        );
        // far fewer particles, the same drops in all
        assert!(
            stats.live * 2 < full_stats.live,
            "{} {}",
            stats.live,
            full_stats.live
        );
        let all = stats.live as f64 + stats.layer_drops as f64 + stats.unseen_drops as f64;
        assert!(
            (all - full_stats.live as f64).abs() < 0.05 * full_stats.live as f64,
            "{all} drops layered, {} at full detail",
            full_stats.live
        );
        // by day the drops darken the sky and lighten the road: the bands
        // are held to the size of the rain's change, not to their sum
        let scale = bands_full.iter().map(|b| b.abs()).sum::<f64>() / 8.0;
        assert!(scale > 1e-4, "{preset}: no rain to compare: {bands_full:?}");
        if preset == "wet-night-road" {
            assert!(
                (c_layer - c_full).abs() <= 0.1 * c_full,
                "{preset}: the layered rain adds {c_layer:.5} to the frame, full detail {c_full:.5}"
            );
        }
        for (i, (a, b)) in bands_layer.iter().zip(&bands_full).enumerate() {
            assert!(
                (a - b).abs() <= 0.15 * b.abs().max(scale),
                "{preset}: band {i}: layered {a:.5}, full detail {b:.5}"
            );
        }
        // the same streak direction in the wind
        assert!(
            tilt_full.abs() > 5.0,
            "{preset}: the wind does not tilt the rain: {tilt_full}"
        );
        assert!(
            (tilt_layer - tilt_full).abs() <= 5.0,
            "{preset}: layered streaks lean {tilt_layer:.1} degrees, full detail {tilt_full:.1}"
        );
        if preset != "wet-night-road" {
            continue;
        }
        // no seam: moving the boundary (how wide a drop must be to be a
        // particle) moves nothing in the rain's contribution
        let mut params = std::collections::BTreeMap::new();
        for (k, pixels) in [0.25f32, 4.0].into_iter().enumerate() {
            params.insert(
                "detail_pixels".to_string(),
                rainforge_graph::Value::F32(pixels),
            );
            r.set_effect_parameters(gpu(), "rain", &params);
            // another time: the cars have moved (the rain at full detail
            // there is the reference)
            let t = 2000.0 + 100.0 * k as f32;
            let (off, _) = rain_frame(&r, preset, t, false, false);
            let (full, _) = rain_frame(&r, preset, t, true, true);
            let (on, s) = rain_frame(&r, preset, t, true, false);
            let (c, _) = contribution(&on, &off);
            let (f, _) = contribution(&full, &off);
            eprintln!(
                "  detail_pixels {pixels}: {} particles, the rain adds {c:.5}, {f:.5} at full detail",
                s.live
            );
            assert!(
                (c - f).abs() <= 0.1 * f,
                "{preset}: with the boundary moved (detail_pixels {pixels}): layered {c:.5}, full {f:.5}"
            );
        }
        // without the layer in the graph, only the near particles are left
        let mut bare = rain_renderer_on(preset, &open_street_with(true), w, h);
        bare.set_effects(gpu(), &[rain_with_slices(0)]).unwrap();
        let (near_only, s) = rain_frame(&bare, preset, t, true, false);
        let (c_near, _) = contribution(&near_only, &off);
        eprintln!(
            "  no layer: the rain adds {c_near:.5}, {} particles",
            s.live
        );
        assert_eq!(s.layer_drops, 0.0);
        assert_eq!(s.live, stats.live);
        assert!(
            c_near < 0.6 * c_layer && c_near > 0.0,
            "without its layer the rain adds {c_near:.5}, with it {c_layer:.5}"
        );
    }
}

#[test]
fn the_built_in_rain_matches_its_golden_wgsl_and_interface() {
    let compiled = rainforge_codegen::compile(&rain_graph()).unwrap();
    insta::assert_snapshot!("wgsl_effect_rain", compiled.wgsl);
    insta::assert_snapshot!("interface_effect_rain", compiled.interface.to_ron());
    // the same graph, the same bytes
    assert_eq!(
        rainforge_codegen::compile(&Graph::from_ron(&rain_graph().to_ron()).unwrap())
            .unwrap()
            .wgsl,
        compiled.wgsl
    );
    // every entry point of the contract is there and validated
    let module = compiled.module();
    for e in [
        "cs_spawn",
        "cs_initialize",
        "cs_update",
        "cs_scan",
        "cs_compact",
        "vs_effect",
        "fs_effect",
    ] {
        assert!(module.entry_points.iter().any(|p| p.name == e), "{e}");
    }
    assert!(crate::conformance::spec_problems(&compiled.wgsl).is_empty());
}

/// An effect graph from the rain graph with one change.
fn broken(change: impl FnOnce(&mut Graph)) -> std::path::PathBuf {
    let mut g = rain_graph();
    change(&mut g);
    let dir = tempfile::tempdir().unwrap().keep();
    let path = dir.join("broken.ron");
    std::fs::write(&path, g.to_ron()).unwrap();
    path
}

/// A new node `id` of `kind` whose `port` replaces what fed the rain's
/// initialize context there.
fn feed_initialize(g: &mut Graph, id: u32, kind: &str, port: &str) {
    use rainforge_graph::{Link, Node, NodeId, PortRef};
    g.nodes.push(Node::new(NodeId(id), kind));
    g.links
        .retain(|l| l.to.node != NodeId(31) || l.to.port != port);
    g.links.push(Link::new(
        PortRef::new(NodeId(id), port),
        PortRef::new(NodeId(31), port),
    ));
}

#[test]
fn bad_effect_graphs_are_refused_naming_the_node() {
    use rainforge_graph::{Link, Node, NodeId, PortRef, Setting, Value};
    let cases: Vec<(&str, std::path::PathBuf, &str)> = vec![
        (
            "a node outside its context",
            broken(|g| {
                // a per-particle random number cannot feed the spawn rate
                g.nodes.push(Node::new(NodeId(90), "particle.random"));
                g.links
                    .retain(|l| l.to.node != NodeId(11) || l.to.port != "b");
                g.links.push(Link::new(
                    PortRef::new(NodeId(90), "value"),
                    PortRef::new(NodeId(11), "b"),
                ));
            }),
            "#90",
        ),
        (
            "a material node in an effect",
            broken(|g| g.nodes.push(Node::new(NodeId(91), "input.uv"))),
            "#91",
        ),
        (
            "a missing output context",
            broken(|g| {
                g.nodes.retain(|n| n.kind != "effect.output");
                g.links.retain(|l| l.to.node != NodeId(62));
            }),
            "output context",
        ),
        (
            "an attribute nothing writes",
            broken(|g| {
                // the colour is never written; the output reads it
                g.links
                    .retain(|l| l.to.node != NodeId(62) || l.to.port != "color");
                g.links.push(Link::new(
                    PortRef::new(NodeId(50), "color"),
                    PortRef::new(NodeId(62), "color"),
                ));
            }),
            "#50",
        ),
        (
            "a negative spawn rate",
            broken(|g| {
                g.links.retain(|l| l.to.node != NodeId(12));
                g.node_mut(NodeId(12))
                    .unwrap()
                    .inputs
                    .insert("rate".into(), Value::F32(-5.0));
            }),
            "#12",
        ),
        (
            "births per event that are negative",
            broken(|g| {
                g.node_mut(NodeId(12))
                    .unwrap()
                    .inputs
                    .insert("per_event".into(), Value::F32(-1.0));
            }),
            "#12",
        ),
        (
            "an event read where no effect's events spawn particles",
            broken(|g| feed_initialize(g, 92, "particle.event", "position")),
            "#92",
        ),
        (
            "a source read where spawn has no emitter",
            broken(|g| feed_initialize(g, 93, "particle.source", "velocity")),
            "#93",
        ),
        (
            "an emitter that also spawns on events",
            broken(|g| {
                let spawn = g.node_mut(NodeId(12)).unwrap();
                spawn
                    .settings
                    .insert("emitter".into(), Setting::Text("wheels".into()));
                spawn
                    .settings
                    .insert("events_of".into(), Setting::Text("rain".into()));
            }),
            "#12",
        ),
        (
            "landings on the ripples without events",
            broken(|g| {
                // the rain's update raises no event, and its drops still
                // claim to land on the ripples
                g.links
                    .retain(|l| l.to.node != NodeId(42) || l.to.port != "event");
            }),
            "#42",
        ),
        (
            "a budget past the library's limit",
            broken(|g| {
                g.node_mut(NodeId(12))
                    .unwrap()
                    .settings
                    .insert("capacity".into(), Setting::Int(1 << 30));
            }),
            "#12",
        ),
    ];
    for (what, path, needle) in cases {
        let out = path.with_extension("wgsl");
        let r = run(&[
            "compile",
            path.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 1, "{what}: {}", r.err);
        assert!(r.err.contains(needle), "{what}: {}", r.err);
        assert!(!out.exists(), "{what}: something was written");
        let v = run(&["validate", path.to_str().unwrap()]);
        assert_eq!(v.code, 1, "{what}: validate: {}", v.err);
    }
}

#[test]
fn a_budget_beyond_the_adapter_is_refused_naming_the_node() {
    let _g = lock();
    gpu(); // the driver's folders, set once
    // a device that binds 64 MiB per storage buffer, and a budget of a
    // million particles (80 MiB)
    let small = rainforge_runtime::Gpu::with_storage_limit(64 << 20).unwrap();
    let limit = small.device.limits().max_storage_buffer_binding_size;
    assert!(limit <= 64 << 20, "{limit}");
    let mut g = rain_graph();
    g.node_mut(rainforge_graph::NodeId(12))
        .unwrap()
        .settings
        .insert("capacity".into(), rainforge_graph::Setting::Int(1 << 20));
    let compiled = rainforge_codegen::compile(&g).unwrap();
    let module = rainforge_runtime::passes::effects::EffectModule {
        name: "rain".into(),
        wgsl: compiled.wgsl,
        interface: compiled.interface,
        parameters: Default::default(),
    };
    let p = library::get("heavy-rain").unwrap();
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let scene = scene::build(&SceneOptions::default());
    let mut r = Renderer::new(&small, &m, &scene, 32, 18).unwrap();
    let e = r
        .set_effects(&small, std::slice::from_ref(&module))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("\"rain\"") && e.contains("#12 (effect.spawn)") && e.contains("1048576"),
        "{e}"
    );
    // the renderer goes on without it; the same budget fits this adapter
    r.render(&small, &state("heavy-rain", 10.0, (0.0, 0.0), 10.0))
        .unwrap();
    assert!(r.effect_names().is_empty());
    let mut big = Renderer::new(gpu(), &m, &scene, 32, 18).unwrap();
    big.set_effects(gpu(), &[module]).unwrap();
    // and the library refuses what no adapter could run, on the node
    let mut g = rain_graph();
    g.node_mut(rainforge_graph::NodeId(12))
        .unwrap()
        .settings
        .insert(
            "capacity".into(),
            rainforge_graph::Setting::Int(rainforge_graph::library::MAX_CAPACITY + 1),
        );
    let e = rainforge_codegen::compile(&g).unwrap_err().to_string();
    assert!(e.contains("#12") && e.contains("capacity"), "{e}");
}

#[test]
fn a_preset_naming_a_missing_effect_file_is_refused_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let mut preset = library::get("heavy-rain").unwrap();
    preset.name = "my rain".into();
    preset.effects = vec![rainforge_presets::preset::EffectRef {
        effect: "effects/nowhere.ron".into(),
        parameters: Default::default(),
    }];
    let path = dir.path().join("p.ron");
    std::fs::write(&path, preset.to_ron()).unwrap();
    let out = dir.path().join("frames");
    let r = run(&[
        "render",
        path.to_str().unwrap(),
        "--size",
        "32x18",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(
        r.err.contains("my rain") && r.err.contains("nowhere.ron"),
        "{}",
        r.err
    );
    assert!(!out.exists());
    let b = run(&[
        "export",
        path.to_str().unwrap(),
        "--out",
        dir.path().join("bundle").to_str().unwrap(),
    ]);
    assert_eq!(b.code, 1, "{}", b.err);
    assert!(b.err.contains("nowhere.ron"), "{}", b.err);
    assert!(!dir.path().join("bundle").exists());
}

#[test]
fn rain_renders_from_the_command_line_and_from_an_exported_bundle() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    let r = run(&[
        "render",
        "heavy-rain",
        "--size",
        "64x36",
        "--frames",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let meta = crate::json_file(&out.join("frame_0001.json"));
    let effects = meta["effects"].as_object().unwrap();
    // heavy rain runs its splashes, spray and glows beside the rain
    for name in ["rain", "splash", "spray", "spray_mist", "glow"] {
        assert!(effects.contains_key(name), "no {name}: {effects:?}");
    }
    let rain = &effects["rain"];
    // the near drops the view sees as particles (a metre at 64x36), the
    // rest in the rain layer or out of the view
    assert!(rain["live"].as_u64().unwrap() > 3_000, "{rain}");
    assert!(rain["unseen_drops"].as_f64().unwrap() > 1_000.0, "{rain}");
    assert!(
        rain["live"].as_f64().unwrap()
            + rain["layer_drops"].as_f64().unwrap()
            + rain["unseen_drops"].as_f64().unwrap()
            > 100_000.0,
        "{rain}"
    );
    assert!(rain["spawned_per_s"].as_f64().unwrap() > 1000.0, "{rain}");
    // --no-effects: none
    let out2 = dir.path().join("off");
    let r = run(&[
        "render",
        "heavy-rain",
        "--size",
        "64x36",
        "--no-effects",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let meta = crate::json_file(&out2.join("frame_0000.json"));
    assert!(meta["effects"].as_object().unwrap().is_empty());
    // a bundle carries the compiled effect, and renders the same rain
    let bundle = dir.path().join("bundle");
    let preset_file = dir.path().join("heavy-rain.ron");
    std::fs::write(&preset_file, library::get("heavy-rain").unwrap().to_ron()).unwrap();
    let e = run(&[
        "export",
        preset_file.to_str().unwrap(),
        "--out",
        bundle.to_str().unwrap(),
    ]);
    assert_eq!(e.code, 0, "{}", e.err);
    for f in ["rain", "splash", "spray", "spray_mist", "glow"]
        .iter()
        .flat_map(|e| ["ron", "wgsl", "interface.ron"].map(|x| format!("effects/{e}.{x}")))
    {
        let f = f.as_str();
        assert!(bundle.join(f).exists(), "{f}");
        let manifest = std::fs::read_to_string(bundle.join("manifest.ron")).unwrap();
        assert!(manifest.contains(f), "the manifest lists no {f}");
    }
    let out3 = dir.path().join("from-bundle");
    let r = run(&[
        "render",
        bundle.to_str().unwrap(),
        "--size",
        "64x36",
        "--frames",
        "2",
        "--out",
        out3.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert_eq!(
        std::fs::read(out.join("frame_0001.png")).unwrap(),
        std::fs::read(out3.join("frame_0001.png")).unwrap(),
        "the bundle renders differently from the preset"
    );
    // a damaged effect shader is caught by the manifest
    std::fs::write(bundle.join("effects/rain.wgsl"), "fn broken(").unwrap();
    let r = run(&[
        "render",
        bundle.to_str().unwrap(),
        "--size",
        "64x36",
        "--out",
        dir.path().join("x").to_str().unwrap(),
    ]);
    assert_ne!(r.code, 0);
    assert!(r.err.contains("rain.wgsl"), "{}", r.err);
}

/// `rainforge render DIR/p.ron` at a tiny size into DIR/frames.
fn render_preset_file(dir: &Path) -> (crate::cli::Run, std::path::PathBuf) {
    let out = dir.join("frames");
    let r = run(&[
        "render",
        dir.join("p.ron").to_str().unwrap(),
        "--size",
        "32x18",
        "--out",
        out.to_str().unwrap(),
    ]);
    (r, out)
}

/// A preset file in `dir` running the built-in rain and, after it (or
/// before it), the test splash effect on the rain's events.
fn splash_preset(dir: &Path, splash_first: bool) -> rainforge_presets::Preset {
    std::fs::copy(
        crate::root().join("tests/data/effects/splash.ron"),
        dir.join("splash.ron"),
    )
    .unwrap();
    let mut p = library::get("heavy-rain").unwrap();
    // the rain alone, then the test's splash (the built-in one has its own tests)
    p.effects.retain(|e| e.effect == "rain");
    let splash = rainforge_presets::preset::EffectRef {
        effect: "splash.ron".into(),
        parameters: Default::default(),
    };
    if splash_first {
        p.effects.insert(0, splash);
    } else {
        p.effects.push(splash);
    }
    std::fs::write(dir.join("p.ron"), p.to_ron()).unwrap();
    p
}

#[test]
fn drops_raise_events_where_they_land_and_another_effect_spawns_on_them() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let p = splash_preset(dir.path(), false);
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let scene = scene::build(&SceneOptions {
        seed: 1,
        cars: false,
        ..SceneOptions::default()
    });
    let build = || {
        let mut r = Renderer::new(gpu(), &m, &scene, 64, 36).unwrap();
        r.set_effects(gpu(), &effects_of_preset(&p, dir.path()).unwrap())
            .unwrap();
        r
    };
    let r = build();
    let t0 = 40.0f32;
    for k in 0..=12 {
        r.render(
            gpu(),
            &state("heavy-rain", 10.0, (0.0, 0.0), t0 + k as f32 / 30.0),
        )
        .unwrap();
    }
    let stats = r.effect_stats(gpu()).unwrap();
    let (rain, splash) = (&stats[0].1, &stats[1].1);
    assert_eq!(stats[1].0, "splash");
    // in the steady state as many drops land per step as are born
    let born_per_step = rain.spawned_per_s as f64 / 30.0;
    assert!(
        (rain.events as f64 - born_per_step).abs() < 0.15 * born_per_step,
        "{} events, {born_per_step} births per step",
        rain.events
    );
    // a splash lives 0.2 s: six steps of events
    let per_step = rain.events as f64;
    assert!(
        splash.live as f64 > 3.0 * per_step && (splash.live as f64) < 7.5 * per_step,
        "{} splashes for {per_step} events a step",
        splash.live
    );
    // where the drops landed, carrying the drop's custom attribute
    let splashes: Vec<ParticleData> = r
        .effect_particles(gpu(), 1)
        .unwrap()
        .into_iter()
        .filter(|q| q.alive != 0)
        .collect();
    assert_eq!(splashes.len(), splash.live as usize);
    for q in &splashes {
        // on the road, the kerbs and pavements, or a lamp's head or arm
        let top = crate::splashes::surface_top(q.position[0], q.position[2], &[]);
        let near = (-4..=4)
            .flat_map(|i| (-4..=4).map(move |j| (i as f32 * 0.1, j as f32 * 0.1)))
            .map(|(dx, dz)| {
                crate::splashes::surface_top(q.position[0] + dx, q.position[2] + dz, &[])
            })
            .fold(top, f32::max);
        assert!(
            q.position[1] > -0.2 && q.position[1] < near + 0.6,
            "{:?} over a surface at {top} .. {near}",
            q.position
        );
        assert!(
            (0.5..=6.0).contains(&q.custom[0]),
            "diameter {:?}",
            q.custom
        );
    }
    // the same on another renderer: events are gathered in slot order
    let again = build();
    for k in 0..=12 {
        again
            .render(
                gpu(),
                &state("heavy-rain", 10.0, (0.0, 0.0), t0 + k as f32 / 30.0),
            )
            .unwrap();
    }
    assert_eq!(
        r.effect_particles(gpu(), 1).unwrap(),
        again.effect_particles(gpu(), 1).unwrap()
    );
    // an effect spawning on one that comes after it is refused, naming both
    let dir2 = tempfile::tempdir().unwrap();
    splash_preset(dir2.path(), true);
    let (r, _) = render_preset_file(dir2.path());
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(
        r.err.contains("splash") && r.err.contains("\"rain\"") && r.err.contains("effect.spawn"),
        "{}",
        r.err
    );
}

/// What a pinned figure of the rain drives, in the frames whose JSON
/// reports it: a streak density pinned at twice the model's doubles the
/// drops in the air (and leaves the splashes per second, which follow the
/// drop flux, as they were); a splash probability pinned at twice the
/// model's doubles the splashes; a ripple rate pinned at twice the model's
/// doubles the ripples' impacts. The film depth and visibility pins reach
/// the frame state the spray and the lighting read.
#[test]
fn pinned_rain_figures_reach_the_drops_splashes_and_ripples() {
    use rainforge_presets::weather::Overrides;
    let _g = lock();
    let p = library::get("heavy-rain").unwrap();
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let scene = scene::build(&SceneOptions {
        seed: 1,
        cars: false,
        ..SceneOptions::default()
    });
    let mut r = Renderer::new(gpu(), &m, &scene, 64, 36).unwrap();
    let fx: Vec<_> = effects_of_preset(&p, Path::new("."))
        .unwrap()
        .into_iter()
        .filter(|e| e.name == "rain" || e.name == "splash")
        .collect();
    r.set_effects(gpu(), &fx).unwrap();
    let model = p.weather.derive();
    let mut t0 = 500.0;
    let mut measure = |pins: Overrides| {
        let mut w = p.weather.clone();
        w.overrides = pins;
        // a jump back restarts the effects at their steady state; then a
        // few frames forward step the ripples
        for t in [t0 + 1.0, t0, t0 + 0.2, t0 + 0.4] {
            let (wk, d) = weather_at(&w, t);
            r.render(gpu(), &frame_state(&wk, &d, CameraPreset::Driver, true))
                .unwrap();
        }
        t0 += 10.0;
        let stats = r.effect_stats(gpu()).unwrap();
        let of = |name: &str| stats.iter().find(|(n, _)| n == name).unwrap().1;
        let ripples = r.simulation_stats(gpu()).unwrap();
        let impacts = ripples
            .iter()
            .find(|(n, _)| *n == "ripples")
            .unwrap()
            .1
            .impacts_per_s;
        (
            of("rain").live as f64,
            of("splash").spawned_per_s as f64,
            impacts as f64,
        )
    };
    let base = measure(Overrides::default());
    assert!(
        base.0 > 1000.0 && base.1 > 100.0 && base.2 > 10.0,
        "{base:?}"
    );
    let ratio = |a: f64, b: f64| a / b;
    let streaks = measure(Overrides {
        streak_density_m3: Some(2.0 * model.streak_density_m3.value as f32),
        ..Overrides::default()
    });
    assert!(
        (ratio(streaks.0, base.0) - 2.0).abs() < 0.2,
        "drops {base:?} -> {streaks:?}"
    );
    assert!(
        (ratio(streaks.1, base.1) - 1.0).abs() < 0.2,
        "splashes {base:?} -> {streaks:?}"
    );
    assert!(
        (ratio(streaks.2, base.2) - 1.0).abs() < 0.2,
        "ripples {base:?} -> {streaks:?}"
    );
    let splashes = measure(Overrides {
        splash_probability: Some(2.0 * model.splash_probability.value as f32),
        ..Overrides::default()
    });
    assert!(
        (ratio(splashes.1, base.1) - 2.0).abs() < 0.3,
        "splashes {base:?} -> {splashes:?}"
    );
    assert!(
        (ratio(splashes.0, base.0) - 1.0).abs() < 0.1,
        "drops {base:?} -> {splashes:?}"
    );
    let ripples = measure(Overrides {
        ripple_rate_m2_s: Some(2.0 * model.ripple_rate_m2_s.value as f32),
        ..Overrides::default()
    });
    assert!(
        (ratio(ripples.2, base.2) - 2.0).abs() < 0.3,
        "ripples {base:?} -> {ripples:?}"
    );
    assert!(
        (ratio(ripples.0, base.0) - 1.0).abs() < 0.1,
        "drops {base:?} -> {ripples:?}"
    );

    // film depth and visibility: the frame state the spray and the
    // lighting read
    let mut w = p.weather.clone();
    w.overrides.film_depth_mm = Some(1.5);
    w.overrides.visibility_m = Some(250.0);
    let (wk, d) = weather_at(&w, w.time);
    let f = frame_state(&wk, &d, CameraPreset::Driver, true);
    assert_eq!(f.water_film_mm, 1.5);
    assert!(
        (f.extinction - 3.912 / 250.0).abs() < 1e-6,
        "{}",
        f.extinction
    );
    // without rain a rain figure's pin makes no drops: it reports 0
    let mut dry = w.clone();
    dry.set_constant_rate(0.0);
    dry.overrides.streak_density_m3 = Some(500.0);
    let d = dry.derive();
    assert_eq!((d.streak_density_m3.value, d.drop_scale), (0.0, 1.0));
}
