//! The SSD reader: element tree -> [`SystemSpec`], with every reference checked.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Component as PathPart, Path, PathBuf};

use super::SspError;
use super::ssv::{self, Parameter, parse_real};
use super::xml::{self, Element};
use crate::remote::Placement;
use crate::spec::{
    ComponentSpec, ConnectionSpec, ExperimentSpec, Origin, ParameterSpec, SystemSpec,
};
use crate::{
    Algorithm, Bond, CouplingOptions, Extrapolation, IterationMethod, LoopSolver, StepControl,
};
use model_description::Unit;

/// Largest SSD or SSV file read (they are a few kilobytes in practice).
const MAX_DESCRIPTION_BYTES: u64 = 64 * 1024 * 1024;

/// The only component type an orchestrator of FMUs can run.
const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";
/// The only parameter binding type defined by SSP 1.0.
const PARAMETER_SET_TYPE: &str = "application/x-ssp-parameter-set";

/// Where the references of an SSD resolve to, and how files are named in messages.
pub(crate) struct Place {
    /// Absolute directory that relative references are resolved against.
    pub(crate) dir: PathBuf,
    /// `Some(archive)` when `dir` is an unpacked `.ssp`: references must stay inside `dir`, and
    /// files are named `archive!/entry` in messages.
    pub(crate) archive: Option<String>,
}

impl Place {
    /// Resolves the URI reference `uri` (given on `line` of `file`) to an absolute path and the
    /// name to use for it in messages.
    fn resolve(&self, uri: &str, file: &str, line: usize) -> Result<(PathBuf, String), SspError> {
        let err = |message: String| SspError::at(file, line, message);
        if uri.contains(['#', '?']) {
            return Err(err(format!(
                "`{uri}`: URI fragments and queries are not supported"
            )));
        }
        let path_part = if let Some(rest) = uri.strip_prefix("file://") {
            // `file:///abs/path` (empty authority) is the only file URI form accepted.
            if !rest.starts_with('/') {
                return Err(err(format!(
                    "`{uri}`: only file:///absolute/path URIs are supported"
                )));
            }
            rest
        } else if let Some(colon) = uri.find(':')
            && !uri[..colon].contains('/')
        {
            return Err(err(format!(
                "`{uri}`: URI scheme `{}` is not supported (use a relative path)",
                &uri[..colon]
            )));
        } else {
            uri
        };
        let decoded = percent_decode(path_part)
            .ok_or_else(|| err(format!("`{uri}`: invalid percent-encoding")))?;
        let relative = Path::new(&decoded);
        if self.archive.is_some()
            && (relative.is_absolute() || relative.components().any(|c| c == PathPart::ParentDir))
        {
            return Err(err(format!(
                "`{uri}` points outside the archive (absolute paths and `..` are not allowed in \
                 an .ssp)"
            )));
        }
        let resolved = self.dir.join(relative);
        let label = match &self.archive {
            Some(archive) => format!("{archive}!/{}", decoded.trim_start_matches("./")),
            None => resolved.display().to_string(),
        };
        Ok((resolved, label))
    }
}

