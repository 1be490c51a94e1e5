//! The renderer on lavapipe (software Vulkan): reference images compared
//! with SSIM, pixel properties that must hold, determinism, and the render
//! command.
//!
//! References live in `references/`; a missing one fails. A failed
//! comparison writes the actual image and a difference image next to the
//! reference. `RAINFORGE_BLESS=1` rewrites the references (look at them).

use crate::cli::{files_in, run};
use rainforge_graph::Graph;
use rainforge_presets::library;
use rainforge_runtime::preset::{frame_state, material_of_preset, weather_at};
use rainforge_runtime::{CameraPreset, FrameState, Gpu, Material, Renderer, SceneOptions, scene};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const W: u32 = 320;
const H: u32 = 180;

pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| {
        // keep driver state out of the home folder
        for var in ["XDG_RUNTIME_DIR", "MESA_SHADER_CACHE_DIR"] {
            if std::env::var_os(var).is_none() {
                let dir = std::env::temp_dir().join(format!("rainforge-{}", var.to_lowercase()));
                std::fs::create_dir_all(&dir).unwrap();
                // SAFETY: set once, before any GPU thread exists
                unsafe { std::env::set_var(var, &dir) };
            }
        }
        Gpu::new().expect("a Vulkan adapter (lavapipe: apt-get install mesa-vulkan-drivers)")
    })
}

/// wgpu objects are used from one thread at a time here.
pub fn lock() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

fn preset_material(name: &str) -> (rainforge_presets::Preset, Material) {
    let p = library::get(name).unwrap();
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    (p, m)
}

fn renderer(m: &Material, cars: bool) -> Renderer {
    let scene = scene::build(&SceneOptions {
        seed: 1,
        cars,
        ..SceneOptions::default()
    });
    Renderer::new(gpu(), m, &scene, W, H).unwrap()
}

pub fn preset_state(name: &str, camera: CameraPreset) -> FrameState {
    let p = library::get(name).unwrap();
    let (w, d) = weather_at(&p.weather, p.weather.time);
    frame_state(&w, &d, camera, true)
}

fn render_preset(name: &str, camera: CameraPreset) -> image::RgbaImage {
    let (_, m) = preset_material(name);
    let r = renderer(&m, true);
    r.render(gpu(), &preset_state(name, camera)).unwrap();
    r.read_rgba(gpu()).unwrap()
}

/// Mean SSIM of one colour channel (0 red, 1 green, 2 blue) over 8x8
/// windows.
fn ssim_channel(a: &image::RgbaImage, b: &image::RgbaImage, channel: usize) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let luma = |img: &image::RgbaImage, x: u32, y: u32| img.get_pixel(x, y)[channel] as f64;
    let (c1, c2) = ((0.01f64 * 255.0).powi(2), (0.03f64 * 255.0).powi(2));
    let (w, h) = a.dimensions();
    let (mut total, mut n) = (0.0, 0);
    for by in (0..h - 7).step_by(4) {
        for bx in (0..w - 7).step_by(4) {
            let (mut sa, mut sb, mut saa, mut sbb, mut sab) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for y in by..by + 8 {
                for x in bx..bx + 8 {
                    let (va, vb) = (luma(a, x, y), luma(b, x, y));
                    sa += va;
                    sb += vb;
                    saa += va * va;
                    sbb += vb * vb;
                    sab += va * vb;
                }
            }
            let k = 64.0;
            let (ma, mb) = (sa / k, sb / k);
            let (va, vb, cov) = (saa / k - ma * ma, sbb / k - mb * mb, sab / k - ma * mb);
            total += ((2.0 * ma * mb + c1) * (2.0 * cov + c2))
                / ((ma * ma + mb * mb + c1) * (va + vb + c2));
            n += 1;
        }
    }
    total / n as f64
}

/// How far two images are apart in colour: the lowest per-channel SSIM
/// (structure in each of red, green and blue) and the largest difference of
/// a channel's mean (0-255), which SSIM alone does not see (it forgives a
/// uniform brightening).
#[derive(Debug, Clone, Copy)]
pub struct ColourScore {
    pub ssim: f64,
    pub mean_shift: f64,
}

pub fn colour_score(a: &image::RgbaImage, b: &image::RgbaImage) -> ColourScore {
    let mean = |img: &image::RgbaImage, c: usize| {
        img.pixels().map(|p| p[c] as f64).sum::<f64>() / (img.width() * img.height()) as f64
    };
    ColourScore {
        ssim: (0..3)
            .map(|c| ssim_channel(a, b, c))
            .fold(f64::INFINITY, f64::min),
        mean_shift: (0..3)
            .map(|c| (mean(a, c) - mean(b, c)).abs())
            .fold(0.0, f64::max),
    }
}

/// Threshold set on llvmpipe (LLVM 15, 256 bits), Mesa 22.3 lavapipe,
/// Vulkan: identical inputs give SSIM 1 and no shift; other drivers and GPUs
/// round differently, and 0.95 per channel with a mean shift of at most 1.5
/// levels leaves room for that while a changed look fails (a 20 % brighter
/// image shifts the means by 10 levels or more, swapped red and blue by the
/// difference of the two channels' means and structure).
pub fn looks_the_same(s: ColourScore) -> bool {
    s.ssim >= 0.95 && s.mean_shift <= 1.5
}

fn references() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("e2e/references")
}

