//! Exact Hessian of the Lagrangian σ∇²f + Σ λᵣ∇²gᵣ of the transcription.
//!
//! The point function is a sum of parts (the skeleton and each muscle, see
//! [`PointDynamics::eval_parts`]) and so is the weighted sum of its outputs
//! the Lagrangian needs: Φ = Σᵣ λᵣ outᵣ + σ c (k Σₘ Ėₘᵖ + c_T Σᵢ T_p,ᵢ²),
//! the cost's metabolic term taken per muscle (PredSim's form). Each part's
//! Hessian is computed exactly by forward-over-forward AD (hyper-dual
//! numbers, [`HyperDual<K>`]) over its own inputs in chunks of K:
//! a muscle's (a, F̃ᵀ, ȧ, dF̃ᵀ/dt and the q, q̇ it spans), the skeleton's
//! q, q̇ with each other. A block on the diagonal (a chunk with itself)
//! seeds ε₁ and ε₂ on the same inputs, so it runs on [`SymHyperDual`]
//! (ε₂ = ε₁, the upper triangle of ε₁ε₂ only); a muscle with at most
//! [`MAX_MUSCLE_PASS`] inputs is one such block. The skeleton is affine in q̈ (and linear in the
//! actuator activations): with M(q) the symmetric mass matrix,
//! ∂²(λᵀτ)/∂q ∂q̈ = ∂(M(q) λ)/∂q, and M(q) λ = τ(q, q̇, λ) − τ(q, q̇, 0), so
//! that block takes first-order dual passes only (one per coordinate). The
//! cost's quadratic terms in the inputs and the defects' t_f × rate products
//! are added analytically; periodicity and the average speed are linear.

use super::GaitNlp;
use crate::hyper_dual::{HessianDual, HyperDual, SymHyperDual};
use crate::point::{EvalMask, PointLayout, SkeletonPart, Workspace};
use num_dual::{Dual64, DualNum};
use predgait_model::Model;
use rayon::prelude::*;

const K: usize = 8;
type Hd = HyperDual<K>;
/// A diagonal block's hyper-dual numbers (ε₂ = ε₁), for chunks of K.
type Sd = SymHyperDual<K, { K * (K + 1) / 2 }>;
/// The most inputs a muscle's Hessian takes in one symmetric pass (more:
/// chunks of K).
const MAX_MUSCLE_PASS: usize = 16;
/// The most inputs of an unbranched run of joints (the pelvis's 6
/// coordinates) kept in one chunk with symmetric passes; longer runs are
/// chunked by K. Its blocks with chunks of at most K run on
/// `HyperDual<12, 8>`: for the pelvis of the 3D models one pass with each
/// other chunk instead of two.
const MAX_SKELETON_CHUNK: usize = 12;
/// The smaller hyper-dual size the blocks of few inputs take (the 2D
/// models' chunks: the pelvis's or a leg's 3 coordinates, q and q̇ of
/// each; a muscle spanning one coordinate): every operation of a
/// hyper-dual number costs as many of its parts as it holds, used or not,
/// and is copied whole. Each part is computed from the same parts of the
/// operands, so the values are those of the larger type to the bit.
const SMALL: usize = 6;
type Hs = HyperDual<SMALL>;
type Ss = SymHyperDual<SMALL, { SMALL * (SMALL + 1) / 2 }>;

/// One hyper-dual pass: the part it evaluates and the two input chunks
/// seeded (ε₁ on `a`, ε₂ on `b`; `a == b` on diagonal blocks).
#[derive(Debug, Clone)]
struct Block {
    mask: EvalMask,
    a: Vec<usize>,
    b: Vec<usize>,
    diagonal: bool,
    /// A muscle's block: the muscle and the positions of `a` and `b` in its
    /// own inputs [a, F̃ᵀ, ȧ, dF̃ᵀ/dt, q spanned, q̇ spanned].
    muscle: Option<(usize, Vec<usize>, Vec<usize>)>,
    /// A skeleton block's terms (None: the whole skeleton, the baseline).
    skeleton: Option<SkeletonPart>,
}

