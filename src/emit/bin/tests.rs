//! The ctrl.bin format's unit tests: round trips, every version, tampering, limits.

use super::crc::*;
use super::read::*;
use super::write::*;
use super::*;
use crate::closed_loop::controller::UNREACHABLE;

fn names(prefix: &str, k: usize) -> Vec<String> {
    (0..k).map(|i| format!("{prefix}{i}")).collect()
}

/// 1-D, 2 modes, no dwell, safety, adversarial.
fn plain() -> Controller {
    Controller {
        spec_hash: 0x0123_4567_89ab_cdef,
        system: "boost".into(),
        state_names: vec!["x".into()],
        mode_names: vec!["on".into(), "off".into()],
        spacing: 0.25,
        eta: 0.125,
        epsilon: 0.5,
        tau_s: 0.1,
        lo: vec![-2],
        shape: vec![5],
        dwell_steps: None,
        semantics: Semantics::Adversarial,
        problem: Problem::Safety,
        allowed: ModeSets::from_sets(vec![0b01, 0b11, 0b10, 0b00, 0b11], 2),
        steps: None,
        cells: None,
    }
}

/// 2-D, 3 modes, dwell N = 3, reach-avoid with steps, choice; non-ASCII names.
fn dwell() -> Controller {
    let shape = vec![2u64, 3];
    let states = 6 * 3 * 3;
    Controller {
        spec_hash: 42,
        system: "Schaltsystem ü".into(),
        state_names: vec!["i_l".into(), "v".into()],
        mode_names: vec!["α".into(), "β".into(), "γ".into()],
        spacing: std::f64::consts::SQRT_2 / 4000.0,
        eta: 1.0 / 4000.0,
        epsilon: 0.026,
        tau_s: 0.5,
        lo: vec![3, -7],
        shape,
        dwell_steps: Some(3),
        semantics: Semantics::Choice,
        problem: Problem::ReachAvoid,
        allowed: ModeSets::from_sets((0..states).map(|s| (s % 8) as u8).collect(), 3),
        steps: Some(
            (0..states as u32)
                .map(|s| if s % 8 == 0 { UNREACHABLE } else { s })
                .collect(),
        ),
        cells: None,
    }
}

/// 1-D, 2 modes, dwell N = 2 (the shape of the dwell example), reach-avoid with steps.
fn dwell_two() -> Controller {
    let states = 7 * 2 * 2; // 28 states · 2 bits = 7 bytes, no padding
    Controller {
        spec_hash: 7,
        system: "two_modes".into(),
        state_names: vec!["x".into()],
        mode_names: vec!["up".into(), "down".into()],
        spacing: 0.5,
        eta: 0.25,
        epsilon: 0.1,
        tau_s: 0.2,
        lo: vec![-3],
        shape: vec![7],
        dwell_steps: Some(2),
        semantics: Semantics::Adversarial,
        problem: Problem::ReachAvoid,
        allowed: ModeSets::from_sets((0..states).map(|s| ((s * 5 + 1) % 4) as u8).collect(), 2),
        steps: Some((0..states as u32).map(|s| s / 3).collect()),
        cells: None,
    }
}

/// 2-D, 9 modes (mask_bytes = 2), no dwell.
fn nine() -> Controller {
    let states = 2 * 3;
    let mut allowed = vec![0u8; states * 2];
    allowed[0] = 0xff;
    allowed[1] = 0x01;
    allowed[5] = 0x01; // state 2: only mode 8
    allowed[10] = 0x80;
    Controller {
        spec_hash: u64::MAX,
        system: String::new(),
        state_names: names("x", 2),
        mode_names: names("mode", 9),
        spacing: 1.0,
        eta: 1.0,
        epsilon: 2.0,
        tau_s: 1.0,
        lo: vec![0, 0],
        shape: vec![2, 3],
        dwell_steps: None,
        semantics: Semantics::Adversarial,
        problem: Problem::Safety,
        allowed: ModeSets::from_sets(allowed, 9),
        steps: None,
        cells: None,
    }
}

