//! Dynamic water: the settings of the two wave simulations a preset runs
//! (thesis 4.2.1, 4.4.2, 4.4.4), checked before anything runs.
//!
//! Both solve the 2D wave equation with finite differences (thesis eq. 4.10):
//! z(t+1) = a [c (z_E + z_W + z_N + z_S) + (2 - 4c) z - z(t-1)], with
//! c = s² dt² / h², s the wave speed, dt the step, h the cell size and a the
//! damping per step. The scheme is stable for c <= 1/2; settings above that
//! are refused, naming the value, rather than left to blow up.
//!
//! - `ripples`: a tiling grid (256 x 256 over 2 x 2 m) struck by the rain's
//!   drops at the weather model's flux, rings spreading at about the speed of
//!   capillary-gravity waves of their wavelength;
//! - `waves`: a larger grid (512 x 512) over the road in front of the camera,
//!   pushed by every wheel that rolls through standing water.

use serde::{Deserialize, Serialize};

/// Largest grid side.
pub const MAX_GRID: u32 = 4096;
/// Most steps a second.
pub const MAX_STEP_HZ: u32 = 1000;
/// Largest stable Courant number c = s² dt² / h² of the scheme.
pub const MAX_COURANT: f32 = 0.5;

/// Phase speed, m/s, of a capillary-gravity wave on deep water of the
/// given wavelength (m): c = sqrt(g / k + sigma k / rho), k = 2 pi / lambda.
/// Its minimum is about 0.23 m/s near 1.7 cm.
pub fn capillary_gravity_speed(wavelength_m: f64) -> f64 {
    const G: f64 = 9.81;
    const SIGMA: f64 = 0.0728; // N/m, water at 20 C
    const RHO: f64 = 1000.0;
    let k = std::f64::consts::TAU / wavelength_m.max(1e-6);
    (G / k + SIGMA * k / RHO).sqrt()
}

/// The water simulations of a preset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaterSim {
    /// Whether the simulations run (`render --no-simulation` turns them off
    /// for one render).
    pub simulation: bool,
    /// Steps a second of both grids (a fixed step: the state at a time is
    /// the same at any frame rate).
    pub step_hz: u32,
    pub ripples: Grid,
    pub waves: Grid,
}

/// One wave grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Cells along each side (a power of two, at most [`MAX_GRID`]).
    pub grid: u32,
    /// Side of the grid, m (the ripple tile; the road section of the waves).
    pub size_m: f32,
    /// Wave speed s, m/s.
    pub speed_m_s: f32,
    /// Height kept per step, in (0, 1].
    pub damping: f32,
    /// Height an impact or a wheel pushes, times this.
    pub strength: f32,
}

impl Default for WaterSim {
    fn default() -> Self {
        WaterSim {
            simulation: true,
            step_hz: 60,
            ripples: Grid::RIPPLES,
            waves: Grid::WAVES,
        }
    }
}

impl Grid {
    /// The thesis's rain-ripple tile: 256 x 256 over 2 x 2 m; rings of a
    /// few centimetres (the speed of capillary-gravity waves of 3.5 cm;
    /// the scheme runs waves of 2.5 to 4 cm within 10 % of theirs)
    /// that fade within about a second.
    pub const RIPPLES: Grid = Grid {
        grid: 256,
        size_m: 2.0,
        speed_m_s: 0.26,
        damping: 0.95,
        strength: 1.0,
    };
    /// The thesis's puddle grid: 512 x 512, here over 16 x 16 m of road.
    pub const WAVES: Grid = Grid {
        grid: 512,
        size_m: 16.0,
        speed_m_s: 0.8,
        damping: 0.985,
        strength: 1.0,
    };

    /// Side of a cell, m.
    pub fn cell_m(&self) -> f32 {
        self.size_m / self.grid.max(1) as f32
    }

    /// The scheme's Courant number c = s² dt² / h² at `step_hz`.
    pub fn courant(&self, step_hz: u32) -> f32 {
        let dt = 1.0 / step_hz.max(1) as f32;
        let r = self.speed_m_s * dt / self.cell_m();
        r * r
    }

