//! Executable documentation: every command example shown in README.md and docs/*.md is run and its
//! output compared with what the page shows, so that the docs cannot drift from the program.
//!
//! An example is a fenced block with lines that start with `$ `: each such line (with `\`
//! continuations) is a command, the lines after it up to the next command are its output
//! (stdout and stderr as a terminal interleaves them). The rules of the comparison:
//! - a line that is only `…` stands for any number of lines (none included);
//! - a line ending in `…` matches any line that begins like it;
//! - runs of spaces compare as one space, so a column that widens does not fail the page;
//! - numbers agree to one unit in the last digit the page prints (a decimal written `0.00143`
//!   accepts 0.00142 to 0.00144), or to 1e-9 relative for long figures; integers, counts and
//!   exit-relevant figures (`14 scenarios`, `8/13`) must match exactly; two figures both below
//!   1e-12 in size are both zero to rounding (roll on a road with one path under both wheels).
//!
//! A maintainer whose change moves shown output runs the page's test with `TWINCAR_BLESS_DOCS=1`:
//! each differing example without a `…` line then has its shown output replaced by what the
//! command printed (the test still fails, listing them, so the change is read before it is
//! committed); an example with `…` lines is left for a person to edit.
//!
//! `twincar` is the binary cargo built for this test; `cargo run --release -- ARGS` in a shown
//! command is the same binary. Each page's commands run in order in one fresh folder holding a
//! copy of `scenarios/`, so an example may read what an earlier one on the page wrote.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One shown command and the output the page shows for it.
#[derive(Debug)]
struct Example {
    line: usize,
    /// The 0-based index of the page line where its shown output begins.
    output_from: usize,
    command: String,
    expected: Vec<String>,
}

/// The examples of one markdown page, in order.
fn examples(text: &str) -> Vec<Example> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut continuing = false;
    // Output lines belong to a command of the same block only (a TOML snippet adds nothing).
    let mut block_has_command = false;
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
            continuing = false;
            block_has_command = false;
            continue;
        }
        if !in_block {
            continue;
        }
        if continuing {
            let ex: &mut Example = out.last_mut().expect("a command is being continued");
            let part = line.trim();
            continuing = part.ends_with('\\');
            ex.command.push(' ');
            ex.command.push_str(part.trim_end_matches('\\').trim());
            ex.output_from = i + 1;
        } else if let Some(cmd) = line.strip_prefix("$ ") {
            block_has_command = true;
            continuing = cmd.trim_end().ends_with('\\');
            out.push(Example {
                line: i + 1,
                output_from: i + 1,
                command: cmd.trim_end().trim_end_matches('\\').trim().to_string(),
                expected: Vec::new(),
            });
        } else if block_has_command {
            let ex: &mut Example = out.last_mut().expect("the block has a command");
            ex.expected.push(line.to_string());
        }
    }
    out
}

/// Splits a line into text and number tokens.
#[derive(Debug, PartialEq)]
enum Token {
    Text(String),
    Number(String),
}

