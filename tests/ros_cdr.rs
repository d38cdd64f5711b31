//! Our ROS messages serialise to exactly the CDR ROS 2 puts on the wire: an
//! independent implementation (PyPI `rosbags`, whose CDR codec is generated
//! from the `.msg` definitions: ROS 2 Jazzy's own and `msg/msg/*.msg`) reads
//! every payload back to the values we meant and writes the same bytes.

mod common;

use serde_json::{Value, json};
use uavreg::ros::msg::*;

fn case<M: RosMessage>(m: &M) -> Value {
    json!({
        "type": M::ros_name(),
        "hex": to_cdr(m).unwrap().iter().map(|b| format!("{b:02x}")).collect::<String>(),
        "value": serde_json::to_value(m).unwrap(),
    })
}

fn header(sec: i32, nanosec: u32, frame: &str) -> Header {
    Header {
        stamp: Time { sec, nanosec },
        frame_id: frame.into(),
    }
}

#[test]
fn rosbags_reads_and_writes_the_same_cdr() {
    let mut cases = Vec::new();
    for frame in ["", "m", "map", "mapx", "a_longer_frame"] {
        // Strings of every length mod 4 shift what follows: alignment.
        cases.push(case(&PoseStamped {
            header: header(123, 456_000_000, frame),
            pose: Pose {
                position: Point {
                    x: 812.5,
                    y: -0.000_1,
                    z: 300.0,
                },
                orientation: Quaternion::IDENTITY,
            },
        }));
        cases.push(case(&MoveCommand {
            header: header(10, 0, frame),
            epoch: 7,
            direction: 6.1,
            distance: 99.75,
        }));
        cases.push(case(&FleetStatus {
            header: header(1000, 1, frame),
            epoch: 100,
            served_users: 81,
            total_users: 100,
            score: 0.6561,
            uav_names: vec!["uav1".into(), "uav22".into(), "u".into()],
            uav_status: vec![3, 2, 0],
        }));
    }
    let mut b = BatteryState::with_percentage(header(-5, 999_999_999, "map"), 0.175, 2);
    cases.push(case(&b));
    b.cell_voltage = vec![3.7, 3.65];
    b.cell_temperature = vec![21.5];
    b.location = "bay".into();
    b.serial_number = "SN-1".into();
    b.present = false;
    b.voltage = 22.2;
    cases.push(case(&b));
    cases.push(case(&Float64 { data: 300.0 }));
    cases.push(case(&Float64 {
        data: f64::MIN_POSITIVE,
    }));
    cases.push(case(&Clock {
        clock: Time {
            sec: 2_147_483_647,
            nanosec: 5,
        },
    }));
    cases.push(case(&FleetStatus::default()));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cases.json");
    std::fs::write(&path, serde_json::to_string(&cases).unwrap()).unwrap();
    let out = std::process::Command::new(common::ros_python())
        .arg(common::file("tests/py/cdr_check.py"))
        .arg(&path)
        .arg(common::file("msg/msg"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "rosbags disagrees:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains(&format!("{0}/{0} CDR cases match", cases.len())),
        "{text}"
    );
}

#[test]
fn our_reader_takes_back_what_we_write() {
    let m = FleetStatus {
        header: header(3, 4, "map"),
        epoch: 9,
        served_users: 1,
        total_users: 2,
        score: 0.25,
        uav_names: vec!["uav1".into()],
        uav_status: vec![2],
    };
    assert_eq!(from_cdr::<FleetStatus>(&to_cdr(&m).unwrap()).unwrap(), m);
    assert!(from_cdr::<FleetStatus>(&[0, 1, 0]).is_err());
    assert!(from_cdr::<FleetStatus>(&[0, 1, 0, 0, 1]).is_err());
}
