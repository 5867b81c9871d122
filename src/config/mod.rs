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

/// A section of the file: its entries, its name and where its header is.
#[derive(Clone, Copy)]
struct Section<'t> {
    table: &'t Table,
    name: &'static str,
    at: usize,
}

impl Section<'_> {
    /// A required number or distribution of the section.
    fn required(&self, ctx: &Ctx, name: &str, bound: Bound) -> Result<Param, InputError> {
        let reason = format!("required in [{}]", self.name);
        self.required_because(ctx, name, bound, &reason)
    }

    /// A required number or distribution, its absence explained by `reason`.
    fn required_because(
        &self,
        ctx: &Ctx,
        name: &str,
        bound: Bound,
        reason: &str,
    ) -> Result<Param, InputError> {
        let key = format!("{}.{name}", self.name);
        match get(self.table, name) {
            Some((_, node)) => number_leaf(ctx, &key, node, bound),
            None => Err(ctx.err(self.at, &key, "(missing)", reason)),
        }
    }

    /// An optional number or distribution of the section.
    fn optional(&self, ctx: &Ctx, name: &str, bound: Bound) -> Result<Option<Param>, InputError> {
        get(self.table, name)
            .map(|(_, node)| number_leaf(ctx, &format!("{}.{name}", self.name), node, bound))
            .transpose()
    }
}

/// A number fixed by the program, not read from the file (line 0).
fn fixed(key: &str, v: f64) -> Param {
    Param {
        key: key.into(),
        line: 0,
        value: Value::Fixed(v),
    }
}

/// The file as a tree, its syntax errors named by line.
fn syntax_tree(ctx: &Ctx) -> Result<Node, InputError> {
    tree::parse(ctx.text).map_err(|(msg, at)| {
        let msg: Vec<&str> = msg
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        InputError::new(
            format!("{}:{}:", ctx.file, ctx.line(at)),
            "TOML syntax",
            msg.join("; "),
        )
    })
}

/// Sections of known names, each a table of known keys.
fn check_sections(ctx: &Ctx, top: &Table) -> Result<(), InputError> {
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
    Ok(())
}

/// The section `name` (checked to be a table by [`check_sections`]).
fn section<'t>(top: &'t Table, name: &'static str) -> Option<Section<'t>> {
    get(top, name).map(|(k, node)| match &node.kind {
        Kind::Table(t) => Section {
            table: t.as_slice(),
            name,
            at: k.span().start,
        },
        _ => unreachable!("checked by check_sections"),
    })
}

/// The section `name`, which must be there.
fn required_section<'t>(
    ctx: &Ctx,
    top: &'t Table,
    name: &'static str,
) -> Result<Section<'t>, InputError> {
    section(top, name).ok_or_else(|| {
        InputError::new(
            format!("{}: [{name}]", ctx.file),
            "(missing)",
            "required section",
        )
    })
}

/// The hammer's mass slot and whether the hammer is elastic (`length` or `area` given): a
/// rigid hammer gives `mass`; an elastic one gives its shape, its mass derived later.
fn hammer_mass(ctx: &Ctx, hammer: &Section) -> Result<(Param, bool), InputError> {
    let elastic = ["length", "area"]
        .iter()
        .any(|k| get(hammer.table, k).is_some());
    if elastic {
        if let Some((_, node)) = get(hammer.table, "mass") {
            return Err(ctx.bad(
                "hammer.mass",
                node,
                "give either mass (a rigid hammer) or length and area (an elastic hammer, of mass density*area*length), not both",
            ));
        }
        // Filled with the nominal rho_h A_h L_h by physics_slots; Space::rig derives it per
        // sample.
        return Ok((fixed("hammer.mass", f64::NAN), true));
    }
    for name in ["modulus", "density"] {
        if let Some((_, node)) = get(hammer.table, name) {
            return Err(ctx.bad(
                &format!("hammer.{name}"),
                node,
                "belongs to an elastic hammer: give hammer.length and hammer.area with it (or remove it for a rigid hammer of the given mass)",
            ));
        }
    }
    Ok((hammer.required(ctx, "mass", Bound::POSITIVE)?, false))
}

/// The interface law `interface.law` names, its slots appended to `params`; and whether
/// `interface.wob_ref` was given (always for the power law).
fn interface_law(
    ctx: &Ctx,
    iface: &Section,
    params: &mut Vec<Param>,
) -> Result<(LawShape, bool), InputError> {
    let law_name = match get(iface.table, "law") {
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
                iface.at,
                "interface.law",
                "(missing)",
                "required in [interface] (\"power\" or \"table\")",
            ))
        }
    };
    match law_name.0 {
        "power" => power_law(ctx, iface, params),
        "table" => table_law(ctx, iface, params),
        other => Err(ctx.bad(
            "interface.law",
            law_name.1,
            format!("unknown law {other:?} (\"power\" or \"table\")"),
        )),
    }
}

