//! The FMU adapter seen from an FMI importer: the exported binary called
//! directly through its `fmi3*` functions (state machine, logging, state
//! snapshots), `physrc check` on exported FMUs, and ABI 1.1 structural
//! parameters exported as FMI 3.0 dimensions.

mod fmi_common;

use fmi_common::export;
use physrc_tests::{run_physrc, scratch, target_dir, workspace_root};
use std::ffi::{c_char, c_void, CStr};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

fn unpack(fmu: &Path, dir: &Path) -> String {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    zip.extract(dir).unwrap();
    std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap()
}

fn attribute<'a>(xml: &'a str, name: &str) -> &'a str {
    let start = xml.find(&format!("{name}=\"")).expect("attribute present") + name.len() + 2;
    &xml[start..start + xml[start..].find('"').unwrap()]
}

unsafe extern "C" fn collect(
    env: *mut c_void,
    status: i32,
    _cat: *const c_char,
    msg: *const c_char,
) {
    let log = &*(env as *const Mutex<Vec<(i32, String)>>);
    let text = CStr::from_ptr(msg).to_string_lossy().into_owned();
    log.lock().unwrap().push((status, text));
}

use fmi_common::Instantiate3 as Instantiate;
type Plain = unsafe extern "C" fn(*mut c_void) -> i32;
type Enter = unsafe extern "C" fn(*mut c_void, bool, f64, f64, bool, f64) -> i32;
type DoStep = unsafe extern "C" fn(
    *mut c_void,
    f64,
    f64,
    bool,
    *mut bool,
    *mut bool,
    *mut bool,
    *mut f64,
) -> i32;
type Values = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64, usize) -> i32;
type State = unsafe extern "C" fn(*mut c_void, *mut *mut c_void) -> i32;
type SetState = unsafe extern "C" fn(*mut c_void, *mut c_void) -> i32;