/// The reach-and-stay and recurrence variants of `dwell` (version 2 files).
fn objectives() -> Vec<Controller> {
    [Problem::ReachStay, Problem::Recurrence]
        .into_iter()
        .map(|problem| Controller { problem, ..dwell() })
        .collect()
}

fn all() -> Vec<Controller> {
    let mut v = vec![plain(), dwell(), dwell_two(), nine()];
    v.extend(objectives());
    v
}

use crate::closed_loop::modeset::tests::reference_pack;

/// Rewrites the payload length and the CRC after an edit, so that decoding gets past the
/// checksum and the structural checks are what fire.
fn reseal(buf: &mut Vec<u8>) {
    buf.truncate(buf.len() - TRAILER);
    let payload = (buf.len() - HEADER) as u64;
    buf[12..20].copy_from_slice(&payload.to_le_bytes());
    let crc = crc32(buf);
    buf.extend_from_slice(&crc.to_le_bytes());
}

/// File offsets of the fields after the names, for edits.
struct Offsets {
    n: usize,
    m: usize,
    dwell: usize,
    semantics: usize,
    spacing: usize,
    lo: usize,
    shape: usize,
    state_names: usize,
    states: usize,
    bits: usize,
    allowed: usize,
    /// One past the last byte of `allowed`.
    allowed_end: usize,
    end: usize,
}

fn offsets(c: &Controller) -> Offsets {
    let n = HEADER + 8 + 4 + c.system.len();
    let lo = n + 12 + 3 + 32;
    let shape = lo + 8 * c.dimension();
    let state_names = shape + 8 * c.dimension();
    let strings: usize = c
        .state_names
        .iter()
        .chain(&c.mode_names)
        .map(|s| 4 + s.len())
        .sum();
    let states = state_names + strings;
    let allowed = states + 12;
    let allowed_end = allowed + (c.states() * c.modes()).div_ceil(8);
    let end = allowed_end + c.steps.as_ref().map_or(0, |s| steps_len(c, s.len()));
    Offsets {
        n,
        m: n + 4,
        dwell: n + 8,
        semantics: n + 12,
        spacing: n + 15,
        lo,
        shape,
        state_names,
        states,
        bits: states + 8,
        allowed,
        allowed_end,
        end,
    }
}

fn patch(buf: &mut Vec<u8>, at: usize, bytes: &[u8]) {
    buf[at..at + bytes.len()].copy_from_slice(bytes);
    reseal(buf);
}

/// Encodes `c`, applies `edit`, reseals, decodes.
fn edited(
    c: &Controller,
    edit: impl FnOnce(&mut Vec<u8>, &Offsets),
) -> Result<Controller, FormatError> {
    let mut buf = encode(c);
    edit(&mut buf, &offsets(c));
    reseal(&mut buf);
    decode(&buf)
}

