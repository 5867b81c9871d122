//! What Monte Carlo shards (engine::mc::McShard) and map tiles (engine::tile::MapTile) share:
//! the run identity, the checksum, and the check that a set of parts covers a run exactly once.
//!
//! Both are FNV-1a (64 bits) of a canonical serialisation: the value as JSON with the keys of
//! every object in sorted order and no whitespace (serde_json's `Value` keeps its keys sorted).
//! JSON writes every f64 so that it reads back to the same bits, so the text, and the hash, are
//! the same whether they are computed from the values in memory or from a file read back. FNV-1a
//! is a chain of bijections of the state (xor with a byte, multiply by an odd number modulo
//! 2^64), so two texts of the same length that differ in one byte always hash differently: a
//! single damaged byte or flipped bit is always found. It is a guard against accidents and
//! mix-ups, not against someone who forges a file.

use serde::Serialize;

/// Version of the shard and tile formats (1: untyped files with a hash of Debug text).
pub const FORMAT_VERSION: u32 = 2;

/// The program that wrote a part; part of every run identity.
pub const PROGRAM: &str = concat!("sweetspot ", env!("CARGO_PKG_VERSION"));

/// FNV-1a, 64 bits.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The canonical text of a value: compact JSON, object keys sorted. Non-finite floats become
/// `null` (JSON has no infinity); the only input that may be infinite, gamma, is never NaN.
pub fn canonical<T: Serialize>(value: &T) -> String {
    let v = serde_json::to_value(value).expect("plain data serialises");
    serde_json::to_string(&v).expect("a JSON value serialises")
}

/// 16 hex digits of FNV-1a of the canonical text of `value`.
pub fn digest<T: Serialize>(value: &T) -> String {
    format!("{:016x}", fnv1a(canonical(value).as_bytes()))
}

/// Why a set of parts cannot be merged: the part at fault (its position in the list), or None
/// when the fault is of the set (a shard missing).
#[derive(Debug, Clone, PartialEq)]
pub struct MergeError {
    pub part: Option<usize>,
    pub reason: String,
}

impl MergeError {
    pub fn of(part: usize, reason: impl Into<String>) -> MergeError {
        MergeError {
            part: Some(part),
            reason: reason.into(),
        }
    }
}

/// The part whose inputs most parts share (the first of them on a tie): its inputs are the
/// run's, and a part whose inputs differ is the odd one out.
pub fn reference(inputs: &[String]) -> usize {
    let mut best = (0, 0);
    for (i, a) in inputs.iter().enumerate() {
        let votes = inputs.iter().filter(|b| *b == a).count();
        if votes > best.1 {
            best = (i, votes);
        }
    }
    best.0
}

/// Checks that `shards` (`[index, count]`, 1-based) are shards 1..=N of one split, each once;
/// returns N (the count of the reference part `reference`).
pub fn check_cover(shards: &[[u64; 2]], reference: usize) -> Result<u64, MergeError> {
    let count = shards[reference][1];
    let mut seen: Vec<Option<usize>> = vec![None; shards.len()];
    for (p, &[i, n]) in shards.iter().enumerate() {
        if n != count {
            return Err(MergeError::of(
                p,
                format!("is shard {i}/{n}, the run's shards are of {count}"),
            ));
        }
        if i == 0 || i > n {
            return Err(MergeError::of(
                p,
                format!("shard {i}/{n} is not in 1..={n}"),
            ));
        }
        // Only indices up to the number of parts can be covered; a larger one means another
        // index is missing, reported below.
        if i as usize <= seen.len() {
            if let Some(q) = seen[i as usize - 1] {
                return Err(MergeError::of(
                    p,
                    format!(
                        "shard {i}/{n} is given twice (files {} and {} of the list)",
                        q + 1,
                        p + 1
                    ),
                ));
            }
            seen[i as usize - 1] = Some(p);
        }
    }
    let missing = (1..=count).find(|&i| i as usize > seen.len() || seen[i as usize - 1].is_none());
    if let Some(m) = missing {
        return Err(MergeError {
            part: None,
            reason: format!("missing shard {m}/{count}"),
        });
    }
    Ok(count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        // The reference vectors of the FNV-1a 64-bit hash (Fowler, Noll, Vo).
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn every_single_bit_flip_changes_the_hash() {
        let text = br#"{"n":100000,"seed":2024,"wob":12000.5}"#;
        let h = fnv1a(text);
        for byte in 0..text.len() {
            for bit in 0..8 {
                let mut t = text.to_vec();
                t[byte] ^= 1 << bit;
                assert_ne!(fnv1a(&t), h, "byte {byte} bit {bit}");
            }
        }
    }

    #[test]
    fn canonical_text_sorts_keys_and_round_trips_floats() {
        #[derive(Serialize)]
        struct S {
            z: f64,
            a: u64,
        }
        let s = S { z: 0.1 + 0.2, a: 3 };
        let text = canonical(&s);
        assert_eq!(text, r#"{"a":3,"z":0.30000000000000004}"#);
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(canonical(&back), text);
        assert_eq!(
            back["z"].as_f64().unwrap().to_bits(),
            (0.1f64 + 0.2).to_bits()
        );
    }

    #[test]
    fn cover_finds_missing_duplicate_and_foreign_counts() {
        assert_eq!(check_cover(&[[2, 3], [1, 3], [3, 3]], 0), Ok(3));
        let e = check_cover(&[[1, 4], [2, 4], [4, 4]], 0).unwrap_err();
        assert_eq!((e.part, e.reason.as_str()), (None, "missing shard 3/4"));
        let e = check_cover(&[[1, 2], [1, 2]], 0).unwrap_err();
        assert_eq!(e.part, Some(1));
        assert!(e.reason.contains("given twice"), "{}", e.reason);
        let e = check_cover(&[[1, 2], [2, 3]], 0).unwrap_err();
        assert_eq!(e.part, Some(1));
        // An index beyond the number of parts: some index below it is missing.
        let e = check_cover(&[[1, 3], [3, 3]], 0).unwrap_err();
        assert_eq!(e.reason, "missing shard 2/3");
        // A huge count allocates nothing.
        let e = check_cover(&[[1, u64::MAX]], 0).unwrap_err();
        assert_eq!(e.reason, format!("missing shard 2/{}", u64::MAX));
    }

    #[test]
    fn the_reference_is_the_majority() {
        let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(reference(&v(&["b", "a", "a"])), 1);
        assert_eq!(reference(&v(&["a", "b"])), 0);
    }
}
