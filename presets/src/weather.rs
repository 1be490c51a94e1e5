//! The weather state a preset stores, and everything derived from it.
//!
//! One physical driver: the rain rate R (mm/h) and the time since the rain
//! began (and since it stopped) decide wetness and water level (through
//! [`crate::control`]), drop sizes, densities and speeds, ripple and splash
//! rates, extinction and visibility ([`crate::physics`]). An artist may pin
//! any derived value with an override; the override is stored in the preset
//! and reported as such.

pub use crate::control::Interpolation;
use crate::control::{RainEvent, SurfaceModel, surface_at};
use crate::physics;
use serde::{Deserialize, Serialize};

/// Named intensities are just rates (mm/h).
pub const INTENSITIES: [(&str, f32); 6] = [
    ("drizzle", 0.5),
    ("light", 2.0),
    ("moderate", 5.0),
    ("heavy", 10.0),
    ("very-heavy", 25.0),
    ("cloudburst", 100.0),
];

/// Largest rain rate the model accepts, mm/h.
pub const MAX_RAIN_RATE: f32 = 200.0;

/// The rate of a named intensity.
pub fn intensity_rate(name: &str) -> Option<f32> {
    let key = name.to_ascii_lowercase().replace(['_', ' '], "-");
    INTENSITIES.iter().find(|(n, _)| *n == key).map(|(_, r)| *r)
}

/// The class of a rate (thesis Table 4.1: light <= 2.5, moderate <= 7.5,
/// heavy above; with drizzle below 1 and the very heavy and cloudburst tail).
pub fn intensity_class(rain_rate: f32) -> &'static str {
    match rain_rate {
        r if r <= 0.0 => "none",
        r if r < 1.0 => "drizzle",
        r if r <= 2.5 => "light",
        r if r <= 7.5 => "moderate",
        r if r < 20.0 => "heavy",
        r if r < 50.0 => "very heavy",
        _ => "cloudburst",
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    /// m/s.
    pub speed: f32,
    /// Direction the wind blows towards, degrees clockwise from +z (north).
    pub direction_deg: f32,
}

impl Default for Wind {
    fn default() -> Self {
        Wind {
            speed: 0.0,
            direction_deg: 0.0,
        }
    }
}

