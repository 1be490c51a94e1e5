//! Splashes, tyre spray and glows end to end: the built-in effect graphs
//! against what they claim (Flintsch's water under the wheels and the
//! speed onset of spray, the drop flux x the splash probability, splashes
//! on the surfaces the drops hit, glows that follow the extinction),
//! determinism, golden WGSL of every built-in effect, and the command line.

use crate::cli::run;
use crate::render::{gpu, lock};
use rainforge_graph::Value;
use rainforge_presets::{Preset, library, physics};
use rainforge_runtime::passes::effects::{EffectModule, EffectStats};
use rainforge_runtime::preset::{effects_of_preset, frame_state, material_of_preset, weather_at};
use rainforge_runtime::traffic::Traffic;
use rainforge_runtime::{CameraPreset, FrameState, Renderer, SceneOptions, scene};
use std::collections::BTreeMap;
use std::path::Path;

/// The built-in effects of `wet-night-road` (all of them) named in `names`.
fn effects(names: &[&str]) -> Vec<EffectModule> {
    let p = library::get("wet-night-road").unwrap();
    let all = effects_of_preset(&p, Path::new(".")).unwrap();
    names
        .iter()
        .map(|n| all.iter().find(|e| e.name == *n).unwrap().clone())
        .collect()
}

/// A renderer of a built-in preset's material running `effects`, its cars
/// (if any) at `speed_kmh`.
fn renderer(preset: &Preset, cars: bool, speed_kmh: f32, fx: &[EffectModule]) -> Renderer {
    let m = material_of_preset(preset, Path::new(".")).unwrap();
    let scene = scene::build(&SceneOptions {
        seed: 1,
        cars,
        traffic: Traffic {
            speed_kmh,
            ..Traffic::default()
        },
    });
    let mut r = Renderer::new(gpu(), &m, &scene, 64, 36).unwrap();
    r.set_effects(gpu(), fx).unwrap();
    r
}

/// The preset's frame state at `rain_rate` (raining now), `time` s in.
fn state_of(p: &Preset, rain_rate: f32, time: f32) -> FrameState {
    let mut weather = p.weather.clone();
    weather.rain_rate = rain_rate;
    weather.stopped_after = None;
    let (w, d) = weather_at(&weather, time);
    frame_state(&w, &d, CameraPreset::Driver, false)
}

fn stats(r: &Renderer, name: &str) -> EffectStats {
    r.effect_stats(gpu())
        .unwrap()
        .into_iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no effect {name}"))
        .1
}

/// Renders frames at 30 fps from `t0`; returns the states rendered.
fn run_frames(r: &Renderer, at: &dyn Fn(f32) -> FrameState, t0: f32, frames: u32) -> FrameState {
    let mut last = at(t0);
    for k in 0..frames {
        last = at(t0 + k as f32 / 30.0);
        r.render(gpu(), &last).unwrap();
    }
    last
}

/// Births per second the spray graph asks for: drops_per_kg x (tread
/// pickup + waves) of Flintsch's M_w, over every wheel of the frame's cars,
/// with the water the wheel stands in (texture + film + puddle).
fn expected_spray_rate(r: &Renderer, s: &FrameState) -> f64 {
    // the probe the renderer reads (its textures bound)
    let probe = r.water_probe();
    // the spray graph's drops per kg and its Tyre water node's settings
    let graph = rainforge_presets::effects::builtin("spray").unwrap();
    let per_kg = graph
        .parameter("drops_per_kg")
        .unwrap()
        .default
        .components()[0] as f64;
    let node = graph
        .nodes
        .iter()
        .find(|n| n.kind == "spray.water")
        .unwrap();
    let def = rainforge_graph::library().get("spray.water").unwrap();
    let input = |name: &str| {
        node.inputs
            .get(name)
            .unwrap_or(&def.input(name).unwrap().default)
            .components()[0]
    };
    let mut total = 0.0;
    for c in r.cars_of(s) {
        for w in &c.wheels {
            let puddle = probe
                .as_ref()
                .map_or(0.0, |q| q.depth(&s.surface_at(w.contact)))
                * s.puddle_depth_mm;
            let depth = s.texture_water_mm + s.water_film_mm + puddle;
            let [_, _, tread, waves] = rainforge_graph::rain::spray_water(
                w.velocity.length(),
                rainforge_runtime::traffic::TYRE_WIDTH,
                depth,
                input("capillary"),
                input("tread"),
                input("onset_kmh"),
                input("full_kmh"),
            );
            total += per_kg * (tread + waves) as f64;
        }
    }
    total
}

