//! Every citation in the repository points somewhere, and nothing points outside it.
//!
//! Walks the repository's text files (from this crate's parent directory, skipping
//! `target/`, `.git/` and what `.gitignore` excludes) and checks:
//!
//! - (a) every cited repository path exists: `docs/<name>.md`, `fixtures/<path>`,
//!   `tests/<path>` and `model-<crate>/<path>` written in prose, comments or code
//!   (a `*` in the last component is a pattern that must match at least one file);
//! - (b) every `docs/<name>.md "Section"` citation names a heading of that file;
//! - (c) every `docs/paper-notes.md item N` citation names an item of that file (a
//!   heading whose text starts with `N.`);
//! - (d) no file names a build machine's absolute path or the team's notes outside the
//!   repository.
//!
//! A citation broken over two comment lines is read as one. This file's own made-up
//! citations (the checker's test cases) are exempt from (a)-(c), not from (d). A failure
//! lists each offence as `file:line: what`. Standard library only.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// Top-level directories and files that are not part of the repository's text (the
/// build directory, git's own, and the `.gitignore` entries, among them the Python
/// tests' virtual environment).
const SKIPPED_TOP: [&str; 4] = ["target", ".git", "report", ".venv"];
/// Deeper paths that a `.gitignore` excludes (the peer benchmark's own build directory;
/// the SciPy comparison's virtual environment, which `benches/scipy/.gitignore`
/// excludes; the Python package's own build directory). A directory ignored elsewhere
/// must be added here.
const SKIPPED_PATHS: [&str; 3] = [
    "benches/peers/target",
    "benches/scipy/.venv",
    "model-py/target",
];
/// File-name endings that `.gitignore` excludes anywhere.
const SKIPPED_SUFFIXES: [&str; 2] = [".snap.new", ".pending-snap"];

/// Strings that must appear nowhere: absolute paths of a build machine and the team's
/// notes outside the repository. Assembled from pieces so that this file does not
/// trip its own check.
fn forbidden() -> Vec<String> {
    vec![
        format!("/{}/", "work"),
        format!("/{}/", "home"),
        format!("/{}/", "Users"),
        format!("C:{}", '\\'),
        format!("../{}", "shared"),
    ]
}

fn repository_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests crate lives inside the repository")
        .to_path_buf()
}

/// The repository's text files, as paths relative to the root with `/` separators,
/// and their contents. Files that are not UTF-8 or contain NUL (the C3D trial) are
/// binary and skipped.
fn text_files(root: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let mut entries: Vec<_> = fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
            .map(|e| e.expect("directory entry").path())
            .collect();
        entries.sort();
        for path in entries {
            let rel = relative(root, &path);
            if (dir == root && SKIPPED_TOP.contains(&rel.as_str()))
                || SKIPPED_PATHS.contains(&rel.as_str())
            {
                continue;
            }
            if path.is_dir() {
                if !ignores_itself(&path) {
                    stack.push(path);
                }
                continue;
            }
            if SKIPPED_SUFFIXES.iter().any(|s| rel.ends_with(s)) {
                continue;
            }
            let Ok(bytes) = fs::read(&path) else { continue };
            if bytes.contains(&0) {
                continue;
            }
            if let Ok(text) = String::from_utf8(bytes) {
                out.push((rel, text));
            }
        }
    }
    out.sort();
    out
}

/// A directory whose own `.gitignore` ignores everything in it: the caches that pytest,
/// mypy and the like make wherever they run (`.pytest_cache`, `.mypy_cache`).
fn ignores_itself(dir: &Path) -> bool {
    fs::read_to_string(dir.join(".gitignore"))
        .is_ok_and(|text| text.lines().map(str::trim).any(|line| line == "*"))
}

fn relative(root: &Path, path: &Path) -> String {
    let rel = path.strip_prefix(root).expect("path under the root");
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// Characters a cited path is made of.
fn is_path_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '/' | '.' | '_' | '-' | '*')
}

/// Repository paths cited on one line: tokens that start (at a word boundary, not
/// inside a longer path or a URL) with `docs/`, `fixtures/`, `tests/` or
/// `model-<name>/`. Sentence punctuation at the end is not part of the path.
fn cited_paths(line: &str) -> Vec<String> {
    let chars: Vec<(usize, char)> = line.char_indices().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let (start, c) = chars[i];
        let boundary = i == 0 || !is_path_char(chars[i - 1].1);
        if !(boundary && c.is_ascii_alphanumeric()) {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len() && is_path_char(chars[j].1) {
            j += 1;
        }
        let end = chars.get(j).map_or(line.len(), |&(k, _)| k);
        let token = line[start..end].trim_end_matches(['.', ',']);
        let root = token.split('/').next().unwrap_or("");
        let is_crate = root.starts_with("model-") && root.len() > "model-".len();
        if token.contains('/') && (matches!(root, "docs" | "fixtures" | "tests") || is_crate) {
            out.push(token.to_string());
        }
        i = j.max(i + 1);
    }
    out
}

