//! A MAVLink connection on tokio, with no operation of its own: frames in and out, and
//! signing on the wire. Both sides use it: the ground station's transport
//! ([`crate::link::transport`]) and the mock autopilot ([`crate::mock`]).
//!
//! Owns sockets and time: UDP is our own `tokio::net::UdpSocket` with the mavlink crate used
//! only for framing (so a udpin link answers the target's own address, not whoever spoke
//! last, and malformed datagrams are reported, not hidden); TCP and serial use the crate's
//! connections. Also owns signing on the wire when a key is set ([`Signing`]: everything sent is
//! signed, and what arrives is checked before anyone sees it, by the policy of
//! [`crate::wire::signing`]). Must not: decide anything about the mission protocol (that
//! is [`crate::wire::protocol`]) or touch files and the terminal (signing timestamps are
//! leased through [`Leases`], which the edge implements).

use std::collections::{HashMap, VecDeque};
use std::net::SocketAddr;
use std::ops::Range;
use std::time::SystemTime;

use mavlink::dialects::common::MavMessage;
use mavlink::{
    AsyncMavConnection, MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavHeader, MavlinkVersion, Message,
};
use tokio::net::UdpSocket;

use crate::wire::address::Address;
use crate::wire::frame::{self, Frame, FrameError};
use crate::wire::protocol::Peer;
use crate::wire::signing::{self, Drops, LeaseSpent, SecretKey, Signer, Verifier};

