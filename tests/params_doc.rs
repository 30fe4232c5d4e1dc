//! Parameter descriptions are written once, in each node's `specs()`, and `config/<node>.yaml`
//! agrees with them. For every node binary, what `<binary> --help-params` prints (`name (type,
//! default X): description`, one line per parameter) is compared with its parameter file:
//!
//! * every key of the file is a declared parameter, and every declared parameter is in the file;
//! * the comment lines directly above a key, joined with single spaces, are exactly its
//!   description — except a last part that starts with `# Here: `, which says why the file sets
//!   a value other than the declared default;
//! * a value that differs from the default has such a `# Here: ` line, and a value equal to the
//!   default has none;
//! * the value has the declared type, and the nodes' own loader (`Params::resolve`) reads the
//!   file to the same values this test reads.
//!
//! The binaries must be built (`cargo test --workspace` builds them; alone: `cargo build
//! --workspace --bins`). `--help-params` opens no DDS participant: no network is needed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use lfd_ros::process::sibling_binary;
use lfd_ros::{ParamSpec, ParamValue, Params, RosArgs};

/// Every node with a parameter file: `config/<file>.yaml`, binary, package (the loop's
/// nodes, then the demonstrator and `pcd_publisher`).
fn nodes() -> Vec<(&'static str, &'static str, &'static str)> {
    let mut all = lfd_e2e::NODES.to_vec();
    all.push(("demonstrator", "demonstrator", "lfd_demonstrator"));
    all.push(("pcd_publisher", "pcd_publisher", "lfd_ros"));
    all
}

/// The comment line that starts the reason a file sets a value other than the default.
const HERE: &str = "Here:";

fn config_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the repository")
        .join("config")
}

/// A parameter as `--help-params` declares it.
#[derive(Debug)]
struct Declared {
    name: String,
    default: ParamValue,
    description: String,
}

/// A parameter as the YAML file sets it.
#[derive(Debug)]
struct Entry {
    name: String,
    line: usize,
    /// The comment lines above the key before any `# Here: ` line, joined with spaces.
    description: String,
    /// The `# Here: ` part, if any, joined with spaces.
    here: Option<String>,
    /// The value as written.
    value: String,
}

/// `v` as a value of the ROS 2 type `type_name`, converted where the nodes' loader converts
/// (an integer for a double, `[]` for any array); `None` if it is not of that type.
fn typed(type_name: &str, v: ParamValue) -> Option<ParamValue> {
    use ParamValue as V;
    let v = match (type_name, v) {
        ("double", V::Integer(i)) => V::Double(i as f64),
        ("double_array", V::IntegerArray(a)) => {
            V::DoubleArray(a.into_iter().map(|i| i as f64).collect())
        }
        ("bool_array", V::StringArray(a)) if a.is_empty() => V::BoolArray(vec![]),
        ("integer_array", V::StringArray(a)) if a.is_empty() => V::IntegerArray(vec![]),
        ("double_array", V::StringArray(a)) if a.is_empty() => V::DoubleArray(vec![]),
        (_, v) => v,
    };
    (v.type_name() == type_name).then_some(v)
}

/// Equal values, doubles to single precision (some defaults come from `f32` fields).
fn same(a: &ParamValue, b: &ParamValue) -> bool {
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-6 * x.abs().max(y.abs());
    match (a, b) {
        (ParamValue::Double(x), ParamValue::Double(y)) => close(*x, *y),
        (ParamValue::DoubleArray(x), ParamValue::DoubleArray(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| close(*x, *y))
        }
        _ => a == b,
    }
}

/// Runs `binary --help-params` and parses its lines.
fn declared(binary: &str, package: &str) -> Vec<Declared> {
    let path = sibling_binary(binary, package).unwrap_or_else(|e| panic!("{e}"));
    let out = Command::new(&path)
        .arg("--help-params")
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", path.display()));
    assert!(
        out.status.success(),
        "{binary} --help-params failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("--help-params prints UTF-8");
    let parse = |line: &str| -> Option<Declared> {
        let (name, rest) = line.split_once(" (")?;
        let (type_name, rest) = rest.split_once(", default ")?;
        let (default, description) = rest.split_once("): ")?;
        let default = typed(type_name, ParamValue::parse_cli(default)?)?;
        Some(Declared {
            name: name.to_string(),
            default,
            description: description.to_string(),
        })
    };
    let params: Vec<Declared> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            parse(l).unwrap_or_else(|| {
                panic!(
                    "{binary} --help-params: {l:?} is not `name (type, default X): description` \
                     (a description must be one line)"
                )
            })
        })
        .collect();
    assert!(!params.is_empty(), "{binary} --help-params printed nothing");
    params
}