#[test]
fn the_adapter_refuses_illegal_calls_logs_them_and_restores_states() {
    let dir = scratch("fmi-adapter");
    let fmu = export(&dir, "delay-line", 3, &["taps=3"], "dl.fmu");
    let unpacked = dir.join("unpacked");
    let xml = unpack(&fmu, &unpacked);
    let token = std::ffi::CString::new(attribute(&xml, "instantiationToken")).unwrap();
    let resources =
        std::ffi::CString::new(format!("{}/", unpacked.join("resources").display())).unwrap();
    let lib =
        unsafe { libloading::Library::new(unpacked.join("binaries/x86_64-linux/delay_line.so")) }
            .unwrap();
    macro_rules! f {
        ($t:ty, $name:literal) => {
            *unsafe { lib.get::<$t>($name) }.unwrap()
        };
    }
    let instantiate = f!(Instantiate, b"fmi3InstantiateCoSimulation");
    let enter = f!(Enter, b"fmi3EnterInitializationMode");
    let exit = f!(Plain, b"fmi3ExitInitializationMode");
    let do_step = f!(DoStep, b"fmi3DoStep");
    let terminate = f!(Plain, b"fmi3Terminate");
    let get = f!(Values, b"fmi3GetFloat64");
    let set: unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64, usize) -> i32 =
        f!(_, b"fmi3SetFloat64");
    let get_state = f!(State, b"fmi3GetFMUState");
    let set_state = f!(SetState, b"fmi3SetFMUState");
    let free_state = f!(State, b"fmi3FreeFMUState");
    let free = f!(unsafe extern "C" fn(*mut c_void), b"fmi3FreeInstance");
    let enter_event = f!(Plain, b"fmi3EnterEventMode");

    let log: Box<Mutex<Vec<(i32, String)>>> = Box::default();
    let env = &*log as *const _ as *mut c_void;
    let new = |token: &CStr| unsafe {
        instantiate(
            c"t".as_ptr(),
            token.as_ptr(),
            resources.as_ptr(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            env,
            Some(collect),
            std::ptr::null(),
        )
    };
    assert!(new(c"{wrong}").is_null(), "a wrong token must fail");
    assert!(log
        .lock()
        .unwrap()
        .iter()
        .any(|(s, m)| *s == 3 && m.contains("does not match")));

    let inst = new(&token);
    assert!(!inst.is_null());
    // Raw pointers, so the closure can step while the test reads `last`.
    let (mut flags, mut last) = ([false; 3], 0.0f64);
    let (flags_ptr, last_ptr) = (flags.as_mut_ptr(), &mut last as *mut f64);
    let step = |t: f64| unsafe {
        do_step(
            inst,
            t,
            0.1,
            false,
            flags_ptr,
            flags_ptr.add(1),
            flags_ptr.add(2),
            last_ptr,
        )
    };
    // taps = 3: y holds 3 values (a structural length since ABI 1.1).
    let mut y = [0.0f64; 3];
    let read = |y: &mut [f64; 3]| unsafe { get(inst, &2, 1, y.as_mut_ptr(), 3) };
    let reset = f!(Plain, b"fmi3Reset");
    // Illegal in Instantiated: stepping. An error leaves the FMU in
    // Terminated (FMI 3.0), where reading is legal and only reset leads on.
    assert_eq!(step(0.0), 3);
    assert!(log
        .lock()
        .unwrap()
        .iter()
        .any(|(_, m)| m.contains("fmi3DoStep is illegal in state Instantiated")));
    assert_eq!(read(&mut y), 0, "reading is legal in Terminated");
    assert_eq!(
        unsafe { enter(inst, false, 0.0, 0.0, false, 0.0) },
        3,
        "no initialization from Terminated"
    );
    assert_eq!(unsafe { reset(inst) }, 0);
    assert_eq!(
        read(&mut y),
        0,
        "reading start values is legal in Instantiated"
    );
    assert_eq!(y, [0.0; 3]);
    // Event mode is illegal in every state.
    assert_eq!(unsafe { enter_event(inst) }, 3);
    assert_eq!(unsafe { reset(inst) }, 0);
    unsafe {
        assert_eq!(enter(inst, false, 0.0, 0.0, false, 0.0), 0);
        assert_eq!(
            enter(inst, false, 0.0, 0.0, false, 0.0),
            3,
            "entering twice"
        );
        assert_eq!(reset(inst), 0);
        assert_eq!(enter(inst, false, 0.0, 0.0, false, 0.0), 0);
        assert_eq!(exit(inst), 0);
    }
    let mut k = 0.0;
    for u in [1.0, 2.0, 3.0] {
        assert_eq!(unsafe { set(inst, &1, 1, &u, 1) }, 0);
        assert_eq!(step(k), 0);
        k += 0.1;
    }
    let last = unsafe { *last_ptr };
    assert!((last - 0.3).abs() < 1e-12, "lastSuccessfulTime {last}");
    assert_eq!(
        flags, [false; 3],
        "no event, no termination request, no early return"
    );
    assert_eq!(read(&mut y), 0);
    assert_eq!(&y[..], &[3.0, 2.0, 1.0]);
    // A snapshot, two more steps, restore: the outputs come back.
    let mut state: *mut c_void = std::ptr::null_mut();
    assert_eq!(unsafe { get_state(inst, &mut state) }, 0);
    for u in [7.0, 8.0] {
        assert_eq!(unsafe { set(inst, &1, 1, &u, 1) }, 0);
        assert_eq!(step(k), 0);
        k += 0.1;
    }
    assert_eq!(read(&mut y), 0);
    assert_eq!(&y[..], &[8.0, 7.0, 3.0]);
    assert_eq!(unsafe { set_state(inst, state) }, 0);
    assert_eq!(read(&mut y), 0);
    assert_eq!(&y[..], &[3.0, 2.0, 1.0]);
    assert_eq!(unsafe { free_state(inst, &mut state) }, 0);
    assert!(state.is_null());
    // Nothing steps after termination; outputs cannot be set.
    assert_eq!(unsafe { terminate(inst) }, 0);
    assert_eq!(step(k), 3);
    assert_eq!(unsafe { reset(inst) }, 0);
    assert_eq!(unsafe { set(inst, &2, 1, &1.0, 1) }, 3);
    unsafe { free(inst) };
}

