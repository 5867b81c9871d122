//! Drilling configurations in TOML (keys in docs/config.md): hammer, bit, rock, the interface
//! law K(WOB), the WOB range and the pulse. Any numeric input may be a distribution.
//!
//! Every error names the file, the line, the key and the value: unknown keys, missing keys,
//! wrong types and unphysical values alike.

pub mod tree;

use std::path::Path;

use toml::Spanned;

use crate::sample::axis::{Axis, Domain};
use crate::sample::dist::{Bound, Dist};
use crate::sample::space::{self, LawShape, Space, UncertainInput};
use crate::InputError;
use tree::{Kind, Node};

/// A numeric input: a number or a distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Fixed(f64),
    Dist(Dist),
}

impl Value {
    /// The nominal value: the number, or the distribution's mean.
    pub fn nominal(&self) -> f64 {
        match self {
            Value::Fixed(v) => *v,
            Value::Dist(d) => d.mean(),
        }
    }
}

/// A numeric input and where it was written.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Dotted key, `rock.modulus`, `interface.points[2][1]`.
    pub key: String,
    pub line: usize,
    pub value: Value,
}

/// Something given at a line.
#[derive(Debug, Clone, PartialEq)]
pub struct Located<T> {
    pub value: T,
    pub key: String,
    pub line: usize,
}

/// A parsed, validated configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The file's name as the user gave it (for messages).
    pub file: String,
    /// One input per slot of `sample::space` (absent optional inputs hold their defaults).
    pub params: Vec<Param>,
    pub law: LawShape,
    pub hole_from_bit: bool,
    /// `interface.wob_ref` given (always for the power law).
    pub has_wob_ref: bool,
    pub wob_range: Option<Located<Axis>>,
    pub bit_length: Option<Param>,
    pub gamma: Option<Param>,
    pub pulse: Option<Located<String>>,
    /// The solver this configuration needs beyond the closed form (docs/model.md §7, §8);
    /// None for the paper's case (rigid hammer, `exp`, gamma = inf, one pass). Its slots are
    /// at the end of `params`.
    pub physics: Option<crate::sample::space::Physics>,
    /// How the rock radiates (`[rock] contact`, docs/model.md §9.2), at the nominal inputs;
    /// its effective area is the `rock.area` slot.
    pub rock_contact: crate::model::RockContact,
    /// The top-level `objective` (absent: the command's default, eta).
    pub objective: Option<Located<crate::model::Objective>>,
}

/// Keys allowed at the top level, outside any section.
const TOP_KEYS: &[&str] = &["objective"];

/// The half-space keys of `[rock]`.
const HALF_SPACE_KEYS: [&str; 3] = ["buttons", "button_radius", "poisson"];

/// Known keys of each section.
const SECTIONS: &[(&str, &[&str])] = &[
    (
        "hammer",
        &[
            "mass",
            "impact_velocity",
            "frequency",
            "length",
            "area",
            "modulus",
            "density",
        ],
    ),
    ("bit", &["modulus", "density", "area", "length"]),
    (
        "rock",
        &[
            "modulus",
            "density",
            "contact",
            "area",
            "buttons",
            "button_radius",
            "poisson",
            "specific_energy",
            "threshold",
            "hole_area",
        ],
    ),
    (
        "interface",
        &[
            "law",
            "stiffness_ref",
            "wob_ref",
            "exponent",
            "points",
            "gamma",
        ],
    ),
    ("wob", &["range"]),
    ("pulse", &["spec"]),
];

type Table = [(Spanned<String>, Node)];

struct Ctx<'a> {
    text: &'a str,
    file: &'a str,
}

impl Ctx<'_> {
    fn line(&self, at: usize) -> usize {
        tree::line_of(self.text, at)
    }

    /// `FILE:LINE: KEY VALUE: REASON` (just `FILE:LINE: KEY: REASON` without a value).
    fn err(&self, at: usize, key: &str, value: &str, reason: impl Into<String>) -> InputError {
        if value.is_empty() {
            InputError::new(format!("{}:{}:", self.file, self.line(at)), key, reason)
        } else {
            InputError::new(
                format!("{}:{}: {key}", self.file, self.line(at)),
                value,
                reason,
            )
        }
    }

    /// `= <source text>` of a node, shortened.
    fn shown(&self, node: &Node) -> String {
        let src = self.text.get(node.span.clone()).unwrap_or("").trim();
        let src: String = if src.chars().count() > 60 {
            src.chars().take(57).collect::<String>() + "..."
        } else {
            src.to_string()
        };
        format!("= {src}")
    }

    fn bad(&self, key: &str, node: &Node, reason: impl Into<String>) -> InputError {
        self.err(node.span.start, key, &self.shown(node), reason)
    }
}

