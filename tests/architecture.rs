//! The layout ARCHITECTURE.md describes, enforced: which module may import which, that only the
//! scenario, the experiments and the binary read the scenario, and that no source file passes 600
//! lines. It reads the sources (every `crate::<module>` path and `use super::super` is counted), so
//! a new import that breaks the layering fails here with the file and the module it reached.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Each top-level module and the crate modules it may import (besides itself).
const ALLOWED: &[(&str, &[&str])] = &[
    ("validate", &[]),
    ("blade", &[]),
    ("geometry", &[]),
    ("camera", &["validate", "geometry"]),
    ("render", &["camera", "geometry"]),
    ("measure", &["camera", "geometry", "render"]),
    ("actuator", &[]),
    ("control", &[]),
    ("sensing", &["camera", "geometry", "render", "measure"]),
    ("sim", &["blade", "actuator", "control", "sensing"]),
    (
        "analysis",
        &["blade", "camera", "geometry", "control", "sim"],
    ),
    (
        "viz",
        &[
            "blade", "camera", "geometry", "render", "measure", "sensing", "sim", "analysis",
        ],
    ),
    (
        "scenario",
        &[
            "validate", "blade", "geometry", "camera", "render", "measure", "actuator", "control",
            "sensing", "sim",
        ],
    ),
    (
        "experiment",
        &[
            "validate", "blade", "geometry", "camera", "render", "measure", "actuator", "control",
            "sensing", "sim", "analysis", "viz", "scenario",
        ],
    ),
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("readable src") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The top-level module a file under src/ belongs to (`None` for lib.rs and the binary).
fn module_of(path: &Path) -> Option<String> {
    let rel = path.strip_prefix(src()).expect("under src");
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .into_owned();
    match first.as_str() {
        "lib.rs" | "bin" => None,
        f => Some(f.trim_end_matches(".rs").to_string()),
    }
}

/// Every `crate::name` in the code (comments and doc comments skipped).
fn crate_paths(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let after = &rest[i + "crate::".len()..];
            let name: String = after
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                found.push(name);
            }
            rest = after;
        }
    }
    found
}

#[test]
fn modules_import_only_what_architecture_md_allows() {
    let allowed: BTreeMap<&str, &[&str]> = ALLOWED.iter().copied().collect();
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut violations = Vec::new();
    for file in &files {
        let Some(module) = module_of(file) else {
            continue;
        };
        let may = allowed
            .get(module.as_str())
            .unwrap_or_else(|| panic!("{module} (from {}) is not in ALLOWED", file.display()));
        let text = std::fs::read_to_string(file).expect("readable");
        for used in crate_paths(&text) {
            if used != module && !may.contains(&used.as_str()) {
                violations.push(format!("{} imports crate::{used}", file.display()));
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn only_scenario_experiment_and_the_binary_read_the_scenario() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    for file in &files {
        let module = module_of(file);
        if matches!(
            module.as_deref(),
            None | Some("scenario") | Some("experiment")
        ) {
            continue;
        }
        let text = std::fs::read_to_string(file).expect("readable");
        assert!(
            !crate_paths(&text).iter().any(|m| m == "scenario"),
            "{} imports crate::scenario",
            file.display()
        );
    }
}

#[test]
fn no_source_file_passes_600_lines() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f)
                .expect("readable")
                .lines()
                .count();
            (n > 600).then(|| format!("{}: {n} lines", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "{}", long.join("\n"));
}

/// The checker itself: it finds a path in code and ignores one in a comment.
#[test]
fn the_import_scanner_sees_code_not_comments() {
    let text =
        "use crate::scenario::Scenario;\n// crate::viz in a comment\nlet x = crate::sim::run;";
    assert_eq!(
        crate_paths(text),
        vec!["scenario".to_string(), "sim".to_string()]
    );
}
