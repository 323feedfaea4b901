//! A build that is somebody else's program: users verify their own model (MATLAB, Python, an
//! in-house code) against twincar's builds. The contract is in `docs/external.md`:
//!
//! twincar makes a fresh folder holding `vehicle.toml` (the vehicle in the file format, every
//! corner written out) and `inputs.csv` (`time`, `height_fl` … `height_rr`, `rate_fl` …
//! `rate_rr`), runs the command there with `TWINCAR_VEHICLE`, `TWINCAR_INPUTS` and `TWINCAR_OUT`
//! set to those files and to `traces.csv`, and reads `traces.csv` back: a header `time` plus the
//! standard channels, one row per input instant.
//!
//! The command is somebody else's code, so it is contained: it runs only with the user's consent
//! ([`consent`]), sees a cleared environment but for an allow-list, runs in its own process group
//! that is killed as a whole when it finishes, times out or twincar is interrupted, and its
//! standard error and `traces.csv` are read with bounded memory.
//!
//! twincar's own worker (`twincar fmu worker`, the FMU build) runs under the same containment;
//! only its hand-over differs: raw binary columns instead of CSV, the traces streamed on its
//! standard output while it runs (`External::worker`).

use super::registry::{self, BuildSettings, Entry, Overrides, Table};
use super::{BuildError, Engine};
use crate::channels::{self, Traces, N_CHANNELS};
use crate::road::WheelInputs;
use crate::vehicle::{Corner, Vehicle};
use serde::Deserialize;
use std::io::{BufWriter, Read, Write};
use std::os::fd::AsRawFd;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Settings of an external build: a `[external.NAME]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalSettings {
    /// Program and arguments. A program path with a `/` in it that is relative resolves against
    /// the scenario file's folder; a bare name is looked up on `PATH`; arguments pass unchanged.
    pub command: Vec<String>,
    /// Seconds before the command's process group is killed and the build fails; default
    /// `default_timeout` of the run's samples.
    pub timeout: Option<f64>,
    /// Environment variables the command inherits beyond `INHERITED_ENV` and `TWINCAR_*`.
    #[serde(default)]
    pub env: Vec<String>,
    /// The build's own integration step, s: it enters the tolerances as the multibody substep
    /// does (`harness::h_sub`). None for a build that declares no step.
    pub step: Option<f64>,
    /// Where to keep the work folder instead of deleting it (`--keep-work`); no scenario key.
    #[serde(skip)]
    pub keep_work: Option<PathBuf>,
}

/// The variables an external command inherits from twincar (beyond `TWINCAR_*` and the
/// scenario's own `env` list): what a program needs to find its interpreter, its home and its
/// locale, and nothing else — no credentials or tokens of the shell twincar runs in.
pub(crate) const INHERITED_ENV: [&str; 4] = ["PATH", "HOME", "LANG", "TMPDIR"];

/// Longest timeout a scenario may set, s: a day. Also keeps `Duration::from_secs_f64` in range.
pub(crate) const MAX_TIMEOUT: f64 = 86_400.0;

/// Default timeout: a minute plus 10 ms per input sample. The shipped Python build takes 0.6 ms a
/// sample on an idle core (3001 samples in 1.9 s), so this leaves it 15× for load and slower
/// machines; 120 s flat was too short for a 20 s ISO-road run on a busy machine.
pub(crate) fn default_timeout(samples: usize) -> f64 {
    60.0 + 0.01 * samples as f64
}

/// Bytes of standard error kept (in memory and in the work folder's `stderr.txt`): the end, where
/// the error is. A program that writes gigabytes costs no more.
pub(crate) const STDERR_KEPT: usize = 64 * 1024;

/// How long a pipe's reader is waited for once the command has exited and its group is killed:
/// a process outside the group may still hold the pipe open, and is not waited for longer.
const ESCAPED_WAIT: Duration = Duration::from_secs(2);

/// Characters of standard error quoted in the build's error (the last lines, up to this many).
const STDERR_QUOTED: usize = 600;

/// Bytes `traces.csv` may hold per input instant: 19 channels of 25 characters are 480 bytes, so
/// this leaves room for extra columns while refusing a file no honest build writes.
const TRACES_BYTES_PER_ROW: u64 = 4096;

impl ExternalSettings {
    /// Checks the settings before any build starts: the key at fault and the rule broken.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        match self.command.first() {
            None => return Err(("command", "must name a program, got []".into())),
            Some(p) if p.is_empty() => {
                return Err(("command", "the program (first element) is empty".into()))
            }
            Some(_) => {}
        }
        if let Some(t) = self.timeout {
            if !(t.is_finite() && t > 0.0 && t <= MAX_TIMEOUT) {
                return Err((
                    "timeout",
                    format!("must be positive and at most {MAX_TIMEOUT} s, got {t}"),
                ));
            }
        }
        if let Some(h) = self.step {
            if !(h.is_finite() && h > 0.0) {
                return Err(("step", format!("must be positive and finite, got {h}")));
            }
        }
        if let Some(v) = self
            .env
            .iter()
            .find(|v| v.is_empty() || v.contains(['=', '\0']))
        {
            return Err((
                "env",
                format!("`{v}` is not a variable name (empty, or holds `=`)"),
            ));
        }
        Ok(())
    }

    /// The timeout of a run over `samples` input instants, s.
    pub(crate) fn timeout_for(&self, samples: usize) -> f64 {
        self.timeout.unwrap_or_else(|| default_timeout(samples))
    }
}

/// The kind's registration: each `[external.NAME]` table of a scenario is the build `NAME`.
pub(crate) const ENTRY: Entry = Entry {
    name: "external",
    table: Table::Named,
    settings: registry::read::<ExternalSettings>,
    linear: false,
};

impl BuildSettings for ExternalSettings {
    fn check(&self) -> Result<(), (&'static str, String)> {
        ExternalSettings::check(self)
    }

    fn engine(&self, name: &str, dir: &Path, _: &Overrides) -> Result<Box<dyn Engine>, BuildError> {
        Ok(Box::new(External::new(name, self.clone(), dir)))
    }

    fn step(&self, _: &Overrides) -> f64 {
        self.step.unwrap_or(0.0)
    }

    fn foreign_code(&self) -> Option<Vec<String>> {
        Some(self.command.clone())
    }

    /// Nothing is measured of a command twincar cannot see into: its declared step gets the
    /// first-order bound of an implicit integrator, no step the allowance for an unmeasured error.
    fn numerical_error(&self, _: &Overrides, _: &crate::vehicle::Vehicle) -> f64 {
        self.step.map_or(
            crate::compare::UNMEASURED_ERROR,
            crate::compare::first_order_error,
        )
    }

    fn json(&self) -> serde_json::Value {
        serde_json::json!({"command": self.command, "timeout_s": self.timeout, "env": self.env, "step_s": self.step})
    }

    fn clone_box(&self) -> Box<dyn BuildSettings> {
        Box::new(self.clone())
    }
}

// ---------------------------------------------------------------------------------------------
// Consent

/// One external command a scenario asks twincar to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The scenario file that names the command.
    pub file: PathBuf,
    /// The build's name (`NAME` of its `[external.NAME]` table).
    pub build: String,
    /// Program and arguments, as the scenario gives them.
    pub command: Vec<String>,
}

impl std::fmt::Display for Request {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` (build `{}` of {})",
            self.command.join(" "),
            self.build,
            self.file.display()
        )
    }
}

