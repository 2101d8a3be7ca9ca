//! N items stepped together, once per call, on a few threads that stay awake between calls:
//! what the vector environment needs to go as fast as independent processes.
//!
//! A step of one twin is one control period, some 0.2 ms of physics; Python hands the next
//! batch of actions a few tens of microseconds after the last one returned. A general pool
//! (rayon) sends its workers to sleep within microseconds and pays a wake-up — a futex call
//! per worker, then a steal — on every step, and its caller thread only waits: measured on two
//! cores, two sub-environments gave 1.4× one environment where two processes give 1.8×.
//! Here the items are split once into contiguous chunks, one per thread; the calling thread
//! steps the first chunk, each worker its own, and every thread spins for a short while after
//! a step before it parks, so a steady stream of steps never sleeps.
//!
//! Two things keep one late thread from stalling the others, which lock-step is prone to
//! where independent processes are not:
//! - a thread done with its own chunk steps the items of other chunks nobody has claimed yet
//!   (one claim counter per chunk), so a worker the host descheduled or that was still waking
//!   costs a step its own items only if it had begun them;
//! - a spinning thread yields its core after a few microseconds, so when the scheduler has put
//!   the caller and a worker on one core (it does, now and then, after a wake-up), the other
//!   gets to run before the time slice ends.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

/// How long a worker spins for the next step before it parks: longer than the Python side
/// takes between two steps, short enough that an idle vector env costs nothing noticeable.
const SPIN: Duration = Duration::from_micros(300);

/// How long a thread waits with the processor's spin hint alone before it also yields its core
/// between checks: a step's share is some 200 µs, the wait for the other share a few µs.
const YIELD_AFTER: Duration = Duration::from_micros(20);

/// One check of a spin-wait that began at `started`: a spin hint, and on every 64th check a
/// look at the clock, then a yield once past `YIELD_AFTER`. Returns the time waited when it
/// looked.
fn relax(started: Instant, spins: &mut u32) -> Option<Duration> {
    *spins = spins.wrapping_add(1);
    if !spins.is_multiple_of(64) {
        std::hint::spin_loop();
        return None;
    }
    let waited = started.elapsed();
    if waited >= YIELD_AFTER {
        thread::yield_now();
    } else {
        std::hint::spin_loop();
    }
    Some(waited)
}

/// One item with this step's input and output.
struct Slot<T, I, O> {
    item: T,
    input: Option<I>,
    output: Option<O>,
}

/// One thread's share of the items, and how many of them this step has claimed.
struct Chunk<T, I, O> {
    slots: Vec<Mutex<Slot<T, I, O>>>,
    claimed: AtomicUsize,
}

/// What the threads share.
struct Shared<T, I, O> {
    chunks: Vec<Chunk<T, I, O>>,
    /// Bumped once per step; a worker sets to work when it sees a new value.
    epoch: AtomicU64,
    /// Items stepped this epoch.
    done: AtomicUsize,
    stop: AtomicBool,
    step: fn(&mut T, &I) -> O,
}

impl<T, I, O> Shared<T, I, O> {
    /// Thread `c`'s part of a step: every item of its own chunk nobody has claimed, then those
    /// of the chunks after it.
    fn run_from(&self, c: usize) {
        let n = self.chunks.len();
        for k in 0..n {
            let chunk = &self.chunks[(c + k) % n];
            loop {
                let j = chunk.claimed.fetch_add(1, Ordering::AcqRel);
                let Some(slot) = chunk.slots.get(j) else {
                    break;
                };
                // A panicking step must still count, or the caller would wait for ever.
                let _done = Done(&self.done);
                let mut slot = lock(slot);
                let Slot {
                    item,
                    input,
                    output,
                } = &mut *slot;
                *output = input.take().map(|i| (self.step)(item, &i));
            }
        }
    }
}

/// Counts one item stepped when dropped, a panicking step included.
struct Done<'a>(&'a AtomicUsize);

impl Drop for Done<'_> {
    fn drop(&mut self) {
        self.0.fetch_add(1, Ordering::Release);
    }
}

/// A poisoned lock means a step panicked on another thread; its data is still whole enough to
/// read (the panic is reported where it happened).
fn lock<X>(m: &Mutex<X>) -> MutexGuard<'_, X> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Items of type `T` stepped together by `step` on up to `threads` threads.
pub struct Lockstep<T, I, O> {
    shared: Arc<Shared<T, I, O>>,
    workers: Vec<JoinHandle<()>>,
    /// (chunk, index within it) of every item, in order.
    place: Vec<(usize, usize)>,
}