impl Wind {
    /// Velocity over the ground (x, z), m/s.
    pub fn velocity(&self) -> [f32; 2] {
        let a = self.direction_deg.to_radians();
        [self.speed * a.sin(), self.speed * a.cos()]
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sun {
    /// Degrees clockwise from north.
    pub azimuth_deg: f32,
    /// Degrees above the horizon (negative: below).
    pub altitude_deg: f32,
}

impl Default for Sun {
    fn default() -> Self {
        Sun {
            azimuth_deg: 150.0,
            altitude_deg: 35.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Sky {
    #[default]
    Day,
    Overcast,
    Night,
}

/// Explicit values an artist pins instead of the derived ones.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Overrides {
    /// 0..1
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wetness: Option<f32>,
    /// 0..1
    #[serde(skip_serializing_if = "Option::is_none")]
    pub water_level: Option<f32>,
    /// Meteorological visibility (2 % contrast), m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub visibility_m: Option<f32>,
    /// Visible streaks (drops >= 0.5 mm) per m³.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub streak_density_m3: Option<f32>,
    /// Ripple-making impacts per m² per s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ripple_rate_m2_s: Option<f32>,
    /// 0..1
    #[serde(skip_serializing_if = "Option::is_none")]
    pub splash_probability: Option<f32>,
    /// Water film depth above the texture, mm (tyre spray).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub film_depth_mm: Option<f32>,
}

impl Overrides {
    pub fn fields(&self) -> [(&'static str, Option<f32>); 7] {
        [
            ("wetness", self.wetness),
            ("water_level", self.water_level),
            ("visibility_m", self.visibility_m),
            ("streak_density_m3", self.streak_density_m3),
            ("ripple_rate_m2_s", self.ripple_rate_m2_s),
            ("splash_probability", self.splash_probability),
            ("film_depth_mm", self.film_depth_mm),
        ]
    }
}

/// A storm: the rain rate over time, as keys of (seconds, mm/h) in time
/// order, linear or stepped between them. Before the first key the rate is
/// the first key's, after the last the last's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RainTimeline {
    pub keys: Vec<(f32, f32)>,
    #[serde(default, skip_serializing_if = "is_linear")]
    pub interpolation: Interpolation,
}

fn is_linear(i: &Interpolation) -> bool {
    *i == Interpolation::Linear
}

impl RainTimeline {
    /// Reads `T:R,T:R,...` (seconds:mm/h, linear between keys; `step:` in
    /// front for steps). The keys are not checked here ([`Weather::check`]
    /// does, naming the key).
    pub fn parse(text: &str) -> Result<RainTimeline, String> {
        let (interpolation, body) = match text.trim().strip_prefix("step:") {
            Some(rest) => (Interpolation::Step, rest),
            None => (Interpolation::Linear, text.trim()),
        };
        let mut keys = Vec::new();
        for (i, part) in body.split(',').enumerate() {
            let part = part.trim();
            if part.is_empty() && body.trim().is_empty() {
                break;
            }
            let bad = || {
                format!(
                    "key {} ({part:?}): expected SECONDS:MM_PER_H, e.g. 600:25",
                    i + 1
                )
            };
            let (t, r) = part.split_once(':').ok_or_else(bad)?;
            let t: f32 = t.trim().parse().map_err(|_| bad())?;
            let r: f32 = r.trim().parse().map_err(|_| bad())?;
            keys.push((t, r));
        }
        Ok(RainTimeline {
            keys,
            interpolation,
        })
    }

    /// Problems with the keys, each naming the key (1-based).
    pub fn check(&self) -> Vec<String> {
        let mut bad = Vec::new();
        if self.keys.is_empty() {
            bad.push("weather.rain_timeline has no key: give at least one (seconds, mm/h)".into());
        }
        for (i, &(t, r)) in self.keys.iter().enumerate() {
            let key = format!("weather.rain_timeline key {} ({t} s, {r} mm/h)", i + 1);
            if !t.is_finite() || !(0.0..=1e7).contains(&t) {
                bad.push(format!("{key}: the time is outside 0..=10000000 s"));
            }
            if !r.is_finite() || !(0.0..=MAX_RAIN_RATE).contains(&r) {
                bad.push(format!(
                    "{key}: the rate is outside 0..={MAX_RAIN_RATE} mm/h"
                ));
            }
            if i > 0 {
                let before = self.keys[i - 1].0;
                if t == before {
                    bad.push(format!("{key}: the same time as key {i}"));
                } else if t < before {
                    bad.push(format!(
                        "{key}: before key {i} ({before} s): keys go in time order"
                    ));
                }
            }
        }
        bad
    }

    /// The closest two keys may come, seconds.
    pub const KEY_GAP_S: f32 = 1.0;

    /// Moves key `i` to (`t`, `rate`): the time stays between its
    /// neighbours' (keys keep their order) and at or above 0, the rate in
    /// 0..=200 mm/h.
    pub fn move_key(&mut self, i: usize, t: f32, rate: f32) {
        // a key that is gone (an undo during a drag) moves nothing
        if i >= self.keys.len() {
            return;
        }
        let lo = if i == 0 {
            0.0
        } else {
            self.keys[i - 1].0 + Self::KEY_GAP_S
        };
        let hi = self.keys.get(i + 1).map_or(1e7, |k| k.0 - Self::KEY_GAP_S);
        if let Some(k) = self.keys.get_mut(i) {
            *k = (t.clamp(lo, hi.max(lo)), rate.clamp(0.0, MAX_RAIN_RATE));
        }
    }

    /// Adds a key at (`t`, `rate`) in time order; none closer than
    /// [`Self::KEY_GAP_S`] to another key. Its index, if it was added.
    pub fn add_key(&mut self, t: f32, rate: f32) -> Option<usize> {
        let t = t.max(0.0);
        if self.keys.iter().any(|k| (k.0 - t).abs() < Self::KEY_GAP_S) {
            return None;
        }
        let at = self.keys.partition_point(|k| k.0 < t);
        self.keys.insert(at, (t, rate.clamp(0.0, MAX_RAIN_RATE)));
        Some(at)
    }

    /// Removes key `i`, unless it is the last one left.
    pub fn remove_key(&mut self, i: usize) -> bool {
        if self.keys.len() <= 1 || i >= self.keys.len() {
            return false;
        }
        self.keys.remove(i);
        true
    }

    /// The timeline a constant rate (that may stop once) is shorthand for.
    /// (One definition of the shorthand: [`RainEvent::constant`]'s keys.)
    pub fn of_constant(rain_rate: f32, stopped_after: Option<f32>) -> RainTimeline {
        let ev = RainEvent::constant(rain_rate as f64, stopped_after.map(f64::from));
        RainTimeline {
            keys: ev
                .keys()
                .iter()
                .map(|&(t, r)| (t as f32, r as f32))
                .collect(),
            interpolation: Interpolation::Step,
        }
    }

    pub fn event(&self) -> RainEvent {
        RainEvent::timeline(
            self.keys
                .iter()
                .map(|&(t, r)| (t as f64, r as f64))
                .collect(),
            self.interpolation,
        )
    }
}

/// The weather state of a preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weather {
    /// Rain rate, mm/h (0 to 200); 0 where a storm timeline gives the rain.
    #[serde(default)]
    pub rain_rate: f32,
    /// Seconds since the rain began.
    #[serde(default)]
    pub time: f32,
    /// Seconds after its start when the rain stopped; none: still raining.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped_after: Option<f32>,
    /// A storm whose rate changes over time, instead of `rain_rate` and
    /// `stopped_after` (which are its shorthand: a constant rate from time
    /// 0 that may stop once); `time` is then the time on the timeline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rain_timeline: Option<RainTimeline>,
    #[serde(default)]
    pub wind: Wind,
    #[serde(default)]
    pub sun: Sun,
    #[serde(default)]
    pub sky: Sky,
    /// Cloud cover, 0..1.
    #[serde(default)]
    pub cloudiness: f32,
    /// Extinction of background fog (haze) added to the rain's, m⁻¹.
    #[serde(default)]
    pub fog_extinction: f32,
    /// The rain-control model's surface parameters.
    #[serde(default, skip_serializing_if = "is_default_surface")]
    pub surface: SurfaceModel,
    #[serde(default, skip_serializing_if = "is_default_overrides")]
    pub overrides: Overrides,
    /// CARLA's parameters that rainforge does not model, kept from an
    /// import (`weather --from-carla`) for the way back (`--to-carla`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carla: Option<crate::kept::CarlaKept>,
}

fn is_default_surface(s: &SurfaceModel) -> bool {
    *s == SurfaceModel::default()
}

fn is_default_overrides(o: &Overrides) -> bool {
    *o == Overrides::default()
}

impl Default for Weather {
    fn default() -> Self {
        Weather::raining(0.0, 0.0)
    }
}

impl Weather {
    /// Rain at `rain_rate` for `time` seconds, everything else default.
    pub fn raining(rain_rate: f32, time: f32) -> Weather {
        Weather {
            rain_rate,
            time,
            stopped_after: None,
            rain_timeline: None,
            wind: Wind::default(),
            sun: Sun::default(),
            sky: Sky::Day,
            cloudiness: if rain_rate > 0.0 { 0.8 } else { 0.2 },
            fog_extinction: 0.0,
            surface: SurfaceModel::default(),
            overrides: Overrides::default(),
            carla: None,
        }
    }

    /// Problems with the values, each naming its field.
    pub fn check(&self) -> Vec<String> {
        let mut bad = Vec::new();
        let mut range = |name: &str, v: f32, lo: f32, hi: f32| {
            if !v.is_finite() {
                bad.push(format!("weather.{name} is not a finite number ({v})"));
            } else if v < lo || v > hi {
                bad.push(format!("weather.{name} = {v} is outside {lo}..={hi}"));
            }
        };
        range("rain_rate", self.rain_rate, 0.0, MAX_RAIN_RATE);
        range("time", self.time, 0.0, 1e7);
        if let Some(s) = self.stopped_after {
            range("stopped_after", s, 0.0, 1e7);
        }
        range("wind.speed", self.wind.speed, 0.0, 80.0);
        range("wind.direction_deg", self.wind.direction_deg, -360.0, 360.0);
        range("sun.azimuth_deg", self.sun.azimuth_deg, -360.0, 360.0);
        range("sun.altitude_deg", self.sun.altitude_deg, -90.0, 90.0);
        range("cloudiness", self.cloudiness, 0.0, 1.0);
        range("fog_extinction", self.fog_extinction, 0.0, 1.0);
        for (name, v) in self.surface.fields() {
            let hi = if name == "runoff_start" { 0.99 } else { 1e6 };
            range(&format!("surface.{name}"), v, 0.0, hi);
        }
        for (name, v) in self.overrides.fields() {
            if let (Some(v), Some(f)) = (v, derived_field(name)) {
                range(
                    &format!("overrides.{name}"),
                    v,
                    f.range.0 as f32,
                    f.range.1 as f32,
                );
            }
        }
        if let Some(tl) = &self.rain_timeline {
            bad.extend(tl.check());
            if self.rain_rate != 0.0 || self.stopped_after.is_some() {
                bad.push(
                    "weather.rain_timeline and weather.rain_rate/stopped_after both give the rain: keep the timeline and set rain_rate to 0 without stopped_after, or drop the timeline".into(),
                );
            }
        }
        bad
    }

    /// The rain over time: the timeline, or the constant rate that may
    /// stop once.
    pub fn event(&self) -> RainEvent {
        match &self.rain_timeline {
            Some(tl) => tl.event(),
            None => RainEvent::constant(self.rain_rate as f64, self.stopped_after.map(f64::from)),
        }
    }

    /// The rate falling at `time`, mm/h.
    pub fn rate_at(&self, time: f32) -> f32 {
        self.event().rate_at(time as f64) as f32
    }

    /// Rain at `rain_rate` from now on: the timeline and a stop are dropped.
    pub fn set_constant_rate(&mut self, rain_rate: f32) {
        self.rain_rate = rain_rate;
        self.stopped_after = None;
        self.rain_timeline = None;
    }

    /// The storm `timeline` instead of a constant rate.
    pub fn set_timeline(&mut self, timeline: RainTimeline) {
        self.rain_rate = 0.0;
        self.stopped_after = None;
        self.rain_timeline = Some(timeline);
    }

    /// The rain and the surface over time, sampled at `samples` evenly
    /// spaced times from 0 to `until` seconds (pinned wetness and water
    /// level stay at their pins). Cheaper than deriving at each time: one
    /// rain-control clock steps through them.
    pub fn over_time(&self, until: f32, samples: usize) -> Vec<Sample> {
        let ev = self.event();
        let mut clock = crate::control::RainClock::new(self.surface, ev.clone());
        let n = samples.max(2);
        (0..n)
            .map(|i| {
                let t = until.max(0.0) as f64 * i as f64 / (n - 1) as f64;
                let (w, l) = clock.at(t);
                Sample {
                    time_s: t,
                    rain_rate_mm_h: ev.rate_at(t).clamp(0.0, MAX_RAIN_RATE as f64),
                    wetness: self.overrides.wetness.map_or(w, f64::from),
                    water_level: self.overrides.water_level.map_or(l, f64::from),
                }
            })
            .collect()
    }

    /// How long a plot of the weather should run: the storm, and an hour
    /// after its last key (or the stop) to show the drying, and past the
    /// state's own time.
    pub fn plot_span(&self) -> f32 {
        let end = match (&self.rain_timeline, self.stopped_after) {
            (Some(tl), _) => tl.keys.last().map_or(0.0, |k| k.0),
            (None, Some(stop)) => stop,
            (None, None) => 0.0,
        };
        (end + 3600.0).max(self.time * 1.25).max(600.0)
    }

    /// Everything derived from the state, with overrides applied.
    pub fn derive(&self) -> Derived {
        Derived::of(self)
    }
}

/// The rain and the surface at one time ([`Weather::over_time`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    pub time_s: f64,
    pub rain_rate_mm_h: f64,
    pub wetness: f64,
    pub water_level: f64,
}

/// A derived quantity: its value and whether an override set it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantity {
    pub value: f64,
    pub unit: &'static str,
    pub overridden: bool,
}

/// One quantity of the derived block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivedField {
    /// Its name in [`Derived`], in a frame's JSON and, where it can be
    /// pinned, in `weather.overrides`.
    pub name: &'static str,
    /// How the report (`rainforge weather`) names it.
    pub label: &'static str,
    pub unit: &'static str,
    /// The values it takes (for a pinnable one, the values a pin may set).
    pub range: (f64, f64),
    /// Whether `weather.overrides` may pin it.
    pub pinnable: bool,
}

