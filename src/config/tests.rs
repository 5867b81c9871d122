//! Configuration parsing: the examples, the schema, and one message per kind of mistake.

use super::*;

const MINIMAL: &str = r#"
[hammer]
mass = 10
impact_velocity = 8.0
frequency = 30.0

[bit]
modulus = 210e9
density = 7850.0
area = 3e-3

[rock]
modulus = 60e9
density = 2700.0
area = 6e-3
specific_energy = 2e8

[interface]
law = "power"
stiffness_ref = 2e9
wob_ref = 1e4
exponent = 0.5

[wob]
range = "1e3:5e4:20"
"#;

fn err(text: &str) -> String {
    Config::parse("t.toml", text).unwrap_err().to_string()
}

/// MINIMAL with `old` replaced by `new` (which must occur).
fn edit(old: &str, new: &str) -> String {
    assert!(MINIMAL.contains(old), "{old}");
    MINIMAL.replacen(old, new, 1)
}

#[test]
fn examples_parse_and_evaluate_with_the_closed_form() {
    for name in ["dth_granite.toml", "paper_fe.toml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples")
            .join(name);
        let c = Config::load("--config", &path).unwrap();
        assert!(c.physics.is_none(), "{name} is the closed form's case");
        assert!(c.wob_range.is_some());
    }
}

#[test]
fn paper_example_reproduces_the_papers_scales() {
    // The paper's FE study has T* = 2e-5 s and F* = 2e5 N (docs/model.md §2, texp).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/paper_fe.toml");
    let c = Config::load("--config", &path).unwrap();
    let s = c.space();
    let rig = s.rig(&s.base);
    let sc = rig.physical(1.0).scaled();
    assert!(
        (sc.time_scale / 2e-5 - 1.0).abs() < 1e-3,
        "{}",
        sc.time_scale
    );
    assert!(
        (sc.force_scale / 2e5 - 1.0).abs() < 1e-3,
        "{}",
        sc.force_scale
    );
}

#[test]
fn minimal_config_has_no_uncertain_inputs_and_integer_mass() {
    let c = Config::parse("t.toml", MINIMAL).unwrap();
    let s = c.space();
    assert!(s.uncertain.is_empty());
    assert_eq!(s.base[space::HAMMER_MASS], 10.0);
    assert!(c.hole_from_bit);
    assert_eq!(s.rig(&s.base).hole_area, 3e-3);
    assert_eq!(c.wob_ref(), Some(1e4));
}

#[test]
fn distributions_are_read_with_their_keys() {
    let c = Config::parse(
        "t.toml",
        &edit(
            "modulus = 60e9",
            "modulus = { dist = \"uniform\", lo = 50e9, hi = 70e9 }",
        ),
    )
    .unwrap();
    let s = c.space();
    assert_eq!(s.uncertain.len(), 1);
    assert_eq!(s.uncertain[0].key, "rock.modulus");
    assert_eq!(s.uncertain[0].slot, space::ROCK_MODULUS);
    assert_eq!(s.base[space::ROCK_MODULUS], 60e9);
}

#[test]
fn unknown_keys_name_key_and_line() {
    let e = err(&edit(
        "frequency = 30.0",
        "frequency = 30.0\nfrequencyy = 3",
    ));
    assert!(
        e.starts_with("t.toml:6: hammer.frequencyy: unknown key"),
        "{e}"
    );
    assert!(e.contains("unknown key"), "{e}");
    let e = err(&format!("{MINIMAL}\n[drill]\nx = 1\n"));
    assert!(e.starts_with("t.toml:27: drill: unknown section"), "{e}");
}

#[test]
fn missing_keys_name_the_key_and_its_section() {
    let e = err(&edit("mass = 10\n", ""));
    assert!(e.starts_with("t.toml:2: hammer.mass (missing)"), "{e}");
    let e = err(&edit("law = \"power\"\n", ""));
    assert!(e.contains("interface.law (missing)"), "{e}");
    let e = err(&MINIMAL.replace("[bit]", "[bitt]"));
    assert!(e.contains("bitt") && e.contains("unknown section"), "{e}");
    let no_rock = MINIMAL.replace(
        "[rock]\nmodulus = 60e9\ndensity = 2700.0\narea = 6e-3\nspecific_energy = 2e8\n",
        "",
    );
    assert!(
        err(&no_rock).contains("[rock] (missing)"),
        "{}",
        err(&no_rock)
    );
}

