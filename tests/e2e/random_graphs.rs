//! Random graphs: random kinds, random links (ill-typed and cyclic ones
//! included), random literals (the edges of the f32 range, subnormals,
//! negative zero and values just past each port's range among them) and
//! settings, names and docs in any Unicode, now and then an unknown format
//! version. Compilation must never panic; every success must pass naga
//! validation on its own and the specification's rules naga does not check
//! (`conformance::spec_problems`), and compile again to the same bytes after
//! a save and reload; every failure must name at least one node (or the
//! format version).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rainforge_graph::{
    Graph, Link, Node, NodeId, Parameter, PortRef, Setting, Value, ValueType, library,
};
use std::sync::atomic::{AtomicUsize, Ordering};

/// What a random graph is made of, as plain numbers proptest can shrink.
#[derive(Debug, Clone)]
pub(crate) struct Recipe {
    kinds: Vec<usize>,
    /// For each input slot of each node: (connect?, source node pick, source port pick)
    wiring: Vec<(u8, usize, usize)>,
    literals: Vec<(u8, f32, f32)>,
    settings: Vec<(u8, i64)>,
    ids: Vec<u32>,
    params: Vec<u8>,
    second_output: bool,
    /// Picks of edge values for literals.
    edges: Vec<u8>,
    /// Pieces of the graph name and of parameter docs.
    text: Vec<u8>,
    pub(crate) format: u8,
    /// An effect graph (its four contexts as outputs) instead of a material.
    pub(crate) effect: bool,
}

/// Literal values at the edges of f32.
const EXTREMES: [f32; 9] = [
    f32::MAX,
    -f32::MAX,
    f32::MIN_POSITIVE,
    1e-45,
    -1e-45,
    -0.0,
    1e30,
    -1e30,
    16_777_217.0,
];

/// Text that breaks naive comment writers: every WGSL line break, NUL,
/// bidirectional controls, emoji, other scripts, comment delimiters.
const PIECES: [&str; 16] = [
    "wet road", "\u{2028}", "\0", "\u{202E}", "\u{200F}", "🌧️", "\u{85}", "*/", "/*", "\n", "\r",
    "\u{b}", "\u{c}", "\u{2029}", "مطر", "\"",
];

pub(crate) fn recipe() -> impl Strategy<Value = Recipe> {
    let kinds = library().defs().iter().filter(|d| !d.is_output()).count();
    (1usize..14).prop_flat_map(move |n| {
        (
            proptest::collection::vec(0..kinds, n),
            proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 8 * (n + 1)),
            proptest::collection::vec((any::<u8>(), -4.0f32..4.0, -4.0f32..4.0), 8 * (n + 1)),
            proptest::collection::vec((any::<u8>(), -2i64..20), 4 * (n + 1)),
            Just((1..=(n as u32 + 1)).collect::<Vec<u32>>()).prop_shuffle(),
            proptest::collection::vec(any::<u8>(), 0..3),
            proptest::bool::weighted(0.03),
            proptest::collection::vec(any::<u8>(), 8),
            proptest::collection::vec(any::<u8>(), 0..6),
            (any::<u8>(), proptest::bool::weighted(0.35)),
        )
            .prop_map(
                |(
                    kinds,
                    wiring,
                    literals,
                    settings,
                    ids,
                    params,
                    second_output,
                    edges,
                    text,
                    (format, effect),
                )| {
                    Recipe {
                        kinds,
                        wiring,
                        literals,
                        settings,
                        ids: ids.into_iter().map(|i| i * 7 + 3).collect(),
                        params,
                        second_output,
                        edges,
                        text,
                        format,
                        effect,
                    }
                },
            )
    })
}

const TYPES: [ValueType; 4] = ValueType::ALL;

fn value(ty: ValueType, a: f32, b: f32) -> Value {
    match ty {
        ValueType::F32 => Value::F32(a),
        ValueType::Vec2 => Value::Vec2([a, b]),
        ValueType::Vec3 => Value::Vec3([a, b, a * b]),
        ValueType::Vec4 => Value::Vec4([a, b, b, a]),
    }
}

