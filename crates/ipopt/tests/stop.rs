//! Stopping from the iteration callback and the per-solve interrupt flag.
mod common;

use common::*;
use predgait_ipopt::{solve, IpoptError, Nlp, SolveStatus, SolverOptions};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// HS071 that records every x passed to `objective` / `constraints`.
struct Recording {
    inner: Hs071,
    evaluated: Vec<Vec<f64>>,
}

impl Nlp for Recording {
    fn n(&self) -> usize {
        self.inner.n()
    }
    fn m(&self) -> usize {
        self.inner.m()
    }
    fn bounds(&self, a: &mut [f64], b: &mut [f64], c: &mut [f64], d: &mut [f64]) {
        self.inner.bounds(a, b, c, d)
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x)
    }
    fn objective(&mut self, x: &[f64]) -> Option<f64> {
        self.evaluated.push(x.to_vec());
        self.inner.objective(x)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> bool {
        self.inner.gradient(x, g)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> bool {
        self.evaluated.push(x.to_vec());
        self.inner.constraints(x, g)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> bool {
        self.inner.jacobian_values(x, v)
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.inner.hessian_structure()
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) -> bool {
        self.inner.hessian_values(x, s, l, v)
    }
}

#[test]
fn callback_false_stops_at_requested_iteration() {
    for exact_hessian in [true, false] {
        let mut p = Recording { inner: Hs071::new(exact_hessian), evaluated: Vec::new() };
        let mut last = -1;
        let r = solve(&mut p, &SolverOptions::default(), |it| {
            last = it.iter;
            it.iter < 3
        })
        .unwrap();
        assert_eq!(r.status, SolveStatus::UserRequestedStop);
        assert_eq!(r.status.to_string(), "Stopping optimization at current point as requested by user");
        assert_eq!((r.iterations, last), (3, 3));
        let mut q = Hs071::new(false);
        assert_eq!(Some(r.objective), q.objective(&r.x), "objective reported at the returned x");
        let best = r.best_x.as_ref().expect("best_x present");
        let last_it = r.last_iterate.as_ref().expect("last_iterate present");
        // IPOPT hands back the current iterate on a user stop; it is the tracked one.
        assert_close(last_it, &r.x, 1e-12);
        // …and it was actually evaluated by the problem (it is an accepted trial point).
        assert!(p.evaluated.iter().any(|e| e.iter().zip(last_it).all(|(a, b)| (a - b).abs() < 1e-7)));
        assert!(best.iter().all(|v| (1.0..=5.0).contains(v)), "{best:?}");
        assert!(r.best_iter.unwrap() <= 3);
    }
}

#[test]
fn per_solve_interrupt_flag_stops() {
    let flag = Arc::new(AtomicBool::new(false));
    let opts = SolverOptions { interrupt: Some(flag.clone()), ..Default::default() };
    let r = solve(&mut Hs071::new(true), &opts, |it| {
        if it.iter == 2 {
            flag.store(true, Ordering::SeqCst); // as a Ctrl-C handler would
        }
        true
    })
    .unwrap();
    assert_eq!(r.status, SolveStatus::UserRequestedStop);
    assert_eq!(r.iterations, 2);
    assert!(r.best_x.is_some());
}

#[test]
fn panicking_callbacks_become_errors() {
    // Panic in the iteration callback.
    let e = solve(&mut Hs071::new(true), &SolverOptions::default(), |it| {
        assert!(it.iter < 2, "boom at {}", it.iter);
        true
    })
    .unwrap_err();
    assert!(matches!(&e, IpoptError::CallbackPanic(m) if m.contains("boom at 2")), "{e}");

    // Panic in an evaluation callback.
    struct Exploding(Hs071, usize);
    impl Nlp for Exploding {
        fn n(&self) -> usize {
            4
        }
        fn m(&self) -> usize {
            2
        }
        fn bounds(&self, a: &mut [f64], b: &mut [f64], c: &mut [f64], d: &mut [f64]) {
            self.0.bounds(a, b, c, d)
        }
        fn initial_point(&self, x: &mut [f64]) {
            self.0.initial_point(x)
        }
        fn objective(&mut self, x: &[f64]) -> Option<f64> {
            self.1 += 1;
            if self.1 == 4 {
                panic!("objective exploded");
            }
            self.0.objective(x)
        }
        fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> bool {
            self.0.gradient(x, g)
        }
        fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> bool {
            self.0.constraints(x, g)
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            self.0.jacobian_structure()
        }
        fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> bool {
            self.0.jacobian_values(x, v)
        }
    }
    let mut p = Exploding(Hs071::new(false), 0);
    let e = solve(&mut p, &SolverOptions::default(), |_| true).unwrap_err();
    assert_eq!(e, IpoptError::CallbackPanic("objective exploded".into()));
    assert_eq!(p.1, 4, "no evaluation after the panic");

    // The solver is usable afterwards.
    let r = solve(&mut Hs071::new(true), &SolverOptions::default(), |_| true).unwrap();
    assert!(r.status.is_success());
}

/// The process's OpenBLAS (Debian's IPOPT reaches it through libblas) is
/// found and set to one thread.
#[test]
fn openblas_is_found() {
    assert!(predgait_ipopt::single_threaded_blas(), "openblas_set_num_threads not found in the process");
}
