//! The scene's surfaces on the GPU: a vertex and an index buffer per
//! surface (drawn indexed, so a vertex its triangles share is shaded once), and per
//! surface the group the material contract's `input.surface` reads (group
//! [`rainforge_codegen::contract::SURFACE_GROUP`]: its glTF factors and
//! textures). Surfaces drawn by one graph share its pipeline; what differs
//! between them is this per-draw group. Surfaces outside the camera's
//! frustum are not drawn.

use crate::gpu::{FLOAT, Gpu, RenderError, sampler_entry, texture_entry, uniform_entry};
use crate::scene::binding::Slot;
use crate::scene::{Scene, SurfaceMaterial};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use wgpu::util::DeviceExt;

/// `RfSurfaceBlock` of the `rf_surface` helper.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct SurfaceBlock {
    base_color: [f32; 4],
    pbr: [f32; 4],
    emission: [f32; 4],
}

impl SurfaceBlock {
    fn of(m: &SurfaceMaterial, night: bool) -> SurfaceBlock {
        let lit = if m.night_only && !night { 0.0 } else { 1.0 };
        SurfaceBlock {
            base_color: m.base_color,
            pbr: [m.metallic, m.roughness, m.normal_scale, 0.0],
            emission: [
                m.emissive[0] * lit,
                m.emissive[1] * lit,
                m.emissive[2] * lit,
                0.0,
            ],
        }
    }
}

/// A level of detail on the GPU: its error (metres; 0 for the surface as
/// it is), vertices and indices.
struct LevelDraw {
    error: f32,
    buffer: wgpu::Buffer,
    index: wgpu::Buffer,
    count: u32,
}

/// How fine a draw must be: the largest error of a level it may take.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Detail {
    /// A perspective view from `eye`, `focal_px` pixels per metre at 1 m:
    /// a level whose error covers at most [`LOD_PIXELS`] there.
    Perspective { eye: Vec3, focal_px: f32 },
    /// An orthographic view of texels of so many metres.
    Texel(f32),
}

/// The most pixels a level's error may cover where it is drawn.
pub(crate) const LOD_PIXELS: f32 = 1.0;

impl Detail {
    /// A perspective view of `camera` onto `height` pixels.
    pub(crate) fn of_camera(eye: Vec3, fov_y_deg: f32, height: u32) -> Detail {
        Detail::Perspective {
            eye,
            focal_px: height as f32 / 2.0 / (fov_y_deg.to_radians() / 2.0).tan().max(1e-3),
        }
    }

    /// The largest error acceptable for a box.
    fn error_for(&self, (lo, hi): (Vec3, Vec3)) -> f32 {
        match *self {
            Detail::Perspective { eye, focal_px } => {
                let nearest = eye.clamp(lo, hi);
                eye.distance(nearest) / focal_px.max(1e-3) * LOD_PIXELS
            }
            Detail::Texel(m) => m,
        }
    }
}

/// One surface ready to draw.
pub(crate) struct SurfaceDraw {
    pub(crate) slot: Slot,
    /// The surface as it is, then its coarser levels (rising cells).
    levels: Vec<LevelDraw>,
    block: wgpu::Buffer,
    pub(crate) group: wgpu::BindGroup,
    material: usize,
    bounds: (Vec3, Vec3),
    /// Its semantic class ([`crate::dataset::classes`]).
    class: u8,
}

/// Every surface of a scene, with the materials their groups are written
/// from.
pub(crate) struct Surfaces {
    pub(crate) layout: wgpu::BindGroupLayout,
    pub(crate) draws: Vec<SurfaceDraw>,
    materials: Vec<SurfaceMaterial>,
    /// Whether the groups were last written for the night (none: not yet).
    written: std::sync::Mutex<Option<bool>>,
    /// Whether far surfaces are drawn at their coarser levels.
    pub(crate) lod: std::sync::atomic::AtomicBool,
    /// Triangles drawn since this was last taken.
    pub(crate) drawn: std::sync::atomic::AtomicU64,
}

/// The layout of the surface group.
pub(crate) fn surface_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("surface"),
        entries: &[
            uniform_entry(0),
            sampler_entry(1),
            texture_entry(2, FLOAT),
            texture_entry(3, FLOAT),
            texture_entry(4, FLOAT),
            texture_entry(5, FLOAT),
        ],
    })
}

/// What every surface group shares: the sampler, and the textures a
/// material without its own takes (white, a flat normal map).
pub(crate) struct GroupKit {
    sampler: wgpu::Sampler,
    white: wgpu::TextureView,
    flat: wgpu::TextureView,
}

