//! The CPU engine: every kernel on all cores with rayon, in f64.
//! Each function here is the twin of the shader of the same name in shaders/.

use rayon::prelude::*;

use super::{Backend, Batch, Cases, Engine, EngineError};
use crate::model;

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

/// Twin of shaders/closed_form.wgsl: the closed form of `batch.quantity` for every case.
pub fn closed_form(batch: &Batch, out: &mut [f32]) {
    let q = batch.quantity;
    match &batch.cases {
        Cases::Grid(g) => {
            // The kappa axis is shared by every row: compute its points once.
            let kappas = g.kappa.values();
            out.par_chunks_mut(g.kappa.n)
                .enumerate()
                .for_each(|(row, line)| {
                    let lambda = g.lambda.value(row);
                    for (o, &kappa) in line.iter_mut().zip(&kappas) {
                        *o = q.of(&model::closed_form(kappa, lambda)) as f32;
                    }
                });
        }
        Cases::List(list) => {
            out.par_iter_mut().zip(list.par_iter()).for_each(|(o, c)| {
                *o = q.of(&model::closed_form(c.kappa, c.lambda)) as f32;
            });
        }
    }
}
