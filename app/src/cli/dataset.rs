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
use rainforge_presets::weather::{Sky, Weather};
use rainforge_runtime::dataset::sample::{
    FILE_DOCS, clean_state, file_key, project_box, sample_files,
};
use rainforge_runtime::dataset::spec::{Light, Sample, Spec};
use rainforge_runtime::dataset::{Labels, classes, columns};
use rainforge_runtime::preset::{WeatherFrame, frame_at};
use rainforge_runtime::scene::rig::CameraRig;
use rainforge_runtime::{CameraPreset, FrameState, Gpu, Renderer};
use sha2::{Digest, Sha256};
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
    #[arg(long, value_name = "K/N", value_parser = shard)]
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

fn shard(s: &str) -> Result<(u64, u64), String> {
    let bad = || "expected K/N with 0 <= K < N".to_string();
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k >= n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The shard the environment gives, and where it came from.
fn shard_of_env(
    var: impl Fn(&str) -> Option<String>,
) -> Result<Option<((u64, u64), &'static str)>, Failure> {
    let num = |name: &str| -> Result<Option<u64>, Failure> {
        match var(name) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse()
                .map(Some)
                .map_err(|_| Failure::Usage(format!("{name}={v:?} is not a whole number"))),
        }
    };
    if let Some(k) = num("JOB_COMPLETION_INDEX")? {
        let n = num("RAINFORGE_SHARDS")?.ok_or_else(|| {
            Failure::Usage(
                "JOB_COMPLETION_INDEX is set but RAINFORGE_SHARDS (the job's completions) is not"
                    .into(),
            )
        })?;
        return checked_shard(k, n, "JOB_COMPLETION_INDEX of RAINFORGE_SHARDS").map(Some);
    }
    if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
        let n = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
            Failure::Usage("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not".into())
        })?;
        let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let k = id.checked_sub(min).ok_or_else(|| {
            Failure::Usage(format!(
                "SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
            ))
        })?;
        return checked_shard(k, n, "SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT").map(Some);
    }
    Ok(None)
}

