//! The reference evaluator: what a whole graph computes, on the CPU, in
//! f32, node by node in the analysed order through each kind's evaluation
//! (its category's file under [`crate::nodes`], written to follow the WGSL
//! the code generator emits for it: the same formulas, the same order of
//! operations, the same hashes).
//!
//! The evaluator is the specification the GPU code is tested against (a
//! differential test runs every kind's generated WGSL over random inputs
//! and compares), and what previews and bakes can fall back on where there
//! is no GPU.
//!
//! Screen-space derivatives (`dpdx`, `dpdy`, `fwidth`) are those of a 2x2
//! pixel quad, as a GPU computes them: [`evaluate_quad`] evaluates a whole
//! graph at the four pixels of a quad and gives every node the fine
//! differences of its inputs.

use crate::analysis::Analysis;
use crate::document::{Graph, NodeId};
use crate::library::{Library, PortType};
use crate::types::{Value, ValueType};
use std::collections::HashMap;

pub use crate::builtins::*;
pub use crate::definition::{
    Args, AssetSurface, EffectPoint, EvalFn, NoTextures, Surface, Texels, Textures, from_components,
};
pub use crate::nodes::{
    KERB_AND_PAVEMENT, KERB_HEIGHT, ROAD_HALF_WIDTH, cellular, fbm, gradient_noise, ground_height,
    random4, value_noise,
};

// ---------------------------------------------------------------------------
// Whole graphs.

/// Evaluation of a graph that cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    #[error("the graph does not type-check; analyse it first")]
    NotAnalysed,
}

/// How screen-space derivatives are taken over a 2x2 quad. WGSL's `dpdx`
/// and `dpdy` may be either; an adapter picks one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Derivatives {
    /// Per row (x) and per column (y) of the quad.
    Fine,
    /// One difference per quad, from its top row and left column.
    Coarse,
}