#[test]
fn tyres_throw_spray_above_48_km_h_growing_with_speed_and_none_on_a_dry_road() {
    let _g = lock();
    let fx = effects(&["spray", "spray_mist"]);
    let wet = library::get("heavy-rain").unwrap();
    let dry = library::get("dry-asphalt").unwrap();
    let damp = library::get("damp-asphalt").unwrap();
    let mut spawned = BTreeMap::new();
    // heavy rain at 10 mm/h; the dry and the damp road as their presets are
    for (name, p) in [("wet", &wet), ("dry", &dry), ("damp", &damp)] {
        // 44 km/h: under the onset the literature gives (no measurable
        // spray below about 48 km/h), whatever the graph's constant says
        for kmh in [44.0f32, 90.0, 120.0] {
            let r = renderer(p, true, kmh, &fx);
            let t = p.weather.time.max(60.0);
            let at = |t: f32| {
                let (w, d) = weather_at(&p.weather, t);
                frame_state(&w, &d, CameraPreset::Driver, false)
            };
            let s = run_frames(&r, &at, t, 4);
            let spray = stats(&r, "spray");
            let mist = stats(&r, "spray_mist");
            spawned.insert((name, kmh as u32), (spray, mist));
            if name == "wet" && kmh > 50.0 {
                // the graph's births are the physics': M_w under every wheel
                // (the last step ran a step before the frame's time)
                let step = FrameState {
                    time: s.time - 1.0 / 30.0,
                    ..s
                };
                let expected = expected_spray_rate(&r, &step);
                assert!(
                    (spray.spawned_per_s as f64 - expected).abs() < 0.05 * expected,
                    "{kmh} km/h: {} births/s, Flintsch gives {expected}",
                    spray.spawned_per_s
                );
            }
        }
    }
    let (s44, m44) = spawned[&("wet", 44)];
    let (s90, m90) = spawned[&("wet", 90)];
    let (s120, m120) = spawned[&("wet", 120)];
    assert_eq!(
        (s44.live, m44.live, s44.spawned, m44.spawned),
        (0, 0, 0, 0),
        "spray at 44 km/h"
    );
    assert!(s90.live > 1000 && m90.live > 100, "{s90:?} {m90:?}");
    assert!(
        s120.spawned_per_s > 1.2 * s90.spawned_per_s && m120.spawned_per_s > m90.spawned_per_s,
        "120 km/h: {s120:?} {m120:?}, 90 km/h: {s90:?} {m90:?}"
    );
    for kmh in [44, 90, 120] {
        let (s, m) = spawned[&("dry", kmh)];
        assert_eq!((s.spawned, m.spawned), (0, 0), "dry road at {kmh} km/h");
    }
    // a damp road (no film, a little water in the texture) barely throws any
    let (d90, _) = spawned[&("damp", 90)];
    assert!(
        (d90.spawned_per_s as f64) < 0.5 * s90.spawned_per_s as f64,
        "damp {d90:?} against wet {s90:?}"
    );
}

/// The light the effects add to the frame's linear radiance: the frame
/// `with` less the frame `without`, luminance summed over the pixels.
fn light_added(with: &[[f32; 4]], without: &[[f32; 4]]) -> f64 {
    with.iter()
        .zip(without)
        .map(|(a, b)| {
            let l =
                |p: &[f32; 4]| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
            l(a) - l(b)
        })
        .sum()
}

