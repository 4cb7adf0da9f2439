//! Loader for folders of turntable images named like COIL-20/COIL-100: `obj{N}__{P}.png`, object `N`
//! photographed at pose `P`, poses in steps of `pose_step_deg` degrees (5 for COIL, so `P` runs over
//! 0..72). The pose angle `P * pose_step_deg` goes to a view bin with [`crate::view_bin`]; every object
//! number becomes a class (`"obj{N}"`, sorted by `N`).
//!
//! Images are decoded with the `png` crate (its allocation limits apply; 8- or 16-bit, grey, grey +
//! alpha, RGB, RGBA or palette), converted to grey `0.299 R + 0.587 G + 0.114 B` in `[0, 1]` (alpha
//! ignored), reduced to a working size by area averaging (by default the longer side to
//! [`DEFAULT_MAX_SIDE`] = 32 pixels, see [`CoilParams::max_side`]), and averaged over `pool x pool`
//! blocks into a row-major feature vector. All images of a folder must have the same size (checked
//! on the decoded size, before reduction). [`load_dir`] decodes and reduces one image at a time,
//! so a folder costs about `max_side^2` values per image plus one full-size image; a folder of one
//! object is refused ([`Error::OneClass`]). COIL itself (Columbia University) is not shipped; users point
//! [`load_dir`] at their own copy, obtained under the publisher's terms.

use std::path::Path;

use crate::dataset::{Dataset, Sample, Sensor, view_bin};
use crate::error::{Error, Result, io};
use crate::limits::{Limits, read_file};

/// Largest image accepted by default, in pixels (protects against headers declaring huge sizes;
/// raise [`Limits::max_pixels`] for larger images).
pub const MAX_PIXELS: u64 = 1 << 24;

/// A decoded grey image, values in `[0, 1]`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct GrayImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height` grey levels in `[0, 1]`.
    pub pixels: Vec<f64>,
}

/// Splits a COIL-style file name `obj{N}__{P}.png` into `(N, P)`; `None` for any other name.
///
/// ```
/// assert_eq!(datasets::coil::parse_name("obj12__35.png"), Some((12, 35)));
/// assert_eq!(datasets::coil::parse_name("obj12_35.png"), None);
/// ```
pub fn parse_name(name: &str) -> Option<(usize, usize)> {
    let rest = name.strip_prefix("obj")?.strip_suffix(".png")?;
    let (n, p) = rest.split_once("__")?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !digits(n) || !digits(p) {
        return None;
    }
    Some((n.parse().ok()?, p.parse().ok()?))
}

/// Decodes a PNG into a grey image, with the pixel cap of [`Limits::default`]
/// ([`MAX_PIXELS`]); see [`decode_png_with`].
///
/// # Errors
/// [`Error::Png`] for anything the decoder rejects; [`Error::LimitExceeded`] for a header
/// declaring more than the cap of pixels (checked before any pixel buffer is allocated);
/// [`Error::Binary`] for an image of zero size, or one larger than the file could hold
/// compressed (deflate's ratio is at most 1032:1), also before allocating.
///
/// ```
/// // A 1x1 8-bit grey PNG with value 255.
/// let mut bytes = Vec::new();
/// {
///     let mut enc = png::Encoder::new(&mut bytes, 1, 1);
///     enc.set_color(png::ColorType::Grayscale);
///     enc.write_header().unwrap().write_image_data(&[255]).unwrap();
/// }
/// let img = datasets::coil::decode_png(&bytes, "one.png")?;
/// assert_eq!(img.pixels, vec![1.0]);
/// assert!(datasets::coil::decode_png(b"\x89PNG garbage", "bad.png").is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn decode_png(bytes: &[u8], file: &str) -> Result<GrayImage> {
    decode_png_with(bytes, file, &Limits::default())
}

