//! Mutation fuzzing on stable Rust: real inputs (the shipped scenarios,
//! policy sidecars and safetensors, CDR of every message type, `--ros-args`
//! and parameter files), mutated by proptest-drawn edits, fed to the
//! parsers the product uses. A panic or a case that runs 10 s is a failure;
//! its input is written to `target/fuzz-failures/`.
//!
//! Each target runs `UAVREG_FUZZ_SECONDS` seconds (default 3, what CI runs):
//! `bringup/fuzz.sh SECONDS` runs them all, e.g. for ten minutes each.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

use uavreg::ros::msg::{
    BatteryState, Clock, FleetStatus, Float64, Header, MoveCommand, PoseStamped, Time, from_cdr,
    to_cdr,
};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn seconds() -> f64 {
    std::env::var("UAVREG_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3.0)
}

/// Text pieces that parsers trip on, inserted whole.
const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e309",
    "-1",
    "0",
    "4294967296",
    "18446744073709551616",
    "1e-320",
    "\"",
    "'",
    "[",
    "]",
    "{",
    "}",
    "=",
    "\n",
    "[[",
    "]]",
    ":=",
    "--",
    "-p",
    "-r",
    "__ns",
    "--params-file",
    "/**",
    "ros__parameters:",
    "\u{0}",
    "\u{feff}",
    "999999999999",
];

/// One edit: (where, what, a byte).
type Edit = (u32, u8, u8);

fn apply(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for &(at, op, b) in edits {
        let n = v.len();
        let i = if n == 0 { 0 } else { at as usize % n };
        match op % 8 {
            0 if n > 0 => v[i] ^= 1 << (b % 8),
            1 if n > 0 => v[i] = b,
            2 => v.insert(i.min(n), b),
            3 if n > 0 => {
                v.remove(i);
            }
            4 if n > 0 => {
                let len = (b as usize % 32).min(n - i);
                let chunk = v[i..i + len].to_vec();
                v.splice(i..i, chunk);
            }
            5 => {
                let t = TOKENS[b as usize % TOKENS.len()].as_bytes();
                v.splice(i.min(n)..i.min(n), t.iter().copied());
            }
            6 if n > 0 => v.truncate(i),
            7 if n > 0 => {
                // Overwrite a little-endian u32 (lengths and counts in CDR
                // and safetensors' header length).
                let x = [0u32, 1, 0x7fff_ffff, u32::MAX, u32::from(b) << 16][b as usize % 5];
                for (j, byte) in x.to_le_bytes().iter().enumerate() {
                    if i + j < n {
                        v[i + j] = *byte;
                    }
                }
            }
            _ => {}
        }
    }
    v
}

/// Runs `target` on mutations of `seeds` for the time budget; returns the
/// cases run. Panics (after writing the input) on a panic or a hang.
fn fuzz(name: &str, seeds: Vec<Vec<u8>>, target: impl Fn(&[u8]) + Send + Sync + 'static) -> u64 {
    assert!(!seeds.is_empty(), "{name}: no seeds");
    let budget = Duration::from_secs_f64(seconds());
    let edits = (
        0..seeds.len(),
        proptest::collection::vec((any::<u32>(), any::<u8>(), any::<u8>()), 1..12),
    );
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    );
    let failures = root().join("target").join("fuzz-failures");
    // The watchdog: a case that runs 10 s is a hang.
    let started = Arc::new(AtomicU64::new(0));
    let current: Arc<Mutex<Vec<u8>>> = Arc::default();
    let t0 = Instant::now();
    {
        let (started, current, failures, name) = (
            Arc::clone(&started),
            Arc::clone(&current),
            failures.clone(),
            name.to_string(),
        );
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(500));
                let s = started.load(Ordering::SeqCst);
                if s == u64::MAX {
                    return;
                }
                let now = t0.elapsed().as_millis() as u64;
                if s > 0 && now > s + 10_000 {
                    let _ = std::fs::create_dir_all(&failures);
                    let path = failures.join(format!("{name}-hang"));
                    let _ = std::fs::write(&path, &*current.lock().unwrap());
                    eprintln!("fuzz {name}: a case ran 10 s; input in {}", path.display());
                    std::process::abort();
                }
            }
        });
    }
    let target = std::panic::AssertUnwindSafe(target);
    let mut cases = 0u64;
    let mut pool: Vec<Vec<u8>> = Vec::new();
    while t0.elapsed() < budget {
        let (which, e) = edits.new_tree(&mut runner).unwrap().current();
        // Half the time an earlier mutant is mutated further.
        let base = if cases % 2 == 1 && !pool.is_empty() {
            pool[e[0].0 as usize % pool.len()].clone()
        } else {
            seeds[which].clone()
        };
        let input = apply(&base, &e);
        *current.lock().unwrap() = input.clone();
        started.store(t0.elapsed().as_millis().max(1) as u64, Ordering::SeqCst);
        let ok =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (target.0)(&input))).is_ok();
        started.store(0, Ordering::SeqCst);
        if !ok {
            std::fs::create_dir_all(&failures).unwrap();
            let path = failures.join(format!("{name}-{cases}"));
            std::fs::write(&path, &input).unwrap();
            panic!(
                "fuzz {name}: a panic on case {cases}; input in {}",
                path.display()
            );
        }
        if pool.len() < 256 {
            pool.push(input);
        } else {
            pool[cases as usize % 256] = input;
        }
        cases += 1;
    }
    started.store(u64::MAX, Ordering::SeqCst);
    eprintln!(
        "fuzz {name}: {cases} cases in {:.0} s, 0 panics, 0 hangs",
        budget.as_secs_f64()
    );
    cases
}

