//! The registration node started for real with a parameter file and a `-p` override; an
//! invalid value is rejected with a message naming the parameter; SIGTERM stops it cleanly.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

fn node_in_netns(args: &str) -> Command {
    let mut c = Command::new("unshare");
    c.arg("-n").arg("bash").arg("-c").arg(format!(
        "{} && exec {} {args}",
        lfd_ros::netns::LO_UP,
        env!("CARGO_BIN_EXE_registration_node")
    ));
    c
}

#[test]
fn yaml_file_and_override_are_used_and_sigterm_stops_the_node() {
    let dir = std::env::temp_dir().join(format!("lfd_node_params_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let yaml = dir.join("registration.yaml");
    std::fs::write(
        &yaml,
        "/**:\n  ros__parameters:\n    loopback_only: true\n    log_level: warn\nregistration:\n  ros__parameters:\n    publish_markers: false\n    service_mapping: cyclone\n    domain_id: 44\n",
    )
    .unwrap();
    let mut child = node_in_netns(&format!(
        "--ros-args --params-file {} -p print_parameters:=true -p domain_id:=45",
        yaml.display()
    ))
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let stdout = child.stdout.take().unwrap();
    let first = BufReader::new(stdout).lines().next().unwrap().unwrap();
    let json = first
        .strip_prefix("parameters: ")
        .unwrap_or_else(|| panic!("{first}"));
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    let p = &v["values"];
    assert_eq!(p["loopback_only"], true);
    assert_eq!(p["publish_markers"], false);
    assert_eq!(p["service_mapping"], "cyclone");
    assert_eq!(p["log_level"], "warn");
    assert_eq!(p["domain_id"], 45, "-p overrides the file");
    assert_eq!(p["print_parameters"], true);
    let status = Command::new("kill")
        .arg("-TERM")
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(status.success());
    let exit = child.wait().unwrap();
    assert!(exit.success(), "node exit after SIGTERM: {exit:?}");
}

#[test]
fn invalid_values_are_rejected_naming_the_parameter() {
    let out = node_in_netns("--ros-args -p publish_markers:=maybe -p loopback_only:=true")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "parameter 'publish_markers' (-p publish_markers:=maybe): expected bool, got string"
        ),
        "{err}"
    );
    let out = node_in_netns("--ros-args -p service_mapping:=zenoh")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "parameter 'service_mapping': \"zenoh\" is not one of enhanced, cyclone, basic"
        ),
        "{err}"
    );
    let out = node_in_netns("--ros-args -p domain_id:=999")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("parameter 'domain_id': value 999 is out of range [-1, 232]"),
        "{err}"
    );
}
