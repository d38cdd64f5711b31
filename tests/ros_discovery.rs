//! What a peer discovers of the nodes: the locators in their SPDP
//! announcements, read off the wire (RTPS, as every DDS parses it), with
//! and without `ROS_LOCALHOST_ONLY=1` / `ROS_AUTOMATIC_DISCOVERY_RANGE`;
//! and a SIGINT that comes while a node is still starting.

mod common;

use std::net::{Ipv4Addr, UdpSocket};
use std::time::{Duration, Instant};

/// RTPS's well-known SPDP unicast port of participant `pid` on `domain`.
fn spdp_port(domain: u16, pid: u16) -> u16 {
    7400 + 250 * domain + 10 + 2 * pid
}

/// The unicast locators (default and metatraffic) of one SPDP DATA
/// submessage in `msg`, if it has one.
fn spdp_locators(msg: &[u8]) -> Option<Vec<Ipv4Addr>> {
    if msg.len() < 20 || &msg[..4] != b"RTPS" {
        return None;
    }
    let mut at = 20;
    while at + 4 <= msg.len() {
        let (id, flags) = (msg[at], msg[at + 1]);
        let le = flags & 1 == 1;
        let raw = [msg[at + 2], msg[at + 3]];
        let len = if le {
            u16::from_le_bytes(raw)
        } else {
            u16::from_be_bytes(raw)
        } as usize;
        let body = at + 4;
        let end = if len == 0 { msg.len() } else { body + len };
        if id == 0x15 && end <= msg.len() && body + 20 <= end {
            // DATA: extraFlags(2) octetsToInlineQos(2) readerId writerId sn.
            let writer = &msg[body + 8..body + 12];
            let to_qos = u16::from_le_bytes([msg[body + 2], msg[body + 3]]) as usize;
            if writer == [0x00, 0x01, 0x00, 0xc2] {
                let mut p = body + 4 + to_qos;
                if flags & 0x02 != 0 {
                    p = skip_params(msg, p, end)?;
                }
                return Some(locators(&msg[p..end]));
            }
        }
        at = end;
    }
    None
}

/// Past a little-endian parameter list starting at `p` (up to `end`).
fn skip_params(msg: &[u8], mut p: usize, end: usize) -> Option<usize> {
    while p + 4 <= end {
        let pid = u16::from_le_bytes([msg[p], msg[p + 1]]);
        let len = u16::from_le_bytes([msg[p + 2], msg[p + 3]]) as usize;
        p += 4 + len;
        if pid == 1 {
            return Some(p);
        }
    }
    None
}

/// The IPv4 unicast locators in an SPDP payload (PL_CDR_LE).
fn locators(payload: &[u8]) -> Vec<Ipv4Addr> {
    let mut out = Vec::new();
    let mut p = 4;
    while p + 4 <= payload.len() {
        let pid = u16::from_le_bytes([payload[p], payload[p + 1]]);
        let len = u16::from_le_bytes([payload[p + 2], payload[p + 3]]) as usize;
        let v = p + 4;
        if pid == 1 || v + len > payload.len() {
            break;
        }
        // PID_DEFAULT_UNICAST_LOCATOR, PID_METATRAFFIC_UNICAST_LOCATOR:
        // kind (1 = UDPv4), port, 16 address bytes.
        if (pid == 0x31 || pid == 0x32) && len == 24 {
            let kind = i32::from_le_bytes(payload[v..v + 4].try_into().unwrap());
            if kind == 1 {
                let a = &payload[v + 20..v + 24];
                out.push(Ipv4Addr::new(a[0], a[1], a[2], a[3]));
            }
        }
        p = v + len;
    }
    out
}

/// The locators a node announces to the SPDP peer at participant 0 of
/// `domain` (this test holds that port, so the node is participant 1 and
/// sends there), with `env` set.
fn announced(domain: u16, env: &[(&str, &str)]) -> Vec<Ipv4Addr> {
    let sock = UdpSocket::bind(("0.0.0.0", spdp_port(domain, 0))).expect("the SPDP port is free");
    sock.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut cmd = common::quit_n5_control(domain, &[]);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut gc = cmd.spawn().unwrap();
    let t0 = Instant::now();
    let mut buf = [0u8; 65536];
    let mut found = None;
    while found.is_none() && t0.elapsed() < Duration::from_secs(20) {
        if let Ok((n, _)) = sock.recv_from(&mut buf) {
            found = spdp_locators(&buf[..n]).filter(|l| !l.is_empty());
        }
    }
    // SIGINT right after the first announcement: the node is still
    // starting, and must stop all the same.
    let status = common::stop_within(&mut gc, 2, Duration::from_secs(10));
    assert!(status.success(), "ground_control after SIGINT: {status}");
    found.expect("an SPDP announcement with locators within 20 s")
}

/// The address of the interface the default route leaves by (no packet is
/// sent), if it is not loopback.
fn outside_address() -> Option<Ipv4Addr> {
    let s = UdpSocket::bind("0.0.0.0:0").ok()?;
    s.connect("10.255.255.255:9").ok()?;
    match s.local_addr().ok()?.ip() {
        std::net::IpAddr::V4(a) if !a.is_loopback() && !a.is_unspecified() => Some(a),
        _ => None,
    }
}

#[test]
fn localhost_only_announces_loopback_alone() {
    let domain = common::unique_domain(0);
    for env in [
        [("ROS_LOCALHOST_ONLY", "1")],
        [("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")],
    ] {
        let locs = announced(domain, &env);
        eprintln!("{env:?}: {locs:?}");
        assert!(
            locs.iter().all(|a| a.is_loopback()),
            "{env:?}: announced {locs:?}"
        );
    }
}

