//! The uploader and the mock autopilot over real loopback sockets (UDP, TCP), through the binary, and the wire codec against pymavlink's golden frames.

mod common;

mod cli;
mod frames;
mod signing;
mod tcp;
mod udp;
