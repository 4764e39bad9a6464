//! Protocols from one settled state on all cores (issue #20): the axes of the stiffness
//! measurement and the stability releases each run on a fork of the execution
//! ([`Execution`]'s `Clone`), in parallel, and their observations are replayed in order on the
//! timeline, so a recording shows them one after the other.
//!
//! The result does not depend on the number of threads: every fork starts from the same
//! state, runs the same steps, and its results and observations are collected in the order of
//! the jobs (`harness::tests::forked_protocols_do_not_depend_on_the_threads`).

use super::RunError;
use super::insertion::InsertionSample;
use super::run::{Continued, Execution, Observer, StepSample};
use crate::screw::Wrench;
use crate::sim::SimContact;
use nalgebra::{Isometry3, Point3};
use rayon::prelude::*;

/// A [`StepSample`] that owns its slices.
#[derive(Debug, Clone)]
struct Step {
    step: u64,
    time: f64,
    X_WO: Isometry3<f64>,
    link_poses: Vec<Isometry3<f64>>,
    joints: Vec<f64>,
    torques: Vec<f64>,
    tensions: Vec<f64>,
    contacts: Vec<SimContact>,
    wrench_O: Wrench,
    reference_O: Point3<f64>,
}

/// One call an [`Observer`] received.
#[derive(Debug, Clone)]
enum Event {
    Phase(String, u64, f64),
    Step(Box<Step>),
    Fixture(String, u64, f64, Option<Isometry3<f64>>),
    Insertion(String, (u64, f64), InsertionSample, bool),
}

/// An observer that keeps what it is told, to tell it later ([`Recorded::replay`]).
#[derive(Debug, Clone)]
pub struct Recorded {
    events: Vec<Event>,
    /// Whether the step samples are kept (what it is told later wants them).
    steps: bool,
}

impl Recorded {
    /// An empty record, keeping the step samples if `steps`.
    pub fn new(steps: bool) -> Self {
        Self {
            events: Vec::new(),
            steps,
        }
    }

    /// Tells `obs` everything recorded, in order, `shift` (steps, seconds) later.
    pub fn replay(&self, obs: &mut dyn Observer, shift: (u64, f64)) {
        self.replay_until(obs, shift, u64::MAX);
    }

    /// [`Recorded::replay`] of what happened up to step `last` (before the shift): the steps
    /// up to it and what was announced after them. Returns the last phase replayed.
    fn replay_until(&self, obs: &mut dyn Observer, shift: (u64, f64), last: u64) -> Option<&str> {
        let at = |step: u64, time: f64| (step + shift.0, time + shift.1);
        let mut phase = None;
        for e in &self.events {
            match e {
                Event::Phase(name, step, time) if *step <= last => {
                    let (step, time) = at(*step, *time);
                    obs.phase(name, step, time);
                    phase = Some(name.as_str());
                }
                Event::Step(s) if s.step <= last => {
                    let (step, time) = at(s.step, s.time);
                    obs.step(&StepSample {
                        step,
                        time,
                        X_WO: s.X_WO,
                        link_poses: &s.link_poses,
                        joints: &s.joints,
                        torques: &s.torques,
                        tensions: &s.tensions,
                        contacts: &s.contacts,
                        wrench_O: s.wrench_O,
                        reference_O: s.reference_O,
                    });
                }
                Event::Fixture(name, step, time, X_WF) if *step <= last => {
                    let (step, time) = at(*step, *time);
                    obs.fixture(name, step, time, X_WF.as_ref());
                }
                Event::Insertion(trial, t, sample, is_last) if t.0 <= last => {
                    obs.insertion(trial, at(t.0, t.1), sample, *is_last);
                }
                _ => {}
            }
        }
        phase
    }
}

impl Observer for Recorded {
    fn phase(&mut self, name: &str, step: u64, time: f64) {
        self.events.push(Event::Phase(name.to_owned(), step, time));
    }

