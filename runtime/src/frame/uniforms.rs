//! The runtime's uniform blocks, laid out as the WGSL structs they mirror:
//! `FrameUniform` is the contract's `Frame` (`codegen/src/contract.rs`),
//! `LightingUniform` is `Lighting` in `passes/common.wgsl`. A test checks
//! both against naga's layout of the WGSL.

use crate::frame::FrameState;
use crate::scene::Light;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};

pub const MAX_LIGHTS: usize = 12;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct FrameUniform {
    pub(crate) view_proj: [[f32; 4]; 4],
    pub(crate) camera_time: [f32; 4],
    pub(crate) weather: [f32; 4],
    pub(crate) wind: [f32; 4],
    pub(crate) rain: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct LightingUniform {
    pub(crate) inv_view_proj: [[f32; 4]; 4],
    pub(crate) sun_dir: [f32; 4],
    pub(crate) sun_color: [f32; 4],
    pub(crate) sky: [f32; 4],
    pub(crate) fog_color: [f32; 4],
    pub(crate) params: [f32; 4],
    pub(crate) ambient_up: [f32; 4],
    pub(crate) ambient_horizon: [f32; 4],
    pub(crate) ambient_ground: [f32; 4],
    pub(crate) lights_pos: [[f32; 4]; MAX_LIGHTS],
    pub(crate) lights_color: [[f32; 4]; MAX_LIGHTS],
    pub(crate) lights_dir: [[f32; 4]; MAX_LIGHTS],
}

/// The frame uniform for the camera, and for the camera mirrored in the
/// road's plane y = `mirror_y` (the reflection pass).
pub(crate) fn frame_uniforms(
    f: &FrameState,
    width: u32,
    height: u32,
    mirror_y: f32,
) -> (FrameUniform, FrameUniform) {
    let vp = f.camera.view_proj(width as f32 / height as f32);
    let cam = f.camera.position;
    let (weather, wind, rain) = f.weather_block().packed(0.0, [0.0, 0.0]);
    let frame = FrameUniform {
        view_proj: mat(vp),
        camera_time: [cam.x, cam.y, cam.z, f.time],
        weather,
        wind,
        rain,
    };
    let mirror = Mat4::from_translation(Vec3::new(0.0, 2.0 * mirror_y, 0.0))
        * Mat4::from_scale(Vec3::new(1.0, -1.0, 1.0));
    let reflected = FrameUniform {
        view_proj: mat(vp * mirror),
        camera_time: [cam.x, 2.0 * mirror_y - cam.y, cam.z, f.time],
        weather,
        wind,
        rain,
    };
    (frame, reflected)
}

/// The lighting uniform: sun, sky, fog, ambient and the [`MAX_LIGHTS`]
/// lights nearest the camera of those lit in this frame.
pub(crate) fn lighting_uniform<'a>(
    f: &FrameState,
    all_lights: impl Iterator<Item = &'a Light>,
    width: u32,
    height: u32,
) -> LightingUniform {
    let (w, h) = (width, height);
    let vp = f.camera.view_proj(w as f32 / h as f32);
    let cam = f.camera.position;
    let mut lights: Vec<&Light> = all_lights.filter(|l| f.night || !l.night_only).collect();
    lights.sort_by(|a, b| {
        let (da, db) = (
            a.position.distance_squared(cam),
            b.position.distance_squared(cam),
        );
        da.total_cmp(&db)
    });
    lights.truncate(MAX_LIGHTS);
    let mut u = LightingUniform::zeroed();
    u.inv_view_proj = mat(vp.inverse());
    let (mode, _, sun_intensity) = sky_params(f);
    u.sun_dir = Vec4::from((f.sun_dir.normalize(), sun_intensity)).to_array();
    u.sun_color = [1.0, 0.95, 0.88, mode];
    let exposure = exposure_of(f);
    let ambient = if f.night {
        1.0
    } else {
        1.0 - 0.2 * f.cloudiness
    };
    u.sky = [
        f.cloudiness.clamp(0.0, 1.0),
        exposure,
        f.extinction.max(0.0),
        ambient,
    ];
    let fog = if f.night {
        [0.012, 0.011, 0.012]
    } else {
        [
            0.55 * (1.0 - 0.2 * f.cloudiness),
            0.58 * (1.0 - 0.2 * f.cloudiness),
            0.62 * (1.0 - 0.2 * f.cloudiness),
        ]
    };
    // w: the height of the road's plane, which the planar reflection
    // mirrors (the renderer sets it from its scene)
    u.fog_color = [fog[0], fog[1], fog[2], 0.0];
    let sky = |d: Vec3| sky_radiance(d, mode, f.cloudiness.clamp(0.0, 1.0), sun_intensity);
    u.ambient_up = Vec4::from((sky(Vec3::Y), 0.0)).to_array();
    u.ambient_horizon = Vec4::from((sky(Vec3::new(0.7, 0.1, 0.7).normalize()), 0.0)).to_array();
    let night_ground = if f.night {
        Vec3::new(0.004, 0.0035, 0.003)
    } else {
        Vec3::ZERO
    };
    let ground = Vec3::new(0.12, 0.115, 0.11) * (0.3 + 0.7 * sun_intensity) + night_ground;
    u.ambient_ground = Vec4::from((ground, 0.0)).to_array();
    u.params = [
        lights.len() as f32,
        if f.reflections { 1.0 } else { 0.0 },
        0.35,
        1.0 / h as f32,
    ];
    for (i, l) in lights.iter().enumerate() {
        u.lights_pos[i] = [l.position.x, l.position.y, l.position.z, l.range];
        let (dir, cone) = l.spot.unwrap_or((Vec3::NEG_Y, -2.0));
        u.lights_color[i] = [l.color.x, l.color.y, l.color.z, cone];
        u.lights_dir[i] = [dir.x, dir.y, dir.z, 0.0];
    }
    u
}

