//! The clean-up recipes of docs/PROTOCOL.md s. 6 ("Removing a crashed run's files without the
//! Rust helper") run as written: the document's shell block and its Python block (the PyPI
//! bindings), taken from the document itself, each remove every file a SIGKILLed structure left
//! in /dev/shm and in its root folder. (Issue 21, point 4: the document's examples run.)

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use protocol::ipc::leftovers;
use protocol::testing::unique_ipc_config;
use protocol::IpcConfig;

use crate::common::spawn_structure;
use crate::python_peer::python_available;

/// The first fenced block of `language` after the line that starts with `after` in
/// docs/PROTOCOL.md.
fn block(after: &str, language: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs/PROTOCOL.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    let start = doc
        .find(&format!("\n{after}"))
        .unwrap_or_else(|| panic!("docs/PROTOCOL.md has no line starting {after:?}"));
    let rest = &doc[start..];
    let open = rest
        .find(&format!("```{language}\n"))
        .unwrap_or_else(|| panic!("no {language} block after {after:?}"));
    let body = &rest[open + 4 + language.len()..];
    body[..body.find("```").expect("a closed block")].to_string()
}

/// A structure on its own domain and root folder, SIGKILLed once its files exist: what a
/// crashed run leaves.
fn crashed_run(tag: &str) -> (IpcConfig, PathBuf) {
    let mut cfg = unique_ipc_config(tag);
    let root = std::env::temp_dir().join(format!("bfsi-recipe-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&root).unwrap();
    cfg.root_path = Some(root.clone());
    let root_arg = format!("{}/", root.display());
    let mut child = spawn_structure(&cfg, &["--nodes", "4", "--root", &root_arg]);
    let started = Instant::now();
    while leftovers(&cfg).len() < 3 {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the structure created no files"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // its services are up once the files stop appearing
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !leftovers(&cfg).is_empty(),
        "a killed structure leaves files"
    );
    (cfg, root)
}

#[test]
fn the_documents_shell_recipe_removes_a_crashed_runs_files() {
    let recipe = block("Without any bindings (shell;", "sh");
    let (cfg, root) = crashed_run("shell-recipe");
    let before = leftovers(&cfg).len();
    let out = Command::new("sh")
        .args(["-c", &recipe])
        .env("PREFIX", &cfg.prefix)
        .env("ROOT", &root)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let left = leftovers(&cfg);
    assert!(
        left.is_empty(),
        "of {before} files the recipe left {left:#?}"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn the_documents_python_recipe_removes_a_crashed_runs_files() {
    if !python_available() {
        return;
    }
    let recipe = block("With the iceoryx2 bindings (PyPI", "python");
    let (cfg, root) = crashed_run("python-recipe");
    let before = leftovers(&cfg).len();
    // the recipe's `prefix` and `root`, as the document names them
    let program =
        format!("import sys\nprefix, root = sys.argv[1], sys.argv[2]\n{recipe}\nprint(alive)\n");
    let out = Command::new("python3")
        .args(["-c", &program, &cfg.prefix, &format!("{}/", root.display())])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "0",
        "no node alive"
    );
    let left = leftovers(&cfg);
    assert!(
        left.is_empty(),
        "of {before} files the recipe left {left:#?}"
    );
    let _ = std::fs::remove_dir_all(&root);
}