/// An error when the interface gives `name`, which `law` does not take.
fn not_for(ctx: &Ctx, iface: &Section, name: &str, law: &str) -> Result<(), InputError> {
    match get(iface.table, name) {
        Some((k, _)) => Err(ctx.err(
            k.span().start,
            &format!("interface.{name}"),
            "",
            format!("is not a key of law = \"{law}\""),
        )),
        None => Ok(()),
    }
}

/// `law = "power"`: K = K_ref (W/W_ref)^n, all three given.
fn power_law(
    ctx: &Ctx,
    iface: &Section,
    params: &mut Vec<Param>,
) -> Result<(LawShape, bool), InputError> {
    let p = Bound::POSITIVE;
    not_for(ctx, iface, "points", "power")?;
    params.push(iface.required(ctx, "stiffness_ref", p)?);
    params.push(iface.required(ctx, "wob_ref", p)?);
    params.push(iface.required(ctx, "exponent", p)?);
    Ok((LawShape::Power, true))
}

/// `law = "table"`: K(W) through the points `[[wob, K], ...]`, an optional `wob_ref` (a
/// number inside the table's range).
fn table_law(
    ctx: &Ctx,
    iface: &Section,
    params: &mut Vec<Param>,
) -> Result<(LawShape, bool), InputError> {
    let file = ctx.file;
    not_for(ctx, iface, "stiffness_ref", "table")?;
    not_for(ctx, iface, "exponent", "table")?;
    params.push(fixed("interface.stiffness_ref", f64::NAN));
    let wob_ref = iface.optional(ctx, "wob_ref", Bound::POSITIVE)?;
    let has = wob_ref.is_some();
    params.push(wob_ref.unwrap_or_else(|| fixed("interface.wob_ref", f64::NAN)));
    params.push(fixed("interface.exponent", f64::NAN));
    let Some((_, points)) = get(iface.table, "points") else {
        return Err(ctx.err(
            iface.at,
            "interface.points",
            "(missing)",
            "required with law = \"table\": [[wob, K], ...]",
        ));
    };
    let (wob, ks) = table_points(ctx, points)?;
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
    Ok((LawShape::Table { wob }, has))
}