fn compare_with_reference(name: &str, actual: &image::RgbaImage) {
    let path = references().join(format!("{name}.png"));
    if std::env::var("RAINFORGE_BLESS").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(references()).unwrap();
        actual.save(&path).unwrap();
    }
    let reference = image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "reference {} is missing ({e}); render it with RAINFORGE_BLESS=1 and look at it",
                path.display()
            )
        })
        .to_rgba8();
    let score = colour_score(actual, &reference);
    eprintln!(
        "{name}: lowest channel SSIM {:.4}, mean shift {:.2} levels",
        score.ssim, score.mean_shift
    );
    if !looks_the_same(score) {
        let out = std::env::temp_dir().join("rainforge-render-failures");
        std::fs::create_dir_all(&out).unwrap();
        actual.save(out.join(format!("{name}.actual.png"))).unwrap();
        let diff = image::RgbaImage::from_fn(W, H, |x, y| {
            let (p, q) = (actual.get_pixel(x, y), reference.get_pixel(x, y));
            // differences of 64 levels or more show white
            let d = |i: usize| ((p[i] as i32 - q[i] as i32).unsigned_abs().min(63) * 4) as u8;
            image::Rgba([d(0), d(1), d(2), 255])
        });
        diff.save(out.join(format!("{name}.diff.png"))).unwrap();
        panic!(
            "{name}: lowest channel SSIM {:.4}, mean shift {:.2} levels against {} (actual and difference in {})",
            score.ssim,
            score.mean_shift,
            path.display(),
            out.display()
        );
    }
}

#[test]
fn reference_images_dry_wet_puddles_night() {
    let _g = lock();
    for (name, preset) in [
        ("dry", "dry-asphalt"),
        ("wet", "wet-asphalt"),
        ("puddles", "deep-puddles"),
        ("night", "wet-night-road"),
    ] {
        let img = render_preset(preset, CameraPreset::Driver);
        // not blank, not washed out
        let lumas: Vec<f64> = img
            .pixels()
            .map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0)
            .collect();
        let mean = lumas.iter().sum::<f64>() / lumas.len() as f64;
        let spread =
            (lumas.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lumas.len() as f64).sqrt();
        assert!(
            spread > 10.0,
            "{name}: the image is flat (spread {spread:.1})"
        );
        assert!(
            (8.0..230.0).contains(&mean),
            "{name}: mean {mean:.1} is black or washed out"
        );
        compare_with_reference(name, &img);
    }
}

/// Mean linear radiance (luminance) of a pixel block.
fn mean_luminance(hdr: &[[f32; 4]], x0: u32, x1: u32, y0: u32, y1: u32) -> f64 {
    let mut s = 0.0;
    let mut n = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let p = hdr[(y * W + x) as usize];
            s += 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
            n += 1;
        }
    }
    s / n as f64
}

#[test]
fn wet_road_is_darker_by_the_wet_formula() {
    let _g = lock();
    // the same material, sky and camera; only the weather's wetness differs
    let (_, m) = preset_material("wet-asphalt");
    let r = renderer(&m, false);
    let mut state = preset_state("wet-asphalt", CameraPreset::Top);
    let mut road = |wetness: f32| {
        state.weather.wetness = wetness;
        r.render(gpu(), &state).unwrap();
        // the top camera sees the lanes between the markings in the centre
        let hdr = r.read_hdr(gpu()).unwrap();
        mean_luminance(&hdr, W / 2 + 12, W / 2 + 40, H / 4, 3 * H / 4)
    };
    let dry = road(0.0);
    let wet = road(1.0);
    let ratio = wet / dry;
    // The wet formula keeps 0.3 of the diffuse light (albedo * lerp(1, 0.3,
    // 1)): that is the floor. On top of it the glossier wet surface (its
    // roughness falls from 0.85 to 0.625) mirrors more of the overcast sky
    // (F0 = 0.04), which the buildings' shadow on part of the lanes (the
    // overcast sun's share) leaves a larger part of: 0.548 on llvmpipe
    // (LLVM 15, Mesa 22.3). The band is +-0.03 around that: a darkening
    // factor of 0.4 instead of 0.3 gives 0.602, none gives 1 or more; other
    // adapters round the lighting within a few thousandths.
    assert!(
        (0.518..0.578).contains(&ratio),
        "wet/dry radiance {ratio:.3} (dry {dry:.4}, wet {wet:.4})"
    );
    let half = road(0.5);
    assert!(
        wet < half && half < dry,
        "wetness 0.5 lies between: {dry} {half} {wet}"
    );
}

