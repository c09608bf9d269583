//! Dotted `--set key.path=value` overrides of a parsed TOML table.

/// Apply a `key.path=value` override to a TOML table. The value is read as TOML
/// (`2000`, `0.5`, `"text"`, `[1, 2]`, `true`); a bare word that is not TOML is a string.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> std::result::Result<(), String> {
    let (path, value) = assignment.split_once('=').ok_or_else(|| format!("--set {assignment}: expected key.path=value"))?;
    let path = path.trim();
    let value = value.trim();
    if path.is_empty() || path.split('.').any(|k| k.is_empty()) {
        return Err(format!("--set {assignment}: empty key in path"));
    }
    let parsed: toml::Value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("key v"),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let keys: Vec<&str> = path.split('.').collect();
    let mut cur = table;
    for (n, k) in keys.iter().enumerate() {
        // `name[i]` selects table i of an array of tables (e.g. `stage[2].friction.mu`)
        let (name, index) = match k.strip_suffix(']').and_then(|x| x.split_once('[')) {
            Some((name, i)) => {
                (name, Some(i.parse::<usize>().map_err(|_| format!("--set {assignment}: `{k}`: the index must be a number"))?))
            }
            None => (*k, None),
        };
        let last = n + 1 == keys.len();
        if last && index.is_none() {
            cur.insert(name.to_string(), parsed);
            return Ok(());
        }
        let whole = keys[..=n].join(".");
        let entry = match index {
            Some(i) => {
                let arr = cur
                    .get_mut(name)
                    .and_then(|v| v.as_array_mut())
                    .ok_or_else(|| format!("--set {assignment}: `{name}` is not an array of tables"))?;
                let len = arr.len();
                let v = arr.get_mut(i).ok_or_else(|| format!("--set {assignment}: `{whole}`: index out of range (it has {len})"))?;
                if last {
                    *v = parsed;
                    return Ok(());
                }
                v
            }
            None => cur.entry(name.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new())),
        };
        cur = entry.as_table_mut().ok_or_else(|| format!("--set {assignment}: `{whole}` is not a table"))?;
    }
    Ok(())
}
