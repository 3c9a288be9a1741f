//! The sweep's pure core: distributions from text, the sample plan, the statistics, the
//! report, shards and their merge, the CSV and the SVG. Expected numbers are worked by
//! hand (shown in the comments) or come from published tables, never from the code.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use harness::sweep::dist::MAX_VALUES;
use harness::sweep::plan::{MAX_TOTAL_SAMPLES, splitmix64};
use harness::sweep::report::ANY_FAILURE;
use harness::sweep::stats::{
    Histogram, Z_95, normal_quantile, pearson, quantile_sorted, ranks, spearman, summarize,
    wilson_interval,
};
use harness::sweep::svg::{histogram_caption, scatter_caption};
use harness::sweep::*;
use proptest::prelude::*;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn dist(s: &str) -> Dist {
    s.parse().unwrap_or_else(|e| panic!("{s}: {e}"))
}

fn err(s: &str) -> DistError {
    match s.parse::<Dist>() {
        Ok(d) => panic!("{s} read as {d:?}"),
        Err(e) => e,
    }
}

fn vary(s: &str) -> Vary {
    Vary::parse(s).unwrap_or_else(|e| panic!("{s}: {e}"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep-stats");
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

// ---------------------------------------------------------------- distributions

#[test]
fn every_distribution_reads_with_spaces_and_both_plus_minus_spellings() {
    assert_eq!(dist("uniform(1, 2.5)"), Dist::Uniform { lo: 1.0, hi: 2.5 });
    assert_eq!(
        dist(" normal( -3 , 0.5 ) "),
        Dist::Normal {
            mean: -3.0,
            sigma: 0.5
        }
    );
    for p in ["pct(±5)", "pct(+-5)", "pct(5)", "pct( ± 5 )", "PCT(+- 5)"] {
        assert_eq!(dist(p), Dist::Pct { pct: 5.0 }, "{p}");
    }
    assert_eq!(
        dist("list(1, 2e-3, -4)"),
        Dist::List(vec![1.0, 0.002, -4.0])
    );
    assert_eq!(dist("list(7)"), Dist::List(vec![7.0]));
    assert_eq!(
        dist("grid(0, 1, 5)"),
        Dist::Grid {
            lo: 0.0,
            hi: 1.0,
            n: 5
        }
    );
    assert_eq!(
        dist("grid(0, 1, 5)").enumerate(),
        Some(vec![0.0, 0.25, 0.5, 0.75, 1.0])
    );
    assert_eq!(dist("list(3, 1)").enumerate(), Some(vec![3.0, 1.0]));
    assert_eq!(dist("uniform(0, 1)").enumerate(), None);
    assert!(dist("pct(1)").is_random() && !dist("grid(0,1,2)").is_random());
    let max = format!("grid(0, 1, {MAX_VALUES})");
    assert_eq!(dist(&max).enumerate().map(|v| v.len()), Some(10_000));
}

#[test]
fn a_vary_is_a_dotted_path_and_a_distribution() {
    let v = vary("joints.spring2_n_mm_per_rad=pct(±10)");
    assert_eq!(v.path, "joints.spring2_n_mm_per_rad");
    assert_eq!(v.dist, Dist::Pct { pct: 10.0 });
    assert_eq!(vary(" tendon.k = uniform(1,2)").path, "tendon.k");
    assert_eq!(v.to_string(), "joints.spring2_n_mm_per_rad=pct(±10)");
    for bad in [
        "=pct(5)",
        "joints..k=pct(5)",
        "joints.k.=pct(5)",
        "joints k=pct(5)",
    ] {
        let e = Vary::parse(bad).expect_err(bad);
        assert!(matches!(e, DistError::BadPath { .. }), "{bad}: {e:?}");
        assert!(e.to_string().contains("dotted twin-config path"), "{e}");
    }
    let e = Vary::parse("joints.k").expect_err("no =");
    assert!(e.to_string().contains("expected PATH=DIST"), "{e}");
    assert!(matches!(
        Vary::parse("joints.k=pct(0)"),
        Err(DistError::Percent { .. })
    ));
}

#[test]
fn errors_quote_the_text_and_say_what_is_expected() {
    let cases: [(&str, &str); 19] = [
        ("uniform(3, 1)", "expected a < b, got a = 3, b = 1"),
        ("uniform(2, 2)", "expected a < b"),
        ("grid(1, 0, 3)", "expected a < b"),
        ("normal(0, 0)", "expected sigma > 0, got 0"),
        ("normal(0, -1)", "expected sigma > 0, got -1"),
        (
            "grid(0, 1, 1)",
            "expected a whole number of points 2 ≤ n ≤ 10000, got `1`",
        ),
        ("grid(0, 1, 10001)", "got `10001`"),
        ("grid(0, 1, 2.5)", "got `2.5`"),
        ("uniform(nan, 1)", "`nan` is not finite"),
        ("uniform(0, inf)", "`inf` is not finite"),
        ("normal(1e999, 1)", "`1e999` is not finite"),
        ("list()", "the list is empty"),
        ("list(1,,2)", "`` is not a number"),
        ("uniform(one, 2)", "`one` is not a number"),
        (
            "uniform(1)",
            "uniform takes 2 numbers: uniform(a, b), got 1",
        ),
        ("pct(0)", "expected a percentage 0 < p ≤ 100"),
        ("pct(-5)", "got -5"),
        ("pct(150)", "got 150"),
        ("uniform 1 2", "expected NAME(ARGS)"),
    ];
    for (text, expected) in cases {
        let msg = err(text).to_string();
        assert!(msg.contains(&format!("`{}`", text.trim())), "{text}: {msg}");
        assert!(msg.contains(expected), "{text}: {msg}");
    }
    for text in [
        "",
        "uniform(1, 2",
        "uniform(1, 2))",
        "uniform((1, 2))",
        "(1, 2)",
        "5",
    ] {
        assert!(matches!(err(text), DistError::Syntax { .. }), "{text}");
    }
}

#[test]
fn an_unknown_name_suggests_the_nearest() {
    let e = err("unifrom(1, 2)");
    assert_eq!(
        e,
        DistError::UnknownName {
            text: "unifrom(1, 2)".into(),
            name: "unifrom".into(),
            suggestion: Some("uniform"),
        }
    );
    assert!(e.to_string().contains("did you mean `uniform`?"), "{e}");
    assert!(
        err("gird(0, 1, 3)")
            .to_string()
            .contains("did you mean `grid`?")
    );
    let far = err("lognormal(0, 1)").to_string();
    assert!(!far.contains("did you mean"), "{far}");
    assert!(
        far.contains("expected one of uniform, normal, pct, list, grid"),
        "{far}"
    );
}

#[test]
fn a_list_longer_than_the_cap_is_refused() {
    let ok = format!("list({})", vec!["1"; 10_000].join(","));
    assert_eq!(dist(&ok).enumerate().map(|v| v.len()), Some(10_000));
    let long = format!("list({})", vec!["1"; 10_001].join(","));
    assert!(matches!(
        err(&long),
        DistError::TooMany { count: 10_001, .. }
    ));
}

proptest! {
    #[test]
    fn reading_any_text_never_panics(s in ".{0,40}") {
        let _ = s.parse::<Dist>();
        let _ = Vary::parse(&s);
    }

    #[test]
    fn the_canonical_text_reads_back(
        a in -1e6f64..1e6, w in 1e-6f64..1e6, p in 0.001f64..100.0, n in 2u32..100,
        list in proptest::collection::vec(-1e9f64..1e9, 1..20), kind in 0u8..5,
    ) {
        let d = match kind {
            0 => Dist::Uniform { lo: a, hi: a + w },
            1 => Dist::Normal { mean: a, sigma: w },
            2 => Dist::Pct { pct: p },
            3 => Dist::List(list),
            _ => Dist::Grid { lo: a, hi: a + w, n },
        };
        if let Dist::Uniform { lo, hi } | Dist::Grid { lo, hi, .. } = d {
            prop_assume!(lo < hi);
        }
        prop_assert_eq!(d.to_string().parse::<Dist>(), Ok(d));
    }
}

// ---------------------------------------------------------------- plan

fn plan(vary_texts: &[&str], defaults: &[f64], n: u64, seed: u64) -> Plan {
    let v: Vec<Vary> = vary_texts.iter().map(|t| vary(t)).collect();
    Plan::new(&v, defaults, n, seed).unwrap_or_else(|e| panic!("{e}"))
}

fn column(p: &Plan, dim: usize) -> Vec<f64> {
    p.iter().map(|s| s.values[dim]).collect()
}

#[test]
fn each_drawn_dimension_has_one_sample_in_each_stratum() {
    for n in [1u64, 2, 7, 50, 1000] {
        let p = plan(
            &["a.u=uniform(0, 1)", "b.v=uniform(0, 1)"],
            &[0.0, 0.0],
            n,
            42,
        );
        assert_eq!(p.total(), n);
        for dim in 0..2 {
            // uniform(0, 1) maps u to itself: 0 + (1 − 0)·u.
            let mut strata: Vec<u64> = column(&p, dim)
                .iter()
                .map(|u| (u * n as f64).floor() as u64)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "n = {n}, dim {dim}");
        }
        // The two dimensions are permuted independently.
        if n >= 50 {
            assert_ne!(column(&p, 0), column(&p, 1));
        }
    }
}

#[test]
fn normal_and_pct_dimensions_map_the_strata_through_their_inverse_cdf() {
    let n = 1000u64;
    let p = plan(&["a.x=normal(10, 2)", "b.y=pct(±10)"], &[0.0, 50.0], n, 7);
    let x = column(&p, 0);
    let mean = x.iter().sum::<f64>() / n as f64;
    let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    // A stratified normal sample's mean and spread are within a fraction of a per cent.
    assert!(close(mean, 10.0, 0.01), "mean {mean}");
    assert!(close(sd, 2.0, 0.04), "sd {sd}");
    // The strata of the normal: Φ((x − 10)/2) puts one sample in each [k/n, (k+1)/n).
    let mut strata: Vec<usize> = x
        .iter()
        .map(|v| {
            let u = statrs_cdf((v - 10.0) / 2.0);
            (u * n as f64).floor() as usize
        })
        .collect();
    strata.sort_unstable();
    strata.dedup();
    assert!(strata.len() >= 998, "{} distinct strata", strata.len());
    let y = column(&p, 1);
    let (lo, hi) = (
        y.iter().copied().fold(f64::MAX, f64::min),
        y.iter().copied().fold(f64::MIN, f64::max),
    );
    // pct(±10) of 50 is uniform on [45, 55]; the extreme strata are 10/1000 wide.
    assert!(
        (45.0..45.01).contains(&lo) && (54.99..=55.0).contains(&hi),
        "{lo} {hi}"
    );
}

/// Φ by its own formula, Φ(z) = erfc(−z/√2)/2, through statrs' erfc.
fn statrs_cdf(z: f64) -> f64 {
    0.5 * statrs::function::erf::erfc(-z / std::f64::consts::SQRT_2)
}

#[test]
fn lists_and_grids_are_enumerated_and_each_combination_gets_the_same_draws() {
    let p = plan(
        &[
            "a.l=list(10, 20, 30)",
            "b.u=uniform(0, 1)",
            "c.g=grid(0, 1, 3)",
        ],
        &[0.0; 3],
        2,
        1,
    );
    assert_eq!(
        (p.combinations(), p.samples_per_combination(), p.total()),
        (9, 2, 18)
    );
    // i = c·2 + k; c = l·3 + g (the last enumerated dimension fastest).
    let expect = |i: u64| {
        let c = i / 2;
        (
            [10.0, 20.0, 30.0][(c / 3) as usize],
            [0.0, 0.5, 1.0][(c % 3) as usize],
        )
    };
    let first = p.sample(0).expect("sample 0").values[1];
    let second = p.sample(1).expect("sample 1").values[1];
    assert_ne!(first, second);
    for s in p.iter() {
        assert_eq!(
            (s.values[0], s.values[2]),
            expect(s.index),
            "sample {}",
            s.index
        );
        assert_eq!(s.values[1], if s.index % 2 == 0 { first } else { second });
    }
    assert_eq!(p.sample(18), None);
    // Only enumerated dimensions: N samples per combination differing only in seed.
    let q = plan(&["a.l=list(1, 2)"], &[0.0], 3, 1);
    let v: Vec<(f64, u64)> = q.iter().map(|s| (s.values[0], s.seed)).collect();
    assert_eq!(
        v.iter().map(|x| x.0).collect::<Vec<_>>(),
        [1.0, 1.0, 1.0, 2.0, 2.0, 2.0]
    );
}

#[test]
fn a_sample_depends_only_on_the_plan_inputs_and_its_index() {
    let texts = ["a.x=normal(0, 1)", "b.y=grid(1, 2, 4)"];
    let p = plan(&texts, &[0.0, 0.0], 25, 99);
    assert_eq!(p, plan(&texts, &[0.0, 0.0], 25, 99));
    let all: Vec<SamplePoint> = p.iter().collect();
    for i in [0, 17, 99] {
        assert_eq!(p.sample(i).as_ref(), all.get(i as usize));
    }
    let mut sharded: Vec<SamplePoint> = (1..=3)
        .flat_map(|m| {
            p.shard(Shard::new(m, 3).expect("shard"))
                .collect::<Vec<_>>()
        })
        .collect();
    sharded.sort_by_key(|s| s.index);
    assert_eq!(sharded, all);
    assert_ne!(
        column(&p, 0),
        column(&plan(&texts, &[0.0, 0.0], 25, 100), 0)
    );
    // A dimension's draws are keyed by its path: another --vary before it changes nothing.
    let wider = plan(
        &["c.z=uniform(0, 1)", texts[0], texts[1]],
        &[0.0; 3],
        25,
        99,
    );
    let shifted: Vec<f64> = wider.iter().map(|s| s.values[1]).collect();
    assert_eq!(shifted, column(&p, 0));
}

#[test]
fn each_sample_has_its_own_replayable_seed() {
    let p = plan(&["a.x=uniform(0, 1)"], &[0.0], 1000, 5);
    let mut seeds: Vec<u64> = p.iter().map(|s| s.seed).collect();
    for (i, s) in seeds.iter().enumerate() {
        assert_eq!(*s, run_seed(5, i as u64));
        assert_eq!(*s, splitmix64(splitmix64(5).wrapping_add(i as u64)));
    }
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), 1000);
    assert_ne!(run_seed(5, 0), run_seed(6, 0));
}

