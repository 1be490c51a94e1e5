//! Cameras that move: where the camera is at a time and how fast it goes.
//! The velocity reaches the effects, which draw streaks along the drops'
//! motion relative to the camera (thesis 4.3.4: rain leans towards a camera
//! that drives into it).

use crate::scene::parts::Camera;
use glam::Vec3;

/// How the camera moves over a sequence.
#[derive(Debug, Clone, PartialEq)]
pub enum CameraRig {
    /// Stands still.
    Fixed(Camera),
    /// Rides in the ego car: the seat's camera driven along the road (+z)
    /// at `speed` m/s from where it stands at time `start` s.
    Ego {
        seat: Camera,
        speed: f32,
        start: f32,
    },
    /// Rides along a lane at `speed` m/s from `distance` metres along it
    /// at time `start` s (wrapping at its end as the cars do): the eye
    /// 1.25 m over the lane, looking 30 m ahead along it.
    Lane {
        lane: std::sync::Arc<crate::scene::traffic::Lane>,
        distance: f32,
        speed: f32,
        start: f32,
        fov_y: f32,
    },
    /// Keyframes (time s, camera) in time order; position, target, up and
    /// field of view linear between them, held before the first and after
    /// the last.
    Path(Vec<(f32, Camera)>),
}

/// The camera seen over a pose's frame: where it is and how fast it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraAt {
    pub camera: Camera,
    /// m/s.
    pub velocity: Vec3,
}

impl CameraRig {
    /// The camera at time `t` s.
    pub fn at(&self, t: f32) -> CameraAt {
        match self {
            CameraRig::Fixed(c) => CameraAt {
                camera: *c,
                velocity: Vec3::ZERO,
            },
            CameraRig::Ego { seat, speed, start } => {
                let d = Vec3::Z * speed * (t - start);
                CameraAt {
                    camera: Camera {
                        position: seat.position + d,
                        target: seat.target + d,
                        ..*seat
                    },
                    velocity: Vec3::Z * *speed,
                }
            }
            CameraRig::Lane {
                lane,
                distance,
                speed,
                start,
                fov_y,
            } => {
                let d = (distance + speed * (t - start)).rem_euclid(lane.length());
                let forward = lane.heading_at(d, 1.4);
                let eye = lane.point_at(d) + Vec3::Y * 1.25;
                // looking ahead along the lane, or straight on past its end
                let ahead = if d + 30.0 <= lane.length() {
                    lane.point_at(d + 30.0)
                } else {
                    lane.point_at(d) + forward * 30.0
                };
                CameraAt {
                    camera: Camera {
                        position: eye,
                        target: ahead + Vec3::Y * 0.85,
                        up: Vec3::Y,
                        fov_y: *fov_y,
                        projection: None,
                    },
                    velocity: forward * *speed,
                }
            }
            CameraRig::Path(keys) => {
                let pose = |t: f32| path_pose(keys, t);
                // the velocity over the segment the time is in: exact for
                // linear keys, and zero where the camera is held
                let camera = pose(t);
                let i = keys.iter().position(|(kt, _)| *kt > t);
                let velocity = match i {
                    Some(i) if i > 0 => {
                        let (t0, a) = keys[i - 1];
                        let (t1, b) = keys[i];
                        (b.position - a.position) / (t1 - t0)
                    }
                    _ => Vec3::ZERO,
                };
                CameraAt { camera, velocity }
            }
        }
    }
}

fn path_pose(keys: &[(f32, Camera)], t: f32) -> Camera {
    let Some(first) = keys.first() else {
        return Camera::preset(crate::scene::parts::CameraPreset::Driver);
    };
    if t <= first.0 {
        return first.1;
    }
    for w in keys.windows(2) {
        let ((t0, a), (t1, b)) = (w[0], w[1]);
        if t < t1 {
            let s = (t - t0) / (t1 - t0);
            return Camera {
                position: a.position.lerp(b.position, s),
                target: a.target.lerp(b.target, s),
                up: a.up.lerp(b.up, s).normalize_or(Vec3::Y),
                fov_y: a.fov_y + (b.fov_y - a.fov_y) * s,
                projection: None,
            };
        }
    }
    keys[keys.len() - 1].1
}

