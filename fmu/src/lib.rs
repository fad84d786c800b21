//! The FMI 2.0 co-simulation C ABI of cranetwin: the `fmi2…` functions an
//! importer calls, each a thin wrapper over `cranetwin::fmu::Instance` that
//! checks its pointers, catches every panic (none crosses the C boundary:
//! it becomes `fmi2Fatal` with a message through the importer's logger) and
//! reports errors through that logger. docs/fmu.md.
//!
//! Unsafe code is confined to this file: reading the importer's pointers.
#![allow(unsafe_code)]
#![allow(clippy::missing_safety_doc)] // reason: the FMI 2.0 standard is their contract

use std::ffi::{CStr, CString, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use cranetwin::fmu::{Instance, SavedState};

type Status = i32;
const OK: Status = 0;
const DISCARD: Status = 2;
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

/// Where an instance is in the FMI state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialisation,
    Stepping,
    Terminated,
    /// After an error in a step: only reads, reset and free.
    Failed,
}

/// One `fmi2Component`.
struct Component {
    instance: Instance,
    name: CString,
    logger: Option<Logger>,
    environment: *mut c_void,
    logging: bool,
    phase: Phase,
}

impl Component {
    fn log(&self, status: Status, category: &str, message: &str) {
        if status == OK && !self.logging {
            return;
        }
        let Some(logger) = self.logger else { return };
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let cat = CString::new(category).unwrap_or_default();
        // SAFETY: the logger is the importer's, called as FMI 2.0 specifies,
        // the message passed through "%s" so it is never a format string.
        unsafe {
            logger(
                self.environment,
                self.name.as_ptr(),
                status,
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            );
        }
    }

    fn fail(&mut self, status: Status, e: &anyhow::Error) -> Status {
        self.log(status, "logStatusError", &format!("{e:#}"));
        status
    }
}

/// Runs `f` on the component, catching panics; a null component is an error.
fn with(c: *mut c_void, f: impl FnOnce(&mut Component) -> Status) -> Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null fmi2Component is one fmi2Instantiate returned and
    // fmi2FreeInstance has not freed (the importer's contract).
    let comp = unsafe { &mut *c.cast::<Component>() };
    let comp_ptr: *mut Component = comp;
    match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(s) => s,
        Err(p) => {
            let what = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown".into());
            // SAFETY: the same component; the closure's borrow ended with the panic
            let comp = unsafe { &mut *comp_ptr };
            comp.phase = Phase::Failed;
            comp.log(
                FATAL,
                "logStatusFatal",
                &format!("internal error (panic): {what}"),
            );
            FATAL
        }
    }
}

fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: the importer passes arrays of n elements (FMI 2.0)
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: as `slice`, writable
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

fn string(p: *const c_char) -> Option<String> {
    if p.is_null() {
        return None;
    }
    // SAFETY: FMI strings are NUL-terminated
    Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// A `file:` URI (`file:///a/b`, `file://localhost/a/b`, `file:/a/b`) as a path.
fn uri_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let rest = if let Some(r) = rest.strip_prefix("//") {
        // the authority: empty or localhost
        let slash = r.find('/')?;
        let (host, path) = r.split_at(slash);
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        path
    } else {
        rest
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStringExt;
        Some(PathBuf::from(std::ffi::OsString::from_vec(out)))
    }
    // Windows: a URI's path is UTF-8, and `file:///C:/dir` names `C:/dir`
    #[cfg(not(unix))]
    {
        let path = String::from_utf8(out).ok()?;
        let path = match path.as_bytes() {
            [b'/', drive, b':', ..] if drive.is_ascii_alphabetic() => path[1..].to_string(),
            _ => path,
        };
        Some(PathBuf::from(path))
    }
}

