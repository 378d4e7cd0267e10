//! Where a simulation reports what it does: IPOPT's iterations, the stages
//! of a mesh continuation, the lines of the processes it runs.

use crate::stall::Report;

pub trait Progress: Sync {
    /// A progress line (a terminal's standard error).
    fn note(&self, line: &str);
    /// A result line, e.g. a child process's outcome (standard output).
    fn output(&self, line: &str);
    /// What a solve reports to a supervising parent process: each IPOPT
    /// iteration's end and the solve's ([`crate::stall`]); nothing by default.
    fn solve_report(&self, _report: Report) {}
}

/// Progress on the terminal: notes to standard error, results to standard output.
pub struct Console;

impl Progress for Console {
    fn note(&self, line: &str) {
        eprintln!("{line}");
    }
    fn output(&self, line: &str) {
        println!("{line}");
    }
}

/// No progress at all.
pub struct Silent;

impl Progress for Silent {
    fn note(&self, _: &str) {}
    fn output(&self, _: &str) {}
}

/// Progress on the terminal of a solve supervised by its parent process
/// ([`crate::executor::ChildProcess`]): as [`Console`], and each
/// [`Report`] as a line on standard error, written whether or not the run is
/// quiet.
pub struct Supervised;

impl Progress for Supervised {
    fn note(&self, line: &str) {
        Console.note(line);
    }
    fn output(&self, line: &str) {
        Console.output(line);
    }
    fn solve_report(&self, report: Report) {
        eprintln!("{}", report.line());
    }
}
