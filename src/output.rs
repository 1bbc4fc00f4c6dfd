//! Output that is never torn: files written under a temporary name and renamed when
//! complete, folders built the same way, and stdout/stderr writes that return errors
//! instead of panicking.
//!
//! **Temporary names.** A file `dir/name` is written as `dir/.name.tmp-PID-N` (PID the
//! process id, N a counter within the process) and renamed onto `dir/name` once its bytes
//! are flushed and synced; a folder `dir/name` is built as `dir/.name.tmp-PID-N/` and
//! renamed at the end. A rename within one folder is atomic on POSIX file systems, so a
//! reader (or a second run writing the same path) sees the old file or the new one whole,
//! never a mix. On an error the temporary is removed. An interrupted run (SIGINT,
//! SIGTERM: [`crate::signals`]) renames nothing into place and removes its temporaries;
//! only a run killed outright (SIGKILL, a power cut) leaves a `.NAME.tmp-PID-N` entry,
//! never a partial file under the final name: such leftovers can be deleted safely.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use anyhow::{Context, Result};

/// Every temporary file and folder not yet renamed or removed, for [`remove_temporaries`].
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn registered(path: PathBuf) -> PathBuf {
    TEMPORARIES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(path.clone());
    path
}

fn released(path: &Path) {
    TEMPORARIES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|p| p != path);
}

/// Removes every temporary still in use (a second Ctrl-C, just before the process exits).
pub fn remove_temporaries() {
    let list = std::mem::take(&mut *TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner()));
    for p in list {
        let _ = fs::remove_dir_all(&p).or_else(|_| fs::remove_file(&p));
    }
}

/// The error of a write stopped by a signal: `main` exits with 130 on it. (Not
/// `ErrorKind::Interrupted`, which `write_all` retries for ever.)
fn stopped() -> io::Error {
    io::Error::other("interrupted")
}

/// A writer that stops once a signal asked the run to stop (checked per buffered block).
struct Stoppable<W>(W);

impl<W: Write> Write for Stoppable<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if crate::signals::requested() {
            return Err(stopped());
        }
        self.0.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.0.flush()
    }
}

/// The temporary sibling of `path`: `.NAME.tmp-PID-N` in the same folder.
pub fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let tmp = format!(".{name}.tmp-{}-{n}", std::process::id());
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

