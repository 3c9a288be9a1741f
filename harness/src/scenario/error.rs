//! The one error type of the scenario layer: it names the file, line, column and key path, and
//! renders with miette as a labelled snippet with a hint.

use std::fmt;
use std::path::PathBuf;

use miette::{Diagnostic, LabeledSpan, NamedSource, SourceCode, SourceSpan};
use serde_saphyr::Location;

use super::text::escaped;
use recorder::files::FileError;

/// A location at `line` and `column` (1-based), for errors found outside the parser.
pub(crate) fn location(line: u64, column: u64) -> Location {
    let value = serde_json::json!({ "line": line, "column": column });
    serde_json::from_value(value).unwrap_or(Location::UNKNOWN)
}

/// What kind of mistake a scenario file has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// The file could not be read, or a path given to `discover` does not exist.
    Io,
    /// The text is not valid YAML.
    Syntax,
    /// A key that the mapping does not have.
    UnknownKey,
    /// A step kind that does not exist.
    UnknownStep,
    /// A value of the wrong type, or an unknown enum value (carcass, board, fault code, …).
    WrongType,
    /// A required key is missing.
    MissingKey,
    /// A value outside what is possible or meaningful.
    InvalidValue,
    /// A signal name that does not exist.
    UnknownSignal,
    /// `steps` is empty.
    EmptySteps,
    /// A number that is NaN or infinite, overflows its type, or is not a whole number where
    /// one is needed.
    InvalidNumber,
    /// A name or description that breaks its pattern or carries control characters.
    InvalidText,
    /// Settings that contradict each other (a lower bound above the upper, an expected
    /// failure its check can never report, …).
    Contradiction,
    /// The file is larger or deeper than the limits (bytes, YAML nodes, nesting, aliases).
    TooLarge,
    /// The file is not UTF-8 text.
    Encoding,
    /// A path that is not a regular file.
    NotAFile,
    /// Two scenarios of one run share a name, and so their recordings.
    DuplicateName,
    /// A `parameters:` entry, or a `$name` reference to one, that is wrong.
    Parameter,
}

impl ErrorKind {
    /// Stable diagnostic code, e.g. `scenario::unknown_key`.
    pub const fn code(self) -> &'static str {
        match self {
            ErrorKind::Io => "scenario::io",
            ErrorKind::Syntax => "scenario::syntax",
            ErrorKind::UnknownKey => "scenario::unknown_key",
            ErrorKind::UnknownStep => "scenario::unknown_step",
            ErrorKind::WrongType => "scenario::wrong_type",
            ErrorKind::MissingKey => "scenario::missing_key",
            ErrorKind::InvalidValue => "scenario::invalid_value",
            ErrorKind::UnknownSignal => "scenario::unknown_signal",
            ErrorKind::EmptySteps => "scenario::empty_steps",
            ErrorKind::InvalidNumber => "scenario::invalid_number",
            ErrorKind::InvalidText => "scenario::invalid_text",
            ErrorKind::Contradiction => "scenario::contradiction",
            ErrorKind::TooLarge => "scenario::too_large",
            ErrorKind::Encoding => "scenario::encoding",
            ErrorKind::NotAFile => "scenario::not_a_file",
            ErrorKind::DuplicateName => "scenario::duplicate_name",
            ErrorKind::Parameter => "scenario::parameter",
        }
    }
}

/// An invalid or unreadable scenario file.
///
/// `Display` is one line, `file:line:column: key.path: message`, for logs and JUnit; as a
/// miette `Diagnostic` it shows the snippet with the offending value underlined and the hint.
/// Boxed inside, so a `Result<_, ScenarioError>` stays one pointer wide.
#[derive(Debug)]
pub struct ScenarioError(Box<Inner>);

#[derive(Debug)]
struct Inner {
    kind: ErrorKind,
    file: String,
    line: u64,
    column: u64,
    key_path: String,
    message: String,
    help: Option<String>,
    source_code: Option<NamedSource<String>>,
    span: Option<SourceSpan>,
    io: Option<std::io::Error>,
}

impl ScenarioError {
    pub(crate) fn new(
        kind: ErrorKind,
        file: &str,
        text: &str,
        loc: Location,
        key_path: String,
        message: String,
        help: Option<String>,
    ) -> Self {
        let known = loc != Location::UNKNOWN && loc.line() > 0;
        let span = known.then(|| {
            let offset = loc
                .span()
                .byte_offset()
                .map(|b| b as usize)
                .unwrap_or_else(|| byte_offset_of(text, loc.line(), loc.column()));
            let offset = offset.min(text.len());
            let len = loc
                .span()
                .byte_len()
                .map(|l| l as usize)
                .filter(|l| *l > 0)
                .unwrap_or(1)
                .min(text.len() - offset);
            SourceSpan::new(offset.into(), len)
        });
        Self(Box::new(Inner {
            kind,
            file: file.to_owned(),
            line: if known { loc.line() } else { 0 },
            column: if known { loc.column() } else { 0 },
            key_path,
            message,
            help,
            source_code: Some(NamedSource::new(file, text.to_owned()).with_language("yaml")),
            span,
            io: None,
        }))
    }

