//! Distributions from text: `uniform(a,b)`, `normal(mu,sigma)`, `pct(±p)`, `list(v1,…)`,
//! `grid(a,b,n)`, and the `PATH=DIST` of one `--vary`.
//!
//! Every number must be finite; every error quotes the text and says what was expected, so
//! the command line can print it as it is.

use std::fmt;
use std::str::FromStr;

/// Most values a `list(…)` or a `grid(…)` may give: a sweep enumerates each of them, and a
/// typo such as `grid(0,1,100000)` should be refused rather than run for a day.
pub const MAX_VALUES: u64 = 10_000;

/// The distribution names, in the order the help text gives them.
pub const NAMES: [&str; 5] = ["uniform", "normal", "pct", "list", "grid"];

/// What a distribution text should look like, for the errors.
const SHAPE: &str = "NAME(ARGS), one of uniform(a, b), normal(mu, sigma), pct(±p), \
                     list(v1, v2, …), grid(a, b, n)";

/// One parameter's distribution.
#[derive(Debug, Clone, PartialEq)]
pub enum Dist {
    /// Uniform on `[lo, hi]`, `lo < hi`.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Normal with mean `mean` and standard deviation `sigma > 0`.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sigma: f64,
    },
    /// Uniform within ±`pct` % around the parameter's default value (`0 < pct ≤ 100`).
    Pct {
        /// Half-width, percent of the default.
        pct: f64,
    },
    /// Each of these values in turn (enumerated, not drawn).
    List(Vec<f64>),
    /// `n` evenly spaced values from `lo` to `hi`, both included (enumerated).
    Grid {
        /// First value.
        lo: f64,
        /// Last value.
        hi: f64,
        /// Number of values, `2 ≤ n ≤` [`MAX_VALUES`].
        n: u32,
    },
}

impl Dist {
    /// A drawn distribution's value at cumulative probability `u` (clamped into the open
    /// interval (0, 1)); `None` for `pct`, which needs its default first (resolved to a
    /// `Uniform`), and for the enumerated `list` and `grid`.
    pub fn quantile(&self, u: f64) -> Option<f64> {
        let u = u.clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
        match *self {
            Self::Uniform { lo, hi } => Some((lo + (hi - lo) * u).clamp(lo, hi)),
            Self::Normal { mean, sigma } => {
                Some(mean + sigma * super::stats::normal_quantile(u).unwrap_or(0.0))
            }
            Self::Pct { .. } | Self::List(_) | Self::Grid { .. } => None,
        }
    }
}

/// One `--vary PATH=DIST`: a dotted twin-config path and its distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The dotted twin-config path, e.g. `joints.spring2_n_mm_per_rad`.
    pub path: String,
    /// Its distribution.
    pub dist: Dist,
}

