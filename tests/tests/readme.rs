//! The README and the book in `docs/` against what they document:
//!
//! - the README's shell blocks run as written, in order, in one shell, from
//!   a fresh copy of the repository root (the two commands' first, then the
//!   tour); the second command, `cargo test --workspace --release`, is the
//!   one running this test, so it is checked to be what `.ci/run` runs
//!   instead of being run again;
//! - the shell blocks of the book's pages that run in seconds (the user
//!   guide, the arm, recordings, FMI export) run as written too;
//! - every relative link of `README.md` and `docs/*.md` names an existing
//!   file, and every `#anchor` a heading;
//! - every `physrc` command of a shell block finds the binary: it is
//!   `target/release/physrc`, or the page exports `target/release` onto
//!   `PATH` at the top of its first block that calls `physrc`;
//! - the minimal C plugin of `docs/plugins.md` builds with the command the
//!   page gives and passes `physrc check`; the Rust example builds with the
//!   page's command and passes it too;
//! - the arm parameter table of `docs/arm.md` matches the descriptors.

mod common;

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const EXPORT_PATH: &str = r#"export PATH="$PWD/target/release:$PATH""#;
const FIRST_COMMAND: &str =
    "cargo build --release --workspace && target/release/physrc run scenarios/quick.toml";
const TEST_COMMAND: &str = "cargo test --workspace --release";

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The fenced blocks of `markdown` whose info string is `sh` or `bash`.
fn shell_blocks(markdown: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in markdown.lines() {
        match &mut current {
            None => {
                let fence = line.trim_start();
                if fence == "```sh" || fence == "```bash" {
                    current = Some(String::new());
                }
            }
            Some(block) => {
                if line.trim_start().starts_with("```") {
                    blocks.push(std::mem::take(block));
                    current = None;
                } else {
                    block.push_str(line);
                    block.push('\n');
                }
            }
        }
    }
    assert!(current.is_none(), "an unclosed code block");
    blocks
}

/// The commands of a shell block: continuation lines joined, comments and
/// blank lines dropped.
fn commands(block: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut pending = String::new();
    for line in block.lines() {
        if let Some(head) = line.strip_suffix('\\') {
            pending.push_str(head);
            pending.push(' ');
            continue;
        }
        pending.push_str(line);
        let command = strip_comment(&pending).trim().to_string();
        pending.clear();
        if !command.is_empty() {
            out.push(command);
        }
    }
    out
}

/// `line` without a trailing `# comment` (a `#` outside quotes, at the start
/// or after a blank).
fn strip_comment(line: &str) -> &str {
    let (mut single, mut double) = (false, false);
    let mut previous = ' ';
    for (i, c) in line.char_indices() {
        match c {
            '\'' if !double => single = !single,
            '"' if !single => double = !double,
            '#' if !single && !double && previous.is_whitespace() => return &line[..i],
            _ => {}
        }
        previous = c;
    }
    line
}

/// A fresh copy of the repository root to run documented commands in: each
/// top-level entry linked (so nothing is copied), `target` linked to the
/// build the tests use, and no `runs/`. `cargo` commands run in the checkout
/// itself: in any other folder cargo would see other paths and rebuild the
/// workspace from scratch; what they leave is in `target`, which the copy
/// shares.
fn fresh_copy(name: &str) -> PathBuf {
    let root = common::workspace_root();
    let copy = common::tempdir(name);
    for entry in std::fs::read_dir(&root).unwrap() {
        let entry = entry.unwrap();
        let file_name = entry.file_name();
        if ["target", "runs", ".git"].contains(&file_name.to_str().unwrap_or("")) {
            continue;
        }
        std::os::unix::fs::symlink(entry.path(), copy.join(&file_name)).unwrap();
    }
    let target = common::target_profile_dir().parent().unwrap().to_path_buf();
    std::os::unix::fs::symlink(target, copy.join("target")).unwrap();
    copy
}

