//! The frame as a list of passes. Each pass is a module (a folder for the
//! larger ones: [`effects`], [`water`]) with its WGSL beside it and an
//! implementation of [`Pass`]. A frame runs in two stages: each pass first
//! prepares the work that must be submitted before the frame's encoder
//! (the simulations' steps), then encodes its drawing. A pass declares the
//! [`Resource`]s each stage reads and writes, and the renderer orders the
//! list by those declarations, once for each stage ([`order`]). What passes
//! share lives below them: the frame state and context in [`crate::frame`],
//! pipeline helpers in [`crate::gpu`], buffers one pass writes and another
//! reads in [`crate::resources`].
//!
//! A new pass is a module (or folder) here and one entry in the list
//! `Renderer::new` makes; [`gbuffer`] is the smallest. The renderer holds
//! the water pass and the effects pass beside that list (it reads their
//! statistics and sets their parameters; `Renderer::set_water` and
//! `Renderer::set_effects` replace them) and orders all of them as one
//! list. No pass is looked up by its type or its place in the list.
//!
//! The passes of the road scene. Prepared, in the order the declarations
//! give: the [`effects`] simulate their particles at a fixed step and write
//! where their drops land on the ripple tile
//! ([`crate::resources::landings`]); the [`water`] steps the rain ripples
//! (struck by those landings) and the puddle waves, whose maps are the
//! frame group's bindings 2 to 5, which materials sample. Encoded:
//! 1. [`reflection`] (half resolution): the sky and the props mirrored in the
//!    road plane, shaded forward: the planar reflection of the thesis;
//! 2. [`gbuffer`]: the props with their own fragment stage and the road with
//!    the material's generated `fs_material`, into the contract's targets;
//! 3. [`lighting`]: GGX + Smith + Fresnel-Schlick for the sun, lamps and
//!    headlights, energy-conserving diffuse, sky ambient, the planar reflection
//!    (distorted by the normal, stretched by roughness), standing water as
//!    water (its waves are the material's normal), extinction from the rain; then exposure and the ACES
//!    fit into the sRGB output, beside the linear radiance (the radiance
//!    alone when the frame has effects);
//! 4. [`effects`] (when the frame has effects): the particles drawn and
//!    blended over the linear radiance, which it then tone maps into the
//!    output: every frame is tone mapped once.

pub mod context;
pub mod effects;
pub mod gbuffer;
pub mod labels;
pub mod lighting;
pub mod rain_map;
pub mod reflection;
pub mod water;

pub use context::{FrameContext, Geometry, Shared};

use crate::frame::FrameState;
use crate::targets::Targets;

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
    /// Where the effects' drops landed on the ripple tile this frame.
    Landings,
    /// The effects' particles, simulated and listed for drawing.
    Particles,
    /// The rain-occlusion map ([`crate::resources::rain_map`]).
    RainMap,
    /// The sun's shadow map (the same drawing along the sunlight).
    SunMap,
    /// The frame's labels ([`labels`]): ids, depth, the effects' opacity.
    Labels,
    /// The layers of the labels' snapshots: the frame's radiance before
    /// the effects and after each ([`labels::snapshot`]), written by the
    /// effects as they draw, read by the labels.
    LabelSnapshots,
}

/// One pass of the frame.
pub trait Pass {
    fn name(&self) -> &'static str;
    /// What the pass's drawing ([`Pass::encode`]) reads: written by the
    /// drawing of passes before it, or by any pass's preparation.
    fn reads(&self) -> &'static [Resource];
    /// What the pass's drawing writes.
    fn writes(&self) -> &'static [Resource];
    /// What the pass's preparation ([`Pass::prepare`]) reads: it runs after
    /// the preparation of the passes that write it, where there are any (a
    /// simulation fed by another reads nothing from it when that one is
    /// absent).
    fn prepare_reads(&self) -> &'static [Resource] {
        &[]
    }
    /// What the pass's preparation writes.
    fn prepare_writes(&self) -> &'static [Resource] {
        &[]
    }
    /// The name its preparation is timed under in `Renderer::render_timed`,
    /// where it prepares anything.
    fn prepare_name(&self) -> Option<&'static str> {
        None
    }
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

