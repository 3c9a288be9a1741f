//! The sample plan: which parameter values each sample of a sweep runs with, and its seed.
//!
//! # What `samples: N` means
//! The list and grid dimensions are enumerated: their cartesian product gives the
//! *combinations* (one, if there are none). Each combination runs `N` samples, so the plan
//! has `combinations × N` samples in all ([`Plan::total`]). Sample `i` is sample
//! `k = i % N` of combination `c = i / N`; the combinations count like an odometer, the
//! last enumerated dimension of the `--vary` list fastest.
//!
//! The drawn dimensions (uniform, normal, pct) take their `N` values from one Latin
//! hypercube per dimension, shared by every combination (common random numbers: two
//! combinations differ only in their enumerated values, never in their draws). With no
//! drawn dimension, the `N` samples of a combination differ only in their run seeds.
//!
//! # Latin hypercube
//! For each drawn dimension: `[0, 1)` cut into `N` equal strata; the strata shuffled by
//! Fisher–Yates, then one uniform draw inside each; sample `k` takes the `k`-th of these
//! and maps it through the dimension's inverse CDF. The RNG is ChaCha8 seeded from the
//! sweep's seed and the dimension's *path* (FNV-1a), so adding, removing or reordering
//! another `--vary` leaves a dimension's values alone. The shuffle and the draws use only
//! `next_u64` (with Lemire's unbiased bounded integers and 53-bit floats of our own), whose
//! ChaCha8 stream is fixed, so a plan does not change when `rand` does.
//!
//! # Determinism
//! Sample `i`'s values depend only on the `--vary` list, the defaults (for `pct`), the
//! seed, `N` and `i`: never on the shard that runs it. Its run seed is
//! [`run_seed`]`(seed, i)`, so any one sample replays alone.

use std::str::FromStr;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::dist::{Dist, Vary};

/// Most samples one plan may have (combinations × N).
pub const MAX_TOTAL_SAMPLES: u64 = 1_000_000;

/// Why a plan was not made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The defaults are not aligned with the `--vary` list.
    #[error("plan the sweep: {defaults} default values for {vary} `--vary` parameters")]
    DefaultsLength {
        /// Parameters varied.
        vary: usize,
        /// Defaults given.
        defaults: usize,
    },
    /// `--samples 0`, or more than [`MAX_TOTAL_SAMPLES`].
    #[error(
        "plan the sweep: `--samples {samples}`: expected 1 to {}",
        MAX_TOTAL_SAMPLES
    )]
    Samples {
        /// The sample count given.
        samples: u64,
    },
    /// More than [`MAX_TOTAL_SAMPLES`] samples in all.
    #[error(
        "plan the sweep: {combinations} list/grid combinations × {samples} samples is more \
             than {} samples; expected fewer grid points or samples",
        MAX_TOTAL_SAMPLES
    )]
    TooLarge {
        /// Combinations of the enumerated dimensions.
        combinations: u128,
        /// Samples per combination.
        samples: u64,
    },
    /// The same path varied twice.
    #[error("plan the sweep: `{path}` is varied twice; expected each path once")]
    DuplicatePath {
        /// The path.
        path: String,
    },
    /// `pct(…)` of a default that is zero or not finite.
    #[error(
        "plan the sweep: `{path}=pct(…)` around a default of {default} varies nothing; \
             expected uniform(a, b) or normal(mu, sigma) for it"
    )]
    PctDefault {
        /// The path.
        path: String,
        /// Its default value.
        default: f64,
    },
    /// A `--partition` that is not `M/N` with `1 ≤ M ≤ N`.
    #[error("read `--partition {text}`: expected M/N with 1 ≤ M ≤ N, e.g. 2/3")]
    Shard {
        /// The text given.
        text: String,
    },
}

/// One shard of a plan: `index` of `of`, 1-based; sample `i` is in it when
/// `i % of == index - 1` (round robin, as [`crate::suite::Partition`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `1..=of`.
    pub index: u64,
    /// Number of shards.
    pub of: u64,
}

impl Shard {
    /// Shard `index` of `of`, if `1 ≤ index ≤ of`.
    pub fn new(index: u64, of: u64) -> Option<Self> {
        (index >= 1 && index <= of).then_some(Self { index, of })
    }

    /// Whether sample `i` belongs to this shard.
    pub fn contains(self, i: u64) -> bool {
        in_shard(i, self.index, self.of)
    }
}

impl FromStr for Shard {
    type Err = PlanError;

