//! Versioned wire messages between the coordinator and its workers.
//!
//! Every message on the iceoryx2 service is one byte slice:
//!
//! ```text
//! "HAPF" (4 bytes) | version (u16, little endian) | bincode-2 (serde, standard config) of Message
//! ```
//!
//! The conversation (the coordinator is the only server, each worker a client):
//!
//! | request (worker)           | response (coordinator)                 |
//! |----------------------------|----------------------------------------|
//! | `Hello{worker_id,node_id,pid}` | `Ack`                              |
//! | `Ready{worker_id}`         | `Job(job)`, `Wait{retry_ms}` or `Shutdown` |
//! | `Result{worker_id,result}` | `Ack` (resent by the worker until acked; duplicates are dropped) |
//! | `Heartbeat{worker_id}`     | `Ack`                                  |
//! | anything undecodable       | `Error(reason)`                        |
//!
//! [`decode`] never panics: a short, foreign, version-mismatched, oversized,
//! truncated or trailing-garbage byte string is a [`WireError`]. Decoding
//! is bounded by [`MAX_MESSAGE_BYTES`] (bincode's limit), so a forged
//! length prefix cannot make it allocate without bound.

use crate::job::{Job, JobResult};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The first four bytes of every message.
pub const MAGIC: [u8; 4] = *b"HAPF";
/// The wire version; bump it whenever [`Message`] or anything it carries changes shape.
pub const VERSION: u16 = 12;
/// [`fingerprint`] of the method list and the row schema that [`VERSION`]
/// was set for. A unit test asserts they are equal, so that adding,
/// renaming or reordering a method, a setting column or a runs.csv column
/// fails until the version is bumped (workers of the old list would send
/// rows the coordinator reads wrongly) and this constant updated.
pub const FINGERPRINT: u64 = 0x5076_a6dc_be74_7974;

/// FNV-1a (64 bit) over the method names in registry order, each followed
/// by its setting columns, then runs.csv's header (the row struct's fixed
/// fields and the setting columns, in order); every name ends in a NUL.
pub fn fingerprint() -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |s: &str| {
        for b in s.bytes().chain(std::iter::once(0)) {
            h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for m in crate::methods::Method::ALL {
        eat(m.name());
        for c in m.columns() {
            eat(c.name);
        }
        eat("");
    }
    for c in crate::row::header() {
        eat(&c);
    }
    h
}

/// Length of the header: magic and version.
pub const HEADER_LEN: usize = 6;
/// The largest message either side encodes or decodes (and bincode's decode limit).
pub const MAX_MESSAGE_BYTES: usize = 256 << 20;

/// One message of the coordinator-worker protocol (see the module table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Message {
    /// A worker introduces itself: the id the coordinator gave it on its
    /// command line, its iceoryx2 node id (so a dead node maps to its job),
    /// and its process id.
    Hello { worker_id: u32, node_id: String, pid: u32 },
    /// A worker asks for a job.
    Ready { worker_id: u32 },
    /// The coordinator hands out a job.
    Job(Box<Job>),
    /// A worker returns a finished job.
    Result { worker_id: u32, result: Box<JobResult> },
    /// A worker says it is alive.
    Heartbeat { worker_id: u32 },
    /// The coordinator accepts a request.
    Ack,
    /// No job right now (all remaining jobs are in flight): ask again later.
    Wait { retry_ms: u32 },
    /// No more jobs: the worker exits.
    Shutdown,
    /// The peer's request could not be used.
    Error(String),
}

impl Message {
    /// A short name for logs.
    pub fn kind(&self) -> &'static str {
        match self {
            Message::Hello { .. } => "hello",
            Message::Ready { .. } => "ready",
            Message::Job(_) => "job",
            Message::Result { .. } => "result",
            Message::Heartbeat { .. } => "heartbeat",
            Message::Ack => "ack",
            Message::Wait { .. } => "wait",
            Message::Shutdown => "shutdown",
            Message::Error(_) => "error",
        }
    }
}

