//! Traffic: cars that drive along a scene's lanes at a set speed. Where a
//! car is is a pure function of the scene seed and the time, so a frame at
//! time t looks the same however it was reached (a sequence, a single frame,
//! another frame rate). Each car's wheels (contact point, velocity, the
//! water film under them) are what tyre spray and puddle waves read.
//!
//! A lane is a path of points on the road's surface, driven from its first
//! point to its last; cars that reach its end come back at its start,
//! spaced evenly along it. A car points along the chord between its axles
//! (so it turns with a bend), stands at the lane's height, and its wheels
//! touch the lane where they are.
//!
//! The built-in street has two: the right lane (x = +1.75 m) towards +z,
//! the left lane (x = -1.75 m) towards -z. The driver camera is the ego
//! car, standing in the right lane at z = 0: cars of its lane drive ahead
//! of it, from [`EGO_GAP`] metres in front (they never drive through it);
//! oncoming cars use the whole road.

use crate::scene::parts::{Light, ROAD_END, ROAD_START, RoadVertex};
use glam::Vec3;
use std::sync::Arc;

/// The thesis's traffic: five cars at 45 km/h.
pub const DEFAULT_CARS: u32 = 5;
pub const DEFAULT_SPEED_KMH: f32 = 45.0;
/// Most cars a scene takes.
pub const MAX_CARS: u32 = rainforge_presets::preset::Traffic::MAX_CARS;
pub const WHEEL_RADIUS: f32 = 0.33;
pub const TYRE_WIDTH: f32 = 0.205;
const LANE_X: f32 = 1.75;
const LOOP_START: f32 = ROAD_START + 5.0;
const LOOP_END: f32 = ROAD_END - 5.0;
/// Where the right lane's cars start, ahead of the ego car at z = 0.
pub const EGO_GAP: f32 = 9.0;
/// Half the distance between a car's axles, metres.
const HALF_WHEELBASE: f32 = 1.4;
/// Wheel centres relative to the car's ground centre (x to its right, z
/// ahead).
const AXLES: [(f32, f32); 4] = [
    (-0.7, HALF_WHEELBASE),
    (0.7, HALF_WHEELBASE),
    (-0.7, -HALF_WHEELBASE),
    (0.7, -HALF_WHEELBASE),
];
/// Most points a lane holds.
pub const MAX_LANE_POINTS: usize = 4096;

/// A path cars drive along, from its first point to its last.
#[derive(Debug, Clone, PartialEq)]
pub struct Lane {
    pub name: String,
    points: Vec<Vec3>,
    /// Distance from the start to each point.
    along: Vec<f32>,
}

impl Lane {
    /// A lane through `points` (at least two, at least 1 m long, finite).
    pub fn new(name: &str, points: Vec<Vec3>) -> Result<Lane, String> {
        if points.len() < 2 {
            return Err(format!(
                "lane {name:?} has {} point(s): a lane needs at least two",
                points.len()
            ));
        }
        if points.len() > MAX_LANE_POINTS {
            return Err(format!(
                "lane {name:?} has {} points, more than the {MAX_LANE_POINTS} a lane may hold",
                points.len()
            ));
        }
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return Err(format!("lane {name:?}: point {i} is not a finite number"));
        }
        let mut along = vec![0.0];
        for w in points.windows(2) {
            along.push(along.last().unwrap() + w[0].distance(w[1]));
        }
        if *along.last().unwrap() < 1.0 {
            return Err(format!(
                "lane {name:?} is {:.2} m long: a lane needs at least 1 m",
                along.last().unwrap()
            ));
        }
        Ok(Lane {
            name: name.to_string(),
            points,
            along,
        })
    }

    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    /// Length along the path, metres.
    pub fn length(&self) -> f32 {
        *self.along.last().unwrap()
    }

    /// The point `d` metres along the path, held at its ends.
    pub fn point_at(&self, d: f32) -> Vec3 {
        let d = d.clamp(0.0, self.length());
        let i = self
            .along
            .partition_point(|&a| a <= d)
            .clamp(1, self.points.len() - 1);
        let (a0, a1) = (self.along[i - 1], self.along[i]);
        let s = if a1 > a0 { (d - a0) / (a1 - a0) } else { 0.0 };
        // a + (b - a) s: exact along an axis-aligned segment
        self.points[i - 1] + (self.points[i] - self.points[i - 1]) * s
    }

    /// The horizontal direction of travel over `d - half .. d + half`
    /// (the chord between a car's axles), held at the ends.
    pub fn heading_at(&self, d: f32, half: f32) -> Vec3 {
        let l = self.length();
        let (a, b) = ((d - half).clamp(0.0, l), (d + half).clamp(0.0, l));
        let chord = self.point_at(b) - self.point_at(a);
        let flat = Vec3::new(chord.x, 0.0, chord.z);
        if flat.length() > 1e-4 {
            flat.normalize()
        } else {
            Vec3::Z
        }
    }

    /// How far along the path the point nearest `p` is, and how far from
    /// the path `p` is.
    pub fn nearest(&self, p: Vec3) -> (f32, f32) {
        let mut best = (0.0, f32::INFINITY);
        for (i, w) in self.points.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let ab = b - a;
            let s = if ab.length_squared() > 0.0 {
                ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dist = p.distance(a + ab * s);
            if dist < best.1 {
                best = (
                    self.along[i] + s * (self.along[i + 1] - self.along[i]),
                    dist,
                );
            }
        }
        best
    }
}

