//! Reading and writing PCD v0.7 files, following the Point Cloud Library's conventions.
//!
//! # Reading
//!
//! The header is a series of text lines, each a keyword and its values: `VERSION`, `FIELDS`
//! (or its old name `COLUMNS`), `SIZE`, `TYPE`, `COUNT`, `WIDTH`, `HEIGHT`, `VIEWPOINT`,
//! `POINTS` and, last, `DATA`. Keywords are upper case, as PCL writes them. Empty lines and
//! lines starting with `#` are skipped. `FIELDS`, `SIZE`, `TYPE`, `WIDTH`, `HEIGHT`, `POINTS`
//! and `DATA` are required; `COUNT` defaults to 1 for every field; the `VERSION` value is not
//! checked; `VIEWPOINT` must have 7 numbers when present, and is otherwise ignored (the points
//! are returned as stored, not moved by the viewpoint). `POINTS` must equal `WIDTH × HEIGHT`;
//! organized clouds (`HEIGHT > 1`) are read row by row into an unorganized one.
//!
//! Fields may come in any order and there may be any number of other fields (`normal_x`,
//! `intensity`, `curvature`, `_` padding, a 33-element `fpfh` histogram with `COUNT 33`, …);
//! `x`, `y` and `z` (each `COUNT 1`) are required, other fields are skipped. The colour comes
//! from a field named `rgb` (or, if there is none, `rgba`), which must have `SIZE 4` and
//! `COUNT 1`; its 32 bits hold `0x00RRGGBB` (`0xAARRGGBB` for `rgba`, alpha dropped), whether
//! its `TYPE` is `F` (PCL's packed float) or `U`/`I`. In ascii data an `rgb` of `TYPE F` may be
//! written either as the unsigned integer of its bits (what PCL writes) or as the float itself
//! (what older writers did). `TYPE` is `F` (`SIZE` 4 or 8), `U` or `I` (`SIZE` 1, 2, 4 or 8).
//!
//! `DATA ascii` has one line per point, its values in `FIELDS` order (`COUNT` values for each
//! field; empty lines are skipped; `nan` is accepted). `DATA binary` packs the points in
//! `FIELDS` order, little endian, right after the `DATA` line's newline; bytes after the last
//! point are ignored. `DATA binary_compressed` is refused with
//! [`CloudError::Unsupported`].
//!
//! Values of `TYPE F SIZE 4` are read as `f32` and widened, so a cloud reads the same from an
//! ascii and a binary file.
//!
//! **Invalid points are dropped**: a point whose `x`, `y` or `z` is NaN or infinite (PCL's
//! "non-dense" clouds mark missing returns this way) is left out of the result, together with
//! its colour. [`ReadOptions::keep_invalid`] keeps them.
//!
//! # Writing
//!
//! [`write_pcd`] writes `x y z` (`SIZE 4`, `TYPE F`), plus `rgb` when the cloud has colours,
//! with `WIDTH` = number of points, `HEIGHT 1` and `VIEWPOINT 0 0 0 1 0 0 0`. Positions are
//! stored as `f32`; ascii values are printed with the shortest text that reads back as the
//! same `f32`. Like PCL, binary files store `rgb` as `TYPE F` holding the bits `0x00RRGGBB`,
//! and ascii files declare it `TYPE U` and print that integer. Writing to a path is atomic:
//! the file is written beside the target under a temporary name, synced, then renamed over it.
//!
//! ```
//! use lfd_cloud::pcd::{read_pcd_from, write_pcd_to, PcdEncoding};
//! use lfd_cloud::PointCloud;
//!
//! let cloud = PointCloud::with_rgb(vec![[0.5, -0.25, 0.775]], vec![[255, 0, 16]])?;
//! let mut bytes = Vec::new();
//! write_pcd_to(&mut bytes, &cloud, PcdEncoding::Ascii)?;
//! let text = String::from_utf8_lossy(&bytes);
//! assert!(text.contains("FIELDS x y z rgb\n"));
//! assert!(text.ends_with("DATA ascii\n0.5 -0.25 0.775 16711696\n"));
//!
//! let back = read_pcd_from(bytes.as_slice())?;
//! assert_eq!(back.points, vec![[0.5, -0.25, f64::from(0.775_f32)]]);
//! assert_eq!(back.rgb, Some(vec![[255, 0, 16]]));
//! # Ok::<(), lfd_cloud::CloudError>(())
//! ```

