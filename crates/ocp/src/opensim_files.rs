//! Result files OpenSim opens as it opens PredSim's: the motion with muscle
//! activations (kinematics.mot), the ground reaction per foot with its centre
//! of pressure and free torque (grf.mot) and the ExternalLoads description
//! that applies it (external_loads.xml), and predgait's own joint torques
//! (joint_torques.sto), the generalized forces OpenSim's inverse dynamics of
//! that motion under those loads should give back, with the q̇ and q̈ they
//! hold at (speeds.sto): OpenSim's InverseDynamicsSolver takes those where
//! its InverseDynamicsTool differentiates a spline through the samples.
//!
//! Contact wrench of a group of spheres (one foot, or the spheres on one
//! body of it). Sphere i pushes on the foot with F_i (ground frame) at its
//! contact point p_i (`ContactForce::point`, midway between the surfaces).
//! With normal-force weights w_i = max(F_i·ŷ, 0) (ŷ: ground's vertical),
//!
//!   F = Σ F_i,    p = Σ w_i p_i / Σ w_i  (centre of pressure),
//!   T = Σ (p_i − p) × F_i                (torque about p),
//!
//! (the plain mean of the p_i where Σ w_i = 0). (F, p, T) is the group's
//! wrench exactly: p × F + T = Σ p_i × F_i about ground's origin, whatever
//! p is. T's vertical component is the free torque; its horizontal
//! components are what is left from the spheres' contact points lying at
//! slightly different heights (indentations of a few millimetres times the
//! friction forces), near zero, and written so that the wrench stays exact.
//!
//! A half-cycle solution is completed to a full cycle by mirroring as
//! [`crate::results::trajectories`] does: the second half is the first with
//! left and right swapped and reflected in the sagittal (x–y) plane: forces
//! and points z → −z, torques (axial vectors) x → −x, y → −y, the centre of
//! pressure moved forward by the half cycle's distance; a mirrored
//! coordinate's generalized force takes the coordinate's sign.
//!
//! Several cycles: each cycle after the first repeats the first shifted by
//! its duration in time and by its stride along the forward coordinate and
//! the centre of pressure's x, the boundary sample written once.

use crate::names::mirror_name;
use crate::point::Workspace;
use crate::results::Trajectories;
use crate::transcription::GaitNlp;
use predgait_model::dynamics::{inverse_dynamics_after_kinematics, ExternalForce};
use predgait_model::kinematics::{forward_kinematics, Stage};
use predgait_model::passive::SpringGeneralizedForce;
use predgait_osim::{write_storage, MotionType};
use std::path::Path;

/// Names of the files [`write_opensim_files`] writes.
pub const FILES: [&str; 5] = ["kinematics.mot", "grf.mot", "external_loads.xml", "joint_torques.sto", "speeds.sto"];

/// A force with its point of application and a couple, all in ground.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Wrench {
    pub force: [f64; 3],
    pub point: [f64; 3],
    pub torque: [f64; 3],
}

impl Wrench {
    /// The wrench of forces `forces[i]` applied at `points[i]` as one force
    /// at the centre of pressure plus a couple (module doc).
    pub fn from_point_forces(forces: &[[f64; 3]], points: &[[f64; 3]]) -> Wrench {
        let mut w = Wrench::default();
        if forces.is_empty() {
            return w;
        }
        let weights: Vec<f64> = forces.iter().map(|f| f[1].max(0.0)).collect();
        let total: f64 = weights.iter().sum();
        let weight = |i: usize| if total > 0.0 { weights[i] / total } else { 1.0 / forces.len() as f64 };
        for (i, (f, p)) in forces.iter().zip(points).enumerate() {
            for d in 0..3 {
                w.force[d] += f[d];
                w.point[d] += weight(i) * p[d];
            }
        }
        for (f, p) in forces.iter().zip(points) {
            let r = [p[0] - w.point[0], p[1] - w.point[1], p[2] - w.point[2]];
            w.torque[0] += r[1] * f[2] - r[2] * f[1];
            w.torque[1] += r[2] * f[0] - r[0] * f[2];
            w.torque[2] += r[0] * f[1] - r[1] * f[0];
        }
        w
    }

