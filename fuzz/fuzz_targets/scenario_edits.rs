//! Structure-aware scenario fuzzing: a shipped scenario with a few edits, each either a value
//! spliced over one of its numeric literals (0, -0, 1e308, 1e-310, NaN, ±inf, huge integers,
//! arbitrary numbers) or a token spliced at a byte offset. With no edits the scenario must be
//! accepted.
#![no_main]
use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;

mod common;

#[derive(Arbitrary, Debug)]
struct Input {
    seed: u8,
    edits: Vec<Edit>,
}

#[derive(Arbitrary, Debug)]
enum Edit {
    /// Replace the `index`-th numeric literal (mod their count) with `value`.
    Number { index: u16, value: Value },
    /// Replace `len` bytes at `offset` (mod the length) with `token`.
    Splice { offset: u16, len: u8, token: Token },
}

#[derive(Arbitrary, Debug)]
enum Value {
    Zero,
    NegZero,
    IntZero,
    Huge,
    Overflow,
    Subnormal,
    Nan,
    Inf,
    NegInf,
    HugeInt,
    NegHugeInt,
    NegOne,
    Tiny,
    Int(i64),
    Float(f64),
    Decimal { mantissa: i32, exp: i16 },
}

impl Value {
    fn text(&self) -> String {
        match self {
            Value::Zero => "0.0".into(),
            Value::NegZero => "-0.0".into(),
            Value::IntZero => "0".into(),
            Value::Huge => "1e308".into(),
            Value::Overflow => "1e999".into(),
            Value::Subnormal => "1e-310".into(),
            Value::Nan => "NaN".into(),
            Value::Inf => "inf".into(),
            Value::NegInf => "-inf".into(),
            Value::HugeInt => "18446744073709551616".into(),
            Value::NegHugeInt => "-9223372036854775809".into(),
            Value::NegOne => "-1".into(),
            Value::Tiny => "1e-12".into(),
            Value::Int(i) => i.to_string(),
            Value::Float(f) => format!("{f:?}"),
            Value::Decimal { mantissa, exp } => format!("{mantissa}e{}", exp % 400),
        }
    }
}

#[derive(Arbitrary, Debug)]
enum Token {
    Delete,
    Open,
    Close,
    Comma,
    None,
    Some,
    EmptyList,
    Quote,
    Number(Value),
    Text(String),
}

impl Token {
    fn text(&self) -> String {
        match self {
            Token::Delete => String::new(),
            Token::Open => "(".into(),
            Token::Close => ")".into(),
            Token::Comma => ",".into(),
            Token::None => "None".into(),
            Token::Some => "Some(".into(),
            Token::EmptyList => "[]".into(),
            Token::Quote => "\"".into(),
            Token::Number(v) => v.text(),
            Token::Text(s) => s.chars().take(32).collect(),
        }
    }
}

/// Byte ranges of the numeric literals outside strings and comments.
fn numbers(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
            }
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            c if (c.is_ascii_digit()
                || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)))
                && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) =>
            {
                let start = i;
                i += 1;
                while i < b.len()
                    && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'.' | b'_' | b'+' | b'-'))
                {
                    i += 1;
                }
                out.push((start, i));
            }
            _ => i += 1,
        }
    }
    out
}

fn floor_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fuzz_target!(|input: Input| {
    let (name, seed) = common::SCENARIOS[input.seed as usize % common::SCENARIOS.len()];
    let path = common::root().join(format!("scenarios/{name}.ron"));
    let mut src = seed.to_string();
    for edit in input.edits.iter().take(8) {
        match edit {
            Edit::Number { index, value } => {
                let nums = numbers(&src);
                if nums.is_empty() {
                    continue;
                }
                let (a, b) = nums[*index as usize % nums.len()];
                src.replace_range(a..b, &value.text());
            }
            Edit::Splice { offset, len, token } => {
                let a = floor_boundary(&src, *offset as usize % (src.len() + 1));
                let b = floor_boundary(&src, a + *len as usize % 8);
                src.replace_range(a..b, &token.text());
            }
        }
    }
    let accepted = common::check_scenario(&src, &path);
    if input.edits.is_empty() {
        assert!(accepted, "the shipped scenario {name} is rejected");
    }
});
