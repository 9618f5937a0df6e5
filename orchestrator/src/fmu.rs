//! One `.fmu` file, opened once and shared by all components that use it: the unpacked archive,
//! the parsed and checked model description, the loaded library and a name index.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use fmi2_import::fmi3::{Fmi3Library, Route, Routes, ValueKind};
use fmi2_import::{ExtractLimits, ExtractedFmu, Fmi2Library, LogSink, fmi2Status};
use model_description::fmi3::{ScalarView, is_fmi3};
use model_description::{
    BaseType, Causality, LocatedProblem, ModelDescription, ScalarVariable, Variability,
};

use crate::error::FmuError;
use crate::spec::{ComponentSpec, ExperimentSpec, Origin, Placement, SystemSpec, instance_name};

/// What the orchestrator needs to know about a variable to call the FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VariableInfo {
    /// 0-based position in `<ModelVariables>` (the ScalarVariable index minus one).
    pub index: usize,
    /// Value reference.
    pub vr: u32,
    /// Base type used for get/set.
    pub base_type: BaseType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
}

/// An opened FMU: unpacked, its description checked (FMI 2.0, Co-Simulation), its
/// `binaries/linux64/<modelIdentifier>.so` loaded.
///
/// The unpacked directory lives as long as this value, and every [`Slave`](crate::Slave) holds an
/// `Arc` of it, so the FMU's resources stay on disk while any instance exists.
pub struct Fmu {
    path: PathBuf,
    /// What messages call it (see [`Fmu::shown`]).
    shown: PathBuf,
    description: ModelDescription,
    model_identifier: String,
    /// Built once; used only while a system is built, never per step.
    by_name: HashMap<String, VariableInfo>,
    /// Loaded by [`Fmu::open`], or on first use after [`Fmu::open_unloaded`] (an FMU whose
    /// instances all run in host processes is never loaded into the master).
    library: OnceLock<Arc<Fmi2Library>>,
    /// The FMI 3.0 parts, for an FMU whose `fmiVersion` is 3.0 (then `description` is its
    /// scalar view and `library` stays empty).
    fmi3: Option<Fmi3Parts>,
    /// Shared with the copies of a once-per-process FMU, which use its `resources/`.
    extracted: Arc<ExtractedFmu>,
    /// For an FMU that declares `canBeInstantiatedOnlyOncePerProcess`: whether an instance in
    /// this process holds its library (see [`Fmu::claim`]).
    claimed: AtomicBool,
    /// What its modelDescription.xml breaks without being refused (see [`Fmu::warnings`]).
    warnings: Vec<LocatedProblem>,
}

/// The one in-process instance an FMU that declares `canBeInstantiatedOnlyOncePerProcess`
/// allows its library, held by the component that runs it; released when dropped (after the
/// instance is freed: it is declared after the slave in `Component`).
#[derive(Debug)]
pub(crate) struct InstanceClaim(Arc<Fmu>);

impl Drop for InstanceClaim {
    fn drop(&mut self) {
        // After a fatal call the instance is never freed (the standard forbids it), so the
        // library stays taken: later instances run from copies.
        if self.0.library_is_fatal() {
            return;
        }
        self.0.claimed.store(false, Ordering::Release);
    }
}

/// What an FMI 3.0 FMU has beyond its scalar view.
struct Fmi3Parts {
    view: ScalarView,
    /// Scalar-view value reference → FMI 3.0 call, shared by all instances.
    routes: Arc<Routes>,
    library: OnceLock<Arc<Fmi3Library>>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .field("model", &self.description.model_name)
            .finish_non_exhaustive()
    }
}

/// The model description of the FMU at `path`, read from the archive without unpacking it or
/// loading any binary (for `info` and the Python package's `read_model_description`). The
/// description is checked: a file that breaks an FMI 2.0 rule a master cannot work around is
/// refused with the line and the FMI 2.0 section (`ModelDescription::from_xml_checked`).
/// An FMI 3.0 FMU gives its scalar view (see [`read_model`]).
pub fn read_model_description(path: &Path) -> Result<ModelDescription, FmuError> {
    let xml = fmi2_import::read_model_description_xml(path, &ExtractLimits::default())?;
    parse_model(path, &xml).map(|parsed| parsed.description)
}

