//! Test and benchmark fixtures: the C models of tests/c_fmu/models.c compiled on the fly and
//! zipped into `.fmu` files with hand-written model descriptions, plus raw `fmi2-import`
//! instances for the hand-written reference loops.
#![allow(
    dead_code,
    reason = "each test binary uses a different part of the fixtures"
)]

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use fmi2_import::{ExtractLimits, ExtractedFmu, Fmi2Library, Instance, StderrSink};

// The compile and zip steps are shared with the importer's test fixtures.
#[path = "../../../fmi2-import/tests/c_fmu/fixture.rs"]
mod fixture;
use fixture::compile_c_library;
pub use fixture::write_zip;

pub const VR_U: u32 = 0;
pub const VR_Y: u32 = 1;
pub const VR_K: u32 = 2;
pub const VR_FAIL_AT: u32 = 3;
pub const VR_STEPS: u32 = 4;
pub const VR_POSITIVE: u32 = 5;
pub const VR_HOLD: u32 = 6;
pub const VR_OFFSET: u32 = 7;
pub const VR_LAST_H: u32 = 8;
pub const VR_Y0: u32 = 9;
pub const VR_MODE: u32 = 10;
pub const VR_SUBSTEPS: u32 = 11;
pub const VR_MAX_H: u32 = 13;

/// The test models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// y = k*sin(t) + y0, no inputs.
    Source,
    /// y = k*u + offset (0 while hold), direct feedthrough declared.
    Gain,
    /// The gain binary with no `dependencies` attribute (depends on all inputs).
    GainNoDeps,
    /// y = y0 + integral k*u, `dependencies=""`.
    Integrator,
    /// Reference-FMU-sized Van der Pol oscillator (`substeps` Euler sub-steps per step), y = x0.
    RfVanderpol,
    /// Reference-FMU-sized first-order lag with direct feedthrough, y = k*u + x.
    RfLag,
    /// Reference-FMU-sized integrator, y = y0 + integral k*u, `dependencies=""`.
    RfIntegrator,
}

impl Model {
    pub fn identifier(self) -> &'static str {
        match self {
            Model::Source => "source",
            Model::Gain | Model::GainNoDeps => "gain",
            Model::Integrator => "integrator",
            Model::RfVanderpol => "rf_vanderpol",
            Model::RfLag => "rf_lag",
            Model::RfIntegrator => "rf_integrator",
        }
    }

    /// Whether this is one of the Reference-FMU-sized models.
    pub fn is_rf(self) -> bool {
        matches!(
            self,
            Model::RfVanderpol | Model::RfLag | Model::RfIntegrator
        )
    }

    fn define(self) -> &'static str {
        match self {
            Model::Source => "-DMODEL_SOURCE",
            Model::Gain | Model::GainNoDeps => "-DMODEL_GAIN",
            Model::Integrator => "-DMODEL_INTEGRATOR",
            Model::RfVanderpol => "-DMODEL_RF_VANDERPOL",
            Model::RfLag => "-DMODEL_RF_LAG",
            Model::RfIntegrator => "-DMODEL_RF_INTEGRATOR",
        }
    }

    fn file_stem(self) -> &'static str {
        match self {
            Model::GainNoDeps => "gain_nodeps",
            other => other.identifier(),
        }
    }

    pub fn guid(self) -> String {
        format!("{{orchestrator-test-{}}}", self.identifier())
    }
}

/// Compiles models.c for `model` once per process (`cc -O2 -shared -fPIC`).
pub fn library(model: Model) -> &'static Path {
    static SOURCE: OnceLock<PathBuf> = OnceLock::new();
    static GAIN: OnceLock<PathBuf> = OnceLock::new();
    static INTEGRATOR: OnceLock<PathBuf> = OnceLock::new();
    static RF_VANDERPOL: OnceLock<PathBuf> = OnceLock::new();
    static RF_LAG: OnceLock<PathBuf> = OnceLock::new();
    static RF_INTEGRATOR: OnceLock<PathBuf> = OnceLock::new();
    let cell = match model {
        Model::Source => &SOURCE,
        Model::Gain | Model::GainNoDeps => &GAIN,
        Model::Integrator => &INTEGRATOR,
        Model::RfVanderpol => &RF_VANDERPOL,
        Model::RfLag => &RF_LAG,
        Model::RfIntegrator => &RF_INTEGRATOR,
    };
    cell.get_or_init(|| {
        let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c_fmu/models.c");
        let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("orchestrator-models");
        let flags = [
            "-O2",
            "-shared",
            "-fPIC",
            "-Wall",
            "-Wextra",
            model.define(),
        ];
        compile_c_library(&source, &out_dir, model.identifier(), &flags, &["-lm"])
    })
}

