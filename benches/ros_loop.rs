//! The whole loop over DDS on loopback, both nodes in this process on a
//! private domain (issue 4's targets):
//! - latency from the last state message of an epoch received to all of its
//!   commands published, p50 and p99 over 1,000 epochs at N = 6 (quit-n6
//!   with N_T = 1000; target p99 ≤ 5 ms);
//! - the wall time of a full 100-epoch lockstep run of quit-n5 (target
//!   ≤ 10 s), with and without the discovery wait before epoch 0;
//! - the same latency for chain-n5 under its policy schedule (three stages,
//!   two switches), the same target.
//!
//! `cargo bench --bench ros_loop` prints the figures.

use std::path::{Path, PathBuf};
use std::time::Instant;

use uavreg::ros::fleet_sim::{self, FleetSimOptions};
use uavreg::ros::ground_control::{self, GroundControlOptions, GroundControlReport, Pilot};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn run_pair(scenario: PathBuf, policy: PathBuf, domain: u16) -> (f64, GroundControlReport) {
    run_with(
        scenario,
        GroundControlOptions::new(Pilot::Policy(policy)),
        domain,
    )
}

fn run_with(
    scenario: PathBuf,
    mut g: GroundControlOptions,
    domain: u16,
) -> (f64, GroundControlReport) {
    let (tx, rx) = tokio::sync::oneshot::channel();
    g.use_sim_time = true;
    g.identity.quiet = true;
    g.identity.domain = Some(domain);
    let gc = std::thread::spawn(move || ground_control::run(g, Some(rx)).expect("ground_control"));
    let mut f = FleetSimOptions::new(scenario);
    f.identity.quiet = true;
    f.identity.domain = Some(domain);
    let t0 = Instant::now();
    let summary = fleet_sim::run(f).expect("fleet_sim");
    let wall = t0.elapsed().as_secs_f64();
    let _ = tx.send(());
    let report = gc.join().expect("ground_control thread");
    assert_eq!(
        summary.commands.iter().sum::<usize>(),
        summary.commands.len() * summary.positions[0].len()
    );
    (wall, report)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// The latency line of a run: p50, p99 and max over its decisions.
fn print_latency(label: &str, wall: f64, rep: &GroundControlReport) {
    let mut lat = rep.latency_us.clone();
    lat.sort_by(f64::total_cmp);
    println!(
        "ros_loop/latency {label}, {} epochs: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs (target p99 ≤ 5000 µs); {} on timeout; run {:.2} s",
        lat.len(),
        percentile(&lat, 0.5),
        percentile(&lat, 0.99),
        lat.last().copied().unwrap_or(0.0),
        rep.timeouts,
        wall
    );
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` passes nothing
    // useful either: always run.
    // Domains up to 232 have ports: 200 + 24 + 4 at most.
    let domain = 200 + (std::process::id() % 25) as u16;
    let dir = tempfile::tempdir().expect("tempdir");
    let base =
        std::fs::read_to_string(root().join("bringup/scenarios/quit-n6.toml")).expect("quit-n6");
    let long = dir.path().join("quit-n6-1000.toml");
    let text = if base.contains("[params]") {
        base.replace("[params]", "[params]\nhorizon = 1000")
    } else {
        format!("{base}\n[params]\nhorizon = 1000\n")
    };
    std::fs::write(&long, text).expect("write scenario");
    let (wall, rep) = run_pair(long, root().join("policies/quit-n6.toml"), domain);
    print_latency("N=6", wall, &rep);
    let mut walls = Vec::new();
    for i in 0..3 {
        let (w, rep) = run_pair(
            root().join("bringup/scenarios/quit-n5.toml"),
            root().join("policies/quit-n5.toml"),
            domain + 1 + i,
        );
        assert_eq!(rep.timeouts, 0);
        walls.push(w);
    }
    walls.sort_by(f64::total_cmp);
    println!(
        "ros_loop/100-epoch lockstep run quit-n5 (discovery included): median {:.2} s, min {:.2} s, max {:.2} s (target ≤ 10 s)",
        walls[1], walls[0], walls[2]
    );
    let g = GroundControlOptions::new(Pilot::Schedule(
        root().join("policies/chain-n5.schedule.toml"),
    ));
    let (wall, rep) = run_with(
        root().join("bringup/scenarios/chain-n5.toml"),
        g,
        domain + 4,
    );
    print_latency("chain-n5 schedule (N=6, 3 stages)", wall, &rep);
}
