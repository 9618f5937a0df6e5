//! The relative tolerance of the robot FMUs' integrator, shared by the plant and the split
//! plant's two FMUs.

use fmi2_export::Context;
use fmi2_export::fmi2_sys::fmi2Status;
use fmi2_export::logging::Category;

/// The smallest `solver.rtol` (and host tolerance) used: below it dopri5's steps vanish in the
/// rounding of the time.
pub const RTOL_MIN: f64 = 1e-14;
/// The largest: above it the results no longer resemble the plant's.
pub const RTOL_MAX: f64 = 1e-2;

/// The relative tolerance to integrate with: the host's from `fmi2SetupExperiment` if it gave one,
/// else `own` (`solver.rtol`, already within its range).
///
/// A host tolerance outside `RTOL_MIN..=RTOL_MAX` is brought into it, with a warning: `1e300` had
/// been accepted and failed the first step. One that is not a positive number, which the export
/// layer already refuses in `fmi2SetupExperiment`, would be ignored the same way.
pub fn relative_tolerance(ctx: &Context<'_>, own: f64) -> f64 {
    let Some(host) = ctx.tolerance else {
        return own;
    };
    let used = if host.is_nan() || host <= 0.0 {
        own
    } else {
        host.clamp(RTOL_MIN, RTOL_MAX)
    };
    if used != host {
        ctx.logger.log(
            fmi2Status::fmi2Warning,
            Category::StatusWarning,
            &format!(
                "the tolerance {} of fmi2SetupExperiment is {}; integrating at rtol = {}",
                fmi2_export::Short(host),
                if host.is_nan() || host <= 0.0 {
                    "not a positive number".to_owned()
                } else {
                    format!(
                        "outside {}..{}",
                        fmi2_export::Short(RTOL_MIN),
                        fmi2_export::Short(RTOL_MAX)
                    )
                },
                fmi2_export::Short(used)
            ),
        );
    }
    used
}