/// Why a distribution or a `PATH=DIST` was not read. Each variant quotes the text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DistError {
    /// Not of the shape `NAME(ARGS)`.
    #[error("read distribution `{text}`: expected {}", SHAPE)]
    Syntax {
        /// The distribution text.
        text: String,
    },
    /// A name that is none of [`NAMES`].
    #[error("read distribution `{text}`: unknown distribution `{name}`{}; expected one of \
             uniform, normal, pct, list, grid", did_you_mean(*.suggestion))]
    UnknownName {
        /// The distribution text.
        text: String,
        /// The name given.
        name: String,
        /// The known name nearest to it, if one is near.
        suggestion: Option<&'static str>,
    },
    /// The wrong number of arguments.
    #[error("read distribution `{text}`: {name} takes {expected}, got {got}")]
    Arity {
        /// The distribution text.
        text: String,
        /// The distribution name.
        name: &'static str,
        /// What it takes, e.g. "2 numbers: uniform(a, b)".
        expected: &'static str,
        /// How many arguments were given.
        got: usize,
    },
    /// An argument that is not a number.
    #[error("read distribution `{text}`: `{arg}` is not a number")]
    NotANumber {
        /// The distribution text.
        text: String,
        /// The argument.
        arg: String,
    },
    /// A number that is NaN or infinite (or overflows to infinity).
    #[error("read distribution `{text}`: `{arg}` is not finite; expected a finite number")]
    NotFinite {
        /// The distribution text.
        text: String,
        /// The argument.
        arg: String,
    },
    /// `uniform(a, b)` or `grid(a, b, n)` with `a ≥ b`.
    #[error("read distribution `{text}`: expected a < b, got a = {a}, b = {b}")]
    Order {
        /// The distribution text.
        text: String,
        /// The first bound.
        a: f64,
        /// The second bound.
        b: f64,
    },
    /// `normal(mu, sigma)` with `sigma ≤ 0`.
    #[error("read distribution `{text}`: expected sigma > 0, got {sigma}")]
    Sigma {
        /// The distribution text.
        text: String,
        /// The standard deviation given.
        sigma: f64,
    },
    /// `pct(p)` with `p` outside `(0, 100]`.
    #[error(
        "read distribution `{text}`: expected a percentage 0 < p ≤ 100, as in pct(±5), \
             got {pct}"
    )]
    Percent {
        /// The distribution text.
        text: String,
        /// The percentage given.
        pct: f64,
    },
    /// `grid(a, b, n)` whose `n` is not an integer from 2 to [`MAX_VALUES`].
    #[error(
        "read distribution `{text}`: expected a whole number of points 2 ≤ n ≤ {}, \
             got `{n}`",
        MAX_VALUES
    )]
    GridCount {
        /// The distribution text.
        text: String,
        /// The `n` given.
        n: String,
    },
    /// `list()`.
    #[error("read distribution `{text}`: the list is empty; expected at least one value")]
    EmptyList {
        /// The distribution text.
        text: String,
    },
    /// A list longer than [`MAX_VALUES`].
    #[error(
        "read distribution `{text}`: {count} values, expected at most {}",
        MAX_VALUES
    )]
    TooMany {
        /// The distribution text (cut short).
        text: String,
        /// How many values it has.
        count: usize,
    },
    /// A `--vary` without `=`.
    #[error("read `--vary {text}`: expected PATH=DIST, e.g. joints.spring2_n_mm_per_rad=pct(±10)")]
    NoEquals {
        /// The whole text.
        text: String,
    },
    /// A path that is not dotted identifiers.
    #[error(
        "read `--vary {text}`: path `{path}` is not a dotted twin-config path; expected \
             names of letters, digits and `_` joined by `.`, e.g. joints.spring2_n_mm_per_rad"
    )]
    BadPath {
        /// The whole text.
        text: String,
        /// The path part.
        path: String,
    },
}

fn did_you_mean(s: Option<&'static str>) -> String {
    s.map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default()
}

impl Dist {
    /// Whether values are drawn (uniform, normal, pct) rather than enumerated (list, grid).
    pub fn is_random(&self) -> bool {
        matches!(
            self,
            Self::Uniform { .. } | Self::Normal { .. } | Self::Pct { .. }
        )
    }

    /// The values of an enumerated distribution (list, grid), in order; `None` for a drawn
    /// one. A grid's last value is `hi` exactly.
    pub fn enumerate(&self) -> Option<Vec<f64>> {
        match self {
            Self::List(v) => Some(v.clone()),
            Self::Grid { lo, hi, n } => {
                let last = f64::from(n.saturating_sub(1).max(1));
                Some(
                    (0..*n)
                        .map(|k| {
                            if k + 1 == *n {
                                *hi
                            } else {
                                lo + (hi - lo) * (f64::from(k) / last)
                            }
                        })
                        .collect(),
                )
            }
            _ => None,
        }
    }
}

impl FromStr for Dist {
    type Err = DistError;

