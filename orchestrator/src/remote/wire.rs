//! The host protocol: the frames a master and a host process exchange over one stream socket.
//!
//! A frame is `length: u32 LE | kind: u8 | payload`, where `length` counts the kind byte and the
//! payload (so it is at least 1) and is capped by the reader ([`FrameReader::new`]'s limit)
//! before anything is allocated. Numbers are little-endian, `f64` travel as their bits (results
//! are bit-identical to an in-process run), strings and byte strings are `u32` length + bytes,
//! lists of value references are `u32` count + `u32` each. Every decoder checks each length
//! against what is left of the frame and refuses trailing bytes, so a malformed or hostile frame
//! is an error naming what is wrong, never a panic or an oversized allocation
//! (`fuzz/fuzz_targets/host_wire.rs` holds it to that).
//!
//! The conversation: a `serve` listener first sends [`Reply::Challenge`] (a random nonce); the
//! master sends [`Request::Hello`] (magic, [`VERSION`], and for a listener the proof that it
//! knows the token, [`token_proof`] of the nonce: the token itself never travels); the host
//! answers every request with exactly one [`Reply::Ok`] or [`Reply::Failure`], preceded by any
//! number of [`Reply::Log`] frames (the FMU's messages, in order). A request whose kind has
//! [`QUIET`] set (staged input values) gets no reply when it succeeds; when it fails, the host
//! answers the failure in place of the next request's reply and skips the requests in between.
//! A `serve` listener that saw its host process end sends [`Reply::Ended`] and closes.

use std::io::{self, Read, Write};

/// The protocol version; a host refuses a Hello of another version. 2: input derivatives
/// ([`Request::SetRealInputDerivatives`]), which a version 1 host would refuse as an unknown
/// kind in the middle of a run rather than at the Hello. 3: a listener's challenge and the
/// token's proof in place of the token (a system file may name any address, and a Hello that
/// carried the token gave it to whoever listened there).
pub const VERSION: u16 = 3;
/// The bytes of a listener's challenge.
pub const NONCE_LEN: usize = 32;

/// What a master sends for `token` to a listener that challenged it with `nonce`:
/// HMAC-SHA256 keyed with the token over [`MAGIC`] and the nonce. The token never travels; a
/// peer that does not know it learns only the proof for a nonce it chose. (A peer that relays a
/// real listener's nonce is let in there for that connection: the proof names no listener. See
/// docs/ISOLATION.md.)
pub fn token_proof(token: &[u8], nonce: &[u8]) -> [u8; 32] {
    use hmac::Mac;
    proof_mac(token, nonce).finalize().into_bytes().into()
}

/// Whether `proof` is [`token_proof`] of `token` and `nonce` (compared in constant time).
pub fn proves_token(token: &[u8], nonce: &[u8], proof: &[u8]) -> bool {
    use hmac::Mac;
    proof_mac(token, nonce).verify_slice(proof).is_ok()
}

/// The HMAC both sides compute: keyed with the token, over [`MAGIC`] and the nonce.
fn proof_mac(token: &[u8], nonce: &[u8]) -> hmac::Hmac<sha2::Sha256> {
    use hmac::Mac;
    // Any key length is accepted by HMAC.
    let mut mac = hmac::Hmac::<sha2::Sha256>::new_from_slice(token)
        .unwrap_or_else(|_| unreachable!("HMAC takes keys of any length"));
    mac.update(MAGIC);
    mac.update(nonce);
    mac
}

/// The first bytes of a Hello, so that a stray connection is refused at once.
pub const MAGIC: &[u8; 8] = b"HYDROFMI";
/// The default cap on a frame (an FMU archive travels in one [`Request::Load`]).
pub const DEFAULT_MAX_FRAME: u32 = 256 << 20;

/// The smallest frame limit a host accepts (`host --max-message`, `serve --max-message`): below
/// it, the protocol's own small messages (a Hello, a step and its reply, a long variable name)
/// would be refused. A library's smaller limit is raised to it.
pub const MIN_MAX_FRAME: u32 = 1024;
/// Set on a request kind: no reply on success (see the module documentation).
pub const QUIET: u8 = 0x80;
/// Frames longer than this (and than the buffer already is) are read as their bytes arrive,
/// so that a header alone commits no memory.
const INCREMENTAL_ABOVE: usize = 1 << 20;

/// Request kinds (master to host).
pub mod kind {
    #![allow(missing_docs, reason = "each constant is named after its request")]
    pub const HELLO: u8 = 1;
    pub const LOAD: u8 = 2;
    pub const INSTANTIATE: u8 = 3;
    pub const SETUP_EXPERIMENT: u8 = 4;
    pub const ENTER_INITIALIZATION: u8 = 5;
    pub const EXIT_INITIALIZATION: u8 = 6;
    pub const TERMINATE: u8 = 7;
    pub const RESET: u8 = 8;
    pub const DO_STEP: u8 = 9;
    pub const GET_REAL: u8 = 10;
    pub const SET_REAL: u8 = 11;
    pub const GET_INTEGER: u8 = 12;
    pub const SET_INTEGER: u8 = 13;
    pub const GET_BOOLEAN: u8 = 14;
    pub const SET_BOOLEAN: u8 = 15;
    pub const GET_STRING: u8 = 16;
    pub const SET_STRING: u8 = 17;
    pub const GET_STATE: u8 = 18;
    pub const SET_STATE: u8 = 19;
    pub const FREE_STATE: u8 = 20;
    pub const SERIALIZE_STATE: u8 = 21;
    pub const DESERIALIZE_STATE: u8 = 22;
    pub const LAST_SUCCESSFUL_TIME: u8 = 23;
    pub const TERMINATED: u8 = 24;
    pub const PREFETCH: u8 = 25;
    /// The master is done: free the instance and end.
    pub const GOODBYE: u8 = 26;
    pub const SET_REAL_INPUT_DERIVATIVES: u8 = 27;
    /// Reply kinds (host to master).
    pub const OK: u8 = 100;
    pub const FAILURE: u8 = 101;
    pub const LOG: u8 = 102;
    pub const ENDED: u8 = 103;
    pub const CHALLENGE: u8 = 104;
}

