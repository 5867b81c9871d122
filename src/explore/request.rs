//! Request validation: a query string becomes the same flags the command line takes, parsed by
//! the same clap definitions and value parsers (axes, pulses, gamma, contour levels), then
//! checked against the explorer's own limits. Nothing here touches the file system.

use clap::{CommandFactory, FromArgMatches, Parser};

use crate::cli::mapfig::MapStyle;
use crate::cli::model_args::ModelArgs;
use crate::cli::{non_negative, non_negative_axis, positive, positive_axis};
use crate::engine::{Backend, Model, Quantity};
use crate::render::Colormap;
use crate::sample::Axis;
use crate::InputError;

/// Most points on one axis of a view.
pub const MAX_AXIS: usize = 2048;
/// Most cases of a view that needs the time-stepped solver (the closed form takes up to
/// `MAX_AXIS` squared).
pub const MAX_STEPPED_CASES: usize = 512 * 512;
/// Longest query string accepted.
pub const MAX_QUERY: usize = 4096;

/// Keys every request may carry that are not flags: the client's id and the generation of its
/// request (a newer generation cancels an older one), and an export's format.
const CONTROL_KEYS: [&str; 3] = ["client", "gen", "format"];

/// The view of a map: the grid, the quantity, the model and how it is drawn.
#[derive(Debug, Parser)]
#[command(no_binary_name = true, allow_negative_numbers = true)]
pub struct ViewArgs {
    #[arg(long, allow_hyphen_values = true, value_parser = positive_axis, default_value = "1e-2:1e2:512:log")]
    pub kappa: Axis,
    #[arg(long, allow_hyphen_values = true, value_parser = non_negative_axis, default_value = "0:1:512")]
    pub lambda: Axis,
    #[arg(long, value_enum, default_value = "eta")]
    pub quantity: Quantity,
    #[arg(long, value_enum, default_value = "viridis")]
    pub colormap: Colormap,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    #[command(flatten)]
    pub style: MapStyle,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// One case: what `sweetspot point --kappa K --lambda L` takes.
#[derive(Debug, Parser)]
#[command(no_binary_name = true, allow_negative_numbers = true)]
pub struct CaseArgs {
    #[arg(long, allow_hyphen_values = true, value_parser = positive)]
    pub kappa: f64,
    #[arg(long, allow_hyphen_values = true, value_parser = non_negative)]
    pub lambda: f64,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// A checked view.
#[derive(Debug)]
pub struct View {
    pub args: ViewArgs,
    pub model: Model,
}

impl View {
    /// The key of the computed grid in the server's cache: everything the values depend on.
    pub fn grid_key(&self) -> String {
        format!(
            "{:?}|{:?}|{}|{}|{:?}",
            self.args.kappa,
            self.args.lambda,
            self.args.quantity.name(),
            self.args.backend.name(),
            self.model
        )
    }

    pub fn cases(&self) -> usize {
        self.args.kappa.n * self.args.lambda.n
    }
}

/// A decoded query: key/value pairs in order.
#[derive(Debug, Default)]
pub struct Query {
    pub pairs: Vec<(String, String)>,
}

impl Query {
    /// Splits and percent-decodes a query string (`a=1&b=x%3Ay`, `+` as a space).
    pub fn parse(text: &str) -> Result<Query, InputError> {
        if text.len() > MAX_QUERY {
            return Err(InputError::new(
                "query",
                format!("({} bytes)", text.len()),
                format!("is longer than {MAX_QUERY} bytes"),
            ));
        }
        let mut pairs = Vec::new();
        for part in text.split('&').filter(|p| !p.is_empty()) {
            let (k, v) = part.split_once('=').unwrap_or((part, ""));
            let (k, v) = (decode(k)?, decode(v)?);
            if pairs.iter().any(|(seen, _): &(String, String)| *seen == k) {
                return Err(InputError::new(k, v, "is given twice"));
            }
            pairs.push((k, v));
        }
        Ok(Query { pairs })
    }

