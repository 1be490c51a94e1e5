//! Typed flag values (clap value parsers) and the flags several
//! subcommands share.

use super::common::{Failure, Io};
use clap::{Args, ValueEnum};
use rainforge_codegen::Target;
use rainforge_presets::weather::{self, Weather};

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(super) enum TargetArg {
    Wgsl,
    Spirv,
    Glsl,
    Hlsl,
    Msl,
}

impl From<TargetArg> for Target {
    fn from(t: TargetArg) -> Target {
        match t {
            TargetArg::Wgsl => Target::Wgsl,
            TargetArg::Spirv => Target::SpirV,
            TargetArg::Glsl => Target::Glsl,
            TargetArg::Hlsl => Target::Hlsl,
            TargetArg::Msl => Target::Msl,
        }
    }
}

/// The rain flags `weather` and `render` share.
#[derive(Args, Debug)]
pub struct RainFlags {
    /// Rain rate in mm/h (0 to 200). It rains at that rate now: a stop or a
    /// storm timeline the preset had is dropped unless --stopped-after gives
    /// a stop.
    #[arg(long, conflicts_with_all = ["intensity", "rain_timeline"])]
    pub rain_rate: Option<f32>,
    /// A named intensity: drizzle, light, moderate, heavy, very-heavy, cloudburst.
    #[arg(long, conflicts_with = "rain_timeline")]
    pub intensity: Option<String>,
    /// A storm: the rain rate over time as SECONDS:MM_PER_H keys in time
    /// order, linear between them ("0:0.5,600:50,1200:0"); `step:` in front
    /// holds each rate until the next key. Replaces the preset's rain.
    #[arg(long, value_name = "KEYS", value_parser = timeline)]
    pub rain_timeline: Option<weather::RainTimeline>,
    /// Seconds since the rain began (on a storm timeline: its time).
    #[arg(long, visible_alias = "at")]
    pub time: Option<f32>,
    /// Seconds after its start when the rain stopped.
    #[arg(long, conflicts_with = "rain_timeline")]
    pub stopped_after: Option<f32>,
}

fn timeline(s: &str) -> Result<weather::RainTimeline, String> {
    weather::RainTimeline::parse(s)
}

impl RainFlags {
    /// The rate the flags ask for, if any.
    pub(super) fn rate(&self) -> Result<Option<f32>, Failure> {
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
            // asking for a rate asks for rain falling now
            w.set_constant_rate(r);
        }
        if let Some(tl) = &self.rain_timeline {
            w.set_timeline(tl.clone());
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

/// `--size WIDTHxHEIGHT` of a rendered image.
pub(crate) fn size(s: &str) -> Result<(u32, u32), String> {
    let max = rainforge_runtime::renderer::MAX_SIZE;
    let bad = || format!("expected WIDTHxHEIGHT, each 1 to {max}");
    let (w, h): (u32, u32) = crate::fsutil::parse_wxh(s).ok_or_else(bad)?;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(bad());
    }
    Ok((w, h))
}

/// `--window WxH` in points.
pub(crate) fn window(s: &str) -> Result<(f32, f32), String> {
    crate::fsutil::parse_wxh(s)
        .filter(|&(w, h): &(f32, f32)| {
            (320.0..=8192.0).contains(&w) && (240.0..=8192.0).contains(&h)
        })
        .ok_or_else(|| "give WxH in points, 320 to 8192 wide and 240 to 8192 high".to_string())
}
