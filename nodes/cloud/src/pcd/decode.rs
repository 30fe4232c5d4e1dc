//! Decoding the data section of a PCD file (binary or ascii) into points and colours.

#[allow(unused_imports)]
use super::*;

/// The points decoded so far.
pub(super) struct Decoded {
    pub(super) points: Vec<[f64; 3]>,
    pub(super) rgb: Option<Vec<[u8; 3]>>,
    pub(super) keep_invalid: bool,
}

impl Decoded {
    pub(super) fn push(&mut self, p: [f64; 3], colour: Option<u32>) {
        if !self.keep_invalid && !p.iter().all(|v| v.is_finite()) {
            return;
        }
        self.points.push(p);
        if let (Some(rgb), Some(bits)) = (&mut self.rgb, colour) {
            rgb.push(unpack_rgb(bits));
        }
    }
}

pub(super) fn decode_binary(
    header: &Header,
    bytes: &[u8],
    out: &mut Decoded,
) -> Result<(), CloudError> {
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

pub(super) fn decode_ascii(
    header: &Header,
    bytes: &[u8],
    out: &mut Decoded,
) -> Result<(), CloudError> {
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
