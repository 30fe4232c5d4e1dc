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
fn pack_rgb(c: &[u8; 3]) -> u32 {
    (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2])
}

/// Unpacks `0x??RRGGBB`.
fn unpack_rgb(bits: u32) -> [u8; 3] {
    let [_, r, g, b] = bits.to_be_bytes();
    [r, g, b]
}

/// Appends the shortest text that parses back to exactly `v`.
fn push_f32(out: &mut String, v: f32) {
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
fn le_bytes<const N: usize>(b: &[u8]) -> [u8; N] {
    std::array::from_fn(|i| b[i])
}

/// The storage type of one PCD field element.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    F32,
    F64,
    U8,
    U16,
    U32,
    U64,
    I8,
    I16,
    I32,
    I64,
}

impl Scalar {
    fn new(kind: char, size: usize) -> Option<Self> {
        Some(match (kind, size) {
            ('F', 4) => Self::F32,
            ('F', 8) => Self::F64,
            ('U', 1) => Self::U8,
            ('U', 2) => Self::U16,
            ('U', 4) => Self::U32,
            ('U', 8) => Self::U64,
            ('I', 1) => Self::I8,
            ('I', 2) => Self::I16,
            ('I', 4) => Self::I32,
            ('I', 8) => Self::I64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::U8 | Self::I8 => 1,
            Self::U16 | Self::I16 => 2,
            Self::F32 | Self::U32 | Self::I32 => 4,
            Self::F64 | Self::U64 | Self::I64 => 8,
        }
    }

    fn describe(self) -> String {
        let kind = match self {
            Self::F32 | Self::F64 => 'F',
            Self::U8 | Self::U16 | Self::U32 | Self::U64 => 'U',
            Self::I8 | Self::I16 | Self::I32 | Self::I64 => 'I',
        };
        format!("TYPE {kind} SIZE {}", self.size())
    }

    /// Decodes a little-endian value; `b` has at least `self.size()` bytes.
    fn decode(self, b: &[u8]) -> f64 {
        match self {
            Self::F32 => f64::from(f32::from_le_bytes(le_bytes(b))),
            Self::F64 => f64::from_le_bytes(le_bytes(b)),
            Self::U8 => f64::from(b[0]),
            Self::U16 => f64::from(u16::from_le_bytes(le_bytes(b))),
            Self::U32 => f64::from(u32::from_le_bytes(le_bytes(b))),
            Self::U64 => u64::from_le_bytes(le_bytes(b)) as f64,
            Self::I8 => f64::from(i8::from_le_bytes(le_bytes(b))),
            Self::I16 => f64::from(i16::from_le_bytes(le_bytes(b))),
            Self::I32 => f64::from(i32::from_le_bytes(le_bytes(b))),
            Self::I64 => i64::from_le_bytes(le_bytes(b)) as f64,
        }
    }

    /// Parses an ascii value; `None` if it is not a number of this type.
    fn parse(self, token: &str) -> Option<f64> {
        fn int<T: std::str::FromStr + Into<f64>>(t: &str) -> Option<f64> {
            t.parse::<T>().ok().map(Into::into)
        }
        match self {
            Self::F32 => int::<f32>(token),
            Self::F64 => token.parse().ok(),
            Self::U8 => int::<u8>(token),
            Self::U16 => int::<u16>(token),
            Self::U32 => int::<u32>(token),
            Self::U64 => token.parse::<u64>().ok().map(|v| v as f64),
            Self::I8 => int::<i8>(token),
            Self::I16 => int::<i16>(token),
            Self::I32 => int::<i32>(token),
            Self::I64 => token.parse::<i64>().ok().map(|v| v as f64),
        }
    }

    /// The 32 bits of a packed colour written as text.
    fn colour_bits_ascii(self, token: &str) -> Option<u32> {
        match self {
            Self::U32 => token.parse().ok(),
            Self::I32 => token.parse::<i32>().ok().map(|v| v as u32),
            // PCL prints the bits as an unsigned integer; older writers printed the float.
            Self::F32 => token
                .parse::<u32>()
                .ok()
                .or_else(|| token.parse::<f32>().ok().map(f32::to_bits)),
            _ => None,
        }
    }
}

/// One field of the header.
#[derive(Debug)]
struct Field {
    name: String,
    scalar: Scalar,
    count: usize,
    /// Byte offset of the field within a binary record.
    offset: usize,
    /// Index of the field's first value within an ascii line.
    token: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary,
}

/// A parsed and checked header.
#[derive(Debug)]
struct Header {
    fields: Vec<Field>,
    /// Indices into `fields` of x, y, z.
    xyz: [usize; 3],
    /// Index into `fields` of the colour field.
    color: Option<usize>,
    point_step: usize,
    values_per_point: usize,
    points: usize,
    encoding: Encoding,
    /// Byte offset of the first data byte.
    data_start: usize,
    /// Line number of the `DATA` line.
    data_line: usize,
}

/// A header line's values and its line number.
type Entry<'a> = Option<(usize, Vec<&'a str>)>;

