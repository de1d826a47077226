//! One FMU instance: the state machine's state, time, the model, and every operation of the
//! API as a safe method. Each method either succeeds or returns a [`Fail`] and leaves the
//! instance exactly as it was (validate everything first, then commit).

use serde::{Deserialize, Serialize};

use super::ffi::Status;
use super::logger::Logger;
use super::model::Model;
use super::states::State;
use super::table::{Column, Meta};
use crate::decl::{Value, Var};
use crate::num::Num;

/// Why a call was refused, with the status to return. The ABI wrapper logs it, prefixed by
/// the function name.
#[derive(Debug, Clone, PartialEq)]
pub struct Fail {
    pub status: Status,
    pub message: String,
}

impl Fail {
    pub fn error(message: impl Into<String>) -> Self {
        Fail {
            status: Status::Error,
            message: message.into(),
        }
    }
}

pub type Outcome = Result<Status, Fail>;

/// Everything an FMU state holds: restoring it restores the instance.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Core<M: Model> {
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub model: M,
}

impl<M: Model> Core<M> {
    pub fn fresh() -> Self {
        Core {
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            model: M::new(),
        }
    }

    /// Whether a restored core is one a run of this FMU can reach (contract §7.3): a live
    /// state, a consistent experiment, every parameter and input acceptable to fmi2SetReal /
    /// fmi2SetInteger, and what the model checks (valid parameters once initialised, a finite
    /// state). The error names what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        if self.state == State::Fatal {
            return Err("the FMU state is of an instance that failed fatally".into());
        }
        if !self.start_time.is_finite() {
            return Err(format!(
                "startTime = {} is not finite",
                Num(self.start_time)
            ));
        }
        if !(self.time.is_finite()
            && (self.time >= self.start_time || same_time(self.time, self.start_time)))
        {
            return Err(format!(
                "time = {} must be finite and ≥ startTime = {}",
                Num(self.time),
                Num(self.start_time)
            ));
        }
        if let Some(stop) = self.stop_time {
            if !(stop.is_finite() && stop >= self.start_time) {
                return Err(format!(
                    "stopTime = {} must be finite and ≥ startTime = {}",
                    Num(stop),
                    Num(self.start_time)
                ));
            }
        }
        if let Some(tol) = self.tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(format!("tolerance = {} must be finite and > 0", Num(tol)));
            }
        }
        let table = M::table();
        fn settable<M, T: Copy, V: Access<M, T>>(vars: &[V], m: &M) -> Result<(), String> {
            for v in vars.iter().filter(|v| v.settable()) {
                let value = v.get(m);
                if let Some(why) = v.reject(value) {
                    return Err(format!("{} refused: {why}", v.meta().name));
                }
            }
            Ok(())
        }
        settable(table.reals, &self.model)?;
        settable(table.integers, &self.model)?;
        let initialised = matches!(
            self.state,
            State::StepComplete | State::StepFailed | State::Terminated
        );
        self.model.check_restored(initialised)
    }
}

pub struct Instance<M: Model> {
    pub log: Logger,
    pub guid: &'static str,
    pub core: Core<M>,
    /// Inputs or state changed since the outputs were last computed.
    outputs_stale: bool,
}

/// Communication points are compared with this relative tolerance: masters pass t0 + n·h,
/// which differs from a sum of steps by rounding.
const TIME_TOLERANCE: f64 = 1e-9;

fn same_time(a: f64, b: f64) -> bool {
    // equal first: a master's t0 + n·h mostly is the FMU's t + h (62 of 6748 instructions
    // per system step spared, bench_native.py section 3)
    a == b || (a - b).abs() <= TIME_TOLERANCE * a.abs().max(b.abs()).max(1.0)
}

impl<M: Model> Instance<M> {
    pub fn new(log: Logger, guid: &'static str) -> Self {
        Instance {
            log,
            guid,
            core: Core::fresh(),
            outputs_stale: true,
        }
    }

