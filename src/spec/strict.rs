//! Settings given as JSON (a protocol file or dict, a decomposition dict) read strictly: a key
//! the layout does not have is an error, not a silently ignored typo. A key is known when the
//! value read back and written again still has it: the layouts write every field they read, and
//! an optional setting that mjgrasp leaves out of its own output when unset
//! ([`crate::layout::unset`]) is written as `null` here, so that `null` reads as left out and the
//! known keys are all listed.

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::error::{Setting, SpecError};
use crate::layout::with_every_key;

/// Reads `value` as a `T`, refusing keys that `T` does not have (at any depth).
pub fn from_value<T: DeserializeOwned + Serialize>(value: Value, setting: Setting) -> Result<T, SpecError> {
    let invalid = |e: serde_json::Error| SpecError::Invalid { setting, error: e.into() };
    let parsed: T = serde_json::from_value(value.clone()).map_err(invalid)?;
    let written = with_every_key(|| serde_json::to_value(&parsed)).map_err(invalid)?;
    if let Some((path, known)) = unknown_key(&value, &written, &[]) {
        return Err(SpecError::UnknownKey { setting, file: None, key: dotted(&path), known });
    }
    Ok(parsed)
}

/// One step into a JSON value.
#[derive(Debug, Clone)]
enum Step {
    Key(String),
    Index(usize),
}

/// The first key of `given` that `written` lacks, as a path, with the keys known there.
fn unknown_key(given: &Value, written: &Value, path: &[Step]) -> Option<(Vec<Step>, Vec<String>)> {
    let deeper = |step: Step| [path, &[step]].concat();
    match (given, written) {
        (Value::Object(g), Value::Object(w)) => g.iter().find_map(|(key, value)| match w.get(key) {
            None => Some((deeper(Step::Key(key.clone())), w.keys().cloned().collect())),
            Some(inner) => unknown_key(value, inner, &deeper(Step::Key(key.clone()))),
        }),
        (Value::Array(g), Value::Array(w)) => g.iter().zip(w).enumerate().find_map(|(i, (a, b))| unknown_key(a, b, &deeper(Step::Index(i)))),
        _ => None,
    }
}

fn dotted(path: &[Step]) -> String {
    path.iter().fold(String::new(), |mut s, step| {
        match step {
            Step::Key(key) if s.is_empty() => s.push_str(key),
            Step::Key(key) => s.push_str(&format!(".{key}")),
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
        s
    })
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

    #[test]
    fn an_optional_setting_given_as_null_reads_as_left_out() {
        let mut protocol = serde_json::to_value(Protocol::preset("acronym").unwrap()).unwrap();
        assert_eq!(protocol["physics"]["max_hull_vertices"], 32, "the preset caps its parts");
        protocol["physics"]["max_hull_vertices"] = Value::Null;
        protocol["physics"]["noslip_iterations"] = Value::Null;
        let read = from_value::<Protocol>(protocol, Setting::Protocol).unwrap();
        assert_eq!(read.physics.max_hull_vertices, None);
        assert_eq!(read.physics.noslip_iterations, None);
    }

    #[test]
    fn the_known_keys_include_unset_optional_settings() {
        let mut protocol = serde_json::to_value(Protocol::preset("acronym").unwrap()).unwrap();
        assert!(protocol["physics"].get("solver_iterations").is_none(), "mjgrasp's own output leaves unset options out");
        protocol["physics"]["solver_iteration"] = serde_json::json!(50);
        let e = from_value::<Protocol>(protocol, Setting::Protocol).unwrap_err();
        let SpecError::UnknownKey { key, known, .. } = &e else { panic!("{e}") };
        assert_eq!(key, "physics.solver_iteration");
        for optional in ["solver_iterations", "noslip_iterations", "max_hull_vertices"] {
            assert!(known.contains(&optional.to_string()), "{optional} missing from {known:?}");
        }
    }

    #[test]
    fn a_misspelt_key_given_as_null_is_still_refused() {
        let preset = serde_json::to_value(Protocol::preset("acronym").unwrap()).unwrap();
        for (path, misspelt) in [(&["physics"][..], "max_hull_vertice"), (&["stages", "1"][..], "amplitde")] {
            let mut protocol = preset.clone();
            let parent = path.iter().fold(&mut protocol, |v, key| match key.parse::<usize>() {
                Ok(i) => &mut v[i],
                Err(_) => &mut v[*key],
            });
            parent[misspelt] = Value::Null;
            let e = from_value::<Protocol>(protocol, Setting::Protocol).unwrap_err().to_string();
            assert!(e.contains(misspelt), "{e}");
        }
    }
}