#[test]
fn exported_fmus_pass_the_physrc_conformance_check() {
    let dir = scratch("fmi-check");
    for version in [3, 2] {
        let fmu = export(
            &dir,
            "delay-line",
            version,
            &[],
            &format!("dl-{version}.fmu"),
        );
        let r = run_physrc(["check".as_ref(), fmu.as_os_str()]);
        assert!(r.success(), "FMI {version}: {}{}", r.stdout, r.stderr);
        assert!(r.stdout.contains("PASS delay-line/state"), "{}", r.stdout);
    }
}

/// The ABI 1.1 test plugin `tests/fmu/sized`, built once.
fn sized_plugin() -> PathBuf {
    let target = target_dir().join("fmu-sized");
    let mut cmd =
        std::process::Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(workspace_root())
        .args([
            "build",
            "--quiet",
            "--manifest-path",
            "tests/fmu/sized/Cargo.toml",
            "--target-dir",
        ])
        .arg(&target);
    let profile = if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    };
    if !cfg!(debug_assertions) {
        cmd.arg("--release");
    }
    assert!(
        cmd.status().unwrap().success(),
        "building tests/fmu/sized failed"
    );
    target.join(profile).join("libsized_shift.so")
}

#[test]
fn structural_parameters_export_as_fmi3_dimensions_and_fmi2_scalars() {
    let dir = scratch("fmi-sized");
    let plugin = sized_plugin().display().to_string();
    let fmu3 = export(&dir, &plugin, 3, &["taps=12"], "sized3.fmu");
    let fmu2 = export(&dir, &plugin, 2, &["taps=12"], "sized2.fmu");
    let xml3 = unpack(&fmu3, &dir.join("u3"));
    assert!(xml3.contains(r#"<UInt64 name="taps" valueReference="0" causality="structuralParameter" variability="fixed""#), "{xml3}");
    assert!(xml3.contains(r#"start="12" min="1" max="32""#), "{xml3}");
    assert!(
        xml3.contains(r#"<Dimension valueReference="0"/>"#),
        "{xml3}"
    );
    let xml2 = unpack(&fmu2, &dir.join("u2"));
    assert!(
        xml2.contains(r#"name="x[11]""#) && !xml2.contains(r#"name="x[12]""#),
        "{xml2}"
    );
    assert!(
        xml2.contains(r#"name="taps" valueReference="0" causality="calculatedParameter""#),
        "{xml2}"
    );
    // Imported back, the FMUs have the exported length and shift like the plugin.
    let input = dir.join("u.csv");
    std::fs::write(&input, "time,u\n0,1\n0.1,2\n0.2,3\n").unwrap();
    let input = input.display().to_string();
    let args = [
        "--input",
        input.as_str(),
        "--stop-time",
        "0.5",
        "--step",
        "0.1",
    ];
    for fmu in [&fmu3, &fmu2] {
        let path = fmu.display().to_string();
        let mut all = vec!["simulate", path.as_str()];
        all.extend(args);
        let r = run_physrc(&all);
        assert!(r.success(), "{path}: {}", r.stderr);
        let header = r.stdout.lines().next().unwrap();
        assert_eq!(header.split(',').count(), 1 + 12, "{path}: {header}");
        assert!(
            r.stdout
                .lines()
                .nth(4)
                .unwrap()
                .starts_with("0.30000000000000004,3.0,2.0,1.0,0.0"),
            "{path}: {}",
            r.stdout
        );
    }
    // At the start length, the FMUs give the native plugin's outputs bit for bit.
    let mut native = vec!["simulate", plugin.as_str()];
    native.extend(args);
    let native = run_physrc(&native);
    assert!(native.success(), "{}", native.stderr);
    for version in [3, 2] {
        let fmu = export(
            &dir,
            &plugin,
            version,
            &[],
            &format!("sized-start-{version}.fmu"),
        );
        let path = fmu.display().to_string();
        let mut all = vec!["simulate", path.as_str()];
        all.extend(args);
        let r = run_physrc(&all);
        assert!(r.success(), "{path}: {}", r.stderr);
        assert_eq!(r.stdout, native.stdout, "FMI {version}");
    }
}