    /// An error about a whole file (no line): `kind`, what is wrong and what to do.
    pub(crate) fn plain(kind: ErrorKind, file: &str, message: String, help: String) -> Self {
        Self(Box::new(Inner {
            kind,
            file: file.to_owned(),
            line: 0,
            column: 0,
            key_path: String::new(),
            message,
            help: Some(help),
            source_code: None,
            span: None,
            io: None,
        }))
    }

    /// A file that [`recorder::files::read_regular`] did not read.
    pub(crate) fn unread(e: FileError) -> Self {
        let file = escaped(&e.path().display().to_string());
        let (kind, help) = match &e {
            FileError::Io { .. } => (
                ErrorKind::Io,
                "check the path and its permissions".to_owned(),
            ),
            FileError::NotRegular { .. } => (
                ErrorKind::NotAFile,
                "give a scenario file (`*.yaml`) or a folder to search".to_owned(),
            ),
            FileError::TooLarge { .. } => (
                ErrorKind::TooLarge,
                "a scenario is a few kilobytes; split a longer one".to_owned(),
            ),
        };
        Self::plain(kind, &file, e.reason(), help)
    }

    pub(crate) fn io(path: PathBuf, message: &str, io: Option<std::io::Error>) -> Self {
        Self(Box::new(Inner {
            kind: ErrorKind::Io,
            file: escaped(&path.display().to_string()),
            line: 0,
            column: 0,
            key_path: String::new(),
            message: message.to_owned(),
            help: None,
            source_code: None,
            span: None,
            io,
        }))
    }

    /// The error as it is in case `label` of a parameterised file (`speed_mm_s=15`).
    pub(crate) fn in_case(mut self, label: &str) -> Self {
        self.0.message = format!("in case [{label}]: {}", self.0.message);
        self
    }

    /// The error as it is in a sequence file used from `site` (`scenario.yaml:12`).
    pub(crate) fn used_from(mut self, site: &str) -> Self {
        let used = format!("used from {site}");
        self.0.help = Some(match self.0.help.take() {
            Some(h) => format!("{h} ({used})"),
            None => used,
        });
        self
    }

    /// What went wrong.
    pub fn kind(&self) -> ErrorKind {
        self.0.kind
    }

    /// The file (or the name given to `load_str`), as given.
    pub fn file(&self) -> &str {
        &self.0.file
    }

    /// 1-based line, 0 if unknown.
    pub fn line(&self) -> u64 {
        self.0.line
    }

    /// 1-based column (in characters), 0 if unknown.
    pub fn column(&self) -> u64 {
        self.0.column
    }

    /// Key path to the offending value, e.g. `steps[3].grasp.stroke_mm`; empty for the
    /// document root and for YAML syntax errors.
    pub fn key_path(&self) -> &str {
        &self.0.key_path
    }

    /// What is wrong, a lowercase fragment.
    pub fn message(&self) -> &str {
        &self.0.message
    }

    /// How to fix it.
    pub fn help(&self) -> Option<&str> {
        self.0.help.as_deref()
    }
}

fn byte_offset_of(text: &str, line: u64, column: u64) -> usize {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i as u64 + 1 == line {
            return offset
                + l.char_indices()
                    .nth(column.saturating_sub(1) as usize)
                    .map_or(l.len(), |(b, _)| b);
        }
        offset += l.len();
    }
    text.len()
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0.file)?;
        if self.0.line > 0 {
            write!(f, ":{}:{}", self.0.line, self.0.column)?;
        }
        if !self.0.key_path.is_empty() {
            write!(f, ": {}", self.0.key_path)?;
        }
        write!(f, ": {}", self.0.message)?;
        if let Some(io) = &self.0.io {
            write!(f, ": {io}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.io.as_ref().map(|e| e as _)
    }
}

impl Diagnostic for ScenarioError {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.0.kind.code()))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.0
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.0.span?;
        self.0.source_code.as_ref().map(|s| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let span = self.0.span?;
        let label = if self.0.key_path.is_empty() {
            "here".to_owned()
        } else {
            self.0.key_path.clone()
        };
        Some(Box::new(std::iter::once(LabeledSpan::new_with_span(
            Some(label),
            span,
        ))))
    }
}
