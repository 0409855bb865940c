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
//! Waking a sleeping thread costs microseconds, far more than a fast plugin call, so both
//! sides watch for a short while before they sleep: a worker that finished a call watches for
//! the next one for [`WORKER_SPIN`], and a caller watches for its result for [`CALLER_SPIN`].
//! Calls that follow each other closely then cross threads through shared memory, not
//! wake-ups. A watcher yields its core between looks instead of spinning on it: on a machine
//! with more busy threads than cores the thread it waits for may need that very core, and on
//! an idle one a yield returns at once.
//!
//! Without a limit calls run directly on the caller's thread, which is the cheapest way.

use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::thread::Thread;
use std::time::{Duration, Instant};

use super::calls::CallFailure;

type Job = Box<dyn FnOnce() + Send>;

/// How long an idle worker waits for work before its thread exits.
const IDLE_EXIT: Duration = Duration::from_secs(30);
/// Stack of a worker thread; plugin code may expect a main-thread-sized stack.
const WORKER_STACK: usize = 8 << 20;
/// How long a worker that finished a call watches for the next one before it sleeps.
const WORKER_SPIN: Duration = Duration::from_micros(50);
/// How long a caller watches for its call's result before it sleeps.
const CALLER_SPIN: Duration = Duration::from_micros(50);

#[derive(Default)]
struct Queue {
    jobs: VecDeque<Job>,
    /// Workers asleep on `ready`.
    idle: usize,
    /// Workers watching `queued` for a job (for [`WORKER_SPIN`] after each call), each bound
    /// to take one.
    spinning: usize,
    shutdown: bool,
}

#[derive(Default)]
struct Shared {
    queue: Mutex<Queue>,
    ready: Condvar,
    /// `jobs.len()`, readable without the lock by spinning workers.
    queued: AtomicUsize,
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
        let mut q = self.shared.lock();
        q.shutdown = true;
        drop(q);
        self.shared.ready.notify_all();
    }
}

