//! The order of the nodes and their cycles: depth-first over inputs in
//! definition order, so that the order depends only on the structure (not
//! on ids or file order); every cycle is reported once, naming its nodes.

use super::pass::*;

/// Every node in dependency order, and the cycles.
pub(super) fn sort(cx: &mut Pass) {
    let mut state: HashMap<NodeId, u8> = HashMap::new();
    let mut topo = Vec::new();
    let mut cycles: BTreeSet<Vec<NodeId>> = BTreeSet::new();
    let mut in_cycle: HashSet<NodeId> = HashSet::new();
    let roots: Vec<NodeId> =
        cx.a.roots
            .iter()
            .map(|r| r.1)
            .chain(cx.defs.keys().copied())
            .collect();
    for root in roots {
        if state.contains_key(&root) {
            continue;
        }
        // iterative DFS: stack of (node, its deps, next dep index)
        let mut stack: Vec<(NodeId, Vec<NodeId>, usize)> = vec![(root, cx.deps(root), 0)];
        state.insert(root, 1);
        while let Some((node, ds, i)) = stack.last_mut() {
            if *i < ds.len() {
                let d = ds[*i];
                *i += 1;
                match state.get(&d) {
                    None => {
                        state.insert(d, 1);
                        let dd = cx.deps(d);
                        stack.push((d, dd, 0));
                    }
                    Some(1) => {
                        // back edge: the cycle is the stack from d up to here
                        let start = stack.iter().position(|(n, _, _)| *n == d).unwrap_or(0);
                        let mut cyc: Vec<NodeId> =
                            stack[start..].iter().map(|(n, _, _)| *n).collect();
                        in_cycle.extend(cyc.iter().copied());
                        // canonical rotation: start at the smallest id
                        let m = cyc
                            .iter()
                            .enumerate()
                            .min_by_key(|(_, n)| **n)
                            .map(|(i, _)| i)
                            .unwrap_or(0);
                        cyc.rotate_left(m);
                        cycles.insert(cyc);
                    }
                    _ => {}
                }
            } else {
                let node = *node;
                state.insert(node, 2);
                topo.push(node);
                stack.pop();
            }
        }
    }
    for c in cycles {
        cx.errors.push(GraphError::Cycle { nodes: c });
    }

    cx.topo = topo;
    cx.in_cycle = in_cycle;
}

/// The nodes each root reads (per stage), and the order of those.
pub(super) fn reach(cx: &mut Pass) {
    let mut seen = HashSet::new();
    for &(stage, root) in &cx.a.roots {
        let mut here = HashSet::new();
        let mut todo = vec![root];
        while let Some(n) = todo.pop() {
            if here.insert(n) {
                todo.extend(cx.deps(n));
            }
        }
        for &n in &here {
            cx.a.stages.entry(n).or_default().insert(stage);
        }
        seen.extend(here);
    }
    cx.a.order = cx
        .topo
        .iter()
        .copied()
        .filter(|n| seen.contains(n))
        .collect();
    cx.a.reachable = seen;
}
