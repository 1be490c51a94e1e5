//! A sample's files and the frames it draws: the files encoded (each on a
//! thread of its own), what each holds, the clean pair's frame state, a
//! car's projected box and the camera's pose as the metadata gives it. The
//! `dataset` and `bench` commands, and anyone rendering samples, share it.

use super::{FrameLabels, Labels};
use crate::FrameState;
use crate::preset::frame_at;
use crate::scene::CameraPreset;
use rainforge_presets::dataset::{Light, Sample};
use rainforge_presets::weather::{Sky, Weather};

/// The frame state of a sample's clean pair: no rain at all (dry, no
/// particles, no fog from the rain), the same time, camera and cars.
pub fn clean_state(weather: &Weather, state: &FrameState) -> FrameState {
    let mut dry = weather.clone();
    dry.set_constant_rate(0.0);
    dry.overrides = Default::default();
    let mut cs = frame_at(&dry, weather.time, CameraPreset::Driver, state.reflections).state;
    cs.camera = state.camera;
    cs.camera_velocity = state.camera_velocity;
    cs.car_speed_kmh = state.car_speed_kmh;
    cs.exposure = state.exposure;
    cs.effects = false;
    cs.simulation = false;
    cs.labels = false;
    cs
}

/// A file of a sample: its metadata column, its name, its bytes.
pub type SampleFile = (&'static str, String, Vec<u8>);

/// A sample's files, encoded: the rainy frame, its clean pair where given,
/// its wet pair where asked for, and the labels; each on a thread of its
/// own (the encoders are most of a sample's time on the CPU).
pub fn sample_files(
    stem: &str,
    rainy: image::RgbaImage,
    clean: Option<image::RgbaImage>,
    wet: bool,
    frame_labels: &FrameLabels,
    labels: &Labels,
) -> Result<Vec<SampleFile>, String> {
    type Encode<'a> = Box<dyn FnOnce() -> Result<Vec<u8>, String> + Send + 'a>;
    let png = |img: image::DynamicImage| -> Encode { Box::new(move || encode_png(img)) };
    let mut jobs: Vec<(&'static str, String, Encode)> =
        vec![("image_file_name", format!("{stem}.png"), png(rainy.into()))];
    if let Some(c) = clean {
        jobs.push((
            "clean_file_name",
            format!("{stem}_clean.png"),
            png(c.into()),
        ));
    }
    if wet {
        jobs.push((
            "wet_file_name",
            format!("{stem}_wet.png"),
            png(frame_labels.wet.clone().into()),
        ));
    }
    jobs.push((
        "depth_file_name",
        format!("{stem}_depth.png"),
        Box::new(|| encode_png(labels.depth_png().into())),
    ));
    jobs.push((
        "depth_exr",
        format!("{stem}_depth.exr"),
        Box::new(|| {
            labels
                .depth_exr()
                .map_err(|e| format!("encoding the depth: {e}"))
        }),
    ));
    jobs.push((
        "semantic_file_name",
        format!("{stem}_semantic.png"),
        Box::new(|| encode_png(labels.semantic_png().into())),
    ));
    jobs.push((
        "instance_file_name",
        format!("{stem}_instance.png"),
        Box::new(|| encode_png(labels.instance_png().into())),
    ));
    jobs.push((
        "rain_file_name",
        format!("{stem}_rain.png"),
        Box::new(|| encode_png(labels.rain_png().into())),
    ));
    jobs.push((
        "lens_file_name",
        format!("{stem}_lens.png"),
        Box::new(|| encode_png(labels.lens_png().into())),
    ));
    jobs.push((
        "water_png",
        format!("{stem}_water.png"),
        Box::new(|| encode_png(image::DynamicImage::ImageRgb16(labels.water_png()))),
    ));
    std::thread::scope(|scope| {
        let running: Vec<_> = jobs
            .into_iter()
            .map(|(column, name, job)| (column, name, scope.spawn(job)))
            .collect();
        running
            .into_iter()
            .map(|(column, name, h)| {
                let bytes = h.join().map_err(|_| format!("encoding {name} failed"))??;
                Ok((column, name, bytes))
            })
            .collect()
    })
}

/// The files of a sample: their column, suffix and what they hold.
pub const FILE_DOCS: [(&str, &str, &str); 10] = [
    (
        "image_file_name",
        ".png",
        "the rainy frame (sRGB): ImageFolder's file_name, spelled so because with more image columns beside it the datasets loader (5.2) hands a bare file_name to whichever column it reads first",
    ),
    (
        "clean_file_name",
        "_clean.png",
        "the same state with no rain at all: dry, no particles, no fog from the rain (sRGB)",
    ),
    (
        "wet_file_name",
        "_wet.png",
        "the rainy frame without its particles: the wet road, the puddles and the rain's extinction (sRGB)",
    ),
    (
        "depth_file_name",
        "_depth.png",
        "16-bit depth along the view axis x 256 (KITTI); 0 where unknown: the sky, beyond 255.996 m",
    ),
    (
        "depth_exr",
        "_depth.exr",
        "float32 depth along the view axis in metres, one channel Y; +inf for the sky",
    ),
    (
        "semantic_file_name",
        "_semantic.png",
        "8-bit class ids (classes, palette)",
    ),
    (
        "instance_file_name",
        "_instance.png",
        "16-bit car instances (a car's `instance`), 0 elsewhere",
    ),
    (
        "rain_file_name",
        "_rain.png",
        "16-bit opacity of the particles (streaks, splashes, spray) over the pixel x 65535: rainy ~ wet x (1 - a) + their light; the drops on the glass are apart, in _lens.png",
    ),
    (
        "lens_file_name",
        "_lens.png",
        "16-bit opacity of the drops on the glass before the camera (the lens effects: windscreen, lens_drops) over the pixel x 65535; 0 everywhere without them",
    ),
    (
        "water_png",
        "_water.png",
        "16-bit RGB: R wetness x 65535, G standing water in micrometres, B 0 (read it with OpenCV's IMREAD_UNCHANGED or imageio: PIL, and so the datasets loader, reads 16-bit RGB as 8-bit, so it is a path, not an image column)",
    ),
];

/// A file's key in a record's `files`: its column without `_file_name`
/// (`rainy` for the frame's `image_file_name`).
pub fn file_key(column: &str) -> String {
    match column {
        "image_file_name" => "rainy".into(),
        c => c.trim_end_matches("_file_name").to_string(),
    }
}

/// The projected box of `corners` in pixels (x0, y0, x1, y1), clipped to
/// the image, from the corners in front of the camera; none where none
/// is, or the box lies outside the image.
pub fn project_box(vp: glam::Mat4, corners: &[glam::Vec3; 8], w: u32, h: u32) -> Option<[f32; 4]> {
    let mut b = [
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    ];
    for p in corners {
        let c = vp * p.extend(1.0);
        if c.w <= crate::scene::NEAR_M {
            continue;
        }
        let (x, y) = (
            (c.x / c.w * 0.5 + 0.5) * w as f32,
            (0.5 - c.y / c.w * 0.5) * h as f32,
        );
        b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
    }
    let clipped = [
        b[0].max(0.0),
        b[1].max(0.0),
        b[2].min(w as f32),
        b[3].min(h as f32),
    ];
    (clipped[0] < clipped[2] && clipped[1] < clipped[3]).then_some(clipped)
}

/// A PNG of `img`, compressed fast (a dataset writes many).
pub fn encode_png(img: image::DynamicImage) -> Result<Vec<u8>, String> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut bytes = Vec::new();
    let encoder =
        PngEncoder::new_with_quality(&mut bytes, CompressionType::Fast, FilterType::Adaptive);
    img.write_with_encoder(encoder)
        .map_err(|e| format!("encoding an image: {e}"))?;
    Ok(bytes)
}

/// The camera of a frame as a sample's metadata gives it (`camera_pose`):
/// position, target, up, velocity, field of view, the pinhole intrinsics
/// in pixels (y down from the top row), the world-to-camera matrix
/// (looking down -z) and the near and far planes.
pub fn camera_pose(f: &FrameState, w: u32, h: u32) -> serde_json::Value {
    let c = &f.camera;
    let fy = 0.5 * h as f32 / (0.5 * c.fov_y.to_radians()).tan();
    let view = glam::Mat4::look_at_rh(c.position, c.target, c.up);
    let rows: Vec<[f32; 4]> = (0..4).map(|r| view.row(r).to_array()).collect();
    serde_json::json!({
        "position": c.position.to_array(),
        "target": c.target.to_array(),
        "up": c.up.to_array(),
        "velocity": f.camera_velocity.to_array(),
        "fov_y_deg": c.fov_y,
        "intrinsics": {"fx": fy, "fy": fy, "cx": 0.5 * w as f32, "cy": 0.5 * h as f32, "width": w, "height": h},
        "world_to_camera": rows,
        // the planes of crate::scene::{NEAR_M, FAR_M}, as written before
        "near_m": 0.1,
        "far_m": 800.0,
    })
}

/// The weather of sample `s`: its preset's (`preset`) with the sample's
/// rain, time and light.
pub fn weather_of(preset: &Weather, s: &Sample) -> Result<Weather, String> {
    let mut w = preset.clone();
    if let Some(r) = s.rain_rate {
        w.set_constant_rate(r as f32);
    }
    if let Some(t) = s.time_s {
        w.time = t as f32;
    }
    if let Some(f) = s.stopped_for_s
        && w.rain_timeline.is_none()
    {
        w.stopped_after = Some((w.time - f as f32).max(0.0));
    }
    match s.light {
        Light::Preset => {}
        Light::Day => {
            w.sky = Sky::Day;
            w.sun.altitude_deg = w.sun.altitude_deg.max(20.0);
        }
        Light::Overcast => {
            w.sky = Sky::Overcast;
            w.sun.altitude_deg = w.sun.altitude_deg.max(20.0);
        }
        Light::Night => w.sky = Sky::Night,
    }
    let problems = w.check();
    if !problems.is_empty() {
        return Err(format!(
            "sample {}: the weather it draws is invalid: {}",
            s.id,
            problems.join("; ")
        ));
    }
    Ok(w)
}

/// Each car: its id, instance, 3D box (world corners, centre, size,
/// heading), its projected box and the box and count of its pixels.
pub fn cars(
    r: &crate::Renderer,
    state: &FrameState,
    labels: &Labels,
    (w, h): (u32, u32),
) -> Vec<serde_json::Value> {
    let vp = state.camera.view_proj(w as f32 / h as f32);
    let seen: std::collections::BTreeMap<u16, (u64, [u32; 4])> = labels
        .instance_boxes()
        .into_iter()
        .map(|(k, n, b)| (k, (n, b)))
        .collect();
    r.cars_of(state)
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let instance = i as u16 + 1;
            let corners = crate::traffic::box_corners(c);
            let (lo, hi) = crate::traffic::CAR_BOX;
            let projected = project_box(vp, &corners, w, h);
            let visible = seen.get(&instance);
            serde_json::json!({
                "id": c.id,
                "instance": instance,
                "lane": r.lane_of(c.id),
                "speed_kmh": c.speed_kmh,
                "velocity": c.velocity.to_array(),
                "box_3d": {
                    "centre": (c.position + glam::Vec3::Y * 0.5 * (lo[1] + hi[1])).to_array(),
                    "size": [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]],
                    "forward": c.forward.to_array(),
                    "heading_rad": c.forward.x.atan2(c.forward.z),
                    "corners": corners.iter().map(|p| p.to_array()).collect::<Vec<_>>(),
                },
                // all zero where it projects to nothing (behind the
                // camera, or off the image): a column is never null
                "box_2d": projected.unwrap_or([0.0; 4]),
                "visible_pixels": visible.map_or(0, |v| v.0),
                "visible_box_2d": visible.map_or([0; 4], |v| v.1),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_behind_the_camera_projects_to_none() {
        let cam = crate::Camera::preset(CameraPreset::Driver);
        let vp = cam.view_proj(2.0);
        let at = |z: f32| -> [glam::Vec3; 8] {
            std::array::from_fn(|i| {
                glam::Vec3::new(
                    1.0 + (i & 1) as f32,
                    (i >> 1 & 1) as f32,
                    z + (i >> 2) as f32,
                )
            })
        };
        let b = project_box(vp, &at(20.0), 200, 100).unwrap();
        assert!(b[0] >= 0.0 && b[2] <= 200.0 && b[0] < b[2] && b[1] < b[3]);
        assert_eq!(project_box(vp, &at(-20.0), 200, 100), None);
    }
}
