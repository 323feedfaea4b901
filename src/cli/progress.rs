//! The one way a long command shows progress: a bar on stderr, drawn only for a person watching.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar of `len` steps in the `template` style (indicatif's), or a hidden one in CI. indicatif
/// draws to stderr only when it is a terminal, so redirected output never gets bar lines; some CI
/// runners give their jobs a pseudo-terminal, so `CI` set to anything but `false` hides it too.
pub fn bar(len: u64, template: &str) -> ProgressBar {
    let ci = std::env::var_os("CI").is_some_and(|v| !v.is_empty() && v != "false");
    let target = if ci {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    ProgressBar::with_draw_target(Some(len), target).with_style(
        ProgressStyle::with_template(template)
            .expect("the templates are constants")
            .progress_chars("=> "),
    )
}

/// The style of a bar over counted runs: what runs, how far, how long.
pub const RUNS: &str = "{prefix} [{bar:30}] {pos}/{len} {elapsed} eta {eta} {wide_msg}";
