//! Helpers shared by the CLI test binaries.

use assert_cmd::Command;

/// The `nik` binary under test, logging warnings only.
pub fn nik() -> Command {
    let mut cmd = Command::cargo_bin("nik").unwrap();
    cmd.env("NIK_LOG", "warn");
    cmd
}
