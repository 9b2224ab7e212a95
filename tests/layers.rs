//! The layer check: every `crate::` import of tr2-core and tr2-server points to the module's own
//! layer or a lower one, as ARCHITECTURE.md's *Layers* lists them.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The modules of `krate`, low to high, from the line "- `krate`, low to high: `a` · `b` …".
fn layers(krate: &str) -> Vec<String> {
    let doc = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let line = doc
        .lines()
        .find(|l| l.starts_with(&format!("- `{krate}`, low to high:")))
        .unwrap_or_else(|| panic!("ARCHITECTURE.md lists no layers for {krate}"));
    let list = line.split_once(':').unwrap().1;
    list.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

/// The code of a file that is not its test module, with comments removed.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = String::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        let next = lines.peek().map(|l| l.trim_start()).unwrap_or_default();
        if line.trim() == "#[cfg(test)]" && (next.starts_with("mod ") || next.starts_with("pub mod ")) {
            break;
        }
        out.push_str(line.split("//").next().unwrap());
        out.push('\n');
    }
    out
}

/// `(module, file, imported module)` for every `crate::<module>` a crate's code names.
fn imports(src: &Path) -> Vec<(String, PathBuf, String)> {
    let mut found = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let rel = path.strip_prefix(src).unwrap();
            let first = rel.components().next().unwrap().as_os_str().to_string_lossy().into_owned();
            let module = first.trim_end_matches(".rs").to_string();
            if path.extension().is_none_or(|e| e != "rs") || rel.file_name().unwrap() == "tests.rs" {
                continue;
            }
            let text = code(&path);
            for (i, _) in text.match_indices("crate::") {
                let name: String =
                    text[i + 7..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
                found.push((module.clone(), path.clone(), name));
            }
        }
    }
    found
}

fn check(krate: &str, src: &str) {
    let order = layers(krate);
    let layer = |m: &str| order.iter().position(|o| o == m);
    let mut seen = 0;
    let mut wrong = Vec::new();
    for (module, file, name) in imports(&root().join(src)) {
        // The crate root (lib.rs items, re-exports) sits below every layer.
        let Some(to) = layer(&name) else { continue };
        let from =
            layer(&module).unwrap_or_else(|| panic!("module `{module}` of {krate} is in no layer of ARCHITECTURE.md"));
        seen += 1;
        if to > from {
            wrong.push(format!("{}: `{module}` imports `{name}`, a higher layer", file.display()));
        }
    }
    assert!(seen > 10, "{krate}: the check found only {seen} imports; is it reading the sources?");
    assert!(wrong.is_empty(), "{krate} breaks its layers (ARCHITECTURE.md):\n{}", wrong.join("\n"));
}

#[test]
fn core_modules_import_only_lower_layers() {
    check("tr2-core", "core/src");
}

#[test]
fn server_modules_import_only_lower_layers() {
    check("tr2-server", "server/src");
}
