//! `--bus ADDRESS`: which transport a real-time run opens, and how `twin serve` answers on
//! it (`--spawn-twin`).
//!
//! | address | transport |
//! |---|---|
//! | `vcan0`, `can0` | SocketCAN interface |
//! | `socketcand://HOST[:PORT]/BUS` | a socketcand server (TCP; port 29536 by default), its bus `BUS` in raw mode |
//! | `cannelloni://HOST[:PORT][?local=ADDR:PORT]` | a cannelloni peer (UDP; port 20000 by default), from `local` (default: any address, the peer's port) |
//!
//! With `--spawn-twin`, port 0 means a free loopback port per scenario: the twin listens
//! there (`twin serve --socketcand-listen` or `--cannelloni-listen`/`--cannelloni-peer`).

use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, TcpListener, ToSocketAddrs, UdpSocket};
use std::time::Duration;

use transport::control::ControlSink;
use transport::link::LinkBus;
use transport::socketcan::SocketCanBus;
use transport::{Transport, TransportError};

/// socketcand's port (its `-p` default).
pub const SOCKETCAND_PORT: u16 = 29536;
/// cannelloni's port (its `-r`/`-l` default).
pub const CANNELLONI_PORT: u16 = 20000;

/// How a SocketCAN interface is driven (`--socketcan-io`). The vcan tier measures both
/// each time (README, "SocketCAN on tokio").
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum SocketCanIo {
    /// a tokio runtime in a thread of its own owns the socket, as for the network links;
    /// the run waits on its queue (the default)
    #[default]
    Tokio,
    /// the run's own thread reads the socket and sleeps in ppoll
    Ppoll,
}

/// Where a real-time run goes: the `--bus` address. A new transport is one variant here
/// (its address parsed, opened as a [`Transport`]) and one module in `transport`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BusAddress {
    /// A SocketCAN interface: `vcan0`, `can0`.
    SocketCan {
        /// Interface name.
        iface: String,
    },
    /// A socketcand server: `socketcand://127.0.0.1:29536/can0`.
    Socketcand {
        /// The server.
        addr: SocketAddr,
        /// The bus it serves that the run opens.
        bus: String,
    },
    /// A cannelloni peer: `cannelloni://127.0.0.1:20000?local=0.0.0.0:20000`.
    Cannelloni {
        /// The peer.
        remote: SocketAddr,
        /// This side's UDP address.
        local: SocketAddr,
    },
}

fn iface_like(s: &str, max: usize) -> bool {
    !s.is_empty()
        && s.len() <= max
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"_-.".contains(&b))
}

/// `HOST[:PORT]` (`[::1]:29536` for IPv6): an address, or a name resolved now.
fn host_port(s: &str, default_port: u16) -> Result<SocketAddr, String> {
    if let Ok(a) = s.parse::<SocketAddr>() {
        return Ok(a);
    }
    if let Ok(ip) = s
        .trim_start_matches('[')
        .trim_end_matches(']')
        .parse::<IpAddr>()
    {
        return Ok(SocketAddr::new(ip, default_port));
    }
    let with_port = if s.contains(':') {
        s.to_string()
    } else {
        format!("{s}:{default_port}")
    };
    with_port
        .to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .ok_or_else(|| format!("`{s}` is not HOST[:PORT] (an IP address or a name that resolves)"))
}

fn parse_socketcand(rest: &str) -> Result<BusAddress, String> {
    let (host, bus) = rest.split_once('/').ok_or_else(|| {
        "a socketcand address names its bus: socketcand://HOST[:PORT]/BUS, e.g. socketcand://127.0.0.1:29536/can0".to_string()
    })?;
    if !iface_like(bus, 16) {
        return Err(format!(
            "socketcand bus `{bus}`: 1 to 16 letters, digits, `_`, `-`, `.` (e.g. can0)"
        ));
    }
    Ok(BusAddress::Socketcand {
        addr: host_port(host, SOCKETCAND_PORT)?,
        bus: bus.into(),
    })
}

fn parse_cannelloni(rest: &str) -> Result<BusAddress, String> {
    let (host, query) = rest.split_once('?').unwrap_or((rest, ""));
    let remote = host_port(host, CANNELLONI_PORT)?;
    let local = match query {
        "" => {
            let any = if remote.is_ipv4() {
                IpAddr::V4(Ipv4Addr::UNSPECIFIED)
            } else {
                IpAddr::V6(Ipv6Addr::UNSPECIFIED)
            };
            SocketAddr::new(any, remote.port())
        }
        q => {
            let addr = q.strip_prefix("local=").ok_or_else(|| {
                format!("`?{q}`: the one option is `?local=ADDR:PORT` (this side's UDP address)")
            })?;
            addr.parse::<SocketAddr>()
                .map_err(|_| format!("`local={addr}` is not an IP address with a port"))?
        }
    };
    Ok(BusAddress::Cannelloni { remote, local })
}

