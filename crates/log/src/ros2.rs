//! ROS 2 bags, in sqlite3 storage (`.db3`, schema versions 3 and 4: the `topics` and
//! `messages` columns read here are the same in both) or MCAP storage (`.mcap`, chunks
//! uncompressed or zstd-compressed; lz4 chunks are refused naming the compression): a bare
//! file, or a bag folder (with its `metadata.yaml`) whose `.db3` and `.mcap` files are read in
//! name order. A file is told to be MCAP by its magic bytes, not its name. The folder's file
//! list is taken from the folder itself, not from `metadata.yaml`: the shared
//! `ur10_validation_trajectory/` bag's metadata names `ros2.db3`, which is not there.
//!
//! `sensor_msgs/msg/JointState` is decoded from CDR following the bag's own schema text where
//! it carries one (an MCAP schema record; a schema-4 sqlite bag's `message_definitions`): the
//! fields are walked in the bag's order, those not read skipped by their declared type, and a
//! read field of an unexpected type refused before any message. A bag without schema text
//! (schema-3 sqlite) is decoded as the standard layout by [`JointState::decode`] (Header,
//! string[], three float64[]). Both are small hand-written readers: the crates that decode
//! CDR generically need the message's IDL at build time or a ROS install. Joints are matched
//! by name in every message, never by index (UR drivers publish them alphabetically); a
//! [`NameMap`] renames the log's names to the model's first. Time is the message's
//! `header.stamp` [s], as an f64: on stamps since the Unix epoch (about 1.7·10⁹ s) that keeps
//! about 0.24 µs, ample at 1 kHz.

use std::path::{Path, PathBuf};

use crate::cdr::Cdr;
use crate::error::LogError;
use crate::msgdef::JointStatePlan;
use crate::names::NameMap;
use crate::table::{Budget, Builder, InputKind, Row, RowCheck, Table};

pub(crate) const JOINT_STATE: &str = "sensor_msgs/msg/JointState";

/// What to read from a bag.
#[derive(Debug, Clone, Default)]
pub struct Ros2Options {
    /// The JointState topic; `None` takes the bag's only JointState topic.
    pub topic: Option<String>,
    /// The model's joints, in table order (after `names`); empty takes the first message's.
    pub joints: Vec<String>,
    /// Log joint name → model joint name.
    pub names: NameMap,
    /// Read `effort` as the input, of this kind. A UR driver publishes motor current there,
    /// a Panda joint torque: the unit is the user's statement.
    pub effort: Option<InputKind>,
    /// Memory budget.
    pub budget: Budget,
}

/// A decoded `sensor_msgs/msg/JointState`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointState {
    /// `header.stamp` [s].
    pub stamp: f64,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions [rad].
    pub position: Vec<f64>,
    /// Velocities [rad/s] (may be empty).
    pub velocity: Vec<f64>,
    /// Efforts (may be empty; unit per driver).
    pub effort: Vec<f64>,
}

impl JointState {
    /// Decodes CDR `bytes` as the standard layout (Header, string[], three float64[]); on
    /// failure, the field being read and why. Used where a bag carries no schema text.
    pub fn decode(bytes: &[u8]) -> Result<JointState, (&'static str, String)> {
        let mut c = Cdr::new(bytes).map_err(|e| ("encapsulation", e))?;
        let sec = c.i32().map_err(|e| ("header.stamp.sec", e))?;
        let nsec = c.u32().map_err(|e| ("header.stamp.nanosec", e))?;
        c.string().map_err(|e| ("header.frame_id", e))?;
        let name = c.strings().map_err(|e| ("name", e))?;
        Ok(JointState {
            stamp: sec as f64 + nsec as f64 * 1e-9,
            name,
            position: c.f64s().map_err(|e| ("position", e))?,
            velocity: c.f64s().map_err(|e| ("velocity", e))?,
            effort: c.f64s().map_err(|e| ("effort", e))?,
        })
    }
}

/// How a bag's JointStates are decoded: by the bag's own schema text where it carries one,
/// else by the standard layout.
#[derive(Debug, Clone)]
pub(crate) enum Decoder {
    Standard,
    Schema(JointStatePlan),
}

impl Decoder {
    /// The decoder for a schema of `encoding` and `text` (`None`: the bag has none), or the
    /// reason the schema cannot be read, as [`LogError::Schema`].
    pub(crate) fn new(
        file: &Path,
        topic: &str,
        schema: Option<(&str, &str)>,
    ) -> Result<Decoder, LogError> {
        match schema {
            None => Ok(Decoder::Standard),
            Some((_, text)) if text.trim().is_empty() => Ok(Decoder::Standard),
            Some((encoding, text)) => JointStatePlan::new(encoding, text)
                .map(Decoder::Schema)
                .map_err(|detail| LogError::Schema {
                    file: file.to_path_buf(),
                    topic: topic.to_string(),
                    detail,
                }),
        }
    }

