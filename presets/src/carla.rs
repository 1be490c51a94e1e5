//! CARLA `WeatherParameters` to and from our weather state.
//!
//! CARLA's knobs are independent numbers (0-100 unless noted): more
//! precipitation does not wet the road. Ours derive wetness and water level
//! from the rain rate and its history. The mapping:
//!
//! | CARLA | ours |
//! |---|---|
//! | `precipitation` 0-100 | `rain_rate`, piecewise linear through 0 -> 0, 30 -> 2 (light), 60 -> 5 (moderate), 80 -> 10 (heavy), 100 -> 25 mm/h (very heavy); CARLA's SoftRain / MidRain / HardRain presets use 30 / 60 / 100 |
//! | `precipitation_deposits` 0-100 | water level / 100: on import an explicit override (CARLA gives no history to derive it from); on export the derived water level |
//! | `wetness` 0-100 | wetness / 100: the same, override on import, derived on export |
//! | `wind_intensity` 0-100 | wind speed, 100 = 20 m/s (linear) |
//! | `fog_density` 0-100 | background fog extinction, 100 = 0.03 /m (about 130 m visibility) |
//! | `fog_distance` m, `fog_falloff`, `scattering_intensity`, `mie_scattering_scale`, `rayleigh_scattering_scale`, `dust_storm` | not modelled (our fog starts at the camera, our sky has no scattering knobs): kept as they are in `weather.carla` and written back on export |
//! | `sun_azimuth_angle`, `sun_altitude_angle` deg | sun azimuth and altitude; altitude < 0 means night |
//! | `cloudiness` 0-100 | cloudiness / 100; >= 80 with the sun up means an overcast sky |
//!
//! So an import followed by an export gives CARLA back what it gave, within
//! float precision, but for precipitation above 100 (CARLA's own range) and
//! angles beyond ours (sun altitude is kept in -90..90). Lost on import:
//! consistency: CARLA's wetness and deposits become overrides rather than
//! results of the rain. Lost on export: the rain's history (time since
//! start, when it stopped), the surface model, the drop-size distribution
//! and every derived quantity CARLA has no knob for (visibility, streak
//! density, ripple and splash rates, film depth).

use crate::weather::{Overrides, Sky, Sun, Weather, Wind};

pub use crate::kept::CarlaKept;
use std::collections::BTreeMap;

/// The parameters of `c` that rainforge does not model.
fn kept_of(c: &CarlaWeather) -> CarlaKept {
    CarlaKept {
        fog_distance: c.fog_distance,
        fog_falloff: c.fog_falloff,
        scattering_intensity: c.scattering_intensity,
        mie_scattering_scale: c.mie_scattering_scale,
        rayleigh_scattering_scale: c.rayleigh_scattering_scale,
        dust_storm: c.dust_storm,
        outside: BTreeMap::new(),
    }
}

/// The knobs rainforge maps, with the range in which CARLA reads them as
/// amounts; a value outside it means something else to CARLA (its
/// `Default` preset's -1: the map's own value).
const RANGED: [(&str, f32, f32); 7] = [
    ("cloudiness", 0.0, 100.0),
    ("precipitation", 0.0, 100.0),
    ("precipitation_deposits", 0.0, 100.0),
    ("wind_intensity", 0.0, 100.0),
    ("fog_density", 0.0, 100.0),
    ("wetness", 0.0, 100.0),
    ("sun_altitude_angle", -90.0, 90.0),
];

fn knob<'a>(c: &'a mut CarlaWeather, name: &str) -> Option<&'a mut f32> {
    Some(match name {
        "cloudiness" => &mut c.cloudiness,
        "precipitation" => &mut c.precipitation,
        "precipitation_deposits" => &mut c.precipitation_deposits,
        "wind_intensity" => &mut c.wind_intensity,
        "fog_density" => &mut c.fog_density,
        "wetness" => &mut c.wetness,
        "sun_altitude_angle" => &mut c.sun_altitude_angle,
        _ => return None,
    })
}
use serde::{Deserialize, Serialize};