/// Does the cited path exist? A `*` in the last component is a pattern (`tests/ui/*.rs`).
fn path_exists(root: &Path, cited: &str) -> bool {
    let (dir, name) = match cited.trim_end_matches('/').rsplit_once('/') {
        Some(p) => p,
        None => ("", cited),
    };
    if dir.contains('*') {
        return false;
    }
    if !name.contains('*') {
        return root.join(cited).exists();
    }
    let (prefix, suffix) = name.split_once('*').expect("contains *");
    if suffix.contains('*') {
        return false;
    }
    fs::read_dir(root.join(dir)).is_ok_and(|entries| {
        entries.filter_map(Result::ok).any(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.len() >= prefix.len() + suffix.len() && n.starts_with(prefix) && n.ends_with(suffix)
        })
    })
}

/// A file as running prose: each line without its leading comment markers (`//!`,
/// `///`, `//`, `#`, `*`), joined by spaces, so that a citation broken over two comment
/// lines reads as one. Returns the text and the byte offset at which each line starts.
fn prose(text: &str) -> (String, Vec<usize>) {
    let mut joined = String::new();
    let mut starts = Vec::new();
    for line in text.lines() {
        starts.push(joined.len());
        let mut rest = line.trim_start();
        for marker in ["//!", "///", "//", "#", "*"] {
            if let Some(r) = rest.strip_prefix(marker) {
                rest = r.trim_start_matches(['#', '!', '/']).trim_start();
                break;
            }
        }
        joined.push_str(rest);
        joined.push(' ');
    }
    (joined, starts)
}

/// 1-based line number of byte `offset` of the prose.
fn line_of(starts: &[usize], offset: usize) -> usize {
    starts.partition_point(|&s| s <= offset)
}

/// What a citation of a document section or item refers to.
#[derive(Debug, PartialEq)]
enum Reference {
    /// `docs/x.md "Section"`.
    Section(String),
    /// `docs/x.md item N`.
    Item(u32),
}

/// The section or item cited right after a document path: skips a closing backtick, a
/// comma and spaces, then reads `"Section"` (also `\"Section\"` inside a Rust string)
/// or `item N`. The quote must be preceded by a space, so that the end of a string
/// literal right after the path is not read as a section name.
fn reference_after(rest: &str) -> Option<Reference> {
    let rest = rest.strip_prefix('`').unwrap_or(rest);
    let rest = rest.strip_prefix(',').unwrap_or(rest);
    let trimmed = rest.trim_start();
    if trimmed.len() == rest.len() {
        return None;
    }
    if let Some(after) = trimmed.strip_prefix("item") {
        let digits: String = after
            .trim_start()
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        let starts_with_space = after.starts_with(char::is_whitespace);
        return match (starts_with_space, digits.parse()) {
            (true, Ok(n)) => Some(Reference::Item(n)),
            _ => None,
        };
    }
    let quoted = trimmed.strip_prefix('\\').unwrap_or(trimmed);
    let body = quoted.strip_prefix('"')?;
    let end = body.find('"')?;
    let name = body[..end].trim_end_matches('\\');
    let name = name.split_whitespace().collect::<Vec<_>>().join(" ");
    (!name.is_empty()).then_some(Reference::Section(name))
}

/// Headings of a Markdown document (text after the `#`s, trimmed), skipping code blocks.
fn headings(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut in_code = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if hashes > 0 && line[hashes..].starts_with(' ') {
            out.insert(line[hashes..].trim().to_string());
        }
    }
    out
}

/// Item numbers of a document: headings whose text starts with `N.`.
fn items(headings: &BTreeSet<String>) -> BTreeSet<u32> {
    headings
        .iter()
        .filter_map(|h| {
            let (number, _) = h.split_once('.')?;
            number.parse().ok()
        })
        .collect()
}

/// This file: its made-up broken citations (the checker's own test cases) are not
/// checked as citations; it is checked for outside paths like every other file.
const THIS_FILE: &str = "tests/tests/cross/citations.rs";

