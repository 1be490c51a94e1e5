//! `rainforge render`: a preset or bundle on the road scene to PNG frames
//! with metadata.

use super::common::*;
use super::flags::RainFlags;
use clap::Args;
use rainforge_presets::Preset;
use rainforge_presets::weather::Weather;
use rainforge_runtime::passes::effects::EffectModule;
use rainforge_runtime::preset::{WeatherFrame, frame_at};
use rainforge_runtime::scene::rig::CameraRig;
use rainforge_runtime::{CameraPreset, Gpu, Material, Renderer};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A built-in preset name, a preset file, or a bundle folder.
    source: String,
    /// Rain flags, instead of the preset's.
    #[command(flatten)]
    rain: RainFlags,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = super::flags::size)]
    size: (u32, u32),
    /// driver, roadside or top, a camera of the scene by name, or ego: the
    /// driver's seat riding along the road at the traffic's speed (in a
    /// scene with lanes of its own: riding its first lane, 9 m behind the
    /// lane's first car), or lane:NAME: riding that lane of the scene from
    /// its start. Default: the preset's camera_path where it has one, else
    /// driver.
    #[arg(long)]
    camera: Option<String>,
    /// A camera path for sequences instead of --camera:
    /// "T:X,Y,Z>TX,TY,TZ[,FOV];..." (seconds from the first frame, the
    /// position and the point looked at, metres; the vertical field of view,
    /// degrees), linear between keys.
    #[arg(long, value_name = "KEYS")]
    camera_path: Option<String>,
    /// A scene to render instead of the built-in street: a glTF file
    /// (.gltf, .glb) or a scene binding (.ron) that names one and binds its
    /// surfaces to graphs. Surfaces named like a road get the preset's
    /// material, the rest the wet layer.
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// Number of frames.
    #[arg(long, default_value_t = 1)]
    frames: u32,
    /// Frames per second of a sequence.
    #[arg(long, default_value_t = 30.0)]
    fps: f32,
    /// Scene seed (buildings, cars), instead of the preset's.
    #[arg(long)]
    seed: Option<u64>,
    /// Leave out the planar reflection.
    #[arg(long)]
    no_reflections: bool,
    /// Leave out the cars.
    #[arg(long)]
    no_cars: bool,
    /// Speed of the traffic in km/h, instead of the preset's (45 by default).
    #[arg(long, value_name = "KMH")]
    car_speed: Option<f32>,
    /// Leave out the effects (rain in the air).
    #[arg(long)]
    no_effects: bool,
    /// Leave out the camera effects: the drops on the lens or windscreen
    /// (the effects whose output draws on the glass, space: lens).
    #[arg(long)]
    no_lens: bool,
    /// How rain is drawn: layered (drops too far away to be a pixel wide
    /// drawn as a rain layer of depth slices, the effect graph's
    /// rain.layer) or full (every drop as a particle: the reference the
    /// layer is held to; slower).
    #[arg(long, value_enum, default_value_t = RainDetail::Layered)]
    rain_detail: RainDetail,
    /// Leave out the water simulations (rain ripples, puddle waves): the
    /// water stays still but for its ambient waves.
    #[arg(long)]
    no_simulation: bool,
    /// The camera's exposure time in seconds (the length of rain streaks).
    #[arg(long, value_name = "S", default_value_t = rainforge_runtime::renderer::DEFAULT_EXPOSURE_S)]
    exposure: f32,
    /// Also write the linear HDR radiance before tone mapping as frame_NNNN.exr.
    #[arg(long)]
    hdr: bool,
    /// Render the reference instead of the realtime frame: a path tracer
    /// from the same scene, cameras, lights and material graphs, with the
    /// frame's effects composited over it as the realtime frame draws
    /// them. Writes frame_NNNN.exr as well.
    #[arg(long)]
    reference: bool,
    /// Samples a pixel of the reference.
    #[arg(long, value_name = "N", default_value_t = 64, requires = "reference")]
    spp: u32,
    /// Stop the reference early once its estimated noise (the standard
    /// error of a pixel's luminance over the image's mean) is at most T.
    #[arg(long, value_name = "T", requires = "reference")]
    noise: Option<f32>,
    /// With --reference: also render the realtime frame (effects off in
    /// both), and say per class of surface the mean luminance of each and
    /// their ratio (on standard error, and as the frame JSON's "compare").
    #[arg(long, requires = "reference")]
    compare: bool,
    /// Output folder for frame_NNNN.png and frame_NNNN.json.
    #[arg(long)]
    out: PathBuf,
    /// Render again into the same folder whenever a file the render reads
    /// changes (the preset or graph, its functions, effects, textures and
    /// fields, the scene): a line per render, until interrupted. A file that
    /// fails to read keeps the last frames, and its error names it.
    #[arg(long)]
    watch: bool,
    /// With --watch: stop after this many renders (for scripts).
    #[arg(long, value_name = "N", requires = "watch")]
    watch_renders: Option<u32>,
}