#[test]
fn small_spray_drops_and_splash_crowns_are_fewer_heavier_particles_with_the_same_light() {
    let _g = lock();
    let p = library::get("heavy-rain").unwrap();
    let t0 = p.weather.time.max(60.0);
    // from the pavement, where the cars pass near
    let at = |t: f32| {
        let (w, d) = weather_at(&p.weather, t);
        frame_state(&w, &d, CameraPreset::Roadside, false)
    };
    // each effect with its level of detail, and with it turned off (every
    // drop drawn; a crown narrower than a tenth of a pixel: none at 64x36
    // within the rain box); the splashes need the rain's landings
    let cases = [
        ("spray", vec!["spray"], ("max_weight", 1.0f32), 4.0f32),
        ("splash", vec!["rain", "splash"], ("crown_pixels", 0.1), 4.0),
    ];
    for (name, names, (lod, off), max_weight) in cases {
        let dark = BTreeMap::from([
            ("brightness".to_string(), Value::F32(0.0)),
            ("opacity".to_string(), Value::F32(0.0)),
        ]);
        // (live, represented, drawn, the light it adds, its ring)
        let mut runs = Vec::new();
        for (value, full) in [(None, false), (Some(off), false), (None, true)] {
            let mut fx = effects(&names);
            if let Some(v) = value {
                let e = fx.iter_mut().find(|e| e.name == name).unwrap();
                e.parameters.insert(lod.to_string(), Value::F32(v));
            }
            let r = renderer(&p, true, 90.0, &fx);
            let state = |t: f32| FrameState {
                full_rain_detail: full,
                ..at(t)
            };
            let s = run_frames(&r, &state, t0, 3);
            let with = r.read_hdr(gpu()).unwrap();
            let st = stats(&r, name);
            r.set_effect_parameters(gpu(), name, &dark);
            r.render(gpu(), &s).unwrap();
            let without = r.read_hdr(gpu()).unwrap();
            let index = names.iter().position(|n| *n == name).unwrap();
            let ring = r.effect_particles(gpu(), index).unwrap();
            runs.push((st, light_added(&with, &without), ring));
        }
        let [
            (lod_s, lod_light, lod_ring),
            (all_s, all_light, all_ring),
            (full_s, _, full_ring),
        ] = &runs[..]
        else {
            unreachable!()
        };
        // every drop drawn: each particle stands for one
        for (what, s, ring) in [("off", all_s, all_ring), ("full detail", full_s, full_ring)] {
            assert_eq!(s.represented, s.live, "{name} {what}: {s:?}");
            assert!(
                ring.iter()
                    .filter(|q| q.alive != 0)
                    .all(|q| q.weight() == 1.0),
                "{name} {what}: a particle standing for more than one"
            );
        }
        assert!(
            all_s.live > 1000 && *all_light > 0.0,
            "{name}: {all_s:?}, light {all_light}"
        );
        // fewer particles, standing for as many
        assert!(
            (lod_s.live as f64) < 0.6 * all_s.live as f64,
            "{name}: {} live with its level of detail, {} without",
            lod_s.live,
            all_s.live
        );
        let rel = |a: f64, b: f64| (a - b).abs() / b;
        assert!(
            rel(lod_s.represented as f64, all_s.live as f64) < 0.05,
            "{name}: {lod_s:?} stands for {} drawn one by one",
            all_s.live
        );
        assert!(lod_s.drawn <= lod_s.live && all_s.drawn <= all_s.live && lod_s.drawn > 0);
        // the particles kept are the same particles, each for at most max_weight
        let mut heavy = 0;
        for (q, a) in lod_ring.iter().zip(all_ring).filter(|(q, _)| q.alive != 0) {
            assert!(
                a.alive != 0 && q.id == a.id && q.position == a.position,
                "{name}: {q:?} {a:?}"
            );
            let w = q.weight();
            assert!(
                (1.0..=max_weight * 1.0001).contains(&w),
                "{name}: weight {w}"
            );
            heavy += (w > 1.5) as usize;
        }
        assert!(
            heavy > lod_s.live as usize / 4,
            "{name}: {heavy} heavy of {}",
            lod_s.live
        );
        // and they carry the same light
        assert!(
            rel(*lod_light, *all_light) < 0.10,
            "{name}: the light added {lod_light} with its level of detail, {all_light} without"
        );
    }
}

