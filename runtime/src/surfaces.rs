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

/// One surface ready to draw.
pub(crate) struct SurfaceDraw {
    pub(crate) slot: Slot,
    buffer: wgpu::Buffer,
    index: wgpu::Buffer,
    count: u32,
    block: wgpu::Buffer,
    pub(crate) group: wgpu::BindGroup,
    material: usize,
    bounds: (Vec3, Vec3),
}

/// Every surface of a scene, with the materials their groups are written
/// from.
pub(crate) struct Surfaces {
    pub(crate) layout: wgpu::BindGroupLayout,
    pub(crate) draws: Vec<SurfaceDraw>,
    materials: Vec<SurfaceMaterial>,
    /// Whether the groups were last written for the night (none: not yet).
    written: std::sync::Mutex<Option<bool>>,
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
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("surface sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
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
            let v = &views[s.material];
            let pick =
                |i: usize, default: &wgpu::TextureView| v[i].clone().unwrap_or(default.clone());
            let textures = [
                pick(0, &white),
                pick(1, &white),
                pick(2, &flat),
                pick(3, &white),
            ];
            let mut entries = vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: block.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ];
            for (i, t) in textures.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry {
                    binding: 2 + i as u32,
                    resource: wgpu::BindingResource::TextureView(t),
                });
            }
            let group = gpu.checked("a surface's bindings", || {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("surface"),
                    layout: &layout,
                    entries: &entries,
                })
            })?;
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("surface vertices"),
                contents: bytemuck::cast_slice(&s.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            });
            let index = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("surface indices"),
                contents: bytemuck::cast_slice(&s.indices),
                usage: wgpu::BufferUsages::INDEX,
            });
            draws.push(SurfaceDraw {
                slot: *slot,
                buffer,
                index,
                count: s.indices.len() as u32,
                block,
                group,
                material: s.material,
                bounds: s.bounds(),
            });
        }
        Ok(Surfaces {
            layout,
            draws,
            materials: scene.materials.clone(),
            written: std::sync::Mutex::new(Some(false)),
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

    /// Draws the surfaces of `slot` that `view_proj` sees, with the
    /// pipeline set; their groups at `group` where given.
    pub(crate) fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        slot: Slot,
        view_proj: Mat4,
        group: Option<u32>,
    ) {
        for d in self.draws.iter().filter(|d| d.slot == slot) {
            if !visible(view_proj, d.bounds) {
                continue;
            }
            if let Some(g) = group {
                pass.set_bind_group(g, &d.group, &[]);
            }
            d.draw(pass);
        }
    }
}

impl SurfaceDraw {
    fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_vertex_buffer(0, self.buffer.slice(..));
        pass.set_index_buffer(self.index.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..self.count, 0, 0..1);
    }
}

impl Surfaces {
    /// Draws every surface that `view_proj` sees, whatever graph draws it,
    /// with a pipeline set that reads only positions (the rain map).
    pub(crate) fn draw_every(&self, pass: &mut wgpu::RenderPass<'_>, view_proj: Mat4) {
        for d in &self.draws {
            if visible(view_proj, d.bounds) {
                d.draw(pass);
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
