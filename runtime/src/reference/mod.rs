//! The reference renderer: a progressive path tracer on wgpu compute, from
//! the same scene, cameras, cars, lights, sky and material graphs as the
//! realtime frame (`trace.wgsl` says what it integrates).
//!
//! The scene's triangles (its surfaces, and the cars where the frame's time
//! puts them) go into a BVH built on the CPU by `obvhs` (a maintained
//! PLOC builder whose flat binary nodes upload as they are), traversed in
//! WGSL. At every hit the surface's own material graph is evaluated by its
//! ray module ([`rainforge_codegen::ray::ray_module`]: the graph's compiled
//! code with a compute entry point), bound as the G-buffer binds it: the
//! frame group, the material's group and the surface's group.
//!
//! The effects (rain, splashes, spray, lens drops) are not traced: the
//! realtime frame's effects are composited over the traced image
//! ([`ReferenceOptions::effects`]), drawn as the realtime frame draws them
//! over its own surfaces. A drop is a streak averaged over the shutter, a
//! fraction of a pixel wide: the effects pass already integrates it over
//! the exposure, and tracing it would put every particle into the BVH at
//! every sample's time. What the reference checks is the light the
//! surfaces give, which the effects are drawn over.
//!
//! The camera moves over the shutter (each sample at its own time in the
//! exposure, along the camera's velocity); the cars stand where the
//! frame's time puts them.

use crate::gpu::{Gpu, RenderError, storage_entry, uniform_entry};
use crate::renderer::Renderer;
use crate::scene::{RoadVertex, Scene};
use crate::{FrameState, frame};
use bytemuck::{Pod, Zeroable};
use rainforge_codegen::contract::PRELUDE;
use rainforge_codegen::ray::{RAY_TYPES, RAY_WORKGROUP, ray_module};
use wgpu::util::DeviceExt;

const TRACE: &str = include_str!("trace.wgsl");

/// Bytes of a path, a hit and a material result in the tracer's buffers.
const PATH_BYTES: u64 = 80;
const HIT_BYTES: u64 = 80;
const SURFACE_BYTES: u64 = 96;
/// The most paths traced at once by default (their buffers take 256 bytes
/// a path: 32 MiB).
pub const MAX_PATHS: u32 = 1 << 17;

/// How a reference frame is rendered.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceOptions {
    /// Samples a pixel.
    pub spp: u32,
    /// Stop before `spp` once the estimated noise (see
    /// [`ReferenceImage::noise`]) is at most this.
    pub noise: Option<f32>,
    /// The random numbers' seed: the same seed and samples give the same
    /// image on the same adapter.
    pub seed: u64,
    /// The longest path (segments from the camera).
    pub bounces: u32,
    /// A sky of this radiance in every direction, with no sun, lamps or
    /// fog: for checks against closed forms.
    pub uniform_sky: Option<[f32; 3]>,
    /// Composite the frame's effects over the traced image (where the frame
    /// has effects).
    pub effects: bool,
    /// The most paths traced at once (256 bytes of buffers a path): a
    /// larger image is traced a range of pixels at a time. The image does
    /// not depend on it.
    pub paths: u32,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        ReferenceOptions {
            spp: 64,
            noise: None,
            seed: 1,
            bounces: 5,
            uniform_sky: None,
            effects: true,
            paths: MAX_PATHS,
        }
    }
}

/// A traced frame.
#[derive(Debug, Clone)]
pub struct ReferenceImage {
    pub width: u32,
    pub height: u32,
    /// Linear radiance per pixel, row by row from the top.
    pub radiance: Vec<[f32; 3]>,
    /// The traced surfaces alone: `radiance` before the effects were
    /// composited over it (the same where they were not).
    pub surfaces: Vec<[f32; 3]>,
    /// Samples each pixel took.
    pub spp: u32,
    /// The noise left: the standard error of a pixel's luminance over the
    /// image's mean luminance (root mean square over the pixels); none
    /// from a single sample, which gives no estimate.
    pub noise: Option<f32>,
    /// The realtime frame's exposure, which [`ReferenceImage::to_rgba`]
    /// applies before the tone curve.
    pub exposure: f32,
    /// Seconds the tracing took (building the BVH and the pipelines not
    /// counted).
    pub seconds: f64,
    /// Triangles traced.
    pub triangles: usize,
    /// Whether the frame's effects were composited over it.
    pub effects: bool,
}