#[test]
fn by_default_every_interface_is_announced() {
    let domain = common::unique_domain(1);
    let locs = announced(domain, &[]);
    eprintln!("default: {locs:?} (outside {:?})", outside_address());
    if let Some(outside) = outside_address() {
        assert!(locs.contains(&outside), "announced {locs:?}, not {outside}");
    }
}

#[test]
fn a_reader_whose_qos_cannot_match_is_warned_about() {
    // A transient-local reader of /uav1/cmd cannot match the volatile
    // writer: ground_control says so on stderr (RustDDS reports it, the
    // middleware log backend forwards it at WARN).
    let domain = common::unique_domain(2);
    let gc = common::quit_n5_control(domain, &[]).spawn().unwrap();
    let peer = common::py_peer(domain, "qos_mismatch.py", &["4".as_ref()])
        .output()
        .unwrap();
    common::signal(&gc, 2);
    let out = gc.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        peer.status.success(),
        "{}",
        String::from_utf8_lossy(&peer.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&peer.stdout).unwrap();
    assert_eq!(got["matched"], 0);
    assert!(err.contains("incompatible QoS"), "{err}");
    let on_rosout = got["rosout"].as_array().unwrap().iter().any(|l| {
        l["level"] == 30
            && l["name"] == "ground_control"
            && l["msg"].as_str().unwrap().contains("incompatible QoS")
    });
    assert!(on_rosout, "{got}");
}

#[test]
fn either_node_stops_on_sigint_however_early_it_comes() {
    // SIGINT while the node is still starting, into a process that
    // inherited SIGINT ignored (as a non-interactive shell's background
    // jobs do, and so CI's tests): before the listeners were installed
    // first thing, a third of such ground_controls and half such fleet_sims
    // never heard it and ran on.
    let domain = common::unique_domain(3);
    let nodes: [&[&str]; 2] = [
        &[
            "ground-control",
            "--policy",
            "policies/quit-n5.toml",
            "--quiet",
        ],
        &["fleet-sim", "--scenario", "bringup/scenarios/quit-n5.toml"],
    ];
    for args in nodes {
        for ms in [30u64, 60, 90, 120, 150, 200, 260, 320] {
            let mut child = std::process::Command::new("sh")
                .arg("-c")
                .arg("trap '' INT; exec \"$0\" \"$@\"")
                .arg(env!("CARGO_BIN_EXE_uavreg"))
                .args(args)
                .current_dir(common::root())
                .env("ROS_DOMAIN_ID", domain.to_string())
                .stdin(std::process::Stdio::null())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap();
            std::thread::sleep(Duration::from_millis(ms));
            let status = common::stop_within(&mut child, 2, Duration::from_secs(5));
            assert!(
                status.success(),
                "{} after SIGINT at {ms} ms: {status}",
                args[0]
            );
        }
    }
}

/// Whether `listener` reports the participant `leaver` (its GUID) gone as
/// disposed within `within`.
fn heard_leave(
    listener: &ros2_client::dds::rustdds::DomainParticipantStatusListener,
    leaver: ros2_client::dds::rustdds::GUID,
    within: Duration,
) -> bool {
    use ros2_client::dds::rustdds::{DomainParticipantStatusEvent, LostReason, StatusEvented};
    let t0 = Instant::now();
    while t0.elapsed() < within {
        match listener.try_recv_status() {
            Some(DomainParticipantStatusEvent::ParticipantLost {
                id,
                reason: LostReason::Disposed,
            }) if id == leaver.prefix => return true,
            Some(_) => {}
            None => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    false
}

#[test]
fn a_participant_that_leaves_says_so_every_time() {
    // A participant dropped just after it wrote its disposes: the event
    // loop took the stop before the disposes in the same wake, and they
    // never left. Its peers kept it (and its cmd writers: fleet_sim ran on
    // "with a controller") until its lease ran out. Before the fix, this
    // test lost 15 of 75 leaves; ros_loop's mismatched-fleet test failed
    // in 3 of 17 runs beside two busy loops.
    use ros2_client::dds::rustdds::{
        DomainParticipant, QosPolicyBuilder, RTPSEntity, TopicKind, no_key,
    };
    let domain = common::unique_domain(4);
    let observer = DomainParticipant::new(domain).expect("the observer's DDS");
    let listener = observer.status_listener();
    let qos = QosPolicyBuilder::new().build();
    let mut lost = Vec::new();
    for run in 0..25 {
        let leaver = DomainParticipant::new(domain).expect("the leaver's DDS");
        let guid = leaver.guid();
        let topic = leaver
            .create_topic(
                "rt/leave_test".to_string(),
                "std_msgs::msg::dds_::String_".to_string(),
                &qos,
                TopicKind::NoKey,
            )
            .unwrap();
        let publisher = leaver.create_publisher(&qos).unwrap();
        let writer: no_key::DataWriter<String> = publisher
            .create_datawriter_no_key_cdr(&topic, None)
            .unwrap();
        let t0 = Instant::now();
        while !observer
            .discovered_writers()
            .iter()
            .any(|w| w.writer_proxy.remote_writer_guid.prefix == guid.prefix)
        {
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "run {run}: the observer never saw the leaver's writer"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        drop((writer, publisher, topic, leaver));
        if !heard_leave(&listener, guid, Duration::from_secs(3)) {
            lost.push(run);
        }
    }
    assert!(
        lost.is_empty(),
        "runs {lost:?} of 25: the observer never heard the participant leave"
    );
}
