//! Small input checks shared by the modules' validators; each module's error converts their
//! findings into its own variant (with its own message).

/// A slice does not have the length it must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LengthMismatch {
    /// Which argument or field.
    pub(crate) what: &'static str,
    /// The length it must have.
    pub(crate) expected: usize,
    /// The length it has.
    pub(crate) got: usize,
}

/// `Ok` if `got == expected`, else the [`LengthMismatch`] naming `what`.
pub(crate) fn check_len(
    what: &'static str,
    expected: usize,
    got: usize,
) -> Result<(), LengthMismatch> {
    if got == expected {
        Ok(())
    } else {
        Err(LengthMismatch {
            what,
            expected,
            got,
        })
    }
}

/// A number as error messages print it: plain for 1e-4 ≤ |v| < 1e4 (and 0, NaN, ±inf), else in
/// scientific notation, rounded to 4 significant digits either way — never the 309 digits of
/// `format!("{}", 1e308)`.
pub(crate) fn num(v: f64) -> String {
    num_with(v, 4)
}

/// [`num`] with `plain_digits` significant digits in the plain range (scientific notation
/// keeps 4).
pub(crate) fn num_with(v: f64, plain_digits: usize) -> String {
    let a = v.abs();
    let round = |digits: usize| -> f64 { format!("{v:.*e}", digits - 1).parse().unwrap_or(v) };
    if v == 0.0 || !v.is_finite() || (1e-4..1e4).contains(&a) {
        format!("{}", round(plain_digits))
    } else {
        format!("{:e}", round(4))
    }
}

/// [`num`] of each entry, as `[a, b, c]`.
pub(crate) fn nums(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| num(x)).collect();
    format!("[{}]", parts.join(", "))
}

/// Longest user string (in characters) an error message echoes in full.
pub(crate) const MAX_ECHO_CHARS: usize = 80;

/// A user string as error messages echo it: in full up to [`MAX_ECHO_CHARS`] characters,
/// else its first 60 and last 19 characters around an ellipsis (with the full length), so a
/// 300-character label does not flood the terminal but both of its ends stay recognisable.
pub(crate) fn shorten(s: &str) -> String {
    let n = s.chars().count();
    if n <= MAX_ECHO_CHARS {
        return s.to_string();
    }
    let head: String = s.chars().take(60).collect();
    let tail: String = s.chars().skip(n - 19).collect();
    format!("{head}…{tail} ({n} characters)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_strings_in_messages_are_bounded() {
        assert_eq!(num(1e308), "1e308");
        assert_eq!(num(-2.5e-300), "-2.5e-300");
        assert_eq!(num(0.123456789), "0.1235");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(nums(&[1.0, f64::INFINITY]), "[1, inf]");
        assert_eq!(shorten("abc"), "abc");
        let long = "x".repeat(300);
        let s = shorten(&long);
        assert!(
            s.chars().count() < 100 && s.contains('…') && s.contains("300"),
            "{s}"
        );
    }
}