/// The Hessian's pattern: the passes per collocation point, the local
/// input pairs they yield (in evaluation order), and where each lands.
#[derive(Debug, Clone)]
pub struct HessianPattern {
    blocks: Vec<Block>,
    /// Lower-triangle (row ≥ col) entries, duplicates merged.
    pub structure: Vec<(usize, usize)>,
    /// Per collocation point, the structure position of each local pair.
    point_pos: Vec<Vec<usize>>,
    /// The (q_k, q̈_j) entries, one pass per k ([`QqddPass`]).
    qqdd: Vec<QqddPass>,
    /// Per collocation point, positions of the (q_k, q̈_j) entries in the
    /// order of `qqdd` and its `j`.
    qqdd_pos: Vec<Vec<usize>>,
    /// Per collocation point: structure positions of the analytic
    /// diagonal cost entries (local input, position).
    diag_pos: Vec<Vec<(usize, usize)>>,
    /// How the passes are formed (the default, or a baseline of `bench_ocp
    /// -- jacobian`; the values are the same).
    ways: HessianWays,
    /// Per collocation point and state: positions of (t_f, rate variable)
    /// and, with a decay term, (t_f, state).
    defect_pos: Vec<Vec<(usize, Option<usize>)>>,
}

/// The (q_k, q̈_j) entries ∂(M(q) λ)_j/∂q_k of one coordinate k: the
/// coordinates j and the skeleton's terms that depend on q_k (None: the
/// whole skeleton, the baseline).
#[derive(Debug, Clone)]
struct QqddPass {
    k: usize,
    j: Vec<usize>,
    part: Option<SkeletonPart>,
}

/// How the Hessian's passes are formed; every way gives the same values.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HessianWays {
    /// The skeleton's blocks by subtree ([`GaitNlp::enable_exact_hessian_with`]).
    skeleton_by_subtree: bool,
    /// Muscle blocks from the muscle's own inputs ([`muscle_block`]) rather
    /// than through the whole point function with one part masked in.
    direct_muscles: bool,
    /// num-dual's `HyperDualSVec64<K, K>` instead of [`HyperDual<K>`].
    num_dual: bool,
    /// Diagonal blocks by [`SymHyperDual`] (half the ε₁ε₂ work), and a
    /// muscle's whole block in one such pass when it has at most
    /// [`MAX_MUSCLE_PASS`] inputs (with `direct_muscles`, not `num_dual`).
    symmetric: bool,
    /// Blocks of at most [`SMALL`] inputs on hyper-duals of that size
    /// (not with `num_dual`).
    small: bool,
}

impl HessianWays {
    const DEFAULT: HessianWays =
        HessianWays { skeleton_by_subtree: true, direct_muscles: true, num_dual: false, symmetric: true, small: true };

    /// Diagonal blocks by [`SymHyperDual`].
    fn symmetric(&self) -> bool {
        self.symmetric && !self.num_dual
    }

    /// Blocks of at most [`SMALL`] inputs on hyper-duals of that size.
    fn small(&self) -> bool {
        self.small && !self.num_dual
    }

    /// A muscle's inputs (positions 0..n) in the chunks its passes seed.
    fn muscle_chunks(&self, n: usize) -> Vec<Vec<usize>> {
        let positions: Vec<usize> = (0..n).collect();
        if self.symmetric() && self.direct_muscles && n <= MAX_MUSCLE_PASS {
            vec![positions]
        } else {
            chunks(&positions)
        }
    }
}

fn chunks(v: &[usize]) -> Vec<Vec<usize>> {
    v.chunks(K).map(|c| c.to_vec()).collect()
}

impl GaitNlp {
    /// Whether [`GaitNlp::hessian_values`] applies: the metabolic cost must
    /// be PredSim's per-muscle form (separable over muscles).
    pub fn exact_hessian_supported(&self) -> Result<(), String> {
        if self.settings.weights.metabolic_per_muscle {
            Ok(())
        } else {
            Err("the exact Hessian needs weights.metabolic_per_muscle = true (PredSim's per-muscle metabolic term)".into())
        }
    }

    /// Evaluate the muscles' Hessian blocks from their own inputs (default)
    /// or, `false`, through the whole point function (the baseline).
    pub fn use_direct_muscle_hessian(&mut self, on: bool) {
        self.rebuild_hessian(|w| w.direct_muscles = on);
    }

    /// Evaluate the passes with num-dual's hyper-dual numbers (`true`, the
    /// baseline) or with [`HyperDual`] (`false`, the default).
    pub fn use_num_dual_hyper_duals(&mut self, on: bool) {
        self.rebuild_hessian(|w| w.num_dual = on);
    }

