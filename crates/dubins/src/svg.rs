//! The paper's Fig. 4b as an SVG: the view circle, the views, the acquisition segments and a
//! trajectory through a sequence of views.

use plotters::prelude::*;

use crate::{Error, LegKind, Pose, Result, Scene};

/// How [`render_svg`] draws, not yet checked ([`SvgParams::check`] gives the [`SvgSpec`] that
/// [`render_svg`] takes).
///
/// ```
/// let o = dubins::SvgParams::default();
/// assert_eq!((o.width, o.height), (900, 1040));
/// let spec = dubins::SvgParams::new().width(600).height(700).title("S1").check()?;
/// assert_eq!(spec.params().title.as_deref(), Some("S1"));
/// assert!(dubins::SvgParams::new().width(0).check().is_err());
/// # Ok::<(), dubins::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SvgParams {
    /// Image width in pixels, `1..=`[`MAX_SVG_SIDE`].
    pub width: u32,
    /// Image height in pixels, `1..=`[`MAX_SVG_SIDE`].
    pub height: u32,
    /// Title above the figure; `None` for a generated one (scene numbers and route).
    pub title: Option<String>,
}

/// The largest width or height [`SvgParams::check`] accepts: plotters places pixels at `i32`
/// coordinates.
pub const MAX_SVG_SIDE: u32 = i32::MAX as u32;

impl Default for SvgParams {
    /// 900 x 1040 pixels, a generated title.
    fn default() -> Self {
        Self { width: 900, height: 1040, title: None }
    }
}

impl SvgParams {
    /// The defaults: 900 x 1040 pixels, a generated title.
    pub fn new() -> Self {
        Self::default()
    }
    /// Set the image width in pixels.
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }
    /// Set the image height in pixels.
    pub fn height(mut self, height: u32) -> Self {
        self.height = height;
        self
    }
    /// Set the title (instead of the generated one).
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    /// Check the settings: a width and a height in `1..=`[`MAX_SVG_SIDE`]; any title.
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming `width` or `height`.
    pub fn check(&self) -> Result<SvgSpec> {
        for (name, side) in [("width", self.width), ("height", self.height)] {
            if side == 0 || side > MAX_SVG_SIDE {
                return Err(Error::InvalidSetting {
                    name,
                    value: side.to_string(),
                    reason: "must be a pixel count in 1..=i32::MAX",
                });
            }
        }
        Ok(SvgSpec { params: self.clone() })
    }
}

/// Checked drawing settings ([`SvgParams::check`]), what [`render_svg`] takes; the default is
/// [`SvgParams::default`]'s.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SvgSpec {
    params: SvgParams,
}

impl SvgSpec {
    /// The checked settings.
    pub fn params(&self) -> &SvgParams {
        &self.params
    }
}

fn plot_err<E: std::fmt::Display>(e: E) -> Error {
    Error::Plot { message: e.to_string() }
}

/// A small arrowhead at `q` pointing along its heading, `size` data units long.
fn arrowhead(q: &Pose, size: f64) -> Vec<(f64, f64)> {
    let (s, c) = q.heading.sin_cos();
    let tip = (q.x + 0.5 * size * c, q.y + 0.5 * size * s);
    let back = (q.x - 0.5 * size * c, q.y - 0.5 * size * s);
    let half = 0.35 * size;
    vec![tip, (back.0 - half * s, back.1 + half * c), (back.0 + half * s, back.1 - half * c)]
}

