//! `rainforge weather`: what the weather model derives, and CARLA's
//! parameters in and out.

use super::common::*;
use super::flags::RainFlags;
use clap::Args;
use rainforge_presets::carla::{self, CarlaWeather};
use rainforge_presets::weather::Weather;
use std::path::{Path, PathBuf};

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
    /// Also draw the rain rate, wetness and water level over time (the
    /// storm and the hour after it) to a PNG file, the time marked.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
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
                other => {
                    return Err(Failure::Usage(format!(
                        "{p} is {}, not a preset",
                        other.kind_name()
                    )));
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
    if let Some(path) = &a.plot {
        super::plot::write(&w, path)?;
        let _ = writeln!(
            io.err,
            "plotted 0 to {:.0} s to {}",
            w.plot_span(),
            path.display()
        );
    }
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
