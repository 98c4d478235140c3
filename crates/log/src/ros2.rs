//! ROS 2 bags in sqlite3 storage (`.db3`, schema versions 3 and 4: the `topics` and
//! `messages` columns read here are the same in both): a bare `.db3` file, or a bag folder
//! (with its `metadata.yaml`) whose `.db3` files are read in name order. The folder's file
//! list is taken from the folder itself, not from `metadata.yaml`: the shared
//! `ur10_validation_trajectory/` bag's metadata names `ros2.db3`, which is not there.
//!
//! `sensor_msgs/msg/JointState` is decoded from CDR by [`JointState::decode`], a small
//! hand-written reader: the type is fixed (Header, string[], three float64[]) and the only
//! crates that decode CDR generically need the message's IDL at build time or a ROS
//! install. Joints are matched by name in every message, never by index (UR drivers publish
//! them alphabetically); a [`NameMap`] renames the log's names to the model's first.
//! Time is the message's `header.stamp` [s], as an f64: on stamps since the Unix epoch
//! (about 1.7·10⁹ s) that keeps about 0.24 µs, ample at 1 kHz.

use std::path::{Path, PathBuf};

use crate::error::LogError;
use crate::names::NameMap;
use crate::table::{Budget, Builder, InputKind, Row, Table};

const JOINT_STATE: &str = "sensor_msgs/msg/JointState";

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

/// A CDR reader over one message (OMG XCDR1 as ROS 2 writes it: a 4-byte encapsulation
/// header, then primitives aligned to their size counted from after it).
struct Cdr<'a> {
    b: &'a [u8],
    o: usize,
    le: bool,
}

impl<'a> Cdr<'a> {
    fn take(&mut self, n: usize, align: usize) -> Result<&'a [u8], String> {
        self.o += (align - self.o % align) % align;
        let s = self.b.get(self.o..self.o + n).ok_or("message ends early")?;
        self.o += n;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, String> {
        let a: [u8; 4] = self.take(4, 4)?.try_into().expect("4 bytes");
        Ok(if self.le {
            u32::from_le_bytes(a)
        } else {
            u32::from_be_bytes(a)
        })
    }
    /// A sequence length, checked against the bytes left before anything is allocated.
    fn len(&mut self, elem: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        if n.saturating_mul(elem) > self.b.len().saturating_sub(self.o) {
            return Err(format!("sequence of {n} longer than the message"));
        }
        Ok(n)
    }
    fn string(&mut self) -> Result<String, String> {
        let n = self.len(1)?;
        let s = self.take(n, 1)?;
        let s = s
            .strip_suffix(&[0])
            .ok_or("string without its terminating NUL")?;
        String::from_utf8(s.to_vec()).map_err(|_| "string not UTF-8".to_string())
    }
    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.len(8)?;
        let s = self.take(8 * n, 8)?;
        Ok(s.chunks_exact(8)
            .map(|c| {
                let a: [u8; 8] = c.try_into().expect("8 bytes");
                if self.le {
                    f64::from_le_bytes(a)
                } else {
                    f64::from_be_bytes(a)
                }
            })
            .collect())
    }
}

impl JointState {
    /// Decodes CDR `bytes`; on failure, the field being read and why.
    pub fn decode(bytes: &[u8]) -> Result<JointState, (&'static str, String)> {
        let le = match bytes.get(..2) {
            Some([0, 1]) => true,
            Some([0, 0]) => false,
            _ => return Err(("encapsulation", "not a CDR header".into())),
        };
        let mut c = Cdr {
            b: &bytes[4.min(bytes.len())..],
            o: 0,
            le,
        };
        let sec = c.u32().map_err(|e| ("header.stamp.sec", e))? as i32;
        let nsec = c.u32().map_err(|e| ("header.stamp.nanosec", e))?;
        c.string().map_err(|e| ("header.frame_id", e))?;
        let count = c.len(4).map_err(|e| ("name", e))?;
        let name = (0..count)
            .map(|_| c.string())
            .collect::<Result<_, _>>()
            .map_err(|e| ("name", e))?;
        Ok(JointState {
            stamp: sec as f64 + nsec as f64 * 1e-9,
            name,
            position: c.f64s().map_err(|e| ("position", e))?,
            velocity: c.f64s().map_err(|e| ("velocity", e))?,
            effort: c.f64s().map_err(|e| ("effort", e))?,
        })
    }
}