/// Why a frame was refused.
#[derive(Debug, thiserror::Error)]
pub enum WireError {
    /// The stream failed or ended.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// The frame breaks the protocol.
    #[error("malformed frame: {0}")]
    Malformed(String),
    /// A frame longer than the cap.
    #[error("frame of {length} bytes exceeds the limit of {limit} bytes")]
    TooLong {
        /// The announced length.
        length: u32,
        /// The cap in force.
        limit: u32,
    },
}

fn malformed(what: impl Into<String>) -> WireError {
    WireError::Malformed(what.into())
}

/// The location of an FMU for [`Request::Load`].
#[derive(Debug, Clone, PartialEq)]
pub enum FmuLocation<'a> {
    /// A directory the FMU is unpacked in, on the host's machine (a local host).
    Directory(&'a str),
    /// The `.fmu` archive itself (a remote host unpacks it).
    Archive(&'a [u8]),
}

/// One decoded request; borrowed from the frame it was read from.
#[derive(Debug, Clone, PartialEq)]
pub enum Request<'a> {
    /// Opens the conversation.
    Hello {
        /// The master's protocol version.
        version: u16,
        /// For a listener, [`token_proof`] of its challenge (empty without a token); for a
        /// local host, empty.
        token: &'a [u8],
        /// The master's call timeout in milliseconds (0: none); the host ends itself when a
        /// call takes longer, so that a remote host cannot spin forever after the master left.
        call_timeout_ms: u64,
    },
    /// Loads the FMU's library.
    Load {
        /// `CoSimulation/@modelIdentifier`.
        model_identifier: &'a str,
        /// Where the FMU is.
        location: FmuLocation<'a>,
        /// A libpython to load first if the FMU needs one (empty: the host's default).
        libpython: &'a str,
    },
    /// `fmi2Instantiate`.
    Instantiate {
        /// Instance name.
        name: &'a str,
        /// The model description's GUID.
        guid: &'a str,
        /// `fmuResourceLocation` (empty: the host's own unpacked copy of the FMU).
        resource_uri: &'a str,
        /// `visible`.
        visible: bool,
        /// `loggingOn`.
        logging_on: bool,
    },
    /// `fmi2SetupExperiment`.
    SetupExperiment {
        /// Tolerance, if defined.
        tolerance: Option<f64>,
        /// Start time.
        start: f64,
        /// Stop time, if defined.
        stop: Option<f64>,
    },
    /// `fmi2EnterInitializationMode`.
    EnterInitialization,
    /// `fmi2ExitInitializationMode`.
    ExitInitialization,
    /// `fmi2Terminate`.
    Terminate,
    /// `fmi2Reset`.
    Reset,
    /// `fmi2DoStep`; the reply carries the prefetched Reals.
    DoStep {
        /// Communication point.
        t: f64,
        /// Step size.
        h: f64,
        /// `noSetFMUStatePriorToCurrentPoint`.
        no_set_prior: bool,
    },
    /// `fmi2Get*` of these value references (the kind tells the type).
    Get(u8, Refs<'a>),
    /// `fmi2SetReal`.
    SetReal(Refs<'a>, Reals<'a>),
    /// `fmi2SetRealInputDerivatives`: value references, orders, values (one of each per
    /// derivative; the FMU judges the orders, as it does in-process).
    SetRealInputDerivatives(Refs<'a>, Integers<'a>, Reals<'a>),
    /// `fmi2SetInteger`.
    SetInteger(Refs<'a>, Integers<'a>),
    /// `fmi2SetBoolean`.
    SetBoolean(Refs<'a>, &'a [u8]),
    /// `fmi2SetString`.
    SetString(Refs<'a>, Vec<&'a str>),
    /// `fmi2GetFMUstate` into a new host-side state.
    GetState,
    /// `fmi2SetFMUstate` of a host-side state.
    SetState(u64),
    /// `fmi2FreeFMUstate` of a host-side state.
    FreeState(u64),
    /// `fmi2SerializeFMUstate` of a host-side state.
    SerializeState(u64),
    /// `fmi2DeSerializeFMUstate` into a new host-side state.
    DeserializeState(&'a [u8]),
    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    LastSuccessfulTime,
    /// The master is done (the host frees the instance and ends).
    Goodbye,
    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    Terminated,
    /// The lists of value references (with the get kind: Real, Integer or Boolean) to read
    /// after every successful `fmi2DoStep` and return with its reply, in this order: Reals as
    /// 8 bytes, Integers as 4, Booleans as 1, without counts.
    Prefetch(Vec<(u8, Refs<'a>)>),
}

/// A list of value references inside a frame (`u32` LE each).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refs<'a>(&'a [u8]);

impl Refs<'_> {
    /// How many.
    pub fn len(&self) -> usize {
        self.0.len() / 4
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The value references.
    pub fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.0
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// Copies them into `out` (which must have [`len`](Self::len) elements).
    pub fn copy_to(&self, out: &mut [u32]) {
        for (slot, vr) in out.iter_mut().zip(self.iter()) {
            *slot = vr;
        }
    }
}

/// A list of `f64` inside a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reals<'a>(&'a [u8]);

impl Reals<'_> {
    /// Copies them into `out` (which must be as long).
    pub fn copy_to(&self, out: &mut [f64]) {
        for (slot, b) in out.iter_mut().zip(self.0.chunks_exact(8)) {
            *slot = f64::from_le_bytes(b.try_into().unwrap_or([0; 8]));
        }
    }
}

/// A list of `i32` inside a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integers<'a>(&'a [u8]);

impl Integers<'_> {
    /// How many.
    pub fn len(&self) -> usize {
        self.0.len() / 4
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Copies them into `out` (which must be as long).
    pub fn copy_to(&self, out: &mut [i32]) {
        for (slot, b) in out.iter_mut().zip(self.0.chunks_exact(4)) {
            *slot = i32::from_le_bytes(b.try_into().unwrap_or([0; 4]));
        }
    }
}

/// A cursor over one frame's payload; every read is checked against what is left.
#[derive(Debug)]
pub struct Cursor<'a> {
    rest: &'a [u8],
}

impl<'a> Cursor<'a> {
    /// Reads `payload` from its start.
    pub fn new(payload: &'a [u8]) -> Self {
        Self { rest: payload }
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], WireError> {
        if self.rest.len() < n {
            return Err(malformed(format!(
                "{what}: needs {n} bytes, {} left",
                self.rest.len()
            )));
        }
        let (head, tail) = self.rest.split_at(n);
        self.rest = tail;
        Ok(head)
    }

    /// One byte.
    pub fn u8(&mut self, what: &str) -> Result<u8, WireError> {
        Ok(self.take(1, what)?[0])
    }

    /// A `u16`.
    pub fn u16(&mut self, what: &str) -> Result<u16, WireError> {
        let b = self.take(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    /// A `u32`.
    pub fn u32(&mut self, what: &str) -> Result<u32, WireError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// A `u64`.
    pub fn u64(&mut self, what: &str) -> Result<u64, WireError> {
        let b = self.take(8, what)?;
        Ok(u64::from_le_bytes(
            b.try_into().map_err(|_| malformed(what))?,
        ))
    }

    /// An `f64` from its bits.
    pub fn f64(&mut self, what: &str) -> Result<f64, WireError> {
        Ok(f64::from_bits(self.u64(what)?))
    }

    /// A boolean: 0 or 1, nothing else.
    pub fn bool(&mut self, what: &str) -> Result<bool, WireError> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            other => Err(malformed(format!("{what}: boolean byte {other}"))),
        }
    }

    /// An optional `f64`: a boolean, then the value if it is 1.
    pub fn opt_f64(&mut self, what: &str) -> Result<Option<f64>, WireError> {
        Ok(if self.bool(what)? {
            Some(self.f64(what)?)
        } else {
            None
        })
    }

    /// `u32` count + `size` bytes each, the count checked against what is left.
    fn counted(&mut self, size: usize, what: &str) -> Result<&'a [u8], WireError> {
        let count = self.u32(what)? as usize;
        let bytes = count
            .checked_mul(size)
            .ok_or_else(|| malformed(format!("{what}: count {count} overflows")))?;
        self.take(bytes, what)
    }

    /// A byte string.
    pub fn bytes(&mut self, what: &str) -> Result<&'a [u8], WireError> {
        self.counted(1, what)
    }

    /// A UTF-8 string.
    pub fn str(&mut self, what: &str) -> Result<&'a str, WireError> {
        std::str::from_utf8(self.bytes(what)?)
            .map_err(|e| malformed(format!("{what}: not UTF-8 ({e})")))
    }

    /// An optional UTF-8 string.
    pub fn opt_str(&mut self, what: &str) -> Result<Option<&'a str>, WireError> {
        Ok(if self.bool(what)? {
            Some(self.str(what)?)
        } else {
            None
        })
    }

    /// A list of value references.
    pub fn refs(&mut self, what: &str) -> Result<Refs<'a>, WireError> {
        Ok(Refs(self.counted(4, what)?))
    }

    /// `f64`s into `out`, whose length the count must equal.
    pub fn reals_into(&mut self, out: &mut [f64], what: &str) -> Result<(), WireError> {
        let bytes = self.counted(8, what)?;
        if bytes.len() != out.len() * 8 {
            return Err(malformed(format!(
                "{what}: {} values for {} slots",
                bytes.len() / 8,
                out.len()
            )));
        }
        Reals(bytes).copy_to(out);
        Ok(())
    }

    /// A list of `f64`.
    pub fn reals(&mut self, what: &str) -> Result<Reals<'a>, WireError> {
        Ok(Reals(self.counted(8, what)?))
    }

    /// A list of `i32`.
    pub fn integers(&mut self, what: &str) -> Result<Integers<'a>, WireError> {
        Ok(Integers(self.counted(4, what)?))
    }

    /// `n` raw bytes.
    pub fn raw(&mut self, n: usize, what: &str) -> Result<&'a [u8], WireError> {
        self.take(n, what)
    }

    /// Refuses trailing bytes.
    pub fn finish(&self, what: &str) -> Result<(), WireError> {
        if self.rest.is_empty() {
            Ok(())
        } else {
            Err(malformed(format!(
                "{what}: {} trailing bytes",
                self.rest.len()
            )))
        }
    }
}

