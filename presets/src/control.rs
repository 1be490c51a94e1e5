//! Rain control over time (thesis 4.4.5): f(R, history) -> (wetness, water level).
//!
//! Two stores of water, in millimetres:
//! - the **film** in the surface texture, `s` in [0, C] (C = `film_capacity_mm`);
//!   wetness w = s / C;
//! - **standing water** in low spots, `p` >= 0; water level = p / `puddle_depth_mm`
//!   (clamped to 1).
//!
//! While it rains at r = R / 3600 mm/s:
//!   ds/dt = r (1 - k φ(w))                    (0 once the film is full)
//!   dp/dt = r A φ(w) + overflow A - p / τ
//! where φ(w) = smoothstep(`runoff_start`, 1, w) is the share of rain that
//! runs off into low spots as the texture saturates, k = 0.8 keeps the film
//! filling to the full capacity in finite time, A = `catchment` (a puddle
//! collects from a larger area) and τ = `drainage_time_s`. So wetness rises
//! first, puddles start filling about halfway, the road is drenched before
//! the water level peaks, and the level settles where inflow meets drainage
//! (a drizzle never floods the road).
//!
//! After the rain stops, drainage goes on at once; evaporation starts after
//! `drying_delay_s`: the thin film at `film_evaporation_mm_h`, the standing
//! water at `puddle_evaporation_mm_h`, so the film dries fast and puddles
//! last longer.
//!
//! Stepping uses a fixed step [`STEP_S`] from the start of the rain, whatever
//! the caller's frame rate; the state between two steps is interpolated
//! linearly, so the same time always gives the same state.

use serde::{Deserialize, Serialize};

/// Fixed integration step, seconds.
pub const STEP_S: f64 = 0.25;

/// Surface parameters of the rain-control model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurfaceModel {
    /// Water the surface texture holds when drenched, mm.
    pub film_capacity_mm: f32,
    /// Wetness at which water starts running into low spots.
    pub runoff_start: f32,
    /// Area a puddle collects from, relative to its own.
    pub catchment: f32,
    /// Standing water depth at water level 1, mm (the thesis caps shallow
    /// puddles at 10 mm).
    pub puddle_depth_mm: f32,
    /// Time constant of drainage of standing water, s.
    pub drainage_time_s: f32,
    /// Delay between the end of the rain and the start of evaporation, s.
    pub drying_delay_s: f32,
    /// Evaporation of the film, mm/h.
    pub film_evaporation_mm_h: f32,
    /// Evaporation of standing water, mm/h.
    pub puddle_evaporation_mm_h: f32,
}

impl Default for SurfaceModel {
    fn default() -> Self {
        SurfaceModel {
            film_capacity_mm: 0.5,
            runoff_start: 0.5,
            catchment: 4.0,
            puddle_depth_mm: 10.0,
            drainage_time_s: 1800.0,
            drying_delay_s: 300.0,
            film_evaporation_mm_h: 2.0,
            puddle_evaporation_mm_h: 1.0,
        }
    }
}

impl SurfaceModel {
    /// Names and values, for validation messages.
    pub fn fields(&self) -> [(&'static str, f32); 8] {
        [
            ("film_capacity_mm", self.film_capacity_mm),
            ("runoff_start", self.runoff_start),
            ("catchment", self.catchment),
            ("puddle_depth_mm", self.puddle_depth_mm),
            ("drainage_time_s", self.drainage_time_s),
            ("drying_delay_s", self.drying_delay_s),
            ("film_evaporation_mm_h", self.film_evaporation_mm_h),
            ("puddle_evaporation_mm_h", self.puddle_evaporation_mm_h),
        ]
    }
}

/// The water on the surface.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SurfaceState {
    pub film_mm: f64,
    pub standing_mm: f64,
}

