//! A CDR writer (XCDR1 little-endian, as ROS 2 writes a message) for the tests' minted bags:
//! each primitive aligned to its size from after the 4-byte encapsulation header; an empty
//! sequence has no padding after its length.

#[derive(Default)]
pub struct Enc {
    b: Vec<u8>,
}

impl Enc {
    fn pad(&mut self, a: usize) {
        while !self.b.len().is_multiple_of(a) {
            self.b.push(0);
        }
    }
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.b.push(v);
        self
    }
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.pad(4);
        self.b.extend(v.to_le_bytes());
        self
    }
    pub fn string(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1);
        self.b.extend(s.as_bytes());
        self.b.push(0);
        self
    }
    pub fn strings(&mut self, v: &[&str]) -> &mut Self {
        self.u32(v.len() as u32);
        for s in v {
            self.string(s);
        }
        self
    }
    pub fn f64s(&mut self, v: &[f64]) -> &mut Self {
        self.u32(v.len() as u32);
        if !v.is_empty() {
            self.pad(8);
        }
        for x in v {
            self.b.extend(x.to_le_bytes());
        }
        self
    }
    pub fn bytes(&self) -> Vec<u8> {
        let mut out = vec![0, 1, 0, 0];
        out.extend(&self.b);
        out
    }
}

/// The standard JointState definition as rosbag2 and rosbags write it in a bag.
pub const JOINT_STATE_MSG: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\n\
float64[] velocity\nfloat64[] effort\n\
================================================================================\n\
MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
================================================================================\n\
MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

/// A standard JointState: stamp, frame "base", names, q, q̇ = q, no effort.
pub fn joint_state(sec: u32, nsec: u32, names: &[&str], q: &[f64]) -> Vec<u8> {
    Enc::default()
        .u32(sec)
        .u32(nsec)
        .string("base")
        .strings(names)
        .f64s(q)
        .f64s(q)
        .f64s(&[])
        .bytes()
}

/// An MCAP file (uncompressed chunks) of `(topic, type, schema text, messages)` channels, the
/// messages written in turn, written by the mcap crate's writer.
pub fn mcap_of(channels: &[(&str, &str, &str, Vec<Vec<u8>>)]) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .create(std::io::Cursor::new(Vec::new()))
        .unwrap();
    let mut seq = 0;
    for (topic, ty, text, msgs) in channels {
        let s = w.add_schema(ty, "ros2msg", text.as_bytes()).unwrap();
        let c = w.add_channel(s, topic, "cdr", &Default::default()).unwrap();
        for m in msgs {
            seq += 1;
            let h = mcap::records::MessageHeader {
                channel_id: c,
                sequence: seq,
                log_time: seq as u64,
                publish_time: seq as u64,
            };
            w.write_to_known_channel(&h, m).unwrap();
        }
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}
