//! N items stepped together, once per call, on a few threads that stay awake between calls:
//! what the vector environment needs to go as fast as independent processes.
//!
//! A step of one twin is one control period, some 0.2 ms of physics; Python hands the next
//! batch of actions a few tens of microseconds after the last one returned. A general pool
//! (rayon) sends its workers to sleep within microseconds and pays a wake-up — a futex call
//! per worker, then a steal — on every step, and its caller thread only waits: measured on two
//! cores, two sub-environments gave 1.4× one environment where two processes give 1.8×.
//! Here the items are split once into contiguous chunks, one per thread; the calling thread
//! steps the first chunk itself, and each worker owns one of the others and spins for a short
//! while after each step before it parks, so a steady stream of steps never sleeps. Nothing is
//! shared between the chunks but an epoch counter and a count of finished chunks.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

/// How long a worker spins for the next step before it parks: longer than the Python side
/// takes between two steps, short enough that an idle vector env costs nothing noticeable.
const SPIN: Duration = Duration::from_micros(300);

/// One thread's share: its items, this step's inputs and outputs.
struct Chunk<T, I, O> {
    items: Vec<T>,
    inputs: Vec<I>,
    outputs: Vec<O>,
}

/// What the threads share.
struct Shared<T, I, O> {
    chunks: Vec<Mutex<Chunk<T, I, O>>>,
    /// Bumped once per step; a worker runs its chunk when it sees a new value.
    epoch: AtomicU64,
    /// Workers done with this epoch's chunk.
    done: AtomicUsize,
    stop: AtomicBool,
    step: fn(&mut T, &I) -> O,
}

impl<T, I, O> Shared<T, I, O> {
    fn run_chunk(&self, c: usize) {
        let mut chunk = lock(&self.chunks[c]);
        let Chunk {
            items,
            inputs,
            outputs,
        } = &mut *chunk;
        outputs.clear();
        outputs.extend(
            items
                .iter_mut()
                .zip(inputs.iter())
                .map(|(t, i)| (self.step)(t, i)),
        );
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
            chunks.push(Mutex::new(Chunk {
                items: items.by_ref().take(len).collect(),
                inputs: Vec::with_capacity(len),
                outputs: Vec::with_capacity(len),
            }));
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

    /// Item `i`, for a call of its own (a reset, a read); `None` past the end.
    pub fn with<R>(&self, i: usize, f: impl FnOnce(&mut T) -> R) -> Option<R> {
        let &(c, j) = self.place.get(i)?;
        let mut chunk = lock(&self.shared.chunks[c]);
        chunk.items.get_mut(j).map(f)
    }

    /// Steps item `i` with `inputs[i]`, every item at once; the outputs in item order.
    /// `inputs` must hold one input per item (extra ones are ignored, missing ones leave
    /// their items out of the step).
    pub fn step(&self, inputs: Vec<I>) -> Vec<O> {
        let s = &*self.shared;
        let mut inputs = inputs.into_iter();
        for chunk in &s.chunks {
            let mut chunk = lock(chunk);
            let len = chunk.items.len();
            chunk.inputs.clear();
            chunk.inputs.extend(inputs.by_ref().take(len));
        }
        s.done.store(0, Ordering::Relaxed);
        s.epoch.fetch_add(1, Ordering::Release);
        for w in &self.workers {
            // Cheap when the worker spins (no system call); wakes it when it parked.
            w.thread().unpark();
        }
        s.run_chunk(0);
        let workers = self.workers.len();
        while s.done.load(Ordering::Acquire) < workers {
            std::hint::spin_loop();
        }
        let mut out = Vec::with_capacity(self.place.len());
        for chunk in &s.chunks {
            out.append(&mut lock(chunk).outputs);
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
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(64) || started.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                // The caller unparks after bumping the epoch, so a step posted between the
                // check above and this park returns at once.
                thread::park();
            }
        }
        // A panicking step must still count as done, or the caller would wait for ever.
        struct Done<'a>(&'a AtomicUsize);
        impl Drop for Done<'_> {
            fn drop(&mut self) {
                self.0.fetch_add(1, Ordering::Release);
            }
        }
        let _done = Done(&s.done);
        s.run_chunk(c);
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

    #[test]
    fn a_worker_that_parked_wakes_for_the_next_step() {
        let l = Lockstep::new(vec![0u64; 2], 2, add).unwrap();
        l.step(vec![1, 1]);
        // Longer than the spin: the worker parks.
        std::thread::sleep(std::time::Duration::from_millis(20));
        assert_eq!(l.step(vec![1, 2]), vec![2, 3]);
    }
}
