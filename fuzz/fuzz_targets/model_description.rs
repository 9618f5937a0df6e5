//! Arbitrary text into the modelDescription.xml reader. Whatever it accepts must survive validation and a
//! write/read round trip: the written XML must parse again and write back to the same text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use model_description::ModelDescription;

fuzz_target!(|text: &str| {
    let Ok(md) = ModelDescription::from_xml(text) else {
        return;
    };
    let _ = md.validate();
    let written = md.to_xml();
    let again = match ModelDescription::from_xml(&written) {
        Ok(again) => again,
        Err(e) => panic!("the writer produced XML its own reader rejects: {e}\n{written}"),
    };
    assert_eq!(
        again.to_xml(),
        written,
        "write/read/write is not a fixed point"
    );
});
