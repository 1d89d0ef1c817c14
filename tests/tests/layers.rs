//! The host's layers (docs/architecture.md, "Layers"): every `crate::X`
//! path in `host/src/<module>/` is an arrow from that top-level module to
//! `X`, and the arrows may neither point to a higher layer nor close a
//! cycle. The graph is read from the source text, so a new `use` that
//! breaks a rule fails here before anyone has to notice it in review.

use physrc_tests::workspace_root;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The host's top-level modules, bottom layer first. A module may use its
/// own layer and the ones below it; within a layer the arrows must not form
/// a cycle. Keep in step with docs/architecture.md, "Layers".
const LAYERS: &[&[&str]] = &[
    &["files", "signals"],
    &["plugin"],
    &["fmi"],
    &["catalog"],
    &["readout", "metrics", "ipc", "recorded"],
    &["scenario"],
    &["experiment"],
    &["run"],
    &["report", "check"],
    &["cli"],
];

/// Arrows tolerated although they close a cycle, each with the reason
/// (from, to, why). None since the catalog moved above `plugin` and `fmi`.
const KNOWN_CYCLES: &[(&str, &str, &str)] = &[];

type Graph = BTreeMap<String, BTreeMap<String, usize>>;

/// Every `crate::X` outside comment lines, per top-level module of `src`.
fn read_graph(src: &Path) -> Graph {
    let mut graph = Graph::new();
    let mut files = Vec::new();
    collect(src, &mut files);
    for file in files {
        let rel = file.strip_prefix(src).unwrap();
        let first = rel.components().next().unwrap().as_os_str();
        let module = first.to_string_lossy().trim_end_matches(".rs").to_string();
        if module == "lib" || module == "main" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        let arrows = graph.entry(module.clone()).or_default();
        for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
            for (at, _) in line.match_indices("crate::") {
                let before = line[..at].chars().next_back();
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                    continue; // `physrc_crate::`, not ours
                }
                let rest = &line[at + "crate::".len()..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() && name != module {
                    *arrows.entry(name).or_default() += 1;
                }
            }
        }
    }
    // Names that are no module (the `say!` macro at the root) are no arrows.
    let modules: BTreeSet<String> = graph.keys().cloned().collect();
    for arrows in graph.values_mut() {
        arrows.retain(|to, _| modules.contains(to));
    }
    graph
}

fn collect(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every broken rule, one line each: a module in no layer, an arrow to a
/// higher layer, a cycle (outside `known`).
fn problems(graph: &Graph, layers: &[&[&str]], known: &[(&str, &str, &str)]) -> Vec<String> {
    let layer_of = |m: &str| layers.iter().position(|l| l.contains(&m));
    let mut out = Vec::new();
    for module in graph.keys() {
        if layer_of(module).is_none() {
            out.push(format!(
                "module '{module}' is in no layer: add it to LAYERS and docs/architecture.md"
            ));
        }
    }
    for (from, arrows) in graph {
        for to in arrows.keys() {
            if let (Some(a), Some(b)) = (layer_of(from), layer_of(to)) {
                if b > a {
                    out.push(format!(
                        "{from} (layer {}) uses {to} (layer {}): a lower layer may not use a higher one",
                        a + 1,
                        b + 1
                    ));
                }
            }
        }
    }
    let tolerated = |from: &str, to: &str| known.iter().any(|&(a, b, _)| a == from && b == to);
    // Depth-first search; a grey node reached again closes a cycle.
    fn visit<'a>(
        node: &'a str,
        graph: &'a Graph,
        tolerated: &dyn Fn(&str, &str) -> bool,
        state: &mut BTreeMap<&'a str, bool>,
        path: &mut Vec<&'a str>,
        out: &mut Vec<String>,
    ) {
        state.insert(node, false);
        path.push(node);
        for to in graph.get(node).into_iter().flat_map(|a| a.keys()) {
            if tolerated(node, to) {
                continue;
            }
            match state.get(to.as_str()) {
                None => visit(to, graph, tolerated, state, path, out),
                Some(false) => {
                    let start = path.iter().position(|m| m == to).unwrap();
                    let mut cycle: Vec<&str> = path[start..].to_vec();
                    cycle.push(to);
                    out.push(format!("cycle: {}", cycle.join(" -> ")));
                }
                Some(true) => {}
            }
        }
        path.pop();
        state.insert(node, true);
    }
    let mut state = BTreeMap::new();
    for module in graph.keys() {
        if !state.contains_key(module.as_str()) {
            visit(
                module,
                graph,
                &tolerated,
                &mut state,
                &mut Vec::new(),
                &mut out,
            );
        }
    }
    out
}

