//! Bad values in every numeric key: for each numeric key of the case schema, taken from the
//! shipped cases (`cases/*.toml` read by the schema, its defaults filled in as
//! `case.resolved.toml` has them, the TOML tables flattened: a new key is covered without a
//! change here), NaN, inf, -inf, 0 and a negative value are put in, one at a
//! time, and `bubblefsi check` is run in this process (`coordinator::io::check::check`, what
//! the binary's `check` calls; the binary's own printing of its error, `error: <message>` and
//! exit status 2, is `cli::reject`'s). Each must be refused with exit status 2 and one line
//! naming the key, or be accepted only where the value is legitimate ([`MAY_ACCEPT`]), without
//! a panic.

use crate::common::{root, TempDir};
use std::collections::BTreeMap;
use toml::Value;

/// The values put in, by name.
const BAD: [&str; 5] = ["nan", "inf", "-inf", "zero", "negative"];

/// Keys (their arrays of tables unnumbered, `body[]`) where a bad value may be accepted, with
/// the values and why that is legitimate. Anything else accepted fails the test; NaN and
/// infinities are never legitimate. Keys no shipped case has (a meridian's `points_m`,
/// `[body.prescribed]`, `rayleigh_alpha_per_s`, `hht_alpha`, the optional keys left unset) are
/// not generated: give a shipped case the key and it is.
const MAY_ACCEPT: &[(&str, &[&str], &str)] = &[
    // the z coordinate of the bubble's or a body's centre, and of a probe, is anywhere on the
    // axis in free field (0 and negative too); the r or x, y components are 0 on the axis
    (
        "bubble.center_m[2]",
        &["zero", "negative"],
        "z anywhere on the axis",
    ),
    ("bubble.center_m[0]", &["zero"], "x = 0 on the axis"),
    ("bubble.center_m[1]", &["zero"], "y = 0 on the axis"),
    (
        "body[].center_m[2]",
        &["zero", "negative"],
        "z anywhere on the axis",
    ),
    ("body[].center_m[0]", &["zero"], "x = 0 on the axis"),
    ("body[].center_m[1]", &["zero"], "y = 0 on the axis"),
    ("probe[].at_m[0]", &["zero"], "r = 0: on the axis"),
    ("probe[].at_m[1]", &["zero", "negative"], "z anywhere"),
    // no gravity, no vapour pressure, no surface tension, an empty cavity
    ("liquid.gravity_m_s2", &["zero"], "no gravity"),
    ("liquid.vapour_pressure_pa", &["zero"], "no vapour pressure"),
    (
        "liquid.surface_tension_n_m",
        &["zero"],
        "no surface tension",
    ),
    (
        "bubble.initial_gas_pressure_pa",
        &["zero"],
        "an empty cavity",
    ),
    // counts and factors whose 0 means "none": no smoothing, no surfaces, no curvature
    // refinement, no damping, no reuse of past columns, no retries
    ("numerics.smoothing_interval", &["zero"], "no smoothing"),
    (
        "numerics.curvature_refinement",
        &["zero"],
        "equal arc length",
    ),
    ("output.vtk_interval", &["zero"], "no surfaces"),
    ("output.revolve_segments", &["zero"], "meridian lines only"),
    // an evacuated shell, a dry face in vacuum
    (
        "body[].structure.internal_pressure_pa",
        &["zero"],
        "a vacuum inside or behind",
    ),
    (
        "body[].structure.rayleigh_beta_s",
        &["zero"],
        "no stiffness damping",
    ),
    ("coupling.reuse", &["zero"], "no past windows' columns"),
    ("coupling.non_convergence_retries", &["zero"], "no retries"),
    // no grace after SIGTERM: SIGKILL at once (documented: coordinator/src/case/resolve)
    (
        "coupling.stop_grace_s",
        &["zero"],
        "SIGKILL right after SIGTERM",
    ),
    (
        "coupling.absolute_tolerance",
        &["zero"],
        "relative tolerance alone",
    ),
    // Poisson's ratio lies in (-1, 0.5): 0 and the negative value tried (-nu) are materials
    (
        "body[].structure.poisson_ratio",
        &["zero", "negative"],
        "auxetic materials, cork",
    ),
    // generalised-alpha rho_inf in [0, 1]
    (
        "body[].structure.scheme.generalized_alpha_rho_inf",
        &["zero"],
        "its range [0, 1]",
    ),
];