impl std::str::FromStr for BusAddress {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if let Some(rest) = s.strip_prefix("socketcand://") {
            return parse_socketcand(rest);
        }
        if let Some(rest) = s.strip_prefix("cannelloni://") {
            return parse_cannelloni(rest);
        }
        if iface_like(s, 15) {
            Ok(Self::SocketCan { iface: s.into() })
        } else {
            Err(format!(
                "{s:?} is not a bus address: a SocketCAN interface name (1 to 15 letters, digits, `_`, `-`, `.`; e.g. vcan0, can0), socketcand://HOST[:PORT]/BUS or cannelloni://HOST[:PORT][?local=ADDR:PORT]"
            ))
        }
    }
}

impl std::fmt::Display for BusAddress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::SocketCan { iface } => f.write_str(iface),
            Self::Socketcand { addr, bus } => write!(f, "socketcand://{addr}/{bus}"),
            Self::Cannelloni { remote, local } => write!(f, "cannelloni://{remote}?local={local}"),
        }
    }
}

/// A port on `ip` that nothing uses now (the OS's pick; free again once returned).
fn free_port(ip: IpAddr, udp: bool) -> Result<u16, TransportError> {
    let probe = SocketAddr::new(ip, 0);
    let port = if udp {
        UdpSocket::bind(probe).and_then(|s| s.local_addr())
    } else {
        TcpListener::bind(probe).and_then(|s| s.local_addr())
    };
    port.map(|a| a.port())
        .map_err(|source| TransportError::Control {
            context: format!("finding a free port on {ip} for the spawned twin"),
            source,
        })
}

fn with_free_port(a: SocketAddr, udp: bool) -> Result<SocketAddr, TransportError> {
    if a.port() != 0 {
        return Ok(a);
    }
    Ok(SocketAddr::new(a.ip(), free_port(a.ip(), udp)?))
}

/// Where the twin reaches this side: a wildcard address is this host's loopback.
fn reachable(a: SocketAddr) -> SocketAddr {
    let ip = match a.ip() {
        IpAddr::V4(v4) if v4.is_unspecified() => IpAddr::V4(Ipv4Addr::LOCALHOST),
        IpAddr::V6(v6) if v6.is_unspecified() => IpAddr::V6(Ipv6Addr::LOCALHOST),
        ip => ip,
    };
    SocketAddr::new(ip, a.port())
}

impl BusAddress {
    /// Whether physical boards may be listening: a SocketCAN interface that is not virtual
    /// (`vcan*`, `vxcan*`: [`transport::realtime::may_carry_boards`]); a network link unless
    /// the twin on it is spawned (a link is point to point).
    /// The harness asks before enabling drives there.
    pub fn may_carry_boards(&self, twin_spawned: bool) -> bool {
        match self {
            Self::SocketCan { iface } => transport::realtime::may_carry_boards(iface),
            Self::Socketcand { .. } | Self::Cannelloni { .. } => !twin_spawned,
        }
    }

    /// The interface name the candump log gives its frames (`candump -L` takes up to 15
    /// characters, no `#`): the SocketCAN interface, socketcand's bus, `cannelloni`.
    pub fn log_iface(&self) -> String {
        match self {
            Self::SocketCan { iface } => iface.clone(),
            Self::Socketcand { bus, .. } => bus.chars().take(15).collect(),
            Self::Cannelloni { .. } => "cannelloni".into(),
        }
    }

    /// This address with its port-0 parts given free ports, for one spawned twin.
    pub fn for_spawned_twin(&self) -> Result<Self, TransportError> {
        Ok(match self {
            Self::SocketCan { .. } => self.clone(),
            Self::Socketcand { addr, bus } => Self::Socketcand {
                addr: with_free_port(*addr, false)?,
                bus: bus.clone(),
            },
            Self::Cannelloni { remote, local } => Self::Cannelloni {
                remote: with_free_port(*remote, true)?,
                local: with_free_port(*local, true)?,
            },
        })
    }

