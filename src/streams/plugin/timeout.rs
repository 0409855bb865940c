//! Time limits on plugin calls: run the call on a worker thread, wait at most the limit.
//!
//! A thread stuck inside a plugin cannot be stopped safely, so a call past its limit is
//! *abandoned*: the caller gets [`CallFailure::TimedOut`] at once, and the worker thread
//! keeps running the plugin code. If the call ever returns, its result is cleaned up (an
//! instance it created is destroyed) and the worker goes back to the pool; if it never
//! returns, the thread is lost for the rest of the process. To keep a stream that hangs
//! every time from piling up stuck threads, a stream with `max_hung_calls` calls still
//! running past their limit refuses further calls (quickly, as an error) until one returns.
//!
//! Without a limit calls run directly on the caller's thread, which is the cheapest way.

use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::Duration;

use super::calls::CallFailure;

type Job = Box<dyn FnOnce() + Send>;

/// How long an idle worker waits for work before its thread exits.
const IDLE_EXIT: Duration = Duration::from_secs(30);
/// Stack of a worker thread; plugin code may expect a main-thread-sized stack.
const WORKER_STACK: usize = 8 << 20;

#[derive(Default)]
struct Queue {
    jobs: VecDeque<Job>,
    idle: usize,
    shutdown: bool,
}

#[derive(Default)]
struct Shared {
    queue: Mutex<Queue>,
    ready: Condvar,
}

/// Threads that run plugin calls under a time limit; grows when every worker is busy (or
/// stuck), shrinks when workers stay idle.
#[derive(Default)]
pub struct WorkerPool {
    shared: Arc<Shared>,
}

impl std::fmt::Debug for WorkerPool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WorkerPool").finish_non_exhaustive()
    }
}

impl Drop for WorkerPool {
    fn drop(&mut self) {
        let mut q = self
            .shared
            .queue
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        q.shutdown = true;
        drop(q);
        self.shared.ready.notify_all();
    }
}

impl WorkerPool {
    /// A pool with no threads yet.
    pub fn new() -> WorkerPool {
        WorkerPool::default()
    }

    fn submit(&self, job: Job) -> Result<(), String> {
        let mut q = self
            .shared
            .queue
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        q.jobs.push_back(job);
        if q.idle >= q.jobs.len() {
            drop(q);
            self.shared.ready.notify_one();
            return Ok(());
        }
        drop(q);
        let shared = Arc::clone(&self.shared);
        std::thread::Builder::new()
            .name("imagine-tamp-plugin-call".into())
            .stack_size(WORKER_STACK)
            .spawn(move || work(&shared))
            .map(drop)
            .map_err(|e| format!("cannot start a thread for the call: {e}"))
    }
}

fn work(shared: &Shared) {
    let mut q = shared.queue.lock().unwrap_or_else(PoisonError::into_inner);
    loop {
        if let Some(job) = q.jobs.pop_front() {
            drop(q);
            // A job reports its own panics through its channel; the worker survives them.
            let _ = catch_unwind(AssertUnwindSafe(job));
            q = shared.queue.lock().unwrap_or_else(PoisonError::into_inner);
            continue;
        }
        if q.shutdown {
            return;
        }
        q.idle += 1;
        let (guard, waited) = shared
            .ready
            .wait_timeout(q, IDLE_EXIT)
            .unwrap_or_else(PoisonError::into_inner);
        q = guard;
        q.idle -= 1;
        if waited.timed_out() && q.jobs.is_empty() {
            return;
        }
    }
}

const RUNNING: u8 = 0;
const DONE: u8 = 1;
const ABANDONED: u8 = 2;

/// Runs plugin calls of one stream, directly or under a time limit.
#[derive(Debug)]
pub struct CallLimiter {
    limit: Option<(Duration, Arc<WorkerPool>)>,
    max_hung: usize,
    hung: Arc<AtomicUsize>,
}

impl CallLimiter {
    /// Calls run on the caller's thread, without a limit.
    pub fn direct() -> CallLimiter {
        CallLimiter {
            limit: None,
            max_hung: 0,
            hung: Arc::default(),
        }
    }

    /// Calls run on `pool`'s threads and are abandoned after `limit`; at most `max_hung`
    /// abandoned calls may still be running before further calls are refused.
    pub fn limited(limit: Duration, pool: Arc<WorkerPool>, max_hung: usize) -> CallLimiter {
        CallLimiter {
            limit: Some((limit, pool)),
            max_hung: max_hung.max(1),
            hung: Arc::default(),
        }
    }

    /// The time limit, if any.
    pub fn limit(&self) -> Option<Duration> {
        self.limit.as_ref().map(|(d, _)| *d)
    }

