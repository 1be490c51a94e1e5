//! `rainforge dataset`: labels that agree with the geometry and the pixels,
//! shards that add up to the whole run, a killed run that resumes to the
//! same files, and the bad input it refuses.

use crate::cli::run;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const SKY: u8 = 8;
const ROAD: u8 = 1;
const PUDDLE: u8 = 9;
const CAR: u8 = 6;
const PAVEMENT: u8 = 3;
const KERB: u8 = 4;

/// Writes a spec of `fields` (RON fields after the version) to `dir`.
fn spec(dir: &Path, name: &str, fields: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, format!("(format_version: 1, {fields})")).unwrap();
    p
}

fn gray16(p: &Path) -> image::ImageBuffer<image::Luma<u16>, Vec<u16>> {
    image::open(p).unwrap().to_luma16()
}

/// `rainforge dataset SPEC --out OUT` with `extra` flags, in-process.
fn dataset(spec: &Path, out: &Path, extra: &[&str]) -> crate::cli::Run {
    let mut args = vec![
        "dataset",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// Every file under `dir` (relative path to bytes).
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// The one channel (Y) of a depth EXR, row by row.
fn depth_exr(p: &Path) -> Vec<f32> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .specific_channels()
        .required("Y")
        .collect_pixels(
            |size, _| (size.width(), vec![0.0f32; size.width() * size.height()]),
            |v: &mut (usize, Vec<f32>), pos, (y,): (f32,)| v.1[pos.y() * v.0 + pos.x()] = y,
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(p)
        .unwrap();
    image.layer_data.channel_data.pixels.1
}

/// The metadata rows of a split.
fn rows(dir: &Path, split: &str) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join(split).join("metadata.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// The camera of a metadata row: position, and the ray through pixel
/// (x, y)'s centre with the view axis.
struct Cam {
    pos: glam::Vec3,
    fwd: glam::Vec3,
    right: glam::Vec3,
    up: glam::Vec3,
    tan: f32,
    w: u32,
    h: u32,
}

impl Cam {
    fn of(row: &serde_json::Value) -> Cam {
        let p = &row["camera_pose"];
        let v = |k: &str| {
            let a = p[k].as_array().unwrap();
            glam::Vec3::new(
                a[0].as_f64().unwrap() as f32,
                a[1].as_f64().unwrap() as f32,
                a[2].as_f64().unwrap() as f32,
            )
        };
        let pos = v("position");
        let fwd = (v("target") - pos).normalize();
        let right = fwd.cross(v("up")).normalize();
        let up = right.cross(fwd);
        let k = &p["intrinsics"];
        Cam {
            pos,
            fwd,
            right,
            up,
            tan: (p["fov_y_deg"].as_f64().unwrap() as f32).to_radians() * 0.5,
            w: k["width"].as_u64().unwrap() as u32,
            h: k["height"].as_u64().unwrap() as u32,
        }
    }

    fn ray(&self, x: u32, y: u32) -> glam::Vec3 {
        let t = self.tan.tan();
        let aspect = self.w as f32 / self.h as f32;
        let sx = ((x as f32 + 0.5) / self.w as f32 * 2.0 - 1.0) * t * aspect;
        let sy = (1.0 - (y as f32 + 0.5) / self.h as f32 * 2.0) * t;
        (self.fwd + self.right * sx + self.up * sy).normalize()
    }

    /// Where the ray through (x, y) meets the road plane, and the depth
    /// along the view axis there.
    fn on_ground(&self, x: u32, y: u32) -> Option<(glam::Vec3, f32)> {
        let d = self.ray(x, y);
        (d.y < -1e-4).then(|| {
            let t = -self.pos.y / d.y;
            (self.pos + d * t, t * d.dot(self.fwd))
        })
    }
}

#[test]
fn labels_agree_with_the_geometry_and_the_rain_with_the_pairs() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(
        dir.path(),
        "rain.ron",
        r#"presets: ["heavy-rain"], rain_rate: Fixed(25.0), time_s: Fixed(1500.0), light: [Day],
        cameras: ["driver"], cars: Fixed(6.0), size: (192, 108), samples: 1,
        splits: [(name: "train", fraction: 1.0)]"#,
    );
    let out = dir.path().join("ds");
    let r = dataset(&s, &out, &[]);
    assert_eq!(r.code, 0, "{}", r.err);
    let row = &rows(&out, "train")[0];
    let file = |col: &str| out.join("train").join(row[col].as_str().unwrap());
    let sem = image::open(file("semantic_file_name")).unwrap().to_luma8();
    let depth = gray16(&file("depth_file_name"));
    let exr = depth_exr(&out.join("train").join(row["depth_exr"].as_str().unwrap()));
    let inst = gray16(&file("instance_file_name"));
    let rain = gray16(&file("rain_file_name"));
    let cam = Cam::of(row);
    let (w, h) = (cam.w, cam.h);
    assert_eq!(sem.dimensions(), (w, h));

    // road pixels lie on the road, at the depth its plane gives
    let half = rainforge_runtime::scene::ROAD_WIDTH / 2.0;
    let (mut road, mut checked, mut off_axis) = (0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let c = sem.get_pixel(x, y)[0];
            let ground = cam.on_ground(x, y);
            if c == ROAD {
                road += 1;
                let (p, z) =
                    ground.unwrap_or_else(|| panic!("road at ({x}, {y}) above the horizon"));
                assert!(
                    p.x.abs() <= half + 0.05,
                    "road at ({x}, {y}) is at x {}",
                    p.x
                );
                let png = depth.get_pixel(x, y)[0] as f32 / 256.0;
                let metres = exr[(y * w + x) as usize];
                // depth along the view axis, not along the ray: off the
                // axis the two differ by a quarter at this view's corners
                // (a 32-bit depth buffer holds it to 1e-4 here)
                assert!(
                    (metres / z - 1.0).abs() < 2e-3,
                    "({x}, {y}): {metres} m, the plane {z} m"
                );
                if z < 250.0 {
                    assert!(
                        (png - z).abs() <= 1.0 / 256.0 + 2e-3 * z,
                        "({x}, {y}): png {png} m, the plane {z} m"
                    );
                }
                if cam.ray(x, y).dot(cam.fwd) < 0.95 {
                    off_axis += 1;
                }
                checked += 1;
            }
            // and where the plane is the road's middle, near, the road (or
            // what stands or falls on it) is what the pixel shows
            if let Some((p, z)) = ground
                && p.x.abs() < half - 0.3
                && z < 40.0
            {
                assert!(
                    matches!(c, ROAD | PUDDLE | CAR | 2 | 10 | 11 | 12),
                    "({x}, {y}) shows class {c} where the road is"
                );
            }
            if c == SKY {
                assert_eq!(depth.get_pixel(x, y)[0], 0);
                assert!(exr[(y * w + x) as usize].is_infinite());
            }
        }
    }
    assert!(road > (w * h / 20) as usize, "{road} road pixels");
    assert!(checked > 0);
    assert!(off_axis > 50, "{off_axis} road pixels off the axis");

    // kerb pixels lie on a kerb (its top, or its face towards the road),
    // pavement pixels on the pavements' top beyond the kerbs, each at the
    // depth its plane gives
    use rainforge_runtime::scene::{KERB_HEIGHT, KERB_WIDTH};
    let kerb_out = half + KERB_WIDTH;
    let at_height = |x: u32, y: u32, height: f32| {
        let d = cam.ray(x, y);
        (d.y < -1e-4).then(|| {
            let t = (height - cam.pos.y) / d.y;
            (cam.pos + d * t, t * d.dot(cam.fwd))
        })
    };
    let (mut kerbs, mut pavements) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let c = sem.get_pixel(x, y)[0];
            let metres = exr[(y * w + x) as usize];
            if c == KERB {
                kerbs += 1;
                let d = cam.ray(x, y);
                let top = at_height(x, y, KERB_HEIGHT)
                    .filter(|(p, _)| (half..=kerb_out).contains(&p.x.abs()));
                // the face at |x| = half, seen from the road
                let face = (d.x.abs() > 1e-4)
                    .then(|| {
                        let t = (half * d.x.signum() - cam.pos.x) / d.x;
                        (cam.pos + d * t, t * d.dot(cam.fwd))
                    })
                    .filter(|(p, z)| *z > 0.0 && p.y > -0.05 && p.y <= KERB_HEIGHT);
                // what the ray meets first
                let hit = match (top, face) {
                    (Some(a), Some(b)) => {
                        if a.1 < b.1 {
                            a
                        } else {
                            b
                        }
                    }
                    (a, b) => a
                        .or(b)
                        .unwrap_or_else(|| panic!("kerb at ({x}, {y}) where no kerb is")),
                };
                assert!(
                    (metres / hit.1 - 1.0).abs() < 0.01,
                    "kerb at ({x}, {y}): {metres} m, the kerb {} m",
                    hit.1
                );
            }
            if c == PAVEMENT {
                pavements += 1;
                let (p, z) = at_height(x, y, KERB_HEIGHT - 0.01)
                    .unwrap_or_else(|| panic!("pavement at ({x}, {y}) above the horizon"));
                assert!(
                    p.x.abs() >= kerb_out - 0.05,
                    "pavement at ({x}, {y}) is at x {}",
                    p.x
                );
                assert!(
                    (metres / z - 1.0).abs() < 0.01,
                    "pavement at ({x}, {y}): {metres} m, its plane {z} m"
                );
            }
            // a puddle beyond the road is on a pavement, at its height
            if c == PUDDLE
                && let Some((p, z)) = at_height(x, y, KERB_HEIGHT - 0.01)
                && p.x.abs() >= kerb_out
                && (metres / z - 1.0).abs() < 0.01
            {
                pavements += 1;
            }
        }
    }
    assert!(
        kerbs > 20 && pavements > 100,
        "{kerbs} kerb, {pavements} pavement (or pavement puddle) pixels"
    );

    // each car's pixels lie inside its projected box, in front of its box
    let cars = row["cars"].as_array().unwrap();
    let mut seen = 0;
    for c in cars {
        let k = c["instance"].as_u64().unwrap() as u16;
        let pixels: Vec<(u32, u32)> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| inst.get_pixel(x, y)[0] == k)
            .collect();
        assert_eq!(pixels.len() as u64, c["visible_pixels"].as_u64().unwrap());
        if pixels.is_empty() {
            continue;
        }
        seen += 1;
        let b: Vec<f32> = c["box_2d"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() as f32)
            .collect();
        for &(x, y) in &pixels {
            assert!(
                x as f32 >= b[0] - 1.0
                    && x as f32 <= b[2] + 1.0
                    && y as f32 >= b[1] - 1.0
                    && y as f32 <= b[3] + 1.0,
                "car {k}'s pixel ({x}, {y}) outside its box {b:?}"
            );
            assert_eq!(
                sem.get_pixel(x, y)[0] == CAR || sem.get_pixel(x, y)[0] >= 10,
                true
            );
        }
        // the box is filled where nothing stands before the car
        let area = (b[2] - b[0]) * (b[3] - b[1]);
        if area > 30.0 {
            assert!(
                pixels.len() as f32 > 0.3 * area,
                "car {k}: {} pixels in a box of {area}",
                pixels.len()
            );
        }
        let centre: Vec<f32> = c["box_3d"]["centre"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() as f32)
            .collect();
        let along = (glam::Vec3::new(centre[0], centre[1], centre[2]) - cam.pos).dot(cam.fwd);
        for &(x, y) in &pixels {
            let m = exr[(y * w + x) as usize];
            assert!(
                (m - along).abs() < 3.0,
                "car {k}: depth {m} m, its centre {along} m"
            );
        }
    }
    assert!(seen >= 1, "no car seen");

    // the rain: where the frame differs from its wet pair, the particles are
    let rainy = image::open(file("image_file_name")).unwrap().to_rgb8();
    let wet = image::open(file("wet_file_name")).unwrap().to_rgb8();
    let clean = image::open(file("clean_file_name")).unwrap().to_rgb8();
    let mut differs = 0;
    for (x, y, p) in rainy.enumerate_pixels() {
        let q = wet.get_pixel(x, y);
        let d = (0..3)
            .map(|i| (p[i] as i32 - q[i] as i32).abs())
            .max()
            .unwrap();
        if d > 1 {
            differs += 1;
            assert!(
                rain.get_pixel(x, y)[0] > 0,
                "({x}, {y}) differs by {d} with no rain over it"
            );
        }
    }
    assert!(differs > 50, "{differs} pixels of rain in the air");
    assert!(rain.pixels().filter(|p| p[0] > 0).count() >= differs);
    // the road looks otherwise in the rain than in its clean pair (which has
    // the dry weather's own sky: whether the sun's shadows make the clean
    // road darker than the wet one mirroring an overcast sky depends on the
    // sun, so only the difference is certain)
    let luma = |img: &image::RgbImage| {
        let (mut sum, mut n) = (0.0, 0);
        for (x, y, p) in img.enumerate_pixels() {
            if sem.get_pixel(x, y)[0] == ROAD {
                sum += p.0.iter().map(|&v| v as f64).sum::<f64>();
                n += 1;
            }
        }
        sum / n as f64
    };
    assert!(
        (luma(&wet) - luma(&clean)).abs() > 3.0,
        "wet {} clean {}",
        luma(&wet),
        luma(&clean)
    );
    // water is wet where it rained
    let water = image::open(out.join("train").join(row["water_png"].as_str().unwrap()))
        .unwrap()
        .to_rgb16();
    let wet_road = water
        .enumerate_pixels()
        .filter(|(x, y, _)| sem.get_pixel(*x, *y)[0] == ROAD)
        .all(|(_, _, p)| p[0] > 30000);
    assert!(wet_road, "a road after 25 minutes of heavy rain is wet");
    assert!(row["effects"]["rain"]["live"].as_u64().unwrap() > 0);
}

