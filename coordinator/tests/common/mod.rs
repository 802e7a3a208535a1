//! Helpers shared by the coordinator's integration tests (each test file uses some of them).
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;
use std::sync::Mutex;

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh directory for test `name` of group `group` in this test process.
pub fn temp(group: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bubblefsi-{group}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A fresh directory for test `name` of group `group` in this test process (as `temp`),
/// removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(group: &str, name: &str) -> Self {
        TempDir(temp(group, name))
    }

    pub fn path(&self) -> &std::path::Path {
        &self.0
    }

    /// Writes a file (a case, say) into the directory and returns its path.
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).expect("write into the temporary directory");
        p
    }
}

impl Drop for TempDir {
    /// Removes the directory, after checking that no output file in it holds a NaN or an
    /// infinity ([`non_finite_in_outputs`]; not while the test is already failing).
    fn drop(&mut self) {
        remove_outputs(&self.0);
    }
}

/// Whether `name` is a result file the commands write (`history.csv`, `contours.csv`,
/// `summary.json`, `.vtp`, `.pvd`, figures, tables, `case.resolved.toml`), not a case file a
/// test wrote. Not the inputs the coordinator writes for its processes (`fluid.toml`,
/// `structure-*.toml`): the fluid's input says "no cap" of `numerics.max_node_density` as
/// TOML's own `inf`, which it reads back exactly.
pub fn is_output_file(name: &str) -> bool {
    !name.starts_with('.')
        && ([".csv", ".json", ".vtp", ".pvd", ".svg", ".md"]
            .iter()
            .any(|e| name.ends_with(e))
            || name == "case.resolved.toml")
}

/// Every NaN or infinity in the output files under `dir` (recursively), as
/// `file:line:column: value`: a CSV or Markdown-table field, or a number of the other files
/// (outside the strings of JSON and TOML, so that an error message that names a NaN is not
/// one), that reads as a non-finite f64 (`NaN`, `inf`, `-inf`, `1e999`).
pub fn non_finite_in_outputs(dir: &std::path::Path) -> Vec<String> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return found;
    };
    for e in entries.flatten() {
        let path = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            found.extend(non_finite_in_outputs(&path));
        } else if is_output_file(&name) {
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            for (line, column, value) in non_finite_in_text(&name, &text) {
                found.push(format!("{}:{line}:{column}: {value}", path.display()));
            }
        }
    }
    found
}

/// (line, column, value) of each non-finite number of the text of file `name` (see
/// [`non_finite_in_outputs`]); lines and columns from 1, columns in characters.
pub fn non_finite_in_text(name: &str, text: &str) -> Vec<(usize, usize, String)> {
    let non_finite = |s: &str| s.parse::<f64>().is_ok_and(|v| !v.is_finite());
    let mut found = Vec::new();
    let fields = name.ends_with(".csv") || name.ends_with(".md");
    let strings = name.ends_with(".json") || name.ends_with(".toml");
    for (l, line) in text.lines().enumerate() {
        let chars: Vec<char> = line.chars().collect();
        let mut token = String::new();
        let mut start = 0;
        let mut in_string = None::<char>;
        for (c, &ch) in chars.iter().chain(std::iter::once(&'\n')).enumerate() {
            let separator = if fields {
                ch == ',' || ch == '|' || ch == '\n'
            } else {
                if strings {
                    match in_string {
                        Some(q) if ch == q && (c == 0 || chars[c - 1] != '\\') => {
                            in_string = None;
                            token.clear();
                            start = c + 1;
                            continue;
                        }
                        Some(_) => continue,
                        None if ch == '"' || ch == '\'' => {
                            in_string = Some(ch);
                            token.clear();
                            continue;
                        }
                        None => {}
                    }
                }
                // '_' joins a key's words: `generalized_alpha_rho_inf` is one token, not `inf`
                !(ch.is_ascii_alphanumeric() || matches!(ch, '.' | '+' | '-' | '_'))
            };
            if separator {
                let t = token.trim();
                if non_finite(t) {
                    let lead = token.len() - token.trim_start().len();
                    found.push((l + 1, start + lead + 1, t.to_string()));
                }
                token.clear();
                start = c + 1;
            } else {
                token.push(ch);
            }
        }
    }
    found
}

/// Panics naming every NaN or infinity in the output files under `dir`.
pub fn assert_outputs_finite(dir: &std::path::Path) {
    let found = non_finite_in_outputs(dir);
    assert!(
        found.is_empty(),
        "NaN or inf in the outputs:\n{}",
        found.join("\n")
    );
}

/// Removes a test's directory of run outputs, after [`assert_outputs_finite`] (unless the test
/// is already failing).
pub fn remove_outputs(dir: &std::path::Path) {
    let found = non_finite_in_outputs(dir);
    let _ = std::fs::remove_dir_all(dir);
    if !std::thread::panicking() {
        assert!(
            found.is_empty(),
            "NaN or inf in the outputs:\n{}",
            found.join("\n")
        );
    }
}

