//! A call-sequence interpreter for the FMU's C ABI: it draws FMI 2.0 and FMI 3.0 calls with
//! hostile arguments from a source of choices (a seeded PRNG in `cargo test`, the fuzzer's bytes
//! in `fuzz/`), issues them through the function tables of [`Apis`] and checks every result
//! against its own model of the Co-Simulation state machine of each version (written from the
//! standards' tables, [`legal`] and [`legal3`], not taken from the FMU's code).
//!
//! **Versions.** A [`Plan`] says which versions a sequence instantiates: FMI 2.0 only (exactly the
//! sequences of the FMI 2.0-only interpreter this grew from: the FMI 3.0 choices are drawn only
//! for FMI 3.0 instances), FMI 3.0 only, or both side by side (each instantiation draws its
//! version; handles and serialized states then cross between the versions). One model serves
//! both: the semantics this FMU shares between them (variables, values, errors, FMU states,
//! steps) are written once, and what differs is explicit, per instance ([`Ver`]):
//! * FMI 3.0 has no `fmi3SetupExperiment`: `fmi3EnterInitializationMode` takes the experiment
//!   (and refuses a bad one without entering Initialization Mode); no input derivatives, no
//!   status functions, no `fmi3CancelStep`;
//! * `fmi3Get/SetFloat64`, `Int32`, `Boolean` take `nValues`, which must equal
//!   `nValueReferences` (every variable is a scalar); `fmi3Boolean` is C's `bool`;
//! * `time` (value reference 999) is readable (the model's time, bit for bit) and not settable;
//! * the other variable types (Float32, Int8 … UInt64, String, Binary) have no variables: any
//!   value reference is refused, none is fine (with `nValues` = 0);
//! * the functions the FMU does not support (Model Exchange, Scheduled Execution, clocks, event
//!   and configuration mode, directional and adjoint derivatives, output derivatives, variable
//!   dependencies) return `fmi3Error` in every state, write nothing and change nothing;
//!   `fmi3InstantiateModelExchange`/`…ScheduledExecution` return NULL;
//! * `fmi3DoStep` writes `eventHandlingNeeded = terminateSimulation = earlyReturn = false` and
//!   `lastSuccessfulTime` (the model's time) once the state machine let it run;
//! * FMU-state blobs start with `MRDSTAF3` (FMI 2.0: `MRDSTATE`); each version refuses the
//!   other's;
//! * the FMI 3.0 logger gets no instance name and plain text (no `%` escaping);
//! * Terminated and the state after an error allow the same FMI 3.0 calls (FMI 2.0 tells them
//!   apart with `fmi2GetBooleanStatus`): the model treats them as one state there.
//!
//! Where a sequence has FMI 3.0 instances it also drives, now and then, an FMI 2.0 and an FMI
//! 3.0 instance of its own with the same configuration and inputs ([`Interp::op_twin`]): every
//! status, every Real value and the serialized model data must be bit-identical.
//!
//! Checked after every call (a violation panics with the recent call trace):
//! * the status is one the model allows: a call the state machine does not allow in the current
//!   state returns `fmi2Error`, never `fmi2OK`/`fmi2Warning`; bad arguments return `fmi2Error`;
//!   status kinds that are not available return `fmi2Discard`;
//! * every `fmi2Error` of an instance with a logger is reported by exactly one `logStatusError`
//!   message, and no call that succeeds logs an error; every message has the instance's name, a
//!   declared category matching its status, and no unescaped `%`;
//! * the state afterwards is the one the model predicts (probed with side-effect-free calls when
//!   an error may be a rejected call or a failure, and every few rejected calls);
//! * whatever `fmi2GetReal` returns with `fmi2OK` is finite for outputs (and for x, xdot, v),
//!   and inputs and parameters read back are bit for bit what was set; Booleans are 0 or 1;
//!   `fmi2GetRealStatus` gives the FMU's time; a rejected serialization writes nothing;
//! * FMU-state handles: only handles this instance issued and has not freed are accepted
//!   (freed, foreign, interior, random and NULL handles, and a handle of either instance passed
//!   where its address is expected, give `fmi2Error`, except that `fmi2FreeFMUstate` frees a
//!   live state of this instance passed itself, with `fmi2Warning`, as Reference-FMUs' fmusim
//!   0.0.39 needs); restoring a state restores what was saved; serialized states round-trip,
//!   and truncated, padded, bit-flipped and random blobs are refused.
//!
//! Never done (undefined behaviour on the caller's side): calling an instance after
//! FreeInstance, passing non-NULL pointers that do not point to as many elements as announced,
//! or to anything but an FMU-state variable or a live FMU state (whose first word the FMU reads:
//! its tag) where an `fmi2FMUstate*`/`fmi3FMUState*` is expected, or a value other than 0 and 1
//! as an `fmi3Boolean` (C's `bool`).
//!
//! Work bound: a step that the FMU would accept is skipped (not called) when it would process
//! more identifier samples or simulated seconds than a budget. From a state restored from a
//! *forged* blob (mutated and re-checksummed) no step is taken: the interpreter cannot predict
//! its outcome. (`Simulation::check_consistent` now refuses a sample index that lags the time
//! at deserialization, which once made `fmi2DoStep` process ~1e141 samples, and a step bounds
//! its samples by ⌈h/Ts⌉ + 2; `tests/robustness_handles.rs`-style targeted tests cover it.)

#![allow(dead_code, clippy::too_many_lines)]

use crate::api::{
    callbacks, guid, intermediate_update_callback, log_message, Api, Api3, Sink, DISCARD, ERROR,
    OK, WARNING,
};
use crate::ffi;
use fmi_sys::fmi2::*;
use fmi_sys::fmi3 as f3;
use mrdamper::fmi::description::{self, Causality, Start, VarType, Variability, VARIABLES};
use std::collections::{HashMap, VecDeque};
use std::ffi::{c_char, CString};
use std::ptr::{self, NonNull};

// ---- sources of choices -------------------------------------------------------------------------

/// Where the interpreter's choices come from.
pub trait Source {
    /// The next `n` (1..=8) bytes as a little-endian integer; `None` when exhausted.
    fn take(&mut self, n: usize) -> Option<u64>;
}

/// SplitMix64: a small, fast, seedable PRNG (never exhausted).
pub struct Rng(pub u64);

impl Source for Rng {
    fn take(&mut self, n: usize) -> Option<u64> {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        Some(if n >= 8 {
            z
        } else {
            z & ((1u64 << (8 * n)) - 1)
        })
    }
}

/// The fuzzer's input, consumed front to back.
pub struct Bytes<'a>(pub &'a [u8]);

impl Source for Bytes<'_> {
    fn take(&mut self, n: usize) -> Option<u64> {
        if self.0.len() < n {
            self.0 = &[];
            return None;
        }
        let (head, tail) = self.0.split_at(n);
        self.0 = tail;
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(head);
        Some(u64::from_le_bytes(b))
    }
}

// ---- versions ----------------------------------------------------------------------------------

/// The FMI version of an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ver {
    Fmi2,
    Fmi3,
}

/// The versions a sequence instantiates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Plan {
    /// FMI 2.0 only: the sequences of the FMI 2.0-only interpreter, choice for choice.
    Fmi2,
    /// FMI 3.0 only.
    Fmi3,
    /// Each instantiation draws its version.
    Mixed,
}

/// The function tables of both versions.
#[derive(Clone, Copy)]
pub struct Apis {
    pub fmi2: Api,
    pub fmi3: Api3,
}

impl Apis {
    /// The exports of the `mrdamper` rlib linked into this binary.
    pub fn linked() -> Apis {
        Apis {
            fmi2: Api::linked(),
            fmi3: Api3::linked(),
        }
    }

    /// The functions of the shared object at `path`.
    pub fn load(path: &std::path::Path) -> Result<Apis, String> {
        Ok(Apis {
            fmi2: Api::load(path)?,
            fmi3: Api3::load(path)?,
        })
    }
}

/// The first bytes of a serialized FMU state of each version.
fn magic(ver: Ver) -> &'static [u8; 8] {
    match ver {
        Ver::Fmi2 => b"MRDSTATE",
        Ver::Fmi3 => b"MRDSTAF3",
    }
}

/// FMI 3.0's independent variable (not in `VARIABLES`, which is the FMI 2.0 list).
const VR_TIME: u32 = 999;
/// The position [`Interp::lookup_in`] gives `time` (no position in `VARIABLES`).
const TIME: usize = usize::MAX;
const _: () = assert!(VR_TIME == description::FMI3_VR_TIME);

// ---- the model of the standard ------------------------------------------------------------------

/// FMI 2.0 Co-Simulation states this FMU can be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum St {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
}
use St::*;

/// The functions that take an instance (FMI 2.0's names; FMI 3.0's are the same operations:
/// `GetReal` is `fmi3GetFloat64`, `GetFMUstate` is `fmi3GetFMUState`, …).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum F {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    /// FMI 3.0: a getter of a type the model has no variables of (Float32, Int8 … String,
    /// Binary).
    GetOther,
    /// FMI 3.0: a setter of such a type.
    SetOther,
    /// FMI 3.0: a function the FMU exports but does not support.
    Unsupported,
}

/// FMI 2.0.4 section 4.2.4, the table of allowed calls, restricted to the states above
/// (stepInProgress, stepFailed, stepCanceled and fatal are never entered by this FMU).
pub fn legal(f: F, s: St) -> bool {
    use F::*;
    match f {
        // every state of an instance
        SetDebugLogging
        | Reset
        | GetFMUstate
        | SetFMUstate
        | FreeFMUstate
        | SerializedFMUstateSize
        | SerializeFMUstate
        | DeSerializeFMUstate => true,
        SetupExperiment | EnterInitializationMode => s == Instantiated,
        ExitInitializationMode => s == InitializationMode,
        Terminate | DoStep => s == StepComplete,
        GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => {
            matches!(s, InitializationMode | StepComplete | Terminated | Error)
        }
        SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => {
            matches!(s, Instantiated | InitializationMode | StepComplete)
        }
        GetRealOutputDerivatives => matches!(s, StepComplete | Terminated | Error),
        // only in stepInProgress
        CancelStep => false,
        GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
            matches!(s, StepComplete | Terminated)
        }
        GetOther | SetOther | Unsupported => unreachable!("{f:?}: no FMI 2.0 function"),
    }
}

/// FMI 3.0 section 4.2.5, the Co-Simulation state machine, restricted to the states this FMU
/// enters (no Configuration, Event, Intermediate Update or Step Discarded mode: `hasEventMode =
/// false`, `providesIntermediateUpdate = false`, no structural parameters, fmi3DoStep never
/// discards). `StepComplete` is Step Mode; after fmi3Error (`Error`) the FMU allows what it
/// allows in Terminated (FMI 3.0 §2.2.3: values for diagnosis, FMU states, reset, free).
pub fn legal3(f: F, s: St) -> bool {
    use F::*;
    match f {
        SetDebugLogging
        | Reset
        | GetFMUstate
        | SetFMUstate
        | FreeFMUstate
        | SerializedFMUstateSize
        | SerializeFMUstate
        | DeSerializeFMUstate => true,
        // refused in every state, with fmi3Error (the model's REJECT)
        Unsupported => true,
        EnterInitializationMode => s == Instantiated,
        ExitInitializationMode => s == InitializationMode,
        Terminate | DoStep => s == StepComplete,
        GetReal | GetInteger | GetBoolean | GetString | GetOther => {
            matches!(s, InitializationMode | StepComplete | Terminated | Error)
        }
        SetReal | SetInteger | SetBoolean | SetString | SetOther => {
            matches!(s, Instantiated | InitializationMode | StepComplete)
        }
        SetupExperiment
        | SetRealInputDerivatives
        | GetDirectionalDerivative
        | GetRealOutputDerivatives
        | CancelStep
        | GetStatus
        | GetRealStatus
        | GetIntegerStatus
        | GetBooleanStatus
        | GetStringStatus => unreachable!("{f:?}: no FMI 3.0 function of its own"),
    }
}

/// Whether the calls of `ver` tell `a` and `b` apart: FMI 3.0 allows the same in Terminated
/// and after an error.
fn distinguishable(ver: Ver, a: St, b: St) -> bool {
    let canon = |s: St| match (ver, s) {
        (Ver::Fmi3, Terminated) => Error,
        _ => s,
    };
    canon(a) != canon(b)
}

/// What the model knows about one instance.
#[derive(Clone, Debug)]
struct Model {
    state: St,
    /// Values below are known (false after restoring a forged state).
    exact: bool,
    /// An input, parameter or setting outside the nominal range was accepted: steps and
    /// outputs may fail (fmi2Error, error state) instead of succeeding, and steps may be
    /// refused (fmi2Error, state unchanged).
    hostile: bool,
    /// Why the run is hostile (the first reason), for diagnostics.
    why: &'static str,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// Current values of inputs and parameters by position in VARIABLES (Integers and
    /// Booleans as f64); None: unknown (outputs; inputs after a step).
    vals: Vec<Option<f64>>,
    /// Whether the master's tolerance makes the integrator's tolerance tight.
    tight: bool,
}

impl Model {
    fn fresh() -> Model {
        let vals = VARIABLES
            .iter()
            .map(|v| match v.start {
                Some(Start::Real(x)) => Some(x),
                Some(Start::Integer(i)) => Some(f64::from(i)),
                Some(Start::Boolean(b)) => Some(f64::from(u8::from(b))),
                None => None,
            })
            .collect();
        Model {
            state: Instantiated,
            exact: true,
            hostile: false,
            why: "",
            time: description::DEFAULT_START_TIME,
            start_time: description::DEFAULT_START_TIME,
            stop_time: None,
            vals,
            tight: false,
        }
    }

    fn unknown(state: St) -> Model {
        Model {
            state,
            exact: false,
            hostile: true,
            why: "forged state",
            time: f64::NAN,
            start_time: f64::NAN,
            stop_time: None,
            vals: vec![None; VARIABLES.len()],
            tight: true,
        }
    }

    fn mark(&mut self, why: &'static str) {
        if !self.hostile {
            self.hostile = true;
            self.why = why;
        }
    }

    fn val(&self, name: &str) -> Option<f64> {
        self.vals[position(name)]
    }

    /// The cross-parameter rules of docs/model.md §1 (−γ < β ≤ γ, c0a + c1a > 0).
    fn consistent(&self) -> Option<bool> {
        let (beta, gamma) = (self.val("beta")?, self.val("gamma")?);
        let (c0a, c1a) = (self.val("c0a")?, self.val("c1a")?);
        Some(beta > -gamma && beta <= gamma && c0a + c1a > 0.0)
    }
}

fn position(name: &str) -> usize {
    VARIABLES
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// A value is nominal for a variable: inside the range of an ordinary run (parameters: from
/// half to twice their start value).
fn nominal(name: &str, x: f64) -> bool {
    let start = VARIABLES
        .iter()
        .find(|v| v.name == name)
        .and_then(|v| match v.start {
            Some(Start::Real(s)) => Some(s),
            _ => None,
        });
    match name {
        "x" => x.abs() <= 0.05,
        "xdot" => x.abs() <= 1.0,
        "v" => (-1.0..=5.0).contains(&x),
        "F_measured" => x.is_nan() || x.abs() <= 1e4,
        "F_desired" => x.abs() <= 1e4,
        "lambda" => (0.9..=1.0).contains(&x),
        "tolerance" => (1e-14..=1e-4).contains(&x),
        "identification_enabled" | "identifier_source" | "identifier_model" => true,
        _ => start.is_some_and(|s| x == s || (s != 0.0 && (0.5..=2.0).contains(&(x / s)))),
    }
}

/// What a call may return, and what each outcome means.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Expect {
    ok: bool,
    discard: bool,
    rejected: bool,
    failed: bool,
}

const SUCCEED: Expect = Expect {
    ok: true,
    discard: false,
    rejected: false,
    failed: false,
};
const REJECT: Expect = Expect {
    ok: false,
    discard: false,
    rejected: true,
    failed: false,
};
const DISCARDED: Expect = Expect {
    ok: false,
    discard: true,
    rejected: false,
    failed: false,
};

impl Expect {
    fn or(self, o: Expect) -> Expect {
        Expect {
            ok: self.ok || o.ok,
            discard: self.discard || o.discard,
            rejected: self.rejected || o.rejected,
            failed: self.failed || o.failed,
        }
    }
    fn maybe_fail(self) -> Expect {
        Expect {
            failed: true,
            ..self
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    Ok,
    Discard,
    Rejected,
    Failed,
}

// ---- instances and handles ----------------------------------------------------------------------

/// A snapshot the model associates with an FMU-state handle or a blob (None: forged, unknown).
type Snap = Option<Model>;

struct Slot {
    /// The instance (`fmi2Component` or `fmi3Instance`: both `void*`), NULL if none.
    c: fmi2Component,
    ver: Ver,
    sink: Box<Sink>,
    logger: bool,
    model: Model,
    /// Live handles this instance issued, with what they hold.
    handles: Vec<(usize, Snap)>,
}

impl Slot {
    fn empty() -> Slot {
        Slot {
            c: ptr::null_mut(),
            ver: Ver::Fmi2,
            sink: Box::new(Sink::new("?")),
            logger: false,
            model: Model::fresh(),
            handles: Vec::new(),
        }
    }
    fn live(&self, h: usize) -> Option<usize> {
        self.handles.iter().position(|(a, _)| *a == h)
    }
}

/// Counters of one or more runs.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    pub sequences: u64,
    pub calls: u64,
    pub ok: u64,
    pub warning: u64,
    pub discard: u64,
    pub rejected: u64,
    pub failed: u64,
    pub probes: u64,
    pub steps_ok: u64,
    /// Steps taken with identifier_model = 2 (the observer bank).
    pub bank_steps_ok: u64,
    /// Steps taken with identifier_model = 3 (the Bouc-Wen bank).
    pub bw_steps_ok: u64,
    pub steps_skipped: u64,
    pub instances: u64,
    pub handles_issued: u64,
    pub blobs_accepted: u64,
    pub forged_accepted: u64,
    /// Valid serialized states of the other FMI version, refused.
    pub other_version_blobs_refused: u64,
    /// FMI 3.0 calls of unsupported functions (all refused).
    pub unsupported: u64,
    /// FMI 3.0 reads of `time` that returned it.
    pub time_reads: u64,
    /// Steps of the FMI 2.0/3.0 twins compared bit for bit, and their FMU states compared.
    pub twin_steps: u64,
    pub twin_states: u64,
}

impl Stats {
    pub fn add(&mut self, o: &Stats) {
        self.sequences += o.sequences;
        self.calls += o.calls;
        self.ok += o.ok;
        self.warning += o.warning;
        self.discard += o.discard;
        self.rejected += o.rejected;
        self.failed += o.failed;
        self.probes += o.probes;
        self.steps_ok += o.steps_ok;
        self.bank_steps_ok += o.bank_steps_ok;
        self.bw_steps_ok += o.bw_steps_ok;
        self.steps_skipped += o.steps_skipped;
        self.instances += o.instances;
        self.handles_issued += o.handles_issued;
        self.blobs_accepted += o.blobs_accepted;
        self.forged_accepted += o.forged_accepted;
        self.other_version_blobs_refused += o.other_version_blobs_refused;
        self.unsupported += o.unsupported;
        self.time_reads += o.time_reads;
        self.twin_steps += o.twin_steps;
        self.twin_states += o.twin_states;
    }
}

/// Sentinel written into output arrays before a call (never a value the FMU returns).
const SENTINEL: u64 = 0x7ff8_dead_beef_0bad;
const SENTINEL_I: i32 = -0x2152_4111;

/// Once a limitation of the plant integrators (found in the robustness work, fixed since: segments
/// below 1e-12 s take one Euler step, and a segment's first step is at least 1e-8 of it): a
/// step below about 2.3e-308 failed, and a tiny step left a step-size hint too small for the
/// next. While true, a step shorter than [`TINY_STEP`] marks the run as hostile (later steps
/// may fail). False: tiny steps must succeed like any other.
const TINY_STEPS_MAY_FAIL: bool = false;
const TINY_STEP: f64 = 1e-9;

/// Budget of identifier samples per sequence and per step, and of simulated seconds per step.
const SAMPLE_BUDGET: f64 = 20_000.0;
const SAMPLES_PER_STEP: f64 = 4_000.0;
const MAX_STEP_SECONDS: f64 = 100.0;

/// The interpreter for one sequence.
pub struct Interp<'s, S: Source> {
    api: Api,
    api3: Api3,
    plan: Plan,
    src: &'s mut S,
    slots: [Slot; 2],
    /// Addresses of handles freed (or of freed instances): never dereferenced again.
    dead: Vec<usize>,
    /// Serialized states, what they hold, and the version that wrote them.
    blobs: Vec<(Vec<u8>, Snap, Ver)>,
    by_vr: HashMap<(u8, u32), usize>,
    /// The latest calls, formatted only when a violation is reported (formatting every call
    /// took ~40 % of the run).
    trace: VecDeque<Box<dyn Fn() -> String>>,
    work: f64,
    rejected_since_probe: u32,
    /// A local the "random pointer" handles may point to.
    local: Box<[u64; 4]>,
    pub stats: Stats,
    exhausted: bool,
}

