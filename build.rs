//! Two build steps:
//! - records the git commit twincar is built from (`TWINCAR_GIT_COMMIT`, shown in every report),
//!   or "unknown" when the source is not a git checkout or git is missing: a build never fails for
//!   want of git;
//! - compiles the one piece of C twincar needs: the FMI 2.0 logger callback is variadic (printf
//!   style), which stable Rust cannot define, so a C shim formats the message and hands it on.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    let text = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !text.is_empty()).then_some(text)
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    record_commit();
    println!("cargo:rerun-if-changed=src/fmi/logger.c");
    cc::Build::new()
        .file("src/fmi/logger.c")
        .compile("twincar_fmi_logger");
}

fn record_commit() {
    let commit = git(&["rev-parse", "--short=12", "HEAD"]);
    // Rebuilt when HEAD moves: HEAD itself, and the branch it points at.
    if commit.is_some() {
        for path in [
            Some("HEAD".to_string()),
            git(&["symbolic-ref", "-q", "HEAD"]),
        ]
        .into_iter()
        .flatten()
        {
            if let Some(file) = git(&["rev-parse", "--git-path", &path]) {
                if std::path::Path::new(&file).exists() {
                    println!("cargo:rerun-if-changed={file}");
                }
            }
        }
    }
    println!(
        "cargo:rustc-env=TWINCAR_GIT_COMMIT={}",
        commit.as_deref().unwrap_or("unknown")
    );
}
