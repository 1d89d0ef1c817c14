//! Helpers of the FMI tests: exporting a component with the CLI.
#![allow(dead_code)]

use physrc_tests::run_physrc;
use std::path::{Path, PathBuf};

/// `physrc fmu export COMPONENT --fmi-version V [--set …] -o DIR/NAME`.
pub fn export(dir: &Path, component: &str, version: u32, sets: &[&str], name: &str) -> PathBuf {
    let out = dir.join(name);
    let mut args: Vec<String> = vec![
        "fmu".into(),
        "export".into(),
        component.into(),
        "--fmi-version".into(),
        version.to_string(),
        "-o".into(),
        out.display().to_string(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push(s.to_string());
    }
    let r = run_physrc(&args);
    assert!(r.success(), "export {component} failed: {}", r.stderr);
    out
}

/// `fmi3InstantiateCoSimulation`, as the tests that call an exported FMU's
/// binary directly declare it (instance pointer returned untyped).
pub type Instantiate3 = unsafe extern "C" fn(
    *const std::ffi::c_char,
    *const std::ffi::c_char,
    *const std::ffi::c_char,
    bool,
    bool,
    bool,
    bool,
    *const u32,
    usize,
    *mut std::ffi::c_void,
    Option<
        unsafe extern "C" fn(
            *mut std::ffi::c_void,
            i32,
            *const std::ffi::c_char,
            *const std::ffi::c_char,
        ),
    >,
    *const std::ffi::c_void,
) -> *mut std::ffi::c_void;