/// Why bytes are not a message (or a message could not be encoded).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum WireError {
    /// Fewer bytes than the header.
    TooShort(usize),
    /// The first four bytes are not [`MAGIC`].
    BadMagic,
    /// A different protocol version.
    Version { got: u16, want: u16 },
    /// Larger than [`MAX_MESSAGE_BYTES`].
    TooLarge(usize),
    /// bincode rejected the body.
    Decode(String),
    /// The body decoded but bytes were left over.
    Trailing(usize),
    /// A job that decoded but fails the checks a sweep file passes.
    Invalid(String),
    /// bincode could not encode the message.
    Encode(String),
}

impl fmt::Display for WireError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WireError::TooShort(n) => write!(f, "message of {n} bytes is shorter than the {HEADER_LEN}-byte header"),
            WireError::BadMagic => write!(f, "message does not start with the hapf magic"),
            WireError::Version { got, want } => write!(f, "wire version {got}, expected {want}"),
            WireError::TooLarge(n) => write!(f, "message of {n} bytes exceeds the {MAX_MESSAGE_BYTES}-byte limit"),
            WireError::Decode(e) => write!(f, "undecodable message body: {e}"),
            WireError::Trailing(n) => write!(f, "{n} trailing bytes after the message body"),
            WireError::Invalid(e) => write!(f, "invalid job: {e}"),
            WireError::Encode(e) => write!(f, "cannot encode message: {e}"),
        }
    }
}

impl std::error::Error for WireError {}

/// bincode's standard configuration, bounded by [`MAX_MESSAGE_BYTES`].
fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_MESSAGE_BYTES>()
}

/// Encodes a message with its header.
pub fn encode(msg: &Message) -> Result<Vec<u8>, WireError> {
    let mut out = Vec::with_capacity(256);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    let body = bincode::serde::encode_to_vec(msg, config()).map_err(|e| WireError::Encode(e.to_string()))?;
    out.extend_from_slice(&body);
    if out.len() > MAX_MESSAGE_BYTES {
        return Err(WireError::TooLarge(out.len()));
    }
    Ok(out)
}