fn ty_key(t: VarType) -> u8 {
    match t {
        VarType::Real => 0,
        VarType::Integer => 1,
        VarType::Boolean => 2,
    }
}

fn status_name(s: fmi2Status) -> String {
    match s {
        OK => "fmi2OK".into(),
        WARNING => "fmi2Warning".into(),
        DISCARD => "fmi2Discard".into(),
        ERROR => "fmi2Error".into(),
        other => format!("status {other}"),
    }
}

/// The status in the words of `ver` (the codes are the same).
fn status_of(ver: Ver, s: fmi2Status) -> String {
    match ver {
        Ver::Fmi2 => status_name(s),
        Ver::Fmi3 => status_name(s).replace("fmi2", "fmi3"),
    }
}

/// The argument given where an `fmi2FMUstate` (or its address) is expected.
#[derive(Clone, Copy, Debug)]
enum HandleArg {
    /// A NULL pointer.
    Null,
    /// The address of a variable holding NULL (`GetFMUstate`, `DeSerializeFMUstate`, `Free`).
    Fresh,
    /// A live handle of this instance.
    Own(usize),
    /// An address freed before.
    Dead(usize),
    /// A live handle of the other instance.
    Foreign(usize),
    /// Garbage: small integers, all ones, a stack or heap address, an interior pointer.
    Garbage(usize),
    /// A live handle of this instance passed where its address is expected.
    StateAsAddress(usize),
    /// A live handle of the other instance passed where the address of a handle is expected.
    ForeignAsAddress(usize),
}

/// The blob given to `fmi2DeSerializeFMUstate`.
#[derive(Clone, Debug)]
enum BlobArg {
    Valid(usize),
    Truncated(usize, usize),
    Padded(usize, usize),
    Flipped(usize, usize, u8),
    Forged(usize),
    Random(usize),
    NullEmpty,
    NullLen(usize),
}

impl<'s, S: Source> Interp<'s, S> {
    pub fn new(apis: Apis, plan: Plan, src: &'s mut S) -> Self {
        let by_vr = VARIABLES
            .iter()
            .enumerate()
            .map(|(p, v)| ((ty_key(v.ty), v.vr), p))
            .collect();
        Interp {
            api: apis.fmi2,
            api3: apis.fmi3,
            plan,
            src,
            slots: [Slot::empty(), Slot::empty()],
            dead: Vec::new(),
            blobs: Vec::new(),
            by_vr,
            trace: VecDeque::new(),
            work: 0.0,
            rejected_since_probe: 0,
            local: Box::new([0; 4]),
            stats: Stats::default(),
            exhausted: false,
        }
    }

    // ---- choices ------------------------------------------------------------------------------

    fn raw(&mut self, n: usize) -> u64 {
        match self.src.take(n) {
            Some(x) => x,
            None => {
                self.exhausted = true;
                0
            }
        }
    }

    /// Uniform in 0..n.
    fn below(&mut self, n: usize) -> usize {
        assert!(n > 0);
        if n == 1 {
            return 0;
        }
        let bytes = if n <= 256 {
            1
        } else if n <= 65536 {
            2
        } else {
            8
        };
        (self.raw(bytes) % n as u64) as usize
    }

    fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }

    /// A fraction in [0, 1).
    fn unit(&mut self) -> f64 {
        self.raw(2) as f64 / 65536.0
    }

    /// A hostile or ordinary Real for the variable at `p` (or for no variable).
    fn real_for(&mut self, p: Option<usize>) -> f64 {
        let start = p.and_then(|p| match VARIABLES[p].start {
            Some(Start::Real(x)) => Some(x),
            _ => None,
        });
        let name = p.map_or("", |p| VARIABLES[p].name);
        if self.chance(2) {
            // ordinary values
            let u = self.unit();
            return match name {
                "x" => 0.02 * (2.0 * u - 1.0),
                "xdot" => 2.0 * u - 1.0,
                "v" => 3.0 * u,
                "F_measured" => 4000.0 * (2.0 * u - 1.0),
                "F_desired" => 2000.0 * (2.0 * u - 1.0),
                "lambda" => 0.95 + 0.05 * u,
                _ => match start {
                    Some(s) => s * [1.0, 1.0, 1.1, 0.9, 2.0, 0.5][self.below(6)],
                    None => 2.0 * u - 1.0,
                },
            };
        }
        match self.below(20) {
            0 => 0.0,
            1 => -0.0,
            2 => 1.0,
            3 => -1.0,
            4 => f64::NAN,
            5 => -f64::NAN,
            6 => f64::from_bits(0x7ff0_0000_0000_0001), // signalling NaN
            7 => f64::INFINITY,
            8 => f64::NEG_INFINITY,
            9 => 5e-324, // smallest subnormal
            10 => -5e-324,
            11 => f64::MIN_POSITIVE * 0.5, // subnormal
            12 => 1e300,
            13 => -1e300,
            14 => f64::MAX,
            15 => f64::MIN,
            16 => f64::from_bits(self.raw(8)),
            17 => 1e-3,
            18 => start.map_or(1e-12, |s| s * 1e6),
            _ => start.map_or(-1e-12, |s| -s),
        }
    }

    /// A value reference: mostly of a variable of type `ty`, sometimes unknown.
    fn vr(&mut self, ty: VarType, prefer_inputs: bool) -> u32 {
        let k = self.below(16);
        match k {
            0 => u32::MAX,
            1 => VARIABLES.iter().map(|v| v.vr).max().unwrap_or(0) + 1 + self.below(3) as u32,
            2 => self.raw(4) as u32,
            3 => VARIABLES[self.below(VARIABLES.len())].vr, // any type
            _ => {
                let of_type: Vec<usize> = (0..VARIABLES.len())
                    .filter(|&p| {
                        VARIABLES[p].ty == ty
                            && (!prefer_inputs
                                || k < 8
                                || VARIABLES[p].causality == Causality::Input)
                    })
                    .collect();
                VARIABLES[of_type[self.below(of_type.len())]].vr
            }
        }
    }

    fn lookup(&self, ty: VarType, vr: u32) -> Option<usize> {
        self.by_vr.get(&(ty_key(ty), vr)).copied()
    }

    /// [`Self::lookup`] for instance `k`: FMI 3.0 also has `time` ([`TIME`]).
    fn lookup_in(&self, k: usize, ty: VarType, vr: u32) -> Option<usize> {
        if self.slots[k].ver == Ver::Fmi3 && ty == VarType::Real && vr == VR_TIME {
            Some(TIME)
        } else {
            self.lookup(ty, vr)
        }
    }

    fn count(&mut self) -> usize {
        [0, 1, 1, 1, 2, 3, 4, 8][self.below(8)]
    }

    /// Whether the array of a call is passed as NULL.
    fn null_array(&mut self) -> bool {
        self.chance(10)
    }

    // ---- bookkeeping --------------------------------------------------------------------------

    /// Records a call for the trace of a violation: `call` formats it (from owned copies of
    /// its arguments), and runs only if a violation is reported.
    fn note(&mut self, k: usize, call: impl Fn() -> String + 'static) {
        self.stats.calls += 1;
        if self.trace.len() == 60 {
            self.trace.pop_front();
        }
        let state = self.slots[k].model.state;
        self.trace
            .push_back(Box::new(move || format!("[{k}:{state:?}] {}", call())));
    }

    #[track_caller]
    fn fail(&self, what: String) -> ! {
        let origin = match self.plan {
            Plan::Fmi2 => self.api.origin,
            _ => self.api3.origin,
        };
        let versions = [self.slots[0].ver, self.slots[1].ver];
        let mut msg = format!(
            "FMU robustness violation ({origin} functions, plan {:?}, instances {versions:?}): {what}\nrecent calls (oldest first):\n",
            self.plan
        );
        for t in &self.trace {
            msg.push_str("  ");
            msg.push_str(&t());
            msg.push('\n');
        }
        for (k, s) in self.slots.iter().enumerate() {
            if let Some(b) = s.sink.bad.borrow().as_ref() {
                msg.push_str(&format!("log of {k}: {b}\n"));
            }
            msg.push_str(&format!("last message of {k}: {}\n", s.sink.last.borrow()));
        }
        panic!("{msg}");
    }

    fn errors(&self, k: usize) -> usize {
        self.slots[k].sink.errors.get()
    }

    /// Checks `status` against `ex`, the log and the resulting state; applies the state change
    /// of an error; returns the outcome.
    #[track_caller]
    fn settle(
        &mut self,
        k: usize,
        f: F,
        status: fmi2Status,
        ex: Expect,
        errors_before: usize,
    ) -> Outcome {
        let bad = self.slots[k].sink.bad.borrow().clone();
        if let Some(b) = bad {
            self.fail(format!("{f:?}: malformed log message: {b}"));
        }
        let logged = self.errors(k) - errors_before;
        let with_logger = self.slots[k].logger;
        let ver = self.slots[k].ver;
        let outcome = match status {
            OK | WARNING => {
                if !ex.ok {
                    self.fail(format!(
                        "{f:?} returned {} but {ex:?}",
                        status_of(ver, status)
                    ));
                }
                if status == OK {
                    self.stats.ok += 1;
                } else {
                    self.stats.warning += 1;
                }
                Outcome::Ok
            }
            DISCARD => {
                if !ex.discard {
                    self.fail(format!(
                        "{f:?} returned {} but {ex:?}",
                        status_of(ver, DISCARD)
                    ));
                }
                self.stats.discard += 1;
                Outcome::Discard
            }
            ERROR => {
                if !(ex.rejected || ex.failed) {
                    self.fail(format!(
                        "{f:?} returned {} but {ex:?}",
                        status_of(ver, ERROR)
                    ));
                }
                if with_logger && logged != 1 {
                    self.fail(format!(
                        "{f:?} returned {} with {logged} logStatusError messages (expected 1)",
                        status_of(ver, ERROR)
                    ));
                }
                let before = self.slots[k].model.state;
                let message = std::env::var_os("MRDAMPER_FUZZ_VERBOSE")
                    .map(|_| self.slots[k].sink.last.borrow().clone());
                let outcome = if ex.rejected && ex.failed && before != Error {
                    let now = self.probe(k);
                    if !distinguishable(ver, now, before) {
                        // (FMI 3.0: a failure in Terminated would leave a state that allows the
                        // same calls; counted as rejected)
                        Outcome::Rejected
                    } else if now == Error {
                        Outcome::Failed
                    } else {
                        self.fail(format!(
                            "{f:?} returned {} and left the instance in {now:?} (from {before:?})",
                            status_of(ver, ERROR)
                        ));
                    }
                } else if ex.rejected {
                    Outcome::Rejected
                } else {
                    Outcome::Failed
                };
                if outcome == Outcome::Rejected {
                    self.stats.rejected += 1;
                    self.rejected_since_probe += 1;
                    if self.rejected_since_probe >= 4 && self.slots[k].model.exact {
                        self.rejected_since_probe = 0;
                        let now = self.probe(k);
                        if distinguishable(ver, now, before) {
                            self.fail(format!(
                                "{f:?} was rejected but changed the state from {before:?} to {now:?}"
                            ));
                        }
                    }
                } else {
                    self.stats.failed += 1;
                    self.slots[k].model.state = Error;
                    if let Some(message) = message {
                        eprintln!("failure ({}): {message}", self.slots[k].model.why);
                    }
                }
                outcome
            }
            other => self.fail(format!("{f:?} returned the invalid status {other}")),
        };
        if status != ERROR && self.errors(k) != errors_before {
            self.fail(format!(
                "{f:?} returned {} but logged an error",
                status_of(ver, status)
            ));
        }
        outcome
    }

    /// The state of instance `k`, found with calls that change nothing.
    fn probe(&mut self, k: usize) -> St {
        if self.slots[k].ver == Ver::Fmi3 {
            return self.probe3(k);
        }
        self.stats.probes += 1;
        let api = self.api;
        let c = self.slots[k].c;
        let mut b: fmi2Boolean = 7;
        // SAFETY: `c` is a live instance; the out-pointer is valid; the arrays have length 0.
        let st = unsafe {
            match ffi!(api.get_boolean_status)(c, fmi2StatusKind_fmi2Terminated, &mut b) {
                OK if b == 1 => Terminated,
                OK if b == 0 => StepComplete,
                ERROR => match ffi!(api.set_real)(c, ptr::null(), 0, ptr::null()) {
                    ERROR => Error,
                    OK => match ffi!(api.get_real)(c, ptr::null(), 0, ptr::null_mut()) {
                        OK => InitializationMode,
                        ERROR => Instantiated,
                        s => self.fail(format!("probe: fmi2GetReal(0) returned {s}")),
                    },
                    s => self.fail(format!("probe: fmi2SetReal(0) returned {s}")),
                },
                s => self.fail(format!(
                    "probe: fmi2GetBooleanStatus returned {s}, value {b}"
                )),
            }
        };
        let bad = self.slots[k].sink.bad.borrow().clone();
        if let Some(b) = bad {
            self.fail(format!("probe: malformed log message: {b}"));
        }
        st
    }

    /// The state of FMI 3.0 instance `k`, found with calls that change nothing: fmi3DoStep
    /// with h = -1 is refused in every state, but writes its outputs only in Step Mode (after
    /// the state machine let it run); setting no Float64 is allowed in Instantiated,
    /// Initialization Mode and Step Mode; getting none is not allowed in Instantiated. Returns
    /// `Error` for Terminated or error, which allow the same calls (see [`distinguishable`]).
    fn probe3(&mut self, k: usize) -> St {
        self.stats.probes += 1;
        let api = self.api3;
        let c = self.slots[k].c;
        let (mut event, mut terminate, mut early) = (true, true, true);
        let mut last = f64::from_bits(SENTINEL);
        // SAFETY: `c` is a live instance; the out-pointers are valid; the arrays have length 0.
        let st = unsafe {
            let s = ffi!(api.do_step)(
                c,
                0.0,
                -1.0,
                false,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            );
            if s != ERROR {
                self.fail(format!("probe: fmi3DoStep(h = -1) returned {s}"));
            }
            if last.to_bits() != SENTINEL {
                if event || terminate || early || !last.is_finite() {
                    self.fail(format!(
                        "probe: fmi3DoStep wrote eventHandlingNeeded = {event}, terminateSimulation = {terminate}, earlyReturn = {early}, lastSuccessfulTime = {last:e}"
                    ));
                }
                StepComplete
            } else {
                if !(event && terminate && early) {
                    self.fail("probe: fmi3DoStep wrote flags but not lastSuccessfulTime".into());
                }
                match ffi!(api.set_float64)(c, ptr::null(), 0, ptr::null(), 0) {
                    ERROR => Error,
                    OK => match ffi!(api.get_float64)(c, ptr::null(), 0, ptr::null_mut(), 0) {
                        OK => InitializationMode,
                        ERROR => Instantiated,
                        s => self.fail(format!("probe: fmi3GetFloat64(0) returned {s}")),
                    },
                    s => self.fail(format!("probe: fmi3SetFloat64(0) returned {s}")),
                }
            }
        };
        let bad = self.slots[k].sink.bad.borrow().clone();
        if let Some(b) = bad {
            self.fail(format!("probe: malformed log message: {b}"));
        }
        st
    }

    /// Whether `f` is allowed in the current state of instance `k` (by its version's table).
    fn legal_in(&self, k: usize, f: F) -> bool {
        let s = self.slots[k].model.state;
        match self.slots[k].ver {
            Ver::Fmi2 => legal(f, s),
            Ver::Fmi3 => legal3(f, s),
        }
    }

    /// The model's expectation for `f` given the state: `ex` if legal, else rejected.
    fn gate(&self, k: usize, f: F, ex: Expect) -> Expect {
        if self.legal_in(k, f) {
            ex
        } else {
            REJECT
        }
    }

    // ---- the run ------------------------------------------------------------------------------

    /// Runs up to `max_ops` operations (fewer if the source runs out), then frees everything.
    pub fn run(mut self, max_ops: usize) -> Stats {
        self.stats.sequences = 1;
        for _ in 0..max_ops {
            if self.exhausted {
                break;
            }
            let k = self.below(2);
            if self.slots[k].c.is_null() {
                let valid = !self.chance(4);
                self.op_instantiate(k, valid);
                continue;
            }
            self.op(k);
        }
        self.finish();
        self.stats
    }

    fn finish(&mut self) {
        for k in 0..2 {
            if !self.slots[k].c.is_null() {
                if std::thread::panicking() {
                    let (api, api3) = (self.api, self.api3);
                    // SAFETY: a live instance, freed once (the slot forgets it).
                    unsafe {
                        match self.slots[k].ver {
                            Ver::Fmi2 => ffi!(api.free_instance)(self.slots[k].c),
                            Ver::Fmi3 => ffi!(api3.free_instance)(self.slots[k].c),
                        }
                    }
                    self.slots[k].c = ptr::null_mut();
                } else {
                    self.free_instance(k);
                }
            }
        }
    }

    fn op(&mut self, k: usize) {
        // (FMI 2.0, FMI 3.0) weights. The FMI 2.0 column is the table of the FMI 2.0-only
        // interpreter: the same choices draw the same operations.
        const WEIGHTS: [(usize, usize); 40] = [
            (1, 1), // 0 free instance
            (1, 1), // 1 NULL instance
            (1, 1), // 2 platform/version
            (2, 2), // 3 set debug logging
            (2, 2), // 4 FMI 2.0: setup experiment; FMI 3.0: enter init, hostile experiment
            (3, 3), // 5 enter init (FMI 3.0: the default experiment)
            (3, 3), // 6 exit init
            (1, 1), // 7 terminate
            (1, 1), // 8 reset
            (4, 4), // 9 get real
            (1, 1), // 10 get integer
            (1, 1), // 11 get boolean
            (1, 1), // 12 get string (FMI 3.0: of any type without variables)
            (5, 5), // 13 set real
            (1, 1), // 14 set integer
            (1, 1), // 15 set boolean
            (1, 1), // 16 set string (FMI 3.0: of any type without variables)
            (3, 3), // 17 get FMU state
            (3, 3), // 18 set FMU state
            (3, 3), // 19 free FMU state
            (1, 1), // 20 serialized size
            (2, 2), // 21 serialize
            (3, 3), // 22 deserialize
            (1, 1), // 23 directional derivative (FMI 3.0: not supported)
            (2, 0), // 24 input derivatives (none in FMI 3.0)
            (1, 1), // 25 output derivatives (FMI 3.0: not supported)
            (8, 8), // 26 do step
            (1, 0), // 27 cancel step (none in FMI 3.0)
            (2, 0), // 28 status functions (none in FMI 3.0)
            (3, 3), // 29 nominal run
            (1, 1), // 30 probe
            (1, 1), // 31 instantiate over (a second instance in the other slot is independent)
            (1, 1), // 32 free FMU state: the state-for-address misuse (fmusim 0.0.39)
            (1, 1), // 33 get FMU state into a bad slot
            (1, 1), // 34 set FMU state with a bad handle
            (1, 1), // 35 deserialize a mutated blob
            (0, 3), // 36 FMI 3.0: the other unsupported functions
            (0, 2), // 37 FMI 3.0: time (value reference 999)
            (0, 1), // 38 FMI 3.0: an FMI 2.0 and an FMI 3.0 twin, bit for bit
            (0, 1), // 39 FMI 3.0: a run with a parameter that makes the steps fail
        ];
        let ver = self.slots[k].ver;
        let weight = |op: usize| match ver {
            Ver::Fmi2 => WEIGHTS[op].0,
            Ver::Fmi3 => WEIGHTS[op].1,
        };
        let total: usize = (0..WEIGHTS.len()).map(weight).sum();
        let mut pick = self.below(total);
        let mut op = 0;
        while pick >= weight(op) {
            pick -= weight(op);
            op += 1;
        }
        match op {
            0 => self.free_instance(k),
            1 => self.op_null_component(ver),
            2 => self.op_platform(ver),
            3 => self.op_set_debug_logging(k),
            4 if ver == Ver::Fmi2 => self.op_setup_experiment(k),
            4 => {
                let experiment = self.experiment();
                self.enter_initialization_mode3(k, experiment);
            }
            5 => self.simple(k, F::EnterInitializationMode),
            6 => self.simple(k, F::ExitInitializationMode),
            7 => self.simple(k, F::Terminate),
            8 => self.simple(k, F::Reset),
            9 => {
                let vrs = self.vrs(k, VarType::Real, false);
                self.get_real(k, &vrs, false);
            }
            10 => self.op_get_int_bool(k, VarType::Integer),
            11 => self.op_get_int_bool(k, VarType::Boolean),
            12 if ver == Ver::Fmi2 => self.op_strings(k, true),
            12 => self.op_other_types3(k, true),
            13 => self.op_set_real(k),
            14 => self.op_set_int_bool(k, VarType::Integer),
            15 => self.op_set_int_bool(k, VarType::Boolean),
            16 if ver == Ver::Fmi2 => self.op_strings(k, false),
            16 => self.op_other_types3(k, false),
            17 | 33 => {
                let a = if op == 17 && !self.chance(3) {
                    self.own_or_fresh(k)
                } else {
                    self.handle_arg(k, true)
                };
                self.get_fmu_state(k, a);
            }
            18 | 34 => {
                let a = if op == 18 && !self.chance(4) {
                    self.own_or_fresh(k)
                } else {
                    self.handle_arg(k, false)
                };
                self.set_fmu_state(k, a);
            }
            19 | 32 => {
                let a = if op == 32 {
                    match self.own_or_fresh(k) {
                        HandleArg::Own(h) => HandleArg::StateAsAddress(h),
                        other => other,
                    }
                } else if self.chance(3) {
                    self.handle_arg(k, true)
                } else {
                    self.own_or_fresh(k)
                };
                self.free_fmu_state(k, a);
            }
            20 => self.op_serialized_size(k),
            21 => self.op_serialize(k),
            22 | 35 => self.op_deserialize(k, op == 35),
            23 if ver == Ver::Fmi2 => self.op_directional(k),
            23 => self.unsupported3(k, UNSUPPORTED_DIRECTIONAL),
            24 => self.op_input_derivatives(k),
            25 if ver == Ver::Fmi2 => self.op_output_derivatives(k),
            25 => self.unsupported3(k, UNSUPPORTED_OUTPUT_DERIVATIVES),
            26 => self.op_do_step(k),
            27 => self.simple(k, F::CancelStep),
            28 => self.op_status(k),
            29 => self.op_nominal_run(k),
            30 => {
                let now = self.probe(k);
                let m = &self.slots[k].model;
                if distinguishable(ver, now, m.state) {
                    self.fail(format!("probe found {now:?}, the model says {:?}", m.state));
                }
            }
            31 => {
                let other = 1 - k;
                if self.slots[other].c.is_null() {
                    let valid = !self.chance(3);
                    self.op_instantiate(other, valid);
                } else {
                    self.op_do_step(other);
                }
            }
            36 => {
                let which = self.below(UNSUPPORTED3);
                self.unsupported3(k, which);
            }
            37 => self.op_time3(k),
            38 => self.op_twin(),
            39 => self.op_failing_run3(k),
            _ => unreachable!(),
        }
    }

    // ---- instantiate and free -----------------------------------------------------------------

    fn op_instantiate(&mut self, k: usize, valid: bool) {
        let ver = match self.plan {
            Plan::Fmi2 => Ver::Fmi2,
            Plan::Fmi3 => Ver::Fmi3,
            Plan::Mixed => {
                if self.chance(2) {
                    Ver::Fmi2
                } else {
                    Ver::Fmi3
                }
            }
        };
        match ver {
            Ver::Fmi2 => self.op_instantiate2(k, valid),
            Ver::Fmi3 => self.op_instantiate3(k, valid),
        }
    }

    fn op_instantiate2(&mut self, k: usize, valid: bool) {
        let names: [&[u8]; 5] = [b"A", b"inst%d%s\\n", b"", b"\xff\xfe", b"NULL"];
        let name_i = if valid { self.below(2) } else { self.below(5) };
        let name_raw = names[name_i];
        let name_c = CString::new(name_raw).expect("no NUL");
        let name_ptr = if name_i == 4 {
            ptr::null()
        } else {
            name_c.as_ptr()
        };
        let fmu_type = if valid || !self.chance(2) {
            fmi2Type_fmi2CoSimulation
        } else {
            [fmi2Type_fmi2ModelExchange, 2, u32::MAX][self.below(3)]
        };
        let right = guid();
        let guids = [
            right.clone(),
            CString::new("{00000000-0000-0000-0000-000000000000}").expect("no NUL"),
            CString::new("").expect("no NUL"),
            CString::new(format!("{}x", description::GUID)).expect("no NUL"),
        ];
        let guid_i = if valid || !self.chance(2) {
            0
        } else {
            self.below(5)
        };
        let guid_ptr = guids.get(guid_i).map_or(ptr::null(), |g| g.as_ptr());
        let functions = if valid || !self.chance(4) { 1 } else { 0 };
        let logger = !self.chance(6);
        let logging_on = [0, 1, 2, -1][self.below(4)];
        let visible = [0, 1][self.below(2)];
        let resource = c"file:///nonexistent/resources/";
        let resource_ptr = if self.chance(2) {
            ptr::null()
        } else {
            resource.as_ptr()
        };
        let name_ok = name_i < 2;
        let expect_instance =
            functions == 1 && name_ok && fmu_type == fmi2Type_fmi2CoSimulation && guid_i == 0;
        let slot = &mut self.slots[k];
        // the slot has no instance: nothing refers to its sink any more
        *slot.sink = Sink::new(if name_ok {
            std::str::from_utf8(name_raw).expect("utf-8")
        } else {
            "?"
        });
        slot.logger = logger && functions == 1;
        let cb = callbacks(&slot.sink, logger);
        let cb_ptr: *const fmi2CallbackFunctions = if functions == 1 { &cb } else { ptr::null() };
        let api = self.api;
        // SAFETY: every string is NUL-terminated or NULL, `cb` is valid for the call, and the
        // sink it points to lives in the slot for as long as the instance.
        let c = unsafe {
            ffi!(api.instantiate)(
                name_ptr,
                fmu_type,
                guid_ptr,
                resource_ptr,
                cb_ptr,
                visible,
                logging_on,
            )
        };
        self.note(k, move || {
            format!(
                "fmi2Instantiate(name #{name_i}, type {fmu_type}, guid #{guid_i}, functions {functions}, logger {logger}, loggingOn {logging_on}) -> {c:p}"
            )
        });
        let errors = self.slots[k].sink.errors.get();
        let bad = self.slots[k].sink.bad.borrow().clone();
        if let Some(b) = bad {
            self.fail(format!("fmi2Instantiate: malformed log message: {b}"));
        }
        if expect_instance == c.is_null() {
            self.fail(format!(
                "fmi2Instantiate returned {c:p}, expected {}",
                if expect_instance {
                    "an instance"
                } else {
                    "NULL"
                }
            ));
        }
        if c.is_null() {
            if self.slots[k].logger && errors != 1 {
                self.fail(format!(
                    "fmi2Instantiate refused with {errors} error messages (expected 1)"
                ));
            }
            self.stats.rejected += 1;
        } else {
            if errors != 0 {
                self.fail("fmi2Instantiate succeeded but logged an error".into());
            }
            let slot = &mut self.slots[k];
            slot.c = c;
            slot.ver = Ver::Fmi2;
            slot.model = Model::fresh();
            slot.handles.clear();
            self.stats.instances += 1;
            self.stats.ok += 1;
        }
    }

    /// fmi3InstantiateCoSimulation with valid or hostile arguments, or (an invalid
    /// instantiation) fmi3InstantiateModelExchange / fmi3InstantiateScheduledExecution, which
    /// this FMU does not implement.
    fn op_instantiate3(&mut self, k: usize, valid: bool) {
        let names: [&[u8]; 6] = [b"A", b"inst%d%s\\n", b"", b"\xff\xfe", b"  ", b"NULL"];
        let name_i = if valid { self.below(2) } else { self.below(6) };
        let name_raw = names[name_i];
        let name_c = CString::new(name_raw).expect("no NUL");
        let name_ptr = if name_i == 5 {
            ptr::null()
        } else {
            name_c.as_ptr()
        };
        // 0: Co-Simulation, 1: Model Exchange, 2: Scheduled Execution
        let interface = if valid || !self.chance(3) {
            0
        } else {
            1 + self.below(2)
        };
        let right = guid();
        let tokens = [
            right.clone(),
            CString::new("{00000000-0000-0000-0000-000000000000}").expect("no NUL"),
            CString::new("").expect("no NUL"),
            CString::new(format!("{}x", description::GUID)).expect("no NUL"),
        ];
        let token_i = if valid || !self.chance(2) {
            0
        } else {
            self.below(5)
        };
        let token_ptr = tokens.get(token_i).map_or(ptr::null(), |g| g.as_ptr());
        let logger = !self.chance(6);
        let flags = self.raw(1);
        let (visible, logging_on, event_mode_used, early_return_allowed) = (
            flags & 1 != 0,
            flags & 2 != 0,
            flags & 4 != 0,
            flags & 8 != 0,
        );
        let required: Vec<u32> = if self.chance(3) {
            let n = self.count();
            (0..n).map(|_| self.vr(VarType::Real, false)).collect()
        } else {
            Vec::new()
        };
        let resource = c"/nonexistent/resources/";
        let resource_ptr = if self.chance(2) {
            ptr::null()
        } else {
            resource.as_ptr()
        };
        let name_ok = name_i < 2;
        let expect_instance = interface == 0 && name_ok && token_i == 0;
        let slot = &mut self.slots[k];
        // the slot has no instance: nothing refers to its sink any more
        *slot.sink = Sink::new(if name_ok {
            std::str::from_utf8(name_raw).expect("utf-8")
        } else {
            "?"
        });
        slot.logger = logger;
        let env: f3::fmi3InstanceEnvironment = (&*slot.sink as *const Sink).cast_mut().cast();
        let api = self.api3;
        // SAFETY: every string is NUL-terminated or NULL, `required` holds as many value
        // references as passed, and the sink the environment points to lives in the slot for
        // as long as the instance.
        let c = unsafe {
            match interface {
                0 => ffi!(api.instantiate_co_simulation)(
                    name_ptr,
                    token_ptr,
                    resource_ptr,
                    visible,
                    logging_on,
                    event_mode_used,
                    early_return_allowed,
                    if required.is_empty() {
                        ptr::null()
                    } else {
                        required.as_ptr()
                    },
                    required.len(),
                    env,
                    log_message(logger),
                    intermediate_update_callback(),
                ),
                1 => ffi!(api.instantiate_model_exchange)(
                    name_ptr,
                    token_ptr,
                    resource_ptr,
                    visible,
                    logging_on,
                    env,
                    log_message(logger),
                ),
                _ => ffi!(api.instantiate_scheduled_execution)(
                    name_ptr,
                    token_ptr,
                    resource_ptr,
                    visible,
                    logging_on,
                    env,
                    log_message(logger),
                    None,
                    None,
                    None,
                ),
            }
        };
        let n_required = required.len();
        self.note(k, move || {
            format!(
                "fmi3Instantiate{}(name #{name_i}, token #{token_i}, logger {logger}, flags {flags:#x}, {n_required} required) -> {c:p}",
                ["CoSimulation", "ModelExchange", "ScheduledExecution"][interface]
            )
        });
        let errors = self.slots[k].sink.errors.get();
        let bad = self.slots[k].sink.bad.borrow().clone();
        if let Some(b) = bad {
            self.fail(format!("fmi3Instantiate: malformed log message: {b}"));
        }
        if expect_instance == c.is_null() {
            self.fail(format!(
                "fmi3Instantiate returned {c:p}, expected {}",
                if expect_instance {
                    "an instance"
                } else {
                    "NULL"
                }
            ));
        }
        if c.is_null() {
            if self.slots[k].logger && errors != 1 {
                self.fail(format!(
                    "fmi3Instantiate refused with {errors} error messages (expected 1)"
                ));
            }
            self.stats.rejected += 1;
        } else {
            if errors != 0 {
                self.fail("fmi3InstantiateCoSimulation succeeded but logged an error".into());
            }
            let slot = &mut self.slots[k];
            slot.c = c;
            slot.ver = Ver::Fmi3;
            slot.model = Model::fresh();
            slot.handles.clear();
            self.stats.instances += 1;
            self.stats.ok += 1;
        }
    }

    fn free_instance(&mut self, k: usize) {
        let (api, api3) = (self.api, self.api3);
        let c = self.slots[k].c;
        let ver = self.slots[k].ver;
        self.note(k, move || format!("{ver:?} FreeInstance"));
        // SAFETY: a live instance, freed once; the slot forgets it right after.
        unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.free_instance)(c),
                Ver::Fmi3 => ffi!(api3.free_instance)(c),
            }
        }
        let bad = self.slots[k].sink.bad.borrow().clone();
        if let Some(b) = bad {
            self.fail(format!("{ver:?} FreeInstance: malformed log message: {b}"));
        }
        let slot = &mut self.slots[k];
        slot.c = ptr::null_mut();
        let freed: Vec<usize> = slot.handles.drain(..).map(|(h, _)| h).collect();
        self.dead.push(c as usize);
        self.dead.extend(freed);
        self.trim_dead();
    }

    fn trim_dead(&mut self) {
        if self.dead.len() > 16 {
            let n = self.dead.len() - 16;
            self.dead.drain(..n);
        }
    }

    /// Every function of `ver` with a NULL instance: an error, nothing else happens.
    fn op_null_component(&mut self, ver: Ver) {
        if ver == Ver::Fmi3 {
            return self.op_null_instance3();
        }
        let api = self.api;
        let which = self.below(34);
        let n = ptr::null_mut();
        let mut real = 0.0;
        let mut int = 0;
        let mut state: fmi2FMUstate = ptr::null_mut();
        let mut size = 0usize;
        let mut status = OK;
        let vr = 0u32;
        // SAFETY: every pointer argument is valid or NULL; the instance is NULL.
        let s = unsafe {
            match which {
                0 => ffi!(api.set_debug_logging)(n, 1, 0, ptr::null()),
                1 => ffi!(api.setup_experiment)(n, 0, 0.0, 0.0, 0, 0.0),
                2 => ffi!(api.enter_initialization_mode)(n),
                3 => ffi!(api.exit_initialization_mode)(n),
                4 => ffi!(api.terminate)(n),
                5 => ffi!(api.reset)(n),
                6 => ffi!(api.get_real)(n, &vr, 1, &mut real),
                7 => ffi!(api.get_integer)(n, &vr, 1, &mut int),
                8 => ffi!(api.get_boolean)(n, &vr, 1, &mut int),
                9 => ffi!(api.get_string)(n, ptr::null(), 0, ptr::null_mut()),
                10 => ffi!(api.set_real)(n, &vr, 1, &real),
                11 => ffi!(api.set_integer)(n, &vr, 1, &int),
                12 => ffi!(api.set_boolean)(n, &vr, 1, &int),
                13 => ffi!(api.set_string)(n, ptr::null(), 0, ptr::null()),
                14 => ffi!(api.get_fmu_state)(n, &mut state),
                15 => ffi!(api.set_fmu_state)(n, ptr::null_mut()),
                16 => ffi!(api.free_fmu_state)(n, &mut state),
                17 => ffi!(api.serialized_fmu_state_size)(n, ptr::null_mut(), &mut size),
                18 => ffi!(api.serialize_fmu_state)(n, ptr::null_mut(), ptr::null_mut(), 0),
                19 => ffi!(api.de_serialize_fmu_state)(n, ptr::null(), 0, &mut state),
                20 => ffi!(api.get_directional_derivative)(
                    n,
                    ptr::null(),
                    0,
                    ptr::null(),
                    0,
                    ptr::null(),
                    ptr::null_mut(),
                ),
                21 => ffi!(api.set_real_input_derivatives)(n, &vr, 1, &int, &real),
                22 => ffi!(api.get_real_output_derivatives)(n, &vr, 1, &int, &mut real),
                23 => ffi!(api.do_step)(n, 0.0, 1e-3, 0),
                24 => ffi!(api.cancel_step)(n),
                25 => ffi!(api.get_status)(n, 0, &mut status),
                26 => ffi!(api.get_real_status)(n, 2, &mut real),
                27 => ffi!(api.get_integer_status)(n, 2, &mut int),
                28 => ffi!(api.get_boolean_status)(n, 3, &mut int),
                29 => ffi!(api.get_string_status)(n, 1, &mut ptr::null()),
                _ => {
                    ffi!(api.free_instance)(n);
                    ERROR
                }
            }
        };
        self.note(0, move || {
            format!("function #{which} with a NULL instance -> {s}")
        });
        if s != ERROR {
            self.fail(format!(
                "function #{which} with a NULL instance returned {}",
                status_name(s)
            ));
        }
        if !state.is_null() {
            self.fail("a NULL instance issued an FMU state".into());
        }
    }

    /// Every FMI 3.0 function that takes an instance, with NULL: fmi3Error, nothing written.
    fn op_null_instance3(&mut self) {
        const COMMON: usize = 18;
        const OTHER: usize = 2 * OTHER_TYPES.len();
        let api = self.api3;
        let which = self.below(COMMON + UNSUPPORTED3 + OTHER + 1);
        let n = ptr::null_mut();
        let mut real = f64::from_bits(SENTINEL);
        let mut int = SENTINEL_I;
        let mut b = true;
        let mut state: f3::fmi3FMUState = ptr::null_mut();
        let mut size = usize::MAX;
        let (mut event, mut terminate, mut early) = (true, true, true);
        let vr = 0u32;
        let mut scratch = Scratch::new(&[0; 8]);
        let mut other = OtherBuffers::new();
        // SAFETY: every pointer argument is valid or NULL; the instance is NULL.
        let s = unsafe {
            match which {
                0 => ffi!(api.set_debug_logging)(n, true, 0, ptr::null()),
                1 => ffi!(api.enter_initialization_mode)(n, false, 0.0, 0.0, false, 0.0),
                2 => ffi!(api.exit_initialization_mode)(n),
                3 => ffi!(api.terminate)(n),
                4 => ffi!(api.reset)(n),
                5 => ffi!(api.get_float64)(n, &vr, 1, &mut real, 1),
                6 => ffi!(api.get_int32)(n, &vr, 1, &mut int, 1),
                7 => ffi!(api.get_boolean)(n, &vr, 1, &mut b, 1),
                8 => ffi!(api.set_float64)(n, &vr, 1, &real, 1),
                9 => ffi!(api.set_int32)(n, &vr, 1, &int, 1),
                10 => ffi!(api.set_boolean)(n, &vr, 1, &b, 1),
                11 => ffi!(api.get_fmu_state)(n, &mut state),
                12 => ffi!(api.set_fmu_state)(n, ptr::null_mut()),
                13 => ffi!(api.free_fmu_state)(n, &mut state),
                14 => ffi!(api.serialized_fmu_state_size)(n, ptr::null_mut(), &mut size),
                15 => ffi!(api.serialize_fmu_state)(n, ptr::null_mut(), ptr::null_mut(), 0),
                16 => ffi!(api.deserialize_fmu_state)(n, ptr::null(), 0, &mut state),
                17 => ffi!(api.do_step)(
                    n,
                    0.0,
                    1e-3,
                    false,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut real,
                ),
                w if w < COMMON + UNSUPPORTED3 => {
                    call_unsupported3(&api, n, w - COMMON, 1, &mut scratch).0
                }
                w if w < COMMON + UNSUPPORTED3 + OTHER => {
                    let i = w - COMMON - UNSUPPORTED3;
                    let vrs = [0u32];
                    call_other3(&api, n, i / 2, i % 2 == 0, vrs.as_ptr(), 1, 1, &mut other).0
                }
                _ => {
                    ffi!(api.free_instance)(n);
                    ERROR
                }
            }
        };
        self.note(0, move || {
            format!("FMI 3.0 function #{which} with a NULL instance -> {s}")
        });
        if s != ERROR {
            self.fail(format!(
                "FMI 3.0 function #{which} with a NULL instance returned {}",
                status_of(Ver::Fmi3, s)
            ));
        }
        if !state.is_null()
            || real.to_bits() != SENTINEL
            || int != SENTINEL_I
            || !(b && event && terminate && early)
            || size != usize::MAX
            || !scratch.untouched()
            || !other.untouched()
        {
            self.fail(format!(
                "FMI 3.0 function #{which} with a NULL instance wrote an output"
            ));
        }
    }

    fn op_platform(&mut self, ver: Ver) {
        if ver == Ver::Fmi3 {
            let api = self.api3;
            // SAFETY: a static string.
            let v = unsafe { std::ffi::CStr::from_ptr(ffi!(api.get_version)()) };
            self.note(0, || "fmi3GetVersion".into());
            if v != c"3.0" {
                self.fail(format!("fmi3GetVersion: {v:?}"));
            }
            return;
        }
        let api = self.api;
        // SAFETY: static strings.
        let (p, v) = unsafe {
            (
                std::ffi::CStr::from_ptr(ffi!(api.get_types_platform)()),
                std::ffi::CStr::from_ptr(ffi!(api.get_version)()),
            )
        };
        self.note(0, || "fmi2GetTypesPlatform, fmi2GetVersion".into());
        if p != c"default" || v != c"2.0" {
            self.fail(format!("platform {p:?}, version {v:?}"));
        }
    }

    // ---- mode changes -------------------------------------------------------------------------

    fn op_set_debug_logging(&mut self, k: usize) {
        let pool: [&[u8]; 10] = [
            b"logAll",
            b"logEvents",
            b"logStatusWarning",
            b"logStatusError",
            b"logCalls",
            b"logBogus",
            b"",
            b"100%d%n",
            b"\xc3\x28",
            b"NULL",
        ];
        let n = self.count();
        let on = [0, 1, 2][self.below(3)];
        let picks: Vec<usize> = (0..n)
            .map(|_| {
                if self.chance(3) {
                    self.below(10)
                } else {
                    self.below(5)
                }
            })
            .collect();
        let strings: Vec<CString> = pool
            .iter()
            .map(|s| CString::new(*s).expect("no NUL"))
            .collect();
        let ptrs: Vec<*const c_char> = picks
            .iter()
            .map(|&i| {
                if i == 9 {
                    ptr::null()
                } else {
                    strings[i].as_ptr()
                }
            })
            .collect();
        let null = n > 0 && self.null_array();
        let arr = if null { ptr::null() } else { ptrs.as_ptr() };
        let ex = if n == 0 {
            SUCCEED
        } else if null || picks.iter().any(|&i| i >= 5) {
            REJECT
        } else {
            SUCCEED
        };
        let ex = self.gate(k, F::SetDebugLogging, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let ver = self.slots[k].ver;
        // SAFETY: `arr` is NULL or holds n pointers, each NULL or NUL-terminated.
        let s = unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.set_debug_logging)(c, on, n, arr),
                Ver::Fmi3 => ffi!(api3.set_debug_logging)(c, on != 0, n, arr),
            }
        };
        self.note(k, move || {
            format!("{ver:?} SetDebugLogging({on}, {n}, {picks:?}, null {null}) -> {s}")
        });
        self.settle(k, F::SetDebugLogging, s, ex, e0);
    }

    /// The arguments of fmi2SetupExperiment (and of fmi3EnterInitializationMode), mostly
    /// ordinary, often hostile.
    fn experiment(&mut self) -> Experiment {
        let tol_defined = [0, 1, 1, 2][self.below(4)];
        let tol = [1e-6, 1e-9, 1e-4, 1e-20, 0.0, -1e-6, f64::NAN, f64::INFINITY][self.below(8)];
        let start = if self.chance(2) {
            0.0
        } else {
            [
                1.5,
                -3.0,
                1e6,
                1e300,
                f64::NAN,
                f64::INFINITY,
                5e-324,
                -0.0,
                f64::from_bits(self.raw(8)),
            ][self.below(9)]
        };
        let stop_defined = [0, 0, 1, 3][self.below(4)];
        let stop = [
            start + 1.0,
            start + 0.05,
            start,
            start - 1.0,
            f64::NAN,
            f64::INFINITY,
            1e300,
        ][self.below(7)];
        Experiment {
            tol_defined,
            tol,
            start,
            stop_defined,
            stop,
        }
    }

    /// What the model learns from an accepted experiment.
    fn apply_experiment(&mut self, k: usize, e: Experiment) {
        let m = &mut self.slots[k].model;
        m.start_time = e.start;
        m.time = e.start;
        m.stop_time = (e.stop_defined != 0).then_some(e.stop);
        m.tight = e.tol_defined != 0 && e.tol < 1e-9;
        if e.start.abs() > 1e6 {
            m.mark("start time");
        }
    }

    fn op_setup_experiment(&mut self, k: usize) {
        let e = self.experiment();
        let Experiment {
            tol_defined,
            tol,
            start,
            stop_defined,
            stop,
        } = e;
        let ex = self.gate(
            k,
            F::SetupExperiment,
            if e.acceptable() { SUCCEED } else { REJECT },
        );
        let (api, c, e0) = (self.api, self.slots[k].c, self.errors(k));
        // SAFETY: a live instance.
        let s =
            unsafe { ffi!(api.setup_experiment)(c, tol_defined, tol, start, stop_defined, stop) };
        self.note(k, move || {
            format!("fmi2SetupExperiment({tol_defined}, {tol:e}, {start:e}, {stop_defined}, {stop:e}) -> {s}")
        });
        if self.settle(k, F::SetupExperiment, s, ex, e0) == Outcome::Ok {
            self.apply_experiment(k, e);
        }
    }

    /// fmi3EnterInitializationMode with the experiment `e`: refused, without entering
    /// Initialization Mode, if the experiment is not acceptable.
    fn enter_initialization_mode3(&mut self, k: usize, e: Experiment) {
        let f = F::EnterInitializationMode;
        let ex = self.gate(k, f, if e.acceptable() { SUCCEED } else { REJECT });
        let (api, c, e0) = (self.api3, self.slots[k].c, self.errors(k));
        let Experiment {
            tol_defined,
            tol,
            start,
            stop_defined,
            stop,
        } = e;
        // SAFETY: a live instance.
        let s = unsafe {
            ffi!(api.enter_initialization_mode)(
                c,
                tol_defined != 0,
                tol,
                start,
                stop_defined != 0,
                stop,
            )
        };
        self.note(k, move || {
            format!("fmi3EnterInitializationMode({tol_defined}, {tol:e}, {start:e}, {stop_defined}, {stop:e}) -> {s}")
        });
        if self.settle(k, f, s, ex, e0) == Outcome::Ok {
            self.apply_experiment(k, e);
            self.slots[k].model.state = InitializationMode;
        }
    }

    /// Functions without arguments (besides the instance); FMI 3.0's EnterInitializationMode
    /// with the default experiment.
    fn simple(&mut self, k: usize, f: F) {
        let ver = self.slots[k].ver;
        if ver == Ver::Fmi3 && f == F::EnterInitializationMode {
            return self.enter_initialization_mode3(k, Experiment::DEFAULT);
        }
        let m = &self.slots[k].model;
        let ex = match f {
            F::EnterInitializationMode | F::Terminate | F::Reset => SUCCEED,
            F::ExitInitializationMode => match (m.exact, m.consistent()) {
                (true, Some(true)) => SUCCEED,
                (true, Some(false)) => REJECT,
                _ => SUCCEED.or(REJECT),
            },
            F::CancelStep => REJECT,
            _ => unreachable!(),
        };
        let ex = self.gate(k, f, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        // SAFETY: a live instance.
        let s = unsafe {
            match (ver, f) {
                (Ver::Fmi2, F::EnterInitializationMode) => ffi!(api.enter_initialization_mode)(c),
                (Ver::Fmi2, F::ExitInitializationMode) => ffi!(api.exit_initialization_mode)(c),
                (Ver::Fmi2, F::Terminate) => ffi!(api.terminate)(c),
                (Ver::Fmi2, F::Reset) => ffi!(api.reset)(c),
                (Ver::Fmi2, _) => ffi!(api.cancel_step)(c),
                (Ver::Fmi3, F::ExitInitializationMode) => ffi!(api3.exit_initialization_mode)(c),
                (Ver::Fmi3, F::Terminate) => ffi!(api3.terminate)(c),
                (Ver::Fmi3, F::Reset) => ffi!(api3.reset)(c),
                (Ver::Fmi3, _) => unreachable!("{f:?}: no such FMI 3.0 function"),
            }
        };
        self.note(k, move || format!("{ver:?} {f:?} -> {s}"));
        if self.settle(k, f, s, ex, e0) == Outcome::Ok {
            let m = &mut self.slots[k].model;
            match f {
                F::EnterInitializationMode => m.state = InitializationMode,
                F::ExitInitializationMode => {
                    m.state = StepComplete;
                    m.time = m.start_time;
                }
                F::Terminate => m.state = Terminated,
                F::Reset => *m = Model::fresh(),
                _ => unreachable!(),
            }
        }
    }

    // ---- getters ------------------------------------------------------------------------------

    /// Value references for instance `k`: FMI 3.0's sometimes include `time`.
    fn vrs(&mut self, k: usize, ty: VarType, prefer_inputs: bool) -> Vec<u32> {
        let n = self.count();
        let fmi3 = self.slots[k].ver == Ver::Fmi3;
        (0..n)
            .map(|_| {
                if fmi3 && self.chance(16) {
                    VR_TIME
                } else {
                    self.vr(ty, prefer_inputs)
                }
            })
            .collect()
    }

    /// FMI 3.0's `nValues` for `n` value references of scalars: mostly `n`, sometimes not
    /// (FMI 2.0 has no such argument: `n`, and nothing drawn).
    fn n_values(&mut self, k: usize, n: usize) -> usize {
        if self.slots[k].ver == Ver::Fmi2 || !self.chance(10) {
            return n;
        }
        let d = 1 + self.below(3);
        if n >= d && self.chance(2) {
            n - d
        } else {
            n + d
        }
    }

    /// `fmi2GetReal` / `fmi3GetFloat64` of `vrs` (`nominal`: valid arrays).
    fn get_real(&mut self, k: usize, vrs: &[u32], nominal: bool) {
        let n = vrs.len();
        let null_vr = !nominal && n > 0 && self.null_array();
        let null_out = !nominal && n > 0 && self.null_array();
        let nv = if nominal { n } else { self.n_values(k, n) };
        let ver = self.slots[k].ver;
        let mut out = vec![f64::from_bits(SENTINEL); n.max(nv)];
        let positions: Vec<Option<usize>> = vrs
            .iter()
            .map(|&r| self.lookup_in(k, VarType::Real, r))
            .collect();
        let m = &self.slots[k].model;
        // the values are produced in order: an unknown reference is reported when reached,
        // after the outputs before it were computed (which may fail)
        let known = positions.iter().take_while(|p| p.is_some()).count();
        let any_output = positions[..known]
            .iter()
            .any(|p| p.is_some_and(|p| p != TIME && VARIABLES[p].causality == Causality::Output));
        let ex = if nv != n {
            // FMI 3.0: nValues must be nValueReferences (scalars)
            REJECT
        } else if n == 0 {
            SUCCEED
        } else if null_vr || null_out || (known < n && !any_output) {
            REJECT
        } else if known < n {
            // the outputs before the unknown reference: rejected if they cannot be computed
            // (inconsistent parameters in initialization mode), failed if one is not finite
            if m.hostile || !m.exact {
                REJECT.maybe_fail()
            } else {
                REJECT
            }
        } else if any_output && m.state == InitializationMode {
            match (m.exact, m.consistent()) {
                (true, Some(true)) if !m.hostile => SUCCEED,
                (true, Some(true)) => SUCCEED.maybe_fail(),
                (true, Some(false)) => REJECT,
                _ => SUCCEED.or(REJECT).maybe_fail(),
            }
        } else if any_output && (m.hostile || !m.exact) {
            SUCCEED.maybe_fail()
        } else {
            SUCCEED
        };
        let ex = self.gate(k, F::GetReal, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let vr_ptr = if null_vr { ptr::null() } else { vrs.as_ptr() };
        let out_ptr = if null_out {
            ptr::null_mut()
        } else {
            out.as_mut_ptr()
        };
        // SAFETY: the arrays are NULL or hold n (values: max(n, nValues)) elements.
        let s = unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.get_real)(c, vr_ptr, n, out_ptr),
                Ver::Fmi3 => ffi!(api3.get_float64)(c, vr_ptr, n, out_ptr, nv),
            }
        };
        let (vrs_c, out_c) = (vrs.to_vec(), out.clone());
        self.note(k, move || {
            format!("{ver:?} GetReal({vrs_c:?}, nValues {nv}, null {null_vr}/{null_out}) -> {s} {out_c:?}")
        });
        // After an error the values are undefined (FMI 2.0 §2.1.3): nothing to check then.
        if self.settle(k, F::GetReal, s, ex, e0) == Outcome::Ok {
            for (i, p) in positions.iter().enumerate() {
                let p = p.expect("known");
                let x = out[i];
                if p == TIME {
                    let m = &self.slots[k].model;
                    if x.to_bits() == SENTINEL
                        || !x.is_finite()
                        || (m.exact && x.to_bits() != m.time.to_bits())
                    {
                        self.fail(format!(
                            "fmi3GetFloat64 returned time = {x:e}, the model's time is {:e}",
                            m.time
                        ));
                    }
                    self.stats.time_reads += 1;
                    continue;
                }
                let v = &VARIABLES[p];
                if x.to_bits() == SENTINEL {
                    self.fail(format!(
                        "GetReal returned {} but did not write {}",
                        status_of(ver, OK),
                        v.name
                    ));
                }
                match v.causality {
                    Causality::Output => {
                        if !x.is_finite() {
                            self.fail(format!(
                                "GetReal returned {} with {} = {x}",
                                status_of(ver, OK),
                                v.name
                            ));
                        }
                    }
                    _ => {
                        if v.causality == Causality::Input
                            && v.name != "F_measured"
                            && !x.is_finite()
                        {
                            self.fail(format!(
                                "GetReal returned {} with input {} = {x}",
                                status_of(ver, OK),
                                v.name
                            ));
                        }
                        let m = &mut self.slots[k].model;
                        if m.exact {
                            match m.vals[p] {
                                Some(y) if y.to_bits() != x.to_bits() => self.fail(format!(
                                    "{} reads {x:e} ({:#x}), the model says {y:e} ({:#x})",
                                    v.name,
                                    x.to_bits(),
                                    y.to_bits()
                                )),
                                Some(_) => {}
                                None => m.vals[p] = Some(x),
                            }
                        }
                    }
                }
            }
        }
    }

    fn op_get_int_bool(&mut self, k: usize, ty: VarType) {
        let vrs = self.vrs(k, ty, false);
        let n = vrs.len();
        let null_vr = n > 0 && self.null_array();
        let null_out = n > 0 && self.null_array();
        let nv = self.n_values(k, n);
        let ver = self.slots[k].ver;
        let mut out = vec![SENTINEL_I; n.max(nv)];
        let positions: Vec<Option<usize>> = vrs.iter().map(|&r| self.lookup(ty, r)).collect();
        // bw_selected, the Integer output: in initialization mode it comes from a provisional
        // run, which inconsistent parameters refuse (as for the Real outputs)
        let any_output = positions
            .iter()
            .any(|p| p.is_some_and(|p| VARIABLES[p].causality == Causality::Output));
        let m = &self.slots[k].model;
        let ex = if nv != n {
            REJECT
        } else if n == 0 {
            SUCCEED
        } else if null_vr || null_out || positions.iter().any(Option::is_none) {
            REJECT
        } else if any_output && m.state == InitializationMode {
            match (m.exact, m.consistent()) {
                (true, Some(true)) => SUCCEED,
                (true, Some(false)) => REJECT,
                _ => SUCCEED.or(REJECT),
            }
        } else {
            SUCCEED
        };
        let f = if ty == VarType::Integer {
            F::GetInteger
        } else {
            F::GetBoolean
        };
        let ex = self.gate(k, f, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let vr_ptr = if null_vr { ptr::null() } else { vrs.as_ptr() };
        // fmi3Boolean is C's bool: only 0 and 1 may be in the buffer; each starts as the
        // opposite of the value the model expects (where it knows it), so that a value the FMU
        // did not write is noticed
        let m = &self.slots[k].model;
        let mut bools: Vec<bool> = (0..n.max(nv))
            .map(|i| {
                let known = positions.get(i).copied().flatten().and_then(|p| m.vals[p]);
                known != Some(0.0)
            })
            .collect();
        // SAFETY: the arrays are NULL or hold n (values: max(n, nValues)) elements.
        let s = unsafe {
            let out_ptr = if null_out {
                ptr::null_mut()
            } else {
                out.as_mut_ptr()
            };
            let bool_ptr = if null_out {
                ptr::null_mut()
            } else {
                bools.as_mut_ptr()
            };
            match (ver, ty) {
                (Ver::Fmi2, VarType::Integer) => ffi!(api.get_integer)(c, vr_ptr, n, out_ptr),
                (Ver::Fmi2, _) => ffi!(api.get_boolean)(c, vr_ptr, n, out_ptr),
                (Ver::Fmi3, VarType::Integer) => ffi!(api3.get_int32)(c, vr_ptr, n, out_ptr, nv),
                (Ver::Fmi3, _) => ffi!(api3.get_boolean)(c, vr_ptr, n, bool_ptr, nv),
            }
        };
        if ver == Ver::Fmi3 && ty == VarType::Boolean {
            for (o, &b) in out.iter_mut().zip(&bools) {
                *o = i32::from(b);
            }
        }
        let (vrs_c, out_c) = (vrs.clone(), out.clone());
        self.note(k, move || {
            format!("{ver:?} {f:?}({vrs_c:?}, nValues {nv}, null {null_vr}/{null_out}) -> {s} {out_c:?}")
        });
        if self.settle(k, f, s, ex, e0) == Outcome::Ok {
            for (i, p) in positions.iter().enumerate() {
                let p = p.expect("known");
                let x = out[i];
                let valid = match (ty, VARIABLES[p].name) {
                    (VarType::Integer, "identifier_model") => (1..=3).contains(&x),
                    (VarType::Integer, "bw_selected") => (0..=6).contains(&x),
                    (VarType::Integer, _) => x == 1 || x == 2,
                    _ => x == 0 || x == 1,
                };
                if !valid {
                    self.fail(format!("{f:?}: {} = {x}", VARIABLES[p].name));
                }
                let m = &self.slots[k].model;
                if m.exact && m.vals[p].is_some_and(|y| y != f64::from(x)) {
                    self.fail(format!(
                        "{f:?}: {} = {x}, the model says {:?}",
                        VARIABLES[p].name, m.vals[p]
                    ));
                }
            }
        }
    }

    /// fmi2GetString / fmi2SetString: the model has no String variables.
    fn op_strings(&mut self, k: usize, get: bool) {
        let n = self.count();
        let vrs: Vec<u32> = (0..n).map(|_| self.raw(1) as u32).collect();
        let null_vr = n > 0 && self.null_array();
        let null_val = n > 0 && self.null_array();
        let text = c"text %s";
        let mut out: Vec<fmi2String> = vec![ptr::null(); n];
        let input: Vec<fmi2String> = vec![text.as_ptr(); n];
        let ex = if n == 0 { SUCCEED } else { REJECT };
        let f = if get { F::GetString } else { F::SetString };
        let ex = self.gate(k, f, ex);
        let (api, c, e0) = (self.api, self.slots[k].c, self.errors(k));
        let vr_ptr = if null_vr { ptr::null() } else { vrs.as_ptr() };
        // SAFETY: the arrays are NULL or hold n elements.
        let s = unsafe {
            if get {
                let p = if null_val {
                    ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                ffi!(api.get_string)(c, vr_ptr, n, p)
            } else {
                let p = if null_val {
                    ptr::null()
                } else {
                    input.as_ptr()
                };
                ffi!(api.set_string)(c, vr_ptr, n, p)
            }
        };
        let vrs_c = vrs.clone();
        self.note(k, move || {
            format!("{f:?}({vrs_c:?}, null {null_vr}/{null_val}) -> {s}")
        });
        self.settle(k, f, s, ex, e0);
        if out.iter().any(|p| !p.is_null()) {
            self.fail("fmi2GetString wrote a string".into());
        }
    }

    // ---- setters ------------------------------------------------------------------------------

    fn op_set_real(&mut self, k: usize) {
        let vrs = self.vrs(k, VarType::Real, true);
        let values: Vec<f64> = vrs
            .iter()
            .map(|&r| {
                let p = self.lookup(VarType::Real, r);
                self.real_for(p)
            })
            .collect();
        let nulls = (
            !vrs.is_empty() && self.null_array(),
            !vrs.is_empty() && self.null_array(),
        );
        let nv = self.n_values(k, vrs.len());
        self.set_real(k, &vrs, &values, nulls, nv);
    }

    /// `fmi2SetReal` / `fmi3SetFloat64` of `values` for `vrs` (`nv`: FMI 3.0's nValues).
    fn set_real(&mut self, k: usize, vrs: &[u32], values: &[f64], nulls: (bool, bool), nv: usize) {
        let n = vrs.len();
        let ver = self.slots[k].ver;
        let m = &self.slots[k].model;
        let mut definite_reject = nulls.0 || nulls.1 || nv != n;
        let mut maybe = false;
        for (&r, &x) in vrs.iter().zip(values) {
            let Some(p) = self.lookup_in(k, VarType::Real, r) else {
                definite_reject = true;
                continue;
            };
            if p == TIME {
                // the independent variable cannot be set
                definite_reject = true;
                continue;
            }
            let v = &VARIABLES[p];
            match v.causality {
                Causality::Output => definite_reject = true,
                Causality::Parameter
                    if m.state == StepComplete && v.variability != Variability::Tunable =>
                {
                    definite_reject = true
                }
                Causality::Input => {
                    if !x.is_finite() && v.name != "F_measured"
                        || x.abs() > mrdamper::model::simulation::INPUT_LIMIT
                    {
                        definite_reject = true
                    }
                }
                Causality::Parameter => {
                    if !x.is_finite() {
                        definite_reject = true
                    } else if v.start != Some(Start::Real(x)) {
                        maybe = true
                    }
                }
            }
        }
        let ex = if n == 0 && nv == 0 {
            SUCCEED
        } else if definite_reject {
            REJECT
        } else if maybe {
            SUCCEED.or(REJECT)
        } else {
            SUCCEED
        };
        let ex = self.gate(k, F::SetReal, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        // FMI 3.0: a values array of nValues elements
        let mut padded = values.to_vec();
        padded.resize(n.max(nv), 0.0);
        let vr_ptr = if nulls.0 { ptr::null() } else { vrs.as_ptr() };
        let val_ptr = if nulls.1 {
            ptr::null()
        } else {
            padded.as_ptr()
        };
        // SAFETY: the arrays are NULL or hold n (values: max(n, nValues)) elements.
        let s = unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.set_real)(c, vr_ptr, n, val_ptr),
                Ver::Fmi3 => ffi!(api3.set_float64)(c, vr_ptr, n, val_ptr, nv),
            }
        };
        let (vrs_c, values_c) = (vrs.to_vec(), values.to_vec());
        self.note(k, move || {
            format!("{ver:?} SetReal({vrs_c:?}, {values_c:?}, nValues {nv}, null {nulls:?}) -> {s}")
        });
        if self.settle(k, F::SetReal, s, ex, e0) == Outcome::Ok {
            let m = &mut self.slots[k].model;
            for (&r, &x) in vrs.iter().zip(values) {
                let p = self.by_vr[&(0, r)];
                m.vals[p] = Some(x);
                if !nominal(VARIABLES[p].name, x) {
                    m.mark(if VARIABLES[p].causality == Causality::Input {
                        "input"
                    } else {
                        "parameter"
                    });
                }
            }
        }
    }

    fn op_set_int_bool(&mut self, k: usize, ty: VarType) {
        let vrs = self.vrs(k, ty, false);
        let n = vrs.len();
        let values: Vec<i32> = (0..n)
            .map(|_| [1, 2, 0, 1, 2, 3, 3, 4, -1, i32::MAX, i32::MIN][self.below(11)])
            .collect();
        let null_vr = n > 0 && self.null_array();
        let null_val = n > 0 && self.null_array();
        let nv = self.n_values(k, n);
        let ver = self.slots[k].ver;
        let m = &self.slots[k].model;
        let mut reject = null_vr || null_val || nv != n;
        for (&r, &x) in vrs.iter().zip(&values) {
            match self.lookup(ty, r) {
                None => reject = true,
                Some(p) => {
                    let v = &VARIABLES[p];
                    if m.state == StepComplete && v.variability != Variability::Tunable {
                        reject = true;
                    }
                    if v.causality == Causality::Output {
                        reject = true;
                    }
                    let valid = match v.name {
                        "identifier_model" => (1..=3).contains(&x),
                        _ => x == 1 || x == 2,
                    };
                    if ty == VarType::Integer && !valid {
                        reject = true;
                    }
                }
            }
        }
        let ex = if n == 0 && nv == 0 {
            SUCCEED
        } else if reject {
            REJECT
        } else {
            SUCCEED
        };
        let f = if ty == VarType::Integer {
            F::SetInteger
        } else {
            F::SetBoolean
        };
        let ex = self.gate(k, f, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let vr_ptr = if null_vr { ptr::null() } else { vrs.as_ptr() };
        let mut padded = values.clone();
        padded.resize(n.max(nv), 1);
        // fmi3Boolean is C's bool: true for every non-zero value, as fmi2Boolean means
        let bools: Vec<bool> = padded.iter().map(|&x| x != 0).collect();
        // SAFETY: the arrays are NULL or hold n (values: max(n, nValues)) elements.
        let s = unsafe {
            let val_ptr = if null_val {
                ptr::null()
            } else {
                padded.as_ptr()
            };
            let bool_ptr = if null_val {
                ptr::null()
            } else {
                bools.as_ptr()
            };
            match (ver, ty) {
                (Ver::Fmi2, VarType::Integer) => ffi!(api.set_integer)(c, vr_ptr, n, val_ptr),
                (Ver::Fmi2, _) => ffi!(api.set_boolean)(c, vr_ptr, n, val_ptr),
                (Ver::Fmi3, VarType::Integer) => ffi!(api3.set_int32)(c, vr_ptr, n, val_ptr, nv),
                (Ver::Fmi3, _) => ffi!(api3.set_boolean)(c, vr_ptr, n, bool_ptr, nv),
            }
        };
        let (vrs_c, values_c) = (vrs.clone(), values.clone());
        self.note(k, move || {
            format!("{ver:?} {f:?}({vrs_c:?}, {values_c:?}, nValues {nv}, null {null_vr}/{null_val}) -> {s}")
        });
        if self.settle(k, f, s, ex, e0) == Outcome::Ok {
            let key = ty_key(ty);
            for (&r, &x) in vrs.iter().zip(&values) {
                let p = self.by_vr[&(key, r)];
                let x = if ty == VarType::Boolean {
                    f64::from(u8::from(x != 0))
                } else {
                    f64::from(x)
                };
                self.slots[k].model.vals[p] = Some(x);
            }
        }
    }

    fn op_input_derivatives(&mut self, k: usize) {
        let vrs = self.vrs(k, VarType::Real, true);
        let n = vrs.len();
        let orders: Vec<i32> = (0..n)
            .map(|_| {
                if self.chance(6) {
                    [0, 2, -1, 3, i32::MIN][self.below(5)]
                } else {
                    1
                }
            })
            .collect();
        let values: Vec<f64> = (0..n)
            .map(|_| {
                if self.chance(2) {
                    20.0 * (2.0 * self.unit() - 1.0)
                } else {
                    self.real_for(None)
                }
            })
            .collect();
        let nulls = [
            n > 0 && self.null_array(),
            n > 0 && self.null_array(),
            n > 0 && self.null_array(),
        ];
        let mut reject = nulls.iter().any(|&b| b);
        for ((&r, &o), &x) in vrs.iter().zip(&orders).zip(&values) {
            match self.lookup(VarType::Real, r) {
                Some(p) if VARIABLES[p].causality == Causality::Input => {
                    if o != 1 || !x.is_finite() {
                        reject = true;
                    }
                }
                _ => reject = true,
            }
        }
        let ex = if n == 0 {
            SUCCEED
        } else if reject {
            REJECT
        } else {
            SUCCEED
        };
        let ex = self.gate(k, F::SetRealInputDerivatives, ex);
        let (api, c, e0) = (self.api, self.slots[k].c, self.errors(k));
        // SAFETY: the arrays are NULL or hold n elements.
        let s = unsafe {
            ffi!(api.set_real_input_derivatives)(
                c,
                if nulls[0] { ptr::null() } else { vrs.as_ptr() },
                n,
                if nulls[1] {
                    ptr::null()
                } else {
                    orders.as_ptr()
                },
                if nulls[2] {
                    ptr::null()
                } else {
                    values.as_ptr()
                },
            )
        };
        let (vrs_c, orders_c, values_c) = (vrs.clone(), orders.clone(), values.clone());
        self.note(k, move || {
            format!("fmi2SetRealInputDerivatives({vrs_c:?}, {orders_c:?}, {values_c:?}, null {nulls:?}) -> {s}")
        });
        if self.settle(k, F::SetRealInputDerivatives, s, ex, e0) == Outcome::Ok
            && values.iter().any(|x| x.abs() > 100.0)
        {
            self.slots[k].model.mark("input derivative");
        }
    }

    fn op_directional(&mut self, k: usize) {
        let n = self.count();
        let unknown: Vec<u32> = (0..n).map(|_| self.vr(VarType::Real, false)).collect();
        let known: Vec<u32> = (0..n).map(|_| self.vr(VarType::Real, true)).collect();
        let dv = vec![1.0; n];
        let mut out = vec![f64::from_bits(SENTINEL); n];
        let ex = self.gate(k, F::GetDirectionalDerivative, REJECT);
        let (api, c, e0) = (self.api, self.slots[k].c, self.errors(k));
        // SAFETY: every array holds n elements.
        let s = unsafe {
            ffi!(api.get_directional_derivative)(
                c,
                unknown.as_ptr(),
                n,
                known.as_ptr(),
                n,
                dv.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        self.note(k, move || {
            format!("fmi2GetDirectionalDerivative(n = {n}) -> {s}")
        });
        self.settle(k, F::GetDirectionalDerivative, s, ex, e0);
        if out.iter().any(|x| x.to_bits() != SENTINEL) {
            self.fail("fmi2GetDirectionalDerivative wrote values".into());
        }
    }

    fn op_output_derivatives(&mut self, k: usize) {
        let n = self.count();
        let vrs: Vec<u32> = (0..n).map(|_| self.vr(VarType::Real, false)).collect();
        let orders = vec![1; n];
        let mut out = vec![f64::from_bits(SENTINEL); n];
        let ex = self.gate(k, F::GetRealOutputDerivatives, REJECT);
        let (api, c, e0) = (self.api, self.slots[k].c, self.errors(k));
        // SAFETY: every array holds n elements.
        let s = unsafe {
            ffi!(api.get_real_output_derivatives)(
                c,
                vrs.as_ptr(),
                n,
                orders.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        self.note(k, move || {
            format!("fmi2GetRealOutputDerivatives(n = {n}) -> {s}")
        });
        self.settle(k, F::GetRealOutputDerivatives, s, ex, e0);
        if out.iter().any(|x| x.to_bits() != SENTINEL) {
            self.fail("fmi2GetRealOutputDerivatives wrote values".into());
        }
    }

    fn op_status(&mut self, k: usize) {
        let which = self.below(5);
        let kind: fmi2StatusKind = if self.chance(5) {
            [4, 99, u32::MAX][self.below(3)]
        } else {
            self.below(4) as u32
        };
        let null = self.chance(6);
        let m = &self.slots[k].model;
        let (f, ex) = match which {
            0 => (F::GetStatus, if kind <= 3 { DISCARDED } else { REJECT }),
            1 => (
                F::GetRealStatus,
                match kind {
                    2 if null => REJECT,
                    2 => SUCCEED,
                    0 | 1 | 3 => DISCARDED,
                    _ => REJECT,
                },
            ),
            2 => (
                F::GetIntegerStatus,
                if kind <= 3 { DISCARDED } else { REJECT },
            ),
            3 => (
                F::GetBooleanStatus,
                match kind {
                    3 if null => REJECT,
                    3 => SUCCEED,
                    0..=2 => DISCARDED,
                    _ => REJECT,
                },
            ),
            _ => (
                F::GetStringStatus,
                if kind <= 3 { DISCARDED } else { REJECT },
            ),
        };
        let _ = m;
        let ex = self.gate(k, f, ex);
        let (api, c, e0) = (self.api, self.slots[k].c, self.errors(k));
        let mut status_out: fmi2Status = 77;
        let mut real = f64::from_bits(SENTINEL);
        let mut int = SENTINEL_I;
        let mut string: fmi2String = ptr::null();
        // SAFETY: each out-pointer is valid or NULL.
        let s = unsafe {
            match which {
                0 => ffi!(api.get_status)(
                    c,
                    kind,
                    if null {
                        ptr::null_mut()
                    } else {
                        &mut status_out
                    },
                ),
                1 => ffi!(api.get_real_status)(
                    c,
                    kind,
                    if null { ptr::null_mut() } else { &mut real },
                ),
                2 => ffi!(api.get_integer_status)(
                    c,
                    kind,
                    if null { ptr::null_mut() } else { &mut int },
                ),
                3 => ffi!(api.get_boolean_status)(
                    c,
                    kind,
                    if null { ptr::null_mut() } else { &mut int },
                ),
                _ => ffi!(api.get_string_status)(
                    c,
                    kind,
                    if null { ptr::null_mut() } else { &mut string },
                ),
            }
        };
        self.note(k, move || format!("{f:?}({kind}, null {null}) -> {s}"));
        if self.settle(k, f, s, ex, e0) == Outcome::Ok {
            let m = &self.slots[k].model;
            match f {
                F::GetRealStatus
                    if !real.is_finite() || (m.exact && real.to_bits() != m.time.to_bits()) =>
                {
                    self.fail(format!(
                        "fmi2LastSuccessfulTime = {real:e}, the model's time is {:e}",
                        m.time
                    ));
                }
                F::GetBooleanStatus => {
                    let terminated = fmi2Boolean::from(m.state == Terminated);
                    if int != terminated {
                        self.fail(format!("fmi2Terminated = {int} in {:?}", m.state));
                    }
                }
                _ => {}
            }
        }
    }

    // ---- steps --------------------------------------------------------------------------------

    fn op_do_step(&mut self, k: usize) {
        let h = if self.chance(2) {
            [1e-3, 2e-3, 5e-4, 0.01, 0.1, 0.0137][self.below(6)]
        } else {
            [
                0.0,
                -0.0,
                -1e-3,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                5e-324,
                f64::MIN_POSITIVE,
                1e-12,
                1.0,
                10.0,
                1e300,
                f64::MAX,
                f64::from_bits(self.raw(8)),
            ][self.below(14)]
        };
        let time = self.slots[k].model.time;
        let t = if self.chance(4) {
            [
                time + 1e-12,
                time - 1e-12,
                time + 1e-6,
                time - 1e-3,
                time + 1.0,
                f64::NAN,
                f64::INFINITY,
                f64::from_bits(self.raw(8)),
            ][self.below(8)]
        } else {
            time
        };
        // FMI 3.0: sometimes one of the four output pointers NULL
        let null_output = if self.slots[k].ver == Ver::Fmi3 && self.chance(12) {
            Some(self.below(4))
        } else {
            None
        };
        self.do_step(k, t, h, null_output);
    }

    /// DoStep from `t` by `h`; FMI 3.0: with the output pointer `null_output` (0-3) NULL.
    fn do_step(&mut self, k: usize, t: f64, h: f64, null_output: Option<usize>) {
        let ver = self.slots[k].ver;
        let legal = self.legal_in(k, F::DoStep);
        let m = &self.slots[k].model;
        // (FMI 3.0: a NULL output pointer is refused before anything else, even from a forged
        // state)
        let ex = if !legal || null_output.is_some() {
            REJECT
        } else if !m.exact {
            // a forged state: not stepped (module documentation)
            self.stats.steps_skipped += 1;
            return;
        } else if !(h.is_finite() && h > 0.0) {
            REJECT
        } else {
            let tolerance = (1e-9 * t.abs().max(1.0)).min(0.5 * h);
            let beyond_stop = m
                .stop_time
                .is_some_and(|stop| m.time + h > stop + 1e-9 * stop.abs().max(1.0));
            if !t.is_finite() || (t - m.time).abs() > tolerance || beyond_stop {
                REJECT
            } else {
                let ts = m.val("sample_period").unwrap_or(f64::NAN);
                let tight = m.tight || m.val("tolerance").map_or(true, |t| t < 1e-9);
                let samples = (h / ts).max(1.0) * if tight { 20.0 } else { 1.0 };
                if samples.is_nan()
                    || samples > SAMPLES_PER_STEP
                    || h > MAX_STEP_SECONDS
                    || self.work + samples > SAMPLE_BUDGET
                {
                    self.stats.steps_skipped += 1;
                    return;
                }
                self.work += samples;
                if TINY_STEPS_MAY_FAIL && h < TINY_STEP {
                    self.slots[k].model.mark("tiny step");
                }
                let m = &self.slots[k].model;
                if m.hostile {
                    // Hostile inputs or derivatives may also be refused before the step
                    // (fmi2Error, state unchanged): an input extrapolated beyond ±1e12.
                    SUCCEED.or(REJECT).maybe_fail()
                } else {
                    SUCCEED
                }
            }
        };
        let no_set_prior = self.below(2) as fmi2Boolean;
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let (mut event, mut terminate, mut early) = (true, true, true);
        let mut last = f64::from_bits(SENTINEL);
        // SAFETY: a live instance; the output pointers are valid or NULL.
        let s = unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.do_step)(c, t, h, no_set_prior),
                Ver::Fmi3 => {
                    let or_null = |i: usize, p: *mut bool| {
                        if null_output == Some(i) {
                            ptr::null_mut()
                        } else {
                            p
                        }
                    };
                    let last_ptr: *mut f64 = if null_output == Some(3) {
                        ptr::null_mut()
                    } else {
                        &mut last
                    };
                    ffi!(api3.do_step)(
                        c,
                        t,
                        h,
                        no_set_prior != 0,
                        or_null(0, &mut event),
                        or_null(1, &mut terminate),
                        or_null(2, &mut early),
                        last_ptr,
                    )
                }
            }
        };
        self.note(k, move || {
            format!("{ver:?} DoStep({t:e}, {h:e}, null output {null_output:?}) -> {s}")
        });
        let outcome = self.settle(k, F::DoStep, s, ex, e0);
        if ver == Ver::Fmi3 {
            let ran = legal && null_output.is_none();
            self.check_step_outputs3(k, ran, outcome, t + h, [event, terminate, early], last);
        }
        if outcome == Outcome::Ok {
            self.stats.steps_ok += 1;
            match self.slots[k].model.vals[position("identifier_model")] {
                Some(2.0) => self.stats.bank_steps_ok += 1,
                Some(3.0) => self.stats.bw_steps_ok += 1,
                _ => {}
            }
            // the FMU steps from the master's communication point (accepted within the
            // tolerance), not from its own time
            let m = &mut self.slots[k].model;
            m.time = t + h;
            for name in ["x", "xdot", "v", "F_measured"] {
                m.vals[position(name)] = None;
            }
        }
    }

    /// What fmi3DoStep wrote: nothing unless the state machine let it run and its pointers
    /// were valid (`ran`); then no event, no request to terminate, no early return, and
    /// `lastSuccessfulTime` the time reached (`reached` after fmi3OK, else the model's time).
    fn check_step_outputs3(
        &mut self,
        k: usize,
        ran: bool,
        outcome: Outcome,
        reached: f64,
        flags: [bool; 3],
        last: f64,
    ) {
        let written = last.to_bits() != SENTINEL;
        if !ran {
            if written || flags != [true; 3] {
                self.fail(format!(
                    "a refused fmi3DoStep wrote its outputs: flags {flags:?}, lastSuccessfulTime {last:e}"
                ));
            }
            return;
        }
        if !written || flags != [false; 3] {
            self.fail(format!(
                "fmi3DoStep wrote eventHandlingNeeded, terminateSimulation, earlyReturn = {flags:?} (expected false), lastSuccessfulTime = {last:e}"
            ));
        }
        let m = &self.slots[k].model;
        let time = if outcome == Outcome::Ok {
            reached
        } else {
            m.time
        };
        if m.exact && last.to_bits() != time.to_bits() {
            self.fail(format!(
                "fmi3DoStep: lastSuccessfulTime = {last:e}, the model's time is {time:e}"
            ));
        }
    }

    /// An ordinary master for a while: initialize if needed, then set inputs, step, read
    /// outputs.
    fn op_nominal_run(&mut self, k: usize) {
        let steps = 1 + self.below(40);
        let state = self.slots[k].model.state;
        if state == Instantiated {
            self.simple(k, F::EnterInitializationMode);
        }
        if self.slots[k].model.state == InitializationMode {
            self.simple(k, F::ExitInitializationMode);
        }
        let inputs = [
            position("x"),
            position("xdot"),
            position("v"),
            position("F_measured"),
            position("F_desired"),
        ];
        let in_vrs: Vec<u32> = inputs.iter().map(|&p| VARIABLES[p].vr).collect();
        let out_vrs: Vec<u32> = VARIABLES
            .iter()
            .filter(|v| v.ty == VarType::Real && v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect();
        let h = [1e-3, 1e-3, 2e-3, 5e-3][self.below(4)];
        let amplitude = 0.01 * (0.5 + self.unit());
        let omega = 20.0 + 30.0 * self.unit();
        for _ in 0..steps {
            let m = &self.slots[k].model;
            if m.state != StepComplete || !m.exact {
                break;
            }
            let t = m.time;
            let x = amplitude * (omega * t).sin();
            let xdot = amplitude * omega * (omega * t).cos();
            let v = 2.0 * (3.0 * t).sin().abs();
            self.set_real(
                k,
                &in_vrs,
                &[x, xdot, v, 100.0 * xdot, 300.0 * (5.0 * t).cos()],
                (false, false),
                5,
            );
            self.do_step(k, t, h, None);
            self.get_real(k, &out_vrs, true);
        }
    }

    // ---- FMU states ---------------------------------------------------------------------------

    /// A live handle of this instance (mostly) or a fresh slot.
    fn own_or_fresh(&mut self, k: usize) -> HandleArg {
        let n = self.slots[k].handles.len();
        if n == 0 || self.chance(4) {
            HandleArg::Fresh
        } else {
            let i = self.below(n);
            HandleArg::Own(self.slots[k].handles[i].0)
        }
    }

    /// Any kind of handle argument, mostly bad ones.
    fn handle_arg(&mut self, k: usize, address_misuse: bool) -> HandleArg {
        let own: Vec<usize> = self.slots[k].handles.iter().map(|h| h.0).collect();
        let foreign: Vec<usize> = self.slots[1 - k].handles.iter().map(|h| h.0).collect();
        let dead = self.dead.clone();
        let pick = |v: &[usize], this: &mut Self| v[this.below(v.len())];
        match self.below(9) {
            0 => HandleArg::Null,
            1 => HandleArg::Fresh,
            2 if !own.is_empty() => HandleArg::Own(pick(&own, self)),
            3 if !dead.is_empty() => HandleArg::Dead(pick(&dead, self)),
            4 if !foreign.is_empty() => HandleArg::Foreign(pick(&foreign, self)),
            5 if address_misuse && !own.is_empty() => HandleArg::StateAsAddress(pick(&own, self)),
            7 if address_misuse && !foreign.is_empty() => {
                HandleArg::ForeignAsAddress(pick(&foreign, self))
            }
            6 if !own.is_empty() => {
                // an interior pointer of a live handle
                let h = pick(&own, self);
                HandleArg::Garbage(h + 8 * (1 + self.below(4)))
            }
            _ => {
                let local = self.local.as_ptr() as usize;
                HandleArg::Garbage(
                    [1, 0xdead_beef, usize::MAX & !7, local, local + 8][self.below(5)],
                )
            }
        }
    }

    /// Whether `h` is a live handle of instance `k`.
    fn is_live(&self, k: usize, h: usize) -> bool {
        self.slots[k].live(h).is_some()
    }

    /// The variable passed as `*FMUstate` for `a` (for `Null`, no variable).
    fn slot_value(a: HandleArg) -> fmi2FMUstate {
        match a {
            HandleArg::Null
            | HandleArg::Fresh
            | HandleArg::StateAsAddress(_)
            | HandleArg::ForeignAsAddress(_) => ptr::null_mut(),
            HandleArg::Own(h)
            | HandleArg::Dead(h)
            | HandleArg::Foreign(h)
            | HandleArg::Garbage(h) => h as fmi2FMUstate,
        }
    }

    /// Whether `a`, as the variable behind an `fmi2FMUstate*`, is acceptable to
    /// fmi2GetFMUstate / fmi2DeSerializeFMUstate: NULL or a live handle of this instance.
    fn slot_acceptable(&self, k: usize, a: HandleArg) -> bool {
        match a {
            HandleArg::Fresh => true,
            HandleArg::Null | HandleArg::StateAsAddress(_) | HandleArg::ForeignAsAddress(_) => {
                false
            }
            HandleArg::Own(h)
            | HandleArg::Dead(h)
            | HandleArg::Foreign(h)
            | HandleArg::Garbage(h) => self.is_live(k, h),
        }
    }

    /// Calls `f` with the `fmi2FMUstate*` argument for `a`; returns the variable afterwards.
    fn with_slot(
        a: HandleArg,
        f: impl FnOnce(*mut fmi2FMUstate) -> fmi2Status,
    ) -> (fmi2Status, fmi2FMUstate) {
        let mut var = Self::slot_value(a);
        let s = match a {
            HandleArg::Null => f(ptr::null_mut()),
            HandleArg::StateAsAddress(h) | HandleArg::ForeignAsAddress(h) => {
                f(h as *mut fmi2FMUstate)
            }
            _ => f(&mut var),
        };
        (s, var)
    }

    /// Registers the result of a successful fmi2GetFMUstate / fmi2DeSerializeFMUstate.
    fn took(&mut self, k: usize, a: HandleArg, after: fmi2FMUstate, snap: Snap, f: F) {
        let h = after as usize;
        match a {
            HandleArg::Fresh => {
                if after.is_null() {
                    self.fail(format!("{f:?} returned fmi2OK and no handle"));
                }
                if self.is_live(k, h) || self.is_live(1 - k, h) {
                    self.fail(format!("{f:?} issued {after:p}, which is already live"));
                }
                self.slots[k].handles.push((h, snap));
                self.dead.retain(|&d| d != h);
                self.stats.handles_issued += 1;
            }
            _ => {
                let before = Self::slot_value(a) as usize;
                if h != before {
                    self.fail(format!("{f:?} into {a:?} changed the handle to {after:p}"));
                }
                let i = self.slots[k].live(h).expect("acceptable: live");
                self.slots[k].handles[i].1 = snap;
            }
        }
    }

    fn get_fmu_state(&mut self, k: usize, a: HandleArg) {
        if matches!(a, HandleArg::Fresh) && self.slots[k].handles.len() >= 8 {
            return;
        }
        let ex = if self.slot_acceptable(k, a) {
            SUCCEED
        } else {
            REJECT
        };
        let ex = self.gate(k, F::GetFMUstate, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let ver = self.slots[k].ver;
        // SAFETY: the pointer is NULL, the address of a local variable, or (the misuse) a
        // live handle of this instance, which the FMU must recognize before writing to it, or
        // of the other one, whose first word (its tag) the FMU reads and refuses.
        let (s, after) = Self::with_slot(a, |p| unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.get_fmu_state)(c, p),
                Ver::Fmi3 => ffi!(api3.get_fmu_state)(c, p),
            }
        });
        self.note(k, move || {
            format!("{ver:?} GetFMUstate({a:?}) -> {s} {after:p}")
        });
        if self.settle(k, F::GetFMUstate, s, ex, e0) == Outcome::Ok {
            let snap = Some(self.slots[k].model.clone());
            self.took(k, a, after, snap, F::GetFMUstate);
        } else if after != Self::slot_value(a) {
            self.fail(format!(
                "a rejected fmi2GetFMUstate changed the handle to {after:p}"
            ));
        }
    }

    fn set_fmu_state(&mut self, k: usize, a: HandleArg) {
        let value = Self::slot_value(a);
        let live = self.slots[k].live(value as usize);
        let ex = match (a, live) {
            (
                HandleArg::Fresh | HandleArg::StateAsAddress(_) | HandleArg::ForeignAsAddress(_),
                _,
            ) => return,
            (_, Some(_)) => SUCCEED,
            _ => REJECT,
        };
        let ex = self.gate(k, F::SetFMUstate, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let ver = self.slots[k].ver;
        // SAFETY: any value is allowed: the FMU checks the handle against its registry.
        let s = unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.set_fmu_state)(c, value),
                Ver::Fmi3 => ffi!(api3.set_fmu_state)(c, value),
            }
        };
        self.note(k, move || format!("{ver:?} SetFMUstate({a:?}) -> {s}"));
        if self.settle(k, F::SetFMUstate, s, ex, e0) == Outcome::Ok {
            let snap = self.slots[k].handles[live.expect("live")].1.clone();
            self.slots[k].model = match snap {
                Some(m) => m,
                None => {
                    let now = self.probe(k);
                    Model::unknown(now)
                }
            };
            if self.slots[k].model.exact && self.chance(4) {
                let now = self.probe(k);
                if distinguishable(ver, now, self.slots[k].model.state) {
                    self.fail(format!(
                        "fmi2SetFMUstate restored {now:?}, the state held {:?}",
                        self.slots[k].model.state
                    ));
                }
            }
        }
    }

    fn free_fmu_state(&mut self, k: usize, a: HandleArg) {
        let value = Self::slot_value(a);
        let live = match a {
            // the misuse of Reference-FMUs' fmusim 0.0.39: the FMU frees the state itself
            HandleArg::StateAsAddress(h) => self.slots[k].live(h),
            _ => self.slots[k].live(value as usize),
        };
        let ex = match a {
            HandleArg::Null | HandleArg::ForeignAsAddress(_) => REJECT,
            HandleArg::StateAsAddress(_) | HandleArg::Fresh => SUCCEED,
            _ if live.is_some() => SUCCEED,
            _ => REJECT,
        };
        let ex = self.gate(k, F::FreeFMUstate, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let ver = self.slots[k].ver;
        // SAFETY: NULL, the address of a local variable, or (the misuse of Reference-FMUs'
        // fmusim 0.0.39) a live handle of this instance, which the FMU must recognize before
        // reading it as an address, or of the other one, whose tag the FMU reads and refuses.
        let (s, after) = Self::with_slot(a, |p| unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.free_fmu_state)(c, p),
                Ver::Fmi3 => ffi!(api3.free_fmu_state)(c, p),
            }
        });
        self.note(k, move || {
            format!("{ver:?} FreeFMUstate({a:?}) -> {s} {after:p}")
        });
        if self.settle(k, F::FreeFMUstate, s, ex, e0) == Outcome::Ok {
            // OK also for the state passed itself: freed, the warning only logged (fmusim
            // stops at any status above OK)
            if s != OK {
                self.fail(format!(
                    "FreeFMUstate({a:?}) returned {}: a free that succeeds is OK, the state passed itself included",
                    status_of(ver, s)
                ));
            }
            if !after.is_null() {
                self.fail(format!("fmi2FreeFMUstate left the handle at {after:p}"));
            }
            if let Some(i) = live {
                let (h, _) = self.slots[k].handles.remove(i);
                self.dead.push(h);
                self.trim_dead();
            }
        } else if after != value {
            self.fail(format!(
                "a rejected fmi2FreeFMUstate changed the handle to {after:p}"
            ));
        }
    }

    /// The size of the serialized form of handle `h` of instance `k` (checked), if accepted.
    fn serialized_size(&mut self, k: usize, a: HandleArg, null_size: bool) -> Option<usize> {
        let value = Self::slot_value(a);
        let live = self.slots[k].live(value as usize).is_some();
        let ex = if live && !null_size { SUCCEED } else { REJECT };
        let ex = self.gate(k, F::SerializedFMUstateSize, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let ver = self.slots[k].ver;
        let mut size = usize::MAX;
        let size_ptr: *mut usize = if null_size {
            ptr::null_mut()
        } else {
            &mut size
        };
        // SAFETY: any handle value is allowed (checked by the FMU); `size_ptr` is valid or NULL.
        let s = unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.serialized_fmu_state_size)(c, value, size_ptr),
                Ver::Fmi3 => ffi!(api3.serialized_fmu_state_size)(c, value, size_ptr),
            }
        };
        self.note(k, move || {
            format!("{ver:?} SerializedFMUstateSize({a:?}, null {null_size}) -> {s} {size}")
        });
        if self.settle(k, F::SerializedFMUstateSize, s, ex, e0) == Outcome::Ok {
            if size == 0 || size > 1 << 20 {
                self.fail(format!("serialized size {size}"));
            }
            Some(size)
        } else {
            None
        }
    }

    fn op_serialized_size(&mut self, k: usize) {
        let a = if self.chance(2) {
            self.own_or_fresh(k)
        } else {
            self.handle_arg(k, false)
        };
        let null = self.chance(5);
        self.serialized_size(k, a, null);
    }

    fn op_serialize(&mut self, k: usize) {
        let a = if self.chance(4) {
            self.handle_arg(k, false)
        } else {
            self.own_or_fresh(k)
        };
        let value = Self::slot_value(a);
        let live = self.slots[k].live(value as usize);
        let size = match live {
            Some(_) => match self.serialized_size(k, a, false) {
                Some(s) => s,
                None => return,
            },
            None => 100,
        };
        let (len, null) = match self.below(8) {
            0 => (size.saturating_sub(1), false),
            1 => (0, false),
            2 => (size, true),
            3 => (size + 17, false),
            _ => (size, false),
        };
        let mut buf = vec![0x5au8; len.max(1) + 8];
        let ex = if live.is_some() && len >= size && !null {
            SUCCEED
        } else {
            REJECT
        };
        let ex = self.gate(k, F::SerializeFMUstate, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let ver = self.slots[k].ver;
        let p = if null {
            ptr::null_mut()
        } else {
            buf.as_mut_ptr().cast::<fmi2Byte>()
        };
        // SAFETY: `p` is NULL or points to at least `len` writable bytes.
        let s = unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.serialize_fmu_state)(c, value, p, len),
                Ver::Fmi3 => ffi!(api3.serialize_fmu_state)(c, value, p.cast(), len),
            }
        };
        self.note(k, move || {
            format!("{ver:?} SerializeFMUstate({a:?}, len {len}/{size}, null {null}) -> {s}")
        });
        match self.settle(k, F::SerializeFMUstate, s, ex, e0) {
            Outcome::Ok => {
                if buf[size..].iter().any(|&b| b != 0x5a) {
                    self.fail("fmi2SerializeFMUstate wrote beyond the serialized size".into());
                }
                if &buf[..8] != magic(ver) {
                    self.fail(format!(
                        "a serialized {ver:?} state without its magic bytes {:?}",
                        String::from_utf8_lossy(magic(ver))
                    ));
                }
                buf.truncate(size);
                let snap = self.slots[k].handles[live.expect("live")].1.clone();
                if self.blobs.len() >= 6 {
                    let i = self.below(6);
                    self.blobs.remove(i);
                }
                self.blobs.push((buf, snap, ver));
            }
            Outcome::Rejected if buf.iter().any(|&b| b != 0x5a) => {
                self.fail("a rejected fmi2SerializeFMUstate wrote into the buffer".into());
            }
            _ => {}
        }
    }

    fn fnv1a(bytes: &[u8]) -> u64 {
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        for &b in bytes {
            hash ^= u64::from(b);
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
        hash
    }

    fn op_deserialize(&mut self, k: usize, mutate: bool) {
        let nb = self.blobs.len();
        let blob_arg = if nb > 0 && !mutate && !self.chance(4) {
            BlobArg::Valid(self.below(nb))
        } else if nb > 0 && !self.chance(6) {
            let i = self.below(nb);
            let len = self.blobs[i].0.len();
            match self.below(5) {
                0 => BlobArg::Truncated(i, self.below(len)),
                1 => BlobArg::Padded(i, 1 + self.below(8)),
                2 => BlobArg::Flipped(i, self.below(len), 1 + self.below(255) as u8),
                _ => BlobArg::Forged(i),
            }
        } else {
            match self.below(3) {
                0 => BlobArg::Random(self.below(300)),
                1 => BlobArg::NullEmpty,
                _ => BlobArg::NullLen(1 + self.below(100)),
            }
        };
        let ver = self.slots[k].ver;
        let mut snap: Snap = None;
        let mut certain = true; // whether the blob is certainly valid or certainly invalid
        let mut valid = false;
        let mut other_version = false;
        let bytes: Option<Vec<u8>> = match blob_arg.clone() {
            BlobArg::Valid(i) => {
                // a state of the other FMI version is refused (its own magic bytes)
                valid = self.blobs[i].2 == ver;
                other_version = !valid;
                if valid {
                    snap = self.blobs[i].1.clone();
                }
                Some(self.blobs[i].0.clone())
            }
            BlobArg::Truncated(i, n) => Some(self.blobs[i].0[..n].to_vec()),
            BlobArg::Padded(i, n) => {
                let mut b = self.blobs[i].0.clone();
                b.extend(std::iter::repeat(0u8).take(n));
                Some(b)
            }
            BlobArg::Flipped(i, pos, mask) => {
                let mut b = self.blobs[i].0.clone();
                b[pos] ^= mask;
                Some(b)
            }
            BlobArg::Forged(i) => {
                // mutate the header or the payload, then re-seal the checksum
                let mut b = self.blobs[i].0.clone();
                let n = b.len();
                for _ in 0..1 + self.below(4) {
                    let pos = self.below(n - 8);
                    let byte = self.raw(1) as u8;
                    b[pos] = match self.below(4) {
                        0 => byte,
                        1 => b[pos] ^ (1 << self.below(8)),
                        2 => 0xff,
                        _ => 0,
                    };
                }
                let sum = Self::fnv1a(&b[..n - 8]);
                b[n - 8..].copy_from_slice(&sum.to_le_bytes());
                certain = false;
                Some(b)
            }
            BlobArg::Random(n) => {
                let mut b: Vec<u8> = (0..n).map(|_| self.raw(1) as u8).collect();
                if self.chance(2) && n >= 8 {
                    b[..8].copy_from_slice(magic(ver));
                }
                if b.starts_with(magic(ver)) {
                    certain = false;
                }
                Some(b)
            }
            BlobArg::NullEmpty | BlobArg::NullLen(_) => None,
        };
        let size = match (&blob_arg, &bytes) {
            (BlobArg::NullLen(n), _) => *n,
            (_, Some(b)) => b.len(),
            _ => 0,
        };
        let a = if self.chance(4) {
            self.handle_arg(k, true)
        } else {
            self.own_or_fresh(k)
        };
        if matches!(a, HandleArg::Fresh) && self.slots[k].handles.len() >= 8 {
            return;
        }
        let slot_ok = self.slot_acceptable(k, a);
        let ex = if !slot_ok || (certain && !valid) {
            REJECT
        } else if certain {
            SUCCEED
        } else {
            SUCCEED.or(REJECT)
        };
        let ex = self.gate(k, F::DeSerializeFMUstate, ex);
        let (api, api3, c, e0) = (self.api, self.api3, self.slots[k].c, self.errors(k));
        let data: *const fmi2Byte = bytes
            .as_ref()
            .map_or(ptr::null(), |b| b.as_ptr().cast::<fmi2Byte>());
        // SAFETY: `data` is NULL or holds `size` bytes (NullLen passes NULL with a length,
        // which the FMU must refuse); the handle pointer is NULL, a local, or a live handle of
        // either instance (the misuse the FMU must recognize).
        let (s, after) = Self::with_slot(a, |p| unsafe {
            match ver {
                Ver::Fmi2 => ffi!(api.de_serialize_fmu_state)(c, data, size, p),
                Ver::Fmi3 => ffi!(api3.deserialize_fmu_state)(c, data.cast(), size, p),
            }
        });
        let blob_c = blob_arg.clone();
        self.note(k, move || {
            format!("{ver:?} DeSerializeFMUstate({blob_c:?}, other version {other_version}, size {size}, {a:?}) -> {s} {after:p}")
        });
        let outcome = self.settle(k, F::DeSerializeFMUstate, s, ex, e0);
        if other_version && outcome == Outcome::Rejected {
            self.stats.other_version_blobs_refused += 1;
        }
        if outcome == Outcome::Ok {
            self.stats.blobs_accepted += 1;
            if !valid {
                self.stats.forged_accepted += 1;
                snap = None;
            }
            self.took(k, a, after, snap, F::DeSerializeFMUstate);
        } else if after != Self::slot_value(a) {
            self.fail(format!(
                "a rejected fmi2DeSerializeFMUstate changed the handle to {after:p}"
            ));
        }
    }
}