const fn field(
    name: &'static str,
    label: &'static str,
    unit: &'static str,
    range: (f64, f64),
    pinnable: bool,
) -> DerivedField {
    DerivedField {
        name,
        label,
        unit,
        range,
        pinnable,
    }
}

/// A pin's largest value where no physical bound is nearer.
const PIN_MAX: f64 = 1e9;

/// The derived block, declared once: every quantity of [`Derived`] in
/// report order, with its unit and range and whether it can be pinned.
/// The units of a derived state, the report, and the checks of
/// `weather.overrides` are made from it; a test checks [`Derived`]'s
/// fields and [`Overrides`]' against it.
pub const DERIVED: [DerivedField; 19] = [
    field("wetness", "wetness", "0-1", (0.0, 1.0), true),
    field("water_level", "water level", "0-1", (0.0, 1.0), true),
    field(
        "lambda_per_mm",
        "Marshall-Palmer lambda",
        "1/mm",
        (0.0, 1e3),
        false,
    ),
    field("drops_per_m3", "drops per m^3", "1/m^3", (0.0, 1e5), false),
    field(
        "median_volume_diameter_mm",
        "median volume diameter",
        "mm",
        (0.0, 10.0),
        false,
    ),
    field(
        "liquid_water_content_g_m3",
        "liquid water content",
        "g/m^3",
        (0.0, 20.0),
        false,
    ),
    field(
        "drop_flux_m2_s",
        "drop flux",
        "1/(m^2 s)",
        (0.0, 1e5),
        false,
    ),
    field(
        "flux_rain_rate_mm_h",
        "rain rate from drop flux",
        "mm/h",
        (0.0, 400.0),
        false,
    ),
    field(
        "streak_density_m3",
        "streak density (D >= 0.5 mm)",
        "1/m^3",
        (0.0, PIN_MAX),
        true,
    ),
    field(
        "mean_fall_speed_m_s",
        "mean fall speed (D >= 0.5 mm)",
        "m/s",
        (0.0, 10.0),
        false,
    ),
    field(
        "ripple_rate_m2_s",
        "ripple rate (D >= 0.5 mm)",
        "1/(m^2 s)",
        (0.0, PIN_MAX),
        true,
    ),
    field(
        "splash_probability",
        "splash probability",
        "0-1",
        (0.0, 1.0),
        true,
    ),
    field(
        "splash_rate_m2_s",
        "splash rate",
        "1/(m^2 s)",
        (0.0, PIN_MAX),
        false,
    ),
    field(
        "extinction_per_km",
        "extinction",
        "1/km",
        (0.0, PIN_MAX),
        false,
    ),
    field(
        "visibility_m",
        "visibility (2 % contrast)",
        "m",
        (0.0, PIN_MAX),
        true,
    ),
    field(
        "visibility_wmo_m",
        "visibility (WMO, 5 %)",
        "m",
        (0.0, PIN_MAX),
        false,
    ),
    field(
        "film_depth_mm",
        "water film depth",
        "mm",
        (0.0, PIN_MAX),
        true,
    ),
    field(
        "container_drop_count",
        "container drop count (40x15x80)",
        "drops",
        (0.0, 1e9),
        false,
    ),
    field(
        "container_spawn_rate_s",
        "container spawn rate",
        "1/s",
        (0.0, 1e9),
        false,
    ),
];

