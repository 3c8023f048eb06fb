//! The house rules of ARCHITECTURE.md, checked on the source: no import
//! cycle between the crate's top-level modules or between the files of one
//! folder, the simulator imports nothing from the rest of the crate, and no
//! library module names the commands (`app`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Module → the modules it names.
type Graph = BTreeMap<Vec<String>, BTreeSet<Vec<String>>>;

/// Every `.rs` file under `dir`, with its module path (`sim/heightfield.rs` → `[sim, heightfield]`).
fn modules(dir: &Path) -> Vec<(Vec<String>, PathBuf)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                let rel = p.strip_prefix(dir).unwrap().with_extension("");
                let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
                if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
                    parts.pop();
                }
                out.push((parts, p));
            }
        }
    }
    out
}

/// The module paths a file's code names: `crate::a::b`, `use crate::{a, b}`, `super::x`.
fn references(text: &str, here: &[String]) -> BTreeSet<Vec<String>> {
    let code: String = text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n");
    let mut out = BTreeSet::new();
    let path_after = |rest: &str| -> Vec<String> {
        rest.split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
            .next()
            .unwrap_or("")
            .split("::")
            .filter(|s| !s.is_empty())
            .map(str::to_string)
            .collect()
    };
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + 7..];
        if let Some(list) = rest.strip_prefix('{') {
            for item in list.split('}').next().unwrap_or("").split(',') {
                out.insert(path_after(item.trim()));
            }
        } else {
            out.insert(path_after(rest));
        }
    }
    for (i, _) in code.match_indices("super::") {
        let mut p: Vec<String> = here[..here.len().saturating_sub(1)].to_vec();
        p.extend(path_after(&code[i + 7..]));
        out.insert(p);
    }
    out.retain(|p| !p.is_empty());
    out
}

/// The longest known module that a path names.
fn resolve(path: &[String], known: &BTreeSet<Vec<String>>) -> Option<Vec<String>> {
    (1..=path.len()).rev().map(|n| path[..n].to_vec()).find(|p| known.contains(p))
}

