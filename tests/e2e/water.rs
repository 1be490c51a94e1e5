//! Dynamic water end to end: the wave-equation grids on the GPU (bounded,
//! damped, refused when unstable), the rain's impacts at the weather's flux,
//! the wheels' wakes, the fixed step (30 and 60 fps agree), puddles that
//! move under rain while the rest of the road stays still, determinism, and
//! the command line.

use crate::cli::{files_in, run};
use crate::render::{gpu, lock};
use rainforge_presets::water::WaterSim;
use rainforge_presets::{Preset, library};
use rainforge_runtime::passes::effects::EffectModule;
use rainforge_runtime::passes::water::{RIPPLES, WAVES};
use rainforge_runtime::preset::{effects_of_preset, frame_state, material_of_preset, weather_at};
use rainforge_runtime::resources::landings::ripple_window;
use rainforge_runtime::traffic::Traffic;
use rainforge_runtime::{CameraPreset, FrameState, Renderer, SceneOptions, scene};
use std::path::Path;

fn renderer_of(preset: &Preset, cars: bool, water: &WaterSim, w: u32, h: u32) -> Renderer {
    let m = material_of_preset(preset, Path::new(".")).unwrap();
    let scene = scene::build(&SceneOptions {
        seed: 1,
        cars,
        traffic: Traffic {
            speed_kmh: 60.0,
            ..Traffic::default()
        },
    });
    let mut r = Renderer::new(gpu(), &m, &scene, w, h).unwrap();
    r.set_water(gpu(), water, 5).unwrap();
    r
}

/// The preset's state raining at `rain_rate` for an hour, `time` s into the
/// frame sequence.
fn state_at(p: &Preset, rain_rate: f32, time: f32) -> FrameState {
    let mut weather = p.weather.clone();
    weather.rain_rate = rain_rate;
    weather.stopped_after = None;
    let (w, d) = weather_at(&weather, 3600.0);
    let mut s = frame_state(&w, &d, CameraPreset::Driver, false);
    s.time = time;
    // every drop a particle: the drawn drops over the ripple tile ahead
    // (layered, only the nearest are drawn; the ripples take the rest of
    // the flux from their own seeded drops)
    s.full_rain_detail = true;
    s
}

/// A material that samples the ripples only (the noise puddle example).
fn ripple_preset() -> Preset {
    let (_, graph) = crate::examples()
        .into_iter()
        .find(|(n, _)| n == "noise_puddle_map")
        .unwrap();
    let mut p = library::get("deep-puddles").unwrap();
    p.graph = graph;
    p.parameters.clear();
    p
}

/// The built-in rain effect, its drops' landings striking the ripples or
/// not.
fn rain_effect(landings: bool) -> Vec<EffectModule> {
    let p = library::get("heavy-rain").unwrap();
    let mut fx: Vec<EffectModule> = effects_of_preset(&p, Path::new("."))
        .unwrap()
        .into_iter()
        .filter(|e| e.name == "rain")
        .collect();
    assert_eq!(fx.len(), 1);
    let interface = fx[0].interface.effect.as_mut().unwrap();
    assert!(
        interface.landings,
        "the built-in rain's drops strike the ripples"
    );
    interface.landings = landings;
    fx
}

fn energy(z: &[f32]) -> f64 {
    z.iter().map(|&v| v as f64 * v as f64).sum()
}

