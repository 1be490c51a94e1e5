//! The shader contract between generated effects and the runtime.
//!
//! An effect graph compiles to one module with a function per context
//! (`effect_spawn`, `effect_initialize`, `effect_update`, `effect_output`)
//! and the entry points below, which run them:
//!
//! | entry point      | stage    | runs                                             |
//! |------------------|----------|--------------------------------------------------|
//! | `cs_spawn`       | compute  | once per step: births this step (rate x step + burst + carry, once per source of the emitter: each wheel or lit light in the frame uniform; plus per_event per event of the source effect, spread evenly over them); the runtime then copies `state.dispatch` into its indirect-dispatch buffer |
//! | `cs_initialize`  | compute  | per birth (indirect dispatch): the new particle   |
//! | `cs_update`      | compute  | per slot: forces, kill, integration, live count per workgroup |
//! | `cs_scan`        | compute  | once per frame: workgroup offsets, live count, draw arguments |
//! | `cs_event_scan`, `cs_event_compact` | compute | per step, where update raises events: the events of the step, in slot order |
//! | `cs_compact`     | compute  | per slot: the output context of each live particle, in slot order |
//! | `vs_effect`, `fs_effect` | render | three vertices per live particle (one indirect, non-instanced draw): a triangle around a camera-facing quad, a streak or a soft blob (`RF_SHAPE`) |
//!
//! Particles live in a ring of `capacity` slots: birth number `id` goes to
//! slot `id % capacity`, so where a particle lives depends only on the order
//! of births, never on thread timing, and the image is the same on every
//! run. Live particles are drawn in slot order.
//!
//! Bind groups: [`FRAME_GROUP`] binding 0 is the runtime's [`EffectFrame`
//! uniform](FRAME_STRUCT), and since version 2 bindings 6 and 7 the
//! rain-occlusion map (its projection and depth, declared by the
//! `rf_rain_map` helper in modules whose `Collision` reads it); [`PARAMS_GROUP`] binding 0 the effect's exposed
//! parameters; [`STORAGE_GROUP`] the particle storage written by the compute
//! entry points (bindings 0 particles, 1 state, 2 indirect arguments, 3
//! workgroup counts, 4 draw items, 6 events; for an effect spawning on
//! another's events, 7 and 8 that effect's events and state, read-only); for the render entry points the same
//! group index holds only [`DRAW_BINDING`], the draw items read-only. The fragment stage writes
//! premultiplied radiance (location 0), which the runtime blends over the
//! lit scene's linear radiance before it tone maps the frame.

use serde::{Deserialize, Serialize};

/// Version of this contract; the runtime reads every version up to this
/// one (a version 1 module collides with the built-in street's ground; a
/// version 2 one updates its whole ring at every step and cannot start
/// steady; before version 4 every particle stands for one, and the
/// module reports neither what its particles stand for nor how many it
/// draws).
pub const CONTRACT_VERSION: u32 = 4;
pub const FRAME_GROUP: u32 = 0;
pub const PARAMS_GROUP: u32 = 1;
pub const STORAGE_GROUP: u32 = 2;
/// The render entry points' group: the storage group's index, with only
/// [`DRAW_BINDING`] (the compute entry points use bindings 0 to 4).
pub const DRAW_GROUP: u32 = 2;
pub const DRAW_BINDING: u32 = 5;
/// Invocations per workgroup of the per-slot entry points.
pub const WORKGROUP: u32 = 64;
/// Bytes per particle (the WGSL `Particle`).
pub const PARTICLE_STRIDE: u32 = 80;
/// Bytes per drawn particle (the WGSL `DrawItem`).
pub const DRAW_ITEM_STRIDE: u32 = 80;
/// Bytes of the WGSL `EffectState`.
pub const STATE_SIZE: u32 = 608;
/// Byte offset of `EffectState::dispatch` (then `update_dispatch`): the
/// runtime copies both into an indirect-dispatch buffer between `cs_spawn`
/// and `cs_initialize` (a buffer bound for storage cannot be an indirect
/// argument in the same dispatch).
pub const STATE_DISPATCH_OFFSET: u64 = 32;
/// u32 words of the indirect buffer (its words 4 to 7 are the draw).
pub const INDIRECT_WORDS: u32 = 8;
/// Byte offset of the draw arguments in the indirect buffer.
pub const DRAW_ARGS_OFFSET: u64 = 16;
pub const MAX_LIGHTS: usize = 12;
pub const MAX_CARS: usize = 16;
/// Most wheels, and most glows (lit lights), an effect frame carries.
pub const MAX_SOURCES: usize = 64;
/// Name of the frame uniform struct.
pub const FRAME_STRUCT: &str = "EffectFrame";

pub const SPAWN_ENTRY: &str = "cs_spawn";
pub const INITIALIZE_ENTRY: &str = "cs_initialize";
pub const UPDATE_ENTRY: &str = "cs_update";
pub const SCAN_ENTRY: &str = "cs_scan";
pub const EVENT_SCAN_ENTRY: &str = "cs_event_scan";
pub const EVENT_COMPACT_ENTRY: &str = "cs_event_compact";
/// Bytes per event (the WGSL `EventRecord`).
pub const EVENT_STRIDE: u32 = 48;
/// Storage bindings of an effect spawning on another's events: the
/// source's events and state, read-only.
pub const SOURCE_EVENTS_BINDING: u32 = 7;
pub const SOURCE_STATE_BINDING: u32 = 8;
pub const COMPACT_ENTRY: &str = "cs_compact";
pub const VERTEX_ENTRY: &str = "vs_effect";
pub const FRAGMENT_ENTRY: &str = "fs_effect";
/// A rain layer's entry points (a full-screen triangle).
pub const LAYER_VERTEX_ENTRY: &str = "vs_layer";
pub const LAYER_FRAGMENT_ENTRY: &str = "fs_layer";
/// The layer's binding of the scene's depth, in the draw group.
pub const LAYER_DEPTH_BINDING: u32 = 10;
/// The helpers the rain layer calls: the drop sizes, counts and fall
/// speeds, and a drop's radiance, as the rain nodes compute them.
pub const LAYER_HELPERS: [&str; 3] = ["rf_rain", "rf_drop_radiance", "rf_random4"];
/// A rain layer's count of the drops it stands for (`state.layer_drops`),
/// once a frame.
pub const LAYER_COUNT_ENTRY: &str = "cs_layer_count";
/// Vertices of a rain layer's draw: a grid of 32 x 18 cells of two
/// triangles over the frame (`RF_LAYER_GRID_X`, `RF_LAYER_GRID_Y`).
pub const LAYER_VERTICES: u32 = 32 * 18 * 6;

/// What the runtime needs to know of an effect module, besides its
/// parameter block.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EffectInterface {
    /// The node that set the budget (for messages).
    pub spawn_node: u32,
    /// Most live particles.
    pub capacity: u32,
    /// Fixed simulation steps per second.
    pub step_hz: u32,
    /// Before the first frame, ms: simulated, or the span of a steady start.
    pub prewarm_ms: u32,
    /// How the effect starts (spawn's `prewarm`): "simulate" (its
    /// `prewarm_ms` stepped through) or "steady" (one step that starts
    /// the ring with the births of `prewarm_ms`, aged at random: the
    /// runtime sets the frame's `time.w` to the span at that step).
    #[serde(default = "simulate", skip_serializing_if = "is_simulate")]
    pub prewarm: String,
    pub workgroup: u32,
    /// Workgroups of the per-slot entry points: capacity / workgroup, rounded up.
    pub groups: u32,
    pub particle_stride: u32,
    /// Compute entry points in the order a step runs them, then the
    /// per-frame ones.
    pub compute: Vec<String>,
    /// Whether the update context raises events (its `event` input is
    /// connected or set): the runtime then gathers them each step.
    #[serde(default)]
    pub raises_events: bool,
    /// What spawn runs for (spawn's `emitter`): "none", "wheels" or
    /// "lights"; the runtime fills the frame's sources only where an
    /// effect reads them.
    #[serde(default = "no_emitter")]
    pub emitter: String,
    /// The effect whose events spawn particles here (spawn's `events_of`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub events_of: Option<String>,
    /// Whether the events are drops landing that strike the rain-ripple
    /// simulation (update's `landings`: `ripples`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub landings: bool,
    /// How many full-resolution pixels a side of the pixels its particles
    /// are drawn at covers (the output's `resolution`): 1, 2 (half) or 4
    /// (quarter).
    #[serde(default = "full", skip_serializing_if = "is_full")]
    pub resolution: u32,
    /// Depth slices of the module's rain layer (its `rain.layer` output:
    /// the [`LAYER`] entry points, drawn full screen after its particles);
    /// 0 for none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub layer_slices: u32,
    /// Full-resolution pixels per side of the rain layer's pixels (its
    /// `resolution`: 1, 2 or 4; 0: auto, by the frame's height, see
    /// [`layer_factor`]); its draw reads the scene's depth at that
    /// resolution.
    #[serde(default = "full", skip_serializing_if = "is_full")]
    pub layer_resolution: u32,
    /// Where its particles live (the output context's space): "world", or
    /// "lens" (a `lens.output`: on the glass before the camera, in glass
    /// coordinates, drawn over the frame by [`lens_draw`]'s entry points).
    #[serde(default = "world", skip_serializing_if = "is_world")]
    pub space: String,
    /// Whether drops that touch merge before each update (a lens effect
    /// whose update context holds `lens.merge`: the
    /// [`LENS_MERGE_ENTRIES`] run between initialize and update).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub merge: bool,
    pub vertex: String,
    pub fragment: String,
}

