//! Builds the browser player at `tr2 serve` start-up: `cargo build` of the web
//! crate for wasm32, then wasm-bindgen (as a library, pinned to the exact
//! `wasm-bindgen` version) writes the JS glue. Cargo makes the rebuild a no-op
//! when nothing changed, so every start is cheap after the first.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

/// The workspace this binary was built from.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Cargo's target folder for the workspace (honours `CARGO_TARGET_DIR`).
pub fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"))
}

/// Where the generated `tr2_web.js` and `tr2_web_bg.wasm` go.
pub fn pkg_dir(root: &Path) -> PathBuf {
    target_dir(root).join("tr2-web-pkg")
}

/// Compiles `tr2-web` to wasm (the `wasm` profile: release with fat LTO; simd128) and generates its glue into `out`.
pub fn build(root: &Path, out: &Path) -> Result<()> {
    ensure_wasm_target(root)?;
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--profile", "wasm", "--lib", "-p", "tr2-web", "--target", "wasm32-unknown-unknown"])
        .current_dir(root)
        // The server may itself run under `cargo run`; the child must not inherit its package's settings.
        .env_remove("CARGO_PRIMARY_PACKAGE")
        .env_remove("RUSTFLAGS")
        .status()
        .context("running cargo to build the web crate (is cargo on PATH?)")?;
    if !status.success() {
        bail!("building the web crate for wasm32 failed ({status})");
    }
    let wasm = target_dir(root).join("wasm32-unknown-unknown/wasm/tr2_web.wasm");
    wasm_bindgen_cli_support::Bindgen::new()
        .input_path(&wasm)
        .web(true)?
        .typescript(false)
        // Without it, `init()` has no default URL for the .wasm next to the JS.
        .omit_default_module_path(false)
        .generate(out)
        .with_context(|| format!("wasm-bindgen on {}", wasm.display()))?;
    Ok(())
}

/// Adds the wasm32 target through rustup when the toolchain lacks it: rustup installs the targets
/// of `rust-toolchain.toml` only when it installs the toolchain itself, so a machine whose
/// toolchain came first has none, and `cargo run --release` must still work there.
fn ensure_wasm_target(root: &Path) -> Result<()> {
    const TARGET: &str = "wasm32-unknown-unknown";
    let Ok(listed) = Command::new("rustup").args(["target", "list", "--installed"]).current_dir(root).output() else {
        // No rustup (a distribution's toolchain): cargo's own error names the missing target.
        return Ok(());
    };
    if String::from_utf8_lossy(&listed.stdout).lines().any(|l| l.trim() == TARGET) {
        return Ok(());
    }
    eprintln!("adding the {TARGET} target through rustup (once) for the browser player");
    let status = Command::new("rustup")
        .args(["target", "add", TARGET])
        .current_dir(root)
        .status()
        .context("running rustup target add")?;
    if !status.success() {
        bail!("`rustup target add {TARGET}` failed ({status}); run it by hand, then start tr2 again");
    }
    Ok(())
}