impl<S: Source> Drop for Interp<'_, S> {
    /// Frees the instances still live (after a violation too, so that leak checkers report
    /// only what the FMU leaks).
    fn drop(&mut self) {
        self.finish();
    }
}

/// Runs one FMI 2.0 sequence of at most `max_ops` operations drawn from `src`.
pub fn run(api: Api, src: &mut impl Source, max_ops: usize) -> Stats {
    let apis = Apis {
        fmi2: api,
        fmi3: Api3::linked(),
    };
    run_plan(apis, Plan::Fmi2, src, max_ops)
}

/// Runs one sequence of `plan` of at most `max_ops` operations drawn from `src`.
pub fn run_plan(apis: Apis, plan: Plan, src: &mut impl Source, max_ops: usize) -> Stats {
    Interp::new(apis, plan, src).run(max_ops)
}

/// A non-NULL pointer to nothing (for arrays of length 0).
fn dangling<T>() -> *mut T {
    NonNull::dangling().as_ptr()
}

// ---- FMI 3.0 only -------------------------------------------------------------------------------

/// The arguments of fmi2SetupExperiment, or of fmi3EnterInitializationMode (the Booleans as
/// fmi2Boolean: any non-zero value is true).
#[derive(Clone, Copy, Debug)]
struct Experiment {
    tol_defined: i32,
    tol: f64,
    start: f64,
    stop_defined: i32,
    stop: f64,
}

