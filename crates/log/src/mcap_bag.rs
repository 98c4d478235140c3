//! ROS 2 bags in MCAP storage, read as a stream with the `mcap` crate's sans-io reader: one
//! record at a time, so that only the current chunk and the table are held, never the file.
//!
//! Schemas and channels are collected as they come (rosbag2 and rosbags write them before
//! the first message of their channel); messages of the chosen JointState channel are decoded
//! by the channel's schema text ([`crate::ros2::Decoder`]); messages of other channels are
//! passed over. The file must reach its end magic: a bag cut short (a recording that
//! crashed) is [`LogError::Truncated`], naming the byte and the last message read.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::error::LogError;
use crate::ros2::{Decoder, JOINT_STATE, JointState, Reader, Ros2Options, no_joint_states, push};

/// Largest record or decompressed chunk read: a record cannot outgrow its file by more than
/// zstd's ratios allow, and a corrupted length must not become a huge allocation.
fn record_limit(file_len: u64) -> usize {
    let cap = 1u64 << 30;
    file_len
        .saturating_mul(64)
        .saturating_add(16 << 20)
        .min(cap) as usize
}

/// A channel as its Channel record and its schema name it.
struct Chan {
    topic: String,
    schema: String,
    encoding: String,
    schema_id: u16,
}

/// The state of one file's read: what it has declared, what was chosen, how far it got.
struct Scan {
    file: PathBuf,
    topic: Option<String>,
    schemas: HashMap<u16, (String, String, Vec<u8>)>,
    chans: Vec<(u16, Chan)>,
    chosen: Option<(u16, Decoder)>,
    /// Messages of the chosen channel read.
    k: usize,
    past_data_end: bool,
}

/// Reads one MCAP file into `reader`.
pub(crate) fn read_file(
    file: &Path,
    opts: &Ros2Options,
    reader: &mut Option<Reader>,
) -> Result<(), LogError> {
    let mut cur = McapCursor::open(file, opts)?;
    while let Some((at, js)) = cur.next()? {
        push(reader, file, &at, &js, opts, 0)?;
    }
    Ok(())
}

/// Reads MCAP bytes from `src` (`len` bytes long, for the record-size bound) into `reader`;
/// `file` names the source in errors.
pub(crate) fn read_from<R: Read>(
    file: &Path,
    src: R,
    len: u64,
    opts: &Ros2Options,
    reader: &mut Option<Reader>,
) -> Result<(), LogError> {
    let mut cur = McapCursor::new(file, src, len, opts);
    while let Some((at, js)) = cur.next()? {
        push(reader, file, &at, &js, opts, 0)?;
    }
    Ok(())
}

/// The JointState messages of one MCAP file, decoded one at a time as the sans-io reader
/// meets them: only the current record (or decompressed chunk) is held.
pub(crate) struct McapCursor<R> {
    src: R,
    lin: LinearReader,
    scan: Scan,
    fed: u64,
}

impl McapCursor<std::io::BufReader<std::fs::File>> {
    pub(crate) fn open(file: &Path, opts: &Ros2Options) -> Result<Self, LogError> {
        let io = |source| LogError::Io {
            file: file.to_path_buf(),
            source,
        };
        let f = std::fs::File::open(file).map_err(io)?;
        let len = f.metadata().map_err(io)?.len();
        Ok(McapCursor::new(file, std::io::BufReader::new(f), len, opts))
    }
}

impl<R: Read> McapCursor<R> {
    pub(crate) fn new(file: &Path, src: R, len: u64, opts: &Ros2Options) -> Self {
        let lin = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_validate_chunk_crcs(true)
                .with_record_length_limit(record_limit(len)),
        );
        let scan = Scan {
            file: file.to_path_buf(),
            topic: opts.topic.clone(),
            schemas: HashMap::new(),
            chans: Vec::new(),
            chosen: None,
            k: 0,
            past_data_end: false,
        };
        McapCursor {
            src,
            lin,
            scan,
            fed: 0,
        }
    }

    /// The next message of the chosen channel, decoded, with where it was read; `None` at the
    /// end of the file (a file without the JointState topic asked for is refused there).
    pub(crate) fn next(&mut self) -> Result<Option<(String, JointState)>, LogError> {
        while let Some(event) = self.lin.next_event() {
            let scan = &mut self.scan;
            match event.map_err(|e| scan.mcap_error(e, self.fed))? {
                LinearReadEvent::ReadRequest(need) => {
                    let n =
                        self.src
                            .read(self.lin.insert(need))
                            .map_err(|source| LogError::Io {
                                file: scan.file.clone(),
                                source,
                            })?;
                    self.fed += n as u64;
                    self.lin.notify_read(n);
                }
                LinearReadEvent::Record { data, opcode } => {
                    let record = mcap::parse_record(opcode, data)
                        .map_err(|e| scan.mcap_error(e, self.fed))?;
                    if let Some(m) = scan.record(record)? {
                        return Ok(Some(m));
                    }
                }
            }
        }
        if self.scan.chosen.is_none() {
            let topics = self
                .scan
                .chans
                .iter()
                .map(|(_, c)| (c.topic.as_str(), c.schema.as_str()));
            return Err(no_joint_states(
                &self.scan.file,
                self.scan.topic.as_deref(),
                0,
                topics,
            ));
        }
        Ok(None)
    }
}

