//! Watching a run's FMU calls: which call is in flight, a time limit per call, and an FMU that
//! ends the process with `exit()`.
//!
//! The executor stores one word before each FMU call of the stepping path (a `Relaxed` store to
//! a word of this run, nothing else): the tick, the component and the call. A watchdog thread
//! samples the word; when it has not changed for the call timeout, the call is hung. A hung
//! call cannot be unwound in-process (the FMU runs on the master's thread, and no FMI call can
//! be cancelled), so the watchdog reports the component and the call, lets the caller's abort
//! hook say where the results are and remove temporary files, and ends the process with status
//! 3. The completed rows reach the disk first: a [`CsvRecorder`](crate::CsvRecorder) hands rows
//! to the operating system at the latest 1 ms after they are completed, and the abort hook writes
//! the pending ones through its flusher. Killing only the hung FMU needs it in another process.
//!
//! The same word names the call when an FMU calls `exit()` during the run: `fmi2-import`'s exit
//! hook ([`fmi2_import::ExitHook`]) runs in the exiting thread, reports, and ends the process
//! with status 3 instead of the FMU's status, so a run that did not reach its stop time never
//! exits 0.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::system::Clock;

/// What a run is doing with a component; stored with the tick and the component.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Call {
    /// Nothing yet.
    Idle = 0,
    /// fmi2SetReal / fmi2SetInteger / fmi2SetBoolean of its connected inputs.
    SetInputs = 1,
    /// fmi2DoStep.
    DoStep = 2,
    /// fmi2GetReal / fmi2GetInteger / fmi2GetBoolean of its connected outputs.
    GetOutputs = 3,
    /// The recorder's fmi2Get* of the recorded variables.
    Record = 4,
    /// fmi2SetupExperiment, start values, initialization mode.
    Initialize = 5,
    /// fmi2Terminate.
    Terminate = 6,
    /// Some call of the stepping path, from the tick in the word on (call tracking is off).
    Stepping = 7,
}

impl Call {
    fn from_bits(bits: u64) -> Self {
        match bits {
            1 => Self::SetInputs,
            2 => Self::DoStep,
            3 => Self::GetOutputs,
            4 => Self::Record,
            5 => Self::Initialize,
            6 => Self::Terminate,
            7 => Self::Stepping,
            _ => Self::Idle,
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Self::Idle => "no call",
            Self::SetInputs => "fmi2SetReal/fmi2SetInteger/fmi2SetBoolean of its inputs",
            Self::DoStep => "fmi2DoStep",
            Self::GetOutputs => "fmi2GetReal/fmi2GetInteger/fmi2GetBoolean of its outputs",
            Self::Record => "fmi2GetReal/fmi2GetInteger/fmi2GetBoolean of the recorded variables",
            Self::Initialize => {
                "initialization (fmi2SetupExperiment, start values, fmi2EnterInitializationMode/fmi2ExitInitializationMode)"
            }
            Self::Terminate => "fmi2Terminate",
            Self::Stepping => {
                "a set, step or get call of some component (call tracking is off; \
                 `Simulation::set_call_tracking(true)` names the component and the call)"
            }
        }
    }
}

const CALL_BITS: u32 = 4;
const COMPONENT_BITS: u32 = 20;
const COMPONENT_MASK: u64 = (1 << COMPONENT_BITS) - 1;
/// The component of a call that concerns all of them (the recorder's reads).
pub(crate) const ALL: usize = COMPONENT_MASK as usize;

/// The call in flight: `tick << 24 | component << 4 | call`, one word so that the watchdog never
/// reads half of an update. A tick beyond 2^40 wraps, which only the sampling sees.
#[derive(Debug, Default)]
pub(crate) struct CallTracker(AtomicU64);

impl CallTracker {
    /// Marks `call` of `component` at `tick` as in flight.
    #[inline(always)]
    pub(crate) fn enter(&self, tick: u64, component: usize, call: Call) {
        let word = (tick << (CALL_BITS + COMPONENT_BITS))
            | (((component as u64) & COMPONENT_MASK) << CALL_BITS)
            | call as u64;
        self.0.store(word, Ordering::Relaxed);
    }

