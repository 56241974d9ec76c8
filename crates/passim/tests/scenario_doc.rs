//! `docs/scenario.md` is the reference of the scenario format. These tests keep it complete
//! and its examples real:
//!
//! - every key of the schema has a row in the section of its table, with every allowed
//!   value of the keys that take a name (`integrator`, `kind`, `type`, `wave`, …), and says
//!   "required" exactly when serde requires the key;
//! - the doc names no key the schema does not have;
//! - every section has a TOML example; complete scenarios parse and validate, fragments
//!   parse and validate once merged into `scenarios/paper.toml`;
//! - every key of the sweep-file schema appears in `docs/sweeps.md`;
//! - the section "URDF scenarios" documents every key of the URDF schema (probed the same
//!   way, table by table) and nothing else, and its examples load: complete ones on their
//!   own, fragments merged into `scenarios/tiago.toml`.
//!
//! The set of keys comes from serde itself, not from a hand-written list: every table of a
//! maximal scenario gets an unknown key, and the `deny_unknown_fields` error ("unknown field
//! `…`, expected one of `a`, `b`, …") lists every field that table's struct has, including
//! fields no file sets. A field added to a settings struct is therefore missing from the doc
//! until someone writes its row. Every field serde lists must also be present in the maximal
//! scenario below (or in a shipped scenario, or in the `to_toml` of either), so that the
//! tables and names below it are probed too: a new sub-table fails the test until the
//! maximal scenario here sets it. A table that accepts an unknown key (a struct without
//! `deny_unknown_fields`) fails the test as well.

use std::collections::{BTreeMap, BTreeSet};

use passim::study::UrdfScenarioFile;
use passim::{Scenario, Sweep, UrdfScenario};
use toml::Value;

const PROBE_KEY: &str = "zz_probe_key";
const PROBE_NAME: &str = "zz_probe_name";

/// A scenario that sets every key of the schema, with every controller type, figure kind,
/// wave and (with [`dopri5_variant`]) integrator.
const MAXIMAL: &str = r#"
name = "maximal"
description = "every key of the schema"

[model]
name = "paper"

[model.params]
m_p = 12.0
m_1 = 12.0
m_2 = 2.0
I_p = 1.2
I_1 = 0.12
I_2 = 0.12
I_2a = 0.0
r = 0.1
D = 0.25
l1 = 0.5
l2 = 0.5
g = 9.81

[plant]
m_p = 1.1
m_1 = 0.9
m_2 = 1.0
I_p = 1.0
I_1 = 1.0
I_2 = 1.0
I_2a = 1.0

[initial]
q = [0.0, 0.0, 5.0, 0.1, 0.2]
wheels = [0.0, 0.0]
v = [0.0, 0.0, 0.0, 0.0]

[reference.base]
speed = 0.5
yaw_rate = 1.2566370614359172
heading0 = 5.0

[reference.theta_1]
offset = 0.1
rate = 0.01
harmonics = [{ amplitude = 1.3, frequency = 1.0, phase = 0.5, wave = "sin" }]

[reference.theta_2]
offset = 2.0
rate = 0.0
harmonics = [{ amplitude = -2.0, frequency = 1.0, phase = 0.5, wave = "cos" }]

[disturbance]
start = 1.0
scale = 1.0
tau_r = [{ amplitude = 5.0, frequency = 1.5, phase = 0.0, wave = "cos" }]
tau_l = [{ amplitude = 5.0, frequency = 1.5, phase = 0.0, wave = "sin" }]
tau_1 = [{ amplitude = 2.0, frequency = 3.0, phase = 0.0, wave = "sin" }]
tau_2 = [{ amplitude = 2.0, frequency = 3.0, phase = 0.0, wave = "cos" }]

[perturbation]
start = 1.0
m_p = [{ amplitude = 2.0, frequency = 1.25, phase = 0.0, wave = "sin" }]
m_1 = [{ amplitude = 2.0, frequency = 1.25, phase = 0.0, wave = "sin" }]
m_2 = [{ amplitude = 1.0, frequency = 1.25, phase = 0.0, wave = "sin" }]
I_p = [{ amplitude = 0.2, frequency = 1.25, phase = 0.0, wave = "sin" }]
I_1 = [{ amplitude = 0.02, frequency = 1.25, phase = 0.0, wave = "sin" }]
I_2 = [{ amplitude = 0.02, frequency = 1.25, phase = 0.0, wave = "sin" }]
I_2a = [{ amplitude = 0.0, frequency = 1.25, phase = 0.0, wave = "sin" }]

[actuators]
limit = [60.0, 60.0, 400.0, 200.0]
rate_limit = [2000.0, 2000.0, 20000.0, 20000.0]

[friction]
viscous = [0.05, 0.05, 0.5, 0.2]
coulomb = [0.1, 0.1, 0.5, 0.2]
smoothing = 0.01

[sensors]
seed = 1
noise_scale = 1.0
noise_eta = [1e-4, 1e-4, 1e-4, 1e-4]
noise_v = [0.01, 0.01, 0.01, 0.01]
counts_per_rev = [4096.0, 4096.0, 4096.0, 4096.0]
delay_samples = 1
velocity_filter = 0.002

[simulation]
horizon = 2.0
step = 0.001
output_interval = 0.01
integrator = "rk4"
rtol = 1e-9
atol = 1e-12
sample_period = 0.002
divergence_bound = 1e6

[metrics]
windows = [
  { name = "early", start = 0.0, end = 1.0, closed = false },
  { name = "late", start = 1.0, end = 2.0, closed = true },
]

[[run]]
name = "pid"
disturbance = false
perturbation = false
controller = { type = "pid", kp = [35.0, 35.0, 35.0, 35.0], ki = [25.0, 25.0, 25.0, 25.0], kd = [5.0, 5.0, 5.0, 5.0] }

[[run]]
name = "pbc"
controller = { type = "pbc", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0] }

