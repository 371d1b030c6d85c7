//! The scenario loader on arbitrary text: it must return a scenario or a `ScenarioError`
//! (never panic, hang or allocate without bound). A scenario it accepts must draw its
//! `[vary]` values for a seed (or refuse with a `VaryError`), and the world must accept
//! what the loader accepted: the loader's ranges and the world's checks come from one
//! table (issue 12 item 4), so a world error here is a finding, reported as a panic.
#![no_main]

use fieldsim::scenario::load_str;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(s) = load_str(text, Path::new("fuzz.toml")) else {
        return;
    };
    // an error's rendering names file, line and key; it must not panic either
    for seed in [1, 2] {
        match s.for_seed(seed, fieldsim::boundary::world_root(seed)) {
            Ok(drawn) => {
                if let Err(e) =
                    sim::World::new(drawn.world.clone(), fieldsim::boundary::world_root(seed))
                {
                    panic!("the loader accepted what the world refuses: {e}\n{text}");
                }
            }
            Err(e) => {
                let _ = e.to_string();
            }
        }
    }
});
