//! Algebraic loops of the coupling loop: found once in the variable graph, solved at every
//! communication point by fixed-point iteration on the loop's inputs, then by Newton with a
//! finite-difference Jacobian where the iteration does not converge.

use model_description::BaseType;
use nalgebra::{DMatrix, DVector};

use super::{Coupling, Input, identity};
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
        for l in 0..coupling.loops.len() {
            // Every other input of the loop's components at this point, not as fed at the
            // step's start.
            for j in 0..coupling.loops[l].consumers.len() {
                let c = coupling.loops[l].consumers[j];
                self.apply_all_inputs(c, n)?;
            }
            let size = coupling.loops[l].inputs.len();
            let mut x = DVector::from_iterator(
                size,
                coupling.loops[l].inputs.iter().map(|(_, input)| {
                    input
                        .conversion
                        .apply(self.real.out_value(input.source as usize))
                }),
            );
            let mut converged = false;
            let mut last_change = f64::INFINITY;
            for _ in 0..solver.fixed_point_iterations {
                let g = self.loop_image(coupling, l, &x, n)?;
                let change = max_change(&g, &x);
                x = g;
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
                    x = DVector::from_iterator(
                        size,
                        coupling.loops[l].inputs.iter().map(|(_, input)| {
                            input.conversion.apply(
                                coupling
                                    .history
                                    .get(input.source as usize)
                                    .copied()
                                    .unwrap_or(0.0),
                            )
                        }),
                    );
                }
                for _ in 0..solver.newton_iterations {
                    let g = self.loop_image(coupling, l, &x, n)?;
                    let residual = &g - &x;
                    if max_change(&g, &x) <= solver.tolerance {
                        converged = true;
                        x = g;
                        break;
                    }
                    // J = dG/dx - I, column by column.
                    let mut jacobian = DMatrix::zeros(size, size);
                    for j in 0..size {
                        let delta = 1e-7 * x[j].abs().max(1.0);
                        let mut xj = x.clone();
                        xj[j] += delta;
                        let gj = self.loop_image(coupling, l, &xj, n)?;
                        let column = (&gj - &xj - &residual) / delta;
                        jacobian.set_column(j, &column);
                    }
                    let Some(step) = jacobian.lu().solve(&(-&residual)) else {
                        break;
                    };
                    x += step;
                }
            }
            // Leave the FMUs with the inputs whose outputs are published.
            let g = self.loop_image(coupling, l, &x, n)?;
            if !converged || max_change(&g, &x) > solver.tolerance.sqrt() {
                let residual = max_change(&g, &x);
                return Err(StepError::AlgebraicLoop {
                    inputs: coupling.loops[l].names.clone(),
                    time: self.clock.time(n),
                    residual,
                });
            }
        }
        Ok(())
    }

    /// Sets loop `l`'s inputs to `x`, reads its outputs (published) and returns the inputs
    /// they give.
    fn loop_image(
        &mut self,
        coupling: &mut Coupling,
        l: usize,
        x: &DVector<f64>,
        n: u64,
    ) -> Result<DVector<f64>, StepError> {
        coupling.report.loop_evaluations += 1;
        let algebraic = &coupling.loops[l];
        for (j, (c, input)) in algebraic.inputs.iter().enumerate() {
            coupling.report.calls += 1;
            if let Err(source) = self.components[*c].slave.set_real(&[input.vr], &[x[j]]) {
                return Err(self.fmi_error(*c, n, source));
            }
        }
        for &c in &algebraic.owners {
            let span = self.components[c].ports.real.output;
            coupling.report.calls += 1;
            let slave = &mut self.components[c].slave;
            if let Err(source) = self.real.publish(slave, span) {
                return Err(self.fmi_error(c, n, source));
            }
        }
        Ok(DVector::from_iterator(
            algebraic.inputs.len(),
            algebraic.inputs.iter().map(|(_, input)| {
                input
                    .conversion
                    .apply(self.real.out_value(input.source as usize))
            }),
        ))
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
