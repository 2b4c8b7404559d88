//! Fuzzing the DRDM loader (`depthrelief::bake::format::from_bytes`) with mutations of a real
//! bake: truncations, byte flips, header fields overwritten with boundary and random values (with
//! and without a forged header checksum), payload edits with a forged payload checksum, appended
//! junk, chains of these, and random bytes.
//!
//! For every case:
//! - `from_bytes` does not panic;
//! - if it returns `Ok(set)`, then `to_bytes(&set)` is the input, byte for byte (the encoding is
//!   canonical, so the loader accepts nothing but a faithful file);
//! - a modified file whose checksums were not forged is refused (`Err`), with the error variant
//!   expected for single mutations (truncation → `Truncated`, junk → trailing bytes, a flipped
//!   payload byte → `Corrupt`, ...); the unmodified file loads as the very same set;
//! - the largest single allocation made during the call is at most `bytes.len()` plus a small
//!   constant, measured by a counting global allocator (per thread, only during the call); a
//!   refused file allocates no more than a few error strings, whatever sizes its header states.
//!
//! Cases: 100 000 with `--release`, 5 000 otherwise (`cfg!(debug_assertions)`); the environment
//! variables `FORMAT_FUZZ_CASES` and `FORMAT_FUZZ_SEED` override the count and the seed.

use depthrelief::bake::format::{self, offset, FormatError, HEADER_LEN, TRAILER_LEN};
use depthrelief::bake::{Bake, BitDepth, DepthMapSet, HeightField};
use proptest::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

// ---------------------------------------------------------------------------------------------
// A counting allocator: records, for the current thread and only while `TRACKING` is set, the
// largest single allocation (or reallocation target) and the sum of all of them.

struct Counting;

thread_local! {
    static TRACKING: Cell<bool> = const { Cell::new(false) };
    static PEAK: Cell<usize> = const { Cell::new(0) };
    static TOTAL: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    let _ = TRACKING.try_with(|t| {
        if t.get() {
            let _ = PEAK.try_with(|p| p.set(p.get().max(size)));
            let _ = TOTAL.try_with(|s| s.set(s.get().saturating_add(size)));
        }
    });
}

// SAFETY: every call forwards to `System` with the caller's arguments unchanged; the bookkeeping
// touches only const-initialised thread-local `Cell`s, which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: forwarded as is.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: forwarded as is.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded as is.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        // SAFETY: forwarded as is.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allowance for the small allocations of an error (the file name, a value, a message).
const SLACK: usize = 512;

struct Measured {
    result: Result<DepthMapSet, FormatError>,
    peak: usize,
    total: usize,
}

/// Runs `from_bytes` with allocation tracking; a panic fails with the case's description.
fn measured_from_bytes(bytes: &[u8], what: &dyn Fn() -> String) -> Measured {
    PEAK.with(|p| p.set(0));
    TOTAL.with(|t| t.set(0));
    TRACKING.with(|t| t.set(true));
    let r = std::panic::catch_unwind(|| format::from_bytes(bytes, "fuzz.drdm"));
    TRACKING.with(|t| t.set(false));
    let peak = PEAK.with(Cell::get);
    let total = TOTAL.with(Cell::get);
    match r {
        Ok(result) => Measured {
            result,
            peak,
            total,
        },
        Err(_) => panic!("from_bytes panicked on {}", what()),
    }
}

// ---------------------------------------------------------------------------------------------
// Inputs.

fn field() -> HeightField {
    HeightField::from_fn(16, 16, |u, v| {
        let t = std::f64::consts::TAU;
        (0.5 + 0.25 * (t * 2.0 * u).sin() * (t * 3.0 * v).cos() + 0.2 * (t * (u - v)).cos())
            .clamp(0.0, 1.0)
    })
}

fn bake(bits: BitDepth) -> DepthMapSet {
    Bake::new(0.1)
        .directions(4, 2)
        .oversample(16)
        .resolution(8)
        .bits(bits)
        .build(&field())
        .expect("bake")
}

/// xorshift64* (deterministic, no dependencies).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }
}

