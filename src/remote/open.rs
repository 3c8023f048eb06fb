//! Opening the remote the user asked for: a real one through hidapi, or the
//! emulated one.

use wiimote::emulator::{Emulator, EmulatorConfig, MotionSource, Pacing};
use wiimote::transport::hid::HidTransport;
use wiimote::{Config, Transport, Wiimote};

/// Why a remote could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// None found, no permission, or the HID layer failed.
    #[error(transparent)]
    Driver(#[from] wiimote::Error),
    /// The remote was found but its handshake failed.
    #[error("the Wii Remote at {path} did not complete its set-up: {source}")]
    SetUp {
        /// The remote's HID path.
        path: String,
        /// What the driver said.
        source: wiimote::Error,
    },
}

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
pub fn open_device(path: Option<&str>, config: Config) -> Result<OpenRemote, OpenError> {
    open_device_for(path, |_| config)
}

/// [`open_device`] with the driver's configuration chosen for the remote
/// found (by its label: a calibration belongs to one remote).
pub fn open_device_for(path: Option<&str>, config: impl FnOnce(&str) -> Config) -> Result<OpenRemote, OpenError> {
    let transport = HidTransport::open(path)?;
    let desc = transport.description().clone();
    let label = file_label(desc.serial.as_deref().unwrap_or(&desc.path));
    let remote = Wiimote::connect(Box::new(transport) as Box<dyn Transport>, config(&label))
        .map_err(|source| OpenError::SetUp { path: desc.path.clone(), source })?;
    Ok(OpenRemote { remote, label, product_id: desc.product_id })
}

/// The emulated remote's label.
pub const EMULATOR_LABEL: &str = "emulator";

/// Opens the emulated remote driven by `motion`.
pub fn open_emulator(
    config: EmulatorConfig,
    motion: impl MotionSource + 'static,
    pacing: Pacing,
    driver: Config,
) -> Result<OpenRemote, OpenError> {
    let product_id = config.product_id();
    let emulator = Emulator::new(config, motion).with_pacing(pacing);
    let remote = Wiimote::connect(Box::new(emulator) as Box<dyn Transport>, driver)?;
    Ok(OpenRemote { remote, label: EMULATOR_LABEL.into(), product_id })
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
    fn labels_are_file_names() {
        assert_eq!(file_label("00:1F:32:AA:BB:CC"), "00-1f-32-aa-bb-cc");
        assert_eq!(file_label("/dev/hidraw3"), "hidraw3");
        assert_eq!(file_label("///"), "wiimote");
    }
}
