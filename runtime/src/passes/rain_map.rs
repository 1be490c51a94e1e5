//! The rain-occlusion map drawn as a pass: before the effects step and the
//! surfaces are drawn, from the sky along the fall direction
//! ([`crate::resources::rain_map`] holds the map); and the same drawing
//! along the sunlight, the sun's shadow map.

use super::{FrameContext, Pass, Resource};
use crate::gpu::{Gpu, RenderError};
use crate::resources::rain_map::{MapKind, RainMap};

/// The pass that draws the map before the effects step and the surfaces
/// are drawn.
pub struct RainMapPass(pub(crate) std::sync::Arc<RainMap>);

impl Pass for RainMapPass {
    fn name(&self) -> &'static str {
        match self.0.kind() {
            MapKind::Rain => "rain map",
            MapKind::Sun => "sun map",
        }
    }
    fn reads(&self) -> &'static [Resource] {
        &[]
    }
    fn writes(&self) -> &'static [Resource] {
        &[]
    }
    fn prepare_writes(&self) -> &'static [Resource] {
        match self.0.kind() {
            MapKind::Rain => &[Resource::RainMap],
            MapKind::Sun => &[Resource::SunMap],
        }
    }
    fn prepare_name(&self) -> Option<&'static str> {
        Some(self.name())
    }
    fn prepare(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        self.0.update(gpu, ctx.state, ctx.surfaces)
    }
    fn encode(&self, _: &FrameContext, _: &mut wgpu::CommandEncoder) {}
}
