//! The socketcand protocol (`linux-can/socketcand`, `doc/protocol.md`): ASCII messages
//! `< … >` over one TCP connection, without line ends.
//!
//! ```text
//! server: < hi >                  client: < open can0 >
//! server: < ok >                  client: < rawmode >
//! server: < ok >
//! server: < frame 123 23.424242 11223344 >      (raw mode: every frame on the bus)
//! client: < send 123 4 11 22 33 44 >            (a frame to put on the bus)
//! server: < error 004 23.500000 >               (an error frame: its class)
//! server: < error unknown command >             (a refusal)
//! ```
//!
//! - [`Framer`] cuts a byte stream into messages: whitespace between them is skipped,
//!   anything else outside `< … >` is [`SocketcandError::Garbage`], a message longer than
//!   [`MAX_MESSAGE_LEN`] is [`SocketcandError::TooLong`], and a stream that ends inside
//!   one is [`SocketcandError::Truncated`] ([`Framer::finish`]).
//! - [`parse`] reads one message into a [`Message`] without allocating.
//! - [`write_frame`], [`write_send`] and [`Message::write`] format what a server and a
//!   client send, byte for byte as socketcand and python-can do.
//!
//! Identifiers: 3 hex digits (or fewer) are a standard 11-bit ID, 8 an extended one, as
//! socketcand (`element_length(buf, 2) == 8`) and python-can (`len(id) != 3`) tell them.

use can_protocol::CanFrame;
use embedded_can::{ExtendedId, Frame, Id, StandardId};

/// The longest message taken, `<` to `>` included. socketcand's longest classic raw-mode
/// message, `< frame XXXXXXXX 1234567890.123456 XXXXXXXXXXXXXXXX >`, is 55 bytes; python-can
/// drops an incomplete one past 200 characters.
pub const MAX_MESSAGE_LEN: usize = 256;

/// Why bytes from a socketcand peer were not a message this side understands.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SocketcandError {
    /// Bytes outside `< … >` (other than whitespace).
    #[error("{len} byte(s) outside `< … >` skipped, starting {start:?}")]
    Garbage {
        /// How many were skipped.
        len: usize,
        /// The first of them (up to 16), lossily as text.
        start: String,
    },
    /// No `>` within [`MAX_MESSAGE_LEN`] bytes of a `<`.
    #[error("a message with no `>` within {MAX_MESSAGE_LEN} bytes, dropped: {start:?}…")]
    TooLong {
        /// Its first 32 bytes, lossily as text.
        start: String,
    },
    /// A `<` inside a message before its `>`.
    #[error("a message cut short by a new `<`: {text:?}")]
    Unterminated {
        /// What came before the new `<`.
        text: String,
    },
    /// The peer closed the connection in the middle of a message.
    #[error("the peer closed the connection in the middle of a message: {pending:?}")]
    Truncated {
        /// What had come of it.
        pending: String,
    },
    /// A message that is not ASCII text.
    #[error("a message that is not ASCII text ({len} bytes)")]
    NotAscii {
        /// Its length.
        len: usize,
    },
    /// A known command or reply whose fields are wrong.
    #[error("malformed `{text}`: {why}")]
    Malformed {
        /// The message.
        text: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// A command or reply this side does not know.
    #[error("unknown message `{text}`")]
    Unknown {
        /// The message.
        text: String,
    },
}

/// A receive time as socketcand writes it: `SECS.USECS` (`%ld.%06ld`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stamp {
    /// Whole seconds (the server's wall clock).
    pub secs: u64,
    /// Microseconds, 0 to 999 999.
    pub usecs: u32,
}

