//! Checks of how a component behaves when something goes wrong inside it:
//! outputs must stay finite on a plausible drive, FATAL must be final, and
//! no call may leave the floating-point control state changed.

use super::child::mark;
use super::drive::{failed, initialize, instantiate, step, time, Io, H, SEED, STEPS};
use super::{fpu, CheckResult};
use crate::plugin::{CallError, Instance};
use physrc_abi::{Causality, Status, VarType};

/// Every f64 output stays finite through the standard run; a DISCARD
/// (the plugin noticing its own divergence) fails too.
pub fn finite_outputs(component: &crate::plugin::Component) -> CheckResult {
    let io = Io::of(component.desc());
    let mut inst = instantiate(component, "check")?;
    initialize(&mut inst)?;
    if let Some(bad) = io.non_finite(&io.read_outputs(&mut inst)?) {
        return Err(format!("{bad} after exit_initialization"));
    }
    for k in 0..STEPS {
        io.set_inputs(&mut inst, SEED, k)?;
        step(&mut inst, k)?;
        if let Some(bad) = io.non_finite(&io.read_outputs(&mut inst)?) {
            return Err(format!("{bad} after do_step at t = {}", time(k)));
        }
    }
    Ok(format!("{STEPS} steps of h = {H}"))
}

/// When a call returns FATAL (for a Rust plugin: a caught panic), it says
/// why, and every later call on the instance returns FATAL or ERROR
/// instead of running on a broken instance.
pub fn fatal_is_final(component: &crate::plugin::Component) -> CheckResult {
    let io = Io::of(component.desc());
    let mut inst = instantiate(component, "check")?;
    let Some((what, e)) = first_fatal(&io, &mut inst) else {
        return Ok("no call returned FATAL in the standard run".into());
    };
    if e.message.trim().is_empty() {
        return Err(format!("{what} returned FATAL without a reason"));
    }
    let input = component
        .desc()
        .with_causality(Causality::Input)
        .find(|v| v.var_type == VarType::F64)
        .cloned();
    let output = io.outputs.first().cloned();
    type Probe<'a> = (
        &'a str,
        Box<dyn Fn(&mut Instance) -> Result<Status, CallError>>,
    );
    let mut probes: Vec<Probe> = vec![
        ("do_step", Box::new(|i| i.do_step(1.0, H))),
        (
            "enter_initialization",
            Box::new(|i| i.enter_initialization(0.0)),
        ),
        ("exit_initialization", Box::new(|i| i.exit_initialization())),
        ("terminate", Box::new(|i| i.terminate())),
        ("reset", Box::new(|i| i.reset())),
    ];
    if let Some(v) = input {
        probes.push((
            "set_f64 of an input",
            Box::new(move |i| i.set_f64(&[v.value_ref], &vec![0.5; v.length])),
        ));
    }
    if let Some(port) = output {
        probes.push((
            "reading an output",
            Box::new(move |i| match port.var_type {
                VarType::F64 => i.get_f64(&[port.value_ref], &mut vec![0.0; port.len]),
                VarType::I64 => i.get_i64(&[port.value_ref], &mut vec![0; port.len]),
            }),
        ));
    }
    // Twice: a plugin that recovers on reset would pass the first round.
    for round in 0..2 {
        for (call, probe) in &probes {
            mark(&format!("{call} after FATAL"));
            match probe(&mut inst) {
                Err(e) if matches!(e.status, Status::Fatal | Status::Error) => {}
                Err(e) => {
                    return Err(format!(
                        "after {what} returned FATAL, {call} returned {} (expected FATAL or ERROR)",
                        e.status
                    ))
                }
                Ok(status) => {
                    let again = if round > 0 { " (after a reset)" } else { "" };
                    return Err(format!(
                        "after {what} returned FATAL, {call}{again} returned {status} (expected FATAL or ERROR)"
                    ));
                }
            }
        }
    }
    mark("free_instance after FATAL");
    drop(inst);
    Ok(format!(
        "{what} returned FATAL ({}); every later call returned FATAL or ERROR",
        e.message
    ))
}

