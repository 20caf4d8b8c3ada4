//! A seeded random mix of faults for the loopback test server: each request
//! that no rule or script decides draws its behaviour (a 500, a 429 with
//! `Retry-After`, a hang until the client times out, a truncated body, a
//! dropped connection, or the normal echo) from fixed probabilities, and the
//! server counts what it handed out. The soak test drives thousands of
//! requests through it.
//!
//! A streamed request (`"stream": true`) gets each fault's stream form
//! ([`for_stream`]): a truncated body becomes a stream dropped after three
//! chunks, a hang a stream stalled after its first chunk.

use super::mock_server::Behavior;
use std::sync::atomic::{AtomicU64, Ordering};

/// The probabilities of each fault (the rest is a normal answer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chaos {
    pub seed: u64,
    pub server_error: f64,
    pub rate_limited: f64,
    /// The `Retry-After` value of the 429s, in seconds.
    pub retry_after_secs: u32,
    pub hang: f64,
    pub truncated: f64,
    pub dropped: f64,
}

/// What the server handed out under a [`Chaos`] mix, by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultCounts {
    pub echo: u64,
    pub server_error: u64,
    pub rate_limited: u64,
    pub hang: u64,
    pub truncated: u64,
    pub dropped: u64,
}

/// A [`Chaos`] mix with its draw counter and tallies.
pub(super) struct ChaosState {
    chaos: Chaos,
    draws: AtomicU64,
    tallies: [AtomicU64; 6],
}

impl ChaosState {
    pub(super) fn new(chaos: Chaos) -> ChaosState {
        ChaosState {
            chaos,
            draws: AtomicU64::new(0),
            tallies: Default::default(),
        }
    }

    /// The behaviour of the next undecided request.
    pub(super) fn draw(&self) -> Behavior {
        let n = self.draws.fetch_add(1, Ordering::SeqCst);
        let u = unit(splitmix64(
            self.chaos.seed ^ n.wrapping_mul(0x9E37_79B9_7F4A_7C15),
        ));
        let c = &self.chaos;
        let kinds = [
            (c.server_error, 1),
            (c.rate_limited, 2),
            (c.hang, 3),
            (c.truncated, 4),
            (c.dropped, 5),
        ];
        let mut edge = 0.0;
        let mut kind = 0;
        for (p, k) in kinds {
            edge += p;
            if u < edge {
                kind = k;
                break;
            }
        }
        self.tallies[kind].fetch_add(1, Ordering::SeqCst);
        match kind {
            1 => Behavior::status(500),
            2 => Behavior::rate_limited(&c.retry_after_secs.to_string()),
            3 => Behavior::Hang,
            4 => Behavior::Truncated,
            5 => Behavior::Dropped,
            _ => Behavior::Echo,
        }
    }

    pub(super) fn counts(&self) -> FaultCounts {
        let t = |i: usize| self.tallies[i].load(Ordering::SeqCst);
        FaultCounts {
            echo: t(0),
            server_error: t(1),
            rate_limited: t(2),
            hang: t(3),
            truncated: t(4),
            dropped: t(5),
        }
    }
}

/// The form of `behavior` for a streamed request: the faults of a body cut
/// short or never finished happen mid-stream instead.
pub fn for_stream(behavior: Behavior) -> Behavior {
    match behavior {
        Behavior::Truncated => Behavior::StreamDropped { after: 3 },
        Behavior::Hang => Behavior::StreamStalled { after: 1 },
        other => other,
    }
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform draw in [0, 1) from the top 53 bits.
fn unit(x: u64) -> f64 {
    (x >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mix_follows_its_probabilities() {
        let s = ChaosState::new(Chaos {
            seed: 7,
            server_error: 0.05,
            rate_limited: 0.05,
            retry_after_secs: 1,
            hang: 0.02,
            truncated: 0.01,
            dropped: 0.01,
        });
        let n = 100_000;
        for _ in 0..n {
            s.draw();
        }
        let c = s.counts();
        let share = |k: u64| k as f64 / n as f64;
        assert!((share(c.server_error) - 0.05).abs() < 0.005, "{c:?}");
        assert!((share(c.rate_limited) - 0.05).abs() < 0.005, "{c:?}");
        assert!((share(c.hang) - 0.02).abs() < 0.003, "{c:?}");
        assert!((share(c.truncated) - 0.01).abs() < 0.002, "{c:?}");
        assert!((share(c.dropped) - 0.01).abs() < 0.002, "{c:?}");
        assert_eq!(
            c.echo + c.server_error + c.rate_limited + c.hang + c.truncated + c.dropped,
            n as u64
        );
    }
}
