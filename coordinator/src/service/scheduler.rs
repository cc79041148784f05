//! Which job goes to which worker, and what happens when an attempt fails.
//!
//! Pure bookkeeping, without IPC, so the rules can be tested alone:
//! - jobs are handed out from a queue, the longest first
//!   ([`hapf_proto::resources::longest_first`], ties in id order), so that a
//!   sweep does not end with one worker busy on a long job that started
//!   last while the others idle; a job is in flight on at most one worker
//!   at a time. The order changes no row, only when each is written;
//! - a failed attempt (the worker died, timed out, or returned an unusable
//!   result) puts the job back at the front of the queue, until it has
//!   failed more than `retries` times; then it is given up and becomes one
//!   `timeout` row (if the last attempt timed out) or `failed` row per
//!   (method, start), with the reason;
//! - a worker whose allocation failed under its RLIMIT_AS (it exits with
//!   [`hapf_proto::resources::OUT_OF_MEMORY_EXIT`]) is not retried, since the same job would fail the same
//!   way: its rows are `failed` with "out of memory: job estimate X, limit
//!   Y" ([`hapf_proto::resources::estimate`] and `[service].max_job_memory`);
//! - a result is accepted once per job: a second result for a finished job
//!   (say from a worker presumed dead) is a duplicate and is dropped.

use hapf_proto::job::{Job, JobResult, Status};
use hapf_proto::resources::{estimate, fmt_bytes, longest_first};
use std::collections::{HashMap, VecDeque};

/// Why an attempt at a job failed.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// The worker process died (exit status or iceoryx2's dead-node state).
    Died(String),
    /// An allocation of the worker failed under its address-space cap.
    OutOfMemory,
    /// The job ran past its time limit [s] and its worker was killed.
    TimedOut(f64),
    /// The busy worker sent no heartbeat for this long [s] (stopped or
    /// hung) and was killed.
    Silent(f64),
    /// The worker's result could not be used.
    BadResult(String),
}

impl Failure {
    /// What happened to the worker, for the log.
    pub fn what(&self) -> String {
        match self {
            Failure::Died(how) => format!("died ({how})"),
            Failure::OutOfMemory => "ran out of memory (an allocation failed under its address-space cap)".into(),
            Failure::TimedOut(t) => format!("was killed after the {t} s job time limit"),
            Failure::Silent(t) => format!("was killed after {t} s without a heartbeat (stopped or hung)"),
            Failure::BadResult(w) => w.clone(),
        }
    }

    fn describe(&self) -> String {
        match self {
            Failure::Died(how) => format!("worker died ({how})"),
            Failure::OutOfMemory => "worker out of memory".into(),
            Failure::TimedOut(limit) => format!("exceeded the {limit} s job time limit"),
            Failure::Silent(t) => format!("worker sent no heartbeat for {t} s and was killed"),
            Failure::BadResult(why) => format!("unusable result ({why})"),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Queued,
    InFlight(u32),
    Done,
}

/// What became of a result.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Accepted {
    /// The first result for this job: journal it.
    New,
    /// The job was already finished: drop it.
    Duplicate,
}

/// The queue and the attempt counts of one sweep's jobs.
pub struct Scheduler {
    jobs: Vec<Job>,
    by_id: HashMap<String, usize>,
    state: Vec<State>,
    failures: Vec<u32>,
    queue: VecDeque<usize>,
    retries: u32,
    /// `[service].max_job_memory`, for the reason of an out-of-memory row.
    max_job_memory: Option<u64>,
    done: usize,
    /// Attempts put back in the queue after a failure.
    pub requeues: u64,
}

impl Scheduler {
    /// A scheduler for `jobs` (sorted by id), each allowed `retries` failed
    /// attempts before it is given up; the queue holds the longest first.
    pub fn new(jobs: Vec<Job>, retries: u32) -> Scheduler {
        let by_id = jobs.iter().enumerate().map(|(i, j)| (j.id.clone(), i)).collect();
        let n = jobs.len();
        let queue = longest_first(&jobs);
        Scheduler { jobs, by_id, state: vec![State::Queued; n], failures: vec![0; n], queue: queue.into(), retries, max_job_memory: None, done: 0, requeues: 0 }
    }

