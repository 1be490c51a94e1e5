//! Camera effects end to end: drops on the windscreen and the lens. The
//! impacts against the flux formula at two speeds, drops held or sliding by
//! their size, merging with their volume kept, the wipers' swept sector,
//! the inverted image inside a drop, and `render --no-lens`.

use crate::render::{gpu, lock};
use rainforge_graph::Value;
use rainforge_graph::lens;
use rainforge_presets::library;
use rainforge_presets::preset::EffectRef;
use rainforge_runtime::passes::effects::{EffectModule, ParticleData};
use rainforge_runtime::preset::{effects_of_preset, frame_state, material_of_preset, weather_at};
use rainforge_runtime::{CameraPreset, FrameState, Renderer, SceneOptions, scene};
use std::collections::BTreeMap;
use std::path::Path;

/// The built-in `name` effect, or the lens test fixture.
fn module(name: &str) -> EffectModule {
    let mut p = library::get("wet-night-road").unwrap();
    p.effects = vec![EffectRef::builtin(name)];
    if name == "lens_probe" {
        p.effects[0].effect = "tests/data/effects/lens_probe.ron".into();
    }
    effects_of_preset(&p, &crate::root()).unwrap().remove(0)
}

/// A renderer of the wet night road, no cars, running `fx`.
fn renderer(fx: &[EffectModule], w: u32, h: u32) -> Renderer {
    let p = library::get("wet-night-road").unwrap();
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let scene = scene::build(&SceneOptions {
        seed: 1,
        cars: false,
        ..SceneOptions::default()
    });
    let mut r = Renderer::new(gpu(), &m, &scene, w, h).unwrap();
    r.set_effects(gpu(), fx).unwrap();
    r
}

/// The wet night road at `rain_rate`, `time` s in, the camera moving
/// forwards at `speed` m/s.
fn state(rain_rate: f32, time: f32, speed: f32) -> FrameState {
    let mut weather = library::get("wet-night-road").unwrap().weather;
    weather.rain_rate = rain_rate;
    weather.stopped_after = None;
    let (w, d) = weather_at(&weather, time);
    let mut s = frame_state(&w, &d, CameraPreset::Driver, false);
    s.camera_velocity = forward(&s) * speed;
    s
}

/// The camera's horizontal forward axis (as the effects' frame has it).
fn forward(s: &FrameState) -> glam::Vec3 {
    let f = s.camera.target - s.camera.position;
    glam::Vec3::new(f.x, 0.0, f.z).normalize()
}

fn param(r: &Renderer, effect: &str, values: &[(&str, f32)]) {
    let v: BTreeMap<String, Value> = values
        .iter()
        .map(|(k, x)| (k.to_string(), Value::F32(*x)))
        .collect();
    r.set_effect_parameters(gpu(), effect, &v);
}

fn live(r: &Renderer, index: usize) -> Vec<ParticleData> {
    let mut v: Vec<ParticleData> = r
        .effect_particles(gpu(), index)
        .unwrap()
        .into_iter()
        .filter(|p| p.alive != 0)
        .collect();
    v.sort_by_key(|p| p.id);
    v
}