impl<T, I, O> Lockstep<T, I, O>
where
    T: Send + 'static,
    I: Send + 'static,
    O: Send + 'static,
{
    /// `items` split over `threads` threads (at least 1, at most one per item): the caller's
    /// and `threads − 1` workers.
    pub fn new(items: Vec<T>, threads: usize, step: fn(&mut T, &I) -> O) -> std::io::Result<Self> {
        let n = items.len();
        let threads = threads.clamp(1, n.max(1));
        let mut place = Vec::with_capacity(n);
        let mut chunks = Vec::with_capacity(threads);
        let mut items = items.into_iter();
        for c in 0..threads {
            // Sizes differ by at most one.
            let len = n / threads + usize::from(c < n % threads);
            place.extend((0..len).map(|j| (c, j)));
            let slots = items.by_ref().take(len).map(|item| {
                Mutex::new(Slot {
                    item,
                    input: None,
                    output: None,
                })
            });
            chunks.push(Chunk {
                slots: slots.collect(),
                // Nothing to claim before the first step.
                claimed: AtomicUsize::new(len),
            });
        }
        let shared = Arc::new(Shared {
            chunks,
            epoch: AtomicU64::new(0),
            done: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            step,
        });
        let mut workers = Vec::with_capacity(threads - 1);
        for c in 1..threads {
            let s = Arc::clone(&shared);
            workers.push(
                thread::Builder::new()
                    .name(format!("ballplate-vec-{c}"))
                    .spawn(move || worker(&s, c))?,
            );
        }
        Ok(Lockstep {
            shared,
            workers,
            place,
        })
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.place.len()
    }

    /// Item `i`, for a look of the tests' own; `None` past the end.
    #[cfg(test)]
    pub fn with<R>(&self, i: usize, f: impl FnOnce(&mut T) -> R) -> Option<R> {
        let &(c, j) = self.place.get(i)?;
        Some(f(&mut lock(&self.shared.chunks[c].slots[j]).item))
    }

    /// Steps item `i` with `inputs[i]`, every item at once; the outputs in item order.
    /// `inputs` must hold one input per item (extra ones are ignored, missing ones leave
    /// their items out of the step).
    pub fn step(&self, inputs: Vec<I>) -> Vec<O> {
        let s = &*self.shared;
        let mut inputs = inputs.into_iter();
        // Inputs first: a worker still finishing the last step's claims finds every counter
        // exhausted until the reset below, and from then on every input in place.
        for chunk in &s.chunks {
            for slot in &chunk.slots {
                lock(slot).input = inputs.next();
            }
        }
        s.done.store(0, Ordering::Release);
        for chunk in &s.chunks {
            chunk.claimed.store(0, Ordering::Release);
        }
        s.epoch.fetch_add(1, Ordering::Release);
        for w in &self.workers {
            // Cheap when the worker spins (no system call); wakes it when it parked.
            w.thread().unpark();
        }
        s.run_from(0);
        let n = self.place.len();
        let (started, mut spins) = (Instant::now(), 0u32);
        while s.done.load(Ordering::Acquire) < n {
            relax(started, &mut spins);
        }
        let mut out = Vec::with_capacity(n);
        for chunk in &s.chunks {
            out.extend(
                chunk
                    .slots
                    .iter()
                    .filter_map(|slot| lock(slot).output.take()),
            );
        }
        out
    }
}

fn worker<T, I, O>(s: &Shared<T, I, O>, c: usize) {
    let mut seen = 0u64;
    loop {
        let started = Instant::now();
        let mut spins = 0u32;
        loop {
            if s.stop.load(Ordering::Acquire) {
                return;
            }
            let e = s.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            if relax(started, &mut spins).is_some_and(|w| w >= SPIN) {
                // The caller unparks after bumping the epoch, so a step posted between the
                // check above and this park returns at once.
                thread::park();
            }
        }
        s.run_from(c);
    }
}

impl<T, I, O> Drop for Lockstep<T, I, O> {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        for w in self.workers.drain(..) {
            w.thread().unpark();
            w.join().ok();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Lockstep;

    fn add(t: &mut u64, i: &u64) -> u64 {
        *t += i;
        *t
    }

    #[test]
    fn every_item_steps_with_its_own_input_in_order() {
        for (n, threads) in [(1, 1), (2, 2), (5, 2), (8, 3), (3, 8)] {
            let l = Lockstep::new(vec![0u64; n], threads, add).unwrap();
            for k in 1..=50u64 {
                let inputs: Vec<u64> = (0..n as u64).map(|i| i * 100 + k).collect();
                let out = l.step(inputs);
                let want: Vec<u64> = (0..n as u64)
                    .map(|i| (1..=k).map(|kk| i * 100 + kk).sum())
                    .collect();
                assert_eq!(out, want, "n {n}, threads {threads}, step {k}");
            }
            assert_eq!(l.len(), n);
            assert_eq!(
                l.with(n - 1, |t| *t),
                Some((1..=50u64).sum::<u64>() + (n as u64 - 1) * 5000)
            );
            assert_eq!(l.with(n, |t| *t), None);
        }
    }

    /// Item `t` takes `t` × 0.3 ms, so threads done early take the others' items.
    fn slow(t: &mut (u64, u64), i: &u64) -> u64 {
        std::thread::sleep(std::time::Duration::from_micros(300 * t.0));
        t.1 += i;
        t.1
    }

    #[test]
    fn items_of_uneven_cost_are_stepped_once_each_whoever_claims_them() {
        for (n, threads) in [(2, 2), (5, 2), (7, 3)] {
            let l = Lockstep::new((0..n).map(|t| (t, 0)).collect(), threads, slow).unwrap();
            for k in 1..=20u64 {
                let out = l.step((0..n).map(|i| i + 1).collect());
                let want: Vec<u64> = (0..n).map(|i| k * (i + 1)).collect();
                assert_eq!(out, want, "n {n}, threads {threads}, step {k}");
            }
        }
    }

    #[test]
    fn a_step_with_missing_inputs_leaves_those_items_as_they_were() {
        let l = Lockstep::new(vec![0u64; 4], 2, add).unwrap();
        assert_eq!(l.step(vec![1, 2, 3]), vec![1, 2, 3]);
        assert_eq!(l.with(3, |t| *t), Some(0));
        assert_eq!(l.step(vec![1, 1, 1, 1]), vec![2, 3, 4, 1]);
    }

    #[test]
    fn a_worker_that_parked_wakes_for_the_next_step() {
        let l = Lockstep::new(vec![0u64; 2], 2, add).unwrap();
        l.step(vec![1, 1]);
        // Longer than the spin: the worker parks.
        std::thread::sleep(std::time::Duration::from_millis(20));
        assert_eq!(l.step(vec![1, 2]), vec![2, 3]);
    }
}
