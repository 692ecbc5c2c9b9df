//! MAVLink 2 message signing (mavlink.io, "Message Signing") as pure data: the secret key,
//! signing what we send and the policy that decides which signed frames we accept.
//!
//! Owns the key (32 bytes, from a file's bytes or a passphrase), the signing timestamp
//! (10 µs units since 2015-01-01 00:00 UTC, never below a floor the caller supplies and
//! never repeated), and the acceptance policy: a frame is taken only when it is signed with
//! the key, newer than the last one on its (link id, system, component) stream, and, on a
//! new stream, no more than one minute older than the newest timestamp seen. Rejected
//! frames are counted by reason. The byte layout and the SHA-256/48 signature are the
//! mavlink crate's raw frame's. Must not: read the clock (time is an argument), open files
//! (the timestamp store lives at the command-line edge) or sockets.

use std::collections::HashMap;
use std::fmt;
use std::ops::Range;
use std::time::Duration;

use mavlink::dialects::common::MavMessage;
use mavlink::{consts, MAVLinkV2MessageRaw, MavHeader};
use sha2::{Digest, Sha256};

/// Seconds from the Unix epoch to 2015-01-01 00:00 UTC, where signing timestamps start.
const EPOCH_2015_UNIX_S: u64 = 1_420_070_400;

/// Timestamp units per second (one unit is 10 µs).
pub const UNITS_PER_S: u64 = 100_000;

/// How much older than the newest timestamp seen a new stream may start: one minute.
const NEW_STREAM_SLACK: u64 = 60 * UNITS_PER_S;

/// The signing timestamp at `since_unix_epoch`: 10 µs units since 2015-01-01 00:00 UTC
/// (0 before that).
pub fn timestamp_at(since_unix_epoch: Duration) -> u64 {
    let since_2015 = since_unix_epoch.saturating_sub(Duration::from_secs(EPOCH_2015_UNIX_S));
    u64::try_from(since_2015.as_micros() / 10).unwrap_or(u64::MAX)
}

/// Why some bytes are not a signing key.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum KeyError {
    /// Neither 32 raw bytes nor 64 hex characters.
    #[error("a signing key is 32 raw bytes or 64 hex characters, not {0} bytes")]
    Size(usize),
    /// 64 characters, but not all hex digits.
    #[error("a signing key of 64 characters must be hex digits (0-9, a-f)")]
    NotHex,
}

/// The 32-byte secret shared by the vehicle and its ground stations.
#[derive(Clone, PartialEq, Eq)]
pub struct SecretKey([u8; 32]);

impl fmt::Debug for SecretKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The key itself never reaches a log.
        write!(f, "SecretKey({})", &self.fingerprint()[..8])
    }
}

impl SecretKey {
    /// The all-zero key, which SETUP_SIGNING uses to turn signing off.
    pub const DISABLED: SecretKey = SecretKey([0; 32]);

    /// The key as its bytes.
    pub fn new(bytes: [u8; 32]) -> Self {
        Self(bytes)
    }

    /// The key of a passphrase: SHA-256 of its bytes (MAVProxy's `signing setup`).
    pub fn from_passphrase(passphrase: &str) -> Self {
        Self(Sha256::digest(passphrase.as_bytes()).into())
    }

    /// The key in a key file: 32 raw bytes, or 64 hex characters and an optional newline.
    ///
    /// Fails on any other size, or 64 characters that are not all hex digits.
    pub fn from_file_bytes(bytes: &[u8]) -> Result<Self, KeyError> {
        if let Ok(raw) = <[u8; 32]>::try_from(bytes) {
            return Ok(Self(raw));
        }
        let text = bytes
            .strip_suffix(b"\n")
            .map(|t| t.strip_suffix(b"\r").unwrap_or(t))
            .unwrap_or(bytes);
        if text.len() != 64 {
            return Err(KeyError::Size(bytes.len()));
        }
        let mut key = [0; 32];
        for (byte, pair) in key.iter_mut().zip(text.chunks_exact(2)) {
            let pair = std::str::from_utf8(pair).map_err(|_| KeyError::NotHex)?;
            *byte = u8::from_str_radix(pair, 16).map_err(|_| KeyError::NotHex)?;
        }
        Ok(Self(key))
    }

    /// The key's bytes (what SETUP_SIGNING carries).
    pub fn bytes(&self) -> [u8; 32] {
        self.0
    }

