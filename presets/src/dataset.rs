//! A dataset's spec (RON, versioned) and the drawing of its samples: every
//! sample is a pure function of the spec and its id, drawn with a
//! generator keyed by (the spec's seed, the id, the quantity), never by the
//! order or the machine that renders it.

use serde::{Deserialize, Serialize};

/// Largest image side a spec may ask for, pixels (the renderer's targets'
/// limit).
pub const MAX_SIZE: u32 = 8192;

/// The spec's format version this build reads.
pub const FORMAT_VERSION: u32 = 1;

/// How a quantity is drawn for a sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Draw {
    /// The preset's own value.
    Preset,
    /// One value for every sample.
    Fixed(f64),
    /// One of these, each as likely.
    List(Vec<f64>),
    /// Uniform between the two.
    Uniform { min: f64, max: f64 },
    /// Uniform in the logarithm between the two (both above 0): as many
    /// samples between 1 and 10 as between 10 and 100.
    LogUniform { min: f64, max: f64 },
}

/// The light of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Light {
    /// The preset's sky and sun.
    Preset,
    Day,
    Overcast,
    Night,
}

/// A split and the share of the samples it takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Split {
    pub name: String,
    pub fraction: f64,
}

/// The images beside the rainy frame and its labels a spec asks for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Outputs {
    /// `_clean.png`: the same state with no rain at all (an extra render).
    pub clean: bool,
    /// `_wet.png`: the same frame without its particles (from the frame).
    pub wet: bool,
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            clean: true,
            wet: true,
        }
    }
}

/// Rain that stopped before the sample's time, in a share of the samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stopped {
    /// The share of the samples in which the rain has stopped, 0 to 1.
    pub share: f64,
    /// How long before the sample's time it stopped, s.
    pub for_s: Draw,
}

/// A dataset spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    pub format_version: u32,
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Built-in preset names or preset files (relative to the spec), each
    /// as likely.
    pub presets: Vec<String>,
    /// A scene for every sample instead of the built-in street (or the
    /// scene a preset names): a glTF file or a scene binding, relative to
    /// the spec.
    #[serde(default)]
    pub scene: Option<String>,
    /// Rain rate, mm/h (0 to 200).
    #[serde(default = "preset_draw")]
    pub rain_rate: Draw,
    /// Seconds since the rain began.
    #[serde(default = "preset_draw")]
    pub time_s: Draw,
    /// Rain that has stopped; none: it rains at the sample's time.
    #[serde(default)]
    pub stopped: Option<Stopped>,
    /// The lights, each as likely.
    #[serde(default = "preset_light")]
    pub light: Vec<Light>,
    /// Cameras (driver, roadside, top, ego, or a camera of the scene by
    /// name), each as likely.
    #[serde(default = "driver")]
    pub cameras: Vec<String>,
    /// Cars on the road (a whole number, 0 to 64).
    #[serde(default = "preset_draw")]
    pub cars: Draw,
    /// The traffic's speed, km/h.
    #[serde(default = "preset_draw")]
    pub car_speed_kmh: Draw,
    /// Scene seeds (the buildings and the cars' paint and places), each as
    /// likely; empty: the preset's.
    #[serde(default)]
    pub scene_seeds: Vec<u64>,
    /// The dataset's seed: every draw is keyed by it and the sample's id.
    #[serde(default)]
    pub seed: u64,
    /// Image size, pixels.
    pub size: (u32, u32),
    pub samples: u64,
    pub splits: Vec<Split>,
    #[serde(default)]
    pub outputs: Outputs,
    /// Each sample's image from the reference path tracer (`render
    /// --reference`, the frame's effects composited over it) instead of
    /// the realtime frame; the labels are the realtime frame's, of the same
    /// geometry.
    #[serde(default)]
    pub reference: bool,
    /// Samples a pixel of the reference (2 to 65536: one sample gives no
    /// estimate of the noise left).
    #[serde(default = "reference_spp")]
    pub reference_spp: u32,
}

fn reference_spp() -> u32 {
    64
}

fn preset_draw() -> Draw {
    Draw::Preset
}
fn preset_light() -> Vec<Light> {
    vec![Light::Preset]
}
fn driver() -> Vec<String> {
    vec!["driver".into()]
}

/// A spec that cannot be used: the field, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    #[error("{0}")]
    Parse(String),
    #[error("{field}: {message}")]
    Field { field: String, message: String },
}

fn field(field: &str, message: impl Into<String>) -> SpecError {
    SpecError::Field {
        field: field.into(),
        message: message.into(),
    }
}

