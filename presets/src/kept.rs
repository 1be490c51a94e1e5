//! What a weather keeps of another simulator's parameters that rainforge
//! does not model, to give them back on export ([`crate::carla`]). A leaf:
//! the weather stores it without knowing the mapping.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// CARLA's parameters that rainforge does not model, kept with an imported
/// weather (`weather.carla`) and written back on export.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CarlaKept {
    pub fog_distance: f32,
    pub fog_falloff: f32,
    pub scattering_intensity: f32,
    pub mie_scattering_scale: f32,
    pub rayleigh_scattering_scale: f32,
    pub dust_storm: f32,
    /// The knobs CARLA gave a value outside their range (its -1: "the
    /// map's own value"), by name: `[what CARLA gave, the amount it was
    /// read as]`. An export gives the first back while the weather still
    /// gives the second.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub outside: BTreeMap<String, [f32; 2]>,
}

impl Default for CarlaKept {
    /// CARLA's own defaults of these parameters.
    fn default() -> Self {
        CarlaKept {
            fog_distance: 0.0,
            fog_falloff: 0.0,
            scattering_intensity: 0.0,
            mie_scattering_scale: 0.0,
            rayleigh_scattering_scale: 0.0331,
            dust_storm: 0.0,
            outside: BTreeMap::new(),
        }
    }
}

impl CarlaKept {
    /// (name, value) of each field, for messages and checks.
    pub fn fields(&self) -> [(&'static str, f32); 6] {
        [
            ("fog_distance", self.fog_distance),
            ("fog_falloff", self.fog_falloff),
            ("scattering_intensity", self.scattering_intensity),
            ("mie_scattering_scale", self.mie_scattering_scale),
            ("rayleigh_scattering_scale", self.rayleigh_scattering_scale),
            ("dust_storm", self.dust_storm),
        ]
    }
}
