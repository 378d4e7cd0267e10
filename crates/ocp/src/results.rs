//! What a solved problem means: trajectories at the mesh points, cost terms,
//! spatiotemporal figures, and the files a run writes (OpenSim-loadable
//! .mot/.sto plus summary.json).

use crate::point::Workspace;
use crate::transcription::GaitNlp;
use predgait_model::kinematics::{forward_kinematics, Stage};
use predgait_osim::write_storage;
use std::collections::BTreeMap;
use std::path::Path;

/// Trajectories at the N + 1 mesh points of one gait cycle.
#[derive(Debug, Clone)]
pub struct Trajectories {
    pub time: Vec<f64>,
    /// `q[point][coordinate]` (radians / metres).
    pub q: Vec<Vec<f64>>,
    pub activation: Vec<Vec<f64>>,
    pub excitation: Vec<Vec<f64>>,
    pub tendon_force: Vec<Vec<f64>>,
    /// dFᵀ/dt (N/s): F_max · dF̃ᵀ/dt at the collocation point ending at the
    /// mesh point (the first takes the cycle's last).
    pub tendon_force_rate: Vec<Vec<f64>>,
    /// Activation actuators' activation and excitation, in state order.
    pub actuator_activation: Vec<Vec<f64>>,
    pub actuator_excitation: Vec<Vec<f64>>,
    /// Ground reaction force on each side (r, l), in ground: [fx, fy, fz].
    pub grf: Vec<[[f64; 3]; 2]>,
    /// Total muscle metabolic rate (W, without basal).
    pub metabolic_rate: Vec<f64>,
}

/// Trajectories from the (unscaled) solution vector.
pub fn trajectories(nlp: &GaitNlp, x: &[f64]) -> Trajectories {
    let l = nlp.layout;
    let n = nlp.settings.mesh_intervals;
    let tf = x[nlp.final_time()];
    let model = &nlp.dynamics.model;
    let mut ws = Workspace::<f64>::new(model);
    let mut out = vec![0.0; l.n_outputs()];
    let mut tr = Trajectories {
        time: vec![],
        q: vec![],
        activation: vec![],
        excitation: vec![],
        tendon_force: vec![],
        tendon_force_rate: vec![],
        actuator_activation: vec![],
        actuator_excitation: vec![],
        grf: vec![],
        metabolic_rate: vec![],
    };
    for k in 0..=n {
        let p = 3 * k;
        tr.time.push(tf * k as f64 / n as f64);
        // Controls of the collocation point ending at this mesh point (the
        // first mesh point takes those of the last, by periodicity).
        let c = if k == 0 { nlp.n_collocation() - 1 } else { p - 1 };
        let mut inp: Vec<f64> = (0..l.n_states()).map(|i| x[nlp.state(p, i)]).collect();
        inp.extend((0..l.n_controls()).map(|i| x[nlp.control(c, i)]));
        nlp.dynamics.eval(&inp, &mut out, &mut ws);
        tr.q.push((0..l.nq).map(|i| inp[l.q(i)]).collect());
        tr.activation.push((0..l.nm).map(|m| inp[l.a(m)]).collect());
        tr.excitation.push(
            (0..l.nm)
                .map(|m| {
                    let ad = &nlp.dynamics.muscles.activation[m];
                    ad.excitation_from_activation(inp[l.a(m)], inp[l.da(m)])
                })
                .collect(),
        );
        let f_max = |m: usize| nlp.dynamics.muscles.params[m].max_isometric_force;
        tr.tendon_force.push((0..l.nm).map(|m| inp[l.ft(m)] * f_max(m)).collect());
        tr.tendon_force_rate.push((0..l.nm).map(|m| inp[l.dft(m)] * f_max(m)).collect());
        tr.actuator_activation.push((0..l.na).map(|a| inp[l.aa(a)]).collect());
        tr.actuator_excitation.push((0..l.na).map(|a| inp[l.ea(a)]).collect());
        tr.metabolic_rate.push((0..l.nm).map(|m| out[l.out_edot(m)]).sum());
        let q = &inp[..l.nq];
        let qd = &inp[l.nq..2 * l.nq];
        forward_kinematics(model, q, qd, &[], Stage::Velocity, &mut ws.kin);
        let mut g = [[0.0; 3]; 2];
        for (i, ce) in nlp.dynamics.forces.contacts.iter().enumerate() {
            let f = nlp.dynamics.forces.contact_force(i, &ws.kin).force_on_sphere;
            let side = if model.bodies[ce.sphere_body].name.ends_with("_l") { 1 } else { 0 };
            for d in 0..3 {
                g[side][d] += f[d];
            }
        }
        tr.grf.push(g);
    }
    if nlp.settings.periodicity.half_cycle {
        mirror_second_half(nlp, &mut tr);
    }
    tr
}

