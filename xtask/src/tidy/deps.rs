//! Rule `deps`: dependencies between workspace crates point one way (ARCHITECTURE.md).
//!
//! Two layers of checks on the edges `cargo metadata` reports:
//! 1. every normal or build dependency on a workspace crate is listed in [`ALLOWED`] (a crate not in
//!    the table is an error too: adding a crate is a decision to record there and in ARCHITECTURE.md);
//!    a dev-dependency may point wherever a normal one may, plus the entries of [`DEV_ONLY`];
//! 2. the invariants below hold for every edge, dev-dependencies included (a test binary links what
//!    it dev-depends on), and the table itself satisfies them (a unit test checks that).
//!
//! A crate's dev-dependency on itself (to enable one of its own features in its tests) is not an edge.

use super::Problem;
use anyhow::{Context, Result};
use serde_json::Value;
use std::path::Path;

const RULE: &str = "deps";

/// The pure physics crates: they know nothing of FMI.
const PHYSICS: [&str; 2] = ["robot-model", "ode"];
/// The model crates: each is one FMU's cdylib.
const MODELS: [&str; 5] = [
    "fmu-plant",
    "fmu-controller",
    "fmu-drive",
    "fmu-arm",
    "fmu-source",
];
/// The crates that may depend on the orchestrator (the paper runs through it; the Python package
/// wraps it; xtask drives it).
const ORCHESTRATOR_USERS: [&str; 3] = ["paper", "hydroarm-py", "xtask"];

/// Which workspace crates each crate may depend on (normal and build dependencies).
pub const ALLOWED: &[(&str, &[&str])] = &[
    ("fmi2-sys", &[]),
    ("model-description", &[]),
    ("fmi2-export", &["fmi2-sys", "model-description"]),
    ("fmi2-import", &["fmi2-sys", "model-description"]),
    ("ode", &[]),
    ("robot-model", &[]),
    // The parameters as FMI variables, and the FMU-state record of a simulator (ode's counters).
    ("robot-fmi", &["fmi2-export", "robot-model", "ode"]),
    (
        "fmu-plant",
        &["fmi2-export", "robot-fmi", "robot-model", "ode"],
    ),
    (
        "fmu-controller",
        &["fmi2-export", "robot-fmi", "robot-model", "ode"],
    ),
    // The plant split at its power bond: the hydraulic drive and the arm, each its own FMU.
    (
        "fmu-drive",
        &["fmi2-export", "robot-fmi", "robot-model", "ode"],
    ),
    (
        "fmu-arm",
        &["fmi2-export", "robot-fmi", "robot-model", "ode"],
    ),
    // The open-loop benchmark's voltages: a function of time, no physics.
    ("fmu-source", &["fmi2-export"]),
    // The shared-memory link knows nothing of FMI: bytes between two processes.
    ("shm-channel", &[]),
    (
        "orchestrator",
        &[
            "fmi2-sys",
            "fmi2-import",
            "model-description",
            "shm-channel",
        ],
    ),
    (
        "paper",
        &["orchestrator", "fmi2-import", "model-description"],
    ),
    // The Python package (`python/`): the orchestrator behind a PyO3 module, and the model
    // description types it hands to Python.
    ("hydroarm-py", &["orchestrator", "model-description"]),
    ("xtask", &[]),
];

/// Test-only dependencies beyond [`ALLOWED`] (none today).
pub const DEV_ONLY: &[(&str, &[&str])] = &[];

/// The kind of a dependency, as `cargo metadata` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Normal,
    Dev,
    Build,
}

impl Kind {
    fn section(self) -> &'static str {
        match self {
            Kind::Normal => "dependencies",
            Kind::Dev => "dev-dependencies",
            Kind::Build => "build-dependencies",
        }
    }
}

/// A build target of a crate (what `cargo metadata` lists under `targets`).
#[derive(Debug, Clone)]
pub struct Target {
    /// `lib`, `bin`, `cdylib`, `rlib`, `test`, `bench`, `example`, `custom-build`, ...
    pub kinds: Vec<String>,
    /// The crate root, relative to the repository root.
    pub src_path: String,
}

impl Target {
    /// A library or binary (code that ships), as opposed to tests, benches, examples, build scripts.
    pub fn ships(&self) -> bool {
        self.kinds.iter().any(|k| {
            matches!(
                k.as_str(),
                "lib" | "rlib" | "cdylib" | "dylib" | "staticlib" | "bin" | "proc-macro"
            )
        })
    }
}

/// A workspace member, with what the checks need.
#[derive(Debug, Clone)]
pub struct Member {
    pub name: String,
    /// The crate's directory relative to the root (`modelDescription` for `model-description`).
    pub dir: String,
    /// `<dir>/Cargo.toml`.
    pub manifest: String,
    pub manifest_text: String,
    /// Dependencies on other workspace members.
    pub deps: Vec<(String, Kind)>,
    pub targets: Vec<Target>,
    /// `rust_version` as cargo resolved it (None: not declared).
    pub rust_version: Option<String>,
}