/// Run `commands` as one bash script in `dir`, stopping at the first that
/// fails; panics with the command and the script's output.
fn run_commands(dir: &Path, commands: &[String]) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut script = String::from(
        "set -uo pipefail\ncargo() { (cd \"$PHYSRC_REPO\" && \"$PHYSRC_CARGO\" \"$@\"); }\n",
    );
    for command in commands {
        let quoted = command.replace('\'', r"'\''");
        script.push_str(&format!(
            "echo '+ {quoted}'\n{command} || {{ echo 'FAILED: {quoted}'; exit 1; }}\n"
        ));
    }
    let out = Command::new("bash")
        .arg("-c")
        .arg(&script)
        .current_dir(dir)
        .env("PHYSRC_REPO", common::workspace_root())
        .env("PHYSRC_CARGO", cargo)
        .env_remove("PHYSRC_PLUGIN_PATH")
        .output()
        .expect("bash runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "a documented command failed in {}:\n{stdout}\nstderr:\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn the_readme_commands_run_as_written() {
    common::build();
    let root = common::workspace_root();
    let readme = read(&root.join("README.md"));
    let blocks = shell_blocks(&readme);
    let all: Vec<String> = blocks.iter().flat_map(|b| commands(b)).collect();
    assert!(
        all.iter().any(|c| c == FIRST_COMMAND),
        "the README's first command is `{FIRST_COMMAND}`"
    );
    assert!(
        all.iter().any(|c| c == TEST_COMMAND),
        "the README's test command is `{TEST_COMMAND}`"
    );
    // The test command would run this test again, and the whole suite.
    let runnable: Vec<String> = all.into_iter().filter(|c| c != TEST_COMMAND).collect();
    assert!(
        runnable.len() >= 10,
        "the README has its tour: {runnable:?}"
    );
    let copy = fresh_copy("readme-commands");
    run_commands(&copy, &runnable);
    for left in ["runs/quick/trials.jsonl", "runs/quick/report.md"] {
        assert!(
            copy.join(left).is_file(),
            "the first command left no {left}"
        );
    }
}

/// Run one shell block as a script in `dir`: a block with a here-document
/// as a whole under `set -e`, any other command by command as
/// [`run_commands`] does.
fn run_block(dir: &Path, block: &str) {
    if !block.contains("<<") {
        run_commands(dir, &commands(block));
        return;
    }
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!("set -euo pipefail\n{block}"))
        .current_dir(dir)
        .env_remove("PHYSRC_PLUGIN_PATH")
        .output()
        .expect("bash runs");
    assert!(
        out.status.success(),
        "a documented block failed in {}:\n{block}\nstdout:\n{}\nstderr:\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Pages whose every shell block runs in seconds; a block that needs FMPy
/// (which only the FMI tests' virtual environment has) is left to
/// `tests/tests/fmi.rs`, which checks the same numbers.
const QUICK_PAGES: [&str; 4] = [
    "docs/user-guide.md",
    "docs/arm.md",
    "docs/recordings.md",
    "docs/fmi.md",
];

#[test]
fn the_quick_examples_of_the_book_run_as_written() {
    common::build();
    let root = common::workspace_root();
    let mut ran = 0;
    for page in QUICK_PAGES {
        let copy = fresh_copy(&format!("book-{}", page.replace(['/', '.'], "-")));
        for block in shell_blocks(&read(&root.join(page))) {
            if block.contains("fmpy") {
                continue;
            }
            run_block(&copy, &block);
            ran += 1;
        }
    }
    assert!(ran >= 4, "only {ran} blocks ran");
}

#[test]
fn the_readme_is_short_and_its_tour_ten_lines() {
    let readme = read(&common::workspace_root().join("README.md"));
    let lines = readme.lines().count();
    assert!(lines <= 300, "README.md has {lines} lines; at most 300");
    let tour = shell_blocks(&readme)
        .into_iter()
        .find(|b| b.starts_with(EXPORT_PATH))
        .expect("the README's tour starts with the PATH export");
    let n = tour.lines().count();
    assert!(n <= 10, "the tour has {n} lines; at most 10");
}

#[test]
fn ci_runs_the_readme_test_command() {
    let root = common::workspace_root();
    let ci = read(&root.join(".ci/run"));
    let last = ci
        .lines()
        .map(str::trim)
        .rev()
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap();
    assert_eq!(
        last, TEST_COMMAND,
        ".ci/run ends with the README's test command"
    );
    let readme = read(&root.join("README.md"));
    assert!(shell_blocks(&readme)
        .iter()
        .any(|b| b.trim() == TEST_COMMAND));
}

/// README.md and every page of `docs/` (not the generated reports in its
/// subfolders).
fn pages() -> Vec<PathBuf> {
    let root = common::workspace_root();
    let mut pages = vec![root.join("README.md")];
    for entry in std::fs::read_dir(root.join("docs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            pages.push(path);
        }
    }
    pages.sort();
    assert!(pages.len() > 10, "the book has its pages: {pages:?}");
    pages
}

/// `markdown` without fenced blocks and inline code spans.
fn prose(markdown: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in markdown.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let mut in_code = false;
        for c in line.chars() {
            if c == '`' {
                in_code = !in_code;
            } else if !in_code {
                out.push(c);
            }
        }
        out.push('\n');
    }
    out
}

/// The targets of the Markdown links and images of `markdown`: `[text](target)`.
fn link_targets(markdown: &str) -> Vec<String> {
    let text = prose(markdown);
    let mut targets = Vec::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        let end = rest.find(')').unwrap_or(rest.len());
        let target = rest[..end].split_whitespace().next().unwrap_or("");
        targets.push(target.to_string());
        rest = &rest[end..];
    }
    targets
}

