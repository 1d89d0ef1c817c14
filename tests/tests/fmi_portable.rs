//! Exports that run beyond this machine: a Linux binary and plugin built
//! against the glibc 2.17 baseline with cargo-zigbuild (the symbol versions
//! read with `objdump -T`), binaries for other platforms added with
//! `--add-binary` / `--add-plugin` and checked by their export tables, and
//! the model description's `DefaultExperiment`, `generationDateAndTime`
//! and `LogCategories`, which FMPy accepts.

mod fmi_common;

use physrc_tests::{run_physrc, scratch, target_dir, workspace_root};
use std::path::{Path, PathBuf};

/// The venv `.ci/run` makes with cargo-zigbuild and ziglang.
fn zig_venv() -> PathBuf {
    let bin = workspace_root().join("target/zig-venv/bin");
    assert!(
        bin.join("cargo-zigbuild").is_file(),
        "no cargo-zigbuild: create target/zig-venv with `pip install cargo-zigbuild ziglang` (`.ci/run` does)"
    );
    bin
}

/// The adapter and the delay-line plugin built for glibc 2.17, once.
fn baseline_build() -> (PathBuf, PathBuf) {
    let bin = zig_venv();
    let target = target_dir().join("glibc-2.17");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let status = std::process::Command::new(bin.join("cargo-zigbuild"))
        .current_dir(workspace_root())
        .env("PATH", path)
        .args([
            "zigbuild",
            "--quiet",
            "--release",
            "-p",
            "physrc-fmu",
            "-p",
            "delay-line",
            "--target",
            "x86_64-unknown-linux-gnu.2.17",
            "--target-dir",
        ])
        .arg(&target)
        .status()
        .expect("cargo-zigbuild runs");
    assert!(status.success(), "cargo zigbuild failed");
    let out = target.join("x86_64-unknown-linux-gnu/release");
    (out.join("libphysrc_fmu.so"), out.join("libdelay_line.so"))
}

/// Every `GLIBC_x.y` version `objdump -T` lists for `file`.
fn glibc_versions(file: &Path) -> Vec<(u32, u32)> {
    let out = std::process::Command::new("objdump")
        .arg("-T")
        .arg(file)
        .output()
        .expect("objdump runs (binutils)");
    assert!(out.status.success(), "objdump -T {}", file.display());
    let text = String::from_utf8_lossy(&out.stdout);
    let mut versions: Vec<(u32, u32)> = text
        .split(|c: char| c.is_whitespace() || c == '(' || c == ')')
        .filter_map(|w| w.strip_prefix("GLIBC_"))
        .filter_map(|v| {
            let mut parts = v.split('.');
            Some((
                parts.next()?.parse().ok()?,
                parts.next().unwrap_or("0").parse().ok()?,
            ))
        })
        .collect();
    versions.sort();
    versions.dedup();
    versions
}

fn unzip(fmu: &Path, dir: &Path) {
    zip::ZipArchive::new(std::fs::File::open(fmu).unwrap())
        .unwrap()
        .extract(dir)
        .unwrap();
}

#[test]
fn the_exported_linux_binaries_need_no_glibc_newer_than_2_17() {
    let dir = scratch("fmi-glibc");
    let (adapter, plugin) = baseline_build();
    let fmu = dir.join("portable.fmu");
    let (adapter, plugin) = (adapter.display().to_string(), plugin.display().to_string());
    let r = run_physrc([
        "fmu",
        "export",
        "delay-line",
        "--set",
        "taps=3",
        "--add-binary",
        &format!("x86_64-linux={adapter}"),
        "--add-plugin",
        &format!("x86_64-linux={plugin}"),
        "-o",
        &fmu.display().to_string(),
    ]);
    assert!(r.success(), "{}", r.stderr);
    assert!(
        !r.stderr.contains("needs glibc"),
        "no glibc note expected: {}",
        r.stderr
    );
    let unpacked = dir.join("unpacked");
    unzip(&fmu, &unpacked);
    for file in [
        unpacked.join("binaries/x86_64-linux/delay_line.so"),
        unpacked.join("resources/libdelay_line.so"),
    ] {
        let versions = glibc_versions(&file);
        assert!(
            !versions.is_empty(),
            "{}: no GLIBC versions at all",
            file.display()
        );
        let newest = versions.last().unwrap();
        assert!(
            *newest <= (2, 17),
            "{} needs GLIBC_{}.{} (all: {versions:?})",
            file.display(),
            newest.0,
            newest.1
        );
    }
    // The portable FMU runs like the native plugin.
    let input = dir.join("u.csv");
    std::fs::write(&input, "time,u\n0,1\n0.1,2\n0.2,3\n").unwrap();
    let input = input.display().to_string();
    let run = [
        "--input",
        input.as_str(),
        "--stop-time",
        "0.3",
        "--step",
        "0.1",
    ];
    let path = fmu.display().to_string();
    let r = run_physrc([&["simulate", path.as_str()][..], &run].concat());
    assert!(r.success(), "{}", r.stderr);
    let native = run_physrc([&["simulate", "delay-line", "--set", "taps=3"][..], &run].concat());
    assert!(native.success(), "{}", native.stderr);
    assert!(r.stdout.contains(",2.0,1.0"), "{}", r.stdout);
    assert_eq!(r.stdout, native.stdout);
    // An export with this machine's own build says what glibc it needs.
    let own = dir.join("own.fmu");
    let r = run_physrc([
        "fmu",
        "export",
        "delay-line",
        "-o",
        &own.display().to_string(),
    ]);
    assert!(r.success(), "{}", r.stderr);
    let own_dir = dir.join("own");
    unzip(&own, &own_dir);
    let newest = *glibc_versions(&own_dir.join("binaries/x86_64-linux/delay_line.so"))
        .last()
        .unwrap();
    assert_eq!(
        r.stderr.contains(&format!(
            "the Linux binary needs glibc {}.{} or newer",
            newest.0, newest.1
        )),
        newest > (2, 17),
        "{}",
        r.stderr
    );
}