    /// Evaluate the diagonal blocks with [`SymHyperDual`] and each muscle
    /// in one pass (`true`, the default) or every block with [`HyperDual`]
    /// in chunks of K (`false`, the baseline).
    pub fn use_symmetric_diagonal_blocks(&mut self, on: bool) {
        self.rebuild_hessian(|w| w.symmetric = on);
    }

    /// Evaluate the blocks of at most [`SMALL`] inputs on hyper-duals of
    /// that size (`true`, the default) or of K (`false`, the baseline; the
    /// same values to the bit).
    pub fn use_small_hyper_duals(&mut self, on: bool) {
        self.rebuild_hessian(|w| w.small = on);
    }

    /// Rebuild an enabled Hessian pattern with its ways changed by `f`.
    fn rebuild_hessian(&mut self, f: impl FnOnce(&mut HessianWays)) {
        if let Some(h) = &self.hessian {
            let mut ways = h.ways;
            f(&mut ways);
            if ways != h.ways {
                self.build_hessian_pattern(ways);
            }
        }
    }

    /// Build the Hessian pattern (once; needed before `hessian_values`).
    pub fn enable_exact_hessian(&mut self) -> Result<(), String> {
        self.enable_exact_hessian_with(true)
    }

    /// [`GaitNlp::enable_exact_hessian`] with the skeleton's blocks by
    /// subtree (`true`, the default: chunks follow the tree, each pass
    /// evaluates only the terms that couple its two chunks, and chunk pairs
    /// no term couples are structural zeros) or, `false`, every pair of
    /// chunks of all q, q̇ through the whole skeleton (the baseline of
    /// `bench_ocp -- jacobian`). Rebuilds the pattern if it was built the
    /// other way.
    pub fn enable_exact_hessian_with(&mut self, skeleton_by_subtree: bool) -> Result<(), String> {
        self.exact_hessian_supported()?;
        let mut ways = self.hessian.as_ref().map_or(HessianWays::DEFAULT, |h| h.ways);
        ways.skeleton_by_subtree = skeleton_by_subtree;
        if self.hessian.as_ref().map(|h| h.ways) != Some(ways) {
            self.build_hessian_pattern(ways);
        }
        Ok(())
    }