/// Reads the parameters of `file` (sections `<node>:` and `/**:`, then `ros__parameters:`)
/// with the comment lines directly above each key. Nested mappings give dotted names.
fn entries(file: &Path, node: &str) -> Vec<Entry> {
    let text = std::fs::read_to_string(file)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
    let f = file.display();
    let mut out = Vec::new();
    let mut comments: Vec<String> = Vec::new();
    // Mapping keys without a value that enclose the current line: (indent, key).
    let mut open: Vec<(usize, String)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.trim();
        if content.is_empty() {
            comments.clear();
            continue;
        }
        if let Some(c) = content.strip_prefix('#') {
            comments.push(c.trim().to_string());
            continue;
        }
        assert!(
            !raw.starts_with('\t'),
            "{f}:{line}: indent with spaces, not tabs"
        );
        let indent = raw.len() - raw.trim_start().len();
        assert!(
            !content.starts_with('-'),
            "{f}:{line}: write arrays in flow style ([a, b]) so that each key is one line"
        );
        let (key, value) = if let Some(k) = content.strip_suffix(':') {
            (k, "")
        } else {
            content
                .split_once(": ")
                .unwrap_or_else(|| panic!("{f}:{line}: expected `key: value`, got {content:?}"))
        };
        let key = key
            .trim()
            .trim_matches(|c| c == '"' || c == '\'')
            .to_string();
        let value = value.trim().to_string();
        while open.last().is_some_and(|(ind, _)| *ind >= indent) {
            open.pop();
        }
        let comment = std::mem::take(&mut comments);
        match open.len() {
            0 => assert!(
                key == node || key == "/**",
                "{f}:{line}: section {key:?} is neither {node:?} nor \"/**\""
            ),
            1 => assert!(
                key == "ros__parameters" && value.is_empty(),
                "{f}:{line}: {key:?} in section {:?}: only ros__parameters belongs there",
                open[0].1
            ),
            _ => {}
        }
        if value.is_empty() {
            open.push((indent, key));
            continue;
        }
        assert!(
            open.len() >= 2,
            "{f}:{line}: {key:?} outside ros__parameters"
        );
        let mut name: Vec<&str> = open[2..].iter().map(|(_, k)| k.as_str()).collect();
        name.push(&key);
        let split = comment
            .iter()
            .position(|c| c.starts_with(HERE))
            .unwrap_or(comment.len());
        let join = |lines: &[String]| {
            lines
                .iter()
                .filter(|l| !l.is_empty())
                .cloned()
                .collect::<Vec<_>>()
                .join(" ")
        };
        out.push(Entry {
            name: name.join("."),
            line,
            description: join(&comment[..split]),
            here: (split < comment.len()).then(|| join(&comment[split..])),
            value,
        });
    }
    out
}

