//! The one writer of every output: a set of files written whole or not at all ([`write_set`]),
//! and one file the same way ([`write_file`]).

use crate::error::{Context, Result, bail};
use std::path::{Component, Path, PathBuf};

/// What kind of thing an existing output path is, for the refusal message.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_dir() {
        "a folder"
    } else if t.is_file() {
        "a regular file"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Refuses an output folder that exists and is not a folder (a file, a device, a FIFO, …):
/// [`write_set`]'s first check, for a caller that computes for long before it writes.
pub fn check_out_dir(dir: &Path) -> Result<()> {
    check_existing(dir, true)
}

/// Refuses an output file that exists and is not a regular file: writing "into" `/dev/null`, a
/// FIFO, a socket or a folder would replace it (as root, the device node) or fail half-way.
fn check_out_file(path: &Path) -> Result<()> {
    check_existing(path, false)
}

/// `path` is absent, or a folder (`folder`) or a regular file (otherwise).
fn check_existing(path: &Path, folder: bool) -> Result<()> {
    let (what, want) = if folder {
        ("output folder", "a folder")
    } else {
        ("output", "a regular file")
    };
    match std::fs::metadata(path) {
        Ok(m) if (folder && m.is_dir()) || (!folder && m.is_file()) => Ok(()),
        Ok(m) => bail!(
            "{what} {} is {}: only {want} (or a new name) can be written",
            path.display(),
            kind_of(&m)
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("{what} {}", path.display())),
    }
}

/// Writes `bytes` to `path` whole or not at all ([`write_set`] with one file). An existing
/// `path` that is not a regular file is refused.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .with_context(|| format!("output {} has no file name", path.display()))?;
    check_out_file(path)?;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    write_set(
        dir,
        &[(name.to_string_lossy().into_owned(), bytes.to_vec())],
    )?;
    Ok(())
}

