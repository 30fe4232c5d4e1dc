//! Top views of a registration, the picture of the paper's Fig. 1 (bottom row): the target
//! points (red), the source points (blue), the warped source f(source) (green) and a regular
//! grid over the source pushed through f (light gray); optionally a demonstration's gripper
//! positions (dark blue crosses joined by a line) and where they were transferred to (dark
//! green).
//!
//! The view looks down the z axis (x to the right, y up, metres, equal aspect) and fits
//! everything drawn into the image with a margin; a scale bar with its length sits at the
//! bottom left. Drawing is done here (anti-aliased capsules for lines, discs for points) into
//! an RGB buffer, encoded with the `png` crate.
//!
//! ```
//! use lfd_cli::plot::{render_registration, PlotData};
//! use lfd_registration::Tps;
//!
//! let src: Vec<[f64; 3]> = (0..50).map(|i| [i as f64 * 0.01, 0.0, 0.0]).collect();
//! let tgt: Vec<[f64; 3]> = src.iter().map(|p| [p[0], 0.05, 0.0]).collect();
//! let png = render_registration(&PlotData::new(&src, &tgt, &Tps::identity()))?;
//! assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
//! # Ok::<(), png::EncodingError>(())
//! ```

use lfd_registration::Tps;

/// Default image width, pixels.
pub const WIDTH: u32 = 900;
/// Default image height, pixels.
pub const HEIGHT: u32 = 900;
/// Background colour.
pub const BACKGROUND: [u8; 3] = [255, 255, 255];
/// Colour of the target points.
pub const TARGET_COLOR: [u8; 3] = [214, 39, 40];
/// Colour of the source points.
pub const SOURCE_COLOR: [u8; 3] = [31, 119, 180];
/// Colour of the warped source points.
pub const WARPED_COLOR: [u8; 3] = [44, 160, 44];
/// Colour of the warped grid.
pub const GRID_COLOR: [u8; 3] = [190, 190, 190];
/// Colour of the demonstrated gripper positions.
pub const DEMO_POSE_COLOR: [u8; 3] = [0, 50, 160];
/// Colour of the transferred gripper positions.
pub const WARPED_POSE_COLOR: [u8; 3] = [0, 110, 20];
/// Colour of the scale bar and its label.
pub const SCALE_BAR_COLOR: [u8; 3] = [40, 40, 40];

/// Grid cells along the longer side of the grid.
pub const GRID_CELLS: usize = 12;
/// Samples per grid line (each line is drawn as a polyline through these, warped).
pub const GRID_SAMPLES: usize = 150;

/// What a registration plot shows, in world coordinates (metres).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotData {
    /// The source points (blue).
    pub source: Vec<[f64; 3]>,
    /// The target points (red).
    pub target: Vec<[f64; 3]>,
    /// f(source) (green).
    pub warped_source: Vec<[f64; 3]>,
    /// Polylines of the warped grid (light gray).
    pub grid: Vec<Vec<[f64; 3]>>,
    /// Demonstrated gripper positions, in order (dark blue; may be empty).
    pub demo_poses: Vec<[f64; 3]>,
    /// Transferred gripper positions, in order (dark green; may be empty).
    pub warped_poses: Vec<[f64; 3]>,
}

impl PlotData {
    /// The plot of `map` registering `source` onto `target`: the clouds, f(source) and the
    /// warped grid ([`warped_grid`] with [`GRID_CELLS`] and [`GRID_SAMPLES`]).
    pub fn new(source: &[[f64; 3]], target: &[[f64; 3]], map: &Tps) -> Self {
        Self {
            source: source.to_vec(),
            target: target.to_vec(),
            warped_source: map.apply_all(source),
            grid: warped_grid(source, map, GRID_CELLS, GRID_SAMPLES),
            demo_poses: Vec::new(),
            warped_poses: Vec::new(),
        }
    }

    /// Adds gripper positions: the demonstration's and the transferred ones.
    pub fn with_poses(mut self, demo: Vec<[f64; 3]>, warped: Vec<[f64; 3]>) -> Self {
        self.demo_poses = demo;
        self.warped_poses = warped;
        self
    }
}

/// Axis-aligned box in the x–y plane.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Box2 {
    min: [f64; 2],
    max: [f64; 2],
}