/// [`decode_png`] with the cap `limits.max_pixels` (also given to the `png` decoder as its
/// byte limit, so its own buffers stay within the same budget).
///
/// # Errors
/// As [`decode_png`].
///
/// ```
/// let mut bytes = Vec::new();
/// {
///     let mut enc = png::Encoder::new(&mut bytes, 4, 4);
///     enc.set_color(png::ColorType::Grayscale);
///     enc.write_header().unwrap().write_image_data(&[0; 16]).unwrap();
/// }
/// let small = datasets::Limits { max_pixels: 15, ..Default::default() };
/// let err = datasets::coil::decode_png_with(&bytes, "four.png", &small).unwrap_err();
/// assert!(err.to_string().contains("4 x 4"), "{err}");
/// ```
pub fn decode_png_with(bytes: &[u8], file: &str, limits: &Limits) -> Result<GrayImage> {
    let png_err = |source| Error::Png { file: file.to_string(), source };
    // 8 bytes per pixel (16-bit RGBA) is the most a decoded frame holds, plus a little slack.
    let png_bytes = usize::try_from(limits.max_pixels.saturating_mul(8).saturating_add(1 << 20)).unwrap_or(usize::MAX);
    let mut decoder = png::Decoder::new_with_limits(std::io::Cursor::new(bytes), png::Limits { bytes: png_bytes });
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let (w, h, raw) = {
        let info = decoder.read_header_info().map_err(png_err)?;
        (info.width, info.height, info.raw_bytes())
    };
    let pixels = u64::from(w) * u64::from(h);
    if pixels == 0 {
        return Err(Error::Binary {
            file: file.to_string(),
            offset: 16,
            message: format!("image of {w} x {h} pixels"),
        });
    }
    if pixels > limits.max_pixels {
        return Err(Error::limit(
            file,
            format!("PNG header declares {w} x {h} pixels"),
            limits.max_pixels,
            "max_pixels",
        ));
    }
    // Deflate inflates at most 1032:1, so a file this short cannot hold the declared image:
    // refuse it before allocating the frame buffer (a 50-byte header declaring 16 Mpx).
    if raw as u64 > (bytes.len() as u64).saturating_mul(1032).saturating_add(1 << 10) {
        return Err(Error::Binary {
            file: file.to_string(),
            offset: 16,
            message: format!(
                "the header declares {w} x {h} pixels ({raw} bytes of image data), more than {} bytes of PNG can hold",
                bytes.len()
            ),
        });
    }
    let mut reader = decoder.read_info().map_err(png_err)?;
    let size = reader.output_buffer_size().ok_or_else(|| Error::Binary {
        file: file.to_string(),
        offset: 16,
        message: "output buffer size overflows".into(),
    })?;
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(png_err)?;
    let (width, height) = (info.width as usize, info.height as usize);
    let channels = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => {
            return Err(Error::Binary { file: file.into(), offset: 0, message: "palette not expanded".into() });
        }
    };
    if info.bit_depth != png::BitDepth::Eight || info.line_size < width * channels {
        return Err(Error::Binary {
            file: file.into(),
            offset: 0,
            message: format!("unexpected decoded layout: {:?}, line size {}", info.bit_depth, info.line_size),
        });
    }
    let mut out = Vec::with_capacity(width * height);
    for row in buf.chunks(info.line_size).take(height) {
        for px in row[..width * channels].chunks_exact(channels) {
            let g = if channels >= 3 {
                0.299 * f64::from(px[0]) + 0.587 * f64::from(px[1]) + 0.114 * f64::from(px[2])
            } else {
                f64::from(px[0])
            };
            out.push(g / 255.0);
        }
    }
    if out.len() != width * height {
        return Err(Error::Binary { file: file.into(), offset: 0, message: "truncated image data".into() });
    }
    Ok(GrayImage { width, height, pixels: out })
}

/// Block-averages a grey image over `pool x pool` blocks (rows and columns beyond a whole block are
/// dropped), row-major.
///
/// # Errors
/// [`Error::InvalidParameter`] if `pool` is 0 or larger than a side of the image.
///
/// ```
/// let img = datasets::coil::GrayImage { width: 2, height: 2, pixels: vec![0.0, 1.0, 1.0, 0.0] };
/// assert_eq!(datasets::coil::pool(&img, 2)?, vec![0.5]);
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn pool(img: &GrayImage, pool: usize) -> Result<Vec<f64>> {
    if pool == 0 || pool > img.width || pool > img.height {
        return Err(Error::param("pool", format!("{pool} must lie in 1..={}", img.width.min(img.height))));
    }
    let (w, h) = (img.width / pool, img.height / pool);
    let mut out = vec![0.0; w * h];
    let norm = 1.0 / (pool * pool) as f64;
    for r in 0..h * pool {
        for c in 0..w * pool {
            out[(r / pool) * w + c / pool] += img.pixels[r * img.width + c] * norm;
        }
    }
    Ok(out)
}