/// A numeric leaf of a case: its path as the errors name keys (`body[0].structure.mass_kg`,
/// array elements `bubble.center_m[2]`) and its value.
struct Leaf {
    path: Vec<Step>,
    integer: bool,
    value: f64,
}

#[derive(Clone)]
enum Step {
    Key(String),
    /// An element of an array of tables.
    Table(usize),
    /// An element of an array of numbers (or of arrays).
    Element(usize),
}

impl Leaf {
    /// The key as an error names it: arrays of tables numbered, no element index.
    fn key(&self) -> String {
        let mut k = String::new();
        for s in &self.path {
            match s {
                Step::Key(name) => {
                    if !k.is_empty() {
                        k.push('.');
                    }
                    k += name;
                }
                Step::Table(i) => k += &format!("[{i}]"),
                Step::Element(_) => break,
            }
        }
        k
    }

    /// The schema's key: arrays of tables unnumbered, elements numbered (the allow-list's).
    fn schema_key(&self) -> String {
        let mut k = String::new();
        for s in &self.path {
            match s {
                Step::Key(name) => {
                    if !k.is_empty() {
                        k.push('.');
                    }
                    k += name;
                }
                Step::Table(_) => k += "[]",
                Step::Element(i) => k += &format!("[{i}]"),
            }
        }
        k
    }
}

