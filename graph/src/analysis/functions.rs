//! The function graphs a graph calls: loaded, and compiling.

use super::pass::*;
use crate::document::Node;

/// A call names a function that was loaded with the graph.
pub(super) fn loaded(cx: &mut Pass, n: &Node) {
    let graph = cx.graph;
    if n.kind == crate::library::FUNCTION_CALL
        && let Some(path) = crate::document::path_of(n)
        && !graph.functions.contains_key(path)
    {
        cx.errors.push(GraphError::FunctionNotLoaded {
            node: n.id,
            path: path.to_string(),
        });
    }
}

/// A call compiles only when its function does: its function's blocking
/// errors are the call's (analysed once per function however many calls).
pub(super) fn call<'g>(cx: &mut Pass<'g>, n: &'g Node) {
    let graph = cx.graph;
    if n.kind == crate::library::FUNCTION_CALL
        && let Some((path, f)) =
            crate::document::path_of(n).and_then(|p| graph.functions.get(p).map(|f| (p, f)))
    {
        // a call compiles only when its function does
        let messages = cx.called.entry(path).or_insert_with(|| {
            (cx.analyze)(f, cx.lib)
                .blocking_errors()
                .iter()
                .map(|e| e.to_string())
                .collect()
        });
        for message in messages.iter() {
            cx.errors.push(GraphError::InFunction {
                node: n.id,
                path: path.to_string(),
                message: message.clone(),
            });
        }
    }
}
