//! CAN over the network: the bridges benches put between a host and a CAN bus.
//!
//! - [`socketcand`]: the ASCII protocol of `socketcand` over TCP (`< open can0 >`,
//!   `< rawmode >`, `< send … >`, `< frame … >`), as a pure framer, parser and formatter.
//! - [`cannelloni`]: cannelloni's binary UDP packets (version 2), as a pure decoder and
//!   encoder.
//! - [`link`]: a link on a tokio runtime of its own (a socketcand client, a socketcand
//!   server, a cannelloni endpoint) behind one synchronous API, [`link::Link`]: send a
//!   frame, receive until a deadline, count what went wrong. The harness's transport and
//!   `twin serve` both use it, the way both use `can-socket` for SocketCAN.
//!
//! Bad input — a malformed or over-long message, an unknown reply, a peer that closes
//! mid-message, a packet of the wrong length or version — is an error value: the codecs
//! return it, the links count it and keep the first one's text for the report. Nothing
//! here panics on what a peer sends.

pub mod cannelloni;
pub mod link;
pub mod socketcand;

pub use link::{Link, LinkError, LinkStats};