static TYPES_PLATFORM: &CStr = c"default";
static VERSION: &CStr = c"2.0";

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    VERSION.as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: i32,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: i32,
    logging_on: i32,
) -> *mut c_void {
    let made = catch_unwind(|| {
        let name = string(instance_name).unwrap_or_else(|| "cranetwin".into());
        // SAFETY: the importer's callback struct, valid for the instance's life
        let (logger, environment) = match unsafe { functions.as_ref() } {
            Some(f) => (f.logger, f.component_environment),
            None => (None, std::ptr::null_mut()),
        };
        let early = |msg: String| {
            if let Some(l) = logger {
                let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
                let n = CString::new(name.replace('\0', " ")).unwrap_or_default();
                // SAFETY: as in Component::log
                unsafe {
                    l(
                        environment,
                        n.as_ptr(),
                        ERROR,
                        c"logStatusError".as_ptr(),
                        c"%s".as_ptr(),
                        m.as_ptr(),
                    );
                }
            }
            std::ptr::null_mut()
        };
        if fmu_type != 1 {
            return early("this FMU is for co-simulation only (fmi2CoSimulation)".into());
        }
        let Some(guid) = string(guid) else {
            return early("fmi2Instantiate without a GUID".into());
        };
        let Some(resources) = string(resource_location).as_deref().and_then(uri_path) else {
            return early(format!(
                "the resource location {:?} is not a file: URI",
                string(resource_location)
            ));
        };
        match Instance::from_resources(&resources, &guid) {
            Ok(instance) => {
                let c = Box::new(Component {
                    instance,
                    name: CString::new(name.replace('\0', " ")).unwrap_or_default(),
                    logger,
                    environment,
                    logging: logging_on != 0,
                    phase: Phase::Instantiated,
                });
                Box::into_raw(c).cast::<c_void>()
            }
            Err(e) => early(format!("{e:#}")),
        }
    });
    made.unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: made by fmi2Instantiate with Box::into_raw, freed once
        drop(unsafe { Box::from_raw(c.cast::<Component>()) });
    });
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: i32,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with(c, |comp| {
        comp.logging = logging_on != 0;
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: i32,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: i32,
    _stop_time: f64,
) -> Status {
    with(c, |comp| {
        if comp.phase != Phase::Instantiated {
            return comp.fail(
                ERROR,
                &anyhow::anyhow!("fmi2SetupExperiment after initialisation"),
            );
        }
        if start_time != 0.0 {
            return comp.fail(
                ERROR,
                &anyhow::anyhow!("start time {start_time} s: the twin starts at t = 0 (its scene's initial state)"),
            );
        }
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with(c, |comp| {
        if comp.phase != Phase::Instantiated {
            return comp.fail(ERROR, &anyhow::anyhow!("fmi2EnterInitializationMode twice"));
        }
        comp.phase = Phase::Initialisation;
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with(c, |comp| {
        if comp.phase != Phase::Initialisation {
            return comp.fail(
                ERROR,
                &anyhow::anyhow!("fmi2ExitInitializationMode outside initialisation mode"),
            );
        }
        match comp.instance.exit_initialisation() {
            Ok(()) => {
                comp.phase = Phase::Stepping;
                OK
            }
            Err(e) => comp.fail(ERROR, &e),
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
    with(c, |comp| {
        comp.phase = Phase::Terminated;
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
    with(c, |comp| {
        comp.instance.reset();
        comp.phase = Phase::Instantiated;
        OK
    })
}

/// Reads `n` values through `get`, writing them to the importer's array.
fn get_values<T>(
    c: *mut c_void,
    what: &str,
    vr: *const u32,
    n: usize,
    value: *mut T,
    get: impl Fn(&mut Component, u32) -> anyhow::Result<T>,
) -> Status {
    with(c, |comp| {
        let (Some(vr), Some(value)) = (slice(vr, n), slice_mut(value, n)) else {
            return comp.fail(ERROR, &anyhow::anyhow!("{what}: null array"));
        };
        for (r, v) in vr.iter().zip(value.iter_mut()) {
            match get(comp, *r) {
                Ok(x) => *v = x,
                Err(e) => return comp.fail(ERROR, &e),
            }
        }
        OK
    })
}

/// Sets `n` values from the importer's array through `set`.
fn set_values<T: Copy>(
    c: *mut c_void,
    what: &str,
    vr: *const u32,
    n: usize,
    value: *const T,
    set: impl Fn(&mut Component, u32, T) -> anyhow::Result<()>,
) -> Status {
    with(c, |comp| {
        let (Some(vr), Some(value)) = (slice(vr, n), slice(value, n)) else {
            return comp.fail(ERROR, &anyhow::anyhow!("{what}: null array"));
        };
        if comp.phase == Phase::Failed {
            return comp.fail(ERROR, &anyhow::anyhow!("the instance failed; reset it"));
        }
        for (r, v) in vr.iter().zip(value) {
            if let Err(e) = set(comp, *r, *v) {
                return comp.fail(ERROR, &e);
            }
        }
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *mut f64,
) -> Status {
    get_values(c, "fmi2GetReal", vr, n, value, |comp, r| {
        if comp.phase == Phase::Initialisation {
            // outputs come from the initial state (a parameter set later rebuilds it)
            comp.instance.initialise()?;
        }
        comp.instance.get_real(r)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const f64,
) -> Status {
    set_values(c, "fmi2SetReal", vr, n, value, |comp, r, v| {
        comp.instance.set_real(r, v)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *mut i32,
) -> Status {
    get_values(c, "fmi2GetInteger", vr, n, value, |comp, r| {
        comp.instance.get_integer(r)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const i32,
) -> Status {
    set_values(c, "fmi2SetInteger", vr, n, value, |comp, r, v| {
        comp.instance.set_integer(r, v)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *mut i32,
) -> Status {
    get_values(c, "fmi2GetBoolean", vr, n, value, |comp, r| {
        comp.instance.get_boolean(r).map(i32::from)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const i32,
) -> Status {
    set_values(c, "fmi2SetBoolean", vr, n, value, |comp, r, v| {
        comp.instance.set_boolean(r, v != 0)
    })
}

fn no_variables(c: *mut c_void, what: &str, n: usize) -> Status {
    with(c, |comp| {
        if n == 0 {
            OK
        } else {
            comp.fail(ERROR, &anyhow::anyhow!("this FMU has no {what} variables"))
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _v: *mut *const c_char,
) -> Status {
    no_variables(c, "String", n)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _v: *const *const c_char,
) -> Status {
    no_variables(c, "String", n)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set_prior: i32) -> Status {
    with(c, |comp| {
        if comp.phase != Phase::Stepping {
            return comp.fail(
                ERROR,
                &anyhow::anyhow!("fmi2DoStep outside step mode ({:?})", comp.phase),
            );
        }
        match comp.instance.do_step(t, h) {
            Ok(()) => OK,
            Err(e) => {
                // a diverged or failed twin stays readable at its last state
                let msg = format!("{e:#}");
                if msg.contains("not a whole number")
                    || msg.contains("but the FMU is at")
                    || msg.contains("too long")
                {
                    comp.fail(ERROR, &e)
                } else {
                    comp.phase = Phase::Failed;
                    comp.fail(ERROR, &e)
                }
            }
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Status {
    with(c, |comp| {
        comp.fail(
            ERROR,
            &anyhow::anyhow!("steps run synchronously: nothing to cancel"),
        )
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    with(c, |comp| {
        if state.is_null() {
            return comp.fail(
                ERROR,
                &anyhow::anyhow!("fmi2GetFMUstate: null state pointer"),
            );
        }
        match comp.instance.save() {
            Ok(s) => {
                // SAFETY: the importer's pointer to a state slot; a non-null slot
                // holds a state this FMU made (it is reused: freed and replaced)
                unsafe {
                    if !(*state).is_null() {
                        drop(Box::from_raw((*state).cast::<SavedState>()));
                    }
                    *state = Box::into_raw(Box::new(s)).cast::<c_void>();
                }
                OK
            }
            Err(e) => comp.fail(ERROR, &e),
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Status {
    with(c, |comp| {
        if state.is_null() {
            return comp.fail(ERROR, &anyhow::anyhow!("fmi2SetFMUstate: null state"));
        }
        // SAFETY: a state fmi2GetFMUstate made and fmi2FreeFMUstate has not freed
        let s = unsafe { &*state.cast::<SavedState>() };
        match comp.instance.restore(s) {
            Ok(()) => {
                comp.phase = Phase::Stepping;
                OK
            }
            Err(e) => comp.fail(ERROR, &e),
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    with(c, |_| {
        if !state.is_null() {
            // SAFETY: as in fmi2GetFMUstate
            unsafe {
                if !(*state).is_null() {
                    drop(Box::from_raw((*state).cast::<SavedState>()));
                }
                *state = std::ptr::null_mut();
            }
        }
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    _s: *mut c_void,
    _size: *mut usize,
) -> Status {
    with(c, |comp| {
        comp.fail(
            ERROR,
            &anyhow::anyhow!("states are not serialisable (canSerializeFMUstate=false)"),
        )
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    _s: *mut c_void,
    _b: *mut u8,
    _n: usize,
) -> Status {
    with(c, |comp| {
        comp.fail(
            ERROR,
            &anyhow::anyhow!("states are not serialisable (canSerializeFMUstate=false)"),
        )
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    _b: *const u8,
    _n: usize,
    _s: *mut *mut c_void,
) -> Status {
    with(c, |comp| {
        comp.fail(
            ERROR,
            &anyhow::anyhow!("states are not serialisable (canSerializeFMUstate=false)"),
        )
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _u: *const u32,
    _nu: usize,
    _z: *const u32,
    _nz: usize,
    _dv: *const f64,
    _dz: *mut f64,
) -> Status {
    with(c, |comp| {
        comp.fail(
            ERROR,
            &anyhow::anyhow!("no directional derivatives (providesDirectionalDerivative=false)"),
        )
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const i32,
    _v: *const f64,
) -> Status {
    with(c, |comp| {
        comp.fail(
            ERROR,
            &anyhow::anyhow!("inputs are held over a step (canInterpolateInputs=false)"),
        )
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const i32,
    _v: *mut f64,
) -> Status {
    with(c, |comp| {
        comp.fail(
            ERROR,
            &anyhow::anyhow!("no output derivatives (maxOutputDerivativeOrder=0)"),
        )
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: i32, _v: *mut Status) -> Status {
    with(c, |_| DISCARD)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: i32, v: *mut f64) -> Status {
    with(c, |comp| {
        // fmi2LastSuccessfulTime = 2
        if kind == 2 && !v.is_null() {
            // SAFETY: the importer's out-pointer
            unsafe { *v = comp.instance.time_s() };
            OK
        } else {
            DISCARD
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: *mut c_void, _kind: i32, _v: *mut i32) -> Status {
    with(c, |_| DISCARD)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, _kind: i32, _v: *mut i32) -> Status {
    with(c, |_| DISCARD)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _kind: i32,
    _v: *mut *const c_char,
) -> Status {
    with(c, |_| DISCARD)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_become_paths() {
        assert_eq!(
            uri_path("file:///tmp/a%20b/res"),
            Some(PathBuf::from("/tmp/a b/res"))
        );
        assert_eq!(uri_path("file://localhost/x"), Some(PathBuf::from("/x")));
        assert_eq!(uri_path("file:/x/y"), Some(PathBuf::from("/x/y")));
        assert_eq!(uri_path("http://x/y"), None);
        assert_eq!(uri_path("file://remote/x"), None);
        assert_eq!(uri_path("file:///bad%2"), Some(PathBuf::from("/bad%2")));
    }
}
