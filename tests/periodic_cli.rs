//! `pendulab orbit --continue … --out … --png …` end to end: the branch CSV has the documented
//! columns, the period doubling appears as an event row where the stable column flips, and the
//! figures are written (PNG and SVG).

use clap::Parser;
use pendulab::cli::{run, Cli};

fn run_cli(args: &[&str]) {
    let cli = Cli::try_parse_from(std::iter::once("pendulab").chain(args.iter().copied())).unwrap();
    run(cli.command.expect("a subcommand")).unwrap();
}

#[test]
fn branch_csv_and_figures() {
    let dir = std::env::temp_dir().join(format!("pendulab-orbit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("branch.csv");
    let png = dir.join("branch.png");
    let svg = dir.join("orbit.svg");
    run_cli(&[
        "orbit",
        "--preset",
        "chaos",
        "--set",
        "gamma=1.9",
        "--continue",
        "gamma:1.9:1.5",
        "--out",
        csv.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(
        lines.next(),
        Some("param,amplitude,mean,stable,mult1,mult2,event")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == 7));
    let pd = rows
        .iter()
        .position(|r| r[6] == "period-doubling")
        .expect("an event row");
    let gamma_pd: f64 = rows[pd][0].parse().unwrap();
    assert!(gamma_pd > 1.5 && gamma_pd < 1.9);
    // the branch runs downwards in γ: unstable before the event row, stable after it
    assert_eq!(rows[pd - 1][3], "false");
    assert_eq!(rows[pd + 1][3], "true");
    let mu: f64 = rows[pd][4].parse().unwrap();
    assert!((mu + 1.0).abs() < 1e-6);
    let head = std::fs::read(&png).unwrap();
    assert_eq!(&head[1..4], b"PNG");
    run_cli(&[
        "orbit",
        "--preset",
        "chaos",
        "--set",
        "gamma=1.9",
        "--subharmonic",
        "2",
        "--json",
        "--png",
        svg.to_str().unwrap(),
    ]);
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.contains("<svg") && s.contains("IHB"));
    std::fs::remove_dir_all(&dir).ok();
}