#[test]
fn crc32_check_value() {
    assert_eq!(crc32(b""), 0);
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    // Slicing-by-8 equals the byte-wise definition at every length and alignment.
    let data: Vec<u8> = (0..100u32).map(|i| (i * 37 + 11) as u8).collect();
    for len in 0..data.len() {
        let mut c = !0u32;
        for &b in &data[..len] {
            c = CRC_TABLE[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
        }
        assert_eq!(crc32(&data[..len]), !c, "len {len}");
    }
    assert_eq!(
        crc32(b"The quick brown fox jumps over the lazy dog"),
        0x414F_A339
    );
}

#[test]
fn layout_of_header_and_offsets() {
    for c in all() {
        let buf = encode(&c);
        let o = offsets(&c);
        assert_eq!(&buf[..8], b"SWCCTRL\0");
        assert_eq!(le_u32(&buf[8..12]), version_for(c.problem));
        assert_eq!(le_u64(&buf[12..20]), (buf.len() - MIN_LEN) as u64);
        assert_eq!(o.end + TRAILER, buf.len());
        assert_eq!(le_u64(&buf[20..28]), c.spec_hash);
        assert_eq!(le_u32(&buf[o.n..]) as usize, c.dimension());
        assert_eq!(le_u32(&buf[o.m..]) as usize, c.modes());
        assert_eq!(le_u64(&buf[o.states..]) as usize, c.states());
        assert_eq!(le_u32(&buf[o.bits..]) as usize, c.modes());
        assert_eq!(
            &buf[o.allowed..o.allowed_end],
            &reference_pack(&c.allowed.to_sets(), c.modes())[..]
        );
        assert_eq!(le_u32(&buf[buf.len() - 4..]), crc32(&buf[..buf.len() - 4]));
    }
    assert_eq!(nine().mask_bytes(), 2);
}

#[test]
fn allowed_is_bit_packed() {
    // plain: 5 states × 2 modes = 10 bits. States 0 … 3 fill byte 0 (two bits each, state 0
    // lowest), state 4 takes the low two bits of byte 1; its six high bits are padding.
    let c = plain();
    let buf = encode(&c);
    let o = offsets(&c);
    assert_eq!(&buf[o.allowed..o.allowed_end], &[0b00_10_11_01_u8, 0b11]);
    assert_eq!(o.allowed_end - o.allowed, 2);
    // nine: 6 states × 9 bits = 54 bits in 7 bytes. State 0 = modes 0 … 8 (bits 0 … 8);
    // state 2 = mode 8 only (bit 26); state 5 = mode 7 (bit 52).
    let c = nine();
    let buf = encode(&c);
    let o = offsets(&c);
    assert_eq!(
        &buf[o.allowed..o.allowed_end],
        &[0xff, 0x01, 0x00, 0b100, 0x00, 0x00, 0b1_0000]
    );
    // dwell: 54 states × 3 bits = 162 bits in 21 bytes.
    let c = dwell();
    assert_eq!(offsets(&c).allowed_end - offsets(&c).allowed, 21);
}

#[test]
fn round_trip() {
    for c in all() {
        let buf = encode(&c);
        assert_eq!(decode(&buf), Ok(c.clone()));
        assert_eq!(
            encode(&decode(&buf).unwrap()),
            buf,
            "encoding is deterministic"
        );
    }
}

#[test]
fn write_read_round_trip() {
    let dir = std::env::temp_dir().join(format!("swc-emit-bin-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ctrl.bin");
    for c in all() {
        write(&c, &path).unwrap(); // the second and third overwrite
        assert_eq!(read(&path).unwrap(), c);
    }
    let left: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("ctrl.bin")],
        "no temporary file left behind"
    );

    // Writing into a missing directory fails and leaves nothing.
    let missing = dir.join("missing").join("ctrl.bin");
    assert!(write(&plain(), &missing).is_err());
    assert!(!dir.join("missing").exists());

    assert!(matches!(
        read(&dir.join("absent.bin")),
        Err(ReadError::Io(_))
    ));
    fs::write(dir.join("junk.bin"), b"hello, world, not a controller").unwrap();
    assert!(matches!(
        read(&dir.join("junk.bin")),
        Err(ReadError::Format(FormatError::BadMagic))
    ));
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_truncation_is_rejected() {
    for c in all() {
        let buf = encode(&c);
        for len in 0..buf.len() {
            let e = decode(&buf[..len]).unwrap_err();
            if len < MIN_LEN {
                assert_eq!(e, FormatError::TooShort { len }, "len {len}");
            } else {
                assert!(
                    matches!(
                        e,
                        FormatError::LengthMismatch {
                            field: "payload length",
                            ..
                        }
                    ),
                    "len {len}: {e:?}"
                );
            }
        }
    }
}

#[test]
fn every_flipped_byte_is_rejected() {
    for c in all() {
        let buf = encode(&c);
        for i in 0..buf.len() {
            let mut bad = buf.clone();
            bad[i] ^= 0x01;
            let e = decode(&bad).unwrap_err();
            match i {
                0..8 => assert_eq!(e, FormatError::BadMagic),
                // A flip that lands on another version this build reads (2 ↔ 3) is caught
                // by the checksum, which covers the version too.
                8..12 => assert!(matches!(
                    e,
                    FormatError::UnsupportedVersion { .. } | FormatError::ChecksumMismatch { .. }
                )),
                12..20 => assert!(matches!(
                    e,
                    FormatError::LengthMismatch {
                        field: "payload length",
                        ..
                    }
                )),
                _ => assert!(
                    matches!(e, FormatError::ChecksumMismatch { .. }),
                    "byte {i}: {e:?}"
                ),
            }
        }
    }
}

#[test]
fn wrong_magic() {
    let mut buf = encode(&plain());
    buf[..8].copy_from_slice(b"SWCCTRL1");
    reseal(&mut buf);
    assert_eq!(decode(&buf), Err(FormatError::BadMagic));
    assert_eq!(decode(b"PK\x03\x04"), Err(FormatError::TooShort { len: 4 }));
    assert_eq!(decode(&[0u8; 100]), Err(FormatError::BadMagic));
}

#[test]
fn wrong_version() {
    for v in [0u32, 4, u32::MAX] {
        let mut buf = encode(&dwell());
        patch(&mut buf, 8, &v.to_le_bytes());
        assert_eq!(
            decode(&buf),
            Err(FormatError::UnsupportedVersion { found: v })
        );
    }
}

#[test]
fn versions_and_objectives() {
    // Safety and reach-avoid stay version 1; the new objectives are version 2.
    assert_eq!(le_u32(&encode(&plain())[8..12]), 1);
    assert_eq!(le_u32(&encode(&dwell())[8..12]), 1);
    for c in objectives() {
        let buf = encode(&c);
        assert_eq!(le_u32(&buf[8..12]), 2);
        assert_eq!(decode(&buf), Ok(c.clone()));
        // Version 1 has no such problem.
        let mut v1 = buf.clone();
        patch(&mut v1, 8, &1u32.to_le_bytes());
        assert_eq!(decode(&v1), Err(FormatError::Invalid { field: "problem" }));
        // And these problems carry steps.
        let mut none = c.clone();
        none.steps = None;
        assert_eq!(
            decode(&encode(&none)),
            Err(FormatError::Invalid { field: "has_steps" })
        );
    }
    // Version 2 holds only its own problems.
    let mut v2 = encode(&dwell());
    patch(&mut v2, 8, &2u32.to_le_bytes());
    assert_eq!(decode(&v2), Err(FormatError::Invalid { field: "problem" }));
    // Version 2 stores steps in the narrowest width that keeps all ones for "losing".
    for (max, width) in [
        (0u32, 1usize),
        (254, 1),
        (255, 2),
        (65534, 2),
        (65535, 4),
        (u32::MAX - 1, 4),
    ] {
        let mut c = objectives()[0].clone();
        let st = c.steps.as_mut().unwrap();
        st[1] = max;
        for k in st.iter_mut().skip(2) {
            if *k != UNREACHABLE {
                *k = 0;
            }
        }
        let buf = encode(&c);
        let o = offsets(&c);
        assert_eq!(buf[o.allowed_end] as usize, width, "max {max}");
        assert_eq!(o.end - o.allowed_end, 1 + width * c.states());
        assert_eq!(decode(&buf), Ok(c.clone()), "max {max}");
        let mut bad = buf.clone();
        patch(&mut bad, o.allowed_end, &[3]);
        assert_eq!(
            decode(&bad),
            Err(FormatError::Invalid {
                field: "steps_width"
            })
        );
    }
}

#[test]
fn declared_payload_length_must_match() {
    let buf = encode(&plain());
    let actual = (buf.len() - MIN_LEN) as u64;
    for declared in [0, actual - 1, actual + 1, u64::MAX] {
        let mut bad = buf.clone();
        bad[12..20].copy_from_slice(&declared.to_le_bytes());
        let l = bad.len();
        let crc = crc32(&bad[..l - 4]);
        bad[l - 4..].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(
            decode(&bad),
            Err(FormatError::LengthMismatch {
                field: "payload length",
                expected: actual,
                found: declared
            })
        );
    }
    // Bytes after the checksum.
    let mut long = buf.clone();
    long.push(0);
    assert!(matches!(
        decode(&long),
        Err(FormatError::LengthMismatch {
            field: "payload length",
            ..
        })
    ));
}

#[test]
fn huge_string_length_is_truncated_not_allocated() {
    let e = edited(&plain(), |b, _| {
        b[28..32].copy_from_slice(&u32::MAX.to_le_bytes())
    });
    assert!(
        matches!(
            e,
            Err(FormatError::Truncated {
                field: "system",
                need: 0xFFFF_FFFF,
                ..
            })
        ),
        "{e:?}"
    );
    let e = edited(&dwell(), |b, o| {
        b[o.state_names..o.state_names + 4].copy_from_slice(&u32::MAX.to_le_bytes())
    });
    assert!(
        matches!(
            e,
            Err(FormatError::Truncated {
                field: "state name",
                ..
            })
        ),
        "{e:?}"
    );
}

#[test]
fn huge_counts_are_rejected_before_allocating() {
    // n and m near 2³²: the name lists cannot fit.
    let e = edited(&plain(), |b, o| {
        b[o.n..o.n + 4].copy_from_slice(&u32::MAX.to_le_bytes())
    });
    assert!(
        matches!(e, Err(FormatError::Truncated { field: "lo", .. })),
        "{e:?}"
    );
    let e = edited(&plain(), |b, o| {
        b[o.m..o.m + 4].copy_from_slice(&u32::MAX.to_le_bytes())
    });
    assert!(
        matches!(
            e,
            Err(FormatError::Truncated {
                field: "mode names",
                ..
            })
        ),
        "{e:?}"
    );
    // A stored states count that disagrees with the shape.
    let e = edited(&plain(), |b, o| {
        b[o.states..o.states + 8].copy_from_slice(&u64::MAX.to_le_bytes())
    });
    assert_eq!(
        e,
        Err(FormatError::LengthMismatch {
            field: "states",
            expected: 5,
            found: u64::MAX
        })
    );
    // A consistent but huge lattice: 2⁴⁰ states whose masks are not in the file.
    let e = edited(&plain(), |b, o| {
        b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
        b[o.states..o.states + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
    });
    assert!(
        matches!(e, Err(FormatError::Truncated { field: "allowed", need, .. }) if need == 1 << 38),
        "{e:?}"
    );
    // The same for 9 modes (3·2³⁹ states × 9 bits) and for 3 modes with dwell N = 3
    // (9·2⁴⁰ states × 3 bits): not a multiple of one byte per state.
    let e = edited(&nine(), |b, o| {
        b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 39).to_le_bytes());
        b[o.states..o.states + 8].copy_from_slice(&(3u64 << 39).to_le_bytes());
    });
    assert!(
        matches!(e, Err(FormatError::Truncated { field: "allowed", need, .. }) if need == 27 << 36),
        "{e:?}"
    );
    let e = edited(&dwell(), |b, o| {
        b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
        b[o.shape + 8..o.shape + 16].copy_from_slice(&1u64.to_le_bytes());
        b[o.states..o.states + 8].copy_from_slice(&(9u64 << 40).to_le_bytes());
    });
    assert!(
        matches!(e, Err(FormatError::Truncated { field: "allowed", need, .. }) if need == 27 << 37),
        "{e:?}"
    );
    // states fits in 64 bits but states × m does not.
    let e = edited(&plain(), |b, o| {
        b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 63).to_le_bytes());
        b[o.states..o.states + 8].copy_from_slice(&(1u64 << 63).to_le_bytes());
    });
    assert_eq!(e, Err(FormatError::Invalid { field: "states" }));
    // Shape product overflow.
    let e = edited(&nine(), |b, o| {
        b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 33).to_le_bytes());
        b[o.shape + 8..o.shape + 16].copy_from_slice(&(1u64 << 33).to_le_bytes());
    });
    assert_eq!(e, Err(FormatError::Invalid { field: "shape" }));
    // points × m × N overflow.
    let e = edited(&dwell(), |b, o| {
        b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 62).to_le_bytes());
        b[o.shape + 8..o.shape + 16].copy_from_slice(&1u64.to_le_bytes());
    });
    assert_eq!(e, Err(FormatError::Invalid { field: "states" }));
}