/// External commands of scenarios the user did not name, refused without `--allow-external`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "refusing to run the external commands of scenarios not named on the command line:\n{}\n\
     nothing was run; pass --allow-external to run them",
    .0.iter().map(|r| format!("  {r}")).collect::<Vec<_>>().join("\n")
)]
pub struct Refused(pub Vec<Request>);

/// The rule for running external commands and FMUs (any build with foreign code): a scenario named on the command line (`named`) may
/// run its own; one found by searching a folder only with `allow` (`--allow-external`), because
/// any `*.toml` with a `builds` key in a checked-out tree would otherwise run whatever it names.
/// Returns every command that will run, for the terminal, or every one refused.
pub fn consent<'a>(
    scenarios: impl IntoIterator<Item = (&'a crate::scenario::Scenario, bool)>,
    allow: bool,
) -> Result<Vec<Request>, Refused> {
    let mut granted = Vec::new();
    let mut refused = Vec::new();
    for (s, named) in scenarios {
        for build in &s.builds {
            if let Some(command) = s.catalogue.foreign_code(build) {
                let r = Request {
                    file: s.file.clone(),
                    build: build.clone(),
                    command,
                };
                if named || allow {
                    granted.push(r);
                } else {
                    refused.push(r);
                }
            }
        }
    }
    if refused.is_empty() {
        Ok(granted)
    } else {
        Err(Refused(refused))
    }
}

// ---------------------------------------------------------------------------------------------
// Live process groups

/// Process groups of external commands now running: a signal handler reads them, so fixed slots
/// of atomics rather than a lock. More slots than builds run at once (one per thread).
static LIVE_GROUPS: [AtomicI32; 256] = [const { AtomicI32::new(0) }; 256];

/// Kills every live external process group. Async-signal-safe (atomics and `killpg` only), so an
/// interrupt handler may call it.
pub(crate) fn kill_all_children() {
    for slot in &LIVE_GROUPS {
        let pgid = slot.load(Ordering::SeqCst);
        if pgid > 0 {
            // SAFETY: killpg has no memory effects; a group already gone gives ESRCH.
            unsafe { libc::killpg(pgid, libc::SIGKILL) };
        }
    }
}

/// A running command's process group, registered while alive and killed as a whole on drop, so
/// grandchildren (a background writer, a shell's children) die with the build on every path.
struct Group {
    pgid: i32,
    slot: Option<&'static AtomicI32>,
}

impl Group {
    fn register(pgid: i32) -> Group {
        let slot = LIVE_GROUPS.iter().find(|s| {
            s.compare_exchange(0, pgid, Ordering::SeqCst, Ordering::SeqCst)
                .is_ok()
        });
        Group { pgid, slot }
    }
}

impl Drop for Group {
    fn drop(&mut self) {
        // SAFETY: as in kill_all_children; the leader is not yet reaped (see wait_exited), so
        // the group id cannot have been reused.
        unsafe { libc::killpg(self.pgid, libc::SIGKILL) };
        if let Some(slot) = self.slot {
            slot.store(0, Ordering::SeqCst);
        }
    }
}

/// The handlers SIGINT and SIGTERM had before ours (address and flags), called after the
/// children are killed. Atomics: a signal handler reads them.
static PREVIOUS_HANDLER: [AtomicUsize; 2] = [const { AtomicUsize::new(0) }; 2];
static PREVIOUS_FLAGS: [AtomicI32; 2] = [const { AtomicI32::new(0) }; 2];
const SIGNALS: [libc::c_int; 2] = [libc::SIGINT, libc::SIGTERM];

/// Set by the first interrupt: no external command starts after it.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);
/// Spawns under way, and a signal that came during one. A child forked but not yet registered
/// would escape the handler, so while one is under way the handler leaves passing the signal on
/// to the last spawning thread, once every child is registered (and killed).
static SPAWNING: AtomicUsize = AtomicUsize::new(0);
static DEFERRED: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_interrupt(sig: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
    kill_all_children();
    if SPAWNING.load(Ordering::SeqCst) > 0 {
        DEFERRED.store(sig, Ordering::SeqCst);
    } else {
        pass_on(sig);
    }
}

/// Hands the signal to the handler that was there before ours, or, without one, restores the
/// default action and raises it again, so twincar ends as interrupted.
fn pass_on(sig: libc::c_int) {
    let i = if sig == SIGNALS[0] { 0 } else { 1 };
    let handler = PREVIOUS_HANDLER[i].load(Ordering::SeqCst);
    let flags = PREVIOUS_FLAGS[i].load(Ordering::SeqCst);
    // SAFETY: `handler` is what sigaction reported for this signal before ours; it is called the
    // way it was installed (with or without SA_SIGINFO).
    unsafe {
        if handler == libc::SIG_DFL {
            libc::signal(sig, libc::SIG_DFL);
            libc::raise(sig);
        } else if flags & libc::SA_SIGINFO != 0 {
            let f: extern "C" fn(libc::c_int, *mut libc::siginfo_t, *mut libc::c_void) =
                std::mem::transmute(handler);
            f(sig, std::ptr::null_mut(), std::ptr::null_mut());
        } else {
            let f: extern "C" fn(libc::c_int) = std::mem::transmute(handler);
            f(sig);
        }
    }
}

/// Starts the command and registers its group with no gap an interrupt could fall into.
fn spawn_registered(command: &mut Command) -> std::io::Result<(std::process::Child, Group)> {
    SPAWNING.fetch_add(1, Ordering::SeqCst);
    let result = if INTERRUPTED.load(Ordering::SeqCst) {
        Err(std::io::Error::other("twincar is being interrupted"))
    } else {
        command.spawn().map(|child| {
            let group = Group::register(child.id() as i32);
            (child, group)
        })
    };
    if SPAWNING.fetch_sub(1, Ordering::SeqCst) == 1 {
        let sig = DEFERRED.swap(0, Ordering::SeqCst);
        if sig != 0 {
            kill_all_children();
            pass_on(sig);
        }
    }
    result
}

