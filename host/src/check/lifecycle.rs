//! Checks of the instance lifecycle: start values, the legal call sequence,
//! many instances freed in any order and state, and illegal sequences that
//! must be rejected without changing the instance.

use super::calls::{at_start, perturbed, read, rejected, write, Problems};
use super::child::mark;
use super::drive::{failed, fresh_run, initialize, instantiate, run, step, Io, H, SEED};
use super::CheckResult;
use crate::plugin::{Component, Instance, VarDesc};
use physrc_abi::{ffi, Causality};
use std::ffi::c_char;

fn of(component: &Component, causality: Causality) -> Vec<&VarDesc> {
    component.desc().with_causality(causality).collect()
}

/// A fresh instance reads every start value; outputs keep them through
/// initialization.
pub fn start_values(component: &Component) -> CheckResult {
    let all: Vec<&VarDesc> = component.desc().variables.iter().collect();
    let mut inst = instantiate(component, "check")?;
    at_start(&mut inst, &all, "after instantiate")?;
    mark("enter_initialization");
    inst.enter_initialization(0.0)
        .map_err(|e| failed("enter_initialization", &e))?;
    // An FMU calculates outputs without a declared start during
    // initialization (FMI allows it); only declared starts must hold there.
    let calculated = if crate::fmi::is_fmu(component.library().path()) {
        crate::fmi::import_notes(component.library().path())?.calculated
    } else {
        Vec::new()
    };
    let outputs = of(component, Causality::Output);
    let (kept, free): (Vec<&VarDesc>, Vec<&VarDesc>) = outputs
        .into_iter()
        .partition(|v| !calculated.contains(&v.name));
    at_start(&mut inst, &kept, "in INITIALIZATION")?;
    if free.is_empty() {
        Ok(format!("{} variables", all.len()))
    } else {
        let names: Vec<&str> = free.iter().map(|v| v.name.as_str()).collect();
        Ok(format!(
            "{} variables; outputs the FMU calculates during initialization not compared there: {}",
            all.len(),
            names.join(", ")
        ))
    }
}

/// The legal sequence works: parameters and inputs settable where the
/// header allows, every variable readable, terminate and reset from the
/// states that allow them.
pub fn lifecycle(component: &Component) -> CheckResult {
    let desc = component.desc();
    let io = Io::of(desc);
    let params = of(component, Causality::Parameter);
    let inputs = of(component, Causality::Input);
    let ok = |what: String, r: Result<physrc_abi::Status, crate::plugin::CallError>| {
        r.map(|_| ()).map_err(|e| failed(&what, &e))
    };

    let mut inst = instantiate(component, "check")?;
    for p in &params {
        mark(&format!("setting parameter '{}' in INSTANTIATED", p.name));
        ok(
            format!(
                "setting parameter '{}' to its start value in INSTANTIATED",
                p.name
            ),
            write(&mut inst, p, &p.start),
        )?;
    }
    mark("enter_initialization");
    ok(
        "enter_initialization".into(),
        inst.enter_initialization(0.0),
    )?;
    // Structural parameters (ABI 1.1) are settable only before this state.
    for v in params.iter().chain(&inputs).filter(|v| v.range.is_none()) {
        mark(&format!("setting '{}' in INITIALIZATION", v.name));
        ok(
            format!(
                "setting {} '{}' to its start value in INITIALIZATION",
                v.causality, v.name
            ),
            write(&mut inst, v, &v.start),
        )?;
    }
    mark("exit_initialization");
    ok("exit_initialization".into(), inst.exit_initialization())?;
    for v in &desc.variables {
        mark(&format!("reading '{}' in STEP", v.name));
        read(&mut inst, v).map_err(|e| failed(&format!("reading '{}' in STEP", v.name), &e))?;
    }
    run(&io, &mut inst, SEED, 0..3)?;
    let before = io.read_outputs(&mut inst)?;
    mark("terminate");
    ok("terminate from STEP".into(), inst.terminate())?;
    let after = io.read_outputs(&mut inst)?;
    if let Some(d) = io.difference(&[before], &[after], 3) {
        return Err(format!("terminate changed the outputs: {d}"));
    }
    mark("reset");
    ok("reset from TERMINATED".into(), inst.reset())?;
    initialize(&mut inst)?;
    run(&io, &mut inst, SEED, 0..3)?;
    mark("reset");
    ok("reset from STEP".into(), inst.reset())?;
    mark("enter_initialization");
    ok(
        "enter_initialization after reset".into(),
        inst.enter_initialization(0.0),
    )?;
    mark("terminate");
    ok("terminate from INITIALIZATION".into(), inst.terminate())?;
    mark("free_instance");
    drop(inst);
    Ok(String::new())
}

