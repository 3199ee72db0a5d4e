//! The SPH solver as an in-process co-simulation TLD: the code the FMU runs, without the FMI layer.

use tld_cosim::{TldModel, TldOutput};
use tld_solver::{BaseAccel, Solver};

/// [`Solver`] as a [`TldModel`]: `step` is [`Solver::advance`] (which halves its internal step at
/// the time-step limit, as the FMU's doStep does); the outputs are the force and the first three
/// probes (0 for a missing probe).
pub struct SolverTld(pub Solver);

impl TldModel for SolverTld {
    fn step(&mut self, dt: f64, ax: f64, az: f64) -> Result<TldOutput, String> {
        self.0
            .advance(dt, BaseAccel { ax, az })
            .map_err(|e| e.to_string())?;
        Ok(self.output())
    }
    fn initial_output(&mut self) -> Result<TldOutput, String> {
        Ok(self.output())
    }
}

impl SolverTld {
    fn output(&self) -> TldOutput {
        let f = self.0.force();
        let e = self.0.probe_elevations();
        let g = |k: usize| e.get(k).copied().unwrap_or(0.0);
        TldOutput {
            fx: f.fx,
            fz: f.fz,
            eta: [g(0), g(1), g(2)],
        }
    }
}
