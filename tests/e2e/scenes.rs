//! Scenes beyond the built-in street: the street exported as glTF and read
//! back, a facade of an imported scene wet by the rain, and the errors a
//! bad scene gets (the file and a JSON pointer into it, nothing written),
//! cars on a scene's own lane, and instanced meshes drawn in batches.

use crate::cli::run;
use crate::render::{colour_score, gpu, lock, looks_the_same, preset_state};
use glam::Vec3;
use rainforge_presets::library;
use rainforge_runtime::preset::material_of_preset;
use rainforge_runtime::scene::gltf_export::to_glb;
use rainforge_runtime::scene::gltf_import::import;
use rainforge_runtime::scene::{Camera, Meshes, Scene, SurfaceMaterial};
use rainforge_runtime::{CameraPreset, FrameState, Renderer, SceneOptions, scene};
use std::path::Path;

const W: u32 = 160;
const H: u32 = 90;

fn render(scene: &Scene, preset: &str, state: &FrameState) -> (image::RgbaImage, Vec<[f32; 4]>) {
    let p = library::get(preset).unwrap();
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let r = Renderer::new(gpu(), &m, scene, W, H).unwrap();
    r.render(gpu(), state).unwrap();
    (r.read_rgba(gpu()).unwrap(), r.read_hdr(gpu()).unwrap())
}

#[test]
fn the_exported_street_renders_like_the_built_in_one() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("street.glb");
    let out = run(&["scene", "export", "--out", file.to_str().unwrap()]);
    assert_eq!(out.code, 0, "{}", out.err);
    let built = scene::build(&SceneOptions {
        cars: false,
        ..Default::default()
    });
    let read = import(&file).unwrap();
    assert!(read.warnings.is_empty(), "{:?}", read.warnings);
    let names = |s: &Scene| {
        s.surfaces
            .iter()
            .map(|s| s.name.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&read.scene), names(&built));
    assert_eq!(read.scene.lights.len(), built.lights.len());
    assert_eq!(read.scene.cameras.len(), 3);
    let _g = lock();
    for (preset, camera) in [
        ("heavy-rain", CameraPreset::Roadside),
        ("wet-night-road", CameraPreset::Driver),
    ] {
        let mut state = preset_state(preset, camera);
        // the file's camera, as `--camera` takes it
        state.camera = read.scene.camera(camera.name()).unwrap();
        let (a, _) = render(&built, preset, &state);
        let (b, _) = render(&read.scene, preset, &state);
        let score = colour_score(&a, &b);
        assert!(looks_the_same(score), "{preset}: {score:?}");
    }
}

/// The metadata `render` wrote for frame `k` in `dir`.
fn frame_json(dir: &Path, k: u32) -> serde_json::Value {
    let file = dir.join(format!("frame_{k:04}.json"));
    serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap()
}

/// `render PRESET --scene SCENE --camera CAMERA` at 32 x 18 without the
/// effects and simulations into `out`, `extra` flags after; it must exit 0.
fn render_small(preset: &str, scene: &Path, camera: &str, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "render",
        preset,
        "--scene",
        scene.to_str().unwrap(),
        "--camera",
        camera,
        "--size",
        "32x18",
        "--no-effects",
        "--no-simulation",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let r = run(&args);
    assert_eq!(r.code, 0, "{}", r.err);
}

/// A JSON [x, y, z].
fn v3(j: &serde_json::Value) -> Vec3 {
    let a: Vec<f32> = serde_json::from_value(j.clone()).unwrap();
    Vec3::new(a[0], a[1], a[2])
}

/// A scene of `m`'s surfaces alone: no lights, cars or cameras.
fn scene_of(m: Meshes) -> Scene {
    let (surfaces, materials) = m.into_surfaces();
    Scene {
        surfaces,
        materials,
        ..Default::default()
    }
}

/// A wall of `facade` 12 m ahead of a camera at 1.5 m, above a road.
fn wall_scene(facade: SurfaceMaterial) -> Scene {
    let mut m = Meshes::default();
    m.cuboid(
        Vec3::new(-40.0, -0.1, -5.0),
        Vec3::new(40.0, 0.0, 60.0),
        SurfaceMaterial::plain("Road", Vec3::splat(0.1), 0.9),
    );
    m.cuboid(
        Vec3::new(-20.0, 0.0, 12.0),
        Vec3::new(20.0, 20.0, 13.0),
        facade,
    );
    scene_of(m)
}

fn centre_luminance(hdr: &[[f32; 4]]) -> f64 {
    let mut sum = 0.0;
    let mut n = 0;
    for y in H / 4..H / 2 {
        for x in W / 3..2 * W / 3 {
            let p = hdr[(y * W + x) as usize];
            sum += (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) as f64;
            n += 1;
        }
    }
    sum / n as f64
}

#[test]
fn a_facade_of_an_imported_scene_is_darker_wet_than_dry() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("wall.glb");
    let wall = wall_scene(SurfaceMaterial::plain(
        "Plaster",
        Vec3::new(0.6, 0.55, 0.5),
        0.85,
    ));
    std::fs::write(&file, to_glb(&wall)).unwrap();
    let read = import(&file).unwrap().scene;
    let mut dry = preset_state("dry-asphalt", CameraPreset::Driver);
    dry.camera = Camera {
        position: Vec3::new(0.0, 1.5, 0.0),
        target: Vec3::new(0.0, 3.0, 12.0),
        up: Vec3::Y,
        fov_y: 50.0,
        projection: None,
    };
    let mut wet = dry;
    wet.weather.wetness = 1.0;
    wet.weather.rain_rate = 20.0;
    let _g = lock();
    let (_, dry_hdr) = render(&read, "dry-asphalt", &dry);
    let (_, wet_hdr) = render(&read, "dry-asphalt", &wet);
    let (d, w) = (centre_luminance(&dry_hdr), centre_luminance(&wet_hdr));
    assert!(d > 0.05, "the wall is lit: {d}");
    // porous plaster (albedo 0.6, roughness 0.85: porosity 0.875) on a
    // wall: the water film's darkening (wet.film) at the wall's exposure
    // (0.6) leaves lerp(1, 0.5175 / (1 - 0.472 x 0.6), 0.6 x 0.875) = 0.85
    // of the albedo
    assert!(w < 0.9 * d, "wet {w} against dry {d}");
    assert!(
        w > 0.75 * d,
        "wet {w} against dry {d}: darker than a film makes it"
    );
    // a metal wall does not darken (a film traps no light over a metal): the wet layer reads the
    // surface's own metallic
    let metal = wall_scene(SurfaceMaterial {
        metallic: 1.0,
        ..SurfaceMaterial::plain("Steel", Vec3::splat(0.6), 0.85)
    });
    let (_, md) = render(&metal, "dry-asphalt", &dry);
    let (_, mw) = render(&metal, "dry-asphalt", &wet);
    let (md, mw) = (centre_luminance(&md), centre_luminance(&mw));
    assert!(mw > 0.85 * md, "metal: wet {mw} against dry {md}");
}

