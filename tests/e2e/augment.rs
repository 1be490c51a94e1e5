//! `rainforge augment`: frames of known geometry in CARLA's camera folder
//! layout (what `examples/carla/record.py` writes) come back rainy, with
//! masks that agree with their pixels, and every bad input is refused
//! naming its file and frame.

use crate::cli::run;
use std::path::Path;
use std::sync::OnceLock;

const W: u32 = 160;
const H: u32 = 90;
const FOV: f32 = 90.0;
const CAMERA_M: f32 = 1.6;
/// A wall across the view 4 m ahead, 3 m wide.
const WALL_Z: f32 = 4.0;
const WALL_HALF: f32 = 1.5;
const ROAD_HALF: f32 = 4.0;

/// What a pixel of the known scene shows: (depth m, CARLA tag, colour).
fn scene_at(x: u32, y: u32) -> (f32, u8, [u8; 3]) {
    let f = 0.5 * W as f32 / (0.5 * FOV.to_radians()).tan();
    let dx = (x as f32 + 0.5 - 0.5 * W as f32) / f;
    let dy = -(y as f32 + 0.5 - 0.5 * H as f32) / f;
    let ground = if dy < 0.0 {
        CAMERA_M / -dy
    } else {
        f32::INFINITY
    };
    let wall_y = CAMERA_M + dy * WALL_Z;
    if (dx * WALL_Z).abs() < WALL_HALF && (0.0..=6.0).contains(&wall_y) && WALL_Z < ground {
        (WALL_Z, 3, [150, 120, 100])
    } else if ground < 400.0 {
        if (dx * ground).abs() < ROAD_HALF {
            (ground, 1, [95, 95, 98])
        } else {
            (ground, 2, [130, 128, 125])
        }
    } else {
        (1000.0, 11, [190, 200, 215])
    }
}

/// Writes `frames` frames of the known scene into `dir` in the layout
/// `examples/carla/record.py` writes, and the example's spec beside them.
fn write_frames(dir: &Path, frames: u32) {
    for sub in ["rgb", "depth", "semantic"] {
        std::fs::create_dir_all(dir.join("drive").join(sub)).unwrap();
    }
    for k in 0..frames {
        let mut rgb = image::RgbImage::new(W, H);
        let mut depth = image::RgbImage::new(W, H);
        let mut semantic = image::RgbImage::new(W, H);
        for y in 0..H {
            for x in 0..W {
                let (d, tag, c) = scene_at(x, y);
                rgb.put_pixel(x, y, image::Rgb(c));
                let n = ((d / 1000.0).clamp(0.0, 1.0) as f64 * 16_777_215.0).round() as u32;
                depth.put_pixel(
                    x,
                    y,
                    image::Rgb([(n & 255) as u8, ((n >> 8) & 255) as u8, (n >> 16) as u8]),
                );
                semantic.put_pixel(x, y, image::Rgb([tag, 0, 0]));
            }
        }
        let name = format!("{k:06}.png");
        rgb.save(dir.join("drive/rgb").join(&name)).unwrap();
        depth.save(dir.join("drive/depth").join(&name)).unwrap();
        semantic
            .save(dir.join("drive/semantic").join(&name))
            .unwrap();
    }
    // the spec that examples/carla/ ships beside record.py, which writes
    // this layout
    std::fs::copy(
        crate::root().join("examples/carla/spec.ron"),
        dir.join("spec.ron"),
    )
    .unwrap();
}