fn get<'t>(table: &'t Table, name: &str) -> Option<&'t (Spanned<String>, Node)> {
    table.iter().find(|(k, _)| k.get_ref() == name)
}

impl Config {
    /// Reads and parses a configuration file; `flag` names the option that gave the path.
    pub fn load(flag: &str, path: &Path) -> Result<Config, InputError> {
        let text = crate::inputs::read_to_string(path)
            .map_err(|e| InputError::new(flag, path.display(), format!("cannot be read ({e})")))?;
        Config::parse(&path.display().to_string(), &text)
    }

    /// Parses configuration text; `file` names it in messages.
    pub fn parse(file: &str, text: &str) -> Result<Config, InputError> {
        let ctx = Ctx { text, file };
        let root = tree::parse(text).map_err(|(msg, at)| {
            let msg: Vec<&str> = msg
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect();
            InputError::new(
                format!("{file}:{}:", ctx.line(at)),
                "TOML syntax",
                msg.join("; "),
            )
        })?;
        let Kind::Table(top) = &root.kind else {
            return Err(InputError::new(file, "", "not a TOML table"));
        };
        // Sections: known names, tables, known keys.
        for (k, node) in top.iter() {
            if TOP_KEYS.contains(&k.get_ref().as_str()) {
                continue;
            }
            let Some((_, keys)) = SECTIONS.iter().find(|(s, _)| s == k.get_ref()) else {
                let names: Vec<&str> = SECTIONS.iter().map(|s| s.0).collect();
                return Err(ctx.err(
                    k.span().start,
                    k.get_ref(),
                    "",
                    format!(
                        "unknown section (known: {}; top-level keys: {})",
                        names.join(", "),
                        TOP_KEYS.join(", ")
                    ),
                ));
            };
            let Kind::Table(entries) = &node.kind else {
                return Err(ctx.bad(
                    k.get_ref(),
                    node,
                    format!(
                        "expected a section [{}], found {}",
                        k.get_ref(),
                        node.kind.describe()
                    ),
                ));
            };
            for (e, _) in entries {
                if !keys.contains(&e.get_ref().as_str()) {
                    return Err(ctx.err(
                        e.span().start,
                        &format!("{}.{}", k.get_ref(), e.get_ref()),
                        "",
                        format!(
                            "unknown key (known in [{}]: {})",
                            k.get_ref(),
                            keys.join(", ")
                        ),
                    ));
                }
            }
        }
        let section = |name: &str, required: bool| -> Result<Option<(&Table, usize)>, InputError> {
            match get(top, name) {
                Some((k, node)) => match &node.kind {
                    Kind::Table(t) => Ok(Some((t.as_slice(), k.span().start))),
                    _ => unreachable!("checked above"),
                },
                None if required => Err(InputError::new(
                    format!("{file}: [{name}]"),
                    "(missing)",
                    "required section",
                )),
                None => Ok(None),
            }
        };
        let (hammer, hammer_at) = section("hammer", true)?.expect("required");
        let (bit, bit_at) = section("bit", true)?.expect("required");
        let (rock, rock_at) = section("rock", true)?.expect("required");
        let (iface, iface_at) = section("interface", true)?.expect("required");

        let required = |t: &Table, at: usize, sec: &str, name: &str, bound: Bound| {
            let key = format!("{sec}.{name}");
            match get(t, name) {
                Some((_, node)) => number_leaf(&ctx, &key, node, bound),
                None => Err(ctx.err(at, &key, "(missing)", format!("required in [{sec}]"))),
            }
        };
        let optional = |t: &Table, sec: &str, name: &str, bound: Bound| {
            get(t, name)
                .map(|(_, node)| number_leaf(&ctx, &format!("{sec}.{name}"), node, bound))
                .transpose()
        };
        let fixed = |key: &str, v: f64| Param {
            key: key.into(),
            line: 0,
            value: Value::Fixed(v),
        };
        let p = Bound::POSITIVE;
        let (rock_area, rock_contact) = rock_area_param(&ctx, rock, rock_at)?;
        let elastic = ["length", "area"].iter().any(|k| get(hammer, k).is_some());
        let mass = if elastic {
            if let Some((_, node)) = get(hammer, "mass") {
                return Err(ctx.bad(
                    "hammer.mass",
                    node,
                    "give either mass (a rigid hammer) or length and area (an elastic hammer, of mass density*area*length), not both",
                ));
            }
            // Filled with the nominal rho_h A_h L_h below; Space::rig derives it per sample.
            fixed("hammer.mass", f64::NAN)
        } else {
            for name in ["modulus", "density"] {
                if let Some((_, node)) = get(hammer, name) {
                    return Err(ctx.bad(
                        &format!("hammer.{name}"),
                        node,
                        "belongs to an elastic hammer: give hammer.length and hammer.area with it (or remove it for a rigid hammer of the given mass)",
                    ));
                }
            }
            required(hammer, hammer_at, "hammer", "mass", p)?
        };
        let mut params = vec![
            mass,
            required(hammer, hammer_at, "hammer", "impact_velocity", p)?,
            required(hammer, hammer_at, "hammer", "frequency", p)?,
            required(bit, bit_at, "bit", "modulus", p)?,
            required(bit, bit_at, "bit", "density", p)?,
            required(bit, bit_at, "bit", "area", p)?,
            required(rock, rock_at, "rock", "modulus", p)?,
            required(rock, rock_at, "rock", "density", p)?,
            rock_area,
            required(rock, rock_at, "rock", "specific_energy", p)?,
            optional(rock, "rock", "threshold", Bound::NON_NEGATIVE)?
                .unwrap_or_else(|| fixed("rock.threshold", 0.0)),
        ];
        let objective = objective_key(&ctx, top)?;
        let hole = optional(rock, "rock", "hole_area", p)?;
        let hole_from_bit = hole.is_none();
        params.push(hole.unwrap_or_else(|| fixed("rock.hole_area", f64::NAN)));
        let bit_length = optional(bit, "bit", "length", p)?;
        let gamma = optional(iface, "interface", "gamma", Bound::AT_LEAST_ONE)?;

        // The interface law.
        let law_name = match get(iface, "law") {
            Some((_, node)) => match &node.kind {
                Kind::Str(s) => (s.as_str(), node),
                _ => {
                    return Err(ctx.bad(
                        "interface.law",
                        node,
                        format!(
                            "expected \"power\" or \"table\", found {}",
                            node.kind.describe()
                        ),
                    ))
                }
            },
            None => {
                return Err(ctx.err(
                    iface_at,
                    "interface.law",
                    "(missing)",
                    "required in [interface] (\"power\" or \"table\")",
                ))
            }
        };
        let not_for = |name: &str, law: &str| -> Result<(), InputError> {
            match get(iface, name) {
                Some((k, _)) => Err(ctx.err(
                    k.span().start,
                    &format!("interface.{name}"),
                    "",
                    format!("is not a key of law = \"{law}\""),
                )),
                None => Ok(()),
            }
        };
        let (law, has_wob_ref) = match law_name.0 {
            "power" => {
                not_for("points", "power")?;
                params.push(required(iface, iface_at, "interface", "stiffness_ref", p)?);
                params.push(required(iface, iface_at, "interface", "wob_ref", p)?);
                params.push(required(iface, iface_at, "interface", "exponent", p)?);
                (LawShape::Power, true)
            }
            "table" => {
                not_for("stiffness_ref", "table")?;
                not_for("exponent", "table")?;
                params.push(fixed("interface.stiffness_ref", f64::NAN));
                let wob_ref = optional(iface, "interface", "wob_ref", p)?;
                let has = wob_ref.is_some();
                params.push(wob_ref.unwrap_or_else(|| fixed("interface.wob_ref", f64::NAN)));
                params.push(fixed("interface.exponent", f64::NAN));
                let Some((_, points)) = get(iface, "points") else {
                    return Err(ctx.err(
                        iface_at,
                        "interface.points",
                        "(missing)",
                        "required with law = \"table\": [[wob, K], ...]",
                    ));
                };
                let (wob, ks) = table_points(&ctx, points)?;
                if let Some(w) = params.get(space::WOB_REF).filter(|_| has) {
                    let v = w.value.nominal();
                    if v < wob[0] || v > wob[wob.len() - 1] {
                        return Err(InputError::new(
                            format!("{file}:{}: interface.wob_ref", w.line),
                            format!("= {v}"),
                            format!(
                                "lies outside the table's WOB range {}..{}",
                                wob[0],
                                wob[wob.len() - 1]
                            ),
                        ));
                    }
                    if matches!(w.value, Value::Dist(_)) {
                        return Err(InputError::new(
                            format!("{file}:{}: interface.wob_ref", w.line),
                            "(a distribution)",
                            "must be a number with law = \"table\"",
                        ));
                    }
                }
                params.extend(ks);
                (LawShape::Table { wob }, has)
            }
            other => {
                return Err(ctx.bad(
                    "interface.law",
                    law_name.1,
                    format!("unknown law {other:?} (\"power\" or \"table\")"),
                ))
            }
        };

        // [wob] range.
        let wob_range = match section("wob", false)? {
            None => None,
            Some((t, at)) => match get(t, "range") {
                None => {
                    return Err(ctx.err(
                        at,
                        "wob.range",
                        "(missing)",
                        "required in [wob]: \"LO:HI:N\" in N",
                    ))
                }
                Some((_, node)) => {
                    let Kind::Str(s) = &node.kind else {
                        return Err(ctx.bad(
                            "wob.range",
                            node,
                            format!(
                                "expected a string \"LO:HI:N\", found {}",
                                node.kind.describe()
                            ),
                        ));
                    };
                    let axis = Axis::parse("wob.range", s, Domain::Positive)
                        .map_err(|e| ctx.bad("wob.range", node, e.reason))?;
                    if let LawShape::Table { wob } = &law {
                        if axis.lo < wob[0] || axis.hi > wob[wob.len() - 1] {
                            return Err(ctx.bad(
                                "wob.range",
                                node,
                                format!(
                                    "leaves the table's WOB range {}..{}",
                                    wob[0],
                                    wob[wob.len() - 1]
                                ),
                            ));
                        }
                    }
                    Some(Located {
                        value: axis,
                        key: "wob.range".into(),
                        line: ctx.line(node.span.start),
                    })
                }
            },
        };
        let pulse = match section("pulse", false)? {
            None => None,
            Some((t, _)) => match get(t, "spec") {
                None => None,
                Some((_, node)) => match &node.kind {
                    Kind::Str(s) => Some(Located {
                        value: s.clone(),
                        key: "pulse.spec".into(),
                        line: ctx.line(node.span.start),
                    }),
                    _ => {
                        return Err(ctx.bad(
                            "pulse.spec",
                            node,
                            format!(
                                "expected a string such as \"exp\", found {}",
                                node.kind.describe()
                            ),
                        ))
                    }
                },
            },
        };
        let physics = physics_slots(
            &ctx,
            hammer,
            hammer_at,
            elastic,
            &mut params,
            &bit_length,
            &gamma,
            &pulse,
        )?;
        Ok(Config {
            file: file.to_string(),
            physics,
            params,
            law,
            hole_from_bit,
            has_wob_ref,
            wob_range,
            bit_length,
            gamma,
            pulse,
            rock_contact,
            objective,
        })
    }

