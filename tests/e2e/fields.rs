//! Field graphs baked to textures: the outputs tile, a bake is reproducible
//! to the byte, another seed gives another image of the same statistics,
//! the GPU computes what the reference evaluator says, 16-bit outputs use
//! their levels, golden WGSL, and bad input refused before anything is
//! written.

use crate::cli::run;
use crate::render::{gpu, lock};
use rainforge_graph::document::Setting;
use rainforge_graph::{Graph, NodeId};
use rainforge_runtime::bake::{self, Baked, Bits};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn field_path(name: &str) -> PathBuf {
    crate::root()
        .join("examples/fields")
        .join(format!("{name}.ron"))
}

fn field(name: &str) -> Graph {
    Graph::from_ron(&std::fs::read_to_string(field_path(name)).unwrap()).unwrap()
}

/// Bakes a field graph on the test adapter.
fn bake_graph(g: &Graph, size: u32, seed: u32, bits: Option<Bits>) -> Vec<Baked> {
    let g = match bits {
        Some(b) => bake::at_bits(g, b),
        None => g.clone(),
    };
    let c = rainforge_codegen::compile(&g).unwrap();
    bake::bake(gpu(), &c.wgsl, &c.interface, size, seed, &BTreeMap::new())
        .unwrap()
        .outputs
}

/// The texel (x, y) of a bake of `size` with `seed`, as the reference
/// evaluator computes the graph's only output there (parameters at their
/// defaults).
fn reference_texel(
    one: &Graph,
    a: &rainforge_graph::Analysis,
    size: u32,
    seed: u32,
    x: u32,
    y: u32,
) -> [f32; 4] {
    let surface = rainforge_graph::eval::Surface {
        uv: [
            (x as f32 + 0.5) / size as f32,
            (y as f32 + 0.5) / size as f32,
        ],
        seed,
        ..Default::default()
    };
    let v = rainforge_graph::eval::evaluate_point(
        one,
        rainforge_graph::library(),
        a,
        &surface,
        &|name| one.parameter(name).map(|p| p.default),
        &rainforge_graph::eval::NoTextures,
    )
    .unwrap();
    rainforge_codegen::field_contract::texel_value(&v[0])
}

/// Whether a filter (a node that reads neighbours) lies upstream of `node`.
fn downstream_of_a_filter(g: &Graph, node: NodeId) -> bool {
    let mut todo = vec![node];
    let mut seen = std::collections::BTreeSet::new();
    while let Some(n) = todo.pop() {
        if !seen.insert(n) {
            continue;
        }
        let kind = g.node(n).map(|x| x.kind.as_str()).unwrap_or("");
        if rainforge_graph::library::neighbour_port(kind).is_some() {
            return true;
        }
        todo.extend(
            g.links
                .iter()
                .filter(|l| l.to.node == n)
                .map(|l| l.from.node),
        );
    }
    false
}

/// A texel's coordinates.
type Texel = (u32, u32);

/// Mean absolute difference of channel `c` between the texels of each pair.
fn mean_step(o: &Baked, c: usize, pairs: &[(Texel, Texel)]) -> f64 {
    pairs
        .iter()
        .map(|&((x0, y0), (x1, y1))| (o.value(x0, y0, c) - o.value(x1, y1, c)).abs() as f64)
        .sum::<f64>()
        / pairs.len() as f64
}

#[test]
fn every_output_of_the_built_in_fields_tiles_seamlessly() {
    let _g = lock();
    for name in ["asphalt", "cobblestones"] {
        let outputs = bake_graph(&field(name), 256, 7, None);
        assert!(!outputs.is_empty());
        for o in &outputs {
            let n = o.size;
            for c in 0..o.channels {
                for vertical in [false, true] {
                    let at = |i: u32, j: u32| if vertical { (j, i) } else { (i, j) };
                    // across the wrap-around edge, and between interior
                    // neighbours along the same axis
                    let wrap: Vec<_> = (0..n).map(|j| (at(n - 1, j), at(0, j))).collect();
                    let inner: Vec<_> = (0..n)
                        .flat_map(|j| (1..n - 2).step_by(7).map(move |i| (i, j)))
                        .map(|(i, j)| (at(i, j), at(i + 1, j)))
                        .collect();
                    let (w, i) = (mean_step(o, c, &wrap), mean_step(o, c, &inner));
                    assert!(
                        w <= 1.5 * i + 2.0 / 255.0,
                        "{name}.{} channel {c} ({}): {w:.5} across the edge, {i:.5} inside",
                        o.name,
                        if vertical { "top/bottom" } else { "left/right" }
                    );
                }
            }
        }
    }
}

#[test]
fn the_gpu_bakes_what_the_reference_evaluator_computes() {
    let _g = lock();
    let g = field("asphalt");
    let (size, seed) = (64u32, 11u32);
    let outputs = bake_graph(&g, size, seed, Some(Bits::Float));
    let lib = rainforge_graph::library();
    for (k, o) in outputs.iter().enumerate() {
        // filters read neighbours, which the evaluator at one point has
        // not (the normal map has its own test)
        let node = g
            .nodes
            .iter()
            .filter(|n| n.kind == "field.output")
            .nth(k)
            .unwrap()
            .id;
        if downstream_of_a_filter(&g, node) {
            continue;
        }
        // the graph with this output alone: the evaluator's result is it
        let mut one = g.clone();
        let keep = one
            .nodes
            .iter()
            .filter(|n| n.kind == "field.output")
            .nth(k)
            .map(|n| n.id)
            .unwrap();
        one.nodes
            .retain(|n| n.kind != "field.output" || n.id == keep);
        one.links
            .retain(|l| one.nodes.iter().any(|n| n.id == l.to.node));
        let a = rainforge_graph::analyze(&one, lib);
        assert!(a.blocking_errors().is_empty(), "{:?}", a.errors);
        for (x, y) in [(0, 0), (5, 9), (31, 17), (63, 63), (40, 2), (12, 50)] {
            let want = reference_texel(&one, &a, size, seed, x, y);
            for (c, want) in want.iter().enumerate().take(o.channels) {
                let got = o.value(x, y, c);
                assert!(
                    (got - want).abs() < 2e-3,
                    "{} at ({x}, {y}) channel {c}: GPU {got}, reference {want}",
                    o.name
                );
            }
        }
    }
}