/// Memory the model-description reader takes per byte of XML (measured: 140 MB of XML, 2.27 GB),
/// rounded up.
const XML_MEMORY_FACTOR: u64 = 20;

/// Whether reading `len` bytes of XML fits in `available` bytes of memory (unknown: yes).
fn xml_fits(len: usize, available: Option<u64>) -> Result<(), String> {
    let needed = (len as u64).saturating_mul(XML_MEMORY_FACTOR);
    match available {
        Some(available) if needed > available => Err(format!(
            "its modelDescription.xml has {}; reading it takes about {}, more than the {} this \
             machine has available",
            crate::error::Bytes(len as u64),
            crate::error::Bytes(needed),
            crate::error::Bytes(available)
        )),
        _ => Ok(()),
    }
}

/// A checked model description: the FMI 2.0 one (an FMI 3.0 FMU's scalar view), the view, and
/// the warnings the file was not refused for, in file order.
struct Parsed {
    description: ModelDescription,
    view: Option<ScalarView>,
    warnings: Vec<LocatedProblem>,
}

/// The FMU at `path` unpacked, with its description: for either FMI version, an FMI 2.0
/// description as it is, an FMI 3.0 one as its scalar view (`model_description::fmi3::ScalarView`,
/// returned too), chosen by the `fmiVersion` attribute. An FMI 3.0 feature this master does not
/// support (clocks, `needsExecutionTool`, no `<CoSimulation>`) is refused with its line; Binary
/// variables and String arrays are left out of the view.
pub fn read_model(
    path: &Path,
) -> Result<(ExtractedFmu, ModelDescription, Option<ScalarView>), FmuError> {
    let (extracted, parsed) = read_parsed(path)?;
    Ok((extracted, parsed.description, parsed.view))
}

fn read_parsed(path: &Path) -> Result<(ExtractedFmu, Parsed), FmuError> {
    let extracted = ExtractedFmu::extract(path, &ExtractLimits::default())?;
    let xml = extracted.model_description_xml()?;
    let parsed = parse_model(path, &xml)?;
    Ok((extracted, parsed))
}

/// What `info` shows of the FMU at `path`: [`read_model`]'s, except that an FMI 3.0 FMU this
/// master cannot run (no `<CoSimulation>`, clocks, `needsExecutionTool`) is described too, with
/// the reason it cannot run (the error `run` gives, with the line).
pub(crate) fn read_model_for_info(path: &Path) -> Result<ForInfo, FmuError> {
    let extracted = ExtractedFmu::extract(path, &ExtractLimits::default())?;
    let xml = extracted.model_description_xml()?;
    if !is_fmi3(&xml) {
        let parsed = parse_model(path, &xml)?;
        return Ok(ForInfo {
            extracted,
            description: parsed.description,
            view: parsed.view,
            refusal: None,
            warnings: parsed.warnings,
        });
    }
    let (view, refusal) =
        ScalarView::describe_xml(&xml).map_err(|source| FmuError::ModelDescription {
            fmu: path.to_path_buf(),
            source,
        })?;
    Ok(ForInfo {
        extracted,
        description: view.description.clone(),
        warnings: view.warnings.clone(),
        view: Some(view),
        refusal: refusal.map(|e| e.to_string()),
    })
}

/// What [`read_model_for_info`] returns.
pub(crate) struct ForInfo {
    pub(crate) extracted: ExtractedFmu,
    pub(crate) description: ModelDescription,
    pub(crate) view: Option<ScalarView>,
    /// Why `run` refuses the FMU, if it does.
    pub(crate) refusal: Option<String>,
    pub(crate) warnings: Vec<LocatedProblem>,
}

/// `xml` of the FMU at `path` parsed and checked, as [`read_model`] describes.
fn parse_model(path: &Path, xml: &str) -> Result<Parsed, FmuError> {
    let located = |source| FmuError::ModelDescription {
        fmu: path.to_path_buf(),
        source,
    };
    // The reader's tree takes about 16 bytes per byte of XML: a 484 MB file (under the unpack
    // limit) made the allocator abort the process. Refused when it cannot fit.
    xml_fits(xml.len(), crate::memory::available()).map_err(|reason| FmuError::Unsupported {
        fmu: path.to_path_buf(),
        reason,
    })?;
    if is_fmi3(xml) {
        let view = ScalarView::from_xml_checked(xml).map_err(located)?;
        return Ok(Parsed {
            description: view.description.clone(),
            warnings: view.warnings.clone(),
            view: Some(view),
        });
    }
    let (description, warnings) =
        ModelDescription::from_xml_checked_with_warnings(xml).map_err(located)?;
    Ok(Parsed {
        description,
        view: None,
        warnings,
    })
}

