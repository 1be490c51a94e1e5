//! The built-in field graphs (`examples/fields/`), shipped in the binary.

use rainforge_graph::Graph;

/// (name, RON text) of each built-in field graph.
pub const BUILTIN: &[(&str, &str)] = &[
    ("asphalt", include_str!("../../examples/fields/asphalt.ron")),
    (
        "cobblestones",
        include_str!("../../examples/fields/cobblestones.ron"),
    ),
];

/// The built-in field graph `name`, parsed.
pub fn builtin(name: &str) -> Option<Graph> {
    BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .and_then(|(_, text)| Graph::from_ron(text).ok())
}