impl Shared {
    fn lock(&self) -> std::sync::MutexGuard<'_, Queue> {
        self.queue.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl WorkerPool {
    /// A pool with no threads yet.
    pub fn new() -> WorkerPool {
        WorkerPool::default()
    }

    fn submit(&self, job: Job) -> Result<(), String> {
        let mut q = self.shared.lock();
        q.jobs.push_back(job);
        let waiting = q.jobs.len();
        self.shared.queued.store(waiting, Ordering::Release);
        // Each spinning worker takes a job without being woken; sleepers are woken for the
        // rest, and a thread is started when there are too few of either, so a job never
        // waits behind a call that may hang.
        if q.spinning >= waiting {
            return Ok(());
        }
        if q.spinning + q.idle >= waiting {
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

/// Takes the next job, if any, keeping `queued` in step.
fn pop(shared: &Shared, q: &mut Queue) -> Option<Job> {
    let job = q.jobs.pop_front()?;
    shared.queued.store(q.jobs.len(), Ordering::Release);
    Some(job)
}

fn work(shared: &Shared) {
    let mut q = shared.lock();
    loop {
        if let Some(job) = pop(shared, &mut q) {
            drop(q);
            // A job reports its own panics through its slot; the worker survives them.
            let _ = catch_unwind(AssertUnwindSafe(job));
            q = shared.lock();
            // Watch for the next call for a while before sleeping.
            q.spinning += 1;
            drop(q);
            let start = Instant::now();
            while shared.queued.load(Ordering::Acquire) == 0 && start.elapsed() < WORKER_SPIN {
                std::thread::yield_now();
            }
            q = shared.lock();
            q.spinning -= 1;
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

/// Where a worker leaves one call's result for its caller.
struct Slot<T> {
    state: AtomicU8,
    result: Mutex<Option<T>>,
    caller: Thread,
}

impl<T> Slot<T> {
    fn take(&self) -> Option<T> {
        self.result
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take()
    }
}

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
        let start = Instant::now();
        let slot = Arc::new(Slot {
            state: AtomicU8::new(RUNNING),
            result: Mutex::new(None),
            caller: std::thread::current(),
        });
        let job_slot = Arc::clone(&slot);
        let hung = Arc::clone(&self.hung);
        pool.submit(Box::new(move || {
            // A call that panics leaves the slot empty, which its caller reports.
            if let Ok(result) = catch_unwind(AssertUnwindSafe(call)) {
                *job_slot
                    .result
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner) = Some(result);
            }
            match job_slot.state.compare_exchange(
                RUNNING,
                DONE,
                Ordering::AcqRel,
                Ordering::Acquire,
            ) {
                Ok(_) => job_slot.caller.unpark(),
                Err(_) => {
                    if let Some(result) = job_slot.take() {
                        // Caught here so that the count below is kept even then.
                        let _ = catch_unwind(AssertUnwindSafe(|| on_late(result)));
                    }
                    hung.fetch_sub(1, Ordering::AcqRel);
                }
            }
        }))
        .map_err(CallFailure::Internal)?;
        let deadline = start + *limit;
        let spin_until = start + CALLER_SPIN.min(*limit);
        loop {
            if slot.state.load(Ordering::Acquire) == DONE {
                return slot.take().ok_or_else(|| {
                    CallFailure::Internal("the call panicked on its worker thread".into())
                });
            }
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            if now < spin_until {
                std::thread::yield_now();
            } else {
                // Woken by the worker when it is done; wake-ups without cause loop back.
                std::thread::park_timeout(deadline - now);
            }
        }
        // Count first, so the worker's decrement (if it loses the race below) can never run
        // before this increment.
        self.hung.fetch_add(1, Ordering::AcqRel);
        match slot
            .state
            .compare_exchange(RUNNING, ABANDONED, Ordering::AcqRel, Ordering::Acquire)
        {
            Ok(_) => Err(CallFailure::TimedOut(*limit)),
            Err(_) => {
                // It finished just now.
                self.hung.fetch_sub(1, Ordering::AcqRel);
                slot.take().ok_or_else(|| {
                    CallFailure::Internal("the call panicked on its worker thread".into())
                })
            }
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
    fn a_call_that_panics_is_an_error_and_the_pool_goes_on() {
        let limiter = CallLimiter::limited(Duration::from_secs(30), Arc::new(WorkerPool::new()), 1);
        let outcome = limiter.run(|| -> u32 { panic!("inside the call") }, |_| {});
        assert_eq!(
            outcome,
            Err(CallFailure::Internal(
                "the call panicked on its worker thread".into()
            ))
        );
        assert_eq!(limiter.run(|| 5, |_| {}), Ok(5));
        assert_eq!(limiter.hung_calls(), 0);
    }

    #[test]
    fn callers_on_many_threads_each_get_their_own_results() {
        let pool = Arc::new(WorkerPool::new());
        let handles: Vec<_> = (0..4u64)
            .map(|t| {
                let pool = Arc::clone(&pool);
                std::thread::spawn(move || {
                    let limiter = CallLimiter::limited(Duration::from_secs(30), pool, 1);
                    (0..500u64)
                        .map(|i| limiter.run(move || t * 1000 + i, |_| {}))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for (t, handle) in handles.into_iter().enumerate() {
            let results = handle.join().unwrap_or_default();
            let expected: Vec<_> = (0..500u64).map(|i| Ok(t as u64 * 1000 + i)).collect();
            assert_eq!(results, expected);
        }
    }

    #[test]
    fn dropping_the_pool_ends_its_workers() {
        let pool = Arc::new(WorkerPool::new());
        let shared = Arc::downgrade(&pool.shared);
        let limiter = CallLimiter::limited(Duration::from_secs(30), pool, 1);
        // Two workers: one watching for the next call, one that may be asleep.
        let (release_tx, release_rx) = channel::<()>();
        let first = std::thread::scope(|scope| {
            let blocked = scope.spawn(|| {
                limiter.run(
                    move || {
                        let _ = release_rx.recv();
                        1
                    },
                    |_| {},
                )
            });
            let second = limiter.run(|| 2, |_| {});
            release_tx.send(()).unwrap();
            (blocked.join().unwrap(), second)
        });
        assert_eq!(first, (Ok(1), Ok(2)));
        drop(limiter);
        // Each worker holds the shared state until its thread ends.
        let start = Instant::now();
        while shared.strong_count() > 0 {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "a worker outlived its pool"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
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
