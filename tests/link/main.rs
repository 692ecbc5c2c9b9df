//! The uploader and the mock autopilot over real loopback sockets (UDP, TCP), through the binary, the flying mock, and the wire codec against pymavlink's golden frames.

mod common;

mod cli;
mod fly_mock;
mod frames;
mod signing;
mod tcp;
mod udp;
mod zones;
