//! MAVLink framing on byte buffers: one message to one frame, and a buffer of bytes
//! (a datagram, or what a stream delivered so far) to the frames it holds.
//!
//! Owns the byte layout only, through the mavlink crate's raw frame types and CRCs.
//! Must not: open sockets, keep peer state or interpret what a message means.

use mavlink::dialects::common::MavMessage;
use mavlink::error::ParserError;
use mavlink::{
    consts, MAVLinkV1MessageRaw, MAVLinkV2MessageRaw, MavHeader, MavlinkVersion, Message,
};

use crate::wire::protocol::Peer;

/// One decoded frame: who sent it, in which MAVLink version, and the message.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Sender system and component from the frame header.
    pub from: Peer,
    /// The framing the sender used (a v1 peer must be answered in v1).
    pub version: MavlinkVersion,
    /// Packet sequence number from the header.
    pub sequence: u8,
    /// The parsed message.
    pub msg: MavMessage,
}

/// Why some bytes are not a frame we can use.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// A byte where a frame must start (0xFD for MAVLink 2, 0xFE for MAVLink 1).
    #[error(
        "byte {byte:#04x} at offset {offset} is not a MAVLink start marker (expected 0xfd or 0xfe)"
    )]
    NoMarker { offset: usize, byte: u8 },
    /// The buffer ends inside a frame.
    #[error("frame at offset {offset} needs {needed} bytes, only {available} arrived")]
    Truncated {
        offset: usize,
        needed: usize,
        available: usize,
    },
    /// A MAVLink 2 frame with incompatibility flags this build does not know.
    #[error("frame at offset {offset} has unknown incompatibility flags {flags:#04x}")]
    IncompatFlags { offset: usize, flags: u8 },
    /// The checksum does not match (corruption, or a message of another dialect).
    #[error("frame at offset {offset} (message id {message_id}) fails its checksum")]
    Checksum { offset: usize, message_id: u32 },
    /// The checksum is fine but the payload is not a valid message of the common dialect.
    #[error("frame at offset {offset} (message id {message_id}): {source}")]
    Payload {
        offset: usize,
        message_id: u32,
        #[source]
        source: ParserError,
    },
    /// A sender system id above 255 (MAVLink 2's 32-bit ids), which missions never use.
    #[error("frame at offset {offset} comes from system id {system_id}, above 255")]
    SystemId { offset: usize, system_id: u32 },
    /// A message that MAVLink 1 cannot carry (id above 255).
    #[error("{name} (id {message_id}) cannot be sent in MAVLink 1")]
    NotInV1 { name: &'static str, message_id: u32 },
}

/// Appends `msg` framed in `version` with `header` to `out`.
///
/// Fails when `version` is MAVLink 1 and `msg` does not exist there.
pub fn encode(
    version: MavlinkVersion,
    header: MavHeader,
    msg: &MavMessage,
    out: &mut Vec<u8>,
) -> Result<(), FrameError> {
    match version {
        MavlinkVersion::V2 => {
            let mut raw = MAVLinkV2MessageRaw::new();
            raw.serialize_message(header, msg);
            out.extend_from_slice(raw.raw_bytes());
        }
        MavlinkVersion::V1 => {
            if msg.message_id() > 255 || header.system_id > 255 {
                return Err(FrameError::NotInV1 {
                    name: msg.message_name(),
                    message_id: msg.message_id(),
                });
            }
            let mut raw = MAVLinkV1MessageRaw::new();
            raw.serialize_message(header, msg);
            out.extend_from_slice(raw.raw_bytes());
        }
    }
    Ok(())
}

/// The result of looking at the start of a buffer.
#[derive(Debug)]
pub enum Decoded {
    /// A frame, and how many bytes it used.
    Frame(Box<Frame>, usize),
    /// Bytes that are not a usable frame: the error and how many bytes to skip.
    Bad(FrameError, usize),
    /// The buffer ends inside a frame; wait for more bytes (streams) or drop them (datagrams).
    Incomplete(FrameError),
}

