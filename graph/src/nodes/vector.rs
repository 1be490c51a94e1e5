//! Vector operations: dot and cross products, length, splitting and combining.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/vector.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node(
            "vector.dot",
            "Dot product",
            Vector,
            "a . b (for scalars, a * b).",
        )
        .i("a", T, f(0.0), "First vector.")
        .i("b", T, f(0.0), "Second vector.")
        .o("out", OF, "Dot product.")
        .0,
        node(
            "vector.normalize",
            "Normalize",
            Vector,
            "x scaled to unit length (for a scalar, its sign).",
        )
        .i("x", T, vec3(0.0, 0.0, 1.0), "Vector.")
        .o("out", OT, "Unit vector.")
        .0,
        node("vector.length", "Length", Vector, "Euclidean length of x.")
            .i("x", T, f(0.0), "Vector.")
            .o("out", OF, "Length.")
            .0,
        node(
            "vector.split",
            "Split",
            Vector,
            "Splits a vector into its components. Reading a component the input lacks is an error.",
        )
        .i("v", T, Value::Vec4([0.0; 4]), "Vector to split.")
        .o("x", OF, "First component.")
        .o("y", OF, "Second component.")
        .o("z", OF, "Third component.")
        .o("w", OF, "Fourth component.")
        .0,
        node(
            "vector.combine",
            "Combine",
            Vector,
            "Builds vectors from components.",
        )
        .i("x", F, f(0.0), "First component.")
        .i("y", F, f(0.0), "Second component.")
        .i("z", F, f(0.0), "Third component.")
        .i("w", F, f(0.0), "Fourth component.")
        .o("xy", OV2, "(x, y).")
        .o("xyz", OV3, "(x, y, z).")
        .o("xyzw", OV4, "(x, y, z, w).")
        .0,
        node(
            "vector.cross",
            "Cross product",
            Vector,
            "a x b: the vector at right angles to both (right-handed), of length |a| |b| sin of the angle between them.",
        )
        .i("a", V3, vec3(1.0, 0.0, 0.0), "First vector.")
        .i("b", V3, vec3(0.0, 1.0, 0.0), "Second vector.")
        .o("out", OV3, "Cross product.")
        .0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "vector.dot" => |a| vec![f(dot(a.c(0), a.c(1)))],
        "vector.normalize" => |a| {
            if a.t == ValueType::F32 {
                vec![f(sign(a.f(0)))]
            } else {
                let l = length(a.c(0));
                vec![a.map(&[0], |x| x[0] / l)]
            }
        },
        "vector.length" => |a| vec![f(length(a.c(0)))],
        "vector.split" => |a| {
            let c = a.c(0);
            (0..4)
                .map(|i| {
                    f(if c.len() == 1 {
                        c[0]
                    } else {
                        c.get(i).copied().unwrap_or(0.0)
                    })
                })
                .collect()
        },
        "vector.combine" => |a| {
            let c = [a.f(0), a.f(1), a.f(2), a.f(3)];
            vec![v2([c[0], c[1]]), v3([c[0], c[1], c[2]]), Value::Vec4(c)]
        },
        "vector.cross" => |a| {
            let (x, y) = (a.v3(0), a.v3(1));
            vec![v3([
                x[1] * y[2] - x[2] * y[1],
                x[2] * y[0] - x[0] * y[2],
                x[0] * y[1] - x[1] * y[0],
            ])]
        },
        _ => return None,
    };
    Some(e)
}

#[cfg(test)]
mod tests {
    use crate::types::Value;
    use crate::{Node, NodeId, library};

    fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        let def = library().get("vector.cross").expect("defined");
        let mut node = Node::new(NodeId(1), "vector.cross");
        node.inputs.insert("a".into(), Value::Vec3(a));
        node.inputs.insert("b".into(), Value::Vec3(b));
        let inputs = [Value::Vec3(a), Value::Vec3(b)];
        let zero = [Value::Vec3([0.0; 3]); 2];
        let out = (def.eval)(&crate::definition::Args {
            def,
            node: &node,
            t: crate::ValueType::Vec3,
            inputs: &inputs,
            ddx: &zero,
            ddy: &zero,
            surface: &Default::default(),
            parameters: &|_| None,
            textures: &crate::definition::NoTextures,
        });
        match out[..] {
            [Value::Vec3(c)] => c,
            _ => panic!("{out:?}"),
        }
    }

    #[test]
    fn cross_is_right_handed_and_anticommutative() {
        assert_eq!(cross([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
        assert_eq!(cross([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]), [1.0, 0.0, 0.0]);
        assert_eq!(cross([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]);
        let (a, b) = ([1.0, 2.0, 3.0], [-4.0, 0.5, 2.0]);
        let (ab, ba) = (cross(a, b), cross(b, a));
        assert_eq!(ab, [2.5, -14.0, 8.5]);
        assert_eq!(ba, [-2.5, 14.0, -8.5]);
        // at right angles to both
        let dot = |x: [f32; 3], y: [f32; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
        assert_eq!(dot(ab, a), 0.0);
        assert_eq!(dot(ab, b), 0.0);
    }
}
