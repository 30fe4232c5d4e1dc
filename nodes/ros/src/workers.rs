//! Requests served off the thread that takes them.
//!
//! A node that serves a request inside its receive loop hears nothing else until it is done: a
//! registration of 5,000 points kept the registration node deaf for 69 s. [`Workers`] runs each
//! job on tokio's blocking pool, at most `limit` at a time and the others in order of arrival,
//! and hands back each result as it ends, so the loop keeps taking requests (and joint states)
//! meanwhile.

use std::collections::VecDeque;

use futures::stream::{FuturesUnordered, StreamExt};
use tokio::task::JoinHandle;

use crate::error::RuntimeError;
use crate::params::{ParamSpec, ParamValue, Params};

type Job<T> = Box<dyn FnOnce() -> T + Send + 'static>;

/// Jobs that may wait, per job allowed to run; [`Workers::busy`] refuses more. Generous: a
/// node checks its size limits before it queues a request, so each waiting one is bounded, and
/// a burst of 100 clients is queued, not refused.
pub const QUEUE_PER_WORKER: usize = 64;

/// The name of the parameter that sets how many jobs run at once.
pub const MAX_CONCURRENT: &str = "max_concurrent";

/// The `max_concurrent` parameter, declared once for every node that serves through
/// [`Workers`].
pub fn max_concurrent_spec() -> ParamSpec {
    ParamSpec::new(
        MAX_CONCURRENT,
        ParamValue::Integer(2),
        "requests worked on at once, off the thread that takes requests (more wait in order of arrival, up to 64 per worker; beyond that the reply is busy)",
    )
    .range(1.0, 64.0)
}

/// A queue of blocking jobs, `limit` of them running at once.
///
/// # Example
/// ```
/// use lfd_ros::workers::Workers;
/// let rt = tokio::runtime::Builder::new_multi_thread().build().unwrap();
/// let done = rt.block_on(async {
///     let mut w = Workers::new(1);
///     w.push(|| 2 + 2);
///     w.push(|| 3 * 3);
///     // One runs, one waits: room for more before the queue is full.
///     assert!(w.busy().is_none());
///     let a = w.next().await.unwrap();
///     let b = w.next().await.unwrap();
///     (a, b, w.is_idle())
/// });
/// assert_eq!(done, (4, 9, true));
/// ```
pub struct Workers<T> {
    limit: usize,
    queue: VecDeque<Job<T>>,
    running: FuturesUnordered<JoinHandle<T>>,
}

impl<T: Send + 'static> Workers<T> {
    /// Runs at most `limit` jobs at once (at least 1).
    pub fn new(limit: usize) -> Self {
        Self {
            limit: limit.max(1),
            queue: VecDeque::new(),
            running: FuturesUnordered::new(),
        }
    }

    /// Workers as the node's `max_concurrent` parameter ([`max_concurrent_spec`]) says.
    ///
    /// # Errors
    /// The parameter is missing or not a positive integer.
    pub fn from_params(params: &Params) -> Result<Self, RuntimeError> {
        let v = params.int(MAX_CONCURRENT)?;
        let limit = usize::try_from(v).map_err(|_| RuntimeError::Parameter {
            message: format!("{MAX_CONCURRENT} = {v} must be >= 1"),
        })?;
        Ok(Self::new(limit))
    }

    /// Queues `job`; it starts when fewer than `limit` jobs run.
    pub fn push(&mut self, job: impl FnOnce() -> T + Send + 'static) {
        self.queue.push_back(Box::new(job));
        self.start();
    }

    fn start(&mut self) {
        while self.running.len() < self.limit {
            let Some(job) = self.queue.pop_front() else {
                break;
            };
            self.running.push(tokio::task::spawn_blocking(job));
        }
    }

    /// Jobs allowed to run at once.
    pub fn limit(&self) -> usize {
        self.limit
    }

    /// Jobs waiting to start.
    pub fn waiting(&self) -> usize {
        self.queue.len()
    }

    /// The refusal of a new request when `limit` × [`QUEUE_PER_WORKER`] jobs already wait: a
    /// node answers it at once ("busy") instead of queueing without bound (each waiting job
    /// holds its request).
    pub fn busy(&self) -> Option<String> {
        let waiting = self.queue.len();
        (waiting >= QUEUE_PER_WORKER * self.limit).then(|| {
            format!(
                "busy: {waiting} requests are waiting for the node's {} workers (its max_concurrent parameter); try again later",
                self.limit
            )
        })
    }

    /// True when no job runs or waits.
    pub fn is_idle(&self) -> bool {
        self.running.is_empty() && self.queue.is_empty()
    }

    /// The result of the next job to end, then the next waiting job starts. Pending for ever
    /// while nothing runs (so that it can sit in a `select!` beside the request streams).
    ///
    /// # Errors
    /// A job that panicked; the others go on.
    pub async fn next(&mut self) -> Result<T, tokio::task::JoinError> {
        let Some(done) = self.running.next().await else {
            return std::future::pending().await;
        };
        self.start();
        done
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With one worker held busy, `QUEUE_PER_WORKER` jobs may wait; the next finds the queue
    /// full, and once the worker is free every queued job runs, in order.
    #[test]
    fn a_full_queue_is_refused_as_busy() {
        let rt = tokio::runtime::Builder::new_multi_thread().build().unwrap();
        rt.block_on(async {
            let (go, hold) = std::sync::mpsc::channel::<()>();
            let mut w = Workers::new(1);
            w.push(move || hold.recv().map_or(0, |_| 1));
            for k in 0..QUEUE_PER_WORKER {
                assert!(w.busy().is_none(), "{k} waiting");
                w.push(move || 10 + k);
            }
            let m = w.busy().unwrap();
            assert!(
                m.starts_with("busy: 64 requests are waiting for the node's 1 workers"),
                "{m}"
            );
            go.send(()).unwrap();
            let mut got = Vec::new();
            while !w.is_idle() {
                got.push(w.next().await.unwrap());
            }
            let expected: Vec<usize> = std::iter::once(1)
                .chain(10..10 + QUEUE_PER_WORKER)
                .collect();
            assert_eq!(got, expected);
        });
    }
}
