//! Algebraic loops of the coupling loop: found once in the variable graph, solved at every
//! communication point by fixed-point iteration on the loop's inputs, then by Newton with a
//! finite-difference Jacobian where the iteration does not converge. Each loop owns its work
//! vectors and Jacobian, sized once when the loop is found: solving at a communication point
//! allocates nothing (tests/hot_path.rs).

use model_description::BaseType;
use nalgebra::{DMatrix, DVector};

use super::{Coupling, Input, LoopSolver, identity};
use crate::algorithm::{DependencyGraph, strongly_connected};
use crate::error::StepError;
use crate::system::System;

/// One algebraic loop: its Real inputs and the components whose outputs close it.
#[derive(Debug)]
pub(super) struct AlgebraicLoop {
    /// (component, input).
    inputs: Vec<(usize, Input)>,
    /// Components with outputs in the loop, each with its published span.
    owners: Vec<usize>,
    /// Components with inputs in the loop, each once.
    consumers: Vec<usize>,
    names: Vec<String>,
    work: Work,
}

/// The buffers of one loop's solve, each of the loop's size.
#[derive(Debug)]
struct Work {
    /// The iterate.
    x: DVector<f64>,
    /// The loop's image of `x`.
    g: DVector<f64>,
    /// `g - x`.
    residual: DVector<f64>,
    /// `x` moved along one coordinate, and its image, for a Jacobian column.
    xj: DVector<f64>,
    gj: DVector<f64>,
    /// The Jacobian, factorized in place into its LU factors.
    jacobian: DMatrix<f64>,
    /// The row swaps of the factorization, in order.
    swaps: Vec<(usize, usize)>,
    /// The right-hand side, then Newton's step.
    step: DVector<f64>,
}

impl Work {
    fn new(size: usize) -> Self {
        Self {
            x: DVector::zeros(size),
            g: DVector::zeros(size),
            residual: DVector::zeros(size),
            xj: DVector::zeros(size),
            gj: DVector::zeros(size),
            jacobian: DMatrix::zeros(size, size),
            swaps: Vec::with_capacity(size),
            step: DVector::zeros(size),
        }
    }
}

/// The algebraic loops of `system`: strongly connected parts of its variable graph with more
/// than one node, through Real connections only (others are reported by the builder).
pub(super) fn find_loops(system: &System) -> Vec<AlgebraicLoop> {
    let graph = DependencyGraph::of(system);
    let mut loops = Vec::new();
    // Tarjan's order is reverse topological: upstream loops first.
    for scc in strongly_connected(&graph.adjacency).into_iter().rev() {
        if scc.len() < 2 {
            continue;
        }
        // A decimated component's outputs are published at the end of its period only; a loop
        // through one runs lagged, as under Jacobi.
        if scc
            .iter()
            .any(|&node| system.components[graph.nodes[node].0].decimation > 1)
        {
            continue;
        }
        let mut inputs = Vec::new();
        let mut owners = Vec::new();
        let mut names = Vec::new();
        for &node in &scc {
            let connection = system.connections[graph.connection[node]];
            if connection.ty != BaseType::Real {
                continue;
            }
            if graph.is_output[node] {
                owners.push(connection.src);
            } else {
                let slot = system.slots[graph.connection[node]] as usize;
                inputs.push((
                    connection.dst,
                    Input {
                        vr: connection.dst_vr,
                        source: system.real.source_of(slot),
                        conversion: system.real.conversion_of(slot).unwrap_or_else(identity),
                    },
                ));
                let slave = &system.components[connection.dst].slave;
                let name = slave
                    .fmu()
                    .description()
                    .model_variables
                    .get(connection.dst_var)
                    .map_or("?", |v| v.name.as_str());
                names.push(format!("{}.{name}", slave.name()));
            }
        }
        owners.sort_unstable();
        owners.dedup();
        let mut consumers: Vec<usize> = inputs.iter().map(|(c, _)| *c).collect();
        consumers.sort_unstable();
        consumers.dedup();
        if !inputs.is_empty() {
            loops.push(AlgebraicLoop {
                work: Work::new(inputs.len()),
                inputs,
                owners,
                consumers,
                names,
            });
        }
    }
    loops
}