/// The declaration of derived quantity `name`.
pub fn derived_field(name: &str) -> Option<&'static DerivedField> {
    DERIVED.iter().find(|f| f.name == name)
}

/// Every quantity the weather model derives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Derived {
    /// The rate falling now (0 once the rain stopped).
    pub rain_rate_mm_h: f64,
    /// The rate of the rain event (a storm timeline's: its peak).
    pub event_rain_rate_mm_h: f64,
    /// When the rain stopped, seconds after its start (a storm timeline's:
    /// the last stop before now).
    pub stopped_after_s: Option<f64>,
    /// The keys of the storm timeline; none: a constant rate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timeline_keys: Option<usize>,
    pub intensity: &'static str,
    pub time_s: f64,
    pub raining: bool,
    pub wetness: Quantity,
    pub water_level: Quantity,
    pub lambda_per_mm: Quantity,
    pub drops_per_m3: Quantity,
    pub median_volume_diameter_mm: Quantity,
    pub liquid_water_content_g_m3: Quantity,
    pub drop_flux_m2_s: Quantity,
    pub flux_rain_rate_mm_h: Quantity,
    pub streak_density_m3: Quantity,
    pub mean_fall_speed_m_s: Quantity,
    pub ripple_rate_m2_s: Quantity,
    pub splash_probability: Quantity,
    /// Splashes per m² per s: the drop flux x the splash probability.
    pub splash_rate_m2_s: Quantity,
    pub extinction_per_km: Quantity,
    pub visibility_m: Quantity,
    pub visibility_wmo_m: Quantity,
    pub film_depth_mm: Quantity,
    pub container_drop_count: Quantity,
    pub container_spawn_rate_s: Quantity,
    pub wind_velocity_m_s: [f32; 2],
    pub size_histogram: Vec<physics::SizeBin>,
    /// What a pinned streak density asks of the drops in the air: the pin
    /// over the model's streak density (1 unpinned). The rain effects'
    /// spawn rates follow it (the weather block's `drop_scale`).
    #[serde(skip)]
    pub drop_scale: f64,
    /// What a pinned ripple rate asks of the ripples' impacts: the pin over
    /// the model's rate (1 unpinned). The water simulation's drop flux
    /// follows it.
    #[serde(skip)]
    pub ripple_scale: f64,
}