impl Draw {
    /// The values it can give lie in `lo..=hi`, or it is refused naming
    /// `name`.
    fn check(&self, name: &str, lo: f64, hi: f64) -> Result<(), SpecError> {
        let bad = |v: f64| !(v.is_finite() && v >= lo && v <= hi);
        let range = format!("{lo} to {hi}");
        match self {
            Draw::Preset => Ok(()),
            Draw::Fixed(v) if bad(*v) => Err(field(name, format!("{v} is outside {range}"))),
            Draw::List(v) if v.is_empty() => Err(field(name, "the list is empty")),
            Draw::List(v) => match v.iter().find(|x| bad(**x)) {
                Some(x) => Err(field(name, format!("{x} is outside {range}"))),
                None => Ok(()),
            },
            Draw::Uniform { min, max } | Draw::LogUniform { min, max } => {
                if bad(*min) || bad(*max) {
                    Err(field(
                        name,
                        format!("the range {min} to {max} is outside {range}"),
                    ))
                } else if min > max {
                    Err(field(name, format!("min {min} is above max {max}")))
                } else if matches!(self, Draw::LogUniform { .. }) && *min <= 0.0 {
                    Err(field(name, "a log-uniform range must start above 0"))
                } else {
                    Ok(())
                }
            }
            Draw::Fixed(_) => Ok(()),
        }
    }

    /// A value for uniform number `u` in [0, 1); none for [`Draw::Preset`].
    pub fn at(&self, u: f64) -> Option<f64> {
        match self {
            Draw::Preset => None,
            Draw::Fixed(v) => Some(*v),
            Draw::List(v) => Some(v[((u * v.len() as f64) as usize).min(v.len() - 1)]),
            Draw::Uniform { min, max } => Some(min + (max - min) * u),
            Draw::LogUniform { min, max } => Some((min.ln() + (max.ln() - min.ln()) * u).exp()),
        }
    }
}

/// A spec's RON text parsed (a syntax error names its line and column).
pub(crate) fn parse_spec<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, SpecError> {
    ron::Options::default()
        .from_str(text)
        .map_err(|e| SpecError::Parse(format!("{}: {}", e.span.start, e.code)))
}

/// A spec's `format_version` against the one this build reads.
pub(crate) fn check_version(version: u32, reads: u32) -> Result<(), SpecError> {
    if version == reads {
        return Ok(());
    }
    Err(field(
        "format_version",
        format!("version {version} is not one this build reads ({reads})"),
    ))
}

impl Spec {
    /// Parses a spec and checks it.
    pub fn from_ron(text: &str) -> Result<Spec, SpecError> {
        let spec: Spec = parse_spec(text)?;
        spec.check()?;
        Ok(spec)
    }

    /// Checks every field: the version, the ranges, the splits.
    pub fn check(&self) -> Result<(), SpecError> {
        check_version(self.format_version, FORMAT_VERSION)?;
        if self.presets.is_empty() {
            return Err(field("presets", "the list is empty"));
        }
        self.rain_rate.check("rain_rate", 0.0, 200.0)?;
        self.time_s.check("time_s", 0.0, 1e7)?;
        if let Some(s) = &self.stopped {
            if !(0.0..=1.0).contains(&s.share) {
                return Err(field(
                    "stopped.share",
                    format!("{} is outside 0 to 1", s.share),
                ));
            }
            if s.for_s == Draw::Preset {
                return Err(field(
                    "stopped.for_s",
                    "give how long before the sample's time the rain stopped",
                ));
            }
            s.for_s.check("stopped.for_s", 0.0, 1e7)?;
        }
        if self.light.is_empty() {
            return Err(field("light", "the list is empty"));
        }
        if self.cameras.is_empty() {
            return Err(field("cameras", "the list is empty"));
        }
        self.cars
            .check("cars", 0.0, crate::preset::Traffic::MAX_CARS as f64)?;
        self.car_speed_kmh.check("car_speed_kmh", 0.0, 250.0)?;
        let (w, h) = self.size;
        if w == 0 || h == 0 || w > MAX_SIZE || h > MAX_SIZE {
            return Err(field(
                "size",
                format!("{w}x{h}: each side must be 1 to {}", MAX_SIZE),
            ));
        }
        if !(2..=65_536).contains(&self.reference_spp) {
            return Err(field(
                "reference_spp",
                format!(
                    "{} is outside 2 to 65536 (one sample gives no estimate of the noise)",
                    self.reference_spp
                ),
            ));
        }
        if self.samples == 0 || self.samples > 1_000_000 {
            return Err(field(
                "samples",
                format!("{} is outside 1 to 1000000", self.samples),
            ));
        }
        if self.splits.is_empty() {
            return Err(field("splits", "the list is empty"));
        }
        let mut names = std::collections::BTreeSet::new();
        for s in &self.splits {
            let plain = !s.name.is_empty()
                && s.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
            if !plain {
                return Err(field(
                    "splits",
                    format!("{:?}: a split's name is letters, digits, - and _", s.name),
                ));
            }
            if !names.insert(&s.name) {
                return Err(field("splits", format!("{:?} is named twice", s.name)));
            }
            if !(s.fraction.is_finite() && s.fraction >= 0.0) {
                return Err(field(
                    "splits",
                    format!("{:?}: fraction {} is below 0", s.name, s.fraction),
                ));
            }
        }
        let sum: f64 = self.splits.iter().map(|s| s.fraction).sum();
        if (sum - 1.0).abs() > 1e-6 {
            return Err(field(
                "splits",
                format!("the fractions sum to {sum}, not 1"),
            ));
        }
        Ok(())
    }

