//! Rain on frames recorded elsewhere (`rainforge augment`): a frame's RGB,
//! depth and classes become the host of a preset's [`Looks`].
//!
//! Per frame:
//! 1. the recorded image is taken back to radiance through the inverse of
//!    rainforge's tone curve at the weather's exposure (so a pixel nothing
//!    changes comes out as it went in), and the depth to view-space
//!    positions through the camera's intrinsics;
//! 2. the relight pass ([`RELIGHT`]) wets the road and the pavement with
//!    the preset's material (the `--module` function: what its wet albedo
//!    keeps of its dry one, and the mirror of what the frame shows along
//!    the reflected ray, by the water's Fresnel and the wet gloss), and
//!    writes the frame's depth;
//! 3. the looks draw the fog by that depth and the effects against it:
//!    streaks hidden behind what the depth shows, drops stopping on it,
//!    splashes where it faces up, the lens drops;
//! 4. the result is tone mapped as it came in, with the masks: what the
//!    effects cover (rain, lens) and the wetness and standing water.
//!
//! The camera is the spec's intrinsics; its pose the spec's (a sequence)
//! or the camera over level ground at the height the road pixels say.

#![warn(missing_docs)]

pub mod input;

use crate::gpu::{Gpu, RenderError};
use crate::looks::{HostFrame, HostMaterial, Looks, LooksTargets, Masks};
use glam::{Mat4, Vec3};
use input::FrameInput;
use rainforge_presets::augment::{AugmentSpec, Intrinsics, Role};

/// The relight pass's WGSL (after the material's module).
pub const RELIGHT: &str = include_str!("relight.wgsl");

/// Near and far planes of an augmented frame's projection, m.
pub const NEAR_M: f32 = 0.1;
/// See [`NEAR_M`].
pub const FAR_M: f32 = 2000.0;

/// The host colour's and depth's formats.
const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const WET: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// Narkowicz's fit of the ACES curve (rainforge's tone map).
pub fn aces(x: f32) -> f32 {
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// The radiance [`aces`] maps to `y` (0 to 1).
pub fn aces_inverse(y: f32) -> f32 {
    let y = y.clamp(0.0, 1.0);
    // (2.43 y - 2.51) x^2 + (0.59 y - 0.03) x + 0.14 y = 0, its root >= 0
    let a = 2.43 * y - 2.51;
    let b = 0.59 * y - 0.03;
    let c = 0.14 * y;
    let disc = (b * b - 4.0 * a * c).max(0.0);
    ((-b - disc.sqrt()) / (2.0 * a)).max(0.0)
}

fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// The projection of the spec's intrinsics for a frame of `w` x `h`
/// pixels (clip depth 0 near to 1 far; pixel rows downwards).
pub fn projection(intrinsics: Intrinsics, w: u32, h: u32) -> Mat4 {
    let (w, h) = (w as f32, h as f32);
    let (fx, fy, cx, cy) = match intrinsics {
        Intrinsics::Fov(fov) => {
            let f = 0.5 * w / (0.5 * fov.to_radians()).tan();
            (f, f, 0.5 * w, 0.5 * h)
        }
        Intrinsics::Pinhole { fx, fy, cx, cy } => (fx, fy, cx, cy),
    };
    let (n, f) = (NEAR_M, FAR_M);
    Mat4::from_cols(
        glam::Vec4::new(2.0 * fx / w, 0.0, 0.0, 0.0),
        glam::Vec4::new(0.0, 2.0 * fy / h, 0.0, 0.0),
        glam::Vec4::new(1.0 - 2.0 * cx / w, 2.0 * cy / h - 1.0, f / (n - f), -1.0),
        glam::Vec4::new(0.0, 0.0, n * f / (n - f), 0.0),
    )
}

/// The camera over level ground at `height`, looking along +z.
pub fn level_camera(height: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(0.0, height, 0.0))
        * Mat4::from_rotation_y(std::f32::consts::PI)
}

