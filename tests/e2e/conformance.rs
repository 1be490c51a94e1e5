//! WGSL that every conforming compiler accepts. naga accepts some modules
//! the specification forbids, so generated code is also checked here against
//! the specification's rules that naga does not enforce: no character a
//! compiler refuses or takes as a line break inside a comment, float
//! literals within the f32 range, and the built-ins' rules on constant
//! arguments. The cases that once slipped through live in `tests/data/`.

use crate::cli::run;
use rainforge_codegen::CompileError;
use rainforge_graph::{Graph, GraphError, NodeId};

/// What a conforming WGSL compiler would refuse in `wgsl`, as far as these
/// rules go (empty when nothing).
pub fn spec_problems(wgsl: &str) -> Vec<String> {
    let mut problems = Vec::new();
    for (n, line) in wgsl.split('\n').enumerate() {
        for c in line.chars() {
            if (c.is_control() && c != '\t') || matches!(c, '\u{2028}' | '\u{2029}') {
                problems.push(format!("line {}: character U+{:04X}", n + 1, c as u32));
            }
        }
        let code = line.split("//").next().unwrap_or("");
        for token in number_tokens(code) {
            if let Some(x) = float_value(&token)
                && x.abs() > f32::MAX as f64
            {
                problems.push(format!("line {}: {token} is beyond the f32 range", n + 1));
            }
        }
        for (name, lo, hi, strict) in [("clamp", 1, 2, false), ("smoothstep", 0, 1, true)] {
            for args in calls(code, name) {
                let (Some(l), Some(h)) = (
                    args.get(lo).and_then(|a| literal_components(a)),
                    args.get(hi).and_then(|a| literal_components(a)),
                ) else {
                    continue;
                };
                let n_max = l.len().max(h.len());
                for i in 0..n_max {
                    let (a, b) = (l[i.min(l.len() - 1)], h[i.min(h.len() - 1)]);
                    if (strict && a >= b) || (!strict && a > b) {
                        problems.push(format!(
                            "line {}: {name} with constant bounds {a} and {b}",
                            n + 1
                        ));
                    }
                }
            }
        }
    }
    problems
}