    pub fn time(&self) -> f64 {
        self.core.time
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Outcome {
        if !start.is_finite() {
            return Err(Fail::error(format!("startTime = {start} is not finite")));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(Fail::error(format!(
                    "stopTime = {stop} must be finite and ≥ startTime = {start}"
                )));
            }
        }
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(Fail::error(format!(
                    "tolerance = {tol} must be finite and > 0"
                )));
            }
        }
        self.core.tolerance = tolerance;
        self.core.start_time = start;
        self.core.stop_time = stop;
        self.core.time = start;
        Ok(Status::Ok)
    }

    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.core.state = State::InitializationMode;
        self.outputs_stale = true;
        Ok(Status::Ok)
    }

    pub fn exit_initialization_mode(&mut self) -> Outcome {
        let mut model = self.core.model.clone();
        model
            .initialize(self.core.start_time)
            .map_err(Fail::error)?;
        self.core.model = model;
        self.core.state = State::StepComplete;
        self.outputs_stale = true;
        self.log.log(
            Status::Ok,
            &format!("initialised at t = {}", self.core.time),
        );
        Ok(Status::Ok)
    }

    pub fn terminate(&mut self) -> Outcome {
        self.core.state = State::Terminated;
        self.log
            .log(Status::Ok, &format!("terminated at t = {}", self.core.time));
        Ok(Status::Ok)
    }

    /// Back to the freshly instantiated state; the logger and its filter stay.
    pub fn reset(&mut self) -> Outcome {
        self.core = Core::fresh();
        self.outputs_stale = true;
        self.log.log(Status::Ok, "reset to the instantiated state");
        Ok(Status::Ok)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        if !(h.is_finite() && h > 0.0) {
            return Err(Fail::error(format!(
                "communicationStepSize = {} must be finite and > 0",
                Num(h)
            )));
        }
        if !(t.is_finite() && same_time(t, self.core.time)) {
            return Err(Fail::error(format!(
                "currentCommunicationPoint = {t} differs from the FMU's time {}",
                self.core.time
            )));
        }
        if let Some(stop) = self.core.stop_time {
            if t + h > stop && !same_time(t + h, stop) {
                return Err(Fail::error(format!(
                    "a step to t = {} goes beyond stopTime = {stop}",
                    t + h
                )));
            }
        }
        // The work of one call is bounded (contract §7.1): refused before any work.
        self.core.model.admit_step(t, h).map_err(Fail::error)?;
        if let Err(why) = self.core.model.do_step(self.core.time, h) {
            self.core.state = State::StepFailed;
            return Err(Fail {
                status: Status::Discard,
                message: format!(
                    "step from t = {t} by h = {} discarded: {why}; the FMU stays at t = {} (restore a saved FMU state or reset to go on)",
                    Num(h),
                    self.core.time
                ),
            });
        }
        // The master's grid, not a running sum of steps.
        self.core.time = t + h;
        // Model::do_step left the outputs of the new state, checked finite.
        self.outputs_stale = false;
        Ok(Status::Ok)
    }

    /// fmi2Terminated: true after a discarded step (FMI 2.0 §4.2.3), so masters stop.
    pub fn terminated_status(&self) -> bool {
        self.core.state == State::StepFailed
    }

    /// Recomputes stale outputs; refuses (contract §7.2) when one would not be finite, e.g.
    /// after inputs were set that overflow a feed-through output: no fmi2OK hands out ±∞.
    #[inline(never)]
    fn refresh_outputs(&mut self) -> Result<(), Fail> {
        if self.outputs_stale {
            let refused = |why: String| {
                Fail::error(format!(
                    "{why} at the current inputs and state: nothing was read (set other inputs, or restore a saved FMU state)"
                ))
            };
            if self.core.state == State::InitializationMode {
                // Outputs during initialisation follow the parameters set so far; invalid
                // parameters are reported by fmi2ExitInitializationMode, not here. On a copy,
                // so that a refusal changes nothing.
                let mut model = self.core.model.clone();
                let _ = model.initialize(self.core.start_time);
                model.update_outputs().map_err(refused)?;
                self.core.model = model;
            } else {
                self.core.model.update_outputs().map_err(refused)?;
            }
            self.outputs_stale = false;
        }
        Ok(())
    }

    /// Restores a saved core (fmi2SetFMUstate / fmi2DeSerializeFMUstate) if it is one a run
    /// can reach (contract §7.3); otherwise refuses, naming why, and changes nothing.
    pub fn restore(&mut self, core: Core<M>) -> Outcome {
        core.validate()
            .map_err(|why| Fail::error(format!("FMU state refused: {why}; nothing was changed")))?;
        self.core = core;
        self.outputs_stale = true;
        self.log.log(
            Status::Ok,
            &format!("FMU state restored at t = {}", self.core.time),
        );
        Ok(Status::Ok)
    }
}