#[test]
fn bad_plans_are_refused_with_a_reason() {
    let v = |t: &[&str]| t.iter().map(|s| vary(s)).collect::<Vec<_>>();
    let one = v(&["a.x=uniform(0, 1)"]);
    assert!(matches!(
        Plan::new(&one, &[], 10, 0),
        Err(PlanError::DefaultsLength {
            vary: 1,
            defaults: 0
        })
    ));
    assert!(matches!(
        Plan::new(&one, &[0.0], 0, 0),
        Err(PlanError::Samples { samples: 0 })
    ));
    assert!(Plan::new(&one, &[0.0], MAX_TOTAL_SAMPLES, 0).is_ok());
    assert!(Plan::new(&one, &[0.0], MAX_TOTAL_SAMPLES + 1, 0).is_err());
    let e = Plan::new(&v(&["a.x=pct(5)"]), &[0.0], 10, 0).expect_err("pct of 0");
    assert!(
        e.to_string()
            .contains("`a.x=pct(…)` around a default of 0 varies nothing"),
        "{e}"
    );
    assert!(Plan::new(&v(&["a.x=pct(5)"]), &[f64::NAN], 10, 0).is_err());
    let e = Plan::new(&v(&["a.x=pct(5)", "a.x=list(1)"]), &[1.0, 1.0], 10, 0).expect_err("dup");
    assert!(e.to_string().contains("`a.x` is varied twice"), "{e}");
    let big = v(&[
        "a=grid(0,1,10000)",
        "b=grid(0,1,10000)",
        "c=grid(0,1,10000)",
    ]);
    let e = Plan::new(&big, &[0.0; 3], 2, 0).expect_err("too large");
    assert!(
        matches!(
            e,
            PlanError::TooLarge {
                combinations: 1_000_000_000_000,
                samples: 2
            }
        ),
        "{e:?}"
    );
    // A pct of a negative default stays ordered.
    let neg = Plan::new(&v(&["a.x=pct(±10)"]), &[-5.0], 20, 0).expect("negative default");
    assert!(neg.iter().all(|s| (-5.5..=-4.5).contains(&s.values[0])));
}