/// The newest modification time of the files under `dir` (recursively).
fn newest_under(dir: &std::path::Path) -> Option<std::time::SystemTime> {
    let mut newest = None;
    for entry in std::fs::read_dir(dir).ok()?.flatten() {
        let path = entry.path();
        let t = if path.is_dir() {
            newest_under(&path)
        } else {
            entry.metadata().ok().and_then(|m| m.modified().ok())
        };
        newest = newest.max(t);
    }
    newest
}

/// Binary `bin` of workspace package `package`, next to `bubblefsi`. `cargo test --workspace`
/// has built it with the tests (in their profile); it is rebuilt (`cargo build -p package`) only
/// when it is missing or older than a source of the crates it is built from, so that a run of
/// one test file never uses a stale one. Checked once per test process.
pub fn built(package: &str, bin: &str) -> PathBuf {
    static BUILT: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_bubblefsi")).with_file_name(bin);
    let mut done = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if !done.iter().any(|b| b == bin) {
        let built_at = std::fs::metadata(&exe).and_then(|m| m.modified()).ok();
        // the crates the binary is built from
        let crates: &[&str] = match package {
            "protocol" => &["protocol"],
            other => &["protocol", other],
        };
        let sources = crates
            .iter()
            .filter_map(|c| newest_under(&root().join(c).join("src")))
            .chain(
                std::fs::metadata(root().join("Cargo.lock"))
                    .and_then(|m| m.modified())
                    .ok(),
            )
            .max();
        let fresh = matches!((built_at, sources), (Some(b), Some(s)) if b >= s);
        if !fresh {
            let release = exe.parent().is_some_and(|d| d.ends_with("release"));
            let mut args = vec!["build", "-p", package, "--bin", bin];
            if release {
                args.push("--release");
            }
            let status = Command::new(env!("CARGO"))
                .args(&args)
                .current_dir(root())
                .status()
                .unwrap();
            assert!(status.success(), "cargo build -p {package} --bin {bin}");
        }
        done.push(bin.to_string());
    }
    assert!(exe.exists(), "{} not built", exe.display());
    exe
}

/// `bubblefsi` as a command, with the `fluid-bem` binary it starts built first.
pub fn bubblefsi_command() -> Command {
    built("fluid-bem", "fluid-bem");
    Command::new(env!("CARGO_BIN_EXE_bubblefsi"))
}

/// The `/dev/shm` entries of one run: those whose name starts with `prefix`
/// ("bfsi<coordinator pid>x", a run's iceoryx2 prefix).
pub fn shm_entries_of(prefix: &str) -> Vec<String> {
    shm_entries()
        .into_iter()
        .filter(|n| n.starts_with(prefix))
        .collect()
}

/// The iceoryx2 entries of bubblefsi runs in /dev/shm (their prefixes start with "bfsi").
pub fn shm_entries() -> Vec<String> {
    std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with("bfsi"))
                .collect()
        })
        .unwrap_or_default()
}

/// Runs `bubblefsi ARGS` in the workspace root and returns its output, asserting that it
/// exited 0 (stderr in the message). Paths go as text (`path_str`).
pub fn bubblefsi_ok(args: &[&str]) -> std::process::Output {
    let out = bubblefsi(args);
    assert!(
        out.status.success(),
        "bubblefsi {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs `bubblefsi ARGS` in the workspace root and returns its output, whatever its status.
pub fn bubblefsi(args: &[&str]) -> std::process::Output {
    bubblefsi_in(&root(), args)
}

/// Runs `bubblefsi ARGS` in `cwd` (without the caller's log and backtrace settings) and
/// returns its output, whatever its status.
pub fn bubblefsi_in<S: AsRef<std::ffi::OsStr>>(
    cwd: &std::path::Path,
    args: &[S],
) -> std::process::Output {
    bubblefsi_command()
        .args(args)
        .current_dir(cwd)
        .env_remove("BUBBLEFSI_LOG")
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("the binary starts")
}

/// A CSV file the commands write: its header and rows of text (a row has at most as many
/// fields as the header; the last field keeps any commas, as in the stability table's
/// messages).
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn read(path: &std::path::Path) -> Table {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .unwrap_or_else(|| panic!("{} is empty", path.display()))
            .split(',')
            .map(String::from)
            .collect();
        let rows = lines
            .map(|l| l.splitn(header.len(), ',').map(String::from).collect())
            .collect();
        Table { header, rows }
    }

    /// Index of column `name`.
    pub fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    /// Row `row`'s field in column `name`.
    pub fn text(&self, row: usize, name: &str) -> &str {
        &self.rows[row][self.col(name)]
    }

    /// Row `row`'s field in column `name` as a finite number.
    pub fn num(&self, row: usize, name: &str) -> f64 {
        let field = self.text(row, name);
        let v: f64 = field
            .parse()
            .unwrap_or_else(|_| panic!("row {row}, {name}: {field:?}"));
        assert!(v.is_finite(), "row {row}, {name} = {v}");
        v
    }
}

/// A path as an argument (the tests' temporary paths are UTF-8).
pub fn path_str(p: &std::path::Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}