fn world() -> String {
    "world".into()
}

fn is_world(s: &String) -> bool {
    s == "world"
}

fn no_emitter() -> String {
    "none".into()
}

/// The rain layer's pixels per side at a frame `height` pixels high for
/// its `layer_resolution`: as set, or for auto (0) full below 720 lines,
/// half from 720, quarter from 2160.
pub fn layer_factor(resolution: u32, height: u32) -> u32 {
    match resolution {
        0 if height >= 2160 => 4,
        0 if height >= 720 => 2,
        0 => 1,
        f => f,
    }
}

fn full() -> u32 {
    1
}

fn is_full(n: &u32) -> bool {
    *n == 1
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

fn simulate() -> String {
    "simulate".into()
}

fn is_simulate(s: &String) -> bool {
    s == "simulate"
}

/// Types, the frame uniform and the storage every effect module starts with.
pub const PRELUDE: &str = r#"// ---- rainforge effect contract v1 -------------------------------------------
struct Weather {
    rain_rate: f32,     // mm/h
    wetness: f32,       // 0 dry .. 1 drenched
    water_level: f32,   // 0 none .. 1 full puddles
    wind: vec2<f32>,    // m/s over the ground (x, z)
    drop_scale: f32,    // drops relative to the rate's (a pinned streak density; 1 unpinned)
    splash_probability: f32, // share of landing drops that splash
}

struct Camera {
    position: vec3<f32>,
    forward: vec3<f32>,  // horizontal, unit
    right: vec3<f32>,    // horizontal, unit
    velocity: vec3<f32>, // m/s
    exposure: f32,       // s
}

// A source a spawn context may run for (spawn's `emitter`): a wheel of a
// car or a light.
struct Source {
    position: vec4<f32>,  // xyz: a wheel's road contact or a light's position, w: wheel radius m
    velocity: vec4<f32>,  // xyz: m/s, w: speed m/s
    direction: vec4<f32>, // xyz: a wheel's travel direction or a spot's axis (zero: omni), w: tyre width m
    outward: vec4<f32>,   // xyz: horizontal unit vector from the car's centre line out past the wheel, w: index
    water: vec4<f32>,     // under a wheel, mm: x total depth, y puddle, z film above the texture, w held in the texture
    light: vec4<f32>,     // rgb: radiant intensity, w: spot cone cosine (-2: omni)
}

// Frame and step uniforms, owned by the runtime.
struct EffectFrame {
    view_proj: mat4x4<f32>,
    camera_pos: vec4<f32>,      // xyz: position, w: exposure time s
    camera_forward: vec4<f32>,  // xyz: horizontal forward, w: tan(vertical fov / 2)
    camera_right: vec4<f32>,    // xyz: horizontal right, w: viewport height px
    camera_velocity: vec4<f32>, // xyz: m/s, w: viewport width px
    time: vec4<f32>,            // x: time of the step s, y: step s, z: frame time - step time s, w: at a steady start's step, the span of births it starts with s (0 at every other step)
    weather: vec4<f32>,         // rain rate mm/h, wetness, water level, tone-map exposure
    wind: vec4<f32>,            // xy: wind (x, z) m/s, z: lights, w: cars
    rain: vec4<f32>,            // x: drop scale, y: splash probability, z: 1 where rain is drawn drop by drop all the way (full detail)
    ambient: vec4<f32>,         // rgb: mean sky light around the camera
    counters: vec4<u32>,        // x: step number
    lights_pos: array<vec4<f32>, 12>,   // xyz position, w range m
    lights_color: array<vec4<f32>, 12>, // rgb radiant intensity, w: cosine of the spot cone (-2 omni)
    lights_dir: array<vec4<f32>, 12>,   // xyz spot direction
    cars: array<vec4<f32>, 16>,         // xy: the car's ground centre (world x, z), z: its heading (radians from +z towards +x), w: its ground's height
    surface: vec4<f32>,         // x: extinction 1/m (rain and fog), y: water film above the road texture mm, z: water held in the texture mm, w: puddle depth at a full water level mm
    sources: vec4<u32>,         // x: wheels, y: glows (lit lights)
    wheels: array<Source, 64>,  // the wheels of the cars nearest the camera
    glows: array<Source, 64>,   // the lit lamps, headlights and tail lights nearest the camera
    inverse_view_proj: mat4x4<f32>, // clip space to world space (a rain layer's rays)
}

@group(0) @binding(0) var<uniform> fx: EffectFrame;

// One particle: 80 bytes.
struct Particle {
    position: vec3<f32>,
    age: f32,
    velocity: vec3<f32>,
    lifetime: f32,
    color: vec3<f32>,
    size: f32,
    custom: vec4<f32>,
    id: u32,     // birth number
    alive: u32,  // 0: a free slot; else the bits of the particle's weight (an f32 > 0: what it stands for, initialize's weight)
    raised: u32, // 1 + the step it raised an event at, 0 for none
    pad1: u32,
}

// An event a particle raised (update's `event`): what a particle born from
// it (an effect spawning on this one's events) sees as `Particle event`.
struct EventRecord {
    position: vec3<f32>,
    size: f32,
    velocity: vec3<f32>,
    from_event: f32,
    custom: vec4<f32>,
}

// What every context function receives.
struct EffectInput {
    time: f32,
    dt: f32,
    step: u32,
    weather: Weather,
    camera: Camera,
    particle: Particle,
    event: EventRecord, // the event the particle was born from (initialize)
    source: Source,     // the source spawn runs for, the source a particle was born from (initialize)
}

struct SpawnOutput {
    rate: f32,
    per_event: f32,
    burst: f32,
}

struct InitializeOutput {
    position: vec3<f32>,
    velocity: vec3<f32>,
    lifetime: f32,
    size: f32,
    color: vec3<f32>,
    custom: vec4<f32>,
    weight: f32,
}

struct UpdateOutput {
    velocity: vec3<f32>,
    size: f32,
    color: vec3<f32>,
    custom: vec4<f32>,
    kill: f32,
    event: f32,
}

struct DrawOutput {
    color: vec3<f32>,
    alpha: f32,
    width: f32,
    streak: vec3<f32>,
}

// A live particle as drawn this frame (the output context's result).
// Its quad in clip space, worked out once per particle by the compute
// stage: corners (start, -1), (start, +1), (end, -1), (end, +1), and its
// radiance and opacity.
struct DrawItem {
    corners: array<vec4<f32>, 4>,
    color: vec4<f32>, // rgb: radiance, a: opacity at the centre line
}

struct EffectState {
    spawned: u32,     // births so far: the next birth number
    spawn_base: u32,  // first birth number of this step
    spawn_count: u32, // births this step
    live: u32,        // live particles at the last scan
    carry: f32,       // fraction of a birth carried to the next step
    rate: f32,        // spawn rate of the last step, per s
    events: u32,      // events raised at the last step (compacted in `events`)
    event_births: u32, // births this step from the source effect's events
    dispatch: vec4<u32>, // workgroups of this step's initialize (xyz), copied to the indirect dispatch buffer
    update_dispatch: vec4<u32>, // workgroups of its update, its events and the frame's draw list: the slots from `window` to the last birth (xyz), copied beside it
    event_carry: f32,   // fraction of a birth from events carried to the next step
    sources_used: u32,  // sources spawn ran for this step
    window: u32,        // the first birth number (a multiple of 64) of the slots update runs over: the oldest whose workgroup may hold a live particle
    layer_drops: f32,   // the drops its rain layer stands for this frame (the rain box's beyond its particles), 0 without one
    source_carry: array<f32, 64>, // per source: fraction of a birth carried
    source_end: array<u32, 64>,   // per source: births of this step's rate up to and including it
    unseen_drops: f32,  // the drops of the rain box nearer than its layer that are not particles (out of the view: the particles live in rain.lod's view box), 0 without a layer
    represented: atomic<u32>, // the live particles' weights summed at the frame's draw list (what they stand for), whole units
    drawn: atomic<u32>,       // the live particles the frame's draw list puts in the view
}

@group(2) @binding(0) var<storage, read_write> particles: array<Particle>;
@group(2) @binding(1) var<storage, read_write> state: EffectState;
@group(2) @binding(2) var<storage, read_write> indirect: array<u32, 8>;
@group(2) @binding(3) var<storage, read_write> groups: array<u32>; // live per workgroup, then their offsets
@group(2) @binding(4) var<storage, read_write> draws: array<DrawItem>;
@group(2) @binding(6) var<storage, read_write> events: array<EventRecord>;
@group(2) @binding(5) var<storage, read> draw_items: array<DrawItem>;

fn rf_no_event() -> EventRecord {
    return EventRecord(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, vec4<f32>(0.0));
}

fn rf_no_source() -> Source {
    return Source(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0, 0.0, 0.0, -2.0));
}

fn rf_effect_input(p: Particle) -> EffectInput {
    return rf_effect_input_of(p, rf_no_event(), rf_no_source());
}

fn rf_effect_input_of(p: Particle, ev: EventRecord, src: Source) -> EffectInput {
    return EffectInput(
        fx.time.x,
        fx.time.y,
        fx.counters.x,
        Weather(fx.weather.x, fx.weather.y, fx.weather.z, fx.wind.xy, fx.rain.x, fx.rain.y),
        Camera(fx.camera_pos.xyz, fx.camera_forward.xyz, fx.camera_right.xyz, fx.camera_velocity.xyz, fx.camera_pos.w),
        p,
        ev,
        src,
    );
}

