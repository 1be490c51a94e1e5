//! `rainforge dataset`: samples of a spec rendered with their labels, one
//! file stem per sample in a folder per split, resumable and sharded;
//! `dataset merge` joins what shards wrote; `--verify` re-checks it.
//!
//! A folder holds `dataset.json` (the spec, the class table, the palette,
//! the encodings), a folder per split with each sample's files and (after
//! a merge) its `metadata.jsonl`, and `.rainforge/records/NNNNNN.json`: a
//! sample's metadata row, written (atomically) after all its files. A
//! sample is complete when its record is there and names files of the
//! sizes it recorded; a rerun skips complete samples and redoes the rest.

use super::common::*;
use clap::{Args, Subcommand};
use rainforge_presets::weather::Weather;
use rainforge_runtime::dataset::folder::{self, FolderError, complete, is_plain, sha256};
use rainforge_runtime::dataset::sample::{self, FILE_DOCS, clean_state, file_key, sample_files};
use rainforge_runtime::dataset::spec::{Sample, Spec};
use rainforge_runtime::dataset::{classes, columns, shard};
use rainforge_runtime::preset::{WeatherFrame, frame_at};
use rainforge_runtime::scene::rig::CameraRig;
use rainforge_runtime::{CameraPreset, Gpu, Renderer};
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct DatasetArgs {
    #[command(subcommand)]
    command: Option<DatasetCommand>,
    /// The dataset spec (RON; see examples/datasets/).
    spec: Option<PathBuf>,
    /// The dataset's folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Render this many samples instead of the spec's count (ids 0 up).
    #[arg(long)]
    samples: Option<u64>,
    /// Image size instead of the spec's, WIDTHxHEIGHT.
    #[arg(long, value_parser = super::flags::size)]
    size: Option<(u32, u32)>,
    /// A scene for every sample instead of the spec's (a glTF file or a
    /// scene binding).
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// Render only the samples whose id % N == K. Without it the shard is
    /// JOB_COMPLETION_INDEX of RAINFORGE_SHARDS (a Kubernetes Indexed Job),
    /// or SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT (a Slurm array,
    /// counted from SLURM_ARRAY_TASK_MIN), else the whole dataset.
    #[arg(long, value_name = "K/N", value_parser = rainforge_runtime::dataset::shard::parse)]
    shard: Option<(u64, u64)>,
    /// Replace a dataset of another spec in the folder.
    #[arg(long)]
    force: bool,
    /// One JSON line per finished sample on standard output instead of a
    /// progress bar.
    #[arg(long)]
    log_json: bool,
    /// Check every recorded file's size and hash instead of rendering; list
    /// what is missing or changed.
    #[arg(long)]
    verify: bool,
}

#[derive(Subcommand, Debug)]
enum DatasetCommand {
    /// Join the samples every shard wrote into one metadata.jsonl per
    /// split, sorted by id, naming every missing sample.
    Merge {
        /// The dataset's folder.
        dir: PathBuf,
    },
}

pub fn dataset(io: &mut Io, a: &DatasetArgs) -> Result<(), Failure> {
    if let Some(DatasetCommand::Merge { dir }) = &a.command {
        return merge(io, dir, None, false);
    }
    let (Some(spec_path), Some(out)) = (&a.spec, &a.out) else {
        return Err(Failure::Usage(
            "give a spec and --out DIR (`rainforge dataset SPEC.ron --out DIR`), or `rainforge dataset merge DIR`".into(),
        ));
    };
    if a.verify {
        return verify(io, out);
    }
    let job = Job::resolve(io, a, spec_path, out)?;
    job.run(io)
}

/// Checks the spec at `path` as a run does before it renders anything (its
/// fields, its presets, its cameras on its scenes); a summary of it, or
/// its errors printed naming the file and field.
pub(crate) fn check_spec(io: &mut Io, path: &Path) -> Result<String, Failure> {
    let a = DatasetArgs {
        command: None,
        spec: Some(path.to_path_buf()),
        out: None,
        samples: None,
        size: None,
        scene: None,
        shard: None,
        force: false,
        log_json: false,
        verify: false,
    };
    let job = Job::resolve(io, &a, path, Path::new("")).map_err(|e| match e {
        Failure::Usage(m) => {
            let _ = writeln!(io.err, "{}: error: {m}", path.display());
            Failure::Invalid
        }
        other => other,
    })?;
    let s = &job.spec;
    Ok(format!(
        "{} samples at {}x{} of {} ({} splits)",
        s.samples,
        s.size.0,
        s.size.1,
        s.presets.join(", "),
        s.splits.len()
    ))
}