#[test]
fn impacts_follow_the_flux_through_the_windscreen_and_grow_with_the_speed() {
    let _g = lock();
    let fx = [module("windscreen")];
    let r = renderer(&fx, 64, 36);
    let mut rates = Vec::new();
    for speed in [0.0f32, 25.0] {
        let s = state(25.0, 1200.0, speed);
        r.restart(1);
        r.render(gpu(), &s).unwrap();
        let stats = r.effect_stats(gpu()).unwrap();
        let ws = &stats.iter().find(|(n, _)| n == "windscreen").unwrap().1;
        // the formula: the windscreen's defaults (0.75 m ahead, 30 degrees,
        // 1.4 x 0.8 m), drops of 0.5-6 mm, no wind
        let g = lens::glass(
            s.camera.position.to_array(),
            forward(&s).to_array(),
            [0.0; 3],
            0.75,
            30.0,
        );
        let w = s.weather_block().wind;
        let expected = lens::impacts(
            s.weather_block().rain_rate,
            0.5,
            6.0,
            w,
            s.camera_velocity.to_array(),
            g.normal,
            1.4 * 0.8,
            0.0,
            0.5,
        )
        .rate;
        let got = ws.spawned_per_s;
        assert!(
            (got / expected - 1.0).abs() < 0.02,
            "{speed} m/s: {got} impacts/s against the formula's {expected}"
        );
        assert!(ws.live > 0 && ws.covered_fraction.unwrap() > 0.0, "{ws:?}");
        rates.push(got);
    }
    // a car at 90 km/h catches several times the rain a parked one does
    assert!(rates[1] > 3.0 * rates[0], "{rates:?}");
}

#[test]
fn drops_stick_below_the_critical_size_slide_above_it_and_merge_with_their_volume_kept() {
    let _g = lock();
    let fx = [module("lens_probe")];
    let r = renderer(&fx, 64, 36);
    let t0 = 100.0;
    param(&r, "lens_probe", &[("start", t0)]);
    let s = |t: f32| state(0.0, t, 0.0);
    r.restart(1);
    r.render(gpu(), &s(t0)).unwrap();
    // the drops' first step (born) and their second (placed)
    r.render(gpu(), &s(t0 + 1.5 / 30.0)).unwrap();
    let placed = live(&r, 0);
    assert_eq!(placed.len(), 4, "{placed:?}");
    let vol = |p: &ParticleData| (p.size as f64).powi(3);
    let before: f64 = placed.iter().map(vol).sum();
    // a second later
    r.render(gpu(), &s(t0 + 1.0)).unwrap();
    let after = live(&r, 0);
    assert_eq!(after.len(), 3, "the touching pair merged: {after:?}");
    let total: f64 = after.iter().map(vol).sum();
    assert!(
        (total / before - 1.0).abs() < 1e-3,
        "volume kept: {total} against {before}"
    );
    // the larger of the pair took the smaller in, where it was
    let merged = &after[0];
    let expected = (vol(&placed[0]) + vol(&placed[1])).cbrt();
    assert!(
        (merged.size as f64 / expected - 1.0).abs() < 1e-3,
        "{merged:?}"
    );
    assert!(merged.position[0].abs() < 1e-4 && merged.position[1].abs() < 1e-4);
    // on an upright pane a drop slides below about 2.4 mm
    let critical = lens::slide(
        1e-3,
        [0.0; 3],
        [0.0, -lens::G, 0.0],
        [0.0; 3],
        0.5,
        50.0,
        0.23,
        1.0,
        30.0,
        1.0 / 30.0,
    )
    .critical;
    let small = after.iter().find(|p| p.id == 2).unwrap();
    let big = after.iter().find(|p| p.id == 3).unwrap();
    assert!(small.size * 1000.0 < critical && big.size * 1000.0 > critical);
    assert!(merged.size * 1000.0 < critical);
    assert_eq!(
        small.position[1], 0.0,
        "below the critical size it stays: {small:?}"
    );
    assert_eq!(merged.position[1], 0.0, "{merged:?}");
    assert!(big.position[1] < -0.02, "above it it runs down: {big:?}");
    assert!(
        (big.position[0] + 0.2).abs() < 1e-4,
        "straight down: {big:?}"
    );
}