#[test]
fn trailing_bytes_in_payload() {
    for c in all() {
        let e = edited(&c, |b, o| {
            b.splice(o.end..o.end, [7, 7, 7]);
        });
        assert_eq!(e, Err(FormatError::TrailingBytes { count: 3 }));
    }
}

#[test]
fn invalid_values() {
    let inv = |field| Err(FormatError::Invalid { field });
    let p = plain();
    assert_eq!(edited(&p, |b, o| b[o.n..o.n + 4].fill(0)), inv("n"));
    assert_eq!(edited(&p, |b, o| b[o.m..o.m + 4].fill(0)), inv("m"));
    assert_eq!(edited(&p, |b, o| b[o.semantics] = 2), inv("semantics"));
    assert_eq!(edited(&p, |b, o| b[o.semantics + 1] = 9), inv("problem"));
    assert_eq!(edited(&p, |b, o| b[o.semantics + 2] = 2), inv("has_steps"));
    for (k, field) in ["spacing", "eta", "epsilon", "tau_s"]
        .into_iter()
        .enumerate()
    {
        for v in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
            let e = edited(&p, |b, o| {
                let at = o.spacing + 8 * k;
                b[at..at + 8].copy_from_slice(&v.to_le_bytes())
            });
            assert_eq!(e, inv(field), "{field} = {v}");
        }
    }
    assert_eq!(
        edited(&p, |b, o| b[o.shape..o.shape + 8].fill(0)),
        inv("shape")
    );
    assert_eq!(
        edited(&p, |b, o| b[o.lo..o.lo + 8]
            .copy_from_slice(&i64::MAX.to_le_bytes())),
        inv("lo")
    );
    // Non-UTF-8 text.
    assert_eq!(edited(&p, |b, _| b[32] = 0xff), inv("system"));
    assert_eq!(
        edited(&p, |b, o| b[o.state_names + 4] = 0xc3),
        inv("state name")
    );
    // A padding bit after the last state's modes (plain: 10 bits, so bits 2 … 7 of the
    // last byte; nine: 54 bits, bits 6 and 7).
    assert_eq!(
        edited(&p, |b, o| b[o.allowed_end - 1] |= 0b100),
        inv("allowed")
    );
    assert_eq!(
        edited(&nine(), |b, o| b[o.allowed_end - 1] |= 0b0100_0000),
        inv("allowed")
    );
    // A bits value other than m (the old mask_bytes, 8·mask_bytes, 0, huge).
    for (c, m) in [(nine(), 9u64), (plain(), 2), (dwell(), 3)] {
        for found in [0u32, 1, 2, 8, 16, m as u32 + 1, u32::MAX] {
            if found as u64 == m {
                continue;
            }
            assert_eq!(
                edited(&c, |b, o| b[o.bits..o.bits + 4]
                    .copy_from_slice(&found.to_le_bytes())),
                Err(FormatError::LengthMismatch {
                    field: "bits",
                    expected: m,
                    found: found as u64
                })
            );
        }
    }
}

