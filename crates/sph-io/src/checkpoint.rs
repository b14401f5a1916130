//! Checkpoints: any `Serialize` state in a small checked container.
//!
//! Layout (all integers little-endian), 24-byte header then payload:
//!
//! | bytes  | content                                   |
//! |--------|-------------------------------------------|
//! | 0..8   | magic `FSISPHCK`                          |
//! | 8..12  | format version, u32 (= 2)                |
//! | 12..20 | payload length in bytes, u64              |
//! | 20..24 | CRC-32 (IEEE 802.3) of the payload, u32   |
//! | 24..   | payload: `postcard` 1.x encoding of the state |
//!
//! postcard stores every `f64` as its 8 raw bytes, so a round trip is bitwise exact.

use crate::{IoError, atomic_write};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::io::Write;
use std::path::Path;

/// First eight bytes of every checkpoint.
pub const CHECKPOINT_MAGIC: [u8; 8] = *b"FSISPHCK";

/// Format version this build writes and reads: the container's and the simulation state's
/// schema together, so that a checkpoint of another build is refused with both versions named
/// rather than failing deep in the decoder. 1: up to 2026-12-19; 2: the derivatives keep the
/// velocity divergence instead of the full velocity gradient (which the formulation's own
/// state already holds). A payload schema change that is not versioned still shows up as a
/// decoding error.
pub const CHECKPOINT_FORMAT_VERSION: u32 = 2;

/// Header size in bytes.
pub const CHECKPOINT_HEADER_LEN: usize = 24;

/// CRC-32 lookup table for the reflected IEEE polynomial 0xEDB88320, built at compile time.
const CRC_TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// CRC-32 (IEEE 802.3 / zlib / PNG): reflected, initial value and final xor 0xFFFFFFFF.
/// It detects every error burst of up to 32 bits, so any single corrupted byte.
pub fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c = CRC_TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

/// Write `state` as a checkpoint at `path` (atomically: a crash mid-write leaves the
/// previous checkpoint intact).
///
/// ```
/// use sph_io::{read_checkpoint, write_checkpoint};
/// let dir = std::env::temp_dir().join(format!("sph-io-doc-ck-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let state = (42u64, vec![0.1f64, -2.5e-300]);
/// write_checkpoint(dir.join("c.ck"), &state).unwrap();
/// let back: (u64, Vec<f64>) = read_checkpoint(dir.join("c.ck")).unwrap();
/// assert_eq!(back, state);
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_checkpoint<T: Serialize + ?Sized>(
    path: impl AsRef<Path>,
    state: &T,
) -> Result<(), IoError> {
    let path = path.as_ref();
    let payload = postcard::to_stdvec(state).map_err(|source| IoError::Payload {
        path: path.to_path_buf(),
        action: "encoding",
        source,
    })?;
    let crc = crc32(&payload);
    atomic_write(path, |w| {
        w.write_all(&CHECKPOINT_MAGIC)?;
        w.write_all(&CHECKPOINT_FORMAT_VERSION.to_le_bytes())?;
        w.write_all(&(payload.len() as u64).to_le_bytes())?;
        w.write_all(&crc.to_le_bytes())?;
        w.write_all(&payload)
    })
}

/// Read a checkpoint written by [`write_checkpoint`], checking magic, version, length and
/// checksum (in that order) before decoding; every error names the file.
pub fn read_checkpoint<T: DeserializeOwned>(path: impl AsRef<Path>) -> Result<T, IoError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| IoError::io(path, e))?;
    let payload = check_container(path, &bytes)?;
    let (value, rest) =
        postcard::take_from_bytes::<T>(payload).map_err(|source| IoError::Payload {
            path: path.to_path_buf(),
            action: "decoding",
            source,
        })?;
    if !rest.is_empty() {
        // The checksum matched, so the bytes are as written: they encode another type.
        return Err(IoError::TrailingData {
            path: path.to_path_buf(),
            extra: rest.len() as u64,
        });
    }
    Ok(value)
}

