//! Node parameters the ROS 2 way: declared once with type, default, description and
//! validation; read from parameter YAML files (`<node>: ros__parameters: …`, `/**`) and from
//! `--ros-args --params-file FILE -p name:=value` on the command line.
//!
//! Precedence, lowest first: declared default, parameter files in command-line order (within a
//! file, wildcard sections before the node's own section), `-p` overrides.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;
use yaml_rust2::{Yaml, YamlLoader};

use crate::error::RuntimeError;

/// A parameter value (the ROS 2 parameter types lfd uses).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
#[non_exhaustive]
pub enum ParamValue {
    /// bool
    Bool(bool),
    /// int64
    Integer(i64),
    /// float64
    Double(f64),
    /// string
    String(String),
    /// bool[]
    BoolArray(Vec<bool>),
    /// int64[]
    IntegerArray(Vec<i64>),
    /// float64[]
    DoubleArray(Vec<f64>),
    /// string[]
    StringArray(Vec<String>),
}

impl ParamValue {
    /// The ROS 2 type name ("bool", "integer", "double", "string", "double_array", …).
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Bool(_) => "bool",
            Self::Integer(_) => "integer",
            Self::Double(_) => "double",
            Self::String(_) => "string",
            Self::BoolArray(_) => "bool_array",
            Self::IntegerArray(_) => "integer_array",
            Self::DoubleArray(_) => "double_array",
            Self::StringArray(_) => "string_array",
        }
    }

    /// Converts `self` to the type of `like`, where ROS 2 users would expect it to work
    /// (an integer literal for a double parameter, `[]` for any array).
    fn coerce_to(self, like: &ParamValue) -> Option<ParamValue> {
        use ParamValue as V;
        match (self, like) {
            (V::Integer(i), V::Double(_)) => Some(V::Double(i as f64)),
            (V::IntegerArray(a), V::DoubleArray(_)) => {
                Some(V::DoubleArray(a.into_iter().map(|i| i as f64).collect()))
            }
            (V::StringArray(a), V::BoolArray(_) | V::IntegerArray(_) | V::DoubleArray(_))
                if a.is_empty() =>
            {
                Some(like.empty_like())
            }
            (v, l) if std::mem::discriminant(&v) == std::mem::discriminant(l) => Some(v),
            _ => None,
        }
    }

    fn empty_like(&self) -> ParamValue {
        match self {
            Self::BoolArray(_) => Self::BoolArray(vec![]),
            Self::IntegerArray(_) => Self::IntegerArray(vec![]),
            Self::DoubleArray(_) => Self::DoubleArray(vec![]),
            other => other.clone(),
        }
    }

    /// Parses a value written on the command line (`-p name:=value`) the way ROS 2 does: as
    /// YAML, so `true`, `3`, `0.5`, `[1.0, 2.0]`, `"text"` and `text` all work.
    pub fn parse_cli(text: &str) -> Option<ParamValue> {
        let docs = YamlLoader::load_from_str(text).ok()?;
        match docs.first() {
            None => Some(Self::String(String::new())),
            Some(y) => Self::from_yaml(y),
        }
    }

    fn from_yaml(y: &Yaml) -> Option<ParamValue> {
        Some(match y {
            Yaml::Boolean(b) => Self::Bool(*b),
            Yaml::Integer(i) => Self::Integer(*i),
            Yaml::Real(_) => Self::Double(y.as_f64()?),
            Yaml::String(s) => Self::String(s.clone()),
            Yaml::Array(a) => {
                if a.is_empty() {
                    Self::StringArray(vec![])
                } else if a.iter().all(|v| matches!(v, Yaml::Boolean(_))) {
                    Self::BoolArray(a.iter().filter_map(Yaml::as_bool).collect())
                } else if a.iter().all(|v| matches!(v, Yaml::Integer(_))) {
                    Self::IntegerArray(a.iter().filter_map(Yaml::as_i64).collect())
                } else if a
                    .iter()
                    .all(|v| matches!(v, Yaml::Integer(_) | Yaml::Real(_)))
                {
                    Self::DoubleArray(
                        a.iter()
                            .map(|v| v.as_f64().or_else(|| v.as_i64().map(|i| i as f64)))
                            .collect::<Option<Vec<f64>>>()?,
                    )
                } else if a.iter().all(|v| matches!(v, Yaml::String(_))) {
                    Self::StringArray(
                        a.iter()
                            .filter_map(|v| v.as_str().map(String::from))
                            .collect(),
                    )
                } else {
                    return None;
                }
            }
            _ => return None,
        })
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Bool(v) => write!(f, "{v}"),
            Self::Integer(v) => write!(f, "{v}"),
            Self::Double(v) => write!(f, "{v}"),
            Self::String(v) => write!(f, "{v:?}"),
            Self::BoolArray(v) => write!(f, "{v:?}"),
            Self::IntegerArray(v) => write!(f, "{v:?}"),
            Self::DoubleArray(v) => write!(f, "{v:?}"),
            Self::StringArray(v) => write!(f, "{v:?}"),
        }
    }
}

