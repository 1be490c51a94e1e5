//! Traffic: cars that drive along the two lanes, both directions, at a set
//! speed. Where a car is is a pure function of the scene seed and the time,
//! so a frame at time t looks the same however it was reached (a sequence,
//! a single frame, another frame rate). Each car's wheels (contact point,
//! velocity, the water film under them) are what tyre spray and puddle
//! waves read.
//!
//! The road runs along +z; the right lane (x = +1.75 m) drives towards +z,
//! the left lane (x = -1.75 m) towards -z. Cars leave the far end of the
//! modelled road and come back at its start, spaced evenly along the lane.
//! The driver camera is the ego car, standing in the right lane at z = 0:
//! cars of its lane drive ahead of it, from [`EGO_GAP`] metres in front
//! (they never drive through it); oncoming cars use the whole road.

use crate::scene::{Light, PropVertex, Props, ROAD_END, ROAD_START};
use glam::Vec3;

/// The thesis's traffic: five cars at 45 km/h.
pub const DEFAULT_CARS: u32 = 5;
pub const DEFAULT_SPEED_KMH: f32 = 45.0;
/// Most cars a scene takes.
pub const MAX_CARS: u32 = 64;
pub const WHEEL_RADIUS: f32 = 0.33;
pub const TYRE_WIDTH: f32 = 0.205;
const LANE_X: f32 = 1.75;
const LOOP_START: f32 = ROAD_START + 5.0;
const LOOP_END: f32 = ROAD_END - 5.0;
/// Where the right lane's cars start, ahead of the ego car at z = 0.
pub const EGO_GAP: f32 = 9.0;

/// The stretch of road a lane's cars loop over: (start, end) along +z.
fn lane_span(dir: f32) -> (f32, f32) {
    if dir > 0.0 {
        (EGO_GAP, LOOP_END)
    } else {
        (LOOP_START, LOOP_END)
    }
}
/// Wheel centres relative to the car's ground centre (x across, z along).
const AXLES: [(f32, f32); 4] = [(-0.7, 1.4), (0.7, 1.4), (-0.7, -1.4), (0.7, -1.4)];

/// How many cars drive and how fast.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Traffic {
    pub cars: u32,
    pub speed_kmh: f32,
}

impl Default for Traffic {
    fn default() -> Self {
        Traffic {
            cars: DEFAULT_CARS,
            speed_kmh: DEFAULT_SPEED_KMH,
        }
    }
}

/// One car of the scene, as the seed made it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarSpec {
    pub id: u32,
    /// +1: right lane, towards +z; -1: left lane, towards -z.
    pub dir: f32,
    /// Distance along its lane at time 0, metres from the lane's start.
    pub start: f32,
    /// Metres per second.
    pub speed: f32,
    pub paint: Vec3,
}

/// A wheel at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheel {
    /// Where the tyre touches the road (y = 0).
    pub contact: Vec3,
    pub velocity: Vec3,
    /// Rotation about the axle, radians (distance / radius).
    pub angle: f32,
    /// Water film above the road texture under the tyre, mm.
    pub water_film_mm: f32,
}

/// A car at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarState {
    pub id: u32,
    /// Ground centre.
    pub position: Vec3,
    pub velocity: Vec3,
    pub speed_kmh: f32,
    pub dir: f32,
    pub paint: Vec3,
    /// Distance driven since time 0, metres.
    pub distance: f32,
    pub wheels: [Wheel; 4],
}