/// On SIGINT or SIGTERM kill the live external groups first: they are in groups of their own, so
/// a Ctrl-C on the terminal does not reach them. Installed once, on the first external run;
/// whatever handler was there before still runs after, and an ignored signal stays ignored.
fn install_interrupt_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for (i, &sig) in SIGNALS.iter().enumerate() {
            // SAFETY: a zeroed sigaction with our handler and an empty mask is valid.
            unsafe {
                let mut action: libc::sigaction = std::mem::zeroed();
                action.sa_sigaction = on_interrupt as extern "C" fn(libc::c_int) as usize;
                libc::sigemptyset(&mut action.sa_mask);
                let mut old: libc::sigaction = std::mem::zeroed();
                libc::sigaction(sig, std::ptr::null(), &mut old);
                if old.sa_sigaction == libc::SIG_IGN {
                    continue;
                }
                PREVIOUS_HANDLER[i].store(old.sa_sigaction, Ordering::SeqCst);
                PREVIOUS_FLAGS[i].store(old.sa_flags, Ordering::SeqCst);
                libc::sigaction(sig, &action, std::ptr::null_mut());
            }
        }
    });
}

/// Whether `pid` has exited, without reaping it: its zombie keeps the group id from reuse until
/// the group is killed.
fn exited(pid: i32) -> std::io::Result<bool> {
    // SAFETY: waitid writes only into `info`.
    unsafe {
        let mut info: libc::siginfo_t = std::mem::zeroed();
        let flags = libc::WEXITED | libc::WNOHANG | libc::WNOWAIT;
        if libc::waitid(libc::P_PID, pid as libc::id_t, &mut info, flags) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(info.si_pid() != 0)
    }
}

// ---------------------------------------------------------------------------------------------
// Bounded standard error

/// The last [`STDERR_KEPT`] bytes a pipe carried, read on a thread of its own so the pipe never
/// fills while twincar waits.
struct StderrTail {
    kept: Arc<Mutex<Vec<u8>>>,
    done: std::sync::mpsc::Receiver<()>,
}

impl StderrTail {
    fn start(mut pipe: impl Read + Send + 'static) -> StderrTail {
        let kept = Arc::new(Mutex::new(Vec::new()));
        let (tx, done) = std::sync::mpsc::channel();
        let shared = Arc::clone(&kept);
        std::thread::spawn(move || {
            let mut chunk = vec![0u8; 64 * 1024];
            while let Ok(n) = pipe.read(&mut chunk) {
                if n == 0 {
                    break;
                }
                let mut buf = shared.lock().unwrap_or_else(|e| e.into_inner());
                buf.extend_from_slice(&chunk[..n]);
                // Trim at twice the size kept: amortised, so a flood costs O(bytes).
                if buf.len() > 2 * STDERR_KEPT {
                    let cut = buf.len() - STDERR_KEPT;
                    buf.drain(..cut);
                }
            }
            let _ = tx.send(());
        });
        StderrTail { kept, done }
    }

    /// Whether the pipe closed within `pause`: waits no longer, and returns at once when it
    /// closes. The first call after it closed says so; later calls return false at once.
    fn closed_within(&self, pause: Duration) -> bool {
        matches!(self.done.recv_timeout(pause), Ok(()))
    }

    /// What was kept, once the pipe closed (or after [`ESCAPED_WAIT`]).
    fn finish(self) -> Vec<u8> {
        let _ = self.done.recv_timeout(ESCAPED_WAIT);
        let buf = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        buf[buf.len().saturating_sub(STDERR_KEPT)..].to_vec()
    }
}

/// The last lines of standard error, at most [`STDERR_QUOTED`] characters, for an error message.
fn quote(stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr);
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let joined = lines[lines.len().saturating_sub(5)..].join(" | ");
    let n = joined.chars().count();
    if n <= STDERR_QUOTED {
        joined
    } else {
        let tail: String = joined.chars().skip(n - STDERR_QUOTED).collect();
        format!("…{tail}")
    }
}

/// A reader that fails once more than `limit` bytes have come through, naming the limit.
struct Capped<R> {
    inner: R,
    left: u64,
    limit: u64,
}

impl<R: Read> Read for Capped<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if n as u64 > self.left {
            return Err(std::io::Error::other(format!(
                "larger than the {} bytes the input instants justify ({TRACES_BYTES_PER_ROW} per row)",
                self.limit
            )));
        }
        self.left -= n as u64;
        Ok(n)
    }
}

// ---------------------------------------------------------------------------------------------
// The hand-over

/// How the inputs and the traces travel between twincar and the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Handover {
    /// The contract's CSV files (docs/external.md), which any program reads and writes.
    Csv,
    /// twincar's own worker (`twincar fmu worker`): raw little-endian f64 columns under a checked
    /// header ([`ColumnWriter`]). The CSV's number formatting and parsing on both sides were
    /// about a fifth of `check`'s time with the sedan's exported FMU at 30 001 samples (perf).
    Binary,
}

impl Handover {
    /// The inputs' and the traces' file names in the work folder: the worker's traces come on
    /// its standard output instead ([`TracesIn`]).
    fn files(self) -> (&'static str, Option<&'static str>) {
        match self {
            Handover::Csv => ("inputs.csv", Some("traces.csv")),
            Handover::Binary => ("inputs.bin", None),
        }
    }
}

/// The inputs' columns, in the files of both hand-overs: `time`, `height_fl` … `height_rr`,
/// `rate_fl` … `rate_rr`.
fn input_columns() -> Vec<String> {
    let mut names = vec!["time".to_string()];
    for prefix in ["height", "rate"] {
        names.extend(Corner::ALL.map(|c| format!("{prefix}_{}", c.suffix())));
    }
    names
}

/// The traces' columns in a binary hand-over: `time` and the channels, bare names.
fn trace_columns() -> Vec<String> {
    std::iter::once("time")
        .chain(channels::NAMES)
        .map(str::to_string)
        .collect()
}

/// Bytes buffered when a binary hand-over file is written or read: 300 s of traces at 1 ms are
/// 46 MB, 5 600 system calls through the default 8 KiB buffer and 44 through this one.
const HANDOVER_BUFFER: usize = 1 << 20;

/// The first bytes of a binary hand-over file: the format and its version.
const MAGIC: &[u8; 8] = b"twincar\x01";

/// Bytes of a binary hand-over file before its names: the magic, the row count (u64), the
/// names' length (u32).
const FIXED_HEADER: u64 = 20;