#[test]
fn puddles_mirror_more_at_grazing_angles() {
    let _g = lock();
    // a black mirror of water: everything seen on the road is reflection
    let graph = Graph::from_ron(
        r#"(format_version: 1, nodes: [(id: 1, kind: "output.material",
            inputs: {"base_color": Vec3((0.0, 0.0, 0.0)), "roughness": F32(0.02), "water_depth": F32(1.0)})])"#,
    )
    .unwrap();
    let c = rainforge_codegen::compile(&graph).unwrap();
    let m = Material {
        wgsl: c.wgsl,
        interface: c.interface,
        textures: Default::default(),
        fields: Vec::new(),
        water: None,
    };
    let r = renderer(&m, false);
    let mut state = preset_state("deep-puddles", CameraPreset::Driver);
    state.weather.wind = [0.0, 0.0];
    r.render(gpu(), &state).unwrap();
    let grazing_hdr = r.read_hdr(gpu()).unwrap();
    // far down the road, just below the horizon: grazing incidence
    let grazing = mean_luminance(&grazing_hdr, W / 2 - 6, W / 2 + 6, H / 2 + 8, H / 2 + 14);
    let mut top = state;
    top.camera = rainforge_runtime::Camera::preset(CameraPreset::Top);
    r.render(gpu(), &top).unwrap();
    let top_hdr = r.read_hdr(gpu()).unwrap();
    let above = mean_luminance(&top_hdr, W / 2 + 12, W / 2 + 40, H / 4, 3 * H / 4);
    // the overcast sky is at most twice as bright overhead as at the
    // horizon; Fresnel for water (F0 = 0.02) rises about twentyfold
    assert!(
        grazing > 4.0 * above,
        "grazing {grazing:.4} vs from above {above:.4}"
    );
}

#[test]
fn night_lamp_reflections_are_streaks_along_the_view() {
    let _g = lock();
    // a wet, glossy road without standing water, at night
    let mut p = library::get("wet-night-road").unwrap();
    p.graph = library::get("wet-asphalt").unwrap().graph;
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let r = renderer(&m, false);
    // what the road mirrors: the frame with the planar reflection minus the
    // frame without it (the night sky it falls back to is nearly black)
    let state = preset_state("wet-night-road", CameraPreset::Driver);
    r.render(gpu(), &state).unwrap();
    let with = r.read_hdr(gpu()).unwrap();
    r.render(
        gpu(),
        &FrameState {
            reflections: false,
            ..state
        },
    )
    .unwrap();
    let without = r.read_hdr(gpu()).unwrap();
    let raw = |x: u32, y: u32| {
        let i = (y * W + x) as usize;
        let l = |p: [f32; 4]| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
        (l(with[i]) - l(without[i])).max(0.0)
    };
    // a 3x3 box filter evens out the blur's per-pixel jitter
    let smooth: Vec<f32> = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .map(|(x, y)| {
            let mut s = 0.0;
            for dy in -1i32..=1 {
                for dx in -1i32..=1 {
                    let (sx, sy) = (
                        (x as i32 + dx).clamp(0, W as i32 - 1) as u32,
                        (y as i32 + dy).clamp(0, H as i32 - 1) as u32,
                    );
                    s += raw(sx, sy);
                }
            }
            s / 9.0
        })
        .collect();
    let lum = |x: u32, y: u32| smooth[(y * W + x) as usize];
    // the road between the kerbs, below the horizon
    let on_road = |x: u32, y: u32| y > H / 2 + 4 && x > W / 4 && x < 3 * W / 4;
    let peak = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .filter(|&(x, y)| on_road(x, y))
        .map(|(x, y)| lum(x, y))
        .fold(0.0f32, f32::max);
    // the reflections: pixels at a quarter of the brightest
    let bright = |x: u32, y: u32| on_road(x, y) && lum(x, y) > peak / 4.0;
    // connected components and their extents
    let mut seen = vec![false; (W * H) as usize];
    let mut elongations = Vec::new();
    for y in 0..H {
        for x in 0..W {
            if seen[(y * W + x) as usize] || !bright(x, y) {
                continue;
            }
            let mut stack = vec![(x, y)];
            let (mut x0, mut x1, mut y0, mut y1, mut n) = (x, x, y, y, 0);
            seen[(y * W + x) as usize] = true;
            while let Some((cx, cy)) = stack.pop() {
                n += 1;
                (x0, x1, y0, y1) = (x0.min(cx), x1.max(cx), y0.min(cy), y1.max(cy));
                for (dx, dy) in [(-1i32, 0i32), (1, 0), (0, -1), (0, 1)] {
                    let (nx, ny) = (cx as i32 + dx, cy as i32 + dy);
                    if nx < 0 || ny < 0 || nx >= W as i32 || ny >= H as i32 {
                        continue;
                    }
                    let i = (ny as u32 * W + nx as u32) as usize;
                    if !seen[i] && bright(nx as u32, ny as u32) {
                        seen[i] = true;
                        stack.push((nx as u32, ny as u32));
                    }
                }
            }
            if n >= 6 {
                elongations.push(((y1 - y0 + 1) as f64 / (x1 - x0 + 1) as f64, n));
            }
        }
    }
    let best = elongations
        .iter()
        .copied()
        .max_by(|a, b| a.1.cmp(&b.1))
        .map(|(e, _)| e);
    if best.is_none_or(|e| e < 2.0) {
        // keep what the test saw, for a look
        let debug = std::env::temp_dir().join("rainforge-render-failures");
        std::fs::create_dir_all(&debug).unwrap();
        let path = debug.join("night-reflection.png");
        image::GrayImage::from_fn(W, H, |x, y| {
            image::Luma([(lum(x, y) / peak.max(1e-6) * 255.0).min(255.0) as u8])
        })
        .save(&path)
        .unwrap();
    }
    assert!(!elongations.is_empty(), "no lamp reflection on the road");
    let best = best.unwrap();
    assert!(
        best >= 2.0,
        "the largest reflection is {best:.2} times as tall as wide: {elongations:?}"
    );
}