/// CARLA's weather parameters (the fields it documents; missing ones take
/// CARLA's defaults of 0, except fog_distance).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CarlaWeather {
    pub cloudiness: f32,
    pub precipitation: f32,
    pub precipitation_deposits: f32,
    pub wind_intensity: f32,
    pub sun_azimuth_angle: f32,
    pub sun_altitude_angle: f32,
    pub fog_density: f32,
    pub fog_distance: f32,
    pub fog_falloff: f32,
    pub wetness: f32,
    pub scattering_intensity: f32,
    pub mie_scattering_scale: f32,
    pub rayleigh_scattering_scale: f32,
    pub dust_storm: f32,
}

impl Default for CarlaWeather {
    fn default() -> Self {
        CarlaWeather {
            cloudiness: 0.0,
            precipitation: 0.0,
            precipitation_deposits: 0.0,
            wind_intensity: 0.0,
            sun_azimuth_angle: 0.0,
            sun_altitude_angle: 0.0,
            fog_density: 0.0,
            fog_distance: 0.0,
            fog_falloff: 0.0,
            wetness: 0.0,
            scattering_intensity: 0.0,
            mie_scattering_scale: 0.0,
            rayleigh_scattering_scale: 0.0331,
            dust_storm: 0.0,
        }
    }
}

/// precipitation (0-100) -> rain rate (mm/h) anchors.
const PRECIPITATION: [(f32, f32); 5] = [
    (0.0, 0.0),
    (30.0, 2.0),
    (60.0, 5.0),
    (80.0, 10.0),
    (100.0, 25.0),
];
const WIND_FULL_M_S: f32 = 20.0;
const FOG_FULL_PER_M: f32 = 0.03;

fn piecewise(table: &[(f32, f32)], x: f32, inverse: bool) -> f32 {
    let pts: Vec<(f32, f32)> = table
        .iter()
        .map(|&(a, b)| if inverse { (b, a) } else { (a, b) })
        .collect();
    let x = x.clamp(pts[0].0, pts[pts.len() - 1].0);
    for w in pts.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x <= x1 {
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
        }
    }
    pts[pts.len() - 1].1
}

/// Rain rate (mm/h) of a CARLA precipitation value.
pub fn rain_rate_of_precipitation(p: f32) -> f32 {
    piecewise(&PRECIPITATION, p, false)
}

/// CARLA precipitation of a rain rate (rates above 25 mm/h map to 100).
pub fn precipitation_of_rain_rate(r: f32) -> f32 {
    piecewise(&PRECIPITATION, r, true)
}

/// What an import could not carry over, as messages for the user.
pub fn import(c: &CarlaWeather) -> (Weather, Vec<String>) {
    let mut notes = Vec::new();
    let mut kept = kept_of(c);
    let d = CarlaKept::default();
    // a value outside its knob's range: read as the nearest amount, and
    // given back as it came while the weather still gives that amount
    let mut c = c.clone();
    for (name, lo, hi) in RANGED {
        let Some(v) = knob(&mut c, name) else {
            continue;
        };
        if !(lo..=hi).contains(v) {
            let read = v.clamp(lo, hi);
            notes.push(format!(
                "CARLA {name} = {v} is outside {lo} to {hi} (CARLA's -1: the map's own value): read as {read}, and written back as {v} by --to-carla while it stays {read}"
            ));
            kept.outside.insert(name.to_string(), [*v, read]);
            *v = read;
        }
    }
    let c = &c;
    for ((name, v), (_, dv)) in kept.fields().into_iter().zip(d.fields()) {
        if v != dv {
            notes.push(format!(
                "CARLA {name} = {v} has no counterpart: kept in weather.carla and written back by --to-carla"
            ));
        }
    }
    notes.push("CARLA wetness and precipitation_deposits become explicit overrides: CARLA gives no rain history to derive them from".into());
    let pct = |v: f32| (v / 100.0).clamp(0.0, 1.0);
    let night = c.sun_altitude_angle < 0.0;
    let w = Weather {
        rain_rate: rain_rate_of_precipitation(c.precipitation),
        time: 0.0,
        stopped_after: None,
        rain_timeline: None,
        carla: (kept != d).then_some(kept),
        wind: Wind {
            speed: pct(c.wind_intensity) * WIND_FULL_M_S,
            direction_deg: 0.0,
        },
        sun: Sun {
            azimuth_deg: c.sun_azimuth_angle,
            altitude_deg: c.sun_altitude_angle.clamp(-90.0, 90.0),
        },
        sky: if night {
            Sky::Night
        } else if c.cloudiness >= 80.0 {
            Sky::Overcast
        } else {
            Sky::Day
        },
        cloudiness: pct(c.cloudiness),
        fog_extinction: pct(c.fog_density) * FOG_FULL_PER_M,
        surface: Default::default(),
        overrides: Overrides {
            wetness: Some(pct(c.wetness)),
            water_level: Some(pct(c.precipitation_deposits)),
            ..Overrides::default()
        },
    };
    (w, notes)
}

