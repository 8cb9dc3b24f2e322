//! The library's module graph, read from its sources: no two modules depend on each other, even
//! through others, and neither backend reaches into the other. A module's edges are the
//! `crate::` and `super::` paths of its non-test code (doc comments and `#[cfg(test)] mod tests`
//! left out); a module and its own submodules may use each other, as Rust's module tree does.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Module = Vec<String>;

/// Every module of `src` (but the binary's `main.rs` and `cli/`) with its non-test source.
fn sources(src: &Path) -> BTreeMap<Module, String> {
    let mut modules = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                if path.file_name().unwrap() != "cli" {
                    stack.push(path);
                }
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") || path.ends_with("main.rs") {
                continue;
            }
            let relative = path.strip_prefix(src).unwrap().with_extension("");
            let mut module: Module = relative
                .iter()
                .map(|p| p.to_str().unwrap().to_string())
                .collect();
            if matches!(module.last().map(String::as_str), Some("mod" | "lib")) {
                module.pop();
            }
            let text = std::fs::read_to_string(&path).unwrap();
            modules.insert(module, code_of(&text));
        }
    }
    modules
}

/// `text` without its test module (the files keep it last) and without `//` comments.
fn code_of(text: &str) -> String {
    let end = text.find("#[cfg(test)]\nmod tests").unwrap_or(text.len());
    text[..end]
        .lines()
        .map(|line| line.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The paths `code` names after `crate::` or `super::`, groups (`{a, b::c}`) expanded, each as
/// its segments from the crate root (`super::` resolved against `module`).
fn paths(module: &[String], code: &str) -> Vec<Module> {
    let mut out = Vec::new();
    for (prefix, base) in [("crate::", Vec::new()), ("super::", parent(module))] {
        let mut rest = code;
        while let Some(at) = rest.find(prefix) {
            let before = rest[..at].chars().last();
            rest = &rest[at + prefix.len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            expand(&base, rest, &mut out);
        }
    }
    out
}

fn parent(module: &[String]) -> Module {
    module[..module.len().saturating_sub(1)].to_vec()
}

/// The path (or group of paths) at the start of `text`, after `base`.
fn expand(base: &[String], text: &str, out: &mut Vec<Module>) {
    let mut path = base.to_vec();
    let mut text = text;
    loop {
        let ident: String = text
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        text = &text[ident.len()..];
        if !ident.is_empty() {
            path.push(ident);
        }
        match text.strip_prefix("::") {
            Some(after) => text = after,
            None => break,
        }
    }
    match text.strip_prefix('{') {
        Some(group) => {
            for item in group_items(group) {
                expand(&path, item, out);
            }
        }
        None => out.push(path),
    }
}

/// The items of a `{...}` group, from the text after its `{`: split at its own commas.
fn group_items(group: &str) -> Vec<&str> {
    let mut items = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                items.push(group[start..i].trim_start());
                break;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(group[start..i].trim_start());
                start = i + 1;
            }
            _ => {}
        }
    }
    items
}

fn is_within(module: &[String], ancestor: &[String]) -> bool {
    module.len() >= ancestor.len() && module[..ancestor.len()] == *ancestor
}

/// Each module's dependencies: the longest known module each path names, leaving out the crate
/// root and the module's own ancestors and descendants.
fn graph(modules: &BTreeMap<Module, String>) -> BTreeMap<Module, BTreeSet<Module>> {
    modules
        .iter()
        .map(|(module, code)| {
            let targets = paths(module, code)
                .into_iter()
                .filter_map(|path| {
                    (1..=path.len())
                        .rev()
                        .map(|n| path[..n].to_vec())
                        .find(|prefix| modules.contains_key(prefix))
                })
                .filter(|t| !is_within(t, module) && !is_within(module, t))
                .collect();
            (module.clone(), targets)
        })
        .collect()
}

