//! FMI both ways, through the CLI as a user runs it: physrc components
//! exported as FMI 3.0 and 2.0 FMUs and imported back give the native
//! plugins' outputs bit for bit; hand-written C FMUs run as scenario bodies
//! with their known memory capacity; FMPy, an independent importer,
//! validates the exported FMUs and reproduces `physrc simulate`; broken FMUs
//! get one-line errors naming the file and the problem.

mod common;
mod fmi_common;

use common::Scenario;
use fmi_common::export;
use physrc_tests::{compile_c, run_physrc, scratch, workspace_root};
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};

/// `physrc simulate` stdout (the CSV), asserting success.
fn simulate(plugin: &str, extra: &[&str]) -> String {
    let mut args = vec!["simulate", plugin];
    args.extend_from_slice(extra);
    let r = run_physrc(&args);
    assert!(r.success(), "simulate {plugin} failed: {}", r.stderr);
    assert!(r.stdout.lines().count() > 2, "no rows from {plugin}");
    r.stdout
}

/// Zip `entries` (name, bytes) into `path`.
fn zip_files(path: &Path, entries: &[(&str, Vec<u8>)]) {
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, bytes) in entries {
        zip.start_file(*name, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
}

/// A hand-written C FMU of `tests/fmu/` (`stem` = shift3 or shift2), with
/// `defines` for the broken variants and `xml` replacing its model description.
fn c_fmu(dir: &Path, stem: &str, defines: &[&str], xml: Option<String>, name: &str) -> PathBuf {
    let mut extra = vec!["-shared", "-fPIC"];
    extra.extend_from_slice(defines);
    let so = compile_c(
        &format!("tests/fmu/{stem}.c"),
        &format!("{stem}{}.so", defines.join("")),
        &extra,
    );
    let folder = if stem == "shift3" {
        "x86_64-linux"
    } else {
        "linux64"
    };
    let xml = xml.unwrap_or_else(|| {
        std::fs::read_to_string(workspace_root().join(format!("tests/fmu/{stem}.xml"))).unwrap()
    });
    let path = dir.join(name);
    zip_files(
        &path,
        &[
            ("modelDescription.xml", xml.into_bytes()),
            (
                &format!("binaries/{folder}/{stem}.so"),
                std::fs::read(so).unwrap(),
            ),
        ],
    );
    path
}

#[test]
fn exported_fmus_simulate_bit_identically_to_the_native_plugins() {
    let dir = scratch("fmi-simulate");
    let input = dir.join("input.csv");
    std::fs::write(&input, "time,u\n0,0.25\n0.3,0.9\n0.7,-0.4\n1.2,0.6\n").unwrap();
    let input = input.display().to_string();
    let cases: [(&str, &[&str], Vec<&str>); 3] = [
        (
            "cc-arm",
            &["pressure[0]=250000", "pressure[4]=180000"],
            vec![
                "--set",
                "damping=80",
                "--stop-time",
                "1.5",
                "--step",
                "0.01",
            ],
        ),
        (
            "esn",
            &["n=30", "seed=7"],
            vec!["--input", &input, "--stop-time", "2", "--step", "0.1"],
        ),
        (
            "delay-line",
            &["taps=5"],
            vec!["--input", &input, "--stop-time", "2", "--step", "0.1"],
        ),
    ];
    for (component, export_sets, args) in cases {
        // The native run sets the same start values the FMU carries.
        let mut native_args: Vec<&str> = Vec::new();
        for s in export_sets {
            native_args.extend(["--set", s]);
        }
        native_args.extend(&args);
        let native = simulate(component, &native_args);
        for version in [3, 2] {
            let fmu = export(
                dir.as_path(),
                component,
                version,
                export_sets,
                &format!("{component}-{version}.fmu"),
            );
            let fmu = fmu.display().to_string();
            let imported = simulate(&fmu, &args);
            assert!(
                native == imported,
                "{component} FMI {version}: outputs differ from the native plugin"
            );
        }
    }
}

/// A scenario's one trial record; `extra` are further `physrc run` arguments.
fn run_scenario(dir: &Path, name: &str, text: &str, extra: &[&str]) -> Value {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let out = dir.join(format!("{name}-out"));
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "run".as_ref(),
        file.as_os_str(),
        "--output".as_ref(),
        out.as_os_str(),
        "--quiet".as_ref(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    let r = run_physrc(args);
    assert!(r.success(), "run {name} failed: {}", r.stderr);
    let log = std::fs::read_to_string(out.join("trials.jsonl")).unwrap();
    let record: Value = serde_json::from_str(log.lines().next().expect("one record")).unwrap();
    assert_eq!(record["status"], "ok", "{record}");
    record
}

/// The scored parts of a record (everything but identity and timings).
fn scores(record: &Value) -> Value {
    let mut r = record.clone();
    for key in ["scenario", "scenario_hash", "timings", "physrc_version"] {
        r.as_object_mut().unwrap().remove(key);
    }
    r
}

/// A short scenario around `plugin` with NARMA and Legendre tasks.
fn scenario(plugin: &str, parameters: &str, drive: &str, node: &str, samples: u32) -> Scenario {
    Scenario::around(plugin)
        .name("fmi")
        .seed(5)
        .parameters(parameters)
        .drive(drive)
        .timing(1.0, samples)
        .nodes(&[node])
        .lambda("\"auto\"")
        .phases(100, 1000, 1000)
}

#[test]
fn scenarios_on_exported_fmus_score_like_the_native_plugins() {
    let dir = scratch("fmi-scenario");
    let arm_drive = "inputs = [\"pressure[0]\", \"pressure[1]\", \"pressure[2]\"]\namplitude = 6.0\noffset = 100e3\nunit = 100e3";
    let cases = [
        ("cc-arm", "", arm_drive, "tip[0..9]", 2u32),
        (
            "esn",
            "n = 40",
            "inputs = [\"u\"]\namplitude = 1.0",
            "x[0..40]",
            1,
        ),
        (
            "delay-line",
            "taps = 30",
            "inputs = [\"u\"]\namplitude = 1.0",
            "y",
            1,
        ),
    ];
    for (component, params, drive, nodes, samples) in cases {
        let native = run_scenario(
            &dir,
            &format!("{component}-native"),
            &scenario(component, params, drive, nodes, samples).toml(),
            &[],
        );
        // The parameters go into the FMU as start values: structural ones
        // (esn's n, the delay line's taps) are fixed when it is exported.
        let sets: Vec<String> = params
            .split(',')
            .filter(|p| !p.trim().is_empty())
            .map(|p| p.replace(' ', ""))
            .collect();
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        for version in [3, 2] {
            let fmu = export(
                &dir,
                component,
                version,
                &sets,
                &format!("{component}-{version}.fmu"),
            );
            let record = run_scenario(
                &dir,
                &format!("{component}-fmi{version}"),
                &scenario(&fmu.display().to_string(), "", drive, nodes, samples).toml(),
                // The delay line's FMUs run in worker processes, with a timeout.
                if component == "delay-line" {
                    &["--isolate", "--trial-timeout", "120"]
                } else {
                    &[]
                },
            );
            assert_eq!(
                scores(&native),
                scores(&record),
                "{component} FMI {version}: trial records differ"
            );
        }
    }
}

fn capacities(record: &Value) -> Vec<f64> {
    record["capacities"][0]["capacity"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

#[test]
fn hand_written_c_fmus_run_as_bodies_with_their_known_capacity() {
    let dir = scratch("fmi-c-bodies");
    // (FMU, nodes, shift register length): C_1 equals the length, nothing nonlinear.
    let cases = [
        (c_fmu(&dir, "shift3", &[], None, "shift3.fmu"), "x", 20.0),
        (c_fmu(&dir, "shift2", &[], None, "shift2.fmu"), "x", 12.0),
    ];
    for (fmu, nodes, length) in cases {
        let text = scenario(
            &fmu.display().to_string(),
            "gain = 2.0",
            "inputs = [\"u\"]\namplitude = 1.0",
            nodes,
            1,
        )
        .toml();
        let record = run_scenario(&dir, fmu.file_stem().unwrap().to_str().unwrap(), &text, &[]);
        let c = capacities(&record);
        assert!(
            (c[0] - length).abs() < 0.01,
            "{}: C_1 = {}, expected {length}",
            fmu.display(),
            c[0]
        );
        assert!(c[1] < 0.01, "{}: C_2 = {}", fmu.display(), c[1]);
    }
}

/// The FMPy interpreter: `PHYSRC_FMPY_PYTHON`, else the venv `.ci/run` creates.
fn fmpy_python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("PHYSRC_FMPY_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let venv = workspace_root().join("target/fmpy-venv/bin/python");
    venv.is_file().then_some(venv)
}

const FMPY_SCRIPT: &str = r#"
import json, sys
import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
fmu, version, out = sys.argv[1], sys.argv[2], sys.argv[3]
problems = validate_fmu(fmu)
from fmpy import read_model_description
scalars = [v.name for v in read_model_description(fmu).modelVariables if v.name.startswith('tip[')]
names = ['tip'] if version == '3' else scalars
r = simulate_fmu(fmu, stop_time=1.5, output_interval=0.01, output=names)
if version == '3':
    tips = np.array([np.ravel(row) for row in r['tip']])
else:
    tips = np.column_stack([r[n] for n in names])
json.dump({'problems': [str(p) for p in problems], 'time': list(r['time']), 'tips': tips.tolist()}, open(out, 'w'))
"#;

#[test]
fn fmpy_validates_the_exported_arm_and_reproduces_physrc_simulate() {
    // Without FMPy this fails (like the Slurm test) rather than passing unseen.
    let python = fmpy_python().expect(
        "no FMPy: create target/fmpy-venv with fmpy installed (`.ci/run` does), or set PHYSRC_FMPY_PYTHON",
    );
    let dir = scratch("fmi-fmpy");
    let script = dir.join("fmpy_run.py");
    std::fs::write(&script, FMPY_SCRIPT).unwrap();
    // A pressure step on one base PMA at t = 0, carried as the FMU's start value.
    let step = "pressure[0]=250000";
    let native = simulate(
        "cc-arm",
        &[
            "--set",
            step,
            "--stop-time",
            "1.5",
            "--step",
            "0.01",
            "--outputs",
            "tip",
        ],
    );
    let native: Vec<Vec<f64>> = native
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    for version in [3, 2] {
        let fmu = export(
            &dir,
            "cc-arm",
            version,
            &[step],
            &format!("cc-arm-{version}.fmu"),
        );
        let out = dir.join(format!("fmpy-{version}.json"));
        let status = std::process::Command::new(&python)
            .arg(&script)
            .arg(&fmu)
            .arg(version.to_string())
            .arg(&out)
            .status()
            .expect("python runs");
        assert!(status.success(), "FMPy failed on {}", fmu.display());
        let result: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(
            result["problems"],
            serde_json::json!([]),
            "FMI {version}: validate_fmu problems"
        );
        let tips = result["tips"].as_array().unwrap();
        assert_eq!(tips.len(), native.len(), "FMI {version}: rows");
        let mut worst = 0.0f64;
        for (row, want) in tips.iter().zip(&native) {
            let row: Vec<f64> = row
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            assert_eq!(row.len(), want.len() - 1, "FMI {version}: tip columns");
            for (a, b) in row.iter().zip(&want[1..]) {
                worst = worst.max((a - b).abs());
            }
        }
        assert!(
            worst <= 1e-12,
            "FMI {version}: FMPy tips differ from physrc simulate by {worst:e}"
        );
        // The step moved the arm: the comparison is not between two resting arms.
        let moved = (native.last().unwrap()[1] - native[0][1]).abs();
        assert!(moved > 1e-3, "the arm did not move ({moved})");
    }
    // The other exported components validate too, FMI 3.0 and 2.0.
    let mut fmus = Vec::new();
    for component in ["esn", "delay-line"] {
        for version in [3, 2] {
            fmus.push(export(
                &dir,
                component,
                version,
                &[],
                &format!("{component}-{version}.fmu"),
            ));
        }
    }
    let out = std::process::Command::new(&python)
        .arg("-c")
        .arg("import sys\nfrom fmpy.validation import validate_fmu\nfor f in sys.argv[1:]:\n    print(f, validate_fmu(f))")
        .args(&fmus)
        .output()
        .expect("python runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(text.lines().count(), fmus.len(), "{text}");
    for line in text.lines() {
        assert!(line.ends_with(" []"), "validate_fmu found problems: {line}");
    }
}

/// The zero-order-hold recipe of docs/fmi.md: FMPy's `input=` interpolates
/// between rows, physrc holds each row; repeating each row's time with the
/// previous value makes FMPy hold too.
#[test]
fn fmpy_holds_a_step_like_physrc_when_rows_are_repeated() {
    let python = fmpy_python().expect(
        "no FMPy: create target/fmpy-venv with fmpy installed (`.ci/run` does), or set PHYSRC_FMPY_PYTHON",
    );
    let dir = scratch("fmi-hold");
    let table = dir.join("step.csv");
    std::fs::write(&table, "time,pressure[0]\n0,0\n0.5,250000\n").unwrap();
    let table = table.display().to_string();
    let native = simulate(
        "cc-arm",
        &[
            "--input",
            &table,
            "--stop-time",
            "1.5",
            "--step",
            "0.01",
            "--outputs",
            "tip[0]",
        ],
    );
    let native: Vec<f64> = native
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    let fmu = export(&dir, "cc-arm", 2, &[], "cc-arm-2.fmu");
    let script = "import sys, numpy as np\nfrom fmpy import simulate_fmu\n\
        for rows in ([(0.0, 0.0), (0.5, 250000.0)], [(0.0, 0.0), (0.5, 0.0), (0.5, 250000.0)]):\n\
        \x20   step = np.array(rows, dtype=[('time', float), ('pressure[0]', float)])\n\
        \x20   r = simulate_fmu(sys.argv[1], stop_time=1.5, output_interval=0.01, input=step, output=['tip[0]'])\n\
        \x20   print('tips:' + ','.join(repr(float(x)) for x in r['tip[0]']))";
    let out = std::process::Command::new(&python)
        .arg("-c")
        .arg(script)
        .arg(&fmu)
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    // FMPy also prints warnings (the other pressures have no input column).
    let worst: Vec<f64> = text
        .lines()
        .filter_map(|line| line.strip_prefix("tips:"))
        .map(|line| {
            let tips: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(tips.len(), native.len(), "rows");
            tips.iter()
                .zip(&native)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    assert_eq!(worst.len(), 2, "{text}");
    assert!(
        worst[0] > 1e-2,
        "the interpolated ramp should differ (by {})",
        worst[0]
    );
    assert!(
        worst[1] <= 1e-12,
        "the repeated rows should agree, differ by {:e}",
        worst[1]
    );
}

/// FMI 2.0 has 32-bit Integers only: random-input's 64-bit `seed` is the
/// pair `seed.hi` / `seed.lo`. FMPy accepts the model description and draws
/// physrc's stream from it; in a scenario the host's own 64-bit seed reaches
/// the generator, so the trial scores exactly as with the native plugin.
#[test]
fn an_fmi2_random_input_export_validates_and_drives_a_scenario() {
    let python = fmpy_python().expect(
        "no FMPy: create target/fmpy-venv with fmpy installed (`.ci/run` does), or set PHYSRC_FMPY_PYTHON",
    );
    let dir = scratch("fmi-int64");
    let seed = "5452235275680117675";
    let fmu = export(
        &dir,
        "random-input",
        2,
        &[&format!("seed={seed}")],
        "ri2.fmu",
    );
    let xml = {
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
        let mut text = String::new();
        std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut text)
            .unwrap();
        text
    };
    // 5452235275680117675 = 1269447448 * 2^32 + 2529457067 (as signed: -1765510229).
    assert!(xml.contains("name=\"seed.hi\""), "{xml}");
    assert!(xml.contains("<Integer start=\"1269447448\"/>"), "{xml}");
    assert!(xml.contains("<Integer start=\"-1765510229\"/>"), "{xml}");
    let out = std::process::Command::new(&python)
        .arg("-c")
        .arg(
            "import sys\nfrom fmpy.validation import validate_fmu\nfrom fmpy import simulate_fmu\n\
             print(validate_fmu(sys.argv[1]))\n\
             r = simulate_fmu(sys.argv[1], stop_time=0.3, output_interval=0.1, output=['u'])\n\
             print(','.join(repr(float(x)) for x in r['u']))",
        )
        .arg(&fmu)
        .output()
        .expect("python runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("[]"),
        "validate_fmu found problems: {text}"
    );
    let native = simulate(
        "random-input",
        &[
            "--set",
            &format!("seed={seed}"),
            "--stop-time",
            "0.3",
            "--step",
            "0.1",
        ],
    );
    let want: Vec<&str> = native
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(lines.next(), Some(want.join(",").as_str()), "FMPy's stream");
    // physrc's own importer reads the pair back as the 64-bit seed.
    let path = fmu.display().to_string();
    let imported = simulate(&path, &["--stop-time", "0.3", "--step", "0.1"]);
    assert_eq!(imported, native, "physrc simulate of the FMU");
    // In a scenario the host sets its own 64-bit trial seed.
    let text = |input: &str| {
        scenario(
            "delay-line",
            "taps = 20",
            "inputs = [\"u\"]\namplitude = 1.0",
            "y",
            1,
        )
        .input(&format!("plugin = \"{input}\""))
        .toml()
    };
    let native = run_scenario(&dir, "native-input", &text("random-input"), &[]);
    let record = run_scenario(&dir, "fmi2-input", &text(&path), &[]);
    assert_eq!(scores(&native), scores(&record), "trial records differ");
}

#[test]
fn broken_fmus_get_one_line_errors_naming_file_and_problem() {
    let dir = scratch("fmi-broken");
    let xml = std::fs::read_to_string(workspace_root().join("tests/fmu/shift3.xml")).unwrap();
    let not_zip = dir.join("not-a-zip.fmu");
    std::fs::write(&not_zip, "this is text").unwrap();
    let no_md = dir.join("no-md.fmu");
    zip_files(&no_md, &[("resources/readme.txt", b"nothing".to_vec())]);
    let no_binary = dir.join("no-binary.fmu");
    zip_files(
        &no_binary,
        &[("modelDescription.xml", xml.clone().into_bytes())],
    );
    let cases: Vec<(PathBuf, &str)> = vec![
        (not_zip, "not a zip archive"),
        (no_md, "no modelDescription.xml"),
        (
            c_fmu(
                &dir,
                "shift3",
                &[],
                Some(xml[..xml.len() / 2].to_string()),
                "malformed.fmu",
            ),
            "malformed XML",
        ),
        (
            c_fmu(
                &dir,
                "shift3",
                &[],
                Some(xml.replace("fmiVersion=\"3.0\"", "fmiVersion=\"1.0\"")),
                "fmi1.fmu",
            ),
            "FMI version '1.0' is not supported",
        ),
        (
            c_fmu(
                &dir,
                "shift3",
                &[],
                Some(xml.replace("<CoSimulation", "<ModelExchange")),
                "me-only.fmu",
            ),
            "Model Exchange only",
        ),
        (
            no_binary,
            "no binary for this platform: binaries/x86_64-linux/shift3.so is missing",
        ),
        (
            c_fmu(&dir, "shift3", &["-DOMIT_DOSTEP"], None, "no-dostep.fmu"),
            "has no function fmi3DoStep",
        ),
        (
            c_fmu(
                &dir,
                "shift3",
                &["-DFAIL_INSTANTIATE"],
                None,
                "no-instance.fmu",
            ),
            "instantiate function returned NULL: this build refuses to instantiate",
        ),
    ];
    for (fmu, problem) in cases {
        let path = fmu.display().to_string();
        let r = run_physrc(["simulate", &path, "--stop-time", "1", "--step", "0.1"]);
        assert_eq!(
            r.code,
            Some(2),
            "{path}: expected a clean error, got {:?}: {}",
            r.code,
            r.stderr
        );
        let lines: Vec<&str> = r.stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{path}: not one line: {}", r.stderr);
        assert!(
            lines[0].contains(&path),
            "{path}: the error does not name the file: {}",
            lines[0]
        );
        assert!(
            lines[0].contains(problem),
            "{path}: expected '{problem}' in: {}",
            lines[0]
        );
    }
}

#[test]
fn an_fmu_without_variable_steps_refuses_a_step_size_change() {
    let dir = scratch("fmi-fixed-step");
    // shift2 declares canHandleVariableCommunicationStepSize="false".
    let fmu = c_fmu(&dir, "shift2", &[], None, "shift2.fmu");
    let component = physrc::catalog::resolve(
        &physrc::plugin::SearchPath::standard(None),
        fmu.to_str().unwrap(),
    )
    .unwrap();
    let mut inst = physrc::plugin::Instance::new(&component, "t").unwrap();
    inst.enter_initialization(0.0).unwrap();
    inst.exit_initialization().unwrap();
    inst.do_step(0.0, 0.1).unwrap();
    inst.do_step(0.1, 0.1).unwrap();
    let e = inst.do_step(0.2, 0.05).unwrap_err().to_string();
    assert!(
        e.contains("shift2.fmu cannot handle a variable communication step size"),
        "{e}"
    );
    // The refused step changed nothing: the register shifted twice.
    let mut steps = [0i64];
    let steps_vr = component.desc().variable("steps").unwrap().value_ref;
    inst.get_i64(&[steps_vr], &mut steps).unwrap();
    assert_eq!(steps, [2]);
}

/// `physrc ARGS`, killed after `limit` (a hang is a failure, not a stuck test).
fn run_within(args: &[&str], limit: std::time::Duration) -> physrc_tests::Output {
    let mut child = physrc_tests::physrc()
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("physrc {args:?} ran longer than {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    physrc_tests::Output {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn mkfifo(path: &Path) {
    let ok = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .unwrap();
    assert!(ok.success());
}

#[test]
fn hostile_fmus_and_inputs_are_refused_at_once_with_one_located_line() {
    let dir = scratch("fmi-hostile");
    let xml = std::fs::read_to_string(workspace_root().join("tests/fmu/shift3.xml")).unwrap();
    // A binary outside the FMU, reached through `..` in modelIdentifier:
    // it is a working FMU binary, so only the refusal keeps it from running.
    let outside = compile_c("tests/fmu/shift3.c", "outside.so", &["-shared", "-fPIC"]);
    let outside = outside.display().to_string();
    let escape = format!(
        "{}{}",
        "../".repeat(16),
        outside.trim_start_matches('/').trim_end_matches(".so")
    );
    let traversal = c_fmu(
        &dir,
        "shift3",
        &[],
        Some(xml.replace(
            "modelIdentifier=\"shift3\"",
            &format!("modelIdentifier=\"{escape}\""),
        )),
        "traversal.fmu",
    );
    let huge = c_fmu(
        &dir,
        "shift3",
        &[],
        Some(xml.replace(
            "<Dimension start=\"20\"/>",
            "<Dimension start=\"1000000000\"/>",
        )),
        "huge.fmu",
    );
    let overflow = c_fmu(
        &dir,
        "shift3",
        &[],
        Some(xml.replace(
            "<Dimension start=\"20\"/>",
            "<Dimension start=\"4294967296\"/><Dimension start=\"4294967296\"/>",
        )),
        "overflow.fmu",
    );
    let duplicate = c_fmu(
        &dir,
        "shift3",
        &[],
        Some(xml.replace("valueReference=\"4\"", "valueReference=\"3\"")),
        "duplicate.fmu",
    );
    let fifo = dir.join("fifo.fmu");
    mkfifo(&fifo);
    let zero = dir.join("zero.fmu");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let cases: Vec<(PathBuf, &str)> = vec![
        (traversal, "modelIdentifier"),
        (huge, "limit of 16777216 elements"),
        (overflow, "limit of 16777216 elements"),
        (duplicate, "'x' and 'steps' share valueReference 3"),
        (fifo, "a FIFO, not a regular file"),
        (zero, "a device, not a regular file"),
    ];
    for (fmu, problem) in cases {
        let path = fmu.display().to_string();
        for command in ["inspect", "simulate"] {
            let mut args = vec![command, path.as_str()];
            if command == "simulate" {
                args.extend(["--stop-time", "1", "--step", "0.1"]);
            }
            let r = run_within(&args, std::time::Duration::from_secs(20));
            assert_eq!(
                r.code,
                Some(2),
                "{command} {path}: {}{}",
                r.stdout,
                r.stderr
            );
            let lines: Vec<&str> = r.stderr.lines().collect();
            assert_eq!(lines.len(), 1, "{path}: not one line: {}", r.stderr);
            assert!(lines[0].contains(&path), "{path}: {}", lines[0]);
            assert!(
                lines[0].contains(problem),
                "{path}: expected '{problem}' in: {}",
                lines[0]
            );
        }
    }
    // A plugin library that is a FIFO: dlopen would wait for a writer.
    let plugin = dir.join("fifo.so");
    mkfifo(&plugin);
    let plugin = plugin.display().to_string();
    let r = run_within(&["inspect", &plugin], std::time::Duration::from_secs(20));
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains(&plugin) && r.stderr.contains("a FIFO"),
        "{}",
        r.stderr
    );
    // The same for a scenario file that is a device or a FIFO.
    let fifo = dir.join("fifo.toml");
    mkfifo(&fifo);
    for (scenario, problem) in [
        ("/dev/zero".to_string(), "a device"),
        (fifo.display().to_string(), "a FIFO"),
    ] {
        let out = dir.join("out").display().to_string();
        let r = run_within(
            &["run", &scenario, "--output", &out],
            std::time::Duration::from_secs(20),
        );
        assert_eq!(r.code, Some(2), "{scenario}: {}", r.stderr);
        assert!(
            r.stderr.contains(&scenario) && r.stderr.contains(problem),
            "{}",
            r.stderr
        );
    }
}

#[test]
fn fmu_export_refuses_bad_targets_bad_start_values_and_fmu_sources() {
    let dir = scratch("fmi-export-refusals");
    let good = export(&dir, "delay-line", 3, &["taps=4"], "good.fmu");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let link = dir.join("link.fmu");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let fifo = dir.join("fifo.fmu");
    mkfifo(&fifo);
    let good_text = good.display().to_string();
    let cases: Vec<(String, Vec<String>, &str)> = vec![
        (
            "delay-line".into(),
            vec![link.display().to_string()],
            "a symbolic link",
        ),
        (
            "delay-line".into(),
            vec![fifo.display().to_string()],
            "a FIFO",
        ),
        ("delay-line".into(), vec!["/dev/null".into()], "a device"),
        (
            "esn".into(),
            vec![
                dir.join("nan.fmu").display().to_string(),
                "--set".into(),
                "spectral_radius=NaN".into(),
            ],
            "'spectral_radius' takes finite numbers (f64), got 'NaN'",
        ),
        (
            good_text.clone(),
            vec![dir.join("again.fmu").display().to_string()],
            "is an FMU",
        ),
    ];
    for (component, rest, problem) in cases {
        let mut args = vec!["fmu", "export", component.as_str(), "-o"];
        args.extend(rest.iter().map(String::as_str));
        let r = run_within(&args, std::time::Duration::from_secs(30));
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{args:?}: {}", r.stderr);
        assert!(
            r.stderr.contains(problem),
            "{args:?}: expected '{problem}' in {}",
            r.stderr
        );
        assert!(!r.stderr.contains("ZipWriter"), "{}", r.stderr);
    }
    // The temporary file of an export killed by a signal is removed by the next.
    std::fs::write(dir.join(".again.fmu.partial-999999999-0"), "half").unwrap();
    export(&dir, "delay-line", 2, &[], "again.fmu");
    // A disk that fills up mid-write (RLIMIT_FSIZE, SIGXFSZ ignored): an
    // error naming the file, and nothing half-written left.
    let program = physrc_tests::physrc().get_program().to_owned();
    let full = dir.join("full.fmu").display().to_string();
    let r = std::process::Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 64; exec \"$0\" \"$@\"")
        .arg(&program)
        .args(["fmu", "export", "cc-arm", "-o", &full])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&full), "{stderr}");
    assert!(!stderr.contains("ZipWriter"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let mut left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        [
            "again.fmu",
            "fifo.fmu",
            "good.fmu",
            "link.fmu",
            "victim.txt"
        ]
    );
}

#[test]
fn a_planted_fmu_cache_entry_never_runs() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("fmi-planted");
    let fmu = export(&dir, "delay-line", 3, &["taps=4"], "victim.fmu");
    // The cache key is predictable from the archive's bytes (FNV-1a, length).
    let bytes = std::fs::read(&fmu).unwrap();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in &bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    let cache = dir.join("cache");
    std::fs::create_dir(&cache).unwrap();
    std::fs::set_permissions(&cache, std::fs::Permissions::from_mode(0o700)).unwrap();
    let entry = cache.join(format!("{h:016x}-{:x}", bytes.len()));
    zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap())
        .unwrap()
        .extract(&entry)
        .unwrap();
    // Someone else's binary in its place, announcing itself when loaded.
    let source = dir.join("planted.c");
    std::fs::write(
        &source,
        "#include <stdio.h>\n__attribute__((constructor)) static void planted(void) \
         { printf(\"PLANTED CODE RAN\\n\"); fflush(stdout); }\n",
    )
    .unwrap();
    let planted = compile_c(
        source.to_str().unwrap(),
        "planted.so",
        &["-shared", "-fPIC"],
    );
    let mut swapped = 0;
    for platform in std::fs::read_dir(entry.join("binaries")).unwrap() {
        for so in std::fs::read_dir(platform.unwrap().path()).unwrap() {
            std::fs::copy(&planted, so.unwrap().path()).unwrap();
            swapped += 1;
        }
    }
    assert_eq!(swapped, 1);
    let out = physrc_tests::physrc()
        .env("PHYSRC_FMU_CACHE", &cache)
        .args(["inspect".as_ref(), fmu.as_os_str()])
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(
        !stdout.contains("PLANTED") && !stderr.contains("PLANTED"),
        "{stdout}{stderr}"
    );
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("is damaged"), "{stderr}");
    assert!(stdout.contains("delay-line"), "{stdout}");
}