    /// The passes per collocation point and where their entries land.
    fn build_hessian_pattern(&mut self, ways: HessianWays) {
        let skeleton_by_subtree = ways.skeleton_by_subtree;
        let l = self.layout;
        let (nq, nm) = (l.nq, l.nm);
        let mut blocks = Vec::new();
        // Skeleton: q, q̇ with each other (q̈ below).
        let skel_mask = EvalMask { skeleton: true, muscles: vec![false; nm] };
        let cq = if skeleton_by_subtree {
            skeleton_chunks(&self.dynamics.model, &l, if ways.symmetric() { MAX_SKELETON_CHUNK } else { K })
        } else {
            chunks(&(0..nq).map(|i| l.q(i)).chain((0..nq).map(|i| l.qd(i))).collect::<Vec<_>>())
        };
        let coords = |c: &[usize]| c.iter().map(|&j| if j < l.qd(0) { j - l.q(0) } else { j - l.qd(0) }).collect::<Vec<_>>();
        for i in 0..cq.len() {
            for j in i..cq.len() {
                // By subtree, a pair no term couples is a structural zero.
                let skeleton = if skeleton_by_subtree {
                    let Some(part) = self.dynamics.skeleton_part(&coords(&cq[i]), &coords(&cq[j])) else { continue };
                    Some(part)
                } else {
                    None
                };
                blocks.push(Block {
                    mask: skel_mask.clone(),
                    a: cq[i].clone(),
                    b: cq[j].clone(),
                    diagonal: i == j,
                    muscle: None,
                    skeleton,
                });
            }
        }
        // Muscles: their own inputs and the coordinates they span.
        for m in 0..nm {
            let mut mask = EvalMask { skeleton: false, muscles: vec![false; nm] };
            mask.muscles[m] = true;
            let span = &self.dynamics.surrogates.muscles[m].coordinate_indices;
            let inputs = muscle_inputs(&l, m, span);
            let cm = ways.muscle_chunks(inputs.len());
            let global = |c: &[usize]| c.iter().map(|&p| inputs[p]).collect::<Vec<_>>();
            for i in 0..cm.len() {
                for j in i..cm.len() {
                    blocks.push(Block {
                        mask: mask.clone(),
                        a: global(&cm[i]),
                        b: global(&cm[j]),
                        diagonal: i == j,
                        muscle: Some((m, cm[i].clone(), cm[j].clone())),
                        skeleton: None,
                    });
                }
            }
        }
        let mut local = Vec::new();
        for b in &blocks {
            for (ia, &ja) in b.a.iter().enumerate() {
                for (ib, &jb) in b.b.iter().enumerate() {
                    if !b.diagonal || ia >= ib {
                        local.push((ja, jb));
                    }
                }
            }
        }
        // Global positions, duplicates merged.
        let mut index = std::collections::HashMap::new();
        let mut structure = Vec::new();
        let mut pos_of = |r: usize, c: usize, structure: &mut Vec<(usize, usize)>| -> usize {
            let key = (r.max(c), r.min(c));
            *index.entry(key).or_insert_with(|| {
                structure.push(key);
                structure.len() - 1
            })
        };
        let diag_inputs: Vec<usize> =
            (0..nm).flat_map(|m| [l.a(m), l.da(m), l.dft(m)]).chain((0..nq).map(|i| l.qdd(i))).chain((0..l.na).map(|k| l.ea(k))).collect();
        let tf = self.final_time();
        // (q_k, q̈_j): M(q)_jk' sums the bodies below both coordinates, so
        // ∂(M λ)_j/∂q_k needs a body whose path holds both k and j.
        let all: Vec<usize> = (0..nq).collect();
        let model = &self.dynamics.model;
        let paths: Vec<Vec<usize>> = (0..model.bodies.len()).map(|b| model.path_coordinates(b)).collect();
        let qqdd: Vec<QqddPass> = (0..nq)
            .map(|k| {
                if !skeleton_by_subtree {
                    return QqddPass { k, j: all.clone(), part: None };
                }
                let j = all.iter().copied().filter(|&j| paths.iter().any(|p| p.contains(&k) && p.contains(&j))).collect();
                QqddPass { k, j, part: self.dynamics.skeleton_part(&[k], &all) }
            })
            .collect();
        let (mut point_pos, mut diag_pos, mut defect_pos, mut qqdd_pos) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for c in 0..self.n_collocation() {
            point_pos.push(local.iter().map(|&(a, b)| pos_of(self.input_var(c, a), self.input_var(c, b), &mut structure)).collect());
            qqdd_pos.push(
                qqdd.iter()
                    .flat_map(|p| p.j.iter().map(move |&j| (p.k, j)))
                    .map(|(k, j)| pos_of(self.input_var(c, l.q(k)), self.input_var(c, l.qdd(j)), &mut structure))
                    .collect(),
            );
            diag_pos.push(diag_inputs.iter().map(|&j| (j, pos_of(self.input_var(c, j), self.input_var(c, j), &mut structure))).collect());
            defect_pos.push(
                (0..l.n_states())
                    .map(|i| {
                        let (var, _) = self.defect_rhs_variable(c, i);
                        let p = pos_of(tf, var, &mut structure);
                        let e = self.defect_rhs_extra(c, i).map(|_| pos_of(tf, self.state(c + 1, i), &mut structure));
                        (p, e)
                    })
                    .collect(),
            );
        }
        self.hessian = Some(HessianPattern { blocks, structure, point_pos, qqdd, qqdd_pos, diag_pos, ways, defect_pos });
    }

