//! The CPU engine: every kernel on all cores with rayon, in f64.
//! Each function here is the twin of the shader of the same name in shaders/.

use rayon::prelude::*;

use super::lanes::{closed_form_row, Lambdas};
use super::{Backend, Batch, Cases, Engine, EngineError};

/// Runs batches on the rayon thread pool.
#[derive(Debug, Default, Clone)]
pub struct CpuEngine;

impl Engine for CpuEngine {
    fn backend(&self) -> Backend {
        Backend::Cpu
    }

    fn describe(&self) -> String {
        format!("cpu ({} threads)", rayon::current_num_threads())
    }

    fn evaluate(&self, batch: &Batch) -> Result<Vec<f32>, EngineError> {
        let mut out = vec![0f32; batch.len()];
        closed_form(batch, &mut out);
        Ok(out)
    }
}

/// Twin of shaders/closed_form.wgsl: the closed form of `batch.quantity` for every case,
/// in f64 lanes (engine::lanes) rounded to f32.
pub fn closed_form(batch: &Batch, out: &mut [f32]) {
    let q = batch.quantity;
    match &batch.cases {
        Cases::Grid(g) => {
            // The kappa axis is shared by every row: compute its points once.
            let kappas = g.kappa.values();
            out.par_chunks_mut(g.kappa.n)
                .enumerate()
                .for_each(|(row, line)| {
                    closed_form_row(q, &kappas, Lambdas::Row(g.lambda.value(row)), line);
                });
        }
        Cases::List(list) => {
            out.par_chunks_mut(LIST_CHUNK)
                .zip(list.par_chunks(LIST_CHUNK))
                .for_each(|(o, cases)| {
                    let kappas: Vec<f64> = cases.iter().map(|c| c.kappa).collect();
                    let lambdas: Vec<f64> = cases.iter().map(|c| c.lambda).collect();
                    closed_form_row(q, &kappas, Lambdas::Each(&lambdas), o);
                });
        }
    }
}

/// Cases per task for lists.
const LIST_CHUNK: usize = 4096;