/// The `.db3` files of a bag: the file itself, or a folder's in name order.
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
        .filter(|p| p.extension().is_some_and(|x| x == "db3"))
        .collect();
    v.sort();
    if v.is_empty() {
        return Err(LogError::Empty {
            file: path.to_path_buf(),
        });
    }
    Ok(v)
}

/// Reads the joint states of the bag at `path` (a `.db3` file or a bag folder).
pub fn read_ros2(path: &Path, opts: &Ros2Options) -> Result<Table, LogError> {
    let mut reader: Option<Reader> = None;
    for file in bag_files(path)? {
        let con = open(&file)?;
        let topic = joint_topic(&file, &con, opts.topic.as_deref())?;
        let sql = |source| LogError::Sqlite {
            file: file.clone(),
            source,
        };
        let count: i64 = con
            .query_row(
                "SELECT count(*) FROM messages WHERE topic_id = ?1",
                [topic],
                |r| r.get(0),
            )
            .map_err(sql)?;
        if count as u64 > opts.budget.max_samples as u64 {
            return Err(LogError::Budget {
                file: file.clone(),
                at: format!("{count} messages"),
                limit: opts.budget.max_samples,
            });
        }
        let mut stmt = con
            .prepare("SELECT data FROM messages WHERE topic_id = ?1 ORDER BY timestamp, id")
            .map_err(sql)?;
        let mut rows = stmt.query([topic]).map_err(sql)?;
        let mut k = 0usize;
        while let Some(r) = rows.next().map_err(sql)? {
            k += 1;
            let data: Vec<u8> = r.get(0).map_err(sql)?;
            let at = format!("message {k}");
            let js = JointState::decode(&data).map_err(|(field, detail)| LogError::Cdr {
                file: file.clone(),
                at: at.clone(),
                field: field.into(),
                detail,
            })?;
            let rd = match reader.as_mut() {
                Some(rd) => rd,
                None => {
                    let rd = reader.insert(Reader::new(&file, opts, &js));
                    rd.b.reserve(count as usize);
                    rd
                }
            };
            rd.push(&file, &at, &js, opts)?;
        }
    }
    reader
        .ok_or_else(|| LogError::Empty {
            file: path.to_path_buf(),
        })?
        .b
        .finish()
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
) -> Result<i64, LogError> {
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
        [one] => Ok(one.0),
        _ => Err(LogError::NoJointStates {
            file: file.to_path_buf(),
            asked: match (asked, fit.len()) {
                (Some(a), _) => format!(" named `{a}`"),
                (None, 0) => String::new(),
                (None, _) => " chosen (several: name one)".into(),
            },
            found: topics
                .iter()
                .map(|(_, n, t)| format!("{n} ({t})"))
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

/// Matches each message's names to the table's joints and builds the table.
struct Reader {
    b: Builder,
    joints: Vec<String>,
    row: Row,
    qd: bool,
}

impl Reader {
    fn new(file: &Path, opts: &Ros2Options, first: &JointState) -> Reader {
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
        let b = Builder::new(
            file,
            "header.stamp",
            joints.clone(),
            qd,
            opts.effort,
            opts.budget,
        );
        Reader {
            b,
            joints,
            row: Row::sized(n, qd, opts.effort.is_some()),
            qd,
        }
    }

    fn push(
        &mut self,
        file: &Path,
        at: &str,
        js: &JointState,
        opts: &Ros2Options,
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
            ("effort", &js.effort, opts.effort.is_some()),
        ] {
            if need && v.len() != m {
                return Err(cdr(field, format!("{} values for {m} names", v.len())));
            }
        }
        let renamed: Vec<&str> = js.name.iter().map(|n| opts.names.apply(n)).collect();
        for (j, want) in self.joints.iter().enumerate() {
            let Some(i) = renamed.iter().position(|n| n == want) else {
                return Err(LogError::MissingJoint {
                    file: file.to_path_buf(),
                    at: at.into(),
                    joint: want.clone(),
                    found: renamed.join(", "),
                });
            };
            self.row.q[j] = js.position[i];
            if self.qd {
                self.row.qd[j] = js.velocity[i];
            }
            if opts.effort.is_some() {
                self.row.input[j] = js.effort[i];
            }
        }
        self.row.t = js.stamp;
        self.b.push(&|| at.to_string(), &self.row)
    }
}