#[test]
fn wrong_types_name_key_line_and_value() {
    let e = err(&edit("mass = 10", "mass = \"ten\""));
    assert!(e.starts_with("t.toml:3: hammer.mass = \"ten\""), "{e}");
    assert!(e.contains("found a string"), "{e}");
    let e = err(&edit("range = \"1e3:5e4:20\"", "range = 5"));
    assert!(
        e.contains("wob.range = 5") && e.contains("expected a string"),
        "{e}"
    );
    let e = err(&edit("law = \"power\"", "law = 1"));
    assert!(e.contains("interface.law = 1"), "{e}");
    let e = err(&format!("pulse = 3\n{MINIMAL}"));
    assert!(
        e.starts_with("t.toml:1: pulse = 3: expected a section [pulse]"),
        "{e}"
    );
}

#[test]
fn unphysical_values_are_refused() {
    let e = err(&edit("density = 7850.0", "density = -7850.0"));
    assert!(
        e.starts_with("t.toml:9: bit.density = -7850.0: must be greater than 0"),
        "{e}"
    );
    let e = err(&edit("exponent = 0.5", "exponent = 0"));
    assert!(e.contains("interface.exponent = 0"), "{e}");
    let e = err(&edit("area = 6e-3", "area = nan"));
    assert!(e.contains("rock.area = nan: must be finite"), "{e}");
    let e = err(&edit("range = \"1e3:5e4:20\"", "range = \"5e4:1e3:20\""));
    assert!(e.contains("wob.range") && e.contains("reversed"), "{e}");
    let e = err(&edit(
        "modulus = 60e9",
        "modulus = { dist = \"normal\", mean = -1e9, std = 1e9 }",
    ));
    assert!(e.contains("t.toml:13: rock.modulus.mean = -1e9"), "{e}");
    let e = err(&edit(
        "modulus = 60e9",
        "modulus = { dist = \"uniform\", lo = 70e9, hi = 50e9 }",
    ));
    assert!(e.contains("rock.modulus.hi"), "{e}");
    let e = err(&edit(
        "modulus = 60e9",
        "modulus = { dist = \"gauss\", mean = 1 }",
    ));
    assert!(
        e.contains("rock.modulus.dist") && e.contains("unknown distribution"),
        "{e}"
    );
    let e = err(&edit(
        "modulus = 60e9",
        "modulus = { dist = \"normal\", mean = 1e9 }",
    ));
    assert!(
        e.contains("rock.modulus.std") && e.contains("missing"),
        "{e}"
    );
    let e = err(&edit(
        "modulus = 60e9",
        "modulus = { dist = \"normal\", mean = 1e9, std = 1, lo = 3 }",
    ));
    assert!(
        e.contains("rock.modulus.lo") && e.contains("unknown key"),
        "{e}"
    );
}

#[test]
fn syntax_errors_give_the_line() {
    let e = err(&edit("mass = 10", "mass = = 10"));
    assert!(e.starts_with("t.toml:3: TOML syntax: "), "{e}");
    assert!(!e.contains('\n'), "{e}");
}

#[test]
fn table_law_is_validated() {
    let table = "law = \"table\"\npoints = [[1e3, 1e9], [1e4, 3e9], [5e4, 6e9]]";
    let base = edit(
        "law = \"power\"\nstiffness_ref = 2e9\nwob_ref = 1e4\nexponent = 0.5",
        table,
    );
    let c = Config::parse("t.toml", &base).unwrap();
    let s = c.space();
    assert_eq!(s.stiffness(&s.base, 5.5e3), 2e9);
    assert_eq!(c.wob_ref(), None);
    let e = err(&base.replace("[1e4, 3e9]", "[1e4, 0.5e9]"));
    assert!(
        e.contains("interface.points[1][1]") && e.contains("must not decrease"),
        "{e}"
    );
    let e = err(&base.replace("[1e4, 3e9]", "[1e2, 3e9]"));
    assert!(
        e.contains("interface.points[1][0]") && e.contains("increase"),
        "{e}"
    );
    let e = err(&base.replace("[1e4, 3e9]", "[1e4]"));
    assert!(
        e.contains("interface.points[1]") && e.contains("pair"),
        "{e}"
    );
    let e = err(&base.replace("1e3:5e4:20", "1e2:5e4:20"));
    assert!(e.contains("wob.range") && e.contains("table"), "{e}");
    let e = err(&base.replace("law = \"table\"", "law = \"table\"\nexponent = 1"));
    assert!(
        e.contains("interface.exponent") && e.contains("not a key of law"),
        "{e}"
    );
    let e = err(&edit("law = \"power\"", "law = \"linear\""));
    assert!(
        e.contains("interface.law") && e.contains("unknown law"),
        "{e}"
    );
}