/// How rain is drawn (`--rain-detail`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum RainDetail {
    /// Near drops as particles, the rest as the effect's rain layer.
    Layered,
    /// Every drop as a particle.
    Full,
}

/// What `render` was asked for, checked and resolved from its flags
/// before anything is rendered or written.
struct RenderSettings {
    preset: Preset,
    material: Material,
    effects: Vec<EffectModule>,
    /// The hash reports name the preset by.
    hash: String,
    /// The preset's weather with the rain flags applied.
    weather: Weather,
    seed: u64,
    traffic: rainforge_runtime::traffic::Traffic,
    size: (u32, u32),
    camera: String,
    camera_path: Option<rainforge_runtime::scene::rig::CameraRig>,
    scene: Option<PathBuf>,
    frames: u32,
    fps: f32,
    exposure: f32,
    reflections: bool,
    cars: bool,
    effects_on: bool,
    /// Every drop drawn as a particle (`--rain-detail full`).
    full_rain_detail: bool,
    simulation: bool,
    hdr: bool,
    /// The reference's samples and noise goal, where it is asked for.
    reference: Option<rainforge_runtime::reference::ReferenceOptions>,
    compare: bool,
    out: PathBuf,
}

impl RenderSettings {
    /// Checks the flags and resolves the source (exit 2 for a bad flag, 1
    /// for an invalid source).
    fn resolve(io: &mut Io, a: &RenderArgs) -> Result<RenderSettings, Failure> {
        if a.frames == 0 || a.frames > 100_000 {
            return Err(Failure::Usage("--frames must be 1 to 100000".into()));
        }
        if !(a.fps.is_finite() && a.fps > 0.0 && a.fps <= 1000.0) {
            return Err(Failure::Usage(
                "--fps must be above 0 and at most 1000".into(),
            ));
        }
        if !(a.exposure.is_finite() && a.exposure > 0.0 && a.exposure <= 1.0) {
            return Err(Failure::Usage(
                "--exposure must be above 0 and at most 1 second".into(),
            ));
        }
        if a.reference && !(1..=65_536).contains(&a.spp) {
            return Err(Failure::Usage("--spp must be 1 to 65536".into()));
        }
        if let Some(t) = a.noise
            && !(t.is_finite() && t > 0.0)
        {
            return Err(Failure::Usage("--noise must be above 0".into()));
        }
        let (preset, mut material, effects, hash) = resolve(io, &a.source)?;
        let mut weather: Weather = preset.weather.clone();
        a.rain.apply(io, &mut weather)?;
        let seed = a.seed.unwrap_or(preset.seed);
        // the fields that follow the preset's seed follow --seed
        material.fields = material.fields.iter().map(|f| f.reseeded(seed)).collect();
        let mut traffic = preset.traffic;
        if let Some(kmh) = a.car_speed {
            traffic.speed_kmh = kmh;
        }
        if let Some(problem) = traffic.check() {
            return Err(Failure::Usage(
                problem.replace("traffic.speed_kmh", "--car-speed"),
            ));
        }
        // --camera-path, or (unless --camera names one) the preset's path
        let camera_path = match (&a.camera_path, &a.camera, &preset.camera_path) {
            (Some(text), _, _) => Some(
                rainforge_runtime::scene::rig::parse_path(text)
                    .map_err(|e| Failure::Usage(format!("--camera-path: {e}")))?,
            ),
            (None, None, Some(text)) => Some(
                rainforge_runtime::scene::rig::parse_path(text).map_err(|e| {
                    let _ = writeln!(io.err, "{}: error: camera_path: {e}", a.source);
                    Failure::Invalid
                })?,
            ),
            _ => None,
        };
        // --scene, or the scene the preset names
        let scene = a
            .scene
            .clone()
            .or_else(|| preset.scene.as_ref().map(PathBuf::from));
        Ok(RenderSettings {
            traffic: rainforge_runtime::traffic::Traffic {
                cars: traffic.cars,
                speed_kmh: traffic.speed_kmh,
            },
            preset,
            material,
            effects: effects
                .into_iter()
                .filter(|m| {
                    !a.no_lens
                        || m.interface
                            .effect
                            .as_ref()
                            .is_none_or(|e| e.space != "lens")
                })
                .collect(),
            hash,
            weather,
            seed,
            size: a.size,
            camera: a.camera.clone().unwrap_or_else(|| "driver".into()),
            camera_path,
            scene,
            frames: a.frames,
            fps: a.fps,
            exposure: a.exposure,
            reflections: !a.no_reflections,
            cars: !a.no_cars,
            effects_on: !a.no_effects,
            full_rain_detail: a.rain_detail == RainDetail::Full,
            simulation: !a.no_simulation,
            hdr: a.hdr || a.reference,
            reference: a
                .reference
                .then(|| rainforge_runtime::reference::ReferenceOptions {
                    spp: a.spp,
                    noise: a.noise,
                    seed,
                    ..Default::default()
                }),
            compare: a.compare,
            out: a.out.clone(),
        })
    }
}

