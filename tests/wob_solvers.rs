//! `wob` and `mc` beyond the closed form (docs/model.md §2, §7, §8): the elastic hammer's
//! stepped wave, finite gamma, other profiles and the bit length, checked against limits and
//! conservation laws derived for them.

use assert_cmd::Command;
use sweetspot::analysis::sweetspot::rop_curve;
use sweetspot::config::Config;
use sweetspot::model::drilling::{wob_point_with, ElasticHammer};
use sweetspot::model::{transient, Law, Objective, Pulse, Steps};

/// A rig with a rigid hammer of 12 kg on a steel bit of 4.5e-3 m^2; `{HAMMER}` and `{EXTRA}`
/// (after the interface's keys) are filled in by the tests.
const BASE: &str = r#"
[hammer]
{HAMMER}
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
hole_area = 1.04e-2

[interface]
law = "power"
stiffness_ref = 4e9
wob_ref = 8e3
exponent = 0.7
{EXTRA}
[wob]
range = "2e3:40e3:12"
"#;

fn config(hammer: &str, extra: &str) -> Config {
    let text = BASE.replace("{HAMMER}", hammer).replace("{EXTRA}", extra);
    Config::parse("t.toml", &text).unwrap()
}

fn wobs(c: &Config) -> Vec<f64> {
    c.wob_range.as_ref().unwrap().value.values()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The length of a steel hammer of area `area` and mass `mass`.
fn length(mass: f64, area: f64) -> f64 {
    mass / (7850.0 * area)
}

/// A hammer of the bit's impedance (same material, same area) makes a rectangle of duration
/// 2 L_h/c = 2 T* and amplitude F*/2 (docs/model.md §2), the profile `rect:2` normalised to
/// the impact energy: the two configurations give the same ROP curve.
#[test]
fn stepped_piston_of_the_bit_s_impedance_is_the_rectangular_pulse() {
    let l = length(12.0, 4.5e-3);
    let piston = config(&format!("length = {l}\narea = 4.5e-3"), "");
    let mass = 7850.0 * 4.5e-3 * l;
    let rect = config(&format!("mass = {mass}"), "[pulse]\nspec = \"rect:2\"\n");
    let w = wobs(&piston);
    let a = rop_curve(&piston, &w, Objective::Eta).unwrap();
    let b = rop_curve(&rect, &w, Objective::Eta).unwrap();
    for (p, q) in a.iter().zip(&b) {
        assert!(rel(p.kappa, q.kappa) < 1e-14);
        assert!(rel(p.eta, q.eta) < 1e-12, "{} vs {}", p.eta, q.eta);
        assert!(rel(p.rop, q.rop) < 1e-12);
    }
    // And it is not the rigid hammer's curve (the profile matters).
    let rigid = config(&format!("mass = {mass}"), "");
    let c = rop_curve(&rigid, &w, Objective::Eta).unwrap();
    assert!(a.iter().zip(&c).any(|(p, q)| rel(p.eta, q.eta) > 1e-2));
}

/// The elastic hammer's wave from wave theory alone (docs/model.md §2): steps of 2 L_h/c_h,
/// which in T* = m_h c/(E A) is 2/z with z = Z_h/Z; momentum and energy conservation fix the
/// rest. For z > 1 the hammer ends at rest: the impulse int f dtau is m_h V0 (1 in F* T*)
/// and all the impact energy is in the bit. For z <= 1 it leaves after one step at
/// v' = (z - 1)/(z + 1) V0: impulse 2/(1 + z), energy 1 - ((1 - z)/(1 + z))^2 of the impact's.
#[test]
fn the_hammer_s_wave_conserves_momentum_and_energy() {
    let (e, rho, a) = (210e9, 7850.0, 4.5e-3);
    for (he, hrho, ha, hl) in [
        (210e9, 7850.0, 4.5e-3, 0.34),
        (210e9, 7850.0, 9e-3, 0.2),
        (110e9, 4400.0, 6e-3, 0.5), // titanium-like
        (210e9, 7850.0, 2e-3, 0.8),
        (70e9, 2700.0, 3e-3, 1.0), // aluminium-like, z < 1
    ] {
        let h = ElasticHammer {
            length: hl,
            area: ha,
            modulus: he,
            density: hrho,
        };
        let z = h.impedance_ratio(e, rho, a);
        // 2 L_h/c_h over T*, both from their definitions.
        let c = (e / rho).sqrt();
        let t_star = h.mass() * c / (e * a);
        let step = 2.0 * hl / (he / hrho).sqrt() / t_star;
        assert!(rel(step, 2.0 / z) < 1e-12, "z = {z}");
        let inc = Pulse::Stepped { ratio: z }.incident(Steps::default());
        assert!(rel(inc.t[1] - inc.t[0], step) < 1e-9);
        // int f dtau: exact for the piecewise-constant table.
        let impulse: f64 = inc
            .t
            .windows(2)
            .zip(inc.f.windows(2))
            .map(|(t, f)| (t[1] - t[0]) * 0.5 * (f[0] + f[1]))
            .sum();
        let (want_p, want_e) = if z > 1.0 {
            (1.0, 1.0)
        } else {
            (2.0 / (1.0 + z), 1.0 - ((1.0 - z) / (1.0 + z)).powi(2))
        };
        assert!(rel(-impulse, want_p) < 1e-12, "z = {z}: {impulse}");
        // Energy in units of m_h V0^2 (impact energy 1/2).
        assert!(rel(2.0 * inc.energy(), want_e) < 1e-12, "z = {z}");
        // The energy balance of the blow (docs/model.md §5): what the wave brings is delivered
        // or reflected, with a finite gamma (the analytic tail empties the interface).
        for (kappa, lambda, gamma) in [(0.3, 0.1, 3.0), (2.0, 0.4, 1.5), (30.0, 1.2, 10.0)] {
            let t = transient(
                &Law {
                    kappa,
                    lambda,
                    gamma,
                },
                &inc,
                None,
            );
            assert!((t.eta + t.eta_refl - want_e).abs() < 1e-10, "z = {z}");
            assert!((t.incident - want_e).abs() < 1e-12);
            assert!((t.eta_frag - t.interface_work).abs() < 1e-9);
        }
    }
}

/// gamma -> inf: the elastic recovery vanishes as 1/gamma, and the time-stepped solver
/// (within its accuracy 1e-6) approaches the closed form of the rigid hammer (docs/model.md §3).
#[test]
fn finite_gamma_approaches_the_closed_form() {
    let closed = config("mass = 12.0", "");
    let w = wobs(&closed);
    let cf = rop_curve(&closed, &w, Objective::Eta).unwrap();
    let mut last = f64::INFINITY;
    for gamma in [3.0, 30.0, 300.0, 3e4] {
        let c = config("mass = 12.0", &format!("gamma = {gamma}\n"));
        let p = rop_curve(&c, &w, Objective::Eta).unwrap();
        let d = p
            .iter()
            .zip(&cf)
            .map(|(a, b)| rel(a.eta, b.eta))
            .fold(0.0, f64::max);
        assert!(d < last, "gamma = {gamma}: {d} after {last}");
        // O(1/gamma): a tenfold gamma at least 5x closer, until the solver's 1e-6.
        if gamma > 3.0 && gamma < 1e4 {
            assert!(d < last / 5.0, "gamma = {gamma}: {d} after {last}");
        }
        last = d;
    }
    assert!(last < 1e-4, "{last}");
}

/// gamma = inf and the exp pulse written out are the paper's case: the closed form, bit for
/// bit the curve of model::drilling (the closed form at each WOB).
#[test]
fn gamma_inf_and_the_exp_pulse_are_the_closed_form_wob() {
    let plain = config("mass = 12.0", "");
    let spelled = config("mass = 12.0", "gamma = inf\n[pulse]\nspec = \"exp\"\n");
    assert!(spelled.physics.is_none());
    let w = wobs(&plain);
    let a = rop_curve(&plain, &w, Objective::Eta).unwrap();
    let b = rop_curve(&spelled, &w, Objective::Eta).unwrap();
    assert_eq!(a, b);
    let space = plain.space();
    let rig = space.rig(&space.base);
    let law = space.law(&space.base);
    for (p, &wob) in a.iter().zip(&w) {
        assert_eq!(*p, wob_point_with(&rig, &law, wob, Objective::Eta));
    }
    // The command line too: the same JSON.
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, hammer: &str, extra: &str| {
        let path = dir.path().join(name);
        std::fs::write(
            &path,
            BASE.replace("{HAMMER}", hammer).replace("{EXTRA}", extra),
        )
        .unwrap();
        let out = Command::cargo_bin("sweetspot")
            .unwrap()
            .args(["wob", "--json", "--mc", "50", "--config"])
            .arg(&path)
            .assert()
            .success();
        out.get_output().stdout.clone()
    };
    assert_eq!(
        run("a.toml", "mass = 12.0", ""),
        run(
            "b.toml",
            "mass = 12.0",
            "gamma = inf\n[pulse]\nspec = \"exp\"\n"
        )
    );
}

/// A bit length runs multiple reflections (docs/model.md §8): a very long bit delivers the
/// first pass plus what the later passes add: at least the single pass's eta (less the exp
/// tail beyond the first round trip, e^-2tau_b = 8e-6 of the energy for this 1 m bit,
/// tau_b = 5.9). Every eta stays within [0, 1].
#[test]
fn a_bit_length_runs_the_reflections_solver() {
    let one = config("mass = 12.0", "");
    let w = wobs(&one);
    let single = rop_curve(&one, &w, Objective::Eta).unwrap();
    let text = BASE
        .replace("{HAMMER}", "mass = 12.0")
        .replace("{EXTRA}", "")
        .replace("area = 4.5e-3", "area = 4.5e-3\nlength = 1.0");
    let c = Config::parse("t.toml", &text).unwrap();
    let multi = rop_curve(&c, &w, Objective::Eta).unwrap();
    for (m, s) in multi.iter().zip(&single) {
        assert!((0.0..=1.0 + 1e-6).contains(&m.eta), "{}", m.eta);
        assert!(m.eta >= s.eta - 1e-5, "{} < {}", m.eta, s.eta);
    }
}

/// An elastic hammer on a bit of finite length runs the reflections solver with the bar at
/// the top (docs/model.md §8): the first pass is the single pass of its stepped wave, so the
/// total is at least the single pass's eta (less the staircase's tail beyond the first round
/// trip: with z = A_h/A = 4/3 each step is R = 1/7 of the one before, 2/z = 1.5 T* long, and
/// what is left after tau_b = 5.9 T* is below 1e-6 of the energy) and at most 1. A stepped:z
/// [pulse] on the rig's hammer mass is the same hammer.
#[test]
fn an_elastic_hammer_with_a_bit_length_runs_the_reflections_solver() {
    let piston = format!("length = {}\narea = 6e-3", length(12.0, 6e-3));
    let one = config(&piston, "");
    let w = wobs(&one);
    let single = rop_curve(&one, &w, Objective::Eta).unwrap();
    let text = BASE
        .replace("{HAMMER}", &piston)
        .replace("{EXTRA}", "")
        .replace("area = 4.5e-3", "area = 4.5e-3\nlength = 1.0");
    let c = Config::parse("t.toml", &text).unwrap();
    let multi = rop_curve(&c, &w, Objective::Eta).unwrap();
    let mut gained = 0.0f64;
    for (m, s) in multi.iter().zip(&single) {
        assert!((0.0..=1.0 + 1e-6).contains(&m.eta), "{}", m.eta);
        assert!(m.eta >= s.eta - 1e-6, "{} < {}", m.eta, s.eta);
        gained = gained.max(m.eta - s.eta);
    }
    assert!(gained > 1e-3, "the later passes deliver: {gained}");
    let text = BASE
        .replace("{HAMMER}", "mass = 12.0")
        .replace(
            "{EXTRA}",
            "[pulse]\nspec = \"stepped:1.3333333333333333\"\n",
        )
        .replace("area = 4.5e-3", "area = 4.5e-3\nlength = 1.0");
    let stepped = Config::parse("t.toml", &text).unwrap();
    let same = rop_curve(&stepped, &w, Objective::Eta).unwrap();
    for (a, b) in same.iter().zip(&multi) {
        assert!((a.eta - b.eta).abs() < 1e-12, "{} {}", a.eta, b.eta);
    }
}

/// `mc` on the solver path: with no distribution every sample is the nominal case (std 0,
/// the mean the nominal eta), and with distributions the mean is that of Space::point over
/// the same draws.
#[test]
fn monte_carlo_on_the_solver_is_the_mean_of_the_points() {
    use sweetspot::engine::mc::McJob;
    use sweetspot::sample::rng::seed_key;
    let l = length(12.0, 6e-3);
    let c = config(
        &format!(
            "length = {{ dist = \"uniform\", lo = {}, hi = {} }}\narea = 6e-3",
            0.9 * l,
            1.1 * l
        ),
        "gamma = { dist = \"uniform\", lo = 2.0, hi = 8.0 }\n",
    );
    let space = c.space();
    assert_eq!(space.uncertain.len(), 2);
    let n = 300;
    let job = McJob::with_objective(space.clone(), 1e4, 7, n, Objective::Eta);
    let s = sweetspot::engine::cpu::monte_carlo(&job, 0..job.blocks());
    assert_eq!(s.n, n);
    let key = seed_key(7);
    let mut sum = 0.0;
    for i in 0..n {
        let mut v = space.base.clone();
        space.draw(key, i, 0, &mut v);
        sum += space.point(&v, 1e4, Objective::Eta).eta;
    }
    let mean = s.stats(0).mean;
    assert!(
        rel(mean, sum / n as f64) < 1e-12,
        "{mean} vs {}",
        sum / n as f64
    );
    assert!(s.stats(0).std > 0.0);
    // Nothing uncertain: every sample is the nominal point.
    let fixed = config(&format!("length = {l}\narea = 6e-3"), "gamma = 4.0\n");
    let space = fixed.space();
    let job = McJob::with_objective(space.clone(), 1e4, 7, 100, Objective::Eta);
    let s = sweetspot::engine::cpu::monte_carlo(&job, 0..job.blocks());
    let p = space.point(&space.base, 1e4, Objective::Eta);
    assert_eq!(s.stats(0).mean, p.eta);
    assert_eq!(s.stats(0).std, 0.0);
    assert_eq!(s.stats(4).mean, p.rop);
}

/// The commands: `wob --mc` with an elastic piston and finite gamma, `mc --backend gpu` saying
/// that the samples run on the CPU.
#[test]
fn wob_and_mc_run_the_piston_example() {
    let ex = format!("{}/examples/dth_piston.toml", env!("CARGO_MANIFEST_DIR"));
    let out = Command::cargo_bin("sweetspot")
        .unwrap()
        .args(["wob", "--json", "--mc", "40", "--config", &ex])
        .assert()
        .success();
    let j: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let s = &j["mc"]["sweet_spot_wob"];
    let (p10, p50, p90) = (
        s["p10"].as_f64().unwrap(),
        s["p50"].as_f64().unwrap(),
        s["p90"].as_f64().unwrap(),
    );
    assert!(p10 <= p50 && p50 <= p90, "{s}");
    // The nominal sweet spot is the rop_curve's maximum, near the grid's best.
    let c = Config::load("--config", std::path::Path::new(&ex)).unwrap();
    let w = wobs(&c);
    let curve = rop_curve(&c, &w, Objective::Eta).unwrap();
    let best = curve.iter().map(|p| p.rop).fold(0.0, f64::max);
    assert!(j["sweet_spot"]["rop"].as_f64().unwrap() >= best);
    let out = Command::cargo_bin("sweetspot")
        .unwrap()
        .args([
            "mc",
            "--json",
            "-n",
            "200",
            "--backend",
            "gpu",
            "--config",
            &ex,
        ])
        .assert()
        .success();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("an elastic hammer, interface.gamma needs the time-stepped solver")
            && err.contains("run on the CPU engine"),
        "{err}"
    );
}

/// The rigid hammer is the elastic one's limit z -> inf at fixed mass (docs/model.md §2): the
/// staircase's envelope `z/(1+z) R^(tau z/2)` tends to `exp(-tau)`, and eta on the solver to
/// the closed form's, the gap shrinking like 1/z.
#[test]
fn a_stiff_short_hammer_is_the_rigid_hammer() {
    for (kappa, lambda) in [(1.0, 0.2), (0.3, 0.05), (5.0, 0.4)] {
        let cf = sweetspot::model::closed_form(kappa, lambda).eta;
        let law = Law {
            kappa,
            lambda,
            gamma: f64::INFINITY,
        };
        let gap = |z: f64| {
            let inc = Pulse::Stepped { ratio: z }.incident(Steps::default());
            (transient(&law, &inc, None).eta - cf).abs()
        };
        let (g10, g100, g1000) = (gap(10.0), gap(100.0), gap(1000.0));
        assert!(g1000 < 2e-3, "{g1000}");
        assert!(
            g100 / g1000 > 5.0 && g10 / g100 > 5.0,
            "{g10} {g100} {g1000}"
        );
    }
}