impl System {
    /// Solves every algebraic loop at tick `n`: fixed-point iteration on the loop's inputs,
    /// then Newton with a finite-difference Jacobian if that does not converge.
    pub(super) fn solve_loops(&mut self, coupling: &mut Coupling, n: u64) -> Result<(), StepError> {
        let Some(solver) = coupling.options.loops else {
            return Ok(());
        };
        // Out of `coupling` while they are solved (moving a Vec allocates nothing), so that
        // a loop's buffers and the coupling's report and history can be borrowed together.
        let mut loops = std::mem::take(&mut coupling.loops);
        let mut result = Ok(());
        for algebraic in &mut loops {
            result = self.solve_loop(coupling, algebraic, solver, n);
            if result.is_err() {
                break;
            }
        }
        coupling.loops = loops;
        result
    }

    /// Solves one loop at tick `n`, in its own buffers.
    fn solve_loop(
        &mut self,
        coupling: &mut Coupling,
        algebraic: &mut AlgebraicLoop,
        solver: LoopSolver,
        n: u64,
    ) -> Result<(), StepError> {
        let AlgebraicLoop {
            inputs,
            owners,
            consumers,
            names,
            work,
        } = algebraic;
        let Work {
            x,
            g,
            residual,
            xj,
            gj,
            jacobian,
            swaps,
            step,
        } = work;
        // Every other input of the loop's components at this point, not as fed at the step's
        // start.
        for &c in consumers.iter() {
            self.apply_all_inputs(c, n)?;
        }
        let size = inputs.len();
        for (x, (_, input)) in x.iter_mut().zip(inputs.iter()) {
            *x = input
                .conversion
                .apply(self.real.out_value(input.source as usize));
        }
        let mut converged = false;
        let mut last_change = f64::INFINITY;
        for _ in 0..solver.fixed_point_iterations {
            self.loop_image(coupling, inputs, owners, x, g, n)?;
            let change = max_change(g, x);
            // The image is the next iterate.
            std::mem::swap(x, g);
            if change <= solver.tolerance {
                converged = true;
                break;
            }
            // Diverging: hand over to Newton at once.
            if change > last_change && change > 1.0 {
                break;
            }
            last_change = change;
        }
        if !converged {
            coupling.report.newton_solves += 1;
            if !x.iter().all(|v| v.is_finite()) {
                for (x, (_, input)) in x.iter_mut().zip(inputs.iter()) {
                    *x = input.conversion.apply(
                        coupling
                            .history
                            .get(input.source as usize)
                            .copied()
                            .unwrap_or(0.0),
                    );
                }
            }
            for _ in 0..solver.newton_iterations {
                self.loop_image(coupling, inputs, owners, x, g, n)?;
                for i in 0..size {
                    residual[i] = g[i] - x[i];
                }
                if max_change(g, x) <= solver.tolerance {
                    converged = true;
                    std::mem::swap(x, g);
                    break;
                }
                // J = dG/dx - I, column by column (every entry written: no zeroing needed).
                for j in 0..size {
                    let delta = 1e-7 * x[j].abs().max(1.0);
                    xj.copy_from(x);
                    xj[j] += delta;
                    self.loop_image(coupling, inputs, owners, xj, gj, n)?;
                    for i in 0..size {
                        jacobian[(i, j)] = (gj[i] - xj[i] - residual[i]) / delta;
                    }
                }
                lu_in_place(jacobian, swaps);
                for i in 0..size {
                    step[i] = -residual[i];
                }
                if !lu_solve_in_place(jacobian, swaps, step) {
                    break;
                }
                *x += &*step;
            }
        }
        // Leave the FMUs with the inputs whose outputs are published.
        self.loop_image(coupling, inputs, owners, x, g, n)?;
        if !converged || max_change(g, x) > solver.tolerance.sqrt() {
            let residual = max_change(g, x);
            return Err(StepError::AlgebraicLoop {
                inputs: names.clone(),
                time: self.clock.time(n),
                residual,
            });
        }
        Ok(())
    }

    /// Sets a loop's `inputs` to `x`, reads its `owners`' outputs (published) and writes the
    /// inputs they give into `g`.
    fn loop_image(
        &mut self,
        coupling: &mut Coupling,
        inputs: &[(usize, Input)],
        owners: &[usize],
        x: &DVector<f64>,
        g: &mut DVector<f64>,
        n: u64,
    ) -> Result<(), StepError> {
        coupling.report.loop_evaluations += 1;
        for (j, (c, input)) in inputs.iter().enumerate() {
            coupling.report.calls += 1;
            if let Err(source) = self.components[*c].slave.set_real(&[input.vr], &[x[j]]) {
                return Err(self.fmi_error(*c, n, source));
            }
        }
        for &c in owners {
            let span = self.components[c].ports.real.output;
            coupling.report.calls += 1;
            let slave = &mut self.components[c].slave;
            if let Err(source) = self.real.publish(slave, span) {
                return Err(self.fmi_error(c, n, source));
            }
        }
        for (g, (_, input)) in g.iter_mut().zip(inputs) {
            *g = input
                .conversion
                .apply(self.real.out_value(input.source as usize));
        }
        Ok(())
    }
}

