//! Recordings made outside physrc (`physrc analyse`, `[data]`), checked
//! against an independent computation: a leaky tanh network simulated here
//! in plain Rust, written as CSV and as `.npz`, analysed by physrc, and the
//! NARMA2 NMSE and Legendre capacities C_1..C_3 recomputed here with a
//! textbook ridge regression on the same arrays. Also: several files as
//! several trials, located errors for bad recordings, and saved readouts
//! applied with `physrc predict` reproducing a trial's eval NMSE.

mod common;

use common::{Scenario, Task, ESN_DRIVE};
use physrc_prng::Xoshiro256StarStar;
use physrc_tests::{run_physrc, scratch};
use serde_json::Value;
use std::io::Write;
use std::path::Path;

const NODES: usize = 12;
const WASHOUT: usize = 200;
const TRAIN: usize = 1200;
const EVAL: usize = 1200;
const STEPS: usize = WASHOUT + TRAIN + EVAL;
const LAMBDA: f64 = 1e-6;
const DELAYS: usize = 51;
const DEGREES: usize = 3;

/// A leaky tanh network driven by u_k uniform in [0, 1]; row k is the state
/// after input u_k (as a body sampled at the end of each hold).
fn leaky_tanh(seed: u64, steps: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut rng = Xoshiro256StarStar::seed_from_u64(seed);
    let w: Vec<Vec<f64>> = (0..NODES)
        .map(|_| (0..NODES).map(|_| rng.uniform(-0.25, 0.25)).collect())
        .collect();
    let w_in: Vec<f64> = (0..NODES).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let bias: Vec<f64> = (0..NODES).map(|_| rng.uniform(-0.2, 0.2)).collect();
    let leak = 0.7;
    let mut x = vec![0.0; NODES];
    let (mut u, mut rows) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        let uk = rng.uniform(0.0, 1.0);
        let pre: Vec<f64> = (0..NODES)
            .map(|i| {
                (0..NODES).map(|j| w[i][j] * x[j]).sum::<f64>() + w_in[i] * (uk - 0.5) + bias[i]
            })
            .collect();
        for i in 0..NODES {
            x[i] = (1.0 - leak) * x[i] + leak * pre[i].tanh();
        }
        u.push(uk);
        rows.push(x.clone());
    }
    (u, rows)
}