impl ReferenceImage {
    /// Tone mapped as the realtime frame is (exposure, Narkowicz's ACES
    /// fit), sRGB-encoded.
    pub fn to_rgba(&self) -> image::RgbaImage {
        self.tone_mapped(&self.radiance)
    }

    /// The traced surfaces before the effects were composited over them,
    /// tone mapped (what a dataset's `_wet.png` holds).
    pub fn surfaces_rgba(&self) -> image::RgbaImage {
        self.tone_mapped(&self.surfaces)
    }

    fn tone_mapped(&self, radiance: &[[f32; 3]]) -> image::RgbaImage {
        let aces =
            |x: f32| ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0);
        let srgb = |c: f32| {
            let v = if c <= 0.0031308 {
                12.92 * c
            } else {
                1.055 * c.powf(1.0 / 2.4) - 0.055
            };
            (v * 255.0 + 0.5).clamp(0.0, 255.0) as u8
        };
        image::RgbaImage::from_fn(self.width, self.height, |x, y| {
            let c = radiance[(y * self.width + x) as usize];
            let m = |v: f32| srgb(aces(v * self.exposure));
            image::Rgba([m(c[0]), m(c[1]), m(c[2]), 255])
        })
    }
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Node {
    lo: [f32; 3],
    count: u32,
    hi: [f32; 3],
    first: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    size: [u32; 4],
    opts: [u32; 4],
    sky: [f32; 4],
    /// xyz: how far the camera moves over the exposure, m.
    motion: [f32; 4],
    /// x: the batch's first pixel, y: its pixels.
    range: [u32; 4],
}

/// What a hit on a draw is shaded with: a material (0 the road's, then the
/// renderer's surface materials) and the surface group.
struct Draw<'a> {
    material: usize,
    group: &'a wgpu::BindGroup,
}

/// The scene's triangles at the frame, each with its draw.
struct Triangles<'a> {
    corners: Vec<[RoadVertex; 3]>,
    draw: Vec<u32>,
    draws: Vec<Draw<'a>>,
}

fn triangles<'a>(
    r: &'a Renderer,
    scene: &Scene,
    f: &FrameState,
) -> Result<Triangles<'a>, RenderError> {
    use crate::scene::binding::Slot;
    let mut t = Triangles {
        corners: Vec::new(),
        draw: Vec::new(),
        draws: Vec::new(),
    };
    // the renderer's surface draws are the scene's surfaces with triangles
    let drawn: Vec<_> = scene
        .surfaces
        .iter()
        .filter(|s| !s.indices.is_empty())
        .collect();
    if drawn.len() != r.surfaces.draws.len() {
        return Err(RenderError::Material(format!(
            "the reference was given a scene of {} surfaces for a renderer of {}",
            drawn.len(),
            r.surfaces.draws.len()
        )));
    }
    for (s, d) in drawn.iter().zip(&r.surfaces.draws) {
        let material = match d.slot {
            Slot::Road => 0,
            Slot::WetLayer => 1,
            Slot::Bound(i) => 2 + i,
        };
        let id = t.draws.len() as u32;
        t.draws.push(Draw {
            material,
            group: &d.group,
        });
        for c in s.triangles() {
            t.corners.push(c);
            t.draw.push(id);
        }
    }
    // the cars: a draw for each group their parts are drawn with
    let mut vertices = Vec::new();
    let mut lights = Vec::new();
    crate::scene::traffic::geometry(&r.cars_of(f), &mut vertices, &mut lights);
    let cars = &r.geometry.cars;
    let first_car_draw = t.draws.len();
    for g in &cars.groups {
        t.draws.push(Draw {
            material: 1,
            group: g,
        });
    }
    for (g, range) in &cars.draws {
        if range.end as usize > vertices.len() {
            break;
        }
        for c in vertices[range.start as usize..range.end as usize].chunks_exact(3) {
            t.corners.push([c[0], c[1], c[2]]);
            t.draw.push((first_car_draw + g) as u32);
        }
    }
    Ok(t)
}