fn leaves(v: &Value, path: &mut Vec<Step>, out: &mut Vec<Leaf>) {
    match v {
        Value::Integer(i) => out.push(Leaf {
            path: path.clone(),
            integer: true,
            value: *i as f64,
        }),
        Value::Float(f) => out.push(Leaf {
            path: path.clone(),
            integer: false,
            value: *f,
        }),
        Value::Table(t) => {
            for (k, v) in t {
                path.push(Step::Key(k.clone()));
                leaves(v, path, out);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                path.push(if v.is_table() {
                    Step::Table(i)
                } else {
                    Step::Element(i)
                });
                leaves(v, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

/// The value at `path` of `doc`, to be replaced.
fn at<'a>(doc: &'a mut Value, path: &[Step]) -> &'a mut Value {
    path.iter().fold(doc, |v, s| match s {
        Step::Key(k) => &mut v[k.as_str()],
        Step::Table(i) | Step::Element(i) => &mut v[*i],
    })
}

/// The bad value `bad` for a leaf: a float NaN or infinity, or 0 and a negative number of the
/// leaf's type (minus its magnitude, -1 for a 0).
fn bad_value(leaf: &Leaf, bad: &str) -> Value {
    let negative = if leaf.value == 0.0 {
        -1.0
    } else {
        -leaf.value.abs()
    };
    match (bad, leaf.integer) {
        ("nan", _) => Value::Float(f64::NAN),
        ("inf", _) => Value::Float(f64::INFINITY),
        ("-inf", _) => Value::Float(f64::NEG_INFINITY),
        ("zero", true) => Value::Integer(0),
        ("zero", false) => Value::Float(0.0),
        (_, true) => Value::Integer(negative as i64),
        (_, false) => Value::Float(negative),
    }
}

/// What `check` did with one bad value.
struct Probe {
    case: String,
    key: String,
    schema_key: String,
    bad: &'static str,
    /// Ok(()) accepted; Err((exit status, message)); a panic as exit status 101.
    result: Result<(), (u8, String)>,
}

/// The numeric keys of the shipped cases, each with the first case (by file name) that has it:
/// its schema key, the case's name and text, the leaf.
fn numeric_keys() -> Vec<(String, String, Value, Leaf)> {
    let mut files: Vec<_> = std::fs::read_dir(root().join("cases"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut keys: BTreeMap<String, (String, Value, Leaf)> = BTreeMap::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        // the case as the schema reads it, its defaults filled in (`case.resolved.toml`): the
        // keys a case leaves out ([numerics], [coupling], [output]) are covered too
        let case =
            coordinator::case::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let doc = Value::try_from(&case).expect("a case serialises");
        let mut found = Vec::new();
        leaves(&doc, &mut Vec::new(), &mut found);
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        for leaf in found {
            keys.entry(leaf.schema_key())
                .or_insert_with(|| (name.clone(), doc.clone(), leaf));
        }
    }
    keys.into_iter()
        .map(|(k, (name, doc, leaf))| (k, name, doc, leaf))
        .collect()
}

/// Every numeric key of the shipped cases, with NaN, inf, -inf, 0 and a negative value: refused
/// by `check` with exit status 2 and one line naming the key (as `table.key`, arrays of tables
/// numbered), or accepted only where [`MAY_ACCEPT`] says the value is legitimate; never a
/// panic. The allow-list names only keys that exist (it does not go stale).
#[test]
fn every_numeric_key_refuses_nan_inf_zero_and_negative_values_naming_the_key() {
    let keys = numeric_keys();
    assert!(keys.len() > 30, "only {} numeric keys found", keys.len());
    let tmp = TempDir::new("bad-values", "all");
    let mut jobs = Vec::new();
    for (schema_key, case, doc, leaf) in &keys {
        for bad in BAD {
            let mut d = doc.clone();
            *at(&mut d, &leaf.path) = bad_value(leaf, bad);
            let text = toml::to_string(&d).expect("a case serialises");
            let file = tmp.write(&format!("{}.toml", jobs.len()), &text);
            jobs.push((file, case.clone(), leaf.key(), schema_key.clone(), bad));
        }
    }
    let started = std::time::Instant::now();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let probes: Vec<Probe> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some((file, case, key, schema_key, bad)) = jobs.get(i) else {
                            return done;
                        };
                        let result = match std::panic::catch_unwind(|| {
                            coordinator::io::check::check(file)
                        }) {
                            Ok(Ok(_)) => Ok(()),
                            Ok(Err(e)) => Err((e.exit_code(), e.to_string())),
                            Err(_) => Err((101, "panicked".to_string())),
                        };
                        done.push(Probe {
                            case: case.clone(),
                            key: key.clone(),
                            schema_key: schema_key.clone(),
                            bad,
                            result,
                        });
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    let mut wrong = Vec::new();
    let (mut refused, mut accepted) = (0, 0);
    for p in &probes {
        let allowed = MAY_ACCEPT
            .iter()
            .any(|(k, values, _)| *k == p.schema_key && values.contains(&p.bad));
        match &p.result {
            Ok(()) if allowed => accepted += 1,
            Ok(()) => wrong.push(format!("{} {} = {}: accepted", p.case, p.key, p.bad)),
            Err((2, message)) if !message.contains('\n') && message.contains(&p.key) => {
                refused += 1
            }
            Err((code, message)) => wrong.push(format!(
                "{} {} = {}: exit {code}: {message}",
                p.case, p.key, p.bad
            )),
        }
    }
    println!(
        "{} keys x {} values = {} checks in {:.2} s: {refused} refused naming the key, {accepted} accepted as legitimate",
        keys.len(),
        BAD.len(),
        probes.len(),
        started.elapsed().as_secs_f64()
    );
    assert!(
        wrong.is_empty(),
        "{} of {} wrong:\n{}",
        wrong.len(),
        probes.len(),
        wrong.join("\n")
    );
    let stale: Vec<&str> = MAY_ACCEPT
        .iter()
        .map(|(k, _, _)| *k)
        .filter(|k| !keys.iter().any(|(s, ..)| s == k))
        .collect();
    assert!(stale.is_empty(), "allow-list keys in no case: {stale:?}");
}
