//! Scenario parsing and validation: arbitrary bytes load or fail with an error that starts
//! with the path, never a panic. Invalid UTF-8 goes through the lossy conversion (the file
//! loader refuses it before parsing).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let path = Path::new("fuzz/scenario.toml");
    if let Err(e) = fieldsim::scenario::load_str(&text, path) {
        assert!(e.to_string().starts_with("fuzz/scenario.toml"), "{e}");
    }
});
