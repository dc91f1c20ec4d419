//! Logging through the importer's callback, by the categories the model
//! description declares (FMI 2.0 §2.1.5 and §2.2.4).
//!
//! - Each category switches its own messages. `fmi2Instantiate` with
//!   `loggingOn` switches every category but `logCalls` on; without it, only
//!   discards, errors and fatal messages reach the logger (a failed call or
//!   step is otherwise unexplained).
//! - `fmi2SetDebugLogging(on, 0, NULL)` switches every category, `logCalls`
//!   included. With names and `on`, exactly those categories are on and every
//!   other is off (FMI 2.0: only the messages of the named categories are
//!   output); with names and off, those are switched off and the rest kept.
//! - `logCalls`, a trace of every FMI call, is never on unless asked for.
//! - A message is formatted only when its category is on.
//! - The text is passed as the format string itself, with `%` doubled, so a
//!   logger that ignores printf arguments still shows it.

use std::ffi::CString;

use crate::types::*;

/// A log category: its name in the model description and what it covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Events = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Calls = 5,
}

pub const CATEGORIES: [Category; 6] =
    [Category::Events, Category::Warning, Category::Discard, Category::Error, Category::Fatal, Category::Calls];

impl Category {
    pub fn name(self) -> &'static str {
        match self {
            Category::Events => "logEvents",
            Category::Warning => "logStatusWarning",
            Category::Discard => "logStatusDiscard",
            Category::Error => "logStatusError",
            Category::Fatal => "logStatusFatal",
            Category::Calls => "logCalls",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            Category::Events => "Initialisation, mode changes and switching events",
            Category::Warning => "Messages with status fmi2Warning",
            Category::Discard => "Messages with status fmi2Discard (a step that could not be completed)",
            Category::Error => "Messages with status fmi2Error: why a call was rejected",
            Category::Fatal => "Messages with status fmi2Fatal",
            Category::Calls => "A trace of every FMI call (for debugging an importer; off unless named)",
        }
    }

    /// The category of an ordinary message with this status.
    pub fn of_status(status: fmi2Status) -> Category {
        match status {
            fmi2OK | fmi2Pending => Category::Events,
            fmi2Warning => Category::Warning,
            fmi2Discard => Category::Discard,
            fmi2Error => Category::Error,
            _ => Category::Fatal,
        }
    }

    fn from_name(name: &str) -> Option<Category> {
        CATEGORIES.into_iter().find(|c| c.name() == name)
    }
}

/// An FMI 3.0 importer's logger (`fmi3LogMessageCallback`): not variadic,
/// no instance name; the status codes are FMI 2.0's (both start fmiOK = 0).
pub type Fmi3LogMessage = unsafe extern "C" fn(
    environment: *mut std::ffi::c_void,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
);

/// Where messages go: an FMI 2.0 callback table, or an FMI 3.0 callback and
/// its instance environment.
#[derive(Clone, Copy)]
enum Sink {
    Fmi2(fmi2CallbackFunctions),
    Fmi3 { log_message: Option<Fmi3LogMessage>, environment: *mut std::ffi::c_void },
}

/// The importer's logger with the instance name and the categories switched on.
pub struct Logger {
    sink: Sink,
    instance_name: CString,
    enabled: [bool; CATEGORIES.len()],
}

impl Logger {
    pub fn new(callbacks: fmi2CallbackFunctions, instance_name: CString, logging_on: bool) -> Self {
        Self::with_sink(Sink::Fmi2(callbacks), instance_name, logging_on)
    }

    /// A logger for an FMI 3.0 instance (`fmi3Instantiate*`).
    pub fn new_fmi3(
        log_message: Option<Fmi3LogMessage>,
        environment: *mut std::ffi::c_void,
        instance_name: CString,
        logging_on: bool,
    ) -> Self {
        Self::with_sink(Sink::Fmi3 { log_message, environment }, instance_name, logging_on)
    }

    fn with_sink(sink: Sink, instance_name: CString, logging_on: bool) -> Self {
        let enabled = CATEGORIES.map(|c| match c {
            Category::Discard | Category::Error | Category::Fatal => true,
            Category::Calls => false,
            _ => logging_on,
        });
        Logger { sink, instance_name, enabled }
    }

    #[inline]
    pub fn is_on(&self, category: Category) -> bool {
        let connected = match self.sink {
            Sink::Fmi2(callbacks) => callbacks.logger.is_some(),
            Sink::Fmi3 { log_message, .. } => log_message.is_some(),
        };
        self.enabled[category as usize] && connected
    }

    /// Logs the text `message()` makes, if the category is on.
    #[inline]
    pub fn log_with(&self, status: fmi2Status, category: Category, message: impl FnOnce() -> String) {
        if self.is_on(category) {
            self.send(status, category, &message());
        }
    }

