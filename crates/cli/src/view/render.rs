//! A small software renderer for surface pictures: orthographic projection, z-buffer,
//! Lambert shading with a headlight, optional per-vertex scalar colour map, optional mesh
//! edges drawn where they are visible, PNG output.
//!
//! Views are named in patient terms (DICOM LPS, the face looking toward -y): [`View::Front`]
//! looks at the face (the patient's left on the picture's right), [`View::Profile`] at the
//! patient's right side (the face toward the picture's right).

use std::path::Path;

use anyhow::{Context, Result};
pub use image::RgbImage;
use maxillo_geometry::vec3::{add, cross, dot, scale, sub};

/// Where the camera looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// From in front of the face (camera at -y looking +y, z up).
    Front,
    /// From the patient's right (camera at -x looking +x, z up).
    Profile,
    /// Any direction: `forward` is the viewing direction, `up` the picture's up.
    Custom { forward: [f64; 3], up: [f64; 3] },
}

impl View {
    fn frame(self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let (f, u) = match self {
            View::Front => ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
            View::Profile => ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            View::Custom { forward, up } => (forward, up),
        };
        let f = normalize(f);
        let r = normalize(cross(f, u));
        let u = cross(r, f);
        (f, r, u)
    }
}

/// Renders a triangle surface (`vertices` in mm, `triangles` as index triples).
///
/// With `vertex_scalars` (one per vertex), colours follow a blue-white-red map over the
/// scalars' range (NaN: grey); without, the surface is light grey. The mesh is scaled to fill
/// the picture with a 5% margin; `size` is (width, height) in pixels. Empty meshes give a
/// white picture. The line segments `edges` (vertex index pairs, e.g. the element edges
/// of the surface) drawn in dark grey where they are not hidden by the surface.
pub fn render_with_edges(
    vertices: &[[f64; 3]],
    triangles: &[[u32; 3]],
    vertex_scalars: Option<&[f64]>,
    edges: &[[u32; 2]],
    view: View,
    size: (u32, u32),
) -> RgbImage {
    let colour = |v: usize| -> [f64; 3] {
        match vertex_scalars {
            Some(sc) if sc.len() == vertices.len() && sc[v].is_nan() => [0.85, 0.85, 0.82],
            Some(sc) if sc.len() == vertices.len() => {
                let (mn, mx) = sc
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                        (a.min(x), b.max(x))
                    });
                colour_map(if mx > mn {
                    (sc[v] - mn) / (mx - mn)
                } else {
                    0.5
                })
            }
            _ => [0.85, 0.85, 0.82],
        }
    };
    let colours: Vec<[f64; 3]> = (0..vertices.len()).map(colour).collect();
    render_rgb(vertices, triangles, &colours, edges, view, size)
}