/// Our weather as CARLA parameters: the derived wetness and water level go
/// into CARLA's independent knobs, so CARLA shows a coupled state.
pub fn export(w: &Weather) -> CarlaWeather {
    let mut c = export_amounts(w);
    if let Some(k) = &w.carla {
        for (name, [given, read]) in &k.outside {
            if let Some(v) = knob(&mut c, name)
                && (*v - read).abs() <= 1e-3 * read.abs().max(1.0)
            {
                *v = *given;
            }
        }
    }
    c
}

/// [`export`] but for the values CARLA gave outside its knobs' ranges.
fn export_amounts(w: &Weather) -> CarlaWeather {
    let d = w.derive();
    let k = w.carla.clone().unwrap_or_default();
    let kept = CarlaWeather {
        fog_distance: k.fog_distance,
        fog_falloff: k.fog_falloff,
        scattering_intensity: k.scattering_intensity,
        mie_scattering_scale: k.mie_scattering_scale,
        rayleigh_scattering_scale: k.rayleigh_scattering_scale,
        dust_storm: k.dust_storm,
        ..CarlaWeather::default()
    };
    CarlaWeather {
        cloudiness: (w.cloudiness * 100.0).clamp(0.0, 100.0),
        precipitation: if d.raining {
            precipitation_of_rain_rate(d.rain_rate_mm_h as f32)
        } else {
            0.0
        },
        precipitation_deposits: (d.water_level.value * 100.0) as f32,
        wind_intensity: (w.wind.speed / WIND_FULL_M_S * 100.0).clamp(0.0, 100.0),
        sun_azimuth_angle: w.sun.azimuth_deg,
        sun_altitude_angle: match w.sky {
            Sky::Night if w.sun.altitude_deg >= 0.0 => -15.0,
            _ => w.sun.altitude_deg,
        },
        fog_density: (w.fog_extinction / FOG_FULL_PER_M * 100.0).clamp(0.0, 100.0),
        wetness: (d.wetness.value * 100.0) as f32,
        ..kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_maps_own_value_comes_back_until_the_weather_changes_it() {
        let given = CarlaWeather {
            cloudiness: -1.0,
            wind_intensity: -1.0,
            wetness: -1.0,
            ..CarlaWeather::default()
        };
        let (mut w, notes) = import(&given);
        assert!(
            notes.iter().any(|n| n.contains("cloudiness = -1")),
            "{notes:?}"
        );
        assert_eq!(w.cloudiness, 0.0);
        let back = export(&w);
        assert_eq!(
            (back.cloudiness, back.wind_intensity, back.wetness),
            (-1.0, -1.0, -1.0)
        );
        // what the user set wins
        w.cloudiness = 0.5;
        w.wind.speed = 10.0;
        let back = export(&w);
        assert_eq!((back.cloudiness, back.wind_intensity), (50.0, 50.0));
        assert_eq!(back.wetness, -1.0);
        // in range, nothing is kept
        let (w, _) = import(&CarlaWeather::default());
        assert!(w.carla.is_none());
    }
}