/// The BVH's nodes, and the triangles in the order its leaves list them.
fn bvh(t: &Triangles) -> (Vec<Node>, Vec<usize>) {
    use obvhs_glam::Vec3A;
    let tris: Vec<obvhs::triangle::Triangle> = t
        .corners
        .iter()
        .map(|c| {
            let p = |i: usize| Vec3A::from_array(c[i].position);
            obvhs::triangle::Triangle {
                v0: p(0),
                v1: p(1),
                v2: p(2),
            }
        })
        .collect();
    if tris.is_empty() {
        // a root no ray enters
        let none = Node {
            lo: [1e30; 3],
            count: 0,
            hi: [-1e30; 3],
            first: 0,
        };
        return (vec![none], vec![]);
    }
    let bvh = obvhs::bvh2::builder::build_bvh2_from_tris(
        &tris,
        obvhs::BvhBuildParams::medium_build(),
        &mut std::time::Duration::default(),
    );
    let nodes = bvh
        .nodes
        .iter()
        .map(|n| Node {
            lo: n.aabb.min.to_array(),
            count: n.prim_count,
            hi: n.aabb.max.to_array(),
            first: n.first_index,
        })
        .collect();
    let order = bvh.primitive_indices.iter().map(|&i| i as usize).collect();
    (nodes, order)
}

fn storage(gpu: &Gpu, label: &'static str, bytes: &[u8]) -> wgpu::Buffer {
    gpu.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: if bytes.is_empty() { &[0; 16] } else { bytes },
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        })
}

fn empty(gpu: &Gpu, label: &'static str, size: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn entry(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: b.as_entire_binding(),
    }
}

