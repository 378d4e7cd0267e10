//! Where a simulation reports what it does: IPOPT's iterations, the stages
//! of a mesh continuation, the lines of the processes it runs.

pub trait Progress: Sync {
    /// A progress line (a terminal's standard error).
    fn note(&self, line: &str);
    /// A result line, e.g. a child process's outcome (standard output).
    fn output(&self, line: &str);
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