pub fn render(io: &mut Io, a: &RenderArgs) -> Result<(), Failure> {
    if a.watch {
        return watch(io, a);
    }
    let settings = RenderSettings::resolve(io, a)?;
    let source = a.source.as_str();
    run(io, source, &settings)
}

/// `render --watch`: renders, then again after each change to a file the
/// render reads.
fn watch(io: &mut Io, a: &RenderArgs) -> Result<(), Failure> {
    let folders = crate::watch::folders_of(&a.source, a.scene.as_deref());
    if folders.is_empty() {
        return Err(Failure::Usage(format!(
            "--watch watches files: {:?} is a built-in preset (export it, or copy presets/library/{}.ron, and render that)",
            a.source, a.source
        )));
    }
    repeat_on_change(io, "render", &folders, &a.out, a.watch_renders, |io| {
        RenderSettings::resolve(io, a).and_then(|s| run(io, &a.source, &s))
    })
}

/// The renderer of the settings' scene, material, effects and water; an
/// error names the source.
fn renderer_of(
    io: &mut Io,
    gpu: &Gpu,
    source: &str,
    s: &RenderSettings,
) -> Result<(Renderer, CameraRig, rainforge_runtime::Scene), Failure> {
    let rainforge_runtime::scene::file::LoadedScene {
        scene,
        bindings,
        bound,
        ..
    } = scene_of(io, s.scene.as_deref(), s.seed, s.cars.then_some(&s.traffic))?;
    let camera = camera_rig(
        &scene,
        &s.camera,
        s.camera_path.as_ref(),
        s.traffic.speed_kmh,
        s.weather.time,
    )?;
    let (w, h) = s.size;
    let mut invalid = |e: rainforge_runtime::RenderError| {
        let _ = writeln!(io.err, "{source}: error: {e}");
        Failure::Invalid
    };
    let mut renderer = Renderer::with_bindings(gpu, &s.material, &scene, &bindings, &bound, w, h)
        .map_err(&mut invalid)?;
    if s.effects_on {
        renderer
            .set_effects(gpu, &s.effects)
            .map_err(&mut invalid)?;
    }
    renderer
        .set_water(gpu, &s.preset.water, s.seed)
        .map_err(&mut invalid)?;
    Ok((renderer, camera, scene))
}

