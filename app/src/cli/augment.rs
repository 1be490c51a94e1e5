//! `rainforge augment SPEC --out DIR`: rain on frames recorded elsewhere
//! (CARLA's or KITTI's camera folders), written as `dataset` writes its
//! samples: a file stem per frame in the split `frames`, a record each,
//! resumable and sharded, merged into `metadata.jsonl`.

use super::common::*;
use super::dataset::{folder_error, memory_mib, merge};
use clap::Args;
use rainforge_presets::augment::AugmentSpec;
use rainforge_runtime::augment::{self, Augmenter, Shot, input};
use rainforge_runtime::dataset::{columns, folder, shard};
use std::path::{Path, PathBuf};

/// The split an augmented folder's frames are in.
pub const SPLIT: &str = "frames";

#[derive(Args, Debug)]
pub struct AugmentArgs {
    /// The augment spec (RON; see examples/carla/).
    spec: PathBuf,
    /// The folder the augmented frames go to.
    #[arg(long)]
    out: PathBuf,
    /// Only the first N frames (in the order of their file names).
    #[arg(long, value_name = "N")]
    frames: Option<u64>,
    /// Only the frames whose number % N == K (or the cluster's index, as
    /// for `dataset`).
    #[arg(long, value_name = "K/N", value_parser = shard::parse)]
    shard: Option<(u64, u64)>,
    /// Replace what another spec wrote into the folder.
    #[arg(long)]
    force: bool,
    /// One JSON line per finished frame on standard output instead of a
    /// progress bar.
    #[arg(long)]
    log_json: bool,
}

/// The files a frame writes: (suffix, what it holds).
pub const FILES: [(&str, &str); 5] = [
    (
        "",
        "the frame with the rain: the road and pavement wet, fog, rain, splashes, lens drops",
    ),
    (
        "_wet",
        "the same frame without its particles: wet and fogged",
    ),
    (
        "_rain",
        "16-bit opacity of the world's effects (65535: opaque)",
    ),
    ("_lens", "16-bit opacity of the drops on the glass"),
    (
        "_water",
        "16-bit RGB: wetness x 65535, standing water in µm, 0",
    ),
];

