//! Output nodes: the material's, a function's, a field's and an effect's contexts.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/output.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node(MATERIAL_OUTPUT, "Material output", Output, "The surface the runtime lights. Exactly one per material graph.")
            .color("base_color", vec3(0.5, 0.5, 0.5), "Base colour (linear RGB).")
            .r("roughness", F, f(0.5), (0.0, 1.0), "Perceptual roughness.")
            .r("metallic", F, f(0.0), (0.0, 1.0), "Metalness.")
            .dir("normal", vec3(0.0, 0.0, 1.0), "Tangent-space normal.")
            .i("emission", V3, vec3(0.0, 0.0, 0.0), "Emitted radiance (linear RGB).")
            .r("wetness", F, f(0.0), (0.0, 1.0), "Wetness the runtime uses for rain effects.")
            .r("water_depth", F, f(0.0), (0.0, 1.0), "Standing water depth (puddle), normalised.").only(SURFACE).0,
        node(FIELD_OUTPUT, "Field output", Output, "One texture the bake writes: named (the file name), grey (the first component) or colour, 8 or 16 bits per channel or float. A field graph has one or more.")
            .i("value", T, f(0.0), "The texel's value: a scalar fills the colour channels, a vector fills them in order (alpha 1 where it has no fourth); in [0, 1] per channel for PNG, stored as it is (no gamma).")
            .s("name", SettingKind::OutputName, Setting::Text("out".into()), "Name of the output and of its file (letters, digits, _ and -).")
            .s("channels", SettingKind::Choice(&["grey", "rgb", "rgba"]), Setting::Text("grey".into()), "Channels written: grey takes the first component.")
            .s("bits", SettingKind::Choice(&["8", "16", "float"]), Setting::Text("8".into()), "Bits per channel: 8 or 16 (PNG, values clamped to [0, 1]) or float (OpenEXR, as they are). `bake --format` overrides it.")
            .only(FIELD).0,
        node(FUNCTION_OUTPUT, "Function output", Output, "One output of a function graph, named: the function's callers read it from the port of that name. A function has one or more; its parameters are its inputs.")
            .i("value", T, f(0.0), "The output's value (its type is the function output's type).")
            .s("name", SettingKind::Identifier, Setting::Text("out".into()), "Name of the output (an identifier).")
            .only(SURFACE).0,
        node("effect.spawn", "Spawn", Output, "Spawn context of an effect: how many particles are born per second, out of a fixed budget. Runs once per simulation step, or once per source of its emitter (each wheel of the cars, each lit light), where Source reads the source; the fractional part of rate x step carries over, so the same rate gives the same births at any frame rate.")
            .r("rate", F, f(100.0), (0.0, 1_000_000.0), "Particles born per second (per source of the emitter; not negative).")
            .r("per_event", F, f(1.0), (0.0, 1000.0), "Births per event of events_of (not negative): 0.25 takes one event in four, spread evenly over the step's events; 3 gives three per event. Read once a step (not per source).")
            .r("burst", F, f(0.0), (0.0, 100_000.0), "Births every step (per source of the emitter), besides the rate: 1 keeps one particle per source alive when it lives one step.")
            .s("capacity", SettingKind::Int { min: 1, max: MAX_CAPACITY }, Setting::Int(65_536), "Particle budget: most particles alive at once. Past it the oldest are replaced.")
            .s("step_hz", SettingKind::Int { min: 10, max: 480 }, Setting::Int(60), "Simulation steps per second (fixed, independent of the frame rate).")
            .s("prewarm_ms", SettingKind::Int { min: 0, max: 60_000 }, Setting::Int(0), "Milliseconds before the first frame: simulated step by step (prewarm simulate), or, with prewarm steady, the span of births the ring starts with.")
            .s("prewarm", SettingKind::Choice(&["simulate", "steady"]), Setting::Text("simulate".into()), "How the effect starts. simulate: it runs prewarm_ms of steps before the first frame. steady: it starts at its steady state, in one step: the births of prewarm_ms at once, each of a random age in it and moved that far at its initial velocity (exact for particles that keep their velocity, as drops at their terminal speed), those that would have hit something or outlived their lifetime ending at that step, which raises no events; effects spawning on its events then run their own prewarm on it.")
            .s("events_of", SettingKind::EffectName, Setting::Text(String::new()), "The effect (by name, earlier in the preset, at the same step rate) whose events spawn particles here (per_event each), besides the rate; empty for none. The new particle reads its event with Particle event.")
            .s("emitter", SettingKind::Choice(&["none", "wheels", "lights"]), Setting::Text("none".into()), "What spawn runs for: none: once a step; wheels: each wheel of the cars nearest the camera; lights: each lit street lamp, headlight and tail light nearest it. Source reads the one spawn runs for, and the one a particle was born from.")
            .only(&[Stage::Spawn]).0,
        node("effect.initialize", "Initialize", Output, "Initialize context: the attributes of a particle at its birth. Size, colour and custom are written only where an input is connected or set.")
            .i("position", V3, vec3(0.0, 0.0, 0.0), "World position, m.")
            .i("velocity", V3, vec3(0.0, 0.0, 0.0), "Velocity, m/s.")
            .r("lifetime", F, f(1.0), (0.0, 60.0), "Seconds until the particle dies (if nothing kills it before).")
            .r("size", F, f(0.001), (0.0, 1.0), "Size (a drop's diameter), m.")
            .color("color", vec3(1.0, 1.0, 1.0), "Colour (linear RGB).")
            .i("custom", PortType::Fixed(ValueType::Vec4), Value::Vec4([0.0; 4]), "A free attribute for the effect's own use.")
            .r("weight", F, f(1.0), (0.0, 1024.0), "What the particle stands for: drawn for this many (its opacity that many times its own, where it is faint), and counted so in the frame's `represented`. 0 or less: it is not born. Particle level of detail gives it.")
            .only(&[Stage::Initialize]).0,
        node("effect.update", "Update", Output, "Update context: runs per particle each simulation step. A connected input replaces the attribute; an unconnected one keeps it. Then the position moves by velocity x step, the age grows, and the particle dies when kill > 0.5 or its age passes its lifetime.")
            .i("velocity", V3, vec3(0.0, 0.0, 0.0), "New velocity, m/s (forces act here).")
            .i("size", F, f(0.001), "New size, m.")
            .color("color", vec3(1.0, 1.0, 1.0), "New colour.")
            .i("custom", PortType::Fixed(ValueType::Vec4), Value::Vec4([0.0; 4]), "New custom attribute.")
            .r("kill", F, f(0.0), (0.0, 1.0), "The particle dies this step where kill > 0.5 (a collision).")
            .r("event", F, f(0.0), (0.0, 1.0), "The particle raises the effect's event this step where event > 0.5 (a collision, a death): an effect that spawns on this one's events gets a particle for it, at its position.")
            .s("landings", SettingKind::Choice(&["none", "ripples"]), Setting::Text("none".into()), "none: the events are for other effects only; ripples: they are drops landing, and those on the road (below 0.25 m) in the ripple tile ahead of the camera strike the rain-ripple simulation where they land, with the energy of their diameter (custom.x in mm where positive, else size) and speed, in place of as many of its seeded drops (rings spread where the drawn drops land on standing water). Needs the event input.")
            .only(UPDATE).0,
        node("rain.layer", "Rain layer", Output, "Optional output of a rain effect: the drops beyond its particles, drawn per pixel in `slices` depth slices from start to the box's far end (near + depth), each slice holding the drops along the pixel's ray that the box holds there (its density, as rain.container gives it, x N(D) on [min, max] x the slice's volume), as streaks of their fall speed with the wind and the camera's motion over the exposure, with the particles' weight (a drop of diameter D covers D² of the view, spread over its streak) and radiance (Garg & Nayar: the sky light, and the lamps and headlights at the nearest and furthest slice), scrolling with the parallax of their depth, hidden behind the scene, fading in over the band where rain.lod fades the particles out. Its inputs are read once a frame (particle attributes are zero here). Leave it out, or set slices to 0, and the effect draws its particles alone.")
            .r("start", F, f(2.0), (0.0, 10_000.0), "Where it starts along the view, m (rain.lod's start).")
            .r("band", F, f(1.0), (0.0, 50.0), "Depth over which it fades in, m (rain.lod's band).")
            .r("near", F, f(-1.0), (-50.0, 50.0), "The rain box's near end along the view, m.")
            .r("depth", F, f(10.0), (0.1, 400.0), "The rain box's depth along the view, m: the layer ends at near + depth.")
            .r("width", F, f(8.0), (0.1, 200.0), "The rain box's width across the view, m.")
            .r("top", F, f(6.0), (0.1, 100.0), "Height the drops fall from, m.")
            .r("far_density", F, f(0.25), (0.01, 1.0), "The box's density at its far end relative to its near end (its drops drawn 1 / density larger).")
            .r("min", F, f(0.5), (0.05, 8.0), "Smallest diameter, mm.")
            .r("max", F, f(6.0), (0.05, 8.0), "Largest diameter, mm.")
            .r("brightness", F, f(1.0), (0.0, 10.0), "Gain on the drops' radiance.")
            .r("opacity", F, f(1.0), (0.0, 20.0), "Gain on the streaks' opacity.")
            .s("slices", SettingKind::Int { min: 0, max: 16 }, Setting::Int(6), "Depth slices, spaced geometrically (0: no layer).")
            .s("resolution", SettingKind::Choice(&["auto", "full", "half", "quarter"]), Setting::Text("auto".into()), "The resolution it is drawn at, composited over the frame with an upsample that keeps to the scene's depth edges: its far drops are a pixel wide at that resolution (half: a quarter of the pixels to draw). auto: full below 720 lines (a smaller image has no pixels to spare for the streaks), half from 720, quarter from 2160.")
            .only(&[Stage::Output]).0,
        node(super::lens::LENS_OUTPUT, "Lens output", Output, "Output context of a camera effect (space: lens): each live particle is a drop on the glass at its position (glass coordinates), drawn in front of the frame as a thick lens: the frame behind it seen small and upside down through it (the scene colour sampled through the drop), blurred by its defocus, smeared along its trail, glinting with the lamps and headlights.")
            .r("diameter", F, f(0.003), (0.0, 0.2), "The drop's contact diameter on the glass, m.")
            .color("tint", vec3(1.0, 1.0, 1.0), "What the water lets through (linear RGB).")
            .r("alpha", F, f(1.0), (0.0, 1.0), "Opacity of the drop's image over the frame.")
            .i("trail", V3, vec3(0.0, 0.0, 0.0), "The wet trail it leaves behind it on the glass (glass coordinates, m: its far end from the drop).")
            .r("refraction", F, f(0.3), (0.0, 2.0), "How much of the frame a drop shows: the drop's radius spans this share of the frame's half width, inverted.")
            .r("blur", F, f(0.0), (0.0, 0.2), "The defocus blur's diameter on the glass, m (Defocus).")
            .r("glint", F, f(1.0), (0.0, 20.0), "Gain on the glints of the lamps and headlights.")
            .r("distance", F, f(0.7), (0.005, 5.0), "From the eye to the glass, m (Glass's).")
            .r("tilt", F, f(30.0), (5.0, 90.0), "The glass's angle from the horizontal, degrees (Glass's).")
            .only(&[Stage::Output]).0,
        node("effect.output", "Output", Output, "Output context: how a live particle is drawn each frame, as a camera-facing quad stretched along `streak` (a motion-blurred streak) or, for a zero streak, a square. Blended over the lit scene before tone mapping, hidden behind geometry.")
            .i("color", V3, vec3(1.0, 1.0, 1.0), "Radiance of the particle (linear RGB, the units of the lit scene).")
            .r("alpha", F, f(1.0), (0.0, 1.0), "Opacity where the particle covers the pixel fully.")
            .r("width", F, f(0.001), (0.0, 1.0), "Width, m. Thinner than a pixel, it is drawn a pixel wide with its opacity scaled down, so that it keeps its weight.")
            .i("streak", V3, vec3(0.0, 0.0, 0.0), "World-space segment the particle covers behind its position (velocity x exposure).")
            .s("shape", SettingKind::Choice(&["streak", "soft"]), Setting::Text("streak".into()), "streak: a quad along `streak` with a soft edge across, colour blended by alpha; soft: a round blob `width` wide whose colour is radiance added (over a profile of mean 1) and alpha how much of what is behind it hides (a glow: alpha 0; a mist: both).")
            .s("resolution", SettingKind::Choice(&["auto", "full", "half", "quarter"]), Setting::Text("auto".into()), "The resolution the particles are drawn at, composited over the frame with an upsample that keeps to the scene's depth edges (off-screen particles): full; half or quarter (a quarter or a sixteenth of the pixels, for large soft blobs whose fill is most of their cost); auto: half for soft blobs, full for streaks (thin, they need every pixel).")
            .only(&[Stage::Output]).0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        crate::definition::FIELD_OUTPUT => |a| a.inputs.to_vec(),
        crate::definition::FUNCTION_OUTPUT => |a| a.inputs.to_vec(),
        // the material output: its inputs, as the runtime receives them
        crate::definition::MATERIAL_OUTPUT => |a| a.inputs.to_vec(),
        // effect contexts: likewise
        "effect.spawn"
        | "effect.initialize"
        | "effect.update"
        | "effect.output"
        | "rain.layer"
        | super::lens::LENS_OUTPUT => |a| a.inputs.to_vec(),
        _ => return None,
    };
    Some(e)
}