#[test]
fn a_bake_is_reproducible_and_another_seed_varies_it_with_the_same_statistics() {
    let _g = lock();
    let g = field("asphalt");
    let a = bake_graph(&g, 512, 1, None);
    assert_eq!(a, bake_graph(&g, 512, 1, None), "the same bake twice");
    let b = bake_graph(&g, 512, 2, None);
    let stats = |o: &Baked, c: usize| {
        let n = o.size;
        let v: Vec<f64> = (0..n * n)
            .map(|i| o.value(i % n, i / n, c) as f64)
            .collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        (mean, var.sqrt())
    };
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.name, y.name);
        let n = x.size;
        for c in 0..x.channels {
            let ((m1, s1), (m2, s2)) = (stats(x, c), stats(y, c));
            // another image: texels as far apart as two draws of the
            // pattern (for independent draws, about the spread or more)
            let apart = (0..n * n)
                .map(|i| (x.value(i % n, i / n, c) - y.value(i % n, i / n, c)).abs() as f64)
                .sum::<f64>()
                / (n * n) as f64;
            assert!(
                apart > 0.5 * s1,
                "{} channel {c}: seeds differ by {apart:.4} (spread {s1:.4})",
                x.name
            );
            assert!(
                (m1 - m2).abs() <= 0.05 * m1.abs().max(m2.abs()),
                "{} channel {c}: mean {m1:.4} and {m2:.4}",
                x.name
            );
            assert!(
                (s1 - s2).abs() <= 0.05 * s1.max(s2),
                "{} channel {c}: spread {s1:.4} and {s2:.4}",
                x.name
            );
        }
    }
}

#[test]
fn the_normal_map_follows_the_heights_finite_differences_from_a_later_pass() {
    let _g = lock();
    let g = field("asphalt");
    // the pass plan: the height a filter reads is written before the
    // pass that reads it
    let c = rainforge_codegen::compile(&g).unwrap();
    let f = c.interface.field.as_ref().unwrap();
    let normal = f.outputs.iter().position(|o| o.name == "normal").unwrap();
    let reader = f
        .passes
        .iter()
        .position(|p| p.outputs.contains(&normal))
        .unwrap();
    let k = f.passes[reader].reads[0];
    let writer = f.passes.iter().position(|p| p.writes.contains(&k)).unwrap();
    assert!(writer < reader, "{:?}", f.passes);
    let size = 128u32;
    let outputs = bake_graph(&g, size, 4, Some(Bits::Float));
    let get = |name: &str| outputs.iter().find(|o| o.name == name).unwrap();
    let (h, n) = (get("height"), get("normal"));
    let at = |x: i64, y: i64| {
        let m = size as i64;
        h.value(x.rem_euclid(m) as u32, y.rem_euclid(m) as u32, 0)
    };
    // the node's strength (2), per 1/256 of the field
    let per = 0.5 * size as f32 / 256.0 * 2.0;
    let mut worst = 0.0f32;
    for y in 0..size as i64 {
        for x in 0..size as i64 {
            let (dx, dy) = (at(x + 1, y) - at(x - 1, y), at(x, y + 1) - at(x, y - 1));
            let v = [-dx * per, -dy * per, 1.0];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            for (c, component) in v.iter().enumerate() {
                let want = component / l * 0.5 + 0.5;
                worst = worst.max((n.value(x as u32, y as u32, c) - want).abs());
            }
        }
    }
    assert!(
        worst < 1e-4,
        "the normal map is {worst} away from the height's slopes"
    );
    // and the slopes are there: the grain tilts most texels a little, the
    // cracks some a lot
    let z = |i: u32| n.value(i % size, i / size, 2) * 2.0 - 1.0;
    let tilted = (0..size * size).filter(|&i| z(i) < 0.9995).count();
    let steep = (0..size * size).filter(|&i| z(i) < 0.996).count();
    assert!(
        tilted * 10 > (size * size) as usize && steep > 0,
        "{tilted} texels tilted by 2 degrees or more, {steep} by 5"
    );
}

#[test]
fn a_16_bit_output_uses_more_than_256_levels() {
    let _g = lock();
    let outputs = bake_graph(&field("asphalt"), 128, 0, None);
    let height = outputs.iter().find(|o| o.name == "height").unwrap();
    assert_eq!(height.bits, Bits::Sixteen);
    let levels: std::collections::BTreeSet<u16> = height
        .data
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .collect();
    assert!(levels.len() > 256, "{} levels", levels.len());
}

#[test]
fn the_built_in_fields_match_their_golden_wgsl() {
    for name in ["asphalt", "cobblestones"] {
        let c = rainforge_codegen::compile(&field(name)).unwrap();
        insta::assert_snapshot!(format!("field_{name}"), c.wgsl);
        insta::assert_snapshot!(format!("field_{name}_interface"), c.interface.to_ron());
    }
}

#[test]
fn bake_writes_one_file_per_output_and_its_record() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a/b");
    let file = field_path("asphalt");
    let args = |out: &std::path::Path, seed: &str| {
        vec![
            "bake".to_string(),
            file.to_str().unwrap().into(),
            "--size".into(),
            "64".into(),
            "--seed".into(),
            seed.into(),
            "--set".into(),
            "crack_width=0.1".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ]
    };
    let call = |a: Vec<String>| run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let r = call(args(&out, "5"));
    assert_eq!(r.code, 0, "{}", r.err);
    let names: Vec<String> = crate::cli::files_in(&out)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "albedo.png",
            "bake.json",
            "height.png",
            "normal.png",
            "puddle_map.png",
            "roughness.png"
        ]
    );
    let meta = crate::json_file(&out.join("bake.json"));
    assert_eq!(meta["seed"], 5);
    assert_eq!(meta["size"], 64);
    assert_eq!(meta["graph_hash"].as_str().unwrap().len(), 64);
    assert!((meta["parameters"]["crack_width"][0].as_f64().unwrap() - 0.1).abs() < 1e-6);
    assert!(meta["passes"][0]["gpu_ms"].as_f64().unwrap() >= 0.0);
    let height = image::open(out.join("height.png")).unwrap();
    assert!(matches!(height, image::DynamicImage::ImageLuma16(_)));
    assert_eq!((height.width(), height.height()), (64, 64));
    let albedo = image::open(out.join("albedo.png")).unwrap();
    assert!(matches!(albedo, image::DynamicImage::ImageRgb8(_)));
    // the same bake again: the same bytes; another seed: other bytes
    let again = dir.path().join("again");
    assert_eq!(call(args(&again, "5")).code, 0);
    let other = dir.path().join("other");
    assert_eq!(call(args(&other, "6")).code, 0);
    for f in [
        "albedo.png",
        "height.png",
        "normal.png",
        "roughness.png",
        "puddle_map.png",
    ] {
        let bytes = |d: &std::path::Path| std::fs::read(d.join(f)).unwrap();
        assert_eq!(bytes(&out), bytes(&again), "{f}");
        assert_ne!(bytes(&out), bytes(&other), "{f}");
    }
    // float: OpenEXR
    let exr = dir.path().join("exr");
    let mut a = args(&exr, "5");
    a.extend(["--format".into(), "exr".into()]);
    assert_eq!(call(a).code, 0);
    assert!(exr.join("height.exr").exists() && !exr.join("height.png").exists());
}