    /// The sampling space: nominal values in the slots and the uncertain inputs.
    pub fn space(&self) -> Space {
        let mut uncertain = Vec::new();
        for (slot, p) in self.params.iter().enumerate() {
            if let Value::Dist(d) = p.value {
                uncertain.push(UncertainInput {
                    slot,
                    dist: d,
                    key: p.key.clone(),
                });
            }
        }
        Space {
            base: self.params.iter().map(|p| p.value.nominal()).collect(),
            uncertain,
            law: self.law.clone(),
            hole_from_bit: self.hole_from_bit,
            physics: self.physics.clone(),
        }
    }

    /// The objective of a run: the command line's `--objective`, else the configuration's
    /// `objective`, else eta (docs/model.md §6).
    pub fn objective_or(&self, flag: Option<crate::model::Objective>) -> crate::model::Objective {
        flag.or(self.objective.as_ref().map(|o| o.value))
            .unwrap_or_default()
    }

    /// The reference WOB at which `mc` evaluates without `--wob`.
    pub fn wob_ref(&self) -> Option<f64> {
        self.has_wob_ref
            .then(|| self.params[space::WOB_REF].value.nominal())
    }

    /// Checks a WOB given on the command line against the law.
    pub fn check_wob(&self, flag: &str, wob: f64) -> Result<f64, InputError> {
        let w = crate::sample::axis::check_value(flag, wob, Domain::Positive)?;
        if let LawShape::Table { wob: pts } = &self.law {
            if w < pts[0] || w > pts[pts.len() - 1] {
                return Err(InputError::new(
                    flag,
                    w,
                    format!(
                        "lies outside the table's WOB range {}..{}",
                        pts[0],
                        pts[pts.len() - 1]
                    ),
                ));
            }
        }
        Ok(w)
    }
}