#[test]
fn the_ripple_grid_stays_bounded_and_decays_with_damping_over_10000_steps() {
    let _g = lock();
    let p = ripple_preset();
    for damping in [0.95f32, 1.0] {
        // a coarse tile near the stability limit: c = (1.2 / 60 / 0.03125)^2
        // = 0.41
        let mut water = WaterSim::default();
        water.ripples.damping = damping;
        water.ripples.grid = 64;
        water.ripples.speed_m_s = 1.2;
        assert!((water.ripples.courant(60) - 0.41).abs() < 0.01);
        let r = renderer_of(&p, false, &water, 32, 18);
        // a second of rain, then none: the rings must fade (or, undamped,
        // neither grow nor blow up) over 10,000 steps at 60 a second
        let mut s = state_at(&p, 10.0, 1.0);
        r.render(gpu(), &s).unwrap();
        let (z0, n) = r.water().heights(gpu(), RIPPLES).unwrap();
        assert_eq!(n, 64);
        let e0 = energy(&z0);
        assert!(e0 > 1.0, "the rain struck the grid: energy {e0}");
        s.drop_flux_m2_s = 0.0;
        s.weather.rain_rate = 0.0;
        let mut last = e0;
        let mut steps = 0u64;
        let mut t = 1.0f32;
        while steps < 10_000 {
            t += 5.0;
            s.time = t;
            r.render(gpu(), &s).unwrap();
            let (z, _) = r.water().heights(gpu(), RIPPLES).unwrap();
            assert!(z.iter().all(|v| v.is_finite()), "blew up at {t} s");
            let e = energy(&z);
            if damping < 1.0 {
                // (down to where f32 rounding is all that is left)
                assert!(
                    e <= last * 1.0001 || e < e0 * 1e-12,
                    "energy grew from {last} to {e} at {t} s"
                );
            } else {
                assert!(
                    e <= e0 * 2.0,
                    "undamped energy grew from {e0} to {e} at {t} s"
                );
                assert!(
                    e >= e0 * 0.05,
                    "undamped energy fell from {e0} to {e} at {t} s"
                );
            }
            last = e;
            steps = r.simulation_stats(gpu()).unwrap()[0].1.steps;
        }
        if damping < 1.0 {
            assert!(last < e0 * 1e-6, "damped energy {e0} -> {last}");
        }
    }
}