/// Decodes `%XX` escapes; `None` if an escape is malformed or the result is not UTF-8.
fn percent_decode(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Reads a text file of at most [`MAX_DESCRIPTION_BYTES`]; `label` names it in errors.
pub(crate) fn read_text(path: &Path, label: &str) -> Result<String, SspError> {
    let io_err = |e: std::io::Error| SspError::at(label, 0, format!("cannot read: {e}"));
    // Not `File::open`: a FIFO given as the system file would block it for ever.
    let file = fmi2_import::open_regular(path).map_err(io_err)?;
    let mut bytes = Vec::new();
    file.take(MAX_DESCRIPTION_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io_err)?;
    if bytes.len() as u64 > MAX_DESCRIPTION_BYTES {
        return Err(SspError::at(
            label,
            0,
            format!("larger than {MAX_DESCRIPTION_BYTES} bytes"),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        SspError::at(
            label,
            0,
            format!(
                "not UTF-8 (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// Reads the `.ssd` at `path`. Component sources and `.ssv` files are resolved relative to its
/// directory; the sources in the result are absolute.
pub fn read_ssd(path: &Path) -> Result<SystemSpec, SspError> {
    let label = path.display().to_string();
    let absolute = std::path::absolute(path)
        .map_err(|e| SspError::at(&label, 0, format!("cannot resolve the path: {e}")))?;
    let dir = absolute
        .parent()
        .map_or_else(|| PathBuf::from("/"), Path::to_path_buf);
    let text = read_text(path, &label)?;
    parse_ssd(&text, &label, &Place { dir, archive: None })
}

/// A connector declared on a component.
struct Connector {
    kind: String,
    /// Local name of the type element (`Real`, `Integer`, ...), if one is given.
    ty: Option<String>,
    line: usize,
}

/// A component while the system is being read.
struct Draft {
    spec: ComponentSpec,
    connectors: HashMap<String, Connector>,
    /// `osp:StepSizeHint` value and its line.
    step_hint: Option<(f64, usize)>,
}

/// Turns the text of an SSD (named `file` in messages) into a system.
pub(crate) fn parse_ssd(text: &str, file: &str, place: &Place) -> Result<SystemSpec, SspError> {
    let root = xml::parse(text, file)?;
    if root.name != "SystemStructureDescription" {
        return Err(SspError::at(
            file,
            root.line,
            format!(
                "the root element is <{}>, expected <ssd:SystemStructureDescription>",
                root.name
            ),
        ));
    }
    ssv::check_version(&root, file, "SSP")?;
    let units = ssv::read_units(&root, file)?;
    let system = root.child("System").ok_or_else(|| {
        SspError::at(
            file,
            root.line,
            "<ssd:SystemStructureDescription> has no <ssd:System>".to_owned(),
        )
    })?;
    let name = root
        .attr("name")
        .or_else(|| system.attr("name"))
        .unwrap_or_default()
        .to_owned();

    let mut drafts: Vec<Draft> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    for element in system.child("Elements").map_or(&[][..], |e| &e.children) {
        match element.name.as_str() {
            "Component" => {
                let draft = read_component(element, file, place, &units)?;
                if let Some(&first) = index.get(&draft.spec.name) {
                    return Err(SspError::at(
                        file,
                        element.line,
                        format!(
                            "duplicate component name `{}` (first declared on line {})",
                            draft.spec.name, drafts[first].spec.origin.line
                        ),
                    ));
                }
                index.insert(draft.spec.name.clone(), drafts.len());
                drafts.push(draft);
            }
            "System" => {
                return Err(SspError::at(
                    file,
                    element.line,
                    "nested systems are not supported (flatten the system)".to_owned(),
                ));
            }
            "SignalDictionaryReference" => {
                return Err(SspError::at(
                    file,
                    element.line,
                    "signal dictionaries are not supported".to_owned(),
                ));
            }
            _ => {}
        }
    }
    if drafts.is_empty() {
        return Err(SspError::at(
            file,
            system.line,
            "the system declares no components".to_owned(),
        ));
    }

    // System-level bindings name `<component>.<variable>`. SSP 1.0 §5 (and 2.0): "bindings at a
    // system level take precedence over bindings at a sub-system or component level", so they
    // go after the component's own bindings, and a later value overrides.
    let mut system_parameters = Vec::new();
    read_bindings(system, file, place, &units, &mut system_parameters)?;
    let mut inherited: Vec<Vec<Parameter>> = drafts.iter().map(|_| Vec::new()).collect();
    for parameter in system_parameters {
        let full_name = &parameter.variable;
        let owner = drafts
            .iter()
            .enumerate()
            .filter(|(_, d)| {
                full_name
                    .strip_prefix(d.spec.name.as_str())
                    .is_some_and(|rest| rest.len() > 1 && rest.starts_with('.'))
            })
            .max_by_key(|(_, d)| d.spec.name.len())
            .map(|(i, d)| (i, d.spec.name.len()));
        let Some((owner, name_len)) = owner else {
            let own_connector = system
                .child("Connectors")
                .into_iter()
                .flat_map(|c| c.children_named("Connector"))
                .any(|c| c.attr("name") == Some(full_name.as_str()));
            let message = if own_connector {
                format!(
                    "system parameter `{full_name}` binds a connector of the system itself; \
                     system connectors are not supported (systems are flat: bind \
                     `<component>.<variable>`)"
                )
            } else {
                format!(
                    "system parameter `{full_name}` does not start with a component name \
                     followed by `.`"
                )
            };
            return Err(SspError {
                message,
                origin: parameter.origin,
            });
        };
        let variable = full_name[name_len + 1..].to_owned();
        inherited[owner].push(ParameterSpec {
            variable,
            ..parameter
        });
    }
    for (draft, mut parameters) in drafts.iter_mut().zip(inherited) {
        draft.spec.parameters.append(&mut parameters);
    }

    let connections = read_connections(system, file, &drafts, &index)?;
    let experiment = read_experiment(&root, system, file)?;
    apply_step_hints(&mut drafts, experiment.step_size, file)?;
    let coupling = read_coupling(system, file)?;

    Ok(SystemSpec {
        name,
        components: drafts.into_iter().map(|d| d.spec).collect(),
        connections,
        experiment,
        coupling,
    })
}

fn read_component(
    element: &Element,
    file: &str,
    place: &Place,
    units: &[Unit],
) -> Result<Draft, SspError> {
    let line = element.line;
    let err = |message: String| SspError::at(file, line, message);
    let name = element.required("name", file)?;
    if name.is_empty() {
        return Err(err("a component name must not be empty".to_owned()));
    }
    if let Some(ty) = element.attr("type")
        && ty.trim() != FMU_TYPE
    {
        return Err(err(format!(
            "component `{name}` has type `{ty}`; only FMUs ({FMU_TYPE}) are supported"
        )));
    }
    if element
        .attr("implementation")
        .is_some_and(|i| i.trim() == "ModelExchange")
    {
        return Err(err(format!(
            "component `{name}` asks for model exchange; only co-simulation is supported"
        )));
    }
    let uri = element.required("source", file)?;
    let (source, label) = place.resolve(uri, file, line)?;
    if !source.is_file() {
        return Err(err(format!(
            "component `{name}`: source file {label} {}",
            not_a_file(&source)
        )));
    }

    let mut connectors: HashMap<String, Connector> = HashMap::new();
    for connector in element
        .child("Connectors")
        .into_iter()
        .flat_map(|c| c.children_named("Connector"))
    {
        let connector_name = connector.required("name", file)?;
        let kind = connector.required("kind", file)?;
        let ty = connector
            .children
            .iter()
            .map(|c| c.name.as_str())
            .find(|n| {
                matches!(
                    *n,
                    "Real" | "Integer" | "Boolean" | "String" | "Enumeration" | "Binary"
                )
            })
            .map(str::to_owned);
        let previous = connectors.insert(
            connector_name.to_owned(),
            Connector {
                kind: kind.trim().to_owned(),
                ty,
                line: connector.line,
            },
        );
        if let Some(previous) = previous {
            return Err(SspError::at(
                file,
                connector.line,
                format!(
                    "component `{name}` declares connector `{connector_name}` twice (first on \
                     line {})",
                    previous.line
                ),
            ));
        }
    }

    let mut parameters = Vec::new();
    read_bindings(element, file, place, units, &mut parameters)?;

    let mut hints = osp_annotations(element)
        .into_iter()
        .flat_map(|a| a.children_named("StepSizeHint"));
    let first_hint = hints.next();
    if let Some(second) = hints.next() {
        return Err(SspError::at(
            file,
            second.line,
            format!("component `{name}` has a second StepSizeHint: give one"),
        ));
    }
    let step_hint = first_hint
        .map(|hint| -> Result<(f64, usize), SspError> {
            let value = parse_real(hint.required("value", file)?, file, hint.line)?;
            Ok((value, hint.line))
        })
        .transpose()?;

    Ok(Draft {
        spec: ComponentSpec {
            name: name.to_owned(),
            source,
            shown_as: place.archive.is_some().then_some(label),
            parameters,
            decimation: 1,
            origin: Origin {
                file: file.to_owned(),
                line,
            },
            placement: read_placement(element, file)?,
        },
        connectors,
        step_hint,
    })
}

/// The `ssc:Annotation` elements of `owner` whose type is `annotation_type`.
fn annotations<'a>(owner: &'a Element, annotation_type: &'a str) -> Vec<&'a Element> {
    owner
        .child("Annotations")
        .into_iter()
        .flat_map(|a| a.children_named("Annotation"))
        .filter(|a| a.attr("type").is_some_and(|t| t.trim() == annotation_type))
        .collect()
}

fn osp_annotations(owner: &Element) -> Vec<&Element> {
    annotations(owner, "com.opensimulationplatform")
}

/// Why `path`, which is not a regular file, cannot be read as one (a FIFO or a device would
/// block or stream for ever; a directory is a likely typo).
fn not_a_file(path: &Path) -> String {
    match std::fs::metadata(path) {
        Err(_) => "does not exist".to_owned(),
        Ok(meta) => format!("is {}", fmi2_import::what_it_is(&meta)),
    }
}

/// Appends the parameters of every `ssd:ParameterBinding` of `owner` to `out`.
/// `units`: the SSD's unit definitions, for the values of inline parameter sets.
fn read_bindings(
    owner: &Element,
    file: &str,
    place: &Place,
    units: &[Unit],
    out: &mut Vec<Parameter>,
) -> Result<(), SspError> {
    for binding in owner
        .child("ParameterBindings")
        .into_iter()
        .flat_map(|b| b.children_named("ParameterBinding"))
    {
        let line = binding.line;
        let err = |message: String| SspError::at(file, line, message);
        if let Some(ty) = binding.attr("type")
            && ty.trim() != PARAMETER_SET_TYPE
        {
            return Err(err(format!(
                "parameter binding type `{ty}` is not supported (only {PARAMETER_SET_TYPE})"
            )));
        }
        if binding.child("ParameterMapping").is_some() {
            return Err(err("parameter mappings are not supported".to_owned()));
        }
        if binding
            .attr("sourceBase")
            .is_some_and(|b| b.trim() == "component")
        {
            return Err(err(
                "sourceBase=\"component\" is not supported (sources must be relative to the SSD)"
                    .to_owned(),
            ));
        }
        let prefix = binding.attr("prefix").unwrap_or_default();
        let inline = binding.child("ParameterValues");
        let source = binding.attr("source");
        if source.is_none() && inline.is_none() {
            return Err(err(
                "parameter binding has neither a `source` nor <ssd:ParameterValues>".to_owned(),
            ));
        }
        if let Some(uri) = source {
            let (path, label) = place.resolve(uri, file, line)?;
            if !path.is_file() {
                return Err(err(format!("parameter file {label} {}", not_a_file(&path))));
            }
            let text = read_text(&path, &label)?;
            let set = xml::parse(&text, &label)?;
            // A separate file defines its own units (SSP: an .ssv is self-contained).
            ssv::read_parameter_set(&set, &label, prefix, &[], out)?;
        }
        if let Some(values) = inline {
            let set = values.children.first().ok_or_else(|| {
                SspError::at(
                    file,
                    values.line,
                    "<ssd:ParameterValues> holds no <ssv:ParameterSet>".to_owned(),
                )
            })?;
            ssv::read_parameter_set(set, file, prefix, units, out)?;
        }
    }
    Ok(())
}

fn read_connections(
    system: &Element,
    file: &str,
    drafts: &[Draft],
    index: &HashMap<String, usize>,
) -> Result<Vec<ConnectionSpec>, SspError> {
    let mut connections = Vec::new();
    // Each input may be driven by one connection: (component, connector) -> line.
    let mut fed: HashMap<(String, String), usize> = HashMap::new();
    for connection in system
        .child("Connections")
        .into_iter()
        .flat_map(|c| c.children_named("Connection"))
    {
        let line = connection.line;
        let err = |message: String| SspError::at(file, line, message);
        // OMSimulator writes startElement="" for a system connector.
        let element = |name: &str| connection.attr(name).filter(|e| !e.trim().is_empty());
        let (Some(start_element), Some(end_element)) =
            (element("startElement"), element("endElement"))
        else {
            return Err(err(
                "connections to the system's own connectors (no startElement or endElement) are \
                 not supported"
                    .to_owned(),
            ));
        };
        // Refused, not read past: without them the connection would pass values on changed.
        if let Some(transformation) = connection
            .children
            .iter()
            .find(|c| c.name.ends_with("Transformation"))
        {
            return Err(SspError::at(
                file,
                transformation.line,
                format!(
                    "connection transformations (<ssc:{}>) are not supported; the connection \
                     would pass its values on untransformed",
                    transformation.name
                ),
            ));
        }
        if connection
            .attr("suppressUnitConversion")
            .is_some_and(|v| matches!(v.trim(), "true" | "1"))
        {
            return Err(err(
                "suppressUnitConversion=\"true\" is not supported: this master converts a \
                 connection's value between the connectors' units"
                    .to_owned(),
            ));
        }
        let start_connector = connection.required("startConnector", file)?;
        let end_connector = connection.required("endConnector", file)?;
        let lookup = |element: &str, connector: &str, end: &str| {
            let draft = index
                .get(element)
                .map(|&i| &drafts[i])
                .ok_or_else(|| err(format!("connection {end} unknown component `{element}`")))?;
            draft.connectors.get(connector).ok_or_else(|| {
                err(format!(
                    "component `{element}` declares no connector `{connector}` (connectors \
                     used in connections must be declared in its <ssd:Connectors>)"
                ))
            })
        };
        let start = lookup(start_element, start_connector, "from")?;
        let end = lookup(end_element, end_connector, "to")?;
        // SSP: "start" and "end" do not denote the direction of the data flow; the kinds do.
        let (start_element, start_connector, start, end_element, end_connector, end) =
            if start.kind == "input" && end.kind == "output" {
                (
                    end_element,
                    end_connector,
                    end,
                    start_element,
                    start_connector,
                    start,
                )
            } else {
                (
                    start_element,
                    start_connector,
                    start,
                    end_element,
                    end_connector,
                    end,
                )
            };
        if start.kind == "input" && end.kind == "input" {
            return Err(err(format!(
                "connection joins two inputs, `{start_element}.{start_connector}` (line {}) and \
                 `{end_element}.{end_connector}` (line {}); one end must be an output",
                start.line, end.line
            )));
        }
        if start.kind != "output" {
            return Err(err(format!(
                "connection starts at `{start_element}.{start_connector}`, which is declared \
                 with kind `{}` on line {}; a connection must start at an output",
                start.kind, start.line
            )));
        }
        if end.kind != "input" {
            return Err(err(format!(
                "connection ends at `{end_element}.{end_connector}`, which is declared with kind \
                 `{}` on line {}; a connection must end at an input",
                end.kind, end.line
            )));
        }
        if let (Some(a), Some(b)) = (&start.ty, &end.ty)
            && a != b
        {
            return Err(err(format!(
                "connection joins `{start_element}.{start_connector}` ({a}) to \
                 `{end_element}.{end_connector}` ({b}): the types differ"
            )));
        }
        let key = (end_element.to_owned(), end_connector.to_owned());
        if let Some(first) = fed.insert(key, line) {
            return Err(err(format!(
                "input `{end_element}.{end_connector}` is already fed by the connection on line \
                 {first}"
            )));
        }
        connections.push(ConnectionSpec {
            from: (start_element.to_owned(), start_connector.to_owned()),
            to: (end_element.to_owned(), end_connector.to_owned()),
            origin: Origin {
                file: file.to_owned(),
                line,
            },
        });
    }
    Ok(connections)
}

fn read_experiment(
    root: &Element,
    system: &Element,
    file: &str,
) -> Result<ExperimentSpec, SspError> {
    let mut experiment = ExperimentSpec::default();
    let time = |element: &Element, key: &str| -> Result<Option<f64>, SspError> {
        element
            .attr(key)
            .map(|t| {
                let value = parse_real(t, file, element.line)?;
                if value.is_finite() {
                    Ok(value)
                } else {
                    Err(SspError::at(
                        file,
                        element.line,
                        format!("{key} must be finite, not {t}"),
                    ))
                }
            })
            .transpose()
    };
    // (step, line) from each annotation style, to check that they agree.
    let mut osp_step = None;
    if let Some(second) = root.children_named("DefaultExperiment").nth(1) {
        return Err(SspError::at(
            file,
            second.line,
            "a second <ssd:DefaultExperiment>: a system has one".to_owned(),
        ));
    }
    if let Some(default) = root.child("DefaultExperiment") {
        experiment.start_time = time(default, "startTime")?;
        experiment.stop_time = time(default, "stopTime")?;
        if let (Some(start), Some(stop)) = (experiment.start_time, experiment.stop_time)
            && stop < start
        {
            return Err(SspError::at(
                file,
                default.line,
                format!("stopTime {stop} lies before startTime {start}"),
            ));
        }
        let mut found = Vec::new();
        for annotation in osp_annotations(default) {
            annotation.descendants_named("FixedStepAlgorithm", &mut found);
        }
        if let Some(algorithm) = found.first() {
            let step = parse_real(
                algorithm.required("baseStepSize", file)?,
                file,
                algorithm.line,
            )?;
            osp_step = Some((step, algorithm.line));
        }
    }
    let mut found = Vec::new();
    for annotation in annotations(system, "org.openmodelica") {
        annotation.descendants_named("FixedStepMaster", &mut found);
    }
    let oms_step = match found.first() {
        Some(master) => match master.attr("stepSize") {
            Some(step) => Some((parse_real(step, file, master.line)?, master.line)),
            None => None,
        },
        None => None,
    };
    let step = match (osp_step, oms_step) {
        (Some((a, line_a)), Some((b, line_b))) if (a - b).abs() > 1e-12 * a.abs().max(b.abs()) => {
            return Err(SspError::at(
                file,
                line_b,
                format!(
                    "the OpenModelica step size {b} disagrees with the OSP baseStepSize {a} on \
                     line {line_a}"
                ),
            ));
        }
        (Some(step), _) | (None, Some(step)) => Some(step),
        (None, None) => None,
    };
    if let Some((step, line)) = step {
        if !(step.is_finite() && step > 0.0) {
            return Err(SspError::at(
                file,
                line,
                format!("the step size must be positive and finite, not {step}"),
            ));
        }
        experiment.step_size = Some(step);
    }
    experiment.algorithm = read_master(system, file)?;
    Ok(experiment)
}

/// The annotation type of this orchestrator's own system settings.
pub(crate) const MASTER_ANNOTATION: &str = "org.hydroarm.master";

/// The master algorithm a system declares:
/// `<ssc:Annotation type="org.hydroarm.master"><hydroarm:Master algorithm="gauss-seidel"/>`
/// on the System (other masters ignore an annotation type they do not know).
fn read_master(system: &Element, file: &str) -> Result<Option<Algorithm>, SspError> {
    let mut found = Vec::new();
    for annotation in annotations(system, MASTER_ANNOTATION) {
        annotation.descendants_named("Master", &mut found);
    }
    let Some(master) = found.first() else {
        return Ok(None);
    };
    if let Some(second) = found.get(1) {
        return Err(SspError::at(
            file,
            second.line,
            format!(
                "a second {MASTER_ANNOTATION} Master element (the first is on line {})",
                master.line
            ),
        ));
    }
    check_master_shape(master, file)?;
    let name = master.required("algorithm", file)?.trim();
    [Algorithm::Jacobi, Algorithm::GaussSeidel]
        .into_iter()
        .find(|a| a.name() == name)
        .map(Some)
        .ok_or_else(|| {
            SspError::at(
                file,
                master.line,
                format!("unknown master algorithm `{name}` (expected `jacobi` or `gauss-seidel`)"),
            )
        })
}

/// The attributes a Master element may have (besides namespace declarations).
const MASTER_ATTRIBUTES: [&str; 11] = [
    "algorithm",
    "extrapolation",
    "stepTolerance",
    "maxStep",
    "rollback",
    "iterations",
    "iterateBy",
    "inputDerivatives",
    "solveLoops",
    "loopTolerance",
    "description",
];

/// Refuses what the Master element cannot mean: an attribute or child this orchestrator does not
/// know (a typo such as `iteration="5"` would otherwise be ignored and the run not be the one
/// asked for), a Bond attribute other than effort and flow, and the same Bond twice.
fn check_master_shape(master: &Element, file: &str) -> Result<(), SspError> {
    let known = |key: &str, allowed: &[&str]| {
        allowed.contains(&key) || key == "xmlns" || key.starts_with("xmlns:")
    };
    if let Some(key) = master
        .attribute_names()
        .find(|k| !known(k, &MASTER_ATTRIBUTES))
    {
        return Err(SspError::at(
            file,
            master.line,
            format!(
                "unknown Master attribute `{key}` (known: {})",
                MASTER_ATTRIBUTES.join(", ")
            ),
        ));
    }
    let mut bonds: Vec<(&str, &str, usize)> = Vec::new();
    for child in &master.children {
        if child.name != "Bond" {
            return Err(SspError::at(
                file,
                child.line,
                format!(
                    "unknown element `{}` in the Master element (known: Bond)",
                    child.name
                ),
            ));
        }
        if let Some(key) = child
            .attribute_names()
            .find(|k| !known(k, &["effort", "flow", "description"]))
        {
            return Err(SspError::at(
                file,
                child.line,
                format!("unknown Bond attribute `{key}` (known: effort, flow)"),
            ));
        }
        let effort = child.attr("effort").unwrap_or_default().trim();
        let flow = child.attr("flow").unwrap_or_default().trim();
        if let Some((_, _, line)) = bonds.iter().find(|(e, f, _)| *e == effort && *f == flow) {
            return Err(SspError::at(
                file,
                child.line,
                format!("Bond {effort} / {flow} is declared twice (first on line {line})"),
            ));
        }
        bonds.push((effort, flow, child.line));
    }
    Ok(())
}

/// The coupling loop a system declares, in attributes and children of its Master element:
/// `<hydroarm:Master algorithm="jacobi" extrapolation="quadratic" stepTolerance="1e-4"
/// maxStep="0.01" rollback="true" iterations="5" iterateBy="newton" inputDerivatives="true"
/// solveLoops="true" loopTolerance="1e-10"><hydroarm:Bond effort="a.tau" flow="b.dq"/></hydroarm:Master>`.
/// `None` if it has none of them.
fn read_coupling(system: &Element, file: &str) -> Result<Option<CouplingOptions>, SspError> {
    let mut found = Vec::new();
    for annotation in annotations(system, MASTER_ANNOTATION) {
        annotation.descendants_named("Master", &mut found);
    }
    let Some(master) = found.first() else {
        return Ok(None);
    };
    let err = |message: String| SspError::at(file, master.line, message);
    let number = |key: &str| -> Result<Option<f64>, SspError> {
        master
            .attr(key)
            .map(|text| match text.trim().parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
                _ => Err(err(format!(
                    "Master attribute {key}=\"{text}\" must be a positive number"
                ))),
            })
            .transpose()
    };
    let flag = |key: &str, default: bool| -> Result<bool, SspError> {
        match master.attr(key).map(str::trim) {
            None => Ok(default),
            Some("true" | "1") => Ok(true),
            Some("false" | "0") => Ok(false),
            Some(text) => Err(err(format!(
                "Master attribute {key}=\"{text}\" must be true or false"
            ))),
        }
    };
    let extrapolation = master
        .attr("extrapolation")
        .map(|name| {
            Extrapolation::from_name(name.trim()).ok_or_else(|| {
                err(format!(
                    "unknown extrapolation `{name}` (expected constant, linear or quadratic)"
                ))
            })
        })
        .transpose()?;
    let step_tolerance = number("stepTolerance")?;
    let max_step = number("maxStep")?;
    let loop_tolerance = number("loopTolerance")?;
    let solve_loops = flag("solveLoops", false)?;
    let mut bonds = Vec::new();
    for bond in master.children_named("Bond") {
        bonds.push(Bond {
            effort: bond.required("effort", file)?.trim().to_owned(),
            flow: bond.required("flow", file)?.trim().to_owned(),
        });
    }
    let any = extrapolation.is_some()
        || step_tolerance.is_some()
        || solve_loops
        || !bonds.is_empty()
        || [
            "maxStep",
            "rollback",
            "inputDerivatives",
            "loopTolerance",
            "iterations",
            "iterateBy",
        ]
        .iter()
        .any(|key| master.attr(key).is_some());
    if !any {
        return Ok(None);
    }
    if step_tolerance.is_none() && (max_step.is_some() || master.attr("rollback").is_some()) {
        return Err(err(
            "Master attributes maxStep and rollback belong to the step control: add stepTolerance"
                .to_owned(),
        ));
    }
    if !solve_loops && loop_tolerance.is_some() {
        return Err(err(
            "Master attribute loopTolerance needs solveLoops=\"true\"".to_owned(),
        ));
    }
    let rollback = flag("rollback", true)?;
    let iterate_by = master
        .attr("iterateBy")
        .map(|name| {
            IterationMethod::from_name(name.trim()).ok_or_else(|| {
                err(format!(
                    "unknown iterateBy `{name}` (expected fixed-point or newton)"
                ))
            })
        })
        .transpose()?
        .unwrap_or_default();
    Ok(Some(CouplingOptions {
        extrapolation: extrapolation.unwrap_or_default(),
        input_derivatives: flag("inputDerivatives", true)?,
        step_control: match step_tolerance {
            Some(tolerance) => Some(StepControl {
                tolerance,
                max_step: max_step.ok_or_else(|| {
                    err("Master attribute stepTolerance needs maxStep (s) beside it".to_owned())
                })?,
                rollback,
            }),
            None => None,
        },
        iterations: match master.attr("iterations").map(str::trim) {
            None => 0,
            Some(text) => text.parse::<u32>().map_err(|_| {
                err(format!(
                    "Master attribute iterations=\"{text}\" must be a whole number"
                ))
            })?,
        },
        iterate_by,
        loops: solve_loops.then(|| LoopSolver {
            tolerance: loop_tolerance.unwrap_or(LoopSolver::default().tolerance),
            ..LoopSolver::default()
        }),
        bonds,
    }))
}

/// The annotation type of a component's placement.
pub(crate) const PLACEMENT_ANNOTATION: &str = "org.hydroarm.placement";

/// Where a component runs:
/// `<ssc:Annotation type="org.hydroarm.placement"><hydroarm:Placement mode="process"/>` (or
/// `mode="remote" address="HOST:PORT"`, or `mode="in-process"`) on the Component.
fn read_placement(component: &Element, file: &str) -> Result<Placement, SspError> {
    let mut found = Vec::new();
    for annotation in annotations(component, PLACEMENT_ANNOTATION) {
        annotation.descendants_named("Placement", &mut found);
    }
    let Some(placement) = found.first() else {
        return Ok(Placement::InProcess);
    };
    if let Some(second) = found.get(1) {
        return Err(SspError::at(
            file,
            second.line,
            format!(
                "a second {PLACEMENT_ANNOTATION} Placement element (the first is on line {})",
                placement.line
            ),
        ));
    }
    match placement.required("mode", file)?.trim() {
        "in-process" => Ok(Placement::InProcess),
        "process" => Ok(Placement::Process),
        "remote" => {
            let address = placement.required("address", file)?.trim();
            if address.is_empty() {
                return Err(SspError::at(
                    file,
                    placement.line,
                    "a remote placement needs a non-empty address (HOST:PORT)".to_owned(),
                ));
            }
            crate::remote::check_address(address)
                .map_err(|message| SspError::at(file, placement.line, message))?;
            Ok(Placement::Remote(address.to_owned()))
        }
        other => Err(SspError::at(
            file,
            placement.line,
            format!(
                "unknown placement mode `{other}` (expected `in-process`, `process` or `remote`)"
            ),
        )),
    }
}

/// Turns each component's `osp:StepSizeHint` into a decimation factor of the base step.
fn apply_step_hints(drafts: &mut [Draft], base: Option<f64>, file: &str) -> Result<(), SspError> {
    for draft in drafts {
        let Some((hint, line)) = draft.step_hint else {
            continue;
        };
        let err = |message: String| SspError::at(file, line, message);
        let Some(base) = base else {
            return Err(err(format!(
                "component `{}` has a step size hint but the system gives no base step size",
                draft.spec.name
            )));
        };
        let (shown, shown_base) = (crate::error::Num(hint), crate::error::Num(base));
        if !(hint.is_finite() && hint > 0.0) {
            return Err(err(format!(
                "component `{}`: step size hint {shown} must be positive and finite",
                draft.spec.name
            )));
        }
        let Some(decimation) = crate::spec::decimation_of(hint, base) else {
            return Err(err(format!(
                "component `{}`: step size hint {shown} is not a whole multiple of the base step \
                 {shown_base}",
                draft.spec.name
            )));
        };
        draft.spec.decimation = decimation;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::percent_decode;

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b/c.fmu").as_deref(), Some("a b/c.fmu"));
        assert_eq!(percent_decode("plain").as_deref(), Some("plain"));
        assert_eq!(percent_decode("bad%2"), None);
        assert_eq!(percent_decode("bad%zz"), None);
    }
}
