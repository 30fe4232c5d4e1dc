//! Wire format: our CDR bytes must equal what ROS 2 Jazzy puts on the wire, as computed by
//! rosbags (`tests/wire_check.py`, `pip install rosbags`), for sample values of every type;
//! and rosbags' bytes (little and big endian) must decode back to the same values.
//!
//! The Python interpreter is `python3`, or `$LFD_PYTHON` if set. A missing rosbags is a test
//! failure, not a skip.

mod samples;

use std::path::{Path, PathBuf};
use std::process::Command;

fn python() -> String {
    std::env::var("LFD_PYTHON").unwrap_or_else(|_| "python3".to_string())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(text: &str) -> Vec<u8> {
    (0..text.len())
        .step_by(2)
        .map(|i| match u8::from_str_radix(&text[i..i + 2], 16) {
            Ok(b) => b,
            Err(e) => panic!("bad hex from wire_check.py: {e}"),
        })
        .collect()
}

fn require_rosbags(python: &str) {
    let probe = Command::new(python)
        .args(["-c", "import rosbags, numpy"])
        .output();
    match probe {
        Ok(out) if out.status.success() => {}
        Ok(out) => panic!(
            "`{python} -c \"import rosbags\"` failed: the wire-format test needs rosbags \
             (run `pip install rosbags`, or point LFD_PYTHON at a Python that has it):\n{}",
            String::from_utf8_lossy(&out.stderr)
        ),
        Err(e) => panic!(
            "cannot run `{python}` ({e}): the wire-format test needs Python 3 with rosbags \
             (`pip install rosbags`; set LFD_PYTHON to choose the interpreter)"
        ),
    }
}

#[test]
fn cdr_matches_rosbags_jazzy() {
    let python = python();
    require_rosbags(&python);

    let samples = samples::all();
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let cases_path = tmp.join("lfd_msgs_wire_cases.json");
    let out_path = tmp.join("lfd_msgs_wire_rosbags.json");

    // Written by hand so that each value keeps its struct field order.
    let mut json = String::from("[\n");
    for (i, sample) in samples.iter().enumerate() {
        if i > 0 {
            json.push_str(",\n");
        }
        json.push_str(&format!(
            "{{\"type\": \"{}\", \"value\": {}, \"cdr\": \"{}\"}}",
            sample.type_name,
            sample.json,
            hex(&sample.cdr)
        ));
    }
    json.push_str("\n]\n");
    if let Err(e) = std::fs::write(&cases_path, json) {
        panic!("cannot write {}: {e}", cases_path.display());
    }
    let _ = std::fs::remove_file(&out_path);

    let output = Command::new(&python)
        .arg(manifest.join("tests/wire_check.py"))
        .arg(&cases_path)
        .arg(manifest)
        .arg(&out_path)
        .output();
    let output = match output {
        Ok(output) => output,
        Err(e) => panic!("cannot run wire_check.py: {e}"),
    };
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    print!("{stdout}");
    eprint!("{stderr}");
    assert!(
        output.status.success(),
        "wire_check.py failed ({}): our CDR differs from rosbags' (see above)",
        output.status
    );

    // The script must have checked exactly our values.
    let checked = stdout
        .lines()
        .find_map(|line| line.strip_prefix("wire_check: "))
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse::<usize>().ok());
    assert_eq!(
        checked,
        Some(samples.len()),
        "wire_check.py did not report checking all {} values",
        samples.len()
    );

    // Round trip: rosbags' bytes, little and big endian, decode to the values we started from.
    let text = match std::fs::read_to_string(&out_path) {
        Ok(text) => text,
        Err(e) => panic!("cannot read {}: {e}", out_path.display()),
    };
    let entries: Vec<serde_json::Value> = match serde_json::from_str(&text) {
        Ok(entries) => entries,
        Err(e) => panic!("bad JSON from wire_check.py: {e}"),
    };
    assert_eq!(entries.len(), samples.len());
    let mut failures = Vec::new();
    for entry in &entries {
        let index = entry["index"].as_u64().map(|i| i as usize);
        let (Some(index), Some(le), Some(be)) = (index, entry["le"].as_str(), entry["be"].as_str())
        else {
            panic!("bad entry from wire_check.py: {entry}");
        };
        let sample = &samples[index];
        for (order, bytes) in [("LE", unhex(le)), ("BE", unhex(be))] {
            if let Err(e) = (sample.check)(&bytes) {
                failures.push(format!("case {index} {} ({order}): {e}", sample.type_name));
            }
        }
        // Our own bytes too, and with 3 bytes of trailing padding.
        let mut padded = sample.cdr.clone();
        padded.extend_from_slice(&[0, 0, 0]);
        for bytes in [&sample.cdr, &padded] {
            if let Err(e) = (sample.check)(bytes) {
                failures.push(format!("case {index} {} (ours): {e}", sample.type_name));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "round trip failed:\n{}",
        failures.join("\n")
    );
    println!(
        "round trip: {} values decoded from rosbags' LE and BE bytes",
        entries.len()
    );
}