/// As [`render_with_edges`], with one RGB colour (0..1) per vertex.
pub fn render_rgb(
    vertices: &[[f64; 3]],
    triangles: &[[u32; 3]],
    colours: &[[f64; 3]],
    edges: &[[u32; 2]],
    view: View,
    size: (u32, u32),
) -> RgbImage {
    let (w, h) = (size.0.max(1), size.1.max(1));
    let mut img = RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    if vertices.is_empty() || triangles.is_empty() || colours.len() != vertices.len() {
        return img;
    }
    let (fwd, right, up) = view.frame();
    let proj: Vec<[f64; 3]> = vertices
        .iter()
        .map(|&p| [dot(p, right), dot(p, up), dot(p, fwd)])
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &proj {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
    let s = 0.9 * (w.min(h) as f64) / span;
    let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let screen: Vec<[f64; 3]> = proj
        .iter()
        .map(|p| {
            [
                0.5 * w as f64 + (p[0] - cx) * s,
                0.5 * h as f64 - (p[1] - cy) * s,
                p[2],
            ]
        })
        .collect();
    let normals = vertex_normals(vertices, triangles);
    let mut depth = vec![f64::INFINITY; (w * h) as usize];
    for t in triangles {
        let [a, b, c] = t.map(|i| i as usize);
        let (pa, pb, pc) = (screen[a], screen[b], screen[c]);
        let area = (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        let x0 = pa[0].min(pb[0]).min(pc[0]).floor().max(0.0) as u32;
        let x1 = (pa[0].max(pb[0]).max(pc[0]).ceil() as i64).min(w as i64 - 1);
        let y0 = pa[1].min(pb[1]).min(pc[1]).floor().max(0.0) as u32;
        let y1 = (pa[1].max(pb[1]).max(pc[1]).ceil() as i64).min(h as i64 - 1);
        if x1 < 0 || y1 < 0 {
            continue;
        }
        for y in y0..=y1 as u32 {
            for x in x0..=x1 as u32 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let wa = ((pb[0] - px) * (pc[1] - py) - (pb[1] - py) * (pc[0] - px)) / area;
                let wb = ((pc[0] - px) * (pa[1] - py) - (pc[1] - py) * (pa[0] - px)) / area;
                let wc = 1.0 - wa - wb;
                if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                    continue;
                }
                let z = wa * pa[2] + wb * pb[2] + wc * pc[2];
                let l = (y * w + x) as usize;
                if z >= depth[l] {
                    continue;
                }
                depth[l] = z;
                let n = normalize(add(
                    add(scale(normals[a], wa), scale(normals[b], wb)),
                    scale(normals[c], wc),
                ));
                let lambert = dot(n, fwd).abs();
                let shade = 0.18 + 0.82 * lambert;
                let col = add(
                    add(scale(colours[a], wa), scale(colours[b], wb)),
                    scale(colours[c], wc),
                );
                img.put_pixel(
                    x,
                    y,
                    image::Rgb(col.map(|k| (255.0 * (k * shade).clamp(0.0, 1.0)).round() as u8)),
                );
            }
        }
    }
    // An edge pixel is visible when it lies on (within a small depth tolerance of) the
    // surface seen there; edges behind the surface or on back faces are hidden.
    let (mut zlo, mut zhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &screen {
        zlo = zlo.min(p[2]);
        zhi = zhi.max(p[2]);
    }
    let tolerance = 0.01 * (zhi - zlo).max(span);
    for e in edges {
        let (a, b) = (screen[e[0] as usize], screen[e[1] as usize]);
        let steps = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).max(1);
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            let z = a[2] + t * (b[2] - a[2]);
            if x < 0.0 || y < 0.0 || x >= w as f64 || y >= h as f64 {
                continue;
            }
            let (px, py) = (x as u32, y as u32);
            let l = (py * w + px) as usize;
            if depth[l].is_finite() && z <= depth[l] + tolerance {
                let p = img.get_pixel_mut(px, py);
                p.0 = p.0.map(|c| (0.35 * c as f64).round() as u8);
            }
        }
    }
    img
}

/// What a picture says about itself: a title, the view, the colour scale, the length scale.
#[derive(Debug, Clone)]
pub struct Caption {
    pub title: String,
    /// The view, e.g. "front" or "profile (from the patient's right)".
    pub view: String,
    /// The colour bar: (smallest, largest, label with units) of the scalars coloured.
    pub colours: Option<(f64, f64, String)>,
    /// A note such as the deformation scale ("displacements at true scale").
    pub note: Option<String>,
    /// A legend of named colours (RGB 0..1), drawn on the right.
    pub legend: Vec<(String, [f64; 3])>,
}

