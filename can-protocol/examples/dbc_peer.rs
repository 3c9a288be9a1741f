//! A line-oriented peer for cross-checking the codec against other DBC tools (cantools).
//!
//! `dbc_peer decode`: reads `ID#HEX` lines (candump's compact form), writes
//! `Name Signal=value …` lines with the physical values, or `error: …`.
//! `dbc_peer encode`: reads `Name Signal=value … [Counter=n]` lines, writes `ID#HEX`
//! lines sealed with counter and CRC, or `error: …`.

use std::io::{BufRead, Write};

use can_protocol::catalog;
use can_protocol::{CanFrame, codec, decode, encode};

fn decode_line(line: &str) -> Result<String, String> {
    let (id, hex) = line.split_once('#').ok_or("expected ID#HEX")?;
    let id = u16::from_str_radix(id.trim(), 16).map_err(|e| format!("bad id: {e}"))?;
    let hex = hex.trim();
    if hex.len() % 2 != 0 || hex.len() > 16 {
        return Err("bad payload".into());
    }
    let bytes: Vec<u8> = (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16))
        .collect::<Result<_, _>>()
        .map_err(|e| format!("bad payload: {e}"))?;
    let frame = CanFrame::standard(id, &bytes).ok_or("id out of range")?;
    let decoded = decode(&frame).map_err(|e| e.to_string())?;
    let mut out = decoded.message.name().to_string();
    for (s, v) in decoded.message.signals() {
        out.push_str(&format!(" {}={v:?}", s.name));
    }
    Ok(out)
}

fn encode_line(line: &str) -> Result<String, String> {
    let mut words = line.split_whitespace();
    let name = words.next().ok_or("empty line")?;
    let spec = catalog::message_by_name(name).ok_or_else(|| format!("unknown message {name}"))?;
    let mut values = Vec::new();
    for w in words {
        let (k, v) = w
            .split_once('=')
            .ok_or_else(|| format!("expected Signal=value, got {w}"))?;
        let v: f64 = v.parse().map_err(|e| format!("{k}: {e}"))?;
        values.push((k.to_string(), v));
    }
    let get = |n: &str| values.iter().find(|(k, _)| k == n).map(|(_, v)| *v);
    let counter = get("Counter").unwrap_or(0.0) as u8;
    let message = codec::build(spec, |s| {
        if s.name == "Counter" || s.name == "Crc" {
            None
        } else {
            get(s.name)
        }
    })
    .map_err(|e| e.to_string())?;
    let frame: CanFrame = encode(&message, counter).map_err(|e| e.to_string())?;
    let hex: String = frame.data8().iter().map(|b| format!("{b:02X}")).collect();
    Ok(format!("{:03X}#{hex}", spec.id))
}

fn main() -> std::process::ExitCode {
    let mode = std::env::args().nth(1).unwrap_or_default();
    let f = match mode.as_str() {
        "decode" => decode_line,
        "encode" => encode_line,
        _ => {
            eprintln!("usage: dbc_peer decode|encode < lines");
            return std::process::ExitCode::from(2);
        }
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for line in std::io::stdin().lock().lines() {
        let Ok(line) = line else { break };
        let reply = f(&line).unwrap_or_else(|e| format!("error: {e}"));
        if writeln!(out, "{reply}").is_err() {
            break;
        }
    }
    std::process::ExitCode::SUCCESS
}
