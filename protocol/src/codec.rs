//! The one place where bincode is used: encoding and decoding of the handshake. bincode is
//! pinned to 2.0.1 (3.0.0 is a tombstone release that does not compile) with the `standard`
//! configuration (little-endian, variable-length integers); a golden-bytes test pins the
//! encoding so that a dependency update cannot change the wire format silently.

use crate::Handshake;

/// A failure to encode or decode the handshake.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CodecError {
    /// bincode could not encode the handshake.
    #[error("cannot encode the handshake: {0}")]
    Encode(String),
    /// The bytes are not a handshake of this protocol version (truncated, wrong layout).
    #[error("cannot decode the handshake: {0}")]
    Decode(String),
    /// A handshake decoded but bytes were left over (the peer wrote a different layout).
    #[error("{0} trailing bytes after the handshake")]
    Trailing(usize),
}

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

/// Encodes the handshake with bincode's `standard` configuration (see `docs/PROTOCOL.md`).
pub fn encode_handshake(h: &Handshake) -> Result<Vec<u8>, CodecError> {
    bincode::serde::encode_to_vec(h, config()).map_err(|e| CodecError::Encode(e.to_string()))
}

/// Decodes a handshake; every byte must be used.
pub fn decode_handshake(bytes: &[u8]) -> Result<Handshake, CodecError> {
    let (h, used): (Handshake, usize) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| CodecError::Decode(e.to_string()))?;
    if used != bytes.len() {
        return Err(CodecError::Trailing(bytes.len() - used));
    }
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{GeometryKind, SymmetryPlane, WettedSurface, PROTOCOL_VERSION};

    fn sample() -> Handshake {
        Handshake {
            protocol_version: PROTOCOL_VERSION,
            capabilities: vec!["added-mass".into()],
            surface: WettedSurface {
                geometry: GeometryKind::Axisymmetric,
                symmetry_planes: vec![SymmetryPlane::Z],
                node_coordinates_m: vec![0.0, 1.0, 0.5, -0.25],
                segments: vec![0, 1],
                triangles: vec![],
                quads: vec![],
                structure_node: vec![3, 300],
            },
        }
    }

    #[test]
    fn golden_bytes() {
        let bytes = encode_handshake(&sample()).unwrap();
        // protocol_version 1; capabilities: 1 string of 10 bytes
        let mut golden = vec![1u8, 1, 10];
        golden.extend_from_slice(b"added-mass");
        // geometry variant 0; symmetry planes: 1 entry, variant 2 (Z); 4 coordinates
        golden.extend_from_slice(&[0, 1, 2, 4]);
        for v in [0.0f64, 1.0, 0.5, -0.25] {
            golden.extend_from_slice(&v.to_le_bytes());
        }
        // segments [0, 1]; no triangles; no quads
        golden.extend_from_slice(&[2, 0, 1, 0, 0]);
        // varint: 2 entries, 3, 300 = 0xfb 0x2c 0x01 (251 marks a u16 follows)
        golden.extend_from_slice(&[2, 3, 251, 0x2c, 0x01]);
        assert_eq!(bytes, golden);
        assert_eq!(decode_handshake(&bytes).unwrap(), sample());
    }

    #[test]
    fn trailing_and_truncated_bytes_are_errors() {
        let mut bytes = encode_handshake(&sample()).unwrap();
        bytes.push(0);
        assert!(matches!(
            decode_handshake(&bytes),
            Err(CodecError::Trailing(1))
        ));
        bytes.truncate(5);
        assert!(decode_handshake(&bytes).is_err());
    }
}
