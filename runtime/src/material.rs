//! The material: the compiled module a graph became, its bindings (group 1:
//! the parameter block, the sampler, the textures) and its pipeline in the
//! G-buffer pass. A material swap replaces only what is here.

use crate::gpu::{
    FLOAT, PipelineSpec, depth_state, pipeline, sampler_entry, target, texture_entry, uniform_entry,
};
use crate::gpu::{Gpu, RenderError};
use crate::scene::RoadVertex;
use crate::targets::GBUFFER;
use rainforge_codegen::Interface;
use std::collections::BTreeMap;
use wgpu::util::DeviceExt;

/// The material's pipeline and bindings: all a material swap replaces.
pub(crate) struct MaterialPass {
    pub(crate) pipeline: wgpu::RenderPipeline,
    pub(crate) group: Option<wgpu::BindGroup>,
    pub(crate) uniform: Option<wgpu::Buffer>,
    /// Whether the material samples the rain ripples, and the puddle waves
    /// (only those simulations run).
    pub(crate) samples_water: [bool; 2],
    /// Whether the material reads the surface's own material (group 3).
    pub(crate) surface: bool,
    /// The layout of `group` (none: the material binds nothing), and the
    /// module's WGSL: what the reference tracer builds the material's ray
    /// module from ([`crate::reference`]).
    pub(crate) layout: Option<wgpu::BindGroupLayout>,
    pub(crate) wgsl: String,
}

pub(crate) fn material_pass(
    gpu: &Gpu,
    frame_layout: &wgpu::BindGroupLayout,
    surface_layout: &wgpu::BindGroupLayout,
    material: &Material,
) -> Result<MaterialPass, RenderError> {
    let device = &gpu.device;
    let linked = crate::linked_source(&material.wgsl);
    let module = gpu.checked("the material shader", || {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("material"),
            source: wgpu::ShaderSource::Wgsl(linked.into()),
        })
    })?;
    let (layout, group, uniform) = material_bindings(gpu, material)?;
    let road_layout = wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<RoadVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4],
    };
    let gbuffer_targets: Vec<_> = GBUFFER.iter().map(|f| target(*f)).collect();
    let mut layouts = vec![Some(frame_layout), layout.as_ref()];
    if material.interface.surface {
        // group 2 is the probes'; the surface's own material is group 3
        layouts.extend([None, Some(surface_layout)]);
    }
    let pipeline = gpu.checked("the material pipeline", || {
        pipeline(
            device,
            PipelineSpec {
                label: "material",
                module: &module,
                vs: crate::VERTEX_ENTRY,
                fs: rainforge_codegen::contract::FRAGMENT_ENTRY,
                buffers: &[Some(road_layout)],
                layouts: &layouts,
                targets: &gbuffer_targets,
                depth: depth_state(true, wgpu::CompareFunction::Less),
            },
        )
    })?;
    Ok(MaterialPass {
        pipeline,
        group,
        uniform,
        // the simulations the compiled interface says the material samples,
        // in the contract's order (the water pass binds them so)
        samples_water: rainforge_codegen::SIMULATIONS
            .map(|(name, _)| material.interface.simulations.iter().any(|s| s == name)),
        surface: material.interface.surface,
        layout,
        wgsl: material.wgsl.clone(),
    })
}

/// A material ready to bind: the compiled module, its interface, the values
/// of its uniform block and its textures.
#[derive(Debug, Clone)]
pub struct Material {
    pub wgsl: String,
    pub interface: Interface,
    /// Textures by binding name: 8 bits per channel upload as RGBA8,
    /// 16 bits and float as RGBA16 float.
    pub textures: BTreeMap<String, image::DynamicImage>,
    /// Fields baked for the other bindings when the material is bound
    /// ([`crate::fields::bind`]).
    pub fields: Vec<FieldSource>,
    /// Where the material holds standing water, for what reads it on the
    /// CPU (the puddle under each wheel); none: no puddles there.
    pub water: Option<std::sync::Arc<WaterProbe>>,
}

