//! Output reports (host → remote).

use super::id;

/// Which memory a read or write addresses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AddressSpace {
    /// The remote's EEPROM (calibration, Mii data).
    Eeprom,
    /// The control registers (extensions at 0xA4xxxx, MotionPlus at 0xA6xxxx, …).
    Register,
}

impl AddressSpace {
    fn flag(self) -> u8 {
        match self {
            Self::Eeprom => 0x00,
            Self::Register => 0x04,
        }
    }
}

/// An output report the driver sends.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputReport {
    /// 0x11: the four player LEDs (bit 0 = LED 1).
    Leds(u8),
    /// 0x12: data reporting mode; `continuous` sends reports even when nothing changed.
    ReportingMode {
        /// Send at the full rate, not only on change.
        continuous: bool,
        /// The data report id (0x30–0x3f).
        mode: u8,
    },
    /// 0x15: ask for a status report (0x20).
    StatusRequest,
    /// 0x16: write up to 16 bytes.
    WriteMemory {
        /// EEPROM or registers.
        space: AddressSpace,
        /// 24-bit address (registers: e.g. 0xA600FE).
        address: u32,
        /// 1 to 16 bytes.
        data: Vec<u8>,
    },
    /// 0x17: read `size` bytes; the answer arrives as 0x21 reports of up to 16 bytes.
    ReadMemory {
        /// EEPROM or registers.
        space: AddressSpace,
        /// 24-bit address.
        address: u32,
        /// Number of bytes.
        size: u16,
    },
}

impl OutputReport {
    /// The report id on the wire.
    pub fn id(&self) -> u8 {
        match self {
            Self::Leds(_) => id::LEDS,
            Self::ReportingMode { .. } => id::REPORTING_MODE,
            Self::StatusRequest => id::STATUS_REQUEST,
            Self::WriteMemory { .. } => id::WRITE_MEMORY,
            Self::ReadMemory { .. } => id::READ_MEMORY,
        }
    }

    /// Encodes the report, report id first, with the rumble bit set as given
    /// (the remote takes the rumble state from every output report).
    pub fn encode(&self, rumble: bool) -> Vec<u8> {
        let r = u8::from(rumble);
        match self {
            Self::Leds(leds) => vec![id::LEDS, ((leds & 0x0f) << 4) | r],
            Self::ReportingMode { continuous, mode } => {
                vec![id::REPORTING_MODE, if *continuous { 0x04 } else { 0 } | r, *mode]
            }
            Self::StatusRequest => vec![id::STATUS_REQUEST, r],
            Self::WriteMemory { space, address, data } => {
                let mut out = vec![0u8; 22];
                out[0] = id::WRITE_MEMORY;
                out[1] = space.flag() | r;
                out[2..5].copy_from_slice(&address_bytes(*address));
                let n = data.len().min(16);
                out[5] = n as u8;
                out[6..6 + n].copy_from_slice(&data[..n]);
                out
            }
            Self::ReadMemory { space, address, size } => {
                let mut out = vec![id::READ_MEMORY, space.flag() | r];
                out.extend_from_slice(&address_bytes(*address));
                out.extend_from_slice(&size.to_be_bytes());
                out
            }
        }
    }

    /// Decodes an output report (used by the emulator, which plays the remote's side).
    /// Returns `None` for anything that is not one of the reports above, well formed.
    pub fn decode(bytes: &[u8]) -> Option<(Self, bool)> {
        let (&rid, rest) = bytes.split_first()?;
        let flags = *rest.first()?;
        let rumble = flags & 1 != 0;
        let space = if flags & 0x04 != 0 { AddressSpace::Register } else { AddressSpace::Eeprom };
        let report = match rid {
            id::LEDS => Self::Leds(flags >> 4),
            id::REPORTING_MODE => Self::ReportingMode { continuous: flags & 0x04 != 0, mode: *rest.get(1)? },
            id::STATUS_REQUEST => Self::StatusRequest,
            id::WRITE_MEMORY if rest.len() >= 21 => {
                let n = usize::from(rest[4]).min(16);
                Self::WriteMemory { space, address: address_of(&rest[1..4]), data: rest[5..5 + n].to_vec() }
            }
            id::READ_MEMORY if rest.len() >= 6 => Self::ReadMemory {
                space,
                address: address_of(&rest[1..4]),
                size: u16::from_be_bytes([rest[4], rest[5]]),
            },
            _ => return None,
        };
        Some((report, rumble))
    }
}

fn address_bytes(address: u32) -> [u8; 3] {
    let b = address.to_be_bytes();
    [b[1], b[2], b[3]]
}

fn address_of(b: &[u8]) -> u32 {
    (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leds_and_rumble_bit() {
        assert_eq!(OutputReport::Leds(0b0001).encode(false), vec![0x11, 0x10]);
        assert_eq!(OutputReport::Leds(0b1001).encode(true), vec![0x11, 0x91]);
    }

    #[test]
    fn reporting_mode_continuous() {
        let r = OutputReport::ReportingMode { continuous: true, mode: 0x35 };
        assert_eq!(r.encode(false), vec![0x12, 0x04, 0x35]);
        assert_eq!(r.encode(true), vec![0x12, 0x05, 0x35]);
    }

    #[test]
    fn read_request_layout() {
        let r = OutputReport::ReadMemory { space: AddressSpace::Register, address: 0xA60020, size: 32 };
        assert_eq!(r.encode(true), vec![0x17, 0x05, 0xA6, 0x00, 0x20, 0x00, 0x20]);
        let e = OutputReport::ReadMemory { space: AddressSpace::Eeprom, address: 0x0016, size: 20 };
        assert_eq!(e.encode(false), vec![0x17, 0x00, 0x00, 0x00, 0x16, 0x00, 0x14]);
    }

    #[test]
    fn write_request_layout_and_round_trip() {
        let w = OutputReport::WriteMemory { space: AddressSpace::Register, address: 0xA600FE, data: vec![0x04] };
        let bytes = w.encode(false);
        assert_eq!(bytes.len(), 22);
        assert_eq!(&bytes[..7], &[0x16, 0x04, 0xA6, 0x00, 0xFE, 0x01, 0x04]);
        assert!(bytes[7..].iter().all(|&b| b == 0));
        assert_eq!(OutputReport::decode(&bytes), Some((w, false)));
    }

    #[test]
    fn decode_rejects_short_reports() {
        assert_eq!(OutputReport::decode(&[]), None);
        assert_eq!(OutputReport::decode(&[0x16, 0x04, 0xA6]), None);
        assert_eq!(OutputReport::decode(&[0x99, 0x00]), None);
    }
}
