//! End-to-end tests across the crates. One test binary (each links the whole
//! stack), with a module per area.

mod augment;
mod cli;
mod conformance;
mod datasets;
mod determinism;
mod differential;
mod effects;
mod fields;
mod functions;
mod golden;
mod gui;
mod host;
mod layers;
mod lens;
mod presets;
mod random_graphs;
mod reference;
mod render;
mod scenes;
mod splashes;
mod thesis;
mod watch;
mod water;

use std::path::PathBuf;

/// A JSON file written by a command (frame metadata), parsed.
pub fn json_file(path: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A built-in field graph of `examples/fields/`.
pub fn fields_graph(name: &str) -> rainforge_graph::Graph {
    rainforge_presets::fields::builtin(name).expect("a built-in field")
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the repository")
        .to_path_buf()
}

/// The example graphs shipped in `examples/`, sorted by name.
pub fn examples() -> Vec<(String, rainforge_graph::Graph)> {
    let mut v: Vec<_> = std::fs::read_dir(root().join("examples"))
        .expect("examples/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("readable example");
            let name = p.file_stem().unwrap().to_string_lossy().to_string();
            let mut graph = rainforge_graph::Graph::from_ron(&text)
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            // the functions it calls, from examples/functions/
            rainforge_graph::function::load(&mut graph, &root().join("examples"), Some(&p))
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (name, graph)
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}
