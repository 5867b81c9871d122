//! Monte Carlo against independent results: zero spread, a quadrature of the closed form,
//! reproducibility over thread counts and chunkings.

use sweetspot::config::Config;
use sweetspot::engine::cpu::monte_carlo;
use sweetspot::engine::mc::{McJob, McSummary};
use sweetspot::model::{closed_form, Objective, Physical, RockContact};

const BASE: &str = r#"
[hammer]
mass = 12.0
impact_velocity = 9.0
frequency = 25.0
[bit]
modulus = 210e9
density = 7850.0
area = 4.5e-3
[rock]
modulus = 60e9
density = 2650.0
area = 7.5e-2
specific_energy = 2.5e8
[interface]
law = "power"
stiffness_ref = 4e9
wob_ref = 8e3
exponent = 0.7
"#;

fn job(text: &str, n: u64, seed: u64) -> McJob {
    let c = Config::parse("t.toml", text).unwrap();
    McJob::new(c.space(), c.wob_ref().unwrap(), seed, n)
}

fn same(a: &McSummary, b: &McSummary) {
    assert_eq!(a.n, b.n);
    assert_eq!(a.eta_hist, b.eta_hist);
    for q in 0..5 {
        assert_eq!(a.stats(q), b.stats(q), "quantity {q}");
        assert_eq!(a.quantities[q].sketch, b.quantities[q].sketch);
    }
}

#[test]
fn without_distributions_every_statistic_is_the_point_value() {
    let j = job(BASE, 10_000, 1);
    let s = monte_carlo(&j, 0..j.blocks());
    // The point value, computed on the literal definitions (P 7, P 11) rather than the fast path.
    let p = Physical {
        hammer_mass: 12.0,
        impact_velocity: 9.0,
        bit_modulus: 210e9,
        bit_density: 7850.0,
        bit_area: 4.5e-3,
        rock_modulus: 60e9,
        rock_density: 2650.0,
        rock: RockContact::Column { area: 7.5e-2 },
        stiffness: 4e9,
    }
    .scaled();
    let eta = closed_form(p.kappa, p.lambda).eta;
    let st = s.stats(0);
    assert_eq!(st.std, 0.0);
    assert!((st.mean - eta).abs() < 1e-13, "{} vs {eta}", st.mean);
    for v in [st.p5, st.p10, st.p50, st.p90, st.p95, st.min, st.max] {
        assert_eq!(v, st.mean);
    }
    assert_eq!(s.n, 10_000);
    for q in 1..5 {
        assert_eq!(s.stats(q).std, 0.0);
    }
}

/// The mean of eta over E_r ~ U(40, 80) GPa is (1/40 GPa) * integral of eta(kappa, lambda(E_r)),
/// computed here by composite Simpson on 2000 panels from the closed form through the literal
/// definitions (its error, O(h^4), is far below the Monte Carlo's). The Monte Carlo mean must lie
/// within 5 standard errors (std/sqrt n, with the sample std) of it.
#[test]
fn mean_over_a_uniform_input_converges_to_the_integral() {
    let text = BASE.replace(
        "modulus = 60e9",
        "modulus = { dist = \"uniform\", lo = 40e9, hi = 80e9 }",
    );
    let n = 400_000;
    let j = job(&text, n, 42);
    let s = monte_carlo(&j, 0..j.blocks());
    let eta_at = |e_r: f64| {
        let p = Physical {
            hammer_mass: 12.0,
            impact_velocity: 9.0,
            bit_modulus: 210e9,
            bit_density: 7850.0,
            bit_area: 4.5e-3,
            rock_modulus: e_r,
            rock_density: 2650.0,
            rock: RockContact::Column { area: 7.5e-2 },
            stiffness: 4e9,
        }
        .scaled();
        closed_form(p.kappa, p.lambda).eta
    };
    let (lo, hi, m) = (40e9, 80e9, 2000);
    let h = (hi - lo) / m as f64;
    let mut sum = eta_at(lo) + eta_at(hi);
    for k in 1..m {
        sum += if k % 2 == 1 { 4.0 } else { 2.0 } * eta_at(lo + k as f64 * h);
    }
    let integral_mean = sum * h / 3.0 / (hi - lo);
    let st = s.stats(0);
    let se = st.std / (n as f64).sqrt();
    assert!(st.std > 0.0);
    assert!(
        (st.mean - integral_mean).abs() < 5.0 * se,
        "{} vs {integral_mean} (se {se})",
        st.mean
    );
    // And the energy is eta times the fixed impact energy m V0^2/2 = 486 J, exactly in the mean.
    assert!((s.stats(3).mean / (486.0 * st.mean) - 1.0).abs() < 1e-12);
}

