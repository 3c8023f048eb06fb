//! Output reports at their own length.
//!
//! The report descriptor (xwiimote's `doc/rdesc.dump`) gives each output
//! report its size: 0x11 → 2 bytes with the id, 0x12 → 3, 0x15 → 2,
//! 0x16 → 22, 0x17 → 7. On Windows hidapi's `hid_write` pads every report to
//! the longest one (22 bytes), which the Microsoft Bluetooth stack rejects
//! for a Wii Remote (hidapi issue #155); Dolphin writes at the exact length
//! and pads only for the Toshiba stack. [`LengthPolicy`] writes at the exact
//! length first and falls back to the padded write, remembering which works.

use crate::protocol::MAX_REPORT_LEN;

/// The two ways a platform can put an output report on the wire.
pub trait ReportSink {
    /// Writes the report at exactly its length; `false` if the stack refused it.
    fn write_exact(&mut self, report: &[u8]) -> bool;
    /// Writes the report padded with zeros to `len` bytes; `false` on failure.
    fn write_padded(&mut self, report: &[u8], len: usize) -> bool;
}

/// Which write the stack takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthPolicy {
    /// Not known yet: exact first, then padded.
    Probe,
    /// The exact length works (Linux, macOS, Windows' Microsoft stack).
    Exact,
    /// Only the padded write works (Windows' Toshiba stack).
    Padded,
}

impl LengthPolicy {
    /// Writes `report` through `sink` by this policy, learning from the
    /// outcome; `false` if no way worked (the link is gone).
    pub fn write(&mut self, sink: &mut impl ReportSink, report: &[u8]) -> bool {
        match *self {
            Self::Exact => sink.write_exact(report),
            Self::Padded => sink.write_padded(report, MAX_REPORT_LEN),
            Self::Probe => {
                if sink.write_exact(report) {
                    *self = Self::Exact;
                    true
                } else if sink.write_padded(report, MAX_REPORT_LEN) {
                    *self = Self::Padded;
                    true
                } else {
                    false
                }
            }
        }
    }
}

/// The report padded with zeros to `len` bytes (never cut).
pub fn padded(report: &[u8], len: usize) -> Vec<u8> {
    let mut out = report.to_vec();
    if out.len() < len {
        out.resize(len, 0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stack that takes exact writes or only 22-byte ones.
    struct Stack {
        takes_exact: bool,
        up: bool,
        wire: Vec<Vec<u8>>,
    }

    impl ReportSink for Stack {
        fn write_exact(&mut self, report: &[u8]) -> bool {
            if self.up && self.takes_exact {
                self.wire.push(report.to_vec());
            }
            self.up && self.takes_exact
        }
        fn write_padded(&mut self, report: &[u8], len: usize) -> bool {
            if self.up {
                self.wire.push(padded(report, len));
            }
            self.up
        }
    }

    #[test]
    fn the_exact_length_first_and_kept() {
        let mut stack = Stack { takes_exact: true, up: true, wire: vec![] };
        let mut p = LengthPolicy::Probe;
        assert!(p.write(&mut stack, &[0x11, 0x10]));
        assert!(p.write(&mut stack, &[0x12, 0x04, 0x35]));
        assert_eq!(p, LengthPolicy::Exact);
        assert_eq!(stack.wire, vec![vec![0x11, 0x10], vec![0x12, 0x04, 0x35]]);
    }

    #[test]
    fn a_stack_that_refuses_it_gets_the_padded_write() {
        let mut stack = Stack { takes_exact: false, up: true, wire: vec![] };
        let mut p = LengthPolicy::Probe;
        assert!(p.write(&mut stack, &[0x15, 0x00]));
        assert_eq!(p, LengthPolicy::Padded);
        assert_eq!(stack.wire[0].len(), 22);
        assert_eq!(&stack.wire[0][..2], &[0x15, 0x00]);
        assert!(stack.wire[0][2..].iter().all(|&b| b == 0));
        stack.up = false;
        assert!(!p.write(&mut stack, &[0x15, 0x00]));
    }
}