/// The strongly connected components of more than one module (Tarjan's algorithm).
fn cycles(graph: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<Vec<String>> {
    struct Walk<'a> {
        graph: &'a BTreeMap<Module, BTreeSet<Module>>,
        index: BTreeMap<&'a Module, (usize, usize)>,
        stack: Vec<&'a Module>,
        found: Vec<Vec<String>>,
    }
    fn visit<'a>(w: &mut Walk<'a>, v: &'a Module) {
        let n = w.index.len();
        w.index.insert(v, (n, n));
        w.stack.push(v);
        let graph = w.graph;
        for t in graph.get(v).into_iter().flatten() {
            let Some(t) = graph.get_key_value(t).map(|(k, _)| k) else {
                continue;
            };
            if !w.index.contains_key(t) {
                visit(w, t);
                let low = w.index[t].1.min(w.index[v].1);
                w.index.get_mut(v).unwrap().1 = low;
            } else if w.stack.contains(&t) {
                let low = w.index[t].0.min(w.index[v].1);
                w.index.get_mut(v).unwrap().1 = low;
            }
        }
        if w.index[v].0 == w.index[v].1 {
            let at = w.stack.iter().position(|m| *m == v).unwrap();
            let component: Vec<String> = w.stack.drain(at..).map(|m| m.join("::")).collect();
            if component.len() > 1 {
                w.found.push(component);
            }
        }
    }
    let mut walk = Walk {
        graph,
        index: BTreeMap::new(),
        stack: Vec::new(),
        found: Vec::new(),
    };
    for v in graph.keys() {
        if !walk.index.contains_key(v) {
            visit(&mut walk, v);
        }
    }
    walk.found
}

fn library() -> BTreeMap<Module, BTreeSet<Module>> {
    let graph = graph(&sources(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src")));
    assert!(graph.len() > 50, "read only {} modules", graph.len());
    graph
}

#[test]
fn no_two_modules_depend_on_each_other() {
    let found = cycles(&library());
    assert!(
        found.is_empty(),
        "modules that depend on each other: {found:?}"
    );
}

/// The modules `from` reaches through its dependencies, `from` left out.
fn reached(graph: &BTreeMap<Module, BTreeSet<Module>>, from: &Module) -> BTreeSet<Module> {
    let mut seen = BTreeSet::new();
    let mut todo: Vec<&Module> = graph.get(from).into_iter().flatten().collect();
    while let Some(m) = todo.pop() {
        if seen.insert(m.clone()) {
            todo.extend(graph.get(m).into_iter().flatten());
        }
    }
    seen
}

/// The Vulkan backend (`backend::vulkan`) and the wgpu backend (`backend::wgpu`) reach, even
/// through the modules they share (the plan, the frame, the capture), nothing of each other.
#[test]
fn neither_backend_reaches_into_the_other() {
    let graph = library();
    let side = |m: &Module| match (m.first().map(String::as_str), m.get(1)) {
        (Some("backend"), Some(side)) => Some(side.clone()),
        _ => None,
    };
    assert!(
        graph.keys().filter_map(side).collect::<BTreeSet<_>>().len() == 2,
        "both backends are read"
    );
    let mut crossings = Vec::new();
    for module in graph.keys() {
        let Some(from) = side(module) else { continue };
        for target in reached(&graph, module) {
            if side(&target).is_some_and(|to| to != from) {
                crossings.push(format!("{} -> {}", module.join("::"), target.join("::")));
            }
        }
    }
    assert!(crossings.is_empty(), "{crossings:?}");
}

/// The check finds what it must: a cycle of three modules, one edge through a group import and
/// one through `super::`, and no cycle between a module and its own submodule.
#[test]
fn the_check_finds_a_cycle_made_on_purpose() {
    let module = |p: &str| -> Module { p.split("::").map(String::from).collect() };
    let modules: BTreeMap<Module, String> = [
        ("a", "use crate::{b::Thing, c};\nuse crate::a::child::X;"),
        ("a::child", "use super::Y;"),
        ("b", "pub fn f() -> super::c::Z { todo!() }"),
        ("c", "// crate::a in a comment is no edge\nuse crate::a::Y;"),
        ("d", "use crate::c::Z;"),
    ]
    .into_iter()
    .map(|(m, code)| (module(m), code_of(code)))
    .collect();
    let found = cycles(&graph(&modules));
    assert_eq!(found.len(), 1, "{found:?}");
    let mut cycle = found[0].clone();
    cycle.sort();
    assert_eq!(cycle, ["a", "b", "c"]);
    let without: BTreeMap<Module, String> = modules
        .into_iter()
        .map(|(m, code)| {
            let code = if m == module("c") {
                String::new()
            } else {
                code
            };
            (m, code)
        })
        .collect();
    assert!(cycles(&graph(&without)).is_empty());
}