#[test]
fn waves_on_puddles_move_the_reflections_over_time() {
    let _g = lock();
    let frame = |preset: &str, dt: f32| {
        let (_, m) = preset_material(preset);
        let r = renderer(&m, false);
        let mut s = preset_state(preset, CameraPreset::Driver);
        s.time += dt;
        r.render(gpu(), &s).unwrap();
        r.read_rgba(gpu()).unwrap()
    };
    // the road below the horizon
    let diff = |a: &image::RgbaImage, b: &image::RgbaImage| {
        let mut d = 0u64;
        for y in H / 2 + 10..H {
            for x in W / 4..3 * W / 4 {
                for c in 0..3 {
                    d += (a.get_pixel(x, y)[c] as i64 - b.get_pixel(x, y)[c] as i64).unsigned_abs();
                }
            }
        }
        d
    };
    let (a, b) = (frame("deep-puddles", 0.0), frame("deep-puddles", 0.5));
    assert!(
        diff(&a, &b) > 2000,
        "standing water does not move: {}",
        diff(&a, &b)
    );
    // a dry road has nothing that moves
    let (c, d) = (frame("dry-asphalt", 0.0), frame("dry-asphalt", 0.5));
    assert_eq!(diff(&c, &d), 0);
}

#[test]
fn same_inputs_give_the_same_image() {
    let _g = lock();
    let a = render_preset("moderate-rain", CameraPreset::Roadside);
    let b = render_preset("moderate-rain", CameraPreset::Roadside);
    assert_eq!(a.as_raw(), b.as_raw());
    // and the seed matters: another scene layout
    let (_, m) = preset_material("moderate-rain");
    let other = Renderer::new(
        gpu(),
        &m,
        &scene::build(&SceneOptions {
            seed: 99,
            ..SceneOptions::default()
        }),
        W,
        H,
    )
    .unwrap();
    other
        .render(
            gpu(),
            &preset_state("moderate-rain", CameraPreset::Roadside),
        )
        .unwrap();
    assert_ne!(a.as_raw(), other.read_rgba(gpu()).unwrap().as_raw());
}

