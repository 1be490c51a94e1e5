//! The `rainforge` command line: parsing and dispatch. Each subcommand
//! lives in its own file; what they share (loading documents, reporting
//! errors, exit codes) is in `common`, typed flag values in `flags`.

mod augment;
mod bake;
mod bench;
mod common;
mod compile;
mod dataset;
mod edit;
mod export;
mod flags;
mod nodes;
pub mod plot;
mod presets;
mod render;
mod scene;
mod validate;
mod weather;

pub use common::{Failure, Io};

use clap::{Parser, Subcommand};
use flags::TargetArg;
use std::ffi::OsString;
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "rainforge",
    version,
    about = "Build rain looks for driving simulation as node graphs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Compile a material or effect graph (.ron) to a shader.
    Compile {
        /// The graph file.
        file: PathBuf,
        /// Where to write the shader; standard output when left out (text targets only).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// The shader language to write.
        #[arg(long, value_enum, default_value_t = TargetArg::Wgsl)]
        target: TargetArg,
        /// Also write the interface (uniform layout, textures) as RON.
        #[arg(long, value_name = "OUT")]
        interface: Option<PathBuf>,
        /// Write only this entry point (GLSL takes one per file; an effect
        /// has several: cs_spawn, cs_initialize, cs_update, cs_event_scan,
        /// cs_event_compact, cs_scan, cs_compact, vs_effect, fs_effect;
        /// with a rain layer cs_layer_count, vs_layer, fs_layer; a lens
        /// effect vs_lens, fs_lens and, where it merges, cs_lens_clear,
        /// cs_lens_bin, cs_lens_pick, cs_lens_give, cs_lens_apply).
        #[arg(long, value_name = "NAME")]
        entry: Option<String>,
        /// Print compilation statistics on standard error.
        #[arg(long)]
        stats: bool,
        /// Write the material as a function for another renderer's shaders:
        /// the contract's structs, the helpers and `fn material`, with no
        /// entry point and no binding of rainforge's; its resources in one
        /// bind group (--group). What each binding holds is written as JSON
        /// to --interface, or beside -o as FILE.json.
        #[arg(long, conflicts_with = "entry")]
        module: bool,
        /// The bind group a --module's resources are declared in.
        #[arg(long, default_value_t = 1, requires = "module", value_parser = clap::value_parser!(u32).range(0..=7))]
        group: u32,
    },
    /// Check graphs, presets and bundles: structure, types, cycles, values,
    /// hashes, and naga validation.
    Validate {
        /// Graph or preset files, or bundle folders.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// The built-in preset library.
    Presets {
        #[command(subcommand)]
        command: presets::PresetsCommand,
    },
    /// Export a preset (or a bare graph) file as a bundle folder for the runtime.
    Export {
        /// A preset or graph file.
        file: PathBuf,
        /// The bundle folder to create.
        #[arg(long)]
        out: PathBuf,
        /// Replace the folder if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Print what the weather model derives from a rain rate and its history.
    Weather(weather::WeatherArgs),
    /// Render a preset or bundle on the road scene to PNG frames with metadata.
    Render(render::RenderArgs),
    /// Scenes: the built-in street as glTF, and what a scene file holds.
    Scene {
        #[command(subcommand)]
        command: scene::SceneCommand,
    },
    /// Render a dataset: samples of a spec with their labels (depth,
    /// classes, cars, rain, water) and metadata, resumable and sharded.
    Dataset(dataset::DatasetArgs),
    /// Rain on frames recorded elsewhere (RGB, depth, classes: CARLA's or
    /// KITTI's folders): the road and pavement wet, fog, rain, splashes and
    /// lens drops, with their masks, written as `dataset` writes samples.
    Augment(augment::AugmentArgs),
    /// Bake a field graph to textures (one per output) and bake.json.
    Bake(bake::BakeArgs),
    /// Measure frame times of the road scene on the adapter found.
    Bench(bench::BenchArgs),
    /// Open the node editor with a live preview.
    Edit(edit::EditArgs),
    /// List the node library with docs.
    Nodes {
        /// Show only kinds whose name, category or doc contain these words.
        query: Vec<String>,
    },
}

/// Runs the command line `args` (program name first) and returns the exit
/// code: 0 ok, 1 invalid input, 2 usage or I/O.
pub fn run(args: impl IntoIterator<Item = OsString>, io: &mut Io) -> u8 {
    match dispatch(args, io) {
        Ok(()) => 0,
        Err(e) => {
            e.report(io);
            e.code()
        }
    }
}

fn dispatch(args: impl IntoIterator<Item = OsString>, io: &mut Io) -> Result<(), Failure> {
    let cli = Cli::try_parse_from(args).map_err(Failure::Clap)?;
    match cli.command {
        Command::Compile {
            file,
            output,
            target,
            interface,
            entry,
            stats,
            module,
            group,
        } => match module {
            true => compile::compile_module(
                io,
                &file,
                output.as_deref(),
                target.into(),
                interface.as_deref(),
                group,
            ),
            false => compile::compile(
                io,
                &file,
                output.as_deref(),
                target.into(),
                interface.as_deref(),
                entry.as_deref(),
                stats,
            ),
        },
        Command::Validate { files } => validate::validate(io, &files),
        Command::Nodes { query } => nodes::nodes(io, &query.join(" ")),
        Command::Presets { command } => presets::presets(io, command),
        Command::Export { file, out, force } => export::export_file(io, &file, &out, force),
        Command::Weather(args) => weather::weather(io, &args),
        Command::Render(args) => render::render(io, &args),
        Command::Bench(args) => bench::bench(io, &args),
        Command::Bake(args) => bake::bake(io, &args),
        Command::Dataset(args) => dataset::dataset(io, &args),
        Command::Augment(args) => augment::augment(io, &args),
        Command::Scene { command } => scene::scene(io, &command),
        Command::Edit(args) => edit::edit(io, &args),
    }
}