fn find_cycle(graph: &Graph) -> Option<Vec<Vec<String>>> {
    fn visit(
        n: &Vec<String>,
        graph: &Graph,
        state: &mut BTreeMap<Vec<String>, u8>,
        stack: &mut Vec<Vec<String>>,
    ) -> Option<Vec<Vec<String>>> {
        state.insert(n.clone(), 1);
        stack.push(n.clone());
        for m in graph.get(n).into_iter().flatten() {
            match state.get(m) {
                Some(1) => {
                    let at = stack.iter().position(|x| x == m).unwrap_or(0);
                    return Some(stack[at..].iter().cloned().chain([m.clone()]).collect());
                }
                None => {
                    if let Some(c) = visit(m, graph, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    graph.keys().find_map(|n| if state.contains_key(n) { None } else { visit(n, graph, &mut state, &mut Vec::new()) })
}

/// (top-level module graph, per-folder file graphs) of the crate in `src`.
fn graphs(src: &Path) -> (Graph, Graph) {
    let files = modules(src);
    let known: BTreeSet<Vec<String>> = files.iter().map(|(m, _)| m.clone()).collect();
    let (mut top, mut inner) = (BTreeMap::new(), BTreeMap::new());
    for (module, path) in &files {
        let text = std::fs::read_to_string(path).unwrap();
        for target in references(&text, module).iter().filter_map(|r| resolve(r, &known)) {
            if target.is_empty() || module.is_empty() || target == *module {
                continue;
            }
            if target[0] != module[0] {
                top.entry(vec![module[0].clone()]).or_insert_with(BTreeSet::new).insert(vec![target[0].clone()]);
            } else if module.len() > 1
                && target.len() == module.len()
                && target[..target.len() - 1] == module[..module.len() - 1]
            {
                inner.entry(module.clone()).or_insert_with(BTreeSet::new).insert(target);
            }
        }
    }
    (top, inner)
}

#[test]
fn no_import_cycles_and_only_commands_name_app() {
    for crate_src in ["src", "sim/src", "wiimote/src"] {
        let (top, inner) = graphs(&Path::new(env!("CARGO_MANIFEST_DIR")).join(crate_src));
        assert_eq!(find_cycle(&top), None, "{crate_src}: a cycle between top-level modules");
        assert_eq!(find_cycle(&inner), None, "{crate_src}: a cycle between the files of a folder");
        if crate_src == "src" {
            for (module, targets) in &top {
                assert!(module[0] == "app" || !targets.contains(&vec!["app".to_string()]), "{module:?} names app");
            }
        }
    }
}

/// Every `.rs` file under `dir` (relative to the workspace), recursively.
fn rust_files(dir: &str) -> Vec<PathBuf> {
    modules(&Path::new(env!("CARGO_MANIFEST_DIR")).join(dir)).into_iter().map(|(_, p)| p).collect()
}

#[test]
fn no_source_file_is_over_700_lines() {
    for dir in ["src", "sim/src", "wiimote/src"] {
        for path in rust_files(dir) {
            let lines = std::fs::read_to_string(&path).unwrap().lines().count();
            assert!(lines <= 700, "{}: {lines} lines", path.display());
        }
    }
}

#[test]
fn the_simulator_crate_depends_on_the_maths_crates_only() {
    let toml = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("sim/Cargo.toml")).unwrap();
    let deps: Vec<&str> = toml
        .split("[dependencies]")
        .nth(1)
        .unwrap()
        .lines()
        .take_while(|l| !l.starts_with('['))
        .filter_map(|l| l.split(['=', '.']).next().map(str::trim).filter(|n| !n.is_empty() && !n.starts_with('#')))
        .collect();
    assert!(!deps.is_empty());
    assert!(toml.contains("rayon = { workspace = true, optional = true }"), "rayon is optional");
    for d in &deps {
        // rayon only behind the `parallel` feature (the flow's face pass)
        assert!(
            ["nalgebra", "rand", "rand_chacha", "serde", "thiserror", "rayon"].contains(d),
            "chahan-sim depends on {d}"
        );
    }
    for path in rust_files("sim/src") {
        let text = std::fs::read_to_string(&path).unwrap();
        for other in ["wiimote::", "chahan::", "crossbeam", "hidapi"] {
            assert!(!text.contains(other), "{} names {other}", path.display());
        }
    }
}

#[test]
fn the_simulator_has_no_public_field() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("sim/src/simulator/mod.rs")).unwrap();
    let body = text.split("pub struct Simulator {").nth(1).unwrap().split("\n}").next().unwrap();
    assert!(body.lines().filter(|l| l.trim_start().starts_with("pub")).count() == 0, "{body}");
}

#[test]
fn tests_benches_and_examples_reach_the_library_not_the_commands() {
    for dir in ["tests", "benches", "examples"] {
        for path in rust_files(dir) {
            let text = std::fs::read_to_string(&path).unwrap();
            let commands = ["chahan", "::app"].concat();
            assert!(!text.contains(&commands), "{} names {commands}", path.display());
        }
    }
}

#[test]
fn the_checker_sees_a_cycle_when_there_is_one() {
    let m = |s: &str| vec![s.to_string()];
    let graph = BTreeMap::from([(m("a"), BTreeSet::from([m("b")])), (m("b"), BTreeSet::from([m("a")]))]);
    assert!(find_cycle(&graph).is_some());
    let here = vec!["sim".to_string(), "mod_a".to_string()];
    let refs = references("use super::pan::Pan;\nuse crate::{fusion::X, sim};\n// crate::viewer", &here);
    assert!(
        refs.contains(&vec!["sim".into(), "pan".into(), "Pan".into()])
            && refs.contains(&vec!["fusion".into(), "X".into()])
    );
    assert!(!refs.iter().any(|r| r[0] == "viewer"), "comments are not imports: {refs:?}");
}
