//! The simulator's errors: a scenario that does not load ([`ScenarioError`]) and a run that
//! cannot finish ([`SimError`]).
//!
//! Both are typed down to their causes: a value outside its range carries the plant's one
//! [`RangeError`] (field, value, range) with the scenario key's path in front, and a run that
//! fails carries the plant's, the controller's or the integrator's own error as its source.
//! They sit below every module that loads or runs, so that none of those imports another to
//! name its errors.

use crate::integrator::IntegrationError;
use powershift_control::ConfigError;
use powershift_plant::{ParamError, PlantError, Range, RangeError, ShownValue};

/// A scenario that failed to load.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {path}: {}", os_words(.source))]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The text is not valid TOML (the parser's message carries line and column).
    #[error("{}", .0.to_string().trim_end())]
    Syntax(toml::de::Error),
    /// The resolved scenario could not be written back as TOML.
    #[error("{0}")]
    Serialize(toml::ser::Error),
    /// A key that the scenario format does not have.
    #[error("unknown key `{path}`{hint}")]
    UnknownKey {
        /// Dotted path of the key.
        path: String,
        /// The keys allowed there, if known.
        hint: String,
    },
    /// A value of the wrong type or form.
    #[error("`{path}`: {message}")]
    Form {
        /// Dotted path of the key.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A value outside its physical range: the range error of the key, whose full path is
    /// `prefix` followed by the error's field.
    #[error(
        "`{prefix}{}` = {} is outside the allowed range {}",
        .error.field,
        ShownValue(.error.value),
        .error.range
    )]
    OutOfRange {
        /// Dotted path of the key's table, with its trailing dot (`controller.`, `faults[2].`).
        prefix: String,
        /// The field (named as in its table), its value and its range.
        error: RangeError,
    },
    /// A value outside an allowed set that is not one interval (the gears; the start speeds
    /// the start gear allows, which depend on the machine).
    #[error("`{path}` = {} is outside the allowed range {allowed}", ShownValue(*.value))]
    NotAllowed {
        /// Dotted path of the key.
        path: String,
        /// The value.
        value: f64,
        /// The values allowed, in words.
        allowed: String,
    },
    /// A value that breaks a rule relating it to another value.
    #[error("`{path}` = {} breaks the rule: {rule}", ShownValue(*.value))]
    Rule {
        /// Dotted path of the key.
        path: String,
        /// The value.
        value: f64,
        /// The rule.
        rule: &'static str,
    },
    /// A required key is missing.
    #[error("missing key `{0}`")]
    Missing(String),
    /// A malformed `--set` argument.
    #[error("--set {arg}: {message}")]
    Set {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
    /// A malformed `--grid` argument.
    #[error("--grid {arg}: {message}")]
    Grid {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
}

impl ScenarioError {
    /// The error of `error`, a field of the table at `prefix` (with its trailing dot).
    pub fn out_of_range(prefix: &str, error: RangeError) -> Self {
        ScenarioError::OutOfRange {
            prefix: prefix.to_string(),
            error,
        }
    }

    /// The error of a controller, manager or driver configuration whose settings sit in the
    /// scenario's table at `prefix` (`controller.`, `manager.`, `driver.`): a setting out of
    /// range is named with that path; the model is the scenario's machine.
    pub fn of_config(prefix: &str, e: ConfigError) -> Self {
        match e {
            ConfigError::OutOfRange(e) => ScenarioError::out_of_range(prefix, e),
            ConfigError::Model(e) => ScenarioError::of_machine(e),
            ConfigError::Map(e) => ScenarioError::Form {
                path: format!("{prefix}{}", e.field),
                message: e.to_string(),
            },
            e => ScenarioError::Form {
                path: prefix.trim_end_matches('.').to_string(),
                message: e.to_string(),
            },
        }
    }

    /// The error of the scenario's machine parameters, named under `machine.`.
    pub fn of_machine(e: ParamError) -> Self {
        match e {
            ParamError::OutOfRange(e) => ScenarioError::out_of_range("machine.", e),
            ParamError::Relation { field, value, rule } => ScenarioError::Rule {
                path: format!("machine.{field}"),
                value,
                rule,
            },
        }
    }
}

/// Checks `value` against `range`, naming the key `prefix` + `field` in the error.
pub(crate) fn check(
    prefix: &str,
    field: &'static str,
    value: f64,
    range: Range,
) -> Result<(), ScenarioError> {
    RangeError::check(field, value, range).map_err(|e| ScenarioError::out_of_range(prefix, e))
}

/// A run that could not finish.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The plant rejected its parameters or a command.
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    /// The controller's settings are invalid.
    #[error("controller: {0}")]
    Controller(#[from] ConfigError),
    /// The driver model's settings are invalid.
    #[error("controller: driver: {0}")]
    Driver(#[source] ConfigError),
    /// The integrator failed.
    #[error("integration: {0}")]
    Integration(#[from] IntegrationError),
    /// Writing the trace failed.
    #[error("writing the trace: {0}")]
    Io(#[from] std::io::Error),
}

/// An operating-system error in words, without its number: `no such file or folder` for
/// `No such file or directory (os error 2)`. Errors that are not the system's keep their text.
pub fn os_words(e: &std::io::Error) -> String {
    use std::io::ErrorKind as K;
    if e.raw_os_error().is_none() {
        return e.to_string();
    }
    let words = match e.kind() {
        K::NotFound => "no such file or folder",
        K::PermissionDenied => "permission denied",
        K::AlreadyExists => "it already exists",
        K::NotADirectory => "a part of the path is a file, not a folder",
        K::IsADirectory => "it is a folder, not a file",
        K::DirectoryNotEmpty => "the folder is not empty",
        K::ReadOnlyFilesystem => "the file system is read-only",
        K::StorageFull => "no space left on the disk",
        K::QuotaExceeded => "the disk quota is exceeded",
        K::FileTooLarge => "the file is too large",
        K::InvalidFilename => "the file name is not valid here",
        K::CrossesDevices => "it would move the file to another file system",
        K::BrokenPipe => "the reader went away (broken pipe)",
        _ => {
            let s = e.to_string();
            return match s.rfind(" (os error ") {
                Some(i) => s[..i].to_string(),
                None => s,
            };
        }
    };
    words.to_string()
}

#[cfg(test)]
mod tests {
    #[test]
    fn os_errors_are_words_without_their_number() {
        let e = std::fs::read("/nonexistent/powershift/x").unwrap_err();
        assert_eq!(super::os_words(&e), "no such file or folder");
        let e = std::io::Error::other("a message of ours");
        assert_eq!(super::os_words(&e), "a message of ours");
        let e = std::io::Error::from_raw_os_error(5);
        assert!(
            !super::os_words(&e).contains("os error"),
            "{}",
            super::os_words(&e)
        );
    }
}