    /// Abandoned calls still running.
    pub fn hung_calls(&self) -> usize {
        self.hung.load(Ordering::Acquire)
    }

    /// Runs `call`. Under a limit, a call past it is abandoned and, should it return later,
    /// its result goes to `on_late` on the worker thread.
    pub fn run<T: Send + 'static>(
        &self,
        call: impl FnOnce() -> T + Send + 'static,
        on_late: impl FnOnce(T) + Send + 'static,
    ) -> Result<T, CallFailure> {
        let Some((limit, pool)) = &self.limit else {
            return Ok(call());
        };
        let hung_now = self.hung.load(Ordering::Acquire);
        if hung_now >= self.max_hung {
            return Err(CallFailure::Refused(format!(
                "{hung_now} earlier call(s) are still running past the {} s time limit; \
                 calls resume once one returns",
                limit.as_secs_f64()
            )));
        }
        let state = Arc::new(AtomicU8::new(RUNNING));
        let (tx, rx) = mpsc::sync_channel::<T>(1);
        let job_state = Arc::clone(&state);
        let hung = Arc::clone(&self.hung);
        pool.submit(Box::new(move || {
            let result = call();
            match job_state.compare_exchange(RUNNING, DONE, Ordering::AcqRel, Ordering::Acquire) {
                Ok(_) => {
                    let _ = tx.send(result);
                }
                Err(_) => {
                    on_late(result);
                    hung.fetch_sub(1, Ordering::AcqRel);
                }
            }
        }))
        .map_err(CallFailure::Internal)?;
        match rx.recv_timeout(*limit) {
            Ok(result) => Ok(result),
            Err(RecvTimeoutError::Timeout) => {
                // Count first, so the worker's decrement (if it loses the race below) can
                // never run before this increment.
                self.hung.fetch_add(1, Ordering::AcqRel);
                match state.compare_exchange(
                    RUNNING,
                    ABANDONED,
                    Ordering::AcqRel,
                    Ordering::Acquire,
                ) {
                    Ok(_) => Err(CallFailure::TimedOut(*limit)),
                    Err(_) => {
                        // It finished just now and is sending its result.
                        self.hung.fetch_sub(1, Ordering::AcqRel);
                        rx.recv().map_err(|_| {
                            CallFailure::Internal("the call's worker thread vanished".into())
                        })
                    }
                }
            }
            Err(RecvTimeoutError::Disconnected) => Err(CallFailure::Internal(
                "the call panicked on its worker thread".into(),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc::channel;

    #[test]
    fn a_quick_call_returns_its_result_through_the_pool() {
        let limiter = CallLimiter::limited(Duration::from_secs(30), Arc::new(WorkerPool::new()), 1);
        let results: Vec<u32> = (0..5)
            .map(|i| limiter.run(move || i * 2, |_| {}).unwrap())
            .collect();
        assert_eq!(results, [0, 2, 4, 6, 8]);
        assert_eq!(limiter.hung_calls(), 0);
    }

    #[test]
    fn a_late_call_is_abandoned_then_cleaned_up_and_calls_are_refused_meanwhile() {
        let limiter =
            CallLimiter::limited(Duration::from_millis(20), Arc::new(WorkerPool::new()), 1);
        let (release_tx, release_rx) = channel::<()>();
        let (late_tx, late_rx) = channel::<u32>();
        let outcome = limiter.run(
            move || {
                // Blocks until the test lets it go: a call that hangs past its limit.
                let _ = release_rx.recv();
                7
            },
            move |late| {
                let _ = late_tx.send(late);
            },
        );
        assert_eq!(
            outcome,
            Err(CallFailure::TimedOut(Duration::from_millis(20)))
        );
        assert_eq!(limiter.hung_calls(), 1);
        let refused = limiter.run(|| 1, |_| {});
        assert!(
            matches!(&refused, Err(CallFailure::Refused(m)) if m.starts_with("1 earlier call(s)")),
            "{refused:?}"
        );
        release_tx.send(()).unwrap();
        assert_eq!(late_rx.recv().unwrap(), 7);
        // The abandoned call returned: the stream is usable again.
        while limiter.hung_calls() != 0 {
            std::thread::yield_now();
        }
        assert_eq!(limiter.run(|| 3, |_| {}), Ok(3));
    }

    #[test]
    fn a_direct_limiter_runs_on_the_callers_thread() {
        let here = std::thread::current().id();
        let limiter = CallLimiter::direct();
        assert_eq!(
            limiter.run(move || std::thread::current().id() == here, |_| {}),
            Ok(true)
        );
        assert_eq!(limiter.limit(), None);
    }
}
