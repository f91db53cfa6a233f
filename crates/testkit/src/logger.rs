//! The tests' FMI 2.0 logger: a real C-variadic function, so that the FMU's variadic call
//! `logger(env, name, status, category, "%s", message)` reaches a callee of the type it calls.
//!
//! The variadic function formats the message and hands it to a plain Rust callback, a [`Sink`],
//! which it finds as the first field of the component environment: give the FMU a [`Routed`]
//! (or a [`crate::LogBook`], which starts with its sink) as `componentEnvironment`, and
//! [`variadic_logger`] as `logger`. A NULL environment drops the message.
//!
//! On stable it is c/variadic_logger.c (compiled by build.rs, formatting with vsnprintf); under
//! Miri, which runs no C, the same function in Rust with nightly's `c_variadic` (it formats
//! the "%s" the FMU passes, and hands any other format on unformatted).
use std::ffi::{c_char, c_int, c_void};

/// The FMI 2.0 logger's type: variadic, with the format "%s" and the message after it.
pub type VariadicLogger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// What the variadic logger calls with the formatted message: (environment, instance name,
/// status, category, format, message). The message is NULL when it could not be formatted.
pub type Sink = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const c_char,
);

/// A component environment for [`variadic_logger`]: its sink first, then what the sink needs.
/// The sink gets a pointer to the whole `Routed<T>` as its environment (see [`Routed::inner_of`]).
#[repr(C)]
pub struct Routed<T> {
    sink: Sink,
    pub inner: T,
}

impl<T> Routed<T> {
    pub fn new(sink: Sink, inner: T) -> Self {
        Routed { sink, inner }
    }
    /// The environment pointer to give the FMU.
    pub fn env(&self) -> *mut c_void {
        self as *const Self as *mut c_void
    }
    /// In a sink: what the environment `env` (a `Routed<T>`'s [`Routed::env`]) carries.
    ///
    /// # Safety
    /// `env` is the `env()` of a live `Routed<T>` of this `T`.
    pub unsafe fn inner_of<'a>(env: *mut c_void) -> &'a T {
        unsafe { &(*(env as *const Self)).inner }
    }
}

#[cfg(not(miri))]
extern "C" {
    fn dropjump_testkit_variadic_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: c_int,
        category: *const c_char,
        format: *const c_char,
        ...
    );
}

/// The variadic logger (see the module's documentation).
pub fn variadic_logger() -> VariadicLogger {
    #[cfg(not(miri))]
    {
        dropjump_testkit_variadic_logger
    }
    #[cfg(miri)]
    {
        miri_logger
    }
}

#[cfg(miri)]
unsafe extern "C" fn miri_logger(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    mut args: ...
) {
    if env.is_null() {
        return;
    }
    let percent_s = !format.is_null() && unsafe { std::ffi::CStr::from_ptr(format) } == c"%s";
    let message = if percent_s {
        unsafe { args.next_arg::<*const c_char>() }
    } else {
        format
    };
    let sink = unsafe { *(env as *const Sink) };
    unsafe { sink(env, instance, status, category, format, message) };
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    unsafe extern "C" fn keep(
        env: *mut c_void,
        _: *const c_char,
        status: c_int,
        _: *const c_char,
        _: *const c_char,
        message: *const c_char,
    ) {
        let lines = unsafe { Routed::<Mutex<Vec<(c_int, String)>>>::inner_of(env) };
        let text = unsafe { std::ffi::CStr::from_ptr(message) }.to_string_lossy();
        lines.lock().unwrap().push((status, text.into_owned()));
    }

    #[test]
    fn formats_the_string_argument_and_calls_the_sink() {
        let routed: Routed<Mutex<Vec<(c_int, String)>>> = Routed::new(keep, Mutex::new(Vec::new()));
        let log = variadic_logger();
        let long = "x".repeat(2000) + "%d";
        let long_c = std::ffi::CString::new(long.clone()).unwrap();
        unsafe {
            log(
                routed.env(),
                c"i".as_ptr(),
                3,
                c"c".as_ptr(),
                c"%s".as_ptr(),
                c"100% sure".as_ptr(),
            );
            log(
                routed.env(),
                c"i".as_ptr(),
                1,
                c"c".as_ptr(),
                c"%s".as_ptr(),
                long_c.as_ptr(),
            );
            // A NULL environment: nothing to call, and no crash.
            log(
                std::ptr::null_mut(),
                c"i".as_ptr(),
                0,
                c"c".as_ptr(),
                c"%s".as_ptr(),
                c"lost".as_ptr(),
            );
        }
        let lines = routed.inner.lock().unwrap();
        assert_eq!(lines[0], (3, "100% sure".to_string()));
        assert_eq!(
            lines[1],
            (1, long),
            "a message longer than the C side's buffer"
        );
        assert_eq!(lines.len(), 2);
    }
}
