//! A reader of CDR bytes (OMG XCDR1, as ROS 2 writes a message): a 4-byte encapsulation
//! header, then each primitive aligned to its size (at most 8) counted from after that header.
//! Hand-written because the few operations needed (primitives, strings, sequences, skipping)
//! are simpler than the generic CDR crates, which want the message's IDL at build time.

/// A cursor over one message's CDR body.
pub(crate) struct Cdr<'a> {
    b: &'a [u8],
    o: usize,
    le: bool,
}

impl<'a> Cdr<'a> {
    /// The body after the encapsulation header (CDR_LE `00 01` or CDR_BE `00 00`).
    pub(crate) fn new(bytes: &'a [u8]) -> Result<Cdr<'a>, String> {
        let le = match bytes.get(..2) {
            Some([0, 1]) => true,
            Some([0, 0]) => false,
            _ => return Err("not a CDR header".into()),
        };
        Ok(Cdr {
            b: &bytes[4.min(bytes.len())..],
            o: 0,
            le,
        })
    }

    /// Bytes left after the cursor.
    pub(crate) fn left(&self) -> usize {
        self.b.len().saturating_sub(self.o)
    }

    /// `n` bytes aligned to `align`. Nothing is aligned for `n == 0`: an empty sequence has no
    /// padding before its (absent) first element, as Fast-CDR and rosbags write it.
    pub(crate) fn take(&mut self, n: usize, align: usize) -> Result<&'a [u8], String> {
        if n == 0 {
            return Ok(&[]);
        }
        let start = self.o + (align - self.o % align) % align;
        let s = start
            .checked_add(n)
            .and_then(|end| self.b.get(start..end))
            .ok_or("message ends early")?;
        self.o = start + n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut a: [u8; N] = self.take(N, N)?.try_into().expect("N bytes");
        if !self.le {
            a.reverse();
        }
        Ok(a)
    }

    /// A uint32.
    pub(crate) fn u32(&mut self) -> Result<u32, String> {
        self.array::<4>().map(u32::from_le_bytes)
    }

    /// An int32.
    pub(crate) fn i32(&mut self) -> Result<i32, String> {
        self.array::<4>().map(i32::from_le_bytes)
    }

    /// A sequence length, checked against the bytes left (`elem` bytes per element at least)
    /// before anything is allocated.
    pub(crate) fn len(&mut self, elem: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        if n.saturating_mul(elem.max(1)) > self.left() {
            return Err(format!("sequence of {n} longer than the message"));
        }
        Ok(n)
    }

    /// A string: its length with the terminating NUL, the bytes, the NUL.
    pub(crate) fn string(&mut self) -> Result<String, String> {
        let n = self.len(1)?;
        let s = self.take(n, 1)?;
        let s = s
            .strip_suffix(&[0])
            .ok_or("string without its terminating NUL")?;
        String::from_utf8(s.to_vec()).map_err(|_| "string not UTF-8".to_string())
    }

    /// A sequence of strings.
    pub(crate) fn strings(&mut self) -> Result<Vec<String>, String> {
        // Each string is at least its 4-byte length and its NUL.
        let n = self.len(5)?;
        (0..n).map(|_| self.string()).collect()
    }

    /// A sequence of float64.
    pub(crate) fn f64s(&mut self) -> Result<Vec<f64>, String> {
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
