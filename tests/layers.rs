//! The import graph of src/: layers point one way and no file imports itself back.
//!
//! Every `crate::a::b::...` and `super::...` path in a file of src/ (comments and string
//! literals left out) is resolved to the file of the longest module prefix that exists, which
//! gives an edge file -> file. A `mod.rs` naming its own submodules (declaring or re-exporting
//! them) is not an edge. Two checks:
//! - no edge runs upward in the layers model <- sample <- engine <- analysis <- render <-
//!   figures <- cli (leaves such as `error`, `numeric` and `process` sit below all; `config`
//!   reads into sample's types, `explore` is a front end beside `cli`);
//! - no circle among files.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The rank of a top-level module: an edge may only go to a lower or equal rank.
fn rank(top: &str) -> Option<u32> {
    Some(match top {
        "error" | "numeric" | "process" | "inputs" => 0,
        "model" => 1,
        "sample" => 2,
        "config" => 3,
        "engine" => 4,
        "analysis" => 5,
        "render" => 6,
        "figures" => 7,
        "cli" | "explore" => 8,
        "lib" => return None,
        other => panic!("src/{other}: a top-level module without a layer (add it to rank)"),
    })
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file: src/engine/gpu/mod.rs -> [engine, gpu].
fn module_of(rel: &str) -> Vec<String> {
    let mut p: Vec<String> = rel
        .trim_end_matches(".rs")
        .split('/')
        .map(String::from)
        .collect();
    if p.last().is_some_and(|l| l == "mod") {
        p.pop();
    }
    if p == ["lib"] {
        p.clear();
    }
    p
}

/// The file of the longest prefix of `segs` that is a module of src/.
fn resolve(segs: &[String]) -> Option<String> {
    for n in (1..=segs.len()).rev() {
        let base = segs[..n].join("/");
        for c in [format!("{base}.rs"), format!("{base}/mod.rs")] {
            if src().join(&c).is_file() {
                return Some(c);
            }
        }
    }
    None
}

/// The text without comments, string and char literals (so that a path in a doc comment or a
/// message is not an import).
fn code_only(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = String::with_capacity(s.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' && b.get(i + 2) == Some(&b'\'') {
            i += 3;
        } else if b[i] == b'\'' && b.get(i + 1) == Some(&b'\\') {
            i += 2;
            while i < b.len() && b[i] != b'\'' {
                i += 1;
            }
            i += 1;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths a `use` tree or expression path names after `start` (the text after `crate::`
/// or after the `super::`s): `a::b::{c, d::e}` gives [a,b,c] and [a,b,d,e].
fn paths_at(text: &str, prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    let mut segs = prefix;
    let mut rest = text;
    loop {
        let ident: String = rest.chars().take_while(|&c| is_ident(c)).collect();
        if ident.is_empty() {
            if let Some(inner) = rest.strip_prefix('{') {
                // A group: split at top-level commas up to the matching brace.
                let mut depth = 0;
                let mut start = 0;
                for (i, c) in inner.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => {
                            paths_at(inner[start..i].trim(), segs.clone(), out);
                            return;
                        }
                        '}' => depth -= 1,
                        ',' if depth == 0 => {
                            paths_at(inner[start..i].trim(), segs.clone(), out);
                            start = i + 1;
                        }
                        _ => {}
                    }
                }
            }
            out.push(segs);
            return;
        }
        rest = &rest[ident.len()..];
        if ident != "self" {
            segs.push(ident);
        }
        match rest.strip_prefix("::") {
            Some(r) => rest = r,
            None => {
                out.push(segs);
                return;
            }
        }
    }
}

/// Edges file -> file (paths relative to src/).
fn edges() -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rs_files(&src(), &mut files);
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let rel = f
            .strip_prefix(src())
            .unwrap()
            .to_str()
            .unwrap()
            .replace('\\', "/");
        if rel == "main.rs" {
            continue;
        }
        let here = module_of(&rel);
        let code = code_only(&std::fs::read_to_string(&f).unwrap());
        let mut paths = Vec::new();
        let mut at = 0;
        while at < code.len() {
            let rest = &code[at..];
            let before = code[..at].chars().next_back();
            if before.is_some_and(is_ident) {
                at += rest.chars().next().unwrap().len_utf8();
                continue;
            }
            if let Some(r) = rest.strip_prefix("crate::") {
                paths_at(r, Vec::new(), &mut paths);
                at += 7;
            } else if rest.starts_with("super::") {
                let mut r = rest;
                let mut up = 0;
                while let Some(x) = r.strip_prefix("super::") {
                    r = x;
                    up += 1;
                }
                let base = here[..here.len().saturating_sub(up)].to_vec();
                paths_at(r, base, &mut paths);
                at += 7 * up;
            } else {
                at += rest.chars().next().unwrap().len_utf8();
            }
        }
        let dir = rel.trim_end_matches("mod.rs");
        let own_children = |t: &str| rel.ends_with("mod.rs") && t.starts_with(dir) && t != rel;
        let set = g.entry(rel.clone()).or_default();
        for p in paths {
            if let Some(t) = resolve(&p) {
                if t != rel && !own_children(&t) && rel != "lib.rs" {
                    set.insert(t);
                }
            }
        }
    }
    g
}