impl Box2 {
    fn of<'a>(points: impl IntoIterator<Item = &'a [f64; 3]>) -> Option<Self> {
        let mut b: Option<Self> = None;
        for p in points {
            if !(p[0].is_finite() && p[1].is_finite()) {
                continue;
            }
            b = Some(match b {
                None => Self {
                    min: [p[0], p[1]],
                    max: [p[0], p[1]],
                },
                Some(b) => b.with([p[0], p[1]]),
            });
        }
        b
    }

    fn with(self, p: [f64; 2]) -> Self {
        Self {
            min: [self.min[0].min(p[0]), self.min[1].min(p[1])],
            max: [self.max[0].max(p[0]), self.max[1].max(p[1])],
        }
    }

    fn union(self, o: Self) -> Self {
        self.with(o.min).with(o.max)
    }

    fn size(&self) -> [f64; 2] {
        [self.max[0] - self.min[0], self.max[1] - self.min[1]]
    }

    fn grown(&self, m: f64) -> Self {
        Self {
            min: [self.min[0] - m, self.min[1] - m],
            max: [self.max[0] + m, self.max[1] + m],
        }
    }

    fn contains(&self, p: &[f64; 3]) -> bool {
        (self.min[0]..=self.max[0]).contains(&p[0]) && (self.min[1]..=self.max[1]).contains(&p[1])
    }
}

/// A regular grid of lines in the x–y plane over the source's bounding box grown by 10 % of
/// its larger side on every side, at the source's mean height, each line sampled at `samples`
/// points and pushed through `map`.
///
/// The box is cut into about `cells` cells along its longer side (nearly square cells); there
/// is one line per cell edge in each direction. No finite source points, no grid.
pub fn warped_grid(
    source: &[[f64; 3]],
    map: &Tps,
    cells: usize,
    samples: usize,
) -> Vec<Vec<[f64; 3]>> {
    let Some(bb) = Box2::of(source) else {
        return Vec::new();
    };
    let finite: Vec<&[f64; 3]> = source
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    let z = finite.iter().map(|p| p[2]).sum::<f64>() / finite.len().max(1) as f64;
    let [sx, sy] = bb.size();
    let side = sx.max(sy);
    let bb = bb.grown(if side > 0.0 { 0.1 * side } else { 0.05 });
    let [sx, sy] = bb.size();
    let cell = sx.max(sy) / cells.max(1) as f64;
    let nx = ((sx / cell).round() as usize).max(1);
    let ny = ((sy / cell).round() as usize).max(1);
    let samples = samples.max(2);
    let lerp = |a: f64, b: f64, i: usize, n: usize| a + (b - a) * i as f64 / n as f64;
    let mut lines = Vec::with_capacity(nx + ny + 2);
    for i in 0..=nx {
        let x = lerp(bb.min[0], bb.max[0], i, nx);
        lines.push(
            (0..samples)
                .map(|k| map.apply(&[x, lerp(bb.min[1], bb.max[1], k, samples - 1), z]))
                .collect(),
        );
    }
    for j in 0..=ny {
        let y = lerp(bb.min[1], bb.max[1], j, ny);
        lines.push(
            (0..samples)
                .map(|k| map.apply(&[lerp(bb.min[0], bb.max[0], k, samples - 1), y, z]))
                .collect(),
        );
    }
    lines
}