    /// Lower-triangle structure of the exact Hessian (after
    /// [`GaitNlp::enable_exact_hessian`]).
    pub fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.hessian.as_ref().map(|h| h.structure.clone())
    }

    /// Values of σ∇²f + Σ λᵣ∇²gᵣ at unscaled x with unscaled multipliers
    /// `lambda` (one per constraint row), in the order of the structure.
    pub fn hessian_values(&mut self, x: &[f64], obj_factor: f64, lambda: &[f64], vals: &mut [f64]) {
        let t0 = std::time::Instant::now();
        let hp = self.hessian.take().expect("enable_exact_hessian first");
        vals.iter_mut().for_each(|v| *v = 0.0);
        let l = self.layout;
        let (nq, nm) = (l.nq, l.nm);
        let w = self.settings.weights.clone();
        let n = self.settings.mesh_intervals as f64;
        let scale = 1.0 / (self.settings.speed * n);
        let mass = self.dynamics.model.mass();
        let k_met = w.s1 * w.metabolic / (nm.max(1) as f64 * mass);
        let c_tp: Vec<f64> = (0..nq).map(|i| self.passive_torque_weight(i)).collect();
        let p_met = w.metabolic_exponent;
        let inputs = self.all_point_inputs(x);
        let dynamics = &self.dynamics;
        let rows: Vec<usize> = (0..self.n_collocation()).map(|c| self.row_point(c)).collect();
        let b_weights = self.radau.b;
        let ctx = PointContext {
            hp: &hp,
            dynamics,
            inputs: &inputs,
            rows: &rows,
            lambda,
            obj_factor,
            b_weights,
            scale,
            k_met,
            p_met,
            c_tp: &c_tp,
        };
        let per_point = if hp.ways.num_dual {
            ctx.values::<num_dual::HyperDualSVec64<K, K>, num_dual::HyperDualSVec64<K, K>>()
        } else {
            ctx.values::<Hd, Sd>()
        };
        for (c, v) in per_point.iter().enumerate() {
            let (pairs, cross) = v.split_at(hp.point_pos[c].len());
            for (&p, &h) in hp.point_pos[c].iter().zip(pairs) {
                vals[p] += h;
            }
            for (&p, &h) in hp.qqdd_pos[c].iter().zip(cross) {
                vals[p] += h;
            }
        }
        // Quadratic cost terms in the inputs (see `integrand`).
        let (sa, sf) = (super::ACTIVATION_RATE_SCALE, super::TENDON_FORCE_RATE_SCALE);
        let (nmf, naf) = (nm as f64, l.na.max(1) as f64);
        for c in 0..self.n_collocation() {
            let cf = obj_factor * self.radau.b[c % 3] * scale;
            for &(j, p) in &hp.diag_pos[c] {
                let d = if j >= l.qdd(0) && j < l.qdd(0) + nq {
                    let s = self.acceleration_scale(j - l.qdd(0));
                    2.0 * self.acceleration_weight(j - l.qdd(0)) / (s * s)
                } else if j >= l.ea(0) && j < l.ea(0) + l.na {
                    2.0 * w.actuator_excitation / naf
                } else if j >= l.da(0) && j < l.da(0) + nm {
                    2.0 * w.slack / (sa * sa * nmf)
                } else if j >= l.dft(0) && j < l.dft(0) + nm {
                    2.0 * w.slack / (sf * sf * nmf)
                } else {
                    2.0 * w.activation / nmf
                };
                vals[p] += cf * d;
            }
            // Defects Σ C x − (t_f/N)(coef·x_rate − decay·x_state).
            let d0 = self.row_defect(c);
            for (i, &(p, e)) in hp.defect_pos[c].iter().enumerate() {
                let lam = lambda[d0 + i];
                let (_, coef) = self.defect_rhs_variable(c, i);
                vals[p] -= lam * coef / n;
                if let (Some(pe), Some(decay)) = (e, self.defect_rhs_extra(c, i)) {
                    vals[pe] += lam * decay / n;
                }
            }
        }
        self.hessian = Some(hp);
        self.eval_seconds += t0.elapsed().as_secs_f64();
    }
}

/// What each collocation point's Hessian passes need.
#[derive(Clone, Copy)]
struct PointContext<'a> {
    hp: &'a HessianPattern,
    dynamics: &'a crate::point::PointDynamics,
    inputs: &'a [Vec<f64>],
    rows: &'a [usize],
    lambda: &'a [f64],
    obj_factor: f64,
    b_weights: [f64; 3],
    scale: f64,
    k_met: f64,
    p_met: i32,
    c_tp: &'a [f64],
}