/// The value of every output port of every node the output uses, at the
/// four pixels of a 2x2 quad (order: (0,0), (1,0), (0,1), (1,1)).
pub type QuadValues = HashMap<(NodeId, &'static str), [Value; 4]>;

/// Evaluates the nodes the material output uses at the four pixels of a
/// quad, giving derivative nodes the fine differences across the quad.
/// Returns the material output's inputs (in definition order) per pixel,
/// and every port's values.
pub fn evaluate_quad(
    graph: &Graph,
    lib: &Library,
    analysis: &Analysis,
    quad: &[Surface; 4],
    parameters: &dyn Fn(&str) -> Option<Value>,
    textures: &dyn Textures,
    derivatives: Derivatives,
) -> Result<([Vec<Value>; 4], QuadValues), EvalError> {
    let mut incoming: HashMap<(NodeId, &str), (NodeId, &str)> = HashMap::new();
    for l in &graph.links {
        incoming.insert(
            (l.to.node, l.to.port.as_str()),
            (l.from.node, l.from.port.as_str()),
        );
    }
    let mut values: QuadValues = HashMap::new();
    let mut result: [Vec<Value>; 4] = Default::default();
    for &id in &analysis.order {
        let node = graph.node(id).ok_or(EvalError::NotAnalysed)?;
        let def = lib.get(&node.kind).ok_or(EvalError::NotAnalysed)?;
        let t = *analysis.generic.get(&id).ok_or(EvalError::NotAnalysed)?;
        // inputs per pixel, converted to their port types
        let mut ins: [Vec<Value>; 4] = Default::default();
        for input in &def.inputs {
            let to = match input.ty {
                PortType::Fixed(t) => t,
                PortType::Generic => t,
            };
            let px: [Value; 4] = match incoming.get(&(id, input.name)) {
                Some(&(from, port)) => {
                    let def_from = lib.get(&graph.node(from).ok_or(EvalError::NotAnalysed)?.kind);
                    let port = def_from
                        .and_then(|d| d.output(port))
                        .ok_or(EvalError::NotAnalysed)?
                        .name;
                    values
                        .get(&(from, port))
                        .ok_or(EvalError::NotAnalysed)?
                        .map(|v| convert(v, to))
                }
                None => {
                    let v = node.inputs.get(input.name).unwrap_or(&input.default);
                    [convert(*v, to); 4]
                }
            };
            for (p, v) in px.iter().enumerate() {
                ins[p].push(*v);
            }
        }
        for p in 0..4 {
            let (ddx, ddy) = quad_derivatives(&ins, p, derivatives);
            let args = Args {
                def,
                node,
                t,
                inputs: &ins[p],
                ddx: &ddx,
                ddy: &ddy,
                surface: &quad[p],
                parameters,
                textures,
            };
            let out = (def.eval)(&args);
            if def.is_output() {
                result[p] = out;
                continue;
            }
            for (o, v) in def.outputs.iter().zip(out) {
                values.entry((id, o.name)).or_insert([Value::F32(0.0); 4])[p] = v;
            }
        }
    }
    Ok((result, values))
}

/// The derivatives at pixel `p` (0..4) of a quad of per-pixel values.
pub fn quad_derivatives(
    values: &[Vec<Value>; 4],
    p: usize,
    derivatives: Derivatives,
) -> (Vec<Value>, Vec<Value>) {
    let (row, col) = match derivatives {
        Derivatives::Fine => (p / 2, p % 2),
        Derivatives::Coarse => (0, 0),
    };
    let n = values[p].len();
    let diff = |a: usize, b: usize, i: usize| sub(values[a][i], values[b][i]);
    let ddx = (0..n).map(|i| diff(row * 2 + 1, row * 2, i)).collect();
    let ddy = (0..n).map(|i| diff(2 + col, col, i)).collect();
    (ddx, ddy)
}

/// Evaluates the graph at one point, where every derivative is zero.
pub fn evaluate_point(
    graph: &Graph,
    lib: &Library,
    analysis: &Analysis,
    surface: &Surface,
    parameters: &dyn Fn(&str) -> Option<Value>,
    textures: &dyn Textures,
) -> Result<Vec<Value>, EvalError> {
    let quad = [*surface; 4];
    let ([first, ..], _) = evaluate_quad(
        graph,
        lib,
        analysis,
        &quad,
        parameters,
        textures,
        Derivatives::Fine,
    )?;
    Ok(first)
}

/// A value converted for a port (splat or truncate); values that do not
/// convert are returned as they are (analysis refuses them first).
pub fn convert(v: Value, to: ValueType) -> Value {
    v.convert(to).unwrap_or(v)
}

fn sub(a: Value, b: Value) -> Value {
    let (x, y) = (a.components(), b.components());
    let c: Vec<f32> = x.iter().zip(y).map(|(p, q)| p - q).collect();
    from_components(a.ty(), &c)
}

/// Whether `a` and `b` agree within `abs + rel * |b|` per component (NaN
/// agrees with NaN, infinities of one sign with each other).
pub fn close(a: Value, b: Value, abs: f32, rel: f32) -> bool {
    a.ty() == b.ty()
        && a.components().iter().zip(b.components()).all(|(x, y)| {
            (x.is_nan() && y.is_nan())
                || x == y
                || (x.is_finite() && y.is_finite() && (x - y).abs() <= abs + rel * y.abs())
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_follow_the_spec() {
        assert_eq!(step(0.5, 0.5), 1.0);
        assert_eq!(step(0.5, 0.4), 0.0);
        assert_eq!(smoothstep(0.0, 1.0, 0.5), 0.5);
        assert_eq!(mix(2.0, 4.0, 0.25), 2.5);
        assert_eq!(fract(-0.25), 0.75);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(safe_normalize([0.0; 3]), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn pcg_hash_matches_known_values() {
        // PCG-RXS-M-XS 32: hash(0) and hash(1) as the WGSL helper computes them
        assert_eq!(hash_u32(0), 129708002);
        assert_eq!(hash_u32(1), 2831084092);
    }

    #[test]
    fn noise_stays_in_range_and_is_continuous() {
        for i in 0..200 {
            let p = [i as f32 * 0.173 - 17.0, i as f32 * 0.091 + 3.0];
            for n in [value_noise(p, 7), gradient_noise(p, 7)] {
                assert!((0.0..=1.0).contains(&n), "{n} at {p:?}");
            }
            let q = [p[0] + 1e-3, p[1]];
            assert!((value_noise(p, 7) - value_noise(q, 7)).abs() < 0.01);
            let (d, c) = cellular(p, 1.0, 3);
            assert!((0.0..1.5).contains(&d) && (0.0..=1.0).contains(&c));
        }
    }

    #[test]
    fn texels_sample_bilinear_with_repeat() {
        let t = Texels {
            width: 2,
            height: 1,
            data: vec![[0.0; 4], [1.0; 4]],
        };
        assert_eq!(t.sample([0.25, 0.5])[0], 0.0);
        assert_eq!(t.sample([0.75, 0.5])[0], 1.0);
        assert_eq!(t.sample([0.5, 0.5])[0], 0.5);
        // wraps: half-way between the last texel and the first
        assert_eq!(t.sample([1.0, 0.5])[0], 0.5);
    }
}
