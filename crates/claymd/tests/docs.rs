//! The reference documentation covers the configuration: every key of the resolved built-in
//! default and of every run configuration in `examples/` is documented in docs/config.md,
//! docs/friction.md or docs/clay.md (as `` `key` `` in a table or text, or as `key =` in a
//! documented example).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The leaf keys of a TOML table (arrays of tables walked into), as dotted paths.
fn keys(prefix: &str, v: &toml::Value, out: &mut BTreeSet<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                keys(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, x, out);
            }
        }
        toml::Value::Array(a) if !a.is_empty() && a.iter().all(toml::Value::is_table) => a.iter().for_each(|x| keys(prefix, x, out)),
        _ => {
            out.insert(prefix.to_string());
        }
    }
}

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            toml_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

#[test]
fn every_configuration_key_is_documented() {
    let root = repo();
    let mut all = BTreeSet::new();
    let default = claymd::config::LoadedConfig::builtin(&[]).unwrap().resolved_toml();
    keys("", &toml::Value::Table(default.parse().unwrap()), &mut all);
    let mut files = Vec::new();
    toml_files(&root.join("examples"), &mut files);
    for f in &files {
        let t: toml::Table = std::fs::read_to_string(f).unwrap().parse().unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        // sweep files are documented in docs/sweep.md
        if t.contains_key("axes") {
            continue;
        }
        keys("", &toml::Value::Table(t), &mut all);
    }
    let docs: String =
        ["config.md", "friction.md", "clay.md"].iter().map(|d| std::fs::read_to_string(root.join("docs").join(d)).unwrap()).collect();
    let documented =
        |leaf: &str| docs.contains(&format!("`{leaf}`")) || docs.lines().any(|l| l.trim_start().starts_with(&format!("{leaf} =")));
    let missing: Vec<&String> = all.iter().filter(|k| !documented(k.rsplit('.').next().unwrap())).collect();
    assert!(all.len() > 80, "read {} keys", all.len());
    assert!(missing.is_empty(), "keys used by the default or the examples but not in docs/config.md, friction.md or clay.md: {missing:?}");
}
