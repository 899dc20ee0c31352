//! `GAITGEN_IR_SOURCES`: a fingerprint of this crate's sources, so that the model cache
//! (`load::cache`) never reads back a model that another version of the loader wrote.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src/ is readable").flatten() {
        let path = entry.path();
        if path.is_dir() {
            files(&path, out);
        } else {
            out.push(path);
        }
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    files(&root.join("src"), &mut paths);
    paths.push(root.join("Cargo.toml"));
    paths.sort();
    // FNV-1a over each file's path (from the crate's root) and bytes: the same on every machine.
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for path in &paths {
        let name = path.strip_prefix(root).unwrap_or(path).to_string_lossy();
        let text = std::fs::read(path).expect("the crate's files are readable");
        for &b in name.as_bytes().iter().chain([0u8].iter()).chain(&text) {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    println!("cargo:rustc-env=GAITGEN_IR_SOURCES={hash:016x}");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
}