#[test]
fn unstable_or_malformed_water_settings_are_refused_naming_the_field() {
    let _g = lock();
    let p = ripple_preset();
    let mut bad = WaterSim::default();
    bad.ripples.speed_m_s = 3.0;
    let r = renderer_of(&p, false, &WaterSim::default(), 32, 18);
    let mut r = r;
    let e = r.set_water(gpu(), &bad, 0).unwrap_err().to_string();
    assert!(
        e.contains("water.ripples.speed_m_s") && e.contains("unstable"),
        "{e}"
    );

    let dir = tempfile::tempdir().unwrap();
    let base = library::get("deep-puddles").unwrap().to_ron();
    let cases = [
        (
            "speed_m_s: 0.26",
            "speed_m_s: 3.0",
            "water.ripples.speed_m_s",
        ),
        ("grid: 256", "grid: 300", "water.ripples.grid"),
        ("grid: 512", "grid: 8192", "water.waves.grid"),
        ("damping: 0.985", "damping: 0.0", "water.waves.damping"),
        ("damping: 0.95", "damping: 1.5", "water.ripples.damping"),
    ];
    // the preset with its water written out (a value off its default, put
    // back), then one value broken
    let mut with_water = rainforge_presets::preset::Preset::from_ron(&base)
        .unwrap()
        .preset;
    with_water.water.step_hz = 61;
    let written = with_water.to_ron().replace("step_hz: 61", "step_hz: 60");
    for (i, (from, to, field)) in cases.iter().enumerate() {
        assert!(written.contains(from), "{from} in {written}");
        let broken = written.replacen(from, to, 1);
        let file = dir.path().join(format!("bad{i}.ron"));
        std::fs::write(&file, broken).unwrap();
        let out = dir.path().join(format!("out{i}"));
        let res = run(&[
            "render",
            file.to_str().unwrap(),
            "--size",
            "32x18",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(res.code, 1, "{field}: {}", res.err);
        assert!(res.err.contains(field), "{field}: {}", res.err);
        assert!(!out.exists(), "{field}: nothing is written");
    }
}

#[test]
fn impacts_per_second_follow_the_drop_flux_over_the_tile() {
    let _g = lock();
    let p = ripple_preset();
    // seeded drops alone, and with the rain effect's drops landing on the
    // tile in place of as many seeded ones: the flux either way
    for drawn in [false, true] {
        let mut r = renderer_of(&p, false, &WaterSim::default(), 32, 18);
        if drawn {
            r.set_effects(gpu(), &rain_effect(true)).unwrap();
        }
        for (k, rate) in [2.0f32, 10.0, 25.0, 0.0].into_iter().enumerate() {
            // each rate starts the water again (a frame 20 s after the
            // last), then one frame 1/30 s on
            let s = state_at(&p, rate, 20.0 * (k as f32 + 1.0));
            r.render(gpu(), &s).unwrap();
            let s = state_at(&p, rate, 20.0 * (k as f32 + 1.0) + 1.0 / 30.0);
            r.render(gpu(), &s).unwrap();
            let stats = r.simulation_stats(gpu()).unwrap();
            let (name, ripples) = stats[0];
            assert_eq!(name, RIPPLES);
            assert_eq!(ripples.grid, [256, 256]);
            let expected = s.drop_flux_m2_s as f64 * 4.0;
            let what = format!("{rate} mm/h, drawn drops {drawn}");
            if rate == 0.0 {
                assert_eq!(s.drop_flux_m2_s, 0.0);
                assert_eq!(ripples.impacts_per_s, 0.0, "{what}");
                assert_eq!(ripples.landings_per_s, 0.0, "{what}");
            } else {
                assert!(expected > 100.0, "{what}: flux {}", s.drop_flux_m2_s);
                let got = ripples.impacts_per_s as f64;
                assert!(
                    (got - expected).abs() / expected < 0.10,
                    "{what}: {got} impacts/s, flux x area {expected}"
                );
                let landed = ripples.landings_per_s as f64;
                if drawn {
                    // the drawn sizes (0.5 mm and up) are a good part of
                    // the flux, near the camera at their true density
                    assert!(
                        landed > 0.1 * expected && landed < expected,
                        "{what}: {landed} landings/s of {expected}"
                    );
                } else {
                    assert_eq!(landed, 0.0, "{what}");
                }
            }
        }
    }
}

#[test]
fn the_rain_effects_drops_ring_the_ripples_where_they_land() {
    let _g = lock();
    let p = ripple_preset();
    let last_frame = state_at(&p, 2.0, 20.0 + 1.0 / 30.0);
    let run = |landings: bool| {
        let mut r = renderer_of(&p, false, &WaterSim::default(), 32, 18);
        r.set_effects(gpu(), &rain_effect(landings)).unwrap();
        r.render(gpu(), &state_at(&p, 2.0, 20.0)).unwrap();
        r.render(gpu(), &last_frame).unwrap();
        r
    };
    let on = run(true);
    let off = run(false);
    assert!(off.water().landings(gpu()).unwrap().is_empty());
    let last = on.water().last_step();
    assert_eq!(last, off.water().last_step());
    let landings = on.water().landings(gpu()).unwrap();
    let fresh: Vec<_> = landings.iter().filter(|l| l.step == last).collect();
    assert!(
        fresh.len() >= 5,
        "{} of {} landings in the last step",
        fresh.len(),
        landings.len()
    );
    let (z_on, n) = on.water().heights(gpu(), RIPPLES).unwrap();
    let (z_off, _) = off.water().heights(gpu(), RIPPLES).unwrap();
    let n = n as i64;
    // the difference of the two grids: the drawn drops' rings less those
    // of the seeded drops they stand in for; each drop that just landed
    // has its crater under it
    let at = |z: &[f32], x: i64, y: i64| z[(y.rem_euclid(n) * n + x.rem_euclid(n)) as usize];
    let mut craters = 0;
    // the square of the tile ahead of the camera that the drops strike
    let window = ripple_window(&last_frame.camera, 2.0);
    let cam = last_frame.camera;
    let mut along = cam.target - cam.position;
    along.y = 0.0;
    let ahead = cam.position + 3.0 * along.normalize();
    for k in [0, 1] {
        let a = [ahead.x, ahead.z][k];
        assert!(
            window[k] <= a && a < window[k] + 2.0 && window[k] % 2.0 == 0.0,
            "{window:?}"
        );
    }
    for l in &fresh {
        // where it landed, on the tile's grid
        for k in [0, 1] {
            let p = l.position[k];
            assert!(
                window[k] <= p && p < window[k] + 2.0,
                "{l:?} outside the square at {window:?}"
            );
            let cell = (p / 2.0).rem_euclid(1.0) * n as f32;
            assert!(
                (cell - l.cell[k]).abs() < 1e-2,
                "{l:?}: cell {k} should be {cell}"
            );
        }
        assert!(l.push_mm > 0.0 && l.radius_cells >= 1.6, "{l:?}");
        let (cx, cy) = (l.cell[0].floor() as i64, l.cell[1].floor() as i64);
        let deepest = (-1..=1)
            .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
            .map(|(dx, dy)| at(&z_on, cx + dx, cy + dy) - at(&z_off, cx + dx, cy + dy))
            .fold(f32::INFINITY, f32::min);
        if deepest < -0.1 * l.push_mm {
            craters += 1;
        }
    }
    assert!(
        craters * 10 >= fresh.len() * 8,
        "{craters} of {} drops that just landed have a crater under them",
        fresh.len()
    );
}

/// A time at which a car's wheel is in the middle of the waves' section,
/// and that wheel's contact and direction of travel.
fn wheel_in_section(r: &Renderer, s: &FrameState) -> (f32, glam::Vec3, glam::Vec3) {
    let (origin, side) = r.water().waves_section(&s.camera);
    for k in 0..2000 {
        let t = 2.0 + k as f32 * 0.05;
        let mut at = *s;
        at.time = t;
        for c in r.cars_of(&at) {
            let w = c.wheels[0];
            let (u, v) = (
                (w.contact.x - origin[0]) / side,
                (w.contact.z - origin[1]) / side,
            );
            if (0.2..0.8).contains(&u) && (0.35..0.65).contains(&v) {
                return (t, w.contact, w.velocity.normalize());
            }
        }
    }
    panic!("no car drives through the waves' section");
}

#[test]
fn a_wheel_leaves_a_wake_behind_it_and_none_ahead_of_it() {
    let _g = lock();
    let p = library::get("deep-puddles").unwrap();
    let r = renderer_of(&p, true, &WaterSim::default(), 32, 18);
    let s0 = state_at(&p, 25.0, 0.0);
    let (t, contact, dir) = wheel_in_section(&r, &s0);
    let mut s = s0;
    s.time = t;
    r.render(gpu(), &s).unwrap();
    let waves = r
        .simulation_stats(gpu())
        .unwrap()
        .into_iter()
        .find(|(n, _)| *n == WAVES)
        .unwrap()
        .1;
    assert!(waves.impacts_per_s > 0.0, "wheels in water: {waves:?}");
    let (z, n) = r.water().heights(gpu(), WAVES).unwrap();
    assert_eq!(n, 512);
    let (origin, side) = r.water().waves_section(&s.camera);
    let h = side / n as f32;
    // energy along the wheel's track, from 0.3 to 3 m behind and ahead
    let (mut behind, mut ahead) = (0.0f64, 0.0f64);
    for j in 0..n {
        for i in 0..n {
            let p = glam::Vec3::new(
                origin[0] + (i as f32 + 0.5) * h,
                0.0,
                origin[1] + (j as f32 + 0.5) * h,
            );
            let d = p - glam::Vec3::new(contact.x, 0.0, contact.z);
            let along = d.dot(dir);
            let across = (d - dir * along).length();
            let e = (z[(j * n + i) as usize] as f64).powi(2);
            if across < 0.6 && (0.3..3.0).contains(&along) {
                ahead += e;
            }
            if across < 0.6 && (0.3..3.0).contains(&-along) {
                behind += e;
            }
        }
    }
    assert!(behind > 1e-4, "a wake behind the wheel: {behind}");
    assert!(
        ahead < behind * 1e-3,
        "nothing ahead: {ahead} vs {behind} behind"
    );
}

#[test]
fn thirty_and_sixty_fps_give_the_same_grids_at_the_same_time() {
    let _g = lock();
    let p = library::get("deep-puddles").unwrap();
    // a second ending as a wheel crosses the waves' section
    let t0 = {
        let r = renderer_of(&p, true, &WaterSim::default(), 32, 18);
        wheel_in_section(&r, &state_at(&p, 25.0, 0.0)).0 - 1.0
    };
    let grids = |fps: f32| {
        let r = renderer_of(&p, true, &WaterSim::default(), 32, 18);
        let frames = fps as u32;
        for k in 0..=frames {
            let s = state_at(&p, 25.0, t0 + k as f32 / fps);
            r.render(gpu(), &s).unwrap();
        }
        let steps = r.simulation_stats(gpu()).unwrap()[0].1.steps;
        (
            r.water().heights(gpu(), RIPPLES).unwrap().0,
            r.water().heights(gpu(), WAVES).unwrap().0,
            steps,
        )
    };
    let (r30, w30, s30) = grids(30.0);
    let (r60, w60, s60) = grids(60.0);
    assert_eq!(s30, s60);
    assert!(energy(&r30) > 0.0 && energy(&w30) > 0.0);
    assert!(r30 == r60, "the ripples differ between 30 and 60 fps");
    assert!(w30 == w60, "the waves differ between 30 and 60 fps");
}

/// The water probe of a preset's material, bound: it reads the textures
/// the GPU samples (the asphalt field's puddle map and height).
fn bound_probe(p: &Preset) -> std::sync::Arc<rainforge_runtime::material::WaterProbe> {
    let m = material_of_preset(p, Path::new(".")).unwrap();
    let (bound, _) = rainforge_runtime::fields::bind(gpu(), &m).unwrap();
    bound
        .water
        .clone()
        .expect("the material writes water depth")
}

/// Pixels of the road (no cars) whose ground point stands in water, grown
/// by `grow` pixels, from the material's water depth on the CPU.
fn water_pixels(p: &Preset, s: &FrameState, w: u32, h: u32, grow: i32) -> (Vec<bool>, Vec<bool>) {
    let probe = bound_probe(p);
    let inv = s.camera.view_proj(w as f32 / h as f32).inverse();
    let mut full = vec![false; (w * h) as usize];
    let mut any = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let ndc = glam::Vec2::new(
                (x as f32 + 0.5) / w as f32 * 2.0 - 1.0,
                1.0 - (y as f32 + 0.5) / h as f32 * 2.0,
            );
            let a = inv.project_point3(ndc.extend(0.0));
            let b = inv.project_point3(ndc.extend(1.0));
            let d = b - a;
            if d.y >= 0.0 {
                continue;
            }
            let g = a + d * (-a.y / d.y);
            if g.x.abs() > rainforge_runtime::scene::ROAD_WIDTH / 2.0 || g.z > 60.0 {
                continue;
            }
            let depth = probe.depth(&s.surface_at(g));
            let i = (y * w + x) as usize;
            full[i] = depth * 25.0 >= 1.0;
            any[i] = depth > 0.0;
        }
    }
    let mut grown = any.clone();
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            if any[(y * w as i32 + x) as usize] {
                for dy in -grow..=grow {
                    for dx in -grow..=grow {
                        let (u, v) = (x + dx, y + dy);
                        if u >= 0 && v >= 0 && u < w as i32 && v < h as i32 {
                            grown[(v * w as i32 + u) as usize] = true;
                        }
                    }
                }
            }
        }
    }
    (full, grown)
}

