//! Parameter-set generation of `orchestrator::sweep`: grid lists and ranges, product and zip,
//! seeded random and Latin hypercube samples, CSV files of sets; zipped groups of axes on the
//! command line.

mod support;

use std::path::Path;
use std::process::{Command, Output};

use orchestrator::sweep::params::{
    Distribution, MAX_SETS, grid, parse_axis, parse_dist, product, read_sets, samples,
};
use support::{Model, write_fmu};

fn values(argument: &str) -> Vec<f64> {
    parse_axis(argument)
        .expect("axis")
        .values
        .iter()
        .map(|v| v.parse().expect("number"))
        .collect()
}

#[test]
fn lists_and_linear_ranges_hit_their_endpoints() {
    let axis = parse_axis("plant.payload.m=0,2.5,5").unwrap();
    assert_eq!(axis.name, "plant.payload.m");
    assert_eq!(axis.values, ["0", "2.5", "5"]);
    // a:step:b, b included when reached, each value a + i*step (0.1 + 9*2 = 18.1 < 20).
    let v = values("controller.mu[1]=0.1:2:20");
    assert_eq!(v.len(), 10);
    assert_eq!(v[0], 0.1);
    assert_eq!(v[9], 0.1 + 9.0 * 2.0);
    let v = values("a.x=0:0.1:1");
    assert_eq!(v.len(), 11, "0.1 steps reach 1 despite round-off: {v:?}");
    assert_eq!(v[10], 10.0 * 0.1);
    let v = values("a.x=1:-0.5:0");
    assert_eq!(v, [1.0, 0.5, 0.0]);
    let v = values("a.x=-1:lin:1:5");
    assert_eq!(v, [-1.0, -0.5, 0.0, 0.5, 1.0]);
}

#[test]
fn log_ranges_are_geometric_with_exact_endpoints() {
    let v = values("a.x=1e-3:log:1e3:7");
    assert_eq!(v.len(), 7);
    assert_eq!(v[0], 1e-3);
    assert_eq!(v[6], 1e3);
    for (i, x) in v.iter().enumerate() {
        let expected = 10f64.powi(i as i32 - 3);
        assert!((x / expected - 1.0).abs() < 1e-12, "{i}: {x}");
    }
    assert!(parse_axis("a.x=0:log:1:3").unwrap_err().0.contains("> 0"));
}

#[test]
fn bad_axes_are_refused_with_the_argument() {
    for bad in [
        "a.x",
        "a.x=",
        "a.x=1:0:2",
        "a.x=2:1:1",
        "a.x=1:2:x",
        "a.x=1:lin:2:0",
        "a.x=1,,2",
    ] {
        let error = parse_axis(bad).expect_err(bad);
        assert!(error.0.contains(bad), "{bad}: {error}");
    }
}

#[test]
fn grid_product_and_zip_counts() {
    let a = parse_axis("a.x=1,2,3").unwrap();
    let b = parse_axis("b.y=10,20").unwrap();
    let c = parse_axis("c.z=0:1:3").unwrap();
    let sets = grid(&[a.clone(), b.clone(), c.clone()], false).unwrap();
    assert_eq!(sets.len(), 3 * 2 * 4);
    // Last axis fastest; every combination exactly once.
    assert_eq!(sets[0].values[2].1, "0");
    assert_eq!(sets[1].values[2].1, "1");
    let unique: std::collections::HashSet<_> = sets.iter().map(|s| s.values.clone()).collect();
    assert_eq!(unique.len(), 24);
    let zipped = grid(&[a.clone(), parse_axis("b.y=7,8,9").unwrap()], true).unwrap();
    assert_eq!(zipped.len(), 3);
    assert_eq!(
        zipped[2].values,
        [
            ("a.x".to_owned(), "3".to_owned()),
            ("b.y".to_owned(), "9".to_owned())
        ]
    );
    assert!(
        grid(&[a.clone(), b.clone()], true)
            .unwrap_err()
            .0
            .contains("--zip")
    );
    assert!(
        grid(&[a.clone(), a.clone()], false)
            .unwrap_err()
            .0
            .contains("twice")
    );
    // A grid times samples: the product of the groups.
    let dists = [parse_dist("d.w=uniform(0,1)").unwrap()];
    let all = product(vec![
        grid(&[a, b], false).unwrap(),
        samples(&dists, 5, 1, false).unwrap(),
    ])
    .unwrap();
    assert_eq!(all.len(), 6 * 5);
    assert_eq!(all[0].values.len(), 3);
}