    /// SHA-256 of the key in hex: names the key (in the timestamp store) without telling it.
    pub fn fingerprint(&self) -> String {
        Sha256::digest(self.0)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    fn signature(&self, raw: &MAVLinkV2MessageRaw) -> [u8; consts::v2::SIGNATURE_VALUE_SIZE] {
        let mut out = [0; consts::v2::SIGNATURE_VALUE_SIZE];
        raw.calculate_signature(&self.0, &mut out);
        out
    }
}

/// The span of timestamps a [`Signer`] may use is spent: it needs a new lease.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the signing timestamps leased up to {end} are used up")]
pub struct LeaseSpent {
    /// The end (exclusive) of the spent lease.
    pub end: u64,
}

/// Signs what we send: every frame gets a timestamp above the last one, inside the span
/// of timestamps this signer holds (its lease, which no other signer with the key has).
#[derive(Debug, Clone)]
pub struct Signer {
    key: SecretKey,
    link_id: u8,
    next: u64,
    end: u64,
}

impl Signer {
    /// Signs with `key` on `link_id` with timestamps in `lease`.
    pub fn new(key: SecretKey, link_id: u8, lease: Range<u64>) -> Self {
        Self {
            key,
            link_id,
            next: lease.start,
            end: lease.end,
        }
    }

    /// The key we sign with.
    pub fn key(&self) -> &SecretKey {
        &self.key
    }

    /// The timestamp the next frame would carry at `now`, if the lease still holds it.
    pub fn next_timestamp(&self, now: u64) -> Result<u64, LeaseSpent> {
        let timestamp = now.max(self.next);
        if timestamp < self.end {
            Ok(timestamp)
        } else {
            Err(LeaseSpent { end: self.end })
        }
    }

    /// What is left of the lease: the timestamps not used (empty when spent).
    pub fn unused(&self) -> Range<u64> {
        self.next.min(self.end)..self.end
    }

    /// Takes a new lease; timestamps still never go below those already used.
    pub fn renew(&mut self, lease: Range<u64>) {
        self.next = self.next.max(lease.start);
        self.end = lease.end;
    }

    /// `msg` as a signed MAVLink 2 frame, stamped with `now` (a [`timestamp_at`]) or, if
    /// that is not above the last timestamp used, one above it.
    ///
    /// Fails when that timestamp is past the lease (nothing is used then).
    pub fn sign(
        &mut self,
        header: MavHeader,
        msg: &MavMessage,
        now: u64,
    ) -> Result<MAVLinkV2MessageRaw, LeaseSpent> {
        let timestamp = self.next_timestamp(now)?;
        self.next = timestamp + 1;
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message_for_signing(header, msg);
        *raw.signature_link_id_mut() = self.link_id;
        raw.signature_timestamp_bytes_mut()
            .copy_from_slice(&timestamp.to_le_bytes()[..consts::v2::SIGNATURE_TIMESTAMP_SIZE]);
        let signature = self.key.signature(&raw);
        raw.signature_value_mut().copy_from_slice(&signature);
        Ok(raw)
    }
}

/// Why a frame was not accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// Not signed (a MAVLink 1 frame never is).
    Unsigned,
    /// Signed, but not with our key.
    BadSignature,
    /// Not newer than the last accepted frame of its stream.
    Replayed,
    /// The first of its stream, and more than a minute older than the newest seen.
    Stale,
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Rejection::Unsigned => "unsigned",
            Rejection::BadSignature => "bad signature",
            Rejection::Replayed => "replayed",
            Rejection::Stale => "stale",
        })
    }
}

/// Frames dropped, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Drops {
    /// Not signed.
    pub unsigned: u64,
    /// Signed with another key.
    pub bad_signature: u64,
    /// Not newer than their stream.
    pub replayed: u64,
    /// A new stream too old.
    pub stale: u64,
}

impl Drops {
    /// Every dropped frame.
    pub fn total(&self) -> u64 {
        self.unsigned + self.bad_signature + self.replayed + self.stale
    }

    fn count(&mut self, reason: Rejection) {
        let counter = match reason {
            Rejection::Unsigned => &mut self.unsigned,
            Rejection::BadSignature => &mut self.bad_signature,
            Rejection::Replayed => &mut self.replayed,
            Rejection::Stale => &mut self.stale,
        };
        *counter += 1;
    }
}

impl fmt::Display for Drops {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} unsigned, {} bad signature, {} replayed, {} stale",
            self.unsigned, self.bad_signature, self.replayed, self.stale
        )
    }
}

/// A signature stream: link id, sender system, sender component.
type Stream = (u8, u32, u8);

