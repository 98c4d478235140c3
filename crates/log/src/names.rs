//! The joint-name map: log name → model name (the Panda bag says `fer_joint1`, the Panda
//! URDF `panda_joint1`). Joints are always matched by name, never by position.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::LogError;

/// Log joint name → model joint name. Names not in the map pass unchanged.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NameMap {
    map: BTreeMap<String, String>,
}

impl NameMap {
    /// The empty map (every name passes unchanged).
    pub fn new() -> NameMap {
        NameMap::default()
    }

    /// Parses `log=model,log=model,...` (the command-line form). `file` is named in errors.
    pub fn parse(file: &Path, text: &str) -> Result<NameMap, LogError> {
        let mut map = BTreeMap::new();
        for pair in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let bad = |detail: String| LogError::BadMap {
                file: file.to_path_buf(),
                detail,
            };
            let (from, to) = pair
                .split_once('=')
                .ok_or_else(|| bad(format!("name map entry {pair:?} is not log=model")))?;
            let (from, to) = (from.trim(), to.trim());
            if from.is_empty() || to.is_empty() {
                return Err(bad(format!("name map entry {pair:?} has an empty name")));
            }
            if map.insert(from.to_string(), to.to_string()).is_some() {
                return Err(bad(format!("name map names `{from}` twice")));
            }
        }
        Ok(NameMap { map })
    }

    /// Adds one pair.
    pub fn insert(&mut self, log: &str, model: &str) {
        self.map.insert(log.to_string(), model.to_string());
    }

    /// The model name of log joint `name`.
    pub fn apply<'a>(&'a self, name: &'a str) -> &'a str {
        self.map.get(name).map_or(name, String::as_str)
    }
}