pub fn augment(io: &mut Io, a: &AugmentArgs) -> Result<(), Failure> {
    let started = std::time::Instant::now();
    let spec_path = &a.spec;
    let text =
        std::fs::read_to_string(spec_path).map_err(|e| io_error("cannot read", spec_path, e))?;
    let spec = AugmentSpec::from_ron(&text).map_err(|e| {
        let _ = writeln!(io.err, "{}: error: {e}", spec_path.display());
        Failure::Invalid
    })?;
    let base = spec_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let frames_dir = base.join(&spec.frames);
    let mut frames = input::list(&frames_dir, &spec).map_err(|e| Failure::Usage(e.to_string()))?;
    if let Some(n) = a.frames {
        frames.truncate(n as usize);
    }
    if frames.is_empty() {
        let _ = writeln!(
            io.err,
            "{}: error: no RGB images in {}",
            spec_path.display(),
            frames_dir.join(&spec.rgb).display()
        );
        return Err(Failure::Invalid);
    }
    let poses = match &spec.poses {
        Some(p) => Some(input::read_poses(&frames_dir.join(p)).map_err(|e| {
            let _ = writeln!(io.err, "{e}");
            if e.io {
                Failure::Usage(String::new())
            } else {
                Failure::Invalid
            }
        })?),
        None => None,
    };
    if let Some(p) = &poses
        && let Some(f) = frames.iter().find(|f| !p.contains_key(&f.stem))
    {
        let _ = writeln!(
            io.err,
            "{}: error: frame {}: no pose for it",
            frames_dir
                .join(spec.poses.as_deref().unwrap_or_default())
                .display(),
            f.stem
        );
        return Err(Failure::Invalid);
    }
    // a preset beside the spec, else a built-in one
    let preset_path = base.join(&spec.preset);
    let preset_source = if preset_path.exists() {
        preset_path.display().to_string()
    } else {
        spec.preset.clone()
    };
    let source = rainforge_runtime::preset::resolve_source(&preset_source).map_err(|e| {
        let _ = writeln!(io.err, "{}: error: preset: {e}", spec_path.display());
        Failure::Invalid
    })?;
    let gpu = rainforge_runtime::Gpu::new().map_err(|e| Failure::Usage(e.to_string()))?;
    let (k, n) = match a.shard {
        Some(s) => s,
        None => shard::of_env(|k| std::env::var(k).ok())
            .map_err(Failure::Usage)?
            .map_or((0, 1), |(s, _)| s),
    };
    let total = frames.len() as u64;
    claim_folder(io, a, &spec, total)?;
    let todo: Vec<(u64, &input::FrameFiles)> = frames
        .iter()
        .enumerate()
        .map(|(i, f)| (i as u64, f))
        .filter(|(i, _)| i % n == k && !folder::complete(&a.out, *i))
        .collect();
    let own = (0..total).filter(|i| i % n == k).count();
    let skipped = own - todo.len();
    let mut augmenter: Option<Augmenter> = None;
    let progress = (!a.log_json).then(|| {
        let bar = indicatif::ProgressBar::new(todo.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} frames, {per_sec}, eta {eta}",
            )
            .expect("a valid template"),
        );
        bar
    });
    let mut failed = Vec::new();
    let mut previous: Option<(u64, glam::Vec3)> = None;
    for (done, (id, files)) in todo.iter().enumerate() {
        let t0 = std::time::Instant::now();
        let frame = match input::read(files, &spec) {
            Ok(f) => f,
            Err(e) => {
                // nothing is written for it; the others go on
                let _ = writeln!(io.err, "{e}");
                failed.push(files.stem.clone());
                continue;
            }
        };
        let aug = match &mut augmenter {
            Some(x) => x,
            None => augmenter.insert(
                Augmenter::new(&gpu, &source, frame.width, frame.height).map_err(|e| {
                    let _ = writeln!(io.err, "{}: error: {e}", spec_path.display());
                    Failure::Invalid
                })?,
            ),
        };
        let projection = augment::projection(spec.intrinsics, frame.width, frame.height);
        let (camera_to_world, height) = match &poses {
            Some(p) => (p[&files.stem], None),
            None => {
                let h = augment::road_height(&frame, projection).unwrap_or(spec.camera_height_m);
                (augment::level_camera(h), Some(h))
            }
        };
        let position = camera_to_world.w_axis.truncate();
        let sequence = poses.is_some();
        let follows = sequence && previous.is_some_and(|(p, _)| p + 1 == *id);
        let velocity = match previous {
            Some((p, at)) if follows && p + 1 == *id => (position - at) * spec.fps,
            _ => glam::Vec3::ZERO,
        };
        let time = if sequence {
            spec.time_s + *id as f32 / spec.fps
        } else {
            spec.time_s
        };
        let shot = Shot {
            camera_to_world,
            projection,
            time,
            velocity,
            follows,
            // a frame that stands alone has rain of its own
            seed: if sequence {
                spec.seed
            } else {
                spec.seed ^ id.wrapping_mul(0x9E37_79B9_7F4A_7C15)
            },
        };
        let out = aug.frame(&frame, &shot, &spec).map_err(|e| {
            let _ = writeln!(
                io.err,
                "{}: frame {}: error: {e}",
                files.rgb.display(),
                files.stem
            );
            Failure::Invalid
        })?;
        previous = Some((*id, position));
        let (weather, derived) = aug.looks().weather_of(&aug.host_frame(&shot, &spec));
        write_frame(
            a,
            &spec,
            *id,
            files,
            &frame,
            &out,
            (&weather, &derived),
            (position, height),
        )?;
        if let Some(bar) = &progress {
            bar.inc(1);
        } else {
            let line = serde_json::json!({
                "event": "frame",
                "id": id,
                "frame": files.stem,
                "seconds": t0.elapsed().as_secs_f64(),
                "done": done + 1,
                "of": todo.len(),
                "shard": [k, n],
                "rss_mib": memory_mib("VmRSS"),
            });
            let _ = writeln!(io.out, "{line}");
        }
    }
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    let adapter = augmenter
        .as_ref()
        .map(|x| x.adapter_name())
        .unwrap_or_default();
    let _ = writeln!(
        io.err,
        "augmented {} frame(s) of shard {k}/{n} ({skipped} already complete, {} refused) on {adapter} in {:.1} s (peak memory {})",
        todo.len() - failed.len(),
        failed.len(),
        started.elapsed().as_secs_f64(),
        memory_mib("VmHWM").map_or("unknown".into(), |m| format!("{m:.0} MiB")),
    );
    if !failed.is_empty() {
        let _ = writeln!(
            io.err,
            "{}: error: {} frame(s) refused: {}",
            spec_path.display(),
            failed.len(),
            failed.join(" ")
        );
        return Err(Failure::Invalid);
    }
    if n == 1 {
        merge(io, &a.out, Some(total), a.log_json)?;
    } else {
        let _ = writeln!(
            io.err,
            "when every shard is done: rainforge dataset merge {}",
            a.out.display()
        );
    }
    Ok(())
}