/// Writes `path` atomically: `body` writes into a buffered temporary file in the same
/// folder, which is flushed, synced and renamed onto `path`. On any error (in `body`
/// included) the temporary is removed and `path` is left as it was. Errors name `path`.
///
/// A path that exists and is not a regular file (`/dev/null`, `/dev/stdout`, a FIFO) is
/// written in place, as renaming over it would replace the device; a symbolic link to a
/// regular file is followed, its target replaced.
pub fn atomic_write(
    path: &Path,
    body: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<()> {
    let resolved;
    let path = match fs::metadata(path) {
        Ok(meta) if !meta.is_file() && !meta.is_dir() => return write_in_place(path, body),
        Ok(_) => {
            resolved = fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
            resolved.as_path()
        }
        Err(_) => path,
    };
    let tmp = registered(temp_path(path));
    let result = File::create(&tmp)
        .with_context(|| format!("cannot create {}", path.display()))
        .and_then(|file| {
            (|| {
                let mut w = BufWriter::new(Stoppable(file));
                body(&mut w)?;
                w.flush()?;
                let file = w.into_inner().map_err(|e| e.into_error())?.0;
                file.sync_all()?;
                if crate::signals::requested() {
                    return Err(stopped());
                }
                Ok(())
            })()
            .with_context(|| format!("cannot write {}", path.display()))
        })
        .and_then(|()| {
            fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
        });
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    released(&tmp);
    result
}

/// Writes a special file (a device, a FIFO) directly.
fn write_in_place(path: &Path, body: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<()> {
    let file = fs::OpenOptions::new()
        .write(true)
        .open(path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    let mut w = BufWriter::new(file);
    body(&mut w)
        .and_then(|()| w.flush())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Writes `bytes` to `path` atomically ([`atomic_write`]).
pub fn atomic_write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_write(path, |w| w.write_all(bytes))
}

/// A folder built under a temporary name (`.NAME.tmp-PID-N` beside it) and put in place
/// by [`AtomicDir::commit`]. Dropped without a commit (an error, a panic), it removes the
/// temporary folder; a killed run leaves only the temporary folder.
///
/// `commit` replaces an existing folder of the same name: the old one is first renamed
/// aside (`.NAME.old-PID-N`), the new one renamed in, then the old one deleted, so the
/// final name holds one run's whole output at every instant except between the two
/// renames.
pub struct AtomicDir {
    target: PathBuf,
    tmp: PathBuf,
    committed: bool,
}

impl AtomicDir {
    /// Creates the temporary folder for `target` (the parent folders as needed).
    pub fn new(target: &Path) -> Result<Self> {
        if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
            fs::create_dir_all(parent)
                .with_context(|| format!("cannot create {}", parent.display()))?;
        }
        let tmp = registered(temp_path(target));
        if let Err(e) = fs::create_dir(&tmp) {
            released(&tmp);
            return Err(e).with_context(|| format!("cannot create {}", target.display()));
        }
        Ok(Self {
            target: target.to_path_buf(),
            tmp,
            committed: false,
        })
    }

    /// The folder to write into now (the temporary one).
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// The final name.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Puts the folder in place under its final name (not once a signal asked the run to
    /// stop: the folder is then removed).
    pub fn commit(mut self) -> Result<()> {
        if crate::signals::requested() {
            return Err(stopped())
                .with_context(|| format!("{} not written", self.target.display()));
        }
        let err = || {
            format!(
                "cannot move the finished folder to {}",
                self.target.display()
            )
        };
        let old = if self.target.exists() {
            let name = self
                .target
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let old = self
                .target
                .with_file_name(format!(".{name}.old-{}", std::process::id()));
            let _ = fs::remove_dir_all(&old);
            fs::rename(&self.target, &old).with_context(err)?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = fs::rename(&self.tmp, &self.target) {
            if let Some(old) = &old {
                let _ = fs::rename(old, &self.target);
            }
            return Err(e).with_context(err);
        }
        self.committed = true;
        released(&self.tmp);
        if let Some(old) = old {
            let _ = fs::remove_dir_all(old);
        }
        Ok(())
    }
}

impl Drop for AtomicDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.tmp);
            released(&self.tmp);
        }
    }
}

/// Refuses `--out DIR` when DIR exists and holds an entry that `command` does not write
/// (`ours` false for its name): the folder is replaced whole when the run ends
/// ([`AtomicDir::commit`]), which must never delete someone's own files.
pub fn check_replaceable(dir: &Path, command: &str, ours: impl Fn(&str) -> bool) -> Result<()> {
    let meta = match fs::symlink_metadata(dir) {
        Ok(m) => m,
        Err(_) => return Ok(()),
    };
    if !meta.is_dir() {
        anyhow::bail!(
            "--out: {} exists and is not a folder; name a new folder",
            dir.display()
        );
    }
    let entries =
        fs::read_dir(dir).with_context(|| format!("--out: cannot read {}", dir.display()))?;
    for entry in entries {
        let name = entry
            .with_context(|| format!("--out: cannot read {}", dir.display()))?
            .file_name()
            .to_string_lossy()
            .into_owned();
        if !ours(&name) {
            anyhow::bail!(
                "--out: {} holds {name:?}, which {command} did not write; the folder is \
                 replaced whole at the end of the run, so name a new or empty folder",
                dir.display()
            );
        }
    }
    Ok(())
}

/// Writes formatted text to stdout, returning the error instead of panicking like
/// `print!` (a closed pipe is `ErrorKind::BrokenPipe`, which `main` turns into a quiet
/// exit).
#[allow(unused_macros)]
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)
    }};
}

/// `println!` that returns the error instead of panicking.
#[allow(unused_macros)]
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

/// `eprintln!` that never panics: a message that cannot be written to stderr is dropped
/// (there is nowhere left to report it).
#[allow(unused_macros)]
macro_rules! warnln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