#[test]
fn splashes_follow_the_drop_flux_times_the_splash_probability() {
    let _g = lock();
    let p = library::get("heavy-rain").unwrap();
    let fx = effects(&["rain", "splash"]);
    let droplets = 4.0; // the splash graph's default
    // the thesis's splash fractions (Table 4.4): light rain 0.5, heavy
    // (10 mm/h and above) 0.25; written here, not read back from the model
    for (rate, thesis_fraction) in [(2.0f32, 0.5), (10.0, 0.25), (25.0, 0.25)] {
        let r = renderer(&p, false, 45.0, &fx);
        let t0 = 200.0 + rate;
        let at = |t: f32| state_of(&p, rate, t);
        r.render(gpu(), &at(t0)).unwrap();
        let (mut births, mut landings, mut n) = (0.0f64, 0.0f64, 0.0f64);
        for k in 1..=24 {
            r.render(gpu(), &at(t0 + k as f32 / 30.0)).unwrap();
            births += stats(&r, "splash").from_events_per_s as f64;
            // the rain's landings a second (a step a frame, at 30 Hz)
            landings += stats(&r, "rain").events as f64 * 30.0;
            n += 1.0;
        }
        // the ground the rain's landing particles cover: their landings
        // over the flux of the sizes it draws (the drops the view never
        // sees are not particles, and land nowhere)
        let drawn =
            physics::drop_flux_above(rate as f64, 0.5) - physics::drop_flux_above(rate as f64, 6.0);
        let area = landings / n / drawn;
        let measured = births / n / droplets / area;
        let mut w = p.weather.clone();
        w.rain_rate = rate;
        w.stopped_after = None;
        let (_, d) = weather_at(&w, t0);
        let expected = d.drop_flux_m2_s.value * thesis_fraction;
        assert!(
            (d.splash_rate_m2_s.value - expected).abs() < 1e-6 * expected,
            "{rate} mm/h: the model's splash rate {} against the thesis's {expected}",
            d.splash_rate_m2_s.value
        );
        assert!(
            (measured - expected).abs() < 0.10 * expected,
            "{rate} mm/h: {measured} splashes per m2 s, the weather model {expected} ({} x {})",
            d.drop_flux_m2_s.value,
            d.splash_probability.value
        );
    }
}

/// The top of what is under (x, z): the road, a kerb or pavement, a car.
/// The tops of the built-in street's surfaces (seed 1): each upward face's
/// rectangle in x, z and its height (the street is made of boxes).
fn street_tops() -> &'static [([f32; 4], f32)] {
    static TOPS: std::sync::OnceLock<Vec<([f32; 4], f32)>> = std::sync::OnceLock::new();
    TOPS.get_or_init(|| {
        let street = rainforge_runtime::scene::build(&rainforge_runtime::SceneOptions::default());
        let mut tops = Vec::new();
        for s in &street.surfaces {
            for t in s.triangles() {
                if t[0].normal[1] > 0.9 {
                    let xs = t.iter().map(|v| v.position[0]);
                    let zs = t.iter().map(|v| v.position[2]);
                    let (x0, x1) = (
                        xs.clone().fold(f32::MAX, f32::min),
                        xs.fold(f32::MIN, f32::max),
                    );
                    let (z0, z1) = (
                        zs.clone().fold(f32::MAX, f32::min),
                        zs.fold(f32::MIN, f32::max),
                    );
                    tops.push(([x0, x1, z0, z1], t[0].position[1]));
                }
            }
        }
        tops
    })
}

/// The top of what is under (x, z): the street's surfaces (its geometry,
/// not a copy of it), the ground at 0 and the cars.
pub(crate) fn surface_top(x: f32, z: f32, cars: &[rainforge_runtime::traffic::CarState]) -> f32 {
    let mut top: f32 = 0.0;
    for ([x0, x1, z0, z1], y) in street_tops() {
        if x >= *x0 && x <= *x1 && z >= *z0 && z <= *z1 {
            top = top.max(*y);
        }
    }
    for c in cars {
        let (dx, dz) = ((x - c.position.x).abs(), (z - c.position.z).abs());
        if dx < 0.9 && dz < 2.2 {
            top = top.max(if dx < 0.8 && dz < 1.05 { 1.45 } else { 0.95 });
        }
    }
    top
}

