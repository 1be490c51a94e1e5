//! Field graphs: tiling generators, adjustments and filters over a baked texture.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/field.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("field.uv", "Texture coordinates", Field, "Where the texel lies in the field, [0, 1) along each side (its centre).")
            .o("uv", OV2, "Texture coordinates.").only(FIELD).0,
        node("field.noise", "Tiling noise", Field, "fBm of value or gradient noise over the field that tiles: octave o has 2^o x scale cells across it (scale rounded to whole cells), amplitude gain^o; normalised to [0, 1]. Its seed derives from the bake's seed and its own.")
            .i("warp", V2, vec2(0.0, 0.0), "Offset of the texture coordinates, in fields (a field that tiles keeps the result tiling).")
            .r("scale", F, f(8.0), (1.0, 256.0), "Cells across the field at the first octave (whole cells: it tiles).")
            .r("gain", F, f(0.5), (0.0, 1.0), "Amplitude kept per octave (roughness).")
            .s("basis", SettingKind::Choice(&["gradient", "value"]), Setting::Text("gradient".into()), "Noise summed per octave.")
            .s("octaves", SettingKind::Int { min: 1, max: 12 }, Setting::Int(5), "Octaves summed.")
            .seed()
            .o("value", OF, "Noise in [0, 1].").helper().only(FIELD).0,
        node("field.cells", "Tiling cells", Field, "Cellular (Worley) noise over the field that tiles: scale x scale cells, each with a feature point jittered inside it. Gives the distance to the nearest point (in cells), the distance to the edge between the two nearest (F2 - F1: small along the edges, which makes cracks and stones) and the nearest cell's random value.")
            .i("warp", V2, vec2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .r("scale", F, f(8.0), (1.0, 256.0), "Cells across the field (whole cells: it tiles).")
            .r("jitter", F, f(1.0), (0.0, 1.0), "How far feature points stray from their cell's centre.")
            .seed()
            .o("distance", OF, "Distance to the nearest feature point, cells.")
            .o("edge", OF, "F2 - F1: distance to the nearest cell edge (0 on the edge), cells.")
            .o("cell", OF, "Random value of the nearest cell, [0, 1].").helper().only(FIELD).0,
        node("field.gradient", "Tiling gradient", Field, "A shape over the field that tiles: symmetric about the field's centre, so equal across opposite edges.")
            .i("warp", V2, vec2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .s("shape", SettingKind::Choice(&["ramp_u", "ramp_v", "radial", "square"]), Setting::Text("radial".into()), "ramp_u / ramp_v: 0 at the edges, 1 across the middle along u / v; radial: 0 at the centre, 1 at the edge midpoints (distance from the centre x 2); square: the same in the maximum norm.")
            .o("value", OF, "The shape's value.").only(FIELD).0,
        node("field.bricks", "Bricks", Field, "A running-bond brick (or paving-stone) pattern over the field that tiles: whole columns and rows, every other row shifted.")
            .i("warp", V2, vec2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .r("columns", F, f(4.0), (1.0, 128.0), "Bricks across the field (whole bricks).")
            .r("rows", F, f(8.0), (1.0, 128.0), "Rows down the field (whole rows).")
            .r("mortar", F, f(0.1), (0.0, 1.0), "Mortar width, in brick heights.")
            .r("offset", F, f(0.5), (0.0, 1.0), "Shift of every other row, in bricks.")
            .seed()
            .o("mask", OF, "1 on a brick, 0 in the mortar.")
            .o("edge", OF, "Distance to the brick's edge, in brick heights (0 on the edge).")
            .o("brick", OF, "Random value of the brick, [0, 1].").helper().only(FIELD).0,
        node("field.wheel_paths", "Wheel paths", Field, "The wheel paths of lanes that run along v, for worn roads: per lane two ruts (pressed down by the wheels, deepest under them), the tyre tracks in their middle (polished, rubber-stained) and the distance from the lane's centre line (where oil drips). The lanes wander sideways in whole waves down the field, so it tiles.")
            .i("warp", V2, vec2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .r("lanes", F, f(2.0), (1.0, 16.0), "Lanes across the field (whole lanes).")
            .r("track_width", F, f(0.51), (0.0, 1.0), "Distance between a lane's two wheel paths, in lane widths (1.8 m of a 3.5 m lane: 0.51).")
            .r("rut_width", F, f(0.17), (0.01, 1.0), "Width of a rut, in lane widths (the tyre track is half of it).")
            .r("wander", F, f(0.02), (0.0, 0.5), "How far the paths wander sideways, in lane widths.")
            .r("waves", F, f(2.0), (1.0, 64.0), "Sideways waves down the field (whole waves).")
            .seed()
            .o("rut", OF, "Rut depth: 0 on the crown, 1 at the bottom of a rut ((1 - d^2)^2 across it).")
            .o("track", OF, "Tyre track: 1 under the wheels, falling to 0 at half the rut's width.")
            .o("centre", OF, "Distance from the lane's centre line, in half lane widths (0 on it, 1 at the lane's edge).").helper().only(FIELD).0,
        node("field.patches", "Patches", Field, "Rectangles of repaired surface over the field that tiles (asphalt patches, utility cuts): in each of scale x scale cells, with a chance of amount, one axis-aligned patch of random width and height inside the cell, at least 0.05 cells from its edges (so that patches never touch, nor meet the field's edge).")
            .i("warp", V2, vec2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .r("scale", F, f(4.0), (1.0, 64.0), "Cells across the field (whole cells: it tiles).")
            .r("amount", F, f(0.3), (0.0, 1.0), "Chance that a cell has a patch.")
            .r("min_size", F, f(0.3), (0.0, 1.0), "Smallest side of a patch, in cells (at most 0.9).")
            .r("max_size", F, f(0.8), (0.0, 1.0), "Largest side of a patch, in cells (at most 0.9).")
            .seed()
            .o("mask", OF, "1 on a patch, 0 elsewhere.")
            .o("edge", OF, "Distance to the patch's edge, in cells (0 off a patch).")
            .o("tone", OF, "Random value of the patch (its shade), [0, 1] (0 off a patch).").helper().only(FIELD).0,
        node("field.levels", "Levels", Field, "Levels as in an image editor: [in_low, in_high] stretched to [0, 1], a midtone gamma, then mapped to [out_low, out_high], per component.")
            .i("value", T, f(0.5), "Input.")
            .i("in_low", F, f(0.0), "Input black point.")
            .i("in_high", F, f(1.0), "Input white point.")
            .r("gamma", F, f(1.0), (0.01, 10.0), "Midtone gamma (above 1 brightens).")
            .i("out_low", F, f(0.0), "Output black.")
            .i("out_high", F, f(1.0), "Output white.")
            .o("out", OT, "The adjusted value.").only(FIELD).0,
        node("field.histogram_scan", "Histogram scan", Field, "A threshold with a soft edge, per component, to cut masks out of noise: values above 1 - position go to 1, below to 0, over a ramp 1 - contrast wide centred there.")
            .i("value", T, f(0.5), "Input.")
            .r("position", F, f(0.5), (0.0, 1.0), "Where the cut lies: 0 keeps nothing, 1 keeps everything.")
            .r("contrast", F, f(0.5), (0.0, 1.0), "Hardness of the edge: 1 is a hard threshold, 0 a ramp over [0, 1].")
            .o("out", OT, "The mask.").only(FIELD).0,
        node("field.curves", "Curves", Field, "A tone curve through five points (x, y) in order of x, per component: below the first point its y, above the last its y, between two points linear or smooth (smoothstep) interpolation.")
            .i("value", T, f(0.5), "Input.")
            .i("p0", V2, vec2(0.0, 0.0), "First point (x, y).")
            .i("p1", V2, vec2(0.25, 0.25), "Second point.")
            .i("p2", V2, vec2(0.5, 0.5), "Third point.")
            .i("p3", V2, vec2(0.75, 0.75), "Fourth point.")
            .i("p4", V2, vec2(1.0, 1.0), "Fifth point.")
            .s("interpolation", SettingKind::Choice(&["linear", "smooth"]), Setting::Text("linear".into()), "Between two points: straight, or eased in and out.")
            .o("out", OT, "The curve's value.").helper().only(FIELD).0,
        node("field.blend", "Blend", Field, "Blends a layer over a base with a blend mode and an opacity, per component (values in [0, 1]).")
            .i("base", T, f(0.0), "The base.")
            .i("layer", T, f(1.0), "The layer blended over it.")
            .r("opacity", F, f(1.0), (0.0, 1.0), "How much of the blend shows.")
            .s("mode", SettingKind::Choice(&["normal", "multiply", "screen", "overlay", "add", "subtract", "lighten", "darken"]), Setting::Text("normal".into()), "How the layer combines with the base.")
            .o("out", OT, "The blend.").only(FIELD).0,
        node("field.blur", "Blur", Field, "Gaussian blur of its input over the field (a filter: the input is baked in an earlier pass, read around the texel, wrapping at the edges so that a tiling input stays tiling). 7 x 7 taps spread over the radius.")
            .i("value", T, f(0.0), "What is blurred.")
            .r("radius", F, f(0.01), (0.0, 0.25), "Radius (about 3 sigma), in fields.")
            .o("out", OT, "The blurred value.").helper().only(FIELD).0,
        node("field.normal", "Height to normal", Field, "Tangent-space normal of a height over the field, from central differences of the neighbouring texels (a filter: the height is baked in an earlier pass; wraps at the edges). x along u, y along v, z up.")
            .i("height", F, f(0.0), "Height, 0 to 1.")
            .r("strength", F, f(1.0), (0.0, 100.0), "Steepness: at 1, a height step of 1 over 1/256 of the field tilts the normal by 45 degrees.")
            .o("normal", OV3, "Unit normal.")
            .o("encoded", OV3, "The normal as a colour, n * 0.5 + 0.5 (a normal map).").helper().only(FIELD).0,
        node("field.transform", "Transform", Field, "Tiles, rotates and offsets its input over the field (a filter: the input is baked in an earlier pass and read bilinearly, wrapping). Safe mode keeps a tiling input tiling: the tiling is rounded to whole repeats and the rotation to quarter turns.")
            .i("value", T, f(0.0), "What is transformed.")
            .r("tile", F, f(1.0), (0.05, 64.0), "Repeats of the input across the field.")
            .i("offset", V2, vec2(0.0, 0.0), "Shift, in fields.")
            .r("rotation", F, f(0.0), (-360.0, 360.0), "Rotation, degrees counterclockwise.")
            .s("mode", SettingKind::Choice(&["safe", "free"]), Setting::Text("safe".into()), "safe: whole repeats and quarter turns, so that the result tiles; free: as given.")
            .o("out", OT, "The transformed input.").helper().only(FIELD).0,
        node("field.warp", "Warp", Field, "Displaces its input by a vector per texel (a filter: the input is baked in an earlier pass and read bilinearly at uv + intensity x vector, wrapping). A vector that tiles keeps a tiling input tiling.")
            .i("value", T, f(0.0), "What is warped.")
            .i("vector", V2, vec2(0.0, 0.0), "Direction and amount per texel (a noise, a normal's xy; centred on 0).")
            .r("intensity", F, f(0.05), (0.0, 1.0), "Displacement for a vector of length 1, in fields.")
            .o("out", OT, "The warped input.").helper().only(FIELD).0,
        node("field.directional_blur", "Directional blur", Field, "Blurs its input along one direction (a filter: 9 bilinear taps, evenly weighted, centred on the texel, wrapping): streaks, brushed and dragged looks.")
            .i("value", T, f(0.0), "What is blurred.")
            .r("angle", F, f(90.0), (-360.0, 360.0), "Direction, degrees counterclockwise from +u (90: along v, down the road).")
            .r("length", F, f(0.02), (0.0, 0.5), "Length of the streak, in fields.")
            .o("out", OT, "The blurred input.").helper().only(FIELD).0,
        node("field.slope_blur", "Slope blur", Field, "Smears its input along a direction per texel, one-sided (a filter: 9 bilinear taps from the texel to uv + intensity x slope, evenly weighted, wrapping): fed a height's slope (a normal's xy), it drags the input downhill as rain and wear do.")
            .i("value", T, f(0.0), "What is smeared.")
            .i("slope", V2, vec2(0.0, 0.0), "Direction per texel (a normal's xy: downhill).")
            .r("intensity", F, f(0.05), (0.0, 1.0), "Length of the smear for a slope of length 1, in fields.")
            .o("out", OT, "The smeared input.").helper().only(FIELD).0,
        node("field.edge_detect", "Edge detect", Field, "Where its input changes: the Sobel gradient's magnitude per component (a filter over the 3 x 3 texels around, wrapping), a step from 0 to 1 giving 1 at strength 1.")
            .i("value", T, f(0.0), "What is searched for edges.")
            .r("strength", F, f(1.0), (0.0, 16.0), "Gain: edges of a smaller step show at a higher strength.")
            .o("out", OT, "Edges, 0 to 1.").helper().only(FIELD).0,
        node("field.morphology", "Dilate / erode", Field, "Grows (dilate: the maximum) or shrinks (erode: the minimum) its input over a disc of the given radius, per component (a filter: 7 x 7 taps spread over the radius, those inside the disc, wrapping).")
            .i("value", T, f(0.0), "What is grown or shrunk.")
            .r("radius", F, f(0.01), (0.0, 0.25), "Radius, in fields.")
            .s("mode", SettingKind::Choice(&["dilate", "erode"]), Setting::Text("dilate".into()), "dilate: the maximum around; erode: the minimum.")
            .o("out", OT, "The grown or shrunk input.").helper().only(FIELD).0,
        node("field.distance", "Distance", Field, "Distance to the nearest texel of a mask (its first component at or above 0.5), as a share of the radius: 0 on the mask, 1 at the radius and beyond (a filter: 15 x 15 taps over a disc of the radius, wrapping; exact to a seventh of the radius).")
            .i("mask", F, f(0.0), "The mask.")
            .r("radius", F, f(0.05), (0.0, 0.5), "How far to search, in fields.")
            .o("distance", OF, "Distance to the mask over the radius, 0 to 1.").helper().only(FIELD).0,
        node("field.image", "Image", Field, "A picture over the field (a scanned asphalt, a photographed crack map): a PNG of 8 or 16 bits or an EXR, given relative to the graph's file. The image's coordinates are the field's turned by rotation about the centre, times scale, plus offset; between texels it is bilinear, beyond the image as tiling says. An sRGB file's colour is decoded to linear values; a linear one (heights, masks, 16-bit or EXR data) is read as it is. An image that tiles, at whole scales and quarter turns with repeat or mirror, keeps the field tiling. Read when the field is baked: the CPU reference evaluation sees black.")
            .i("offset", V2, vec2(0.0, 0.0), "Shift of the image, in images.")
            .i("scale", V2, vec2(1.0, 1.0), "Images across the field, along u and v.")
            .r("rotation", F, f(0.0), (-360.0, 360.0), "Turn of the image about the field's centre, degrees.")
            .s("file", SettingKind::ImagePath, Setting::Text("image.png".into()), "The image file, relative to this graph's file.")
            .s("color_space", SettingKind::Choice(&["srgb", "linear"]), Setting::Text("srgb".into()), "srgb: colour as photographs store it, decoded to linear; linear: values as they are (16-bit heights and masks, EXR).")
            .s("tiling", SettingKind::Choice(&["repeat", "clamp", "mirror"]), Setting::Text("repeat".into()), "Beyond the image: repeat it, hold its edge texels, or mirror it at each edge.")
            .o("color", OV4, "The image's RGBA (linear).")
            .o("value", OF, "Its first channel (red, or the grey level).").helper().only(FIELD).0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "field.uv" => |a| vec![v2(a.surface.uv)],
        "field.noise" => |a| {
            let (w, uv) = (a.v2(0), a.surface.uv);
            let seed = field_seed(a.surface.seed, a.seed());
            vec![f(tiled_fbm(
                [uv[0] + w[0], uv[1] + w[1]],
                period(a.f(1)),
                a.int_setting("octaves"),
                a.f(2),
                seed,
                a.text_setting("basis") != "value",
            ))]
        },
        "field.cells" => |a| {
            let (w, uv) = (a.v2(0), a.surface.uv);
            let seed = field_seed(a.surface.seed, a.seed());
            let c = tiled_cells([uv[0] + w[0], uv[1] + w[1]], period(a.f(1)), a.f(2), seed);
            vec![f(c[0]), f(c[1]), f(c[2])]
        },
        "field.gradient" => |a| {
            let (w, uv) = (a.v2(0), a.surface.uv);
            let shape = a.text_setting("shape");
            vec![f(gradient([uv[0] + w[0], uv[1] + w[1]], &shape))]
        },
        "field.wheel_paths" => |a| {
            generator(a, |uv, x, seed| {
                wheel_paths(uv, x[0], x[1], x[2], x[3], x[4], seed)
            })
        },
        "field.patches" => {
            |a| generator(a, |uv, x, seed| patches(uv, x[0], x[1], x[2], x[3], seed))
        }
        "field.bricks" => |a| generator(a, |uv, x, seed| bricks(uv, x[0], x[1], x[2], x[3], seed)),
        "field.levels" => |a| {
            let (lo, hi, g, olo, ohi) = (a.f(1), a.f(2), a.f(3), a.f(4), a.f(5));
            vec![a.map(&[0], |x| levels(x[0], lo, hi, g, olo, ohi))]
        },
        "field.histogram_scan" => |a| {
            let (position, contrast) = (a.f(1), a.f(2));
            vec![a.map(&[0], |x| histogram_scan(x[0], position, contrast))]
        },
        "field.curves" => |a| {
            let p = [a.v2(1), a.v2(2), a.v2(3), a.v2(4), a.v2(5)];
            let smooth = a.text_setting("interpolation") == "smooth";
            vec![a.map(&[0], |x| curve(x[0], p, smooth))]
        },
        "field.blend" => |a| {
            let (opacity, mode) = (a.f(2), a.text_setting("mode"));
            vec![a.map(&[0, 1], |x| blend(x[0], x[1], opacity, &mode))]
        },
        // filters read neighbours, which one point does not have: a blur of
        // one point is the point, its slope flat
        "field.blur"
        | "field.transform"
        | "field.warp"
        | "field.directional_blur"
        | "field.slope_blur"
        | "field.morphology" => |a| vec![a.inputs[0]],
        "field.edge_detect" => |a| vec![a.map(&[0], |_| 0.0)],
        "field.distance" => |a| vec![f(if a.f(0) >= 0.5 { 0.0 } else { 1.0 })],
        "field.normal" => |_| vec![v3([0.0, 0.0, 1.0]), v3([0.5, 0.5, 1.0])],
        // the image is read when the field is baked
        "field.image" => |_| vec![Value::Vec4([0.0; 4]), f(0.0)],
        _ => return None,
    };
    Some(e)
}

/// `water.ambient`: the four swells of `rf_water_ambient`.
/// A field generator of three scalar outputs: its warped texture
/// coordinates (input 0 the warp), its other inputs as scalars, and its
/// seed under the bake's.
fn generator(a: &Args, pattern: impl Fn([f32; 2], &[f32], u32) -> [f32; 3]) -> Vec<Value> {
    let (w, uv) = (a.v2(0), a.surface.uv);
    let seed = field_seed(a.surface.seed, a.seed());
    let x: Vec<f32> = (1..a.inputs.len()).map(|i| a.f(i)).collect();
    let out = pattern([uv[0] + w[0], uv[1] + w[1]], &x, seed);
    out.iter().map(|&v| f(v)).collect()
}

// ---------------------------------------------------------------------------
// The field helpers, as `codegen/src/helpers/shared.rs` writes them in WGSL.

fn fract(x: f32) -> f32 {
    x - x.floor()
}

fn mix(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}

/// The seed of a node in a bake: the bake's seed and the node's own.
pub fn field_seed(bake: u32, node: u32) -> u32 {
    hash_u32(bake ^ hash_u32(node))
}

/// The period of a generator: its scale rounded, at least 1 cell.
pub fn period(scale: f32) -> i32 {
    to_i32(scale.round()).max(1)
}

/// A cell of a point wrapped into [0, period), or a neighbour of one (-1
/// to period), wrapped.
fn wrap(c: i32, period: i32) -> i32 {
    if c < 0 {
        c.wrapping_add(period)
    } else if c >= period {
        c.wrapping_sub(period)
    } else {
        c
    }
}

/// A point wrapped into [0, period) along each axis.
fn wrap_point(p: [f32; 2], period: i32) -> [f32; 2] {
    let n = period as f32;
    [p[0] - n * (p[0] / n).floor(), p[1] - n * (p[1] / n).floor()]
}

fn cell_hash(c: [i32; 2], period: i32, seed: u32) -> u32 {
    hash_cell([wrap(c[0], period), wrap(c[1], period)], seed)
}

fn corners(p: [f32; 2]) -> ([i32; 2], [f32; 2]) {
    (
        [to_i32(p[0].floor()), to_i32(p[1].floor())],
        [fract(p[0]), fract(p[1])],
    )
}

/// Value noise in [0, 1] with a lattice of `period` cells.
pub fn tiled_value(p: [f32; 2], period: i32, seed: u32) -> f32 {
    let (i, fr) = corners(wrap_point(p, period));
    let u = [
        fr[0] * fr[0] * (3.0 - 2.0 * fr[0]),
        fr[1] * fr[1] * (3.0 - 2.0 * fr[1]),
    ];
    let r = |x: i32, y: i32| {
        (cell_hash([i[0].wrapping_add(x), i[1].wrapping_add(y)], period, seed) >> 8) as f32
            * (1.0 / 16777215.0)
    };
    mix(
        mix(r(0, 0), r(1, 0), u[0]),
        mix(r(0, 1), r(1, 1), u[0]),
        u[1],
    )
}

// the digits of the WGSL helper's constant, not the library's TAU
#[allow(clippy::approx_constant)]
/// Gradient noise in [0, 1] with a lattice of `period` cells.
pub fn tiled_gradient(p: [f32; 2], period: i32, seed: u32) -> f32 {
    let (i, fr) = corners(wrap_point(p, period));
    let fade = |f: f32| f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let u = [fade(fr[0]), fade(fr[1])];
    let g = |x: i32, y: i32| {
        let h = cell_hash([i[0].wrapping_add(x), i[1].wrapping_add(y)], period, seed);
        let a = (h >> 8) as f32 * (6.2831853 / 16777216.0);
        let (dx, dy) = (fr[0] - x as f32, fr[1] - y as f32);
        a.cos() * dx + a.sin() * dy
    };
    (0.5 + 0.70710678
        * mix(
            mix(g(0, 0), g(1, 0), u[0]),
            mix(g(0, 1), g(1, 1), u[0]),
            u[1],
        ))
    .clamp(0.0, 1.0)
}

/// fBm over texture coordinates: octave o has 2^o x `period` cells (so
/// every octave tiles), amplitude gain^o, normalised to [0, 1].
pub fn tiled_fbm(
    uv: [f32; 2],
    period: i32,
    octaves: i64,
    gain: f32,
    seed: u32,
    gradient: bool,
) -> f32 {
    let (mut sum, mut amplitude, mut norm) = (0.0f32, 1.0f32, 0.0f32);
    let mut cells = period;
    for o in 0..octaves.max(0) {
        let s = seed.wrapping_add((o as u32).wrapping_mul(1013));
        let p = [uv[0] * cells as f32, uv[1] * cells as f32];
        let n = if gradient {
            tiled_gradient(p, cells, s)
        } else {
            tiled_value(p, cells, s)
        };
        sum += amplitude * n;
        norm += amplitude;
        amplitude *= gain;
        cells = cells.wrapping_mul(2);
    }
    sum / norm.max(1e-6)
}

/// Cellular noise over texture coordinates with `period` x `period` cells:
/// the distance to the nearest feature point (in cells), the distance to
/// the edge between it and the second nearest (F2 - F1: cracks where it is
/// small), and the nearest cell's random value.
pub fn tiled_cells(uv: [f32; 2], period: i32, jitter: f32, seed: u32) -> [f32; 3] {
    let (i, fr) = corners(wrap_point(
        [uv[0] * period as f32, uv[1] * period as f32],
        period,
    ));
    let (mut f1, mut f2, mut id) = (8.0f32, 8.0f32, 0.0f32);
    for y in -1..=1 {
        for x in -1..=1 {
            let h = cell_hash([i[0].wrapping_add(x), i[1].wrapping_add(y)], period, seed);
            let o = [
                (h & 0xffff) as f32 * (1.0 / 65535.0),
                (h >> 16) as f32 * (1.0 / 65535.0),
            ];
            let dx = x as f32 + 0.5 + jitter * (o[0] - 0.5) - fr[0];
            let dy = y as f32 + 0.5 + jitter * (o[1] - 0.5) - fr[1];
            let d = (dx * dx + dy * dy).sqrt();
            if d < f1 {
                f2 = f1;
                f1 = d;
                id = (hash_u32(h) >> 8) as f32 * (1.0 / 16777215.0);
            } else if d < f2 {
                f2 = d;
            }
        }
    }
    [f1, f2 - f1, id]
}

/// The value of a tiling gradient `shape` at texture coordinates `uv`.
pub fn gradient(uv: [f32; 2], shape: &str) -> f32 {
    let f = [fract(uv[0]) - 0.5, fract(uv[1]) - 0.5];
    match shape {
        "ramp_u" => 1.0 - 2.0 * f[0].abs(),
        "ramp_v" => 1.0 - 2.0 * f[1].abs(),
        "square" => 2.0 * f[0].abs().max(f[1].abs()),
        _ => 2.0 * (f[0] * f[0] + f[1] * f[1]).sqrt(),
    }
}

/// Bricks over texture coordinates: (mask, edge distance in brick
/// heights, the brick's random value).
pub fn bricks(
    uv: [f32; 2],
    columns: f32,
    rows: f32,
    mortar: f32,
    offset: f32,
    seed: u32,
) -> [f32; 3] {
    let (nc, nr) = (period(columns), period(rows));
    let (fc, fr) = (nc as f32, nr as f32);
    let p = [uv[0] * fc, uv[1] * fr];
    let p = [
        p[0] - fc * (p[0] / fc).floor(),
        p[1] - fr * (p[1] / fr).floor(),
    ];
    let row = to_i32(p[1].floor());
    let shift = if row & 1 == 1 { offset } else { 0.0 };
    let x = p[0] + shift;
    let col = to_i32(x.floor());
    let (lx, ly) = (fract(x), fract(p[1]));
    let aspect = fr / fc;
    let edge = ((lx.min(1.0 - lx)) * aspect).min(ly.min(1.0 - ly));
    let mask = if edge >= 0.5 * mortar { 1.0 } else { 0.0 };
    let id = (hash_cell([wrap(col, nc), wrap(row, nr)], seed) >> 8) as f32 * (1.0 / 16777215.0);
    [mask, edge, id]
}

/// The wheel paths of lanes along v: (rut depth, tyre track, distance
/// from the lane's centre line).
pub fn wheel_paths(
    uv: [f32; 2],
    lanes: f32,
    track_width: f32,
    rut_width: f32,
    wander: f32,
    waves: f32,
    seed: u32,
) -> [f32; 3] {
    let (n, k) = (period(lanes) as f32, period(waves) as f32);
    let phase = (hash_u32(seed) >> 8) as f32 * (1.0 / 16777215.0);
    let shift = wander * (std::f32::consts::TAU * (k * uv[1] + phase)).sin();
    let x = fract(uv[0] * n + shift);
    let hw = (0.5 * rut_width).max(1e-3);
    let d1 = (x - (0.5 - 0.5 * track_width)) / hw;
    let d2 = (x - (0.5 + 0.5 * track_width)) / hw;
    let r1 = (1.0 - d1 * d1).max(0.0);
    let r2 = (1.0 - d2 * d2).max(0.0);
    let t1 = (1.0 - 4.0 * d1 * d1).max(0.0);
    let t2 = (1.0 - 4.0 * d2 * d2).max(0.0);
    [(r1 * r1).max(r2 * r2), t1.max(t2), (x - 0.5).abs() * 2.0]
}

/// Patches over texture coordinates: (mask, edge distance in cells, the
/// patch's random value).
pub fn patches(
    uv: [f32; 2],
    scale: f32,
    amount: f32,
    min_size: f32,
    max_size: f32,
    seed: u32,
) -> [f32; 3] {
    let n = period(scale);
    let nf = n as f32;
    let (i, f) = corners(wrap_point([uv[0] * nf, uv[1] * nf], n));
    let h = cell_hash(i, n, seed);
    let r = |k: u32| (hash_u32(h ^ k.wrapping_mul(0x9e37_79b9)) >> 8) as f32 * (1.0 / 16777215.0);
    if r(1) >= amount {
        return [0.0; 3];
    }
    // a margin of 0.05 cells: patches never touch the cells' edges (nor,
    // so, the field's)
    let (lo, hi) = (min_size.clamp(0.0, 0.9), max_size.clamp(0.0, 0.9));
    let (w, hgt) = (mix(lo, hi, r(2)), mix(lo, hi, r(3)));
    let (cx, cy) = (
        mix(0.05 + 0.5 * w, 0.95 - 0.5 * w, r(4)),
        mix(0.05 + 0.5 * hgt, 0.95 - 0.5 * hgt, r(5)),
    );
    let edge = (0.5 * w - (f[0] - cx).abs()).min(0.5 * hgt - (f[1] - cy).abs());
    if edge > 0.0 {
        [1.0, edge, r(6)]
    } else {
        [0.0; 3]
    }
}

/// A histogram scan of one component.
pub fn histogram_scan(x: f32, position: f32, contrast: f32) -> f32 {
    let width = 1.0 - contrast;
    let low = (1.0 - position) - 0.5 * width;
    ((x - low) / width.max(1e-4)).clamp(0.0, 1.0)
}

/// A curve through five points (in order of x) at one component.
pub fn curve(x: f32, p: [[f32; 2]; 5], smooth: bool) -> f32 {
    if x <= p[0][0] {
        return p[0][1];
    }
    for i in 0..4 {
        let (a, b) = (p[i], p[i + 1]);
        if x <= b[0] {
            let t = ((x - a[0]) / (b[0] - a[0]).max(1e-6)).clamp(0.0, 1.0);
            let t = if smooth { t * t * (3.0 - 2.0 * t) } else { t };
            return mix(a[1], b[1], t);
        }
    }
    p[4][1]
}

/// Levels of one component.
pub fn levels(x: f32, in_low: f32, in_high: f32, gamma: f32, out_low: f32, out_high: f32) -> f32 {
    let t = ((x - in_low) / (in_high - in_low).max(1e-6)).clamp(0.0, 1.0);
    mix(out_low, out_high, t.powf(1.0 / gamma.max(1e-3)))
}

/// One component of a blend of `layer` over `base`.
pub fn blend(base: f32, layer: f32, opacity: f32, mode: &str) -> f32 {
    let b = match mode {
        "multiply" => base * layer,
        "screen" => 1.0 - (1.0 - base) * (1.0 - layer),
        "overlay" => {
            if base < 0.5 {
                2.0 * base * layer
            } else {
                1.0 - 2.0 * (1.0 - base) * (1.0 - layer)
            }
        }
        "add" => base + layer,
        "subtract" => base - layer,
        "lighten" => base.max(layer),
        "darken" => base.min(layer),
        _ => layer,
    };
    mix(base, b, opacity)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generators_wrap_around_their_period() {
        for period in [1, 3, 8] {
            for k in 0..20 {
                let u = k as f32 / 20.0;
                let a = tiled_fbm([u, 0.0], period, 4, 0.5, 9, true);
                let b = tiled_fbm([u, 1.0], period, 4, 0.5, 9, true);
                assert!((a - b).abs() < 1e-4, "{period} {u}: {a} {b}");
                let a = tiled_cells([0.0, u], period, 1.0, 9);
                let b = tiled_cells([1.0, u], period, 1.0, 9);
                for c in 0..3 {
                    assert!((a[c] - b[c]).abs() < 1e-4, "{period} {u}: {a:?} {b:?}");
                }
            }
        }
    }
}