/// The solver a configuration needs beyond the closed form (docs/model.md §7, §8), with its
/// slots appended to `params`: a finite or uncertain `interface.gamma`, `bit.length`, a
/// `[pulse] spec` other than `exp`, or an elastic hammer (`[hammer] length`, `area`, with
/// `modulus` and `density` the bit's unless given). None for the paper's case.
#[allow(clippy::too_many_arguments)]
fn physics_slots(
    ctx: &Ctx,
    hammer: &Table,
    hammer_at: usize,
    elastic: bool,
    params: &mut Vec<Param>,
    bit_length: &Option<Param>,
    gamma: &Option<Param>,
    pulse: &Option<Located<String>>,
) -> Result<Option<crate::sample::space::Physics>, InputError> {
    use crate::model::Pulse;
    use crate::sample::pulse_spec::PulseSpec;
    use crate::sample::space::{HammerSlots, Physics, BIT_AREA, BIT_DENSITY, BIT_MODULUS};
    let file = ctx.file;
    let mut fixed_pulse = Pulse::Exp;
    if let Some(spec) = pulse {
        let at = |reason: String| {
            InputError::new(
                format!("{file}:{}: pulse.spec", spec.line),
                format!("= {:?}", spec.value),
                reason,
            )
        };
        if elastic {
            return Err(at("the elastic hammer ([hammer] length, area) makes the incident wave: remove [pulse] spec or the hammer's length and area".into()));
        }
        let parsed = PulseSpec::parse(
            &spec.value,
            crate::sample::pulse_spec::TimeUnit::TStar,
            None,
        )
        .map_err(|e| at(e.reason))?;
        if parsed.sweep.is_some() {
            return Err(at(
                "a sweep of the profile's parameter is for `map`: give one value".into(),
            ));
        }
        fixed_pulse = parsed.pulse;
    }
    let gamma_finite = gamma
        .as_ref()
        .filter(|g| g.value != Value::Fixed(f64::INFINITY));
    let hammer_known =
        elastic || fixed_pulse.is_rigid_hammer() || matches!(fixed_pulse, Pulse::Stepped { .. });
    if let (Some(l), false) = (bit_length, hammer_known) {
        return Err(InputError::new(
            format!("{file}:{}: {}", l.line, l.key),
            show_value(&l.value),
            "multiple reflections need the hammer that makes the pulse, and no hammer is known for this [pulse] spec: give a rigid hammer (exp, the default) or an elastic one ([hammer] length, area, or stepped:Z), or remove bit.length (docs/model.md §8)",
        ));
    }
    if !elastic && fixed_pulse.is_rigid_hammer() && gamma_finite.is_none() && bit_length.is_none() {
        return Ok(None);
    }
    let slot = |p: &Param, params: &mut Vec<Param>| {
        params.push(p.clone());
        params.len() - 1
    };
    let gamma_slot = gamma_finite.map(|g| slot(g, params));
    let bit_slot = bit_length.as_ref().map(|l| slot(l, params));
    let hammer_slots = if elastic {
        let p = Bound::POSITIVE;
        let need = |name: &str| -> Result<Param, InputError> {
            let key = format!("hammer.{name}");
            match get(hammer, name) {
                Some((_, node)) => number_leaf(ctx, &key, node, p),
                None => Err(ctx.err(
                    hammer_at,
                    &key,
                    "(missing)",
                    "required with an elastic hammer (give hammer.length and hammer.area, or hammer.mass alone)",
                )),
            }
        };
        let length = need("length")?;
        let area = need("area")?;
        let opt = |name: &str| {
            get(hammer, name)
                .map(|(_, node)| number_leaf(ctx, &format!("hammer.{name}"), node, p))
                .transpose()
        };
        let modulus = opt("modulus")?;
        let density = opt("density")?;
        let h = HammerSlots {
            length: slot(&length, params),
            area: slot(&area, params),
            modulus: modulus.map_or(BIT_MODULUS, |m| slot(&m, params)),
            density: density.map_or(BIT_DENSITY, |d| slot(&d, params)),
        };
        // The nominal hammer: its mass in the mass slot, its impedance ratio in range.
        let nominal: Vec<f64> = params.iter().map(|q| q.value.nominal()).collect();
        let hm = crate::model::drilling::ElasticHammer {
            length: nominal[h.length],
            area: nominal[h.area],
            modulus: nominal[h.modulus],
            density: nominal[h.density],
        };
        params[crate::sample::space::HAMMER_MASS].value = Value::Fixed(hm.mass());
        let z = hm.impedance_ratio(
            nominal[BIT_MODULUS],
            nominal[BIT_DENSITY],
            nominal[BIT_AREA],
        );
        if !crate::model::pulse::PARAMETER_RANGE.contains(&z) {
            return Err(InputError::new(
                format!("{file}:{}: hammer.area", area.line),
                format!("= {}", crate::error::num(hm.area)),
                format!(
                    "gives the hammer/bit impedance ratio Z_h/Z = {} (nominal), outside 1e-3..1e3 (docs/model.md §2)",
                    crate::error::num(z)
                ),
            ));
        }
        Some(h)
    } else {
        None
    };
    Ok(Some(Physics {
        pulse: fixed_pulse,
        hammer: hammer_slots,
        gamma: gamma_slot,
        bit_length: bit_slot,
        ladder: Default::default(),
    }))
}

