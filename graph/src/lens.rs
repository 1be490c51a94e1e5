//! Water on glass in front of the camera (a lens or a windscreen): the
//! physics the lens nodes compute, in the f32 arithmetic of their WGSL
//! helpers (`rf_lens_*` in the code generator).
//!
//! Coordinates on the glass: x across (the camera's right), y up along the
//! glass, metres from the point straight ahead of the eye; z unused.

use crate::rain::{BINS, N0, exp_bin, lambda, terminal_velocity};

/// Acceleration of gravity, m/s².
pub const G: f32 = 9.81;
/// Density of water and of air, kg/m³.
pub const RHO_WATER: f32 = 1000.0;
pub const RHO_AIR: f32 = 1.2;
/// Surface tension of water against air, N/m.
pub const SURFACE_TENSION: f32 = 0.072;

/// A glass `distance` m ahead of the eye, tilted `tilt_deg` from the
/// horizontal (90: upright, facing forwards; 30: a raked windscreen whose
/// top leans back towards the eye), in the world: its outward normal, its
/// up (along the glass, away from the ground) and right axes, and the
/// point straight ahead of the eye on it. `forward` and `right` are the
/// camera's horizontal axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Glass {
    pub normal: [f32; 3],
    pub up: [f32; 3],
    pub right: [f32; 3],
    pub centre: [f32; 3],
}

pub fn glass(
    eye: [f32; 3],
    forward: [f32; 3],
    right: [f32; 3],
    distance: f32,
    tilt_deg: f32,
) -> Glass {
    let t = tilt_deg.to_radians();
    let (s, c) = (t.sin(), t.cos());
    Glass {
        normal: [s * forward[0], c + s * forward[1], s * forward[2]],
        up: [-c * forward[0], s - c * forward[1], -c * forward[2]],
        right,
        centre: [
            eye[0] + distance * forward[0],
            eye[1] + distance * forward[1],
            eye[2] + distance * forward[2],
        ],
    }
}

fn dot3(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The speed at which the drops of diameter `d` mm cross a glass of
/// normal `n` moving at `velocity` (m/s) in a `wind` (x, z) m/s: the
/// component along the normal of their velocity relative to the glass
/// (either side: a glass hit from behind is wet too).
fn crossing(d: f32, wind: [f32; 2], velocity: [f32; 3], n: [f32; 3]) -> f32 {
    let rel = [
        wind[0] - velocity[0],
        -terminal_velocity(d) - velocity[1],
        wind[1] - velocity[2],
    ];
    dot3(rel, n).abs()
}

/// Drops hitting a glass per second, and a diameter drawn from them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impacts {
    /// Impacts per second: area x (1 - shelter) x ∫ N(D) |(v(D) - v_glass)·n| dD
    /// over [min, max] ([`BINS`] bins).
    pub rate: f32,
    /// A diameter, mm, for the uniform number `u`: distributed as the
    /// impacts are (N(D) weighted by the crossing speed).
    pub diameter: f32,
}

#[allow(clippy::too_many_arguments)]
pub fn impacts(
    rain_rate: f32,
    lo: f32,
    hi: f32,
    wind: [f32; 2],
    velocity: [f32; 3],
    normal: [f32; 3],
    area: f32,
    shelter: f32,
    u: f32,
) -> Impacts {
    let hi = hi.max(lo);
    if rain_rate <= 0.0 || hi <= lo {
        return Impacts {
            rate: 0.0,
            diameter: lo,
        };
    }
    let l = lambda(rain_rate);
    let w = (hi - lo) / BINS as f32;
    // each bin's drops x their crossing speed
    let weights: Vec<f32> = (0..BINS)
        .map(|i| {
            let (mass, d) = exp_bin(l, lo + i as f32 * w, w);
            mass * crossing(d, wind, velocity, normal)
        })
        .collect();
    let mut total = 0.0;
    for wi in &weights {
        total += wi;
    }
    let rate = N0 * total * area.max(0.0) * (1.0 - shelter.clamp(0.0, 1.0));
    // the bin the number falls in, then uniform in it
    let target = u.clamp(0.0, 0.999_999) * total;
    let mut acc = 0.0;
    let mut diameter = hi;
    for (i, &wi) in weights.iter().enumerate() {
        let i = i as u32;
        if acc + wi > target || i == BINS - 1 {
            let t = ((target - acc) / wi.max(1e-30)).clamp(0.0, 1.0);
            diameter = lo + (i as f32 + t) * w;
            break;
        }
        acc += wi;
    }
    Impacts { rate, diameter }
}