pub(crate) fn build(r: &Recipe) -> Graph {
    let lib = library();
    let kind = if r.effect {
        rainforge_graph::document::GraphKind::Effect
    } else {
        rainforge_graph::document::GraphKind::Material
    };
    // the nodes a graph of the kind may hold (now and then one it may not)
    let defs: Vec<_> = lib
        .defs()
        .iter()
        .filter(|d| !d.is_output() && (d.allowed_in_kind(kind) || r.format == 7))
        .collect();
    let mut g = Graph::new();
    g.kind = kind;
    let text = |skip: usize| -> String {
        r.text
            .iter()
            .skip(skip)
            .map(|&t| PIECES[t as usize % PIECES.len()])
            .collect()
    };
    g.name = text(0);
    // mostly the current format version, now and then one this build does not read
    g.format_version = match r.format {
        0..=3 => [0, 2, 99, u32::MAX][r.format as usize],
        _ => rainforge_graph::FORMAT_VERSION,
    };
    for (i, p) in r.params.iter().enumerate() {
        let ty = TYPES[(*p % 4) as usize];
        g.parameters.push(Parameter {
            name: format!("p{i}"),
            ty,
            default: value(ty, 0.5, 0.25),
            range: None,
            doc: text(i + 1),
        });
    }
    // nodes: the random ones, then the output (and rarely a second one)
    let mut kinds: Vec<&'static rainforge_graph::NodeDef> =
        r.kinds.iter().map(|&k| defs[k % defs.len()]).collect();
    let outputs: Vec<&str> = if r.effect {
        rainforge_graph::library::EFFECT_CONTEXTS
            .iter()
            .map(|c| c.1)
            .collect()
    } else {
        vec![rainforge_graph::MATERIAL_OUTPUT]
    };
    for o in &outputs {
        kinds.push(lib.get(o).unwrap());
    }
    if r.second_output {
        kinds.insert(0, lib.get(outputs[0]).unwrap());
    }
    let ids: Vec<NodeId> = (0..kinds.len())
        .map(|i| NodeId(*r.ids.get(i).unwrap_or(&(1000 + i as u32))))
        .collect();
    let mut wiring = r.wiring.iter().cycle();
    let mut literals = r.literals.iter().cycle();
    let mut settings = r.settings.iter().cycle();
    let mut edges = r.edges.iter().cycle();
    for (i, def) in kinds.iter().enumerate() {
        let mut node = Node::new(ids[i], def.kind);
        for input in &def.inputs {
            let &(mode, src, port) = wiring.next().unwrap();
            // mostly from earlier nodes (a DAG), sometimes from anywhere
            // (cycles), sometimes left as a literal
            let connect = mode % 8 < 5 && i > 0;
            if connect {
                let from = if mode % 16 == 0 {
                    src % kinds.len()
                } else {
                    src % i
                };
                let outs = &kinds[from].outputs;
                if !outs.is_empty() && from != i {
                    // usually a port whose type fits, if the source has one
                    use rainforge_graph::library::{OutputType, PortType};
                    let fits = |o: &&rainforge_graph::library::OutputDef| match (o.ty, input.ty) {
                        (OutputType::Fixed(a), PortType::Fixed(b)) => a.converts_to(b),
                        _ => true,
                    };
                    let fitting: Vec<_> = outs.iter().filter(fits).collect();
                    let out = if mode % 4 != 0 && !fitting.is_empty() {
                        fitting[port % fitting.len()]
                    } else {
                        &outs[port % outs.len()]
                    };
                    g.links.push(Link::new(
                        PortRef::new(ids[from], out.name),
                        PortRef::new(ids[i], input.name),
                    ));
                    continue;
                }
            }
            let &(lmode, a, b) = literals.next().unwrap();
            // now and then an edge of f32, or a value just past (or at) an
            // edge of the port's range
            let e = *edges.next().unwrap();
            let (a, b) = match (e % 8, input.range) {
                (0, _) => (EXTREMES[(e / 8) as usize % EXTREMES.len()], b),
                (1, Some((lo, hi))) => {
                    let past = |x: f32, up: bool| {
                        let bits = x.to_bits() as i64 + if (x >= 0.0) == up { 1 } else { -1 };
                        f32::from_bits(bits.max(0) as u32)
                    };
                    let pick = [lo, hi, past(lo, false), past(hi, true)];
                    (pick[(e / 8) as usize % 4], pick[(e / 32) as usize % 4])
                }
                _ => (a, b),
            };
            if lmode % 3 == 0 {
                // mostly a type the port takes; now and then any type
                let any = TYPES[(lmode / 3 % 4) as usize];
                let ty = match input.ty {
                    rainforge_graph::library::PortType::Fixed(t) if lmode % 24 != 0 => t,
                    _ => any,
                };
                node.inputs.insert(input.name.to_string(), value(ty, a, b));
            }
        }
        for s in &def.settings {
            let &(smode, v) = settings.next().unwrap();
            let setting = match s.name {
                "seed" => Setting::Int(v.abs() * 7919),
                "octaves" => Setting::Int(v),
                "name" => Setting::Text(format!("p{}", v.rem_euclid(4))),
                "texture" => Setting::Text(
                    ["albedo", "height", "roughness"][v.rem_euclid(3) as usize].into(),
                ),
                "basis" => Setting::Text(if v % 2 == 0 { "value" } else { "gradient" }.into()),
                "vary" => Setting::Text(if v % 2 == 0 { "particle" } else { "step" }.into()),
                "weight" => Setting::Text(if v % 2 == 0 { "number" } else { "flux" }.into()),
                "capacity" => Setting::Int(v * 977),
                _ => continue,
            };
            if smode % 2 == 0 {
                node.settings.insert(s.name.to_string(), setting);
            }
        }
        g.nodes.push(node);
    }
    g
}