    fn check(&self, name: &str, step_hz: u32, bad: &mut Vec<String>) {
        let f = |field: &str| format!("water.{name}.{field}");
        if !self.grid.is_power_of_two() || self.grid < 2 || self.grid > MAX_GRID {
            bad.push(format!(
                "{} {} is not a power of two from 2 to {MAX_GRID}",
                f("grid"),
                self.grid
            ));
        }
        if !(self.size_m.is_finite() && self.size_m > 0.0 && self.size_m <= 1000.0) {
            bad.push(format!(
                "{} {} is outside (0, 1000] m",
                f("size_m"),
                self.size_m
            ));
        }
        if !(self.speed_m_s.is_finite() && self.speed_m_s > 0.0) {
            bad.push(format!(
                "{} {} must be above 0",
                f("speed_m_s"),
                self.speed_m_s
            ));
        }
        if !(self.damping.is_finite() && self.damping > 0.0 && self.damping <= 1.0) {
            bad.push(format!(
                "{} {} is outside (0, 1]",
                f("damping"),
                self.damping
            ));
        }
        if !(self.strength.is_finite() && (0.0..=100.0).contains(&self.strength)) {
            bad.push(format!(
                "{} {} is outside 0 to 100",
                f("strength"),
                self.strength
            ));
        }
        if bad.is_empty() {
            let c = self.courant(step_hz);
            if c > MAX_COURANT {
                let h = self.cell_m();
                let fastest = MAX_COURANT.sqrt() * h * step_hz as f32;
                bad.push(format!(
                    "{} {}: c = s^2 dt^2 / h^2 = {c:.3} is above {MAX_COURANT} (unstable) with cells of {:.4} m at {step_hz} steps a second; at most {fastest:.3} m/s, or more steps a second, or coarser cells",
                    f("speed_m_s"),
                    self.speed_m_s,
                    h
                ));
            }
        }
    }
}

impl WaterSim {
    pub fn is_default(&self) -> bool {
        *self == WaterSim::default()
    }

    /// Problems with the values, each naming its field.
    pub fn check(&self) -> Vec<String> {
        let mut bad = Vec::new();
        if self.step_hz == 0 || self.step_hz > MAX_STEP_HZ {
            bad.push(format!(
                "water.step_hz {} is outside 1 to {MAX_STEP_HZ}",
                self.step_hz
            ));
            return bad;
        }
        let mut ripples = Vec::new();
        self.ripples.check("ripples", self.step_hz, &mut ripples);
        let mut waves = Vec::new();
        self.waves.check("waves", self.step_hz, &mut waves);
        bad.extend(ripples);
        bad.extend(waves);
        bad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_stable_and_check() {
        let w = WaterSim::default();
        assert!(w.check().is_empty(), "{:?}", w.check());
        assert!(w.ripples.courant(w.step_hz) < 0.5);
        assert!(w.waves.courant(w.step_hz) < 0.5);
        // the ripples spread at about the speed of capillary-gravity waves
        // of a few centimetres
        let c = capillary_gravity_speed(0.035);
        assert!((w.ripples.speed_m_s as f64 - c).abs() / c < 0.05, "{c}");
        assert!((capillary_gravity_speed(0.017) - 0.23).abs() < 0.01);
    }

    #[test]
    fn bad_settings_name_their_field() {
        let mut w = WaterSim::default();
        w.ripples.grid = 300;
        assert!(w.check()[0].starts_with("water.ripples.grid 300"));
        w.ripples.grid = 8192;
        assert!(w.check()[0].contains("water.ripples.grid 8192"));
        let mut w = WaterSim::default();
        w.waves.damping = 0.0;
        assert!(w.check()[0].starts_with("water.waves.damping 0"));
        w.waves.damping = 1.2;
        assert!(w.check()[0].starts_with("water.waves.damping 1.2"));
        w.waves.damping = 1.0;
        assert!(w.check().is_empty());
        // c = (s dt / h)^2: 2 m/s over 7.8 mm cells at 60 Hz is 18
        let mut w = WaterSim::default();
        w.ripples.speed_m_s = 2.0;
        let bad = w.check();
        assert_eq!(bad.len(), 1);
        assert!(
            bad[0].starts_with("water.ripples.speed_m_s 2"),
            "{}",
            bad[0]
        );
        assert!(bad[0].contains("unstable"), "{}", bad[0]);
        // more steps a second make it stable again
        w.step_hz = 1000;
        assert!(w.check().is_empty(), "{:?}", w.check());
        w.step_hz = 0;
        assert!(w.check()[0].starts_with("water.step_hz 0"));
    }
}
