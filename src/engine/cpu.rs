//! The CPU engine: every kernel on all cores with rayon, in f64.
//! Each function here is the twin of the shader of the same name in shaders/.

use rayon::prelude::*;

use super::{Backend, Batch, Cases, Engine, EngineError};
use crate::model::{self, Law};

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
        if batch.model.uses_closed_form() {
            closed_form(batch, &mut out);
        } else {
            transient(batch, &mut out);
        }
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

/// Twin of shaders/transient.wgsl (to come): the time-stepped solver of `batch.model` for
/// every case. The incident wave's node table is built once per batch (once per row when the
/// rows sweep the pulse parameter) and shared by all cases; each case keeps only its fixed-size
/// solver state (plus, with multiple reflections, a per-thread ring buffer reused across cases).
pub fn transient(batch: &Batch, out: &mut [f32]) {
    let m = &batch.model;
    let q = batch.quantity;
    let eval = |kappa: f64, lambda: f64, inc: &model::Incident, ring: &mut Vec<f64>| -> f32 {
        let law = Law {
            kappa,
            lambda,
            gamma: m.gamma,
        };
        let v = match m.bit {
            None => q.of_transient(&model::transient(&law, inc, None)),
            Some(b) => {
                let d = model::reflections::steps_per_trip(b.tau_b, b.steps_per_trip);
                q.of_reflections(&model::reflections(&law, b.tau_b, d, b.stop, ring))
            }
        };
        v as f32
    };
    match &batch.cases {
        Cases::Grid(g) => {
            let kappas = g.kappa.values();
            // Rows: lambda values, or the pulse parameter (then lambda is fixed).
            let incidents: Vec<model::Incident> = match &m.pulse_axis {
                Some(_) => (0..g.lambda.n)
                    .into_par_iter()
                    .map(|r| m.pulse.with_parameter(g.lambda.value(r)).incident(m.steps))
                    .collect(),
                None => vec![m.pulse.incident(m.steps)],
            };
            out.par_chunks_mut(g.kappa.n).enumerate().for_each_init(
                Vec::new,
                |ring, (row, line)| {
                    let (lambda, inc) = match &m.pulse_axis {
                        Some(_) => (m.lambda, &incidents[row]),
                        None => (g.lambda.value(row), &incidents[0]),
                    };
                    for (o, &kappa) in line.iter_mut().zip(&kappas) {
                        *o = eval(kappa, lambda, inc, ring);
                    }
                },
            );
        }
        Cases::List(list) => {
            let inc = m.pulse.incident(m.steps);
            out.par_iter_mut()
                .zip(list.par_iter())
                .for_each_init(Vec::new, |ring, (o, c)| {
                    *o = eval(c.kappa, c.lambda, &inc, ring);
                });
        }
    }
}