#[test]
fn shards_are_round_robin_and_cover_every_sample_once() {
    assert!(in_shard(5, 3, 3) && in_shard(0, 1, 3) && !in_shard(5, 1, 3));
    assert!(!in_shard(0, 0, 3) && !in_shard(0, 4, 3) && !in_shard(0, 1, 0));
    for i in 0..100u64 {
        assert_eq!((1..=4).filter(|&m| in_shard(i, m, 4)).count(), 1);
    }
    assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, of: 3 }));
    assert_eq!(
        " 1 / 1 ".parse::<Shard>().map(|s| s.to_string()),
        Ok("1/1".to_owned())
    );
    for bad in ["0/3", "4/3", "a/b", "3", "1/0", "-1/2"] {
        let e = bad.parse::<Shard>().expect_err(bad);
        assert!(e.to_string().contains("expected M/N with 1 ≤ M ≤ N"), "{e}");
    }
    let p: harness::suite::Partition = "2/5".parse().expect("partition");
    assert_eq!(Shard::from(p), Shard { index: 2, of: 5 });
}

// ---------------------------------------------------------------- statistics

#[test]
fn wilson_interval_matches_the_hand_computation() {
    // 8/10, z = 1.959964: z² = 3.841459; denominator 1 + 0.3841459 = 1.3841459;
    // centre (0.8 + 0.1920729)/1.3841459 = 0.716742;
    // half 1.959964·√(0.016 + 0.0096036)/1.3841459 = 0.226578 → [0.490164, 0.943320].
    let ci = wilson_interval(8, 10, Z_95).expect("8/10");
    assert!(
        close(ci.lo, 0.4902, 5e-5) && close(ci.hi, 0.9433, 5e-5),
        "{ci:?}"
    );
    // 0/10: centre = half = 0.1920729/1.3841459, so lo = 0, hi = 0.3841459/1.3841459.
    let ci = wilson_interval(0, 10, Z_95).expect("0/10");
    assert!(
        close(ci.lo, 0.0, 1e-12) && close(ci.hi, 0.277533, 1e-6),
        "{ci:?}"
    );
    // 10/10 mirrors it.
    let ci = wilson_interval(10, 10, Z_95).expect("10/10");
    assert!(
        close(ci.lo, 1.0 - 0.277533, 1e-6) && close(ci.hi, 1.0, 1e-12),
        "{ci:?}"
    );
    assert_eq!(wilson_interval(0, 0, Z_95), None);
    assert_eq!(wilson_interval(3, 2, Z_95), None);
}

