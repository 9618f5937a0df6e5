//! The SSD writer.
//!
//! The output follows the shape that ran unchanged in libcosim, Ecos, OMSimulator and fmpy
//! (`orchestrator/tests/data/ssp/pi.ssd`):
//! - every connected variable is declared as a connector on its component, with kind
//!   `output` (connection start) or `input` (connection end) and a type element; fmpy requires
//!   every declared input to be connected, so nothing unconnected is declared;
//! - the `org.openmodelica` `oms:FixedStepMaster` annotation on the System carries the step,
//!   without which OMSimulator refuses the import;
//! - the `com.opensimulationplatform` `osp:FixedStepAlgorithm baseStepSize` annotation in the
//!   DefaultExperiment carries it for libcosim;
//! - parameters are one inline `ssd:ParameterBinding` per component (libcosim applies only the
//!   first parameter set of a component), with the exact prefixes `ssd:`/`ssv:` that libcosim's
//!   parser looks up literally. Every set is named [`PARAMETER_SET_NAME`]: Ecos groups sets by
//!   name across components and applies only the one selected (`ecos --parameterSet default`,
//!   ecospy `init(parameter_set="default")`), none by default; fmpy's `simulate_ssp` ignores
//!   SSD parameter bindings altogether;
//! - a variable given several values is written once, with the last (winning) value;
//! - a decimation above 1 becomes an `osp:StepSizeHint` (only when the step is known).

use std::fmt::Write as _;
use std::path::{Component as PathPart, Path};

use super::read::{MASTER_ANNOTATION, PLACEMENT_ANNOTATION};
use crate::remote::Placement;
use crate::spec::{ComponentSpec, SystemSpec, Value};

/// The type of a connector, written as `ssc:Real`, `ssc:Integer`, ...
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorType {
    /// `ssc:Real` (also the default when the type is unknown).
    Real,
    /// `ssc:Integer`.
    Integer,
    /// `ssc:Boolean`.
    Boolean,
    /// `ssc:String`.
    String,
}

impl ConnectorType {
    fn element(self) -> &'static str {
        match self {
            Self::Real => "ssc:Real",
            Self::Integer => "ssc:Integer",
            Self::Boolean => "ssc:Boolean",
            Self::String => "ssc:String",
        }
    }
}

/// Name of every parameter set written (see the module docs for why one name).
pub const PARAMETER_SET_NAME: &str = "default";

const NAMESPACES: &str = concat!(
    r#"xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" "#,
    r#"xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" "#,
    r#"xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" "#,
    r#"xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" "#,
    r#"xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd" "#,
    r#"xmlns:hydroarm="urn:hydroarm:ssp:master""#,
);