/// One socketcand message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Message<'a> {
    /// `< hi >`: the server's greeting.
    Hi,
    /// `< ok >`: a command was accepted.
    Ok,
    /// `< echo >`: answered with itself.
    Echo,
    /// `< open BUS >`: the client asks for a bus.
    Open {
        /// The bus's name (at most 16 characters).
        bus: &'a str,
    },
    /// `< rawmode >`: every frame on the bus from now on.
    RawMode,
    /// `< bcmmode >`: back to the broadcast manager's mode.
    BcmMode,
    /// `< send ID LEN B… >` or `< sendrtr ID DLC >`: a frame for the bus.
    Send(CanFrame),
    /// `< frame ID SECS.USECS HEX >` or `< rtr ID SECS.USECS DLC >`: a frame from the bus.
    Frame {
        /// The frame.
        frame: CanFrame,
        /// When the server received it.
        at: Stamp,
    },
    /// `< error CLASS SECS.USECS >`: an error frame on the bus.
    ErrorFrame {
        /// Its error class bits (`CAN_ERR_*`).
        class: u32,
        /// When the server received it.
        at: Stamp,
    },
    /// `< error TEXT >`: the server refused something (`could not open bus`).
    Error {
        /// What it said.
        text: &'a str,
    },
}

/// Cuts a byte stream into `< … >` messages.
#[derive(Debug, Default)]
pub struct Framer {
    buf: Vec<u8>,
    pos: usize,
}

fn lossy(bytes: &[u8], max: usize) -> String {
    String::from_utf8_lossy(&bytes[..bytes.len().min(max)]).into_owned()
}

impl Framer {
    /// An empty framer.
    pub fn new() -> Self {
        Self {
            buf: Vec::with_capacity(4 * MAX_MESSAGE_LEN),
            pos: 0,
        }
    }

    /// Appends bytes read from the peer.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.pos > 0 && self.pos == self.buf.len() {
            self.buf.clear();
            self.pos = 0;
        } else if self.pos > self.buf.capacity() / 2 {
            self.buf.drain(..self.pos);
            self.pos = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// The next whole message (`<` to `>`, as text), an error for bytes that are not one
    /// (they are consumed), or `None` until more bytes come.
    pub fn next_message(&mut self) -> Option<Result<&str, SocketcandError>> {
        let rest = &self.buf[self.pos..];
        let skip = rest.iter().take_while(|b| b.is_ascii_whitespace()).count();
        self.pos += skip;
        let rest = &self.buf[self.pos..];
        if rest.is_empty() {
            return None;
        }
        if rest[0] != b'<' {
            let len = rest.iter().position(|&b| b == b'<').unwrap_or(rest.len());
            let start = lossy(rest, 16);
            self.pos += len;
            return Some(Err(SocketcandError::Garbage { len, start }));
        }
        let end = rest[1..].iter().position(|&b| b == b'>' || b == b'<');
        match end.map(|i| (i + 1, rest[i + 1])) {
            Some((i, b'<')) => {
                let text = lossy(&rest[..i], MAX_MESSAGE_LEN);
                self.pos += i;
                Some(Err(SocketcandError::Unterminated { text }))
            }
            Some((i, _)) if i < MAX_MESSAGE_LEN => {
                let start = self.pos;
                self.pos += i + 1;
                let msg = &self.buf[start..self.pos];
                Some(match std::str::from_utf8(msg) {
                    Ok(text) if msg.is_ascii() => Ok(text),
                    _ => Err(SocketcandError::NotAscii { len: msg.len() }),
                })
            }
            Some((i, _)) => self.too_long(i + 1),
            None if rest.len() >= MAX_MESSAGE_LEN => self.too_long(rest.len()),
            None => None,
        }
    }

    fn too_long(&mut self, len: usize) -> Option<Result<&str, SocketcandError>> {
        let start = lossy(&self.buf[self.pos..], 32);
        self.pos += len;
        Some(Err(SocketcandError::TooLong { start }))
    }

    /// The peer has closed: what was left of a message, if anything (whitespace is not).
    pub fn finish(&mut self) -> Option<SocketcandError> {
        let rest = &self.buf[self.pos..];
        self.pos = self.buf.len();
        (!rest.iter().all(u8::is_ascii_whitespace)).then(|| SocketcandError::Truncated {
            pending: lossy(rest, 64),
        })
    }
}

fn malformed(text: &str, why: &'static str) -> SocketcandError {
    SocketcandError::Malformed {
        text: text.to_string(),
        why,
    }
}

fn hex_u32(s: &str) -> Option<u32> {
    if s.is_empty() || s.len() > 8 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    u32::from_str_radix(s, 16).ok()
}