/// What a run renders: the spec (with the flags' overrides), its presets
/// resolved, the shard.
struct Job {
    spec: Spec,
    spec_path: PathBuf,
    presets: Vec<(String, Resolved)>,
    /// Every effect of every preset, sorted: the effect columns of a row.
    effect_names: Vec<String>,
    scene: Option<PathBuf>,
    out: PathBuf,
    shard: (u64, u64),
    force: bool,
    log_json: bool,
}

impl Job {
    fn resolve(io: &mut Io, a: &DatasetArgs, spec_path: &Path, out: &Path) -> Result<Job, Failure> {
        let text = std::fs::read_to_string(spec_path)
            .map_err(|e| io_error("cannot read", spec_path, e))?;
        let invalid = |io: &mut Io, e: &dyn std::fmt::Display| {
            let _ = writeln!(io.err, "{}: error: {e}", spec_path.display());
            Failure::Invalid
        };
        let mut spec = Spec::from_ron(&text).map_err(|e| invalid(io, &e))?;
        if let Some(n) = a.samples {
            spec.samples = n;
        }
        if let Some(size) = a.size {
            spec.size = size;
        }
        spec.check().map_err(|e| {
            Failure::Usage(
                e.to_string()
                    .replace("samples:", "--samples:")
                    .replace("size:", "--size:"),
            )
        })?;
        let base = spec_path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut presets = Vec::new();
        for (i, name) in spec.presets.iter().enumerate() {
            let beside = base.join(name);
            let source = if beside.exists() {
                beside.to_string_lossy().to_string()
            } else if rainforge_presets::library::get(name).is_some() {
                name.clone()
            } else {
                return Err(invalid(
                    io,
                    &format!(
                        "presets[{i}]: unknown preset {name:?}: neither a file beside the spec nor a built-in preset ({})",
                        rainforge_presets::library::names().join(", ")
                    ),
                ));
            };
            let resolved = resolve(io, &source).map_err(|e| match e {
                Failure::Usage(m) => invalid(io, &format!("presets[{i}]: {m}")),
                other => other,
            })?;
            presets.push((source, resolved));
        }
        for (i, c) in spec.cameras.iter().enumerate() {
            if c.trim().is_empty() {
                return Err(invalid(io, &format!("cameras[{i}]: an empty camera name")));
            }
        }
        let scene = a
            .scene
            .clone()
            .or_else(|| spec.scene.as_ref().map(|s| base.join(s)));
        if let Some(s) = &scene
            && !s.exists()
        {
            let field = if a.scene.is_some() {
                "--scene"
            } else {
                "scene"
            };
            return Err(invalid(
                io,
                &format!("{field}: {} does not exist", s.display()),
            ));
        }
        // every camera on every scene a sample can draw on, before the
        // folder is claimed
        let mut scenes: Vec<Option<PathBuf>> = Vec::new();
        for (_, (preset, ..)) in &presets {
            let s = scene
                .clone()
                .or_else(|| preset.scene.as_ref().map(PathBuf::from));
            if !scenes.contains(&s) {
                scenes.push(s);
            }
        }
        for path in &scenes {
            let loaded = scene_of(io, path.as_deref(), 1, None)?.scene;
            for (i, c) in spec.cameras.iter().enumerate() {
                if let Err(m) = rainforge_runtime::scene::rig::rig_of(&loaded, c, 50.0, 0.0) {
                    let on = path
                        .as_ref()
                        .map_or("the built-in street".to_string(), |p| {
                            p.display().to_string()
                        });
                    return Err(invalid(io, &format!("cameras[{i}]: {m} (on {on})")));
                }
            }
        }
        // a scene given on the command line is part of what the samples are
        if let Some(s) = &a.scene {
            spec.scene = Some(s.display().to_string());
        }
        let shard = match a.shard {
            Some(s) => {
                let _ = writeln!(io.err, "shard {}/{} (from --shard)", s.0, s.1);
                s
            }
            None => match shard::of_env(|k| std::env::var(k).ok()).map_err(Failure::Usage)? {
                Some((s, from)) => {
                    let _ = writeln!(io.err, "shard {}/{} (from {from})", s.0, s.1);
                    s
                }
                None => (0, 1),
            },
        };
        let effect_names: std::collections::BTreeSet<String> = presets
            .iter()
            .flat_map(|(_, (_, _, effects, _))| effects.iter().map(|e| e.name.clone()))
            .collect();
        Ok(Job {
            spec,
            spec_path: spec_path.to_path_buf(),
            presets,
            effect_names: effect_names.into_iter().collect(),
            scene,
            out: out.to_path_buf(),
            shard,
            force: a.force,
            log_json: a.log_json,
        })
    }