#[test]
fn results_do_not_depend_on_threads_or_chunking() {
    let text = BASE
        .replace(
            "modulus = 60e9",
            "modulus = { dist = \"normal\", mean = 60e9, std = 8e9 }",
        )
        .replace(
            "exponent = 0.7",
            "exponent = { dist = \"triangular\", lo = 0.5, mode = 0.7, hi = 0.9 }",
        )
        .replace(
            "specific_energy = 2.5e8",
            "specific_energy = { dist = \"lognormal\", median = 2.5e8, sigma = 0.3 }",
        );
    // A count that is not a multiple of the block size.
    let j = job(&text, 23 * 4096 + 1234, 7);
    let nb = j.blocks();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| monte_carlo(&j, 0..nb))
    };
    let one = run(1);
    for t in [2, 3, 5] {
        same(&one, &run(t));
    }
    for chunk in [1u64, 3, 7, 16] {
        let mut acc = j.empty_summary();
        let mut b = 0;
        while b < nb {
            acc.merge(&monte_carlo(&j, b..(b + chunk).min(nb)));
            b += chunk;
        }
        same(&one, &acc);
    }
    // Shards merged in any order.
    let mut parts: Vec<McSummary> = (0..4)
        .map(|i| monte_carlo(&j, j.shard_blocks(i, 4)))
        .collect();
    parts.reverse();
    let mut acc = j.empty_summary();
    parts.iter().for_each(|p| acc.merge(p));
    same(&one, &acc);
    assert_eq!(one.n + one.nonfinite, 23 * 4096 + 1234);
}

#[test]
fn another_seed_gives_other_samples() {
    let text = BASE.replace(
        "modulus = 60e9",
        "modulus = { dist = \"uniform\", lo = 40e9, hi = 80e9 }",
    );
    let (a, b) = (job(&text, 50_000, 1), job(&text, 50_000, 2));
    assert_ne!(
        monte_carlo(&a, 0..a.blocks()).stats(0).mean,
        monte_carlo(&b, 0..b.blocks()).stats(0).mean
    );
}

