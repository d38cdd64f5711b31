//! bringup/uavreg.launch.py, checked without a ROS 2 install: stand-ins for
//! the `launch` API render the two command lines it starts, and those very
//! command lines are run: they must drive the whole quit episode.

mod common;

use std::time::Duration;

use serde_json::Value;

/// What bringup/uavreg.launch.py declares with the launch arguments `args`
/// (`name:=value`), rendered by the stand-ins of tests/py/launch_check.py.
fn render(args: &[&str]) -> Value {
    let out = std::process::Command::new(common::ros_python())
        .arg(common::file("tests/py/launch_check.py"))
        .arg(common::file("bringup/uavreg.launch.py"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn the_launch_file_starts_a_working_loop() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("launched");
    let v = render(&[
        &format!("record:={}", bag.display()),
        &format!("uavreg:={}", env!("CARGO_BIN_EXE_uavreg")),
        "command_timeout:=3.0",
    ]);
    let argv = |name: &str| -> Vec<String> {
        v["processes"][name]
            .as_array()
            .unwrap_or_else(|| panic!("no {name} in {v}"))
            .iter()
            .map(|a| a.as_str().unwrap().to_string())
            .collect()
    };
    let gc_argv = argv("ground_control");
    let fs_argv = argv("fleet_sim");
    assert!(gc_argv.iter().any(|a| a.starts_with("policy:=")));
    // With fleet_sim, both on simulated time; its exit ends the launch.
    assert!(
        gc_argv.iter().any(|a| a == "use_sim_time:=true"),
        "{gc_argv:?}"
    );
    assert!(
        fs_argv.iter().any(|a| a == "use_sim_time:=true"),
        "{fs_argv:?}"
    );
    let on_exit = v["on_exit"]["fleet_sim"].to_string();
    assert!(
        on_exit.contains("shutdown: fleet_sim exited with status 3"),
        "{on_exit}"
    );
    assert!(fs_argv.iter().any(|a| a == "command_timeout:=3.0"));
    let domain = common::unique_domain(0);
    let run = |argv: &[String]| {
        let mut c = std::process::Command::new(&argv[0]);
        c.args(&argv[1..])
            .env("ROS_DOMAIN_ID", domain.to_string())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped());
        c.spawn().unwrap()
    };
    let gc = run(&gc_argv);
    let mut fs = run(&fs_argv);
    let t0 = std::time::Instant::now();
    let status = loop {
        if let Some(s) = fs.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "fleet_sim hangs");
        std::thread::sleep(Duration::from_millis(50));
    };
    common::signal(&gc, 2);
    let gc_out = gc.wait_with_output().unwrap();
    let fs_out = fs.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&fs_out.stdout);
    assert!(
        status.success(),
        "{}",
        String::from_utf8_lossy(&fs_out.stderr)
    );
    assert!(
        gc_out.status.success(),
        "{}",
        String::from_utf8_lossy(&gc_out.stderr)
    );
    assert!(
        text.contains("commands for 500 of 500 UAV-epochs"),
        "{text}"
    );
    // UAV 1 (E = 350) quits, at the earliest when hovering would make it
    // quit (epoch 20); the shipped policy keeps it flying longer.
    let quit_at: u32 = text
        .find(": uav1 quit")
        .and_then(|end| {
            let start = text[..end].rfind("epoch ")? + "epoch ".len();
            text[start..end].parse().ok()
        })
        .unwrap_or_else(|| panic!("no quit of uav1 in:\n{text}"));
    assert!(quit_at >= 20, "uav1 quit at {quit_at}:\n{text}");
    assert!(bag.join("metadata.yaml").exists());
}

#[test]
fn without_fleet_sim_ground_control_runs_on_wall_time() {
    let v = render(&["fleet:=false"]);
    assert!(v["processes"]["fleet_sim"].is_null(), "{v}");
    let gc: Vec<&str> = v["processes"]["ground_control"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    assert!(gc.contains(&"use_sim_time:=false"), "{gc:?}");
    // An explicit value still wins.
    let v = render(&["fleet:=false", "use_sim_time:=true"]);
    assert!(
        v["processes"]["ground_control"]
            .to_string()
            .contains("use_sim_time:=true")
    );
}