    fn word(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }
}

/// How the executor marks its calls: [`CallTracker`] stores a word before each set, step and
/// get; [`NoTrack`] compiles to nothing. The executor is monomorphized over both, so a run
/// without call tracking pays not even a branch for it.
pub(crate) trait Track {
    /// Marks `call` of `component` at `tick` as in flight.
    fn mark(&self, tick: u64, component: usize, call: Call);
}

impl Track for CallTracker {
    #[inline(always)]
    fn mark(&self, tick: u64, component: usize, call: Call) {
        self.enter(tick, component, call);
    }
}

/// No call tracking (see [`Track`]).
pub(crate) struct NoTrack;

impl Track for NoTrack {
    #[inline(always)]
    fn mark(&self, _tick: u64, _component: usize, _call: Call) {}
}

/// What a report needs to turn the word into names and a time.
#[derive(Clone)]
pub(crate) struct Context {
    pub(crate) calls: Arc<CallTracker>,
    pub(crate) components: Arc<[String]>,
    /// Components in host processes: their calls time out on their own connection (the host
    /// is killed, the run ends with an error), so the watchdog leaves them alone.
    pub(crate) hosted: Arc<[bool]>,
    pub(crate) clock: Clock,
    pub(crate) on_abort: Option<AbortHook>,
}

/// Called with the message right before the process ends because a call timed out or an FMU
/// called `exit()`: say where the results are, remove temporary files. It runs on the watchdog
/// thread or inside `exit()`, while the master's thread is stuck in (or leaving through) an FMU:
/// it must not wait for anything the run holds.
pub type AbortHook = Arc<dyn Fn(&str) + Send + Sync>;

impl Context {
    /// `fmi2DoStep of component `plant` at t = 0.5`.
    pub(crate) fn in_flight(&self) -> String {
        let word = self.calls.word();
        let call = Call::from_bits(word & ((1 << CALL_BITS) - 1));
        let component = ((word >> CALL_BITS) & COMPONENT_MASK) as usize;
        let tick = word >> (CALL_BITS + COMPONENT_BITS);
        let time = self.clock.time(tick);
        match (call, self.components.get(component)) {
            (Call::Idle, _) => "the start of the run".to_owned(),
            (call, Some(name)) => {
                format!("{} of component `{name}` at t = {time}", call.describe())
            }
            (Call::Stepping, _) => format!("{} at t >= {time}", call.describe()),
            (call, None) => format!("{} at t = {time}", call.describe()),
        }
    }

    /// Whether the call in `word` is one of a hosted component.
    fn in_hosted(&self, word: u64) -> bool {
        let component = ((word >> CALL_BITS) & COMPONENT_MASK) as usize;
        self.hosted.get(component).copied().unwrap_or(false)
    }

    /// Reports `message`, runs the abort hook and ends the process with status 3.
    fn abort(&self, message: &str) -> ! {
        crate::error::note(format_args!("error: {message}"));
        if let Some(hook) = &self.on_abort {
            hook(message);
        }
        fmi2_import::exit_immediately(3)
    }
}

/// What a [`CallSampler`]'s watcher wants after looking at a call word that has not changed.
enum Verdict {
    /// Go on counting how long the word stays.
    Wait,
    /// Count from now, as if the word had just changed.
    Restart,
    /// Stop sampling.
    Done,
}

