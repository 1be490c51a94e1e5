//! The looks in another renderer: `compile --module` (the material as a
//! function for a host's shaders) and `Looks` (the effects and fog drawn
//! into a host's frame), through the example host in `examples/host/`.

use crate::cli::run;
use std::sync::OnceLock;

#[path = "../../examples/host/host.rs"]
#[allow(dead_code)]
mod host_example;

fn path(rel: &str) -> String {
    crate::root().join(rel).display().to_string()
}

#[test]
fn compile_module_writes_a_function_and_its_interface() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("puddles.wgsl");
    let r = run(&[
        "compile",
        &path("examples/puddles.ron"),
        "--module",
        "--group",
        "2",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let wgsl = std::fs::read_to_string(&out).unwrap();
    assert!(wgsl.contains("fn material(surface: MaterialInput) -> MaterialOutput"));
    for runtime in [
        "fn fs_material",
        "var<uniform> frame",
        "struct GBuffer",
        "@group(0)",
        "@group(1)",
    ] {
        assert!(!wgsl.contains(runtime), "{runtime} is rainforge's own");
    }
    let json = crate::json_file(&dir.path().join("puddles.wgsl.json"));
    assert_eq!(json["group"], 2);
    let bindings = json["bindings"].as_array().unwrap();
    // every declaration is one the interface lists, at its number
    assert_eq!(wgsl.matches("@group(2) @binding(").count(), bindings.len());
    for b in bindings {
        let decl = format!("@group(2) @binding({}) var", b["binding"]);
        let line = wgsl
            .lines()
            .find(|l| l.starts_with(&decl))
            .unwrap_or_else(|| panic!("{decl}"));
        assert!(line.contains(b["name"].as_str().unwrap()), "{line}");
    }
    assert!(bindings.iter().any(|b| b["resource"] == "ripples"));
    // a shader of the host's own that calls it is a valid module
    let host = format!(
        "{wgsl}\n@fragment\nfn host_fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {{\n    let m = material(MaterialInput(vec3<f32>(p.x, 0.0, p.y), p.xy, vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), 0.0, Weather(5.0, 1.0, 0.5, vec2<f32>(0.0), 1.0, 0.5)));\n    return vec4<f32>(m.base_color, m.roughness);\n}}\n"
    );
    rainforge_codegen::validate_wgsl(&host).unwrap();
    // the same through the other languages' back ends
    for target in ["glsl", "hlsl", "msl"] {
        let r = run(&[
            "compile",
            &path("examples/puddles.ron"),
            "--module",
            "--target",
            target,
        ]);
        assert_eq!(r.code, 0, "{target}: {}", r.err);
        assert!(r.stdout().contains("material"), "{target}");
    }
}

#[test]
fn compile_module_refuses_what_is_no_material_and_spirv() {
    let r = run(&["compile", &path("examples/effects/rain.ron"), "--module"]);
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("rain.ron") && r.err.contains("only a material"),
        "{}",
        r.err
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.spv");
    let r = run(&[
        "compile",
        &path("examples/wet_asphalt.ron"),
        "--module",
        "--target",
        "spirv",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2);
    assert!(r.err.contains("SPIR-V"), "{}", r.err);
    assert!(!out.exists(), "nothing is written");
    let r = run(&["compile", &path("examples/wet_asphalt.ron"), "--group", "2"]);
    assert_eq!(r.code, 2, "--group needs --module: {}", r.err);
}

/// The example host's frames, small: heavy rain with the looks, the same
/// frame without them, and the same ground dry.
struct Frames {
    looks: host_example::Frame,
    plain: host_example::Frame,
    dry: host_example::Frame,
}

fn frames() -> &'static Frames {
    static F: OnceLock<Frames> = OnceLock::new();
    F.get_or_init(|| {
        let _ = crate::render::gpu();
        let o = host_example::Options {
            width: 320,
            height: 180,
            ..Default::default()
        };
        let draw = |o: &host_example::Options| host_example::render(o).expect("the host draws");
        Frames {
            looks: draw(&o),
            plain: draw(&host_example::Options {
                looks: false,
                ..o.clone()
            }),
            dry: draw(&host_example::Options {
                looks: false,
                rain_mm_h: Some(0.0),
                ..o.clone()
            }),
        }
    })
}

fn luminance(p: &image::Rgba<u8>) -> f32 {
    0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32
}

/// The median luminance of the near ground the host draws (beside the
/// block): the wet ground's puddles mirror the sky, the rest darkens.
fn ground_median(f: &host_example::Frame) -> f32 {
    let [x0, _, x1, _] = f.block;
    let (w, h) = f.image.dimensions();
    let mut all = Vec::new();
    // the near third: seen from above, where the wet ground's reflection
    // is weak and its darkening shows
    for y in (h - h / 3)..h {
        for x in (0..w).filter(|x| *x + 2 < x0 || *x > x1 + 2) {
            all.push(luminance(f.image.get_pixel(x, y)));
        }
    }
    all.sort_by(f32::total_cmp);
    all[all.len() / 2]
}

#[test]
fn the_host_draws_its_ground_darker_where_the_material_wets_it() {
    let f = frames();
    let (wet, dry) = (ground_median(&f.plain), ground_median(&f.dry));
    assert!(wet < 0.9 * dry, "wet ground {wet:.1}, dry {dry:.1}");
    // the block is the host's own, not the material's: the same wet or dry
    let [x0, y0, x1, y1] = f.plain.block;
    let mean = |img: &image::RgbaImage| {
        let mut s = 0.0;
        for y in y0 + 2..y1 - 2 {
            for x in x0 + 2..x1 - 2 {
                s += luminance(img.get_pixel(x, y));
            }
        }
        s / ((y1 - y0 - 4) * (x1 - x0 - 4)) as f32
    };
    assert!((mean(&f.plain.image) - mean(&f.dry.image)).abs() < 1.0);
}

/// The share of a rectangle's pixels that a thin bright thing crosses in
/// `with` and not in `without`: brighter than both neighbours across the
/// row by more than a level, in the difference of the two (a uniform
/// haze changes no pixel's standing against its neighbours).
fn streak_share(
    with: &image::RgbaImage,
    without: &image::RgbaImage,
    [x0, y0, x1, y1]: [u32; 4],
) -> f32 {
    let d = |x: u32, y: u32| luminance(with.get_pixel(x, y)) - luminance(without.get_pixel(x, y));
    let mut hits = 0;
    let mut n = 0;
    for y in y0..y1 {
        for x in (x0 + 1)..(x1 - 1) {
            let c = d(x, y);
            if c > d(x - 1, y) + 1.0 && c > d(x + 1, y) + 1.0 {
                hits += 1;
            }
            n += 1;
        }
    }
    hits as f32 / n as f32
}

#[test]
fn the_looks_draw_rain_over_the_host_that_stops_at_its_depth() {
    let f = frames();
    let [x0, _, x1, y1] = f.looks.block;
    // the rows of the block's face below the horizon: the block (6 m
    // away), and the ground beside it at the same rows (farther, with the
    // splashes on it and the drops in front of it)
    let rows = (f.looks.horizon_row + 1, y1 - 1);
    let block = streak_share(
        &f.looks.image,
        &f.plain.image,
        [x0 + 2, rows.0, x1 - 2, rows.1],
    );
    let width = x1 - x0 - 4;
    let open = streak_share(
        &f.looks.image,
        &f.plain.image,
        [2, rows.0, 2 + width, rows.1],
    );
    eprintln!("streaks: block {block}, open ground {open}");
    assert!(
        open > 0.01,
        "streaks and splashes over the open ground: {open}"
    );
    // only drops between the camera and the block cross it
    assert!(block < 0.5 * open, "block {block}, open {open}");
    // the fog: the sky, 3 km away, takes the rain's haze
    let sky = |img: &image::RgbaImage| luminance(img.get_pixel(2, 2));
    assert!((sky(&f.looks.image) - sky(&f.plain.image)).abs() > 3.0);
}

#[test]
fn the_looks_refuse_a_draw_before_a_frame_is_prepared() {
    let gpu = crate::render::gpu();
    let source = rainforge_runtime::preset::resolve_source("wet-asphalt").unwrap();
    let targets = rainforge_runtime::LooksTargets {
        color: wgpu::TextureFormat::Rgba16Float,
        depth: wgpu::TextureFormat::Depth32Float,
        width: 32,
        height: 18,
    };
    let looks =
        rainforge_runtime::Looks::of_source(&gpu.device, &gpu.queue, targets, &source).unwrap();
    let tex = |format, usage| {
        gpu.device
            .create_texture(&wgpu::TextureDescriptor {
                label: None,
                size: wgpu::Extent3d {
                    width: 32,
                    height: 18,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
            .create_view(&Default::default())
    };
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    let color = tex(targets.color, usage);
    let depth = tex(targets.depth, usage);
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    let e = looks
        .draw(&mut enc, &color, &depth)
        .unwrap_err()
        .to_string();
    assert!(e.contains("prepare"), "{e}");
}
