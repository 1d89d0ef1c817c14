//! Checks that runs are reproducible bit for bit: after reset, beside
//! another instance, on two threads at once, and across a state snapshot.
//! Only components that advertise the deterministic capability are held
//! to the comparisons; for others the calls themselves are still checked.

use super::calls::{at_start, rejected};
use super::child::mark;
use super::drive::{failed, fresh_run, initialize, instantiate, run, Io, Row, SEED, STEPS};
use super::CheckResult;
use crate::plugin::{Component, VarDesc};
use std::sync::Barrier;

const NOT_DETERMINISTIC: &str =
    "outputs not compared: the component does not advertise the deterministic capability";

/// `reset` from every state returns OK and restores every start value; a
/// re-run after it reproduces the first run.
pub fn reset(component: &Component) -> CheckResult {
    let desc = component.desc();
    let io = Io::of(desc);
    let all: Vec<&VarDesc> = desc.variables.iter().collect();
    let reset = |inst: &mut crate::plugin::Instance, from: &str| {
        mark(&format!("reset from {from}"));
        inst.reset()
            .map(|_| ())
            .map_err(|e| failed(&format!("reset from {from}"), &e))
    };
    let mut inst = instantiate(component, "check")?;
    reset(&mut inst, "INSTANTIATED")?;
    mark("enter_initialization");
    inst.enter_initialization(0.0)
        .map_err(|e| failed("enter_initialization", &e))?;
    reset(&mut inst, "INITIALIZATION")?;

    initialize(&mut inst)?;
    let mut first = vec![io.read_outputs(&mut inst)?];
    first.extend(run(&io, &mut inst, SEED, 0..STEPS)?);
    reset(&mut inst, "STEP")?;
    at_start(&mut inst, &all, "after reset from STEP")?;

    initialize(&mut inst)?;
    let mut second = vec![io.read_outputs(&mut inst)?];
    second.extend(run(&io, &mut inst, SEED, 0..STEPS)?);
    mark("terminate");
    inst.terminate().map_err(|e| failed("terminate", &e))?;
    reset(&mut inst, "TERMINATED")?;

    if !desc.deterministic() {
        return Ok(NOT_DETERMINISTIC.into());
    }
    match io.difference(&second, &first, 0) {
        Some(d) => Err(format!("the run after reset differs from the first: {d}")),
        None => Ok(format!("{STEPS} steps reproduced")),
    }
}

/// Two instances stepped alternately, with different inputs, each match
/// an instance run alone: no state is shared between instances.
pub fn isolation(component: &Component) -> CheckResult {
    let desc = component.desc();
    if !desc.deterministic() {
        return Ok(NOT_DETERMINISTIC.into());
    }
    let io = Io::of(desc);
    let seeds = [SEED + 1, SEED + 2];
    let alone: Vec<Vec<Row>> = seeds
        .iter()
        .map(|&s| fresh_run(component, &io, s, STEPS))
        .collect::<Result<_, _>>()?;

    let mut a = instantiate(component, "check-a")?;
    let mut b = instantiate(component, "check-b")?;
    initialize(&mut a)?;
    initialize(&mut b)?;
    let mut rows = [
        vec![io.read_outputs(&mut a)?],
        vec![io.read_outputs(&mut b)?],
    ];
    for k in 0..STEPS {
        io.set_inputs(&mut a, seeds[0], k)?;
        io.set_inputs(&mut b, seeds[1], k)?;
        super::drive::step(&mut a, k)?;
        super::drive::step(&mut b, k)?;
        rows[1].push(io.read_outputs(&mut b)?);
        rows[0].push(io.read_outputs(&mut a)?);
    }
    for (which, (together, alone)) in ["first", "second"].iter().zip(rows.iter().zip(&alone)) {
        if let Some(d) = io.difference(together, alone, 0) {
            return Err(format!(
                "the {which} of two interleaved instances differs from an instance run alone: {d} (hidden shared state?)"
            ));
        }
    }
    Ok(format!("{STEPS} interleaved steps"))
}

