//! The `physrc` command line as a user runs it: list, inspect, simulate,
//! and clear errors for bad input.

use physrc_tests::{run_physrc, scratch};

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