/// The routing table of an FMI 3.0 scalar view, for `fmi2_import::fmi3::Fmi3Instance`.
pub(crate) fn routes_of(view: &ScalarView, path: &Path) -> Result<Routes, FmuError> {
    let entries = view
        .description
        .model_variables
        .iter()
        .zip(&view.elements)
        .map(|(variable, element)| {
            let kind = ValueKind::from_name(element.fmi3_type.name()).ok_or_else(|| {
                FmuError::Unsupported {
                    fmu: path.to_path_buf(),
                    reason: format!(
                        "{} variable `{}` cannot be exchanged",
                        element.fmi3_type.name(),
                        variable.name
                    ),
                }
            })?;
            Ok((
                variable.value_reference,
                Route {
                    kind,
                    vr: element.value_reference,
                    element: element.element,
                    len: element.len,
                    name: variable.name.as_str().into(),
                },
            ))
        })
        .collect::<Result<Vec<_>, FmuError>>()?;
    Routes::new(entries).map_err(|reason| FmuError::Unsupported {
        fmu: path.to_path_buf(),
        reason,
    })
}

/// A system of one component, the FMU at `path`, named by [`instance_name`], with the FMU's
/// default experiment; its binary is not loaded.
///
/// [`instance_name`]: crate::spec::instance_name
pub fn single_fmu_system(path: &Path) -> Result<SystemSpec, FmuError> {
    let description = read_model_description(path)?;
    let name = instance_name(path);
    let experiment = description
        .default_experiment
        .map(|d| ExperimentSpec {
            start_time: d.start_time,
            stop_time: d.stop_time,
            step_size: d.step_size,
            algorithm: None,
        })
        .unwrap_or_default();
    Ok(SystemSpec {
        name: name.clone(),
        components: vec![ComponentSpec {
            name,
            source: path.to_path_buf(),
            shown_as: None,
            parameters: Vec::new(),
            decimation: 1,
            origin: Origin::default(),
            placement: Placement::InProcess,
        }],
        connections: Vec::new(),
        experiment,
        coupling: None,
    })
}

impl Fmu {
    /// Opens an FMI 2.0 or 3.0 FMU for co-simulation (the version from `fmiVersion`). Errors
    /// name the file: unreadable or unsafe archive, malformed XML, FMI 1.0, an unsupported FMI
    /// 3.0 feature, no `<CoSimulation>`, no Linux binary (`binaries/linux64/` for 2.0,
    /// `binaries/x86_64-linux/` for 3.0), a library that does not load or reports another
    /// version.
    pub fn open(path: &Path) -> Result<Arc<Fmu>, FmuError> {
        let fmu = Self::open_unloaded(path)?;
        fmu.load()?;
        Ok(fmu)
    }

    /// Opens an FMU as [`open`](Self::open) does but loads its library only when an in-process
    /// instance needs it ([`library`](Self::library)): the master of isolated components never
    /// runs the FMU's code.
    pub fn open_unloaded(path: &Path) -> Result<Arc<Fmu>, FmuError> {
        Self::open_unloaded_as(path, None)
    }

