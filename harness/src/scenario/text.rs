//! Text a scenario carries into reports, thread names and file names: its `name` (a pattern)
//! and `description` (no control characters), and [`shown`], which escapes whatever of a
//! file's text an error message repeats, so that no file can forge a report line.

/// The pattern of scenario names: lowercase letters, digits, `.`, `_`, `-`, starting and
/// ending with a letter or digit, 1 to 64 characters (the name becomes the recording's file
/// name and a thread's name).
pub const NAME_PATTERN: &str = "^[a-z0-9](?:[a-z0-9._-]{0,62}[a-z0-9])?$";

/// Longest scenario name, characters.
pub const NAME_MAX_CHARS: usize = 64;

/// Longest description, characters (the shipped ones are about 400).
pub const DESCRIPTION_MAX_CHARS: usize = 2000;

/// The characters no text may carry: C0 and C1 controls (newline and tab included), the
/// Unicode line and paragraph separators and the bidirectional overrides, as a regular
/// expression class body.
pub const FORBIDDEN_CLASS: &str =
    "\\u0000-\\u001f\\u007f-\\u009f\\u2028\\u2029\\u202a-\\u202e\\u2066-\\u2069";

/// Whether `c` may not appear in a scenario's text.
pub fn forbidden(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{2028}' | '\u{2029}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// The pattern of step names (`name:` on a step or a `repeat`), as the schema states it
/// (equivalent to [`step_name_problem`]): 1 to [`NAME_MAX_CHARS`] characters on one line,
/// no `"` (reports quote the name), not starting or ending with a space.
pub fn step_name_pattern() -> String {
    format!("^[^{FORBIDDEN_CLASS}\" ](?:[^{FORBIDDEN_CLASS}\"]{{0,62}}[^{FORBIDDEN_CLASS}\" ])?$")
}

/// Why `name` is not a step name, if it is not.
pub fn step_name_problem(name: &str) -> Option<String> {
    if let Some(problem) = length_problem("the step name", name) {
        return Some(problem);
    }
    if let Some(c) = name.chars().find(|&c| forbidden(c) || c == '"') {
        return Some(format!("the step name contains {}", describe_char(c)));
    }
    if name.starts_with(' ') || name.ends_with(' ') {
        return Some("the step name starts or ends with a space".to_owned());
    }
    None
}

/// Why `name` (`what`: "the name") is empty or longer than [`NAME_MAX_CHARS`], if it is.
fn length_problem(what: &str, name: &str) -> Option<String> {
    let chars = name.chars().count();
    if chars == 0 {
        Some(format!("{what} is empty"))
    } else if chars > NAME_MAX_CHARS {
        Some(format!(
            "{what} has {chars} characters, limit {NAME_MAX_CHARS}"
        ))
    } else {
        None
    }
}

/// The whitespace a description may start and end with (a folded `>` block ends in a newline).
const EDGE: [char; 4] = [' ', '\t', '\n', '\r'];

/// The pattern of descriptions, as the schema states it (equivalent to [`description`]).
pub fn description_pattern() -> String {
    format!(
        "^[\\t\\n\\r ]*[^{FORBIDDEN_CLASS} ](?:[^{FORBIDDEN_CLASS}]*[^{FORBIDDEN_CLASS} ])?[\\t\\n\\r ]*$"
    )
}

/// Why `name` is not a scenario name, if it is not.
pub fn name_problem(name: &str) -> Option<String> {
    if let Some(problem) = length_problem("the name", name) {
        return Some(problem);
    }
    if let Some(c) = name
        .chars()
        .find(|c| !matches!(c, 'a'..='z' | '0'..='9' | '.' | '_' | '-'))
    {
        return Some(format!("the name contains {}", describe_char(c)));
    }
    let edge = |c: Option<char>| c.is_some_and(|c| c.is_ascii_lowercase() || c.is_ascii_digit());
    if !edge(name.chars().next()) || !edge(name.chars().last()) {
        return Some("the name must start and end with a letter or digit".to_owned());
    }
    None
}

/// The description as reports show it (trimmed), or why it cannot be one.
pub fn description(raw: &str) -> Result<&str, String> {
    let chars = raw.chars().count();
    if chars > DESCRIPTION_MAX_CHARS {
        return Err(format!(
            "the description has {chars} characters, limit {DESCRIPTION_MAX_CHARS}"
        ));
    }
    let t = raw.trim_matches(EDGE);
    if t.is_empty() {
        return Err("`description` is empty".to_owned());
    }
    match t.chars().find(|c| forbidden(*c)) {
        Some(c) => Err(format!("the description contains {}", describe_char(c))),
        None => Ok(t),
    }
}

/// A character for a message: `` `x` ``, or its code point when it is not printable.
fn describe_char(c: char) -> String {
    if forbidden(c) {
        format!("the control character U+{:04X}", c as u32)
    } else if c.is_whitespace() {
        format!("the space character U+{:04X}", c as u32)
    } else {
        format!("`{c}`")
    }
}

/// `s` with its forbidden characters escaped (`\n`, `\u{0}`), whole: for paths.
pub fn escaped(s: &str) -> String {
    s.chars()
        .flat_map(|c| {
            let esc: Vec<char> = if forbidden(c) {
                c.escape_default().collect()
            } else {
                vec![c]
            };
            esc
        })
        .collect()
}

/// `s` as an error message may repeat it: forbidden characters escaped (`\n`, `\u{0}`),
/// cut to 80 characters.
pub fn shown(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i == 80 {
            out.push('…');
            break;
        }
        if forbidden(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_kebab_case_ascii() {
        for good in ["full-cycle", "a", "over-rotation.v2", "x_1", "0"] {
            assert_eq!(name_problem(good), None, "{good}");
        }
        for bad in [
            "",
            "Full",
            "-x",
            "x-",
            "a b",
            "a\0b",
            "a\nb",
            "é",
            &"a".repeat(65),
        ] {
            assert!(name_problem(bad).is_some(), "{bad:?}");
        }
    }

    #[test]
    fn descriptions_are_one_line_of_text() {
        assert_eq!(description("  Folded text.\n"), Ok("Folded text."));
        assert!(description("two\nlines").is_err());
        assert!(description("nul\0").is_err());
        assert!(description(" \n ").is_err());
        assert!(description("bidi \u{202e}txt").is_err());
    }

    #[test]
    fn shown_escapes_what_could_forge_a_line() {
        assert_eq!(shown("a\nPASS"), "a\\nPASS");
        assert_eq!(shown("\0"), "\\u{0}");
        assert_eq!(shown(&"x".repeat(100)).chars().count(), 81);
    }
}