[[run]]
name = "apbc"
disturbance = true
perturbation = true
actuators = true
friction = true
sensors = true
controller = { type = "apbc", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0], gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5], gamma_d = [50.0, 50.0, 50.0, 50.0], adapt_parameters = true, adapt_disturbance = false, robust = { kind = "e-mod", sigma = 0.01 } }

[[run]]
name = "apbc-sigma"
controller = { type = "apbc", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0], gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5], gamma_d = [50.0, 50.0, 50.0, 50.0], robust = { kind = "sigma", sigma = 0.05 } }

[[run]]
name = "apbc-dead-zone"
controller = { type = "apbc", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0], gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5], gamma_d = [50.0, 50.0, 50.0, 50.0], robust = { kind = "dead-zone", width = 0.01 } }

[[run]]
name = "apbc-projection"
controller = { type = "apbc", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0], gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5], gamma_d = [50.0, 50.0, 50.0, 50.0], robust = { kind = "projection", lower = [6.0, 6.0, 1.0, 0.6, 0.06, 0.06], upper = [24.0, 24.0, 4.0, 2.4, 0.24, 0.24] } }

[[run]]
name = "apbc-rbf"
controller = { type = "apbc-rbf", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0], gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5], gamma_d = [50.0, 50.0, 50.0, 50.0], adapt_parameters = true, adapt_disturbance = true, robust = { kind = "sigma", sigma = 0.05 }, network = { inputs = ["eta", "v", "vr", "e", "s"], placement = "latin-hypercube", centres = 3, samples = 20, seed = 3, width_factor = 1.5, margin = 0.2, min_span = 0.3, error_range = 0.05, gamma_w = 10.0, robust = { kind = "dead-zone", width = 0.01 }, joints = ["theta_1", "theta_2"] } }

[[run]]
name = "rbf"
controller = { type = "rbf", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0], network = { inputs = ["v"], placement = "grid", centres = 4, robust = { kind = "projection", w_max = 10.0 } } }

[[run]]
name = "rbf-emod"
controller = { type = "rbf", gamma = [6.0, 6.0, 6.0, 6.0], kd1 = [20.0, 20.0, 20.0, 20.0], network = { inputs = ["v", "vr"], robust = { kind = "e-mod", sigma = 0.01 } } }

[[run]]
name = "ct"
disturbance = true
controller = { type = "computed-torque", kp = [100.0, 100.0, 100.0, 100.0], kd = [20.0, 20.0, 20.0, 20.0] }

[[run]]
name = "task-pbc"
controller = { type = "task-pbc", lambda = 5.0, damping = 0.001, gamma = [5.0, 5.0, 5.0, 5.0], kd1 = [20.0, 20.0, 20.0, 20.0] }

[[run]]
name = "task-apbc"
controller = { type = "task-apbc", lambda = 5.0, damping = 0.001, gamma = [5.0, 5.0, 5.0, 5.0], kd1 = [20.0, 20.0, 20.0, 20.0], gamma_alpha = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5], gamma_d = [50.0, 50.0, 50.0, 50.0], adapt_parameters = true, adapt_disturbance = true, robust = { kind = "sigma", sigma = 0.05 } }

[task]
frame = "end_effector"

[task.reference]
type = "circle"
centre = [0.4, -0.3, 0.9]
normal = [0.0, 1.0, 0.0]
start = [0.0, 0.0, 1.0]
radius = 0.1
period = 8.0
phase = 0.0

[[figure]]
file = "tracking.png"
kind = "tracking"
runs = ["pid"]
title = "tracking"
time = [0.0, 2.0]

[[figure]]
file = "errors.png"
kind = "errors"
runs = ["pid", "apbc"]
title = "errors"
time = [0.5, 1.5]

[[figure]]
file = "torques.png"
kind = "torques"
runs = ["apbc"]
title = "torques"
time = [0.0, 1.0]

[[figure]]
file = "rbf-weights.png"
kind = "rbf-weights"
runs = ["apbc-rbf", "rbf"]
title = "weights"

[[figure]]
file = "path.png"
kind = "path"
runs = ["pid", "ct"]
title = "path"
time = [0.0, 2.0]

[report]
pid_nominal = "pid"
apbc_nominal = "apbc"
pid_disturbed = "pid"
apbc_disturbed = "apbc"
late_window = "late"
early_window = "early"
settle_tolerance = 0.01
counteraction_min = 0.5
apbc_payload = "apbc"
before_window = "early"
after_window = "late"
small_error = 0.01
"#;

/// A sweep file that sets every key of the sweep schema, with every distribution.
const MAXIMAL_SWEEP: &str = r#"
name = "maximal"
description = "every key of the sweep schema"
scenario = "paper.toml"
runs = ["pid-disturbed"]
samples = 2
seed = 1
threshold = 0.02
success_window = "15-30"

[[vary]]
key = "plant.m_p"
distribution = "uniform"
min = 0.7
max = 1.3

[[vary]]
key = "plant.m_1"
distribution = "log-uniform"
min = 0.7
max = 1.3

[[vary]]
key = "plant.m_2"
distribution = "normal"
mean = 1.0
std = 0.1

[[vary]]
key = "disturbance.scale"
distribution = "grid"
values = [0.0, 1.0]
"#;

fn repo_file(rel: &str) -> String {
    let path = format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn shipped_scenarios() -> Vec<(String, String)> {
    let dir = format!("{}/../../scenarios", env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            // Sweep files live next to the scenarios; they have a `scenario` key.
            let table = text.parse::<toml::Table>().unwrap();
            if table.contains_key("scenario") {
                continue;
            }
            // URDF scenarios have their own schema and section (tested below).
            if table.get("model").and_then(|m| m.get("urdf")).is_some() {
                continue;
            }
            out.push((path.display().to_string(), text));
        }
    }
    out.sort();
    out
}

