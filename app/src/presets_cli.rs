//! The preset, export and weather subcommands.

use crate::cli::{Failure, Io, io_error};
use clap::{Args, Subcommand};
use rainforge_graph::Graph;
use rainforge_presets::bundle::{self, BundleError};
use rainforge_presets::carla::{self, CarlaWeather};
use rainforge_presets::weather::{self, Weather};
use rainforge_presets::{Loaded, Preset, PresetError, library};
use std::path::{Path, PathBuf};

#[derive(Subcommand, Debug)]
pub enum PresetsCommand {
    /// List the built-in presets.
    List,
    /// Print a built-in preset as RON.
    Show { name: String },
    /// Export a built-in preset as a bundle folder.
    Export {
        name: String,
        /// The bundle folder to create.
        #[arg(long)]
        out: PathBuf,
        /// Replace the folder if it exists.
        #[arg(long)]
        force: bool,
    },
}

/// The rain flags `weather` and `render` share.
#[derive(Args, Debug)]
pub struct RainFlags {
    /// Rain rate in mm/h (0 to 200). It rains at that rate now: a stop the
    /// preset had is dropped unless --stopped-after gives one.
    #[arg(long, conflicts_with = "intensity")]
    pub rain_rate: Option<f32>,
    /// A named intensity: drizzle, light, moderate, heavy, very-heavy, cloudburst.
    #[arg(long)]
    pub intensity: Option<String>,
    /// Seconds since the rain began.
    #[arg(long)]
    pub time: Option<f32>,
    /// Seconds after its start when the rain stopped.
    #[arg(long)]
    pub stopped_after: Option<f32>,
}