#[test]
fn splashes_start_where_drops_land_on_the_road_and_cars_not_in_the_air_or_under_cars() {
    let _g = lock();
    let p = library::get("heavy-rain").unwrap();
    let fx = effects(&["rain", "splash"]);
    // parked cars, and a camera behind the first: the rain falls on it
    let r = renderer(&p, true, 0.0, &fx);
    let probe = state_of(&p, 25.0, 300.0);
    let cars = r.cars_of(&probe);
    let car = cars[0].position;
    let at = |t: f32| {
        let mut s = state_of(&p, 25.0, t);
        s.camera.position = car + glam::Vec3::new(0.0, 1.6, -5.0);
        s.camera.target = car + glam::Vec3::new(0.0, 0.8, 0.0);
        s
    };
    run_frames(&r, &at, 300.0, 8);
    let index = r.effect_names().iter().position(|n| n == "splash").unwrap();
    let splashes: Vec<_> = r
        .effect_particles(gpu(), index)
        .unwrap()
        .into_iter()
        .filter(|q| q.alive != 0)
        .collect();
    assert!(splashes.len() > 1000, "{} splashes", splashes.len());
    let (mut on_cars, mut on_ground) = (0, 0);
    for q in &splashes {
        let [x, y, z] = q.position;
        // the surfaces within a droplet's flight (35 cm: 1.1 m/s for 0.3 s)
        // of where it is: near an edge (a roof's, a kerb's) it may be over
        // either side
        let steps = [-0.35f32, -0.175, 0.0, 0.175, 0.35];
        let near: Vec<f32> = steps
            .iter()
            .flat_map(|dx| steps.map(|dz| surface_top(x + dx, z + dz, &cars)))
            .collect();
        let (lo, hi) = near
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &t| (a.min(t), b.max(t)));
        let top = surface_top(x, z, &cars);
        // a crown rises a few centimetres; a droplet falling back ends at
        // the step after it passes the surface (at most 8 cm in)
        assert!(
            y >= lo - 0.08 && y <= hi + 0.15,
            "a splash at {:?} over surfaces at {lo} .. {hi}",
            q.position
        );
        if q.age < 1.5 / 30.0 {
            // one step after its birth on the surface, on its way up
            assert!(
                y >= lo && y <= hi + 0.08,
                "a new splash at {:?} over surfaces at {lo} .. {hi}",
                q.position
            );
        }
        if top > 0.5 {
            on_cars += 1;
        } else {
            on_ground += 1;
        }
    }
    assert!(
        on_cars > 50 && on_ground > 500,
        "{on_cars} on cars, {on_ground} on the ground"
    );
}

/// Pixels of `on` brighter than `off` by more than 2 levels, and the sum of
/// the difference (levels).
fn added_light(on: &image::RgbaImage, off: &image::RgbaImage) -> (usize, f64) {
    let luma =
        |p: &image::Rgba<u8>| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
    let mut count = 0;
    let mut sum = 0.0;
    for (a, b) in on.pixels().zip(off.pixels()) {
        let d = luma(a) - luma(b);
        if d > 2.0 {
            count += 1;
        }
        sum += d.max(0.0);
    }
    (count, sum)
}

#[test]
fn glows_around_the_lamps_grow_with_the_rain_and_vanish_in_clear_air() {
    let _g = lock();
    let p = library::get("wet-night-road").unwrap();
    let fx = effects(&["glow"]);
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let scene = scene::build(&SceneOptions {
        seed: 1,
        cars: false,
        ..SceneOptions::default()
    });
    let mut r = Renderer::new(gpu(), &m, &scene, 160, 90).unwrap();
    r.set_effects(gpu(), &fx).unwrap();
    let strength = |v: f32| BTreeMap::from([("strength".to_string(), Value::F32(v))]);
    let mut figures = Vec::new();
    for rate in [0.0f32, 5.0, 25.0] {
        let s = state_of(&p, rate, 3600.0);
        r.set_effect_parameters(gpu(), "glow", &strength(1.0));
        r.render(gpu(), &s).unwrap();
        let on = r.read_rgba(gpu()).unwrap();
        assert!(stats(&r, "glow").live > 3, "a glow per lit lamp");
        r.set_effect_parameters(gpu(), "glow", &strength(0.0));
        r.render(gpu(), &s).unwrap();
        let off = r.read_rgba(gpu()).unwrap();
        figures.push((rate, added_light(&on, &off)));
    }
    let [(_, clear), (_, moderate), (_, heavy)] = figures[..] else {
        unreachable!()
    };
    assert_eq!(clear.0, 0, "glows in clear air: {figures:?}");
    assert!(clear.1 < 1.0, "glows in clear air: {figures:?}");
    assert!(moderate.0 > 30, "no glow at 5 mm/h: {figures:?}");
    assert!(
        heavy.0 > moderate.0 && heavy.1 > 1.5 * moderate.1,
        "glows must grow with the rain: {figures:?}"
    );
}