    /// Reads `uniform(a,b)`, `normal(mu,sigma)`, `pct(±p)` (also `pct(+-p)`, `pct(p)`),
    /// `list(v1,…)` or `grid(a,b,n)`; spaces around names and numbers are allowed.
    fn from_str(text: &str) -> Result<Self, DistError> {
        let t = text.trim();
        let syntax = || DistError::Syntax { text: t.to_owned() };
        let (name, rest) = t.split_once('(').ok_or_else(syntax)?;
        let name = name.trim();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(syntax());
        }
        let known = NAMES
            .iter()
            .find(|n| n.eq_ignore_ascii_case(name))
            .ok_or_else(|| DistError::UnknownName {
                text: t.to_owned(),
                name: name.to_owned(),
                suggestion: nearest_name(name),
            })?;
        let inner = rest.strip_suffix(')').ok_or_else(syntax)?;
        if inner.contains(['(', ')']) {
            return Err(syntax());
        }
        let args: Vec<&str> = if inner.trim().is_empty() {
            Vec::new()
        } else {
            inner.split(',').map(str::trim).collect()
        };
        Args { text: t, args }.build(known)
    }
}

/// The arguments of one distribution text, for building it.
struct Args<'a> {
    text: &'a str,
    args: Vec<&'a str>,
}

impl Args<'_> {
    fn build(&self, name: &str) -> Result<Dist, DistError> {
        match name {
            "uniform" => {
                let [a, b] = self.numbers("uniform", "2 numbers: uniform(a, b)")?;
                self.ordered(a, b)?;
                Ok(Dist::Uniform { lo: a, hi: b })
            }
            "normal" => {
                let [mean, sigma] = self.numbers("normal", "2 numbers: normal(mu, sigma)")?;
                if sigma <= 0.0 {
                    return Err(DistError::Sigma {
                        text: self.text.to_owned(),
                        sigma,
                    });
                }
                Ok(Dist::Normal { mean, sigma })
            }
            "pct" => self.pct(),
            "list" => self.list(),
            _ => self.grid(),
        }
    }

    fn arity(&self, name: &'static str, expected: &'static str, n: usize) -> Result<(), DistError> {
        if self.args.len() == n {
            return Ok(());
        }
        Err(DistError::Arity {
            text: self.text.to_owned(),
            name,
            expected,
            got: self.args.len(),
        })
    }

    fn numbers<const N: usize>(
        &self,
        name: &'static str,
        expected: &'static str,
    ) -> Result<[f64; N], DistError> {
        self.arity(name, expected, N)?;
        let mut out = [0.0; N];
        for (o, a) in out.iter_mut().zip(&self.args) {
            *o = number(self.text, a)?;
        }
        Ok(out)
    }

    fn ordered(&self, a: f64, b: f64) -> Result<(), DistError> {
        if a < b {
            return Ok(());
        }
        Err(DistError::Order {
            text: self.text.to_owned(),
            a,
            b,
        })
    }

    fn pct(&self) -> Result<Dist, DistError> {
        self.arity("pct", "1 percentage: pct(±p)", 1)?;
        let arg = self.args[0];
        let bare = arg
            .strip_prefix('±')
            .or_else(|| arg.strip_prefix("+-"))
            .unwrap_or(arg)
            .trim();
        let pct = number(self.text, bare)?;
        if !(pct > 0.0 && pct <= 100.0) {
            return Err(DistError::Percent {
                text: self.text.to_owned(),
                pct,
            });
        }
        Ok(Dist::Pct { pct })
    }

    fn list(&self) -> Result<Dist, DistError> {
        if self.args.is_empty() {
            return Err(DistError::EmptyList {
                text: self.text.to_owned(),
            });
        }
        if self.args.len() as u64 > MAX_VALUES {
            return Err(DistError::TooMany {
                text: self.text.chars().take(60).chain("…".chars()).collect(),
                count: self.args.len(),
            });
        }
        let values = self
            .args
            .iter()
            .map(|a| number(self.text, a))
            .collect::<Result<_, _>>()?;
        Ok(Dist::List(values))
    }

    fn grid(&self) -> Result<Dist, DistError> {
        self.arity("grid", "3 arguments: grid(a, b, n)", 3)?;
        let (a, b) = (
            number(self.text, self.args[0])?,
            number(self.text, self.args[1])?,
        );
        self.ordered(a, b)?;
        let count = self.args[2];
        let n = count
            .parse::<u32>()
            .ok()
            .filter(|n| (2..=MAX_VALUES).contains(&u64::from(*n)))
            .ok_or_else(|| DistError::GridCount {
                text: self.text.to_owned(),
                n: count.to_owned(),
            })?;
        Ok(Dist::Grid { lo: a, hi: b, n })
    }
}

