//! The helpers the `cli_*` tests share: the binary, a scenario in a temporary file, a run of it.

#![allow(dead_code)]

use assert_cmd::Command;
use std::io::Write as _;

pub fn heliotwist() -> Command {
    Command::cargo_bin("heliotwist").expect("binary built")
}

pub fn scenario_file(text: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new()
        .suffix(".toml")
        .tempfile()
        .expect("temp file");
    f.write_all(text.as_bytes()).expect("write");
    f
}

/// Run with a scenario and return (exit code, stderr).
pub fn run_with(text: &str, args: &[&str]) -> (i32, String) {
    let f = scenario_file(text);
    let out = heliotwist()
        .arg("--config")
        .arg(f.path())
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Check that a command succeeded, with its stderr as the failure's message.
pub fn assert_success(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Run a command and check its exit status (with its stderr as the failure's message); its output.
pub fn assert_exit(cmd: &mut Command, code: i32) -> std::process::Output {
    let out = cmd.output().expect("runs");
    assert_eq!(
        out.status.code(),
        Some(code),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
