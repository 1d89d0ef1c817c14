//! The workspace's declared `rust-version` is the toolchain its locked
//! dependencies need: at least the highest `rust-version` among the
//! packages of `Cargo.lock` (read with `cargo metadata`), so the README's
//! prerequisite and Cargo's own check cannot fall behind a dependency
//! update. Only one toolchain is installed where these tests run, so the
//! minimum cannot be tried by building with it.

use physrc_tests::workspace_root;
use serde_json::Value;

fn version(text: &str) -> Vec<u64> {
    text.split('.')
        .map(|p| {
            p.parse()
                .unwrap_or_else(|_| panic!("'{text}' is not a version"))
        })
        .collect()
}

#[test]
fn the_declared_rust_version_covers_every_locked_dependency() {
    let root = workspace_root();
    let out = std::process::Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--locked", "--offline"])
        .current_dir(&root)
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: Value = serde_json::from_slice(&out.stdout).unwrap();
    let packages = meta["packages"].as_array().unwrap();
    let members: Vec<&Value> = meta["workspace_members"]
        .as_array()
        .unwrap()
        .iter()
        .collect();
    let (mut needed, mut by) = (vec![0], String::new());
    let mut declared = None;
    for p in packages {
        let Some(v) = p["rust_version"].as_str() else {
            continue;
        };
        if members.contains(&&p["id"]) {
            // Every member inherits the workspace's one value.
            let v = version(v);
            assert!(
                declared.is_none_or(|d| d == v),
                "{}: rust-version {v:?} differs from another member's",
                p["name"]
            );
            declared = Some(v);
        } else if version(v) > needed {
            needed = version(v);
            by = format!("{} {}", p["name"].as_str().unwrap(), p["version"]);
        }
    }
    let declared = declared.expect("the workspace members declare a rust-version");
    assert!(
        packages.len() > 50,
        "only {} packages in the lock",
        packages.len()
    );
    assert!(
        declared >= needed,
        "Cargo.toml declares rust-version {declared:?}, but {by} needs {needed:?}"
    );
    // And the README states the same minimum.
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let text: Vec<String> = declared.iter().map(u64::to_string).collect();
    let stated = format!("Rust {} or newer", text.join("."));
    assert!(
        readme.contains(&stated),
        "README.md does not say '{stated}'"
    );
}
