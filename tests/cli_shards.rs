//! `merge` verifies what it merges: every class of damaged, foreign, missing or repeated part
//! is refused with one line naming the file and what is wrong, exit code 2, nothing written;
//! what it accepts is exactly the unsharded run.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use sweetspot::engine::mc::{merge_shards, McShard};
use sweetspot::engine::tile::MapTile;

fn bin() -> Command {
    Command::cargo_bin("sweetspot").unwrap()
}

fn config() -> String {
    format!("{}/examples/dth_granite.toml", env!("CARGO_MANIFEST_DIR"))
}

/// 20000 samples are 5 blocks of 4096: three shards of 1, 2 and 2 blocks.
const N: &str = "20000";

/// Shard `i` of `count` of an mc run into `dir/mc-i.json`.
fn mc_shard(dir: &Path, cfg: &str, seed: &str, n: &str, i: u64, count: u64) -> PathBuf {
    let p = dir.join(format!("mc-{i}.json"));
    bin()
        .args([
            "mc",
            "--config",
            cfg,
            "-n",
            n,
            "--seed",
            seed,
            "--backend",
            "cpu",
        ])
        .args(["--shard", &format!("{i}/{count}"), "-o"])
        .arg(&p)
        .assert()
        .success();
    p
}

fn mc_run(dir: &Path) -> Vec<PathBuf> {
    (1..=3)
        .map(|i| mc_shard(dir, &config(), "5", N, i, 3))
        .collect()
}

/// `merge FILES`: the stderr of a refusal (exit code 2, one line, `out` not written).
fn refused(files: &[PathBuf], out: &Path) -> String {
    let a = bin()
        .arg("merge")
        .args(files)
        .arg(if out.extension().unwrap() == "npy" {
            "--data"
        } else {
            "-o"
        })
        .arg(out)
        .assert()
        .code(2);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(
        !out.exists(),
        "{} written by a refused merge",
        out.display()
    );
    err
}