    fn run(&self, io: &mut Io) -> Result<(), Failure> {
        let started = std::time::Instant::now();
        // the adapter first: a machine that cannot render gets no folder
        let gpu = Gpu::new().map_err(|e| Failure::Usage(e.to_string()))?;
        self.claim_folder(io)?;
        let (k, n) = self.shard;
        let mut todo: Vec<Sample> = (0..self.spec.samples)
            .filter(|id| id % n == k)
            .filter(|id| !complete(&self.out, *id))
            .map(|id| self.spec.sample(id))
            .collect();
        let own = (0..self.spec.samples).filter(|id| id % n == k).count();
        let skipped = own - todo.len();
        // each renderer is built once: the samples that share one in a row
        todo.sort_by_key(|s| (self.key_of(s), s.id));
        let progress = (!self.log_json).then(|| {
            let bar = indicatif::ProgressBar::new(todo.len() as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} samples, {per_sec}, eta {eta}",
                )
                .expect("a valid template"),
            );
            bar
        });
        let adapter = gpu.adapter_name();
        let mut built: Option<(Key, Built)> = None;
        let mut first_sample = None;
        for (done, sample) in todo.iter().enumerate() {
            let t0 = std::time::Instant::now();
            let key = self.key_of(sample);
            if built.as_ref().map(|(k, _)| k) != Some(&key) {
                if let Some((old, _)) = built.take() {
                    // the samples run in the order of their renderers: a
                    // preset's field bakes at a seed are not asked for
                    // again once the next renderer has another (the disk
                    // cache keeps them)
                    if (old.preset, old.seed) != (key.preset, key.seed) {
                        rainforge_runtime::fields::forget_memory();
                    }
                    release_freed_memory();
                }
                built = Some((key, self.build(io, &gpu, &key)?));
            }
            let b = &built.as_ref().expect("built above").1;
            let files = self.render_sample(&gpu, b, sample, &adapter)?;
            self.write_sample(sample, files)?;
            // what the sample's images and their encoding took goes back
            // too (each encoder thread frees into a heap arena of its own)
            release_freed_memory();
            let seconds = t0.elapsed().as_secs_f64();
            first_sample.get_or_insert(started.elapsed().as_secs_f64());
            if let Some(bar) = &progress {
                bar.inc(1);
            } else {
                let line = serde_json::json!({
                    "event": "sample",
                    "id": sample.id,
                    "split": sample.split,
                    "seconds": seconds,
                    "done": done + 1,
                    "of": todo.len(),
                    "shard": [k, n],
                    "rss_mib": memory_mib("VmRSS"),
                    "peak_mib": memory_mib("VmHWM"),
                });
                let _ = writeln!(io.out, "{line}");
            }
        }
        if let Some(bar) = progress {
            bar.finish_and_clear();
        }
        let total = started.elapsed().as_secs_f64();
        let _ = writeln!(
            io.err,
            "rendered {} sample(s) of shard {k}/{n} ({skipped} already complete) at {}x{} on {adapter} in {total:.1} s (the first done at {:.1} s; peak memory {})",
            todo.len(),
            self.spec.size.0,
            self.spec.size.1,
            first_sample.unwrap_or(0.0),
            memory_mib("VmHWM").map_or("unknown".into(), |m| format!("{m:.0} MiB")),
        );
        if n == 1 {
            // the samples this run was asked for
            // (its summary on standard error: standard output is the log's)
            merge(io, &self.out, Some(self.spec.samples), self.log_json)?;
        } else {
            let _ = writeln!(
                io.err,
                "when every shard is done: rainforge dataset merge {}",
                self.out.display()
            );
        }
        Ok(())
    }

    /// Writes `dataset.json`, or checks that the folder's is of the same
    /// spec (refused unless --force, which starts the folder again).
    fn claim_folder(&self, io: &mut Io) -> Result<(), Failure> {
        let path = self.out.join("dataset.json");
        let identity = self.spec.identity();
        if let Ok(text) = std::fs::read_to_string(&path) {
            let old: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
            let same = old["identity"].as_str() == Some(identity.as_str());
            if !same && !self.force {
                let mut differs = self.spec.differences(&old["spec"]);
                if differs.is_empty() {
                    differs.push("the version of the spec format".into());
                }
                let _ = writeln!(
                    io.err,
                    "{}: error: {} holds a dataset of another spec (from {}); they differ in {}; choose another --out, or --force to replace it",
                    self.spec_path.display(),
                    self.out.display(),
                    old["spec_file"].as_str().unwrap_or("unknown"),
                    differs.join("; ")
                );
                return Err(Failure::Invalid);
            }
            if !same {
                // the old dataset's samples and records go
                for split in old["spec"]["splits"].as_array().into_iter().flatten() {
                    if let Some(name) = split["name"].as_str()
                        && is_plain(name)
                    {
                        let _ = std::fs::remove_dir_all(self.out.join(name));
                    }
                }
                let _ = std::fs::remove_dir_all(self.out.join(".rainforge"));
            }
        }
        let mut spec = self.spec.clone();
        // the count is the largest asked for
        if let Ok(text) = std::fs::read_to_string(&path)
            && let Ok(old) = serde_json::from_str::<serde_json::Value>(&text)
            && old["identity"].as_str() == Some(identity.as_str())
        {
            spec.samples = spec
                .samples
                .max(old["spec"]["samples"].as_u64().unwrap_or(0));
        }
        let doc = serde_json::json!({
            "identity": identity,
            "spec_file": self.spec_path.display().to_string(),
            "spec": spec,
            "rainforge_version": env!("CARGO_PKG_VERSION"),
            "classes": classes::CLASSES,
            "palette": classes::CLASSES.iter().map(|c| c.color).collect::<Vec<_>>(),
            "files": FILE_DOCS.iter().map(|(c, suffix, doc)| serde_json::json!({"column": c, "suffix": suffix, "what": doc})).collect::<Vec<_>>(),
            "thresholds": {
                "lane_marking_albedo": rainforge_runtime::dataset::PAINT_ALBEDO,
                "puddle_water_depth": rainforge_runtime::dataset::PUDDLE_WATER,
                "effect_opacity": rainforge_runtime::dataset::EFFECT_OPACITY,
                "glow_share": rainforge_runtime::dataset::GLOW_SHARE,
            },
        });
        let text = serde_json::to_string_pretty(&doc).expect("serialises") + "\n";
        crate::write_atomic(&path, text.as_bytes()).map_err(|e| io_error("cannot write", &path, e))
    }

    /// The renderer a sample needs: its preset, scene seed and cars.
    fn key_of(&self, s: &Sample) -> Key {
        let preset = &self.presets[s.preset].1.0;
        Key {
            preset: s.preset,
            seed: s.scene_seed.unwrap_or(preset.seed),
            cars: s.cars.unwrap_or(preset.traffic.cars),
        }
    }

    fn build(&self, io: &mut Io, gpu: &Gpu, key: &Key) -> Result<Built, Failure> {
        let (source, (preset, material, effects, hash)) = &self.presets[key.preset];
        let mut material = material.clone();
        material.fields = material
            .fields
            .iter()
            .map(|f| f.reseeded(key.seed))
            .collect();
        let traffic = rainforge_runtime::traffic::Traffic {
            cars: key.cars,
            speed_kmh: preset.traffic.speed_kmh,
        };
        let scene_path = self
            .scene
            .clone()
            .or_else(|| preset.scene.as_ref().map(PathBuf::from));
        let rainforge_runtime::scene::file::LoadedScene {
            scene,
            bindings,
            bound,
            ..
        } = scene_of(
            io,
            scene_path.as_deref(),
            key.seed,
            (key.cars > 0).then_some(&traffic),
        )?;
        let (w, h) = self.spec.size;
        let mut invalid = |e: rainforge_runtime::RenderError| {
            let _ = writeln!(io.err, "{source}: error: {e}");
            Failure::Invalid
        };
        let mut renderer = Renderer::with_bindings(gpu, &material, &scene, &bindings, &bound, w, h)
            .map_err(&mut invalid)?;
        renderer.set_effects(gpu, effects).map_err(&mut invalid)?;
        renderer
            .set_water(gpu, &preset.water, key.seed)
            .map_err(&mut invalid)?;
        renderer.set_labels(gpu, true).map_err(&mut invalid)?;
        Ok(Built {
            renderer,
            scene,
            scene_path,
            preset: preset.clone(),
            hash: hash.clone(),
        })
    }

    /// The weather of a sample ([`sample::weather_of`]).
    fn weather_of(&self, b: &Built, s: &Sample) -> Result<Weather, Failure> {
        sample::weather_of(&b.preset.weather, s).map_err(Failure::Usage)
    }

    /// Renders a sample: the rainy frame with its labels, the clean frame;
    /// returns its files (column, file name, bytes) and its metadata row.
    fn render_sample(
        &self,
        gpu: &Gpu,
        b: &Built,
        s: &Sample,
        adapter: &str,
    ) -> Result<SampleFiles, Failure> {
        let gpu_error = |e: rainforge_runtime::RenderError| Failure::Usage(e.to_string());
        let weather = self.weather_of(b, s)?;
        let t = weather.time;
        let rig = camera_rig(
            &b.scene,
            &s.camera,
            None,
            s.car_speed_kmh
                .map_or(b.preset.traffic.speed_kmh, |v| v as f32),
            t,
        )
        .map_err(|e| match e {
            Failure::Usage(m) => Failure::Usage(format!(
                "{}: cameras: {}",
                self.spec_path.display(),
                m.trim_start_matches("--camera: ")
            )),
            other => other,
        })?;
        let pose = match &rig {
            CameraRig::Path(_) => rig.at(0.0),
            _ => rig.at(t),
        };
        let WeatherFrame {
            weather: wk,
            derived,
            mut state,
        } = frame_at(&weather, t, CameraPreset::Driver, true);
        state.camera = pose.camera;
        state.camera_velocity = pose.velocity;
        state.car_speed_kmh = s.car_speed_kmh.map(|v| v as f32);
        let r = &b.renderer;
        r.restart(s.seed);
        // the realtime frame (its labels), or its reference
        let traced = if self.spec.reference {
            let opts = rainforge_runtime::reference::ReferenceOptions {
                spp: self.spec.reference_spp,
                seed: s.seed,
                ..Default::default()
            };
            Some(
                rainforge_runtime::reference::render_reference(
                    gpu,
                    r,
                    &b.scene,
                    &state,
                    &opts,
                    &mut |_, _| {},
                )
                .map_err(gpu_error)?,
            )
        } else {
            r.render(gpu, &state).map_err(gpu_error)?;
            None
        };
        let rainy = match &traced {
            Some(t) => t.to_rgba(),
            None => r.read_rgba(gpu).map_err(gpu_error)?,
        };
        let mut frame_labels = r.read_labels(gpu).map_err(gpu_error)?;
        // a traced image's surfaces without the particles: the `_wet.png`
        // its rain opacity composes with (rainy = wet x (1 - a) + light)
        if let Some(t) = &traced {
            frame_labels.wet = t.surfaces_rgba();
        }
        let labels = frame_labels.labels(state.puddle_depth_mm);
        let effects = r.effect_stats(gpu).map_err(gpu_error)?;
        let cars = sample::cars(r, &state, &labels, self.spec.size);
        // the clean pair: no rain at all, the same camera, cars and time
        let clean = if self.spec.outputs.clean {
            r.render(gpu, &clean_state(&weather, &state))
                .map_err(gpu_error)?;
            Some(r.read_rgba(gpu).map_err(gpu_error)?)
        } else {
            None
        };
        let (w, h) = self.spec.size;
        let stem = format!("{:06}", s.id);
        let files = sample_files(
            &stem,
            rainy,
            clean,
            self.spec.outputs.wet,
            &frame_labels,
            &labels,
        )
        .map_err(Failure::Usage)?;
        let preset_source = &self.presets[s.preset].0;
        let (derived_values, pinned) = columns::derived_columns(&derived);
        let mut row = serde_json::Map::new();
        for (column, name, bytes) in &files {
            row.insert(column.to_string(), name.clone().into());
            let _ = bytes;
        }
        let extra = serde_json::json!({
            "id": s.id,
            "split": s.split,
            "seed": s.seed,
            "preset": b.preset.name,
            "preset_source": preset_source,
            "preset_hash": b.hash,
            // the built-in street: "" (a column is never null)
            "scene": b.scene_path.as_ref().map_or(String::new(), |p| p.display().to_string()),
            "scene_seed": self.key_of(s).seed,
            "camera": s.camera,
            "light": s.light,
            // what drew the image: the realtime frame, or the reference
            // with its samples and the noise left (0 for the realtime)
            "renderer": if traced.is_some() { "reference" } else { "realtime" },
            "reference_spp": traced.as_ref().map_or(0, |t| t.spp),
            // (specs take two samples or more: there is always an estimate)
            "reference_noise": traced.as_ref().and_then(|t| t.noise).map_or(0.0, f64::from),
            "time_s": t,
            "camera_pose": rainforge_runtime::dataset::sample::camera_pose(&state, w, h),
            "exposure_s": state.exposure,
            "car_speed_kmh": state.car_speed_kmh.unwrap_or(b.preset.traffic.speed_kmh),
            "cars": cars,
            "effects": columns::effects_columns(&self.effect_names, &effects),
            "weather": columns::weather_columns(&wk, &derived),
            "derived": derived_values,
            "pinned": pinned,
            "size": [w, h],
            "rainforge_version": env!("CARGO_PKG_VERSION"),
            "adapter": adapter,
            // keyed by what they are, not by their columns (a key ending in
            // file_name would be read as an image)
            "files": files.iter().map(|(column, name, bytes)| (file_key(column), serde_json::json!({
                "path": name,
                "bytes": bytes.len(),
                "sha256": sha256(bytes),
            }))).collect::<serde_json::Map<_, _>>(),
        });
        if let serde_json::Value::Object(m) = extra {
            row.extend(m);
        }
        Ok(SampleFiles {
            files: files.into_iter().map(|(_, n, b)| (n, b)).collect(),
            row: serde_json::Value::Object(row),
        })
    }

    /// Writes a sample's files, then its record; on a failure the files
    /// written are removed and the run stops naming the file.
    fn write_sample(&self, s: &Sample, f: SampleFiles) -> Result<(), Failure> {
        folder::write_sample(&self.out, &s.split, s.id, &f.files, &f.row).map_err(folder_error)
    }
}

