//! The payload reader's cursor over postcard's encoding, the name checks
//! (UTF-8 without a table, no control characters, commas or quotes) and the
//! borrowed list of names.

use super::{ModelError, NAME_MAX, NameField};

/// The payload ended early or a varint, tag or length is out of range: the
/// cursor's one error, a unit so that passing it up costs no copies
/// (becomes [`ModelError::Malformed`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Malformed;

impl From<Malformed> for ModelError {
    fn from(_: Malformed) -> Self {
        Self::Malformed
    }
}

/// Reads the payload field by field, in postcard's encoding.
#[derive(Debug, Clone, Copy)]
pub(super) struct Cursor<'a> {
    pub(super) rest: &'a [u8],
}

impl<'a> Cursor<'a> {
    pub(super) fn take(&mut self, n: usize) -> Result<&'a [u8], Malformed> {
        if n > self.rest.len() {
            return Err(Malformed);
        }
        let (head, tail) = self.rest.split_at(n);
        self.rest = tail;
        Ok(head)
    }

    pub(super) fn u8(&mut self) -> Result<u8, Malformed> {
        let (&b, tail) = self.rest.split_first().ok_or(Malformed)?;
        self.rest = tail;
        Ok(b)
    }

    pub(super) fn f32(&mut self) -> Result<f32, Malformed> {
        let (b, tail) = self.rest.split_first_chunk::<4>().ok_or(Malformed)?;
        self.rest = tail;
        Ok(f32::from_le_bytes(*b))
    }

    /// An unsigned LEB128 varint of at most `max_bits` bits (postcard
    /// refuses values beyond the type, and so does this). The group that
    /// starts fewer than 7 bits below `max_bits` is the last one possible:
    /// it may neither continue nor carry bits beyond `max_bits`.
    pub(super) fn varint(&mut self, max_bits: u32) -> Result<u64, Malformed> {
        let mut v = 0u64;
        let mut shift = 0u32;
        loop {
            let b = self.u8()?;
            let room = max_bits.saturating_sub(shift);
            if room < 7 && u32::from(b) >> room != 0 {
                return Err(Malformed);
            }
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Ok(v);
            }
            shift += 7;
        }
    }

    /// A signed integer in postcard's zigzag varint encoding (`i64`).
    pub(super) fn zigzag(&mut self) -> Result<i64, Malformed> {
        let v = self.varint(64)?;
        Ok(((v >> 1) as i64) ^ -((v & 1) as i64))
    }

    pub(super) fn u32(&mut self) -> Result<u32, Malformed> {
        u32::try_from(self.varint(32)?).map_err(|_| Malformed)
    }

    pub(super) fn len(&mut self) -> Result<usize, Malformed> {
        usize::try_from(self.varint(32)?).map_err(|_| Malformed)
    }

    pub(super) fn option_tag(&mut self) -> Result<bool, Malformed> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(Malformed),
        }
    }

    pub(super) fn bytes(&mut self) -> Result<&'a [u8], Malformed> {
        let n = self.len()?;
        self.take(n)
    }

    pub(super) fn name(&mut self, field: NameField, index: usize) -> Result<&'a str, ModelError> {
        let b = self.bytes()?;
        check_name(b, field, index)
    }
}

/// A valid name of `field` from its bytes (see [`NAME_MAX`]).
pub(super) fn check_name(b: &[u8], field: NameField, index: usize) -> Result<&str, ModelError> {
    if b.is_empty() || b.len() > NAME_MAX {
        return Err(ModelError::NameLength {
            field,
            index,
            len: b.len(),
        });
    }
    let s = utf8(b).ok_or(ModelError::NameNotUtf8 { field, index })?;
    // ASCII control characters, comma and double quote are single bytes
    // that occur in no other character's UTF-8 encoding.
    if b.iter()
        .any(|&c| c < 0x20 || c == 0x7f || c == b',' || c == b'"')
    {
        return Err(ModelError::NameCharacter { field, index });
    }
    Ok(s)
}

