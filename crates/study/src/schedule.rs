//! The order in which a local run starts its solves, and which solve a free worker takes next.
//!
//! The rule, deterministic:
//! 1. the GEN solves of every participant from guesses of their own first (the other models'
//!    gen-solution guesses continue from the best of them, their quasi-random guesses from GEN's
//!    half cycle), then the other models' independent solves (guesses from motion files), then
//!    those that start from GEN's, then GEN's solves continued from the other models' solutions;
//! 2. within each of these, the longest expected first: quasi-random guesses (which take the most
//!    iterations), then guesses from motion files (the measured IK, a named file);
//! 3. otherwise the plan's order (participant, model, guess).
//!
//! A free worker takes the first solve in that order that can start: a solve that starts from GEN's
//! (gen-solution, and another model's quasi-random guess, which starts from GEN's half cycle;
//! [`crate::store::continues_from_gen`]) can start once none of its participant's GEN solves from
//! guesses of their own is waiting or running in this run, so no worker waits for GEN while an
//! independent solve is left; GEN's solve from a model's solution
//! ([`crate::store::continues_from_variant`]) once none of that model's solves is. A worker waits
//! only when every remaining solve is one whose solves to start from are still running.

use crate::store::{continues_from_gen, continues_from_variant, SolveSpec};
use crate::study_config::GuessSpec;

/// The sort key of a solve under the module's rule (lower starts first).
fn rank(guesses: &[GuessSpec], s: &SolveSpec) -> (u8, u8) {
    let tier = if continues_from_variant(guesses, s).is_some() {
        3
    } else if continues_from_gen(guesses, s) {
        2
    } else if s.model == "GEN" {
        0
    } else {
        1
    };
    let length = match &guesses[s.guess] {
        GuessSpec::QuasiRandom => 0,
        GuessSpec::Measured | GuessSpec::File(_) => 1,
        GuessSpec::GenSolution | GuessSpec::VariantSolution(_) => 2,
    };
    (tier, length)
}

/// `specs` (in the plan's order) in the order the module's rule starts them.
pub fn order(guesses: &[GuessSpec], mut specs: Vec<SolveSpec>) -> Vec<SolveSpec> {
    // A stable sort keeps the plan's order among equal ranks.
    specs.sort_by_key(|s| rank(guesses, s));
    specs
}

/// What a free worker does next.
#[derive(Debug, Clone, PartialEq)]
pub enum Next {
    /// Start this solve.
    Start(SolveSpec),
    /// Every solve left waits for a running GEN solve: ask again later.
    Wait,
    /// Nothing left.
    Done,
}

/// The solves of a run not yet started, and those running.
#[derive(Debug, Clone, Default)]
pub struct Queue {
    guesses: Vec<GuessSpec>,
    waiting: Vec<SolveSpec>,
    running: Vec<SolveSpec>,
}

impl Queue {
    /// A queue of `specs` in [`order`].
    pub fn new(guesses: &[GuessSpec], specs: Vec<SolveSpec>) -> Queue {
        Queue { guesses: guesses.to_vec(), waiting: order(guesses, specs), running: Vec::new() }
    }

    /// Whether a GEN solve of `participant` from a guess of its own (which the other models
    /// continue from) is waiting or running.
    fn gen_pending(&self, participant: &str) -> bool {
        self.waiting
            .iter()
            .chain(&self.running)
            .any(|s| s.participant == participant && s.model == "GEN" && !self.guesses[s.guess].continues())
    }

    /// Whether a solve of `participant`'s model `model` is waiting or running.
    fn model_pending(&self, participant: &str, model: &str) -> bool {
        self.waiting.iter().chain(&self.running).any(|s| s.participant == participant && s.model == model)
    }

    /// Whether every solve `s` starts from is finished (or failed).
    fn can_start(&self, s: &SolveSpec) -> bool {
        if let Some(m) = continues_from_variant(&self.guesses, s) {
            return !self.model_pending(&s.participant, m);
        }
        !continues_from_gen(&self.guesses, s) || !self.gen_pending(&s.participant)
    }

    /// The next solve to start (it counts as running until [`Queue::finished`]).
    pub fn take_next(&mut self) -> Next {
        let ready = self.waiting.iter().position(|s| self.can_start(s));
        match ready {
            Some(i) => {
                let s = self.waiting.remove(i);
                self.running.push(s.clone());
                Next::Start(s)
            }
            None if self.waiting.is_empty() => Next::Done,
            None => Next::Wait,
        }
    }

    /// A started solve ended (finished, failed or skipped).
    pub fn finished(&mut self, s: &SolveSpec) {
        self.running.retain(|r| r != s);
    }

