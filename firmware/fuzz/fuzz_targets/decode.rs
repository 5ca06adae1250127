//! Feeds arbitrary bytes to the link's decoder and receiver. Any frame the
//! decoder accepts must re-encode to a frame that decodes to the same kind,
//! sequence number and payload, and any message decoded from it must
//! re-encode to the same payload. Nothing may panic; a failed `assert!` is a
//! finding.
//!
//! Run (from `firmware/fuzz/`; `seeds/decode/` holds valid wire captures that
//! get the fuzzer past the CRC):
//! `mkdir -p corpus/decode && RUSTC_BOOTSTRAP=1 cargo fuzz run decode corpus/decode seeds/decode`.

#![no_main]

use firmware::link::{Decoder, MAX_ENCODED, MAX_PAYLOAD, Message, Receiver, encode_frame};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut decoder = Decoder::new();
    let mut rest = data;
    while !rest.is_empty() {
        let (n, event) = decoder.feed(rest);
        rest = rest.get(n..).unwrap_or(&[]);
        let Some(Ok(frame)) = event else { continue };
        let mut wire = [0u8; MAX_ENCODED];
        let encoded = encode_frame(frame.kind, frame.seq, frame.payload, &mut wire);
        assert!(encoded.is_ok(), "an accepted frame does not re-encode: {encoded:?}");
        let Ok(len) = encoded else { return };
        let mut again = Decoder::new();
        let (used, event) = again.feed(wire.get(..len).unwrap_or(&[]));
        assert_eq!(used, len);
        assert!(
            matches!(event, Some(Ok(g)) if (g.kind, g.seq, g.payload) == (frame.kind, frame.seq, frame.payload)),
            "re-encoded frame decodes differently: {event:?}"
        );
        if let Ok(message) = Message::decode(&frame) {
            let mut payload = [0u8; MAX_PAYLOAD];
            let k = message.encode_payload(&mut payload);
            assert_eq!(k.map(|k| payload.get(..k) == Some(frame.payload)), Ok(true));
        }
    }
    // The whole receiver too, with a clock that moves with the input.
    let mut rx = Receiver::new(1_000);
    for (i, &b) in data.iter().enumerate() {
        let _ = rx.push(b, i as u64);
        let _ = rx.poll(i as u64);
    }
    assert!(rx.stats().garbage_bytes as usize <= data.len());
});
