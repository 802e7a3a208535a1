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

/// Binary `bin` of workspace package `package`, next to `bubblefsi`: built once per test
/// process (in `bubblefsi`'s profile), so that a run of one test file never uses a stale one.
pub fn built(package: &str, bin: &str) -> PathBuf {
    static BUILT: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_bubblefsi")).with_file_name(bin);
    let mut done = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if !done.iter().any(|b| b == bin) {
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
        done.push(bin.to_string());
    }
    assert!(exe.exists(), "{} not built", exe.display());
    exe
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
