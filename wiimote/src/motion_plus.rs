//! Wii MotionPlus: register addresses, identifiers, and the 6-byte frames.

/// Register written with 0x55 to initialise the inactive MotionPlus.
pub const INIT_ADDRESS: u32 = 0xA600F0;
/// Register whose write activates it (0x04 standalone, 0x05 Nunchuk passthrough).
pub const ACTIVATE_ADDRESS: u32 = 0xA600FE;
/// Register written with 0x55 to deactivate an active MotionPlus (it then
/// appears at 0xA6 again).
pub const DEACTIVATE_ADDRESS: u32 = 0xA400F0;
/// Identifier of an inactive MotionPlus.
pub const INACTIVE_ID_ADDRESS: u32 = 0xA600FA;
/// Identifier of the active extension (the MotionPlus once activated).
pub const ACTIVE_ID_ADDRESS: u32 = 0xA400FA;
/// The identifier an inactive MotionPlus answers with.
pub const INACTIVE_ID: [u8; 6] = [0x00, 0x00, 0xA6, 0x20, 0x00, 0x05];

/// How the MotionPlus is activated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionPlusMode {
    /// Gyro frames only (0x04).
    Standalone,
    /// Gyro frames interleaved with the Nunchuk plugged into it (0x05).
    NunchukPassthrough,
}

impl MotionPlusMode {
    /// The byte written to 0xA600FE.
    pub fn activation_byte(self) -> u8 {
        match self {
            Self::Standalone => 0x04,
            Self::NunchukPassthrough => 0x05,
        }
    }

    /// The identifier the active MotionPlus answers with at 0xA400FA.
    pub fn active_id(self) -> [u8; 6] {
        [0x00, 0x00, 0xA4, 0x20, self.activation_byte(), 0x05]
    }

    /// The mode an identifier read at 0x..FA stands for, if it is an active MotionPlus.
    pub fn from_active_id(id: &[u8]) -> Option<Self> {
        [Self::Standalone, Self::NunchukPassthrough].into_iter().find(|m| id == m.active_id())
    }
}

/// A decoded gyro frame, axes in the MotionPlus's order (yaw, roll, pitch).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GyroFrame {
    /// 14-bit readings: yaw, roll, pitch.
    pub raw: [u16; 3],
    /// Fast range per axis: yaw, roll, pitch.
    pub fast: [bool; 3],
    /// Something is plugged into the MotionPlus's own port.
    pub extension_connected: bool,
}

impl GyroFrame {
    /// Fast flags in the remote's axis order (x = pitch, y = roll, z = yaw).
    pub fn fast_xyz(&self) -> [bool; 3] {
        [self.fast[2], self.fast[1], self.fast[0]]
    }

    /// Encodes the frame (the emulator's side): 8 low bits of yaw, roll,
    /// pitch; then the high 6 bits of each in bits 7–2 with, for yaw the
    /// yaw-slow (1) and pitch-slow (0) bits, for roll the roll-slow (1) and
    /// extension (0) bits, for pitch the MotionPlus-data bit (1).
    pub fn encode(&self) -> [u8; 6] {
        let [y, r, p] = self.raw.map(|v| v & 0x3fff);
        let slow = self.fast.map(|f| u8::from(!f));
        [
            y as u8,
            r as u8,
            p as u8,
            (((y >> 8) as u8) << 2) | (slow[0] << 1) | slow[2],
            (((r >> 8) as u8) << 2) | (slow[1] << 1) | u8::from(self.extension_connected),
            (((p >> 8) as u8) << 2) | 0x02,
        ]
    }
}

/// What six extension bytes from an active MotionPlus hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// A gyro frame.
    Gyro(GyroFrame),
    /// Passthrough data of the extension plugged into the MotionPlus.
    Passthrough([u8; 6]),
    /// Not a valid frame (dropped and counted).
    Invalid,
}

