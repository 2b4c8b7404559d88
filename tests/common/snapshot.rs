//! Snapshot comparison of images against committed PNGs in `tests/snapshots/`.
//!
//! A missing snapshot fails (and writes `NAME.new.png` to commit after a look); a failing one
//! writes `NAME.new.png` (what was rendered) and `NAME.diff.png` (per-pixel difference, scaled
//! ×8) beside it. Both are gitignored.

use image::{Rgba, RgbaImage};
use std::path::PathBuf;

/// How close a render must be to its snapshot.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Largest per-channel difference (0..=255) that counts as equal.
    pub channel: u8,
    /// Share of pixels allowed beyond `channel`.
    pub outliers: f64,
}

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots")
}

/// Compares `img` with `tests/snapshots/NAME.png`; `Err` says why it failed.
pub fn compare(name: &str, img: &RgbaImage, tol: Tolerance) -> Result<(), String> {
    compare_in(&dir(), name, img, tol)
}

/// The committed snapshot `NAME.png`.
pub fn committed(name: &str) -> PathBuf {
    dir().join(format!("{name}.png"))
}

/// As [`compare`], against `folder/NAME.png`, writing `.new.png` / `.diff.png` there.
pub fn compare_in(
    folder: &std::path::Path,
    name: &str,
    img: &RgbaImage,
    tol: Tolerance,
) -> Result<(), String> {
    let want_path = folder.join(format!("{name}.png"));
    let new_path = folder.join(format!("{name}.new.png"));
    let diff_path = folder.join(format!("{name}.diff.png"));
    let Ok(want) = image::open(&want_path) else {
        img.save(&new_path).map_err(|e| e.to_string())?;
        return Err(format!(
            "snapshot {} is missing; wrote {} to look at and commit",
            want_path.display(),
            new_path.display()
        ));
    };
    let want = want.to_rgba8();
    if want.dimensions() != img.dimensions() {
        img.save(&new_path).map_err(|e| e.to_string())?;
        return Err(format!(
            "snapshot {name}: size {:?}, rendered {:?}",
            want.dimensions(),
            img.dimensions()
        ));
    }
    let mut diff = RgbaImage::new(img.width(), img.height());
    let mut outliers = 0usize;
    for (x, y, p) in img.enumerate_pixels() {
        let q = want.get_pixel(x, y);
        let d: [u8; 4] = std::array::from_fn(|c| p[c].abs_diff(q[c]));
        if d.iter().any(|&c| c > tol.channel) {
            outliers += 1;
        }
        diff.put_pixel(
            x,
            y,
            Rgba([
                d[0].saturating_mul(8),
                d[1].saturating_mul(8),
                d[2].saturating_mul(8),
                255,
            ]),
        );
    }
    let share = outliers as f64 / f64::from(img.width() * img.height());
    if share > tol.outliers {
        img.save(&new_path).map_err(|e| e.to_string())?;
        diff.save(&diff_path).map_err(|e| e.to_string())?;
        return Err(format!(
            "snapshot {name}: {:.3} % of pixels differ by more than {} (allowed {:.3} %); wrote {} and {}",
            share * 100.0,
            tol.channel,
            tol.outliers * 100.0,
            new_path.display(),
            diff_path.display()
        ));
    }
    let _ = std::fs::remove_file(&new_path);
    let _ = std::fs::remove_file(&diff_path);
    Ok(())
}
