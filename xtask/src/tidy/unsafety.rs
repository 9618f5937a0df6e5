//! Rule `unsafe`: `unsafe` lives in listed modules of the crates in [`ALLOWED_UNSAFE`], and every use says why it is sound.
//!
//! - A crate not in [`ALLOWED_UNSAFE`]: every library and binary root has `#![forbid(unsafe_code)]`
//!   (the compiler then rejects any `unsafe` and any `allow(unsafe_code)` below it).
//! - A crate in [`ALLOWED_UNSAFE`]: its library root has `#![deny(unsafe_code)]`, and
//!   `allow(unsafe_code)` appears only as the attribute of a listed module's declaration in that root;
//!   its binaries forbid `unsafe_code`.
//! - In every Rust file of those crates, and in the tests, benches and examples of every crate
//!   (integration tests call the C ABI): each `unsafe {` block and `unsafe impl` is preceded by a
//!   `// SAFETY:` comment (in the same statement, or on the lines just above it), and each `unsafe fn`
//!   by a `// SAFETY:` comment or a `# Safety` section in its documentation. Exempt: the exported C
//!   entry points (`#[unsafe(no_mangle)] unsafe extern "C" fn`), whose contract is the FMI 2.0 standard.

use super::deps::Member;
use super::{Problem, TextFile};

const RULE: &str = "unsafe";

/// The crates that may contain `unsafe`, and the modules of each whose declaration may carry
/// `#[allow(unsafe_code)]`.
pub const ALLOWED_UNSAFE: &[(&str, &[&str])] = &[
    ("fmi2-export", &["ffi"]),
    ("fmi2-import", &["instance", "library", "logger"]),
    ("shm-channel", &["mapping"]),
];

/// Checks the crate roots and every `unsafe` in the files the rule covers.
pub fn check(members: &[Member], files: &[TextFile]) -> Vec<Problem> {
    let mut problems = Vec::new();
    for m in members {
        let allowed = ALLOWED_UNSAFE
            .iter()
            .find(|(n, _)| *n == m.name)
            .map(|(_, modules)| *modules);
        for t in m.targets.iter().filter(|t| t.ships()) {
            let Some(root) = files.iter().find(|f| f.path == t.src_path) else {
                continue;
            };
            let is_lib = t.kinds.iter().any(|k| k != "bin");
            match allowed {
                Some(modules) if is_lib => {
                    problems.extend(check_allowed_root(&root.path, &root.text, modules))
                }
                _ => problems.extend(check_forbidding_root(&root.path, &root.text)),
            }
        }
        let prefix = format!("{}/", m.dir);
        for f in files
            .iter()
            .filter(|f| f.path.starts_with(&prefix) && f.path.ends_with(".rs"))
        {
            let rest = &f.path[prefix.len()..];
            let test_code = ["tests/", "benches/", "examples/"]
                .iter()
                .any(|d| rest.starts_with(d));
            if allowed.is_some() || test_code {
                problems.extend(check_justified(&f.path, &f.text));
            }
            if allowed.is_some() && !test_code && !m.targets.iter().any(|t| t.src_path == f.path) {
                problems.extend(check_no_allow(&f.path, &f.text));
            }
        }
    }
    problems
}

/// The root of a crate that may not contain `unsafe`.
pub fn check_forbidding_root(path: &str, text: &str) -> Vec<Problem> {
    if text.lines().any(|l| l.trim() == "#![forbid(unsafe_code)]") {
        return Vec::new();
    }
    vec![Problem::new(
        path,
        1,
        RULE,
        "this crate root lacks `#![forbid(unsafe_code)]` (only the crates in ALLOWED_UNSAFE of xtask/src/tidy/unsafety.rs may contain unsafe)",
    )]
}