    /// The mirror image in the sagittal plane, moved forward by `dx`.
    fn mirrored(&self, dx: f64) -> Wrench {
        let (f, p, t) = (self.force, self.point, self.torque);
        Wrench { force: [f[0], f[1], -f[2]], point: [p[0] + dx, p[1], -p[2]], torque: [-t[0], -t[1], t[2]] }
    }
}

/// The contact spheres on one body: one ExternalForce of external_loads.xml.
#[derive(Debug, Clone)]
pub struct ContactBody {
    pub body: usize,
    pub body_name: String,
    /// 0 right, 1 left (the body name's `_l` suffix, as results.rs).
    pub side: usize,
    /// Indices into the model's contact elements.
    pub spheres: Vec<usize>,
}

/// Per-foot and per-body contact wrenches and predgait's joint torques at
/// the mesh points of one full gait cycle (the times of [`Trajectories`]).
#[derive(Debug, Clone)]
pub struct Loads {
    pub time: Vec<f64>,
    /// Right and left foot.
    pub feet: Vec<[Wrench; 2]>,
    pub bodies: Vec<ContactBody>,
    /// `body_wrenches[point][j]` belongs to `bodies[j]`.
    pub body_wrenches: Vec<Vec<Wrench>>,
    /// `torques[point][coordinate]` = [muscle, passive, actuator, residual]:
    /// the generalized forces of predgait's dynamics (passive = limit
    /// torques, springs and damping) and the dynamics' residual, τ_ID −
    /// (muscle + passive + actuator) with τ_ID the multibody's inverse
    /// dynamics under the contact forces (zero to the solver's tolerance at
    /// a converged solution).
    pub torques: Vec<Vec<[f64; 4]>>,
    /// `speeds[point][coordinate]` = [q̇, q̈] (OpenSim's generalized speeds
    /// and their derivatives) with which the dynamics hold at that point.
    pub speeds: Vec<Vec<[f64; 2]>>,
}

/// The model's contact spheres grouped by body, right side first.
pub fn contact_bodies(nlp: &GaitNlp) -> Vec<ContactBody> {
    let model = &nlp.dynamics.model;
    let mut out: Vec<ContactBody> = Vec::new();
    for (i, c) in nlp.dynamics.forces.contacts.iter().enumerate() {
        match out.iter_mut().find(|b| b.body == c.sphere_body) {
            Some(b) => b.spheres.push(i),
            None => {
                let name = model.bodies[c.sphere_body].name.clone();
                let side = usize::from(name.ends_with("_l"));
                out.push(ContactBody { body: c.sphere_body, body_name: name, side, spheres: vec![i] })
            }
        }
    }
    out.sort_by_key(|b| (b.side, b.body));
    out
}