impl GroupKit {
    pub(crate) fn new(gpu: &Gpu) -> GroupKit {
        let sampler = crate::material::material_sampler(&gpu.device);
        let white = texel(gpu, "white", [255; 4]);
        // a flat normal map, exact in half floats (128 / 255 is not 0.5)
        let flat = crate::material::upload_texture(
            gpu,
            "flat normal",
            &image::DynamicImage::ImageRgba32F(image::Rgba32FImage::from_pixel(
                1,
                1,
                image::Rgba([0.5, 0.5, 1.0, 1.0]),
            )),
            false,
        );
        GroupKit {
            sampler,
            white,
            flat,
        }
    }

    /// A surface group of `block` and a material's textures (base colour,
    /// metallic-roughness, normal, emission; white or flat where none).
    pub(crate) fn group(
        &self,
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        block: &wgpu::Buffer,
        views: &[Option<wgpu::TextureView>; 4],
    ) -> Result<wgpu::BindGroup, RenderError> {
        let pick =
            |i: usize, default: &wgpu::TextureView| views[i].clone().unwrap_or(default.clone());
        let textures = [
            pick(0, &self.white),
            pick(1, &self.white),
            pick(2, &self.flat),
            pick(3, &self.white),
        ];
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: block.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&self.sampler),
            },
        ];
        for (i, t) in textures.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry {
                binding: 2 + i as u32,
                resource: wgpu::BindingResource::TextureView(t),
            });
        }
        gpu.checked("a surface's bindings", || {
            gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("surface"),
                layout,
                entries: &entries,
            })
        })
    }
}

/// The cars on the GPU: their triangles, written again each frame, and a
/// surface group for each part of each car (its paint its own), so the wet
/// layer draws them over their materials as it draws the scene's surfaces.
pub(crate) struct CarSurfaces {
    buffer: wgpu::Buffer,
    /// Per car and part: its group and its vertices in the buffer.
    pub(crate) draws: Vec<(usize, std::ops::Range<u32>)>,
    pub(crate) groups: Vec<wgpu::BindGroup>,
    blocks: Vec<(wgpu::Buffer, SurfaceMaterial)>,
    /// Vertices in use this frame.
    pub(crate) vertices: std::sync::atomic::AtomicU32,
    written: std::sync::Mutex<Option<bool>>,
}

impl CarSurfaces {
    /// Room and groups for `cars` (their paints).
    pub(crate) fn new(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        paints: &[Vec3],
    ) -> Result<CarSurfaces, RenderError> {
        use crate::scene::traffic::{CarPart, part_vertices, vertices_per_car};
        let kit = GroupKit::new(gpu);
        let device = &gpu.device;
        let none: [Option<wgpu::TextureView>; 4] = Default::default();
        let mut blocks = Vec::new();
        let mut groups = Vec::new();
        let mut add = |m: SurfaceMaterial| -> Result<usize, RenderError> {
            let block = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("car part block"),
                contents: bytemuck::bytes_of(&SurfaceBlock::of(&m, false)),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
            groups.push(kit.group(gpu, layout, &block, &none)?);
            blocks.push((block, m));
            Ok(groups.len() - 1)
        };
        // the parts every car shares, then each car's paint
        let mut shared = Vec::new();
        for part in CarPart::ALL {
            shared.push(match part {
                CarPart::Paint => None,
                p => Some(add(p.material(Vec3::ONE))?),
            });
        }
        let counts = part_vertices();
        let per_car = vertices_per_car() as u32;
        let mut draws = Vec::new();
        for (i, paint) in paints.iter().enumerate() {
            let mut at = i as u32 * per_car;
            for (k, part) in CarPart::ALL.iter().enumerate() {
                let group = match shared[k] {
                    Some(g) => g,
                    None => add(part.material(*paint))?,
                };
                let n = counts[k] as u32;
                draws.push((group, at..at + n));
                at += n;
            }
        }
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cars"),
            size: (paints.len().max(1) as u64)
                * per_car as u64
                * std::mem::size_of::<crate::scene::RoadVertex>() as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(CarSurfaces {
            buffer,
            draws,
            groups,
            blocks,
            vertices: std::sync::atomic::AtomicU32::new(0),
            written: std::sync::Mutex::new(Some(false)),
        })
    }

    /// Writes the frame's car triangles, and the lamps' groups where the
    /// night came or went.
    pub(crate) fn write(&self, gpu: &Gpu, vertices: &[crate::scene::RoadVertex], night: bool) {
        if !vertices.is_empty() {
            gpu.queue
                .write_buffer(&self.buffer, 0, bytemuck::cast_slice(vertices));
        }
        self.vertices
            .store(vertices.len() as u32, std::sync::atomic::Ordering::Relaxed);
        let mut written = self.written.lock().unwrap_or_else(|e| e.into_inner());
        if *written != Some(night) {
            *written = Some(night);
            for (b, m) in &self.blocks {
                gpu.queue
                    .write_buffer(b, 0, bytemuck::bytes_of(&SurfaceBlock::of(m, night)));
            }
        }
    }