fn rf_no_particle() -> Particle {
    return Particle(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, vec4<f32>(0.0), 0u, 0u, 0u, 0u);
}

// A rate or count as spawn may use it: NaN and negative give none.
fn rf_count(r: f32) -> f32 {
    return select(0.0, min(r, 1e9), r > 0.0);
}

fn rf_finite3(v: vec3<f32>) -> bool {
    // NaN fails every comparison; infinity fails the bound
    return all(abs(v) < vec3<f32>(1e30));
}
"#;

/// The entry points every effect module ends with. `RF_CAPACITY` and
/// `RF_GROUPS` are declared just before, and the `rf_hash_u32` helper.
pub const EPILOGUE: &str = r#"
// ---- rainforge effect contract v1: entry points ---------------------------
@compute @workgroup_size(1)
fn cs_spawn() {
    let dt = fx.time.y;
    var births = 0u;
    var rate_sum = 0.0;
    var per_event = 0.0;
    var ns = 0u;
    // a steady start: the births of its whole span at once
    let span = dt + max(fx.time.w, 0.0);
    if RF_EMITTER == 0u {
        let out = effect_spawn(rf_effect_input(rf_no_particle()));
        let rate = rf_count(out.rate);
        let total = state.carry + rate * span + floor(rf_count(out.burst));
        let n = min(floor(total), f32(RF_CAPACITY));
        state.carry = clamp(total - n, 0.0, 1.0);
        births = u32(n);
        rate_sum = rate;
        per_event = rf_count(out.per_event);
    } else {
        // once per source: each source keeps its own carry
        ns = rf_source_count();
        for (var s = 0u; s < ns; s = s + 1u) {
            let out = effect_spawn(rf_effect_input_of(rf_no_particle(), rf_no_event(), rf_source(s)));
            let rate = rf_count(out.rate);
            let total = state.source_carry[s] + rate * span + floor(rf_count(out.burst));
            let n = min(floor(total), f32(RF_CAPACITY));
            state.source_carry[s] = clamp(total - n, 0.0, 1.0);
            births = min(births + u32(n), RF_CAPACITY);
            state.source_end[s] = births;
            rate_sum = rate_sum + rate;
        }
    }
    state.sources_used = ns;
    // births from the source effect's events: per_event each, spread
    // evenly over the step's events (0.25: one event in four)
    let events = min(rf_event_count(), RF_CAPACITY);
    let ev_total = state.event_carry + f32(events) * per_event;
    let ev_n = min(floor(ev_total), f32(RF_CAPACITY));
    state.event_carry = clamp(ev_total - ev_n, 0.0, 1.0);
    var from_events = u32(ev_n);
    if events == 0u {
        from_events = 0u;
    }
    state.event_births = from_events;
    let count = min(births + from_events, RF_CAPACITY);
    let before = state.spawned;
    state.spawn_base = before;
    state.spawn_count = count;
    state.spawned = before + count;
    state.rate = rate_sum;
    state.dispatch = vec4<u32>((count + 63u) / 64u, 1u, 1u, 0u);
    // Update runs over the slots from the oldest workgroup that may hold a
    // live particle to the last birth, so that a step costs what is alive,
    // not the ring: births fill the ring in order, and a workgroup whose
    // particles all died at the last update (it ran over every workgroup
    // from the window on) holds none until births come round to it again.
    var groups_run = RF_GROUPS;
    if RF_CAPACITY % 64u == 0u {
        var first = state.window;
        if before > RF_CAPACITY && first < before - RF_CAPACITY {
            first = ((before - RF_CAPACITY) / 64u) * 64u;
        }
        // whole workgroups only: births still to come land in the last one
        while first + 64u <= before && groups[(first / 64u) % RF_GROUPS] == 0u {
            // it raised nothing either (its raised count is not run again)
            groups[2u * RF_GROUPS + (first / 64u) % RF_GROUPS] = 0u;
            first = first + 64u;
        }
        state.window = first;
        groups_run = min((state.spawned - first + 63u) / 64u, RF_GROUPS);
    } else {
        state.window = 0u;
    }
    state.update_dispatch = vec4<u32>(groups_run, 1u, 1u, 0u);
}

// The slot of the update dispatch's invocation `i` (from the window on,
// round the ring).
fn rf_window_slot(i: u32) -> u32 {
    return (state.window + i) % RF_CAPACITY;
}

fn rf_source_count() -> u32 {
    if RF_EMITTER == 1u {
        return min(fx.sources.x, 64u);
    }
    if RF_EMITTER == 2u {
        return min(fx.sources.y, 64u);
    }
    return 0u;
}

fn rf_source(s: u32) -> Source {
    if RF_EMITTER == 1u {
        return fx.wheels[min(s, 63u)];
    }
    return fx.glows[min(s, 63u)];
}

@compute @workgroup_size(64)
fn cs_initialize(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= state.spawn_count {
        return;
    }
    var p = rf_no_particle();
    p.id = state.spawn_base + i;
    p.alive = bitcast<u32>(1.0f);
    var ev = rf_no_event();
    var src = rf_no_source();
    let events = rf_event_count();
    if i < state.event_births && events > 0u {
        // the births spread evenly over the events
        let k = min(u32((f32(i) + 0.5) * f32(events) / f32(state.event_births)), events - 1u);
        ev = rf_source_event(k);
        ev.from_event = 1.0;
    } else if RF_EMITTER != 0u && state.sources_used > 0u {
        let j = i - state.event_births;
        var s = 0u;
        while s + 1u < state.sources_used && state.source_end[s] <= j {
            s = s + 1u;
        }
        src = rf_source(s);
    }
    let o = effect_initialize(rf_effect_input_of(p, ev, src));
    p.position = o.position;
    p.velocity = o.velocity;
    p.lifetime = o.lifetime;
    p.size = o.size;
    p.color = o.color;
    p.custom = o.custom;
    // what it stands for: none (not born) at 0 or below, at most 1024
    p.alive = select(0u, bitcast<u32>(min(o.weight, 1024.0)), o.weight > 0.0);
    if fx.time.w > 0.0 {
        // a steady start: born at a random time in the span, moved since
        // (the span the ring holds where the births of the whole would
        // overfill it: its newest births, as stepping would leave it)
        let span = min(fx.time.w, f32(state.spawn_count) / max(state.rate, 1e-6));
        let age = span * f32(rf_hash_u32(p.id ^ (fx.counters.x * 2654435761u)) >> 8u) * (1.0 / 16777216.0);
        p.position = p.position + p.velocity * age;
        p.age = age;
    }
    particles[p.id % RF_CAPACITY] = p;
}

var<workgroup> rf_live: atomic<u32>;
var<workgroup> rf_raised: atomic<u32>;

@compute @workgroup_size(64)
fn cs_update(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wid: vec3<u32>) {
    if li == 0u {
        atomicStore(&rf_live, 0u);
        atomicStore(&rf_raised, 0u);
    }
    workgroupBarrier();
    let slot = rf_window_slot(gid.x);
    let g = slot / 64u;
    if gid.x < RF_CAPACITY && particles[slot].alive != 0u {
        var p = particles[slot];
        let o = effect_update(rf_effect_input(p));
        // an event where it is now, before the step moves it (none at a
        // steady start: the events of its span are not replayed)
        p.raised = 0u;
        if o.event > 0.5 && fx.time.w <= 0.0 {
            p.raised = fx.counters.x + 1u;
            atomicAdd(&rf_raised, 1u);
        }
        p.velocity = o.velocity;
        p.size = o.size;
        p.color = o.color;
        p.custom = o.custom;
        p.position = p.position + p.velocity * fx.time.y;
        p.age = p.age + fx.time.y;
        if o.kill > 0.5 || !(p.age < p.lifetime) || !rf_finite3(p.position) || !rf_finite3(p.velocity) {
            p.alive = 0u;
        }
        particles[slot] = p;
        if p.alive != 0u {
            atomicAdd(&rf_live, 1u);
        }
    }
    workgroupBarrier();
    if li == 0u && gid.x < RF_CAPACITY {
        groups[g] = atomicLoad(&rf_live);
        groups[2u * RF_GROUPS + g] = atomicLoad(&rf_raised);
    }
}

var<workgroup> rf_sums: array<u32, 256>;

// The exclusive prefix sums of the workgroup counts at groups[base ..
// base + RF_GROUPS], written after them; returns the total (to invocation 0).
fn rf_scan(li: u32, base: u32) -> u32 {
    let per = (RF_GROUPS + 255u) / 256u;
    let begin = min(li * per, RF_GROUPS);
    let end = min(begin + per, RF_GROUPS);
    var sum = 0u;
    for (var i = begin; i < end; i = i + 1u) {
        sum = sum + groups[base + i];
    }
    rf_sums[li] = sum;
    workgroupBarrier();
    var total = 0u;
    if li == 0u {
        var acc = 0u;
        for (var i = 0u; i < 256u; i = i + 1u) {
            let v = rf_sums[i];
            rf_sums[i] = acc;
            acc = acc + v;
        }
        total = acc;
    }
    workgroupBarrier();
    // offsets after the counts: the counts stay for the next scan of a
    // frame without a step
    var offset = rf_sums[li];
    for (var i = begin; i < end; i = i + 1u) {
        groups[base + RF_GROUPS + i] = offset;
        offset = offset + groups[base + i];
    }
    return total;
}

