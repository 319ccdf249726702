//! The README and docs/ stay true: the CLI reference (docs/cli.md) is the CLI's own help, every
//! `mjgrasp …` command in a ```sh block of README.md and docs/*.md parses with the CLI's parser,
//! and the README's walkthrough (the block after `<!-- readme-test: run -->`) runs as pasted.
//!
//! `MJGRASP_BLESS=1 cargo test --release --test docs` writes docs/cli.md again after a CLI change.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use clap::{CommandFactory, Parser};
use mjgrasp::cli::options::Cli;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// docs/cli.md as the CLI's help makes it: one section per visible command, its `--help` text.
fn cli_reference() -> String {
    let mut root = Cli::command();
    root.build();
    let mut text = String::from(
        "# Command-line reference\n\n\
         Every command and flag, as `mjgrasp COMMAND --help` prints them (generated: `tests/docs.rs` fails when this\n\
         page and the help differ; `MJGRASP_BLESS=1 cargo test --release --test docs` writes it again).\n\n",
    );
    let visible: Vec<clap::Command> = root.get_subcommands().filter(|c| !c.is_hide_set() && c.get_name() != "help").cloned().collect();
    for command in &visible {
        let about = command.get_about().map(|a| a.to_string()).unwrap_or_default();
        let first_sentence = about.split(". ").next().unwrap_or_default().trim_end_matches('.');
        text += &format!("- [`{0}`](#mjgrasp-{0}): {1}\n", command.get_name(), first_sentence);
    }
    text += &format!("\n## mjgrasp\n\n```text\n{}```\n", root.render_long_help());
    for command in visible {
        let name = command.get_name().to_string();
        let help = command.bin_name(format!("mjgrasp {name}")).render_long_help();
        text += &format!("\n## mjgrasp {name}\n\n```text\n{help}```\n");
    }
    text
}

#[test]
fn the_cli_reference_is_the_cli_help() {
    let path = repo().join("docs/cli.md");
    let expected = cli_reference();
    if std::env::var("MJGRASP_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(&path, &expected).unwrap();
    }
    let found = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        found == expected,
        "{} differs from the CLI's help (first difference at line {}): run MJGRASP_BLESS=1 cargo test --release --test docs",
        path.display(),
        found.lines().zip(expected.lines()).position(|(a, b)| a != b).map_or(found.lines().count().min(expected.lines().count()) + 1, |k| k + 1)
    );
}

/// A ```sh block of a Markdown file: its first line's number and its lines, and whether the
/// line before its fence asks for it to be run.
struct ShellBlock {
    first_line: usize,
    lines: Vec<String>,
    run: bool,
}

fn shell_blocks(markdown: &str) -> Vec<ShellBlock> {
    let mut blocks = Vec::new();
    let mut lines = markdown.lines().enumerate().peekable();
    let mut previous = "";
    while let Some((k, line)) = lines.next() {
        if line.trim() == "```sh" {
            let mut block = ShellBlock { first_line: k + 2, lines: Vec::new(), run: previous.trim() == "<!-- readme-test: run -->" };
            for (_, inner) in lines.by_ref() {
                if inner.trim() == "```" {
                    break;
                }
                block.lines.push(inner.to_string());
            }
            blocks.push(block);
        }
        previous = line;
    }
    blocks
}

/// The block's commands: continuation lines joined, each with the line it starts on.
fn commands(block: &ShellBlock) -> Vec<(usize, String)> {
    let mut joined: Vec<(usize, String)> = Vec::new();
    let mut open = false;
    for (k, line) in block.lines.iter().enumerate() {
        let text = line.trim_end();
        let (text, continues) = match text.strip_suffix('\\') {
            Some(head) => (head, true),
            None => (text, false),
        };
        if open {
            joined.last_mut().unwrap().1.push_str(text);
        } else {
            joined.push((block.first_line + k, text.to_string()));
        }
        open = continues;
    }
    joined
}

/// A shell line's words, quotes honoured, up to a comment, pipe, redirection or command separator.
fn words(line: &str) -> Option<Vec<String>> {
    let mut words = Vec::new();
    for word in shlex::split(without_comment(line))? {
        if ["|", "||", "&&", ";", "&"].contains(&word.as_str()) || word.contains('>') {
            break;
        }
        words.push(word);
    }
    Some(words)
}

/// The line up to its comment: a `#` outside quotes that starts a word.
fn without_comment(line: &str) -> &str {
    let mut quote = None;
    let mut previous = ' ';
    for (k, c) in line.char_indices() {
        match (quote, c) {
            (None, '\'' | '"') => quote = Some(c),
            (Some(q), _) if c == q => quote = None,
            (None, '#') if previous.is_whitespace() => return &line[..k],
            _ => {}
        }
        previous = c;
    }
    line
}

/// `NAME=value` assignments of a file's shell blocks, to substitute in its commands.
fn variables(blocks: &[ShellBlock]) -> BTreeMap<String, String> {
    let mut found = BTreeMap::new();
    for block in blocks {
        for (_, command) in commands(block) {
            let Some((name, value)) = command.trim().split_once('=') else { continue };
            if !name.is_empty() && name.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_') {
                found.insert(name.to_string(), words(value).and_then(|w| w.into_iter().next()).unwrap_or_default());
            }
        }
    }
    found
}

