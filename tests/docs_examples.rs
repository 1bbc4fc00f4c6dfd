//! Every example of `README.md` and `docs/**/*.md` is run, so that none rots.
//!
//! Each fenced block carries an info string (an unlabelled fence is an error):
//!
//! | info string | what this harness does |
//! |---|---|
//! | `sh` | runs it with `sh -e` in a fresh temporary folder holding a copy of the repository's `examples/`, with this build's `nppf` first on `PATH` (so a block reads as typed at the repository's root after `cargo install --path .`); it must exit 0 |
//! | `sh slow` | the same, but only in the ignored test (`cargo test --release --test docs_examples -- --ignored`): over about 20 s |
//! | `sh no-run` | not run: setup and test commands only (`cargo`, `pip`, `python3 -m venv`, `sh python/test.sh`, ...), which is checked |
//! | `toml system`, `toml design`, `toml structure` | a whole file of that kind: read by `nppf frf --system FILE --harmonics 1`, `nppf tune --config FILE`, `nppf modes --structure FILE` |
//! | `toml fragment` | part of a file, not checked |
//! | `python`, `python slow`, `python no-run` | run by `python/tests/test_docs.py` (`sh python/test.sh`) |
//! | `rust` | doctests of `nppf-api` (`cargo test -p nppf-api --doc`) |
//! | `text` | output shown, not run |

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

struct Block {
    file: PathBuf,
    line: usize,
    lang: String,
    tags: Vec<String>,
    text: String,
}

impl Block {
    fn place(&self) -> String {
        let rel = self.file.strip_prefix(root()).unwrap_or(&self.file);
        format!("{}:{}", rel.display(), self.line)
    }

    fn is(&self, lang: &str, tags: &[&str]) -> bool {
        self.lang == lang
            && self
                .tags
                .iter()
                .map(String::as_str)
                .eq(tags.iter().copied())
    }
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn markdown_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "md") {
                out.push(p);
            }
        }
    }
    let mut files = vec![root().join("README.md")];
    walk(&root().join("docs"), &mut files);
    files
}

/// The fenced blocks of one Markdown file (fences may be indented, as in lists).
fn blocks_of(file: &Path) -> Vec<Block> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut out = Vec::new();
    let mut open: Option<(usize, String, Vec<String>, String)> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        match open.take() {
            None => {
                if let Some(info) = trimmed.strip_prefix("```") {
                    let mut words = info.split_whitespace().map(str::to_string);
                    let lang = words.next().unwrap_or_default();
                    open = Some((i + 1, lang, words.collect(), String::new()));
                }
            }
            Some((start, lang, tags, mut body)) => {
                if trimmed.starts_with("```") {
                    out.push(Block {
                        file: file.to_path_buf(),
                        line: start,
                        lang,
                        tags,
                        text: body,
                    });
                } else {
                    body.push_str(line);
                    body.push('\n');
                    open = Some((start, lang, tags, body));
                }
            }
        }
    }
    assert!(
        open.is_none(),
        "{}: a fence is never closed",
        file.display()
    );
    out
}

fn all_blocks() -> Vec<Block> {
    markdown_files().iter().flat_map(|f| blocks_of(f)).collect()
}

/// The commands a `sh no-run` block may hold: building, installing and testing, nothing
/// else (`cargo run --release -- design` builds the program: the same run as `nppf design`,
/// which the README's design example runs).
const SETUP_COMMANDS: &[&str] = &[
    "cargo run --release -- design",
    "cargo install",
    "cargo test",
    "cargo build",
    "cargo run --release --example",
    "cargo bench",
    "python3 -m venv",
    ". .venv/bin/activate",
    "pip install",
    "python -c",
    "sh python/test.sh",
    // The Python examples: run by python/tests/test_examples.py (they need the package).
    "python examples/python/",
    "sh docs/regenerate.sh",
    "sh fuzz/run.sh",
    "git clone",
    "cd ",
];