impl SurfaceState {
    pub fn wetness(&self, m: &SurfaceModel) -> f64 {
        (self.film_mm / m.film_capacity_mm.max(1e-6) as f64).clamp(0.0, 1.0)
    }
    pub fn water_level(&self, m: &SurfaceModel) -> f64 {
        (self.standing_mm / m.puddle_depth_mm.max(1e-6) as f64).clamp(0.0, 1.0)
    }
    fn lerp(&self, b: &SurfaceState, t: f64) -> SurfaceState {
        SurfaceState {
            film_mm: self.film_mm + (b.film_mm - self.film_mm) * t,
            standing_mm: self.standing_mm + (b.standing_mm - self.standing_mm) * t,
        }
    }
}

/// A rain event: rate R from time 0, until it stops (or forever).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RainEvent {
    pub rain_rate: f64,
    pub stopped_after: Option<f64>,
}

impl RainEvent {
    fn raining_at(&self, t: f64) -> bool {
        self.rain_rate > 0.0 && self.stopped_after.is_none_or(|s| t < s)
    }
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0).max(1e-9)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// One fixed step from time `t`.
fn step(m: &SurfaceModel, ev: &RainEvent, s: SurfaceState, t: f64) -> SurfaceState {
    let dt = STEP_S;
    let cap = m.film_capacity_mm.max(1e-6) as f64;
    let tau = m.drainage_time_s.max(1.0) as f64;
    let mut film = s.film_mm;
    let mut standing = s.standing_mm;
    if ev.raining_at(t) {
        let r = ev.rain_rate / 3600.0;
        let w = (film / cap).clamp(0.0, 1.0);
        let phi = smoothstep(m.runoff_start as f64, 1.0, w);
        let into_film = r * (1.0 - 0.8 * phi) * dt;
        let room = cap - film;
        let absorbed = into_film.min(room.max(0.0));
        film += absorbed;
        let overflow = into_film - absorbed;
        standing += (r * 0.8 * phi * dt + overflow) * m.catchment as f64;
    } else {
        let since_stop = match ev.stopped_after {
            Some(stop) => t - stop,
            // it never rained: nothing to dry
            None => 0.0,
        };
        if since_stop >= m.drying_delay_s as f64 {
            film -= m.film_evaporation_mm_h as f64 / 3600.0 * dt;
            standing -= m.puddle_evaporation_mm_h as f64 / 3600.0 * dt;
        }
    }
    standing -= standing.max(0.0) / tau * dt;
    SurfaceState {
        film_mm: film.clamp(0.0, cap),
        standing_mm: standing.max(0.0),
    }
}

/// Steps the model forward as time is queried; queries at any frame rate see
/// the same states at the same times.
#[derive(Debug, Clone)]
pub struct RainClock {
    model: SurfaceModel,
    event: RainEvent,
    steps: u64,
    state: SurfaceState,
}

impl RainClock {
    pub fn new(model: SurfaceModel, event: RainEvent) -> RainClock {
        RainClock {
            model,
            event,
            steps: 0,
            state: SurfaceState::default(),
        }
    }

    /// The surface at time `t` (seconds since the rain began).
    pub fn state_at(&mut self, t: f64) -> SurfaceState {
        let t = t.max(0.0);
        let k = (t / STEP_S).floor() as u64;
        if k < self.steps {
            // scrubbing backwards: start again from the dry road
            self.steps = 0;
            self.state = SurfaceState::default();
        }
        while self.steps < k {
            self.state = step(
                &self.model,
                &self.event,
                self.state,
                self.steps as f64 * STEP_S,
            );
            self.steps += 1;
        }
        let frac = t / STEP_S - k as f64;
        if frac <= 0.0 {
            return self.state;
        }
        let next = step(&self.model, &self.event, self.state, k as f64 * STEP_S);
        self.state.lerp(&next, frac)
    }

    /// (wetness, water level) at time `t`.
    pub fn at(&mut self, t: f64) -> (f64, f64) {
        let s = self.state_at(t);
        (s.wetness(&self.model), s.water_level(&self.model))
    }
}