/// One finite number from an argument of `text`.
fn number(text: &str, arg: &str) -> Result<f64, DistError> {
    let v: f64 = arg.parse().map_err(|_| DistError::NotANumber {
        text: text.to_owned(),
        arg: arg.to_owned(),
    })?;
    if !v.is_finite() {
        return Err(DistError::NotFinite {
            text: text.to_owned(),
            arg: arg.to_owned(),
        });
    }
    Ok(v)
}

/// The known name `name` most likely meant: one it begins (from 3 letters on, e.g. `unif`),
/// else the nearest within two edits (the first in [`NAMES`] on a tie).
fn nearest_name(name: &str) -> Option<&'static str> {
    let lower = name.to_ascii_lowercase();
    if lower.len() >= 3
        && let Some(n) = NAMES.iter().find(|n| n.starts_with(&lower))
    {
        return Some(n);
    }
    NAMES
        .iter()
        .map(|n| (strsim::levenshtein(&lower, n), *n))
        .filter(|(d, _)| *d <= 2)
        .min_by_key(|(d, _)| *d)
        .map(|(_, n)| n)
}

impl fmt::Display for Dist {
    /// The canonical text, which reads back as the same distribution.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Uniform { lo, hi } => write!(f, "uniform({lo}, {hi})"),
            Self::Normal { mean, sigma } => write!(f, "normal({mean}, {sigma})"),
            Self::Pct { pct } => write!(f, "pct(±{pct})"),
            Self::List(v) => {
                f.write_str("list(")?;
                for (i, x) in v.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{x}")?;
                }
                f.write_str(")")
            }
            Self::Grid { lo, hi, n } => write!(f, "grid({lo}, {hi}, {n})"),
        }
    }
}

impl Vary {
    /// Reads `PATH=DIST`, e.g. `joints.spring2_n_mm_per_rad=pct(±10)`. The path is only
    /// checked for its shape here; whether the twin's config has it is the caller's check.
    pub fn parse(text: &str) -> Result<Self, DistError> {
        let (path, dist) = text.split_once('=').ok_or_else(|| DistError::NoEquals {
            text: text.to_owned(),
        })?;
        let path = path.trim();
        let ok = !path.is_empty()
            && path.split('.').all(|seg| {
                !seg.is_empty() && seg.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            });
        if !ok {
            return Err(DistError::BadPath {
                text: text.to_owned(),
                path: path.to_owned(),
            });
        }
        Ok(Self {
            path: path.to_owned(),
            dist: dist.parse()?,
        })
    }
}

impl FromStr for Vary {
    type Err = DistError;

    /// As [`Vary::parse`].
    fn from_str(text: &str) -> Result<Self, DistError> {
        Self::parse(text)
    }
}

impl fmt::Display for Vary {
    /// `PATH=DIST` in the canonical form.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.path, self.dist)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_near_name_is_suggested() {
        assert_eq!(nearest_name("unifrom"), Some("uniform"));
        assert_eq!(nearest_name("Norml"), Some("normal"));
        assert_eq!(nearest_name("unif"), Some("uniform"));
        assert_eq!(nearest_name("gird"), Some("grid"));
        assert_eq!(nearest_name("percent"), None);
        assert_eq!(nearest_name("lognormal"), None);
    }

    #[test]
    fn grid_ends_exactly() {
        let d = Dist::Grid {
            lo: 0.1,
            hi: 0.7,
            n: 7,
        };
        let v = d.enumerate().unwrap_or_default();
        assert_eq!(v.len(), 7);
        assert_eq!(v[0], 0.1);
        assert_eq!(v[6], 0.7);
    }
}