/// A CAN ID by its digits: up to 3 a standard one, 8 an extended one.
fn can_id(s: &str) -> Option<Id> {
    let raw = hex_u32(s)?;
    match s.len() {
        1..=3 => StandardId::new(u16::try_from(raw).ok()?).map(Id::from),
        8 => ExtendedId::new(raw).map(Id::from),
        _ => None,
    }
}

fn stamp(s: &str) -> Option<Stamp> {
    let (secs, frac) = s.split_once('.')?;
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    if !digits(secs) || !digits(frac) || frac.len() > 6 || secs.len() > 19 {
        return None;
    }
    let scale = 10u32.pow(6 - frac.len() as u32);
    Some(Stamp {
        secs: secs.parse().ok()?,
        usecs: frac.parse::<u32>().ok()? * scale,
    })
}

fn dlc(s: &str) -> Option<usize> {
    match s.as_bytes() {
        [d @ b'0'..=b'8'] => Some(usize::from(d - b'0')),
        _ => None,
    }
}

/// Reads one whole message (`<` to `>`, as [`Framer::next_message`] gives it).
pub fn parse(text: &str) -> Result<Message<'_>, SocketcandError> {
    let inner = text
        .strip_prefix('<')
        .and_then(|t| t.strip_suffix('>'))
        .ok_or_else(|| malformed(text, "not enclosed in `<` and `>`"))?;
    let mut words = inner.split_ascii_whitespace();
    let Some(command) = words.next() else {
        return Err(malformed(text, "empty"));
    };
    let only = |m: Message<'static>, mut words: std::str::SplitAsciiWhitespace<'_>| {
        words
            .next()
            .map_or(Ok(m), |_| Err(malformed(text, "takes no arguments")))
    };
    match command {
        "hi" => only(Message::Hi, words),
        "ok" => only(Message::Ok, words),
        "echo" => only(Message::Echo, words),
        "rawmode" => only(Message::RawMode, words),
        "bcmmode" => only(Message::BcmMode, words),
        "open" => match (words.next(), words.next()) {
            (Some(bus), None) if bus.len() <= 16 => Ok(Message::Open { bus }),
            _ => Err(malformed(
                text,
                "expected `< open BUS >`, BUS up to 16 characters",
            )),
        },
        "send" => parse_send(text, words).map(Message::Send),
        "sendrtr" => parse_sendrtr(text, words).map(Message::Send),
        "frame" => parse_frame(text, words),
        "rtr" => parse_rtr(text, words),
        "error" => Ok(parse_error(inner)),
        _ => Err(SocketcandError::Unknown {
            text: text.to_string(),
        }),
    }
}

/// `< send ID LEN B0 … >`: LEN 0 to 8 and as many bytes of 1 or 2 hex digits each
/// (socketcand's `%hhu` and `%hhx`; python-can writes `{x:x}`).
fn parse_send<'a>(
    text: &str,
    mut words: impl Iterator<Item = &'a str>,
) -> Result<CanFrame, SocketcandError> {
    let id = words.next().and_then(can_id).ok_or_else(|| {
        malformed(
            text,
            "the ID is not 1-3 (standard) or 8 (extended) hex digits",
        )
    })?;
    let len = words
        .next()
        .and_then(dlc)
        .ok_or_else(|| malformed(text, "the length is not 0 to 8"))?;
    let mut data = [0u8; 8];
    let mut n = 0;
    for word in words {
        let byte = (word.len() <= 2)
            .then(|| u8::from_str_radix(word, 16).ok())
            .flatten()
            .ok_or_else(|| malformed(text, "a data byte is not 1 or 2 hex digits"))?;
        if n == len {
            return Err(malformed(text, "more data bytes than its length says"));
        }
        data[n] = byte;
        n += 1;
    }
    if n != len {
        return Err(malformed(text, "fewer data bytes than its length says"));
    }
    CanFrame::new(id, &data[..len]).ok_or_else(|| malformed(text, "not a CAN frame"))
}