#[test]
fn normal_quantile_matches_the_tables() {
    // Φ⁻¹ from standard tables.
    let cases = [
        (0.975, 1.959_963_985),
        (0.025, -1.959_963_985),
        (0.5, 0.0),
        (0.99, 2.326_347_874),
        (0.841_344_746_068_542_9, 1.0), // Φ(1)
        (0.001, -3.090_232_306),
    ];
    for (p, z) in cases {
        let q = normal_quantile(p).expect("in (0, 1)");
        assert!(close(q, z, 1e-9), "Φ⁻¹({p}) = {q}, expected {z}");
    }
    assert!(close(Z_95, 1.959_963_985, 1e-9));
    for p in [0.0, 1.0, -0.1, 1.5, f64::NAN] {
        assert_eq!(normal_quantile(p), None, "{p}");
    }
}

#[test]
fn quantiles_and_summaries_interpolate_between_order_statistics() {
    let v = [1.0, 2.0, 3.0, 4.0];
    // h = 3p: p = .5 → 1.5 → 2.5; p = .25 → 0.75 → 1.75; p = 1 → 4.
    assert_eq!(quantile_sorted(&v, 0.5), Some(2.5));
    assert_eq!(quantile_sorted(&v, 0.25), Some(1.75));
    assert_eq!(quantile_sorted(&v, 1.0), Some(4.0));
    assert_eq!(quantile_sorted(&[], 0.5), None);
    assert_eq!(quantile_sorted(&v, 1.5), None);
    let s = summarize(&[3.0, 1.0, f64::NAN, 2.0, 4.0, f64::INFINITY]).expect("four finite");
    assert_eq!(
        (s.count, s.min, s.median, s.max, s.mean),
        (4, 1.0, 2.5, 4.0, 2.5)
    );
    // p05: h = 0.15 → 1.15; p95: h = 2.85 → 3.85.
    assert!(
        close(s.p05, 1.15, 1e-12) && close(s.p95, 3.85, 1e-12),
        "{s:?}"
    );
    assert_eq!(summarize(&[f64::NAN]), None);
}