/// What values a parameter accepts beyond its type.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Constraint {
    /// Any value of the type.
    None,
    /// A number (or every element of a number array) in `[min, max]`.
    Range {
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// A string among these.
    OneOf(&'static [&'static str]),
    /// An array of exactly this many elements.
    Length(usize),
}

/// A declared parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// Name (dots for nesting: `rpm.n_iter` is `rpm: {n_iter: …}` in YAML).
    pub name: &'static str,
    /// Default value; also fixes the type.
    pub default: ParamValue,
    /// One line for users (shown by `--help-params` and the parameter services).
    pub description: &'static str,
    /// Validation.
    pub constraint: Constraint,
}

impl ParamSpec {
    /// A parameter without constraint.
    pub fn new(name: &'static str, default: ParamValue, description: &'static str) -> Self {
        Self {
            name,
            default,
            description,
            constraint: Constraint::None,
        }
    }

    /// With a numeric range.
    pub fn range(mut self, min: f64, max: f64) -> Self {
        self.constraint = Constraint::Range { min, max };
        self
    }

    /// With allowed strings.
    pub fn one_of(mut self, options: &'static [&'static str]) -> Self {
        self.constraint = Constraint::OneOf(options);
        self
    }

    /// With a fixed array length.
    pub fn length(mut self, n: usize) -> Self {
        self.constraint = Constraint::Length(n);
        self
    }

    /// Checks `value` (already of the right type) against the constraint.
    ///
    /// # Returns
    /// A message naming the parameter, the value and what is allowed.
    pub fn check(&self, value: &ParamValue) -> Result<(), String> {
        let name = self.name;
        match (&self.constraint, value) {
            (Constraint::None, _) => Ok(()),
            (Constraint::Range { min, max }, v) => {
                let nums: Vec<f64> = match v {
                    ParamValue::Integer(i) => vec![*i as f64],
                    ParamValue::Double(d) => vec![*d],
                    ParamValue::IntegerArray(a) => a.iter().map(|i| *i as f64).collect(),
                    ParamValue::DoubleArray(a) => a.clone(),
                    _ => vec![],
                };
                match nums
                    .iter()
                    .find(|x| !(x.is_finite() && **x >= *min && **x <= *max))
                {
                    Some(bad) => Err(format!(
                        "parameter '{name}': value {bad} is out of range [{min}, {max}]"
                    )),
                    None => Ok(()),
                }
            }
            (Constraint::OneOf(options), ParamValue::String(s)) => {
                if options.contains(&s.as_str()) {
                    Ok(())
                } else {
                    Err(format!(
                        "parameter '{name}': {s:?} is not one of {}",
                        options.join(", ")
                    ))
                }
            }
            (Constraint::Length(n), v) => {
                let len = match v {
                    ParamValue::BoolArray(a) => a.len(),
                    ParamValue::IntegerArray(a) => a.len(),
                    ParamValue::DoubleArray(a) => a.len(),
                    ParamValue::StringArray(a) => a.len(),
                    _ => *n,
                };
                if len == *n {
                    Ok(())
                } else {
                    Err(format!(
                        "parameter '{name}': expected {n} elements, got {len}"
                    ))
                }
            }
            _ => Ok(()),
        }
    }

    /// Type-checks and validates a value from outside, converting where ROS 2 would.
    pub fn accept(&self, value: ParamValue, origin: &str) -> Result<ParamValue, RuntimeError> {
        let v = value
            .clone()
            .coerce_to(&self.default)
            .ok_or_else(|| RuntimeError::Parameter {
                message: format!(
                    "parameter '{}' ({origin}): expected {}, got {} {}",
                    self.name,
                    self.default.type_name(),
                    value.type_name(),
                    value
                ),
            })?;
        self.check(&v).map_err(|m| RuntimeError::Parameter {
            message: format!("{m} ({origin})"),
        })?;
        Ok(v)
    }
}