/// A material graph evaluated on the CPU at points of the road: the
/// material output's `water_depth` (0 none .. 1 a full puddle). Textures
/// the graph samples read as the material's (once bound: files and baked
/// fields), sampled as the GPU's sampler does; unbound ones read black.
#[derive(Debug)]
pub struct WaterProbe {
    graph: rainforge_graph::Graph,
    analysis: rainforge_graph::Analysis,
    index: usize,
    textures: BTreeMap<String, rainforge_graph::eval::Texels>,
}

impl WaterProbe {
    /// The probe of a material graph (with its parameter values set); none
    /// where the graph does not analyse or never writes water depth.
    pub fn new(graph: &rainforge_graph::Graph) -> Option<WaterProbe> {
        let lib = rainforge_graph::library();
        // the CPU evaluates a function's nodes in place of its calls
        let inlined;
        let graph = if rainforge_graph::function::has_calls(graph) {
            inlined = rainforge_graph::function::inline(graph, lib);
            &inlined
        } else {
            graph
        };
        let analysis = rainforge_graph::analyze(graph, lib);
        if !analysis.errors.is_empty()
            || graph.kind != rainforge_graph::document::GraphKind::Material
        {
            return None;
        }
        let out = graph.node(analysis.output?)?;
        let def = lib.get(&out.kind)?;
        let index = def.inputs.iter().position(|i| i.name == "water_depth")?;
        let written = out.inputs.contains_key("water_depth")
            || graph
                .links
                .iter()
                .any(|l| l.to.node == out.id && l.to.port == "water_depth");
        written.then(|| WaterProbe {
            graph: graph.clone(),
            analysis,
            index,
            textures: BTreeMap::new(),
        })
    }

    /// The same probe reading `textures` (those the graph samples).
    pub fn with_textures(&self, textures: &BTreeMap<String, image::DynamicImage>) -> WaterProbe {
        let sampled = rainforge_presets::fields::sampled_textures(&self.graph);
        let textures = textures
            .iter()
            .filter(|(name, _)| sampled.contains(name))
            .map(|(name, img)| {
                let f = img.to_rgba32f();
                (
                    name.clone(),
                    rainforge_graph::eval::Texels {
                        width: f.width(),
                        height: f.height(),
                        data: f.pixels().map(|p| p.0).collect(),
                    },
                )
            })
            .collect();
        WaterProbe {
            graph: self.graph.clone(),
            analysis: self.analysis.clone(),
            index: self.index,
            textures,
        }
    }

    /// Standing water at a point of the road (y = 0), 0 .. 1, where
    /// `surface` is what the material sees there (`FrameState::surface_at`).
    pub fn depth(&self, surface: &rainforge_graph::eval::Surface) -> f32 {
        // the graph's parameters at the values it was built with
        let params = |name: &str| self.graph.parameter(name).map(|p| p.default);
        rainforge_graph::eval::evaluate_point(
            &self.graph,
            rainforge_graph::library(),
            &self.analysis,
            surface,
            &params,
            &self.textures,
        )
        .ok()
        .and_then(|v| v.get(self.index).map(|v| v.components()[0]))
        .filter(|d| d.is_finite())
        .map_or(0.0, |d| d.clamp(0.0, 1.0))
    }
}

impl Material {
    /// A material graph that samples no textures, compiled.
    pub fn of_graph(graph: &rainforge_graph::Graph) -> Result<Material, String> {
        let compiled = rainforge_codegen::compile(graph).map_err(|e| e.to_string())?;
        Ok(Material {
            wgsl: compiled.wgsl,
            interface: compiled.interface,
            textures: BTreeMap::new(),
            fields: Vec::new(),
            water: WaterProbe::new(graph).map(std::sync::Arc::new),
        })
    }

    /// The uniform block filled with the interface's defaults.
    pub(crate) fn uniform_bytes(&self) -> Vec<u8> {
        crate::gpu::uniform_bytes(&self.interface, &BTreeMap::new())
    }
}