#[test]
fn histogram_bins_run_from_min_to_max() {
    let v: Vec<f64> = (0..=10).map(f64::from).collect();
    // Width 2: [0,2) 0 1 · [2,4) 2 3 · [4,6) · [6,8) · [8,10] 8 9 10.
    let h = Histogram::new(&v, 5).expect("values");
    assert_eq!(
        (h.lo, h.hi, h.counts.clone()),
        (0.0, 10.0, vec![2, 2, 2, 2, 3])
    );
    assert_eq!(h.bin_width(), 2.0);
    let flat = Histogram::new(&[3.0, 3.0, f64::NAN], 20).expect("values");
    assert_eq!(flat.counts, vec![2]);
    assert_eq!(Histogram::new(&[], 5), None);
}

#[test]
fn spearman_uses_average_ranks_for_ties() {
    assert_eq!(ranks(&[10.0, 20.0, 20.0, 30.0]), [1.0, 2.5, 2.5, 4.0]);
    assert_eq!(ranks(&[3.0, 1.0, 2.0]), [3.0, 1.0, 2.0]);
    // y = 5 6 7 8 7 ranks 1 2 3.5 5 3.5; deviations from 3: x −2 −1 0 1 2,
    // y −2 −1 .5 2 .5; Σxy = 8, Σx² = 10, Σy² = 9.5 → ρ = 8/√95.
    let x = [1.0, 2.0, 3.0, 4.0, 5.0];
    let rho = spearman(&x, &[5.0, 6.0, 7.0, 8.0, 7.0]).expect("rho");
    assert!(close(rho, 8.0 / 95f64.sqrt(), 1e-12), "{rho}");
    assert!(close(rho, 0.820_783, 1e-6), "{rho}");
    // No ties: 1 − 6Σd²/(n(n²−1)) with d = −1 1 −1 1 0: 1 − 24/120 = 0.8.
    let rho = spearman(&x, &[2.0, 1.0, 4.0, 3.0, 5.0]).expect("rho");
    assert!(close(rho, 0.8, 1e-12), "{rho}");
}

#[test]
fn spearman_is_one_for_any_monotone_transform() {
    let x: Vec<f64> = (0..40).map(|i| f64::from(i * 7 % 40) - 13.5).collect();
    let up: Vec<f64> = x.iter().map(|v| v.exp()).collect();
    let down: Vec<f64> = x.iter().map(|v| -v.powi(3)).collect();
    assert_eq!(spearman(&x, &up), Some(1.0));
    assert_eq!(spearman(&x, &down), Some(-1.0));
    assert_eq!(spearman(&x, &[1.0; 40]), None);
    assert_eq!(spearman(&x[..1], &up[..1]), None);
    assert_eq!(spearman(&x, &up[..3]), None);
    // Pairs with a NaN are left out.
    assert_eq!(
        spearman(&[1.0, f64::NAN, 3.0, 4.0], &[2.0, 0.0, 5.0, 9.0]),
        Some(1.0)
    );
    assert_eq!(pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]), Some(1.0));
}

// ---------------------------------------------------------------- report

fn header(vary: &[&str], samples: u64, total: u64) -> SweepHeader {
    SweepHeader {
        scenarios: vec!["scenarios/grasp.yaml".into()],
        vary: vary.iter().map(|s| s.to_string()).collect(),
        samples,
        seed: 3,
        total,
    }
}

fn outcome(index: u64, values: &[f64], failed: &[&str], margins: &[(&str, f64)]) -> SampleOutcome {
    SampleOutcome {
        index,
        seed: run_seed(3, index),
        scenario: "scenarios/grasp.yaml".into(),
        values: values.to_vec(),
        passed: failed.is_empty(),
        failed_checks: failed.iter().map(|s| s.to_string()).collect(),
        margins: margins.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
    }
}

/// Ten samples: x = 1…10, y = 10…1; the clearance margin is 5 − x (so ρ(x) = −1,
/// ρ(y) = +1); x = 9 and 10 fail `interference`, x = 10 also fails `grip`.
fn ten() -> (SweepHeader, Vec<SampleOutcome>) {
    let h = header(&["a.x=grid(1,10,10)", "b.y=uniform(0,20)"], 1, 10);
    let o = (1..=10u32)
        .map(|i| {
            let x = f64::from(i);
            let failed: &[&str] = match i {
                9 => &["interference"],
                10 => &["grip", "interference"],
                _ => &[],
            };
            outcome(
                u64::from(i) - 1,
                &[x, 11.0 - x],
                failed,
                &[
                    ("interference.min_finger_clearance_mm", 5.0 - x),
                    ("grip.hold_margin_n", if i == 3 { f64::NAN } else { 2.0 }),
                ],
            )
        })
        .collect();
    (h, o)
}