/// A binary hand-over file being written: the magic, the row count, the column names joined by
/// newlines with their length before them, then the values row by row, each a little-endian
/// f64. The row count comes first so that the reader can check it before reading a row; so the
/// writer is told it up front and [`ColumnWriter::finish`] refuses to end short of it or past it.
pub(crate) struct ColumnWriter<W: Write> {
    w: BufWriter<W>,
    rows: usize,
    written: usize,
    width: usize,
    bytes: Vec<u8>,
}

impl<W: Write> ColumnWriter<W> {
    /// Starts a file of `rows` rows of the columns `names`.
    fn new(out: W, names: &[String], rows: usize) -> std::io::Result<ColumnWriter<W>> {
        let mut w = BufWriter::with_capacity(HANDOVER_BUFFER, out);
        let joined = names.join("\n");
        let name_len = u32::try_from(joined.len()).map_err(std::io::Error::other)?;
        w.write_all(MAGIC)?;
        w.write_all(&(rows as u64).to_le_bytes())?;
        w.write_all(&name_len.to_le_bytes())?;
        w.write_all(joined.as_bytes())?;
        Ok(ColumnWriter {
            w,
            rows,
            written: 0,
            width: names.len(),
            bytes: Vec::with_capacity(names.len() * 8),
        })
    }

    /// Writes the next row: `values.len()` must be the number of columns.
    fn row(&mut self, values: impl IntoIterator<Item = f64>) -> std::io::Result<()> {
        self.bytes.clear();
        self.bytes
            .extend(values.into_iter().flat_map(f64::to_le_bytes));
        if self.bytes.len() != self.width * 8 || self.written == self.rows {
            return Err(std::io::Error::other(format!(
                "row {} of {} values, where the header announces {} rows of {}",
                self.written + 1,
                self.bytes.len() / 8,
                self.rows,
                self.width
            )));
        }
        self.written += 1;
        self.w.write_all(&self.bytes)
    }

    /// Ends the file, every row the header announces written.
    fn finish(mut self) -> std::io::Result<()> {
        if self.written != self.rows {
            return Err(std::io::Error::other(format!(
                "{} rows written, where the header announces {}",
                self.written, self.rows
            )));
        }
        self.w.flush()
    }
}

/// A binary hand-over file being read. [`Columns::open`] checks the header against the columns
/// expected and the file's length against the rows the header announces, so that a truncated or
/// overlong file, or one of other columns, is refused before a value is read.
struct Columns<R> {
    inner: R,
    rows: usize,
    width: usize,
}

impl<R: Read> Columns<R> {
    /// `inner` must be a header naming `names` and its rows; a file's length `len`, where it is
    /// known before reading (a pipe's is not: [`Self::read_all`] checks that it ends there).
    fn open(mut inner: R, len: Option<u64>, names: &[String]) -> Result<Columns<R>, String> {
        let mut fixed = [0u8; FIXED_HEADER as usize];
        inner.read_exact(&mut fixed).map_err(|_| match len {
            Some(len) => format!("{len} bytes is shorter than the header"),
            None => "ends within the header".into(),
        })?;
        if fixed[..8] != MAGIC[..] {
            return Err("not a twincar hand-over file (it does not begin as one)".into());
        }
        let rows = u64::from_le_bytes(fixed[8..16].try_into().expect("8 bytes"));
        let name_len = u32::from_le_bytes(fixed[16..20].try_into().expect("4 bytes")) as u64;
        let expected = names.join("\n");
        // Read at most what the expected names and a little more take: the length is the file's
        // word, not yet trusted.
        let mut got = Vec::new();
        (&mut inner)
            .take(name_len.min(expected.len() as u64 + 256))
            .read_to_end(&mut got)
            .map_err(|e| e.to_string())?;
        if got != expected.as_bytes() {
            return Err(format!(
                "its columns are `{}`, not `{}`",
                String::from_utf8_lossy(&got).replace('\n', ", "),
                expected.replace('\n', ", ")
            ));
        }
        let width = names.len() as u64 * 8;
        let need = rows
            .checked_mul(width)
            .and_then(|b| b.checked_add(FIXED_HEADER + name_len));
        match (need, len) {
            (None, _) => {
                return Err(format!(
                    "its header announces {rows} rows, more than it can hold"
                ))
            }
            (Some(_), None) => {}
            (Some(need), Some(len)) if need == len => {}
            (Some(need), Some(len)) if need > len => {
                return Err(format!(
                    "truncated: {len} bytes, where the {rows} rows its header announces take {need}"
                ))
            }
            (Some(need), Some(len)) => {
                return Err(format!(
                    "{} bytes past the last of the {rows} rows its header announces",
                    len - need
                ))
            }
        }
        Ok(Columns {
            inner,
            rows: usize::try_from(rows).map_err(|e| e.to_string())?,
            width: names.len(),
        })
    }

    /// Reads every row, into one vector per column: a block of rows at a time, each column
    /// extended from the block, because a row at a time into 19 vectors was the most part of
    /// reading 300 s of traces (65 ms of the parent's 250 ms with the exported FMU, timed).
    fn read_all(mut self) -> Result<Vec<Vec<f64>>, String> {
        let (width, row) = (self.width, 8 * self.width);
        let mut columns: Vec<Vec<f64>> =
            (0..width).map(|_| Vec::with_capacity(self.rows)).collect();
        let block_rows = (HANDOVER_BUFFER / row.max(1)).max(1);
        let mut block = vec![0u8; block_rows * row];
        let mut read = 0;
        while read < self.rows {
            let rows = block_rows.min(self.rows - read);
            let bytes = &mut block[..rows * row];
            self.inner
                .read_exact(bytes)
                .map_err(|e| format!("ends within rows {}–{}: {e}", read + 1, read + rows))?;
            for (j, column) in columns.iter_mut().enumerate() {
                column.extend(bytes.chunks_exact(row).map(|row| {
                    f64::from_le_bytes(row[8 * j..8 * j + 8].try_into().expect("8 bytes"))
                }));
            }
            read += rows;
        }
        let mut past = [0u8; 1];
        match self.inner.read(&mut past) {
            Ok(0) => Ok(columns),
            Ok(_) => Err(format!(
                "goes on past the last of the {} rows its header announces",
                self.rows
            )),
            Err(e) => Err(format!("after its last row: {e}")),
        }
    }
}

/// Opens the binary hand-over file `path` of columns `names`, its length what the reading is
/// bounded by.
fn open_columns(
    path: &Path,
    names: &[String],
) -> Result<Columns<std::io::BufReader<std::io::Take<std::fs::File>>>, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    let len = file
        .metadata()
        .map_err(|e| format!("cannot read: {e}"))?
        .len();
    // Taken to `len`: a file still growing (a leftover writer) is read no further. Buffered: a
    // read per row was a system call per row.
    Columns::open(
        std::io::BufReader::with_capacity(HANDOVER_BUFFER, file.take(len)),
        Some(len),
        names,
    )
}

