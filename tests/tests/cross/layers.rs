//! The layers of model-symbolic and model-core point one way: a module imports only
//! from its own layer and the layers before it (`docs/architecture.md` "model-core's
//! layers" and "model-symbolic's layers").
//!
//! Reads each crate's sources (standard library only, like `citations`): every path
//! that starts with `crate::` in code (comments are skipped, so a doc link may name a
//! later layer) is resolved to the layer it names, and a path into a later layer is an
//! offence, listed as `file:line: layer -> later layer`.

use std::fs;
use std::path::{Path, PathBuf};

/// model-symbolic's layers, first to last.
const SYMBOLIC_LAYERS: [&str; 4] = ["algebra", "mechanics", "codegen", "formats"];

/// model-symbolic's flat re-exports at the crate root (`crate::expr`, `crate::Expr`)
/// and the layer each comes from.
const SYMBOLIC_FLAT: [(&str, &str); 29] = [
    ("calculus", "algebra"),
    ("expr", "algebra"),
    ("num", "algebra"),
    ("print", "algebra"),
    ("simplify", "algebra"),
    ("trig", "algebra"),
    ("Expr", "algebra"),
    ("Symbol", "algebra"),
    ("SymbolKind", "algebra"),
    ("Num", "algebra"),
    ("equations", "mechanics"),
    ("kneed", "mechanics"),
    ("walker", "mechanics"),
    ("derive", "mechanics"),
    ("ChainSpec", "mechanics"),
    ("InertiaReference", "mechanics"),
    ("JointSpec", "mechanics"),
    ("Mechanics", "mechanics"),
    ("SegmentSpec", "mechanics"),
    ("compile", "codegen"),
    ("interpret", "codegen"),
    ("kneed_functions", "codegen"),
    ("lower", "codegen"),
    ("machine", "codegen"),
    ("program", "codegen"),
    ("declaration", "formats"),
    ("macro_source", "formats"),
    ("pinned", "formats"),
    ("walker_print", "formats"),
];

/// model-core's layers, first to last. `numeric/` needs nothing (so it comes before
/// `model/`, whose run-time model solves with its Cholesky factorisation); `data/`
/// needs only `model/` and `numeric/`.
const CORE_LAYERS: [&str; 10] = [
    "numeric",
    "model",
    "data",
    "integrate",
    "simulate",
    "gait",
    "walk",
    "analysis",
    "control",
    "study",
];

fn crate_src(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests crate lives inside the repository")
        .join(name)
        .join("src")
}

/// Every `.rs` file under `dir`, recursively, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).expect("source directory is readable") {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// The code of a line without its `//` comment (a `//` inside a string literal is rare
/// enough in these crates' `crate::` lines not to matter).
fn code_of(line: &str) -> &str {
    match line.find("//") {
        Some(i) => &line[..i],
        None => line,
    }
}

/// The first path segments after each `crate::` in `code`: `crate::a::b` gives `a`,
/// `crate::{a::x, B}` gives `a` and `B`.
fn crate_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let after = &rest[i + "crate::".len()..];
        if let Some(group) = after.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let head: String = item
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !head.is_empty() {
                    out.push(head);
                }
            }
        } else {
            let head: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !head.is_empty() {
                out.push(head);
            }
        }
        rest = after;
    }
    out
}

/// The offences in crate `name`: `layer_of` maps a path's first segment to its layer
/// (None: not a layer, e.g. a macro at the root).
fn offences(name: &str, layers: &[&str], layer_of: impl Fn(&str) -> Option<String>) -> Vec<String> {
    let src = crate_src(name);
    let rank = |l: &str| layers.iter().position(|x| *x == l);
    let mut found = Vec::new();
    for file in rust_files(&src) {
        let relative = file.strip_prefix(&src).expect("inside src");
        let Some(own) = relative
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .filter(|_| relative.components().count() > 1)
        else {
            continue; // lib.rs and other root files assemble the layers
        };
        let Some(own_rank) = rank(own) else {
            panic!("{name}/src/{own}/ is not a layer named in this test: add it in its place");
        };
        let text = fs::read_to_string(&file).expect("source is UTF-8");
        for (n, line) in text.lines().enumerate() {
            for head in crate_paths(code_of(line)) {
                let Some(target) = layer_of(&head) else {
                    continue;
                };
                let target_rank = rank(&target).expect("layer_of gives a listed layer");
                if target_rank > own_rank {
                    found.push(format!(
                        "{name}/src/{}:{}: {own} -> {target} (`crate::{head}`)",
                        relative.display(),
                        n + 1
                    ));
                }
            }
        }
    }
    found
}

#[test]
fn model_symbolic_imports_only_earlier_layers() {
    let found = offences("model-symbolic", &SYMBOLIC_LAYERS, |head| {
        if SYMBOLIC_LAYERS.contains(&head) {
            return Some(head.to_string());
        }
        let flat = SYMBOLIC_FLAT.iter().find(|(n, _)| *n == head);
        Some(flat.unwrap_or_else(|| panic!("`crate::{head}` in model-symbolic is neither a layer nor a flat re-export this test knows: add it to SYMBOLIC_FLAT")).1.to_string())
    });
    assert!(
        found.is_empty(),
        "imports into a later layer:\n{}",
        found.join("\n")
    );
}

#[test]
fn model_core_imports_only_earlier_layers() {
    let found = offences("model-core", &CORE_LAYERS, |head| {
        CORE_LAYERS.contains(&head).then(|| head.to_string())
    });
    assert!(
        found.is_empty(),
        "imports into a later layer:\n{}",
        found.join("\n")
    );
}

#[test]
fn a_path_into_a_later_layer_is_found() {
    assert_eq!(
        crate_paths("use crate::codegen::lower::Lowering;"),
        ["codegen"]
    );
    assert_eq!(
        crate_paths("use crate::{Expr, algebra::num::Num};"),
        ["Expr", "algebra"]
    );
    assert_eq!(code_of("let x = 1; // crate::formats"), "let x = 1; ");
    assert!(crate_paths(code_of("/// see [`crate::formats::pinned`]")).is_empty());
}
