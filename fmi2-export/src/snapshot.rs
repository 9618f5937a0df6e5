//! The serialized form of an FMU state.
//!
//! Layout (little-endian): magic `HYDROARM`, format version (u32), GUID (length-prefixed UTF-8),
//! payload (length-prefixed), FNV-1a checksum of the payload (u64). The payload holds the machine
//! state, the experiment setup, the clock, the value store and the model's own state. Reading checks
//! every length, the GUID and the checksum, so a truncated, foreign or random buffer is rejected.

use crate::CoSimModel;
use crate::codec::{StateError, StateReader, StateWriter, fnv1a64};
use crate::instance::{Clock, Core, Setup};
use crate::machine::State;
use crate::values::Values;

const MAGIC: &[u8; 8] = b"HYDROARM";
const FORMAT_VERSION: u32 = 1;

fn opt(w: &mut StateWriter, x: Option<f64>) {
    w.bool(x.is_some());
    w.f64(x.unwrap_or(0.0));
}

fn read_opt(r: &mut StateReader<'_>) -> Result<Option<f64>, StateError> {
    let some = r.bool()?;
    let x = r.f64()?;
    Ok(some.then_some(x))
}

/// Serializes a state of an instance of `M` with the given GUID.
pub fn serialize<M: CoSimModel>(core: &Core<M>, guid: &str) -> Vec<u8> {
    let mut p = StateWriter::new();
    p.u32(core.state as u32);
    opt(&mut p, core.setup.tolerance);
    p.f64(core.setup.start_time);
    opt(&mut p, core.setup.stop_time);
    p.f64(core.clock.anchor);
    p.f64(core.clock.h);
    p.u64(core.clock.n);
    p.bool(core.dirty);
    p.bool(core.terminated);
    p.f64(core.last_successful_time);
    core.values.write_to(&mut p);
    let mut model = StateWriter::new();
    core.model.save_state(&mut model);
    p.bytes(&model.into_bytes());
    let payload = p.into_bytes();

    let mut w = StateWriter::new();
    for &b in MAGIC {
        w.u8(b);
    }
    w.u32(FORMAT_VERSION);
    w.bytes(guid.as_bytes());
    w.bytes(&payload);
    w.u64(fnv1a64(&payload));
    w.into_bytes()
}

/// Reads a buffer written by [`serialize`] for the same model (same GUID).
pub fn deserialize<M: CoSimModel>(bytes: &[u8], guid: &str) -> Result<Core<M>, StateError> {
    let mut r = StateReader::new(bytes);
    let mut magic = [0u8; 8];
    for m in magic.iter_mut() {
        *m = r.u8()?;
    }
    if &magic != MAGIC {
        return Err(StateError(
            "not a serialized state of this FMU (bad magic)".into(),
        ));
    }
    let version = r.u32()?;
    if version != FORMAT_VERSION {
        return Err(StateError(format!(
            "state format version {version}, this FMU reads {FORMAT_VERSION}"
        )));
    }
    let their_guid = r.bytes()?;
    if their_guid != guid.as_bytes() {
        return Err(StateError(format!(
            "state belongs to another FMU (GUID {}), this is {guid}",
            String::from_utf8_lossy(their_guid)
        )));
    }
    let payload = r.bytes()?;
    let sum = r.u64()?;
    r.finish()?;
    if fnv1a64(payload) != sum {
        return Err(StateError(
            "state checksum mismatch (damaged buffer)".into(),
        ));
    }

    let info = &M::INFO;
    let mut p = StateReader::new(payload);
    let bits = p.u32()?;
    let state = u16::try_from(bits)
        .ok()
        .and_then(State::from_bits)
        .ok_or_else(|| StateError(format!("invalid machine state {bits}")))?;
    let tolerance = read_opt(&mut p)?;
    let start_time = p.f64()?;
    let stop_time = read_opt(&mut p)?;
    let clock = Clock {
        anchor: p.f64()?,
        h: p.f64()?,
        n: p.u64()?,
    };
    let dirty = p.bool()?;
    let terminated = p.bool()?;
    let last_successful_time = p.f64()?;
    let mut values = Values::from_start_values(info);
    values.read_from(&mut p)?;
    let model_bytes = p.bytes()?;
    p.finish()?;
    let mut model = M::new();
    let mut mr = StateReader::new(model_bytes);
    model.load_state(&mut mr)?;
    mr.finish()?;
    Ok(Core {
        state,
        model,
        values,
        setup: Setup {
            tolerance,
            start_time,
            stop_time,
        },
        clock,
        dirty,
        terminated,
        last_successful_time,
        inputs_changed: false,
    })
}