/// Every offence in the files, as `file:line: what`.
fn offences(root: &Path, files: &[(String, String)]) -> Vec<String> {
    let forbidden = forbidden();
    let mut out = Vec::new();
    for (file, text) in files {
        for (n, line) in text.lines().enumerate() {
            for bad in &forbidden {
                if line.contains(bad.as_str()) {
                    out.push(format!(
                        "{file}:{}: names `{bad}`, outside the repository",
                        n + 1
                    ));
                }
            }
        }
        if file == THIS_FILE {
            continue;
        }
        for (n, line) in text.lines().enumerate() {
            for cited in cited_paths(line) {
                if !path_exists(root, &cited) {
                    out.push(format!(
                        "{file}:{}: cites `{cited}`, which does not exist",
                        n + 1
                    ));
                }
            }
        }
        let (joined, starts) = prose(text);
        for (offset, _) in joined.match_indices("docs/") {
            if offset > 0 && joined[..offset].ends_with(|c: char| is_path_char(c)) {
                continue;
            }
            let Some(len) = joined[offset..].find(".md").map(|k| k + ".md".len()) else {
                continue;
            };
            let doc = &joined[offset..offset + len];
            if !doc["docs/".len()..doc.len() - ".md".len()]
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            {
                continue;
            }
            let Ok(doc_text) = fs::read_to_string(root.join(doc)) else {
                continue; // reported by the path check above
            };
            let line = line_of(&starts, offset);
            let doc_headings = headings(&doc_text);
            match reference_after(&joined[offset + len..]) {
                Some(Reference::Section(name)) if !doc_headings.contains(&name) => out.push(
                    format!("{file}:{line}: cites {doc} \"{name}\", which has no such heading"),
                ),
                Some(Reference::Item(n)) if !items(&doc_headings).contains(&n) => out.push(
                    format!("{file}:{line}: cites {doc} item {n}, which has no such item"),
                ),
                _ => {}
            }
        }
    }
    out
}

#[test]
fn every_citation_points_somewhere_inside_the_repository() {
    let root = repository_root();
    let files = text_files(&root);
    assert!(
        files.iter().any(|(f, _)| f == "README.md") && files.len() > 50,
        "the walk from {} found only {} text files",
        root.display(),
        files.len()
    );
    let offences = offences(&root, &files);
    assert!(
        offences.is_empty(),
        "{} broken or outside citation(s):\n{}",
        offences.len(),
        offences.join("\n")
    );
}

#[test]
fn the_documents_cited_by_the_code_have_their_sections_and_items() {
    let root = repository_root();
    let conventions = headings(&fs::read_to_string(root.join("docs/conventions.md")).unwrap());
    for section in ["Units", "Angles", "Gait numbers", "Fitting"] {
        assert!(
            conventions.contains(section),
            "docs/conventions.md lacks \"{section}\""
        );
    }
    let notes = headings(&fs::read_to_string(root.join("docs/paper-notes.md")).unwrap());
    assert_eq!(
        items(&notes),
        (0..=7).collect::<BTreeSet<u32>>(),
        "paper-notes items"
    );
}

/// The checker itself, on made-up files: each kind of offence is caught and named with
/// its file and line, and the correct forms pass.
#[test]
fn the_checker_catches_each_kind_of_offence() {
    let root = repository_root();
    let file = |text: &str| vec![("example.rs".to_string(), text.to_string())];
    let clean = "//! See docs/conventions.md \"Gait\n//! numbers\" and `docs/paper-notes.md`, item 6;\n\
                 //! `fixtures/populations.toml`, `tests/ui/*.stderr`, model-core/src/gait/fit.rs.\n\
                 let s = \"(docs/conventions.md)\"; // a string ending at the path\n";
    assert_eq!(offences(&root, &file(clean)), Vec::<String>::new());

    let cases = [
        (
            "// docs/conventions.md \"Gait numbrs\"",
            "example.rs:1: cites docs/conventions.md \"Gait numbrs\"",
        ),
        (
            "x\n// docs/paper-notes.md item 8",
            "example.rs:2: cites docs/paper-notes.md item 8",
        ),
        (
            "// `docs/nowhere.md`",
            "example.rs:1: cites `docs/nowhere.md`",
        ),
        (
            "// `model-core/src/gone.rs`",
            "example.rs:1: cites `model-core/src/gone.rs`",
        ),
        (
            "// fixtures/missing.toml.",
            "example.rs:1: cites `fixtures/missing.toml`",
        ),
        ("// tests/ui/*.xyz", "example.rs:1: cites `tests/ui/*.xyz`"),
    ];
    for (text, expected) in cases {
        let found = offences(&root, &file(text));
        assert!(
            found.len() == 1 && found[0].starts_with(expected),
            "{text:?}: {found:?}"
        );
    }
    for bad in forbidden() {
        let found = offences(&root, &file(&format!("a\nb {bad}x")));
        assert!(
            found.len() == 1 && found[0].starts_with("example.rs:2: names"),
            "{bad}: {found:?}"
        );
    }
}
