//! The value store of an instance: one vector per base type, indexed by value reference.
//!
//! Sized once from the declaration table at instantiation; get/set on the hot path is a bounds check
//! and an index, never a lookup by name.

use crate::codec::{StateError, StateReader, StateWriter};
use crate::table::{BaseType, ModelInfo};

/// Current values of every declared variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    /// Reals by value reference.
    pub reals: Vec<f64>,
    /// Integers and enumerations by value reference.
    pub integers: Vec<i32>,
    /// Booleans by value reference.
    pub booleans: Vec<bool>,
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
        Ok(())
    }

    /// The values a fresh instance has: every start value applied, everything else zero.
    pub fn from_start_values(info: &ModelInfo) -> Self {
        let [nr, ni, nb] = info.counts();
        let mut v = Values {
            reals: vec![0.0; nr],
            integers: vec![0; ni],
            booleans: vec![false; nb],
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
