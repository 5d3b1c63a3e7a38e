//! The FMI 2.0 co-simulation C ABI of powershift's two FMUs, a thin shim over
//! [`powershift_fmi`]: it converts pointers, checks them, catches panics and forwards every
//! refusal to the importer's logger. Everything else is safe Rust in `powershift-fmi`.
//!
//! `unsafe` is allowed here (and in `crates/ffi`) only; every block says why it is sound. No
//! panic crosses the boundary: each entry point runs inside `catch_unwind` and answers
//! `fmi2Fatal` if one happened. State serialisation is not supported (`canSerializeFMUstate`
//! is false) and those calls answer `fmi2Error`; `fmi2GetFMUstate`/`fmi2SetFMUstate` copy the
//! whole instance.

use powershift_fmi::vars::Type;
use powershift_fmi::{Instance, Refused, Variant};
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

type Status = c_int;
const OK: Status = 0;
const ERROR: Status = 3;
const FATAL: Status = 4;

type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Option<Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

/// The importer's logger for one instance.
struct Log {
    name: CString,
    logger: Option<Logger>,
    env: *mut c_void,
}

/// One instance as the importer holds it.
pub struct Component {
    inst: Instance,
    log: Log,
}

impl Log {
    fn log(&self, status: Status, msg: &str) {
        if let Some(logger) = self.logger {
            // The message is the format string, with every `%` doubled: an importer that
            // formats it (as the standard says) and one that prints it raw both show it.
            let msg = CString::new(msg.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
            let category = if status >= ERROR {
                c"logStatusError"
            } else {
                c"logAll"
            };
            // SAFETY: the importer gave this logger for this instance; every string is a
            // NUL-terminated CString that outlives the call, and the format has no directive
            // left, so no variadic argument is read.
            unsafe {
                logger(
                    self.env,
                    self.name.as_ptr(),
                    status,
                    category.as_ptr(),
                    msg.as_ptr(),
                )
            };
        }
    }
}

impl Component {
    fn answer(&self, r: Result<(), Refused>) -> Status {
        match r {
            Ok(()) => OK,
            Err(Refused(m)) => {
                self.log.log(ERROR, &m);
                ERROR
            }
        }
    }
}

/// Runs `f` on the component behind `c`, or answers `fmi2Error` for a null one and
/// `fmi2Fatal` if `f` panicked.
fn with(c: *mut c_void, f: impl FnOnce(&mut Component) -> Status) -> Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null component is one `fmi2Instantiate` returned (a `Box<Component>`
    // leaked into a raw pointer) and not yet freed, as the FMI standard requires of the
    // importer; the importer calls one instance from one thread at a time.
    let comp = unsafe { &mut *c.cast::<Component>() };
    catch_unwind(AssertUnwindSafe(|| f(comp))).unwrap_or(FATAL)
}

fn resource_dir(uri: &str) -> String {
    let path = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .unwrap_or(uri);
    // Percent-decoding, for paths with spaces and other escaped bytes.
    let b = path.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && let Some(v) = path
                .get(i + 1..i + 3)
                .and_then(|h| u8::from_str_radix(h, 16).ok())
        {
            out.push(v);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// # Safety
/// Strings are NUL-terminated or null; `functions` is null or points to valid callbacks.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    _logging_on: c_int,
) -> *mut c_void {
    let text = |p: *const c_char| {
        if p.is_null() {
            None
        } else {
            // SAFETY: non-null strings from the importer are NUL-terminated (FMI 2.0, 2.1.3).
            Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
        }
    };
    let (logger, env) = if functions.is_null() {
        (None, std::ptr::null_mut())
    } else {
        // SAFETY: a non-null `functions` points to the importer's callback struct.
        let f = unsafe { &*functions };
        (f.logger, f.component_environment)
    };
    let made = catch_unwind(AssertUnwindSafe(|| {
        let name = text(instance_name).unwrap_or_else(|| "powershift".into());
        let log = Log {
            name: CString::new(name).unwrap_or_default(),
            logger,
            env,
        };
        let fail = |log: &Log, m: String| {
            log.log(ERROR, &m);
            None::<Component>
        };
        if fmu_type != 1 {
            return fail(
                &log,
                "these FMUs are for co-simulation (fmi2CoSimulation) only".into(),
            );
        }
        let Some(variant) = text(guid).as_deref().and_then(Variant::of_guid) else {
            return fail(&log, format!("unknown GUID {:?}", text(guid)));
        };
        let Some(dir) = text(resource_location).map(|u| resource_dir(&u)) else {
            return fail(&log, "fmuResourceLocation is missing".into());
        };
        let file = std::path::Path::new(&dir).join("scenario.toml");
        let scenario = match std::fs::read_to_string(&file) {
            Ok(s) => s,
            Err(e) => return fail(&log, format!("reading {}: {e}", file.display())),
        };
        match Instance::new(variant, &scenario) {
            Ok(inst) => Some(Component { inst, log }),
            Err(Refused(m)) => fail(&log, m),
        }
    }));
    match made {
        Ok(Some(c)) => Box::into_raw(Box::new(c)).cast(),
        _ => std::ptr::null_mut(),
    }
}

/// # Safety
/// `c` is null or an instance from [`fmi2Instantiate`], not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: `c` is the `Box<Component>` that `fmi2Instantiate` leaked; the importer
        // frees it once and does not use it again.
        drop(unsafe { Box::from_raw(c.cast::<Component>()) });
    }
}