/// Why the link itself failed.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The host name of the connection string does not resolve.
    #[error("cannot resolve {address}: {source}")]
    Resolve {
        address: String,
        #[source]
        source: std::io::Error,
    },
    /// The socket cannot be opened, bound or connected.
    #[error("cannot open {address}: {source}")]
    Open {
        address: String,
        #[source]
        source: std::io::Error,
    },
    /// Sending or receiving failed.
    #[error("link I/O failed: {0}")]
    Io(#[from] std::io::Error),
    /// A message could not be framed (e.g. MAVLink 2 only, on a MAVLink 1 link).
    #[error("cannot frame a message: {0}")]
    Encode(#[from] FrameError),
    /// The mavlink crate's connection could not write a message (e.g. MAVLink 2 only, on
    /// a MAVLink 1 link).
    #[error("cannot write a message: {0}")]
    Write(#[source] mavlink::error::MessageWriteError),
    /// Signing timestamps could not be had.
    #[error(transparent)]
    Lease(#[from] LeaseError),
    /// A fresh lease of signing timestamps was spent at once (an empty lease).
    #[error(transparent)]
    LeaseSpent(#[from] LeaseSpent),
    /// Signing on a MAVLink 1 link, which cannot carry a signature.
    #[error("MAVLink 1 frames cannot be signed (the vehicle speaks MAVLink 1)")]
    Unsignable,
    /// Frames arrived but none was signed with our key.
    #[error("no signed reply with this key on {address} within {waited_ms} ms (wrong key, or the vehicle has another): dropped {drops}")]
    NoSignedReply {
        address: String,
        waited_ms: u64,
        drops: Drops,
    },
    /// No HEARTBEAT from an autopilot in time.
    #[error("no HEARTBEAT from {wanted} on {address} within {waited_ms} ms (is the vehicle on, and the connection string right?)")]
    NoHeartbeat {
        address: String,
        wanted: String,
        waited_ms: u64,
    },
}

enum Io {
    Udp {
        socket: UdpSocket,
        /// udpout: where everything goes.
        fixed: Option<SocketAddr>,
        /// udpin: the last address each peer spoke from.
        peers: HashMap<Peer, SocketAddr>,
        /// The last address each peer sent a frame from that signing dropped: heard but
        /// not believed: it gets what goes to every peer (heartbeats, as a vehicle's port
        /// sends them), never what is addressed to a peer whose own address is known.
        unverified: HashMap<Peer, SocketAddr>,
        buf: Vec<u8>,
    },
    Crate(Box<mavlink::AsyncConnection<MavMessage>>),
}

/// Why signing timestamps could not be leased (the edge's store failed).
#[derive(Debug, thiserror::Error)]
#[error("cannot reserve signing timestamps")]
pub struct LeaseError(#[source] pub Box<dyn std::error::Error + Send + Sync>);

/// Where a signer's timestamps come from: the edge's store (so that no two runs sign with
/// the same timestamp), or the clock alone.
pub trait Leases: Send {
    /// A span of timestamps for `key`, none below `now`.
    ///
    /// Fails when the store cannot be read or written.
    fn lease(&mut self, key: &SecretKey, now: u64) -> Result<Range<u64>, LeaseError>;

    /// Gives back the `unused` end of the last lease for `key` (when signing ends), so
    /// the next run need not start above it.
    fn release(&mut self, key: &SecretKey, unused: Range<u64>);
}

/// Timestamps from the clock alone, without end (an autopilot keeps no store here).
#[derive(Debug, Clone, Copy, Default)]
pub struct ClockLeases;

impl Leases for ClockLeases {
    fn lease(&mut self, _key: &SecretKey, now: u64) -> Result<Range<u64>, LeaseError> {
        Ok(now..u64::MAX)
    }

    fn release(&mut self, _key: &SecretKey, _unused: Range<u64>) {}
}

/// Signing on a connection: everything sent is signed, and only frames signed with the
/// same key reach the reader.
pub struct Signing {
    signer: Signer,
    verifier: Verifier,
    leases: Box<dyn Leases>,
}

impl Signing {
    /// Signs as `link_id` with `key`, with timestamps leased from `leases` and none below
    /// `floor`, and accepts only frames signed with `key`.
    pub fn new(key: SecretKey, link_id: u8, leases: Box<dyn Leases>, floor: u64) -> Self {
        Self {
            signer: Signer::new(key.clone(), link_id, floor..floor),
            verifier: Verifier::new(key),
            leases,
        }
    }

    /// The key.
    pub fn key(&self) -> &SecretKey {
        self.verifier.key()
    }

    fn sign(
        &mut self,
        header: MavHeader,
        msg: &MavMessage,
    ) -> Result<MAVLinkV2MessageRaw, TransportError> {
        let now = clock_timestamp();
        if let Err(spent) = self.signer.next_timestamp(now) {
            let lease = self.leases.lease(self.signer.key(), now.max(spent.end))?;
            self.signer.renew(lease);
        }
        Ok(self.signer.sign(header, msg, now)?)
    }

    /// Whether `frame` (whose bytes are `bytes`) passes; a drop is logged (seen with -v).
    fn accept(&mut self, frame: &Frame, bytes: &[u8]) -> bool {
        match self.verifier.check(bytes) {
            Ok(()) => true,
            Err(reason) => {
                tracing::info!(from = %frame.from, message = frame.msg.message_name(), "dropped a frame: {reason}");
                false
            }
        }
    }
}

impl Drop for Signing {
    fn drop(&mut self) {
        self.leases.release(self.signer.key(), self.signer.unused());
    }
}

/// The signing timestamp of the system clock now.
pub fn clock_timestamp() -> u64 {
    // A clock before 1970 signs from 0; leases keep timestamps rising regardless.
    signing::timestamp_at(
        SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .unwrap_or_default(),
    )
}

/// Whether a frame reaches the reader: always without signing.
fn passes(signing: &mut Option<Signing>, frame: &Frame, bytes: &[u8]) -> bool {
    signing.as_mut().is_none_or(|s| s.accept(frame, bytes))
}

/// An open connection to a vehicle (or, for the mock, to ground stations).
pub struct Connection {
    io: Io,
    address: String,
    me: Peer,
    version: MavlinkVersion,
    sequence: u8,
    pending: VecDeque<Frame>,
    malformed: u64,
    out: Vec<u8>,
    signing: Option<Signing>,
}

async fn resolve(host: &str, port: u16) -> Result<SocketAddr, TransportError> {
    let address = format!("{host}:{port}");
    let found = tokio::net::lookup_host(&address)
        .await
        .map(|mut addrs| addrs.next());
    match found {
        Ok(Some(addr)) => Ok(addr),
        Ok(None) => Err(TransportError::Resolve {
            address,
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no address"),
        }),
        Err(source) => Err(TransportError::Resolve { address, source }),
    }
}

impl Connection {
    /// Opens `address`, speaking as `me` in MAVLink 2 until told otherwise.
    ///
    /// Fails when the host does not resolve or the socket cannot be opened.
    pub async fn open(address: &Address, me: Peer) -> Result<Self, TransportError> {
        let text = address.to_string();
        let open_err = |source| TransportError::Open {
            address: text.clone(),
            source,
        };
        let io = match address {
            Address::UdpIn { host, port } => {
                let local = resolve(host, *port).await?;
                let socket = UdpSocket::bind(local).await.map_err(open_err)?;
                Io::Udp {
                    socket,
                    fixed: None,
                    peers: HashMap::new(),
                    unverified: HashMap::new(),
                    buf: vec![0; 65536],
                }
            }
            Address::UdpOut { host, port } => {
                let remote = resolve(host, *port).await?;
                let local: SocketAddr = if remote.is_ipv4() {
                    ([0, 0, 0, 0], 0).into()
                } else {
                    (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
                };
                let socket = UdpSocket::bind(local).await.map_err(open_err)?;
                Io::Udp {
                    socket,
                    fixed: Some(remote),
                    peers: HashMap::new(),
                    unverified: HashMap::new(),
                    buf: vec![0; 65536],
                }
            }
            Address::TcpOut { .. } | Address::TcpIn { .. } | Address::Serial { .. } => {
                let mut conn = mavlink::connect_async::<MavMessage>(&text)
                    .await
                    .map_err(open_err)?;
                conn.set_allow_recv_any_version(true);
                Io::Crate(Box::new(conn))
            }
        };
        Ok(Self {
            io,
            address: text,
            me,
            version: MavlinkVersion::V2,
            sequence: 0,
            pending: VecDeque::new(),
            malformed: 0,
            out: Vec::with_capacity(300),
            signing: None,
        })
    }

    /// The local socket address of a UDP link (the port a udpin link was given).
    pub fn local_addr(&self) -> Option<SocketAddr> {
        match &self.io {
            Io::Udp { socket, .. } => socket.local_addr().ok(),
            Io::Crate(_) => None,
        }
    }

    /// The connection string this link was opened with.
    pub fn address(&self) -> &str {
        &self.address
    }

    /// Frames everything from now on in `version`.
    pub fn set_version(&mut self, version: MavlinkVersion) {
        self.version = version;
        if let Io::Crate(conn) = &mut self.io {
            conn.set_protocol_version(version);
        }
    }

    /// Signs everything from now on and accepts only frames signed with its key (`None`:
    /// neither; the counts of frames dropped so far go with the old signing).
    pub fn set_signing(&mut self, signing: Option<Signing>) {
        self.signing = signing;
    }

    /// The key we sign with, if any.
    pub fn signing_key(&self) -> Option<&SecretKey> {
        self.signing.as_ref().map(Signing::key)
    }

    /// Frames dropped by signing so far, by reason; `None` without signing.
    pub fn drops(&self) -> Option<Drops> {
        self.signing.as_ref().map(|s| s.verifier.drops())
    }

    /// Datagrams or bytes dropped so far because they were not valid frames.
    pub fn malformed(&self) -> u64 {
        self.malformed
    }

    /// Receives the next valid frame; invalid bytes are logged, counted and skipped.
    /// Cancel-safe: a frame is never lost by dropping this future.
    /// Fails when the connection itself fails (a socket error, or the TCP peer closing).
    pub async fn recv(&mut self) -> Result<Frame, TransportError> {
        loop {
            if let Some(frame) = self.pending.pop_front() {
                return Ok(frame);
            }
            match &mut self.io {
                Io::Udp {
                    socket,
                    peers,
                    unverified,
                    buf,
                    ..
                } => {
                    let (n, from) = socket.recv_from(buf).await?;
                    for result in frame::frames_in(&buf[..n]) {
                        match result {
                            Ok((frame, bytes)) => {
                                if passes(&mut self.signing, &frame, bytes) {
                                    peers.insert(frame.from, from);
                                    self.pending.push_back(frame);
                                } else {
                                    unverified.insert(frame.from, from);
                                }
                            }
                            Err(err) => {
                                self.malformed += 1;
                                tracing::warn!(%from, "malformed datagram: {err}");
                            }
                        }
                    }
                }
                Io::Crate(conn) => match conn.recv_raw().await {
                    Ok(raw) => match frame::frame_from_parts(
                        0,
                        raw.version(),
                        raw.system_id(),
                        raw.component_id(),
                        raw.sequence(),
                        raw.message_id(),
                        raw.payload(),
                    ) {
                        Ok(frame) => {
                            let bytes = match &raw {
                                MAVLinkMessageRaw::V1(v1) => v1.raw_bytes(),
                                MAVLinkMessageRaw::V2(v2) => v2.raw_bytes(),
                            };
                            if passes(&mut self.signing, &frame, bytes) {
                                return Ok(frame);
                            }
                        }
                        Err(err) => {
                            self.malformed += 1;
                            tracing::warn!("malformed frame: {err}");
                        }
                    },
                    Err(mavlink::error::MessageReadError::Io(e)) => return Err(e.into()),
                    Err(mavlink::error::MessageReadError::Parse(err)) => {
                        self.malformed += 1;
                        tracing::warn!("malformed frame: {err}");
                    }
                },
            }
        }
    }

    /// Sends `msg` to `to` (the address that peer last spoke from), or to every peer heard
    /// and the fixed udpout address when `to` is `None`.
    ///
    /// Fails when `msg` cannot be framed for the link or the socket cannot send it.
    pub async fn send(&mut self, to: Option<Peer>, msg: &MavMessage) -> Result<(), TransportError> {
        let header = MavHeader {
            system_id: u32::from(self.me.system),
            component_id: self.me.component,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let signed = match &mut self.signing {
            Some(_) if self.version == MavlinkVersion::V1 => {
                return Err(TransportError::Unsignable)
            }
            Some(signing) => Some(signing.sign(header, msg)?),
            None => None,
        };
        match &mut self.io {
            Io::Udp {
                socket,
                fixed,
                peers,
                unverified,
                ..
            } => {
                self.out.clear();
                match &signed {
                    Some(raw) => self.out.extend_from_slice(raw.raw_bytes()),
                    None => frame::encode(self.version, header, msg, &mut self.out)?,
                }
                let mut dests: Vec<SocketAddr> = match to.and_then(|p| peers.get(&p)) {
                    Some(addr) => vec![*addr],
                    None if to.is_some() && fixed.is_some() => fixed.iter().copied().collect(),
                    None => peers
                        .values()
                        .chain(unverified.values())
                        .copied()
                        .chain(fixed.iter().copied())
                        .collect(),
                };
                dests.sort();
                dests.dedup();
                for dest in dests {
                    if let Err(err) = socket.send_to(&self.out, dest).await {
                        // A peer that went away (ICMP unreachable) must not end the link.
                        tracing::debug!(%dest, "send failed: {err}");
                    }
                }
                Ok(())
            }
            Io::Crate(conn) => match match signed {
                Some(raw) => conn.send_raw(&MAVLinkMessageRaw::V2(raw)).await,
                None => conn.send(&header, msg).await,
            } {
                Ok(_) => Ok(()),
                Err(mavlink::error::MessageWriteError::Io(e)) => Err(e.into()),
                Err(err) => Err(TransportError::Write(err)),
            },
        }
    }
}