/// The ROS 2 arguments of a command line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `--params-file FILE`, in order.
    pub params_files: Vec<PathBuf>,
    /// `-p name:=value`, in order (value unparsed).
    pub overrides: Vec<(String, String)>,
    /// `-r __node:=NAME`.
    pub node_name: Option<String>,
    /// `-r __ns:=/NS`.
    pub namespace: Option<String>,
    /// `--log-level LEVEL`.
    pub log_level: Option<String>,
    /// Arguments that are not ROS arguments (program name excluded).
    pub other: Vec<String>,
}

impl RosArgs {
    /// Splits a command line (`std::env::args().skip(1)`) into ROS arguments and the rest.
    ///
    /// # Errors
    /// A flag without its value, or a `-p` without `:=`.
    pub fn parse<I: IntoIterator<Item = String>>(args: I) -> Result<Self, RuntimeError> {
        let mut out = RosArgs::default();
        let mut it = args.into_iter();
        let mut in_ros = false;
        let bad = |m: String| RuntimeError::Arguments { message: m };
        while let Some(a) = it.next() {
            if !in_ros {
                if a == "--ros-args" {
                    in_ros = true;
                } else {
                    out.other.push(a);
                }
                continue;
            }
            match a.as_str() {
                "--" => in_ros = false,
                "--ros-args" => {}
                "--params-file" => {
                    let f = it
                        .next()
                        .ok_or_else(|| bad("--params-file needs a FILE".into()))?;
                    out.params_files.push(PathBuf::from(f));
                }
                "-p" | "--param" => {
                    let kv = it
                        .next()
                        .ok_or_else(|| bad(format!("{a} needs name:=value")))?;
                    let (k, v) = kv
                        .split_once(":=")
                        .ok_or_else(|| bad(format!("{a} {kv}: expected name:=value")))?;
                    out.overrides.push((k.to_string(), v.to_string()));
                }
                "-r" | "--remap" => {
                    let kv = it
                        .next()
                        .ok_or_else(|| bad(format!("{a} needs from:=to")))?;
                    let (k, v) = kv
                        .split_once(":=")
                        .ok_or_else(|| bad(format!("{a} {kv}: expected from:=to")))?;
                    match k {
                        "__node" | "__name" => out.node_name = Some(v.to_string()),
                        "__ns" => out.namespace = Some(v.to_string()),
                        _ => {
                            return Err(bad(format!(
                                "remapping {k} is not supported (only __node and __ns)"
                            )))
                        }
                    }
                }
                "--log-level" => {
                    let l = it
                        .next()
                        .ok_or_else(|| bad("--log-level needs a LEVEL".into()))?;
                    let level = l.rsplit_once(":=").map(|(_, v)| v.to_string()).unwrap_or(l);
                    out.log_level = Some(level);
                }
                other => return Err(bad(format!("unknown ROS argument {other}"))),
            }
        }
        Ok(out)
    }
}

/// Resolved parameter values of a node.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Params {
    values: BTreeMap<String, ParamValue>,
}

