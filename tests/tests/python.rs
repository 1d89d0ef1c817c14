//! The Python package's own pytest suite (python/tests), run as part of
//! `cargo test --workspace --release` so the README's one test command
//! covers it. It needs the package installed into `target/py-venv` with
//! pytest and ReservoirPy (`.ci/run` does this: `pip install ./python
//! pytest reservoirpy`), and the plugins and `physrc` binary this test
//! build provides. Without the venv it fails, naming what is missing.

mod common;

use std::process::Command;

#[test]
fn the_python_packages_pytest_suite_passes() {
    common::build();
    let root = common::workspace_root();
    let python = std::env::var_os("PHYSRC_PY_PYTHON")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root.join("target/py-venv/bin/python"));
    assert!(
        python.is_file(),
        "no {}: create it with `python3 -m venv target/py-venv && target/py-venv/bin/pip install ./python pytest reservoirpy` (`.ci/run` does), or set PHYSRC_PY_PYTHON",
        python.display()
    );
    // From target/, so `import physrc` finds the installed package and not
    // the source folder python/physrc.
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "../python/tests"])
        .current_dir(root.join("target"))
        .output()
        .expect("python runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "pytest failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains(" passed"), "{stdout}");
    assert!(
        !stdout.contains("skipped"),
        "a pytest case was skipped: {stdout}"
    );
}
