//! The value store of an instance: one vector per base type, indexed by value reference.
//!
//! Sized once from the declaration table at instantiation; get/set on the hot path is a bounds check
//! and an index, never a lookup by name.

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
