//! Connections to a vehicle on tokio, and the short `select!` loop that drives a protocol
//! [`Client`] over one.
//!
//! Owns sockets and time: UDP is our own `tokio::net::UdpSocket` with the mavlink crate used
//! only for framing (so a udpin link answers the target's own address, not whoever spoke
//! last, and malformed datagrams are reported, not hidden); TCP and serial use the crate's
//! connections. Also owns our HEARTBEAT (once a second) and finding the target by its
//! HEARTBEAT. Must not: decide anything about the mission protocol (that is
//! [`crate::link::proto`]) or touch files and the terminal.

use std::collections::{HashMap, VecDeque};
use std::future::Future;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

use mavlink::dialects::common::{
    MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
};
use mavlink::{AsyncMavConnection, MavHeader, MavlinkVersion};
use tokio::net::UdpSocket;

use super::address::Address;
use super::frame::{self, Frame, FrameError};
use super::proto::client::{Client, Operation};
use super::proto::{Event, Peer, ProtoError};
use crate::mission::Autopilot;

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
        buf: Vec<u8>,
    },
    Crate(Box<mavlink::AsyncConnection<MavMessage>>),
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
                    socket, peers, buf, ..
                } => {
                    let (n, from) = socket.recv_from(buf).await?;
                    for result in frame::decode_datagram(&buf[..n]) {
                        match result {
                            Ok(frame) => {
                                peers.insert(frame.from, from);
                                self.pending.push_back(frame);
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
                        Ok(frame) => return Ok(frame),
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
        match &mut self.io {
            Io::Udp {
                socket,
                fixed,
                peers,
                ..
            } => {
                self.out.clear();
                frame::encode(self.version, header, msg, &mut self.out)?;
                let mut dests: Vec<SocketAddr> = match to.and_then(|p| peers.get(&p)) {
                    Some(addr) => vec![*addr],
                    None if to.is_some() && fixed.is_some() => fixed.iter().copied().collect(),
                    None => peers
                        .values()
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
            Io::Crate(conn) => match conn.send(&header, msg).await {
                Ok(_) => Ok(()),
                Err(mavlink::error::MessageWriteError::Io(e)) => Err(e.into()),
                Err(err) => Err(TransportError::Write(err)),
            },
        }
    }
}

/// Our HEARTBEAT: a ground station, no autopilot.
pub fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// The vehicle found by its HEARTBEAT.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Found {
    /// Its system and component.
    pub target: Peer,
    /// The framing it heartbeats in, which we answer in.
    pub version: MavlinkVersion,
    /// Its family; `None` for an autopilot that is neither ArduPilot nor PX4.
    pub autopilot: Option<Autopilot>,
}

/// Waits up to `wait` for a HEARTBEAT from `wanted` (or from any autopilot, if `None`),
/// heartbeating once a second meanwhile, and switches the link to the vehicle's framing.
///
/// Fails with [`TransportError::NoHeartbeat`] when none comes within `wait`, or when the
/// connection fails.
pub async fn find_target(
    connection: &mut Connection,
    wanted: Option<Peer>,
    wait: Duration,
) -> Result<Found, TransportError> {
    let start = tokio::time::Instant::now();
    let deadline = start + wait;
    let mut beat = tokio::time::interval(Duration::from_secs(1));
    loop {
        tokio::select! {
            frame = connection.recv() => {
                let frame = frame?;
                let MavMessage::HEARTBEAT(hb) = &frame.msg else { continue };
                let is_vehicle = hb.mavtype != MavType::MAV_TYPE_GCS
                    && hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID;
                let matches = match wanted {
                    Some(peer) => peer == frame.from,
                    None => is_vehicle,
                };
                if matches {
                    connection.set_version(frame.version);
                    return Ok(Found {
                        target: frame.from,
                        version: frame.version,
                        autopilot: super::autopilot::family(hb.autopilot),
                    });
                }
            }
            _ = beat.tick() => connection.send(None, &gcs_heartbeat()).await?,
            _ = tokio::time::sleep_until(deadline) => {
                return Err(TransportError::NoHeartbeat {
                    address: connection.address().to_string(),
                    wanted: wanted.map_or_else(|| "any autopilot".to_string(), |p| format!("system {p}")),
                    waited_ms: u64::try_from(wait.as_millis()).unwrap_or(u64::MAX),
                });
            }
        }
    }
}

/// Runs `client` over `connection` to its end: sends what it says, feeds it what `target`
/// sends and its deadlines, heartbeats once a second, hands events to `observer`, and
/// cancels it (telling the vehicle) when `cancel` completes.
///
/// Fails when the connection does; the operation's own result is the inner one.
pub async fn drive<Op: Operation>(
    connection: &mut Connection,
    target: Peer,
    client: &mut Client<Op>,
    observer: &mut dyn FnMut(&Event),
    cancel: impl Future<Output = ()>,
) -> Result<Result<Op::Output, ProtoError>, TransportError> {
    tokio::pin!(cancel);
    let mut cancelled = false;
    let mut beat = tokio::time::interval(Duration::from_secs(1));
    loop {
        while let Some(msg) = client.poll_transmit() {
            connection.send(Some(target), &msg).await?;
        }
        while let Some(event) = client.poll_event() {
            observer(&event);
        }
        if let Some(outcome) = client.outcome() {
            return Ok(outcome.clone());
        }
        // A client without an outcome always has a deadline; a second is a safe fallback.
        let deadline = client
            .deadline()
            .unwrap_or_else(|| Instant::now() + Duration::from_secs(1));
        let wake = tokio::time::Instant::from_std(deadline);
        tokio::select! {
            frame = connection.recv() => {
                let frame = frame?;
                client.handle_message(frame.from, &frame.msg, Instant::now());
            }
            _ = tokio::time::sleep_until(wake) => client.handle_timeout(Instant::now()),
            _ = beat.tick() => connection.send(Some(target), &gcs_heartbeat()).await?,
            _ = &mut cancel, if !cancelled => {
                cancelled = true;
                client.cancel();
            }
        }
    }
}