/// The order of a frame's two stages: the passes' preparations, then
/// their drawing, as indices into the list.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Order {
    pub prepare: Vec<usize>,
    pub encode: Vec<usize>,
}

/// An order for each stage in which every pass comes after the passes that
/// write what it reads in that stage, and otherwise keeps its place in the
/// list. Refuses a drawing's read that nothing writes, and passes that need
/// each other.
pub fn order(passes: &[&dyn Pass]) -> Result<Order, String> {
    let n = passes.len();
    let mut prepare_needs: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut encode_needs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (j, p) in passes.iter().enumerate() {
        let others = |r: &Resource, writes: fn(&dyn Pass) -> &'static [Resource]| {
            (0..n)
                .filter(|&i| i != j && writes(passes[i]).contains(r))
                .collect::<Vec<usize>>()
        };
        for r in p.prepare_reads() {
            prepare_needs[j].extend(others(r, |p| p.prepare_writes()));
        }
        for r in p.reads() {
            let drawn = others(r, |p| p.writes());
            let prepared = passes.iter().any(|q| q.prepare_writes().contains(r));
            // a pass may read what it writes itself when no other does (the
            // labels' snapshot of a frame without effects)
            let own = p.writes().contains(r);
            if drawn.is_empty() && !prepared && !own {
                return Err(format!(
                    "pass {:?} reads {r:?}, which no pass writes",
                    p.name()
                ));
            }
            encode_needs[j].extend(drawn);
        }
    }
    Ok(Order {
        prepare: stage_order(passes, &prepare_needs, "preparations")?,
        encode: stage_order(passes, &encode_needs, "targets")?,
    })
}