/// Complete a half-cycle solution to one full gait cycle: the second half is
/// the first mirrored (left and right swapped, out-of-plane coordinates and
/// lateral forces negated), shifted by the half cycle's duration and distance.
fn mirror_second_half(nlp: &GaitNlp, tr: &mut Trajectories) {
    let l = nlp.layout;
    let map = &nlp.settings.periodicity.map;
    let fx = nlp.settings.forward_coordinate;
    let n = tr.time.len() - 1;
    let (half_time, half_distance) = (tr.time[n], tr.q[n][fx] - tr.q[0][fx]);
    let muscle_source: Vec<usize> = (0..l.nm).map(|m| map[l.a(m)].0 - l.a(0)).collect();
    let mirror = |v: &[f64], source: &[usize]| -> Vec<f64> { source.iter().map(|&j| v[j]).collect() };
    for k in 1..=n {
        tr.time.push(half_time + tr.time[k]);
        let q: Vec<f64> = (0..l.nq)
            .map(|i| {
                let (src, sign) = map[l.q(i)];
                if i == fx {
                    tr.q[k][fx] + half_distance
                } else {
                    sign * tr.q[k][src - l.q(0)]
                }
            })
            .collect();
        tr.q.push(q);
        let (a, e, f, df) = (
            mirror(&tr.activation[k], &muscle_source),
            mirror(&tr.excitation[k], &muscle_source),
            mirror(&tr.tendon_force[k], &muscle_source),
            mirror(&tr.tendon_force_rate[k], &muscle_source),
        );
        tr.activation.push(a);
        tr.excitation.push(e);
        tr.tendon_force.push(f);
        tr.tendon_force_rate.push(df);
        // An actuator's activation takes its mirror state's sign (a
        // sideways bending actuator's torque flips).
        let actuators = |v: &[f64]| -> Vec<f64> {
            (0..l.na)
                .map(|j| {
                    let (src, sign) = map[l.aa(j)];
                    sign * v[src - l.aa(0)]
                })
                .collect()
        };
        let (aa, ea) = (actuators(&tr.actuator_activation[k]), actuators(&tr.actuator_excitation[k]));
        tr.actuator_activation.push(aa);
        tr.actuator_excitation.push(ea);
        let g = tr.grf[k];
        tr.grf.push([[g[1][0], g[1][1], -g[1][2]], [g[0][0], g[0][1], -g[0][2]]]);
        tr.metabolic_rate.push(tr.metabolic_rate[k]);
    }
}

/// Cost terms by name (their contributions to the objective).
pub fn cost_terms(nlp: &GaitNlp, x: &[f64]) -> BTreeMap<String, f64> {
    let l = nlp.layout;
    let w = &nlp.settings.weights;
    let model = &nlp.dynamics.model;
    let mut ws = Workspace::<f64>::new(model);
    let mut out = vec![0.0; l.n_outputs()];
    let scale = 1.0 / (nlp.settings.speed * nlp.settings.mesh_intervals as f64);
    let mass = model.mass();
    let (nm, na) = (l.nm as f64, l.na.max(1) as f64);
    let mut t = [0.0f64; 6];
    for c in 0..nlp.n_collocation() {
        let inp: Vec<f64> = (0..l.n_inputs())
            .map(|j| if j < l.n_states() { x[nlp.state(c + 1, j)] } else { x[nlp.control(c, j - l.n_states())] })
            .collect();
        nlp.dynamics.eval(&inp, &mut out, &mut ws);
        let b = nlp.radau.b[c % 3] * scale;
        let mut de = vec![0.0; l.nm];
        t[0] += b * w.metabolic_term(&out[l.out_edot(0)..l.out_edot(0) + l.nm], mass, &mut de);
        t[1] += b * w.activation * (0..l.nm).map(|m| inp[l.a(m)].powi(2)).sum::<f64>() / nm;
        // The arms' accelerations are slack controls (PredSim's J_arms_dof).
        for i in 0..l.nq {
            let v = b * nlp.acceleration_weight(i) * (inp[l.qdd(i)] / nlp.acceleration_scale(i)).powi(2);
            t[if nlp.is_arm_coordinate(i) { 5 } else { 2 }] += v;
        }
        t[3] += b * (0..l.nq).map(|i| nlp.passive_torque_weight(i) * out[l.out_tp(i)].powi(2)).sum::<f64>();
        t[4] += b * w.actuator_excitation * (0..l.na).map(|k| inp[l.ea(k)].powi(2)).sum::<f64>() / na;
        let (sa, sf) = (crate::transcription::ACTIVATION_RATE_SCALE, crate::transcription::TENDON_FORCE_RATE_SCALE);
        t[5] += b * w.slack * (0..l.nm).map(|m| (inp[l.da(m)] / sa).powi(2) + (inp[l.dft(m)] / sf).powi(2)).sum::<f64>() / nm;
    }
    let names =
        ["metabolic_energy", "muscle_activation", "joint_accelerations", "passive_torques", "actuator_excitation", "slack_controls"];
    names.iter().zip(t).map(|(n, v)| (n.to_string(), v)).collect()
}

