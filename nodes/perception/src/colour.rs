//! Colour filtering in HSV (paper §5: "We extracted the rope points using color filtering").

use serde::{Deserialize, Serialize};

use crate::error::{PerceptionError, Result};

/// Hue in degrees [0, 360), saturation and value in [0, 1] of an 8-bit RGB colour.
///
/// # Example
/// ```
/// let [h, s, v] = lfd_perception::colour::rgb_to_hsv([0, 255, 0]);
/// assert_eq!((h, s, v), (120.0, 1.0, 1.0));
/// ```
#[inline]
pub fn rgb_to_hsv(rgb: [u8; 3]) -> [f32; 3] {
    let [r, g, b] = rgb.map(|c| c as f32 / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let h = if d <= 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    let s = if max <= 0.0 { 0.0 } else { d / max };
    [h, s, max]
}

/// A box in HSV space. The hue interval may wrap through 0° (`hue_min > hue_max`, as red
/// does: 340°–20°).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HsvRange {
    /// Lowest hue, degrees.
    pub hue_min: f32,
    /// Highest hue, degrees (below `hue_min`: the interval wraps through 0°).
    pub hue_max: f32,
    /// Lowest saturation.
    pub sat_min: f32,
    /// Highest saturation.
    pub sat_max: f32,
    /// Lowest value (brightness).
    pub val_min: f32,
    /// Highest value.
    pub val_max: f32,
}

impl HsvRange {
    /// Red rope: hue 340°–20°, saturation ≥ 0.45, value ≥ 0.25.
    pub fn red() -> Self {
        Self {
            hue_min: 340.0,
            hue_max: 20.0,
            sat_min: 0.45,
            sat_max: 1.0,
            val_min: 0.25,
            val_max: 1.0,
        }
    }

    /// White rope: any hue, saturation ≤ 0.2, value ≥ 0.7.
    pub fn white() -> Self {
        Self {
            hue_min: 0.0,
            hue_max: 360.0,
            sat_min: 0.0,
            sat_max: 0.2,
            val_min: 0.7,
            val_max: 1.0,
        }
    }

    /// True if the colour is inside the range.
    ///
    /// # Example
    /// ```
    /// use lfd_perception::colour::HsvRange;
    /// assert!(HsvRange::red().contains([200, 30, 30]));
    /// assert!(!HsvRange::red().contains([30, 160, 40])); // the green table
    /// ```
    #[inline]
    pub fn contains(&self, rgb: [u8; 3]) -> bool {
        let [h, s, v] = rgb_to_hsv(rgb);
        let hue_ok = if self.hue_min <= self.hue_max {
            h >= self.hue_min && h <= self.hue_max
        } else {
            h >= self.hue_min || h <= self.hue_max
        };
        hue_ok && s >= self.sat_min && s <= self.sat_max && v >= self.val_min && v <= self.val_max
    }

    /// Checks the bounds.
    ///
    /// # Errors
    /// A hue outside [0, 360], a saturation or value outside [0, 1], or min > max for
    /// saturation or value.
    pub fn validate(&self) -> Result<()> {
        let fail = |reason: &str| {
            Err(PerceptionError::Parameter {
                name: "colours",
                value: format!("{self:?}"),
                reason: reason.to_string(),
            })
        };
        let hue = |h: f32| (0.0..=360.0).contains(&h);
        let unit = |x: f32| (0.0..=1.0).contains(&x);
        if !(hue(self.hue_min) && hue(self.hue_max)) {
            return fail("hues must be in [0, 360] degrees");
        }
        if !(unit(self.sat_min) && unit(self.sat_max) && unit(self.val_min) && unit(self.val_max)) {
            return fail("saturation and value bounds must be in [0, 1]");
        }
        if self.sat_min > self.sat_max || self.val_min > self.val_max {
            return fail("saturation and value minimums must not exceed their maximums");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsv_of_primaries_and_greys() {
        assert_eq!(rgb_to_hsv([255, 0, 0]), [0.0, 1.0, 1.0]);
        assert_eq!(rgb_to_hsv([0, 0, 255]), [240.0, 1.0, 1.0]);
        assert_eq!(rgb_to_hsv([255, 0, 255]), [300.0, 1.0, 1.0]);
        let [_, s, v] = rgb_to_hsv([128, 128, 128]);
        assert_eq!(s, 0.0);
        assert!((v - 128.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn presets_separate_rope_table_and_robot() {
        let (red, white) = (HsvRange::red(), HsvRange::white());
        for rope in [[220, 20, 30], [150, 10, 40], [255, 60, 50]] {
            assert!(red.contains(rope), "{rope:?}");
        }
        for other in [
            [40, 150, 50],
            [120, 120, 125],
            [30, 40, 200],
            [230, 230, 225],
            [200, 160, 20],
        ] {
            assert!(!red.contains(other), "{other:?}");
        }
        assert!(white.contains([235, 235, 230]));
        assert!(!white.contains([120, 120, 125]), "grey robot is too dark");
        assert!(!white.contains([40, 150, 50]));
    }
}
