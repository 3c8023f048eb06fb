//! Input reports (remote → host).

use super::{RemoteError, buttons, id, mode};

/// Why an input report could not be decoded. The driver counts these and
/// skips the report; nothing here panics on any byte string.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// Zero bytes.
    #[error("empty report")]
    Empty,
    /// A report id this driver does not decode.
    #[error("unknown report id 0x{0:02x}")]
    Unknown(u8),
    /// Shorter than its id requires.
    #[error("report 0x{id:02x} has {len} bytes, needs {need}")]
    Truncated {
        /// The report id.
        id: u8,
        /// Bytes received, id included.
        len: usize,
        /// Bytes required, id included.
        need: usize,
    },
}

/// 0x20: status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StatusReport {
    /// Core buttons.
    pub buttons: u16,
    /// The battery is nearly empty.
    pub battery_low: bool,
    /// Something is plugged into the extension port (an active MotionPlus counts).
    pub extension: bool,
    /// The speaker is enabled.
    pub speaker: bool,
    /// The IR camera is enabled.
    pub ir: bool,
    /// The four LEDs, bit 0 = LED 1.
    pub leds: u8,
    /// Battery level, 0–255 (about 0xC8 when full).
    pub battery: u8,
}

/// 0x21: up to 16 bytes of a memory read, or an error code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadDataReport {
    /// Core buttons.
    pub buttons: u16,
    /// Valid bytes in `data`, 1–16.
    pub size: u8,
    /// The error code, if any.
    pub error: Option<RemoteError>,
    /// The low 16 bits of the address of `data[0]`.
    pub offset: u16,
    /// The data (only the first `size` bytes are meaningful).
    pub data: [u8; 16],
}

impl ReadDataReport {
    /// The meaningful bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.data[..usize::from(self.size).min(16)]
    }
}

/// 0x22: the result of an output report that asked for one (writes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AckReport {
    /// Core buttons.
    pub buttons: u16,
    /// The output report id acknowledged.
    pub report: u8,
    /// The error code, if any.
    pub error: Option<RemoteError>,
}

/// 0x30–0x3d: a data report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DataReport {
    /// The mode (report id).
    pub mode: u8,
    /// Core buttons (absent only in mode 0x3d).
    pub buttons: Option<u16>,
    /// Raw 10-bit accelerometer x, y, z (y and z have 9 significant bits).
    pub accel: Option<[u16; 3]>,
    /// Extension bytes (only the first `ext_len` are meaningful).
    pub ext: [u8; 21],
    /// Number of extension bytes in this mode.
    pub ext_len: u8,
}

impl DataReport {
    /// The extension bytes of this report.
    pub fn ext_bytes(&self) -> &[u8] {
        &self.ext[..usize::from(self.ext_len)]
    }
}

/// A decoded input report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputReport {
    /// 0x20.
    Status(StatusReport),
    /// 0x21.
    ReadData(ReadDataReport),
    /// 0x22.
    Ack(AckReport),
    /// 0x30–0x37, 0x3d.
    Data(DataReport),
}

/// Where a data mode keeps its parts: (total length with id, has accel,
/// extension offset in the payload, extension length).
pub(crate) fn data_layout(rid: u8) -> Option<(usize, bool, usize, usize)> {
    Some(match rid {
        mode::BUTTONS => (3, false, 0, 0),
        mode::BUTTONS_ACCEL => (6, true, 0, 0),
        mode::BUTTONS_EXT8 => (11, false, 2, 8),
        mode::BUTTONS_ACCEL_IR12 => (18, true, 0, 0),
        mode::BUTTONS_EXT19 => (22, false, 2, 19),
        mode::BUTTONS_ACCEL_EXT16 => (22, true, 5, 16),
        mode::BUTTONS_IR10_EXT9 => (22, false, 12, 9),
        mode::BUTTONS_ACCEL_IR10_EXT6 => (22, true, 15, 6),
        mode::EXT21 => (22, false, 0, 21),
        _ => return None,
    })
}

