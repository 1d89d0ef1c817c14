//! Reliability: every bad input gets one clear line of error, and every
//! fault loses nothing. Bad scenarios; plugins that return NaN, fail, panic,
//! abort or segfault (the `flaky` oracle); `--isolate`; SIGINT, SIGTERM and
//! `kill -9` during a sweep; output folders of another scenario; and fuzzing
//! of the scenario planner and of random ABI call sequences on every plugin.
//!
//! The fuzz tests run a short campaign by default. A long one by hand:
//! `PHYSRC_FUZZ_CASES=20000 cargo test --release -p physrc-tests --test reliability fuzz`
//! (`PHYSRC_FUZZ_SEED=<seed>` starts at a given case, to reproduce one).

mod common;

use common::{build, records, tempdir, workspace_root, Scenario, Task};
use physrc::plugin::{
    CallError, Component, ComponentDesc, Instance, Library, SearchPath, Start, VarDesc,
};
use physrc_abi::lifecycle::{Call, Phase};
use physrc_abi::{Causality, Status, VarType};
use physrc_prng::SplitMix64;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Arc;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// A fast scenario on the delay line; tests replace parts of it. Literal
/// text, not `common::Scenario`: the broken-scenario test asserts error
/// positions (line:column) in it, which a reader checks against these lines.
const BASE: &str = r#"seed = 3
[model]
plugin = "delay-line"
parameters = { taps = 8 }
[input]
plugin = "random-input"
[drive]
inputs = ["u"]
amplitude = 1.0
[timing]
tau = 1.0
samples_per_step = 1
[readout]
nodes = ["y[0..8]"]
lambda = 1e-6
[phases]
washout = 10
train = 100
eval = 100
[[task]]
plugin = "narma"
[sweep]
trials = 2
"#;

/// The flaky oracle: fails (as `fail_mode` says) on trials whose first input
/// exceeds 0.5, after 20 good steps. Weight 1: the model sees u_k itself.
fn flaky(modes: &str, trials: u32) -> String {
    BASE.replace(
        "plugin = \"delay-line\"\nparameters = { taps = 8 }",
        "plugin = \"flaky\"\nparameters = { fail_after = 20, fail_above = 0.5 }",
    )
    .replace("inputs = [\"u\"]", "inputs = [\"u\"]\nweights = [1.0]")
    .replace("nodes = [\"y[0..8]\"]", "nodes = [\"x\"]")
    .replace(
        "trials = 2",
        &format!("trials = {trials}\ngrid = {{ \"model.parameters.fail_mode\" = [{modes}] }}"),
    )
}

fn physrc_cmd() -> Command {
    let (physrc, oracles) = build();
    let mut cmd = Command::new(physrc);
    cmd.env("PHYSRC_PLUGIN_PATH", oracles)
        .env_remove("RUST_BACKTRACE");
    cmd
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    physrc_cmd()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("physrc runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn lines_of(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

// ---------------------------------------------------------------- bad input

/// One broken scenario: what to change in BASE, and what the error must say.
struct Broken {
    name: &'static str,
    old: &'static str,
    new: String,
    /// `line:col: key '...'` (or just `line:col:` for syntax errors).
    at: &'static str,
    reason: &'static str,
}

fn broken(
    name: &'static str,
    old: &'static str,
    new: &str,
    at: &'static str,
    reason: &'static str,
) -> Broken {
    Broken {
        name,
        old,
        new: new.to_string(),
        at,
        reason,
    }
}

#[test]
fn every_broken_scenario_gets_one_clear_line() {
    let dir = tempdir("reliability-broken");
    let wrong_major = physrc_tests::c_fixture("wrong-major");
    let cases = [
        broken(
            "syntax",
            "tau = 1.0",
            "tau = 1.0.0",
            "11:10:",
            "invalid TOML: expected newline, `#` (in `tau = 1.0.0`)",
        ),
        broken(
            "escaping-name",
            "seed = 3",
            "name = \"../../x\"\nseed = 3",
            "1:8: key 'name'",
            "'../../x' cannot name a folder under runs/",
        ),
        broken(
            "unknown-key",
            "samples_per_step = 1",
            "samples_per_step = 1\ntua = 2",
            "13:1: key 'timing.tua'",
            "unknown key `tua`, expected `tau` or `samples_per_step`",
        ),
        broken(
            "wrong-type",
            "tau = 1.0",
            "tau = \"fast\"",
            "11:7: key 'timing.tau'",
            "invalid type: string \"fast\", expected a number",
        ),
        broken(
            "tau-zero",
            "tau = 1.0",
            "tau = 0",
            "11:7: key 'timing.tau'",
            "the hold time must be > 0 s, got 0",
        ),
        broken(
            "negative-amplitude",
            "amplitude = 1.0",
            "amplitude = -2",
            "9:13: key 'drive.amplitude'",
            "must be >= 0, got -2",
        ),
        broken(
            "phases-too-long",
            "eval = 100",
            "eval = 2000000",
            "16:1: key 'phases'",
            "washout + train + eval = 2000110 exceeds 1000000 steps",
        ),
        broken(
            "zero-train",
            "train = 100",
            "train = 0",
            "18:9: key 'phases.train'",
            "train and eval must be at least 1 step",
        ),
        broken(
            "zero-samples",
            "samples_per_step = 1",
            "samples_per_step = 0",
            "12:20: key 'timing.samples_per_step'",
            "must be at least 1",
        ),
        broken(
            "negative-lambda",
            "lambda = 1e-6",
            "lambda = -1",
            "15:10: key 'readout.lambda'",
            "must be a number >= 0 or \"auto\", got -1",
        ),
        broken(
            "too-many-trials",
            "trials = 2",
            "trials = 1000000",
            "23:10: key 'sweep.trials'",
            "at most 100000 trials per point, got 1000000",
        ),
        broken(
            "missing-input",
            "inputs = [\"u\"]",
            "inputs = [\"pressure[0]\"]",
            "8:11: key 'drive.inputs.0'",
            "component 'delay-line' has no variable 'pressure' (it has: taps, u, y)",
        ),
        broken(
            "missing-output",
            "nodes = [\"y[0..8]\"]",
            "nodes = [\"tip[0..9]\"]",
            "14:10: key 'readout.nodes.0'",
            "component 'delay-line' has no variable 'tip'",
        ),
        broken(
            "wrong-role",
            "plugin = \"random-input\"",
            "plugin = \"narma\"",
            "6:10: key 'input.plugin'",
            "'narma' is a task plugin, this slot needs an input plugin",
        ),
        broken(
            "unknown-plugin",
            "plugin = \"delay-line\"",
            "plugin = \"dealy-line\"",
            "3:10: key 'model.plugin'",
            "no plugin with a component 'dealy-line' on the search path",
        ),
        broken(
            "abi-major",
            "plugin = \"delay-line\"",
            &format!("plugin = \"{}\"", wrong_major.display()),
            "3:10: key 'model.plugin'",
            "was built for physrc ABI 2.2.0, this host speaks ABI 1.x",
        ),
        broken(
            "grid-value",
            "trials = 2",
            "trials = 2\ngrid = { \"timing.tau\" = [1.0, -1.0] }",
            "24:31: key 'sweep.grid.timing.tau.1'",
            "the hold time must be > 0 s, got -1 (at grid point timing.tau=-1.0)",
        ),
        broken(
            "unknown-parameter",
            "taps = 8",
            "tapz = 8",
            "4:23: key 'model.parameters.tapz'",
            "'delay-line' has no parameter 'tapz' (its parameters: taps)",
        ),
    ];
    let mut report = String::new();
    for case in &cases {
        assert!(BASE.contains(case.old), "{}", case.name);
        let file = format!("{}.toml", case.name);
        std::fs::write(dir.join(&file), BASE.replacen(case.old, &case.new, 1)).unwrap();
        let out = run_in(&dir, &["run", &file, "--output", "out", "-q"]);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {stderr}", case.name);
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{}: not one line:\n{stderr}",
            case.name
        );
        let expected = format!("error: {file}:{}", case.at);
        assert!(
            stderr.starts_with(&expected),
            "{}: expected {expected:?}, got {stderr}",
            case.name
        );
        assert!(
            stderr.contains(case.reason),
            "{}: expected {:?} in {stderr}",
            case.name,
            case.reason
        );
        report.push_str(&stderr);
    }
    // The unknown plugin's message lists what was found and the likely id.
    assert!(report.contains("found: cc-arm, cog-arm, cross-term, delay-line, esn, flaky, legendre, linear, narma, narma2-regressors, noise, random-input"), "{report}");
    assert!(report.contains("did you mean 'delay-line'?"), "{report}");
    assert!(
        !dir.join("out").exists(),
        "a refused scenario must not create its output folder"
    );
}

#[test]
fn a_library_of_another_abi_named_by_id_is_explained_not_just_missing() {
    let dir = tempdir("reliability-abi-id");
    let wrong_major = physrc_tests::c_fixture("wrong-major");
    std::fs::write(
        dir.join("s.toml"),
        BASE.replace(
            "plugin = \"delay-line\"\nparameters = { taps = 8 }",
            "plugin = \"wrong-major\"",
        ),
    )
    .unwrap();
    let out = physrc_cmd()
        .current_dir(&dir)
        .env("PHYSRC_PLUGIN_PATH", wrong_major.parent().unwrap())
        .args(["run", "s.toml", "-q"])
        .output()
        .unwrap();
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.starts_with("error: s.toml:3:10: key 'model.plugin': plugin "),
        "{stderr}"
    );
    assert!(
        stderr.contains("libwrong_major.so was built for physrc ABI 2.2.0"),
        "{stderr}"
    );
}

