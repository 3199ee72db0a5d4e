//! Logging through the host's callback (FMI 2.0 §2.1.5): the log categories, their switches
//! (fmi2SetDebugLogging) and the call of the variadic logger.

use crate::ffi::*;
use std::ffi::CString;

/// Log categories declared in the model description (FMI 2.0 §2.2.4) with their descriptions,
/// in the order of [`Category`].
pub static LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Mode changes, parameter resolution, scene summary, state save/restore",
    ),
    ("logStatusWarning", "Warnings"),
    (
        "logStatusError",
        "Errors: wrong call order, invalid parameters or inputs, failed steps",
    ),
    (
        "logStatusFatal",
        "Fatal errors: internal panics caught at the C boundary",
    ),
    ("logAll", "Everything"),
];

/// Index of the categories in [`LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    /// `logEvents`.
    Events = 0,
    /// `logStatusWarning`.
    Warning = 1,
    /// `logStatusError`.
    Error = 2,
    /// `logStatusFatal`.
    Fatal = 3,
}

/// The host's logger for one instance, with the instance name and the category switches.
pub struct Logger {
    name: CString,
    callback: Fmi2CallbackLogger,
    env: Fmi2ComponentEnvironment,
    logging_on: bool,
    categories: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    /// The logger of fmi2Instantiate's callbacks (none: nothing is logged): with `logging_on`
    /// every category is on, without it every category is off (FMI 2.0 §2.1.5).
    pub fn new(name: &str, callbacks: Option<Fmi2CallbackFunctions>, logging_on: bool) -> Logger {
        Logger {
            name: CString::new(name.replace('\0', "?")).unwrap_or_default(),
            callback: callbacks.and_then(|c| c.logger),
            env: callbacks.map_or(std::ptr::null_mut(), |c| c.component_environment),
            logging_on,
            categories: [logging_on; LOG_CATEGORIES.len()],
        }
    }

    /// Whether messages of `category` reach the host's logger (errors and fatal errors always
    /// do).
    pub fn enabled(&self, category: Category) -> bool {
        matches!(category, Category::Error | Category::Fatal)
            || (self.logging_on && self.categories[category as usize])
    }

    /// Send a message to the host's logger. Errors and fatal errors are always sent; other
    /// messages only with logging on and their category enabled (fmi2SetDebugLogging). The text
    /// goes as the argument of the format "%s", never as the format itself.
    pub fn log(&self, status: Fmi2Status, category: Category, msg: &str) {
        if !self.enabled(category) {
            return;
        }
        let Some(logger) = self.callback else { return };
        let cat = CString::new(LOG_CATEGORIES[category as usize].0).unwrap_or_default();
        let text = CString::new(msg.replace('\0', "?")).unwrap_or_default();
        // SAFETY: the host promised a valid logger; all strings are NUL-terminated and live
        // for the duration of the call.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                cat.as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            )
        };
    }

    /// Log an error from `func` and return fmi2Error.
    pub fn error(&self, func: &str, msg: &str) -> Fmi2Status {
        self.log(FMI2_ERROR, Category::Error, &format!("{func}: {msg}"));
        FMI2_ERROR
    }

    /// Log a fatal error from `func` and return fmi2Fatal.
    pub fn fatal(&self, func: &str, msg: &str) -> Fmi2Status {
        self.log(FMI2_FATAL, Category::Fatal, &format!("{func}: {msg}"));
        FMI2_FATAL
    }

    /// Log an event (`logEvents`).
    pub fn event(&self, msg: &str) {
        self.log(FMI2_OK, Category::Events, msg);
    }

    /// Log a warning (`logStatusWarning`).
    pub fn warning(&self, msg: &str) {
        self.log(FMI2_WARNING, Category::Warning, msg);
    }

    /// fmi2SetDebugLogging (FMI 2.0 §2.1.5): with no categories every category follows `on`;
    /// `on` with categories enables exactly the listed ones (every other category is switched
    /// off); off with categories switches the listed ones off and leaves the others. `logAll`
    /// stands for every category. Unknown names are an error naming them (the known ones still
    /// switch).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<(), String> {
        if categories.is_empty() {
            self.logging_on = on;
            self.categories = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        if on {
            self.categories = [false; LOG_CATEGORIES.len()];
        }
        let mut unknown = Vec::new();
        for c in categories {
            if c == "logAll" {
                self.categories = [on; LOG_CATEGORIES.len()];
            } else if let Some(i) = LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                self.categories[i] = on;
            } else {
                unknown.push(c.clone());
            }
        }
        self.logging_on = self.categories.iter().any(|&c| c);
        if unknown.is_empty() {
            Ok(())
        } else {
            let known: Vec<&str> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
            Err(format!(
                "unknown log categor{} {} (known: {})",
                if unknown.len() == 1 { "y" } else { "ies" },
                unknown.join(", "),
                known.join(", ")
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(cs: &[&str]) -> Vec<String> {
        cs.iter().map(|c| c.to_string()).collect()
    }

    /// Which of events and warnings reach the logger.
    fn shown(l: &Logger) -> (bool, bool) {
        (l.enabled(Category::Events), l.enabled(Category::Warning))
    }

    #[test]
    fn listed_categories_are_the_only_ones_enabled() {
        for at_instantiate in [false, true] {
            let mut l = Logger::new("t", None, at_instantiate);
            assert_eq!(shown(&l), (at_instantiate, at_instantiate));
            l.set_debug_logging(true, &names(&["logStatusWarning"]))
                .unwrap();
            assert_eq!(shown(&l), (false, true), "only the warnings");
            l.set_debug_logging(true, &names(&["logEvents"])).unwrap();
            assert_eq!(shown(&l), (true, false), "only the events");
            l.set_debug_logging(true, &[]).unwrap();
            assert_eq!(shown(&l), (true, true), "no categories: all of them");
            l.set_debug_logging(false, &names(&["logEvents"])).unwrap();
            assert_eq!(shown(&l), (false, true), "off for the listed ones only");
            l.set_debug_logging(false, &[]).unwrap();
            assert_eq!(shown(&l), (false, false));
            l.set_debug_logging(true, &names(&["logAll"])).unwrap();
            assert_eq!(shown(&l), (true, true));
            assert!(l.enabled(Category::Error) && l.enabled(Category::Fatal));
        }
        let mut l = Logger::new("t", None, false);
        assert!(l.enabled(Category::Error), "errors are always logged");
        let e = l
            .set_debug_logging(true, &names(&["logEvents", "nope"]))
            .unwrap_err();
        assert!(e.contains("nope"), "{e}");
        assert_eq!(shown(&l), (true, false), "the known name still switches");
    }
}
