//! One compile of the world: the binary, the tests and benches (with their dev-dependencies) and
//! the Python module resolve every crate they share with the same features, so building them one
//! after another compiles each shared crate once (Cargo builds a crate once per feature set).

use std::collections::BTreeMap;

/// Each package's feature sets (one line per build of it: the target's and the host's) in
/// `cargo tree` of `package` over the dependency `edges`.
fn feature_sets(package: &str, edges: &str) -> BTreeMap<String, Vec<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["tree", "--offline", "--locked", "--prefix", "none"])
        .args(["-p", package, "-e", edges, "-f", "{p} [{f}]"])
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo tree -p {package}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut sets: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        // A package seen before is printed once more with " (*)" and its subtree left out.
        let line = line.trim_end_matches(" (*)");
        let Some((head, features)) = line.rsplit_once(" [") else {
            continue;
        };
        // "name vX.Y.Z" (a path dependency adds its path, which is left out).
        let package: String = head.split(' ').take(2).collect::<Vec<_>>().join(" ");
        let entry = sets.entry(package).or_default();
        let features = features.trim_end_matches(']').to_string();
        if !entry.contains(&features) {
            entry.push(features);
        }
    }
    for v in sets.values_mut() {
        v.sort();
    }
    sets
}

/// The packages whose features differ between two resolutions.
fn differing(a: &BTreeMap<String, Vec<String>>, b: &BTreeMap<String, Vec<String>>) -> Vec<String> {
    a.iter()
        .filter_map(|(p, fa)| {
            let fb = b.get(p)?;
            (fa != fb).then(|| format!("{p}: {fa:?} against {fb:?}"))
        })
        .collect()
}

/// One compile of the world: every crate the binary shares with the tests and benches (their
/// dev-dependencies) and with the Python module is resolved with the same features, so building
/// one after another recompiles only the project's own crates. A feature that criterion, tempfile
/// or numpy turns on alone is pinned on in `[dependencies]` (Cargo.toml says which).
#[test]
fn the_binary_the_tests_and_the_module_share_every_crate_build() {
    let binary = feature_sets("heliotwist", "normal,build");
    assert!(
        binary.len() > 100,
        "cargo tree read {} packages",
        binary.len()
    );
    let tests = feature_sets("heliotwist", "normal,build,dev");
    let module = feature_sets("heliotwist-python", "normal,build");
    let mut problems = differing(&binary, &tests);
    problems.extend(differing(&binary, &module));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // The comparison can fail: the same tree with one package's features changed differs.
    let mut changed = binary.clone();
    let first = changed.keys().next().cloned().expect("packages");
    changed
        .get_mut(&first)
        .expect("the first package")
        .push("a-feature".into());
    assert_eq!(differing(&binary, &changed).len(), 1);
}
