//! `physrc check` as the contract every plugin is held to: each workspace
//! plugin and the C plugin pass; each broken fixture fails with its defect
//! named, while the checker survives it and still reports every other check.

use physrc_tests::{
    c_fixture, c_lowpass, cdylib_plugins, plugin_library, run_physrc, rust_fixture, Output,
};
use std::path::Path;
use std::sync::OnceLock;

/// The per-component check names, from `physrc check --list`.
fn check_names() -> &'static [String] {
    static NAMES: OnceLock<Vec<String>> = OnceLock::new();
    NAMES.get_or_init(|| {
        let out = run_physrc(["check", "--list"]);
        assert!(out.success(), "physrc check --list failed: {out:?}");
        let names: Vec<String> = out
            .stdout
            .lines()
            .filter_map(|l| l.split_whitespace().next())
            .filter(|n| *n != "load")
            .map(str::to_string)
            .collect();
        assert!(names.len() >= 15, "too few checks listed:\n{}", out.stdout);
        names
    })
}

fn check(lib: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["check".into(), lib.as_os_str().to_owned()];
    args.extend(extra.iter().map(Into::into));
    run_physrc::<_, std::ffi::OsString>(args)
}

/// The report line of check `name`, which must be there exactly once.
fn line<'a>(out: &'a Output, name: &str) -> &'a str {
    let found: Vec<&str> = out
        .stdout
        .lines()
        .filter(|l| {
            let rest = l.split_once(' ').map_or("", |(_, r)| r);
            rest == name
                || rest.starts_with(&format!("{name}:"))
                || rest.starts_with(&format!("{name} ("))
        })
        .collect();
    assert_eq!(
        found.len(),
        1,
        "expected one line for check '{name}':\n{}",
        out.stdout
    );
    found[0]
}

/// Every check of component `id` reported, and the summary line printed.
fn assert_complete(out: &Output, id: &str) {
    assert!(line(out, "load").starts_with("PASS load"), "{}", out.stdout);
    for name in check_names() {
        let l = line(out, &format!("{id}/{name}"));
        assert!(
            l.starts_with("PASS ") || l.starts_with("FAIL ") || l.starts_with("N/A "),
            "bad line {l:?}"
        );
    }
    assert!(
        out.stdout
            .lines()
            .last()
            .is_some_and(|l| l.starts_with("summary: ")),
        "no summary line:\n{}",
        out.stdout
    );
}

fn assert_passes(lib: &Path, id: &str) {
    let out = check(lib, &[]);
    assert_complete(&out, id);
    assert!(
        out.success() && !out.stdout.contains("FAIL "),
        "`physrc check {}` did not pass:\n{}{}",
        lib.display(),
        out.stdout,
        out.stderr
    );
}

/// The fixture fails: `failing` names the check whose line must start with
/// `reason`; every check in `passing` passes; all are reported.
fn assert_rejected(out: &Output, id: &str, failing: &str, reason: &str, passing: &[&str]) {
    assert_eq!(
        out.code,
        Some(1),
        "a failing check must exit 1:\n{}",
        out.stdout
    );
    assert_complete(out, id);
    let expected = format!("FAIL {id}/{failing}: {reason}");
    let got = line(out, &format!("{id}/{failing}"));
    assert!(
        got.starts_with(&expected),
        "expected\n  {expected}\ngot\n  {got}"
    );
    for name in passing {
        let l = line(out, &format!("{id}/{name}"));
        assert!(l.starts_with("PASS "), "'{name}' should still pass: {l}");
    }
}

#[test]
fn every_workspace_plugin_passes() {
    let plugins = cdylib_plugins();
    let names: Vec<&str> = plugins.iter().map(|(n, _)| n.as_str()).collect();
    for expected in [
        "arm",
        "delay-line",
        "esn",
        "legendre",
        "narma",
        "random-input",
    ] {
        assert!(names.contains(&expected), "no {expected} among {names:?}");
    }
    let mut rejected = Vec::new();
    for (name, _) in &plugins {
        let out = check(&plugin_library(name), &[]);
        eprintln!("{name}: {}", out.stdout.lines().last().unwrap_or(""));
        if !out.success() || out.stdout.contains("FAIL ") {
            rejected.push(format!("{name}:\n{}{}", out.stdout, out.stderr));
        }
    }
    assert!(
        rejected.is_empty(),
        "`physrc check` rejects workspace plugins:\n{}",
        rejected.join("\n")
    );
}

#[test]
fn delay_line_passes_by_id() {
    let out = run_physrc(["check", "delay-line"]);
    assert_complete(&out, "delay-line");
    assert!(out.success(), "{}", out.stdout);
}

#[test]
fn the_c_plugin_passes() {
    assert_passes(&c_lowpass(), "c-lowpass");
}

#[test]
fn a_missing_plugin_fails_the_load_check() {
    let out = run_physrc(["check", "no-such-plugin"]);
    assert_eq!(out.code, Some(1), "{out:?}");
    assert!(
        line(&out, "load").starts_with("FAIL load: no plugin with a component 'no-such-plugin'"),
        "{}",
        out.stdout
    );
}

#[test]
fn a_library_without_the_entry_symbol_fails_the_load_check() {
    let lib = c_fixture("no-entry");
    let out = check(&lib, &[]);
    assert_eq!(out.code, Some(1), "{out:?}");
    assert_eq!(
        line(&out, "load"),
        format!(
            "FAIL load: cannot load plugin {}: no 'physrc_get_entry' symbol: not a physrc plugin",
            lib.display()
        )
    );
}