impl PointContext<'_> {
    /// Per collocation point (in parallel), the values of its local pairs
    /// (in the order of the pattern's blocks) and then of its (q_k, q̈_j)
    /// entries, by hyper-dual numbers of type H (D on the skeleton's
    /// diagonal blocks when they are symmetric).
    fn values<H: HessianDual, D: HessianDual>(&self) -> Vec<Vec<f64>> {
        let PointContext { hp, dynamics, inputs, rows, lambda, obj_factor, b_weights, scale, k_met, p_met, c_tp } = *self;
        let l = dynamics.layout;
        let (nq, nm, nc) = (l.nq, l.nm, l.n_constraints());
        inputs
            .par_iter()
            .enumerate()
            .map_init(
                || {
                    (
                        (SkeletonBuffers::<Hs>::default(), SkeletonBuffers::<Ss>::default()),
                        SkeletonBuffers::<H>::default(),
                        SkeletonBuffers::<D>::default(),
                        SkeletonBuffers::<HyperDual<MAX_SKELETON_CHUNK, K>>::default(),
                        SkeletonBuffers::<SymHyperDual<MAX_SKELETON_CHUNK, { MAX_SKELETON_CHUNK * (MAX_SKELETON_CHUNK + 1) / 2 }>>::default(
                        ),
                        SkeletonBuffers::<HyperDual<MAX_SKELETON_CHUNK>>::default(),
                        Workspace::<Dual64>::new(&dynamics.model),
                        [vec![Dual64::from(0.0); l.n_outputs()], vec![Dual64::from(0.0); l.n_outputs()]],
                        vec![Dual64::from(0.0); l.n_inputs()],
                    )
                },
                |((b6, s6), b8, s8, b12_8, s12, b12, wsd, outd, xd), (c, inp)| {
                    let lam = &lambda[rows[c]..rows[c] + nc];
                    let cf = obj_factor * b_weights[c % 3] * scale;
                    let mut values = Vec::new();
                    let symmetric = hp.ways.symmetric();
                    let small = hp.ways.small();
                    let point = PointArgs { dynamics, c, inp, lam, cf, k_met, p_met, c_tp };
                    for b in &hp.blocks {
                        let v = &mut values;
                        match (&b.muscle, hp.ways.direct_muscles) {
                            (Some((m, a_local, b_local)), true) => {
                                let mb = MuscleBlock { dynamics, m: *m, inp, a: a_local, b: b_local, lam, c_met: cf * k_met, p_met };
                                match (symmetric && b.diagonal, a_local.len()) {
                                    (false, _) => push_block(b, &mb.phi::<H>(), v),
                                    (true, ..=SMALL) if small => push_block(b, &mb.phi::<Ss>(), v),
                                    (true, ..=8) => push_block(b, &mb.phi::<Sd>(), v),
                                    (true, ..=12) => push_block(b, &mb.phi::<SymHyperDual<12, 78>>(), v),
                                    (true, _) => push_block(
                                        b,
                                        &mb.phi::<SymHyperDual<MAX_MUSCLE_PASS, { MAX_MUSCLE_PASS * (MAX_MUSCLE_PASS + 1) / 2 }>>(),
                                        v,
                                    ),
                                }
                            }
                            // The skeleton's blocks on the smallest type that holds their chunks.
                            _ => match (symmetric && b.diagonal, b.a.len(), b.b.len()) {
                                (true, ..=SMALL, _) if small => push_block(b, &s6.phi(&point, b), v),
                                (false, ..=SMALL, ..=SMALL) if small => push_block(b, &b6.phi(&point, b), v),
                                (true, ..=K, _) => push_block(b, &s8.phi(&point, b), v),
                                (true, ..) => push_block(b, &s12.phi(&point, b), v),
                                (false, ..=K, ..=K) => push_block(b, &b8.phi(&point, b), v),
                                (false, ..=MAX_SKELETON_CHUNK, ..=K) => push_block(b, &b12_8.phi(&point, b), v),
                                (false, ..) => push_block(b, &b12.phi(&point, b), v),
                            },
                        }
                    }
                    // (q_k, q̈_j): ∂/∂q_k of (M(q) λ_dyn)_j = out_dyn_j(q, q̇, λ_dyn) − out_dyn_j(q, q̇, 0)
                    // (out_dyn = τ / scale, so λ_dyn applies to out_dyn as it is).
                    let skel = EvalMask { skeleton: true, muscles: vec![false; nm] };
                    for pass in &hp.qqdd {
                        for (side, o) in outd.iter_mut().enumerate() {
                            for (j, (v, &xi)) in xd.iter_mut().zip(inp).enumerate() {
                                *v = Dual64::from(xi);
                                if j >= l.qdd(0) && j < l.qdd(0) + nq {
                                    *v = Dual64::from(if side == 0 { lam[l.out_dyn(j - l.qdd(0))] } else { 0.0 });
                                }
                            }
                            xd[l.q(pass.k)].eps = 1.0;
                            match &pass.part {
                                Some(part) => dynamics.eval_skeleton_part(xd, o, wsd, part),
                                None => dynamics.eval_parts(xd, o, wsd, Some(&skel)),
                            }
                        }
                        for &j in &pass.j {
                            values.push(outd[0][l.out_dyn(j)].eps - outd[1][l.out_dyn(j)].eps);
                        }
                    }
                    values
                },
            )
            .collect()
    }
}

