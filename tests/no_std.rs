//! The generated code without std: `tests/no_std` is a `#![no_std]` downstream crate that
//! depends on gaitgen with `default-features = false` under another name, compiles biped4 with
//! `crate = ::robot_runtime`, and checks its torques against the std build's. It is its own
//! workspace, so cargo resolves its graph alone, as a user's: nothing in it enables `std`.

use std::path::Path;
use std::process::Command;

#[test]
fn a_no_std_crate_builds_and_runs_biped4() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = Command::new(cargo)
        .args(["test", "--quiet", "--manifest-path"])
        .arg(root.join("tests/no_std/Cargo.toml"))
        .env("CARGO_TARGET_DIR", root.join("target/no_std"))
        .output()
        .expect("cargo runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "the no_std crate failed:\n{text}");
    assert!(
        text.contains("2 passed"),
        "its two tests did not run:\n{text}"
    );
    // Its graph has gaitgen-model without the `std` feature.
    let tree = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
        .args([
            "tree",
            "-e",
            "features",
            "-i",
            "gaitgen-model",
            "--manifest-path",
        ])
        .arg(root.join("tests/no_std/Cargo.toml"))
        .env("CARGO_TARGET_DIR", root.join("target/no_std"))
        .output()
        .expect("cargo tree runs");
    let tree = String::from_utf8_lossy(&tree.stdout);
    assert!(tree.contains("gaitgen-model"), "{tree}");
    assert!(!tree.contains("gaitgen-model feature \"std\""), "{tree}");
}
