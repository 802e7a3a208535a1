//! Cross-crate validation tests (in `tests/tests/`), with a few shared helpers.

use std::path::PathBuf;

/// Path of a file under the repository's `cases/` directory.
pub fn case_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("cases")
        .join(name)
}

/// Text of a case file.
pub fn case_text(name: &str) -> String {
    std::fs::read_to_string(case_path(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}