impl Experiment {
    /// No tolerance, the default start time, no stop time.
    const DEFAULT: Experiment = Experiment {
        tol_defined: 0,
        tol: 0.0,
        start: description::DEFAULT_START_TIME,
        stop_defined: 0,
        stop: 0.0,
    };

    /// What the FMU accepts: a finite start, a finite stop not before it, a finite positive
    /// tolerance (each only if defined).
    fn acceptable(&self) -> bool {
        self.start.is_finite()
            && (self.stop_defined == 0 || (self.stop.is_finite() && self.stop >= self.start))
            && (self.tol_defined == 0 || (self.tol.is_finite() && self.tol > 0.0))
    }
}

/// The FMI 3.0 functions this FMU exports but does not support, by index (see
/// [`call_unsupported3`]).
const UNSUPPORTED3: usize = 32;
const UNSUPPORTED_DIRECTIONAL: usize = 5;
const UNSUPPORTED_OUTPUT_DERIVATIVES: usize = 29;

/// Buffers for the unsupported functions: the inputs they may be given and the outputs they
/// must leave alone.
struct Scratch {
    vr: [u32; 8],
    f_in: [f64; 8],
    u_in: [u64; 8],
    orders: [i32; 8],
    f: [f64; 8],
    u: [u64; 8],
    u2: [u64; 8],
    z: [usize; 8],
    z2: [usize; 8],
    vr_out: [u32; 8],
    kinds: [u32; 8],
    b: [bool; 8],
}