fn tokens(line: &str) -> Vec<Token> {
    let chars: Vec<char> = line.chars().collect();
    let mut out = Vec::new();
    let mut text = String::new();
    let mut i = 0;
    while i < chars.len() {
        let starts_number = |j: usize| {
            chars.get(j).is_some_and(|c| c.is_ascii_digit())
                || (chars.get(j) == Some(&'.')
                    && chars.get(j + 1).is_some_and(|c| c.is_ascii_digit()))
        };
        // A sign belongs to the number when it does not follow a letter or digit (so `a-1` keeps
        // its hyphen, `-5637.2` is negative).
        let signed = matches!(chars[i], '-' | '+')
            && starts_number(i + 1)
            && !(i > 0 && (chars[i - 1].is_alphanumeric() || chars[i - 1] == '_'));
        let part_of_word = i > 0 && (chars[i - 1].is_alphabetic() || chars[i - 1] == '_');
        if (signed || starts_number(i)) && !part_of_word {
            let start = i;
            if signed {
                i += 1;
            }
            while i < chars.len() && chars[i].is_ascii_digit() {
                i += 1;
            }
            if i < chars.len()
                && chars[i] == '.'
                && chars.get(i + 1).is_some_and(|c| c.is_ascii_digit())
            {
                i += 1;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < chars.len()
                && matches!(chars[i], 'e' | 'E')
                && (chars.get(i + 1).is_some_and(|c| c.is_ascii_digit())
                    || (matches!(chars.get(i + 1), Some('-' | '+'))
                        && chars.get(i + 2).is_some_and(|c| c.is_ascii_digit())))
            {
                i += 2;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if !text.is_empty() {
                out.push(Token::Text(std::mem::take(&mut text)));
            }
            out.push(Token::Number(chars[start..i].iter().collect()));
        } else {
            // Runs of whitespace compare as one space.
            if chars[i].is_whitespace() {
                if !text.ends_with(' ') {
                    text.push(' ');
                }
            } else {
                text.push(chars[i]);
            }
            i += 1;
        }
    }
    if !text.is_empty() {
        out.push(Token::Text(text));
    }
    out
}

/// Whether `actual` agrees with the number the page prints as `shown`.
fn number_agrees(shown: &str, actual: &str) -> bool {
    let (Ok(x), Ok(y)) = (shown.parse::<f64>(), actual.parse::<f64>()) else {
        return false;
    };
    let (mantissa, exponent) = match shown.find(['e', 'E']) {
        Some(k) => (&shown[..k], shown[k + 1..].parse::<i32>().unwrap_or(0)),
        None => (shown, 0),
    };
    let Some(dot) = mantissa.find('.') else {
        // Integers are counts: exact.
        return exponent == 0 && x == y || exponent != 0 && (x - y).abs() <= 10f64.powi(exponent);
    };
    let decimals = (mantissa.len() - dot - 1) as i32;
    let last_digit = 10f64.powi(exponent - decimals);
    // Half a unit is the rounding of the page; one unit allows the next rounding to land on the
    // other side of the printed digit.
    (x - y).abs() <= last_digit * (1.0 + 1e-9)
        || (x - y).abs() <= 1e-9 * x.abs().max(y.abs())
        || x.abs().max(y.abs()) < 1e-12
}

/// Whether an actual line matches a shown one (`prefix` when the shown line ended in `…`).
fn line_matches(shown: &str, actual: &str) -> bool {
    let (shown, prefix) = match shown.trim_end().strip_suffix('…') {
        Some(s) => (s, true),
        None => (shown, false),
    };
    let s = tokens(shown.trim());
    let a = tokens(actual.trim());
    if s.len() > a.len() || (!prefix && s.len() != a.len()) {
        return false;
    }
    s.iter().zip(&a).enumerate().all(|(k, pair)| match pair {
        (Token::Number(x), Token::Number(y)) => number_agrees(x, y),
        (Token::Text(x), Token::Text(y)) => {
            x == y || (prefix && k + 1 == s.len() && y.starts_with(x.as_str()))
        }
        _ => false,
    })
}

/// Whether `actual` matches `shown`, `…` lines standing for any run of lines.
fn output_matches(shown: &[String], actual: &[String]) -> bool {
    match shown.split_first() {
        None => actual.is_empty(),
        Some((first, rest)) if first.trim() == "…" => {
            (0..=actual.len()).any(|k| output_matches(rest, &actual[k..]))
        }
        Some((first, rest)) => actual
            .split_first()
            .is_some_and(|(a, more)| line_matches(first, a) && output_matches(rest, more)),
    }
}

/// A folder for one page's commands: a copy of `scenarios/` and nothing else.
fn work_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    copy_tree(&root().join("scenarios"), &dir.path().join("scenarios"));
    dir
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// Runs `command` as the page's reader would in `dir`, stdout and stderr interleaved.
fn run(command: &str, dir: &Path) -> Vec<String> {
    let binary = PathBuf::from(env!("CARGO_BIN_EXE_twincar"));
    let command = match command.strip_prefix("cargo run --release -- ") {
        Some(args) => format!("twincar {args}"),
        None => command.to_string(),
    };
    let path = format!(
        "{}:{}",
        binary.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let output = Command::new("sh")
        .arg("-c")
        .arg(format!("{{ {command}\n}} 2>&1"))
        .current_dir(dir)
        .env("PATH", path)
        .output()
        .unwrap();
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .map(str::to_string)
        .collect()
}

/// Runs every example of `page` and lists each one whose output differs from what it shows.
fn check_page(page: &str) {
    let path = root().join(page);
    let text = std::fs::read_to_string(&path).unwrap();
    let examples = examples(&text);
    let dir = work_folder();
    let mut failures = Vec::new();
    let bless = std::env::var_os("TWINCAR_BLESS_DOCS").is_some();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut blessed = Vec::new();
    for ex in &examples {
        let actual = run(&ex.command, dir.path());
        if !output_matches(&ex.expected, &actual) {
            if bless && !ex.expected.iter().any(|l| l.trim_end().ends_with('…')) {
                blessed.push((ex.output_from, ex.expected.len(), actual.clone()));
            }
            failures.push(format!(
                "{page}:{}: `{}`\n--- the page shows:\n{}\n--- the command printed:\n{}\n",
                ex.line,
                ex.command,
                ex.expected.join("\n"),
                actual.join("\n")
            ));
        }
    }
    for (from, len, actual) in blessed.into_iter().rev() {
        lines.splice(from..from + len, actual);
    }
    if bless {
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    }
    assert!(
        failures.is_empty(),
        "{} example(s) differ:\n\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The pages that show commands: a new page with examples must be listed here, which the
/// `every_page_with_examples_is_checked` test enforces.
const PAGES: [&str; 6] = [
    "README.md",
    "docs/baseline.md",
    "docs/external.md",
    "docs/fmi.md",
    "docs/studies.md",
    "docs/sweeps.md",
];

#[test]
fn every_page_with_examples_is_checked() {
    let mut pages = vec!["README.md".to_string()];
    for entry in std::fs::read_dir(root().join("docs")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".md") {
            pages.push(format!("docs/{name}"));
        }
    }
    for page in pages {
        let text = std::fs::read_to_string(root().join(&page)).unwrap();
        let shown = examples(&text);
        assert!(
            shown.is_empty() || PAGES.contains(&page.as_str()),
            "{page} shows commands but is not in PAGES"
        );
        // An example whose command lacks the `$ ` would escape the check: a block that begins
        // with `twincar …` and goes on with other lines is output shown without its prompt.
        let mut block: Vec<&str> = Vec::new();
        let mut in_block = false;
        for line in text.lines() {
            if line.trim_start().starts_with("```") {
                if in_block {
                    let starts_with_command =
                        block.first().is_some_and(|l| l.starts_with("twincar "));
                    let all_commands = block.iter().all(|l| {
                        l.starts_with("twincar ") || l.starts_with("    ") || l.trim().is_empty()
                    });
                    assert!(
                        !starts_with_command || all_commands,
                        "{page}: a block shows `{}` and output without the `$ ` prompt",
                        block[0]
                    );
                }
                in_block = !in_block;
                block.clear();
            } else if in_block {
                block.push(line);
            }
        }
    }
}

#[test]
fn the_comparison_rules_hold() {
    assert!(line_matches("0.00143 pitch_acc", "0.00144 pitch_acc"));
    assert!(!line_matches("0.00143 pitch_acc", "0.00146 pitch_acc"));
    assert!(line_matches("5.38e-4 susp_rr", "5.37e-4 susp_rr"));
    assert!(!line_matches("5.38e-4 susp_rr", "5.38e-3 susp_rr"));
    assert!(!line_matches(
        "14 scenarios: 14 agree",
        "14 scenarios: 13 agree"
    ));
    assert!(line_matches("a   b 1.5", "a b 1.5"));
    assert!(line_matches(
        "point,front.damping/base,…",
        "point,front.damping/base,rear,1"
    ));
    assert!(!line_matches(
        "point,front.damping/base",
        "point,front.damping/base,rear"
    ));
    assert!(line_matches("min -5637.2 N", "min -5637.3 N"));
    assert!(!line_matches("min -5637.2 N", "min 5637.2 N"));
    assert!(line_matches(
        "sedan-bump-left  PASS",
        "sedan-bump-left PASS"
    ));
    let shown: Vec<String> = ["a", "…", "z"].map(String::from).to_vec();
    assert!(output_matches(
        &shown,
        &["a", "b", "c", "z"].map(String::from)
    ));
    assert!(output_matches(&shown, &["a", "z"].map(String::from)));
    assert!(!output_matches(&shown, &["a", "b"].map(String::from)));
}

#[test]
fn readme() {
    check_page("README.md");
}

#[test]
fn docs_baseline() {
    check_page("docs/baseline.md");
}

#[test]
fn docs_external() {
    check_page("docs/external.md");
}

#[test]
fn docs_fmi() {
    check_page("docs/fmi.md");
}

#[test]
fn docs_studies() {
    check_page("docs/studies.md");
}

#[test]
fn docs_sweeps() {
    check_page("docs/sweeps.md");
}
