//! The hand files: the first byte picks which one the rest replaces (even: the URDF, odd: the
//! tendon routing RON), the other is the shipped one. `HandModel::from_strings` gives a model
//! or an Err with a message, never a panic.
#![no_main]
use graspbench::hand::HandModel;
use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(rest);
    let (urdf, tendons) = if which % 2 == 0 {
        (&*text, common::TENDONS)
    } else {
        (common::URDF, &*text)
    };
    if let Err(e) = HandModel::from_strings(urdf, tendons) {
        common::check_message("HandModel::from_strings", &e);
    }
});
