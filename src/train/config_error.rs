//! Why a training config was rejected ([`ConfigError`]): the one error type of the config and
//! of the tables it holds (`[prompts]`, `[curriculum]`), below all of them.

use crate::io::IoError;

/// Why a config was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The TOML does not parse or has an unknown field (the message names it).
    #[error("{source_name}: {message}")]
    Parse {
        /// The file, or `overrides`.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// An override is not `key=value`.
    #[error("override '{0}' is not key=value")]
    BadOverride(String),
    /// A value is outside its range.
    #[error("{field} = {value}: {why}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// The allowed range.
        why: String,
    },
    /// The config file cannot be read.
    #[error(transparent)]
    Io(#[from] IoError),
}

impl ConfigError {
    /// [`ConfigError::OutOfRange`] as an `Err`, for the checks of a config's fields.
    pub(super) fn out_of_range<T>(
        field: &'static str,
        value: String,
        why: &str,
    ) -> Result<T, ConfigError> {
        Err(ConfigError::OutOfRange {
            field,
            value,
            why: why.to_string(),
        })
    }
}