    /// [`open_unloaded`](Self::open_unloaded), named `shown` in messages (an FMU unpacked from an
    /// `.ssp`: `archive.ssp!/resources/X.fmu`, not its temporary path).
    pub fn open_unloaded_as(path: &Path, shown: Option<&str>) -> Result<Arc<Fmu>, FmuError> {
        let shown = shown.map_or_else(|| path.to_path_buf(), PathBuf::from);
        let (extracted, parsed) = read_parsed(path).map_err(|error| error.shown_as(&shown))?;
        let Parsed {
            description,
            view,
            warnings,
        } = parsed;
        let unsupported = |reason: String| FmuError::Unsupported {
            fmu: shown.clone(),
            reason,
        };
        let Some(co_simulation) = &description.co_simulation else {
            return Err(unsupported(
                "no <CoSimulation> element (a Model Exchange only FMU); this master runs \
                 Co-Simulation FMUs"
                    .to_owned(),
            ));
        };
        let model_identifier = co_simulation.model_identifier.clone();
        let platform = if view.is_some() {
            "x86_64-linux"
        } else {
            "linux64"
        };
        if let Some(problem) = extracted.binary_problem(platform, &model_identifier) {
            return Err(unsupported(format!("no loadable binary: {problem}")));
        }
        let by_name = index_variables(&description);
        let fmi3 = match view {
            None => None,
            Some(view) => Some(Fmi3Parts {
                routes: Arc::new(routes_of(&view, &shown)?),
                view,
                library: OnceLock::new(),
            }),
        };
        Ok(Arc::new(Fmu {
            path: path.to_path_buf(),
            shown,
            description,
            model_identifier,
            by_name,
            library: OnceLock::new(),
            fmi3,
            extracted: Arc::new(extracted),
            claimed: AtomicBool::new(false),
            warnings,
        }))
    }

    /// What its modelDescription.xml breaks without being refused (a `modelIdentifier` that is
    /// no C identifier, a non-positive default `stepSize`, dependencies that disagree with
    /// their kinds, ...): each with its line and column and the rule, in file order. The CLI
    /// prints them when a run opens the FMU, and `info` lists them.
    pub fn warnings(&self) -> &[LocatedProblem] {
        &self.warnings
    }

    /// Another opening of this FMU for an in-process instance that cannot share its library
    /// (it [`once_per_process`](Self::once_per_process) and the library is claimed): a copy of
    /// its `binaries/` to load anew, with the description, routing and `resources/` of this one.
    pub fn open_copy(&self) -> Result<Arc<Fmu>, FmuError> {
        let extracted = ExtractedFmu::binaries_copy(&self.extracted)?;
        Ok(Arc::new(Fmu {
            path: self.path.clone(),
            shown: self.shown.clone(),
            description: self.description.clone(),
            model_identifier: self.model_identifier.clone(),
            by_name: self.by_name.clone(),
            library: OnceLock::new(),
            fmi3: self.fmi3.as_ref().map(|parts| Fmi3Parts {
                view: parts.view.clone(),
                routes: Arc::clone(&parts.routes),
                library: OnceLock::new(),
            }),
            extracted: Arc::new(extracted),
            claimed: AtomicBool::new(false),
            warnings: self.warnings.clone(),
        }))
    }

    /// Whether its loaded library (FMI 2.0 or 3.0) saw a fatal call.
    fn library_is_fatal(&self) -> bool {
        self.library.get().is_some_and(|l| l.is_fatal())
            || self
                .fmi3
                .as_ref()
                .and_then(|f| f.library.get())
                .is_some_and(|l| l.is_fatal())
    }