#[test]
fn puddles_move_under_rain_and_the_road_around_them_stays_still() {
    let _g = lock();
    let p = library::get("deep-puddles").unwrap();
    let (w, h) = (160, 90);
    let r = renderer_of(&p, false, &WaterSim::default(), w, h);
    let mut s = state_at(&p, 25.0, 30.0);
    s.reflections = true;
    r.render(gpu(), &s).unwrap();
    let a = r.read_rgba(gpu()).unwrap();
    s.time += 0.1;
    r.render(gpu(), &s).unwrap();
    let b = r.read_rgba(gpu()).unwrap();
    let (inside, near_water) = water_pixels(&p, &s, w, h, 3);
    let diff = |i: usize| {
        let (pa, pb) = (a.as_raw(), b.as_raw());
        (0..3)
            .map(|c| (pa[4 * i + c] as i32 - pb[4 * i + c] as i32).abs())
            .max()
            .unwrap()
    };
    let n_in = inside.iter().filter(|&&v| v).count();
    assert!(n_in > 200, "the view shows puddles: {n_in} pixels");
    let moved = (0..inside.len())
        .filter(|&i| inside[i] && diff(i) > 0)
        .count();
    assert!(
        moved * 3 > n_in,
        "the puddles move: {moved} of {n_in} puddle pixels changed in 0.1 s"
    );
    let still: Vec<usize> = (0..inside.len()).filter(|&i| !near_water[i]).collect();
    assert!(still.len() > 1000);
    let changed = still.iter().filter(|&&i| diff(i) > 0).count();
    assert_eq!(
        changed,
        0,
        "{changed} of {} pixels away from water changed",
        still.len()
    );
}