fn flatten(prefix: &str, y: &Yaml, out: &mut Vec<(String, Yaml)>) {
    if let Yaml::Hash(h) = y {
        for (k, v) in h {
            let key = match k {
                Yaml::String(s) => s.clone(),
                Yaml::Integer(i) => i.to_string(),
                _ => continue,
            };
            let name = if prefix.is_empty() {
                key
            } else {
                format!("{prefix}.{key}")
            };
            if matches!(v, Yaml::Hash(_)) {
                flatten(&name, v, out);
            } else {
                out.push((name, v.clone()));
            }
        }
    }
}

/// Does a YAML section key apply to the node `fqn` (e.g. "/lfd/registration")?
fn section_matches(key: &str, node: &str, fqn: &str) -> Option<u8> {
    let k = key.trim();
    if k == "/**" || k == "**" {
        return Some(0);
    }
    if let Some(rest) = k.strip_prefix("/**/") {
        return (rest == node).then_some(1);
    }
    if k == node || k == fqn || k.trim_start_matches('/') == fqn.trim_start_matches('/') {
        return Some(2);
    }
    None
}

impl Params {
    /// Resolves every declared parameter.
    ///
    /// # Arguments
    /// * `node` — the node's name; `namespace` — its namespace ("/" for none).
    /// * `specs` — the declarations.
    /// * `args` — the parsed command line.
    ///
    /// # Errors
    /// An unreadable or malformed file, an undeclared parameter, a wrong type or a value that
    /// fails validation — the message names the parameter and where the value came from.
    pub fn resolve(
        node: &str,
        namespace: &str,
        specs: &[ParamSpec],
        args: &RosArgs,
    ) -> Result<Self, RuntimeError> {
        Self::resolve_with(node, namespace, specs, args, |path, node, fqn| {
            Self::read_file(path, node, fqn)
        })
    }

    /// As [`Params::resolve`], with the text of each of `args.params_files` given by `text`
    /// instead of read from disk (tests and fuzzing: the same parsing and checks, no files).
    ///
    /// # Errors
    /// As [`Params::resolve`].
    pub fn resolve_texts(
        node: &str,
        namespace: &str,
        specs: &[ParamSpec],
        args: &RosArgs,
        text: impl Fn(&Path) -> String,
    ) -> Result<Self, RuntimeError> {
        Self::resolve_with(node, namespace, specs, args, |path, node, fqn| {
            Self::parse_file_text(&text(path), path, node, fqn)
        })
    }

    fn resolve_with(
        node: &str,
        namespace: &str,
        specs: &[ParamSpec],
        args: &RosArgs,
        read: impl Fn(&Path, &str, &str) -> Result<Vec<(String, Yaml, String)>, RuntimeError>,
    ) -> Result<Self, RuntimeError> {
        let mut values: BTreeMap<String, ParamValue> = specs
            .iter()
            .map(|s| (s.name.to_string(), s.default.clone()))
            .collect();
        let fqn = if namespace.trim_matches('/').is_empty() {
            format!("/{node}")
        } else {
            format!("/{}/{node}", namespace.trim_matches('/'))
        };
        let find = |name: &str| specs.iter().find(|s| s.name == name);
        for file in &args.params_files {
            for (name, y, origin) in read(file, node, &fqn)? {
                let spec = find(&name).ok_or_else(|| RuntimeError::Parameter {
                    message: format!(
                        "parameter '{name}' ({origin}) is not declared by node {node}"
                    ),
                })?;
                let v = ParamValue::from_yaml(&y).ok_or_else(|| RuntimeError::Parameter {
                    message: format!("parameter '{name}' ({origin}): unsupported value {y:?}"),
                })?;
                values.insert(name, spec.accept(v, &origin)?);
            }
        }
        for (name, text) in &args.overrides {
            let origin = format!("-p {name}:={text}");
            let spec = find(name).ok_or_else(|| RuntimeError::Parameter {
                message: format!("parameter '{name}' ({origin}) is not declared by node {node}"),
            })?;
            let v = ParamValue::parse_cli(text).ok_or_else(|| RuntimeError::Parameter {
                message: format!("parameter '{name}' ({origin}): cannot parse {text:?}"),
            })?;
            values.insert(name.clone(), spec.accept(v, &origin)?);
        }
        Ok(Self { values })
    }