/// Everything wrong with one node's parameter file.
fn check(file: &str, binary: &str, package: &str) -> Vec<String> {
    let path = config_dir().join(format!("{file}.yaml"));
    let f = format!("config/{file}.yaml");
    let declared = declared(binary, package);
    let entries = entries(&path, file);
    let mut bad = Vec::new();

    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for e in &entries {
        if let Some(first) = seen.insert(&e.name, e.line) {
            bad.push(format!(
                "{f}:{}: `{}` is set twice (also on line {first})",
                e.line, e.name
            ));
        }
    }
    let by_name: BTreeMap<&str, &Declared> =
        declared.iter().map(|d| (d.name.as_str(), d)).collect();
    for d in &declared {
        if !seen.contains_key(d.name.as_str()) {
            bad.push(format!(
                "{f}: {binary}'s parameter `{}` is missing; add it with its description above:\n    # {}\n    {}: {}",
                d.name, d.description, d.name, d.default
            ));
        }
    }
    let mut values: BTreeMap<&str, ParamValue> = BTreeMap::new();
    for e in &entries {
        let at = format!("{f}:{}", e.line);
        let Some(d) = by_name.get(e.name.as_str()) else {
            bad.push(format!(
                "{at}: `{}` is not a parameter of {binary} (see `{binary} --help-params`)",
                e.name
            ));
            continue;
        };
        if e.description != d.description {
            bad.push(format!(
                "{at}: the comment above `{}` is not its description in {binary}'s specs()\n    yaml: {:?}\n    spec: {:?}",
                e.name, e.description, d.description
            ));
        }
        let Some(v) = ParamValue::parse_cli(&e.value).and_then(|v| typed(d.default.type_name(), v))
        else {
            bad.push(format!(
                "{at}: `{}: {}` is not of the declared type {} (default {})",
                e.name,
                e.value,
                d.default.type_name(),
                d.default
            ));
            continue;
        };
        match (&e.here, same(&v, &d.default)) {
            (None, false) => bad.push(format!(
                "{at}: `{}` is {v} here but defaults to {}; say why in a `# {HERE} ` comment line after the description",
                e.name, d.default
            )),
            (Some(h), true) => bad.push(format!(
                "{at}: `{}` is its default {v}, but a comment says why it differs: {h:?}",
                e.name
            )),
            _ => {}
        }
        values.insert(&e.name, v);
    }

    // The nodes' own loader: same types, same values.
    let specs: Vec<ParamSpec> = declared
        .iter()
        .map(|d| {
            ParamSpec::new(
                d.name.clone().leak(),
                d.default.clone(),
                d.description.clone().leak(),
            )
        })
        .collect();
    let args = RosArgs {
        params_files: vec![path.clone()],
        ..RosArgs::default()
    };
    match Params::resolve(file, "/", &specs, &args) {
        Err(e) => bad.push(format!("{f}: {binary} would not start with it: {e}")),
        Ok(params) => {
            for (name, v) in &values {
                let loaded = params.get(name).expect("a declared parameter is resolved");
                if !same(v, loaded) {
                    bad.push(format!(
                        "{f}: `{name}`: this test reads {v}, the nodes' loader {loaded} (a YAML form this test does not understand?)"
                    ));
                }
            }
        }
    }
    bad
}

#[test]
fn every_parameter_file_lists_each_parameter_with_its_description() {
    let files: BTreeSet<String> = std::fs::read_dir(config_dir())
        .expect("config/ is readable")
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "yaml").then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    let nodes = nodes();
    let known: BTreeSet<String> = nodes.iter().map(|(f, _, _)| f.to_string()).collect();
    assert_eq!(
        files, known,
        "config/*.yaml and the nodes this test checks differ: add the node to nodes()"
    );
    let bad: Vec<String> = nodes
        .iter()
        .flat_map(|(file, binary, package)| check(file, binary, package))
        .collect();
    assert!(
        bad.is_empty(),
        "{} disagreement(s) between config/*.yaml and the nodes' specs() (a description is \
         written in specs(); the comment above each key repeats it):\n\n{}",
        bad.len(),
        bad.join("\n\n")
    );
}

#[test]
fn the_reader_takes_the_comment_directly_above_each_key() {
    let dir = std::env::temp_dir().join(format!("lfd_params_doc_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("n.yaml");
    std::fs::write(
        &file,
        "# Header of the file.\n/**:\n  ros__parameters:\n    # Shared.\n    a: 1\nn:\n  ros__parameters:\n    # One line\n    # and its continuation.\n    # Here: the reason.\n    b: [1.0, 2]\n\n    # Detached by the blank line.\n\n    c: \"\"\n    group:\n      # Nested.\n      d: true\n",
    )
    .unwrap();
    let got = entries(&file, "n");
    std::fs::remove_dir_all(&dir).unwrap();
    let summary: Vec<(String, usize, String, Option<String>, String)> = got
        .into_iter()
        .map(|e| (e.name, e.line, e.description, e.here, e.value))
        .collect();
    let s = String::from;
    assert_eq!(
        summary,
        vec![
            (s("a"), 5, s("Shared."), None, s("1")),
            (
                s("b"),
                11,
                s("One line and its continuation."),
                Some(s("Here: the reason.")),
                s("[1.0, 2]")
            ),
            (s("c"), 15, s(""), None, s("\"\"")),
            (s("group.d"), 18, s("Nested."), None, s("true")),
        ]
    );
}