fn fixture(name: &str) -> String {
    workspace_root()
        .join("tests/fixtures/fmu-binaries")
        .join(name)
        .display()
        .to_string()
}

fn export_with<S: AsRef<str>>(
    dir: &Path,
    name: &str,
    args: &[S],
) -> (physrc_tests::Output, PathBuf) {
    let out = dir.join(name);
    let mut all = vec!["fmu", "export", "delay-line"];
    all.extend(args.iter().map(AsRef::as_ref));
    let path = out.display().to_string();
    all.extend(["-o", path.as_str()]);
    (run_physrc(&all), out)
}

/// A `Vec<String>` of arguments.
macro_rules! strings {
    ($($a:expr),* $(,)?) => { vec![$(String::from($a)),*] };
}

#[test]
fn binaries_for_other_platforms_are_packed_after_their_export_tables_are_checked() {
    let dir = scratch("fmi-add-binary");
    let (dll, dylib) = (fixture("fmi3-names.dll"), fixture("fmi3-names.dylib"));
    let (r, fmu) = export_with(
        &dir,
        "multi.fmu",
        &[
            "--add-binary",
            &format!("x86_64-windows={dll}"),
            "--add-plugin",
            &format!("x86_64-windows={dll}"),
            "--add-binary",
            &format!("x86_64-darwin={dylib}"),
            "--add-plugin",
            &format!("x86_64-darwin={dylib}"),
        ],
    );
    assert!(r.success(), "{}", r.stderr);
    let unpacked = dir.join("multi");
    unzip(&fmu, &unpacked);
    for file in [
        "binaries/x86_64-linux/delay_line.so",
        "binaries/x86_64-windows/delay_line.dll",
        "binaries/x86_64-darwin/delay_line.dylib",
        "resources/x86_64-windows/fmi3-names.dll",
        "resources/x86_64-darwin/fmi3-names.dylib",
    ] {
        assert!(unpacked.join(file).is_file(), "{file} missing");
    }
    let config = std::fs::read_to_string(unpacked.join("resources/physrc-fmu.txt")).unwrap();
    assert!(
        config.contains("library-for x86_64-windows x86_64-windows/fmi3-names.dll"),
        "{config}"
    );
    // This platform's adapter still finds its own plugin.
    let path = fmu.display().to_string();
    let r = run_physrc(["simulate", &path, "--stop-time", "0.1", "--step", "0.1"]);
    assert!(r.success(), "{}", r.stderr);

    let so = physrc_tests::profile_dir()
        .join("libphysrc_fmu.so")
        .display()
        .to_string();
    let refused = [
        (
            strings!["--fmi-version", "2", "--add-binary", format!("win64={dll}"), "--add-plugin", format!("win64={dll}")],
            "does not export 34 of the functions it must (fmi2CancelStep",
        ),
        (
            strings!["--add-binary", format!("x86_64-windows={so}"), "--add-plugin", format!("x86_64-windows={dll}")],
            "it is an ELF library for x86_64, not a PE library for x86_64 as x86_64-windows needs",
        ),
        (
            strings!["--add-binary", format!("x86_64-windows={dylib}"), "--add-plugin", format!("x86_64-windows={dll}")],
            "it is a Mach-O library for x86_64, not a PE library",
        ),
        (
            strings!["--add-binary", format!("x86_64-windows={dll}")],
            "also needs the component's plugin built for x86_64-windows: add --add-plugin x86_64-windows=FILE",
        ),
        (
            strings!["--add-plugin", format!("x86_64-windows={dll}")],
            "no --add-binary x86_64-windows=FILE for it",
        ),
        (
            strings!["--fmi-version", "2", "--add-binary", format!("aarch64-darwin={dylib}")],
            "FMI 2.0 defines no binaries folder for aarch64-darwin",
        ),
        (
            strings!["--add-binary", format!("sparc-solaris={dll}")],
            "sparc-solaris=…: unknown platform",
        ),
        (
            strings!["--add-binary", format!("x86_64-darwin={}", fixture("fmi3-names.c")), "--add-plugin", format!("x86_64-darwin={dylib}")],
            "fmi3-names.c: not a shared library",
        ),
        (strings!["--add-binary", "x86_64-windows"], "expected PLATFORM=FILE"),
    ];
    for (args, text) in refused {
        let (r, out) = export_with(&dir, "refused.fmu", &args);
        assert!(!r.success(), "{args:?} was accepted");
        assert!(r.stderr.contains(text), "{args:?}: {}", r.stderr);
        assert!(!out.exists(), "{args:?} left an FMU");
    }
}