/// Many instances at once, freed in an order unrelated to creation, and
/// freed from every lifecycle state; free_instance(NULL) is a no-op; an
/// instance whose host has no log callback still reports errors safely.
pub fn instances(component: &Component) -> CheckResult {
    const MANY: usize = 200;
    let io = Io::of(component.desc());
    mark(&format!("instantiating {MANY} instances"));
    let mut live: Vec<Option<Instance>> = Vec::with_capacity(MANY);
    for i in 0..MANY {
        let inst = Instance::new(component, &format!("check-{i}"))
            .map_err(|e| failed(&format!("instantiate (instance {} of {MANY})", i + 1), &e))?;
        live.push(Some(inst));
    }
    // Even indices from the back, then odd ones from the front.
    mark(&format!("freeing {MANY} instances in mixed order"));
    let order = (0..MANY)
        .rev()
        .filter(|i| i % 2 == 0)
        .chain((0..MANY).filter(|i| i % 2 == 1));
    for i in order {
        live[i].take();
    }

    // Two instances in each of the four states, freed interleaved.
    let mut staged: Vec<Option<Instance>> = Vec::new();
    for round in 0..2 {
        for state in 0..4 {
            let mut inst = instantiate(component, &format!("staged-{round}-{state}"))?;
            if state >= 1 {
                mark("enter_initialization");
                inst.enter_initialization(0.0)
                    .map_err(|e| failed("enter_initialization", &e))?;
            }
            if state >= 2 {
                mark("exit_initialization");
                inst.exit_initialization()
                    .map_err(|e| failed("exit_initialization", &e))?;
                io.set_inputs(&mut inst, SEED, 0)?;
                step(&mut inst, 0)?;
            }
            if state == 3 {
                mark("terminate");
                inst.terminate().map_err(|e| failed("terminate", &e))?;
            }
            staged.push(Some(inst));
        }
    }
    mark("freeing instances in every lifecycle state");
    for i in [3, 0, 6, 2, 5, 1, 7, 4] {
        staged[i].take();
    }

    let raw = component.raw();
    mark("free_instance(NULL)");
    // SAFETY: the header makes NULL a no-op.
    unsafe { raw.free_instance.expect("checked at load")(std::ptr::null_mut()) };

    mark("instantiate with a host that has no log callback");
    let host = ffi::physrc_host_t {
        struct_size: size_of::<ffi::physrc_host_t>() as u32,
        host_data: std::ptr::null_mut(),
        log: None,
    };
    let name = c"check-nolog";
    // SAFETY: valid arguments; the plugin copies them.
    let inst = unsafe {
        raw.instantiate.expect("checked at load")(component.raw_ptr(), &host, name.as_ptr())
    };
    if inst.is_null() {
        return Err("instantiate with a host whose log callback is NULL returned NULL".into());
    }
    mark("do_step in INSTANTIATED on an instance without log callback");
    // SAFETY: `inst` is a live instance of this component, freed below.
    let status = unsafe { raw.do_step.expect("checked at load")(inst, 0.0, H) };
    let message = unsafe { c_string(raw.last_error.expect("checked at load")(inst)) };
    unsafe { raw.free_instance.expect("checked at load")(inst) };
    if status != ffi::PHYSRC_ERROR {
        return Err(format!(
            "do_step in INSTANTIATED on an instance without log callback returned {}, expected ERROR",
            physrc_abi::Status::from_code(status)
        ));
    }
    match message {
        None => Err("last_error returned NULL (it must never be NULL)".into()),
        Some(m) if m.trim().is_empty() => Err(
            "with no log callback, a rejected call left last_error empty: the reason is lost"
                .into(),
        ),
        Some(_) => Ok(format!(
            "{MANY} at once; 8 freed from every state; NULL host log"
        )),
    }
}

