//! An RNG replaying given words, to check how many a call draws.

use core::convert::Infallible;
use rand_core::TryRng;

/// An RNG that returns the words it is given (a fuzz input's), in turn, and
/// counts how many it was asked for.
#[derive(Clone, Debug)]
pub struct FedRng {
    words: Vec<u64>,
    /// How many `u64` (or `u32`, or 8-byte chunks) were drawn.
    pub draws: usize,
}

impl FedRng {
    /// An RNG replaying `words` (zeros if empty).
    pub fn new(words: Vec<u64>) -> Self {
        FedRng { words, draws: 0 }
    }

    fn word(&mut self) -> u64 {
        let w = if self.words.is_empty() {
            0
        } else {
            self.words[self.draws % self.words.len()]
        };
        self.draws += 1;
        w
    }
}

impl TryRng for FedRng {
    type Error = Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok(self.word() as u32)
    }

    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.word())
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        for chunk in dst.chunks_mut(8) {
            let w = self.word().to_le_bytes();
            chunk.copy_from_slice(&w[..chunk.len()]);
        }
        Ok(())
    }
}