/// Validate the header and return the payload slice.
fn check_container<'a>(path: &Path, bytes: &'a [u8]) -> Result<&'a [u8], IoError> {
    let p = || path.to_path_buf();
    let magic_len = bytes.len().min(8);
    if bytes[..magic_len] != CHECKPOINT_MAGIC[..magic_len] {
        return Err(IoError::BadMagic {
            path: p(),
            found: bytes[..magic_len].to_vec(),
        });
    }
    if bytes.len() < CHECKPOINT_HEADER_LEN {
        return Err(IoError::Truncated {
            path: p(),
            expected: CHECKPOINT_HEADER_LEN as u64,
            actual: bytes.len() as u64,
        });
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes"));
    let version = u32_at(8);
    if version != CHECKPOINT_FORMAT_VERSION {
        return Err(IoError::VersionMismatch {
            path: p(),
            found: version,
            expected: CHECKPOINT_FORMAT_VERSION,
        });
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let stored = u32_at(20);
    let have = (bytes.len() - CHECKPOINT_HEADER_LEN) as u64;
    if have < len {
        return Err(IoError::Truncated {
            path: p(),
            expected: CHECKPOINT_HEADER_LEN as u64 + len,
            actual: bytes.len() as u64,
        });
    }
    if have > len {
        return Err(IoError::TrailingData {
            path: p(),
            extra: have - len,
        });
    }
    let payload = &bytes[CHECKPOINT_HEADER_LEN..];
    let computed = crc32(payload);
    if computed != stored {
        return Err(IoError::ChecksumMismatch {
            path: p(),
            stored,
            computed,
        });
    }
    Ok(payload)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::TestDir;
    use proptest::prelude::*;
    use serde::Deserialize;
    use sph_core::{MaterialId, ParticleInit, Particles, Vector};

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct State {
        time: f64,
        step: u64,
        particles: Particles<2>,
        note: String,
    }

    fn state() -> State {
        let mut p = Particles::<2>::new();
        for i in 0..50 {
            let x = i as f64 * 0.1 + 1.0 / 3.0;
            p.push(ParticleInit {
                pos: Vector::<2>::new(x, (x * 7.0).sin()),
                vel: Vector::<2>::new(-x, 1e-300 * x),
                mass: 1.0 + f64::EPSILON * i as f64,
                rho: 1000.0 / 3.0,
                u: 2.5e5,
                h: 0.04,
                material: MaterialId((i % 3) as u16),
            });
        }
        p.enable_strength();
        p.reorder(&(0..50).rev().collect::<Vec<_>>()).unwrap();
        State {
            time: 0.1 + 0.2,
            step: 77,
            particles: p,
            note: "sod".into(),
        }
    }

    #[test]
    fn crc32_matches_the_standard_check_value() {
        // The catalogue check value of CRC-32/ISO-HDLC for the ASCII string "123456789".
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn particles_round_trip_bitwise() {
        let d = TestDir::new("ck");
        let p = d.path().join("state.ck");
        let s = state();
        write_checkpoint(&p, &s).unwrap();
        let back: State = read_checkpoint(&p).unwrap();
        // Derived PartialEq compares every f64 with ==; also check bits of one field, since
        // == would accept 0.0 for -0.0.
        assert_eq!(back, s);
        let b: Vec<u64> = back.particles.vel().iter().map(|v| v.y.to_bits()).collect();
        let a: Vec<u64> = s.particles.vel().iter().map(|v| v.y.to_bits()).collect();
        assert_eq!(a, b);
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[..8], b"FSISPHCK");
        assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), 2);
        assert_eq!(
            u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize,
            bytes.len() - CHECKPOINT_HEADER_LEN
        );
    }

    #[test]
    fn each_corruption_gives_its_own_error_naming_the_file() {
        let d = TestDir::new("ckbad");
        let p = d.path().join("state.ck");
        write_checkpoint(&p, &state()).unwrap();
        let good = std::fs::read(&p).unwrap();
        let q = d.path().join("broken.ck");
        let check = |bytes: &[u8], want: &str| {
            std::fs::write(&q, bytes).unwrap();
            let e = read_checkpoint::<State>(&q).unwrap_err();
            let msg = e.to_string();
            assert!(msg.contains("broken.ck"), "{msg}");
            assert!(msg.contains(want), "expected `{want}` in: {msg}");
            e
        };
        // A flipped payload byte.
        let mut b = good.clone();
        b[CHECKPOINT_HEADER_LEN + 100] ^= 0x01;
        assert!(matches!(
            check(&b, "checksum mismatch"),
            IoError::ChecksumMismatch { .. }
        ));
        // Bad magic.
        let mut b = good.clone();
        b[0] = b'X';
        assert!(matches!(
            check(&b, "not an fsisph checkpoint"),
            IoError::BadMagic { .. }
        ));
        // Version.
        let mut b = good.clone();
        b[8..12].copy_from_slice(&1u32.to_le_bytes());
        assert!(matches!(
            check(&b, "format version 1, this build reads version 2"),
            IoError::VersionMismatch {
                found: 1,
                expected: 2,
                ..
            }
        ));
        // Truncated payload and truncated header.
        assert!(matches!(
            check(&good[..good.len() - 1], "truncated"),
            IoError::Truncated { .. }
        ));
        assert!(matches!(
            check(&good[..10], "truncated"),
            IoError::Truncated { .. }
        ));
        // Trailing garbage.
        let mut b = good.clone();
        b.push(0);
        assert!(matches!(
            check(&b, "trailing"),
            IoError::TrailingData { extra: 1, .. }
        ));
        // Wrong type asked for: decodes fail or leave bytes over, never a silent success.
        assert!(read_checkpoint::<(f64, u64)>(&p).is_err());
        // Missing file.
        let e = read_checkpoint::<State>(d.path().join("none.ck")).unwrap_err();
        assert!(e.to_string().contains("none.ck"));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Any single corrupted payload byte is caught by the CRC (CRC-32 detects all bursts
        /// of ≤ 32 bits).
        #[test]
        fn any_single_byte_corruption_is_detected(
            data in proptest::collection::vec(any::<f64>(), 1..64),
            pos in any::<prop::sample::Index>(),
            flip in 1u8..=255,
        ) {
            let d = TestDir::new("ckprop");
            let p = d.path().join("v.ck");
            write_checkpoint(&p, &data).unwrap();
            let back: Vec<f64> = read_checkpoint(&p).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&back), bits(&data));
            let mut bytes = std::fs::read(&p).unwrap();
            let k = CHECKPOINT_HEADER_LEN + pos.index(bytes.len() - CHECKPOINT_HEADER_LEN);
            bytes[k] ^= flip;
            std::fs::write(&p, &bytes).unwrap();
            let is_checksum_error =
                matches!(read_checkpoint::<Vec<f64>>(&p), Err(IoError::ChecksumMismatch { .. }));
            prop_assert!(is_checksum_error);
        }
    }
}