/// The camera's height over the road, from the road's (and pavement's)
/// pixels seen from a level camera: the median of their depth below it.
pub fn road_height(frame: &FrameInput, projection: Mat4) -> Option<f32> {
    let roles = frame.roles.as_ref()?;
    let (w, h) = (frame.width, frame.height);
    let mut below: Vec<f32> = Vec::new();
    for y in (0..h).step_by(2) {
        for x in (0..w).step_by(2) {
            let i = (y * w + x) as usize;
            let d = frame.depth_m[i];
            let road = input::is(roles[i], Role::Road) || input::is(roles[i], Role::Pavement);
            if road && d > 0.0 && d < 200.0 {
                let ndc_y = 1.0 - (y as f32 + 0.5) / h as f32 * 2.0;
                below.push(-(ndc_y + projection.z_axis.y) * d / projection.y_axis.y);
            }
        }
    }
    if below.len() < 16 {
        return None;
    }
    below.sort_by(f32::total_cmp);
    Some(below[below.len() / 2]).filter(|h| *h > 0.05)
}

/// A frame augmented: the rainy image (sRGB), what its effects cover, the
/// wetness and standing water (mm) per pixel, and the effects' figures.
pub struct Augmented {
    /// The rainy frame (sRGB).
    pub image: image::RgbaImage,
    /// The same frame without the effects (wet, fogged), as `dataset`'s
    /// `_wet.png`.
    pub wet_image: image::RgbaImage,
    /// What the effects cover.
    pub masks: Masks,
    /// The wetness per pixel, 0 to 1.
    pub wetness: Vec<f32>,
    /// The standing water per pixel, mm.
    pub water_mm: Vec<f32>,
    /// Each effect's figures.
    pub effects: Vec<(String, crate::passes::effects::EffectStats)>,
    /// The frame's weather block and exposure.
    pub state: crate::FrameState,
    /// Whether its rain moved on from the last frame's (a sequence), or
    /// started from its seed.
    pub followed: bool,
}

/// The relight pass and the targets of one frame size.
struct Frame {
    width: u32,
    height: u32,
    radiance: wgpu::Texture,
    depth_m: wgpu::Texture,
    roles: wgpu::Texture,
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth: wgpu::TextureView,
    wet: wgpu::Texture,
    wet_view: wgpu::TextureView,
    group: wgpu::BindGroup,
}

/// A preset's looks over recorded frames.
pub struct Augmenter {
    gpu: Gpu,
    looks: Looks,
    material: HostMaterial,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    frame: Option<Frame>,
    /// The time of the last frame of a sequence drawn.
    last: Option<f32>,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct RelightUniform {
    projection: [[f32; 4]; 4],
    view_to_world: [[f32; 4]; 4],
    camera: [f32; 4],
    weather: [f32; 4],
    wind: [f32; 4],
    sky: [f32; 4],
    horizon: [f32; 4],
    size: [f32; 4],
}

/// How one frame is seen: its camera and its time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shot {
    /// Where the camera is (metres, y up; looking down its -z).
    pub camera_to_world: Mat4,
    /// Its projection ([`projection`] of the intrinsics).
    pub projection: Mat4,
    /// Seconds since the rain began.
    pub time: f32,
    /// The camera's velocity, m/s.
    pub velocity: Vec3,
    /// Whether the frame follows the last one drawn, 1/fps later (the
    /// rain moves on), or stands alone (the rain starts from its seed).
    pub follows: bool,
    /// The seed the rain starts from where the frame stands alone.
    pub seed: u64,
}

