//! The built-in base graphs: the graphs of `examples/` that the built-in
//! presets are instances of, by the name a preset's `parent` gives.

use rainforge_graph::Graph;

pub(crate) const DRY: &str = include_str!("../../examples/dry_asphalt.ron");
pub(crate) const WET: &str = include_str!("../../examples/wet_asphalt.ron");
pub(crate) const PUDDLES: &str = include_str!("../../examples/puddles.ron");
/// The wet layer over a scene surface's own material (`input.surface`).
pub const WET_LAYER: &str = include_str!("../../examples/wet_layer.ron");

/// The base graphs the built-in presets are instances of, by the name a
/// preset's `parent` gives.
pub const BASE_GRAPHS: &[(&str, &str)] = &[
    ("dry_asphalt", DRY),
    ("wet_asphalt", WET),
    ("puddles", PUDDLES),
    ("wet_layer", WET_LAYER),
];

/// A built-in base graph by name.
pub fn base_graph(name: &str) -> Option<Graph> {
    BASE_GRAPHS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| Graph::from_ron(text).expect("built-in graphs parse"))
}

/// The base graphs as they were before a change of their look: (name, the
/// graph's hash then, what changed). A preset saved on one of them (schema
/// 3) is an instance of that base, and its migration says what changed.
pub const FORMER_BASE_GRAPHS: &[(&str, &str, &str)] = &[(
    "puddles",
    "21e80626711852fef2b90955be8ac3b85f5c9b752d2dbf8c9a4d5073d73ad00a",
    "its wetness now darkens the asphalt as a water film does (wet.film), no longer by the thesis's 0.3",
)];
