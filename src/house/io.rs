//! Reading and writing `HouseSpec` JSON files, with errors that name the file, field and value.

use super::spec::{HouseSpec, SCHEMA_VERSION};
use std::path::Path;

/// Why a house file could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SpecError {
    /// The file could not be read.
    #[error("{path}: cannot read house file: {error}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        error: std::io::Error,
    },
    /// Not valid JSON, truncated, or a field has the wrong type.
    #[error("{path}: malformed house JSON: {message}")]
    Malformed {
        /// The file.
        path: String,
        /// serde_json's message (with line and column).
        message: String,
    },
    /// `schema_version` is missing or not one this version reads.
    #[error("{path}: field schema_version = {found} is not supported (this promptnav reads {SCHEMA_VERSION})")]
    Schema {
        /// The file.
        path: String,
        /// What was found.
        found: String,
    },
    /// A field holds a value outside its domain.
    #[error("{path}: field {field} = {value}: {why}")]
    Invalid {
        /// The file.
        path: String,
        /// Field path, e.g. `objects[3].category`.
        field: String,
        /// The value found.
        value: String,
        /// What is wrong.
        why: String,
    },
}

/// Parses house JSON text; `path` names the source in errors.
///
/// # Errors
/// Malformed or truncated JSON, a missing/unknown `schema_version`, or a structurally invalid
/// house (no rooms, a room polygon with fewer than 4 vertices).
pub fn parse_spec(text: &str, path: &str) -> Result<HouseSpec, SpecError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| SpecError::Malformed {
            path: path.to_string(),
            message: e.to_string(),
        })?;
    match value.get("schema_version") {
        Some(serde_json::Value::Number(n)) if n.as_u64() == Some(SCHEMA_VERSION as u64) => {}
        other => {
            return Err(SpecError::Schema {
                path: path.to_string(),
                found: other.map_or("(missing)".to_string(), |v| v.to_string()),
            })
        }
    }
    let spec: HouseSpec = serde_json::from_str(text).map_err(|e| SpecError::Malformed {
        path: path.to_string(),
        message: e.to_string(),
    })?;
    let invalid = |field: String, value: String, why: &str| SpecError::Invalid {
        path: path.to_string(),
        field,
        value,
        why: why.to_string(),
    };
    if spec.rooms.is_empty() {
        return Err(invalid(
            "rooms".into(),
            "[]".into(),
            "a house needs at least one room",
        ));
    }
    for (i, r) in spec.rooms.iter().enumerate() {
        if r.polygon.len() < 4 {
            return Err(invalid(
                format!("rooms[{i}].polygon"),
                format!("{} vertices", r.polygon.len()),
                "a rectilinear room needs at least 4 vertices",
            ));
        }
    }
    let lib = super::assets::AssetLibrary::builtin();
    for (i, o) in spec.objects.iter().enumerate() {
        if lib.category(&o.category).is_none() {
            return Err(invalid(
                format!("objects[{i}].category"),
                o.category.clone(),
                "not a category of the asset library",
            ));
        }
        if o.parts.is_empty() {
            return Err(invalid(
                format!("objects[{i}].parts"),
                "[]".into(),
                "an object needs parts",
            ));
        }
    }
    Ok(spec)
}

/// Reads a house JSON file.
///
/// # Errors
/// As [`parse_spec`], or the file cannot be read.
pub fn load_spec(path: &Path) -> Result<HouseSpec, SpecError> {
    let text = std::fs::read_to_string(path).map_err(|error| SpecError::Io {
        path: path.display().to_string(),
        error,
    })?;
    parse_spec(&text, &path.display().to_string())
}

/// The canonical JSON text of a house (pretty-printed, deterministic).
pub fn to_json(spec: &HouseSpec) -> String {
    let mut s = serde_json::to_string_pretty(spec).expect("HouseSpec serialises");
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::fixture;

    #[test]
    fn round_trip_and_bad_files() {
        let h = fixture::two_rooms();
        let text = to_json(&h);
        assert_eq!(parse_spec(&text, "h.json").unwrap(), h);
        let e = parse_spec(&text[..text.len() / 2], "h.json").unwrap_err();
        assert!(
            e.to_string().starts_with("h.json: malformed house JSON"),
            "{e}"
        );
        let v7 = text.replace("\"schema_version\": 1", "\"schema_version\": 7");
        let e = parse_spec(&v7, "h.json").unwrap_err();
        assert_eq!(
            e.to_string(),
            "h.json: field schema_version = 7 is not supported (this promptnav reads 1)"
        );
        let mut unknown = h.clone();
        crate::house::fixture::with_box(
            &mut unknown,
            "Unicorn",
            1,
            1.0,
            1.0,
            0.0,
            [0.1; 3],
            [1.0; 4],
        );
        let e = parse_spec(&to_json(&unknown), "h.json").unwrap_err();
        assert_eq!(
            e.to_string(),
            "h.json: field objects[0].category = Unicorn: not a category of the asset library"
        );
        let wrong_type = text.replace("\"wall_height_m\": 2.6", "\"wall_height_m\": \"tall\"");
        let e = parse_spec(&wrong_type, "h.json").unwrap_err();
        assert!(
            e.to_string().contains("wall_height_m") || e.to_string().contains("line"),
            "{e}"
        );
    }
}