// ------------------------------------------------------------ runtime faults

fn by_trial(records: &[Value]) -> Vec<(u64, u64, String, String)> {
    records
        .iter()
        .map(|r| {
            (
                r["point_index"].as_u64().unwrap(),
                r["trial"].as_u64().unwrap(),
                r["status"].as_str().unwrap().to_string(),
                r["error"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect()
}

#[test]
fn failing_trials_are_recorded_and_the_sweep_goes_on() {
    let dir = tempdir("reliability-faults");
    // NaN output, panic, step error, divergence to inf, failed initialisation.
    std::fs::write(dir.join("s.toml"), flaky("1, 2, 5, 6, 7", 6)).unwrap();
    let out = run_in(&dir, &["run", "s.toml", "--output", "out", "-q", "-j", "2"]);
    let stderr = text(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "a run with failures exits 1: {stderr}"
    );
    let rows = by_trial(&records(&dir.join("out")));
    assert_eq!(rows.len(), 30, "every trial has a record");
    let failed: Vec<_> = rows.iter().filter(|r| r.2 == "failed").collect();
    let ok = rows.iter().filter(|r| r.2 == "ok").count();
    // Which trials fail depends on each trial's seed (u_0 > 0.5): at every
    // point but the last some fail and the others go on; the last fails all.
    for point in 0..4 {
        let n = rows
            .iter()
            .filter(|r| r.0 == point && r.2 == "failed")
            .count();
        assert!((1..6).contains(&n), "point {point}: {rows:?}");
    }
    assert!(
        rows.iter().filter(|r| r.0 == 4).all(|r| r.2 == "failed"),
        "{rows:?}"
    );
    let reason = |point: u64| {
        failed
            .iter()
            .find(|r| r.0 == point)
            .map(|r| r.3.clone())
            .unwrap()
    };
    assert!(reason(0).contains("at step 20: flaky: do_step returned DISCARD: step at t = 20 diverged: output 'x[0]' is NaN"), "{}", reason(0));
    assert!(
        reason(1).contains("do_step returned FATAL: plugin panicked: flaky: panicking at step 21"),
        "{}",
        reason(1)
    );
    assert!(
        reason(2).contains("do_step returned DISCARD: step at t = 20 failed: flaky: step 21 fails"),
        "{}",
        reason(2)
    );
    assert!(
        reason(3).contains("diverged: output 'x[") && reason(3).ends_with("is inf"),
        "{}",
        reason(3)
    );
    assert!(
        reason(4)
            .contains("during set-up: flaky: exit_initialization returned ERROR: fail_mode = 7"),
        "{}",
        reason(4)
    );
    assert_eq!(failed.len(), 30 - ok);
    assert!(
        stderr.contains(&format!("{} trial(s) failed:", failed.len())),
        "{stderr}"
    );
    // The terminal names the reasons, not only the count: the failed
    // initialisation of the last point's trials is among them.
    assert!(
        stderr.contains("× simulation failed during set-up: flaky: exit_initialization returned ERROR: fail_mode = 7"),
        "{stderr}"
    );
    // The summary counts the failures per point.
    let summary = std::fs::read_to_string(dir.join("out/summary.csv")).unwrap();
    assert!(
        summary
            .lines()
            .next()
            .unwrap()
            .split(',')
            .any(|c| c == "failed"),
        "{summary}"
    );
}

/// The records of a run, without timings, as text per trial.
fn comparable(dir: &Path) -> Vec<String> {
    records(dir).iter().map(|r| r.to_string()).collect()
}

#[test]
fn isolation_confines_aborts_and_segfaults_to_their_trial() {
    let dir = tempdir("reliability-isolate");
    // Modes: 0 never fails, 3 aborts, 4 segfaults; dumps and series on.
    let scenario = flaky("0, 3, 4", 4) + "[dump]\ncsv = true\nwhich = \"all\"\n";
    std::fs::write(dir.join("s.toml"), &scenario).unwrap();
    let out = run_in(
        &dir,
        &[
            "run",
            "s.toml",
            "--output",
            "iso",
            "-q",
            "-j",
            "2",
            "--isolate",
        ],
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let rows = by_trial(&records(&dir.join("iso")));
    assert_eq!(rows.len(), 12);
    let crashed = |point: u64, what: &str| {
        let reasons: Vec<&String> = rows
            .iter()
            .filter(|r| r.0 == point && r.2 == "failed")
            .map(|r| &r.3)
            .collect();
        assert!(!reasons.is_empty(), "point {point} has failures: {rows:?}");
        for r in reasons {
            assert!(
                r.starts_with(&format!("worker process crashed with {what}")),
                "{r}"
            );
        }
    };
    crashed(1, "signal 6 (SIGABRT)");
    crashed(2, "signal 11 (SIGSEGV)");
    assert!(
        rows.iter().filter(|r| r.0 == 0).all(|r| r.2 == "ok"),
        "{rows:?}"
    );

    // The trials that survive are the same as without isolation, and the
    // workers' series and dumps arrive too. `[run] isolate = true` is the
    // same switch as --isolate.
    let with_dumps = flaky("0, 2", 4) + "[dump]\ncsv = true\nwhich = \"all\"\n";
    for (sub, extra) in [("plain", ""), ("isolated", "[run]\nisolate = true\n")] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
        std::fs::write(dir.join(sub).join("s.toml"), format!("{with_dumps}{extra}")).unwrap();
        run_in(
            &dir.join(sub),
            &["run", "s.toml", "--output", "out", "-q", "-j", "2"],
        );
    }
    assert_eq!(
        comparable(&dir.join("plain/out")),
        comparable(&dir.join("isolated/out"))
    );
    let series = |d: &str| {
        let mut lines: Vec<String> = std::fs::read_to_string(dir.join(d).join("out/series.jsonl"))
            .unwrap()
            .lines()
            .map(String::from)
            .collect();
        lines.sort();
        lines
    };
    assert!(!series("plain").is_empty());
    assert_eq!(series("plain"), series("isolated"));
    let dumps = |d: &str| {
        let mut names: Vec<String> = std::fs::read_dir(dir.join(d).join("out/dumps"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    assert_eq!(dumps("plain"), dumps("isolated"));
    let first = &dumps("plain")[0];
    assert_eq!(
        std::fs::read(dir.join("plain/out/dumps").join(first)).unwrap(),
        std::fs::read(dir.join("isolated/out/dumps").join(first)).unwrap()
    );
}

#[test]
fn a_plugin_printing_to_stdout_cannot_spoil_or_forge_an_isolated_result() {
    let dir = tempdir("reliability-isolate-stdout");
    // Modes 20 and 21 print a stray '.' or a forged worker record line to
    // stdout mid-trial (on trials whose first input exceeds 0.5) and go on.
    std::fs::write(dir.join("s.toml"), flaky("0, 20, 21", 4)).unwrap();
    for (out, extra) in [("plain", None), ("iso", Some("--isolate"))] {
        let mut args = vec!["run", "s.toml", "--output", out, "-q", "-j", "2"];
        args.extend(extra);
        let r = run_in(&dir, &args);
        assert!(r.status.success(), "{out}: {}", text(&r.stderr));
    }
    let iso = records(&dir.join("iso"));
    assert_eq!(iso.len(), 12);
    assert!(iso.iter().all(|r| r["status"] == "ok"), "{iso:?}");
    // Some trials did print (their first input exceeds 0.5).
    let plain = run_in(&dir, &["run", "s.toml", "--output", "again", "-q"]);
    assert!(text(&plain.stdout).contains("physrc-record {\"scenario\":\"forged\""));
    assert_eq!(comparable(&dir.join("iso")), comparable(&dir.join("plain")));
}

#[test]
fn a_hanging_trial_is_killed_after_the_trial_timeout() {
    let dir = tempdir("reliability-timeout");
    // Mode 8 never returns from its step; the timeout implies isolation.
    std::fs::write(
        dir.join("s.toml"),
        flaky("8", 4) + "[run]\ntrial_timeout = 0.5\n",
    )
    .unwrap();
    let started = Instant::now();
    let out = run_in(&dir, &["run", "s.toml", "--output", "out", "-q", "-j", "2"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "{:?}",
        started.elapsed()
    );
    let rows = by_trial(&records(&dir.join("out")));
    assert_eq!(rows.len(), 4);
    let hung: Vec<_> = rows.iter().filter(|r| r.2 == "failed").collect();
    assert!(!hung.is_empty() && hung.len() < 4, "{rows:?}");
    for r in hung {
        assert_eq!(
            r.3,
            "the trial ran longer than the trial timeout of 0.5 s; its worker was killed"
        );
    }
    // The command-line option says the same; a bad value is one line.
    let out = run_in(
        &dir,
        &[
            "run",
            "s.toml",
            "--output",
            "out2",
            "-q",
            "--trial-timeout",
            "0",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        text(&out.stderr).trim_end(),
        "error: --trial-timeout must be a number of seconds > 0, got 0"
    );
}

// ----------------------------------------------------- interruption, resume

/// A sweep of many short ESN trials: long enough to interrupt.
fn resumable_scenario() -> String {
    Scenario::small_esn(20)
        .seed(9)
        .phases(20, 1500, 1500)
        .tasks([Task::narma()])
        .sweep(60, r#""drive.amplitude" = [0.5, 1.0]"#)
        .toml()
}

/// The uninterrupted run everything interrupted is compared with.
fn reference() -> &'static Vec<String> {
    static REFERENCE: OnceLock<Vec<String>> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = tempdir("reliability-reference");
        std::fs::write(dir.join("s.toml"), resumable_scenario()).unwrap();
        let out = run_in(&dir, &["run", "s.toml", "--output", "out", "-q", "-j", "2"]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        let records = comparable(&dir.join("out"));
        assert_eq!(records.len(), 120);
        records
    })
}

/// Start a run in `dir` and wait until its log holds `at_least` records.
fn start_and_wait(dir: &Path, extra: &[&str], at_least: usize) -> Child {
    let mut child = physrc_cmd()
        .current_dir(dir)
        .args(["run", "s.toml", "--output", "out", "-j", "2"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let log = dir.join("out/trials.jsonl");
    let deadline = Instant::now() + Duration::from_secs(60);
    while lines_of(&log) < at_least {
        assert!(Instant::now() < deadline, "the run did not get going");
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before it could be interrupted");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(ok.success());
}

#[test]
fn sigint_and_sigterm_stop_cleanly_and_the_same_command_resumes() {
    for (name, isolate) in [("INT", false), ("TERM", true)] {
        let dir = tempdir(&format!("reliability-sig{name}"));
        std::fs::write(dir.join("s.toml"), resumable_scenario()).unwrap();
        let extra: &[&str] = if isolate { &["--isolate"] } else { &[] };
        let child = start_and_wait(&dir, extra, 10);
        signal(&child, name);
        let out = child.wait_with_output().unwrap();
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "SIG{name}: {stderr}");
        assert!(stderr.contains("interrupted: "), "{stderr}");
        assert!(stderr.contains("Resume with the same command:"), "{stderr}");
        assert!(stderr.contains("run s.toml --output out -j 2"), "{stderr}");
        let saved = lines_of(&dir.join("out/trials.jsonl"));
        assert!((10..120).contains(&saved), "SIG{name}: {saved} records");
        // No trial was recorded as failed by the interruption.
        assert!(records(&dir.join("out"))
            .iter()
            .all(|r| r["status"] == "ok"));
        let out = run_in(&dir, &["run", "s.toml", "--output", "out", "-q", "-j", "2"]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        assert!(
            text(&out.stdout).contains(&format!("{saved} skipped")),
            "{}",
            text(&out.stdout)
        );
        assert_eq!(&comparable(&dir.join("out")), reference(), "SIG{name}");
    }
}

#[test]
fn kill_9_then_the_same_command_gives_the_uninterrupted_results() {
    let dir = tempdir("reliability-kill9");
    std::fs::write(dir.join("s.toml"), resumable_scenario()).unwrap();
    for at_least in [5, 40] {
        let mut child = start_and_wait(&dir, &[], at_least);
        child.kill().unwrap();
        child.wait().unwrap();
    }
    // A kill in the middle of an append leaves a torn last line.
    let log = dir.join("out/trials.jsonl");
    let mut text_now = std::fs::read_to_string(&log).unwrap();
    let last = text_now.lines().last().unwrap().to_string();
    text_now.push_str(&last[..last.len() / 2]);
    std::fs::write(&log, text_now).unwrap();
    let out = run_in(&dir, &["run", "s.toml", "--output", "out", "-q", "-j", "2"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("dropped an incomplete last line"),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(&comparable(&dir.join("out")), reference());
}

// ------------------------------------------------------------ output folders

#[test]
fn an_output_folder_of_another_scenario_is_refused_unless_forced() {
    let dir = tempdir("reliability-folder");
    std::fs::write(dir.join("a.toml"), BASE).unwrap();
    std::fs::write(dir.join("b.toml"), BASE.replace("tau = 1.0", "tau = 0.5")).unwrap();
    // Cosmetic changes (comments, name, sweep) keep the hash: resume is fine.
    std::fs::write(
        dir.join("a2.toml"),
        format!(
            "# a comment\nname = \"a\"\n{}",
            BASE.replace("trials = 2", "trials = 3")
        ),
    )
    .unwrap();
    assert!(run_in(&dir, &["run", "a.toml", "--output", "out", "-q"])
        .status
        .success());
    let out = run_in(&dir, &["run", "a2.toml", "--output", "out", "-q"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("1 trial(s) run, 2 skipped"),
        "{}",
        text(&out.stdout)
    );

    let out = run_in(&dir, &["run", "b.toml", "--output", "out", "-q"]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("out holds results of another scenario ('a', hash "),
        "{stderr}"
    );
    assert!(stderr.contains("this one is 'b', hash "), "{stderr}");
    assert!(stderr.contains("--force"), "{stderr}");
    assert_eq!(
        lines_of(&dir.join("out/trials.jsonl")),
        3,
        "nothing appended"
    );

    // Without meta.json the trial log's own hash still protects the folder.
    std::fs::remove_file(dir.join("out/meta.json")).unwrap();
    let out = run_in(&dir, &["run", "b.toml", "--output", "out", "-q"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));

    let out = run_in(&dir, &["run", "b.toml", "--output", "out", "-q", "--force"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let moved: Vec<PathBuf> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("previous-")
        })
        .collect();
    assert_eq!(moved.len(), 1, "{moved:?}");
    assert_eq!(
        lines_of(&moved[0].join("trials.jsonl")),
        3,
        "the old results are kept"
    );
    let now = records(&dir.join("out"));
    assert_eq!(now.len(), 2);
    assert!(now.iter().all(|r| r["tau"] == 0.5));
}

#[test]
fn a_second_run_into_a_busy_folder_is_refused_at_once_naming_the_first() {
    let dir = tempdir("reliability-lock");
    std::fs::write(dir.join("s.toml"), resumable_scenario()).unwrap();
    std::fs::write(
        dir.join("other.toml"),
        resumable_scenario().replace("seed = 9", "seed = 10"),
    )
    .unwrap();
    let mut first = start_and_wait(&dir, &[], 1);
    for scenario in ["s.toml", "other.toml"] {
        let started = Instant::now();
        let out = run_in(&dir, &["run", scenario, "--output", "out", "-q"]);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{scenario}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains(&format!("out is in use by pid {} (run, `", first.id())),
            "{stderr}"
        );
        assert!(
            stderr.contains("run s.toml --output out -j 2`)"),
            "{stderr}"
        );
        assert!(started.elapsed() < Duration::from_secs(10));
        // `report` and `merge` into the busy folder wait their turn too.
        let out = run_in(&dir, &["report", "out"]);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
        assert!(text(&out.stderr).contains("is in use by pid"));
    }
    // Nor is a folder still being written merged.
    let out = run_in(&dir, &["merge", "out", "--output", "merged"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains(&format!("out is in use by pid {} (run,", first.id())),
        "{}",
        text(&out.stderr)
    );
    first.kill().unwrap();
    first.wait().unwrap();
    // The killed run's lock is stale: the next run takes it over and
    // finishes with the uninterrupted results.
    let out = run_in(&dir, &["run", "s.toml", "--output", "out", "-q", "-j", "2"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("took over the lock"),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(&comparable(&dir.join("out")), reference());
}

#[test]
fn a_log_mixing_two_scenarios_is_refused_by_run_and_report() {
    let dir = tempdir("reliability-mixed");
    std::fs::write(dir.join("a.toml"), BASE).unwrap();
    std::fs::write(dir.join("b.toml"), BASE.replace("tau = 1.0", "tau = 0.5")).unwrap();
    for (s, out) in [("a.toml", "a"), ("b.toml", "b")] {
        assert!(run_in(&dir, &["run", s, "--output", out, "-q"])
            .status
            .success());
    }
    // A foreign record appended to a's log (as two racing runs once did).
    let foreign = std::fs::read_to_string(dir.join("b/trials.jsonl")).unwrap();
    let foreign = foreign.lines().next().unwrap();
    let log = dir.join("a/trials.jsonl");
    let mut mixed = std::fs::read_to_string(&log).unwrap();
    mixed.push_str(foreign);
    mixed.push('\n');
    std::fs::write(&log, mixed).unwrap();
    for args in [
        &["report", "a"][..],
        &["run", "a.toml", "--output", "a", "-q"],
    ] {
        let out = run_in(&dir, args);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("a/trials.jsonl:3: a record of scenario 'b'"),
            "{stderr}"
        );
        assert!(stderr.contains("the log mixes two scenarios"), "{stderr}");
    }
}

#[test]
fn a_trial_killed_by_the_timeout_runs_again_with_a_longer_one() {
    let dir = tempdir("reliability-retry");
    // Mode 9: one step of every trial takes a second.
    let scenario = flaky("9", 2).replace("fail_above = 0.5", "fail_above = -1e9");
    std::fs::write(dir.join("s.toml"), scenario).unwrap();
    let run = |timeout: &str| {
        run_in(
            &dir,
            &[
                "run",
                "s.toml",
                "--output",
                "out",
                "-q",
                "--trial-timeout",
                timeout,
            ],
        )
    };
    let out = run("0.3");
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let first = records(&dir.join("out"));
    assert_eq!(first.len(), 2);
    for r in &first {
        assert_eq!(r["status"], "failed");
        assert_eq!(r["transient"], true, "{r}");
        assert_eq!(r["attempts"], 1);
    }
    let out = run("60");
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("2 trial(s) run, 0 skipped (already done), 0 failed"),
        "{}",
        text(&out.stdout)
    );
    let log = records(&dir.join("out"));
    let retried: Vec<&Value> = log.iter().filter(|r| r["status"] == "ok").collect();
    assert_eq!(retried.len(), 2, "{log:?}");
    assert!(retried.iter().all(|r| r["attempts"] == 2));
    // The report counts the trials once, as ok.
    let out = run_in(&dir, &["report", "out"]);
    assert!(
        text(&out.stdout).starts_with("2 trial(s) ok, 0 failed"),
        "{}",
        text(&out.stdout)
    );
    // A final failure is not retried: the third run has nothing to do.
    let out = run("60");
    assert!(text(&out.stdout).contains("0 trial(s) run, 2 skipped"));
}

#[test]
fn only_a_scenario_naming_a_findings_profile_gets_a_findings_section() {
    let dir = tempdir("reliability-findings");
    std::fs::write(dir.join("plain.toml"), BASE).unwrap();
    let profiled = format!("{BASE}[report]\nfindings = \"torres2018\"\n");
    std::fs::write(dir.join("paper.toml"), &profiled).unwrap();
    for (s, has) in [("plain", false), ("paper", true)] {
        let out = run_in(&dir, &["run", &format!("{s}.toml"), "--output", s, "-q"]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        let report = std::fs::read_to_string(dir.join(s).join("report.md")).unwrap();
        assert_eq!(report.contains("## The paper's findings"), has, "{s}");
        assert_eq!(report.contains("Torres, Nakajima & Godage"), has, "{s}");
    }
    // The profile does not change results: same hash, so the same folder.
    let out = run_in(&dir, &["run", "paper.toml", "--output", "plain", "-q"]);
    assert!(text(&out.stdout).contains("0 trial(s) run, 2 skipped"));
    std::fs::write(
        dir.join("bad.toml"),
        profiled.replace("torres2018", "smith"),
    )
    .unwrap();
    let out = run_in(&dir, &["run", "bad.toml", "-q"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("key 'report.findings'")
            && stderr.contains("no findings profile 'smith'; known: torres2018"),
        "{stderr}"
    );
}

// ---------------------------------------------- untrusted folders and files

/// `physrc ARGS` in `dir` with files limited to `blocks` × 512 bytes
/// (RLIMIT_FSIZE, SIGXFSZ ignored): a write past the limit is cut short and
/// then fails, as on a full disk.
fn run_limited(dir: &Path, blocks: u64, args: &[&str]) -> Output {
    run_ulimit(dir, &format!("-f {blocks}"), args)
}

/// `physrc ARGS` in `dir` under `ulimit LIMIT` (SIGXFSZ ignored).
fn run_ulimit(dir: &Path, limit: &str, args: &[&str]) -> Output {
    let (physrc, oracles) = build();
    Command::new("sh")
        .current_dir(dir)
        .arg("-c")
        .arg(format!("trap '' XFSZ; ulimit {limit}; exec \"$0\" \"$@\""))
        .arg(physrc)
        .args(args)
        .env("PHYSRC_PLUGIN_PATH", oracles)
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("sh runs")
}

/// Every line of the log is one whole record.
fn whole_lines(log: &Path) -> usize {
    let text = std::fs::read_to_string(log).unwrap();
    assert!(
        text.is_empty() || text.ends_with('\n'),
        "a cut line: {text:?}"
    );
    for (i, line) in text.lines().enumerate() {
        assert!(
            serde_json::from_str::<Value>(line).is_ok_and(|v| v["trial"].is_u64()),
            "line {} is not a whole record: {line:?}",
            i + 1
        );
    }
    text.lines().count()
}

#[test]
fn a_foreign_line_in_the_log_is_quarantined_and_the_folder_stays_usable() {
    let dir = tempdir("reliability-quarantine");
    let with = |n: u32| BASE.replace("trials = 2", &format!("trials = {n}"));
    for n in [2, 3, 4, 6] {
        std::fs::write(dir.join(format!("t{n}.toml")), with(n)).unwrap();
    }
    let ok = |args: &[&str]| {
        let out = run_in(&dir, args);
        assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
        out
    };
    ok(&["run", "t2.toml", "--output", "out", "-q"]);
    ok(&["run", "t6.toml", "--output", "reference", "-q"]);
    let log = dir.join("out/trials.jsonl");
    // A line added by hand, then two records glued into one line (a write
    // cut short with another appended after it).
    let mut bad = std::fs::read_to_string(&log).unwrap();
    bad.push_str("oops\n");
    let first = bad.lines().next().unwrap().to_string();
    bad.push_str(&format!("{}{first}\n", &first[..first.len() / 3]));
    std::fs::write(&log, bad).unwrap();
    let out = ok(&["run", "t3.toml", "--output", "out", "-q"]);
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("out/trials.jsonl: line(s) 3, 4 are not trial records"),
        "{stderr}"
    );
    assert!(stderr.contains("trials.quarantine.jsonl"), "{stderr}");
    let kept = std::fs::read_to_string(dir.join("out/trials.quarantine.jsonl")).unwrap();
    assert!(
        kept.starts_with("oops\n") && kept.lines().count() == 2,
        "{kept}"
    );
    // Later runs, and the report, read the folder as if nothing happened.
    ok(&["run", "t4.toml", "--output", "out", "-q"]);
    ok(&["run", "t6.toml", "--output", "out", "-q"]);
    let out = ok(&["report", "out"]);
    assert!(
        !text(&out.stderr).contains("warning"),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(whole_lines(&log), 6);
    // The scenario's name is its file's; everything else is identical.
    let named = |d: &str| {
        let mut r = records(&dir.join(d));
        r.iter_mut().for_each(|r| {
            r.as_object_mut().unwrap().remove("scenario");
        });
        r
    };
    assert_eq!(named("out"), named("reference"));
}

#[test]
fn a_log_write_cut_short_by_a_full_disk_leaves_only_whole_lines() {
    let dir = tempdir("reliability-short-write");
    std::fs::write(dir.join("t2.toml"), BASE).unwrap();
    let t8 = BASE.replace("trials = 2", "trials = 8");
    std::fs::write(dir.join("t8.toml"), &t8).unwrap();
    for out in ["out", "reference"] {
        let r = run_in(&dir, &["run", "t2.toml", "--output", out, "-q"]);
        assert!(r.status.success(), "{}", text(&r.stderr));
    }
    let r = run_in(&dir, &["run", "t8.toml", "--output", "reference", "-q"]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    let log = dir.join("out/trials.jsonl");
    let size = std::fs::metadata(&log).unwrap().len();
    let record = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .len() as u64;
    assert!(
        record > 600,
        "a record must not fit in the slack: {record} bytes"
    );
    // Room for a few hundred more bytes: the next record is cut mid-line.
    let blocks = size / 512 + 1;
    let out = run_limited(
        &dir,
        blocks,
        &["run", "t8.toml", "--output", "out", "-q", "-j", "2"],
    );
    let stderr = text(&out.stderr);
    assert!(out.status.code().is_some(), "killed: {stderr}");
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("out/trials.jsonl"), "{stderr}");
    assert_eq!(whole_lines(&log), 2, "nothing half-written stays");
    let r = run_in(
        &dir,
        &["run", "t8.toml", "--output", "out", "-q", "-j", "2"],
    );
    assert!(r.status.success(), "{}", text(&r.stderr));
    assert_eq!(whole_lines(&log), 8);
    assert_eq!(records(&dir.join("out")), records(&dir.join("reference")));
}

#[test]
fn links_in_an_output_folder_are_not_followed() {
    let dir = tempdir("reliability-links");
    std::fs::write(dir.join("s.toml"), BASE).unwrap();
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let planted = [
        ".physrc.lock",
        "summary.csv",
        "report.md",
        "trials.jsonl",
        "series.jsonl",
        "meta.json",
        "scenario.toml",
    ];
    for name in planted {
        let out_dir = format!("out-{}", name.trim_start_matches('.'));
        std::fs::create_dir(dir.join(&out_dir)).unwrap();
        std::os::unix::fs::symlink(&victim, dir.join(&out_dir).join(name)).unwrap();
        let out = run_in(&dir, &["run", "s.toml", "--output", &out_dir, "-q"]);
        let stderr = text(&out.stderr);
        assert!(!out.status.success(), "{name}: {stderr}");
        assert!(
            stderr.contains(&format!("{out_dir}/{name}")),
            "{name}: {stderr}"
        );
        assert!(stderr.contains("symbolic link"), "{name}: {stderr}");
        assert!(!stderr.contains("precious"), "{name}: {stderr}");
        assert_eq!(
            std::fs::read_to_string(&victim).unwrap(),
            "precious",
            "{name}"
        );
    }
    let r = run_in(&dir, &["run", "s.toml", "--output", "out", "-q"]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    // Nor is a shard's file read through a link by `merge`.
    std::fs::create_dir(dir.join("shard")).unwrap();
    std::os::unix::fs::symlink(dir.join("out/meta.json"), dir.join("shard/meta.json")).unwrap();
    let out = run_in(&dir, &["merge", "shard", "--output", "merged"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("shard/meta.json is a symbolic link"),
        "{}",
        text(&out.stderr)
    );
    // A linked figures folder is not written into either.
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    std::fs::remove_dir_all(dir.join("out/figures")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, dir.join("out/figures")).unwrap();
    let out = run_in(&dir, &["report", "out"]);
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("out/figures"),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
}

#[test]
fn a_record_with_a_hand_edited_seed_is_refused() {
    let dir = tempdir("reliability-edited-seed");
    std::fs::write(dir.join("s.toml"), BASE).unwrap();
    let r = run_in(&dir, &["run", "s.toml", "--output", "out", "-q"]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    let log = dir.join("out/trials.jsonl");
    let text_now = std::fs::read_to_string(&log).unwrap();
    let mut lines: Vec<String> = text_now.lines().map(str::to_string).collect();
    let mut record: Value = serde_json::from_str(&lines[1]).unwrap();
    let seed = record["seed"].as_u64().unwrap();
    record["seed"] = Value::from(seed ^ 1);
    lines[1] = record.to_string();
    std::fs::write(&log, lines.join("\n") + "\n").unwrap();
    let out = run_in(&dir, &["run", "s.toml", "--output", "out", "-q"]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("out/trials.jsonl"), "{stderr}");
    assert!(
        stderr.contains(&format!("has seed {}", seed ^ 1)),
        "{stderr}"
    );
    assert!(stderr.contains("the log was edited"), "{stderr}");
}

#[test]
fn a_large_grid_plans_in_little_memory() {
    let dir = tempdir("reliability-plan-memory");
    // 3000 points (30 lambdas × 100 taus), one trial of one point run.
    let list = |n: usize, f: &dyn Fn(usize) -> f64| {
        (0..n)
            .map(|i| format!("{:?}", f(i)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let grid = format!(
        "trials = 1\ngrid = {{ \"readout.lambda\" = [{}], \"timing.tau\" = [{}] }}",
        list(30, &|i| 1e-6 * (i + 1) as f64),
        list(100, &|i| 1.0 + 0.001 * i as f64)
    );
    std::fs::write(dir.join("grid.toml"), BASE.replace("trials = 2", &grid)).unwrap();
    // Planning once kept ~0.3 MB per point (every library's descriptors
    // read again per point, every plan kept): ~0.9 GB here.
    let out = run_ulimit(
        &dir,
        "-v 400000",
        &[
            "run",
            "grid.toml",
            "--output",
            "out",
            "-q",
            "-j",
            "1",
            "--shard",
            "1/3000",
        ],
    );
    assert!(
        out.status.success(),
        "{:?}: {}",
        out.status,
        text(&out.stderr)
    );
    assert_eq!(records(&dir.join("out")).len(), 1);
}

#[test]
fn a_report_cut_short_by_a_full_disk_keeps_the_old_files() {
    let dir = tempdir("reliability-atomic-report");
    std::fs::write(dir.join("s.toml"), BASE).unwrap();
    let r = run_in(&dir, &["run", "s.toml", "--output", "out", "-q"]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    let summary = dir.join("out/summary.csv");
    let before = std::fs::read_to_string(&summary).unwrap();
    assert!(before.len() > 1024, "the summary must exceed the limit");
    let out = run_limited(&dir, 2, &["report", "out"]);
    let stderr = text(&out.stderr);
    assert!(
        out.status.code().is_some() && !out.status.success(),
        "{stderr}"
    );
    assert!(stderr.contains("summary.csv"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&summary).unwrap(), before);
    let left: Vec<String> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}
// ------------------------------------------------------------------- fuzzing

/// Cases of a fuzz test: PHYSRC_FUZZ_CASES, else `default`.
fn fuzz_cases(default: usize) -> usize {
    std::env::var("PHYSRC_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn fuzz_seed() -> u64 {
    std::env::var("PHYSRC_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0xab1)
}

/// Mutated scenarios, planned against the real plugins: a plan or one
/// clear line, never a panic (the planner maps every key to plugin data).
#[test]
fn fuzz_scenario_planning_never_panics() {
    let (physrc, oracles) = build();
    let search = SearchPath {
        dirs: vec![physrc.parent().unwrap().to_path_buf(), oracles],
    };
    let root = workspace_root();
    let bases: Vec<String> = vec![
        BASE.to_string(),
        flaky("0, 1", 2),
        resumable_scenario(),
        std::fs::read_to_string(root.join("scenarios/quick.toml")).unwrap(),
        std::fs::read_to_string(root.join("scenarios/esn.toml")).unwrap(),
    ];
    let first = fuzz_seed();
    let mut planned = 0;
    for case in 0..fuzz_cases(600) as u64 {
        let seed = first.wrapping_add(case);
        let base = &bases[(seed % bases.len() as u64) as usize];
        let text = physrc::scenario::mutate::Mutator::new(seed).mutate(base);
        let result = std::panic::catch_unwind(|| -> usize {
            let Ok(scenario) = physrc::scenario::Scenario::parse(Path::new("fuzz.toml"), &text)
            else {
                return 0;
            };
            if !scenario.point_count().is_ok_and(|n| n <= 16) {
                return 0;
            }
            let Ok(points) = scenario.points() else {
                return 0;
            };
            let mut n = 0;
            for point in &points {
                match physrc::experiment::plan(&scenario, point, &search) {
                    Ok(_) => n += 1,
                    Err(e) => assert!(!e.to_string().contains('\n'), "not one line: {e}"),
                }
            }
            n
        });
        match result {
            Ok(n) => planned += n,
            Err(_) => panic!("case seed {seed} panicked; PHYSRC_FUZZ_SEED={seed} PHYSRC_FUZZ_CASES=1 reproduces it. Text:\n{text}"),
        }
    }
    assert!(
        planned > 0,
        "no mutated scenario was valid: the fuzz tests nothing"
    );
}

/// Every plugin library of the workspace, the oracles and the C plugin.
fn fuzz_libraries() -> Vec<PathBuf> {
    let (physrc, oracles) = build();
    let dir = physrc.parent().unwrap().to_path_buf();
    let mut libraries: Vec<PathBuf> = physrc_tests::cdylib_plugins()
        .into_iter()
        .map(|(name, _)| dir.join(physrc_tests::library_file(&name)))
        .collect();
    libraries.push(oracles.join(physrc_tests::library_file("oracles")));
    libraries.push(physrc_tests::c_lowpass());
    libraries
}

/// Random ABI call sequences (set/get with valid and invalid references,
/// counts and values; lifecycle calls in any order; state snapshots; reset)
/// through the host's `Instance`, each library in a child process so that a
/// crash or a hang is reported with the case that caused it.
#[test]
fn fuzz_abi_call_sequences_on_every_plugin() {
    let exe = std::env::current_exe().unwrap();
    let per_library = Duration::from_secs(
        std::env::var("PHYSRC_FUZZ_TIMEOUT")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(120),
    );
    let mut failures = Vec::new();
    for library in fuzz_libraries() {
        assert!(library.is_file(), "{} is missing", library.display());
        let mut child = Command::new(&exe)
            .args([
                "--exact",
                "fuzz_abi_child",
                "--ignored",
                "--nocapture",
                "--test-threads",
                "1",
            ])
            .env("PHYSRC_FUZZ_ABI_LIBRARY", &library)
            .env_remove("RUST_BACKTRACE")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Drain the pipes while waiting, or a chatty child blocks on a full pipe.
        let drain = |mut pipe: Box<dyn std::io::Read + Send>| {
            std::thread::spawn(move || {
                let mut bytes = Vec::new();
                let _ = pipe.read_to_end(&mut bytes);
                bytes
            })
        };
        let stdout = drain(Box::new(child.stdout.take().unwrap()));
        let stderr = drain(Box::new(child.stderr.take().unwrap()));
        let deadline = Instant::now() + per_library;
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break Some(status);
            }
            if Instant::now() > deadline {
                child.kill().unwrap();
                child.wait().unwrap();
                break None;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let stdout = text(&stdout.join().unwrap());
        let stderr = text(&stderr.join().unwrap());
        let last_case = stdout
            .lines()
            .rfind(|l| l.starts_with("fuzz case "))
            .unwrap_or("before the first case")
            .to_string();
        let verdict = match status {
            None => Some(format!("hung (over {per_library:?}) at {last_case}")),
            Some(s) if !s.success() => Some(format!(
                "{s} at {last_case}:\n{}",
                stderr
                    .lines()
                    .filter(|l| !l.trim().is_empty())
                    .take(12)
                    .collect::<Vec<_>>()
                    .join("\n")
            )),
            Some(_) => {
                // A library without components, or zero cases, fuzzes nothing.
                let ran = stdout
                    .lines()
                    .find_map(|l| l.rsplit_once("fuzz done: ").map(|(_, n)| n))
                    .and_then(|l| l.strip_suffix(" cases"))
                    .and_then(|n| n.parse::<usize>().ok());
                assert!(
                    ran.is_some_and(|n| n > 0),
                    "{}: the child fuzzed nothing: {stdout}",
                    library.display()
                );
                None
            }
        };
        if let Some(v) = verdict {
            failures.push(format!("{}: {v}", library.display()));
        }
    }
    assert!(
        failures.is_empty(),
        "ABI fuzz findings:\n{}",
        failures.join("\n\n")
    );
}

/// The child side of the ABI fuzz, started by
/// `fuzz_abi_call_sequences_on_every_plugin` with the library to fuzz.
/// Ignored in a normal run; run by hand without a library it fails.
#[test]
#[ignore = "the child of fuzz_abi_call_sequences_on_every_plugin; needs PHYSRC_FUZZ_ABI_LIBRARY"]
fn fuzz_abi_child() {
    let path = std::env::var_os("PHYSRC_FUZZ_ABI_LIBRARY").expect(
        "PHYSRC_FUZZ_ABI_LIBRARY names the library to fuzz; run fuzz_abi_call_sequences_on_every_plugin instead",
    );
    let library = Library::open(Path::new(&path)).unwrap_or_else(|e| panic!("{e}"));
    let first = fuzz_seed();
    let cases = fuzz_cases(40);
    let mut ran = 0usize;
    for component in library.components() {
        for case in 0..cases as u64 {
            ran += 1;
            let seed = first.wrapping_add(case);
            println!(
                "fuzz case {} seed {seed} (PHYSRC_FUZZ_SEED={seed} PHYSRC_FUZZ_CASES=1)",
                component.id()
            );
            use std::io::Write;
            std::io::stdout().flush().unwrap();
            if let Err(violation) = Fuzzer::new(&component, seed).run() {
                panic!("{} seed {seed}: {violation}", component.id());
            }
        }
    }
    println!("fuzz done: {ran} cases");
}

/// Choices for call sequences, from physrc's one splitmix64.
struct Rng(SplitMix64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.0.next_f64() <= p
    }
    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }
}

/// The values of every variable, by table index.
type Shadow = Vec<Vec<f64>>;

/// One random call sequence on one fresh instance, checking the header's
/// rules as it goes; then a reset and a normal run.
struct Fuzzer<'a> {
    component: &'a Component,
    /// The descriptor at the structural values set so far (ABI 1.1): the
    /// lengths every get and set must use.
    desc: Arc<ComponentDesc>,
    rng: Rng,
    phase: Phase,
    /// What the settable variables (parameters, inputs) must hold, as long
    /// as it is known (a snapshot restore of foreign bytes forgets it).
    shadow: Option<Shadow>,
    /// A snapshot and the shadow at the time it was taken.
    snapshot: Option<(Vec<u8>, Option<Shadow>, u32)>,
    /// Bumped by every reset and initialisation: a snapshot fits only the
    /// parameters it was taken with.
    epoch: u32,
    log: Vec<String>,
}

fn start_values(var: &VarDesc) -> Vec<f64> {
    match &var.start {
        Start::F64(v) => v.clone(),
        Start::I64(v) => v.iter().map(|&i| i as f64).collect(),
    }
}

impl<'a> Fuzzer<'a> {
    fn new(component: &'a Component, seed: u64) -> Fuzzer<'a> {
        let mut fuzzer = Fuzzer {
            component,
            desc: Arc::new(component.desc().clone()),
            rng: Rng(SplitMix64::new(seed)),
            phase: Phase::Instantiated,
            shadow: None,
            snapshot: None,
            epoch: 0,
            log: Vec::new(),
        };
        fuzzer.shadow = Some(fuzzer.vars().variables.iter().map(start_values).collect());
        fuzzer
    }

    fn vars(&self) -> Arc<ComponentDesc> {
        Arc::clone(&self.desc)
    }

    /// Back at start values and start lengths (after reset).
    fn restart(&mut self) {
        self.desc = Arc::new(self.component.desc().clone());
        self.shadow = Some(self.vars().variables.iter().map(start_values).collect());
    }

    /// A structural parameter was set: lengths follow it, and the arrays it
    /// sizes are back at their start values.
    fn restructure(&mut self, vr: u32, value: i64) {
        let mut structure: Vec<(u32, i64)> = self
            .desc
            .structural()
            .filter_map(|v| match &v.start {
                Start::I64(s) => Some((v.value_ref, s[0])),
                Start::F64(_) => None,
            })
            .collect();
        if let Some(entry) = structure.iter_mut().find(|(r, _)| *r == vr) {
            entry.1 = value;
        }
        let next = self
            .component
            .desc()
            .with_structure(&structure)
            .expect("a value the plugin accepted is in range");
        if let Some(shadow) = &mut self.shadow {
            for (i, (old, new)) in self.desc.variables.iter().zip(&next.variables).enumerate() {
                if old.length != new.length {
                    shadow[i] = start_values(new);
                }
            }
        }
        self.desc = Arc::new(next);
    }

    fn violation(&self, what: String) -> String {
        // The last calls (all of them with PHYSRC_FUZZ_VERBOSE=1).
        let keep = if std::env::var_os("PHYSRC_FUZZ_VERBOSE").is_some() {
            self.log.len()
        } else {
            12
        };
        let tail = &self.log[self.log.len().saturating_sub(keep)..];
        format!("{what}\n  last calls:\n    {}", tail.join("\n    "))
    }

    /// Check one call's status against the rules; Ok(true) if it succeeded.
    fn status(
        &mut self,
        call: String,
        result: Result<Status, CallError>,
        legal: bool,
        may_discard: bool,
    ) -> Result<bool, String> {
        let status = match &result {
            Ok(s) => *s,
            Err(e) => e.status,
        };
        match &result {
            Err(e) => self.log.push(format!("{call} -> {status}: {}", e.message)),
            Ok(_) => self.log.push(format!("{call} -> {status}")),
        }
        if let Err(e) = &result {
            if e.message.starts_with("unknown status code") {
                return Err(self.violation(format!("{call} returned an illegal status: {e}")));
            }
            if e.message.is_empty() {
                return Err(self.violation(format!("{call} returned {status} without a reason")));
            }
        }
        match status {
            Status::Ok | Status::Warning if !legal => Err(self.violation(format!(
                "{call} is illegal here ({:?}) but returned {status}",
                self.phase
            ))),
            Status::Discard if !may_discard => {
                Err(self.violation(format!("{call} returned DISCARD, which only do_step may")))
            }
            // FATAL is how a caught panic surfaces: legal, but a finding,
            // except for the oracle that panics on purpose.
            Status::Fatal if self.component.id() == "flaky" => Err("FATAL".into()),
            Status::Fatal => Err(self.violation(format!(
                "{call} returned FATAL: {}",
                result.err().map(|e| e.message).unwrap_or_default()
            ))),
            Status::Ok | Status::Warning => Ok(true),
            _ => Ok(false),
        }
    }

    /// A value for variable `var`: mostly plausible, sometimes hostile.
    fn value(&mut self, var: &VarDesc, element: usize) -> f64 {
        let start = start_values(var).get(element).copied().unwrap_or(0.0);
        if self.component.id() == "flaky" && var.name == "fail_mode" {
            // Modes 3, 4 and 8 abort, segfault and hang on purpose: not findings.
            return self.rng.pick(&[0.0, 1.0, 2.0, 5.0, 6.0, 7.0, 10.0, -1.0]);
        }
        if self.rng.chance(0.7) {
            return match self.rng.below(4) {
                0 => start,
                1 => start * 2.0,
                2 => start * 0.5,
                _ => start + 1.0,
            };
        }
        self.rng.pick(&[
            0.0,
            -1.0,
            -start,
            1e308,
            -1e308,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-300,
            4e9,
            1e18,
        ])
    }

    fn run(mut self) -> Result<(), String> {
        let mut inst = Instance::new(self.component, "fuzz")
            .map_err(|e| format!("instantiate failed: {e}"))?;
        let calls = 5 + self.rng.below(40);
        let mut poisoned = false;
        for _ in 0..calls {
            match self.call(&mut inst) {
                Ok(()) => {}
                Err(e) if e == "FATAL" => {
                    // The only legal call left is free_instance.
                    poisoned = true;
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        let fresh = self.normal_run(
            &mut Instance::new(self.component, "fresh").map_err(|e| e.to_string())?,
            "fresh instance",
        )?;
        if !poisoned {
            self.log.push("reset".into());
            inst.reset()
                .map_err(|e| self.violation(format!("reset after the sequence failed: {e}")))?;
            let again = self.normal_run(&mut inst, "after reset")?;
            let deterministic = self.component.desc().deterministic();
            if deterministic && !same(&fresh, &again) {
                return Err(self.violation(
                    "after reset, a normal run differs from a fresh instance's".into(),
                ));
            }
        }
        Ok(())
    }

    /// Initialise with start values and take a few steps: all must succeed
    /// with finite outputs. Returns the outputs.
    fn normal_run(&mut self, inst: &mut Instance, what: &str) -> Result<Vec<f64>, String> {
        let fail = |e: CallError| format!("a normal run ({what}) failed: {e}");
        inst.enter_initialization(0.0).map_err(fail)?;
        inst.exit_initialization().map_err(fail)?;
        let mut outputs = Vec::new();
        for k in 0..4 {
            inst.do_step(k as f64 * 0.01, 0.01).map_err(fail)?;
            for var in self
                .component
                .desc()
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Output)
            {
                match var.var_type {
                    VarType::F64 => {
                        let mut buffer = vec![0.0; var.length];
                        inst.get_f64(&[var.value_ref], &mut buffer).map_err(fail)?;
                        if let Some(bad) = buffer.iter().find(|v| !v.is_finite()) {
                            return Err(format!(
                                "a normal run ({what}): output '{}' is {bad}",
                                var.name
                            ));
                        }
                        outputs.extend(buffer);
                    }
                    VarType::I64 => {
                        let mut buffer = vec![0; var.length];
                        inst.get_i64(&[var.value_ref], &mut buffer).map_err(fail)?;
                        outputs.extend(buffer.iter().map(|&i| i as f64));
                    }
                }
            }
        }
        Ok(outputs)
    }

    /// A value reference: mostly real ones, sometimes unknown.
    fn pick_var(&mut self, var_type: VarType) -> (Option<usize>, u32) {
        let candidates: Vec<usize> = (0..self.desc.variables.len())
            .filter(|&i| self.desc.variables[i].var_type == var_type)
            .collect();
        if candidates.is_empty() || self.rng.chance(0.1) {
            let vr = self.rng.pick(&[u32::MAX, 999_999, 12345, 1000]);
            return (
                self.vars().variables.iter().position(|v| v.value_ref == vr),
                vr,
            );
        }
        let i = self.rng.pick(&candidates);
        (Some(i), self.desc.variables[i].value_ref)
    }

    fn call(&mut self, inst: &mut Instance) -> Result<(), String> {
        let phase = self.phase;
        let var_type = if self.rng.chance(0.5) {
            VarType::F64
        } else {
            VarType::I64
        };
        match self.rng.below(12) {
            0..=2 => self.set(inst, var_type),
            3 | 4 => self.get(inst, var_type),
            5 => {
                let t = self.rng.pick(&[0.0, 1.0, -5.0, f64::NAN, f64::INFINITY]);
                let legal = phase.after(Call::EnterInitialization).is_some() && t.is_finite();
                if self.status(
                    format!("enter_initialization({t})"),
                    inst.enter_initialization(t),
                    legal,
                    false,
                )? {
                    self.phase = Phase::Initialization;
                }
                Ok(())
            }
            6 => {
                // Parameters may be invalid: failure is legal, success only in INITIALIZATION.
                let legal = phase.after(Call::ExitInitialization).is_some();
                if self.status(
                    "exit_initialization".into(),
                    inst.exit_initialization(),
                    legal,
                    false,
                )? {
                    self.phase = Phase::Step;
                    self.epoch += 1;
                }
                Ok(())
            }
            7 | 8 => {
                let h = self
                    .rng
                    .pick(&[0.01, 0.05, 0.001, 0.0, -0.01, f64::NAN, f64::INFINITY]);
                let t = self.rng.pick(&[0.0, 0.5, 3.0, f64::NAN]);
                let legal = phase.after(Call::DoStep).is_some()
                    && h.is_finite()
                    && h > 0.0
                    && t.is_finite();
                self.status(
                    format!("do_step({t}, {h})"),
                    inst.do_step(t, h),
                    legal,
                    true,
                )?;
                Ok(())
            }
            9 => {
                let legal = phase.after(Call::Terminate).is_some();
                if self.status("terminate".into(), inst.terminate(), legal, false)? {
                    self.phase = Phase::Terminated;
                }
                Ok(())
            }
            10 => {
                self.status("reset".into(), inst.reset(), true, false)?;
                self.phase = Phase::Instantiated;
                self.epoch += 1;
                self.restart();
                Ok(())
            }
            _ => self.state(inst),
        }
    }

    fn set(&mut self, inst: &mut Instance, var_type: VarType) -> Result<(), String> {
        let count = 1 + self.rng.below(2);
        let picks: Vec<(Option<usize>, u32)> =
            (0..count).map(|_| self.pick_var(var_type)).collect();
        let mut values = Vec::new();
        let mut legal = true;
        let desc = self.vars();
        let vars = &desc.variables;
        let mut structural = Vec::new();
        for &(index, _) in &picks {
            match index {
                Some(i) => {
                    let var = &vars[i];
                    for e in 0..var.length {
                        values.push(self.value(var, e));
                    }
                    legal &= self.phase.may_set(var.causality, var.range.is_some())
                        && var.var_type == var_type;
                    if let Some((min, max)) = var.range {
                        let v = values[values.len() - 1];
                        // As the i64 conversion below will make it.
                        let v = if v.is_finite() { v as i64 } else { i64::MIN };
                        legal &= (min..=max).contains(&v);
                        structural.push((i, var.value_ref, v));
                    }
                }
                None => legal = false,
            }
        }
        // A structural parameter and an array it sizes may not be set together.
        for &(index, _) in &picks {
            if let Some(rule) = index.and_then(|i| vars[i].length_from.as_ref()) {
                if structural.iter().any(|&(_, vr, _)| vr == rule.value_ref) {
                    legal = false;
                }
            }
        }
        // Sometimes a wrong count.
        if self.rng.chance(0.1) {
            if self.rng.chance(0.5) || values.is_empty() {
                values.push(1.0);
            } else {
                values.pop();
            }
            legal = false;
        }
        if var_type == VarType::F64 && values.iter().any(|v| !v.is_finite()) {
            legal = false;
        }
        let vrs: Vec<u32> = picks.iter().map(|p| p.1).collect();
        let shown: Vec<String> = values.iter().take(3).map(|v| format!("{v:e}")).collect();
        let more = if values.len() > 3 { ", …" } else { "" };
        let call = format!(
            "set_{var_type}({vrs:?}, {} values: {}{more})",
            values.len(),
            shown.join(", ")
        );
        let result = match var_type {
            VarType::F64 => inst.set_f64(&vrs, &values),
            VarType::I64 => {
                let ints: Vec<i64> = values
                    .iter()
                    .map(|&v| if v.is_finite() { v as i64 } else { i64::MIN })
                    .collect();
                values = ints.iter().map(|&i| i as f64).collect();
                inst.set_i64(&vrs, &ints)
            }
        };
        if self.status(call, result, legal, false)? {
            if let Some(shadow) = &mut self.shadow {
                let mut at = 0;
                for (index, _) in picks {
                    let i = index.expect("a successful set names real variables");
                    let len = vars[i].length;
                    shadow[i] = values[at..at + len].to_vec();
                    at += len;
                }
            }
            for (i, vr, value) in structural {
                if self.desc.variables[i].start != Start::I64(vec![value]) {
                    self.restructure(vr, value);
                }
                if let Some(shadow) = &mut self.shadow {
                    shadow[i] = vec![value as f64];
                }
            }
        }
        Ok(())
    }

    fn get(&mut self, inst: &mut Instance, var_type: VarType) -> Result<(), String> {
        let (index, vr) = self.pick_var(var_type);
        let mut len = index.map_or(1, |i| self.desc.variables[i].length);
        let wrong_len = self.rng.chance(0.1);
        if wrong_len {
            len += 1;
        }
        let legal =
            index.is_some_and(|i| self.desc.variables[i].var_type == var_type) && !wrong_len;
        let mut got = vec![0.0; len];
        let result = match var_type {
            VarType::F64 => inst.get_f64(&[vr], &mut got),
            VarType::I64 => {
                let mut ints = vec![0i64; len];
                let r = inst.get_i64(&[vr], &mut ints);
                got = ints.iter().map(|&i| i as f64).collect();
                r
            }
        };
        if !self.status(format!("get_{var_type}([{vr}])"), result, legal, false)? && legal {
            return Err(self.violation(format!("get_{var_type}([{vr}]) of a real variable failed")));
        }
        // ERROR has no effect: a settable variable reads what was last set.
        if let (Some(i), Some(shadow)) = (index.filter(|_| legal), &self.shadow) {
            let var = &self.desc.variables[i];
            if matches!(var.causality, Causality::Parameter | Causality::Input)
                && !same(&shadow[i], &got)
            {
                return Err(self.violation(format!(
                    "'{}' reads {got:?}, but {:?} was set last",
                    var.name, shadow[i]
                )));
            }
        }
        Ok(())
    }

    fn state(&mut self, inst: &mut Instance) -> Result<(), String> {
        if !self.component.desc().supports_state() {
            return Ok(());
        }
        let legal = self.phase.after(Call::Snapshot).is_some();
        if self.rng.chance(0.5) || self.snapshot.is_none() {
            let result = inst.get_state();
            let ok = result.is_ok();
            let status = result.as_ref().map(|_| Status::Ok).map_err(Clone::clone);
            if self.status("get_state".into(), status, legal, false)? && ok {
                self.snapshot = Some((result.unwrap(), self.shadow.clone(), self.epoch));
            }
            return Ok(());
        }
        let (mut bytes, shadow, epoch) = self.snapshot.clone().unwrap();
        // A snapshot of an earlier initialisation may not fit: like a
        // damaged one, it may be refused (and if taken, forgets the shadow).
        let foreign_epoch = epoch != self.epoch;
        let foreign = self.rng.chance(0.3);
        if foreign {
            match self.rng.below(3) {
                0 => bytes.truncate(bytes.len() / 2),
                1 => bytes.push(0),
                _ => {
                    let i = self.rng.below(bytes.len());
                    bytes[i] ^= 0xff;
                }
            }
        }
        let call = format!(
            "set_state({} bytes{})",
            bytes.len(),
            if foreign { ", damaged" } else { "" }
        );
        let result = inst.set_state(&bytes);
        // A damaged snapshot may be refused; a good one must be accepted in STEP.
        let ok = self.status(call, result, legal, false)?;
        let foreign = foreign || foreign_epoch;
        if ok {
            self.shadow = if foreign { None } else { shadow };
        } else if legal && !foreign {
            return Err(self.violation("set_state refused a snapshot it wrote".into()));
        }
        Ok(())
    }
}

/// Bitwise equality, NaN equal to NaN.
fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}
