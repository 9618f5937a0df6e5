//! Newton on the interface of an iterated communication step.
//!
//! An iterated step looks for the end values `Y` of the coupling outputs that reproduce
//! themselves: stepping every continuous component with each input's polynomial fitted through
//! `Y` gives outputs `G(Y)`, and the step is settled when `G(Y) = Y`. The fixed-point iteration
//! `Y <- G(Y)` contracts only while the step is short against the stiffest coupled mode (the
//! oil column of the split plant); past that it diverges. Newton on `F(Y) = G(Y) - Y`, with
//! `dG/dY` by finite differences through rollback, converges there too. What it cannot change
//! is the stability of the implicit scheme itself (polynomials through past points and the
//! step's end), which still bounds the step (docs/COSIM.md).
//!
//! The unknowns are the extrapolated outputs that some continuous component reads. A column of
//! the Jacobian moves one unknown and re-steps only the components that read it and own
//! unknowns; the other rows stay zero. The factorized Jacobian is kept and reused (a chord
//! iteration) while it still makes the iteration contract and the step length is near the one
//! it was computed at: computing it costs one extra component step per unknown and reader.

use nalgebra::{DMatrix, DVector};

use super::loops::{lu_in_place, lu_solve_in_place};
use super::{Consumer, Coupling};
use crate::error::StepError;
use crate::system::System;

/// How far a Jacobian column moves its unknown, relative to `max(|y|, nominal)`: well above
/// the integrators' noise (their relative tolerance), well below the solution's curvature.
const PERTURBATION: f64 = 1e-6;

/// A Jacobian serves steps up to this far from its own length, relative to it.
const REUSE: f64 = 0.25;

/// A reused Jacobian is recomputed when one repetition shrinks the change by less than this.
const CONTRACTION: f64 = 0.25;

/// The interface Newton's resolved unknowns and its buffers, sized once.
#[derive(Debug)]
pub(super) struct InterfaceNewton {
    /// Published positions of the unknowns.
    unknowns: Vec<usize>,
    /// Per unknown: the consumers (indices into `Coupling::consumers`) that read it.
    readers: Vec<Vec<usize>>,
    /// Per unknown: the consumer whose output it is (`usize::MAX` for none).
    owner: Vec<usize>,
    /// The end values the step assumed, `Y`.
    assumed: Vec<f64>,
    /// The outputs they gave, `G(Y)`.
    image: Vec<f64>,
    /// `I - dG/dY`, factorized in place.
    jacobian: DMatrix<f64>,
    swaps: Vec<(usize, usize)>,
    /// The residual, then Newton's correction.
    correction: DVector<f64>,
    /// Published Real outputs of the base evaluation, put back after each column.
    published: Vec<f64>,
    /// The step (base steps) the factorized Jacobian belongs to; 0 for none.
    k: u64,
}

impl InterfaceNewton {
    /// The unknowns of `consumers` among the published outputs (`extrapolated` per output).
    pub(super) fn new(consumers: &[Consumer], extrapolated: &[bool]) -> Self {
        let reads = |i: usize, p: usize| consumers[i].inputs.iter().any(|x| x.source as usize == p);
        let unknowns: Vec<usize> = (0..extrapolated.len())
            .filter(|&p| extrapolated[p] && (0..consumers.len()).any(|i| reads(i, p)))
            .collect();
        let owner: Vec<usize> = unknowns
            .iter()
            .map(|&p| {
                consumers
                    .iter()
                    .position(|c| c.outputs.contains(&p))
                    .unwrap_or(usize::MAX)
            })
            .collect();
        // A reader that owns no unknown only fills rows that stay zero: not re-stepped.
        let readers = unknowns
            .iter()
            .map(|&p| {
                (0..consumers.len())
                    .filter(|&i| reads(i, p) && owner.contains(&i))
                    .collect()
            })
            .collect();
        let m = unknowns.len();
        Self {
            readers,
            owner,
            assumed: vec![0.0; m],
            image: vec![0.0; m],
            jacobian: DMatrix::zeros(m, m),
            swaps: Vec::with_capacity(m),
            correction: DVector::zeros(m),
            published: vec![0.0; extrapolated.len()],
            k: 0,
            unknowns,
        }
    }

