//! Whether the Linux kernel's own Wii Remote driver (`hid-wiimote`, which
//! registers as `wiimote`) is bound to the remote behind a hidraw node. When
//! it is, the kernel sets reporting modes and activates the MotionPlus on its
//! own, fighting this driver for the remote.
//!
//! Pure file-system reads under a sysfs root, so a test can point it at a
//! fake tree in a temporary directory.

use std::path::Path;

/// The name the kernel's `hid-wiimote` module registers its HID driver under.
pub const KERNEL_DRIVER_NAME: &str = "wiimote";

/// The name of the HID driver bound to the device behind `hidraw_path`
/// (`/dev/hidrawN`), read from `<sysfs>/class/hidraw/hidrawN/device/driver`
/// (a link into `bus/hid/drivers/NAME`); `None` if there is none or the
/// path is not a hidraw node.
pub fn bound_driver(sysfs: &Path, hidraw_path: &str) -> Option<String> {
    let node = Path::new(hidraw_path).file_name()?.to_str()?;
    if !node.starts_with("hidraw") {
        return None;
    }
    let link = sysfs.join("class/hidraw").join(node).join("device/driver");
    let target = std::fs::read_link(&link).ok()?;
    target.file_name()?.to_str().map(str::to_string)
}

/// The HID device name (`0005:057E:0330.0007`) behind a hidraw node: what
/// the kernel driver's `unbind` file takes.
pub fn hid_device_name(sysfs: &Path, hidraw_path: &str) -> Option<String> {
    let node = Path::new(hidraw_path).file_name()?.to_str()?;
    let device = std::fs::canonicalize(sysfs.join("class/hidraw").join(node).join("device")).ok()?;
    device.file_name()?.to_str().map(str::to_string)
}

/// The warning for a remote the kernel's `hid-wiimote` is bound to, with the
/// fix; `None` when it is not bound.
pub fn kernel_driver_notice(sysfs: &Path, hidraw_path: &str) -> Option<String> {
    if bound_driver(sysfs, hidraw_path)?.as_str() != KERNEL_DRIVER_NAME {
        return None;
    }
    let device = hid_device_name(sysfs, hidraw_path).unwrap_or_else(|| "DEVICE".into());
    Some(format!(
        "the kernel's hid-wiimote driver is bound to the remote at {hidraw_path} and drives it at the same time \
         (reporting modes, MotionPlus activation); unbind it with \
         `echo -n {device} | sudo tee /sys/bus/hid/drivers/wiimote/unbind`, or keep it from loading with \
         `echo 'blacklist hid_wiimote' | sudo tee /etc/modprobe.d/chahan-wiimote.conf` and reconnect the remote"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fake sysfs tree: `class/hidraw/hidraw3/device` → the HID device,
    /// whose `driver` links to `bus/hid/drivers/NAME` (or is missing).
    fn fake_sysfs(driver: Option<&str>) -> std::path::PathBuf {
        let root =
            std::env::temp_dir().join(format!("wiimote-sysfs-{}-{}", std::process::id(), driver.unwrap_or("none")));
        let _ = std::fs::remove_dir_all(&root);
        let hid = root.join("devices/virtual/bluetooth/hci0/hci0:11/0005:057E:0330.0007");
        std::fs::create_dir_all(hid.join("hidraw/hidraw3")).unwrap();
        std::fs::create_dir_all(root.join("class/hidraw/hidraw3")).unwrap();
        std::os::unix::fs::symlink(&hid, root.join("class/hidraw/hidraw3/device")).unwrap();
        if let Some(name) = driver {
            let drv = root.join("bus/hid/drivers").join(name);
            std::fs::create_dir_all(&drv).unwrap();
            std::os::unix::fs::symlink(&drv, hid.join("driver")).unwrap();
        }
        root
    }

    #[test]
    fn the_kernel_driver_bound_is_reported_once_with_the_fix() {
        let root = fake_sysfs(Some("wiimote"));
        assert_eq!(bound_driver(&root, "/dev/hidraw3").as_deref(), Some("wiimote"));
        assert_eq!(hid_device_name(&root, "/dev/hidraw3").as_deref(), Some("0005:057E:0330.0007"));
        let notice = kernel_driver_notice(&root, "/dev/hidraw3").unwrap();
        assert!(notice.contains("hid-wiimote") && notice.contains("0005:057E:0330.0007"));
        assert!(notice.contains("unbind") && notice.contains("blacklist hid_wiimote"));
        std::fs::remove_dir_all(root).ok();
    }

    #[test]
    fn the_generic_driver_or_none_is_fine() {
        let root = fake_sysfs(Some("hid-generic"));
        assert_eq!(bound_driver(&root, "/dev/hidraw3").as_deref(), Some("hid-generic"));
        assert_eq!(kernel_driver_notice(&root, "/dev/hidraw3"), None);
        std::fs::remove_dir_all(root).ok();
        let root = fake_sysfs(None);
        assert_eq!(bound_driver(&root, "/dev/hidraw3"), None);
        assert_eq!(kernel_driver_notice(&root, "/dev/hidraw3"), None);
        assert_eq!(kernel_driver_notice(&root, "/dev/hidraw9"), None);
        assert_eq!(kernel_driver_notice(&root, "\\\\?\\hid#vid_057e"), None);
        std::fs::remove_dir_all(root).ok();
    }
}
