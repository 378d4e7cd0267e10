//! predgait's OpenSim tables of a solve read back as the problem's mesh
//! trajectory, for `predgait evaluate`: kinematics.mot (q, degrees or
//! metres), speeds.sto (q̇, q̈), muscles.sto (excitation, activation,
//! tendon force and its rate) and, for a model with activation actuators,
//! actuators.sto (excitation, activation), all at the N + 1 mesh points of
//! the first gait cycle ([`predgait_ocp::results::write_trajectories`],
//! [`predgait_ocp::opensim_files::write_opensim_files`]).
//!
//! Row k holds the states at t_k and the controls of the collocation point
//! that ends there (the first row: the cycle's last). So q̈ and dF̃ᵀ/dt of
//! row k are the trajectory's at t_k, and ȧ and the actuators' excitation,
//! constant over a mesh interval, are those of interval k − 1: interval k's
//! are row k + 1's. ȧ comes back from the excitation written beside the
//! activation ([`ActivationDynamics::activation_rate_from_excitation`]).
//!
//! [`ActivationDynamics::activation_rate_from_excitation`]: predgait_model::activation::ActivationDynamics::activation_rate_from_excitation

use crate::SimError;
use predgait_formats::FormatError;
use predgait_ocp::evaluate::MeshTrajectory;
use predgait_ocp::transcription::GaitNlp;
use predgait_osim::{MotionType, Storage};
use std::path::{Path, PathBuf};

/// The tables, read.
#[derive(Debug, Clone)]
pub struct MotionTables {
    pub kinematics: Table,
    pub speeds: Table,
    pub muscles: Table,
    /// None where the folder has no actuators.sto.
    pub actuators: Option<Table>,
}

/// One table and its file.
#[derive(Debug, Clone)]
pub struct Table {
    pub file: PathBuf,
    pub storage: Storage,
}

impl Table {
    fn read(file: PathBuf) -> Result<Table, SimError> {
        let storage = predgait_osim::read_storage(&file).map_err(|e| SimError::Problem(e.to_string()))?;
        Ok(Table { file, storage })
    }

    fn error(&self, field: impl Into<String>, message: impl Into<String>) -> SimError {
        FormatError::new(self.file.display().to_string(), field, message).into()
    }

    /// Column `label`'s first `rows` values.
    fn column(&self, label: &str, rows: usize) -> Result<Vec<f64>, SimError> {
        let c = self.storage.column(label).ok_or_else(|| self.error(format!("column '{label}'"), "missing"))?;
        Ok(self.storage.data[..rows].iter().map(|r| r[c]).collect())
    }
}

impl MotionTables {
    /// The tables beside `kinematics` (a kinematics.mot).
    pub fn read(kinematics: &Path) -> Result<MotionTables, SimError> {
        let dir = kinematics.parent().unwrap_or(Path::new("."));
        let actuators = dir.join("actuators.sto");
        Ok(MotionTables {
            kinematics: Table::read(kinematics.to_path_buf())?,
            speeds: Table::read(dir.join("speeds.sto"))?,
            muscles: Table::read(dir.join("muscles.sto"))?,
            actuators: if actuators.is_file() { Some(Table::read(actuators)?) } else { None },
        })
    }

    /// The mesh intervals N of one cycle: the rows but the last, divided by
    /// the cycles the title names.
    pub fn mesh_intervals(&self) -> Result<usize, SimError> {
        let k = &self.kinematics;
        let cycles = predgait_ocp::opensim_files::cycles_in_title(&k.storage.name);
        let rows = k.storage.data.len();
        if rows < 3 || !(rows - 1).is_multiple_of(cycles) {
            return Err(k.error("nRows", format!("{rows} rows are not {cycles} gait cycle(s) of N mesh intervals and their end point")));
        }
        Ok((rows - 1) / cycles)
    }

