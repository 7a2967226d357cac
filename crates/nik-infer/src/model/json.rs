//! The metadata JSON read field by field, so that every error names the
//! field at fault (serde's derive would name only the first problem, and
//! not always its place).

use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use super::error::{invalid, newer_format};
use super::validate::format_2_field;
use super::{FORMAT_VERSION, METADATA_KEY, ModelError, ModelMeta, Normalisation};

/// Parses the `"nik"` JSON field by field, so errors name the field.
pub(crate) fn parse_meta(json: &str, path: &str) -> Result<ModelMeta, ModelError> {
    let value: Value = serde_json::from_str(json).map_err(|e| ModelError::Metadata {
        path: path.to_string(),
        message: format!("the `{METADATA_KEY}` entry is not valid JSON: {e}"),
    })?;
    let Value::Object(mut obj) = value else {
        return Err(ModelError::Metadata {
            path: path.to_string(),
            message: format!("the `{METADATA_KEY}` entry is not a JSON object"),
        });
    };
    // The version decides how to read the rest, so it goes first: a newer
    // file may have fields this nik does not know.
    let version = match obj.get("format_version") {
        None => return Err(invalid(path, "format_version", "missing")),
        Some(v) => v.as_u64().ok_or_else(|| {
            invalid(
                path,
                "format_version",
                format!("{v} is not a non-negative integer"),
            )
        })?,
    };
    if version > FORMAT_VERSION as u64 {
        let writer = match obj.get("nik_version").and_then(Value::as_str) {
            Some(v) => format!("nik {v}"),
            None => "unknown nik version".to_string(),
        };
        return Err(newer_format(path, version, writer));
    }
    let mut norm_obj = match obj.remove("normalisation") {
        Some(Value::Object(m)) => m,
        Some(other) => {
            return Err(invalid(
                path,
                "normalisation",
                format!("expected an object, found {}", kind(&other)),
            ));
        }
        None => return Err(invalid(path, "normalisation", "missing")),
    };
    let normalisation = Normalisation {
        input_mean: take(&mut norm_obj, "normalisation.", "input_mean", path)?,
        input_std: take(&mut norm_obj, "normalisation.", "input_std", path)?,
        output_mean: take(&mut norm_obj, "normalisation.", "output_mean", path)?,
        output_std: take(&mut norm_obj, "normalisation.", "output_std", path)?,
    };
    reject_unknown(&norm_obj, "normalisation.", path)?;
    let mut meta = ModelMeta {
        format_version: take(&mut obj, "", "format_version", path)?,
        nik_version: take(&mut obj, "", "nik_version", path)?,
        robot: take(&mut obj, "", "robot", path)?,
        urdf_sha256: take_optional(&mut obj, "urdf_sha256", path)?,
        target: take_optional(&mut obj, "target", path)?.unwrap_or_default(),
        layer_sizes: take(&mut obj, "", "layer_sizes", path)?,
        activation: take(&mut obj, "", "activation", path)?,
        output_mode: take(&mut obj, "", "output_mode", path)?,
        normalisation,
        seed: take(&mut obj, "", "seed", path)?,
        training: take_optional(&mut obj, "training", path)?,
        metrics: take_optional(&mut obj, "metrics", path)?,
        cold_start: take_optional(&mut obj, "cold_start", path)?,
    };
    reject_unknown(&obj, "", path)?;
    // nik wrote pose networks, cold-start tables, … under format 1 before
    // the number was raised: what the file holds is format 2.
    if meta.format_version == 1 && format_2_field(&meta).is_some() {
        meta.format_version = 2;
    }
    Ok(meta)
}

fn take<T: DeserializeOwned>(
    obj: &mut Map<String, Value>,
    prefix: &str,
    field: &str,
    path: &str,
) -> Result<T, ModelError> {
    let v = obj
        .remove(field)
        .ok_or_else(|| invalid(path, format!("{prefix}{field}"), "missing"))?;
    serde_json::from_value(v).map_err(|e| invalid(path, format!("{prefix}{field}"), e.to_string()))
}

/// A top-level field that may be absent (or null): `None` then.
fn take_optional<T: DeserializeOwned>(
    obj: &mut Map<String, Value>,
    field: &str,
    path: &str,
) -> Result<Option<T>, ModelError> {
    match obj.remove(field) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => serde_json::from_value(v)
            .map(Some)
            .map_err(|e| invalid(path, field, e.to_string())),
    }
}

fn reject_unknown(obj: &Map<String, Value>, prefix: &str, path: &str) -> Result<(), ModelError> {
    match obj.keys().next() {
        Some(k) => Err(invalid(
            path,
            format!("{prefix}{k}"),
            "unknown field (a typo, or a file from another program?)",
        )),
        None => Ok(()),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}