/// The top-level `objective = "eta" | "eta_frag"` (docs/model.md §6).
fn objective_key(
    ctx: &Ctx,
    top: &Table,
) -> Result<Option<Located<crate::model::Objective>>, InputError> {
    use crate::model::Objective;
    let Some((_, node)) = get(top, "objective") else {
        return Ok(None);
    };
    let names = || {
        Objective::ALL
            .iter()
            .map(|o| format!("\"{}\"", o.name()))
            .collect::<Vec<_>>()
            .join(" or ")
    };
    let Kind::Str(s) = &node.kind else {
        return Err(ctx.bad(
            "objective",
            node,
            format!("expected {}, found {}", names(), node.kind.describe()),
        ));
    };
    let Some(o) = Objective::ALL.into_iter().find(|o| o.name() == s) else {
        return Err(ctx.bad(
            "objective",
            node,
            format!("unknown objective (one of {})", names()),
        ));
    };
    Ok(Some(Located {
        value: o,
        key: "objective".into(),
        line: ctx.line(node.span.start),
    }))
}

/// The `rock.area` slot and the contact it comes from (docs/model.md §9.2): `contact =
/// "column"` (the default) takes `area`, a number or a distribution; `contact = "half-space"`
/// takes `buttons`, `button_radius` and `poisson`, fixed numbers, folded into the effective
/// area `A_eff = 3.4 N a^2/((1 - nu) sqrt(2 (1 + nu)))`.
fn rock_area_param(
    ctx: &Ctx,
    rock: &Table,
    rock_at: usize,
) -> Result<(Param, crate::model::RockContact), InputError> {
    use crate::model::RockContact;
    let contact = match get(rock, "contact") {
        None => "column",
        Some((_, node)) => match &node.kind {
            Kind::Str(s) if s == "column" || s == "half-space" => s.as_str(),
            Kind::Str(_) => {
                return Err(ctx.bad(
                    "rock.contact",
                    node,
                    "unknown contact (\"column\" or \"half-space\")",
                ))
            }
            _ => {
                return Err(ctx.bad(
                    "rock.contact",
                    node,
                    format!(
                        "expected \"column\" or \"half-space\", found {}",
                        node.kind.describe()
                    ),
                ))
            }
        },
    };
    if contact == "column" {
        for name in HALF_SPACE_KEYS {
            if let Some((_, node)) = get(rock, name) {
                return Err(ctx.bad(
                    &format!("rock.{name}"),
                    node,
                    "belongs to contact = \"half-space\" (this [rock] is a column: give contact = \"half-space\", or area alone)",
                ));
            }
        }
        let Some((_, node)) = get(rock, "area") else {
            return Err(ctx.err(
                rock_at,
                "rock.area",
                "(missing)",
                "required in [rock] (or contact = \"half-space\" with buttons, button_radius, poisson)",
            ));
        };
        let param = number_leaf(ctx, "rock.area", node, Bound::POSITIVE)?;
        let contact = RockContact::Column {
            area: param.value.nominal(),
        };
        return Ok((param, contact));
    }
    if let Some((_, node)) = get(rock, "area") {
        return Err(ctx.bad(
            "rock.area",
            node,
            "not used with contact = \"half-space\" (buttons, button_radius and poisson set the effective area)",
        ));
    }
    let mut values = [0.0; 3];
    let mut line = 0;
    for (v, name) in values.iter_mut().zip(HALF_SPACE_KEYS) {
        let key = format!("rock.{name}");
        let Some((_, node)) = get(rock, name) else {
            return Err(ctx.err(
                rock_at,
                &key,
                "(missing)",
                "required with contact = \"half-space\" (buttons, button_radius, poisson)",
            ));
        };
        if let Kind::Table(_) = node.kind {
            return Err(ctx.bad(
                &key,
                node,
                "must be a number with contact = \"half-space\" (uncertain button geometry is not supported: the Monte Carlo kernels take the effective area as one input)",
            ));
        }
        *v = plain_number(ctx, &key, node, None, false)?;
        let ok = match name {
            "buttons" => *v >= 1.0 && v.fract() == 0.0,
            "button_radius" => *v > 0.0,
            _ => *v > -1.0 && *v < 0.5,
        };
        if !ok {
            let need = match name {
                "buttons" => "must be a whole number of buttons, at least 1",
                "button_radius" => "must be > 0 (m)",
                _ => "must lie in (-1, 0.5) (Poisson's ratio of an isotropic solid)",
            };
            return Err(ctx.bad(&key, node, need));
        }
        line = ctx.line(node.span.start);
    }
    let contact = RockContact::HalfSpace {
        buttons: values[0],
        button_radius: values[1],
        poisson: values[2],
    };
    let param = Param {
        key: "rock.area".into(),
        line,
        value: Value::Fixed(contact.effective_area()),
    };
    Ok((param, contact))
}