/// A texture's mip chain as RGBA floats, level 0 the texture: each level
/// the 2 x 2 mean of the one above (the last row or column of an odd side
/// repeated), down to 1 x 1.
fn mip_chain(img: &image::DynamicImage) -> Vec<(u32, u32, Vec<f32>)> {
    let top = img.to_rgba32f();
    let mut levels = vec![(top.width(), top.height(), top.into_raw())];
    loop {
        let (w, h, above) = levels.last().expect("level 0");
        let (w, h) = (*w, *h);
        if w == 1 && h == 1 {
            break;
        }
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let at =
            |x: u32, y: u32, c: usize| above[((y.min(h - 1) * w + x.min(w - 1)) * 4) as usize + c];
        let mut next = Vec::with_capacity((nw * nh * 4) as usize);
        for y in 0..nh {
            for x in 0..nw {
                let (x0, y0) = (2 * x, 2 * y);
                for c in 0..4 {
                    next.push(
                        0.25 * (at(x0, y0, c)
                            + at(x0 + 1, y0, c)
                            + at(x0, y0 + 1, c)
                            + at(x0 + 1, y0 + 1, c)),
                    );
                }
            }
        }
        levels.push((nw, nh, next));
    }
    levels
}

type MaterialBindings = (
    Option<wgpu::BindGroupLayout>,
    Option<wgpu::BindGroup>,
    Option<wgpu::Buffer>,
);

/// The material's bind group (group 1) from its interface.
fn material_bindings(gpu: &Gpu, m: &Material) -> Result<MaterialBindings, RenderError> {
    let device = &gpu.device;
    let iface = &m.interface;
    if iface.uniforms.is_none() && iface.textures.is_empty() {
        return Ok((None, None, None));
    }
    let mut entries = Vec::new();
    if let Some(u) = &iface.uniforms {
        entries.push(uniform_entry(u.binding));
    }
    if let Some((_, binding)) = iface.sampler {
        entries.push(sampler_entry(binding));
    }
    for t in &iface.textures {
        entries.push(texture_entry(t.binding, FLOAT));
    }
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material"),
        entries: &entries,
    });
    let uniform = iface.uniforms.as_ref().map(|u| {
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("material parameters"),
            contents: &m.uniform_bytes(),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        (buffer, u.binding)
    });
    let sampler = material_sampler(device);
    let mut views = Vec::new();
    for t in &iface.textures {
        let img = m.textures.get(&t.name).ok_or_else(|| {
            RenderError::Material(format!(
                "the material samples texture {:?}, which was not provided",
                t.name
            ))
        })?;
        views.push((t.binding, upload_texture(gpu, &t.name, img, false)));
    }
    let mut group_entries = Vec::new();
    if let Some((buffer, binding)) = &uniform {
        group_entries.push(wgpu::BindGroupEntry {
            binding: *binding,
            resource: buffer.as_entire_binding(),
        });
    }
    if let Some((_, binding)) = iface.sampler {
        group_entries.push(wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::Sampler(&sampler),
        });
    }
    for (binding, v) in &views {
        group_entries.push(wgpu::BindGroupEntry {
            binding: *binding,
            resource: wgpu::BindingResource::TextureView(v),
        });
    }
    let group = gpu.checked("the material's bindings", || {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("material"),
            layout: &layout,
            entries: &group_entries,
        })
    })?;
    Ok((Some(layout), Some(group), uniform.map(|(b, _)| b)))
}

/// The sampler of a material's textures: repeating, trilinear.
pub(crate) fn material_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("material sampler"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        // trilinear; anisotropic filtering cost the G-buffer pass 3x on
        // lavapipe
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    })
}

/// Uploads a texture with its full mip chain: 8 bits per channel as RGBA8
/// (sRGB-encoded where `srgb`), more precision as half floats (filterable
/// everywhere, unlike 16-bit normalised or 32-bit float), so that surfaces
/// far away and at grazing angles do not alias.
pub(crate) fn upload_texture(
    gpu: &Gpu,
    label: &str,
    img: &image::DynamicImage,
    srgb: bool,
) -> wgpu::TextureView {
    let device = &gpu.device;
    // 8 bits as they are; more precision as half floats (filterable
    // everywhere, unlike 16-bit normalised or 32-bit float); a full mip
    // chain, so that the road far away and at grazing angles does not
    // alias
    let eight = matches!(
        img,
        image::DynamicImage::ImageRgba8(_)
            | image::DynamicImage::ImageRgb8(_)
            | image::DynamicImage::ImageLuma8(_)
            | image::DynamicImage::ImageLumaA8(_)
    );
    let (format, per_texel) = if eight && srgb {
        (wgpu::TextureFormat::Rgba8UnormSrgb, 4)
    } else if eight {
        (wgpu::TextureFormat::Rgba8Unorm, 4)
    } else {
        (wgpu::TextureFormat::Rgba16Float, 8)
    };
    let levels = mip_chain(img);
    let tex = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: img.width(),
            height: img.height(),
            depth_or_array_layers: 1,
        },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (level, (w, h, texels)) in levels.iter().enumerate() {
        let bytes: Vec<u8> = if eight {
            texels
                .iter()
                .map(|&v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
                .collect()
        } else {
            texels
                .iter()
                .flat_map(|&v| half::f16::from_f32(v).to_bits().to_le_bytes())
                .collect()
        };
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &tex,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(per_texel * w),
                rows_per_image: Some(*h),
            },
            wgpu::Extent3d {
                width: *w,
                height: *h,
                depth_or_array_layers: 1,
            },
        );
    }
    tex.create_view(&Default::default())
}