/// Decodes one message; every malformed input is an error, never a panic.
pub fn decode(bytes: &[u8]) -> Result<Message, WireError> {
    if bytes.len() < HEADER_LEN {
        return Err(WireError::TooShort(bytes.len()));
    }
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(WireError::TooLarge(bytes.len()));
    }
    if bytes[..4] != MAGIC {
        return Err(WireError::BadMagic);
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != VERSION {
        return Err(WireError::Version { got: version, want: VERSION });
    }
    let body = &bytes[HEADER_LEN..];
    let (msg, used): (Message, usize) =
        bincode::serde::decode_from_slice(body, config()).map_err(|e| WireError::Decode(e.to_string()))?;
    if used != body.len() {
        return Err(WireError::Trailing(body.len() - used));
    }
    if let Message::Job(job) = &msg {
        job.validate().map_err(WireError::Invalid)?;
    }
    Ok(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::*;
    use crate::workspace::{Obstacle, Workspace};
    use proptest::prelude::*;

    #[test]
    fn the_wire_version_matches_the_method_list_and_row_schema() {
        assert_eq!(
            fingerprint(),
            FINGERPRINT,
            "the method list or row schema changed: bump wire::VERSION (now {VERSION}) and update FINGERPRINT to {:#018x}",
            fingerprint()
        );
    }

    /// A workspace in its validated form, as every job carries it.
    fn workspace(r: f64) -> Workspace {
        let obstacles = vec![
            Obstacle::Disk { center: [-2.0, 0.5], radius: r },
            Obstacle::Polygon { vertices: vec![[3.0, 2.0], [4.0, 2.0], [4.0, 3.0]] },
        ];
        Workspace::new("square".into(), vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]], obstacles, "test").unwrap()
    }

    prop_compose! {
        fn arb_job()(seed in any::<u64>(), r in 0.01f64..2.0, g in 1usize..40, lam in 0.01f64..0.99,
                     starts in prop::collection::vec((-4.9f64..4.9, -4.9f64..4.9), 0..6),
                     rrt in any::<bool>(), budget in prop::option::of(0.1f64..10.0),
                     name in "[a-z0-9_]{0,24}") -> Job {
            let ws = workspace(r);
            let starts: Vec<_> = starts.into_iter().map(|(x, y)| [x, y]).filter(|p| ws.clearance(*p) > 0.0).collect();
            let mut j = Job {
                id: String::new(),
                config: name,
                workspace: ws,
                goal: [1.0, 1.0],
                start_indices: (0..starts.len()).map(|i| 3 * i + 1).collect(),
                starts,
                methods: if rrt {
                    vec![Planner::RrtStar(RrtParams { iterations: 20000, time_budget_s: budget, range_factor: 0.2, goal_bias: 0.05, rewire_factor: 1.1 })]
                } else {
                    let h = HapfParams { grid: g, overlap: lam, gamma: 1.0, samples: 2000, width_factor: 4.0,
                        sampling: Sampling::Uniform, margin: 0.1, max_iterations: 15, tolerance: 1e-3, ridge: 1e-10 };
                    vec![Planner::Harmonic(Default::default()), Planner::Offline(h), Planner::Online(crate::methods::online::Settings { hapf: h, law: LawParams::DEFAULT })]
                },
                seed,
                cost: CostParams { beta: 1.0, rho: r, u_max: 1.0 },
                objective: crate::objective::Objective::Quadratic,
                map: MapParams { tau: crate::job::Tau::Thesis, ..MapParams::uniform(800) },
                rollout: RolloutParams::DEFAULT,
            };
            j.id = j.content_id().unwrap();
            j
        }
    }

    prop_compose! {
        fn arb_result()(job in arb_job(), costs in prop::collection::vec(-1e3f64..1e3, 0..8),
                        reason in "\\PC{0,40}", pts in prop::collection::vec((0f64..1.0, -5f64..5.0, -5f64..5.0), 0..50),
                        nan in any::<bool>()) -> JobResult {
            let rows = costs.iter().enumerate().map(|(i, c)| {
                let mut r = RunRow::template(&Job { starts: vec![[0.0, 0.0]], start_indices: vec![0], ..job.clone() }, &Planner::default_for(Method::ALL[i % Method::ALL.len()]), 0);
                r.cost = if nan { f64::NAN } else { *c };
                r.final_distance = f64::INFINITY;
                r.reason = reason.clone();
                r.status = [Status::Ok, Status::Failed, Status::Timeout][i % 3];
                r
            }).collect();
            JobResult {
                job: job.id.clone(),
                rows,
                training: vec![TrainingIter { iteration: 1, residual: 0.5, condition: 1e8, mean_v: 1.0, min_v: 0.1, policy_change: 0.2, weight_norm: 3.0 }],
                trajectories: vec![Trajectory { method: Method::Offline, start_index: 0, points: pts.iter().map(|p| [p.0, p.1, p.2]).collect() }],
                anytime: vec![Anytime { start_index: 1, checkpoints: vec![(10, 0.1, f64::INFINITY)], tree: vec![[[0.0, 1.0], [2.0, 3.0]]] }],
                value: nan.then(|| ValueField { bbox: [-5.0, -5.0, 5.0, 5.0], nx: 2, ny: 1, value: vec![f64::NAN, 1.0], velocity: vec![[0.0, 1.0]; 2] }),
                map: nan.then(|| MapPicture { lines: vec![(true, vec![[0.0, 1.0, 0.5, -0.25]])], punctures: vec![[0.1, 0.2]] }),
            }
        }
    }

    fn arb_message() -> impl Strategy<Value = Message> {
        prop_oneof![
            (any::<u32>(), "[0-9]{1,39}", any::<u32>()).prop_map(|(w, n, p)| Message::Hello { worker_id: w, node_id: n, pid: p }),
            any::<u32>().prop_map(|w| Message::Ready { worker_id: w }),
            arb_job().prop_map(|j| Message::Job(Box::new(j))),
            (any::<u32>(), arb_result()).prop_map(|(w, r)| Message::Result { worker_id: w, result: Box::new(r) }),
            any::<u32>().prop_map(|w| Message::Heartbeat { worker_id: w }),
            Just(Message::Ack),
            any::<u32>().prop_map(|r| Message::Wait { retry_ms: r }),
            Just(Message::Shutdown),
            "\\PC{0,80}".prop_map(Message::Error),
        ]
    }

    /// Equality that treats NaN as equal to NaN, via the encoding itself:
    /// equal messages encode to equal bytes.
    fn same(a: &Message, b: &Message) -> bool {
        encode(a).ok() == encode(b).ok()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn every_message_round_trips(msg in arb_message()) {
            let bytes = encode(&msg).unwrap();
            let back = decode(&bytes).unwrap();
            prop_assert!(same(&msg, &back), "{msg:?} came back as {back:?}");
            prop_assert_eq!(back.kind(), msg.kind());
        }

        #[test]
        fn truncated_messages_are_errors(msg in arb_message(), cut in any::<prop::sample::Index>()) {
            let bytes = encode(&msg).unwrap();
            let n = cut.index(bytes.len());
            prop_assert!(decode(&bytes[..n]).is_err(), "a {}-byte prefix of {} bytes decoded", n, bytes.len());
        }

        #[test]
        fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
            // Random bytes almost never carry the magic; decode must still return.
            prop_assert!(decode(&bytes).is_err());
        }

        #[test]
        fn random_bodies_behind_a_valid_header_never_panic(body in prop::collection::vec(any::<u8>(), 0..512)) {
            let mut bytes = MAGIC.to_vec();
            bytes.extend_from_slice(&VERSION.to_le_bytes());
            bytes.extend_from_slice(&body);
            // Some short bodies are valid messages (e.g. [5] is Ack); what
            // matters is that decoding returns, and that a success is a
            // message that itself round-trips.
            if let Ok(m) = decode(&bytes) {
                prop_assert!(same(&decode(&encode(&m).unwrap()).unwrap(), &m));
            }
        }

        #[test]
        fn flipped_bytes_never_panic(msg in arb_message(), at in any::<prop::sample::Index>(), x in 1u8..=255) {
            let mut bytes = encode(&msg).unwrap();
            let i = at.index(bytes.len());
            bytes[i] ^= x;
            let _ = decode(&bytes);
        }
    }

    #[test]
    fn a_decoded_job_is_validated_like_a_sweep_file() {
        let good = crate::fixtures::thesis_job(vec![Method::Harmonic]);
        assert!(decode(&encode(&Message::Job(Box::new(good.clone()))).unwrap()).is_ok());
        let mut crossing = good.clone();
        crossing.workspace.boundary = vec![[-5.0, -5.0], [5.0, 5.0], [5.0, -5.0], [-5.0, 5.0]];
        let mut start_inside = good.clone();
        start_inside.starts[0] = [-2.0, 0.5];
        let mut nan_goal = good.clone();
        nan_goal.goal = [f64::NAN, 0.0];
        let mut short_indices = good.clone();
        short_indices.start_indices.pop();
        let mut twice = good.clone();
        twice.start_indices[1] = twice.start_indices[0];
        let mut no_method = good;
        no_method.methods.clear();
        for (job, what) in [
            (crossing, "invalid workspace"),
            (start_inside, "starts[0]"),
            (nan_goal, "goal"),
            (short_indices, "start indices for"),
            (twice, "listed twice"),
            (no_method, "no method"),
        ] {
            match decode(&encode(&Message::Job(Box::new(job))).unwrap()) {
                Err(WireError::Invalid(e)) => assert!(e.contains(what), "{e}"),
                other => panic!("expected an invalid job ({what}), got {other:?}"),
            }
        }
    }

    #[test]
    fn version_mismatch_is_an_error() {
        let mut bytes = encode(&Message::Ack).unwrap();
        bytes[4] = bytes[4].wrapping_add(1);
        assert_eq!(decode(&bytes), Err(WireError::Version { got: VERSION + 1, want: VERSION }));
        bytes[0] = b'X';
        assert_eq!(decode(&bytes), Err(WireError::BadMagic));
    }

    #[test]
    fn trailing_bytes_are_an_error() {
        let mut bytes = encode(&Message::Shutdown).unwrap();
        bytes.push(0);
        assert_eq!(decode(&bytes), Err(WireError::Trailing(1)));
    }

    #[test]
    fn a_forged_huge_length_is_an_error_not_an_allocation() {
        // Error(String) with a length prefix of u64::MAX (varint tag 253).
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&VERSION.to_le_bytes());
        bytes.push(8); // variant index of Error
        bytes.push(253);
        bytes.extend_from_slice(&u64::MAX.to_le_bytes());
        assert!(matches!(decode(&bytes), Err(WireError::Decode(_))));
    }
}
