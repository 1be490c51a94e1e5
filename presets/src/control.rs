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

/// How a storm timeline's rate goes from one key to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Interpolation {
    /// Straight from one key's rate to the next's.
    #[default]
    Linear,
    /// A key's rate holds until the next key.
    Step,
}

/// The rain rate over time: keys of (seconds, mm/h) in time order, linear
/// or stepped between them; before the first key the rate is the first
/// key's, after the last the last's. A constant rate from time 0 that may
/// stop once is the stepped timeline [(0, R), (stop, 0)].
#[derive(Debug, Clone, PartialEq)]
pub struct RainEvent {
    keys: Vec<(f64, f64)>,
    interpolation: Interpolation,
}

impl RainEvent {
    /// Rain at `rain_rate` from time 0, until `stopped_after` (or forever).
    pub fn constant(rain_rate: f64, stopped_after: Option<f64>) -> RainEvent {
        let mut keys = vec![(0.0, rain_rate)];
        if let Some(stop) = stopped_after {
            if stop <= 0.0 {
                keys = vec![(0.0, 0.0)];
            } else {
                keys.push((stop, 0.0));
            }
        }
        RainEvent {
            keys,
            interpolation: Interpolation::Step,
        }
    }

    /// A timeline of (seconds, mm/h) keys in time order (none: no rain).
    pub fn timeline(keys: Vec<(f64, f64)>, interpolation: Interpolation) -> RainEvent {
        let keys = if keys.is_empty() {
            vec![(0.0, 0.0)]
        } else {
            keys
        };
        RainEvent {
            keys,
            interpolation,
        }
    }

    /// The rate falling at time `t`, mm/h.
    pub fn rate_at(&self, t: f64) -> f64 {
        let k = &self.keys;
        let after = k.partition_point(|&(kt, _)| kt <= t);
        if after == 0 {
            return k[0].1;
        }
        let (t0, r0) = k[after - 1];
        match (self.interpolation, k.get(after)) {
            (Interpolation::Linear, Some(&(t1, r1))) if t1 > t0 => {
                r0 + (r1 - r0) * (t - t0) / (t1 - t0)
            }
            _ => r0,
        }
    }

    fn raining_at(&self, t: f64) -> bool {
        self.rate_at(t) > 0.0
    }

    /// When the rain last stopped, if none falls at `t` and some fell
    /// before: the key where the rate reached 0.
    pub fn stopped_at(&self, t: f64) -> Option<f64> {
        if self.raining_at(t) {
            return None;
        }
        self.keys
            .windows(2)
            .rev()
            .find(|w| w[1].0 <= t && w[0].1 > 0.0 && w[1].1 <= 0.0)
            .map(|w| w[1].0)
    }

    /// The highest rate of the timeline, mm/h.
    pub fn peak_rate(&self) -> f64 {
        self.keys.iter().map(|k| k.1).fold(0.0, f64::max)
    }

