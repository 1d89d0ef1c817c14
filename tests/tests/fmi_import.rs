//! FMU import against FMUs that behave like the standard's reference FMUs,
//! written in C under `tests/fmu/`: one that asks to end the simulation
//! (FMI 3.0 and 2.0), one with Boolean, integer, enumeration and String
//! variables whose outputs are calculated during initialization and whose
//! model description has no `version`, one that reads its resources folder.
//! Each passes every `physrc check`; a terminate request ends `simulate`
//! normally with the row of the time reached and fails a trial only when
//! the scenario needed more samples; `inspect` shows what import skips; a
//! binary that aborts while loading gets an error, not a dead process.

mod common;

use common::{Scenario, Task};
use physrc_tests::{compile_c, run_physrc, scratch, workspace_root};
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Package `tests/fmu/{stem}.c` (built with `defines`) and its model
/// description as `dir/{name}`, with `resources` (name, bytes) under
/// `resources/`. FMI 2.0 sources end in `2`.
fn fmu(
    dir: &Path,
    stem: &str,
    defines: &[&str],
    resources: &[(&str, &[u8])],
    name: &str,
) -> PathBuf {
    let mut flags = vec!["-shared", "-fPIC"];
    flags.extend_from_slice(defines);
    let so = compile_c(
        &format!("tests/fmu/{stem}.c"),
        &format!("{stem}{}.so", defines.join("")),
        &flags,
    );
    let folder = if stem.ends_with('2') {
        "linux64"
    } else {
        "x86_64-linux"
    };
    let xml = std::fs::read(workspace_root().join(format!("tests/fmu/{stem}.xml"))).unwrap();
    let path = dir.join(name);
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), xml),
        (
            format!("binaries/{folder}/{stem}.so"),
            std::fs::read(so).unwrap(),
        ),
    ];
    for (file, bytes) in resources {
        entries.push((format!("resources/{file}"), bytes.to_vec()));
    }
    for (entry, bytes) in entries {
        zip.start_file(entry, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(&bytes).unwrap();
    }
    zip.finish().unwrap();
    path
}

fn all_test_fmus(dir: &Path) -> Vec<PathBuf> {
    vec![
        fmu(dir, "stair3", &[], &[], "stair3.fmu"),
        fmu(dir, "stair2", &[], &[], "stair2.fmu"),
        fmu(dir, "types3", &[], &[], "types3.fmu"),
        fmu(dir, "resource2", &[], &[("y.txt", b"abc")], "resource2.fmu"),
    ]
}

#[test]
fn reference_like_fmus_pass_every_check() {
    let dir = scratch("fmi-import-check");
    for path in all_test_fmus(&dir) {
        let r = run_physrc(["check".as_ref(), path.as_os_str()]);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert!(r.success(), "{name}: {}{}", r.stdout, r.stderr);
        let lines: Vec<&str> = r.stdout.lines().collect();
        // load + 19 checks + summary.
        assert_eq!(lines.len(), 21, "{name}: {}", r.stdout);
        for line in &lines[..20] {
            assert!(
                line.starts_with("PASS ") || line.starts_with("N/A "),
                "{name}: {line}"
            );
        }
        assert!(lines[20].contains(" 0 failed"), "{name}: {}", lines[20]);
        // What physrc cannot test is said so, not passed or failed.
        assert!(
            r.stdout
                .contains("/state: state snapshots are not advertised"),
            "{name}: {}",
            r.stdout
        );
    }
    let types = run_physrc(["check".as_ref(), dir.join("types3.fmu").as_os_str()]);
    assert!(
        types.stdout.contains(
            "PASS types3/descriptor (13 variables, role model; no version (optional in FMI))"
        ),
        "{}",
        types.stdout
    );
    assert!(
        types.stdout.contains(
            "outputs the FMU calculates during initialization not compared there: y, flag_out, count, small_out, big_out, mode_out"
        ),
        "{}",
        types.stdout
    );
}