fn header_err(line: usize, message: impl Into<String>) -> CloudError {
    CloudError::Header {
        path: None,
        line,
        message: message.into(),
    }
}

fn data_err(location: Location, message: impl Into<String>) -> CloudError {
    CloudError::Data {
        path: None,
        location,
        message: message.into(),
    }
}

/// Splits `bytes[start..]` into lines at `\n`, yielding (1-based line number, the line
/// without its `\n`, the offset just past the line), numbering from `first_line`.
fn lines_from(bytes: &[u8], start: usize, first_line: usize) -> LineIter<'_> {
    LineIter {
        bytes,
        pos: start,
        line: first_line,
    }
}

struct LineIter<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Iterator for LineIter<'a> {
    type Item = (usize, &'a [u8], usize);

    fn next(&mut self) -> Option<Self::Item> {
        let rest = self.bytes.get(self.pos..).filter(|r| !r.is_empty())?;
        let (text, advance) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        self.pos += advance;
        let number = self.line;
        self.line += 1;
        Some((number, text, self.pos))
    }
}

const NOT_UTF8: &str = "the line is not valid UTF-8 text";

fn parse_count(line: usize, keyword: &str, token: &str) -> Result<usize, CloudError> {
    token.parse().map_err(|_| {
        header_err(
            line,
            format!("{keyword}: cannot parse '{token}' as a non-negative integer"),
        )
    })
}

fn single<'a>(line: usize, keyword: &str, values: &[&'a str]) -> Result<&'a str, CloudError> {
    match values {
        [v] => Ok(v),
        _ => Err(header_err(
            line,
            format!("{keyword} takes one value, found {}", values.len()),
        )),
    }
}

fn require<'a>(
    entry: Entry<'a>,
    keyword: &str,
    data_line: usize,
) -> Result<(usize, Vec<&'a str>), CloudError> {
    entry.ok_or_else(|| {
        header_err(
            data_line,
            format!("missing required header line {keyword} before DATA"),
        )
    })
}

fn set_once<'a>(
    slot: &mut Entry<'a>,
    keyword: &str,
    line: usize,
    values: Vec<&'a str>,
) -> Result<(), CloudError> {
    if let Some((first, _)) = slot {
        return Err(header_err(
            line,
            format!("duplicate {keyword} line (first at line {first})"),
        ));
    }
    *slot = Some((line, values));
    Ok(())
}