/// The contact radius (m) and height of a sessile drop, a spherical cap of
/// contact angle `theta` (radians) holding the volume of a sphere of
/// diameter `d` m.
pub fn cap(d: f32, theta: f32) -> (f32, f32) {
    let (s, c) = (theta.sin().max(1e-3), theta.cos());
    let f = (2.0 - 3.0 * c + c * c * c) / (s * s * s);
    // V = pi d³ / 6 = pi a³ f / 3
    let a = d * (0.5 / f.max(1e-6)).cbrt();
    (a, a * (1.0 - c) / s)
}

/// A drop on the glass over one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slide {
    /// Its velocity after the step, m/s on the glass.
    pub velocity: [f32; 3],
    /// 1 where gravity and the air stream overcome what holds it.
    pub sliding: f32,
    /// The diameter (mm, as a sphere) above which a drop slides here:
    /// where the drive (weight along the glass, plus the air's drag)
    /// equals the hold of contact-angle hysteresis.
    pub critical: f32,
}

/// A drop of the volume of a sphere `d` m across, moving at `velocity` on
/// the glass, with gravity's acceleration along it `gravity` and the air
/// moving over it at `air` (m/s, the air stream along the glass; `share`
/// of it reaches the drop through the boundary layer). It is held by
/// contact-angle hysteresis (Furmidge 1962: γ w (cos θr - cos θa),
/// `hysteresis` the bracket, w the contact width), pushed by its weight
/// and the drag ½ ρ_air C_d A u² on its frontal area (u the air's speed
/// past it); a sliding drop is slowed by `friction` (1/s), the drag and
/// the friction taken at the new velocity over the step `dt`.
#[allow(clippy::too_many_arguments)]
pub fn slide(
    d: f32,
    velocity: [f32; 3],
    gravity: [f32; 3],
    air: [f32; 3],
    share: f32,
    contact_angle_deg: f32,
    hysteresis: f32,
    drag: f32,
    friction: f32,
    dt: f32,
) -> Slide {
    let d = d.max(1e-6);
    let theta = contact_angle_deg.clamp(5.0, 175.0).to_radians();
    let (a, h) = cap(d, theta);
    let volume = std::f32::consts::PI * d * d * d / 6.0;
    let m = RHO_WATER * volume;
    let frontal = 0.5 * std::f32::consts::PI * a * h;
    let u = [share * air[0] - velocity[0], share * air[1] - velocity[1]];
    let speed = (u[0] * u[0] + u[1] * u[1]).sqrt();
    let k_air = 0.5 * RHO_AIR * drag.max(0.0) * frontal * speed;
    let force = [m * gravity[0] + k_air * u[0], m * gravity[1] + k_air * u[1]];
    let f = (force[0] * force[0] + force[1] * force[1]).sqrt();
    let hold = SURFACE_TENSION * 2.0 * a * hysteresis.max(0.0);
    let sliding = f > hold;
    let mut v = [0.0, 0.0, 0.0];
    if sliding {
        // gravity, the hold against the drive, and the drag and friction
        // implicit in the new velocity (stable at any speed)
        let kk = k_air / m;
        let held = hold / (f * m);
        let k = 1.0 / (1.0 + dt * (kk + friction.max(0.0)));
        v = [
            (velocity[0] + dt * (gravity[0] + kk * share * air[0] - force[0] * held)) * k,
            (velocity[1] + dt * (gravity[1] + kk * share * air[1] - force[1] * held)) * k,
            0.0,
        ];
    }
    // the critical diameter D: k3 D³ + k2 D² = k1 D, with the drive's
    // parts per D³ (weight) and per D² (drag at the air's full share)
    let (c1, c2) = (a / d, h / d);
    let g = (gravity[0] * gravity[0] + gravity[1] * gravity[1]).sqrt();
    let ua = share * (air[0] * air[0] + air[1] * air[1]).sqrt();
    let k3 = RHO_WATER * std::f32::consts::PI / 6.0 * g;
    let k2 = 0.5 * RHO_AIR * drag.max(0.0) * 0.5 * std::f32::consts::PI * c1 * c2 * ua * ua;
    let k1 = SURFACE_TENSION * 2.0 * c1 * hysteresis.max(0.0);
    let critical = if k3 > 1e-9 {
        (-k2 + (k2 * k2 + 4.0 * k3 * k1).sqrt()) / (2.0 * k3)
    } else if k2 > 1e-12 {
        k1 / k2
    } else {
        1.0
    };
    Slide {
        velocity: v,
        sliding: if sliding { 1.0 } else { 0.0 },
        critical: (critical * 1000.0).min(1000.0),
    }
}

