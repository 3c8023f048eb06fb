//! Input reports: the pure decoder and the stateful one, on any bytes.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = wiimote::protocol::decode_input(data);
    let (block, reports) = data.split_at(data.len().min(32));
    let mut d = wiimote::Decoder::new(block, Some(block), None);
    for (i, chunk) in reports.chunks(22).enumerate() {
        let _ = d.feed(i as f64 * 0.01, chunk);
    }
});
