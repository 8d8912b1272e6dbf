//! Two threads for one run's steps: the calling thread and one worker that waits for work by spinning, so that
//! handing it half of a step costs well under a microsecond (a thread pool's worker sleeps between the steps'
//! parallel phases, and waking it costs tens of microseconds, about a step of ADAN56). [`Pair::join`] runs one
//! closure on the worker and one on the caller and returns when both are done, like `rayon::join`; the closures
//! may borrow the caller's data, which outlives the call because the caller waits for the worker.
//!
//! The worker spins for a while after each job, then parks until the next one, so an idle pair costs nothing;
//! the pair is made for a run ([`super::Solver::run`]) and dropped with it, which stops the worker.

use std::cell::UnsafeCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

const IDLE: u8 = 0;
const POSTED: u8 = 1;
const DONE: u8 = 2;
const SHUTDOWN: u8 = 3;

/// Spins before the worker parks (about 50 µs).
const SPINS: u32 = 20_000;

/// The job slot: a type-erased `FnMut()` on the caller's stack, valid from POSTED until DONE.
struct Shared {
    state: AtomicU8,
    sleeping: AtomicBool,
    job: UnsafeCell<Option<*mut (dyn FnMut() + Send)>>,
    panic: UnsafeCell<Option<Box<dyn std::any::Any + Send>>>,
}

// SAFETY: `job` and `panic` are written by one side and read by the other only across the Release/Acquire
// transitions of `state` (POSTED hands the job to the worker, DONE hands it and the panic back).
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

pub struct Pair {
    shared: Arc<Shared>,
    worker: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for Pair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Pair")
    }
}

impl Pair {
    /// A pair, or None if the worker thread cannot be started (the run then steps on one thread).
    pub fn new() -> Option<Pair> {
        let shared = Arc::new(Shared {
            state: AtomicU8::new(IDLE),
            sleeping: AtomicBool::new(false),
            job: UnsafeCell::new(None),
            panic: UnsafeCell::new(None),
        });
        let s = Arc::clone(&shared);
        let worker = std::thread::Builder::new().name("sphygmo-step".into()).spawn(move || work(&s)).ok()?;
        Some(Pair { shared, worker: Some(worker) })
    }

    /// `a` on the worker and `b` here, both to completion; a panic in either is resumed here.
    pub fn join<A, B, RA, RB>(&self, a: A, b: B) -> (RA, RB)
    where
        A: FnOnce() -> RA + Send,
        RA: Send,
        B: FnOnce() -> RB,
    {
        let mut a = Some(a);
        let mut ra: Option<RA> = None;
        let mut task = || ra = Some((a.take().expect("a job runs once"))());
        let task: &mut (dyn FnMut() + Send + '_) = &mut task;
        // SAFETY: the job only lives until DONE, and this function does not return (or unwind) before DONE: the
        // borrowed `task` outlives every use the worker makes of it.
        let task: *mut (dyn FnMut() + Send + 'static) = unsafe { std::mem::transmute(task) };
        let sh = &*self.shared;
        unsafe { *sh.job.get() = Some(task) };
        // SeqCst with the worker's `sleeping` store and state load: either it sees the job, or we see it asleep.
        sh.state.store(POSTED, Ordering::SeqCst);
        if sh.sleeping.load(Ordering::SeqCst) {
            if let Some(w) = &self.worker {
                w.thread().unpark();
            }
        }
        let rb = catch_unwind(AssertUnwindSafe(b));
        while sh.state.load(Ordering::Acquire) != DONE {
            std::hint::spin_loop();
        }
        sh.state.store(IDLE, Ordering::Relaxed);
        // SAFETY: DONE was observed with Acquire: the worker is finished with the slot.
        let panic = unsafe { (*sh.panic.get()).take() };
        unsafe { *sh.job.get() = None };
        match (rb, panic) {
            (Err(p), _) | (Ok(_), Some(p)) => resume_unwind(p),
            (Ok(rb), None) => (ra.expect("the worker ran its job"), rb),
        }
    }
}

impl Drop for Pair {
    fn drop(&mut self) {
        self.shared.state.store(SHUTDOWN, Ordering::Release);
        if let Some(w) = self.worker.take() {
            w.thread().unpark();
            let _ = w.join();
        }
    }
}

fn work(sh: &Shared) {
    loop {
        let mut spins = 0u32;
        let state = loop {
            let s = sh.state.load(Ordering::Acquire);
            if s == POSTED || s == SHUTDOWN {
                break s;
            }
            spins += 1;
            if spins < SPINS {
                std::hint::spin_loop();
            } else {
                // Park until the next job; the caller unparks a sleeping worker after posting.
                sh.sleeping.store(true, Ordering::SeqCst);
                let s = sh.state.load(Ordering::SeqCst);
                if s != POSTED && s != SHUTDOWN {
                    std::thread::park_timeout(std::time::Duration::from_millis(50));
                }
                sh.sleeping.store(false, Ordering::SeqCst);
            }
        };
        if state == SHUTDOWN {
            return;
        }
        // SAFETY: POSTED was observed with Acquire: the slot holds a live job until we store DONE.
        let job = unsafe { (*sh.job.get()).expect("a posted job") };
        let result = catch_unwind(AssertUnwindSafe(|| unsafe { (*job)() }));
        if let Err(p) = result {
            unsafe { *sh.panic.get() = Some(p) };
        }
        sh.state.store(DONE, Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn join_runs_both_halves_on_borrowed_data() {
        let pair = Pair::new().unwrap();
        let mut data = vec![0u64; 1000];
        for round in 0..2000u64 {
            let (lo, hi) = data.split_at_mut(500);
            let (a, b) = pair.join(
                || {
                    lo.iter_mut().for_each(|x| *x += round);
                    lo.len()
                },
                || {
                    hi.iter_mut().for_each(|x| *x += 2 * round);
                    hi.len()
                },
            );
            assert_eq!((a, b), (500, 500));
        }
        let total: u64 = (0..2000).sum();
        assert!(data[..500].iter().all(|&x| x == total) && data[500..].iter().all(|&x| x == 2 * total));
        // After a pause long enough for the worker to park, it still takes the next job.
        std::thread::sleep(std::time::Duration::from_millis(120));
        assert_eq!(pair.join(|| 1, || 2), (1, 2));
    }

    #[test]
    fn a_panic_on_the_worker_reaches_the_caller() {
        let pair = Pair::new().unwrap();
        let r = catch_unwind(AssertUnwindSafe(|| pair.join(|| panic!("worker"), || 0)));
        assert!(r.is_err());
        assert_eq!(pair.join(|| 3, || 4), (3, 4));
    }
}