/// A field to bake for a material: its compiled module and what it feeds.
#[derive(Debug, Clone)]
pub struct FieldSource {
    /// The field's name, for messages.
    pub name: String,
    pub wgsl: String,
    pub interface: Interface,
    pub size: u32,
    pub seed: u32,
    /// Whether the seed is the preset's (so that the scene's seed, e.g.
    /// `render --seed`, replaces it).
    pub follows_seed: bool,
    /// The cache key of the graph at this size and seed
    /// ([`rainforge_presets::fields::cache_key`]).
    pub key: String,
    /// The graph, with its parameter values as defaults (for the key).
    pub graph: rainforge_graph::Graph,
    /// Texture binding -> output.
    pub textures: BTreeMap<String, String>,
    /// The images its `field.image` nodes read (their content is in `key`).
    pub images: crate::bake::FieldImages,
    /// Their files (for a bundle, which copies them).
    pub image_files: BTreeMap<String, std::path::PathBuf>,
}

impl FieldSource {
    /// Compiles a preset's field reference (files relative to `base_dir`)
    /// under the preset's seed. Errors name the field.
    pub fn of(
        r: &rainforge_presets::fields::FieldRef,
        base_dir: &std::path::Path,
        preset_seed: u64,
    ) -> Result<FieldSource, String> {
        let resolved = rainforge_presets::fields::resolve(r, base_dir)?;
        let compiled = rainforge_codegen::compile(&resolved.graph)
            .map_err(|e| format!("field {:?}: {e}", r.field))?;
        let seed = r.seed_under(preset_seed);
        // the images, beside the field's file
        let folder = rainforge_presets::document::folder_of(&base_dir.join(&r.field));
        let images = crate::bake::load_images(&compiled.interface, &folder)
            .map_err(|e| format!("field {:?}: {e}", r.field))?;
        Ok(FieldSource {
            name: resolved.name,
            wgsl: compiled.wgsl,
            interface: compiled.interface,
            size: r.size,
            seed,
            follows_seed: r.seed.is_none(),
            key: keyed(
                rainforge_presets::fields::cache_key(&resolved.graph, r.size, seed),
                &images,
            ),
            graph: resolved.graph,
            textures: r.textures.clone(),
            image_files: images.keys().map(|f| (f.clone(), folder.join(f))).collect(),
            images,
        })
    }

    /// The same field under another preset seed (unchanged where the
    /// reference fixes its own seed).
    pub fn reseeded(&self, preset_seed: u64) -> FieldSource {
        if !self.follows_seed {
            return self.clone();
        }
        let seed = (preset_seed ^ (preset_seed >> 32)) as u32;
        FieldSource {
            seed,
            key: keyed(
                rainforge_presets::fields::cache_key(&self.graph, self.size, seed),
                &self.images,
            ),
            ..self.clone()
        }
    }
}

/// A field's cache key with the content of the images it reads: a picture
/// edited elsewhere bakes again.
fn keyed(key: String, images: &crate::bake::FieldImages) -> String {
    if images.is_empty() {
        return key;
    }
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for (file, img) in images {
        h.update(file.as_bytes());
        h.update(img.as_bytes());
    }
    let digest = h.finalize();
    let hex: String = digest[..8].iter().map(|b| format!("{b:02x}")).collect();
    format!("{key}-{hex}")
}
