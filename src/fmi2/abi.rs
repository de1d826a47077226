//! The C ABI: every `fmi2*` function as a generic function over the model, and
//! [`export_fmi2!`](crate::export_fmi2) which a cdylib crate invokes once to export them
//! unprefixed. Here pointers become slices, the state machine is consulted, panics are
//! caught, and refusals are logged with the function's name.

use std::ffi::CStr;
use std::os::raw::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::ffi::*;
use super::instance::{Fail, Instance, Outcome};
use super::logger::Logger;
use super::model::Model;
use super::snapshot::{self, Snapshot};
use super::states::{Call, State};

/// Runs `body` on the instance behind `c` if `call` is legal in its state; turns the outcome
/// into an `fmi2Status`, logging refusals. A panic is caught, logged and makes the instance
/// fatal (only fmi2FreeInstance remains): it means a bug, and no unwinding crosses the ABI.
///
/// # Safety
/// `c` is NULL or a pointer returned by [`instantiate`] for the same model, not yet freed.
pub unsafe fn with_instance<M: Model>(
    c: Fmi2Component,
    function: &str,
    call: Call,
    body: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> c_int {
    if c.is_null() {
        return Status::Error as c_int;
    }
    let inst = c as *mut Instance<M>;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per this function's contract.
        let inst = unsafe { &mut *inst };
        let state = inst.core.state;
        if !call.allowed(state) {
            return Err(Fail::error(format!(
                "illegal call sequence: not allowed in state {state:?}"
            )));
        }
        body(inst)
    }));
    // SAFETY: as above; the closure above no longer borrows it.
    let inst = unsafe { &mut *inst };
    let status = match result {
        Ok(Ok(status)) => status,
        Ok(Err(fail)) => refused(inst, function, fail),
        Err(panic) => panicked(inst, function, panic),
    };
    status as c_int
}

/// Logs a refusal; out of line, so that the calls that succeed carry none of it.
#[cold]
#[inline(never)]
fn refused<M: Model>(inst: &Instance<M>, function: &str, fail: Fail) -> Status {
    inst.log
        .log(fail.status, &format!("{function}: {}", fail.message));
    fail.status
}

/// A caught panic makes the instance fatal.
#[cold]
#[inline(never)]
fn panicked<M: Model>(
    inst: &mut Instance<M>,
    function: &str,
    panic: Box<dyn std::any::Any + Send>,
) -> Status {
    inst.core.state = State::Fatal;
    let what = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    inst.log.log(
        Status::Fatal,
        &format!("{function}: internal error: {what}"),
    );
    Status::Fatal
}

/// A slice from a C array, refusing NULL with n > 0.
///
/// # Safety
/// `p` is NULL or points to at least `n` valid elements.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &'static str) -> Result<&'a [T], Fail> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(null_array(what, n))
    } else {
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// As [`slice`], writable.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &'static str) -> Result<&'a mut [T], Fail> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(null_array(what, n))
    } else {
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

#[cold]
#[inline(never)]
fn null_array(what: &'static str, n: usize) -> Fail {
    Fail::error(format!("{what} is NULL but n = {n}"))
}

/// # Safety
/// `s` is NULL or a NUL-terminated string.
unsafe fn string<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        unsafe { CStr::from_ptr(s) }.to_str().ok()
    }
}

/// An fmi2Boolean argument: only fmi2False (0) and fmi2True (1) are values of the type
/// (contract §7.4); anything else is refused naming the argument.
#[inline]
pub fn boolean(v: Fmi2Boolean, what: &str) -> Result<bool, Fail> {
    match v {
        FMI2_FALSE => Ok(false),
        FMI2_TRUE => Ok(true),
        // Out of line, so that every fmi2DoStep does not carry the message's formatting.
        _ => Err(not_a_boolean(v, what)),
    }
}

#[cold]
#[inline(never)]
fn not_a_boolean(v: Fmi2Boolean, what: &str) -> Fail {
    let why = boolean_value(v).err().unwrap_or_default();
    Fail::error(format!("{what} refused: {why}"))
}

fn boolean_value(v: Fmi2Boolean) -> Result<bool, String> {
    match v {
        FMI2_FALSE => Ok(false),
        FMI2_TRUE => Ok(true),
        _ => Err(format!(
            "fmi2Boolean value {v} is neither fmi2False = 0 nor fmi2True = 1"
        )),
    }
}

pub const TYPES_PLATFORM: &CStr = c"default";
pub const VERSION: &CStr = c"2.0";

