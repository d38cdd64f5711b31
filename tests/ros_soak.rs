//! The soak: a long lockstep run of fleet_sim (`on_controller_lost:=hover`,
//! recording) while ground_control is killed with SIGKILL and restarted at
//! random moments. The recording must hold every epoch exactly once, a
//! restarted controller must take over within one epoch, and fleet_sim's
//! memory must stay flat.
//!
//! `UAVREG_SOAK_EPOCHS` sets the episode's length (default 200, what CI
//! runs; the note's figures come from 1000).

mod common;

use std::io::Read;
use std::process::Child;
use std::time::{Duration, Instant};

use serde_json::Value;

/// Resident memory of process `pid`, KiB.
fn rss_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    s.lines()
        .find(|l| l.starts_with("VmRSS:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// The blind quit-n5 policy: the soak is about DDS under kills, and a
/// residual policy's first static-optimum search (0.4 s) after each restart
/// would stretch the run, and with it the number of kills in DDS's 110-s
/// memory window.
fn controller(domain: u16) -> Child {
    common::blind_quit_n5_control(domain, &["--use-sim-time"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn killed_and_restarted_controllers_lose_no_epoch() {
    let epochs: u32 = std::env::var("UAVREG_SOAK_EPOCHS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    let domain = common::unique_domain(0);
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(common::file("bringup/scenarios/quit-n5.toml")).unwrap();
    let scenario = dir.path().join("long.toml");
    std::fs::write(&scenario, format!("{base}\n[params]\nhorizon = {epochs}\n")).unwrap();
    let bag = dir.path().join("bag");
    let mut gc = controller(domain);
    let mut fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            common::s(&scenario),
            "--on-controller-lost",
            "hover",
            "--command-timeout",
            "0.3",
            "--record",
            common::s(&bag),
            "--json",
        ],
    )
    .spawn()
    .unwrap();
    // Read fleet_sim's output and log while it runs (a full pipe would
    // stop it).
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = r.read_to_string(&mut s);
            s
        })
    };
    let out = drain(Box::new(fleet.stdout.take().unwrap()));
    let log = drain(Box::new(fleet.stderr.take().unwrap()));
    // Kill the controller at random moments (xorshift, fixed seed), restart
    // it a moment later; sample fleet_sim's memory meanwhile.
    let mut seed: u32 = 0x9e37_79b9;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        seed
    };
    let (mut kills, mut rss) = (0, Vec::new());
    let t0 = Instant::now();
    let mut kill_at = Instant::now() + Duration::from_millis(150 + u64::from(next() % 250));
    let status = loop {
        if let Some(s) = fleet.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(600), "the soak hangs");
        if let Some(r) = rss_kib(fleet.id()) {
            rss.push(r);
        }
        if Instant::now() >= kill_at {
            gc.kill().unwrap();
            let _ = gc.wait();
            kills += 1;
            std::thread::sleep(Duration::from_millis(u64::from(next() % 400)));
            gc = controller(domain);
            kill_at = Instant::now() + Duration::from_millis(150 + u64::from(next() % 250));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let wall = t0.elapsed().as_secs_f64();
    let _ = gc.kill();
    let _ = gc.wait();
    let out = out.join().unwrap();
    let err = log.join().unwrap();
    assert!(status.success(), "{err}");
    assert!(kills >= 3, "only {kills} kills in {wall:.1} s");
    let run: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(run["served"].as_array().unwrap().len() as u32, epochs + 1);

    // Every epoch in the recording exactly once.
    let check = common::py_peer(domain, "bag_check.py", &[bag.as_os_str()])
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let got: Value = serde_json::from_slice(&check.stdout).unwrap();
    let recorded: Vec<u64> = got["status"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["epoch"].as_u64().unwrap())
        .collect();
    assert_eq!(
        recorded,
        (0..=u64::from(epochs)).collect::<Vec<_>>(),
        "lost or repeated epochs"
    );

    // Each lost controller was followed, at the same epoch, by the next one.
    let lost: Vec<&str> = err.lines().filter(|l| l.contains("it is gone")).collect();
    for l in &lost {
        assert!(
            l.contains("takes over at epoch") || l.contains("holding the fleet at epoch"),
            "{l}"
        );
    }
    let held = err
        .lines()
        .filter(|l| l.contains("holding the fleet"))
        .count();
    let resumed = err
        .lines()
        .filter(|l| l.contains("commands the fleet again"))
        .count();
    assert_eq!(held, resumed, "a hold that never ended:\n{err}");

    // Memory: the last quarter's peak within a budget of the first
    // quarter's.
    // A controller that fleet_sim declared lost is forgotten at once; one
    // killed before it ever commanded stays in DDS's records until its lease
    // (50 s) and the attic (60 s) end, so memory levels off after about two
    // minutes (docs/ros.md has the figures). Before the RustDDS fixes in
    // vendor/, a 1000-epoch soak grew by 15 MiB and failed here.
    let q = rss.len() / 4;
    assert!(q > 0, "no memory samples");
    let quarters: Vec<u64> = rss.chunks(q).map(|c| *c.iter().max().unwrap()).collect();
    let (early, late) = (quarters[0], *quarters.last().unwrap());
    eprintln!(
        "soak: {epochs} epochs in {wall:.1} s, {kills} kills, {} take-overs, {held} holds, fleet_sim RSS peak per quarter {quarters:?} KiB",
        lost.len() - held
    );
    // Until the leases end each kill costs the records of the controller's
    // endpoints: 141-155 KiB a kill with ground_control's lifecycle
    // services (61 kills gave 8.6 MiB in one run), 230 KiB and for ever
    // before the fixes. So 8 MiB, or 180 KiB a kill when there were more.
    let budget = (8 * 1024).max(kills as u64 * 180);
    assert!(
        late <= early + budget,
        "fleet_sim's memory grew from {early} KiB to {late} KiB ({kills} kills, budget {budget} KiB)"
    );
}
