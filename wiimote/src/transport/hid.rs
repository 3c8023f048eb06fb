//! The `hidapi` transport: a real Wii Remote over Bluetooth HID.
//!
//! On Linux this uses hidapi's pure-Rust hidraw backend, so nothing but
//! `cargo build` is needed; on Windows and macOS the usual native backends.

use std::time::Duration;

use hidapi::{HidApi, HidDevice, HidError};

use super::Transport;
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

/// Whether a vendor/product pair is a Wii Remote.
pub fn is_wii_remote(vendor_id: u16, product_id: u16) -> bool {
    vendor_id == VENDOR_ID && (product_id == PRODUCT_RVL_CNT_01 || product_id == PRODUCT_RVL_CNT_01_TR)
}

fn hid_error(e: HidError) -> Error {
    Error::Hid(e.to_string())
}

/// Lists the connected Wii Remotes.
pub fn list_devices() -> Result<Vec<DeviceDescription>> {
    let api = HidApi::new().map_err(hid_error)?;
    let mut out: Vec<DeviceDescription> = api
        .device_list()
        .filter(|d| is_wii_remote(d.vendor_id(), d.product_id()))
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
        let api = HidApi::new().map_err(hid_error)?;
        let c_path = std::ffi::CString::new(description.path.clone())
            .map_err(|_| Error::Hid(format!("invalid device path {:?}", description.path)))?;
        let device = api.open_path(&c_path).map_err(|e| open_error(&description.path, e))?;
        Ok(Self { device, description })
    }

    /// What was opened.
    pub fn description(&self) -> &DeviceDescription {
        &self.description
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
        Error::Hid(format!("could not open {path}: {text}"))
    }
}

impl Transport for HidTransport {
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize> {
        let ms = i32::try_from(timeout.as_millis()).unwrap_or(i32::MAX);
        self.device.read_timeout(buf, ms).map_err(|_| Error::Disconnected)
    }

    fn write(&mut self, report: &[u8]) -> Result<()> {
        self.device.write(report).map(|_| ()).map_err(|_| Error::Disconnected)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recognises_both_models_only() {
        assert!(is_wii_remote(0x057e, 0x0306));
        assert!(is_wii_remote(0x057e, 0x0330));
        assert!(!is_wii_remote(0x057e, 0x2009));
        assert!(!is_wii_remote(0x046d, 0x0306));
        assert_eq!(DeviceDescription::model(0x0330), "Nintendo RVL-CNT-01-TR");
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
