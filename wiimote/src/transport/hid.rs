//! The `hidapi` transport: a real Wii Remote over Bluetooth HID.
//!
//! On Linux this uses hidapi's pure-Rust hidraw backend, so nothing but
//! `cargo build` is needed; on Windows and macOS the usual native backends.
//! Output reports go out at their own length ([`super::write`]): on Windows
//! through a second handle on the device path written with `WriteFile` (what
//! `std::fs::File` does), with hidapi's padded write as the fallback.

use std::io::Write as _;
use std::time::Duration;

use hidapi::{HidApi, HidDevice, HidError};

use super::Transport;
use super::write::{LengthPolicy, ReportSink, padded};
use crate::protocol::{PRODUCT_RVL_CNT_01, PRODUCT_RVL_CNT_01_TR, VENDOR_ID};
use crate::{Error, Result};

/// A connected remote as the HID layer lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceDescription {
    /// Platform path (on Linux `/dev/hidrawN`).
    pub path: String,
    /// 0x0306 or 0x0330.
    pub product_id: u16,
    /// The product string, or the model name when the device gives none.
    pub product: String,
    /// The serial number (on Bluetooth, usually the remote's address), if any.
    pub serial: Option<String>,
}

impl DeviceDescription {
    /// The model name for a product id.
    pub fn model(product_id: u16) -> &'static str {
        match product_id {
            PRODUCT_RVL_CNT_01_TR => "Nintendo RVL-CNT-01-TR",
            _ => "Nintendo RVL-CNT-01",
        }
    }
}

/// Whether a device is a Wii Remote: Nintendo's vendor id, product 0x0306
/// or 0x0330, and not one of the devices that share those ids under another
/// name (the Wii U Pro Controller, "RVL-CNT-01-UC", on 0x0330; the Balance
/// Board, "RVL-WBC-01", on 0x0306).
pub fn is_wii_remote(vendor_id: u16, product_id: u16, product: Option<&str>) -> bool {
    let other = product.is_some_and(|name| {
        let name = name.to_ascii_uppercase();
        name.contains("-UC") || name.contains("WBC") || name.contains("PRO CONTROLLER") || name.contains("BALANCE")
    });
    vendor_id == VENDOR_ID && (product_id == PRODUCT_RVL_CNT_01 || product_id == PRODUCT_RVL_CNT_01_TR) && !other
}

fn hid_error(e: HidError) -> Error {
    Error::Hid { context: "listing devices".into(), source: Box::new(e) }
}

/// A read or write error: the remote gone (the OS says the device is no
/// longer there) is [`Error::Disconnected`]; anything else keeps what the HID
/// layer said.
fn transfer_error(context: &str, e: HidError) -> Error {
    let lower = e.to_string().to_lowercase();
    let gone = [
        "no such device",
        "os error 19",
        "os error 5",
        "input/output error",
        "not connected",
        "not configured",
        "1167",
    ];
    if gone.iter().any(|g| lower.contains(g)) {
        Error::Disconnected
    } else {
        Error::Hid { context: context.into(), source: Box::new(e) }
    }
}

/// Lists the connected Wii Remotes.
pub fn list_devices() -> Result<Vec<DeviceDescription>> {
    let api = HidApi::new().map_err(hid_error)?;
    let mut out: Vec<DeviceDescription> = api
        .device_list()
        .filter(|d| is_wii_remote(d.vendor_id(), d.product_id(), d.product_string()))
        .map(|d| DeviceDescription {
            path: d.path().to_string_lossy().into_owned(),
            product_id: d.product_id(),
            product: d
                .product_string()
                .filter(|s| !s.is_empty())
                .map_or_else(|| DeviceDescription::model(d.product_id()).to_string(), str::to_string),
            serial: d.serial_number().filter(|s| !s.is_empty()).map(str::to_string),
        })
        .collect();
    out.sort_by(|a, b| a.path.cmp(&b.path));
    out.dedup_by(|a, b| a.path == b.path);
    Ok(out)
}

/// A remote opened through hidapi.
pub struct HidTransport {
    device: HidDevice,
    description: DeviceDescription,
    exact: Option<std::fs::File>,
    policy: LengthPolicy,
    notices: Vec<String>,
}

impl HidTransport {
    /// Opens the remote at `path`, or the first one found.
    pub fn open(path: Option<&str>) -> Result<Self> {
        let devices = list_devices()?;
        let description = match path {
            Some(p) => devices.into_iter().find(|d| d.path == p).unwrap_or(DeviceDescription {
                path: p.to_string(),
                product_id: PRODUCT_RVL_CNT_01,
                product: DeviceDescription::model(PRODUCT_RVL_CNT_01).to_string(),
                serial: None,
            }),
            None => devices.into_iter().next().ok_or(Error::NoDevice)?,
        };
        let device = open_hid(&description.path)?;
        let exact = exact_writer(&description.path);
        let notices = kernel_notices(&description.path);
        Ok(Self { device, description, exact, policy: LengthPolicy::Probe, notices })
    }

    /// The remote this transport had, found again: by its serial number
    /// (its Bluetooth address), else by its path.
    fn find_again(&self) -> Option<DeviceDescription> {
        let devices = list_devices().ok()?;
        let same = |d: &DeviceDescription| match &self.description.serial {
            Some(serial) => d.serial.as_ref() == Some(serial),
            None => d.path == self.description.path,
        };
        devices.into_iter().find(same)
    }

    /// What was opened.
    pub fn description(&self) -> &DeviceDescription {
        &self.description
    }
}

