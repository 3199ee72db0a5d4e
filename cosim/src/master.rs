//! Explicit staggered substructuring master (thesis §3.3, §5.3, §6.2.3).
//!
//! One communication step `t_n → t_{n+1}`:
//! 1. the structure is advanced by Runge–Kutta–Gill with the TLD outputs of `t_n` held
//!    (`structure_substeps` RK steps of `dt / structure_substeps`);
//! 2. the new absolute tank acceleration `(ax, az)` at `t_{n+1}` is computed from the new state, the
//!    excitation at `t_{n+1}` and the held TLD force;
//! 3. the TLD is stepped by `dt` with that acceleration held (FMU `doStep(t_n, dt)` after setting
//!    inputs) and returns the force for the next step.
//!
//! The explicit scheme lags the TLD force by one step: it is stable for a liquid-to-structure mass
//! ratio below 1 (added-mass instability otherwise) and first-order in the coupling; use a
//! communication step well below the TLD period (the thesis uses the SPH dt, 5e-4 s).

use crate::structure::{Structure, StructureSample};
use crate::tld::{TldModel, TldOutput};
use std::io::Write;

/// Recorded co-simulation time histories (one row per recorded communication point).
#[derive(Debug, Clone, Default)]
pub struct TimeHistory {
    /// Time, s.
    pub t: Vec<f64>,
    /// Structure samples (displacement, velocity, acceleration, excitation …).
    pub s: Vec<StructureSample>,
    /// TLD outputs held over the next step (forces, wave heights).
    pub tld: Vec<TldOutput>,
    /// Header label of the excitation column (`F_ext [N]` or `Xg [m]`).
    pub excitation_label: String,
}

impl TimeHistory {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// `true` if nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Column of the generalised coordinate q (SDOF X, pendulum θ).
    pub fn q(&self) -> Vec<f64> {
        self.s.iter().map(|s| s.q).collect()
    }
    /// Horizontal tank displacement X, m.
    pub fn x(&self) -> Vec<f64> {
        self.s.iter().map(|s| s.x).collect()
    }
    /// Horizontal tank velocity, m/s.
    pub fn xd(&self) -> Vec<f64> {
        self.s.iter().map(|s| s.xd).collect()
    }
    /// Absolute horizontal tank acceleration, m/s².
    pub fn ax(&self) -> Vec<f64> {
        self.s.iter().map(|s| s.ax).collect()
    }
    /// Absolute vertical tank acceleration, m/s².
    pub fn az(&self) -> Vec<f64> {
        self.s.iter().map(|s| s.az).collect()
    }
    /// Excitation column (`F_ext` or `Xg`).
    pub fn excitation(&self) -> Vec<f64> {
        self.s.iter().map(|s| s.excitation).collect()
    }
    /// TLD horizontal force Fx, N.
    pub fn fx(&self) -> Vec<f64> {
        self.tld.iter().map(|o| o.fx).collect()
    }
    /// TLD vertical force Fz, N.
    pub fn fz(&self) -> Vec<f64> {
        self.tld.iter().map(|o| o.fz).collect()
    }
    /// Wave height at probe `i` (0 = left 0.05 L, 1 = centre, 2 = right 0.95 L), m.
    pub fn eta(&self, i: usize) -> Vec<f64> {
        self.tld.iter().map(|o| o.eta[i]).collect()
    }
    /// Sample rate of the record, Hz (from the first two times).
    pub fn fs(&self) -> f64 {
        if self.t.len() < 2 {
            return f64::NAN;
        }
        1.0 / (self.t[1] - self.t[0])
    }

    /// CSV header line (names with units, readable by pandas `read_csv` / FMPy users).
    pub fn csv_header(&self) -> String {
        format!(
            "t [s],q [m or rad],qd [m/s or rad/s],X [m],Xd [m/s],Z [m],ax [m/s2],az [m/s2],{},Xg_dd [m/s2],Fx [N],Fz [N],eta_left [m],eta_center [m],eta_right [m]",
            if self.excitation_label.is_empty() { "F_ext [N]" } else { &self.excitation_label }
        )
    }

    /// Write the history as CSV (header with units, one row per recorded time, `%.9e`-like values).
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "{}", self.csv_header())?;
        for ((t, s), o) in self.t.iter().zip(&self.s).zip(&self.tld) {
            writeln!(
                w,
                "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
                t, s.q, s.qd, s.x, s.xd, s.z, s.ax, s.az, s.excitation, s.excitation_acc,
                o.fx, o.fz, o.eta[0], o.eta[1], o.eta[2]
            )?;
        }
        Ok(())
    }

    /// Write the CSV to a file.
    pub fn save_csv(&self, path: impl AsRef<std::path::Path>) -> std::io::Result<()> {
        let f = std::io::BufWriter::new(std::fs::File::create(path)?);
        self.write_csv(f)
    }
}