/// Checks an augment spec as a run does before it reads a frame: its
/// preset resolves; a summary with the frames its folder holds.
pub(super) fn check_spec(
    io: &mut Io,
    path: &Path,
    spec: &AugmentSpec,
    base: &Path,
) -> Result<String, Failure> {
    let preset_path = base.join(&spec.preset);
    let source = if preset_path.exists() {
        preset_path.display().to_string()
    } else {
        spec.preset.clone()
    };
    if let Err(e) = rainforge_runtime::preset::resolve_source(&source) {
        let _ = writeln!(io.err, "{}: error: preset: {e}", path.display());
        return Err(Failure::Invalid);
    }
    let dir = base.join(&spec.frames);
    let frames = match input::list(&dir, spec) {
        Ok(f) => format!("{} frames in {}", f.len(), dir.join(&spec.rgb).display()),
        Err(_) => format!("no frames yet at {}", dir.join(&spec.rgb).display()),
    };
    Ok(format!("an augment spec: {} over {frames}", spec.preset))
}

/// Writes `dataset.json`, or checks that the folder holds frames of this
/// spec (another needs --force, which clears it).
fn claim_folder(
    io: &mut Io,
    a: &AugmentArgs,
    spec: &AugmentSpec,
    frames: u64,
) -> Result<(), Failure> {
    let path = a.out.join("dataset.json");
    let identity = format!("augment:{}", spec.identity());
    if let Ok(old) = folder::dataset_json(&a.out) {
        let same = old["identity"].as_str() == Some(identity.as_str());
        if !same && !a.force {
            let _ = writeln!(
                io.err,
                "{}: error: {} holds frames of another spec (from {}); choose another --out, or --force to replace it",
                a.spec.display(),
                a.out.display(),
                old["spec_file"].as_str().unwrap_or("unknown")
            );
            return Err(Failure::Invalid);
        }
        if !same {
            let _ = std::fs::remove_dir_all(a.out.join(SPLIT));
            let _ = std::fs::remove_dir_all(a.out.join(".rainforge"));
        }
    }
    let mut described = serde_json::to_value(spec).expect("a spec serialises");
    described["samples"] = frames.into();
    described["splits"] = serde_json::json!([{"name": SPLIT, "fraction": 1.0}]);
    let doc = serde_json::json!({
        "identity": identity,
        "kind": "augment",
        "spec_file": a.spec.display().to_string(),
        "spec": described,
        "rainforge_version": env!("CARGO_PKG_VERSION"),
        "files": FILES.iter().map(|(suffix, what)| serde_json::json!({"suffix": suffix, "what": what})).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&doc).expect("serialises") + "\n";
    crate::write_atomic(&path, text.as_bytes()).map_err(|e| io_error("cannot write", &path, e))
}

#[allow(clippy::too_many_arguments)]
fn write_frame(
    a: &AugmentArgs,
    spec: &AugmentSpec,
    id: u64,
    files: &input::FrameFiles,
    frame: &input::FrameInput,
    out: &augment::Augmented,
    (weather, derived): (
        &rainforge_presets::Weather,
        &rainforge_presets::weather::Derived,
    ),
    (position, height): (glam::Vec3, Option<f32>),
) -> Result<(), Failure> {
    let (w, h) = (frame.width, frame.height);
    let sixteen = |v: &[f32], scale: f32| -> Vec<u16> {
        v.iter()
            .map(|x| (x * scale).round().clamp(0.0, 65535.0) as u16)
            .collect()
    };
    let png = |img: image::DynamicImage| {
        rainforge_runtime::dataset::sample::encode_png(img)
            .map_err(|e| Failure::Usage(format!("encoding frame {}: {e}", files.stem)))
    };
    let gray = |v: Vec<u16>| {
        image::DynamicImage::ImageLuma16(
            image::ImageBuffer::from_raw(w, h, v).expect("a value per pixel"),
        )
    };
    let water: Vec<u16> = sixteen(&out.wetness, 65535.0)
        .into_iter()
        .zip(sixteen(&out.water_mm, 1000.0))
        .flat_map(|(a, b)| [a, b, 0])
        .collect();
    let stem = &files.stem;
    let named: Vec<(String, Vec<u8>)> = vec![
        (
            format!("{stem}.png"),
            png(image::DynamicImage::ImageRgba8(out.image.clone()))?,
        ),
        (
            format!("{stem}_wet.png"),
            png(image::DynamicImage::ImageRgba8(out.wet_image.clone()))?,
        ),
        (
            format!("{stem}_rain.png"),
            png(gray(sixteen(&out.masks.rain, 65535.0)))?,
        ),
        (
            format!("{stem}_lens.png"),
            png(gray(sixteen(&out.masks.lens, 65535.0)))?,
        ),
        (
            format!("{stem}_water.png"),
            png(image::DynamicImage::ImageRgb16(
                image::ImageBuffer::from_raw(w, h, water).expect("three values per pixel"),
            ))?,
        ),
    ];
    let keys = [
        "file_name",
        "wet_file_name",
        "rain_file_name",
        "lens_file_name",
        "water_file_name",
    ];
    let names: Vec<String> = out.effects.iter().map(|(n, _)| n.clone()).collect();
    let covered = |v: &[f32]| {
        v.iter()
            .filter(|x| **x > rainforge_runtime::dataset::EFFECT_OPACITY)
            .count()
    };
    let row = serde_json::json!({
        "id": id,
        "split": SPLIT,
        "file_name": format!("{stem}.png"),
        "frame": stem,
        "source": files.rgb.display().to_string(),
        "preset": spec.preset,
        "seed": spec.seed,
        "size": [w, h],
        "weather": columns::weather_columns(weather, derived),
        "effects": columns::effects_columns(&names, &out.effects),
        "rain_pixels": covered(&out.masks.rain),
        "lens_pixels": covered(&out.masks.lens),
        "wet_pixels": out.wetness.iter().filter(|x| **x > 0.05).count(),
        // -1 where a pose placed the camera
        "camera_height_m": height.unwrap_or(-1.0),
        "camera_position": position.to_array(),
        // the rain moved on from the frame before (a sequence with poses)
        "follows": out.followed,
        "exposure": rainforge_runtime::frame::uniforms::exposure_of(&out.state),
        "files": keys.iter().zip(&named).map(|(k, (name, bytes))| (k.to_string(), serde_json::json!({
            "path": name,
            "bytes": bytes.len(),
            "sha256": folder::sha256(bytes),
        }))).collect::<serde_json::Map<_, _>>(),
    });
    folder::write_sample(&a.out, SPLIT, id, &named, &row).map_err(folder_error)
}