fn real(name: &str, vr: u32, causality: &str, variability: &str, extra: &str) -> String {
    format!(
        r#"    <ScalarVariable name="{name}" valueReference="{vr}" causality="{causality}" variability="{variability}"{extra}><Real{}/></ScalarVariable>
"#,
        if causality == "output" {
            ""
        } else {
            r#" start="0""#
        }
    )
}

/// The modelDescription.xml of a Reference-FMU-sized model: u (except the oscillator), y, k, y0
/// and the Integer parameter `substeps`.
fn rf_model_description(model: Model, fmi_version: &str, interface: &str) -> String {
    let id = model.identifier();
    let guid = model.guid();
    let (inputs, y0, feedthrough) = match model {
        Model::RfVanderpol => (false, "2", r#" dependencies="""#),
        Model::RfLag => (true, "0", r#" dependencies="1""#),
        _ => (true, "0", r#" dependencies="""#),
    };
    let mut vars = String::new();
    if inputs {
        vars += &real("u", VR_U, "input", "continuous", "");
    }
    vars += &real("y", VR_Y, "output", "continuous", "");
    vars += &format!(
        r#"    <ScalarVariable name="k" valueReference="{VR_K}" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="y0" valueReference="{VR_Y0}" causality="parameter" variability="fixed" initial="exact"><Real start="{y0}"/></ScalarVariable>
    <ScalarVariable name="substeps" valueReference="{VR_SUBSTEPS}" causality="parameter" variability="fixed" initial="exact"><Integer start="10"/></ScalarVariable>
"#
    );
    let y = if inputs { 2 } else { 1 };
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="{fmi_version}" modelName="{id}" guid="{guid}" generationTool="orchestrator tests">
  <{interface} modelIdentifier="{id}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
{vars}  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="{y}"{feedthrough}/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
"#
    )
}

/// The modelDescription.xml of `model` with the given `fmiVersion` and interface element.
pub fn model_description_with(model: Model, fmi_version: &str, interface: &str) -> String {
    if model.is_rf() {
        return rf_model_description(model, fmi_version, interface);
    }
    let id = model.identifier();
    let guid = model.guid();
    let mut vars = String::new();
    let parameter = |name: &str, vr: u32, start: &str| {
        format!(
            r#"    <ScalarVariable name="{name}" valueReference="{vr}" causality="parameter" variability="fixed" initial="exact"><Real start="{start}"/></ScalarVariable>
"#
        )
    };
    let with_inputs = model != Model::Source;
    if with_inputs {
        vars += &real("u", VR_U, "input", "continuous", "");
    }
    vars += &real("y", VR_Y, "output", "continuous", "");
    vars += &parameter("k", VR_K, "1");
    vars += &parameter("fail_at", VR_FAIL_AT, "-1");
    vars += &parameter("max_h", VR_MAX_H, "0");
    vars += &format!(
        r#"    <ScalarVariable name="steps" valueReference="{VR_STEPS}" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="positive" valueReference="{VR_POSITIVE}" causality="output" variability="discrete"><Boolean/></ScalarVariable>
"#
    );
    if with_inputs {
        vars += &format!(
            r#"    <ScalarVariable name="hold" valueReference="{VR_HOLD}" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="offset" valueReference="{VR_OFFSET}" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
"#
        );
    }
    vars += &real("last_h", VR_LAST_H, "output", "discrete", "");
    vars += &parameter("y0", VR_Y0, "0");
    // Last, so that the indices below stay as they are.
    vars += &format!(
        r#"    <ScalarVariable name="mode" valueReference="{VR_MODE}" causality="parameter" variability="fixed" initial="exact"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
"#
    );
    // 1-based indices in the order above, found rather than typed (typed, they went stale when
    // a variable was added).
    let index = |name: &str| {
        let mark = format!("<ScalarVariable name=\"{name}\"");
        1 + vars
            .match_indices("<ScalarVariable name=")
            .position(|(at, _)| vars[at..].starts_with(&mark))
            .unwrap_or_else(|| panic!("no variable {name}"))
    };
    let (y, steps, positive, last_h) = (
        index("y"),
        index("steps"),
        index("positive"),
        index("last_h"),
    );
    let inputs = if with_inputs {
        format!("{} {} {}", index("u"), index("hold"), index("offset"))
    } else {
        String::new()
    };
    let feedthrough = match model {
        Model::Gain => format!(r#" dependencies="{inputs}""#),
        Model::GainNoDeps => String::new(),
        _ => r#" dependencies="""#.to_owned(),
    };
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="{fmi_version}" modelName="{id}" guid="{guid}" generationTool="orchestrator tests">
  <{interface} modelIdentifier="{id}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true"/>
  <TypeDefinitions>
    <SimpleType name="Mode">
      <Enumeration>
        <Item name="off" value="1"/>
        <Item name="slow" value="2"/>
        <Item name="fast" value="5"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
{vars}  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="{y}"{feedthrough}/>
      <Unknown index="{steps}" dependencies=""/>
      <Unknown index="{positive}"{feedthrough}/>
      <Unknown index="{last_h}" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="{y}"/>
      <Unknown index="{steps}"/>
      <Unknown index="{positive}"/>
      <Unknown index="{last_h}"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#
    )
}

/// The regular FMI 2.0 Co-Simulation description of `model`.
pub fn model_description(model: Model) -> String {
    model_description_with(model, "2.0", "CoSimulation")
}

/// A well-formed `.fmu` of `model` in `dir`, named `<model>.fmu`.
pub fn write_fmu(dir: &Path, model: Model) -> PathBuf {
    let binary = fs::read(library(model)).expect("read compiled model");
    let path = dir.join(format!("{}.fmu", model.file_stem()));
    let description = model_description(model);
    let binary_entry = format!("binaries/linux64/{}.so", model.identifier());
    write_zip(
        &path,
        &[
            ("modelDescription.xml", description.as_bytes()),
            (&binary_entry, &binary),
        ],
    );
    path
}

/// A raw importer instance (no orchestrator code involved), for the reference loops.
pub struct Raw {
    pub instance: Instance,
    _fmu: ExtractedFmu,
}

/// Instantiates `model` from its `.fmu` with `fmi2-import` only.
pub fn raw(fmu: &Path, model: Model, name: &str) -> Raw {
    let extracted = ExtractedFmu::extract(fmu, &ExtractLimits::default()).expect("extract");
    let lib = Arc::new(Fmi2Library::load_from_fmu(&extracted, model.identifier()).expect("load"));
    let instance = Instance::instantiate(
        lib,
        name,
        &model.guid(),
        &extracted.resources_uri(),
        false,
        false,
        Arc::new(StderrSink),
    )
    .expect("instantiate");
    Raw {
        instance,
        _fmu: extracted,
    }
}

/// `fmi2SetupExperiment(t0, stop)`, start values, enter initialization mode.
pub fn raw_enter(raw: &mut Raw, start: f64, stop: f64, parameters: &[(u32, f64)]) {
    raw.instance
        .setup_experiment(None, start, Some(stop))
        .expect("setup");
    for (vr, value) in parameters {
        raw.instance.set_real(&[*vr], &[*value]).expect("parameter");
    }
    raw.instance.enter_initialization_mode().expect("enter");
}

pub fn get(raw: &mut Raw, vr: u32) -> f64 {
    let mut out = [0.0];
    raw.instance.get_real(&[vr], &mut out).expect("get");
    out[0]
}

pub fn set(raw: &mut Raw, vr: u32, value: f64) {
    raw.instance.set_real(&[vr], &[value]).expect("set");
}

pub fn step(raw: &mut Raw, t: f64, h: f64) {
    raw.instance.do_step(t, h, true).expect("step");
}

/// The FMI 3.0 test model (tests/c_fmu3/model3.c), compiled once per process.
pub fn fmi3_library() -> &'static Path {
    static MODEL3: OnceLock<PathBuf> = OnceLock::new();
    MODEL3.get_or_init(|| compile_model3("model3", &[]))
}

/// The FMI 3.0 test model without the typed functions of the types it has no variable of
/// (`-DOMIT_UNUSED_TYPES`: fmi3Get/SetInt8, Int16, UInt16, UInt32, UInt64).
pub fn fmi3_library_without_unused_types() -> &'static Path {
    static MODEL3: OnceLock<PathBuf> = OnceLock::new();
    MODEL3.get_or_init(|| compile_model3("model3-minimal", &["-DOMIT_UNUSED_TYPES"]))
}