/// The fields of the header, and the payload checksum (offset from the end), `(offset, size)`.
const FIELDS: [(usize, usize); 18] = [
    (offset::MAGIC, 8),
    (offset::VERSION, 4),
    (offset::HEADER_LEN, 4),
    (offset::AZIMUTH, 4),
    (offset::POLAR, 4),
    (offset::RESOLUTION, 4),
    (offset::OVERSAMPLE, 4),
    (offset::BITS, 4),
    (offset::ADDRESSING, 4),
    (offset::DEPTH_SCALE, 4),
    (offset::HEIGHT_WIDTH, 4),
    (offset::HEIGHT_HEIGHT, 4),
    (offset::HEIGHT_HASH, 8),
    (offset::LAYER_ORDER, 4),
    (offset::PAYLOAD_LEN, 8),
    (offset::HEADER_CHECKSUM, 8),
    // Two stand-ins for the payload checksum, resolved against the file's length.
    (usize::MAX, 8),
    (usize::MAX, 8),
];

fn boundary_u32(rng: &mut Rng, orig: u32) -> u32 {
    const B: [u32; 34] = [
        0,
        1,
        2,
        3,
        4,
        7,
        8,
        12,
        15,
        16,
        17,
        31,
        32,
        64,
        255,
        256,
        4095,
        4096,
        4097,
        8192,
        8193,
        16384,
        16385,
        65535,
        65536,
        65537,
        1 << 30,
        1 << 31,
        u32::MAX - 1,
        u32::MAX,
        0x3dcc_cccd, // 0.1f32
        0x7fc0_0000, // NaN
        0x7f80_0000, // +inf
        0x8000_0000, // -0.0
    ];
    match rng.below(8) {
        0 => orig.wrapping_add(1),
        1 => orig.wrapping_sub(1),
        2 => orig.wrapping_mul(2),
        3 => orig ^ (1 << rng.below(32)),
        4 => rng.next() as u32,
        _ => B[rng.below(B.len())],
    }
}

fn boundary_u64(rng: &mut Rng, orig: u64) -> u64 {
    const B: [u64; 16] = [
        0,
        1,
        2,
        255,
        256,
        512,
        1024,
        2048,
        u32::MAX as u64,
        1 << 32,
        1 << 30,
        2 << 30,
        1 << 62,
        u64::MAX - 88,
        u64::MAX - 1,
        u64::MAX,
    ];
    match rng.below(7) {
        0 => orig.wrapping_add(1),
        1 => orig.wrapping_sub(1),
        2 => orig.wrapping_mul(2),
        3 => orig ^ (1 << rng.below(64)),
        4 => rng.next(),
        _ => B[rng.below(B.len())],
    }
}

fn reseal_header(b: &mut [u8]) {
    if b.len() >= HEADER_LEN {
        let s = format::checksum(&b[..offset::HEADER_CHECKSUM]);
        b[offset::HEADER_CHECKSUM..HEADER_LEN].copy_from_slice(&s.to_le_bytes());
    }
}

fn reseal_payload(b: &mut [u8]) {
    if b.len() >= HEADER_LEN + TRAILER_LEN {
        let end = b.len() - TRAILER_LEN;
        let s = format::checksum(&b[HEADER_LEN..end]);
        b[end..].copy_from_slice(&s.to_le_bytes());
    }
}

/// What a case must produce.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    /// Any error (or, if the mutation happens to leave the file as it was, the original).
    Refused,
    /// This error variant.
    Variant(&'static str),
    /// Checksums were forged: an `Ok` is allowed if it round-trips.
    MaybeValid,
}

fn variant(e: &FormatError) -> &'static str {
    match e {
        FormatError::Io { .. } => "Io",
        FormatError::BadMagic { .. } => "BadMagic",
        FormatError::UnsupportedVersion { .. } => "UnsupportedVersion",
        FormatError::Truncated { .. } => "Truncated",
        FormatError::Corrupt { .. } => "Corrupt",
        FormatError::InvalidField {
            field: "trailing bytes",
            ..
        } => "TrailingBytes",
        FormatError::InvalidField { .. } => "InvalidField",
        FormatError::Incompatible { .. } => "Incompatible",
    }
}

/// The error a single changed byte at `i` of an `n`-byte valid file must give.
fn flip_variant(i: usize) -> &'static str {
    match i {
        0..8 => "BadMagic",
        8..12 => "UnsupportedVersion",
        _ => "Corrupt",
    }
}