#[test]
fn solver_inputs_become_physics_slots() {
    use crate::sample::space::{BIT_DENSITY, BIT_MODULUS, HAMMER_MASS};
    // Each needs the time-stepped or reflections solver: a Physics with its slot.
    for (old, new) in [
        ("area = 3e-3", "area = 3e-3\nlength = 1.2"),
        ("exponent = 0.5", "exponent = 0.5\ngamma = 5"),
        ("[wob]", "[pulse]\nspec = \"rect:2\"\n[wob]"),
    ] {
        let c = Config::parse("t.toml", &edit(old, new)).unwrap();
        let ph = c.physics.as_ref().expect("physics");
        let n = c.params.len();
        if new.contains("length") {
            assert_eq!(ph.bit_length, Some(n - 1));
            assert_eq!(c.params[n - 1].value, Value::Fixed(1.2));
        }
        if new.contains("gamma") {
            assert_eq!(ph.gamma, Some(n - 1));
        }
        if new.contains("rect") {
            assert_eq!(ph.pulse, crate::model::Pulse::Rect { duration: 2.0 });
        }
    }
    // gamma = inf and the exp pulse are the paper's case and the closed form's.
    let c = Config::parse(
        "t.toml",
        &edit(
            "exponent = 0.5",
            "exponent = 0.5\ngamma = inf\n[pulse]\nspec = \"exp\"",
        ),
    )
    .unwrap();
    assert!(c.physics.is_none());
    // (NaN in the unused hole-area slot: compared as text.)
    assert_eq!(
        format!("{:?}", c.space()),
        format!("{:?}", Config::parse("t.toml", MINIMAL).unwrap().space())
    );
    let e = err(&edit("exponent = 0.5", "exponent = 0.5\ngamma = 0.5"));
    assert!(
        e.contains("interface.gamma = 0.5: must be at least 1"),
        "{e}"
    );
    // An elastic hammer: mass rho_h A_h L_h, modulus and density the bit's unless given.
    let c = Config::parse("t.toml", &edit("mass = 10", "length = 0.5\narea = 2e-3")).unwrap();
    let h = c.physics.as_ref().unwrap().hammer.unwrap();
    assert_eq!((h.modulus, h.density), (BIT_MODULUS, BIT_DENSITY));
    assert_eq!(
        c.params[HAMMER_MASS].value,
        Value::Fixed(7850.0 * 2e-3 * 0.5)
    );
    let c = Config::parse(
        "t.toml",
        &edit(
            "mass = 10",
            "length = 0.5\narea = 2e-3\nmodulus = 200e9\ndensity = 7800",
        ),
    )
    .unwrap();
    let v = c.space().base;
    let h = c.physics.as_ref().unwrap().hammer.unwrap();
    assert_eq!((v[h.modulus], v[h.density]), (200e9, 7800.0));
}