impl Scan {
    fn at(&self) -> String {
        match self.k {
            0 => "before the first message".into(),
            k => format!("after message {k}"),
        }
    }

    /// The mcap crate's error as the crate's: a file ending inside a record is `Truncated`.
    fn mcap_error(&self, source: mcap::McapError, fed: u64) -> LogError {
        match source {
            mcap::McapError::UnexpectedEof => LogError::Truncated {
                file: self.file.clone(),
                at: self.at(),
                detail: format!(
                    "the MCAP file ends inside a record at byte {fed}, before its end magic"
                ),
            },
            source => LogError::Mcap {
                file: self.file.clone(),
                at: self.at(),
                source,
            },
        }
    }

    /// One record: a message of the chosen channel is decoded and returned.
    fn record(&mut self, record: Record<'_>) -> Result<Option<(String, JointState)>, LogError> {
        match record {
            Record::Message { .. } if self.past_data_end => {
                return Err(LogError::Shape {
                    file: self.file.clone(),
                    detail: format!("{}: a message after the data end record", self.at()),
                });
            }
            // The summary repeats schemas and channels: already known.
            _ if self.past_data_end => {}
            Record::DataEnd(_) => self.past_data_end = true,
            Record::Schema { header, data } => {
                self.schemas
                    .insert(header.id, (header.name, header.encoding, data.into_owned()));
            }
            Record::Channel(c) => {
                let schema = match self.schemas.get(&c.schema_id) {
                    Some((name, _, _)) => name.clone(),
                    None => "no schema".into(),
                };
                self.chans.retain(|(id, _)| *id != c.id);
                self.chans.push((
                    c.id,
                    Chan {
                        topic: c.topic,
                        schema,
                        encoding: c.message_encoding,
                        schema_id: c.schema_id,
                    },
                ));
            }
            Record::Message { header, data } => return self.message(header.channel_id, &data),
            _ => {}
        }
        Ok(None)
    }

    /// Whether channel `id` is the JointState topic asked for (the first one met when none was
    /// named; meeting a second is an error, as in a sqlite bag with two).
    fn choose(&mut self, id: u16) -> Result<bool, LogError> {
        let Some((_, c)) = self.chans.iter().find(|(i, _)| *i == id) else {
            return Err(LogError::Mcap {
                file: self.file.clone(),
                at: self.at(),
                source: mcap::McapError::UnknownChannel(0, id),
            });
        };
        let asked = self.topic.as_deref();
        if c.schema != JOINT_STATE || asked.is_some_and(|a| a != c.topic) {
            return Ok(false);
        }
        match &self.chosen {
            Some((chosen, _)) if *chosen == id => return Ok(true),
            Some(_) => {
                let topics = self
                    .chans
                    .iter()
                    .map(|(_, c)| (c.topic.as_str(), c.schema.as_str()));
                return Err(no_joint_states(&self.file, None, 2, topics));
            }
            None => {}
        }
        if c.encoding != "cdr" {
            return Err(LogError::Schema {
                file: self.file.clone(),
                topic: c.topic.clone(),
                detail: format!("message encoding `{}` is not read (cdr is)", c.encoding),
            });
        }
        let schema = self
            .schemas
            .get(&c.schema_id)
            .map(|(_, enc, text)| (enc.as_str(), String::from_utf8_lossy(text).into_owned()));
        let decoder = Decoder::new(
            &self.file,
            &c.topic,
            schema.as_ref().map(|(e, t)| (*e, t.as_str())),
        )?;
        self.chosen = Some((id, decoder));
        Ok(true)
    }

    fn message(&mut self, id: u16, data: &[u8]) -> Result<Option<(String, JointState)>, LogError> {
        if !self.choose(id)? {
            return Ok(None);
        }
        self.k += 1;
        let at = format!("message {}", self.k);
        let (_, decoder) = self.chosen.as_ref().expect("chosen");
        let js = decoder.decode(&self.file, &at, data)?;
        Ok(Some((at, js)))
    }
}