@compute @workgroup_size(256)
fn cs_scan(@builtin(local_invocation_index) li: u32) {
    let total = rf_scan(li, 0u);
    if li == 0u {
        state.live = total;
        // the draw list that follows sums them again
        atomicStore(&state.represented, 0u);
        atomicStore(&state.drawn, 0u);
        indirect[4] = 3u * total;
        indirect[5] = 1u;
        indirect[6] = 0u;
        indirect[7] = 0u;
    }
}

@compute @workgroup_size(256)
fn cs_event_scan(@builtin(local_invocation_index) li: u32) {
    let total = rf_scan(li, 2u * RF_GROUPS);
    if li == 0u {
        state.events = total;
    }
}

var<workgroup> rf_flags: array<u32, 64>;

// How many invocations before `li` of this workgroup set their flag, after
// every invocation set `rf_flags[li]` to 0 or 1: a rank in slot order.
fn rf_rank(li: u32, flag: u32) -> u32 {
    rf_flags[li] = flag;
    workgroupBarrier();
    var before = 0u;
    for (var i = 0u; i < li; i = i + 1u) {
        before = before + rf_flags[i];
    }
    return before;
}

// The events raised at this step, in slot order.
@compute @workgroup_size(64)
fn cs_event_compact(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wid: vec3<u32>) {
    let slot = rf_window_slot(gid.x);
    var raised = 0u;
    if gid.x < RF_CAPACITY && particles[slot].raised == fx.counters.x + 1u {
        raised = 1u;
    }
    let before = rf_rank(li, raised);
    if raised == 1u {
        let p = particles[slot];
        // where it was when it raised the event: one step back
        let at = p.position - p.velocity * fx.time.y;
        events[groups[3u * RF_GROUPS + slot / 64u] + before] = EventRecord(at, p.size, p.velocity, 0.0, p.custom);
    }
}

"#;

/// The compute entry point that writes the frame's draw items: the live
/// particles in slot order, each with its output context evaluated where it
/// is at the frame's time, made a draw item by the WGSL function `item`
/// (`rf_draw_item` in the world, `rf_lens_item` on the glass).
fn compact_entry(item: &str) -> String {
    COMPACT.replace("rf_draw_item", item)
}

const COMPACT: &str = r#"// The live particles in slot order, each with its output context evaluated
// where the particle is at the frame's time (between two steps).
@compute @workgroup_size(64)
fn cs_compact(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wid: vec3<u32>) {
    let slot = rf_window_slot(gid.x);
    var live = 0u;
    if gid.x < RF_CAPACITY && particles[slot].alive != 0u {
        live = 1u;
    }
    let before = rf_rank(li, live);
    if li == 0u {
        atomicStore(&rf_weights, 0u);
        atomicStore(&rf_drawn, 0u);
    }
    workgroupBarrier();
    if live == 1u {
        var p = particles[slot];
        p.position = p.position + p.velocity * fx.time.z;
        let o = effect_output(rf_effect_input(p));
        let weight = rf_weight(p);
        let item = rf_draw_item(p.position, o, weight);
        draws[groups[RF_GROUPS + slot / 64u] + before] = item;
        // sixteenths of a particle: whole units once a workgroup
        atomicAdd(&rf_weights, u32(round(weight * 16.0)));
        if any(item.color != vec4<f32>(0.0)) {
            atomicAdd(&rf_drawn, 1u);
        }
    }
    workgroupBarrier();
    if li == 0u {
        atomicAdd(&state.represented, (atomicLoad(&rf_weights) + 8u) / 16u);
        atomicAdd(&state.drawn, atomicLoad(&rf_drawn));
    }
}

var<workgroup> rf_weights: atomic<u32>;
var<workgroup> rf_drawn: atomic<u32>;

// What a live particle stands for (initialize's weight).
fn rf_weight(p: Particle) -> f32 {
    return bitcast<f32>(p.alive);
}
"#;

/// The draw of a world effect, after [`EPILOGUE`]: its live particles'
/// draw items (the output context per particle) and their quads.
pub fn world_draw() -> String {
    format!("{}{WORLD_QUADS}", compact_entry("rf_draw_item"))
}

/// The world's quads, after its draw items' entry point.
const WORLD_QUADS: &str = r#"
// A camera-facing quad from the particle's head back along its streak;
// thinner or shorter than a pixel, it is drawn a pixel wide or long with
// its opacity scaled by its coverage, so that it keeps its weight; a
// particle standing for `weight` of them has that much more of it (their
// opacities add where they are faint, as sub-pixel particles are).
fn rf_draw_item(head: vec3<f32>, o: DrawOutput, weight: f32) -> DrawItem {
    let centre = head - 0.5 * o.streak;
    let to_camera = fx.camera_pos.xyz - centre;
    let dist = max(length(to_camera), 1e-3);
    let view = to_camera / dist;
    // a pixel's size at the particle's distance
    let pixel = 2.0 * dist * fx.camera_forward.w / max(fx.camera_right.w, 1.0);
    let width = max(o.width, 0.0);
    let drawn = max(width, pixel);
    var axis = o.streak;
    let len = length(axis);
    var side = fx.camera_right.xyz;
    if len > 1e-6 {
        let s = cross(axis / len, view);
        if length(s) > 1e-4 {
            side = normalize(s);
        }
    }
    // a streak shorter than it is drawn keeps its weight too (as long as
    // it is wide, at least: a drop standing still is a disc)
    var along = 1.0;
    if len < drawn {
        // shorter than it is wide: a square around the centre
        axis = normalize(cross(view, side)) * drawn;
        if RF_SHAPE == 0u {
            along = max(len, width) / drawn;
        }
    }
    let start = centre + 0.5 * axis;
    let end = centre - 0.5 * axis;
    let half = side * (0.5 * drawn);
    let alpha = saturate(o.alpha) * width / drawn * along * weight;
    let color = max(o.color, vec3<f32>(0.0));
    let c0 = fx.view_proj * vec4<f32>(start - half, 1.0);
    let c1 = fx.view_proj * vec4<f32>(start + half, 1.0);
    let c2 = fx.view_proj * vec4<f32>(end - half, 1.0);
    let c3 = fx.view_proj * vec4<f32>(end + half, 1.0);
    // a quad wholly beyond one side of the view (or behind the camera), or
    // of no weight, becomes a point outside it, which the rasteriser drops
    // at once
    if rf_outside(c0, c1, c2, c3) || (alpha <= 0.0 && all(color <= vec3<f32>(0.0))) {
        let away = vec4<f32>(2.0, 2.0, 0.5, 1.0);
        return DrawItem(array<vec4<f32>, 4>(away, away, away, away), vec4<f32>(0.0));
    }
    return DrawItem(array<vec4<f32>, 4>(c0, c1, c2, c3), vec4<f32>(color, saturate(alpha)));
}

// Whether four clip-space points lie beyond one plane of the view volume.
fn rf_outside(a: vec4<f32>, b: vec4<f32>, c: vec4<f32>, d: vec4<f32>) -> bool {
    let left = a.x < -a.w && b.x < -b.w && c.x < -c.w && d.x < -d.w;
    let right = a.x > a.w && b.x > b.w && c.x > c.w && d.x > d.w;
    let below = a.y < -a.w && b.y < -b.w && c.y < -c.w && d.y < -d.w;
    let above = a.y > a.w && b.y > b.w && c.y > c.w && d.y > d.w;
    let behind = a.z < 0.0 && b.z < 0.0 && c.z < 0.0 && d.z < 0.0;
    return left || right || below || above || behind;
}

struct EffectVertex {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>, // rgb: radiance, a: opacity at the centre line
    @location(1) across: f32,      // -1 .. 1 across the quad
    @location(2) along: f32,       // -1 .. 1 along it, head to tail
}

// One draw of three vertices per particle (no instancing: software
// rasterisers run an instanced draw instance by instance): one triangle
// that holds the particle's quad, whose fragments keep to the quad (a
// software rasteriser pays more per triangle than per pixel).
@vertex
fn vs_effect(@builtin(vertex_index) vi: u32) -> EffectVertex {
    let item = vi / 3u;
    // the quad's corners (along, across): 0 (-1, -1), 1 (-1, 1), 2 (1, -1), 3 (1, 1)
    let c0 = draw_items[item].corners[0];
    let c1 = draw_items[item].corners[1];
    let c2 = draw_items[item].corners[2];
    let c3 = draw_items[item].corners[3];
    let centre = 0.25 * (c0 + c1 + c2 + c3);
    let along = 0.25 * (c2 + c3 - c0 - c1);
    let across = 0.25 * (c1 + c3 - c0 - c2);
    // a triangle around the square (a streak) or around the disc (a blob),
    // in the quad's coordinates
    var q = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0))[vi % 3u];
    if RF_SHAPE == 1u {
        q = array<vec2<f32>, 3>(vec2<f32>(0.0, 2.0), vec2<f32>(-1.7320508, -1.0), vec2<f32>(1.7320508, -1.0))[vi % 3u];
    }
    var out: EffectVertex;
    // the quad is planar: perspective-correct varyings give its coordinates
    out.clip = centre + q.x * along + q.y * across;
    out.color = draw_items[item].color;
    out.along = q.x;
    out.across = q.y;
    return out;
}