#[test]
fn bad_bakes_are_refused_naming_the_flag_or_node_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let file = field_path("asphalt");
    let file = file.to_str().unwrap();
    let material = crate::root().join("examples/wet_asphalt.ron");
    let twice = dir.path().join("twice.ron");
    let mut g = field("asphalt");
    for n in g.nodes.iter_mut().filter(|n| n.kind == "field.output") {
        n.settings
            .insert("name".into(), Setting::Text("same".into()));
    }
    std::fs::write(&twice, g.to_ron()).unwrap();
    let wrong_node = dir.path().join("wrong.ron");
    let mut g = field("asphalt");
    g.nodes
        .push(rainforge_graph::Node::new(NodeId(900), "input.uv"));
    g.links
        .retain(|l| !(l.to.node == NodeId(1) && l.to.port == "warp"));
    g.links.push(rainforge_graph::Link::new(
        rainforge_graph::PortRef::new(NodeId(900), "uv"),
        rainforge_graph::PortRef::new(NodeId(1), "warp"),
    ));
    std::fs::write(&wrong_node, g.to_ron()).unwrap();
    let constant = dir.path().join("constant.ron");
    let mut g = field("asphalt");
    g.links
        .retain(|l| !(l.to.node == NodeId(70) && l.to.port == "height"));
    std::fs::write(&constant, g.to_ron()).unwrap();
    let cases: Vec<(&str, Vec<&str>, u8, &str)> = vec![
        (
            "a size that is not a power of two",
            vec![file, "--size", "300"],
            2,
            "--size",
        ),
        (
            "a size above 8192",
            vec![file, "--size", "16384"],
            2,
            "--size",
        ),
        (
            "an unknown format",
            vec![file, "--format", "bmp"],
            2,
            "--format",
        ),
        (
            "an unknown parameter",
            vec![file, "--set", "nope=1"],
            2,
            "nope",
        ),
        (
            "a value of the wrong type",
            vec![file, "--set", "crack_width=1,2"],
            2,
            "crack_width",
        ),
        (
            "not a number",
            vec![file, "--set", "crack_width=wide"],
            2,
            "crack_width",
        ),
        (
            "a material graph",
            vec![material.to_str().unwrap()],
            1,
            "not a field graph",
        ),
        (
            "two outputs of one name",
            vec![twice.to_str().unwrap()],
            1,
            "\"same\"",
        ),
        (
            "a material node in a field",
            vec![wrong_node.to_str().unwrap()],
            1,
            "#900",
        ),
        (
            "a filter of a constant",
            vec![constant.to_str().unwrap()],
            1,
            "#70",
        ),
    ];
    for (what, args, code, needle) in cases {
        let out = dir.path().join("out");
        let mut argv = vec!["bake"];
        argv.extend(args);
        argv.extend(["--out", out.to_str().unwrap()]);
        let r = run(&argv);
        assert_eq!(r.code, code, "{what}: {}", r.err);
        assert!(r.err.contains(needle), "{what}: {}", r.err);
        assert!(!out.exists(), "{what}: nothing is written");
    }
}

/// A small deterministic generator of test inputs.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
}