    /// The mesh trajectory of `nlp`'s problem (the same model and mesh).
    pub fn trajectory(&self, nlp: &GaitNlp) -> Result<MeshTrajectory, SimError> {
        let n = self.mesh_intervals()?;
        if n != nlp.settings.mesh_intervals {
            return Err(self.kinematics.error(
                "nRows",
                format!("{n} mesh intervals per cycle, but the problem has {} (its settings' mesh_intervals)", nlp.settings.mesh_intervals),
            ));
        }
        let model = &nlp.dynamics.model;
        let time = self.times(n)?;
        let duration = time[n] - time[0];
        // Rows 0..=n of column `label` of `table`, by point.
        let by_point = |columns: Vec<Vec<f64>>| -> Vec<Vec<f64>> { (0..=n).map(|k| columns.iter().map(|c| c[k]).collect()).collect() };
        let columns = |table: &Table, labels: Vec<String>| -> Result<Vec<Vec<f64>>, SimError> {
            Ok(by_point(labels.iter().map(|l| table.column(l, n + 1)).collect::<Result<_, _>>()?))
        };
        let kin = &self.kinematics;
        let rotational: Vec<&str> =
            model.coordinates.iter().filter(|c| c.motion_type != MotionType::Translational).map(|c| c.name.as_str()).collect();
        kin.storage.check_radians(&kin.file.display().to_string(), &rotational).map_err(|e| SimError::Problem(e.to_string()))?;
        let mut q = columns(kin, model.coordinates.iter().map(|c| c.name.clone()).collect())?;
        if kin.storage.in_degrees {
            for row in &mut q {
                for (v, c) in row.iter_mut().zip(&model.coordinates) {
                    if c.motion_type != MotionType::Translational {
                        *v = v.to_radians();
                    }
                }
            }
        }
        let coordinate_columns =
            |suffix: &str| -> Vec<String> { model.coordinates.iter().map(|c| format!("{}/{suffix}", c.name)).collect() };
        let qd = columns(&self.speeds, coordinate_columns("speed"))?;
        let qdd = columns(&self.speeds, coordinate_columns("acceleration"))?;
        let muscle_columns = |suffix: &str| -> Vec<String> { model.muscles.iter().map(|m| format!("{}_{suffix}", m.name)).collect() };
        let a = columns(&self.muscles, muscle_columns("activation"))?;
        let e = columns(&self.muscles, muscle_columns("excitation"))?;
        let f_max: Vec<f64> = nlp.dynamics.muscles.params.iter().map(|p| p.max_isometric_force).collect();
        let normalized = |rows: Vec<Vec<f64>>| -> Vec<Vec<f64>> {
            rows.into_iter().map(|r| r.iter().zip(&f_max).map(|(f, m)| f / m).collect()).collect()
        };
        let ft = normalized(columns(&self.muscles, muscle_columns("tendon_force"))?);
        let dft = normalized(columns(&self.muscles, muscle_columns("tendon_force_rate"))?);
        // Interval k's ȧ from row k + 1.
        let da: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                (0..model.muscles.len())
                    .map(|m| nlp.dynamics.muscles.activation[m].activation_rate_from_excitation(a[k + 1][m], e[k + 1][m]))
                    .collect()
            })
            .collect();
        let (aa, ea) = match (&self.actuators, nlp.layout.na) {
            (_, 0) => (vec![vec![]; n + 1], vec![vec![]; n + 1]),
            (None, na) => {
                return Err(SimError::Problem(format!(
                    "{}: the model has {na} activation actuator(s), but actuators.sto is not beside it",
                    kin.file.display()
                )))
            }
            (Some(t), _) => {
                let names: Vec<&str> =
                    nlp.dynamics.activation_actuators.iter().map(|&j| nlp.dynamics.forces.actuators[j].name.as_str()).collect();
                let label = |suffix: &str| -> Vec<String> { names.iter().map(|a| format!("{a}_{suffix}")).collect() };
                (columns(t, label("activation"))?, columns(t, label("excitation"))?)
            }
        };
        Ok(MeshTrajectory {
            duration,
            q: q[..n].to_vec(),
            qd: qd[..n].to_vec(),
            qdd: qdd[..n].to_vec(),
            a: a[..n].to_vec(),
            da,
            ft: ft[..n].to_vec(),
            dft: dft[..n].to_vec(),
            aa: aa[..n].to_vec(),
            ea: ea[1..].to_vec(),
        })
    }

    /// kinematics.mot's times of rows 0..=n, uniform (t_k = t_0 + k T/n) and
    /// the same in the other tables.
    fn times(&self, n: usize) -> Result<Vec<f64>, SimError> {
        let kin = &self.kinematics;
        let time = kin.column("time", n + 1)?;
        let duration = time[n] - time[0];
        if duration.is_nan() || duration <= 0.0 {
            return Err(kin.error("column 'time'", format!("the cycle's duration {duration} s is not positive")));
        }
        for k in 0..=n {
            let want = time[0] + duration * k as f64 / n as f64;
            if (time[k] - want).abs() > 1e-6 * duration {
                return Err(kin.error(
                    format!("line {}, column 'time'", kin.storage.row_lines[k]),
                    format!("{} s is not mesh point {k} of {n} (uniform over {duration} s)", time[k]),
                ));
            }
        }
        for t in [Some(&self.speeds), Some(&self.muscles), self.actuators.as_ref()].into_iter().flatten() {
            if t.storage.data.len() < n + 1 {
                return Err(t.error("nRows", format!("{} rows, kinematics.mot's first cycle has {}", t.storage.data.len(), n + 1)));
            }
            let other = t.column("time", n + 1)?;
            if let Some(k) = (0..=n).find(|&k| (other[k] - time[k]).abs() > 1e-6 * duration) {
                return Err(t.error(
                    format!("line {}, column 'time'", t.storage.row_lines[k]),
                    format!("{} s, but kinematics.mot has {} s there", other[k], time[k]),
                ));
            }
        }
        Ok(time)
    }
}
