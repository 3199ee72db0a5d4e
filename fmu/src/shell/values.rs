//! The current values of an instance's variables, read and written by typed value reference.
//!
//! One slot per variable of each type (a Real reference reads the Real slots only), each with a
//! flag telling whether the host set it (fmi2Set*) since the start values: a model may let host
//! settings override other sources of a parameter.

use super::scalar::{BooleanVr, Kind, RealVr, Start, StringVr, TypedVr, Var};

/// Values of all variables of a table.
#[derive(Clone, Debug)]
pub struct Values {
    reals: Vec<f64>,
    booleans: Vec<bool>,
    strings: Vec<String>,
    set_by_host: Vec<bool>,
}

impl Values {
    /// The start values of `vars` (calculated outputs at 0, false or ""), none set by the host.
    pub fn start<L>(vars: &[Var<L>]) -> Values {
        let n = vars.len();
        let mut v = Values {
            reals: vec![0.0; n],
            booleans: vec![false; n],
            strings: vec![String::new(); n],
            set_by_host: vec![false; n],
        };
        for (i, var) in vars.iter().enumerate() {
            match (var.start, var.kind) {
                (Start::Real(x), Kind::Real) => v.reals[i] = x,
                (Start::Boolean(b), Kind::Boolean) => v.booleans[i] = b,
                (Start::Str(s), Kind::String) => v.strings[i] = s.to_string(),
                _ => {}
            }
        }
        v
    }

    /// A Real value.
    pub fn real(&self, vr: RealVr) -> f64 {
        self.reals[vr.index()]
    }

    /// A Boolean value.
    pub fn boolean(&self, vr: BooleanVr) -> bool {
        self.booleans[vr.index()]
    }

    /// A String value.
    pub fn string(&self, vr: StringVr) -> &str {
        &self.strings[vr.index()]
    }

    /// Whether the host set the variable at `index` since the start values.
    pub fn set_by_host(&self, index: usize) -> bool {
        self.set_by_host[index]
    }

    /// Store a Real the FMU computed (an output, the effective value of a parameter, a restored
    /// input): not a host setting.
    pub fn put_real(&mut self, vr: RealVr, x: f64) {
        self.reals[vr.index()] = x;
    }

    /// Store a Boolean the FMU computed (see [`Values::put_real`]).
    pub fn put_boolean(&mut self, vr: BooleanVr, b: bool) {
        self.booleans[vr.index()] = b;
    }

    /// A Real the host set; whether the value changed.
    pub fn host_real(&mut self, vr: RealVr, x: f64) -> bool {
        self.set_by_host[vr.index()] = true;
        std::mem::replace(&mut self.reals[vr.index()], x) != x
    }

    /// A Boolean the host set; whether the value changed.
    pub fn host_boolean(&mut self, vr: BooleanVr, b: bool) -> bool {
        self.set_by_host[vr.index()] = true;
        std::mem::replace(&mut self.booleans[vr.index()], b) != b
    }

    /// A String the host set; whether the value changed.
    pub fn host_string(&mut self, vr: StringVr, s: &str) -> bool {
        self.set_by_host[vr.index()] = true;
        let slot = &mut self.strings[vr.index()];
        if slot == s {
            false
        } else {
            *slot = s.to_string();
            true
        }
    }
}