#[test]
fn every_relative_link_names_an_existing_file() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let dir = page.parent().unwrap();
        for target in link_targets(&read(&page)) {
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let (file, anchor) = target.split_once('#').unwrap_or((&target, ""));
            checked += 1;
            let path = if file.is_empty() {
                page.clone()
            } else {
                dir.join(file)
            };
            if !path.exists() {
                broken.push(format!("{}: {target}", page.display()));
            } else if !anchor.is_empty()
                && path.extension().is_some_and(|e| e == "md")
                && !anchors(&read(&path)).iter().any(|a| a == anchor)
            {
                broken.push(format!("{}: {target} (no such heading)", page.display()));
            }
        }
    }
    assert!(checked > 30, "only {checked} relative links found");
    assert!(
        broken.is_empty(),
        "links to nothing:\n{}",
        broken.join("\n")
    );
}

/// The anchors GitHub gives the headings of `markdown`: lower case, code
/// marks and punctuation dropped, blanks as `-`, and `-1`, `-2` … after
/// repeats.
fn anchors(markdown: &str) -> Vec<String> {
    let mut bases: Vec<String> = Vec::new();
    let mut seen: Vec<String> = Vec::new();
    let mut fenced = false;
    for line in markdown.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        }
        let Some(heading) = line.strip_prefix('#') else {
            continue;
        };
        if fenced {
            continue;
        }
        let text = heading.trim_start_matches('#').trim();
        let base: String = text
            .to_lowercase()
            .chars()
            .filter_map(|c| match c {
                ' ' => Some('-'),
                '-' | '_' => Some(c),
                c if c.is_alphanumeric() => Some(c),
                _ => None,
            })
            .collect();
        let repeats = bases.iter().filter(|b| **b == base).count();
        seen.push(if repeats == 0 {
            base.clone()
        } else {
            format!("{base}-{repeats}")
        });
        bases.push(base);
    }
    seen
}