@fragment
fn fs_effect(v: EffectVertex) -> @location(0) vec4<f32> {
    if abs(v.along) > 1.0 || abs(v.across) > 1.0 {
        discard;
    }
    if RF_SHAPE == 1u {
        // soft: a round blob whose mean over the disc is 1; the colour is
        // radiance it adds, the opacity how much of what is behind it hides
        let r2 = v.across * v.across + v.along * v.along;
        let f = max(1.0 - r2, 0.0);
        let w = 3.0 * f * f;
        return vec4<f32>(v.color.rgb * w, saturate(v.color.a * w));
    }
    // a streak: a soft profile across the quad whose mean is the opacity
    let a = saturate(v.color.a * 1.5 * (1.0 - v.across * v.across));
    // premultiplied radiance, blended over the lit scene's radiance
    return vec4<f32>(v.color.rgb * a, a);
}
"#;

/// The entry points of a rain layer (a module with a `rain.layer` output,
/// its `effect_layer` function, `RF_LAYER_SLICES` and the helpers of
/// [`LAYER_HELPERS`] declared before):
/// per pixel, the drops of each depth slice along its ray, drawn as the
/// streaks the particles would draw, blended as they are.
pub const LAYER: &str = r#"
// ---- rainforge effect contract v3: the rain layer --------------------------
struct LayerOutput {
    start: f32,
    band: f32,
    near: f32,
    depth: f32,
    width: f32,
    top: f32,
    far_density: f32,
    min_diameter: f32,
    max_diameter: f32,
    brightness: f32,
    opacity: f32,
}

// (a depth texture read as unfilterable floats: every shading language
// loads those)
@group(2) @binding(10) var rf_scene_depth: texture_2d<f32>;

// Once a frame, before the draws: the drops the layer stands for, those
// the whole rain box holds beyond the box of particles (which ends at
// start + band), as the box's density profile gives them, and the drops
// nearer than that which are not particles.
@compute @workgroup_size(1)
fn cs_layer_count() {
    let o = effect_layer(rf_effect_input(rf_no_particle()));
    let whole = max(o.depth, 0.1);
    let end = o.near + whole;
    let begin = clamp(max(o.start, 0.0) + max(o.band, 0.0), o.near, end);
    let far = clamp(o.far_density, 0.01, 1.0);
    let k = (far - 1.0) / whole;
    // the density-weighted depth of [a, b] along the view
    let a = begin - o.near;
    let along = (whole - a) + k * 0.5 * (whole * whole - a * a);
    let lo = max(o.min_diameter, 0.05);
    let hi = max(o.max_diameter, lo + 1e-3);
    let per_m3 = rf_drop_density(fx.weather.x, lo, hi) * fx.rain.x * (1.0 - fx.rain.z);
    state.layer_drops = per_m3 * max(o.width, 0.0) * max(o.top, 0.0) * along;
    // the drops of the box's part nearer than that which are not particles
    // (out of the view: the particles live in rain.lod's view box); after
    // the frame's scan, so `live` is the particles drawn
    let near_part = a + k * 0.5 * a * a;
    state.unseen_drops = max(per_m3 * max(o.width, 0.0) * max(o.top, 0.0) * near_part - f32(state.live), 0.0);
}

// The layer is drawn as a grid over the frame, RF_LAYER_GRID_X x
// RF_LAYER_GRID_Y cells of two triangles: the light around the drops (the
// lamps' and headlights' irradiance, a loop over the lights) is worked out
// at its vertices and interpolated, as it changes slowly across the view.
const RF_LAYER_GRID_X: u32 = 32u;
const RF_LAYER_GRID_Y: u32 = 18u;

struct LayerVertex {
    @builtin(position) position: vec4<f32>,
    // the light at the nearest and the furthest slice along the ray
    @location(0) light_first: vec3<f32>,
    @location(1) light_last: vec3<f32>,
    // what is the same over the whole frame (the layer's output and the
    // drop distribution), worked out at the vertices rather than at every
    // pixel: start, end, band, near
    @location(2) @interpolate(flat) box: vec4<f32>,
    // the whole box's depth, far density, top, width
    @location(3) @interpolate(flat) shape: vec4<f32>,
    // the smallest and largest diameter, lambda, the mean of D² (m²)
    @location(4) @interpolate(flat) sizes: vec4<f32>,
    // drops per m³, opacity, brightness, the slices' depth ratio
    @location(5) @interpolate(flat) look: vec4<f32>,
    // the streaks' axes: across (and the median drop's speed), along
    @location(6) @interpolate(flat) axis_a: vec4<f32>,
    @location(7) @interpolate(flat) axis_b: vec4<f32>,
}

@vertex
fn vs_layer(@builtin(vertex_index) vi: u32) -> LayerVertex {
    let cell = vi / 6u;
    let corner = vi % 6u;
    // two triangles a cell: (0 0) (1 0) (0 1), (0 1) (1 0) (1 1)
    let cx = select(0u, 1u, corner == 1u || corner == 4u || corner == 5u);
    let cy = select(0u, 1u, corner == 2u || corner == 3u || corner == 5u);
    let g = vec2<f32>(f32(cell % RF_LAYER_GRID_X + cx), f32(cell / RF_LAYER_GRID_X + cy));
    let ndc = g / vec2<f32>(f32(RF_LAYER_GRID_X), f32(RF_LAYER_GRID_Y)) * 2.0 - 1.0;
    let o = effect_layer(rf_effect_input(rf_no_particle()));
    let cam = fx.camera_pos.xyz;
    let near_p = rf_layer_world(ndc, 0.0);
    let ray = normalize(rf_layer_world(ndc, 1.0) - near_p);
    let along = max(dot(ray, fx.camera_forward.xyz), 1e-3);
    let start = max(o.start, 0.05);
    let ratio = max(o.near + o.depth, start) / start;
    let slices = f32(RF_LAYER_SLICES);
    let z_first = start * pow(ratio, 0.5 / slices);
    let z_last = start * pow(ratio, (slices - 0.5) / slices);
    var out: LayerVertex;
    out.position = vec4<f32>(ndc, 0.0, 1.0);
    out.light_first = rf_drop_radiance(cam + ray * (z_first / along));
    out.light_last = rf_drop_radiance(cam + ray * (z_last / along));
    let rate = fx.weather.x;
    let lo = max(o.min_diameter, 0.05);
    let hi = max(o.max_diameter, lo + 1e-3);
    let end = max(o.near + o.depth, start);
    out.box = vec4<f32>(start, end, max(o.band, 1e-3), o.near);
    out.shape = vec4<f32>(max(o.depth, 0.1), clamp(o.far_density, 0.01, 1.0), o.top, o.width);
    out.sizes = vec4<f32>(lo, hi, rf_lambda(rate), rf_layer_mean_d2(rate, lo, hi) * 1e-6);
    out.look = vec4<f32>(rf_drop_density(rate, lo, hi) * fx.rain.x, o.opacity, o.brightness, pow(end / start, 1.0 / slices));
    // the streaks' axis: a drop of the median diameter relative to the camera
    let d_mid = rf_drop_diameter(0.5, rate, lo, hi, false);
    let v_mid = vec3<f32>(fx.wind.x, -rf_terminal_velocity(d_mid), fx.wind.y) - fx.camera_velocity.xyz;
    let speed_mid = max(length(v_mid), 1e-3);
    let e_b = v_mid / speed_mid;
    var e_a = cross(e_b, fx.camera_forward.xyz);
    e_a = select(fx.camera_right.xyz, normalize(e_a), length(e_a) > 1e-3);
    out.axis_a = vec4<f32>(e_a, speed_mid);
    out.axis_b = vec4<f32>(e_b, 0.0);
    return out;
}

fn rf_layer_world(ndc: vec2<f32>, depth: f32) -> vec3<f32> {
    let w = fx.inverse_view_proj * vec4<f32>(ndc, depth, 1.0);
    return w.xyz / w.w;
}

// Whether a drop at height y whose birth point is `born` (from the
// camera) was born in the box: across it, and along it from near to end.
fn rf_layer_inside(born: vec3<f32>, y: f32, o: LayerOutput, end: f32) -> f32 {
    let z = dot(born, fx.camera_forward.xyz);
    let ok = abs(dot(born, fx.camera_right.xyz)) <= 0.5 * o.width && y <= o.top && z >= o.near && z <= end;
    return select(0.0, 1.0, ok);
}

// The share of the drops' weight (D² N(D) on [lo, hi]: a gamma of shape 3
// in lambda D) at `rel` from the camera, height y, that was born in the
// box. A drop of fall speed v was born (top - y) / v ago, the wind and the
// camera's motion carrying it since: the box holds the drops whose age
// lies in an interval, so whose speed, so whose diameter (the fall speed
// here Atlas et al.'s fit to Gunn & Kinzer, 9.65 - 10.3 exp(-0.6 D)).
fn rf_layer_inside_share(rel: vec3<f32>, y: f32, o: LayerOutput, end: f32, lambda: f32, lo: f32, hi: f32) -> f32 {
    let h = vec3<f32>(fx.wind.x, 0.0, fx.wind.y) - vec3<f32>(fx.camera_velocity.x, 0.0, fx.camera_velocity.z);
    let x0 = dot(rel, fx.camera_right.xyz);
    let z0 = dot(rel, fx.camera_forward.xyz);
    let vx = dot(h, fx.camera_right.xyz);
    let vz = dot(h, fx.camera_forward.xyz);
    let fall = max(o.top - y, 0.0);
    // ages s with |x0 - vx s| <= width / 2 and near <= z0 - vz s <= end
    var s0 = 0.0;
    var s1 = 1e9;
    let hw = 0.5 * o.width;
    if abs(vx) > 1e-6 {
        let a = (x0 - hw) / vx;
        let b = (x0 + hw) / vx;
        s0 = max(s0, min(a, b));
        s1 = min(s1, max(a, b));
    } else if abs(x0) > hw {
        s1 = -1.0;
    }
    if abs(vz) > 1e-6 {
        let a = (z0 - end) / vz;
        let b = (z0 - o.near) / vz;
        s0 = max(s0, min(a, b));
        s1 = min(s1, max(a, b));
    } else if z0 < o.near || z0 > end {
        s1 = -1.0;
    }
    if s1 < s0 || y > o.top {
        return 0.0;
    }
    if fall < 1e-4 {
        return select(0.0, 1.0, s0 <= 0.0);
    }
    // speeds fall / s1 .. fall / s0, diameters from them
    let v_lo = fall / max(s1, 1e-6);
    let v_hi = fall / max(s0, 1e-6);
    let d_lo = clamp(-log(clamp((9.65 - v_lo) / 10.3, 1e-6, 1.0)) / 0.6, lo, hi);
    let d_hi = clamp(-log(clamp((9.65 - v_hi) / 10.3, 1e-6, 1.0)) / 0.6, lo, hi);
    let g = vec4<f32>(lo, hi, d_lo, d_hi) * lambda;
    let cdf = vec4<f32>(1.0) - exp(-g) * (vec4<f32>(1.0) + g + 0.5 * g * g);
    return clamp((cdf.w - cdf.z) / max(cdf.y - cdf.x, 1e-9), 0.0, 1.0);
}

