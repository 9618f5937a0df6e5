//! The value store of an instance: one vector per base type, indexed by value reference.
//!
//! Sized once from the declaration table at instantiation; get/set on the hot path is a bounds check
//! and an index, never a lookup by name.

use crate::codec::{StateError, StateReader, StateWriter};
use crate::table::{BaseType, ModelInfo};

/// Current values of every declared variable.
#[derive(Debug, PartialEq)]
pub struct Values {
    /// Reals by value reference.
    pub reals: Vec<f64>,
    /// Integers and enumerations by value reference.
    pub integers: Vec<i32>,
    /// Booleans by value reference.
    pub booleans: Vec<bool>,
    /// Derivatives of the Real inputs set by `fmi2SetRealInputDerivatives`: `max` entries per Real
    /// value reference (orders 1 to `max`, at `vr * max + order - 1`), where `max` is the table's
    /// `max_input_derivative_order`. Empty for an FMU that holds its inputs. Only continuous Real
    /// inputs are ever non-zero; `fmi2SetReal` of an input resets its derivatives to zero.
    pub input_derivatives: Vec<f64>,
}

impl Clone for Values {
    fn clone(&self) -> Self {
        Self {
            reals: self.reals.clone(),
            integers: self.integers.clone(),
            booleans: self.booleans.clone(),
            input_derivatives: self.input_derivatives.clone(),
        }
    }

    /// Vector by vector, reusing this store's buffers (all of one model have the same lengths): an
    /// FMU state saved into an existing one, or restored, copies without allocating.
    fn clone_from(&mut self, source: &Self) {
        self.reals.clone_from(&source.reals);
        self.integers.clone_from(&source.integers);
        self.booleans.clone_from(&source.booleans);
        self.input_derivatives.clone_from(&source.input_derivatives);
    }
}

impl Values {
    /// Writes every value, each base type length-prefixed, in the layout [`Values::read_from`] reads
    /// (the layer's own FMU state and a model's saved parameter store share it).
    pub fn write_to(&self, w: &mut StateWriter) {
        w.f64s(&self.reals);
        w.u64(self.integers.len() as u64);
        for &i in &self.integers {
            w.i32(i);
        }
        w.u64(self.booleans.len() as u64);
        for &b in &self.booleans {
            w.bool(b);
        }
        // Nothing for an FMU without input derivatives, so that its states keep their layout.
        if !self.input_derivatives.is_empty() {
            w.f64s(&self.input_derivatives);
        }
    }

    /// Overwrites every value with those [`Values::write_to`] wrote for the same table; fails if a count
    /// differs from this store's.
    pub fn read_from(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        r.f64s_into(&mut self.reals)?;
        if r.u64()? != self.integers.len() as u64 {
            return Err(StateError("integer count does not match this FMU".into()));
        }
        for i in self.integers.iter_mut() {
            *i = r.i32()?;
        }
        if r.u64()? != self.booleans.len() as u64 {
            return Err(StateError("boolean count does not match this FMU".into()));
        }
        for b in self.booleans.iter_mut() {
            *b = r.bool()?;
        }
        if !self.input_derivatives.is_empty() {
            r.f64s_into(&mut self.input_derivatives)?;
        }
        Ok(())
    }

    /// The values a fresh instance has: every start value applied, everything else zero.
    pub fn from_start_values(info: &ModelInfo) -> Self {
        let [nr, ni, nb] = info.counts();
        let mut v = Values {
            reals: vec![0.0; nr],
            integers: vec![0; ni],
            booleans: vec![false; nb],
            input_derivatives: vec![0.0; nr * usize::from(info.max_input_derivative_order)],
        };
        for var in info.variables {
            let s = var.start.unwrap_or(0.0);
            let i = var.vr as usize;
            match var.ty.base() {
                BaseType::Real => v.reals[i] = s,
                BaseType::Integer => v.integers[i] = s as i32,
                BaseType::Boolean => v.booleans[i] = s != 0.0,
            }
        }
        v
    }

    /// A Real by value reference (panics on a value reference outside the table: a model bug, caught
    /// at the FFI boundary).
    #[inline]
    pub fn real(&self, vr: u32) -> f64 {
        self.reals[vr as usize]
    }

    /// The highest input derivative order this store holds (the table's
    /// `max_input_derivative_order`).
    #[inline]
    pub fn max_input_derivative_order(&self) -> usize {
        self.input_derivatives
            .len()
            .checked_div(self.reals.len())
            .unwrap_or(0)
    }

    /// The `order`-th time derivative of the Real input `vr` at the start of the step, as set by
    /// `fmi2SetRealInputDerivatives` (0 if it was not set since the input's last `fmi2SetReal`, for
    /// any other Real, and for an order beyond the FMU's maximum; order 0 is the value itself).
    #[inline]
    pub fn input_derivative(&self, vr: u32, order: usize) -> f64 {
        let max = self.max_input_derivative_order();
        if order == 0 {
            return self.real(vr);
        }
        if order > max {
            return 0.0;
        }
        self.input_derivatives[vr as usize * max + order - 1]
    }

    /// The Real input `vr` at `s` seconds into the step, as the polynomial its derivatives define:
    /// `u + u' s + u'' s²/2 + …` (the held value when no derivative is set).
    #[inline]
    pub fn input_at(&self, vr: u32, s: f64) -> f64 {
        let max = self.max_input_derivative_order();
        let mut x = self.real(vr);
        let mut term = 1.0;
        for k in 1..=max {
            term *= s / k as f64;
            x += self.input_derivatives[vr as usize * max + k - 1] * term;
        }
        x
    }

    /// Sets the `order`-th derivative (1 ≤ order ≤ max) of the Real `vr` (panics outside the store:
    /// the layer checks before it calls this).
    #[inline]
    pub fn set_input_derivative(&mut self, vr: u32, order: usize, x: f64) {
        let max = self.max_input_derivative_order();
        assert!(
            (1..=max).contains(&order),
            "input derivative order {order} outside 1..={max}"
        );
        self.input_derivatives[vr as usize * max + order - 1] = x;
    }

    /// Resets every derivative of the Real `vr` to zero (a no-op without input derivatives).
    #[inline]
    pub fn clear_input_derivatives(&mut self, vr: u32) {
        let max = self.max_input_derivative_order();
        let i = vr as usize * max;
        if let Some(d) = self.input_derivatives.get_mut(i..i + max) {
            d.fill(0.0);
        }
    }

    /// Writes a Real.
    #[inline]
    pub fn set_real(&mut self, vr: u32, x: f64) {
        self.reals[vr as usize] = x;
    }

    /// An Integer or enumeration value.
    #[inline]
    pub fn integer(&self, vr: u32) -> i32 {
        self.integers[vr as usize]
    }

    /// Writes an Integer.
    #[inline]
    pub fn set_integer(&mut self, vr: u32, x: i32) {
        self.integers[vr as usize] = x;
    }

    /// A Boolean.
    #[inline]
    pub fn boolean(&self, vr: u32) -> bool {
        self.booleans[vr as usize]
    }

    /// Writes a Boolean.
    #[inline]
    pub fn set_boolean(&mut self, vr: u32, x: bool) {
        self.booleans[vr as usize] = x;
    }
}