/// Drive the standard run until a call returns FATAL; None if none does.
/// Any other failure ends the search quietly: other checks report it.
fn first_fatal(io: &Io, inst: &mut Instance) -> Option<(String, CallError)> {
    /// Err(Some(..)) stops at a FATAL, Err(None) at any other failure.
    type Stop = Option<(String, CallError)>;
    fn seen(what: String, r: Result<Status, CallError>) -> Result<(), Stop> {
        match r {
            Ok(_) => Ok(()),
            Err(e) if e.status == Status::Fatal => Err(Some((what, e))),
            Err(_) => Err(None),
        }
    }
    fn drive(io: &Io, inst: &mut Instance) -> Result<(), Stop> {
        mark("enter_initialization");
        seen(
            "enter_initialization".into(),
            inst.enter_initialization(0.0),
        )?;
        mark("exit_initialization");
        seen("exit_initialization".into(), inst.exit_initialization())?;
        for k in 0..STEPS {
            for (port, values) in io.inputs.iter().zip(io.values_at(SEED, k)) {
                let what = format!("set_f64 of input '{}'", port.name);
                seen(what, inst.set_f64(&[port.value_ref], &values))?;
            }
            let what = format!("do_step at t = {}", time(k));
            mark(&what);
            seen(what, inst.do_step(time(k), H))?;
            for port in &io.outputs {
                let r = match port.var_type {
                    VarType::F64 => inst.get_f64(&[port.value_ref], &mut vec![0.0; port.len]),
                    VarType::I64 => inst.get_i64(&[port.value_ref], &mut vec![0; port.len]),
                };
                seen(format!("reading output '{}'", port.name), r)?;
            }
        }
        Ok(())
    }
    drive(io, inst).err().flatten()
}

/// No call changes the floating-point control state.
pub fn fp_control(component: &crate::plugin::Component) -> CheckResult {
    let Some(before) = fpu::control() else {
        return Ok(format!(
            "not checked on this architecture ({})",
            std::env::consts::ARCH
        ));
    };
    let unchanged = |after: &str| match fpu::control() {
        Some(now) if now != before => Err(format!(
            "{after} changed the floating-point control state: {}",
            fpu::describe(before, now)
        )),
        _ => Ok(()),
    };
    let io = Io::of(component.desc());
    let mut inst = instantiate(component, "check")?;
    unchanged("instantiate")?;
    mark("enter_initialization");
    inst.enter_initialization(0.0)
        .map_err(|e| failed("enter_initialization", &e))?;
    unchanged("enter_initialization")?;
    mark("exit_initialization");
    inst.exit_initialization()
        .map_err(|e| failed("exit_initialization", &e))?;
    unchanged("exit_initialization")?;
    for k in 0..STEPS {
        io.set_inputs(&mut inst, SEED, k)?;
        unchanged("set_f64 of the inputs")?;
        step(&mut inst, k)?;
        unchanged(&format!("do_step at t = {}", time(k)))?;
        io.read_outputs(&mut inst)?;
        unchanged("reading the outputs")?;
    }
    if component.desc().supports_state() {
        mark("get_state");
        let state = inst.get_state().map_err(|e| failed("get_state", &e))?;
        unchanged("get_state")?;
        mark("set_state");
        inst.set_state(&state)
            .map_err(|e| failed("set_state", &e))?;
        unchanged("set_state")?;
    }
    mark("terminate");
    inst.terminate().map_err(|e| failed("terminate", &e))?;
    unchanged("terminate")?;
    mark("reset");
    inst.reset().map_err(|e| failed("reset", &e))?;
    unchanged("reset")?;
    mark("free_instance");
    drop(inst);
    unchanged("free_instance")?;
    Ok(String::new())
}