#[test]
fn the_report_counts_passes_failures_and_margins() {
    let (h, o) = ten();
    let r = SweepReport::from_outcomes(&h, &o).expect("report");
    assert_eq!((r.runs, r.passed, r.pass_rate), (10, 8, Some(0.8)));
    let ci = r.pass_ci95.expect("ci");
    assert!(close(ci.lo, 0.4902, 5e-5) && close(ci.hi, 0.9433, 5e-5));
    assert_eq!(
        r.failures_by_check,
        BTreeMap::from([("grip".to_owned(), 1), ("interference".to_owned(), 2)])
    );
    let m = &r.margins["interference.min_finger_clearance_mm"];
    assert_eq!(
        (m.summary.min, m.summary.median, m.summary.max),
        (-5.0, -0.5, 4.0)
    );
    assert_eq!((m.summary.count, m.missing), (10, 0));
    let g = &r.margins["grip.hold_margin_n"];
    assert_eq!(
        (g.summary.count, g.missing, g.histogram.counts.clone()),
        (9, 1, vec![9])
    );
    assert_eq!(r.method, "Spearman rank correlation");
}

#[test]
fn the_report_finds_the_drivers() {
    let (h, o) = ten();
    let r = SweepReport::from_outcomes(&h, &o).expect("report");
    let rho = |list: &[harness::sweep::report::Correlation], p: &str, t: &str| {
        list.iter()
            .find(|c| c.parameter == p && c.target == t)
            .map(|c| c.rho)
            .unwrap_or_else(|| panic!("{p} × {t}"))
    };
    let clear = "interference.min_finger_clearance_mm";
    assert_eq!(rho(&r.margin_drivers, "a.x", clear), Some(-1.0));
    assert_eq!(rho(&r.margin_drivers, "b.y", clear), Some(1.0));
    assert_eq!(rho(&r.margin_drivers, "a.x", "grip.hold_margin_n"), None);
    // x = 1…10 against the indicator 0…0 1 1: mean 5.5 and 0.2; Σ(x−5.5)(f−0.2) =
    // 3.5 + 4.5 = 8, Σ(x−5.5)² = 82.5, Σ(f−0.2)² = 10·0.2·0.8 = 1.6 → 8/√132.
    let any = rho(&r.failure_drivers, "a.x", ANY_FAILURE).expect("rho");
    assert!(close(any, 8.0 / 132f64.sqrt(), 1e-12) && close(any, 0.696_311, 1e-6));
    assert_eq!(rho(&r.failure_drivers, "a.x", "interference"), Some(any));
    assert!(close(
        rho(&r.failure_drivers, "b.y", "interference").expect("rho"),
        -any,
        1e-12
    ));
    // grip fails at x = 10 only: mean 0.1; Σ(x−5.5)(f−0.1) = 4.5, Σ(f−0.1)² = 10·0.1·0.9
    // = 0.9 → 4.5/√(82.5·0.9) = 0.5222.
    let grip = rho(&r.failure_drivers, "a.x", "grip").expect("rho");
    assert!(close(grip, 4.5 / (82.5f64 * 0.9).sqrt(), 1e-12), "{grip}");
    assert_eq!(r.failure_drivers.len(), 2 * 3);
    let top = r.top_failure_drivers("grip", 3);
    assert_eq!(top.len(), 2);
}

#[test]
fn the_summary_reads_like_the_terminal_line() {
    let (h, o) = ten();
    let text = SweepReport::from_outcomes(&h, &o)
        .expect("report")
        .to_string();
    assert!(
        text.starts_with("8/10 passed (80.0 %, 95 % CI 49.0–94.3 %)\n"),
        "{text}"
    );
    assert!(
        text.contains("failures per check:\n  grip: 1\n  interference: 2\n"),
        "{text}"
    );
    assert!(
        text.contains("  interference.min_finger_clearance_mm: -5.000 / -0.5000 / 4.000\n"),
        "{text}"
    );
    assert!(text.contains("(1 samples without it)"), "{text}");
    assert!(text.contains("Spearman rank correlation"), "{text}");
    assert!(
        text.contains("  interference: a.x ρ = +0.70, b.y ρ = -0.70\n"),
        "{text}"
    );
    let empty = SweepReport::from_outcomes(&h, &[])
        .expect("empty")
        .to_string();
    assert_eq!(empty, "no samples ran (of 10 planned)\n");
    let part = SweepReport::from_outcomes(&h, &o[..4])
        .expect("part")
        .to_string();
    assert!(
        part.starts_with("4/4 passed (100.0 %, 95 % CI 51.0–100.0 %) — 4 of 10 planned"),
        "{part}"
    );
}

#[test]
fn the_report_ignores_order_and_refuses_bad_outcomes() {
    let (h, mut o) = ten();
    let r = SweepReport::from_outcomes(&h, &o).expect("report");
    o.reverse();
    o.swap(2, 7);
    assert_eq!(SweepReport::from_outcomes(&h, &o), Ok(r));
    let mut dup = o.clone();
    dup[1].index = dup[0].index;
    assert!(matches!(
        SweepReport::from_outcomes(&h, &dup),
        Err(ReportError::DuplicateIndex { .. })
    ));
    let mut short = o;
    short[4].values.pop();
    let e = SweepReport::from_outcomes(&h, &short).expect_err("short");
    assert!(
        e.to_string().contains("has 1 parameter values, expected 2"),
        "{e}"
    );
}