    fn read_file(
        path: &Path,
        node: &str,
        fqn: &str,
    ) -> Result<Vec<(String, Yaml, String)>, RuntimeError> {
        let text = std::fs::read_to_string(path).map_err(|e| RuntimeError::Parameter {
            message: format!("cannot read parameter file {}: {e}", path.display()),
        })?;
        Self::parse_file_text(&text, path, node, fqn)
    }

    /// The parameters that the text of the parameter file `path` gives node `node` (fully
    /// qualified `fqn`): `(name, value, origin)`, the most specific section last.
    fn parse_file_text(
        text: &str,
        path: &Path,
        node: &str,
        fqn: &str,
    ) -> Result<Vec<(String, Yaml, String)>, RuntimeError> {
        let docs = YamlLoader::load_from_str(text).map_err(|e| RuntimeError::Parameter {
            message: format!("parameter file {}: {e}", path.display()),
        })?;
        let mut sections: Vec<(u8, Vec<(String, Yaml)>)> = Vec::new();
        for doc in &docs {
            let Yaml::Hash(top) = doc else {
                return Err(RuntimeError::Parameter {
                    message: format!(
                        "parameter file {}: expected a mapping of node names",
                        path.display()
                    ),
                });
            };
            for (k, v) in top {
                let Some(key) = k.as_str() else { continue };
                let Some(rank) = section_matches(key, node, fqn) else {
                    continue;
                };
                let params = &v["ros__parameters"];
                if params.is_badvalue() {
                    return Err(RuntimeError::Parameter {
                        message: format!(
                            "parameter file {}: section '{key}' has no 'ros__parameters' key",
                            path.display()
                        ),
                    });
                }
                let mut flat = Vec::new();
                flatten("", params, &mut flat);
                sections.push((rank, flat));
            }
        }
        sections.sort_by_key(|(rank, _)| *rank);
        let origin = format!("file {}", path.display());
        Ok(sections
            .into_iter()
            .flat_map(|(_, f)| f)
            .map(|(n, y)| (n, y, origin.clone()))
            .collect())
    }

    /// The value of a declared parameter.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.values.get(name)
    }

    /// Every (name, value), sorted by name.
    pub fn iter(&self) -> impl Iterator<Item = (&String, &ParamValue)> {
        self.values.iter()
    }

    fn typed<T>(
        &self,
        name: &str,
        f: impl Fn(&ParamValue) -> Option<T>,
    ) -> Result<T, RuntimeError> {
        self.values
            .get(name)
            .and_then(f)
            .ok_or_else(|| RuntimeError::Parameter {
                message: format!("parameter '{name}' is not declared with this type"),
            })
    }

    /// A bool parameter.
    pub fn bool(&self, name: &str) -> Result<bool, RuntimeError> {
        self.typed(name, |v| match v {
            ParamValue::Bool(b) => Some(*b),
            _ => None,
        })
    }

    /// An integer parameter.
    pub fn int(&self, name: &str) -> Result<i64, RuntimeError> {
        self.typed(name, |v| match v {
            ParamValue::Integer(i) => Some(*i),
            _ => None,
        })
    }

    /// A double parameter.
    pub fn f64(&self, name: &str) -> Result<f64, RuntimeError> {
        self.typed(name, |v| match v {
            ParamValue::Double(d) => Some(*d),
            _ => None,
        })
    }

    /// A string parameter.
    pub fn str(&self, name: &str) -> Result<String, RuntimeError> {
        self.typed(name, |v| match v {
            ParamValue::String(s) => Some(s.clone()),
            _ => None,
        })
    }

    /// A double array parameter.
    pub fn f64_array(&self, name: &str) -> Result<Vec<f64>, RuntimeError> {
        self.typed(name, |v| match v {
            ParamValue::DoubleArray(a) => Some(a.clone()),
            _ => None,
        })
    }

    /// A string array parameter.
    pub fn str_array(&self, name: &str) -> Result<Vec<String>, RuntimeError> {
        self.typed(name, |v| match v {
            ParamValue::StringArray(a) => Some(a.clone()),
            _ => None,
        })
    }
}