    fn step(&mut self, s: &StepSample<'_>) {
        if !self.steps {
            return;
        }
        self.events.push(Event::Step(Box::new(Step {
            step: s.step,
            time: s.time,
            X_WO: s.X_WO,
            link_poses: s.link_poses.to_vec(),
            joints: s.joints.to_vec(),
            torques: s.torques.to_vec(),
            tensions: s.tensions.to_vec(),
            contacts: s.contacts.to_vec(),
            wrench_O: s.wrench_O,
            reference_O: s.reference_O,
        })));
    }

    #[allow(non_snake_case)]
    fn fixture(&mut self, name: &str, step: u64, time: f64, X_WF: Option<&Isometry3<f64>>) {
        self.events
            .push(Event::Fixture(name.to_owned(), step, time, X_WF.copied()));
    }

    fn insertion(&mut self, trial: &str, at: (u64, f64), s: &InsertionSample, last: bool) {
        self.events
            .push(Event::Insertion(trial.to_owned(), at, *s, last));
    }

    fn wants_steps(&self) -> bool {
        self.steps
    }
}

/// What one fork did.
struct Forked<'h, R> {
    ex: Execution<'h>,
    out: Result<R, RunError>,
    seen: Recorded,
}

impl<'h> Execution<'h> {
    /// Runs `job` once per item, each on a fork of this execution, on all cores (rayon's
    /// pool), and returns their results in the items' order, as if they had run one after the
    /// other on one timeline: each fork's observations reach `obs` after the previous fork's,
    /// and this execution becomes the last fork (what follows continues from its end).
    ///
    /// Failures come as they would on that timeline:
    /// - the first failing job (in the items' order) ends it: the observations up to its
    ///   failure are replayed, this execution becomes that fork, and its error is returned;
    /// - the watchdog charges each fork's steps after those of the forks before it: where the
    ///   run's budget runs out within a fork, the observations stop at the step that spent it,
    ///   and the run fails there, naming the phase it was in.
    pub(super) fn fork_each<T, R, F>(
        &mut self,
        items: &[T],
        obs: &mut Continued<'_>,
        job: F,
    ) -> Result<Vec<R>, RunError>
    where
        T: Sync,
        R: Send,
        F: Fn(&mut Execution<'h>, &T, &mut dyn Observer) -> Result<R, RunError> + Sync,
    {
        let start = (self.sim.steps(), self.sim.time());
        let remaining = self.step_limit().saturating_sub(start.0);
        let origin: &Execution<'h> = self;
        let keep_steps = obs.wants_steps();
        let forks: Vec<Forked<'h, R>> = items
            .par_iter()
            .map(|item| {
                let mut ex = origin.clone();
                let mut seen = Recorded::new(keep_steps);
                let out = job(&mut ex, item, &mut seen);
                Forked { ex, out, seen }
            })
            .collect();
        let count = forks.len();
        let mut results = Vec::with_capacity(count);
        // Steps and seconds of the forks before the current one.
        let mut shift = (0u64, 0.0f64);
        for (k, f) in forks.into_iter().enumerate() {
            let took = (f.ex.sim.steps() - start.0, f.ex.sim.time() - start.1);
            if shift.0 + took.0 > remaining {
                let cut = start.0 + (remaining - shift.0);
                let phase = f.seen.replay_until(obs, shift, cut).map(str::to_owned);
                *self = f.ex;
                obs.skip(shift);
                return Err(self.watchdog_at(cut, phase));
            }
            f.seen.replay(obs, shift);
            match f.out {
                Ok(r) if k + 1 < count => {
                    results.push(r);
                    shift = (shift.0 + took.0, shift.1 + took.1);
                }
                out => {
                    *self = f.ex;
                    obs.skip(shift);
                    self.charge(shift.0);
                    results.push(out?);
                    return Ok(results);
                }
            }
        }
        Ok(results)
    }
}