/// # Safety
/// `p` is NULL or a NUL-terminated string valid for the call.
unsafe fn c_string(p: *const c_char) -> Option<String> {
    (!p.is_null()).then(|| std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned())
}

/// Calls out of sequence return ERROR with a reason and change nothing:
/// the run that continues afterwards matches an undisturbed one.
pub fn call_sequence(component: &Component) -> CheckResult {
    let desc = component.desc();
    let io = Io::of(desc);
    let reference = if desc.deterministic() {
        Some(fresh_run(component, &io, SEED, 20)?)
    } else {
        None
    };
    let params = of(component, Causality::Parameter);
    let unsettable: Vec<&VarDesc> = desc
        .variables
        .iter()
        .filter(|v| matches!(v.causality, Causality::Output | Causality::Local))
        .collect();
    let state = desc.supports_state();
    let mut p = Problems::default();
    let mut inst = instantiate(component, "check")?;

    // INSTANTIATED
    p.note(rejected(
        &mut inst,
        "do_step before exit_initialization (state INSTANTIATED)",
        |i| i.do_step(0.0, H),
    ));
    p.note(rejected(
        &mut inst,
        "exit_initialization before enter_initialization",
        |i| i.exit_initialization(),
    ));
    p.note(rejected(
        &mut inst,
        "terminate in state INSTANTIATED",
        |i| i.terminate(),
    ));
    if state {
        p.note(rejected(
            &mut inst,
            "get_state in state INSTANTIATED",
            |i| i.get_state(),
        ));
    }
    for v in &unsettable {
        let what = format!("setting {} '{}' (state INSTANTIATED)", v.causality, v.name);
        p.note(rejected(&mut inst, &what, |i| {
            write(i, v, &perturbed(&v.start))
        }));
    }

    // INITIALIZATION
    mark("enter_initialization");
    inst.enter_initialization(0.0)
        .map_err(|e| failed("enter_initialization", &e))?;
    p.note(rejected(&mut inst, "enter_initialization twice", |i| {
        i.enter_initialization(0.0)
    }));
    p.note(rejected(
        &mut inst,
        "do_step before exit_initialization (state INITIALIZATION)",
        |i| i.do_step(0.0, H),
    ));
    mark("exit_initialization");
    inst.exit_initialization()
        .map_err(|e| failed("exit_initialization", &e))?;

    // STEP
    let mut rows = vec![io.read_outputs(&mut inst)?];
    rows.extend(run(&io, &mut inst, SEED, 0..10)?);
    p.note(rejected(
        &mut inst,
        "enter_initialization in state STEP",
        |i| i.enter_initialization(0.0),
    ));
    p.note(rejected(
        &mut inst,
        "exit_initialization in state STEP",
        |i| i.exit_initialization(),
    ));
    for v in params.iter().chain(&unsettable) {
        let what = format!("setting {} '{}' in state STEP", v.causality, v.name);
        let before =
            read(&mut inst, v).map_err(|e| failed(&format!("reading '{}'", v.name), &e))?;
        let verdict = rejected(&mut inst, &what, |i| write(i, v, &perturbed(&before)));
        let after = read(&mut inst, v).map_err(|e| failed(&format!("reading '{}'", v.name), &e))?;
        if let Some(d) = super::calls::differs(v, &after, &before) {
            p.push(super::calls::took_effect(&what, &verdict, &d));
        }
        p.note(verdict);
    }
    rows.extend(run(&io, &mut inst, SEED, 10..20)?);
    if let Some(reference) = &reference {
        if let Some(d) = io.difference(&rows, reference, 0) {
            p.push(format!(
                "after the rejected calls the run differs from an undisturbed one: {d}"
            ));
        }
    }

    // TERMINATED
    mark("terminate");
    inst.terminate().map_err(|e| failed("terminate", &e))?;
    p.note(rejected(&mut inst, "do_step after terminate", |i| {
        i.do_step(0.2, H)
    }));
    p.note(rejected(
        &mut inst,
        "enter_initialization after terminate",
        |i| i.enter_initialization(0.0),
    ));
    if let Some(input) = desc.with_causality(Causality::Input).next() {
        let what = format!("setting input '{}' after terminate", input.name);
        p.note(rejected(&mut inst, &what, |i| {
            write(i, input, &input.start)
        }));
    }
    p.finish(|n| format!("{n} illegal calls rejected"))
}
