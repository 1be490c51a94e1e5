//! What an effect's contexts read of their particle: attributes, random numbers, events, sources.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/particle.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("particle.attributes", "Particle attributes", Particle, "The particle's attributes as the update or output context sees them.")
            .o("position", OV3, "World position, m.")
            .o("velocity", OV3, "Velocity, m/s.")
            .o("age", OF, "Seconds since birth.")
            .o("lifetime", OF, "Lifetime, s.")
            .o("age_fraction", OF, "age / lifetime, 0 to 1.")
            .o("size", OF, "Size, m (written by initialize or update).")
            .o("color", OV3, "Colour (written by initialize or update).")
            .o("custom", OV4, "The custom attribute (written by initialize or update).")
            .o("id", OF, "The particle's birth number (exact below 2^24).")
            .o("weight", OF, "What it stands for (initialize's weight).")
            .only(&[Stage::Update, Stage::Output]).0,
        node("particle.lod", "Particle level of detail", Particle, "Fewer, heavier particles where what they draw is small in the view: a particle at `position` whose `width` (m: a droplet's diameter, a crown's span) is narrower than `pixels` pixels at the frame's resolution and field of view is born with the probability of that ratio (at least 1 / max_weight), and a particle born so stands for 1 / that probability (its weight). The light and opacity the particles carry stay the same on average where they are faint (a particle's opacity is clamped to 1), and the share born falls as 1 / distance. With full detail (render --rain-detail full) every particle is born, each for one.")
            .i("position", V3, vec3(0.0, 0.0, 0.0), "Where the particle is born, world space.")
            .r("width", F, f(0.001), (0.0, 100.0), "What it must resolve, m.")
            .r("pixels", F, f(1.0), (0.01, 100.0), "How many pixels wide that is where every particle is born.")
            .r("max_weight", F, f(8.0), (1.0, 1024.0), "The most a particle stands for.")
            .r("random", F, f(0.5), (0.0, 1.0), "A random number in [0, 1) of the particle's own (Random).")
            .o("born", OF, "1 where the particle is born, else 0 (a factor on its lifetime).")
            .o("weight", OF, "What a particle born stands for (initialize's weight).")
            .o("fraction", OF, "The share of the particles born at this distance.")
            .only(&[Stage::Initialize]).0,
        node("particle.random", "Random", Particle, "Random numbers in [0, 1), stable per particle and seed: the same particle gets the same numbers on every machine and at every frame rate. `vary` per step gives new numbers each simulation step.")
            .o("value", OF, "One number.")
            .o("vector", OV3, "Three independent numbers.")
            .seed()
            .s("vary", SettingKind::Choice(&["particle", "step"]), Setting::Text("particle".into()), "particle: fixed for the particle's life; step: new each simulation step.")
            .only(PER_PARTICLE).0,
        node("particle.event", "Particle event", Particle, "The event a particle was born from (spawn's events_of): where the source particle was, its velocity, size and custom attribute. Zero for particles born from the rate.")
            .o("position", OV3, "The source particle's position, m.")
            .o("velocity", OV3, "Its velocity, m/s.")
            .o("size", OF, "Its size, m.")
            .o("custom", OV4, "Its custom attribute.")
            .o("from_event", OF, "1 when born from an event, else 0.")
            .only(&[Stage::Initialize]).0,
        node("particle.source", "Source", Particle, "The source of spawn's emitter: in spawn the one it runs for, in initialize the one the particle was born from (zero for none). A wheel: its road contact, velocity, travel direction, tyre width and radius, the outward side, and the water under it (texture + film + puddle, mm). A light: its position, velocity, spot axis, radiant intensity and cone.")
            .o("position", OV3, "A wheel's road contact or a light's position, m.")
            .o("velocity", OV3, "Velocity, m/s.")
            .o("speed", OF, "Speed, m/s.")
            .o("direction", OV3, "A wheel's travel direction; a spot light's axis (zero for omni lights).")
            .o("outward", OV3, "Horizontal unit vector from the car's centre line out past the wheel.")
            .o("width", OF, "Tyre width, m.")
            .o("radius", OF, "Wheel radius, m.")
            .o("water_depth", OF, "Water under the wheel, mm: held in the road texture (its mean depth x wetness) + the film above it + the puddle there.")
            .o("puddle_depth", OF, "The puddle's part of water_depth, mm.")
            .o("intensity", OV3, "A light's radiant intensity (linear RGB, the scene's units).")
            .o("cone", OF, "A spot light's cone cosine (-2 for omni lights).")
            .o("index", OF, "The source's index in this step's list.")
            .only(&[Stage::Spawn, Stage::Initialize]).0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "particle.attributes" => |a| {
            let p = &a.surface.effect;
            vec![
                v3(p.position),
                v3(p.velocity),
                f(p.age),
                f(p.lifetime),
                f(saturate(p.age / p.lifetime.max(k(1e-6)))),
                f(p.size),
                v3(p.color),
                Value::Vec4(p.custom),
                f(p.id as f32),
                f(p.weight),
            ]
        },
        "particle.lod" => |a| {
            let e = &a.surface.effect;
            let view = crate::rain::PixelView {
                camera_position: e.camera_position,
                pixel_angle: e.pixel_angle,
                full_detail: e.full_detail,
            };
            let l = crate::rain::particle_lod(a.v3(0), a.f(1), a.f(2), a.f(3), a.f(4), &view);
            vec![f(l.born), f(l.weight), f(l.fraction)]
        },
        "particle.random" => |a| {
            let p = &a.surface.effect;
            let salt = if a.text_setting("vary") == "step" {
                p.step.wrapping_add(1)
            } else {
                0x9e37_79b9
            };
            let r = random4(a.seed(), p.id, salt);
            vec![f(r[0]), v3([r[1], r[2], r[3]])]
        },
        "particle.event" => |a| {
            let p = &a.surface.effect;
            vec![
                v3(p.event_position),
                v3(p.event_velocity),
                f(p.event_size),
                Value::Vec4(p.event_custom),
                f(if p.from_event { 1.0 } else { 0.0 }),
            ]
        },
        "particle.source" => |a| {
            let [p, v, d, o, w, l] = a.surface.effect.source;
            let xyz = |q: [f32; 4]| v3([q[0], q[1], q[2]]);
            vec![
                xyz(p),
                xyz(v),
                f(v[3]),
                xyz(d),
                xyz(o),
                f(d[3]),
                f(p[3]),
                f(w[0]),
                f(w[1]),
                xyz(l),
                f(l[3]),
                f(o[3]),
            ]
        },
        _ => return None,
    };
    Some(e)
}

/// Four random numbers in [0, 1) for a seed, a particle and a salt (the
/// effect helper `rf_random4`).
pub fn random4(seed: u32, id: u32, salt: u32) -> [f32; 4] {
    let mut h = hash_u32(seed ^ hash_u32(id ^ hash_u32(salt)));
    let mut out = [0.0; 4];
    for o in &mut out {
        *o = (h >> 8) as f32 * k(1.0 / 16777216.0);
        h = hash_u32(h);
    }
    out
}
