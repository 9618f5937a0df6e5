//! Master algorithms: what happens in one base step (tick) of the system.
//!
//! Both algorithms share the exchange rule for decimated components: a component with
//! decimation `d` starts a step at ticks that are multiples of `d` (step `d*h`, shortened at the
//! end of the run) with its inputs set right before `fmi2DoStep`; its outputs are published when
//! the system time reaches the end of its step, so no component ever sees a value from its future.

use std::collections::HashMap;

use crate::error::{BuildError, StepError};
use crate::system::{Stage, System};

/// One base step of a system.
pub trait MasterAlgorithm {
    /// A short name for messages.
    fn name(&self) -> &'static str;

    /// Advances the system from tick `tick` to `tick + 1`.
    fn step(&mut self, system: &mut System, tick: u64) -> Result<(), StepError>;
}

/// Which algorithm to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Algorithm {
    /// [`Jacobi`].
    #[default]
    Jacobi,
    /// [`GaussSeidel`].
    GaussSeidel,
}

impl Algorithm {
    /// The algorithm object for `system` (Gauss-Seidel computes its order and may find an
    /// algebraic loop).
    pub fn instantiate(self, system: &System) -> Result<Box<dyn MasterAlgorithm>, BuildError> {
        Ok(match self {
            Self::Jacobi => Box::new(Jacobi::new(system)),
            Self::GaussSeidel => Box::new(GaussSeidel::new(system)?),
        })
    }

    /// The algorithm's name and tick plan for `system`. [`Simulation`](crate::Simulation) runs
    /// the plan itself, so a tick is not a virtual call plus a call into the executor.
    pub(crate) fn plan(self, system: &System) -> Result<(&'static str, Vec<Stage>), BuildError> {
        Ok(match self {
            Self::Jacobi => ("jacobi", Jacobi::new(system).plan),
            Self::GaussSeidel => ("gauss-seidel", GaussSeidel::new(system)?.plan),
        })
    }
}

/// Fixed-step Jacobi (strict FMI 2.0 exchange): every due component gets the outputs published
/// at the last communication point, all step, then the new outputs are published.
#[derive(Debug, Clone)]
pub struct Jacobi {
    plan: Vec<Stage>,
}

impl Jacobi {
    /// The tick plan for `system`: each component sets its inputs and steps, then every
    /// component publishes its outputs. Setting a component's inputs right before its own step
    /// rather than all before the first step changes nothing (inputs are read only from the
    /// published outputs, which change only in the second half) and saves a pass over the plan.
    pub fn new(system: &System) -> Self {
        let n = system.len();
        let mut plan: Vec<Stage> = (0..n)
            .filter_map(|c| system.stage(c, true, true, false))
            .collect();
        plan.extend((0..n).filter_map(|c| system.stage(c, false, false, true)));
        Self { plan }
    }
}

impl MasterAlgorithm for Jacobi {
    fn name(&self) -> &'static str {
        "jacobi"
    }

    fn step(&mut self, system: &mut System, tick: u64) -> Result<(), StepError> {
        system.execute(&self.plan, tick)
    }
}

/// Gauss-Seidel: components step one after the other in a fixed order; each sets its inputs from
/// the latest published outputs (the new ones of components already stepped in this tick) right
/// before its step and publishes its outputs right after it.
///
/// The order is computed once: producers before consumers along connections, ties broken by
/// declaration order; inside a feedback loop, edges that leave an output without direct
/// feedthrough (`dependencies=""`) are cut first, so the consumer of a state-like output runs
/// before its producer. A cycle of direct-feedthrough dependencies (an algebraic loop) is
/// refused. An explicit order ([`SystemBuilder::order`](crate::SystemBuilder::order)) replaces
/// the computed one; it is refused if it steps a consumer before the producer of a
/// direct-feedthrough output it reads.
#[derive(Debug, Clone)]
pub struct GaussSeidel {
    order: Vec<usize>,
    plan: Vec<Stage>,
}

impl GaussSeidel {
    /// Computes the step order of `system`.
    pub fn new(system: &System) -> Result<Self, BuildError> {
        check_algebraic_loops(system)?;
        let order = match system.order() {
            Some(order) => {
                check_order(system, order)?;
                order.to_vec()
            }
            None => step_order(system),
        };
        let plan = order
            .iter()
            .filter_map(|&c| system.stage(c, true, true, true))
            .collect();
        Ok(Self { order, plan })
    }

    /// Component indices in step order.
    pub fn order(&self) -> &[usize] {
        &self.order
    }
}

impl MasterAlgorithm for GaussSeidel {
    fn name(&self) -> &'static str {
        "gauss-seidel"
    }

    fn step(&mut self, system: &mut System, tick: u64) -> Result<(), StepError> {
        system.execute(&self.plan, tick)
    }
}