/// Decodes the frame at the start of `buf` (`offset` only names the position in errors).
pub fn decode_one(buf: &[u8], offset: usize) -> Decoded {
    let Some(&marker) = buf.first() else {
        return Decoded::Incomplete(FrameError::Truncated {
            offset,
            needed: 1,
            available: 0,
        });
    };
    let version = match marker {
        mavlink::MAV_STX_V2 => MavlinkVersion::V2,
        mavlink::MAV_STX => MavlinkVersion::V1,
        byte => {
            // Skip to the next marker so one bad byte costs one error, not one per byte.
            let skip = buf[1..]
                .iter()
                .position(|b| *b == mavlink::MAV_STX_V2 || *b == mavlink::MAV_STX)
                .map_or(buf.len(), |p| p + 1);
            return Decoded::Bad(FrameError::NoMarker { offset, byte }, skip);
        }
    };
    let prefix = match version {
        MavlinkVersion::V1 => 2,
        MavlinkVersion::V2 => 3,
    };
    if buf.len() < prefix {
        return Decoded::Incomplete(FrameError::Truncated {
            offset,
            needed: prefix,
            available: buf.len(),
        });
    }
    let payload_len = usize::from(buf[consts::PAYLOAD_LEN_OFFSET]);
    let (header_len, signature_len) = match version {
        MavlinkVersion::V1 => (consts::v1::HEADER_SIZE, 0),
        MavlinkVersion::V2 => {
            let flags = buf[consts::v2::INCOMPAT_FLAGS_OFFSET];
            if flags & !consts::v2::SUPPORTED_IFLAGS != 0 {
                return Decoded::Bad(FrameError::IncompatFlags { offset, flags }, 1);
            }
            let header = if flags & consts::v2::IFLAG_SYSID32 != 0 {
                consts::v2::MAX_HEADER_SIZE
            } else {
                consts::v2::MIN_HEADER_SIZE
            };
            let signature = if flags & consts::v2::IFLAG_SIGNED != 0 {
                consts::v2::SIGNATURE_SIZE
            } else {
                0
            };
            (header, signature)
        }
    };
    let frame_len =
        consts::STX_SIZE + header_len + payload_len + consts::CHECKSUM_SIZE + signature_len;
    if buf.len() < frame_len {
        return Decoded::Incomplete(FrameError::Truncated {
            offset,
            needed: frame_len,
            available: buf.len(),
        });
    }
    let bytes = &buf[..frame_len];
    let (from_system, component, sequence, message_id, payload, crc_ok) = match version {
        MavlinkVersion::V1 => {
            let mut raw = MAVLinkV1MessageRaw::new();
            raw.as_mut_slice()[..frame_len].copy_from_slice(bytes);
            let id = u32::from(raw.message_id());
            (
                u32::from(raw.system_id()),
                raw.component_id(),
                raw.sequence(),
                id,
                raw.payload().to_vec(),
                raw.has_valid_crc::<MavMessage>(),
            )
        }
        MavlinkVersion::V2 => {
            let mut raw = MAVLinkV2MessageRaw::new();
            raw.as_mut_slice()[..frame_len].copy_from_slice(bytes);
            (
                raw.system_id(),
                raw.component_id(),
                raw.sequence(),
                raw.message_id(),
                raw.payload().to_vec(),
                raw.has_valid_crc::<MavMessage>(),
            )
        }
    };
    if !crc_ok {
        // A corrupted length could have swallowed the next frame: resync one byte on.
        return Decoded::Bad(FrameError::Checksum { offset, message_id }, 1);
    }
    match frame_from_parts(
        offset,
        version,
        from_system,
        component,
        sequence,
        message_id,
        &payload,
    ) {
        Ok(frame) => Decoded::Frame(Box::new(frame), frame_len),
        Err(err) => Decoded::Bad(err, frame_len),
    }
}