/// The cars of a scene: alternating lanes, evenly spaced with a seeded
/// jitter, seeded paint.
pub fn cars(seed: u64, traffic: &Traffic) -> Vec<CarSpec> {
    let mut state = seed ^ 0x7a3f_1c2b_9d4e_5a61;
    let mut rand = move || {
        // SplitMix64
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    let n = traffic.cars.min(MAX_CARS);
    let per_lane = [n.div_ceil(2), n / 2];
    (0..n)
        .map(|i| {
            let dir = if i % 2 == 0 { 1.0 } else { -1.0 };
            let (a, b) = lane_span(dir);
            let k = (i / 2) as f32;
            let spacing = (b - a) / per_lane[(i % 2) as usize].max(1) as f32;
            let start = (k + 0.6 * rand()) * spacing;
            let paint = Vec3::new(
                0.05 + 0.55 * rand(),
                0.05 + 0.3 * rand(),
                0.05 + 0.3 * rand(),
            );
            CarSpec {
                id: i,
                dir,
                start,
                speed: traffic.speed_kmh.max(0.0) / 3.6,
                paint,
            }
        })
        .collect()
}

impl CarSpec {
    /// The car at another speed (km/h); none: as it is.
    pub fn with_speed(&self, kmh: Option<f32>) -> CarSpec {
        CarSpec {
            speed: kmh.map_or(self.speed, |k| k.max(0.0) / 3.6),
            ..*self
        }
    }

    /// The car at `time` seconds, over a water film of `film_mm`.
    pub fn at(&self, time: f32, film_mm: f32) -> CarState {
        let distance = self.speed * time;
        let (a, b) = lane_span(self.dir);
        let along = (self.start + distance).rem_euclid(b - a);
        let z = if self.dir > 0.0 { a + along } else { b - along };
        let position = Vec3::new(LANE_X * self.dir, 0.0, z);
        let velocity = Vec3::new(0.0, 0.0, self.speed * self.dir);
        let wheels = AXLES.map(|(x, zz)| Wheel {
            contact: position + Vec3::new(x * self.dir, 0.0, zz * self.dir),
            velocity,
            angle: distance / WHEEL_RADIUS,
            water_film_mm: film_mm,
        });
        CarState {
            id: self.id,
            position,
            velocity,
            speed_kmh: self.speed * 3.6,
            dir: self.dir,
            paint: self.paint,
            distance,
            wheels,
        }
    }
}

/// The geometry and lights of cars at one instant.
pub fn geometry(cars: &[CarState], out: &mut Vec<PropVertex>, lights: &mut Vec<Light>) {
    let mut p = Props(std::mem::take(out));
    for c in cars {
        car(&mut p, lights, c);
    }
    *out = p.0;
}

/// Vertices one car takes (for sizing buffers).
pub fn vertices_per_car() -> usize {
    static N: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *N.get_or_init(|| {
        let (mut v, mut l) = (Vec::new(), Vec::new());
        let spec = CarSpec {
            id: 0,
            dir: 1.0,
            start: 0.0,
            speed: 0.0,
            paint: Vec3::ONE,
        };
        geometry(&[spec.at(0.0, 0.0)], &mut v, &mut l);
        v.len()
    })
}

fn car(p: &mut Props, lights: &mut Vec<Light>, c: &CarState) {
    let at = c.position;
    let dir = c.dir;
    let none = Vec3::ZERO;
    let (hw, hl) = (0.9, 2.2);
    p.cuboid(
        at + Vec3::new(-hw, 0.3, -hl),
        at + Vec3::new(hw, 0.95, hl),
        c.paint,
        0.3,
        none,
        false,
    );
    p.cuboid(
        at + Vec3::new(-0.8, 0.95, -1.1),
        at + Vec3::new(0.8, 1.45, 1.0),
        Vec3::splat(0.05),
        0.1,
        none,
        false,
    );
    for w in &c.wheels {
        wheel(
            p,
            w.contact + Vec3::new(0.0, WHEEL_RADIUS, 0.0),
            w.angle * dir,
        );
    }
    for x in [-0.7f32, 0.7] {
        let front = at + Vec3::new(x, 0.7, hl * dir);
        let back = at + Vec3::new(x, 0.75, -hl * dir);
        p.cuboid(
            front - Vec3::new(0.18, 0.07, 0.03),
            front + Vec3::new(0.18, 0.07, 0.03),
            Vec3::splat(0.2),
            0.1,
            Vec3::new(1.0, 0.97, 0.9) * 30.0,
            true,
        );
        p.cuboid(
            back - Vec3::new(0.16, 0.06, 0.03),
            back + Vec3::new(0.16, 0.06, 0.03),
            Vec3::splat(0.2),
            0.1,
            Vec3::new(1.0, 0.05, 0.02) * 12.0,
            true,
        );
    }
    lights_of(c, lights);
}

/// A car's headlights and tail lights (lit at night).
pub fn lights_of(c: &CarState, lights: &mut Vec<Light>) {
    let (at, dir, hl) = (c.position, c.dir, 2.2);
    for x in [-0.7f32, 0.7] {
        let front = at + Vec3::new(x, 0.7, hl * dir);
        let back = at + Vec3::new(x, 0.75, -hl * dir);
        lights.push(Light {
            position: front + Vec3::new(0.0, 0.0, 0.1 * dir),
            color: Vec3::new(1.0, 0.97, 0.9) * 300.0,
            range: 60.0,
            spot: Some((Vec3::new(0.0, -0.08, dir).normalize(), 0.82)),
            night_only: true,
        });
        lights.push(Light {
            position: back - Vec3::new(0.0, 0.0, 0.1 * dir),
            color: Vec3::new(1.0, 0.05, 0.02) * 6.0,
            range: 10.0,
            spot: None,
            night_only: true,
        });
    }
}

/// A wheel: an octagonal prism about an axle along x, turned by `angle`,
/// with a light spoke on each face so the turning shows.
fn wheel(p: &mut Props, centre: Vec3, angle: f32) {
    const N: usize = 8;
    let tyre = [0.03, 0.03, 0.03, 0.9];
    let rim = [0.35, 0.35, 0.36, 0.4];
    let hw = TYRE_WIDTH / 2.0;
    let point = |k: f32, x: f32, r: f32| {
        let a = angle + k * std::f32::consts::TAU / N as f32;
        centre + Vec3::new(x, r * a.sin(), r * a.cos())
    };
    let mut tri = |a: Vec3, b: Vec3, c: Vec3, ar: [f32; 4]| {
        let n = (b - a).cross(c - a).normalize_or_zero();
        for v in [a, b, c] {
            p.0.push(PropVertex {
                position: v.to_array(),
                normal: n.to_array(),
                albedo_roughness: ar,
                emission: [0.0; 4],
            });
        }
    };
    for i in 0..N {
        let (k0, k1) = (i as f32, i as f32 + 1.0);
        // tread
        let (a, b) = (point(k0, -hw, WHEEL_RADIUS), point(k1, -hw, WHEEL_RADIUS));
        let (c, d) = (point(k1, hw, WHEEL_RADIUS), point(k0, hw, WHEEL_RADIUS));
        tri(a, b, c, tyre);
        tri(a, c, d, tyre);
        // the two faces; segment 0 is the spoke
        for (x, flip) in [(-hw, true), (hw, false)] {
            let ar = if i == 0 { rim } else { tyre };
            let (o, e0, e1) = (
                centre + Vec3::new(x, 0.0, 0.0),
                point(k0, x, WHEEL_RADIUS),
                point(k1, x, WHEEL_RADIUS),
            );
            if flip {
                tri(o, e0, e1, ar);
            } else {
                tri(o, e1, e0, ar);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cars_drive_speed_times_time_along_their_lane() {
        let t = Traffic::default();
        for spec in cars(7, &t) {
            let (a, b) = (spec.at(0.0, 0.0), spec.at(1.0, 0.0));
            let moved = (b.position - a.position).length();
            let expected = 45.0 / 3.6;
            if moved > 2.0 * expected {
                continue; // wrapped round to the lane's start
            }
            assert!(
                (moved - expected).abs() <= 0.01 * expected,
                "{moved} vs {expected}"
            );
            assert_eq!(b.velocity.z.signum(), spec.dir);
            assert!((b.speed_kmh - 45.0).abs() < 1e-3);
        }
    }

    #[test]
    fn no_car_drives_through_the_ego_car() {
        for spec in cars(
            11,
            &Traffic {
                cars: 12,
                speed_kmh: 90.0,
            },
        ) {
            for k in 0..2000 {
                let c = spec.at(k as f32 * 0.05, 0.0);
                let ego_lane = (c.position.x - 1.75).abs() < 0.5;
                assert!(!(ego_lane && c.position.z.abs() < 6.0), "{c:?}");
            }
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_traffic() {
        let t = Traffic::default();
        assert_eq!(cars(3, &t), cars(3, &t));
        assert_ne!(cars(3, &t), cars(4, &t));
        assert_eq!(cars(3, &t).len(), 5);
    }
}