#[test]
fn every_padding_bit_is_rejected() {
    for c in all() {
        let o = offsets(&c);
        let used = c.states() * c.modes() % 8;
        if used == 0 {
            continue; // dwell_two: 56 bits, no padding
        }
        for bit in used..8 {
            assert_eq!(
                edited(&c, |b, o| b[o.allowed_end - 1] |= 1 << bit),
                Err(FormatError::Invalid { field: "allowed" }),
                "bit {bit}"
            );
        }
        // The last used bit is data, not padding: setting it changes the controller.
        let mut buf = encode(&c);
        buf[o.allowed_end - 1] ^= 1 << (used - 1);
        reseal(&mut buf);
        let d = decode(&buf).unwrap();
        let s = c.states() - 1;
        let p = c.modes() - 1;
        assert_ne!(d.is_allowed(s, p), c.is_allowed(s, p));
    }
}

/// xorshift64*: deterministic pseudo-random bytes for the packing tests.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
}

/// `states` allowed sets of m modes: random (density about `percent` %), or all full.
fn random_allowed(rng: &mut Rng, states: usize, m: usize, percent: u64) -> Vec<u8> {
    let mask_bytes = m.div_ceil(8);
    let mut allowed = vec![0u8; states * mask_bytes];
    for s in 0..states {
        for p in 0..m {
            if rng.next() % 100 < percent {
                allowed[s * mask_bytes + p / 8] |= 1 << (p % 8);
            }
        }
    }
    allowed
}

