//! The rain-occlusion map drawn as a pass: before the effects step and the
//! surfaces are drawn, from the sky along the fall direction
//! ([`crate::resources::rain_map`] holds the map).

use super::{FrameContext, Pass, Resource};
use crate::gpu::{Gpu, RenderError};
use crate::resources::rain_map::RainMap;

/// The pass that draws the map before the effects step and the surfaces
/// are drawn.
pub struct RainMapPass(pub(crate) std::sync::Arc<RainMap>);

impl Pass for RainMapPass {
    fn name(&self) -> &'static str {
        "rain map"
    }
    fn reads(&self) -> &'static [Resource] {
        &[]
    }
    fn writes(&self) -> &'static [Resource] {
        &[]
    }
    fn prepare_writes(&self) -> &'static [Resource] {
        &[Resource::RainMap]
    }
    fn prepare_name(&self) -> Option<&'static str> {
        Some("rain map")
    }
    fn prepare(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        self.0.update(gpu, ctx.state, ctx.surfaces)
    }
    fn encode(&self, _: &FrameContext, _: &mut wgpu::CommandEncoder) {}
}