/// A block's entries (row ≥ column on a diagonal block) from Φ's ε₁ε₂
/// part, in the order of the pattern's local pairs.
fn push_block<H: HessianDual>(b: &Block, phi: &H, values: &mut Vec<f64>) {
    for ia in 0..b.a.len() {
        for ib in 0..b.b.len() {
            if !b.diagonal || ia >= ib {
                values.push(phi.eps12(ia, ib));
            }
        }
    }
}

/// One muscle's block of the Hessian at a collocation point, of the
/// muscle's terms of the point's Lagrangian as
/// [`crate::point::PointDynamics::eval_parts`] forms them: Φₘ =
/// λ_Hill·residual + λ·activation-rate bounds + Σⱼ λ_dyn,ⱼ·(−rⱼ F_T)/scale
/// plus c·Ėₘᵖ, by hyper-duals over its own inputs only (ε₁ on positions
/// `a`, ε₂ on `b`).
struct MuscleBlock<'a> {
    dynamics: &'a crate::point::PointDynamics,
    m: usize,
    inp: &'a [f64],
    a: &'a [usize],
    b: &'a [usize],
    lam: &'a [f64],
    c_met: f64,
    p_met: i32,
}

impl MuscleBlock<'_> {
    /// Φₘ with its ε₁ε₂ part, by hyper-dual numbers of type H.
    fn phi<H: HessianDual>(&self) -> H {
        let MuscleBlock { dynamics, m, inp, a, b, lam, c_met, p_met } = *self;
        let l = dynamics.layout;
        let span = &dynamics.surrogates.muscles[m].coordinate_indices;
        let nc = span.len();
        let mut local = [H::from(0.0); 4 + 2 * crate::point::MAX_SPANNED];
        for (k, j) in muscle_inputs(&l, m, span).into_iter().enumerate() {
            local[k] = H::from(inp[j]);
        }
        for (i, &p) in a.iter().enumerate() {
            local[p].seed1(i);
        }
        for (i, &p) in b.iter().enumerate() {
            local[p].seed2(i);
        }
        let o = dynamics.eval_muscle(m, &local[4..4 + nc], &local[4 + nc..4 + 2 * nc], [local[0], local[1], local[2], local[3]]);
        let mut phi = o.hill_residual * lam[l.out_hill(m)]
            + o.activation_rate_upper * lam[l.out_act_hi(m)]
            + o.activation_rate_lower * lam[l.out_act_lo(m)];
        for (j, &c) in span.iter().enumerate() {
            phi -= o.moment_arms[j] * o.tendon_force * (lam[l.out_dyn(c)] / dynamics.dynamics_scale);
        }
        if c_met != 0.0 {
            phi += DualNum::powi(&o.metabolic_rate, p_met) * c_met;
        }
        phi
    }
}

/// What a skeleton block's pass needs of its collocation point.
struct PointArgs<'a> {
    dynamics: &'a crate::point::PointDynamics,
    /// The collocation point.
    c: usize,
    inp: &'a [f64],
    lam: &'a [f64],
    cf: f64,
    k_met: f64,
    p_met: i32,
    c_tp: &'a [f64],
}

/// A pass's workspace, outputs, inputs, and the point the inputs are of.
type PassBuffers<H> = (Workspace<H>, Vec<H>, Vec<H>, usize);

/// One hyper-dual type's buffers for skeleton passes, made on first use
/// and holding the inputs of the point last evaluated.
struct SkeletonBuffers<H> {
    buffers: Option<PassBuffers<H>>,
}

impl<H> Default for SkeletonBuffers<H> {
    fn default() -> Self {
        SkeletonBuffers { buffers: None }
    }
}

impl<H: HessianDual> SkeletonBuffers<H> {
    /// Φ of block `b` at the point ([`skeleton_block`]).
    fn phi(&mut self, p: &PointArgs, b: &Block) -> H {
        let l = p.dynamics.layout;
        let (ws, out, xh, at) = self.buffers.get_or_insert_with(|| {
            (Workspace::<H>::new(&p.dynamics.model), vec![H::from(0.0); l.n_outputs()], vec![H::from(0.0); l.n_inputs()], usize::MAX)
        });
        if *at != p.c {
            for (v, &xi) in xh.iter_mut().zip(p.inp) {
                *v = H::from(xi);
            }
            *at = p.c;
        }
        skeleton_block(p.dynamics, b, p.inp, xh, out, ws, p.lam, p.cf, p.k_met, p.p_met, p.c_tp)
    }
}