/// The maximal scenario with the adaptive integrator (which refuses a sample period).
fn dopri5_variant() -> String {
    let mut v: toml::Table = MAXIMAL.parse().unwrap();
    let sim = v["simulation"].as_table_mut().unwrap();
    sim.insert("integrator".into(), Value::String("dopri5".into()));
    sim.insert("sample_period".into(), Value::Float(0.0));
    // Continuous-time control has no rate limit and no sensors.
    v["actuators"].as_table_mut().unwrap().remove("rate_limit");
    for run in v["run"].as_array_mut().unwrap() {
        run.as_table_mut()
            .unwrap()
            .insert("sensors".into(), Value::Boolean(false));
    }
    toml::to_string(&v).unwrap()
}

/// One step of a path into a TOML document.
#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

fn node_mut<'a>(root: &'a mut Value, path: &[Seg]) -> &'a mut Value {
    let mut cur = root;
    for s in path {
        cur = match s {
            Seg::Key(k) => cur.as_table_mut().unwrap().get_mut(k).unwrap(),
            Seg::Index(i) => &mut cur.as_array_mut().unwrap()[*i],
        };
    }
    cur
}

/// The path of a table as the doc writes it: keys joined by dots, `[]` for an array entry
/// (`run[].controller`, `reference.theta_1.harmonics[]`); the top level is "".
fn normalized(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(_) => s.push_str("[]"),
        }
    }
    s
}

/// A table of the schema: its normalized path and, for internally tagged tables (the
/// controllers), the value of its `type`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct TableId {
    path: String,
    tag: Option<String>,
}

impl std::fmt::Display for TableId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let path = if self.path.is_empty() { "top level" } else { &self.path };
        match &self.tag {
            Some(t) => write!(f, "`{path}` with `type = \"{t}\"`"),
            None => write!(f, "`{path}`"),
        }
    }
}

/// What serde says about the schema, gathered from documents.
#[derive(Default, Debug)]
struct Schema {
    /// Every field each table's struct accepts.
    fields: BTreeMap<TableId, BTreeSet<String>>,
    /// Fields present in the documents.
    present: BTreeMap<TableId, BTreeSet<String>>,
    /// Fields whose removal is a "missing field" error.
    required: BTreeMap<TableId, BTreeSet<String>>,
    /// Allowed names of the keys that take one of a fixed set of strings.
    names: BTreeMap<(TableId, String), BTreeSet<String>>,
}

/// The backquoted names of serde's "expected one of `a`, `b`, `c`", "expected `a` or `b`"
/// or "expected `a`".
fn expected_list(message: &str, after: &str) -> Option<BTreeSet<String>> {
    let rest = &message[message.find(after)? + after.len()..];
    let rest = rest.strip_prefix(", expected ")?;
    let mut rest = rest.strip_prefix("one of ").unwrap_or(rest);
    let mut out = BTreeSet::new();
    while let Some(r) = rest.strip_prefix('`') {
        let end = r.find('`')?;
        out.insert(r[..end].to_string());
        rest = &r[end + 1..];
        // serde writes "`a` or `b`" for two names, "one of `a`, `b`, `c`" for more.
        match rest.strip_prefix(", ").or_else(|| rest.strip_prefix(" or ")) {
            Some(r) => rest = r,
            None => break,
        }
    }
    Some(out)
}

/// Walks every table of `root`, probing each with `parse` (which returns the parser's
/// message on error).
fn walk(root: &Value, path: &mut Vec<Seg>, parse: &dyn Fn(&str) -> Result<(), String>, schema: &mut Schema) {
    let mut probe_doc = root.clone();
    let table = node_mut(&mut probe_doc, path).as_table().unwrap().clone();
    let tag = table.get("type").and_then(|t| t.as_str()).map(str::to_string);
    let id = TableId {
        path: normalized(path),
        tag: tag.clone(),
    };
    // The tag belongs to the untagged table: `run[].controller.type`.
    let untagged = TableId {
        path: id.path.clone(),
        tag: None,
    };
    node_mut(&mut probe_doc, path)
        .as_table_mut()
        .unwrap()
        .insert(PROBE_KEY.into(), Value::Integer(0));
    let text = toml::to_string(&probe_doc).unwrap();
    let fields = match parse(&text) {
        Ok(()) => panic!("table {id} accepts the unknown key `{PROBE_KEY}`: its struct needs deny_unknown_fields"),
        Err(m) => expected_list(&m, &format!("unknown field `{PROBE_KEY}`"))
            .unwrap_or_else(|| panic!("probing table {id}: no list of fields in the message: {m}")),
    };
    schema.fields.entry(id.clone()).or_default().extend(fields);
    for (key, value) in &table {
        let owner = if key == "type" && tag.is_some() { &untagged } else { &id };
        schema.present.entry(owner.clone()).or_default().insert(key.clone());
        path.push(Seg::Key(key.clone()));
        // Required: removing the key is a "missing field" error.
        let mut without = root.clone();
        {
            let mut parent = path.clone();
            parent.pop();
            node_mut(&mut without, &parent).as_table_mut().unwrap().remove(key);
        }
        if let Err(m) = parse(&toml::to_string(&without).unwrap()) {
            if m.contains(&format!("missing field `{key}`")) {
                schema.required.entry(owner.clone()).or_default().insert(key.clone());
            }
        }
        match value {
            Value::Table(_) => walk(root, path, parse, schema),
            Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    if item.is_table() {
                        path.push(Seg::Index(i));
                        walk(root, path, parse, schema);
                        path.pop();
                    }
                }
            }
            Value::String(_) => {
                let mut renamed = root.clone();
                *node_mut(&mut renamed, path) = Value::String(PROBE_NAME.into());
                if let Err(m) = parse(&toml::to_string(&renamed).unwrap()) {
                    if let Some(names) = expected_list(&m, &format!("unknown variant `{PROBE_NAME}`")) {
                        schema
                            .names
                            .entry((owner.clone(), key.clone()))
                            .or_default()
                            .extend(names);
                    }
                }
            }
            _ => {}
        }
        path.pop();
    }
}

