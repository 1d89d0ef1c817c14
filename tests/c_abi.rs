//! The C side of the ABI: the header's struct layout matches the Rust
//! mirror, and a plugin written in plain C99 works with the host.

use physrc_abi::ffi;
use physrc_tests::{c_lowpass, compile_c, run_physrc};
use std::collections::BTreeMap;
use std::mem::{offset_of, size_of};
use std::process::Command;

/// "struct field" → value, as the C layout program prints it.
type Layout = BTreeMap<String, String>;

fn rust_layout() -> Layout {
    let mut m = Layout::new();
    macro_rules! layout {
        ($t:ident { $($field:ident $(as $c:literal)?),* $(,)? }) => {
            m.insert(format!("{} sizeof", stringify!($t)), size_of::<ffi::$t>().to_string());
            $(
                #[allow(unused_variables)]
                let name = stringify!($field);
                $(let name = $c;)?
                m.insert(
                    format!("{} {name}", stringify!($t)),
                    offset_of!(ffi::$t, $field).to_string(),
                );
            )*
        };
    }
    m.insert(
        "physrc_status_t sizeof".into(),
        size_of::<ffi::physrc_status_t>().to_string(),
    );
    layout!(physrc_version_t {
        major,
        minor,
        patch
    });
    layout!(physrc_host_t {
        struct_size,
        host_data,
        log
    });
    layout!(physrc_variable_t {
        struct_size, name, value_ref, type_ as "type", causality, length, start_f64, start_i64,
        unit, description,
    });
    layout!(physrc_descriptor_t {
        struct_size,
        id,
        name,
        version,
        description,
        role,
        capabilities,
        variable_count,
        variables,
        dimension_count,
        dimensions,
    });
    layout!(physrc_dimension_t {
        value_ref,
        length_ref,
        factor,
        reserved,
        min,
        max
    });
    layout!(physrc_component_t {
        struct_size,
        descriptor,
        instantiate,
        free_instance,
        set_f64,
        get_f64,
        set_i64,
        get_i64,
        enter_initialization,
        exit_initialization,
        do_step,
        terminate,
        reset,
        state_size,
        get_state,
        set_state,
        last_error,
        terminate_requested,
    });
    layout!(physrc_entry_t {
        struct_size,
        abi_version,
        component_count,
        component
    });
    macro_rules! constants {
        ($($c:ident),*) => { $( m.insert(format!("constants {}", stringify!($c)), (ffi::$c as u64).to_string()); )* };
    }
    constants!(
        PHYSRC_ABI_MAJOR,
        PHYSRC_ABI_MINOR,
        PHYSRC_ABI_PATCH,
        PHYSRC_OK,
        PHYSRC_WARNING,
        PHYSRC_DISCARD,
        PHYSRC_ERROR,
        PHYSRC_FATAL,
        PHYSRC_ROLE_MODEL,
        PHYSRC_ROLE_INPUT,
        PHYSRC_ROLE_TASK,
        PHYSRC_TYPE_F64,
        PHYSRC_TYPE_I64,
        PHYSRC_CAUSALITY_PARAMETER,
        PHYSRC_CAUSALITY_INPUT,
        PHYSRC_CAUSALITY_OUTPUT,
        PHYSRC_CAUSALITY_LOCAL,
        PHYSRC_CAP_STATE,
        PHYSRC_CAP_DETERMINISTIC
    );
    let symbol = std::str::from_utf8(ffi::PHYSRC_ENTRY_SYMBOL).unwrap();
    m.insert(
        "constants PHYSRC_ENTRY_SYMBOL".into(),
        symbol.trim_end_matches('\0').to_string(),
    );
    m
}

#[test]
fn header_layout_matches_the_rust_mirror() {
    let exe = compile_c("tests/c-plugin/layout.c", "layout", &[]);
    let out = Command::new(&exe).output().expect("run the layout program");
    assert!(out.status.success(), "the layout program failed: {out:?}");
    let c: Layout = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            let (key, value) = l.rsplit_once(' ').expect("'struct field value' lines");
            (key.to_string(), value.to_string())
        })
        .collect();
    let rust = rust_layout();
    let mut mismatches = Vec::new();
    for key in c
        .keys()
        .chain(rust.keys())
        .collect::<std::collections::BTreeSet<_>>()
    {
        let (cv, rv) = (c.get(key), rust.get(key));
        if cv != rv {
            mismatches.push(format!("{key}: C {cv:?}, Rust {rv:?}"));
        }
    }
    assert!(
        mismatches.is_empty(),
        "physrc.h and physrc_abi::ffi disagree:\n{}",
        mismatches.join("\n")
    );
}

/// The C low-pass filter, driven by the host's `simulate` with a constant
/// input, follows the exact step response y = gain·u·(1 − e^(−t/τ)).
#[test]
fn c_plugin_simulates_the_exact_step_response() {
    let lib = c_lowpass();
    let out = run_physrc([
        "simulate".as_ref(),
        lib.as_os_str(),
        "--set".as_ref(),
        "tau=0.5".as_ref(),
        "--set".as_ref(),
        "gain=2".as_ref(),
        "--set".as_ref(),
        "u[0]=1".as_ref(),
        "--stop-time".as_ref(),
        "2".as_ref(),
        "--step".as_ref(),
        "0.1".as_ref(),
    ] as [&std::ffi::OsStr; 12]);
    assert!(out.success(), "simulate of the C plugin failed: {out:?}");
    let mut lines = out.stdout.lines();
    assert_eq!(lines.next(), Some("time,y[0],y[1],steps"));
    let mut rows = 0;
    for (k, line) in lines.enumerate() {
        let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let t = cells[0];
        let exact = 2.0 * (1.0 - (-t / 0.5f64).exp());
        assert!(
            (cells[1] - exact).abs() < 1e-12,
            "y[0]({t}) = {}, exact {exact}",
            cells[1]
        );
        assert_eq!(cells[2], 0.0, "channel 1 has no input");
        assert_eq!(cells[3], k as f64, "steps counts the steps");
        rows += 1;
    }
    assert_eq!(rows, 21);
}

/// `physrc check libfoo.so` in the library's folder means that file, not a
/// search of the system library path (dlopen's reading of a bare name).
#[test]
fn a_bare_library_file_name_means_the_file_here() {
    let lib = c_lowpass();
    let out = physrc_tests::physrc()
        .current_dir(lib.parent().unwrap())
        .args(["check".as_ref(), lib.file_name().unwrap()])
        .output()
        .expect("run physrc check");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.starts_with("PASS load (ABI 1.2.0; components: c-lowpass)"),
        "{stdout}"
    );
}

/// A plugin built against the ABI 1.0 header (before structural
/// parameters) still loads and passes every conformance check.
#[test]
fn a_plugin_built_against_abi_1_0_passes_check() {
    let lib = physrc_tests::c_lowpass_abi_1_0();
    let out = run_physrc(["check".as_ref(), lib.as_os_str()] as [&std::ffi::OsStr; 2]);
    assert!(
        out.success(),
        "check of the ABI 1.0 C plugin failed: {out:?}"
    );
    assert!(
        out.stdout
            .starts_with("PASS load (ABI 1.0.0; components: c-lowpass)"),
        "{}",
        out.stdout
    );
    assert!(!out.stdout.contains("FAIL"), "{}", out.stdout);
}