fn overwrite(b: &mut [u8], at: usize, size: usize, rng: &mut Rng) {
    if size == 4 {
        let orig = u32::from_le_bytes(b[at..at + 4].try_into().unwrap());
        let v = boundary_u32(rng, orig);
        b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    } else {
        let orig = u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
        let v = boundary_u64(rng, orig);
        b[at..at + 8].copy_from_slice(&v.to_le_bytes());
    }
}

/// One primitive mutation (no forged checksums) of `b`; returns the expected variant when the
/// mutation alone determines it.
fn mutate_once(b: &mut Vec<u8>, rng: &mut Rng) -> Option<&'static str> {
    match rng.below(6) {
        0 => {
            let n = rng.below(b.len());
            b.truncate(n);
            Some("Truncated")
        }
        1 => {
            if b.is_empty() {
                b.push(rng.next() as u8);
                return None;
            }
            // Half the flips land in the header.
            let i = if rng.chance(2) {
                rng.below(HEADER_LEN.min(b.len()))
            } else {
                rng.below(b.len())
            };
            b[i] ^= (rng.below(255) + 1) as u8;
            Some(flip_variant(i))
        }
        2 => {
            let k = rng.below(4) + 2;
            for _ in 0..k {
                let i = rng.below(b.len());
                if let Some(x) = b.get_mut(i) {
                    *x ^= (rng.below(255) + 1) as u8;
                }
            }
            None
        }
        3 => {
            let (at, size) = FIELDS[rng.below(FIELDS.len())];
            let at = if at == usize::MAX {
                b.len().saturating_sub(TRAILER_LEN)
            } else {
                at
            };
            if at + size > b.len() {
                return None;
            }
            overwrite(b, at, size, rng);
            Some(match at {
                0 => "BadMagic",
                offset::VERSION => "UnsupportedVersion",
                _ => "Corrupt",
            })
        }
        4 => {
            let k = rng.below(64) + 1;
            for _ in 0..k {
                b.push(rng.next() as u8);
            }
            Some("TrailingBytes")
        }
        _ => {
            // Replace the tail with junk.
            let n = rng.below(b.len());
            b.truncate(n);
            let k = rng.below(96);
            for _ in 0..k {
                b.push(rng.next() as u8);
            }
            None
        }
    }
}

/// Builds case `k`: the mutated bytes, what is expected, and a label.
fn make_case(base: &[u8], rng: &mut Rng) -> (Vec<u8>, Expect, &'static str) {
    let mut b = base.to_vec();
    match rng.below(16) {
        0 => (b, Expect::Refused, "unmodified"),
        1..=8 => {
            let e = mutate_once(&mut b, rng);
            let e = e.map_or(Expect::Refused, Expect::Variant);
            (b, e, "single")
        }
        9..=10 => {
            for _ in 0..rng.below(3) + 2 {
                mutate_once(&mut b, rng);
            }
            (b, Expect::Refused, "chain")
        }
        11..=13 => {
            // Overwrite 1-3 header fields and forge the header checksum.
            for _ in 0..rng.below(3) + 1 {
                // Any field but the magic, the version and the payload-checksum stand-ins.
                let (at, size) = FIELDS[2 + rng.below(14)];
                overwrite(&mut b, at, size, rng);
            }
            reseal_header(&mut b);
            (b, Expect::MaybeValid, "forged header")
        }
        14 => {
            // Edit payload bytes and forge the payload checksum: still a valid file.
            for _ in 0..rng.below(4) + 1 {
                let i = HEADER_LEN + rng.below(b.len() - HEADER_LEN - TRAILER_LEN);
                b[i] = rng.next() as u8;
            }
            reseal_payload(&mut b);
            (b, Expect::MaybeValid, "forged payload")
        }
        _ => {
            // Random bytes, usually behind the magic.
            let n = rng.below(200);
            let mut r: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            if rng.chance(4) {
                r.clear();
            }
            if !rng.chance(4) {
                let m = r.len().min(8);
                r[..m].copy_from_slice(&format::MAGIC[..m]);
                if r.len() >= 12 && rng.chance(2) {
                    r[8..12].copy_from_slice(&format::VERSION.to_le_bytes());
                }
                if r.len() >= HEADER_LEN && rng.chance(2) {
                    reseal_header(&mut r);
                }
            }
            (r, Expect::MaybeValid, "random")
        }
    }
}

fn cases() -> usize {
    std::env::var("FORMAT_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if cfg!(debug_assertions) {
            5_000
        } else {
            100_000
        })
}