/// Get and set, generic over the variable type: one implementation of the checks for
/// Reals, Integers and Booleans.
pub trait Access<M, T: Copy> {
    const TYPE_NAME: &'static str;
    fn meta(&self) -> &Meta;
    fn get(&self, m: &M) -> T;
    /// Parameters and inputs; [`Access::set`] is for these only.
    fn settable(&self) -> bool;
    fn set(&self, m: &mut M, v: T);
    /// Whether `value` is acceptable for this variable: the fast path of fmi2Set*, a few
    /// comparisons; [`Access::reject`] says why not.
    fn admits(&self, value: T) -> bool;
    /// Why `value` is refused for this variable, if it is (`None` exactly when admitted).
    fn reject(&self, value: T) -> Option<String>;
}

/// The refusal of an unknown value reference.
#[cold]
fn unknown(vr: u32, type_name: &str) -> Fail {
    Fail::error(format!(
        "unknown value reference {vr} for a variable of type {type_name}"
    ))
}

impl<M: Model> Instance<M> {
    /// Reads `vrs` into `out`, converting each value with `to_c`; refuses an unknown value
    /// reference and leaves the instance unchanged (contract §2). With the outputs current
    /// (after fmi2DoStep) it reads in one pass, so `out` may then hold the values before the
    /// unknown reference: FMI 2.0 leaves the values undefined after fmi2Error.
    #[inline(always)]
    pub fn get<T: Copy, C, V: Access<M, T>>(
        &mut self,
        col: Column<'_, V>,
        vrs: &[u32],
        out: &mut [C],
        to_c: impl Fn(T) -> C,
    ) -> Outcome {
        if self.outputs_stale {
            // Refreshing changes the instance (in Initialization Mode even its state): only
            // for a call that will succeed.
            if let Some(&vr) = vrs.iter().find(|&&vr| col.get(vr).is_none()) {
                return Err(unknown(vr, V::TYPE_NAME));
            }
            self.refresh_outputs()?;
        }
        for (o, &vr) in out.iter_mut().zip(vrs) {
            let Some(var) = col.get(vr) else {
                return Err(unknown(vr, V::TYPE_NAME));
            };
            *o = to_c(var.get(&self.core.model));
        }
        Ok(Status::Ok)
    }

    /// Sets `vrs` to `values` (converted with `from_c`, which refuses C values that are no
    /// value of the type, e.g. an fmi2Boolean of 2) only if every one of them is acceptable:
    /// known, settable in this state, a value of its type, finite and within min/max.
    #[inline(always)]
    pub fn set<T: Copy, C: Copy, V: Access<M, T>>(
        &mut self,
        col: Column<'_, V>,
        vrs: &[u32],
        values: &[C],
        from_c: impl Fn(C) -> Result<T, String>,
    ) -> Outcome {
        let state = self.core.state;
        // All or nothing: every value is checked before the first is written.
        for (&vr, &value) in vrs.iter().zip(values) {
            let acceptable = col.get(vr).is_some_and(|var| {
                var.meta().kind.settable_in(state)
                    && from_c(value).is_ok_and(|value| var.admits(value))
            });
            if !acceptable {
                return Err(refusal(col, state, vr, value, &from_c));
            }
        }
        write(&mut self.core.model, col, vrs, values, from_c);
        self.outputs_stale = true;
        Ok(Status::Ok)
    }
}

