//! `vocab.rs`: one enum per named value table and one struct of physical values per
//! message, so that code building frames names DBC things as Rust items.

use std::fmt::Write as _;

use can_dbc::{Dbc, Message, Signal, ValueType};
use heck::ToSnakeCase;

use crate::tables::{Table, num};

/// Signals the codec fills in itself (`codec::encode`), so no `Values` struct has them.
const E2E_SIGNALS: [&str; 2] = ["Counter", "Crc"];

/// Names the hand-written part of `can_protocol::vocab` takes.
const RESERVED: [&str; 2] = ["ValueTable", "MessageValues"];

/// The generated part of `can_protocol::vocab`.
pub fn vocab(dbc: &Dbc, tables: &[Table]) -> String {
    check_type_names(dbc, tables);
    let mut s = String::new();
    for t in tables {
        s.push_str(&table_enum(t));
    }
    for (index, m) in dbc.messages.iter().enumerate() {
        s.push_str(&values_struct(dbc, m, tables));
        s.push_str(&values_impls(index, m, tables));
    }
    s
}

/// How a signal appears in its message's `Values` struct.
enum Field<'a> {
    /// A named value table: its enum.
    Table(&'a str),
    /// A 1-bit signal without a table.
    Bool,
    /// Anything else: the physical value.
    Float,
}

impl Field<'_> {
    fn of<'a>(m: &Message, s: &Signal, tables: &'a [Table]) -> Field<'a> {
        match tables.iter().find(|t| t.is_used_by(&m.name, &s.name)) {
            Some(t) => Field::Table(&t.name),
            None if s.size == 1 => {
                let plain =
                    s.factor == 1.0 && s.offset == 0.0 && (num(&s.min), num(&s.max)) == (0.0, 1.0);
                assert!(
                    plain && matches!(s.value_type, ValueType::Unsigned),
                    "effector.dbc: {}.{} is 1 bit without a value table, so it becomes a bool: \
                     it must be unsigned, [0|1], with factor 1 and offset 0",
                    m.name,
                    s.name
                );
                Field::Bool
            }
            None => Field::Float,
        }
    }

    fn rust_type(&self) -> &str {
        match self {
            Field::Table(name) => name,
            Field::Bool => "bool",
            Field::Float => "f64",
        }
    }

    /// The expression of the signal's physical value for field `field`.
    fn physical(&self, field: &str) -> String {
        match self {
            Field::Table(_) => format!("f64::from(self.{field}.raw())"),
            Field::Bool => format!("f64::from(self.{field})"),
            Field::Float => format!("self.{field}"),
        }
    }
}

/// The signals of `m` a `Values` struct has, with their catalog index and field name.
fn value_signals(m: &Message) -> impl Iterator<Item = (usize, &Signal, String)> {
    m.signals
        .iter()
        .enumerate()
        .filter(|(_, s)| !E2E_SIGNALS.contains(&s.name.as_str()))
        .map(|(i, s)| (i, s, s.name.to_snake_case()))
}

/// `text` as doc-comment lines indented by `indent`.
fn doc(indent: &str, text: &str) -> String {
    text.lines()
        .map(|l| format!("{indent}/// {l}\n").replace("/// \n", "///\n"))
        .collect()
}

fn table_enum(t: &Table) -> String {
    let name = &t.name;
    let users: Vec<String> = t.users.iter().map(|(m, s)| format!("`{m}.{s}`")).collect();
    let mut s = doc(
        "",
        &format!(
            "Value table `{name}` of `effector.dbc`, used by {}.",
            if users.is_empty() {
                "no signal".to_string()
            } else {
                users.join(", ")
            }
        ),
    );
    s.push_str(
        "#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]\n#[repr(u8)]\n",
    );
    writeln!(s, "pub enum {name} {{").unwrap();
    let (mut all, mut from_raw, mut names) = (String::new(), String::new(), String::new());
    let mut name_list = String::new();
    for (raw, v) in &t.values {
        writeln!(
            s,
            "    /// `{v}` in the DBC, raw value {raw}.\n    {v} = {raw},"
        )
        .unwrap();
        writeln!(all, "        Self::{v},").unwrap();
        writeln!(from_raw, "            {raw} => Some(Self::{v}),").unwrap();
        writeln!(names, "            Self::{v} => {v:?},").unwrap();
        write!(name_list, "{v:?}, ").unwrap();
    }
    write!(
        s,
        r#"}}

impl ValueTable for {name} {{
    const TABLE: &'static str = {name:?};
    const ALL: &'static [Self] = &[
{all}    ];
    const NAMES: &'static [&'static str] = &[{name_list}];

    fn raw(self) -> u8 {{
        self as u8
    }}

    fn from_raw(raw: u8) -> Option<Self> {{
        match raw {{
{from_raw}            _ => None,
        }}
    }}

    fn name(self) -> &'static str {{
        match self {{
{names}        }}
    }}
}}

