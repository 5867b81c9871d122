//! `sweetspot adapters`: every wgpu adapter, with what matters to the engine.

use clap::Args;
use serde_json::json;

use crate::engine::gpu::context;

#[derive(Debug, Args)]
pub struct AdaptersArgs {
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn report(a: &wgpu::Adapter) -> serde_json::Value {
    let info = a.get_info();
    let l = a.limits();
    let f = a.features();
    json!({
        "name": info.name,
        "backend": format!("{:?}", info.backend),
        "device_type": format!("{:?}", info.device_type),
        "driver": info.driver,
        "driver_info": info.driver_info,
        "vendor": info.vendor,
        "device": info.device,
        "shader_f64": f.contains(wgpu::Features::SHADER_F64),
        "timestamp_query": f.contains(wgpu::Features::TIMESTAMP_QUERY),
        "auto_takes_it": context::is_real_gpu(info.device_type),
        "limits": {
            "max_compute_workgroups_per_dimension": l.max_compute_workgroups_per_dimension,
            "max_compute_invocations_per_workgroup": l.max_compute_invocations_per_workgroup,
            "max_storage_buffer_binding_size": l.max_storage_buffer_binding_size,
            "max_buffer_size": l.max_buffer_size,
            "max_texture_dimension_2d": l.max_texture_dimension_2d,
        },
    })
}

pub fn run(args: AdaptersArgs) -> crate::Result<()> {
    context::check_backend_env()?;
    let mut found = context::adapters(true);
    context::sort(&mut found);
    let reports: Vec<serde_json::Value> = found.iter().map(report).collect();
    if args.json {
        outln!("{}", json!({ "adapters": reports }));
        return Ok(());
    }
    if reports.is_empty() {
        outln!("no adapter found; {}", context::DRIVER_HINT);
        return Ok(());
    }
    let mib = |v: &serde_json::Value| v.as_u64().unwrap_or(0) as f64 / (1u64 << 20) as f64;
    for (i, r) in reports.iter().enumerate() {
        let l = &r["limits"];
        outln!(
            "{i}: {} [{} {}] driver {} {}",
            r["name"].as_str().unwrap_or(""),
            r["backend"].as_str().unwrap_or(""),
            r["device_type"].as_str().unwrap_or(""),
            r["driver"].as_str().unwrap_or(""),
            r["driver_info"].as_str().unwrap_or(""),
        );
        outln!(
            "   f64 {}, timestamp queries {}, --backend auto {}",
            yes(&r["shader_f64"]),
            yes(&r["timestamp_query"]),
            if r["auto_takes_it"].as_bool() == Some(true) {
                "takes it"
            } else {
                "skips it (software or unknown type; --backend gpu takes it)"
            }
        );
        outln!(
            "   workgroups/dim {}, invocations/workgroup {}, storage binding {:.0} MiB, buffer {:.0} MiB, texture 2D {}",
            l["max_compute_workgroups_per_dimension"],
            l["max_compute_invocations_per_workgroup"],
            mib(&l["max_storage_buffer_binding_size"]),
            mib(&l["max_buffer_size"]),
            l["max_texture_dimension_2d"],
        );
    }
    Ok(())
}

fn yes(v: &serde_json::Value) -> &'static str {
    if v.as_bool() == Some(true) {
        "yes"
    } else {
        "no"
    }
}