/// Decides which incoming frames to accept, remembering each stream's last timestamp.
#[derive(Debug, Clone)]
pub struct Verifier {
    key: SecretKey,
    streams: HashMap<Stream, u64>,
    newest: Option<u64>,
    drops: Drops,
}

impl Verifier {
    /// Accepts frames signed with `key`.
    pub fn new(key: SecretKey) -> Self {
        Self {
            key,
            streams: HashMap::new(),
            newest: None,
            drops: Drops::default(),
        }
    }

    /// The key frames must be signed with.
    pub fn key(&self) -> &SecretKey {
        &self.key
    }

    /// What was dropped so far.
    pub fn drops(&self) -> Drops {
        self.drops
    }

    /// Checks one whole, checksum-valid frame (`bytes`, MAVLink 1 or 2): accepts it (and
    /// remembers its timestamp) or counts and returns why not.
    pub fn check(&mut self, bytes: &[u8]) -> Result<(), Rejection> {
        let verdict = self.judge(bytes);
        if let Err(reason) = verdict {
            self.drops.count(reason);
        }
        verdict
    }

    fn judge(&mut self, bytes: &[u8]) -> Result<(), Rejection> {
        let signed_v2 = bytes.first() == Some(&mavlink::MAV_STX_V2)
            && bytes
                .get(consts::v2::INCOMPAT_FLAGS_OFFSET)
                .is_some_and(|f| f & consts::v2::IFLAG_SIGNED != 0);
        let mut raw = MAVLinkV2MessageRaw::new();
        let fits = signed_v2 && bytes.len() <= raw.as_mut_slice().len();
        if !fits {
            return Err(Rejection::Unsigned);
        }
        raw.as_mut_slice()[..bytes.len()].copy_from_slice(bytes);
        if raw.raw_bytes().len() != bytes.len() || self.key.signature(&raw) != raw.signature_value()
        {
            return Err(Rejection::BadSignature);
        }
        let timestamp = raw.signature_timestamp();
        let stream = (raw.signature_link_id(), raw.system_id(), raw.component_id());
        match self.streams.get(&stream) {
            Some(last) if timestamp <= *last => return Err(Rejection::Replayed),
            None if self
                .newest
                .is_some_and(|newest| timestamp + NEW_STREAM_SLACK < newest) =>
            {
                return Err(Rejection::Stale)
            }
            _ => {}
        }
        self.streams.insert(stream, timestamp);
        self.newest = Some(self.newest.map_or(timestamp, |n| n.max(timestamp)));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::frame;
    use mavlink::dialects::common::{MavMissionType, MISSION_REQUEST_LIST_DATA};
    use mavlink::MavlinkVersion;

    fn header(system_id: u32) -> MavHeader {
        MavHeader {
            system_id,
            component_id: 190,
            sequence: 0,
        }
    }

    fn msg() -> MavMessage {
        MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        })
    }

    fn signed(signer: &mut Signer, system_id: u32, now: u64) -> Vec<u8> {
        let raw = signer.sign(header(system_id), &msg(), now).unwrap();
        raw.raw_bytes().to_vec()
    }

    fn signer(key: SecretKey, link_id: u8) -> Signer {
        Signer::new(key, link_id, 0..u64::MAX)
    }

    fn key(byte: u8) -> SecretKey {
        SecretKey::new([byte; 32])
    }

    #[test]
    fn timestamps_start_in_2015_and_never_repeat_or_fall() {
        assert_eq!(timestamp_at(Duration::from_secs(EPOCH_2015_UNIX_S)), 0);
        assert_eq!(timestamp_at(Duration::from_secs(1)), 0);
        assert_eq!(
            timestamp_at(Duration::from_secs(EPOCH_2015_UNIX_S + 2) + Duration::from_micros(15)),
            200_001
        );
        let mut signer = Signer::new(key(7), 3, 1000..2003);
        let mut verifier = Verifier::new(key(7));
        let mut stamps = Vec::new();
        for now in [10, 2000, 2000, 5] {
            let bytes = signed(&mut signer, 255, now);
            assert_eq!(verifier.check(&bytes), Ok(()));
            let mut raw = MAVLinkV2MessageRaw::new();
            raw.as_mut_slice()[..bytes.len()].copy_from_slice(&bytes);
            assert_eq!(raw.signature_link_id(), 3);
            stamps.push(raw.signature_timestamp());
        }
        assert_eq!(stamps, [1000, 2000, 2001, 2002]);
        // The lease is spent; a new one (even one that starts lower) goes on above.
        let spent = signer.sign(header(255), &msg(), 0).unwrap_err();
        assert_eq!(spent, LeaseSpent { end: 2003 });
        assert!(signer.unused().is_empty());
        signer.renew(1500..3000);
        assert_eq!(signer.next_timestamp(0), Ok(2003));
        assert_eq!(signer.unused(), 2003..3000);
        assert_eq!(verifier.drops(), Drops::default());
    }

    #[test]
    fn signed_frames_still_decode_as_frames() {
        let bytes = signed(&mut signer(key(1), 0), 255, 42);
        let frames = frame::decode_datagram(&bytes);
        assert_eq!(frames.len(), 1);
        assert_eq!(frames[0].as_ref().unwrap().msg, msg());
    }

    #[test]
    fn each_rejection_is_counted_under_its_reason() {
        let mut verifier = Verifier::new(key(1));
        let mut unsigned = Vec::new();
        frame::encode(MavlinkVersion::V2, header(255), &msg(), &mut unsigned).unwrap();
        assert_eq!(verifier.check(&unsigned), Err(Rejection::Unsigned));
        let mut v1 = Vec::new();
        frame::encode(MavlinkVersion::V1, header(255), &msg(), &mut v1).unwrap();
        assert_eq!(verifier.check(&v1), Err(Rejection::Unsigned));

        let wrong = signed(&mut signer(key(2), 0), 255, 100);
        assert_eq!(verifier.check(&wrong), Err(Rejection::BadSignature));
        let mut tampered = signed(&mut signer(key(1), 0), 255, 100);
        tampered[12] ^= 1;
        assert_eq!(verifier.check(&tampered), Err(Rejection::BadSignature));

        let mut good = signer(key(1), 0);
        let first = signed(&mut good, 255, 100 * UNITS_PER_S);
        assert_eq!(verifier.check(&first), Ok(()));
        assert_eq!(verifier.check(&first), Err(Rejection::Replayed));
        let older = signed(&mut signer(key(1), 0), 255, 50);
        assert_eq!(verifier.check(&older), Err(Rejection::Replayed));

        // A new stream (another system) more than a minute behind the newest is stale;
        // within the minute it is taken.
        let mut other = signer(key(1), 0);
        let stale = signed(&mut other, 1, 40 * UNITS_PER_S - 1);
        assert_eq!(verifier.check(&stale), Err(Rejection::Stale));
        let fresh = signed(&mut other, 1, 40 * UNITS_PER_S);
        assert_eq!(verifier.check(&fresh), Ok(()));
        // A stream on another link id is another stream, with its own last timestamp.
        let link2 = signed(&mut signer(key(1), 2), 255, 90 * UNITS_PER_S);
        assert_eq!(verifier.check(&link2), Ok(()));

        assert_eq!(
            verifier.drops(),
            Drops {
                unsigned: 2,
                bad_signature: 2,
                replayed: 2,
                stale: 1,
            }
        );
        assert_eq!(verifier.drops().total(), 7);
        assert_eq!(
            verifier.drops().to_string(),
            "2 unsigned, 2 bad signature, 2 replayed, 1 stale"
        );
    }

    #[test]
    fn keys_come_from_raw_bytes_hex_or_a_passphrase() {
        let raw: Vec<u8> = (0..32).collect();
        let hex: String = raw.iter().map(|b| format!("{b:02X}")).collect();
        let from_raw = SecretKey::from_file_bytes(&raw).unwrap();
        assert_eq!(from_raw.bytes().to_vec(), raw);
        for text in [hex.clone(), format!("{hex}\n"), format!("{hex}\r\n")] {
            assert_eq!(
                SecretKey::from_file_bytes(text.as_bytes()),
                Ok(from_raw.clone())
            );
        }
        assert_eq!(
            SecretKey::from_file_bytes(&[0; 31]),
            Err(KeyError::Size(31))
        );
        assert_eq!(
            SecretKey::from_file_bytes(format!("{hex}\n\n").as_bytes()),
            Err(KeyError::Size(66))
        );
        let not_hex = "g".repeat(64);
        assert_eq!(
            SecretKey::from_file_bytes(not_hex.as_bytes()),
            Err(KeyError::NotHex)
        );
        // MAVProxy's `signing setup abc`: SHA-256("abc").
        let abc = SecretKey::from_passphrase("abc");
        assert_eq!(
            abc.bytes()[..4],
            [0xba, 0x78, 0x16, 0xbf],
            "SHA-256(\"abc\") starts ba7816bf"
        );
        assert_eq!(abc.fingerprint().len(), 64);
        assert!(!format!("{abc:?}").contains("ba7816bf"));
    }
}