fn variable_name(system: &System, component: usize, variable: usize) -> String {
    let Some(slave) = system.slave(component) else {
        return String::new();
    };
    let name = slave
        .fmu()
        .description()
        .model_variables
        .get(variable)
        .map_or("?", |v| v.name.as_str());
    format!("{}.{name}", slave.name())
}

/// An explicit order must step the producer of every direct-feedthrough output before the
/// consumers connected to it (the same edges the computed order never cuts); edges from outputs
/// without direct feedthrough (`dependencies=""`) may go either way.
fn check_order(system: &System, order: &[usize]) -> Result<(), BuildError> {
    let mut position = vec![0; system.len()];
    for (at, &c) in order.iter().enumerate() {
        if let Some(slot) = position.get_mut(c) {
            *slot = at;
        }
    }
    for connection in system.connections() {
        let (src, dst) = (connection.src, connection.dst);
        if src == dst || position[src] < position[dst] {
            continue;
        }
        let feedthrough = system
            .slave(src)
            .is_some_and(|s| !s.fmu().output_dependencies(connection.src_var).is_empty());
        if feedthrough {
            let name = |c: usize| system.slave(c).map_or("?", |s| s.name()).to_owned();
            return Err(BuildError::OrderAgainstFeedthrough {
                order: system.order_names().to_vec(),
                producer: name(src),
                consumer: name(dst),
                output: variable_name(system, src, connection.src_var),
                input: variable_name(system, dst, connection.dst_var),
            });
        }
    }
    Ok(())
}

/// Finds a cycle in the graph of connected variables: connection edges (output → input) plus,
/// inside each component, input → output where the output depends directly on the input.
fn check_algebraic_loops(system: &System) -> Result<(), BuildError> {
    let mut ids: HashMap<(usize, usize), usize> = HashMap::new();
    let mut nodes: Vec<(usize, usize)> = Vec::new();
    let mut id = |key: (usize, usize), nodes: &mut Vec<(usize, usize)>| {
        *ids.entry(key).or_insert_with(|| {
            nodes.push(key);
            nodes.len() - 1
        })
    };
    let mut edges: Vec<(usize, usize)> = Vec::new();
    for c in system.connections() {
        let from = id((c.src, c.src_var), &mut nodes);
        let to = id((c.dst, c.dst_var), &mut nodes);
        edges.push((from, to));
    }
    // Feedthrough edges between connected inputs and connected outputs of one component.
    let connected = nodes.clone();
    for &(component, output) in &connected {
        let Some(slave) = system.slave(component) else {
            continue;
        };
        let is_output = system
            .connections()
            .iter()
            .any(|c| c.src == component && c.src_var == output);
        if !is_output {
            continue;
        }
        for input in slave.fmu().output_dependencies(output) {
            if connected.contains(&(component, input)) {
                let from = id((component, input), &mut nodes);
                let to = id((component, output), &mut nodes);
                edges.push((from, to));
            }
        }
    }
    let mut adjacency = vec![Vec::new(); nodes.len()];
    for (from, to) in edges {
        adjacency[from].push(to);
    }
    if let Some(cycle) = find_cycle(&adjacency) {
        return Err(BuildError::AlgebraicLoop {
            cycle: cycle
                .iter()
                .map(|&node| variable_name(system, nodes[node].0, nodes[node].1))
                .collect(),
        });
    }
    Ok(())
}

/// A cycle as a node list with the first node repeated at the end (iterative DFS).
fn find_cycle(adjacency: &[Vec<usize>]) -> Option<Vec<usize>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Active,
        Done,
    }
    let mut mark = vec![Mark::New; adjacency.len()];
    for root in 0..adjacency.len() {
        if mark[root] != Mark::New {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        mark[root] = Mark::Active;
        while let Some(&mut (node, ref mut next)) = stack.last_mut() {
            if let Some(&successor) = adjacency[node].get(*next) {
                *next += 1;
                match mark[successor] {
                    Mark::New => {
                        mark[successor] = Mark::Active;
                        stack.push((successor, 0));
                    }
                    Mark::Active => {
                        let start = stack.iter().position(|(n, _)| *n == successor)?;
                        let mut cycle: Vec<usize> =
                            stack[start..].iter().map(|(n, _)| *n).collect();
                        cycle.push(successor);
                        return Some(cycle);
                    }
                    Mark::Done => {}
                }
            } else {
                mark[node] = Mark::Done;
                stack.pop();
            }
        }
    }
    None
}