/// fmi2Instantiate: NULL for missing callbacks, a wrong GUID or fmuType (logged when a
/// logger is there to log to).
///
/// # Safety
/// Pointers as the FMI 2.0 standard defines them for fmi2Instantiate.
pub unsafe fn instantiate<M: Model>(
    guid: &'static str,
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    if functions.is_null() {
        return ptr::null_mut();
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: non-NULL, points to the environment's callbacks; we copy them.
        let callbacks = unsafe { *functions };
        let name = unsafe { string(instance_name) };
        let log = Logger::new(
            callbacks.logger,
            callbacks.component_environment,
            name.unwrap_or("?"),
            logging_on == FMI2_TRUE,
        );
        let refuse = |why: String| {
            log.log(Status::Error, &format!("fmi2Instantiate: {why}"));
            ptr::null_mut()
        };
        if name.is_none() {
            return refuse("instanceName is NULL or not UTF-8".into());
        }
        for (v, what) in [(visible, "visible"), (logging_on, "loggingOn")] {
            if let Err(why) = boolean_value(v) {
                return refuse(format!("{what} refused: {why}"));
            }
        }
        if fmu_type != FMI2_CO_SIMULATION {
            return refuse(format!(
                "fmuType = {fmu_type}: this FMU supports Co-Simulation (fmi2CoSimulation = 1) only"
            ));
        }
        match unsafe { string(fmu_guid) } {
            Some(g) if g == guid => {}
            Some(g) => {
                return refuse(format!(
                    "GUID {g:?} does not match this FMU's {guid:?} (modelDescription.xml of another build?)"
                ))
            }
            None => return refuse("fmuGUID is NULL".into()),
        }
        let inst = Box::new(Instance::<M>::new(log, guid));
        inst.log.log(Status::Ok, "instantiated");
        Box::into_raw(inst) as Fmi2Component
    }));
    result.unwrap_or(ptr::null_mut())
}

/// # Safety
/// As [`with_instance`]; `c` is not used afterwards.
pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    if !c.is_null() {
        // A panic while dropping plain data cannot happen; nothing to catch.
        drop(unsafe { Box::from_raw(c as *mut Instance<M>) });
    }
}