/// What a sample's renderer depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Key {
    preset: usize,
    seed: u64,
    cars: u32,
}

struct Built {
    renderer: Renderer,
    scene: rainforge_runtime::Scene,
    scene_path: Option<PathBuf>,
    preset: rainforge_presets::Preset,
    hash: String,
}

struct SampleFiles {
    files: Vec<(String, Vec<u8>)>,
    row: serde_json::Value,
}

/// What `bench` reads of a run of `dataset` in this process: the seconds
/// each sample took (the log's) and the whole run's, rendering `samples`
/// samples of the spec at `spec` (at `size` instead of its own) into `out`,
/// which it replaces.
pub(super) fn timed_run(
    spec: &Path,
    out: &Path,
    samples: u64,
    size: Option<(u32, u32)>,
) -> Result<(Vec<f64>, f64), Failure> {
    let args = DatasetArgs {
        command: None,
        spec: Some(spec.to_path_buf()),
        out: Some(out.to_path_buf()),
        samples: Some(samples),
        size,
        scene: None,
        shard: Some((0, 1)),
        force: true,
        log_json: true,
        verify: false,
    };
    let (mut log, mut err) = (Vec::new(), Vec::new());
    let started = std::time::Instant::now();
    let run = dataset(
        &mut Io {
            out: &mut log,
            err: &mut err,
        },
        &args,
    );
    let total = started.elapsed().as_secs_f64();
    run.map_err(|e| match e {
        Failure::Invalid => Failure::Usage(String::from_utf8_lossy(&err).trim().to_string()),
        other => other,
    })?;
    let seconds = String::from_utf8_lossy(&log)
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["event"] == "sample")
        .filter_map(|v| v["seconds"].as_f64())
        .collect();
    Ok((seconds, total))
}