/// The worker's side of the binary hand-over: the inputs twincar wrote to `path`.
pub(crate) fn read_binary_inputs(path: &Path) -> Result<WheelInputs, String> {
    let names = input_columns();
    let columns = open_columns(path, &names).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut columns = columns
        .read_all()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .into_iter();
    let time = columns.next().expect("the time column");
    let n = time.len();
    let height = std::array::from_fn(|_| columns.next().expect("a height column"));
    let rate = std::array::from_fn(|_| columns.next().expect("a rate column"));
    Ok(WheelInputs {
        dt: if n > 1 { time[1] - time[0] } else { 0.0 },
        speed: 0.0,
        height,
        rate,
    })
}

/// The worker's side of the binary hand-over: the traces written row by row to its standard
/// output as the FMU produces them ([`crate::fmi::run::Sink`]), one row for each of the inputs'
/// instants, while twincar reads them ([`TracesIn`]).
pub(crate) struct TracesOut<W: Write>(ColumnWriter<W>);

impl<W: Write> TracesOut<W> {
    /// Starts the traces on `out` for `rows` instants.
    pub(crate) fn new(out: W, rows: usize) -> std::io::Result<TracesOut<W>> {
        Ok(TracesOut(ColumnWriter::new(out, &trace_columns(), rows)?))
    }

    /// Ends the file, every instant's row written.
    pub(crate) fn finish(self) -> std::io::Result<()> {
        self.0.finish()
    }
}

impl<W: Write> crate::fmi::run::Sink for TracesOut<W> {
    fn push(&mut self, time: f64, sample: &channels::Sample) -> std::io::Result<()> {
        self.0
            .row(std::iter::once(time).chain(sample.iter().copied()))
    }
}

/// twincar's side of the binary hand-over: the worker's standard output read on a thread of its
/// own while the worker runs, so that reading 300 s of traces (46 MB) overlaps the FMU's run
/// instead of following it. Bounded: the header must announce one row per input instant before
/// a row is read, and the traces must end after the last.
struct TracesIn {
    columns: std::sync::mpsc::Receiver<Result<Vec<Vec<f64>>, String>>,
}

impl TracesIn {
    fn start(pipe: impl Read + Send + 'static, instants: usize) -> TracesIn {
        let (tx, columns) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let read = || {
                let pipe = std::io::BufReader::with_capacity(HANDOVER_BUFFER, pipe);
                let columns = Columns::open(pipe, None, &trace_columns())?;
                all_rows(columns.rows, instants)?;
                columns.read_all()
            };
            let _ = tx.send(read());
        });
        TracesIn { columns }
    }

    /// The columns read, once the worker has exited and its group is killed (or after
    /// [`ESCAPED_WAIT`]).
    fn finish(self) -> Result<Vec<Vec<f64>>, String> {
        self.columns
            .recv_timeout(ESCAPED_WAIT)
            .unwrap_or_else(|_| Err("the traces did not end when the worker did".into()))
    }
}

/// Every input instant has its row: `rows` rows of traces for `instants` input instants.
fn all_rows(rows: usize, instants: usize) -> Result<(), String> {
    if rows == instants {
        return Ok(());
    }
    Err(format!(
        "{rows} rows of traces for {instants} input instants"
    ))
}

// ---------------------------------------------------------------------------------------------
// The build

/// Why a row of traces is refused: its time, where the file is at fault, or a non-finite value,
/// where the build diverged.
enum RowError {
    Time(String),
    Diverged(BuildError),
}

impl RowError {
    /// The build's error, a time's placed by `place` (the row or line) in the file `bad` names.
    fn at(self, bad: &dyn Fn(String) -> BuildError, place: &str) -> BuildError {
        match self {
            RowError::Time(what) => bad(format!("{place}{what}")),
            RowError::Diverged(e) => e,
        }
    }
}

/// A build run by a user's command under the external contract (docs/external.md).
#[derive(Debug, Clone)]
pub struct External {
    name: String,
    settings: ExternalSettings,
    /// Folder against which a relative program path resolves (the scenario file's folder).
    base_dir: PathBuf,
    handover: Handover,
}

impl External {
    /// The build `name` running `settings`, with relative program paths resolved against `base_dir`.
    pub fn new(name: &str, settings: ExternalSettings, base_dir: &Path) -> External {
        External {
            name: name.to_string(),
            settings,
            base_dir: base_dir.to_path_buf(),
            handover: Handover::Csv,
        }
    }

    /// twincar's own worker `name` (`twincar fmu worker`) under the same containment, its inputs
    /// and traces handed over as binary columns: the worker's side is [`read_binary_inputs`] and
    /// [`TracesOut`].
    pub(crate) fn worker(name: &str, settings: ExternalSettings, base_dir: &Path) -> External {
        External {
            handover: Handover::Binary,
            ..External::new(name, settings, base_dir)
        }
    }

    fn fail(&self, message: impl Into<String>) -> BuildError {
        BuildError::Failed {
            build: self.name.clone(),
            message: message.into(),
        }
    }

    fn write_request(
        &self,
        dir: &Path,
        vehicle: &Vehicle,
        inputs: &WheelInputs,
    ) -> std::io::Result<()> {
        std::fs::write(dir.join("vehicle.toml"), vehicle.to_toml())?;
        let file = dir.join(self.handover.files().0);
        if self.handover == Handover::Binary {
            let file = std::fs::File::create(file)?;
            let mut w = ColumnWriter::new(file, &input_columns(), inputs.len())?;
            for k in 0..inputs.len() {
                let (h, r) = (inputs.heights_at(k), inputs.rates_at(k));
                w.row(std::iter::once(inputs.time(k)).chain(h).chain(r))?;
            }
            return w.finish();
        }
        let mut w = csv::Writer::from_path(file)?;
        w.write_record(input_columns())?;
        for k in 0..inputs.len() {
            let mut row = vec![channels::format_number(inputs.time(k))];
            row.extend(inputs.heights_at(k).map(channels::format_number));
            row.extend(inputs.rates_at(k).map(channels::format_number));
            w.write_record(&row)?;
        }
        w.flush()
    }

    /// The program to start: a relative path with a `/` resolves against the scenario's folder,
    /// made absolute (the command runs in its work folder); a bare name is left to `PATH`.
    fn program(&self) -> Result<PathBuf, BuildError> {
        let program = Path::new(&self.settings.command[0]);
        if program.is_absolute() || program.components().count() == 1 {
            return Ok(program.to_path_buf());
        }
        let base = std::fs::canonicalize(&self.base_dir).map_err(|e| {
            self.fail(format!(
                "cannot find the scenario's folder {}: {e}",
                self.base_dir.display()
            ))
        })?;
        Ok(base.join(program))
    }