/// Gallaway defaults: 1 mm texture, 3.5 m drainage path (one lane), 2 %
/// cross slope.
/// Mean texture depth of the road, mm: the water it holds when saturated.
pub const TEXTURE_MM: f64 = 1.0;
const DRAINAGE_M: f64 = 3.5;
const CROSS_SLOPE: f64 = 0.02;
/// Visibility of clear air, m.
pub const CLEAR_AIR_M: f64 = 100_000.0;
/// Smallest drop seen as a streak and making a visible ripple, mm.
const VISIBLE_DROP_MM: f64 = 0.5;

/// Quantity `name` of the derived block at `value`, in its declared unit.
fn q(name: &str, value: f64) -> Quantity {
    Quantity {
        value,
        unit: derived_field(name).map_or("", |f| f.unit),
        overridden: false,
    }
}

fn pin(q: &mut Quantity, o: Option<f32>) {
    if let Some(v) = o {
        q.value = v as f64;
        q.overridden = true;
    }
}

impl Derived {
    pub fn of(w: &Weather) -> Derived {
        let ev = w.event();
        let t = w.time as f64;
        // the rate of the event: the constant rate, or the timeline's now
        let r = match &w.rain_timeline {
            Some(_) => ev.rate_at(t),
            None => w.rain_rate as f64,
        }
        .clamp(0.0, MAX_RAIN_RATE as f64);
        let raining = ev.rate_at(t) > 0.0;
        // the surface follows the history; the air holds rain only while it falls
        let (wet, level) = surface_at(&w.surface, &ev, t);
        let r_air = if raining { r } else { 0.0 };
        let l = physics::lambda(r_air);
        let streaks = physics::drops_per_m3_above(r_air, VISIBLE_DROP_MM);
        // mean speed of visible drops, weighted by their number
        let mean_speed = if streaks > 0.0 {
            physics::drop_flux_above(r_air, VISIBLE_DROP_MM) / streaks
        } else {
            0.0
        };
        let beta = physics::extinction(r_air) + w.fog_extinction.max(0.0) as f64;
        // clear air is capped at 100 km
        let vis = |k: f64| {
            if beta > 0.0 {
                (k / beta).min(CLEAR_AIR_M)
            } else {
                CLEAR_AIR_M
            }
        };
        let (count, rate, splash) = physics::container_figures(r_air);
        let mut d = Derived {
            rain_rate_mm_h: r_air,
            event_rain_rate_mm_h: match &w.rain_timeline {
                Some(_) => ev.peak_rate(),
                None => r,
            },
            stopped_after_s: match &w.rain_timeline {
                Some(_) => ev.stopped_at(t),
                None => w.stopped_after.map(f64::from),
            },
            timeline_keys: w.rain_timeline.as_ref().map(|tl| tl.keys.len()),
            intensity: intensity_class(r_air as f32),
            time_s: w.time as f64,
            raining,
            wetness: q("wetness", wet),
            water_level: q("water_level", level),
            lambda_per_mm: q("lambda_per_mm", if l.is_finite() { l } else { 0.0 }),
            drops_per_m3: q("drops_per_m3", physics::drops_per_m3_above(r_air, 0.0)),
            median_volume_diameter_mm: q(
                "median_volume_diameter_mm",
                if l.is_finite() { 3.67 / l } else { 0.0 },
            ),
            liquid_water_content_g_m3: q(
                "liquid_water_content_g_m3",
                physics::liquid_water_content(r_air),
            ),
            drop_flux_m2_s: q("drop_flux_m2_s", physics::drop_flux_above(r_air, 0.0)),
            flux_rain_rate_mm_h: q("flux_rain_rate_mm_h", physics::flux_rain_rate(r_air)),
            streak_density_m3: q("streak_density_m3", streaks),
            mean_fall_speed_m_s: q("mean_fall_speed_m_s", mean_speed),
            ripple_rate_m2_s: q(
                "ripple_rate_m2_s",
                physics::drop_flux_above(r_air, VISIBLE_DROP_MM),
            ),
            splash_probability: q("splash_probability", splash),
            splash_rate_m2_s: q("splash_rate_m2_s", 0.0),
            extinction_per_km: q("extinction_per_km", beta * 1000.0),
            visibility_m: q("visibility_m", vis(3.912)),
            visibility_wmo_m: q("visibility_wmo_m", vis(2.996)),
            film_depth_mm: q(
                "film_depth_mm",
                physics::water_film_depth(r_air, TEXTURE_MM, DRAINAGE_M, CROSS_SLOPE),
            ),
            container_drop_count: q("container_drop_count", count),
            container_spawn_rate_s: q("container_spawn_rate_s", rate),
            wind_velocity_m_s: w.wind.velocity(),
            size_histogram: physics::size_histogram(r_air),
            drop_scale: 1.0,
            ripple_scale: 1.0,
        };
        let o = &w.overrides;
        pin(&mut d.wetness, o.wetness);
        pin(&mut d.water_level, o.water_level);
        pin(&mut d.visibility_m, o.visibility_m);
        if let Some(v) = o.visibility_m {
            // keep the three optical figures consistent with the pinned one
            let beta = 3.912 / v.max(1e-3) as f64;
            d.extinction_per_km = Quantity {
                value: beta * 1000.0,
                overridden: true,
                ..d.extinction_per_km
            };
            d.visibility_wmo_m = Quantity {
                value: 2.996 / beta,
                overridden: true,
                ..d.visibility_wmo_m
            };
        }
        // a pinned figure of the rain scales the rain there is: without
        // rain it stays 0 (a pin makes no drops of none)
        let model = (d.streak_density_m3.value, d.ripple_rate_m2_s.value);
        if raining {
            pin(&mut d.streak_density_m3, o.streak_density_m3);
            pin(&mut d.ripple_rate_m2_s, o.ripple_rate_m2_s);
        }
        let ratio = |q: &Quantity, model: f64| {
            if q.overridden && model > 0.0 {
                q.value / model
            } else {
                1.0
            }
        };
        d.drop_scale = ratio(&d.streak_density_m3, model.0);
        d.ripple_scale = ratio(&d.ripple_rate_m2_s, model.1);
        pin(&mut d.splash_probability, o.splash_probability);
        pin(&mut d.film_depth_mm, o.film_depth_mm);
        d.splash_rate_m2_s = Quantity {
            value: d.drop_flux_m2_s.value * d.splash_probability.value,
            overridden: d.splash_probability.overridden,
            ..d.splash_rate_m2_s
        };
        d
    }