fn top(file: &str) -> &str {
    file.split('/').next().unwrap().trim_end_matches(".rs")
}

#[test]
fn no_import_runs_up_the_layers() {
    let mut bad = Vec::new();
    for (f, ts) in edges() {
        let Some(rf) = rank(top(&f)) else { continue };
        for t in ts {
            let Some(rt) = rank(top(&t)) else { continue };
            if rt > rf {
                bad.push(format!("src/{f} -> src/{t}"));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "imports against the layers:\n{}",
        bad.join("\n")
    );
}

#[test]
fn no_circle_among_files() {
    let g = edges();
    // Tarjan's strongly connected components; a component of more than one file is a circle.
    struct S<'a> {
        g: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        circles: Vec<Vec<&'a str>>,
    }
    fn visit<'a>(s: &mut S<'a>, v: &'a str) {
        let i = s.index.len();
        s.index.insert(v, i);
        s.low.insert(v, i);
        s.stack.push(v);
        s.on.insert(v);
        if let Some(ts) = s.g.get(v) {
            for w in ts {
                if !s.index.contains_key(w.as_str()) {
                    visit(s, w);
                    let lw = s.low[w.as_str()];
                    let lv = s.low.get_mut(v).unwrap();
                    *lv = (*lv).min(lw);
                } else if s.on.contains(w.as_str()) {
                    let iw = s.index[w.as_str()];
                    let lv = s.low.get_mut(v).unwrap();
                    *lv = (*lv).min(iw);
                }
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = s.stack.pop().unwrap();
                s.on.remove(w);
                comp.push(w);
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.circles.push(comp);
            }
        }
    }
    let mut s = S {
        g: &g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        circles: Vec::new(),
    };
    for v in g.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    let circles: Vec<String> = s.circles.iter().map(|c| c.join(" <-> ")).collect();
    assert!(
        circles.is_empty(),
        "circles of imports:\n{}",
        circles.join("\n")
    );
}

/// The path reader sees use groups, comments and strings as it should.
#[test]
fn the_path_reader_finds_use_groups_and_super() {
    let mut out = Vec::new();
    paths_at("engine::{cpu::{a, b}, lanes}, x", Vec::new(), &mut out);
    let want: Vec<Vec<String>> = [
        vec!["engine", "cpu", "a"],
        vec!["engine", "cpu", "b"],
        vec!["engine", "lanes"],
    ]
    .iter()
    .map(|v| v.iter().map(|s| s.to_string()).collect())
    .collect();
    assert_eq!(out, want);
    assert_eq!(code_only("a // crate::x\n\"crate::y\" b"), "a \n\"\" b");
    assert_eq!(
        resolve(&["engine".into(), "cpu".into(), "monte_carlo".into()]).as_deref(),
        Some("engine/cpu.rs")
    );
}
