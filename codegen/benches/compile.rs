//! Compile time of generated graphs of 10, 100 and 1,000 nodes, split into
//! our passes and naga's parse + validate of the same output.
//!
//! `cargo bench -p rainforge-codegen`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rainforge_graph::{Graph, Link, Node, NodeId, PortRef, Setting, Value};
use std::hint::black_box;

/// A deterministic material graph of `n` nodes that all feed the output:
/// noise, arithmetic, blends, wet-surface and normal nodes over f32 and vec3
/// values, each node reading the one before it and random earlier ones.
pub fn generated_graph(n: usize) -> Graph {
    let mut g = Graph::new();
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let add = |g: &mut Graph, kind: &str| {
        let id = NodeId(g.nodes.len() as u32 + 1);
        g.nodes.push(Node::new(id, kind));
        id
    };
    let uv = add(&mut g, "input.uv");
    let weather = add(&mut g, "input.weather");
    // pools of (node, port) by type
    let mut scalars: Vec<(NodeId, &str)> = vec![(weather, "wetness"), (weather, "water_level")];
    let mut colors: Vec<(NodeId, &str)> = Vec::new();
    let mut last_scalar = (weather, "wetness");
    let mut last_color: Option<(NodeId, &str)> = None;
    let link = |g: &mut Graph, from: (NodeId, &str), to: NodeId, port: &str| {
        g.links.push(Link::new(
            PortRef::new(from.0, from.1),
            PortRef::new(to, port),
        ));
    };
    while g.nodes.len() + 1 < n.max(4) {
        let pick = |pool: &Vec<(NodeId, &'static str)>, r: u64| pool[(r as usize) % pool.len()];
        match next() % 8 {
            0 => {
                let id = add(&mut g, "noise.value");
                g.nodes
                    .last_mut()
                    .unwrap()
                    .inputs
                    .insert("scale".into(), Value::F32(1.0 + (next() % 16) as f32));
                g.nodes
                    .last_mut()
                    .unwrap()
                    .settings
                    .insert("seed".into(), Setting::Int((next() % 1000) as i64));
                link(&mut g, (uv, "uv"), id, "uv");
                scalars.push((id, "value"));
                last_scalar = (id, "value");
            }
            1 | 2 => {
                let kind = ["math.add", "math.mul", "math.max", "math.sub"][(next() % 4) as usize];
                let id = add(&mut g, kind);
                link(&mut g, last_scalar, id, "a");
                link(&mut g, pick(&scalars, next()), id, "b");
                scalars.push((id, "out"));
                last_scalar = (id, "out");
            }
            3 => {
                let id = add(&mut g, "math.smoothstep");
                g.nodes
                    .last_mut()
                    .unwrap()
                    .inputs
                    .insert("edge0".into(), Value::F32(0.2));
                g.nodes
                    .last_mut()
                    .unwrap()
                    .inputs
                    .insert("edge1".into(), Value::F32(0.8));
                link(&mut g, last_scalar, id, "x");
                scalars.push((id, "out"));
                last_scalar = (id, "out");
            }
            4 | 5 => {
                let id = add(&mut g, "math.lerp");
                let node = g.nodes.last_mut().unwrap();
                node.inputs
                    .insert("a".into(), Value::Vec3([0.04, 0.04, 0.045]));
                node.inputs
                    .insert("b".into(), Value::Vec3([0.12, 0.11, 0.1]));
                if let Some(c) = last_color {
                    link(&mut g, c, id, "a");
                }
                link(&mut g, last_scalar, id, "t");
                colors.push((id, "out"));
                last_color = Some((id, "out"));
            }
            6 => {
                let id = add(&mut g, "wet.darken_gloss");
                if let Some(c) = last_color {
                    link(&mut g, c, id, "albedo");
                }
                link(&mut g, pick(&scalars, next()), id, "roughness");
                link(&mut g, (weather, "wetness"), id, "wetness");
                colors.push((id, "albedo"));
                scalars.push((id, "roughness"));
                last_color = Some((id, "albedo"));
            }
            _ => {
                let id = add(&mut g, "math.mul");
                match last_color {
                    Some(c) => link(&mut g, c, id, "a"),
                    None => link(&mut g, last_scalar, id, "a"),
                }
                link(&mut g, last_scalar, id, "b");
                if last_color.is_some() {
                    colors.push((id, "out"));
                    last_color = Some((id, "out"));
                } else {
                    scalars.push((id, "out"));
                    last_scalar = (id, "out");
                }
            }
        }
    }
    let out = add(&mut g, "output.material");
    if let Some(c) = last_color {
        link(&mut g, c, out, "base_color");
    }
    link(&mut g, last_scalar, out, "roughness");
    g
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("compile");
    for n in [10usize, 100, 1000] {
        let graph = generated_graph(n);
        let compiled = rainforge_codegen::compile(&graph).expect("the generated graph compiles");
        let wgsl = compiled.wgsl.clone();
        eprintln!(
            "{n} nodes: {} used, {} values, {} naga expressions, {} lines",
            compiled.stats.nodes,
            compiled.stats.values,
            compiled.stats.naga_expressions,
            compiled.stats.lines
        );
        group.bench_with_input(BenchmarkId::new("full", n), &graph, |b, g| {
            b.iter(|| rainforge_codegen::compile(black_box(g)).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("passes", n), &graph, |b, g| {
            b.iter(|| rainforge_codegen::passes_only(black_box(g)).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("naga_parse_validate", n), &wgsl, |b, w| {
            b.iter(|| rainforge_codegen::validate_wgsl(black_box(w)).unwrap())
        });
    }
    group.finish();

    // naga expressions: generated wet asphalt against a hand-written module
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap();
    let text = std::fs::read_to_string(root.join("examples/wet_asphalt.ron")).unwrap();
    let graph = Graph::from_ron(&text).unwrap();
    let compiled = rainforge_codegen::compile(&graph).unwrap();
    let generated = compiled.stats.naga_expressions;
    // the hand-written material() in place of the generated one, same module
    let hand_fn =
        std::fs::read_to_string(root.join("codegen/benches/wet_asphalt_hand.wgsl")).unwrap();
    let hand = rainforge_codegen::replace_material(&compiled.wgsl, &hand_fn).unwrap();
    let hand = rainforge_codegen::expression_count(&hand, "material").unwrap();
    eprintln!(
        "wet asphalt naga expressions: generated {generated}, hand-written {hand}, ratio {:.3}",
        generated as f64 / hand as f64
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