#[test]
fn the_same_frame_renders_the_same_image_and_grids_twice() {
    let _g = lock();
    let p = library::get("deep-puddles").unwrap();
    let once = || {
        let r = renderer_of(&p, true, &WaterSim::default(), 96, 54);
        let s = state_at(&p, 25.0, 12.5);
        r.render(gpu(), &s).unwrap();
        (
            r.read_rgba(gpu()).unwrap().into_raw(),
            r.water().heights(gpu(), WAVES).unwrap().0,
        )
    };
    let (a, wa) = once();
    let (b, wb) = once();
    assert!(a == b, "the image differs");
    assert!(wa == wb, "the waves differ");
    // and the simulations change the image
    let r = renderer_of(&p, true, &WaterSim::default(), 96, 54);
    let mut s = state_at(&p, 25.0, 12.5);
    s.simulation = false;
    r.render(gpu(), &s).unwrap();
    assert!(r.read_rgba(gpu()).unwrap().into_raw() != a);
    assert!(r.simulation_stats(gpu()).unwrap().is_empty());
}

/// `render deep-puddles` at 64x36 without effects into `out`, with `extra`
/// flags; its frame metadata.
fn render_puddles(out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "render",
        "deep-puddles",
        "--size",
        "64x36",
        "--no-effects",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let res = run(&args);
    assert_eq!(res.code, 0, "{}", res.err);
    crate::json_file(&out.join("frame_0000.json"))
}