/// A thread that samples a run's call word every `period` and shows its watcher each word
/// that has stayed the same since the last sample, with how long it has stayed; stopped and
/// joined on drop. The call timeout and the interrupt's grace are both "a call word that does
/// not change for so long".
struct CallSampler {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl CallSampler {
    fn start(
        name: &str,
        period: Duration,
        calls: Arc<CallTracker>,
        mut watch: impl FnMut(u64, Duration) -> Verdict + Send + 'static,
    ) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let stopped = Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name(name.to_owned())
            .spawn(move || {
                let mut last = calls.word();
                let mut since = Instant::now();
                loop {
                    std::thread::park_timeout(period);
                    if stopped.load(Ordering::Relaxed) {
                        return;
                    }
                    let word = calls.word();
                    if word != last {
                        last = word;
                        since = Instant::now();
                        continue;
                    }
                    match watch(word, since.elapsed()) {
                        Verdict::Wait => {}
                        Verdict::Restart => since = Instant::now(),
                        Verdict::Done => return,
                    }
                }
            })?;
        Ok(Self {
            stop,
            thread: Some(thread),
        })
    }
}

impl Drop for CallSampler {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            thread.thread().unpark();
            // The thread only samples and sleeps; a panic there has nothing to report.
            let _ = thread.join();
        }
    }
}

/// The watchdog thread of one run; stopped and joined on drop.
pub(crate) struct Watchdog {
    _sampler: CallSampler,
}

impl Watchdog {
    /// Watches `context`'s calls: one that takes longer than `timeout` ends the process.
    pub(crate) fn start(context: Context, timeout: Duration) -> std::io::Result<Self> {
        // Sampled 8 times per timeout (at most every 50 ms): a hung call is found within
        // 1.125 timeouts.
        let period = (timeout / 8).min(Duration::from_millis(50));
        let calls = Arc::clone(&context.calls);
        let sampler = CallSampler::start("call-watchdog", period, calls, move |word, held| {
            if context.in_hosted(word) {
                // A hosted call times out on its own connection.
                return Verdict::Restart;
            }
            if held < timeout {
                return Verdict::Wait;
            }
            context.abort(&format!(
                "call timeout: {} has not returned after {:.3} s (--call-timeout {}); the run \
                 is abandoned and the process ends (a hung FMU call cannot be cancelled \
                 in-process)",
                context.in_flight(),
                // Decimals: a sub-second limit printed as "after 0 s" said nothing.
                held.as_secs_f64(),
                timeout.as_secs_f64()
            ))
        })?;
        Ok(Self { _sampler: sampler })
    }
}

/// How long after an interrupt a hosted call may still run before its host is killed: a step
/// that ends by then ends the run in order, as in process.
pub(crate) const INTERRUPT_GRACE: Duration = Duration::from_secs(1);

/// After an interrupt, ends the hosted call the run is stuck in: in process a call that does
/// not return can only be left by a second signal (which exits at once and leaves the unpacked
/// files behind), but a hosted one can be ended by killing its host. The run then fails that
/// call, and [`Simulation::run`](crate::Simulation::run) reports the interrupt with every
/// completed row, terminates the other components and cleans up. It watches the stepping only:
/// the run disarms it (drops it, which joins the thread) before it finishes the recorder and
/// terminates the FMUs, and before the run's hosts can be reaped.
pub(crate) struct InterruptWatch {
    /// The components whose hosts it killed, once it did.
    killed: Arc<std::sync::Mutex<Vec<String>>>,
    sampler: Option<CallSampler>,
}