/// `[wob] range = "LO:HI:N"`, inside the table's range for a table law.
fn wob_range(ctx: &Ctx, top: &Table, law: &LawShape) -> Result<Option<Located<Axis>>, InputError> {
    let Some(wob) = section(top, "wob") else {
        return Ok(None);
    };
    let Some((_, node)) = get(wob.table, "range") else {
        return Err(ctx.err(
            wob.at,
            "wob.range",
            "(missing)",
            "required in [wob]: \"LO:HI:N\" in N",
        ));
    };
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
    if let LawShape::Table { wob } = law {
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
    Ok(Some(Located {
        value: axis,
        key: "wob.range".into(),
        line: ctx.line(node.span.start),
    }))
}

/// `[pulse] spec`, as written (physics_slots parses it).
fn pulse_spec(ctx: &Ctx, top: &Table) -> Result<Option<Located<String>>, InputError> {
    let Some(pulse) = section(top, "pulse") else {
        return Ok(None);
    };
    let Some((_, node)) = get(pulse.table, "spec") else {
        return Ok(None);
    };
    match &node.kind {
        Kind::Str(s) => Ok(Some(Located {
            value: s.clone(),
            key: "pulse.spec".into(),
            line: ctx.line(node.span.start),
        })),
        _ => Err(ctx.bad(
            "pulse.spec",
            node,
            format!(
                "expected a string such as \"exp\", found {}",
                node.kind.describe()
            ),
        )),
    }
}

impl Config {
    /// Reads and parses a configuration file; `flag` names the option that gave the path.
    pub fn load(flag: &str, path: &Path) -> Result<Config, InputError> {
        let text = crate::inputs::read_to_string(path)
            .map_err(|e| InputError::new(flag, path.display(), format!("cannot be read ({e})")))?;
        Config::parse(&path.display().to_string(), &text)
    }

    /// Parses configuration text; `file` names it in messages. The checks run in the order
    /// of the steps below, so that the first error of a file is always the same one.
    pub fn parse(file: &str, text: &str) -> Result<Config, InputError> {
        let ctx = Ctx { text, file };
        let root = syntax_tree(&ctx)?;
        let Kind::Table(top) = &root.kind else {
            return Err(InputError::new(file, "", "not a TOML table"));
        };
        check_sections(&ctx, top)?;
        let hammer = required_section(&ctx, top, "hammer")?;
        let bit = required_section(&ctx, top, "bit")?;
        let rock = required_section(&ctx, top, "rock")?;
        let iface = required_section(&ctx, top, "interface")?;

        // The closed form's slots, in sample::space's order.
        let p = Bound::POSITIVE;
        let (rock_area, rock_contact) = rock_area_param(&ctx, rock.table, rock.at)?;
        let (mass, elastic) = hammer_mass(&ctx, &hammer)?;
        let mut params = vec![
            mass,
            hammer.required(&ctx, "impact_velocity", p)?,
            hammer.required(&ctx, "frequency", p)?,
            bit.required(&ctx, "modulus", p)?,
            bit.required(&ctx, "density", p)?,
            bit.required(&ctx, "area", p)?,
            rock.required(&ctx, "modulus", p)?,
            rock.required(&ctx, "density", p)?,
            rock_area,
            rock.required(&ctx, "specific_energy", p)?,
            rock.optional(&ctx, "threshold", Bound::NON_NEGATIVE)?
                .unwrap_or_else(|| fixed("rock.threshold", 0.0)),
        ];
        let objective = objective_key(&ctx, top)?;
        let hole = rock.optional(&ctx, "hole_area", p)?;
        let hole_from_bit = hole.is_none();
        params.push(hole.unwrap_or_else(|| fixed("rock.hole_area", f64::NAN)));
        let bit_length = bit.optional(&ctx, "length", p)?;
        let gamma = iface.optional(&ctx, "gamma", Bound::AT_LEAST_ONE)?;
        let (law, has_wob_ref) = interface_law(&ctx, &iface, &mut params)?;
        let wob_range = wob_range(&ctx, top, &law)?;
        let pulse = pulse_spec(&ctx, top)?;
        let physics = physics_slots(
            &ctx,
            &hammer,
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

    /// Refuses a stiffness law whose K, over every draw of its inputs at the WOBs `wobs`,
    /// leaves f64's positive range (inf or 0: a lognormal or wide exponent): decided from the
    /// supports of the distributions (`Space::stiffness_range`), so no sample is non-finite
    /// for this reason. Names the law's uncertain input (the exponent first) and, for the
    /// exponent, the largest draw that would stay finite at those WOBs.
    pub fn check_stiffness_draws(&self, wobs: &[f64]) -> Result<(), InputError> {
        let space = self.space();
        let num = crate::error::num;
        for &wob in wobs {
            let (lo, hi) = space.stiffness_range(wob);
            if lo > 0.0 && hi.is_finite() {
                continue;
            }
            let slot = match self.law {
                LawShape::Power => [space::EXPONENT, space::STIFFNESS_REF, space::WOB_REF]
                    .into_iter()
                    .find(|&s| matches!(self.params[s].value, Value::Dist(_))),
                LawShape::Table { .. } => (space::TABLE_K..self.params.len())
                    .find(|&s| matches!(self.params[s].value, Value::Dist(_))),
            };
            let p = &self.params[slot.unwrap_or(space::STIFFNESS_REF)];
            let (a, b) = space.slot_range(slot.unwrap_or(space::STIFFNESS_REF));
            let value = match p.value {
                Value::Dist(d) => format!("= {} with draws {}..{}", d.name(), num(a), num(b)),
                _ => format!("= {}", num(a)),
            };
            let mut reason = format!(
                "K reaches {}..{} N/m at WOB {} N over the draws, outside f64's {}..{}",
                num(lo),
                num(hi),
                num(wob),
                num(f64::MIN_POSITIVE),
                num(f64::MAX)
            );
            if slot == Some(space::EXPONENT) {
                // ln K = ln K_ref + p ln(wob/wob_ref) must stay inside ln of that range.
                let (k, w) = (
                    space.slot_range(space::STIFFNESS_REF),
                    space.slot_range(space::WOB_REF),
                );
                let up = (wob / w.0).ln();
                let down = (wob / w.1).ln();
                let mut most = f64::INFINITY;
                if up > 0.0 {
                    most = most.min((f64::MAX.ln() - k.1.ln()) / up);
                }
                if down < 0.0 {
                    most = most.min((k.0.ln() - f64::MIN_POSITIVE.ln()) / -down);
                }
                reason += &format!(
                    ": at this WOB the exponent's draws must stay below {}",
                    num(most)
                );
            }
            return Err(InputError::new(
                format!("{}:{}: {}", self.file, p.line, p.key),
                value,
                reason,
            ));
        }
        Ok(())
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
fn physics_slots(
    ctx: &Ctx,
    hammer: &Section,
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
        let need = |name: &str| {
            hammer.required_because(
                ctx,
                name,
                p,
                "required with an elastic hammer (give hammer.length and hammer.area, or hammer.mass alone)",
            )
        };
        let length = need("length")?;
        let area = need("area")?;
        let modulus = hammer.optional(ctx, "modulus", p)?;
        let density = hammer.optional(ctx, "density", p)?;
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