#[test]
fn seeded_samples_are_reproducible_and_within_bounds() {
    let dists = [
        parse_dist("plant.oil.beta=uniform(1e9,1.6e9)").unwrap(),
        parse_dist("a.k=loguniform(1e-3,1e3)").unwrap(),
        parse_dist("a.n=normal(5,2)").unwrap(),
    ];
    assert_eq!(dists[1].distribution, Distribution::LogUniform(1e-3, 1e3));
    let one = samples(&dists, 200, 42, false).unwrap();
    let again = samples(&dists, 200, 42, false).unwrap();
    let other = samples(&dists, 200, 43, false).unwrap();
    assert_eq!(one, again);
    assert_ne!(one, other);
    let column = |sets: &[orchestrator::sweep::ParameterSet], d: usize| -> Vec<f64> {
        sets.iter()
            .map(|s| s.values[d].1.parse().unwrap())
            .collect()
    };
    let beta = column(&one, 0);
    assert!(beta.iter().all(|&b| (1e9..1.6e9).contains(&b)));
    let k = column(&one, 1);
    assert!(k.iter().all(|&k| (1e-3..1e3).contains(&k)));
    // Uniform in the logarithm: about half below the geometric mean 1.
    let below = k.iter().filter(|&&k| k < 1.0).count();
    assert!((70..130).contains(&below), "{below} of 200 below 1");
    let n = column(&one, 2);
    let mean = n.iter().sum::<f64>() / 200.0;
    let sd = (n.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 199.0).sqrt();
    assert!(
        (mean - 5.0).abs() < 0.5 && (sd - 2.0).abs() < 0.4,
        "{mean} {sd}"
    );
    for bad in [
        "a.x=uniform(2,1)",
        "a.x=loguniform(0,1)",
        "a.x=normal(0,-1)",
        "a.x=beta(1,2)",
        "a.x=uniform(1)",
    ] {
        assert!(parse_dist(bad).is_err(), "{bad}");
    }
}

#[test]
fn latin_hypercube_puts_one_sample_in_every_stratum() {
    let n = 50;
    let dists = [
        parse_dist("a.x=uniform(0,10)").unwrap(),
        parse_dist("a.y=uniform(-1,1)").unwrap(),
    ];
    let sets = samples(&dists, n, 7, true).unwrap();
    assert_eq!(sets, samples(&dists, n, 7, true).unwrap());
    for (d, (low, high)) in [(0.0, 10.0), (-1.0, 1.0)].into_iter().enumerate() {
        let mut strata = vec![0; n];
        for set in &sets {
            let x: f64 = set.values[d].1.parse().unwrap();
            let stratum = ((x - low) / (high - low) * n as f64).floor() as usize;
            strata[stratum] += 1;
        }
        assert!(strata.iter().all(|&c| c == 1), "parameter {d}: {strata:?}");
    }
    // Plain sampling of the same size almost surely leaves strata empty.
    let plain = samples(&dists, n, 7, false).unwrap();
    let mut strata = vec![0; n];
    for set in &plain {
        let x: f64 = set.values[0].1.parse().unwrap();
        strata[(x / 10.0 * n as f64).floor() as usize] += 1;
    }
    assert!(strata.contains(&0));
}

#[test]
fn csv_files_of_sets() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sets.csv");
    std::fs::write(&path, "a.k, b.mode\n1.5,fast\n2,slow\n").unwrap();
    let sets = read_sets(&path).unwrap();
    assert_eq!(sets.len(), 2);
    assert_eq!(
        sets[1].values,
        [
            ("a.k".to_owned(), "2".to_owned()),
            ("b.mode".to_owned(), "slow".to_owned())
        ]
    );
    std::fs::write(&path, "a.k,b.mode\n1.5,\n").unwrap();
    let error = read_sets(&path).unwrap_err().0;
    assert!(
        error.contains("sets.csv:2") && error.contains("empty"),
        "{error}"
    );
    // Blank lines do not advance the csv reader's own line count; the message counts them.
    std::fs::write(&path, "a.k,b.mode\n\n1.5,fast\n\n\n2,\n").unwrap();
    let error = read_sets(&path).unwrap_err().0;
    assert!(error.contains("sets.csv:6: an empty value"), "{error}");
    std::fs::write(&path, "a.k,b.mode\n1.5\n").unwrap();
    assert!(read_sets(&path).unwrap_err().0.contains("sets.csv"));
}