// ---------------------------------------------------------------- shards and merge

/// Outcomes for a 2-dimensional plan of 3 × 20 samples, with margins that depend on the
/// values, a margin missing in some samples and NaN in one.
fn synthetic() -> (SweepHeader, Vec<SampleOutcome>) {
    let texts = ["a.x=uniform(0, 1)", "b.y=grid(1, 3, 3)"];
    let p = plan(&texts, &[0.0, 0.0], 20, 11);
    let h = SweepHeader {
        scenarios: vec!["grasp".into(), "release".into()],
        vary: texts.iter().map(|t| t.to_string()).collect(),
        samples: 20,
        seed: 11,
        total: p.total(),
    };
    let o = p
        .iter()
        .map(|s| {
            let (x, y) = (s.values[0], s.values[1]);
            let noise = (s.seed % 1000) as f64 * 1e-4;
            let clear = 1.0 - x - 0.2 * y + noise;
            let mut failed = Vec::new();
            if clear < 0.0 {
                failed.push("interference".to_owned());
            }
            if s.index % 7 == 0 {
                failed.push("grip".to_owned());
            }
            let mut margins = BTreeMap::from([("interference.min_clearance_mm".to_owned(), clear)]);
            if s.index % 11 != 0 {
                let f = if s.index == 5 { f64::NAN } else { x * y };
                margins.insert("grip.hold_margin_n".to_owned(), f);
            }
            SampleOutcome {
                index: s.index,
                seed: s.seed,
                scenario: if s.index < 30 { "grasp" } else { "release" }.into(),
                values: s.values,
                passed: failed.is_empty(),
                failed_checks: failed,
                margins,
            }
        })
        .collect();
    (h, o)
}

fn shard_of(h: &SweepHeader, o: &[SampleOutcome], m: u64, n: u64) -> ShardResults {
    ShardResults {
        header: h.clone(),
        shard: Shard::new(m, n),
        outcomes: o
            .iter()
            .filter(|s| in_shard(s.index, m, n))
            .cloned()
            .collect(),
    }
}

#[test]
fn a_merged_report_equals_the_unsharded_one_to_the_bit() {
    let (h, o) = synthetic();
    let whole = SweepReport::from_outcomes(&h, &o).expect("whole");
    assert!(whole.passed > 0 && whole.passed < whole.runs, "{}", whole);
    let texts: Vec<String> = (1..=3)
        .map(|m| shard_of(&h, &o, m, 3).to_json().expect("json"))
        .collect();
    // Sample 5 (5 % 3 = 2: shard 3/3) has the NaN margin.
    assert!(
        texts[2].contains("null"),
        "the NaN margin is written as null"
    );
    let mut back: Vec<ShardResults> = texts
        .iter()
        .map(|t| ShardResults::from_json(t).expect("read back"))
        .collect();
    back.reverse();
    let merged = merge(back).expect("merge");
    assert_eq!(merged.shard, None);
    assert_eq!(merged.outcomes.len() as u64, h.total);
    let report = SweepReport::from_outcomes(&merged.header, &merged.outcomes).expect("merged");
    assert_eq!(report, whole);
    // The report survives JSON too.
    let json = serde_json::to_string(&report).expect("report json");
    assert_eq!(
        serde_json::from_str::<SweepReport>(&json).expect("read"),
        whole
    );
}

#[test]
fn outcomes_read_back_to_the_bit() {
    let h = header(&["a.x=uniform(0, 1)"], 1, 1);
    let hard = [
        0.1 + 0.2,
        5e-324,
        f64::MAX,
        -0.0038944234373474635,
        1.0 / 3.0,
    ];
    let results = ShardResults {
        header: h,
        shard: None,
        outcomes: hard
            .iter()
            .enumerate()
            .map(|(i, &v)| outcome(i as u64, &[v], &[], &[("m.v", v * 0.5)]))
            .collect(),
    };
    let back = ShardResults::from_json(&results.to_json().expect("json")).expect("read");
    for (a, b) in results.outcomes.iter().zip(&back.outcomes) {
        assert_eq!(a.values[0].to_bits(), b.values[0].to_bits());
        assert_eq!(a.margins["m.v"].to_bits(), b.margins["m.v"].to_bits());
    }
    assert_eq!(back, results);
    let e = ShardResults::from_json("{\"header\": 1}").expect_err("not results");
    assert!(e.to_string().starts_with("read sweep results: "), "{e}");
}

#[test]
fn merging_files_names_them_in_errors() {
    let (h, o) = synthetic();
    let paths: Vec<PathBuf> = (1..=3)
        .map(|m| {
            let p = tmp(&format!("shard-{m}-of-3.json"));
            shard_of(&h, &o, m, 3).write_json(&p).expect("write");
            p
        })
        .collect();
    assert_eq!(
        merge_files(&paths).expect("merge").outcomes.len() as u64,
        h.total
    );
    let mut other = shard_of(&h, &o, 2, 3);
    other.header.seed = 12;
    let odd = tmp("other-seed.json");
    other.write_json(&odd).expect("write");
    let e = merge_files(&[paths[0].clone(), odd.clone(), paths[2].clone()]).expect_err("seed");
    let msg = e.to_string();
    assert!(
        msg.contains(&odd.display().to_string()) && msg.contains("`seed` is 12, expected 11"),
        "{msg}"
    );
    let missing = tmp("no-such-shard.json");
    let e = merge_files(&[paths[0].clone(), missing]).expect_err("missing file");
    assert!(matches!(e, MergeError::Read(_)), "{e:?}");
}