/// `< sendrtr ID DLC >`.
fn parse_sendrtr<'a>(
    text: &str,
    mut words: impl Iterator<Item = &'a str>,
) -> Result<CanFrame, SocketcandError> {
    match (
        words.next().and_then(can_id),
        words.next().and_then(dlc),
        words.next(),
    ) {
        (Some(id), Some(dlc), None) => {
            CanFrame::new_remote(id, dlc).ok_or_else(|| malformed(text, "not a CAN frame"))
        }
        _ => Err(malformed(text, "expected `< sendrtr ID DLC >`")),
    }
}

/// `< frame ID SECS.USECS HEX >`: the data as socketcand writes it, two hex digits per
/// byte with nothing between (`%02X`), or spaced as in the protocol document's example.
fn parse_frame<'a>(
    text: &str,
    mut words: impl Iterator<Item = &'a str>,
) -> Result<Message<'a>, SocketcandError> {
    let id = words.next().and_then(can_id).ok_or_else(|| {
        malformed(
            text,
            "the ID is not 1-3 (standard) or 8 (extended) hex digits",
        )
    })?;
    let at = words
        .next()
        .and_then(stamp)
        .ok_or_else(|| malformed(text, "the time is not SECS.USECS"))?;
    let mut data = [0u8; 8];
    let mut n = 0;
    for word in words {
        let bytes = word.as_bytes();
        if bytes.len() % 2 != 0 || n + bytes.len() / 2 > 8 {
            return Err(malformed(
                text,
                "the data is not up to 8 bytes of 2 hex digits",
            ));
        }
        for pair in bytes.chunks_exact(2) {
            let digits = std::str::from_utf8(pair).unwrap_or("");
            data[n] = u8::from_str_radix(digits, 16)
                .map_err(|_| malformed(text, "the data is not hex digits"))?;
            n += 1;
        }
    }
    let frame = CanFrame::new(id, &data[..n]).ok_or_else(|| malformed(text, "not a CAN frame"))?;
    Ok(Message::Frame { frame, at })
}

/// `< rtr ID SECS.USECS DLC >`.
fn parse_rtr<'a>(
    text: &str,
    mut words: impl Iterator<Item = &'a str>,
) -> Result<Message<'a>, SocketcandError> {
    match (
        words.next().and_then(can_id),
        words.next().and_then(stamp),
        words.next().and_then(dlc),
        words.next(),
    ) {
        (Some(id), Some(at), Some(dlc), None) => Ok(Message::Frame {
            frame: CanFrame::new_remote(id, dlc).ok_or_else(|| malformed(text, "not a frame"))?,
            at,
        }),
        _ => Err(malformed(text, "expected `< rtr ID SECS.USECS DLC >`")),
    }
}

/// `< error CLASS SECS.USECS >` is an error frame (`%03X %ld.%06ld`); any other text
/// after `error` is a refusal.
fn parse_error(inner: &str) -> Message<'_> {
    let text = inner.trim().strip_prefix("error").unwrap_or("").trim();
    let mut words = text.split_ascii_whitespace();
    match (
        words.next().and_then(hex_u32),
        words.next().and_then(stamp),
        words.next(),
    ) {
        (Some(class), Some(at), None) => Message::ErrorFrame { class, at },
        _ => Message::Error { text },
    }
}

fn write_id(frame: &CanFrame, out: &mut Vec<u8>) {
    use std::io::Write;
    let _ = if frame.is_extended() {
        write!(out, "{:08X}", frame.raw_id())
    } else {
        write!(out, "{:03X}", frame.raw_id())
    };
}

/// Appends `< frame ID SECS.USECS HEX >` (or `< rtr ID SECS.USECS DLC >`) as socketcand's
/// raw mode writes it: `%03X`/`%08X`, `%ld.%06ld`, `%02X` per byte.
pub fn write_frame(frame: &CanFrame, at: Stamp, out: &mut Vec<u8>) {
    use std::io::Write;
    let remote = frame.is_remote_frame();
    out.extend_from_slice(if remote { b"< rtr " } else { b"< frame " });
    write_id(frame, out);
    let _ = write!(out, " {}.{:06} ", at.secs, at.usecs.min(999_999));
    if remote {
        let _ = write!(out, "{} ", frame.dlc());
    } else {
        for b in frame.data() {
            let _ = write!(out, "{b:02X}");
        }
        out.push(b' ');
    }
    out.push(b'>');
}