/// The default working size of [`CoilParams::max_side`]: images are reduced so that their longer
/// side is at most 32 pixels (1024 features for a square image).
pub const DEFAULT_MAX_SIDE: usize = 32;

/// The size an image of `width x height` pixels is reduced to so that its longer side is at most
/// `max_side`, keeping the aspect ratio (the shorter side is rounded, and at least 1). An image
/// that already fits is kept as it is.
///
/// ```
/// assert_eq!(datasets::coil::working_size(128, 128, 32), (32, 32));
/// assert_eq!(datasets::coil::working_size(640, 480, 32), (32, 24));
/// assert_eq!(datasets::coil::working_size(20, 10, 32), (20, 10));
/// assert_eq!(datasets::coil::working_size(1000, 1, 32), (32, 1));
/// ```
pub fn working_size(width: usize, height: usize, max_side: usize) -> (usize, usize) {
    let long = width.max(height);
    if long <= max_side || max_side == 0 {
        return (width, height);
    }
    let scale = |n: usize| ((n as f64 * max_side as f64 / long as f64).round() as usize).clamp(1, max_side);
    (scale(width), scale(height))
}

/// Resamples a grey image to `width x height` by area averaging: every output pixel is the mean of
/// the input area it covers, input pixels cut by a pixel boundary counting with the fraction inside.
/// Meant for reducing (enlarging works too, by replicating pixels).
///
/// # Errors
/// [`Error::InvalidParameter`] for a zero target side or an empty input image;
/// [`Error::DimensionMismatch`] if `img.pixels` does not hold `width * height` values.
///
/// ```
/// use datasets::coil::{resize_area, GrayImage};
/// let img = GrayImage { width: 3, height: 1, pixels: vec![0.0, 0.3, 0.9] };
/// let small = resize_area(&img, 2, 1)?;
/// // Output pixel 0 covers input pixels 0 and half of 1; pixel 1 the other half and pixel 2.
/// assert!((small.pixels[0] - 0.1).abs() < 1e-12 && (small.pixels[1] - 0.7).abs() < 1e-12);
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn resize_area(img: &GrayImage, width: usize, height: usize) -> Result<GrayImage> {
    if width == 0 || height == 0 {
        return Err(Error::param("size", format!("target size {width} x {height} has a zero side")));
    }
    if img.width == 0 || img.height == 0 {
        return Err(Error::param("image", format!("cannot resize an image of {} x {} pixels", img.width, img.height)));
    }
    if img.pixels.len() != img.width * img.height {
        return Err(Error::dim("image pixels", img.width * img.height, img.pixels.len()));
    }
    // Separable: along rows (to `width` columns), then along columns (to `height` rows).
    let cols = weights(img.width, width);
    let rows = weights(img.height, height);
    let mut tmp = vec![0.0; img.height * width];
    for r in 0..img.height {
        let src = &img.pixels[r * img.width..(r + 1) * img.width];
        for (c, w) in cols.iter().enumerate() {
            tmp[r * width + c] = w.iter().map(|&(i, f)| src[i] * f).sum();
        }
    }
    let mut pixels = vec![0.0; width * height];
    for (r, w) in rows.iter().enumerate() {
        for c in 0..width {
            pixels[r * width + c] = w.iter().map(|&(i, f)| tmp[i * width + c] * f).sum();
        }
    }
    Ok(GrayImage { width, height, pixels })
}

/// For each of `n_out` output cells over `n_in` input cells, the input cells it overlaps and
/// the weights (overlap / output cell length, summing to 1).
fn weights(n_in: usize, n_out: usize) -> Vec<Vec<(usize, f64)>> {
    let step = n_in as f64 / n_out as f64;
    (0..n_out)
        .map(|o| {
            let (a, b) = (o as f64 * step, (o + 1) as f64 * step);
            let first = a.floor() as usize;
            let last = (b.ceil() as usize).min(n_in);
            (first..last)
                .filter_map(|i| {
                    let overlap = (b.min(i as f64 + 1.0) - a.max(i as f64)) / step;
                    (overlap > 1e-12).then_some((i, overlap))
                })
                .collect()
        })
        .collect()
}