#[test]
fn a_seed_gives_the_same_sets_on_every_build() {
    // ChaCha8 seeded by `seed_from_u64(42)`: a portable stream, and `Open01` and `shuffle` are
    // value-stable in the locked rand release. Should a rand update change these, the sets of
    // every seeded sweep change with it: the summary's values would no longer match an older
    // sweep with the same seed.
    let dists = [
        parse_dist("a.x=uniform(0,1)").unwrap(),
        parse_dist("a.y=normal(0,1)").unwrap(),
    ];
    let text = |sets: Vec<orchestrator::sweep::ParameterSet>| -> Vec<Vec<String>> {
        sets.into_iter()
            .map(|s| s.values.into_iter().map(|(_, v)| v).collect())
            .collect()
    };
    assert_eq!(
        text(samples(&dists, 3, 42, false).unwrap()),
        [
            ["0.6818961923066714", "0.32487066764649436"],
            ["0.9502754076724841", "-0.5574972195093659"],
            ["0.4275164028565198", "-1.0366098077742314"],
        ]
    );
    assert_eq!(
        text(samples(&dists, 4, 42, true).unwrap()),
        [
            ["0.5365965594934472", "0.7977414152114154"],
            ["0.4430783324031087", "-0.44818417898740076"],
            ["0.08602296295735964", "-0.8381679516330075"],
            ["0.9342890186600481", "0.5038374484391341"],
        ]
    );
}

#[test]
fn the_normal_quantile_is_accurate_into_the_tails() {
    // Reference values of the standard normal quantile (to 16 digits).
    let z = |p: f64| Distribution::Normal(0.0, 1.0).quantile(p);
    for (p, expected) in [
        (0.5, 0.0),
        (0.975, 1.959_963_984_540_054),
        (0.025, -1.959_963_984_540_054),
        (0.001, -3.090_232_306_167_813),
        (1e-10, -6.361_340_902_404_056),
    ] {
        let error = (z(p) - expected).abs();
        assert!(
            error <= 1e-13 * expected.abs().max(1.0),
            "z({p}) = {} not {expected}",
            z(p)
        );
    }
    // The upper tail mirrors the lower one (up to the rounding of 1 - p).
    assert!((z(0.999) + z(0.001)).abs() < 1e-12);
    assert_eq!(
        Distribution::Normal(5.0, 2.0).quantile(0.975),
        5.0 + 2.0 * z(0.975)
    );
}

fn sweep(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .arg("sweep")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run orchestrator")
}

#[test]
fn the_cli_zips_a_group_of_axes_and_takes_the_product_with_the_others() {
    let dir = tempfile::tempdir().unwrap();
    write_fmu(dir.path(), Model::Source);
    // y = k*sin(t) + y0: k and y0 move together, fail_at (never reached) independently.
    let axes = [
        "--grid",
        "source.k=1,2,3",
        "--grid",
        "source.fail_at=-1,5",
        "--grid",
        "source.y0=10,20,30",
    ];
    let mut args = vec!["source.fmu"];
    args.extend(axes);
    args.extend([
        "--zip",
        "source.k,source.y0",
        "--metric",
        "final(source.y)",
        "--jobs",
        "1",
        "--quiet",
        "--output",
        "zipped.csv",
    ]);
    let output = sweep(&args, dir.path());
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let mut reader = csv::Reader::from_path(dir.path().join("zipped.csv")).unwrap();
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    assert_eq!(
        header[..4],
        ["run", "source.k", "source.fail_at", "source.y0"]
    );
    let mut rows: Vec<Vec<String>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(str::to_owned).collect())
        .collect();
    rows.sort_by_key(|r| r[0].parse::<usize>().unwrap());
    let values: Vec<[&str; 3]> = rows
        .iter()
        .map(|r| [r[1].as_str(), r[2].as_str(), r[3].as_str()])
        .collect();
    // The group (k, y0) takes the place of its first axis, k: it varies slowest.
    assert_eq!(
        values,
        [
            ["1", "-1", "10"],
            ["1", "5", "10"],
            ["2", "-1", "20"],
            ["2", "5", "20"],
            ["3", "-1", "30"],
            ["3", "5", "30"],
        ]
    );
    for row in &rows {
        let (k, y0): (f64, f64) = (row[1].parse().unwrap(), row[3].parse().unwrap());
        let y: f64 = row[5].parse().unwrap();
        assert!((y - (k * 1f64.sin() + y0)).abs() < 1e-12, "{row:?}");
    }

    // Errors name the axes and their lengths, and nothing is written.
    let refused = |zip: &[&str]| {
        let mut args = vec!["source.fmu"];
        args.extend(axes);
        args.extend(zip);
        args.extend(["--output", "refused.csv"]);
        let output = sweep(&args, dir.path());
        assert_eq!(output.status.code(), Some(2), "{zip:?}");
        assert!(!dir.path().join("refused.csv").exists());
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    let e = refused(&["--zip", "source.k,source.fail_at"]);
    assert!(
        e.contains("`source.k` has 3") && e.contains("`source.fail_at` has 2"),
        "{e}"
    );
    let e = refused(&["--zip", "source.k,source.y1"]);
    assert!(
        e.contains("`source.y1` is not a --grid axis")
            && e.contains("`source.k`, `source.fail_at`, `source.y0`"),
        "{e}"
    );
    let e = refused(&["--zip", "source.k"]);
    assert!(e.contains("two or more"), "{e}");
    let e = refused(&["--zip", "--zip", "source.k,source.y0"]);
    assert!(e.contains("either"), "{e}");
    // Plain --zip zips every axis, as before.
    let e = refused(&["--zip"]);
    assert!(
        e.contains("--zip: `source.k` has 3 values but `source.fail_at` has 2"),
        "{e}"
    );
}

