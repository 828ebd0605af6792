//! A scenario as a tree of dotted keys (`controller.smith-thesis.outer_gain`): reading and setting
//! one value by its key (the sweeps' grid and Monte Carlo, the Python module's `s[key] = value`),
//! and the keys that have moved, named in the error a file that still uses them gets.

use crate::validate::InvalidValue;

/// The value at dotted `key` of a scenario's tree; an error naming the key and the keys the
/// section has otherwise (or where the key moved to).
pub fn get<'a>(tree: &'a toml::Value, key: &str) -> Result<&'a toml::Value, InvalidValue> {
    let mut at = tree;
    let mut path = String::new();
    for part in key.split('.') {
        let table = at.as_table().ok_or_else(|| {
            InvalidValue::new(
                key,
                "a key below a value",
                format!("a key of the scenario ({path} is a value, not a section)"),
            )
        })?;
        at = table
            .get(part)
            .ok_or_else(|| unknown(key, &path, table.keys().map(String::as_str)))?;
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(part);
    }
    Ok(at)
}

/// Set dotted `key` of a scenario's tree to `value`, converting between integers and floats where
/// the key's type asks for it. A key the tree leaves out because it is not set (an optional
/// value, such as `controller.frame-lqg.model_delay_s`) may be set as a number within an existing
/// section; parsing the tree as a scenario then checks its name.
pub fn set(tree: &mut toml::Value, key: &str, value: &toml::Value) -> Result<(), InvalidValue> {
    let (section, last) = match key.rsplit_once('.') {
        Some((s, l)) => (Some(s), l),
        None => (None, key),
    };
    let table = match section {
        Some(s) => get_mut(tree, key, s)?,
        None => tree,
    };
    let table = table
        .as_table_mut()
        .ok_or_else(|| InvalidValue::new(key, value, "a key within a section of the scenario"))?;
    let converted = match (table.get(last), value) {
        (None, toml::Value::Integer(v)) => toml::Value::Float(*v as f64),
        (None, toml::Value::Float(_)) => value.clone(),
        (None, _) => {
            return Err(unknown(
                key,
                section.unwrap_or(""),
                table.keys().map(String::as_str),
            ))
        }
        (Some(toml::Value::Float(_)), toml::Value::Integer(v)) => toml::Value::Float(*v as f64),
        (Some(toml::Value::Integer(_)), toml::Value::Float(v)) if v.fract() == 0.0 => {
            toml::Value::Integer(*v as i64)
        }
        (Some(old), new) if old.type_str() == new.type_str() => new.clone(),
        (Some(old), new) => {
            return Err(InvalidValue::new(
                key,
                new,
                format!("a {} like the scenario's ({old})", old.type_str()),
            ))
        }
    };
    table.insert(last.to_string(), converted);
    Ok(())
}

/// The section at dotted `section` (the part of `key` before its last dot), for setting: checked
/// by [`get`] first, so its error names the key and what is there.
fn get_mut<'a>(
    tree: &'a mut toml::Value,
    key: &str,
    section: &str,
) -> Result<&'a mut toml::Value, InvalidValue> {
    get(tree, section).map_err(|e| InvalidValue {
        key: key.to_string(),
        ..e
    })?;
    Ok(section.split('.').fold(tree, |at, part| {
        at.get_mut(part).expect("the path was checked")
    }))
}

/// The error for a key that is not there: where it moved to, or what the section has.
fn unknown<'k>(key: &str, within: &str, keys: impl Iterator<Item = &'k str>) -> InvalidValue {
    if let Some(new) = moved(key) {
        return moved_error(key, &new);
    }
    let within = if within.is_empty() {
        "the scenario"
    } else {
        within
    };
    InvalidValue::new(
        key,
        "an unknown key",
        format!("a key of {within}: {}", keys.collect::<Vec<_>>().join(", ")),
    )
}

/// The error for a key that has moved.
pub(super) fn moved_error(old: &str, new: &str) -> InvalidValue {
    let (table, name) = new.rsplit_once('.').unwrap_or(("", new));
    InvalidValue::new(
        old,
        "a key that has moved",
        format!(
            "write it as {name} under [{table}] ({new}); each design's keys are in its own table"
        ),
    )
}