/// The block kernel (tiles, eight-lane sums, vector buckets) against the plainest path: each
/// sample drawn alone (`Space::draw`), its groups from `Rig::groups` and eta from the model's
/// closed form, reduced one by one in index order. Counts, extremes and the kappa and lambda
/// sketches (the same formulas) must match exactly; the moments to rounding (the sums run in
/// another order), the eta sketch and histogram but for the rare sample whose eta the two
/// closed forms round to either side of a bucket edge.
#[test]
fn block_kernel_agrees_with_sample_by_sample_reduction() {
    use sweetspot::analysis::stats::{sketch_bucket, Sketch};
    let text = BASE
        .replace(
            "modulus = 60e9",
            "modulus = { dist = \"normal\", mean = 60e9, std = 8e9 }",
        )
        .replace(
            "density = 2650.0",
            "density = { dist = \"triangular\", lo = 2600.0, mode = 2650.0, hi = 2700.0 }",
        )
        .replace(
            "impact_velocity = 9.0",
            "impact_velocity = { dist = \"normal\", mean = 9.0, std = 0.3 }",
        )
        .replace(
            "specific_energy = 2.5e8",
            "specific_energy = { dist = \"lognormal\", median = 2.5e8, sigma = 0.3 }",
        );
    let n = 3 * 4096 + 77;
    let j = job(&text, n, 11);
    let s = monte_carlo(&j, 0..j.blocks());
    let space = &j.space;
    let mut v = space.base.clone();
    let (mut kappa_sk, mut lambda_sk, mut eta_sk) =
        (Sketch::default(), Sketch::default(), Sketch::default());
    let (mut sum_eta, mut lo, mut hi) = (0.0, [f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for i in 0..n {
        space.draw(j.key(), i, 0, &mut v);
        let g = space.rig(&v).groups(space.stiffness(&v, j.wob));
        let eta = closed_form(g.kappa, g.lambda).eta;
        kappa_sk.counts[sketch_bucket(g.kappa)] += 1;
        lambda_sk.counts[sketch_bucket(g.lambda)] += 1;
        eta_sk.counts[sketch_bucket(eta)] += 1;
        sum_eta += eta;
        for (q, x) in [g.kappa, g.lambda].into_iter().enumerate() {
            lo[q] = lo[q].min(x);
            hi[q] = hi[q].max(x);
        }
    }
    assert_eq!((s.n, s.nonfinite), (n, 0));
    assert_eq!(s.quantities[1].sketch, kappa_sk);
    assert_eq!(s.quantities[2].sketch, lambda_sk);
    for q in 0..2 {
        assert_eq!(s.quantities[q + 1].min, lo[q]);
        assert_eq!(s.quantities[q + 1].max, hi[q]);
    }
    let mean = sum_eta / n as f64;
    assert!(
        (s.stats(0).mean / mean - 1.0).abs() < 1e-12,
        "{} vs {mean}",
        s.stats(0).mean
    );
    let moved: u64 = s.quantities[0]
        .sketch
        .counts
        .iter()
        .zip(&eta_sk.counts)
        .map(|(a, b)| a.abs_diff(*b))
        .sum();
    assert!(moved <= 4, "{moved} eta samples in other buckets");
    assert_eq!(s.eta_hist.counts.iter().sum::<u64>(), n);
}

/// Every instruction-set path of the block kernel (AVX-512, AVX2, plain, those this CPU has)
/// gives the same bits: no fused multiply-add is introduced, so a run does not depend on the
/// machine it ran on (shards may run on different CPUs).
#[test]
fn every_instruction_set_gives_the_same_summary() {
    use sweetspot::engine::cpu::monte_carlo_on;
    use sweetspot::engine::lanes::DetectedIsa;
    let text = BASE
        .replace(
            "modulus = 60e9",
            "modulus = { dist = \"normal\", mean = 60e9, std = 8e9 }",
        )
        .replace(
            "exponent = 0.7",
            "exponent = { dist = \"triangular\", lo = 0.5, mode = 0.7, hi = 0.9 }",
        )
        .replace(
            "specific_energy = 2.5e8",
            "specific_energy = { dist = \"lognormal\", median = 2.5e8, sigma = 0.3 }",
        );
    let j = job(&text, 5 * 4096 + 333, 3);
    let isas = DetectedIsa::available();
    assert!(isas.contains(&DetectedIsa::plain()));
    let want = monte_carlo_on(DetectedIsa::plain(), &j, 0..j.blocks());
    for isa in isas {
        let got = monte_carlo_on(isa, &j, 0..j.blocks());
        same(&want, &got);
        for q in 0..5 {
            assert_eq!(
                want.quantities[q].s1, got.quantities[q].s1,
                "{isa:?} quantity {q}"
            );
            assert_eq!(
                want.quantities[q].s2, got.quantities[q].s2,
                "{isa:?} quantity {q}"
            );
        }
    }
}

/// Each input made uncertain on its own moves the quantities it enters, by exactly the amounts
/// the scalar path gives (the kernel computes a part of the groups once per tile when none of
/// its inputs is uncertain: this checks that no uncertain input is taken for a fixed one).
#[test]
fn each_uncertain_input_moves_what_it_enters() {
    let with_threshold = BASE.replace(
        "specific_energy = 2.5e8",
        "specific_energy = 2.5e8\nthreshold = 20.0",
    );
    let with_hole = with_threshold.replace("area = 7.5e-2", "area = 7.5e-2\nhole_area = 1.04e-2");
    let cases: [(&str, &str, &str); 14] = [
        (
            "mass = 12.0",
            "mass = { dist = \"uniform\", lo = 10.0, hi = 14.0 }",
            "",
        ),
        (
            "impact_velocity = 9.0",
            "impact_velocity = { dist = \"uniform\", lo = 8.0, hi = 10.0 }",
            "",
        ),
        (
            "frequency = 25.0",
            "frequency = { dist = \"uniform\", lo = 20.0, hi = 30.0 }",
            "",
        ),
        (
            "modulus = 210e9",
            "modulus = { dist = \"uniform\", lo = 190e9, hi = 230e9 }",
            "",
        ),
        (
            "density = 7850.0",
            "density = { dist = \"uniform\", lo = 7700.0, hi = 8000.0 }",
            "",
        ),
        (
            "area = 4.5e-3",
            "area = { dist = \"uniform\", lo = 4e-3, hi = 5e-3 }",
            "",
        ),
        (
            "area = 4.5e-3",
            "area = { dist = \"uniform\", lo = 4e-3, hi = 5e-3 }",
            "hole",
        ),
        (
            "modulus = 60e9",
            "modulus = { dist = \"uniform\", lo = 50e9, hi = 70e9 }",
            "",
        ),
        (
            "density = 2650.0",
            "density = { dist = \"uniform\", lo = 2600.0, hi = 2700.0 }",
            "",
        ),
        (
            "area = 7.5e-2",
            "area = { dist = \"uniform\", lo = 6e-2, hi = 9e-2 }",
            "",
        ),
        (
            "specific_energy = 2.5e8",
            "specific_energy = { dist = \"uniform\", lo = 2e8, hi = 3e8 }",
            "",
        ),
        (
            "threshold = 20.0",
            "threshold = { dist = \"uniform\", lo = 10.0, hi = 30.0 }",
            "",
        ),
        (
            "hole_area = 1.04e-2",
            "hole_area = { dist = \"uniform\", lo = 1e-2, hi = 1.1e-2 }",
            "hole",
        ),
        (
            "stiffness_ref = 4e9",
            "stiffness_ref = { dist = \"uniform\", lo = 3e9, hi = 5e9 }",
            "",
        ),
    ];
    for (from, to, variant) in cases {
        let base = if variant == "hole" {
            &with_hole
        } else {
            &with_threshold
        };
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        let n = 3000;
        let j = job(&text, n, 5);
        let s = monte_carlo(&j, 0..j.blocks());
        let space = &j.space;
        let mut v = space.base.clone();
        let (mut lo, mut hi) = ([f64::INFINITY; 5], [f64::NEG_INFINITY; 5]);
        for i in 0..n {
            space.draw(j.key(), i, 0, &mut v);
            let p = space.point(&v, j.wob, j.objective);
            for (q, x) in [p.eta, p.kappa, p.lambda, p.energy, p.rop]
                .into_iter()
                .enumerate()
            {
                lo[q] = lo[q].min(x);
                hi[q] = hi[q].max(x);
            }
        }
        assert_eq!(s.n, n, "{to}");
        for q in 0..5 {
            let (a, b) = (&s.quantities[q], (lo[q], hi[q]));
            if q == 1 || q == 2 {
                // kappa and lambda: the same functions on the same draws, bit for bit.
                assert_eq!((a.min, a.max), b, "{to}: quantity {q}");
            } else {
                // Through eta: the vector closed form is within a few ulps of the scalar one.
                for (x, y) in [(a.min, b.0), (a.max, b.1)] {
                    assert!(
                        (x - y).abs() <= 1e-12 * y.abs(),
                        "{to}: quantity {q}: {x} vs {y}"
                    );
                }
            }
            assert!(hi[q] >= lo[q]);
        }
    }
}

/// BASE with the rock column replaced by a half-space of 6 buttons of 5 mm, nu = 0.25.
fn half_space_base() -> String {
    BASE.replacen(
        "area = 7.5e-2\n",
        "contact = \"half-space\"\nbuttons = 6\nbutton_radius = 5e-3\npoisson = 0.25\n",
        1,
    )
}

#[test]
fn eta_frag_objective_gives_rop_from_eta_frag_by_hand() {
    // A fixed rig on a half-space (nothing uncertain): kappa and lambda from the literal
    // definitions (P 7, P 11; Z_r = N Lysmer dashpots, docs/model.md §9.2), eta_frag from the
    // closed form, then energy = eta_frag m_h V0^2/2 and ROP = 3600 f energy/(SE A_hole) with
    // the hole the bit's area (docs/model.md §10).
    let c = Config::parse("t.toml", &half_space_base()).unwrap();
    let j = McJob::with_objective(c.space(), 8e3, 1, 5000, Objective::EtaFrag);
    let s = monte_carlo(&j, 0..j.blocks());
    let rock = RockContact::HalfSpace {
        buttons: 6.0,
        button_radius: 5e-3,
        poisson: 0.25,
    };
    let p = Physical {
        hammer_mass: 12.0,
        impact_velocity: 9.0,
        bit_modulus: 210e9,
        bit_density: 7850.0,
        bit_area: 4.5e-3,
        rock_modulus: 60e9,
        rock_density: 2650.0,
        rock,
        stiffness: 4e9, // K_ref at wob_ref = 8e3
    }
    .scaled();
    let case = closed_form(p.kappa, p.lambda);
    let energy = case.eta_frag * 0.5 * 12.0 * 81.0;
    let rop = 3600.0 * 25.0 * energy / (2.5e8 * 4.5e-3);
    let want = [case.eta_frag, p.kappa, p.lambda, energy, rop];
    assert_eq!(s.n, 5000);
    for (q, w) in want.into_iter().enumerate() {
        let st = s.stats(q);
        assert_eq!(st.std, 0.0, "quantity {q}");
        assert!(
            (st.mean / w - 1.0).abs() < 1e-12,
            "quantity {q}: {} vs {w}",
            st.mean
        );
    }
    // The paper's objective on the same job differs by the radiated part exactly.
    let eta = monte_carlo(&McJob::new(c.space(), 8e3, 1, 5000), 0..1);
    let st = eta.stats(0);
    assert!((st.mean - case.eta).abs() < 1e-12 && case.eta > case.eta_frag + 1e-3);
}

#[test]
fn eta_frag_statistics_follow_the_samples_on_every_instruction_set() {
    // Uncertain rock on a half-space: the block kernel's eta_frag, energy and ROP against the
    // scalar model sample by sample, and the same bits on every instruction-set path.
    use sweetspot::engine::cpu::monte_carlo_on;
    use sweetspot::engine::lanes::DetectedIsa;
    let text = half_space_base()
        .replace(
            "modulus = 60e9",
            "modulus = { dist = \"normal\", mean = 60e9, std = 8e9 }",
        )
        .replace(
            "stiffness_ref = 4e9",
            "stiffness_ref = { dist = \"uniform\", lo = 3e9, hi = 5e9 }",
        );
    let c = Config::parse("t.toml", &text).unwrap();
    let n = 2 * 4096 + 99;
    let j = McJob::with_objective(c.space(), 8e3, 9, n, Objective::EtaFrag);
    let want = monte_carlo_on(DetectedIsa::plain(), &j, 0..j.blocks());
    for isa in DetectedIsa::available() {
        same(&want, &monte_carlo_on(isa, &j, 0..j.blocks()));
    }
    let space = &j.space;
    let mut v = space.base.clone();
    let mut sums = [0.0; 5];
    for i in 0..n {
        space.draw(j.key(), i, 0, &mut v);
        let p = space.point(&v, j.wob, Objective::EtaFrag);
        for (s, x) in sums
            .iter_mut()
            .zip([p.eta_frag, p.kappa, p.lambda, p.energy, p.rop])
        {
            *s += x;
        }
    }
    for (q, s) in sums.iter().enumerate() {
        let mean = s / n as f64;
        let got = want.stats(q).mean;
        assert!(
            (got / mean - 1.0).abs() < 1e-12,
            "quantity {q}: {got} vs {mean}"
        );
    }
}

/// `McSummary::push` (one sample at a time, for `mc --at sweet-spot`) reduces what the block
/// kernel reduces: the same count, kappa and lambda sketches, minima and maxima, and means
/// within rounding (the kernel's eta comes from the vector lanes).
#[test]
fn pushing_samples_one_by_one_agrees_with_the_block_kernel() {
    let text = BASE
        .replace(
            "modulus = 60e9",
            "modulus = { dist = \"normal\", mean = 60e9, std = 8e9 }",
        )
        .replace(
            "impact_velocity = 9.0",
            "impact_velocity = { dist = \"normal\", mean = 9.0, std = 0.3 }",
        );
    let n = 4096 + 123;
    let j = job(&text, n, 5);
    let s = monte_carlo(&j, 0..j.blocks());
    let mut p = j.empty_summary();
    let mut v = j.space.base.clone();
    for i in 0..n {
        j.space.draw(j.key(), i, 0, &mut v);
        let w = j.space.point(&v, j.wob, Objective::Eta);
        p.push([w.eta, w.kappa, w.lambda, w.energy, w.rop]);
    }
    p.push([f64::NAN, 1.0, 1.0, 1.0, 1.0]);
    assert_eq!((p.n, p.nonfinite), (n, 1));
    for q in [1, 2] {
        assert_eq!(p.quantities[q].sketch, s.quantities[q].sketch, "{q}");
        assert_eq!(p.quantities[q].min, s.quantities[q].min);
        assert_eq!(p.quantities[q].max, s.quantities[q].max);
    }
    for q in 0..5 {
        let (a, b) = (p.stats(q), s.stats(q));
        assert!((a.mean / b.mean - 1.0).abs() < 1e-12, "{q}: {a:?} vs {b:?}");
        assert!((a.std - b.std).abs() <= 1e-8 * b.std, "{q}: {a:?} vs {b:?}");
    }
    assert_eq!(p.eta_hist.counts.iter().sum::<u64>(), n);
}