    /// The memory limit the workers hold to, named in out-of-memory rows.
    pub fn with_memory_limit(mut self, bytes: u64) -> Scheduler {
        self.max_job_memory = Some(bytes);
        self
    }

    /// Jobs not finished (queued or in flight).
    pub fn remaining(&self) -> usize {
        self.jobs.len() - self.done
    }

    pub fn is_finished(&self) -> bool {
        self.done == self.jobs.len()
    }

    /// Hands the next queued job to `worker`.
    pub fn next_for(&mut self, worker: u32) -> Option<(usize, &Job)> {
        let i = self.queue.pop_front()?;
        self.state[i] = State::InFlight(worker);
        Some((i, &self.jobs[i]))
    }

    pub fn job(&self, i: usize) -> &Job {
        &self.jobs[i]
    }

    /// Checks a result against its job: known id, one row per (method,
    /// start), every row naming the job. Returns the job's index.
    pub fn check(&self, res: &JobResult) -> Result<usize, String> {
        let i = *self.by_id.get(&res.job).ok_or_else(|| format!("result for unknown job `{}`", res.job))?;
        res.answers(&self.jobs[i])?;
        Ok(i)
    }

    /// Records that job `i` finished (from any worker).
    pub fn finish(&mut self, i: usize) -> Accepted {
        if self.state[i] == State::Done {
            return Accepted::Duplicate;
        }
        if self.state[i] == State::Queued {
            self.queue.retain(|&q| q != i);
        }
        self.state[i] = State::Done;
        self.done += 1;
        Accepted::New
    }

    /// Puts job `i` back without charging an attempt (its worker asked
    /// for another job without returning it).
    pub fn release(&mut self, i: usize) {
        if matches!(self.state[i], State::InFlight(_)) {
            self.state[i] = State::Queued;
            self.queue.push_front(i);
        }
    }