/// Renders frame `f` of `scene` (the scene `r` was made for) by path
/// tracing, `progress` told the samples done after each batch. The
/// realtime frame is rendered first (it steps the simulations the
/// materials sample and puts the cars where the frame's time has them).
pub fn render_reference(
    gpu: &Gpu,
    r: &Renderer,
    scene: &Scene,
    f: &FrameState,
    opts: &ReferenceOptions,
    progress: &mut dyn FnMut(u32, u32),
) -> Result<ReferenceImage, RenderError> {
    r.render(gpu, f)?;
    let (w, h) = r.size();
    let device = &gpu.device;
    let t = triangles(r, scene, f)?;
    let (nodes, order) = bvh(&t);
    let mut tris = Vec::with_capacity(order.len() * 3);
    let mut attrs = Vec::with_capacity(order.len() * 9);
    for &k in &order {
        let c = &t.corners[k];
        for v in c {
            tris.push([v.position[0], v.position[1], v.position[2], 0.0]);
        }
        for v in c {
            attrs.push([v.normal[0], v.normal[1], v.normal[2], v.uv[0]]);
            attrs.push(v.tangent);
            attrs.push([v.uv[1], t.draw[k] as f32, 0.0, 0.0]);
        }
    }
    let pixels = w * h;
    // a batch: some samples of a range of pixels (the whole image where its
    // paths fit the buffers: a 1920x1080 frame takes 16 ranges)
    let most = opts.paths.max(64);
    let chunk = pixels.min(most);
    let per_batch = (most / chunk).clamp(1, opts.spp.max(1));
    let paths = (chunk * per_batch) as u64;

    let scopes = gpu.scopes();
    let node_buf = storage(gpu, "reference nodes", bytemuck::cast_slice(&nodes));
    let tri_buf = storage(gpu, "reference triangles", bytemuck::cast_slice(&tris));
    let attr_buf = storage(gpu, "reference attributes", bytemuck::cast_slice(&attrs));
    let path_buf = empty(gpu, "reference paths", paths * PATH_BYTES);
    let hit_buf = empty(gpu, "reference hits", paths * HIT_BYTES);
    let surf_buf = empty(gpu, "reference surfaces", paths * SURFACE_BYTES);
    let accum_buf = empty(gpu, "reference sums", pixels as u64 * 32);
    let params_buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("reference parameters"),
        size: std::mem::size_of::<Params>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let tracer_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("reference tracer"),
        entries: &[
            storage_entry(0, true),
            storage_entry(1, true),
            storage_entry(2, true),
            storage_entry(3, false),
            storage_entry(4, false),
            storage_entry(5, true),
            storage_entry(6, false),
            uniform_entry(7),
        ],
    });
    let tracer_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("reference tracer"),
        layout: &tracer_layout,
        entries: &[
            entry(0, &node_buf),
            entry(1, &tri_buf),
            entry(2, &attr_buf),
            entry(3, &path_buf),
            entry(4, &hit_buf),
            entry(5, &surf_buf),
            entry(6, &accum_buf),
            entry(7, &params_buf),
        ],
    });
    let hits_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("reference hits"),
        entries: &[
            storage_entry(0, true),
            storage_entry(1, false),
            uniform_entry(2),
        ],
    });
    let source = format!(
        "{PRELUDE}{RAY_TYPES}{}{}{TRACE}",
        frame::COMMON,
        frame::FULLSCREEN
    );
    let module = crate::gpu::module(device, "reference tracer", source);
    let tracer_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("reference tracer"),
        bind_group_layouts: &[Some(&r.frame_layout), Some(&tracer_layout)],
        immediate_size: 0,
    });
    let kernel = |entry: &str| {
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("reference tracer"),
            layout: Some(&tracer_pl),
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        })
    };
    let [camera, trace, shade, accumulate] =
        ["cs_camera", "cs_trace", "cs_shade", "cs_accumulate"].map(kernel);
    // the materials' ray modules: the road's, then the renderer's others
    let passes: Vec<&crate::material::MaterialPass> = std::iter::once(&r.material)
        .chain(&r.surface_materials)
        .collect();
    let mut materials = Vec::new();
    for m in &passes {
        let wgsl = ray_module(&m.wgsl).map_err(|e| RenderError::Material(e.to_string()))?;
        let module = crate::gpu::module(device, "material (rays)", wgsl);
        let mut layouts = vec![Some(&r.frame_layout), m.layout.as_ref(), Some(&hits_layout)];
        if m.surface {
            layouts.push(Some(&r.surfaces.layout));
        }
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("material (rays)"),
            bind_group_layouts: &layouts,
            immediate_size: 0,
        });
        materials.push(
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("material (rays)"),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(rainforge_codegen::ray::RAY_ENTRY),
                compilation_options: Default::default(),
                cache: None,
            }),
        );
    }
    // each draw's group of hits: the draw it shades
    let draw_groups: Vec<wgpu::BindGroup> = (0..t.draws.len())
        .map(|d| {
            let u = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("reference draw"),
                contents: bytemuck::cast_slice(&[d as u32, paths as u32, 0, 0]),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("reference draw"),
                layout: &hits_layout,
                entries: &[entry(0, &hit_buf), entry(1, &surf_buf), entry(2, &u)],
            })
        })
        .collect();
    // the draws with triangles, by material
    let mut used = vec![false; t.draws.len()];
    for &d in &t.draw {
        used[d as usize] = true;
    }
    scopes.finish(gpu, "the reference tracer")?;

    let exposure = frame::uniforms::exposure_of(f);
    let pixel_angle = (f.camera.fov_y.to_radians() / 2.0).tan() * 2.0 / h as f32;
    let groups = |n: u64| (n as u32).div_ceil(RAY_WORKGROUP);
    let start = std::time::Instant::now();
    let mut done = 0u32;
    let target = opts.spp.max(1);
    let mut noise = None;
    let mut image = Vec::new();
    while done < target {
        let batch = per_batch.min(target - done);
        for first in (0..pixels).step_by(chunk as usize) {
            let count = chunk.min(pixels - first);
            let n = (count * batch) as u64;
            let sky = opts.uniform_sky.unwrap_or([0.0; 3]);
            let p = Params {
                size: [w, h, batch, done],
                opts: [
                    (opts.seed ^ (opts.seed >> 32)) as u32,
                    opts.bounces.max(1),
                    opts.uniform_sky.is_some() as u32,
                    0,
                ],
                sky: [sky[0], sky[1], sky[2], pixel_angle],
                motion: {
                    let m = f.camera_velocity * f.exposure;
                    [m.x, m.y, m.z, 0.0]
                },
                range: [first, count, 0, 0],
            };
            gpu.queue
                .write_buffer(&params_buf, 0, bytemuck::bytes_of(&p));
            let scopes = gpu.scopes();
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("reference batch"),
            });
            {
                let mut c = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("reference"),
                    timestamp_writes: None,
                });
                let tracer =
                    |c: &mut wgpu::ComputePass, pipeline: &wgpu::ComputePipeline, n: u64| {
                        c.set_pipeline(pipeline);
                        c.set_bind_group(0, &r.frame_group, &[]);
                        c.set_bind_group(1, &tracer_group, &[]);
                        c.dispatch_workgroups(groups(n), 1, 1);
                    };
                tracer(&mut c, &camera, n);
                for _ in 0..opts.bounces.max(1) {
                    tracer(&mut c, &trace, n);
                    for (d, draw) in t.draws.iter().enumerate() {
                        if !used[d] {
                            continue;
                        }
                        let m = passes[draw.material];
                        c.set_pipeline(&materials[draw.material]);
                        c.set_bind_group(0, &r.frame_group, &[]);
                        if let Some(g) = &m.group {
                            c.set_bind_group(1, g, &[]);
                        }
                        c.set_bind_group(2, &draw_groups[d], &[]);
                        if m.surface {
                            c.set_bind_group(3, draw.group, &[]);
                        }
                        c.dispatch_workgroups(groups(n), 1, 1);
                    }
                    tracer(&mut c, &shade, n);
                }
                tracer(&mut c, &accumulate, count as u64);
            }
            gpu.queue.submit([enc.finish()]);
            gpu.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| RenderError::Gpu {
                    what: "waiting for the reference",
                    message: e.to_string(),
                })?;
            scopes.finish(gpu, "a reference batch")?;
        }
        done += batch;
        progress(done, target);
        let last = done >= target;
        if last || opts.noise.is_some() {
            let bytes = crate::gpu::read_buffer(gpu, &accum_buf, pixels as u64 * 32)?;
            let sums: Vec<[f32; 8]> = bytemuck::pod_collect_to_vec(&bytes);
            let (img, nz) = resolve(&sums);
            image = img;
            noise = nz;
            if let (Some(limit), Some(left)) = (opts.noise, noise)
                && left <= limit
                && done >= 4
            {
                break;
            }
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    let surfaces = image.clone();
    let mut effects = false;
    if opts.effects && opts.uniform_sky.is_none() && r.composite_effects(gpu, f, &image)? {
        effects = true;
        image = r
            .read_hdr(gpu)?
            .iter()
            .map(|p| [p[0], p[1], p[2]])
            .collect();
    }
    Ok(ReferenceImage {
        width: w,
        height: h,
        effects,
        surfaces,
        radiance: image,
        spp: done,
        noise,
        exposure,
        seconds,
        triangles: t.corners.len(),
    })
}

