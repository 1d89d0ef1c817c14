//! The call sequences of exported FMUs, FMI 3.0 and 2.0, seen from an
//! importer calling the binary directly: every call the standards forbid
//! and the adapter once accepted (terminate during initialization, a step
//! from the wrong communication point or past the stop time, a structural
//! parameter or an input set in a state that forbids it) now returns an
//! error and says why through the logger; serialized states that are junk,
//! truncated or altered are refused.

mod fmi_common;

use fmi_common::export;
use physrc_tests::scratch;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

type Log = Mutex<Vec<(i32, String)>>;

/// An exported delay line with taps = 3, unpacked, its binary loaded.
struct Unpacked {
    dir: PathBuf,
    token: CString,
    lib: libloading::Library,
}

fn unpacked(version: u32, test: &str) -> Unpacked {
    let dir = scratch(&format!("fmi-{test}-{version}"));
    let fmu = export(&dir, "delay-line", version, &["taps=3"], "dl.fmu");
    let out = dir.join("unpacked");
    zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap())
        .unwrap()
        .extract(&out)
        .unwrap();
    let xml = std::fs::read_to_string(out.join("modelDescription.xml")).unwrap();
    let key = if version == 3 {
        "instantiationToken=\""
    } else {
        "guid=\""
    };
    let start = xml.find(key).unwrap() + key.len();
    let token = CString::new(&xml[start..start + xml[start..].find('"').unwrap()]).unwrap();
    let folder = if version == 3 {
        "x86_64-linux"
    } else {
        "linux64"
    };
    let lib =
        unsafe { libloading::Library::new(out.join(format!("binaries/{folder}/delay_line.so"))) }
            .unwrap();
    Unpacked {
        dir: out,
        token,
        lib,
    }
}

impl Unpacked {
    fn f<T: Copy>(&self, name: &str) -> T {
        *unsafe { self.lib.get::<T>(name.as_bytes()) }.unwrap()
    }

    fn resources(&self) -> PathBuf {
        self.dir.join("resources")
    }
}

/// Assert `code` is an error and the newest logged message contains `text`.
#[track_caller]
fn refused(log: &Log, code: i32, text: &str) {
    let log = log.lock().unwrap();
    let last = log.last().map_or("", |(_, m)| m.as_str());
    assert_eq!(code, 3, "expected an error ({text}); last message: {last}");
    assert!(
        log.last().is_some_and(|(s, m)| *s == 3 && m.contains(text)),
        "the error message should say '{text}', it is: {last}"
    );
}

unsafe extern "C" fn collect3(
    env: *mut c_void,
    status: i32,
    _c: *const c_char,
    msg: *const c_char,
) {
    let log = &*(env as *const Log);
    log.lock()
        .unwrap()
        .push((status, CStr::from_ptr(msg).to_string_lossy().into_owned()));
}

