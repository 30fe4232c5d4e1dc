//! `sensor_msgs/PointCloud2` ⇄ points, as PCL and ROS lay them out: XYZ (`x y z` float32 at
//! offsets 0, 4, 8, point_step 16) and XYZRGB (`rgb` packed as a float32 at offset 16,
//! point_step 32), little or big endian, dense or not.
//!
//! Decoding accepts any layout that has float32/float64 `x`, `y`, `z` fields (and optionally
//! `rgb`/`rgba`), checks every size before reading, and never panics: a field missing,
//! a point_step too small for the fields, or data whose length is not
//! `row_step · height` (with `row_step ≥ point_step · width`) is an error.

use thiserror::Error;

use crate::sensor_msgs::{PointCloud2, PointField};
use crate::std_msgs::Header;

/// A cloud whose layout cannot be read (or points that cannot be encoded).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("PointCloud2: {0}")]
pub struct Cloud2Error(pub String);

/// Points (and colours) decoded from a cloud.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DecodedCloud {
    /// Finite points, in row-major order (NaN points of non-dense clouds are skipped).
    pub points: Vec<[f64; 3]>,
    /// Colours of those points, when the cloud has an `rgb`/`rgba` field.
    pub rgb: Option<Vec<[u8; 3]>>,
    /// How many points were skipped because a coordinate was NaN or infinite.
    pub skipped: usize,
}

fn field_size(datatype: u8) -> Option<usize> {
    Some(match datatype {
        PointField::INT8 | PointField::UINT8 => 1,
        PointField::INT16 | PointField::UINT16 => 2,
        PointField::INT32 | PointField::UINT32 | PointField::FLOAT32 => 4,
        PointField::FLOAT64 => 8,
        _ => return None,
    })
}

fn bad(m: impl Into<String>) -> Cloud2Error {
    Cloud2Error(m.into())
}

#[derive(Debug, Clone, Copy)]
struct Field {
    offset: usize,
    datatype: u8,
}

fn find(cloud: &PointCloud2, name: &str) -> Result<Option<Field>, Cloud2Error> {
    let Some(f) = cloud.fields.iter().find(|f| f.name == name) else {
        return Ok(None);
    };
    let size = field_size(f.datatype).ok_or_else(|| {
        bad(format!(
            "field '{name}' has unknown datatype {}",
            f.datatype
        ))
    })?;
    let end = (f.offset as usize)
        .checked_add(size.saturating_mul(f.count.max(1) as usize))
        .ok_or_else(|| bad(format!("field '{name}' offset overflows")))?;
    if end > cloud.point_step as usize {
        return Err(bad(format!(
            "field '{name}' (offset {}, {} bytes) does not fit in point_step {}",
            f.offset, size, cloud.point_step
        )));
    }
    Ok(Some(Field {
        offset: f.offset as usize,
        datatype: f.datatype,
    }))
}

#[inline]
fn read_f64(p: &[u8], f: Field, big: bool) -> f64 {
    let at = f.offset;
    match f.datatype {
        PointField::FLOAT64 => {
            let mut b = [0u8; 8];
            b.copy_from_slice(&p[at..at + 8]);
            if big {
                f64::from_be_bytes(b)
            } else {
                f64::from_le_bytes(b)
            }
        }
        _ => {
            let mut b = [0u8; 4];
            b.copy_from_slice(&p[at..at + 4]);
            (if big {
                f32::from_be_bytes(b)
            } else {
                f32::from_le_bytes(b)
            }) as f64
        }
    }
}

/// The checked layout of a cloud: where x, y, z (and the colour) are in each point, and the
/// row geometry. Built once per message; [`Layout::for_each`] then visits the points without
/// further checks.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    xyz: [Field; 3],
    rgb: Option<Field>,
    width: usize,
    height: usize,
    point_step: usize,
    row_step: usize,
    big_endian: bool,
}

impl Layout {
    /// Checks the layout of `cloud`.
    ///
    /// # Errors
    /// Missing x/y/z, non-float coordinate fields, a colour field that is not 4 bytes, fields
    /// outside point_step, or a data length that does not match `row_step · height`.
    pub fn of(cloud: &PointCloud2) -> Result<Self, Cloud2Error> {
        let mut xyz = [Field {
            offset: 0,
            datatype: PointField::FLOAT32,
        }; 3];
        for (slot, n) in xyz.iter_mut().zip(["x", "y", "z"]) {
            let f = find(cloud, n)?.ok_or_else(|| bad(format!("field '{n}' is missing")))?;
            if f.datatype != PointField::FLOAT32 && f.datatype != PointField::FLOAT64 {
                return Err(bad(format!(
                    "field '{n}' must be FLOAT32 or FLOAT64, got datatype {}",
                    f.datatype
                )));
            }
            *slot = f;
        }
        let rgb = match find(cloud, "rgb")? {
            Some(f) => Some(f),
            None => find(cloud, "rgba")?,
        };
        if let Some(f) = rgb {
            if field_size(f.datatype) != Some(4) {
                return Err(bad("field 'rgb' must be 4 bytes (packed 0x00RRGGBB)"));
            }
        }
        let (w, h) = (cloud.width as usize, cloud.height as usize);
        let step = cloud.point_step as usize;
        let row = cloud.row_step as usize;
        let n = w
            .checked_mul(h)
            .ok_or_else(|| bad("width · height overflows"))?;
        if n > 0 && step == 0 {
            return Err(bad("point_step is 0"));
        }
        let min_row = w
            .checked_mul(step)
            .ok_or_else(|| bad("width · point_step overflows"))?;
        if row < min_row {
            return Err(bad(format!(
                "row_step {row} is smaller than width {w} · point_step {step}"
            )));
        }
        let need = row
            .checked_mul(h)
            .ok_or_else(|| bad("row_step · height overflows"))?;
        if cloud.data.len() != need {
            return Err(bad(format!(
                "data has {} bytes but row_step {row} · height {h} = {need}",
                cloud.data.len()
            )));
        }
        // A cloud of no points visits nothing: 0 × 4·10⁹ rows would otherwise be walked one
        // by one (found by fuzzing: a hang of over 10 s on a 200-byte message).
        let (w, h) = if n == 0 { (0, 0) } else { (w, h) };
        Ok(Self {
            xyz,
            rgb,
            width: w,
            height: h,
            point_step: step,
            row_step: row,
            big_endian: cloud.is_bigendian,
        })
    }