fn compile_model3(stem: &str, defines: &[&str]) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c_fmu3/model3.c");
    let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("orchestrator-models");
    let flags = [&["-O2", "-shared", "-fPIC", "-Wall", "-Wextra"], defines].concat();
    compile_c_library(&source, &out_dir, stem, &flags, &[])
}

/// The FMI 3.0 test model's modelDescription.xml (tests/c_fmu3/modelDescription.xml).
pub fn fmi3_description() -> String {
    fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c_fmu3/modelDescription.xml"),
    )
    .expect("read the FMI 3.0 test model description")
}

/// `model3.fmu` in `dir`: the FMI 3.0 test model as packaged by the standard
/// (`binaries/x86_64-linux/model3.so`).
pub fn write_fmu3(dir: &Path) -> PathBuf {
    write_fmu3_with(dir, "model3.fmu", &fmi3_description())
}

/// An FMI 3.0 `.fmu` named `file` in `dir` with the test model's binary and the given XML.
pub fn write_fmu3_with(dir: &Path, file: &str, description: &str) -> PathBuf {
    let binary = fs::read(fmi3_library()).expect("read compiled FMI 3.0 model");
    let path = dir.join(file);
    write_zip(
        &path,
        &[
            ("modelDescription.xml", description.as_bytes()),
            ("binaries/x86_64-linux/model3.so", &binary),
        ],
    );
    path
}
