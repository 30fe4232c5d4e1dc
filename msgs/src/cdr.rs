//! CDR encoding with the 4-byte encapsulation header, as ROS 2 (and RustDDS / ros2-client) puts
//! messages on the wire.
//!
//! The header is `00 01 00 00` (CDR, little endian) or `00 00 00 00` (CDR, big endian); the last
//! two bytes are options and are ignored on input. Alignment of the payload is relative to the
//! end of the header, as in ROS 2.
//!
//! Decoding never panics and never allocates more than the input can hold: every length prefix
//! (strings, byte blocks) is checked against the remaining input before anything is allocated,
//! and sequences grow element by element, so a length of 4 × 10⁹ in a 20-byte input is an
//! [`MsgError::Decode`] (end of input), not an out-of-memory abort. Bytes after the message
//! (e.g. the 0–3 bytes of padding some middlewares append) are ignored, as RustDDS does.

use byteorder::{BigEndian, LittleEndian};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Encapsulation header of plain CDR, little endian.
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// Encapsulation header of plain CDR, big endian.
pub const CDR_BE: [u8; 4] = [0x00, 0x00, 0x00, 0x00];

/// Errors of CDR encoding and decoding.
#[derive(Debug, thiserror::Error)]
pub enum MsgError {
    /// The input is shorter than the 4-byte encapsulation header.
    #[error("CDR input of {0} bytes is shorter than the 4-byte encapsulation header")]
    TooShort(usize),
    /// The encapsulation header is not plain CDR (`00 00` or `00 01`).
    #[error("unsupported CDR encapsulation {0:02x} {1:02x} (expected 00 00 or 00 01)")]
    Encapsulation(u8, u8),
    /// The payload could not be decoded (truncated, bad bool, bad UTF-8, ...).
    #[error("CDR decode error: {0}")]
    Decode(cdr_encoding::Error),
    /// The value could not be encoded (only for serde types CDR cannot express, such as
    /// sequences of unknown length; never for the types of this crate).
    #[error("CDR encode error: {0}")]
    Encode(cdr_encoding::Error),
}

/// Encodes `value` as little-endian CDR with the encapsulation header.
///
/// # Errors
/// [`MsgError::Encode`] if the value's `Serialize` impl does something CDR cannot express
/// (never for the types of this crate).
pub fn try_to_cdr<T: Serialize>(value: &T) -> Result<Vec<u8>, MsgError> {
    let mut out = Vec::with_capacity(4 + 2 * std::mem::size_of_val(value));
    out.extend_from_slice(&CDR_LE);
    // The serializer aligns relative to the bytes *it* wrote, i.e. to the payload start.
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut out, value).map_err(MsgError::Encode)?;
    Ok(out)
}

/// Encodes `value` as little-endian CDR with the encapsulation header (`00 01 00 00`).
///
/// # Panics
/// If the value's `Serialize` impl does something CDR cannot express (a sequence of unknown
/// length); never for the types of this crate. Use [`try_to_cdr`] for arbitrary types.
pub fn to_cdr<T: Serialize>(value: &T) -> Vec<u8> {
    match try_to_cdr(value) {
        Ok(bytes) => bytes,
        Err(e) => panic!("to_cdr: {e}"),
    }
}

/// Decodes a CDR message with its encapsulation header (little or big endian).
///
/// # Errors
/// [`MsgError::TooShort`] / [`MsgError::Encapsulation`] for a bad header, [`MsgError::Decode`]
/// for a truncated or malformed payload.
pub fn from_cdr<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, MsgError> {
    let (header, payload) = match bytes.split_first_chunk::<4>() {
        Some(split) => split,
        None => return Err(MsgError::TooShort(bytes.len())),
    };
    let result = match (header[0], header[1]) {
        (0x00, 0x01) => cdr_encoding::from_bytes::<T, LittleEndian>(payload),
        (0x00, 0x00) => cdr_encoding::from_bytes::<T, BigEndian>(payload),
        (a, b) => return Err(MsgError::Encapsulation(a, b)),
    };
    result
        .map(|(value, _consumed)| value)
        .map_err(MsgError::Decode)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_and_errors() {
        let bytes = to_cdr(&(7u32, -1i16));
        assert_eq!(bytes, [0, 1, 0, 0, 7, 0, 0, 0, 0xff, 0xff]);
        assert_eq!(from_cdr::<(u32, i16)>(&bytes).ok(), Some((7, -1)));
        assert_eq!(
            from_cdr::<(u32, i16)>(&[0, 0, 0, 0, 0, 0, 0, 7, 0xff, 0xfe]).ok(),
            Some((7, -2))
        );
        assert!(matches!(
            from_cdr::<u32>(&[0, 1, 0]),
            Err(MsgError::TooShort(3))
        ));
        assert!(matches!(
            from_cdr::<u32>(&[0, 2, 0, 0, 1, 0, 0, 0]),
            Err(MsgError::Encapsulation(0, 2))
        ));
        assert!(matches!(
            from_cdr::<u32>(&[0, 1, 0, 0, 1, 0]),
            Err(MsgError::Decode(_))
        ));
    }

    #[test]
    fn huge_lengths_are_errors_not_allocations() {
        // A string, a byte block and a sequence claiming 4e9 elements in a 12-byte input.
        let huge = [0, 1, 0, 0, 0x00, 0x28, 0x6b, 0xee, 1, 2, 3, 4];
        assert!(from_cdr::<String>(&huge).is_err());
        assert!(from_cdr::<serde_bytes::ByteBuf>(&huge).is_err());
        assert!(from_cdr::<Vec<u8>>(&huge).is_err());
        assert!(from_cdr::<Vec<String>>(&huge).is_err());
        assert!(from_cdr::<Vec<f64>>(&huge).is_err());
    }
}
