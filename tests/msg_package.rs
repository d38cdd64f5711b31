//! The ament package `msg/uavreg_msgs` agrees with docs/ros.md and with the
//! model: the fields of each message, and FleetStatus's status constants
//! equal the wire values of `env::Status`.

use std::path::Path;

mod common;

use uavreg::env::Status;

fn fields(name: &str) -> Vec<(String, String)> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("msg/msg")
        .join(name);
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(|l| l.split('#').next().unwrap().trim().to_string())
        .filter(|l| !l.is_empty())
        .map(|l| {
            let (t, n) = l.split_once(' ').unwrap();
            (t.to_string(), n.trim().to_string())
        })
        .collect()
}

#[test]
fn move_command_is_as_ros_md_gives_it() {
    let f = fields("MoveCommand.msg");
    let expected = [
        ("std_msgs/Header", "header"),
        ("uint32", "epoch"),
        ("float64", "direction"),
        ("float64", "distance"),
    ];
    assert_eq!(f, expected.map(|(t, n)| (t.to_string(), n.to_string())));
}

#[test]
fn fleet_status_fields_and_constants_match_the_model() {
    let f = fields("FleetStatus.msg");
    let constants: Vec<(String, u8)> = f
        .iter()
        .filter_map(|(t, n)| {
            let (name, v) = n.split_once('=')?;
            assert_eq!(t, "uint8");
            Some((name.trim().to_string(), v.trim().parse().unwrap()))
        })
        .collect();
    let expected = [
        ("WAITING", Status::Waiting),
        ("ASCENDING", Status::Ascending),
        ("SERVING", Status::Serving),
        ("QUIT", Status::Quit),
    ];
    assert_eq!(constants, expected.map(|(n, s)| (n.to_string(), s as u8)));
    let plain: Vec<(String, String)> = f.into_iter().filter(|(_, n)| !n.contains('=')).collect();
    let expected = [
        ("std_msgs/Header", "header"),
        ("uint32", "epoch"),
        ("uint32", "served_users"),
        ("uint32", "total_users"),
        ("float64", "score"),
        ("string[]", "uav_names"),
        ("uint8[]", "uav_status"),
    ];
    assert_eq!(plain, expected.map(|(t, n)| (t.to_string(), n.to_string())));
}

#[test]
fn catkin_pkg_parses_the_package_as_colcon_does() {
    let py = common::ros_python();
    let out = std::process::Command::new(py)
        .arg("-c")
        .arg("import sys; from catkin_pkg.package import parse_package; p = parse_package(sys.argv[1]); print(p.name, p.version)")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("msg"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "uavreg_msgs 0.1.0"
    );
}