#[test]
fn a_wiper_pass_leaves_the_swept_area_clear() {
    let _g = lock();
    let fx = [module("windscreen")];
    let r = renderer(&fx, 64, 36);
    // a quarter period after a multiple of it: the blades at half their
    // sweep, going out (the default wipers: 1.2 s, 110 degrees)
    let (period, sweep, reach) = (1.2f32, 110.0f32, 0.75f32);
    let t = 1200.0 * period + 0.25 * period;
    let s = state(25.0, t, 25.0);
    r.restart(1);
    r.render(gpu(), &s).unwrap();
    let drops = live(&r, 0);
    assert!(drops.len() > 500, "{} drops", drops.len());
    let now = lens::wiper_angle(t, period, 0.0, sweep);
    // the left blade's pivot; the sectors 35 degrees behind it (swept in
    // the last 0.13 s) and ahead of it (last swept on the way back, 0.6 s
    // or more ago), within its reach, left of the right blade's
    let pivot = [-0.3f32, -0.45];
    let sector = |from: f32, to: f32| {
        drops
            .iter()
            .filter(|p| {
                let (dx, dy) = (p.position[0] - pivot[0], p.position[1] - pivot[1]);
                let r = (dx * dx + dy * dy).sqrt();
                let a = dy.atan2(dx);
                (0.1..reach - 0.05).contains(&r) && a > from && a < to && p.position[0] < 0.0
            })
            .count()
    };
    let d = 35f32.to_radians();
    // the frame lies up to a step after the last step: a step's sweep
    // (10 degrees at mid-sweep) either side of the blade is left out
    let step = 12f32.to_radians();
    let behind = sector(now - d, now - step);
    let ahead = sector(now + step, now + d);
    assert!(ahead > 30, "{ahead} drops ahead of the blade");
    assert!(
        (behind as f32) < 0.2 * ahead as f32,
        "{behind} drops behind the blade against {ahead} ahead"
    );
    // and none where it passed at the last step: the band between its
    // angles then, where each drop was before that step moved it
    let dt = 1.0 / 30.0;
    let (a0, a1) = (
        lens::wiper_angle(t - 2.0 * dt, period, 0.0, sweep),
        lens::wiper_angle(t - dt, period, 0.0, sweep),
    );
    let under = drops
        .iter()
        .filter(|p| {
            let x = p.position[0] - p.velocity[0] * dt;
            let y = p.position[1] - p.velocity[1] * dt;
            let (dx, dy) = (x - pivot[0], y - pivot[1]);
            let r = (dx * dx + dy * dy).sqrt();
            let a = dy.atan2(dx);
            (0.1..reach).contains(&r) && a > a0 && a < a1 && x < 0.0
        })
        .count();
    assert_eq!(under, 0, "drops where the blade passed at the last step");
}

/// Luminance of a pixel (sRGB bytes, as weights).
fn lum(p: &image::Rgba<u8>) -> f64 {
    0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
}