#[test]
fn hammer_and_solver_mistakes_name_the_key() {
    for (old, new, want) in [
        (
            "mass = 10",
            "mass = 10\nlength = 0.5\narea = 2e-3",
            "hammer.mass = 10: give either mass",
        ),
        (
            "mass = 10",
            "length = 0.5",
            "hammer.area (missing): required with an elastic hammer",
        ),
        (
            "mass = 10",
            "area = 2e-3",
            "hammer.length (missing): required with an elastic hammer",
        ),
        (
            "mass = 10",
            "mass = 10\nmodulus = 2e11",
            "hammer.modulus = 2e11: belongs to an elastic hammer",
        ),
        (
            "mass = 10",
            "length = 0.5\narea = -1",
            "hammer.area = -1: must be",
        ),
        (
            "mass = 10",
            "length = 0.5\narea = 1e3",
            "hammer.area = 1000: gives the hammer/bit impedance ratio",
        ),
        (
            "[wob]",
            "[pulse]\nspec = \"rect:0\"\n[wob]",
            "pulse.spec = \"rect:0\": the duration D",
        ),
        (
            "[wob]",
            "[pulse]\nspec = \"rect:1:2:4\"\n[wob]",
            "pulse.spec = \"rect:1:2:4\": a sweep",
        ),
        (
            "area = 3e-3",
            "area = 3e-3\nlength = 1.2\n[pulse]\nspec = \"rect:2\"",
            "bit.length = 1.2: multiple reflections need the hammer",
        ),
    ] {
        let e = err(&edit(old, new));
        assert!(e.contains(want), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    let piston = edit("mass = 10", "length = 0.5\narea = 2e-3");
    let e = err(&piston.replace("[wob]", "[pulse]\nspec = \"rect:2\"\n[wob]"));
    assert!(
        e.contains("pulse.spec = \"rect:2\": the elastic hammer"),
        "{e}"
    );
    // An elastic hammer on a bit of finite length: the reflections solver with the bar at
    // the top of the bit (docs/model.md §8), no longer refused.
    let text = piston.replace("area = 3e-3", "area = 3e-3\nlength = 1.2");
    let c = Config::parse("t.toml", &text).unwrap();
    let physics = c.space().physics.expect("beyond the closed form");
    assert!(physics.hammer.is_some() && physics.bit_length.is_some());
}

/// MINIMAL with the column's `area` replaced by a half-space's keys.
fn half_space(keys: &str) -> String {
    edit(
        "area = 6e-3\n",
        &format!("contact = \"half-space\"\n{keys}"),
    )
}

#[test]
fn half_space_lambda_is_the_bit_impedance_over_n_lysmer_dashpots() {
    // lambda = Z/(N C), Z = E A/c, C = 3.4 a^2 sqrt(G rho_r)/(1 - nu), G = E_r/(2 (1 + nu))
    // (docs/model.md §9.2), from MINIMAL's bit and rock.
    let c = Config::parse(
        "t.toml",
        &half_space("buttons = 8\nbutton_radius = 5e-3\npoisson = 0.25\n"),
    )
    .unwrap();
    let s = c.space();
    let lambda = s.rig(&s.base).groups(1e9).lambda;
    let z = 210e9 * 3e-3 / (210e9f64 / 7850.0).sqrt();
    let g = 60e9 / (2.0 * 1.25);
    let dashpot = 3.4 * 5e-3 * 5e-3 * (g * 2700.0f64).sqrt() / 0.75;
    let want = z / (8.0 * dashpot);
    assert!((lambda / want - 1.0).abs() < 1e-13, "{lambda} vs {want}");
    assert!(s.uncertain.is_empty());
    assert_eq!(
        c.rock_contact,
        crate::model::RockContact::HalfSpace {
            buttons: 8.0,
            button_radius: 5e-3,
            poisson: 0.25
        }
    );
}

#[test]
fn column_is_the_default_contact_and_unchanged() {
    let plain = Config::parse("t.toml", MINIMAL).unwrap();
    let explicit = Config::parse(
        "t.toml",
        &edit("area = 6e-3", "contact = \"column\"\narea = 6e-3"),
    )
    .unwrap();
    assert_eq!(
        plain.rock_contact,
        crate::model::RockContact::Column { area: 6e-3 }
    );
    // Bit for bit (the unused hole-area slot holds NaN, which `==` would refuse).
    let bits = |c: &Config| {
        c.space()
            .base
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&plain), bits(&explicit));
    assert_eq!(plain.space().base[space::ROCK_AREA], 6e-3);
}

#[test]
fn bad_rock_contacts_name_the_key_and_value() {
    let ok = "buttons = 8\nbutton_radius = 5e-3\npoisson = 0.25\n";
    let cases: &[(String, &str)] = &[
        (
            half_space(&ok.replace("poisson = 0.25", "poisson = 0.5")),
            "rock.poisson = 0.5: must lie in (-1, 0.5)",
        ),
        (
            half_space(&ok.replace("poisson = 0.25", "poisson = -1")),
            "rock.poisson = -1: must lie in (-1, 0.5)",
        ),
        (
            half_space(&ok.replace("button_radius = 5e-3", "button_radius = 0")),
            "rock.button_radius = 0: must be > 0",
        ),
        (
            half_space(&ok.replace("buttons = 8", "buttons = 0")),
            "rock.buttons = 0: must be a whole number",
        ),
        (
            half_space(&ok.replace("buttons = 8", "buttons = 2.5")),
            "rock.buttons = 2.5: must be a whole number",
        ),
        (
            half_space(&ok.replace("poisson = 0.25\n", "")),
            "rock.poisson (missing): required with contact = \"half-space\"",
        ),
        (
            half_space(&format!("{ok}area = 1e-3\n")),
            "rock.area = 1e-3: not used with contact = \"half-space\"",
        ),
        (
            edit("area = 6e-3", "area = 6e-3\nbuttons = 4"),
            "rock.buttons = 4: belongs to contact = \"half-space\"",
        ),
        (
            edit("area = 6e-3", "contact = \"sphere\"\narea = 6e-3"),
            "rock.contact = \"sphere\": unknown contact",
        ),
        (
            half_space(&ok.replace(
                "buttons = 8",
                "buttons = { dist = \"uniform\", lo = 6, hi = 10 }",
            )),
            "rock.buttons = { dist = \"uniform\", lo = 6, hi = 10 }: must be a number with contact = \"half-space\"",
        ),
    ];
    for (text, want) in cases {
        let e = err(text);
        assert!(e.contains(want), "{e}\nwanted: {want}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

#[test]
fn objective_is_a_top_level_key() {
    use crate::model::Objective;
    let c = Config::parse("t.toml", &format!("objective = \"eta_frag\"\n{MINIMAL}")).unwrap();
    assert_eq!(c.objective_or(None), Objective::EtaFrag);
    assert_eq!(c.objective_or(Some(Objective::Eta)), Objective::Eta);
    let c = Config::parse("t.toml", MINIMAL).unwrap();
    assert_eq!(c.objective_or(None), Objective::Eta);
    let e = err(&format!("objective = \"rop\"\n{MINIMAL}"));
    assert!(
        e.starts_with("t.toml:1: objective = \"rop\": unknown objective"),
        "{e}"
    );
    let e = err(&format!("objective = 1\n{MINIMAL}"));
    assert!(e.contains("objective = 1: expected"), "{e}");
}

#[test]
fn stiffness_draws_that_overflow_are_refused_with_the_exponent_s_bound() {
    // K = 2e9 (wob/1e4)^p with p lognormal (median 0.5, sigma 20): draws of p reach about
    // 0.5 e^(6.4 x 20) ~ 1e55, so K = 2e9 x 5^p overflows at wob = 5e4 for the largest.
    let c = Config::parse(
        "t.toml",
        &edit(
            "exponent = 0.5",
            "exponent = { dist = \"lognormal\", median = 0.5, sigma = 20 }",
        ),
    )
    .unwrap();
    let e = c.check_stiffness_draws(&[5e4]).unwrap_err().to_string();
    assert!(
        e.contains("interface.exponent") && e.contains("lognormal"),
        "{e}"
    );
    assert!(e.contains("inf") && e.contains("must stay below"), "{e}");
    // The bound it gives: 2e9 x 5^p = f64::MAX at p = ln(MAX / 2e9) / ln 5.
    let most = (f64::MAX / 2e9).ln() / 5f64.ln();
    assert!(e.contains(&crate::error::num(most)), "{e} {most}");
    assert!((2e9 * 5f64.powf(0.999 * most)).is_finite());
    assert!((2e9 * 5f64.powf(1.001 * most)).is_infinite());
    // At wob = wob_ref the law is K_ref for every exponent; below it, the small draws of p
    // keep K finite and the large ones send it to 0.
    assert!(c.check_stiffness_draws(&[1e4]).is_ok());
    let e = c.check_stiffness_draws(&[2e3]).unwrap_err().to_string();
    assert!(e.contains("K reaches 0.."), "{e}");
    // A bounded exponent, and the plain configuration, pass everywhere on the range.
    for text in [
        edit(
            "exponent = 0.5",
            "exponent = { dist = \"uniform\", lo = 0.1, hi = 2 }",
        ),
        MINIMAL.to_string(),
    ] {
        let c = Config::parse("t.toml", &text).unwrap();
        assert!(c.check_stiffness_draws(&[1e3, 5e4]).is_ok());
    }
}