    /// Quantity `name` of the block (its [`DERIVED`] name).
    pub fn get(&self, name: &str) -> Option<&Quantity> {
        Some(match name {
            "wetness" => &self.wetness,
            "water_level" => &self.water_level,
            "lambda_per_mm" => &self.lambda_per_mm,
            "drops_per_m3" => &self.drops_per_m3,
            "median_volume_diameter_mm" => &self.median_volume_diameter_mm,
            "liquid_water_content_g_m3" => &self.liquid_water_content_g_m3,
            "drop_flux_m2_s" => &self.drop_flux_m2_s,
            "flux_rain_rate_mm_h" => &self.flux_rain_rate_mm_h,
            "streak_density_m3" => &self.streak_density_m3,
            "mean_fall_speed_m_s" => &self.mean_fall_speed_m_s,
            "ripple_rate_m2_s" => &self.ripple_rate_m2_s,
            "splash_probability" => &self.splash_probability,
            "splash_rate_m2_s" => &self.splash_rate_m2_s,
            "extinction_per_km" => &self.extinction_per_km,
            "visibility_m" => &self.visibility_m,
            "visibility_wmo_m" => &self.visibility_wmo_m,
            "film_depth_mm" => &self.film_depth_mm,
            "container_drop_count" => &self.container_drop_count,
            "container_spawn_rate_s" => &self.container_spawn_rate_s,
            _ => return None,
        })
    }

