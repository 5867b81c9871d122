//! `sweetspot merge`: joins the parts of sharded runs into exactly what the unsharded run
//! gives: Monte Carlo summaries (`mc --shard I/N -o part.json`, exact merges) or map tiles
//! (`map --shard I/N --data tile.npy`, rows concatenated).

use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::{json, Value as Json};

use super::map::{Stats, TILE_KIND};
use super::mc::{self, Meta, SHARD_KIND};
use crate::engine::mc::{McSummary, SummaryParts};
use crate::render::{self, output, ColorScale, Colormap};
use crate::InputError;

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The parts: mc summaries (FILE.json) or map tiles (FILE.npy, with FILE.json beside each).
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

fn read_json(path: &Path) -> Result<Json, InputError> {
    let text = crate::inputs::read_to_string(path)
        .map_err(|e| bad(path, format!("cannot be read ({e})")))?;
    serde_json::from_str(&text).map_err(|e| bad(path, format!("is not JSON ({e})")))
}

/// Checks that the parts are shards 1..N of one run, each once; returns N.
fn check_cover(parts: &[(PathBuf, Json)]) -> Result<u64, InputError> {
    let count = parts[0].1["shard"][1].as_u64().unwrap_or(0);
    let mut seen = vec![false; count as usize];
    for (p, j) in parts {
        let (i, n) = (
            j["shard"][0].as_u64().unwrap_or(0),
            j["shard"][1].as_u64().unwrap_or(0),
        );
        if n != count || i == 0 || i > n {
            return Err(bad(
                p,
                format!("is shard {i}/{n}, the first part is of {count}"),
            ));
        }
        if std::mem::replace(&mut seen[i as usize - 1], true) {
            return Err(bad(p, format!("shard {i}/{n} is given twice")));
        }
    }
    if let Some(m) = seen.iter().position(|s| !s) {
        return Err(InputError::new(
            "merge",
            format!("{} files", parts.len()),
            format!("shard {}/{count} is missing", m + 1),
        ));
    }
    Ok(count)
}

pub fn run(args: MergeArgs) -> crate::Result<()> {
    let first = &args.files[0];
    let is_tile = first
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    let mut parts = Vec::new();
    for f in &args.files {
        let meta = if is_tile {
            output::sibling(f, "json")
        } else {
            f.clone()
        };
        let j = read_json(&meta)?;
        let want = if is_tile { TILE_KIND } else { SHARD_KIND };
        if j["kind"] != want {
            return Err(bad(
                &meta,
                format!("is not a {want} file (all parts must be of one kind)"),
            )
            .into());
        }
        parts.push((f.clone(), j));
    }
    check_cover(&parts)?;
    if is_tile {
        merge_tiles(&args, parts)
    } else {
        merge_mc(&args, parts)
    }
}

fn merge_mc(args: &MergeArgs, parts: Vec<(PathBuf, Json)>) -> crate::Result<()> {
    if let Some(o) = &args.output {
        output::check_output("--output", o, &["png", "svg", "json"])?;
    }
    let head = &parts[0].1;
    let mut total: Option<McSummary> = None;
    for (p, j) in &parts {
        if j["fingerprint"] != head["fingerprint"] {
            return Err(bad(
                p,
                "comes from another run (configuration, WOB, seed or -n differ)",
            )
            .into());
        }
        let sp: SummaryParts = serde_json::from_value(j["summary"].clone())
            .map_err(|e| bad(p, format!("has a damaged summary ({e})")))?;
        let s = McSummary::from_parts(&sp).ok_or_else(|| bad(p, "has a damaged summary"))?;
        match &mut total {
            None => total = Some(s),
            Some(t) => t.merge(&s),
        }
    }
    let total = total.expect("at least one part");
    let meta = Meta {
        file: head["config"].as_str().unwrap_or("").to_string(),
        keys: serde_json::from_value(head["uncertain"].clone()).unwrap_or_default(),
        seed: head["seed"].as_u64().unwrap_or(0),
        n: head["n"].as_u64().unwrap_or(0),
        wob: head["wob"].as_f64().unwrap_or(f64::NAN),
    };
    if let Some(o) = &args.output {
        if o.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            let mut whole = head.clone();
            whole["shard"] = json!([1, 1]);
            whole["blocks"] = json!([0, meta.n.div_ceil(crate::engine::mc::MC_BLOCK)]);
            whole["summary"] = serde_json::to_value(total.to_parts()).expect("serialisable");
            output::write_json(o, &whole)?;
        } else {
            mc::write_histograms(o, &total, &meta)?;
        }
    }
    mc::report(&meta, &total, args.json, args.output.as_ref());
    Ok(())
}

