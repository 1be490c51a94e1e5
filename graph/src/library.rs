//! The node library: every node kind rainforge knows, gathered from the
//! category files under [`crate::nodes`] (each kind defined there, and
//! only there, beside its CPU evaluation). What a definition holds is in
//! [`crate::definition`], re-exported here; how a kind is turned into
//! shader code lives in the code generator's file of the same category.

pub use crate::definition::*;
use std::collections::HashMap;
use std::sync::OnceLock;

/// All node definitions, in library order (by category, then as listed).
pub struct Library {
    defs: Vec<NodeDef>,
    by_kind: HashMap<&'static str, usize>,
}

impl Library {
    pub fn get(&self, kind: &str) -> Option<&NodeDef> {
        self.by_kind.get(kind).map(|&i| &self.defs[i])
    }
    pub fn defs(&self) -> &[NodeDef] {
        &self.defs
    }
    /// Kinds whose name, kind id, category or doc contain every word of the
    /// query (case-insensitive), for search palettes.
    pub fn search<'a>(&'a self, query: &str) -> impl Iterator<Item = &'a NodeDef> + 'a {
        let words: Vec<String> = query.split_whitespace().map(|w| w.to_lowercase()).collect();
        self.defs.iter().filter(move |d| {
            let mut hay = format!("{} {} {} {}", d.name, d.kind, d.category.name(), d.doc);
            for i in &d.inputs {
                hay.push(' ');
                hay.push_str(i.name);
            }
            for s in &d.settings {
                hay.push(' ');
                hay.push_str(s.name);
            }
            let hay = hay.to_lowercase();
            words.iter().all(|w| hay.contains(w.as_str()))
        })
    }
}

/// The built-in node library.
pub fn library() -> &'static Library {
    static LIB: OnceLock<Library> = OnceLock::new();
    LIB.get_or_init(|| {
        let defs = crate::nodes::definitions();
        let by_kind = defs.iter().enumerate().map(|(i, d)| (d.kind, i)).collect();
        Library { defs, by_kind }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_are_unique_and_documented() {
        let lib = library();
        let mut seen = std::collections::HashSet::new();
        for d in lib.defs() {
            assert!(seen.insert(d.kind), "duplicate kind {}", d.kind);
            assert!(!d.doc.is_empty(), "{} has no doc", d.kind);
            // a call's outputs are its function's
            assert!(
                !d.outputs.is_empty() || d.is_output() || d.kind == FUNCTION_CALL,
                "{} has no outputs",
                d.kind
            );
            for i in &d.inputs {
                assert!(!i.doc.is_empty(), "{}.{} has no doc", d.kind, i.name);
                if let PortType::Fixed(t) = i.ty {
                    assert_eq!(i.default.ty(), t, "{}.{} default type", d.kind, i.name);
                }
            }
        }
        assert!(lib.get(MATERIAL_OUTPUT).is_some());
    }

    #[test]
    fn search_finds_by_doc_and_category() {
        let lib = library();
        let hits: Vec<_> = lib.search("puddle").map(|d| d.kind).collect();
        assert!(hits.contains(&"wet.puddle_mask"));
        let hits: Vec<_> = lib.search("noise seed").map(|d| d.kind).collect();
        assert!(hits.contains(&"noise.fbm"), "{hits:?}");
    }
}
