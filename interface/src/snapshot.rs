//! Binary snapshots of solver state, for checkpoints and for retrying a step.
//!
//! The only place that touches `bincode` (pinned to 2: it is unmaintained, RUSTSEC-2025-0141), so
//! it can be replaced by changing this one file. Snapshots carry a magic tag and a format version
//! so a file from another program or an older layout is refused with a clear message.

use serde::{Serialize, de::DeserializeOwned};

const MAGIC: &[u8; 4] = b"GLEB";
const FORMAT: u32 = 1;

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
    out.extend_from_slice(&body);
    out
}

/// Decode snapshot bytes produced by [`encode`] for the same type.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, SnapshotError> {
    if bytes.len() < 8 || &bytes[..4] != MAGIC {
        return Err(SnapshotError("not a gleb snapshot (no GLEB tag)".into()));
    }
    let format = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
    if format != FORMAT {
        return Err(SnapshotError(format!(
            "snapshot format {format}, this build reads format {FORMAT}"
        )));
    }
    let (value, used) = bincode::serde::decode_from_slice(&bytes[8..], config())
        .map_err(|e| SnapshotError(e.to_string()))?;
    if used != bytes.len() - 8 {
        return Err(SnapshotError(format!(
            "{} trailing bytes: the snapshot is of another type or layout",
            bytes.len() - 8 - used
        )));
    }
    Ok(value)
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
}
