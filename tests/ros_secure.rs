//! DDS-Security (SROS2) with a keystore made by bringup/keystore.sh: under
//! `ROS_SECURITY_STRATEGY=Enforce` a node without valid credentials (no
//! such enclave, a permissions document whose signature no longer holds,
//! or a build without the `security` feature) refuses to start in one
//! line, and a valid enclave lets it start secured.

mod common;

use std::process::Command;

const POLICY: &str = "policies/quit-n5.toml";

fn keystore(dir: &std::path::Path) -> std::path::PathBuf {
    let ks = dir.join("keystore");
    let out = Command::new("bash")
        .arg(common::file("bringup/keystore.sh"))
        .arg(&ks)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "keystore.sh: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    ks
}

fn secured(cmd: &mut Command, ks: &std::path::Path) {
    cmd.env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", "Enforce")
        .env("ROS_SECURITY_KEYSTORE", ks);
}

#[test]
fn enforce_without_valid_credentials_refuses_in_one_line() {
    let domain = common::unique_domain(1);
    let dir = tempfile::tempdir().unwrap();
    let ks = keystore(dir.path());
    // No such enclave; then an enclave whose permissions were tampered with.
    let tampered = ks.join("enclaves/ground_control/permissions.p7s");
    for (enclave, tamper) in [("/nobody", false), ("/ground_control", true)] {
        if tamper {
            let t = std::fs::read_to_string(&tampered).unwrap();
            std::fs::write(&tampered, t.replace("rt/*/cmd", "rt/*/cmX")).unwrap();
        }
        let mut gc = common::uavreg(
            domain,
            &[
                "ground-control",
                "--policy",
                POLICY,
                "--ros-args",
                "--enclave",
                enclave,
            ],
        );
        secured(&mut gc, &ks);
        let out = gc.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{enclave}: started");
        let lines: Vec<&str> = err
            .lines()
            .filter(|l| !l.starts_with("[WARN  ") && !l.starts_with("[ERROR "))
            .collect();
        assert_eq!(lines.len(), 1, "{enclave}: {err}");
        assert!(
            lines[0].contains("refusing to start unsecured"),
            "{enclave}: {err}"
        );
    }
}

#[test]
#[cfg(feature = "security")]
fn a_valid_enclave_starts_secured() {
    let domain = common::unique_domain(2);
    let dir = tempfile::tempdir().unwrap();
    let ks = keystore(dir.path());
    let mut gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            POLICY,
            "--ros-args",
            "--enclave",
            "/ground_control",
        ],
    );
    secured(&mut gc, &ks);
    let gc = gc.spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_secs(2));
    common::signal(&gc, 2);
    let out = gc.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("driving 5 UAVs"), "{err}");
    assert!(!err.contains("unsecured"), "{err}");
}
