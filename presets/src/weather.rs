//! The weather state a preset stores, and everything derived from it.
//!
//! One physical driver: the rain rate R (mm/h) and the time since the rain
//! began (and since it stopped) decide wetness and water level (through
//! [`crate::control`]), drop sizes, densities and speeds, ripple and splash
//! rates, extinction and visibility ([`crate::physics`]). An artist may pin
//! any derived value with an override; the override is stored in the preset
//! and reported as such.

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

/// The weather state of a preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weather {
    /// Rain rate, mm/h (0 to 200).
    pub rain_rate: f32,
    /// Seconds since the rain began.
    #[serde(default)]
    pub time: f32,
    /// Seconds after its start when the rain stopped; none: still raining.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped_after: Option<f32>,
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
            wind: Wind::default(),
            sun: Sun::default(),
            sky: Sky::Day,
            cloudiness: if rain_rate > 0.0 { 0.8 } else { 0.2 },
            fog_extinction: 0.0,
            surface: SurfaceModel::default(),
            overrides: Overrides::default(),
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
            if let Some(v) = v {
                let hi = match name {
                    "wetness" | "water_level" | "splash_probability" => 1.0,
                    _ => 1e9,
                };
                range(&format!("overrides.{name}"), v, 0.0, hi);
            }
        }
        bad
    }

    pub fn event(&self) -> RainEvent {
        RainEvent {
            rain_rate: self.rain_rate as f64,
            stopped_after: self.stopped_after.map(f64::from),
        }
    }

    /// Everything derived from the state, with overrides applied.
    pub fn derive(&self) -> Derived {
        Derived::of(self)
    }
}

/// A derived quantity: its value and whether an override set it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantity {
    pub value: f64,
    pub unit: &'static str,
    pub overridden: bool,
}

/// Every quantity the weather model derives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Derived {
    /// The rate falling now (0 once the rain stopped).
    pub rain_rate_mm_h: f64,
    /// The rate of the rain event.
    pub event_rain_rate_mm_h: f64,
    /// When the rain stopped, seconds after its start.
    pub stopped_after_s: Option<f64>,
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

fn q(value: f64, unit: &'static str) -> Quantity {
    Quantity {
        value,
        unit,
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
        let r = w.rain_rate.clamp(0.0, MAX_RAIN_RATE) as f64;
        let ev = w.event();
        let raining = ev.rain_rate > 0.0 && ev.stopped_after.is_none_or(|s| (w.time as f64) < s);
        // the surface follows the history; the air holds rain only while it falls
        let (wet, level) = surface_at(&w.surface, ev, w.time as f64);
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
            event_rain_rate_mm_h: r,
            stopped_after_s: w.stopped_after.map(f64::from),
            intensity: intensity_class(r_air as f32),
            time_s: w.time as f64,
            raining,
            wetness: q(wet, "0-1"),
            water_level: q(level, "0-1"),
            lambda_per_mm: q(if l.is_finite() { l } else { 0.0 }, "1/mm"),
            drops_per_m3: q(physics::drops_per_m3_above(r_air, 0.0), "1/m^3"),
            median_volume_diameter_mm: q(if l.is_finite() { 3.67 / l } else { 0.0 }, "mm"),
            liquid_water_content_g_m3: q(physics::liquid_water_content(r_air), "g/m^3"),
            drop_flux_m2_s: q(physics::drop_flux_above(r_air, 0.0), "1/(m^2 s)"),
            flux_rain_rate_mm_h: q(physics::flux_rain_rate(r_air), "mm/h"),
            streak_density_m3: q(streaks, "1/m^3"),
            mean_fall_speed_m_s: q(mean_speed, "m/s"),
            ripple_rate_m2_s: q(
                physics::drop_flux_above(r_air, VISIBLE_DROP_MM),
                "1/(m^2 s)",
            ),
            splash_probability: q(splash, "0-1"),
            splash_rate_m2_s: q(0.0, "1/(m^2 s)"),
            extinction_per_km: q(beta * 1000.0, "1/km"),
            visibility_m: q(vis(3.912), "m"),
            visibility_wmo_m: q(vis(2.996), "m"),
            film_depth_mm: q(
                physics::water_film_depth(r_air, TEXTURE_MM, DRAINAGE_M, CROSS_SLOPE),
                "mm",
            ),
            container_drop_count: q(count, "drops"),
            container_spawn_rate_s: q(rate, "1/s"),
            wind_velocity_m_s: w.wind.velocity(),
            size_histogram: physics::size_histogram(r_air),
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
                unit: "1/km",
                overridden: true,
            };
            d.visibility_wmo_m = Quantity {
                value: 2.996 / beta,
                unit: "m",
                overridden: true,
            };
        }
        pin(&mut d.streak_density_m3, o.streak_density_m3);
        pin(&mut d.ripple_rate_m2_s, o.ripple_rate_m2_s);
        pin(&mut d.splash_probability, o.splash_probability);
        pin(&mut d.film_depth_mm, o.film_depth_mm);
        d.splash_rate_m2_s = Quantity {
            value: d.drop_flux_m2_s.value * d.splash_probability.value,
            unit: "1/(m^2 s)",
            overridden: d.splash_probability.overridden,
        };
        d
    }

    /// (name, quantity) for every scalar, in report order.
    pub fn quantities(&self) -> Vec<(&'static str, &Quantity)> {
        vec![
            ("wetness", &self.wetness),
            ("water level", &self.water_level),
            ("Marshall-Palmer lambda", &self.lambda_per_mm),
            ("drops per m^3", &self.drops_per_m3),
            ("median volume diameter", &self.median_volume_diameter_mm),
            ("liquid water content", &self.liquid_water_content_g_m3),
            ("drop flux", &self.drop_flux_m2_s),
            ("rain rate from drop flux", &self.flux_rain_rate_mm_h),
            ("streak density (D >= 0.5 mm)", &self.streak_density_m3),
            ("mean fall speed (D >= 0.5 mm)", &self.mean_fall_speed_m_s),
            ("ripple rate (D >= 0.5 mm)", &self.ripple_rate_m2_s),
            ("splash probability", &self.splash_probability),
            ("splash rate", &self.splash_rate_m2_s),
            ("extinction", &self.extinction_per_km),
            ("visibility (2 % contrast)", &self.visibility_m),
            ("visibility (WMO, 5 %)", &self.visibility_wmo_m),
            ("water film depth", &self.film_depth_mm),
            (
                "container drop count (40x15x80)",
                &self.container_drop_count,
            ),
            ("container spawn rate", &self.container_spawn_rate_s),
        ]
    }

    /// A human-readable report, one quantity a line, with units.
    pub fn report(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let history = match (self.raining, self.stopped_after_s) {
            (true, _) => format!("raining for {:.0} s", self.time_s),
            (false, Some(stop)) if self.event_rain_rate_mm_h > 0.0 => format!(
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