/// Reads a camera path: `T:X,Y,Z>TX,TY,TZ[,FOV];...` (seconds, the
/// position and the point looked at in metres, the vertical field of view
/// in degrees, 55 unless given), keys in strictly rising time.
pub fn parse_path(text: &str) -> Result<CameraRig, String> {
    let mut keys: Vec<(f32, Camera)> = Vec::new();
    for (i, key) in text
        .split(';')
        .map(str::trim)
        .filter(|k| !k.is_empty())
        .enumerate()
    {
        let bad = |why: &str| format!("camera path key {} ({key:?}): {why}", i + 1);
        let (t, rest) = key
            .split_once(':')
            .ok_or_else(|| bad("wants T:X,Y,Z>TX,TY,TZ"))?;
        let t: f32 = t
            .trim()
            .parse()
            .map_err(|_| bad("the time is not a number"))?;
        let (from, to) = rest
            .split_once('>')
            .ok_or_else(|| bad("wants a '>' between the position and the point looked at"))?;
        let numbers = |s: &str| -> Result<Vec<f32>, String> {
            s.split(',')
                .map(|v| {
                    v.trim()
                        .parse::<f32>()
                        .map_err(|_| bad(&format!("{v:?} is not a number")))
                })
                .collect()
        };
        let p = numbers(from)?;
        let q = numbers(to)?;
        if p.len() != 3 || !(q.len() == 3 || q.len() == 4) {
            return Err(bad(
                "wants three numbers for the position and three (and a field of view) for the point looked at",
            ));
        }
        if p.iter().chain(&q).any(|v| !v.is_finite()) || !t.is_finite() {
            return Err(bad("the numbers must be finite"));
        }
        let fov = q.get(3).copied().unwrap_or(55.0);
        if !(1.0..=170.0).contains(&fov) {
            return Err(bad("the field of view must be 1 to 170 degrees"));
        }
        let (position, target) = (Vec3::new(p[0], p[1], p[2]), Vec3::new(q[0], q[1], q[2]));
        if position.distance(target) < 1e-3 {
            return Err(bad(
                "the camera must look at a point other than where it is",
            ));
        }
        if let Some((last, _)) = keys.last()
            && t <= *last
        {
            return Err(bad(&format!(
                "its time {t} s is not after the key before ({last} s)"
            )));
        }
        keys.push((
            t,
            Camera {
                position,
                target,
                up: Vec3::Y,
                fov_y: fov,
                projection: None,
            },
        ));
    }
    if keys.is_empty() {
        return Err("a camera path needs a key".into());
    }
    Ok(CameraRig::Path(keys))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ego_camera_drives_along_the_road_at_its_speed() {
        let seat = Camera::preset(crate::scene::CameraPreset::Driver);
        let rig = CameraRig::Ego {
            seat,
            speed: 25.0,
            start: 10.0,
        };
        let a = rig.at(12.0);
        assert_eq!(a.velocity, Vec3::new(0.0, 0.0, 25.0));
        assert!((a.camera.position.z - (seat.position.z + 50.0)).abs() < 1e-4);
        assert_eq!(
            a.camera.target - a.camera.position,
            seat.target - seat.position
        );
    }

    #[test]
    fn a_lane_camera_rides_its_lane_from_the_start_at_the_traffic_speed() {
        let street = crate::scene::build(&crate::scene::SceneOptions::default());
        let names = camera_names(&street);
        assert!(names.contains(&"lane:right".to_string()), "{names:?}");
        let rig = rig_of(&street, "lane:left", 36.0, 2.0).unwrap();
        let lane = street.lanes.iter().find(|l| l.name == "left").unwrap();
        let at = rig.at(5.0);
        // 3 s at 10 m/s along the lane, 1.25 m over it
        let want = lane.point_at(30.0) + Vec3::Y * 1.25;
        assert!((at.camera.position - want).length() < 1e-3, "{at:?}");
        assert!((at.velocity.length() - 10.0).abs() < 1e-3);
        let e = rig_of(&street, "lane:nosuch", 36.0, 0.0).unwrap_err();
        assert!(e.contains("lane:right") && e.contains("lane:left"), "{e}");
    }

    #[test]
    fn a_path_moves_linearly_between_its_keys() {
        let rig = parse_path("0:0,1.5,0>0,1.5,10; 4:8,1.5,0>8,1.5,10,40").unwrap();
        let mid = rig.at(2.0);
        assert!((mid.camera.position.x - 4.0).abs() < 1e-5);
        assert!((mid.camera.fov_y - 47.5).abs() < 1e-4);
        assert_eq!(mid.velocity, Vec3::new(2.0, 0.0, 0.0));
        assert_eq!(rig.at(-1.0).velocity, Vec3::ZERO);
        assert_eq!(rig.at(9.0).camera.position, Vec3::new(8.0, 1.5, 0.0));
        for bad in [
            "",
            "0:0,0,0>0,0,0",
            "1:0,1,0>0,1,5;1:0,2,0>0,1,5",
            "x:0,1,0>0,1,5",
            "0:0,1,0",
            "0:0,1,0>0,1,5,500",
        ] {
            assert!(parse_path(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn a_scene_without_cameras_gets_a_view_that_frames_it() {
        use crate::scene::SceneOptions;
        let street = crate::scene::build(&SceneOptions::default());
        let mut bare = street.clone();
        bare.cameras.clear();
        // lanes: the driver's seat over the first, looking along it
        let rig = rig_of(&bare, DEFAULT_CAMERA, 50.0, 0.0).unwrap();
        let lane = &bare.lanes[0];
        let at = rig.at(3.0).camera;
        assert!((at.position - (lane.point_at(0.0) + Vec3::Y * 1.25)).length() < 1e-4);
        assert!((at.target - at.position).dot(lane.heading_at(0.0, 1.4)) > 0.0);
        // no lanes: the bounds, whole, in the view
        bare.lanes.clear();
        let CameraRig::Fixed(c) = rig_of(&bare, DEFAULT_CAMERA, 50.0, 0.0).unwrap() else {
            panic!("a view of the bounds stands still");
        };
        let vp = c.view_proj(16.0 / 9.0);
        for s in &bare.surfaces {
            for v in &s.vertices {
                let p = vp * Vec3::from(v.position).extend(1.0);
                let inside = p.w > 0.0 && (p.x / p.w).abs() <= 1.0 && (p.y / p.w).abs() <= 1.0;
                assert!(inside, "{:?} is out of the view", v.position);
            }
        }
        // a name that is not there: what to do instead
        let e = rig_of(&bare, "roadside", 50.0, 0.0).unwrap_err();
        assert!(
            e.contains("no cameras") && e.contains("--camera-path"),
            "{e}"
        );
        // the built-in street's names, ego among them
        let e = rig_of(&street, "nosuch", 50.0, 0.0).unwrap_err();
        for n in ["driver", "roadside", "top", "ego"] {
            assert!(e.contains(n), "{n} missing from {e}");
        }
    }
}

/// The cameras a user may name for `scene`: its own, and `ego` (the
/// driver's seat or its first lane, ridden).
pub fn camera_names(scene: &crate::scene::Scene) -> Vec<String> {
    let mut names: Vec<String> = scene.cameras.iter().map(|(n, _)| n.clone()).collect();
    for (n, _) in &scene.camera_paths {
        if !names.contains(n) {
            names.push(n.clone());
        }
    }
    if scene.cameras.is_empty() {
        names.push(DEFAULT_CAMERA.into());
    }
    if !names.iter().any(|n| n == "ego") {
        names.push("ego".into());
    }
    for lane in &scene.lanes {
        let name = format!("{LANE_PREFIX}{}", lane.name);
        if !names.contains(&name) {
            names.push(name);
        }
    }
    names
}

/// A camera named `lane:NAME` rides lane NAME from its start at the
/// traffic's speed (1.25 m over it, looking 30 m ahead along it).
pub const LANE_PREFIX: &str = "lane:";

/// How the camera of `scene` named `name` moves: along its animation, or
/// standing where it is.
pub fn named_rig(scene: &crate::scene::Scene, name: &str) -> Option<CameraRig> {
    if let Some((_, keys)) = scene.camera_paths.iter().find(|(n, _)| n == name) {
        return Some(CameraRig::Path(keys.clone()));
    }
    scene.camera(name).map(CameraRig::Fixed)
}

/// The camera a render looks through unless told otherwise.
pub const DEFAULT_CAMERA: &str = "driver";

/// How camera `camera` of `scene` moves: a camera of the scene (moving
/// where the scene animates it), or `ego` riding at `speed_kmh` from
/// `start` s. A scene without cameras has a default `driver`
/// ([`default_view`]). An unknown name's message lists the names there
/// are, or says how to give a camera.
pub fn rig_of(
    scene: &crate::scene::Scene,
    camera: &str,
    speed_kmh: f32,
    start: f32,
) -> Result<CameraRig, String> {
    let named = |name: &str| scene.camera(name);
    if camera == "ego" {
        let speed = speed_kmh / 3.6;
        // a scene's own lanes are ridden (its cars would drive through a
        // seat moving straight on); the built-in street's from the seat
        let own_lanes = scene.lanes != crate::scene::traffic::builtin_lanes();
        return match (named("driver").filter(|_| !own_lanes), scene.lanes.first()) {
            // the driver's seat, moving with the traffic of its lane
            (Some(seat), _) => Ok(CameraRig::Ego { seat, speed, start }),
            // a scene of its own: riding its first lane, 9 m behind the
            // lane's first car
            (None, Some(lane)) => {
                let lead = scene.cars.iter().find(|c| c.lane.name == lane.name);
                let distance = lead.map_or(0.0, |c| {
                    c.start + c.speed * start - crate::scene::traffic::EGO_GAP
                });
                Ok(CameraRig::Lane {
                    lane: std::sync::Arc::new(lane.clone()),
                    distance,
                    speed,
                    start,
                    fov_y: 55.0,
                })
            }
            (None, None) => match named("driver") {
                Some(seat) => Ok(CameraRig::Ego { seat, speed, start }),
                None => Err(
                    "ego: the scene has neither a camera named \"driver\" nor a lane to ride"
                        .into(),
                ),
            },
        };
    }
    if let Some(rig) = named_rig(scene, camera) {
        return Ok(rig);
    }
    if let Some(name) = camera.strip_prefix(LANE_PREFIX) {
        return match scene.lanes.iter().find(|l| l.name == name) {
            Some(lane) => Ok(CameraRig::Lane {
                lane: std::sync::Arc::new(lane.clone()),
                distance: 0.0,
                speed: speed_kmh / 3.6,
                start,
                fov_y: 55.0,
            }),
            None => Err(format!(
                "unknown lane {name:?}: the scene has {}",
                if scene.lanes.is_empty() {
                    "no lanes".to_string()
                } else {
                    scene
                        .lanes
                        .iter()
                        .map(|l| format!("{LANE_PREFIX}{}", l.name))
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            )),
        };
    }
    if scene.cameras.is_empty() && scene.camera_paths.is_empty() {
        if camera == DEFAULT_CAMERA {
            return Ok(default_view(scene));
        }
        return Err(format!(
            "unknown camera {camera:?}: the scene has no cameras; use {DEFAULT_CAMERA} (a view that frames it) or ego, or give one with --camera-path"
        ));
    }
    Err(format!(
        "unknown camera {camera:?}: the scene has none of that name (it has {})",
        camera_names(scene).join(", ")
    ))
}

/// The view of a scene that has no cameras: the driver's seat at the
/// start of its first lane (1.25 m over it, looking along it), or, without
/// lanes, a view of its bounds from above one corner that frames them.
pub fn default_view(scene: &crate::scene::Scene) -> CameraRig {
    if let Some(lane) = scene.lanes.first() {
        return CameraRig::Lane {
            lane: std::sync::Arc::new(lane.clone()),
            distance: 0.0,
            speed: 0.0,
            start: 0.0,
            fov_y: 55.0,
        };
    }
    let bounds = scene.surfaces.iter().map(|s| s.bounds()).fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), (a, b)| (lo.min(a), hi.max(b)),
    );
    CameraRig::Fixed(bounds_view(bounds))
}

/// A camera that frames the box `(lo, hi)`: looking at its centre from
/// 35 degrees above one corner, far enough that its bounding sphere fits
/// the vertical field of view.
pub fn bounds_view((lo, hi): (Vec3, Vec3)) -> Camera {
    let fov_y = 55.0f32;
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() {
        (lo, hi)
    } else {
        (Vec3::splat(-1.0), Vec3::splat(1.0))
    };
    let centre = 0.5 * (lo + hi);
    let radius = (0.5 * (hi - lo).length()).max(0.5);
    let distance = radius / (0.5 * fov_y.to_radians()).sin();
    let (elevation, azimuth) = (35f32.to_radians(), 225f32.to_radians());
    let dir = Vec3::new(
        elevation.cos() * azimuth.sin(),
        elevation.sin(),
        elevation.cos() * azimuth.cos(),
    );
    Camera {
        position: centre + dir * distance,
        target: centre,
        up: Vec3::Y,
        fov_y,
        projection: None,
    }
}