    /// Decodes one message, read at `at`, as [`LogError::Cdr`] on failure.
    pub(crate) fn decode(
        &self,
        file: &Path,
        at: &str,
        bytes: &[u8],
    ) -> Result<JointState, LogError> {
        let r = match self {
            Decoder::Standard => JointState::decode(bytes).map_err(|(f, d)| (f.to_string(), d)),
            Decoder::Schema(p) => p.decode(bytes),
        };
        r.map_err(|(field, detail)| LogError::Cdr {
            file: file.to_path_buf(),
            at: at.to_string(),
            field,
            detail,
        })
    }
}

/// The storage files of a bag: the file itself, or a folder's `.db3` and `.mcap` files in
/// name order.
fn bag_files(path: &Path) -> Result<Vec<PathBuf>, LogError> {
    let io = |source| LogError::Io {
        file: path.to_path_buf(),
        source,
    };
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut v: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "db3" || x == "mcap"))
        .collect();
    v.sort();
    if v.is_empty() {
        return Err(LogError::Empty {
            file: path.to_path_buf(),
        });
    }
    Ok(v)
}

/// True when `file` starts with the MCAP magic (else it is read as sqlite).
fn is_mcap(file: &Path) -> Result<bool, LogError> {
    use std::io::Read;
    let mut head = [0u8; 8];
    let n = std::fs::File::open(file)
        .and_then(|f| f.take(8).read(&mut head))
        .map_err(|source| LogError::Io {
            file: file.to_path_buf(),
            source,
        })?;
    Ok(head[..n] == *mcap::MAGIC)
}

/// Reads the joint states of the bag at `path`: a `.db3` or `.mcap` file (told apart by the
/// MCAP magic), or a bag folder of them. Both storages give the same table for the same
/// messages.
pub fn read_ros2(path: &Path, opts: &Ros2Options) -> Result<Table, LogError> {
    let mut reader: Option<Reader> = None;
    for file in bag_files(path)? {
        if is_mcap(&file)? {
            crate::mcap_bag::read_file(&file, opts, &mut reader)?;
        } else {
            read_db3(&file, opts, &mut reader)?;
        }
    }
    finish(reader, path)
}

/// Reads an MCAP bag held in memory; `name` names it in errors. See [`read_ros2`].
pub fn read_mcap_from(name: &Path, bytes: &[u8], opts: &Ros2Options) -> Result<Table, LogError> {
    let mut reader = None;
    crate::mcap_bag::read_from(name, bytes, bytes.len() as u64, opts, &mut reader)?;
    finish(reader, name)
}

fn finish(reader: Option<Reader>, path: &Path) -> Result<Table, LogError> {
    reader
        .ok_or_else(|| LogError::Empty {
            file: path.to_path_buf(),
        })?
        .b
        .finish()
}

/// Reads one sqlite3 storage file into `reader`.
fn read_db3(file: &Path, opts: &Ros2Options, reader: &mut Option<Reader>) -> Result<(), LogError> {
    let mut cur = DbCursor::open(file, opts)?;
    if cur.count as u64 > opts.budget.max_samples as u64 {
        return Err(LogError::Budget {
            file: file.to_path_buf(),
            at: format!("{} messages", cur.count),
            limit: opts.budget.max_samples,
        });
    }
    while let Some((at, js)) = cur.next()? {
        push(reader, file, &at, &js, opts, cur.count)?;
    }
    Ok(())
}

/// Messages held at once by a [`DbCursor`]: the bounded look-ahead of a streamed sqlite bag.
const DB_PAGE: i64 = 2048;

/// The JointState messages of one sqlite3 storage file, in (timestamp, id) order, fetched
/// [`DB_PAGE`] at a time (each page a query resuming after the last row read, so that no
/// statement outlives a call and at most one page is held).
pub(crate) struct DbCursor {
    file: PathBuf,
    con: rusqlite::Connection,
    topic: i64,
    decoder: Decoder,
    /// Messages of the topic in the file.
    pub(crate) count: usize,
    page: std::collections::VecDeque<Vec<u8>>,
    last: (i64, i64),
    end: bool,
    /// Messages read.
    k: usize,
}

