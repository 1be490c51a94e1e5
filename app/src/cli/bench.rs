//! `rainforge bench`: frame times of the road scene, and of the editor's
//! UI.

use super::common::*;
use clap::Args;
use rainforge_presets::{Preset, library};
use rainforge_runtime::preset::{effects_of_preset, frame_at, material_of_preset};
use rainforge_runtime::{CameraPreset, Gpu, Renderer, SceneOptions, scene};
use std::path::Path;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1920x1080", value_parser = super::flags::size)]
    size: (u32, u32),
    /// Frames measured per scene (the median is reported).
    #[arg(long, default_value_t = 15)]
    frames: u32,
    /// Measure the editor's UI frame time on a graph of this many nodes
    /// instead (headless: layout and tessellation of a 1400x860 window),
    /// with the preview paused and running.
    #[arg(long, value_name = "NODES")]
    editor: Option<usize>,
    /// Print the figures as JSON: adapter, size, and per scene its stable id,
    /// preset, median ms, ratio to the trivial pass and ms per pass.
    #[arg(long)]
    json: bool,
    /// Triangles of the generated scene `scene-1m` measures (in 500 meshes
    /// of 50 materials, beside the street), written as glTF and imported.
    #[arg(long, value_name = "N", default_value_t = 1_000_000)]
    scene_triangles: usize,
    /// Also measure this scene (.gltf, .glb or a .ron binding), drawn with
    /// deep-puddles from its first camera: the row `scene`.
    #[arg(long, value_name = "FILE")]
    scene: Option<std::path::PathBuf>,
    /// Measure only these groups of rows (besides the trivial pass), comma
    /// separated: scenes, scene-1m, water, dataset, effects, update, bake.
    #[arg(long, value_delimiter = ',', value_enum, value_name = "GROUPS")]
    only: Vec<Group>,
    /// Samples a pixel of the reference row at 320x180 (the group
    /// `reference`); its time to 256 samples is measured where this is at
    /// least 256, else said at the measured rate.
    #[arg(long, value_name = "N", default_value_t = 32)]
    reference_spp: u32,
}

/// A group of bench rows, for `--only`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// The presets on the street (and the user's `--scene`).
    Scenes,
    /// The generated glTF scene and its rain map.
    #[value(name = "scene-1m")]
    Scene1m,
    /// Puddles with the simulations on and off, and their steps.
    Water,
    /// A dataset sample, its labels, the clean pair and a start.
    Dataset,
    /// The rain and the spray, on, at full detail and off.
    Effects,
    /// One simulation step over a million particles.
    Update,
    /// Field bakes.
    Bake,
    /// The reference path tracer's samples a second, and the realtime
    /// frame against the reference per class of surface: the built-in and
    /// the side street, dry and at 25 mm/h, by day and at night (minutes:
    /// measured only when `--only` names it).
    Reference,
    /// The looks elsewhere: `augment` of a frame of known geometry against
    /// the rainy frame rendered at that size, and the example host's frame
    /// with the looks against the same frame without them (measured only
    /// when `--only` names it).
    Looks,
}

