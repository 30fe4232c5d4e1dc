//! Parameter files and command-line overrides, resolved the ROS 2 way.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use lfd_ros::{ParamSpec, ParamValue, Params, RosArgs};

fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::new("loopback_only", ParamValue::Bool(false), "loopback"),
        ParamSpec::new("rpm.n_iter", ParamValue::Integer(20), "iterations").range(1.0, 10000.0),
        ParamSpec::new("rpm.reg_final", ParamValue::Double(1.0), "lambda").range(0.0, 1e9),
        ParamSpec::new("scaling", ParamValue::String("none".into()), "scaling")
            .one_of(&["none", "unit_box"]),
        ParamSpec::new("rot_reg", ParamValue::DoubleArray(vec![1e-3; 3]), "rot").length(3),
        ParamSpec::new("frames", ParamValue::StringArray(vec![]), "frames"),
    ]
}

fn temp_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lfd_ros_params_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn args(list: &[&str]) -> RosArgs {
    RosArgs::parse(list.iter().map(|s| s.to_string())).unwrap()
}

#[test]
fn file_wildcards_node_sections_and_overrides() {
    let f = temp_file(
        "a.yaml",
        "registration:\n  ros__parameters:\n    rpm:\n      n_iter: 50\n      reg_final: 1\n    scaling: unit_box\n/**:\n  ros__parameters:\n    loopback_only: true\n    rpm:\n      n_iter: 7\nother_node:\n  ros__parameters:\n    nonsense: 3\n",
    );
    let a = args(&[
        "app-arg",
        "--ros-args",
        "--params-file",
        f.to_str().unwrap(),
        "-p",
        "rot_reg:=[0.0001, 0.0001, 0.1]",
        "-p",
        "frames:=[a, b]",
    ]);
    assert_eq!(a.other, vec!["app-arg".to_string()]);
    let p = Params::resolve("registration", "/", &specs(), &a).unwrap();
    // The node's own section wins over the wildcard even though it comes first in the file.
    assert_eq!(p.int("rpm.n_iter").unwrap(), 50);
    // An integer literal is accepted for a double parameter.
    assert_eq!(p.f64("rpm.reg_final").unwrap(), 1.0);
    assert!(p.bool("loopback_only").unwrap());
    assert_eq!(p.str("scaling").unwrap(), "unit_box");
    assert_eq!(p.f64_array("rot_reg").unwrap(), vec![1e-4, 1e-4, 0.1]);
    assert_eq!(
        p.str_array("frames").unwrap(),
        vec!["a".to_string(), "b".to_string()]
    );
    // -p beats the file; the last file beats earlier ones.
    let g = temp_file(
        "b.yaml",
        "/registration:\n  ros__parameters:\n    rpm:\n      n_iter: 99\n",
    );
    let a = args(&[
        "--ros-args",
        "--params-file",
        f.to_str().unwrap(),
        "--params-file",
        g.to_str().unwrap(),
        "-p",
        "scaling:=none",
    ]);
    let p = Params::resolve("registration", "/", &specs(), &a).unwrap();
    assert_eq!(p.int("rpm.n_iter").unwrap(), 99);
    assert_eq!(p.str("scaling").unwrap(), "none");
    // Namespaced node: /lfd/registration matches "/lfd/registration" and "/**" but not "/registration".
    let h = temp_file("c.yaml", "/lfd/registration:\n  ros__parameters:\n    rpm:\n      n_iter: 3\n/registration:\n  ros__parameters:\n    rpm:\n      n_iter: 4\n");
    let a = args(&[
        "--ros-args",
        "--params-file",
        h.to_str().unwrap(),
        "-r",
        "__ns:=/lfd",
    ]);
    let p = Params::resolve("registration", "/lfd", &specs(), &a).unwrap();
    assert_eq!(p.int("rpm.n_iter").unwrap(), 3);
}

#[test]
fn invalid_values_name_the_parameter_and_origin() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["--ros-args", "-p", "rpm.n_iter:=0"],
            "parameter 'rpm.n_iter': value 0 is out of range [1, 10000] (-p rpm.n_iter:=0)",
        ),
        (
            &["--ros-args", "-p", "rpm.n_iter:=fast"],
            "parameter 'rpm.n_iter' (-p rpm.n_iter:=fast): expected integer, got string",
        ),
        (
            &["--ros-args", "-p", "scaling:=cubic"],
            "parameter 'scaling': \"cubic\" is not one of none, unit_box",
        ),
        (
            &["--ros-args", "-p", "rot_reg:=[1.0, 2.0]"],
            "parameter 'rot_reg': expected 3 elements, got 2",
        ),
        (
            &["--ros-args", "-p", "nope:=1"],
            "parameter 'nope' (-p nope:=1) is not declared by node registration",
        ),
    ];
    for (list, want) in cases {
        let e = Params::resolve("registration", "/", &specs(), &args(list))
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{e}\n  wanted: {want}");
    }
    let f = temp_file(
        "bad.yaml",
        "registration:\n  ros__parameters:\n    scaling: 3\n",
    );
    let e = Params::resolve(
        "registration",
        "/",
        &specs(),
        &args(&["--ros-args", "--params-file", f.to_str().unwrap()]),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("parameter 'scaling' (file ") && e.contains("expected string, got integer 3"),
        "{e}"
    );
    let f = temp_file("broken.yaml", "registration: [ros__parameters\n");
    let e = Params::resolve(
        "registration",
        "/",
        &specs(),
        &args(&["--ros-args", "--params-file", f.to_str().unwrap()]),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("broken.yaml"), "{e}");
    let e = Params::resolve(
        "registration",
        "/",
        &specs(),
        &args(&["--ros-args", "--params-file", "/nonexistent/x.yaml"]),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("cannot read parameter file /nonexistent/x.yaml"),
        "{e}"
    );
    let e = RosArgs::parse([
        "--ros-args".to_string(),
        "-p".to_string(),
        "x=1".to_string(),
    ])
    .unwrap_err()
    .to_string();
    assert!(e.contains("expected name:=value"), "{e}");
}
