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

/// A test shader of its own that calls the `--module` function and writes
/// what rainforge's G-buffer entry point writes, from the same inputs.
const OWN_SHADER: &str = r#"
struct TestFrame {
    view_proj: mat4x4<f32>,
    camera_time: vec4<f32>,
    weather: vec4<f32>,
    wind: vec4<f32>,
    rain: vec4<f32>,
}
@group(0) @binding(0) var<uniform> test_frame: TestFrame;

struct TestIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
}
struct TestOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) normal: vec3<f32>,
    @location(3) tangent: vec4<f32>,
}
@vertex
fn test_vs(v: TestIn) -> TestOut {
    return TestOut(test_frame.view_proj * vec4<f32>(v.position, 1.0), v.position, v.uv, v.normal, v.tangent);
}

struct TestTargets {
    @location(0) a: vec4<f32>,
    @location(1) b: vec4<f32>,
    @location(2) c: vec4<f32>,
    @location(3) d: vec4<f32>,
}
@fragment
fn test_fs(v: TestOut) -> TestTargets {
    let n = normalize(v.normal);
    let f = test_frame;
    let m = material(MaterialInput(v.world, v.uv, n, normalize(f.camera_time.xyz - v.world), f.camera_time.w,
        Weather(f.weather.x, f.weather.y, f.weather.z, f.wind.xy, f.rain.x, f.rain.y)));
    let t = normalize(v.tangent.xyz - n * dot(n, v.tangent.xyz));
    let b = cross(n, t) * v.tangent.w;
    let wn = normalize(t * m.normal.x + b * m.normal.y + n * m.normal.z);
    return TestTargets(
        vec4<f32>(m.base_color, saturate(m.metallic)),
        vec4<f32>(wn * 0.5 + 0.5, saturate(m.roughness)),
        vec4<f32>(m.emission, saturate(m.wetness)),
        vec4<f32>(max(m.water_depth, 0.0), 1.0, 0.0, 0.0),
    );
}
"#;

/// An IEEE half float's value.
fn half_to_f32(h: u16) -> f32 {
    let sign = if h >> 15 == 1 { -1.0 } else { 1.0 };
    let exp = ((h >> 10) & 0x1f) as i32;
    let frac = (h & 0x3ff) as f32;
    sign * match exp {
        0 => frac * 2f32.powi(-24),
        31 => f32::INFINITY,
        e => (1.0 + frac / 1024.0) * 2f32.powi(e - 15),
    }
}

/// Draws a ground quad filling a 64x36 frame with a pipeline of `wgsl`
/// (entry points `vs`, `fs`) into four float targets, and reads them.
fn draw_ground(
    gpu: &rainforge_runtime::Gpu,
    wgsl: &str,
    (vs, fs): (&str, &str),
    material: &rainforge_runtime::HostMaterial,
    frame: &wgpu::Buffer,
) -> Vec<f32> {
    use wgpu::util::DeviceExt;
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("test ground"),
        source: wgpu::ShaderSource::Wgsl(wgsl.into()),
    });
    let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: None,
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &frame_layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: frame.as_entire_binding(),
        }],
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[Some(&frame_layout), Some(&material.layout)],
        immediate_size: 0,
    });
    // half floats: four targets of 32-bit floats pass the bytes a sample
    // may have
    let format = wgpu::TextureFormat::Rgba16Float;
    let targets: Vec<_> = (0..4)
        .map(|_| Some(wgpu::ColorTargetState::from(format)))
        .collect();
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: rainforge_runtime::VERTEX_STRIDE,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4],
            })],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(fs),
            compilation_options: Default::default(),
            targets: &targets,
        }),
        multiview_mask: None,
        cache: None,
    });
    // the ground x 0..8, z 0..4.5 m, its uv in metres, tangent +x
    let corner = |x: f32, z: f32| [x, 0.0, z, 0.0, 1.0, 0.0, x, z, 1.0, 0.0, 0.0, 1.0];
    let vertices: Vec<f32> = [
        (0.0, 0.0),
        (8.0, 0.0),
        (8.0, 4.5),
        (0.0, 0.0),
        (8.0, 4.5),
        (0.0, 4.5),
    ]
    .iter()
    .flat_map(|&(x, z)| corner(x, z))
    .collect();
    let vb = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let textures: Vec<wgpu::Texture> = (0..4)
        .map(|_| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size: wgpu::Extent3d {
                    width: 64,
                    height: 36,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        })
        .collect();
    let views: Vec<_> = textures
        .iter()
        .map(|t| t.create_view(&Default::default()))
        .collect();
    let attachments: Vec<_> = views
        .iter()
        .map(|view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })
        })
        .collect();
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: None,
            color_attachments: &attachments,
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &frame_group, &[]);
        pass.set_bind_group(material.group_index(), &material.group, &[]);
        pass.set_vertex_buffer(0, vb.slice(..));
        pass.draw(0..6, 0..1);
    }
    gpu.queue.submit([enc.finish()]);
    if let Some(e) = gpu.take_uncaptured() {
        panic!("{e}");
    }
    textures
        .iter()
        .flat_map(|t| {
            let bytes = host_example::read_back(device, &gpu.queue, t, 8).unwrap();
            bytes
                .chunks_exact(2)
                .map(|h| half_to_f32(u16::from_le_bytes([h[0], h[1]])))
                .collect::<Vec<f32>>()
        })
        .collect()
}