/// Decodes a request frame's kind (without [`QUIET`]) and payload.
pub fn decode_request(kind: u8, payload: &[u8]) -> Result<Request<'_>, WireError> {
    let mut c = Cursor::new(payload);
    let request = match kind & !QUIET {
        kind::HELLO => {
            let magic = c.take(MAGIC.len(), "hello magic")?;
            if magic != MAGIC {
                return Err(malformed(
                    "not a hydroarm master (bad magic in the first frame)",
                ));
            }
            Request::Hello {
                version: c.u16("hello version")?,
                token: c.bytes("hello token")?,
                call_timeout_ms: c.u64("hello call timeout")?,
            }
        }
        kind::LOAD => {
            let model_identifier = c.str("model identifier")?;
            let location = match c.u8("location")? {
                0 => FmuLocation::Directory(c.str("directory")?),
                1 => FmuLocation::Archive(c.bytes("archive")?),
                other => return Err(malformed(format!("FMU location kind {other}"))),
            };
            Request::Load {
                model_identifier,
                location,
                libpython: c.str("libpython")?,
            }
        }
        kind::INSTANTIATE => Request::Instantiate {
            name: c.str("instance name")?,
            guid: c.str("guid")?,
            resource_uri: c.str("resource location")?,
            visible: c.bool("visible")?,
            logging_on: c.bool("loggingOn")?,
        },
        kind::SETUP_EXPERIMENT => Request::SetupExperiment {
            tolerance: c.opt_f64("tolerance")?,
            start: c.f64("start time")?,
            stop: c.opt_f64("stop time")?,
        },
        kind::ENTER_INITIALIZATION => Request::EnterInitialization,
        kind::EXIT_INITIALIZATION => Request::ExitInitialization,
        kind::TERMINATE => Request::Terminate,
        kind::RESET => Request::Reset,
        kind::DO_STEP => Request::DoStep {
            t: c.f64("t")?,
            h: c.f64("h")?,
            no_set_prior: c.bool("noSetFMUStatePriorToCurrentPoint")?,
        },
        k @ (kind::GET_REAL | kind::GET_INTEGER | kind::GET_BOOLEAN | kind::GET_STRING) => {
            Request::Get(k, c.refs("value references")?)
        }
        kind::SET_REAL => {
            let refs = c.refs("value references")?;
            let values = c.reals("values")?;
            same_length(refs.len(), values.0.len() / 8)?;
            Request::SetReal(refs, values)
        }
        kind::SET_REAL_INPUT_DERIVATIVES => {
            let refs = c.refs("value references")?;
            let orders = c.integers("orders")?;
            if orders.len() != refs.len() {
                return Err(malformed(format!(
                    "{} value references but {} orders",
                    refs.len(),
                    orders.len()
                )));
            }
            let values = c.reals("values")?;
            same_length(refs.len(), values.0.len() / 8)?;
            Request::SetRealInputDerivatives(refs, orders, values)
        }
        kind::SET_INTEGER => {
            let refs = c.refs("value references")?;
            let values = c.integers("values")?;
            same_length(refs.len(), values.0.len() / 4)?;
            Request::SetInteger(refs, values)
        }
        kind::SET_BOOLEAN => {
            let refs = c.refs("value references")?;
            let values = c.bytes("values")?;
            same_length(refs.len(), values.len())?;
            if let Some(bad) = values.iter().find(|b| **b > 1) {
                return Err(malformed(format!("boolean byte {bad}")));
            }
            Request::SetBoolean(refs, values)
        }
        kind::SET_STRING => {
            let refs = c.refs("value references")?;
            let count = c.u32("string count")? as usize;
            same_length(refs.len(), count)?;
            // Each string takes at least its 4-byte length: bound the allocation by the frame.
            if count > c.rest.len() / 4 {
                return Err(malformed(format!("{count} strings in a shorter frame")));
            }
            let mut values = Vec::with_capacity(count);
            for _ in 0..count {
                values.push(c.str("string value")?);
            }
            Request::SetString(refs, values)
        }
        kind::GET_STATE => Request::GetState,
        kind::SET_STATE => Request::SetState(c.u64("state id")?),
        kind::FREE_STATE => Request::FreeState(c.u64("state id")?),
        kind::SERIALIZE_STATE => Request::SerializeState(c.u64("state id")?),
        kind::DESERIALIZE_STATE => Request::DeserializeState(c.bytes("serialized state")?),
        kind::LAST_SUCCESSFUL_TIME => Request::LastSuccessfulTime,
        kind::GOODBYE => Request::Goodbye,
        kind::TERMINATED => Request::Terminated,
        kind::PREFETCH => {
            let count = c.u32("prefetch list count")? as usize;
            if count > MAX_PREFETCH_LISTS {
                return Err(malformed(format!(
                    "{count} prefetch lists (at most {MAX_PREFETCH_LISTS})"
                )));
            }
            let mut lists = Vec::with_capacity(count);
            for _ in 0..count {
                let get = c.u8("prefetch kind")?;
                if !matches!(get, kind::GET_REAL | kind::GET_INTEGER | kind::GET_BOOLEAN) {
                    return Err(malformed(format!("prefetch of request kind {get}")));
                }
                lists.push((get, c.refs("prefetch list")?));
            }
            Request::Prefetch(lists)
        }
        other => return Err(malformed(format!("unknown request kind {other}"))),
    };
    c.finish("request")?;
    Ok(request)
}