    /// Draws the cars with the pipeline set, each part's group at `group`.
    /// Draws every car's vertices in one draw, with the pipeline set (the
    /// labels' ids: a car is the vertices' index over its count).
    pub(crate) fn draw_all(&self, pass: &mut wgpu::RenderPass<'_>) {
        let n = self.vertices.load(std::sync::atomic::Ordering::Relaxed);
        if n > 0 {
            pass.set_vertex_buffer(0, self.buffer.slice(..));
            pass.draw(0..n, 0..1);
        }
    }

    pub(crate) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, group: u32) {
        let n = self.vertices.load(std::sync::atomic::Ordering::Relaxed);
        if n == 0 {
            return;
        }
        pass.set_vertex_buffer(0, self.buffer.slice(..));
        for (g, range) in &self.draws {
            if range.end > n {
                break;
            }
            pass.set_bind_group(group, &self.groups[*g], &[]);
            pass.draw(range.clone(), 0..1);
        }
    }
}

/// A texture of one texel.
fn texel(gpu: &Gpu, label: &str, rgba: [u8; 4]) -> wgpu::TextureView {
    let img =
        image::DynamicImage::ImageRgba8(image::RgbaImage::from_pixel(1, 1, image::Rgba(rgba)));
    crate::material::upload_texture(gpu, label, &img, false)
}

impl Surfaces {
    /// The surfaces of `scene`, each drawn in `slots[i]`.
    pub(crate) fn new(
        gpu: &Gpu,
        layout: wgpu::BindGroupLayout,
        scene: &Scene,
        slots: &[Slot],
    ) -> Result<Surfaces, RenderError> {
        let device = &gpu.device;
        let kit = GroupKit::new(gpu);
        // a material's textures, uploaded once however many surfaces use it
        let mut views: Vec<[Option<wgpu::TextureView>; 4]> = Vec::new();
        for m in &scene.materials {
            let t = &m.textures;
            let up = |img: &Option<std::sync::Arc<image::RgbaImage>>, what: &str, srgb: bool| {
                img.as_ref().map(|i| {
                    let d = image::DynamicImage::ImageRgba8((**i).clone());
                    crate::material::upload_texture(gpu, &format!("{} {what}", m.name), &d, srgb)
                })
            };
            views.push([
                up(&t.base_color, "base colour", true),
                up(&t.metallic_roughness, "metallic-roughness", false),
                up(&t.normal, "normal", false),
                up(&t.emissive, "emission", true),
            ]);
        }
        let mut draws = Vec::new();
        for (s, slot) in scene.surfaces.iter().zip(slots) {
            if s.indices.is_empty() {
                continue;
            }
            let m = scene.materials.get(s.material).ok_or_else(|| {
                RenderError::Material(format!(
                    "surface {:?} names material {}, which the scene lacks",
                    s.name, s.material
                ))
            })?;
            let block = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("surface block"),
                contents: bytemuck::bytes_of(&SurfaceBlock::of(m, false)),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
            let group = kit.group(gpu, &layout, &block, &views[s.material])?;
            let upload =
                |error: f32, vertices: &[crate::scene::RoadVertex], indices: &[u32]| LevelDraw {
                    error,
                    buffer: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("surface vertices"),
                        contents: bytemuck::cast_slice(vertices),
                        usage: wgpu::BufferUsages::VERTEX,
                    }),
                    index: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("surface indices"),
                        contents: bytemuck::cast_slice(indices),
                        usage: wgpu::BufferUsages::INDEX,
                    }),
                    count: indices.len() as u32,
                };
            let mut levels = vec![upload(0.0, &s.vertices, &s.indices)];
            for l in crate::scene::lod::levels(&s.vertices, &s.indices) {
                levels.push(upload(l.error, &l.vertices, &l.indices));
            }
            draws.push(SurfaceDraw {
                slot: *slot,
                levels,
                block,
                group,
                material: s.material,
                bounds: s.bounds(),
                class: crate::dataset::classes::of_surface(&s.name, &m.name, *slot == Slot::Road),
            });
        }
        Ok(Surfaces {
            layout,
            draws,
            materials: scene.materials.clone(),
            written: std::sync::Mutex::new(Some(false)),
            lod: std::sync::atomic::AtomicBool::new(true),
            drawn: std::sync::atomic::AtomicU64::new(0),
        })
    }

    /// Writes every surface's group for the frame (lamps lit at night),
    /// where the night came or went since they were written.
    pub(crate) fn write(&self, gpu: &Gpu, night: bool) {
        let mut written = self.written.lock().unwrap_or_else(|e| e.into_inner());
        if *written == Some(night) {
            return;
        }
        *written = Some(night);
        for d in &self.draws {
            let block = SurfaceBlock::of(&self.materials[d.material], night);
            gpu.queue
                .write_buffer(&d.block, 0, bytemuck::bytes_of(&block));
        }
    }

    /// The slots that have surfaces, each once, in order.
    pub(crate) fn slots(&self) -> Vec<Slot> {
        let mut s: Vec<Slot> = self.draws.iter().map(|d| d.slot).collect();
        s.sort();
        s.dedup();
        s
    }

    /// Draws the surfaces of `slot` that `view_proj` sees, each at the
    /// coarsest level `detail` allows, with the pipeline set; their groups
    /// at `group` where given.
    pub(crate) fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        slot: Slot,
        view_proj: Mat4,
        detail: Detail,
        group: Option<u32>,
    ) {
        for d in self.draws.iter().filter(|d| d.slot == slot) {
            if !visible(view_proj, d.bounds) {
                continue;
            }
            if let Some(g) = group {
                pass.set_bind_group(g, &d.group, &[]);
            }
            self.draw_one(pass, d, detail, 0..1);
        }
    }

    fn draw_one(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        d: &SurfaceDraw,
        detail: Detail,
        instances: std::ops::Range<u32>,
    ) {
        use std::sync::atomic::Ordering;
        let level = if self.lod.load(Ordering::Relaxed) {
            let most = detail.error_for(d.bounds);
            d.levels
                .iter()
                .rev()
                .find(|l| l.error <= most)
                .unwrap_or(&d.levels[0])
        } else {
            &d.levels[0]
        };
        pass.set_vertex_buffer(0, level.buffer.slice(..));
        pass.set_index_buffer(level.index.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..level.count, 0, instances);
        self.drawn
            .fetch_add(level.count as u64 / 3, Ordering::Relaxed);
    }
}