/// An RGB image being drawn on; coordinates are pixels with (0, 0) at the top-left corner of
/// the top-left pixel (pixel centres at half-integers).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canvas {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: u32, height: u32, background: [u8; 3]) -> Self {
        let n = width as usize * height as usize;
        let mut rgb = Vec::with_capacity(n * 3);
        for _ in 0..n {
            rgb.extend_from_slice(&background);
        }
        Self { width, height, rgb }
    }

    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, row by row, 3 bytes each.
    pub fn rgb(&self) -> &[u8] {
        &self.rgb
    }

    /// The colour of pixel (x, y), `None` outside the canvas.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        Some([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }

    fn blend(&mut self, x: usize, y: usize, color: [u8; 3], coverage: f64) {
        let i = 3 * (y * self.width as usize + x);
        let a = coverage.clamp(0.0, 1.0);
        for (k, c) in color.iter().enumerate() {
            let dst = f64::from(self.rgb[i + k]);
            self.rgb[i + k] = (dst + (f64::from(*c) - dst) * a).round() as u8;
        }
    }

    /// Draws the segment a–b with round caps and half-width `radius` (pixels), anti-aliased.
    /// Non-finite end points draw nothing; the parts outside the canvas are clipped.
    pub fn segment(&mut self, a: [f64; 2], b: [f64; 2], radius: f64, color: [u8; 3]) {
        if !(a.iter().chain(&b).all(|v| v.is_finite()) && radius.is_finite()) {
            return;
        }
        let reach = radius + 1.0;
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let x0 = (a[0].min(b[0]) - reach).floor().clamp(0.0, w);
        let x1 = (a[0].max(b[0]) + reach).ceil().clamp(0.0, w);
        let y0 = (a[1].min(b[1]) - reach).floor().clamp(0.0, h);
        let y1 = (a[1].max(b[1]) + reach).ceil().clamp(0.0, h);
        let d = [b[0] - a[0], b[1] - a[1]];
        let len2 = d[0] * d[0] + d[1] * d[1];
        for y in y0 as usize..y1 as usize {
            for x in x0 as usize..x1 as usize {
                let p = [x as f64 + 0.5 - a[0], y as f64 + 0.5 - a[1]];
                let t = if len2 > 0.0 {
                    ((p[0] * d[0] + p[1] * d[1]) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let dist = (p[0] - t * d[0]).hypot(p[1] - t * d[1]);
                let coverage = radius + 0.5 - dist;
                if coverage > 0.0 {
                    self.blend(x, y, color, coverage);
                }
            }
        }
    }

    /// A filled disc of `radius` pixels.
    pub fn disc(&mut self, c: [f64; 2], radius: f64, color: [u8; 3]) {
        self.segment(c, c, radius, color);
    }

    /// A polyline through `points`.
    pub fn polyline(&mut self, points: &[[f64; 2]], radius: f64, color: [u8; 3]) {
        for w in points.windows(2) {
            self.segment(w[0], w[1], radius, color);
        }
    }

    /// A diagonal cross (×) with arms of `arm` pixels.
    pub fn cross(&mut self, c: [f64; 2], arm: f64, radius: f64, color: [u8; 3]) {
        self.segment(
            [c[0] - arm, c[1] - arm],
            [c[0] + arm, c[1] + arm],
            radius,
            color,
        );
        self.segment(
            [c[0] - arm, c[1] + arm],
            [c[0] + arm, c[1] - arm],
            radius,
            color,
        );
    }

    /// Writes `text` (digits, letters (capitals drawn as small letters), `. - % / ( ) : = _ , +`
    /// and space) with its top-left corner at (x, y),
    /// each font pixel `scale` pixels wide.
    pub fn text(&mut self, x: f64, y: f64, text: &str, scale: f64, color: [u8; 3]) {
        let mut cx = x;
        for ch in text.chars() {
            let rows = glyph(ch);
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0b10000 >> col) != 0 {
                        self.fill_rect(
                            cx + col as f64 * scale,
                            y + r as f64 * scale,
                            scale,
                            scale,
                            color,
                        );
                    }
                }
            }
            cx += 6.0 * scale;
        }
    }

    fn fill_rect(&mut self, x: f64, y: f64, w: f64, h: f64, color: [u8; 3]) {
        let (cw, ch) = (f64::from(self.width), f64::from(self.height));
        let x0 = x.round().clamp(0.0, cw) as usize;
        let x1 = (x + w).round().clamp(0.0, cw) as usize;
        let y0 = y.round().clamp(0.0, ch) as usize;
        let y1 = (y + h).round().clamp(0.0, ch) as usize;
        for yy in y0..y1 {
            for xx in x0..x1 {
                self.blend(xx, yy, color, 1.0);
            }
        }
    }

    /// The image as PNG bytes (8-bit RGB).
    ///
    /// # Errors
    /// The encoder's error (not expected for an in-memory image).
    pub fn encode_png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header()?;
            writer.write_image_data(&self.rgb)?;
            writer.finish()?;
        }
        Ok(out)
    }
}