/// Appends `< send ID LEN B0 … >` (`< sendrtr ID DLC >` for a remote frame), each byte as
/// two hex digits: what socketcand's `sscanf("< %*s %x %hhu %hhx …")` reads.
pub fn write_send(frame: &CanFrame, out: &mut Vec<u8>) {
    use std::io::Write;
    let remote = frame.is_remote_frame();
    out.extend_from_slice(if remote { b"< sendrtr " } else { b"< send " });
    write_id(frame, out);
    let _ = write!(out, " {}", frame.dlc());
    for b in frame.data() {
        let _ = write!(out, " {b:02X}");
    }
    out.extend_from_slice(b" >");
}

impl Message<'_> {
    /// Appends the message as its peer reads it.
    pub fn write(&self, out: &mut Vec<u8>) {
        use std::io::Write;
        match self {
            Self::Hi => out.extend_from_slice(b"< hi >"),
            Self::Ok => out.extend_from_slice(b"< ok >"),
            Self::Echo => out.extend_from_slice(b"< echo >"),
            Self::RawMode => out.extend_from_slice(b"< rawmode >"),
            Self::BcmMode => out.extend_from_slice(b"< bcmmode >"),
            Self::Open { bus } => {
                let _ = write!(out, "< open {bus} >");
            }
            Self::Send(frame) => write_send(frame, out),
            Self::Frame { frame, at } => write_frame(frame, *at, out),
            Self::ErrorFrame { class, at } => {
                let _ = write!(out, "< error {class:03X} {}.{:06} >", at.secs, at.usecs);
            }
            Self::Error { text } => {
                let _ = write!(out, "< error {text} >");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn std_frame(id: u16, data: &[u8]) -> CanFrame {
        CanFrame::standard(id, data).unwrap()
    }

    fn ext_frame(id: u32, data: &[u8]) -> CanFrame {
        CanFrame::new(ExtendedId::new(id).unwrap(), data).unwrap()
    }

    fn messages(bytes: &[u8]) -> Vec<Result<String, SocketcandError>> {
        let mut f = Framer::new();
        f.push(bytes);
        let mut out = Vec::new();
        while let Some(m) = f.next_message() {
            out.push(m.map(str::to_string));
        }
        out
    }

    /// The handshake and replies as `doc/protocol.md` and `state_nobus.c` write them.
    #[test]
    fn the_handshake_messages_parse() {
        assert_eq!(parse("< hi >"), Ok(Message::Hi));
        assert_eq!(parse("< ok >"), Ok(Message::Ok));
        assert_eq!(parse("< echo >"), Ok(Message::Echo));
        assert_eq!(parse("< rawmode >"), Ok(Message::RawMode));
        assert_eq!(parse("< bcmmode >"), Ok(Message::BcmMode));
        assert_eq!(parse("< open can0 >"), Ok(Message::Open { bus: "can0" }));
        assert_eq!(
            parse("< error could not open bus >"),
            Ok(Message::Error {
                text: "could not open bus"
            })
        );
        assert_eq!(
            parse("< error unknown command >"),
            Ok(Message::Error {
                text: "unknown command"
            })
        );
    }

    /// `doc/protocol.md`, "Send a single frame" and "Send a single RTR frame".
    #[test]
    fn the_protocol_documents_send_examples_parse() {
        assert_eq!(
            parse("< send 123 0 >"),
            Ok(Message::Send(std_frame(0x123, &[])))
        );
        assert_eq!(
            parse("< send 1AAAAAAA 2 1 F1 >"),
            Ok(Message::Send(ext_frame(0x1AAA_AAAA, &[0x01, 0xF1])))
        );
        let rtr = CanFrame::new_remote(StandardId::new(0x123).unwrap(), 0).unwrap();
        assert_eq!(parse("< sendrtr 123 0 >"), Ok(Message::Send(rtr)));
        let rtr = CanFrame::new_remote(ExtendedId::new(0x1AAA_AAAA).unwrap(), 2).unwrap();
        assert_eq!(parse("< sendrtr 1AAAAAAA 2 >"), Ok(Message::Send(rtr)));
    }

    /// python-can 4.6.1 `convert_can_message_to_ascii_message`: `{id:03X}`, `{len:X}`,
    /// bytes as `{x:x}` (no padding), and for no data an empty join: two spaces.
    #[test]
    fn python_cans_send_lines_parse() {
        assert_eq!(
            parse("< send 110 3 1 a ff >"),
            Ok(Message::Send(std_frame(0x110, &[0x01, 0x0A, 0xFF])))
        );
        assert_eq!(
            parse("< send 001 0  >"),
            Ok(Message::Send(std_frame(0x001, &[])))
        );
        assert_eq!(
            parse("< send 00000110 1 7 >"),
            Ok(Message::Send(ext_frame(0x110, &[7])))
        );
    }

    /// `state_raw.c`: `"< frame %03X %ld.%06ld "`, `%02X` per byte, `" >"`; and the
    /// document's spaced example `< frame 123 23.424242 11 22 33 44 >`.
    #[test]
    fn frames_parse_as_socketcand_writes_them_and_as_documented() {
        let at = Stamp {
            secs: 23,
            usecs: 424_242,
        };
        let frame = std_frame(0x123, &[0x11, 0x22, 0x33, 0x44]);
        let want = Ok(Message::Frame { frame, at });
        assert_eq!(parse("< frame 123 23.424242 11223344 >"), want);
        assert_eq!(parse("< frame 123 23.424242 11 22 33 44 >"), want);
        // No data: the `%02X` loop writes nothing between the two spaces.
        assert_eq!(
            parse("< frame 7FF 1.000001  >"),
            Ok(Message::Frame {
                frame: std_frame(0x7FF, &[]),
                at: Stamp { secs: 1, usecs: 1 }
            })
        );
        let rtr = CanFrame::new_remote(StandardId::new(0x123).unwrap(), 4).unwrap();
        assert_eq!(
            parse("< rtr 123 23.424242 4 >"),
            Ok(Message::Frame { frame: rtr, at })
        );
        // `"< error %03X %ld.%06ld >"`: an error frame of class CAN_ERR_CRTL (0x004).
        assert_eq!(
            parse("< error 004 23.424242 >"),
            Ok(Message::ErrorFrame { class: 4, at })
        );
    }

    #[test]
    fn formatting_is_byte_exact() {
        let mut out = Vec::new();
        let at = Stamp {
            secs: 23,
            usecs: 424_242,
        };
        write_frame(&std_frame(0x123, &[0x11, 0x22, 0x33, 0x44]), at, &mut out);
        assert_eq!(out, b"< frame 123 23.424242 11223344 >");
        out.clear();
        write_frame(
            &ext_frame(0x1AAA_AAAA, &[]),
            Stamp { secs: 5, usecs: 7 },
            &mut out,
        );
        assert_eq!(out, b"< frame 1AAAAAAA 5.000007  >");
        out.clear();
        write_send(&ext_frame(0x1AAA_AAAA, &[0x01, 0xF1]), &mut out);
        assert_eq!(out, b"< send 1AAAAAAA 2 01 F1 >");
        out.clear();
        write_send(&std_frame(0x123, &[]), &mut out);
        assert_eq!(out, b"< send 123 0 >");
        out.clear();
        Message::ErrorFrame { class: 0x40, at }.write(&mut out);
        assert_eq!(out, b"< error 040 23.424242 >");
    }

    #[test]
    fn what_is_written_reads_back() {
        let frames = [
            std_frame(0x000, &[]),
            std_frame(0x210, &[1, 2, 3, 4, 5, 6, 7, 8]),
            ext_frame(0x1FFF_FFFF, &[0xAB]),
            CanFrame::new_remote(StandardId::new(0x55).unwrap(), 3).unwrap(),
        ];
        let at = Stamp {
            secs: 1_765_000_000,
            usecs: 999_999,
        };
        for frame in frames {
            for m in [Message::Send(frame), Message::Frame { frame, at }] {
                let mut out = Vec::new();
                m.write(&mut out);
                assert_eq!(parse(std::str::from_utf8(&out).unwrap()), Ok(m));
            }
        }
    }

    #[test]
    fn the_framer_cuts_a_stream_anywhere() {
        let stream = b"< hi >< ok >\n < frame 123 1.000000 AA >";
        let whole = messages(stream);
        assert_eq!(
            whole,
            vec![
                Ok("< hi >".into()),
                Ok("< ok >".into()),
                Ok("< frame 123 1.000000 AA >".into())
            ]
        );
        for cut in 0..stream.len() {
            let mut f = Framer::new();
            let mut got = Vec::new();
            for part in [&stream[..cut], &stream[cut..]] {
                f.push(part);
                while let Some(m) = f.next_message() {
                    got.push(m.map(str::to_string));
                }
            }
            assert_eq!(got, whole, "cut at {cut}");
            assert_eq!(f.finish(), None);
        }
    }

    #[test]
    fn bad_streams_are_errors_and_the_framer_goes_on() {
        let got = messages(b"junk< ok >< fr< hi >");
        assert!(matches!(
            &got[0],
            Err(SocketcandError::Garbage { len: 4, .. })
        ));
        assert_eq!(got[1], Ok("< ok >".into()));
        assert!(matches!(&got[2], Err(SocketcandError::Unterminated { .. })));
        assert_eq!(got[3], Ok("< hi >".into()));
        assert_eq!(got.len(), 4);

        let mut long = b"< frame ".to_vec();
        long.extend(std::iter::repeat_n(b'A', MAX_MESSAGE_LEN));
        long.extend_from_slice(b" >< ok >");
        let got = messages(&long);
        assert!(
            matches!(&got[0], Err(SocketcandError::TooLong { .. })),
            "{got:?}"
        );
        assert_eq!(got.last(), Some(&Ok("< ok >".into())));

        let got = messages(b"< ok \xff >");
        assert_eq!(got, vec![Err(SocketcandError::NotAscii { len: 8 })]);

        let mut f = Framer::new();
        f.push(b"< ok >< frame 12");
        assert_eq!(f.next_message(), Some(Ok("< ok >")));
        assert_eq!(f.next_message(), None);
        assert_eq!(
            f.finish(),
            Some(SocketcandError::Truncated {
                pending: "< frame 12".into()
            })
        );
    }

    #[test]
    fn malformed_messages_say_what_is_wrong() {
        let cases = [
            ("< send 123 9 >", "the length is not 0 to 8"),
            ("< send 123 2 01 >", "fewer data bytes than its length says"),
            (
                "< send 123 1 01 02 >",
                "more data bytes than its length says",
            ),
            ("< send 123 1 100 >", "a data byte is not 1 or 2 hex digits"),
            (
                "< send 800 0 >",
                "the ID is not 1-3 (standard) or 8 (extended) hex digits",
            ),
            (
                "< send 12345 0 >",
                "the ID is not 1-3 (standard) or 8 (extended) hex digits",
            ),
            (
                "< send 20000000 0 >",
                "the ID is not 1-3 (standard) or 8 (extended) hex digits",
            ),
            ("< frame 123 1.5x AA >", "the time is not SECS.USECS"),
            (
                "< frame 123 1.000000 ABC >",
                "the data is not up to 8 bytes of 2 hex digits",
            ),
            (
                "< frame 123 1.000000 112233445566778899 >",
                "the data is not up to 8 bytes of 2 hex digits",
            ),
            ("< frame 123 1.000000 GG >", "the data is not hex digits"),
            ("< hi there >", "takes no arguments"),
            ("< >", "empty"),
            (
                "< open >",
                "expected `< open BUS >`, BUS up to 16 characters",
            ),
        ];
        for (text, why) in cases {
            assert_eq!(parse(text), Err(malformed(text, why)), "{text}");
        }
        assert_eq!(
            parse("< subscribe 0 0 123 >"),
            Err(SocketcandError::Unknown {
                text: "< subscribe 0 0 123 >".into()
            })
        );
    }
}
