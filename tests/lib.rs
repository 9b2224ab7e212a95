//! Helpers for tr2's end-to-end tests.

/// Runs the `tr2` CLI in-process with `args` and returns what it printed.
pub fn tr2(args: &[&str]) -> Result<String, String> {
    let mut out = Vec::new();
    let argv = std::iter::once("tr2").chain(args.iter().copied());
    tr2_server::cli::run(argv, &mut out).map_err(|e| format!("{e:#}"))?;
    String::from_utf8(out).map_err(|e| e.to_string())
}

pub mod chromium;