    /// Reads `M/N`.
    fn from_str(text: &str) -> Result<Self, PlanError> {
        let err = || PlanError::Shard {
            text: text.to_owned(),
        };
        let (m, n) = text.split_once('/').ok_or_else(err)?;
        let m = m.trim().parse().map_err(|_| err())?;
        let n = n.trim().parse().map_err(|_| err())?;
        Self::new(m, n).ok_or_else(err)
    }
}

impl From<crate::suite::Partition> for Shard {
    fn from(p: crate::suite::Partition) -> Self {
        Self {
            index: p.index as u64,
            of: p.of as u64,
        }
    }
}

impl std::fmt::Display for Shard {
    /// `M/N`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.of)
    }
}

/// Whether sample `i` is in shard `m` of `n` (1-based, round robin: `i % n == m - 1`);
/// false when `m` is not in `1..=n`.
pub fn in_shard(i: u64, m: u64, n: u64) -> bool {
    m >= 1 && m <= n && i % n == m - 1
}

/// SplitMix64's step: the golden-ratio increment, then its finalizer (Steele, Lea and
/// Flood 2014). A bijection of `u64`.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed sample `index` of a sweep with seed `seed` runs the twin with:
/// `splitmix64(splitmix64(seed) + index)`. Distinct indices give distinct seeds.
pub fn run_seed(seed: u64, index: u64) -> u64 {
    splitmix64(splitmix64(seed).wrapping_add(index))
}

/// 64-bit FNV-1a: a hash of a path that no Rust release changes.
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xCBF2_9CE4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3)
    })
}

/// One dimension of the plan.
#[derive(Debug, Clone, PartialEq)]
enum Axis {
    /// Drawn: the value of each of the `N` samples of a combination.
    Drawn(Vec<f64>),
    /// Enumerated: its values.
    Listed(Vec<f64>),
}

/// One sample of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplePoint {
    /// Its index in the whole plan.
    pub index: u64,
    /// The seed its run uses ([`run_seed`]).
    pub seed: u64,
    /// The parameter values, aligned with the `--vary` list.
    pub values: Vec<f64>,
}

/// The whole plan of a sweep (see the module docs for its layout).
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    axes: Vec<Axis>,
    per_combination: u64,
    combinations: u64,
    seed: u64,
}

impl Plan {
    /// The plan for `vary` (with `defaults` aligned to it: the parameters' default values,
    /// used by `pct`), `samples` per combination and `seed`.
    pub fn new(
        vary: &[Vary],
        defaults: &[f64],
        samples: u64,
        seed: u64,
    ) -> Result<Self, PlanError> {
        if vary.len() != defaults.len() {
            return Err(PlanError::DefaultsLength {
                vary: vary.len(),
                defaults: defaults.len(),
            });
        }
        if samples == 0 || samples > MAX_TOTAL_SAMPLES {
            return Err(PlanError::Samples { samples });
        }
        for (i, v) in vary.iter().enumerate() {
            if vary[..i].iter().any(|w| w.path == v.path) {
                return Err(PlanError::DuplicatePath {
                    path: v.path.clone(),
                });
            }
        }
        let combinations = vary
            .iter()
            .filter_map(|v| v.dist.enumerate())
            .try_fold(1u128, |c, l| c.checked_mul(l.len() as u128))
            .unwrap_or(u128::MAX);
        if combinations.saturating_mul(u128::from(samples)) > u128::from(MAX_TOTAL_SAMPLES) {
            return Err(PlanError::TooLarge {
                combinations,
                samples,
            });
        }
        let axes = vary
            .iter()
            .zip(defaults)
            .map(|(v, &d)| axis(v, d, samples, seed))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            axes,
            per_combination: samples,
            combinations: combinations as u64,
            seed,
        })
    }

    /// Samples in the whole plan: combinations × samples per combination.
    pub fn total(&self) -> u64 {
        self.combinations * self.per_combination
    }

    /// Combinations of the enumerated (list, grid) dimensions; 1 if there are none.
    pub fn combinations(&self) -> u64 {
        self.combinations
    }

    /// Samples per combination (the `N` of `--samples N`).
    pub fn samples_per_combination(&self) -> u64 {
        self.per_combination
    }

    /// Sample `index`, or `None` past the end of the plan.
    pub fn sample(&self, index: u64) -> Option<SamplePoint> {
        if index >= self.total() {
            return None;
        }
        let k = (index % self.per_combination) as usize;
        let mut c = index / self.per_combination;
        let mut values = vec![0.0; self.axes.len()];
        for (v, axis) in values.iter_mut().zip(&self.axes).rev() {
            *v = match axis {
                Axis::Drawn(col) => *col.get(k)?,
                Axis::Listed(list) => {
                    let n = list.len() as u64;
                    let digit = c % n;
                    c /= n;
                    *list.get(digit as usize)?
                }
            };
        }
        Some(SamplePoint {
            index,
            seed: run_seed(self.seed, index),
            values,
        })
    }

    /// Every sample, in index order.
    pub fn iter(&self) -> impl Iterator<Item = SamplePoint> + '_ {
        (0..self.total()).filter_map(|i| self.sample(i))
    }

    /// The samples of `shard`, in index order.
    pub fn shard(&self, shard: Shard) -> impl Iterator<Item = SamplePoint> + '_ {
        (0..self.total())
            .filter(move |&i| shard.contains(i))
            .filter_map(|i| self.sample(i))
    }
}

