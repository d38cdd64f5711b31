//! A ChaCha8 stream's state as plain numbers, for checkpoints: its seed,
//! stream and word position restore it exactly.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A [`ChaCha8Rng`]'s whole state. The 256-bit seed and the 128-bit word
/// position are written as hexadecimal strings (JSON numbers lose bits past
/// 2^53).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    /// The seed, 64 hex digits.
    pub seed: String,
    /// The stream number.
    pub stream: u64,
    /// The word position, hex.
    pub word_pos: String,
}

impl RngState {
    /// The state of `rng`.
    pub fn of(rng: &ChaCha8Rng) -> Self {
        Self {
            seed: rng.get_seed().iter().map(|b| format!("{b:02x}")).collect(),
            stream: rng.get_stream(),
            word_pos: format!("{:x}", rng.get_word_pos()),
        }
    }

    /// The generator in this state; `None` when a field is not what
    /// [`RngState::of`] writes.
    pub fn try_rng(&self) -> Option<ChaCha8Rng> {
        if self.seed.len() != 64 || !self.seed.is_ascii() {
            return None;
        }
        let mut seed = [0u8; 32];
        for (i, b) in seed.iter_mut().enumerate() {
            *b = u8::from_str_radix(&self.seed[2 * i..2 * i + 2], 16).ok()?;
        }
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(u128::from_str_radix(&self.word_pos, 16).ok()?);
        Some(rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn a_restored_stream_goes_on_where_it_was() {
        let mut a = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..13 {
            let _: u64 = a.random();
        }
        let s = RngState::of(&a);
        let json = serde_json::to_string(&s).unwrap();
        let mut b = serde_json::from_str::<RngState>(&json)
            .unwrap()
            .try_rng()
            .unwrap();
        let xs: Vec<u32> = (0..5).map(|_| a.random()).collect();
        let ys: Vec<u32> = (0..5).map(|_| b.random()).collect();
        assert_eq!(xs, ys);
        assert!(
            RngState {
                seed: "zz".into(),
                ..s
            }
            .try_rng()
            .is_none()
        );
    }
}