/// # Safety
/// As [`with_instance`]; `categories` holds `n` strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi2Component,
    on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> c_int {
    unsafe {
        with_instance::<M>(c, "fmi2SetDebugLogging", Call::SetDebugLogging, |inst| {
            let ptrs = slice(categories, n, "categories")?;
            let mut names = Vec::with_capacity(n);
            for &p in ptrs {
                names
                    .push(string(p).ok_or_else(|| Fail::error("a category is NULL or not UTF-8"))?);
            }
            let on = boolean(on, "loggingOn")?;
            inst.log.filter.set(on, &names).map_err(Fail::error)?;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As [`with_instance`].
pub unsafe fn setup_experiment<M: Model>(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: Fmi2Boolean,
    stop: f64,
) -> c_int {
    unsafe {
        with_instance::<M>(c, "fmi2SetupExperiment", Call::SetupExperiment, |inst| {
            let tolerance_defined = boolean(tolerance_defined, "toleranceDefined")?;
            let stop_defined = boolean(stop_defined, "stopTimeDefined")?;
            inst.setup_experiment(
                tolerance_defined.then_some(tolerance),
                start,
                stop_defined.then_some(stop),
            )
        })
    }
}

macro_rules! simple_call {
    ($(#[$doc:meta])* $fn:ident, $name:literal, $call:ident, $method:ident) => {
        $(#[$doc])*
        /// # Safety
        /// As [`with_instance`].
        pub unsafe fn $fn<M: Model>(c: Fmi2Component) -> c_int {
            unsafe { with_instance::<M>(c, $name, Call::$call, |inst| inst.$method()) }
        }
    };
}

simple_call!(
    enter_initialization_mode,
    "fmi2EnterInitializationMode",
    EnterInitializationMode,
    enter_initialization_mode
);
simple_call!(
    exit_initialization_mode,
    "fmi2ExitInitializationMode",
    ExitInitializationMode,
    exit_initialization_mode
);
simple_call!(terminate, "fmi2Terminate", Terminate, terminate);
simple_call!(reset, "fmi2Reset", Reset, reset);

/// Get/Set of one variable type; `$to_c`/`$from_c` map the table's type to the C type.
macro_rules! get_set {
    ($get:ident, $set:ident, $gname:literal, $sname:literal, $cty:ty, $column:ident, $to_c:expr, $from_c:expr) => {
        /// # Safety
        /// As [`with_instance`]; `vr` and `value` hold `n` elements.
        pub unsafe fn $get<M: Model>(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            value: *mut $cty,
        ) -> c_int {
            unsafe {
                with_instance::<M>(c, $gname, Call::GetValue, |inst| {
                    let vrs = slice(vr, n, "vr")?;
                    let out = slice_mut(value, n, "value")?;
                    inst.get(M::table().$column(), vrs, out, $to_c)
                })
            }
        }

        /// # Safety
        /// As [`with_instance`]; `vr` and `value` hold `n` elements.
        pub unsafe fn $set<M: Model>(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            value: *const $cty,
        ) -> c_int {
            unsafe {
                with_instance::<M>(c, $sname, Call::SetValue, |inst| {
                    let vrs = slice(vr, n, "vr")?;
                    let values = slice(value, n, "value")?;
                    inst.set(M::table().$column(), vrs, values, $from_c)
                })
            }
        }
    };
}

get_set!(
    get_real,
    set_real,
    "fmi2GetReal",
    "fmi2SetReal",
    f64,
    real_column,
    |v: f64| v,
    |v: f64| Ok(v)
);
get_set!(
    get_integer,
    set_integer,
    "fmi2GetInteger",
    "fmi2SetInteger",
    Fmi2Integer,
    integer_column,
    |v: i32| v,
    |v: i32| Ok(v)
);
get_set!(
    get_boolean,
    set_boolean,
    "fmi2GetBoolean",
    "fmi2SetBoolean",
    Fmi2Boolean,
    boolean_column,
    |v: bool| if v { FMI2_TRUE } else { FMI2_FALSE },
    boolean_value
);

/// No String variables: any value reference is unknown.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn get_set_string<M: Model>(
    c: Fmi2Component,
    function: &str,
    call: Call,
    vr: *const Fmi2ValueReference,
    n: usize,
) -> c_int {
    unsafe {
        with_instance::<M>(c, function, call, |_| {
            let vrs = slice(vr, n, "vr")?;
            match vrs.first() {
                Some(vr) => Err(Fail::error(format!(
                    "unknown value reference {vr}: this FMU has no String variables"
                ))),
                None => Ok(Status::Ok),
            }
        })
    }
}

/// # Safety
/// As [`with_instance`].
pub unsafe fn do_step<M: Model>(
    c: Fmi2Component,
    t: f64,
    h: f64,
    no_set_prior: Fmi2Boolean,
) -> c_int {
    unsafe {
        with_instance::<M>(c, "fmi2DoStep", Call::DoStep, |inst| {
            boolean(no_set_prior, "noSetFMUStatePriorToCurrentPoint")?;
            inst.do_step(t, h)
        })
    }
}

/// Capabilities this FMU declares absent: refused with a reason.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn unsupported<M: Model>(
    c: Fmi2Component,
    function: &str,
    call: Call,
    why: &'static str,
) -> c_int {
    unsafe { with_instance::<M>(c, function, call, |_| Err(Fail::error(why))) }
}

/// # Safety
/// As [`with_instance`]; `value` is writable.
pub unsafe fn get_real_status<M: Model>(c: Fmi2Component, kind: c_int, value: *mut f64) -> c_int {
    unsafe {
        with_instance::<M>(c, "fmi2GetRealStatus", Call::GetStatus, |inst| {
            let out = slice_mut(value, 1, "value")?;
            match kind {
                FMI2_LAST_SUCCESSFUL_TIME => {
                    out[0] = inst.time();
                    Ok(Status::Ok)
                }
                _ => Err(Fail::error(format!(
                    "status kind {kind} has no Real value (only fmi2LastSuccessfulTime = 2)"
                ))),
            }
        })
    }
}

/// # Safety
/// As [`with_instance`]; `value` is writable.
pub unsafe fn get_boolean_status<M: Model>(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> c_int {
    unsafe {
        with_instance::<M>(c, "fmi2GetBooleanStatus", Call::GetStatus, |inst| {
            let out = slice_mut(value, 1, "value")?;
            match kind {
                FMI2_TERMINATED => {
                    out[0] = if inst.terminated_status() {
                        FMI2_TRUE
                    } else {
                        FMI2_FALSE
                    };
                    Ok(Status::Ok)
                }
                _ => Err(Fail::error(format!(
                    "status kind {kind} has no Boolean value (only fmi2Terminated = 3)"
                ))),
            }
        })
    }
}

/// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus: about asynchronous steps,
/// which never happen here.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn get_other_status<M: Model>(c: Fmi2Component, function: &str, kind: c_int) -> c_int {
    unsafe {
        with_instance::<M>(c, function, Call::GetStatus, |_| {
            Err(Fail::error(format!(
                "status kind {kind} is not available: fmi2DoStep never returns fmi2Pending here"
            )))
        })
    }
}

/// # Safety
/// As [`with_instance`]; `state` is writable, `*state` NULL or a snapshot of this model.
pub unsafe fn get_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> c_int {
    unsafe {
        with_instance::<M>(c, "fmi2GetFMUstate", Call::GetFmuState, |inst| {
            let out = slice_mut(state, 1, "FMUstate")?;
            let existing = out[0] as *mut Snapshot<M>;
            if existing.is_null() {
                out[0] = Box::into_raw(Box::new(Snapshot::new(inst.guid, inst.core.clone())))
                    as Fmi2FmuState;
            } else {
                // The standard lets the master pass a previous state to overwrite.
                let snap = &mut *existing;
                if !snap.is_ours(inst.guid) {
                    return Err(Fail::error(
                        "*FMUstate is not NULL and not an FMU state of this model",
                    ));
                }
                snap.core = inst.core.clone();
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As [`with_instance`]; `state` is a snapshot of this model.
pub unsafe fn set_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState) -> c_int {
    unsafe {
        with_instance::<M>(c, "fmi2SetFMUstate", Call::SetFmuState, |inst| {
            let snap = (state as *const Snapshot<M>)
                .as_ref()
                .ok_or_else(|| Fail::error("FMUstate is NULL"))?;
            if !snap.is_ours(inst.guid) {
                return Err(Fail::error(
                    "FMUstate is not an FMU state of this model (freed, or of another FMU)",
                ));
            }
            inst.restore(snap.core.clone())
        })
    }
}

/// # Safety
/// As [`with_instance`]; `state` points to NULL or a snapshot of this model, set to NULL.
pub unsafe fn free_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> c_int {
    unsafe {
        with_instance::<M>(c, "fmi2FreeFMUstate", Call::FreeFmuState, |inst| {
            let Some(slot) = state.as_mut() else {
                return Ok(Status::Ok);
            };
            let snap = *slot as *mut Snapshot<M>;
            if snap.is_null() {
                return Ok(Status::Ok);
            }
            if !(*snap).is_ours(inst.guid) {
                return Err(Fail::error(
                    "FMUstate is not an FMU state of this model; not freed",
                ));
            }
            (*snap).retire();
            drop(Box::from_raw(snap));
            *slot = ptr::null_mut();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As [`set_fmu_state`]; `size` is writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> c_int {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SerializedFMUstateSize",
            Call::SerializeFmuState,
            |inst| {
                let out = slice_mut(size, 1, "size")?;
                let snap = our_snapshot::<M>(state, inst.guid)?;
                out[0] = snapshot::serialize(inst.guid, &snap.core).len();
                Ok(Status::Ok)
            },
        )
    }
}

/// # Safety
/// As [`set_fmu_state`]; `bytes` holds `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut Fmi2Byte,
    size: usize,
) -> c_int {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SerializeFMUstate",
            Call::SerializeFmuState,
            |inst| {
                let snap = our_snapshot::<M>(state, inst.guid)?;
                let blob = snapshot::serialize(inst.guid, &snap.core);
                // A larger buffer is fine (contract §7.4): the state fills its start.
                if size < blob.len() {
                    return Err(Fail::error(format!(
                    "size = {size}, but the state serialises to {} bytes (see fmi2SerializedFMUstateSize)",
                    blob.len()
                )));
                }
                let out = slice_mut(bytes as *mut u8, size, "serializedState")?;
                out[..blob.len()].copy_from_slice(&blob);
                Ok(Status::Ok)
            },
        )
    }
}

/// # Safety
/// As [`with_instance`]; `bytes` holds `size` bytes; `state` is writable.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Fmi2Component,
    bytes: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> c_int {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2DeSerializeFMUstate",
            Call::DeserializeFmuState,
            |inst| {
                let blob = slice(bytes as *const u8, size, "serializedState")?;
                let out = slice_mut(state, 1, "FMUstate")?;
                let core = snapshot::deserialize::<M>(inst.guid, blob).map_err(Fail::error)?;
                let existing = out[0] as *mut Snapshot<M>;
                if !existing.is_null() && (*existing).is_ours(inst.guid) {
                    (*existing).core = core;
                } else {
                    out[0] =
                        Box::into_raw(Box::new(Snapshot::new(inst.guid, core))) as Fmi2FmuState;
                }
                Ok(Status::Ok)
            },
        )
    }
}

/// # Safety
/// `state` is NULL or a pointer handed out by this FMU.
unsafe fn our_snapshot<'a, M: Model>(
    state: Fmi2FmuState,
    guid: &str,
) -> Result<&'a Snapshot<M>, Fail> {
    match unsafe { (state as *const Snapshot<M>).as_ref() } {
        Some(s) if s.is_ours(guid) => Ok(s),
        Some(_) => Err(Fail::error("FMUstate is not an FMU state of this model")),
        None => Err(Fail::error("FMUstate is NULL")),
    }
}
