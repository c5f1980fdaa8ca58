//! A TOML document deserialized into a serde type, with the dotted key of
//! the first value that does not fit (for the scenario's sections and a
//! user loop's own).

use crate::error::Invalid;

/// A document deserialized into `T`, with the dotted key of the first value
/// that does not fit (fixed-length arrays must have exactly their length).
///
/// # Errors
/// `(key, message)`.
pub fn deserialize_doc<T: serde::de::DeserializeOwned>(doc: &toml::Table) -> Result<T, Invalid> {
    serde_path_to_error::deserialize(toml::Value::Table(doc.clone())).map_err(|e| {
        let key = e.path().to_string();
        let msg = e.inner().message().to_string();
        // serde's wording for an over-long array is obscure
        let msg = match msg.strip_prefix("invalid length ") {
            Some(rest) if rest.contains("expected fewer elements") => format!(
                "has {} elements, more than it takes",
                rest.split(',').next().unwrap_or("too many")
            ),
            _ => msg,
        };
        (if key == "." { String::new() } else { key }, msg)
    })
}