/// The exposure a frame's radiance is scaled by before the tone curve.
pub fn exposure_of(f: &FrameState) -> f32 {
    if f.night {
        2.5
    } else {
        1.1 + 0.5 * f.cloudiness
    }
}

/// The sky of a frame as `sky_radiance` of `common.wgsl` sees it: (mode,
/// cloudiness, sun intensity).
pub fn sky_params(f: &FrameState) -> (f32, f32, f32) {
    let sun_intensity = if f.night {
        0.0
    } else {
        (f.sun_dir.y * 4.0).clamp(0.0, 1.0) * 1.1
    };
    let mode = if f.night {
        2.0
    } else if f.cloudiness >= 0.75 {
        1.0
    } else {
        0.0
    };
    (mode, f.cloudiness.clamp(0.0, 1.0), sun_intensity)
}

/// The WGSL `sky_radiance` of `common.wgsl` evaluated on the GPU for
/// directions `dirs` under frame `f` (for comparing with [`sky_radiance`]).
#[doc(hidden)]
pub fn wgsl_sky(
    gpu: &crate::gpu::Gpu,
    f: &FrameState,
    dirs: &[Vec3],
) -> Result<Vec<Vec3>, crate::gpu::RenderError> {
    use wgpu::util::DeviceExt;
    let device = &gpu.device;
    let n = dirs.len() as u32;
    let src = format!(
        "{}{}{}\n@group(1) @binding(0) var<storage, read> dirs: array<vec4<f32>>;\n\
         @fragment\nfn fs_sky_probe(s: Screen) -> @location(0) vec4<f32> {{\n    \
         return vec4<f32>(sky_radiance(dirs[u32(s.position.x)].xyz), 1.0);\n}}\n",
        rainforge_codegen::contract::PRELUDE,
        crate::frame::COMMON,
        crate::frame::FULLSCREEN
    );
    gpu.checked("the sky probe", || {
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[crate::gpu::uniform_entry(0), crate::gpu::uniform_entry(1)],
        });
        let dirs_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sky probe"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let module = crate::gpu::module(device, "sky probe", src);
        let pipeline = crate::gpu::pipeline(
            device,
            crate::gpu::PipelineSpec {
                label: "sky probe",
                module: &module,
                vs: "vs_fullscreen",
                fs: "fs_sky_probe",
                buffers: &[],
                layouts: &[Some(&frame_layout), Some(&dirs_layout)],
                targets: &[crate::gpu::target(wgpu::TextureFormat::Rgba32Float)],
                depth: None,
            },
        );
        let (frame, _) = frame_uniforms(f, n, 1, 0.0);
        let lighting = lighting_uniform(f, std::iter::empty(), n, 1);
        let buf = |label, bytes: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage,
            })
        };
        let fb = buf(
            "frame",
            bytemuck::bytes_of(&frame),
            wgpu::BufferUsages::UNIFORM,
        );
        let lb = buf(
            "lighting",
            bytemuck::bytes_of(&lighting),
            wgpu::BufferUsages::UNIFORM,
        );
        let d: Vec<[f32; 4]> = dirs.iter().map(|d| [d.x, d.y, d.z, 0.0]).collect();
        let db = buf(
            "dirs",
            bytemuck::cast_slice(&d),
            wgpu::BufferUsages::STORAGE,
        );
        let g0 = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &frame_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: fb.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: lb.as_entire_binding(),
                },
            ],
        });
        let g1 = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &dirs_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: db.as_entire_binding(),
            }],
        });
        let target = crate::targets::texture(
            device,
            "sky probe",
            n,
            1,
            wgpu::TextureFormat::Rgba32Float,
            wgpu::TextureUsages::COPY_SRC,
        );
        let view = target.create_view(&Default::default());
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass =
                crate::gpu::begin(&mut enc, "sky probe", &[crate::gpu::clear(&view)], None);
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &g0, &[]);
            pass.set_bind_group(1, &g1, &[]);
            pass.draw(0..3, 0..1);
        }
        gpu.queue.submit([enc.finish()]);
        target
    })
    .and_then(|target| crate::gpu::read_texture(gpu, &target, n, 1, 16))
    .map(|bytes| {
        bytes
            .chunks_exact(16)
            .map(|c| {
                let x = |i: usize| f32::from_le_bytes(c[4 * i..4 * i + 4].try_into().unwrap());
                Vec3::new(x(0), x(1), x(2))
            })
            .collect()
    })
}