/// Decodes six extension bytes from an active MotionPlus.
///
/// Invalid: fewer than 6 bytes, all 0x00 or all 0xFF (the port is not
/// ready), bit 0 of byte 5 set (always 0), or, in standalone mode, a frame
/// without the MotionPlus-data bit.
pub fn decode_frame(b: &[u8], mode: MotionPlusMode) -> Frame {
    let Some(b) = b.get(..6) else { return Frame::Invalid };
    if b.iter().all(|&x| x == 0xff) || b.iter().all(|&x| x == 0) || b[5] & 0x01 != 0 {
        return Frame::Invalid;
    }
    if b[5] & 0x02 == 0 {
        return match mode {
            MotionPlusMode::NunchukPassthrough => {
                let mut p = [0u8; 6];
                p.copy_from_slice(b);
                Frame::Passthrough(p)
            }
            MotionPlusMode::Standalone => Frame::Invalid,
        };
    }
    let hi = |x: u8| u16::from(x >> 2) << 8;
    Frame::Gyro(GyroFrame {
        raw: [hi(b[3]) | u16::from(b[0]), hi(b[4]) | u16::from(b[1]), hi(b[5]) | u16::from(b[2])],
        fast: [b[3] & 0x02 == 0, b[4] & 0x02 == 0, b[3] & 0x01 == 0],
        extension_connected: b[4] & 0x01 != 0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slow_frame_by_hand() {
        // From a converted BROAD recording: 7e 51 3a 7f 82 82.
        let Frame::Gyro(g) = decode_frame(&[0x7e, 0x51, 0x3a, 0x7f, 0x82, 0x82], MotionPlusMode::Standalone) else {
            panic!("not gyro")
        };
        // yaw = 0x7f>>2 = 0x1f → 0x1f7e; roll = 0x82>>2 = 0x20 → 0x2051; pitch 0x203a
        assert_eq!(g.raw, [0x1f7e, 0x2051, 0x203a]);
        assert_eq!(g.fast, [false, false, false]);
        assert!(!g.extension_connected);
    }

    #[test]
    fn fast_bits_per_axis() {
        // yaw fast (bit1 of b3 clear), pitch slow (bit0 of b3 set), roll fast (bit1 of b4 clear)
        let Frame::Gyro(g) = decode_frame(&[0, 0, 0, 0x01, 0x01, 0x02], MotionPlusMode::Standalone) else { panic!() };
        assert_eq!(g.fast, [true, true, false]);
        assert_eq!(g.fast_xyz(), [false, true, true]);
        assert!(g.extension_connected);
    }

    #[test]
    fn encode_decode_round_trip() {
        let g = GyroFrame { raw: [0x3fff, 0x0001, 0x2000], fast: [true, false, true], extension_connected: true };
        assert_eq!(decode_frame(&g.encode(), MotionPlusMode::Standalone), Frame::Gyro(g));
    }

    #[test]
    fn passthrough_bit() {
        let nunchuk = [0x80, 0x80, 0x80, 0x80, 0x81, 0x0c];
        assert_eq!(decode_frame(&nunchuk, MotionPlusMode::NunchukPassthrough), Frame::Passthrough(nunchuk));
        assert_eq!(decode_frame(&nunchuk, MotionPlusMode::Standalone), Frame::Invalid);
    }

    #[test]
    fn invalid_frames() {
        let m = MotionPlusMode::Standalone;
        assert_eq!(decode_frame(&[0xff; 6], m), Frame::Invalid);
        assert_eq!(decode_frame(&[0; 6], m), Frame::Invalid);
        assert_eq!(decode_frame(&[1, 2, 3, 4, 5, 0x03], m), Frame::Invalid);
        assert_eq!(decode_frame(&[1, 2, 3], m), Frame::Invalid);
    }

    #[test]
    fn identifiers() {
        assert_eq!(MotionPlusMode::from_active_id(&[0, 0, 0xA4, 0x20, 0x04, 0x05]), Some(MotionPlusMode::Standalone));
        assert_eq!(
            MotionPlusMode::from_active_id(&[0, 0, 0xA4, 0x20, 0x05, 0x05]),
            Some(MotionPlusMode::NunchukPassthrough)
        );
        assert_eq!(MotionPlusMode::from_active_id(&INACTIVE_ID), None);
    }
}