    /// Opens the transport; fault injections go to `control` (a spawned twin's stdin). A
    /// socketcand server that is not listening yet is retried for up to `patience`; a
    /// SocketCAN interface is opened the `io` way.
    pub fn open(
        &self,
        control: Option<ControlSink>,
        patience: Duration,
        io: SocketCanIo,
    ) -> Result<Box<dyn Transport>, TransportError> {
        match self {
            Self::SocketCan { iface } if io == SocketCanIo::Tokio => {
                let link = LinkBus::socketcan(iface)?;
                Ok(Box::new(match control {
                    Some(c) => link.with_control(c),
                    None => link,
                }))
            }
            Self::SocketCan { iface } => {
                let bus = SocketCanBus::open(iface)?;
                Ok(Box::new(match control {
                    Some(c) => bus.with_control(c),
                    None => bus,
                }))
            }
            Self::Socketcand { addr, bus } => {
                let link = LinkBus::socketcand(*addr, bus, patience)?;
                Ok(Box::new(match control {
                    Some(c) => link.with_control(c),
                    None => link,
                }))
            }
            Self::Cannelloni { remote, local } => {
                let link = LinkBus::cannelloni(*local, *remote)?;
                Ok(Box::new(match control {
                    Some(c) => link.with_control(c),
                    None => link,
                }))
            }
        }
    }

    /// The arguments that make `twin serve` answer on this bus.
    pub(crate) fn serve_args(&self) -> Vec<String> {
        match self {
            Self::SocketCan { iface } => vec!["--bus".into(), iface.clone()],
            Self::Socketcand { addr, bus } => vec![
                "--socketcand-listen".into(),
                addr.to_string(),
                "--socketcand-bus".into(),
                bus.clone(),
            ],
            Self::Cannelloni { remote, local } => vec![
                "--cannelloni-listen".into(),
                remote.to_string(),
                "--cannelloni-peer".into(),
                reachable(*local).to_string(),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<BusAddress, String> {
        s.parse()
    }

    #[test]
    fn each_form_parses_and_prints_back() {
        assert_eq!(
            parse("vcan0"),
            Ok(BusAddress::SocketCan {
                iface: "vcan0".into()
            })
        );
        let sc = parse("socketcand://127.0.0.1:29536/can0").unwrap();
        assert_eq!(
            sc,
            BusAddress::Socketcand {
                addr: "127.0.0.1:29536".parse().unwrap(),
                bus: "can0".into()
            }
        );
        assert_eq!(sc.to_string(), "socketcand://127.0.0.1:29536/can0");
        assert_eq!(parse(&sc.to_string()), Ok(sc));
        assert_eq!(
            parse("socketcand://[::1]/vcan1").unwrap().to_string(),
            "socketcand://[::1]:29536/vcan1"
        );
        let cn = parse("cannelloni://127.0.0.1:20001?local=127.0.0.1:20002").unwrap();
        assert_eq!(
            cn.to_string(),
            "cannelloni://127.0.0.1:20001?local=127.0.0.1:20002"
        );
        assert_eq!(parse(&cn.to_string()), Ok(cn));
        assert_eq!(
            parse("cannelloni://127.0.0.1").unwrap().to_string(),
            "cannelloni://127.0.0.1:20000?local=0.0.0.0:20000"
        );
    }

    #[test]
    fn bad_addresses_say_what_the_forms_are() {
        let e = parse("socketcand://127.0.0.1:29536").unwrap_err();
        assert!(e.contains("names its bus"), "{e}");
        let e = parse("socketcand://127.0.0.1/this-name-is-far-too-long").unwrap_err();
        assert!(e.contains("1 to 16"), "{e}");
        let e = parse("cannelloni://127.0.0.1?remote=1").unwrap_err();
        assert!(e.contains("?local=ADDR:PORT"), "{e}");
        let e = parse("tcp://x").unwrap_err();
        assert!(e.contains("socketcand://HOST[:PORT]/BUS"), "{e}");
    }

    #[test]
    fn a_spawned_twin_gets_free_ports_and_an_address_it_can_reach() {
        let cn = parse("cannelloni://127.0.0.1:0?local=0.0.0.0:0").unwrap();
        let BusAddress::Cannelloni { remote, local } = cn.for_spawned_twin().unwrap() else {
            panic!()
        };
        assert!(remote.port() != 0 && local.port() != 0);
        let spawned = BusAddress::Cannelloni { remote, local };
        let args = spawned.serve_args();
        assert_eq!(args[1], remote.to_string());
        assert_eq!(args[3], format!("127.0.0.1:{}", local.port()));
        assert!(!spawned.may_carry_boards(true));
        assert!(spawned.may_carry_boards(false));
        let sc = parse("socketcand://127.0.0.1:0/can0").unwrap();
        let BusAddress::Socketcand { addr, .. } = sc.for_spawned_twin().unwrap() else {
            panic!()
        };
        assert!(addr.port() != 0);
    }
}
