//! Per-provider throughput control: a FIFO semaphore for requests in flight,
//! token buckets for requests- and tokens-per-minute, and a shared pause that a
//! 429 sets so that every request of the provider backs off, not just the one
//! that was refused.

use super::config::Limits;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tokio::time::{Instant, sleep, sleep_until};

/// The limiter of one provider; share it by reference (it is `Sync`).
#[derive(Debug)]
pub struct Limiter {
    slots: Arc<Semaphore>,
    concurrency: usize,
    requests: Option<Bucket>,
    tokens: Option<Bucket>,
    paused_until: Mutex<Option<Instant>>,
}

impl Limiter {
    pub fn new(limits: &Limits) -> Self {
        let concurrency = limits.concurrency.max(1);
        Limiter {
            slots: Arc::new(Semaphore::new(concurrency)),
            concurrency,
            requests: limits
                .requests_per_minute
                .map(|n| Bucket::per_minute(n as f64)),
            tokens: limits
                .tokens_per_minute
                .map(|n| Bucket::per_minute(n as f64)),
            paused_until: Mutex::new(None),
        }
    }

    /// Requests in flight at most.
    pub fn concurrency(&self) -> usize {
        self.concurrency
    }

    /// Waits for a slot, then for the rate limits and any 429 pause. Hold the
    /// permit while the request is on the wire; drop it before a retry wait.
    pub async fn acquire(&self, estimated_tokens: u64) -> OwnedSemaphorePermit {
        let permit = Arc::clone(&self.slots)
            .acquire_owned()
            .await
            .expect("the limiter's semaphore is never closed");
        loop {
            let until = *self.paused_until.lock().expect("pause lock");
            match until {
                Some(t) if t > Instant::now() => sleep_until(t).await,
                _ => break,
            }
        }
        if let Some(b) = &self.requests {
            b.take(1.0).await;
        }
        if let Some(b) = &self.tokens {
            b.take(estimated_tokens as f64).await;
        }
        permit
    }

    /// Pauses every request of this provider for `d` (a 429's `Retry-After`).
    pub fn pause_for(&self, d: Duration) {
        let until = Instant::now() + d;
        let mut p = self.paused_until.lock().expect("pause lock");
        if p.is_none_or(|old| old < until) {
            *p = Some(until);
        }
    }

    /// Charges tokens used beyond the estimate taken in [`Limiter::acquire`].
    pub fn charge_tokens(&self, extra: u64) {
        if let Some(b) = &self.tokens {
            b.charge(extra as f64);
        }
    }
}

/// A token bucket refilled continuously at `rate` per second, holding at most
/// one second's worth (at least one unit). A take waits until the bucket holds
/// the amount (or is full, for amounts above its capacity) and may leave it in
/// debt, so a large request delays the ones after it.
#[derive(Debug)]
struct Bucket {
    rate: f64,
    capacity: f64,
    state: Mutex<(f64, Instant)>,
}

impl Bucket {
    fn per_minute(n: f64) -> Self {
        let rate = n / 60.0;
        let capacity = rate.max(1.0);
        Bucket {
            rate,
            capacity,
            state: Mutex::new((capacity, Instant::now())),
        }
    }

    fn refill(&self, state: &mut (f64, Instant)) {
        let now = Instant::now();
        let gained = now.duration_since(state.1).as_secs_f64() * self.rate;
        state.0 = (state.0 + gained).min(self.capacity);
        state.1 = now;
    }

    async fn take(&self, amount: f64) {
        let need = amount.min(self.capacity);
        loop {
            let wait = {
                let mut s = self.state.lock().expect("bucket lock");
                self.refill(&mut s);
                if s.0 >= need {
                    s.0 -= amount;
                    return;
                }
                (need - s.0) / self.rate
            };
            sleep(Duration::from_secs_f64(wait)).await;
        }
    }

    fn charge(&self, amount: f64) {
        let mut s = self.state.lock().expect("bucket lock");
        self.refill(&mut s);
        s.0 -= amount;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(concurrency: usize, rpm: Option<u32>, tpm: Option<u64>) -> Limits {
        Limits {
            concurrency,
            requests_per_minute: rpm,
            tokens_per_minute: tpm,
        }
    }

    #[tokio::test(start_paused = true)]
    async fn requests_per_minute_spaces_requests() {
        let l = Limiter::new(&limits(100, Some(120), None));
        let start = Instant::now();
        for _ in 0..5 {
            drop(l.acquire(0).await);
        }
        // 2 per second, bucket of 2: two at once, then one every 0.5 s.
        assert_eq!(start.elapsed().as_millis(), 1500);
    }

    #[tokio::test(start_paused = true)]
    async fn tokens_per_minute_and_debt() {
        let l = Limiter::new(&limits(100, None, Some(6000)));
        let start = Instant::now();
        drop(l.acquire(100).await); // full bucket of 100
        l.charge_tokens(100); // the reply used 200
        drop(l.acquire(50).await); // debt of 100 + 50 wanted: 1.5 s
        assert_eq!(start.elapsed().as_millis(), 1500);
    }

    #[tokio::test(start_paused = true)]
    async fn pause_holds_everyone() {
        let l = Limiter::new(&limits(4, None, None));
        let start = Instant::now();
        l.pause_for(Duration::from_secs(3));
        l.pause_for(Duration::from_secs(1)); // a shorter pause does not shorten it
        drop(l.acquire(0).await);
        assert_eq!(start.elapsed().as_secs(), 3);
    }

    #[tokio::test]
    async fn concurrency_is_a_fifo_limit() {
        let l = Limiter::new(&limits(2, None, None));
        let a = l.acquire(0).await;
        let _b = l.acquire(0).await;
        assert_eq!(l.slots.available_permits(), 0);
        drop(a);
        let _c = l.acquire(0).await;
        assert_eq!(l.concurrency(), 2);
    }
}