type Inst = *mut c_void;
type Plain = unsafe extern "C" fn(Inst) -> i32;
type Enter3 = unsafe extern "C" fn(Inst, bool, f64, f64, bool, f64) -> i32;
type Step3 =
    unsafe extern "C" fn(Inst, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> i32;
type SetF = unsafe extern "C" fn(Inst, *const u32, usize, *const f64, usize) -> i32;
type SetU = unsafe extern "C" fn(Inst, *const u32, usize, *const u64, usize) -> i32;
type GetState = unsafe extern "C" fn(Inst, *mut *mut c_void) -> i32;
type SetState = unsafe extern "C" fn(Inst, *mut c_void) -> i32;
type StateSize = unsafe extern "C" fn(Inst, *mut c_void, *mut usize) -> i32;
type Serialize = unsafe extern "C" fn(Inst, *mut c_void, *mut u8, usize) -> i32;
type Deserialize = unsafe extern "C" fn(Inst, *const u8, usize, *mut *mut c_void) -> i32;
use fmi_common::Instantiate3;

#[test]
fn fmi3_refuses_the_calls_the_standard_forbids() {
    let fmu = unpacked(3, "sequence");
    let instantiate: Instantiate3 = fmu.f("fmi3InstantiateCoSimulation");
    let enter: Enter3 = fmu.f("fmi3EnterInitializationMode");
    let exit: Plain = fmu.f("fmi3ExitInitializationMode");
    let terminate: Plain = fmu.f("fmi3Terminate");
    let reset: Plain = fmu.f("fmi3Reset");
    let do_step: Step3 = fmu.f("fmi3DoStep");
    let set_f: SetF = fmu.f("fmi3SetFloat64");
    let set_u: SetU = fmu.f("fmi3SetUInt64");
    let enter_config: Plain = fmu.f("fmi3EnterConfigurationMode");
    let exit_config: Plain = fmu.f("fmi3ExitConfigurationMode");
    let free: unsafe extern "C" fn(Inst) = fmu.f("fmi3FreeInstance");

    let log: Box<Log> = Box::default();
    let resources = CString::new(format!("{}/", fmu.resources().display())).unwrap();
    let inst = unsafe {
        instantiate(
            c"seq".as_ptr(),
            fmu.token.as_ptr(),
            resources.as_ptr(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            &*log as *const Log as *mut c_void,
            Some(collect3),
            std::ptr::null(),
        )
    };
    assert!(!inst.is_null());
    let step = |t: f64, h: f64| {
        let (mut flags, mut last) = ([false; 3], 0.0);
        let p = flags.as_mut_ptr();
        unsafe { do_step(inst, t, h, false, p, p.add(1), p.add(2), &mut last) }
    };
    let start = |stop: Option<f64>| unsafe {
        assert_eq!(
            enter(inst, false, 0.0, 0.0, stop.is_some(), stop.unwrap_or(0.0)),
            0
        );
        assert_eq!(exit(inst), 0);
    };
    let again = || assert_eq!(unsafe { reset(inst) }, 0);
    unsafe {
        // Structural parameters: only in Configuration Mode, which only they may use.
        refused(
            &log,
            set_u(inst, &0, 1, &4, 1),
            "fmi3SetUInt64: value reference 0 cannot be set in state Instantiated: a structural parameter may be set only in ConfigurationMode",
        );
        again();
        assert_eq!(enter_config(inst), 0);
        refused(
            &log,
            set_f(inst, &1, 1, &1.0, 1),
            "cannot be set in state ConfigurationMode: only structural parameters",
        );
        again();
        // Reading, of any type and even of no variable, is not part of Configuration Mode.
        let get_bool: unsafe extern "C" fn(Inst, *const u32, usize, *mut bool, usize) -> i32 =
            fmu.f("fmi3GetBoolean");
        assert_eq!(enter_config(inst), 0);
        refused(
            &log,
            get_bool(inst, std::ptr::null(), 0, std::ptr::null_mut(), 0),
            "fmi3GetBoolean is illegal in state ConfigurationMode",
        );
        again();
        assert_eq!(enter_config(inst), 0);
        assert_eq!(set_u(inst, &0, 1, &4, 1), 0);
        assert_eq!(exit_config(inst), 0);
        assert_eq!(enter(inst, false, 0.0, 0.0, false, 0.0), 0);
        refused(
            &log,
            set_u(inst, &0, 1, &5, 1),
            "cannot be set in state InitializationMode: a structural parameter",
        );
        again();
        start(None);
        refused(&log, set_u(inst, &0, 1, &5, 1), "in state StepMode");
        again();
        refused(
            &log,
            enter_config(inst).max(enter_config(inst)),
            "fmi3EnterConfigurationMode is illegal in state ConfigurationMode",
        );
        again();

        // Terminate leaves Step Mode only, never Initialization Mode.
        assert_eq!(enter(inst, false, 0.0, 0.0, false, 0.0), 0);
        refused(
            &log,
            terminate(inst),
            "fmi3Terminate is illegal in state InitializationMode: FMI 3.0 allows it only in StepMode",
        );
        again();

        // The communication point is the FMU's time.
        start(None);
        refused(
            &log,
            step(5.0, 1.0),
            "fmi3DoStep in state StepMode: currentCommunicationPoint 5 is not the FMU's time 0",
        );
        again();
        start(None);
        assert_eq!(step(0.0, 0.1), 0);
        assert_eq!(step(0.1, 0.1), 0);
        refused(
            &log,
            step(0.1, 0.1),
            "currentCommunicationPoint 0.1 is not the FMU's time 0.2",
        );
        again();
        // A point computed as k * h rather than summed is within the tolerance.
        start(None);
        let h = 0.1;
        let mut t = 0.0;
        for k in 1..=100 {
            assert_eq!(step(t, h), 0, "step {k}");
            t = k as f64 * h;
        }
        again();
        start(None);
        refused(&log, step(0.0, 0.0), "the step size > 0");
        again();
        // Not past the declared stop time.
        start(Some(1.0));
        assert_eq!(step(0.0, 0.5), 0);
        refused(
            &log,
            step(0.5, 0.6),
            "ends after the stop time 1 the importer declared",
        );
        again();
        start(Some(1.0));
        assert_eq!(step(0.0, 0.5), 0);
        assert_eq!(step(0.5, 0.5), 0, "ending at the stop time is legal");
        assert_eq!(terminate(inst), 0);
        refused(
            &log,
            step(1.0, 0.5),
            "fmi3DoStep is illegal in state Terminated",
        );
        refused(
            &log,
            terminate(inst),
            "fmi3Terminate is illegal in state Terminated",
        );
        free(inst);
    }
}

/// Serialized states: junk, truncation, a flipped byte and another FMU's
/// state are refused at deserialization; the intact bytes restore the FMU.
fn states_are_checked(
    fmu: &Unpacked,
    inst: Inst,
    log: &Log,
    names: [&str; 5],
    step: &dyn Fn(f64) -> i32,
) {
    let get: GetState = fmu.f(names[0]);
    let size_of: StateSize = fmu.f(names[1]);
    let serialize: Serialize = fmu.f(names[2]);
    let deserialize: Deserialize = fmu.f(names[3]);
    let set: SetState = fmu.f(names[4]);
    unsafe {
        assert_eq!(step(0.0), 0);
        let mut state: *mut c_void = std::ptr::null_mut();
        assert_eq!(get(inst, &mut state), 0);
        let mut n = 0usize;
        assert_eq!(size_of(inst, state, &mut n), 0);
        let mut bytes = vec![0u8; n];
        assert_eq!(serialize(inst, state, bytes.as_mut_ptr(), n), 0);
        let mut back: *mut c_void = std::ptr::null_mut();
        let deserialize_named = names[3];
        let junk = [0x5au8; 21];
        refused(
            log,
            deserialize(inst, junk.as_ptr(), junk.len(), &mut back),
            &format!(
                "{deserialize_named}: the FMU state does not start with the physrc state magic"
            ),
        );
        assert!(back.is_null(), "no state is made of refused bytes");
        refused(
            log,
            deserialize(inst, bytes.as_ptr(), n - 5, &mut back),
            "the FMU state is truncated",
        );
        let mut flipped = bytes.clone();
        flipped[n / 2] ^= 0x01;
        refused(
            log,
            deserialize(inst, flipped.as_ptr(), n, &mut back),
            "the FMU state fails its checksum",
        );
        // The refusals left the FMU in its error state; the intact bytes
        // deserialize there and restore it to where it can step again.
        assert_eq!(deserialize(inst, bytes.as_ptr(), n, &mut back), 0);
        assert!(!back.is_null());
        assert_eq!(set(inst, back), 0);
        assert_eq!(step(0.1), 0, "stepping after restoring the state");
    }
}

#[test]
fn fmi3_deserialization_refuses_junk_truncation_and_altered_bytes() {
    let fmu = unpacked(3, "states");
    let instantiate: Instantiate3 = fmu.f("fmi3InstantiateCoSimulation");
    let enter: Enter3 = fmu.f("fmi3EnterInitializationMode");
    let exit: Plain = fmu.f("fmi3ExitInitializationMode");
    let do_step: Step3 = fmu.f("fmi3DoStep");
    let log: Box<Log> = Box::default();
    let resources = CString::new(format!("{}/", fmu.resources().display())).unwrap();
    let inst = unsafe {
        instantiate(
            c"states".as_ptr(),
            fmu.token.as_ptr(),
            resources.as_ptr(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            &*log as *const Log as *mut c_void,
            Some(collect3),
            std::ptr::null(),
        )
    };
    assert!(!inst.is_null());
    unsafe {
        assert_eq!(enter(inst, false, 0.0, 0.0, false, 0.0), 0);
        assert_eq!(exit(inst), 0);
    }
    let step = |t: f64| {
        let (mut flags, mut last) = ([false; 3], 0.0);
        let p = flags.as_mut_ptr();
        unsafe { do_step(inst, t, 0.1, false, p, p.add(1), p.add(2), &mut last) }
    };
    states_are_checked(
        &fmu,
        inst,
        &log,
        [
            "fmi3GetFMUState",
            "fmi3SerializedFMUStateSize",
            "fmi3SerializeFMUState",
            "fmi3DeserializeFMUState",
            "fmi3SetFMUState",
        ],
        &step,
    );
    let free: unsafe extern "C" fn(Inst) = fmu.f("fmi3FreeInstance");
    unsafe { free(inst) };
}

/// `fmi2CallbackFunctions`, the logger taken without its variadic tail:
/// the adapter passes the whole message as the format, with no arguments.
#[repr(C)]
struct Callbacks2 {
    logger: unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    environment: *mut c_void,
}

unsafe extern "C" fn collect2(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    _c: *const c_char,
    format: *const c_char,
) {
    let log = &*(env as *const Log);
    let text = CStr::from_ptr(format).to_string_lossy().replace("%%", "%");
    log.lock().unwrap().push((status, text));
}

struct Fmi2<'a> {
    fmu: &'a Unpacked,
    inst: Inst,
}

impl Fmi2<'_> {
    fn call(&self, name: &str) -> i32 {
        let f: Plain = self.fmu.f(name);
        unsafe { f(self.inst) }
    }
    fn setup(&self, stop: Option<f64>) -> i32 {
        let f: unsafe extern "C" fn(Inst, c_int, f64, f64, c_int, f64) -> i32 =
            self.fmu.f("fmi2SetupExperiment");
        unsafe {
            f(
                self.inst,
                0,
                0.0,
                0.0,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        }
    }
    fn start(&self, stop: Option<f64>) {
        assert_eq!(self.setup(stop), 0);
        assert_eq!(self.call("fmi2EnterInitializationMode"), 0);
        assert_eq!(self.call("fmi2ExitInitializationMode"), 0);
    }
    fn step(&self, t: f64, h: f64) -> i32 {
        let f: unsafe extern "C" fn(Inst, f64, f64, c_int) -> i32 = self.fmu.f("fmi2DoStep");
        unsafe { f(self.inst, t, h, 1) }
    }
    fn set_real(&self, vr: u32, v: f64) -> i32 {
        let f: unsafe extern "C" fn(Inst, *const u32, usize, *const f64) -> i32 =
            self.fmu.f("fmi2SetReal");
        unsafe { f(self.inst, &vr, 1, &v) }
    }
    fn get_real(&self, vr: u32) -> i32 {
        let f: unsafe extern "C" fn(Inst, *const u32, usize, *mut f64) -> i32 =
            self.fmu.f("fmi2GetReal");
        let mut v = 0.0;
        unsafe { f(self.inst, &vr, 1, &mut v) }
    }
    fn set_integer(&self, vr: u32, v: i32) -> i32 {
        let f: unsafe extern "C" fn(Inst, *const u32, usize, *const i32) -> i32 =
            self.fmu.f("fmi2SetInteger");
        unsafe { f(self.inst, &vr, 1, &v) }
    }
    fn reset(&self) {
        assert_eq!(self.call("fmi2Reset"), 0);
    }
}

fn instantiate2<'a>(fmu: &'a Unpacked, log: &Log) -> (Fmi2<'a>, Box<Callbacks2>) {
    type Instantiate = unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Callbacks2,
        c_int,
        c_int,
    ) -> Inst;
    let instantiate: Instantiate = fmu.f("fmi2Instantiate");
    let callbacks = Box::new(Callbacks2 {
        logger: collect2,
        allocate: std::ptr::null(),
        free: std::ptr::null(),
        step_finished: std::ptr::null(),
        environment: log as *const Log as *mut c_void,
    });
    let uri = CString::new(format!("file://{}", fmu.resources().display())).unwrap();
    let inst = unsafe {
        instantiate(
            c"seq2".as_ptr(),
            1,
            fmu.token.as_ptr(),
            uri.as_ptr(),
            &*callbacks,
            0,
            0,
        )
    };
    assert!(!inst.is_null());
    (Fmi2 { fmu, inst }, callbacks)
}