/// `b` as a `str` if it is valid UTF-8: the same answer as
/// `core::str::from_utf8` (the tests compare the two on every sequence of up
/// to three bytes and on every four-byte lead), in about a fifth of its code
/// on the chip and without its 256-byte table.
pub(super) fn utf8(b: &[u8]) -> Option<&str> {
    let mut i = 0;
    while let Some(&lead) = b.get(i) {
        i += 1;
        if lead < 0x80 {
            continue;
        }
        // Decode one scalar value, then reject what is not one: a stray
        // continuation byte or a lead above 0xF4, an overlong form, a
        // surrogate, a value above U+10FFFF.
        let n = 1 + usize::from(lead >= 0xe0) + usize::from(lead >= 0xf0);
        let mut cp = u32::from(lead & (0x3f >> n));
        for _ in 0..n {
            let c = *b.get(i)?;
            if c & 0xc0 != 0x80 {
                return None;
            }
            cp = (cp << 6) | u32::from(c & 0x3f);
            i += 1;
        }
        let min = match n {
            1 => 0x80,
            2 => 0x800,
            _ => 0x1_0000,
        };
        if !(0xc0..=0xf4).contains(&lead)
            || cp < min
            || cp > 0x10_ffff
            || (0xd800..0xe000).contains(&cp)
        {
            return None;
        }
    }
    // SAFETY: the loop accepted only well-formed UTF-8 encodings of scalar
    // values (Unicode Table 3-7), so the whole slice is valid UTF-8.
    Some(unsafe { core::str::from_utf8_unchecked(b) })
}

/// A list of names borrowed from the file (checked at load).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Names<'a> {
    pub(super) bytes: &'a [u8],
    pub(super) count: usize,
}

impl<'a> Names<'a> {
    pub(super) const NONE: Self = Self {
        bytes: &[],
        count: 0,
    };

    /// Number of names (0 when the file has none).
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether the file has no names here.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The names in order.
    pub fn iter(&self) -> impl Iterator<Item = &'a str> + 'a {
        let mut c = Cursor { rest: self.bytes };
        (0..self.count)
            .map_while(move |_| c.bytes().ok().and_then(|b| core::str::from_utf8(b).ok()))
    }

    /// Name `i`, if there is one.
    pub fn get(&self, i: usize) -> Option<&'a str> {
        self.iter().nth(i)
    }

    /// The index of the name equal to `name`.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.iter().position(|n| n == name)
    }
}

/// Reads `count` names of `field` and returns them as a borrowed list.
pub(super) fn read_names<'a>(
    c: &mut Cursor<'a>,
    field: NameField,
    expected: usize,
) -> Result<Names<'a>, ModelError> {
    let count = c.len()?;
    if count != 0 && count != expected {
        return Err(ModelError::NameCount {
            field,
            found: count,
            expected,
        });
    }
    let start = c.rest;
    for i in 0..count {
        c.name(field, i)?;
    }
    let used = start.len() - c.rest.len();
    Ok(Names {
        bytes: start.get(..used).unwrap_or(&[]),
        count,
    })
}

#[cfg(test)]
mod tests {
    use super::utf8;

    fn agree(b: &[u8]) {
        assert_eq!(
            utf8(b),
            core::str::from_utf8(b).ok(),
            "UTF-8 verdicts differ on {b:02x?}"
        );
    }

    #[test]
    fn utf8_agrees_with_core_on_every_short_sequence() {
        for a in 0..=255u8 {
            agree(&[a]);
            for b in 0..=255u8 {
                agree(&[a, b]);
                for c in 0..=255u8 {
                    agree(&[a, b, c]);
                }
            }
        }
    }

    #[test]
    fn utf8_agrees_with_core_on_four_byte_sequences() {
        // Every lead and second byte, with the third and fourth bytes at the
        // edges of and just outside the continuation range.
        let edges = [0x00, 0x7f, 0x80, 0x8f, 0x90, 0x9f, 0xa0, 0xbf, 0xc0, 0xff];
        for a in 0..=255u8 {
            for b in 0..=255u8 {
                for &c in &edges {
                    for &d in &edges {
                        agree(&[a, b, c, d]);
                        agree(&[b'x', a, b, c, d, b'y']);
                    }
                }
            }
        }
    }
}