fn show_value(v: &Value) -> String {
    match v {
        Value::Fixed(x) => format!("= {x}"),
        Value::Dist(d) => format!("= {{ dist = {:?}, .. }}", d.name()),
    }
}

/// A plain number (integer or float), finite, in `bound`.
fn plain_number(
    ctx: &Ctx,
    key: &str,
    node: &Node,
    bound: Option<Bound>,
    allow_inf: bool,
) -> Result<f64, InputError> {
    let v = match node.kind {
        Kind::Int(i) => i as f64,
        Kind::Float(f) => f,
        _ => {
            return Err(ctx.bad(
                key,
                node,
                format!("expected a number, found {}", node.kind.describe()),
            ))
        }
    };
    if v.is_nan() || (v.is_infinite() && !(allow_inf && v > 0.0)) {
        return Err(ctx.bad(key, node, "must be finite"));
    }
    if let Some(b) = bound {
        if !(b.admits(v) || (allow_inf && v == f64::INFINITY)) {
            return Err(ctx.bad(key, node, format!("must be {}", b.describe())));
        }
    }
    Ok(v)
}

/// A numeric leaf: a number in `bound`, or a distribution table (truncated to `bound`).
fn number_leaf(ctx: &Ctx, key: &str, node: &Node, bound: Bound) -> Result<Param, InputError> {
    let line = ctx.line(node.span.start);
    // gamma -> inf is the paper's case (docs/model.md §3): TOML's `inf` is accepted there.
    let allow_inf = bound == Bound::AT_LEAST_ONE;
    let value = match &node.kind {
        Kind::Int(_) | Kind::Float(_) => Value::Fixed(plain_number(ctx, key, node, Some(bound), allow_inf)?),
        Kind::Table(t) => Value::Dist(distribution(ctx, key, node, t, bound)?),
        _ => {
            return Err(ctx.bad(key, node, format!(
                "expected a number or a distribution {{ dist = \"uniform\", lo = .., hi = .. }}, found {}",
                node.kind.describe()
            )))
        }
    };
    Ok(Param {
        key: key.to_string(),
        line,
        value,
    })
}

