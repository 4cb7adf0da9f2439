//! SVG figures of result rows: one accuracy chart per table and scene, bars with their 95% intervals.
//!
//! The charts are plain SVG written here (a few rectangles and labels), so they are byte-for-byte
//! reproducible and need no font or plotting back end; so are the panels of values with interval
//! bars against a swept quantity ([`interval_panels_svg`], the budget sweep's figure). The POMDP-DC
//! learning curves are line charts drawn with plotters ([`line_chart_svg`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::report::Row;
use crate::{Error, Result};

/// The accuracy chart of `rows` (one bar per row, in order) titled `title`.
///
/// ```
/// use activerec::report::accuracy_chart;
/// use activerec::report::Row;
/// let row = Row { experiment: "table2".into(), scene: "S1".into(), method: "Infor".into(), accuracy: 0.8,
///     accuracy_ci95: 0.05, remaining: Default::default(), observations: Default::default(), steps: 3.0,
///     depleted: 0.0, episodes: 100, solve_s: None, lower_bound: None, upper_bound: None,
///     vs_best_greedy: None, note: None };
/// let svg = accuracy_chart("table2, S1", &[&row]);
/// assert!(svg.starts_with("<svg") && svg.contains("Infor") && svg.contains("80.0"));
/// ```
pub fn accuracy_chart(title: &str, rows: &[&Row]) -> String {
    let label_w = 190.0;
    let bar_w = 420.0;
    let row_h = 26.0;
    let top = 44.0;
    let width = label_w + bar_w + 90.0;
    let height = top + row_h * rows.len() as f64 + 40.0;
    let x = |acc: f64| label_w + bar_w * acc.clamp(0.0, 1.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif" font-size="13">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(s, r#"<text x="{}" y="22" font-size="15" font-weight="bold">{}</text>"#, label_w, escape(title));
    // Grid at every 20%.
    for i in 0..=5 {
        let gx = x(i as f64 / 5.0);
        let _ = writeln!(
            s,
            r##"<line x1="{gx:.1}" y1="{:.1}" x2="{gx:.1}" y2="{:.1}" stroke="#ddd"/><text x="{gx:.1}" y="{:.1}" text-anchor="middle" fill="#555">{}%</text>"##,
            top - 6.0,
            top + row_h * rows.len() as f64,
            top + row_h * rows.len() as f64 + 18.0,
            i * 20
        );
    }
    for (i, r) in rows.iter().enumerate() {
        let y = top + row_h * i as f64;
        let planned = r.method.starts_with("POMDP-RC") || r.method.starts_with("POMDP-DC");
        let fill = if planned { "#c0392b" } else { "#5d7fa3" };
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"#,
            label_w - 8.0,
            y + row_h * 0.65,
            escape(&r.method)
        );
        let _ = writeln!(
            s,
            r#"<rect x="{label_w:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{fill}"/>"#,
            y + 4.0,
            x(r.accuracy) - label_w,
            row_h - 8.0
        );
        let (lo, hi) = (x(r.accuracy - r.accuracy_ci95), x(r.accuracy + r.accuracy_ci95));
        let cy = y + row_h / 2.0;
        let _ = writeln!(
            s,
            r##"<line x1="{lo:.1}" y1="{cy:.1}" x2="{hi:.1}" y2="{cy:.1}" stroke="#222"/><line x1="{lo:.1}" y1="{:.1}" x2="{lo:.1}" y2="{:.1}" stroke="#222"/><line x1="{hi:.1}" y1="{:.1}" x2="{hi:.1}" y2="{:.1}" stroke="#222"/>"##,
            cy - 5.0,
            cy + 5.0,
            cy - 5.0,
            cy + 5.0
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}">{:.1}</text>"#,
            hi.max(x(r.accuracy)) + 6.0,
            y + row_h * 0.65,
            100.0 * r.accuracy
        );
    }
    s.push_str("</svg>\n");
    s
}