    /// Whether the FMU declares `canBeInstantiatedOnlyOncePerProcess`: its library holds the
    /// state of one instance, so a second in-process instance needs a copy of its own.
    pub fn once_per_process(&self) -> bool {
        self.description
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process)
    }

    /// Claims the one in-process instance of an FMU that [`once_per_process`]; `None` while
    /// another instance in this process (of any system or thread) holds it.
    ///
    /// [`once_per_process`]: Self::once_per_process
    pub(crate) fn claim(self: &Arc<Self>) -> Option<InstanceClaim> {
        self.claimed
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Acquire)
            .ok()
            .map(|_| InstanceClaim(Arc::clone(self)))
    }

    /// The `.fmu` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What messages call the FMU: its [`path`](Self::path), or `archive.ssp!/resources/X.fmu`
    /// for one unpacked from an archive ([`ComponentSpec::shown_as`](crate::spec::ComponentSpec)).
    pub fn shown(&self) -> &Path {
        &self.shown
    }

    /// The parsed model description.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// `CoSimulation/@modelIdentifier`.
    pub fn model_identifier(&self) -> &str {
        &self.model_identifier
    }

    /// Whether this is an FMI 3.0 FMU (its [`description`](Self::description) is the scalar
    /// view).
    pub fn is_fmi3(&self) -> bool {
        self.fmi3.is_some()
    }

    /// The FMI 3.0 description with its scalar view, for an FMI 3.0 FMU.
    pub fn fmi3_view(&self) -> Option<&ScalarView> {
        self.fmi3.as_ref().map(|parts| &parts.view)
    }

    /// The routing table of an FMI 3.0 FMU's scalar view.
    pub fn fmi3_routes(&self) -> Option<&Arc<Routes>> {
        self.fmi3.as_ref().map(|parts| &parts.routes)
    }

    /// Loads the library of whichever FMI version the FMU is (see [`library`](Self::library)
    /// and [`fmi3_library`](Self::fmi3_library)).
    pub fn load(&self) -> Result<(), FmuError> {
        if self.is_fmi3() {
            self.fmi3_library().map(|_| ())
        } else {
            self.library().map(|_| ())
        }
    }

    /// The loaded FMI 3.0 library of an FMI 3.0 FMU, loaded now if it is not yet: a library
    /// that does not load or does not report FMI 3.0 is an error naming the file.
    pub fn fmi3_library(&self) -> Result<&Arc<Fmi3Library>, FmuError> {
        let Some(parts) = &self.fmi3 else {
            return Err(FmuError::Unsupported {
                fmu: self.shown.clone(),
                reason: "not an FMI 3.0 FMU".to_owned(),
            });
        };
        if let Some(library) = parts.library.get() {
            return Ok(library);
        }
        let library = Fmi3Library::load_from_fmu(&self.extracted, &self.model_identifier)
            .map_err(FmuError::Load)?;
        let version = library.version();
        if !version.starts_with("3.") {
            return Err(FmuError::Unsupported {
                fmu: self.shown.clone(),
                reason: format!("fmi3GetVersion() returned \"{version}\", expected \"3.0\""),
            });
        }
        Ok(parts.library.get_or_init(|| Arc::new(library)))
    }

    /// The `resourcePath` of FMI 3.0: the unpacked `resources/` directory with a trailing slash.
    pub fn resources_path(&self) -> String {
        self.extracted.resources_path()
    }

    /// The loaded library (shared by all in-process instances), loaded now if it is not yet: a
    /// library that does not load or does not report FMI 2.0 is an error naming the file. An
    /// FMI 3.0 FMU has none (see [`fmi3_library`](Self::fmi3_library)).
    pub fn library(&self) -> Result<&Arc<Fmi2Library>, FmuError> {
        if self.is_fmi3() {
            return Err(FmuError::Unsupported {
                fmu: self.shown.clone(),
                reason: "an FMI 3.0 FMU has no FMI 2.0 library".to_owned(),
            });
        }
        if let Some(library) = self.library.get() {
            return Ok(library);
        }
        let library = Fmi2Library::load_from_fmu(&self.extracted, &self.model_identifier)
            .map_err(FmuError::Load)?;
        let version = library.version();
        if !version.starts_with("2.") {
            return Err(FmuError::Unsupported {
                fmu: self.shown.clone(),
                reason: format!("fmi2GetVersion() returned \"{version}\", expected \"2.0\""),
            });
        }
        // Two threads loading at once both get the one that was stored first (dlopen of the
        // same file returns the same handle anyway).
        Ok(self.library.get_or_init(|| Arc::new(library)))
    }

    /// The temporary directory the archive is unpacked in (removed when the last user of this
    /// FMU is dropped).
    pub fn unpacked_dir(&self) -> &Path {
        self.extracted.dir()
    }

    /// The `fmuResourceLocation` URI of the unpacked `resources/` directory.
    pub fn resources_uri(&self) -> String {
        self.extracted.resources_uri()
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<VariableInfo> {
        self.by_name.get(name).copied()
    }

    /// Every variable with its info, in declaration order.
    pub fn variables(&self) -> impl Iterator<Item = (&ScalarVariable, VariableInfo)> {
        self.description
            .model_variables
            .iter()
            .enumerate()
            .map(|(index, variable)| (variable, info(index, variable)))
    }

    /// What follows "has no variable `name`": why the FMI 3.0 variable of that name is left
    /// out of the scalar view, or the closest names there are.
    pub(crate) fn missing_variable_hint(&self, name: &str) -> String {
        if let Some((variable, reason)) = self.fmi3_view().and_then(|v| v.left_out_named(name)) {
            return format!(
                "; it is {reason} (FMI 3.0 valueReference {})",
                variable.value_reference
            );
        }
        crate::system::builder::hint(name, self.variables().map(|(v, _)| v.name.clone()))
    }

    /// Why the variable at `index` (0-based, as in [`Fmu::description`]) cannot be given a
    /// value before initialization; see `system::builder::settable`, plus FMI 3.0's structural
    /// parameters, which only Configuration Mode may change and this importer never enters.
    pub(crate) fn settable(&self, index: usize) -> Result<(), String> {
        if self
            .fmi3_view()
            .and_then(|view| view.variable_of(index))
            .is_some_and(|v| v.structural_parameter)
        {
            return Err(
                "it is an FMI 3.0 structural parameter, which can only be changed in \
                        Configuration Mode; this importer does not enter it, so the FMU keeps \
                        its start value (and the arrays it sizes keep their size)"
                    .to_owned(),
            );
        }
        crate::system::builder::settable(&self.description.model_variables[index])
    }

    /// The 0-based indices of the inputs `output` (0-based) depends on directly, from
    /// `<ModelStructure><Outputs>`: `dependencies=""` gives none; a missing attribute (or an
    /// output not listed) means every input.
    pub fn output_dependencies(&self, output: usize) -> Vec<usize> {
        let all_inputs = || {
            self.variables()
                .filter(|(_, info)| info.causality == Causality::Input)
                .map(|(_, info)| info.index)
                .collect()
        };
        let entry = self
            .description
            .model_structure
            .outputs
            .iter()
            .find(|unknown| usize::try_from(unknown.index).ok() == Some(output + 1));
        match entry.and_then(|unknown| unknown.dependencies.as_ref()) {
            None => all_inputs(),
            Some(list) => list
                .iter()
                .filter_map(|index| usize::try_from(*index).ok()?.checked_sub(1))
                .filter(|index| {
                    self.description
                        .model_variables
                        .get(*index)
                        .is_some_and(|v| v.causality == Causality::Input)
                })
                .collect(),
        }
    }
}

