//! Fuzz target of the preset parser (docs/testing.md): on any UTF-8 text `Preset::from_toml`
//! returns without panicking; a preset it accepts passes `validate()`, and its `to_toml()` is
//! read back to the same text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pendulab::preset::Preset;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(p) = Preset::from_toml("fuzz", text, "fuzz.toml") else {
        return;
    };
    p.validate()
        .expect("from_toml accepted a preset validate() refuses");
    let written = p.to_toml();
    let again = Preset::from_toml("fuzz", &written, "written.toml")
        .expect("to_toml wrote a preset from_toml refuses");
    assert_eq!(again.to_toml(), written, "to_toml does not round-trip");
});