/// `{ dist = "...", ... }`.
fn distribution(
    ctx: &Ctx,
    key: &str,
    node: &Node,
    t: &Table,
    bound: Bound,
) -> Result<Dist, InputError> {
    const KINDS: &[(&str, &[&str])] = &[
        ("uniform", &["lo", "hi"]),
        ("normal", &["mean", "std"]),
        ("lognormal", &["median", "sigma"]),
        ("triangular", &["lo", "mode", "hi"]),
    ];
    let names = || KINDS.iter().map(|k| k.0).collect::<Vec<_>>().join(", ");
    let Some((_, dn)) = get(t, "dist") else {
        return Err(ctx.bad(
            &format!("{key}.dist"),
            node,
            format!(
                "missing: a distribution table needs dist = one of {}",
                names()
            ),
        ));
    };
    let Kind::Str(kind) = &dn.kind else {
        return Err(ctx.bad(
            &format!("{key}.dist"),
            dn,
            format!("expected one of {}, found {}", names(), dn.kind.describe()),
        ));
    };
    let Some((_, params)) = KINDS.iter().find(|k| k.0 == kind) else {
        return Err(ctx.bad(
            &format!("{key}.dist"),
            dn,
            format!("unknown distribution (one of {})", names()),
        ));
    };
    for (k, _) in t {
        if k.get_ref() != "dist" && !params.contains(&k.get_ref().as_str()) {
            return Err(ctx.err(
                k.span().start,
                &format!("{key}.{}", k.get_ref()),
                "",
                format!(
                    "unknown key of a {kind} distribution (it takes {})",
                    params.join(", ")
                ),
            ));
        }
    }
    let mut vals = Vec::new();
    for name in params.iter() {
        let sub = format!("{key}.{name}");
        match get(t, name) {
            Some((_, n)) => vals.push(plain_number(ctx, &sub, n, None, false)?),
            None => {
                return Err(ctx.bad(
                    &sub,
                    node,
                    format!("missing: a {kind} distribution takes {}", params.join(", ")),
                ))
            }
        }
    }
    let d = match kind.as_str() {
        "uniform" => Dist::uniform(vals[0], vals[1], bound),
        "normal" => Dist::normal(vals[0], vals[1], Some(bound)),
        "lognormal" => Dist::lognormal(vals[0], vals[1], bound),
        _ => Dist::triangular(vals[0], vals[1], vals[2], bound),
    };
    d.map_err(|e| {
        let sub = format!("{key}.{}", e.param);
        match get(t, e.param) {
            Some((_, n)) => ctx.bad(&sub, n, e.reason),
            None => ctx.bad(&sub, node, e.reason),
        }
    })
}