impl Surfaces {
    /// Draws every surface that `view_proj` sees, whatever graph draws it,
    /// with a pipeline set that reads only positions (the rain map), or
    /// with `classes` each as the one instance numbered by its class (what
    /// the labels' id pipeline reads).
    pub(crate) fn draw_every(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        view_proj: Mat4,
        detail: Detail,
        classes: bool,
    ) {
        for d in &self.draws {
            if visible(view_proj, d.bounds) {
                let first = if classes { d.class as u32 } else { 0 };
                self.draw_one(pass, d, detail, first..first + 1);
            }
        }
    }
}

/// Whether any of box `bounds` may be inside the frustum of `view_proj`:
/// false only where all eight corners lie beyond one of its planes.
pub(crate) fn visible(view_proj: Mat4, (lo, hi): (Vec3, Vec3)) -> bool {
    let corners: Vec<Vec4> = (0..8)
        .map(|i| {
            let p = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            view_proj * p.extend(1.0)
        })
        .collect();
    // the clip planes -w <= x, y <= w, 0 <= z <= w
    let planes: [fn(&Vec4) -> f32; 6] = [
        |c| c.w + c.x,
        |c| c.w - c.x,
        |c| c.w + c.y,
        |c| c.w - c.y,
        |c| c.z,
        |c| c.w - c.z,
    ];
    planes
        .iter()
        .all(|plane| corners.iter().any(|c| plane(c) >= 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_behind_or_beside_the_camera_are_culled() {
        let cam = crate::scene::Camera::preset(crate::scene::CameraPreset::Driver);
        let vp = cam.view_proj(16.0 / 9.0);
        let at = |c: Vec3| (c - Vec3::splat(0.5), c + Vec3::splat(0.5));
        assert!(visible(vp, at(Vec3::new(1.6, 1.0, 20.0))), "ahead");
        assert!(!visible(vp, at(Vec3::new(1.6, 1.0, -20.0))), "behind");
        assert!(
            !visible(vp, at(Vec3::new(80.0, 1.0, 20.0))),
            "far to the right"
        );
        assert!(
            !visible(vp, at(Vec3::new(1.6, 1.0, 2000.0))),
            "past the far plane"
        );
        // a long box that passes the camera is seen
        assert!(visible(
            vp,
            (Vec3::new(-1.0, -0.1, -100.0), Vec3::new(1.0, 0.0, 100.0))
        ));
    }
}
