//! Connection strings: the mavlink crate's spellings (`udpin:0.0.0.0:14550`,
//! `udpout:127.0.0.1:14550`, `tcpout:127.0.0.1:5760`, `tcpin:0.0.0.0:5760`,
//! `serial:/dev/ttyACM0:57600`) and MAVProxy's (`udp:HOST:PORT` to listen,
//! `tcp:HOST:PORT`, `/dev/ttyACM0,57600`).
//!
//! Owns parsing them into an [`Address`], once, at the edge. Must not: resolve names or
//! open anything (the transport does).

use std::fmt;
use std::str::FromStr;

/// Where to reach the vehicle.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Address {
    /// Listen on HOST:PORT for UDP; answer the address the target's packets come from.
    UdpIn { host: String, port: u16 },
    /// Send UDP to HOST:PORT from an ephemeral port.
    UdpOut { host: String, port: u16 },
    /// Connect over TCP to HOST:PORT.
    TcpOut { host: String, port: u16 },
    /// Accept one TCP connection on HOST:PORT.
    TcpIn { host: String, port: u16 },
    /// A serial port at `baud` bits per second.
    Serial { path: String, baud: u32 },
}

/// A connection string that is not one of the accepted spellings.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("connection string {text:?}: {problem}; expected udpin:HOST:PORT, udpout:HOST:PORT, tcpout:HOST:PORT, tcpin:HOST:PORT, serial:PATH:BAUD, or MAVProxy's udp:HOST:PORT, tcp:HOST:PORT, PATH,BAUD")]
pub struct AddressError {
    pub text: String,
    pub problem: String,
}

fn host_port(text: &str, rest: &str) -> Result<(String, u16), AddressError> {
    let err = |problem: String| AddressError {
        text: text.to_string(),
        problem,
    };
    let (host, port) = rest
        .rsplit_once(':')
        .ok_or_else(|| err(format!("{rest:?} has no :PORT")))?;
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() {
        return Err(err("the host is empty".into()));
    }
    let port = port
        .parse::<u16>()
        .map_err(|_| err(format!("port {port:?} is not a number 0..=65535")))?;
    Ok((host.to_string(), port))
}

fn baud(text: &str, value: &str) -> Result<u32, AddressError> {
    match value.parse::<u32>() {
        Ok(b) if b > 0 => Ok(b),
        _ => Err(AddressError {
            text: text.to_string(),
            problem: format!("baud rate {value:?} is not a positive number"),
        }),
    }
}

impl FromStr for Address {
    type Err = AddressError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let t = text.trim();
        if let Some((scheme, rest)) = t.split_once(':') {
            let hp = || host_port(text, rest);
            match scheme {
                "udpin" | "udp" => {
                    let (host, port) = hp()?;
                    return Ok(Self::UdpIn { host, port });
                }
                "udpout" => {
                    let (host, port) = hp()?;
                    return Ok(Self::UdpOut { host, port });
                }
                "tcpout" | "tcp" => {
                    let (host, port) = hp()?;
                    return Ok(Self::TcpOut { host, port });
                }
                "tcpin" => {
                    let (host, port) = hp()?;
                    return Ok(Self::TcpIn { host, port });
                }
                "serial" => {
                    let (path, b) = rest.rsplit_once(':').ok_or_else(|| AddressError {
                        text: text.to_string(),
                        problem: "serial needs PATH:BAUD".into(),
                    })?;
                    return Ok(Self::Serial {
                        path: path.to_string(),
                        baud: baud(text, b)?,
                    });
                }
                _ => {}
            }
        }
        if let Some((path, b)) = t.rsplit_once(',') {
            if !path.is_empty() {
                return Ok(Self::Serial {
                    path: path.to_string(),
                    baud: baud(text, b)?,
                });
            }
        }
        Err(AddressError {
            text: text.to_string(),
            problem: "unknown scheme".into(),
        })
    }
}

impl fmt::Display for Address {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UdpIn { host, port } => write!(f, "udpin:{host}:{port}"),
            Self::UdpOut { host, port } => write!(f, "udpout:{host}:{port}"),
            Self::TcpOut { host, port } => write!(f, "tcpout:{host}:{port}"),
            Self::TcpIn { host, port } => write!(f, "tcpin:{host}:{port}"),
            Self::Serial { path, baud } => write!(f, "serial:{path}:{baud}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(t: &str) -> Address {
        t.parse().unwrap()
    }

    #[test]
    fn crate_and_mavproxy_spellings() {
        let udp_in = Address::UdpIn {
            host: "0.0.0.0".into(),
            port: 14550,
        };
        assert_eq!(parse("udpin:0.0.0.0:14550"), udp_in);
        assert_eq!(parse("udp:0.0.0.0:14550"), udp_in);
        assert_eq!(
            parse("udpout:127.0.0.1:14550"),
            Address::UdpOut {
                host: "127.0.0.1".into(),
                port: 14550
            }
        );
        let tcp = Address::TcpOut {
            host: "127.0.0.1".into(),
            port: 5760,
        };
        assert_eq!(parse("tcpout:127.0.0.1:5760"), tcp);
        assert_eq!(parse("tcp:127.0.0.1:5760"), tcp);
        let serial = Address::Serial {
            path: "/dev/ttyACM0".into(),
            baud: 57600,
        };
        assert_eq!(parse("serial:/dev/ttyACM0:57600"), serial);
        assert_eq!(parse("/dev/ttyACM0,57600"), serial);
        assert_eq!(serial.to_string(), "serial:/dev/ttyACM0:57600");
    }

    #[test]
    fn bad_strings_name_the_value_and_what_was_expected() {
        for (bad, hint) in [
            ("udpout:127.0.0.1", "no :PORT"),
            ("udpin:0.0.0.0:99999", "99999"),
            ("carrier-pigeon", "unknown scheme"),
            ("/dev/ttyUSB0,fast", "fast"),
            ("udpout::14550", "host is empty"),
        ] {
            let err = bad.parse::<Address>().unwrap_err().to_string();
            assert!(err.contains(bad) && err.contains(hint), "{err}");
            assert!(err.contains("expected udpin:HOST:PORT"), "{err}");
        }
    }
}