fn checked_shard(
    k: u64,
    n: u64,
    from: &'static str,
) -> Result<((u64, u64), &'static str), Failure> {
    if n == 0 || k >= n {
        return Err(Failure::Usage(format!(
            "{from}: shard {k} of {n} is not one of 0 to {}",
            n.saturating_sub(1)
        )));
    }
    Ok(((k, n), from))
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
            None => match shard_of_env(|k| std::env::var(k).ok())? {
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
                drop(built.take());
                built = Some((key, self.build(io, &gpu, &key)?));
            }
            let b = &built.as_ref().expect("built above").1;
            let files = self.render_sample(&gpu, b, sample, &adapter)?;
            self.write_sample(sample, files)?;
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

    /// The weather of a sample: the preset's with the sample's rain, time
    /// and light.
    fn weather_of(&self, b: &Built, s: &Sample) -> Result<Weather, Failure> {
        let mut w = b.preset.weather.clone();
        if let Some(r) = s.rain_rate {
            w.set_constant_rate(r as f32);
        }
        if let Some(t) = s.time_s {
            w.time = t as f32;
        }
        if let Some(f) = s.stopped_for_s
            && w.rain_timeline.is_none()
        {
            w.stopped_after = Some((w.time - f as f32).max(0.0));
        }
        match s.light {
            Light::Preset => {}
            Light::Day => {
                w.sky = Sky::Day;
                w.sun.altitude_deg = w.sun.altitude_deg.max(20.0);
            }
            Light::Overcast => {
                w.sky = Sky::Overcast;
                w.sun.altitude_deg = w.sun.altitude_deg.max(20.0);
            }
            Light::Night => w.sky = Sky::Night,
        }
        let problems = w.check();
        if !problems.is_empty() {
            return Err(Failure::Usage(format!(
                "sample {}: the weather it draws is invalid: {}",
                s.id,
                problems.join("; ")
            )));
        }
        Ok(w)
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
        r.render(gpu, &state).map_err(gpu_error)?;
        let rainy = r.read_rgba(gpu).map_err(gpu_error)?;
        let frame_labels = r.read_labels(gpu).map_err(gpu_error)?;
        let labels = frame_labels.labels(state.puddle_depth_mm);
        let effects = r.effect_stats(gpu).map_err(gpu_error)?;
        let cars = self.cars_json(r, &state, &labels);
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
                "sha256": hex(&Sha256::digest(bytes)),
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

    /// Each car: its id, instance, 3D box (world corners, centre, size,
    /// heading), its projected box and the box and count of its pixels.
    fn cars_json(
        &self,
        r: &Renderer,
        state: &FrameState,
        labels: &Labels,
    ) -> Vec<serde_json::Value> {
        let (w, h) = self.spec.size;
        let vp = state.camera.view_proj(w as f32 / h as f32);
        let seen: std::collections::BTreeMap<u16, (u64, [u32; 4])> = labels
            .instance_boxes()
            .into_iter()
            .map(|(k, n, b)| (k, (n, b)))
            .collect();
        r.cars_of(state)
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let instance = i as u16 + 1;
                let corners = rainforge_runtime::traffic::box_corners(c);
                let (lo, hi) = rainforge_runtime::traffic::CAR_BOX;
                let projected = project_box(vp, &corners, w, h);
                let visible = seen.get(&instance);
                serde_json::json!({
                    "id": c.id,
                    "instance": instance,
                    "lane": r.lane_of(c.id),
                    "speed_kmh": c.speed_kmh,
                    "velocity": c.velocity.to_array(),
                    "box_3d": {
                        "centre": (c.position + glam::Vec3::Y * 0.5 * (lo[1] + hi[1])).to_array(),
                        "size": [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]],
                        "forward": c.forward.to_array(),
                        "heading_rad": c.forward.x.atan2(c.forward.z),
                        "corners": corners.iter().map(|p| p.to_array()).collect::<Vec<_>>(),
                    },
                    // all zero where it projects to nothing (behind the
                    // camera, or off the image): a column is never null
                    "box_2d": projected.unwrap_or([0.0; 4]),
                    "visible_pixels": visible.map_or(0, |v| v.0),
                    "visible_box_2d": visible.map_or([0; 4], |v| v.1),
                })
            })
            .collect()
    }

    /// Writes a sample's files, then its record; on a failure the files
    /// written are removed and the run stops naming the file.
    fn write_sample(&self, s: &Sample, f: SampleFiles) -> Result<(), Failure> {
        let dir = self.out.join(&s.split);
        let mut written = Vec::new();
        let fail = |written: &[PathBuf], path: &Path, e: std::io::Error| {
            for p in written {
                let _ = std::fs::remove_file(p);
            }
            io_error("cannot write", path, e)
        };
        for (name, bytes) in &f.files {
            let path = dir.join(name);
            crate::write_atomic(&path, bytes).map_err(|e| fail(&written, &path, e))?;
            written.push(path);
        }
        let record = record_path(&self.out, s.id);
        let text = serde_json::to_string(&f.row).expect("serialises") + "\n";
        crate::write_atomic(&record, text.as_bytes()).map_err(|e| fail(&written, &record, e))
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

fn is_plain(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// A figure of the process's memory from /proc/self/status (VmRSS now,
/// VmHWM its peak), MiB; none where the system gives none.
fn memory_mib(field: &str) -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn record_path(out: &Path, id: u64) -> PathBuf {
    out.join(".rainforge")
        .join("records")
        .join(format!("{id:06}.json"))
}

/// A sample's record, where it is written and reads.
fn record(out: &Path, id: u64) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(record_path(out, id)).ok()?;
    serde_json::from_str(&text).ok()
}

/// The files a record names: (path, bytes, sha256).
fn recorded_files(out: &Path, row: &serde_json::Value) -> Vec<(PathBuf, u64, String)> {
    let split = row["split"].as_str().unwrap_or_default();
    row["files"]
        .as_object()
        .into_iter()
        .flatten()
        .map(|(_, f)| {
            (
                out.join(split).join(f["path"].as_str().unwrap_or_default()),
                f["bytes"].as_u64().unwrap_or(u64::MAX),
                f["sha256"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect()
}

/// Whether sample `id` is complete: its record, and the files it names
/// at the sizes it recorded.
fn complete(out: &Path, id: u64) -> bool {
    let Some(row) = record(out, id) else {
        return false;
    };
    is_plain(row["split"].as_str().unwrap_or_default())
        && recorded_files(out, &row)
            .iter()
            .all(|(p, bytes, _)| std::fs::metadata(p).is_ok_and(|m| m.len() == *bytes))
}

/// The folder's dataset.json, or an error naming it.
fn dataset_json(out: &Path) -> Result<serde_json::Value, Failure> {
    let path = out.join("dataset.json");
    let text = std::fs::read_to_string(&path).map_err(|e| io_error("cannot read", &path, e))?;
    serde_json::from_str(&text).map_err(|e| Failure::Usage(format!("{}: {e}", path.display())))
}

/// Joins the records of the first `samples` ids (the dataset's count where
/// none is given) into `metadata.jsonl` per split, sorted by id; names the
/// missing samples (exit 1 when any is). The summary goes to standard
/// error where `to_err`.
fn merge(io: &mut Io, out: &Path, samples: Option<u64>, to_err: bool) -> Result<(), Failure> {
    let doc = dataset_json(out)?;
    let samples = samples.unwrap_or(doc["spec"]["samples"].as_u64().unwrap_or(0));
    let splits: Vec<String> = doc["spec"]["splits"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|s| s["name"].as_str().map(String::from))
        .filter(|s| is_plain(s))
        .collect();
    let mut rows: std::collections::BTreeMap<String, Vec<String>> =
        splits.iter().map(|s| (s.clone(), Vec::new())).collect();
    let mut missing = Vec::new();
    for id in 0..samples {
        match record(out, id).filter(|_| complete(out, id)) {
            Some(row) => {
                let split = row["split"].as_str().unwrap_or_default().to_string();
                rows.entry(split)
                    .or_default()
                    .push(serde_json::to_string(&row).expect("serialises"));
            }
            None => missing.push(id),
        }
    }
    // an index only of the whole: a merge that finds samples missing
    // leaves the metadata.jsonl there is as it was
    for (split, lines) in rows.iter().filter(|_| missing.is_empty()) {
        if lines.is_empty() && !out.join(split).exists() {
            continue;
        }
        let path = out.join(split).join("metadata.jsonl");
        let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
        crate::write_atomic(&path, text.as_bytes())
            .map_err(|e| io_error("cannot write", &path, e))?;
    }
    let counts: Vec<String> = rows
        .iter()
        .map(|(s, l)| format!("{s} {}", l.len()))
        .collect();
    let summary = if missing.is_empty() {
        format!(
            "merged {samples} samples into metadata.jsonl ({})",
            counts.join(", ")
        )
    } else {
        format!(
            "found {} of {samples} samples complete ({}); metadata.jsonl left as it was",
            samples as usize - missing.len(),
            counts.join(", ")
        )
    };
    let _ = writeln!(
        if to_err { &mut *io.err } else { &mut *io.out },
        "{summary}"
    );
    if !missing.is_empty() {
        let ids: Vec<String> = missing.iter().map(|i| i.to_string()).collect();
        let _ = writeln!(
            io.err,
            "{}: error: {} sample(s) missing: {}",
            out.display(),
            missing.len(),
            ids.join(" ")
        );
        return Err(Failure::Invalid);
    }
    Ok(())
}

/// Re-checks every recorded file's size and hash; lists what is missing
/// or changed (exit 1 when anything is).
fn verify(io: &mut Io, out: &Path) -> Result<(), Failure> {
    let doc = dataset_json(out)?;
    let samples = doc["spec"]["samples"].as_u64().unwrap_or(0);
    let mut problems = Vec::new();
    let mut files = 0;
    for id in 0..samples {
        let Some(row) = record(out, id) else {
            problems.push(format!("sample {id}: missing"));
            continue;
        };
        for (path, bytes, sha) in recorded_files(out, &row) {
            files += 1;
            match std::fs::read(&path) {
                Err(_) => problems.push(format!("{}: missing", path.display())),
                Ok(b) if b.len() as u64 != bytes => problems.push(format!(
                    "{}: changed ({} bytes, recorded {bytes})",
                    path.display(),
                    b.len()
                )),
                Ok(b) if hex(&Sha256::digest(&b)) != sha => {
                    problems.push(format!("{}: changed (its hash differs)", path.display()))
                }
                Ok(_) => {}
            }
        }
    }
    for p in &problems {
        let _ = writeln!(io.err, "{}: error: {p}", out.display());
    }
    let _ = writeln!(
        io.out,
        "verified {files} file(s) of {samples} sample(s): {} problem(s)",
        problems.len()
    );
    if problems.is_empty() {
        Ok(())
    } else {
        Err(Failure::Invalid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shard_comes_from_the_flag_or_the_cluster() {
        assert_eq!(shard("2/3"), Ok((2, 3)));
        assert!(shard("3/3").is_err() && shard("1/0").is_err() && shard("x").is_err());
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let got = |pairs| shard_of_env(env(pairs)).ok().flatten().map(|(s, _)| s);
        assert_eq!(got(&[]), None);
        assert_eq!(
            got(&[("JOB_COMPLETION_INDEX", "3"), ("RAINFORGE_SHARDS", "4")]),
            Some((3, 4))
        );
        assert_eq!(
            got(&[
                ("SLURM_ARRAY_TASK_ID", "5"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "2")
            ]),
            Some((3, 4))
        );
        assert!(shard_of_env(env(&[("JOB_COMPLETION_INDEX", "3")])).is_err());
        assert!(
            shard_of_env(env(&[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4")
            ]))
            .is_err()
        );
    }

    #[test]
    fn a_box_behind_the_camera_projects_to_none() {
        let cam = rainforge_runtime::Camera::preset(CameraPreset::Driver);
        let vp = cam.view_proj(2.0);
        let at = |z: f32| -> [glam::Vec3; 8] {
            std::array::from_fn(|i| {
                glam::Vec3::new(
                    1.0 + (i & 1) as f32,
                    (i >> 1 & 1) as f32,
                    z + (i >> 2) as f32,
                )
            })
        };
        let b = project_box(vp, &at(20.0), 200, 100).unwrap();
        assert!(b[0] >= 0.0 && b[2] <= 200.0 && b[0] < b[2] && b[1] < b[3]);
        assert_eq!(project_box(vp, &at(-20.0), 200, 100), None);
    }
}
