//! The trainer's Pendulum-v1 against PyPI gymnasium's, step by step on
//! random torques (some past the ±2 limit) from random states, through the
//! 200-step time limit.

mod common;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use rand::{Rng, SeedableRng};
use serde_json::Value;
use uavreg::learn::pendulum::{MAX_STEPS, Pendulum};

#[test]
fn our_pendulum_steps_as_gymnasiums() {
    let python = common::peer_python("UAVREG_GYM_PYTHON", "--gym", "gym-env.sh");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for case in 0..4 {
        let start = Pendulum::reset(&mut rng);
        let (theta, theta_dot) = start.state();
        let actions: Vec<f64> = (0..MAX_STEPS + 5)
            .map(|_| rng.random_range(-2.5..2.5))
            .collect();
        let job = serde_json::json!({"theta": theta, "theta_dot": theta_dot, "actions": actions});
        let mut child = Command::new(&python)
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/pendulum_check.py"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child
            .stdin
            .take()
            .unwrap()
            .write_all(job.to_string().as_bytes())
            .unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rows: Vec<Value> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(rows.len(), MAX_STEPS, "case {case}: gymnasium's time limit");
        assert!(rows[0]["version"].as_str().unwrap().starts_with("1."));
        let mut ours = start.clone();
        for (k, (row, &u)) in rows.iter().zip(&actions).enumerate() {
            let before = ours.state();
            let s = ours.step(u);
            let (th, thdot) = ours.state();
            // The state and the reward are float64 there and here: equal
            // to the bit; the observation is float32 there.
            assert_eq!(
                row["state"][0].as_f64().unwrap(),
                th,
                "case {case} step {k}"
            );
            assert_eq!(
                row["state"][1].as_f64().unwrap(),
                thdot,
                "case {case} step {k}"
            );
            assert_eq!(
                row["reward"].as_f64().unwrap(),
                s.reward,
                "case {case} step {k} from {before:?} with {u}"
            );
            for i in 0..3 {
                let theirs = row["obs"][i].as_f64().unwrap();
                assert_eq!(
                    theirs,
                    f64::from(s.observation[i] as f32),
                    "case {case} step {k} obs {i}"
                );
            }
            assert_eq!(
                row["truncated"].as_bool().unwrap(),
                s.truncated,
                "case {case} step {k}"
            );
            assert!(!row["terminated"].as_bool().unwrap());
        }
    }
}
