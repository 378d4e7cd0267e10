//! The stall watchdog of a solve run by a child process: one IPOPT
//! iteration that never returns (MUMPS's factorization running for hours)
//! is out of reach of IPOPT's `max_cpu_time` and of
//! [`crate::mesh_solve`]'s time limit, which act between iterations; so the
//! child reports each iteration on its standard error as a line beginning
//! with [`ITERATION_PREFIX`], and the parent
//! ([`crate::executor::ChildProcess`]) kills it when the [`StallRule`] says
//! it stalled.

use crate::solve_settings::StallRule;

/// The status of a solve killed as stalled begins so.
pub const STALLED: &str = "Stalled:";

/// A child's line reporting that an IPOPT iteration ended
/// (`predgait-iteration K`) or that its solve ended (`predgait-iteration
/// end`); consumed by the parent, never shown.
pub const ITERATION_PREFIX: &str = "predgait-iteration ";

/// What a child reports of its solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Report {
    /// IPOPT's iteration K ended.
    Iteration(i32),
    /// The solve ended (its results are being written).
    End,
}

impl Report {
    /// The line a child writes.
    pub fn line(self) -> String {
        match self {
            Report::Iteration(k) => format!("{ITERATION_PREFIX}{k}"),
            Report::End => format!("{ITERATION_PREFIX}end"),
        }
    }

    /// A line written by [`Report::line`]; None for any other line (which
    /// is the child's output to pass on).
    pub fn parse(line: &str) -> Option<Report> {
        let rest = line.strip_prefix(ITERATION_PREFIX)?.trim();
        if rest == "end" {
            return Some(Report::End);
        }
        rest.parse().ok().map(Report::Iteration)
    }
}

/// The iterations a child reported, as seconds since it started.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IterationTimes {
    /// The last iteration that ended and when.
    last: Option<(i32, f64)>,
    /// The longest iteration (the time from the end of the one before to
    /// its end) and its number; the set-up before the first is not one.
    longest: Option<(i32, f64)>,
    /// The solve ended: nothing more to watch.
    ended: bool,
}

impl IterationTimes {
    /// Take in a report that arrived at `at` seconds.
    pub fn report(&mut self, report: Report, at: f64) {
        match report {
            Report::Iteration(k) => {
                if let Some((_, before)) = self.last {
                    let took = at - before;
                    if self.longest.is_none_or(|(_, l)| took > l) {
                        self.longest = Some((k, took));
                    }
                }
                self.last = Some((k, at));
            }
            Report::End => self.ended = true,
        }
    }

    /// The last iteration reported.
    pub fn last_iteration(&self) -> Option<i32> {
        self.last.map(|(k, _)| k)
    }
}

impl StallRule {
    /// At `now` seconds since the child started: None while its solve is
    /// going on (or has ended), the status of a stalled solve otherwise
    /// (beginning with [`STALLED`], naming the iteration, how long it ran,
    /// the longest iteration before it and the settings behind the rule).
    pub fn check(&self, times: &IterationTimes, now: f64) -> Option<String> {
        if times.ended {
            return None;
        }
        let Some((k, at)) = times.last else {
            return (now > self.startup_seconds).then(|| {
                format!(
                    "{STALLED} no IPOPT iteration within {now:.0} s of the start; killed (ipopt.stall_startup_seconds = {} s)",
                    self.startup_seconds
                )
            });
        };
        let running = now - at;
        let allowed = match times.longest {
            Some((_, longest)) => self.min_seconds.max(self.factor * longest),
            None => self.min_seconds,
        };
        if running <= allowed {
            return None;
        }
        let before = match times.longest {
            Some((j, longest)) => format!("the longest before: {longest:.1} s, iteration {j}"),
            None => "the first iteration".to_string(),
        };
        Some(format!(
            "{STALLED} iteration {} still running after {running:.1} s ({before}); killed past max(ipopt.stall_min_seconds = {} s, \
             ipopt.stall_factor = {} × the longest iteration)",
            k + 1,
            self.min_seconds,
            self.factor
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::{IterationTimes, Report, STALLED};
    use crate::solve_settings::StallRule;

    const RULE: StallRule = StallRule { factor: 10.0, min_seconds: 5.0, startup_seconds: 60.0 };

    fn times(ends: &[(i32, f64)]) -> IterationTimes {
        let mut t = IterationTimes::default();
        for &(k, at) in ends {
            t.report(Report::Iteration(k), at);
        }
        t
    }

    #[test]
    fn report_lines_read_back_and_other_lines_are_output() {
        for r in [Report::Iteration(0), Report::Iteration(417), Report::End] {
            assert_eq!(Report::parse(&r.line()), Some(r));
        }
        assert_eq!(Report::parse("  100  1.0e3  ..."), None);
        assert_eq!(Report::parse("predgait-iteration x"), None);
    }

    #[test]
    fn before_the_first_iteration_the_startup_allowance_holds() {
        let t = IterationTimes::default();
        assert_eq!(RULE.check(&t, 59.0), None);
        let why = RULE.check(&t, 61.0).unwrap();
        assert!(why.starts_with(STALLED) && why.contains("ipopt.stall_startup_seconds = 60 s"), "{why}");
    }

    #[test]
    fn an_iteration_stalls_past_the_factor_times_the_longest_or_the_minimum() {
        // Setup until 30 s (not an iteration), then iterations of 0.1 s and one of 2 s.
        let t = times(&[(0, 30.0), (1, 30.1), (2, 30.2), (3, 32.2), (4, 32.3)]);
        // 10 × 2 s = 20 s allowed after iteration 4 ended at 32.3 s.
        assert_eq!(RULE.check(&t, 52.0), None);
        let why = RULE.check(&t, 52.5).unwrap();
        assert!(why.starts_with(STALLED), "{why}");
        assert!(why.contains("iteration 5 still running after 20.2 s"), "{why}");
        assert!(why.contains("the longest before: 2.0 s, iteration 3"), "{why}");
        assert!(why.contains("ipopt.stall_min_seconds = 5 s") && why.contains("ipopt.stall_factor = 10"), "{why}");
        // Short iterations only: the minimum holds (10 × 0.1 s < 5 s).
        let t = times(&[(0, 1.0), (1, 1.1), (2, 1.2)]);
        assert_eq!(RULE.check(&t, 6.1), None);
        assert!(RULE.check(&t, 6.3).is_some());
        // Only the set-up's report: the first iteration has the minimum.
        let t = times(&[(0, 40.0)]);
        assert_eq!(RULE.check(&t, 44.0), None);
        assert!(RULE.check(&t, 45.7).unwrap().contains("iteration 1 still running after 5.7 s (the first iteration)"));
    }

    #[test]
    fn a_solve_that_ended_is_not_stalled() {
        let mut t = times(&[(0, 1.0), (1, 1.1)]);
        t.report(Report::End, 1.2);
        assert_eq!(RULE.check(&t, 1000.0), None);
    }
}
