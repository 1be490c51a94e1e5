//! Determinism: the same graph gives the same bytes, whatever the node ids
//! and the order of nodes and links in the file.

use proptest::prelude::*;
use rainforge_graph::{Graph, NodeId};
use std::collections::HashMap;

/// Renumbers ids through `ids` and reorders nodes and links.
fn relabel(g: &Graph, ids: &[u32], node_order: &[usize], link_order: &[usize]) -> Graph {
    let map: HashMap<NodeId, NodeId> = g
        .nodes
        .iter()
        .zip(ids)
        .map(|(n, &i)| (n.id, NodeId(i)))
        .collect();
    let mut out = g.clone();
    out.nodes = node_order.iter().map(|&i| g.nodes[i].clone()).collect();
    for n in &mut out.nodes {
        n.id = map[&n.id];
    }
    out.links = link_order.iter().map(|&i| g.links[i].clone()).collect();
    for l in &mut out.links {
        l.from.node = map[&l.from.node];
        l.to.node = map[&l.to.node];
    }
    out.layout = g.layout.iter().map(|(k, v)| (map[k], *v)).collect();
    out
}

#[test]
fn compiling_twice_gives_identical_bytes() {
    for (name, g) in crate::examples() {
        let a = rainforge_codegen::compile(&g).unwrap();
        let b = rainforge_codegen::compile(&g.clone()).unwrap();
        assert_eq!(a.wgsl, b.wgsl, "{name}");
        assert_eq!(a.interface, b.interface, "{name}");
        for t in [
            rainforge_codegen::Target::SpirV,
            rainforge_codegen::Target::Msl,
        ] {
            assert_eq!(a.emit(t).unwrap(), b.emit(t).unwrap(), "{name} {t}");
        }
    }
}

#[test]
fn saving_and_loading_keeps_the_graph() {
    for (name, g) in crate::examples() {
        let again = Graph::from_ron(&g.to_ron()).unwrap_or_else(|e| panic!("{name}: {e}"));
        // the functions it calls are read from their own files, not saved
        let mut saved = g.clone();
        saved.functions.clear();
        assert_eq!(again, saved, "{name}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ids_and_file_order_do_not_leak_into_the_output(
        which in 0usize..5,
        seed_ids in Just((1u32..200).collect::<Vec<u32>>()).prop_shuffle(),
        node_order in Just((0usize..64).collect::<Vec<usize>>()).prop_shuffle(),
        link_order in Just((0usize..64).collect::<Vec<usize>>()).prop_shuffle(),
    ) {
        let examples = crate::examples();
        let (name, g) = &examples[which % examples.len()];
        let n: Vec<usize> = node_order.iter().copied().filter(|&i| i < g.nodes.len()).collect();
        let l: Vec<usize> = link_order.iter().copied().filter(|&i| i < g.links.len()).collect();
        let shuffled = relabel(g, &seed_ids, &n, &l);
        let a = rainforge_codegen::compile(g).unwrap();
        let b = rainforge_codegen::compile(&shuffled).unwrap();
        prop_assert_eq!(&a.wgsl, &b.wgsl, "{}", name);
    }
}