/// 5×7 bitmaps (one byte per row, bit 4 leftmost) of the characters the scale bar needs.
fn glyph(c: char) -> [u8; 7] {
    match c {
        '0' => [0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e],
        '1' => [0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e],
        '2' => [0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f],
        '3' => [0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e],
        '4' => [0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02],
        '5' => [0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e],
        '6' => [0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e],
        '7' => [0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e],
        '9' => [0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c],
        '-' => [0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00],
        'a' => [0x00, 0x00, 0x0e, 0x01, 0x0f, 0x11, 0x0f],
        'b' => [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1e],
        'c' => [0x00, 0x00, 0x0e, 0x10, 0x10, 0x11, 0x0e],
        'd' => [0x01, 0x01, 0x0d, 0x13, 0x11, 0x11, 0x0f],
        'e' => [0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e],
        'f' => [0x06, 0x09, 0x08, 0x1c, 0x08, 0x08, 0x08],
        'g' => [0x00, 0x0f, 0x11, 0x11, 0x0f, 0x01, 0x0e],
        'h' => [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11],
        'i' => [0x04, 0x00, 0x0c, 0x04, 0x04, 0x04, 0x0e],
        'j' => [0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0c],
        'k' => [0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12],
        'l' => [0x0c, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e],
        'm' => [0x00, 0x00, 0x1a, 0x15, 0x15, 0x11, 0x11],
        'n' => [0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11],
        'o' => [0x00, 0x00, 0x0e, 0x11, 0x11, 0x11, 0x0e],
        'p' => [0x00, 0x00, 0x1e, 0x11, 0x1e, 0x10, 0x10],
        'q' => [0x00, 0x00, 0x0d, 0x13, 0x0f, 0x01, 0x01],
        'r' => [0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10],
        's' => [0x00, 0x00, 0x0e, 0x10, 0x0e, 0x01, 0x1e],
        't' => [0x08, 0x08, 0x1c, 0x08, 0x08, 0x09, 0x06],
        'u' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d],
        'v' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04],
        'w' => [0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0a],
        'x' => [0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11],
        'y' => [0x00, 0x00, 0x11, 0x11, 0x0f, 0x01, 0x0e],
        'z' => [0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        ':' => [0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00],
        '=' => [0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f],
        ',' => [0x00, 0x00, 0x00, 0x00, 0x0c, 0x04, 0x08],
        '+' => [0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00],
        // Capitals as small letters.
        'A'..='Z' => glyph(c.to_ascii_lowercase()),
        _ => [0; 7],
    }
}

/// Image size and margin of a plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Style {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Empty border around what is drawn, pixels.
    pub margin: u32,
}

impl Default for Style {
    fn default() -> Self {
        Self {
            width: WIDTH,
            height: HEIGHT,
            margin: 45,
        }
    }
}

/// World (x, y) → pixel mapping with equal aspect.
#[derive(Debug, Clone, Copy)]
struct View {
    centre: [f64; 2],
    scale: f64,
    half: [f64; 2],
}

impl View {
    fn fit(bounds: Box2, style: &Style) -> Self {
        let [sx, sy] = bounds.size();
        let w = f64::from(style.width.saturating_sub(2 * style.margin).max(1));
        let h = f64::from(style.height.saturating_sub(2 * style.margin).max(1));
        let scale = (w / sx.max(1e-6)).min(h / sy.max(1e-6));
        Self {
            centre: [
                0.5 * (bounds.min[0] + bounds.max[0]),
                0.5 * (bounds.min[1] + bounds.max[1]),
            ],
            scale,
            half: [0.5 * f64::from(style.width), 0.5 * f64::from(style.height)],
        }
    }

    fn px(&self, p: &[f64; 3]) -> [f64; 2] {
        [
            self.half[0] + (p[0] - self.centre[0]) * self.scale,
            self.half[1] - (p[1] - self.centre[1]) * self.scale,
        ]
    }
}

/// The region to show: every point, plus the warped grid as far as it stays within half the
/// points' size of them (a wildly extrapolating map does not shrink the clouds to a dot).
fn bounds(data: &PlotData) -> Box2 {
    let points = data
        .source
        .iter()
        .chain(&data.target)
        .chain(&data.warped_source)
        .chain(&data.demo_poses)
        .chain(&data.warped_poses);
    let core = Box2::of(points).unwrap_or(Box2 {
        min: [-0.5, -0.5],
        max: [0.5, 0.5],
    });
    let [sx, sy] = core.size();
    let limit = core.grown(0.5 * sx.max(sy).max(0.01));
    let grid = Box2::of(data.grid.iter().flatten().filter(|p| limit.contains(p)));
    let b = grid.map_or(core, |g| core.union(g));
    let [sx, sy] = b.size();
    if sx.max(sy) > 0.0 {
        b
    } else {
        b.grown(0.01)
    }
}