/// Writes `spec` as an SSP 1.0 `.ssd`.
///
/// - `fmu_base`: the directory the `.ssd` will be placed in (for an `.ssp`, the archive root).
///   Component sources under it are written relative to it (e.g. `resources/X.fmu`), others as
///   absolute paths; both are percent-encoded URI references with `/` separators.
/// - `connector_type(component, variable)`: the type of a connected variable, e.g. looked up in
///   the FMU's model description; `None` writes `ssc:Real`. The connector *kind* follows from the
///   connections: a connection's source is an `output`, its destination an `input`.
///
/// A spec read by [`read_ssd`](super::read_ssd) and written back reads into an equal spec
/// (origins aside) when every source lies under `fmu_base`.
pub fn write_ssd(
    spec: &SystemSpec,
    fmu_base: &Path,
    connector_type: &dyn Fn(&str, &str) -> Option<ConnectorType>,
) -> String {
    let name = if spec.name.is_empty() {
        "system"
    } else {
        &spec.name
    };
    let step = spec.experiment.step_size;
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    // `write!` into a String cannot fail; the results are ignored on that ground throughout.
    let _ = writeln!(
        out,
        "<ssd:SystemStructureDescription {NAMESPACES} name=\"{}\" version=\"1.0\">",
        escape(name)
    );
    let _ = writeln!(out, "  <ssd:System name=\"{}\">", escape(name));
    out.push_str("    <ssd:Elements>\n");
    for component in &spec.components {
        write_component(&mut out, spec, component, fmu_base, step, connector_type);
    }
    out.push_str("    </ssd:Elements>\n");
    if !spec.connections.is_empty() {
        out.push_str("    <ssd:Connections>\n");
        for connection in &spec.connections {
            let _ = writeln!(
                out,
                "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" \
                 endConnector=\"{}\"/>",
                escape(&connection.from.0),
                escape(&connection.from.1),
                escape(&connection.to.0),
                escape(&connection.to.1)
            );
        }
        out.push_str("    </ssd:Connections>\n");
    }
    let mut annotations = String::new();
    if let Some(step) = step {
        let _ = write!(
            annotations,
            "<ssc:Annotation type=\"org.openmodelica\"><oms:Annotations>\
             <oms:SimulationInformation><oms:FixedStepMaster description=\"oms-ma\" \
             stepSize=\"{}\" absoluteTolerance=\"0.0001\" relativeTolerance=\"0.0001\"/>\
             </oms:SimulationInformation></oms:Annotations></ssc:Annotation>",
            real(step)
        );
    }
    if spec.experiment.algorithm.is_some() || spec.coupling.is_some() {
        let algorithm = spec.experiment.algorithm.unwrap_or_default();
        let _ = write!(
            annotations,
            "<ssc:Annotation type=\"{MASTER_ANNOTATION}\"><hydroarm:Master algorithm=\"{}\"",
            algorithm.name()
        );
        match &spec.coupling {
            None => annotations.push_str("/>"),
            Some(coupling) => {
                let _ = write!(
                    annotations,
                    " extrapolation=\"{}\" inputDerivatives=\"{}\"",
                    coupling.extrapolation.name(),
                    coupling.input_derivatives
                );
                if let Some(control) = coupling.step_control {
                    let _ = write!(
                        annotations,
                        " stepTolerance=\"{}\" maxStep=\"{}\" rollback=\"{}\"",
                        real(control.tolerance),
                        real(control.max_step),
                        control.rollback
                    );
                }
                if coupling.iterations > 0 {
                    let _ = write!(annotations, " iterations=\"{}\"", coupling.iterations);
                }
                if coupling.iterate_by != crate::IterationMethod::FixedPoint {
                    let _ = write!(annotations, " iterateBy=\"{}\"", coupling.iterate_by.name());
                }
                if let Some(loops) = coupling.loops {
                    let _ = write!(
                        annotations,
                        " solveLoops=\"true\" loopTolerance=\"{}\"",
                        real(loops.tolerance)
                    );
                }
                annotations.push('>');
                for bond in &coupling.bonds {
                    let _ = write!(
                        annotations,
                        "<hydroarm:Bond effort=\"{}\" flow=\"{}\"/>",
                        escape(&bond.effort),
                        escape(&bond.flow)
                    );
                }
                annotations.push_str("</hydroarm:Master>");
            }
        }
        annotations.push_str("</ssc:Annotation>");
    }
    if !annotations.is_empty() {
        let _ = writeln!(out, "    <ssd:Annotations>{annotations}</ssd:Annotations>");
    }
    out.push_str("  </ssd:System>\n");
    let experiment = &spec.experiment;
    if experiment.start_time.is_some() || experiment.stop_time.is_some() || step.is_some() {
        out.push_str("  <ssd:DefaultExperiment");
        if let Some(start) = experiment.start_time {
            let _ = write!(out, " startTime=\"{}\"", real(start));
        }
        if let Some(stop) = experiment.stop_time {
            let _ = write!(out, " stopTime=\"{}\"", real(stop));
        }
        match step {
            Some(step) => {
                let _ = writeln!(
                    out,
                    ">\n    <ssd:Annotations><ssc:Annotation type=\"com.opensimulationplatform\">\
                     <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"{}\"/></osp:Algorithm>\
                     </ssc:Annotation></ssd:Annotations>\n  </ssd:DefaultExperiment>",
                    real(step)
                );
            }
            None => out.push_str("/>\n"),
        }
    }
    out.push_str("</ssd:SystemStructureDescription>\n");
    out
}