#[test]
fn every_block_is_labelled_and_no_run_only_sets_up() {
    let blocks = all_blocks();
    assert!(blocks.len() > 20, "only {} blocks found", blocks.len());
    let mut wrong = Vec::new();
    for b in &blocks {
        let known = match b.lang.as_str() {
            "sh" | "python" => {
                b.tags.is_empty() || b.is(&b.lang, &["slow"]) || b.is(&b.lang, &["no-run"])
            }
            "toml" => ["system", "design", "structure", "fragment"]
                .iter()
                .any(|t| b.is("toml", &[t])),
            "rust" => b.tags.iter().all(|t| t == "no_run"),
            "text" => b.tags.is_empty(),
            _ => false,
        };
        if !known {
            wrong.push(format!(
                "{}: unknown info string `{} {}` (see tests/docs_examples.rs)",
                b.place(),
                b.lang,
                b.tags.join(" ")
            ));
        }
        if b.lang == "sh" && b.is("sh", &["no-run"]) {
            for line in b.text.lines() {
                let command = line.split(" #").next().unwrap_or("").trim();
                let command = command.trim_start_matches("&& ");
                if command.is_empty() || command.starts_with('#') {
                    continue;
                }
                for part in command.split("&&").map(str::trim) {
                    if !SETUP_COMMANDS.iter().any(|p| part.starts_with(p)) {
                        wrong.push(format!(
                            "{}: `{part}` in a `sh no-run` block is not a setup or test command: \
                             let it run (```sh) or mark it ```sh slow",
                            b.place()
                        ));
                    }
                }
            }
        }
    }
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
}

static FOLDERS: AtomicUsize = AtomicUsize::new(0);

/// A fresh folder holding a copy of `examples/`.
fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "nppf-docs-{}-{}",
        std::process::id(),
        FOLDERS.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    copy_dir(&root().join("examples"), &dir.join("examples"));
    dir
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let target = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &target);
        } else {
            std::fs::copy(&p, &target).unwrap();
        }
    }
}

/// Runs `script` with `sh -e` in a fresh folder; `Err` with its output when it fails.
fn run_script(script: &str, extra: Option<(&str, &str)>) -> Result<f64, String> {
    let dir = scratch();
    if let Some((name, contents)) = extra {
        std::fs::write(dir.join(name), contents).unwrap();
    }
    std::fs::write(dir.join("block.sh"), script).unwrap();
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_nppf"));
    let path = std::env::join_paths(std::iter::once(bin.parent().unwrap().to_path_buf()).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .unwrap();
    let start = Instant::now();
    let out = Command::new("sh")
        .arg("-e")
        .arg("block.sh")
        .current_dir(&dir)
        .env("PATH", path)
        .output()
        .expect("sh runs");
    let seconds = start.elapsed().as_secs_f64();
    if out.status.success() {
        let _ = std::fs::remove_dir_all(&dir);
        Ok(seconds)
    } else {
        let tail = |b: &[u8]| {
            let s = String::from_utf8_lossy(b);
            let lines: Vec<&str> = s.lines().collect();
            lines[lines.len().saturating_sub(15)..].join("\n")
        };
        Err(format!(
            "{}\nstdout:\n{}\nstderr:\n{}\n(left in {})",
            out.status,
            tail(&out.stdout),
            tail(&out.stderr),
            dir.display()
        ))
    }
}

/// The script that checks a block: the block itself, or for a whole TOML file the command
/// that reads it.
fn script_of(b: &Block) -> Option<(String, Option<(&'static str, String)>)> {
    let check = |file: &'static str, command: &str| {
        Some((command.to_string(), Some((file, b.text.clone()))))
    };
    match (b.lang.as_str(), b.tags.first().map(String::as_str)) {
        ("sh", None | Some("slow")) => Some((b.text.clone(), None)),
        ("toml", Some("system")) => check(
            "system.toml",
            "nppf frf --system system.toml --harmonics 1 > /dev/null\n",
        ),
        ("toml", Some("design")) => check(
            "design.toml",
            "nppf tune --config design.toml > /dev/null\n",
        ),
        ("toml", Some("structure")) => check(
            "structure.toml",
            "nppf modes --structure structure.toml > /dev/null\n",
        ),
        _ => None,
    }
}

fn run_blocks(slow: bool) {
    let blocks: Vec<Block> = all_blocks()
        .into_iter()
        .filter(|b| b.tags.iter().any(|t| t == "slow") == slow)
        .collect();
    let mut failed = Vec::new();
    let mut ran = 0;
    for b in &blocks {
        let Some((script, extra)) = script_of(b) else {
            continue;
        };
        ran += 1;
        match run_script(&script, extra.as_ref().map(|(n, c)| (*n, c.as_str()))) {
            Ok(s) => eprintln!("{:6.1} s  {}", s, b.place()),
            Err(e) => failed.push(format!(
                "{} `{} {}`: {e}",
                b.place(),
                b.lang,
                b.tags.join(" ")
            )),
        }
    }
    assert!(ran > 0, "no block ran");
    assert!(failed.is_empty(), "\n{}", failed.join("\n\n"));
}

#[test]
fn shell_examples_and_whole_files_run() {
    run_blocks(false);
}

/// The examples marked `sh slow` (over about 20 s each in release).
#[test]
#[ignore = "slow examples: cargo test --release --test docs_examples -- --ignored"]
fn slow_shell_examples_run() {
    run_blocks(true);
}