/// The library root of a crate that may contain `unsafe` in `modules`.
pub fn check_allowed_root(path: &str, text: &str, modules: &[&str]) -> Vec<Problem> {
    let mut problems = Vec::new();
    if !text.lines().any(|l| l.trim() == "#![deny(unsafe_code)]") {
        problems.push(Problem::new(
            path,
            1,
            RULE,
            "this crate root lacks `#![deny(unsafe_code)]` (unsafe is allowed only on the modules listed in ALLOWED_UNSAFE)",
        ));
    }
    let lines: Vec<&str> = text.lines().collect();
    for (start, end, inner) in unsafe_allows(&lines) {
        if inner {
            problems.push(Problem::new(
                path,
                start + 1,
                RULE,
                "`unsafe_code` may be allowed only on a listed module, not on the whole crate",
            ));
            continue;
        }
        // The item this attribute belongs to: the next line that is not an attribute or comment.
        let module = lines[end + 1..]
            .iter()
            .map(|l| l.trim())
            .find(|l| !l.starts_with("#[") && !l.starts_with("//") && !l.is_empty())
            .and_then(module_name);
        match module {
            Some(name) if modules.contains(&name) => {}
            other => problems.push(Problem::new(
                path,
                start + 1,
                RULE,
                format!(
                    "`allow(unsafe_code)` on {} which is not in ALLOWED_UNSAFE ({})",
                    other.map_or("something other than a module".to_string(), |n| format!(
                        "module `{n}`"
                    )),
                    modules.join(", ")
                ),
            )),
        }
    }
    problems
}

/// The `allow` attributes that name `unsafe_code`, possibly over several lines: (first line, last
/// line, whether it is an inner `#![...]` attribute).
fn unsafe_allows(lines: &[&str]) -> Vec<(usize, usize, bool)> {
    let mut found = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let t = lines[i].trim_start();
        let inner = t.starts_with("#![");
        if (inner || t.starts_with("#[")) && t.contains("allow(") {
            let mut end = i;
            let mut attribute = code_of(lines[i]);
            while !attribute.trim_end().ends_with(']') && end + 1 < lines.len() {
                end += 1;
                attribute.push_str(&code_of(lines[end]));
            }
            if attribute.contains("unsafe_code") {
                found.push((i, end, inner));
            }
            i = end;
        }
        i += 1;
    }
    found
}

/// `mod x;` / `pub mod x;` / `pub(crate) mod x {` → `x`.
fn module_name(line: &str) -> Option<&str> {
    let rest = line.split_once("mod ")?.1;
    let before = &line[..line.len() - rest.len() - 4];
    if !before.trim().is_empty() && !before.trim_start().starts_with("pub") {
        return None;
    }
    let name = rest.trim_end_matches([';', '{', ' ']).trim();
    (!name.is_empty() && name.chars().all(|c| c.is_alphanumeric() || c == '_')).then_some(name)
}

/// A non-root source file of an allowed crate: no `allow(unsafe_code)` (that belongs in the root).
fn check_no_allow(path: &str, text: &str) -> Vec<Problem> {
    let lines: Vec<&str> = text.lines().collect();
    unsafe_allows(&lines)
        .into_iter()
        .map(|(start, _, _)| {
            Problem::new(
                path,
                start + 1,
                RULE,
                "`allow(unsafe_code)` belongs on a module declaration in the crate root (listed in ALLOWED_UNSAFE)",
            )
        })
        .collect()
}

/// What an `unsafe` keyword introduces.
#[derive(Debug, PartialEq, Eq)]
enum Use {
    Block,
    Impl,
    Fn,
}

/// The code of a line with string and character contents and the trailing `//` comment removed
/// (so that `"unsafe {"` in a message is not code). Good enough for this repository's style: no
/// multi-line string contains the word.
fn code_of(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' => {
                out.push('"');
                while let Some(s) = chars.next() {
                    if s == '\\' {
                        chars.next();
                    } else if s == '"' {
                        break;
                    }
                }
                out.push('"');
            }
            '/' if chars.peek() == Some(&'/') => break,
            _ => out.push(c),
        }
    }
    out
}

/// The uses of `unsafe` on one line of code.
fn uses(code: &str) -> Vec<Use> {
    let mut found = Vec::new();
    let bytes = code.as_bytes();
    let mut start = 0;
    while let Some(at) = code[start..].find("unsafe") {
        let i = start + at;
        start = i + "unsafe".len();
        let word_before = i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        let after = &code[start..];
        let word_after = after
            .chars()
            .next()
            .is_some_and(|c| c.is_alphanumeric() || c == '_');
        if word_before || word_after {
            continue; // unsafe_code, unsafe_entry, ...
        }
        let mut rest = after.trim_start();
        if rest.is_empty() || rest.starts_with('{') {
            found.push(Use::Block);
            continue;
        }
        if rest.starts_with("impl") {
            found.push(Use::Impl);
            continue;
        }
        if let Some(r) = rest.strip_prefix("extern") {
            rest = r.trim_start().trim_start_matches("\"\"").trim_start();
        }
        if let Some(r) = rest.strip_prefix("fn") {
            // `unsafe fn name(` is a definition; `unsafe fn(` / `unsafe extern "C" fn(` a type.
            let r = r.trim_start();
            if r.chars()
                .next()
                .is_some_and(|c| c.is_alphabetic() || c == '_')
            {
                found.push(Use::Fn);
            }
        }
        // Otherwise `unsafe extern "C" {` (a block of declarations) or `unsafe(no_mangle)`.
    }
    found
}