fn seed() -> u64 {
    std::env::var("FORMAT_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x00d1_ce5e_ed5e_ed01)
        .max(1)
}

/// Checks one input; returns the error variant, `None` if it was accepted.
fn check(
    bytes: &[u8],
    base: &[u8],
    base_set: &DepthMapSet,
    expect: Expect,
    what: &dyn Fn() -> String,
) -> Option<&'static str> {
    let m = measured_from_bytes(bytes, what);
    let len = bytes.len();
    assert!(
        m.peak <= len + SLACK,
        "{}: peak single allocation {} for a {len}-byte input",
        what(),
        m.peak
    );
    match &m.result {
        Ok(set) => {
            assert!(
                m.peak <= len.saturating_sub(HEADER_LEN + TRAILER_LEN),
                "{}: accepted, but allocated {} (payload is {})",
                what(),
                m.peak,
                len.saturating_sub(HEADER_LEN + TRAILER_LEN)
            );
            assert_eq!(
                format::to_bytes(set),
                bytes,
                "{}: accepted a file that is not the encoding of what it returned",
                what()
            );
        }
        Err(e) => {
            assert!(
                m.total <= 4 * SLACK,
                "{}: refused ({e}) after allocating {} bytes in all",
                what(),
                m.total
            );
        }
    }
    if bytes == base {
        match &m.result {
            Ok(set) => assert_eq!(set, base_set, "{}", what()),
            Err(e) => panic!("{}: the unmodified file was refused: {e}", what()),
        }
        return None;
    }
    match (expect, &m.result) {
        (Expect::MaybeValid, _) => {}
        (_, Ok(_)) => panic!("{}: a modified file was accepted", what()),
        (Expect::Variant(v), Err(e)) => {
            assert_eq!(variant(e), v, "{}: {e}", what());
        }
        (Expect::Refused, Err(_)) => {}
    }
    m.result.as_ref().err().map(variant)
}

#[test]
fn allocator_counts() {
    let m = measured_from_bytes(&format::to_bytes(&bake(BitDepth::Sixteen)), &|| {
        "the valid 16-bit file".to_owned()
    });
    let set = m.result.expect("valid");
    // One buffer of exactly the payload, nothing else.
    assert_eq!(m.peak, set.byte_size());
    assert_eq!(m.total, set.byte_size());
}

#[test]
fn mutated_files_are_refused_without_panic_or_overallocation() {
    let n = cases();
    let bases: Vec<(DepthMapSet, Vec<u8>)> = [BitDepth::Eight, BitDepth::Sixteen]
        .into_iter()
        .map(|b| {
            let s = bake(b);
            let bytes = format::to_bytes(&s);
            (s, bytes)
        })
        .collect();
    for (s, b) in &bases {
        assert_eq!(&format::from_bytes(b, "base").expect("base loads"), s);
    }
    let seed = seed();
    let mut rng = Rng(seed);
    let start = std::time::Instant::now();
    let (mut unmodified, mut refused, mut accepted_forged) = (0usize, 0usize, 0usize);
    let mut by_label = std::collections::BTreeMap::<&str, usize>::new();
    let mut by_error = std::collections::BTreeMap::<&str, usize>::new();
    for k in 0..n {
        let (set, base) = &bases[rng.below(2)];
        let (bytes, expect, label) = make_case(base, &mut rng);
        *by_label.entry(label).or_default() += 1;
        let what = || format!("case {k} ({label}, seed {seed}, {} bytes)", bytes.len());
        let refusal = check(&bytes, base, set, expect, &what);
        if bytes == *base {
            unmodified += 1;
        } else if let Some(v) = refusal {
            refused += 1;
            *by_error.entry(v).or_default() += 1;
        } else {
            accepted_forged += 1;
        }
    }
    let dt = start.elapsed();
    println!(
        "format_fuzz: {n} cases in {:.3} s ({:.2} us/case), seed {seed}: {refused} refused, \
         {unmodified} unmodified (loaded identical), {accepted_forged} forged-checksum files \
         accepted and round-tripped; cases {by_label:?}; errors {by_error:?}",
        dt.as_secs_f64(),
        dt.as_secs_f64() * 1e6 / n as f64
    );
    assert!(n < 1000 || (unmodified > 0 && refused > n / 2));
}