    /// The command's whole environment: the allow-list as twincar has it, then the contract's.
    fn environment(&self, dir: &Path) -> Vec<(std::ffi::OsString, std::ffi::OsString)> {
        let mut env: Vec<_> = std::env::vars_os()
            .filter(|(k, _)| {
                let k = k.to_string_lossy();
                INHERITED_ENV.contains(&k.as_ref())
                    || k.starts_with("TWINCAR_")
                    || self.settings.env.iter().any(|e| *e == k)
            })
            .collect();
        let (inputs, traces) = self.handover.files();
        for (k, file) in [
            ("TWINCAR_VEHICLE", Some("vehicle.toml")),
            ("TWINCAR_INPUTS", Some(inputs)),
            ("TWINCAR_OUT", traces),
        ] {
            env.retain(|(name, _)| name != k);
            if let Some(file) = file {
                env.push((k.into(), dir.join(file).into_os_string()));
            }
        }
        env
    }

    /// Runs the command to its end in `dir` over `samples` input instants: for the worker, the
    /// traces it handed over on its standard output.
    fn run_command(&self, dir: &Path, samples: usize) -> Result<Option<TracesIn>, BuildError> {
        let shown = self.settings.command.join(" ");
        let mut command = Command::new(self.program()?);
        let binary = self.handover == Handover::Binary;
        command
            .args(&self.settings.command[1..])
            .current_dir(dir)
            .env_clear()
            .envs(self.environment(dir))
            .stdin(Stdio::null())
            .stdout(if binary {
                Stdio::piped()
            } else {
                Stdio::null()
            })
            .stderr(Stdio::piped())
            // A group of its own: killed as a whole, and out of reach of the terminal's Ctrl-C,
            // which the interrupt handler forwards instead.
            .process_group(0);
        install_interrupt_handler();
        let (mut child, group) = spawn_registered(&mut command)
            .map_err(|e| self.fail(format!("cannot start `{shown}`: {e}")))?;
        let pid = child.id() as i32;
        let tail = StderrTail::start(child.stderr.take().expect("stderr is piped"));
        let traces = child.stdout.take().map(|out| {
            // A pipe of 1 MiB (Linux's default limit for an unprivileged process) instead of
            // 64 KiB: the worker blocks, and the reader wakes, once a megabyte instead of once
            // 430 rows. A refusal leaves the default, which is only slower.
            // SAFETY: fcntl on a descriptor this process owns.
            unsafe { libc::fcntl(out.as_raw_fd(), libc::F_SETPIPE_SZ, HANDOVER_BUFFER as i32) };
            TracesIn::start(out, samples)
        });
        let timeout = self.settings.timeout_for(samples);
        let limit = Duration::from_secs_f64(timeout);
        let start = Instant::now();
        // Polled from 1 ms, doubling up to 10 ms, and woken as soon as standard error closes,
        // which it does when the command exits: a poll's last interval alone kept the FMU worker
        // of a 3 s record (done in 14-18 ms) waiting up to 10 ms more (strace). A command that
        // closes its standard error and runs on is polled.
        let mut pause = Duration::from_millis(1);
        let mut stderr_open = true;
        let timed_out = loop {
            match exited(pid) {
                Ok(true) => break false,
                Ok(false) if start.elapsed() > limit => break true,
                Ok(false) if stderr_open && tail.closed_within(pause) => {
                    stderr_open = false;
                    pause = Duration::from_millis(1);
                }
                Ok(false) => {
                    if !stderr_open {
                        std::thread::sleep(pause);
                    }
                    pause = (2 * pause).min(Duration::from_millis(10));
                }
                Err(e) => return Err(self.fail(format!("waiting for `{shown}`: {e}"))),
            }
        };
        drop(group);
        let status = child
            .wait()
            .map_err(|e| self.fail(format!("waiting for `{shown}`: {e}")))?;
        let stderr = tail.finish();
        std::fs::write(dir.join("stderr.txt"), &stderr)
            .map_err(|e| self.fail(format!("cannot write stderr.txt: {e}")))?;
        let quoted = match quote(&stderr) {
            q if q.is_empty() => String::new(),
            q => format!(": {q}"),
        };
        if timed_out {
            return Err(self.fail(format!(
                "`{shown}` did not finish within its timeout of {timeout} s and was killed{quoted}"
            )));
        }
        if !status.success() {
            return Err(self.fail(format!("`{shown}` exited with {status}{quoted}")));
        }
        Ok(traces)
    }

    /// The traces column of each channel: a header names the channel bare (`heave`) or with
    /// twincar's unit for it (`heave [m]`); another unit is refused rather than misread.
    fn columns(&self, header: &csv::StringRecord) -> Result<(usize, Vec<usize>), String> {
        let mut found: Vec<Option<usize>> = vec![None; N_CHANNELS + 1];
        for (j, h) in header.iter().enumerate() {
            let h = h.trim();
            let (name, unit) = match h.strip_suffix(']').and_then(|s| s.split_once(" [")) {
                Some((name, unit)) => (name.trim(), Some(unit)),
                None => (h, None),
            };
            let (k, expected) = match (name, channels::index_of(name)) {
                ("time", _) => (0, "s"),
                (_, Some(i)) => (i + 1, channels::unit_of(name).unwrap_or("")),
                _ => continue,
            };
            if let Some(unit) = unit.filter(|u| *u != expected) {
                return Err(format!(
                    "column `{h}`: twincar's unit for `{name}` is `{expected}`, not `{unit}`"
                ));
            }
            found[k].get_or_insert(j);
        }
        let column = |k: usize, name: &str| found[k].ok_or(format!("no column `{name}`"));
        let time = column(0, "time")?;
        let cols = channels::NAMES
            .iter()
            .enumerate()
            .map(|(i, n)| column(i + 1, n))
            .collect::<Result<_, _>>()?;
        Ok((time, cols))
    }

