//! The shape of a node's WGSL: literals, conversions at the edge where a
//! value flows into a port, and the builders the node files under
//! [`crate::nodes`] write their code with.
//!
//! A node becomes one `let` binding whose value is [`NodeCode::expr`]; each
//! of its output ports reads that value through an accessor (`""` for the
//! value itself, `.rgb`, `.roughness`, ...). Arguments arrive already
//! converted to the port's type, as WGSL atoms (names, literals, accessors).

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
pub(crate) const REMAP_HELPERS: [&str; 4] = ["rf_remap", "rf_remap2", "rf_remap3", "rf_remap4"];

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

/// The WGSL variable of the image a `field.image` node reads.
pub(crate) fn image_var(node: u32) -> String {
    format!("rf_image_n{node}")
}

pub(crate) fn single(def: &NodeDef, expr: String) -> NodeCode {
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
pub(crate) fn filter(t: ValueType, helper: &'static str, expr: String) -> NodeCode {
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

pub(crate) fn call(def: &NodeDef, helper: &'static str, args: &[String]) -> NodeCode {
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

pub(crate) fn fields(def: &NodeDef, expr: String, fields: &[&str]) -> NodeCode {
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
}