// The mean of D² (mm²) over N(D) on [lo, hi] mm (by number).
fn rf_layer_mean_d2(rate: f32, lo: f32, hi: f32) -> f32 {
    let l = rf_lambda(rate);
    let a = exp(-l * lo);
    let b = exp(-l * hi);
    let fa = a * (lo * lo / l + 2.0 * lo / (l * l) + 2.0 / (l * l * l));
    let fb = b * (hi * hi / l + 2.0 * hi / (l * l) + 2.0 / (l * l * l));
    return (fa - fb) / max((a - b) / l, 1e-30);
}

@fragment
fn fs_layer(vert: LayerVertex) -> @location(0) vec4<f32> {
    let frag = vert.position;
    var o: LayerOutput;
    o.start = vert.box.x;
    o.band = vert.box.z;
    o.near = vert.box.w;
    o.depth = vert.shape.x;
    o.far_density = vert.shape.y;
    o.top = vert.shape.z;
    o.width = vert.shape.w;
    o.min_diameter = vert.sizes.x;
    o.max_diameter = vert.sizes.y;
    o.opacity = vert.look.y;
    o.brightness = vert.look.z;
    // the pixels it is drawn at (the scene's depth is bound at that size)
    let size = vec2<f32>(textureDimensions(rf_scene_depth));
    let ndc = vec2<f32>(frag.x / size.x * 2.0 - 1.0, 1.0 - frag.y / size.y * 2.0);
    let cam = fx.camera_pos.xyz;
    let fwd = fx.camera_forward.xyz;
    let near_p = rf_layer_world(ndc, 0.0);
    let ray = normalize(rf_layer_world(ndc, 1.0) - near_p);
    let along = max(dot(ray, fwd), 1e-3);
    // how deep the scene is along the view at this pixel
    let scene = rf_layer_world(ndc, textureLoad(rf_scene_depth, vec2<i32>(frag.xy), 0).x);
    let scene_z = dot(scene - cam, fwd);
    let lo = vert.sizes.x;
    let hi = vert.sizes.y;
    let lambda = vert.sizes.z;
    let mean_d2 = vert.sizes.w;
    let count = vert.look.x;
    let exposure = fx.camera_pos.w;
    let time = fx.time.x + fx.time.z;
    let pixel = 2.0 * fx.camera_forward.w / max(size.y, 1.0);
    let e_a = vert.axis_a.xyz;
    let speed_mid = vert.axis_a.w;
    let e_b = vert.axis_b.xyz;
    let start = vert.box.x;
    let end = vert.box.y;
    let band = vert.box.z;
    let whole = o.depth;
    let far = o.far_density;
    let slices = f32(RF_LAYER_SLICES);
    // the light around the drops at the nearest and furthest slices (from
    // the grid's vertices)
    let light_first = vert.light_first;
    let light_last = vert.light_last;
    var color = vec3<f32>(0.0);
    var through = 1.0;
    // the slices' ends, geometric: each step is the same ratio
    let step = vert.look.w;
    let k = (far - 1.0) / whole;
    var z1 = start;
    for (var i = 0u; i < RF_LAYER_SLICES; i = i + 1u) {
        let z0 = z1;
        z1 = z0 * step;
        // the slices behind the scene show nothing
        if z0 >= scene_z {
            break;
        }
        let zm = 0.5 * (z0 + z1);
        // the share of the slice in front of the scene, faded in over the band
        let shown = clamp((scene_z - z0) / max(z1 - z0, 1e-4), 0.0, 1.0);
        let fade = (smoothstep(start, start + band, z0) + 4.0 * smoothstep(start, start + band, zm) + smoothstep(start, start + band, z1)) / 6.0;
        // the box's density at the slice, and the drops drawn that much
        // larger there
        let density = 1.0 + (far - 1.0) * clamp((zm - o.near) / whole, 0.0, 1.0);
        let scale = 1.0 / density;
        // the weight the slice holds goes as the integral of 1 / density
        // over it (the drops N density, each scale² heavier), not as its
        // middle's
        let r0 = 1.0 + (far - 1.0) * clamp((z0 - o.near) / whole, 0.0, 1.0);
        let r1 = 1.0 + (far - 1.0) * clamp((z1 - o.near) / whole, 0.0, 1.0);
        let exact = select(log(r1 / r0) / k, (z1 - z0) / r0, abs(r1 - r0) < 1e-5);
        let weight = exact / max((z1 - z0) * scale, 1e-9);
        let p = cam + ray * (zm / along);
        // a lattice of cells on the slice, fixed in the world and falling
        // with the drops: each holds one drawn drop, standing for the
        // drops the slice holds over the cell
        let foot = zm * pixel;
        let cell = vec2<f32>(2.0 * max(hi * 0.001 * scale, foot), 2.0 * max(speed_mid * exposure, foot));
        let q = vec2<f32>(dot(p, e_a), dot(p, e_b) - speed_mid * time);
        let c = floor(q / cell);
        let local = q - c * cell;
        let r = rf_random4(bitcast<u32>(i32(c.x)), bitcast<u32>(i32(c.y)), i * 0x9E3779B9u + 0x2545F491u);
        let expected = count * density * (z1 - z0) * cell.x * cell.y;
        // the cell's drop, where it has one
        var cover = 0.0;
        if r.x < expected {
            let diameter = clamp(rf_drop_inverse(clamp(r.y, 0.0, 0.999999), lo, hi, lambda), lo, hi);
            let d = diameter * 0.001 * scale;
            let fall = rf_terminal_velocity(diameter);
            let v = vec3<f32>(fx.wind.x, -fall, fx.wind.y) - fx.camera_velocity.xyz;
            let len = length(v) * exposure;
            // where the drop was born on the box's top (the box follows the
            // camera; the wind and the camera's motion carry the drop off it
            // as it falls): it is in the box if that is
            let age = max(o.top - p.y, 0.0) / max(fall, 0.1);
            let born = p - cam - vec3<f32>(v.x, 0.0, v.z) * age;
            let inside = rf_layer_inside(born, p.y, o, end);
            // drawn at least a pixel wide and long, keeping its weight d²
            let w = min(max(d, foot), cell.x);
            let h = min(max(len, foot), cell.y);
            let centre = vec2<f32>(0.5 * w + r.z * (cell.x - w), 0.5 * h + r.w * (cell.y - h));
            let hit = select(0.0, 1.0, abs(local.x - centre.x) <= 0.5 * w && abs(local.y - centre.y) <= 0.5 * h);
            cover = d * d / (w * h) * hit * inside;
        }
        // past one a cell, the other drops over it as their mean cover
        // (they overlap in the pixel: more streaks would not be seen), the
        // share of their weight born in the box
        let veil = max(expected - 1.0, 0.0) * mean_d2 * scale * scale / (cell.x * cell.y);
        if veil > 0.0 {
            cover = cover + veil * rf_layer_inside_share(p - cam, p.y, o, end, lambda, lo, hi);
        }
        let a = clamp(o.opacity * weight * cover * shown * fade, 0.0, 1.0);
        let light = mix(light_first, light_last, (f32(i) + 0.5) / slices);
        color = color + through * a * light * o.brightness;
        through = through * (1.0 - a);
    }
    // premultiplied, blended as the particles are
    return vec4<f32>(color, 1.0 - through);
}
"#;

/// The binding (storage group) of a lens effect's frame sums and merge
/// grid ([`lens_draw`]'s `LensStore`: the share of the frame its drops cover,
/// then the grid's cells).
pub const LENS_STATE_BINDING: u32 = 9;
/// Bytes of `LensStore`'s sums (before its grid).
pub const LENS_STATE_SIZE: u64 = 16;
/// The share of the frame `LensState::covered` counts in one unit.
pub const LENS_COVER_UNIT: f64 = 1e-7;
/// The merge stage's records per slot (storage group), where the update
/// context merges drops ([`LENS_MERGE`]).
pub const LENS_MERGES_BINDING: u32 = 12;
/// Cells per side of the merge grid, and bytes of a merge record.
pub const LENS_GRID: u32 = 256;
pub const LENS_MERGE_STRIDE: u32 = 16;
/// The most particles of a lens effect that merges (a slot takes 20 bits
/// of a merge key).
pub const LENS_MERGE_CAPACITY: u32 = 1 << 20;
/// The scene colour a lens draw refracts, and its sampler (draw group).
pub const LENS_SCENE_BINDING: u32 = 13;
pub const LENS_SAMPLER_BINDING: u32 = 14;
pub const LENS_VERTEX_ENTRY: &str = "vs_lens";
pub const LENS_FRAGMENT_ENTRY: &str = "fs_lens";
/// The merge stage's entry points, in the order a step runs them before
/// the update.
pub const LENS_MERGE_ENTRIES: [&str; 5] = [
    "cs_lens_clear",
    "cs_lens_bin",
    "cs_lens_pick",
    "cs_lens_give",
    "cs_lens_apply",
];
/// The helpers a lens module's entry points call.
pub const LENS_HELPERS: [&str; 1] = ["rf_lens_cap"];

