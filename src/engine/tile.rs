//! Map tiles: shard I of N of a (kappa, lambda) map holds lambda rows `shard_rows(n, I, N)`,
//! evaluated at the full axes' points (so every value is the unsharded map's), as an npy file
//! of float32 with a `MapTile` beside it (FILE.json). The tile carries the map's inputs and run
//! identity, a checksum of its values and a checksum of itself (engine::shard).

use serde::{Deserialize, Serialize};

use super::shard::{self, check_cover, digest, reference, MergeError, FORMAT_VERSION, PROGRAM};
use super::{Model, Quantity};
use crate::sample::Axis;

/// The kind tag of a map tile's metadata.
pub const TILE_KIND: &str = "sweetspot-map-tile";

/// Rows of shard `i` (1-based) of `count` over `rows` lambda rows (u128 inside: no overflow).
pub fn shard_rows(rows: u64, i: u64, count: u64) -> std::ops::Range<u64> {
    let at = |k: u64| (rows as u128 * k as u128 / count as u128) as u64;
    at(i - 1)..at(i)
}

/// What defines a map's values, and so its identity: the program, the quantity, both axes and
/// the model options (profile, interface law, passes, solver; as JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapInputs {
    pub program: String,
    pub quantity: Quantity,
    pub kappa: Axis,
    pub lambda: Axis,
    pub model: serde_json::Value,
}

impl MapInputs {
    pub fn new(quantity: Quantity, kappa: Axis, lambda: Axis, model: &Model) -> MapInputs {
        MapInputs {
            program: PROGRAM.to_string(),
            quantity,
            kappa,
            lambda,
            model: serde_json::to_value(model).expect("plain data serialises"),
        }
    }

    /// The first input in which `self` differs from the run's `run`, as a sentence.
    pub fn difference(&self, run: &MapInputs) -> Option<String> {
        if self.program != run.program {
            return Some(format!(
                "written by {}, the run by {}",
                self.program, run.program
            ));
        }
        if self.quantity != run.quantity {
            return Some(format!(
                "quantity {} differs from the run's {}",
                self.quantity.name(),
                run.quantity.name()
            ));
        }
        if self.kappa != run.kappa {
            return Some(format!(
                "--kappa {} differs from the run's {}",
                self.kappa.spec(),
                run.kappa.spec()
            ));
        }
        if self.lambda != run.lambda {
            return Some(format!(
                "--lambda {} differs from the run's {}",
                self.lambda.spec(),
                run.lambda.spec()
            ));
        }
        if self.model != run.model {
            return Some("its model options differ from the run's".into());
        }
        None
    }
}

/// FNV-1a of the values as the npy file stores them (float32, little-endian).
pub fn values_checksum(values: &[f32]) -> String {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    format!("{:016x}", shard::fnv1a(&bytes))
}

/// The metadata of one tile (FILE.json beside FILE.npy).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapTile {
    pub kind: String,
    pub version: u32,
    /// `digest(inputs)`: equal for all tiles of one map.
    pub run: String,
    pub inputs: MapInputs,
    /// `[I, N]`: shard I (1-based) of N.
    pub shard: [u64; 2],
    /// The lambda rows `[first, end)` of the tile.
    pub row_range: [u64; 2],
    /// Shape of the tile's array: `[rows, n_kappa]`, float32, row-major.
    pub shape: [u64; 2],
    /// `values_checksum` of the tile's values.
    pub data_checksum: String,
    /// The model in words and the engine, for the merged map's metadata.
    pub model: String,
    pub engine: String,
    /// `digest` of this document with `checksum` empty.
    pub checksum: String,
}

impl MapTile {
    pub fn new(
        inputs: MapInputs,
        shard: [u64; 2],
        model: &str,
        engine: &str,
        values: &[f32],
    ) -> MapTile {
        let rows = shard_rows(inputs.lambda.n as u64, shard[0], shard[1]);
        MapTile {
            kind: TILE_KIND.into(),
            version: FORMAT_VERSION,
            run: digest(&inputs),
            shape: [rows.end - rows.start, inputs.kappa.n as u64],
            inputs,
            shard,
            row_range: [rows.start, rows.end],
            data_checksum: values_checksum(values),
            model: model.into(),
            engine: engine.into(),
            checksum: String::new(),
        }
        .sealed()
    }

    pub fn expected_checksum(&self) -> String {
        let mut copy = self.clone();
        copy.checksum.clear();
        digest(&copy)
    }

    /// With its checksum (re)computed.
    pub fn sealed(mut self) -> MapTile {
        self.checksum = self.expected_checksum();
        self
    }