/// Length of a read-data report as the report descriptor gives it (id included).
pub const READ_DATA_LEN: usize = 22;
/// The part of a read-data report before its data: id, buttons, size and
/// error, address.
const READ_DATA_HEADER_LEN: usize = 6;

/// The minimum length (id included) of a report id, or `None` if unknown.
/// A read-data report (0x21) needs only its header: some third-party remotes
/// send it cut after its data, and the missing bytes read as zero.
pub fn report_len(rid: u8) -> Option<usize> {
    match rid {
        id::STATUS => Some(7),
        id::READ_DATA => Some(READ_DATA_HEADER_LEN),
        id::ACK => Some(5),
        other => data_layout(other).map(|l| l.0),
    }
}

/// Core buttons from the first two payload bytes.
fn core_buttons(b: &[u8]) -> u16 {
    u16::from_be_bytes([b[0], b[1]]) & buttons::MASK
}

/// The 10-bit accelerometer: bits 9–2 in three bytes, the low bits packed in
/// the button bytes (x: bits 6–5 of the first; y: bit 1 in bit 5 and z: bit 1
/// in bit 6 of the second; y and z have no bit 0).
fn accel(buttons: &[u8], a: &[u8]) -> [u16; 3] {
    let x = (u16::from(a[0]) << 2) | u16::from((buttons[0] >> 5) & 0x03);
    let y = (u16::from(a[1]) << 2) | u16::from((buttons[1] >> 4) & 0x02);
    let z = (u16::from(a[2]) << 2) | u16::from((buttons[1] >> 5) & 0x02);
    [x, y, z]
}

/// Encodes core buttons and a raw accelerometer reading into the five bytes
/// that follow a data report's id (the inverse of the decoding above; the
/// emulator uses it). Bit 0 of y and z is lost, as on the wire.
pub fn encode_core(buttons: u16, accel: [u16; 3]) -> [u8; 5] {
    let [x, y, z] = accel.map(|v| v.min(1023));
    let b = (buttons & buttons::MASK).to_be_bytes();
    [
        b[0] | (((x & 3) as u8) << 5),
        b[1] | ((((y >> 1) & 1) as u8) << 5) | ((((z >> 1) & 1) as u8) << 6),
        (x >> 2) as u8,
        (y >> 2) as u8,
        (z >> 2) as u8,
    ]
}

/// Decodes one input report, report id first.
pub fn decode_input(bytes: &[u8]) -> Result<InputReport, DecodeError> {
    let (&rid, p) = bytes.split_first().ok_or(DecodeError::Empty)?;
    let need = report_len(rid).ok_or(DecodeError::Unknown(rid))?;
    if bytes.len() < need {
        return Err(DecodeError::Truncated { id: rid, len: bytes.len(), need });
    }
    Ok(match rid {
        id::STATUS => InputReport::Status(StatusReport {
            buttons: core_buttons(p),
            battery_low: p[2] & 0x01 != 0,
            extension: p[2] & 0x02 != 0,
            speaker: p[2] & 0x04 != 0,
            ir: p[2] & 0x08 != 0,
            leds: p[2] >> 4,
            battery: p[5],
        }),
        id::READ_DATA => {
            let mut data = [0u8; 16];
            let sent = &p[5..p.len().min(READ_DATA_LEN - 1)];
            data[..sent.len()].copy_from_slice(sent);
            InputReport::ReadData(ReadDataReport {
                buttons: core_buttons(p),
                size: (p[2] >> 4) + 1,
                error: RemoteError::from_code(p[2] & 0x0f),
                offset: u16::from_be_bytes([p[3], p[4]]),
                data,
            })
        }
        id::ACK => {
            InputReport::Ack(AckReport { buttons: core_buttons(p), report: p[2], error: RemoteError::from_code(p[3]) })
        }
        _ => InputReport::Data(decode_data(rid, p)),
    })
}