    fn read_traces(&self, path: &Path, inputs: &WheelInputs) -> Result<Traces, BuildError> {
        let bad = |what: String| self.fail(format!("{}: {what}", path.display()));
        let limit = (inputs.len() as u64 + 1) * TRACES_BYTES_PER_ROW;
        let file = std::fs::File::open(path).map_err(|e| bad(format!("cannot read: {e}")))?;
        let size = file.metadata().map(|m| m.len()).unwrap_or(0);
        if size > limit {
            return Err(bad(format!(
                "{size} bytes is larger than the {limit} bytes {} input instants justify \
                 ({TRACES_BYTES_PER_ROW} per row)",
                inputs.len()
            )));
        }
        // Capped as well: the file may still grow (a leftover writer) while it is read.
        let mut reader = csv::Reader::from_reader(Capped {
            inner: file,
            left: limit,
            limit,
        });
        let header = reader
            .headers()
            .map_err(|e| bad(format!("line 1: {e}")))?
            .clone();
        let (time_col, cols) = self
            .columns(&header)
            .map_err(|e| bad(format!("line 1: {e}")))?;
        let mut traces = Traces::with_capacity(inputs.len());
        for (i, record) in reader.records().enumerate() {
            let line = i + 2;
            let record = record.map_err(|e| bad(format!("line {line}: {e}")))?;
            let number = |j: usize| -> Result<f64, BuildError> {
                let cell = record.get(j).unwrap_or("").trim();
                cell.parse::<f64>().map_err(|_| {
                    bad(format!(
                        "line {line}, column `{}`: `{cell}` is not a number",
                        &header[j]
                    ))
                })
            };
            let t = number(time_col)?;
            let mut sample = [0.0; N_CHANNELS];
            for (s, &j) in sample.iter_mut().zip(&cols) {
                *s = number(j)?;
            }
            self.accept(&mut traces, inputs, t, &sample)
                .map_err(|e| e.at(&bad, &format!("line {line}: ")))?;
        }
        all_rows(traces.len(), inputs.len()).map_err(bad)?;
        Ok(traces)
    }

    /// The worker's traces, its columns as [`TracesIn`] read them: as [`Self::read_traces`],
    /// each row checked by [`Self::check_row`].
    fn binary_traces(
        &self,
        columns: Result<Vec<Vec<f64>>, String>,
        inputs: &WheelInputs,
    ) -> Result<Traces, BuildError> {
        let bad = |what: String| self.fail(format!("the worker's traces: {what}"));
        let mut columns = columns.map_err(bad)?;
        let channels = columns.split_off(1);
        let time = columns.pop().expect("the time column");
        for (k, &t) in time.iter().enumerate() {
            let sample = std::array::from_fn(|j| channels[j][k]);
            self.check_row(inputs, k, t, &sample)
                .map_err(|e| e.at(&bad, &format!("row {}: ", k + 1)))?;
        }
        Ok(Traces {
            time,
            columns: channels,
            warnings: Vec::new(),
        })
    }

    /// Appends the row at time `t` to `traces` if it is the next input instant and every value
    /// is finite ([`Self::check_row`]).
    fn accept(
        &self,
        traces: &mut Traces,
        inputs: &WheelInputs,
        t: f64,
        sample: &[f64; N_CHANNELS],
    ) -> Result<(), RowError> {
        self.check_row(inputs, traces.len(), t, sample)?;
        traces.push(t, sample);
        Ok(())
    }

    /// Row `k` of traces, at time `t`, is the `k`th input instant's and every value is finite.
    fn check_row(
        &self,
        inputs: &WheelInputs,
        k: usize,
        t: f64,
        sample: &[f64; N_CHANNELS],
    ) -> Result<(), RowError> {
        if k >= inputs.len() || (t - inputs.time(k)).abs() > 1e-9 * inputs.time(k).abs().max(1.0) {
            return Err(RowError::Time(format!(
                "time {t} is not the input instant {} (one row per row of the inputs)",
                if k < inputs.len() {
                    inputs.time(k).to_string()
                } else {
                    "(none left)".into()
                }
            )));
        }
        if let Some((j, v)) = sample.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(RowError::Diverged(BuildError::Diverged {
                build: self.name.clone(),
                time: t,
                body: channels::NAMES[j].to_string(),
                quantity: format!("non-finite value {v}"),
            }));
        }
        Ok(())
    }

    fn run_in(
        &self,
        dir: &Path,
        vehicle: &Vehicle,
        inputs: &WheelInputs,
    ) -> Result<Traces, BuildError> {
        self.write_request(dir, vehicle, inputs)
            .map_err(|e| self.fail(format!("cannot write the request: {e}")))?;
        let handed = self.run_command(dir, inputs.len())?;
        let mut traces = match (handed, self.handover.files().1) {
            (Some(handed), _) => self.binary_traces(handed.finish(), inputs)?,
            (None, file) => {
                let file = file.expect("the CSV hand-over's traces file");
                self.read_traces(&dir.join(file), inputs)?
            }
        };
        traces.warn_on_lift_off();
        Ok(traces)
    }
}

impl Engine for External {
    fn name(&self) -> &str {
        &self.name
    }