/// The largest change between `new` and `old`, relative to `max(1, |old|)`.
fn max_change(new: &DVector<f64>, old: &DVector<f64>) -> f64 {
    new.iter()
        .zip(old.iter())
        .map(|(a, b)| {
            let d = (a - b).abs() / b.abs().max(1.0);
            if d.is_nan() { f64::INFINITY } else { d }
        })
        .fold(0.0, f64::max)
}

/// LU factorization with partial pivoting of the square `m`, in place, its row swaps in
/// `swaps`: nalgebra's `LU::new` operation for operation (so that Newton's steps are bit for bit
/// those of `m.lu().solve(..)`, see the test below), without its allocations (the permutation,
/// and the matrix it consumes).
pub(super) fn lu_in_place(m: &mut DMatrix<f64>, swaps: &mut Vec<(usize, usize)>) {
    let size = m.nrows();
    swaps.clear();
    for i in 0..size {
        // The first largest magnitude on or below the diagonal (nalgebra's `icamax`).
        let mut piv = i;
        let mut largest = m[(i, i)].abs();
        for r in i + 1..size {
            if m[(r, i)].abs() > largest {
                largest = m[(r, i)].abs();
                piv = r;
            }
        }
        let diag = m[(piv, i)];
        if diag == 0.0 {
            // No non-zero entry in this column: nothing to eliminate (the solve then fails).
            continue;
        }
        let swap = piv != i;
        if swap {
            swaps.push((i, piv));
            for col in 0..=i {
                m.swap((i, col), (piv, col));
            }
        }
        let inv_diag = 1.0 / diag;
        for r in i + 1..size {
            m[(r, i)] *= inv_diag;
        }
        for k in i + 1..size {
            if swap {
                m.swap((i, k), (piv, k));
            }
            let pivot = m[(i, k)];
            for r in i + 1..size {
                // nalgebra's axpy: -pivot * coefficient * 1 + 1 * entry.
                m[(r, k)] += -pivot * m[(r, i)];
            }
        }
    }
}

/// Solves `LU x = b` in place for the factors and swaps of [`lu_in_place`]; false if `U` is
/// singular (nalgebra's `LU::solve_mut`).
pub(super) fn lu_solve_in_place(
    lu: &DMatrix<f64>,
    swaps: &[(usize, usize)],
    b: &mut DVector<f64>,
) -> bool {
    for &(i, piv) in swaps {
        b.swap_rows(i, piv);
    }
    let _ = lu.solve_lower_triangular_with_diag_mut(b, 1.0);
    lu.solve_upper_triangular_mut(b)
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::{lu_in_place, lu_solve_in_place};

    /// The in-place LU solves exactly as nalgebra's `lu().solve()`, the solve it replaced:
    /// bit for bit, with and without row swaps, and failing on the same singular matrices.
    #[test]
    fn in_place_lu_is_nalgebras_bit_for_bit() {
        // A fixed linear congruential sequence in [-1, 1): reproducible, no dependency.
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let mut swapped = 0;
        let mut singular = 0;
        for case in 0..400 {
            let size = 1 + case % 6;
            let mut m = DMatrix::from_fn(size, size, |_, _| next());
            // Some with a zero column or a repeated row: singular.
            if case % 7 == 3 {
                m.column_mut(size / 2).fill(0.0);
            }
            if case % 11 == 5 && size > 1 {
                let row = m.row(0).clone_owned();
                m.set_row(size - 1, &row);
            }
            let b = DVector::from_fn(size, |_, _| next());
            let expected = m.clone().lu().solve(&b);
            let mut lu = m.clone();
            let mut swaps = Vec::new();
            lu_in_place(&mut lu, &mut swaps);
            swapped += usize::from(!swaps.is_empty());
            let mut x = b.clone();
            let solved = lu_solve_in_place(&lu, &swaps, &mut x);
            match expected {
                Some(expected) => {
                    assert!(solved, "case {case}: {m}");
                    let bits = |v: &DVector<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&x), bits(&expected), "case {case}: {m}");
                }
                None => {
                    assert!(!solved, "case {case}: {m}");
                    singular += 1;
                }
            }
        }
        assert!(swapped > 100 && singular > 10, "{swapped} {singular}");
    }
}