/// The passes in list order, each after those it `needs`.
fn stage_order(
    passes: &[&dyn Pass],
    needs: &[Vec<usize>],
    what: &str,
) -> Result<Vec<usize>, String> {
    let n = passes.len();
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
                return Err(format!("passes {stuck:?} read each other's {what}"));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pass's name, its drawing's reads and writes, its preparation's.
    struct Fake(
        &'static str,
        &'static [Resource],
        &'static [Resource],
        &'static [Resource],
        &'static [Resource],
    );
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
        fn prepare_reads(&self) -> &'static [Resource] {
            self.3
        }
        fn prepare_writes(&self) -> &'static [Resource] {
            self.4
        }
        fn encode(&self, _: &FrameContext, _: &mut wgpu::CommandEncoder) {}
    }

    use Resource::*;
    const REFLECT: Fake = Fake("reflection", &[], &[Reflection], &[], &[]);
    const WATER: Fake = Fake("water", &[], &[], &[Landings], &[Water]);
    const GBUF: Fake = Fake("g-buffer", &[Water], &[GBuffer, Depth], &[], &[]);
    const LIGHT: Fake = Fake("lighting", &[GBuffer, Depth, Reflection], &[Hdr], &[], &[]);
    const POST: Fake = Fake("post", &[Hdr], &[Output], &[], &[]);
    // the renderer's own list: lighting writes the output itself
    const LIT: Fake = Fake(
        "lighting",
        &[GBuffer, Depth, Reflection],
        &[Hdr, Output],
        &[],
        &[],
    );
    const EFFECTS: Fake = Fake(
        "effects",
        &[Particles, Depth, Hdr, Output],
        &[Hdr, Output],
        &[],
        &[Landings, Particles],
    );

    fn names(passes: &[&dyn Pass], stage: fn(Order) -> Vec<usize>) -> Vec<&'static str> {
        stage(order(passes).unwrap())
            .into_iter()
            .map(|i| passes[i].name())
            .collect()
    }

    fn drawn(passes: &[&dyn Pass]) -> Vec<&'static str> {
        names(passes, |o| o.encode)
    }

    fn prepared(passes: &[&dyn Pass]) -> Vec<&'static str> {
        names(passes, |o| o.prepare)
    }

    #[test]
    fn passes_run_after_what_they_read() {
        let want = ["water", "reflection", "g-buffer", "lighting", "post"];
        assert_eq!(drawn(&[&WATER, &REFLECT, &GBUF, &LIGHT, &POST]), want);
        // whatever the list's order
        assert_eq!(
            drawn(&[&POST, &LIGHT, &GBUF, &REFLECT, &WATER]),
            ["g-buffer", "reflection", "lighting", "post", "water"]
        );
        assert_eq!(
            drawn(&[&LIGHT, &POST, &REFLECT, &GBUF, &WATER]),
            ["reflection", "g-buffer", "lighting", "post", "water"]
        );
    }

    #[test]
    fn the_renderers_passes_are_in_order() {
        let list: [&dyn Pass; 5] = [&WATER, &LIT, &GBUF, &REFLECT, &EFFECTS];
        assert_eq!(
            drawn(&list),
            ["water", "g-buffer", "reflection", "lighting", "effects"]
        );
        // the effects' drops land before the water steps
        let p = prepared(&list);
        let at = |name| p.iter().position(|&n| n == name).unwrap();
        assert!(at("effects") < at("water"), "{p:?}");
        // and without effects the water reads no landings
        let bare: [&dyn Pass; 4] = [&WATER, &LIT, &GBUF, &REFLECT];
        assert_eq!(prepared(&bare)[0], "water");
    }

    /// The labels read the snapshots the effects take as they draw: a
    /// declared resource orders them, whatever else both touch.
    #[test]
    fn the_labels_come_after_the_effects_that_snapshot_for_them() {
        assert!(effects::WRITES.contains(&LabelSnapshots));
        assert!(labels::READS.contains(&LabelSnapshots));
        // with only the snapshots between them
        let fx = Fake("effects", &[], &[LabelSnapshots], &[], &[]);
        let lb = Fake("labels", &[LabelSnapshots], &[Labels], &[], &[]);
        assert_eq!(drawn(&[&lb, &fx]), ["effects", "labels"]);
        // and the real declarations, the labels listed first
        let fx = Fake(
            "effects",
            effects::READS,
            effects::WRITES,
            &[],
            &[Landings, Particles],
        );
        let lb = Fake("labels", labels::READS, &[Labels], &[], &[]);
        let list: [&dyn Pass; 6] = [&lb, &WATER, &LIT, &GBUF, &REFLECT, &fx];
        let d = drawn(&list);
        assert_eq!(d.last(), Some(&"labels"), "{d:?}");
        // without effects the labels snapshot the frame themselves
        let lb = Fake("labels", labels::READS, &[Labels, LabelSnapshots], &[], &[]);
        let bare: [&dyn Pass; 5] = [&lb, &WATER, &LIT, &GBUF, &REFLECT];
        assert_eq!(drawn(&bare).last(), Some(&"labels"));
    }

    #[test]
    fn a_read_nothing_writes_or_a_loop_is_refused() {
        let e = order(&[&LIGHT, &POST]).unwrap_err();
        assert!(e.contains("lighting") && e.contains("GBuffer"), "{e}");
        let a = Fake("a", &[Hdr], &[Output], &[], &[]);
        let b = Fake("b", &[Output], &[Hdr], &[], &[]);
        assert!(
            order(&[&a, &b])
                .unwrap_err()
                .contains("each other's targets")
        );
        let c = Fake("c", &[], &[], &[Water], &[Landings]);
        let d = Fake("d", &[], &[], &[Landings], &[Water]);
        assert!(
            order(&[&c, &d])
                .unwrap_err()
                .contains("each other's preparations")
        );
        // the drawing of what no pass draws, but one prepares, is ordered
        let e = Fake("e", &[Particles], &[Output], &[], &[]);
        assert!(order(&[&e]).is_err());
        let sim = Fake("sim", &[], &[], &[], &[Particles]);
        assert_eq!(drawn(&[&e, &sim]), ["e", "sim"]);
    }
}