/// The second pass of fmi2Set*: every value checked, write them.
#[inline(always)]
fn write<M, T: Copy, C: Copy, V: Access<M, T>>(
    model: &mut M,
    col: Column<'_, V>,
    vrs: &[u32],
    values: &[C],
    from_c: impl Fn(C) -> Result<T, String>,
) {
    for (&vr, &value) in vrs.iter().zip(values) {
        if let (Some(var), Ok(value)) = (col.get(vr), from_c(value)) {
            var.set(model, value);
        }
    }
}

/// Why fmi2Set* refuses `value` for `vr` (the fast path found it unacceptable).
#[cold]
#[inline(never)]
fn refusal<M, T: Copy, C: Copy, V: Access<M, T>>(
    col: Column<'_, V>,
    state: State,
    vr: u32,
    value: C,
    from_c: &impl Fn(C) -> Result<T, String>,
) -> Fail {
    let Some(var) = col.get(vr) else {
        return unknown(vr, V::TYPE_NAME);
    };
    let meta = var.meta();
    if !meta.kind.settable_in(state) {
        return Fail::error(format!(
            "cannot set {} (vr {vr}) in state {state:?}: {}",
            meta.name,
            meta.kind.why_not_settable(state)
        ));
    }
    let why = match from_c(value) {
        Ok(value) => var.reject(value).unwrap_or_default(),
        Err(why) => why,
    };
    Fail::error(format!(
        "{} (vr {vr}) refused: {why}; nothing was set",
        meta.name
    ))
}

/// What the FMI types differ in for get and set: their name in messages and why a value
/// outside a variable's bounds is refused.
pub trait FmiValue: Value {
    const TYPE_NAME: &'static str;
    /// Why `v`, which `var` does not admit, is refused.
    fn why_refused<M>(var: &Var<M, Self>, v: Self) -> String;
}

impl FmiValue for f64 {
    const TYPE_NAME: &'static str = "Real";
    fn why_refused<M>(var: &Var<M, f64>, v: f64) -> String {
        match (var.min, var.max) {
            _ if !v.is_finite() => format!("value {v} is not finite"),
            (Some(min), _) if v < min => {
                format!("value {} is below min = {} {}", Num(v), Num(min), var.unit)
            }
            _ => format!(
                "value {} is above max = {} {}",
                Num(v),
                Num(var.max.unwrap_or(f64::MAX)),
                var.unit
            ),
        }
    }
}

impl FmiValue for i32 {
    const TYPE_NAME: &'static str = "Integer";
    fn why_refused<M>(var: &Var<M, i32>, v: i32) -> String {
        match var.min {
            Some(min) if v < min => format!("value {v} is below min = {min}"),
            _ => format!("value {v} is above max = {}", var.max.unwrap_or(i32::MAX)),
        }
    }
}

impl FmiValue for bool {
    const TYPE_NAME: &'static str = "Boolean";
    /// (Never called: every Boolean is admitted.)
    fn why_refused<M>(_: &Var<M, bool>, v: bool) -> String {
        format!("value {v} is not a Boolean")
    }
}

impl<M, T: FmiValue> Access<M, T> for Var<M, T> {
    const TYPE_NAME: &'static str = T::TYPE_NAME;
    fn meta(&self) -> &Meta {
        &self.meta
    }
    #[inline(always)]
    fn get(&self, m: &M) -> T {
        Var::get(self, m)
    }
    fn settable(&self) -> bool {
        Var::settable(self)
    }
    #[inline(always)]
    fn set(&self, m: &mut M, v: T) {
        Var::set(self, m, v)
    }
    #[inline(always)]
    fn admits(&self, v: T) -> bool {
        // An absent bound is the type's extreme (for a Real ±f64::MAX: NaN and ±∞ fail the
        // same two comparisons; every Boolean passes).
        v >= self.range.0 && v <= self.range.1
    }
    fn reject(&self, v: T) -> Option<String> {
        (!self.admits(v)).then(|| T::why_refused(self, v))
    }
}
