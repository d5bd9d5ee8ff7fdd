//! The one error type of the workspace, and the checks that produce it.
//!
//! Every fallible constructor, fit and solve in `mbrl` returns [`Result`]. A bad argument
//! is reported with the name of the parameter and the value it had, so that
//! `CemConfig { elites: 0, .. }.build()` fails with
//! ``invalid parameter `elites` = 0: must be at least 1``.
//!
//! The `check_*` helpers are what the crates use to validate their configurations once,
//! when a solver is built:
//!
//! ```
//! use mbrl_core::error::{check_positive, check_unit_interval};
//!
//! assert!(check_positive("learning_rate", 0.1).is_ok());
//! let err = check_unit_interval("epsilon", 1.5).unwrap_err();
//! assert_eq!(
//!     err.to_string(),
//!     "invalid parameter `epsilon` = 1.5: must lie in [0, 1]"
//! );
//! ```

use std::fmt::Display;

/// Errors of the `mbrl` crates.
///
/// The enum is `#[non_exhaustive]`: match the variants you handle and keep a wildcard arm.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is outside its domain.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name, as in the config struct or the function signature.
        name: &'static str,
        /// The value it had, formatted.
        value: String,
        /// What the value must satisfy.
        reason: String,
    },
    /// A slice, matrix or dataset has the wrong dimension.
    #[error("dimension mismatch in `{name}`: expected {expected}, got {got}")]
    DimensionMismatch {
        /// What was measured (a parameter or data name).
        name: &'static str,
        /// The dimension required.
        expected: usize,
        /// The dimension given.
        got: usize,
    },
    /// Data holds a NaN or an infinity where finite numbers are required.
    #[error("non-finite value in `{name}` at index {index}: {value}")]
    NonFinite {
        /// The data's name.
        name: &'static str,
        /// The flat index of the first offending entry.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// An input that must hold at least one element is empty.
    #[error("`{name}` is empty")]
    Empty {
        /// The input's name.
        name: &'static str,
    },
    /// An operation needs a non-terminal state (planning, searching, acting).
    #[error("the state is terminal: {0}")]
    TerminalState(String),
    /// A model was used before it was fitted.
    #[error("the model is not fitted: call `fit` first")]
    NotFitted,
    /// An illegal move or action was given.
    #[error("illegal move: {0}")]
    IllegalMove(String),
    /// A numerical method failed (a matrix not positive definite even with jitter, an
    /// iteration that did not converge, every candidate cost non-finite).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// `Result<T, mbrl_core::Error>`.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An [`Error::InvalidParameter`] for `name` with `value`, explained by `reason`.
    pub fn invalid(name: &'static str, value: impl Display, reason: impl Into<String>) -> Self {
        Error::InvalidParameter {
            name,
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// An [`Error::DimensionMismatch`].
    pub fn dimension(name: &'static str, expected: usize, got: usize) -> Self {
        Error::DimensionMismatch {
            name,
            expected,
            got,
        }
    }

    /// An [`Error::Numerical`] with a message.
    pub fn numerical(message: impl Into<String>) -> Self {
        Error::Numerical(message.into())
    }
}

/// `Ok(())` if `value > 0` (NaN fails).
pub fn check_positive(name: &'static str, value: f64) -> Result<()> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(name, value, "must be positive and finite"))
    }
}

/// `Ok(())` if `value >= 0` and finite (NaN fails).
pub fn check_non_negative(name: &'static str, value: f64) -> Result<()> {
    if value >= 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            value,
            "must be non-negative and finite",
        ))
    }
}

/// `Ok(())` if `value` is finite.
pub fn check_finite(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(name, value, "must be finite"))
    }
}

/// `Ok(())` if `0 <= value <= 1`.
pub fn check_unit_interval(name: &'static str, value: f64) -> Result<()> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(Error::invalid(name, value, "must lie in [0, 1]"))
    }
}

/// `Ok(())` if `0 < value <= 1`.
pub fn check_open_unit_interval(name: &'static str, value: f64) -> Result<()> {
    if value > 0.0 && value <= 1.0 {
        Ok(())
    } else {
        Err(Error::invalid(name, value, "must lie in (0, 1]"))
    }
}

/// `Ok(())` if the count is at least `min`.
pub fn check_at_least(name: &'static str, value: usize, min: usize) -> Result<()> {
    if value >= min {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            value,
            format!("must be at least {min}"),
        ))
    }
}

/// `Ok(())` if `got == expected`, else [`Error::DimensionMismatch`].
pub fn check_dim(name: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(Error::dimension(name, expected, got))
    }
}

/// `Ok(())` if every entry is finite, else [`Error::NonFinite`] naming the first offender.
pub fn check_all_finite(name: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            name,
            index,
            value: values[index],
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_parameter_and_value() {
        let e = check_positive("dt", -0.1).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid parameter `dt` = -0.1: must be positive and finite"
        );
        let e = check_at_least("population", 0, 1).unwrap_err();
        assert!(e.to_string().contains("`population` = 0"));
        let e = check_all_finite("targets", &[1.0, f64::NAN]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "non-finite value in `targets` at index 1: NaN"
        );
    }

    #[test]
    fn nan_fails_every_range_check() {
        assert!(check_positive("x", f64::NAN).is_err());
        assert!(check_non_negative("x", f64::NAN).is_err());
        assert!(check_unit_interval("x", f64::NAN).is_err());
        assert!(check_open_unit_interval("x", f64::NAN).is_err());
        assert!(check_finite("x", f64::INFINITY).is_err());
    }

    #[test]
    fn interval_edges() {
        assert!(check_unit_interval("p", 0.0).is_ok());
        assert!(check_unit_interval("p", 1.0).is_ok());
        assert!(check_open_unit_interval("alpha", 0.0).is_err());
        assert!(check_open_unit_interval("alpha", 1.0).is_ok());
        assert!(check_dim("x0", 2, 3).is_err());
    }
}