/// Φ of a block of the point's Lagrangian by hyper-duals through the point
/// function, with the parts of `b.mask` evaluated (the skeleton's blocks;
/// with `direct_muscles` off, the muscles' too): `xh` holds the point's
/// inputs as real parts and is left so.
#[allow(clippy::too_many_arguments)]
fn skeleton_block<H: HessianDual>(
    dynamics: &crate::point::PointDynamics,
    b: &Block,
    inp: &[f64],
    xh: &mut [H],
    out: &mut [H],
    ws: &mut Workspace<H>,
    lam: &[f64],
    cf: f64,
    k_met: f64,
    p_met: i32,
    c_tp: &[f64],
) -> H {
    let l = dynamics.layout;
    let (nq, nm) = (l.nq, l.nm);
    for (i, &j) in b.a.iter().enumerate() {
        xh[j].seed1(i);
    }
    for (i, &j) in b.b.iter().enumerate() {
        xh[j].seed2(i);
    }
    match &b.skeleton {
        Some(part) => dynamics.eval_skeleton_part(xh, out, ws, part),
        None => dynamics.eval_parts(xh, out, ws, Some(&b.mask)),
    }
    // Unseed for the next pass (the real parts stay).
    for &j in b.a.iter().chain(&b.b) {
        xh[j] = H::from(inp[j]);
    }
    let mut phi = H::from(0.0);
    for (r, &lr) in lam.iter().enumerate() {
        if lr != 0.0 {
            phi += out[r] * lr;
        }
    }
    if cf != 0.0 {
        let mut cost = H::from(0.0);
        for m in 0..nm {
            if b.mask.muscles[m] {
                cost += DualNum::powi(&out[l.out_edot(m)], p_met) * k_met;
            }
        }
        if b.mask.skeleton {
            for i in 0..nq {
                let t = out[l.out_tp(i)];
                cost += t * t * c_tp[i];
            }
        }
        phi += cost * cf;
    }
    phi
}

/// The skeleton's q, q̇ inputs in chunks that follow the tree: each
/// unbranched run of joints (the pelvis; a leg from hip to toes; the lumbar
/// joint; an arm) is one chunk if it has at most `whole` inputs, else
/// chunked by K on its own from the root down, q and q̇ of a coordinate
/// side by side, so that chunks far apart in the tree share few terms or
/// none ([`crate::point::PointDynamics::skeleton_part`]).
fn skeleton_chunks(model: &Model, l: &PointLayout, whole: usize) -> Vec<Vec<usize>> {
    let nj = model.joints.len();
    let n_children = |b: usize| model.joints.iter().filter(|j| j.parent == b).count();
    // Joints are in tree order (parents first), as the kinematics need.
    let mut run = vec![0; nj];
    for (ji, joint) in model.joints.iter().enumerate() {
        run[ji] = match model.bodies[joint.parent].joint {
            Some(pj) if n_children(joint.parent) == 1 => run[pj],
            _ => ji,
        };
    }
    let mut out = Vec::new();
    for head in (0..nj).filter(|&j| run[j] == j) {
        let inputs: Vec<usize> =
            (0..nj).filter(|&j| run[j] == head).flat_map(|j| model.joints[j].coordinates.iter().flat_map(|&c| [l.q(c), l.qd(c)])).collect();
        if inputs.len() <= whole {
            out.push(inputs);
        } else {
            out.extend(chunks(&inputs));
        }
    }
    debug_assert_eq!(out.iter().map(Vec::len).sum::<usize>(), 2 * l.nq, "every q and q̇ in one chunk");
    out
}

/// A muscle's own point inputs, in the order of its Hessian blocks:
/// [a, F̃ᵀ, ȧ, dF̃ᵀ/dt, q spanned, q̇ spanned].
fn muscle_inputs(l: &crate::point::PointLayout, m: usize, span: &[usize]) -> Vec<usize> {
    [l.a(m), l.ft(m), l.da(m), l.dft(m)].into_iter().chain(span.iter().map(|&c| l.q(c))).chain(span.iter().map(|&c| l.qd(c))).collect()
}