/// Each pass's time in ms.
fn pass_ms(passes: &[(&'static str, std::time::Duration)]) -> Vec<(&'static str, f64)> {
    passes
        .iter()
        .map(|(n, d)| (*n, d.as_secs_f64() * 1e3))
        .collect()
}

/// Each pass of a frame and its time.
type PassTimes = Vec<(&'static str, std::time::Duration)>;

/// Frames 1..=`frames` of a sequence (`state_at(k)`: frame k), timed each,
/// after frame 0 (which pays the simulations' prewarm), and one more frame
/// with each pass timed: the frame times in ms and the passes.
fn time_sequence(
    renderer: &Renderer,
    gpu: &Gpu,
    state_at: &dyn Fn(u32) -> rainforge_runtime::FrameState,
    frames: u32,
) -> Result<(Vec<f64>, PassTimes), Failure> {
    let usage = |e: rainforge_runtime::RenderError| Failure::Usage(e.to_string());
    renderer.render(gpu, &state_at(0)).map_err(usage)?;
    let mut times = Vec::new();
    for k in 1..=frames {
        let t = std::time::Instant::now();
        renderer.render(gpu, &state_at(k)).map_err(usage)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let passes = renderer
        .render_timed(gpu, &state_at(frames + 1))
        .map_err(usage)?;
    Ok((times, passes))
}

/// Live particles of the renderer's first effect at the last frame.
fn first_live(renderer: &Renderer, gpu: &Gpu) -> Result<u32, Failure> {
    Ok(renderer
        .effect_stats(gpu)
        .map_err(usage)?
        .first()
        .map(|(_, s)| s.live)
        .unwrap_or(0))
}

/// What `bench` was asked for, checked.
struct BenchSettings {
    size: (u32, u32),
    frames: u32,
    json: bool,
    scene_triangles: usize,
}

impl BenchSettings {
    fn resolve(a: &BenchArgs) -> Result<BenchSettings, Failure> {
        if a.frames == 0 || a.frames > 10_000 {
            return Err(Failure::Usage("--frames must be 1 to 10000".into()));
        }
        if a.scene_triangles < 12_000 || a.scene_triangles > 20_000_000 {
            return Err(Failure::Usage(
                "--scene-triangles must be 12000 to 20000000".into(),
            ));
        }
        Ok(BenchSettings {
            size: a.size,
            frames: a.frames,
            json: a.json,
            scene_triangles: a.scene_triangles,
        })
    }
}

/// One measured case: its stable id, its label, the preset it renders,
/// its triangles, its median ms and each pass's ms.
struct Row {
    id: &'static str,
    label: String,
    preset: String,
    triangles: usize,
    ms: f64,
    passes: Vec<(&'static str, f64)>,
}

/// A bench run: the adapter, the street, the settings, and the rows
/// measured so far.
struct Bench<'a> {
    gpu: &'a Gpu,
    scene: rainforge_runtime::Scene,
    size: (u32, u32),
    frames: u32,
    rows: Vec<Row>,
    /// The realtime frame against the reference, per case.
    luminance: Vec<(String, Vec<rainforge_runtime::reference::ClassLuminance>)>,
    /// The example dataset's samples an hour and the start's share of a
    /// sample (%), per row.
    sweeps: Vec<(&'static str, f64, f64)>,
}

/// Adds a row.
fn push(
    rows: &mut Vec<Row>,
    id: &'static str,
    label: String,
    preset: String,
    triangles: usize,
    ms: f64,
    passes: Vec<(&'static str, f64)>,
) {
    rows.push(Row {
        id,
        label,
        preset,
        triangles,
        ms,
        passes,
    });
}

fn median_of(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn usage(e: impl std::fmt::Display) -> Failure {
    Failure::Usage(e.to_string())
}

/// Frame `k` of a 30 fps sequence from `weather`'s time, from the
/// driver's seat with reflections.
fn frame_k(weather: &rainforge_presets::Weather, k: u32) -> rainforge_runtime::FrameState {
    let t = weather.time + k as f32 / 30.0;
    frame_at(weather, t, CameraPreset::Driver, true).state
}

pub fn bench(io: &mut Io, a: &BenchArgs) -> Result<(), Failure> {
    let settings = BenchSettings::resolve(a)?;
    if let Some(n) = a.editor {
        return crate::editor::bench::run(io.out, n, settings.frames).map_err(Failure::Usage);
    }
    let gpu = Gpu::new().map_err(usage)?;
    let mut b = Bench {
        gpu: &gpu,
        scene: scene::build(&SceneOptions::default()),
        size: settings.size,
        frames: settings.frames,
        rows: Vec::new(),
        luminance: Vec::new(),
        sweeps: Vec::new(),
    };
    let baseline = rainforge_runtime::bench::TrivialPass::new(&gpu, b.size.0, b.size.1);
    baseline.run(&gpu); // warm-up
    let base_ms = median_of(
        (0..b.frames)
            .map(|_| baseline.run(&gpu).as_secs_f64() * 1e3)
            .collect(),
    );
    push(
        &mut b.rows,
        "trivial",
        "trivial full-screen pass (baseline)".to_string(),
        String::new(),
        2usize,
        base_ms,
        vec![],
    );
    let wants = |g: Group| a.only.is_empty() || a.only.contains(&g);
    if wants(Group::Scenes) {
        scene_rows(&mut b)?;
    }
    let mut import_ms = None;
    if wants(Group::Scene1m) {
        import_ms = Some(big_scene_row(&mut b, settings.scene_triangles)?);
    }
    if let (Some(path), true) = (&a.scene, wants(Group::Scenes)) {
        let loaded = super::scene::load_scene(io, path)?;
        user_scene_row(&mut b, &loaded)?;
    }
    if wants(Group::Water) {
        water_rows(&mut b)?;
    }
    if wants(Group::Dataset) {
        dataset_rows(&mut b)?;
    }
    if wants(Group::Effects) {
        effect_rows(&mut b)?;
    }
    if wants(Group::Update) {
        update_row(&mut b)?;
    }
    if wants(Group::Bake) {
        bake_rows(&mut b)?;
    }
    // the reference takes minutes: measured only when asked for
    if a.only.contains(&Group::Reference) {
        if !(1..=65_536).contains(&a.reference_spp) {
            return Err(Failure::Usage("--reference-spp must be 1 to 65536".into()));
        }
        reference_rows(&mut b, a.reference_spp)?;
    }
    if a.only.contains(&Group::Looks) {
        looks_rows(&mut b)?;
    }
    report(io, &b, &settings, base_ms, import_ms)
}

#[path = "../../../examples/host/host.rs"]
#[allow(dead_code)]
mod host_example;

/// `augment` of a frame of known geometry (a standalone frame: drawn twice,
/// its depth laid down first; and a frame of a sequence), against the
/// rainy frame of the same preset rendered and read at the bench's size;
/// the example host's frame with the looks and without.
fn looks_rows(b: &mut Bench) -> Result<(), Failure> {
    use rainforge_runtime::augment;
    let (w, h) = b.size;
    let source = rainforge_runtime::preset::resolve_source("heavy-rain").map_err(usage)?;
    let spec = rainforge_presets::augment::AugmentSpec::from_ron(
        r#"(format_version: 1, preset: "heavy-rain", frames: ".", depth: (folder: "depth", encoding: Carla), intrinsics: Fov(90.0), rain_mm_h: Some(10.0))"#,
    )
    .map_err(usage)?;
    let frame = augment::known_frame(w, h);
    let mut aug = augment::Augmenter::new(b.gpu, &source, w, h).map_err(usage)?;
    let projection = augment::projection(spec.intrinsics, w, h);
    let shot = |k: u32, follows: bool| augment::Shot {
        camera_to_world: augment::level_camera(1.6),
        projection,
        time: spec.time_s + k as f32 / spec.fps,
        velocity: glam::Vec3::ZERO,
        follows,
        seed: 1,
    };
    let ms = |t: std::time::Instant| t.elapsed().as_secs_f64() * 1e3;
    aug.frame(&frame, &shot(0, false), &spec).map_err(usage)?;
    let (mut alone, mut sequence) = (Vec::new(), Vec::new());
    for k in 1..=b.frames {
        let t = std::time::Instant::now();
        aug.frame(&frame, &shot(1000 + k, false), &spec)
            .map_err(usage)?;
        alone.push(ms(t));
    }
    for k in 1..=b.frames {
        let t = std::time::Instant::now();
        aug.frame(&frame, &shot(k, true), &spec).map_err(usage)?;
        sequence.push(ms(t));
    }
    push(
        &mut b.rows,
        "augment",
        format!("augment: a frame alone, {w}x{h}, read back with its masks (heavy-rain, 10 mm/h)"),
        "heavy-rain".into(),
        0,
        median_of(alone),
        vec![],
    );
    push(
        &mut b.rows,
        "augment-sequence",
        format!("augment: a frame following the last, {w}x{h}"),
        "heavy-rain".into(),
        0,
        median_of(sequence),
        vec![],
    );
    drop(aug);
    // the rainy frame of the same preset, rendered and read at that size
    let mut renderer = Renderer::new(b.gpu, &source.material, &b.scene, w, h).map_err(usage)?;
    renderer
        .set_effects(b.gpu, &source.effects)
        .map_err(usage)?;
    let mut weather = source.preset.weather.clone();
    weather.set_constant_rate(10.0);
    let state_at = |k: u32| {
        frame_at(
            &weather,
            spec.time_s + k as f32 / 30.0,
            CameraPreset::Driver,
            true,
        )
        .state
    };
    renderer.render(b.gpu, &state_at(0)).map_err(usage)?;
    let mut render = Vec::new();
    for k in 1..=b.frames {
        let t = std::time::Instant::now();
        renderer.render(b.gpu, &state_at(k)).map_err(usage)?;
        renderer.read_rgba(b.gpu).map_err(usage)?;
        render.push(ms(t));
    }
    push(
        &mut b.rows,
        "looks-render",
        format!("the rainy frame rendered and read, {w}x{h} (heavy-rain, 10 mm/h)"),
        "heavy-rain".into(),
        renderer.triangles(),
        median_of(render),
        vec![],
    );
    drop(renderer);
    // the example host, its own frame with the looks and without
    for (id, looks) in [("host-plain", false), ("host-looks", true)] {
        let frame = host_example::render(&host_example::Options {
            width: w,
            height: h,
            looks,
            warmup: b.frames,
            timed: true,
            ..Default::default()
        })
        .map_err(|e| Failure::Usage(e.to_string()))?;
        // the first frame pays the effects' prewarm
        let times = frame.frame_ms[1..].to_vec();
        push(
            &mut b.rows,
            id,
            format!(
                "the example host's frame, {w}x{h}, {} the looks",
                if looks { "with" } else { "without" }
            ),
            "heavy-rain".into(),
            0,
            median_of(times),
            vec![],
        );
    }
    Ok(())
}

/// The user's scene, its bindings and traffic, drawn with deep-puddles
/// from its first camera (the driver's where it has none): the `scene`
/// row.
fn user_scene_row(
    b: &mut Bench,
    loaded: &rainforge_runtime::scene::file::LoadedScene,
) -> Result<(), Failure> {
    let mut scene = loaded.scene.clone();
    scene.drive(1, Some(&rainforge_runtime::traffic::Traffic::default()));
    let preset = library::get("deep-puddles").expect("built-in preset");
    let material = material_of_preset(&preset, Path::new(".")).map_err(usage)?;
    let renderer = Renderer::with_bindings(
        b.gpu,
        &material,
        &scene,
        &loaded.bindings,
        &loaded.bound,
        b.size.0,
        b.size.1,
    )
    .map_err(usage)?;
    let mut state = frame_at(
        &preset.weather,
        preset.weather.time,
        CameraPreset::Driver,
        true,
    )
    .state;
    if let Some((_, c)) = scene.cameras.first() {
        state.camera = *c;
    }
    let (times, passes) = time_sequence(&renderer, b.gpu, &|_| state, b.frames)?;
    push(
        &mut b.rows,
        "scene",
        format!(
            "the scene given, {} triangles, {} surfaces (deep-puddles)",
            scene.triangles(),
            scene.surfaces.len()
        ),
        preset.name.clone(),
        renderer.triangles(),
        median_of(times),
        pass_ms(&passes),
    );
    Ok(())
}

/// A generated scene of `triangles` triangles in 500 meshes (subdivided
/// boxes) of 50 materials along both sides of the street, beside the
/// street's own surfaces, written as a glTF binary and imported (timed),
/// drawn with the puddles preset: the `scene-1m` row, against `puddles`.
/// Returns the import's ms.
fn big_scene_row(b: &mut Bench, triangles: usize) -> Result<f64, Failure> {
    use glam::Vec3;
    use rainforge_runtime::scene::{Meshes, SurfaceMaterial};
    const MESHES: usize = 500;
    // a box of n x n quads a face: 12 n^2 triangles
    let n = ((triangles as f64 / MESHES as f64 / 12.0).sqrt().round() as usize).max(1);
    let mut scene = scene::build(&SceneOptions::default());
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 40) as f32 / (1u64 << 24) as f32
    };
    for i in 0..MESHES {
        let side = if i % 2 == 0 { 1.0 } else { -1.0 };
        let z = -40.0 + 440.0 * (i / 2) as f32 / (MESHES / 2) as f32;
        let x = side * (8.0 + 10.0 * next());
        let size = Vec3::new(1.0 + 3.0 * next(), 2.0 + 10.0 * next(), 1.0 + 3.0 * next());
        let tone = 0.2 + 0.5 * (i % 50) as f32 / 50.0;
        let material =
            SurfaceMaterial::plain(&format!("Detail.{:02}", i % 50), Vec3::splat(tone), 0.8);
        // a mesh of its own (culled on its own), its material shared
        let mut m = Meshes::default();
        m.subdivided_box(Vec3::new(x, 0.0, z), size, n, material);
        let (surfaces, materials) = m.into_surfaces();
        let index = match scene
            .materials
            .iter()
            .position(|x| x.name == materials[0].name)
        {
            Some(k) => k,
            None => {
                scene.materials.push(materials[0].clone());
                scene.materials.len() - 1
            }
        };
        scene.surfaces.extend(surfaces.into_iter().map(|mut s| {
            s.name = format!("Detail.{i:03}");
            s.material = index;
            s
        }));
    }
    let file = std::env::temp_dir().join(format!("rainforge-scene-1m-{}.glb", std::process::id()));
    std::fs::write(&file, rainforge_runtime::scene::gltf_export::to_glb(&scene))
        .map_err(|e| io_error("cannot write", &file, e))?;
    let t = std::time::Instant::now();
    let imported = rainforge_runtime::scene::gltf_import::import(&file);
    let import_ms = t.elapsed().as_secs_f64() * 1e3;
    let _ = std::fs::remove_file(&file);
    let imported = imported.map_err(usage)?;
    let preset = library::get("deep-puddles").expect("built-in preset");
    let material = material_of_preset(&preset, Path::new(".")).map_err(usage)?;
    let renderer =
        Renderer::new(b.gpu, &material, &imported.scene, b.size.0, b.size.1).map_err(usage)?;
    let state = frame_at(
        &preset.weather,
        preset.weather.time,
        CameraPreset::Driver,
        true,
    )
    .state;
    let (times, passes) = time_sequence(&renderer, b.gpu, &|_| state, b.frames)?;
    push(
        &mut b.rows,
        "scene-1m",
        format!(
            "a glTF scene of {} triangles, 500 meshes, 50 materials (deep-puddles)",
            imported.scene.triangles()
        ),
        preset.name.clone(),
        renderer.triangles(),
        median_of(times),
        pass_ms(&passes),
    );
    // the rain map drawn again each frame: the wind turns between frames
    let mut map_ms = Vec::new();
    let mut last = Vec::new();
    for k in 0..b.frames.max(2) {
        let mut s = state;
        s.weather.wind = [if k % 2 == 0 { 4.0 } else { -4.0 }, 1.0];
        let passes = renderer.render_timed(b.gpu, &s).map_err(usage)?;
        if let Some((_, d)) = passes.iter().find(|(n, _)| *n == "rain map") {
            map_ms.push(d.as_secs_f64() * 1e3);
        }
        last = passes;
    }
    if !map_ms.is_empty() {
        push(
            &mut b.rows,
            "rain-map",
            "the rain map of that scene, drawn again as the wind turns".to_string(),
            preset.name.clone(),
            renderer.triangles(),
            median_of(map_ms),
            pass_ms(&last),
        );
    }
    Ok(import_ms)
}

/// The street with each road preset, and with a flat grey material (the
/// cost of the runtime alone).
fn scene_rows(b: &mut Bench) -> Result<(), Failure> {
    let flat = rainforge_graph::Graph::from_ron(
        r#"(format_version: 1, nodes: [(id: 1, kind: "output.material")])"#,
    )
    .expect("the flat graph parses");
    let flat = Preset {
        graph: flat,
        ..library::get("dry-asphalt").expect("built-in preset")
    };
    let mut cases: Vec<(&str, &str, Preset, bool)> =
        vec![("flat", "flat grey material, day", flat, false)];
    for (id, label, name, reflections) in [
        ("dry", "dry road", "dry-asphalt", false),
        ("wet", "wet road", "wet-asphalt", false),
        ("puddles", "puddles with reflections", "deep-puddles", true),
        ("night", "night, wet, reflections", "wet-night-road", true),
    ] {
        cases.push((
            id,
            label,
            library::get(name).expect("built-in preset"),
            reflections,
        ));
    }
    for (id, label, preset, reflections) in cases {
        let name = preset.name.clone();
        let material = material_of_preset(&preset, Path::new(".")).map_err(usage)?;
        let renderer =
            Renderer::new(b.gpu, &material, &b.scene, b.size.0, b.size.1).map_err(usage)?;
        let state = frame_at(
            &preset.weather,
            preset.weather.time,
            CameraPreset::Driver,
            reflections,
        )
        .state;
        renderer.render(b.gpu, &state).map_err(usage)?;
        let mut times = Vec::new();
        for _ in 0..b.frames {
            let t = std::time::Instant::now();
            renderer.render(b.gpu, &state).map_err(usage)?;
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let passes = renderer.render_timed(b.gpu, &state).map_err(usage)?;
        push(
            &mut b.rows,
            id,
            format!("{label} ({name})"),
            name,
            renderer.triangles(),
            median_of(times),
            pass_ms(&passes),
        );
    }
    Ok(())
}

/// The water simulations, on and off in the same run: the puddles at
/// 10 mm/h, frames at 30 fps (two steps of each grid a frame).
fn water_rows(b: &mut Bench) -> Result<(), Failure> {
    let puddles = library::get("deep-puddles").expect("built-in preset");
    let mut water_weather = puddles.weather.clone();
    water_weather.rain_rate = 10.0;
    water_weather.stopped_after = None;
    let material = material_of_preset(&puddles, Path::new(".")).map_err(usage)?;
    let mut water_renderer =
        Renderer::new(b.gpu, &material, &b.scene, b.size.0, b.size.1).map_err(usage)?;
    water_renderer
        .set_water(b.gpu, &puddles.water, puddles.seed)
        .map_err(usage)?;
    for (id, on) in [("ripples", true), ("ripples-off", false)] {
        let state_at = |k: u32| {
            let mut s = frame_k(&water_weather, k);
            s.simulation = on;
            s
        };
        let (times, passes) = time_sequence(&water_renderer, b.gpu, &state_at, b.frames)?;
        let what = if on {
            "simulations on"
        } else {
            "simulations off"
        };
        push(
            &mut b.rows,
            id,
            format!("puddles, 10 mm/h, {what} ({})", puddles.name),
            puddles.name.clone(),
            water_renderer.triangles(),
            median_of(times),
            pass_ms(&passes),
        );
    }
    let (ripple_ms, puddle_ms) = water_renderer
        .water()
        .time_steps(b.gpu, 32)
        .map_err(usage)?;
    let ws = &puddles.water;
    for (id, label, ms) in [
        (
            "ripple-step",
            format!("one ripple step, {0} x {0}", ws.ripples.grid),
            ripple_ms,
        ),
        (
            "puddle-step",
            format!("one puddle step, {0} x {0}", ws.waves.grid),
            puddle_ms,
        ),
    ] {
        push(&mut b.rows, id, label, puddles.name.clone(), 0, ms, vec![]);
    }
    drop(water_renderer);
    Ok(())
}

/// A dataset's sample against the rainy frame alone, in the same run, of
/// heavy-rain at 10 mm/h by day with all its effects, the frames 1/30 s
/// apart: `render-1080` renders the frame, reads it back and encodes its
/// PNG, as `render` does; `dataset-labels` does the same with the frame
/// labelled, reads the labels back and encodes every label file and the
/// wet pair; `dataset-clean` renders the clean pair and encodes it;
/// `dataset-1080` is a whole sample (the two together); `dataset-restart`
/// is a sample's start: the effects and water started again from its seed
/// (their prewarm) and its frame.
fn dataset_rows(b: &mut Bench) -> Result<(), Failure> {
    let preset = library::get("heavy-rain").expect("built-in preset");
    let material = material_of_preset(&preset, Path::new(".")).map_err(usage)?;
    let effects = effects_of_preset(&preset, Path::new(".")).map_err(usage)?;
    let mut renderer =
        Renderer::new(b.gpu, &material, &b.scene, b.size.0, b.size.1).map_err(usage)?;
    renderer.set_effects(b.gpu, &effects).map_err(usage)?;
    let mut weather = preset.weather.clone();
    weather.set_constant_rate(10.0);
    let t0 = weather.time;
    let weather_at_k = |k: u32| {
        let mut w = weather.clone();
        w.time = t0 + k as f32 / 30.0;
        w
    };
    let state_at = |k: u32| {
        let w = weather_at_k(k);
        frame_at(&w, w.time, CameraPreset::Driver, true).state
    };
    let ms = |t: std::time::Instant| t.elapsed().as_secs_f64() * 1e3;
    let png = |img: image::RgbaImage| -> Result<usize, Failure> {
        let mut bytes = Vec::new();
        image::DynamicImage::ImageRgba8(img)
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .map_err(usage)?;
        Ok(bytes.len())
    };
    // the rainy frame alone (after the frame that pays the prewarm)
    renderer.render(b.gpu, &state_at(0)).map_err(usage)?;
    let mut frame_ms = Vec::new();
    for k in 1..=b.frames {
        let t = std::time::Instant::now();
        renderer.render(b.gpu, &state_at(k)).map_err(usage)?;
        png(renderer.read_rgba(b.gpu).map_err(usage)?)?;
        frame_ms.push(ms(t));
    }
    let passes = renderer
        .render_timed(b.gpu, &state_at(b.frames + 1))
        .map_err(usage)?;
    let (w, h) = b.size;
    push(
        &mut b.rows,
        "render-1080",
        format!("the rainy frame, read and encoded, {w}x{h} (heavy-rain, 10 mm/h)"),
        preset.name.clone(),
        renderer.triangles(),
        median_of(frame_ms),
        pass_ms(&passes),
    );
    renderer.set_labels(b.gpu, true).map_err(usage)?;
    let (mut labelled_ms, mut clean_ms, mut sample_ms) = (Vec::new(), Vec::new(), Vec::new());
    let base = b.frames + 2;
    for k in base..base + b.frames {
        let state = state_at(k);
        let t = std::time::Instant::now();
        renderer.render(b.gpu, &state).map_err(usage)?;
        let rainy = renderer.read_rgba(b.gpu).map_err(usage)?;
        let fl = renderer.read_labels(b.gpu).map_err(usage)?;
        let labels = fl.labels(state.puddle_depth_mm);
        rainforge_runtime::dataset::sample::sample_files("000000", rainy, None, true, &fl, &labels)
            .map_err(Failure::Usage)?;
        labelled_ms.push(ms(t));
        let t = std::time::Instant::now();
        renderer
            .render(
                b.gpu,
                &rainforge_runtime::dataset::sample::clean_state(&weather_at_k(k), &state),
            )
            .map_err(usage)?;
        png(renderer.read_rgba(b.gpu).map_err(usage)?)?;
        clean_ms.push(ms(t));
        sample_ms.push(labelled_ms.last().unwrap() + clean_ms.last().unwrap());
    }
    let passes = renderer
        .render_timed(b.gpu, &state_at(base + b.frames))
        .map_err(usage)?;
    for (id, label, v) in [
        ("dataset-1080", "a dataset sample: every output", sample_ms),
        (
            "dataset-labels",
            "the rainy frame labelled, every label file and the wet pair",
            labelled_ms,
        ),
        (
            "dataset-clean",
            "the clean pair, rendered and encoded",
            clean_ms,
        ),
    ] {
        push(
            &mut b.rows,
            id,
            format!("{label}, {w}x{h} (heavy-rain)"),
            preset.name.clone(),
            renderer.triangles(),
            median_of(v),
            pass_ms(&passes),
        );
    }
    let t = std::time::Instant::now();
    renderer.restart(7);
    let passes = renderer
        .render_timed(b.gpu, &state_at(base + b.frames + 1))
        .map_err(usage)?;
    push(
        &mut b.rows,
        "dataset-restart",
        "a sample's start: effects and water from its seed (the prewarm)".to_string(),
        preset.name.clone(),
        renderer.triangles(),
        ms(t),
        pass_ms(&passes),
    );
    drop(renderer);
    sweep_rows(b)
}

/// The example dataset (`examples/datasets/rain-sweep.ron`), as `dataset`
/// renders it in one process: at its own size, 640x360, and at 1280x720
/// (each no larger than the bench's `--size`), as
/// many samples as frames are measured (at least three), from a fresh
/// folder, renderers built as it needs them. A row's time is the run's per
/// sample; its samples an hour follow, and the share of a sample that its
/// start takes: at that size, heavy-rain's frame after the effects and the
/// water started again from a seed (their prewarm) less the same frame
/// carried on.
fn sweep_rows(b: &mut Bench) -> Result<(), Failure> {
    const SPEC: &str = include_str!("../../../examples/datasets/rain-sweep.ron");
    // a folder of its own, removed when done
    struct Scratch(std::path::PathBuf);
    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
    let dir =
        Scratch(std::env::temp_dir().join(format!("rainforge-bench-sweep-{}", std::process::id())));
    std::fs::create_dir_all(&dir.0).map_err(usage)?;
    let spec = dir.0.join("rain-sweep.ron");
    std::fs::write(&spec, SPEC).map_err(usage)?;
    let samples = b.frames.max(3) as u64;
    let preset = library::get("heavy-rain").expect("built-in preset");
    let material = material_of_preset(&preset, Path::new(".")).map_err(usage)?;
    let effects = effects_of_preset(&preset, Path::new(".")).map_err(usage)?;
    let mut weather = preset.weather.clone();
    weather.set_constant_rate(10.0);
    // (no larger than the bench's size: a small bench stays small)
    let at_most = |(w, h): (u32, u32)| (w.min(b.size.0), h.min(b.size.1));
    for (id, size) in [
        ("dataset-sweep-640", at_most((640, 360))),
        ("dataset-sweep-720", at_most((1280, 720))),
    ] {
        let out = dir.0.join(id);
        let (each, total) = super::dataset::timed_run(&spec, &out, samples, Some(size))?;
        let per_sample = total / each.len().max(1) as f64;
        let mut r = Renderer::new(b.gpu, &material, &b.scene, size.0, size.1).map_err(usage)?;
        r.set_effects(b.gpu, &effects).map_err(usage)?;
        let state = |k: u32| frame_k(&weather, k);
        r.render(b.gpu, &state(0)).map_err(usage)?;
        let (mut carried, mut started) = (Vec::new(), Vec::new());
        for k in 1..=3 {
            let t = std::time::Instant::now();
            r.render(b.gpu, &state(k)).map_err(usage)?;
            carried.push(t.elapsed().as_secs_f64());
            r.restart(k as u64);
            let t = std::time::Instant::now();
            r.render(b.gpu, &state(k)).map_err(usage)?;
            started.push(t.elapsed().as_secs_f64());
        }
        let start = (median_of(started) - median_of(carried)).max(0.0);
        let share = 100.0 * start / per_sample.max(1e-9);
        push(
            &mut b.rows,
            id,
            format!(
                "rain-sweep at {}x{}: {} samples in one process, {:.0} samples an hour (median sample {:.2} s, slowest {:.2} s), a sample's start {:.0} % of it",
                size.0,
                size.1,
                each.len(),
                3600.0 / per_sample.max(1e-9),
                median_of(each.clone()),
                each.iter().copied().fold(0.0, f64::max),
                share
            ),
            "rain-sweep".into(),
            0,
            per_sample * 1e3,
            vec![],
        );
        b.sweeps.push((id, 3600.0 / per_sample.max(1e-9), share));
    }
    Ok(())
}

/// Effects, on and off in the same run: the night wet road at 25 mm/h
/// with its rain alone, and at 10 mm/h with every effect (rain, splashes,
/// tyre spray and mist, glows) and the cars at 90 km/h; the frames advance
/// at 30 fps, so each runs one simulation step.
fn effect_rows(b: &mut Bench) -> Result<(), Failure> {
    let night = library::get("wet-night-road").expect("built-in preset");
    let material = material_of_preset(&night, Path::new(".")).map_err(usage)?;
    let all_effects = effects_of_preset(&night, Path::new(".")).map_err(usage)?;
    let rain_only: Vec<_> = all_effects
        .iter()
        .filter(|e| e.name == rainforge_presets::effects::RAIN)
        .cloned()
        .collect();
    let fast = scene::build(&SceneOptions {
        traffic: rainforge_runtime::traffic::Traffic {
            speed_kmh: 90.0,
            ..Default::default()
        },
        ..SceneOptions::default()
    });
    let mut rain_weather = night.weather.clone();
    rain_weather.stopped_after = None;
    let effect_cases = [
        (
            "rain-25",
            Some("rain-25-full"),
            "rain-25-off",
            25.0,
            &b.scene,
            &rain_only,
            "live drops",
            "night, wet, 25 mm/h",
        ),
        (
            "spray-90",
            None,
            "spray-90-off",
            10.0,
            &fast,
            &all_effects,
            "live particles",
            "night, wet, 10 mm/h, cars at 90 km/h, rain, splashes, spray, glows",
        ),
    ];
    for (on_id, full_id, off_id, rate, scene, effects, what, label) in effect_cases {
        let mut r = Renderer::new(b.gpu, &material, scene, b.size.0, b.size.1).map_err(usage)?;
        let renderer = &mut r;
        renderer.set_effects(b.gpu, effects).map_err(usage)?;
        rain_weather.rain_rate = rate;
        // on (the rain layered), every drop a particle (the reference), off
        let modes = [
            (Some(on_id), true, false),
            (full_id, true, true),
            (Some(off_id), false, false),
        ];
        for (id, on, full) in modes {
            let Some(id) = id else { continue };
            let state_at = |k: u32| {
                let mut s = frame_k(&rain_weather, k);
                s.effects = on;
                s.full_rain_detail = full;
                s
            };
            let (times, passes) = time_sequence(renderer, b.gpu, &state_at, b.frames)?;
            let label = if on {
                let stats = renderer.effect_stats(b.gpu).map_err(usage)?;
                let live: u32 = stats.iter().map(|(_, s)| s.live).sum();
                let represented: u32 = stats.iter().map(|(_, s)| s.represented).sum();
                let drawn: u32 = stats.iter().map(|(_, s)| s.drawn).sum();
                let layer: f64 = stats.iter().map(|(_, s)| s.layer_drops as f64).sum();
                let detail = if full {
                    "every drop a particle".to_string()
                } else {
                    format!("{layer:.0} drops in the rain layer")
                };
                format!(
                    "{label}, effects on, {live} {what} standing for {represented}, {drawn} in the view, {detail} (wet-night-road)"
                )
            } else {
                format!("{label}, effects off (wet-night-road)")
            };
            push(
                &mut b.rows,
                id,
                label,
                night.name.clone(),
                renderer.triangles(),
                median_of(times),
                pass_ms(&passes),
            );
        }
    }
    // the windscreen: spray-90's frame seen from a driver riding at 90 km/h
    // (the glass meets the air and the rain at that speed), with the drops
    // on the glass and without them
    rain_weather.rain_rate = 10.0;
    let windscreen = effects_of_preset(
        &rainforge_presets::Preset {
            effects: vec![rainforge_presets::preset::EffectRef::builtin("windscreen")],
            ..night.clone()
        },
        Path::new("."),
    )
    .map_err(usage)?;
    for (id, with_glass) in [("spray-90-ego", false), ("lens-90", true)] {
        let mut renderer =
            Renderer::new(b.gpu, &material, &fast, b.size.0, b.size.1).map_err(usage)?;
        let mut effects = all_effects.clone();
        if with_glass {
            effects.extend(windscreen.iter().cloned());
        }
        renderer.set_effects(b.gpu, &effects).map_err(usage)?;
        let state_at = |k: u32| {
            let mut s = frame_k(&rain_weather, k);
            let ahead = s.camera.target - s.camera.position;
            s.camera_velocity = glam::Vec3::new(ahead.x, 0.0, ahead.z).normalize() * 25.0;
            s
        };
        let (times, passes) = time_sequence(&renderer, b.gpu, &state_at, b.frames)?;
        let stats = renderer.effect_stats(b.gpu).map_err(usage)?;
        let glass = stats
            .iter()
            .find(|(n, _)| n == "windscreen")
            .map(|(_, s)| {
                format!(
                    ", windscreen: {} drops, {:.0} impacts/s, {:.1} % of the frame covered",
                    s.live,
                    s.spawned_per_s,
                    100.0 * s.covered_fraction.unwrap_or(0.0)
                )
            })
            .unwrap_or_default();
        push(
            &mut b.rows,
            id,
            format!(
                "night, wet, 10 mm/h, cars and camera at 90 km/h, rain, splashes, spray, glows{glass} (wet-night-road)"
            ),
            night.name.clone(),
            renderer.triangles(),
            median_of(times),
            pass_ms(&passes),
        );
    }
    Ok(())
}

/// One simulation step over a million particles: the rain effect with a
/// budget of 2^20 and a box wide enough to fill it at 25 mm/h; the time of
/// the steps of frames that advance one step each.
fn update_row(b: &mut Bench) -> Result<(), Failure> {
    let night = library::get("wet-night-road").expect("built-in preset");
    let material = material_of_preset(&night, Path::new(".")).map_err(usage)?;
    let mut renderer =
        Renderer::new(b.gpu, &material, &b.scene, b.size.0, b.size.1).map_err(usage)?;
    let mut rain_weather = night.weather.clone();
    rain_weather.stopped_after = None;
    rain_weather.rain_rate = 10.0;
    let mut big = rainforge_presets::effects::builtin(rainforge_presets::effects::RAIN)
        .expect("the built-in rain");
    if let Some(n) = big.nodes.iter_mut().find(|n| n.kind == "effect.spawn") {
        n.settings
            .insert("capacity".into(), rainforge_graph::Setting::Int(1 << 20));
    }
    if let Some(p) = big
        .parameters
        .iter_mut()
        .find(|p| p.name == "container_width")
    {
        p.default = rainforge_graph::Value::F32(26.0);
    }
    let compiled = rainforge_codegen::compile(&big).map_err(usage)?;
    renderer
        .set_effects(
            b.gpu,
            &[rainforge_runtime::passes::effects::EffectModule {
                name: "rain (1M budget)".into(),
                wgsl: compiled.wgsl,
                interface: compiled.interface,
                parameters: Default::default(),
            }],
        )
        .map_err(usage)?;
    let mut steps = Vec::new();
    let t0 = rain_weather.time;
    let at = |t: f32| {
        let mut s = frame_at(&rain_weather, t, CameraPreset::Driver, true).state;
        // the whole box as particles: the ring full
        s.full_rain_detail = true;
        s
    };
    renderer.render(b.gpu, &at(t0)).map_err(usage)?;
    for k in 1..=b.frames {
        let t = t0 + k as f32 / 30.0 + 0.001;
        let passes = renderer.render_timed(b.gpu, &at(t)).map_err(usage)?;
        if let Some((_, d)) = passes.iter().find(|(n, _)| *n == "effect steps") {
            steps.push(d.as_secs_f64() * 1e3);
        }
    }
    let live = first_live(&renderer, b.gpu)?;
    let step_ms = if steps.is_empty() {
        0.0
    } else {
        median_of(steps)
    };
    push(
        &mut b.rows,
        "update-1m",
        format!("one simulation step of 1,048,576 particle slots, {live} live"),
        night.name.clone(),
        0,
        step_ms,
        vec![],
    );
    drop(renderer);
    Ok(())
}

/// The built-in asphalt field baked at 1024 and 2048 (every output), the
/// median of a few bakes, with the time of each pass.
fn bake_rows(b: &mut Bench) -> Result<(), Failure> {
    let asphalt =
        rainforge_presets::fields::builtin("asphalt").expect("the built-in asphalt field");
    let compiled = rainforge_codegen::compile(&asphalt).map_err(usage)?;
    for (id, size) in [("bake-1024", 1024u32), ("bake-2048", 2048)] {
        let mut totals = Vec::new();
        let mut last = None;
        for _ in 0..b.frames.clamp(1, 3) {
            let t = std::time::Instant::now();
            let b = rainforge_runtime::bake::bake(
                b.gpu,
                &compiled.wgsl,
                &compiled.interface,
                size,
                0,
                &Default::default(),
            )
            .map_err(usage)?;
            totals.push(t.elapsed().as_secs_f64() * 1e3);
            last = Some(b);
        }
        let passes: Vec<(&'static str, f64)> = last
            .map(|b| {
                b.passes
                    .iter()
                    .enumerate()
                    .map(|(i, p)| {
                        (
                            ["bake pass 0", "bake pass 1", "bake pass 2", "bake pass 3"]
                                .get(i)
                                .copied()
                                .unwrap_or("bake pass"),
                            (p.computed + p.read_back).as_secs_f64() * 1e3,
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        push(
            &mut b.rows,
            id,
            format!(
                "bake the asphalt field at {size} x {size}, {} outputs",
                compiled
                    .interface
                    .field
                    .as_ref()
                    .map_or(0, |f| f.outputs.len())
            ),
            String::new(),
            0,
            median_of(totals),
            passes,
        );
    }
    Ok(())
}

/// A frame of `preset` with its rain at `rate` mm/h (its own weather
/// otherwise), from the driver's seat, effects off.
fn weather_frame(preset: &Preset, rate: f32) -> rainforge_runtime::FrameState {
    let mut weather = preset.weather.clone();
    weather.rain_rate = rate;
    let mut f = frame_at(&weather, weather.time, CameraPreset::Driver, true).state;
    f.effects = false;
    f
}

/// The reference at 320x180 (`reference-320`: `spp` samples a pixel of the
/// street under heavy rain, 25 mm/h), and the luminance tables: the
/// built-in street and the side street (`examples/scenes/side_street.glb`'s
/// scene), dry and at 25 mm/h, by day (heavy-rain) and at night
/// (wet-night-road), at 96x54 and 64 samples a pixel.
fn reference_rows(b: &mut Bench, spp: u32) -> Result<(), Failure> {
    use rainforge_runtime::reference::{ReferenceOptions, luminance_by_class, render_reference};
    let heavy = library::get("heavy-rain").expect("built-in preset");
    let material = material_of_preset(&heavy, Path::new(".")).map_err(usage)?;
    let renderer = Renderer::new(b.gpu, &material, &b.scene, 320, 180).map_err(usage)?;
    let f = weather_frame(&heavy, 25.0);
    let opts = ReferenceOptions {
        spp,
        effects: false,
        ..Default::default()
    };
    let img =
        render_reference(b.gpu, &renderer, &b.scene, &f, &opts, &mut |_, _| {}).map_err(usage)?;
    let rate = img.spp as f64 * (320.0 * 180.0) / img.seconds.max(1e-9);
    let to_256 = if img.spp >= 256 {
        format!(
            "256 spp measured: {:.0} s",
            img.seconds * 256.0 / img.spp as f64
        )
    } else {
        format!(
            "256 spp at this rate: {:.0} s",
            256.0 * 320.0 * 180.0 / rate
        )
    };
    push(
        &mut b.rows,
        "reference-320",
        format!("reference 320x180, {spp} spp ({rate:.0} samples/s; {to_256})"),
        heavy.name.clone(),
        img.triangles,
        img.seconds * 1e3,
        vec![],
    );
    let night = library::get("wet-night-road").expect("built-in preset");
    let side = rainforge_runtime::scene::side_street::side_street();
    let driver = side.camera("driver").expect("the side street has a driver");
    let streets = [
        ("street", &b.scene, None),
        ("side street", &side, Some(driver)),
    ];
    for (street, scene, camera) in streets {
        for preset in [&heavy, &night] {
            let material = material_of_preset(preset, Path::new(".")).map_err(usage)?;
            let mut r = Renderer::new(b.gpu, &material, scene, 96, 54).map_err(usage)?;
            r.set_labels(b.gpu, true).map_err(usage)?;
            for rate in [0.0, 25.0] {
                let mut f = weather_frame(preset, rate);
                if let Some(c) = camera {
                    f.camera = c;
                }
                let opts = ReferenceOptions {
                    spp: 64,
                    effects: false,
                    ..Default::default()
                };
                let img =
                    render_reference(b.gpu, &r, scene, &f, &opts, &mut |_, _| {}).map_err(usage)?;
                let hdr = r.read_hdr(b.gpu).map_err(usage)?;
                let labels = r.read_labels(b.gpu).map_err(usage)?;
                b.luminance.push((
                    format!("{street}, {} at {rate} mm/h", preset.name),
                    luminance_by_class(&labels.ids, &hdr, &img.radiance, 20),
                ));
            }
        }
    }
    Ok(())
}

/// The figures, as text or JSON.
fn report(
    io: &mut Io,
    b: &Bench,
    settings: &BenchSettings,
    base_ms: f64,
    import_ms: Option<f64>,
) -> Result<(), Failure> {
    let (w, h) = b.size;
    let rows = &b.rows;
    // each effects-on frame against the same scene with its effects off
    let ms_of = |id: &str| rows.iter().find(|r| r.id == id).map(|r| r.ms);
    let effect_ratios: Vec<(&str, f64)> = [
        ("rain-25", "rain-25-off"),
        ("rain-25-full", "rain-25-off"),
        ("spray-90", "spray-90-off"),
        ("ripples", "ripples-off"),
    ]
    .iter()
    .filter_map(|(id, off)| Some((*id, ms_of(id)? / ms_of(off)?)))
    .collect();
    // the drops on the windscreen against the same frame without them
    let lens_ratio = ms_of("lens-90")
        .zip(ms_of("spray-90-ego"))
        .map(|(a, b)| a / b);
    let scene_ratio = ms_of("scene-1m").zip(ms_of("puddles")).map(|(a, b)| a / b);
    let dataset_ratio = ms_of("dataset-1080")
        .zip(ms_of("render-1080"))
        .map(|(a, b)| a / b);
    let labels_ratio = ms_of("dataset-labels")
        .zip(ms_of("render-1080"))
        .map(|(a, b)| a / b);
    if settings.json {
        let scenes: Vec<serde_json::Value> = rows
            .iter()
            .map(|Row { id, label, preset, triangles: tris, ms, passes }| {
                serde_json::json!({
                    "id": id,
                    "label": label,
                    "preset": if preset.is_empty() { serde_json::Value::Null } else { preset.as_str().into() },
                    "ms": ms,
                    "ratio": ms / base_ms,
                    "triangles": tris,
                    "passes": passes.iter().map(|(n, ms)| (n.to_string(), serde_json::json!(ms))).collect::<serde_json::Map<_, _>>(),
                })
            })
            .collect();
        let doc = serde_json::json!({
            "adapter": b.gpu.adapter_name(),
            "size": [w, h],
            "frames": b.frames,
            "scenes": scenes,
            "scene_1m_over_puddles": scene_ratio,
            "scene_1m_import_ms": import_ms,
            "dataset_over_render": dataset_ratio,
            "labels_over_render": labels_ratio,
            "lens_over_without": lens_ratio,
            "dataset_samples_per_hour": b.sweeps.iter().map(|(id, per_hour, share)| (id.to_string(), serde_json::json!({
                "samples_per_hour": per_hour,
                "start_share_percent": share,
            }))).collect::<serde_json::Map<_, _>>(),
            "effects_on_over_off": effect_ratios
                .iter()
                .map(|(id, r)| (id.to_string(), serde_json::json!(r)))
                .collect::<serde_json::Map<_, _>>(),
            "reference_luminance": b.luminance.iter().map(|(case, classes)| serde_json::json!({
                "case": case,
                "classes": classes.iter().map(|c| serde_json::json!({
                    "class": c.class,
                    "pixels": c.pixels,
                    "realtime": c.realtime,
                    "reference": c.reference,
                    "ratio": c.ratio(),
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&doc).expect("figures serialise") + "\n";
        return io
            .out
            .write_all(text.as_bytes())
            .map_err(|e| Failure::Usage(format!("cannot write to standard output: {e}")));
    }
    let mut s = format!(
        "adapter: {}\nresolution: {w}x{h}, median of {} frames\n\n",
        b.gpu.adapter_name(),
        b.frames
    );
    s.push_str(&format!(
        "{:<44} {:>10} {:>10} {:>8} {:>12}\n",
        "scene", "triangles", "frame ms", "FPS", "x baseline"
    ));
    for Row {
        label,
        triangles: tris,
        ms,
        ..
    } in rows
    {
        s.push_str(&format!(
            "{label:<44} {tris:>10} {ms:>10.2} {:>8.1} {:>12.2}\n",
            1000.0 / ms,
            ms / base_ms
        ));
    }
    s.push_str("\neffects (simulations) on / the same frame with them off:");
    for (id, r) in &effect_ratios {
        s.push_str(&format!(" {id} {r:.2}x"));
    }
    s.push('\n');
    if let Some(r) = lens_ratio {
        s.push_str(&format!(
            "lens-90 / spray-90-ego (the same frame without the windscreen): {r:.2}x\n"
        ));
    }
    if let (Some(r), Some(import_ms)) = (scene_ratio, import_ms) {
        s.push_str(&format!(
            "scene-1m / puddles: {r:.2}x; the scene's import: {import_ms:.0} ms\n"
        ));
    }
    if let (Some(d), Some(l)) = (dataset_ratio, labels_ratio) {
        s.push_str(&format!(
            "dataset-1080 / render-1080: {d:.2}x; the frame labelled with every label file / the frame alone: {l:.2}x; the clean pair: {:.0} ms; a sample's start (prewarm): {:.0} ms\n",
            ms_of("dataset-clean").unwrap_or(0.0),
            ms_of("dataset-restart").unwrap_or(0.0)
        ));
    }
    if !b.luminance.is_empty() {
        s.push_str(
            "\nmean luminance per class of surface, realtime / reference (96x54, 64 spp):\n",
        );
        for (case, classes) in &b.luminance {
            let cells: Vec<String> = classes
                .iter()
                .map(|c| format!("{} {:.2}", c.class, c.ratio()))
                .collect();
            s.push_str(&format!("  {case}: {}\n", cells.join(", ")));
        }
    }
    s.push_str("\nper pass, one frame, each pass waited for (ms):\n");
    for Row { label, passes, .. } in rows.iter().skip(1) {
        let split: Vec<String> = passes
            .iter()
            .map(|(n, ms)| format!("{n} {ms:.1}"))
            .collect();
        s.push_str(&format!("  {label}: {}\n", split.join(", ")));
    }
    io.out
        .write_all(s.as_bytes())
        .map_err(|e| Failure::Usage(format!("cannot write to standard output: {e}")))
}
