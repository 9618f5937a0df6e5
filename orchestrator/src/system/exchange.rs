//! The exchange buffers: per base type, the connected outputs grouped by component (one `get`
//! per component), their latest published values, and the connected inputs grouped by component
//! (one `set` per component), each with the position of its source value.
//!
//! The buffers are laid out once, when the system is built; stepping only copies values between
//! them and the FMUs, so it allocates nothing and looks nothing up.

use std::collections::HashMap;
use std::ops::Range;

use fmi2_import::FmiError;

use super::Connection;
use crate::slave::Slave;
use crate::units::Conversion;

/// The types exchanged over connections, with their batched get and set calls. (`Clone` rather
/// than `Copy`, for the String exchange.)
pub(crate) trait Scalar: Clone + Default {
    fn get(slave: &mut Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), FmiError>;
    /// Sets connected inputs: for a hosted component staged until its next call that needs an
    /// answer (see [`Slave::stage_real`]).
    fn set(slave: &mut Slave, vrs: &[u32], values: &[Self]) -> Result<(), FmiError>;
    /// Converts the value between units (Real only; the builder converts nothing else).
    #[inline]
    fn convert(&mut self, conversion: Conversion) {
        let _ = conversion;
    }
}

impl Scalar for f64 {
    #[inline(always)]
    fn get(slave: &mut Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), FmiError> {
        slave.get_real(vrs, out)
    }
    #[inline(always)]
    fn set(slave: &mut Slave, vrs: &[u32], values: &[Self]) -> Result<(), FmiError> {
        slave.stage_real(vrs, values)
    }
    #[inline]
    fn convert(&mut self, conversion: Conversion) {
        *self = conversion.apply(*self);
    }
}

impl Scalar for i32 {
    #[inline]
    fn get(slave: &mut Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), FmiError> {
        slave.get_integer(vrs, out)
    }
    #[inline]
    fn set(slave: &mut Slave, vrs: &[u32], values: &[Self]) -> Result<(), FmiError> {
        slave.stage_integer(vrs, values)
    }
}

impl Scalar for bool {
    #[inline]
    fn get(slave: &mut Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), FmiError> {
        slave.get_boolean(vrs, out)
    }
    #[inline]
    fn set(slave: &mut Slave, vrs: &[u32], values: &[Self]) -> Result<(), FmiError> {
        slave.stage_boolean(vrs, values)
    }
}

/// Strings: `fmi2GetString` copies each value into its buffer (reusing its capacity), and
/// `fmi2SetString` needs the values as `&str`, collected per call; so String connections
/// allocate when they exchange, unlike the other types.
impl Scalar for String {
    fn get(slave: &mut Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), FmiError> {
        slave.get_string(vrs, out)
    }
    fn set(slave: &mut Slave, vrs: &[u32], values: &[Self]) -> Result<(), FmiError> {
        let values: Vec<&str> = values.iter().map(String::as_str).collect();
        slave.set_string(vrs, &values)
    }
}

/// A `u32` range of an exchange buffer (`Copy`, unlike `Range`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Span {
    pub(crate) start: u32,
    pub(crate) end: u32,
}

impl Span {
    #[inline(always)]
    pub(crate) fn range(self) -> Range<usize> {
        self.start as usize..self.end as usize
    }

    #[inline(always)]
    pub(crate) fn is_empty(self) -> bool {
        self.start == self.end
    }
}

/// A component's connected inputs of one type: its span of the input buffers, and where their
/// values come from. When the inputs read a contiguous run of published outputs in the same
/// order (the common case: one input per source, or a bus connected in order), `source` is the
/// start of that run and the values go to `fmi2Set*` straight from the published outputs;
/// otherwise (`gathered`) they are first gathered into the input buffer. Inputs whose values are
/// converted between units are always gathered, then converted (`converted`: their span of the
/// list of conversions), so that the plain path has no conversion to test.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct InPort {
    pub(crate) inputs: Span,
    pub(crate) source: u32,
    pub(crate) gathered: bool,
    pub(crate) converted: Span,
}

/// A component's share of one type's buffers: its inputs and its published outputs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Port {
    pub(crate) input: InPort,
    pub(crate) output: Span,
}

/// The buffers of one base type (see the module documentation).
#[derive(Debug)]
pub(crate) struct Exchange<T> {
    out_vrs: Vec<u32>,
    /// The latest published output values: those of the last communication point, or newer
    /// ones of components already stepped in this tick under Gauss-Seidel.
    out_values: Vec<T>,
    in_vrs: Vec<u32>,
    /// Gathered input values (only for inputs that do not read a contiguous run of outputs).
    in_values: Vec<T>,
    /// For every input, the position of its source in `out_vrs` / `out_values`.
    sources: Vec<u32>,
    /// The inputs converted between units: (position in the input buffers, conversion), in
    /// the order of the input buffers.
    converted: Vec<(u32, Conversion)>,
}