static OK: AtomicUsize = AtomicUsize::new(0);
static FAILED: AtomicUsize = AtomicUsize::new(0);
static REASONS: std::sync::Mutex<std::collections::BTreeMap<String, usize>> =
    std::sync::Mutex::new(std::collections::BTreeMap::new());

#[test]
fn ten_thousand_random_graphs() {
    let cases = std::env::var("RAINFORGE_RANDOM_GRAPHS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let result = runner.run(&recipe(), |r| {
        let g = build(&r);
        match rainforge_codegen::compile(&g) {
            Ok(c) => {
                let n = OK.fetch_add(1, Ordering::Relaxed);
                if let Err(e) = rainforge_codegen::validate_wgsl(&c.wgsl) {
                    return Err(TestCaseError::fail(format!(
                        "compiled WGSL does not validate:\n{e}\n{}",
                        c.wgsl
                    )));
                }
                let problems = crate::conformance::spec_problems(&c.wgsl);
                if !problems.is_empty() {
                    return Err(TestCaseError::fail(format!(
                        "a conforming compiler would refuse: {problems:?}\n{}\n{}",
                        g.to_ron(),
                        c.wgsl
                    )));
                }
                // saved and reloaded, the graph compiles to the same bytes
                if n.is_multiple_of(4) {
                    let again = Graph::from_ron(&g.to_ron())
                        .map_err(|e| TestCaseError::fail(format!("reload: {e}\n{}", g.to_ron())))?;
                    let c2 = rainforge_codegen::compile(&again)
                        .map_err(|e| TestCaseError::fail(format!("reloaded graph refused: {e}")))?;
                    if c2.wgsl != c.wgsl {
                        return Err(TestCaseError::fail(format!(
                            "reloaded graph compiles differently\n{}",
                            g.to_ron()
                        )));
                    }
                }
            }
            Err(e) => {
                FAILED.fetch_add(1, Ordering::Relaxed);
                let reason = match &e {
                    rainforge_codegen::CompileError::Graph(errs) => format!("{:?}", errs[0])
                        .split([' ', '{'])
                        .next()
                        .unwrap()
                        .to_string(),
                    other => format!("{other}").chars().take(40).collect(),
                };
                if std::env::var("RAINFORGE_SHOW").is_ok_and(|v| reason.starts_with(&v)) {
                    eprintln!("{e}\n{}", g.to_ron());
                }
                *REASONS.lock().unwrap().entry(reason).or_insert(0) += 1;
                let format = matches!(&e, rainforge_codegen::CompileError::Graph(errs)
                    if errs.iter().any(|e| matches!(e, rainforge_graph::GraphError::UnsupportedFormat { .. })));
                if e.nodes().is_empty() && !format {
                    return Err(TestCaseError::fail(format!(
                        "error names no node: {e:?}\n{}",
                        g.to_ron()
                    )));
                }
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let mut reasons: Vec<_> = REASONS
        .lock()
        .unwrap()
        .iter()
        .map(|(k, v)| (*v, k.clone()))
        .collect();
    reasons.sort();
    eprintln!("refusals by kind: {reasons:?}");
    let (ok, failed) = (OK.load(Ordering::Relaxed), FAILED.load(Ordering::Relaxed));
    eprintln!("random graphs: {ok} compiled, {failed} refused");
    assert_eq!(ok + failed, cases as usize);
    // the generator must exercise both paths, or the test proves little
    assert!(
        ok * 10 >= cases as usize,
        "only {ok} of {cases} random graphs compiled"
    );
    assert!(
        failed * 10 >= cases as usize,
        "only {failed} of {cases} random graphs were refused"
    );
}