    /// Drop every solve not yet started (a run stopping at an error).
    pub fn clear(&mut self) {
        self.waiting.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(p: &str, m: &str, g: usize) -> SolveSpec {
        SolveSpec { participant: p.into(), model: m.into(), guess: g }
    }

    /// guesses: 0 measured, 1 quasi-random, 2 gen-solution (the plan's order is by guess index).
    fn guesses() -> Vec<GuessSpec> {
        vec![GuessSpec::Measured, GuessSpec::QuasiRandom, GuessSpec::GenSolution]
    }

    fn plan(participants: &[&str], models: &[&str]) -> Vec<SolveSpec> {
        let mut v = Vec::new();
        for p in participants {
            for m in models {
                for g in 0..3 {
                    if !(*m == "GEN" && g == 2) {
                        v.push(spec(p, m, g));
                    }
                }
            }
        }
        v
    }

    #[test]
    fn gen_first_then_independent_then_those_from_gens_longest_first() {
        let o = order(&guesses(), plan(&["P1", "P2"], &["GEN", "W"]));
        let ids: Vec<String> = o.iter().map(SolveSpec::id).collect();
        assert_eq!(
            ids,
            [
                "P1__GEN__g1",
                "P2__GEN__g1",
                "P1__GEN__g0",
                "P2__GEN__g0",
                "P1__W__g0",
                "P2__W__g0",
                "P1__W__g1",
                "P2__W__g1",
                "P1__W__g2",
                "P2__W__g2"
            ]
        );
    }

    #[test]
    fn two_workers_stay_busy_while_gen_runs() {
        let mut q = Queue::new(&guesses(), plan(&["P1"], &["GEN", "W", "C"]));
        // both workers on GEN's two solves, quasi-random first
        assert_eq!(q.take_next(), Next::Start(spec("P1", "GEN", 1)));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "GEN", 0)));
        // the measured GEN solve ends first: the free worker takes an independent solve, not one
        // that starts from GEN's (GEN's quasi-random solve still runs)
        q.finished(&spec("P1", "GEN", 0));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "W", 0)));
        q.finished(&spec("P1", "W", 0));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "C", 0)));
        q.finished(&spec("P1", "C", 0));
        // only solves from GEN's left (quasi-random from its half cycle, gen-solution), GEN
        // still running: wait
        assert_eq!(q.take_next(), Next::Wait);
        q.finished(&spec("P1", "GEN", 1));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "W", 1)));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "C", 1)));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "W", 2)));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "C", 2)));
        assert_eq!(q.take_next(), Next::Done);
    }

    #[test]
    fn a_gen_solution_solve_waits_only_for_its_own_participants_gen() {
        // P2's GEN solves are finished before the run (not in the queue): its W continues at once
        let specs = vec![spec("P1", "GEN", 1), spec("P1", "W", 2), spec("P2", "W", 2)];
        let mut q = Queue::new(&guesses(), specs);
        assert_eq!(q.take_next(), Next::Start(spec("P1", "GEN", 1)));
        assert_eq!(q.take_next(), Next::Start(spec("P2", "W", 2)));
        assert_eq!(q.take_next(), Next::Wait);
        q.finished(&spec("P1", "GEN", 1));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "W", 2)));
    }

    #[test]
    fn gen_from_a_variants_solution_comes_last_and_waits_for_that_variant_only() {
        // guesses 3 and 4: GEN from W's and from C's best
        let mut g = guesses();
        g.extend([GuessSpec::VariantSolution("W".into()), GuessSpec::VariantSolution("C".into())]);
        let mut specs = plan(&["P1"], &["GEN", "W", "C"]);
        specs.extend([spec("P1", "GEN", 3), spec("P1", "GEN", 4)]);
        let ids: Vec<String> = order(&g, specs.clone()).iter().map(SolveSpec::id).collect();
        assert_eq!(&ids[ids.len() - 2..], ["P1__GEN__g3", "P1__GEN__g4"]);
        let mut q = Queue::new(&g, specs);
        let mut started = Vec::new();
        while let Next::Start(s) = q.take_next() {
            started.push(s);
        }
        // with GEN's own solves running nothing that continues from anything starts
        assert_eq!(started.iter().map(SolveSpec::id).collect::<Vec<_>>(), ["P1__GEN__g1", "P1__GEN__g0", "P1__W__g0", "P1__C__g0"]);
        for s in &started {
            q.finished(s);
        }
        // W's and C's solves from GEN's start; GEN from W's waits for every W solve, GEN from C's
        // for every C solve
        for id in ["P1__W__g1", "P1__C__g1", "P1__W__g2", "P1__C__g2"] {
            match q.take_next() {
                Next::Start(s) => assert_eq!(s.id(), id),
                other => panic!("expected {id}, got {other:?}"),
            }
        }
        assert_eq!(q.take_next(), Next::Wait);
        q.finished(&spec("P1", "C", 1));
        q.finished(&spec("P1", "C", 2));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "GEN", 4)));
        q.finished(&spec("P1", "W", 1));
        assert_eq!(q.take_next(), Next::Wait);
        q.finished(&spec("P1", "W", 2));
        assert_eq!(q.take_next(), Next::Start(spec("P1", "GEN", 3)));
        assert_eq!(q.take_next(), Next::Done);
    }
}