pub(crate) fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Write one accuracy chart per (experiment, scene) of `rows` into `dir`, named
/// `<experiment>_<scene>.svg` (scene names reduced to letters, digits and `-`). Returns the paths.
///
/// # Errors
/// [`Error::Io`] naming the file that could not be written.
pub fn write_accuracy_charts(rows: &[Row], dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut out = Vec::new();
    for (path, svg) in accuracy_charts(rows, dir) {
        pomdp_core::io::write_atomic(&path, svg)?;
        out.push(path);
    }
    Ok(out)
}

/// The charts [`write_accuracy_charts`] writes, as `(path in dir, SVG text)`, without writing them
/// (for callers that replace several outputs together, [`pomdp_core::io::commit_all`]).
pub fn accuracy_charts(rows: &[Row], dir: &Path) -> Vec<(PathBuf, String)> {
    let mut keys: Vec<(&str, &str)> = Vec::new();
    for r in rows {
        let k = (r.experiment.as_str(), r.scene.as_str());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.into_iter()
        .map(|(experiment, scene)| {
            let group: Vec<&Row> = rows.iter().filter(|r| r.experiment == experiment && r.scene == scene).collect();
            let slug: String = scene.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect();
            let path = dir.join(format!("{experiment}_{slug}.svg"));
            (path, accuracy_chart(&format!("{experiment}, {scene}: accuracy (95% interval)"), &group))
        })
        .collect()
}

pub(crate) fn plot_err<E: std::fmt::Display>(e: E) -> Error {
    Error::input("plot", e.to_string())
}

/// A line chart as SVG text: one polyline with markers per series.
///
/// # Errors
/// [`Error::InvalidInput`] if a series is empty or plotters fails.
pub fn line_chart_svg(title: &str, x_desc: &str, y_desc: &str, series: &[(String, Vec<(f64, f64)>)]) -> Result<String> {
    let pts: Vec<(f64, f64)> = series.iter().flat_map(|s| s.1.iter().copied()).collect();
    if pts.is_empty() {
        return Err(Error::input("series", "nothing to plot"));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = |a: f64, b: f64| {
        if (b - a).abs() < 1e-12 { (a - 0.5, b + 0.5) } else { (a - 0.05 * (b - a), b + 0.05 * (b - a)) }
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1), pad(y0, y1));
    let colors = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
    ];
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (640, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(plot_err)?;
        for (i, (name, data)) in series.iter().enumerate() {
            let c = colors[i % colors.len()];
            chart
                .draw_series(LineSeries::new(data.iter().copied(), c.stroke_width(2)))
                .map_err(plot_err)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            chart.draw_series(data.iter().map(|&p| Circle::new(p, 3, c.filled()))).map_err(plot_err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(buf)
}

/// How a [`PanelSeries`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A marker at each value with its interval bar; the series are set a little apart along x so
    /// that their bars do not overlap.
    Points,
    /// A dashed line through the values with small markers and no bars (a bound, say).
    Line,
}

/// One series of a [`Panel`]: a value and the half-width of its interval per x position of the
/// panel (`None` where the series has no value).
#[derive(Debug, Clone, PartialEq)]
pub struct PanelSeries {
    /// Its name in the legend; series of the same name share a colour across panels.
    pub name: String,
    /// How it is drawn.
    pub style: SeriesStyle,
    /// `(value, half-width)` per x position, values in [0, 1].
    pub values: Vec<Option<(f64, f64)>>,
}

/// One small chart of [`interval_panels_svg`]: categorical x positions, one per tick label.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The panel's title.
    pub title: String,
    /// What the x axis sweeps.
    pub x_label: String,
    /// The x positions' labels, left to right.
    pub ticks: Vec<String>,
    /// The series drawn.
    pub series: Vec<PanelSeries>,
}

/// Side-by-side panels of values in [0, 1] with 95% interval bars, sharing one y scale (shown in
/// percent) and one legend, as plain SVG text.
///
/// ```
/// use activerec::report::{Panel, PanelSeries, SeriesStyle, interval_panels_svg};
/// let panel = Panel {
///     title: "distance budget".into(),
///     x_label: "times S1's".into(),
///     ticks: vec!["0.5x".into(), "1x".into()],
///     series: vec![
///         PanelSeries { name: "POMDP-RC".into(), style: SeriesStyle::Points, values: vec![Some((0.7, 0.03)), Some((0.8, 0.02))] },
///         PanelSeries { name: "U(b0)/r_c".into(), style: SeriesStyle::Line, values: vec![Some((0.9, 0.0)), None] },
///     ],
/// };
/// let svg = interval_panels_svg("sweep", "accuracy (%)", &[panel])?;
/// assert!(svg.starts_with("<svg") && svg.contains("POMDP-RC") && svg.contains("0.5x"));
/// assert!(interval_panels_svg("sweep", "accuracy (%)", &[]).is_err());
/// // A series must have one value (or None) per x position.
/// let mut short = panel_of_one_value();
/// short.ticks.push("2x".into());
/// let e = interval_panels_svg("sweep", "accuracy (%)", &[short]).unwrap_err().to_string();
/// assert!(e.contains("series `POMDP-RC` of panel `p`") && e.contains("1 values for 2 x positions"), "{e}");
/// # fn panel_of_one_value() -> Panel {
/// #     let series = vec![PanelSeries { name: "POMDP-RC".into(), style: SeriesStyle::Points, values: vec![Some((0.5, 0.1))] }];
/// #     Panel { title: "p".into(), x_label: "x".into(), ticks: vec!["1x".into()], series }
/// # }
/// # Ok::<(), activerec::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidInput`] naming the panel and series when there are no panels, a panel has no x
/// positions, a series has another number of values than its panel has positions, or a value or
/// half-width is not finite (or a half-width negative).
pub fn interval_panels_svg(title: &str, y_label: &str, panels: &[Panel]) -> Result<String> {
    let (lo, hi, legend) = checked_panels(panels)?;
    // The y scale: whole tenths around every value and interval, within [0, 1].
    let (y0, y1) = if lo.is_finite() {
        let y0 = ((lo * 10.0).floor() / 10.0).clamp(0.0, 0.9);
        (y0, ((hi * 10.0).ceil() / 10.0).clamp(y0 + 0.1, 1.0))
    } else {
        (0.0, 1.0)
    };
    let step = if y1 - y0 > 0.55 { 0.2 } else { 0.1 };
    let (pw, ph, left, gap, top) = (260.0, 240.0, 70.0, 40.0, 70.0);
    let layout = PanelLayout { y0, y1, step, pw, ph, left, gap, top, legend };
    let legend_h = 24.0;
    let width = left + panels.len() as f64 * (pw + gap);
    let height = top + ph + 60.0 + legend_h;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(s, r#"<text x="{left:.0}" y="22" font-size="15" font-weight="bold">{}</text>"#, escape(title));
    let _ = writeln!(
        s,
        r#"<text x="18" y="{:.1}" transform="rotate(-90 18 {:.1})" text-anchor="middle">{}</text>"#,
        top + ph / 2.0,
        top + ph / 2.0,
        escape(y_label)
    );
    for (pi, p) in panels.iter().enumerate() {
        layout.write_panel(&mut s, pi, p);
    }
    layout.write_legend(&mut s);
    s.push_str("</svg>\n");
    Ok(s)
}

/// The legend of [`interval_panels_svg`]: each series name once, in order of appearance, with its
/// style.
type Legend<'a> = Vec<(&'a str, SeriesStyle)>;

/// The checks of [`interval_panels_svg`]; the lowest and highest ends of the intervals, and the
/// legend.
fn checked_panels(panels: &[Panel]) -> Result<(f64, f64, Legend<'_>)> {
    if panels.is_empty() {
        return Err(Error::input("panels", "nothing to plot"));
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut legend: Legend<'_> = Vec::new();
    for p in panels {
        if p.ticks.is_empty() {
            return Err(Error::input(format!("panel `{}`", p.title), "no x positions"));
        }
        for s in &p.series {
            let field = || format!("series `{}` of panel `{}`", s.name, p.title);
            if s.values.len() != p.ticks.len() {
                return Err(Error::input(
                    field(),
                    format!("{} values for {} x positions", s.values.len(), p.ticks.len()),
                ));
            }
            for (i, &(v, h)) in s.values.iter().enumerate().filter_map(|(i, v)| v.as_ref().map(|v| (i, v))) {
                if !v.is_finite() || !h.is_finite() || h < 0.0 {
                    return Err(Error::input(
                        field(),
                        format!(
                            "value {v} with half-width {h} at `{}`: both must be finite, the half-width >= 0",
                            p.ticks[i]
                        ),
                    ));
                }
                lo = lo.min(v - h);
                hi = hi.max(v + h);
            }
            if !legend.iter().any(|(n, _)| *n == s.name) {
                legend.push((&s.name, s.style));
            }
        }
    }
    Ok((lo, hi, legend))
}

/// The series colours of [`interval_panels_svg`], by the series' place in the legend.
const PANEL_COLORS: [&str; 6] = ["#c0392b", "#2c6fbb", "#2e8b57", "#8e44ad", "#d35400", "#555555"];

/// Where [`interval_panels_svg`] draws: the y scale `[y0, y1]` with grid lines every `step`, the
/// panels' width and height, the left margin, the gap between panels, the top margin, and the
/// legend.
struct PanelLayout<'a> {
    y0: f64,
    y1: f64,
    step: f64,
    pw: f64,
    ph: f64,
    left: f64,
    gap: f64,
    top: f64,
    legend: Legend<'a>,
}

impl PanelLayout<'_> {
    /// The y coordinate of value `v`.
    fn yp(&self, v: f64) -> f64 {
        self.top + self.ph * (1.0 - (v.clamp(self.y0, self.y1) - self.y0) / (self.y1 - self.y0))
    }

    /// The colour of the series named `name`.
    fn color(&self, name: &str) -> &'static str {
        PANEL_COLORS[self.legend.iter().position(|(n, _)| *n == name).unwrap_or(0) % PANEL_COLORS.len()]
    }

    /// Panel `pi`: its title, frame, grid, ticks, x label and series.
    fn write_panel(&self, s: &mut String, pi: usize, p: &Panel) {
        let (pw, ph, top, step) = (self.pw, self.ph, self.top, self.step);
        let x0 = self.left + pi as f64 * (pw + self.gap);
        let n = p.ticks.len() as f64;
        let xp = |i: usize| x0 + pw * (i as f64 + 0.5) / n;
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-weight="bold">{}</text>"#,
            x0 + pw / 2.0,
            top - 12.0,
            escape(&p.title)
        );
        let _ = writeln!(
            s,
            r##"<rect x="{x0:.1}" y="{top:.1}" width="{pw:.1}" height="{ph:.1}" fill="none" stroke="#999"/>"##
        );
        // Grid lines at the multiples of the step within the scale.
        for k in ((self.y0 / step - 1e-9).ceil() as i32)..=((self.y1 / step + 1e-9).floor() as i32) {
            let t = f64::from(k) * step;
            let gy = self.yp(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x0:.1}" y1="{gy:.1}" x2="{:.1}" y2="{gy:.1}" stroke="#e4e4e4"/><text x="{:.1}" y="{:.1}" text-anchor="end" fill="#555">{:.0}</text>"##,
                x0 + pw,
                x0 - 5.0,
                gy + 4.0,
                100.0 * t
            );
        }
        for (i, tick) in p.ticks.iter().enumerate() {
            let _ = writeln!(
                s,
                r##"<text x="{:.1}" y="{:.1}" text-anchor="middle" fill="#555">{}</text>"##,
                xp(i),
                top + ph + 16.0,
                escape(tick)
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            x0 + pw / 2.0,
            top + ph + 36.0,
            escape(&p.x_label)
        );
        self.write_series(s, p, &xp);
    }

    /// The series of panel `p`, whose x position `i` is at `xp(i)`: the marked series set a little
    /// apart, so that their bars do not overlap.
    fn write_series(&self, s: &mut String, p: &Panel, xp: &dyn Fn(usize) -> f64) {
        let n = p.ticks.len() as f64;
        let marked: Vec<&PanelSeries> = p.series.iter().filter(|q| q.style == SeriesStyle::Points).collect();
        let spread = (self.pw / n * 0.5).min(36.0);
        for q in &p.series {
            let c = self.color(&q.name);
            let shift = match marked.iter().position(|m| std::ptr::eq(*m, q)) {
                Some(k) if marked.len() > 1 => spread * (k as f64 / (marked.len() - 1) as f64 - 0.5),
                _ => 0.0,
            };
            let pts: Vec<(f64, f64, f64)> =
                q.values.iter().enumerate().filter_map(|(i, v)| v.map(|(v, h)| (xp(i) + shift, v, h))).collect();
            match q.style {
                SeriesStyle::Line => {
                    let path: Vec<String> = pts.iter().map(|(x, v, _)| format!("{x:.1},{:.1}", self.yp(*v))).collect();
                    let _ = writeln!(
                        s,
                        r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2" stroke-dasharray="6 4"/>"#,
                        path.join(" ")
                    );
                    for (x, v, _) in &pts {
                        let _ = writeln!(
                            s,
                            r#"<rect x="{:.1}" y="{:.1}" width="6" height="6" fill="{c}"/>"#,
                            x - 3.0,
                            self.yp(*v) - 3.0
                        );
                    }
                }
                SeriesStyle::Points => {
                    for (x, v, h) in &pts {
                        let (ya, yb) = (self.yp(v - h), self.yp(v + h));
                        let _ = writeln!(
                            s,
                            r#"<line x1="{x:.1}" y1="{ya:.1}" x2="{x:.1}" y2="{yb:.1}" stroke="{c}" stroke-width="1.5"/><line x1="{:.1}" y1="{ya:.1}" x2="{:.1}" y2="{ya:.1}" stroke="{c}"/><line x1="{:.1}" y1="{yb:.1}" x2="{:.1}" y2="{yb:.1}" stroke="{c}"/><circle cx="{x:.1}" cy="{:.1}" r="3.5" fill="{c}"/>"#,
                            x - 3.0,
                            x + 3.0,
                            x - 3.0,
                            x + 3.0,
                            self.yp(*v)
                        );
                    }
                }
            }
        }
    }

    /// The legend below the panels: a marker or a dashed line and the name of each series.
    fn write_legend(&self, s: &mut String) {
        let ly = self.top + self.ph + 60.0;
        let mut lx = self.left;
        for (name, style) in &self.legend {
            let c = self.color(name);
            match style {
                SeriesStyle::Points => {
                    let _ = writeln!(s, r#"<circle cx="{:.1}" cy="{:.1}" r="4" fill="{c}"/>"#, lx + 8.0, ly - 4.0);
                }
                SeriesStyle::Line => {
                    let _ = writeln!(
                        s,
                        r#"<line x1="{lx:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{c}" stroke-width="2" stroke-dasharray="6 4"/>"#,
                        ly - 4.0,
                        lx + 18.0,
                        ly - 4.0
                    );
                }
            }
            let _ = writeln!(s, r#"<text x="{:.1}" y="{ly:.1}">{}</text>"#, lx + 24.0, escape(name));
            lx += 40.0 + 7.0 * name.chars().count() as f64;
        }
    }
}
