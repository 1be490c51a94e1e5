//! The crates' modules use one another in one direction: no module reaches,
//! through the paths it names (`crate::a::b`, `super::x`, `crate::{a, b}`,
//! or a child's `child::item`), a module that reaches it back. Declaring a
//! child (`mod x;`) is owning it, not using it; test modules are left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Module path (`a::b`, "" for the root) to the file's text.
fn modules(src: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(src).unwrap().with_extension("");
                let mut parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().to_string())
                    .collect();
                if parts.last().is_some_and(|l| l == "mod") {
                    parts.pop();
                }
                if parts == ["lib"] || parts == ["main"] {
                    parts.clear();
                }
                let text = std::fs::read_to_string(&p).unwrap();
                // the code, without its test module and comments
                let code = text
                    .split("#[cfg(test)]\nmod tests")
                    .next()
                    .unwrap()
                    .lines()
                    .map(|l| l.split("//").next().unwrap())
                    .collect::<Vec<_>>()
                    .join("\n");
                out.insert(parts.join("::"), code);
            }
        }
    }
    out
}

/// The paths in `body` of a brace group (`a::{b, c::d}`), each relative to
/// `prefix`.
fn expand(prefix: &[String], body: &str, out: &mut Vec<Vec<String>>) {
    let (mut depth, mut cur) = (0, String::new());
    let mut items = Vec::new();
    for ch in body.chars() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            _ => {}
        }
        if ch == ',' && depth == 0 {
            items.push(std::mem::take(&mut cur));
        } else {
            cur.push(ch);
        }
    }
    items.push(cur);
    for item in items {
        let item = item.trim();
        if let Some(open) = item.find("::{") {
            let mut p = prefix.to_vec();
            p.extend(item[..open].split("::").map(String::from));
            expand(&p, &item[open + 3..item.len() - 1], out);
        } else if !item.is_empty() {
            let mut p = prefix.to_vec();
            let name = item.split(" as ").next().unwrap();
            p.extend(name.split("::").filter(|s| !s.is_empty()).map(String::from));
            out.push(p);
        }
    }
}

/// Each module's uses of the others.
fn uses(mods: &BTreeMap<String, String>) -> BTreeMap<String, BTreeSet<String>> {
    let resolve = |full: &[String]| -> Option<String> {
        (1..=full.len())
            .rev()
            .map(|k| full[..k].join("::"))
            .find(|c| mods.contains_key(c))
    };
    let mut edges = BTreeMap::new();
    for (m, code) in mods {
        let parts: Vec<String> = if m.is_empty() {
            Vec::new()
        } else {
            m.split("::").map(String::from).collect()
        };
        let mut paths: Vec<Vec<String>> = Vec::new();
        let bytes = code.as_bytes();
        let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
        let mut i = 0;
        while i < bytes.len() {
            let starts = i == 0 || (!word(bytes[i - 1]) && bytes[i - 1] != b':');
            let rest = &bytes[i..];
            let base = [&b"crate::"[..], &b"super::"[..]]
                .into_iter()
                .find(|b| starts && rest.starts_with(b));
            let Some(base) = base else {
                i += 1;
                continue;
            };
            let mut at = i;
            let mut prefix: Vec<String> = Vec::new();
            if base == b"crate::" {
                at += 7;
            } else {
                let mut up = 0;
                while bytes[at..].starts_with(b"super::") {
                    up += 1;
                    at += 7;
                }
                prefix = parts[..parts.len().saturating_sub(up)].to_vec();
            }
            let tail = &bytes[at..];
            if tail.first() == Some(&b'{') {
                let end = tail.iter().position(|&c| c == b';').unwrap_or(tail.len());
                let group = String::from_utf8_lossy(&tail[1..end]);
                expand(&prefix, group.trim_end().trim_end_matches('}'), &mut paths);
            } else {
                let len = tail.iter().take_while(|&&c| word(c) || c == b':').count();
                let path = String::from_utf8_lossy(&tail[..len]);
                let mut p = prefix.clone();
                p.extend(path.split("::").filter(|s| !s.is_empty()).map(String::from));
                paths.push(p);
            }
            i = at;
        }
        let mut to: BTreeSet<String> = paths
            .iter()
            .filter_map(|p| resolve(p))
            .filter(|t| t != m)
            .collect();
        // a child named by its own path (`child::item`)
        for other in mods.keys() {
            let child = match other.rsplit_once("::") {
                Some((parent, c)) if parent == m => c,
                None if m.is_empty() && !other.is_empty() => other.as_str(),
                _ => continue,
            };
            let needle = format!("{child}::");
            let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
            if code.match_indices(&needle).any(|(k, _)| {
                k == 0 || {
                    let c = code.as_bytes()[k - 1];
                    !word(c) && c != b':'
                }
            }) {
                to.insert(other.clone());
            }
        }
        edges.insert(m.clone(), to);
    }
    edges
}

/// The modules on a cycle, each cycle as its members, or none.
fn cycles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    // Tarjan's strongly connected components
    struct T<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        t.on.insert(v);
        for w in t.edges[v].iter() {
            let w = w.as_str();
            if !t.index.contains_key(w) {
                visit(t, w);
                let l = t.low[v].min(t.low[w]);
                t.low.insert(v, l);
            } else if t.on.contains(w) {
                let l = t.low[v].min(t.index[w]);
                t.low.insert(v, l);
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = t.stack.pop().unwrap();
                t.on.remove(w);
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !t.index.contains_key(v.as_str()) {
            visit(&mut t, v);
        }
    }
    t.out
}

#[test]
fn no_crate_has_an_import_circle() {
    let mut seen = 0;
    for krate in ["physics", "graph", "codegen", "presets", "runtime", "app"] {
        let src = crate::root().join(krate).join("src");
        let mods = modules(&src);
        seen += mods.len();
        let found = cycles(&uses(&mods));
        assert!(
            found.is_empty(),
            "{krate}: modules that use each other: {found:?}"
        );
    }
    assert!(seen > 100, "{seen} modules read");
}

#[test]
fn the_circle_check_sees_a_circle() {
    let mods: BTreeMap<String, String> = [
        ("", "mod a; mod b;"),
        ("a", "use crate::b::Thing;"),
        ("b", "pub fn f() { super::a::g() }"),
        ("c", "use crate::{a, b::{x, y}};"),
        ("d", "fn f() { e::g() } mod e;"),
        ("d::e", "use super::Thing;"),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let edges = uses(&mods);
    assert!(
        edges["c"].contains("a") && edges["c"].contains("b"),
        "{edges:?}"
    );
    let mut found: Vec<Vec<String>> = cycles(&edges)
        .into_iter()
        .map(|mut c| {
            c.sort();
            c
        })
        .collect();
    found.sort();
    assert_eq!(found, vec![vec!["a", "b"], vec!["d", "d::e"]]);
}