/// The one writer of every output: writes `files` (paths relative to `dir`) under `dir` whole
/// or not at all, and on any error leaves `dir` exactly as it was.
///
/// Every check comes first (each path relative, inside `dir`, named once; `dir` a folder or
/// new; each target absent or a regular file, each folder on the way absent or a folder). The
/// files are then written into a staging folder on the same file system:
/// - a new `dir`: the staging folder is created next to it and renamed into place as a whole
///   (one atomic rename), and any missing parent created for it is removed again on failure;
/// - an existing `dir` (other files of the user's are kept): the staging folder is inside it,
///   and each file is renamed into place, the file it replaces moved aside first; if any rename
///   fails, the new files are taken out and the old ones put back.
///
/// Returns the paths written.
pub fn write_set(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<Vec<PathBuf>> {
    check_set(dir, files)?;
    check_out_dir(dir)?;
    let exists = dir.is_dir();
    if exists {
        check_targets(dir, files)?;
    }
    let staging = staging_folder(dir, exists);
    // The first missing ancestor of the staging folder: created here, removed on failure.
    let created = staging
        .ancestors()
        .skip(1)
        .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
        .last()
        .map(Path::to_path_buf);
    let undo_stage = || {
        let _ = std::fs::remove_dir_all(&staging);
        if let Some(c) = &created {
            let _ = std::fs::remove_dir_all(c);
        }
    };
    if let Err(e) = stage(&staging, files) {
        undo_stage();
        return Err(e);
    }
    let written: Vec<PathBuf> = files.iter().map(|(rel, _)| dir.join(rel)).collect();
    if !exists {
        if let Err(e) = std::fs::rename(&staging, dir) {
            undo_stage();
            return Err(e).with_context(|| format!("renaming into {}", dir.display()));
        }
        return Ok(written);
    }
    let r = commit_into(dir, &staging, files);
    let _ = std::fs::remove_dir_all(&staging);
    r.map(|()| written)
}

/// A set of files written whole or not at all as [`write_set`] writes it, for outputs too
/// long to hold in memory: each file is streamed ([`StagedSet::create`]) or put whole
/// ([`StagedSet::put`]) into the staging folder, and [`StagedSet::commit`] moves the set into
/// place as [`write_set`] does. Dropped without a commit (an error half-way), it removes the
/// staging folder and any parent it created: nothing is written.
#[derive(Debug)]
pub struct StagedSet {
    dir: PathBuf,
    staging: PathBuf,
    exists: bool,
    created: Option<PathBuf>,
    /// The set's paths (with empty contents: the checks and the commit read only the names).
    names: Vec<(String, Vec<u8>)>,
    committed: bool,
}

impl StagedSet {
    /// Checks `names` under `dir` as [`write_set`] does and creates the staging folder.
    pub fn begin(dir: &Path, names: &[&str]) -> Result<StagedSet> {
        let names: Vec<(String, Vec<u8>)> = names
            .iter()
            .map(|n| ((*n).to_string(), Vec::new()))
            .collect();
        check_set(dir, &names)?;
        check_out_dir(dir)?;
        let exists = dir.is_dir();
        if exists {
            check_targets(dir, &names)?;
        }
        let staging = staging_folder(dir, exists);
        let created = staging
            .ancestors()
            .skip(1)
            .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
            .last()
            .map(Path::to_path_buf);
        let set = StagedSet {
            dir: dir.to_path_buf(),
            staging,
            exists,
            created,
            names,
            committed: false,
        };
        std::fs::create_dir_all(&set.staging)
            .with_context(|| format!("creating {}", set.staging.display()))?;
        Ok(set)
    }

    /// The staged file `rel` (one of the set's names), created empty, to stream into.
    pub fn create(&self, rel: &str) -> Result<std::fs::File> {
        if !self.names.iter().any(|(n, _)| n == rel) {
            bail!("output file '{rel}' is not in the set begun");
        }
        let p = self.staging.join(rel);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        std::fs::File::create(&p).with_context(|| format!("writing {}", p.display()))
    }

    /// The staged file `rel` (one of the set's names), written whole.
    pub fn put(&self, rel: &str, bytes: &[u8]) -> Result<()> {
        use std::io::Write;
        let mut f = self.create(rel)?;
        f.write_all(bytes)
            .with_context(|| format!("writing {}", self.staging.join(rel).display()))
    }

    /// Moves every file of the set into place, or none (see [`write_set`]). Every name must
    /// have been created or put. Returns the paths written.
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        for (rel, _) in &self.names {
            if !self.staging.join(rel).is_file() {
                bail!("output file '{rel}' was never written");
            }
        }
        let written: Vec<PathBuf> = self
            .names
            .iter()
            .map(|(rel, _)| self.dir.join(rel))
            .collect();
        if !self.exists {
            std::fs::rename(&self.staging, &self.dir)
                .with_context(|| format!("renaming into {}", self.dir.display()))?;
            self.committed = true;
            return Ok(written);
        }
        let r = commit_into(&self.dir, &self.staging, &self.names);
        let _ = std::fs::remove_dir_all(&self.staging);
        self.committed = true;
        r.map(|()| written)
    }
}

impl Drop for StagedSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
            if let Some(c) = &self.created {
                let _ = std::fs::remove_dir_all(c);
            }
        }
    }
}

