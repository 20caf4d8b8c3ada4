//! Fast Downward provisioning: the pinned `up-fast-downward` releases (0.5.2 =
//! FD 24.06, the planner; 0.4.2 = FD 23.06, its fallback) installed with
//! `python3 -m pip install --no-deps --require-hashes --target` into
//! `<root>/fd/<version>`. pip writes into a staging directory beside it that
//! is renamed into place, so an interrupted install never looks installed.
//! Fast Downward is GPL: it runs as a subprocess, never linked or vendored.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// One pinned `up-fast-downward` release.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Release {
    /// The PyPI version.
    pub version: &'static str,
    /// The Fast Downward release it bundles.
    pub fast_downward: &'static str,
    /// sha256 of the published wheels pip may pick (`pip download` per
    /// platform): Linux x86_64, then macOS and Windows where published.
    pub sha256: &'static [&'static str],
}

/// The planner the official results were produced with (FD 24.06).
pub const PRIMARY: Release = Release {
    version: "0.5.2",
    fast_downward: "24.06",
    sha256: &[
        "0655ea3bbeef8e98cba0ec6e96dd8f51329180b3a2c9e3d3a4e065b5266c1efb",
        "09050451394a19dbc71ae599f6d99f9f3abdb9fe49a1d27e949935b87b685e69",
        "12ef5427277dc2c8718c9746d891a2d87b5e6abd042184c5dd2244b64db935f4",
    ],
};

/// The fallback for the BEHAVIOR problem FD ≥ 24.06 rejects (FD 23.06).
pub const FALLBACK: Release = Release {
    version: "0.4.2",
    fast_downward: "23.06",
    sha256: &[
        "b692e98a8228c52157c1017286a47144ba81d3c30156aa280675c1c6cff48283",
        "cbe583b36acc2b1817b67767ac8c66cd05f55c756af8906ec2b6854cd6edf85a",
        "5fcc46758727656bdaabf2c10ea2f721251f238ced8023de03fe6cbc537e6166",
    ],
};

/// Both releases, the planner first.
pub const RELEASES: [Release; 2] = [PRIMARY, FALLBACK];

/// The driver's place inside an install directory.
const DRIVER: &str = "up_fast_downward/downward/fast-downward.py";

#[derive(Debug, thiserror::Error)]
pub enum InstallError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(
        "`{python}` was not found: install Python 3 with pip (Debian: `apt-get install python3 python3-pip`) or set EAIW_PYTHON; or install Fast Downward yourself and set EAIW_FAST_DOWNWARD to its fast-downward.py"
    )]
    NoPython { python: String },
    #[error(
        "`{command}` failed ({status}); pip's message is above. Check that PyPI is reachable; a hash mismatch means this platform's wheel is not one eaiw pins: install up-fast-downward=={version} yourself and set EAIW_FAST_DOWNWARD to its fast-downward.py"
    )]
    Pip {
        command: String,
        status: String,
        version: &'static str,
    },
    #[error("pip finished but {0} is not there")]
    NoDriver(PathBuf),
}

impl Release {
    /// Where this release is installed under `root` (the eaiw cache).
    pub fn dir(&self, root: &Path) -> PathBuf {
        root.join("fd").join(self.version)
    }

    /// The installed driver under `root`, if there is one.
    pub fn installed(&self, root: &Path) -> Option<PathBuf> {
        Some(self.dir(root).join(DRIVER)).filter(|p| p.is_file())
    }

    /// The requirement line pip checks the hashes of.
    fn requirement(&self) -> String {
        let hashes: Vec<String> = self
            .sha256
            .iter()
            .map(|h| format!("--hash=sha256:{h}"))
            .collect();
        format!("up-fast-downward=={} {}\n", self.version, hashes.join(" "))
    }