    /// Number of points (`width · height`), NaN points included.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// True if the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True if the cloud has an `rgb`/`rgba` field.
    pub fn has_rgb(&self) -> bool {
        self.rgb.is_some()
    }

    /// Calls `visit(xyz, rgb)` for every point in row-major order, NaN points included;
    /// `rgb` is `[0, 0, 0]` when the cloud has no colour field.
    ///
    /// # Arguments
    /// * `data` — the `data` of the cloud this layout was built from (a shorter slice visits
    ///   only its whole rows).
    pub fn for_each(&self, data: &[u8], mut visit: impl FnMut([f64; 3], [u8; 3])) {
        let (step, w, big) = (self.point_step.max(1), self.width, self.big_endian);
        let min_row = self.width * self.point_step;
        for r in 0..self.height {
            let Some(row_bytes) = data.get(r * self.row_step..r * self.row_step + min_row) else {
                return;
            };
            for p in row_bytes.chunks_exact(step).take(w) {
                let q = [
                    read_f64(p, self.xyz[0], big),
                    read_f64(p, self.xyz[1], big),
                    read_f64(p, self.xyz[2], big),
                ];
                let c = match self.rgb {
                    Some(f) => {
                        let mut b = [0u8; 4];
                        b.copy_from_slice(&p[f.offset..f.offset + 4]);
                        let v = if big {
                            u32::from_be_bytes(b)
                        } else {
                            u32::from_le_bytes(b)
                        };
                        [(v >> 16) as u8, (v >> 8) as u8, v as u8]
                    }
                    None => [0; 3],
                };
                visit(q, c);
            }
        }
    }
}

/// Decodes the points of a cloud.
///
/// # Errors
/// As [`Layout::of`].
pub fn decode(cloud: &PointCloud2) -> Result<DecodedCloud, Cloud2Error> {
    let layout = Layout::of(cloud)?;
    let n = layout.len();
    let mut out = DecodedCloud {
        points: Vec::with_capacity(n),
        rgb: layout.rgb.map(|_| Vec::with_capacity(n)),
        skipped: 0,
    };
    layout.for_each(&cloud.data, |q, c| {
        if !q.iter().all(|v| v.is_finite()) {
            out.skipped += 1;
            return;
        }
        out.points.push(q);
        if let Some(rgb) = out.rgb.as_mut() {
            rgb.push(c);
        }
    });
    Ok(out)
}

/// Layout options of [`encode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EncodeOptions {
    /// Write big-endian data.
    pub big_endian: bool,
}

/// Encodes points (and colours, if given) as an unorganized (height 1) dense cloud: XYZ with
/// point_step 16, or XYZRGB with rgb at offset 16 and point_step 32, like PCL's
/// `pcl::PointXYZ` / `pcl::PointXYZRGB`.
///
/// # Errors
/// `rgb` given with a different length than `points`.
pub fn encode(
    header: Header,
    points: &[[f64; 3]],
    rgb: Option<&[[u8; 3]]>,
    opts: EncodeOptions,
) -> Result<PointCloud2, Cloud2Error> {
    if let Some(c) = rgb {
        if c.len() != points.len() {
            return Err(bad(format!(
                "{} colours for {} points",
                c.len(),
                points.len()
            )));
        }
    }
    let step: usize = if rgb.is_some() { 32 } else { 16 };
    let field = |name: &str, offset: u32| PointField {
        name: name.to_string(),
        offset,
        datatype: PointField::FLOAT32,
        count: 1,
    };
    let mut fields = vec![field("x", 0), field("y", 4), field("z", 8)];
    if rgb.is_some() {
        fields.push(field("rgb", 16));
    }
    let big = opts.big_endian;
    let mut data = vec![0u8; step * points.len()];
    for (i, (p, d)) in points.iter().zip(data.chunks_exact_mut(step)).enumerate() {
        for k in 0..3 {
            let v = p[k] as f32;
            let b = if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            d[4 * k..4 * k + 4].copy_from_slice(&b);
        }
        if let Some(c) = rgb {
            let [r, g, b] = c[i];
            let packed = ((r as u32) << 16) | ((g as u32) << 8) | b as u32;
            let bytes = if big {
                packed.to_be_bytes()
            } else {
                packed.to_le_bytes()
            };
            d[16..20].copy_from_slice(&bytes);
        }
    }
    Ok(PointCloud2 {
        header,
        height: 1,
        width: points.len() as u32,
        fields,
        is_bigendian: big,
        point_step: step as u32,
        row_step: (step * points.len()) as u32,
        data,
        is_dense: true,
    })
}