/// Reduces `img` to its working size for `max_side` ([`working_size`], [`resize_area`]); an
/// image that fits, or `max_side = None`, is returned unchanged.
///
/// # Errors
/// [`Error::InvalidParameter`] for `max_side = Some(0)`; as [`resize_area`].
///
/// ```
/// use datasets::coil::{reduce, GrayImage};
/// let img = GrayImage { width: 4, height: 2, pixels: vec![1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0] };
/// let r = reduce(img, Some(2))?;
/// assert_eq!((r.width, r.height, r.pixels), (2, 1, vec![1.0, 0.0]));
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn reduce(img: GrayImage, max_side: Option<usize>) -> Result<GrayImage> {
    match max_side {
        None => Ok(img),
        Some(0) => Err(Error::param("max_side", "must be positive (or None to keep the full size)")),
        Some(m) => {
            let (w, h) = working_size(img.width, img.height, m);
            if (w, h) == (img.width, img.height) { Ok(img) } else { resize_area(&img, w, h) }
        }
    }
}

/// Settings of [`load_dir`] and [`from_images`], not yet checked ([`CoilParams::check`] gives the
/// [`CoilSpec`] they take).
///
/// ```
/// use datasets::coil::CoilParams;
/// let spec = CoilParams::new().n_views(8).pool(2).max_side(None).check()?;
/// assert_eq!((spec.params().n_views, spec.params().max_side), (8, None));
/// assert!(CoilParams::new().pose_step_deg(0.0).check().is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoilParams {
    /// Number of view bins.
    pub n_views: usize,
    /// Degrees between consecutive poses (5 for COIL).
    pub pose_step_deg: f64,
    /// The working size: every image whose longer side exceeds `max_side` pixels is reduced by
    /// area averaging ([`reduce`]) right after decoding, before pooling, so the memory a folder
    /// takes is bounded by `max_side^2` values per image whatever the image size. `None` keeps
    /// the full size. Default: `Some(`[`DEFAULT_MAX_SIDE`]`)`, 32 pixels.
    pub max_side: Option<usize>,
    /// Side of the averaging blocks, applied to the working-size image.
    pub pool: usize,
}

impl Default for CoilParams {
    /// 12 views, 5-degree poses, images reduced to a longer side of 32 pixels, no pooling.
    fn default() -> Self {
        CoilParams { n_views: 12, pose_step_deg: 5.0, max_side: Some(DEFAULT_MAX_SIDE), pool: 1 }
    }
}

impl CoilParams {
    /// The defaults: 12 views, 5-degree poses, a working size of 32 pixels, no pooling.
    pub fn new() -> Self {
        Self::default()
    }
    /// Set the number of view bins.
    pub fn n_views(mut self, n: usize) -> Self {
        self.n_views = n;
        self
    }
    /// Set the degrees between consecutive poses.
    pub fn pose_step_deg(mut self, deg: f64) -> Self {
        self.pose_step_deg = deg;
        self
    }
    /// Set (or with `None` remove) the working size.
    pub fn max_side(mut self, max_side: Option<usize>) -> Self {
        self.max_side = max_side;
        self
    }
    /// Set the side of the averaging blocks.
    pub fn pool(mut self, pool: usize) -> Self {
        self.pool = pool;
        self
    }

    /// Check every setting: a positive, finite `pose_step_deg`; a positive `max_side` (or `None`);
    /// a positive `n_views` and `pool`. (Whether `pool` fits the images is known only once they are
    /// read.)
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming the first bad setting.
    pub fn check(&self) -> Result<CoilSpec> {
        if !(self.pose_step_deg.is_finite() && self.pose_step_deg > 0.0) {
            return Err(Error::setting("pose_step_deg", self.pose_step_deg, "must be positive and finite"));
        }
        if self.max_side == Some(0) {
            return Err(Error::setting("max_side", 0, "must be positive (or None to keep the full size)"));
        }
        if self.n_views == 0 {
            return Err(Error::setting("n_views", 0, "must be positive"));
        }
        if self.pool == 0 {
            return Err(Error::setting("pool", 0, "must be positive"));
        }
        Ok(CoilSpec { params: *self })
    }
}