fn parse_scenario(text: &str) -> Result<(), String> {
    toml::from_str::<Scenario>(text)
        .map(|_| ())
        .map_err(|e| e.message().to_string())
}

fn parse_sweep(text: &str) -> Result<(), String> {
    Sweep::from_toml(text, "probe.toml")
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// The scenario schema, from the maximal scenarios, the shipped ones and their `to_toml`.
fn scenario_schema() -> Schema {
    let mut docs: Vec<(String, String)> = vec![
        ("MAXIMAL".into(), MAXIMAL.into()),
        ("MAXIMAL with dopri5".into(), dopri5_variant()),
    ];
    docs.extend(shipped_scenarios());
    let mut schema = Schema::default();
    for (name, text) in docs {
        let sc = Scenario::from_toml(&text, &name).unwrap_or_else(|e| panic!("{e}"));
        let written = sc.to_toml();
        let back = Scenario::from_toml(&written, &format!("to_toml of {name}")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, sc, "{name}: to_toml does not read back to the same scenario");
        for t in [text, written] {
            let v = Value::Table(t.parse().unwrap());
            walk(&v, &mut Vec::new(), &parse_scenario, &mut schema);
        }
    }
    // `[task] orientation` parses in a paper scenario and is refused when the scenario is
    // validated (orientation tasks are built for URDF robots only): walked unloaded.
    let oriented = MAXIMAL.replacen(
        "frame = \"end_effector\"\n",
        "frame = \"end_effector\"\norientation = \"fixed\"\n",
        1,
    );
    assert_ne!(oriented, MAXIMAL);
    let e = Scenario::from_toml(&oriented, "oriented.toml").unwrap_err().to_string();
    assert!(
        e.contains("`task.orientation`") && e.contains("URDF robots only"),
        "{e}"
    );
    walk(
        &Value::Table(oriented.parse().unwrap()),
        &mut Vec::new(),
        &parse_scenario,
        &mut schema,
    );
    schema
}

/// One section of a markdown file: heading, the tables it documents and its lines.
#[derive(Debug)]
struct Section {
    heading: String,
    tables: Vec<TableId>,
    lines: Vec<String>,
    toml_blocks: usize,
}

/// The backquoted spans of a line.
fn spans(line: &str) -> Vec<&str> {
    line.split('`').skip(1).step_by(2).collect()
}

/// Splits markdown into sections at headings outside code blocks. A line `Table: …` or
/// `Tables: …` names the tables a section documents: backquoted paths, each optionally
/// followed by a backquoted `type = "…"`; `Table: top level` is the top level.
fn sections(md: &str) -> Vec<Section> {
    let mut out = vec![Section {
        heading: String::new(),
        tables: Vec::new(),
        lines: Vec::new(),
        toml_blocks: 0,
    }];
    let mut fence = false;
    for line in md.lines() {
        if line.starts_with("```") {
            if !fence && line.trim() == "```toml" {
                out.last_mut().unwrap().toml_blocks += 1;
            }
            fence = !fence;
            continue;
        }
        if fence {
            continue;
        }
        if line.starts_with('#') {
            out.push(Section {
                heading: line.to_string(),
                tables: Vec::new(),
                lines: Vec::new(),
                toml_blocks: 0,
            });
            continue;
        }
        let sec = out.last_mut().unwrap();
        if let Some(rest) = line.strip_prefix("Table:").or_else(|| line.strip_prefix("Tables:")) {
            if rest.trim() == "top level" {
                sec.tables.push(TableId {
                    path: String::new(),
                    tag: None,
                });
            }
            for s in spans(rest) {
                if let Some(t) = s.strip_prefix("type = \"").and_then(|t| t.strip_suffix('"')) {
                    sec.tables.last_mut().expect("a type after a table path").tag = Some(t.to_string());
                } else {
                    sec.tables.push(TableId {
                        path: s.to_string(),
                        tag: None,
                    });
                }
            }
        }
        sec.lines.push(line.to_string());
    }
    out
}

/// The keys a table row documents: the backquoted spans of its first cell.
fn row_keys(line: &str) -> Vec<String> {
    let Some(cell) = line.strip_prefix('|').and_then(|l| l.split('|').next()) else {
        return Vec::new();
    };
    spans(cell).into_iter().map(|s| s.trim().to_string()).collect()
}

/// The row of `key` in any section documenting `table`.
fn find_row<'a>(secs: &'a [Section], table: &TableId, key: &str) -> Option<&'a str> {
    secs.iter()
        .filter(|s| s.tables.contains(table))
        .flat_map(|s| s.lines.iter())
        .find(|l| row_keys(l).iter().any(|k| k == key))
        .map(String::as_str)
}