/// A built-in effect with its output drawn at `resolution` (full, half,
/// quarter).
fn at_resolution(name: &str, resolution: &str) -> EffectModule {
    let mut g = rainforge_presets::effects::builtin(name).unwrap();
    let out = g
        .nodes
        .iter_mut()
        .find(|n| n.kind == "effect.output")
        .unwrap();
    out.settings.insert(
        "resolution".into(),
        rainforge_graph::Setting::Text(resolution.into()),
    );
    let c = rainforge_codegen::compile(&g).unwrap();
    EffectModule {
        name: name.into(),
        wgsl: c.wgsl,
        interface: c.interface,
        parameters: BTreeMap::new(),
    }
}

#[test]
fn soft_particles_at_half_resolution_match_full_resolution_away_from_depth_edges() {
    let _g = lock();
    let p = library::get("wet-night-road").unwrap();
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let scene = scene::build(&SceneOptions {
        seed: 1,
        cars: false,
        ..SceneOptions::default()
    });
    let (w, h) = (320u32, 180u32);
    let s = state_of(&p, 25.0, 3600.0);
    // the glows' halos: large soft blobs, what half resolution is for
    let frame = |fx: &[EffectModule]| {
        let mut r = Renderer::new(gpu(), &m, &scene, w, h).unwrap();
        r.set_labels(gpu(), true).unwrap();
        r.set_effects(gpu(), fx).unwrap();
        r.render(gpu(), &s).unwrap();
        (r.read_hdr(gpu()).unwrap(), r.read_labels(gpu()).unwrap())
    };
    let (off, labels) = frame(&[]);
    let (full, full_labels) = frame(&[at_resolution("glow", "full")]);
    let (half, half_labels) = frame(&[at_resolution("glow", "half")]);
    // the labels see the glows drawn at half resolution as they see them
    // at full: the pixels where they add a tenth of the light or more
    let lit = |l: &rainforge_runtime::dataset::FrameLabels| {
        l.effects.iter().filter(|e| e[2] > 0.1).count() as f64
    };
    let (lit_full, lit_half) = (lit(&full_labels), lit(&half_labels));
    assert!(
        lit_full > 100.0 && (lit_half / lit_full - 1.0).abs() < 0.15,
        "the labels see glows over {lit_half} pixels at half resolution, {lit_full} at full"
    );
    // two effects at half resolution share its target and its one
    // composite: the second draws over the first, which it keeps
    let mut second = at_resolution("glow", "half");
    second.name = "glow again".into();
    let (twice, _) = frame(&[at_resolution("glow", "half"), second]);
    // and a frame without labels is the same frame (one effect: composited
    // at once or after the last, the same)
    let unlabelled = {
        let mut r = Renderer::new(gpu(), &m, &scene, w, h).unwrap();
        r.set_effects(gpu(), &[at_resolution("glow", "half")])
            .unwrap();
        r.render(gpu(), &s).unwrap();
        r.read_hdr(gpu()).unwrap()
    };
    assert!(
        unlabelled == half,
        "the frame with labels differs from the frame without them"
    );
    let added = |img: &[[f32; 4]]| -> f64 {
        img.iter()
            .zip(&off)
            .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]) as f64).sum::<f64>())
            .sum()
    };
    let (one, two) = (added(&half), added(&twice));
    assert!(
        one > 1.0 && (two / one - 2.0).abs() < 0.05,
        "two glows at half resolution add {two:.2}, one adds {one:.2}"
    );
    assert_eq!(
        rainforge_presets::effects::builtin("glow")
            .map(|g| rainforge_codegen::compile(&g).unwrap().interface)
            .unwrap()
            .effect
            .unwrap()
            .resolution,
        2,
        "a soft output is drawn at half resolution by default"
    );
    // away from depth edges: the view depth varies by under 3 % within 3
    // pixels (a half-resolution pixel and its neighbours)
    let near = rainforge_runtime::scene::NEAR_M;
    let far = rainforge_runtime::scene::FAR_M;
    let z = |i: usize| {
        let d = labels.values[i][0];
        near * far / (far - d * (far - near))
    };
    let (mut sum_full, mut sum_half, mut diff, mut size, mut kept) =
        ([0.0f64; 3], [0.0f64; 3], 0.0, 0.0, 0usize);
    for y in 3..h - 3 {
        for x in 3..w - 3 {
            let i = (y * w + x) as usize;
            let edge = (-3i32..=3).any(|dy| {
                (-3i32..=3).any(|dx| {
                    let j = ((y as i32 + dy) as u32 * w + (x as i32 + dx) as u32) as usize;
                    (z(j) - z(i)).abs() > 0.03 * z(i)
                })
            });
            if edge {
                continue;
            }
            kept += 1;
            for c in 0..3 {
                let a = (full[i][c] - off[i][c]) as f64;
                let b = (half[i][c] - off[i][c]) as f64;
                sum_full[c] += a;
                sum_half[c] += b;
                diff += (a - b).abs();
                size += a.abs();
            }
        }
    }
    eprintln!(
        "glows at full resolution add {sum_full:.2?}, at half {sum_half:.2?} over {kept} pixels; per pixel they differ by {:.3} of what they add",
        diff / size.max(1e-9)
    );
    assert!(
        kept > (w * h / 5) as usize,
        "{kept} pixels away from depth edges"
    );
    assert!(
        sum_full.iter().all(|v| *v > 1.0),
        "no glow to compare: {sum_full:?}"
    );
    for c in 0..3 {
        assert!(
            (sum_half[c] - sum_full[c]).abs() <= 0.05 * sum_full[c],
            "channel {c}: half resolution adds {:.3}, full {:.3}",
            sum_half[c],
            sum_full[c]
        );
    }
    assert!(
        diff <= 0.15 * size,
        "half resolution differs from full by {:.3} of the light the glows add, per pixel",
        diff / size
    );
}