fn info(index: usize, variable: &ScalarVariable) -> VariableInfo {
    VariableInfo {
        index,
        vr: variable.value_reference,
        base_type: variable.value.base_type(),
        causality: variable.causality,
        variability: variable.variability,
    }
}

fn index_variables(description: &ModelDescription) -> HashMap<String, VariableInfo> {
    description
        .model_variables
        .iter()
        .enumerate()
        .map(|(index, variable)| (variable.name.clone(), info(index, variable)))
        .collect()
}

/// Which FMU messages reach standard error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Every message, including `fmi2OK` ones.
    All,
    /// Warnings and worse (the default).
    Warning,
    /// Errors and fatal errors only.
    Error,
    /// Nothing (error messages still reach the returned errors).
    Off,
}

/// The orchestrator's log: FMU messages as `[status] instance (category): message` lines on
/// standard error, filtered by level.
#[derive(Debug, Clone, Copy)]
pub struct StderrLog {
    /// Lowest level printed.
    pub level: LogLevel,
}

impl LogSink for StderrLog {
    fn log(&self, instance: &str, status: fmi2Status, category: &str, message: &str) {
        let level = match status {
            fmi2Status::fmi2OK | fmi2Status::fmi2Pending => LogLevel::All,
            fmi2Status::fmi2Warning | fmi2Status::fmi2Discard => LogLevel::Warning,
            _ => LogLevel::Error,
        };
        if level < self.level || self.level == LogLevel::Off {
            return;
        }
        crate::error::note(format_args!(
            "[{}] {instance} ({category}): {message}",
            status.name()
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::xml_fits;

    #[test]
    fn a_model_description_too_large_for_the_memory_is_refused_before_it_is_read() {
        assert_eq!(
            xml_fits(484 << 20, Some(4 << 30)).unwrap_err(),
            "its modelDescription.xml has 484.0 MiB; reading it takes about 9.5 GiB, more than \
             the 4.0 GiB this machine has available"
        );
        assert!(xml_fits(1 << 20, Some(4 << 30)).is_ok());
        assert!(xml_fits(484 << 20, None).is_ok(), "unknown memory: read");
    }
}
