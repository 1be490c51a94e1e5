//! The WGSL implementation of each node kind of the library.
//!
//! A node becomes one `let` binding whose value is [`NodeCode::expr`]; each
//! of its output ports reads that value through an accessor (`""` for the
//! value itself, `.rgb`, `.roughness`, ...). Arguments arrive already
//! converted to the port's type, as WGSL atoms (names, literals, accessors).

use rainforge_graph::document::Node;
use rainforge_graph::library::NodeDef;
use rainforge_graph::{Value, ValueType};

pub struct NodeCode {
    pub expr: String,
    /// (output port, accessor) for every output of the definition.
    pub access: Vec<(&'static str, String)>,
    pub helper: Option<&'static str>,
    /// The texture this node samples.
    pub texture: Option<String>,
}

/// Names of WGSL values the emitted code refers to.
pub const SURFACE: &str = "surface";
pub const PARAMS: &str = "params";
pub const SAMPLER: &str = "material_sampler";

pub fn param_field(name: &str) -> String {
    format!("p_{name}")
}

pub fn texture_var(name: &str) -> String {
    format!("tex_{name}")
}

/// The decimal text of a finite f32 that a conforming WGSL compiler reads
/// back as the same f32: the shortest decimal that rounds to it (Rust's
/// `Debug`), except where that decimal lies beyond the f32 range, which the
/// specification refuses even though it would round to a finite value.
/// Only +-f32::MAX is such a value (its shortest decimal, 3.4028235e38, is
/// above it); 3.4028234e38 lies below it and rounds to it. Magnitude only:
/// the caller writes the sign.
pub fn decimal(x: f32) -> String {
    let x = x.abs();
    let mut s = if x == f32::MAX {
        "3.4028234e38".to_string()
    } else {
        format!("{x:?}")
    };
    if !s.contains(['.', 'e']) {
        s.push_str(".0");
    }
    s
}

/// A literal as a WGSL atom. The text depends only on the value, which must
/// be finite (analysis refuses non-finite literals).
pub fn literal(v: &Value) -> String {
    fn num(x: f32) -> String {
        let x = if x == 0.0 { 0.0 } else { x }; // no negative zero
        let mut s = decimal(x);
        // concrete f32 ('f' suffix): naga cannot give every built-in of
        // abstract-float constants a concrete type
        s.push('f');
        if x < 0.0 { format!("(-{s})") } else { s }
    }
    let c = v.components();
    match v.ty() {
        ValueType::F32 => num(c[0]),
        t => {
            if c.iter().all(|x| x.to_bits() == c[0].to_bits()) {
                format!("{}({})", t.wgsl(), num(c[0]))
            } else {
                let parts: Vec<String> = c.iter().map(|x| num(*x)).collect();
                format!("{}({})", t.wgsl(), parts.join(", "))
            }
        }
    }
}

/// The remap helper per width (f32, vec2, vec3, vec4).
const REMAP_HELPERS: [&str; 4] = ["rf_remap", "rf_remap2", "rf_remap3", "rf_remap4"];

/// Whether a generic input of `kind` accepts an f32 as it is, whatever the
/// node's type (WGSL's scalar-vector arithmetic and `mix(v, v, f32)`).
pub fn takes_scalar(kind: &str, input: &str) -> bool {
    matches!(
        (kind, input),
        ("math.add" | "math.sub" | "math.mul" | "math.div", _) | ("math.lerp", "t")
    )
}

/// Converts an atom of type `from` for a port of type `to` (the types are
/// known to convert).
pub fn convert(atom: &str, from: ValueType, to: ValueType) -> String {
    if from == to {
        atom.to_string()
    } else if from == ValueType::F32 {
        format!("{}({atom})", to.wgsl())
    } else {
        let swizzle = &"xyzw"[..to.components()];
        format!("{atom}.{swizzle}")
    }
}

fn single(def: &NodeDef, expr: String) -> NodeCode {
    NodeCode {
        expr,
        access: def
            .outputs
            .iter()
            .map(|o| (o.name, String::new()))
            .collect(),
        helper: None,
        texture: None,
    }
}

/// A helper call whose result has one field per output (or is the single
/// output itself).
/// A filter's code: a helper returning vec4 of which the node's type
/// takes its first components.
fn filter(t: ValueType, helper: &'static str, expr: String) -> NodeCode {
    NodeCode {
        expr,
        access: vec![(
            "out",
            match t {
                ValueType::F32 => ".x",
                ValueType::Vec2 => ".xy",
                ValueType::Vec3 => ".xyz",
                ValueType::Vec4 => "",
            }
            .to_string(),
        )],
        helper: Some(helper),
        texture: None,
    }
}

fn call(def: &NodeDef, helper: &'static str, args: &[String]) -> NodeCode {
    let multi = def.outputs.len() > 1;
    NodeCode {
        expr: format!("{helper}({})", args.join(", ")),
        access: def
            .outputs
            .iter()
            .map(|o| {
                (
                    o.name,
                    if multi {
                        format!(".{}", o.name)
                    } else {
                        String::new()
                    },
                )
            })
            .collect(),
        helper: Some(helper),
        texture: None,
    }
}

fn fields(def: &NodeDef, expr: String, fields: &[&str]) -> NodeCode {
    NodeCode {
        expr,
        access: def
            .outputs
            .iter()
            .zip(fields)
            .map(|(o, f)| (o.name, f.to_string()))
            .collect(),
        helper: None,
        texture: None,
    }
}

/// The code of one node. `t` is the node's resolved generic type, `a` its
/// arguments in the definition's input order. `None` for kinds without an
/// implementation here, or for the output node, which the compiler writes.
pub fn emit(def: &NodeDef, node: &Node, t: ValueType, a: &[String]) -> Option<NodeCode> {
    let seed = || format!("{}u", def.int_setting(node, "seed"));
    let s = SURFACE;
    Some(match def.kind {
        "input.uv" => single(def, format!("{s}.uv")),
        "input.world_position" => single(def, format!("{s}.world_position")),
        "input.normal" => single(def, format!("{s}.normal")),
        "input.view_dir" => single(def, format!("{s}.view_dir")),
        "input.time" => single(def, format!("{s}.time")),
        "input.weather" => fields(
            def,
            format!("{s}.weather"),
            &[".rain_rate", ".wetness", ".water_level", ".wind"],
        ),
        "input.parameter" => single(
            def,
            format!("{PARAMS}.{}", param_field(&def.text_setting(node, "name"))),
        ),
        "const.float" | "const.vec2" | "const.vec3" | "const.color" | "const.vec4" => {
            single(def, a[0].clone())
        }
        "math.add" => single(def, format!("{} + {}", a[0], a[1])),
        "math.sub" => single(def, format!("{} - {}", a[0], a[1])),
        "math.mul" => single(def, format!("{} * {}", a[0], a[1])),
        "math.div" => single(def, format!("{} / {}", a[0], a[1])),
        "math.min" => single(def, format!("min({}, {})", a[0], a[1])),
        "math.max" => single(def, format!("max({}, {})", a[0], a[1])),
        "math.pow" => single(def, format!("pow({}, {})", a[0], a[1])),
        "math.step" => single(def, format!("step({}, {})", a[0], a[1])),
        "math.lerp" => single(def, format!("mix({}, {}, {})", a[0], a[1], a[2])),
        "math.clamp" => single(def, format!("clamp({}, {}, {})", a[0], a[1], a[2])),
        "math.saturate" => single(def, format!("saturate({})", a[0])),
        "math.one_minus" => single(def, format!("1.0f - {}", a[0])),
        "math.abs" => single(def, format!("abs({})", a[0])),
        "math.negate" => single(def, format!("-{}", a[0])),
        "math.floor" => single(def, format!("floor({})", a[0])),
        "math.fract" => single(def, format!("fract({})", a[0])),
        "math.sqrt" => single(def, format!("sqrt({})", a[0])),
        "math.sin" => single(def, format!("sin({})", a[0])),
        "math.cos" => single(def, format!("cos({})", a[0])),
        "math.smoothstep" => single(def, format!("smoothstep({}, {}, {})", a[0], a[1], a[2])),
        // a helper, so that no operator combines two literal arguments into
        // a constant expression that could overflow
        "math.remap" => call(def, REMAP_HELPERS[t.components() - 1], a),
        "vector.dot" if t == ValueType::F32 => single(def, format!("{} * {}", a[0], a[1])),
        "vector.dot" => single(def, format!("dot({}, {})", a[0], a[1])),
        "vector.normalize" if t == ValueType::F32 => single(def, format!("sign({})", a[0])),
        "vector.normalize" => single(def, format!("normalize({})", a[0])),
        "vector.length" => single(def, format!("length({})", a[0])),
        "vector.split" if t == ValueType::F32 => fields(def, a[0].clone(), &["", "", "", ""]),
        "vector.split" => fields(def, a[0].clone(), &[".x", ".y", ".z", ".w"]),
        "vector.combine" => fields(
            def,
            format!("vec4<f32>({}, {}, {}, {})", a[0], a[1], a[2], a[3]),
            &[".xy", ".xyz", ""],
        ),
        "noise.value" => call(
            def,
            "rf_value_noise",
            &[format!("{} * {}", a[0], a[1]), seed()],
        ),
        "noise.gradient" => call(
            def,
            "rf_gradient_noise",
            &[format!("{} * {}", a[0], a[1]), seed()],
        ),
        "noise.fbm" => {
            let helper = if def.text_setting(node, "basis") == "value" {
                "rf_fbm_value"
            } else {
                "rf_fbm_gradient"
            };
            let octaves = format!("{}", def.int_setting(node, "octaves"));
            call(
                def,
                helper,
                &[
                    format!("{} * {}", a[0], a[1]),
                    octaves,
                    a[2].clone(),
                    a[3].clone(),
                    seed(),
                ],
            )
        }
        "field.uv" => single(def, format!("{s}.uv")),
        // linked through before analysis; alone it passes its literal on
        rainforge_graph::library::REROUTE => single(def, a[0].clone()),
        // a function's output: the value its function returns
        rainforge_graph::library::FUNCTION_OUTPUT => single(def, a[0].clone()),
        // a call of a function graph, written once as a WGSL function
        rainforge_graph::library::FUNCTION_CALL => {
            let name = def.function?;
            let mut args = vec![s.to_string()];
            args.extend(a.iter().cloned());
            NodeCode {
                expr: format!("{name}({})", args.join(", ")),
                access: def
                    .outputs
                    .iter()
                    .map(|o| {
                        (
                            o.name,
                            format!(".{}", rainforge_graph::function::output_field(o.name)),
                        )
                    })
                    .collect(),
                helper: None,
                texture: None,
            }
        }
        // an output the pass function returns beside its root's
        rainforge_graph::library::FIELD_OUTPUT => NodeCode {
            expr: crate::field_contract::texel_of(&a[0], t),
            access: Vec::new(),
            helper: None,
            texture: None,
        },
        "field.noise" => call(
            def,
            "rf_tiled_fbm",
            &[
                format!("{s}.uv + {}", a[0]),
                format!("rf_period({})", a[1]),
                format!("{}", def.int_setting(node, "octaves")),
                a[2].clone(),
                format!("rf_field_seed({s}.seed, {})", seed()),
                if def.text_setting(node, "basis") == "value" {
                    "1u"
                } else {
                    "0u"
                }
                .into(),
            ],
        ),
        "field.gradient" => {
            let uv = format!("({s}.uv + {})", a[0]);
            let expr = match def.text_setting(node, "shape").as_str() {
                "ramp_u" => format!("1.0 - 2.0 * abs(fract({uv}.x) - 0.5)"),
                "ramp_v" => format!("1.0 - 2.0 * abs(fract({uv}.y) - 0.5)"),
                "square" => {
                    format!("2.0 * max(abs(fract({uv}.x) - 0.5), abs(fract({uv}.y) - 0.5))")
                }
                _ => format!("2.0 * length(fract({uv}) - 0.5)"),
            };
            single(def, expr)
        }
        // generators: the warped texel, their scalar inputs, their seed
        "field.wheel_paths" | "field.patches" | "field.bricks" => {
            let mut args = vec![format!("{s}.uv + {}", a[0])];
            args.extend(a[1..].iter().cloned());
            args.push(format!("rf_field_seed({s}.seed, {})", seed()));
            let helper = match def.kind {
                "field.wheel_paths" => "rf_field_wheel_paths",
                "field.patches" => "rf_field_patches",
                _ => "rf_field_bricks",
            };
            call(def, helper, &args)
        }
        "field.levels" => {
            let ty = t.wgsl();
            single(
                def,
                format!(
                    "mix({ty}({o0}), {ty}({o1}), pow(clamp(({x} - {ty}({i0})) / max({i1} - {i0}, 1e-6), {ty}(0.0), {ty}(1.0)), {ty}(1.0 / max({g}, 1e-3))))",
                    x = a[0],
                    i0 = a[1],
                    i1 = a[2],
                    g = a[3],
                    o0 = a[4],
                    o1 = a[5]
                ),
            )
        }
        "field.histogram_scan" => {
            let ty = t.wgsl();
            single(
                def,
                format!(
                    "clamp(({x} - {ty}((1.0 - {p}) - 0.5 * (1.0 - {c}))) / max(1.0 - {c}, 1e-4), {ty}(0.0), {ty}(1.0))",
                    x = a[0],
                    p = a[1],
                    c = a[2]
                ),
            )
        }
        "field.curves" => {
            let smooth = def.text_setting(node, "interpolation") == "smooth";
            let one = |x: &str| {
                format!(
                    "rf_field_curve({x}, {}, {}, {}, {}, {}, {smooth})",
                    a[1], a[2], a[3], a[4], a[5]
                )
            };
            let n = t.components();
            let expr = if n == 1 {
                one(&a[0])
            } else {
                let parts: Vec<String> = ["x", "y", "z", "w"][..n]
                    .iter()
                    .map(|c| one(&format!("{}.{c}", a[0])))
                    .collect();
                format!("{}({})", t.wgsl(), parts.join(", "))
            };
            NodeCode {
                expr,
                ..call(def, "rf_field_curve", a)
            }
        }
        "field.blend" => {
            let ty = t.wgsl();
            let (b, l) = (&a[0], &a[1]);
            let one = format!("{ty}(1.0)");
            let mixed = match def.text_setting(node, "mode").as_str() {
                "multiply" => format!("{b} * {l}"),
                "screen" => format!("{one} - ({one} - {b}) * ({one} - {l})"),
                "overlay" => format!(
                    "select({one} - 2.0 * ({one} - {b}) * ({one} - {l}), 2.0 * {b} * {l}, {b} < {ty}(0.5))"
                ),
                "add" => format!("{b} + {l}"),
                "subtract" => format!("{b} - {l}"),
                "lighten" => format!("max({b}, {l})"),
                "darken" => format!("min({b}, {l})"),
                _ => l.clone(),
            };
            single(def, format!("mix({b}, {mixed}, {})", a[2]))
        }
        "field.blur" => filter(
            t,
            "rf_field_blur",
            format!("rf_field_blur({}, {s}.id, {})", a[0], a[1]),
        ),
        "field.transform" => filter(
            t,
            "rf_field_transform",
            format!(
                "rf_field_transform({}, {s}.uv, {}, {}, {}, {})",
                a[0],
                a[1],
                a[2],
                a[3],
                def.text_setting(node, "mode") != "free"
            ),
        ),
        "field.warp" => filter(
            t,
            "rf_field_bilinear",
            format!("rf_field_bilinear({}, {s}.uv + {} * {})", a[0], a[2], a[1]),
        ),
        "field.directional_blur" => filter(
            t,
            "rf_field_directional_blur",
            format!(
                "rf_field_directional_blur({}, {s}.uv, {}, {})",
                a[0], a[1], a[2]
            ),
        ),
        "field.slope_blur" => filter(
            t,
            "rf_field_slope_blur",
            format!("rf_field_slope_blur({}, {s}.uv, {} * {})", a[0], a[1], a[2]),
        ),
        "field.edge_detect" => filter(
            t,
            "rf_field_edge_detect",
            format!("rf_field_edge_detect({}, {s}.id, {})", a[0], a[1]),
        ),
        "field.morphology" => filter(
            t,
            "rf_field_morphology",
            format!(
                "rf_field_morphology({}, {s}.id, {}, {})",
                a[0],
                a[1],
                def.text_setting(node, "mode") == "erode"
            ),
        ),
        "field.distance" => NodeCode {
            expr: format!("rf_field_distance({}, {s}.id, {})", a[0], a[1]),
            ..call(def, "rf_field_distance", a)
        },
        "field.normal" => call(
            def,
            "rf_field_normal",
            &[a[0].clone(), format!("{s}.id"), a[1].clone()],
        ),
        "field.cells" => call(
            def,
            "rf_tiled_cells",
            &[
                format!("{s}.uv + {}", a[0]),
                format!("rf_period({})", a[1]),
                a[2].clone(),
                format!("rf_field_seed({s}.seed, {})", seed()),
            ],
        ),
        "noise.cellular" => call(
            def,
            "rf_cellular",
            &[format!("{} * {}", a[0], a[1]), a[2].clone(), seed()],
        ),
        "road.lane_markings" => call(def, "rf_lane_markings", a),
        "road.rut_profile" => call(def, "rf_rut_profile", a),
        "normal.from_height" => call(def, "rf_height_to_normal", a),
        "normal.blend_udn" => call(def, "rf_normal_blend_udn", a),
        "normal.strength" => call(def, "rf_normal_strength", a),
        "texture.sample" => {
            let name = def.text_setting(node, "texture");
            NodeCode {
                expr: format!("textureSample({}, {SAMPLER}, {})", texture_var(&name), a[0]),
                access: vec![
                    ("rgba", String::new()),
                    ("rgb", ".rgb".into()),
                    ("a", ".a".into()),
                ],
                helper: None,
                texture: Some(name),
            }
        }
        "wet.darken_gloss" => call(def, "rf_wet_darken_gloss", a),
        "wet.porous" => call(def, "rf_wet_porous", a),
        "wet.puddle_mask" => call(def, "rf_puddle_mask", a),
        "wet.puddle_surface" => call(def, "rf_puddle_surface", a),
        "water.ambient" => NodeCode {
            expr: format!(
                "rf_water_ambient({s}.world_position, {s}.time, {s}.weather.wind, {})",
                a.join(", ")
            ),
            ..call(def, "rf_water_ambient", a)
        },
        "water.ripples" => NodeCode {
            expr: format!("rf_water_ripples({s}.world_position, {})", a.join(", ")),
            ..call(def, "rf_water_ripples", a)
        },
        "water.waves" => NodeCode {
            expr: format!("rf_water_waves({s}.world_position, {})", a.join(", ")),
            ..call(def, "rf_water_waves", a)
        },
        "wet.fresnel_schlick" => call(def, "rf_fresnel_schlick", a),
        // ---- effects: `surface` is the context's EffectInput
        "particle.attributes" => call(def, "rf_particle_attributes", &[format!("{s}.particle")]),
        "particle.random" => {
            let salt = if def.text_setting(node, "vary") == "step" {
                format!("{s}.step + 1u")
            } else {
                "0x9e3779b9u".to_string()
            };
            NodeCode {
                expr: format!("rf_random4({}, {s}.particle.id, {salt})", seed()),
                access: vec![("value", ".x".into()), ("vector", ".yzw".into())],
                helper: Some("rf_random4"),
                texture: None,
            }
        }
        "effect.delta_time" => single(def, format!("{s}.dt")),
        "particle.event" => fields(
            def,
            format!("{s}.event"),
            &[".position", ".velocity", ".size", ".custom", ".from_event"],
        ),
        "effect.camera" => fields(
            def,
            format!("{s}.camera"),
            &[".position", ".forward", ".right", ".velocity", ".exposure"],
        ),
        "effect.collision" => {
            let cars = def.text_setting(node, "with") != "ground";
            call(def, "rf_collision", &[a[0].clone(), cars.to_string()])
        }
        "force.gravity" => single(
            def,
            format!("{} - vec3<f32>(0.0f, {} * {s}.dt, 0.0f)", a[0], a[1]),
        ),
        "force.drag" => NodeCode {
            helper: Some("rf_drag"),
            ..single(
                def,
                format!("rf_drag({}, {}, {}, {s}.dt)", a[0], a[1], a[2]),
            )
        },
        "rain.terminal_velocity" => call(def, "rf_terminal_velocity", a),
        "rain.drop_diameter" => {
            let flux = def.text_setting(node, "weight") != "number";
            NodeCode {
                helper: Some("rf_rain"),
                ..single(def, format!("rf_drop_diameter({}, {flux})", a.join(", ")))
            }
        }
        "rain.drop_flux" => NodeCode {
            helper: Some("rf_rain"),
            ..single(def, format!("rf_drop_flux({})", a.join(", ")))
        },
        "rain.drop_density" => NodeCode {
            helper: Some("rf_rain"),
            ..single(def, format!("rf_drop_density({})", a.join(", ")))
        },
        "rain.container" => {
            let mut args = a.to_vec();
            args.push(format!("{s}.camera"));
            call(def, "rf_rain_container", &args)
        }
        "rain.drop_radiance" => call(def, "rf_drop_radiance", a),
        "particle.source" => fields(
            def,
            format!("{s}.source"),
            &[
                ".position.xyz",
                ".velocity.xyz",
                ".velocity.w",
                ".direction.xyz",
                ".outward.xyz",
                ".direction.w",
                ".position.w",
                ".water.x",
                ".water.y",
                ".light.rgb",
                ".light.w",
                ".outward.w",
            ],
        ),
        "rain.splash_fraction" => call(def, "rf_splash_fraction", a),
        "rain.extinction" => single(def, "fx.surface.x".into()),
        "spray.water" => call(def, "rf_spray_water", a),
        "light.glow" => {
            let mut args = a.to_vec();
            args.push(format!("{s}.camera.position"));
            call(def, "rf_glow", &args)
        }
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_finite_f32_round_trips_within_range() {
        // a spread of bit patterns over the whole range, and the edges
        let mut bits: Vec<u32> = (0..200_000u32).map(|i| i.wrapping_mul(21_473)).collect();
        bits.extend([
            1,
            0x007f_ffff,
            0x0080_0000,
            0x7f7f_ffff,
            0x7f7f_fffe,
            0x3f80_0000,
        ]);
        for b in bits {
            let x = f32::from_bits(b & 0x7fff_ffff);
            if !x.is_finite() {
                continue;
            }
            let s = decimal(x);
            assert_eq!(s.parse::<f32>(), Ok(x), "{s} for {x:e}");
            assert!(
                s.parse::<f64>().unwrap() <= f32::MAX as f64,
                "{s} is above f32::MAX"
            );
        }
    }

    #[test]
    fn literals_are_valid_wgsl_atoms() {
        assert_eq!(literal(&Value::F32(1.0)), "1.0f");
        assert_eq!(literal(&Value::F32(-0.5)), "(-0.5f)");
        assert_eq!(literal(&Value::F32(-0.0)), "0.0f");
        assert_eq!(literal(&Value::F32(1e-7)), "1e-7f");
        // the shortest decimal of f32::MAX is above it: refused by the spec
        assert_eq!(literal(&Value::F32(f32::MAX)), "3.4028234e38f");
        assert_eq!(literal(&Value::F32(-f32::MAX)), "(-3.4028234e38f)");
        assert_eq!("3.4028234e38".parse::<f32>(), Ok(f32::MAX));
        assert!("3.4028234e38".parse::<f64>().unwrap() <= f32::MAX as f64);
        assert_eq!(literal(&Value::F32(f32::from_bits(1))), "1e-45f");
        assert_eq!(literal(&Value::Vec3([0.5; 3])), "vec3<f32>(0.5f)");
        assert_eq!(
            literal(&Value::Vec2([1.0, -2.0])),
            "vec2<f32>(1.0f, (-2.0f))"
        );
    }

    #[test]
    fn every_library_kind_has_an_implementation() {
        let lib = rainforge_graph::library();
        for def in lib.defs() {
            // a call's code is its function's (the function tests cover it)
            if def.is_output() || def.kind == rainforge_graph::library::FUNCTION_CALL {
                continue;
            }
            let node = Node::new(rainforge_graph::NodeId(1), def.kind);
            let args: Vec<String> = def.inputs.iter().map(|i| literal(&i.default)).collect();
            let code = emit(def, &node, ValueType::Vec3, &args)
                .unwrap_or_else(|| panic!("{} has no implementation", def.kind));
            assert_eq!(code.access.len(), def.outputs.len(), "{}", def.kind);
        }
    }
}