impl<T> Default for Exchange<T> {
    fn default() -> Self {
        Self {
            out_vrs: Vec::new(),
            out_values: Vec::new(),
            in_vrs: Vec::new(),
            in_values: Vec::new(),
            sources: Vec::new(),
            converted: Vec::new(),
        }
    }
}

impl<T: Scalar> Exchange<T> {
    /// Lays out the buffers for `connections` (all of this type; `conversions[i]` converts the
    /// values of connection `i`, if any) of a system of `components` components. Returns every
    /// component's [`Port`] and, for every connection (in the order given), the position of its
    /// input in the input buffers. Linear in the number of connections and components.
    pub(crate) fn prepare(
        &mut self,
        connections: &[&Connection],
        conversions: &[Option<Conversion>],
        components: usize,
    ) -> (Vec<Port>, Vec<u32>) {
        let mut ports = vec![Port::default(); components];
        // Distinct (component, value reference) sources, grouped by component in component
        // order, each group in the order of first use (a stable sort keeps declaration order).
        let mut by_source: Vec<usize> = (0..connections.len()).collect();
        by_source.sort_by_key(|&i| connections[i].src);
        let mut position: HashMap<(usize, u32), u32> = HashMap::with_capacity(connections.len());
        for &i in &by_source {
            let connection = connections[i];
            let key = (connection.src, connection.src_vr);
            if position.contains_key(&key) {
                continue;
            }
            let at = self.out_vrs.len() as u32;
            position.insert(key, at);
            let output = &mut ports[connection.src].output;
            if output.is_empty() {
                *output = Span { start: at, end: at };
            }
            output.end = at + 1;
            self.out_vrs.push(connection.src_vr);
        }
        self.out_values = vec![T::default(); self.out_vrs.len()];

        let mut by_destination: Vec<usize> = (0..connections.len()).collect();
        by_destination.sort_by_key(|&i| connections[i].dst);
        let mut slots = vec![0; connections.len()];
        for &i in &by_destination {
            let connection = connections[i];
            let at = self.in_vrs.len() as u32;
            slots[i] = at;
            let inputs = &mut ports[connection.dst].input.inputs;
            if inputs.is_empty() {
                *inputs = Span { start: at, end: at };
            }
            inputs.end = at + 1;
            self.in_vrs.push(connection.dst_vr);
            self.sources
                .push(position[&(connection.src, connection.src_vr)]);
            if let Some(&Some(conversion)) = conversions.get(i) {
                let converted = &mut ports[connection.dst].input.converted;
                let k = self.converted.len() as u32;
                if converted.is_empty() {
                    *converted = Span { start: k, end: k };
                }
                converted.end = k + 1;
                self.converted.push((at, conversion));
            }
        }
        self.in_values = vec![T::default(); self.in_vrs.len()];
        for port in &mut ports {
            let sources = &self.sources[port.input.inputs.range()];
            let contiguous = sources.windows(2).all(|pair| pair[1] == pair[0] + 1);
            port.input.source = sources.first().copied().unwrap_or_default();
            port.input.gathered = !contiguous || !port.input.converted.is_empty();
        }
        (ports, slots)
    }

    /// The number of published outputs.
    pub(crate) fn outputs(&self) -> usize {
        self.out_vrs.len()
    }

    /// The value reference of published output `position`.
    pub(crate) fn out_vr(&self, position: usize) -> u32 {
        self.out_vrs[position]
    }

    /// The value reference of the input at `slot`.
    pub(crate) fn in_vr(&self, slot: usize) -> u32 {
        self.in_vrs[slot]
    }

    /// The published position of the source of the input at `slot`.
    pub(crate) fn source_of(&self, slot: usize) -> u32 {
        self.sources[slot]
    }

    /// The unit conversion of the input at `slot`, if it has one.
    pub(crate) fn conversion_of(&self, slot: usize) -> Option<Conversion> {
        self.converted
            .binary_search_by_key(&(slot as u32), |&(s, _)| s)
            .ok()
            .map(|k| self.converted[k].1)
    }

    /// The value references of the inputs in `span`.
    pub(crate) fn in_vrs(&self, span: Span) -> &[u32] {
        &self.in_vrs[span.range()]
    }

