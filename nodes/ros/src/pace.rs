//! Pacing of large messages. RustDDS drops fragments when large samples are written back to
//! back, so publishers of clouds and marker arrays wait a minimum interval between them.

use std::time::{Duration, Instant};

/// Spaces out publications of large messages.
#[derive(Debug, Clone)]
pub struct Pacer {
    interval: Duration,
    last: Option<Instant>,
}

impl Pacer {
    /// At most one large message per `interval`.
    pub fn new(interval: Duration) -> Self {
        Self {
            interval,
            last: None,
        }
    }

    /// The interval for a message of `bytes` bytes: ~2 ms per 100 kB, at least 1 ms.
    pub fn interval_for(bytes: usize) -> Duration {
        Duration::from_micros(1000 + (bytes as u64) / 50)
    }

    /// Waits (asynchronously) until the next publication is allowed, then records it.
    pub async fn wait(&mut self) {
        if let Some(last) = self.last {
            let next = last + self.interval;
            let now = Instant::now();
            if next > now {
                tokio::time::sleep(next - now).await;
            }
        }
        self.last = Some(Instant::now());
    }
}
