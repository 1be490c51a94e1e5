//! `rainforge presets`: the built-in preset library.

use super::common::*;
use super::export::do_export;
use clap::Subcommand;
use rainforge_presets::library;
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
