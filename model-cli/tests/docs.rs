//! The documents' examples cannot go stale: every command example in `README.md` and
//! in `docs/*.md` runs here, and its output must be what the document shows.
//!
//! An example is a ` ```console ` block in trycmd's format (trycmd is the crate cargo
//! and clap check their own documentation with): `$ limb ...` lines, each followed by
//! the output it prints, `...` for lines left out, `[..]` for a run-dependent part of
//! a line (a time), and `? 2` for an exit status other than 0. Output is compared as
//! text, so a number matches to the digits the document shows.
//!
//! Each document is copied into a scratch directory of its own, beside the files it
//! writes out in ` ```toml file=NAME ` blocks (the tour's model file) and a link to the
//! repository's `fixtures/`, and trycmd runs it there; so a document's commands use its
//! own files by the names it gives them and cannot write into the repository.
//!
//! `LIMB_DOCS_OVERWRITE=1 cargo test -p model-cli --test docs` rewrites the documents
//! with the outputs the commands print now (trycmd's overwrite mode, copied back), for
//! a change that is meant to change them; review the diff before committing it.

use std::fs;
use std::path::{Path, PathBuf};

fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("model-cli lives inside the repository")
        .to_path_buf()
}

/// `README.md` and every `docs/*.md`, as paths relative to the repository.
fn documents() -> Vec<PathBuf> {
    let root = repository();
    let mut docs: Vec<PathBuf> = fs::read_dir(root.join("docs"))
        .expect("docs/ is readable")
        .map(|e| e.expect("docs/ entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .map(|p| p.strip_prefix(&root).expect("inside").to_path_buf())
        .collect();
    docs.sort();
    docs.insert(0, PathBuf::from("README.md"));
    docs
}

/// A fenced block: its info string, its first line's number (1-based) and its lines.
struct Block {
    info: String,
    line: usize,
    body: Vec<String>,
}

/// The fenced blocks of a Markdown text (``` fences; a longer or tilde fence opens a
/// block that only the same fence closes).
fn blocks(text: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<(String, Block)> = None;
    for (n, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        let fence: String = trimmed
            .chars()
            .take_while(|c| *c == '`' || *c == '~')
            .collect();
        match &mut open {
            Some((f, block)) => {
                if fence.len() >= 3 && fence.starts_with(f.as_str()) && trimmed.trim() == fence {
                    out.push(open.take().expect("open").1);
                } else {
                    block.body.push(line.to_string());
                }
            }
            None if fence.len() >= 3 => {
                open = Some((
                    fence.clone(),
                    Block {
                        info: trimmed[fence.len()..].trim().to_string(),
                        line: n + 1,
                        body: Vec::new(),
                    },
                ));
            }
            None => {}
        }
    }
    out
}

/// The file a ` ```toml file=NAME ` block writes, if it is one.
fn file_of(info: &str) -> Option<&str> {
    info.split_whitespace()
        .find_map(|w| w.strip_prefix("file="))
}

/// A scratch copy of document `doc` with its files and `fixtures/`, ready for trycmd.
fn stage(doc: &Path, scratch: &Path) -> PathBuf {
    let root = repository();
    let dir = scratch.join(doc.with_extension("").to_string_lossy().replace('/', "-"));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).expect("scratch directory");
    let text = fs::read_to_string(root.join(doc)).expect("document is readable");
    for block in blocks(&text) {
        if let Some(name) = file_of(&block.info) {
            assert!(
                !name.contains('/') && !name.starts_with('.'),
                "{}:{}: file={name} must be a plain file name",
                doc.display(),
                block.line
            );
            fs::write(dir.join(name), block.body.join("\n") + "\n").expect("writing the file");
        }
    }
    #[cfg(unix)]
    std::os::unix::fs::symlink(root.join("fixtures"), dir.join("fixtures"))
        .expect("linking fixtures/");
    let copy = dir.join(doc.file_name().expect("a file"));
    fs::write(&copy, text).expect("copying the document");
    copy
}

#[test]
fn every_example_prints_what_its_document_shows() {
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join("docs");
    let overwrite = std::env::var_os("LIMB_DOCS_OVERWRITE").is_some();
    let staged: Vec<(PathBuf, PathBuf)> = documents()
        .into_iter()
        .map(|doc| {
            let copy = stage(&doc, &scratch);
            (doc, copy)
        })
        .collect();
    if overwrite {
        std::env::set_var("TRYCMD", "overwrite");
    }
    // One document at a time, each run from its own directory (the commands' working
    // directory is this process's): no other test of this binary reads the working
    // directory.
    let failed: Vec<String> = staged
        .iter()
        .filter(|(_, copy)| {
            std::env::set_current_dir(copy.parent().expect("staged in a directory"))
                .expect("entering the scratch directory");
            std::panic::catch_unwind(|| {
                trycmd::TestCases::new()
                    .register_bin("limb", Path::new(env!("CARGO_BIN_EXE_limb")))
                    .env("LIMB_PROGRESS", "0")
                    .env("NO_COLOR", "1")
                    .case(copy)
                    .run();
            })
            .is_err()
        })
        .map(|(doc, _)| doc.display().to_string())
        .collect();
    if overwrite {
        for (doc, copy) in &staged {
            fs::copy(copy, repository().join(doc)).expect("copying back");
        }
    }
    assert!(
        failed.is_empty(),
        "examples that no longer print what their document shows (diffs above): {}",
        failed.join(", ")
    );
}

#[test]
fn every_command_example_is_a_checked_console_block() {
    let root = repository();
    let mut unchecked = Vec::new();
    for doc in documents() {
        let text = fs::read_to_string(root.join(&doc)).expect("document is readable");
        for block in blocks(&text) {
            let checked = block.info.split([' ', ',']).next() == Some("console");
            if checked {
                continue;
            }
            for (k, line) in block.body.iter().enumerate() {
                let l = line.trim_start().trim_start_matches("$ ");
                if l.starts_with("limb ") {
                    unchecked.push(format!(
                        "{}:{}: `{}` is a command example outside a ```console block, so nothing checks it",
                        doc.display(),
                        block.line + 1 + k,
                        line.trim()
                    ));
                }
            }
        }
    }
    assert!(unchecked.is_empty(), "{}", unchecked.join("\n"));
}

#[test]
fn blocks_and_files_are_read_as_written() {
    let text = "a\n```toml file=my-leg.toml\nx = 1\n```\n````md\n```console\n````\n";
    let b = blocks(text);
    assert_eq!(b.len(), 2);
    assert_eq!(file_of(&b[0].info), Some("my-leg.toml"));
    assert_eq!(b[0].body, ["x = 1"]);
    assert_eq!(b[1].body, ["```console"]);
}
