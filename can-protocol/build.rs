//! Generates the codec from `effector.dbc`, the protocol's single source of truth.
//!
//! These files land in `OUT_DIR`:
//! - `messages.rs`: one typed struct per message (dbc-codegen), with range-checked
//!   constructors, value-table enums and `embedded_can::Frame` impls;
//! - `catalog.rs`: a static, allocation-free description of every message and signal
//!   (ID, sender, cycle time, bit layout, scale, range, unit, value names) for code that
//!   works on signals by name: recorders, docs, the harness's bus checks;
//! - `dispatch.rs`: ID, name and raw signal access on `Messages` by catalog index;
//! - `vocab.rs`: one enum per named value table (`VAL_TABLE_`) and one struct of physical
//!   values per message, for code that builds frames with names checked by the compiler;
//! - `message_table.md`: the protocol's table for the crate docs and the README.

use std::fmt::Write as _;
use std::path::PathBuf;

use can_dbc::{AttributeValue, ByteOrder, Dbc, Message, MessageId, Signal, ValueType};

#[path = "build/tables.rs"]
mod tables;
#[path = "build/vocab.rs"]
mod vocab;

use tables::{Table, num};

const DBC_PATH: &str = "effector.dbc";

fn main() {
    println!("cargo:rerun-if-changed={DBC_PATH}");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let text = std::fs::read_to_string(DBC_PATH).expect("can-protocol/effector.dbc is readable");

    dbc_codegen::Config::builder()
        .dbc_name(DBC_PATH)
        .dbc_content(&text)
        .impl_debug(dbc_codegen::FeatureConfig::Always)
        .impl_error(dbc_codegen::FeatureConfig::Always)
        .build()
        .write_to_file(out.join("messages.rs"))
        .expect("dbc-codegen accepts effector.dbc");

    let dbc = Dbc::try_from(text.as_str()).expect("effector.dbc parses");
    let tables = tables::named_tables(&dbc).unwrap_or_else(|e| panic!("effector.dbc: {e}"));
    let files = [
        ("catalog.rs", catalog(&dbc, &tables)),
        ("message_table.md", message_table(&dbc)),
        ("dispatch.rs", dispatch(&dbc)),
        ("vocab.rs", vocab::vocab(&dbc, &tables)),
    ];
    for (name, content) in files {
        std::fs::write(out.join(name), content).expect("OUT_DIR is writable");
    }
}

/// `impl Messages`: ID, name, payload and raw signal access by catalog index, over the
/// generated typed accessors, so no hand-written list of messages can fall behind the DBC.
fn dispatch(dbc: &Dbc) -> String {
    use heck::ToSnakeCase;
    let mut s = String::new();
    let arms = |f: &dyn Fn(usize, &str) -> String| -> String {
        dbc.messages
            .iter()
            .enumerate()
            .map(|(i, m)| f(i, &m.name))
            .collect::<Vec<_>>()
            .join("\n")
    };
    writeln!(s, "impl Messages {{").unwrap();
    writeln!(s, "    /// The 11-bit CAN ID of this message.").unwrap();
    writeln!(s, "    pub fn id(&self) -> u16 {{ self.spec().id }}").unwrap();
    writeln!(s, "    /// The message's name in the DBC.").unwrap();
    writeln!(
        s,
        "    pub fn name(&self) -> &'static str {{ self.spec().name }}"
    )
    .unwrap();
    writeln!(s, "    /// Its entry in [`crate::catalog::MESSAGES`].").unwrap();
    writeln!(s, "    pub fn spec(&self) -> &'static crate::catalog::MessageSpec {{ &crate::catalog::MESSAGES[self.index()] }}").unwrap();
    writeln!(s, "    /// Its index in [`crate::catalog::MESSAGES`].").unwrap();
    writeln!(s, "    pub fn index(&self) -> usize {{ match self {{").unwrap();
    writeln!(
        s,
        "{}",
        arms(&|i, n| format!("        Self::{n}(_) => {i},"))
    )
    .unwrap();
    writeln!(s, "    }} }}").unwrap();
    writeln!(
        s,
        "    /// The 8 payload bytes as they are (counter and CRC included)."
    )
    .unwrap();
    writeln!(s, "    pub fn raw(&self) -> &[u8; 8] {{ match self {{").unwrap();
    writeln!(
        s,
        "{}",
        arms(&|_, n| format!("        Self::{n}(m) => m.raw(),"))
    )
    .unwrap();
    writeln!(s, "    }} }}").unwrap();
    writeln!(
        s,
        "    /// Raw value of signal `signal` (index into the spec's signals), sign-extended."
    )
    .unwrap();
    writeln!(
        s,
        "    pub fn raw_signal(&self, signal: usize) -> Option<i64> {{ match self {{"
    )
    .unwrap();
    for m in &dbc.messages {
        writeln!(s, "        Self::{}(m) => match signal {{", m.name).unwrap();
        for (j, sig) in m.signals.iter().enumerate() {
            writeln!(
                s,
                "            {j} => Some(m.{}_raw_val() as i64),",
                sig.name.to_snake_case()
            )
            .unwrap();
        }
        writeln!(s, "            _ => None,\n        }},").unwrap();
    }
    writeln!(s, "    }} }}").unwrap();
    writeln!(
        s,
        "    /// Sets the raw value of signal `signal`; `false` if there is no such signal."
    )
    .unwrap();
    writeln!(
        s,
        "    pub fn set_raw_signal(&mut self, signal: usize, raw: i64) -> bool {{ match self {{"
    )
    .unwrap();
    for m in &dbc.messages {
        writeln!(s, "        Self::{}(m) => match signal {{", m.name).unwrap();
        for (j, sig) in m.signals.iter().enumerate() {
            writeln!(
                s,
                "            {j} => {{ m.set_{}_raw_val(raw as _); true }}",
                sig.name.to_snake_case()
            )
            .unwrap();
        }
        writeln!(s, "            _ => false,\n        }},").unwrap();
    }
    writeln!(s, "    }} }}").unwrap();
    writeln!(s, "}}").unwrap();
    s
}