impl InterruptWatch {
    /// Watches `interrupt` for a run whose hosted components are `hosts` (index, name, canceller).
    /// Once it is requested, a call word (see [`CallTracker`]) that stays the same for
    /// [`INTERRUPT_GRACE`] is a call that does not let the interrupt through: if it is a hosted
    /// component's call, that host is killed; if the word names no component (call tracking is
    /// off, or the coupling loop is stepping), every host is. A word of an in-process component,
    /// or the start of the run, is left alone and watched on.
    ///
    /// A call of an in-process component that holds the interrupt up is reported once, with
    /// its rows written out through `flusher` first: a second signal then ends the process at
    /// once, and the rows completed before the call must already be on disk (they were held
    /// back until the next row, which a hung call never gives).
    pub(crate) fn start(
        interrupt: crate::interrupt::Interrupt,
        context: Context,
        hosts: Vec<(usize, String, crate::remote::client::Canceller)>,
        flusher: Option<crate::record::RowFlusher>,
    ) -> std::io::Result<Self> {
        let killed = Arc::new(std::sync::Mutex::new(Vec::new()));
        let record = Arc::clone(&killed);
        let calls = Arc::clone(&context.calls);
        let period = Duration::from_millis(20);
        let (mut flushed, mut reported) = (false, false);
        let sampler = CallSampler::start("interrupt-watch", period, calls, move |word, held| {
            if interrupt.requested().is_none() {
                return Verdict::Restart;
            }
            if !flushed {
                // At once, not after the grace: a second signal may follow within it.
                flushed = true;
                if let Some(flusher) = &flusher {
                    let _ = flusher.flush();
                }
            }
            if held < INTERRUPT_GRACE {
                return Verdict::Wait;
            }
            let call = Call::from_bits(word & ((1 << CALL_BITS) - 1));
            let busy = ((word >> CALL_BITS) & COMPONENT_MASK) as usize;
            let named = busy < context.components.len();
            let targets: Vec<&(usize, String, _)> = if call == Call::Idle {
                Vec::new()
            } else {
                hosts
                    .iter()
                    .filter(|(c, _, _)| !named || *c == busy)
                    .collect()
            };
            if targets.is_empty() {
                // Stuck in process (only a second signal ends that), or not started.
                if named
                    && call != Call::Idle
                    && !context.hosted.get(busy).copied().unwrap_or(false)
                    && !reported
                {
                    reported = true;
                    report_stuck(&context, &interrupt, flusher.as_ref());
                }
                return Verdict::Restart;
            }
            let mut names = record.lock().unwrap_or_else(|p| p.into_inner());
            for (_, name, canceller) in targets {
                canceller.cancel();
                names.push(name.clone());
            }
            Verdict::Done
        })?;
        Ok(Self {
            killed,
            sampler: Some(sampler),
        })
    }

    /// Stops watching (joining the thread) and returns the components whose hosts were killed.
    pub(crate) fn disarm(mut self) -> Vec<String> {
        drop(self.sampler.take());
        std::mem::take(&mut *self.killed.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

/// Says that the run waits for an in-process call after an interrupt, having written the
/// completed rows out.
fn report_stuck(
    context: &Context,
    interrupt: &crate::interrupt::Interrupt,
    flusher: Option<&crate::record::RowFlusher>,
) {
    // Only for a signal: a library's request (Python's Ctrl-C) has its own second step, and
    // its own words for it.
    let signal = match interrupt.requested() {
        Some(signal) if signal != crate::interrupt::Interrupt::REQUESTED => {
            crate::interrupt::Interrupt::signal_name(signal)
        }
        _ => {
            if let Some(flusher) = flusher {
                let _ = flusher.flush();
            }
            return;
        }
    };
    let rows = match flusher.map(|f| (f.flush(), f.path())) {
        Some((Ok(rows), path)) => {
            format!("every completed row ({rows}) is in {}; ", path.display())
        }
        Some((Err(e), path)) => {
            format!(
                "the last rows could not be written to {}: {e}; ",
                path.display()
            )
        }
        None => String::new(),
    };
    crate::error::note(format_args!(
        "note: {signal}: waiting for {} to return (a call in process cannot be stopped); \
         {rows}a second {signal} ends the process at once",
        context.in_flight()
    ));
}

/// Makes an FMU's `exit()` during the run end the process with status 3 after a report (see the
/// module documentation); removed on drop.
pub(crate) struct ExitGuard {
    _hook: fmi2_import::ExitHook,
}

impl ExitGuard {
    pub(crate) fn arm(context: Context) -> Self {
        let hook = fmi2_import::ExitHook::install(Box::new(move || {
            let message = format!(
                "an FMU called exit() during {}; the run did not reach its stop time",
                context.in_flight()
            );
            crate::error::note(format_args!("error: {message}"));
            if let Some(hook) = &context.on_abort {
                hook(&message);
            }
            3
        }));
        Self { _hook: hook }
    }
}