#[test]
fn every_key_of_the_schema_is_documented_in_scenario_md() {
    let schema = scenario_schema();
    let md = doc_parts().0;
    let secs = sections(&md);
    let mut problems = Vec::new();

    // Every field serde knows is set by some document, so that what lies below it is probed.
    for (id, fields) in &schema.fields {
        let present = schema.present.get(id).cloned().unwrap_or_default();
        for f in fields.difference(&present) {
            problems.push(format!(
                "the maximal scenario of this test does not set {f:?} of table {id}: add it to MAXIMAL"
            ));
        }
    }
    // Every key has its row, says "required" when it is, and lists its allowed names.
    let mut all: BTreeMap<TableId, BTreeSet<String>> = schema.fields.clone();
    for (id, keys) in &schema.present {
        all.entry(id.clone()).or_default().extend(keys.iter().cloned());
    }
    for (id, keys) in &all {
        if !secs.iter().any(|s| s.tables.contains(id)) {
            problems.push(format!(
                "docs/scenario.md has no section for table {id} (a line \"Table: {id}\" and a row per key)"
            ));
            continue;
        }
        for key in keys {
            let Some(row) = find_row(&secs, id, key) else {
                problems.push(format!("docs/scenario.md: table {id} has no row for `{key}`"));
                continue;
            };
            let required = schema.required.get(id).is_some_and(|r| r.contains(key));
            if required != row.contains("required") {
                problems.push(format!(
                    "docs/scenario.md: the row of `{key}` in table {id} must {}say \"required\": {row}",
                    if required { "" } else { "not " }
                ));
            }
            for name in schema.names.get(&(id.clone(), key.clone())).into_iter().flatten() {
                if !row.contains(&format!("`\"{name}\"`")) && !row.contains(&format!("`{name}`")) {
                    problems.push(format!(
                        "docs/scenario.md: the row of `{key}` in table {id} does not name `\"{name}\"`"
                    ));
                }
            }
        }
    }
    // Nothing documented that does not exist; every documented table has an example.
    for sec in &secs {
        let mut keys = BTreeSet::new();
        for id in &sec.tables {
            match all.get(id) {
                Some(k) => keys.extend(k.iter().cloned()),
                None => problems.push(format!(
                    "docs/scenario.md `{}`: table {id} is not in the schema",
                    sec.heading
                )),
            }
        }
        if sec.tables.is_empty() {
            continue;
        }
        for line in &sec.lines {
            for k in row_keys(line) {
                if !keys.contains(&k) {
                    problems.push(format!(
                        "docs/scenario.md `{}`: `{k}` is not a key of its tables",
                        sec.heading
                    ));
                }
            }
        }
        if sec.toml_blocks == 0 {
            problems.push(format!("docs/scenario.md `{}`: no TOML example", sec.heading));
        }
    }
    // A sanity check of the probe itself: it must have found what is known to be there.
    for (table, key) in [("simulation", "rtol"), ("run[]", "controller"), ("", "run")] {
        let id = TableId {
            path: table.into(),
            tag: None,
        };
        assert!(
            schema.fields.get(&id).is_some_and(|f| f.contains(key)),
            "probe missed {key}"
        );
    }
    let apbc = TableId {
        path: "run[].controller".into(),
        tag: Some("apbc".into()),
    };
    assert!(schema.fields[&apbc].contains("adapt_disturbance"));
    assert!(
        problems.is_empty(),
        "{} problems:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

/// The ```toml blocks of a markdown file.
fn toml_blocks(md: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur: Option<String> = None;
    for line in md.lines() {
        match &mut cur {
            None if line.trim() == "```toml" => cur = Some(String::new()),
            Some(block) if line.starts_with("```") => {
                out.push(std::mem::take(block));
                cur = None;
            }
            Some(block) => {
                block.push_str(line);
                block.push('\n');
            }
            None => {}
        }
    }
    out
}

/// `fragment` merged into `base`: tables merge key by key, the arrays of tables `run` and
/// `figure` get the fragment's entries appended, any other value is replaced.
fn merge(base: &mut toml::Table, fragment: &toml::Table, top: bool) {
    for (k, v) in fragment {
        match (base.get_mut(k), v) {
            (Some(Value::Table(b)), Value::Table(f)) => merge(b, f, false),
            (Some(Value::Array(b)), Value::Array(f)) if top && (k == "run" || k == "figure" || k == "payload") => {
                b.extend(f.iter().cloned())
            }
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

#[test]
fn the_examples_of_scenario_md_are_real() {
    let md = doc_parts().0;
    let blocks = toml_blocks(&md);
    let paper: toml::Table = repo_file("scenarios/paper.toml").parse().unwrap();
    let tiago: toml::Table = repo_file("scenarios/tiago.toml").parse().unwrap();
    let dir = std::path::PathBuf::from(format!("{}/../../scenarios", env!("CARGO_MANIFEST_DIR")));
    let (mut complete, mut urdf) = (0, 0);
    for (i, block) in blocks.iter().enumerate() {
        let label = format!("docs/scenario.md, TOML block {}", i + 1);
        if block.lines().next() == Some("# complete scenario") {
            complete += 1;
            if let Err(e) = Scenario::from_toml(block, &label) {
                panic!("{e}\n{block}");
            }
        } else if block.lines().next() == Some("# urdf fragment") {
            // The URDF examples of the sections both robot kinds share: into tiago.toml.
            urdf += 1;
            let mut merged = tiago.clone();
            merge(
                &mut merged,
                &block.parse().unwrap_or_else(|e| panic!("{label}: {e}\n{block}")),
                true,
            );
            if let Err(e) = UrdfScenario::from_toml(&toml::to_string(&merged).unwrap(), &label, &dir) {
                panic!("{e}\n{block}");
            }
        } else {
            let fragment: toml::Table = block.parse().unwrap_or_else(|e| panic!("{label}: {e}\n{block}"));
            let mut merged = paper.clone();
            merge(&mut merged, &fragment, true);
            let text = toml::to_string(&merged).unwrap();
            if let Err(e) = Scenario::from_toml(&text, &format!("scenarios/paper.toml with {label}")) {
                panic!("{e}\n{block}");
            }
        }
    }
    assert!(
        complete >= 1 && urdf >= 3,
        "docs/scenario.md has no block starting with `# complete scenario`, or fewer than 3 `# urdf fragment`"
    );
    assert!(
        blocks.len() >= 10,
        "docs/scenario.md has only {} TOML blocks",
        blocks.len()
    );
}

/// The fragment check above is not vacuous: a fragment with a bad value fails it.
#[test]
fn a_bad_fragment_fails_the_merge_check() {
    let mut merged: toml::Table = repo_file("scenarios/paper.toml").parse().unwrap();
    merge(
        &mut merged,
        &"[simulation]\nrtol = -1.0\nintegrator = \"dopri5\"\n".parse().unwrap(),
        true,
    );
    assert!(Scenario::from_toml(&toml::to_string(&merged).unwrap(), "x").is_err());
    let mut merged: toml::Table = repo_file("scenarios/paper.toml").parse().unwrap();
    merge(&mut merged, &"[[run]]\nname = \"pid-nominal\"\ncontroller = { type = \"pbc\", gamma = [1.0, 1.0, 1.0, 1.0], kd1 = [1.0, 1.0, 1.0, 1.0] }\n".parse().unwrap(), true);
    assert!(
        Scenario::from_toml(&toml::to_string(&merged).unwrap(), "x").is_err(),
        "duplicate run name"
    );
}

#[test]
fn the_probe_sees_a_key_no_document_sets() {
    // `closed` of a metrics window has a default; a scenario whose windows never set it
    // still has it listed by the probe.
    let text = MAXIMAL.replace(", closed = false", "").replace(", closed = true", "");
    let v = Value::Table(text.parse().unwrap());
    let mut schema = Schema::default();
    walk(&v, &mut Vec::new(), &parse_scenario, &mut schema);
    let windows = TableId {
        path: "metrics.windows[]".into(),
        tag: None,
    };
    assert!(schema.fields[&windows].contains("closed"));
    assert!(!schema.present[&windows].contains("closed"));
    assert!(schema.required[&windows].contains("name"));
    assert!(!schema.required[&windows].contains("closed"));
    let sim = TableId {
        path: "simulation".into(),
        tag: None,
    };
    let names = &schema.names[&(sim, "integrator".to_string())];
    assert!(names.contains("rk4") && names.contains("dopri5"));
}

#[test]
fn every_key_of_the_sweep_schema_is_documented_in_sweeps_md() {
    let mut schema = Schema::default();
    let robustness = repo_file("scenarios/robustness.toml");
    for text in [MAXIMAL_SWEEP, robustness.as_str()] {
        Sweep::from_toml(text, "sweep.toml").unwrap();
        let v = Value::Table(text.parse().unwrap());
        walk(&v, &mut Vec::new(), &parse_sweep, &mut schema);
    }
    let md = repo_file("docs/sweeps.md");
    // Row keys of the file's tables, `[[vary]]` read as `vary`.
    let keys: BTreeSet<String> = md
        .lines()
        .flat_map(row_keys)
        .map(|k| k.trim_start_matches("[[").trim_end_matches("]]").to_string())
        .collect();
    let mut problems = Vec::new();
    for (id, fields) in &schema.fields {
        let present = schema.present.get(id).cloned().unwrap_or_default();
        for f in fields {
            if !present.contains(f) {
                problems.push(format!("MAXIMAL_SWEEP does not set {f:?} of table {id}"));
            }
            if !keys.contains(f) {
                problems.push(format!("docs/sweeps.md has no table row for `{f}` of table {id}"));
            }
        }
    }
    for ((id, key), names) in &schema.names {
        for n in names {
            if !md.contains(&format!("`{n}`")) && !md.contains(&format!("`\"{n}\"`")) {
                problems.push(format!("docs/sweeps.md does not name `{n}` of `{key}` in table {id}"));
            }
        }
    }
    assert!(
        schema.fields.len() == 2 && schema.names.len() == 1,
        "probe found {schema:?}"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_readme_links_the_reference() {
    let readme = repo_file("README.md");
    let docs = &readme[readme.find("## Documentation").expect("a Documentation section")..];
    let docs = &docs[..docs[3..].find("\n## ").map_or(docs.len(), |i| i + 3)];
    assert!(
        docs.contains("(docs/scenario.md)"),
        "README's Documentation list does not link docs/scenario.md"
    );
}

/// `docs/scenario.md` split into the paper's schema (every section but "URDF scenarios")
/// and the section "URDF scenarios" with its subsections.
fn doc_parts() -> (String, String) {
    let md = repo_file("docs/scenario.md");
    let start = md
        .find("\n## URDF scenarios\n")
        .expect("docs/scenario.md has a section `## URDF scenarios`")
        + 1;
    let end = md[start + 3..].find("\n## ").map_or(md.len(), |e| start + 3 + e + 1);
    (format!("{}{}", &md[..start], &md[end..]), md[start..end].to_string())
}

fn parse_urdf_file(text: &str) -> Result<(), String> {
    toml::from_str::<UrdfScenarioFile>(text)
        .map(|_| ())
        .map_err(|e| e.message().to_string())
}

/// `scenarios/tiago.toml` with every optional key of the URDF schema set.
fn maximal_urdf() -> Value {
    let mut t: toml::Table = repo_file("scenarios/tiago.toml").parse().unwrap();
    let extra: toml::Table = r#"
description = "every key"
[model]
wheel_radius = 0.0985
gravity = 9.81
[plant]
factors = { arm_7_link = 1.1 }
[initial]
base = [0.0, 0.0, 0.0]
[reference.joints.arm_1_joint]
rate = 0.0
[disturbance]
start = 10.0
scale = 1.0
joints = { arm_2_joint = [{ amplitude = 2.0, frequency = 3.0, phase = 0.0, wave = "sin" }] }
[perturbation]
start = 10.0
bodies = { arm_7_link = { m = [{ amplitude = 0.05, frequency = 1.0, phase = 0.0, wave = "sin" }] } }
[[figure]]
file = "f.png"
kind = "errors"
runs = ["pid-nominal"]
title = "t"
time = [0.0, 1.0]
[actuators]
limit = { "*" = "urdf", torso_lift_joint = 1000.0 }
rate_limit = 1.0e4
[friction]
viscous = "urdf"
coulomb = { "*" = 0.0, arm_1_joint = "urdf" }
smoothing = 0.01
[sensors]
seed = 1
noise_scale = 1.0
noise_eta = 1e-4
noise_v = 0.01
counts_per_rev = 4096
delay_samples = 1
velocity_filter = 0.002
[report]
pid_nominal = "pid-nominal"
pid_disturbed = "pid-payload"
apbc_disturbed = "apbc-payload"
early_window = "5-10"
late_window = "20-30"
counteraction_min = 0.5
[limits]
enforce = true
stiffness = { "*" = 1.0e4, arm_5_joint = 100.0, arm_6_joint = 100.0, arm_7_joint = 100.0 }
damping = 0.01
[task]
frame = "arm_tool_link"
orientation = "fixed"
[task.reference]
type = "circle"
centre = [0.69313, -0.02549, 0.57568]
normal = [0.0, 1.0, 0.0]
start = [0.0, 0.0, 1.0]
radius = 0.15
period = 8.0
phase = 0.0
"#
    .parse()
    .unwrap();
    merge(&mut t, &extra, true);
    // The hash of the URDF the scenario names (scenarios/tiago.toml's), so that it loads.
    let hash = passim::study::urdf_hash(repo_file("robots/tiago/tiago.urdf").as_bytes());
    t["model"]
        .as_table_mut()
        .unwrap()
        .insert("urdf_hash".into(), Value::String(hash));
    let runs = t["run"].as_array_mut().unwrap();
    runs[0]
        .as_table_mut()
        .unwrap()
        .insert("disturbance".into(), Value::Boolean(true));
    runs[0]
        .as_table_mut()
        .unwrap()
        .insert("payload".into(), Value::Boolean(true));
    for key in ["actuators", "friction", "sensors", "perturbation"] {
        runs[0].as_table_mut().unwrap().insert(key.into(), Value::Boolean(true));
    }
    let apbc = runs[2]["controller"].as_table_mut().unwrap();
    apbc.insert("adapt_parameters".into(), Value::Boolean(true));
    apbc.insert("adapt_disturbance".into(), Value::Boolean(true));
    let sigma: toml::Table = r#"r = { kind = "sigma", sigma = 0.01 }"#.parse().unwrap();
    apbc.insert("robust".into(), sigma["r"].clone());
    // One adaptive run per kind of robust adaptation (runs 8 to 11).
    let template = runs[2].clone();
    for robust in [
        r#"{ kind = "sigma", sigma = 0.05 }"#,
        r#"{ kind = "e-mod", sigma = 0.05 }"#,
        r#"{ kind = "dead-zone", width = 0.1 }"#,
        r#"{ kind = "projection", lower = -1.0, upper = { "*" = 1.0, "arm_7_link.m" = 2.0 } }"#,
    ] {
        let mut run = template.clone();
        let r: toml::Table = format!("r = {robust}").parse().unwrap();
        run["controller"]
            .as_table_mut()
            .unwrap()
            .insert("robust".into(), r["r"].clone());
        run.as_table_mut().unwrap()["name"] = Value::String(format!("apbc-{}", runs.len()));
        runs.push(run);
    }
    // The neural controllers (runs 12 and 13).
    for run in [
        r#"r = { name = "apbc-rbf", controller = { type = "apbc-rbf", gamma = 5.0, kd1 = 2.0, gamma_d = 1.0, adapt_bodies = ["arm_7_link"], gamma_alpha = 0.01, adapt_parameters = true, adapt_disturbance = true, robust = { kind = "sigma", sigma = 0.05 }, network = { inputs = ["v"], centres = 2, joints = ["arm_1_joint"] } } }"#,
        r#"r = { name = "rbf", controller = { type = "rbf", gamma = 5.0, kd1 = 2.0, network = { inputs = ["v"], centres = 2, joints = ["arm_1_joint"] } } }"#,
    ] {
        let r: toml::Table = run.parse().unwrap();
        runs.push(r["r"].clone());
    }
    // The task-space controllers (runs 14 to 16), on the `[task]` above.
    for run in [
        r#"r = { name = "task-pbc", controller = { type = "task-pbc", lambda = 5.0, lambda_orientation = 5.0, damping = 0.001, gamma = 5.0, kd1 = 2.0 } }"#,
        r#"r = { name = "task-apbc", controller = { type = "task-apbc", lambda = 5.0, lambda_orientation = 5.0, damping = 0.001, gamma = 5.0, kd1 = 2.0, gamma_d = 1.0, adapt_bodies = ["arm_7_link"], gamma_alpha = 0.01, adapt_parameters = true, adapt_disturbance = true, robust = { kind = "e-mod", sigma = 0.05 } } }"#,
        r#"r = { name = "task-kinematic", controller = { type = "task-kinematic", lambda = 5.0, lambda_orientation = 5.0, damping = 0.001, gamma = 5.0, kp = 100.0, kd = 10.0, gravity = true } }"#,
    ] {
        let r: toml::Table = run.parse().unwrap();
        runs.push(r["r"].clone());
    }
    Value::Table(t)
}

#[test]
fn every_key_of_the_urdf_schema_is_documented_in_scenario_md() {
    let root = maximal_urdf();
    parse_urdf_file(&toml::to_string(&root).unwrap()).unwrap();
    // The URDF section, and the sections both robot kinds share (documented once, in the
    // paper's part).
    let shared = ["actuators", "friction", "sensors", "run[].controller.robust", "report"];
    let mut secs = sections(&doc_parts().1);
    secs.extend(
        sections(&doc_parts().0)
            .into_iter()
            .filter(|s| s.tables.iter().any(|t| shared.contains(&t.path.as_str()))),
    );
    // The tables of the URDF schema (the others are maps by joint or body name, or the
    // paper's own tables, documented in their sections).
    let k = |s: &str| Seg::Key(s.into());
    let tables: Vec<(Vec<Seg>, &str, Option<&str>)> = vec![
        (vec![], "", None),
        (vec![k("model")], "model", None),
        (vec![k("plant")], "plant", None),
        (vec![k("initial")], "initial", None),
        (vec![k("reference")], "reference", None),
        (vec![k("disturbance")], "disturbance", None),
        (vec![k("payload"), Seg::Index(0)], "payload[]", None),
        (vec![k("perturbation")], "perturbation", None),
        (vec![k("run"), Seg::Index(0)], "run[]", None),
        (
            vec![k("run"), Seg::Index(0), k("controller")],
            "run[].controller",
            Some("pid"),
        ),
        (
            vec![k("run"), Seg::Index(1), k("controller")],
            "run[].controller",
            Some("pbc"),
        ),
        (
            vec![k("run"), Seg::Index(2), k("controller")],
            "run[].controller",
            Some("apbc"),
        ),
        (
            vec![k("run"), Seg::Index(3), k("controller")],
            "run[].controller",
            Some("computed-torque"),
        ),
        (vec![k("figure"), Seg::Index(0)], "figure[]", None),
        (vec![k("report")], "report", None),
        (vec![k("actuators")], "actuators", None),
        (vec![k("friction")], "friction", None),
        (vec![k("sensors")], "sensors", None),
        (vec![k("limits")], "limits", None),
        (
            vec![k("run"), Seg::Index(8), k("controller"), k("robust")],
            "run[].controller.robust",
            None,
        ),
        (
            vec![k("run"), Seg::Index(9), k("controller"), k("robust")],
            "run[].controller.robust",
            None,
        ),
        (
            vec![k("run"), Seg::Index(10), k("controller"), k("robust")],
            "run[].controller.robust",
            None,
        ),
        (
            vec![k("run"), Seg::Index(11), k("controller"), k("robust")],
            "run[].controller.robust",
            None,
        ),
        (
            vec![k("run"), Seg::Index(12), k("controller")],
            "run[].controller",
            Some("apbc-rbf"),
        ),
        (
            vec![k("run"), Seg::Index(13), k("controller")],
            "run[].controller",
            Some("rbf"),
        ),
        (vec![k("task")], "task", None),
        (
            vec![k("run"), Seg::Index(14), k("controller")],
            "run[].controller",
            Some("task-pbc"),
        ),
        (
            vec![k("run"), Seg::Index(15), k("controller")],
            "run[].controller",
            Some("task-apbc"),
        ),
        (
            vec![k("run"), Seg::Index(16), k("controller")],
            "run[].controller",
            Some("task-kinematic"),
        ),
    ];
    let mut problems = Vec::new();
    let mut documented: BTreeMap<TableId, BTreeSet<String>> = BTreeMap::new();
    for (path, id, tag) in &tables {
        let id = TableId {
            path: id.to_string(),
            tag: tag.map(String::from),
        };
        let mut probe = root.clone();
        let table = node_mut(&mut probe, path).as_table_mut().unwrap();
        let present: Vec<String> = table.keys().cloned().collect();
        table.insert(PROBE_KEY.into(), Value::Integer(0));
        let message = parse_urdf_file(&toml::to_string(&probe).unwrap()).expect_err("an unknown key is refused");
        let mut fields = expected_list(&message, &format!("unknown field `{PROBE_KEY}`"))
            .unwrap_or_else(|| panic!("probing {id}: no list of fields in: {message}"));
        if tag.is_some() {
            // The tag is written in the pid table's rows.
            fields.remove("type");
        }
        for f in fields.iter().filter(|f| !present.contains(f)) {
            problems.push(format!("maximal_urdf does not set {f:?} of table {id}"));
        }
        for f in &fields {
            let Some(row) = find_row(&secs, &id, f) else {
                problems.push(format!("URDF scenarios: table {id} has no row for `{f}`"));
                continue;
            };
            let mut without = root.clone();
            node_mut(&mut without, path).as_table_mut().unwrap().remove(f);
            let required = parse_urdf_file(&toml::to_string(&without).unwrap())
                .is_err_and(|m| m.contains(&format!("missing field `{f}`")));
            if required != row.contains("required") {
                problems.push(format!(
                    "URDF scenarios: the row of `{f}` in table {id} must {}say \"required\"",
                    if required { "" } else { "not " }
                ));
            }
        }
        documented.entry(id).or_default().extend(fields);
    }
    documented
        .entry(TableId {
            path: "run[].controller".into(),
            tag: Some("pid".into()),
        })
        .or_default()
        .insert("type".into());
    documented
        .entry(TableId {
            path: "run[].controller.robust".into(),
            tag: None,
        })
        .or_default()
        .insert("kind".into());
    for sec in &secs {
        if sec.tables.is_empty() {
            continue;
        }
        for id in &sec.tables {
            let Some(keys) = documented.get(id) else {
                problems.push(format!(
                    "URDF scenarios `{}`: table {id} is not in the schema",
                    sec.heading
                ));
                continue;
            };
            for line in &sec.lines {
                for key in row_keys(line) {
                    if !keys.contains(&key) {
                        problems.push(format!(
                            "URDF scenarios `{}`: `{key}` is not a key of {id}",
                            sec.heading
                        ));
                    }
                }
            }
        }
    }
    assert!(
        documented.values().map(BTreeSet::len).sum::<usize>() > 40,
        "the probe found the schema"
    );
    assert!(
        problems.is_empty(),
        "{} problems:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn the_examples_of_the_urdf_section_are_real() {
    let blocks = toml_blocks(&doc_parts().1);
    let dir = std::path::PathBuf::from(format!("{}/../../scenarios", env!("CARGO_MANIFEST_DIR")));
    let tiago: toml::Table = repo_file("scenarios/tiago.toml").parse().unwrap();
    let mut complete = 0;
    for (i, block) in blocks.iter().enumerate() {
        let label = format!("docs/scenario.md, URDF scenarios, TOML block {}", i + 1);
        let text = if block.lines().next() == Some("# complete urdf scenario") {
            complete += 1;
            block.clone()
        } else {
            let fragment: toml::Table = block.parse().unwrap_or_else(|e| panic!("{label}: {e}\n{block}"));
            let mut merged = tiago.clone();
            merge(&mut merged, &fragment, true);
            toml::to_string(&merged).unwrap()
        };
        if let Err(e) = UrdfScenario::from_toml(&text, &label, &dir) {
            panic!("{e}\n{block}");
        }
    }
    assert_eq!(complete, 1);
    assert!(blocks.len() >= 10, "only {} TOML blocks", blocks.len());
}