#[test]
fn render_reports_the_simulations_and_turns_them_off() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let meta = render_puddles(&dir.path().join("on"), &[]);
    let sims = meta["simulations"].as_object().unwrap();
    let ripples = sims
        .iter()
        .find(|(n, _)| n.contains("ripple"))
        .expect("a ripple simulation")
        .1;
    assert_eq!(ripples["grid"], serde_json::json!([256, 256]));
    let flux = meta["derived"]["drop_flux_m2_s"]["value"].as_f64().unwrap();
    let got = ripples["impacts_per_s"].as_f64().unwrap();
    assert!(
        (got - flux * 4.0).abs() < flux * 0.4,
        "{got} vs {}",
        flux * 4.0
    );
    assert_eq!(sims[WAVES]["grid"], serde_json::json!([512, 512]));
    let off = dir.path().join("off");
    let meta = render_puddles(&off, &["--no-simulation"]);
    assert!(meta["simulations"].as_object().unwrap().is_empty());
    assert_eq!(files_in(&off).len(), 2);
}

/// The water probe (the wheels' and the waves' water on the CPU) reads the
/// graph's parameters at their values: the puddles' `puddle_intensity`
/// fills or empties them.
#[test]
fn the_water_probe_reads_the_graphs_parameters_at_their_values() {
    let p = library::get("deep-puddles").unwrap();
    let s = state_at(&p, 25.0, 0.0);
    let wet = |intensity: f32| {
        let mut q = p.clone();
        q.parameters.insert(
            "puddle_intensity".into(),
            rainforge_graph::Value::F32(intensity),
        );
        let probe = bound_probe(&q);
        // the share of 2,000 points across the road with standing water
        (0..2000)
            .filter(|&i| {
                let x = -3.4 + 6.8 * (i % 40) as f32 / 39.0;
                let z = 2.0 + (i / 40) as f32 * 0.5;
                probe.depth(&s.surface_at(glam::Vec3::new(x, 0.0, z))) > 0.0
            })
            .count()
    };
    let (none, some, more) = (wet(0.0), wet(0.75), wet(1.5));
    assert_eq!(none, 0);
    assert!(some > 100 && more > some, "{none} {some} {more}");
}