#[allow(unused_imports)]
pub(crate) use {out, outln, warnln};

/// [`warnln!`] for callers outside this crate (the binary): one line on stderr, dropped
/// when stderr cannot take it.
pub fn warn(line: &str) {
    warnln!("{line}");
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("nppf-output-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_write_that_fails_midway_leaves_no_file() {
        let dir = scratch("fail");
        let path = dir.join("out.csv");
        let r = atomic_write(&path, |w| {
            w.write_all(b"a,b\n1,2\n")?;
            Err(io::Error::other("disk on fire"))
        });
        let e = format!("{:#}", r.unwrap_err());
        assert!(e.contains("cannot write") && e.contains("out.csv"), "{e}");
        assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
        // An existing file is left as it was.
        fs::write(&path, "old").unwrap();
        let _ = atomic_write(&path, |w| {
            w.write_all(b"new")?;
            Err(io::Error::other("x"))
        });
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(entries(&dir), ["out.csv"]);
        atomic_write_bytes(&path, b"new").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(entries(&dir), ["out.csv"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn concurrent_writers_end_with_one_whole_output() {
        let dir = scratch("race");
        let path = dir.join("big.csv");
        let rows = 20_000;
        std::thread::scope(|s| {
            for t in 0..4u8 {
                let path = &path;
                s.spawn(move || {
                    atomic_write(path, |w| {
                        for i in 0..rows {
                            writeln!(w, "{t},{i},{}", f64::from(i) * 1e-3)?;
                        }
                        Ok(())
                    })
                    .unwrap()
                });
            }
        });
        let text = fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), rows as usize);
        let writer = &lines[0][..1];
        for (i, l) in lines.iter().enumerate() {
            assert_eq!(*l, format!("{writer},{i},{}", i as f64 * 1e-3));
        }
        assert_eq!(entries(&dir), ["big.csv"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_written_in_place_and_links_followed() {
        atomic_write_bytes(Path::new("/dev/null"), b"x").unwrap();
        use std::os::unix::fs::FileTypeExt;
        assert!(fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
        let e = format!(
            "{:#}",
            atomic_write_bytes(Path::new("/dev/full"), b"x").unwrap_err()
        );
        assert!(e.starts_with("cannot write /dev/full"), "{e}");
        let dir = scratch("link");
        fs::write(dir.join("real.csv"), "old").unwrap();
        std::os::unix::fs::symlink(dir.join("real.csv"), dir.join("link.csv")).unwrap();
        atomic_write_bytes(&dir.join("link.csv"), b"new").unwrap();
        assert!(fs::symlink_metadata(dir.join("link.csv"))
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read_to_string(dir.join("real.csv")).unwrap(), "new");
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn temp_names_are_hidden_siblings_with_the_pid() {
        let t = temp_path(Path::new("some/dir/fig.png"));
        assert_eq!(t.parent(), Some(Path::new("some/dir")));
        let name = t.file_name().unwrap().to_string_lossy().into_owned();
        let prefix = format!(".fig.png.tmp-{}-", std::process::id());
        assert!(name.starts_with(&prefix), "{name}");
        assert_eq!(temp_path(Path::new("x")).parent(), Some(Path::new("")));
    }

    #[test]
    fn a_folder_appears_whole_or_not_at_all() {
        let dir = scratch("dir");
        let target = dir.join("figures");
        {
            let d = AtomicDir::new(&target).unwrap();
            fs::write(d.path().join("a.csv"), "1").unwrap();
            assert!(!target.exists());
            // Dropped without commit: nothing is left.
        }
        assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
        let d = AtomicDir::new(&target).unwrap();
        fs::write(d.path().join("a.csv"), "1").unwrap();
        d.commit().unwrap();
        assert_eq!(entries(&target), ["a.csv"]);
        // A second run replaces the first whole.
        let d = AtomicDir::new(&target).unwrap();
        fs::write(d.path().join("b.csv"), "2").unwrap();
        d.commit().unwrap();
        assert_eq!(entries(&target), ["b.csv"]);
        assert_eq!(entries(&dir), ["figures"]);
        fs::remove_dir_all(dir).unwrap();
    }
}