/// Every `unsafe` block, impl and fn in `text` carries its justification.
pub fn check_justified(path: &str, text: &str) -> Vec<Problem> {
    let lines: Vec<&str> = text.lines().collect();
    let mut problems = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if line.trim_start().starts_with("//") {
            continue;
        }
        for u in uses(&code_of(line)) {
            if line.contains("SAFETY:") {
                continue;
            }
            let ok = match u {
                Use::Block | Use::Impl => safety_comment_above(&lines, i),
                Use::Fn => documented_fn(&lines, i),
            };
            if !ok {
                let what = match u {
                    Use::Block => "an `unsafe` block without a `// SAFETY:` comment just above it",
                    Use::Impl => "an `unsafe impl` without a `// SAFETY:` comment just above it",
                    Use::Fn => {
                        "an `unsafe fn` without a `# Safety` section in its documentation (or a `// SAFETY:` comment)"
                    }
                };
                problems.push(Problem::new(path, i + 1, RULE, what));
            }
        }
    }
    problems
}

/// Walks up from line `i` within the same statement (over comment lines, attributes and lines that
/// continue an expression) looking for `// SAFETY:`.
fn safety_comment_above(lines: &[&str], i: usize) -> bool {
    for line in lines[..i].iter().rev() {
        let t = line.trim();
        if t.starts_with("//") {
            if t.contains("SAFETY:") {
                return true;
            }
            continue;
        }
        if t.is_empty() || t.ends_with(';') || t.ends_with('{') || t.ends_with('}') {
            return false;
        }
    }
    false
}

/// Whether line `i` lies in a trait implementation (`impl Trait for Type {`): the nearest line above
/// it that is indented less.
fn in_trait_impl(lines: &[&str], i: usize) -> bool {
    let indent = |l: &str| l.len() - l.trim_start().len();
    let own = indent(lines[i]);
    lines[..i]
        .iter()
        .rev()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with("//"))
        .find(|l| indent(l) < own)
        .is_some_and(|l| {
            let code = code_of(l);
            let t = code.trim_start();
            (t.starts_with("impl") || t.starts_with("unsafe impl")) && t.contains(" for ")
        })
}