/// Each pixel's mean, and the image's noise (none from one sample).
fn resolve(sums: &[[f32; 8]]) -> (Vec<[f32; 3]>, Option<f32>) {
    let mut image = Vec::with_capacity(sums.len());
    let mut var = 0.0f64;
    let mut mean = 0.0f64;
    for s in sums {
        let n = s[3].max(1.0);
        let c = [s[0] / n, s[1] / n, s[2] / n];
        let y = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        let v = (s[4] / n - y * y).max(0.0) / (n - 1.0).max(1.0);
        var += v as f64;
        mean += y as f64;
        image.push(c);
    }
    let k = sums.len().max(1) as f64;
    let noise = ((var / k).sqrt() / (mean / k).max(1e-6)) as f32;
    let sampled = sums.iter().all(|s| s[3] >= 2.0);
    (image, sampled.then_some(noise))
}

/// The mean luminance of one class of surface in a realtime frame and in
/// its reference.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ClassLuminance {
    pub class: &'static str,
    pub pixels: usize,
    pub realtime: f64,
    pub reference: f64,
}

impl ClassLuminance {
    /// realtime / reference.
    pub fn ratio(&self) -> f64 {
        self.realtime / self.reference.max(1e-9)
    }
}

/// Per class of the frame's labels (`ids`, as [`crate::dataset::FrameLabels`]
/// has them), the mean linear luminance of the realtime radiance and of the
/// reference's, over the classes that cover at least `min_pixels`.
pub fn luminance_by_class(
    ids: &[u32],
    realtime: &[[f32; 4]],
    reference: &[[f32; 3]],
    min_pixels: usize,
) -> Vec<ClassLuminance> {
    let y = |c: [f32; 3]| (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]) as f64;
    let mut sums = [(0usize, 0.0f64, 0.0f64); 256];
    for ((id, a), b) in ids.iter().zip(realtime).zip(reference) {
        let s = &mut sums[(id & 0xff) as usize];
        s.0 += 1;
        s.1 += y([a[0], a[1], a[2]]);
        s.2 += y(*b);
    }
    crate::dataset::classes::CLASSES
        .iter()
        .filter(|c| c.id != crate::dataset::classes::UNLABELLED)
        .filter_map(|c| {
            let (n, a, b) = sums[c.id as usize];
            (n >= min_pixels.max(1)).then(|| ClassLuminance {
                class: c.name,
                pixels: n,
                realtime: a / n as f64,
                reference: b / n as f64,
            })
        })
        .collect()
}