#[test]
fn bad_timing_is_the_sweep_s_error_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    write_fmu(dir.path(), Model::Source);
    for (option, value, expected) in [
        (
            "--tolerance",
            "-1",
            "tolerance -1 must be positive and finite",
        ),
        (
            "--step",
            "-0.002",
            "step size -0.002 must be positive and finite",
        ),
    ] {
        let output = sweep(
            &[
                "source.fmu",
                "--grid",
                "source.k=1,2",
                option,
                value,
                "--quiet",
                "--output",
                "never.csv",
            ],
            dir.path(),
        );
        let message = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{option}: {message}");
        assert!(message.contains(expected), "{option}: {message}");
        assert!(
            !dir.path().join("never.csv").exists(),
            "no summary for a sweep that never ran"
        );
    }
}

#[test]
fn set_counts_are_limited_before_anything_is_allocated() {
    // Each of these panicked ("capacity overflow"), aborted on allocation or took gigabytes.
    for argument in [
        "x.a=0:lin:5:18446744073709551615",
        "x.a=0:lin:5:100000000",
        "x.a=0:1e-300:1",
    ] {
        let e = parse_axis(argument).unwrap_err().0;
        assert!(
            e.contains("more than the limit of 10000000"),
            "{argument}: {e}"
        );
    }
    let big = |name: &str| parse_axis(&format!("{name}=0:lin:1:1000000")).expect("axis");
    let e = grid(&[big("x.a"), big("x.b")], false).unwrap_err().0;
    assert!(e.contains("1000000 x 1000000"), "{e}");
    assert!(e.contains("limit of 10000000"), "{e}");
    let dist = parse_dist("x.c=uniform(0,1)").expect("dist");
    let e = samples(&[dist], usize::MAX, 0, false).unwrap_err().0;
    assert!(e.contains(&usize::MAX.to_string()), "{e}");
    // The product of groups is checked too (1000 x 100000 > 10^7).
    let a = grid(&[parse_axis("x.a=0:lin:1:1000").unwrap()], false).unwrap();
    let b = grid(&[parse_axis("x.b=0:lin:1:100000").unwrap()], false).unwrap();
    let e = product(vec![a, b]).unwrap_err().0;
    assert!(e.contains("limit of 10000000"), "{e}");
    assert_eq!(MAX_SETS, 10_000_000);
}

#[test]
fn uniform_draws_over_the_whole_range_stay_finite_and_inside() {
    let (a, b) = (-1e308, 1e308);
    let dist = parse_dist("x.a=uniform(-1e308,1e308)").expect("dist");
    for set in samples(&[dist], 1000, 7, false).unwrap() {
        let text = &set.values[0].1;
        let x: f64 = text.parse().unwrap();
        assert!(x.is_finite() && a <= x && x < b, "{x}");
        assert!(text.len() < 30, "written short: {text}");
    }
    for u in [f64::MIN_POSITIVE, 0.5, 1.0 - f64::EPSILON / 2.0] {
        let x = Distribution::Uniform(a, b).quantile(u);
        assert!(x.is_finite() && a <= x && x < b, "u = {u}: {x}");
        let x = Distribution::Uniform(1.0, 1.0 + 1e-15).quantile(u);
        assert!((1.0..1.0 + 1e-15).contains(&x), "u = {u}: {x}");
    }
}

#[test]
fn a_step_range_ends_exactly_at_its_end() {
    let axis = parse_axis("x.a=0:0.1:0.3").unwrap();
    assert_eq!(axis.values, ["0", "0.1", "0.2", "0.3"]);
    let axis = parse_axis("x.a=1:-0.1:0.7").unwrap();
    assert_eq!(axis.values.last().map(String::as_str), Some("0.7"));
}