/// Draws `scene` and the trajectory through `route` (as [`Scene::trajectory`]) and returns the
/// SVG document. Axes are in the scene's length units with equal scales; the target is the
/// cross at the origin, view `k` is labelled `k`, every view's acquisition segment is drawn
/// (the route's in red), and the transit legs are drawn in blue with arrows in the direction of
/// travel. An empty `route` draws the scene alone.
///
/// # Errors
///
/// [`Error::ViewOutOfRange`] for a bad view index, [`Error::Plot`] if plotters fails.
///
/// ```
/// use dubins::{Scene, ScenePreset, SvgParams, render_svg};
/// let scene = Scene::preset(ScenePreset::S1, 12)?;
/// let svg = render_svg(&scene, &[0, 4, 9], &SvgParams::new().check()?)?;
/// assert!(svg.starts_with("<svg"));
/// # Ok::<(), dubins::Error>(())
/// ```
pub fn render_svg(scene: &Scene, route: &[usize], spec: &SvgSpec) -> Result<String> {
    let options = spec.params();
    let r = scene.target_range();
    let rho = scene.turning_radius();
    let trajectory = if route.is_empty() { None } else { Some(scene.trajectory(route)?) };
    let step = r.min(rho) / 60.0;

    // Transit legs as point lists; they also decide the extent of the figure.
    let mut transits: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut arrows: Vec<Pose> = Vec::new();
    let mut route_segments: Vec<usize> = Vec::new();
    if let Some(t) = &trajectory {
        for leg in t.legs() {
            match leg.kind {
                LegKind::Transit { .. } => {
                    let pts = leg.path.sample(step)?;
                    transits.push(pts.iter().map(|q| (q.x, q.y)).collect());
                    arrows.push(leg.path.pose_at(0.5 * leg.path.length())?);
                }
                LegKind::Acquisition { view } => route_segments.push(view),
            }
        }
        if let Some(&first) = route.first() {
            route_segments.push(first);
        }
    }
    let half_straight = 0.5 * scene.straight_length();
    let mut extent = (r * r + half_straight * half_straight).sqrt();
    for q in transits.iter().flatten() {
        extent = extent.max(q.0.abs()).max(q.1.abs());
    }
    extent *= 1.08;

    let title = options.title.clone().unwrap_or_else(|| {
        let mut s =
            format!("R = {r}, straight = {}, turning radius = {rho}, V = {}", scene.straight_length(), scene.views());
        if let Some(t) = &trajectory {
            let names: Vec<String> = route.iter().map(ToString::to_string).collect();
            s.push_str(&format!("; route {}: {:.0} of {:.0}", names.join(" → "), t.length(), scene.distance_budget()));
        }
        s
    });

    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (options.width, options.height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let area = root.titled(&title, ("sans-serif", 18)).map_err(plot_err)?;
        // Equal scales: give both axes the plotting area's pixel aspect ratio.
        let (margin, x_label, y_label) = (15u32, 40u32, 70u32);
        let (w, h) = area.dim_in_pixel();
        let pw = f64::from(w.saturating_sub(2 * margin + y_label).max(1));
        let ph = f64::from(h.saturating_sub(2 * margin + x_label).max(1));
        // The data must span at least [-extent, extent] horizontally and
        // [-extent - legend, extent] vertically, the legend strip sitting below the circle.
        let legend = 0.38 * extent;
        let (want_w, want_h) = (2.0 * extent, 2.0 * extent + legend);
        let scale = (pw / want_w).min(ph / want_h);
        let (ex, ey) = (0.5 * pw / scale, 0.5 * ph / scale);
        let y_mid = -0.5 * legend;
        let mut chart = ChartBuilder::on(&area)
            .margin(margin)
            .x_label_area_size(x_label)
            .y_label_area_size(y_label)
            .build_cartesian_2d(-ex..ex, (y_mid - ey)..(y_mid + ey))
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(225, 225, 225))
            .x_desc("x")
            .y_desc("y")
            .label_style(("sans-serif", 13))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .draw()
            .map_err(plot_err)?;

        let grey = RGBColor(150, 150, 150);
        let circle: Vec<(f64, f64)> = (0..=360)
            .map(|k| {
                let a = f64::from(k).to_radians();
                (r * a.cos(), r * a.sin())
            })
            .collect();
        chart
            .draw_series(LineSeries::new(circle, grey.stroke_width(1)))
            .map_err(plot_err)?
            .label(format!("view circle, radius {r}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
        chart
            .draw_series(std::iter::once(Cross::new((0.0, 0.0), 8, BLACK.stroke_width(2))))
            .map_err(plot_err)?
            .label("target")
            .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));

        let seg_color = RGBColor(120, 160, 220);
        let route_color = RGBColor(210, 40, 40);
        let transit_color = RGBColor(30, 70, 170);
        let mut segments = Vec::new();
        for k in 0..scene.views() {
            let a = scene.acquisition_start(k)?;
            let b = scene.acquisition_end(k)?;
            segments.push((k, (a.x, a.y), (b.x, b.y)));
        }
        chart
            .draw_series(segments.iter().map(|&(_, a, b)| PathElement::new(vec![a, b], seg_color.stroke_width(6))))
            .map_err(plot_err)?
            .label(format!("acquisition segments, length {}", scene.straight_length()))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], seg_color.stroke_width(6)));
        if !route_segments.is_empty() {
            chart
                .draw_series(
                    segments
                        .iter()
                        .filter(|(k, _, _)| route_segments.contains(k))
                        .map(|&(_, a, b)| PathElement::new(vec![a, b], route_color.stroke_width(6))),
                )
                .map_err(plot_err)?
                .label("segments flown by the route")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], route_color.stroke_width(6)));
        }
        // Arrowheads just ahead of every segment show the direction of travel
        // (counter-clockwise).
        let arrow = extent / 30.0;
        chart
            .draw_series((0..scene.views()).map(|k| {
                let b = scene.acquisition_end(k).unwrap_or_else(|_| Pose::default());
                let (hs, hc) = b.heading.sin_cos();
                let p = Pose::new(b.x + 0.5 * arrow * hc, b.y + 0.5 * arrow * hs, b.heading);
                let color = if route_segments.contains(&k) { route_color } else { seg_color };
                Polygon::new(arrowhead(&p, arrow), color.filled())
            }))
            .map_err(plot_err)?;
        if !transits.is_empty() {
            let mut first = true;
            for pts in transits {
                let series =
                    chart.draw_series(LineSeries::new(pts, transit_color.stroke_width(2))).map_err(plot_err)?;
                if first {
                    series.label(format!("Dubins transits, turning radius {rho}")).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], transit_color.stroke_width(2))
                    });
                    first = false;
                }
            }
            chart
                .draw_series(arrows.iter().map(|q| Polygon::new(arrowhead(q, arrow), transit_color.filled())))
                .map_err(plot_err)?;
        }
        if let Some(t) = &trajectory {
            let s = t.start();
            chart
                .draw_series(std::iter::once(Circle::new((s.x, s.y), 6, RGBColor(20, 140, 60).filled())))
                .map_err(plot_err)?
                .label("start (end of the first view's segment)")
                .legend(|(x, y)| Circle::new((x + 10, y), 5, RGBColor(20, 140, 60).filled()));
        }
        // View points and their labels, placed outside the circle.
        let mut views = Vec::new();
        for k in 0..scene.views() {
            views.push((k, scene.view_pose(k)?, scene.view_azimuth(k)?));
        }
        chart
            .draw_series(views.iter().map(|(_, p, _)| Circle::new((p.x, p.y), 4, BLACK.filled())))
            .map_err(plot_err)?;
        let label_r = r + 0.06 * extent;
        chart
            .draw_series(views.iter().map(|(k, _, a)| {
                Text::new(
                    k.to_string(),
                    (label_r * a.cos(), label_r * a.sin()),
                    ("sans-serif", 16).into_font().color(&BLACK).pos(text_anchor_centre()),
                )
            }))
            .map_err(plot_err)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerMiddle)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(buf)
}

fn text_anchor_centre() -> plotters::style::text_anchor::Pos {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    Pos::new(HPos::Center, VPos::Center)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_settings_are_named() {
        let name = |p: SvgParams| match p.check() {
            Err(Error::InvalidSetting { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(SvgParams::new().width(0)), "width");
        assert_eq!(name(SvgParams::new().height(0)), "height");
        assert_eq!(name(SvgParams::new().width(MAX_SVG_SIDE + 1)), "width");
        assert_eq!(name(SvgParams::new().height(u32::MAX)), "height");
        assert_eq!(SvgParams::new().check().unwrap(), SvgSpec::default());
    }

    proptest::proptest! {
        #[test]
        fn any_positive_size_checks(width in 1..=MAX_SVG_SIDE, height in 1..=MAX_SVG_SIDE, title in proptest::option::of(".*")) {
            let p = SvgParams { width, height, title };
            proptest::prop_assert_eq!(p.check().map(|s| s.params().clone()).ok(), Some(p));
        }
    }
}