impl Header {
    fn parse(bytes: &[u8]) -> Result<Self, CloudError> {
        let mut fields: Entry = None;
        let mut sizes: Entry = None;
        let mut types: Entry = None;
        let mut counts: Entry = None;
        let mut width: Entry = None;
        let mut height: Entry = None;
        let mut points: Entry = None;
        let mut version: Entry = None;
        let mut viewpoint: Entry = None;
        let mut last_line = 0;
        let mut data = None;

        for (line, text, next) in lines_from(bytes, 0, 1) {
            last_line = line;
            let text = std::str::from_utf8(text).map_err(|_| header_err(line, NOT_UTF8))?;
            let mut tokens = text.split_whitespace();
            let Some(keyword) = tokens.next() else {
                continue;
            };
            if keyword.starts_with('#') {
                continue;
            }
            let values: Vec<&str> = tokens.collect();
            match keyword {
                "VERSION" => set_once(&mut version, keyword, line, values)?,
                "FIELDS" | "COLUMNS" => set_once(&mut fields, "FIELDS", line, values)?,
                "SIZE" => set_once(&mut sizes, keyword, line, values)?,
                "TYPE" => set_once(&mut types, keyword, line, values)?,
                "COUNT" => set_once(&mut counts, keyword, line, values)?,
                "WIDTH" => set_once(&mut width, keyword, line, values)?,
                "HEIGHT" => set_once(&mut height, keyword, line, values)?,
                "VIEWPOINT" => set_once(&mut viewpoint, keyword, line, values)?,
                "POINTS" => set_once(&mut points, keyword, line, values)?,
                "DATA" => {
                    let kind = single(line, keyword, &values)?;
                    let encoding = match kind {
                        "ascii" => Encoding::Ascii,
                        "binary" => Encoding::Binary,
                        "binary_compressed" => {
                            return Err(CloudError::Unsupported {
                                path: None,
                                line,
                                message: "DATA binary_compressed (LZF-compressed data) cannot \
                                          be read; convert the file to binary or ascii first, \
                                          e.g. with PCL's `pcl_convert_pcd_ascii_binary in.pcd \
                                          out.pcd 1`"
                                    .into(),
                            })
                        }
                        other => {
                            return Err(header_err(
                                line,
                                format!(
                                    "unknown DATA type '{other}' (expected ascii, binary or \
                                     binary_compressed)"
                                ),
                            ))
                        }
                    };
                    data = Some((line, encoding, next));
                    break;
                }
                other => {
                    return Err(header_err(
                        line,
                        format!(
                            "unknown header keyword '{other}' (expected VERSION, FIELDS, SIZE, \
                             TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS or DATA)"
                        ),
                    ))
                }
            }
        }

        let Some((data_line, encoding, data_start)) = data else {
            return Err(header_err(
                last_line.max(1),
                "missing DATA line: the file ends inside the header",
            ));
        };
        let (fields_line, names) = require(fields, "FIELDS", data_line)?;
        let (sizes_line, sizes) = require(sizes, "SIZE", data_line)?;
        let (types_line, types) = require(types, "TYPE", data_line)?;
        let (width_line, width) = require(width, "WIDTH", data_line)?;
        let (height_line, height) = require(height, "HEIGHT", data_line)?;
        let (points_line, points) = require(points, "POINTS", data_line)?;

        if names.is_empty() {
            return Err(header_err(fields_line, "FIELDS names no fields"));
        }
        let check_len = |line: usize, keyword: &str, values: &[&str]| {
            if values.len() == names.len() {
                Ok(())
            } else {
                Err(header_err(
                    line,
                    format!(
                        "{keyword} has {} values but FIELDS names {} fields",
                        values.len(),
                        names.len()
                    ),
                ))
            }
        };
        check_len(sizes_line, "SIZE", &sizes)?;
        check_len(types_line, "TYPE", &types)?;
        let counts = match counts {
            Some((line, values)) => {
                check_len(line, "COUNT", &values)?;
                let mut parsed = Vec::with_capacity(values.len());
                for (name, v) in names.iter().zip(&values) {
                    let c = parse_count(line, "COUNT", v)?;
                    if c == 0 {
                        return Err(header_err(
                            line,
                            format!("field '{name}' has COUNT 0 (must be at least 1)"),
                        ));
                    }
                    parsed.push(c);
                }
                (line, parsed)
            }
            None => (fields_line, vec![1; names.len()]),
        };
        if let Some((line, values)) = &viewpoint {
            let numbers = values.iter().filter(|v| v.parse::<f64>().is_ok()).count();
            if values.len() != 7 || numbers != 7 {
                return Err(header_err(
                    *line,
                    format!(
                        "VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz), found '{}'",
                        values.join(" ")
                    ),
                ));
            }
        }

        let too_big = |line| header_err(line, "the point record size overflows");
        let mut parsed_fields = Vec::with_capacity(names.len());
        let (mut offset, mut token) = (0usize, 0usize);
        for (i, name) in names.iter().enumerate() {
            let size = parse_count(sizes_line, "SIZE", sizes[i])?;
            let kind = match types[i] {
                "F" => 'F',
                "U" => 'U',
                "I" => 'I',
                other => {
                    return Err(header_err(
                        types_line,
                        format!("field '{name}': unknown TYPE '{other}' (expected F, U or I)"),
                    ))
                }
            };
            let scalar = Scalar::new(kind, size).ok_or_else(|| {
                header_err(
                    types_line,
                    format!(
                        "field '{name}': TYPE {kind} does not come in SIZE {size} (F takes 4 \
                         or 8; U and I take 1, 2, 4 or 8)"
                    ),
                )
            })?;
            if *name != "_" && names[..i].contains(name) {
                return Err(header_err(
                    fields_line,
                    format!("field '{name}' appears twice in FIELDS"),
                ));
            }
            let count = counts.1[i];
            parsed_fields.push(Field {
                name: (*name).to_owned(),
                scalar,
                count,
                offset,
                token,
            });
            offset = count
                .checked_mul(size)
                .and_then(|b| offset.checked_add(b))
                .ok_or_else(|| too_big(counts.0))?;
            token = token.checked_add(count).ok_or_else(|| too_big(counts.0))?;
        }

        let find = |name: &str| parsed_fields.iter().position(|f| f.name == name);
        let mut xyz = [0; 3];
        for (slot, axis) in xyz.iter_mut().zip(["x", "y", "z"]) {
            let i = find(axis).ok_or_else(|| {
                header_err(
                    fields_line,
                    format!(
                        "missing required field '{axis}' (FIELDS {})",
                        names.join(" ")
                    ),
                )
            })?;
            if parsed_fields[i].count != 1 {
                return Err(header_err(
                    counts.0,
                    format!("field '{axis}' must have COUNT 1"),
                ));
            }
            *slot = i;
        }
        let color = find("rgb").or_else(|| find("rgba"));
        if let Some(i) = color {
            let f = &parsed_fields[i];
            if f.count != 1 || f.scalar.size() != 4 {
                return Err(header_err(
                    sizes_line,
                    format!(
                        "colour field '{}' must have SIZE 4 and COUNT 1, found {} COUNT {}",
                        f.name,
                        f.scalar.describe(),
                        f.count
                    ),
                ));
            }
        }

        let width = parse_count(width_line, "WIDTH", single(width_line, "WIDTH", &width)?)?;
        let height = parse_count(
            height_line,
            "HEIGHT",
            single(height_line, "HEIGHT", &height)?,
        )?;
        let points = parse_count(
            points_line,
            "POINTS",
            single(points_line, "POINTS", &points)?,
        )?;
        if width.checked_mul(height) != Some(points) {
            return Err(header_err(
                points_line,
                format!(
                    "POINTS {points} does not equal WIDTH {width} × HEIGHT {height} (line \
                     {width_line} and {height_line})"
                ),
            ));
        }

        Ok(Self {
            fields: parsed_fields,
            xyz,
            color,
            point_step: offset,
            values_per_point: token,
            points,
            encoding,
            data_start,
            data_line,
        })
    }
}