impl core::fmt::Display for {name} {{
    /// The DBC's name of the value.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {{
        f.write_str(self.name())
    }}
}}

"#,
    )
    .unwrap();
    s
}

/// `pub struct <Message>Values`, with one documented field per signal.
fn values_struct(dbc: &Dbc, m: &Message, tables: &[Table]) -> String {
    let name = &m.name;
    let mut s = doc(
        "",
        &format!(
            "Physical values of [`{name}`](crate::messages::{name}) (`{:#05x}`): every signal but\n\
             the counter and the CRC, which [`crate::encode`] fills in.\n\n{}",
            m.id.raw(),
            dbc.message_comment(m.id).unwrap_or("")
        ),
    );
    writeln!(
        s,
        "#[derive(Debug, Clone, Copy, PartialEq)]\npub struct {name}Values {{"
    )
    .unwrap();
    for (_, sig, field) in value_signals(m) {
        let kind = Field::of(m, sig, tables);
        let what = match kind {
            Field::Table(t) => format!("[`{t}`]"),
            Field::Bool => "1 bit, `true` = 1".to_string(),
            Field::Float => format!(
                "{} .. {} {}, step {}",
                num(&sig.min),
                num(&sig.max),
                sig.unit,
                sig.factor
            ),
        };
        let comment = dbc.signal_comment(m.id, &sig.name).unwrap_or("");
        let line = format!("`{}` ({}): {comment}", sig.name, what.trim_end());
        s.push_str(&doc("    ", line.trim_end()));
        writeln!(s, "    pub {field}: {},", kind.rust_type()).unwrap();
    }
    s.push_str("}\n\n");
    s
}

/// `impl MessageValues` (catalog index, physical value by signal index) and the inherent
/// `build` and `build_saturating`, so callers need not import the trait.
fn values_impls(index: usize, m: &Message, tables: &[Table]) -> String {
    let arms: String = value_signals(m)
        .map(|(i, sig, field)| {
            let value = Field::of(m, sig, tables).physical(&field);
            format!("            {i} => Some({value}),\n")
        })
        .collect();
    format!(
        r#"impl MessageValues for {name}Values {{
    const INDEX: usize = {index};

    fn physical(&self, signal: usize) -> Option<f64> {{
        match signal {{
{arms}            _ => None,
        }}
    }}
}}

impl {name}Values {{
    /// The message, each value checked against its DBC range: [`MessageValues::build`].
    pub fn build(&self) -> Result<Messages, OutOfRange> {{
        MessageValues::build(self)
    }}

    /// The message, each value first clamped into its DBC range:
    /// [`MessageValues::build_saturating`].
    pub fn build_saturating(&self) -> Messages {{
        MessageValues::build_saturating(self)
    }}
}}

"#,
        name = m.name
    )
}

/// Every type `vocab` defines has its own name.
fn check_type_names(dbc: &Dbc, tables: &[Table]) {
    let mut names: Vec<String> = RESERVED.iter().map(|n| n.to_string()).collect();
    names.extend(tables.iter().map(|t| t.name.clone()));
    names.extend(dbc.messages.iter().map(|m| format!("{}Values", m.name)));
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        panic!(
            "effector.dbc: can_protocol::vocab would define {} twice (a VAL_TABLE_ named like a \
             message's Values struct or like {RESERVED:?}); rename the table",
            w[0]
        );
    }
}