/// A length of 1, 2 or 5 × 10ᵏ metres, about a fifth of `span`, and its label.
fn scale_bar_length(span: f64) -> (f64, String) {
    let want = (span / 5.0).max(1e-9);
    let k = want.log10().floor();
    let base = 10f64.powf(k);
    let step = [5.0, 2.0, 1.0]
        .into_iter()
        .find(|m| m * base <= want)
        .unwrap_or(1.0);
    let len = step * base;
    let (value, unit) = if len >= 1.0 {
        (len, "m")
    } else if len >= 0.01 {
        (len * 100.0, "cm")
    } else {
        (len * 1000.0, "mm")
    };
    let text = format!("{value:.4}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    (len, format!("{text} {unit}"))
}

/// Draws `data` onto a new canvas of `style`.
pub fn draw(data: &PlotData, style: &Style) -> Canvas {
    let mut c = Canvas::new(style.width, style.height, BACKGROUND);
    let view = View::fit(bounds(data), style);
    for line in &data.grid {
        let px: Vec<[f64; 2]> = line.iter().map(|p| view.px(p)).collect();
        c.polyline(&px, 0.7, GRID_COLOR);
    }
    for p in &data.target {
        c.disc(view.px(p), 3.2, TARGET_COLOR);
    }
    for p in &data.source {
        c.disc(view.px(p), 2.6, SOURCE_COLOR);
    }
    for p in &data.warped_source {
        c.disc(view.px(p), 2.0, WARPED_COLOR);
    }
    for (poses, color) in [
        (&data.demo_poses, DEMO_POSE_COLOR),
        (&data.warped_poses, WARPED_POSE_COLOR),
    ] {
        let px: Vec<[f64; 2]> = poses.iter().map(|p| view.px(p)).collect();
        c.polyline(&px, 0.8, color);
        for p in &px {
            c.cross(*p, 7.0, 1.2, color);
        }
    }
    // Scale bar, bottom left.
    let span = f64::from(style.width) / view.scale;
    let (len, label) = scale_bar_length(span);
    let x0 = f64::from(style.margin);
    let y = f64::from(style.height) - 0.5 * f64::from(style.margin);
    let x1 = x0 + len * view.scale;
    c.segment([x0, y], [x1, y], 1.2, SCALE_BAR_COLOR);
    c.segment([x0, y - 5.0], [x0, y + 5.0], 1.0, SCALE_BAR_COLOR);
    c.segment([x1, y - 5.0], [x1, y + 5.0], 1.0, SCALE_BAR_COLOR);
    c.text(x1 + 10.0, y - 7.0, &label, 2.0, SCALE_BAR_COLOR);
    c
}

/// Renders the registration plot at the default size ([`WIDTH`] × [`HEIGHT`]) as PNG bytes.
///
/// # Errors
/// The PNG encoder's error (not expected).
pub fn render_registration(data: &PlotData) -> Result<Vec<u8>, png::EncodingError> {
    render_registration_with(data, &Style::default())
}

/// Renders the registration plot with `style` as PNG bytes.
///
/// # Errors
/// The PNG encoder's error (not expected).
pub fn render_registration_with(
    data: &PlotData,
    style: &Style,
) -> Result<Vec<u8>, png::EncodingError> {
    draw(data, style).encode_png()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_bar_lengths_are_round() {
        assert_eq!(scale_bar_length(1.0), (0.2, "20 cm".to_string()));
        assert_eq!(scale_bar_length(0.3).1, "5 cm");
        assert_eq!(scale_bar_length(20.0).1, "2 m");
        assert_eq!(scale_bar_length(0.02).1, "2 mm");
    }

    #[test]
    fn segments_cover_their_pixels_and_clip() {
        let mut c = Canvas::new(20, 10, BACKGROUND);
        c.segment([2.5, 5.5], [17.5, 5.5], 1.0, [0, 0, 0]);
        assert_eq!(c.pixel(10, 5), Some([0, 0, 0]));
        assert_eq!(c.pixel(10, 1), Some(BACKGROUND));
        c.segment([-1e12, 0.0], [1e12, 0.0], 1.0, [0, 0, 0]);
        c.segment([f64::NAN, 0.0], [1.0, 1.0], 1.0, [0, 0, 0]);
        assert_eq!(c.pixel(5, 0), Some([0, 0, 0]));
        assert_eq!(c.pixel(20, 0), None);
    }

    #[test]
    fn identity_grid_is_regular_and_covers_the_source() {
        let src = [[0.0, 0.0, 1.0], [1.0, 0.5, 1.0]];
        let g = warped_grid(&src, &Tps::identity(), 10, 5);
        assert_eq!(g.len(), (10 + 1) + (6 + 1));
        assert!(g.iter().flatten().all(|p| p[2] == 1.0));
        let first = &g[0];
        assert!((first[0][0] + 0.1).abs() < 1e-12 && (first[0][1] + 0.1).abs() < 1e-12);
    }
}
