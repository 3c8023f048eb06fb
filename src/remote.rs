//! Opening the remote the user asked for: a real one through hidapi, or the
//! emulated one.

use anyhow::{Context, Result};
use wiimote::emulator::{Emulator, EmulatorConfig, MotionSource, Pacing, RemoteModel};
use wiimote::transport::hid::HidTransport;
use wiimote::{Config, Transport, Wiimote};

/// A connected remote behind the transport trait, and a name for files.
pub struct OpenRemote {
    /// The driver.
    pub remote: Wiimote<Box<dyn Transport>>,
    /// A file-name-safe label: the serial number, the path, or `emulator`.
    pub label: String,
    /// The product id.
    pub product_id: u16,
}

/// Opens a real remote (`path`, or the first one found) and runs the handshake.
pub fn open_device(path: Option<&str>, config: Config) -> Result<OpenRemote> {
    let transport = HidTransport::open(path)?;
    let desc = transport.description().clone();
    let label = file_label(desc.serial.as_deref().unwrap_or(&desc.path));
    let remote = Wiimote::connect(Box::new(transport) as Box<dyn Transport>, config)
        .with_context(|| format!("the Wii Remote at {} did not complete its set-up", desc.path))?;
    Ok(OpenRemote { remote, label, product_id: desc.product_id })
}

/// Opens the emulated remote driven by `motion`.
pub fn open_emulator(
    config: EmulatorConfig,
    motion: impl MotionSource + 'static,
    pacing: Pacing,
    driver: Config,
) -> Result<OpenRemote> {
    let product_id = config.product_id();
    let emulator = Emulator::new(config, motion).with_pacing(pacing);
    let remote = Wiimote::connect(Box::new(emulator) as Box<dyn Transport>, driver)?;
    Ok(OpenRemote { remote, label: "emulator".into(), product_id })
}

/// `--remote-model`: which remote the emulator is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum RemoteModelArg {
    /// The original Wii Remote with a MotionPlus accessory (product 0x0306).
    #[default]
    #[value(name = "rvl-cnt-01")]
    RvlCnt01,
    /// The Wii Remote Plus, MotionPlus built in (product 0x0330).
    #[value(name = "rvl-cnt-01-tr")]
    RvlCnt01Tr,
}

impl From<RemoteModelArg> for RemoteModel {
    fn from(m: RemoteModelArg) -> Self {
        match m {
            RemoteModelArg::RvlCnt01 => Self::RvlCnt01,
            RemoteModelArg::RvlCnt01Tr => Self::RvlCnt01Tr,
        }
    }
}

/// A number of seconds on the command line: finite and not negative.
pub fn parse_seconds(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s} is not a number of seconds (0 or more)")),
    }
}

/// Turns a serial number or path into a file name: letters, digits, `-`, `_`.
pub fn file_label(s: &str) -> String {
    let cleaned: String = s
        .trim_start_matches("/dev/")
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '_' { c.to_ascii_lowercase() } else { '-' })
        .collect();
    let cleaned = cleaned.trim_matches('-').to_string();
    if cleaned.is_empty() { "wiimote".into() } else { cleaned }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_and_models() {
        assert_eq!(parse_seconds("30"), Ok(30.0));
        assert_eq!(parse_seconds("0"), Ok(0.0));
        assert!(parse_seconds("-1").is_err() && parse_seconds("inf").is_err() && parse_seconds("x").is_err());
        assert_eq!(RemoteModel::from(RemoteModelArg::RvlCnt01Tr).product_id(), 0x0330);
        assert_eq!(RemoteModel::from(RemoteModelArg::default()).product_id(), 0x0306);
    }

    #[test]
    fn labels_are_file_names() {
        assert_eq!(file_label("00:1F:32:AA:BB:CC"), "00-1f-32-aa-bb-cc");
        assert_eq!(file_label("/dev/hidraw3"), "hidraw3");
        assert_eq!(file_label("///"), "wiimote");
    }
}
