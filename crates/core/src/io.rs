//! File helpers shared by every writer: atomic writes (temp file in the same directory, then
//! rename), so a crash never leaves a half-written file behind.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::{Error, Result};

static IN_FLIGHT: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn in_flight() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    IN_FLIGHT
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A temporary file (or lock file) that exists only while a write is in flight: registered so
/// that [`remove_in_flight`] (called on SIGINT/SIGTERM) can delete it, and deleted on drop if
/// it is still there (an error path, or a lock being released).
#[derive(Debug)]
pub struct TempGuard {
    path: PathBuf,
}

impl TempGuard {
    /// Registers `path`.
    pub fn new(path: PathBuf) -> Self {
        in_flight().push(path.clone());
        Self { path }
    }

    /// The temporary path, beside `target`: `.<name>.tmp<pid>`.
    pub fn beside(target: &Path) -> Self {
        let dir = parent_dir(target);
        let name = target
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".to_owned());
        Self::new(dir.join(format!(".{name}.tmp{}", std::process::id())))
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        let _ignored = std::fs::remove_file(&self.path);
        in_flight().retain(|p| p != &self.path);
    }
}

/// Deletes every registered in-flight temporary and lock file (for a signal handler).
pub fn remove_in_flight() {
    for p in in_flight().drain(..) {
        let _ignored = std::fs::remove_file(p);
    }
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Writes `bytes` to `path` atomically: the data goes to a temporary file beside the target,
/// is flushed and synced, then renamed over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io_err = |source| Error::Io {
        action: "writing",
        path: path.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(parent_dir(path)).map_err(io_err)?;
    let tmp = TempGuard::beside(path);
    let result = (|| {
        let mut f = std::fs::File::create(tmp.path())?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(tmp.path(), path)
    })();
    drop(tmp);
    result.map_err(io_err)
}

/// An exclusive lock on a group of files written together (a session's `.rrd` and
/// `.session.json`): the lock file `<stem>.lock` is created exclusively and holds the owner's
/// process id; a lock whose owner no longer runs is taken over. Released on drop (and on
/// SIGINT/SIGTERM through [`remove_in_flight`]).
#[derive(Debug)]
pub struct FileLock {
    _guard: TempGuard,
}

impl FileLock {
    /// Waits up to `timeout` for the lock at `path`.
    pub fn acquire(path: &Path, timeout: std::time::Duration) -> Result<Self> {
        let io_err = |source| Error::Io {
            action: "locking",
            path: path.to_path_buf(),
            source,
        };
        std::fs::create_dir_all(parent_dir(path)).map_err(io_err)?;
        let start = std::time::Instant::now();
        loop {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)
            {
                Ok(mut f) => {
                    let guard = TempGuard::new(path.to_path_buf());
                    f.write_all(std::process::id().to_string().as_bytes())
                        .map_err(io_err)?;
                    return Ok(Self { _guard: guard });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let owner = std::fs::read_to_string(path)
                        .ok()
                        .and_then(|s| s.trim().parse::<u32>().ok());
                    let alive = owner.is_none_or(|pid| {
                        !Path::new("/proc").exists() || Path::new(&format!("/proc/{pid}")).exists()
                    });
                    if !alive {
                        let _ignored = std::fs::remove_file(path);
                        continue;
                    }
                    if start.elapsed() >= timeout {
                        return Err(io_err(std::io::Error::new(
                            std::io::ErrorKind::WouldBlock,
                            format!(
                                "held by process {} for more than {} s",
                                owner.map_or("?".to_owned(), |p| p.to_string()),
                                timeout.as_secs()
                            ),
                        )));
                    }
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
                Err(e) => return Err(io_err(e)),
            }
        }
    }
}

/// SHA-256 of a file, as lower-case hex.
pub fn sha256_file(path: &Path) -> Result<String> {
    let bytes = read_bytes(path)?;
    Ok(sha256_hex(&bytes))
}

/// SHA-256 of bytes, as lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest as _;
    let d = sha2::Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Refuses a file larger than [`crate::limits::MAX_FILE_BYTES`] before reading it.
fn check_size(path: &Path) -> Result<()> {
    let max = crate::limits::MAX_FILE_BYTES;
    if let Ok(m) = std::fs::metadata(path)
        && m.is_file()
        && m.len() > max
    {
        return Err(Error::FileTooLarge {
            path: path.to_path_buf(),
            bytes: m.len(),
            limit_mib: max / (1024 * 1024),
        });
    }
    Ok(())
}

/// Reads a whole file as bytes (at most [`crate::limits::MAX_FILE_BYTES`]), naming the file on
/// failure.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    check_size(path)?;
    std::fs::read(path).map_err(|source| Error::Io {
        action: "reading",
        path: path.to_path_buf(),
        source,
    })
}

/// Reads a whole file as UTF-8 text (at most [`crate::limits::MAX_FILE_BYTES`]), naming the
/// file on failure.
pub fn read_text(path: &Path) -> Result<String> {
    check_size(path)?;
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        action: "reading",
        path: path.to_path_buf(),
        source,
    })
}