impl Scratch {
    fn new(vr: &[u32; 8]) -> Scratch {
        Scratch {
            vr: *vr,
            f_in: [1.0; 8],
            u_in: [1; 8],
            orders: [1; 8],
            f: [f64::from_bits(SENTINEL); 8],
            u: [SENTINEL; 8],
            u2: [SENTINEL; 8],
            z: [usize::MAX; 8],
            z2: [usize::MAX; 8],
            vr_out: [0xdead_beef; 8],
            kinds: [77; 8],
            b: [true; 8],
        }
    }

    /// Whether no output buffer was written.
    fn untouched(&self) -> bool {
        let fresh = Scratch::new(&self.vr);
        self.f.map(f64::to_bits) == fresh.f.map(f64::to_bits)
            && self.u == fresh.u
            && self.u2 == fresh.u2
            && self.z == fresh.z
            && self.z2 == fresh.z2
            && self.vr_out == fresh.vr_out
            && self.kinds == fresh.kinds
            && self.b == fresh.b
    }
}

/// Calls unsupported function `which` (< [`UNSUPPORTED3`]) with the instance `c` and arrays
/// of `n` (at most 8) elements from `b`; returns its status and name.
///
/// # Safety
/// `c` is NULL or a live FMI 3.0 instance of `api`; `n <= 8`.
unsafe fn call_unsupported3(
    api: &Api3,
    c: f3::fmi3Instance,
    which: usize,
    n: usize,
    b: &mut Scratch,
) -> (u32, &'static str) {
    assert!(n <= 8);
    let vr = b.vr.as_ptr();
    // SAFETY: every array holds 8 >= n elements; the instance is as the caller says.
    unsafe {
        match which {
            0 => (ffi!(api.enter_event_mode)(c), "fmi3EnterEventMode"),
            1 => (
                ffi!(api.get_clock)(c, vr, n, b.b.as_mut_ptr()),
                "fmi3GetClock",
            ),
            2 => (ffi!(api.set_clock)(c, vr, n, b.b.as_ptr()), "fmi3SetClock"),
            3 => (
                ffi!(api.get_number_of_variable_dependencies)(c, b.vr[0], b.z.as_mut_ptr()),
                "fmi3GetNumberOfVariableDependencies",
            ),
            4 => (
                ffi!(api.get_variable_dependencies)(
                    c,
                    b.vr[0],
                    b.z.as_mut_ptr(),
                    b.vr_out.as_mut_ptr(),
                    b.z2.as_mut_ptr(),
                    b.kinds.as_mut_ptr(),
                    n,
                ),
                "fmi3GetVariableDependencies",
            ),
            5 => (
                ffi!(api.get_directional_derivative)(
                    c,
                    vr,
                    n,
                    vr,
                    n,
                    b.f_in.as_ptr(),
                    n,
                    b.f.as_mut_ptr(),
                    n,
                ),
                "fmi3GetDirectionalDerivative",
            ),
            6 => (
                ffi!(api.get_adjoint_derivative)(
                    c,
                    vr,
                    n,
                    vr,
                    n,
                    b.f_in.as_ptr(),
                    n,
                    b.f.as_mut_ptr(),
                    n,
                ),
                "fmi3GetAdjointDerivative",
            ),
            7 => (
                ffi!(api.enter_configuration_mode)(c),
                "fmi3EnterConfigurationMode",
            ),
            8 => (
                ffi!(api.exit_configuration_mode)(c),
                "fmi3ExitConfigurationMode",
            ),
            9 => (
                ffi!(api.get_interval_decimal)(c, vr, n, b.f.as_mut_ptr(), b.kinds.as_mut_ptr()),
                "fmi3GetIntervalDecimal",
            ),
            10 => (
                ffi!(api.get_interval_fraction)(
                    c,
                    vr,
                    n,
                    b.u.as_mut_ptr(),
                    b.u2.as_mut_ptr(),
                    b.kinds.as_mut_ptr(),
                ),
                "fmi3GetIntervalFraction",
            ),
            11 => (
                ffi!(api.get_shift_decimal)(c, vr, n, b.f.as_mut_ptr()),
                "fmi3GetShiftDecimal",
            ),
            12 => (
                ffi!(api.get_shift_fraction)(c, vr, n, b.u.as_mut_ptr(), b.u2.as_mut_ptr()),
                "fmi3GetShiftFraction",
            ),
            13 => (
                ffi!(api.set_interval_decimal)(c, vr, n, b.f_in.as_ptr()),
                "fmi3SetIntervalDecimal",
            ),
            14 => (
                ffi!(api.set_interval_fraction)(c, vr, n, b.u_in.as_ptr(), b.u_in.as_ptr()),
                "fmi3SetIntervalFraction",
            ),
            15 => (
                ffi!(api.set_shift_decimal)(c, vr, n, b.f_in.as_ptr()),
                "fmi3SetShiftDecimal",
            ),
            16 => (
                ffi!(api.set_shift_fraction)(c, vr, n, b.u_in.as_ptr(), b.u_in.as_ptr()),
                "fmi3SetShiftFraction",
            ),
            17 => (
                ffi!(api.evaluate_discrete_states)(c),
                "fmi3EvaluateDiscreteStates",
            ),
            18 => {
                let p = b.b.as_mut_ptr();
                (
                    ffi!(api.update_discrete_states)(
                        c,
                        p,
                        p.add(1),
                        p.add(2),
                        p.add(3),
                        p.add(4),
                        b.f.as_mut_ptr(),
                    ),
                    "fmi3UpdateDiscreteStates",
                )
            }
            19 => (
                ffi!(api.enter_continuous_time_mode)(c),
                "fmi3EnterContinuousTimeMode",
            ),
            20 => {
                let p = b.b.as_mut_ptr();
                (
                    ffi!(api.completed_integrator_step)(c, true, p, p.add(1)),
                    "fmi3CompletedIntegratorStep",
                )
            }
            21 => (ffi!(api.set_time)(c, b.f_in[0]), "fmi3SetTime"),
            22 => (
                ffi!(api.set_continuous_states)(c, b.f_in.as_ptr(), n),
                "fmi3SetContinuousStates",
            ),
            23 => (
                ffi!(api.get_continuous_state_derivatives)(c, b.f.as_mut_ptr(), n),
                "fmi3GetContinuousStateDerivatives",
            ),
            24 => (
                ffi!(api.get_event_indicators)(c, b.f.as_mut_ptr(), n),
                "fmi3GetEventIndicators",
            ),
            25 => (
                ffi!(api.get_continuous_states)(c, b.f.as_mut_ptr(), n),
                "fmi3GetContinuousStates",
            ),
            26 => (
                ffi!(api.get_nominals_of_continuous_states)(c, b.f.as_mut_ptr(), n),
                "fmi3GetNominalsOfContinuousStates",
            ),
            27 => (
                ffi!(api.get_number_of_event_indicators)(c, b.z.as_mut_ptr()),
                "fmi3GetNumberOfEventIndicators",
            ),
            28 => (
                ffi!(api.get_number_of_continuous_states)(c, b.z.as_mut_ptr()),
                "fmi3GetNumberOfContinuousStates",
            ),
            29 => (
                ffi!(api.get_output_derivatives)(c, vr, n, b.orders.as_ptr(), b.f.as_mut_ptr(), n),
                "fmi3GetOutputDerivatives",
            ),
            30 => (
                ffi!(api.activate_model_partition)(c, b.vr[0], b.f_in[0]),
                "fmi3ActivateModelPartition",
            ),
            _ => (ffi!(api.enter_step_mode)(c), "fmi3EnterStepMode"),
        }
    }
}

