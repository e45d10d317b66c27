//! Binary snapshots of solver state, for checkpoints and for retrying a step.
//!
//! The only place that touches `bincode` (pinned to 2: it is unmaintained, RUSTSEC-2025-0141), so
//! it can be replaced by changing this one file. Snapshots carry a magic tag, a format version,
//! the body's length and its checksum, all checked before the body is decoded: a file from
//! another program or an older layout, a truncated file and a corrupted one are refused with a
//! clear message, never half restored.

use serde::{Serialize, de::DeserializeOwned};

const MAGIC: &[u8; 4] = b"GLEB";
/// 2: the header holds the body's length and checksum (1 had neither). 3: the DEM's pair list
/// transposes only the pairs that cross a span (2 held the whole list's transpose, which a
/// format-3 build would misread as crossings).
const FORMAT: u32 = 3;
/// Magic, format, body length, checksum.
const HEADER_LEN: usize = 24;

/// FNV-1a (64 bit) of `bytes`: a checksum against truncation and corruption, not against
/// forgery (a run's files are its user's; see `docs/protocol.md`, section 10).
pub fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A snapshot that could not be decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotError(pub String);

impl std::fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "bad snapshot: {}", self.0)
    }
}

impl std::error::Error for SnapshotError {}

fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_little_endian()
        .with_fixed_int_encoding()
}

/// Encode `value` as snapshot bytes.
pub fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    // Serializing plain data into a Vec cannot fail; a failure is a bug in a Serialize impl.
    let body = bincode::serde::encode_to_vec(value, config())
        .expect("snapshot serialization of plain data cannot fail");
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&checksum(&body).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

/// Decode snapshot bytes produced by [`encode`] for the same type.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, SnapshotError> {
    let body = verify(bytes)?;
    let (value, used) = bincode::serde::decode_from_slice(body, config())
        .map_err(|e| SnapshotError(format!("{e}: the snapshot is of another type or layout")))?;
    if used != body.len() {
        return Err(SnapshotError(format!(
            "{} trailing bytes: the snapshot is of another type or layout",
            body.len() - used
        )));
    }
    Ok(value)
}

/// Check the header of snapshot bytes (tag, format, length, checksum) and return the body.
pub fn verify(bytes: &[u8]) -> Result<&[u8], SnapshotError> {
    if bytes.len() < 4 || &bytes[..4] != MAGIC {
        return Err(SnapshotError("not a gleb snapshot (no GLEB tag)".into()));
    }
    if bytes.len() < 8 {
        return Err(SnapshotError(format!(
            "truncated: {} bytes, the header alone is {HEADER_LEN}",
            bytes.len()
        )));
    }
    let word = |at: usize, n: usize| {
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(&bytes[at..at + n]);
        u64::from_le_bytes(b)
    };
    let format = word(4, 4);
    if format != u64::from(FORMAT) {
        return Err(SnapshotError(format!(
            "snapshot format {format}, this build reads format {FORMAT}"
        )));
    }
    if bytes.len() < HEADER_LEN {
        return Err(SnapshotError(format!(
            "truncated: {} bytes, the header alone is {HEADER_LEN}",
            bytes.len()
        )));
    }
    let (announced, sum) = (word(8, 8), word(16, 8));
    let body = &bytes[HEADER_LEN..];
    if announced != body.len() as u64 {
        return Err(SnapshotError(format!(
            "truncated or extended: the header announces {announced} bytes of state, the file \
             holds {}",
            body.len()
        )));
    }
    let found = checksum(body);
    if found != sum {
        return Err(SnapshotError(format!(
            "corrupted: checksum {found:016x}, the header says {sum:016x}"
        )));
    }
    Ok(body)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_bit_identical() {
        let v = (
            vec![0.1_f64, -0.0, f64::MIN_POSITIVE, 1e300],
            7_u64,
            String::from("x"),
        );
        let b = encode(&v);
        let w: (Vec<f64>, u64, String) = decode(&b).unwrap();
        assert_eq!(
            v.0.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            w.0.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(encode(&w), b);
    }

    #[test]
    fn foreign_bytes_are_refused() {
        assert!(decode::<u64>(b"hello world").is_err());
        let b = encode(&(1_u64, 2_u64));
        assert!(decode::<u64>(&b).is_err(), "trailing bytes must be refused");
    }

    #[test]
    fn truncated_corrupted_and_old_snapshots_are_refused_before_decoding() {
        let b = encode(&vec![1.0_f64; 16]);
        let refuse = |bytes: &[u8], why: &str| {
            let e = decode::<Vec<f64>>(bytes).unwrap_err().to_string();
            assert!(e.contains(why), "{why}: {e}");
        };
        refuse(&b[..b.len() - 1], "truncated or extended");
        refuse(&b[..20], "truncated: 20 bytes");
        refuse(&b[..6], "truncated: 6 bytes");
        let mut flipped = b.clone();
        flipped[40] ^= 1;
        refuse(&flipped, "corrupted: checksum");
        let mut old = b.clone();
        old[4] = 1;
        refuse(&old, "snapshot format 1, this build reads format 3");
        refuse(b"GLE", "no GLEB tag");
    }
}