fn open_hid(path: &str) -> Result<HidDevice> {
    let api = HidApi::new().map_err(hid_error)?;
    let c_path = std::ffi::CString::new(path).map_err(|_| Error::InvalidPath { path: path.to_string() })?;
    api.open_path(&c_path).map_err(|e| open_error(path, e))
}

/// On Windows a second handle on the device, for writes at the exact length.
fn exact_writer(path: &str) -> Option<std::fs::File> {
    if cfg!(windows) { std::fs::OpenOptions::new().write(true).open(path).ok() } else { None }
}

/// On Linux, whether the kernel's hid-wiimote is bound to the remote.
fn kernel_notices(path: &str) -> Vec<String> {
    if cfg!(target_os = "linux") {
        super::kernel::kernel_driver_notice(std::path::Path::new("/sys"), path).into_iter().collect()
    } else {
        Vec::new()
    }
}

/// The two write paths of an opened remote.
struct Sink<'a> {
    device: &'a HidDevice,
    exact: Option<&'a mut std::fs::File>,
    /// The HID layer's last write error.
    failed: Option<HidError>,
}

impl ReportSink for Sink<'_> {
    fn write_exact(&mut self, report: &[u8]) -> bool {
        match self.exact.as_mut() {
            // Windows: WriteFile at the report's length.
            Some(file) => file.write(report).is_ok_and(|n| n == report.len()),
            // Elsewhere hidapi writes at the given length (hidraw, IOHIDDeviceSetReport).
            None if !cfg!(windows) => self.keep(self.device.write(report)),
            None => false,
        }
    }

    fn write_padded(&mut self, report: &[u8], len: usize) -> bool {
        let written = self.device.write(&padded(report, len));
        self.keep(written)
    }
}

impl Sink<'_> {
    /// Whether a write went through; its error kept otherwise.
    fn keep(&mut self, written: std::result::Result<usize, HidError>) -> bool {
        match written {
            Ok(_) => true,
            Err(e) => {
                self.failed = Some(e);
                false
            }
        }
    }
}

fn open_error(path: &str, e: HidError) -> Error {
    let text = e.to_string();
    let lower = text.to_lowercase();
    if lower.contains("permission denied") || lower.contains("os error 13") || lower.contains("access denied") {
        Error::PermissionDenied { path: path.to_string() }
    } else if lower.contains("no such file") || lower.contains("os error 2") {
        Error::NoDevice
    } else {
        Error::Hid { context: format!("opening {path}"), source: Box::new(e) }
    }
}

impl Transport for HidTransport {
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize> {
        let ms = i32::try_from(timeout.as_millis()).unwrap_or(i32::MAX);
        self.device.read_timeout(buf, ms).map_err(|e| transfer_error("reading", e))
    }

    fn write(&mut self, report: &[u8]) -> Result<()> {
        let mut sink = Sink { device: &self.device, exact: self.exact.as_mut(), failed: None };
        if self.policy.write(&mut sink, report) {
            Ok(())
        } else {
            Err(sink.failed.map_or(Error::Disconnected, |e| transfer_error("writing", e)))
        }
    }

    fn reopen(&mut self, wait: Duration) -> Result<()> {
        let found = self.find_again().and_then(|d| open_hid(&d.path).ok().map(|dev| (d, dev)));
        let Some((description, device)) = found else {
            std::thread::sleep(wait);
            return Err(Error::Disconnected);
        };
        self.exact = exact_writer(&description.path);
        self.notices = kernel_notices(&description.path);
        self.policy = LengthPolicy::Probe;
        self.description = description;
        self.device = device;
        Ok(())
    }

    fn take_notices(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notices)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recognises_both_models_only() {
        assert!(is_wii_remote(0x057e, 0x0306, Some("Nintendo RVL-CNT-01")));
        assert!(is_wii_remote(0x057e, 0x0330, Some("Nintendo RVL-CNT-01-TR")));
        assert!(is_wii_remote(0x057e, 0x0330, None));
        assert!(!is_wii_remote(0x057e, 0x2009, None));
        assert!(!is_wii_remote(0x046d, 0x0306, None));
        // Same product ids, other devices.
        assert!(!is_wii_remote(0x057e, 0x0330, Some("Nintendo RVL-CNT-01-UC")));
        assert!(!is_wii_remote(0x057e, 0x0306, Some("Nintendo RVL-WBC-01")));
        assert_eq!(DeviceDescription::model(0x0330), "Nintendo RVL-CNT-01-TR");
    }

    #[test]
    fn a_device_gone_is_a_disconnect_and_other_errors_keep_what_the_hid_layer_said() {
        let gone = transfer_error("reading", HidError::HidApiError { message: "No such device (os error 19)".into() });
        assert!(matches!(gone, Error::Disconnected));
        let other =
            transfer_error("writing", HidError::HidApiError { message: "Resource temporarily unavailable".into() });
        assert!(matches!(&other, Error::Hid { context, .. } if context == "writing"), "{other:?}");
        assert!(std::error::Error::source(&other).is_some_and(|s| s.to_string().contains("temporarily")));
    }

    #[test]
    fn open_errors_are_one_clear_sentence() {
        let e = open_error("/dev/hidraw3", HidError::HidApiError { message: "Permission denied (os error 13)".into() });
        assert!(matches!(e, Error::PermissionDenied { .. }));
        assert!(e.to_string().contains("udev rule"));
        let e = open_error("/dev/hidraw3", HidError::HidApiError { message: "No such file or directory".into() });
        assert!(matches!(e, Error::NoDevice));
    }
}