/// One dimension: its enumerated values, or its `n` Latin hypercube values.
fn axis(v: &Vary, default: f64, n: u64, seed: u64) -> Result<Axis, PlanError> {
    let marginal = match v.dist {
        Dist::Uniform { .. } | Dist::Normal { .. } => v.dist.clone(),
        Dist::Pct { pct } => {
            if default == 0.0 || !default.is_finite() {
                return Err(PlanError::PctDefault {
                    path: v.path.clone(),
                    default,
                });
            }
            let (a, b) = (default * (1.0 - pct / 100.0), default * (1.0 + pct / 100.0));
            Dist::Uniform {
                lo: a.min(b),
                hi: a.max(b),
            }
        }
        Dist::List(_) | Dist::Grid { .. } => {
            return Ok(Axis::Listed(v.dist.enumerate().unwrap_or_default()));
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(splitmix64(seed ^ splitmix64(fnv1a(&v.path))));
    let column = latin_hypercube(&mut rng, n as usize)
        .into_iter()
        .map(|u| marginal.quantile(u).unwrap_or(f64::NAN))
        .collect();
    Ok(Axis::Drawn(column))
}

/// `n` points of one Latin hypercube dimension: stratum `s` of `[0, 1)` is `[s/n, (s+1)/n)`;
/// the strata shuffled (Fisher–Yates), then one uniform point inside each.
pub fn latin_hypercube(rng: &mut impl Rng, n: usize) -> Vec<f64> {
    let mut strata: Vec<usize> = (0..n).collect();
    for j in (1..n).rev() {
        let r = below(rng, j as u64 + 1) as usize;
        strata.swap(j, r);
    }
    let n_f = n as f64;
    strata
        .into_iter()
        .map(|s| ((s as f64 + open_unit(rng)) / n_f).min(1.0 - f64::EPSILON / 2.0))
        .collect()
}

/// A uniform integer in `0..bound` (`bound ≥ 1`), unbiased: Lemire's multiply-and-reject.
fn below(rng: &mut impl Rng, bound: u64) -> u64 {
    let threshold = bound.wrapping_neg() % bound;
    loop {
        let m = u128::from(rng.next_u64()) * u128::from(bound);
        if (m as u64) >= threshold {
            return (m >> 64) as u64;
        }
    }
}

/// A uniform float in the open interval (0, 1): 53 random bits, centred in their cell.
fn open_unit(rng: &mut impl Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference SplitMix64 generator seeded with 0 gives 0xE220A8397B1DCDAF first and
    /// 0x6E789E6AA1B965F4 second (its second state is 2 × the increment).
    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(0x9E37_79B9_7F4A_7C15), 0x6E78_9E6A_A1B9_65F4);
    }

    /// FNV-1a's published test vectors: "" → the offset basis, "a" → 0xAF63DC4C8601EC8C.
    #[test]
    fn fnv1a_matches_its_test_vectors() {
        assert_eq!(fnv1a(""), 0xCBF2_9CE4_8422_2325);
        assert_eq!(fnv1a("a"), 0xAF63_DC4C_8601_EC8C);
    }

    #[test]
    fn below_stays_below_its_bound() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for bound in [1u64, 2, 3, 7, 1000, u64::MAX] {
            for _ in 0..100 {
                assert!(below(&mut rng, bound) < bound);
            }
        }
        assert!((0..1000).all(|_| {
            let u = open_unit(&mut rng);
            u > 0.0 && u < 1.0
        }));
    }
}