/// Where an old `[controller]` key of one flat table went: each design's keys are in
/// `[controller.<kind>]` without the design's prefix (`controller.wave_gain_fraction` is now
/// `controller.wave-absorbing.gain_fraction`; the thesis loop's `inner_gain_a_per_rad`,
/// `outer_gain`, `lag_zero_rad_s`, `lag_pole_rad_s` are in `[controller.smith-thesis]`).
pub fn moved(key: &str) -> Option<String> {
    let name = key.strip_prefix("controller.")?;
    const SMITH: [&str; 4] = [
        "inner_gain_a_per_rad",
        "outer_gain",
        "lag_zero_rad_s",
        "lag_pole_rad_s",
    ];
    if SMITH.contains(&name) {
        return Some(format!("controller.smith-thesis.{name}"));
    }
    const PREFIXES: [(&str, &str); 6] = [
        ("wave_", "wave-absorbing"),
        ("macneal_", "macneal-passive"),
        ("guerrant_", "guerrant-pd-ff"),
        ("blomquist_", "blomquist-dual"),
        ("lqg_", "lqg"),
        ("frame_", "frame-lqg"),
    ];
    PREFIXES.iter().find_map(|(prefix, table)| {
        let rest = name.strip_prefix(prefix)?;
        let default = toml::Value::try_from(super::ControllerSection::default()).ok()?;
        let known = default.get(*table)?.get(rest).is_some() || rest == "model_delay_s";
        known.then(|| format!("controller.{table}.{rest}"))
    })
}

/// The `[controller]` table of a scenario file holds only its own keys and the designs' tables
/// (the section flattens the tables in, so serde cannot deny an unknown key there itself).
pub(super) fn check_controller_keys(file: &toml::Value) -> Result<(), InvalidValue> {
    let Some(given) = file.get("controller").and_then(toml::Value::as_table) else {
        return Ok(());
    };
    let default = toml::Value::try_from(super::ControllerSection::default())
        .expect("the default controller section serialises");
    let known = default.as_table().expect("a table");
    for name in given.keys() {
        if !known.contains_key(name) {
            return Err(unknown(
                &format!("controller.{name}"),
                "controller",
                known.keys().map(String::as_str),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn old_flat_keys_name_their_new_place() {
        assert_eq!(
            moved("controller.wave_gain_fraction").as_deref(),
            Some("controller.wave-absorbing.gain_fraction")
        );
        assert_eq!(
            moved("controller.outer_gain").as_deref(),
            Some("controller.smith-thesis.outer_gain")
        );
        assert_eq!(
            moved("controller.frame_model_delay_s").as_deref(),
            Some("controller.frame-lqg.model_delay_s")
        );
        assert_eq!(moved("controller.wave_nonsense"), None);
        assert_eq!(moved("blade.outer_gain"), None);
    }

    #[test]
    fn set_converts_and_refuses_by_the_slot() {
        let mut t: toml::Value = toml::from_str("[a]\nx = 1.5\nn = 3\ns = \"w\"\n").expect("toml");
        set(&mut t, "a.x", &toml::Value::Integer(2)).expect("int into float");
        assert_eq!(t["a"]["x"], toml::Value::Float(2.0));
        set(&mut t, "a.n", &toml::Value::Float(4.0)).expect("whole float into int");
        assert_eq!(t["a"]["n"], toml::Value::Integer(4));
        let e = set(&mut t, "a.s", &toml::Value::Float(1.0)).expect_err("a float for a string");
        assert_eq!(e.key, "a.s");
        let e = set(&mut t, "b.x", &toml::Value::Float(1.0)).expect_err("no section b");
        assert!(e.allowed.contains("a"), "{e}");
        set(&mut t, "a.new", &toml::Value::Integer(1)).expect("an optional number");
        assert_eq!(t["a"]["new"], toml::Value::Float(1.0));
    }
}