/// `points = [[wob, K], ...]`: WOB plain and ascending, K a number or a distribution.
fn table_points(ctx: &Ctx, node: &Node) -> Result<(Vec<f64>, Vec<Param>), InputError> {
    let key = "interface.points";
    let Kind::Array(rows) = &node.kind else {
        return Err(ctx.bad(
            key,
            node,
            format!(
                "expected an array [[wob, K], ...], found {}",
                node.kind.describe()
            ),
        ));
    };
    if rows.len() < 2 {
        return Err(ctx.bad(key, node, "needs at least two points [wob, K]"));
    }
    let (mut wob, mut ks) = (Vec::new(), Vec::new());
    for (i, row) in rows.iter().enumerate() {
        let rk = format!("{key}[{i}]");
        let Kind::Array(pair) = &row.kind else {
            return Err(ctx.bad(
                &rk,
                row,
                format!("expected a pair [wob, K], found {}", row.kind.describe()),
            ));
        };
        if pair.len() != 2 {
            return Err(ctx.bad(
                &rk,
                row,
                format!("expected a pair [wob, K], found {} elements", pair.len()),
            ));
        }
        let w = plain_number(
            ctx,
            &format!("{rk}[0]"),
            &pair[0],
            Some(Bound::POSITIVE),
            false,
        )?;
        if let Some(&prev) = wob.last() {
            if w <= prev {
                return Err(ctx.bad(
                    &format!("{rk}[0]"),
                    &pair[0],
                    format!("WOB must increase along the table (previous point: {prev})"),
                ));
            }
        }
        let k = number_leaf(ctx, &format!("{rk}[1]"), &pair[1], Bound::POSITIVE)?;
        if let Some(prev) = ks.last().map(|p: &Param| p.value.nominal()) {
            if k.value.nominal() < prev {
                return Err(ctx.bad(
                    &format!("{rk}[1]"),
                    &pair[1],
                    format!(
                        "K must not decrease with WOB (docs/model.md §10; previous point: {prev})"
                    ),
                ));
            }
        }
        wob.push(w);
        ks.push(k);
    }
    Ok((wob, ks))
}

#[cfg(test)]
mod tests;
