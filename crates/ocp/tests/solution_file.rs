//! `solution.bin`: a primal–dual point written and read back bit for bit;
//! a file of another problem, a truncated file and a file of another kind
//! are errors naming the file and what differs; a solution on another mesh
//! is interpolated (exactly for polynomials of the collocation's degree).
use predgait_ocp::setup::{build, half_cycle_periodicity, SimulationSettings};
use predgait_ocp::solution_file::{interpolate, read, write, Multipliers, Solution};
use predgait_ocp::transcription::GaitNlp;
use std::path::PathBuf;

fn nlp(mesh: usize, half_cycle: bool) -> GaitNlp {
    let model =
        predgait_model::load_model(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/registry/gait9dof18musc.osim")).unwrap();
    build(model, &SimulationSettings { mesh_intervals: mesh, half_cycle, ..Default::default() }).unwrap()
}

/// Distinct values everywhere (negative, tiny, large) so that a swapped or
/// shifted array cannot pass.
fn solution(nlp: &GaitNlp) -> Solution {
    let (n, m) = (nlp.n_variables(), nlp.n_constraints());
    let v = |k: usize, salt: f64| (0..k).map(|i| ((i as f64 + salt) * 0.37).sin() * 10f64.powi((i % 7) as i32 - 3)).collect::<Vec<_>>();
    Solution {
        x: v(n, 0.1),
        multipliers: Multipliers { lambda: v(m, 0.2), z_lower: v(n, 0.3), z_upper: v(n, 0.4) },
        objective_scaling: 6.2e-3,
        interpolated_from: None,
        mirrored: false,
    }
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("predgait-solution-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn round_trip_is_exact() {
    let p = nlp(4, true);
    let s = solution(&p);
    let file = temp("round.bin");
    write(&file, &p, &s).unwrap();
    let back = read(&file, &p).unwrap();
    assert!(back.x.iter().zip(&s.x).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(back, s);
}

#[test]
fn another_problem_is_refused() {
    let p = nlp(4, true);
    let file = temp("other.bin");
    write(&file, &p, &solution(&p)).unwrap();
    // A full cycle does not start a half cycle (the other way is mirrored).
    let full = nlp(4, false);
    let full_file = temp("other-full.bin");
    write(&full_file, &full, &solution(&full)).unwrap();
    let err = read(&full_file, &p).unwrap_err();
    assert!(err.contains("half_cycle is false in the file, true in the problem"), "{err}");
    // A model with other muscles: the first that differs is named.
    let mut q = nlp(4, true);
    q.dynamics.model.muscles[2].name = "renamed".into();
    let err = read(&file, &q).unwrap_err();
    assert!(err.contains("muscles[2]") && err.contains("renamed"), "{err}");
}

#[test]
fn damaged_files_are_refused() {
    let p = nlp(4, true);
    let file = temp("damaged.bin");
    write(&file, &p, &solution(&p)).unwrap();
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&file, &bytes[..bytes.len() - 8]).unwrap();
    let err = read(&file, &p).unwrap_err();
    assert!(err.contains("damaged.bin") && err.contains("truncated"), "{err}");
    // A NaN among the values.
    let mut s = solution(&p);
    s.multipliers.z_upper[3] = f64::NAN;
    write(&file, &p, &s).unwrap();
    let err = read(&file, &p).unwrap_err();
    assert!(err.contains("z_upper[3] is not finite"), "{err}");
    std::fs::write(&file, "time\tpelvis_tx\n0\t0\n").unwrap();
    let err = read(&file, &p).unwrap_err();
    assert!(err.contains("damaged.bin") && err.contains("not a predgait solution file"), "{err}");
    std::fs::write(&file, "no newline").unwrap();
    assert!(read(&file, &p).unwrap_err().contains("not a predgait solution file"));
}

/// Onto another mesh: states that are cubic in time and controls and
/// multipliers that are quadratic come out exact (the collocation
/// polynomials reproduce them); point multipliers scale with the interval
/// length, the periodicity/speed ones and the duration are kept; per-interval
/// controls take the old interval's value at the new interval's midpoint.
#[test]
fn another_mesh_is_interpolated() {
    let (coarse, fine) = (nlp(4, true), nlp(7, true));
    let (ns, nu, nc) = (coarse.layout.n_states(), coarse.layout.n_controls(), coarse.layout.n_constraints());
    let tau = coarse.radau.tau;
    let time = |p: usize, n: usize| if p == 0 { 0.0 } else { (((p - 1) / 3) as f64 + tau[(p - 1) % 3 + 1]) / n as f64 };
    let cubic = |i: usize, t: f64| 0.3 + 0.1 * i as f64 - 1.7 * t + 0.9 * t * t + 0.4 * t * t * t;
    let quad = |i: usize, t: f64| 1.0 + 0.01 * i as f64 + 2.0 * t - 3.0 * t * t;
    let fill = |p: &GaitNlp, scale: f64| {
        let n_mesh = p.settings.mesh_intervals;
        let mut s = solution(p);
        for pt in 0..p.n_state_points() {
            for i in 0..ns {
                let v = p.state(pt, i);
                s.x[v] = cubic(i, time(pt, n_mesh));
                s.multipliers.z_lower[v] = scale * quad(i, time(pt, n_mesh)).abs();
            }
        }
        for c in 0..p.n_collocation() {
            for i in 0..nu {
                if !p.per_interval_control(i) {
                    s.x[p.control(c, i)] = quad(i, time(c + 1, n_mesh));
                } else {
                    // The interval's value in its first point's slot; the others are unused (0).
                    s.x[p.control(c, i) + (c % 3) * nu] = if c % 3 == 0 { (c / 3) as f64 } else { 0.0 };
                }
            }
            for r in 0..nc + ns {
                s.multipliers.lambda[c * (nc + ns) + r] = scale * quad(r, time(c + 1, n_mesh));
            }
        }
        s
    };
    let from = fill(&coarse, 1.0);
    let to = interpolate(&from, 4, &fine);
    let expect = fill(&fine, 4.0 / 7.0);
    assert_eq!(to.interpolated_from, Some(4));
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12 * (1.0 + b.abs());
    for pt in 0..fine.n_state_points() {
        for i in 0..ns {
            let v = fine.state(pt, i);
            assert!(close(to.x[v], expect.x[v]), "state {i} at point {pt}: {} vs {}", to.x[v], expect.x[v]);
        }
    }
    for c in 0..fine.n_collocation() {
        for i in 0..nu {
            let v = fine.control(c, i);
            if !fine.per_interval_control(i) {
                assert!(close(to.x[v], expect.x[v]), "control {i} at point {c}");
            } else if c % 3 == 0 {
                // New interval k's midpoint (k + 0.5)/7 lies in old interval floor(4 (k + 0.5)/7).
                assert_eq!(to.x[v], ((4.0 * ((c / 3) as f64 + 0.5) / 7.0).floor()), "per-interval control {i} at point {c}");
            }
        }
        for r in 0..nc + ns {
            let k = c * (nc + ns) + r;
            assert!(close(to.multipliers.lambda[k], expect.multipliers.lambda[k]), "row {r} at point {c}");
        }
    }
    for pt in 0..fine.n_state_points() {
        let v = fine.state(pt, 0);
        assert!(close(to.multipliers.z_lower[v], expect.multipliers.z_lower[v]), "z_lower at point {pt}");
    }
    let (m_old, m_new) = (coarse.n_constraints(), fine.n_constraints());
    assert_eq!(to.multipliers.lambda[m_new - ns..], from.multipliers.lambda[m_old - ns..]);
    assert_eq!(to.x[fine.final_time()], from.x[coarse.final_time()]);
    // Through the file: read() interpolates a solution of another mesh.
    let file = temp("coarse.bin");
    write(&file, &coarse, &from).unwrap();
    let read_back = read(&file, &fine).unwrap();
    assert_eq!(read_back.x, to.x);
    // The same mesh: the identity.
    let same = interpolate(&from, 4, &coarse);
    assert!(same.x.iter().zip(&from.x).all(|(a, b)| close(*a, *b)));
}

/// A half-cycle solution read by a full-cycle problem on twice its intervals
/// is mirrored. On the left–right symmetric gait9dof18musc, at the mirrored
/// point, the full cycle's rows of its first half are the half cycle's, those
/// of its second half the same rows of the partner coordinate, muscle or state
/// with its sign, its periodicity residuals the half cycle's mirrored, and its
/// objective (cost per distance) the half cycle's.
#[test]
fn a_half_cycle_solution_starts_a_full_cycle_mirrored() {
    let (n, mut half, mut full) = (3, nlp(3, true), nlp(6, false));
    let l = half.layout;
    let (ns, nc) = (l.n_states(), l.n_constraints());
    // The quasi-random guess moved off its symmetric, static posture.
    let mut x = half.guess.clone();
    let last = x.len() - 1;
    for (i, v) in x.iter_mut().enumerate().take(last) {
        *v += 0.02 * ((i as f64) * 0.73).sin();
    }
    // Periodic as the half cycle's solutions are: the last point is the
    // first's mirror image (the forward coordinate moved on).
    let map = half_cycle_periodicity(&half.dynamics).unwrap().map;
    let fx = l.q(full.settings.forward_coordinate);
    for i in (0..ns).filter(|&i| i != fx) {
        let (src, sign) = map[i];
        x[half.state(3 * n, i)] = sign * x[half.state(0, src)];
    }
    let sol = Solution {
        x: x.clone(),
        multipliers: Multipliers { lambda: vec![0.5; half.n_constraints()], z_lower: vec![0.25; x.len()], z_upper: vec![0.75; x.len()] },
        objective_scaling: 1.0,
        interpolated_from: None,
        mirrored: false,
    };
    let file = temp("half.bin");
    write(&file, &half, &sol).unwrap();
    let m = read(&file, &full).unwrap();
    assert!(m.mirrored && m.interpolated_from == Some(n));
    assert_eq!(m.x.len(), full.n_variables());
    assert_eq!(m.x[m.x.len() - 1], 2.0 * x[last]);
    // Multipliers: the point rows' and bounds' halved.
    assert_eq!((m.multipliers.lambda[0], m.multipliers.z_lower[0], m.multipliers.z_upper[0]), (0.25, 0.125, 0.375));

    let (mut gh, mut gf) = (vec![0.0; half.n_constraints()], vec![0.0; full.n_constraints()]);
    half.constraints(&x, &mut gh);
    full.constraints(&m.x, &mut gf);
    let partner_row = |r: usize| -> (usize, f64) {
        if r < l.nq {
            let (src, sign) = map[l.q(r)];
            (src - l.q(0), sign)
        } else if r < nc {
            let k = (r - l.nq) % l.nm;
            (r - k + map[l.a(k)].0 - l.a(0), 1.0)
        } else {
            let (src, sign) = map[r - nc];
            (nc + src, sign)
        }
    };
    let per = nc + ns;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()));
    for c in 0..3 * n {
        for r in 0..per {
            let (first, second) = (gf[c * per + r], gf[(c + 3 * n) * per + r]);
            assert!(close(first, gh[c * per + r]), "point {c} row {r}: {first} vs {}", gh[c * per + r]);
            let (src, sign) = partner_row(r);
            assert!(close(second, sign * gh[c * per + src]), "point {} row {r}: {second} vs {}", c + 3 * n, sign * gh[c * per + src]);
        }
    }
    // Periodicity (every state but the forward coordinate), then the speed.
    let (ph, pf) = (3 * n * per, 6 * n * per);
    let states: Vec<usize> = (0..ns).filter(|&i| i != fx).collect();
    for (k, &i) in states.iter().enumerate() {
        let (src, sign) = map[i];
        let j = states.iter().position(|&s| s == src).unwrap();
        assert!(close(gf[pf + k], sign * gh[ph + j]), "periodicity of state {i}: {} vs {}", gf[pf + k], sign * gh[ph + j]);
    }
    assert!(close(gf[pf + ns - 1], 2.0 * gh[ph + ns - 1]), "speed: {} vs {}", gf[pf + ns - 1], gh[ph + ns - 1]);
    let (jh, jf) = (half.objective(&x), full.objective(&m.x));
    assert!(close(jf, jh), "objective {jf} vs {jh}");
}
