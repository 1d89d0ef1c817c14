//! The `physrc` command line as a user runs it: list, inspect, simulate,
//! and clear errors for bad input.

use physrc_tests::{c_fixture, library_file, physrc, plugin_library, run_physrc, scratch};

#[test]
fn list_shows_the_reference_plugins() {
    let out = run_physrc(["list"]);
    assert!(out.success(), "physrc list failed: {out:?}");
    for id in ["delay-line", "random-input"] {
        assert!(
            out.stdout
                .lines()
                .any(|l| l.split_whitespace().next() == Some(id)),
            "`physrc list` does not show {id}:\n{}",
            out.stdout
        );
    }
}

/// `physrc ARGS` with `dir` as the only extra search folder.
fn with_path(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    physrc()
        .env("PHYSRC_PLUGIN_PATH", dir)
        .args(args)
        .output()
        .expect("physrc runs")
}

#[test]
fn a_library_that_aborts_when_loaded_costs_list_one_line() {
    let dir = scratch("abort-on-load");
    let lib = dir.join(library_file("abort-on-load"));
    std::fs::copy(c_fixture("abort-on-load"), &lib).unwrap();
    let out = with_path(&dir, &["list"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let name = library_file("abort-on-load");
    let about: Vec<&str> = stdout.lines().filter(|l| l.contains(&name)).collect();
    assert_eq!(about.len(), 1, "{stdout}");
    assert!(
        about[0].starts_with("skipped: ")
            && about[0].contains("crashed while loading (signal 6, SIGABRT)"),
        "{stdout}"
    );
    assert!(
        stdout.lines().any(|l| l.starts_with("delay-line ")),
        "{stdout}"
    );
    // A mistyped id scans the path too: a clear error, not a crash.
    let out = with_path(&dir, &["inspect", "delay-lin"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("no plugin with a component 'delay-lin'"),
        "{stderr}"
    );
}

#[test]
fn a_component_id_offered_twice_is_an_error_naming_both_libraries() {
    let dir = scratch("duplicate-id");
    let copy = dir.join(library_file("delay-line-copy"));
    let original = plugin_library("delay-line");
    std::fs::copy(&original, &copy).unwrap();
    for args in [
        &["inspect", "delay-line"][..],
        &["simulate", "delay-line", "--stop-time", "1", "--step", "1"],
    ] {
        let out = with_path(&dir, args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("two plugins on the search path have a component 'delay-line'")
                && stderr.contains(&copy.display().to_string())
                && stderr.contains(&*original.file_name().unwrap().to_string_lossy()),
            "{stderr}"
        );
    }
    let out = with_path(&dir, &["list"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("skipped: two plugins have a component 'delay-line'"),
        "{stdout}"
    );
}

#[test]
fn inspect_json_has_the_variable_table() {
    let out = run_physrc(["inspect", "delay-line", "--json"]);
    assert!(out.success(), "physrc inspect failed: {out:?}");
    let json: serde_json::Value = serde_json::from_str(&out.stdout)
        .unwrap_or_else(|e| panic!("inspect --json is not JSON ({e}):\n{}", out.stdout));
    assert_eq!(json["id"], "delay-line");
    assert_eq!(json["role"], "model");
    let vars = json["variables"].as_array().expect("a variables array");
    let var = |name: &str| {
        vars.iter()
            .find(|v| v["name"] == name)
            .unwrap_or_else(|| panic!("no variable '{name}' in {json}"))
    };
    assert_eq!(var("taps")["causality"], "parameter");
    assert_eq!(var("taps")["type"], "i64");
    assert_eq!(var("taps")["start"], serde_json::json!([51]));
    assert_eq!(var("u")["causality"], "input");
    assert_eq!(var("y")["causality"], "output");
    assert_eq!(var("y")["length"], 51, "y has `taps` elements");
    assert_eq!(var("y")["length_from"]["parameter"], "taps");
    assert_eq!(var("y")["length_from"]["factor"], 1);
    assert_eq!(var("taps")["range"], serde_json::json!([1, 64]));
    for v in vars {
        for key in [
            "value_ref",
            "type",
            "causality",
            "length",
            "start",
            "unit",
            "description",
        ] {
            assert!(v.get(key).is_some(), "variable {v} lacks '{key}'");
        }
    }
}

#[test]
fn simulate_delay_line_prints_the_shifted_input() {
    let dir = scratch("simulate-delay");
    let csv = dir.join("u.csv");
    std::fs::write(&csv, "time,u\n0,0.5\n1,0.25\n2,-1\n3,2\n4,0.125\n").unwrap();
    let out = run_physrc([
        "simulate".as_ref(),
        "delay-line".as_ref(),
        "--set".as_ref(),
        "taps=3".as_ref(),
        "--input".as_ref(),
        csv.as_os_str(),
        "--stop-time".as_ref(),
        "5".as_ref(),
        "--step".as_ref(),
        "1".as_ref(),
        "--outputs".as_ref(),
        "y[0],y[1],y[2]".as_ref(),
    ] as [&std::ffi::OsStr; 12]);
    assert!(out.success(), "physrc simulate failed: {out:?}");
    assert_eq!(
        out.stdout,
        "time,y[0],y[1],y[2]\n\
         0.0,0.0,0.0,0.0\n\
         1.0,0.5,0.0,0.0\n\
         2.0,0.25,0.5,0.0\n\
         3.0,-1.0,0.25,0.5\n\
         4.0,2.0,-1.0,0.25\n\
         5.0,0.125,2.0,-1.0\n"
    );
}

/// `physrc simulate delay-line` with extra arguments and an input table.
fn simulate_with(test: &str, table: &str, extra: &[&str]) -> physrc_tests::Output {
    let dir = scratch(test);
    let csv = dir.join("u.csv");
    std::fs::write(&csv, table).unwrap();
    let mut args: Vec<std::ffi::OsString> = ["simulate", "delay-line", "--input"]
        .iter()
        .map(Into::into)
        .collect();
    args.push(csv.into_os_string());
    args.extend(
        ["--stop-time", "2", "--step", "1"]
            .iter()
            .chain(extra)
            .map(Into::into),
    );
    run_physrc(args)
}

#[test]
fn unknown_variable_in_set_is_named() {
    let out = simulate_with("set-unknown", "time,u\n0,1\n", &["--set", "tapz=3"]);
    assert!(
        !out.success(),
        "an unknown --set variable was accepted: {out:?}"
    );
    assert!(
        out.stderr.contains("tapz") && out.stderr.contains("no variable"),
        "the error does not name the unknown variable 'tapz':\n{}",
        out.stderr
    );
}

#[test]
fn malformed_csv_names_file_line_and_column() {
    let out = simulate_with("csv-bad-number", "time,u\n0,1\n1,abc\n", &[]);
    assert!(!out.success(), "a malformed CSV was accepted: {out:?}");
    assert!(
        out.stderr.contains("u.csv:3")
            && out.stderr.contains("column 2")
            && out.stderr.contains("'abc'"),
        "the error does not point at u.csv line 3, column 2, 'abc':\n{}",
        out.stderr
    );
}

#[test]
fn csv_column_of_unknown_variable_is_named() {
    let out = simulate_with("csv-unknown-column", "time,v\n0,1\n", &[]);
    assert!(
        !out.success(),
        "an unknown CSV column was accepted: {out:?}"
    );
    assert!(
        out.stderr.contains("u.csv:1") && out.stderr.contains("'v'"),
        "the error does not name the file, line and unknown column 'v':\n{}",
        out.stderr
    );
}

#[test]
fn csv_row_with_missing_values_is_named() {
    let out = simulate_with("csv-short-row", "time,u\n0,1\n1\n", &[]);
    assert!(!out.success(), "a short CSV row was accepted: {out:?}");
    assert!(
        out.stderr.contains("u.csv:3"),
        "the error does not point at u.csv line 3:\n{}",
        out.stderr
    );
}

#[test]
fn spreadsheet_csv_with_quotes_and_a_byte_order_mark_is_read() {
    let table = "\u{feff}\"time\",\"u\"\n0,1\n\"1\",2\n";
    let out = simulate_with(
        "csv-bom",
        table,
        &["--set", "taps=2", "--outputs", "y[0],y[1]"],
    );
    assert!(out.success(), "{out:?}");
    assert_eq!(
        out.stdout,
        "time,y[0],y[1]\n0.0,0.0,0.0\n1.0,1.0,0.0\n2.0,2.0,1.0\n"
    );
}

#[test]
fn a_repeated_or_earlier_time_is_refused_with_its_line() {
    for (table, line) in [
        ("time,u\n0,1\n1,2\n1,3\n", "u.csv:4"),
        ("time,u\n0,1\n2,2\n1,3\n", "u.csv:4"),
    ] {
        let out = simulate_with("csv-repeat", table, &[]);
        assert!(!out.success(), "{out:?}");
        assert!(
            out.stderr.contains(line) && out.stderr.contains("times must increase"),
            "{}",
            out.stderr
        );
    }
}

#[test]
fn stop_times_are_whole_steps_within_the_budget_and_may_be_negative_values() {
    let cases: [(&[&str], &str); 5] = [
        (&["--stop-time", "2.5", "--step", "1"], "error: --stop-time 2.5 is not a whole number of steps of 1 s (2.5 steps); use --stop-time 2 or 3"),
        (&["--stop-time", "1e12", "--step", "1e-9"], "more than the 10000000 one simulate runs"),
        (&["--stop-time", "-1", "--step", "1"], "error: --stop-time: must be a finite number >= 0, got -1"),
        (&["--stop-time=-1", "--step", "1"], "error: --stop-time: must be a finite number >= 0, got -1"),
        (&["--stop-time", "1", "--step", "-0.5"], "error: --step: must be a finite number > 0, got -0.5"),
    ];
    let others: [(&[&str], &str); 3] = [
        (
            &["check", "delay-line", "--timeout", "-2"],
            "error: --timeout must be a number of seconds > 0, got -2",
        ),
        (
            &["check", "delay-line", "--timeout", "1e300"],
            "error: --timeout must be at most 2592000 s (30 days), got 1e300",
        ),
        (
            &["check", "delay-line", "--jobs", "0"],
            "error: --jobs must be at least 1, got 0",
        ),
    ];
    for (args, want) in others {
        let out = run_physrc(args.iter().copied());
        assert_eq!(out.code, Some(2), "{args:?}: {out:?}");
        assert_eq!(out.stderr.trim_end(), want, "{args:?}");
    }
    for (args, want) in cases {
        let mut all = vec!["simulate", "delay-line"];
        all.extend_from_slice(args);
        let out = run_physrc(all);
        assert_eq!(out.code, Some(2), "{args:?}: {out:?}");
        assert!(out.stderr.contains(want), "{args:?}: {}", out.stderr);
        assert_eq!(out.stderr.trim_end().lines().count(), 1, "{}", out.stderr);
    }
}

#[test]
fn a_closed_stdout_ends_quietly_with_status_0() {
    use std::process::Stdio;
    for args in [&["list", "--json"][..], &["inspect", "cc-arm"]] {
        let mut child = physrc()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Hang up before it writes (it scans the search path first), as a
        // `| head` that has seen enough does.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{args:?}: {out:?}");
        assert_eq!(String::from_utf8_lossy(&out.stderr), "", "{args:?}");
    }
}
#[test]
fn an_error_with_stderr_closed_still_exits_with_the_error_status() {
    use std::process::Stdio;
    let mut child = physrc()
        .args(["inspect", "no-such-plugin"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    // The error status of a failed command, not the 101 of a panic while
    // printing the error.
    assert!(
        !status.success() && status.code() != Some(101),
        "inspect of an unknown plugin with stderr closed: {status}"
    );
}

/// The descriptor of `plugin` with `sets` applied, as `inspect --json` prints it.
fn inspect_json(plugin: &str, sets: &[&str]) -> serde_json::Value {
    let mut args = vec!["inspect", plugin, "--json"];
    for set in sets {
        args.extend(["--set", set]);
    }
    let out = run_physrc(args);
    assert!(out.success(), "physrc inspect failed: {out:?}");
    serde_json::from_str(&out.stdout).expect("inspect --json prints JSON")
}

fn lengths(json: &serde_json::Value) -> std::collections::BTreeMap<String, u64> {
    json["variables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            (
                v["name"].as_str().unwrap().to_string(),
                v["length"].as_u64().unwrap(),
            )
        })
        .collect()
}

/// ABI 1.1: array lengths follow the structural parameter they name.
#[test]
fn inspect_set_shows_lengths_that_follow_the_structural_parameter() {
    for (sections, n) in [(2, 6), (3, 9), (4, 12)] {
        let set = format!("sections={sections}");
        for arm in ["cc-arm", "cog-arm"] {
            let l = lengths(&inspect_json(arm, &[&set]));
            for array in ["pressure", "tip", "q", "qdot"] {
                assert_eq!(l[array], n, "{arm} {array} with {set}");
            }
        }
    }
    assert_eq!(lengths(&inspect_json("esn", &["n=7"]))["x"], 7);
    assert_eq!(lengths(&inspect_json("delay-line", &["taps=5"]))["y"], 5);
    let out = run_physrc(["inspect", "cc-arm", "--set", "sections=5"]);
    assert!(!out.success());
    assert!(
        out.stderr.contains("'sections'")
            && out.stderr.contains("1..=4")
            && out.stderr.contains("5"),
        "{}",
        out.stderr
    );
}

/// Each arm offers only the parameters that act on its model.
#[test]
fn each_arm_offers_only_its_own_parameters() {
    let cc = lengths(&inspect_json("cc-arm", &[]));
    let cog = lengths(&inspect_json("cog-arm", &[]));
    assert!(
        cc.contains_key("quad_order") && !cc.contains_key("cog_beta"),
        "{cc:?}"
    );
    assert!(
        cog.contains_key("cog_beta") && !cog.contains_key("quad_order"),
        "{cog:?}"
    );
}

/// An element past the resolved length is refused, naming index and length.
#[test]
fn simulate_refuses_an_element_beyond_the_resolved_length() {
    let out = run_physrc([
        "simulate",
        "cc-arm",
        "--set",
        "pressure[9]=5e5",
        "--stop-time",
        "0.1",
        "--step",
        "0.05",
    ]);
    assert_eq!(out.code, Some(2), "{out:?}");
    assert!(
        out.stderr.contains("index 9") && out.stderr.contains("'pressure' has 9 element(s)"),
        "{}",
        out.stderr
    );
    // With four sections the same element exists.
    let out = run_physrc([
        "simulate",
        "cc-arm",
        "--set",
        "pressure[9]=5e5",
        "--set",
        "sections=4",
        "--stop-time",
        "0.05",
        "--step",
        "0.05",
        "--outputs",
        "tip",
    ]);
    assert!(out.success(), "{out:?}");
    assert_eq!(
        out.stdout.lines().next().unwrap().split(',').count(),
        1 + 12
    );
}

#[test]
fn plot_reads_a_spreadsheet_csv_and_names_the_line_of_a_bad_cell() {
    let dir = scratch("plot-csv");
    let csv = dir.join("s.csv");
    let svg = dir.join("s.svg");
    std::fs::write(
        &csv,
        "\u{feff}\"time\",\"y\"\n# written by a spreadsheet\n0,1\n1,4\n",
    )
    .unwrap();
    let args = |file: &std::path::Path| -> Vec<std::ffi::OsString> {
        vec![
            "plot".into(),
            file.into(),
            "--y".into(),
            "y".into(),
            "-o".into(),
            svg.clone().into(),
        ]
    };
    let out = run_physrc(args(&csv));
    assert!(out.success(), "{out:?}");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    std::fs::write(&csv, "time,y\n# a comment\n0,1\n1,four\n").unwrap();
    let out = run_physrc(args(&csv));
    assert!(!out.success());
    assert!(
        out.stderr
            .contains("s.csv:4 column 2: 'four' is not a number"),
        "{}",
        out.stderr
    );
}

#[test]
fn bench_repeats_each_timed_run_and_refuses_zero_repeats() {
    let out = run_physrc([
        "bench",
        "cc-arm",
        "--seconds",
        "5",
        "--no-accuracy",
        "--repeat",
        "2",
    ]);
    assert!(out.success(), "physrc bench failed: {out:?}");
    assert!(
        out.stdout.contains("fastest of 2 runs"),
        "the header does not say how the time was taken:\n{}",
        out.stdout
    );
    // One row per paper hold time, each with the fastest and the slowest factor.
    let rows: Vec<Vec<&str>> = out
        .stdout
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .filter(|w| w.len() == 7 && w[0].parse::<f64>().is_ok())
        .collect();
    assert_eq!(rows.len(), 7, "expected 7 τ rows:\n{}", out.stdout);
    for w in &rows {
        let (fastest, slowest): (f64, f64) = (w[2].parse().unwrap(), w[3].parse().unwrap());
        assert!(
            fastest >= slowest && slowest > 0.0,
            "τ = {}: fastest {fastest} below slowest {slowest}",
            w[0]
        );
    }
    let zero = run_physrc(["bench", "cc-arm", "--repeat", "0"]);
    assert!(
        !zero.success() && zero.stderr.contains("--repeat"),
        "--repeat 0 was not refused by name: {zero:?}"
    );
}

/// `compare` on the paper run's own summary: identical against itself; one
/// capacity moved by 6 of its standard errors is found, listed first and
/// fails `--max-z 5`; a folder without a summary is an error naming it.
#[test]
fn compare_finds_a_moved_mean_in_standard_errors() {
    let root = physrc_tests::workspace_root();
    let reference = root.join("docs/paper-run/summary.csv");
    let text = std::fs::read_to_string(&reference).expect("docs/paper-run/summary.csv");
    let out = run_physrc([
        "compare".as_ref(),
        reference.as_os_str(),
        reference.as_os_str(),
        "--max-z".as_ref(),
        "0".as_ref(),
    ]);
    assert!(out.success(), "{out:?}");
    assert!(out.stdout.contains("rms 0.00, max 0.00"), "{}", out.stdout);
    let rows = text.lines().count() - 1;
    let compared: usize = out
        .stdout
        .split(" value(s)")
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(
        compared > 1000
            && out
                .stdout
                .contains(&format!("; {compared} identical to the last bit")),
        "{}",
        out.stdout
    );

    // Move C_1 at A = 1, tau = 4 by 6 standard errors (std/sqrt(n)).
    let dir = scratch("compare");
    let mut moved = String::new();
    for (i, line) in text.lines().enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let is_target = line.starts_with("\"drive.amplitude=1.0,timing.tau=4.0\"")
            && line.contains(",legendre,C_1,C_n,");
        if i > 0 && is_target {
            let k = cells.len();
            let (mean, std, n): (f64, f64, f64) = (
                cells[k - 4].parse().unwrap(),
                cells[k - 3].parse().unwrap(),
                cells[k - 2].parse().unwrap(),
            );
            let shifted = (mean + 6.0 * std / n.sqrt()).to_string();
            let mut c: Vec<String> = cells.iter().map(|s| s.to_string()).collect();
            c[k - 4] = shifted;
            moved += &c.join(",");
        } else {
            moved += line;
        }
        moved.push('\n');
    }
    assert_eq!(moved.lines().count() - 1, rows);
    let run = dir.join("summary.csv");
    std::fs::write(&run, &moved).unwrap();
    let out = run_physrc([
        "compare".as_ref(),
        reference.as_os_str(),
        dir.as_os_str(),
        "--max-z".as_ref(),
        "5".as_ref(),
    ]);
    assert_eq!(out.code, Some(1), "{out:?}");
    let first = out
        .stdout
        .lines()
        .find(|l| l.trim_start().starts_with('+'))
        .unwrap_or("");
    assert!(
        first.contains("+6.00") && first.contains("C_1") && first.contains("timing.tau=4.0"),
        "the moved value is not listed first:\n{}",
        out.stdout
    );

    let empty = scratch("compare-empty");
    let out = run_physrc(["compare".as_ref(), reference.as_os_str(), empty.as_os_str()]);
    assert_eq!(out.code, Some(2), "{out:?}");
    assert!(
        out.stderr.contains("cannot read") && out.stderr.contains("compare-empty"),
        "{}",
        out.stderr
    );
}

#[test]
fn outputs_take_the_node_selectors_ranges_included() {
    let table = "time,u\n0,1\n1,2\n";
    let out = simulate_with(
        "outputs-range",
        table,
        &["--set", "taps=3", "--outputs", "y[1..3],y[0]"],
    );
    assert!(out.success(), "{out:?}");
    assert_eq!(
        out.stdout,
        // The delay line's taps: y[0] is u one step late, y[1] two.
        "time,y[1],y[2],y[0]\n0.0,0.0,0.0,0.0\n1.0,0.0,0.0,1.0\n2.0,1.0,0.0,2.0\n"
    );
    // A range past the array is refused with its length.
    let out = simulate_with(
        "outputs-bad-range",
        table,
        &["--set", "taps=3", "--outputs", "y[1..4]"],
    );
    assert!(!out.success(), "{out:?}");
    assert!(out.stderr.contains("a < b <= 3"), "{}", out.stderr);
}

#[test]
fn a_set_input_that_the_table_overrides_gets_a_note() {
    let table = "time,u\n1,2\n";
    let out = simulate_with(
        "set-overridden",
        table,
        &["--set", "u=5", "--set", "taps=2"],
    );
    assert!(out.success(), "{out:?}");
    assert!(
        out.stderr
            .contains("note: --set 'u=5' holds only until t = 1")
            && out.stderr.contains("u.csv sets 'u'"),
        "{}",
        out.stderr
    );
    // The --set held before the table's first row: y[0] at t = 1 is 5.
    assert_eq!(
        out.stdout,
        "time,y[0],y[1]\n0.0,0.0,0.0\n1.0,5.0,0.0\n2.0,2.0,5.0\n"
    );
    // A parameter the table cannot set gets no note.
    assert!(!out.stderr.contains("taps=2"), "{}", out.stderr);
}