fn substitute(command: &str, variables: &BTreeMap<String, String>) -> String {
    let mut command = command.to_string();
    // Longest names first, so that $MUG_H5 is not read as $MUG followed by _H5.
    let mut names: Vec<&String> = variables.keys().collect();
    names.sort_by_key(|n| std::cmp::Reverse(n.len()));
    for name in names {
        command = command.replace(&format!("${{{name}}}"), &variables[name]).replace(&format!("${name}"), &variables[name]);
    }
    command
}

fn documents() -> Vec<PathBuf> {
    let mut files = vec![repo().join("README.md")];
    let mut docs: Vec<PathBuf> =
        std::fs::read_dir(repo().join("docs")).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "md")).collect();
    docs.sort();
    files.extend(docs);
    files
}

#[test]
fn every_documented_command_parses() {
    let mut checked = 0;
    let mut faults = Vec::new();
    for path in documents() {
        let text = std::fs::read_to_string(&path).unwrap();
        let blocks = shell_blocks(&text);
        let variables = variables(&blocks);
        let name = path.strip_prefix(repo()).unwrap().display().to_string();
        for block in &blocks {
            for (line, command) in commands(block) {
                let command = substitute(&command, &variables);
                let start = command.trim_start();
                if !start.starts_with("mjgrasp ") {
                    continue;
                }
                checked += 1;
                if command.contains('…') || command.contains('$') || command.contains('<') {
                    faults.push(format!("{name}:{line}: not pasteable as is (a placeholder or an undefined variable): {start}"));
                    continue;
                }
                let Some(words) = words(start) else {
                    faults.push(format!("{name}:{line}: unbalanced quotes: {start}"));
                    continue;
                };
                match Cli::try_parse_from(&words) {
                    Ok(_) => {}
                    Err(e) if matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion) => {}
                    Err(e) => faults.push(format!("{name}:{line}: {start}\n    {}", e.to_string().lines().next().unwrap_or_default())),
                }
            }
        }
    }
    assert!(checked >= 20, "only {checked} documented commands found");
    assert!(faults.is_empty(), "{} of {checked} documented commands do not parse:\n{}", faults.len(), faults.join("\n"));
}

#[test]
fn the_readme_walkthrough_runs_as_pasted() {
    let Some(acronym) = common::acronym_root() else { return };
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let runs: Vec<ShellBlock> = shell_blocks(&readme).into_iter().filter(|b| b.run).collect();
    assert_eq!(runs.len(), 1, "README.md must mark exactly one ```sh block with <!-- readme-test: run -->");
    // An empty folder whose ../shared/acronym is the dev set, as beside a clone.
    let scratch = tempfile::tempdir().unwrap();
    let (shared, work) = (scratch.path().join("shared"), scratch.path().join("work"));
    std::fs::create_dir_all(&shared).unwrap();
    std::fs::create_dir_all(&work).unwrap();
    std::os::unix::fs::symlink(&acronym, shared.join("acronym")).unwrap();
    let script = work.join("walkthrough.sh");
    std::fs::write(&script, runs[0].lines.join("\n") + "\n").unwrap();
    let binary = Path::new(env!("CARGO_BIN_EXE_mjgrasp"));
    let path = format!("{}:{}", binary.parent().unwrap().display(), std::env::var("PATH").unwrap_or_default());
    let out = Command::new("bash")
        .args(["-euo", "pipefail", "walkthrough.sh"])
        .current_dir(&work)
        .env("PATH", path)
        .env("MJGRASP_CACHE", scratch.path().join("cache"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "README.md:{}'s walkthrough failed ({}):\n{}\n{}",
        runs[0].first_line,
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // What the walkthrough promises to leave: records, a replay, a page.
    let written = |ext: &str| walk(&work).into_iter().any(|p| p.extension().is_some_and(|e| e == ext));
    for ext in ["jsonl", "glb", "html"] {
        assert!(written(ext), "the walkthrough wrote no .{ext} file");
    }
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() { found.extend(walk(&path)) } else { found.push(path) }
    }
    found
}

#[test]
fn shell_words_stop_at_comments_and_pipes() {
    assert_eq!(words("mjgrasp eval --out 'a b' # the user's note").unwrap(), ["mjgrasp", "eval", "--out", "a b"]);
    assert_eq!(words("mjgrasp eval --out 'a#b'").unwrap(), ["mjgrasp", "eval", "--out", "a#b"]);
    assert_eq!(words("mjgrasp protocol acronym > p.json").unwrap(), ["mjgrasp", "protocol", "acronym"]);
    assert_eq!(words("mjgrasp demo --out d | tail -1").unwrap(), ["mjgrasp", "demo", "--out", "d"]);
    let block = ShellBlock { first_line: 3, lines: vec!["M=x.h5".into(), "mjgrasp scene $M \\".into(), "  --out s".into()], run: false };
    let vars = variables(std::slice::from_ref(&block));
    assert_eq!(commands(&block)[1], (4, "mjgrasp scene $M   --out s".to_string()));
    assert_eq!(substitute(&commands(&block)[1].1, &vars), "mjgrasp scene x.h5   --out s");
}