    /// Logs a message of the status's own category.
    pub fn log(&self, status: fmi2Status, message: &str) {
        let category = Category::of_status(status);
        if self.is_on(category) {
            self.send(status, category, message);
        }
    }

    #[inline]
    pub fn trace_call(&self, function: &str) {
        if self.is_on(Category::Calls) {
            self.send(fmi2OK, Category::Calls, function);
        }
    }

    fn send(&self, status: fmi2Status, category: Category, message: &str) {
        let category = CString::new(category.name()).unwrap_or_default();
        match self.sink {
            Sink::Fmi2(callbacks) => {
                let Some(logger) = callbacks.logger else { return };
                let text = CString::new(message.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
                // SAFETY: the logger was supplied by the importer for this instance. The
                // text is the format, with every `%` doubled, so no argument is read.
                unsafe {
                    logger(
                        callbacks.componentEnvironment,
                        self.instance_name.as_ptr(),
                        status,
                        category.as_ptr(),
                        text.as_ptr(),
                    );
                }
            }
            Sink::Fmi3 { log_message, environment } => {
                let Some(logger) = log_message else { return };
                // FMI 3.0 passes the message as text, not as a format.
                let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
                // SAFETY: the callback and environment were supplied by the importer for this instance.
                unsafe { logger(environment, status, category.as_ptr(), text.as_ptr()) };
            }
        }
    }

    /// `fmi2SetDebugLogging`: all categories when none is named; with names,
    /// on: exactly those, off: those off and the others as they were.
    /// An unknown name rejects the whole call and changes nothing.
    pub fn set_debug_logging(&mut self, on: bool, names: &[String]) -> Result<(), String> {
        if names.is_empty() {
            self.enabled = [on; CATEGORIES.len()];
            return Ok(());
        }
        let mut chosen = Vec::with_capacity(names.len());
        for name in names {
            match Category::from_name(name) {
                Some(c) => chosen.push(c),
                None => {
                    let known: Vec<&str> = CATEGORIES.iter().map(|c| c.name()).collect();
                    return Err(format!("unknown log category \"{name}\"; known: {}", known.join(", ")));
                }
            }
        }
        if on {
            self.enabled = [false; CATEGORIES.len()];
        }
        for c in chosen {
            self.enabled[c as usize] = on;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn logger(on: bool) -> Logger {
        // A non-variadic stand-in: it reads none of the variadic arguments.
        unsafe extern "C" fn ignore(
            _: fmi2ComponentEnvironment,
            _: fmi2String,
            _: fmi2Status,
            _: fmi2String,
            _: fmi2String,
        ) {
        }
        type Variadic =
            unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
        // SAFETY: the C calling convention passes the fixed arguments alike; `ignore` reads no others.
        let logger = unsafe { std::mem::transmute::<*const (), Variadic>(ignore as *const ()) };
        let callbacks = fmi2CallbackFunctions {
            logger: Some(logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        Logger::new(callbacks, CString::new("test").unwrap(), on)
    }

    #[test]
    fn logging_on_enables_all_but_the_call_trace() {
        let l = logger(true);
        assert!(CATEGORIES.iter().filter(|&&c| c != Category::Calls).all(|&c| l.is_on(c)));
        assert!(!l.is_on(Category::Calls));
        let off = logger(false);
        assert!(off.is_on(Category::Discard) && off.is_on(Category::Error) && off.is_on(Category::Fatal));
        assert!(!off.is_on(Category::Events) && !off.is_on(Category::Warning) && !off.is_on(Category::Calls));
    }

    #[test]
    fn categories_narrow_after_widening() {
        let mut l = logger(false);
        l.set_debug_logging(true, &[]).unwrap();
        assert!(CATEGORIES.iter().all(|&c| l.is_on(c)));
        l.set_debug_logging(true, &["logStatusError".into()]).unwrap();
        assert!(CATEGORIES.iter().all(|&c| l.is_on(c) == (c == Category::Error)), "narrowed from all on");
        l.set_debug_logging(true, &[]).unwrap();
        l.set_debug_logging(false, &["logCalls".into()]).unwrap();
        assert!(CATEGORIES.iter().all(|&c| l.is_on(c) == (c != Category::Calls)), "only the named one off");
        assert!(l.set_debug_logging(true, &["logStatusError".into(), "nonsense".into()]).is_err());
        assert!(CATEGORIES.iter().all(|&c| l.is_on(c) == (c != Category::Calls)), "a rejected call changes nothing");
    }

    #[test]
    fn nothing_is_formatted_when_off() {
        let l = logger(false);
        l.log_with(fmi2OK, Category::Events, || panic!("formatted although off"));
    }
}