/// The FMI 3.0 variable types the model has no variables of.
const OTHER_TYPES: [&str; 10] = [
    "Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64", "String", "Binary",
];

/// Value buffers for the types without variables (8 elements of at most 8 bytes each), and
/// the value sizes of Binary.
struct OtherBuffers {
    out: [u64; 8],
    sizes_out: [usize; 8],
    input: [u64; 8],
    sizes_in: [usize; 8],
}

/// A string and a binary value for the setters (never read by this FMU).
static TEXT: &std::ffi::CStr = c"text %s";

impl OtherBuffers {
    fn new() -> OtherBuffers {
        OtherBuffers {
            out: [SENTINEL; 8],
            sizes_out: [usize::MAX; 8],
            // valid pointers for String and Binary, and harmless numbers for the others
            input: [TEXT.as_ptr() as u64; 8],
            sizes_in: [TEXT.to_bytes().len(); 8],
        }
    }

    fn untouched(&self) -> bool {
        self.out == [SENTINEL; 8] && self.sizes_out == [usize::MAX; 8]
    }
}

/// fmi3Get{type} (`get`) or fmi3Set{type} for `OTHER_TYPES[ty]`, with `nvr` value references
/// at `vr` and `nv` values (at most 8) in `b`, or NULL arrays (`vr` NULL; `b` unused if
/// `null_values`).
///
/// # Safety
/// `c` is NULL or a live FMI 3.0 instance of `api`; `vr` is NULL or holds `nvr` elements;
/// `nv <= 8`.
#[allow(clippy::too_many_arguments)]
unsafe fn call_other3(
    api: &Api3,
    c: f3::fmi3Instance,
    ty: usize,
    get: bool,
    vr: *const u32,
    nvr: usize,
    nv: usize,
    b: &mut OtherBuffers,
) -> (u32, String) {
    call_other3_nullable(api, c, ty, get, vr, nvr, nv, false, b)
}

/// [`call_other3`], with NULL value arrays if `null_values`.
///
/// # Safety
/// As [`call_other3`].
#[allow(clippy::too_many_arguments)]
unsafe fn call_other3_nullable(
    api: &Api3,
    c: f3::fmi3Instance,
    ty: usize,
    get: bool,
    vr: *const u32,
    nvr: usize,
    nv: usize,
    null_values: bool,
    b: &mut OtherBuffers,
) -> (u32, String) {
    assert!(nv <= 8);
    let name = format!("fmi3{}{}", if get { "Get" } else { "Set" }, OTHER_TYPES[ty]);
    let o: *mut u64 = if null_values {
        ptr::null_mut()
    } else {
        b.out.as_mut_ptr()
    };
    let i: *const u64 = if null_values {
        ptr::null()
    } else {
        b.input.as_ptr()
    };
    let (zo, zi) = if null_values {
        (ptr::null_mut(), ptr::null())
    } else {
        (b.sizes_out.as_mut_ptr(), b.sizes_in.as_ptr())
    };
    // SAFETY: the buffers hold 8 >= nv elements of 8 bytes, 8-byte aligned (enough for every
    // type); the instance and `vr` are as the caller says.
    let s = unsafe {
        match (ty, get) {
            (0, true) => ffi!(api.get_float32)(c, vr, nvr, o.cast(), nv),
            (1, true) => ffi!(api.get_int8)(c, vr, nvr, o.cast(), nv),
            (2, true) => ffi!(api.get_uint8)(c, vr, nvr, o.cast(), nv),
            (3, true) => ffi!(api.get_int16)(c, vr, nvr, o.cast(), nv),
            (4, true) => ffi!(api.get_uint16)(c, vr, nvr, o.cast(), nv),
            (5, true) => ffi!(api.get_uint32)(c, vr, nvr, o.cast(), nv),
            (6, true) => ffi!(api.get_int64)(c, vr, nvr, o.cast(), nv),
            (7, true) => ffi!(api.get_uint64)(c, vr, nvr, o.cast(), nv),
            (8, true) => ffi!(api.get_string)(c, vr, nvr, o.cast(), nv),
            (_, true) => ffi!(api.get_binary)(c, vr, nvr, zo, o.cast(), nv),
            (0, false) => ffi!(api.set_float32)(c, vr, nvr, i.cast(), nv),
            (1, false) => ffi!(api.set_int8)(c, vr, nvr, i.cast(), nv),
            (2, false) => ffi!(api.set_uint8)(c, vr, nvr, i.cast(), nv),
            (3, false) => ffi!(api.set_int16)(c, vr, nvr, i.cast(), nv),
            (4, false) => ffi!(api.set_uint16)(c, vr, nvr, i.cast(), nv),
            (5, false) => ffi!(api.set_uint32)(c, vr, nvr, i.cast(), nv),
            (6, false) => ffi!(api.set_int64)(c, vr, nvr, i.cast(), nv),
            (7, false) => ffi!(api.set_uint64)(c, vr, nvr, i.cast(), nv),
            (8, false) => ffi!(api.set_string)(c, vr, nvr, i.cast(), nv),
            (_, false) => ffi!(api.set_binary)(c, vr, nvr, zi, i.cast(), nv),
        }
    };
    (s, name)
}

