//! The frame as a list of passes. Each pass is a module (a folder for the
//! larger ones: [`effects`], [`water`]) with its WGSL beside it and an
//! implementation of [`Pass`]; it declares the targets it reads and writes,
//! and the renderer orders the list by those declarations ([`order`]) and
//! encodes each pass in turn. What passes share lives below them: the frame
//! state and context in [`crate::frame`], pipeline helpers in
//! [`crate::gpu`], buffers one pass writes and another reads in
//! [`crate::resources`].
//!
//! The reflection, G-buffer and lighting passes are the list
//! `Renderer::new` makes; the renderer holds the water pass and the effects
//! pass beside them (it reads their statistics and sets their parameters),
//! replaced by `Renderer::set_water` and `Renderer::set_effects`, and
//! orders all of them as one list (water first, effects last, as their
//! declarations allow). No pass is looked up by its type.
//!
//! The passes of the road scene, in the order the declarations give:
//! 0. [`water`]: the rain ripples and the puddle waves, stepped on the GPU;
//!    their maps are the frame group's bindings 2 to 5, which materials
//!    sample;
//! 1. [`reflection`] (half resolution): the sky and the props mirrored in the
//!    road plane, shaded forward: the planar reflection of the thesis;
//! 2. [`gbuffer`]: the props with their own fragment stage and the road with
//!    the material's generated `fs_material`, into the contract's targets;
//! 3. [`lighting`]: GGX + Smith + Fresnel-Schlick for the sun, lamps and
//!    headlights, energy-conserving diffuse, sky ambient, the planar reflection
//!    (distorted by the normal, stretched by roughness), standing water as
//!    water (its waves are the material's normal), extinction from the rain; then exposure and the ACES
//!    fit into the sRGB output, beside the linear radiance;
//! 4. [`effects`] (when the frame has effects): the particle systems of
//!    effect graphs, simulated at a fixed step and blended over the linear
//!    radiance, which it then tone maps into the output again.
//!
//! Before the frame is encoded each pass prepares what must be submitted
//! first (the simulations' steps), the effects before the rest: the water
//! takes the [`crate::resources::landings`] of the effects' drops on the
//! ripple tile.

pub mod effects;
pub mod gbuffer;
pub mod lighting;
pub mod reflection;
pub mod water;

use crate::frame::{FrameContext, FrameState, Shared};
use crate::targets::Targets;
use rainforge_codegen::contract::PRELUDE;

use crate::frame::{COMMON, FULLSCREEN};
pub(crate) const PROPS: &str = include_str!("props.wgsl");

/// A target passes read and write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Resource {
    /// The planar reflection (and its depth).
    Reflection,
    /// The contract's G-buffer targets.
    GBuffer,
    /// The scene's depth.
    Depth,
    /// Linear radiance.
    Hdr,
    /// The tone-mapped image.
    Output,
    /// The water simulations' maps (frame group, bindings 2 to 5).
    Water,
}

/// One pass of the frame.
pub trait Pass {
    fn name(&self) -> &'static str;
    /// Targets the pass reads, written by passes before it.
    fn reads(&self) -> &'static [Resource];
    /// Targets the pass writes.
    fn writes(&self) -> &'static [Resource];
    /// Whether the pass runs in this frame.
    fn enabled(&self, state: &FrameState) -> bool {
        let _ = state;
        true
    }
    /// (Re)binds the targets the pass reads, after they were (re)made.
    fn bind(&mut self, shared: &Shared, targets: &Targets) {
        let _ = (shared, targets);
    }
    /// Work before the frame's encoder: what must be submitted first
    /// (simulation steps).
    fn prepare(
        &self,
        gpu: &crate::gpu::Gpu,
        ctx: &FrameContext,
    ) -> Result<(), crate::gpu::RenderError> {
        let _ = (gpu, ctx);
        Ok(())
    }
    fn encode(&self, ctx: &FrameContext, enc: &mut wgpu::CommandEncoder);
}