    /// What the samples are a function of: the spec without its count (a
    /// dataset grows by its count; its samples stay the same).
    pub fn identity(&self) -> String {
        let mut s = self.clone();
        s.samples = 0;
        let text = serde_json::to_string(&s).expect("a spec serialises");
        format!("{:016x}", fnv(text.as_bytes()))
    }

    /// The fields in which this spec differs from `other` (a spec as
    /// JSON, as a dataset's folder records it), but the count: each as
    /// `field: this here, that there`.
    pub fn differences(&self, other: &serde_json::Value) -> Vec<String> {
        let mine = serde_json::to_value(self).unwrap_or_default();
        let empty = serde_json::Map::new();
        let (a, b) = (
            mine.as_object().unwrap_or(&empty),
            other.as_object().unwrap_or(&empty),
        );
        let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
        keys.sort();
        keys.dedup();
        keys.into_iter()
            .filter(|k| *k != "samples" && a.get(*k) != b.get(*k))
            .map(|k| {
                let show = |v: Option<&serde_json::Value>| {
                    v.map_or("nothing".to_string(), |v| v.to_string())
                };
                format!("{k}: {} here, {} there", show(a.get(k)), show(b.get(k)))
            })
            .collect()
    }

    /// Sample `id`, drawn.
    pub fn sample(&self, id: u64) -> Sample {
        let u = |salt: u64| unit(self.seed, id, salt);
        let pick = |n: usize, salt: u64| ((u(salt) * n as f64) as usize).min(n - 1);
        let time_s = self.time_s.at(u(2));
        let stopped_for_s = self
            .stopped
            .as_ref()
            .and_then(|s| (u(3) < s.share).then(|| s.for_s.at(u(4)).unwrap_or(0.0)));
        // the split: where the id's number falls among the fractions
        let at = u(0);
        let mut sum = 0.0;
        let mut split = self.splits.len() - 1;
        for (i, s) in self.splits.iter().enumerate() {
            sum += s.fraction;
            if at < sum {
                split = i;
                break;
            }
        }
        Sample {
            id,
            seed: mix(self.seed ^ mix(id ^ 0x5eed)),
            split: self.splits[split].name.clone(),
            preset: pick(self.presets.len(), 1),
            rain_rate: self.rain_rate.at(u(5)),
            time_s,
            stopped_for_s,
            light: self.light[pick(self.light.len(), 6)],
            camera: self.cameras[pick(self.cameras.len(), 7)].clone(),
            cars: self.cars.at(u(8)).map(|c| c.floor() as u32),
            car_speed_kmh: self.car_speed_kmh.at(u(9)),
            scene_seed: (!self.scene_seeds.is_empty())
                .then(|| self.scene_seeds[pick(self.scene_seeds.len(), 10)]),
        }
    }
}

/// A sample, drawn from a spec: none where the preset's value stands.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    pub id: u64,
    /// What the sample's effects and water draw their random numbers from.
    pub seed: u64,
    pub split: String,
    /// Index into the spec's presets.
    pub preset: usize,
    pub rain_rate: Option<f64>,
    pub time_s: Option<f64>,
    /// How long before the sample's time the rain stopped.
    pub stopped_for_s: Option<f64>,
    pub light: Light,
    pub camera: String,
    pub cars: Option<u32>,
    pub car_speed_kmh: Option<f64>,
    pub scene_seed: Option<u64>,
}

