//! Requests served off the thread that takes them.
//!
//! A node that serves a request inside its receive loop hears nothing else until it is done: a
//! registration of 5,000 points kept the registration node deaf for 69 s. [`Workers`] runs each
//! job on tokio's blocking pool, at most `limit` at a time and the others in order of arrival,
//! and hands back each result as it ends, so the loop keeps taking requests (and joint states)
//! meanwhile. A job that panics still ends with a result: the one its `on_panic` builds from
//! the panic's message, so that its request is answered (`success: false`) and not left to
//! wait for ever.

use std::collections::VecDeque;
use std::panic::{catch_unwind, AssertUnwindSafe};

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
///     w.push(|| 2 + 2, |_| 0);
///     w.push(|| 3 * 3, |_| 0);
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

    /// Queues `job`; it starts when fewer than `limit` jobs run. Should it panic, its result
    /// is `on_panic` of the panic's message (the panic itself is logged by the panic hook as
    /// usual): the reply that tells its client the request failed.
    pub fn push(
        &mut self,
        job: impl FnOnce() -> T + Send + 'static,
        on_panic: impl FnOnce(String) -> T + Send + 'static,
    ) {
        self.queue.push_back(Box::new(move || {
            // The job's state is its own (moved in); what it shares is behind locks that a
            // panic poisons, which their users already treat as an error.
            guarded(job, on_panic)
        }));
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
    /// A job that the runtime cancelled (it shuts down); a job's panic is its `on_panic`
    /// result, not an error.
    pub async fn next(&mut self) -> Result<T, tokio::task::JoinError> {
        let Some(done) = self.running.next().await else {
            return std::future::pending().await;
        };
        self.start();
        done
    }
}

/// The message a panic was raised with (`panic!("…")` gives a `&str` or a `String`).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// `handler()`, or `on_panic` of the panic's message should it panic: for a request served in
/// the node's own loop, so that a handler's bug still answers its client and the node goes on
/// serving (the panic itself is logged by the panic hook as usual).
///
/// # Example
/// ```
/// use lfd_ros::workers::guarded;
/// assert_eq!(guarded(|| 2 + 2, |_| 0), 4);
/// let v: Vec<u32> = Vec::new();
/// assert_eq!(guarded(|| v[1], |m| m.len() as u32), 52);
/// ```
pub fn guarded<T>(handler: impl FnOnce() -> T, on_panic: impl FnOnce(String) -> T) -> T {
    catch_unwind(AssertUnwindSafe(handler)).unwrap_or_else(|p| on_panic(panic_message(&*p)))
}

/// The reply text for a request whose handler panicked: `what` failed, with the panic's
/// message, and the node goes on serving.
pub fn panicked(what: &str, message: &str) -> String {
    format!("internal error: {what} panicked ({message}); the node goes on serving, but this is a bug: please report it with the request")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A job that panics ends with its `on_panic` result, the panic's message in it, and the
    /// jobs queued behind it run.
    #[test]
    fn a_panicking_job_is_answered_and_the_others_run() {
        let rt = tokio::runtime::Builder::new_multi_thread().build().unwrap();
        let got = rt.block_on(async {
            let mut w = Workers::new(1);
            w.push(|| Ok(1), Err);
            w.push(
                || {
                    let v: Vec<i32> = Vec::new();
                    Ok(v[3])
                },
                |m| Err(panicked("the job", &m)),
            );
            w.push(|| panic!("bad {}", 7), Err);
            w.push(|| Ok(4), Err);
            let mut got = Vec::new();
            while !w.is_idle() {
                got.push(w.next().await.unwrap());
            }
            got
        });
        assert_eq!(got[0], Ok(1));
        let e = got[1].as_ref().unwrap_err();
        assert!(
            e.starts_with("internal error: the job panicked (index out of bounds: the len is 0 but the index is 3)"),
            "{e}"
        );
        assert_eq!(got[2], Err("bad 7".to_string()));
        assert_eq!(got[3], Ok(4));
    }

    /// With one worker held busy, `QUEUE_PER_WORKER` jobs may wait; the next finds the queue
    /// full, and once the worker is free every queued job runs, in order.
    #[test]
    fn a_full_queue_is_refused_as_busy() {
        let rt = tokio::runtime::Builder::new_multi_thread().build().unwrap();
        rt.block_on(async {
            let (go, hold) = std::sync::mpsc::channel::<()>();
            let mut w = Workers::new(1);
            w.push(move || hold.recv().map_or(0, |_| 1), |_| 0);
            for k in 0..QUEUE_PER_WORKER {
                assert!(w.busy().is_none(), "{k} waiting");
                w.push(move || 10 + k, |_| 0);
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