#[test]
fn every_field_node_kind_bakes_what_the_reference_evaluator_computes() {
    use rainforge_graph::library::{PortType, SettingKind, Stage};
    use rainforge_graph::{Link, Node, PortRef, ValueType};
    let _g = lock();
    let lib = rainforge_graph::library();
    let mut rng = Rng(5);
    let mut checked = 0;
    for def in lib.defs() {
        // (a field.image reads a file, which the reference evaluator does
        // not: its own test bakes a known picture)
        let generator = def.allowed_in(Stage::Field)
            && !def.allowed_in(Stage::Surface)
            && !def.is_output()
            && def.kind != "field.image"
            && rainforge_graph::library::neighbour_port(def.kind).is_none();
        if !generator {
            continue;
        }
        let generic = def.inputs.iter().any(|i| i.ty == PortType::Generic);
        let types: &[ValueType] = if generic {
            &[ValueType::F32, ValueType::Vec3]
        } else {
            &[ValueType::F32]
        };
        // every option of its choice setting, if it has one
        let choices: Vec<(&str, &str)> = def
            .settings
            .iter()
            .find_map(|s| match s.kind {
                SettingKind::Choice(options) => {
                    Some(options.iter().map(|o| (s.name, *o)).collect())
                }
                _ => None,
            })
            .unwrap_or_else(|| vec![("", "")]);
        for &ty in types {
            for &(setting, option) in &choices {
                let mut g = Graph::new();
                g.kind = rainforge_graph::document::GraphKind::Field;
                let mut n = Node::new(NodeId(1), def.kind);
                for input in &def.inputs {
                    let (lo, hi) = input.range.unwrap_or((0.0, 1.0));
                    let (lo, hi) = if input.name == "warp" {
                        (-1.0, 1.0)
                    } else {
                        (lo, hi)
                    };
                    let t = match input.ty {
                        PortType::Generic => ty,
                        PortType::Fixed(t) => t,
                    };
                    let c: Vec<f32> = (0..t.components()).map(|_| rng.range(lo, hi)).collect();
                    n.inputs.insert(
                        input.name.into(),
                        rainforge_graph::eval::from_components(t, &c),
                    );
                }
                for s in &def.settings {
                    if let SettingKind::Int { min, max } = s.kind {
                        let v = min + ((rng.unit() * 5.0) as i64).min(max - min);
                        n.settings.insert(s.name.into(), Setting::Int(v));
                    }
                }
                if !setting.is_empty() {
                    n.settings
                        .insert(setting.into(), Setting::Text(option.into()));
                }
                g.nodes.push(n);
                for (k, o) in def.outputs.iter().enumerate() {
                    let mut out = Node::new(NodeId(10 + k as u32), "field.output");
                    out.settings
                        .insert("name".into(), Setting::Text(o.name.into()));
                    out.settings
                        .insert("channels".into(), Setting::Text("rgba".into()));
                    out.settings
                        .insert("bits".into(), Setting::Text("float".into()));
                    g.nodes.push(out);
                    g.links.push(Link::new(
                        PortRef::new(NodeId(1), o.name),
                        PortRef::new(NodeId(10 + k as u32), "value"),
                    ));
                }
                let what = format!("{} ({ty}, {setting} {option})", def.kind);
                let size = 32u32;
                let seed = 3;
                let baked = bake_graph(&g, size, seed, None);
                for (k, o) in baked.iter().enumerate() {
                    let mut one = g.clone();
                    one.nodes
                        .retain(|n| n.kind != "field.output" || n.id == NodeId(10 + k as u32));
                    one.links
                        .retain(|l| one.nodes.iter().any(|n| n.id == l.to.node));
                    let a = rainforge_graph::analyze(&one, lib);
                    assert!(a.blocking_errors().is_empty(), "{what}: {:?}", a.errors);
                    let mut misses = 0;
                    for i in 0..size * size {
                        let (x, y) = (i % size, i / size);
                        let want = reference_texel(&one, &a, size, seed, x, y);
                        let bad = (0..4).any(|c| {
                            let (got, w) = (o.value(x, y, c), want[c]);
                            (got - w).abs() > 2e-3 * w.abs().max(1.0)
                        });
                        if bad {
                            misses += 1;
                        }
                    }
                    // a texel exactly on a threshold may fall either way
                    assert!(
                        misses <= 2,
                        "{what}, output {}: {misses} of {} texels differ from the reference",
                        o.name,
                        size * size
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 12, "{checked} variants");
}

#[test]
fn a_blur_is_the_weighted_mean_of_its_input_around_each_texel_wrapping() {
    use rainforge_graph::{Link, Node, PortRef};
    let _g = lock();
    let mut g = Graph::new();
    g.kind = rainforge_graph::document::GraphKind::Field;
    g.nodes.push(Node::new(NodeId(1), "field.noise"));
    let mut blur = Node::new(NodeId(2), "field.blur");
    blur.inputs
        .insert("radius".into(), rainforge_graph::Value::F32(0.05));
    g.nodes.push(blur);
    for (id, name) in [(3, "noise"), (4, "blurred")] {
        let mut o = Node::new(NodeId(id), "field.output");
        o.settings.insert("name".into(), Setting::Text(name.into()));
        g.nodes.push(o);
    }
    let link = |a: (u32, &str), b: (u32, &str)| {
        Link::new(
            PortRef::new(NodeId(a.0), a.1),
            PortRef::new(NodeId(b.0), b.1),
        )
    };
    g.links.push(link((1, "value"), (2, "value")));
    g.links.push(link((1, "value"), (3, "value")));
    g.links.push(link((2, "out"), (4, "value")));
    let size = 64u32;
    let outputs = bake_graph(&g, size, 2, Some(Bits::Float));
    let (noise, blurred) = (&outputs[0], &outputs[1]);
    let spacing = 0.05 * size as f32 / 3.0;
    let m = size as i64;
    let mut worst = 0.0f32;
    for y in 0..m {
        for x in 0..m {
            let (mut sum, mut weight) = (0.0f32, 0.0f32);
            for j in -3i64..=3 {
                for i in -3i64..=3 {
                    let w = (-0.5 * (i * i + j * j) as f32 * (4.0 / 9.0)).exp();
                    let (sx, sy) = (
                        x + (i as f32 * spacing).round() as i64,
                        y + (j as f32 * spacing).round() as i64,
                    );
                    sum += w * noise.value(sx.rem_euclid(m) as u32, sy.rem_euclid(m) as u32, 0);
                    weight += w;
                }
            }
            worst = worst.max((blurred.value(x as u32, y as u32, 0) - sum / weight).abs());
        }
    }
    assert!(
        worst < 1e-4,
        "the blur is {worst} away from the weighted mean"
    );
    // and it smooths: neighbours differ less than in its input
    let step = |o: &Baked| {
        (0..size * size - 1)
            .map(|i| (o.value(i % size, i / size, 0) - o.value((i + 1) % size, i / size, 0)).abs())
            .sum::<f32>()
    };
    assert!(step(blurred) < 0.5 * step(noise));
}

/// A field reference to the built-in asphalt, feeding `albedo`.
fn asphalt_ref(size: u32, seed: u32) -> rainforge_presets::fields::FieldRef {
    rainforge_presets::fields::FieldRef {
        field: "asphalt".into(),
        size,
        seed: Some(seed),
        parameters: BTreeMap::new(),
        textures: [("albedo".to_string(), "albedo".to_string())].into(),
    }
}

#[test]
fn a_field_is_baked_once_then_read_from_memory_or_the_disk_cache_keyed_by_graph_values_size_and_seed()
 {
    use rainforge_runtime::fields::{self, FieldSource, Source};
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let base = std::path::Path::new(".");
    // a size and seed no other test bakes: its key is this test's own
    let src = FieldSource::of(&asphalt_ref(64, 40_013), base, 0).unwrap();
    fields::forget_memory();
    let (baked, r) = fields::textures_in(gpu(), &src, Some(dir.path())).unwrap();
    assert_eq!(r.source, Source::Baked);
    let entry = dir.path().join("fields").join(&src.key);
    assert!(
        entry.join("complete").is_file(),
        "the entry is written whole"
    );
    assert!(entry.join("albedo.png").is_file() && entry.join("height.png").is_file());
    let (again, r) = fields::textures_in(gpu(), &src, Some(dir.path())).unwrap();
    assert_eq!(r.source, Source::Memory);
    assert!(std::sync::Arc::ptr_eq(&baked, &again));
    fields::forget_memory();
    let (disk, r) = fields::textures_in(gpu(), &src, Some(dir.path())).unwrap();
    assert_eq!(r.source, Source::Disk);
    for (name, img) in &baked.outputs {
        assert_eq!(
            img, &disk.outputs[name],
            "{name}: the cache gives back what was baked"
        );
    }
    // 16 bits stay 16 bits through the cache
    assert!(matches!(
        disk.outputs["height"],
        image::DynamicImage::ImageRgba16(_)
    ));
    // another value, size or seed is another entry
    let mut other = asphalt_ref(64, 40_013);
    other
        .parameters
        .insert("crack_width".into(), rainforge_graph::Value::F32(0.2));
    let keys = [
        FieldSource::of(&other, base, 0).unwrap().key,
        FieldSource::of(&asphalt_ref(128, 40_013), base, 0)
            .unwrap()
            .key,
        FieldSource::of(&asphalt_ref(64, 40_014), base, 0)
            .unwrap()
            .key,
    ];
    for k in &keys {
        assert_ne!(k, &src.key);
    }
    let (changed, r) = fields::textures_in(
        gpu(),
        &FieldSource::of(&other, base, 0).unwrap(),
        Some(dir.path()),
    )
    .unwrap();
    assert_eq!(r.source, Source::Baked);
    assert_ne!(changed.outputs["albedo"], baked.outputs["albedo"]);
    // a seed the reference leaves to the preset follows the scene's
    let mut follows = asphalt_ref(64, 0);
    follows.seed = None;
    let s = FieldSource::of(&follows, base, 5).unwrap();
    assert_eq!(s.seed, 5);
    assert_eq!(s.reseeded(6).seed, 6);
    assert_ne!(s.reseeded(6).key, s.key);
    assert_eq!(src.reseeded(6).key, src.key, "a fixed seed stays");
}

/// A field with one colour, `level` of red against green, and a material
/// that shows it and stands water as deep as its red.
fn tint_preset(dir: &std::path::Path, level: f32) -> PathBuf {
    std::fs::write(
        dir.join("tint.ron"),
        r#"(format_version: 1, kind: field, name: "tint",
    parameters: [(name: "level", ty: F32, default: F32(0.5), range: Some((0.0, 1.0)))],
    nodes: [
        (id: 1, kind: "input.parameter", settings: {"name": Text("level")}),
        (id: 2, kind: "math.one_minus"),
        (id: 3, kind: "vector.combine", inputs: {"z": F32(0.05)}),
        (id: 4, kind: "field.output", settings: {"name": Text("colour"), "channels": Text("rgb")}),
    ],
    links: [
        (from: (node: 1, port: "value"), to: (node: 2, port: "x")),
        (from: (node: 1, port: "value"), to: (node: 3, port: "x")),
        (from: (node: 2, port: "out"), to: (node: 3, port: "y")),
        (from: (node: 3, port: "xyz"), to: (node: 4, port: "value")),
    ])"#,
    )
    .unwrap();
    let graph = Graph::from_ron(
        r#"(format_version: 1, name: "tinted",
    nodes: [
        (id: 1, kind: "input.uv"),
        (id: 2, kind: "texture.sample", settings: {"texture": Text("paint")}),
        (id: 3, kind: "vector.split"),
        (id: 4, kind: "output.material", inputs: {"roughness": F32(0.9)}),
    ],
    links: [
        (from: (node: 1, port: "uv"), to: (node: 2, port: "uv")),
        (from: (node: 2, port: "rgb"), to: (node: 4, port: "base_color")),
        (from: (node: 2, port: "rgb"), to: (node: 3, port: "v")),
        (from: (node: 3, port: "x"), to: (node: 4, port: "water_depth")),
    ])"#,
    )
    .unwrap();
    let mut p = rainforge_presets::Preset::new(
        "tinted",
        graph,
        rainforge_presets::weather::Weather::raining(0.0, 0.0),
    );
    assert!(p.fields.is_empty(), "`paint` is no asphalt output");
    p.effects.clear();
    p.fields = vec![rainforge_presets::fields::FieldRef {
        field: "tint.ron".into(),
        size: 16,
        seed: None,
        parameters: [("level".to_string(), rainforge_graph::Value::F32(level))].into(),
        textures: [("paint".to_string(), "colour".to_string())].into(),
    }];
    let path = dir.join(format!("tinted_{level}.ron"));
    std::fs::write(&path, p.to_ron()).unwrap();
    path
}

/// Mean colour of the road in front of the camera (bottom middle).
fn road_colour(png: &std::path::Path) -> [f64; 3] {
    let img = image::open(png).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    let mut sum = [0.0; 3];
    let mut n = 0.0;
    for y in h * 3 / 4..h {
        for x in w * 2 / 5..w * 3 / 5 {
            let p = img.get_pixel(x, y);
            for c in 0..3 {
                sum[c] += p[c] as f64;
            }
            n += 1.0;
        }
    }
    sum.map(|s| s / n)
}

#[test]
fn a_material_samples_a_field_output_the_preset_bakes_and_its_bundle_renders_the_same() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let mut colours = Vec::new();
    for level in [0.9f32, 0.1] {
        let preset = tint_preset(dir.path(), level);
        let out = dir.path().join(format!("r{level}"));
        let r = run(&[
            "render",
            preset.to_str().unwrap(),
            "--size",
            "160x90",
            "--no-effects",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.err);
        assert!(r.err.contains("field \"tint\" (16x16"), "{}", r.err);
        let meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("frame_0000.json")).unwrap())
                .unwrap();
        assert_eq!(meta["fields"][0]["name"], "tint");
        assert_eq!(meta["fields"][0]["size"], 16);
        colours.push(road_colour(&out.join("frame_0000.png")));
        // the water probe reads the baked texture too: water stands as deep
        // as the field's red
        let loaded =
            rainforge_presets::Preset::from_ron(&std::fs::read_to_string(&preset).unwrap())
                .unwrap()
                .preset;
        let m = rainforge_runtime::preset::material_of_preset(&loaded, dir.path()).unwrap();
        let (bound, _) = rainforge_runtime::fields::bind(gpu(), &m).unwrap();
        let probe = bound
            .water
            .as_ref()
            .expect("the material writes water depth");
        let state =
            crate::render::preset_state("dry-asphalt", rainforge_runtime::CameraPreset::Driver);
        let d = probe.depth(&state.surface_at(glam::Vec3::new(1.0, 0.0, 10.0)));
        assert!(
            (d - level).abs() < 0.01,
            "water depth {d} for level {level}"
        );
        let unbound = m
            .water
            .as_ref()
            .unwrap()
            .depth(&state.surface_at(glam::Vec3::new(1.0, 0.0, 10.0)));
        assert_eq!(unbound, 0.0, "before the bind the texture reads black");
    }
    let ([r0, g0, _], [r1, g1, _]) = (colours[0], colours[1]);
    assert!(r0 > g0 + 20.0, "red field, red road: {:?}", colours[0]);
    assert!(g1 > r1 + 20.0, "green field, green road: {:?}", colours[1]);

    // the bundle carries the baked texture and renders without baking
    let preset = tint_preset(dir.path(), 0.9);
    let bundle = dir.path().join("bundle");
    let r = run(&[
        "export",
        preset.to_str().unwrap(),
        "--out",
        bundle.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let manifest = std::fs::read_to_string(bundle.join("manifest.ron")).unwrap();
    for f in [
        "textures/paint.png",
        "fields/tint.ron",
        "fields/tint.bake.json",
    ] {
        assert!(manifest.contains(f), "{f} is in the manifest");
        assert!(bundle.join(f).is_file(), "{f}");
    }
    let bundled = std::fs::read_to_string(bundle.join("preset.ron")).unwrap();
    assert!(
        !bundled.contains("fields:"),
        "the bundle's preset bakes nothing"
    );
    let out = dir.path().join("rb");
    let r = run(&[
        "render",
        bundle.to_str().unwrap(),
        "--size",
        "160x90",
        "--no-effects",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(!r.err.contains("field \""), "nothing baked: {}", r.err);
    let c = road_colour(&out.join("frame_0000.png"));
    for k in 0..3 {
        assert!(
            (c[k] - colours[0][k]).abs() < 2.0,
            "{c:?} vs {:?}",
            colours[0]
        );
    }
}

#[test]
fn bad_field_references_are_refused_naming_the_entry() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(tint_preset(dir.path(), 0.5)).unwrap();
    std::fs::write(
        dir.path().join("mat.ron"),
        r#"(format_version: 1, nodes: [(id: 1, kind: "output.material")])"#,
    )
    .unwrap();
    let cases: [(&str, &str, &str, &str); 5] = [
        (
            "missing output",
            "\"paint\": \"colour\"",
            "\"paint\": \"shade\"",
            "has no output \"shade\"",
        ),
        (
            "size",
            "size: 16",
            "size: 1000",
            "size 1000 is not a power of two",
        ),
        (
            "unknown field",
            "field: \"tint.ron\"",
            "field: \"nowhere.ron\"",
            "nowhere.ron",
        ),
        (
            "parameter",
            "\"level\": F32",
            "\"depth\": F32",
            "parameters.depth",
        ),
        (
            "not a field",
            "field: \"tint.ron\"",
            "field: \"mat.ron\"",
            "is a material graph",
        ),
    ];
    for (what, from, to, needle) in cases {
        assert!(good.contains(from), "{what}: {from}");
        let path = dir
            .path()
            .join(format!("bad_{}.ron", what.replace(' ', "_")));
        std::fs::write(&path, good.replace(from, to)).unwrap();
        let out = dir.path().join(format!("out_{}", what.replace(' ', "_")));
        let r = run(&[
            "render",
            path.to_str().unwrap(),
            "--size",
            "64x36",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 1, "{what}: {}", r.err);
        assert!(
            r.err.contains("fields[0]") && r.err.contains(needle),
            "{what}: {}",
            r.err
        );
        assert!(!out.exists(), "{what}: nothing written");
    }
    // one binding, two sources
    let both = good.replace("textures: {}", "textures: {\"paint\": \"paint.png\"}");
    assert_ne!(both, good);
    let path = dir.path().join("bad_both.ron");
    std::fs::write(&path, both).unwrap();
    let r = run(&[
        "render",
        path.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(
        r.err.contains("fields[0].textures.paint") && r.err.contains("one source"),
        "{}",
        r.err
    );
}

/// A baked float output read bilinearly at texture coordinates, wrapping
/// (as `rf_field_bilinear`).
fn bilinear(o: &Baked, uv: [f32; 2]) -> f32 {
    let n = o.size as f32;
    let p = [
        (uv[0] - uv[0].floor()) * n - 0.5,
        (uv[1] - uv[1].floor()) * n - 0.5,
    ];
    let f = [p[0].floor(), p[1].floor()];
    let w = [p[0] - f[0], p[1] - f[1]];
    let m = o.size as i64;
    let at = |i: i64, j: i64| o.value(i.rem_euclid(m) as u32, j.rem_euclid(m) as u32, 0);
    let (i, j) = (f[0] as i64, f[1] as i64);
    let top = at(i, j) * (1.0 - w[0]) + at(i + 1, j) * w[0];
    let bottom = at(i, j + 1) * (1.0 - w[0]) + at(i + 1, j + 1) * w[0];
    top * (1.0 - w[1]) + bottom * w[1]
}

#[test]
fn every_filter_computes_from_its_baked_input_what_its_definition_says() {
    use rainforge_graph::{Link, Node, PortRef, Value};
    let _g = lock();
    let size = 64u32;
    let m = size as i64;
    let texel =
        move |o: &Baked, x: i64, y: i64| o.value(x.rem_euclid(m) as u32, y.rem_euclid(m) as u32, 0);
    type Reference = Box<dyn Fn(&Baked, i64, i64) -> f32>;
    let uv = move |x: i64, y: i64| {
        [
            (x as f32 + 0.5) / size as f32,
            (y as f32 + 0.5) / size as f32,
        ]
    };
    let cases: Vec<(&str, Vec<(&str, Value)>, Vec<(&str, &str)>, Reference)> = vec![
        (
            "field.transform",
            vec![
                ("tile", Value::F32(2.3)),
                ("offset", Value::Vec2([0.1, 0.25])),
                ("rotation", Value::F32(100.0)),
            ],
            vec![],
            // safe: 2 repeats, a quarter turn
            Box::new(move |o, x, y| {
                let p = uv(x, y);
                let v = [p[0] - 0.5 - 0.1, p[1] - 0.5 - 0.25];
                let r = [v[1], -v[0]];
                bilinear(o, [r[0] * 2.0 + 0.5, r[1] * 2.0 + 0.5])
            }),
        ),
        (
            "field.transform",
            vec![("tile", Value::F32(1.5)), ("rotation", Value::F32(30.0))],
            vec![("mode", "free")],
            Box::new(move |o, x, y| {
                let p = uv(x, y);
                let (c, s) = (30f32.to_radians().cos(), 30f32.to_radians().sin());
                let v = [p[0] - 0.5, p[1] - 0.5];
                let r = [c * v[0] + s * v[1], c * v[1] - s * v[0]];
                bilinear(o, [r[0] * 1.5 + 0.5, r[1] * 1.5 + 0.5])
            }),
        ),
        (
            "field.warp",
            vec![
                ("vector", Value::Vec2([0.6, -0.8])),
                ("intensity", Value::F32(0.1)),
            ],
            vec![],
            Box::new(move |o, x, y| {
                let p = uv(x, y);
                bilinear(o, [p[0] + 0.1 * 0.6, p[1] - 0.1 * 0.8])
            }),
        ),
        (
            "field.directional_blur",
            vec![("angle", Value::F32(30.0)), ("length", Value::F32(0.1))],
            vec![],
            Box::new(move |o, x, y| {
                let p = uv(x, y);
                let d = [
                    30f32.to_radians().cos() * 0.1,
                    30f32.to_radians().sin() * 0.1,
                ];
                (0..9)
                    .map(|k| {
                        let t = k as f32 / 8.0 - 0.5;
                        bilinear(o, [p[0] + d[0] * t, p[1] + d[1] * t])
                    })
                    .sum::<f32>()
                    / 9.0
            }),
        ),
        (
            "field.slope_blur",
            vec![
                ("slope", Value::Vec2([0.3, 0.4])),
                ("intensity", Value::F32(0.2)),
            ],
            vec![],
            Box::new(move |o, x, y| {
                let p = uv(x, y);
                (0..9)
                    .map(|k| {
                        let t = k as f32 / 8.0;
                        bilinear(o, [p[0] + 0.06 * t, p[1] + 0.08 * t])
                    })
                    .sum::<f32>()
                    / 9.0
            }),
        ),
        (
            "field.edge_detect",
            vec![("strength", Value::F32(3.0))],
            vec![],
            Box::new(move |o, x, y| {
                let t = |i: i64, j: i64| texel(o, x + i, y + j);
                let gx =
                    (t(1, -1) + 2.0 * t(1, 0) + t(1, 1)) - (t(-1, -1) + 2.0 * t(-1, 0) + t(-1, 1));
                let gy =
                    (t(-1, 1) + 2.0 * t(0, 1) + t(1, 1)) - (t(-1, -1) + 2.0 * t(0, -1) + t(1, -1));
                ((gx * gx + gy * gy).sqrt() * 0.75).clamp(0.0, 1.0)
            }),
        ),
        (
            "field.morphology",
            vec![("radius", Value::F32(0.05))],
            vec![],
            Box::new(move |o, x, y| morph(o, x, y, 0.05, true)),
        ),
        (
            "field.morphology",
            vec![("radius", Value::F32(0.05))],
            vec![("mode", "erode")],
            Box::new(move |o, x, y| morph(o, x, y, 0.05, false)),
        ),
    ];
    fn morph(o: &Baked, x: i64, y: i64, radius: f32, dilate: bool) -> f32 {
        let m = o.size as i64;
        let spacing = radius * o.size as f32 / 3.0;
        let mut out = o.value(x.rem_euclid(m) as u32, y.rem_euclid(m) as u32, 0);
        for j in -3i64..=3 {
            for i in -3i64..=3 {
                if i * i + j * j > 9 {
                    continue;
                }
                let (sx, sy) = (
                    x + (i as f32 * spacing).round() as i64,
                    y + (j as f32 * spacing).round() as i64,
                );
                let v = o.value(sx.rem_euclid(m) as u32, sy.rem_euclid(m) as u32, 0);
                out = if dilate { out.max(v) } else { out.min(v) };
            }
        }
        out
    }
    let link = |a: (u32, &str), b: (u32, &str)| {
        Link::new(
            PortRef::new(NodeId(a.0), a.1),
            PortRef::new(NodeId(b.0), b.1),
        )
    };
    for (kind, inputs, settings, reference) in &cases {
        let mut g = Graph::new();
        g.kind = rainforge_graph::document::GraphKind::Field;
        let mut noise = Node::new(NodeId(1), "field.noise");
        noise.inputs.insert("scale".into(), Value::F32(6.0));
        g.nodes.push(noise);
        let mut f = Node::new(NodeId(2), *kind);
        for (k, v) in inputs {
            f.inputs.insert((*k).into(), *v);
        }
        for (k, v) in settings {
            f.settings.insert((*k).into(), Setting::Text((*v).into()));
        }
        g.nodes.push(f);
        for (id, name) in [(3, "input"), (4, "filtered")] {
            let mut o = Node::new(NodeId(id), "field.output");
            o.settings.insert("name".into(), Setting::Text(name.into()));
            g.nodes.push(o);
        }
        g.links.push(link((1, "value"), (2, "value")));
        g.links.push(link((1, "value"), (3, "value")));
        g.links.push(link((2, "out"), (4, "value")));
        let outputs = bake_graph(&g, size, 4, Some(Bits::Float));
        let (input, filtered) = (&outputs[0], &outputs[1]);
        let mut worst = 0.0f32;
        for y in 0..m {
            for x in 0..m {
                let want = reference(input, x, y);
                worst = worst.max((filtered.value(x as u32, y as u32, 0) - want).abs());
            }
        }
        assert!(
            worst < 2e-3,
            "{kind} {settings:?}: {worst} from its definition"
        );
        // and it did something
        let moved = (0..size * size)
            .map(|i| {
                (filtered.value(i % size, i / size, 0) - input.value(i % size, i / size, 0)).abs()
            })
            .fold(0.0f32, f32::max);
        assert!(moved > 0.01, "{kind}: the output is its input");
    }
}

#[test]
fn a_distance_is_zero_on_the_mask_and_grows_away_from_it_to_the_radius() {
    use rainforge_graph::{Link, Node, PortRef, Value};
    let _g = lock();
    // a mask: a band of the field (u in [0.25, 0.75) of a ramp)
    let mut g = Graph::new();
    g.kind = rainforge_graph::document::GraphKind::Field;
    let mut ramp = Node::new(NodeId(1), "field.gradient");
    ramp.settings
        .insert("shape".into(), Setting::Text("ramp_u".into()));
    g.nodes.push(ramp);
    let mut d = Node::new(NodeId(2), "field.distance");
    d.inputs.insert("radius".into(), Value::F32(0.125));
    g.nodes.push(d);
    let mut o = Node::new(NodeId(3), "field.output");
    o.settings.insert("name".into(), Setting::Text("d".into()));
    g.nodes.push(o);
    g.links.push(Link::new(
        PortRef::new(NodeId(1), "value"),
        PortRef::new(NodeId(2), "mask"),
    ));
    g.links.push(Link::new(
        PortRef::new(NodeId(2), "distance"),
        PortRef::new(NodeId(3), "value"),
    ));
    let size = 64u32;
    let out = &bake_graph(&g, size, 0, Some(Bits::Float))[0];
    for x in 0..size {
        let u = (x as f32 + 0.5) / size as f32;
        let ramp = 1.0 - 2.0 * (u - 0.5).abs();
        // distance to the band's edge in fields, over the radius
        let want = if ramp >= 0.5 {
            0.0
        } else {
            // the centre of the nearest texel on the mask
            let half = 0.5 / size as f32;
            let nearest = if u < 0.5 { 0.25 + half } else { 0.75 - half };
            ((u - nearest).abs() / 0.125).min(1.0)
        };
        let got = out.value(x, 7, 0);
        // exact to a seventh of the radius
        assert!(
            (got - want).abs() <= 1.0 / 7.0 + 1e-3,
            "u {u}: {got} vs {want}"
        );
        assert_eq!(got, out.value(x, 40, 0), "the same down the field");
    }
}

/// A 16-bit grey image of known texels, 16 x 16: 250 (16 y + x) + 17.
fn known_image(dir: &std::path::Path, name: &str) -> Vec<u16> {
    let values: Vec<u16> = (0..256u16).map(|i| 250 * i + 17).collect();
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(16, 16, values.clone())
        .unwrap()
        .save(dir.join(name))
        .unwrap();
    values
}

/// A field graph of one `field.image` node into a 16-bit grey output.
fn image_graph(file: &str, tiling: &str, inputs: &str) -> Graph {
    Graph::from_ron(&format!(
        r#"(format_version: 1, kind: field, name: "picture", nodes: [
            (id: 1, kind: "field.image", inputs: {{{inputs}}}, settings: {{"file": Text("{file}"), "color_space": Text("linear"), "tiling": Text("{tiling}")}}),
            (id: 2, kind: "field.output", settings: {{"name": Text("height"), "bits": Text("16")}}),
        ], links: [(from: (node: 1, port: "value"), to: (node: 2, port: "value"))])"#
    ))
    .unwrap()
}

/// What the image gives at field texel (x, y) of a bake of `size`, as the
/// node's definition says: the field's coordinates turned, scaled and
/// offset, read bilinearly, beyond the image by `tiling`.
fn image_at(
    v: &[u16],
    x: u32,
    y: u32,
    size: u32,
    [ox, oy, sx, sy, deg]: [f64; 5],
    tiling: &str,
) -> f64 {
    let (u, w) = (
        (x as f64 + 0.5) / size as f64,
        (y as f64 + 0.5) / size as f64,
    );
    let (sin, cos) = deg.to_radians().sin_cos();
    let d = [u - 0.5, w - 0.5];
    let r = [cos * d[0] - sin * d[1], sin * d[0] + cos * d[1]];
    let q = [r[0] * sx + 0.5 + ox, r[1] * sy + 0.5 + oy];
    let p = [q[0] * 16.0 - 0.5, q[1] * 16.0 - 0.5];
    let i = [p[0].floor() as i64, p[1].floor() as i64];
    let f = [p[0] - p[0].floor(), p[1] - p[1].floor()];
    let wrap = |c: i64| -> i64 {
        match tiling {
            "clamp" => c.clamp(0, 15),
            "mirror" => {
                let m = c.rem_euclid(32);
                if m >= 16 { 31 - m } else { m }
            }
            _ => c.rem_euclid(16),
        }
    };
    let t =
        |dx: i64, dy: i64| v[(wrap(i[1] + dy) * 16 + wrap(i[0] + dx)) as usize] as f64 / 65535.0;
    let a = t(0, 0) * (1.0 - f[0]) + t(1, 0) * f[0];
    let b = t(0, 1) * (1.0 - f[0]) + t(1, 1) * f[0];
    a * (1.0 - f[1]) + b * f[1]
}

#[test]
fn a_field_image_bakes_a_16_bit_picture_through_its_tiling_and_transform_exactly() {
    let _g = lock();
    let dir = tempfile::tempdir().unwrap();
    let v = known_image(dir.path(), "known.png");
    let cases: [(&str, &str, [f64; 5], u32); 6] = [
        // the picture texel for texel
        ("repeat", "", [0.0, 0.0, 1.0, 1.0, 0.0], 16),
        // twice across, shifted by a quarter: repeated
        (
            "repeat",
            r#""offset": Vec2((0.25, -0.125)), "scale": Vec2((2.0, 2.0))"#,
            [0.25, -0.125, 2.0, 2.0, 0.0],
            16,
        ),
        // shifted out past its edge: held there
        (
            "clamp",
            r#""offset": Vec2((0.3, 0.6))"#,
            [0.3, 0.6, 1.0, 1.0, 0.0],
            16,
        ),
        // mirrored at each edge
        (
            "mirror",
            r#""offset": Vec2((0.5, 0.0)), "scale": Vec2((3.0, 1.0))"#,
            [0.5, 0.0, 3.0, 1.0, 0.0],
            16,
        ),
        // half as many texels: between them, bilinear
        (
            "repeat",
            r#""scale": Vec2((0.5, 0.5))"#,
            [0.0, 0.0, 0.5, 0.5, 0.0],
            16,
        ),
        // a quarter turn, then a slant
        (
            "repeat",
            r#""rotation": F32(90.0)"#,
            [0.0, 0.0, 1.0, 1.0, 90.0],
            16,
        ),
    ];
    for (tiling, inputs, t, size) in cases {
        let g = image_graph("known.png", tiling, inputs);
        let c = rainforge_codegen::compile(&g).unwrap();
        let images = bake::load_images(&c.interface, dir.path()).unwrap();
        let out = bake::bake_with(
            gpu(),
            &c.wgsl,
            &c.interface,
            size,
            0,
            &BTreeMap::new(),
            &images,
        )
        .unwrap()
        .outputs;
        for y in 0..size {
            for x in 0..size {
                let want = image_at(&v, x, y, size, t, tiling);
                let got = out[0].value(x, y, 0) as f64;
                assert!(
                    (got - want).abs() <= 1.0 / 65535.0,
                    "{tiling} {inputs}: texel ({x}, {y}) is {got}, the picture gives {want}"
                );
            }
        }
    }
    // texel for texel, the picture's own values
    let g = image_graph("known.png", "repeat", "");
    let c = rainforge_codegen::compile(&g).unwrap();
    let images = bake::load_images(&c.interface, dir.path()).unwrap();
    let out = bake::bake_with(
        gpu(),
        &c.wgsl,
        &c.interface,
        16,
        0,
        &BTreeMap::new(),
        &images,
    )
    .unwrap();
    let bytes: Vec<u16> = out.outputs[0]
        .data
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .collect();
    assert_eq!(bytes, v);
}

#[test]
fn bake_names_a_missing_image_and_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("picture.ron");
    let g = image_graph("nowhere.png", "repeat", "");
    std::fs::write(&graph, g.to_ron()).unwrap();
    let r = crate::cli::run(&[
        "bake",
        graph.to_str().unwrap(),
        "--size",
        "16",
        "--out",
        dir.path().join("out").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(
        r.err.contains("nowhere.png") && r.err.contains("cannot read"),
        "{}",
        r.err
    );
    assert!(!dir.path().join("out").exists(), "nothing written");
    // and a path that is no image file is refused by validation, naming the node
    let g = image_graph("notes.txt", "repeat", "");
    let e = rainforge_codegen::compile(&g).unwrap_err().to_string();
    assert!(e.contains("notes.txt") && e.contains("image"), "{e}");
}

#[test]
fn a_preset_on_a_picture_renders_and_its_bundle_carries_the_picture() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("fields")).unwrap();
    for f in ["photo_asphalt.ron", "asphalt_photo.png"] {
        std::fs::copy(
            crate::root().join("examples/fields").join(f),
            d.join("fields").join(f),
        )
        .unwrap();
    }
    let preset = std::fs::read_to_string(crate::root().join("presets/library/wet-asphalt.ron"))
        .unwrap()
        .replace(
            r#"field: "asphalt","#,
            r#"field: "fields/photo_asphalt.ron","#,
        )
        .replace("size: 1024,", "size: 256,");
    assert!(preset.contains("photo_asphalt"));
    let path = d.join("photo.ron");
    std::fs::write(&path, preset).unwrap();
    let r = crate::cli::run(&[
        "render",
        path.to_str().unwrap(),
        "--size",
        "64x36",
        "--no-effects",
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let bundle = d.join("bundle");
    let r = crate::cli::run(&[
        "export",
        path.to_str().unwrap(),
        "--out",
        bundle.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    // the picture beside the field graph, as it was, and in the manifest
    let copied = std::fs::read(bundle.join("fields/asphalt_photo.png")).unwrap();
    assert_eq!(
        copied,
        std::fs::read(d.join("fields/asphalt_photo.png")).unwrap()
    );
    let manifest = std::fs::read_to_string(bundle.join("manifest.ron")).unwrap();
    assert!(manifest.contains("fields/asphalt_photo.png"), "{manifest}");
    // an edited picture bakes again: another cache key
    let src = rainforge_runtime::preset::resolve_source(path.to_str().unwrap()).unwrap();
    let key = src.material.fields[0].key.clone();
    let mut img = image::open(d.join("fields/asphalt_photo.png"))
        .unwrap()
        .to_rgb8();
    img.put_pixel(0, 0, image::Rgb([255, 255, 255]));
    img.save(d.join("fields/asphalt_photo.png")).unwrap();
    let src = rainforge_runtime::preset::resolve_source(path.to_str().unwrap()).unwrap();
    assert_ne!(src.material.fields[0].key, key);
}

#[test]
fn the_example_picture_field_tiles_seamlessly() {
    let _g = lock();
    let g = field("photo_asphalt");
    let c = rainforge_codegen::compile(&g).unwrap();
    let images = bake::load_images(&c.interface, &crate::root().join("examples/fields")).unwrap();
    let out = bake::bake_with(
        gpu(),
        &c.wgsl,
        &c.interface,
        128,
        0,
        &BTreeMap::new(),
        &images,
    )
    .unwrap();
    // the picture (which tiles: scripts/asphalt_photo.py draws it periodic)
    // repeats whole, twice across: the field repeats with it, so that its
    // seams are the picture's own
    for o in out.outputs.iter().filter(|o| o.name != "puddle_map") {
        let n = o.size;
        let mut worst = 0.0f32;
        for y in 0..n {
            for x in 0..n {
                let a = o.value(x, y, 0);
                worst = worst
                    .max((a - o.value((x + n / 2) % n, y, 0)).abs())
                    .max((a - o.value(x, (y + n / 2) % n, 0)).abs());
            }
        }
        assert!(
            worst <= 1.5 / 255.0,
            "{}: a half field apart, texels differ by {worst}",
            o.name
        );
    }
}