/// Contact wrenches and joint torques from the (unscaled) solution `x`, at
/// the mesh points, a half cycle mirrored to a full one.
pub fn loads(nlp: &GaitNlp, x: &[f64]) -> Loads {
    let l = nlp.layout;
    let n = nlp.settings.mesh_intervals;
    let tf = x[nlp.final_time()];
    let dynamics = &nlp.dynamics;
    let model = &dynamics.model;
    let nq = l.nq;
    let bodies = contact_bodies(nlp);
    let mut ws = Workspace::<f64>::new(model);
    let mut out = vec![0.0; l.n_outputs()];
    let mut tau = vec![0.0; nq];
    let mut loads = Loads { time: vec![], feet: vec![], bodies: bodies.clone(), body_wrenches: vec![], torques: vec![], speeds: vec![] };
    for k in 0..=n {
        let p = 3 * k;
        loads.time.push(tf * k as f64 / n as f64);
        let q: Vec<f64> = (0..nq).map(|i| x[nlp.state(p, l.q(i))]).collect();
        let qd: Vec<f64> = (0..nq).map(|i| x[nlp.state(p, l.qd(i))]).collect();
        forward_kinematics(model, &q, &qd, &[], Stage::Velocity, &mut ws.kin);
        let cf: Vec<_> = (0..dynamics.forces.contacts.len()).map(|i| dynamics.forces.contact_force(i, &ws.kin)).collect();
        let group = |spheres: &[usize]| {
            let f: Vec<[f64; 3]> = spheres.iter().map(|&i| cf[i].force_on_sphere.0).collect();
            let pt: Vec<[f64; 3]> = spheres.iter().map(|&i| cf[i].point.0).collect();
            Wrench::from_point_forces(&f, &pt)
        };
        let side = |s: usize| -> Vec<usize> { bodies.iter().filter(|b| b.side == s).flat_map(|b| b.spheres.clone()).collect() };
        loads.feet.push([group(&side(0)), group(&side(1))]);
        loads.body_wrenches.push(bodies.iter().map(|b| group(&b.spheres)).collect());
        if k == 0 {
            // Filled in below from the last point (periodicity).
            loads.torques.push(vec![[0.0; 4]; nq]);
            loads.speeds.push(vec![[0.0; 2]; nq]);
            continue;
        }
        // The Radau point at the interval's end coincides with mesh point
        // k: the dynamics hold there with that collocation point's q̈.
        let c = p - 1;
        let mut inp: Vec<f64> = (0..l.n_states()).map(|i| x[nlp.state(p, i)]).collect();
        inp.extend((0..l.n_controls()).map(|i| x[nlp.control(c, i)]));
        dynamics.eval(&inp, &mut out, &mut ws);
        // Inverse dynamics with the contact forces: τ_ID = M q̈ + C − G − Σ Jᵀ F_contact.
        let qdd = &inp[l.qdd(0)..l.qdd(0) + nq];
        forward_kinematics(model, &q, &qd, qdd, Stage::Acceleration, &mut ws.dynamics.kin);
        let external: Vec<ExternalForce<f64>> = (0..dynamics.forces.contacts.len())
            .map(|i| {
                let f = dynamics.forces.contact_force(i, &ws.dynamics.kin);
                ExternalForce { body: dynamics.forces.contacts[i].sphere_body, force: f.force_on_sphere, point: f.point }
            })
            .collect();
        inverse_dynamics_after_kinematics(model, &external, &mut ws.dynamics, &mut tau);
        // The dynamics residual is (τ_ID − τ_applied) / dynamics_scale, so
        // τ_applied = muscle + passive + actuator generalized forces.
        let mut muscle = vec![0.0; nq];
        for m in 0..l.nm {
            let s = &dynamics.surrogates.muscles[m];
            let qm: Vec<f64> = s.coordinate_indices.iter().map(|&i| q[i]).collect();
            let qdm: Vec<f64> = s.coordinate_indices.iter().map(|&i| qd[i]).collect();
            let o = dynamics.eval_muscle(m, &qm, &qdm, [inp[l.a(m)], inp[l.ft(m)], inp[l.da(m)], inp[l.dft(m)]]);
            for (j, &i) in s.coordinate_indices.iter().enumerate() {
                muscle[i] -= o.moment_arms[j] * o.tendon_force;
            }
        }
        let mut passive = vec![0.0; nq];
        for (i, pe) in dynamics.forces.passive.iter().enumerate() {
            passive[pe.coordinate] += dynamics.forces.passive_torque(i, &q, &qd);
        }
        for i in 0..nq {
            if dynamics.damping[i] != 0.0 || dynamics.stiffness[i] != 0.0 {
                passive[i] +=
                    SpringGeneralizedForce::spring_damper(dynamics.stiffness[i], dynamics.damping[i]).generalized_force(q[i], qd[i]);
            }
        }
        let row = (0..nq)
            .map(|i| {
                let residual = out[l.out_dyn(i)] * dynamics.dynamics_scale;
                let applied = tau[i] - residual;
                [muscle[i], passive[i], applied - muscle[i] - passive[i], residual]
            })
            .collect();
        loads.torques.push(row);
        loads.speeds.push((0..nq).map(|i| [qd[i], qdd[i]]).collect());
    }
    let map = &nlp.settings.periodicity.map;
    // A mirrored coordinate's generalized force, speed and acceleration
    // take the coordinate's sign.
    fn mirror_row<const D: usize>(row: &[[f64; D]], map: &[(usize, f64)], l: &crate::point::PointLayout) -> Vec<[f64; D]> {
        (0..l.nq)
            .map(|i| {
                let (src, sign) = map[l.q(i)];
                row[src - l.q(0)].map(|v| sign * v)
            })
            .collect()
    }
    let half = nlp.settings.periodicity.half_cycle;
    // The first mesh point is the last one (full cycle) or its mirror image
    // (half cycle), by periodicity; its q̇ are the states' own.
    loads.torques[0] = if half { mirror_row(&loads.torques[n], map, &l) } else { loads.torques[n].clone() };
    let qdd0 = if half { mirror_row(&loads.speeds[n], map, &l) } else { loads.speeds[n].clone() };
    loads.speeds[0] = (0..nq).map(|i| [x[nlp.state(0, l.qd(i))], qdd0[i][1]]).collect();
    if half {
        let fx = nlp.settings.forward_coordinate;
        let half_distance = x[nlp.state(3 * n, l.q(fx))] - x[nlp.state(0, l.q(fx))];
        // The body each body's mirror image is (same body when unsided).
        let mirror_body: Vec<usize> = bodies
            .iter()
            .map(|b| {
                let other = mirror_name(&b.body_name).unwrap_or_else(|| b.body_name.clone());
                bodies.iter().position(|o| o.body_name == other).unwrap_or(0)
            })
            .collect();
        for k in 1..=n {
            loads.time.push(tf + loads.time[k]);
            let f = loads.feet[k];
            loads.feet.push([f[1].mirrored(half_distance), f[0].mirrored(half_distance)]);
            let w = &loads.body_wrenches[k];
            let mirrored = mirror_body.iter().map(|&j| w[j].mirrored(half_distance)).collect();
            loads.body_wrenches.push(mirrored);
            let t = mirror_row(&loads.torques[k], map, &l);
            loads.torques.push(t);
            let v = mirror_row(&loads.speeds[k], map, &l);
            loads.speeds.push(v);
        }
    }
    loads
}

