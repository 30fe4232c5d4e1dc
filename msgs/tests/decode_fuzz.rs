//! Decoding untrusted bytes: `from_cdr` of every request-like type (our service requests and
//! action goal, the FollowJointTrajectory / GripperCommand goals, the std_srvs requests, and
//! PointCloud2) must return `Ok` or `Err` on random and mutated input, never panic, and never
//! allocate more than a small multiple of the input size (a length prefix of 4·10⁹ must be an
//! error, not an out-of-memory abort).
//!
//! Allocation sizes are measured by a counting global allocator, per thread. Each property runs
//! a bounded number of cases per type (see `CASES`), so the whole file takes a few seconds.

mod samples;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use lfd_msgs::cdr::{CDR_BE, CDR_LE};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

// ---------------------------------------------------------------------------------------------
// Counting allocator: the largest single allocation (or reallocation) made by this thread
// while tracking is on.

struct Counting;

thread_local! {
    static TRACKING: Cell<bool> = const { Cell::new(false) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    // `try_with`: TLS may be gone during thread teardown.
    let _ = TRACKING.try_with(|tracking| {
        if tracking.get() {
            let _ = LARGEST.try_with(|largest| largest.set(largest.get().max(size)));
        }
    });
}

// SAFETY: forwards to the system allocator unchanged; only records sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Decodes `bytes` as the sample's type; returns the largest allocation it made and the result.
fn decode_measured(
    sample: &samples::Sample,
    bytes: &[u8],
) -> (usize, Result<(), lfd_msgs::MsgError>) {
    LARGEST.with(|l| l.set(0));
    TRACKING.with(|t| t.set(true));
    let result = (sample.decode)(bytes);
    TRACKING.with(|t| t.set(false));
    (LARGEST.with(|l| l.get()), result)
}

/// The most a decode may allocate at once: every element of a sequence takes at least one input
/// byte, and a Rust element (e.g. a 24-byte `String` from a 4-byte empty CDR string) is at most
/// a few dozen times its smallest encoding, doubled by `Vec` growth.
fn allocation_limit(input_len: usize) -> usize {
    64 * input_len + 64 * 1024
}

fn check_decode(sample: &samples::Sample, bytes: &[u8]) -> Result<(), TestCaseError> {
    let (largest, _result) = decode_measured(sample, bytes);
    let limit = allocation_limit(bytes.len());
    if largest > limit {
        return Err(TestCaseError::fail(format!(
            "{}: decoding {} bytes allocated {largest} bytes at once (limit {limit})",
            sample.type_name,
            bytes.len()
        )));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Inputs

/// Cases per type and property.
const CASES: u32 = 2000;

fn runner() -> TestRunner {
    TestRunner::new(Config {
        cases: CASES,
        failure_persistence: None,
        max_shrink_time: 10_000,
        ..Config::default()
    })
}

/// Suspicious 32-bit values: small lengths, huge lengths, booleans out of range.
fn word() -> impl Strategy<Value = u32> {
    prop_oneof![
        0u32..4,
        Just(u32::MAX),
        Just(4_000_000_000),
        Just(0x8000_0000),
        0x0100_0000u32..0x1000_0000,
        any::<u32>(),
    ]
}

/// Random input: a valid or random header, then random bytes or random "length-like" words.
fn random_input() -> impl Strategy<Value = Vec<u8>> {
    let header = prop_oneof![Just(CDR_LE), Just(CDR_BE), any::<[u8; 4]>()];
    let body = prop_oneof![
        prop::collection::vec(any::<u8>(), 0..256),
        prop::collection::vec(word(), 0..64)
            .prop_map(|ws| ws.iter().flat_map(|w| w.to_le_bytes()).collect()),
        prop::collection::vec(word(), 0..64)
            .prop_map(|ws| ws.iter().flat_map(|w| w.to_be_bytes()).collect()),
    ];
    (header, body).prop_map(|(h, b)| h.iter().copied().chain(b).collect())
}

/// One edit of a valid encoding.
#[derive(Debug, Clone)]
enum Mutation {
    /// Overwrite one byte.
    Set(Index, u8),
    /// Cut the input short.
    Truncate(Index),
    /// Overwrite a 4-aligned payload word (a length prefix, if it is one) little-endian.
    Word(Index, u32),
    /// Insert bytes.
    Insert(Index, Vec<u8>),
    /// Delete up to 8 bytes.
    Delete(Index, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<Index>(), any::<u8>()).prop_map(|(i, b)| Mutation::Set(i, b)),
        any::<Index>().prop_map(Mutation::Truncate),
        (any::<Index>(), word()).prop_map(|(i, w)| Mutation::Word(i, w)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        (any::<Index>(), 1usize..8).prop_map(|(i, n)| Mutation::Delete(i, n)),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    if bytes.is_empty() {
        return;
    }
    match m {
        Mutation::Set(i, b) => {
            let k = i.index(bytes.len());
            bytes[k] = *b;
        }
        Mutation::Truncate(i) => bytes.truncate(i.index(bytes.len())),
        Mutation::Word(i, w) => {
            let words = bytes.len().saturating_sub(4) / 4;
            if words > 0 {
                let k = 4 + 4 * i.index(words);
                bytes[k..k + 4].copy_from_slice(&w.to_le_bytes());
            }
        }
        Mutation::Insert(i, b) => {
            let k = i.index(bytes.len() + 1);
            bytes.splice(k..k, b.iter().copied());
        }
        Mutation::Delete(i, n) => {
            let k = i.index(bytes.len());
            let end = (k + n).min(bytes.len());
            bytes.drain(k..end);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Properties

#[test]
fn the_request_types_are_covered() {
    let names: Vec<_> = samples::requests().iter().map(|s| s.type_name).collect();
    for expected in [
        "lfd_msgs/srv/RegisterClouds_Request",
        "lfd_msgs/srv/TransferTrajectory_Request",
        "lfd_msgs/srv/RecordDemo_Request",
        "lfd_msgs/srv/FindNearestDemo_Request",
        "lfd_msgs/srv/GetDemo_Request",
        "lfd_msgs/srv/ListDemos_Request",
        "lfd_msgs/srv/DeleteDemo_Request",
        "lfd_msgs/srv/GetRopeCloud_Request",
        "lfd_msgs/srv/PlanFollowTrajectory_Request",
        "lfd_msgs/action/ExecuteTask_Goal",
        "control_msgs/action/FollowJointTrajectory_Goal",
        "control_msgs/action/GripperCommand_Goal",
        "std_srvs/srv/Trigger_Request",
        "std_srvs/srv/Empty_Request",
        "std_srvs/srv/SetBool_Request",
    ] {
        assert!(names.contains(&expected), "no fuzz samples of {expected}");
    }
}

/// One representative (the richest, i.e. longest encoding) sample per type.
fn one_per_type() -> Vec<samples::Sample> {
    let mut best: Vec<samples::Sample> = Vec::new();
    for sample in samples::requests() {
        match best.iter_mut().find(|b| b.type_name == sample.type_name) {
            Some(b) if b.cdr.len() >= sample.cdr.len() => {}
            Some(b) => *b = sample,
            None => best.push(sample),
        }
    }
    best
}

#[test]
fn random_bytes_never_panic_or_overallocate() {
    for sample in one_per_type() {
        let result = runner().run(&random_input(), |bytes| check_decode(&sample, &bytes));
        if let Err(e) = result {
            panic!("{}: {e}", sample.type_name);
        }
    }
}

#[test]
fn mutated_encodings_never_panic_or_overallocate() {
    for sample in samples::requests() {
        let base = sample.cdr.clone();
        let strategy = prop::collection::vec(mutation(), 1..6);
        let result = runner().run(&strategy, |mutations| {
            let mut bytes = base.clone();
            for m in &mutations {
                apply(&mut bytes, m);
            }
            check_decode(&sample, &bytes)
        });
        if let Err(e) = result {
            panic!("{}: {e}", sample.type_name);
        }
    }
}

/// Every 4-aligned payload word of every valid encoding replaced by 4·10⁹ (and by u32::MAX, and
/// big-endian): no decode allocates more than the input can hold, and wherever a length prefix
/// sits (found by tracing the layout, see `samples::prefixes`) the decode is an error. A string
/// or byte block claiming more bytes than are left says "end of input"; a sequence claiming
/// 4·10⁹ elements decodes elements from the bytes that follow until one fails, by reaching the
/// end of the input or by reading bytes that are not a valid element (a string that is not
/// UTF-8).
#[test]
fn huge_length_prefixes_are_errors() {
    use cdr_encoding::Error as Cdr;
    use lfd_msgs::MsgError;
    use samples::prefixes::PrefixKind;

    let mut checked = 0usize;
    let mut prefixes_checked = 0usize;
    // Sequences: how many ended at the end of input, how many at a bad element.
    let (mut seq_eof, mut seq_bad_utf8) = (0usize, 0usize);
    for sample in samples::requests() {
        for offset in (4..sample.cdr.len().saturating_sub(3)).step_by(4) {
            let prefix = sample.prefixes.iter().find(|p| p.offset == offset);
            for (header, word) in [
                (CDR_LE, 4_000_000_000u32.to_le_bytes()),
                (CDR_LE, u32::MAX.to_le_bytes()),
                (CDR_BE, 4_000_000_000u32.to_be_bytes()),
            ] {
                let mut bytes = sample.cdr.clone();
                bytes[..4].copy_from_slice(&header);
                bytes[offset..offset + 4].copy_from_slice(&word);
                let (largest, result) = decode_measured(&sample, &bytes);
                let limit = allocation_limit(bytes.len());
                let what = format!(
                    "{} with 0x{:08x} at offset {offset}",
                    sample.type_name,
                    u32::from_le_bytes(word)
                );
                assert!(
                    largest <= limit,
                    "{what}: allocated {largest} bytes (limit {limit})"
                );
                checked += 1;
                let Some(prefix) = prefix else { continue };
                prefixes_checked += 1;
                match (prefix.kind, &result) {
                    (PrefixKind::Str | PrefixKind::Bytes, Err(MsgError::Decode(Cdr::Eof))) => {}
                    (PrefixKind::Seq, Err(MsgError::Decode(Cdr::Eof))) => seq_eof += 1,
                    (PrefixKind::Seq, Err(MsgError::Decode(Cdr::BadUTF8(_)))) => seq_bad_utf8 += 1,
                    (kind, other) => panic!("{what}, a {kind:?} length prefix: got {other:?}"),
                }
            }
        }
    }
    println!(
        "huge lengths: {checked} decodes checked, {prefixes_checked} at length prefixes; \
         sequences: {seq_eof} end of input, {seq_bad_utf8} bad UTF-8"
    );
    assert!(checked > 1000);
    // Every length prefix of every sample was hit, with each of the three words.
    let prefixes: usize = samples::requests().iter().map(|s| s.prefixes.len()).sum();
    assert_eq!(prefixes_checked, 3 * prefixes);
    assert!(prefixes > 200, "{prefixes}");
    // Most sequences run out of input; a bad element ending one first is the exception.
    assert!(seq_eof > 10 * seq_bad_utf8, "{seq_eof} vs {seq_bad_utf8}");
}

#[test]
fn valid_encodings_still_decode() {
    for sample in samples::requests() {
        if let Err(e) = (sample.check)(&sample.cdr) {
            panic!("{}: {e}", sample.type_name);
        }
    }
}