/// Parses a checksum-valid frame's parts into a [`Frame`] (for frames another reader cut).
///
/// Fails when the system id does not fit a byte, or the message id or payload is not one
/// the dialect knows.
pub fn frame_from_parts(
    offset: usize,
    version: MavlinkVersion,
    system_id: u32,
    component: u8,
    sequence: u8,
    message_id: u32,
    payload: &[u8],
) -> Result<Frame, FrameError> {
    let system = u8::try_from(system_id).map_err(|_| FrameError::SystemId { offset, system_id })?;
    let msg =
        MavMessage::parse(version, message_id, payload).map_err(|source| FrameError::Payload {
            offset,
            message_id,
            source,
        })?;
    Ok(Frame {
        from: Peer { system, component },
        version,
        sequence,
        msg,
    })
}

/// Every frame of one datagram, with an error for each stretch of bytes that is not one.
pub fn decode_datagram(buf: &[u8]) -> Vec<Result<Frame, FrameError>> {
    frames_in(buf)
        .into_iter()
        .map(|r| r.map(|(frame, _)| frame))
        .collect()
}

/// As [`decode_datagram`], each frame with its bytes (which a signature covers).
pub fn frames_in(buf: &[u8]) -> Vec<Result<(Frame, &[u8]), FrameError>> {
    let mut out = Vec::new();
    let mut offset = 0;
    while offset < buf.len() {
        match decode_one(&buf[offset..], offset) {
            Decoded::Frame(frame, used) => {
                out.push(Ok((*frame, &buf[offset..offset + used])));
                offset += used;
            }
            Decoded::Bad(err, skip) => {
                out.push(Err(err));
                offset += skip.max(1);
            }
            Decoded::Incomplete(err) => {
                out.push(Err(err));
                break;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{MavMissionType, MISSION_COUNT_DATA};

    fn count_msg() -> MavMessage {
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 7,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        })
    }

    fn header() -> MavHeader {
        MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 9,
        }
    }

    #[test]
    fn both_versions_round_trip_and_two_frames_share_a_datagram() {
        let mut buf = Vec::new();
        encode(MavlinkVersion::V2, header(), &count_msg(), &mut buf).unwrap();
        encode(MavlinkVersion::V1, header(), &count_msg(), &mut buf).unwrap();
        let frames = decode_datagram(&buf);
        assert_eq!(frames.len(), 2);
        let v2 = frames[0].as_ref().unwrap();
        let v1 = frames[1].as_ref().unwrap();
        assert_eq!(v2.version, MavlinkVersion::V2);
        assert_eq!(v1.version, MavlinkVersion::V1);
        assert_eq!(v2.msg, count_msg());
        assert_eq!(v1.msg, count_msg());
        assert_eq!(
            v2.from,
            Peer {
                system: 255,
                component: 190
            }
        );
        assert_eq!(v2.sequence, 9);
    }

    #[test]
    fn corrupt_truncated_and_garbage_bytes_are_named_errors() {
        let mut buf = Vec::new();
        encode(MavlinkVersion::V2, header(), &count_msg(), &mut buf).unwrap();
        let mut corrupt = buf.clone();
        let last = corrupt.len() - 3;
        corrupt[last] ^= 0xff;
        let errs = decode_datagram(&corrupt);
        assert!(matches!(
            errs[0],
            Err(FrameError::Checksum { offset: 0, .. })
        ));
        let errs = decode_datagram(&buf[..buf.len() - 1]);
        assert!(matches!(errs[0], Err(FrameError::Truncated { .. })));
        let errs = decode_datagram(b"hello");
        let text = errs[0].as_ref().unwrap_err().to_string();
        assert!(text.contains("0x68") && text.contains("0xfd"), "{text}");
    }

    #[test]
    fn arbitrary_bytes_never_panic() {
        use rand::rngs::SmallRng;
        use rand::{RngExt, SeedableRng};
        let mut rng = SmallRng::seed_from_u64(0x1234_5678);
        for len in 0..400 {
            // Every seventh byte a MAVLink 2 marker, so frames start often.
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    if rng.random_ratio(1, 7) {
                        0xfd
                    } else {
                        rng.random()
                    }
                })
                .collect();
            let _ = decode_datagram(&bytes);
        }
    }
}