/// The sky of `common.wgsl` without the sun's disk and glow, for the
/// ambient light computed once per frame. `mode`: 0 day, 1 overcast, 2 night.
/// The same formulas as the WGSL (a test compares them on the GPU).
pub fn sky_radiance(d: Vec3, mode: f32, cloud: f32, sun_intensity: f32) -> Vec3 {
    let up = d.y;
    if mode > 1.5 {
        let g = 1.0 - up.abs().clamp(0.0, 1.0);
        let g2 = g * g;
        let glow = Vec3::new(0.012, 0.009, 0.006) * (g2 * g2 * g2);
        return Vec3::new(0.002, 0.0025, 0.005)
            .lerp(Vec3::new(0.0006, 0.0008, 0.002), up.clamp(0.0, 1.0))
            + glow;
    }
    let h = up.clamp(0.0, 1.0).sqrt();
    let clear = Vec3::new(0.75, 0.82, 0.92).lerp(Vec3::new(0.22, 0.4, 0.78), h) * 0.6;
    let overcast = Vec3::new(0.62, 0.64, 0.68) * (0.55 + 0.45 * up.clamp(0.0, 1.0)) * 0.55;
    let col = clear.lerp(overcast, cloud);
    if up < 0.0 {
        return col.lerp(
            Vec3::new(0.18, 0.17, 0.16) * (0.4 + 0.6 * sun_intensity),
            (-up * 8.0).clamp(0.0, 1.0),
        );
    }
    col
}

fn mat(m: Mat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    /// (size, member offsets) of a struct in naga's layout of `wgsl`.
    pub(crate) fn naga_layout(wgsl: &str, name: &str) -> (u32, Vec<(String, u32)>) {
        let module = naga::front::wgsl::parse_str(wgsl).expect("the runtime's WGSL parses");
        let (_, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name}"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{name} is not a struct")
        };
        (
            *span,
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
        )
    }

    #[test]
    fn uniform_structs_match_the_wgsl_layout() {
        // the frame's own WGSL, which declares both
        let wgsl = &format!(
            "{}{}",
            rainforge_codegen::contract::PRELUDE,
            super::super::COMMON
        );
        let (size, members) = naga_layout(wgsl, "Lighting");
        assert_eq!(size as usize, size_of::<LightingUniform>());
        let rust = [
            ("inv_view_proj", offset_of!(LightingUniform, inv_view_proj)),
            ("sun_dir", offset_of!(LightingUniform, sun_dir)),
            ("sun_color", offset_of!(LightingUniform, sun_color)),
            ("sky", offset_of!(LightingUniform, sky)),
            ("fog_color", offset_of!(LightingUniform, fog_color)),
            ("params", offset_of!(LightingUniform, params)),
            ("ambient_up", offset_of!(LightingUniform, ambient_up)),
            (
                "ambient_horizon",
                offset_of!(LightingUniform, ambient_horizon),
            ),
            (
                "ambient_ground",
                offset_of!(LightingUniform, ambient_ground),
            ),
            ("lights_pos", offset_of!(LightingUniform, lights_pos)),
            ("lights_color", offset_of!(LightingUniform, lights_color)),
            ("lights_dir", offset_of!(LightingUniform, lights_dir)),
        ];
        let rust: Vec<(String, u32)> = rust
            .iter()
            .map(|(n, o)| (n.to_string(), *o as u32))
            .collect();
        assert_eq!(members, rust);

        let (size, members) = naga_layout(wgsl, "Frame");
        assert_eq!(size as usize, size_of::<FrameUniform>());
        let rust = [
            ("view_proj", offset_of!(FrameUniform, view_proj)),
            ("camera_time", offset_of!(FrameUniform, camera_time)),
            ("weather", offset_of!(FrameUniform, weather)),
            ("wind", offset_of!(FrameUniform, wind)),
            ("rain", offset_of!(FrameUniform, rain)),
        ];
        let rust: Vec<(String, u32)> = rust
            .iter()
            .map(|(n, o)| (n.to_string(), *o as u32))
            .collect();
        assert_eq!(members, rust);
        // the array lengths agree with MAX_LIGHTS
        assert!(wgsl.contains(&format!("const MAX_LIGHTS: u32 = {MAX_LIGHTS}u;")));
    }
}