    /// Whether the kept Jacobian may serve a step of `k` base steps: `dG/dY` changes with the
    /// step's length, so one of a length far from `k` would make a poor chord.
    fn fits(&self, k: u64) -> bool {
        self.k != 0 && (k as f64 / self.k as f64 - 1.0).abs() <= REUSE
    }
}

impl System {
    /// Refits the polynomials of an iterated step of `k` base steps from tick `n` for its next
    /// repetition: the unknowns through Newton's new end values, every other extrapolated
    /// output through its actual one. `stale` asks for a new Jacobian even if one of this step
    /// length is kept. Call with every consumer just stepped from the saved states; leaves them
    /// to be restored.
    pub(super) fn newton_refit(
        &mut self,
        coupling: &mut Coupling,
        n: u64,
        t: f64,
        k: u64,
        stale: bool,
        finishing: Option<(usize, Option<f64>)>,
    ) -> Result<(), StepError> {
        let h = k as f64 * self.clock.step;
        let Some(mut newton) = coupling.newton.take() else {
            return Ok(());
        };
        for (j, &p) in newton.unknowns.iter().enumerate() {
            newton.assumed[j] = coupling.at(p, h);
            newton.image[j] = self.real.out_value(p);
        }
        let mut result = Ok(());
        if stale || !newton.fits(k) {
            result = self.interface_jacobian(coupling, &mut newton, n, t, k, finishing);
        }
        let solved = result.is_ok() && {
            for j in 0..newton.unknowns.len() {
                newton.correction[j] = newton.image[j] - newton.assumed[j];
            }
            newton.k != 0
                && lu_solve_in_place(&newton.jacobian, &newton.swaps, &mut newton.correction)
                && newton.correction.iter().all(|d| d.is_finite())
        };
        self.refit_to_outputs(coupling, h);
        if solved {
            for (j, &p) in newton.unknowns.iter().enumerate() {
                coupling.fit(p, h, newton.assumed[j] + newton.correction[j]);
            }
        } else {
            // A singular Jacobian: this repetition is a fixed-point one, and the next computes
            // the Jacobian anew.
            newton.k = 0;
        }
        coupling.newton = Some(newton);
        result
    }

    /// `I - dG/dY` at the assumed end values, by one re-step of each unknown's readers per
    /// unknown, factorized into `newton.jacobian`.
    fn interface_jacobian(
        &mut self,
        coupling: &mut Coupling,
        newton: &mut InterfaceNewton,
        n: u64,
        t: f64,
        k: u64,
        finishing: Option<(usize, Option<f64>)>,
    ) -> Result<(), StepError> {
        let h = k as f64 * self.clock.step;
        coupling.report.jacobians += 1;
        newton.k = 0;
        for (p, value) in newton.published.iter_mut().enumerate() {
            *value = self.real.out_value(p);
        }
        let m = newton.unknowns.len();
        for j in 0..m {
            let p = newton.unknowns[j];
            let y = newton.assumed[j];
            let delta = PERTURBATION * y.abs().max(coupling.scale[p]);
            coupling.fit(p, h, y + delta);
            for r in 0..newton.readers[j].len() {
                self.restep_consumer(coupling, newton.readers[j][r], n, t, k)?;
            }
            self.finishing = finishing;
            for row in 0..m {
                let moved = newton.readers[j].contains(&newton.owner[row]);
                let derivative = if moved {
                    (self.real.out_value(newton.unknowns[row]) - newton.image[row]) / delta
                } else {
                    0.0
                };
                newton.jacobian[(row, j)] = f64::from(u8::from(row == j)) - derivative;
            }
            for &i in &newton.readers[j] {
                for q in coupling.consumers[i].outputs.clone() {
                    self.real.set_out_value(q, newton.published[q]);
                }
            }
            coupling.fit(p, h, y);
        }
        lu_in_place(&mut newton.jacobian, &mut newton.swaps);
        newton.k = k;
        Ok(())
    }
}

/// Whether a repetition that moved the end values by `change` after one that moved them by
/// `previous` calls for a new Jacobian.
pub(super) fn contracts_too_slowly(change: f64, previous: f64) -> bool {
    change > CONTRACTION * previous
}
