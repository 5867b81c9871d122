//! Synthetic measured waves (docs/model.md §12): the model's reflected wave for a known interface, with
//! seeded Gaussian noise on both channels, for tests and demonstrations of `identify`.
//!
//! The record is sampled uniformly, `n` samples over `[-pre, duration - pre]` (the pulse
//! arrives at 0, after a pre-trigger stretch). The "true" incident wave is the profile read at
//! the samples and taken linear between them (a band-limited wave that the samples describe),
//! so the reflected wave of the reference solver (model::transient) is exact for it: the only
//! difference between the synthetic record and the model is the noise.

use super::record::Record;
use crate::model::{reflected_wave, Incident, Law, Pulse, Steps};

/// What to synthesise.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthSpec {
    pub law: Law,
    pub pulse: Pulse,
    /// Number of samples.
    pub samples: usize,
    /// Record length (T*).
    pub duration: f64,
    /// Pre-trigger length before the pulse (T*).
    pub pre: f64,
    /// Noise standard deviation relative to the incident peak, on each channel.
    pub noise: f64,
    pub seed: u64,
}

/// splitmix64 (Steele, Lea & Flood 2014): a small seeded generator, one u64 per call.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on (0, 1): 53 bits, never 0.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal pair by Box-Muller.
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let (u, v) = (self.uniform(), self.uniform());
        let r = (-2.0 * u.ln()).sqrt();
        let a = std::f64::consts::TAU * v;
        (r * a.cos(), r * a.sin())
    }
}

/// The clean waves (noise 0) and the noisy record, in units of T* and F*.
pub fn synth(spec: &SynthSpec) -> (Record, Record) {
    let n = spec.samples.max(2);
    let h = spec.duration / (n - 1) as f64;
    let t: Vec<f64> = (0..n).map(|k| -spec.pre + k as f64 * h).collect();
    // The normalised profile (docs/model.md §2), read at the samples; zero before it arrives.
    let table = spec.pulse.incident(Steps::default());
    let fi: Vec<f64> = t
        .iter()
        .map(|&x| if x < 0.0 { 0.0 } else { table.at(x) })
        .collect();
    let inc = Incident {
        t: t.clone(),
        f: fi.clone(),
    };
    let fr = reflected_wave(&spec.law, &inc);
    let clean = Record { t, fi, fr };
    let sigma = spec.noise * clean.incident_peak();
    let mut rng = SplitMix64(spec.seed);
    let mut noisy = clean.clone();
    for k in 0..n {
        let (a, b) = rng.normal_pair();
        noisy.fi[k] += sigma * a;
        noisy.fr[k] += sigma * b;
    }
    (clean, noisy)
}

/// `t,f_i,f_r` CSV text of a record, every number round-tripping exactly.
pub fn to_csv(r: &Record) -> String {
    let mut s = Vec::with_capacity(r.len() * 64);
    write_csv(r, &mut s).expect("writing to memory");
    String::from_utf8(s).expect("ASCII")
}

/// The CSV of [`to_csv`], line by line into `w` (no copy of the whole text in memory).
pub fn write_csv(r: &Record, w: &mut impl std::io::Write) -> std::io::Result<()> {
    w.write_all(b"t,f_i,f_r\n")?;
    for k in 0..r.len() {
        writeln!(w, "{:e},{:e},{:e}", r.t[k], r.fi[k], r.fr[k])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_known_values_and_normal_moments() {
        // Reference outputs of splitmix64 seeded with 1234567 (the generator's published
        // test vector).
        let mut g = SplitMix64(1234567);
        assert_eq!(g.next_u64(), 6457827717110365317);
        assert_eq!(g.next_u64(), 3203168211198807973);
        // Mean 0 and variance 1 of 2e5 normals, within 5 standard errors.
        let mut g = SplitMix64(7);
        let m = 100_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..m {
            let (a, b) = g.normal_pair();
            s1 += a + b;
            s2 += a * a + b * b;
        }
        let n = 2.0 * m as f64;
        assert!((s1 / n).abs() < 5.0 / n.sqrt());
        // var of x^2 is 2: standard error of the mean square sqrt(2/n).
        assert!((s2 / n - 1.0).abs() < 5.0 * (2.0 / n).sqrt());
    }

    #[test]
    fn clean_record_obeys_the_energy_balance_and_noise_has_its_size() {
        let spec = SynthSpec {
            law: Law {
                kappa: 2.0,
                lambda: 0.3,
                gamma: f64::INFINITY,
            },
            pulse: Pulse::Exp,
            samples: 4001,
            duration: 20.0,
            pre: 1.0,
            noise: 0.02,
            seed: 3,
        };
        let (clean, noisy) = synth(&spec);
        assert_eq!(clean.t[0], -1.0);
        assert!((clean.t[4000] - 19.0).abs() < 1e-12);
        // Before the pulse nothing moves.
        assert!(clean.fi[..200].iter().all(|&v| v == 0.0));
        assert!(clean.fr[..200].iter().all(|&v| v == 0.0));
        // The rigid hammer's incident peak is 1 (energy 1/2 of -exp(-tau)).
        assert!((clean.incident_peak() - 1.0).abs() < 1e-6);
        // Reflected energy below the incident one (the interface and rock take eta > 0).
        let e = |f: &[f64]| f.iter().map(|v| v * v).sum::<f64>();
        assert!(e(&clean.fr) < e(&clean.fi));
        // Noise: standard deviation 0.02 of the peak, to 5 standard errors (var of s^2 is
        // 2 s^4/n).
        let n = clean.len() as f64;
        let var = (0..clean.len())
            .map(|k| (noisy.fr[k] - clean.fr[k]).powi(2))
            .sum::<f64>()
            / n;
        assert!((var / 4e-4 - 1.0).abs() < 5.0 * (2.0 / n).sqrt());
        // Same seed, same record; CSV round trip exact.
        assert_eq!(synth(&spec).1, noisy);
        let back = Record::parse(&to_csv(&noisy), 1.0, 1.0).unwrap();
        assert_eq!(back, noisy);
    }
}