#[test]
fn a_terminate_request_ends_simulate_normally_with_the_row_it_reached() {
    let dir = scratch("fmi-import-terminate");
    for stem in ["stair3", "stair2"] {
        let path = fmu(&dir, stem, &[], &[], &format!("{stem}.fmu"));
        let r = run_physrc([
            "simulate".as_ref(),
            path.as_os_str(),
            "--stop-time".as_ref(),
            "10".as_ref(),
            "--step".as_ref(),
            "0.2".as_ref(),
        ]);
        assert!(r.success(), "{stem}: {}", r.stderr);
        let rows: Vec<&str> = r.stdout.lines().collect();
        assert_eq!(rows[0], "time,counter", "{stem}");
        // t = 0, 0.2, …, 9: 46 rows, the last one the time the FMU reached.
        assert_eq!(rows.len(), 1 + 46, "{stem}: {}", r.stdout);
        assert_eq!(rows[46], "9.0,10", "{stem}");
        assert_eq!(rows[45], "8.8,9", "{stem}");
        assert!(
            r.stderr.contains(
                "asked to end the simulation at t=9; the run stops there (step 45 of 50)"
            ),
            "{stem}: {}",
            r.stderr
        );
        // A step that ends between grid points ends the run at the event.
        let r = run_physrc([
            "simulate".as_ref(),
            path.as_os_str(),
            "--stop-time".as_ref(),
            "12".as_ref(),
            "--step".as_ref(),
            "0.4".as_ref(),
        ]);
        assert!(r.success(), "{stem}: {}", r.stderr);
        let last = r.stdout.lines().last().unwrap();
        assert_eq!(last, "9.0,10", "{stem}: {}", r.stdout);
        assert!(r.stderr.contains("at t=9;"), "{stem}: {}", r.stderr);
    }
}

/// `physrc run` of a one-trial scenario on `model`; the trial's record.
fn trial(dir: &Path, name: &str, model: &Path) -> Value {
    let text = Scenario::around(&model.display().to_string())
        .name(name)
        .seed(5)
        .nodes(&["x"])
        .lambda("\"auto\"")
        .phases(20, 100, 100)
        .tasks([Task::legendre(10, 51)])
        .toml();
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let out = dir.join(format!("{name}-out"));
    let r = run_physrc([
        "run".as_ref(),
        file.as_os_str(),
        "--output".as_ref(),
        out.as_os_str(),
        "--quiet".as_ref(),
    ]);
    let log = std::fs::read_to_string(out.join("trials.jsonl"))
        .unwrap_or_else(|e| panic!("{name}: no trial log ({e}): {}", r.stderr));
    serde_json::from_str(log.lines().next().expect("one record")).unwrap()
}

#[test]
fn a_trial_fails_on_a_terminate_request_only_when_it_needed_more_samples() {
    let dir = scratch("fmi-import-trial");
    // 220 steps: a request at the last one ends the trial normally.
    let at_end = fmu(&dir, "shift3", &["-DEND_AFTER=220"], &[], "end220.fmu");
    let record = trial(&dir, "at-end", &at_end);
    assert_eq!(record["status"], "ok", "{record}");
    let early = fmu(&dir, "shift3", &["-DEND_AFTER=50"], &[], "end50.fmu");
    let record = trial(&dir, "early", &early);
    assert_eq!(record["status"], "failed", "{record}");
    let text = record.to_string();
    assert!(
        text.contains(
            "it asked to end the simulation at t=50, but the scenario needs samples until t=220"
        ),
        "{text}"
    );
}

