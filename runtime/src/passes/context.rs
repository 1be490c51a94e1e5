//! What the passes of a frame share: the context every pass encodes with
//! (the targets, the frame's uniforms as bind groups, the scene's geometry,
//! the materials, the resources one pass writes for another) and what the
//! passes are built with. Below the passes, above what it names.

use crate::frame::FrameState;
use crate::material::MaterialPass;
use crate::targets::Targets;

/// What every pass of a frame may use: the targets, the frame's uniforms
/// (as bind groups), the scene's geometry and the material.
pub struct FrameContext<'a> {
    pub targets: &'a Targets,
    pub state: &'a FrameState,
    /// Group 0 for the main camera, and for the camera mirrored in the road.
    pub frame_group: &'a wgpu::BindGroup,
    pub reflect_frame_group: &'a wgpu::BindGroup,
    pub geometry: &'a Geometry,
    /// The cars of this frame: where they are, how fast, and every wheel's
    /// contact point, velocity and the water film under it.
    pub cars: &'a [crate::scene::traffic::CarState],
    /// The road's material.
    pub(crate) material: &'a MaterialPass,
    /// The wet layer's and the bound graphs' ([`crate::scene::binding::Slot`]).
    pub(crate) surface_materials: &'a [MaterialPass],
    pub(crate) surfaces: &'a crate::surfaces::Surfaces,
    /// Where the material holds standing water.
    pub(crate) water: Option<&'a crate::material::WaterProbe>,
    /// The water under a wheel, from the surface it stands on.
    pub(crate) wheel_water: &'a crate::scene::ground::WheelWater,
    /// Where this frame's landings of the effects' drops strike the
    /// ripples, as the water runs them; none: they strike nothing.
    pub(crate) landing_feed: Option<crate::resources::landings::LandingFeed>,
    /// Which material this is (it counts the renderer's material swaps).
    pub(crate) material_generation: u64,
    pub(crate) frame: &'a crate::frame::uniforms::FrameUniform,
    /// The frame uniform of the camera mirrored in the road.
    pub(crate) reflect_frame: &'a crate::frame::uniforms::FrameUniform,
    pub(crate) lighting: &'a crate::frame::uniforms::LightingUniform,
    /// Whether a pass after the lighting tone maps the frame (the effects,
    /// which draw into the linear radiance first): the lighting then writes
    /// the radiance alone, and the frame is tone mapped once.
    pub(crate) tone_mapped_later: bool,
}

/// The cars' triangles and their parts' groups (the scene's surfaces are
/// in [`crate::surfaces`]).
pub struct Geometry {
    pub(crate) cars: crate::surfaces::CarSurfaces,
}

impl Geometry {
    /// Draws the cars with the pipeline set, their parts' surface groups at
    /// `group`.
    pub fn draw_cars(&self, pass: &mut wgpu::RenderPass<'_>, group: u32) {
        self.cars.draw(pass, group);
    }
}

/// What the passes share when they are built.
pub struct Shared<'a> {
    pub device: &'a wgpu::Device,
    /// Group 0: the frame uniform (binding 0) and the lighting uniform (1).
    pub frame_layout: &'a wgpu::BindGroupLayout,
    pub linear_clamp: &'a wgpu::Sampler,
    /// The surface group (group 3) of the scene's surfaces.
    pub surface_layout: &'a wgpu::BindGroupLayout,
    /// The rain-occlusion map the effects collide with.
    pub rain_map: &'a crate::resources::rain_map::RainMap,
}