#[test]
fn a_continuous_frame_carries_the_water_and_the_effects_on_a_step_instead_of_starting_again() {
    let _g = lock();
    let p = library::get("deep-puddles").unwrap();
    let mut r = renderer_of(&p, true, &WaterSim::default(), 32, 18);
    r.set_effects(gpu(), &rain_effect(true)).unwrap();
    let steps = |r: &Renderer| {
        let water: Vec<u64> = r
            .simulation_stats(gpu())
            .unwrap()
            .iter()
            .map(|(_, s)| s.steps)
            .collect();
        let rain = r.effect_stats(gpu()).unwrap()[0].1.steps;
        (water, rain)
    };
    let at = |t: f32, continuous: bool| {
        let mut s = state_at(&p, 10.0, t);
        s.continuous = continuous;
        s
    };
    r.render(gpu(), &at(100.0, false)).unwrap();
    let (water0, rain0) = steps(&r);
    assert!(
        water0.len() == 2 && water0.iter().all(|&n| n >= 59),
        "{water0:?}"
    );
    // a minute on, continuous: one more step of each, nothing started again
    r.render(gpu(), &at(160.0, true)).unwrap();
    let (water1, rain1) = steps(&r);
    assert_eq!(
        water1,
        water0.iter().map(|n| n + 1).collect::<Vec<_>>(),
        "{water0:?}"
    );
    assert_eq!(rain1, rain0 + 1);
    // and a frame a step on runs that step only
    r.render(gpu(), &at(160.0 + 1.0 / 30.0, true)).unwrap();
    let (water2, rain2) = steps(&r);
    assert_eq!(water2, water1.iter().map(|n| n + 1).collect::<Vec<_>>());
    assert_eq!(rain2, rain1 + 1);
    // the same jump of a render starts them again at the frame: its prewarm
    r.render(gpu(), &at(220.0, false)).unwrap();
    let (water3, rain3) = steps(&r);
    assert_eq!(water3, water0, "a render's state at a time is its own");
    assert_eq!(rain3, rain0);
    // continuous or not, a clock going back starts again too
    r.render(gpu(), &at(200.0, true)).unwrap();
    assert_eq!(steps(&r).0, water0);
}