#[test]
fn booleans_integers_and_enumerations_are_set_and_read_within_their_ranges() {
    let dir = scratch("fmi-import-types");
    let path = fmu(&dir, "types3", &[], &[], "types3.fmu");
    let simulate = |sets: &[&str]| {
        let mut args: Vec<&std::ffi::OsStr> = vec!["simulate".as_ref(), path.as_os_str()];
        for s in sets {
            args.push("--set".as_ref());
            args.push(s.as_ref());
        }
        args.extend(["--stop-time", "0.2", "--step", "0.1"].map(std::ffi::OsStr::new));
        run_physrc(args)
    };
    let r = simulate(&[]);
    assert!(r.success(), "{}", r.stderr);
    assert_eq!(
        r.stdout,
        "time,y,flag_out,count,small_out,big_out,mode_out\n0.0,2.0,1,5,-6,8,2\n0.1,2.0,1,6,-6,8,2\n0.2,2.0,1,7,-6,8,2\n"
    );
    let r = simulate(&[
        "flag=1",
        "n=-40",
        "small=127",
        "big=9223372036854775807",
        "mode=1",
        "u=3",
    ]);
    assert!(r.success(), "{}", r.stderr);
    assert_eq!(
        r.stdout.lines().nth(1).unwrap(),
        // big_out is a UInt32: 2^63 - 1 + 1 wraps to 0 in the FMU itself.
        "0.0,6.0,0,-40,254,0,1"
    );
    for (set, expected) in [
        (
            "small=128",
            "'small': 128 does not fit FMI 3.0 Int8 (-128..=127)",
        ),
        ("small=-129", "'small': -129 does not fit FMI 3.0 Int8"),
        ("flag=2", "'flag': 2 does not fit FMI 3.0 Boolean (0..=1)"),
        ("big=-1", "'big': -1 does not fit FMI 3.0 UInt64"),
        ("n=2147483648", "'n': 2147483648 does not fit FMI 3.0 Int32"),
    ] {
        let r = simulate(&[set]);
        assert_eq!(r.code, Some(2), "{set}: {}", r.stdout);
        assert!(r.stderr.contains(expected), "{set}: {}", r.stderr);
        assert!(
            r.stderr.contains(&format!("{}: '", path.display())),
            "{set}: the file is not named: {}",
            r.stderr
        );
        assert!(
            r.stderr.contains(&format!("--set '{set}'")),
            "{set}: {}",
            r.stderr
        );
    }
    // The FMU's own refusal of a value comes through with its reason.
    let r = simulate(&["mode=3"]);
    assert_eq!(r.code, Some(2), "{}", r.stdout);
    assert!(
        r.stderr.contains("mode must be off (1) or on (2)"),
        "{}",
        r.stderr
    );
}

#[test]
fn an_fmu_finds_its_resources_folder() {
    let dir = scratch("fmi-import-resources");
    let with = fmu(&dir, "resource2", &[], &[("y.txt", b"abc")], "with.fmu");
    let without = fmu(&dir, "resource2", &[], &[], "without.fmu");
    let first_row = |path: &Path, sets: &[&str]| {
        let mut args: Vec<&std::ffi::OsStr> = vec!["simulate".as_ref(), path.as_os_str()];
        for s in sets {
            args.push("--set".as_ref());
            args.push(s.as_ref());
        }
        args.extend(["--stop-time", "0.1", "--step", "0.1"].map(std::ffi::OsStr::new));
        let r = run_physrc(args);
        assert!(r.success(), "{}", r.stderr);
        r.stdout.lines().nth(1).unwrap().to_string()
    };
    assert_eq!(first_row(&with, &[]), "0.0,97,1");
    assert_eq!(first_row(&with, &["upper=1"]), "0.0,65,1");
    assert_eq!(first_row(&without, &[]), "0.0,-1,2");
}