fn relative(path: &str, root: &Path) -> String {
    Path::new(path)
        .strip_prefix(root)
        .map(|p| p.to_string_lossy().into_owned())
        .unwrap_or_else(|_| path.to_string())
}

/// The workspace members from `cargo metadata --format-version 1`.
pub fn members(metadata: &Value, root: &Path) -> Result<Vec<Member>> {
    let ids: Vec<&str> = metadata["workspace_members"]
        .as_array()
        .context("cargo metadata: no workspace_members")?
        .iter()
        .filter_map(Value::as_str)
        .collect();
    let packages = metadata["packages"]
        .as_array()
        .context("cargo metadata: no packages")?;
    let in_workspace: Vec<&Value> = packages
        .iter()
        .filter(|p| p["id"].as_str().is_some_and(|id| ids.contains(&id)))
        .collect();
    let names: Vec<&str> = in_workspace
        .iter()
        .filter_map(|p| p["name"].as_str())
        .collect();
    let mut members = Vec::new();
    for p in &in_workspace {
        let name = p["name"].as_str().context("package without a name")?;
        let manifest = relative(
            p["manifest_path"]
                .as_str()
                .context("package without a manifest_path")?,
            root,
        );
        let manifest_text = std::fs::read_to_string(root.join(&manifest))
            .with_context(|| format!("cannot read {manifest}"))?;
        let dir = Path::new(&manifest)
            .parent()
            .map(|d| d.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut deps = Vec::new();
        for d in p["dependencies"].as_array().into_iter().flatten() {
            let Some(to) = d["name"].as_str() else {
                continue;
            };
            if d["path"].is_null() || !names.contains(&to) || to == name {
                continue;
            }
            let kind = match d["kind"].as_str() {
                Some("dev") => Kind::Dev,
                Some("build") => Kind::Build,
                _ => Kind::Normal,
            };
            deps.push((to.to_string(), kind));
        }
        let targets = p["targets"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|t| Target {
                kinds: t["kind"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(Value::as_str)
                    .map(str::to_string)
                    .collect(),
                src_path: relative(t["src_path"].as_str().unwrap_or_default(), root),
            })
            .collect();
        members.push(Member {
            name: name.to_string(),
            dir,
            manifest,
            manifest_text,
            deps,
            targets,
            rust_version: p["rust_version"].as_str().map(str::to_string),
        });
    }
    members.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(members)
}

fn lookup<'a>(table: &'a [(&str, &[&str])], name: &str) -> Option<&'a [&'a str]> {
    table.iter().find(|(n, _)| *n == name).map(|(_, to)| *to)
}

/// Why the edge `from -> to` breaks an invariant of ARCHITECTURE.md, if it does.
pub fn invariant_broken(from: &str, to: &str) -> Option<&'static str> {
    let fmi = !PHYSICS.contains(&to) && to != "xtask" && to != "paper";
    if PHYSICS.contains(&from) && fmi {
        return Some("physics (robot-model, ode) knows nothing of FMI");
    }
    if MODELS.contains(&from) && MODELS.contains(&to) {
        return Some(
            "no model crate depends on another (its cdylib would carry two sets of fmi2* symbols)",
        );
    }
    if MODELS.contains(&from) && matches!(to, "fmi2-import" | "orchestrator" | "paper") {
        return Some("a model crate knows FMI only through fmi2-export");
    }
    if from == "orchestrator" && (MODELS.contains(&to) || matches!(to, "fmi2-export" | "robot-fmi"))
    {
        return Some(
            "the orchestrator knows FMUs only through fmi2-import and never links a model crate",
        );
    }
    if to == "orchestrator" && !ORCHESTRATOR_USERS.contains(&from) {
        return Some("only paper, hydroarm-py and xtask depend on the orchestrator");
    }
    None
}

/// The line of `manifest` that declares the dependency `dep` in the section of `kind`.
fn dependency_line(manifest: &str, dep: &str, kind: Kind) -> usize {
    let section = kind.section();
    let mut current = String::new();
    for (i, line) in manifest.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            current = t.trim_matches(|c| c == '[' || c == ']').to_string();
            if current == format!("{section}.{dep}")
                || current.ends_with(&format!(".{section}.{dep}"))
            {
                return i + 1;
            }
            continue;
        }
        let in_section = current == section || current.ends_with(&format!(".{section}"));
        let key = t.split(['=', '.', ' ']).next().unwrap_or_default();
        if in_section && key == dep {
            return i + 1;
        }
    }
    1
}

