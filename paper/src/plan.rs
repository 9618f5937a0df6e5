//! Which runs make up the reproduction, and running them in parallel.

use rayon::prelude::*;

use crate::error::PaperError;
use crate::models::Models;
use crate::run::{RunResult, RunSpec, Study, run};

/// The schemes of spec sec. 9, in its order. The FMU may offer more (extensions not in [Z]).
pub const SPEC_SCHEMES: [&str; 11] = [
    "FF_geo",
    "FF_modgeo",
    "FF_complete",
    "P_only",
    "PID_only",
    "modgeo_P",
    "geo_GMV",
    "modgeo_GMV",
    "complete_GMV",
    "modgeo_GMVfixed",
    "modgeo_general_GMV",
];

/// The paper's scheme: modified geometric compensation plus adaptive GMV.
pub const MAIN_SCHEME: &str = "modgeo_GMV";

/// The quick set (tests): the main scheme and the two feedforward-only references.
pub const QUICK_SCHEMES: [&str; 3] = [MAIN_SCHEME, "FF_geo", "FF_modgeo"];

/// Payloads of the payload study [kg]; 0 is the main study.
pub const PAYLOADS_KG: [f64; 3] = [0.0, 2.5, 5.0];

/// Factors on μ of the feedback-strength study; 1 is the main study.
pub const MU_SCALES: [f64; 4] = [1.0, 2.0, 4.0, 8.0];

/// Whether `scheme` is one of spec sec. 9.
pub fn in_spec(scheme: &str) -> bool {
    SPEC_SCHEMES.contains(&scheme)
}

/// Whether the scheme's feedback is GMV (so μ matters).
pub fn uses_gmv(scheme: &str) -> bool {
    scheme.contains("GMV")
}

/// The runs: with `quick`, only [`QUICK_SCHEMES`] in the main study; otherwise every scheme of
/// the FMU's enumeration in the main study, every scheme at the extra payloads, and every GMV
/// scheme at the extra μ factors. Fails if a scheme of spec sec. 9 is missing from the FMU.
pub fn plan(models: &Models, quick: bool) -> Result<Vec<RunSpec>, PaperError> {
    for name in SPEC_SCHEMES {
        models.scheme(name)?;
    }
    if quick {
        return Ok(QUICK_SCHEMES.iter().map(|s| RunSpec::main(s)).collect());
    }
    let names: Vec<&str> = models.schemes.iter().map(|s| s.name.as_str()).collect();
    let mut runs: Vec<RunSpec> = names.iter().map(|s| RunSpec::main(s)).collect();
    for &payload_kg in &PAYLOADS_KG[1..] {
        runs.extend(names.iter().map(|s| RunSpec {
            study: Study::Payload,
            payload_kg,
            ..RunSpec::main(s)
        }));
    }
    for &mu_scale in &MU_SCALES[1..] {
        runs.extend(names.iter().filter(|s| uses_gmv(s)).map(|s| RunSpec {
            study: Study::Mu,
            mu_scale,
            ..RunSpec::main(s)
        }));
    }
    Ok(runs)
}

/// Runs `runs` on `jobs` threads (default: one per core), calling `done` after each run.
/// Every run builds its own system, i.e. its own FMU instances; the loaded FMUs are shared.
pub fn run_all(
    models: &Models,
    runs: &[RunSpec],
    jobs: Option<usize>,
    done: &(dyn Fn(&RunResult) + Sync),
) -> Result<Vec<RunResult>, PaperError> {
    let jobs = jobs.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| PaperError::Pool {
            jobs,
            message: e.to_string(),
        })?;
    pool.install(|| {
        runs.par_iter()
            .map(|spec| {
                let result = run(models, spec)?;
                done(&result);
                Ok(result)
            })
            .collect()
    })
}