/// SplitMix64's finaliser.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) for (seed, id, salt).
fn unit(seed: u64, id: u64, salt: u64) -> f64 {
    (mix(seed ^ mix(id ^ mix(salt))) >> 11) as f64 / (1u64 << 53) as f64
}

/// FNV-1a, 64 bits.
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = r#"(
        format_version: 1,
        presets: ["heavy-rain", "wet-night-road"],
        rain_rate: LogUniform(min: 1.0, max: 100.0),
        time_s: Uniform(min: 60.0, max: 3600.0),
        stopped: Some((share: 0.25, for_s: Uniform(min: 60.0, max: 600.0))),
        light: [Day, Overcast, Night],
        cameras: ["driver", "roadside"],
        cars: List([0, 4, 8]),
        size: (320, 180),
        samples: 400,
        splits: [(name: "train", fraction: 0.8), (name: "val", fraction: 0.1), (name: "test", fraction: 0.1)],
    )"#;

    #[test]
    fn a_sample_is_a_function_of_the_spec_and_its_id() {
        let spec = Spec::from_ron(SPEC).unwrap();
        let a: Vec<Sample> = (0..400).map(|i| spec.sample(i)).collect();
        let b: Vec<Sample> = (0..400).rev().map(|i| spec.sample(i)).collect();
        assert!(a.iter().eq(b.iter().rev()));
        // the count does not change a sample
        let mut more = spec.clone();
        more.samples = 4000;
        assert_eq!(more.sample(17), a[17]);
        assert_eq!(more.identity(), spec.identity());
        // the seed does
        let mut other = spec.clone();
        other.seed = 9;
        assert_ne!(other.sample(17), a[17]);
        assert_ne!(other.identity(), spec.identity());
        // the draws cover their ranges and lists
        let rates: Vec<f64> = a.iter().map(|s| s.rain_rate.unwrap()).collect();
        assert!(rates.iter().all(|r| (1.0..=100.0).contains(r)));
        // log-uniform: about as many below 10 as above
        let below = rates.iter().filter(|r| **r < 10.0).count();
        assert!((150..250).contains(&below), "{below}");
        let train = a.iter().filter(|s| s.split == "train").count();
        assert!((280..360).contains(&train), "{train}");
        for c in [0, 4, 8] {
            assert!(a.iter().any(|s| s.cars == Some(c)));
        }
        let stopped = a.iter().filter(|s| s.stopped_for_s.is_some()).count();
        assert!((60..140).contains(&stopped), "{stopped}");
        assert!(a.iter().any(|s| s.light == Light::Night));
        assert!(a.iter().any(|s| s.preset == 1));
    }

    #[test]
    fn bad_specs_are_refused_naming_the_field() {
        let bad = |from: &str, to: &str| {
            let text = SPEC.replace(from, to);
            assert_ne!(text, SPEC, "{from}");
            Spec::from_ron(&text).unwrap_err().to_string()
        };
        let e = bad(
            "LogUniform(min: 1.0, max: 100.0)",
            "Uniform(min: -1.0, max: 10.0)",
        );
        assert!(e.starts_with("rain_rate:"), "{e}");
        let e = bad("LogUniform(min: 1.0, max: 100.0)", "List([5.0, 250.0])");
        assert!(e.starts_with("rain_rate:") && e.contains("250"), "{e}");
        let e = bad("(320, 180)", "(0, 180)");
        assert!(e.starts_with("size:"), "{e}");
        let e = bad("fraction: 0.1)]", "fraction: 0.2)]");
        assert!(e.starts_with("splits:") && e.contains("1.1"), "{e}");
        let e = bad("format_version: 1", "format_version: 7");
        assert!(e.starts_with("format_version:"), "{e}");
        let e = bad("samples: 400", "samples: 0");
        assert!(e.starts_with("samples:"), "{e}");
        let e = bad("share: 0.25", "share: 1.5");
        assert!(e.starts_with("stopped.share:"), "{e}");
        let e = bad("samples: 400", "samples: 400, colour: 3");
        assert!(e.contains("colour"), "{e}");
        let e = bad(
            "samples: 400",
            "samples: 400, reference: true, reference_spp: 0",
        );
        assert!(e.starts_with("reference_spp:"), "{e}");
        // the reference is off unless asked for, at 64 samples a pixel
        let spec = Spec::from_ron(SPEC).unwrap();
        assert!(!spec.reference && spec.reference_spp == 64);
    }
}