/// The points decoded so far.
struct Decoded {
    points: Vec<[f64; 3]>,
    rgb: Option<Vec<[u8; 3]>>,
    keep_invalid: bool,
}

impl Decoded {
    fn push(&mut self, p: [f64; 3], colour: Option<u32>) {
        if !self.keep_invalid && !p.iter().all(|v| v.is_finite()) {
            return;
        }
        self.points.push(p);
        if let (Some(rgb), Some(bits)) = (&mut self.rgb, colour) {
            rgb.push(unpack_rgb(bits));
        }
    }
}

fn decode_binary(header: &Header, bytes: &[u8], out: &mut Decoded) -> Result<(), CloudError> {
    let step = header.point_step;
    let available = bytes.len().saturating_sub(header.data_start);
    let needed = header.points.checked_mul(step);
    if needed.is_none_or(|needed| available < needed) {
        let complete = available / step.max(1);
        return Err(data_err(
            Location::Byte(header.data_start + complete * step),
            format!(
                "truncated binary data: point {} of {} is incomplete; the header announces \
                 {} points of {step} bytes from byte offset {}, but the file has only \
                 {available} bytes of data",
                complete + 1,
                header.points,
                header.points,
                header.data_start
            ),
        ));
    }
    let data = &bytes[header.data_start..header.data_start + header.points * step];
    out.points.reserve(header.points);
    for record in data.chunks_exact(step) {
        let value = |i: usize| {
            let f = &header.fields[i];
            f.scalar.decode(&record[f.offset..])
        };
        let p = header.xyz.map(value);
        let colour = header
            .color
            .map(|i| u32::from_le_bytes(le_bytes(&record[header.fields[i].offset..])));
        out.push(p, colour);
    }
    Ok(())
}