#[test]
fn wrong_major_version_fails_load_and_skips_the_rest() {
    let lib = c_fixture("wrong-major");
    let out = check(&lib, &[]);
    assert_eq!(out.code, Some(1), "{out:?}");
    let expected = format!(
        "FAIL load: plugin {} was built for physrc ABI 2.2.0, this host speaks ABI 1.x",
        lib.display()
    );
    assert!(line(&out, "load").starts_with(&expected), "{}", out.stdout);
    for name in check_names() {
        assert_eq!(
            line(&out, name),
            format!("SKIP {name}: the library did not load")
        );
    }
    assert!(out.stdout.contains("summary: "), "{}", out.stdout);
}

#[test]
fn duplicate_value_reference_is_named() {
    let out = check(&rust_fixture("dup-vr"), &[]);
    assert_rejected(
        &out,
        "dup-vr",
        "descriptor",
        "duplicate value reference 3 (variables 'a' and 'b')",
        &["lifecycle", "call-sequence", "reset", "finite-outputs"],
    );
    // No snapshots advertised: not testable, which is neither pass nor fail.
    let state = line(&out, "dup-vr/state");
    assert_eq!(
        state, "N/A dup-vr/state: state snapshots are not advertised",
        "{}",
        out.stdout
    );
}

#[test]
fn do_step_before_initialization_is_caught() {
    let out = check(&c_fixture("early-step"), &[]);
    assert_rejected(
        &out,
        "early-step",
        "call-sequence",
        "do_step before exit_initialization (state INSTANTIATED) returned OK, expected ERROR; \
         do_step before exit_initialization (state INITIALIZATION) returned OK, expected ERROR",
        &[
            "descriptor",
            "lifecycle",
            "reset",
            "state",
            "finite-outputs",
            "fp-control",
        ],
    );
}

#[test]
fn nan_output_is_named() {
    let out = check(&c_fixture("nan-output"), &[]);
    assert_rejected(
        &out,
        "nan-output",
        "finite-outputs",
        "output 'y[1]' is NaN after do_step at t = 0",
        &["descriptor", "call-sequence", "reset", "isolation", "state"],
    );
    // Exactly one defect, so exactly one failing check.
    assert_eq!(out.stdout.matches("FAIL ").count(), 1, "{}", out.stdout);
}

#[test]
fn a_panic_comes_back_as_fatal_and_is_final() {
    let out = check(&rust_fixture("panic-step"), &[]);
    let panic = "plugin panicked: deliberate panic in do_step at t = 0.02";
    assert_rejected(
        &out,
        "panic-step",
        "finite-outputs",
        &format!("do_step at t = 0.02 returned FATAL: {panic}"),
        &["descriptor", "start-values", "instances", "fatal-is-final"],
    );
    assert_eq!(
        line(&out, "panic-step/fatal-is-final"),
        format!(
            "PASS panic-step/fatal-is-final (do_step at t = 0.02 returned FATAL ({panic}); \
             every later call returned FATAL or ERROR)"
        )
    );
}

#[test]
fn an_abort_fails_its_checks_not_the_checker() {
    let out = check(&c_fixture("abort-step"), &[]);
    assert_rejected(
        &out,
        "abort-step",
        "finite-outputs",
        "aborted: signal 6 (SIGABRT) in do_step at t = 0",
        &["descriptor", "start-values"],
    );
}

#[test]
fn a_segfault_fails_its_checks_not_the_checker() {
    let out = check(&c_fixture("segfault-step"), &[]);
    assert_rejected(
        &out,
        "segfault-step",
        "finite-outputs",
        "crashed: signal 11 (SIGSEGV) in do_step at t = 0",
        &["descriptor", "start-values"],
    );
}

#[test]
fn a_hang_times_out() {
    let out = check(&c_fixture("hang-terminate"), &["--timeout", "2"]);
    assert_rejected(
        &out,
        "hang-terminate",
        "lifecycle",
        "timed out after 2 s in terminate",
        &["descriptor", "finite-outputs", "state", "threads"],
    );
}

#[test]
fn a_changed_rounding_mode_is_named() {
    let out = check(&c_fixture("fp-mode"), &[]);
    let reason = if cfg!(any(target_arch = "x86_64", target_arch = "aarch64")) {
        "do_step at t = 0 changed the floating-point control state: "
    } else {
        ""
    };
    if reason.is_empty() {
        return; // not checked on this architecture
    }
    assert_rejected(&out, "fp-mode", "fp-control", reason, &["descriptor"]);
    assert!(
        line(&out, "fp-mode/fp-control").contains("rounding to nearest → toward zero"),
        "{}",
        out.stdout
    );
}

/// ABI 1.1: a dimension that names an output as its "structural parameter"
/// fails the structural check, which says why.
#[test]
fn a_false_dimension_fails_the_structural_check() {
    let out = check(&c_fixture("false-dimension"), &[]);
    assert_eq!(out.code, Some(1), "{out:?}");
    let structural = line(&out, "false-dimension/structural");
    assert!(
        structural.starts_with("FAIL")
            && structural.contains("'steps' sizes 'y' but is not a scalar i64 parameter"),
        "{}",
        out.stdout
    );
}
