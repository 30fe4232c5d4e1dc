//! Pictures of the world for people: the rope from above (and from the front), drawn as
//! capsules shaded by height so that which strand is on top can be seen, written as PNG.

use std::io::BufWriter;
use std::path::Path;

use nalgebra::Vector3;

use crate::error::SimError;
use crate::geometry::Capsule;
use crate::world::World;

/// An RGB image.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Row-major RGB bytes.
    pub rgb: Vec<u8>,
}

impl Image {
    /// A `width`×`height` image filled with `colour`.
    pub fn new(width: usize, height: usize, colour: [u8; 3]) -> Self {
        let mut rgb = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            rgb.extend_from_slice(&colour);
        }
        Self { width, height, rgb }
    }

    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let k = 3 * (y as usize * self.width + x as usize);
            self.rgb[k..k + 3].copy_from_slice(&c);
        }
    }

    /// Fills the disc of radius `r` px at (`cx`, `cy`).
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: [u8; 3]) {
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// Draws a thick line (a 2-D capsule) from `a` to `b`, `r` px wide on each side.
    pub fn capsule(&mut self, a: [f64; 2], b: [f64; 2], r: f64, c: [u8; 3]) {
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (len / (0.5 * r.max(0.5))).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            self.disc(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), r, c);
        }
    }

    /// Pastes `other` with its top-left corner at (`x`, `y`).
    pub fn paste(&mut self, other: &Image, x: usize, y: usize) {
        for row in 0..other.height {
            for col in 0..other.width {
                let k = 3 * (row * other.width + col);
                let c = [other.rgb[k], other.rgb[k + 1], other.rgb[k + 2]];
                self.put((x + col) as i64, (y + row) as i64, c);
            }
        }
    }

    /// Writes the image as an 8-bit RGB PNG.
    ///
    /// # Errors
    /// [`SimError::File`] if the file cannot be written.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), SimError> {
        let path = path.as_ref();
        let err = |e: String| SimError::File {
            path: path.display().to_string(),
            message: e,
        };
        let file = std::fs::File::create(path).map_err(|e| err(e.to_string()))?;
        let mut enc =
            png::Encoder::new(BufWriter::new(file), self.width as u32, self.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| err(e.to_string()))?;
        writer
            .write_image_data(&self.rgb)
            .map_err(|e| err(e.to_string()))?;
        writer.finish().map_err(|e| err(e.to_string()))
    }
}

/// A view: which world axes map to image right and image up, and the world box shown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// World axis (0 = x, 1 = y, 2 = z) and sign for image right.
    pub right: (usize, f64),
    /// World axis and sign for image up.
    pub up: (usize, f64),
    /// World axis and sign pointing to the viewer (for drawing order and shading).
    pub toward: (usize, f64),
    /// Centre of the view (world).
    pub centre: [f64; 3],
    /// Metres per pixel.
    pub scale: f64,
}

impl View {
    /// Looking down (−z) at `centre`, robot's x up in the image, y to the left.
    pub fn top(centre: [f64; 3], scale: f64) -> Self {
        Self {
            right: (1, -1.0),
            up: (0, 1.0),
            toward: (2, 1.0),
            centre,
            scale,
        }
    }

    /// Looking from in front of the robot's workspace back towards it (along −x): y to the
    /// left, z up.
    pub fn front(centre: [f64; 3], scale: f64) -> Self {
        Self {
            right: (1, -1.0),
            up: (2, 1.0),
            toward: (0, -1.0),
            centre,
            scale,
        }
    }

    fn project(&self, p: &Vector3<f64>, w: usize, h: usize) -> ([f64; 2], f64) {
        let u = self.right.1 * (p[self.right.0] - self.centre[self.right.0]) / self.scale;
        let v = self.up.1 * (p[self.up.0] - self.centre[self.up.0]) / self.scale;
        let depth = self.toward.1 * (p[self.toward.0] - self.centre[self.toward.0]);
        ([w as f64 / 2.0 + u, h as f64 / 2.0 - v], depth)
    }
}

/// Draws the rope (red, brighter the nearer the viewer), the grippers (grey) and the table
/// (green background) in `view`.
pub fn draw(world: &World, view: &View, width: usize, height: usize) -> Image {
    let mut img = Image::new(width, height, [40, 110, 50]);
    let rope = &world.rope;
    let r_px = (rope.params.radius / view.scale).max(1.0);
    // Segments far from the viewer first.
    let mut segs: Vec<(f64, usize)> = (0..rope.x.len() - 1)
        .map(|i| {
            (
                view.project(&((rope.x[i] + rope.x[i + 1]) * 0.5), width, height)
                    .1,
                i,
            )
        })
        .collect();
    let mut items: Vec<(f64, Capsule, [u8; 3])> = Vec::new();
    for g in &world.grippers {
        for c in g.colliders(&g.pose, g.opening) {
            let d = view.project(&((c.a + c.b) * 0.5), width, height).1;
            items.push((d, c, [170, 170, 175]));
        }
    }
    let depths: Vec<f64> = segs.iter().map(|s| s.0).collect();
    let (dmin, dmax) = depths
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &d| {
            (a.min(d), b.max(d))
        });
    segs.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (d, i) in segs {
        let t = if dmax > dmin {
            (d - dmin) / (dmax - dmin)
        } else {
            0.5
        };
        let c = [
            (150.0 + 105.0 * t) as u8,
            (20.0 + 200.0 * t) as u8,
            (20.0 + 60.0 * t) as u8,
        ];
        items.push((
            d,
            Capsule::new(rope.x[i], rope.x[i + 1], rope.params.radius),
            c,
        ));
    }
    items.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, c, col) in items {
        let (a, _) = view.project(&c.a, width, height);
        let (b, _) = view.project(&c.b, width, height);
        let r = if col == [170, 170, 175] {
            (c.radius / view.scale).max(1.0)
        } else {
            r_px
        };
        // A dark rim makes crossings readable.
        img.capsule(a, b, r + 1.0, [20, 20, 20]);
        img.capsule(a, b, r, col);
    }
    img
}

/// The standard picture: the top view beside the front view, each `size`×`size` px, centred
/// on the rope.
pub fn snapshot(world: &World, size: usize) -> Image {
    let n = world.rope.x.len() as f64;
    let c = world.rope.x.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
    let extent = world
        .rope
        .x
        .iter()
        .map(|p| (p - c).amax())
        .fold(0.15, f64::max);
    snapshot_at(world, [c.x, c.y, c.z], 1.2 * extent, size)
}

/// The top view beside the front view, each `size`×`size` px, centred on `centre` and showing
/// `half_extent` metres each way.
pub fn snapshot_at(world: &World, centre: [f64; 3], half_extent: f64, size: usize) -> Image {
    let c = Vector3::from(centre);
    let scale = 2.0 * half_extent / size as f64;
    let mut img = Image::new(2 * size + 4, size, [0, 0, 0]);
    img.paste(
        &draw(world, &View::top([c.x, c.y, c.z], scale), size, size),
        0,
        0,
    );
    img.paste(
        &draw(world, &View::front([c.x, c.y, c.z], scale), size, size),
        size + 4,
        0,
    );
    img
}