fn write_component(
    out: &mut String,
    spec: &SystemSpec,
    component: &ComponentSpec,
    fmu_base: &Path,
    step: Option<f64>,
    connector_type: &dyn Fn(&str, &str) -> Option<ConnectorType>,
) {
    let name = component.name.as_str();
    let _ = writeln!(
        out,
        "      <ssd:Component name=\"{}\" source=\"{}\" type=\"application/x-fmu-sharedlibrary\">",
        escape(name),
        escape(&source_uri(&component.source, fmu_base))
    );

    // Connected variables in connection order, each once.
    let mut connectors: Vec<(&str, &str)> = Vec::new();
    for connection in &spec.connections {
        for ((owner, variable), kind) in [(&connection.from, "output"), (&connection.to, "input")] {
            if owner == name && !connectors.iter().any(|(v, _)| v == variable) {
                connectors.push((variable, kind));
            }
        }
    }
    if !connectors.is_empty() {
        out.push_str("        <ssd:Connectors>\n");
        for (variable, kind) in connectors {
            let ty = connector_type(name, variable).unwrap_or(ConnectorType::Real);
            let _ = writeln!(
                out,
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><{}/></ssd:Connector>",
                escape(variable),
                ty.element()
            );
        }
        out.push_str("        </ssd:Connectors>\n");
    }

    if !component.parameters.is_empty() {
        out.push_str(
            "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            \
             <ssd:ParameterValues>\n",
        );
        let _ = writeln!(
            out,
            "              <ssv:ParameterSet version=\"1.0\" name=\"{PARAMETER_SET_NAME}\">\n                \
             <ssv:Parameters>"
        );
        let mut units: Vec<&model_description::Unit> = Vec::new();
        for (index, parameter) in component.parameters.iter().enumerate() {
            // Later values override earlier ones, so only the last of each name is written.
            if component.parameters[index + 1..]
                .iter()
                .any(|later| later.variable == parameter.variable)
            {
                continue;
            }
            let (element, text) = match &parameter.value {
                Value::Real(x) => ("ssv:Real", real(*x)),
                Value::Integer(i) => ("ssv:Integer", i.to_string()),
                Value::Boolean(b) => ("ssv:Boolean", b.to_string()),
                Value::String(s) => ("ssv:String", s.clone()),
            };
            let unit = match &parameter.unit {
                Some(unit) => {
                    if unit.base_unit.is_some() && units.iter().all(|u| u.name != unit.name) {
                        units.push(unit);
                    }
                    format!(" unit=\"{}\"", escape(&unit.name))
                }
                None => String::new(),
            };
            let _ = writeln!(
                out,
                "                  <ssv:Parameter name=\"{}\"><{element} value=\"{}\"{unit}/></ssv:Parameter>",
                escape(&parameter.variable),
                escape(&text)
            );
        }
        out.push_str("                </ssv:Parameters>\n");
        if !units.is_empty() {
            out.push_str("                <ssv:Units>\n");
            for unit in units {
                write_unit(out, unit);
            }
            out.push_str("                </ssv:Units>\n");
        }
        out.push_str(
            "              </ssv:ParameterSet>\n            \
             </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        \
             </ssd:ParameterBindings>\n",
        );
    }

    let mut annotations = String::new();
    if let Some(step) = step
        && component.decimation > 1
    {
        let _ = write!(
            annotations,
            "<ssc:Annotation type=\"com.opensimulationplatform\">\
             <osp:StepSizeHint value=\"{}\"/></ssc:Annotation>",
            real(step * f64::from(component.decimation))
        );
    }
    let placement = match &component.placement {
        Placement::InProcess => None,
        Placement::Process => Some("mode=\"process\"".to_owned()),
        Placement::Remote(address) => {
            Some(format!("mode=\"remote\" address=\"{}\"", escape(address)))
        }
    };
    if let Some(attributes) = placement {
        let _ = write!(
            annotations,
            "<ssc:Annotation type=\"{PLACEMENT_ANNOTATION}\"><hydroarm:Placement {attributes}/>\
             </ssc:Annotation>"
        );
    }
    if !annotations.is_empty() {
        let _ = writeln!(
            out,
            "        <ssd:Annotations>{annotations}</ssd:Annotations>"
        );
    }
    out.push_str("      </ssd:Component>\n");
}