#[test]
fn merge_refuses_mismatched_duplicated_or_incomplete_shards() {
    let (h, o) = synthetic();
    let shards = |n: u64| (1..=n).map(|m| shard_of(&h, &o, m, n)).collect::<Vec<_>>();
    let missing = merge(vec![shards(3)[0].clone(), shards(3)[2].clone()]).expect_err("2 missing");
    let msg = missing.to_string();
    // Shard 2/3 holds 1, 4, 7, …: 20 of the 60 samples.
    assert!(
        msg.contains("20 of 60 samples missing: 1, 4, 7, 10, 13, 16, 19, 22, 25, 28, …"),
        "{msg}"
    );
    assert!(msg.contains("(is shard 2/3 missing?)"), "{msg}");
    let e = merge(vec![shards(3)[0].clone(), shards(3)[0].clone()]).expect_err("twice");
    assert!(
        e.to_string()
            .contains("sample 0 is in input 1 and again in input 2"),
        "{e}"
    );
    let mut vary = shards(3);
    vary[2].header.vary.pop();
    let e = merge(vary).expect_err("vary");
    assert!(
        matches!(&e, MergeError::HeaderDiffers { field: "vary", file, .. } if file == "input 3"),
        "{e:?}"
    );
    let mut mixed = shards(3);
    mixed[1] = shard_of(&h, &o, 2, 4);
    assert!(matches!(merge(mixed), Err(MergeError::ShardCount { .. })));
    let mut wrong = shards(2);
    wrong[0].shard = Shard::new(2, 2);
    assert!(matches!(
        merge(wrong),
        Err(MergeError::NotInShard { index: 0, .. })
    ));
    let mut past = shards(1);
    past[0].outcomes[0].index = 60;
    let e = merge(past).expect_err("past the end");
    assert!(
        e.to_string()
            .contains("has sample 60, but the sweep has 60 (indices 0 to 59)"),
        "{e}"
    );
    assert!(matches!(merge(Vec::new()), Err(MergeError::NoShards)));
    // Without shard labels, the missing samples are listed without a guess.
    let mut bare = shards(3);
    bare.iter_mut().for_each(|s| s.shard = None);
    bare.pop();
    let msg = merge(bare).expect_err("missing").to_string();
    assert!(
        msg.contains("20 of 60 samples missing: 2, 5,") && !msg.contains("is shard"),
        "{msg}"
    );
}

// ---------------------------------------------------------------- CSV and SVG

#[test]
fn the_csv_has_one_quoted_row_per_sample_in_index_order() {
    let h = header(&["joints.k=uniform(1, 2)"], 2, 2);
    let o = vec![
        outcome(1, &[2.0], &["grip,slip", "say \"hi\""], &[]),
        outcome(0, &[1.5], &[], &[("grip.margin_n", 0.25)]),
    ];
    let mut out = Vec::new();
    write_csv(&h, &o, &mut out).expect("csv");
    let text = String::from_utf8(out).expect("utf-8");
    let expected = format!(
        "index,seed,scenario,joints.k,passed,failed_checks,grip.margin_n\n\
         0,{},scenarios/grasp.yaml,1.5,true,,0.25\n\
         1,{},scenarios/grasp.yaml,2,false,\"grip,slip;say \"\"hi\"\"\",\n",
        run_seed(3, 0),
        run_seed(3, 1)
    );
    assert_eq!(text, expected);
    let file = tmp("table.csv");
    harness::sweep::result::write_csv_file(&h, &o, &file).expect("csv file");
    assert_eq!(std::fs::read_to_string(&file).expect("read"), expected);
}

#[test]
fn the_svg_is_well_formed_with_a_panel_per_margin_and_pair() {
    let (h, o) = synthetic();
    let r = SweepReport::from_outcomes(&h, &o).expect("report");
    let path = tmp("sweep.svg");
    write_svg(&r, &o, &path).expect("svg");
    let text = std::fs::read_to_string(&path).expect("read svg");
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let titles: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .map(str::trim)
        .collect();
    let margins = ["grip.hold_margin_n", "interference.min_clearance_mm"];
    for m in margins {
        assert_eq!(
            titles
                .iter()
                .filter(|t| **t == histogram_caption(m))
                .count(),
            1,
            "{m}"
        );
        for p in ["a.x", "b.y"] {
            assert_eq!(
                titles
                    .iter()
                    .filter(|t| **t == scatter_caption(m, p))
                    .count(),
                1
            );
        }
    }
    let panels = titles
        .iter()
        .filter(|t| t.ends_with(": histogram") || t.contains(" vs "))
        .count();
    assert_eq!(panels, 2 + 2 * 2);
    let empty = SweepReport::from_outcomes(&h, &[]).expect("empty");
    let none = tmp("empty.svg");
    write_svg(&empty, &[], &none).expect("empty svg");
    let text = std::fs::read_to_string(&none).expect("read");
    roxmltree::Document::parse(&text).expect("well-formed XML");
    assert!(text.contains("no margins were recorded"));
}