/// The draw of a lens effect (a `lens.output` context, space: lens), after
/// [`EPILOGUE`]: each live particle a drop on the glass before the camera
/// (its position in glass coordinates), drawn over the frame as a thick
/// lens refracting a copy of it.
pub fn lens_draw() -> String {
    format!("{LENS_ITEMS}{}{LENS_QUADS}", compact_entry("rf_lens_item"))
}

/// A lens effect's output, its frame sums and its draw items.
const LENS_ITEMS: &str = r#"
// ---- rainforge effect contract v3: lens effects (space: lens) ---------------
struct LensOutput {
    diameter: f32,
    tint: vec3<f32>,
    alpha: f32,
    trail: vec3<f32>,
    refraction: f32,
    blur: f32,
    glint: f32,
    distance: f32,
    tilt: f32,
}

// What a frame's drops add up: the share of the frame they cover (in
// units of 1e-7) and how many are drawn; then the merge stage's grid of
// cell owners (where drops merge).
struct LensStore {
    covered: atomic<u32>,
    drops: atomic<u32>,
    pad0: u32,
    pad1: u32,
    grid: array<atomic<u32>>,
}

@group(2) @binding(9) var<storage, read_write> lens: LensStore;

// A point of the glass (x right, y up along it, m) in the world.
fn rf_lens_world(q: vec2<f32>, distance: f32, tilt: f32) -> vec3<f32> {
    let t = radians(tilt);
    let s = sin(t);
    let c = cos(t);
    let fwd = fx.camera_forward.xyz;
    let up = vec3<f32>(-c * fwd.x, s - c * fwd.y, -c * fwd.z);
    return fx.camera_pos.xyz + distance * fwd + q.x * fx.camera_right.xyz + q.y * up;
}

fn rf_lens_ndc(w: vec3<f32>) -> vec2<f32> {
    let c = fx.view_proj * vec4<f32>(w, 1.0);
    return c.xy / max(c.w, 1e-6);
}

// A drop's draw item: corners[0] its centre and its trail's end (NDC),
// corners[1] its two radii along the glass's axes (NDC), corners[2] its
// blur (in radii), refraction and where its glint sits (in radii),
// corners[3] the glint's radiance and the drop's opacity; color its tint.
// (a drop on the glass is one drop: `weight` is not used)
fn rf_lens_item(at: vec3<f32>, o: LensOutput, weight: f32) -> DrawItem {
    let r = 0.5 * max(o.diameter, 0.0);
    let c = rf_lens_ndc(rf_lens_world(at.xy, o.distance, o.tilt));
    let ax = rf_lens_ndc(rf_lens_world(at.xy + vec2<f32>(r, 0.0), o.distance, o.tilt)) - c;
    let ay = rf_lens_ndc(rf_lens_world(at.xy + vec2<f32>(0.0, r), o.distance, o.tilt)) - c;
    let te = rf_lens_ndc(rf_lens_world(at.xy + o.trail.xy, o.distance, o.tilt));
    let b = max(o.blur, 0.0) / max(2.0 * r, 1e-6);
    let alpha = saturate(o.alpha);
    let reach = (1.0 + b) * (abs(ax) + abs(ay));
    let lo = min(c, te) - reach;
    let hi = max(c, te) + reach;
    if r <= 0.0 || alpha <= 0.0 || any(hi < vec2<f32>(-1.0)) || any(lo > vec2<f32>(1.0)) || !(abs(c.x) < 1e6) || !(abs(c.y) < 1e6) {
        let away = vec4<f32>(4.0, 4.0, 4.0, 4.0);
        return DrawItem(array<vec4<f32>, 4>(away, vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0)), vec4<f32>(0.0));
    }
    // the share of the frame it covers (NDC spans 2 x 2)
    let area = 3.14159265 * abs(ax.x * ay.y - ax.y * ay.x) * 0.25 * alpha;
    atomicAdd(&lens.covered, u32(min(area, 1.0) / 1e-7));
    atomicAdd(&lens.drops, 1u);
    // the glint of the brightest lamp: on the drop's side towards it
    let world = rf_lens_world(at.xy, o.distance, o.tilt);
    var glint = vec3<f32>(0.0);
    var towards = vec2<f32>(0.0, 0.5);
    var best = 0.0;
    let lights = u32(fx.wind.z);
    for (var i = 0u; i < min(lights, 12u); i = i + 1u) {
        let d = fx.lights_pos[i].xyz - world;
        let e = max(fx.lights_color[i].rgb, vec3<f32>(0.0)) / max(dot(d, d), 0.01);
        let lum = dot(e, vec3<f32>(0.2126, 0.7152, 0.0722));
        if lum > best {
            best = lum;
            glint = e;
            let ln = rf_lens_ndc(fx.lights_pos[i].xyz) - c;
            // in the drop's radii
            let det = ax.x * ay.y - ax.y * ay.x;
            let lq = vec2<f32>(ln.x * ay.y - ln.y * ay.x, ax.x * ln.y - ax.y * ln.x) / select(det, 1e-9, abs(det) < 1e-12);
            towards = 0.55 * lq / max(length(lq), 1e-6);
        }
    }
    // a specular share of the lamps' light: a point highlight whose mean over
    // its spot is that share
    glint = glint * max(o.glint, 0.0) * 0.02;
    return DrawItem(
        array<vec4<f32>, 4>(
            vec4<f32>(c, te),
            vec4<f32>(ax, ay),
            vec4<f32>(b, max(o.refraction, 0.0), towards),
            vec4<f32>(glint, alpha),
        ),
        vec4<f32>(max(o.tint, vec3<f32>(0.0)), 1.0),
    );
}

"#;

/// A lens effect's drops, after its draw items' entry point.
const LENS_QUADS: &str = r#"
@group(2) @binding(13) var rf_lens_scene: texture_2d<f32>;
@group(2) @binding(14) var rf_lens_sampler: sampler;

struct LensVertex {
    @builtin(position) clip: vec4<f32>,
    @location(0) q: vec2<f32>,                        // in the drop's radii
    @location(1) @interpolate(flat) trail: vec2<f32>, // the trail's end, in radii
    @location(2) @interpolate(flat) centre: vec2<f32>, // NDC
    @location(3) @interpolate(flat) look: vec4<f32>,  // blur, refraction, glint's place
    @location(4) @interpolate(flat) glint: vec4<f32>, // its radiance, the drop's opacity
    @location(5) @interpolate(flat) tint: vec3<f32>,
    @location(6) @interpolate(flat) axes: vec4<f32>,  // its radii in NDC
}

// One triangle per drop around the disc of its blurred radius and its trail.
@vertex
fn vs_lens(@builtin(vertex_index) vi: u32) -> LensVertex {
    let item = draw_items[vi / 3u];
    let c = item.corners[0].xy;
    let ax = item.corners[1].xy;
    let ay = item.corners[1].zw;
    let t = item.corners[0].zw - c;
    let det = ax.x * ay.y - ax.y * ay.x;
    var out: LensVertex;
    if abs(det) < 1e-14 || item.corners[0].x > 3.0 {
        out.clip = vec4<f32>(4.0, 4.0, 0.5, 1.0);
        return out;
    }
    let tq = vec2<f32>(t.x * ay.y - t.y * ay.x, ax.x * t.y - ax.y * t.x) / det;
    // a triangle along the trail, its base behind the disc of the blurred
    // drop (its sides clear of the disc) and its apex past the trail's end
    // (the trail tapers to it)
    let k = 1.1 + item.corners[2].x;
    let l = length(tq);
    var along = vec2<f32>(0.0, 1.0);
    if l > 1e-4 {
        along = tq / l;
    }
    let across = vec2<f32>(-along.y, along.x);
    let apex = max(l + 0.2, 2.0 * k);
    let h = k * (apex + k) / sqrt(apex * apex - k * k);
    let r = array<vec2<f32>, 3>(vec2<f32>(-k, -h), vec2<f32>(-k, h), vec2<f32>(apex, 0.0))[vi % 3u];
    let q = r.x * along + r.y * across;
    out.clip = vec4<f32>(c + q.x * ax + q.y * ay, 0.0, 1.0);
    out.q = q;
    out.trail = tq;
    out.centre = c;
    out.look = item.corners[2];
    out.glint = item.corners[3];
    out.tint = item.color.rgb;
    out.axes = item.corners[1];
    return out;
}

fn rf_lens_sample(ndc: vec2<f32>) -> vec3<f32> {
    let uv = clamp(vec2<f32>(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y), vec2<f32>(0.0), vec2<f32>(1.0));
    return textureSampleLevel(rf_lens_scene, rf_lens_sampler, uv, 0.0).rgb;
}