/// Strongly connected components (Tarjan); returns the component id of every node.
fn strongly_connected(adjacency: &[Vec<usize>]) -> Vec<usize> {
    struct Tarjan<'a> {
        adjacency: &'a [Vec<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on_stack: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        scc: Vec<usize>,
        sccs: usize,
    }
    impl Tarjan<'_> {
        fn visit(&mut self, v: usize) {
            self.index[v] = Some(self.next);
            self.low[v] = self.next;
            self.next += 1;
            self.stack.push(v);
            self.on_stack[v] = true;
            for &w in &self.adjacency[v] {
                match self.index[w] {
                    None => {
                        self.visit(w);
                        self.low[v] = self.low[v].min(self.low[w]);
                    }
                    Some(index) if self.on_stack[w] => self.low[v] = self.low[v].min(index),
                    Some(_) => {}
                }
            }
            if Some(self.low[v]) == self.index[v] {
                while let Some(w) = self.stack.pop() {
                    self.on_stack[w] = false;
                    self.scc[w] = self.sccs;
                    if w == v {
                        break;
                    }
                }
                self.sccs += 1;
            }
        }
    }
    let n = adjacency.len();
    let mut tarjan = Tarjan {
        adjacency,
        index: vec![None; n],
        low: vec![0; n],
        on_stack: vec![false; n],
        stack: Vec::new(),
        next: 0,
        scc: vec![0; n],
        sccs: 0,
    };
    for v in 0..n {
        if tarjan.index[v].is_none() {
            tarjan.visit(v);
        }
    }
    tarjan.scc
}

/// Kahn's algorithm over `nodes` with `edges`, always taking the smallest ready node (so the
/// declaration order breaks ties); if a cycle remains, its smallest node is taken.
fn ordered(nodes: &[usize], edges: &[(usize, usize)]) -> Vec<usize> {
    let mut remaining: Vec<usize> = nodes.to_vec();
    remaining.sort_unstable();
    let mut order = Vec::with_capacity(nodes.len());
    while !remaining.is_empty() {
        let ready = remaining
            .iter()
            .position(|&v| {
                !edges
                    .iter()
                    .any(|&(from, to)| to == v && from != v && remaining.contains(&from))
            })
            .unwrap_or(0);
        order.push(remaining.remove(ready));
    }
    order
}

/// Producers before consumers; inside feedback loops, edges from outputs without direct
/// feedthrough are ignored for ordering.
fn step_order(system: &System) -> Vec<usize> {
    let n = system.len();
    let mut adjacency = vec![Vec::new(); n];
    for c in system.connections() {
        if c.src != c.dst && !adjacency[c.src].contains(&c.dst) {
            adjacency[c.src].push(c.dst);
        }
    }
    let scc = strongly_connected(&adjacency);
    let sccs = scc.iter().copied().max().map_or(0, |m| m + 1);
    // Order the condensation, each SCC represented by its smallest member.
    let representative: Vec<usize> = (0..sccs)
        .map(|s| (0..n).find(|&v| scc[v] == s).unwrap_or(0))
        .collect();
    let mut scc_edges: Vec<(usize, usize)> = Vec::new();
    for (from, targets) in adjacency.iter().enumerate() {
        for &to in targets {
            if scc[from] != scc[to] {
                scc_edges.push((representative[scc[from]], representative[scc[to]]));
            }
        }
    }
    let scc_order = ordered(&representative, &scc_edges);

    let mut order = Vec::with_capacity(n);
    for head in scc_order {
        let members: Vec<usize> = (0..n).filter(|&v| scc[v] == scc[head]).collect();
        let strong: Vec<(usize, usize)> = system
            .connections()
            .iter()
            .filter(|c| c.src != c.dst && scc[c.src] == scc[head] && scc[c.dst] == scc[head])
            .filter(|c| {
                system
                    .slave(c.src)
                    .is_some_and(|s| !s.fmu().output_dependencies(c.src_var).is_empty())
            })
            .map(|c| (c.src, c.dst))
            .collect();
        order.extend(ordered(&members, &strong));
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycle_is_found_and_closed() {
        let adjacency = vec![vec![1], vec![2], vec![0], vec![]];
        assert_eq!(find_cycle(&adjacency), Some(vec![0, 1, 2, 0]));
        assert_eq!(find_cycle(&[vec![1], vec![2], vec![]]), None);
    }

    #[test]
    fn sccs_group_loops() {
        let scc = strongly_connected(&[vec![1], vec![0, 2], vec![]]);
        assert_eq!(scc[0], scc[1]);
        assert_ne!(scc[0], scc[2]);
    }

    #[test]
    fn kahn_respects_edges_and_breaks_ties_by_index() {
        assert_eq!(ordered(&[0, 1, 2], &[(2, 0)]), vec![1, 2, 0]);
        // A remaining cycle is broken at its smallest node.
        assert_eq!(ordered(&[0, 1], &[(0, 1), (1, 0)]), vec![0, 1]);
    }
}