    /// The value references of the outputs in `span`.
    pub(crate) fn out_vrs(&self, span: Span) -> &[u32] {
        &self.out_vrs[span.range()]
    }

    /// Sets the inputs `vrs` to the published values from `source` on (a port that is not
    /// gathered, with its value references copied by the caller).
    #[inline(always)]
    pub(crate) fn set_from(
        &self,
        slave: &mut Slave,
        vrs: &[u32],
        source: usize,
    ) -> Result<(), FmiError> {
        T::set(slave, vrs, &self.out_values[source..source + vrs.len()])
    }

    /// Reads the outputs `vrs` into the published values from `output` on.
    #[inline(always)]
    pub(crate) fn get_into(
        &mut self,
        slave: &mut Slave,
        vrs: &[u32],
        output: usize,
    ) -> Result<(), FmiError> {
        T::get(slave, vrs, &mut self.out_values[output..output + vrs.len()])
    }

    /// Sets the inputs of `port` from the published outputs.
    #[inline(always)]
    pub(crate) fn apply(&mut self, slave: &mut Slave, port: InPort) -> Result<(), FmiError> {
        let range = port.inputs.range();
        let values = if port.gathered {
            gather(
                &mut self.in_values,
                range.clone(),
                &self.sources[range.clone()],
                &self.out_values,
                &self.converted[port.converted.range()],
            )
        } else {
            let start = port.source as usize;
            &self.out_values[start..start + range.len()]
        };
        T::set(slave, &self.in_vrs[range], values)
    }

    /// Reads the outputs in `span` into the published values.
    #[inline(always)]
    pub(crate) fn publish(&mut self, slave: &mut Slave, span: Span) -> Result<(), FmiError> {
        let range = span.range();
        T::get(
            slave,
            &self.out_vrs[range.clone()],
            &mut self.out_values[range],
        )
    }

    /// Sets the one input at position `slot` of the input buffers from its published source
    /// (initialization).
    pub(crate) fn set_input(&mut self, slave: &mut Slave, slot: u32) -> Result<(), FmiError> {
        let at = slot as usize;
        let source = self.sources[at] as usize;
        let mut value = self.out_values[source].clone();
        if let Ok(k) = self.converted.binary_search_by_key(&slot, |&(s, _)| s) {
            value.convert(self.converted[k].1);
        }
        T::set(slave, &self.in_vrs[at..=at], std::slice::from_ref(&value))
    }

    /// Reads the one source output of the input at `slot` into its published value
    /// (initialization).
    pub(crate) fn get_source(&mut self, slave: &mut Slave, slot: u32) -> Result<(), FmiError> {
        let source = self.sources[slot as usize] as usize;
        T::get(
            slave,
            &self.out_vrs[source..=source],
            &mut self.out_values[source..=source],
        )
    }
}

impl Exchange<f64> {
    /// Whether every published value is finite. A plain scalar loop: systems publish a handful
    /// of values, where a vectorized reduction spends more on its prologue than on the values.
    #[inline(always)]
    pub(crate) fn all_finite(&self) -> bool {
        self.out_values.iter().all(|x| x.is_finite())
    }

    /// Whether the published values at `positions` (one component's) are all finite.
    pub(crate) fn all_finite_in(&self, positions: Range<usize>) -> bool {
        self.out_values[positions].iter().all(|x| x.is_finite())
    }

    /// The positions of the published values that are not finite.
    pub(crate) fn non_finite(&self) -> Vec<usize> {
        (0..self.out_values.len())
            .filter(|&i| !self.out_values[i].is_finite())
            .collect()
    }

    /// Published value `position`.
    pub(crate) fn out_value(&self, position: usize) -> f64 {
        self.out_values[position]
    }

    /// Overwrites published value `position` (the coupling loop's rollback).
    pub(crate) fn set_out_value(&mut self, position: usize, value: f64) {
        self.out_values[position] = value;
    }
}

/// Gathers the published values `out_values[sources[i]]` into `in_values[range][i]` and applies
/// `converted` (positions in all of `in_values`); out of line, like every other uncommon
/// exchange.
#[inline(never)]
fn gather<'a, T: Scalar>(
    in_values: &'a mut [T],
    range: Range<usize>,
    sources: &[u32],
    out_values: &[T],
    converted: &[(u32, Conversion)],
) -> &'a [T] {
    for (value, source) in in_values[range.clone()].iter_mut().zip(sources) {
        *value = out_values[*source as usize].clone();
    }
    for &(slot, conversion) in converted {
        in_values[slot as usize].convert(conversion);
    }
    &in_values[range]
}