/// Stance percentage per side (vertical GRF above `threshold` N).
pub fn stance_percent(tr: &Trajectories, threshold: f64) -> [f64; 2] {
    let n = tr.grf.len().saturating_sub(1).max(1);
    let mut out = [0.0; 2];
    for (side, o) in out.iter_mut().enumerate() {
        let on = tr.grf[..n].iter().filter(|g| g[side][1] > threshold).count();
        *o = 100.0 * on as f64 / n as f64;
    }
    out
}

/// Metabolic cost of transport (J/(kg·m)): the muscles' metabolic rate plus
/// the basal rate `basal` (W), integrated over the cycle by the trapezoidal
/// rule and divided by body mass and distance travelled, as PredSim reports
/// it (`PostProcess_metabolic_energy`, Bhargava et al. 2004 with OpenSim's
/// basal rate 1.2 W/kg); `basal` = 0 gives the muscles' share alone.
pub fn cost_of_transport(tr: &Trajectories, mass: f64, distance: f64, basal: f64) -> f64 {
    let mut e = 0.0;
    for k in 1..tr.time.len() {
        e += (0.5 * (tr.metabolic_rate[k] + tr.metabolic_rate[k - 1]) + basal) * (tr.time[k] - tr.time[k - 1]);
    }
    e / (mass * distance)
}

/// Write muscles.sto (per muscle `_excitation`, `_activation`,
/// `_tendon_force` in N, `_tendon_force_rate` in N/s) and, for a model with
/// activation actuators, actuators.sto (per actuator `_excitation`,
/// `_activation`) into `dir`; kinematics.mot, grf.mot and the other OpenSim
/// files: [`crate::opensim_files::write_opensim_files`]. Together with
/// kinematics.mot and speeds.sto they hold the mesh points' states and
/// controls ([`crate::evaluate::MeshTrajectory`]).
pub fn write_trajectories(nlp: &GaitNlp, tr: &Trajectories, dir: &Path) -> std::io::Result<()> {
    let model = &nlp.dynamics.model;
    let mut mlabels = vec!["time".to_string()];
    for m in &model.muscles {
        for what in ["excitation", "activation", "tendon_force", "tendon_force_rate"] {
            mlabels.push(format!("{}_{what}", m.name));
        }
    }
    let mrows: Vec<Vec<f64>> = (0..tr.time.len())
        .map(|k| {
            let mut r = vec![tr.time[k]];
            for m in 0..model.muscles.len() {
                r.extend([tr.excitation[k][m], tr.activation[k][m], tr.tendon_force[k][m], tr.tendon_force_rate[k][m]]);
            }
            r
        })
        .collect();
    write_storage(&dir.join("muscles.sto"), "predicted muscle excitation, activation, tendon force and its rate", &mlabels, &mrows, false)?;
    if nlp.layout.na == 0 {
        return Ok(());
    }
    let mut alabels = vec!["time".to_string()];
    for &j in &nlp.dynamics.activation_actuators {
        let name = &nlp.dynamics.forces.actuators[j].name;
        alabels.push(format!("{name}_excitation"));
        alabels.push(format!("{name}_activation"));
    }
    let arows: Vec<Vec<f64>> = (0..tr.time.len())
        .map(|k| {
            let mut r = vec![tr.time[k]];
            for a in 0..nlp.layout.na {
                r.extend([tr.actuator_excitation[k][a], tr.actuator_activation[k][a]]);
            }
            r
        })
        .collect();
    write_storage(&dir.join("actuators.sto"), "predicted activation actuators' excitation and activation", &alabels, &arows, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cost_of_transport_adds_the_basal_rate() {
        // A rate rising linearly 100 → 300 W over 1 s: 200 J by the
        // trapezoidal rule; basal 60 W adds 60 J; 50 kg over 1.25 m.
        let tr = Trajectories {
            time: vec![0.0, 0.5, 1.0],
            q: vec![],
            activation: vec![],
            excitation: vec![],
            tendon_force: vec![],
            tendon_force_rate: vec![],
            actuator_activation: vec![],
            actuator_excitation: vec![],
            grf: vec![],
            metabolic_rate: vec![100.0, 200.0, 300.0],
        };
        assert!((cost_of_transport(&tr, 50.0, 1.25, 0.0) - 200.0 / 62.5).abs() < 1e-12);
        assert!((cost_of_transport(&tr, 50.0, 1.25, 60.0) - 260.0 / 62.5).abs() < 1e-12);
    }
}