/// The `source` attribute for `source`: relative to `base` when under it, `/`-separated,
/// percent-encoded.
fn source_uri(source: &Path, base: &Path) -> String {
    let path = source.strip_prefix(base).unwrap_or(source);
    let mut uri = String::new();
    for part in path.components() {
        match part {
            PathPart::RootDir => uri.push('/'),
            PathPart::CurDir => {}
            PathPart::ParentDir => uri.push_str("../"),
            PathPart::Normal(name) => {
                for byte in name.as_encoded_bytes() {
                    if byte.is_ascii_alphanumeric() || b"-._~".contains(byte) {
                        uri.push(char::from(*byte));
                    } else {
                        let _ = write!(uri, "%{byte:02X}");
                    }
                }
                uri.push('/');
            }
            // Windows prefixes; this crate targets Linux.
            PathPart::Prefix(_) => {}
        }
    }
    if uri.ends_with('/') && uri.len() > 1 {
        uri.pop();
    }
    uri
}

/// One `<ssc:Unit>` with its `<ssc:BaseUnit>` (only non-zero exponents, factor and offset only
/// when they are not 1 and 0).
fn write_unit(out: &mut String, unit: &model_description::Unit) {
    let _ = write!(
        out,
        "                  <ssc:Unit name=\"{}\">",
        escape(&unit.name)
    );
    if let Some(b) = unit.base_unit {
        out.push_str("<ssc:BaseUnit");
        for (name, exponent) in model_description::BaseUnit::SI_NAMES
            .into_iter()
            .zip(b.exponents())
        {
            if exponent != 0 {
                let _ = write!(out, " {name}=\"{exponent}\"");
            }
        }
        if b.factor != 1.0 {
            let _ = write!(out, " factor=\"{}\"", real(b.factor));
        }
        if b.offset != 0.0 {
            let _ = write!(out, " offset=\"{}\"", real(b.offset));
        }
        out.push_str("/>");
    }
    out.push_str("</ssc:Unit>\n");
}

/// An `xs:double` that reads back to the same `f64`.
fn real(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_owned()
    } else if x.is_infinite() {
        if x > 0.0 { "INF" } else { "-INF" }.to_owned()
    } else if x != 0.0 && (x.abs() < 1e-4 || x.abs() >= 1e15) {
        // Rust's shortest round-trip digits, in exponent form to avoid hundreds of zeros.
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Escapes text for a double-quoted attribute value. Tabs and line breaks become character
/// references because attribute-value normalisation would otherwise turn them into spaces.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{escape, real, source_uri};
    use std::path::Path;

    #[test]
    fn reals_round_trip() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.002,
            2.6,
            1e-300,
            -3.5e20,
            123456.789,
            f64::MIN_POSITIVE,
        ] {
            let text = real(x);
            assert_eq!(text.parse::<f64>().ok(), Some(x), "{x} -> {text}");
        }
        assert_eq!(real(f64::NEG_INFINITY), "-INF");
    }

    #[test]
    fn sources_and_escapes() {
        assert_eq!(
            source_uri(Path::new("/a/b/resources/X Y.fmu"), Path::new("/a/b")),
            "resources/X%20Y.fmu"
        );
        assert_eq!(
            source_uri(Path::new("/elsewhere/X.fmu"), Path::new("/a/b")),
            "/elsewhere/X.fmu"
        );
        assert_eq!(escape("a<\"&\n"), "a&lt;&quot;&amp;&#10;");
    }
}