    fn run(&self, vehicle: &Vehicle, inputs: &WheelInputs) -> Result<Traces, BuildError> {
        let Some(keep) = &self.settings.keep_work else {
            let dir = tempfile::Builder::new()
                .prefix("twincar-external-")
                .tempdir()
                .map_err(|e| self.fail(format!("cannot make a work folder: {e}")))?;
            return self.run_in(dir.path(), vehicle, inputs);
        };
        // A fresh, uniquely named folder under the kept one: earlier runs' folders stay.
        let dir = std::fs::create_dir_all(keep)
            .and_then(|()| {
                tempfile::Builder::new()
                    .prefix(&format!("{}-", self.name))
                    .tempdir_in(keep)
            })
            .map_err(|e| {
                self.fail(format!(
                    "cannot make a work folder in {}: {e}",
                    keep.display()
                ))
            })?
            .keep();
        self.run_in(&dir, vehicle, inputs).map_err(|e| match e {
            BuildError::Failed { build, message } => BuildError::Failed {
                build,
                message: format!("{message} (work folder kept: {})", dir.display()),
            },
            other => other,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The layout written out by hand, as a reader in another language would: the magic, the row
    /// count (u64 LE), the names' length (u32 LE), the names joined by newlines, the values (f64
    /// LE) row by row.
    fn by_hand(rows: u64, names: &str, values: &[f64]) -> Vec<u8> {
        let mut b = b"twincar\x01".to_vec();
        b.extend(rows.to_le_bytes());
        b.extend((names.len() as u32).to_le_bytes());
        b.extend(names.as_bytes());
        for v in values {
            b.extend(v.to_le_bytes());
        }
        b
    }

    fn names(n: &[&str]) -> Vec<String> {
        n.iter().map(|s| s.to_string()).collect()
    }

    fn read_all(bytes: &[u8], n: &[&str]) -> Result<Vec<Vec<f64>>, String> {
        let columns = Columns::open(bytes, Some(bytes.len() as u64), &names(n))?.read_all()?;
        let rows = columns.first().map_or(0, Vec::len);
        Ok((0..rows)
            .map(|k| columns.iter().map(|c| c[k]).collect())
            .collect())
    }

    #[test]
    fn the_writer_writes_the_documented_layout_and_the_reader_reads_it_bit_for_bit() {
        // Values that text would round: a third, the smallest subnormal, a negative zero.
        let values = [0.0, 1.0 / 3.0, f64::from_bits(1), 1.0, -0.0, 1e300];
        let mut written = Vec::new();
        let mut w = ColumnWriter::new(&mut written, &names(&["time", "x", "y"]), 2).unwrap();
        for row in values.chunks(3) {
            w.row(row.iter().copied()).unwrap();
        }
        w.finish().unwrap();
        assert_eq!(written, by_hand(2, "time\nx\ny", &values));
        let rows = read_all(&written, &["time", "x", "y"]).unwrap();
        let bits: Vec<u64> = rows.concat().iter().map(|v| v.to_bits()).collect();
        assert_eq!(bits, values.map(f64::to_bits));
    }

    #[test]
    fn a_truncated_overlong_or_foreign_file_is_refused_before_a_value_is_read() {
        // 8 bytes of magic, 8 of row count, 4 of the names' length, 6 of names, 4 values of 8.
        let good = by_hand(2, "time\nx", &[0.0, 1.0, 0.5, 2.0]);
        assert_eq!(good.len(), 58);
        let cut = read_all(&good[..good.len() - 1], &["time", "x"]).unwrap_err();
        assert!(
            cut.starts_with("truncated: 57 bytes, where the 2 rows its header announces take 58"),
            "{cut}"
        );
        let mut long = good.clone();
        long.extend([0; 8]);
        let long = read_all(&long, &["time", "x"]).unwrap_err();
        assert!(
            long.starts_with("8 bytes past the last of the 2 rows"),
            "{long}"
        );
        let other = read_all(&good, &["time", "y"]).unwrap_err();
        assert_eq!(other, "its columns are `time, x`, not `time, y`");
        let mut csv = b"time,x\n0,1\n0.5,2\n".to_vec();
        csv.resize(good.len(), b' ');
        let csv = read_all(&csv, &["time", "x"]).unwrap_err();
        assert!(csv.starts_with("not a twincar hand-over file"), "{csv}");
        let header = read_all(&good[..10], &["time", "x"]).unwrap_err();
        assert!(header.contains("shorter than the header"), "{header}");
        // A row count whose bytes overflow is refused, not allocated.
        let huge = by_hand(u64::MAX / 4, "time\nx", &[]);
        assert!(read_all(&huge, &["time", "x"]).is_err());
    }

    #[test]
    fn the_writer_refuses_to_end_short_of_or_past_the_rows_its_header_announces() {
        // The header is written first, so a run that wrote fewer rows would otherwise hand over
        // a file the reader refuses only as truncated.
        let cols = names(&["time", "x"]);
        let mut short = ColumnWriter::new(Vec::new(), &cols, 2).unwrap();
        short.row([0.0, 1.0]).unwrap();
        let e = short.finish().unwrap_err().to_string();
        assert_eq!(e, "1 rows written, where the header announces 2");
        let mut long = ColumnWriter::new(Vec::new(), &cols, 1).unwrap();
        long.row([0.0, 1.0]).unwrap();
        let e = long.row([0.5, 2.0]).unwrap_err().to_string();
        assert_eq!(
            e,
            "row 2 of 2 values, where the header announces 1 rows of 2"
        );
        let mut narrow = ColumnWriter::new(Vec::new(), &cols, 1).unwrap();
        assert!(narrow.row([0.0]).is_err());
    }

    /// Two input instants 0.5 s apart, every height and rate zero.
    fn two_instants() -> WheelInputs {
        WheelInputs {
            dt: 0.5,
            speed: 0.0,
            height: std::array::from_fn(|_| vec![0.0; 2]),
            rate: std::array::from_fn(|_| vec![0.0; 2]),
        }
    }

    /// The worker's traces as it writes them on its standard output: a row at each of `times`
    /// with every channel `value`.
    fn worker_output(times: &[f64], value: f64) -> Vec<u8> {
        let mut bytes = Vec::new();
        let mut out = TracesOut::new(&mut bytes, times.len()).unwrap();
        for t in times {
            crate::fmi::run::Sink::push(&mut out, *t, &[value; N_CHANNELS]).unwrap();
        }
        out.finish().unwrap();
        bytes
    }

    fn failure(result: Result<Traces, BuildError>) -> String {
        match result {
            Err(BuildError::Failed { build, message }) => {
                assert_eq!(build, "fmu");
                message
            }
            other => panic!("expected the build's failure, got {other:?}"),
        }
    }

    #[test]
    fn a_worker_output_of_other_rows_times_or_values_is_the_builds_failure() {
        let dir = tempfile::tempdir().unwrap();
        let build = External::worker(
            "fmu",
            ExternalSettings {
                command: vec!["twincar".into()],
                timeout: None,
                env: Vec::new(),
                step: None,
                keep_work: None,
            },
            dir.path(),
        );
        let inputs = two_instants();
        // Through the reader twincar runs on the worker's standard output.
        let read = |bytes: Vec<u8>| {
            let pipe = TracesIn::start(std::io::Cursor::new(bytes), inputs.len());
            build.binary_traces(pipe.finish(), &inputs)
        };
        let good = read(worker_output(&[0.0, 0.5], 1.0)).unwrap();
        assert_eq!(
            (good.time.clone(), good.columns[17].clone()),
            (vec![0.0, 0.5], vec![1.0, 1.0])
        );
        let short = failure(read(worker_output(&[0.0], 1.0)));
        assert!(
            short.ends_with("1 rows of traces for 2 input instants"),
            "{short}"
        );
        let late = failure(read(worker_output(&[0.0, 0.75], 1.0)));
        assert!(
            late.ends_with(
                "row 2: time 0.75 is not the input instant 0.5 (one row per row of the inputs)"
            ),
            "{late}"
        );
        // A pipe's length is not known before it ends: cut short, or going on past its rows.
        let mut cut = worker_output(&[0.0, 0.5], 1.0);
        cut.truncate(cut.len() - 8);
        let cut = failure(read(cut));
        assert!(
            cut.starts_with("the worker's traces: ends within rows 1–2"),
            "{cut}"
        );
        let mut long = worker_output(&[0.0, 0.5], 1.0);
        long.push(0);
        let long = failure(read(long));
        assert!(
            long.ends_with("goes on past the last of the 2 rows its header announces"),
            "{long}"
        );
        let header = failure(read(b"twincar\x01".to_vec()));
        assert!(header.ends_with("ends within the header"), "{header}");
        match read(worker_output(&[0.0, 0.5], f64::NAN)) {
            Err(BuildError::Diverged { body, time, .. }) => {
                assert_eq!((body.as_str(), time), ("heave", 0.0))
            }
            other => panic!("a NaN is the build's divergence, got {other:?}"),
        }
    }
}