/// The documentation and attributes just above an `unsafe fn` at line `i` justify it, or it
/// implements an (unsafe) trait's method, whose contract the trait documents.
fn documented_fn(lines: &[&str], i: usize) -> bool {
    if in_trait_impl(lines, i) {
        return true;
    }
    let mut exported = lines[i].contains("no_mangle");
    for line in lines[..i].iter().rev() {
        let t = line.trim();
        if t.starts_with("//") {
            if t.contains("SAFETY:") || t.contains("# Safety") {
                return true;
            }
            continue;
        }
        if t.starts_with("#[") || t.ends_with(")]") || t.ends_with(',') {
            exported |= t.contains("no_mangle");
            continue;
        }
        break;
    }
    exported && lines[i].contains("extern")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rules(path: &str, text: &str) -> Vec<(usize, String)> {
        check_justified(path, text)
            .into_iter()
            .map(|p| (p.line, p.message))
            .collect()
    }

    #[test]
    fn a_block_needs_a_safety_comment_in_its_statement() {
        let good = "fn f(p: *const u8) -> u8 {\n    // SAFETY: p is valid.\n    let x = unsafe { *p };\n    // SAFETY: still valid,\n    // and aligned.\n    let y = g(\n        1,\n        unsafe { *p },\n    );\n    x + y\n}\n";
        assert_eq!(rules("a.rs", good), vec![]);
        let bad = "fn f(p: *const u8) -> u8 {\n    // SAFETY: p is valid.\n    let x = 1;\n    let y = unsafe { *p };\n    y\n}\n";
        let r = rules("a.rs", bad);
        assert_eq!(r.len(), 1, "{r:?}");
        assert_eq!(r[0].0, 4);
        assert!(r[0].1.contains("SAFETY"));
    }

    #[test]
    fn impls_and_fns() {
        let good = "// SAFETY: the handle is only used behind a Mutex.\nunsafe impl Send for H {}\n\n/// Reads.\n///\n/// # Safety\n/// p is valid.\n#[inline]\nunsafe fn read(p: *const u8) -> u8 {\n    // SAFETY: by the contract.\n    unsafe { *p }\n}\n";
        assert_eq!(rules("a.rs", good), vec![]);
        let bad =
            "unsafe impl Send for H {}\n/// Reads.\nunsafe fn read(p: *const u8) -> u8 { 0 }\n";
        let r = rules("a.rs", bad);
        assert_eq!(r.iter().map(|p| p.0).collect::<Vec<_>>(), vec![1, 3]);
        // A method of an unsafe trait has the trait's contract; an inherent one needs its own.
        let alloc = "// SAFETY: forwards.\nunsafe impl GlobalAlloc for A {\n    unsafe fn alloc(&self, l: Layout) -> *mut u8 {\n        // SAFETY: the caller's contract.\n        unsafe { System.alloc(l) }\n    }\n}\nimpl A {\n    unsafe fn helper(&self) {}\n}\n";
        let r = rules("a.rs", alloc);
        assert_eq!(r.iter().map(|p| p.0).collect::<Vec<_>>(), vec![9]);
    }

    #[test]
    fn exported_entry_points_types_strings_and_identifiers_are_not_uses() {
        let text = "#[unsafe(no_mangle)]\npub unsafe extern \"C\" fn fmi2Reset(c: C) -> i32 {\n    // SAFETY: forwarded.\n    unsafe { reset(c) }\n}\ntype Cb = unsafe extern \"C\" fn(*mut u8);\nunsafe extern \"C\" {\n    fn printf();\n}\nfn unsafe_entry() { let m = \"unsafe { no }\"; } // unsafe { in a comment }\n#![deny(unsafe_code)]\n";
        assert_eq!(rules("a.rs", text), vec![]);
        // An exported function without the attribute is an ordinary unsafe fn.
        let r = rules("a.rs", "pub unsafe extern \"C\" fn cb(c: C) {}\n");
        assert_eq!(r.len(), 1);
    }

    #[test]
    fn crate_roots() {
        assert_eq!(
            check_forbidding_root("x/src/lib.rs", "//! X.\n#![forbid(unsafe_code)]\n"),
            vec![]
        );
        assert_eq!(
            check_forbidding_root("x/src/lib.rs", "//! X.\n#![deny(unsafe_code)]\n").len(),
            1
        );

        let good = "#![deny(unsafe_code)]\npub mod a;\n#[allow(unsafe_code, reason = \"ffi\")]\npub mod ffi;\n#[allow(unsafe_code)]\n#[cfg(unix)]\nmod library;\n";
        assert_eq!(
            check_allowed_root("e/src/lib.rs", good, &["ffi", "library"]),
            vec![]
        );
        let bad = "#![allow(unsafe_code)]\n#[allow(unsafe_code)]\npub mod a;\n";
        let p = check_allowed_root("e/src/lib.rs", bad, &["ffi"]);
        assert_eq!(
            p.iter().map(|p| p.line).collect::<Vec<_>>(),
            vec![1, 1, 2],
            "{p:?}"
        );
        assert!(p[2].message.contains("module `a`"));
        assert_eq!(
            check_no_allow("e/src/a.rs", "#![allow(unsafe_code)]\n").len(),
            1
        );
        // Attributes over several lines.
        let multi = "#![deny(unsafe_code)]\n#[allow(\n    unsafe_code,\n    reason = \"ffi\"\n)]\nmod ffi;\n#[allow(\n    dead_code,\n    unsafe_code\n)]\nmod other;\n#[allow(dead_code)]\nmod fine;\n";
        let p = check_allowed_root("e/src/lib.rs", multi, &["ffi"]);
        assert_eq!(
            p.iter().map(|p| p.line).collect::<Vec<_>>(),
            vec![7],
            "{p:?}"
        );
        let p = check_no_allow("e/src/a.rs", "#[allow(\n  unsafe_code)]\nfn f() {}\n");
        assert_eq!(p.len(), 1);
    }

    #[test]
    fn module_names() {
        assert_eq!(module_name("pub mod ffi;"), Some("ffi"));
        assert_eq!(module_name("pub(crate) mod library {"), Some("library"));
        assert_eq!(module_name("mod x;"), Some("x"));
        assert_eq!(module_name("fn mod_x() {}"), None);
    }
}
