//! Models kept between runs as the loader made them: a gait model's 600 kB of OpenSim XML (nine
//! tenths of it muscles) are a few kB of links and joints, read back without parsing anything.
//!
//! An entry is the raw model ([`RawModel`], every number's bits as they were) written by
//! postcard, after a first line that names the file, its length, its modification time and
//! the loader (a fingerprint of this crate's sources): an entry whose first line is not the
//! file's present one, or that does not read, is ignored and replaced. Entries are written whole
//! (to a temporary name, then renamed), so that runs side by side never read half of one; a
//! file has one entry, named by its path, which a new one replaces. What an entry gives is what
//! the loader gave (tested); validation ([`crate::ir::Tree::build`]) runs on it each time.

use crate::error::Result;
use crate::ir::RawModel;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};

/// Where the entry of the file at `path` is (named by the file's canonical path, so that a new
/// entry for it replaces the old one) and what its first line must say: `None` when it cannot
/// be known (the file's metadata unreadable).
fn entry(cache: &Path, path: &Path) -> Option<(PathBuf, String)> {
    let meta = std::fs::metadata(path).ok()?;
    let modified = meta
        .modified()
        .ok()?
        .duration_since(std::time::UNIX_EPOCH)
        .ok()?;
    let path = std::fs::canonicalize(path).ok()?;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    path.hash(&mut h);
    let key = format!(
        "gaitgen-ir {} sources {} model {} bytes {} modified {}.{:09}",
        env!("CARGO_PKG_VERSION"),
        env!("GAITGEN_IR_SOURCES"),
        path.display(),
        meta.len(),
        modified.as_secs(),
        modified.subsec_nanos()
    );
    Some((cache.join(format!("{:016x}.model-cache", h.finish())), key))
}

/// The model an entry's bytes hold, if they are an entry for `key`.
fn read_entry(bytes: &[u8], key: &str) -> Option<RawModel> {
    let body = bytes.strip_prefix(key.as_bytes())?.strip_prefix(b"\n")?;
    postcard::from_bytes(body).ok()
}

/// Loads the model at `path` ([`super::load`]) through the cache folder `cache`: from its
/// entry when the entry is the file's present one, else from the file, writing the entry (a
/// cache that cannot be written is not an error).
pub fn load(path: &Path, cache: &Path) -> Result<RawModel> {
    let Some((at, key)) = entry(cache, path) else {
        return super::load(path);
    };
    if let Some(model) = std::fs::read(&at).ok().and_then(|b| read_entry(&b, &key)) {
        return Ok(model);
    }
    let model = super::load(path)?;
    if let Ok(body) = postcard::to_stdvec(&model) {
        let _ = write(&at, &[key.as_bytes(), b"\n", &body].concat());
    }
    Ok(model)
}

fn write(at: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = at.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let temporary = at.with_extension(format!("{}.partial", std::process::id()));
    std::fs::write(&temporary, bytes)?;
    std::fs::rename(&temporary, at)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gaitgen-cache-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A bundled model (from `models/`), copied where the test may touch it.
    fn model(dir: &Path, bundled: &str) -> PathBuf {
        let source = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../models")
            .join(bundled);
        let at = dir.join(source.file_name().unwrap());
        std::fs::copy(source, &at).unwrap();
        at
    }

    #[test]
    fn a_cached_model_is_the_files_model() {
        // The Debug text prints every number so that it reads back to the same bits.
        for bundled in ["opensim/gait2392_subject01.osim", "biped4.urdf"] {
            let dir = scratch("same");
            let (path, cache) = (model(&dir, bundled), dir.join("cache"));
            let direct = format!("{:?}", super::super::load(&path).unwrap());
            let first = format!("{:?}", load(&path, &cache).unwrap());
            let (at, key) = entry(&cache, &path).unwrap();
            let kept = std::fs::read(&at).unwrap();
            assert!(read_entry(&kept, &key).is_some(), "{bundled}");
            let again = format!("{:?}", load(&path, &cache).unwrap());
            assert_eq!(first, direct, "{bundled}");
            assert_eq!(again, direct, "{bundled}");
            if bundled.ends_with(".osim") {
                let size = std::fs::metadata(&path).unwrap().len() as usize;
                assert!(kept.len() < size / 20, "{} of {size} bytes", kept.len());
            }
        }
    }

    #[test]
    fn an_entry_is_read_only_while_it_is_the_files_present_one() {
        let dir = scratch("stale");
        let (path, cache) = (
            model(&dir, "opensim/gait2392_subject01.osim"),
            dir.join("cache"),
        );
        fn pelvis(m: &mut RawModel) -> &mut f64 {
            let link = m.links.iter_mut().find(|l| l.name == "pelvis").unwrap();
            &mut link.inertia.mass
        }
        let mass = |mut m: RawModel| *pelvis(&mut m);
        let mut model = load(&path, &cache).unwrap();
        let true_mass = mass(model.clone());
        // An entry with the file's key is what is read: one that says otherwise shows it.
        let (at, key_line) = entry(&cache, &path).unwrap();
        *pelvis(&mut model) = true_mass + 1.0;
        let forged = [
            key_line.as_bytes(),
            b"\n",
            &postcard::to_stdvec(&model).unwrap(),
        ]
        .concat();
        std::fs::write(&at, forged).unwrap();
        assert_eq!(mass(load(&path, &cache).unwrap()), true_mass + 1.0);
        // The file changed: its old entry is not read.
        let text = std::fs::read_to_string(&path).unwrap() + "\n<!-- edited -->\n";
        std::fs::write(&path, text).unwrap();
        assert_eq!(mass(load(&path, &cache).unwrap()), true_mass);
        // ... and the new entry took the old one's place.
        let entries = std::fs::read_dir(&cache).unwrap().count();
        assert_eq!(entries, 1, "a model's entries pile up");
        let (new_at, new_key) = entry(&cache, &path).unwrap();
        assert_eq!(new_at, at);
        assert_ne!(new_key, key_line);
        // A broken entry (cut short) is read past, and replaced.
        let whole = std::fs::read(&at).unwrap();
        std::fs::write(&at, &whole[..whole.len() / 2]).unwrap();
        assert_eq!(mass(load(&path, &cache).unwrap()), true_mass);
        assert_eq!(std::fs::read(&at).unwrap(), whole);
    }
}
