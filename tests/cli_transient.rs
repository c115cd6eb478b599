//! `pendulab transient`: the escape statistics of a chaotic saddle from the command line. The
//! two estimators of κ agree, P(t) falls from 1, the histogram counts every finite λ1, and the
//! JSON, the CSV and the text say the same; bad input is refused naming the flag.

use std::process::Command;

const SADDLE: [&str; 8] = [
    "--set",
    "d=0",
    "--set",
    "eta=1.5",
    "--set",
    "eta_s=1.5",
    "--set",
    "gamma=0.9",
];

fn pendulab(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .expect("run pendulab")
}

#[test]
fn json_csv_and_text_agree_and_the_two_rates_match() {
    let dir = std::env::temp_dir().join(format!("pendulab-transient-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("t.csv");
    let mut args = vec!["transient", "--grid", "20"];
    args.extend(SADDLE);
    let mut json_args = args.clone();
    json_args.extend(["--json", "--csv", csv.to_str().unwrap()]);
    let out = pendulab(&json_args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["provenance"]["parameters"]["gamma"], 0.9);
    let rows = j["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 400);
    // the least-squares slope of ln P and the censored maximum likelihood: one rate
    let e = &j["escape"];
    let (k, err, mle) = (
        e["kappa_per_period"].as_f64().unwrap(),
        e["kappa_error"].as_f64().unwrap(),
        e["kappa_mle_per_period"].as_f64().unwrap(),
    );
    assert!(
        k > 0.0 && (k - mle).abs() < 3.0 * err,
        "κ {k} ± {err}, MLE {mle}"
    );
    // P(t) starts at 1 and never rises
    let p: Vec<f64> = j["survival"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(p[0], 1.0);
    assert!(p.windows(2).all(|w| w[1] <= w[0]));
    // every finite λ1 is in one bin
    let finite = rows.iter().filter(|r| r["lambda1"].is_f64()).count();
    let counted: u64 = j["lambda1_histogram"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["count"].as_u64().unwrap())
        .sum();
    assert_eq!(counted as usize, finite);
    // the CSV holds the same trajectories: its mean lifetime is the JSON's
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(
        lines.next().unwrap(),
        "beta0,v0,lambda1,lambda1_late,lifetime,diverged"
    );
    let lifetimes: Vec<f64> = lines
        .filter_map(|l| l.split(',').nth(4).and_then(|x| x.parse().ok()))
        .collect();
    let mean = lifetimes.iter().sum::<f64>() / lifetimes.len() as f64;
    let json_mean = j["mean_lifetime_periods"].as_f64().unwrap();
    assert!(
        (mean - json_mean).abs() < 1e-9 * json_mean,
        "{mean} vs {json_mean}"
    );
    // the text states the same rate
    let out = pendulab(&args);
    let t = String::from_utf8_lossy(&out.stdout);
    assert!(t.contains(&format!("κ = {k:.6}")), "{t}");
    assert!(t.contains("γ = 0.9 (preset 2.1)"), "{t}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_names_the_flag() {
    let out = pendulab(&["transient", "--beta", "2:1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--beta"));
    let out = pendulab(&["transient", "--window", "50", "--max-periods", "20"]);
    assert_eq!(out.status.code(), Some(1));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--window") && e.lines().count() == 1, "{e}");
    let out = pendulab(&["transient", "--control", "torque"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--control none"));
    let out = pendulab(&["--max-time", "1s", "transient", "--grid", "2000"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--grid"));
}