/// A wiper's angle (radians from the glass's x axis about its pivot) at
/// `time`: from `rest_deg` out by `sweep_deg` and back once a `period` s
/// (0: parked at rest).
pub fn wiper_angle(time: f32, period: f32, rest_deg: f32, sweep_deg: f32) -> f32 {
    let phase = if period > 0.0 {
        0.5 - 0.5 * (std::f32::consts::TAU * time / period).cos()
    } else {
        0.0
    };
    (rest_deg + sweep_deg * phase).to_radians()
}

/// Whether the blade of a wiper (pivot and length on the glass, m; blade
/// `width` m) passed over `position` during the step that ends at `time`
/// (`dt` s long): 1 where it did. Also its angle now.
#[allow(clippy::too_many_arguments)]
pub fn wiper(
    position: [f32; 3],
    pivot: [f32; 3],
    length: f32,
    width: f32,
    rest_deg: f32,
    sweep_deg: f32,
    period: f32,
    time: f32,
    dt: f32,
) -> (f32, f32) {
    let a1 = wiper_angle(time, period, rest_deg, sweep_deg);
    let a0 = wiper_angle(time - dt, period, rest_deg, sweep_deg);
    let (dx, dy) = (position[0] - pivot[0], position[1] - pivot[1]);
    let r = (dx * dx + dy * dy).sqrt();
    if period <= 0.0 || r > length || r < 1e-4 {
        return (0.0, a1);
    }
    let phi = dy.atan2(dx);
    let margin = 0.5 * width / r;
    let (lo, hi) = (a0.min(a1) - margin, a0.max(a1) + margin);
    // the blade's angles lie within (-pi, 2 pi): the point's angle as
    // near them as a turn allows
    let tau = std::f32::consts::TAU;
    let swept = [phi - tau, phi, phi + tau]
        .iter()
        .any(|&p| p >= lo && p <= hi);
    (if swept { 1.0 } else { 0.0 }, a1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const FWD: [f32; 3] = [0.0, 0.0, 1.0];
    const RIGHT: [f32; 3] = [-1.0, 0.0, 0.0];

    fn windscreen() -> Glass {
        glass([0.0, 1.2, 0.0], FWD, RIGHT, 0.7, 30.0)
    }

    #[test]
    fn the_glass_axes_are_a_frame() {
        let g = windscreen();
        assert!((dot3(g.normal, g.normal) - 1.0).abs() < 1e-5);
        assert!((dot3(g.up, g.up) - 1.0).abs() < 1e-5);
        assert!(dot3(g.normal, g.up).abs() < 1e-6);
        assert!(dot3(g.normal, g.right).abs() < 1e-6);
        // a raked windscreen: its top leans back, its normal mostly up
        assert!(g.up[2] < 0.0 && g.up[1] > 0.0);
        assert!(g.normal[1] > 0.8);
        let upright = glass([0.0; 3], FWD, RIGHT, 0.02, 90.0);
        assert!((upright.normal[2] - 1.0).abs() < 1e-6);
    }

    /// The formula's integral by a fine midpoint sum in f64.
    fn reference(rate: f64, v: [f64; 3], n: [f32; 3], area: f64) -> f64 {
        let l = rainforge_physics::lambda(rate);
        let (lo, hi) = (0.5, 6.0);
        let steps = 20_000;
        let w = (hi - lo) / steps as f64;
        let mut s = 0.0;
        for i in 0..steps {
            let d = lo + (i as f64 + 0.5) * w;
            let vt = rainforge_physics::terminal_velocity(d);
            let rel = [-v[0], -vt - v[1], -v[2]];
            let c = (rel[0] * n[0] as f64 + rel[1] * n[1] as f64 + rel[2] * n[2] as f64).abs();
            s += rainforge_physics::N0 * (-l * d).exp() * c * w;
        }
        s * area
    }

    #[test]
    fn impacts_follow_the_flux_and_grow_with_the_speed() {
        let g = windscreen();
        let at = |speed: f32| {
            impacts(
                25.0,
                0.5,
                6.0,
                [0.0, 0.0],
                [0.0, 0.0, speed],
                g.normal,
                1.12,
                0.0,
                0.5,
            )
            .rate
        };
        for speed in [0.0f32, 10.0, 25.0] {
            let r = reference(25.0, [0.0, 0.0, speed as f64], g.normal, 1.12);
            let got = at(speed) as f64;
            assert!(
                (got / r - 1.0).abs() < 0.01,
                "{speed} m/s: {got} against {r}"
            );
        }
        // parked, a horizontal m² catches the drop flux
        let flat = impacts(
            25.0,
            0.5,
            6.0,
            [0.0, 0.0],
            [0.0; 3],
            [0.0, 1.0, 0.0],
            1.0,
            0.0,
            0.5,
        );
        let flux = crate::rain::drop_flux(25.0, 0.5, 6.0);
        assert!(
            (flat.rate / flux - 1.0).abs() < 1e-4,
            "{} against {flux}",
            flat.rate
        );
        // at 90 km/h several times the parked car's: 23,800 against 4,900 a
        // second on the built-in windscreen's 1.12 m²
        assert!(at(25.0) > 3.0 * at(0.0), "{} against {}", at(25.0), at(0.0));
        assert!((4800.0..5000.0).contains(&at(0.0)) && (23_700.0..23_900.0).contains(&at(25.0)));
        // a shelter takes its share
        let half = impacts(
            25.0,
            0.5,
            6.0,
            [0.0, 0.0],
            [0.0; 3],
            g.normal,
            1.12,
            0.5,
            0.5,
        );
        assert!((half.rate / at(0.0) - 0.5).abs() < 1e-5);
        // no rain, no impacts
        assert_eq!(
            impacts(0.0, 0.5, 6.0, [0.0; 2], [0.0; 3], g.normal, 1.0, 0.0, 0.5).rate,
            0.0
        );
    }

    #[test]
    fn impact_diameters_are_in_range_and_ordered() {
        let g = windscreen();
        let mut last = 0.0;
        for i in 0..50 {
            let u = i as f32 / 50.0;
            let d = impacts(
                25.0,
                0.5,
                6.0,
                [0.0; 2],
                [0.0, 0.0, 25.0],
                g.normal,
                1.0,
                0.0,
                u,
            )
            .diameter;
            assert!((0.5..=6.0).contains(&d) && d >= last, "{u}: {d}");
            last = d;
        }
    }

    #[test]
    fn a_drop_on_still_glass_slides_only_above_the_critical_size() {
        // an upright pane, no air
        let gravity = [0.0, -G, 0.0];
        let s = |d_mm: f32| {
            slide(
                d_mm * 1e-3,
                [0.0; 3],
                gravity,
                [0.0; 3],
                0.5,
                50.0,
                0.23,
                1.0,
                30.0,
                1.0 / 30.0,
            )
        };
        let critical = s(1.0).critical;
        // Furmidge on a vertical pane: a critical radius of about 1-2 mm
        assert!(
            (1.5..4.0).contains(&critical),
            "critical diameter {critical} mm"
        );
        assert_eq!(s(0.9 * critical).sliding, 0.0);
        assert_eq!(s(0.9 * critical).velocity, [0.0; 3]);
        assert_eq!(s(1.1 * critical).sliding, 1.0);
        assert!(s(1.1 * critical).velocity[1] < 0.0, "down the glass");
        // the critical size is where the forces balance
        let crit = s(1.0).critical;
        assert_eq!(s(crit * 0.999).sliding, 0.0);
        assert_eq!(s(crit * 1.001).sliding, 1.0);
        // a flatter glass holds bigger drops
        let tilted = slide(
            1e-3,
            [0.0; 3],
            [0.0, -G * 0.5, 0.0],
            [0.0; 3],
            0.5,
            50.0,
            0.23,
            1.0,
            30.0,
            0.03,
        );
        assert!(tilted.critical > critical * 1.3);
    }

    #[test]
    fn the_air_stream_pushes_drops_up_at_speed() {
        // a windscreen at 30 degrees: gravity along it g sin 30
        let g = windscreen();
        let gravity = [0.0, -G * 0.5, 0.0];
        let air_at = |speed: f32| {
            let rel = [0.0, 0.0, -speed];
            [dot3(rel, g.right), dot3(rel, g.up), 0.0]
        };
        let d = 4.5e-3;
        let parked = slide(
            d,
            [0.0; 3],
            gravity,
            air_at(0.0),
            0.5,
            50.0,
            0.23,
            1.0,
            30.0,
            0.03,
        );
        let fast = slide(
            d,
            [0.0; 3],
            gravity,
            air_at(25.0),
            0.5,
            50.0,
            0.23,
            1.0,
            30.0,
            0.03,
        );
        assert!(parked.velocity[1] < 0.0, "parked: down");
        assert!(fast.velocity[1] > 0.0, "at 90 km/h: up");
        assert!(fast.critical < parked.critical);
        // the built-in windscreen's figures (its air share 0.7): parked a
        // drop slides above 3.4 mm, at 90 km/h above 0.4 mm
        let critical = |speed: f32| {
            slide(
                1e-3,
                [0.0; 3],
                gravity,
                air_at(speed),
                0.7,
                50.0,
                0.23,
                1.0,
                30.0,
                0.03,
            )
            .critical
        };
        assert!((3.2..3.6).contains(&critical(0.0)), "{}", critical(0.0));
        assert!((0.3..0.5).contains(&critical(25.0)), "{}", critical(25.0));
    }

    #[test]
    fn a_wiper_sweeps_the_sector_it_passes() {
        let pivot = [0.0, -0.4, 0.0];
        let (period, dt) = (1.0, 1.0 / 30.0);
        // a quarter period in: the blade at 90 degrees, moving up from 0
        let t = 0.25;
        let angle = wiper_angle(t, period, 0.0, 180.0);
        assert!((angle - std::f32::consts::FRAC_PI_2).abs() < 1e-5);
        let at = |deg: f32, r: f32| {
            let a = deg.to_radians();
            [pivot[0] + r * a.cos(), pivot[1] + r * a.sin(), 0.0]
        };
        let sw = |p| wiper(p, pivot, 0.8, 0.02, 0.0, 180.0, period, t, dt).0;
        assert_eq!(sw(at(89.0, 0.5)), 1.0);
        assert_eq!(sw(at(60.0, 0.5)), 0.0, "passed before this step");
        assert_eq!(sw(at(120.0, 0.5)), 0.0, "not reached");
        assert_eq!(sw(at(89.0, 0.9)), 0.0, "beyond the blade");
        // parked wipers sweep nothing
        assert_eq!(
            wiper(at(0.0, 0.5), pivot, 0.8, 0.02, 0.0, 180.0, 0.0, t, dt).0,
            0.0
        );
        // over a whole period every point of the half disc is swept once
        // going out and once coming back
        for deg in [10.0f32, 45.0, 100.0, 170.0] {
            let steps = (0..30)
                .filter(|k| {
                    wiper(
                        at(deg, 0.5),
                        pivot,
                        0.8,
                        0.0,
                        0.0,
                        180.0,
                        period,
                        (*k as f32 + 1.0) * dt,
                        dt,
                    )
                    .0 > 0.5
                })
                .count();
            assert!((1..=4).contains(&steps), "{deg}: swept at {steps} steps");
        }
    }
}
