//! Settings given as JSON (a protocol file or dict, a decomposition dict) read strictly: a key
//! the layout does not have is an error, not a silently ignored typo. A key is known when the
//! value read back and written again still has it (the layouts write every field they read).

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::error::{Setting, SpecError};

/// Reads `value` as a `T`, refusing keys that `T` does not have (at any depth).
pub fn from_value<T: DeserializeOwned + Serialize>(value: Value, setting: Setting) -> Result<T, SpecError> {
    let parsed: T = serde_json::from_value(value.clone()).map_err(|e| SpecError::Invalid { setting, error: e.into() })?;
    let written = serde_json::to_value(&parsed).map_err(|e| SpecError::Invalid { setting, error: e.into() })?;
    match unknown_key(&value, &written, "") {
        Some((key, known)) => Err(SpecError::UnknownKey { setting, file: None, key, known }),
        None => Ok(parsed),
    }
}

/// The first key of `given` that `written` lacks, as a dotted path, with the keys known there.
fn unknown_key(given: &Value, written: &Value, path: &str) -> Option<(String, Vec<String>)> {
    match (given, written) {
        (Value::Object(g), Value::Object(w)) => g.iter().find_map(|(key, value)| {
            let here = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
            match w.get(key) {
                None => Some((here, w.keys().cloned().collect())),
                Some(inner) => unknown_key(value, inner, &here),
            }
        }),
        (Value::Array(g), Value::Array(w)) => g.iter().zip(w).enumerate().find_map(|(i, (a, b))| unknown_key(a, b, &format!("{path}[{i}]"))),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::decomposition::DecompositionParams;
    use crate::protocol::Protocol;

    #[test]
    fn a_misspelt_key_is_named_with_the_known_ones() {
        let given = serde_json::json!({"backend": "vhacd", "resolutoin": 64});
        let e = from_value::<DecompositionParams>(given, Setting::Decomposition).unwrap_err();
        let SpecError::UnknownKey { key, known, .. } = &e else { panic!("{e}") };
        assert_eq!(key, "resolutoin");
        assert!(known.contains(&"resolution".to_string()), "{known:?}");
    }

    #[test]
    fn nested_keys_are_checked_and_valid_layouts_pass() {
        let mut protocol = serde_json::to_value(Protocol::preset("lift").unwrap()).unwrap();
        assert_eq!(from_value::<Protocol>(protocol.clone(), Setting::Protocol).unwrap(), Protocol::preset("lift").unwrap());
        protocol["physics"]["timestpe"] = serde_json::json!(0.001);
        let e = from_value::<Protocol>(protocol, Setting::Protocol).unwrap_err().to_string();
        assert!(e.contains("\"physics.timestpe\""), "{e}");
    }
}
