//! Names and literals of generated code.

use proc_macro2::TokenStream;

/// Generated statements' text as tokens, lexed by the compiler itself inside a proc macro
/// (`proc_macro2`'s own parse would first lex it again, in the macro's unoptimised build:
/// four fifths of the parse), by `proc_macro2` elsewhere (the snapshot tests). The text is
/// the macro's own, so it always lexes.
pub fn tokens(text: &str) -> TokenStream {
    if proc_macro::is_available() {
        let ts: proc_macro::TokenStream = text.parse().expect("generated code lexes");
        ts.into()
    } else {
        text.parse().expect("generated code lexes")
    }
}

/// A float literal without suffix (`1.5`, `-0.25`); callers pass finite values only (the
/// graph folds and validates its constants).
pub fn literal(x: f64) -> TokenStream {
    tokens(&literal_text(x))
}

/// [`literal`] as text: the digits `Literal::f64_unsuffixed` writes (Rust's shortest
/// round-trip decimal, with `.0` when it has no point), after a `-` when negative.
pub fn literal_text(x: f64) -> String {
    let mut s = x.abs().to_string();
    if !s.contains('.') {
        s.push_str(".0");
    }
    if x < 0.0 {
        s.insert(0, '-');
    }
    s
}

/// The constant-name form of a model name: `swing-ankle` -> `SWING_ANKLE`.
pub fn const_name(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.starts_with(|c: char| c.is_ascii_digit()) || s.is_empty() {
        s.insert(0, '_');
    }
    s
}

/// The type-name form of a model name: `biped4` -> `Biped4`, `my_robot` -> `MyRobot`.
pub fn type_name(name: &str) -> String {
    let mut s = String::new();
    for part in name.split(|c: char| !c.is_ascii_alphanumeric()) {
        let mut chars = part.chars();
        if let Some(first) = chars.next() {
            s.push(first.to_ascii_uppercase());
            s.extend(chars);
        }
    }
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, 'M');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use proc_macro2::Literal;
    use quote::quote;

    /// Against `proc_macro2`'s own literal, negated as a token.
    #[test]
    fn literal_text_writes_the_tokens_of_literal() {
        for x in [
            0.0f64,
            -0.0,
            1.0,
            -3.0,
            0.5,
            -0.25,
            1e-20,
            -1e300,
            0.1,
            9.81,
            123456789.0,
        ] {
            let lit = Literal::f64_unsuffixed(x.abs());
            let reference = if x < 0.0 { quote!(-#lit) } else { quote!(#lit) };
            assert_eq!(literal(x).to_string(), reference.to_string(), "{x}");
        }
    }
}
