//! End-to-end protection, in the spirit of AUTOSAR E2E profile 1.
//!
//! Every frame carries a 4-bit rolling counter (low nibble of byte 6) and a CRC-8
//! SAE J1850 (byte 7). The CRC covers the two big-endian bytes of the 11-bit ID and
//! data bytes 0..6, so a frame copied under another ID fails too. The counter lets a
//! receiver tell a fresh frame from a repeated (stale) one and count lost frames.

use crc::{CRC_8_SAE_J1850, Crc};

/// Byte that holds the counter in its low nibble.
pub const COUNTER_BYTE: usize = 6;
/// Byte that holds the CRC.
pub const CRC_BYTE: usize = 7;
/// The counter counts modulo this.
pub const COUNTER_MODULO: u8 = 16;
/// A counter jump larger than this (more than 2 frames lost in a row) is a broken
/// sequence rather than ordinary loss: with a 10 ms cycle it means ≥ 30 ms of silence.
pub const MAX_COUNTER_DELTA: u8 = 3;

/// A `static`, not a `const`: a `const` table would be copied (256 bytes) at every use.
static CRC8: Crc<u8> = Crc::<u8>::new(&CRC_8_SAE_J1850);

/// CRC-8 SAE J1850 of the ID bytes and payload bytes 0..6.
pub fn crc8(id: u16, data: &[u8; 8]) -> u8 {
    let mut digest = CRC8.digest();
    digest.update(&id.to_be_bytes());
    digest.update(&data[..CRC_BYTE]);
    digest.finalize()
}

/// Writes `counter` (mod 16) and the CRC into `data`.
pub fn seal(id: u16, data: &mut [u8; 8], counter: u8) {
    data[COUNTER_BYTE] = (data[COUNTER_BYTE] & 0xF0) | (counter % COUNTER_MODULO);
    data[CRC_BYTE] = crc8(id, data);
}

/// The rolling counter of a payload.
pub fn counter(data: &[u8; 8]) -> u8 {
    data[COUNTER_BYTE] & 0x0F
}

/// The CRC a payload carries does not match its content.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CrcMismatch {
    /// CRC computed over the frame.
    pub expected: u8,
    /// CRC the frame carries.
    pub actual: u8,
}

/// Checks the CRC of a payload received under `id`.
pub fn check_crc(id: u16, data: &[u8; 8]) -> Result<(), CrcMismatch> {
    let expected = crc8(id, data);
    let actual = data[CRC_BYTE];
    if expected == actual {
        Ok(())
    } else {
        Err(CrcMismatch { expected, actual })
    }
}

/// Transmit side: the next counter value of one message stream.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Sequencer {
    next: u8,
}

impl Sequencer {
    /// Returns the counter for the next frame and advances.
    pub fn next_counter(&mut self) -> u8 {
        let c = self.next;
        self.next = (self.next + 1) % COUNTER_MODULO;
        c
    }
}

/// What a received counter says about the stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sequence {
    /// The first frame seen on this stream (or the first after a reset).
    First,
    /// The next frame, with `lost` frames missing in between (0 = none).
    Fresh {
        /// Frames missing between the last one and this one.
        lost: u8,
    },
    /// The same counter as the last frame: a repeated or stale frame.
    Repeated,
    /// A jump larger than [`MAX_COUNTER_DELTA`]: the sequence broke and restarts here.
    Broken {
        /// Counter difference seen (mod 16).
        delta: u8,
    },
}

impl Sequence {
    /// Whether a receiver may act on the frame.
    pub fn is_fresh(self) -> bool {
        matches!(self, Self::First | Self::Fresh { .. })
    }
}

/// Receive side: tracks the counter of one message stream.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Freshness {
    last: Option<u8>,
}

impl Freshness {
    /// Classifies `counter` against the last one accepted, and remembers it unless it
    /// is a repeat.
    pub fn observe(&mut self, counter: u8) -> Sequence {
        let counter = counter % COUNTER_MODULO;
        let Some(last) = self.last else {
            self.last = Some(counter);
            return Sequence::First;
        };
        let delta = (counter + COUNTER_MODULO - last) % COUNTER_MODULO;
        match delta {
            0 => Sequence::Repeated,
            d if d <= MAX_COUNTER_DELTA => {
                self.last = Some(counter);
                Sequence::Fresh { lost: d - 1 }
            }
            d => {
                self.last = Some(counter);
                Sequence::Broken { delta: d }
            }
        }
    }

    /// Forgets the stream (after a timeout, the next frame counts as the first).
    pub fn reset(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_matches_the_published_check_value() {
        // CRC-8/SAE-J1850 of ASCII "123456789" is 0x4B (reveng.sourceforge.net catalogue).
        assert_eq!(CRC8.checksum(b"123456789"), 0x4B);
    }

    #[test]
    fn sealed_frame_passes_and_any_single_bit_flip_fails() {
        let mut data = [0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC, 0xD0, 0];
        seal(0x110, &mut data, 5);
        assert_eq!(counter(&data), 5);
        assert_eq!(check_crc(0x110, &data), Ok(()));
        assert!(
            check_crc(0x120, &data).is_err(),
            "same bytes under another ID must fail"
        );
        for bit in 0..64 {
            let mut bad = data;
            bad[bit / 8] ^= 1 << (bit % 8);
            assert!(
                check_crc(0x110, &bad).is_err(),
                "flip of bit {bit} went undetected"
            );
        }
    }

    #[test]
    fn counter_sequence_is_classified() {
        let mut f = Freshness::default();
        assert_eq!(f.observe(14), Sequence::First);
        assert_eq!(f.observe(15), Sequence::Fresh { lost: 0 });
        assert_eq!(f.observe(15), Sequence::Repeated);
        assert_eq!(
            f.observe(1),
            Sequence::Fresh { lost: 1 },
            "wraps 15 -> 1 past 0"
        );
        assert_eq!(f.observe(9), Sequence::Broken { delta: 8 });
        assert_eq!(f.observe(10), Sequence::Fresh { lost: 0 });
        f.reset();
        assert_eq!(f.observe(3), Sequence::First);
    }

    #[test]
    fn sequencer_wraps_modulo_16() {
        let mut s = Sequencer::default();
        let got: [u8; 18] = core::array::from_fn(|_| s.next_counter());
        for (i, c) in got.iter().enumerate() {
            assert_eq!(usize::from(*c), i % 16);
        }
    }
}