#[test]
fn the_image_inside_a_drop_is_upside_down() {
    let _g = lock();
    let (w, h) = (160u32, 90u32);
    let fx = [module("lens_probe")];
    let r = renderer(&fx, w, h);
    let t0 = 100.0;
    // one drop straight ahead, drawn a hundred times its size (a 35 cm
    // disc 0.75 m before the eye), showing a third of the frame's width
    param(
        &r,
        "lens_probe",
        &[
            ("start", t0),
            ("alone", 1.0),
            ("draw_scale", 100.0),
            ("refraction", 0.35),
        ],
    );
    let s = |t: f32| state(0.0, t, 0.0);
    r.restart(1);
    r.render(gpu(), &s(t0)).unwrap();
    r.render(gpu(), &s(t0 + 0.1)).unwrap();
    let with = r.read_rgba(gpu()).unwrap();
    assert_eq!(live(&r, 0).len(), 1);
    let without = {
        let r = renderer(&[], w, h);
        r.render(gpu(), &s(t0 + 0.1)).unwrap();
        r.read_rgba(gpu()).unwrap()
    };
    // the drop: where the frames differ
    let changed: Vec<(u32, u32)> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let (a, b) = (with.get_pixel(x, y), without.get_pixel(x, y));
            (0..3)
                .map(|c| (a[c] as i32 - b[c] as i32).abs())
                .sum::<i32>()
                > 30
        })
        .collect();
    assert!(changed.len() > 200, "{} pixels changed", changed.len());
    let n = changed.len() as f64;
    let cx = changed.iter().map(|p| p.0 as f64).sum::<f64>() / n;
    let cy = changed.iter().map(|p| p.1 as f64).sum::<f64>() / n;
    let radius = (n / std::f64::consts::PI).sqrt();
    // where the brightest light is (the lamps), in the drop and in the part
    // of the frame it shows (refraction x the half width either side of its
    // centre, NDC; image y grows down), each as a share of its half height
    let brightest = |mut v: Vec<(f64, f64)>| {
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        let top = &v[..(v.len() / 20).max(3)];
        top.iter().map(|p| p.0).sum::<f64>() / top.len() as f64
    };
    let in_drop: Vec<(f64, f64)> = changed
        .iter()
        .filter(|p| ((p.0 as f64 - cx).powi(2) + (p.1 as f64 - cy).powi(2)).sqrt() < 0.8 * radius)
        .map(|p| ((p.1 as f64 - cy) / radius, lum(with.get_pixel(p.0, p.1))))
        .collect();
    let (span_x, span_y) = (0.35 * w as f64 / 2.0, 0.35 * h as f64 / 2.0);
    let in_scene: Vec<(f64, f64)> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            ((x as f64 - cx) / span_x).powi(2) + ((y as f64 - cy) / span_y).powi(2) < 0.64
        })
        .map(|(x, y)| ((y as f64 - cy) / span_y, lum(without.get_pixel(x, y))))
        .collect();
    let (drop_y, scene_y) = (brightest(in_drop), brightest(in_scene));
    // the lamps sit above the view's centre, and low in the drop
    assert!(
        scene_y < -0.2,
        "the scene's lamps at {scene_y} (negative: up)"
    );
    assert!(
        drop_y > 0.2,
        "the drop's lamps at {drop_y} (positive: down)"
    );
}

#[test]
fn render_no_lens_gives_the_frame_without_the_lens_effects() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str], preset: &str, out: &str| {
        let out = dir.path().join(out);
        let mut args = vec![
            "render",
            preset,
            "--camera",
            "ego",
            "--size",
            "96x54",
            "--no-cars",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let run = crate::cli::run(&args);
        assert_eq!(run.code, 0, "{}", run.err);
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("frame_0000.json")).unwrap()).unwrap();
        (
            image::open(out.join("frame_0000.png")).unwrap().to_rgba8(),
            json,
        )
    };
    let preset = crate::root().join("examples/presets/windscreen_night.ron");
    let preset = preset.to_str().unwrap();
    let (with, json) = run(&[], preset, "with");
    let (without, json_without) = run(&["--no-lens"], preset, "without");
    // the same preset without its windscreen
    let text = std::fs::read_to_string(preset).unwrap();
    let block = "        (\n            effect: \"windscreen\",\n        ),\n";
    assert!(text.contains(block));
    let bare = dir.path().join("bare.ron");
    std::fs::write(&bare, text.replace(block, "")).unwrap();
    let (reference, _) = run(&[], bare.to_str().unwrap(), "bare");
    assert!(
        without == reference,
        "--no-lens differs from the preset without the windscreen"
    );
    let differ = with
        .pixels()
        .zip(without.pixels())
        .filter(|(a, b)| (0..3).any(|c| (a[c] as i32 - b[c] as i32).abs() > 8))
        .count();
    assert!(differ > 50, "{differ} pixels show the drops");
    let ws = &json["effects"]["windscreen"];
    assert!(ws["impacts_per_s"].as_f64().unwrap() > 1000.0, "{ws}");
    assert!(ws["covered_fraction"].as_f64().unwrap() > 0.001, "{ws}");
    assert!(json_without["effects"].get("windscreen").is_none());
}