@fragment
fn fs_lens(v: LensVertex) -> @location(0) vec4<f32> {
    let rq = length(v.q);
    let blur = v.look.x;
    let edge = max(blur, max(fwidth(rq), 0.02));
    // the drop: a disc of its radius, its edge spread by the defocus (its
    // light spread with it)
    let spread = 1.0 / ((1.0 + blur) * (1.0 + blur));
    let drop_a = smoothstep(1.0 + edge, 1.0 - edge, rq) * min(1.0, spread * (1.0 + edge) * (1.0 + edge)) * v.glint.w;
    // its trail: a film most of its width, tapering to nothing at its end
    let tl = dot(v.trail, v.trail);
    var trail_a = 0.0;
    // where the trail's film is, from its middle line (in radii)
    var off = vec2<f32>(0.0);
    if tl > 1e-6 {
        let s = clamp(dot(v.q, v.trail) / tl, 0.0, 1.0);
        off = v.q - s * v.trail;
        let half = 0.7 * (1.0 - s);
        trail_a = 0.6 * smoothstep(half + edge, half - edge, length(off)) * (1.0 - s) * v.glint.w;
    }
    if drop_a <= 0.0 && trail_a <= 0.0 {
        discard;
    }
    // a thick lens: the frame behind it, small and upside down (the point
    // at q from the centre shows the scene at -q x refraction), its edge
    // darker (light bent out of the view), blurred by the defocus
    let refraction = v.look.y;
    let q = v.q / max(rq, 1.0);
    let at = v.centre - q * refraction * (1.0 + 0.25 * dot(q, q));
    var image = rf_lens_sample(at);
    if drop_a > 0.0 && blur > 0.25 {
        // out of focus: its image blurred too (four more samples)
        let b = 0.35 * refraction * min(blur, 2.0);
        image = 0.4 * image + 0.15 * (rf_lens_sample(at + vec2<f32>(b, 0.0)) + rf_lens_sample(at - vec2<f32>(b, 0.0)) + rf_lens_sample(at + vec2<f32>(0.0, b)) + rf_lens_sample(at - vec2<f32>(0.0, b)));
    }
    let rim = 1.0 - 0.65 * smoothstep(0.55, 1.0, min(rq, 1.0));
    let g = v.glint.rgb * exp(-dot(q - v.look.zw, q - v.look.zw) / 0.015) / 0.047;
    let drop_c = v.tint * image * rim + g + 0.04 * fx.ambient.rgb * (1.0 - rim);
    // the film: a thin cylindrical lens along the trail, the frame beside it
    // mirrored across its middle line and dimmed
    let here = vec2<f32>(2.0 * v.clip.x / max(fx.camera_velocity.w, 1.0) - 1.0, 1.0 - 2.0 * v.clip.y / max(fx.camera_right.w, 1.0));
    let across = off.x * v.axes.xy + off.y * v.axes.zw;
    // and the lamps' glint running along it
    let film_c = 0.85 * v.tint * rf_lens_sample(here - 4.0 * refraction * across) + 0.03 * v.glint.rgb / 0.047;
    let a = drop_a + trail_a * (1.0 - drop_a);
    let c = drop_c * drop_a + film_c * trail_a * (1.0 - drop_a);
    return vec4<f32>(c, saturate(a));
}
"#;

/// A lens effect's merge stage (its update context holds `lens.merge`),
/// after [`lens_draw`]: before each update, drops that touch a larger one give
/// it their volume and momentum. `RF_LENS_CONTACT` (degrees) is declared
/// before.
pub const LENS_MERGE: &str = r#"
// ---- rainforge effect contract v3: drops merging on the glass --------------
const RF_LENS_GRID: u32 = 256u;
const RF_LENS_CELL: f32 = 0.008;
// a merge record's volume unit, m3, and its momentum's velocity unit, m/s
const RF_LENS_VOLUME: f32 = 1e-13;
const RF_LENS_SPEED: f32 = 0.01;

struct LensMerge {
    volume: atomic<u32>,
    mx: atomic<i32>,
    my: atomic<i32>,
    into: u32, // the merge key of the drop it gives itself to, 0 for none
}

@group(2) @binding(12) var<storage, read_write> lens_merges: array<LensMerge>;

fn rf_lens_radius(d: f32) -> f32 {
    return rf_lens_cap(d, radians(RF_LENS_CONTACT)).x;
}

// A drop's key: its size, then its slot, plus one (0: an empty cell).
fn rf_lens_key(p: Particle, slot: u32) -> u32 {
    let rank = u32(clamp(p.size / 0.02, 0.0, 1.0) * 2047.0);
    return ((rank << 20u) | (slot & 1048575u)) + 1u;
}

fn rf_lens_cell(p: vec3<f32>) -> vec2<i32> {
    return vec2<i32>(floor(p.xy / RF_LENS_CELL)) + vec2<i32>(i32(RF_LENS_GRID / 2u));
}

fn rf_lens_inside(c: vec2<i32>) -> bool {
    return all(c >= vec2<i32>(0)) && all(c < vec2<i32>(i32(RF_LENS_GRID)));
}

fn rf_lens_volume(d: f32) -> f32 {
    return 3.14159265 * d * d * d / 6.0 / RF_LENS_VOLUME;
}

@compute @workgroup_size(64)
fn cs_lens_clear(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x < RF_LENS_GRID * RF_LENS_GRID {
        atomicStore(&lens.grid[gid.x], 0u);
    }
}

// Each cell's owner: its largest drop.
@compute @workgroup_size(64)
fn cs_lens_bin(@builtin(global_invocation_id) gid: vec3<u32>) {
    let slot = rf_window_slot(gid.x);
    if gid.x >= RF_CAPACITY {
        return;
    }
    atomicStore(&lens_merges[slot].volume, 0u);
    atomicStore(&lens_merges[slot].mx, 0);
    atomicStore(&lens_merges[slot].my, 0);
    lens_merges[slot].into = 0u;
    let p = particles[slot];
    let c = rf_lens_cell(p.position);
    if p.alive == 0u || !rf_lens_inside(c) {
        return;
    }
    atomicMax(&lens.grid[u32(c.y) * RF_LENS_GRID + u32(c.x)], rf_lens_key(p, slot));
}

// The largest owner near a drop that is larger than it and touches it.
@compute @workgroup_size(64)
fn cs_lens_pick(@builtin(global_invocation_id) gid: vec3<u32>) {
    let slot = rf_window_slot(gid.x);
    if gid.x >= RF_CAPACITY || particles[slot].alive == 0u {
        return;
    }
    let p = particles[slot];
    let key = rf_lens_key(p, slot);
    let a = rf_lens_radius(p.size);
    let c = rf_lens_cell(p.position);
    var best = 0u;
    for (var dy = -2; dy <= 2; dy = dy + 1) {
        for (var dx = -2; dx <= 2; dx = dx + 1) {
            let n = c + vec2<i32>(dx, dy);
            if !rf_lens_inside(n) {
                continue;
            }
            let k = atomicLoad(&lens.grid[u32(n.y) * RF_LENS_GRID + u32(n.x)]);
            if k <= key || k <= best {
                continue;
            }
            let q = particles[(k - 1u) & 1048575u];
            if q.alive != 0u && distance(q.position.xy, p.position.xy) < a + rf_lens_radius(q.size) {
                best = k;
            }
        }
    }
    lens_merges[slot].into = best;
}

// A drop gives itself to the one it touches, unless that one gives itself
// on too (then it waits a step): no volume is lost.
@compute @workgroup_size(64)
fn cs_lens_give(@builtin(global_invocation_id) gid: vec3<u32>) {
    let slot = rf_window_slot(gid.x);
    if gid.x >= RF_CAPACITY || particles[slot].alive == 0u {
        return;
    }
    let into = lens_merges[slot].into;
    if into == 0u {
        return;
    }
    let q = (into - 1u) & 1048575u;
    if lens_merges[q].into != 0u {
        return;
    }
    let p = particles[slot];
    let v = rf_lens_volume(p.size);
    let units = u32(round(v));
    atomicAdd(&lens_merges[q].volume, units);
    atomicAdd(&lens_merges[q].mx, i32(round(f32(units) * clamp(p.velocity.x / RF_LENS_SPEED, -1000.0, 1000.0) / 16.0)));
    atomicAdd(&lens_merges[q].my, i32(round(f32(units) * clamp(p.velocity.y / RF_LENS_SPEED, -1000.0, 1000.0) / 16.0)));
    particles[slot].alive = 0u;
}

// A drop that took others in: their volume added (its size the diameter
// of a sphere of the sum), their momentum too.
@compute @workgroup_size(64)
fn cs_lens_apply(@builtin(global_invocation_id) gid: vec3<u32>) {
    let slot = rf_window_slot(gid.x);
    if gid.x >= RF_CAPACITY || particles[slot].alive == 0u {
        return;
    }
    let units = atomicLoad(&lens_merges[slot].volume);
    if units == 0u {
        return;
    }
    var p = particles[slot];
    let own = rf_lens_volume(p.size);
    let total = own + f32(units);
    let m = vec2<f32>(f32(atomicLoad(&lens_merges[slot].mx)), f32(atomicLoad(&lens_merges[slot].my))) * 16.0 * RF_LENS_SPEED;
    p.velocity = vec3<f32>((own * p.velocity.xy + m) / total, 0.0);
    p.size = pow(total * RF_LENS_VOLUME * 6.0 / 3.14159265, 1.0 / 3.0);
    p.pad1 = fx.counters.x + 1u;
    particles[slot] = p;
}
"#;