    pub fn get(&self, key: &str) -> Option<&str> {
        self.pairs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The pairs as command-line flags for `C` (`bit_length=2` -> `--bit-length=2`; a switch
    /// is given with 1/true and left out with 0/false/empty), control keys left out. A key
    /// that is no flag of `C` is an error naming it.
    fn flags<C: CommandFactory>(&self, refused: &[&str]) -> Result<Vec<String>, InputError> {
        let cmd = C::command();
        let mut out = Vec::new();
        for (k, v) in &self.pairs {
            if CONTROL_KEYS.contains(&k.as_str()) {
                continue;
            }
            let long = k.replace('_', "-");
            let arg = cmd
                .get_arguments()
                .find(|a| a.get_long() == Some(long.as_str()))
                .filter(|_| !refused.contains(&long.as_str()))
                .ok_or_else(|| InputError::new(k, v, "is not a parameter of this request"))?;
            if arg.get_action().takes_values() {
                out.push(format!("--{long}={v}"));
            } else {
                match v.as_str() {
                    "1" | "true" | "on" => out.push(format!("--{long}")),
                    "0" | "false" | "off" | "" => {}
                    _ => return Err(InputError::new(k, v, "is a switch: give 1 or 0")),
                }
            }
        }
        Ok(out)
    }

    /// Parses the pairs with the clap definition `C`, as the command line would.
    fn parse_as<C: CommandFactory + FromArgMatches>(
        &self,
        refused: &[&str],
    ) -> Result<C, BadRequest> {
        let flags = self.flags::<C>(refused)?;
        let cmd = C::command();
        let matches = cmd.try_get_matches_from(&flags).map_err(clap_error)?;
        C::from_arg_matches(&matches).map_err(clap_error)
    }

    /// The client's id and the generation of this request, when both are given.
    pub fn ticket(&self) -> Result<Option<(String, u64)>, InputError> {
        let (Some(client), Some(gen)) = (self.get("client"), self.get("gen")) else {
            return Ok(None);
        };
        if client.is_empty()
            || client.len() > 64
            || !client
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-')
        {
            return Err(InputError::new(
                "client",
                client,
                "must be 1 to 64 letters, digits or '-'",
            ));
        }
        let gen: u64 = gen
            .parse()
            .map_err(|_| InputError::new("gen", gen, "must be a whole number"))?;
        Ok(Some((client.to_string(), gen)))
    }
}

/// Flags of the command line the explorer does not take: files (csv pulses and their time
/// unit), and the bare grid image.
const REFUSED: [&str; 3] = ["time-unit", "time-scale", "bare"];

/// A request that cannot be answered: one line that names the key and the value.
#[derive(Debug, Clone, PartialEq)]
pub struct BadRequest(pub String);

impl std::fmt::Display for BadRequest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<InputError> for BadRequest {
    fn from(e: InputError) -> Self {
        BadRequest(e.to_string())
    }
}

/// A clap error's first paragraph on one line, without its `error: ` prefix: it names the
/// flag and the value (or the missing flags, on the lines after the first).
fn clap_error(e: clap::Error) -> BadRequest {
    let text = e.render().to_string();
    let para: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    let line = para.join(" ");
    BadRequest(line.strip_prefix("error: ").unwrap_or(&line).to_string())
}

/// The model of a request, refusing what would read a file or sweep the pulse parameter.
fn model(args: &ModelArgs) -> Result<Model, InputError> {
    if args.pulse.trim_start().starts_with("csv:") {
        return Err(InputError::new(
            "pulse",
            &args.pulse,
            "the explorer reads no files: give exp, rect:D, texp, halfsine:D or stepped:R",
        ));
    }
    let (model, spec) = args.model(None, None)?;
    if spec.sweep.is_some() {
        return Err(InputError::new(
            "pulse",
            &args.pulse,
            "the explorer maps over (kappa, lambda): give one parameter value",
        ));
    }
    Ok(model)
}

/// A view from a query, checked like `sweetspot map` checks its flags, and capped in size.
pub fn view(q: &Query) -> Result<View, BadRequest> {
    let args: ViewArgs = q.parse_as::<ViewArgs>(&REFUSED)?;
    let model = model(&args.model)?;
    for (key, axis) in [("kappa", &args.kappa), ("lambda", &args.lambda)] {
        if axis.n > MAX_AXIS {
            return Err(InputError::new(
                key,
                axis.spec(),
                format!("has more than {MAX_AXIS} points"),
            )
            .into());
        }
    }
    crate::figures::map::MapFigureStyle::from(&args.style).check()?;
    let v = View { args, model };
    if !v.model.uses_closed_form() && v.cases() > MAX_STEPPED_CASES {
        return Err(InputError::new(
            "kappa",
            v.args.kappa.spec(),
            format!(
                "{} x {} cases is more than the time-stepped solver's {MAX_STEPPED_CASES} in the explorer",
                v.args.kappa.n, v.args.lambda.n
            ),
        )
        .into());
    }
    Ok(v)
}

/// One case from a query.
pub fn case(q: &Query) -> Result<(CaseArgs, Model), BadRequest> {
    let args: CaseArgs = q.parse_as::<CaseArgs>(&REFUSED)?;
    let model = model(&args.model)?;
    Ok((args, model))
}

/// Percent-decoding of one key or value (`+` is a space); the result must be UTF-8.
fn decode(s: &str) -> Result<String, InputError> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'+' => out.push(b' '),
            b'%' => {
                let hex = b
                    .get(i + 1..i + 3)
                    .and_then(|h| std::str::from_utf8(h).ok())
                    .and_then(|h| u8::from_str_radix(h, 16).ok())
                    .ok_or_else(|| InputError::new("query", s, "has a bad %-escape"))?;
                out.push(hex);
                i += 2;
            }
            c => out.push(c),
        }
        i += 1;
    }
    String::from_utf8(out).map_err(|_| InputError::new("query", s, "is not UTF-8"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_escapes_and_plus() {
        let q = Query::parse("kappa=1e-2%3A1e2%3A64%3Alog&title=a+b").unwrap();
        assert_eq!(q.get("kappa"), Some("1e-2:1e2:64:log"));
        assert_eq!(q.get("title"), Some("a b"));
        assert!(Query::parse("a=%zz").is_err());
        assert!(Query::parse("a=%e2%28").is_err());
        assert!(Query::parse("a=1&a=2").is_err());
    }

    #[test]
    fn a_view_takes_the_command_line_parsers() {
        let q = Query::parse("kappa=0.1:10:32:log&lambda=0:2:16&bit_length=2&passes=3&log_color=1")
            .unwrap();
        let v = view(&q).unwrap();
        assert_eq!(v.args.kappa, Axis::new(0.1, 10.0, 32, true));
        assert_eq!(v.args.lambda, Axis::new(0.0, 2.0, 16, false));
        assert!(v.args.style.log_color);
        assert_eq!(v.model.bit.map(|b| b.tau_b), Some(2.0));
        // Same model as the command line gives.
        let cli = ModelArgs::try_parse_from_args(&["--bit-length=2", "--passes=3"]);
        assert_eq!(v.model, cli.model(None, None).unwrap().0);
    }

    #[test]
    fn bad_values_name_their_key() {
        for (query, needle) in [
            ("kappa=0:1:10", "--kappa"),
            ("lambda=1:0:10", "--lambda"),
            ("gamma=0.5", "--gamma"),
            ("quantity=speed", "--quantity"),
            ("pulse=csv:x.csv", "pulse"),
            ("pulse=rect:0.5:8:16", "pulse"),
            ("kappa=1:2:5000", "kappa"),
            ("colour=red", "colour"),
            ("time_unit=s", "time_unit"),
            ("log_color=maybe", "log_color"),
            ("passes=3", "--passes"),
        ] {
            let e = Query::parse(query)
                .map_err(BadRequest::from)
                .and_then(|q| view(&q))
                .unwrap_err();
            let text = e.to_string();
            assert!(text.contains(needle), "{query}: {text}");
            assert!(!text.contains('\n'), "{query}: one line: {text}");
        }
    }

    #[test]
    fn stepped_views_are_capped() {
        let q = Query::parse("kappa=1:2:1024&lambda=0:1:512&gamma=2").unwrap();
        assert!(view(&q).unwrap_err().to_string().contains("time-stepped"));
        let q = Query::parse("kappa=1:2:2048&lambda=0:1:2048").unwrap();
        assert!(view(&q).is_ok());
    }

    impl ModelArgs {
        fn try_parse_from_args(flags: &[&str]) -> ModelArgs {
            #[derive(Parser)]
            #[command(no_binary_name = true)]
            struct M {
                #[command(flatten)]
                m: ModelArgs,
            }
            M::try_parse_from(flags).unwrap().m
        }
    }
}
