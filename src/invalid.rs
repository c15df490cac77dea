//! [`Invalid`]: a value out of range, as one line that names the field (relative to what was
//! checked: a force profile, a perturbation, a parameter set), the value and what was expected.
//! The caller puts it under its own path (the file and the field's JSON path).

/// A value out of range; the message names the field, the value and what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Invalid(pub String);