#[test]
fn the_link_check_sees_links() {
    let md =
        "See [a](a.md), ![fig](figures/x.svg) and `[no](code.md)`.\n```\n[no](block.md)\n```\n";
    assert_eq!(link_targets(md), ["a.md", "figures/x.svg"]);
    let headings = "# physrc\n## What happens when …\n### … a run is stopped\n## `[capacity]`: IPC\n## Notes\n## Notes\n";
    assert_eq!(
        anchors(headings),
        [
            "physrc",
            "what-happens-when-",
            "-a-run-is-stopped",
            "capacity-ipc",
            "notes",
            "notes-1"
        ]
    );
}

/// Does `command` call the `physrc` binary by its bare name?
fn calls_bare_physrc(command: &str) -> bool {
    command
        .split(['|', '&', ';', '('])
        .map(str::trim_start)
        .any(|part| {
            let mut words = part.split_whitespace();
            let mut first = words.next();
            if matches!(first, Some("srun" | "time" | "exec" | "nice")) {
                first = words.next();
            }
            first == Some("physrc")
        })
}

#[test]
fn every_documented_physrc_command_finds_the_binary() {
    let mut wrong = Vec::new();
    for page in pages() {
        let blocks = shell_blocks(&read(&page));
        let first = blocks
            .iter()
            .position(|b| commands(b).iter().any(|c| calls_bare_physrc(c)));
        if let Some(first) = first {
            if commands(&blocks[first]).first().map(String::as_str) != Some(EXPORT_PATH) {
                wrong.push(format!(
                    "{}: the first block that calls `physrc` does not start with `{EXPORT_PATH}`:\n{}",
                    page.display(),
                    blocks[first]
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(calls_bare_physrc("physrc list"));
    assert!(calls_bare_physrc("cargo build && physrc run s.toml"));
    assert!(!calls_bare_physrc("target/release/physrc run s.toml"));
}

/// The one `cc` command of `docs/plugins.md`.
fn documented_c_command() -> String {
    let page = read(&common::workspace_root().join("docs/plugins.md"));
    let found: Vec<String> = shell_blocks(&page)
        .iter()
        .flat_map(|b| commands(b))
        .filter(|c| c.starts_with("cc "))
        .collect();
    assert_eq!(
        found.len(),
        1,
        "docs/plugins.md has one cc command: {found:?}"
    );
    found.into_iter().next().unwrap()
}

#[test]
fn the_minimal_c_plugin_builds_as_documented_and_passes_check() {
    let (physrc, _) = common::build();
    let root = common::workspace_root();
    let command = documented_c_command();
    for needed in [
        "-I interfaces/include",
        "-lm",
        "examples/c-plugin/minimal.c",
    ] {
        assert!(command.contains(needed), "`{command}` lacks {needed}");
    }
    let source = read(&root.join("examples/c-plugin/minimal.c"));
    let lines = source.lines().count();
    assert!(lines <= 80, "examples/c-plugin/minimal.c has {lines} lines");
    let copy = fresh_copy("readme-c-plugin");
    run_commands(&copy, &[command]);
    let library = copy.join("libc_minimal.so");
    assert!(
        library.is_file(),
        "the documented command built no libc_minimal.so"
    );
    let check = Command::new(&physrc)
        .arg("check")
        .arg(&library)
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "physrc check {}:\n{}",
        library.display(),
        String::from_utf8_lossy(&check.stdout)
    );
    // gain 2, u = 1 from t = 0: y(0.5) = 1 - exp(-1).
    let input = copy.join("u.csv");
    std::fs::write(&input, "time,u\n0,1\n").unwrap();
    let out = Command::new(&physrc)
        .arg("simulate")
        .arg(&library)
        .args([
            "--set",
            "gain=2",
            "--stop-time",
            "0.5",
            "--step",
            "0.5",
            "--input",
        ])
        .arg(&input)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let csv = String::from_utf8_lossy(&out.stdout);
    let last: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert!((last - (1.0 - (-1.0f64).exp())).abs() < 1e-12, "{csv}");
}

#[test]
fn the_rust_example_plugin_builds_as_documented_and_passes_check() {
    let (physrc, _) = common::build();
    let root = common::workspace_root();
    let page = read(&root.join("docs/plugins.md"));
    let source = read(&root.join("examples/rust-plugin/src/lib.rs"));
    assert!(
        page.contains(source.trim()),
        "docs/plugins.md shows examples/rust-plugin/src/lib.rs as it is"
    );
    let build: Vec<String> = shell_blocks(&page)
        .iter()
        .flat_map(|b| commands(b))
        .filter(|c| c.starts_with("cargo build") && c.contains("examples/rust-plugin"))
        .collect();
    assert_eq!(
        build.len(),
        1,
        "docs/plugins.md builds the Rust example once: {build:?}"
    );
    run_commands(&fresh_copy("readme-rust-plugin"), &build);
    let library = root.join("target/examples/release/liblow_pass_bank.so");
    let check = Command::new(&physrc)
        .arg("check")
        .arg(&library)
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "physrc check {}:\n{}",
        library.display(),
        String::from_utf8_lossy(&check.stdout)
    );
}

/// One table value: `π/3`, `−0.01` (a typographic minus), `1e5`.
fn number(text: &str) -> f64 {
    let text = text.trim().replace('−', "-");
    if let Some(rest) = text.strip_prefix("π/") {
        return std::f64::consts::PI / rest.parse::<f64>().unwrap();
    }
    text.parse()
        .unwrap_or_else(|_| panic!("docs/arm.md table value '{text}' is not a number"))
}

/// (parameter, default for `model`) for the rows of the arm parameter table
/// that apply to `model` ("cc-arm only" / "cog-arm only" rows apply to one).
fn table_defaults(page: &str, model: &str) -> BTreeMap<String, f64> {
    let start = page
        .find("| parameter | default | unit | source |")
        .expect("docs/arm.md has the arm parameter table");
    let mut defaults = BTreeMap::new();
    for row in page[start..].lines().skip(2) {
        if !row.starts_with('|') {
            break;
        }
        let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
        let other = if model == "cc-arm" {
            "cog-arm"
        } else {
            "cc-arm"
        };
        if cells[3].starts_with(&format!("{other} only")) {
            continue;
        }
        let names: Vec<&str> = cells[0].split(", ").map(|n| n.trim_matches('`')).collect();
        // "1e-3 (cog-arm 1.2e-4)": the second value is that model's.
        let value = match cells[1].split_once(" (") {
            Some((_, special)) if special.starts_with(model) => special
                .trim_start_matches(model)
                .trim_end_matches(')')
                .to_string(),
            Some((first, _)) => first.to_string(),
            None => cells[1].to_string(),
        };
        let values: Vec<f64> = value.split(", ").map(number).collect();
        assert_eq!(names.len(), values.len(), "docs/arm.md row {row}");
        for (name, value) in names.into_iter().zip(values) {
            defaults.insert(name.to_string(), value);
        }
    }
    defaults
}

fn descriptor_defaults(physrc: &Path, model: &str) -> BTreeMap<String, f64> {
    let out = Command::new(physrc)
        .args(["inspect", model, "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    json["variables"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|v| v["causality"] == "parameter")
        .map(|v| {
            (
                v["name"].as_str().unwrap().to_string(),
                v["start"][0].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_arm_parameter_table_matches_the_descriptors() {
    let (physrc, _) = common::build();
    let page = read(&common::workspace_root().join("docs/arm.md"));
    for model in ["cc-arm", "cog-arm"] {
        let table = table_defaults(&page, model);
        let descriptor = descriptor_defaults(&physrc, model);
        assert_eq!(
            table.keys().collect::<Vec<_>>(),
            descriptor.keys().collect::<Vec<_>>(),
            "{model}: docs/arm.md table parameters vs descriptor"
        );
        for (name, want) in &descriptor {
            let got = table[name];
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "{model}: docs/arm.md gives {name} = {got}, the descriptor {want}"
            );
        }
    }
}