use std::fmt::Write as _;
use std::io::{BufWriter, Read, Write};
use std::path::Path;

use crate::atomic::{write_all, write_atomically};
use crate::error::Location;
use crate::{CloudError, PointCloud};

mod decode;
mod header;

use decode::*;
use header::*;

/// How [`write_pcd`] encodes the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PcdEncoding {
    /// `DATA ascii`: one text line per point.
    Ascii,
    /// `DATA binary`: packed little-endian records.
    Binary,
}

/// Options for reading PCD files; [`read_pcd`] and [`read_pcd_from`] use the defaults.
///
/// ```no_run
/// use lfd_cloud::pcd::ReadOptions;
///
/// // Keep NaN points, e.g. to keep an organized cloud's pixel order.
/// let cloud = ReadOptions::new().keep_invalid(true).read("scan.pcd")?;
/// # Ok::<(), lfd_cloud::CloudError>(())
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadOptions {
    keep_invalid: bool,
}

impl ReadOptions {
    /// The default options: invalid points are dropped.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether points with a NaN or infinite coordinate are kept (default `false`: dropped).
    pub fn keep_invalid(&mut self, keep: bool) -> &mut Self {
        self.keep_invalid = keep;
        self
    }

    /// Reads the PCD file at `path`.
    ///
    /// # Errors
    ///
    /// [`CloudError::Io`] if the file cannot be read; [`CloudError::Header`],
    /// [`CloudError::Unsupported`] or [`CloudError::Data`] if it is not a PCD file this
    /// module reads. Every error names the path.
    pub fn read(&self, path: impl AsRef<Path>) -> Result<PointCloud, CloudError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| CloudError::io(Some(path), e))?;
        self.parse(&bytes).map_err(|e| e.with_path(path))
    }

    /// Reads a whole PCD file from `reader` (a file, a socket, a byte slice, …).
    ///
    /// # Errors
    ///
    /// As for [`ReadOptions::read`], with no path in the errors.
    pub fn read_from<R: Read>(&self, mut reader: R) -> Result<PointCloud, CloudError> {
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .map_err(|e| CloudError::io(None, e))?;
        self.parse(&bytes)
    }

    fn parse(&self, bytes: &[u8]) -> Result<PointCloud, CloudError> {
        let header = Header::parse(bytes)?;
        let mut out = Decoded {
            points: Vec::new(),
            rgb: header.color.map(|_| Vec::new()),
            keep_invalid: self.keep_invalid,
        };
        match header.encoding {
            Encoding::Ascii => decode_ascii(&header, bytes, &mut out)?,
            Encoding::Binary => decode_binary(&header, bytes, &mut out)?,
        }
        Ok(PointCloud {
            points: out.points,
            rgb: out.rgb,
        })
    }
}

/// Reads the PCD file at `path`, dropping invalid (NaN or infinite) points.
///
/// See the [module documentation](self) for what is accepted.
///
/// # Errors
///
/// [`CloudError::Io`] if the file cannot be read; [`CloudError::Header`],
/// [`CloudError::Unsupported`] or [`CloudError::Data`] if it is malformed. Every error names
/// the path and the line or byte offset.
pub fn read_pcd(path: impl AsRef<Path>) -> Result<PointCloud, CloudError> {
    ReadOptions::new().read(path)
}

/// Reads a whole PCD file from `reader` (e.g. `&bytes[..]` or a `File`), dropping invalid
/// points.
///
/// # Errors
///
/// As for [`read_pcd`], with no path in the errors.
pub fn read_pcd_from<R: Read>(reader: R) -> Result<PointCloud, CloudError> {
    ReadOptions::new().read_from(reader)
}