/// An FMI 2.0 and an FMI 3.0 instance driven alike ([`Interp::op_twin`]); freed on drop (after
/// a violation too).
struct Twin {
    api: Api,
    api3: Api3,
    c2: fmi2Component,
    c3: f3::fmi3Instance,
    sinks: [Box<Sink>; 2],
}

impl Drop for Twin {
    fn drop(&mut self) {
        let (api, api3) = (self.api, self.api3);
        // SAFETY: live instances, freed once.
        unsafe {
            if !self.c2.is_null() {
                ffi!(api.free_instance)(self.c2);
            }
            if !self.c3.is_null() {
                ffi!(api3.free_instance)(self.c3);
            }
        }
    }
}

impl<S: Source> Interp<'_, S> {
    /// Unsupported FMI 3.0 function `which`: fmi3Error in every state, one logged error,
    /// nothing written, nothing changed.
    fn unsupported3(&mut self, k: usize, which: usize) {
        let n = self.count();
        let mut vr = [0u32; 8];
        for r in &mut vr[..n] {
            *r = self.vr(VarType::Real, false);
        }
        let mut scratch = Scratch::new(&vr);
        let ex = self.gate(k, F::Unsupported, REJECT);
        let (api, c, e0) = (self.api3, self.slots[k].c, self.errors(k));
        // SAFETY: a live instance; n <= 8.
        let (s, name) = unsafe { call_unsupported3(&api, c, which, n, &mut scratch) };
        self.note(k, move || format!("{name}(n = {n}) -> {s}"));
        self.settle(k, F::Unsupported, s, ex, e0);
        self.stats.unsupported += 1;
        if !scratch.untouched() {
            self.fail(format!("{name}, not supported, wrote an output"));
        }
    }

    /// fmi3Get/Set of a type without variables: no value reference with nValues = 0 is fine;
    /// any value reference is refused, and so is nValues ≠ nValueReferences (as for Float64:
    /// every variable is a scalar) and a NULL array with a non-zero length; nothing is written.
    fn op_other_types3(&mut self, k: usize, get: bool) {
        let ty = self.below(OTHER_TYPES.len());
        let n = [0, 0, 1, 2, 3][self.below(5)];
        let vrs: Vec<u32> = (0..n).map(|_| self.raw(2) as u32).collect();
        let nv = if self.chance(4) { self.below(9) } else { n };
        let null_vr = n > 0 && self.null_array();
        let null_val = nv > 0 && self.null_array();
        let ex = if n > 0 || nv != n || null_val {
            REJECT
        } else {
            SUCCEED
        };
        let f = if get { F::GetOther } else { F::SetOther };
        let ex = self.gate(k, f, ex);
        let (api, c, e0) = (self.api3, self.slots[k].c, self.errors(k));
        let mut buffers = OtherBuffers::new();
        let vr_ptr = if null_vr || n == 0 {
            ptr::null()
        } else {
            vrs.as_ptr()
        };
        // SAFETY: a live instance; the arrays are NULL or hold as many elements as passed.
        let (s, name) = unsafe {
            call_other3_nullable(&api, c, ty, get, vr_ptr, n, nv, null_val, &mut buffers)
        };
        let vrs_c = vrs.clone();
        self.note(k, move || {
            format!("{name}({vrs_c:?}, nValues {nv}, null {null_vr}/{null_val}) -> {s}")
        });
        self.settle(k, f, s, ex, e0);
        if !buffers.untouched() {
            self.fail(format!(
                "fmi3{}{} wrote values (the model has no such variables)",
                if get { "Get" } else { "Set" },
                OTHER_TYPES[ty]
            ));
        }
    }

    /// `time` (value reference 999): read with fmi3GetFloat64 (alone or among others: the
    /// model's time, bit for bit), or set with fmi3SetFloat64 (refused: it is the independent
    /// variable).
    fn op_time3(&mut self, k: usize) {
        let mut vrs = if self.chance(2) {
            Vec::new()
        } else {
            self.vrs(k, VarType::Real, false)
        };
        let at = self.below(vrs.len() + 1);
        vrs.insert(at, VR_TIME);
        if self.chance(3) {
            let time = if self.chance(2) {
                self.slots[k].model.time
            } else {
                0.0
            };
            let values: Vec<f64> = vrs
                .iter()
                .map(|&r| if r == VR_TIME { time } else { 0.0 })
                .collect();
            self.set_real(k, &vrs, &values, (false, false), vrs.len());
        } else {
            self.get_real(k, &vrs, false);
        }
    }

    /// A parameter far outside the device's range (accepted: each value is range-checked on its
    /// own), then an ordinary run: its steps fail (the plant integrator's step size underflows),
    /// which takes the instance to the error state. (FMI 2.0 sequences get there only by
    /// chance, a few times in a thousand.)
    fn op_failing_run3(&mut self, k: usize) {
        let name = ["k0", "c0b", "c1b", "alpha_b"][self.below(4)];
        self.set_real(
            k,
            &[VARIABLES[position(name)].vr],
            &[1e300],
            (false, false),
            1,
        );
        self.op_nominal_run(k);
    }

    /// Records a call of the twins for the trace of a violation.
    fn note_twin(&mut self, call: impl Fn() -> String + 'static) {
        self.stats.calls += 1;
        if self.trace.len() == 60 {
            self.trace.pop_front();
        }
        self.trace
            .push_back(Box::new(move || format!("[twin] {}", call())));
    }

    /// The two twins' statuses and logged errors for one call must agree.
    fn twin_same(&mut self, twin: &Twin, what: &'static str, s2: u32, s3: u32, errors: [usize; 2]) {
        let logged = [
            twin.sinks[0].errors.get() - errors[0],
            twin.sinks[1].errors.get() - errors[1],
        ];
        self.note_twin(move || format!("{what}: FMI 2.0 {s2}, FMI 3.0 {s3}, errors {logged:?}"));
        for sink in &twin.sinks {
            let bad = sink.bad.borrow().clone();
            if let Some(b) = bad {
                self.fail(format!("twin {what}: malformed log message: {b}"));
            }
        }
        if s2 != s3 || logged[0] != logged[1] {
            self.fail(format!(
                "twin {what}: FMI 2.0 returned {} logging {} errors, FMI 3.0 {} logging {} (same configuration and inputs); last messages {:?} / {:?}",
                status_of(Ver::Fmi2, s2),
                logged[0],
                status_of(Ver::Fmi3, s3),
                logged[1],
                twin.sinks[0].last.borrow(),
                twin.sinks[1].last.borrow()
            ));
        }
    }

    fn twin_errors(twin: &Twin) -> [usize; 2] {
        [twin.sinks[0].errors.get(), twin.sinks[1].errors.get()]
    }

    /// Every Real variable of both twins, bit for bit (and FMI 3.0's `time` against FMI 2.0's
    /// last successful time); returns whether the reads succeeded.
    fn twin_compare(&mut self, twin: &Twin, when: &'static str) -> bool {
        let vrs: Vec<u32> = VARIABLES
            .iter()
            .filter(|v| v.ty == VarType::Real)
            .map(|v| v.vr)
            .collect();
        let n = vrs.len();
        let mut a = vec![f64::from_bits(SENTINEL); n];
        let mut b = vec![f64::from_bits(SENTINEL); n];
        let (mut t2, mut t3) = (f64::NAN, f64::NAN);
        let e = Self::twin_errors(twin);
        let (api, api3) = (twin.api, twin.api3);
        // SAFETY: live instances; the arrays hold n elements.
        let (s2, s3) = unsafe {
            (
                ffi!(api.get_real)(twin.c2, vrs.as_ptr(), n, a.as_mut_ptr()),
                ffi!(api3.get_float64)(twin.c3, vrs.as_ptr(), n, b.as_mut_ptr(), n),
            )
        };
        self.twin_same(twin, when, s2, s3, e);
        if s2 != OK && s2 != WARNING {
            return false;
        }
        // (fmi2GetRealStatus is not allowed after an error: its refusal is logged, and not
        // compared)
        // SAFETY: live instances, valid out-pointers.
        let (st2, st3) = unsafe {
            (
                ffi!(api.get_real_status)(twin.c2, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t2),
                ffi!(api3.get_float64)(twin.c3, &VR_TIME, 1, &mut t3, 1),
            )
        };
        if let Some(i) = (0..n).find(|&i| a[i].to_bits() != b[i].to_bits()) {
            self.fail(format!(
                "twin {when}: {} is {:e} through FMI 2.0 and {:e} through FMI 3.0",
                VARIABLES
                    .iter()
                    .find(|v| v.ty == VarType::Real && v.vr == vrs[i])
                    .map_or("?", |v| v.name),
                a[i],
                b[i]
            ));
        }
        if st2 == OK && (st3 != OK || t2.to_bits() != t3.to_bits()) {
            self.fail(format!(
                "twin {when}: fmi2 last successful time {t2:e}, fmi3 time {t3:e} (status {st3})"
            ));
        }
        true
    }

    /// The payloads of the two twins' serialized FMU states: the same model data, byte for
    /// byte (the blobs differ only in magic and format version); returns the handles.
    fn twin_states(&mut self, twin: &Twin) -> Option<(fmi2FMUstate, f3::fmi3FMUState)> {
        let (api, api3) = (twin.api, twin.api3);
        let (mut h2, mut h3): (fmi2FMUstate, f3::fmi3FMUState) = (ptr::null_mut(), ptr::null_mut());
        let e = Self::twin_errors(twin);
        // SAFETY: live instances and handle variables.
        let (s2, s3) = unsafe {
            (
                ffi!(api.get_fmu_state)(twin.c2, &mut h2),
                ffi!(api3.get_fmu_state)(twin.c3, &mut h3),
            )
        };
        self.twin_same(twin, "GetFMUState", s2, s3, e);
        if s2 != OK {
            return None;
        }
        let (mut n2, mut n3) = (0usize, 0usize);
        // SAFETY: registered handles and valid size pointers.
        unsafe {
            let e = Self::twin_errors(twin);
            let s2 = ffi!(api.serialized_fmu_state_size)(twin.c2, h2, &mut n2);
            let s3 = ffi!(api3.serialized_fmu_state_size)(twin.c3, h3, &mut n3);
            self.twin_same(twin, "SerializedFMUStateSize", s2, s3, e);
        }
        let (mut b2, mut b3) = (vec![0u8; n2], vec![0u8; n3]);
        // SAFETY: buffers of the announced sizes.
        unsafe {
            let e = Self::twin_errors(twin);
            let s2 = ffi!(api.serialize_fmu_state)(twin.c2, h2, b2.as_mut_ptr().cast(), n2);
            let s3 = ffi!(api3.serialize_fmu_state)(twin.c3, h3, b3.as_mut_ptr(), n3);
            self.twin_same(twin, "SerializeFMUState", s2, s3, e);
        }
        // magic (8), format version (4), then GUID length, GUID, payload length, payload,
        // checksum (8): all but the checksum are the same after the version
        let same = n2 == n3
            && n2 > 20
            && &b2[..8] == magic(Ver::Fmi2)
            && &b3[..8] == magic(Ver::Fmi3)
            && b2[12..n2 - 8] == b3[12..n3 - 8];
        if !same {
            self.fail(format!(
                "twin: the serialized FMU states differ beyond their headers ({n2} and {n3} bytes)"
            ));
        }
        self.stats.twin_states += 1;
        Some((h2, h3))
    }

    /// An FMI 2.0 and an FMI 3.0 instance of their own (not in the slots), with the same
    /// configuration (identifier model and source, a few parameters, the experiment) and the
    /// same inputs for a few steps, with an FMU-state round trip now and then: every status
    /// and the number of logged errors must agree, every Real variable must read the same bit
    /// for bit, and so must the model data in their serialized FMU states.
    fn op_twin(&mut self) {
        let steps = 1 + self.below(24);
        let h = [1e-3, 2e-3, 5e-3, 1e-2][self.below(4)];
        let bank = self.chance(4);
        // the samples of both runs (the default Ts, 1 ms; the bank costs about 3 samples)
        let samples = 2.0 * steps as f64 * (h / 1e-3) * if bank { 3.0 } else { 1.0 };
        if self.work + samples > SAMPLE_BUDGET {
            self.stats.steps_skipped += 1;
            return;
        }
        self.work += samples;
        let source = 1 + self.below(2) as i32;
        let start = [0.0, 0.0, 1.5, -3.0][self.below(4)];
        let tol = [None, None, Some(1e-6), Some(1e-10)][self.below(4)];
        let params: Vec<usize> = (0..VARIABLES.len())
            .filter(|&p| {
                let v = &VARIABLES[p];
                v.ty == VarType::Real
                    && v.causality == Causality::Parameter
                    // the cost of a step: bounded by the budget above only with these as given
                    && v.name != "sample_period"
                    && v.name != "tolerance"
            })
            .collect();
        let set: Vec<(u32, f64)> = (0..self.below(4))
            .map(|_| {
                let p = params[self.below(params.len())];
                let x = if self.chance(4) {
                    self.real_for(Some(p))
                } else {
                    let s = match VARIABLES[p].start {
                        Some(Start::Real(s)) => s,
                        _ => 1.0,
                    };
                    s * [1.0, 1.1, 0.9, 2.0, 0.5][self.below(5)]
                };
                (VARIABLES[p].vr, x)
            })
            .collect();
        let amplitude = 0.005 + 0.01 * self.unit();
        let omega = 10.0 + 40.0 * self.unit();
        let (api, api3) = (self.api, self.api3);
        let mut twin = Twin {
            api,
            api3,
            c2: ptr::null_mut(),
            c3: ptr::null_mut(),
            sinks: [Box::new(Sink::new("twin")), Box::new(Sink::new("twin"))],
        };
        twin.c2 = crate::api::instantiate(&api, "twin", &twin.sinks[0], false);
        twin.c3 = crate::api::instantiate3(&api3, "twin", &twin.sinks[1], false);
        let (a, b) = (twin.c2, twin.c3);
        let model = if bank { 2 } else { 1 };
        let int_vrs = [
            VARIABLES[position("identifier_model")].vr,
            VARIABLES[position("identifier_source")].vr,
        ];
        let (pv, px): (Vec<u32>, Vec<f64>) = set.iter().copied().unzip();
        let e = Self::twin_errors(&twin);
        // SAFETY: live instances; every array holds as many elements as passed.
        let (s2, s3) = unsafe {
            (
                ffi!(api.set_integer)(a, int_vrs.as_ptr(), 2, [model, source].as_ptr()),
                ffi!(api3.set_int32)(b, int_vrs.as_ptr(), 2, [model, source].as_ptr(), 2),
            )
        };
        self.twin_same(&twin, "SetInteger", s2, s3, e);
        let e = Self::twin_errors(&twin);
        // SAFETY: as above.
        let (s2, s3) = unsafe {
            (
                ffi!(api.set_real)(a, pv.as_ptr(), pv.len(), px.as_ptr()),
                ffi!(api3.set_float64)(b, pv.as_ptr(), pv.len(), px.as_ptr(), px.len()),
            )
        };
        self.twin_same(&twin, "SetReal (parameters)", s2, s3, e);
        let e = Self::twin_errors(&twin);
        // SAFETY: live instances.
        let (s_setup, s2, s3) = unsafe {
            (
                ffi!(api.setup_experiment)(
                    a,
                    i32::from(tol.is_some()),
                    tol.unwrap_or(0.0),
                    start,
                    0,
                    0.0,
                ),
                ffi!(api.enter_initialization_mode)(a),
                ffi!(api3.enter_initialization_mode)(
                    b,
                    tol.is_some(),
                    tol.unwrap_or(0.0),
                    start,
                    false,
                    0.0,
                ),
            )
        };
        if s_setup != OK {
            self.fail(format!("twin: fmi2SetupExperiment returned {s_setup}"));
        }
        self.twin_same(&twin, "EnterInitializationMode", s2, s3, e);
        let e = Self::twin_errors(&twin);
        // SAFETY: live instances.
        let (s2, s3) = unsafe {
            (
                ffi!(api.exit_initialization_mode)(a),
                ffi!(api3.exit_initialization_mode)(b),
            )
        };
        self.twin_same(&twin, "ExitInitializationMode", s2, s3, e);
        if s2 != OK && s2 != WARNING {
            // an inconsistent configuration, refused by both
            return;
        }
        if !self.twin_compare(&twin, "after initialization") {
            return;
        }
        let in_vrs = ["x", "xdot", "v", "F_measured"].map(|n| VARIABLES[position(n)].vr);
        let mut time = start;
        let mut saved: Option<(fmi2FMUstate, f3::fmi3FMUState, f64)> = None;
        for i in 0..steps {
            let t = time;
            let x = amplitude * (omega * (t - start)).sin();
            let xdot = amplitude * omega * (omega * (t - start)).cos();
            let v = 2.0 * (3.0 * t).sin().abs();
            let f = match self.below(20) {
                0 | 1 => f64::NAN,
                2 => self.real_for(None),
                _ => 800.0 * xdot + 200.0 * v,
            };
            let inputs = [x, xdot, v, f];
            let e = Self::twin_errors(&twin);
            // SAFETY: live instances; four-element arrays.
            let (s2, s3) = unsafe {
                (
                    ffi!(api.set_real)(a, in_vrs.as_ptr(), 4, inputs.as_ptr()),
                    ffi!(api3.set_float64)(b, in_vrs.as_ptr(), 4, inputs.as_ptr(), 4),
                )
            };
            self.twin_same(&twin, "SetReal (inputs)", s2, s3, e);
            if i == steps / 2 && saved.is_none() && self.chance(2) {
                saved = self.twin_states(&twin).map(|(h2, h3)| (h2, h3, time));
            }
            let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
            let e = Self::twin_errors(&twin);
            // SAFETY: live instances and valid output pointers.
            let (s2, s3) = unsafe {
                (
                    ffi!(api.do_step)(a, t, h, 0),
                    ffi!(api3.do_step)(
                        b,
                        t,
                        h,
                        false,
                        &mut event,
                        &mut terminate,
                        &mut early,
                        &mut last,
                    ),
                )
            };
            self.twin_same(&twin, "DoStep", s2, s3, e);
            if s2 == OK || s2 == WARNING {
                time = t + h;
                if event || terminate || early || last.to_bits() != time.to_bits() {
                    self.fail(format!(
                        "twin: fmi3DoStep returned flags {:?}, lastSuccessfulTime {last:e} (expected {time:e})",
                        [event, terminate, early]
                    ));
                }
            }
            self.stats.twin_steps += 1;
            if !self.twin_compare(&twin, "after a step") || s2 == ERROR {
                break;
            }
        }
        if let Some((h2, h3, t)) = saved {
            // back to the saved point: both continue alike from there
            let e = Self::twin_errors(&twin);
            // SAFETY: live instances and their registered handles.
            let (s2, s3) = unsafe {
                (
                    ffi!(api.set_fmu_state)(a, h2),
                    ffi!(api3.set_fmu_state)(b, h3),
                )
            };
            self.twin_same(&twin, "SetFMUState", s2, s3, e);
            if self.twin_compare(&twin, "after restoring an FMU state") {
                let e = Self::twin_errors(&twin);
                let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
                // SAFETY: live instances and valid output pointers.
                let (s2, s3) = unsafe {
                    (
                        ffi!(api.do_step)(a, t, h, 0),
                        ffi!(api3.do_step)(
                            b,
                            t,
                            h,
                            false,
                            &mut event,
                            &mut terminate,
                            &mut early,
                            &mut last,
                        ),
                    )
                };
                self.twin_same(&twin, "DoStep after restoring", s2, s3, e);
                self.twin_compare(&twin, "after a step from a restored state");
            }
        }
    }
}