    pub fn keys(&self) -> &[(f64, f64)] {
        &self.keys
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
    let rate = ev.rate_at(t);
    if rate > 0.0 {
        let r = rate / 3600.0;
        let w = (film / cap).clamp(0.0, 1.0);
        let phi = smoothstep(m.runoff_start as f64, 1.0, w);
        let into_film = r * (1.0 - 0.8 * phi) * dt;
        let room = cap - film;
        let absorbed = into_film.min(room.max(0.0));
        film += absorbed;
        let overflow = into_film - absorbed;
        standing += (r * 0.8 * phi * dt + overflow) * m.catchment as f64;
    } else {
        let since_stop = match ev.stopped_at(t) {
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
pub fn surface_at(model: &SurfaceModel, event: &RainEvent, t: f64) -> (f64, f64) {
    RainClock::new(*model, event.clone()).at(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rain(r: f64) -> RainEvent {
        RainEvent::constant(r, None)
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
        let at = |r| surface_at(&m, &rain(r), 600.0);
        let (light, moderate, heavy) = (at(2.0), at(5.0), at(10.0));
        assert!(light.0 < moderate.0 && moderate.0 <= heavy.0);
        assert!(light.1 < moderate.1 && moderate.1 < heavy.1);
        assert_eq!(surface_at(&m, &rain(0.0), 600.0), (0.0, 0.0));
    }

    #[test]
    fn drying_order_after_the_rain_stops() {
        let m = SurfaceModel::default();
        let stop = 3600.0;
        let ev = RainEvent::constant(10.0, Some(stop));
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
        let ev = RainEvent::constant(7.3, Some(900.0));
        let (mut a, mut b) = (RainClock::new(m, ev.clone()), RainClock::new(m, ev.clone()));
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

    /// (rate mm/h, time s, stop s) -> (wetness, water level) of the
    /// constant-rate model as it stood before storm timelines: the
    /// shorthand and its explicit timelines must keep these curves.
    const CONSTANT_RATE: [(f64, f64, Option<f64>, f64, f64); 7] = [
        (2.0, 600.0, None, 0.6552606555415342, 0.0022313504302922315),
        (10.0, 300.0, None, 1.0, 0.12773924871848127),
        (10.0, 4000.0, Some(3600.0), 0.8888888888888715, 1.0),
        (10.0, 5400.0, Some(3600.0), 0.0, 0.5972564130540134),
        (10.0, 9000.0, Some(3600.0), 0.0, 0.03759046825377586),
        (50.0, 900.0, Some(600.0), 1.0, 1.0),
        (0.5, 7200.0, None, 1.0, 0.08193807423635328),
    ];

    #[test]
    fn constant_rates_keep_their_curves_as_shorthand_and_as_timelines() {
        let m = SurfaceModel::default();
        for (r, t, stop, w, l) in CONSTANT_RATE {
            let mut keys = vec![(0.0, r)];
            if let Some(s) = stop {
                keys.push((s, 0.0));
            }
            let mut events = vec![
                RainEvent::constant(r, stop),
                RainEvent::timeline(keys, Interpolation::Step),
            ];
            if stop.is_none() {
                events.push(RainEvent::timeline(vec![(0.0, r)], Interpolation::Linear));
                events.push(RainEvent::timeline(
                    vec![(0.0, r), (t + 100.0, r)],
                    Interpolation::Linear,
                ));
            }
            for ev in events {
                let (gw, gl) = surface_at(&m, &ev, t);
                assert!(
                    (gw - w).abs() < 1e-12 && (gl - l).abs() < 1e-12,
                    "{r} mm/h at {t} s (stop {stop:?}) as {ev:?}: ({gw}, {gl}), want ({w}, {l})"
                );
            }
        }
    }

    #[test]
    fn timelines_interpolate_and_hold_their_ends() {
        let lin = RainEvent::timeline(
            vec![(100.0, 2.0), (300.0, 10.0), (400.0, 0.0)],
            Interpolation::Linear,
        );
        let step = RainEvent::timeline(lin.keys().to_vec(), Interpolation::Step);
        for (t, want_lin, want_step) in [
            (0.0, 2.0, 2.0),
            (100.0, 2.0, 2.0),
            (200.0, 6.0, 2.0),
            (299.0, 9.96, 2.0),
            (300.0, 10.0, 10.0),
            (350.0, 5.0, 10.0),
            (400.0, 0.0, 0.0),
            (9000.0, 0.0, 0.0),
        ] {
            assert!(
                (lin.rate_at(t) - want_lin).abs() < 1e-9,
                "linear at {t}: {}",
                lin.rate_at(t)
            );
            assert_eq!(step.rate_at(t), want_step, "step at {t}");
        }
        assert_eq!(lin.stopped_at(350.0), None);
        assert_eq!(lin.stopped_at(500.0), Some(400.0));
        assert_eq!(lin.peak_rate(), 10.0);
        // no rain yet: nothing stopped
        let later = RainEvent::timeline(vec![(0.0, 0.0), (600.0, 5.0)], Interpolation::Step);
        assert_eq!(later.stopped_at(300.0), None);
        assert_eq!(
            surface_at(&SurfaceModel::default(), &later, 599.0),
            (0.0, 0.0)
        );
    }

    /// A storm that builds to 2 mm/h over 30 min and eases to nothing over
    /// the next 30: the film fills while the rain builds and stays full
    /// until the rain has stopped for the drying delay; the standing water
    /// peaks after the rate (it lags the rain), starts draining while the
    /// rain still eases, and the film dries before the puddles.
    #[test]
    fn a_storm_that_builds_and_eases_wets_then_dries_in_order() {
        let m = SurfaceModel::default();
        let (peak, stop) = (1800.0, 3600.0);
        let ev = RainEvent::timeline(
            vec![(0.0, 0.0), (peak, 2.0), (stop, 0.0)],
            Interpolation::Linear,
        );
        let mut c = RainClock::new(m, ev);
        let (mut standing_peak, mut peak_at) = (0.0, 0.0);
        let mut film_full_at = None;
        let mut film_dry_at = None;
        let mut standing_dry_at = None;
        let mut last = SurfaceState::default();
        let mut t = 0.0;
        while t < 8.0 * 3600.0 {
            let s = c.state_at(t);
            if t <= stop + m.drying_delay_s as f64 {
                assert!(
                    s.film_mm >= last.film_mm - 1e-12,
                    "the film fell at {t} s before drying"
                );
            }
            if s.standing_mm > standing_peak {
                (standing_peak, peak_at) = (s.standing_mm, t);
            }
            if s.wetness(&m) >= 0.999 && film_full_at.is_none() {
                film_full_at = Some(t);
            }
            if t > stop && s.wetness(&m) <= 0.01 && film_dry_at.is_none() {
                film_dry_at = Some(t);
            }
            if t > peak_at
                && peak_at > 0.0
                && s.standing_mm <= 0.01 * standing_peak
                && standing_dry_at.is_none()
            {
                standing_dry_at = Some(t);
            }
            last = s;
            t += 5.0;
        }
        let full = film_full_at.expect("the film fills");
        assert!(full < stop, "the film filled at {full} s");
        assert!(
            peak_at > peak && peak_at < stop,
            "standing water peaked at {peak_at} s"
        );
        let (film_dry, dry) = (
            film_dry_at.expect("the film dries"),
            standing_dry_at.expect("the puddles dry"),
        );
        assert!(
            film_dry > stop + m.drying_delay_s as f64,
            "film dry at {film_dry} s"
        );
        assert!(
            film_dry < dry,
            "film dry at {film_dry} s, puddles at {dry} s"
        );
    }
}
