//! A disk cache for values derived from the wheel that are costly to compute
//! (VirtualHome name → id maps built from 1 MB scene graphs, say): files under
//! `<cache>/derived/<kind>/<key>.json` next to the wheel, or `<key>.bin`
//! (postcard) for the large ones ([`Derived::get_or_binary`]), which also
//! carry the wheel's sha256 so a value from another wheel is rebuilt. `kind`
//! carries a version the producing code bumps when its output changes. Writes
//! are atomic; a file that does not parse is recomputed and replaced, never
//! trusted.

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// The cache directory of derived values beside a wheel at `wheel`.
pub struct Derived {
    root: Option<PathBuf>,
}

impl Derived {
    /// A cache beside the wheel file; `None` disables it (tests, read-only dirs).
    pub fn beside(wheel: Option<&Path>) -> Self {
        Derived {
            root: wheel.and_then(Path::parent).map(|d| d.join("derived")),
        }
    }

    /// The cached value of `kind`/`key`, else `compute()`'s, which is stored.
    /// Failing to store is not an error: the value is still returned.
    pub fn get_or<T, E>(
        &self,
        kind: &str,
        key: &str,
        compute: impl FnOnce() -> Result<T, E>,
    ) -> Result<T, E>
    where
        T: Serialize + DeserializeOwned,
    {
        let Some(path) = self.path(kind, key) else {
            return compute();
        };
        if let Some(v) = std::fs::read(&path)
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
        {
            return Ok(v);
        }
        let v = compute()?;
        if let Ok(bytes) = serde_json::to_vec(&v) {
            store(&path, &bytes);
        }
        Ok(v)
    }

    /// Like [`get_or`](Self::get_or) in postcard form, valid only for the
    /// wheel whose sha256 is `wheel_sha256`: a file written for another wheel
    /// (or that does not decode) is rebuilt and replaced.
    pub fn get_or_binary<T, E>(
        &self,
        kind: &str,
        key: &str,
        wheel_sha256: &str,
        compute: impl FnOnce() -> Result<T, E>,
    ) -> Result<T, E>
    where
        T: Serialize + DeserializeOwned,
    {
        let Some(path) = self.path(kind, key).map(|p| p.with_extension("bin")) else {
            return compute();
        };
        if let Some((sha, v)) = std::fs::read(&path)
            .ok()
            .and_then(|b| postcard::from_bytes::<(String, T)>(&b).ok())
            && sha == wheel_sha256
        {
            return Ok(v);
        }
        let v = compute()?;
        if let Ok(bytes) = postcard::to_allocvec(&(wheel_sha256, &v)) {
            store(&path, &bytes);
        }
        Ok(v)
    }

    /// Whether `kind`/`key` has a binary value for the wheel `wheel_sha256`
    /// (its header is read, not the value).
    pub fn has_binary(&self, kind: &str, key: &str, wheel_sha256: &str) -> bool {
        let Some(path) = self.path(kind, key).map(|p| p.with_extension("bin")) else {
            return false;
        };
        let mut head = [0u8; 80];
        use std::io::Read;
        let n = std::fs::File::open(&path)
            .and_then(|mut f| f.read(&mut head))
            .unwrap_or(0);
        postcard::take_from_bytes::<String>(&head[..n]).is_ok_and(|(sha, _)| sha == wheel_sha256)
    }

    fn path(&self, kind: &str, key: &str) -> Option<PathBuf> {
        let safe = |s: &str| {
            !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
                && !s.starts_with('.')
        };
        if !safe(kind) || !safe(key) {
            return None;
        }
        self.root
            .as_ref()
            .map(|r| r.join(kind).join(format!("{key}.json")))
    }
}

/// Writes a cache file atomically. A cache that cannot be written (read-only
/// or full disk) only costs the recomputation next time.
fn store(path: &std::path::Path, bytes: &[u8]) {
    let _ = path
        .parent()
        .map(std::fs::create_dir_all)
        .transpose()
        .and_then(|_| crate::atomic::write(path, bytes));
}

#[cfg(test)]
mod tests {
    use super::Derived;

    #[test]
    fn computes_once_then_reads_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let wheel = dir.path().join("x.whl");
        let d = Derived::beside(Some(&wheel));
        let v: Vec<i64> = d.get_or("k-v1", "a", || Ok::<_, ()>(vec![1, 2])).unwrap();
        assert_eq!(v, vec![1, 2]);
        let again: Vec<i64> = d.get_or("k-v1", "a", || Err(())).unwrap();
        assert_eq!(again, vec![1, 2]);
    }

    #[test]
    fn a_corrupt_file_is_recomputed_and_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let d = Derived::beside(Some(&dir.path().join("x.whl")));
        let file = dir.path().join("derived/k-v1/a.json");
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, "[1, 2").unwrap();
        let v: Vec<i64> = d.get_or("k-v1", "a", || Ok::<_, ()>(vec![3])).unwrap();
        assert_eq!(v, vec![3]);
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "[3]");
    }

    #[test]
    fn a_binary_value_of_another_wheel_is_rebuilt() {
        let dir = tempfile::tempdir().unwrap();
        let d = Derived::beside(Some(&dir.path().join("x.whl")));
        let v: Vec<u32> = d
            .get_or_binary("b-v1", "a", "sha-1", || Ok::<_, ()>(vec![1]))
            .unwrap();
        assert_eq!(v, vec![1]);
        assert!(d.has_binary("b-v1", "a", "sha-1"));
        assert!(!d.has_binary("b-v1", "a", "sha-2"));
        let again: Vec<u32> = d.get_or_binary("b-v1", "a", "sha-1", || Err(())).unwrap();
        assert_eq!(again, vec![1]);
        let other: Vec<u32> = d
            .get_or_binary("b-v1", "a", "sha-2", || Ok::<_, ()>(vec![2]))
            .unwrap();
        assert_eq!(other, vec![2], "another wheel's value is recomputed");
        let file = dir.path().join("derived/b-v1/a.bin");
        std::fs::write(&file, b"\x05sha").unwrap();
        let fixed: Vec<u32> = d
            .get_or_binary("b-v1", "a", "sha-2", || Ok::<_, ()>(vec![3]))
            .unwrap();
        assert_eq!(fixed, vec![3], "a truncated file is rebuilt");
        assert!(d.has_binary("b-v1", "a", "sha-2"));
    }

    #[test]
    fn unsafe_keys_bypass_the_cache() {
        let dir = tempfile::tempdir().unwrap();
        let d = Derived::beside(Some(&dir.path().join("x.whl")));
        let v: i64 = d.get_or("k", "../escape", || Ok::<_, ()>(7)).unwrap();
        assert_eq!(v, 7);
        assert!(!dir.path().join("escape.json").exists());
    }
}