/// Where each of the material's fields came from, said on standard error
/// and as the frames' `fields` metadata.
fn field_reports(io: &mut Io, renderer: &Renderer) -> Vec<serde_json::Value> {
    renderer
        .field_reports()
        .iter()
        .map(|f| {
            let _ = writeln!(
                io.err,
                "field {:?} ({}x{}, seed {}): {} in {:.0} ms",
                f.name,
                f.size,
                f.size,
                f.seed,
                f.source.name(),
                f.ms
            );
            serde_json::json!({
                "name": f.name,
                "size": f.size,
                "seed": f.seed,
                "key": f.key,
                "from": f.source.name(),
                "ms": f.ms,
            })
        })
        .collect()
}

fn run(io: &mut Io, source: &str, s: &RenderSettings) -> Result<(), Failure> {
    let (w, h) = s.size;
    // the adapter first: a machine that cannot render gets no empty folder
    let gpu = Gpu::new().map_err(|e| Failure::Usage(e.to_string()))?;
    // and the scene: an invalid one gets no folder either
    let (mut renderer, camera, scene) = renderer_of(io, &gpu, source, s)?;
    if s.compare {
        renderer
            .set_labels(&gpu, true)
            .map_err(|e| Failure::Usage(e.to_string()))?;
    }
    std::fs::create_dir_all(&s.out).map_err(|e| io_error("cannot create", &s.out, e))?;
    let adapter = gpu.adapter_name();
    let fields_json = field_reports(io, &renderer);
    let progress = (s.frames > 1).then(|| {
        let bar = indicatif::ProgressBar::new(s.frames as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} frames, {per_sec}, eta {eta}",
            )
            .expect("a valid template"),
        );
        bar
    });
    for k in 0..s.frames {
        let t = s.weather.time + k as f32 / s.fps;
        let WeatherFrame {
            weather: wk,
            derived,
            mut state,
        } = frame_at(&s.weather, t, CameraPreset::Driver, s.reflections);
        // a path's keys (keyed or animated) count from the first frame
        let pose = match &camera {
            CameraRig::Path(_) => camera.at(t - s.weather.time),
            _ => camera.at(t),
        };
        state.camera = pose.camera;
        state.camera_velocity = pose.velocity;
        state.exposure = s.exposure;
        // the reference leaves the effects out: so does what it is compared with
        state.effects = s.effects_on && !s.compare;
        state.full_rain_detail = s.full_rain_detail;
        state.simulation = s.simulation;
        let traced = match &s.reference {
            Some(opts) => Some(reference_frame(io, &gpu, &renderer, &scene, &state, opts)?),
            None => {
                renderer
                    .render(&gpu, &state)
                    .map_err(|e| Failure::Usage(e.to_string()))?;
                None
            }
        };
        let frame = Frame {
            index: k,
            time: t,
            state: &state,
            weather: &wk,
            derived: &derived,
        };
        let mut meta = frame_metadata(&gpu, &renderer, s, &frame, &adapter, &fields_json)?;
        if let (true, Some(img), Some(o)) = (s.compare, &traced, meta.as_object_mut()) {
            let table = compare(io, &gpu, &renderer, img)?;
            o.insert("compare".into(), serde_json::json!(table));
        }
        if let (Some(img), Some(o)) = (&traced, meta.as_object_mut()) {
            o.insert(
                "reference".into(),
                serde_json::json!({
                    "spp": img.spp,
                    "noise": img.noise,
                    "seconds": img.seconds,
                    "samples_per_s": img.spp as f64 * (img.width * img.height) as f64 / img.seconds.max(1e-9),
                    "triangles": img.triangles,
                    "effects": if img.effects { "composited" } else { "none" },
                }),
            );
        }
        write_frame(&gpu, &renderer, s, k, &meta, traced.as_ref())?;
        if let Some(bar) = &progress {
            bar.inc(1);
        }
    }
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    let _ = writeln!(
        io.out,
        "rendered {} frame(s) of {:?} at {w}x{h} on {adapter} to {}",
        s.frames,
        s.preset.name,
        s.out.display()
    );
    Ok(())
}