/// The most prefetch lists a master may register.
pub const MAX_PREFETCH_LISTS: usize = 8;

fn same_length(refs: usize, values: usize) -> Result<(), WireError> {
    if refs == values {
        Ok(())
    } else {
        Err(malformed(format!(
            "{refs} value references but {values} values"
        )))
    }
}

/// One decoded reply; borrowed from its frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply<'a> {
    /// Success; the payload's shape depends on the request.
    Ok(Payload<'a>),
    /// The request failed.
    Failure(RemoteError<'a>),
    /// A message the FMU logged during the request.
    Log {
        /// The FMI status of the message.
        status: u8,
        /// The category.
        category: &'a str,
        /// The formatted message.
        message: &'a str,
    },
    /// The host process ended (sent by a `serve` listener): how, in words.
    Ended(&'a str),
    /// A listener's first frame: the nonce the master proves the token with.
    Challenge(&'a [u8]),
}

/// The payload of a [`Reply::Ok`] (a comparable wrapper of the raw bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload<'a>(pub &'a [u8]);

/// An FMI error as the host saw it, to be rebuilt on the master's side.
#[derive(Debug, Clone, PartialEq)]
pub struct RemoteError<'a> {
    /// Which [`fmi2_import::FmiError`] variant (see [`error_kind`]).
    pub kind: u8,
    /// The FMI function.
    pub function: &'a str,
    /// The FMI status, for a status error.
    pub status: u8,
    /// The message the FMU logged with the failure.
    pub message: Option<&'a str>,
    /// The error in words (the host's `Display` of it).
    pub text: &'a str,
}

/// [`RemoteError::kind`] values.
pub mod error_kind {
    #![allow(missing_docs, reason = "named after the FmiError variants")]
    pub const STATUS: u8 = 0;
    pub const INSTANTIATE: u8 = 1;
    pub const ARGUMENT: u8 = 2;
    pub const BAD_RESULT: u8 = 3;
    pub const LOAD: u8 = 4;
    /// Anything else (protocol, host-side I/O).
    pub const OTHER: u8 = 5;
}

/// Decodes a reply frame.
pub fn decode_reply(kind: u8, payload: &[u8]) -> Result<Reply<'_>, WireError> {
    let mut c = Cursor::new(payload);
    let reply = match kind {
        kind::OK => return Ok(Reply::Ok(Payload(payload))),
        kind::FAILURE => Reply::Failure(RemoteError {
            kind: c.u8("error kind")?,
            function: c.str("function")?,
            status: c.u8("status")?,
            message: c.opt_str("logged message")?,
            text: c.str("error text")?,
        }),
        kind::LOG => Reply::Log {
            status: c.u8("log status")?,
            category: c.str("log category")?,
            message: c.str("log message")?,
        },
        kind::ENDED => Reply::Ended(c.str("end")?),
        kind::CHALLENGE => {
            let nonce = c.bytes("challenge")?;
            if nonce.len() != NONCE_LEN {
                return Err(malformed(format!(
                    "a challenge of {} bytes, not {NONCE_LEN}",
                    nonce.len()
                )));
            }
            Reply::Challenge(nonce)
        }
        other => return Err(malformed(format!("unknown reply kind {other}"))),
    };
    c.finish("reply")?;
    Ok(reply)
}

/// Builds frames into a reused buffer: [`begin`](Self::begin), the `put_*` calls,
/// [`end`](Self::end); several frames may sit in the buffer before one write.
#[derive(Debug, Default)]
pub struct FrameWriter {
    buf: Vec<u8>,
    start: usize,
}

impl FrameWriter {
    /// Starts a frame of `kind`.
    pub fn begin(&mut self, kind: u8) -> &mut Self {
        self.start = self.buf.len();
        self.buf.extend_from_slice(&[0, 0, 0, 0, kind]);
        self
    }

    /// Patches the frame's length.
    pub fn end(&mut self) {
        let length = (self.buf.len() - self.start - 4) as u32;
        self.buf[self.start..self.start + 4].copy_from_slice(&length.to_le_bytes());
    }

    /// Drops an unfinished frame (a value that cannot be encoded).
    pub fn abandon(&mut self) {
        self.buf.truncate(self.start);
    }

    /// One byte.
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.buf.push(v);
        self
    }

    /// A `u16`.
    pub fn u16(&mut self, v: u16) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A `u32`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A `u64`.
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// An `f64` as its bits.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.u64(v.to_bits())
    }

    /// A boolean.
    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.u8(u8::from(v))
    }

    /// An optional `f64`.
    pub fn opt_f64(&mut self, v: Option<f64>) -> &mut Self {
        match v {
            Some(x) => self.bool(true).f64(x),
            None => self.bool(false),
        }
    }

    /// A byte string.
    pub fn bytes(&mut self, v: &[u8]) -> &mut Self {
        self.u32(v.len() as u32);
        self.buf.extend_from_slice(v);
        self
    }

    /// A string.
    pub fn str(&mut self, v: &str) -> &mut Self {
        self.bytes(v.as_bytes())
    }

    /// An optional string.
    pub fn opt_str(&mut self, v: Option<&str>) -> &mut Self {
        match v {
            Some(s) => self.bool(true).str(s),
            None => self.bool(false),
        }
    }

    /// A list of value references.
    pub fn refs(&mut self, vrs: &[u32]) -> &mut Self {
        self.u32(vrs.len() as u32);
        for vr in vrs {
            self.buf.extend_from_slice(&vr.to_le_bytes());
        }
        self
    }

    /// A list of `f64`.
    pub fn reals(&mut self, values: &[f64]) -> &mut Self {
        self.u32(values.len() as u32);
        for v in values {
            self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        self
    }

    /// Bytes as they are, without a count (the reader knows it).
    pub fn raw(&mut self, bytes: &[u8]) -> &mut Self {
        self.buf.extend_from_slice(bytes);
        self
    }

    /// A list of `i32`.
    pub fn integers(&mut self, values: &[i32]) -> &mut Self {
        self.u32(values.len() as u32);
        for v in values {
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
        self
    }

    /// Whether no frame is waiting.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// Writes every frame in the buffer and empties it (keeping its capacity).
    pub fn flush_to(&mut self, out: &mut impl Write) -> io::Result<()> {
        let result = out.write_all(&self.buf);
        self.buf.clear();
        result
    }

    /// The frames built so far.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }
}

/// Reads frames into a reused buffer, refusing any longer than the cap before reading it.
#[derive(Debug)]
pub struct FrameReader {
    buf: Vec<u8>,
    limit: u32,
}

impl FrameReader {
    /// A reader that refuses frames longer than `limit` bytes.
    pub fn new(limit: u32) -> Self {
        Self {
            buf: Vec::new(),
            limit,
        }
    }

    /// Reads one frame: its kind and payload. `Ok(None)` at a clean end of the stream (before
    /// the first byte of a frame).
    pub fn read<'s>(
        &'s mut self,
        input: &mut impl Read,
    ) -> Result<Option<(u8, &'s [u8])>, WireError> {
        let mut header = [0u8; 4];
        let mut filled = 0;
        while filled < 4 {
            match input.read(&mut header[filled..]) {
                Ok(0) if filled == 0 => return Ok(None),
                Ok(0) => return Err(io::Error::from(io::ErrorKind::UnexpectedEof).into()),
                Ok(n) => filled += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e.into()),
            }
        }
        let length = u32::from_le_bytes(header);
        if length == 0 {
            return Err(malformed("frame of length 0 (no kind byte)"));
        }
        if length > self.limit {
            return Err(WireError::TooLong {
                length,
                limit: self.limit,
            });
        }
        let length = length as usize;
        if length <= self.buf.capacity().max(INCREMENTAL_ABOVE) {
            self.buf.resize(length, 0);
            input.read_exact(&mut self.buf)?;
        } else {
            // A long frame grows the buffer with the bytes that arrive, not with what the header
            // announced: a peer announcing 200 MiB and sending 1 KB held 200 MiB of the host.
            self.buf.clear();
            input.take(length as u64).read_to_end(&mut self.buf)?;
            if self.buf.len() < length {
                return Err(io::Error::from(io::ErrorKind::UnexpectedEof).into());
            }
        }
        Ok(Some((self.buf[0], &self.buf[1..])))
    }

    /// The payload of the frame read last.
    pub fn last_payload(&self) -> &[u8] {
        self.buf.get(1..).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A header announcing 200 MiB followed by 1 KB is an error, and the buffer grew with the
    /// bytes that came, not with the announcement.
    #[test]
    fn a_long_frame_commits_only_the_memory_of_what_arrived() {
        let mut bytes = (200u32 << 20).to_le_bytes().to_vec();
        bytes.extend(std::iter::repeat_n(7u8, 1024));
        let mut reader = FrameReader::new(DEFAULT_MAX_FRAME);
        let result = reader.read(&mut bytes.as_slice());
        assert!(result.is_err());
        assert!(reader.buf.capacity() < 1 << 20, "{}", reader.buf.capacity());
        // A whole long frame still reads.
        let mut bytes = (3u32 << 20).to_le_bytes().to_vec();
        bytes.extend(std::iter::repeat_n(9u8, 3 << 20));
        let (kind, payload) = reader
            .read(&mut bytes.as_slice())
            .expect("read")
            .expect("frame");
        assert_eq!((kind, payload.len()), (9, (3 << 20) - 1));
    }

    fn frame(build: impl FnOnce(&mut FrameWriter)) -> Vec<u8> {
        let mut w = FrameWriter::default();
        build(&mut w);
        w.end();
        w.as_bytes().to_vec()
    }

    fn request(bytes: &[u8]) -> Result<Request<'_>, WireError> {
        decode_request(bytes[4], &bytes[5..])
    }

    #[test]
    fn requests_round_trip() {
        let hello = frame(|w| {
            w.begin(kind::HELLO).u8(0);
            w.abandon();
            w.begin(kind::HELLO);
            w.buf.extend_from_slice(MAGIC);
            w.u16(VERSION).bytes(b"secret").u64(1500);
        });
        assert_eq!(
            request(&hello).unwrap(),
            Request::Hello {
                version: VERSION,
                token: b"secret",
                call_timeout_ms: 1500
            }
        );
        let step = frame(|w| {
            w.begin(kind::DO_STEP).f64(0.25).f64(-0.0).bool(true);
        });
        assert_eq!(
            request(&step).unwrap(),
            Request::DoStep {
                t: 0.25,
                h: -0.0,
                no_set_prior: true
            }
        );
        let set = frame(|w| {
            w.begin(kind::SET_REAL | QUIET)
                .refs(&[3, 7])
                .reals(&[f64::NAN, 1.5]);
        });
        let Request::SetReal(refs, values) = request(&set).unwrap() else {
            panic!("not a SetReal");
        };
        assert_eq!(refs.iter().collect::<Vec<_>>(), [3, 7]);
        let mut out = [0.0; 2];
        values.copy_to(&mut out);
        assert!(out[0].is_nan());
        assert_eq!(out[1], 1.5);
        let derivatives = frame(|w| {
            w.begin(kind::SET_REAL_INPUT_DERIVATIVES | QUIET)
                .refs(&[4, 4, 9])
                .integers(&[1, 2, -1])
                .reals(&[-0.0, f64::MIN_POSITIVE / 2.0, 1e300]);
        });
        let Request::SetRealInputDerivatives(refs, orders, values) = request(&derivatives).unwrap()
        else {
            panic!("not a SetRealInputDerivatives");
        };
        assert_eq!(refs.iter().collect::<Vec<_>>(), [4, 4, 9]);
        let mut got_orders = [0; 3];
        orders.copy_to(&mut got_orders);
        // Orders pass as they are: the FMU refuses a bad one, as it would in-process.
        assert_eq!(got_orders, [1, 2, -1]);
        let mut got = [0.0; 3];
        values.copy_to(&mut got);
        assert_eq!(
            got.map(f64::to_bits),
            [-0.0, f64::MIN_POSITIVE / 2.0, 1e300].map(f64::to_bits)
        );
        let strings = frame(|w| {
            w.begin(kind::SET_STRING)
                .refs(&[1, 2])
                .u32(2)
                .str("a")
                .str("é\"");
        });
        assert_eq!(
            request(&strings).unwrap(),
            Request::SetString(Refs(&[1, 0, 0, 0, 2, 0, 0, 0]), vec!["a", "é\""])
        );
    }

    #[test]
    fn malformed_requests_are_refused_with_a_reason() {
        let cases: Vec<(Vec<u8>, &str)> = vec![
            (
                frame(|w| {
                    w.begin(kind::HELLO).bytes(b"WRONGMAG").u16(1);
                }),
                "bad magic",
            ),
            (
                frame(|w| {
                    w.begin(kind::DO_STEP).f64(0.0).f64(1.0).u8(2);
                }),
                "boolean byte 2",
            ),
            (
                frame(|w| {
                    w.begin(kind::DO_STEP).f64(0.0);
                }),
                "needs 8 bytes, 0 left",
            ),
            (
                frame(|w| {
                    w.begin(kind::SET_REAL).refs(&[1, 2]).reals(&[1.0]);
                }),
                "2 value references but 1 values",
            ),
            (
                frame(|w| {
                    w.begin(kind::SET_REAL_INPUT_DERIVATIVES)
                        .refs(&[1, 2])
                        .integers(&[1])
                        .reals(&[1.0, 2.0]);
                }),
                "2 value references but 1 orders",
            ),
            (
                frame(|w| {
                    w.begin(kind::SET_REAL_INPUT_DERIVATIVES)
                        .refs(&[1, 2])
                        .integers(&[1, 2])
                        .reals(&[1.0]);
                }),
                "2 value references but 1 values",
            ),
            (
                frame(|w| {
                    w.begin(kind::SET_REAL_INPUT_DERIVATIVES)
                        .refs(&[1])
                        .integers(&[1]);
                }),
                "values: needs 4 bytes, 0 left",
            ),
            (
                frame(|w| {
                    w.begin(kind::SET_REAL_INPUT_DERIVATIVES)
                        .refs(&[1])
                        .integers(&[1])
                        .u32(u32::MAX);
                }),
                "values: needs",
            ),
            (
                frame(|w| {
                    w.begin(kind::SET_REAL_INPUT_DERIVATIVES)
                        .refs(&[1])
                        .integers(&[1])
                        .reals(&[1.0])
                        .u8(0);
                }),
                "1 trailing bytes",
            ),
            (
                frame(|w| {
                    w.begin(kind::GET_REAL).u32(u32::MAX);
                }),
                "needs",
            ),
            (
                frame(|w| {
                    w.begin(kind::TERMINATE).u8(0);
                }),
                "1 trailing bytes",
            ),
            (
                frame(|w| {
                    w.begin(kind::LOAD).bytes(&[0xff, 0xfe]);
                }),
                "not UTF-8",
            ),
            (
                frame(|w| {
                    w.begin(kind::SET_STRING).refs(&[1]).u32(1);
                }),
                "1 strings in a shorter frame",
            ),
            (
                frame(|w| {
                    w.begin(kind::PREFETCH).u32(1000);
                }),
                "1000 prefetch lists",
            ),
            (
                frame(|w| {
                    w.begin(77);
                }),
                "unknown request kind 77",
            ),
        ];
        for (bytes, expected) in cases {
            let error = request(&bytes).unwrap_err().to_string();
            assert!(error.contains(expected), "{error:?} lacks {expected:?}");
        }
    }

    #[test]
    fn the_reader_checks_lengths_before_allocating() {
        let mut reader = FrameReader::new(1024);
        let huge = [0xff, 0xff, 0xff, 0x7f, 1];
        let error = reader.read(&mut &huge[..]).unwrap_err();
        assert!(matches!(
            error,
            WireError::TooLong {
                length: 0x7fff_ffff,
                limit: 1024
            }
        ));
        let empty = [0, 0, 0, 0];
        assert!(
            reader
                .read(&mut &empty[..])
                .unwrap_err()
                .to_string()
                .contains("length 0")
        );
        let cut = [9, 0, 0, 0, kind::DO_STEP, 1, 2];
        assert!(matches!(
            reader.read(&mut &cut[..]).unwrap_err(),
            WireError::Io(_)
        ));
        assert!(reader.read(&mut &[][..]).unwrap().is_none());
        let two = [
            frame(|w| {
                w.begin(kind::RESET);
            }),
            frame(|w| {
                w.begin(kind::TERMINATE);
            }),
        ]
        .concat();
        let mut input = &two[..];
        assert_eq!(reader.read(&mut input).unwrap().unwrap().0, kind::RESET);
        assert_eq!(reader.read(&mut input).unwrap().unwrap().0, kind::TERMINATE);
        assert!(reader.read(&mut input).unwrap().is_none());
    }

    /// The fuzz target's property on a budget every test run can afford: random frames, and
    /// real frames with random bytes changed, never panic a decoder.
    #[test]
    fn random_and_mutated_frames_are_decoded_or_refused() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
        let step = frame(|w| {
            w.begin(kind::DO_STEP).f64(0.5).f64(0.002).bool(true);
        });
        let prefetch = frame(|w| {
            w.begin(kind::PREFETCH | QUIET)
                .u32(2)
                .u8(kind::GET_REAL)
                .refs(&[1, 2, 3])
                .u8(kind::GET_BOOLEAN)
                .refs(&[5]);
        });
        let strings = frame(|w| {
            w.begin(kind::SET_STRING)
                .refs(&[1, 2])
                .u32(2)
                .str("a")
                .str("b");
        });
        let derivatives = frame(|w| {
            w.begin(kind::SET_REAL_INPUT_DERIVATIVES | QUIET)
                .refs(&[1, 1, 2])
                .integers(&[1, 2, 1])
                .reals(&[0.5, -3.0, 7.0]);
        });
        let mut reader = FrameReader::new(1 << 12);
        for round in 0..20_000 {
            let mut bytes = match round % 5 {
                0 => step.clone(),
                1 => prefetch.clone(),
                2 => strings.clone(),
                3 => derivatives.clone(),
                _ => (0..rng.random_range(0..64)).map(|_| rng.random()).collect(),
            };
            for _ in 0..rng.random_range(0..4) {
                if !bytes.is_empty() {
                    let at = rng.random_range(0..bytes.len());
                    bytes[at] = rng.random();
                }
            }
            let mut input = &bytes[..];
            while let Ok(Some((kind, payload))) = reader.read(&mut input) {
                let _ = decode_request(kind, payload);
                let _ = decode_reply(kind, payload);
            }
        }
    }

    #[test]
    fn replies_round_trip() {
        let nonce = [9u8; NONCE_LEN];
        let challenge = frame(|w| {
            w.begin(kind::CHALLENGE).bytes(&nonce);
        });
        assert_eq!(
            decode_reply(challenge[4], &challenge[5..]).unwrap(),
            Reply::Challenge(&nonce)
        );
        let short = frame(|w| {
            w.begin(kind::CHALLENGE).bytes(&nonce[..8]);
        });
        assert!(
            decode_reply(short[4], &short[5..])
                .unwrap_err()
                .to_string()
                .contains("a challenge of 8 bytes, not 32")
        );
        assert_ne!(
            token_proof(b"t", &nonce),
            token_proof(b"t", &[0; NONCE_LEN])
        );
        let failure = frame(|w| {
            w.begin(kind::FAILURE)
                .u8(error_kind::STATUS)
                .str("fmi2DoStep")
                .u8(3)
                .opt_str(Some("bad"))
                .str("text");
        });
        assert_eq!(
            decode_reply(failure[4], &failure[5..]).unwrap(),
            Reply::Failure(RemoteError {
                kind: error_kind::STATUS,
                function: "fmi2DoStep",
                status: 3,
                message: Some("bad"),
                text: "text"
            })
        );
        assert!(decode_reply(200, &[]).is_err());
    }
}