/// Checked COIL settings ([`CoilParams::check`]): what [`load_dir`] and [`from_images`] take.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CoilSpec {
    params: CoilParams,
}

impl CoilSpec {
    /// The checked settings.
    pub fn params(&self) -> &CoilParams {
        &self.params
    }
}

/// The file-name pattern of COIL-style images.
pub const PATTERN: &str = "obj{N}__{P}.png";
const PATTERN_HINT: &str = "N: object number, P: pose index, both decimal";

/// Builds a data set from `(file name, image)` pairs whose names follow `obj{N}__{P}.png`.
///
/// # Errors
/// [`Error::FileName`] for a name that does not follow the pattern; [`Error::ImageSize`] for an
/// image of another size than the first (naming both files, both sizes and the object);
/// [`Error::InvalidParameter`] for no images or a `pool` larger than the (working-size) images
/// (naming the file and the object); [`Error::OneClass`] if every image shows the same object.
///
/// ```
/// use datasets::coil::{from_images, CoilParams, GrayImage};
/// let img = |v: f64| GrayImage { width: 2, height: 1, pixels: vec![v, v] };
/// let d = from_images(&[("obj3__0.png".into(), img(0.0)), ("obj1__40.png".into(), img(1.0))], &CoilParams::new().check()?)?;
/// assert_eq!(d.class_names(), &["obj1", "obj3"]);
/// assert_eq!((d.samples()[0].class, d.samples()[1].view), (1, 6)); // 200 degrees -> bin 6 of 12
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn from_images(images: &[(String, GrayImage)], spec: &CoilSpec) -> Result<Dataset> {
    build(images, spec.params(), "the image list")
}