/// Hands the memory a dropped renderer freed back to the system (glibc
/// keeps freed heap for the process otherwise, and a long dataset's peak
/// grows with every renderer it builds); nothing elsewhere.
fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free heap pages to the system.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// A figure of the process's memory from /proc/self/status (VmRSS now,
/// VmHWM its peak), MiB; none where the system gives none.
pub(super) fn memory_mib(field: &str) -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// A folder's error as the command says it: a file that cannot be read or
/// written exits 2, a `dataset.json` that does not parse 2 as well.
pub(super) fn folder_error(e: FolderError) -> Failure {
    match e {
        FolderError::Read { path, error } => io_error("cannot read", &path, error),
        FolderError::Write { path, error } => io_error("cannot write", &path, error),
        FolderError::Parse { .. } => Failure::Usage(e.to_string()),
    }
}

/// Joins what the shards wrote ([`folder::merge`]); names the missing
/// samples (exit 1 when any is). The summary goes to standard error where
/// `to_err`.
pub(super) fn merge(
    io: &mut Io,
    out: &Path,
    samples: Option<u64>,
    to_err: bool,
) -> Result<(), Failure> {
    let m = folder::merge(out, samples).map_err(folder_error)?;
    let counts: Vec<String> = m.counts.iter().map(|(s, n)| format!("{s} {n}")).collect();
    let summary = if m.missing.is_empty() {
        format!(
            "merged {} samples into metadata.jsonl ({})",
            m.samples,
            counts.join(", ")
        )
    } else {
        format!(
            "found {} of {} samples complete ({}); metadata.jsonl left as it was",
            m.samples as usize - m.missing.len(),
            m.samples,
            counts.join(", ")
        )
    };
    let _ = writeln!(
        if to_err { &mut *io.err } else { &mut *io.out },
        "{summary}"
    );
    for d in &m.differing {
        let _ = writeln!(
            io.err,
            "{}: warning: the splits' metadata.jsonl type {d}; a table reader (the datasets loader) refuses splits that differ",
            out.display()
        );
    }
    if !m.missing.is_empty() {
        let ids: Vec<String> = m.missing.iter().map(|i| i.to_string()).collect();
        let _ = writeln!(
            io.err,
            "{}: error: {} sample(s) missing: {}",
            out.display(),
            m.missing.len(),
            ids.join(" ")
        );
        return Err(Failure::Invalid);
    }
    Ok(())
}

/// Re-checks every recorded file ([`folder::verify`]); lists what is
/// missing or changed (exit 1 when anything is).
fn verify(io: &mut Io, out: &Path) -> Result<(), Failure> {
    let v = folder::verify(out).map_err(folder_error)?;
    for p in &v.problems {
        let _ = writeln!(io.err, "{}: error: {p}", out.display());
    }
    let _ = writeln!(
        io.out,
        "verified {} file(s) of {} sample(s): {} problem(s)",
        v.files,
        v.samples,
        v.problems.len()
    );
    if v.problems.is_empty() {
        Ok(())
    } else {
        Err(Failure::Invalid)
    }
}