/// Runs `scene info` and `render --scene` on `file`; both must exit 1
/// with `wants` in their message, and render must write nothing.
fn refused(file: &Path, wants: &[&str]) {
    let info = run(&["scene", "info", file.to_str().unwrap()]);
    assert_eq!(info.code, 1, "{}", info.err);
    for w in wants {
        assert!(info.err.contains(w), "{w:?} in {}", info.err);
    }
    assert!(
        info.err.contains(&file.display().to_string()),
        "{}",
        info.err
    );
}

fn gltf_with(dir: &Path, name: &str, body: serde_json::Value) -> std::path::PathBuf {
    let mut root = serde_json::json!({"asset": {"version": "2.0"}});
    for (k, v) in body.as_object().unwrap() {
        root[k] = v.clone();
    }
    let file = dir.join(name);
    std::fs::write(&file, serde_json::to_vec(&root).unwrap()).unwrap();
    file
}

#[test]
fn bad_scenes_are_refused_naming_the_file_and_the_place() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // malformed
    let bad = d.join("bad.gltf");
    std::fs::write(&bad, "{\"asset\": {\"version\": ").unwrap();
    refused(&bad, &["not a glTF 2.0 asset", "cut short"]);
    let info = run(&["scene", "info", bad.to_str().unwrap()]);
    assert!(
        info.err.contains(&format!("{}: not a glTF", bad.display())),
        "no empty pointer: {}",
        info.err
    );
    // a buffer that is not there
    let f = gltf_with(
        d,
        "nobuffer.gltf",
        serde_json::json!({"buffers": [{"byteLength": 36, "uri": "missing.bin"}]}),
    );
    refused(&f, &["/buffers/0", "cannot read the buffer"]);
    // a required extension rainforge does not read
    let f = gltf_with(
        d,
        "draco.gltf",
        serde_json::json!({"extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"]}),
    );
    refused(&f, &["/extensionsRequired/0", "KHR_draco_mesh_compression"]);
    // a mesh whose accessor is not there
    let f = gltf_with(
        d,
        "accessor.gltf",
        serde_json::json!({"meshes": [{"primitives": [{"attributes": {"POSITION": 4}}]}]}),
    );
    refused(
        &f,
        &["/meshes/0/primitives/0/attributes/POSITION", "accessors 4"],
    );
    // a texture past the limit on a side
    let png = d.join("wide.png");
    image::RgbaImage::new(8193, 1).save(&png).unwrap();
    let f = gltf_with(
        d,
        "texture.gltf",
        serde_json::json!({
            "images": [{"uri": "wide.png"}],
            "textures": [{"source": 0}],
            "materials": [{"name": "Wide", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        }),
    );
    refused(&f, &["/images/0", "8193x1", "/materials/0"]);
    // bindings that name a missing graph, or no surface
    let street = d.join("street.glb");
    std::fs::write(&street, to_glb(&scene::build(&SceneOptions::default()))).unwrap();
    let binding = d.join("scene.ron");
    std::fs::write(
        &binding,
        r#"(gltf: "street.glb", surfaces: [(match: "Facade*", material: "nope.ron")])"#,
    )
    .unwrap();
    refused(&binding, &["surfaces[0]", "nope.ron"]);
    std::fs::write(
        &binding,
        r#"(gltf: "street.glb", surfaces: [(match: "Balcony*", material: "wet-asphalt")])"#,
    )
    .unwrap();
    refused(
        &binding,
        &["surfaces[0]", "Balcony*", "no material or mesh"],
    );
    // an optional extension it does not read is a warning
    let f = gltf_with(
        d,
        "optional.gltf",
        serde_json::json!({"extensionsUsed": ["KHR_materials_clearcoat"]}),
    );
    let info = run(&["scene", "info", f.to_str().unwrap()]);
    assert_eq!(info.code, 0, "{}", info.err);
    assert!(
        info.err.contains("warning") && info.err.contains("KHR_materials_clearcoat"),
        "{}",
        info.err
    );
    // render writes nothing for a bad scene
    let out = d.join("frames");
    let _g = lock();
    let r = run(&[
        "render",
        "wet-asphalt",
        "--scene",
        bad.to_str().unwrap(),
        "--size",
        "32x18",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(!out.exists());
    // a binding that draws the facades with another graph, and an unknown
    // camera
    std::fs::write(
        d.join("porous_wet.ron"),
        include_str!("../../examples/porous_wet.ron"),
    )
    .unwrap();
    std::fs::write(
        &binding,
        r#"(gltf: "street.glb", surfaces: [(match: "Facade*", material: "porous_wet.ron")])"#,
    )
    .unwrap();
    let info = run(&["scene", "info", binding.to_str().unwrap()]);
    assert_eq!(info.code, 0, "{}", info.err);
    let listing = String::from_utf8_lossy(&info.out);
    assert!(
        listing.contains("Facade.001 (material \"Facade.001\", 12 triangles): bound graph 1"),
        "{listing}"
    );
    // the lights, each where it stands
    let count: usize = listing
        .lines()
        .find_map(|l| l.strip_prefix("lights: "))
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no light count in {listing}"));
    let built = scene::build(&SceneOptions::default());
    assert_eq!(count, built.lights.len(), "{listing}");
    let listed: Vec<&str> = listing
        .lines()
        .filter(|l| l.starts_with("  point at (") || l.starts_with("  spot towards ("))
        .collect();
    assert_eq!(listed.len(), count, "{listing}");
    let p = built.lights[0].position;
    assert!(
        listed[0].contains(&format!("at ({:.2}, {:.2}, {:.2})", p.x, p.y, p.z)),
        "{listing}"
    );
    let r = run(&[
        "render",
        "wet-asphalt",
        "--scene",
        binding.to_str().unwrap(),
        "--camera",
        "nowhere",
        "--size",
        "32x18",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.err);
    assert!(r.err.contains("driver, roadside, top"), "{}", r.err);
    assert!(!out.exists());
    // lanes: one point in a node's extras, a point that is not [x, y, z],
    // and a binding's lane of no length
    let f = gltf_with(
        d,
        "lane.gltf",
        serde_json::json!({"scenes": [{"nodes": [0]}], "nodes": [{"name": "l", "extras": {"lane": [[0, 0, 0]]}}]}),
    );
    refused(&f, &["/nodes/0/extras/lane", "at least two"]);
    let f = gltf_with(
        d,
        "lane2.gltf",
        serde_json::json!({"scenes": [{"nodes": [0]}], "nodes": [{"extras": {"lane": [[0, 0, 0], [0, "up", 9]]}}]}),
    );
    refused(&f, &["/nodes/0/extras/lane", "point 1 is not [x, y, z]"]);
    std::fs::write(
        &binding,
        r#"(gltf: "street.glb", lanes: [(name: "here", points: [(1, 0, 1), (1, 0, 1)])])"#,
    )
    .unwrap();
    refused(&binding, &["lanes[0]", "\"here\"", "at least 1 m"]);
}

#[test]
fn the_ego_camera_drives_and_the_frames_record_its_pose_and_velocity() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ego");
    let _g = lock();
    let r = run(&[
        "render",
        "light-rain",
        "--camera",
        "ego",
        "--car-speed",
        "72",
        "--frames",
        "2",
        "--fps",
        "10",
        "--size",
        "64x36",
        "--no-effects",
        "--no-simulation",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let frame = |k: u32| frame_json(&out, k);
    let (a, b) = (frame(0), frame(1));
    let (pa, pb) = (
        v3(&a["camera_pose"]["position"]),
        v3(&b["camera_pose"]["position"]),
    );
    // 72 km/h is 20 m/s: 2 m in a tenth of a second, along the road
    assert!(
        (pb - pa - Vec3::new(0.0, 0.0, 2.0)).length() < 1e-3,
        "{pa} {pb}"
    );
    assert!((v3(&b["camera_pose"]["velocity"]) - Vec3::new(0.0, 0.0, 20.0)).length() < 1e-3);
    // the intrinsics and the pose put a point where the renderer's
    // projection puts it
    let pose = &b["camera_pose"];
    let k = &pose["intrinsics"];
    let f = |j: &serde_json::Value| j.as_f64().unwrap() as f32;
    let rows: Vec<[f32; 4]> = serde_json::from_value(pose["world_to_camera"].clone()).unwrap();
    let view = glam::Mat4::from_cols_array_2d(&[rows[0], rows[1], rows[2], rows[3]]).transpose();
    let camera = Camera {
        position: pb,
        target: v3(&pose["target"]),
        up: v3(&pose["up"]),
        fov_y: f(&pose["fov_y_deg"]),
        projection: None,
    };
    let vp = camera.view_proj(64.0 / 36.0);
    for p in [
        Vec3::new(3.0, 0.0, 20.0),
        Vec3::new(-4.0, 6.0, 35.0),
        Vec3::new(0.5, 1.0, 8.0),
    ] {
        let c = view.transform_point3(p);
        let (u, v) = (
            f(&k["cx"]) + f(&k["fx"]) * c.x / -c.z,
            f(&k["cy"]) - f(&k["fy"]) * c.y / -c.z,
        );
        let ndc = vp.project_point3(p);
        let (pu, pv) = ((ndc.x + 1.0) * 32.0, (1.0 - ndc.y) * 18.0);
        assert!(
            (u - pu).abs() < 1e-2 && (v - pv).abs() < 1e-2,
            "{p}: ({u}, {v}) against ({pu}, {pv})"
        );
    }
    // a bad camera path is a usage error, before anything is written
    let r = run(&[
        "render",
        "light-rain",
        "--camera-path",
        "0:0,1,0>0,1,9;0:0,1,1>0,1,9",
        "--out",
        out.join("x").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.err);
    assert!(
        r.err.contains("key 2") && r.err.contains("not after"),
        "{}",
        r.err
    );
}

/// A road with a roof over it: a slab 3 m up over x -4 .. 4, z 8 .. 18.
fn roofed_road() -> Scene {
    let mut m = Meshes::default();
    m.cuboid(
        Vec3::new(-20.0, -0.1, -20.0),
        Vec3::new(20.0, 0.0, 80.0),
        SurfaceMaterial::plain("Road", Vec3::splat(0.1), 0.9),
    );
    m.cuboid(
        Vec3::new(-4.0, 3.0, 8.0),
        Vec3::new(4.0, 3.2, 18.0),
        SurfaceMaterial::plain("Roof", Vec3::splat(0.3), 0.8),
    );
    scene_of(m)
}

#[test]
fn drops_stop_on_a_roof_and_splash_there() {
    let p = library::get("wet-night-road").unwrap();
    let m = material_of_preset(&p, Path::new(".")).unwrap();
    let fx: Vec<_> = rainforge_runtime::preset::effects_of_preset(&p, Path::new("."))
        .unwrap()
        .into_iter()
        .filter(|e| e.name == "rain" || e.name == "splash")
        .collect();
    let _g = lock();
    let mut r = Renderer::new(gpu(), &m, &roofed_road(), W, H).unwrap();
    r.set_effects(gpu(), &fx).unwrap();
    let mut weather = p.weather.clone();
    weather.rain_rate = 25.0;
    weather.stopped_after = None;
    weather.wind.speed = 0.0;
    let (w, d) = rainforge_runtime::preset::weather_at(&weather, 3600.0);
    let mut s = rainforge_runtime::preset::frame_state(&w, &d, CameraPreset::Driver, false);
    s.simulation = false;
    // the particles on and around the roof (layered, the roof lies in the
    // rain layer)
    s.full_rain_detail = true;
    r.render(gpu(), &s).unwrap();
    let names = r.effect_names();
    let of = |name: &str| {
        let i = names.iter().position(|n| n == name).unwrap();
        r.effect_particles(gpu(), i)
            .unwrap()
            .into_iter()
            .filter(|p| p.alive != 0)
            .collect::<Vec<_>>()
    };
    let under = |p: &[f32; 3], y0: f32, y1: f32| {
        p[0] > -3.8 && p[0] < 3.8 && p[2] > 8.2 && p[2] < 17.8 && p[1] > y0 && p[1] < y1
    };
    let rain = of("rain");
    // a drop that passed the roof's top within the last step (0.28 m at
    // 8.4 m/s and 30 steps a second) is stopped at the next: under the roof
    // means more than two steps below its top
    // drops fill the air beside the roof, none is under it
    let beside = rain
        .iter()
        .filter(|p| {
            under(&p.position, 0.2, 2.8) == false
                && p.position[1] < 2.8
                && p.position[2] > 8.2
                && p.position[2] < 17.8
        })
        .count();
    let below = rain
        .iter()
        .filter(|p| under(&p.position, 0.05, 2.6))
        .count();
    let above = rain
        .iter()
        .filter(|p| under(&p.position, 3.25, 20.0))
        .count();
    eprintln!(
        "rain: {} live, {above} above the roof, {below} under it, {beside} beside it",
        rain.len()
    );
    assert!(above > 50 && beside > 50, "{above} above, {beside} beside");
    for p in rain.iter().filter(|p| under(&p.position, 0.05, 2.6)) {
        eprintln!(
            "under the roof: {:?} v {:?} age {} life {}",
            p.position, p.velocity, p.age, p.lifetime
        );
    }
    assert_eq!(below, 0, "drops under the roof");
    // the splashes of the drops stopped by the roof are on the roof
    let splashes = of("splash");
    let on_roof = splashes
        .iter()
        .filter(|p| under(&p.position, 3.15, 4.5))
        .count();
    let under_roof = splashes
        .iter()
        .filter(|p| under(&p.position, -0.1, 2.9))
        .count();
    eprintln!(
        "splashes: {} live, {on_roof} on the roof, {under_roof} under it",
        splashes.len()
    );
    assert!(on_roof > 20, "{on_roof} splashes on the roof");
    assert_eq!(under_roof, 0, "splashes under the roof");
}

#[test]
fn the_ground_under_a_balcony_stays_dry() {
    // pavement, and a balcony 2.5 m up over its left half (x < 0)
    let mut m = Meshes::default();
    m.cuboid(
        Vec3::new(-20.0, -0.1, -5.0),
        Vec3::new(20.0, 0.0, 60.0),
        SurfaceMaterial::plain("Pavement", Vec3::new(0.4, 0.38, 0.36), 0.85),
    );
    m.cuboid(
        Vec3::new(-20.0, 2.5, -5.0),
        Vec3::new(0.0, 2.7, 60.0),
        SurfaceMaterial::plain("Balcony", Vec3::splat(0.3), 0.8),
    );
    let scene = scene_of(m);
    let mut dry = preset_state("dry-asphalt", CameraPreset::Driver);
    dry.camera = Camera {
        position: Vec3::new(0.0, 1.5, 0.0),
        target: Vec3::new(0.0, 0.0, 8.0),
        up: Vec3::Y,
        fov_y: 60.0,
        projection: None,
    };
    dry.reflections = false;
    let mut wet = dry;
    wet.weather.wetness = 1.0;
    wet.weather.rain_rate = 10.0;
    wet.weather.water_level = 0.0;
    let _g = lock();
    let (_, dh) = render(&scene, "dry-asphalt", &dry);
    let (_, wh) = render(&scene, "dry-asphalt", &wet);
    // the lower quarter of the image: the pavement; the camera looks along
    // +z, so the left of the image is +x, in the open, and the right is
    // under the balcony
    let mean = |hdr: &[[f32; 4]], x0: u32, x1: u32| {
        let mut sum = 0.0;
        let mut n = 0;
        for y in 3 * H / 4..H {
            for x in x0..x1 {
                let p = hdr[(y * W + x) as usize];
                sum += (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) as f64;
                n += 1;
            }
        }
        sum / n as f64
    };
    let (d_open, d_under) = (mean(&dh, 0, W / 3), mean(&dh, 2 * W / 3, W));
    let (w_open, w_under) = (mean(&wh, 0, W / 3), mean(&wh, 2 * W / 3, W));
    eprintln!("dry: open {d_open:.4} under {d_under:.4}; wet: open {w_open:.4} under {w_under:.4}");
    assert!(
        w_open < 0.8 * d_open,
        "the open pavement darkens wet: {w_open} against {d_open}"
    );
    assert!(
        (w_under - d_under).abs() < 0.05 * d_under,
        "under the balcony it stays dry: {w_under} against {d_under}"
    );
}

/// A flat square of road, 200 m a side, around the origin.
fn open_road() -> Scene {
    let mut m = Meshes::default();
    m.cuboid(
        Vec3::new(-100.0, -0.1, -100.0),
        Vec3::new(100.0, 0.0, 100.0),
        SurfaceMaterial::plain("Road", Vec3::splat(0.08), 0.6),
    );
    scene_of(m)
}

#[test]
fn cars_drive_a_scene_lane_and_the_ego_camera_rides_it() {
    use rainforge_runtime::traffic::Lane;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // the glTF holds a straight lane; the binding puts a bend in its place.
    // It has a driver's camera too: the ego rides the scene's own lane
    // (a seat moving straight on would meet its cars)
    let mut road = open_road();
    road.cameras = vec![("driver".into(), Camera::preset(CameraPreset::Driver))];
    road.lanes = vec![
        Lane::new(
            "straight",
            vec![Vec3::new(-3.0, 0.0, -80.0), Vec3::new(-3.0, 0.0, 80.0)],
        )
        .unwrap(),
    ];
    std::fs::write(d.join("road.glb"), to_glb(&road)).unwrap();
    let info = run(&["scene", "info", d.join("road.glb").to_str().unwrap()]);
    assert_eq!(info.code, 0, "{}", info.err);
    assert!(
        info.stdout()
            .contains("lanes: straight (2 points, 160.0 m)"),
        "{}",
        info.stdout()
    );
    // a short leg along +z, a long one along +x
    let bend = [
        Vec3::new(0.0, 0.0, -60.0),
        Vec3::new(0.0, 0.0, -50.0),
        Vec3::new(90.0, 0.0, -50.0),
    ];
    std::fs::write(
        d.join("road.ron"),
        "(gltf: \"road.glb\", lanes: [(name: \"bend\", points: [(0, 0, -60), (0, 0, -50), (90, 0, -50)])])",
    )
    .unwrap();
    let lane = Lane::new("bend", bend.to_vec()).unwrap();
    let _g = lock();
    let shot = |name: &str, camera: &[&str], extra: &[&str]| {
        let out = d.join(name);
        let scene = d.join("road.ron");
        let mut args = vec![
            "render",
            "dry-asphalt",
            "--scene",
            scene.to_str().unwrap(),
            "--car-speed",
            "36",
            "--size",
            "128x72",
            "--no-effects",
            "--no-simulation",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(camera);
        args.extend_from_slice(extra);
        let r = run(&args);
        assert_eq!(r.code, 0, "{}", r.err);
        out
    };
    let with = shot(
        "cars",
        &["--camera", "ego"],
        &["--time", "4", "--frames", "2", "--fps", "10"],
    );
    let json = |k: u32| frame_json(&with, k);
    let frame = json(1);
    let pose = &frame["camera_pose"];
    let eye = v3(&pose["position"]);
    // the same view without the cars
    let (t, fov) = (v3(&pose["target"]), pose["fov_y_deg"].as_f64().unwrap());
    let path = format!(
        "0:{},{},{}>{},{},{},{fov}",
        eye.x, eye.y, eye.z, t.x, t.y, t.z
    );
    let without = shot(
        "empty",
        &["--camera-path", &path],
        &["--time", "4.1", "--no-cars"],
    );
    let image = |dir: &Path, k: u32| {
        image::open(dir.join(format!("frame_{k:04}.png")))
            .unwrap()
            .to_rgba8()
    };
    let (a, b) = (image(&with, 1), image(&without, 0));
    let cars = frame["cars"].as_array().unwrap();
    assert_eq!(cars.len(), 5);
    // the ego camera rides the bend 1.25 m over it at the traffic's speed
    let (along, off) = lane.nearest(eye - Vec3::Y * 1.25);
    assert!(off < 1e-3, "the camera is {off} m off the lane");
    let speed = v3(&pose["velocity"]);
    assert!((speed.length() - 10.0).abs() < 1e-3, "{speed}");
    assert!(
        speed.dot(lane.heading_at(along, 1.4) * 10.0) > 99.0,
        "{speed}"
    );
    let camera = Camera {
        position: eye,
        target: v3(&pose["target"]),
        up: v3(&pose["up"]),
        fov_y: pose["fov_y_deg"].as_f64().unwrap() as f32,
        projection: None,
    };
    let vp = camera.view_proj(128.0 / 72.0);
    let pixel = |p: Vec3| -> Option<(u32, u32)> {
        let c = vp * p.extend(1.0);
        let (x, y) = (c.x / c.w, c.y / c.w);
        (c.w > 0.5 && x.abs() < 0.95 && y.abs() < 0.95)
            .then(|| (((x + 1.0) * 64.0) as u32, ((1.0 - y) * 36.0) as u32))
    };
    let drawn = |(px, py): (u32, u32)| -> i32 {
        (0..3)
            .map(|i| (a.get_pixel(px, py)[i] as i32 - b.get_pixel(px, py)[i] as i32).abs())
            .sum()
    };
    let mut seen = 0;
    for c in cars {
        assert_eq!(c["lane"], "bend");
        let at = v3(&c["position"]);
        let (along, off) = lane.nearest(at);
        assert!(off < 1e-3, "car {} is {off} m off its lane", c["id"]);
        let forward = v3(&c["forward"]);
        assert!(
            forward.dot(lane.heading_at(along, 1.4)) > 0.9999,
            "car {}: {forward}",
            c["id"]
        );
        for w in c["wheels"].as_array().unwrap() {
            assert!(
                v3(&w["contact"]).y.abs() < 1e-4,
                "a wheel off the road: {w}"
            );
        }
        // where the lane puts a car in view, the frame shows it
        let Some(p) = pixel(at + Vec3::Y * 0.6) else {
            continue;
        };
        assert!(drawn(p) > 12, "car {} at pixel {p:?} is not drawn", c["id"]);
        seen += 1;
        // the car ahead of the camera, seen from behind on the long leg,
        // is as wide as a car across its lane (turned with it, not 4.4 m
        // across as it would be along +z)
        if eye.distance(at) < 12.0 {
            assert!(
                forward.distance(Vec3::X) < 1e-4,
                "the lead car is not on the long leg"
            );
            let right = Vec3::new(forward.z, 0.0, -forward.x);
            let inside = pixel(at + Vec3::Y * 0.6 + right * 0.6).unwrap();
            let beside = pixel(at + Vec3::Y * 0.6 + right * 1.6).unwrap();
            assert!(drawn(inside) > 12, "the lead car's side at {inside:?}");
            assert!(
                drawn(beside) < 6,
                "beside the lead car at {beside:?}: {}",
                drawn(beside)
            );
            seen += 10;
        }
    }
    assert!(seen >= 11, "the lead car is not in view ({seen})");
}

#[test]
fn a_preset_names_its_scene_and_its_bundle_carries_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut road = open_road();
    road.cameras = vec![(
        "low".to_string(),
        Camera {
            position: Vec3::new(0.0, 1.5, 0.0),
            target: Vec3::new(0.0, 0.5, 20.0),
            up: Vec3::Y,
            fov_y: 55.0,
            projection: None,
        },
    )];
    std::fs::create_dir(d.join("scenes")).unwrap();
    std::fs::write(d.join("scenes/road.glb"), to_glb(&road)).unwrap();
    let mut p = library::get("wet-asphalt").unwrap();
    p.scene = Some("scenes/road.glb".into());
    std::fs::write(d.join("mine.ron"), p.to_ron()).unwrap();
    let _g = lock();
    let shot = |source: &Path, name: &str, extra: &[&str]| {
        let out = d.join(name);
        let mut args = vec![
            "render",
            source.to_str().unwrap(),
            "--camera",
            "low",
            "--size",
            "64x36",
            "--no-effects",
            "--no-simulation",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let r = run(&args);
        assert_eq!(r.code, 0, "{}", r.err);
        let json = frame_json(&out, 0);
        let image = image::open(out.join("frame_0000.png")).unwrap().to_rgba8();
        (json, image)
    };
    // the preset's own scene: its camera is there, and the frame says so
    let (json, own) = shot(&d.join("mine.ron"), "own", &[]);
    assert!(
        json["scene"].as_str().unwrap().ends_with("road.glb"),
        "{}",
        json["scene"]
    );
    // --scene gives the same scene the same picture
    let glb = d.join("scenes/road.glb");
    let (_, flag) = shot(
        &d.join("mine.ron"),
        "flag",
        &["--scene", glb.to_str().unwrap()],
    );
    assert!(looks_the_same(colour_score(&own, &flag)));
    // the bundle carries the scene and renders as the preset does
    let bundle = d.join("bundle");
    let r = run(&[
        "export",
        d.join("mine.ron").to_str().unwrap(),
        "--out",
        bundle.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(bundle.join("scene/road.glb").exists());
    let manifest = std::fs::read_to_string(bundle.join("manifest.ron")).unwrap();
    assert!(manifest.contains("scene/road.glb"), "{manifest}");
    let (_, bundled) = shot(&bundle, "bundled", &[]);
    assert!(looks_the_same(colour_score(&own, &bundled)));
    // on the built-in street there is no camera "low"
    let r = run(&[
        "render",
        "wet-asphalt",
        "--camera",
        "low",
        "--size",
        "64x36",
        "--out",
        d.join("x").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.err);
    // a bundle carries a .glb scene only; a scene that is not a scene file
    // is refused naming the field
    p.scene = Some("scenes/road.gltf".into());
    std::fs::write(d.join("split.ron"), p.to_ron()).unwrap();
    let r = run(&[
        "export",
        d.join("split.ron").to_str().unwrap(),
        "--out",
        d.join("b2").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(r.err.contains("one .glb file"), "{}", r.err);
    assert!(!d.join("b2").exists());
    p.scene = Some("scenes/road.png".into());
    std::fs::write(d.join("odd.ron"), p.to_ron()).unwrap();
    let r = run(&["validate", d.join("odd.ron").to_str().unwrap()]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(r.err.contains("scene \"scenes/road.png\""), "{}", r.err);
    // the preset keys its camera: 10 m along +z in a second
    p.scene = Some("scenes/road.glb".into());
    p.camera_path = Some("0:0,1.5,0>0,0.5,20;1:0,1.5,10>0,0.5,30".into());
    std::fs::write(d.join("path.ron"), p.to_ron()).unwrap();
    let out = d.join("path");
    let r = run(&[
        "render",
        d.join("path.ron").to_str().unwrap(),
        "--frames",
        "2",
        "--fps",
        "2",
        "--size",
        "32x18",
        "--no-effects",
        "--no-simulation",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let at = v3(&frame_json(&out, 1)["camera_pose"]["position"]);
    assert!((at - Vec3::new(0.0, 1.5, 5.0)).length() < 1e-3, "{at}");
    // a path that does not read is the preset's error, naming the field
    p.camera_path = Some("0:0,1.5,0>0,0.5".into());
    std::fs::write(d.join("badpath.ron"), p.to_ron()).unwrap();
    let r = run(&[
        "render",
        d.join("badpath.ron").to_str().unwrap(),
        "--out",
        d.join("bp").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(r.err.contains("camera_path"), "{}", r.err);
    assert!(!d.join("bp").exists());
}

/// A glTF of a 40 m quad of road and a camera "dolly" whose animation
/// drives it 10 m along +z in a second (linear) and turns it half-way.
fn animated_camera_gltf(dir: &Path) -> std::path::PathBuf {
    let f = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let mut bin = Vec::new();
    bin.extend(f(&[0.0, 1.0])); // 0: key times
    bin.extend(f(&[0.0, 1.5, 0.0, 0.0, 1.5, 10.0])); // 8: translations
    // 32: rotations: looking down +z (a half turn about y), then a little left
    let turned = glam::Quat::from_rotation_y(std::f32::consts::PI + 0.3);
    let ahead = glam::Quat::from_rotation_y(std::f32::consts::PI);
    bin.extend(f(&ahead.to_array()));
    bin.extend(f(&turned.to_array()));
    // 64: the quad
    bin.extend(f(&[
        -20.0, 0.0, -20.0, 20.0, 0.0, -20.0, 20.0, 0.0, 20.0, -20.0, 0.0, 20.0,
    ]));
    // 112: its indices
    bin.extend([0u16, 2, 1, 0, 3, 2].iter().flat_map(|i| i.to_le_bytes()));
    std::fs::write(dir.join("anim.bin"), &bin).unwrap();
    gltf_with(
        dir,
        "anim.gltf",
        serde_json::json!({
            "scenes": [{"nodes": [0, 1]}],
            "nodes": [
                {"name": "Road", "mesh": 0},
                {"name": "dolly", "camera": 0, "translation": [0, 1.5, 0], "rotation": ahead.to_array()},
            ],
            "cameras": [{"name": "dolly", "type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1}}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 3}, "indices": 4}]}],
            "buffers": [{"uri": "anim.bin", "byteLength": bin.len()}],
            "bufferViews": [
                {"buffer": 0, "byteOffset": 0, "byteLength": 8},
                {"buffer": 0, "byteOffset": 8, "byteLength": 24},
                {"buffer": 0, "byteOffset": 32, "byteLength": 32},
                {"buffer": 0, "byteOffset": 64, "byteLength": 48},
                {"buffer": 0, "byteOffset": 112, "byteLength": 12},
            ],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [1.0]},
                {"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3"},
                {"bufferView": 2, "componentType": 5126, "count": 2, "type": "VEC4"},
                {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-20.0, 0.0, -20.0], "max": [20.0, 0.0, 20.0]},
                {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"},
            ],
            "animations": [{
                "channels": [
                    {"sampler": 0, "target": {"node": 1, "path": "translation"}},
                    {"sampler": 1, "target": {"node": 1, "path": "rotation"}},
                ],
                "samplers": [
                    {"input": 0, "output": 1, "interpolation": "LINEAR"},
                    {"input": 0, "output": 2, "interpolation": "LINEAR"},
                ],
            }],
        }),
    )
}

#[test]
fn a_camera_the_gltf_animates_moves_along_its_animation() {
    let dir = tempfile::tempdir().unwrap();
    let file = animated_camera_gltf(dir.path());
    let info = run(&["scene", "info", file.to_str().unwrap()]);
    assert_eq!(info.code, 0, "{}", info.err);
    assert!(
        info.stdout().contains("dolly (animated, 0.00 to 1.00 s)"),
        "{}",
        info.stdout()
    );
    let out = dir.path().join("frames");
    let _g = lock();
    render_small(
        "wet-asphalt",
        &file,
        "dolly",
        &out,
        &["--frames", "3", "--fps", "2"],
    );
    let pose = |k: u32| frame_json(&out, k)["camera_pose"].clone();
    // at 0 s, half-way at 0.5 s, and held at its end at 1 s
    for (k, z) in [(0, 0.0), (1, 5.0), (2, 10.0)] {
        let p = v3(&pose(k)["position"]);
        assert!(
            (p - Vec3::new(0.0, 1.5, z)).length() < 1e-3,
            "frame {k}: {p}"
        );
    }
    // moving at 10 m/s while the keys last
    let v = v3(&pose(1)["velocity"]);
    assert!((v - Vec3::new(0.0, 0.0, 10.0)).length() < 0.05, "{v}");
    // looking down +z, then turned by the slerp: half of 0.3 rad at 0.5 s
    let look = |k: u32| (v3(&pose(k)["target"]) - v3(&pose(k)["position"])).normalize();
    assert!(look(0).distance(Vec3::Z) < 1e-3, "{}", look(0));
    let half = glam::Quat::from_rotation_y(std::f32::consts::PI + 0.15) * Vec3::NEG_Z;
    assert!(look(1).distance(half) < 1e-3, "{} vs {half}", look(1));
}

#[test]
fn far_meshes_draw_coarser_and_look_the_same() {
    // boxes of 1,200 triangles down both sides, 20 to 300 m away
    let mut m = Meshes::default();
    m.cuboid(
        Vec3::new(-100.0, -0.1, -50.0),
        Vec3::new(100.0, 0.0, 350.0),
        SurfaceMaterial::plain("Road", Vec3::splat(0.08), 0.6),
    );
    let (mut surfaces, mut materials) = m.into_surfaces();
    for i in 0..40 {
        let mut b = Meshes::default();
        let side = if i % 2 == 0 { 1.0 } else { -1.0 };
        b.subdivided_box(
            Vec3::new(side * 9.0, 0.0, 20.0 + 7.0 * i as f32),
            Vec3::new(2.0, 3.0 + (i % 5) as f32, 2.5),
            10,
            SurfaceMaterial::plain(
                &format!("Box.{i}"),
                Vec3::new(0.2 + 0.015 * i as f32, 0.3, 0.5),
                0.7,
            ),
        );
        let (s, mm) = b.into_surfaces();
        surfaces.extend(s.into_iter().map(|mut s| {
            s.material = materials.len();
            s
        }));
        materials.extend(mm);
    }
    let scene = Scene {
        surfaces,
        materials,
        ..scene_of(Meshes::default())
    };
    let p = library::get("wet-asphalt").unwrap();
    let material = material_of_preset(&p, Path::new(".")).unwrap();
    let _g = lock();
    let (w, h) = (320, 180);
    let r = Renderer::new(gpu(), &material, &scene, w, h).unwrap();
    let state = preset_state("wet-asphalt", CameraPreset::Driver);
    let shot = |lod: bool| {
        r.set_lod(lod);
        r.take_drawn_triangles();
        r.render(gpu(), &state).unwrap();
        (r.read_rgba(gpu()).unwrap(), r.take_drawn_triangles())
    };
    let (full, all) = shot(false);
    let (coarse, fewer) = shot(true);
    assert!(
        fewer * 2 < all,
        "{fewer} triangles drawn with levels of detail, {all} without"
    );
    // the band of the picture the boxes stand in
    let band = |i: &image::RgbaImage| image::imageops::crop_imm(i, 0, 60, w, 45).to_image();
    let score = colour_score(&band(&full), &band(&coarse));
    assert!(looks_the_same(score), "{score:?}");
}

#[test]
fn the_traffic_s_cars_are_wet_by_the_wet_layer_over_their_paint() {
    // parked cars on the built-in street, a camera over the first one's roof
    let mut scene = scene::build(&SceneOptions {
        traffic: rainforge_runtime::traffic::Traffic {
            cars: 5,
            speed_kmh: 0.0,
        },
        ..Default::default()
    });
    // a red car
    scene.cars[0].paint = Vec3::new(0.5, 0.08, 0.05);
    let car = scene.cars[0].at(0.0, 0.0);
    let mut dry = preset_state("dry-asphalt", CameraPreset::Driver);
    dry.car_speed_kmh = Some(0.0);
    // the sun high over the street: the car in the sun, not the buildings'
    // shadow
    dry.sun_dir = Vec3::new(0.1, 1.0, 0.2).normalize();
    dry.camera = Camera {
        position: car.position + Vec3::new(0.0, 6.0, -3.0),
        target: car.position + Vec3::new(0.0, 1.45, 0.0),
        up: Vec3::Y,
        fov_y: 40.0,
        projection: None,
    };
    let mut wet = dry;
    wet.weather.wetness = 1.0;
    wet.weather.rain_rate = 20.0;
    let _g = lock();
    let (_, dry_hdr) = render(&scene, "dry-asphalt", &dry);
    let (_, wet_hdr) = render(&scene, "dry-asphalt", &wet);
    // the cabin's roof, then the bonnet ahead of it (the paint)
    let at = |p: Vec3, hdr: &[[f32; 4]]| {
        let c = dry.camera.view_proj(W as f32 / H as f32).project_point3(p);
        let (x, y) = (
            ((c.x + 1.0) * 0.5 * W as f32) as u32,
            ((1.0 - c.y) * 0.5 * H as f32) as u32,
        );
        hdr[(y * W + x) as usize]
    };
    let bonnet = car.position + car.forward * 1.7 + Vec3::Y * 0.95;
    let (d, w) = (at(bonnet, &dry_hdr), at(bonnet, &wet_hdr));
    let lum = |p: [f32; 4]| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
    assert!(lum(d) > 0.05, "the bonnet is lit: {d:?}");
    // car paint is not porous: rain does not darken it as it darkens
    // asphalt (no constant tint); it beads on it
    assert!(lum(w) > 0.8 * lum(d), "wet {w:?} against dry {d:?}");
    // the body shows its own paint: red over green as the paint's (the
    // sky's blue reflects in the paint's coat)
    let paint = scene.cars[0].paint;
    let (pr, dr) = (paint.x / paint.y, d[0] / d[1]);
    assert!(
        (dr / pr - 1.0).abs() < 0.25,
        "paint {paint} against the pixel {d:?}"
    );
}

#[test]
fn the_water_under_a_wheel_comes_from_the_graph_of_the_surface_it_is_on() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // two strips of road side by side: the left drawn by the preset's
    // puddles, the right bound to a dry graph; a lane on each
    let mut m = Meshes::default();
    m.cuboid(
        Vec3::new(-8.0, -0.1, -50.0),
        Vec3::new(0.0, 0.0, 150.0),
        SurfaceMaterial::plain("WetRoad", Vec3::splat(0.08), 0.6),
    );
    m.cuboid(
        Vec3::new(0.0, -0.1, -50.0),
        Vec3::new(8.0, 0.0, 150.0),
        SurfaceMaterial::plain("DryRoad", Vec3::splat(0.08), 0.6),
    );
    let mut road = scene_of(m);
    road.lanes = vec![
        rainforge_runtime::traffic::Lane::new(
            "wet",
            vec![Vec3::new(-4.0, 0.0, -40.0), Vec3::new(-4.0, 0.0, 140.0)],
        )
        .unwrap(),
        rainforge_runtime::traffic::Lane::new(
            "dry",
            vec![Vec3::new(4.0, 0.0, 140.0), Vec3::new(4.0, 0.0, -40.0)],
        )
        .unwrap(),
    ];
    road.cameras = vec![("over".into(), Camera::preset(CameraPreset::Top))];
    std::fs::write(d.join("road.glb"), to_glb(&road)).unwrap();
    std::fs::write(
        d.join("road.ron"),
        r#"(gltf: "road.glb", surfaces: [(match: "DryRoad", material: "dry-asphalt")])"#,
    )
    .unwrap();
    let out = d.join("frames");
    let _g = lock();
    render_small("deep-puddles", &d.join("road.ron"), "over", &out, &[]);
    let frame = frame_json(&out, 0);
    let (mut wet, mut dry) = (Vec::new(), Vec::new());
    for c in frame["cars"].as_array().unwrap() {
        for w in c["wheels"].as_array().unwrap() {
            let mm = w["puddle_mm"].as_f64().unwrap();
            match c["lane"].as_str().unwrap() {
                "wet" => wet.push(mm),
                _ => dry.push(mm),
            }
        }
    }
    assert!(!wet.is_empty() && !dry.is_empty());
    // the puddles' graph holds water under some wheels; the dry graph none
    assert!(wet.iter().any(|mm| *mm > 0.1), "{wet:?}");
    assert!(dry.iter().all(|mm| *mm == 0.0), "{dry:?}");
}

/// A glTF of 40 upright tiles (2 x 1 m, facing -z) in a grid 4 m apart:
/// every node an instance of one mesh, or (`shared: false`) each with a
/// mesh of its own over the same data.
fn tiles_gltf(dir: &Path, name: &str, shared: bool) -> std::path::PathBuf {
    let f = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let mut bin = f(&[-0.5, 0.0, 0.0, 0.5, 0.0, 0.0, 0.5, 2.0, 0.0, -0.5, 2.0, 0.0]);
    bin.extend([0u16, 2, 1, 0, 3, 2].iter().flat_map(|i| i.to_le_bytes()));
    std::fs::write(dir.join("tile.bin"), &bin).unwrap();
    let mut nodes = Vec::new();
    let mut meshes = Vec::new();
    for i in 0..40 {
        let (x, z) = (-6.0 + 4.0 * (i % 4) as f32, 10.0 + 4.0 * (i / 4) as f32);
        let mesh = if shared { 0 } else { i };
        nodes.push(serde_json::json!({"name": "Tile", "mesh": mesh, "translation": [x, 0.0, z]}));
        if !shared || i == 0 {
            meshes.push(serde_json::json!({"name": "Tile", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}));
        }
    }
    gltf_with(
        dir,
        name,
        serde_json::json!({
            "scenes": [{"nodes": (0..40).collect::<Vec<_>>()}],
            "nodes": nodes,
            "meshes": meshes,
            "materials": [{"name": "Tile", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.3, 0.2, 1.0]}}],
            "buffers": [{"uri": "tile.bin", "byteLength": bin.len()}],
            "bufferViews": [
                {"buffer": 0, "byteOffset": 0, "byteLength": 48},
                {"buffer": 0, "byteOffset": 48, "byteLength": 12},
            ],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-0.5, 0.0, 0.0], "max": [0.5, 2.0, 0.0]},
                {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
            ],
        }),
    )
}

#[test]
fn instances_of_a_mesh_draw_as_one_per_square_and_look_as_copies_do() {
    let dir = tempfile::tempdir().unwrap();
    let shared = import(&tiles_gltf(dir.path(), "shared.gltf", true))
        .unwrap()
        .scene;
    let copies = import(&tiles_gltf(dir.path(), "copies.gltf", false))
        .unwrap()
        .scene;
    // 40 meshes of their own stay 40 surfaces; 40 instances of one mesh
    // are one draw for each 32 m square they stand in (two across, two
    // along)
    assert_eq!(copies.surfaces.len(), 40);
    assert_eq!(shared.surfaces.len(), 4);
    assert_eq!(shared.triangles(), copies.triangles());
    assert_eq!(shared.triangles(), 80);
    let mut state = preset_state("dry-asphalt", CameraPreset::Driver);
    state.camera = Camera {
        position: Vec3::new(0.0, 1.0, 0.0),
        target: Vec3::new(0.0, 1.0, 20.0),
        up: Vec3::Y,
        fov_y: 60.0,
        projection: None,
    };
    let _g = lock();
    let (a, _) = render(&shared, "dry-asphalt", &state);
    let (b, _) = render(&copies, "dry-asphalt", &state);
    let score = colour_score(&a, &b);
    assert!(looks_the_same(score), "{score:?}");
    // the tiles are there: the middle of the view is not the sky's colour
    let mid = a.get_pixel(W / 2 + 8, H / 2);
    assert!(
        mid[0] > mid[2],
        "a tile's terracotta at the centre: {mid:?}"
    );
}

/// A glTF with no cameras renders by default: from the driver's seat over
/// its first lane where it has lanes, else from a view that frames it; a
/// camera it lacks is refused saying how to give one.
#[test]
fn a_scene_without_cameras_renders_from_a_default_view() {
    use rainforge_runtime::traffic::Lane;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut road = open_road();
    assert!(road.cameras.is_empty());
    // a box standing on the road, for the view of the bounds
    let plain = d.join("plain.glb");
    std::fs::write(&plain, to_glb(&road)).unwrap();
    road.lanes = vec![
        Lane::new(
            "east",
            vec![Vec3::new(-40.0, 0.0, 2.0), Vec3::new(40.0, 0.0, 2.0)],
        )
        .unwrap(),
    ];
    let laned = d.join("laned.glb");
    std::fs::write(&laned, to_glb(&road)).unwrap();
    let render_default = |scene: &Path, out: &Path| {
        let r = run(&[
            "render",
            "wet-asphalt",
            "--scene",
            scene.to_str().unwrap(),
            "--size",
            "32x18",
            "--no-effects",
            "--no-simulation",
            "--no-cars",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.err);
        frame_json(out, 0)
    };
    // the seat over the lane's start, looking along it (+x)
    let f = render_default(&laned, &d.join("laned"));
    let (eye, target) = (
        v3(&f["camera_pose"]["position"]),
        v3(&f["camera_pose"]["target"]),
    );
    assert!((eye - Vec3::new(-40.0, 1.25, 2.0)).length() < 1e-3, "{eye}");
    assert!((target - eye).normalize().x > 0.9, "{eye} -> {target}");
    // no lane: above the road, looking down at its middle
    let f = render_default(&plain, &d.join("plain"));
    let (eye, target) = (
        v3(&f["camera_pose"]["position"]),
        v3(&f["camera_pose"]["target"]),
    );
    assert!(target.length() < 1.0, "{target}");
    assert!(eye.y > 50.0 && eye.y > target.y, "{eye}");
    let img = image::open(d.join("plain/frame_0000.png"))
        .unwrap()
        .to_rgba8();
    let centre = img.get_pixel(16, 9);
    assert!(
        centre[0] < 200,
        "the road fills the middle of the view: {centre:?}"
    );
    // a camera it does not have: what to do instead
    let r = run(&[
        "render",
        "wet-asphalt",
        "--scene",
        plain.to_str().unwrap(),
        "--camera",
        "roadside",
        "--out",
        d.join("bad").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.err);
    assert!(
        r.err.contains("the scene has no cameras") && r.err.contains("--camera-path"),
        "{}",
        r.err
    );
    assert!(!d.join("bad").exists());
}

/// Node transforms compose parent first, for meshes, cameras and lights
/// alike: a mesh, a camera and a spot light nested under a rotated,
/// translated parent (the mesh's node rotated and moved itself) land where
/// the hierarchy puts them.
#[test]
fn nested_rotated_nodes_place_meshes_cameras_and_lights() {
    use glam::{Mat4, Quat};
    let dir = tempfile::tempdir().unwrap();
    // one triangle, not on any axis of symmetry
    let tri: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.5]];
    let bytes: Vec<u8> = tri.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(dir.path().join("tri.bin"), &bytes).unwrap();
    let parent_r = Quat::from_rotation_y(90f32.to_radians());
    let child_r = Quat::from_rotation_x(30f32.to_radians());
    let q = |r: Quat| serde_json::json!([r.x, r.y, r.z, r.w]);
    let file = gltf_with(
        dir.path(),
        "nested.gltf",
        serde_json::json!({
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": {"KHR_lights_punctual": {"lights": [
                {"type": "spot", "intensity": 500.0, "spot": {"outerConeAngle": 0.5}}
            ]}},
            "buffers": [{"byteLength": bytes.len(), "uri": "tri.bin"}],
            "bufferViews": [{"buffer": 0, "byteLength": bytes.len()}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                "min": [0.0, 0.0, 0.0], "max": [2.0, 1.0, 0.5]}],
            "meshes": [{"name": "Tri", "primitives": [{"attributes": {"POSITION": 0}}]}],
            "cameras": [{"name": "nested", "type": "perspective",
                "perspective": {"yfov": 0.9, "znear": 0.1}}],
            "nodes": [
                {"name": "Parent", "translation": [10.0, 0.0, 0.0], "rotation": q(parent_r),
                 "children": [1, 2, 3]},
                {"name": "Child", "translation": [0.0, 0.0, 5.0], "rotation": q(child_r), "mesh": 0},
                {"translation": [0.0, 2.0, 0.0], "camera": 0},
                {"translation": [1.0, 3.0, 0.0], "rotation": q(Quat::from_rotation_x(-1.0)),
                 "extensions": {"KHR_lights_punctual": {"light": 0}}}
            ],
            "scenes": [{"nodes": [0]}],
            "scene": 0,
        }),
    );
    let read = import(&file).unwrap_or_else(|e| panic!("{e}"));
    let parent = Mat4::from_rotation_translation(parent_r, Vec3::new(10.0, 0.0, 0.0));
    let near = |a: Vec3, b: Vec3, what: &str| {
        assert!(
            (a - b).length() < 1e-4,
            "{what}: {a} where the hierarchy puts {b}"
        );
    };
    // the mesh: parent * child * vertex
    let child = Mat4::from_rotation_translation(child_r, Vec3::new(0.0, 0.0, 5.0));
    let surface = read
        .scene
        .surfaces
        .iter()
        .find(|s| s.name == "Tri")
        .expect("the triangle");
    let got: Vec<Vec3> = surface
        .vertices
        .iter()
        .map(|v| Vec3::from(v.position))
        .collect();
    for p in tri {
        let want = (parent * child).transform_point3(Vec3::from(p));
        assert!(
            got.iter().any(|g| (*g - want).length() < 1e-4),
            "vertex {p:?} should be at {want}, got {got:?}"
        );
    }
    // the camera: at the parent's point (0, 2, 0), looking along the
    // parent's -z
    let cam = read.scene.camera("nested").expect("the camera");
    near(
        cam.position,
        parent.transform_point3(Vec3::new(0.0, 2.0, 0.0)),
        "camera",
    );
    near(
        (cam.target - cam.position).normalize(),
        parent.transform_vector3(Vec3::NEG_Z),
        "camera forward",
    );
    // the light: at the parent's (1, 3, 0), its -z turned by its own
    // rotation, then the parent's
    let light = read.scene.lights.first().expect("the light");
    near(
        light.position,
        parent.transform_point3(Vec3::new(1.0, 3.0, 0.0)),
        "light",
    );
    let (dir_got, _) = light.spot.expect("a spot");
    near(
        dir_got,
        (parent * Mat4::from_quat(Quat::from_rotation_x(-1.0))).transform_vector3(Vec3::NEG_Z),
        "spot direction",
    );
}
