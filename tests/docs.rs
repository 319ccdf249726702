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

// The binary's option definitions (the command line is not in the library): the parser the docs'
// commands must pass. Their own unit tests come along and run here too; the rest of the binary's
// use of them is not here, hence the allowance.
#[allow(dead_code)]
#[path = "../src/cli/options.rs"]
mod options;

use options::Cli;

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
        if ["```sh", "```bash", "```shell"].contains(&line.trim()) {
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
        let redirection = word.trim_start_matches(|c: char| c.is_ascii_digit()).starts_with(['>', '<']);
        if ["|", "||", "&&", ";", "&"].contains(&word.as_str()) || redirection {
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

/// Where a shell line runs mjgrasp: at its start, after `&&`, `||`, `;`, `|`, `$(`, `time` or
/// `NAME=value` prefixes.
fn invocations(line: &str) -> Vec<&str> {
    let mut found = Vec::new();
    let mut at = 0;
    while let Some(k) = line[at..].find("mjgrasp ") {
        let start = at + k;
        let before = line[..start].trim_end();
        let word_before = before.rsplit(char::is_whitespace).next().unwrap_or("");
        let leads = before.is_empty()
            || ["&&", "||", ";", "|", "$(", "time"].iter().any(|s| before.ends_with(s))
            || (word_before.contains('=') && !word_before.starts_with('-'));
        if leads {
            // A command substitution ends at its parenthesis.
            let end = if before.ends_with("$(") { line[start..].find(')').map_or(line.len(), |e| start + e) } else { line.len() };
            found.push(&line[start..end]);
        }
        at = start + "mjgrasp ".len();
    }
    found
}

/// `NAME=value` assignments of a file's shell blocks, to substitute in its commands.
fn variables(blocks: &[ShellBlock]) -> BTreeMap<String, String> {
    let mut found = BTreeMap::new();
    for block in blocks {
        for (_, command) in commands(block) {
            let Some((name, value)) = command.trim().split_once('=') else { continue };
            // A value from a command's output (`$(…)`) cannot be known here: its uses stay unpasteable.
            if !name.is_empty() && name.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_') && !value.trim_start().starts_with("$(") {
                found.insert(name.to_string(), words(value).and_then(|w| w.into_iter().next()).unwrap_or_default());
            }
        }
    }
    found
}

fn substitute(command: &str, variables: &BTreeMap<String, String>) -> String {
    let mut out = String::new();
    let mut rest = command;
    while let Some(k) = rest.find('$') {
        out.push_str(&rest[..k]);
        let after = &rest[k + 1..];
        let (name, used) = match after.strip_prefix('{').and_then(|a| a.split_once('}')) {
            Some((name, _)) => (name, name.len() + 2),
            None => {
                let end = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
                (&after[..end], end)
            }
        };
        match variables.get(name) {
            Some(value) => out.push_str(value),
            // Left as it is, so that the command is seen not to be pasteable.
            None => out.push_str(&rest[k..k + 1 + used]),
        }
        rest = &after[used..];
    }
    out + rest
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
                let command = substitute(without_comment(&command), &variables);
                for start in invocations(&command) {
                    checked += 1;
                    let Some(words) = words(start) else {
                        faults.push(format!("{name}:{line}: unbalanced quotes: {start}"));
                        continue;
                    };
                    if words.iter().any(|w| w.contains('…') || w.contains('$') || w.starts_with('<') && w.ends_with('>')) {
                        faults.push(format!("{name}:{line}: not pasteable as is (a placeholder or an undefined variable): {start}"));
                        continue;
                    }
                    match Cli::try_parse_from(&words) {
                        Ok(_) => {}
                        Err(e) if matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion) => {}
                        Err(e) => faults.push(format!("{name}:{line}: {start}\n    {}", e.to_string().lines().next().unwrap_or_default())),
                    }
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
    // $MS is not $M followed by S.
    assert_eq!(substitute("mjgrasp scene $MS ${M}", &vars), "mjgrasp scene $MS x.h5");
    assert_eq!(words("mjgrasp eval --note 'a>b' 2> log").unwrap(), ["mjgrasp", "eval", "--note", "a>b"]);
    assert_eq!(invocations("M=$(mjgrasp demo --out d) && time mjgrasp eval --out r"), ["mjgrasp demo --out d", "mjgrasp eval --out r"]);
    assert_eq!(invocations("python -m mjgrasp eval"), Vec::<&str>::new());
}

#[test]
fn the_versions_the_docs_print_are_this_one() {
    let version = env!("CARGO_PKG_VERSION");
    let mut stale = Vec::new();
    for path in documents() {
        let name = path.strip_prefix(repo()).unwrap().display().to_string();
        for (k, line) in std::fs::read_to_string(&path).unwrap().lines().enumerate() {
            // What `mjgrasp --version` and the summary print, and the wheel's file name.
            for (prefix, suffix) in [("mjgrasp ", " (MuJoCo"), ("mjgrasp ", " · MuJoCo"), ("mjgrasp-", "-cp3")] {
                for (at, _) in line.match_indices(prefix) {
                    let rest = &line[at + prefix.len()..];
                    if let Some(end) = rest.find(suffix)
                        && rest[..end].split('.').count() == 3
                        && rest[..end].split('.').all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_digit()))
                        && rest[..end] != *version
                    {
                        stale.push(format!("{name}:{}: {} (this is {version})", k + 1, &rest[..end]));
                    }
                }
            }
        }
    }
    assert!(stale.is_empty(), "versions that are not this one:\n{}", stale.join("\n"));
}