/// The datasheet table of the protocol, in Markdown, for the crate docs and the README.
fn message_table(dbc: &Dbc) -> String {
    let mut s = String::new();
    writeln!(
        s,
        "| ID | Message | Sender | Cycle | Signal | Bits | Scale | Range | Unit |"
    )
    .unwrap();
    writeln!(s, "|---|---|---|---|---|---|---|---|---|").unwrap();
    for m in &dbc.messages {
        let cycle = match attr_u32(dbc, m.id, "GenMsgCycleTime") {
            0 => "event".to_string(),
            ms => format!("{ms} ms"),
        };
        for (i, sig) in m.signals.iter().enumerate() {
            let head = if i == 0 {
                format!(
                    "| `0x{:03X}` | **{}** | {} | {} ",
                    m.id.raw(),
                    m.name,
                    m.transmitter.as_deref().unwrap_or(""),
                    cycle
                )
            } else {
                "| | | | ".to_string()
            };
            let values = match dbc.value_descriptions_for_signal(m.id, &sig.name) {
                Some(vs) => {
                    let names: Vec<String> = vs
                        .iter()
                        .map(|v| format!("{}={}", v.id, v.description))
                        .collect();
                    format!(" ({})", names.join(", "))
                }
                None => String::new(),
            };
            writeln!(
                s,
                "{head}| `{}`{values} | {}..{} | {}{} | {} .. {} | {} |",
                sig.name,
                sig.start_bit,
                sig.start_bit + sig.size - 1,
                sig.factor,
                if matches!(sig.value_type, ValueType::Signed) {
                    " signed"
                } else {
                    ""
                },
                num(&sig.min),
                num(&sig.max),
                sig.unit
            )
            .unwrap();
        }
    }
    s
}

fn attr_u32(dbc: &Dbc, id: MessageId, name: &str) -> u32 {
    match dbc.resolved_message_attribute(id, name) {
        Some(AttributeValue::Uint(u)) => *u as u32,
        Some(AttributeValue::Int(i)) => *i as u32,
        Some(AttributeValue::Double(d)) => *d as u32,
        _ => 0,
    }
}

fn catalog(dbc: &Dbc, tables: &[Table]) -> String {
    let mut s = String::new();
    let bitrate = match dbc
        .attribute_values_database
        .iter()
        .find(|a| a.name == "Baudrate")
    {
        Some(a) => match &a.value {
            AttributeValue::Uint(u) => *u,
            AttributeValue::Int(i) => *i as u64,
            AttributeValue::Double(d) => *d as u64,
            AttributeValue::String(_) => panic!("Baudrate must be a number"),
        },
        None => panic!("effector.dbc must set the network attribute Baudrate"),
    };
    writeln!(
        s,
        "/// Bus bitrate the design assumes, from the DBC's `Baudrate` attribute."
    )
    .unwrap();
    writeln!(s, "pub const BITRATE_BIT_S: u32 = {bitrate};").unwrap();
    writeln!(
        s,
        "/// Every message and signal of `effector.dbc`, in DBC order."
    )
    .unwrap();
    writeln!(s, "pub static MESSAGES: &[MessageSpec] = &[").unwrap();
    for m in &dbc.messages {
        let id = m.id;
        let raw_id = id.raw();
        let cycle = attr_u32(dbc, id, "GenMsgCycleTime");
        let sender = m.transmitter.clone().unwrap_or_default();
        let comment = dbc.message_comment(id).unwrap_or("");
        writeln!(
            s,
            "    MessageSpec {{ id: {raw_id:#05x}, name: {:?}, sender: {sender:?}, dlc: {}, cycle_time_ms: {cycle}, comment: {comment:?}, signals: &[",
            m.name, m.size
        )
        .unwrap();
        for sig in &m.signals {
            s.push_str(&signal_spec(dbc, m, sig, tables));
        }
        writeln!(s, "    ] }},").unwrap();
    }
    writeln!(s, "];").unwrap();
    s
}

/// One `SignalSpec` line of the catalog.
fn signal_spec(dbc: &Dbc, m: &Message, sig: &Signal, tables: &[Table]) -> String {
    assert!(
        matches!(sig.byte_order, ByteOrder::LittleEndian),
        "{}.{}: the protocol uses Intel byte order only",
        m.name,
        sig.name
    );
    let signed = matches!(sig.value_type, ValueType::Signed);
    let values: Vec<String> = match dbc.value_descriptions_for_signal(m.id, &sig.name) {
        Some(vs) => vs
            .iter()
            .map(|v| format!("({}, {:?})", v.id, v.description))
            .collect(),
        None => Vec::new(),
    };
    let table = match tables.iter().find(|t| t.is_used_by(&m.name, &sig.name)) {
        Some(t) => format!("Some({:?})", t.name),
        None => "None".to_string(),
    };
    let sc = dbc.signal_comment(m.id, &sig.name).unwrap_or("");
    format!(
        "        SignalSpec {{ name: {:?}, start_bit: {}, size_bits: {}, signed: {signed}, factor: {:?}, offset: {:?}, min: {:?}, max: {:?}, unit: {:?}, comment: {sc:?}, values: &[{}], table: {table} }},\n",
        sig.name,
        sig.start_bit,
        sig.size,
        sig.factor,
        sig.offset,
        num(&sig.min),
        num(&sig.max),
        sig.unit,
        values.join(", ")
    )
}