/// 1-D, `states` lattice points, m modes, no dwell.
fn lattice(states: usize, m: usize, allowed: Vec<u8>) -> Controller {
    Controller {
        spec_hash: (states * 31 + m) as u64,
        system: "random".into(),
        state_names: vec!["x".into()],
        mode_names: names("p", m),
        spacing: 1.0,
        eta: 0.5,
        epsilon: 0.25,
        tau_s: 0.1,
        lo: vec![0],
        shape: vec![states as u64],
        dwell_steps: None,
        semantics: Semantics::Choice,
        problem: Problem::Safety,
        allowed: ModeSets::from_sets(allowed, m),
        steps: None,
        cells: None,
    }
}

#[test]
fn random_masks_round_trip() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let counts = [
        1usize, 2, 3, 5, 7, 8, 9, 15, 16, 17, 31, 63, 64, 65, 100, 257, 1000,
    ];
    for m in 1..=10 {
        for &states in &counts {
            for percent in [0, 10, 50, 90, 100] {
                let sets = random_allowed(&mut rng, states, m, percent);
                let c = lattice(states, m, sets.clone());
                let buf = encode(&c);
                let o = offsets(&c);
                let reference = reference_pack(&sets, m);
                assert_eq!(reference.len(), (states * m).div_ceil(8));
                assert_eq!(
                    &buf[o.allowed..o.allowed_end],
                    &reference[..],
                    "m {m}, {states} states"
                );
                assert_eq!(o.end + TRAILER, buf.len());
                assert_eq!(decode(&buf), Ok(c.clone()), "m {m}, {states} states");
                assert_eq!(decode(&buf).unwrap().allowed.to_sets(), sets);
                // Any set padding bit is rejected.
                let used = states * m % 8;
                if used != 0 {
                    let mut bad = buf.clone();
                    bad[o.allowed_end - 1] |= 0x80;
                    reseal(&mut bad);
                    assert_eq!(decode(&bad), Err(FormatError::Invalid { field: "allowed" }));
                }
            }
        }
    }
    // With dwell time and steps: states = points · m · N.
    for m in 1..=10 {
        for (points, n) in [(1u64, 1u32), (3, 2), (5, 3), (7, 1)] {
            let states = points as usize * m * n as usize;
            let mut c = lattice(states, m, random_allowed(&mut rng, states, m, 50));
            c.shape = vec![points];
            c.dwell_steps = Some(n);
            c.problem = Problem::ReachAvoid;
            c.steps = Some((0..states as u32).map(|s| s ^ 0x55).collect());
            let buf = encode(&c);
            assert_eq!(decode(&buf), Ok(c.clone()), "m {m}, {points} × {n}");
            assert_eq!(
                buf.len(),
                offsets(&c).end + TRAILER,
                "m {m}, {points} × {n}"
            );
        }
    }
    // The generic paths for wider sets, byte-aligned or not.
    for m in [15usize, 16, 17, 24, 31] {
        for &states in &counts {
            let sets = random_allowed(&mut rng, states, m, 50);
            let c = lattice(states, m, sets.clone());
            let buf = encode(&c);
            assert_eq!(decode(&buf), Ok(c.clone()), "m {m}, {states} states");
            let o = offsets(&c);
            assert_eq!(
                &buf[o.allowed..o.allowed_end],
                &reference_pack(&sets, m)[..]
            );
            assert_eq!(decode(&buf).unwrap().allowed.to_sets(), sets);
        }
    }
}