/// Pixels per model unit of [`render`] for these vertices, view and size (the mesh fills
/// the picture with a 5% margin).
pub fn pixels_per_unit(vertices: &[[f64; 3]], view: View, size: (u32, u32)) -> f64 {
    let (_, right, up) = view.frame();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &p in vertices {
        let q = [dot(p, right), dot(p, up)];
        for a in 0..2 {
            lo[a] = lo[a].min(q[a]);
            hi[a] = hi[a].max(q[a]);
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
    0.9 * (size.0.min(size.1) as f64) / span
}

/// Renders as [`render_with_edges`] into the middle of a larger picture and adds the
/// caption: the title on top, the view and the note below, a 10 mm scale bar, and the colour
/// bar (blue-white-red, labelled at both ends and the middle) on the right.
pub fn render_captioned(
    vertices: &[[f64; 3]],
    triangles: &[[u32; 3]],
    vertex_scalars: Option<&[f64]>,
    edges: &[[u32; 2]],
    view: View,
    size: (u32, u32),
    caption: &Caption,
) -> RgbImage {
    let (w, h) = size;
    let bar_w = if caption.colours.is_some() { 150 } else { 0 };
    let inner = (
        w.saturating_sub(bar_w).max(64),
        h.saturating_sub(110).max(64),
    );
    let picture = render_with_edges(vertices, triangles, vertex_scalars, edges, view, inner);
    let mut img = RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    image::imageops::overlay(&mut img, &picture, 0, 60);
    let per_mm = pixels_per_unit(vertices, view, inner);
    draw_caption(&mut img, caption, per_mm, bar_w, inner);
    img
}

/// Puts an already rendered `picture` of `vertices` (as [`render_rgb`] made it, its size
/// leaving 200 pixels on the right and 110 below) into a captioned frame of `size`: title,
/// view, scale bar and the caption's legend on the right.
pub fn frame_captioned(
    picture: &RgbImage,
    vertices: &[[f64; 3]],
    view: View,
    size: (u32, u32),
    caption: &Caption,
) -> RgbImage {
    let (w, h) = size;
    let inner = picture.dimensions();
    let mut img = RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    image::imageops::overlay(&mut img, picture, 0, 60);
    let per_mm = pixels_per_unit(vertices, view, inner);
    draw_caption(&mut img, caption, per_mm, w.saturating_sub(inner.0), inner);
    img
}

fn draw_caption(img: &mut RgbImage, caption: &Caption, per_mm: f64, bar_w: u32, inner: (u32, u32)) {
    use plotters::prelude::*;
    crate::plot::init_fonts();
    let (w, h) = img.dimensions();
    let root = BitMapBackend::with_buffer(img, (w, h)).into_drawing_area();
    let font = |px: u32| ("sans-serif", px).into_font().color(&BLACK);
    let _ = root.draw(&Text::new(caption.title.clone(), (12, 14), font(22)));
    let bottom = 60 + inner.1 as i32;
    let _ = root.draw(&Text::new(
        format!("view: {}", caption.view),
        (12, bottom + 8),
        font(16),
    ));
    if let Some(note) = &caption.note {
        let _ = root.draw(&Text::new(note.clone(), (12, bottom + 28), font(16)));
    }
    // 10 mm scale bar at the bottom right of the picture.
    let len = (10.0 * per_mm).round() as i32;
    if len > 4 && len < inner.0 as i32 / 2 {
        let x1 = inner.0 as i32 - 60;
        let y = bottom + 16;
        let _ = root.draw(&PathElement::new(
            vec![(x1 - len, y), (x1, y)],
            BLACK.stroke_width(3),
        ));
        let _ = root.draw(&Text::new("10 mm", (x1 - len, y + 6), font(15)));
    }
    if let Some((lo, hi, label)) = &caption.colours {
        let x0 = (w - bar_w) as i32 + 20;
        let (top, bot) = (80i32, 60 + inner.1 as i32 - 20);
        for y in top..bot {
            let t = 1.0 - (y - top) as f64 / (bot - top) as f64;
            let c = colour_map(t).map(|k| (255.0 * k).round() as u8);
            let _ = root.draw(&Rectangle::new(
                [(x0, y), (x0 + 24, y + 1)],
                RGBColor(c[0], c[1], c[2]).filled(),
            ));
        }
        let _ = root.draw(&Rectangle::new(
            [(x0, top), (x0 + 24, bot)],
            BLACK.stroke_width(1),
        ));
        for (t, v) in [(0.0, *hi), (0.5, 0.5 * (lo + hi)), (1.0, *lo)] {
            let y = top + ((bot - top) as f64 * t) as i32;
            let _ = root.draw(&Text::new(format!("{v:.3}"), (x0 + 30, y - 8), font(15)));
        }
        let _ = root.draw(&Text::new(label.clone(), (x0 - 10, top - 24), font(15)));
    }
    for (k, (name, c)) in caption.legend.iter().enumerate() {
        let x0 = inner.0 as i32 + 10;
        let y = 90 + 28 * k as i32;
        let rgb = c.map(|v| (255.0 * v.clamp(0.0, 1.0)).round() as u8);
        let _ = root.draw(&Rectangle::new(
            [(x0, y), (x0 + 18, y + 18)],
            RGBColor(rgb[0], rgb[1], rgb[2]).filled(),
        ));
        let _ = root.draw(&Text::new(name.clone(), (x0 + 24, y + 1), font(14)));
    }
    let _ = root.present();
}

/// Encodes `img` as PNG and writes it whole or not at all.
///
/// # Errors
/// When encoding fails or the file cannot be written.
pub fn save_png(img: &RgbImage, path: &Path) -> Result<()> {
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ColorType::Rgb8,
        )
        .with_context(|| format!("cannot encode {}", path.display()))?;
    crate::output::write_bytes(path, &bytes)
}

use image::ImageEncoder;

/// Blue (0) - white (0.5) - red (1).
fn colour_map(t: f64) -> [f64; 3] {
    let t = t.clamp(0.0, 1.0);
    if t < 0.5 {
        let u = t / 0.5;
        [0.23 + 0.77 * u, 0.30 + 0.70 * u, 0.75 + 0.25 * u]
    } else {
        let u = (t - 0.5) / 0.5;
        [1.0 - 0.3 * u, 1.0 - 0.98 * u, 1.0 - 0.85 * u]
    }
}

fn vertex_normals(v: &[[f64; 3]], tris: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut n = vec![[0.0; 3]; v.len()];
    for t in tris {
        let [a, b, c] = t.map(|i| v[i as usize]);
        let f = cross(sub(b, a), sub(c, a));
        for &i in t {
            n[i as usize] = add(n[i as usize], f);
        }
    }
    n.into_iter().map(normalize).collect()
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        scale(a, 1.0 / n)
    } else {
        [0.0, 0.0, 1.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visible_edges_are_drawn_and_hidden_ones_are_not() {
        // a square facing the camera (y = 0) and one behind it (y = 10), same outline
        let v = [
            [0.0, 0.0, 0.0],
            [10.0, 0.0, 0.0],
            [10.0, 0.0, 10.0],
            [0.0, 0.0, 10.0],
            [0.0, 10.0, 0.0],
            [10.0, 10.0, 0.0],
            [10.0, 10.0, 10.0],
            [0.0, 10.0, 10.0],
        ];
        let tris = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        let dark = |img: &RgbImage| img.pixels().filter(|p| p.0[0] < 100).count();
        let plain = render_with_edges(&v, &tris, None, &[], View::Front, (64, 64));
        // the front square's diagonal 1-3 is visible, the back square's 5-7 is hidden
        let front = render_with_edges(&v, &tris, None, &[[1, 3]], View::Front, (64, 64));
        let back = render_with_edges(&v, &tris, None, &[[5, 7]], View::Front, (64, 64));
        assert_eq!(dark(&plain), 0);
        assert!(dark(&front) > 40, "{} edge pixels", dark(&front));
        assert_eq!(dark(&back), 0);
    }

    #[test]
    fn a_triangle_is_drawn_and_shaded() {
        let v = [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 0.0, 10.0]];
        let img = render_with_edges(&v, &[[0, 1, 2]], None, &[], View::Front, (64, 64));
        let grey = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(grey > 64 * 64 / 4, "{grey} pixels drawn");
    }
}