fn decode_data(rid: u8, p: &[u8]) -> DataReport {
    // Layout exists: report_len() accepted the id and the length.
    let (_, has_accel, ext_off, ext_len) = data_layout(rid).unwrap_or((0, false, 0, 0));
    let has_buttons = rid != mode::EXT21;
    let mut ext = [0u8; 21];
    ext[..ext_len].copy_from_slice(&p[ext_off..ext_off + ext_len]);
    DataReport {
        mode: rid,
        buttons: has_buttons.then(|| core_buttons(p)),
        accel: has_accel.then(|| accel(&p[..2], &p[2..5])),
        ext,
        ext_len: ext_len as u8,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect()
    }

    #[test]
    fn status_report_fields() {
        // buttons A, flags: extension + LED 1, battery 0xb0
        let r = decode_input(&hex("20000812000000b0")[..7]).unwrap();
        let InputReport::Status(s) = r else { panic!("not status") };
        assert_eq!(s.buttons, buttons::A);
        assert!(s.extension && !s.battery_low && !s.speaker && !s.ir);
        assert_eq!(s.leds, 1);
        assert_eq!(s.battery, 0x00);
        let r = decode_input(&hex("200000020000b0")).unwrap();
        let InputReport::Status(s) = r else { panic!("not status") };
        assert_eq!(s.battery, 0xb0);
    }

    #[test]
    fn accelerometer_low_bits_are_packed_in_the_button_bytes() {
        // From a converted BROAD recording: buttons 0x60 0x40, accel 82 85 99.
        let r = decode_input(&hex("3560408285997e513a7f828200000000000000000000")).unwrap();
        let InputReport::Data(d) = r else { panic!("not data") };
        assert_eq!(d.buttons, Some(0));
        // x = 0x82<<2 | 3, y = 0x85<<2 | 0, z = 0x99<<2 | 2
        assert_eq!(d.accel, Some([0x20b, 0x214, 0x266]));
        assert_eq!(&d.ext_bytes()[..6], &hex("7e513a7f8282")[..]);
        assert_eq!(d.ext_len, 16);
    }

    #[test]
    fn every_packed_bit_lands_in_place() {
        // x LSBs 0b11 in byte 0 bits 6..5; y bit1 = byte1 bit5; z bit1 = byte1 bit6.
        let d = |b0: u8, b1: u8| match decode_input(&[0x31, b0, b1, 0, 0, 0]).unwrap() {
            InputReport::Data(d) => d.accel.unwrap(),
            _ => unreachable!(),
        };
        assert_eq!(d(0x20, 0), [1, 0, 0]);
        assert_eq!(d(0x40, 0), [2, 0, 0]);
        assert_eq!(d(0, 0x20), [0, 2, 0]);
        assert_eq!(d(0, 0x40), [0, 0, 2]);
        // Button bits do not leak into the accelerometer and vice versa.
        let InputReport::Data(r) = decode_input(&[0x31, 0x7f, 0xff, 0xff, 0xff, 0xff]).unwrap() else { unreachable!() };
        assert_eq!(r.buttons, Some(0x1f9f));
        assert_eq!(r.accel, Some([1023, 1022, 1022]));
    }

    #[test]
    fn encode_core_inverts_decoding() {
        for (buttons, accel) in [(0x1f9fu16, [1023u16, 1022, 1022]), (buttons::A, [513, 514, 517]), (0, [0, 0, 0])] {
            let mut b = vec![0x31];
            b.extend(encode_core(buttons, accel));
            let InputReport::Data(d) = decode_input(&b).unwrap() else { panic!() };
            assert_eq!(d.buttons, Some(buttons));
            assert_eq!(d.accel, Some([accel[0], accel[1] & !1, accel[2] & !1]));
        }
    }

    #[test]
    fn read_data_size_error_offset() {
        let mut b = vec![0x21, 0x00, 0x00, 0xf0, 0x00, 0x16];
        b.extend(0..16u8);
        let InputReport::ReadData(r) = decode_input(&b).unwrap() else { panic!() };
        assert_eq!((r.size, r.error, r.offset), (16, None, 0x0016));
        assert_eq!(r.bytes(), &(0..16u8).collect::<Vec<_>>()[..]);
        b[3] = 0x07;
        let InputReport::ReadData(r) = decode_input(&b).unwrap() else { panic!() };
        assert_eq!((r.size, r.error), (1, Some(RemoteError::Nack)));
        b[3] = 0x58;
        let InputReport::ReadData(r) = decode_input(&b).unwrap() else { panic!() };
        assert_eq!((r.size, r.error), (6, Some(RemoteError::BadAddress)));
    }

    #[test]
    fn short_read_data_replies_are_zero_filled() {
        // A third-party remote's answer to a 6-byte identifier read, cut after its data.
        let short = [0x21, 0x00, 0x00, 0x50, 0x00, 0xfa, 0x01, 0x00, 0xa6, 0x20, 0x00, 0x05];
        let InputReport::ReadData(r) = decode_input(&short).unwrap() else { panic!() };
        assert_eq!((r.size, r.error, r.offset), (6, None, 0x00fa));
        assert_eq!(r.bytes(), &short[6..]);
        assert_eq!(&r.data[6..], &[0; 10]);
        // Header only: data all zero; shorter than the header: truncated.
        let InputReport::ReadData(r) = decode_input(&short[..6]).unwrap() else { panic!() };
        assert_eq!(r.bytes(), &[0; 6]);
        assert_eq!(decode_input(&short[..5]), Err(DecodeError::Truncated { id: 0x21, len: 5, need: 6 }));
        // Longer than the descriptor says: the extra bytes are ignored.
        let mut long = short.to_vec();
        long.resize(30, 0xee);
        let InputReport::ReadData(r) = decode_input(&long).unwrap() else { panic!() };
        assert_eq!(r.data[15], 0xee);
    }

    #[test]
    fn ack_report() {
        let InputReport::Ack(a) = decode_input(&[0x22, 0, 0, 0x16, 0x04]).unwrap() else { panic!() };
        assert_eq!((a.report, a.error), (0x16, Some(RemoteError::Busy)));
    }

    #[test]
    fn every_data_mode_has_its_layout() {
        for (rid, len, accel, ext) in [
            (0x30u8, 3usize, false, 0usize),
            (0x31, 6, true, 0),
            (0x32, 11, false, 8),
            (0x35, 22, true, 16),
            (0x37, 22, true, 6),
            (0x3d, 22, false, 21),
        ] {
            let mut b = vec![0u8; len];
            b[0] = rid;
            let InputReport::Data(d) = decode_input(&b).unwrap() else { panic!() };
            assert_eq!(d.accel.is_some(), accel, "mode {rid:02x}");
            assert_eq!(usize::from(d.ext_len), ext, "mode {rid:02x}");
            assert_eq!(d.buttons.is_some(), rid != 0x3d);
            assert_eq!(decode_input(&b[..len - 1]), Err(DecodeError::Truncated { id: rid, len: len - 1, need: len }));
        }
        // 0x3d: the extension starts right after the id.
        let mut b = vec![0x3du8];
        b.extend(1..=21u8);
        let InputReport::Data(d) = decode_input(&b).unwrap() else { panic!() };
        assert_eq!(d.ext_bytes()[0], 1);
        // 0x37: extension after buttons, accel and 10 IR bytes.
        let mut b = vec![0x37u8];
        b.extend(1..=21u8);
        let InputReport::Data(d) = decode_input(&b).unwrap() else { panic!() };
        assert_eq!(d.ext_bytes(), &[16, 17, 18, 19, 20, 21]);
    }

    #[test]
    fn unknown_and_empty() {
        assert_eq!(decode_input(&[]), Err(DecodeError::Empty));
        assert_eq!(decode_input(&[0x3e; 22]), Err(DecodeError::Unknown(0x3e)));
        assert_eq!(decode_input(&[0x00]), Err(DecodeError::Unknown(0x00)));
    }
}
