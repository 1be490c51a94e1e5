//! The render targets a frame uses, and their formats.

/// Largest output side, pixels.
pub const MAX_SIZE: u32 = 8192;
pub const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
pub const HDR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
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
    let reflection = view(texture(device, "reflection", rw, rh, HDR, none));
    let reflection_depth = view(texture(device, "reflection depth", rw, rh, DEPTH, none));
    let hdr_texture = texture(
        device,
        "hdr",
        width,
        height,
        HDR,
        wgpu::TextureUsages::COPY_SRC,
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
    }
}
