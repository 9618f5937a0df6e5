//! Arbitrary bytes into the FMU-state deserializer of the plant (`fmi2DeSerializeFMUstate` minus the pointers).
//!
//! Raw bytes almost never get past the magic and the checksum, so the first byte selects a mode: even = the
//! bytes as they are; odd = the rest wrapped in a valid envelope (magic, version, the plant's GUID, checksum), so
//! that the payload parser and the model's `load_state` see arbitrary input too. Either way deserialize must
//! return `Err` or a state that serializes back to a buffer which deserializes again to the same bytes.
#![no_main]

use fmi2_export::codec::{StateWriter, fnv1a64};
use fmi2_export::{CoSimModel, snapshot};
use fmu_plant::fmu::HydraulicRobotFmu;
use libfuzzer_sys::fuzz_target;

fn envelope(guid: &str, payload: &[u8]) -> Vec<u8> {
    let mut w = StateWriter::new();
    for &b in b"HYDROARM" {
        w.u8(b);
    }
    w.u32(1);
    w.bytes(guid.as_bytes());
    w.bytes(payload);
    w.u64(fnv1a64(payload));
    w.into_bytes()
}

fuzz_target!(|data: &[u8]| {
    let guid = HydraulicRobotFmu::INFO.guid();
    let bytes = match data.split_first() {
        Some((mode, rest)) if mode % 2 == 1 => envelope(&guid, rest),
        _ => data.to_vec(),
    };
    let Ok(core) = snapshot::deserialize::<HydraulicRobotFmu>(&bytes, &guid) else {
        return;
    };
    let written = snapshot::serialize(&core, &guid);
    let again = snapshot::deserialize::<HydraulicRobotFmu>(&written, &guid)
        .unwrap_or_else(|e| panic!("a state written by serialize is rejected: {e}"));
    assert_eq!(
        snapshot::serialize(&again, &guid),
        written,
        "serialize/deserialize is not a fixed point"
    );
});