/// Always `"default"`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// Always `"2.0"`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// Accepted; every refusal is logged whatever the setting.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    _on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with(c, |_| OK)
}

/// The start time; tolerance and stop time are not used.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> Status {
    with(c, |comp| {
        let r = comp.inst.setup_experiment(start_time);
        comp.answer(r)
    })
}

/// Checks every parameter.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with(c, |comp| {
        let r = comp.inst.enter_initialization();
        comp.answer(r)
    })
}

/// Builds the run.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with(c, |comp| {
        let r = comp.inst.exit_initialization();
        comp.answer(r)
    })
}

/// Ends the run.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
    with(c, |comp| {
        let r = comp.inst.terminate();
        comp.answer(r)
    })
}

/// Back to the state after instantiation.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
    with(c, |comp| {
        comp.inst.reset();
        OK
    })
}

/// Reads `n` values of type `ty` for `vr` into `value` through `put`.
fn get_n(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    ty: Type,
    put: &mut dyn FnMut(usize, f64),
) -> Status {
    with(c, |comp| {
        if n > 0 && vr.is_null() {
            comp.log.log(ERROR, "a null value-reference array");
            return ERROR;
        }
        for i in 0..n {
            // SAFETY: the importer passes `n` value references at `vr` (checked non-null).
            let r = unsafe { *vr.add(i) };
            match comp.inst.get(r, ty) {
                Ok(v) => put(i, v),
                Err(Refused(m)) => {
                    comp.log.log(ERROR, &m);
                    return ERROR;
                }
            }
        }
        OK
    })
}

/// Writes `n` values of type `ty` for `vr` from `take`; the values are checked first, so
/// that a refused call sets none of them.
fn set_n(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    ty: Type,
    take: &dyn Fn(usize) -> f64,
) -> Status {
    with(c, |comp| {
        if n > 0 && vr.is_null() {
            comp.log.log(ERROR, "a null value-reference array");
            return ERROR;
        }
        let mut trial = comp.inst.clone();
        for i in 0..n {
            // SAFETY: the importer passes `n` value references at `vr` (checked non-null).
            let r = unsafe { *vr.add(i) };
            if let Err(Refused(m)) = trial.set(r, ty, take(i)) {
                comp.log.log(ERROR, &m);
                return ERROR;
            }
        }
        comp.inst = trial;
        OK
    })
}

/// # Safety
/// `vr` and `value` hold `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut f64,
) -> Status {
    if n > 0 && value.is_null() {
        return ERROR;
    }
    get_n(c, vr, n, Type::Real, &mut |i, v| {
        // SAFETY: `value` holds `n` reals (checked non-null), and `i < n`.
        unsafe { *value.add(i) = v }
    })
}

/// # Safety
/// `vr` and `value` hold `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut c_int,
) -> Status {
    if n > 0 && value.is_null() {
        return ERROR;
    }
    get_n(c, vr, n, Type::Integer, &mut |i, v| {
        // SAFETY: `value` holds `n` integers (checked non-null), and `i < n`.
        unsafe { *value.add(i) = v as c_int }
    })
}

/// # Safety
/// `vr` and `value` hold `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const f64,
) -> Status {
    if n > 0 && value.is_null() {
        return ERROR;
    }
    set_n(c, vr, n, Type::Real, &|i| {
        // SAFETY: `value` holds `n` reals (checked non-null), and `i < n`.
        unsafe { *value.add(i) }
    })
}

/// # Safety
/// `vr` and `value` hold `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const c_int,
) -> Status {
    if n > 0 && value.is_null() {
        return ERROR;
    }
    set_n(c, vr, n, Type::Integer, &|i| {
        // SAFETY: `value` holds `n` integers (checked non-null), and `i < n`.
        f64::from(unsafe { *value.add(i) })
    })
}

fn no_such(c: *mut c_void, what: &str) -> Status {
    with(c, |comp| {
        comp.log.log(ERROR, what);
        ERROR
    })
}

/// A get or set of a type these FMUs have no variables of: fine for no values, refused else.
fn empty_only(c: *mut c_void, n: usize, ty: &str) -> Status {
    if n == 0 {
        with(c, |_| OK)
    } else {
        no_such(c, &format!("these FMUs have no {ty} variables"))
    }
}

/// No Boolean variables: refused unless empty.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    _vr: *const c_uint,
    n: usize,
    _v: *mut c_int,
) -> Status {
    empty_only(c, n, "Boolean")
}

/// No Boolean variables: refused unless empty.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    _vr: *const c_uint,
    n: usize,
    _v: *const c_int,
) -> Status {
    empty_only(c, n, "Boolean")
}

