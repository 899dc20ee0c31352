//! OpenSim models kept between runs without what the loader skips: a gait model's 600 kB are
//! some 30 kB of bodies, joints and constraints, read again in a tenth of the time.
//!
//! An entry is the model's document without its forces, markers and geometry (the elements
//! [`super::osim`] skips), after a first line that names the file, its length, its modification
//! time and the loader's version; an entry whose first line is not the file's present one is
//! ignored and replaced. Entries are written whole (to a temporary name, then renamed), so that
//! runs side by side never read half of one. The text an entry holds is the file's own, so the
//! model read from it is the one the file gives (tested).

use super::osim;
use crate::error::Result;
use crate::ir::RawModel;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};

/// What an entry's first line must say for the file at `path`: `None` when it cannot be known
/// (the file's metadata unreadable).
fn key(path: &Path) -> Option<String> {
    let meta = std::fs::metadata(path).ok()?;
    let modified = meta
        .modified()
        .ok()?
        .duration_since(std::time::UNIX_EPOCH)
        .ok()?;
    let path = std::fs::canonicalize(path).ok()?;
    Some(format!(
        "gaitgen-ir {} model {} bytes {} modified {}.{:09}",
        env!("CARGO_PKG_VERSION"),
        path.display(),
        meta.len(),
        modified.as_secs(),
        modified.subsec_nanos()
    ))
}

fn entry(cache: &Path, key: &str) -> PathBuf {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    key.hash(&mut h);
    cache.join(format!("{:016x}.osim-cache", h.finish()))
}

/// Loads the OpenSim model at `path` through the cache folder `cache`: from its entry when the
/// entry is the file's present one, else from the file, writing the entry (a cache that cannot
/// be written is not an error).
pub fn load_osim(path: &Path, cache: &Path) -> Result<RawModel> {
    let Some(key) = key(path) else {
        return super::load(path);
    };
    let at = entry(cache, &key);
    if let Ok(text) = std::fs::read_to_string(&at) {
        if let Some((first, body)) = text.split_once('\n') {
            if first == key {
                if let Ok(model) = osim::parse(body) {
                    return Ok(model);
                }
            }
        }
    }
    let text = super::read(path)?;
    let (model, stripped) = osim::parse_and_strip(&text)?;
    let _ = write(&at, &format!("{key}\n{stripped}"));
    Ok(model)
}

fn write(at: &Path, text: &str) -> std::io::Result<()> {
    let dir = at.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let temporary = at.with_extension(format!("{}.partial", std::process::id()));
    std::fs::write(&temporary, text)?;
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

    /// The published Gait2392 model, copied where the test may touch it.
    fn model(dir: &Path) -> PathBuf {
        let source =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/opensim/gait2392_subject01.osim");
        let at = dir.join("subject.osim");
        std::fs::copy(source, &at).unwrap();
        at
    }

    #[test]
    fn a_cached_model_is_the_files_model() {
        let dir = scratch("same");
        let (path, cache) = (model(&dir), dir.join("cache"));
        let direct = format!("{:?}", super::super::load(&path).unwrap());
        let first = format!("{:?}", load_osim(&path, &cache).unwrap());
        let entry = entry(&cache, &key(&path).unwrap());
        let kept = std::fs::read_to_string(&entry).unwrap();
        assert!(kept.len() < std::fs::metadata(&path).unwrap().len() as usize / 3);
        let again = format!("{:?}", load_osim(&path, &cache).unwrap());
        assert_eq!(first, direct);
        assert_eq!(again, direct);
    }

    #[test]
    fn an_entry_is_read_only_while_it_is_the_files_present_one() {
        let dir = scratch("stale");
        let (path, cache) = (model(&dir), dir.join("cache"));
        let mass = |m: &RawModel| {
            m.links
                .iter()
                .find(|l| l.name == "pelvis")
                .unwrap()
                .inertia
                .mass
        };
        let true_mass = mass(&load_osim(&path, &cache).unwrap());
        // An entry with the file's key is what is read: one that says otherwise shows it.
        let at = entry(&cache, &key(&path).unwrap());
        let kept = std::fs::read_to_string(&at).unwrap();
        let pelvis = kept.find("<Body name=\"pelvis\">").unwrap();
        let m = pelvis + kept[pelvis..].find("<mass>").unwrap() + "<mass>".len();
        let end = m + kept[m..].find('<').unwrap();
        let forged = format!("{}{}{}", &kept[..m], true_mass + 1.0, &kept[end..]);
        std::fs::write(&at, forged).unwrap();
        assert_eq!(mass(&load_osim(&path, &cache).unwrap()), true_mass + 1.0);
        // The file changed: its old entry is not read.
        let text = std::fs::read_to_string(&path).unwrap() + "\n<!-- edited -->\n";
        std::fs::write(&path, text).unwrap();
        assert_eq!(mass(&load_osim(&path, &cache).unwrap()), true_mass);
        // A broken entry is read past.
        let at = entry(&cache, &key(&path).unwrap());
        let key_line = std::fs::read_to_string(&at)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string();
        std::fs::write(&at, format!("{key_line}\n<OpenSimDocument")).unwrap();
        assert_eq!(mass(&load_osim(&path, &cache).unwrap()), true_mass);
    }
}
