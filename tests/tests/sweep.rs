//! Sweeps are reproducible whatever the execution: one thread or two,
//! sharded and merged or whole, give the same records.

mod common;

use common::{physrc, records, tempdir, Scenario};
use std::ffi::OsStr;
use std::path::Path;

/// A small sweep over a fast reservoir: 2 × 2 points, 3 trials each.
fn sweep() -> String {
    Scenario::small_esn(30)
        .seed(21)
        .phases(50, 300, 300)
        .sweep(
            3,
            r#""drive.amplitude" = [0.5, 1.0], "model.parameters.spectral_radius" = [0.5, 0.9]"#,
        )
        .toml()
}

fn run(dir: &Path, extra: &[&str]) {
    let scenario = dir.join("sweep.toml");
    std::fs::write(&scenario, sweep()).unwrap();
    run_scenario(&scenario, &dir.join("out"), extra);
}

fn run_scenario(scenario: &Path, out: &Path, extra: &[&str]) {
    let mut args: Vec<&OsStr> = vec![
        OsStr::new("run"),
        scenario.as_os_str(),
        OsStr::new("--output"),
        out.as_os_str(),
        OsStr::new("-q"),
    ];
    args.extend(extra.iter().map(OsStr::new));
    let result = physrc(&args);
    assert!(
        result.status.success(),
        "physrc run {extra:?} failed: {}",
        String::from_utf8_lossy(&result.stderr)
    );
}

#[test]
fn one_thread_equals_two_threads() {
    let one = tempdir("sweep-j1");
    let two = tempdir("sweep-j2");
    run(&one, &["--jobs", "1"]);
    run(&two, &["--jobs", "2"]);
    let (a, b) = (records(&one.join("out")), records(&two.join("out")));
    assert_eq!(a.len(), 12);
    assert!(a.iter().all(|r| r["status"] == "ok"));
    assert_eq!(a, b, "records differ between 1 and 2 threads");
}