    /// Installs this release under `root` unless it is there; returns the
    /// driver. pip's own output (its download progress bar) goes to stderr.
    pub fn install(&self, root: &Path, python: &str) -> Result<PathBuf, InstallError> {
        if let Some(driver) = self.installed(root) {
            return Ok(driver);
        }
        let parent = root.join("fd");
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| InstallError::Io { path, source }
        };
        std::fs::create_dir_all(&parent).map_err(io(&parent))?;
        let staging = tempfile::Builder::new()
            .prefix(".install-")
            .tempdir_in(&parent)
            .map_err(io(&parent))?;
        let requirements = staging.path().join("requirements.txt");
        std::fs::File::create(&requirements)
            .and_then(|mut f| f.write_all(self.requirement().as_bytes()))
            .map_err(io(&requirements))?;
        let target = staging.path().join("tree");
        let args = [
            "-m",
            "pip",
            "install",
            "--no-deps",
            "--only-binary=:all:",
            "--require-hashes",
            "--disable-pip-version-check",
            "--target",
        ];
        let command = format!(
            "{python} {} {} -r {}",
            args.join(" "),
            target.display(),
            requirements.display()
        );
        let status = Command::new(python)
            .args(args)
            .arg(&target)
            .arg("-r")
            .arg(&requirements)
            .stdin(Stdio::null())
            // stdout may carry a report (`eaiw eval --json`): pip talks on stderr.
            .stdout(std::io::stderr())
            .status();
        match status {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(InstallError::NoPython {
                    python: python.to_string(),
                });
            }
            Err(source) => {
                return Err(InstallError::Io {
                    path: PathBuf::from(python),
                    source,
                });
            }
            Ok(s) if !s.success() => {
                return Err(InstallError::Pip {
                    command,
                    status: s.to_string(),
                    version: self.version,
                });
            }
            Ok(_) => {}
        }
        if !target.join(DRIVER).is_file() {
            return Err(InstallError::NoDriver(target.join(DRIVER)));
        }
        let dir = self.dir(root);
        match std::fs::rename(&target, &dir) {
            Ok(()) => {}
            // A concurrent install won the race: its copy is as good as ours.
            Err(_) if self.installed(root).is_some() => {}
            Err(source) => return Err(InstallError::Io { path: dir, source }),
        }
        Ok(dir.join(DRIVER))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_requirement_pins_the_version_and_every_hash() {
        let line = PRIMARY.requirement();
        assert!(line.starts_with("up-fast-downward==0.5.2 --hash=sha256:0655ea3b"));
        assert_eq!(line.matches("--hash=sha256:").count(), PRIMARY.sha256.len());
        assert!(
            RELEASES
                .iter()
                .flat_map(|r| r.sha256)
                .all(|h| h.len() == 64 && h.bytes().all(|b| b.is_ascii_hexdigit()))
        );
    }

    #[test]
    fn an_install_is_found_only_with_its_driver() {
        let root = tempfile::tempdir().unwrap();
        assert_eq!(PRIMARY.installed(root.path()), None);
        let driver = PRIMARY.dir(root.path()).join(DRIVER);
        std::fs::create_dir_all(driver.parent().unwrap()).unwrap();
        std::fs::write(&driver, "").unwrap();
        assert_eq!(PRIMARY.installed(root.path()), Some(driver.clone()));
        assert_eq!(
            PRIMARY.install(root.path(), "/nonexistent").unwrap(),
            driver
        );
        assert_eq!(FALLBACK.installed(root.path()), None);
    }

    #[test]
    fn a_missing_python_is_named_and_leaves_nothing_installed() {
        let root = tempfile::tempdir().unwrap();
        let err = FALLBACK
            .install(root.path(), "/nonexistent/python3")
            .unwrap_err();
        assert!(matches!(err, InstallError::NoPython { .. }), "{err}");
        assert!(err.to_string().contains("/nonexistent/python3"), "{err}");
        assert!(err.to_string().contains("EAIW_FAST_DOWNWARD"), "{err}");
        assert_eq!(FALLBACK.installed(root.path()), None);
        let left: Vec<_> = std::fs::read_dir(root.path().join("fd")).unwrap().collect();
        assert!(left.is_empty(), "the staging directory is removed");
    }
}
