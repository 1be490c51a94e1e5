//! The render targets a frame uses, and their formats.

/// Largest output side, pixels.
pub const MAX_SIZE: u32 = rainforge_presets::dataset::MAX_SIZE;
pub const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The features that let the linear radiance be 32-bit floats.
pub const HDR_FEATURES: wgpu::Features =
    wgpu::Features::FLOAT32_BLENDABLE.union(wgpu::Features::FLOAT32_FILTERABLE);

/// The linear radiance: 32-bit floats where the device blends and filters
/// them (the effects blend many faint particles into it, and half floats
/// round each blend of a faint far drop to a step of the half's precision,
/// which adds up), else half floats.
pub fn hdr(device: &wgpu::Device) -> wgpu::TextureFormat {
    if device.features().contains(HDR_FEATURES) {
        wgpu::TextureFormat::Rgba32Float
    } else {
        wgpu::TextureFormat::Rgba16Float
    }
}
/// The planar reflection's radiance (a mirror image, drawn once).
pub const REFLECTION: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The output: 8-bit sRGB, encoded by the store (read back as sRGB bytes).
pub const OUTPUT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// G-buffer formats: 8 bits where the values are in 0..1 and smooth (albedo
/// and metallic, the encoded normal and roughness), half floats for emission
/// (HDR) and water depth (small values that drive thresholds).
pub const GBUFFER: [wgpu::TextureFormat; 4] = [
    wgpu::TextureFormat::Rgba8Unorm,
    wgpu::TextureFormat::Rgba8Unorm,
    wgpu::TextureFormat::Rgba16Float,
    wgpu::TextureFormat::Rgba16Float,
];

/// The frame's render targets at one size. Passes name them by
/// [`crate::passes::Resource`].
pub struct Targets {
    pub width: u32,
    pub height: u32,
    /// The contract's four G-buffer targets.
    pub gbuffer: Vec<wgpu::TextureView>,
    pub depth: wgpu::TextureView,
    /// The planar reflection, half resolution, and its depth.
    pub reflection: wgpu::TextureView,
    pub reflection_depth: wgpu::TextureView,
    /// Linear radiance before tone mapping.
    pub hdr: wgpu::TextureView,
    pub hdr_texture: wgpu::Texture,
    /// The tone-mapped sRGB image.
    pub output: wgpu::Texture,
    pub output_view: wgpu::TextureView,
    /// The labels' targets, where the frame is labelled
    /// ([`crate::passes::labels`]).
    pub labels: Option<LabelTargets>,
}

/// Per pixel id of what is drawn: class in the low 8 bits, the car's
/// instance (1 up) above them.
pub const IDS: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// The labels' values: raw depth, the effects' opacity, wetness, water.
pub const LABEL_VALUES: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
/// Which effect covers a pixel most, and how much.
pub const LABEL_EFFECTS: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The opacity of the drops on the glass (the lens effects) over a pixel.
pub const LABEL_LENS: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

/// The targets of a labelled frame: the ids (and their own depth), the
/// radiance before the effects and after each of them, the values the
/// labels are made of, and the frame without its effects, tone mapped.
pub struct LabelTargets {
    pub ids: wgpu::Texture,
    pub ids_view: wgpu::TextureView,
    pub ids_depth: wgpu::TextureView,
    /// Layer 0: the radiance before the effects; layer k: after effect k.
    pub snapshots: wgpu::Texture,
    pub snapshots_view: wgpu::TextureView,
    /// Layer 0 alone.
    pub before_effects: wgpu::TextureView,
    pub layers: u32,
    pub values: wgpu::Texture,
    pub values_view: wgpu::TextureView,
    pub effects: wgpu::Texture,
    pub effects_view: wgpu::TextureView,
    /// The opacity of the drops on the glass (the lens effects).
    pub lens: wgpu::Texture,
    pub lens_view: wgpu::TextureView,
    /// The frame without its effects (sRGB, as the output).
    pub wet: wgpu::Texture,
    pub wet_view: wgpu::TextureView,
}

/// The label targets at `width` x `height` for a frame of `effects` effects.
pub fn make_label_targets(
    device: &wgpu::Device,
    width: u32,
    height: u32,
    effects: u32,
) -> LabelTargets {
    let copy = wgpu::TextureUsages::COPY_SRC;
    let ids = texture(device, "ids", width, height, IDS, copy);
    let ids_depth = texture(
        device,
        "ids depth",
        width,
        height,
        DEPTH,
        wgpu::TextureUsages::empty(),
    )
    .create_view(&Default::default());
    let layers = effects + 1;
    let snapshots = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("radiance after each effect"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: layers,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: hdr(device),
        // and read back: the embedding's masks (crate::looks::Looks::read_masks)
        usage: wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let snapshots_view = snapshots.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    });
    let before_effects = snapshots.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2),
        base_array_layer: 0,
        array_layer_count: Some(1),
        ..Default::default()
    });
    let values = texture(device, "label values", width, height, LABEL_VALUES, copy);
    let effects_t = texture(device, "label effects", width, height, LABEL_EFFECTS, copy);
    let lens = texture(device, "label lens", width, height, LABEL_LENS, copy);
    let wet = texture(
        device,
        "without effects",
        width,
        height,
        OUTPUT,
        copy | wgpu::TextureUsages::COPY_DST,
    );
    LabelTargets {
        ids_view: ids.create_view(&Default::default()),
        ids,
        ids_depth,
        snapshots_view,
        before_effects,
        snapshots,
        layers,
        values_view: values.create_view(&Default::default()),
        values,
        effects_view: effects_t.create_view(&Default::default()),
        effects: effects_t,
        lens_view: lens.create_view(&Default::default()),
        lens,
        wet_view: wet.create_view(&Default::default()),
        wet,
    }
}

pub(crate) fn texture(
    device: &wgpu::Device,
    label: &str,
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
    extra: wgpu::TextureUsages,
) -> wgpu::Texture {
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
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | extra,
        view_formats: &[],
    })
}

/// Makes every target at `width` x `height`.
pub fn make_targets(device: &wgpu::Device, width: u32, height: u32) -> Targets {
    let none = wgpu::TextureUsages::empty();
    let view = |t: wgpu::Texture| t.create_view(&Default::default());
    let gbuffer: Vec<wgpu::TextureView> = GBUFFER
        .iter()
        .enumerate()
        .map(|(i, f)| {
            view(texture(
                device,
                &format!("g-buffer {i}"),
                width,
                height,
                *f,
                none,
            ))
        })
        .collect();
    let depth = view(texture(device, "depth", width, height, DEPTH, none));
    let (rw, rh) = (width.div_ceil(2), height.div_ceil(2));
    let reflection = view(texture(device, "reflection", rw, rh, REFLECTION, none));
    let reflection_depth = view(texture(device, "reflection depth", rw, rh, DEPTH, none));
    let hdr_texture = texture(
        device,
        "hdr",
        width,
        height,
        hdr(device),
        // written: the reference's traced image, which the effects are
        // composited over
        wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST,
    );
    let hdr = hdr_texture.create_view(&Default::default());
    let output = texture(
        device,
        "output",
        width,
        height,
        OUTPUT,
        wgpu::TextureUsages::COPY_SRC,
    );
    let output_view = output.create_view(&Default::default());
    Targets {
        width,
        height,
        gbuffer,
        depth,
        reflection,
        reflection_depth,
        hdr,
        hdr_texture,
        output,
        output_view,
        labels: None,
    }
}