/// `rainforge augment DIR/spec.ron --out OUT`.
fn augment_into(dir: &Path, out: &Path) -> crate::cli::Run {
    run(&[
        "augment",
        dir.join("spec.ron").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

/// One folder augmented, shared by the tests that read it.
fn augmented() -> &'static (tempfile::TempDir, String) {
    static A: OnceLock<(tempfile::TempDir, String)> = OnceLock::new();
    A.get_or_init(|| {
        let _ = crate::render::gpu();
        let dir = tempfile::tempdir().unwrap();
        write_frames(dir.path(), 1);
        let out = dir.path().join("out");
        let r = augment_into(dir.path(), &out);
        assert_eq!(r.code, 0, "{}", r.err);
        (dir, r.err)
    })
}

fn luminance(p: &image::Rgba<u8>) -> f32 {
    0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32
}

fn open(path: &Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

fn opacity(path: &Path) -> Vec<f32> {
    image::open(path)
        .unwrap()
        .to_luma16()
        .pixels()
        .map(|p| p[0] as f32 / 65535.0)
        .collect()
}

#[test]
fn augment_wets_the_road_and_leaves_the_rest() {
    let (dir, _) = augmented();
    let frames = dir.path().join("out/frames");
    let before = open(&dir.path().join("drive/rgb/000000.png"));
    let wet = open(&frames.join("000000_wet.png"));
    let (mut road, mut road_wet, mut n) = (0.0, 0.0, 0);
    let mut wall_change: f32 = 0.0;
    for y in 0..H {
        for x in 0..W {
            let (d, tag, _) = scene_at(x, y);
            let (a, b) = (
                luminance(before.get_pixel(x, y)),
                luminance(wet.get_pixel(x, y)),
            );
            if tag == 1 && d < 12.0 {
                road += a;
                road_wet += b;
                n += 1;
            }
            if tag == 3 {
                wall_change = wall_change.max((a - b).abs());
            }
        }
    }
    let (road, road_wet) = (road / n as f32, road_wet / n as f32);
    assert!(
        road_wet < 0.9 * road,
        "the near road: {road:.1} dry, {road_wet:.1} wet"
    );
    // the wall is no road: only 4 m of the rain's haze lies over it
    assert!(
        wall_change <= 3.0,
        "the wall changed by {wall_change} levels"
    );
    let water = image::open(frames.join("000000_water.png"))
        .unwrap()
        .to_rgb16();
    let wet_road = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .filter(|&(x, y)| scene_at(x, y).1 == 1)
        .filter(|&(x, y)| water.get_pixel(x, y)[0] > 30000)
        .count();
    assert!(wet_road as f32 > 0.8 * n as f32, "the road's wetness label");
    assert!(water.get_pixel(W / 2, 2)[0] == 0, "the sky is not wet");
}

#[test]
fn augment_rain_stops_at_the_depth_and_its_mask_is_what_changed() {
    let (dir, _) = augmented();
    let frames = dir.path().join("out/frames");
    let rainy = open(&frames.join("000000.png"));
    let wet = open(&frames.join("000000_wet.png"));
    let rain = opacity(&frames.join("000000_rain.png"));
    let lens = opacity(&frames.join("000000_lens.png"));
    // every pixel the effects changed is one the masks cover
    let (mut changed, mut covered) = (0, 0);
    for (i, (a, b)) in rainy.pixels().zip(wet.pixels()).enumerate() {
        if (luminance(a) - luminance(b)).abs() > 2.0 {
            changed += 1;
            if rain[i] > 0.002 || lens[i] > 0.002 {
                covered += 1;
            }
        }
    }
    assert!(changed > 50, "the rain changed {changed} pixels");
    assert!(
        covered as f32 >= 0.98 * changed as f32,
        "{covered} of {changed} changed pixels masked"
    );
    // below the horizon, at the wall's rows: the wall (4 m) against the
    // ground beside it (farther, with its splashes)
    let (mut wall, mut wall_n, mut ground, mut ground_n) = (0.0, 0, 0.0, 0);
    let top = H / 2 + 2;
    for y in top..H {
        for x in 0..W {
            let (_, tag, _) = scene_at(x, y);
            let wall_row = (0..W).any(|x| scene_at(x, y).1 == 3);
            if !wall_row {
                continue;
            }
            let o = rain[(y * W + x) as usize];
            match tag {
                3 => {
                    wall += o;
                    wall_n += 1;
                }
                1 | 2 => {
                    ground += o;
                    ground_n += 1;
                }
                _ => {}
            }
        }
    }
    let (wall, ground) = (wall / wall_n as f32, ground / ground_n as f32);
    assert!(ground > 0.0, "rain over the ground");
    assert!(
        wall < 0.6 * ground,
        "rain opacity over the wall {wall}, the ground beside it {ground}"
    );
}

#[test]
fn augment_writes_a_dataset_row_and_resumes() {
    let (dir, err) = augmented();
    assert!(err.contains("augmented 1 frame(s)"), "{err}");
    let out = dir.path().join("out");
    let rows: Vec<serde_json::Value> = std::fs::read_to_string(out.join("frames/metadata.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 1);
    let row = &rows[0];
    assert_eq!(row["frame"], "000000");
    assert!(row["weather"]["rain_rate_mm_h"].as_f64().unwrap() > 1.0);
    assert!(row["effects"]["rain"]["live"].as_u64().unwrap() > 0);
    assert!(
        (row["camera_height_m"].as_f64().unwrap() - CAMERA_M as f64).abs() < 0.05,
        "{}",
        row["camera_height_m"]
    );
    for f in row["files"].as_object().unwrap().values() {
        assert!(
            out.join("frames")
                .join(f["path"].as_str().unwrap())
                .is_file()
        );
    }
    // a second run finds it complete
    let spec = dir.path().join("spec.ron");
    let r = run(&[
        "augment",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(
        r.err.contains("augmented 0 frame(s)") && r.err.contains("1 already complete"),
        "{}",
        r.err
    );
}

/// Runs augment on a folder of 2 frames in which `spoil` broke frame 1.
fn refused(spoil: impl FnOnce(&Path)) -> (crate::cli::Run, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    write_frames(dir.path(), 2);
    spoil(&dir.path().join("drive"));
    let out = dir.path().join("out");
    let r = augment_into(dir.path(), &out);
    // nothing of frame 1, and frame 0 as it should be
    assert!(!out.join("frames/000001.png").exists(), "frame 1 written");
    assert!(
        out.join("frames/000000.png").exists(),
        "frame 0 not written"
    );
    let kept = dir.keep();
    (r, kept)
}

#[test]
fn augment_refuses_bad_frames_naming_the_file_and_frame() {
    let (r, dir) = refused(|d| std::fs::remove_file(d.join("depth/000001.png")).unwrap());
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("depth") && r.err.contains("frame 000001") && r.err.contains("no depth"),
        "{}",
        r.err
    );
    let _ = std::fs::remove_dir_all(dir);

    let (r, dir) = refused(|d| {
        image::RgbImage::new(10, 10)
            .save(d.join("depth/000001.png"))
            .unwrap()
    });
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("depth/000001.png") && r.err.contains("10x10"),
        "{}",
        r.err
    );
    let _ = std::fs::remove_dir_all(dir);

    // a 16-bit grey depth where CARLA's encoding is 8-bit RGB
    let (r, dir) = refused(|d| {
        image::ImageBuffer::<image::Luma<u16>, _>::new(W, H)
            .save(d.join("depth/000001.png"))
            .unwrap()
    });
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("depth/000001.png") && r.err.contains("CARLA's depth"),
        "{}",
        r.err
    );
    let _ = std::fs::remove_dir_all(dir);

    let (r, dir) = refused(|d| {
        let mut s = image::RgbImage::new(W, H);
        s.put_pixel(3, 4, image::Rgb([200, 0, 0]));
        s.save(d.join("semantic/000001.png")).unwrap();
    });
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("semantic/000001.png")
            && r.err.contains("class id 200")
            && r.err.contains("(3, 4)"),
        "{}",
        r.err
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn augment_reads_kitti_and_exr_depth() {
    use rainforge_presets::augment::{AugmentSpec, DepthEncoding};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for sub in ["rgb", "depth"] {
        std::fs::create_dir_all(d.join(sub)).unwrap();
    }
    image::RgbImage::new(4, 2)
        .save(d.join("rgb/a.png"))
        .unwrap();
    let kitti = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(4, 2, |x, _| {
        image::Luma([(x * 256 + 128) as u16])
    });
    kitti.save(d.join("depth/a.png")).unwrap();
    let mut spec = AugmentSpec::from_ron(
        r#"(format_version: 1, preset: "heavy-rain", frames: ".", depth: (folder: "depth", encoding: Kitti), intrinsics: Fov(90.0))"#,
    )
    .unwrap();
    let files = rainforge_runtime::augment::input::list(d, &spec).unwrap();
    let f = rainforge_runtime::augment::input::read(&files[0], &spec).unwrap();
    assert_eq!(f.depth_m[..4], [0.5, 1.5, 2.5, 3.5]);
    // the same metres in an EXR
    std::fs::remove_file(d.join("depth/a.png")).unwrap();
    let exr = rainforge_runtime::dataset::depth_exr(4, 2, &f.depth_m).unwrap();
    std::fs::write(d.join("depth/a.exr"), exr).unwrap();
    spec.depth.encoding = DepthEncoding::Exr;
    let files = rainforge_runtime::augment::input::list(d, &spec).unwrap();
    let g = rainforge_runtime::augment::input::read(&files[0], &spec).unwrap();
    assert_eq!(g.depth_m, f.depth_m);
}

#[test]
fn augment_moves_the_rain_on_through_a_sequence_with_poses() {
    let _ = crate::render::gpu();
    let dir = tempfile::tempdir().unwrap();
    write_frames(dir.path(), 3);
    // the camera moving on 1 m a frame at 10 frames a second: 10 m/s, in
    // rainforge's world, looking along +z (its -z turned about y)
    let mut poses = String::new();
    for k in 0..3 {
        let m = glam::Mat4::from_translation(glam::Vec3::new(0.0, CAMERA_M, k as f32))
            * glam::Mat4::from_rotation_y(std::f32::consts::PI);
        poses +=
            &serde_json::json!({"frame": format!("{k:06}"), "camera_to_world": m.to_cols_array()})
                .to_string();
        poses.push('\n');
    }
    std::fs::write(dir.path().join("drive/poses.jsonl"), poses).unwrap();
    let spec = std::fs::read_to_string(dir.path().join("spec.ron")).unwrap();
    let spec = spec.replace(
        "seed: 1,",
        "seed: 1,\n    poses: Some(\"poses.jsonl\"),\n    fps: 10.0,",
    );
    std::fs::write(dir.path().join("spec.ron"), spec).unwrap();
    let out = dir.path().join("out");
    let r = augment_into(dir.path(), &out);
    assert_eq!(r.code, 0, "{}", r.err);
    let rows: Vec<serde_json::Value> = std::fs::read_to_string(out.join("frames/metadata.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 3);
    let follows: Vec<bool> = rows
        .iter()
        .map(|r| r["follows"].as_bool().unwrap())
        .collect();
    assert_eq!(
        follows,
        [false, true, true],
        "the rain moves on from frame to frame"
    );
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(
            row["camera_position"][2].as_f64().unwrap(),
            k as f64,
            "frame {k}'s pose"
        );
        // a tenth of a second apart
        let t = row["weather"]["time_s"].as_f64().unwrap();
        let t0 = rows[0]["weather"]["time_s"].as_f64().unwrap();
        assert!((t - t0 - 0.1 * k as f64).abs() < 1e-3, "frame {k} at {t}");
    }
    // the same drops a tenth of a second on: another image, as much rain
    let rain = |k: usize| opacity(&out.join(format!("frames/{k:06}_rain.png")));
    let (a, b) = (rain(1), rain(2));
    let differ = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| (*x - *y).abs() > 0.002)
        .count();
    assert!(differ > 50, "the rain moved: {differ} pixels");
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    assert!(
        (mean(&a) - mean(&b)).abs() < 0.5 * mean(&a),
        "{} {}",
        mean(&a),
        mean(&b)
    );
}