/// Checks every edge between workspace members.
pub fn check(members: &[Member]) -> Vec<Problem> {
    let mut problems = Vec::new();
    for m in members {
        let Some(allowed) = lookup(ALLOWED, &m.name) else {
            problems.push(Problem::new(
                &m.manifest,
                1,
                RULE,
                format!(
                    "crate `{}` is not in the dependency table (ALLOWED in xtask/src/tidy/deps.rs); add it there and to ARCHITECTURE.md",
                    m.name
                ),
            ));
            continue;
        };
        let dev_only = lookup(DEV_ONLY, &m.name).unwrap_or(&[]);
        for (to, kind) in &m.deps {
            let line = dependency_line(&m.manifest_text, to, *kind);
            if let Some(why) = invariant_broken(&m.name, to) {
                problems.push(Problem::new(
                    &m.manifest,
                    line,
                    RULE,
                    format!("{} -> {to} ({}): {why}", m.name, kind.section()),
                ));
                continue;
            }
            let ok = allowed.contains(&to.as_str())
                || (*kind == Kind::Dev && dev_only.contains(&to.as_str()));
            if !ok {
                problems.push(Problem::new(
                    &m.manifest,
                    line,
                    RULE,
                    format!(
                        "{} -> {to} ({}) is not an allowed edge; if it is intended, add it to {} in xtask/src/tidy/deps.rs and describe it in ARCHITECTURE.md",
                        m.name,
                        kind.section(),
                        if *kind == Kind::Dev { "DEV_ONLY" } else { "ALLOWED" }
                    ),
                ));
            }
        }
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::*;

    fn member(name: &str, manifest_text: &str, deps: &[(&str, Kind)]) -> Member {
        Member {
            name: name.into(),
            dir: name.into(),
            manifest: format!("{name}/Cargo.toml"),
            manifest_text: manifest_text.into(),
            deps: deps.iter().map(|(d, k)| (d.to_string(), *k)).collect(),
            targets: Vec::new(),
            rust_version: None,
        }
    }

    #[test]
    fn the_table_satisfies_the_invariants() {
        for (from, tos) in ALLOWED.iter().chain(DEV_ONLY) {
            for to in *tos {
                assert_eq!(invariant_broken(from, to), None, "{from} -> {to}");
            }
        }
    }

    #[test]
    fn the_invariants_reject_the_edges_architecture_md_forbids() {
        assert!(invariant_broken("robot-model", "fmi2-export").is_some());
        assert!(invariant_broken("ode", "model-description").is_some());
        assert!(invariant_broken("ode", "robot-model").is_none());
        assert!(invariant_broken("fmu-plant", "fmu-controller").is_some());
        assert!(invariant_broken("fmu-controller", "fmi2-import").is_some());
        assert!(invariant_broken("fmu-plant", "orchestrator").is_some());
        assert!(invariant_broken("orchestrator", "fmu-plant").is_some());
        assert!(invariant_broken("fmi2-export", "orchestrator").is_some());
        assert!(invariant_broken("paper", "orchestrator").is_none());
    }

    #[test]
    fn allowed_edges_pass_and_others_are_reported_at_their_line() {
        let manifest = "[package]\nname = \"fmu-plant\"\n\n[dependencies]\nfmi2-export = { workspace = true }\nfmi2-import.workspace = true\n\n[dev-dependencies]\nfmu-controller = { path = \"../fmu-controller\" }\n";
        let good = member(
            "fmu-plant",
            manifest,
            &[("fmi2-export", Kind::Normal), ("ode", Kind::Dev)],
        );
        assert_eq!(check(&[good]), vec![]);

        let bad = member(
            "fmu-plant",
            manifest,
            &[("fmi2-import", Kind::Normal), ("fmu-controller", Kind::Dev)],
        );
        let problems = check(&[bad]);
        assert_eq!(problems.len(), 2, "{problems:?}");
        assert_eq!(
            (problems[0].file.as_str(), problems[0].line),
            ("fmu-plant/Cargo.toml", 6)
        );
        assert!(problems[0].message.contains("fmi2-export"));
        assert_eq!(problems[1].line, 9);
        assert!(problems[1].message.contains("two sets of fmi2* symbols"));
    }

    #[test]
    fn an_edge_outside_the_table_and_an_unknown_crate_are_errors() {
        // Not an invariant, but not in the table: fmu-source may not use ode.
        let p = check(&[member(
            "fmu-source",
            "[dependencies]\node = \"*\"\n",
            &[("ode", Kind::Normal)],
        )]);
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].line, 2);
        assert!(p[0].message.contains("not an allowed edge"));
        let p = check(&[member("newcomer", "", &[])]);
        assert_eq!(p.len(), 1);
        assert!(p[0].message.contains("not in the dependency table"));
    }

    #[test]
    fn dependency_lines_in_table_form_and_target_sections() {
        let text = "[dependencies.ode]\nversion = \"1\"\n[target.'cfg(unix)'.dev-dependencies]\nrobot-model = \"1\"\n";
        assert_eq!(dependency_line(text, "ode", Kind::Normal), 1);
        assert_eq!(dependency_line(text, "robot-model", Kind::Dev), 4);
        assert_eq!(dependency_line(text, "robot-model", Kind::Normal), 1);
    }
}