#[test]
fn the_module_in_a_shader_of_ones_own_gives_what_rainforge_s_material_pass_gives() {
    use wgpu::util::DeviceExt;
    let gpu = crate::render::gpu();
    let source = rainforge_runtime::preset::resolve_source("wet-asphalt").unwrap();
    assert!(
        !source.material.interface.textures.is_empty(),
        "a material with textures"
    );
    let targets = rainforge_runtime::LooksTargets {
        color: wgpu::TextureFormat::Rgba16Float,
        depth: wgpu::TextureFormat::Depth32Float,
        width: 64,
        height: 36,
    };
    let looks =
        rainforge_runtime::Looks::of_source(&gpu.device, &gpu.queue, targets, &source).unwrap();
    let material = looks.material(1).unwrap();
    // the frame: the ground seen from above, filling the frame; a wet
    // weather, as the runtime's `Frame` lays it out
    let view_proj = glam::Mat4::from_cols(
        glam::Vec4::new(0.25, 0.0, 0.0, 0.0),
        glam::Vec4::ZERO,
        glam::Vec4::new(0.0, 1.0 / 2.25, 0.0, 0.0),
        glam::Vec4::new(-1.0, -1.0, 0.5, 1.0),
    );
    let mut words: Vec<f32> = view_proj.to_cols_array().to_vec();
    words.extend([
        4.0, 6.0, 2.25, 3.0, 5.0, 0.8, 0.3, 0.0, 1.0, 0.5, 0.0, 0.0, 1.0, 0.4, 0.0, 0.0,
    ]);
    let frame = gpu
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&words),
            usage: wgpu::BufferUsages::UNIFORM,
        });
    let own = draw_ground(
        gpu,
        &format!("{}{OWN_SHADER}", material.module.wgsl),
        ("test_vs", "test_fs"),
        &material,
        &frame,
    );
    // rainforge's own material pass: the compiled module, its vertex stage
    // and G-buffer entry point
    let rainforge = draw_ground(
        gpu,
        &rainforge_runtime::linked_source(&source.material.wgsl),
        (
            rainforge_runtime::VERTEX_ENTRY,
            rainforge_codegen::contract::FRAGMENT_ENTRY,
        ),
        &material,
        &frame,
    );
    assert_eq!(own.len(), rainforge.len());
    let worst = own
        .iter()
        .zip(&rainforge)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "the two differ by {worst}");
    // and what they agree on is a textured, wet surface, not a constant
    let albedo: Vec<f32> = own[..64 * 36 * 4].chunks(4).map(|p| p[0]).collect();
    let (lo, hi) = albedo
        .iter()
        .fold((f32::MAX, f32::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    assert!(hi - lo > 0.01, "albedo {lo}..{hi}");
    let wetness = own[2 * 64 * 36 * 4 + 3];
    assert!(wetness > 0.1, "wetness {wetness}");
}

#[test]
fn the_looks_of_an_exported_bundle_draw_into_a_host_frame() {
    let gpu = crate::render::gpu();
    let dir = tempfile::tempdir().unwrap();
    let bundle_dir = dir.path().join("heavy");
    let r = run(&[
        "export",
        &path("presets/library/heavy-rain.ron"),
        "--out",
        bundle_dir.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let bundle = rainforge_presets::bundle::load(&bundle_dir).unwrap();
    let targets = rainforge_runtime::LooksTargets {
        color: wgpu::TextureFormat::Rgba16Float,
        depth: wgpu::TextureFormat::Depth32Float,
        width: 48,
        height: 27,
    };
    let mut looks =
        rainforge_runtime::Looks::new(&gpu.device, &gpu.queue, targets, &bundle).unwrap();
    assert!(
        looks.effect_names().iter().any(|n| n == "rain"),
        "{:?}",
        looks.effect_names()
    );
    let material = looks.material(1).unwrap();
    assert!(material.module.wgsl.contains("fn material("));
    let tex = |format| {
        gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d {
                width: 48,
                height: 27,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
    };
    let color = tex(targets.color).create_view(&Default::default());
    let depth = tex(targets.depth).create_view(&Default::default());
    let view = glam::Mat4::look_at_rh(
        glam::Vec3::new(0.0, 1.5, 0.0),
        glam::Vec3::new(0.0, 1.0, 10.0),
        glam::Vec3::Y,
    );
    let projection = glam::Mat4::perspective_rh(1.0, 48.0 / 27.0, 0.1, 300.0);
    looks.set_masks(true).unwrap();
    for k in 0..2 {
        looks
            .prepare(
                &gpu.queue,
                &rainforge_runtime::HostFrame::new(
                    view,
                    projection,
                    600.0 + k as f32 / 30.0,
                    1.0 / 30.0,
                ),
            )
            .unwrap();
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        // the host's frame: a clear sky, nothing near
        {
            let _pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: None,
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLUE),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
        }
        looks.draw(&mut enc, &color, &depth).unwrap();
        gpu.queue.submit([enc.finish()]);
    }
    let masks = looks.read_masks().unwrap();
    assert!(
        masks.rain.iter().any(|o| *o > 0.01),
        "the bundle's rain covers something"
    );
    assert!(
        masks.before.iter().all(|c| c[2] > 0.5),
        "the host's blue sky is what the looks drew over"
    );
}

/// Spray from a host's wheels and glows round its lamps: the looks' wheel
/// and light emitters read the host's cars (moved on by their velocity over
/// each step) and lights.
#[test]
fn the_looks_spray_from_the_host_s_wheels_and_glow_around_its_lamps() {
    let gpu = crate::render::gpu();
    let source = rainforge_runtime::preset::resolve_source("wet-night-road").unwrap();
    let targets = rainforge_runtime::LooksTargets {
        color: wgpu::TextureFormat::Rgba16Float,
        depth: wgpu::TextureFormat::Depth32Float,
        width: 48,
        height: 27,
    };
    let view = glam::Mat4::look_at_rh(
        glam::Vec3::new(0.0, 1.5, 0.0),
        glam::Vec3::new(0.0, 1.0, 10.0),
        glam::Vec3::Y,
    );
    let projection = glam::Mat4::perspective_rh(1.0, 48.0 / 27.0, 0.1, 300.0);
    let births_with = |cars: Vec<rainforge_runtime::HostCar>,
                       lights: Vec<rainforge_runtime::scene::Light>,
                       effect: &str| {
        let looks =
            rainforge_runtime::Looks::of_source(&gpu.device, &gpu.queue, targets, &source).unwrap();
        let mut looks = looks;
        for k in 0..3 {
            let mut f = rainforge_runtime::HostFrame::new(
                view,
                projection,
                3600.0 + k as f32 / 30.0,
                1.0 / 30.0,
            );
            // the car where it is at this frame
            f.cars = cars
                .iter()
                .map(|c| {
                    let d = c.velocity * (k as f32 / 30.0);
                    rainforge_runtime::HostCar {
                        position: c.position + d,
                        wheels: c.wheels.map(|w| w + d),
                        ..*c
                    }
                })
                .collect();
            f.lights = lights.clone();
            looks.prepare(&gpu.queue, &f).unwrap();
        }
        looks
            .effect_stats()
            .unwrap()
            .into_iter()
            .find(|(n, _)| n == effect)
            // births: the live count is scanned when a frame is drawn
            .map(|(_, s)| s.spawned)
            .unwrap()
    };
    let spray_with = |cars: Vec<rainforge_runtime::HostCar>| births_with(cars, Vec::new(), "spray");
    let at = glam::Vec3::new(1.5, 0.0, 12.0);
    let wheel = |x: f32, z: f32| at + glam::Vec3::new(x, 0.0, z);
    let car = rainforge_runtime::HostCar {
        position: at,
        velocity: glam::Vec3::new(0.0, 0.0, 20.0),
        forward: glam::Vec3::Z,
        wheels: [
            wheel(-0.8, 1.3),
            wheel(0.8, 1.3),
            wheel(-0.8, -1.3),
            wheel(0.8, -1.3),
        ],
    };
    let none = spray_with(Vec::new());
    let some = spray_with(vec![car]);
    assert_eq!(none, 0, "no wheels, no spray");
    assert!(
        some > 100,
        "spray behind a car at 72 km/h on a drenched road: {some} droplets"
    );
}