/// A staggered structure–TLD co-simulation (see the module doc for the step).
pub struct CoSimulation<S: Structure, T: TldModel> {
    /// The structure model.
    pub structure: S,
    /// The TLD (FMU, SPH, mechanical, rigid …).
    pub tld: T,
    /// Communication step, s.
    pub dt: f64,
    /// RK–Gill steps of the structure per communication step (default 1).
    pub structure_substeps: usize,
    /// Record every n-th communication point (default 1; 0 = never).
    pub record_every: usize,
    t: f64,
    step_count: u64,
    last: Option<TldOutput>,
    history: TimeHistory,
}

impl<S: Structure, T: TldModel> CoSimulation<S, T> {
    /// New co-simulation at t = 0 with communication step `dt`.
    pub fn new(structure: S, tld: T, dt: f64) -> Self {
        let label = structure.excitation_label().to_string();
        Self {
            structure,
            tld,
            dt,
            structure_substeps: 1,
            record_every: 1,
            t: 0.0,
            step_count: 0,
            last: None,
            history: TimeHistory {
                excitation_label: label,
                ..Default::default()
            },
        }
    }

    /// Set the number of RK–Gill steps per communication step.
    pub fn with_substeps(mut self, n: usize) -> Self {
        self.structure_substeps = n.max(1);
        self
    }

    /// Record every `n`-th point (0 = no recording).
    pub fn with_record_every(mut self, n: usize) -> Self {
        self.record_every = n;
        self
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// TLD outputs currently held (those of the current time).
    pub fn held_output(&self) -> Option<TldOutput> {
        self.last
    }

    fn ensure_started(&mut self) -> Result<TldOutput, String> {
        if let Some(o) = self.last {
            return Ok(o);
        }
        let o = self.tld.initial_output()?;
        self.last = Some(o);
        if self.record_every > 0 {
            self.record(o);
        }
        Ok(o)
    }

    fn record(&mut self, o: TldOutput) {
        let s = self.structure.sample(self.t, &o);
        self.history.t.push(self.t);
        self.history.s.push(s);
        self.history.tld.push(o);
    }

    /// One communication step (structure with held force → acceleration → TLD step → new force).
    pub fn step(&mut self) -> Result<(), String> {
        let held = self.ensure_started()?;
        let n = self.structure_substeps.max(1);
        let h = self.dt / n as f64;
        for i in 0..n {
            self.structure.step(self.t + i as f64 * h, h, &held);
        }
        self.step_count += 1;
        let t_new = self.step_count as f64 * self.dt;
        let (ax, az) = self.structure.tank_acceleration(t_new, &held);
        if !(ax.is_finite() && az.is_finite()) {
            return Err(format!(
                "structure diverged at t = {t_new}: ax = {ax}, az = {az}"
            ));
        }
        let out = self
            .tld
            .step(self.dt, ax, az)
            .map_err(|e| format!("TLD step failed at t = {t_new}: {e}"))?;
        self.t = t_new;
        self.last = Some(out);
        if self.record_every > 0 && self.step_count.is_multiple_of(self.record_every as u64) {
            // The recorded acceleration is the one fed to the TLD (computed with the held force).
            let mut s = self.structure.sample(self.t, &held);
            s.ax = ax;
            s.az = az;
            self.history.t.push(self.t);
            self.history.s.push(s);
            self.history.tld.push(out);
        }
        Ok(())
    }

    /// Run until `t_end` (s); `progress` is called after every step with the current time.
    pub fn run_until(&mut self, t_end: f64, mut progress: impl FnMut(f64)) -> Result<(), String> {
        self.ensure_started()?;
        let n_end = (t_end / self.dt - 1e-9).ceil() as u64;
        while self.step_count < n_end {
            self.step()?;
            progress(self.t);
        }
        Ok(())
    }

    /// Recorded history so far.
    pub fn history(&self) -> &TimeHistory {
        &self.history
    }

    /// Consume and return the history, the structure and the TLD.
    pub fn into_parts(self) -> (TimeHistory, S, T) {
        (self.history, self.structure, self.tld)
    }
}

/// Convenience: run `structure` + `tld` for `duration` s at communication step `dt`, recording every
/// `record_every`-th point.
pub fn run<S: Structure, T: TldModel>(
    structure: S,
    tld: T,
    dt: f64,
    duration: f64,
    record_every: usize,
) -> Result<TimeHistory, String> {
    let mut sim = CoSimulation::new(structure, tld, dt).with_record_every(record_every);
    sim.run_until(duration, |_| {})?;
    Ok(sim.into_parts().0)
}