/// Writes `cloud` to `path` atomically (temporary file, sync, rename).
///
/// # Errors
///
/// [`CloudError::Mismatch`] if the cloud's colours do not match its points;
/// [`CloudError::Io`] naming `path` if writing fails, in which case `path` is unchanged.
pub fn write_pcd(
    path: impl AsRef<Path>,
    cloud: &PointCloud,
    encoding: PcdEncoding,
) -> Result<(), CloudError> {
    cloud.validate()?;
    write_atomically(path.as_ref(), |w| write_pcd_to(w, cloud, encoding))
}

/// Writes `cloud` as a PCD file to `writer` (buffered here, so any writer will do).
///
/// # Errors
///
/// [`CloudError::Mismatch`] if the cloud's colours do not match its points;
/// [`CloudError::Io`] if the writer fails.
pub fn write_pcd_to<W: Write>(
    writer: W,
    cloud: &PointCloud,
    encoding: PcdEncoding,
) -> Result<(), CloudError> {
    cloud.validate()?;
    let mut writer = BufWriter::new(writer);
    let n = cloud.len();
    let has_rgb = cloud.rgb.is_some();
    let (data, rgb_type) = match encoding {
        PcdEncoding::Ascii => ("ascii", "U"),
        PcdEncoding::Binary => ("binary", "F"),
    };
    let mut header = String::from("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n");
    if has_rgb {
        header.push_str("FIELDS x y z rgb\nSIZE 4 4 4 4\n");
        let _ = writeln!(header, "TYPE F F F {rgb_type}\nCOUNT 1 1 1 1");
    } else {
        header.push_str("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n");
    }
    let _ = write!(
        header,
        "WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
    );
    write_all(&mut writer, header.as_bytes())?;

    let colour = |i: usize| cloud.rgb.as_ref().and_then(|c| c.get(i)).map(pack_rgb);
    match encoding {
        PcdEncoding::Ascii => {
            let mut line = String::with_capacity(64);
            for (i, p) in cloud.points.iter().enumerate() {
                line.clear();
                for (k, v) in p.iter().enumerate() {
                    if k > 0 {
                        line.push(' ');
                    }
                    push_f32(&mut line, *v as f32);
                }
                if let Some(bits) = colour(i) {
                    let _ = write!(line, " {bits}");
                }
                line.push('\n');
                write_all(&mut writer, line.as_bytes())?;
            }
        }
        PcdEncoding::Binary => {
            let mut record = Vec::with_capacity(16);
            for (i, p) in cloud.points.iter().enumerate() {
                record.clear();
                for v in p {
                    record.extend_from_slice(&(*v as f32).to_le_bytes());
                }
                if let Some(bits) = colour(i) {
                    record.extend_from_slice(&bits.to_le_bytes());
                }
                write_all(&mut writer, &record)?;
            }
        }
    }
    writer.flush().map_err(|e| CloudError::io(None, e))
}

/// Packs a colour the way PCL does: `0x00RRGGBB`.
pub(super) fn pack_rgb(c: &[u8; 3]) -> u32 {
    (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2])
}

/// Unpacks `0x??RRGGBB`.
pub(super) fn unpack_rgb(bits: u32) -> [u8; 3] {
    let [_, r, g, b] = bits.to_be_bytes();
    [r, g, b]
}

/// Appends the shortest text that parses back to exactly `v`.
pub(super) fn push_f32(out: &mut String, v: f32) {
    let a = v.abs();
    if v.is_nan() {
        out.push_str("nan");
    } else if v.is_infinite() {
        out.push_str(if v > 0.0 { "inf" } else { "-inf" });
    } else if a != 0.0 && !(1e-4..1e16).contains(&a) {
        let _ = write!(out, "{v:e}");
    } else {
        let _ = write!(out, "{v}");
    }
}

/// The first `N` bytes of `b`, which has at least that many.
pub(super) fn le_bytes<const N: usize>(b: &[u8]) -> [u8; N] {
    std::array::from_fn(|i| b[i])
}