/// Each path relative, inside `dir`, and named once.
fn check_set(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<()> {
    let mut seen = std::collections::BTreeSet::new();
    for (rel, _) in files {
        let p = Path::new(rel);
        if p.as_os_str().is_empty()
            || p.is_absolute()
            || p.components().any(|c| !matches!(c, Component::Normal(_)))
        {
            bail!("output path '{rel}' must be relative and stay inside the output folder");
        }
        if !seen.insert(p.to_path_buf()) {
            bail!(
                "output file '{rel}' would be written twice in {}",
                dir.display()
            );
        }
    }
    Ok(())
}

/// In an existing `dir`: each target absent or a regular file, each folder on the way absent
/// or a folder.
fn check_targets(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<()> {
    for (rel, _) in files {
        let mut at = dir.to_path_buf();
        let parts: Vec<_> = Path::new(rel).components().collect();
        for (k, c) in parts.iter().enumerate() {
            at.push(c);
            if k + 1 < parts.len() {
                check_out_dir(&at)?;
            } else {
                check_out_file(&at)?;
            }
        }
    }
    Ok(())
}

/// The staging folder on the same file system: inside an existing `dir`, else beside it.
fn staging_folder(dir: &Path, exists: bool) -> PathBuf {
    let pid = std::process::id();
    let tag = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    if exists {
        dir.join(format!(".staging-{pid}"))
    } else {
        let parent = dir
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        parent.join(format!(".{tag}.staging-{pid}"))
    }
}

/// Writes every file under `staging`.
fn stage(staging: &Path, files: &[(String, Vec<u8>)]) -> Result<()> {
    std::fs::create_dir_all(staging).with_context(|| format!("creating {}", staging.display()))?;
    for (rel, bytes) in files {
        let p = staging.join(rel);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}

/// Moves the staged files into the existing `dir`, or none of them: see [`write_set`].
fn commit_into(dir: &Path, staging: &Path, files: &[(String, Vec<u8>)]) -> Result<()> {
    let aside = staging.join(".replaced");
    // What was done, to undo in reverse: a folder created, or a file placed (with where the
    // file it replaced was put).
    enum Step {
        Folder(PathBuf),
        Placed(PathBuf, Option<PathBuf>),
    }
    let mut done: Vec<Step> = Vec::new();
    let place = |done: &mut Vec<Step>| -> Result<()> {
        for (k, (rel, _)) in files.iter().enumerate() {
            let to = dir.join(rel);
            if let Some(parent) = Path::new(rel).parent() {
                let mut at = dir.to_path_buf();
                for c in parent.components() {
                    at.push(c);
                    if !at.exists() {
                        std::fs::create_dir(&at)
                            .with_context(|| format!("creating {}", at.display()))?;
                        done.push(Step::Folder(at.clone()));
                    }
                }
            }
            let old = if to.exists() {
                std::fs::create_dir_all(&aside)
                    .with_context(|| format!("creating {}", aside.display()))?;
                let keep = aside.join(k.to_string());
                std::fs::rename(&to, &keep)
                    .with_context(|| format!("moving the old {} aside", to.display()))?;
                Some(keep)
            } else {
                None
            };
            let r = std::fs::rename(staging.join(rel), &to);
            done.push(Step::Placed(to.clone(), old));
            r.with_context(|| format!("renaming into {}", to.display()))?;
        }
        Ok(())
    };
    let r = place(&mut done);
    if r.is_err() {
        for step in done.into_iter().rev() {
            match step {
                Step::Placed(to, old) => {
                    if let Some(old) = old {
                        let _ = std::fs::rename(old, &to);
                    } else {
                        let _ = std::fs::remove_file(&to);
                    }
                }
                Step::Folder(f) => {
                    let _ = std::fs::remove_dir(f);
                }
            }
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ftarm-cli-util-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn tree(dir: &Path) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let p = e.path();
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                if p.is_dir() {
                    m.insert(rel + "/", String::new());
                    stack.push(p);
                } else {
                    m.insert(rel, std::fs::read_to_string(&p).unwrap());
                }
            }
        }
        m
    }

    fn set(files: &[(&str, &str)]) -> Vec<(String, Vec<u8>)> {
        files
            .iter()
            .map(|(a, b)| (a.to_string(), b.as_bytes().to_vec()))
            .collect()
    }

    #[test]
    fn a_new_folder_is_renamed_into_place_whole() {
        let root = scratch("new");
        let dir = root.join("a/b/out");
        write_set(&dir, &set(&[("x.txt", "1"), ("sub/y.txt", "2")])).unwrap();
        assert_eq!(
            tree(&dir),
            BTreeMap::from([
                ("x.txt".into(), "1".into()),
                ("sub/".into(), String::new()),
                ("sub/y.txt".into(), "2".into())
            ])
        );
        // No staging folder left beside it.
        assert_eq!(tree(&root.join("a/b")).len(), 4);
    }

    #[test]
    fn an_existing_folder_keeps_the_users_files() {
        let dir = scratch("existing");
        std::fs::write(dir.join("mine.txt"), "keep").unwrap();
        std::fs::write(dir.join("x.txt"), "old").unwrap();
        write_set(&dir, &set(&[("x.txt", "new")])).unwrap();
        assert_eq!(
            tree(&dir),
            BTreeMap::from([
                ("mine.txt".into(), "keep".into()),
                ("x.txt".into(), "new".into())
            ])
        );
    }

    #[test]
    fn a_failing_rename_puts_everything_back() {
        let dir = scratch("rollback");
        std::fs::write(dir.join("a.txt"), "old a").unwrap();
        let before = tree(&dir);
        // Staged: a.txt and new/b.txt, but c.txt is missing, so its rename fails after the
        // first two were placed.
        let staging = dir.join(".staging-test");
        std::fs::create_dir_all(staging.join("new")).unwrap();
        std::fs::write(staging.join("a.txt"), "new a").unwrap();
        std::fs::write(staging.join("new/b.txt"), "b").unwrap();
        let files = set(&[("a.txt", ""), ("new/b.txt", ""), ("c.txt", "")]);
        let e = commit_into(&dir, &staging, &files).unwrap_err();
        assert!(e.line().contains("c.txt"), "{}", e.line());
        std::fs::remove_dir_all(&staging).unwrap();
        assert_eq!(tree(&dir), before);
    }

    #[test]
    fn a_staged_set_streams_then_commits_or_leaves_nothing() {
        use std::io::Write;
        let root = scratch("staged");
        let dir = root.join("a/out");
        {
            let set = StagedSet::begin(&dir, &["big.csv", "s.json"]).unwrap();
            let mut f = set.create("big.csv").unwrap();
            f.write_all(b"1,2\n").unwrap();
            // Dropped half-way: nothing written, the parent it made removed too.
        }
        assert!(!root.join("a").exists());
        let set = StagedSet::begin(&dir, &["big.csv", "s.json"]).unwrap();
        writeln!(set.create("big.csv").unwrap(), "1,2").unwrap();
        assert!(set.create("other").is_err());
        set.put("s.json", b"{}").unwrap();
        set.commit().unwrap();
        assert_eq!(
            tree(&dir),
            BTreeMap::from([
                ("big.csv".into(), "1,2\n".into()),
                ("s.json".into(), "{}".into())
            ])
        );
        assert_eq!(tree(&root.join("a")).len(), 3);
        // Into the existing folder: a set missing a file is refused and changes nothing.
        let set = StagedSet::begin(&dir, &["big.csv", "s.json"]).unwrap();
        set.put("s.json", b"new").unwrap();
        assert!(set.commit().is_err());
        assert_eq!(std::fs::read_to_string(dir.join("s.json")).unwrap(), "{}");
        assert_eq!(tree(&dir).len(), 2);
    }

    #[test]
    fn bad_sets_and_targets_are_refused_before_anything_is_written() {
        let dir = scratch("refused");
        for files in [
            set(&[("x", "1"), ("x", "2")]),
            set(&[("../x", "1")]),
            set(&[("/etc/x", "1")]),
            set(&[("", "1")]),
        ] {
            assert!(write_set(&dir.join("out"), &files).is_err());
        }
        std::fs::create_dir_all(dir.join("d/x.txt")).unwrap();
        let e = write_set(&dir.join("d"), &set(&[("y.txt", "1"), ("x.txt", "2")])).unwrap_err();
        assert!(e.line().contains("is a folder"), "{}", e.line());
        let e = write_file(&dir.join("d"), b"1").unwrap_err();
        assert!(e.line().contains("is a folder"), "{}", e.line());
        std::fs::write(dir.join("f"), "file").unwrap();
        let e = write_set(&dir.join("f"), &set(&[("y.txt", "1")])).unwrap_err();
        assert!(e.line().contains("is a regular file"), "{}", e.line());
        assert!(!dir.join("out").exists());
        assert_eq!(
            tree(&dir),
            BTreeMap::from([
                ("d/".into(), String::new()),
                ("d/x.txt/".into(), String::new()),
                ("f".into(), "file".into())
            ])
        );
    }
}
