//! From scenario text to a TOML table: the syntax, the `--set` overrides applied to the table,
//! and the errors of the typed sections said with the key's dotted path.

use crate::error::ScenarioError;

/// The TOML table of `text` with the overrides `sets` applied, and the keys they set.
pub(super) fn table(
    text: &str,
    sets: &[String],
) -> Result<(toml::Table, Vec<String>), ScenarioError> {
    let mut table: toml::Table = toml::from_str(text).map_err(ScenarioError::Syntax)?;
    let keys = sets
        .iter()
        .map(|s| apply_set(&mut table, s))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((table, keys))
}

/// A typed section's error as the file's keys say it: unknown and missing keys with their full
/// path, a wrong type in the file's words.
pub(super) fn classify_serde_error(
    e: serde_path_to_error::Error<toml::de::Error>,
) -> ScenarioError {
    let path = e.path().to_string();
    let inner = e.into_inner();
    let msg = inner.message().to_string();
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        let (key, hint) = rest.split_once('`').unwrap_or((rest, ""));
        let full = if path.ends_with(key) {
            path.clone()
        } else if path == "." || path.is_empty() {
            key.to_string()
        } else {
            format!("{path}.{key}")
        };
        let hint = hint.trim_start_matches(',').trim();
        let hint = if hint.is_empty() {
            String::new()
        } else {
            format!("; {hint}")
        };
        return ScenarioError::UnknownKey { path: full, hint };
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let key = rest.split('`').next().unwrap_or(rest);
        let full = if path == "." || path.is_empty() {
            key.to_string()
        } else {
            format!("{path}.{key}")
        };
        return ScenarioError::Missing(full);
    }
    // Say it in the words of the file, not of Rust's types.
    let mut message = msg
        .replace("expected f64", "expected a number")
        .replace("expected i64", "expected a whole number");
    if let Some(i) = message.find("expected struct ") {
        message.truncate(i);
        message.push_str("expected a table");
    }
    ScenarioError::Form { path, message }
}

/// Applies one `--set key.path=value` to the table and returns the key. The value is read as
/// a TOML value (`3.5`, `true`, `"text"`, `[[0, 1], [2, 3]]`); a bare word is taken as a
/// string; nothing (`--set key.path=`) unsets the key, so that its default applies.
fn apply_set(table: &mut toml::Table, arg: &str) -> Result<String, ScenarioError> {
    let err = |message: String| ScenarioError::Set {
        arg: arg.to_string(),
        message,
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| err("expected key=value".into()))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
        return Err(err("the key is empty or has an empty part".into()));
    }
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    if raw.trim().is_empty() {
        let (last, path) = parts.split_last().unwrap_or((&"", &[]));
        let mut cur = &mut *table;
        for p in path {
            cur = match cur.get_mut(*p) {
                Some(toml::Value::Table(t)) => t,
                _ => {
                    return Err(err(format!(
                        "the scenario has no key `{key}` to unset (an empty value unsets a key)"
                    )));
                }
            };
        }
        if cur.remove(*last).is_none() {
            return Err(err(format!(
                "the scenario has no key `{key}` to unset (an empty value unsets a key)"
            )));
        }
        return Ok(parts.join("."));
    }
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").ok_or_else(|| err("no value".into()))?,
        // A bare word (not a number) is a string: `--set controller.kind=hold`.
        Err(_)
            if raw.trim().chars().next().is_some_and(|c| c.is_alphabetic())
                && raw
                    .trim()
                    .chars()
                    .all(|c| c.is_alphanumeric() || "-_".contains(c)) =>
        {
            toml::Value::String(raw.trim().to_string())
        }
        Err(e) => {
            return Err(err(format!(
                "the value is not a TOML value: {}",
                e.message()
            )));
        }
    };
    let mut cur = table;
    for (i, part) in parts.iter().enumerate() {
        if i + 1 == parts.len() {
            cur.insert(part.to_string(), value);
            return Ok(parts.join("."));
        }
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(err(format!("`{}` is not a table", parts[..=i].join(".")))),
        };
    }
    Ok(parts.join("."))
}