#[test]
fn the_night_road_with_every_effect_renders_the_same_frame_twice() {
    let _g = lock();
    let p = library::get("wet-night-road").unwrap();
    let fx = effects_of_preset(&p, Path::new(".")).unwrap();
    let images: Vec<_> = (0..2)
        .map(|_| {
            let r = renderer(&p, true, 90.0, &fx);
            let at = |t: f32| state_of(&p, 10.0, t);
            run_frames(&r, &at, 3612.0, 3);
            (r.read_rgba(gpu()).unwrap(), r.effect_stats(gpu()).unwrap())
        })
        .collect();
    assert_eq!(images[0].1.len(), 5);
    assert!(
        images[0].0 == images[1].0,
        "two renders of one frame differ"
    );
    let live = |i: usize| {
        images[i]
            .1
            .iter()
            .map(|(n, s)| (n.clone(), s.live))
            .collect::<Vec<_>>()
    };
    assert_eq!(live(0), live(1));
}

#[test]
fn every_built_in_effect_matches_its_golden_wgsl() {
    for (name, text) in rainforge_presets::effects::BUILTIN {
        let graph = rainforge_graph::Graph::from_ron(text).unwrap();
        let compiled = rainforge_codegen::compile(&graph).unwrap();
        if *name != "rain" {
            // the rain's snapshots are its own test's
            insta::assert_snapshot!(format!("wgsl_effect_{name}"), compiled.wgsl);
            insta::assert_snapshot!(
                format!("interface_effect_{name}"),
                compiled.interface.to_ron()
            );
        }
        assert!(
            crate::conformance::spec_problems(&compiled.wgsl).is_empty(),
            "{name}"
        );
        // the same graph, the same bytes
        let again = rainforge_graph::Graph::from_ron(&graph.to_ron()).unwrap();
        assert_eq!(
            rainforge_codegen::compile(&again).unwrap().wgsl,
            compiled.wgsl,
            "{name}"
        );
    }
}

