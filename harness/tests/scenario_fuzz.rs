//! Mangled versions of a good scenario must give `Ok` or a located `Err`, never a panic.

use harness::scenario;
use proptest::prelude::*;

const GOOD: &str = include_str!("../../scenarios/full-cycle.yaml");

fn check(text: &str) {
    if let Err(e) = scenario::load_str("fuzz.yaml", text) {
        let line = e.to_string();
        assert!(line.starts_with("fuzz.yaml"), "{line}");
        let _ = format!("{:?}", miette::Report::new(e));
    }
}

#[test]
fn every_truncation_of_a_good_file_is_handled() {
    for (i, _) in GOOD.char_indices() {
        check(&GOOD[..i]);
    }
}

#[test]
fn every_line_removed_is_handled() {
    let lines: Vec<&str> = GOOD.lines().collect();
    for i in 0..lines.len() {
        let mut l = lines.clone();
        l.remove(i);
        check(&l.join("\n"));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn byte_edits_never_panic(
        edits in proptest::collection::vec((0usize..GOOD.len(), any::<u8>()), 1..8),
    ) {
        const ALPHABET: &[u8] = b" \n:-{}[],#\"'0123456789.abc!&*|>\t";
        let mut bytes = GOOD.as_bytes().to_vec();
        for (at, b) in edits {
            bytes[at] = ALPHABET[b as usize % ALPHABET.len()];
        }
        if let Ok(text) = String::from_utf8(bytes) {
            check(&text);
        }
    }

    #[test]
    fn random_text_never_panics(text in "\\PC{0,200}") {
        check(&text);
    }

    /// Tokens of the classes the validator tells apart (numbers YAML reads but the harness
    /// refuses, YAML 1.1 forms, aliases, tags, control characters) put anywhere in a good file.
    #[test]
    fn adversarial_tokens_never_panic(
        edits in proptest::collection::vec((0usize..GOOD.len(), 0usize..TOKENS.len()), 1..6),
    ) {
        let mut text = GOOD.to_owned();
        for (at, t) in edits {
            let at = (0..=at.min(text.len())).rev().find(|i| text.is_char_boundary(*i)).unwrap_or(0);
            text.insert_str(at, TOKENS[t]);
        }
        check(&text);
    }
}

const TOKENS: &[&str] = &[
    ".nan",
    "-.inf",
    "1e400",
    "18446744073709551616",
    "-1",
    "yes",
    "off",
    "1_0",
    "<<: ",
    "&a ",
    "*a",
    "!tag ",
    "!!str ",
    "\t",
    "\u{feff}",
    "\0",
    "\n---\n",
    "[[[[",
    "{",
    "\"",
    "\u{202e}",
    "~",
];
