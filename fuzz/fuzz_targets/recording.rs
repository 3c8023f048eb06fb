//! Recording files: any text parses to a recording or an error, and a
//! parsed recording decodes without panicking.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(rec) = chahan::recording::parse(std::path::Path::new("fuzz.jsonl"), text) {
            let _ = chahan::recording::decode_samples(&rec);
        }
    }
});