    /// Records a failed attempt at job `i`. Returns the given-up result
    /// once the job has failed more than `retries` times (the job then
    /// counts as finished: journal that result); otherwise the job is
    /// queued again, first in line.
    pub fn fail(&mut self, i: usize, failure: &Failure) -> Option<JobResult> {
        if self.state[i] == State::Done {
            return None;
        }
        self.failures[i] += 1;
        if *failure == Failure::OutOfMemory {
            self.finish(i);
            let job = &self.jobs[i];
            let limit = self.max_job_memory.map_or("unknown".to_string(), fmt_bytes);
            let reason = format!(
                "out of memory: job estimate {}, limit {limit} (an allocation of the worker failed under its address-space cap); \
                 not retried; raise [service].max_job_memory or make the job smaller",
                fmt_bytes(estimate(job).bytes)
            );
            return Some(given_up(job, Status::Failed, &reason));
        }
        if self.failures[i] <= self.retries {
            self.requeues += 1;
            self.release(i);
            return None;
        }
        self.finish(i);
        let job = &self.jobs[i];
        let status = if matches!(failure, Failure::TimedOut(_)) { Status::Timeout } else { Status::Failed };
        let reason = format!("{} on {} attempts; gave up", failure.describe(), self.failures[i]);
        Some(given_up(job, status, &reason))
    }
}

/// One row per (method, start) of `job`, all with `status` and `reason`
/// ([`JobResult::given_up`]).
pub fn given_up(job: &Job, status: Status, reason: &str) -> JobResult {
    JobResult::given_up(job, status, reason)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hapf_proto::job::*;

    fn job(id: &str) -> Job {
        hapf_proto::fixtures::unit_square_job(id, "c", vec![Method::RrtStar])
    }

    #[test]
    fn the_longest_job_is_handed_out_first_and_ties_keep_id_order() {
        let with_iterations = |id: &str, iterations: usize| {
            let mut j = job(id);
            j.methods = vec![Planner::RrtStar(RrtParams { iterations, ..RrtParams::DEFAULT })];
            j
        };
        let jobs = vec![with_iterations("a", 100), with_iterations("b", 20_000), with_iterations("c", 100), with_iterations("d", 5000)];
        let mut s = Scheduler::new(jobs, 0);
        let order: Vec<String> = std::iter::from_fn(|| s.next_for(1).map(|(_, j)| j.id.clone())).collect();
        assert_eq!(order, ["b", "d", "a", "c"]);
        // A requeued job goes back to the front, whatever its length.
        let mut s = Scheduler::new(vec![with_iterations("a", 100), with_iterations("b", 20_000)], 1);
        let (i, j) = s.next_for(1).unwrap();
        assert_eq!(j.id, "b");
        let _ = s.next_for(2).unwrap();
        assert!(s.fail(i, &Failure::Died("killed".into())).is_none(), "one retry is left");
        assert_eq!(s.next_for(1).map(|(_, j)| j.id.clone()), Some("b".into()));
    }

    #[test]
    fn each_job_is_handed_out_once_and_accepted_once() {
        let mut s = Scheduler::new(vec![job("a"), job("b")], 2);
        let (i, _) = s.next_for(1).unwrap();
        let (k, _) = s.next_for(2).unwrap();
        assert_ne!(i, k);
        assert!(s.next_for(3).is_none(), "both jobs are in flight");
        assert_eq!(s.finish(i), Accepted::New);
        assert_eq!(s.finish(i), Accepted::Duplicate);
        assert_eq!(s.finish(k), Accepted::New);
        assert!(s.is_finished());
    }

    #[test]
    fn a_job_that_keeps_killing_workers_is_given_up_with_a_reason() {
        let mut s = Scheduler::new(vec![job("a")], 2);
        for attempt in 1..=3 {
            let (i, _) = s.next_for(attempt).unwrap();
            let out = s.fail(i, &Failure::Died("signal 9".into()));
            if attempt <= 2 {
                assert!(out.is_none(), "attempt {attempt} is retried");
            } else {
                let r = out.expect("given up after 2 retries");
                assert_eq!(r.rows.len(), 2);
                assert!(r.rows.iter().all(|r| r.status == Status::Failed && r.reason.contains("signal 9")));
            }
        }
        assert!(s.next_for(9).is_none(), "a given-up job is not queued again");
        assert_eq!(s.requeues, 2);
    }

    #[test]
    fn a_job_out_of_memory_is_not_retried_and_its_rows_say_so() {
        let mut s = Scheduler::new(vec![job("a"), job("b")], 5).with_memory_limit(8_000_000_000);
        let (i, _) = s.next_for(1).unwrap();
        let r = s.fail(i, &Failure::OutOfMemory).expect("given up at once");
        assert!(r.rows.iter().all(|r| r.status == Status::Failed), "{r:?}");
        let reason = &r.rows[0].reason;
        assert!(reason.starts_with("out of memory: job estimate ") && reason.contains("limit 8.00 GB"), "{reason}");
        assert_eq!(s.requeues, 0);
        let (k, _) = s.next_for(2).unwrap();
        assert_ne!(i, k, "the job is not handed out again");
        assert!(s.next_for(3).is_none());
    }

    #[test]
    fn timeouts_become_timeout_rows() {
        let mut s = Scheduler::new(vec![job("a")], 0);
        let (i, _) = s.next_for(1).unwrap();
        let r = s.fail(i, &Failure::TimedOut(5.0)).unwrap();
        assert!(r.rows.iter().all(|r| r.status == Status::Timeout && r.reason.contains("5 s")));
    }

    #[test]
    fn a_late_result_after_a_requeue_still_counts_once() {
        let mut s = Scheduler::new(vec![job("a")], 3);
        let (i, _) = s.next_for(1).unwrap();
        assert!(s.fail(i, &Failure::Died("presumed".into())).is_none());
        assert_eq!(s.finish(i), Accepted::New, "the presumed-dead worker's result arrives");
        assert!(s.next_for(2).is_none(), "the finished job left the queue");
        assert_eq!(s.finish(i), Accepted::Duplicate);
    }

    #[test]
    fn results_are_checked_against_their_job() {
        let s = Scheduler::new(vec![job("a")], 0);
        let good = given_up(&job("a"), Status::Ok, "");
        assert_eq!(s.check(&good), Ok(0));
        let mut short = good.clone();
        short.rows.pop();
        assert!(s.check(&short).is_err());
        let mut foreign = good.clone();
        foreign.job = "zz".into();
        assert!(s.check(&foreign).is_err());
    }
}