fn write_csv(path: &Path, u: &[f64], rows: &[Vec<f64>]) {
    let mut text = String::from("t,u");
    for i in 0..NODES {
        text.push_str(&format!(",x{i}"));
    }
    text.push('\n');
    for (k, (uk, row)) in u.iter().zip(rows).enumerate() {
        // `{:?}` prints the shortest decimal that reads back to the same f64.
        text.push_str(&format!("{},{uk:?}", k as f64 * 0.5));
        for v in row {
            text.push_str(&format!(",{v:?}"));
        }
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
}

/// One little-endian f8 `.npy` (format 1.0), written from the format's
/// description, not with physrc's writer.
fn npy(shape: &[usize], values: &[f64]) -> Vec<u8> {
    let shape = match shape {
        [n] => format!("({n},)"),
        [r, c] => format!("({r}, {c})"),
        _ => unreachable!(),
    };
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// `u` (K) and `nodes` (K × N) as numpy.savez_compressed would store them.
fn write_npz(path: &Path, u: &[f64], rows: &[Vec<f64>]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("u.npy", options).unwrap();
    zip.write_all(&npy(&[u.len()], u)).unwrap();
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    zip.start_file("nodes.npy", options).unwrap();
    zip.write_all(&npy(&[rows.len(), NODES], &flat)).unwrap();
    zip.finish().unwrap();
}

/// Solves A x = b for a symmetric positive definite A (Cholesky).
fn solve_spd(a: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                l[i][i] = (a[i][i] - s).sqrt();
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        y[i] = (b[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = (y[i] - (i + 1..n).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    x
}

/// Textbook ridge on z-scored features (population std of the training
/// rows) with an unpenalized intercept, minimizing (1/n)|y − b − Zw|² + λ|w|²;
/// returns the eval-phase outputs.
fn ridge_eval(rows: &[Vec<f64>], y: &[f64]) -> Vec<f64> {
    let train = &rows[WASHOUT..WASHOUT + TRAIN];
    let n = TRAIN as f64;
    let mean: Vec<f64> = (0..NODES)
        .map(|j| train.iter().map(|r| r[j]).sum::<f64>() / n)
        .collect();
    let std: Vec<f64> = (0..NODES)
        .map(|j| (train.iter().map(|r| (r[j] - mean[j]).powi(2)).sum::<f64>() / n).sqrt())
        .collect();
    let z = |r: &Vec<f64>| -> Vec<f64> { (0..NODES).map(|j| (r[j] - mean[j]) / std[j]).collect() };
    let zt: Vec<Vec<f64>> = train.iter().map(z).collect();
    let yt = &y[WASHOUT..WASHOUT + TRAIN];
    let ym = yt.iter().sum::<f64>() / n;
    let mut a = vec![vec![0.0; NODES]; NODES];
    let mut b = vec![0.0; NODES];
    for (zr, &yk) in zt.iter().zip(yt) {
        for i in 0..NODES {
            b[i] += zr[i] * (yk - ym) / n;
            for j in 0..NODES {
                a[i][j] += zr[i] * zr[j] / n;
            }
        }
    }
    for (i, row) in a.iter_mut().enumerate() {
        row[i] += LAMBDA;
    }
    let w = solve_spd(&a, &b);
    rows[WASHOUT + TRAIN..STEPS]
        .iter()
        .map(|r| ym + z(r).iter().zip(&w).map(|(a, b)| a * b).sum::<f64>())
        .collect()
}

/// NARMA2 of ν = 0.2 u (the `narma` plugin's default scale: the paper's
/// input range [0, 0.2]), zero history.
fn narma2(u: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; u.len()];
    for k in 0..u.len() {
        let (y1, y2) = (
            if k >= 1 { y[k - 1] } else { 0.0 },
            if k >= 2 { y[k - 2] } else { 0.0 },
        );
        y[k] = 0.4 * y1 + 0.4 * y1 * y2 + 0.6 * (0.2 * u[k]).powi(3) + 0.1;
    }
    y
}

/// P_n(2 u_{k−d} − 1), the input before the start counted as 0.
fn legendre(n: usize, u: &[f64], d: usize) -> Vec<f64> {
    let p = |x: f64| match n {
        1 => x,
        2 => 1.5 * x * x - 0.5,
        3 => 2.5 * x * x * x - 1.5 * x,
        _ => unreachable!(),
    };
    (0..u.len())
        .map(|k| p(2.0 * if k >= d { u[k - d] } else { 0.0 } - 1.0))
        .collect()
}

fn squared_correlation(t: &[f64], o: &[f64]) -> f64 {
    let n = t.len() as f64;
    let (mt, mo) = (t.iter().sum::<f64>() / n, o.iter().sum::<f64>() / n);
    let c: f64 = t.iter().zip(o).map(|(a, b)| (a - mt) * (b - mo)).sum();
    let vt: f64 = t.iter().map(|a| (a - mt).powi(2)).sum();
    let vo: f64 = o.iter().map(|b| (b - mo).powi(2)).sum();
    c * c / (vt * vo)
}

struct Independent {
    narma2_nmse: f64,
    /// Per degree, the MF of each delay.
    mf: Vec<Vec<f64>>,
}

fn independent(u: &[f64], rows: &[Vec<f64>]) -> Independent {
    let eval = WASHOUT + TRAIN..STEPS;
    let y = narma2(u);
    let out = ridge_eval(rows, &y);
    let t = &y[eval.clone()];
    let narma2_nmse = t
        .iter()
        .zip(&out)
        .map(|(a, b)| (b - a).powi(2))
        .sum::<f64>()
        / t.iter().map(|a| a * a).sum::<f64>();
    let mf = (1..=DEGREES)
        .map(|n| {
            (0..DELAYS)
                .map(|d| {
                    let y = legendre(n, u, d);
                    squared_correlation(&y[eval.clone()], &ridge_eval(rows, &y))
                })
                .collect()
        })
        .collect();
    Independent { narma2_nmse, mf }
}

/// The readout and tasks `analyse` applies to a recording.
fn analysis() -> Scenario {
    Scenario::on_data().seed(5).lambda("1e-6").tasks([
        Task::narma().outputs(&["NARMA2"]),
        Task::legendre(3, 51).outputs(&["p[0..153]"]),
    ])
}

fn records(out: &Path) -> Vec<Value> {
    let mut records: Vec<Value> = std::fs::read_to_string(out.join("trials.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    records.sort_by_key(|r| r["trial"].as_u64().unwrap());
    records
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

fn check_against(record: &Value, truth: &Independent) {
    assert_eq!(record["status"], "ok", "{record}");
    let narma = &record["targets"][0];
    assert_eq!(narma["name"], "NARMA2");
    let nmse = narma["readout"]["nmse_paper"].as_f64().unwrap();
    assert!(
        close(nmse, truth.narma2_nmse, 1e-9),
        "NARMA2 NMSE {nmse} vs independent {}",
        truth.narma2_nmse
    );
    eprintln!(
        "NARMA2 NMSE: physrc {nmse:e}, independent {:e}, relative difference {:.1e}",
        truth.narma2_nmse,
        (nmse - truth.narma2_nmse).abs() / truth.narma2_nmse
    );
    let cap = &record["capacities"][0];
    let threshold = cap["mf_threshold"].as_f64().unwrap();
    assert!(threshold > 0.0 && threshold < 0.05, "{threshold}");
    for n in 0..DEGREES {
        let raw: f64 = truth.mf[n].iter().sum();
        let significant: f64 = truth.mf[n].iter().filter(|&&m| m >= threshold).sum();
        let got_raw = cap["capacity_raw"][n].as_f64().unwrap();
        let got = cap["capacity"][n].as_f64().unwrap();
        assert!(
            close(got_raw, raw, 1e-9),
            "raw C_{} {got_raw} vs {raw}",
            n + 1
        );
        assert!(
            close(got, significant, 1e-9),
            "C_{} {got} vs {significant}",
            n + 1
        );
        eprintln!(
            "C_{}: physrc {got}, independent {significant} (raw {got_raw} vs {raw})",
            n + 1
        );
    }
    // A memory the network must have: C_1 of a 12-node leaky network is
    // several delays' worth, not noise.
    assert!(truth.mf[0].iter().sum::<f64>() > 2.0, "{:?}", truth.mf[0]);
}

fn analyse(dir: &Path, data: &[&Path], extra: &[&str], out: &str) -> physrc_tests::Output {
    let tasks = dir.join("tasks.toml");
    std::fs::write(&tasks, analysis().toml()).unwrap();
    let mut args: Vec<String> = vec!["analyse".into()];
    args.extend(data.iter().map(|p| p.display().to_string()));
    for a in [
        "--washout",
        "200",
        "--train",
        "1200",
        "--eval",
        "1200",
        "--jobs",
        "2",
        "--quiet",
    ] {
        args.push(a.into());
    }
    args.push("--scenario".into());
    args.push(tasks.display().to_string());
    args.push("--output".into());
    args.push(dir.join(out).display().to_string());
    args.extend(extra.iter().map(|s| s.to_string()));
    run_physrc(&args)
}

#[test]
fn analyse_of_an_outside_recording_equals_an_independent_ridge_csv_and_npz() {
    let dir = scratch("recorded-independent");
    let (u, rows) = leaky_tanh(41, STEPS + 37);
    let truth = independent(&u[..STEPS], &rows[..STEPS]);
    let (csv, npz) = (dir.join("rec.csv"), dir.join("rec.npz"));
    write_csv(&csv, &u, &rows);
    write_npz(&npz, &u, &rows);

    let result = analyse(
        &dir,
        &[&csv],
        &["--input", "u", "--nodes", "x*", "--time", "t"],
        "csv",
    );
    assert_eq!(result.code, Some(0), "{}", result.stderr);
    let csv_records = records(&dir.join("csv"));
    assert_eq!(csv_records.len(), 1);
    check_against(&csv_records[0], &truth);

    let result = analyse(&dir, &[&npz], &["--input", "u", "--nodes", "nodes"], "npz");
    assert_eq!(result.code, Some(0), "{}", result.stderr);
    let npz_records = records(&dir.join("npz"));
    check_against(&npz_records[0], &truth);
    // The same arrays give the same numbers, whatever the file format.
    assert_eq!(csv_records[0]["targets"], npz_records[0]["targets"]);
    assert_eq!(csv_records[0]["capacities"], npz_records[0]["capacities"]);

    // The output folder is a run's: the report and summary are there and
    // `physrc report` rebuilds them.
    for file in ["summary.csv", "report.md", "scenario.toml", "meta.json"] {
        assert!(dir.join("csv").join(file).is_file(), "{file} missing");
    }
    let report = run_physrc(["report".as_ref(), dir.join("csv").as_os_str()]);
    assert_eq!(report.code, Some(0), "{}", report.stderr);
    let summary = std::fs::read_to_string(dir.join("csv/summary.csv")).unwrap();
    assert!(summary.contains("NARMA2"), "{summary}");
}

#[test]
fn a_data_scenario_with_several_recordings_runs_one_trial_each() {
    let dir = scratch("recorded-scenario");
    let mut truths = Vec::new();
    for (i, seed) in [3u64, 4].iter().enumerate() {
        let (u, rows) = leaky_tanh(*seed, STEPS);
        truths.push(independent(&u, &rows));
        write_csv(&dir.join(format!("rec{i}.csv")), &u, &rows);
    }
    let scenario = analysis()
        .phases(WASHOUT, TRAIN, EVAL)
        .section(
            "data",
            "file = \"rec*.csv\"\ninput = \"u\"\nnodes = [\"x?\", \"x1?\"]\ntime = \"t\"",
        )
        .toml();
    std::fs::write(dir.join("s.toml"), scenario).unwrap();
    let out = dir.join("out");
    let result = run_physrc([
        "run".as_ref(),
        dir.join("s.toml").as_os_str(),
        "--output".as_ref(),
        out.as_os_str(),
        "-j".as_ref(),
        "2".as_ref(),
    ]);
    assert_eq!(result.code, Some(0), "{}", result.stderr);
    let records = records(&out);
    assert_eq!(records.len(), 2);
    for (record, truth) in records.iter().zip(&truths) {
        check_against(record, truth);
    }
    // Run again: both trials are already in the log.
    let again = run_physrc([
        "run".as_ref(),
        dir.join("s.toml").as_os_str(),
        "--output".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(again.code, Some(0), "{}", again.stderr);
    assert!(
        again.stdout.contains("0 trial(s) run, 2 skipped"),
        "{}",
        again.stdout
    );
}

#[test]
fn bad_recordings_get_errors_naming_file_column_and_row() {
    let dir = scratch("recorded-errors");
    let (u, rows) = leaky_tanh(9, STEPS);
    let good = dir.join("good.csv");
    write_csv(&good, &u, &rows);
    let text = std::fs::read_to_string(&good).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let variant = |name: &str, edit: &dyn Fn(usize, &str) -> String| {
        let out: Vec<String> = lines.iter().enumerate().map(|(i, l)| edit(i, l)).collect();
        let path = dir.join(name);
        std::fs::write(&path, out.join("\n") + "\n").unwrap();
        path
    };
    // Data row 7 is line 8 (after the header).
    let nan = variant("nan.csv", &|i, l| {
        if i == 7 {
            let mut f: Vec<&str> = l.split(',').collect();
            f[4] = "nan";
            f.join(",")
        } else {
            l.to_string()
        }
    });
    let time = variant("time.csv", &|i, l| {
        if i == 11 {
            let mut f: Vec<String> = l.split(',').map(String::from).collect();
            f[0] = "0".into();
            f.join(",")
        } else {
            l.to_string()
        }
    });
    let short = dir.join("short.csv");
    std::fs::write(&short, lines[..1001].join("\n") + "\n").unwrap();
    let cases: [(&Path, &str, Vec<&str>); 4] = [
        (
            &good,
            "x",
            vec!["good.csv", "column `x`", "no column matches"],
        ),
        (&nan, "x*", vec!["nan.csv", "column `x2`", "row 7", "NaN"]),
        (
            &time,
            "x*",
            vec!["time.csv", "column `t`", "row 11", "does not increase"],
        ),
        (
            &short,
            "x*",
            vec!["short.csv", "1000 steps", "fewer than", "2600"],
        ),
    ];
    for (file, nodes, expect) in cases {
        let r = analyse(
            &dir,
            &[file],
            &["--input", "u", "--nodes", nodes, "--time", "t"],
            "o",
        );
        assert_ne!(r.code, Some(0), "{} was accepted", file.display());
        for e in expect {
            assert!(
                r.stderr.contains(e),
                "{}: no '{e}' in: {}",
                file.display(),
                r.stderr
            );
        }
    }
    let r = analyse(&dir, &[&good], &["--input", "v", "--nodes", "x*"], "o");
    assert!(
        r.stderr.contains("column `v`: no such column"),
        "{}",
        r.stderr
    );
}

/// Runs a small echo state network with a saved readout and dumps; returns
/// the output folder and its one record.
fn esn_run(dir: &Path, format: &str, lambda: &str) -> (std::path::PathBuf, Value) {
    let scenario = Scenario::around("esn")
        .seed(17)
        .parameters("n = 20, spectral_radius = 0.9, input_scaling = 1.0, leak = 1.0, seed = 3")
        .drive(ESN_DRIVE)
        .timing(1.0, 2)
        .nodes(&["x"])
        .lambda(lambda)
        .phases(100, 600, 500)
        .tasks([Task::narma().outputs(&["NARMA2", "NARMA5"])])
        .section("dump", &format!("format = \"{format}\"\nreadouts = true"))
        .toml();
    let path = dir.join(format!("{format}.toml"));
    std::fs::write(&path, scenario).unwrap();
    let out = dir.join(format!("out-{format}"));
    let r = run_physrc([
        "run".as_ref(),
        path.as_os_str(),
        "--output".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let record = records(&out).remove(0);
    (out, record)
}

fn predicted_nmse(stderr: &str, target: &str) -> f64 {
    let line = stderr
        .lines()
        .find(|l| l.starts_with(&format!("{target}: ")))
        .unwrap_or_else(|| panic!("no {target} line in {stderr}"));
    line.split("nmse_paper = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn a_saved_readout_reproduces_its_trials_eval_nmse_with_predict() {
    let dir = scratch("recorded-predict");
    for (format, lambda) in [("csv", "\"auto\""), ("npz", "1e-5")] {
        let (out, record) = esn_run(&dir, format, lambda);
        let readout = out.join("readouts/base_trial0.json");
        let saved: Value =
            serde_json::from_str(&std::fs::read_to_string(&readout).unwrap()).unwrap();
        assert_eq!(saved["format"], "physrc-readout/1");
        assert_eq!(saved["features"].as_array().unwrap().len(), 40);
        assert_eq!(saved["features"][0], "x_0_s1");
        assert_eq!(saved["features"][20], "x_0_s2");
        let dump = out.join(format!("dumps/base_trial0.{format}"));
        let predictions = dir.join(format!("pred-{format}.csv"));
        let r = run_physrc([
            "predict".as_ref(),
            readout.as_os_str(),
            dump.as_os_str(),
            "--phase".as_ref(),
            "eval".as_ref(),
            "--output".as_ref(),
            predictions.as_os_str(),
        ]);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        for (i, target) in ["NARMA2", "NARMA5"].iter().enumerate() {
            let want = record["targets"][i]["readout"]["nmse_paper"]
                .as_f64()
                .unwrap();
            let got = predicted_nmse(&r.stderr, target);
            eprintln!("{format} {target}: predict {got:e}, trial record {want:e}");
            assert!(
                close(got, want, 1e-12),
                "{format} {target}: {got} vs {want}"
            );
            assert!(
                saved["lambda"][i].as_f64().unwrap()
                    == record["targets"][i]["lambda"].as_f64().unwrap()
            );
        }
        let text = std::fs::read_to_string(&predictions).unwrap();
        assert_eq!(text.lines().next(), Some("NARMA2,NARMA5"));
        assert_eq!(text.lines().count(), 501);
    }
    // The CSV dump's header: plain identifiers, all distinct.
    let header = std::fs::read_to_string(dir.join("out-csv/dumps/base_trial0.csv")).unwrap();
    let names: Vec<&str> = header.lines().next().unwrap().split(',').collect();
    let distinct: std::collections::BTreeSet<&str> = names.iter().copied().collect();
    assert_eq!(distinct.len(), names.len());
    assert!(names
        .iter()
        .all(|n| n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')));
    assert_eq!(&names[..4], ["k", "phase", "u", "x_0_s1"]);
}

/// A small ESN scenario with `input` as its `[input]` section and a CSV dump.
fn replay_scenario(input: &str) -> String {
    Scenario::around("esn")
        .seed(23)
        .parameters("n = 15, spectral_radius = 0.8, input_scaling = 1.0, leak = 1.0, seed = 2")
        .input(input)
        .drive(ESN_DRIVE)
        .nodes(&["x"])
        .lambda("1e-6")
        .phases(50, 400, 300)
        .tasks([
            Task::narma().outputs(&["NARMA2"]),
            Task::legendre(1, 51).outputs(&["p[0..51]"]),
        ])
        .section("dump", "csv = true")
        .toml()
}

#[test]
fn a_replayed_input_drives_the_body_as_the_generator_did() {
    let dir = scratch("recorded-replay");
    let run = |name: &str, text: &str| {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = dir.join(name);
        let r = run_physrc([
            "run".as_ref(),
            path.as_os_str(),
            "--output".as_ref(),
            out.as_os_str(),
            "-q".as_ref(),
        ]);
        (r, out)
    };
    let (r, generated) = run("generated", &replay_scenario("plugin = \"random-input\""));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    // The generator's own stream, as a designed input file would hold it
    // (with a few rows more than the run uses).
    let dump = std::fs::read_to_string(generated.join("dumps/base_trial0.csv")).unwrap();
    let u: Vec<&str> = dump
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap())
        .collect();
    assert_eq!(u.len(), 750);
    let mut drive = String::from("step,drive\n");
    for (k, v) in u.iter().chain(["0.5", "0.25"].iter()).enumerate() {
        drive.push_str(&format!("{k},{v}\n"));
    }
    std::fs::write(dir.join("drive.csv"), drive).unwrap();
    let (r, replayed) = run(
        "replayed",
        &replay_scenario("file = \"drive.csv\"\ncolumn = \"drive\""),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let (a, b) = (records(&generated).remove(0), records(&replayed).remove(0));
    assert_eq!(b["status"], "ok", "{b}");
    assert_eq!(a["weights"], b["weights"]);
    assert_eq!(a["targets"], b["targets"]);
    assert_eq!(a["capacities"], b["capacities"]);
    assert!(b["input_seed"].is_null());
    let replayed_dump = std::fs::read_to_string(replayed.join("dumps/base_trial0.csv")).unwrap();
    assert_eq!(dump, replayed_dump);

    // Too short a file, and a missing column, are errors at `input.file`.
    std::fs::write(dir.join("short.csv"), "drive\n0.1\n0.2\n").unwrap();
    let (r, _) = run(
        "short",
        &replay_scenario("file = \"short.csv\"\ncolumn = \"drive\""),
    );
    assert_ne!(r.code, Some(0));
    for e in [
        "input.file",
        "short.csv",
        "column `drive`",
        "has 2 rows",
        "750",
    ] {
        assert!(r.stderr.contains(e), "no '{e}' in {}", r.stderr);
    }
    let (r, _) = run(
        "nocol",
        &replay_scenario("file = \"drive.csv\"\ncolumn = \"v\""),
    );
    assert_ne!(r.code, Some(0));
    assert!(
        r.stderr.contains("column `v`: no such column"),
        "{}",
        r.stderr
    );
}