/// Parses JSON text into `T`, naming `src` and the JSON path of the first problem. Beyond
/// serde's own checks (types, unknown keys where `deny_unknown_fields`, serde_json's nesting
/// limit of 128), an object written positionally as an array — which serde's derived
/// deserializers accept — is refused: every struct in our files has named keys. The
/// [`crate::named_keys`] adapter refuses it as it is read; for the parts of `T` serde buffers
/// first (flattened, untagged, internally tagged), the input is also compared with what was read.
pub fn parse_json<T>(text: &str, src: &str) -> Result<T>
where
    T: serde::de::DeserializeOwned + serde::Serialize,
{
    let v: T = parse_json_named(text, src)?;
    let input: serde_json::Value =
        serde_json::from_str(text).map_err(|e| Error::invalid(src, "(document)", e.to_string()))?;
    let ours =
        serde_json::to_value(&v).map_err(|e| Error::invalid(src, "(document)", e.to_string()))?;
    positional(&input, &ours, &mut String::new()).map_err(|path| {
        Error::invalid(
            src,
            if path.is_empty() {
                "(document)".to_owned()
            } else {
                path
            },
            crate::named_keys::POSITIONAL,
        )
    })?;
    Ok(v)
}

/// [`parse_json`] for a type serde reads without buffering any part of it (no
/// `#[serde(flatten)]`, `untagged` or internally tagged type anywhere inside): the
/// [`crate::named_keys`] adapter alone then sees every struct, and the input is parsed once.
pub fn parse_json_named<T>(text: &str, src: &str) -> Result<T>
where
    T: serde::de::DeserializeOwned,
{
    let invalid = |e: serde_path_to_error::Error<serde_json::Error>| {
        let path = e.path().to_string();
        Error::invalid(
            src,
            if path == "." {
                "(document)".to_owned()
            } else {
                path
            },
            e.into_inner().to_string(),
        )
    };
    let mut de = serde_json::Deserializer::from_str(text);
    let v: T =
        serde_path_to_error::deserialize(crate::named_keys::NamedKeys(&mut de)).map_err(invalid)?;
    // Nothing but whitespace after the document.
    de.end()
        .map_err(|e| Error::invalid(src, "(document)", e.to_string()))?;
    Ok(v)
}

/// Finds an array in `input` where the value read back serialises as an object.
fn positional(
    input: &serde_json::Value,
    ours: &serde_json::Value,
    path: &mut String,
) -> std::result::Result<(), String> {
    use serde_json::Value as V;
    match (input, ours) {
        (V::Array(_), V::Object(_)) => Err(path.clone()),
        (V::Array(a), V::Array(b)) => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                positional(x, y, path)?;
                path.truncate(len);
            }
            Ok(())
        }
        (V::Object(a), V::Object(b)) => {
            for (k, x) in a {
                if let Some(y) = b.get(k) {
                    let len = path.len();
                    if !path.is_empty() {
                        path.push('.');
                    }
                    path.push_str(k);
                    positional(x, y, path)?;
                    path.truncate(len);
                }
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// A UUID-shaped id derived from a text (FNV-1a, two offsets): the same text gives the same id.
/// Recording ids are derived from sessions this way so a replay reproduces the recording.
pub fn stable_id(text: &str) -> String {
    let h = |offset: u64| {
        let mut x = offset;
        for b in text.bytes() {
            x ^= u64::from(b);
            x = x.wrapping_mul(0x100_0000_01b3);
        }
        x
    };
    let (a, b) = (h(0xcbf2_9ce4_8422_2325), h(0x8422_2325_cbf2_9ce4));
    format!(
        "{:08x}-{:04x}-{:04x}-{:04x}-{:012x}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct P {
        a: f64,
        b: Vec<f64>,
    }

    #[test]
    fn positional_structs_are_refused() {
        assert!(parse_json::<P>(r#"{"a": 1, "b": [2, 3]}"#, "f").is_ok());
        let e = parse_json::<P>("[1, [2, 3]]", "f.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("f.json") && e.contains("named keys"), "{e}");
        let e = parse_json::<Vec<P>>(r#"[{"a": 1, "b": []}, [1, []]]"#, "f")
            .unwrap_err()
            .to_string();
        assert!(e.contains("[1]"), "{e}");
        // The adapter alone: nested, inside an option and an enum's struct variant, and
        // nothing after the document.
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Outer {
            p: Option<P>,
            e: Vec<E>,
        }
        #[derive(Debug, serde::Deserialize)]
        #[serde(rename_all = "snake_case")]
        enum E {
            S { x: f64 },
            T(f64, f64),
        }
        let ok = r#"{"p": {"a": 1, "b": [2]}, "e": [{"s": {"x": 1}}, {"t": [1, 2]}]}"#;
        let o = parse_json_named::<Outer>(ok, "f").unwrap();
        assert_eq!(o.p.map(|p| (p.a, p.b)), Some((1.0, vec![2.0])));
        assert!(
            matches!(o.e[..], [E::S { x }, E::T(a, b)] if (x, a, b) == (1.0, 1.0, 2.0)),
            "{:?}",
            o.e
        );
        for (bad, path) in [
            (r#"{"p": [1, [2]], "e": []}"#, "p"),
            (r#"{"p": null, "e": [{"t": [1, 2]}, {"s": [1]}]}"#, "e[1]"),
            ("[null, []]", "(document)"),
        ] {
            let e = parse_json_named::<Outer>(bad, "f.json")
                .unwrap_err()
                .to_string();
            assert!(e.contains("named keys") && e.contains(path), "{bad}: {e}");
        }
        let e = parse_json_named::<P>(r#"{"a": 1, "b": []} x"#, "f")
            .unwrap_err()
            .to_string();
        assert!(e.contains("trailing"), "{e}");
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let entries: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(entries.len(), 1, "temp file left behind");
    }
}
