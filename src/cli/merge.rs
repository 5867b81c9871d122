//! `sweetspot merge`: joins the parts of sharded runs into exactly what the unsharded run
//! gives: Monte Carlo summaries (`mc --shard I/N -o part.json`, engine::mc::McShard, exact
//! merges) or map tiles (`map --shard I/N --data tile.npy`, engine::tile::MapTile, rows
//! concatenated). Every part is read through its type and checked (engine::mc::merge_shards,
//! engine::tile::check_tiles) before anything is written; a refusal names the file.

use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use super::map::{MapMeta, Stats};
use super::mc::{self, Meta};
use crate::engine::check_host_memory;
use crate::engine::mc::{merge_shards, McShard, MC_SHARD_KIND};
use crate::engine::shard::{MergeError, FORMAT_VERSION};
use crate::engine::tile::{check_tiles, MapTile, TILE_KIND};
use crate::render::{self, output, ColorScale, Colormap};
use crate::InputError;

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The parts: mc summaries (FILE.json) or map tiles (FILE.npy, with FILE.json beside each),
    /// in any order; every shard 1..N of one run exactly once.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
    /// mc: FILE.png or FILE.svg (histograms) or FILE.json (the merged summary); map: FILE.png
    /// (the image).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// map: the merged array (FILE.npy, metadata in FILE.json).
    #[arg(long, value_name = "FILE.npy")]
    pub data: Option<PathBuf>,
    /// Colormap of a merged map's image.
    #[arg(long, value_enum, default_value = "viridis")]
    pub colormap: Colormap,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn bad(path: &Path, reason: impl Into<String>) -> InputError {
    InputError::new("merge", path.display(), reason)
}

/// A part's metadata, read through its type (its kind and format version checked first, so
/// that a part of an older format says so).
fn read_part<T: serde::de::DeserializeOwned>(
    path: &Path,
    kind: &str,
    what: &str,
) -> Result<T, InputError> {
    let text = crate::inputs::read_to_string(path)
        .map_err(|e| bad(path, format!("cannot be read ({e})")))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(path, format!("is not {what} ({e})")))?;
    if value["kind"] != kind {
        return Err(bad(path, format!("is not {what} (kind {})", value["kind"])));
    }
    if value["version"] != FORMAT_VERSION {
        return Err(bad(
            path,
            format!(
                "has format version {}, this program reads {FORMAT_VERSION}: write it again with this program",
                value["version"]
            ),
        ));
    }
    serde_json::from_value(value).map_err(|e| bad(path, format!("is not {what} ({e})")))
}

/// A merge error as an input error naming the file at fault (or how many files were given).
fn refuse(files: &[PathBuf], e: MergeError) -> InputError {
    match e.part {
        Some(p) => bad(&files[p], e.reason),
        None => InputError::new("merge", format!("{} files", files.len()), e.reason),
    }
}

/// Parts from engines of different kinds (the first word: cpu, gpu) merge, but the GPU and
/// CPU engines agree to rounding, not bit for bit: say so on stderr.
fn warn_engines<'a>(engines: impl Iterator<Item = &'a str>) {
    let mut kinds: Vec<&str> = engines
        .map(|e| {
            e.split(|c: char| !c.is_ascii_alphanumeric())
                .next()
                .unwrap_or("")
        })
        .collect();
    kinds.sort_unstable();
    kinds.dedup();
    if kinds.len() > 1 {
        errln!(
            "merge: warning: the parts come from different engines ({}); the merge is exact, but it matches an unsharded run on one engine only to rounding",
            kinds.join(", ")
        );
    }
}

pub fn run(args: MergeArgs) -> crate::Result<()> {
    let is_tile = |f: &PathBuf| f.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    let tiles = is_tile(&args.files[0]);
    if let Some(f) = args.files.iter().find(|f| is_tile(f) != tiles) {
        return Err(bad(
            f,
            "is of another kind than the first part (give only mc summaries or only map tiles)",
        )
        .into());
    }
    if tiles {
        merge_tiles(&args)
    } else {
        merge_mc(&args)
    }
}

fn merge_mc(args: &MergeArgs) -> crate::Result<()> {
    if let Some(o) = &args.output {
        output::check_output("--output", o, &["png", "svg", "json"])?;
    }
    let shards = args
        .files
        .iter()
        .map(|f| read_part::<McShard>(f, MC_SHARD_KIND, "an mc shard"))
        .collect::<Result<Vec<_>, _>>()?;
    let total = merge_shards(&shards).map_err(|e| refuse(&args.files, e))?;
    let head = &shards[0];
    warn_engines(shards.iter().map(|s| s.engine.as_str()));
    let meta = Meta {
        file: head.config.clone(),
        keys: head.uncertain.clone(),
        seed: head.inputs.seed,
        n: head.inputs.n,
        wob: head.inputs.wob,
        objective: head.inputs.objective,
        spots: None,
    };
    if let Some(o) = &args.output {
        if o.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            let whole = McShard::whole(head, &total);
            output::write_json(o, &serde_json::to_value(&whole).expect("plain data"))?;
        } else {
            mc::write_histograms(o, &total, &meta)?;
        }
    }
    mc::report(&meta, &total, args.json, args.output.as_ref());
    Ok(())
}