fn files(dir: &str, ext: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    out.sort();
    out
}

fn read_all(paths: &[PathBuf]) -> Vec<Vec<u8>> {
    paths.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

#[test]
fn fuzz_scenario_toml() {
    let seeds = read_all(&files("bringup/scenarios", "toml"));
    let n = fuzz("scenario", seeds, |b| {
        let text = String::from_utf8_lossy(b);
        let _ = uavreg::scenario::Scenario::parse(&text, Path::new("fuzz.toml"));
    });
    assert!(n > 0);
}

#[test]
fn fuzz_policy_sidecar() {
    // Each mutant is written beside a copy of its weights and loaded as
    // ground_control loads a policy.
    let dir = tempfile::tempdir().unwrap();
    let sidecars: Vec<PathBuf> = files("policies", "toml")
        .into_iter()
        .filter(|p| !p.to_string_lossy().ends_with(".schedule.toml"))
        .collect();
    for s in &sidecars {
        let w = s.with_extension("safetensors");
        std::fs::copy(&w, dir.path().join(w.file_name().unwrap())).unwrap();
    }
    let at = dir.path().join("fuzz.toml");
    let n = fuzz("sidecar", read_all(&sidecars), move |b| {
        std::fs::write(&at, b).unwrap();
        let _ = uavreg::policy::Policy::load(&at);
    });
    assert!(n > 0);
}

#[test]
fn fuzz_safetensors() {
    let paths: Vec<PathBuf> = files("policies", "safetensors")
        .into_iter()
        .take(4)
        .collect();
    let n = fuzz("safetensors", read_all(&paths), |b| {
        let _ = uavreg::policy::tensors::weights_from_safetensors(b);
    });
    assert!(n > 0);
}

#[test]
fn fuzz_cdr_of_every_message() {
    let h = Header::map(Time::from_secs(12.5));
    let seeds = vec![
        to_cdr(&PoseStamped::default()).unwrap(),
        to_cdr(&BatteryState::with_percentage(h.clone(), 0.5, 2)).unwrap(),
        to_cdr(&Float64 { data: 300.0 }).unwrap(),
        to_cdr(&Clock {
            clock: Time::from_secs(3.0),
        })
        .unwrap(),
        to_cdr(&MoveCommand {
            header: h.clone(),
            epoch: 7,
            direction: 1.0,
            distance: 50.0,
        })
        .unwrap(),
        to_cdr(&FleetStatus {
            header: h,
            epoch: 7,
            served_users: 70,
            total_users: 100,
            score: 0.49,
            uav_names: vec!["uav1".into(), "uav2".into()],
            uav_status: vec![2, 3],
        })
        .unwrap(),
    ];
    let n = fuzz("cdr", seeds, |b| {
        let _ = from_cdr::<PoseStamped>(b);
        let _ = from_cdr::<BatteryState>(b);
        let _ = from_cdr::<Float64>(b);
        let _ = from_cdr::<Clock>(b);
        let _ = from_cdr::<MoveCommand>(b);
        let _ = from_cdr::<FleetStatus>(b);
        let _ = from_cdr::<Header>(b);
    });
    assert!(n > 0);
}

#[test]
fn fuzz_ros_args_and_params_files() {
    // Arguments joined by NUL; a parameter file as `ros2 param dump` writes it.
    let args: Vec<&str> = vec![
        "-p\0decision_timeout:=1.5\0-r\0uav1/pose:=/mavros/uav1/pose\0-r\0__ns:=/team_a",
        "--params-file\0/nonexistent.yaml\0--log-level\0ground_control:=warn\0--enclave\0/e",
        "-p\0uavs:=[uav1, uav2]\0-r\0ground_control:__node:=gc\0-p\0stale_after:=5",
    ];
    let yaml = "/ground_control:\n  ros__parameters:\n    decision_timeout: 1.5\n    uavs:\n    - uav1\n    - uav2\n    qos_overrides:\n      /parameter_events:\n        publisher:\n          depth: 1000\n/**:\n  ros__parameters:\n    use_sim_time: true\n";
    let mut seeds: Vec<Vec<u8>> = args.iter().map(|a| a.as_bytes().to_vec()).collect();
    seeds.push(yaml.as_bytes().to_vec());
    let n = fuzz("ros-args", seeds, |b| {
        let text = String::from_utf8_lossy(b);
        let argv: Vec<String> = text.split('\0').map(str::to_string).collect();
        if let Ok(r) = uavreg::ros::rcl::args::parse_ros_args(&argv) {
            let _ = r.for_node("ground_control");
        }
        let _ = uavreg::ros::rcl::params_file::parse(&text, "/ground_control");
    });
    assert!(n > 0);
}