/// One cycle's rows repeated `cycles` times: cycle c's rows shifted by c
/// cycle durations in the time column (0) and by c strides in the columns
/// `forward` (the forward coordinate, the centres of pressure's x); the
/// sample joining two cycles written once.
fn repeat_cycles(rows: &[Vec<f64>], cycles: usize, stride: f64, forward: &[usize]) -> Vec<Vec<f64>> {
    let n = rows.len() - 1;
    let duration = rows[n][0] - rows[0][0];
    let mut out = rows.to_vec();
    for c in 1..cycles {
        for r in &rows[1..] {
            let mut r = r.clone();
            r[0] += c as f64 * duration;
            for &j in forward {
                r[j] += c as f64 * stride;
            }
            out.push(r);
        }
    }
    out
}

/// The title of a file holding `cycles` gait cycles of `what`.
fn cycles_title(what: &str, cycles: usize) -> String {
    format!("{what} ({cycles} gait cycle{})", if cycles == 1 { "" } else { "s" })
}

/// How many gait cycles a file predgait wrote holds, from its title
/// ("… (N gait cycles)"); 1 for any other title.
pub fn cycles_in_title(title: &str) -> usize {
    let Some(rest) = title.trim_end().strip_suffix(" gait cycles)") else { return 1 };
    rest.rsplit_once('(').and_then(|(_, n)| n.parse().ok()).filter(|&n| n >= 1).unwrap_or(1)
}

