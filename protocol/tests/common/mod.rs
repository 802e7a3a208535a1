//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use protocol::ipc::leftovers;
use protocol::IpcConfig;

/// Spawns the test structure peer on `cfg`'s domain and services.
pub fn spawn_structure(cfg: &IpcConfig, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_protocol-test-structure"))
        .args(["--prefix", &cfg.prefix, "--service", &cfg.service_base])
        .args(["--slice-ms", &cfg.slice.as_millis().to_string()])
        .args(["--idle-timeout-s", "60"])
        .args(extra)
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn protocol-test-structure")
}

/// Waits for `child` (at most 10 s) and returns its exit code and stderr.
pub fn wait_child(mut child: Child) -> (Option<i32>, String) {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                use std::io::Read;
                e.read_to_string(&mut err).unwrap();
            }
            return (status.code(), err);
        }
        if start.elapsed() > Duration::from_secs(10) {
            child.kill().unwrap();
            panic!("the structure peer did not exit within 10 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Asserts that nothing of the run is left in /dev/shm or the iceoryx2 root folder (waiting
/// up to 2 s for a peer that is still exiting).
pub fn assert_clean(cfg: &IpcConfig) {
    let start = Instant::now();
    loop {
        let left = leftovers(cfg);
        if left.is_empty() {
            return;
        }
        if start.elapsed() > Duration::from_secs(2) {
            panic!("the run left {} files: {left:#?}", left.len());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Bitwise equality of two f64 slices, with the first difference on failure.
pub fn assert_bitwise(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: lengths differ");
    if let Some(i) = (0..got.len()).find(|&i| got[i].to_bits() != want[i].to_bits()) {
        panic!(
            "{what}: value {i} differs: {:#018x} != {:#018x}",
            got[i].to_bits(),
            want[i].to_bits()
        );
    }
}