/// Two instances stepped on two threads at once match the same runs made
/// one after the other.
pub fn threads(component: &Component) -> CheckResult {
    let desc = component.desc();
    if !desc.deterministic() {
        return Ok(NOT_DETERMINISTIC.into());
    }
    let io = Io::of(desc);
    let seeds = [SEED + 3, SEED + 4];
    let sequential: Vec<Vec<Row>> = seeds
        .iter()
        .map(|&s| fresh_run(component, &io, s, STEPS))
        .collect::<Result<_, _>>()?;

    // Step in lockstep so the two threads really are inside the plugin together.
    let barrier = Barrier::new(2);
    let parallel: Vec<Result<Vec<Row>, String>> = std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .iter()
            .map(|&seed| {
                let (io, barrier) = (&io, &barrier);
                scope.spawn(move || {
                    let mut outcome =
                        instantiate(component, "check-thread").and_then(|mut inst| {
                            initialize(&mut inst)?;
                            let row = io.read_outputs(&mut inst)?;
                            Ok((inst, vec![row]))
                        });
                    // Both threads pass every barrier, even after a failure.
                    for k in 0..STEPS {
                        barrier.wait();
                        let stepped = match &mut outcome {
                            Ok((inst, rows)) => {
                                run(io, inst, seed, k..k + 1).map(|r| rows.extend(r))
                            }
                            Err(_) => Ok(()),
                        };
                        if let Err(e) = stepped {
                            outcome = Err(e);
                        }
                    }
                    outcome.map(|(_, rows)| rows)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("a check thread panicked".into()))
            })
            .collect()
    });
    for (which, (parallel, sequential)) in ["first", "second"]
        .iter()
        .zip(parallel.into_iter().zip(&sequential))
    {
        let parallel = parallel?;
        if let Some(d) = io.difference(&parallel, sequential, 0) {
            return Err(format!(
                "the {which} of two instances on two threads differs from the same run made alone: {d}"
            ));
        }
    }
    Ok(format!("2 threads × {STEPS} steps"))
}

/// Snapshot, run on, restore, run again: identical; the snapshot restored
/// into a second, fresh instance continues identically too.
pub fn state(component: &Component) -> CheckResult {
    let desc = component.desc();
    if !desc.supports_state() {
        return super::not_applicable("state snapshots are not advertised");
    }
    const AT: usize = 20;
    const ON: usize = 20;
    let io = Io::of(desc);
    let mut a = instantiate(component, "check-a")?;
    initialize(&mut a)?;
    run(&io, &mut a, SEED, 0..AT)?;
    mark("get_state");
    let snapshot = a.get_state().map_err(|e| failed("get_state", &e))?;
    let at_snapshot = io.read_outputs(&mut a)?;
    let first = run(&io, &mut a, SEED, AT..AT + ON)?;

    mark("set_state (same instance)");
    a.set_state(&snapshot)
        .map_err(|e| failed("set_state on the same instance", &e))?;
    let restored = io.read_outputs(&mut a)?;
    let again = run(&io, &mut a, SEED, AT..AT + ON)?;

    let mut b = instantiate(component, "check-b")?;
    initialize(&mut b)?;
    mark("set_state (fresh instance)");
    b.set_state(&snapshot)
        .map_err(|e| failed("set_state on a fresh instance", &e))?;
    let restored_b = io.read_outputs(&mut b)?;
    let continued_b = run(&io, &mut b, SEED, AT..AT + ON)?;
    if !snapshot.is_empty() {
        let what = format!(
            "set_state with a truncated snapshot ({} of {} bytes)",
            snapshot.len() - 1,
            snapshot.len()
        );
        rejected(&mut b, &what, |i| {
            i.set_state(&snapshot[..snapshot.len() - 1])
        })?;
    }

    if !desc.deterministic() {
        return Ok(format!(
            "snapshot of {} bytes; {NOT_DETERMINISTIC}",
            snapshot.len()
        ));
    }
    let at_snapshot = std::slice::from_ref(&at_snapshot);
    let checks = [
        (
            "right after set_state",
            io.difference(&[restored], at_snapshot, AT),
        ),
        (
            "running on after set_state",
            io.difference(&again, &first, AT + 1),
        ),
        (
            "right after set_state on a fresh instance",
            io.difference(&[restored_b], at_snapshot, AT),
        ),
        (
            "running on after set_state on a fresh instance",
            io.difference(&continued_b, &first, AT + 1),
        ),
    ];
    for (when, d) in checks {
        if let Some(d) = d {
            return Err(format!(
                "{when}, the outputs differ from those at the snapshot: {d}"
            ));
        }
    }
    Ok(format!("snapshot of {} bytes", snapshot.len()))
}