#[test]
fn steps_and_dwell_lengths() {
    // has_steps set without steps in the file.
    let e = edited(&plain(), |b, o| b[o.semantics + 2] = 1);
    assert_eq!(
        e,
        Err(FormatError::Truncated {
            field: "steps",
            need: 20,
            have: 0
        })
    );
    // Steps cleared: their bytes become trailing.
    let d = dwell();
    let e = edited(&d, |b, o| b[o.semantics + 2] = 0);
    assert_eq!(e, Err(FormatError::TrailingBytes { count: 4 * 54 }));
    // Dwell removed: states no longer match.
    let e = edited(&d, |b, o| b[o.dwell..o.dwell + 4].fill(0));
    assert_eq!(
        e,
        Err(FormatError::LengthMismatch {
            field: "states",
            expected: 6,
            found: 54
        })
    );
}

#[test]
fn every_error_has_wording() {
    let errors = [
        FormatError::TooShort { len: 3 },
        FormatError::BadMagic,
        FormatError::UnsupportedVersion { found: 7 },
        FormatError::ChecksumMismatch {
            stored: 1,
            computed: 2,
        },
        FormatError::Truncated {
            field: "allowed",
            need: 10,
            have: 2,
        },
        FormatError::LengthMismatch {
            field: "states",
            expected: 5,
            found: 6,
        },
        FormatError::Invalid { field: "eta" },
        FormatError::TrailingBytes { count: 3 },
    ];
    for e in errors {
        let s = e.to_string();
        assert!(s.len() > 20, "{s}");
        assert!(!s.contains('{'), "{s}");
    }
    assert_eq!(
        FormatError::UnsupportedVersion { found: 7 }.to_string(),
        "ctrl.bin format version 7 is not supported (this swc reads versions 1 to 3); \
         rebuild the controller with this swc"
    );
}