impl DbCursor {
    pub(crate) fn open(file: &Path, opts: &Ros2Options) -> Result<DbCursor, LogError> {
        let con = open(file)?;
        let (topic, name) = joint_topic(file, &con, opts.topic.as_deref())?;
        let sql = |source| LogError::Sqlite {
            file: file.to_path_buf(),
            source,
        };
        let schema = schema_text(&con).map_err(sql)?;
        let decoder = Decoder::new(
            file,
            &name,
            schema.as_ref().map(|(e, t)| (e.as_str(), t.as_str())),
        )?;
        let count: i64 = con
            .query_row(
                "SELECT count(*) FROM messages WHERE topic_id = ?1",
                [topic],
                |r| r.get(0),
            )
            .map_err(sql)?;
        Ok(DbCursor {
            file: file.to_path_buf(),
            con,
            topic,
            decoder,
            count: usize::try_from(count).unwrap_or(0),
            page: std::collections::VecDeque::new(),
            last: (i64::MIN, i64::MIN),
            end: false,
            k: 0,
        })
    }

    /// The next page of messages after `last`.
    fn fetch(&mut self) -> Result<(), rusqlite::Error> {
        let mut stmt = self.con.prepare_cached(
            "SELECT timestamp, id, data FROM messages WHERE topic_id = ?1 AND timestamp >= ?2 \
             AND (timestamp > ?2 OR id > ?3) ORDER BY timestamp, id LIMIT ?4",
        )?;
        let mut rows = stmt.query(rusqlite::params![
            self.topic,
            self.last.0,
            self.last.1,
            DB_PAGE
        ])?;
        let mut got = 0;
        while let Some(r) = rows.next()? {
            self.last = (r.get(0)?, r.get(1)?);
            self.page.push_back(r.get(2)?);
            got += 1;
        }
        self.end = got < DB_PAGE;
        Ok(())
    }

    /// The next message, decoded, with where it was read ("message k"); `None` at the end.
    pub(crate) fn next(&mut self) -> Result<Option<(String, JointState)>, LogError> {
        if self.page.is_empty() && !self.end {
            self.fetch().map_err(|source| LogError::Sqlite {
                file: self.file.clone(),
                source,
            })?;
        }
        let Some(data) = self.page.pop_front() else {
            return Ok(None);
        };
        self.k += 1;
        let at = format!("message {}", self.k);
        let js = self.decoder.decode(&self.file, &at, &data)?;
        Ok(Some((at, js)))
    }
}

/// Hands one decoded message to the table being built (made on the first message, whose
/// names give the joints when none were asked for; `expect` messages are reserved for).
pub(crate) fn push(
    reader: &mut Option<Reader>,
    file: &Path,
    at: &str,
    js: &JointState,
    opts: &Ros2Options,
    expect: usize,
) -> Result<(), LogError> {
    let rd = match reader {
        Some(rd) => rd,
        None => {
            let rd = reader.insert(Reader::new(file, opts, js));
            rd.b.reserve(expect);
            rd
        }
    };
    rd.push(file, at, js, opts)
}

/// The bag's JointState definition (encoding, text) from its `message_definitions` table
/// (schema 4, rosbag2 Iron on; rosbags writes it too), if it has one.
fn schema_text(con: &rusqlite::Connection) -> Result<Option<(String, String)>, rusqlite::Error> {
    let has: i64 = con.query_row(
        "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'message_definitions'",
        [],
        |r| r.get(0),
    )?;
    if has == 0 {
        return Ok(None);
    }
    let mut stmt = con.prepare(
        "SELECT encoding, encoded_message_definition FROM message_definitions WHERE topic_type = ?1",
    )?;
    let mut rows = stmt.query([JOINT_STATE])?;
    match rows.next()? {
        Some(r) => Ok(Some((r.get(0)?, r.get(1)?))),
        None => Ok(None),
    }
}

fn open(file: &Path) -> Result<rusqlite::Connection, LogError> {
    if !file.is_file() {
        return Err(LogError::Io {
            file: file.to_path_buf(),
            source: std::io::ErrorKind::NotFound.into(),
        });
    }
    rusqlite::Connection::open_with_flags(file, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY).map_err(
        |source| LogError::Sqlite {
            file: file.to_path_buf(),
            source,
        },
    )
}