/// (wetness, water level) at time `t` of a rain event.
pub fn surface_at(model: &SurfaceModel, event: RainEvent, t: f64) -> (f64, f64) {
    RainClock::new(*model, event).at(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rain(r: f64) -> RainEvent {
        RainEvent {
            rain_rate: r,
            stopped_after: None,
        }
    }

    #[test]
    fn wetness_monotonic_and_water_level_lags_while_raining() {
        let m = SurfaceModel::default();
        for r in [0.5, 2.0, 5.0, 10.0, 25.0, 100.0] {
            let mut c = RainClock::new(m, rain(r));
            let (mut w0, mut l0) = (0.0, 0.0);
            let mut drenched_at = None;
            let mut level_started_at = None;
            let mut t = 0.0;
            while t < 4.0 * 3600.0 {
                let (w, l) = c.at(t);
                assert!(
                    w >= w0 - 1e-12 && l >= l0 - 1e-12,
                    "R={r} t={t}: ({w0},{l0}) -> ({w},{l})"
                );
                assert!(
                    l <= w + 1e-9,
                    "R={r} t={t}: water level {l} ahead of wetness {w}"
                );
                if l > 0.0 && level_started_at.is_none() {
                    level_started_at = Some(t);
                    assert!(
                        w >= m.runoff_start as f64 - 1e-6,
                        "R={r}: puddles start at wetness {w}"
                    );
                }
                if w >= 0.999 && drenched_at.is_none() {
                    drenched_at = Some(t);
                    assert!(
                        l < 0.95,
                        "R={r}: water level {l} peaked before the road was drenched"
                    );
                }
                (w0, l0) = (w, l);
                t += 7.0;
            }
            assert!(level_started_at.is_some(), "R={r}: puddles never started");
        }
    }

    #[test]
    fn heavier_rain_wets_faster() {
        let m = SurfaceModel::default();
        let at = |r| surface_at(&m, rain(r), 600.0);
        let (light, moderate, heavy) = (at(2.0), at(5.0), at(10.0));
        assert!(light.0 < moderate.0 && moderate.0 <= heavy.0);
        assert!(light.1 < moderate.1 && moderate.1 < heavy.1);
        assert_eq!(surface_at(&m, rain(0.0), 600.0), (0.0, 0.0));
    }

    #[test]
    fn drying_order_after_the_rain_stops() {
        let m = SurfaceModel::default();
        let stop = 3600.0;
        let ev = RainEvent {
            rain_rate: 10.0,
            stopped_after: Some(stop),
        };
        let mut c = RainClock::new(m, ev);
        let (w_stop, l_stop) = c.at(stop);
        assert!(w_stop > 0.99 && l_stop > 0.9, "({w_stop}, {l_stop})");
        // nothing evaporates during the delay
        let (w_delay, _) = c.at(stop + m.drying_delay_s as f64 - 1.0);
        assert_eq!(w_delay, w_stop);
        let mut film_dry = None;
        let mut puddles_dry = None;
        let mut t = stop;
        while t < stop + 6.0 * 3600.0 {
            let (w, l) = c.at(t);
            if w <= 0.01 && film_dry.is_none() {
                film_dry = Some(t);
            }
            if l <= 0.01 && puddles_dry.is_none() {
                puddles_dry = Some(t);
            }
            t += 10.0;
        }
        let (f, p) = (
            film_dry.expect("the film dries"),
            puddles_dry.expect("the puddles dry"),
        );
        assert!(
            f < p,
            "film dry at {f}, puddles at {p}: puddles must last longer"
        );
    }

    #[test]
    fn same_state_at_the_same_time_at_30_and_60_fps() {
        let m = SurfaceModel::default();
        let ev = RainEvent {
            rain_rate: 7.3,
            stopped_after: Some(900.0),
        };
        let (mut a, mut b) = (RainClock::new(m, ev), RainClock::new(m, ev));
        for frame in 0..(1800 * 30) {
            let t30 = frame as f64 / 30.0;
            let sa = a.state_at(t30);
            let sb = b.state_at((2 * frame) as f64 / 60.0);
            // b also sees the frame in between
            b.state_at((2 * frame + 1) as f64 / 60.0);
            assert_eq!(sa, sb, "frame {frame}");
        }
        // and a fresh clock jumping straight there agrees
        let t = 1799.0;
        assert_eq!(RainClock::new(m, ev).state_at(t), a.state_at(t));
    }
}
