//! Scale-out on a real Slurm: `tests/slurm/run.sh` starts a single-node
//! cluster on 127.0.0.1, runs the job array of `docs/cluster.md` for `quick.toml` in four
//! shards, merges them and compares the summary with an unsharded run's.
//! Here it runs as part of `cargo test`; `.ci/run` installs Slurm and munge
//! first. A machine that cannot run Slurm fails this test with the script's
//! reason rather than passing it unseen.

mod common;

use std::process::Command;

#[test]
fn a_slurm_array_of_four_shards_merges_into_the_unsharded_summary() {
    let (physrc, _) = common::build();
    let script = common::workspace_root().join("tests/slurm/run.sh");
    let out = Command::new("bash")
        .arg(&script)
        .env("PHYSRC_BIN", &physrc)
        .output()
        .expect("bash runs tests/slurm/run.sh");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let verdict = stdout.lines().last().unwrap_or("");
    assert!(
        out.status.success() && verdict.starts_with("PASSED:"),
        "tests/slurm/run.sh ended with {:?}, last line {verdict:?}\nstdout:\n{stdout}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}