fn show(graph: &Graph) -> String {
    graph
        .iter()
        .map(|(from, arrows)| {
            let to: Vec<String> = arrows.iter().map(|(t, n)| format!("{t} ({n})")).collect();
            format!("  {from} -> {}\n", to.join(", "))
        })
        .collect()
}

#[test]
fn the_host_modules_form_layers_without_cycles() {
    let graph = read_graph(&workspace_root().join("host/src"));
    assert!(
        graph.contains_key("scenario") && graph.contains_key("cli"),
        "read no modules"
    );
    println!(
        "the host's import graph (arrows with their number of paths):\n{}",
        show(&graph)
    );
    for &(from, to, why) in KNOWN_CYCLES {
        if !graph.get(from).is_some_and(|a| a.contains_key(to)) {
            println!("note: KNOWN_CYCLES lists {from} -> {to} ({why}), which is gone: remove it");
        }
    }
    let found = problems(&graph, LAYERS, KNOWN_CYCLES);
    assert!(
        found.is_empty(),
        "the host's layers are broken:\n{}",
        found.join("\n")
    );
}

fn graph_of(arrows: &[(&str, &str)]) -> Graph {
    let mut g = Graph::new();
    for &(from, to) in arrows {
        *g.entry(from.into())
            .or_default()
            .entry(to.into())
            .or_default() += 1;
        g.entry(to.into()).or_default();
    }
    g
}

#[test]
fn the_checker_finds_upward_arrows_cycles_and_unplaced_modules() {
    let layers: &[&[&str]] = &[&["a", "b"], &["c"]];
    assert!(problems(&graph_of(&[("c", "a"), ("b", "a")]), layers, &[]).is_empty());
    let up = problems(&graph_of(&[("a", "c")]), layers, &[]);
    assert_eq!(
        up,
        ["a (layer 1) uses c (layer 2): a lower layer may not use a higher one"]
    );
    let cycle = problems(&graph_of(&[("a", "b"), ("b", "a")]), layers, &[]);
    assert_eq!(cycle, ["cycle: a -> b -> a"]);
    assert!(problems(
        &graph_of(&[("a", "b"), ("b", "a")]),
        layers,
        &[("b", "a", "")]
    )
    .is_empty());
    let unplaced = problems(&graph_of(&[("c", "d")]), layers, &[]);
    assert!(unplaced[0].contains("'d' is in no layer"), "{unplaced:?}");
}

#[test]
fn the_reader_counts_paths_not_comments() {
    let dir = std::env::temp_dir().join(format!("physrc-layers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("low")).unwrap();
    std::fs::write(
        dir.join("low/mod.rs"),
        "//! see crate::high\nuse crate::high::X;\nfn f() { crate::high::g(); crate::say!(); }\n",
    )
    .unwrap();
    std::fs::write(dir.join("high.rs"), "// crate::low\n").unwrap();
    std::fs::write(dir.join("lib.rs"), "pub mod low; pub mod high;\n").unwrap();
    let graph = read_graph(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
    // Two paths to `high`; the comments and the root's `say!` are no arrows.
    let mut want = graph_of(&[("low", "high")]);
    *want.get_mut("low").unwrap().get_mut("high").unwrap() = 2;
    assert_eq!(graph, want);
}