/// A tile's array: its shape and values (float32).
fn read_tile_values(p: &Path) -> Result<(Vec<u64>, Vec<f32>), InputError> {
    let file = crate::inputs::open(p).map_err(|e| bad(p, format!("cannot be read ({e})")))?;
    let npy = npyz::NpyFile::new(std::io::BufReader::new(file))
        .map_err(|e| bad(p, format!("is not an npy file ({e})")))?;
    let shape = npy.shape().to_vec();
    let values = npy
        .into_vec::<f32>()
        .map_err(|e| bad(p, format!("is not an npy array of float32 ({e})")))?;
    Ok((shape, values))
}

fn merge_tiles(args: &MergeArgs) -> crate::Result<()> {
    if let Some(o) = &args.output {
        output::check_output("--output", o, &["png"])?;
    }
    if let Some(d) = &args.data {
        output::check_output("--data", d, &["npy"])?;
    }
    let metas: Vec<PathBuf> = args
        .files
        .iter()
        .map(|f| output::sibling(f, "json"))
        .collect();
    let tiles = metas
        .iter()
        .map(|m| read_part::<MapTile>(m, TILE_KIND, "the metadata of a map tile"))
        .collect::<Result<Vec<_>, _>>()?;
    let order = check_tiles(&tiles).map_err(|e| refuse(&metas, e))?;
    let head = &tiles[order[0]];
    warn_engines(tiles.iter().map(|t| t.engine.as_str()));
    let (ka, la) = (head.inputs.kappa, head.inputs.lambda);
    let (nl, nk) = (la.n as u64, ka.n as u64);
    check_host_memory(
        &format!("the merged map of {nl} x {nk} cases"),
        nl.saturating_mul(nk).saturating_mul(8),
    )?;
    let mut values: Vec<f32> = Vec::new();
    for &p in &order {
        let (shape, v) = read_tile_values(&args.files[p])?;
        tiles[p]
            .verify_values(&shape, &v)
            .map_err(|e| bad(&args.files[p], e))?;
        values.extend(v);
    }
    let stats = Stats::of(&values);
    let meta = MapMeta {
        quantity: head.inputs.quantity,
        kappa: ka,
        rows: "lambda",
        row_axis: la,
        lambda: serde_json::json!(la),
        model: head.model.clone(),
        // The model serialises an infinite gamma as null (JSON has no inf).
        gamma: super::args::gamma_json(
            head.inputs.model["gamma"].as_f64().unwrap_or(f64::INFINITY),
        ),
        engine: &head.engine,
        accuracy: None,
    }
    .json(&stats);
    // One group: image, data and sidecar appear together (render::output).
    let meta_path = output::group(|| {
        if let Some(o) = &args.output {
            let lut = args.colormap.lut();
            let px = render::heatmap(
                &values,
                nk as usize,
                nl as usize,
                &lut,
                ColorScale::fit(&values, false),
            );
            output::write_png(o, &px, nk as u32, nl as u32)?;
        }
        let mut meta_path = None;
        if let Some(d) = &args.data {
            output::write_npy(d, &values, &[nl, nk])?;
            let m = output::sibling(d, "json");
            output::write_json(&m, &meta)?;
            meta_path = Some(m);
        }
        Ok::<_, crate::Error>(meta_path)
    })?;
    let (k_at, l_at) = (
        ka.value(stats.argmax % nk as usize),
        la.value(stats.argmax / nk as usize),
    );
    if args.json {
        outln!(
            "{}",
            json!({"image": args.output, "data": args.data, "metadata": meta_path, "shape": [nl, nk], "quantity": head.inputs.quantity.name(), "min": stats.min, "max": stats.max, "argmax": {"kappa": k_at, "lambda": l_at}, "tiles": tiles.len()})
        );
    } else {
        outln!("merged {} tiles into {nl} x {nk}: min {:.6}, max {:.6} at kappa = {k_at:.6}, lambda = {l_at:.6}", tiles.len(), stats.min, stats.max);
        for p in [&args.output, &args.data, &meta_path].into_iter().flatten() {
            outln!("wrote {}", p.display());
        }
    }
    Ok(())
}