#[test]
fn render_reports_splashes_spray_and_glows_and_takes_the_car_speed() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let frame = |kmh: &str| {
        let out = dir.path().join(kmh);
        let r = run(&[
            "render",
            "wet-night-road",
            "--size",
            "64x36",
            "--car-speed",
            kmh,
            "--time",
            "3612",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.err);
        crate::json_file(&out.join("frame_0000.json"))
    };
    let fast = frame("90");
    let slow = frame("20");
    for name in ["rain", "splash", "spray", "spray_mist", "glow"] {
        let e = &fast["effects"][name];
        assert!(e["live"].as_u64().unwrap() > 0, "{name}: {e}");
        assert!(e["spawned_per_s"].as_f64().unwrap() > 0.0, "{name}: {e}");
    }
    assert!(fast["cars"][0]["speed_kmh"].as_f64().unwrap() == 90.0);
    assert_eq!(slow["effects"]["spray"]["live"], 0);
    assert_eq!(slow["effects"]["spray_mist"]["live"], 0);
    let d = &fast["derived"];
    let flux = d["drop_flux_m2_s"]["value"].as_f64().unwrap();
    let fraction = d["splash_probability"]["value"].as_f64().unwrap();
    let splash_rate = d["splash_rate_m2_s"]["value"].as_f64().unwrap();
    assert!(flux > 0.0 && (splash_rate - flux * fraction).abs() < 1e-6 * splash_rate);
    // a negative speed is refused before anything is written
    let out = dir.path().join("bad");
    let r = run(&[
        "render",
        "wet-night-road",
        "--car-speed",
        "-5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.err);
    assert!(!out.exists());
}

#[test]
fn tyres_in_a_puddle_throw_bow_and_side_waves_and_on_a_film_only_tread_pickup() {
    let _g = lock();
    let fx = effects(&["spray"]);
    let heavy = library::get("heavy-rain").unwrap();
    // the same wet road, without puddles and all puddle (water depth 1)
    let road = |water: &str| {
        Preset {
        graph: rainforge_graph::Graph::from_ron(&format!(
            r#"(format_version: 1, nodes: [(id: 1, kind: "output.material", inputs: {{"base_color": Vec3((0.1, 0.1, 0.1)){water}}})])"#
        ))
        .unwrap(),
        ..heavy.clone()
    }
    };
    for (puddles, p) in [
        (false, road("")),
        (true, road(r#", "water_depth": F32(1.0)"#)),
    ] {
        let r = renderer(&p, true, 90.0, &fx);
        let at = |t: f32| state_of(&p, 10.0, t);
        let s = run_frames(&r, &at, 600.0, 4);
        // drops one step old: tread pickup leaves the top of the tyre
        // (0.53 m up), the waves its foot (3 cm up)
        let young: Vec<_> = r
            .effect_particles(gpu(), 0)
            .unwrap()
            .into_iter()
            .filter(|q| q.alive != 0 && q.age < 1.5 / 30.0)
            .collect();
        let waves = young.iter().filter(|q| q.position[1] < 0.3).count() as f64;
        let n = young.len() as f64;
        assert!(n > 500.0, "{n} new spray drops");
        let depth =
            s.texture_water_mm + s.water_film_mm + if puddles { s.puddle_depth_mm } else { 0.0 };
        let [_, _, tread, wave] =
            rainforge_graph::rain::spray_water(25.0, 0.205, depth, 0.3, 1.0, 48.0, 64.0);
        let share = (wave / (tread + wave)) as f64;
        if puddles {
            assert!(share > 0.8, "{depth} mm: {share}");
        } else {
            assert_eq!(share, 0.0, "{depth} mm of water is all tread pickup");
        }
        assert!(
            (waves / n - share).abs() < 0.05,
            "puddles {puddles}: {waves} of {n} new drops from the waves, Flintsch's share {share}"
        );
    }
}