impl RainFlags {
    /// The rate the flags ask for, if any.
    fn rate(&self) -> Result<Option<f32>, Failure> {
        match (&self.intensity, self.rain_rate) {
            (Some(name), _) => weather::intensity_rate(name).map(Some).ok_or_else(|| {
                Failure::Usage(format!(
                    "unknown intensity {name:?} (known: {})",
                    weather::INTENSITIES
                        .iter()
                        .map(|(n, r)| format!("{n} = {r} mm/h"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }),
            (None, r) => Ok(r),
        }
    }

    /// Applies the flags to a weather state and checks the result; invalid
    /// values are printed and give exit code 1.
    pub fn apply(&self, io: &mut Io, w: &mut Weather) -> Result<(), Failure> {
        if let Some(r) = self.rate()? {
            w.rain_rate = r;
            // asking for a rate asks for rain falling now
            w.stopped_after = None;
        }
        if let Some(t) = self.time {
            w.time = t;
        }
        if let Some(s) = self.stopped_after {
            w.stopped_after = Some(s);
        }
        let problems = w.check();
        if !problems.is_empty() {
            for p in problems {
                let _ = writeln!(io.err, "error: {p}");
            }
            return Err(Failure::Invalid);
        }
        Ok(())
    }
}

#[derive(Args, Debug)]
pub struct WeatherArgs {
    #[command(flatten)]
    rain: RainFlags,
    /// Start from a built-in preset or a preset file's weather.
    #[arg(long, conflicts_with = "from_carla")]
    preset: Option<String>,
    /// Start from CARLA WeatherParameters in a JSON file.
    #[arg(long, value_name = "FILE")]
    from_carla: Option<PathBuf>,
    /// Print the weather as CARLA WeatherParameters (JSON) instead.
    #[arg(long)]
    to_carla: bool,
    /// Print the weather state and every derived quantity as JSON.
    #[arg(long)]
    json: bool,
}

/// What a path on the command line holds.
// one value per command: its size does not matter
#[allow(clippy::large_enum_variant)]
pub enum Document {
    Graph(Graph),
    /// A preset and the folder its texture paths are relative to.
    Preset(Loaded, PathBuf),
    Bundle(Box<bundle::Bundle>),
}

fn report_preset_error(io: &mut Io, path: &Path, e: &PresetError) {
    let _ = match e {
        PresetError::Syntax {
            line,
            column,
            message,
        } => {
            writeln!(
                io.err,
                "{}:{line}:{column}: error: {message}",
                path.display()
            )
        }
        PresetError::Invalid(problems) => {
            for p in problems {
                let _ = writeln!(io.err, "{}: error: {p}", path.display());
            }
            Ok(())
        }
        other => writeln!(io.err, "{}: error: {other}", path.display()),
    };
}

/// Prints a bundle error; `source` is the preset file being exported, if any.
fn report_bundle_error(io: &mut Io, e: &BundleError, source: Option<&Path>) -> Failure {
    let prefix = source
        .map(|p| format!("{}: ", p.display()))
        .unwrap_or_default();
    match e {
        BundleError::Preset { path, error } => report_preset_error(io, path, error),
        other => {
            let _ = writeln!(io.err, "{prefix}error: {other}");
        }
    }
    if e.is_io() {
        Failure::Usage("the bundle could not be written or read".into())
    } else {
        Failure::Invalid
    }
}

/// Reads a graph file, a preset file (any schema version) or a bundle folder.
pub fn load_document(io: &mut Io, path: &Path) -> Result<Document, Failure> {
    if path.is_dir() {
        return match bundle::load(path) {
            Ok(b) => Ok(Document::Bundle(Box::new(b))),
            Err(e) => Err(report_bundle_error(io, &e, None)),
        };
    }
    let text = std::fs::read_to_string(path).map_err(|e| io_error("cannot read", path, e))?;
    if !rainforge_presets::preset::is_preset_text(&text) {
        return crate::cli::load(io, path).map(Document::Graph);
    }
    match Preset::from_ron(&text) {
        Ok(loaded) => {
            for m in &loaded.migrations {
                let _ = writeln!(io.err, "{}: upgraded: {m}", path.display());
            }
            for n in &loaded.notes {
                let _ = writeln!(io.err, "{}: note: {n}", path.display());
            }
            let base = path
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from("."));
            Ok(Document::Preset(loaded, base))
        }
        Err(e) => {
            report_preset_error(io, path, &e);
            Err(Failure::Invalid)
        }
    }
}

fn builtin(name: &str) -> Result<Preset, Failure> {
    library::get(name).ok_or_else(|| {
        Failure::Usage(format!(
            "no built-in preset {name:?} (see `rainforge presets list`: {})",
            library::names().join(", ")
        ))
    })
}

fn write_out(io: &mut Io, text: &str) -> Result<(), Failure> {
    io.out
        .write_all(text.as_bytes())
        .and_then(|_| io.out.flush())
        .map_err(|e| Failure::Usage(format!("cannot write to standard output: {e}")))
}

fn do_export(
    io: &mut Io,
    source: Option<&Path>,
    preset: &Preset,
    base: &Path,
    out: &Path,
    force: bool,
) -> Result<(), Failure> {
    // the fields the preset bakes need a GPU (a machine without one can
    // still export a preset that bakes none)
    let fields = if preset.fields.is_empty() {
        Vec::new()
    } else {
        if out.exists() && !force {
            return Err(report_bundle_error(
                io,
                &bundle::BundleError::Exists(out.to_path_buf()),
                source,
            ));
        }
        let gpu = rainforge_runtime::Gpu::new().map_err(|e| Failure::Usage(e.to_string()))?;
        match rainforge_runtime::fields::bake_for_bundle(&gpu, preset, base) {
            Ok(f) => f,
            Err(e) => {
                let label = source.map_or(preset.name.clone(), |s| s.display().to_string());
                let _ = writeln!(io.err, "{label}: error: {e}");
                return Err(Failure::Invalid);
            }
        }
    };
    match bundle::export(preset, base, out, force, &fields) {
        Ok(m) => {
            let _ = writeln!(
                io.out,
                "exported {:?} to {} ({} files)",
                preset.name,
                out.display(),
                m.files.len()
            );
            Ok(())
        }
        Err(e) => Err(report_bundle_error(io, &e, source)),
    }
}

pub fn presets(io: &mut Io, command: PresetsCommand) -> Result<(), Failure> {
    match command {
        PresetsCommand::List => {
            let mut s = String::new();
            for p in library::all() {
                s.push_str(&format!(
                    "{:<16} {:>6.1} mm/h  {}\n",
                    p.name, p.weather.rain_rate, p.description
                ));
            }
            write_out(io, &s)
        }
        PresetsCommand::Show { name } => write_out(io, &builtin(&name)?.to_ron()),
        PresetsCommand::Export { name, out, force } => {
            let p = builtin(&name)?;
            do_export(io, None, &p, Path::new("."), &out, force)
        }
    }
}

pub fn export_file(io: &mut Io, file: &Path, out: &Path, force: bool) -> Result<(), Failure> {
    match load_document(io, file)? {
        Document::Preset(loaded, base) => {
            do_export(io, Some(file), &loaded.preset, &base, out, force)
        }
        Document::Graph(graph) => {
            // a bare graph exports as a preset with the default (dry) weather
            let name = file
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_else(|| "graph".into());
            let mut preset = Preset::new(&name, graph, Weather::default());
            // textures named after the asphalt field's outputs come from it
            preset.fields = rainforge_presets::fields::defaults_for(&preset.graph);
            let base = file
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from("."));
            do_export(io, Some(file), &preset, &base, out, force)
        }
        Document::Bundle(_) => Err(Failure::Usage(format!(
            "{} is a bundle already",
            file.display()
        ))),
    }
}

pub fn weather(io: &mut Io, a: &WeatherArgs) -> Result<(), Failure> {
    let mut w = if let Some(path) = &a.from_carla {
        let text = std::fs::read_to_string(path).map_err(|e| io_error("cannot read", path, e))?;
        let c: CarlaWeather = serde_json::from_str(&text).map_err(|e| {
            let _ = writeln!(
                io.err,
                "{}:{}:{}: error: {e}",
                path.display(),
                e.line(),
                e.column()
            );
            Failure::Invalid
        })?;
        let (w, notes) = carla::import(&c);
        for n in notes {
            let _ = writeln!(io.err, "{}: note: {n}", path.display());
        }
        w
    } else if let Some(p) = &a.preset {
        let path = Path::new(p);
        if path.exists() {
            match load_document(io, path)? {
                Document::Preset(l, _) => l.preset.weather,
                Document::Bundle(b) => b.preset.weather,
                Document::Graph(_) => {
                    return Err(Failure::Usage(format!("{p} is a graph, not a preset")));
                }
            }
        } else {
            builtin(p)?.weather
        }
    } else {
        Weather::raining(0.0, 0.0)
    };
    if a.preset.is_none() && a.from_carla.is_none() {
        // a fresh state from the flags: the sky follows the rain
        w = Weather::raining(a.rain.rate()?.unwrap_or(0.0), 0.0);
    }
    a.rain.apply(io, &mut w)?;
    if a.to_carla {
        let text =
            serde_json::to_string_pretty(&carla::export(&w)).expect("CARLA parameters serialise");
        return write_out(io, &(text + "\n"));
    }
    let derived = w.derive();
    if a.json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            weather: &'a Weather,
            derived: &'a rainforge_presets::Derived,
        }
        let text = serde_json::to_string_pretty(&Out {
            weather: &w,
            derived: &derived,
        })
        .expect("weather serialises");
        write_out(io, &(text + "\n"))
    } else {
        write_out(io, &derived.report())
    }
}