/// One frame of a render: its number, time, state and weather.
struct Frame<'a> {
    index: u32,
    time: f32,
    state: &'a rainforge_runtime::FrameState,
    weather: &'a Weather,
    derived: &'a rainforge_presets::weather::Derived,
}

/// The frame's `frame_NNNN.json`: the preset, the camera and image, the
/// effects' and simulations' figures, the cars, the weather.
fn frame_metadata(
    gpu: &Gpu,
    renderer: &Renderer,
    s: &RenderSettings,
    f: &Frame,
    adapter: &str,
    fields_json: &[serde_json::Value],
) -> Result<serde_json::Value, Failure> {
    let (w, h) = s.size;
    let effect_stats = renderer
        .effect_stats(gpu)
        .map_err(|e| Failure::Usage(e.to_string()))?;
    let simulation_stats = renderer
        .simulation_stats(gpu)
        .map_err(|e| Failure::Usage(e.to_string()))?;
    let effects_json: serde_json::Map<String, serde_json::Value> = effect_stats
        .iter()
        .map(|(name, s)| {
            let mut json = serde_json::json!({
                    "live": s.live,
                    "represented": s.represented,
                    "drawn": s.drawn,
                    "layer_drops": s.layer_drops.round(),
                    "unseen_drops": s.unseen_drops.round(),
                    "spawned_per_s": s.spawned_per_s,
                    "from_events_per_s": s.from_events_per_s,
                    "events": s.events,
                    "steps": s.steps,
            });
            // a lens effect's births are its drops hitting the glass
            if let (Some(covered), Some(o)) = (s.covered_fraction, json.as_object_mut()) {
                o.insert("impacts_per_s".into(), s.spawned_per_s.into());
                o.insert("covered_fraction".into(), covered.into());
            }
            (name.clone(), json)
        })
        .collect();
    Ok(serde_json::json!({
        "preset": s.preset.name,
        "preset_hash": s.hash,
        "scene": s.scene.as_ref().map(|p| p.display().to_string()),
        "frame": f.index,
        "frame_time_s": f.time,
        "fps": s.fps,
        "seed": s.seed,
        "camera": if s.camera_path.is_some() { "path" } else { s.camera.as_str() },
        "camera_pose": rainforge_runtime::dataset::sample::camera_pose(f.state, w, h),
        "size": [w, h],
        "adapter": adapter,
        "reflections": s.reflections,
        "exposure_s": s.exposure,
        "effects": effects_json,
        "fields": fields_json,
        "simulations": simulation_stats
            .iter()
            .map(|(name, s)| {
                (
                    name.to_string(),
                    serde_json::json!({
                        "impacts_per_s": s.impacts_per_s,
                        "landings_per_s": s.landings_per_s,
                        "grid": s.grid,
                        "steps": s.steps,
                    }),
                )
            })
            .collect::<serde_json::Map<_, _>>(),
        "cars": renderer
            .cars_of(f.state)
            .iter()
            .map(|c| serde_json::json!({
                "id": c.id,
                "lane": renderer.lane_of(c.id),
                "position": c.position.to_array(),
                "forward": c.forward.to_array(),
                "velocity": c.velocity.to_array(),
                "speed_kmh": c.speed_kmh,
                "wheels": c.wheels.iter().map(|w| serde_json::json!({
                    "contact": w.contact.to_array(),
                    "velocity": w.velocity.to_array(),
                    "water_film_mm": w.water_film_mm,
                    "puddle_mm": renderer.puddle_under(f.state, w.contact) * f.state.puddle_depth_mm,
                })).collect::<Vec<_>>(),
            }))
            .collect::<Vec<_>>(),
        "hdr": s.hdr,
        "weather": f.weather,
        "derived": f.derived,
    }))
}

