//! Scenario RON from raw bytes (invalid UTF-8 replaced): parse, validate, and synthesize.
#![no_main]
use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| {
    let src = String::from_utf8_lossy(data);
    common::check_scenario(&src, &common::root().join("scenarios/fuzz.ron"));
});