/// An image side for an error message (PNG sides are `u32`; a larger in-memory image saturates).
fn side(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// One parsed, reduced image: its name, object number, pose index and feature vector.
struct Entry {
    obj: usize,
    pose: usize,
    features: Vec<f64>,
}

/// The feature vector of one image: the working size ([`CoilParams::max_side`]), then pooling.
/// `first` is the first image's name and size, which every image must share; `source` names the
/// folder or list in errors.
fn entry(name: &str, img: &GrayImage, first: (&str, usize, usize), cfg: &CoilParams, source: &str) -> Result<Entry> {
    let (obj, pose) = parse_name(name).ok_or_else(|| Error::FileName {
        folder: source.to_string(),
        file: name.to_string(),
        pattern: PATTERN,
        hint: PATTERN_HINT,
    })?;
    let (first_name, first_width, first_height) = first;
    if (img.width, img.height) != (first_width, first_height) {
        return Err(Error::ImageSize {
            folder: source.to_string(),
            file: name.to_string(),
            object: format!("obj{obj}"),
            width: side(img.width),
            height: side(img.height),
            first_file: first_name.to_string(),
            first_width: side(first_width),
            first_height: side(first_height),
        });
    }
    let located = |e: Error| match e {
        Error::InvalidParameter { name: param, message } => Error::InvalidParameter {
            name: param,
            message: format!("{source}: `{name}` (object `obj{obj}`, {} x {}): {message}", img.width, img.height),
        },
        other => other,
    };
    let reduced;
    let work = match cfg.max_side {
        Some(m) if m > 0 && working_size(img.width, img.height, m) != (img.width, img.height) => {
            let (w, h) = working_size(img.width, img.height, m);
            reduced = resize_area(img, w, h).map_err(located)?;
            &reduced
        }
        _ => img,
    };
    let features = pool(work, cfg.pool).map_err(located)?;
    Ok(Entry { obj, pose, features })
}

/// [`from_images`], naming `source` (a folder, or "the image list") in errors.
fn build(images: &[(String, GrayImage)], cfg: &CoilParams, source: &str) -> Result<Dataset> {
    let (first_name, first) =
        images.first().ok_or_else(|| Error::param("images", format!("{source}: no images named like `{PATTERN}`")))?;
    let first = (first_name.as_str(), first.width, first.height);
    let entries = images.iter().map(|(name, img)| entry(name, img, first, cfg, source)).collect::<Result<Vec<_>>>()?;
    assemble(entries, cfg, source)
}

/// The data set of parsed images: classes are the object numbers in increasing order; one object
/// only is refused.
fn assemble(entries: Vec<Entry>, cfg: &CoilParams, source: &str) -> Result<Dataset> {
    let mut objects: Vec<usize> = entries.iter().map(|e| e.obj).collect();
    objects.sort_unstable();
    objects.dedup();
    if objects.len() < 2 {
        return Err(Error::OneClass {
            part: source.to_string(),
            class_name: format!("obj{}", objects[0]),
            n_samples: entries.len(),
        });
    }
    let dim = entries[0].features.len();
    let samples = entries
        .into_iter()
        .enumerate()
        .map(|(i, e)| {
            Ok(Sample {
                class: objects.binary_search(&e.obj).unwrap_or(0),
                view: view_bin(e.pose as f64 * cfg.pose_step_deg, cfg.n_views)?,
                features: vec![e.features],
                group: i,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let names = objects.iter().map(|o| format!("obj{o}")).collect();
    Dataset::new("COIL-style turntable images", names, cfg.n_views, vec![Sensor::new("camera", dim)], samples)
}

/// Loads every `obj{N}__{P}.png` file of `dir` (sorted by name, not recursing) with
/// [`decode_png`] and [`from_images`], with the caps of [`Limits::default`]; see
/// [`load_dir_with`]. Entries that are not `.png` files (sub-folders, notes, thumbnails of other
/// formats) are skipped; a `.png` file whose name does not follow the pattern is an error, never
/// skipped silently.
///
/// # Errors
/// [`Error::Io`] for unreadable folders or files; [`Error::NoImages`] naming the folder and the
/// pattern if no file matches (saying whether the folder is empty or what it holds);
/// [`Error::FileName`] naming the folder and the file for a `.png` of another name;
/// [`Error::LimitExceeded`] for a file above [`Limits::max_file_bytes`] or an image above
/// [`Limits::max_pixels`]; the errors of [`decode_png`] (with the file's path) and of
/// [`from_images`] (with the folder), among them [`Error::OneClass`] for a folder of one object.
///
/// ```no_run
/// let d = datasets::coil::load_dir("coil-100", &datasets::coil::CoilParams::new().pool(4).check()?)?;
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn load_dir(dir: impl AsRef<Path>, spec: &CoilSpec) -> Result<Dataset> {
    load_dir_with(dir, spec, &Limits::default())
}

/// [`load_dir`] with the caps of `limits` (file bytes, pixels).
///
/// # Errors
/// As [`load_dir`].
///
/// ```
/// let dir = std::env::temp_dir().join(format!("coil-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// std::fs::write(dir.join("notes.txt"), "not an image").unwrap();
/// let err = datasets::coil::load_dir_with(&dir, &datasets::coil::CoilSpec::default(), &Default::default()).unwrap_err();
/// assert!(err.to_string().contains("obj{N}__{P}.png") && err.to_string().contains("notes.txt"), "{err}");
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn load_dir_with(dir: impl AsRef<Path>, spec: &CoilSpec, limits: &Limits) -> Result<Dataset> {
    let cfg = spec.params();
    let dir = dir.as_ref();
    let folder = dir.display().to_string();
    let mut names = Vec::new();
    let mut skipped = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io(dir))? {
        let entry = entry.map_err(io(dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_png = name.to_ascii_lowercase().ends_with(".png");
        if entry.path().is_file() && is_png {
            if parse_name(&name).is_none() {
                return Err(Error::FileName { folder, file: name, pattern: PATTERN, hint: PATTERN_HINT });
            }
            names.push(name);
        } else {
            skipped.push(name);
        }
    }
    if names.is_empty() {
        skipped.sort();
        let detail = match skipped.len() {
            0 => "the folder is empty".to_string(),
            n => {
                let shown: Vec<String> = skipped.iter().take(3).map(|s| format!("`{s}`")).collect();
                let more = if n > 3 { ", ..." } else { "" };
                format!("it holds {n} other entr{}: {}{more}", if n == 1 { "y" } else { "ies" }, shown.join(", "))
            }
        };
        return Err(Error::NoImages { folder, pattern: PATTERN, detail });
    }
    names.sort();
    // One image at a time: decode, reduce to the working size, pool; only the features are kept.
    let mut first: Option<(String, usize, usize)> = None;
    let mut entries = Vec::with_capacity(names.len());
    for name in names {
        let path = dir.join(&name);
        let bytes = read_file(&path, limits)?;
        let img = decode_png_with(&bytes, &path.display().to_string(), limits)?;
        let (first_name, w, h) = first.get_or_insert_with(|| (name.clone(), img.width, img.height));
        entries.push(entry(&name, &img, (first_name.as_str(), *w, *h), cfg, &folder)?);
    }
    assemble(entries, cfg, &folder)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encode(w: u32, h: u32, color: png::ColorType, depth: png::BitDepth, data: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(color);
        enc.set_depth(depth);
        enc.write_header().unwrap().write_image_data(data).unwrap();
        out
    }

    #[test]
    fn decodes_colour_types_to_grey() {
        let rgb = encode(2, 1, png::ColorType::Rgb, png::BitDepth::Eight, &[255, 0, 0, 0, 0, 255]);
        let img = decode_png(&rgb, "rgb").unwrap();
        assert!((img.pixels[0] - 0.299).abs() < 1e-12 && (img.pixels[1] - 0.114).abs() < 1e-12);
        let g16 = encode(1, 2, png::ColorType::Grayscale, png::BitDepth::Sixteen, &[0x80, 0x00, 0xff, 0xff]);
        let img = decode_png(&g16, "g16").unwrap();
        assert_eq!((img.width, img.height), (1, 2));
        assert!((img.pixels[0] - 128.0 / 255.0).abs() < 1e-12 && img.pixels[1] == 1.0);
        let ga = encode(1, 1, png::ColorType::GrayscaleAlpha, png::BitDepth::Eight, &[51, 0]);
        assert!((decode_png(&ga, "ga").unwrap().pixels[0] - 0.2).abs() < 1e-12);
        // Truncated file: typed error, not a panic.
        assert!(matches!(decode_png(&rgb[..rgb.len() - 12], "cut"), Err(Error::Png { .. })));
    }

    #[test]
    fn rejects_odd_names_and_sizes() {
        assert_eq!(parse_name("obj__1.png"), None);
        assert_eq!(parse_name("obj1__.png"), None);
        assert_eq!(parse_name("obj1__2.jpg"), None);
        assert_eq!(parse_name("obj+1__2.png"), None);
        let a = GrayImage { width: 2, height: 2, pixels: vec![0.0; 4] };
        let b = GrayImage { width: 1, height: 2, pixels: vec![0.0; 2] };
        let cfg = CoilSpec::default();
        assert!(matches!(
            from_images(&[("obj1__0.png".into(), a.clone()), ("obj1__1.png".into(), b)], &cfg),
            Err(Error::ImageSize { width: 1, height: 2, first_width: 2, first_height: 2, .. })
        ));
        assert!(matches!(from_images(&[("x.png".into(), a)], &cfg), Err(Error::FileName { .. })));
    }

    #[test]
    fn bad_settings_are_named() {
        let name = |p: CoilParams| match p.check() {
            Err(Error::InvalidSetting { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        for bad in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            assert_eq!(name(CoilParams::new().pose_step_deg(bad)), "pose_step_deg");
        }
        assert_eq!(name(CoilParams::new().max_side(Some(0))), "max_side");
        assert_eq!(name(CoilParams::new().n_views(0)), "n_views");
        assert_eq!(name(CoilParams::new().pool(0)), "pool");
        assert_eq!(CoilParams::new().check().unwrap(), CoilSpec::default());
    }

    proptest::proptest! {
        #[test]
        fn valid_settings_check(
            n_views in 1usize..1000, step in 1e-3f64..360.0, max_side in proptest::option::of(1usize..10_000), pool in 1usize..64,
        ) {
            let p = CoilParams { n_views, pose_step_deg: step, max_side, pool };
            proptest::prop_assert_eq!(p.check().map(|s| *s.params()).ok(), Some(p));
        }
    }
}
