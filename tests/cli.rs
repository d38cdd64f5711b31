//! The `uavreg` command line in its fixed forms, as other tools call it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn uavreg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uavreg"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run uavreg")
}

fn stdout(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn scenario(name: &str) -> String {
    format!("bringup/scenarios/{name}.toml")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn users_writes_the_epoch_0_users_as_csv() {
    let out = stdout(&uavreg(&["users", "--scenario", &scenario("quit-n5")]));
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("x,y"));
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 100);
    assert!(
        rows.iter()
            .all(|&(x, y)| (0.0..=10.0).contains(&x) && (0.0..=10.0).contains(&y))
    );
}

#[test]
fn served_counts_and_associates() {
    let dir = tempfile::tempdir().unwrap();
    let uavs = write(dir.path(), "u.csv", "x,y\n5,5\n9,9\n");
    let users = write(dir.path(), "p.csv", "x,y\n5,5\n5.5,5\n0,0\n9,8.5\n");
    let (u, p) = (uavs.to_str().unwrap(), users.to_str().unwrap());
    assert_eq!(
        stdout(&uavreg(&["served", "--uavs", u, "--users", p])).trim(),
        "3"
    );
    let json: serde_json::Value = serde_json::from_str(&stdout(&uavreg(&[
        "served", "--uavs", u, "--users", p, "--json",
    ])))
    .unwrap();
    assert_eq!(
        json,
        serde_json::json!({"served": 3, "assoc": [0, 0, -1, 1]})
    );
}

#[test]
fn served_with_a_generated_user_file_matches_optimize() {
    let dir = tempfile::tempdir().unwrap();
    let users = write(
        dir.path(),
        "p.csv",
        &stdout(&uavreg(&["users", "--scenario", &scenario("static-n3")])),
    );
    let opt: serde_json::Value = serde_json::from_str(&stdout(&uavreg(&[
        "optimize",
        "--scenario",
        &scenario("static-n3"),
        "--uavs",
        "3",
        "--json",
        "--restarts",
        "4",
        "--iterations",
        "3000",
    ])))
    .unwrap();
    let mut csv = String::from("x,y\n");
    for p in opt["positions"].as_array().unwrap() {
        csv += &format!("{},{}\n", p["x"], p["y"]);
    }
    let uavs = write(dir.path(), "u.csv", &csv);
    let served = stdout(&uavreg(&[
        "served",
        "--uavs",
        uavs.to_str().unwrap(),
        "--users",
        users.to_str().unwrap(),
    ]));
    assert_eq!(served.trim(), opt["served"].to_string());
}

#[test]
fn optimize_is_reproducible_and_prints_positions() {
    let args = [
        "optimize",
        "--scenario",
        &scenario("static-n4"),
        "--restarts",
        "3",
        "--iterations",
        "2000",
    ];
    let a = stdout(&uavreg(&args));
    assert_eq!(a, stdout(&uavreg(&args)));
    let mut lines = a.lines();
    assert!(lines.next().unwrap().starts_with("served "));
    assert_eq!(lines.filter(|l| l.starts_with("uav")).count(), 4);
}

#[test]
fn eval_json_has_score_served_changes_and_gain() {
    let o = stdout(&uavreg(&[
        "eval",
        "--scenario",
        &scenario("quit-n5"),
        "--controller",
        "hold",
        "--json",
        "--compare",
        "passive",
    ]));
    let v: serde_json::Value = serde_json::from_str(&o).unwrap();
    let served: Vec<u64> = v["served"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert_eq!(served.len(), 101);
    assert_eq!(v["changes"], serde_json::json!([20]));
    let sc: f64 = served[1..].iter().map(|&n| (n * n) as f64).sum();
    assert_eq!(v["score"].as_f64().unwrap(), sc);
    assert!(v["gain"].as_f64().unwrap() < 0.0);
    assert_eq!(v["transition"]["passive"]["change_epoch"], 20);
    assert_eq!(v["transition"]["controller"]["change_epoch"], 20);
}

#[test]
fn eval_writes_one_csv_row_per_epoch() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let text = stdout(&uavreg(&[
        "eval",
        "--scenario",
        &scenario("join-n3"),
        "--controller",
        "passive",
        "--csv",
        out.to_str().unwrap(),
    ]));
    assert!(text.contains("lineup changes at epochs: 19"));
    let csv = std::fs::read_to_string(&out).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("epoch,served,score,x1,y1,E1,H1,status1,"));
    assert!(header.ends_with("status4"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 101);
    assert!(rows[0].ends_with(",0,waiting"));
    assert!(rows[11].ends_with(",0,ascending"));
    assert!(rows[19].ends_with(",3,serving"));
}

#[test]
fn bad_scenarios_get_one_line_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "unknown.toml",
            "name = \"x\"\ncolour = 1\n[[uavs]]\nx = 1.0\ny = 1.0\n",
            "unknown field `colour`",
        ),
        (
            "sigma.toml",
            "name = \"x\"\n[users]\nsigma = -1.0\n[[uavs]]\nx = 1.0\ny = 1.0\n",
            "users.sigma: must be > 0",
        ),
        (
            "outside.toml",
            "name = \"x\"\n[[uavs]]\nx = 1.0\ny = 12.0\n",
            "uavs[0]: outside the area",
        ),
        (
            "launch.toml",
            "name = \"x\"\n[[uavs]]\nx = 1.0\ny = 1.0\nlaunch = 200\n",
            "uavs[0].launch: epoch 200 is past the horizon",
        ),
        ("syntax.toml", "name = \n", "syntax.toml: 1:"),
        (
            "types.toml",
            "name = \"x\"\n[[uavs]]\nx = \"east\"\ny = 1.0\n",
            "types.toml: 3:",
        ),
    ];
    let many: String = (0..17).map(|_| "[[uavs]]\nx = 1.0\ny = 1.0\n").collect();
    let many = format!("name = \"x\"\n{many}");
    let mut all: Vec<(&str, &str, &str)> = cases.to_vec();
    all.push((
        "many.toml",
        &many,
        "uavs: a scenario has 1 to 16 UAVs (got 17)",
    ));
    for (file, text, expected) in all {
        let p = write(dir.path(), file, text);
        for cmd in ["users", "optimize", "eval"] {
            let mut args = vec![cmd, "--scenario", p.to_str().unwrap()];
            if cmd == "eval" {
                args.extend(["--controller", "hold"]);
            }
            let o = uavreg(&args);
            let err = String::from_utf8(o.stderr).unwrap();
            assert_eq!(o.status.code(), Some(1), "{file} {cmd}: {err}");
            assert_eq!(err.lines().count(), 1, "{file} {cmd}: {err}");
            assert!(
                err.contains(file) && err.contains(expected),
                "{file} {cmd}: {err}"
            );
            assert!(!err.contains("panicked"));
        }
    }
}

#[test]
fn bad_csv_and_missing_files_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(dir.path(), "bad.csv", "x,y\n1,2\noops\n");
    let good = write(dir.path(), "good.csv", "x,y\n1,2\n");
    for (u, p) in [(&bad, &good), (&good, &dir.path().join("missing.csv"))] {
        let o = uavreg(&[
            "served",
            "--uavs",
            u.to_str().unwrap(),
            "--users",
            p.to_str().unwrap(),
        ]);
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(o.status.code(), Some(1));
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    let o = uavreg(&[
        "eval",
        "--scenario",
        &scenario("quit-n5"),
        "--controller",
        "magic",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8(o.stderr)
            .unwrap()
            .contains("unknown controller `magic`")
    );
}