/// [`write_streamed`] with the sets and the steps in uneven pieces writes [`write`]'s bytes, for
/// every version and objective (steps of width 1, 2 and 4 in version 2, none for safety).
#[test]
fn streamed_sets_and_steps_write_the_same_bytes() {
    let dir = std::env::temp_dir().join(format!("swc-emit-streamed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut cases = all();
    for most in [0xfeu32, 0xfffe, 0x1_0000] {
        let mut c = Controller {
            problem: Problem::ReachStay,
            ..dwell()
        };
        if let Some(st) = c.steps.as_mut() {
            st[1] = most;
        }
        cases.push(c);
    }
    for (n, c) in cases.into_iter().enumerate() {
        let want = encode(&c);
        let packed = c.allowed.packed().to_vec();
        let shell = Controller {
            allowed: ModeSets::empty(c.modes(), 0),
            steps: None,
            ..c.clone()
        };
        let path = dir.join(format!("{n}.bin"));
        let mut sets = |put: &mut dyn FnMut(&[u8]) -> io::Result<()>| {
            for piece in packed.chunks(3) {
                put(piece)?;
            }
            Ok(())
        };
        let values = c.steps.clone();
        let mut steps = |put: &mut dyn FnMut(&[u32]) -> io::Result<()>| {
            for piece in values.as_deref().unwrap_or(&[]).chunks(5) {
                put(piece)?;
            }
            Ok(())
        };
        let most = c
            .steps
            .as_ref()
            .map(|st| st.iter().copied().filter(|&k| k != UNREACHABLE).max());
        write_streamed(
            &shell,
            &path,
            &mut sets,
            most.map(|most| StreamedSteps {
                most,
                pieces: &mut steps,
            }),
        )
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), want, "controller {n}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
