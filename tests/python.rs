//! The Python package end to end: maturin builds the extension into a virtual environment under
//! cargo's target folder, and pytest runs `python/tests` against it (the way `browser.rs` runs
//! npm). Under `CI=true` a missing Python fails the test instead of skipping it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root().join("target"))
}

/// A Python 3.10+ interpreter, if there is one.
fn python() -> Option<String> {
    ["python3", "python"].into_iter().map(String::from).find(|p| {
        Command::new(p)
            .args(["-c", "import sys, venv; sys.exit(0 if sys.version_info >= (3, 10) else 1)"])
            .status()
            .is_ok_and(|s| s.success())
    })
}

fn run(cmd: &mut Command, what: &str) {
    let status = cmd.status().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(status.success(), "{what} failed ({status})");
}

#[test]
fn the_python_package_builds_and_its_tests_pass() {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let Some(py) = python() else {
        assert!(!ci, "CI=true but no Python 3.10+ with venv is installed (.ci/run installs it)");
        eprintln!("skipping: needs Python 3.10+");
        return;
    };
    let venv = target_dir().join("py-venv");
    let bin = venv.join("bin");
    if !bin.join("python").exists() {
        run(Command::new(&py).args(["-m", "venv"]).arg(&venv), "creating the virtual environment");
    }
    let vpy = bin.join("python");
    let have = Command::new(&vpy)
        .args(["-c", "import maturin, numpy, gymnasium, pytest, viser"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        run(
            Command::new(&vpy).args([
                "-m",
                "pip",
                "install",
                "-q",
                "maturin>=1.9,<2",
                "numpy",
                "gymnasium>=1.0",
                "pytest",
                // The viewer's smoke test (python/tests/test_viser.py) skips without it.
                "viser",
            ]),
            "pip install of the build and test requirements",
        );
    }
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    run(
        Command::new(bin.join("maturin"))
            .args(["develop", "--release", "--quiet"])
            .current_dir(root().join("python"))
            .env("VIRTUAL_ENV", &venv)
            .env("PATH", &path)
            .env("CARGO_TARGET_DIR", target_dir()),
        "maturin develop",
    );
    run(
        Command::new(&vpy).args(["-m", "pytest", "-q", "python/tests"]).current_dir(root()).env("PATH", &path),
        "pytest python/tests",
    );
}
