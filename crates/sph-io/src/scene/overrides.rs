//! `--set key=value` overrides on the parsed TOML table.

use toml::{Table, Value};

/// Parse the value of an override as a TOML value (`1.5`, `[0.0, 1.0]`, `"sph"`, `true`);
/// text that is not a TOML value is taken as a string, so `--set scene.formulation=psph`
/// works without quotes.
///
/// ```
/// use sph_io::scene::parse_override_value;
/// assert_eq!(parse_override_value("2.5"), toml::Value::Float(2.5));
/// assert_eq!(parse_override_value("psph"), toml::Value::String("psph".into()));
/// ```
pub fn parse_override_value(text: &str) -> Value {
    let doc = format!("v = {text}");
    match doc.parse::<Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| Value::String(text.into())),
        Err(_) => Value::String(text.to_string()),
    }
}

/// Apply one `path=value` override. Path components are table keys or array indices
/// (`regions.0.rho`). Missing tables along the path are created (so `sph.xsph=0.5` works on
/// a scene without `[sph]`), a missing final key is added (the schema then rejects it if it
/// is not a key of that table), but an array index must exist and a path cannot descend
/// into a number or string. Errors name the path and what it lacks.
pub fn apply_override(table: &mut Table, set: &str) -> Result<(), String> {
    let (path, value) = set
        .split_once('=')
        .ok_or_else(|| "expected `key=value`".to_string())?;
    let path = path.trim();
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(format!(
            "`{path}` is not a dotted key path like `regions.0.rho`"
        ));
    }
    let parts: Vec<&str> = path.split('.').collect();
    let value = parse_override_value(value.trim());
    // Work on a moved-out table and put it back afterwards, even on error.
    let mut root = Value::Table(std::mem::take(table));
    let result = descend(&mut root, &parts, path, value);
    if let Value::Table(t) = root {
        *table = t;
    }
    result
}

fn descend(root: &mut Value, parts: &[&str], path: &str, value: Value) -> Result<(), String> {
    let mut node: &mut Value = root;
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        let so_far = parts[..=k].join(".");
        node = match node {
            Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), value);
                    return Ok(());
                }
                let next_is_index = parts[k + 1].parse::<usize>().is_ok();
                if !t.contains_key(*part) {
                    if next_is_index {
                        return Err(format!(
                            "unknown path `{path}`: the scene has no `{so_far}`"
                        ));
                    }
                    t.insert(part.to_string(), Value::Table(Table::new()));
                }
                t.get_mut(*part).expect("inserted above")
            }
            Value::Array(a) => {
                let i: usize = part.parse().map_err(|_| {
                    format!("unknown path `{path}`: `{}` is an array; expected an index, found `{part}`", parts[..k].join("."))
                })?;
                let len = a.len();
                let slot = a.get_mut(i).ok_or_else(|| {
                    format!(
                        "unknown path `{path}`: `{}` has {len} entr{} (indices 0..{len})",
                        parts[..k].join("."),
                        if len == 1 { "y" } else { "ies" }
                    )
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(format!(
                    "unknown path `{path}`: `{}` is a value, not a table",
                    parts[..k].join(".")
                ));
            }
        };
    }
    Ok(())
}

/// Apply overrides in order; the error carries the failing override and the message.
pub fn apply_overrides(table: &mut Table, sets: &[String]) -> Result<(), (String, String)> {
    for s in sets {
        apply_override(table, s).map_err(|m| (s.clone(), m))?;
    }
    Ok(())
}