/// The id of the JointState topic (the one asked for, else the only one); none gives one
/// line naming the topics and types found.
fn joint_topic(
    file: &Path,
    con: &rusqlite::Connection,
    asked: Option<&str>,
) -> Result<(i64, String), LogError> {
    let sql = |source| LogError::Sqlite {
        file: file.to_path_buf(),
        source,
    };
    let mut stmt = con
        .prepare("SELECT id, name, type FROM topics ORDER BY id")
        .map_err(sql)?;
    let topics: Vec<(i64, String, String)> = stmt
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
        .map_err(sql)?
        .collect::<Result<_, _>>()
        .map_err(sql)?;
    let fit: Vec<&(i64, String, String)> = topics
        .iter()
        .filter(|(_, n, t)| t == JOINT_STATE && asked.is_none_or(|a| a == n))
        .collect();
    match fit.as_slice() {
        [one] => Ok((one.0, one.1.clone())),
        _ => Err(no_joint_states(
            file,
            asked,
            fit.len(),
            topics.iter().map(|(_, n, t)| (n.as_str(), t.as_str())),
        )),
    }
}

/// The one-line refusal of a bag without the JointState topic asked for (`fit` topics fit):
/// the topics and types it has.
pub(crate) fn no_joint_states<'a>(
    file: &Path,
    asked: Option<&str>,
    fit: usize,
    topics: impl Iterator<Item = (&'a str, &'a str)>,
) -> LogError {
    LogError::NoJointStates {
        file: file.to_path_buf(),
        asked: match (asked, fit) {
            (Some(a), _) => format!(" named `{a}`"),
            (None, 0) => String::new(),
            (None, _) => " chosen (several: name one)".into(),
        },
        found: topics
            .map(|(n, t)| format!("{n} ({t})"))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// Matches each message's names to the model's joints, into one reused row.
pub(crate) struct Matcher {
    joints: Vec<String>,
    /// The names of the last message matched, and where each joint is among them.
    names: Option<Vec<String>>,
    index: Vec<usize>,
    row: Row,
    qd: bool,
    effort: bool,
}

impl Matcher {
    /// The joints asked for (`opts.joints`), else the first message's names (renamed).
    fn new(opts: &Ros2Options, first: &JointState) -> Matcher {
        let joints: Vec<String> = if opts.joints.is_empty() {
            first
                .name
                .iter()
                .map(|n| opts.names.apply(n).to_string())
                .collect()
        } else {
            opts.joints.clone()
        };
        let qd = !first.velocity.is_empty();
        let n = joints.len();
        Matcher {
            joints,
            names: None,
            index: Vec::new(),
            row: Row::sized(n, qd, opts.effort.is_some()),
            qd,
            effort: opts.effort.is_some(),
        }
    }

    /// Where each joint is in the messages named as `js` is (a driver sends the same names
    /// in every message: the match is made again only when they change).
    fn index_of(
        &mut self,
        file: &Path,
        at: &str,
        js: &JointState,
        names: &NameMap,
    ) -> Result<(), LogError> {
        let renamed: Vec<&str> = js.name.iter().map(|n| names.apply(n)).collect();
        self.index.clear();
        for want in &self.joints {
            let Some(i) = renamed.iter().position(|n| n == want) else {
                self.names = None;
                return Err(LogError::MissingJoint {
                    file: file.to_path_buf(),
                    at: at.into(),
                    joint: want.clone(),
                    found: renamed.join(", "),
                });
            };
            self.index.push(i);
        }
        self.names = Some(js.name.clone());
        Ok(())
    }

    /// `js`, read at `at`, into `row` by joint name.
    fn fill(
        &mut self,
        file: &Path,
        at: &str,
        js: &JointState,
        names: &NameMap,
    ) -> Result<(), LogError> {
        let cdr = |field: &str, detail: String| LogError::Cdr {
            file: file.to_path_buf(),
            at: at.into(),
            field: field.into(),
            detail,
        };
        let m = js.name.len();
        for (field, v, need) in [
            ("position", &js.position, true),
            ("velocity", &js.velocity, self.qd),
            ("effort", &js.effort, self.effort),
        ] {
            if need && v.len() != m {
                return Err(cdr(field, format!("{} values for {m} names", v.len())));
            }
        }
        if self.names.as_ref() != Some(&js.name) {
            self.index_of(file, at, js, names)?;
        }
        for (j, &i) in self.index.iter().enumerate() {
            self.row.q[j] = js.position[i];
            if self.qd {
                self.row.qd[j] = js.velocity[i];
            }
            if self.effort {
                self.row.input[j] = js.effort[i];
            }
        }
        self.row.t = js.stamp;
        Ok(())
    }
}

/// Matches each message's names to the table's joints and builds the table.
pub(crate) struct Reader {
    b: Builder,
    m: Matcher,
}

impl Reader {
    fn new(file: &Path, opts: &Ros2Options, first: &JointState) -> Reader {
        let m = Matcher::new(opts, first);
        let b = Builder::new(
            file,
            "header.stamp",
            m.joints.clone(),
            m.qd,
            opts.effort,
            opts.budget,
        );
        Reader { b, m }
    }

    fn push(
        &mut self,
        file: &Path,
        at: &str,
        js: &JointState,
        opts: &Ros2Options,
    ) -> Result<(), LogError> {
        self.m.fill(file, at, js, &opts.names)?;
        self.b.push(&|| at.to_string(), &self.m.row)
    }
}

/// One storage file's messages, whichever the storage.
// A stream holds one cursor for the file it reads: the variants' sizes (512 and 264 bytes)
// cost nothing worth an indirection.
#[allow(clippy::large_enum_variant)]
enum Cursor {
    Db(DbCursor),
    Mcap(crate::mcap_bag::McapCursor<std::io::BufReader<std::fs::File>>),
}

impl Cursor {
    fn open(file: &Path, opts: &Ros2Options) -> Result<Cursor, LogError> {
        Ok(if is_mcap(file)? {
            Cursor::Mcap(crate::mcap_bag::McapCursor::open(file, opts)?)
        } else {
            Cursor::Db(DbCursor::open(file, opts)?)
        })
    }

    fn next(&mut self) -> Result<Option<(String, JointState)>, LogError> {
        match self {
            Cursor::Db(c) => c.next(),
            Cursor::Mcap(c) => c.next(),
        }
    }
}

/// A ROS 2 bag read one message at a time ([`crate::Samples`]): a sqlite file is read a page
/// of 2048 messages at a time, an MCAP file a record (or chunk) at a time, so that
/// memory does not grow with the bag. The joints, their match by name and the checks are
/// [`read_ros2`]'s; the samples are in `opts.joints`' order (else the first message's).
pub struct Ros2Samples {
    files: std::vec::IntoIter<PathBuf>,
    file: PathBuf,
    cur: Cursor,
    topic: Option<String>,
    names: NameMap,
    m: Matcher,
    check: RowCheck,
    kind: Option<InputKind>,
    pending: Option<(String, JointState)>,
    at: String,
}

impl Ros2Samples {
    /// Opens the bag at `path` (a storage file or a bag folder) and reads its first message.
    pub fn open(path: &Path, opts: &Ros2Options) -> Result<Ros2Samples, LogError> {
        let mut files = bag_files(path)?.into_iter();
        loop {
            let Some(file) = files.next() else {
                return Err(LogError::Empty {
                    file: path.to_path_buf(),
                });
            };
            let mut cur = Cursor::open(&file, opts)?;
            let Some(first) = cur.next()? else {
                continue;
            };
            let m = Matcher::new(opts, &first.1);
            return Ok(Ros2Samples {
                check: RowCheck::new(&file, "header.stamp", m.joints.clone()),
                files,
                file,
                cur,
                topic: opts.topic.clone(),
                names: opts.names.clone(),
                m,
                kind: opts.effort,
                pending: Some(first),
                at: String::new(),
            });
        }
    }

    /// The next message of the bag, across its files; `None` at the end.
    fn message(&mut self) -> Result<Option<(String, JointState)>, LogError> {
        if let Some(p) = self.pending.take() {
            return Ok(Some(p));
        }
        loop {
            if let Some(m) = self.cur.next()? {
                return Ok(Some(m));
            }
            let Some(file) = self.files.next() else {
                return Ok(None);
            };
            let opts = Ros2Options {
                topic: self.topic.clone(),
                ..Ros2Options::default()
            };
            self.cur = Cursor::open(&file, &opts)?;
            self.file = file;
        }
    }
}

impl crate::Samples for Ros2Samples {
    fn file(&self) -> &Path {
        &self.file
    }
    fn joints(&self) -> &[String] {
        &self.m.joints
    }
    fn has_qd(&self) -> bool {
        self.m.qd
    }
    fn input_kind(&self) -> Option<InputKind> {
        self.kind
    }
    fn next_sample(&mut self) -> Result<Option<&Row>, LogError> {
        loop {
            let Some((at, js)) = self.message()? else {
                return Ok(None);
            };
            self.m.fill(&self.file, &at, &js, &self.names)?;
            self.at = at;
            let at = &self.at;
            if self.check.accept(&|| at.clone(), &self.m.row)? {
                return Ok(Some(&self.m.row));
            }
        }
    }
    fn at(&self) -> String {
        self.at.clone()
    }
    fn repeats_dropped(&self) -> usize {
        self.check.repeats
    }
}
