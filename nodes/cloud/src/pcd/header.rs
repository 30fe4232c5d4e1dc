//! The PCD header: fields, sizes, types, counts, the point count and the data encoding.

#[allow(unused_imports)]
use super::*;

/// The storage type of one PCD field element.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Scalar {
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
    pub(super) fn new(kind: char, size: usize) -> Option<Self> {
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

    pub(super) fn size(self) -> usize {
        match self {
            Self::U8 | Self::I8 => 1,
            Self::U16 | Self::I16 => 2,
            Self::F32 | Self::U32 | Self::I32 => 4,
            Self::F64 | Self::U64 | Self::I64 => 8,
        }
    }

    pub(super) fn describe(self) -> String {
        let kind = match self {
            Self::F32 | Self::F64 => 'F',
            Self::U8 | Self::U16 | Self::U32 | Self::U64 => 'U',
            Self::I8 | Self::I16 | Self::I32 | Self::I64 => 'I',
        };
        format!("TYPE {kind} SIZE {}", self.size())
    }

    /// Decodes a little-endian value; `b` has at least `self.size()` bytes.
    pub(super) fn decode(self, b: &[u8]) -> f64 {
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
    pub(super) fn parse(self, token: &str) -> Option<f64> {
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
    pub(super) fn colour_bits_ascii(self, token: &str) -> Option<u32> {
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
pub(super) struct Field {
    pub(super) name: String,
    pub(super) scalar: Scalar,
    pub(super) count: usize,
    /// Byte offset of the field within a binary record.
    pub(super) offset: usize,
    /// Index of the field's first value within an ascii line.
    pub(super) token: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Encoding {
    Ascii,
    Binary,
}

/// A parsed and checked header.
#[derive(Debug)]
pub(super) struct Header {
    pub(super) fields: Vec<Field>,
    /// Indices into `fields` of x, y, z.
    pub(super) xyz: [usize; 3],
    /// Index into `fields` of the colour field.
    pub(super) color: Option<usize>,
    pub(super) point_step: usize,
    pub(super) values_per_point: usize,
    pub(super) points: usize,
    pub(super) encoding: Encoding,
    /// Byte offset of the first data byte.
    pub(super) data_start: usize,
    /// Line number of the `DATA` line.
    pub(super) data_line: usize,
}

/// A header line's values and its line number.
type Entry<'a> = Option<(usize, Vec<&'a str>)>;

pub(super) fn header_err(line: usize, message: impl Into<String>) -> CloudError {
    CloudError::Header {
        path: None,
        line,
        message: message.into(),
    }
}

pub(super) fn data_err(location: Location, message: impl Into<String>) -> CloudError {
    CloudError::Data {
        path: None,
        location,
        message: message.into(),
    }
}

/// Splits `bytes[start..]` into lines at `\n`, yielding (1-based line number, the line
/// without its `\n`, the offset just past the line), numbering from `first_line`.
pub(super) fn lines_from(bytes: &[u8], start: usize, first_line: usize) -> LineIter<'_> {
    LineIter {
        bytes,
        pos: start,
        line: first_line,
    }
}

pub(super) struct LineIter<'a> {
    pub(super) bytes: &'a [u8],
    pub(super) pos: usize,
    pub(super) line: usize,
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

pub(super) const NOT_UTF8: &str = "the line is not valid UTF-8 text";

pub(super) fn parse_count(line: usize, keyword: &str, token: &str) -> Result<usize, CloudError> {
    token.parse().map_err(|_| {
        header_err(
            line,
            format!("{keyword}: cannot parse '{token}' as a non-negative integer"),
        )
    })
}

pub(super) fn single<'a>(
    line: usize,
    keyword: &str,
    values: &[&'a str],
) -> Result<&'a str, CloudError> {
    match values {
        [v] => Ok(v),
        _ => Err(header_err(
            line,
            format!("{keyword} takes one value, found {}", values.len()),
        )),
    }
}

pub(super) fn require<'a>(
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

pub(super) fn set_once<'a>(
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
    pub(super) fn parse(bytes: &[u8]) -> Result<Self, CloudError> {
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