/// No String variables: refused unless empty.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetString(
    c: *mut c_void,
    _vr: *const c_uint,
    n: usize,
    _v: *mut *const c_char,
) -> Status {
    empty_only(c, n, "String")
}

/// No String variables: refused unless empty.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const c_uint,
    n: usize,
    _v: *const *const c_char,
) -> Status {
    empty_only(c, n, "String")
}

/// # Safety
/// `state` points to a writable `fmi2FMUstate`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    if state.is_null() {
        return ERROR;
    }
    with(c, |comp| {
        let snap = Box::into_raw(Box::new(comp.inst.clone())).cast::<c_void>();
        // SAFETY: `state` is a writable pointer slot (checked non-null). A state given back
        // to be overwritten is freed first, as the standard lets the FMU reuse it.
        unsafe {
            let old = *state;
            if !old.is_null() {
                drop(Box::from_raw(old.cast::<Instance>()));
            }
            *state = snap;
        }
        OK
    })
}

/// # Safety
/// `state` is a state from [`fmi2GetFMUstate`] of this FMU, not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Status {
    if state.is_null() {
        return ERROR;
    }
    with(c, |comp| {
        // SAFETY: `state` is a live `Box<Instance>` made by `fmi2GetFMUstate`.
        let snap = unsafe { &*state.cast::<Instance>() };
        if snap.variant() != comp.inst.variant() {
            comp.log
                .log(ERROR, "that FMU state belongs to the other variant");
            return ERROR;
        }
        comp.inst = snap.clone();
        OK
    })
}

/// # Safety
/// `state` points to null or to a state from [`fmi2GetFMUstate`], freed once.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    if state.is_null() {
        return ERROR;
    }
    with(c, |_| {
        // SAFETY: `*state` is null or a live `Box<Instance>` from `fmi2GetFMUstate`; it is
        // set to null so that it cannot be freed twice.
        unsafe {
            let s = *state;
            if !s.is_null() {
                drop(Box::from_raw(s.cast::<Instance>()));
            }
            *state = std::ptr::null_mut();
        }
        OK
    })
}

/// Not supported (`canSerializeFMUstate="false"`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    _s: *mut c_void,
    _n: *mut usize,
) -> Status {
    no_such(c, "serialising the FMU state is not supported")
}

/// Not supported (`canSerializeFMUstate="false"`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    _s: *mut c_void,
    _b: *mut c_char,
    _n: usize,
) -> Status {
    no_such(c, "serialising the FMU state is not supported")
}

/// Not supported (`canSerializeFMUstate="false"`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    _b: *const c_char,
    _n: usize,
    _s: *mut *mut c_void,
) -> Status {
    no_such(c, "serialising the FMU state is not supported")
}

/// Not supported (`providesDirectionalDerivative` is not claimed).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _u: *const c_uint,
    _nu: usize,
    _k: *const c_uint,
    _nk: usize,
    _dk: *const f64,
    _du: *mut f64,
) -> Status {
    no_such(c, "directional derivatives are not provided")
}

/// Not supported (`canInterpolateInputs="false"`).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _v: *const f64,
) -> Status {
    no_such(
        c,
        "input derivatives are not used (canInterpolateInputs=\"false\")",
    )
}

/// Not supported (`maxOutputDerivativeOrder` is 0).
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _v: *mut f64,
) -> Status {
    no_such(c, "output derivatives are not provided")
}

/// One communication step: every controller sample in it.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set_prior: c_int) -> Status {
    with(c, |comp| {
        let r = comp.inst.do_step(t, h);
        comp.answer(r)
    })
}

/// Steps are never asynchronous: nothing to cancel.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2CancelStep(c: *mut c_void) -> Status {
    no_such(c, "steps are synchronous: there is nothing to cancel")
}

/// Steps are never asynchronous: no status to ask.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, _v: *mut Status) -> Status {
    no_such(
        c,
        "steps are synchronous: fmi2GetStatus has nothing to report",
    )
}

/// Steps are never asynchronous: no status to ask.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealStatus(c: *mut c_void, _kind: c_int, _v: *mut f64) -> Status {
    no_such(
        c,
        "steps are synchronous: fmi2GetRealStatus has nothing to report",
    )
}

/// Steps are never asynchronous: no status to ask.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetIntegerStatus(c: *mut c_void, _kind: c_int, _v: *mut c_int) -> Status {
    no_such(
        c,
        "steps are synchronous: fmi2GetIntegerStatus has nothing to report",
    )
}

/// Steps are never asynchronous: no status to ask.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, _kind: c_int, _v: *mut c_int) -> Status {
    no_such(
        c,
        "steps are synchronous: fmi2GetBooleanStatus has nothing to report",
    )
}

/// Steps are never asynchronous: no status to ask.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _kind: c_int,
    _v: *mut *const c_char,
) -> Status {
    no_such(
        c,
        "steps are synchronous: fmi2GetStringStatus has nothing to report",
    )
}