    /// (label, quantity) for every scalar, in report order.
    pub fn quantities(&self) -> Vec<(&'static str, &Quantity)> {
        DERIVED
            .iter()
            .filter_map(|f| Some((f.label, self.get(f.name)?)))
            .collect()
    }

    /// A human-readable report, one quantity a line, with units.
    pub fn report(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let history = match (self.raining, self.stopped_after_s, self.timeline_keys) {
            (true, _, Some(n)) => format!("raining, on a storm timeline of {n} keys"),
            (false, Some(stop), Some(n)) => format!(
                "the rain stopped {:.0} s ago, on a storm timeline of {n} keys",
                self.time_s - stop
            ),
            (false, None, Some(n)) => format!("no rain yet, on a storm timeline of {n} keys"),
            (true, _, None) => format!("raining for {:.0} s", self.time_s),
            (false, Some(stop), None) if self.event_rain_rate_mm_h > 0.0 => format!(
                "{:.3} mm/h fell for {stop:.0} s and stopped {:.0} s ago",
                self.event_rain_rate_mm_h,
                self.time_s - stop
            ),
            _ => "no rain".to_string(),
        };
        let _ = writeln!(
            s,
            "rain rate {:.3} mm/h ({}), t = {:.1} s: {history}",
            self.rain_rate_mm_h, self.intensity, self.time_s
        );
        for (name, q) in self.quantities() {
            let v = format!("{:.4}", q.value);
            let _ = writeln!(
                s,
                "  {name:<34} {v:>14} {}{}",
                q.unit,
                if q.overridden { "  (override)" } else { "" }
            );
        }
        let _ = writeln!(
            s,
            "  {:<34} {:>14} m/s",
            "wind (x, z)",
            format!(
                "{:.2}, {:.2}",
                self.wind_velocity_m_s[0], self.wind_velocity_m_s[1]
            )
        );
        let _ = writeln!(s, "  drop-size histogram (bins 0.5 mm wide):");
        let _ = writeln!(
            s,
            "    {:>6} {:>14} {:>12} {:>10}",
            "D mm", "N(D) /m^3/mm", "drops /m^3", "v m/s"
        );
        for b in &self.size_histogram {
            let _ = writeln!(
                s,
                "    {:>6.2} {:>14.2} {:>12.2} {:>10.2}",
                b.diameter_mm, b.density_per_m3_mm, b.drops_per_m3, b.velocity_m_s
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names of the quantities a derived state serializes (its fields
    /// shaped as a [`Quantity`]), with their units.
    fn serialized(d: &Derived) -> Vec<(String, String)> {
        let json = serde_json::to_value(d).unwrap();
        let mut out: Vec<(String, String)> = json
            .as_object()
            .unwrap()
            .iter()
            .filter(|(_, v)| v.get("value").is_some() && v.get("overridden").is_some())
            .map(|(k, v)| (k.clone(), v["unit"].as_str().unwrap().to_string()))
            .collect();
        out.sort();
        out
    }

    #[test]
    fn the_derived_block_follows_its_declaration() {
        let d = Weather::raining(10.0, 600.0).derive();
        let mut declared: Vec<(String, String)> = DERIVED
            .iter()
            .map(|f| (f.name.to_string(), f.unit.to_string()))
            .collect();
        declared.sort();
        assert_eq!(serialized(&d), declared);
        for f in &DERIVED {
            let q = d
                .get(f.name)
                .unwrap_or_else(|| panic!("{} has no quantity", f.name));
            assert_eq!(q.unit, f.unit, "{}", f.name);
        }
        let labels: Vec<_> = d.quantities().iter().map(|(l, _)| *l).collect();
        assert_eq!(labels, DERIVED.map(|f| f.label));
        // what can be pinned is what the overrides hold
        let mut pins: Vec<_> = Overrides::default().fields().map(|(n, _)| n).to_vec();
        pins.sort();
        let mut pinnable: Vec<_> = DERIVED
            .iter()
            .filter(|f| f.pinnable)
            .map(|f| f.name)
            .collect();
        pinnable.sort();
        assert_eq!(pins, pinnable);
    }

    #[test]
    fn the_model_stays_in_the_declared_ranges() {
        for rate in [0.0, 0.1, 0.5, 2.0, 10.0, 50.0, 100.0, 200.0] {
            for time in [0.0, 60.0, 600.0, 3600.0, 36_000.0] {
                let d = Weather::raining(rate, time).derive();
                for f in &DERIVED {
                    let v = d.get(f.name).unwrap().value;
                    assert!(
                        v >= f.range.0 && v <= f.range.1,
                        "{} = {v} at {rate} mm/h, {time} s: outside {:?}",
                        f.name,
                        f.range
                    );
                }
            }
        }
    }

    #[test]
    fn timeline_keys_move_between_their_neighbours_and_stay_in_range() {
        let mut tl = RainTimeline::parse("0:1,600:50,1200:0").unwrap();
        tl.move_key(1, 5000.0, 300.0);
        assert_eq!(tl.keys[1], (1199.0, MAX_RAIN_RATE));
        tl.move_key(1, -10.0, -5.0);
        assert_eq!(tl.keys[1], (1.0, 0.0));
        tl.move_key(0, -3.0, 2.0);
        assert_eq!(tl.keys[0], (0.0, 2.0));
        assert_eq!(tl.add_key(900.0, 20.0), Some(2));
        assert_eq!(tl.add_key(900.5, 20.0), None);
        assert_eq!(tl.keys.len(), 4);
        assert!(tl.check().is_empty(), "{:?}", tl.check());
        assert!(tl.remove_key(0) && tl.remove_key(0) && tl.remove_key(0));
        assert!(!tl.remove_key(0), "the last key stays");
        tl.move_key(5, 1.0, 1.0);
        assert_eq!(tl.keys.len(), 1, "a key that is gone moves nothing");
        // the shorthand's timeline gives the shorthand's weather
        let mut a = Weather::raining(7.0, 1500.0);
        a.stopped_after = Some(1000.0);
        let mut b = a.clone();
        b.set_timeline(RainTimeline::of_constant(7.0, Some(1000.0)));
        let (da, db) = (a.derive(), b.derive());
        assert_eq!(
            (da.wetness, da.water_level, da.raining),
            (db.wetness, db.water_level, db.raining)
        );
    }

    #[test]
    fn pins_are_checked_against_the_declared_ranges() {
        let mut w = Weather::raining(5.0, 60.0);
        w.overrides.splash_probability = Some(0.3);
        w.overrides.film_depth_mm = Some(2.0);
        assert!(w.check().is_empty(), "{:?}", w.check());
        let d = w.derive();
        assert_eq!(d.splash_probability.value, 0.3f32 as f64);
        assert!(d.splash_probability.overridden && d.splash_rate_m2_s.overridden);
        w.overrides.splash_probability = Some(1.5);
        w.overrides.film_depth_mm = Some(-1.0);
        let bad = w.check();
        assert_eq!(bad.len(), 2, "{bad:?}");
        assert!(
            bad[0].contains("overrides.splash_probability = 1.5 is outside 0..=1"),
            "{bad:?}"
        );
        assert!(bad[1].contains("overrides.film_depth_mm"), "{bad:?}");
    }
}
