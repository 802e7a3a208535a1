//! Fault injection for the tests: makes one quantity of the fluid's state non-finite at one
//! step, so that an end-to-end test can show what a run whose state goes non-finite does (it
//! stops at that step naming the quantity, exit status 1, `summary.json` failed, no NaN or inf
//! in any output file: `coordinator/tests/unit/nan_guard.rs`). No legitimate case gets there
//! any more (validation refuses the scales that did, issue 22), hence the hook.
//!
//! Test-only: it exists only in builds with debug assertions (`cargo test`, `cargo build`; the
//! test profile keeps them), never in a release build, where [`inject`] is the identity. It is
//! read from the environment variable [`VARIABLE`] = `KIND:QUANTITY:STEP`, `KIND` `nan` or
//! `inf`, `QUANTITY` `kinetic_energy`, `volume` or `gas_pressure` (the history columns
//! `kinetic_energy_j`, `volume_m3`, `gas_pressure_pa`), `STEP` the accepted step (1, 2, ...)
//! whose diagnostics it poisons, before the tracker and the observers (the outputs) see them.
//! Documented in docs/RELIABILITY.md.

use crate::dynamics::Diagnostics;

/// The environment variable that asks for a fault (debug builds only).
pub const VARIABLE: &str = "FLUID_BEM_TEST_FAULT";

/// A fault asked for: the value put in, the quantity, the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// NaN or an infinity.
    pub value: f64,
    /// Which field of the diagnostics.
    pub quantity: Quantity,
    /// The accepted step whose diagnostics get it.
    pub step: usize,
}

/// The quantities a fault can poison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// `Diagnostics::kinetic_energy`.
    KineticEnergy,
    /// `Diagnostics::volume`.
    Volume,
    /// `Diagnostics::gas_pressure`.
    GasPressure,
}

/// Parses `KIND:QUANTITY:STEP`; None for anything else.
pub fn parse(spec: &str) -> Option<Fault> {
    let mut parts = spec.trim().splitn(3, ':');
    let value = match parts.next()? {
        "nan" => f64::NAN,
        "inf" => f64::INFINITY,
        _ => return None,
    };
    let quantity = match parts.next()? {
        "kinetic_energy" => Quantity::KineticEnergy,
        "volume" => Quantity::Volume,
        "gas_pressure" => Quantity::GasPressure,
        _ => return None,
    };
    let step = parts.next()?.parse().ok()?;
    Some(Fault {
        value,
        quantity,
        step,
    })
}

/// `d` with the fault applied if it is for `step`.
pub fn apply(fault: Option<Fault>, mut d: Diagnostics, step: usize) -> Diagnostics {
    if let Some(f) = fault.filter(|f| f.step == step) {
        match f.quantity {
            Quantity::KineticEnergy => d.kinetic_energy = f.value,
            Quantity::Volume => d.volume = f.value,
            Quantity::GasPressure => d.gas_pressure = f.value,
        }
    }
    d
}

/// The diagnostics of accepted step `step`, with the fault of [`VARIABLE`] applied (debug
/// builds; a value that does not parse is reported once on stderr and ignored).
#[cfg(debug_assertions)]
pub fn inject(d: Diagnostics, step: usize) -> Diagnostics {
    static FAULT: std::sync::OnceLock<Option<Fault>> = std::sync::OnceLock::new();
    let fault = *FAULT.get_or_init(|| {
        let spec = std::env::var(VARIABLE).ok()?;
        let fault = parse(&spec);
        if fault.is_none() {
            eprintln!(
                "{VARIABLE}={spec:?} ignored: use nan|inf:kinetic_energy|volume|gas_pressure:STEP"
            );
        }
        fault
    });
    apply(fault, d, step)
}

/// The identity: release builds have no fault injection.
#[cfg(not(debug_assertions))]
#[inline]
pub fn inject(d: Diagnostics, _step: usize) -> Diagnostics {
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fault_poisons_its_quantity_at_its_step_only() {
        let f = parse("nan:kinetic_energy:3").unwrap();
        assert_eq!(f.step, 3);
        let d = Diagnostics {
            kinetic_energy: 1.0,
            ..Default::default()
        };
        assert!(apply(Some(f), d.clone(), 3).kinetic_energy.is_nan());
        assert_eq!(apply(Some(f), d.clone(), 2).kinetic_energy, 1.0);
        let inf = parse("inf:volume:1").unwrap();
        assert_eq!(apply(Some(inf), d, 1).volume, f64::INFINITY);
        for bad in ["", "nan", "nan:speed:3", "zero:volume:3", "nan:volume:x"] {
            assert_eq!(parse(bad), None, "{bad}");
        }
    }
}