/// The files of a finished dataset, but the dataset.json (it names the
/// spec file).
fn dataset_files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut t = tree(dir);
    t.remove(Path::new("dataset.json"));
    t
}

#[test]
fn shards_in_parallel_equal_the_whole_run_and_a_killed_run_resumes_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(
        dir.path(),
        "dry_wet.ron",
        r#"presets: ["dry-asphalt", "wet-asphalt"], light: [Day, Night],
        cameras: ["driver", "roadside"], cars: List([3.0, 5.0]), seed: 5, size: (96, 54),
        samples: 9, splits: [(name: "train", fraction: 0.5), (name: "test", fraction: 0.5)]"#,
    );
    let s = s.to_str().unwrap();
    let whole = dir.path().join("whole");
    let r = run(&["dataset", s, "--out", whole.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.err);
    let reference = dataset_files(&whole);
    let presets: Vec<String> = ["train", "test"]
        .iter()
        .flat_map(|sp| rows(&whole, sp))
        .map(|r| r["preset"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(presets.len(), 9);
    assert!(
        presets.iter().any(|p| p == "dry-asphalt") && presets.iter().any(|p| p == "wet-asphalt")
    );

    // the water map is 0 on a dry preset, and not on a wet one
    for split in ["train", "test"] {
        for row in rows(&whole, split) {
            let water = image::open(whole.join(split).join(row["water_png"].as_str().unwrap()))
                .unwrap()
                .to_rgb16();
            let most = water.pixels().map(|p| p[0].max(p[1])).max().unwrap();
            if row["preset"] == "dry-asphalt" {
                assert_eq!(most, 0, "sample {}: a dry road holds water", row["id"]);
            } else {
                assert!(most > 0, "sample {}: a wet road holds none", row["id"]);
            }
        }
    }

    // three shards as parallel processes, then merged
    let sharded = dir.path().join("sharded");
    let children: Vec<_> = (0..3)
        .map(|k| {
            let shard = format!("{k}/3");
            crate::render::child_command(&[
                "dataset",
                s,
                "--out",
                sharded.to_str().unwrap(),
                "--shard",
                &shard,
                "--log-json",
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("(from --shard)"), "{err}");
    }
    let r = run(&["dataset", "merge", sharded.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.err);
    let got = dataset_files(&sharded);
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        reference.keys().collect::<Vec<_>>()
    );
    for (k, v) in &reference {
        assert!(
            got[k] == *v,
            "{} differs between the shards and the whole run",
            k.display()
        );
    }

    // a run killed with kill -9 and run again ends as the whole run did
    let killed = dir.path().join("killed");
    let mut child = crate::render::child_command(&[
        "dataset",
        s,
        "--out",
        killed.to_str().unwrap(),
        "--log-json",
    ])
    .stdout(std::process::Stdio::null())
    .stderr(std::process::Stdio::null())
    .spawn()
    .unwrap();
    let records = killed.join(".rainforge/records");
    // the records written (not a record being written: its temporary file,
    // `.NNNNNN.json.PID.tmp`, is in the same folder until it is renamed)
    let count = || {
        std::fs::read_dir(&records)
            .map(|d| {
                d.filter(|e| {
                    e.as_ref()
                        .is_ok_and(|e| !e.file_name().to_string_lossy().starts_with('.'))
                })
                .count()
            })
            .unwrap_or(0)
    };
    let start = std::time::Instant::now();
    while count() < 2 && start.elapsed().as_secs() < 300 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // kill -9
    child.kill().unwrap();
    child.wait().unwrap();
    let done = count();
    assert!(
        (2..9).contains(&done),
        "{done} samples were done when it was killed"
    );
    let r = run(&[
        "dataset",
        s,
        "--out",
        killed.to_str().unwrap(),
        "--log-json",
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    // its log: one JSON object a sample it rendered, and nothing else
    let log = r.stdout();
    assert_eq!(log.lines().count(), 9 - done, "{log}");
    assert!(
        log.lines()
            .all(|l| serde_json::from_str::<serde_json::Value>(l).is_ok()),
        "{log}"
    );
    assert!(
        r.err.contains(&format!("({done} already complete)")),
        "{}",
        r.err
    );
    let got = dataset_files(&killed);
    let stray: Vec<_> = got.keys().filter(|k| !reference.contains_key(*k)).collect();
    assert!(stray.is_empty(), "left behind: {stray:?}");
    for (k, v) in &reference {
        assert!(
            got.get(k) == Some(v),
            "{} differs after the resumed run",
            k.display()
        );
    }

    // --verify finds what changed and what is missing
    let r = run(&["dataset", s, "--out", killed.to_str().unwrap(), "--verify"]);
    assert_eq!(r.code, 0, "{}", r.err);
    let row = &rows(&killed, "train")[0];
    let changed = killed
        .join("train")
        .join(row["semantic_file_name"].as_str().unwrap());
    let mut bytes = std::fs::read(&changed).unwrap();
    let last = bytes.len() - 20;
    bytes[last] ^= 0xff;
    std::fs::write(&changed, bytes).unwrap();
    let gone = killed
        .join("train")
        .join(row["depth_exr"].as_str().unwrap());
    std::fs::remove_file(&gone).unwrap();
    let r = run(&["dataset", s, "--out", killed.to_str().unwrap(), "--verify"]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(
        r.err.contains(&format!("{}: changed", changed.display())),
        "{}",
        r.err
    );
    assert!(
        r.err.contains(&format!("{}: missing", gone.display())),
        "{}",
        r.err
    );
    // and a rerun redoes that sample
    let r = run(&["dataset", s, "--out", killed.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(r.err.contains("rendered 1 sample(s)"), "{}", r.err);
}

#[test]
fn bad_dataset_input_is_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let ok = r#"presets: ["dry-asphalt"], size: (64, 36), samples: 2, splits: [(name: "train", fraction: 1.0)]"#;
    let out = dir.path().join("ds");
    let out_s = out.to_str().unwrap();
    for (change, to, needle) in [
        (
            r#"["dry-asphalt"]"#,
            r#"["dry-asphalt", "no-such-preset"]"#,
            "presets[1]: unknown preset \"no-such-preset\"",
        ),
        (
            "samples: 2",
            "samples: 2, rain_rate: Uniform(min: -1.0, max: 5.0)",
            "rain_rate:",
        ),
        (
            "samples: 2",
            "samples: 2, rain_rate: Fixed(250.0)",
            "rain_rate: 250 is outside 0 to 200",
        ),
        ("(64, 36)", "(0, 36)", "size: 0x36"),
        (
            "fraction: 1.0",
            "fraction: 0.7",
            "splits: the fractions sum to 0.7",
        ),
        ("samples: 2", "samples: 2, colour: 3", "colour"),
        (
            "samples: 2",
            r#"samples: 2, cameras: ["driver", "nosuch"]"#,
            "cameras[1]: unknown camera \"nosuch\"",
        ),
    ] {
        let text = ok.replace(change, to);
        assert_ne!(text, ok);
        let s = spec(dir.path(), "bad.ron", &text);
        let r = run(&["dataset", s.to_str().unwrap(), "--out", out_s]);
        assert_eq!(r.code, 1, "{to}: {}", r.err);
        assert!(
            r.err.contains(needle) && r.err.contains("bad.ron"),
            "{to}: {needle:?} not in {}",
            r.err
        );
        assert!(!out.exists(), "{to}: the folder was made");
    }
    let s = spec(dir.path(), "ok.ron", ok);
    let s = s.to_str().unwrap();
    let r = run(&["dataset", s, "--out", out_s, "--size", "0x5"]);
    assert_eq!(r.code, 2, "{}", r.err);
    let r = run(&["dataset", s, "--out", out_s, "--shard", "3/3"]);
    assert_eq!(r.code, 2, "{}", r.err);
    // a folder of another spec is refused, and replaced with --force
    let r = run(&["dataset", s, "--out", out_s]);
    assert_eq!(r.code, 0, "{}", r.err);
    let other = spec(dir.path(), "other.ron", &ok.replace("(64, 36)", "(48, 27)"));
    let other = other.to_str().unwrap();
    let r = run(&["dataset", other, "--out", out_s]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(
        r.err.contains("holds a dataset of another spec") && r.err.contains("ok.ron"),
        "{}",
        r.err
    );
    let r = run(&["dataset", other, "--out", out_s, "--force"]);
    assert_eq!(r.code, 0, "{}", r.err);
    let row = &rows(&out, "train")[0];
    assert_eq!(row["size"], serde_json::json!([48, 27]));
    // a rerun at another size names the field that differs, not the file
    let r = run(&["dataset", other, "--out", out_s, "--size", "64x36"]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(
        r.err
            .contains("they differ in size: [64,36] here, [48,27] there"),
        "{}",
        r.err
    );
    // a merge names the samples that are missing, and leaves the index a
    // user had as it was
    let index = std::fs::read(out.join("train/metadata.jsonl")).unwrap();
    std::fs::remove_file(out.join(".rainforge/records/000001.json")).unwrap();
    let r = run(&["dataset", "merge", out_s]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(r.err.contains("1 sample(s) missing: 1"), "{}", r.err);
    assert_eq!(
        std::fs::read(out.join("train/metadata.jsonl")).unwrap(),
        index,
        "a merge that failed rewrote the index"
    );
    assert_eq!(rows(&out, "train").len(), 2);

    // a full disk: the sample in flight is removed, the run exits 2 naming
    // the file (a file-size limit makes the writes fail as a full disk does)
    let full = dir.path().join("full");
    // a depth EXR of 96 kB, beyond the limit of 40 blocks
    let big = spec(dir.path(), "big.ron", &ok.replace("(64, 36)", "(200, 120)"));
    let args = [
        "dataset",
        big.to_str().unwrap(),
        "--out",
        full.to_str().unwrap(),
    ];
    let mut cmd = crate::render::child_command(&args);
    let exe = std::env::current_exe().unwrap();
    let mut sh = std::process::Command::new("sh");
    sh.arg("-c")
        .arg("ulimit -f 40; trap '' XFSZ; exec \"$0\" \"$@\"")
        .arg(exe)
        .args(cmd.get_args())
        .envs(cmd.get_envs().filter_map(|(k, v)| v.map(|v| (k, v))));
    let _ = &mut cmd;
    let o = sh.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cannot write") && err.contains(full.to_str().unwrap()),
        "{err}"
    );
    let left: Vec<_> = tree(&full)
        .into_keys()
        .filter(|k| k != Path::new("dataset.json"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn a_spec_draws_on_a_scene_of_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("street.glb");
    let r = run(&["scene", "export", "--out", glb.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.err);
    let s = spec(
        dir.path(),
        "on_glb.ron",
        r#"presets: ["dry-asphalt"], scene: Some("street.glb"), cameras: ["driver"], cars: Fixed(4.0),
        size: (96, 54), samples: 1, splits: [(name: "train", fraction: 1.0)]"#,
    );
    let out = dir.path().join("ds");
    let r = dataset(&s, &out, &[]);
    assert_eq!(r.code, 0, "{}", r.err);
    let row = &rows(&out, "train")[0];
    assert!(
        row["scene"].as_str().unwrap().ends_with("street.glb"),
        "{}",
        row["scene"]
    );
    // the exported street's surfaces keep their classes
    let sem = image::open(
        out.join("train")
            .join(row["semantic_file_name"].as_str().unwrap()),
    )
    .unwrap()
    .to_luma8();
    let count = |c: u8| sem.pixels().filter(|p| p[0] == c).count();
    assert!(
        count(ROAD) > 500 && count(5) > 500 && count(SKY) > 50,
        "road {} building {} sky {}",
        count(ROAD),
        count(5),
        count(SKY)
    );
    assert_eq!(row["cars"].as_array().unwrap().len(), 4);
    // a scene that is not there is refused naming the flag
    let r = run(&[
        "dataset",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--scene",
        "/no/such.glb",
    ]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(
        r.err.contains("--scene: /no/such.glb does not exist"),
        "{}",
        r.err
    );
}

#[test]
fn the_lens_mask_is_where_the_drops_on_the_glass_change_the_frame() {
    let dir = tempfile::tempdir().unwrap();
    // the windscreen preset, and the same without its windscreen
    let text = std::fs::read_to_string(crate::root().join("examples/presets/windscreen_night.ron"))
        .unwrap();
    let block = "        (\n            effect: \"windscreen\",\n        ),\n";
    assert!(text.contains(block));
    std::fs::write(dir.path().join("glass.ron"), &text).unwrap();
    std::fs::write(dir.path().join("bare.ron"), text.replace(block, "")).unwrap();
    let fields = |preset: &str| {
        format!(
            r#"presets: ["{preset}"], cameras: ["driver"], cars: Fixed(0.0), size: (160, 90), samples: 1,
            splits: [(name: "train", fraction: 1.0)]"#
        )
    };
    let run = |preset: &str| {
        let s = spec(dir.path(), &format!("{preset}.spec.ron"), &fields(preset));
        let out = dir.path().join(format!("{preset}.out"));
        let r = dataset(&s, &out, &[]);
        assert_eq!(r.code, 0, "{}", r.err);
        let row = rows(&out, "train")[0].clone();
        let file = |col: &str| out.join("train").join(row[col].as_str().unwrap());
        (
            image::open(file("image_file_name")).unwrap().to_rgba8(),
            gray16(&file("lens_file_name")),
            gray16(&file("rain_file_name")),
            image::open(file("semantic_file_name")).unwrap().to_luma8(),
        )
    };
    let (frame, lens, rain, semantic) = run("glass.ron");
    let (bare, no_lens, bare_rain, _) = run("bare.ron");
    assert!(
        no_lens.pixels().all(|p| p[0] == 0),
        "no glass, no lens mask"
    );
    let n = lens.pixels().count();
    let wet: Vec<usize> = (0..n).filter(|&i| lens.as_raw()[i] > 0).collect();
    assert!(
        wet.len() * 200 > n,
        "{} of {n} pixels hold water",
        wet.len()
    );
    let differs = |i: usize| {
        let (a, b) = (
            &frame.as_raw()[4 * i..4 * i + 3],
            &bare.as_raw()[4 * i..4 * i + 3],
        );
        a.iter().zip(b).any(|(x, y)| x.abs_diff(*y) > 2)
    };
    // where the glass is dry the frame is the one without the glass
    let dry_changed = (0..n)
        .filter(|&i| lens.as_raw()[i] == 0 && differs(i))
        .count();
    assert_eq!(
        dry_changed, 0,
        "pixels changed where the lens mask says dry"
    );
    // where a drop covers most of the pixel, it shows
    let covered: Vec<usize> = (0..n).filter(|&i| lens.as_raw()[i] > 40_000).collect();
    assert!(!covered.is_empty());
    let shown = covered.iter().filter(|&&i| differs(i)).count();
    assert!(
        shown * 10 > covered.len() * 7,
        "{shown} of {} covered pixels show a drop",
        covered.len()
    );
    // the rain mask is the world's particles alone, the same either way
    assert!(rain == bare_rain, "the rain mask moved with the glass");
    // and the drops have their own class where they hide the scene
    // (a pixel takes an effect's class where it hides a tenth of it, or
    // adds most of its light: a drop's edge refracting a lamp)
    let class = semantic.as_raw();
    let lens_class: Vec<usize> = (0..n).filter(|&i| class[i] == 15).collect();
    assert!(!lens_class.is_empty());
    assert!(
        lens_class.iter().all(|&i| lens.as_raw()[i] > 0),
        "a lens_drop pixel where the glass is dry"
    );
    let opaque: Vec<usize> = (0..n).filter(|&i| lens.as_raw()[i] > 60_000).collect();
    assert!(
        opaque.iter().all(|&i| class[i] == 15),
        "an opaque drop without its class"
    );
}

/// The loader's view of a split (Hugging Face `datasets`' ImageFolder):
/// the table type its rows unify to, as Arrow's JSON reader infers it.
fn split_type(rows: &[serde_json::Value]) -> String {
    use rainforge_runtime::dataset::columns::{table_type, unify};
    rows.iter()
        .map(table_type)
        .try_fold("null".to_string(), |a, b| unify(&a, &b))
        .expect("the rows of a split share a table")
}

/// Every row of a dataset has the same columns of the same types, whatever
/// its preset or split: a split whose samples have no splashes still has
/// the splash columns, or the loader refuses the folder ("Metadata files
/// ... have different features").
#[test]
fn every_split_of_a_dataset_has_the_same_columns() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(
        dir.path(),
        "mixed.ron",
        r#"presets: ["dry-asphalt", "heavy-rain"], light: [Day], cameras: ["driver"],
        cars: Fixed(2.0), seed: 3, size: (64, 36), samples: 4,
        splits: [(name: "train", fraction: 0.5), (name: "validation", fraction: 0.5)]"#,
    );
    let out = dir.path().join("ds");
    let r = dataset(&s, &out, &[]);
    assert_eq!(r.code, 0, "{}", r.err);
    // the merge finds no column typed differently between the splits
    assert!(!r.err.contains("warning: the splits"), "{}", r.err);
    let (train, validation) = (rows(&out, "train"), rows(&out, "validation"));
    let all: Vec<_> = train.iter().chain(&validation).collect();
    let presets: std::collections::BTreeSet<&str> =
        all.iter().map(|r| r["preset"].as_str().unwrap()).collect();
    assert_eq!(presets.len(), 2, "both presets drawn: {presets:?}");
    assert!(!train.is_empty() && !validation.is_empty());
    // each row alone already has the type of the whole: no column that
    // one preset has and another lacks, no null
    let whole = split_type(&all.iter().map(|r| (*r).clone()).collect::<Vec<_>>());
    for r in &all {
        assert_eq!(
            split_type(std::slice::from_ref(*r)),
            whole,
            "sample {} ({}) has other columns",
            r["id"],
            r["preset"]
        );
        assert_eq!(
            r["effects"]["splash"]["present"],
            r["preset"] == "heavy-rain"
        );
    }
    assert_eq!(split_type(&train), split_type(&validation));
    assert!(!whole.contains("null"), "{whole}");
}

#[test]
fn a_spec_can_draw_its_images_with_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let fields = |reference: bool| {
        format!(
            r#"presets: ["heavy-rain"], rain_rate: Fixed(25.0), cars: Fixed(0.0), size: (32, 18),
            samples: 1, splits: [(name: "train", fraction: 1.0)], reference: {reference},
            reference_spp: 4"#
        )
    };
    let mut images = Vec::new();
    for reference in [false, true] {
        let s = spec(dir.path(), &format!("{reference}.ron"), &fields(reference));
        let out = dir.path().join(format!("ds-{reference}"));
        let r = dataset(&s, &out, &[]);
        assert_eq!(r.code, 0, "{}", r.err);
        let row = &rows(&out, "train")[0];
        let want = if reference { "reference" } else { "realtime" };
        assert_eq!(row["renderer"], want, "{row}");
        assert_eq!(row["reference_spp"], if reference { 4 } else { 0 }, "{row}");
        let image = image::open(
            out.join("train")
                .join(row["image_file_name"].as_str().unwrap()),
        )
        .unwrap()
        .to_rgb8();
        assert_eq!(image.dimensions(), (32, 18));
        images.push(image);
    }
    // the traced image is another picture of the same street
    let differ = images[0]
        .pixels()
        .zip(images[1].pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0).any(|(x, y)| x.abs_diff(y) > 8))
        .count();
    assert!(differ > 32, "{differ} pixels differ");
}

#[test]
fn a_traced_sample_s_wet_image_is_its_traced_surfaces() {
    // the rain stopped 20 minutes ago, no cars: no particles over the
    // traced frame, so the image is its `_wet.png` (the traced surfaces,
    // not the realtime frame's)
    let dir = tempfile::tempdir().unwrap();
    let s = spec(
        dir.path(),
        "stopped.ron",
        r#"presets: ["heavy-rain"], rain_rate: Fixed(25.0), cars: Fixed(0.0), size: (32, 18),
        stopped: Some((share: 1.0, for_s: Fixed(1200.0))), samples: 1,
        splits: [(name: "train", fraction: 1.0)], reference: true, reference_spp: 4"#,
    );
    let out = dir.path().join("ds");
    let r = dataset(&s, &out, &[]);
    assert_eq!(r.code, 0, "{}", r.err);
    let row = &rows(&out, "train")[0];
    let file = |col: &str| out.join("train").join(row[col].as_str().unwrap());
    let image = image::open(file("image_file_name")).unwrap().to_rgb8();
    let wet = image::open(file("wet_file_name")).unwrap().to_rgb8();
    let rain = gray16(&file("rain_file_name"));
    assert!(rain.pixels().all(|p| p[0] == 0), "particles over the frame");
    assert_eq!(image, wet);
}