#[test]
fn sharded_and_merged_equals_whole() {
    let dir = tempdir("sweep-shards");
    let scenario = dir.join("sweep.toml");
    std::fs::write(&scenario, sweep()).unwrap();
    run_scenario(&scenario, &dir.join("whole"), &["--jobs", "2"]);
    for k in 1..=3 {
        run_scenario(
            &scenario,
            &dir.join(format!("shard{k}")),
            &["--shard", &format!("{k}/3"), "--jobs", "1"],
        );
    }
    let shard1 = records(&dir.join("shard1"));
    assert_eq!(shard1.len(), 4, "a third of 12 trials");
    let merged = dir.join("merged");
    let result = physrc(&[
        OsStr::new("merge"),
        dir.join("shard1").as_os_str(),
        dir.join("shard2").as_os_str(),
        dir.join("shard3").as_os_str(),
        OsStr::new("--output"),
        merged.as_os_str(),
    ]);
    assert!(
        result.status.success(),
        "merge failed: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    assert_eq!(records(&merged), records(&dir.join("whole")));
    // An incomplete set of shards is reported, not silently accepted.
    let partial = physrc(&[
        OsStr::new("merge"),
        dir.join("shard1").as_os_str(),
        OsStr::new("--output"),
        dir.join("partial").as_os_str(),
    ]);
    assert!(
        !partial.status.success(),
        "merging one of three shards must report missing trials"
    );
    assert!(
        String::from_utf8_lossy(&partial.stderr).contains("missing"),
        "{}",
        String::from_utf8_lossy(&partial.stderr)
    );
}

#[test]
fn rerun_resumes_and_skips_finished_trials() {
    let dir = tempdir("sweep-resume");
    run(&dir, &["--shard", "1/2"]);
    let partial = records(&dir.join("out"));
    assert_eq!(partial.len(), 6);
    // The same folder, the whole sweep: only the missing trials run.
    run(&dir, &[]);
    let resumed = records(&dir.join("out"));
    let whole = tempdir("sweep-resume-whole");
    run(&whole, &[]);
    assert_eq!(resumed, records(&whole.join("out")));
}

#[test]
fn a_closed_stderr_neither_stops_nor_hangs_a_run() {
    // `physrc run … 2>&1 | head -1`: the reader of the progress lines goes
    // away; the run must still finish every trial and exit.
    let dir = tempdir("sweep-closed-stderr");
    let scenario = dir.join("sweep.toml");
    std::fs::write(&scenario, sweep()).unwrap();
    let (physrc, oracles) = common::build();
    let mut child = std::process::Command::new(physrc)
        .args([
            OsStr::new("run"),
            scenario.as_os_str(),
            OsStr::new("--output"),
        ])
        .arg(dir.join("out"))
        .args(["--jobs", "2"])
        .env("PHYSRC_PLUGIN_PATH", oracles)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("physrc runs");
    drop(child.stderr.take());
    let started = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > std::time::Duration::from_secs(120) {
            let _ = child.kill();
            panic!("physrc run hung after its stderr was closed");
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    assert!(status.success(), "physrc run failed: {status}");
    let got = records(&dir.join("out"));
    assert_eq!(got.len(), 12);
    assert!(got.iter().all(|r| r["status"] == "ok"));
}

/// A sweep over a seed set and the two readings of the NARMA input range
/// (`u_range`), on the small echo state network, with the findings report.
fn robustness_sweep(seed: u64, seeds: Option<&str>) -> String {
    let seed_axis = seeds.map_or(String::new(), |s| format!("seed = [{s}], "));
    Scenario::small_esn(20)
        .seed(seed)
        .phases(50, 300, 300)
        .sweep(
            2,
            &format!(
                r#"{seed_axis}"task.0.parameters.u_range" = [[0.0, 1.0], [-1.0, 1.0]], "drive.amplitude" = [0.5, 1.0]"#
            ),
        )
        .section("report", "findings = \"torres2018\"")
        .toml()
}

#[test]
fn a_seed_axis_and_the_narma_input_range_sweep_and_feed_the_robustness_table() {
    let dir = tempdir("sweep-robustness");
    let swept = dir.join("swept.toml");
    std::fs::write(&swept, robustness_sweep(21, Some("21, 7"))).unwrap();
    run_scenario(&swept, &dir.join("swept"), &["--jobs", "2"]);
    let all = records(&dir.join("swept"));
    assert_eq!(all.len(), 2 * 2 * 2 * 2);
    assert!(all.iter().all(|r| r["status"] == "ok"), "{all:?}");
    // The seed = 21 slice draws the trial seeds of the scenario with
    // seed = 21 and no seed axis.
    let alone = dir.join("alone.toml");
    std::fs::write(&alone, robustness_sweep(21, None)).unwrap();
    run_scenario(&alone, &dir.join("alone"), &["--jobs", "2"]);
    let single = records(&dir.join("alone"));
    assert_eq!(single.len(), 8);
    let key = |r: &serde_json::Value| {
        (
            r["point"]["task.0.parameters.u_range"].to_string(),
            r["point"]["drive.amplitude"].to_string(),
            r["trial"].as_u64().unwrap(),
        )
    };
    let mut matched = 0;
    for r in all.iter().filter(|r| r["point"]["seed"] == 21) {
        let twin = single
            .iter()
            .find(|s| key(s) == key(r))
            .expect("same point");
        assert_eq!(r["seed"], twin["seed"], "{}", key(r).0);
        assert_eq!(r["targets"], twin["targets"], "same seed, same scores");
        matched += 1;
    }
    assert_eq!(matched, 8);
    let seven: Vec<_> = all.iter().filter(|r| r["point"]["seed"] == 7).collect();
    assert!(seven
        .iter()
        .all(|r| single.iter().all(|s| s["seed"] != r["seed"])));
    // The report classes the axes and, with the separate run as a variant,
    // lists it.
    let report = std::fs::read_to_string(dir.join("swept/report.md")).unwrap();
    assert!(
        report.contains("### Robustness across variants"),
        "{report}"
    );
    assert!(report.contains("`seed` (numerics)"), "{report}");
    assert!(
        report.contains("`task.0.parameters.u_range` (modelling)"),
        "{report}"
    );
    let out = physrc(&[
        OsStr::new("report"),
        dir.join("swept").as_os_str(),
        OsStr::new("--variant"),
        OsStr::new(&format!("alone={}", dir.join("alone").display())),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = std::fs::read_to_string(dir.join("swept/report.md")).unwrap();
    assert!(report.contains(&format!("- `alone`: `{}`", dir.join("alone").display())));
    assert!(report.contains("| alone |"), "{report}");
    // A folder that is not a run is refused, naming what is missing.
    let missing = dir.join("nowhere");
    let out = physrc(&[
        OsStr::new("report"),
        dir.join("swept").as_os_str(),
        OsStr::new("--variant"),
        OsStr::new(&format!("x={}", missing.display())),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&missing.join("trials.jsonl").display().to_string()),
        "{err}"
    );
}

/// A grid over how a simulation is read (λ, sensor noise, the NARMA input
/// range) at two amplitudes: 8 readings of each simulation.
fn readings_sweep() -> String {
    Scenario::small_esn(20)
        .seed(5)
        .lambda("\"auto\"")
        .readout("noise = { relative = 0.0 }")
        .phases(50, 300, 300)
        .sweep(
            2,
            r#""readout.lambda" = ["auto", 1e-4], "readout.noise" = [{ relative = 0.0 }, { relative = 1e-3 }], "task.0.parameters.u_range" = [[0.0, 1.0], [-1.0, 1.0]], "drive.amplitude" = [0.5, 1.0]"#,
        )
        .toml()
}

#[test]
fn readout_and_task_variants_are_paired_and_simulated_once_with_the_same_results() {
    let dir = tempdir("sweep-readings");
    let scenario = dir.join("readings.toml");
    std::fs::write(&scenario, readings_sweep()).unwrap();
    run_scenario(&scenario, &dir.join("shared"), &["--jobs", "2"]);
    // Each trial in its own worker process: nothing can be shared.
    run_scenario(&scenario, &dir.join("alone"), &["--jobs", "2", "--isolate"]);
    let (mut shared, alone) = (records(&dir.join("shared")), records(&dir.join("alone")));
    assert_eq!(shared.len(), 8 * 2 * 2);
    assert!(shared.iter().all(|r| r["status"] == "ok"), "{shared:?}");
    // One simulation per (amplitude, trial): the first reading of it
    // simulated, the 7 others say whose simulation they read.
    let readers: Vec<&serde_json::Value> = shared
        .iter()
        .filter(|r| r.get("simulated_at").is_some())
        .collect();
    assert_eq!(readers.len(), 7 * 2 * 2);
    assert!(alone.iter().all(|r| r.get("simulated_at").is_none()));
    // Paired: every reading of (amplitude, trial) has one seed; the
    // amplitudes (which decide the simulation) have their own.
    let seed_of = |a: f64, t: u64| -> std::collections::BTreeSet<String> {
        shared
            .iter()
            .filter(|r| r["point"]["drive.amplitude"] == a && r["trial"] == t)
            .map(|r| r["seed"].to_string())
            .collect()
    };
    for t in 0..2 {
        assert_eq!(seed_of(0.5, t).len(), 1);
        assert_eq!(seed_of(1.0, t).len(), 1);
        assert_ne!(seed_of(0.5, t), seed_of(1.0, t));
    }
    // The readings differ (so the comparison below means something) ...
    let nmse = |r: &serde_json::Value| r["targets"][0]["readout"]["nmse_paper"].as_f64().unwrap();
    let first = nmse(&shared[0]);
    assert!(shared
        .iter()
        .any(|r| (nmse(r) - first).abs() > 1e-6 * first));
    // ... and each is bit for bit what its trial gives alone.
    for r in &mut shared {
        r.as_object_mut().unwrap().remove("simulated_at");
    }
    assert_eq!(shared, alone, "a shared simulation changed a result");
}

#[test]
fn validate_plans_every_point_runs_nothing_and_says_what_the_output_holds() {
    let dir = tempdir("sweep-validate");
    let scenario = dir.join("sweep.toml");
    std::fs::write(&scenario, sweep()).unwrap();
    let out = dir.join("out");
    let validate = |path: &Path| {
        physrc(&[
            OsStr::new("validate"),
            path.as_os_str(),
            OsStr::new("--output"),
            out.as_os_str(),
        ])
    };
    let first = validate(&scenario);
    let text = String::from_utf8_lossy(&first.stdout).to_string();
    assert!(first.status.success(), "{text}");
    assert!(
        text.contains("4 point(s) × 3 trial(s) = 12 trial(s)"),
        "{text}"
    );
    assert!(text.contains("new (created by the run)"), "{text}");
    assert!(!out.exists(), "validate created the output folder");
    run_scenario(&scenario, &out, &["--jobs", "2"]);
    let again = String::from_utf8_lossy(&validate(&scenario).stdout).to_string();
    assert!(again.contains("holds 12 finished trial(s)"), "{again}");
    // A node the model lacks is refused with its file, line and key.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, sweep().replacen("x[0..30]", "y[0..30]", 1)).unwrap();
    let refused = validate(&bad);
    let err = String::from_utf8_lossy(&refused.stderr).to_string();
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.toml:") && err.contains("readout.nodes"),
        "{err}"
    );
    // A structural parameter out of the plugin's range is refused at its key.
    let huge = dir.join("huge.toml");
    std::fs::write(&huge, sweep().replacen("n = 30,", "n = 401,", 1)).unwrap();
    let refused = validate(&huge);
    let err = String::from_utf8_lossy(&refused.stderr).to_string();
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(
        err.contains("huge.toml:")
            && err.contains("key 'model.parameters.n'")
            && err.contains("1..=400, got 401"),
        "{err}"
    );
}

/// `compare --paired` reads the trial logs and compares only the trials
/// both runs hold: half a sweep against the whole is identical on its half,
/// and two logs whose seeds differ are refused, not compared.
#[test]
fn paired_compare_uses_the_common_trials_and_refuses_other_seeds() {
    let dir = tempdir("sweep-paired");
    let scenario = dir.join("sweep.toml");
    std::fs::write(&scenario, sweep()).unwrap();
    let (whole, half) = (dir.join("whole"), dir.join("half"));
    run_scenario(&scenario, &whole, &["--jobs", "2"]);
    run_scenario(&scenario, &half, &["--shard", "1/2", "--jobs", "2"]);
    let compare = |run: &Path| {
        physrc(&[
            OsStr::new("compare"),
            whole.as_os_str(),
            run.as_os_str(),
            OsStr::new("--paired"),
            OsStr::new("--max-z"),
            OsStr::new("0"),
        ])
    };
    let out = compare(&half);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains(
            "paired: 6 trial(s) in both runs; 6 only in the reference, 0 only in the run"
        ),
        "{stdout}"
    );
    let first = stdout.lines().nth(1).unwrap_or_default();
    let compared: usize = first.split(' ').next().unwrap().parse().unwrap();
    assert!(compared > 0, "{stdout}");
    assert!(
        first.ends_with(&format!("; {compared} identical to the last bit")),
        "every value over the common trials is the same: {stdout}"
    );

    // Another body on the same seeds (a leakier network), half its trials:
    // each mean is over the common trials, each standard error that of the
    // whole reference, not of the trials kept.
    let leaky = dir.join("leaky.toml");
    std::fs::write(
        &leaky,
        sweep().replace("seed = 4 }", "seed = 4, leak = 0.7 }"),
    )
    .unwrap();
    let other = dir.join("other");
    run_scenario(&leaky, &other, &["--shard", "2/2", "--jobs", "2"]);
    let figure = dir.join("z.svg");
    let out = physrc(&[
        OsStr::new("compare"),
        whole.as_os_str(),
        other.as_os_str(),
        OsStr::new("--paired"),
        OsStr::new("--metric"),
        OsStr::new("nmse_paper"),
        OsStr::new("--top"),
        OsStr::new("1000"),
        OsStr::new("--figure"),
        figure.as_os_str(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let nmse = |r: &serde_json::Value, target: &str| {
        r["targets"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["name"] == target)
            .unwrap()["readout"]["nmse_paper"]
            .as_f64()
            .unwrap()
    };
    let (reference, run) = (records(&whole), records(&other));
    let mut rows = 0;
    let mut subset_would_differ = false;
    // The largest |z| of each amplitude (the figure's cells: A × the one τ).
    let mut worst_at: std::collections::BTreeMap<String, f64> = Default::default();
    for line in stdout
        .lines()
        .skip_while(|l| !l.trim_start().starts_with('z'))
        .skip(1)
        .take_while(|l| !l.is_empty() && !l.starts_with("figure: "))
    {
        let cells: Vec<&str> = line.split_whitespace().collect();
        let (z, target, point) = (
            cells[0].parse::<f64>().unwrap(),
            cells[1],
            cells[cells.len() - 1],
        );
        let at = |rs: &[serde_json::Value]| -> Vec<(u64, f64)> {
            rs.iter()
                .filter(|r| r["point_label"] == point)
                .map(|r| (r["trial"].as_u64().unwrap(), nmse(r, target)))
                .collect()
        };
        let amplitude = point.split(',').next().unwrap_or_default().to_string();
        let slot = worst_at.entry(amplitude).or_insert(0.0);
        *slot = slot.max(z.abs());
        let (all, mine) = (at(&reference), at(&run));
        let kept: Vec<f64> = all
            .iter()
            .filter(|(t, _)| mine.iter().any(|(u, _)| u == t))
            .map(|x| x.1)
            .collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let se = |v: &[f64]| {
            let m = mean(v);
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64 / v.len() as f64)
                .sqrt()
        };
        let values: Vec<f64> = all.iter().map(|x| x.1).collect();
        let run_mean = mean(&mine.iter().map(|x| x.1).collect::<Vec<_>>());
        let expected = (run_mean - mean(&kept)) / se(&values);
        assert!(
            (z - expected).abs() < 6e-3 * expected.abs().max(1.0),
            "{line}: expected z {expected}"
        );
        if kept.len() > 1 {
            let loose = (run_mean - mean(&kept)) / se(&kept);
            subset_would_differ |= (loose - expected).abs() > 0.05 * expected.abs();
        }
        rows += 1;
    }
    assert!(
        rows >= 4 * 9,
        "every point and NARMA target listed: {stdout}"
    );
    assert!(
        subset_would_differ,
        "the check must tell the two standard errors apart: {stdout}"
    );
    // The figure shows each cell's largest |z| over its two spectral radii.
    let svg = std::fs::read_to_string(&figure).unwrap();
    assert_eq!(worst_at.len(), 2, "{worst_at:?}");
    for (amplitude, z) in &worst_at {
        assert!(
            svg.lines().any(|l| l.trim() == format!("{z:.2}")),
            "{amplitude}: |z| {z:.2} not drawn in {}",
            figure.display()
        );
    }

    // One record of the half run with another seed: not a paired run.
    let log = half.join("trials.jsonl");
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut record: serde_json::Value = serde_json::from_str(&lines[0]).unwrap();
    let seed = record["seed"].as_u64().unwrap();
    record["seed"] = serde_json::json!(seed ^ 1);
    lines[0] = record.to_string();
    std::fs::write(&log, lines.join("\n") + "\n").unwrap();
    let out = compare(&half);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "has seed {seed} in the reference and {}",
            seed ^ 1
        )) && stderr.contains("cannot be paired"),
        "{stderr}"
    );
}
