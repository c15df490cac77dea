//! [`ScenarioError`]: why a scenario cannot run, always naming the file and the field; and the
//! JSON parsing that names the field path of a syntax or type error.

use std::path::{Path, PathBuf};

/// Why a scenario cannot run; always names the file and the field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("cannot read scenario {}: {error}", .path.display())]
    Io {
        /// Scenario file.
        path: PathBuf,
        /// OS error.
        error: std::io::Error,
    },
    /// JSON syntax, a wrong type, an unknown or missing field.
    #[error("{}: {message}", .path.display())]
    Parse {
        /// Scenario file.
        path: PathBuf,
        /// What serde said, prefixed with the field path.
        message: String,
    },
    /// A value out of range or inconsistent with the model.
    #[error("{}: {field}: {message}", .path.display())]
    Invalid {
        /// Scenario file.
        path: PathBuf,
        /// JSON path of the field.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The plant model failed to load or is not a planar chain.
    #[error("{}: plant.model: {message}", .path.display())]
    Model {
        /// Scenario file.
        path: PathBuf,
        /// MuJoCo's or the adapter's message.
        message: String,
    },
}

/// Parses JSON text into `T`, naming the field path of any error ([`ScenarioError::Parse`]
/// naming `path`).
///
/// # Errors
/// [`ScenarioError::Parse`].
pub fn parse_json<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
) -> Result<T, ScenarioError> {
    let parse = |message: String| ScenarioError::Parse {
        path: path.to_path_buf(),
        message,
    };
    let message = |e: serde_json::Error, path: &str| {
        let mut m = if path.is_empty() || path == "." {
            e.to_string()
        } else {
            format!("{path}: {e}")
        };
        if let Some(hint) = crate::model::params::json_number_hint(text, &e) {
            m.push_str("; ");
            m.push_str(hint);
        }
        m
    };
    if text.trim().is_empty() {
        return Err(parse(
            "the file is empty; expected a JSON scenario object".to_string(),
        ));
    }
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        // A syntax error inside a map ends the path in `?` (no key read yet): drop it.
        let path = e.path().to_string();
        let path = path.trim_end_matches('?').trim_end_matches('.').to_string();
        parse(message(e.into_inner(), &path))
    })?;
    // Trailing text after the object (what `serde_json::from_str` rejects).
    de.end().map_err(|e| parse(message(e, "")))?;
    Ok(value)
}