fn merge_tiles(args: &MergeArgs, mut parts: Vec<(PathBuf, Json)>) -> crate::Result<()> {
    if let Some(o) = &args.output {
        output::check_output("--output", o, &["png"])?;
    }
    if let Some(d) = &args.data {
        output::check_output("--data", d, &["npy"])?;
    }
    parts.sort_by_key(|(_, j)| j["shard"][0].as_u64());
    let head = parts[0].1.clone();
    let (nl, nk) = (
        head["shape"][0].as_u64().unwrap_or(0),
        head["shape"][1].as_u64().unwrap_or(0),
    );
    let mut values: Vec<f32> = Vec::new();
    for (p, j) in &parts {
        for k in ["kappa", "lambda", "quantity", "shape"] {
            if j[k] != head[k] {
                return Err(bad(p, format!("belongs to another map ({k} differs)")).into());
            }
        }
        let rows = (
            j["row_range"][0].as_u64().unwrap_or(0),
            j["row_range"][1].as_u64().unwrap_or(0),
        );
        if rows.0 != values.len() as u64 / nk.max(1) {
            return Err(bad(p, "its rows do not follow the previous tile's").into());
        }
        let file = crate::inputs::open(p).map_err(|e| bad(p, format!("cannot be read ({e})")))?;
        let npy = npyz::NpyFile::new(std::io::BufReader::new(file))
            .map_err(|e| bad(p, format!("is not an npy file ({e})")))?;
        if npy.shape() != [rows.1 - rows.0, nk] {
            return Err(bad(
                p,
                format!(
                    "has shape {:?}, its metadata says {:?}",
                    npy.shape(),
                    [rows.1 - rows.0, nk]
                ),
            )
            .into());
        }
        values.extend(
            npy.into_vec::<f32>()
                .map_err(|e| bad(p, format!("cannot be read ({e})")))?,
        );
    }
    if values.len() as u64 != nl * nk {
        return Err(InputError::new(
            "merge",
            format!("{} tiles", parts.len()),
            "the tiles do not cover the map",
        )
        .into());
    }
    let stats = Stats::of(&values);
    let mut meta = head.clone();
    if let Some(m) = meta.as_object_mut() {
        for k in ["kind", "shard", "row_range"] {
            m.remove(k);
        }
    }
    meta["min"] = json!(stats.min);
    meta["max"] = json!(stats.max);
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
    let axis = |k: &str| -> crate::sample::Axis {
        let a = &head[k];
        crate::sample::Axis::new(
            a["lo"].as_f64().unwrap_or(0.0),
            a["hi"].as_f64().unwrap_or(0.0),
            a["n"].as_u64().unwrap_or(1) as usize,
            a["log"].as_bool().unwrap_or(false),
        )
    };
    let (ka, la) = (axis("kappa"), axis("lambda"));
    let (k_at, l_at) = (
        ka.value(stats.argmax % nk as usize),
        la.value(stats.argmax / nk as usize),
    );
    if args.json {
        outln!(
            "{}",
            json!({"image": args.output, "data": args.data, "metadata": meta_path, "shape": [nl, nk], "quantity": head["quantity"], "min": stats.min, "max": stats.max, "argmax": {"kappa": k_at, "lambda": l_at}, "tiles": parts.len()})
        );
    } else {
        outln!("merged {} tiles into {nl} x {nk}: min {:.6}, max {:.6} at kappa = {k_at:.6}, lambda = {l_at:.6}", parts.len(), stats.min, stats.max);
        for p in [&args.output, &args.data, &meta_path].into_iter().flatten() {
            outln!("wrote {}", p.display());
        }
    }
    Ok(())
}
