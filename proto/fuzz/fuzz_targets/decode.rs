//! Any byte string must decode to a message or to an error, never a panic,
//! and whatever decodes must encode again and decode to the same message.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(msg) = hapf_proto::wire::decode(data) {
        let again = hapf_proto::wire::encode(&msg).expect("a decoded message encodes");
        assert_eq!(hapf_proto::wire::decode(&again).ok(), Some(msg));
    }
});