/// An order for the passes in which every pass comes after the passes that
/// write what it reads, and otherwise keeps its place in the list. Refuses a
/// read nothing writes, and passes that need each other.
pub fn order(passes: &[&dyn Pass]) -> Result<Vec<usize>, String> {
    let n = passes.len();
    let mut needs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (j, p) in passes.iter().enumerate() {
        for r in p.reads() {
            let writers: Vec<usize> = (0..n)
                .filter(|&i| i != j && passes[i].writes().contains(r))
                .collect();
            if writers.is_empty() {
                return Err(format!(
                    "pass {:?} reads {r:?}, which no pass writes",
                    p.name()
                ));
            }
            needs[j].extend(writers);
        }
    }
    let mut done = vec![false; n];
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let next = (0..n).find(|&j| !done[j] && needs[j].iter().all(|&i| done[i]));
        match next {
            Some(j) => {
                done[j] = true;
                out.push(j);
            }
            None => {
                let stuck: Vec<&str> = (0..n)
                    .filter(|&j| !done[j])
                    .map(|j| passes[j].name())
                    .collect();
                return Err(format!("passes {stuck:?} read each other's targets"));
            }
        }
    }
    Ok(out)
}

/// The shaders of the runtime, without a material, as one WGSL text per
/// module (for validation and tests).
pub fn runtime_modules() -> [(&'static str, String); 4] {
    [
        ("props", format!("{PRELUDE}{COMMON}{PROPS}")),
        ("sky", format!("{PRELUDE}{COMMON}{FULLSCREEN}")),
        (
            "lighting",
            format!("{PRELUDE}{COMMON}{FULLSCREEN}{}", lighting::WGSL),
        ),
        (
            "tonemap",
            format!("{PRELUDE}{COMMON}{FULLSCREEN}{}", effects::TONEMAP),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Fake(&'static str, &'static [Resource], &'static [Resource]);
    impl Pass for Fake {
        fn name(&self) -> &'static str {
            self.0
        }
        fn reads(&self) -> &'static [Resource] {
            self.1
        }
        fn writes(&self) -> &'static [Resource] {
            self.2
        }
        fn encode(&self, _: &FrameContext, _: &mut wgpu::CommandEncoder) {}
    }

    use Resource::*;
    const REFLECT: Fake = Fake("reflection", &[], &[Reflection]);
    const WATER: Fake = Fake("water", &[], &[Water]);
    const GBUF: Fake = Fake("g-buffer", &[Water], &[GBuffer, Depth]);
    const LIGHT: Fake = Fake("lighting", &[GBuffer, Depth, Reflection], &[Hdr]);
    const POST: Fake = Fake("post", &[Hdr], &[Output]);
    // the renderer's own list: lighting writes the output itself
    const LIT: Fake = Fake("lighting", &[GBuffer, Depth, Reflection], &[Hdr, Output]);

    fn names(passes: &[&dyn Pass]) -> Vec<&'static str> {
        order(passes)
            .unwrap()
            .into_iter()
            .map(|i| passes[i].name())
            .collect()
    }

    #[test]
    fn passes_run_after_what_they_read() {
        let want = ["water", "reflection", "g-buffer", "lighting", "post"];
        assert_eq!(names(&[&WATER, &REFLECT, &GBUF, &LIGHT, &POST]), want);
        // whatever the list's order
        assert_eq!(
            names(&[&POST, &LIGHT, &GBUF, &REFLECT, &WATER]),
            ["reflection", "water", "g-buffer", "lighting", "post"]
        );
        assert_eq!(
            names(&[&LIGHT, &POST, &REFLECT, &GBUF, &WATER]),
            ["reflection", "water", "g-buffer", "lighting", "post"]
        );
    }

    #[test]
    fn the_renderers_passes_are_in_order() {
        assert_eq!(
            names(&[&WATER, &LIT, &GBUF, &REFLECT]),
            ["water", "g-buffer", "reflection", "lighting"]
        );
    }

    #[test]
    fn a_read_nothing_writes_or_a_loop_is_refused() {
        let e = order(&[&LIGHT, &POST]).unwrap_err();
        assert!(e.contains("lighting") && e.contains("GBuffer"), "{e}");
        let a = Fake("a", &[Hdr], &[Output]);
        let b = Fake("b", &[Output], &[Hdr]);
        assert!(order(&[&a, &b]).unwrap_err().contains("each other"));
    }
}