/// Numeric tokens of a line of code (not parts of identifiers).
fn number_tokens(code: &str) -> Vec<String> {
    let chars: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts = chars[i].is_ascii_digit()
            || (chars[i] == '.' && chars.get(i + 1).is_some_and(|c| c.is_ascii_digit()));
        let after_ident = i > 0 && (chars[i - 1].is_alphanumeric() || chars[i - 1] == '_');
        if starts && !after_ident {
            let mut j = i;
            while j < chars.len()
                && (chars[j].is_ascii_alphanumeric()
                    || chars[j] == '.'
                    || (matches!(chars[j], '+' | '-') && matches!(chars[j - 1], 'e' | 'E')))
            {
                j += 1;
            }
            out.push(chars[i..j].iter().collect());
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// The value of a decimal float literal token (`1.5f`, `2e3`, `0.5`).
fn float_value(token: &str) -> Option<f64> {
    if token.starts_with("0x") || token.ends_with(['u', 'i']) {
        return None;
    }
    let t = token.trim_end_matches(['f', 'h']);
    if !t.contains(['.', 'e', 'E']) {
        return None;
    }
    t.parse().ok()
}

/// The top-level arguments of every call of `name` on a line.
fn calls(code: &str, name: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let pat = format!("{name}(");
    let mut from = 0;
    while let Some(at) = code[from..].find(&pat) {
        let start = from + at;
        from = start + pat.len();
        if code[..start]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_alphanumeric() || c == '_')
        {
            continue;
        }
        let (mut depth, mut args, mut cur) = (1, Vec::new(), String::new());
        for c in code[from..].chars() {
            match c {
                '(' => depth += 1,
                ')' => depth -= 1,
                ',' if depth == 1 => {
                    args.push(std::mem::take(&mut cur));
                    continue;
                }
                _ => {}
            }
            if depth == 0 {
                args.push(std::mem::take(&mut cur));
                break;
            }
            cur.push(c);
        }
        out.push(args.into_iter().map(|a| a.trim().to_string()).collect());
    }
    out
}

/// The components of an argument that is a literal: `0.5f`, `(-1.0f)`,
/// `vec3<f32>(0.5f)`, `vec2<f32>(1.0f, (-2.0f))`.
fn literal_components(arg: &str) -> Option<Vec<f64>> {
    let inner = match arg.find('(') {
        Some(open) if arg[..open].starts_with("vec") => arg[open + 1..arg.len() - 1].to_string(),
        _ => arg.to_string(),
    };
    inner
        .split(',')
        .map(|p| {
            let p = p.trim().trim_start_matches('(').trim_end_matches(')');
            let (neg, p) = match p.strip_prefix('-') {
                Some(rest) => (true, rest),
                None => (false, p),
            };
            let v: f64 = p.trim_end_matches('f').parse().ok()?;
            Some(if neg { -v } else { v })
        })
        .collect()
}

fn file(name: &str) -> String {
    crate::root()
        .join("tests/data")
        .join(name)
        .display()
        .to_string()
}

fn data(name: &str) -> Graph {
    let path = crate::root().join("tests/data").join(name);
    Graph::from_ron(&std::fs::read_to_string(&path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The errors of a graph that must not compile.
fn refused(name: &str) -> Vec<GraphError> {
    match rainforge_codegen::compile(&data(name)) {
        Err(CompileError::Graph(errors)) => errors,
        other => panic!("{name}: expected a graph error, got {other:?}"),
    }
}

#[test]
fn the_lint_sees_what_conforming_compilers_refuse() {
    assert!(spec_problems("let a = 1.0f;\n// fine\n").is_empty());
    assert_eq!(spec_problems("let a = 3.4028235e38f;").len(), 1);
    assert!(spec_problems("let a = 3.4028234e38f;").is_empty());
    assert_eq!(spec_problems("// a\u{2028}b").len(), 1);
    assert_eq!(spec_problems("// a\0b").len(), 1);
    assert_eq!(spec_problems("let v = clamp(x, 0.0f, (-1.0f));").len(), 1);
    assert!(spec_problems("let v = clamp(x, lo, (-1.0f));").is_empty());
    assert_eq!(spec_problems("let v = smoothstep(1.0f, 1.0f, x);").len(), 1);
    assert_eq!(
        spec_problems("let v = smoothstep(vec2<f32>(0.0f, 2.0f), vec2<f32>(1.0f), x);").len(),
        1
    );
    assert!(spec_problems("let v = rf_clamp(x, 1.0, 0.0);").is_empty());
}

#[test]
fn literals_at_the_edge_of_the_f32_range_are_written_in_range() {
    let c = rainforge_codegen::compile(&data("literal_f32_max.ron")).expect("compiles");
    assert!(c.wgsl.contains("min(v0_time, 3.4028234e38f)"), "{}", c.wgsl);
    assert!(
        c.wgsl.contains("max(v1_min, (-3.4028234e38f))"),
        "{}",
        c.wgsl
    );
    assert_eq!(spec_problems(&c.wgsl), Vec::<String>::new());
    rainforge_codegen::validate_wgsl(&c.wgsl).unwrap();
}

#[test]
fn constant_bounds_the_spec_forbids_are_refused_on_the_node() {
    let errors = refused("clamp_lo_above_hi.ron");
    assert!(
        matches!(&errors[..], [GraphError::ConstantArgument { node: NodeId(2), port, .. }] if port == "hi"),
        "{errors:?}"
    );
    assert!(
        errors[0]
            .to_string()
            .contains("lo (0) must be at most hi (-1)"),
        "{}",
        errors[0]
    );
    let errors = refused("smoothstep_equal_edges.ron");
    assert!(
        matches!(&errors[..], [GraphError::ConstantArgument { node: NodeId(2), port, .. }] if port == "edge1"),
        "{errors:?}"
    );
    // the CLI names the file, the node and the port
    let r = run(&["compile", &file("smoothstep_equal_edges.ron")]);
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("smoothstep_equal_edges.ron") && r.err.contains("#2 (math.smoothstep)"),
        "{}",
        r.err
    );
}

#[test]
fn names_with_line_breaks_or_nul_stay_inside_their_comment() {
    for file in ["name_line_separator.ron", "name_nul.ron"] {
        let c = rainforge_codegen::compile(&data(file))
            .unwrap_or_else(|e| panic!("{file}: a valid graph is refused: {e}"));
        assert_eq!(spec_problems(&c.wgsl), Vec::<String>::new(), "{file}");
        let mut lines = c.wgsl.lines();
        let header = lines.next().unwrap();
        assert!(header.starts_with("// Generated by rainforge"), "{header}");
        assert!(
            lines
                .next()
                .unwrap()
                .starts_with("// ---- rainforge shader contract"),
            "{file}: the name spilled out of its comment"
        );
        assert!(!header.contains("*/"), "{header}");
    }
    let c = rainforge_codegen::compile(&data("name_line_separator.ron")).unwrap();
    assert!(c.wgsl.starts_with("// Generated by rainforge from the material graph \"wet road fn broken() { x y z  * /\""), "{}", c.wgsl.lines().next().unwrap());
}

#[test]
fn unknown_format_and_node_versions_are_refused() {
    let errors = refused("format_version_99.ron");
    assert!(
        matches!(errors[..], [GraphError::UnsupportedFormat { found: 99 }]),
        "{errors:?}"
    );
    let r = run(&["compile", &file("format_version_99.ron")]);
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("format_version_99.ron")
            && r.err.contains("format version 99")
            && r.err.contains("reads graph format versions 1"),
        "{}",
        r.err
    );
    let r = run(&["validate", &file("format_version_99.ron")]);
    assert_eq!(r.code, 1, "{}", r.err);
    let mut g = data("format_version_99.ron");
    g.format_version = 0;
    assert!(rainforge_codegen::compile(&g).is_err());

    let r = run(&["compile", &file("node_version_7.ron")]);
    assert_eq!(r.code, 1);
    assert!(
        r.err.contains("#3") && r.err.contains("version 7") && r.err.contains("has version 1"),
        "{}",
        r.err
    );
}

#[test]
fn all_literal_nodes_with_a_non_finite_value_are_refused_on_the_node() {
    use rainforge_graph::{Link, Node, PortRef, Value};
    for (kind, inputs) in [
        ("math.div", vec![("a", 1.0), ("b", 0.0)]),
        ("math.sqrt", vec![("x", -1.0)]),
        ("math.pow", vec![("a", -2.0), ("b", 0.5)]),
        ("math.mul", vec![("a", f32::MAX), ("b", 2.0)]),
        ("math.sub", vec![("a", -f32::MAX), ("b", f32::MAX)]),
    ] {
        let mut g = Graph::new();
        let mut n = Node::new(NodeId(1), kind);
        for (port, v) in inputs {
            n.inputs.insert(port.into(), Value::F32(v));
        }
        g.nodes.push(n);
        g.nodes
            .push(Node::new(NodeId(2), rainforge_graph::MATERIAL_OUTPUT));
        g.links.push(Link::new(
            PortRef::new(NodeId(1), "out"),
            PortRef::new(NodeId(2), "roughness"),
        ));
        match rainforge_codegen::compile(&g) {
            Err(e) => assert_eq!(e.nodes().first(), Some(&NodeId(1)), "{kind}: {e}"),
            Ok(c) => panic!("{kind}: compiled to\n{}", c.wgsl),
        }
    }
}