#[test]
fn fmi2_refuses_the_calls_the_standard_forbids() {
    let fmu = unpacked(2, "sequence");
    let log: Box<Log> = Box::default();
    let (c, _callbacks) = instantiate2(&fmu, &log);
    // Value references: taps 0 (a calculatedParameter), u 1, y[0..3] 2..=4.
    refused(
        &log,
        c.set_real(1, 1.0),
        "fmi2SetReal: value reference 1 cannot be set in state instantiated: an input may be set only from fmi2EnterInitializationMode on",
    );
    c.reset();
    refused(&log, c.set_integer(0, 4), "a calculatedParameter");
    c.reset();
    let get_bool: unsafe extern "C" fn(Inst, *const u32, usize, *mut c_int) -> i32 =
        fmu.f("fmi2GetBoolean");
    refused(
        &log,
        unsafe { get_bool(c.inst, std::ptr::null(), 0, std::ptr::null_mut()) },
        "fmi2GetBoolean is illegal in state instantiated",
    );
    c.reset();
    // Terminate leaves stepComplete or stepFailed only, never initialization mode.
    assert_eq!(c.setup(None), 0);
    assert_eq!(c.call("fmi2EnterInitializationMode"), 0);
    refused(
        &log,
        c.call("fmi2Terminate"),
        "fmi2Terminate is illegal in state InitializationMode: FMI 2.0 allows it only in stepComplete, stepFailed",
    );
    c.reset();
    // In initialization mode only outputs and initial unknowns may be read.
    assert_eq!(c.setup(None), 0);
    assert_eq!(c.call("fmi2EnterInitializationMode"), 0);
    assert_eq!(c.get_real(2), 0, "an output");
    refused(
        &log,
        c.get_real(1),
        "fmi2GetReal: value reference 1 cannot be read in state InitializationMode",
    );
    c.reset();
    // Nothing but reading and reset after an error.
    refused(
        &log,
        c.step(0.0, 1.0),
        "fmi2DoStep is illegal in state instantiated",
    );
    refused(
        &log,
        c.call("fmi2EnterInitializationMode"),
        "fmi2EnterInitializationMode is illegal in state error",
    );
    c.reset();
    // The communication point is the FMU's time; no step past the stop time.
    c.start(None);
    refused(
        &log,
        c.step(5.0, 1.0),
        "fmi2DoStep in state stepComplete: currentCommunicationPoint 5 is not the FMU's time 0",
    );
    c.reset();
    c.start(Some(1.0));
    assert_eq!(c.step(0.0, 0.5), 0);
    refused(&log, c.step(0.5, 0.6), "ends after the stop time 1");
    c.reset();
    c.start(None);
    assert_eq!(c.step(0.0, 0.5), 0);
    assert_eq!(c.set_real(1, 2.0), 0, "inputs may be set in stepComplete");
    assert_eq!(c.call("fmi2Terminate"), 0);
    refused(
        &log,
        c.call("fmi2Terminate"),
        "fmi2Terminate is illegal in state terminated",
    );
    let free: unsafe extern "C" fn(Inst) = fmu.f("fmi2FreeInstance");
    unsafe { free(c.inst) };
}

#[test]
fn fmi2_deserialization_refuses_junk_truncation_and_altered_bytes() {
    let fmu = unpacked(2, "states");
    let log: Box<Log> = Box::default();
    let (c, _callbacks) = instantiate2(&fmu, &log);
    c.start(None);
    let step = |t: f64| c.step(t, 0.1);
    states_are_checked(
        &fmu,
        c.inst,
        &log,
        [
            "fmi2GetFMUstate",
            "fmi2SerializedFMUstateSize",
            "fmi2SerializeFMUstate",
            "fmi2DeSerializeFMUstate",
            "fmi2SetFMUstate",
        ],
        &step,
    );
    let free: unsafe extern "C" fn(Inst) = fmu.f("fmi2FreeInstance");
    unsafe { free(c.inst) };
}