fn read_shard(p: &Path) -> McShard {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn write_shard(p: &Path, s: &McShard) {
    std::fs::write(p, serde_json::to_string_pretty(s).unwrap()).unwrap();
}

fn edit(p: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(p).unwrap();
    assert!(text.contains(from), "{from} in {}", p.display());
    std::fs::write(p, text.replacen(from, to, 1)).unwrap();
}

#[test]
fn merged_mc_shards_report_the_unsharded_run_and_write_a_whole_summary() {
    let dir = tempfile::tempdir().unwrap();
    let parts = mc_run(dir.path());
    let full = bin()
        .args(["mc", "--config", &config(), "-n", N, "--seed", "5"])
        .args(["--backend", "cpu", "--json", "-o"])
        .arg(dir.path().join("full.json"))
        .assert()
        .success();
    let whole = dir.path().join("whole.json");
    let merged = bin()
        .arg("merge")
        .args(&parts)
        .args(["--json", "-o"])
        .arg(&whole)
        .assert()
        .success();
    assert_eq!(full.get_output().stdout, merged.get_output().stdout);
    // The merged summary is a shard 1/1 of the same run that verifies and merges on its own
    // into the same statistics, as the unsharded run's summary does.
    let (w, f) = (
        read_shard(&whole),
        read_shard(&dir.path().join("full.json")),
    );
    assert_eq!((w.shard, w.run.as_str()), ([1, 1], f.run.as_str()));
    assert_eq!(w.verify().unwrap().stats(0), f.verify().unwrap().stats(0));
    let again = bin()
        .arg("merge")
        .arg(&whole)
        .arg("--json")
        .assert()
        .success();
    assert_eq!(full.get_output().stdout, again.get_output().stdout);
}

#[test]
fn damaged_mc_shards_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let parts = mc_run(dir.path());
    let out = dir.path().join("merged.json");
    let good = read_shard(&parts[1]);
    // An edited count: the checksum no longer matches.
    edit(&parts[1], "\"nonfinite\": 0", "\"nonfinite\": 1");
    let err = refused(&parts, &out);
    assert!(
        err.contains("mc-2.json: checksum") && err.contains("changed after it was written"),
        "{err}"
    );
    // The same edit with the checksum recomputed: the counts no longer add up to the blocks.
    let mut s = good.clone();
    s.summary.nonfinite += 1;
    write_shard(&parts[1], &s.sealed());
    let err = refused(&parts, &out);
    assert!(
        err.contains("mc-2.json: counts")
            && err.contains("non-finite samples, its blocks hold 8192"),
        "{err}"
    );
    // A sketch count moved to overflow u64 (the total wraps back to n): refused, not wrapped.
    let mut s = good.clone();
    let sk = &mut s.summary.quantities[4].sketch;
    assert!(sk.len() >= 2);
    // Modulo 2^64 the total is unchanged: -1 - c0 in the first bucket, c0 + 1 in the second.
    sk[1][1] += sk[0][1] + 1;
    sk[0][1] = u64::MAX;
    write_shard(&parts[1], &s.sealed());
    let err = refused(&parts, &out);
    assert!(
        err.contains("mc-2.json: rop sketch counts overflow"),
        "{err}"
    );
    // Blocks that are not those of the shard index.
    let mut s = good.clone();
    s.blocks = [0, 2];
    write_shard(&parts[1], &s.sealed());
    let err = refused(&parts, &out);
    assert!(
        err.contains("mc-2.json: holds blocks 0..2, shard 2/3"),
        "{err}"
    );
    // An identity that is not the hash of the inputs (every input edited alike, resealed).
    for (k, p) in parts.iter().enumerate() {
        let mut t = if k == 1 { good.clone() } else { read_shard(p) };
        t.inputs.seed = 6;
        write_shard(p, &t.sealed());
    }
    let err = refused(&parts, &out);
    assert!(err.contains("mc-1.json: run identity"), "{err}");
    // Not a shard at all, a shard of the first format, a shard without its summary.
    std::fs::write(&parts[2], "[1, 2]").unwrap();
    let err = refused(&parts, &out);
    assert!(err.contains("mc-3.json: is not an mc shard"), "{err}");
    std::fs::write(&parts[2], r#"{"kind": "sweetspot-mc-shard", "version": 1}"#).unwrap();
    let err = refused(&parts, &out);
    assert!(
        err.contains("mc-3.json: has format version 1, this program reads 2"),
        "{err}"
    );
    std::fs::write(&parts[2], r#"{"kind": "sweetspot-mc-shard", "version": 2}"#).unwrap();
    let err = refused(&parts, &out);
    assert!(
        err.contains("mc-3.json: is not an mc shard (missing field"),
        "{err}"
    );
}

#[test]
fn an_edited_seed_is_named_against_the_runs() {
    let dir = tempfile::tempdir().unwrap();
    let parts = mc_run(dir.path());
    edit(&parts[2], "\"seed\": 5", "\"seed\": 7");
    let err = refused(&parts, &dir.path().join("m.json"));
    assert!(
        err.contains("mc-3.json: seed 7 differs from the run's 5"),
        "{err}"
    );
}

#[test]
fn every_single_bit_flip_of_a_shard_is_refused_or_changes_nothing() {
    // Library side, over the bytes of a real shard: each flipped text either fails to parse,
    // fails its checks, or (a flip that keeps the meaning, such as `e` to `E` in an exponent)
    // merges into exactly the statistics of the intact shard.
    let dir = tempfile::tempdir().unwrap();
    let p = mc_shard(dir.path(), &config(), "5", N, 1, 1);
    let text = std::fs::read(&p).unwrap();
    let intact = merge_shards(&[read_shard(&p)]).unwrap();
    let (mut refused, mut harmless) = (0, 0);
    // A prime stride over the file's bytes, the bit turning with the position.
    for at in (0..text.len()).step_by(13) {
        let mut t = text.clone();
        t[at] ^= 1 << (at % 8);
        let Ok(s) = serde_json::from_slice::<McShard>(&t) else {
            refused += 1;
            continue;
        };
        match merge_shards(&[s]) {
            Err(_) => refused += 1,
            Ok(m) => {
                assert_eq!(
                    m, intact,
                    "byte {at} flipped and accepted with another result"
                );
                harmless += 1;
            }
        }
    }
    assert!(refused > 100, "{refused} refused, {harmless} harmless");
}

#[test]
fn missing_duplicate_and_foreign_mc_shards_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let parts = mc_run(dir.path());
    let out = dir.path().join("merged.png");
    // Missing.
    let err = refused(&[parts[0].clone(), parts[2].clone()], &out);
    assert!(err.contains("missing shard 2/3"), "{err}");
    // Duplicate.
    let twice = [
        parts[0].clone(),
        parts[1].clone(),
        parts[1].clone(),
        parts[2].clone(),
    ];
    let err = refused(&twice, &out);
    assert!(err.contains("mc-2.json: shard 2/3 is given twice"), "{err}");
    // Of another split.
    let other = tempfile::tempdir().unwrap();
    let q = mc_shard(other.path(), &config(), "5", N, 2, 4);
    let err = refused(&[parts[0].clone(), q, parts[2].clone()], &out);
    assert!(
        err.contains("mc-2.json: is shard 2/4, the run's shards are of 3"),
        "{err}"
    );
    // Of another seed, another -n, another configuration.
    let q = mc_shard(other.path(), &config(), "7", N, 2, 3);
    let err = refused(&[parts[0].clone(), q, parts[2].clone()], &out);
    assert!(err.contains("seed 7 differs from the run's 5"), "{err}");
    let q = mc_shard(other.path(), &config(), "5", "20001", 2, 3);
    let err = refused(&[parts[0].clone(), q, parts[2].clone()], &out);
    assert!(
        err.contains("-n 20001 differs from the run's 20000"),
        "{err}"
    );
    let cfg = other.path().join("other.toml");
    let text = std::fs::read_to_string(config()).unwrap();
    assert!(text.contains("mass = 12.0"));
    std::fs::write(&cfg, text.replace("mass = 12.0", "mass = 12.5")).unwrap();
    let q = mc_shard(other.path(), cfg.to_str().unwrap(), "5", N, 2, 3);
    let err = refused(&[parts[0].clone(), q, parts[2].clone()], &out);
    assert!(
        err.contains("mc-2.json: its configuration values differ from the run's"),
        "{err}"
    );
    // The same values under another file name are the same run.
    let copy = other.path().join("copy.toml");
    std::fs::write(&copy, &text).unwrap();
    let q = mc_shard(other.path(), copy.to_str().unwrap(), "5", N, 2, 3);
    bin()
        .arg("merge")
        .args([parts[0].clone(), q, parts[2].clone()])
        .assert()
        .success();
    // Shards of two engines merge, with a warning that the result matches either only to
    // rounding.
    let mut g = read_shard(&parts[1]);
    g.engine = "gpu: some adapter".into();
    let q = other.path().join("gpu-2.json");
    write_shard(&q, &g.sealed());
    bin()
        .arg("merge")
        .args([parts[0].clone(), q, parts[2].clone()])
        .assert()
        .success()
        .stderr(predicates::str::contains(
            "the parts come from different engines (cpu, gpu)",
        ));
    // The largest shard index of the largest count: no overflow, one block, and merge says
    // which shard is missing.
    let m = u64::MAX;
    let q = mc_shard(other.path(), &config(), "5", "1e12", m, m);
    assert_eq!(read_shard(&q).blocks, [244140624, 244140625]);
    let err = refused(&[q], &out);
    assert!(err.contains(&format!("missing shard 1/{m}")), "{err}");
    // A map tile among mc shards.
    let err = refused(&[parts[0].clone(), dir.path().join("t.npy")], &out);
    assert!(err.contains("t.npy: is of another kind"), "{err}");
}

const KAPPA: &str = "1e-2:1e2:40:log";
const LAMBDA: &str = "0:1:23";

fn tile(dir: &Path, kappa: &str, lambda: &str, quantity: &str, i: u64, count: u64) -> PathBuf {
    let t = dir.join(format!("tile-{i}.npy"));
    bin()
        .args([
            "map",
            "--kappa",
            kappa,
            "--lambda",
            lambda,
            "--quantity",
            quantity,
        ])
        .args([
            "--backend",
            "cpu",
            "--shard",
            &format!("{i}/{count}"),
            "--data",
        ])
        .arg(&t)
        .assert()
        .success();
    t
}

fn tiles(dir: &Path) -> Vec<PathBuf> {
    (1..=4)
        .map(|i| tile(dir, KAPPA, LAMBDA, "eta", i, 4))
        .collect()
}

#[test]
fn merged_tiles_are_the_unsharded_map_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.npy");
    bin()
        .args([
            "map",
            "--kappa",
            KAPPA,
            "--lambda",
            LAMBDA,
            "--backend",
            "cpu",
            "--data",
        ])
        .arg(&full)
        .assert()
        .success();
    let mut t = tiles(dir.path());
    t.reverse();
    let merged = dir.path().join("merged.npy");
    bin()
        .arg("merge")
        .args(&t)
        .arg("--data")
        .arg(&merged)
        .assert()
        .success();
    assert_eq!(
        std::fs::read(&full).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    assert_eq!(
        std::fs::read(full.with_extension("json")).unwrap(),
        std::fs::read(merged.with_extension("json")).unwrap()
    );
}

#[test]
fn damaged_missing_duplicate_and_foreign_tiles_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let t = tiles(dir.path());
    let out = dir.path().join("merged.npy");
    // One bit of one value in the array (the last byte of tile 2: its last value).
    let bytes = std::fs::read(&t[1]).unwrap();
    let mut flipped = bytes.clone();
    *flipped.last_mut().unwrap() ^= 0x04;
    std::fs::write(&t[1], &flipped).unwrap();
    let err = refused(&t, &out);
    assert!(
        err.contains("tile-2.npy: values checksum") && err.contains("the array was changed"),
        "{err}"
    );
    std::fs::write(&t[1], &bytes).unwrap();
    // An edited metadata field.
    let meta = t[2].with_extension("json");
    edit(&meta, "\"engine\": \"cpu", "\"engine\": \"gpu");
    let err = refused(&t, &out);
    assert!(err.contains("tile-3.json: checksum"), "{err}");
    // Rows edited and resealed: they are not those of the shard index.
    let mut m: MapTile = serde_json::from_str(&std::fs::read_to_string(&meta).unwrap()).unwrap();
    m.engine = "cpu".into();
    m.row_range = [10, 17];
    std::fs::write(&meta, serde_json::to_string(&m.sealed()).unwrap()).unwrap();
    let err = refused(&t, &out);
    assert!(
        err.contains("tile-3.json: holds rows 10..17, shard 3/4 of 23 rows is rows 11..17"),
        "{err}"
    );
    tile(dir.path(), KAPPA, LAMBDA, "eta", 3, 4);
    // Missing, duplicate, missing metadata.
    let err = refused(&[t[0].clone(), t[1].clone(), t[3].clone()], &out);
    assert!(err.contains("missing shard 3/4"), "{err}");
    let err = refused(
        &[
            t[0].clone(),
            t[1].clone(),
            t[1].clone(),
            t[2].clone(),
            t[3].clone(),
        ],
        &out,
    );
    assert!(
        err.contains("tile-2.json: shard 2/4 is given twice"),
        "{err}"
    );
    std::fs::rename(t[3].with_extension("json"), dir.path().join("aside.json")).unwrap();
    let err = refused(&t, &out);
    assert!(err.contains("tile-4.json: cannot be read"), "{err}");
    std::fs::rename(dir.path().join("aside.json"), t[3].with_extension("json")).unwrap();
    // Of another map: grid, quantity.
    let other = tempfile::tempdir().unwrap();
    let mut mixed = t.clone();
    mixed[1] = tile(other.path(), "1e-2:1e2:41:log", LAMBDA, "eta", 2, 4);
    let err = refused(&mixed, &out);
    assert!(
        err.contains("tile-2.json: --kappa 0.01:100:41:log differs from the run's 0.01:100:40:log"),
        "{err}"
    );
    mixed[1] = tile(other.path(), KAPPA, LAMBDA, "ft_max", 2, 4);
    let err = refused(&mixed, &out);
    assert!(
        err.contains("tile-2.json: quantity ft_max differs from the run's eta"),
        "{err}"
    );
    // And the intact set still merges.
    bin()
        .arg("merge")
        .args(&t)
        .arg("--data")
        .arg(&out)
        .assert()
        .success();
}