/// The built-in street's two lanes: the right one towards +z from ahead of
/// the ego car, the left one towards -z over the whole road.
pub fn builtin_lanes() -> Vec<Lane> {
    vec![
        Lane::new(
            "right",
            vec![
                Vec3::new(LANE_X, 0.0, EGO_GAP),
                Vec3::new(LANE_X, 0.0, LOOP_END),
            ],
        )
        .expect("the right lane is valid"),
        Lane::new(
            "left",
            vec![
                Vec3::new(-LANE_X, 0.0, LOOP_END),
                Vec3::new(-LANE_X, 0.0, LOOP_START),
            ],
        )
        .expect("the left lane is valid"),
    ]
}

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
#[derive(Debug, Clone, PartialEq)]
pub struct CarSpec {
    pub id: u32,
    /// The lane it drives.
    pub lane: Arc<Lane>,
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
    /// The horizontal direction it points (unit).
    pub forward: Vec3,
    pub paint: Vec3,
    /// Distance driven since time 0, metres.
    pub distance: f32,
    pub wheels: [Wheel; 4],
}

/// The cars of a scene: car i drives lane i mod the lanes, evenly spaced
/// along it with a seeded jitter, seeded paint. No lanes: no cars.
pub fn cars(seed: u64, traffic: &Traffic, lanes: &[Lane]) -> Vec<CarSpec> {
    if lanes.is_empty() {
        return Vec::new();
    }
    let mut state = seed ^ 0x7a3f_1c2b_9d4e_5a61;
    let mut rand = move || {
        // SplitMix64
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    let lanes: Vec<Arc<Lane>> = lanes.iter().cloned().map(Arc::new).collect();
    let n = traffic.cars.min(MAX_CARS);
    let count = lanes.len() as u32;
    (0..n)
        .map(|i| {
            let j = i % count;
            let lane = lanes[j as usize].clone();
            // the cars of lane j
            let per_lane = (n + count - 1 - j) / count;
            let k = (i / count) as f32;
            let spacing = lane.length() / per_lane.max(1) as f32;
            let start = (k + 0.6 * rand()) * spacing;
            let paint = Vec3::new(
                0.05 + 0.55 * rand(),
                0.05 + 0.3 * rand(),
                0.05 + 0.3 * rand(),
            );
            CarSpec {
                id: i,
                lane,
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
            ..self.clone()
        }
    }

    /// The car at `time` seconds, over a water film of `film_mm`.
    pub fn at(&self, time: f32, film_mm: f32) -> CarState {
        let distance = self.speed * time;
        let lane = &self.lane;
        let along = (self.start + distance).rem_euclid(lane.length());
        let position = lane.point_at(along);
        let forward = lane.heading_at(along, HALF_WHEELBASE);
        let right = Vec3::new(forward.z, 0.0, -forward.x);
        let velocity = forward * self.speed;
        let wheels = AXLES.map(|(x, zz)| {
            let on = position + right * x + forward * zz;
            Wheel {
                contact: Vec3::new(on.x, lane.point_at(along + zz).y, on.z),
                velocity,
                angle: distance / WHEEL_RADIUS,
                water_film_mm: film_mm,
            }
        });
        CarState {
            id: self.id,
            position,
            velocity,
            speed_kmh: self.speed * 3.6,
            forward,
            paint: self.paint,
            distance,
            wheels,
        }
    }
}

/// The parts of a car, each drawn by the wet layer over its own material.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CarPart {
    /// The body, in the car's paint.
    Paint,
    /// The cabin's windows.
    Glass,
    Tyre,
    /// The spokes of the wheels.
    Rim,
    Headlight,
    Taillight,
}

impl CarPart {
    pub const ALL: [CarPart; 6] = [
        CarPart::Paint,
        CarPart::Glass,
        CarPart::Tyre,
        CarPart::Rim,
        CarPart::Headlight,
        CarPart::Taillight,
    ];

    /// The part's material (the paint's colour for the body): the
    /// metallic-roughness factors an imported car's would have.
    pub fn material(self, paint: Vec3) -> crate::scene::parts::SurfaceMaterial {
        use crate::scene::parts::SurfaceMaterial;
        let lamp = |name: &str, rgb: Vec3| SurfaceMaterial {
            emissive: rgb.to_array(),
            night_only: true,
            ..SurfaceMaterial::plain(name, Vec3::splat(0.2), 0.1)
        };
        match self {
            CarPart::Paint => SurfaceMaterial::plain("CarPaint", paint, 0.3),
            CarPart::Glass => SurfaceMaterial::plain("CarGlass", Vec3::splat(0.05), 0.1),
            CarPart::Tyre => SurfaceMaterial::plain("CarTyre", Vec3::splat(0.03), 0.9),
            CarPart::Rim => SurfaceMaterial {
                metallic: 1.0,
                ..SurfaceMaterial::plain("CarRim", Vec3::new(0.35, 0.35, 0.36), 0.4)
            },
            CarPart::Headlight => lamp("CarHeadlight", Vec3::new(1.0, 0.97, 0.9) * 30.0),
            CarPart::Taillight => lamp("CarTaillight", Vec3::new(1.0, 0.05, 0.02) * 12.0),
        }
    }
}

/// A car's triangles by part, in the car's frame (built once: a car moves
/// and its wheels turn, its shape stays).
struct CarParts([Vec<RoadVertex>; 6]);

impl CarParts {
    fn part(&mut self, p: CarPart) -> &mut Vec<RoadVertex> {
        &mut self.0[CarPart::ALL.iter().position(|q| *q == p).unwrap()]
    }

    /// A triangle of part `p`, uvs planar in metres.
    fn tri(&mut self, p: CarPart, [a, b, c]: [Vec3; 3]) {
        let n = (b - a).cross(c - a).normalize_or_zero();
        let t = if n.y.abs() > 0.9 {
            Vec3::X
        } else {
            Vec3::Y.cross(n).normalize_or(Vec3::X)
        };
        let out = self.part(p);
        for v in [a, b, c] {
            out.push(RoadVertex {
                position: v.to_array(),
                normal: n.to_array(),
                uv: [v.dot(t), v.dot(n.cross(t))],
                tangent: [t.x, t.y, t.z, 1.0],
            });
        }
    }

    /// An axis-aligned box, faces outward.
    fn cuboid(&mut self, p: CarPart, min: Vec3, max: Vec3) {
        let c = |x: bool, y: bool, z: bool| {
            Vec3::new(
                if x { max.x } else { min.x },
                if y { max.y } else { min.y },
                if z { max.z } else { min.z },
            )
        };
        let centre = (min + max) * 0.5;
        for axis in 0..3 {
            for positive in [false, true] {
                let corner = |u: bool, v: bool| {
                    let mut k = [false; 3];
                    k[axis] = positive;
                    k[(axis + 1) % 3] = u;
                    k[(axis + 2) % 3] = v;
                    c(k[0], k[1], k[2])
                };
                let mut q = [
                    corner(false, false),
                    corner(true, false),
                    corner(true, true),
                    corner(false, true),
                ];
                if (q[1] - q[0]).cross(q[2] - q[0]).dot(q[0] - centre) < 0.0 {
                    q.reverse();
                }
                self.tri(p, [q[0], q[1], q[2]]);
                self.tri(p, [q[0], q[2], q[3]]);
            }
        }
    }
}

/// Segments of a wheel: each a quad of tread and a triangle of each face.
const WHEEL_SEGMENTS: usize = 8;

/// The geometry and lights of cars at one instant: for each car, its
/// parts' triangles one after the other in [`CarPart::ALL`]'s order
/// ([`part_vertices`] of each), in world space.
pub fn geometry(cars: &[CarState], out: &mut Vec<RoadVertex>, lights: &mut Vec<Light>) {
    for c in cars {
        car(out, c);
        lights_of(c, lights);
    }
}

/// Vertices of each part of one car, in [`CarPart::ALL`]'s order.
pub fn part_vertices() -> [usize; 6] {
    static N: std::sync::OnceLock<[usize; 6]> = std::sync::OnceLock::new();
    *N.get_or_init(|| {
        let parts = shape(&[0.0; 4], &[0.0; 4]);
        parts.0.each_ref().map(|p| p.len())
    })
}

/// Vertices one car takes (for sizing buffers).
pub fn vertices_per_car() -> usize {
    part_vertices().iter().sum()
}

/// A car's bounding box in its own frame (x right, y up, z forward, from
/// its ground centre), metres: its body, glass, wheels and lamps.
pub const CAR_BOX: ([f32; 3], [f32; 3]) = ([-0.9, 0.0, -2.23], [0.9, 1.45, 2.23]);

/// The eight corners of car `c`'s box ([`CAR_BOX`]) in the world.
pub fn box_corners(c: &CarState) -> [Vec3; 8] {
    let place = frame_of(c);
    let (lo, hi) = CAR_BOX;
    std::array::from_fn(|i| {
        place(Vec3::new(
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ))
    })
}

/// A car's frame: its ground centre, right, up and forward axes.
fn frame_of(c: &CarState) -> impl Fn(Vec3) -> Vec3 + Copy {
    let (at, f) = (c.position, c.forward);
    let right = Vec3::new(f.z, 0.0, -f.x);
    move |local: Vec3| at + right * local.x + Vec3::Y * local.y + f * local.z
}

/// A car's parts in its frame (facing +z on its ground centre), its
/// wheels lifted by `lift` (where the lane under each is higher) and turned
/// by `angle`.
fn shape(lift: &[f32; 4], angle: &[f32; 4]) -> CarParts {
    let mut p = CarParts(Default::default());
    let (hw, hl) = (0.9, 2.2);
    p.cuboid(
        CarPart::Paint,
        Vec3::new(-hw, 0.3, -hl),
        Vec3::new(hw, 0.95, hl),
    );
    p.cuboid(
        CarPart::Glass,
        Vec3::new(-0.8, 0.95, -1.1),
        Vec3::new(0.8, 1.45, 1.0),
    );
    for (i, (x, z)) in AXLES.iter().enumerate() {
        wheel(&mut p, Vec3::new(*x, WHEEL_RADIUS + lift[i], *z), angle[i]);
    }
    for x in [-0.7f32, 0.7] {
        let front = Vec3::new(x, 0.7, hl);
        let back = Vec3::new(x, 0.75, -hl);
        p.cuboid(
            CarPart::Headlight,
            front - Vec3::new(0.18, 0.07, 0.03),
            front + Vec3::new(0.18, 0.07, 0.03),
        );
        p.cuboid(
            CarPart::Taillight,
            back - Vec3::new(0.16, 0.06, 0.03),
            back + Vec3::new(0.16, 0.06, 0.03),
        );
    }
    p
}

/// One car's parts at its place, appended to `out`.
fn car(out: &mut Vec<RoadVertex>, c: &CarState) {
    let lift = std::array::from_fn(|i| c.wheels[i].contact.y - c.position.y);
    let angle = std::array::from_fn(|i| c.wheels[i].angle);
    let place = frame_of(c);
    let turn = |v: [f32; 3]| (place(Vec3::from(v)) - place(Vec3::ZERO)).to_array();
    for part in shape(&lift, &angle).0 {
        out.extend(part.into_iter().map(|v| RoadVertex {
            position: place(Vec3::from(v.position)).to_array(),
            normal: turn(v.normal),
            uv: v.uv,
            tangent: {
                let t = turn([v.tangent[0], v.tangent[1], v.tangent[2]]);
                [t[0], t[1], t[2], v.tangent[3]]
            },
        }));
    }
}

/// A car's headlights and tail lights (lit at night).
pub fn lights_of(c: &CarState, lights: &mut Vec<Light>) {
    let place = frame_of(c);
    let (f, hl) = (c.forward, 2.2);
    for x in [-0.7f32, 0.7] {
        lights.push(Light {
            position: place(Vec3::new(x, 0.7, hl + 0.1)),
            color: Vec3::new(1.0, 0.97, 0.9) * 300.0,
            range: 60.0,
            spot: Some(((f - Vec3::Y * 0.08).normalize(), 0.82)),
            night_only: true,
        });
        lights.push(Light {
            position: place(Vec3::new(x, 0.75, -hl - 0.1)),
            color: Vec3::new(1.0, 0.05, 0.02) * 6.0,
            range: 10.0,
            spot: None,
            night_only: true,
        });
    }
}

/// A wheel: an octagonal prism about an axle along x, turned by `angle`,
/// with a light spoke on each face so the turning shows.
fn wheel(p: &mut CarParts, centre: Vec3, angle: f32) {
    const N: usize = WHEEL_SEGMENTS;
    let hw = TYRE_WIDTH / 2.0;
    let point = |k: f32, x: f32, r: f32| {
        let a = angle + k * std::f32::consts::TAU / N as f32;
        centre + Vec3::new(x, r * a.sin(), r * a.cos())
    };
    for i in 0..N {
        let (k0, k1) = (i as f32, i as f32 + 1.0);
        // tread
        let (a, b) = (point(k0, -hw, WHEEL_RADIUS), point(k1, -hw, WHEEL_RADIUS));
        let (c, d) = (point(k1, hw, WHEEL_RADIUS), point(k0, hw, WHEEL_RADIUS));
        p.tri(CarPart::Tyre, [a, b, c]);
        p.tri(CarPart::Tyre, [a, c, d]);
        // the two faces; segment 0 is the spoke
        for (x, flip) in [(-hw, true), (hw, false)] {
            let part = if i == 0 { CarPart::Rim } else { CarPart::Tyre };
            let (o, e0, e1) = (
                centre + Vec3::new(x, 0.0, 0.0),
                point(k0, x, WHEEL_RADIUS),
                point(k1, x, WHEEL_RADIUS),
            );
            if flip {
                p.tri(part, [o, e0, e1]);
            } else {
                p.tri(part, [o, e1, e0]);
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
        for spec in cars(7, &t, &builtin_lanes()) {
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
            let dir = if spec.lane.name == "right" { 1.0 } else { -1.0 };
            assert_eq!(b.velocity.z.signum(), dir);
            assert_eq!(b.forward, Vec3::new(0.0, 0.0, dir));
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
            &builtin_lanes(),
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
        let l = builtin_lanes();
        assert_eq!(cars(3, &t, &l), cars(3, &t, &l));
        assert_ne!(cars(3, &t, &l), cars(4, &t, &l));
        assert_eq!(cars(3, &t, &l).len(), 5);
        assert!(cars(3, &t, &[]).is_empty());
    }

    /// An L-shaped lane that climbs 2 m over its second leg.
    fn bend() -> Lane {
        Lane::new(
            "bend",
            vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 40.0),
                Vec3::new(40.0, 2.0, 40.0),
            ],
        )
        .unwrap()
    }

    #[test]
    fn cars_follow_a_bent_sloping_lane_and_turn_with_it() {
        let lane = bend();
        let t = Traffic {
            cars: 3,
            speed_kmh: 36.0,
        };
        for spec in cars(5, &t, std::slice::from_ref(&lane)) {
            for k in 0..80 {
                let c = spec.at(k as f32 * 0.1, 0.0);
                let (along, off) = lane.nearest(c.position);
                assert!(off < 1e-3, "{c:?} is {off} m off its lane");
                // the heading is the chord between the axles: along the
                // first leg before the bend, along the second after it
                if along < 38.0 {
                    assert!(c.forward.distance(Vec3::Z) < 1e-4, "{c:?}");
                } else if along > 42.0 {
                    assert!(c.forward.distance(Vec3::X) < 1e-4, "{c:?}");
                    // the wheels touch the slope where they are
                    for w in &c.wheels {
                        let (_, off) = lane.nearest(Vec3::new(w.contact.x, 0.0, w.contact.z));
                        let y = lane.point_at(lane.nearest(w.contact).0).y;
                        assert!((w.contact.y - y).abs() < 0.05, "{w:?} vs {y} ({off})");
                    }
                } else {
                    let mid = (Vec3::Z + Vec3::X).normalize();
                    assert!(c.forward.dot(mid) > 0.7, "{c:?} in the bend");
                }
                assert!((c.velocity.length() - 10.0).abs() < 1e-3);
            }
        }
    }

    #[test]
    fn lanes_with_too_few_points_or_no_length_are_refused() {
        assert!(
            Lane::new("a", vec![Vec3::ZERO])
                .unwrap_err()
                .contains("two")
        );
        assert!(
            Lane::new("a", vec![Vec3::ZERO, Vec3::ZERO])
                .unwrap_err()
                .contains("1 m")
        );
        assert!(
            Lane::new("a", vec![Vec3::ZERO, Vec3::splat(f32::NAN)])
                .unwrap_err()
                .contains("finite")
        );
        assert_eq!(bend().length(), 40.0 + (1600.0f32 + 4.0).sqrt());
    }
}