    /// Checks the metadata on its own: format, checksum, identity against the inputs, rows
    /// against the shard index, shape against the rows and the kappa axis.
    pub fn verify(&self) -> Result<(), String> {
        if self.kind != TILE_KIND {
            return Err(format!("is not a map tile (kind {:?})", self.kind));
        }
        if self.version != FORMAT_VERSION {
            return Err(format!(
                "has format version {}, this program reads {FORMAT_VERSION}",
                self.version
            ));
        }
        let sum = self.expected_checksum();
        if self.checksum != sum {
            return Err(format!(
                "checksum {} does not match its contents ({sum}): the file was changed after it was written",
                self.checksum
            ));
        }
        let id = digest(&self.inputs);
        if self.run != id {
            return Err(format!(
                "run identity {} does not match its inputs ({id})",
                self.run
            ));
        }
        let [i, count] = self.shard;
        if i == 0 || i > count {
            return Err(format!("shard {i}/{count} is not in 1..={count}"));
        }
        let rows = shard_rows(self.inputs.lambda.n as u64, i, count);
        if self.row_range != [rows.start, rows.end] {
            return Err(format!(
                "holds rows {}..{}, shard {i}/{count} of {} rows is rows {}..{}",
                self.row_range[0], self.row_range[1], self.inputs.lambda.n, rows.start, rows.end
            ));
        }
        let shape = [rows.end - rows.start, self.inputs.kappa.n as u64];
        if self.shape != shape {
            return Err(format!(
                "says shape {:?}, its rows and --kappa give {shape:?}",
                self.shape
            ));
        }
        Ok(())
    }

    /// Checks the tile's array against its metadata (shape and values checksum).
    pub fn verify_values(&self, shape: &[u64], values: &[f32]) -> Result<(), String> {
        if shape != self.shape {
            return Err(format!(
                "has shape {shape:?}, its metadata says {:?}",
                self.shape
            ));
        }
        let sum = values_checksum(values);
        if sum != self.data_checksum {
            return Err(format!(
                "values checksum {sum} differs from its metadata's {}: the array was changed after it was written",
                self.data_checksum
            ));
        }
        Ok(())
    }
}

/// Checks that `tiles` are the tiles of one map, each verified, with inputs equal to the run's
/// (those most of them share), shards 1..=N each once; returns the positions of the tiles in
/// row order. Their arrays are checked separately (MapTile::verify_values).
pub fn check_tiles(tiles: &[MapTile]) -> Result<Vec<usize>, MergeError> {
    let inputs: Vec<String> = tiles.iter().map(|t| shard::canonical(&t.inputs)).collect();
    let r = reference(&inputs);
    for (p, t) in tiles.iter().enumerate() {
        if let Some(d) = t.inputs.difference(&tiles[r].inputs) {
            return Err(MergeError::of(p, d));
        }
        t.verify().map_err(|e| MergeError::of(p, e))?;
    }
    let split: Vec<[u64; 2]> = tiles.iter().map(|t| t.shard).collect();
    check_cover(&split, r)?;
    let mut order: Vec<usize> = (0..tiles.len()).collect();
    order.sort_by_key(|&p| tiles[p].shard[0]);
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> MapInputs {
        MapInputs::new(
            Quantity::Eta,
            Axis::new(0.01, 100.0, 8, true),
            Axis::new(0.0, 1.0, 7, false),
            &Model::default(),
        )
    }

    #[test]
    fn shard_rows_partition_the_rows() {
        for rows in [0u64, 1, 7, 33, 1000] {
            for count in 1..=9u64 {
                let mut next = 0;
                for i in 1..=count {
                    let r = shard_rows(rows, i, count);
                    assert_eq!(r.start, next, "{rows} rows, {i}/{count}");
                    assert!(r.end >= r.start);
                    // As even as whole rows allow.
                    assert!(r.end - r.start <= rows.div_ceil(count));
                    next = r.end;
                }
                assert_eq!(next, rows);
            }
        }
        // No overflow for the largest counts.
        assert_eq!(shard_rows(u64::MAX, u64::MAX, u64::MAX).end, u64::MAX);
    }

    #[test]
    fn a_tile_verifies_and_every_edit_is_found() {
        let values: Vec<f32> = (0..8).map(|k| k as f32 * 0.25).collect();
        let t = MapTile::new(inputs(), [2, 7], "m", "cpu", &values);
        assert_eq!(t.row_range, [1, 2]);
        t.verify().unwrap();
        t.verify_values(&[1, 8], &values).unwrap();
        // One bit of one value.
        let mut v = values.clone();
        v[3] = f32::from_bits(v[3].to_bits() ^ 1);
        assert!(t.verify_values(&[1, 8], &v).is_err());
        // An edited field, without and with a resealed checksum.
        let mut e = t.clone();
        e.row_range = [0, 2];
        assert!(e.verify().unwrap_err().contains("checksum"));
        assert!(e.sealed().verify().unwrap_err().contains("holds rows 0..2"));
        let mut e = t.clone();
        e.inputs.lambda.n = 8;
        assert!(e.sealed().verify().unwrap_err().contains("run identity"));
    }

    #[test]
    fn tiles_of_another_map_are_named() {
        let a = |i| MapTile::new(inputs(), [i, 3], "m", "cpu", &[]);
        let mut other = inputs();
        other.kappa.n = 9;
        let b = MapTile::new(other, [2, 3], "m", "cpu", &[]);
        let e = check_tiles(&[a(1), b, a(3)]).unwrap_err();
        assert_eq!(e.part, Some(1));
        assert!(e.reason.contains("--kappa 0.01:100:9:log"), "{}", e.reason);
        assert_eq!(check_tiles(&[a(3), a(1), a(2)]).unwrap(), vec![1, 2, 0]);
    }
}
