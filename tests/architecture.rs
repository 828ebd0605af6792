//! The layout ARCHITECTURE.md describes, enforced: which module may import which, that only the
//! scenario, the experiments and the binary read the scenario, that the files of one folder import
//! each other without a circle, that no file passes 600 lines and no function 120 in `src/`,
//! `tests/`, `benches/`, `examples/` and `python/src/`. It reads
//! the sources (every `crate::<module>` path and `use super::super` is counted), so a new import
//! that breaks the layering fails here with the file and the module it reached.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Each top-level module and the crate modules it may import (besides itself).
/// `validate`, the ground floor, is open to every module.
const ALLOWED: &[(&str, &[&str])] = &[
    ("validate", &[]),
    ("cv", &["validate"]),
    ("blade", &["validate"]),
    ("geometry", &["validate"]),
    ("camera", &["validate", "geometry", "cv"]),
    ("render", &["validate", "camera", "geometry"]),
    (
        "measure",
        &["validate", "camera", "geometry", "render", "cv"],
    ),
    (
        "calibrate",
        &["validate", "camera", "geometry", "render", "measure", "cv"],
    ),
    ("actuator", &["validate"]),
    ("identify", &["validate"]),
    ("control", &["validate"]),
    (
        "sensing",
        &["validate", "camera", "geometry", "render", "measure"],
    ),
    (
        "sim",
        &["validate", "blade", "actuator", "control", "sensing"],
    ),
    (
        "analysis",
        &["validate", "blade", "camera", "geometry", "control", "sim"],
    ),
    (
        "viz",
        &[
            "validate", "blade", "camera", "geometry", "render", "measure", "sensing", "sim",
            "analysis", "identify",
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
            "validate",
            "blade",
            "geometry",
            "camera",
            "render",
            "measure",
            "actuator",
            "control",
            "sensing",
            "sim",
            "analysis",
            "viz",
            "scenario",
            "calibrate",
            "identify",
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

/// Every Rust file the size rules hold for: the library and binary, the integration tests, the
/// benches, the examples and the Python module's Rust, each with its path from the repository.
fn all_rust_files() -> Vec<(String, PathBuf)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "tests", "benches", "examples", "python/src"] {
        rust_files(&root.join(dir), &mut files);
    }
    files
        .into_iter()
        .map(|f| {
            let rel = f
                .strip_prefix(root)
                .expect("under the repository")
                .to_string_lossy()
                .replace('\\', "/");
            (rel, f)
        })
        .collect()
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
    let long: Vec<String> = all_rust_files()
        .iter()
        .filter_map(|(rel, f)| {
            let n = std::fs::read_to_string(f)
                .expect("readable")
                .lines()
                .count();
            (n > 600).then(|| format!("{rel}: {n} lines"))
        })
        .collect();
    assert!(long.is_empty(), "{}", long.join("\n"));
}

/// A file's code outside its unit tests (`#[cfg(test)] mod tests` and what follows it), comments
/// dropped: what the file's own module imports. Tests may reach further than the module does.
fn code_outside_tests(text: &str) -> String {
    let end = text.find("#[cfg(test)]\nmod tests").unwrap_or(text.len());
    text[..end]
        .lines()
        .map(|line| line.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The sibling modules a file names through any of `prefixes` (`super::` as deep as the file
/// sits below the folder, `crate::<folder path>::`), also inside `{a, b::c}` groups, for names
/// among `siblings`, the file's own module excluded.
fn sibling_imports(code: &str, prefixes: &[String], me: &str, siblings: &[String]) -> Vec<String> {
    let mut found = Vec::new();
    let mut note = |name: &str| {
        if name != me && siblings.iter().any(|s| s == name) && !found.iter().any(|f| f == name) {
            found.push(name.to_string());
        }
    };
    let word = |s: &str| -> String {
        s.trim()
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    for prefix in prefixes {
        for (i, _) in code.match_indices(prefix.as_str()) {
            let before = &code[..i];
            let after = &code[i + prefix.len()..];
            // Exactly this deep: not the tail of a longer `super::super::` chain, nor its head.
            let deeper = before.ends_with("super::") || after.starts_with("super::");
            if !deeper {
                if let Some(group) = after.strip_prefix('{') {
                    let inner = &group[..group.find('}').unwrap_or(group.len())];
                    for part in inner.split(',') {
                        note(&word(part));
                    }
                } else {
                    note(&word(after));
                }
            }
        }
    }
    found
}

/// The files and sub-folders of each folder under src/ (its modules), each with the siblings it
/// imports. `mod.rs` (and `lib.rs`) is the folder's facade, which declares and re-exports its
/// modules, and is left out; a sub-folder's imports are those of all its files. At src/ itself
/// the modules are the crate's top-level ones and their imports `crate::` paths.
fn folder_graphs() -> Vec<(PathBuf, BTreeMap<String, Vec<String>>)> {
    let mut folders = vec![src()];
    let mut out = Vec::new();
    while let Some(dir) = folders.pop() {
        let mut modules: Vec<(String, Vec<PathBuf>)> = Vec::new();
        for entry in std::fs::read_dir(&dir).expect("readable folder") {
            let path = entry.expect("entry").path();
            let name = |p: &Path| p.file_stem().expect("name").to_string_lossy().into_owned();
            if path.is_dir() {
                let mut files = Vec::new();
                rust_files(&path, &mut files);
                modules.push((name(&path), files));
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == "rs")
                && !matches!(name(&path).as_str(), "mod" | "lib" | "main")
            {
                modules.push((name(&path), vec![path]));
            }
        }
        let folder_path = dir
            .strip_prefix(src())
            .expect("under src")
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join("::");
        let crate_prefix = if folder_path.is_empty() {
            "crate::".to_string()
        } else {
            format!("crate::{folder_path}::")
        };
        let siblings: Vec<String> = modules.iter().map(|(m, _)| m.clone()).collect();
        let mut graph = BTreeMap::new();
        for (name, files) in &modules {
            let mut imports = Vec::new();
            for file in files {
                // How many `super::` reach this folder from the file: one from a file of the
                // folder or a sub-folder's mod.rs, one more per folder below that.
                let below = file
                    .parent()
                    .and_then(|p| p.strip_prefix(&dir).ok())
                    .map_or(0, |p| p.components().count());
                let is_mod = file.file_name().is_some_and(|f| f == "mod.rs");
                let depth = below + 1 - usize::from(is_mod && below > 0);
                let prefixes = [crate_prefix.clone(), "super::".repeat(depth)];
                let text = std::fs::read_to_string(file).expect("readable");
                let code = code_outside_tests(&text);
                for m in sibling_imports(&code, &prefixes, name, &siblings) {
                    if !imports.contains(&m) {
                        imports.push(m);
                    }
                }
            }
            graph.insert(name.clone(), imports);
        }
        out.push((dir, graph));
    }
    out
}

/// A circle in a graph of names, as the path that closes it; None when there is none.
fn find_circle(graph: &BTreeMap<String, Vec<String>>) -> Option<Vec<String>> {
    // Depth-first search with the path on a stack: an edge back into the path closes a circle.
    fn visit(
        node: &str,
        graph: &BTreeMap<String, Vec<String>>,
        path: &mut Vec<String>,
        done: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|p| p == node) {
            let mut circle = path[at..].to_vec();
            circle.push(node.to_string());
            return Some(circle);
        }
        if done.iter().any(|d| d == node) {
            return None;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(c) = visit(next, graph, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.push(node.to_string());
        None
    }
    let mut done = Vec::new();
    graph
        .keys()
        .find_map(|start| visit(start, graph, &mut Vec::new(), &mut done))
}

#[test]
fn no_folder_has_an_import_circle() {
    let circles: Vec<String> = folder_graphs()
        .into_iter()
        .filter_map(|(dir, graph)| {
            find_circle(&graph).map(|c| format!("{}: {}", dir.display(), c.join(" -> ")))
        })
        .collect();
    assert!(circles.is_empty(), "{}", circles.join("\n"));
}

/// The circle finder itself, on a graph with a circle and one without (so the test above can
/// fail), and the sibling scanner on the forms imports take.
#[test]
fn the_circle_finder_finds_circles() {
    let graph = |edges: &[(&str, &[&str])]| -> BTreeMap<String, Vec<String>> {
        edges
            .iter()
            .map(|(a, bs)| (a.to_string(), bs.iter().map(|b| b.to_string()).collect()))
            .collect()
    };
    let circle = find_circle(&graph(&[
        ("a", &["b"]),
        ("b", &["c"]),
        ("c", &["a"]),
        ("d", &[]),
    ]));
    assert_eq!(circle.map(|c| c.len()), Some(4));
    assert_eq!(
        find_circle(&graph(&[("a", &["b", "c"]), ("b", &["c"]), ("c", &[])])),
        None
    );
    let siblings: Vec<String> = ["edges", "fit", "model", "lm", "render"]
        .map(String::from)
        .to_vec();
    let code = "use super::{edges::EdgeLine, lm};\nuse super::model::Measurer;\n\
                let x = crate::measure::fit::f();\nuse super::super::render::Frame;";
    let prefixes = ["crate::measure::".to_string(), "super::".to_string()];
    let mut found = sibling_imports(code, &prefixes, "pipeline", &siblings);
    found.sort();
    assert_eq!(found, ["edges", "fit", "lm", "model"]);
    // Two levels down, only `super::super::` reaches the folder.
    let deep = ["super::super::".to_string()];
    assert_eq!(sibling_imports(code, &deep, "x", &siblings), ["render"]);
}

/// The longest a function may be, anywhere (no file is exempt).
const MAX_FUNCTION_LINES: usize = 120;

/// `line` without the qualifiers a function's signature may start with (`pub`, `pub(crate)`,
/// `pub(in some::path)`, `const`, `async`, `unsafe`, `extern "C"`), then without `fn `: the
/// name and the rest, if the line declares a function.
fn function_signature(line: &str) -> Option<&str> {
    let mut rest = line.trim_start();
    loop {
        let before = rest;
        if let Some(r) = rest.strip_prefix("pub(") {
            rest = r.split_once(')').map_or(r, |(_, after)| after).trim_start();
        }
        for qualifier in [
            "pub ",
            "const ",
            "async ",
            "unsafe ",
            "extern \"C\" ",
            "default ",
        ] {
            rest = rest.strip_prefix(qualifier).unwrap_or(rest);
        }
        if rest == before {
            break;
        }
    }
    rest.strip_prefix("fn ")
}

/// Each function's name, first line (1-based) and length in lines, in rustfmt's layout: the body
/// ends at the first line that is the signature's indentation and a lone `}`.
fn function_lengths(text: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let trimmed = line.trim_start();
        let indent = &line[..line.len() - trimmed.len()];
        let Some(signature) = function_signature(line) else {
            continue;
        };
        let name: String = signature
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        // A declaration without a body (a trait's) ends with `;` before any `{`.
        let Some(open) = (i..lines.len())
            .find(|&j| lines[j].contains('{') || lines[j].trim_end().ends_with(';'))
        else {
            continue;
        };
        if !lines[open].contains('{') {
            continue;
        }
        let closing = format!("{indent}}}");
        let one_line = lines[open].trim_end().ends_with('}');
        let end = if one_line {
            Some(open)
        } else {
            (open + 1..lines.len()).find(|&j| lines[j] == closing)
        };
        if let Some(end) = end {
            out.push((name, i + 1, end - i + 1));
        }
    }
    out
}

#[test]
fn no_function_passes_120_lines() {
    let mut long = Vec::new();
    for (rel, file) in all_rust_files() {
        let text = std::fs::read_to_string(&file).expect("readable");
        for (name, line, n) in function_lengths(&text) {
            if n > MAX_FUNCTION_LINES {
                long.push(format!("{rel}:{line}: fn {name} is {n} lines"));
            }
        }
    }
    assert!(long.is_empty(), "{}", long.join("\n"));
}

/// The length counter on a short function, a trait declaration and a one-line body.
#[test]
fn the_function_counter_counts_lines() {
    let text = "impl A {\n    pub fn f(\n        x: u8,\n    ) -> u8 {\n        x\n    }\n}\n\
                trait T {\n    fn g(&self);\n}\nfn h() {}\n\
                pub(in crate::a) fn i() {\n    1;\n}\npub(crate) const unsafe fn j() {}\n";
    assert_eq!(
        function_lengths(text),
        vec![
            ("f".to_string(), 2, 5),
            ("h".to_string(), 11, 1),
            ("i".to_string(), 12, 3),
            ("j".to_string(), 15, 1)
        ]
    );
    // A function over the limit is caught, in any of the folders the rule reads.
    let body = "    x += 1;\n".repeat(MAX_FUNCTION_LINES);
    let long = format!("pub(super) fn long() {{\n{body}}}\n");
    assert_eq!(function_lengths(&long)[0].2, MAX_FUNCTION_LINES + 2);
    let read: Vec<String> = all_rust_files().into_iter().map(|(rel, _)| rel).collect();
    for dir in ["src/", "tests/", "benches/", "examples/", "python/src/"] {
        assert!(
            read.iter().any(|r| r.starts_with(dir)),
            "reads no file of {dir}"
        );
    }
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

/// OpenCV and rerun each behind one adapter: only files under `cv/` name `opencv::`, only
/// files under `viz/rerun_adapter/` name `rerun::` (comments aside).
#[test]
fn opencv_and_rerun_each_stay_behind_their_adapter() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut outside = Vec::new();
    for f in &files {
        let rel = f
            .strip_prefix(src())
            .expect("under src")
            .to_string_lossy()
            .replace('\\', "/");
        let code: String = std::fs::read_to_string(f)
            .expect("readable")
            .lines()
            .map(|l| l.split("//").next().unwrap_or(""))
            .collect::<Vec<_>>()
            .join("\n");
        for (krate, adapter) in [("opencv::", "cv/"), ("rerun::", "viz/rerun_adapter/")] {
            let names = code.match_indices(krate).any(|(i, _)| {
                i == 0 || !code[..i].ends_with(|c: char| c.is_ascii_alphanumeric() || c == '_')
            });
            if names && !rel.starts_with(adapter) {
                outside.push(format!("{rel} names {krate}"));
            }
        }
    }
    assert!(outside.is_empty(), "{}", outside.join("\n"));
}
