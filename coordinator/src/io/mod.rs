//! Commands that touch the file system.

pub mod check;
pub mod figures;
pub mod in_process;
pub mod modes;
pub mod processes;
pub mod protocol_check;
pub mod run;
pub mod stability;
pub mod structure;
pub mod study;

use crate::case::Resolved;
use crate::CommandError;
use std::path::Path;

/// Reads and resolves a case file; every problem is an input error naming the file.
pub fn load_case(path: &Path) -> Result<Resolved, CommandError> {
    let text =
        fluid_bem::io::output::read_case(path).map_err(|e| CommandError::Input(e.to_string()))?;
    crate::case::resolve_str(&text)
        .map_err(|e| CommandError::Input(format!("{}: {e}", path.display())))
}

/// Writes `path` so that a reader never sees it half-written: into a temporary file beside it,
/// then renamed over it.
pub fn write_atomically(
    path: impl AsRef<Path>,
    bytes: impl AsRef<[u8]>,
) -> Result<(), std::io::Error> {
    let path = path.as_ref();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })
}