/// Writes frame `k`: its PNG, its EXR when asked, and its metadata (each
/// file atomically).
fn write_frame(
    gpu: &Gpu,
    renderer: &Renderer,
    s: &RenderSettings,
    k: u32,
    meta: &serde_json::Value,
    traced: Option<&rainforge_runtime::reference::ReferenceImage>,
) -> Result<(), Failure> {
    let (w, h) = s.size;
    let image = match traced {
        Some(t) => t.to_rgba(),
        None => renderer
            .read_rgba(gpu)
            .map_err(|e| Failure::Usage(e.to_string()))?,
    };
    let stem = format!("frame_{k:04}");
    let png_path = s.out.join(format!("{stem}.png"));
    write_image(
        &png_path,
        image::DynamicImage::ImageRgba8(image),
        image::ImageFormat::Png,
    )?;
    if s.hdr {
        let exr_path = s.out.join(format!("{stem}.exr"));
        let radiance = match traced {
            Some(t) => t.radiance.iter().map(|c| [c[0], c[1], c[2], 1.0]).collect(),
            None => renderer
                .read_hdr(gpu)
                .map_err(|e| Failure::Usage(e.to_string()))?,
        };
        let flat: Vec<f32> = radiance
            .iter()
            .flat_map(|p| [p[0], p[1], p[2], 1.0])
            .collect();
        let img = image::Rgba32FImage::from_raw(w, h, flat).expect("one value per channel");
        write_image(
            &exr_path,
            image::DynamicImage::ImageRgba32F(img),
            image::ImageFormat::OpenExr,
        )?;
    }
    let json_path = s.out.join(format!("{stem}.json"));
    let text = serde_json::to_string_pretty(meta).expect("metadata serialises") + "\n";
    crate::write_atomic(&json_path, text.as_bytes())
        .map_err(|e| io_error("cannot write", &json_path, e))
}

/// The reference of one frame, with a progress bar of its samples.
fn reference_frame(
    io: &mut Io,
    gpu: &Gpu,
    renderer: &Renderer,
    scene: &rainforge_runtime::Scene,
    state: &rainforge_runtime::FrameState,
    opts: &rainforge_runtime::reference::ReferenceOptions,
) -> Result<rainforge_runtime::reference::ReferenceImage, Failure> {
    let bar = indicatif::ProgressBar::new(opts.spp as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} samples, {per_sec}, eta {eta}",
        )
        .expect("a valid template"),
    );
    let img = rainforge_runtime::reference::render_reference(
        gpu,
        renderer,
        scene,
        state,
        opts,
        &mut |done, _| bar.set_position(done as u64),
    )
    .map_err(|e| Failure::Usage(e.to_string()))?;
    bar.finish_and_clear();
    let (w, h) = (img.width, img.height);
    let _ = writeln!(
        io.err,
        "reference: {} samples a pixel in {:.1} s ({:.0} samples/s), noise {}",
        img.spp,
        img.seconds,
        img.spp as f64 * (w * h) as f64 / img.seconds.max(1e-9),
        img.noise
            .map_or("unknown from one sample".into(), |n| format!("{n:.3}"))
    );
    Ok(img)
}

/// The realtime frame (rendered before the reference, of the same state)
/// against the reference, per class of surface; a table on standard error.
fn compare(
    io: &mut Io,
    gpu: &Gpu,
    renderer: &Renderer,
    img: &rainforge_runtime::reference::ReferenceImage,
) -> Result<Vec<serde_json::Value>, Failure> {
    let usage = |e: rainforge_runtime::RenderError| Failure::Usage(e.to_string());
    let hdr = renderer.read_hdr(gpu).map_err(usage)?;
    let labels = renderer.read_labels(gpu).map_err(usage)?;
    let table =
        rainforge_runtime::reference::luminance_by_class(&labels.ids, &hdr, &img.radiance, 1);
    let _ = writeln!(
        io.err,
        "{:<14} {:>7} {:>10} {:>10} {:>6}",
        "class", "pixels", "realtime", "reference", "ratio"
    );
    for c in &table {
        let _ = writeln!(
            io.err,
            "{:<14} {:>7} {:>10.4} {:>10.4} {:>6.2}",
            c.class,
            c.pixels,
            c.realtime,
            c.reference,
            c.ratio()
        );
    }
    Ok(table
        .iter()
        .map(|c| {
            serde_json::json!({
                "class": c.class,
                "pixels": c.pixels,
                "realtime": c.realtime,
                "reference": c.reference,
                "ratio": c.ratio(),
            })
        })
        .collect())
}