/// A sequence over a storm: dry at first, then 40 mm/h, then stopped. Each
/// frame's JSON follows the timeline at its time, and so do its pixels and
/// its effects: no drops, splashes or ripples before the rain or after it,
/// a road that stays wet after it stops and is darker than the dry one.
#[test]
fn a_storm_timeline_drives_each_frame_of_a_sequence() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("storm");
    let r = run(&[
        "render",
        "heavy-rain",
        "--size",
        "64x36",
        "--frames",
        "3",
        "--fps",
        "0.01",
        "--no-cars",
        "--rain-timeline",
        "step:0:0,100:40,200:0",
        "--time",
        "50",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let meta: Vec<serde_json::Value> = (0..3)
        .map(|k| crate::json_file(&out.join(format!("frame_{k:04}.json"))))
        .collect();
    let value = |m: &serde_json::Value, path: &[&str]| {
        let mut v = m;
        for p in path {
            v = &v[*p];
        }
        v.as_f64().unwrap_or_else(|| panic!("{path:?} in {m}"))
    };
    let rates: Vec<f64> = meta
        .iter()
        .map(|m| value(m, &["derived", "rain_rate_mm_h"]))
        .collect();
    assert_eq!(rates, [0.0, 40.0, 0.0]);
    for (k, m) in meta.iter().enumerate() {
        let raining = k == 1;
        for effect in ["rain", "splash"] {
            let live = value(m, &["effects", effect, "live"]);
            assert_eq!(live > 0.0, raining, "frame {k}: {effect} live {live}");
        }
        let impacts = value(m, &["simulations", "ripples", "impacts_per_s"]);
        assert_eq!(
            impacts > 0.0,
            raining,
            "frame {k}: ripple impacts {impacts}/s"
        );
    }
    let wetness: Vec<f64> = meta
        .iter()
        .map(|m| value(m, &["derived", "wetness", "value"]))
        .collect();
    assert!(
        wetness[0] == 0.0 && wetness[1] > 0.5 && wetness[2] >= wetness[1],
        "{wetness:?}"
    );
    // the road (the image's lower middle) is darker wet than dry
    let road = |k: usize| {
        let img = image::open(out.join(format!("frame_{k:04}.png")))
            .unwrap()
            .to_rgb8();
        let (w, h) = img.dimensions();
        let mut sum = 0.0;
        let mut n = 0.0;
        for y in h * 3 / 4..h {
            for x in w * 3 / 8..w * 5 / 8 {
                let p = img.get_pixel(x, y);
                sum += (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0;
                n += 1.0;
            }
        }
        sum / n
    };
    let (dry, wet) = (road(0), road(2));
    assert!(
        wet < dry * 0.9,
        "dry road {dry:.1}, wet road after the storm {wet:.1}"
    );
}

/// The film depth and visibility pins, rendered from preset files: a deep
/// pinned film makes the tyres throw more spray, a short pinned visibility
/// washes the street out into the fog, and each frame's JSON reports the
/// pin it was rendered with.
#[test]
fn pinned_film_depth_and_visibility_show_in_the_frames() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let render = |name: &str, pin: &dyn Fn(&mut rainforge_presets::weather::Overrides)| {
        let mut p = library::get("heavy-rain").unwrap();
        pin(&mut p.weather.overrides);
        let file = dir.path().join(format!("{name}.ron"));
        std::fs::write(&file, p.to_ron()).unwrap();
        let out = dir.path().join(name);
        let r = run(&[
            "render",
            file.to_str().unwrap(),
            "--size",
            "64x36",
            "--camera",
            "roadside",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.err);
        let meta = crate::json_file(&out.join("frame_0000.json"));
        let img = image::open(out.join("frame_0000.png")).unwrap().to_rgb8();
        (meta, img)
    };
    let spray = |m: &serde_json::Value| m["effects"]["spray"]["live"].as_f64().unwrap();
    let contrast = |img: &image::RgbImage| {
        let l: Vec<f64> = img
            .pixels()
            .map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0)
            .collect();
        let mean = l.iter().sum::<f64>() / l.len() as f64;
        (l.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / l.len() as f64).sqrt()
    };
    let (base, base_img) = render("base", &|_| {});
    let (film, _) = render("film", &|o| o.film_depth_mm = Some(3.0));
    assert_eq!(
        film["derived"]["film_depth_mm"]["value"].as_f64(),
        Some(3.0)
    );
    assert_eq!(film["derived"]["film_depth_mm"]["overridden"], true);
    assert!(
        spray(&film) > 1.5 * spray(&base),
        "spray {} -> {}",
        spray(&base),
        spray(&film)
    );
    let (fog, fog_img) = render("fog", &|o| o.visibility_m = Some(30.0));
    assert!((fog["derived"]["visibility_m"]["value"].as_f64().unwrap() - 30.0).abs() < 1e-3);
    let (a, b) = (contrast(&base_img), contrast(&fog_img));
    assert!(
        b < 0.7 * a,
        "contrast {a:.1} in the rain, {b:.1} in 30 m of fog"
    );
}

#[test]
fn render_command_writes_frames_and_metadata() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    let r = run(&[
        "render",
        "light-rain",
        "--size",
        "96x54",
        "--frames",
        "3",
        "--fps",
        "10",
        "--camera",
        "roadside",
        "--seed",
        "4",
        "--rain-rate",
        "7.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let files: Vec<String> = files_in(&out)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        files,
        [
            "frame_0000.json",
            "frame_0000.png",
            "frame_0001.json",
            "frame_0001.png",
            "frame_0002.json",
            "frame_0002.png"
        ]
    );
    let img = image::open(out.join("frame_0002.png")).unwrap();
    assert_eq!((img.width(), img.height()), (96, 54));
    let meta = crate::json_file(&out.join("frame_0002.json"));
    assert_eq!(meta["weather"]["rain_rate"], 7.5);
    assert_eq!(meta["seed"], 4);
    assert_eq!(meta["camera"], "roadside");
    let t0 = library::get("light-rain").unwrap().weather.time as f64;
    assert!((meta["frame_time_s"].as_f64().unwrap() - (t0 + 0.2)).abs() < 1e-3);
    assert!(meta["adapter"].as_str().unwrap().len() > 3);
    assert!(meta["preset_hash"].as_str().unwrap().len() == 64);
    assert!(meta["derived"]["wetness"]["value"].as_f64().unwrap() > 0.0);

    // a bundle renders the same way, from its exported shader
    let bundle = dir.path().join("bundle");
    assert_eq!(
        run(&[
            "presets",
            "export",
            "heavy-rain",
            "--out",
            bundle.to_str().unwrap()
        ])
        .code,
        0
    );
    let out2 = dir.path().join("from-bundle");
    let r = run(&[
        "render",
        bundle.to_str().unwrap(),
        "--size",
        "64x36",
        "--no-cars",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let meta = crate::json_file(&out2.join("frame_0000.json"));
    assert_eq!(meta["preset"], "heavy-rain");
    assert_eq!(meta["cars"], serde_json::json!([]), "--no-cars: no cars");

    // linear HDR beside the PNG
    let out4 = dir.path().join("hdr");
    let r = run(&[
        "render",
        "dry-asphalt",
        "--size",
        "32x18",
        "--hdr",
        "--out",
        out4.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let exr = image::open(out4.join("frame_0000.exr"))
        .unwrap()
        .to_rgba32f();
    assert_eq!(exr.dimensions(), (32, 18));
    let max = exr
        .pixels()
        .map(|p| p[0].max(p[1]).max(p[2]))
        .fold(0.0f32, f32::max);
    assert!(
        max > 0.05 && max.is_finite(),
        "linear radiance, not tone-mapped bytes: max {max}"
    );

    // a preset file with textures: they are uploaded and sampled
    let preset = crate::presets::textured_preset(dir.path());
    let out3 = dir.path().join("textured");
    let r = run(&[
        "render",
        preset.to_str().unwrap(),
        "--size",
        "64x36",
        "--camera",
        "top",
        "--out",
        out3.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let img = image::open(out3.join("frame_0000.png")).unwrap().to_rgba8();
    let reds: std::collections::BTreeSet<u8> = img.pixels().map(|p| p[0]).collect();
    assert!(reds.len() > 8, "the textured road varies: {reds:?}");

    // bad inputs: clear errors, nothing written
    for (args, code, needle) in [
        (
            vec!["render", "light-rain", "--camera", "helicopter"],
            2,
            "unknown camera \"helicopter\": the scene has none of that name (it has driver, roadside, top, ego, lane:right, lane:left)",
        ),
        (vec!["render", "light-rain", "--size", "0x10"], 2, "--size"),
        (
            vec!["render", "light-rain", "--size", "100000x10"],
            2,
            "--size",
        ),
        (vec!["render", "no-such-preset"], 2, "neither a file"),
        (
            vec!["render", "light-rain", "--rain-rate", "900"],
            1,
            "outside 0..=200",
        ),
        (vec!["render", "light-rain", "--frames", "0"], 2, "--frames"),
    ] {
        let bad = dir.path().join("bad");
        let mut a = args.clone();
        a.extend(["--out", bad.to_str().unwrap()]);
        let r = run(&a);
        assert_eq!(r.code, code, "{args:?}: {}", r.err);
        assert!(
            r.err.contains(needle),
            "{args:?}: {needle:?} not in {}",
            r.err
        );
        assert!(!bad.exists(), "{args:?} created the output folder");
    }
}

#[test]
fn the_reference_comparison_sees_colour_and_brightness() {
    let mut swaps_seen = 0;
    for name in ["dry", "wet", "puddles", "night"] {
        let reference = image::open(references().join(format!("{name}.png")))
            .unwrap()
            .to_rgba8();
        assert!(looks_the_same(colour_score(&reference, &reference)));
        let mut swapped = reference.clone();
        swapped.pixels_mut().for_each(|p| p.0.swap(0, 2));
        let s = colour_score(&swapped, &reference);
        // a swap is visible where red and blue differ: all scenes but the
        // grey overcast wet road (0.8 levels apart on llvmpipe)
        let mean = |c: usize| reference.pixels().map(|p| p[c] as f64).sum::<f64>() / (W * H) as f64;
        if (mean(0) - mean(2)).abs() > 1.5 {
            assert!(
                !looks_the_same(s),
                "{name}: red and blue swapped pass ({s:?})"
            );
            swaps_seen += 1;
        }
        let mut brighter = reference.clone();
        brighter.pixels_mut().for_each(|p| {
            for c in 0..3 {
                p[c] = (p[c] as f32 * 1.2).min(255.0) as u8;
            }
        });
        let s = colour_score(&brighter, &reference);
        assert!(!looks_the_same(s), "{name}: 20 % brighter passes ({s:?})");
    }
    assert!(
        swaps_seen >= 3,
        "only {swaps_seen} scenes show a red-blue swap"
    );
}

#[test]
#[ignore = "run by an_adapter_the_renderer_cannot_use_is_refused_with_exit_2 in a child process"]
fn render_child() {
    let args: Vec<String> = std::env::var("RAINFORGE_CHILD_ARGS")
        .expect("run by a parent test")
        .split('\u{1f}')
        .map(String::from)
        .collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = run(&args);
    eprint!("{}", r.err);
    std::process::exit(r.code as i32);
}

/// The CLI with `args` as a child process of the test binary.
pub(crate) fn child_command(args: &[&str]) -> std::process::Command {
    let mut cmd = std::process::Command::new(std::env::current_exe().unwrap());
    cmd.args([
        "render::render_child",
        "--exact",
        "--ignored",
        "--nocapture",
    ])
    .env("RAINFORGE_CHILD_ARGS", args.join("\u{1f}"));
    cmd
}

/// Runs the CLI in a child process with extra environment variables (wgpu
/// reads them once per process); returns the exit code and standard error.
fn run_child(args: &[&str], env: &[(&str, &str)]) -> (i32, String) {
    let mut cmd = child_command(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn an_adapter_the_renderer_cannot_use_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    let out = out.to_str().unwrap();
    // wgpu's GL backend (Mesa's llvmpipe through EGL here), asked for by
    // name, and a machine without a Vulkan driver, where GL is all there is
    for env in [
        &[("WGPU_BACKEND", "gl")][..],
        &[("VK_ICD_FILENAMES", "/nonexistent.json")][..],
    ] {
        for args in [
            &["render", "dry-asphalt", "--size", "64x36", "--out", out][..],
            &["bench", "--size", "64x36", "--frames", "1"][..],
        ] {
            let (code, err) = run_child(args, env);
            assert_eq!(code, 2, "{env:?} {args:?}: exit {code}\n{err}");
            assert!(
                err.contains("cannot run the renderer") || err.contains("no GPU adapter"),
                "{env:?}: {err}"
            );
            assert!(
                err.contains("mesa-vulkan-drivers") && !err.contains("panicked"),
                "{err}"
            );
        }
    }
    assert!(!dir.path().join("frames").exists(), "nothing written");
}

/// The cars of every frame of a render.
fn cars_of(dir: &Path, frames: u32) -> Vec<Vec<serde_json::Value>> {
    (0..frames)
        .map(|k| {
            let text = std::fs::read_to_string(dir.join(format!("frame_{k:04}.json"))).unwrap();
            let meta: serde_json::Value = serde_json::from_str(&text).unwrap();
            meta["cars"].as_array().unwrap().clone()
        })
        .collect()
}

#[test]
fn cars_drive_at_the_set_speed_from_the_seed_and_the_time() {
    let dir = tempfile::tempdir().unwrap();
    let render = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "render",
            "wet-night-road",
            "--size",
            "48x27",
            "--frames",
            "3",
            "--fps",
            "2",
            "--out",
        ];
        let out_s = out.to_str().unwrap().to_string();
        args.push(&out_s);
        args.extend_from_slice(extra);
        let r = run(&args);
        assert_eq!(r.code, 0, "{}", r.err);
        cars_of(&out, 3)
    };
    let a = render("a", &["--car-speed", "90"]);
    assert_eq!(a[0].len(), 5, "five cars by default");
    let pos = |c: &serde_json::Value, k: &str| -> Vec<f64> {
        c[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let mut checked = 0;
    for (c0, c1) in a[0].iter().zip(&a[1]) {
        assert_eq!(c0["id"], c1["id"]);
        assert!((c1["speed_kmh"].as_f64().unwrap() - 90.0).abs() < 1e-3);
        let (p0, p1, v) = (
            pos(c0, "position"),
            pos(c1, "position"),
            pos(c1, "velocity"),
        );
        let moved = ((p1[0] - p0[0]).powi(2) + (p1[2] - p0[2]).powi(2)).sqrt();
        // 0.5 s at 90 km/h, unless the car wrapped round to its lane's start
        if moved < 30.0 {
            assert!((moved - 12.5).abs() <= 0.125, "moved {moved} m");
            assert!(
                (p1[2] - p0[2]).signum() == v[2].signum(),
                "along its velocity"
            );
            checked += 1;
        }
        // each wheel sits on the road with the car's velocity
        for w in c1["wheels"].as_array().unwrap() {
            assert_eq!(pos(w, "contact")[1], 0.0);
            assert_eq!(pos(w, "velocity"), v);
        }
    }
    assert!(checked >= 4, "{checked}");
    // both directions
    let dirs: std::collections::BTreeSet<i64> = a[0]
        .iter()
        .map(|c| pos(c, "velocity")[2].signum() as i64)
        .collect();
    assert_eq!(dirs.len(), 2);
    // a pure function of seed and time: the same again, another seed differs
    assert_eq!(render("b", &["--car-speed", "90"]), a);
    assert_ne!(render("c", &["--car-speed", "90", "--seed", "5"]), a);
    // bad speeds are usage errors
    let r = run(&[
        "render",
        "dry-asphalt",
        "--car-speed=-3",
        "--out",
        dir.path().join("d").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2);
    assert!(r.err.contains("--car-speed"), "{}", r.err);
}

fn passes_of(scenes: &[serde_json::Value], id: &str) -> serde_json::Value {
    scenes.iter().find(|s| s["id"] == id).unwrap()["passes"].clone()
}

#[test]
fn bench_prints_its_figures_as_json_with_stable_scene_ids() {
    let _g = lock();
    let r = run(&[
        "bench",
        "--size",
        "64x36",
        "--frames",
        "1",
        "--json",
        "--scene-triangles",
        "24000",
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let doc: serde_json::Value = serde_json::from_str(&r.stdout()).expect("JSON");
    assert!(doc["adapter"].as_str().unwrap().contains("Vulkan"));
    assert_eq!(doc["size"], serde_json::json!([64, 36]));
    let scenes = doc["scenes"].as_array().unwrap();
    let ids: Vec<&str> = scenes.iter().map(|s| s["id"].as_str().unwrap()).collect();
    assert_eq!(
        ids,
        [
            "trivial",
            "flat",
            "dry",
            "wet",
            "puddles",
            "night",
            "scene-1m",
            "rain-map",
            "ripples",
            "ripples-off",
            "ripple-step",
            "puddle-step",
            "render-1080",
            "dataset-1080",
            "dataset-labels",
            "dataset-clean",
            "dataset-restart",
            "dataset-sweep-640",
            "dataset-sweep-720",
            "rain-25",
            "rain-25-full",
            "rain-25-off",
            "spray-90",
            "spray-90-off",
            "spray-90-ego",
            "lens-90",
            "update-1m",
            "bake-1024",
            "bake-2048"
        ]
    );
    // the generated scene: its triangles beside the street's, its import
    // timed, its frame against the puddles'
    let big = scenes.iter().find(|s| s["id"] == "scene-1m").unwrap();
    let street = scenes.iter().find(|s| s["id"] == "puddles").unwrap();
    let extra = big["triangles"].as_u64().unwrap() - street["triangles"].as_u64().unwrap();
    assert!(
        (20_000..=28_000).contains(&extra),
        "{extra} triangles added"
    );
    assert!(doc["scene_1m_import_ms"].as_f64().unwrap() > 0.0);
    assert!(doc["scene_1m_over_puddles"].as_f64().unwrap() > 0.0);
    // the bakes time each pass of the asphalt field
    for id in ["bake-1024", "bake-2048"] {
        let s = scenes.iter().find(|s| s["id"] == id).unwrap();
        assert!(s["ms"].as_f64().unwrap() > 0.0, "{id}");
        assert!(s["passes"]["bake pass 0"].as_f64().unwrap() > 0.0, "{id}");
    }
    // a dataset's sample over the rainy frame alone
    assert!(doc["dataset_over_render"].as_f64().unwrap() > 0.0);
    // the example dataset by the hour, and its samples' starts
    for id in ["dataset-sweep-640", "dataset-sweep-720"] {
        let sweep = &doc["dataset_samples_per_hour"][id];
        let per_hour = sweep["samples_per_hour"].as_f64().unwrap();
        let ms = scenes.iter().find(|s| s["id"] == id).unwrap()["ms"]
            .as_f64()
            .unwrap();
        assert!(
            (per_hour * ms / 1000.0 - 3600.0).abs() < 1.0,
            "{id}: {sweep}"
        );
        let share = sweep["start_share_percent"].as_f64().unwrap();
        assert!((0.0..=100.0).contains(&share), "{id}: {sweep}");
    }
    assert!(doc["labels_over_render"].as_f64().unwrap() > 0.0);
    // the windscreen's frame over the same frame without it
    assert!(doc["lens_over_without"].as_f64().unwrap() > 0.0);
    assert!(passes_of(scenes, "lens-90")["effects"].as_f64().unwrap() > 0.0);
    // each effects-on frame over the same frame with its effects off
    for id in ["rain-25", "rain-25-full", "spray-90", "ripples"] {
        assert!(
            doc["effects_on_over_off"][id].as_f64().unwrap() > 0.0,
            "{id}"
        );
    }
    // the simulations' frames ran their steps, the others none
    let passes = |id: &str| scenes.iter().find(|s| s["id"] == id).unwrap()["passes"].clone();
    assert!(passes("ripples")["water steps"].as_f64().unwrap() > 0.0);
    for s in scenes {
        assert!(s["ms"].as_f64().unwrap() > 0.0);
        assert!(s["ratio"].as_f64().unwrap() > 0.0);
        if [
            "update-1m",
            "ripple-step",
            "puddle-step",
            "dataset-restart",
            "dataset-sweep-640",
            "dataset-sweep-720",
            "bake-1024",
            "bake-2048",
        ]
        .contains(&s["id"].as_str().unwrap())
        {
            continue;
        }
        if s["id"] != "trivial" {
            assert!(s["preset"].is_string());
            let passes = s["passes"].as_object().unwrap();
            for p in ["g-buffer", "lighting"] {
                assert!(passes[p].as_f64().unwrap() > 0.0, "{s}");
            }
        }
    }
    assert!(
        scenes[4]["passes"]["reflection"].as_f64().is_some(),
        "puddles reflect"
    );
    let by = |id: &str| scenes.iter().find(|s| s["id"] == id).unwrap();
    assert!(
        by("rain-25")["passes"]["effects"].as_f64().is_some(),
        "{}",
        by("rain-25")
    );
    assert!(by("rain-25-off")["passes"].get("effects").is_none());
    assert!(by("update-1m")["ms"].as_f64().unwrap() > 0.0);
    assert!(by("rain-25")["passes"]["effect steps"].as_f64().is_some());
}

#[test]
fn the_cpu_sky_and_the_wgsl_sky_agree() {
    use rainforge_runtime::uniforms::{sky_params, sky_radiance, wgsl_sky};
    let _g = lock();
    for preset in ["dry-asphalt", "wet-asphalt", "wet-night-road"] {
        let state = preset_state(preset, CameraPreset::Driver);
        let sun = state.sun_dir.normalize();
        // directions away from the sun's disk and glow, which only the GPU
        // sky draws: up, the horizon all round, below it
        let dirs: Vec<glam::Vec3> = (0..64)
            .map(|i| {
                let a = i as f32 * 0.7;
                let up = (i as f32 / 63.0) * 2.0 - 1.0;
                glam::Vec3::new(a.cos(), up, a.sin()).normalize()
            })
            .filter(|d| d.dot(sun) < 0.3)
            .collect();
        let gpu_sky = wgsl_sky(gpu(), &state, &dirs).unwrap();
        let (mode, cloud, sun_i) = sky_params(&state);
        for (d, g) in dirs.iter().zip(&gpu_sky) {
            let c = sky_radiance(*d, mode, cloud, sun_i);
            assert!(
                (c - *g).abs().max_element() <= 1e-4 + 1e-3 * c.max_element(),
                "{preset}: {d:?}: CPU {c:?}, WGSL {g:?}"
            );
        }
    }
}

/// Frames do not grow the process: on llvmpipe a shader whose control flow
/// hangs on a uniform (a loop to the light count, a branch on the sky's
/// mode) was compiled again at every draw, its code kept: about 2 MB a
/// frame, which a dataset of a thousand samples cannot afford.
#[test]
fn frames_do_not_grow_the_memory() {
    let Ok(_) = std::fs::read_to_string("/proc/self/maps") else {
        return;
    };
    // the process's mappings: no other render test's pipelines meanwhile
    let _g = lock();
    let maps = || {
        std::fs::read_to_string("/proc/self/maps")
            .unwrap()
            .lines()
            .count()
    };
    let preset = library::get("wet-night-road").unwrap();
    let material = material_of_preset(&preset, Path::new(".")).unwrap();
    let scene = scene::build(&SceneOptions::default());
    let mut r = Renderer::new(gpu(), &material, &scene, 64, 36).unwrap();
    r.set_labels(gpu(), true).unwrap();
    let state = |k: u32| {
        let (wk, d) = weather_at(&preset.weather, preset.weather.time + k as f32 / 30.0);
        let mut s = frame_state(&wk, &d, CameraPreset::Driver, true);
        s.effects = false;
        s
    };
    for k in 0..20 {
        r.render(gpu(), &state(k)).unwrap();
    }
    let before = maps();
    for k in 20..120 {
        r.render(gpu(), &state(k)).unwrap();
        r.read_labels(gpu()).unwrap();
    }
    let after = maps();
    assert!(
        after <= before + 10,
        "100 frames grew the process's mappings from {before} to {after}"
    );
}