/// Column labels of a wrench: `{force}x…z`, `{point}x…z`, `{torque}x…z`.
fn wrench_labels(force: &str, point: &str, torque: &str) -> Vec<String> {
    let xyz = ["x", "y", "z"];
    let mut v: Vec<String> = xyz.iter().map(|d| format!("{force}{d}")).collect();
    v.extend(xyz.iter().map(|d| format!("{point}{d}")));
    v.extend(xyz.iter().map(|d| format!("{torque}{d}")));
    v
}

/// The identifiers (force, point, torque prefixes) of a foot's columns.
fn foot_identifiers(side: usize) -> [String; 3] {
    let s = ["r", "l"][side];
    [format!("ground_force_{s}_v"), format!("ground_force_{s}_p"), format!("ground_torque_{s}_")]
}

/// The identifiers of one contact body's own columns (feet with spheres on
/// several bodies).
fn body_identifiers(body: &str) -> [String; 3] {
    [format!("{body}_force_v"), format!("{body}_force_p"), format!("{body}_torque_")]
}

fn wrench_values(w: &Wrench) -> impl Iterator<Item = f64> + '_ {
    w.force.iter().chain(&w.point).chain(&w.torque).copied()
}

/// Write kinematics.mot (coordinates in degrees or metres, then
/// `<muscle>/activation`, as PredSim's motion file), grf.mot,
/// external_loads.xml, joint_torques.sto and speeds.sto into `dir`, `cycles` gait
/// cycles each (at least 1).
pub fn write_opensim_files(nlp: &GaitNlp, x: &[f64], tr: &Trajectories, dir: &Path, cycles: usize) -> std::io::Result<()> {
    let cycles = cycles.max(1);
    let model = &nlp.dynamics.model;
    let loads = loads(nlp, x);
    let fx = nlp.settings.forward_coordinate;
    let last = tr.time.len() - 1;
    let stride = tr.q[last][fx] - tr.q[0][fx];
    let title = |what: &str| cycles_title(what, cycles);

    // kinematics.mot: the GUI colours a muscle by its `<muscle>/activation` column.
    let mut labels = vec!["time".to_string()];
    labels.extend(model.coordinates.iter().map(|c| c.name.clone()));
    labels.extend(model.muscles.iter().map(|m| format!("{}/activation", m.name)));
    let rows: Vec<Vec<f64>> = (0..tr.time.len())
        .map(|k| {
            let mut r = vec![tr.time[k]];
            r.extend(model.coordinates.iter().enumerate().map(|(i, c)| {
                if c.motion_type == MotionType::Translational {
                    tr.q[k][i]
                } else {
                    tr.q[k][i].to_degrees()
                }
            }));
            r.extend(&tr.activation[k]);
            r
        })
        .collect();
    let rows = repeat_cycles(&rows, cycles, stride, &[1 + fx]);
    write_storage(&dir.join("kinematics.mot"), &title("predicted kinematics and muscle activations"), &labels, &rows, true)?;

    // grf.mot: per foot, then per body where a foot's spheres sit on several bodies.
    let several = |side: usize| loads.bodies.iter().filter(|b| b.side == side).count() > 1;
    let own_columns: Vec<usize> = (0..loads.bodies.len()).filter(|&j| several(loads.bodies[j].side)).collect();
    let mut glabels = vec!["time".to_string()];
    for side in 0..2 {
        let [f, p, t] = foot_identifiers(side);
        glabels.extend(wrench_labels(&f, &p, &t));
    }
    for &j in &own_columns {
        let [f, p, t] = body_identifiers(&loads.bodies[j].body_name);
        glabels.extend(wrench_labels(&f, &p, &t));
    }
    let grows: Vec<Vec<f64>> = (0..loads.time.len())
        .map(|k| {
            let mut r = vec![loads.time[k]];
            for side in 0..2 {
                r.extend(wrench_values(&loads.feet[k][side]));
            }
            for &j in &own_columns {
                r.extend(wrench_values(&loads.body_wrenches[k][j]));
            }
            r
        })
        .collect();
    // The points' x columns: 1 + 9 w + 3 for wrench w.
    let cop_x: Vec<usize> = (0..2 + own_columns.len()).map(|w| 1 + 9 * w + 3).collect();
    let grows = repeat_cycles(&grows, cycles, stride, &cop_x);
    write_storage(&dir.join("grf.mot"), &title("predicted ground reaction force, centre of pressure and torque"), &glabels, &grows, false)?;

    // external_loads.xml: one ExternalForce per contact body.
    let mut forces = String::new();
    for (j, b) in loads.bodies.iter().enumerate() {
        let [f, p, t] = if own_columns.contains(&j) { body_identifiers(&b.body_name) } else { foot_identifiers(b.side) };
        forces.push_str(&format!(
            "\t\t\t<ExternalForce name=\"{name}\">\n\
             \t\t\t\t<applied_to_body>{name}</applied_to_body>\n\
             \t\t\t\t<force_expressed_in_body>ground</force_expressed_in_body>\n\
             \t\t\t\t<point_expressed_in_body>ground</point_expressed_in_body>\n\
             \t\t\t\t<force_identifier>{f}</force_identifier>\n\
             \t\t\t\t<point_identifier>{p}</point_identifier>\n\
             \t\t\t\t<torque_identifier>{t}</torque_identifier>\n\
             \t\t\t\t<data_source_name>grf.mot</data_source_name>\n\
             \t\t\t</ExternalForce>\n",
            name = b.body_name
        ));
    }
    let xml = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n\
         <OpenSimDocument Version=\"40000\">\n\
         \t<ExternalLoads name=\"predicted_ground_reaction\">\n\
         \t\t<objects>\n{forces}\t\t</objects>\n\
         \t\t<groups />\n\
         \t\t<datafile>grf.mot</datafile>\n\
         \t</ExternalLoads>\n\
         </OpenSimDocument>\n"
    );
    std::fs::write(dir.join("external_loads.xml"), xml)?;

    // joint_torques.sto: OpenSim's inverse-dynamics labels for the total
    // muscle + passive + actuator, then each, then the dynamics' residual.
    let mut tlabels = vec!["time".to_string()];
    for c in &model.coordinates {
        let kind = if c.motion_type == MotionType::Translational { "force" } else { "moment" };
        tlabels.push(format!("{}_{kind}", c.name));
    }
    for part in ["muscle", "passive", "actuator", "residual"] {
        tlabels.extend(model.coordinates.iter().map(|c| format!("{}_{part}", c.name)));
    }
    let trows: Vec<Vec<f64>> = (0..loads.time.len())
        .map(|k| {
            let t = &loads.torques[k];
            let mut r = vec![loads.time[k]];
            r.extend(t.iter().map(|v| v[0] + v[1] + v[2]));
            for part in 0..4 {
                r.extend(t.iter().map(|v| v[part]));
            }
            r
        })
        .collect();
    let trows = repeat_cycles(&trows, cycles, stride, &[]);
    write_storage(
        &dir.join("joint_torques.sto"),
        &title("predicted generalized forces: muscle + passive + actuator, each, and the dynamics residual"),
        &tlabels,
        &trows,
        false,
    )?;

    // speeds.sto: q̇ and q̈ of the dynamics at each sample (radians, metres),
    // what OpenSim's InverseDynamicsSolver takes besides q.
    let mut slabels = vec!["time".to_string()];
    slabels.extend(model.coordinates.iter().map(|c| format!("{}/speed", c.name)));
    slabels.extend(model.coordinates.iter().map(|c| format!("{}/acceleration", c.name)));
    let srows: Vec<Vec<f64>> = (0..loads.time.len())
        .map(|k| {
            let v = &loads.speeds[k];
            let mut r = vec![loads.time[k]];
            r.extend(v.iter().map(|s| s[0]));
            r.extend(v.iter().map(|s| s[1]));
            r
        })
        .collect();
    let srows = repeat_cycles(&srows, cycles, stride, &[]);
    write_storage(&dir.join("speeds.sto"), &title("predicted generalized speeds and accelerations"), &slabels, &srows, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wrench_at_its_centre_of_pressure_is_the_spheres_wrench() {
        // Two spheres: heel (200 N up, 30 N back) and toe (600 N up, 20 N
        // forward, 10 N lateral), contact points at slightly different heights.
        let f = [[-30.0, 200.0, 0.0], [20.0, 600.0, 10.0]];
        let p = [[0.10, -0.002, 0.05], [0.30, -0.004, 0.07]];
        let w = Wrench::from_point_forces(&f, &p);
        assert_eq!(w.force, [-10.0, 800.0, 10.0]);
        // Weighted by the normal forces 1/4 and 3/4.
        let cop = [0.25, -0.0035, 0.065];
        for d in 0..3 {
            assert!((w.point[d] - cop[d]).abs() < 1e-15, "{:?}", w.point);
        }
        // Σ p_i × F_i about the origin = p × F + T.
        let cross = |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        let (m0, m1, mw) = (cross(p[0], f[0]), cross(p[1], f[1]), cross(w.point, w.force));
        for d in 0..3 {
            assert!((m0[d] + m1[d] - mw[d] - w.torque[d]).abs() < 1e-12);
        }
        // Free torque about the vertical: Σ (r_z F_x − r_x F_z) with r = p_i − COP.
        let ty = (0.05 - 0.065) * -30.0 - (0.10 - 0.25) * 0.0 + (0.07 - 0.065) * 20.0 - (0.30 - 0.25) * 10.0;
        assert!((w.torque[1] - ty).abs() < 1e-12, "{}", w.torque[1]);
        // Off the ground: the points' mean, the wrench still exact.
        let w = Wrench::from_point_forces(&[[0.0, -1e-9, 0.0], [1e-9, 0.0, 0.0]], &p);
        assert!((w.point[0] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn the_mirror_image_reflects_in_the_sagittal_plane() {
        let w = Wrench { force: [1.0, 2.0, 3.0], point: [0.5, 0.0, 0.1], torque: [4.0, 5.0, 6.0] };
        let m = w.mirrored(0.6);
        assert_eq!(m.force, [1.0, 2.0, -3.0]);
        assert_eq!(m.point, [1.1, 0.0, -0.1]);
        assert_eq!(m.torque, [-4.0, -5.0, 6.0]);
    }

    #[test]
    fn the_title_says_how_many_cycles() {
        for n in [1, 2, 3, 12] {
            assert_eq!(cycles_in_title(&cycles_title("predicted kinematics", n)), n);
        }
        assert_eq!(cycles_in_title("Coordinates"), 1);
        assert_eq!(cycles_in_title("walk (x gait cycles)"), 1);
        assert_eq!(cycles_in_title("walk (0 gait cycles)"), 1);
    }

    #[test]
    fn cycles_repeat_shifted_with_the_joining_sample_once() {
        let rows = vec![vec![0.0, 0.0, 7.0], vec![0.5, 0.6, 8.0], vec![1.0, 1.2, 7.0]];
        let out = repeat_cycles(&rows, 2, 1.2, &[1]);
        assert_eq!(out.len(), 5);
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15);
        assert!(close(&out[3], &[1.5, 1.8, 8.0]), "{:?}", out[3]);
        assert!(close(&out[4], &[2.0, 2.4, 7.0]), "{:?}", out[4]);
    }
}