impl Augmenter {
    /// The looks of `source` over frames of `width` x `height`.
    pub fn new(
        gpu: &Gpu,
        source: &crate::preset::Source,
        width: u32,
        height: u32,
    ) -> Result<Augmenter, RenderError> {
        let gpu = Gpu::of_host(&gpu.device, &gpu.queue);
        let targets = LooksTargets {
            color: COLOR,
            depth: DEPTH,
            width,
            height,
        };
        let mut looks = Looks::of_source(&gpu.device, &gpu.queue, targets, source)?;
        looks.set_masks(true)?;
        let material = looks.material(1)?;
        let device = &gpu.device;
        let (pipeline, layout) = gpu.checked("the augment pipeline", || {
            let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty,
                count: None,
            };
            let texture = |sample_type| wgpu::BindingType::Texture {
                sample_type,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            };
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("augment"),
                entries: &[
                    entry(
                        0,
                        wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                    ),
                    entry(
                        1,
                        texture(wgpu::TextureSampleType::Float { filterable: false }),
                    ),
                    entry(
                        2,
                        texture(wgpu::TextureSampleType::Float { filterable: false }),
                    ),
                    entry(3, texture(wgpu::TextureSampleType::Uint)),
                ],
            });
            let module = crate::gpu::module(
                device,
                "augment relight",
                format!("{}{RELIGHT}", material.module.wgsl),
            );
            let pipeline = crate::gpu::pipeline(
                device,
                crate::gpu::PipelineSpec {
                    label: "augment relight",
                    module: &module,
                    vs: "vs_relight",
                    fs: "fs_relight",
                    buffers: &[],
                    layouts: &[Some(&layout), Some(&material.layout)],
                    targets: &[crate::gpu::target(COLOR), crate::gpu::target(WET)],
                    depth: crate::gpu::depth_state(true, wgpu::CompareFunction::Always),
                },
            );
            (pipeline, layout)
        })?;
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("augment"),
            size: std::mem::size_of::<RelightUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Augmenter {
            gpu,
            looks,
            material,
            pipeline,
            layout,
            uniform,
            frame: None,
            last: None,
        })
    }

    /// The looks (their preset, their effects).
    pub fn looks(&self) -> &Looks {
        &self.looks
    }

    /// The adapter's name.
    pub fn adapter_name(&self) -> String {
        self.gpu.adapter_name()
    }

    /// The frame state a shot gives under `spec`'s weather overrides.
    pub fn host_frame(&self, shot: &Shot, spec: &AugmentSpec) -> HostFrame {
        let mut f = HostFrame::new(
            shot.camera_to_world.inverse(),
            shot.projection,
            shot.time,
            1.0 / spec.fps,
        );
        f.rain_mm_h = spec.rain_mm_h;
        f.camera_velocity = shot.velocity;
        f
    }

    fn targets_for(&mut self, w: u32, h: u32) -> Result<(), RenderError> {
        if self
            .frame
            .as_ref()
            .is_some_and(|f| (f.width, f.height) == (w, h))
        {
            return Ok(());
        }
        self.looks.resize(w, h)?;
        let device = &self.gpu.device;
        let tex = |label, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let input = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        let radiance = tex("augment radiance", wgpu::TextureFormat::Rgba32Float, input);
        let depth_m = tex("augment depth m", wgpu::TextureFormat::R32Float, input);
        let roles = tex("augment roles", wgpu::TextureFormat::R8Uint, input);
        let color = tex("augment colour", COLOR, attach);
        let depth = tex(
            "augment depth",
            DEPTH,
            attach - wgpu::TextureUsages::COPY_SRC,
        );
        let wet = tex("augment wet", WET, attach);
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("augment"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&view(&radiance)),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&view(&depth_m)),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&view(&roles)),
                },
            ],
        });
        self.frame = Some(Frame {
            width: w,
            height: h,
            color_view: view(&color),
            depth: view(&depth),
            wet_view: view(&wet),
            radiance,
            depth_m,
            roles,
            color,
            wet,
            group,
        });
        Ok(())
    }

    /// Augments one frame.
    pub fn frame(
        &mut self,
        input: &FrameInput,
        shot: &Shot,
        spec: &AugmentSpec,
    ) -> Result<Augmented, RenderError> {
        let (w, h) = (input.width, input.height);
        self.targets_for(w, h)?;
        let host = self.host_frame(shot, spec);
        let state = self.looks.frame_of(&host);
        let exposure = crate::frame::uniforms::exposure_of(&state);
        let f = self.frame.as_ref().expect("made above");
        // the recorded image back to radiance, through the tone curve
        let mut sky = [0.0f64; 3];
        let mut sky_n = 0usize;
        let radiance: Vec<f32> = input
            .rgb
            .pixels()
            .enumerate()
            .flat_map(|(i, p)| {
                let c = [0, 1, 2].map(|k| aces_inverse(srgb_to_linear(p[k])) / exposure);
                let is_sky = input.depth_m[i] <= 0.0
                    || input
                        .roles
                        .as_ref()
                        .is_some_and(|r| input::is(r[i], Role::Sky));
                if is_sky {
                    for k in 0..3 {
                        sky[k] += c[k] as f64;
                    }
                    sky_n += 1;
                }
                [c[0], c[1], c[2], 1.0]
            })
            .collect();
        let roles: Vec<u8> = match &input.roles {
            Some(r) => r.clone(),
            // no classes: what faces up below the camera is road (the
            // relight pass reads it as such only where it is level)
            None => vec![Role::Road.code(); (w * h) as usize],
        };
        let q = &self.gpu.queue;
        let write = |t: &wgpu::Texture, bytes: &[u8], texel: u32| {
            q.write_texture(
                t.as_image_copy(),
                bytes,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(texel * w),
                    rows_per_image: Some(h),
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            )
        };
        write(&f.radiance, bytemuck::cast_slice(&radiance), 16);
        write(&f.depth_m, bytemuck::cast_slice(&input.depth_m), 4);
        write(&f.roles, &roles, 1);
        let light = {
            // the light of the frame's weather, for where no sky is seen
            let u = crate::frame::uniforms::lighting_uniform(&state, std::iter::empty(), w, h);
            [
                u.ambient_horizon[0],
                u.ambient_horizon[1],
                u.ambient_horizon[2],
                0.0,
            ]
        };
        let wb = state.weather;
        let eye = shot.camera_to_world.w_axis;
        let sky_mean = if sky_n > 0 {
            [
                (sky[0] / sky_n as f64) as f32,
                (sky[1] / sky_n as f64) as f32,
                (sky[2] / sky_n as f64) as f32,
                1.0,
            ]
        } else {
            [0.0; 4]
        };
        let u = RelightUniform {
            projection: shot.projection.to_cols_array_2d(),
            view_to_world: shot.camera_to_world.to_cols_array_2d(),
            camera: [eye.x, eye.y, eye.z, state.time],
            weather: [wb.rain_rate, wb.wetness, wb.water_level, wb.drop_scale],
            wind: [
                wb.wind[0],
                wb.wind[1],
                wb.splash_probability,
                state.puddle_depth_mm,
            ],
            sky: sky_mean,
            horizon: light,
            size: [w as f32, h as f32, FAR_M, 0.0],
        };
        q.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        // a frame that stands alone first lays its depth into what the
        // drops stop on, then starts the rain again from its seed over it
        let follows = shot.follows
            && self
                .last
                .is_some_and(|t| (shot.time - t - host.dt).abs() < 1e-3);
        let relight = |enc: &mut wgpu::CommandEncoder, f: &Frame| {
            let mut pass = crate::gpu::begin(
                enc,
                "augment relight",
                &[
                    crate::gpu::clear(&f.color_view),
                    crate::gpu::clear(&f.wet_view),
                ],
                crate::gpu::clear_depth(&f.depth),
            );
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &f.group, &[]);
            pass.set_bind_group(self.material.group_index(), &self.material.group, &[]);
            pass.draw(0..3, 0..1);
        };
        let f = self.frame.as_ref().expect("made above");
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        relight(&mut enc, f);
        if !follows {
            self.looks.lay_depth(&mut enc, &host, &f.depth)?;
            self.gpu.queue.submit([enc.finish()]);
            enc = self.gpu.device.create_command_encoder(&Default::default());
            self.looks.restart(shot.seed);
        }
        // the frame relit stays in the host's targets for the looks
        self.looks.prepare(q, &host)?;
        let f = self.frame.as_ref().expect("made above");
        self.looks.draw(&mut enc, &f.color_view, &f.depth)?;
        self.gpu.queue.submit([enc.finish()]);
        self.last = Some(shot.time);
        let f = self.frame.as_ref().expect("made above");
        let color = crate::gpu::read_texture(&self.gpu, &f.color, w, h, 8)?;
        let wet = crate::gpu::read_texture(&self.gpu, &f.wet, w, h, 8)?;
        let half = |b: &[u8], i: usize| half::f16::from_le_bytes([b[2 * i], b[2 * i + 1]]).to_f32();
        let mut image = image::RgbaImage::new(w, h);
        for (i, px) in image.pixels_mut().enumerate() {
            let c = [0, 1, 2].map(|k| linear_to_srgb(aces(half(&color, 4 * i + k) * exposure)));
            *px = image::Rgba([c[0], c[1], c[2], 255]);
        }
        let masks = self.looks.read_masks()?;
        let mut wet_image = image::RgbaImage::new(w, h);
        for (px, c) in wet_image.pixels_mut().zip(&masks.before) {
            let c = c.map(|v| linear_to_srgb(aces(v * exposure)));
            *px = image::Rgba([c[0], c[1], c[2], 255]);
        }
        let n = (w * h) as usize;
        let wetness = (0..n).map(|i| half(&wet, 4 * i)).collect();
        let water_mm = (0..n).map(|i| half(&wet, 4 * i + 1)).collect();
        Ok(Augmented {
            image,
            wet_image,
            masks,
            wetness,
            water_mm,
            effects: self.looks.effect_stats()?,
            state: self.looks.frame_state().copied().unwrap_or(state),
            followed: follows,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tone_curve_inverts() {
        for b in 0..=255u8 {
            let y = srgb_to_linear(b);
            let back = linear_to_srgb(aces(aces_inverse(y)));
            assert_eq!(back, b, "level {b}");
        }
    }

    #[test]
    fn the_intrinsics_project_their_principal_point_and_focal_length() {
        let p = projection(
            Intrinsics::Pinhole {
                fx: 700.0,
                fy: 710.0,
                cx: 600.0,
                cy: 180.0,
            },
            1242,
            375,
        );
        // a point on the axis through the principal point
        let c = p.project_point3(Vec3::new(0.0, 0.0, -10.0));
        let px = ((c.x * 0.5 + 0.5) * 1242.0, (0.5 - c.y * 0.5) * 375.0);
        assert!(
            (px.0 - 600.0).abs() < 1e-3 && (px.1 - 180.0).abs() < 1e-3,
            "{px:?}"
        );
        // one metre right and down at 10 m: 70 and 71 pixels off
        let c = p.project_point3(Vec3::new(1.0, -1.0, -10.0));
        let px = ((c.x * 0.5 + 0.5) * 1242.0, (0.5 - c.y * 0.5) * 375.0);
        assert!(
            (px.0 - 670.0).abs() < 1e-2 && (px.1 - 251.0).abs() < 1e-2,
            "{px:?}"
        );
        assert!((c.z - p.project_point3(Vec3::new(0.0, 0.0, -10.0)).z).abs() < 1e-6);
    }
}

/// A frame of known geometry for benchmarks and checks: from a camera 1.6 m
/// over level ground (90 degrees across), a road 8 m wide between
/// pavements, a wall 3 m wide 4 m ahead, the sky above.
pub fn known_frame(width: u32, height: u32) -> FrameInput {
    let f = 0.5 * width as f32 / (0.25 * std::f32::consts::PI).tan();
    let mut rgb = image::RgbaImage::new(width, height);
    let mut depth_m = Vec::with_capacity((width * height) as usize);
    let mut roles = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let dx = (x as f32 + 0.5 - 0.5 * width as f32) / f;
            let dy = -(y as f32 + 0.5 - 0.5 * height as f32) / f;
            let ground = if dy < 0.0 { 1.6 / -dy } else { f32::INFINITY };
            let wall_y = 1.6 + dy * 4.0;
            let (d, role, c) =
                if (dx * 4.0).abs() < 1.5 && (0.0..=6.0).contains(&wall_y) && ground > 4.0 {
                    (4.0, Role::Building, [150, 120, 100])
                } else if ground < 400.0 {
                    match (dx * ground).abs() < 4.0 {
                        true => (ground, Role::Road, [95, 95, 98]),
                        false => (ground, Role::Pavement, [130, 128, 125]),
                    }
                } else {
                    (0.0, Role::Sky, [190, 200, 215])
                };
            rgb.put_pixel(x, y, image::Rgba([c[0], c[1], c[2], 255]));
            depth_m.push(d);
            roles.push(role.code());
        }
    }
    FrameInput {
        stem: "known".into(),
        width,
        height,
        rgb,
        depth_m,
        roles: Some(roles),
    }
}