#[test]
fn stated_sizes_far_beyond_the_file_allocate_nothing() {
    let base = format::to_bytes(&bake(BitDepth::Sixteen));
    // A consistent header for 64 layers of 4096^2 16-bit codes (2 GiB, the cap) on a short file.
    let mut b = base[..HEADER_LEN].to_vec();
    let put32 =
        |b: &mut Vec<u8>, at: usize, v: u32| b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    put32(&mut b, offset::AZIMUTH, 64);
    put32(&mut b, offset::POLAR, 1);
    put32(&mut b, offset::RESOLUTION, 4096);
    put32(&mut b, offset::OVERSAMPLE, 4096);
    b[offset::PAYLOAD_LEN..offset::PAYLOAD_LEN + 8].copy_from_slice(&(2u64 << 30).to_le_bytes());
    reseal_header(&mut b);
    b.extend_from_slice(&[0; 1000]);
    let m = measured_from_bytes(&b, &|| "2 GiB header".to_owned());
    match m.result {
        Err(FormatError::Truncated { expected, got, .. }) => {
            assert_eq!(expected, (2u64 << 30) + (HEADER_LEN + TRAILER_LEN) as u64);
            assert_eq!(got, b.len() as u64);
        }
        other => panic!("{other:?}"),
    }
    assert!(m.total <= SLACK, "allocated {}", m.total);
    // Above the cap (and overflowing u64 arithmetic on the way): refused as a field.
    put32(&mut b, offset::AZIMUTH, 65536);
    put32(&mut b, offset::OVERSAMPLE, 8192);
    b[offset::PAYLOAD_LEN..offset::PAYLOAD_LEN + 8].copy_from_slice(&u64::MAX.to_le_bytes());
    reseal_header(&mut b);
    let m = measured_from_bytes(&b, &|| "2^40 texels".to_owned());
    assert!(
        matches!(m.result, Err(FormatError::InvalidField { .. })),
        "{:?}",
        m.result
    );
    assert!(m.total <= SLACK, "allocated {}", m.total);
}

#[test]
fn every_truncation_and_every_single_byte_change_is_refused() {
    for bits in [BitDepth::Eight, BitDepth::Sixteen] {
        let set = bake(bits);
        let base = format::to_bytes(&set);
        for n in 0..base.len() {
            let what = || format!("{}-bit cut at {n}", bits.bits());
            check(&base[..n], &base, &set, Expect::Variant("Truncated"), &what);
        }
        for i in 0..base.len() {
            for x in [0x01u8, 0x80, 0xff] {
                let mut b = base.clone();
                b[i] ^= x;
                let what = || format!("{}-bit byte {i} ^ {x:#x}", bits.bits());
                check(&b, &base, &set, Expect::Variant(flip_variant(i)), &what);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: if cfg!(debug_assertions) { 256 } else { 2048 },
        // No regression files beside the test.
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Arbitrary bytes, with or without the magic and version in front.
    #[test]
    fn arbitrary_bytes_never_panic(mut bytes in proptest::collection::vec(any::<u8>(), 0..400), prefix in 0usize..3) {
        if prefix > 0 {
            let m = bytes.len().min(8);
            bytes[..m].copy_from_slice(&format::MAGIC[..m]);
            if prefix > 1 && bytes.len() >= 12 {
                bytes[8..12].copy_from_slice(&format::VERSION.to_le_bytes());
                reseal_header(&mut bytes);
            }
        }
        let set = bake_cached();
        let base = format::to_bytes(set);
        check(&bytes, &base, set, Expect::MaybeValid, &|| format!("proptest input of {} bytes", bytes.len()));
    }

    /// A valid file with arbitrary bytes changed: refused unless unchanged.
    #[test]
    fn arbitrary_edits_are_refused(edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)) {
        let set = bake_cached();
        let base = format::to_bytes(set);
        let mut b = base.clone();
        for (i, x) in &edits {
            let at = i.index(b.len());
            b[at] = *x;
        }
        check(&b, &base, set, Expect::Refused, &|| format!("edits {edits:?}"));
    }
}

fn bake_cached() -> &'static DepthMapSet {
    static SET: std::sync::OnceLock<DepthMapSet> = std::sync::OnceLock::new();
    SET.get_or_init(|| bake(BitDepth::Sixteen))
}
