//! Error types of the wrapper and of user callbacks.

use std::fmt;

/// What a user callback returns when it cannot produce a value.
///
/// * [`CallbackError::Recoverable`] is reported to IDA as `+1`: IDA treats it
///   as a convergence failure, cuts the step (by a factor 4) and tries again.
///   For the root function IDA has no recoverable case; there it ends the
///   integration like `Fatal` (see [`crate::Ida::set_roots`]).
/// * [`CallbackError::Fatal`] is reported to IDA as `-1`: IDA stops, and the
///   wrapper call that was running (`solve`, `calc_ic`) returns
///   [`Error::Callback`] carrying the message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CallbackError {
    /// Retry with a smaller step (for example: the trial point left the domain
    /// where the model is defined).
    Recoverable,
    /// Give up; the message is handed back in [`Error::Callback`].
    Fatal(String),
}

impl fmt::Display for CallbackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CallbackError::Recoverable => f.write_str("recoverable callback failure"),
            CallbackError::Fatal(m) => write!(f, "fatal callback failure: {m}"),
        }
    }
}

impl std::error::Error for CallbackError {}

/// Everything that can go wrong in the wrapper.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A SUNDIALS function returned a failure flag.
    #[error("{function} failed with {flag_name} ({flag}): {message}")]
    Ida {
        /// Name of the SUNDIALS function that failed, e.g. `"IDASolve"`.
        function: &'static str,
        /// The flag it returned (negative).
        flag: i32,
        /// `IDAGetReturnFlagName` (or `IDAGetLinReturnFlagName`) of `flag`.
        flag_name: String,
        /// The last text IDA sent to its error handler during the call, plus
        /// IDA's current time when it is known.
        message: String,
    },
    /// A callback returned [`CallbackError::Fatal`] (or, for the root function,
    /// [`CallbackError::Recoverable`], which IDA cannot recover from).
    #[error("{callback} callback failed at t = {t}: {message}")]
    Callback {
        /// Which callback: `"residual"`, `"jacobian"` or `"roots"`.
        callback: &'static str,
        /// The message given to `Fatal`.
        message: String,
        /// The time at which the callback was evaluated.
        t: f64,
    },
    /// A callback panicked; the panic was caught and IDA was told to stop.
    #[error("{callback} callback panicked: {message}")]
    Panic {
        /// Which callback: `"residual"`, `"jacobian"` or `"roots"`.
        callback: &'static str,
        /// The panic payload when it was a string, else a placeholder.
        message: String,
    },
    /// Bad arguments (length mismatch, invalid sparsity pattern...).
    #[error("invalid argument: {0}")]
    Invalid(String),
    /// A SUNDIALS constructor returned NULL (out of memory or rejected input).
    #[error("{function} returned NULL")]
    Null {
        /// Name of the constructor, e.g. `"N_VNew_Serial"`.
        function: &'static str,
    },
}
