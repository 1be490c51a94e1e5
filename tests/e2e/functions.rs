//! Functions: sub-graphs in their own files, called from materials, written
//! once as WGSL functions, refused when they call themselves, and carried
//! into bundles.

use crate::cli::run;
use rainforge_graph::function::{self, FunctionError};
use rainforge_graph::{Graph, History, NodeId};
use std::path::Path;

fn read(path: &Path) -> Graph {
    Graph::from_ron(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// How many times `fn NAME(` of a generated function is defined.
fn definitions(wgsl: &str) -> usize {
    wgsl.lines().filter(|l| l.starts_with("fn fn_")).count()
}

/// The puddle nodes of `examples/puddles.ron` made into a function saved in
/// `dir/functions/`, and the graph that calls it instead, saved in `dir`.
fn puddles_made_into_a_function(dir: &Path) -> (Graph, Graph) {
    let lib = rainforge_graph::library();
    let mut g = read(&crate::root().join("examples/puddles.ron"));
    let nodes: Vec<NodeId> = [8, 9, 11, 12, 13, 14].map(NodeId).to_vec();
    let made = function::make_function(&g, lib, &nodes, "functions/stack.ron", "stack").unwrap();
    std::fs::create_dir_all(dir.join("functions")).unwrap();
    std::fs::write(dir.join("functions/stack.ron"), made.function.to_ron()).unwrap();
    let mut h = History::new();
    h.begin_group();
    for e in made.edits {
        h.apply(&mut g, e).unwrap();
    }
    h.end_group();
    std::fs::write(dir.join("puddles_fn.ron"), g.to_ron()).unwrap();
    (made.function, g)
}

/// A graph or preset file exported to a bundle and rendered at 160x90
/// (driver camera): the frame.
pub fn render_through_a_bundle(src: &Path, dir: &Path, name: &str) -> image::RgbaImage {
    let _ = crate::render::gpu();
    let _gpu = crate::render::lock();
    let bundle = dir.join(format!("bundle_{name}"));
    let r = run(&[
        "export",
        &src.display().to_string(),
        "--out",
        &bundle.display().to_string(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    let out = dir.join(format!("frames_{name}"));
    let r = run(&[
        "render",
        &bundle.display().to_string(),
        "--size",
        "160x90",
        "--out",
        &out.display().to_string(),
    ]);
    assert_eq!(r.code, 0, "{}", r.err);
    image::open(out.join("frame_0000.png")).unwrap().to_rgba8()
}

/// The largest difference of one colour channel between two images.
pub fn worst_difference(a: &image::RgbaImage, b: &image::RgbaImage) -> u8 {
    a.pixels()
        .zip(b.pixels())
        .flat_map(|(a, b)| (0..3).map(move |c| a[c].abs_diff(b[c])))
        .max()
        .unwrap_or(0)
}

#[test]
fn make_function_writes_one_wgsl_function_and_keeps_the_values() {
    let dir = tempfile::tempdir().unwrap();
    let (f, mut g) = puddles_made_into_a_function(dir.path());
    assert_eq!(f.kind, rainforge_graph::document::GraphKind::Function);
    // the calling graph: one call node instead of the six
    let calls: Vec<_> = g
        .nodes
        .iter()
        .filter(|n| n.kind == "function.call")
        .collect();
    assert_eq!(calls.len(), 1);
    assert!(g.node(NodeId(8)).is_none() && g.node(NodeId(14)).is_none());
    // unloaded, the call is an error on its node
    let e = rainforge_codegen::compile(&g).unwrap_err();
    assert!(e.to_string().contains("not loaded"), "{e}");
    function::load(&mut g, dir.path(), Some(&dir.path().join("puddles_fn.ron"))).unwrap();
    let compiled = rainforge_codegen::compile(&g).unwrap();
    assert_eq!(definitions(&compiled.wgsl), 1, "{}", compiled.wgsl);
    let name = function::wgsl_name(&f);
    assert_eq!(
        compiled.wgsl.matches(&format!("= {name}(surface")).count(),
        1
    );
    assert!(
        !compiled.wgsl.contains("rf_puddle_surface(")
            || compiled.wgsl.contains(&format!("fn {name}(")),
        "the puddle code is inside the function"
    );
    // the same values as the original at points of the road (the CPU
    // evaluates the function's nodes in place of the call)
    let lib = rainforge_graph::library();
    let original = read(&crate::root().join("examples/puddles.ron"));
    let inlined = function::inline(&g, lib);
    assert!(!function::has_calls(&inlined));
    let (a0, a1) = (
        rainforge_graph::analyze(&original, lib),
        rainforge_graph::analyze(&inlined, lib),
    );
    assert!(a1.errors.is_empty(), "{:?}", a1.errors);
    let params_of = |g: &Graph| {
        let g = g.clone();
        move |n: &str| g.parameter(n).map(|p| p.default)
    };
    let (p0, p1) = (params_of(&original), params_of(&inlined));
    let tex = rainforge_graph::eval::NoTextures;
    for k in 0..16 {
        let s = rainforge_graph::eval::Surface {
            uv: [0.37 * k as f32, 1.9 * k as f32],
            world_position: [0.37 * k as f32, 0.0, 1.9 * k as f32],
            normal: [0.0, 1.0, 0.0],
            view_dir: [0.0, 0.6, 0.8],
            time: 3.0,
            weather: rainforge_graph::WeatherBlock {
                wetness: 0.9,
                water_level: 0.7,
                ..Default::default()
            },
            ..Default::default()
        };
        let v0 = rainforge_graph::eval::evaluate_point(&original, lib, &a0, &s, &p0, &tex).unwrap();
        let v1 = rainforge_graph::eval::evaluate_point(&inlined, lib, &a1, &s, &p1, &tex).unwrap();
        assert_eq!(v0, v1, "point {k}");
    }
}

#[test]
fn the_example_graph_calls_a_shipped_function_and_renders_as_the_original() {
    let example = crate::root().join("examples/puddles_function.ron");
    let text = std::fs::read_to_string(&example).unwrap();
    assert!(text.contains("functions/puddle_stack.ron"));
    // the shipped functions compile on their own and through the example
    for f in ["puddle_stack", "porous_wet_road"] {
        let r = run(&[
            "compile",
            &crate::root()
                .join(format!("examples/functions/{f}.ron"))
                .display()
                .to_string(),
        ]);
        assert_eq!(r.code, 0, "{f}: {}", r.err);
        assert_eq!(definitions(&r.stdout()), 1, "{f}");
    }
    let r = run(&["compile", &example.display().to_string()]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert_eq!(definitions(&r.stdout()), 1);

    // exported, the bundle carries the function and renders the pixels of
    // the graph it was made from
    let dir = tempfile::tempdir().unwrap();
    let orig = render_through_a_bundle(
        &crate::root().join("examples/puddles.ron"),
        dir.path(),
        "orig",
    );
    let made = render_through_a_bundle(&example, dir.path(), "fn");
    assert!(
        worst_difference(&orig, &made) <= 2,
        "the function renders differently"
    );
    let bundle = dir.path().join("bundle_fn");
    let files: Vec<_> = std::fs::read_dir(bundle.join("functions"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let manifest = std::fs::read_to_string(bundle.join("manifest.ron")).unwrap();
    assert!(manifest.contains(&format!("functions/{}", files[0])));
    // the bundle validates (its functions are read from inside it)
    let r = run(&["validate", &bundle.display().to_string()]);
    assert_eq!(r.code, 0, "{}", r.err);
}

#[test]
fn a_function_called_twice_is_written_once_and_its_edits_reach_the_callers() {
    let dir = tempfile::tempdir().unwrap();
    let fdir = dir.path().join("functions");
    std::fs::create_dir_all(&fdir).unwrap();
    let src = crate::root().join("examples/functions/porous_wet_road.ron");
    std::fs::copy(&src, fdir.join("porous.ron")).unwrap();
    // two calls, one into the base colour, one (unused) beside it
    let graph = |calls: usize| {
        let mut g = Graph::new();
        g.nodes
            .push(rainforge_graph::Node::new(NodeId(1), "output.material"));
        for k in 0..calls {
            g.nodes.push(
                rainforge_graph::Node::new(NodeId(2 + k as u32), "function.call")
                    .with_setting(
                        "path",
                        rainforge_graph::Setting::Text("functions/porous.ron".into()),
                    )
                    .with_input(
                        "paint_roughness",
                        rainforge_graph::Value::F32(0.1 * k as f32),
                    ),
            );
        }
        g.links.push(rainforge_graph::Link::new(
            rainforge_graph::PortRef::new(NodeId(2), "albedo"),
            rainforge_graph::PortRef::new(NodeId(1), "base_color"),
        ));
        if calls > 1 {
            g.links.push(rainforge_graph::Link::new(
                rainforge_graph::PortRef::new(NodeId(3), "roughness"),
                rainforge_graph::PortRef::new(NodeId(1), "roughness"),
            ));
        }
        g
    };
    let path = dir.path().join("g.ron");
    std::fs::write(&path, graph(2).to_ron()).unwrap();
    let r = run(&["compile", &path.display().to_string()]);
    assert_eq!(r.code, 0, "{}", r.err);
    let wgsl = r.stdout();
    assert_eq!(definitions(&wgsl), 1, "{wgsl}");
    let f = read(&src);
    assert_eq!(
        wgsl.matches(&format!("= {}(surface", function::wgsl_name(&f)))
            .count(),
        2
    );

    // an edit of the function (the asphalt's grain) reaches its caller
    let original = std::fs::read_to_string(&src).unwrap();
    let edited = original.replace(r#""scale": F32(6.0)"#, r#""scale": F32(9.5)"#);
    assert_ne!(edited, original);
    std::fs::write(fdir.join("porous.ron"), &edited).unwrap();
    let r2 = run(&["compile", &path.display().to_string()]);
    assert_eq!(r2.code, 0, "{}", r2.err);
    assert_ne!(r2.stdout(), wgsl, "the caller's code follows the function");
    assert!(r2.stdout().contains("9.5f"));

    // renamed, the input a call still sets is refused on the node
    std::fs::write(
        fdir.join("porous.ron"),
        original.replace("paint", "lane_paint"),
    )
    .unwrap();
    let r = run(&["validate", &path.display().to_string()]);
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("paint_roughness") && r.err.contains("#3"),
        "{}",
        r.err
    );
}

#[test]
fn a_function_that_calls_itself_is_refused_naming_the_chain() {
    let dir = tempfile::tempdir().unwrap();
    let call = |id: u32, path: &str| {
        rainforge_graph::Node::new(NodeId(id), "function.call")
            .with_setting("path", rainforge_graph::Setting::Text(path.into()))
    };
    let function = |calls: &str| {
        let mut f = Graph::new();
        f.kind = rainforge_graph::document::GraphKind::Function;
        f.nodes.push(call(1, calls));
        f.nodes.push(
            rainforge_graph::Node::new(NodeId(2), "output.function")
                .with_setting("name", rainforge_graph::Setting::Text("out".into())),
        );
        f
    };
    std::fs::create_dir_all(dir.path().join("f")).unwrap();
    std::fs::write(dir.path().join("f/a.ron"), function("b.ron").to_ron()).unwrap();
    std::fs::write(dir.path().join("f/b.ron"), function("../f/a.ron").to_ron()).unwrap();
    let mut g = Graph::new();
    g.nodes
        .push(rainforge_graph::Node::new(NodeId(1), "output.material"));
    g.nodes.push(call(7, "f/a.ron"));
    let main = dir.path().join("main.ron");
    std::fs::write(&main, g.to_ron()).unwrap();

    let e = function::load(&mut g, dir.path(), Some(&main)).unwrap_err();
    match &e {
        FunctionError::Recursive { node, chain } => {
            assert_eq!(*node, NodeId(7), "named from the calling node");
            assert_eq!(chain.len(), 3, "{chain:?}");
            assert!(
                chain[0].ends_with("f/a.ron") && chain[2].ends_with("f/a.ron"),
                "{chain:?}"
            );
            assert!(chain[1].ends_with("f/b.ron"), "{chain:?}");
        }
        other => panic!("{other}"),
    }
    let r = run(&["validate", &main.display().to_string()]);
    assert_eq!(r.code, 1, "{}", r.err);
    assert!(
        r.err.contains("a function calls itself")
            && r.err.contains("a.ron -> ")
            && r.err.contains("b.ron"),
        "{}",
        r.err
    );
    // a function that calls itself directly, opened on its own
    let own = dir.path().join("f/self.ron");
    std::fs::write(&own, function("self.ron").to_ron()).unwrap();
    let r = run(&["validate", &own.display().to_string()]);
    assert_eq!(r.code, 1);
    assert!(r.err.contains("a function calls itself"), "{}", r.err);

    // a missing file names the node and the path
    std::fs::write(&main, {
        let mut g = Graph::new();
        g.nodes
            .push(rainforge_graph::Node::new(NodeId(1), "output.material"));
        g.nodes.push(call(4, "nowhere.ron"));
        g.to_ron()
    })
    .unwrap();
    let r = run(&["validate", &main.display().to_string()]);
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("node #4") && r.err.contains("nowhere.ron"),
        "{}",
        r.err
    );
}

/// The compiled interface says which water simulations a material samples:
/// a function of a user's named like a simulation's WGSL helper starts
/// none, and the puddles sample both, directly or through a function.
#[test]
fn the_interface_lists_the_simulations_a_material_samples_whatever_its_functions_are_called() {
    let lib = rainforge_graph::library();
    let dir = tempfile::tempdir().unwrap();
    let mut g = read(&crate::root().join("examples/dry_asphalt.ron"));
    // the lane markings' blend, made into a function called like the
    // ripples' helper
    let made = function::make_function(
        &g,
        lib,
        &[NodeId(5)],
        "functions/rf_water_ripples.ron",
        "rf_water_ripples",
    )
    .unwrap();
    std::fs::create_dir_all(dir.path().join("functions")).unwrap();
    std::fs::write(
        dir.path().join("functions/rf_water_ripples.ron"),
        made.function.to_ron(),
    )
    .unwrap();
    let mut h = History::new();
    for e in made.edits {
        h.apply(&mut g, e).unwrap();
    }
    function::load(&mut g, dir.path(), None).unwrap();
    // and a name that names both helpers, in the WGSL's header comment
    g.name = "blends like rf_water_ripples( and rf_water_waves( would".into();
    let c = rainforge_codegen::compile(&g).unwrap();
    assert!(
        c.wgsl.contains("fn fn_rf_water_ripples"),
        "the function keeps its name"
    );
    assert!(c.wgsl.contains("rf_water_ripples(") && c.wgsl.contains("rf_water_waves("));
    assert!(
        c.interface.simulations.is_empty(),
        "{:?}",
        c.interface.simulations
    );
    let both = ["ripples", "puddle_waves"].map(String::from).to_vec();
    for example in ["examples/puddles.ron", "examples/puddles_function.ron"] {
        let path = crate::root().join(example);
        let mut g = read(&path);
        function::load(&mut g, &crate::root().join("examples"), Some(&path)).unwrap();
        assert_eq!(
            rainforge_codegen::compile(&g)
                .unwrap()
                .interface
                .simulations,
            both,
            "{example}"
        );
    }
}