fn decode_ascii(header: &Header, bytes: &[u8], out: &mut Decoded) -> Result<(), CloudError> {
    let mut read = 0usize;
    let mut last_line = header.data_line;
    let mut tokens: Vec<&str> = Vec::with_capacity(header.values_per_point);
    for (line, text, _) in lines_from(bytes, header.data_start, header.data_line + 1) {
        last_line = line;
        let text =
            std::str::from_utf8(text).map_err(|_| data_err(Location::Line(line), NOT_UTF8))?;
        tokens.clear();
        tokens.extend(text.split_whitespace());
        if tokens.is_empty() {
            continue;
        }
        let here = Location::Line(line);
        if read == header.points {
            return Err(data_err(
                here,
                format!("more data lines than the header's POINTS {}", header.points),
            ));
        }
        if tokens.len() != header.values_per_point {
            return Err(data_err(
                here,
                format!(
                    "expected {} values, found {} (one per field, COUNT times each)",
                    header.values_per_point,
                    tokens.len()
                ),
            ));
        }
        let mut xyz = [f64::NAN; 3];
        let mut colour = None;
        for (fi, f) in header.fields.iter().enumerate() {
            if f.name == "_" {
                continue;
            }
            for t in &tokens[f.token..f.token + f.count] {
                let ok = if header.color == Some(fi) {
                    colour = f.scalar.colour_bits_ascii(t);
                    colour.is_some()
                } else if let Some(v) = f.scalar.parse(t) {
                    if let Some(axis) = header.xyz.iter().position(|&a| a == fi) {
                        xyz[axis] = v;
                    }
                    true
                } else {
                    false
                };
                if !ok {
                    return Err(data_err(
                        here,
                        format!(
                            "field '{}': cannot parse '{t}' as {}",
                            f.name,
                            f.scalar.describe()
                        ),
                    ));
                }
            }
        }
        out.push(xyz, colour);
        read += 1;
    }
    if read < header.points {
        return Err(data_err(
            Location::Line(last_line),
            format!(
                "the file ends after {read} of the header's POINTS {} points",
                header.points
            ),
        ));
    }
    Ok(())
}