#[test]
fn inspect_shows_what_import_skips_calculates_and_lacks() {
    let dir = scratch("fmi-import-inspect");
    let path = fmu(&dir, "types3", &[], &[], "types3.fmu");
    let r = run_physrc(["inspect".as_ref(), path.as_os_str()]);
    assert!(r.success(), "{}", r.stderr);
    let out = &r.stdout;
    assert!(
        out.starts_with("types3 — Types3 (no version, role model)\n"),
        "{out}"
    );
    let row = |name: &str| {
        out.lines()
            .find(|l| l.split_whitespace().nth(1) == Some(name))
            .unwrap_or_else(|| panic!("no row {name}: {out}"))
            .to_string()
    };
    assert!(
        row("small_out").contains("-6 (calc.)"),
        "{}",
        row("small_out")
    );
    assert!(row("y").contains("2 (calc.)"), "{}", row("y"));
    assert!(row("big").contains(" 7 "), "{}", row("big"));
    assert!(
        out.contains("not shown (physrc cannot hold these variables):"),
        "{out}"
    );
    let label = row("label");
    assert!(label.contains("output"), "{label}");
    assert!(label.contains("String"), "{label}");
    assert!(label.contains("physrc has no string values"), "{label}");
    assert!(
        row("time").contains("physrc keeps the time itself"),
        "{out}"
    );
    let r = run_physrc(["inspect".as_ref(), path.as_os_str(), "--json".as_ref()]);
    assert!(r.success(), "{}", r.stderr);
    let json: Value = serde_json::from_str(&r.stdout).unwrap();
    let skipped: Vec<(&str, &str)> = json["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            (
                v["name"].as_str().unwrap(),
                v["type_name"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(skipped, [("time", "Float64"), ("label", "String")]);
    assert_eq!(
        json["calculated"],
        serde_json::json!(["y", "flag_out", "count", "small_out", "big_out", "mode_out"])
    );

    // An exported arm's FMI 2.0 `sections` is calculated by the FMU: its
    // value, not a placeholder; FMI 3.0 declares it as a start value.
    for version in ["2", "3"] {
        let arm = dir.join(format!("arm{version}.fmu"));
        let e = run_physrc([
            "fmu".as_ref(),
            "export".as_ref(),
            "cc-arm".as_ref(),
            "--fmi-version".as_ref(),
            version.as_ref(),
            "-o".as_ref(),
            arm.as_os_str(),
        ]);
        assert!(e.success(), "{}", e.stderr);
        let r = run_physrc(["inspect".as_ref(), arm.as_os_str()]);
        assert!(r.success(), "{}", r.stderr);
        let sections = r
            .stdout
            .lines()
            .find(|l| l.split_whitespace().nth(1) == Some("sections"))
            .unwrap_or_else(|| panic!("FMI {version}: no sections row: {}", r.stdout))
            .to_string();
        let start = sections.split_whitespace().nth(5).unwrap();
        assert_eq!(start, "3", "FMI {version}: {sections}");
    }
}

#[test]
fn a_binary_that_aborts_while_loading_is_an_error_not_a_dead_process() {
    let dir = scratch("fmi-import-abort");
    let source = dir.join("abort.c");
    std::fs::write(
        &source,
        "#include <stdlib.h>\n__attribute__((constructor)) static void boom(void) { abort(); }\n",
    )
    .unwrap();
    let so = compile_c(
        source.to_str().unwrap(),
        "abort-on-load.so",
        &["-shared", "-fPIC"],
    );
    let path = dir.join("aborts.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let xml = std::fs::read(workspace_root().join("tests/fmu/stair3.xml")).unwrap();
    for (entry, bytes) in [
        ("modelDescription.xml", xml),
        (
            "binaries/x86_64-linux/stair3.so",
            std::fs::read(so).unwrap(),
        ),
    ] {
        zip.start_file(entry, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(&bytes).unwrap();
    }
    zip.finish().unwrap();
    let commands: [&[&str]; 2] = [
        &["inspect"],
        &["simulate", "--stop-time", "1", "--step", "0.1"],
    ];
    for command in commands {
        let mut args: Vec<&std::ffi::OsStr> = command.iter().map(|a| a.as_ref()).collect();
        args.insert(1, path.as_os_str());
        let r = run_physrc(args);
        assert_eq!(r.code, Some(2), "{command:?}: {}{}", r.stdout, r.stderr);
        assert!(
            r.stderr.contains(&format!(
                "cannot load plugin {}: the FMU's binary binaries/x86_64-linux/stair3.so crashed while loading (signal 6, SIGABRT)",
                path.display()
            )),
            "{command:?}: {}",
            r.stderr
        );
    }
}

#[test]
fn an_fmu_whose_outputs_physrc_cannot_map_is_not_applicable_not_failed() {
    let dir = scratch("fmi-import-unmapped");
    let so = compile_c("tests/fmu/stair3.c", "stair3.so", &["-shared", "-fPIC"]);
    let xml = std::fs::read_to_string(workspace_root().join("tests/fmu/stair3.xml"))
        .unwrap()
        .replace(
            r#"<Int32 name="counter" valueReference="1" causality="output" variability="discrete" initial="exact" start="1"/>"#,
            r#"<String name="label" valueReference="1" causality="output" variability="discrete"/>"#,
        );
    assert!(xml.contains("label"));
    let path = dir.join("strings.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    for (entry, bytes) in [
        ("modelDescription.xml", xml.into_bytes()),
        (
            "binaries/x86_64-linux/stair3.so",
            std::fs::read(so).unwrap(),
        ),
    ] {
        zip.start_file(entry, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(&bytes).unwrap();
    }
    zip.finish().unwrap();
    let r = run_physrc(["check".as_ref(), path.as_os_str()]);
    assert!(r.success(), "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout.contains(
            "N/A stair3/descriptor: the FMU's outputs are all of types physrc does not map (String 'label'), so nothing can be read"
        ),
        "{}",
        r.stdout
    );
    assert!(!r.stdout.contains("FAIL"), "{}", r.stdout);
}