fn model_description(fmu: &Path) -> String {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut text = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut text)
        .unwrap();
    text
}

#[test]
fn model_descriptions_carry_a_default_experiment_the_generation_date_and_log_categories() {
    let dir = scratch("fmi-header");
    let mut fmus = Vec::new();
    for version in ["3", "2"] {
        let (r, fmu) = export_with(
            &dir,
            &format!("dl-{version}.fmu"),
            &[
                "--fmi-version",
                version,
                "--stop-time",
                "2.5",
                "--step",
                "0.1",
            ],
        );
        assert!(r.success(), "{}", r.stderr);
        let xml = model_description(&fmu);
        assert!(
            xml.contains(r#"<DefaultExperiment startTime="0.0" stopTime="2.5" stepSize="0.1"/>"#),
            "{xml}"
        );
        assert!(xml.contains(r#"<Category name="logStatusError""#), "{xml}");
        let at = xml
            .find("generationDateAndTime=\"")
            .expect("a generation date")
            + 23;
        let date = &xml[at..at + 20];
        assert!(
            date.len() == 20
                && date.as_bytes()[4] == b'-'
                && date.as_bytes()[10] == b'T'
                && date.ends_with('Z'),
            "generationDateAndTime {date}"
        );
        fmus.push(fmu);
    }
    // SOURCE_DATE_EPOCH fixes the date; --no-generation-date leaves it out
    // and makes the same export give the same bytes.
    let out = dir.join("epoch.fmu");
    let status = physrc_tests::physrc()
        .args(["fmu", "export", "delay-line", "-o"])
        .arg(&out)
        .env("SOURCE_DATE_EPOCH", "951782400")
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert!(
        model_description(&out).contains(r#"generationDateAndTime="2000-02-29T00:00:00Z""#),
        "{}",
        model_description(&out)
    );
    let (a, fa) = export_with(&dir, "a.fmu", &["--no-generation-date"]);
    let (b, fb) = export_with(&dir, "b.fmu", &["--no-generation-date"]);
    assert!(a.success() && b.success());
    assert!(!model_description(&fa).contains("generationDateAndTime"));
    assert_eq!(
        std::fs::read(&fa).unwrap(),
        std::fs::read(&fb).unwrap(),
        "bytes differ"
    );
    let (r, _) = export_with(&dir, "bad.fmu", &["--step", "0"]);
    assert!(
        !r.success() && r.stderr.contains("--step 0: must be a finite number > 0"),
        "{}",
        r.stderr
    );

    // FMPy accepts both and reads the default experiment.
    let python = std::env::var_os("PHYSRC_FMPY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target/fmpy-venv/bin/python"));
    assert!(python.is_file(), "no FMPy: create target/fmpy-venv with fmpy installed (`.ci/run` does), or set PHYSRC_FMPY_PYTHON");
    let out = std::process::Command::new(&python)
        .arg("-c")
        .arg(
            "import sys\nfrom fmpy import read_model_description\nfrom fmpy.validation import validate_fmu\n\
             for f in sys.argv[1:]:\n\
             \x20   d = read_model_description(f)\n\
             \x20   print(validate_fmu(f), d.defaultExperiment.stopTime, d.defaultExperiment.stepSize, len(d.logCategories))",
        )
        .args(&fmus)
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        text.lines().collect::<Vec<_>>(),
        ["[] 2.5 0.1 5", "[] 2.5 0.1 5"],
        "{text}"
    );
}
