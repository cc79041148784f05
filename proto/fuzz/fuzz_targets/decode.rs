//! Fuzzes the wire decoder: any bytes decode to a message or an error,
//! never a panic; an accepted message round-trips.
#![no_main]

use hapf_proto::wire::{decode, encode};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(msg) = decode(data) {
        let bytes = encode(&msg).expect("a decoded message encodes");
        let again = decode(&bytes).expect("an encoded message decodes");
        assert_eq!(encode(&again).ok(), Some(bytes));
    }
});
