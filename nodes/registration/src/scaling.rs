//! Coordinate scaling between world frames and the frames a spline is fitted in.
//!
//! The paper's code scaled both clouds into the unit box before its transfer registration
//! (rapprentice `unit_boxify`), so that λ and the radius schedule do not depend on the size of
//! the scene. The scaling is part of the fitted map, so the map always acts in metres.

use serde::{Deserialize, Serialize};

use crate::error::{RegistrationError, Result};

/// How clouds are scaled before registration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ScalingMode {
    /// Work in world coordinates (metres).
    #[default]
    None,
    /// Translate each cloud so its bounding box starts at 0 and scale it by 1 / (largest side),
    /// separately for source and target (rapprentice `unit_boxify`).
    UnitBox,
}

/// Affine scaling x̃ = s_in (x − o_in) of the input and x = x̃ / s_out + o_out of the output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// o_in.
    pub input_offset: [f64; 3],
    /// s_in.
    pub input_scale: f64,
    /// o_out.
    pub output_offset: [f64; 3],
    /// s_out.
    pub output_scale: f64,
}

impl Scaling {
    /// No scaling.
    pub fn identity() -> Self {
        Self {
            input_offset: [0.0; 3],
            input_scale: 1.0,
            output_offset: [0.0; 3],
            output_scale: 1.0,
        }
    }

    /// Builds the scaling from the frames of the two clouds.
    pub fn between(input: &Frame, output: &Frame) -> Self {
        Self {
            input_offset: input.offset,
            input_scale: input.scale,
            output_offset: output.offset,
            output_scale: output.scale,
        }
    }

    /// x ↦ s_in (x − o_in).
    #[inline]
    pub fn scale_input(&self, x: &[f64; 3]) -> [f64; 3] {
        let s = self.input_scale;
        let o = &self.input_offset;
        [(x[0] - o[0]) * s, (x[1] - o[1]) * s, (x[2] - o[2]) * s]
    }

    /// x̃ ↦ x̃ / s_out + o_out.
    #[inline]
    pub fn unscale_output(&self, y: &[f64; 3]) -> [f64; 3] {
        let s = 1.0 / self.output_scale;
        let o = &self.output_offset;
        [y[0] * s + o[0], y[1] * s + o[1], y[2] * s + o[2]]
    }

    /// The scaling of the inverse map (input and output swapped).
    pub fn inverted(&self) -> Self {
        Self {
            input_offset: self.output_offset,
            input_scale: self.output_scale,
            output_offset: self.input_offset,
            output_scale: self.input_scale,
        }
    }

    pub(crate) fn validate(&self) -> Result<()> {
        let ok = |s: f64| s.is_finite() && s > 0.0;
        if !ok(self.input_scale) || !ok(self.output_scale) {
            return Err(RegistrationError::InvalidMap(format!(
                "scales must be finite and > 0, got input {} output {}",
                self.input_scale, self.output_scale
            )));
        }
        if !self
            .input_offset
            .iter()
            .chain(&self.output_offset)
            .all(|v| v.is_finite())
        {
            return Err(RegistrationError::InvalidMap(
                "scaling offsets are not finite".into(),
            ));
        }
        Ok(())
    }
}

/// The scaled frame of one cloud: x̃ = scale · (x − offset).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Offset subtracted before scaling.
    pub offset: [f64; 3],
    /// Scale factor.
    pub scale: f64,
}

impl Frame {
    /// The frame a cloud is scaled into under `mode`.
    ///
    /// # Example
    /// ```
    /// use lfd_registration::{Frame, ScalingMode};
    /// let f = Frame::of(&[[1.0, 0.0, 0.0], [3.0, 1.0, 0.5]], ScalingMode::UnitBox);
    /// assert_eq!(f.offset, [1.0, 0.0, 0.0]);
    /// assert_eq!(f.scale, 0.5);
    /// ```
    pub fn of(points: &[[f64; 3]], mode: ScalingMode) -> Self {
        match mode {
            ScalingMode::None => Self {
                offset: [0.0; 3],
                scale: 1.0,
            },
            ScalingMode::UnitBox => {
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for p in points {
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                let ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
                let scale = if ext.is_finite() && ext > 0.0 {
                    1.0 / ext
                } else {
                    1.0
                };
                let offset = if lo.iter().all(|v| v.is_finite()) {
                    lo
                } else {
                    [0.0; 3]
                };
                Self { offset, scale }
            }
        }
    }

    /// Applies the frame to points.
    pub fn apply(&self, points: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let s = self.scale;
        let o = &self.offset;
        points
            .iter()
            .map(|x| [(x[0] - o[0]) * s, (x[1] - o[1]) * s, (x[2] - o[2]) * s])
            .collect()
    }
}
