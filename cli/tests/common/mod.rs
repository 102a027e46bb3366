//! What the CLI's integration tests share.

use std::path::Path;
use std::process::Command;

/// Runs `foa` with `args` in `dir`: (exit status, standard output, standard error).
pub fn foa(args: &[&str], dir: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_foa"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run foa");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
