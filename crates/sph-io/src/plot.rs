//! Line and point plots (plotters, embedded font): 1-D particle profiles against an exact
//! solution, and multi-series time series.

use crate::font::{FAMILY, ensure_font};
use crate::render::draw_err;
use crate::{IoError, RgbImage};
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use std::path::Path;

/// A named curve of `(x, y)` points.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend entry.
    pub label: &'a str,
    /// Points, drawn joined in the given order.
    pub points: &'a [(f64, f64)],
}

/// Options shared by [`plot_profile`] and [`plot_time_series`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    /// Image width in pixels (200..=16384).
    pub width: u32,
    /// Image height in pixels (150..=16384).
    pub height: u32,
    /// Caption above the plot.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// x range; `None` = data range plus 2 % each side.
    pub x_range: Option<(f64, f64)>,
    /// y range; `None` = data range plus 5 % each side.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic y axis (non-positive y values are then left out of the curves).
    pub log_y: bool,
    /// Logarithmic x axis (non-positive x values are then left out).
    pub log_x: bool,
}

impl Default for PlotOptions {
    fn default() -> Self {
        Self {
            width: 800,
            height: 600,
            title: String::new(),
            x_label: "x".into(),
            y_label: String::new(),
            x_range: None,
            y_range: None,
            log_y: false,
            log_x: false,
        }
    }
}

/// A 1-D profile: particle values `y` at positions `x`, optionally with an exact solution.
#[derive(Debug, Clone, Copy)]
pub struct ProfilePlot<'a> {
    /// Particle positions.
    pub x: &'a [f64],
    /// Particle values.
    pub y: &'a [f64],
    /// Legend entry of the particles (e.g. `"SPH"`).
    pub label: &'a str,
    /// Exact (reference) solution drawn as a line, if any.
    pub exact: Option<Series<'a>>,
}

/// Colour of particle markers (Tableau blue).
pub const PARTICLE_COLOUR: [u8; 3] = [31, 119, 180];
/// Colour of the exact-solution line (Tableau red).
pub const EXACT_COLOUR: [u8; 3] = [214, 39, 40];

/// Line colour of series `k` in a time-series plot (the Tableau 10 palette, cycled).
pub fn series_colour(k: usize) -> [u8; 3] {
    let c = colorous::TABLEAU10[k % colorous::TABLEAU10.len()];
    [c.r, c.g, c.b]
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Draw a profile plot into memory.
pub fn render_profile(plot: &ProfilePlot<'_>, opts: &PlotOptions) -> Result<RgbImage, IoError> {
    if plot.x.len() != plot.y.len() {
        return Err(IoError::invalid(
            "ProfilePlot.y",
            format!(
                "length {}, expected {} (the length of x)",
                plot.y.len(),
                plot.x.len()
            ),
        ));
    }
    let pts: Vec<(f64, f64)> = plot.x.iter().copied().zip(plot.y.iter().copied()).collect();
    check_finite(&pts, plot.label)?;
    if let Some(e) = &plot.exact {
        check_finite(e.points, e.label)?;
    }
    let mut all = pts.clone();
    if let Some(e) = &plot.exact {
        all.extend_from_slice(e.points);
    }
    let particles = Series {
        label: plot.label,
        points: &pts,
    };
    let mut items = Vec::new();
    if let Some(e) = plot.exact {
        items.push(Item::Line(e, EXACT_COLOUR));
    }
    items.push(Item::Points(particles, PARTICLE_COLOUR));
    draw(opts, &all, &items)
}

/// Write a profile plot PNG (atomically).
///
/// ```
/// use sph_io::{PlotOptions, ProfilePlot, Series, plot_profile};
/// let x: Vec<f64> = (0..50).map(|i| i as f64 / 49.0).collect();
/// let y: Vec<f64> = x.iter().map(|&x| if x < 0.5 { 1.0 } else { 0.125 }).collect();
/// let exact = [(0.0, 1.0), (0.5, 1.0), (0.5, 0.125), (1.0, 0.125)];
/// let plot = ProfilePlot {
///     x: &x, y: &y, label: "SPH",
///     exact: Some(Series { label: "exact", points: &exact }),
/// };
/// let opts = PlotOptions { title: "density".into(), y_label: "rho".into(), ..Default::default() };
/// let dir = std::env::temp_dir().join(format!("sph-io-doc-plot-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// plot_profile(dir.join("rho.png"), &plot, &opts).unwrap();
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn plot_profile(
    path: impl AsRef<Path>,
    plot: &ProfilePlot<'_>,
    opts: &PlotOptions,
) -> Result<(), IoError> {
    render_profile(plot, opts)?.write_png(path)
}

/// Colour of the exact-solution line of [`render_profiles`] (black: the series colours of
/// the Tableau palette include a red close to [`EXACT_COLOUR`]).
const REFERENCE_COLOUR: [u8; 3] = [0, 0, 0];

/// Draw several 1-D particle profiles on shared axes into memory: series `k` as points in
/// [`series_colour`]`(k)` (e.g. one per hydro formulation), and the exact solution, if any,
/// as a black line drawn first so that the particles stay visible over it.
pub fn render_profiles(
    series: &[Series<'_>],
    exact: Option<Series<'_>>,
    opts: &PlotOptions,
) -> Result<RgbImage, IoError> {
    if series.is_empty() {
        return Err(IoError::invalid(
            "series",
            "empty; need at least one particle series",
        ));
    }
    let mut all = Vec::new();
    let mut items = Vec::new();
    if let Some(e) = exact {
        check_finite(e.points, e.label)?;
        all.extend_from_slice(e.points);
        items.push(Item::Line(e, REFERENCE_COLOUR));
    }
    for (k, s) in series.iter().enumerate() {
        check_finite(s.points, s.label)?;
        all.extend_from_slice(s.points);
        items.push(Item::Points(*s, series_colour(k)));
    }
    draw(opts, &all, &items)
}

/// Write a multi-profile plot PNG ([`render_profiles`], atomically).
pub fn plot_profiles(
    path: impl AsRef<Path>,
    series: &[Series<'_>],
    exact: Option<Series<'_>>,
    opts: &PlotOptions,
) -> Result<(), IoError> {
    render_profiles(series, exact, opts)?.write_png(path)
}

/// Draw a time-series plot (one line per series, with legend) into memory.
pub fn render_time_series(series: &[Series<'_>], opts: &PlotOptions) -> Result<RgbImage, IoError> {
    render_time_series_with_reference(series, None, opts)
}

/// [`render_time_series`] plus an optional reference curve (e.g. a published value as a
/// horizontal line), drawn first in black so the series stay visible over it.
pub fn render_time_series_with_reference(
    series: &[Series<'_>],
    reference: Option<Series<'_>>,
    opts: &PlotOptions,
) -> Result<RgbImage, IoError> {
    let lead = reference.map(|r| Item::Line(r, REFERENCE_COLOUR));
    draw_series(series, lead, opts, |s, k| Item::Line(s, series_colour(k)))
}

/// Check and draw `series` (at least one, all finite), each as `item(series, index)`, after
/// an optional `lead` item drawn first (a reference curve).
fn draw_series<'a>(
    series: &[Series<'a>],
    lead: Option<Item<'a>>,
    opts: &PlotOptions,
    item: impl Fn(Series<'a>, usize) -> Item<'a>,
) -> Result<RgbImage, IoError> {
    if series.is_empty() {
        return Err(IoError::invalid(
            "series",
            "empty; need at least one series",
        ));
    }
    let mut all = Vec::new();
    let mut items = Vec::new();
    let lead_series = lead.as_ref().map(|i| match i {
        Item::Line(s, _) | Item::Points(s, _) | Item::Marked(s, _, _) => *s,
    });
    for s in lead_series.iter().chain(series.iter()) {
        check_finite(s.points, s.label)?;
        all.extend_from_slice(s.points);
    }
    items.extend(lead);
    items.extend(series.iter().enumerate().map(|(k, s)| item(*s, k)));
    draw(opts, &all, &items)
}

/// Write a time-series plot PNG (atomically).
pub fn plot_time_series(
    path: impl AsRef<Path>,
    series: &[Series<'_>],
    opts: &PlotOptions,
) -> Result<(), IoError> {
    render_time_series(series, opts)?.write_png(path)
}

fn check_finite(points: &[(f64, f64)], label: &str) -> Result<(), IoError> {
    match points
        .iter()
        .position(|p| !(p.0.is_finite() && p.1.is_finite()))
    {
        Some(i) => Err(IoError::invalid(
            format!("series `{label}` point {i}"),
            format!("{:?}; must be finite", points[i]),
        )),
        None => Ok(()),
    }
}

/// A scatter of named point sets, each drawn as markers joined by a thin line (e.g. a
/// resolution ladder on an error-against-cost plot; `log_x`/`log_y` for log–log).
pub fn render_scatter(series: &[Series<'_>], opts: &PlotOptions) -> Result<RgbImage, IoError> {
    draw_series(series, None, opts, |s, k| {
        Item::Marked(s, series_colour(k), k)
    })
}

/// Write [`render_scatter`] as a PNG (atomically).
pub fn plot_scatter(
    path: impl AsRef<Path>,
    series: &[Series<'_>],
    opts: &PlotOptions,
) -> Result<(), IoError> {
    render_scatter(series, opts)?.write_png(path)
}

enum Item<'a> {
    Line(Series<'a>, [u8; 3]),
    Points(Series<'a>, [u8; 3]),
    /// Markers (shape by the index: circle, triangle, cross) joined by a thin line.
    Marked(Series<'a>, [u8; 3], usize),
}

/// Resolve ranges, then draw on a linear or log y axis.
fn draw(opts: &PlotOptions, all: &[(f64, f64)], items: &[Item<'_>]) -> Result<RgbImage, IoError> {
    if !(200..=16384).contains(&opts.width) || !(150..=16384).contains(&opts.height) {
        return Err(IoError::invalid(
            "width/height",
            format!(
                "{} × {}; allowed: width 200..=16384, height 150..=16384",
                opts.width, opts.height
            ),
        ));
    }
    let x_range = match opts.x_range {
        Some(r) => check_range(r, "x_range", opts.log_x)?,
        None => auto_range(all.iter().map(|p| p.0), 0.02, opts.log_x)?,
    };
    let y_range = match opts.y_range {
        Some(r) => check_range(r, "y_range", opts.log_y)?,
        None => auto_range(all.iter().map(|p| p.1), 0.05, opts.log_y)?,
    };
    ensure_font()?;
    let mut img = RgbImage::new(opts.width, opts.height, [255, 255, 255]);
    let (w, h) = (img.width(), img.height());
    {
        let root = BitMapBackend::with_buffer(img.data_mut(), (w, h)).into_drawing_area();
        let xr = x_range.0..x_range.1;
        let yr = y_range.0..y_range.1;
        let (xw, yw) = (x_range.1 - x_range.0, y_range.1 - y_range.0);
        match (opts.log_x, opts.log_y) {
            (false, false) => chart(&root, opts, xr, yr, xw, yw, items, (false, false))?,
            (false, true) => chart(
                &root,
                opts,
                xr,
                yr.log_scale(),
                xw,
                0.0,
                items,
                (false, true),
            )?,
            (true, false) => chart(
                &root,
                opts,
                xr.log_scale(),
                yr,
                0.0,
                yw,
                items,
                (true, false),
            )?,
            (true, true) => chart(
                &root,
                opts,
                xr.log_scale(),
                yr.log_scale(),
                0.0,
                0.0,
                items,
                (true, true),
            )?,
        }
        root.present().map_err(draw_err)?;
    }
    Ok(img)
}

/// Draw the chart; `x_width`/`y_width` are the linear axes' widths for tick labels (0 on a
/// log axis), `(log_x, log_y)` which axes are logarithmic.
#[allow(clippy::too_many_arguments)]
fn chart<DB, X, Y>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    opts: &PlotOptions,
    x: X,
    y: Y,
    x_width: f64,
    y_width: f64,
    items: &[Item<'_>],
    (log_x, log_y): (bool, bool),
) -> Result<(), IoError>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    // Tick values computed by stepping can miss zero by round-off (5.6e-17); anything
    // below 1e-9 of the axis width is labelled 0.
    let mut chart = ChartBuilder::on(root)
        .caption(&opts.title, (FAMILY, 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(opts.x_label.as_str())
        .y_desc(opts.y_label.as_str())
        .x_label_formatter(&|v| axis_label(*v, x_width))
        .y_label_formatter(&|v| axis_label(*v, y_width))
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    // On a log axis, points with a coordinate ≤ 0 cannot be placed; leave them out.
    let keep = |p: &&(f64, f64)| (!log_y || p.1 > 0.0) && (!log_x || p.0 > 0.0);
    for item in items {
        match item {
            Item::Line(s, c) => {
                let colour = rgb(*c);
                chart
                    .draw_series(LineSeries::new(
                        s.points.iter().filter(keep).copied(),
                        colour.stroke_width(2),
                    ))
                    .map_err(draw_err)?
                    .label(s.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            Item::Points(s, c) => {
                let colour = rgb(*c);
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(keep)
                            .map(|&p| Circle::new(p, 2, colour.filled())),
                    )
                    .map_err(draw_err)?
                    .label(s.label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
            }
            Item::Marked(s, c, k) => {
                let colour = rgb(*c);
                let pts: Vec<(f64, f64)> = s.points.iter().filter(keep).copied().collect();
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(1)))
                    .map_err(draw_err)?;
                // Three marker shapes cycled with the index, colours by the index.
                let label = s.label;
                match *k % 3 {
                    0 => {
                        chart
                            .draw_series(pts.iter().map(|&p| Circle::new(p, 5, colour.filled())))
                            .map_err(draw_err)?
                            .label(label)
                            .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
                    }
                    1 => {
                        chart
                            .draw_series(
                                pts.iter()
                                    .map(|&p| TriangleMarker::new(p, 6, colour.filled())),
                            )
                            .map_err(draw_err)?
                            .label(label)
                            .legend(move |(x, y)| {
                                TriangleMarker::new((x + 10, y), 6, colour.filled())
                            });
                    }
                    _ => {
                        chart
                            .draw_series(
                                pts.iter()
                                    .map(|&p| Cross::new(p, 5, colour.stroke_width(2))),
                            )
                            .map_err(draw_err)?
                            .label(label)
                            .legend(move |(x, y)| {
                                Cross::new((x + 10, y), 5, colour.stroke_width(2))
                            });
                    }
                }
            }
        }
    }
    chart
        .configure_series_labels()
        .label_font((FAMILY, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

/// Compact axis tick label: at most 6 significant digits, trailing zeros trimmed, no "-0",
/// exponent form outside [1e-3, 1e5); |v| below 1e-9 · `width` is 0.
fn axis_label(v: f64, width: f64) -> String {
    let trim = |m: &str| -> String {
        if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            m.to_string()
        }
    };
    let a = v.abs();
    if a <= 1e-9 * width || a < 1e-300 {
        return "0".into();
    }
    let s = if (1e-3..1e5).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).clamp(0, 8) as usize;
        trim(&format!("{v:.decimals$}"))
    } else {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim(m)),
            None => s,
        }
    };
    if s == "-0" { "0".into() } else { s }
}

fn check_range((lo, hi): (f64, f64), name: &str, log: bool) -> Result<(f64, f64), IoError> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) || (log && lo <= 0.0) {
        let need = if log {
            "finite 0 < min < max (log axis)"
        } else {
            "finite min < max"
        };
        return Err(IoError::invalid(name, format!("({lo}, {hi}); need {need}")));
    }
    Ok((lo, hi))
}

/// Data range padded by `pad` of its width (a factor on a log axis); a degenerate range is
/// widened so the axis is still drawable.
fn auto_range(
    values: impl Iterator<Item = f64>,
    pad: f64,
    log: bool,
) -> Result<(f64, f64), IoError> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|&v| !log || v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        let why = if log {
            "no positive value for a log axis"
        } else {
            "no data"
        };
        return Err(IoError::invalid(
            "series",
            format!("{why}; cannot choose a range"),
        ));
    }
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let d = if b > a { pad * (b - a) } else { 0.5 };
        return Ok((10f64.powf(a - d), 10f64.powf(b + d)));
    }
    let d = if hi > lo {
        pad * (hi - lo)
    } else if lo == 0.0 {
        1.0
    } else {
        0.1 * lo.abs()
    };
    Ok((lo - d, hi + d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::tests::decode;
    use crate::test_util::TestDir;

    fn count(img: &RgbImage, c: [u8; 3]) -> usize {
        img.data().chunks_exact(3).filter(|p| *p == c).count()
    }

    #[test]
    fn profile_plot_png_has_size_curves_and_text() {
        let d = TestDir::new("profile");
        let x: Vec<f64> = (0..100).map(|i| i as f64 / 99.0).collect();
        let y: Vec<f64> = x.iter().map(|&x| (6.0 * x).sin()).collect();
        let exact: Vec<(f64, f64)> = (0..400)
            .map(|i| {
                let x = i as f64 / 399.0;
                (x, (6.0 * x).sin())
            })
            .collect();
        let plot = ProfilePlot {
            x: &x,
            y: &y,
            label: "SPH",
            exact: Some(Series {
                label: "exact",
                points: &exact,
            }),
        };
        let opts = PlotOptions {
            width: 640,
            height: 480,
            title: "sin 6x".into(),
            x_label: "x".into(),
            y_label: "A".into(),
            ..Default::default()
        };
        let p = d.path().join("profile.png");
        plot_profile(&p, &plot, &opts).unwrap();
        let img = decode(&std::fs::read(&p).unwrap());
        assert_eq!((img.width(), img.height()), (640, 480));
        assert_eq!(img, render_profile(&plot, &opts).unwrap(), "deterministic");
        // Both curves and their legend markers are there in their own colours.
        assert!(count(&img, EXACT_COLOUR) > 500, "exact line");
        assert!(count(&img, PARTICLE_COLOUR) > 500, "particles");
        // Without the exact curve, its colour is gone.
        let bare = ProfilePlot {
            exact: None,
            ..plot
        };
        assert_eq!(
            count(&render_profile(&bare, &opts).unwrap(), EXACT_COLOUR),
            0
        );
        // Caption text: dark pixels in the top band.
        let dark = img.data()[..3 * 640 * 30]
            .chunks_exact(3)
            .filter(|p| p.iter().all(|&c| c < 80))
            .count();
        assert!(dark > 20, "caption missing");
    }

    #[test]
    fn time_series_plot_linear_and_log() {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
        let s: Vec<Vec<(f64, f64)>> = (1..=3)
            .map(|k| {
                t.iter()
                    .map(|&t| (t, 1e-12 * (k as f64 * t).exp()))
                    .collect()
            })
            .collect();
        let series: Vec<Series<'_>> = ["SPH", "PSPH", "FSISPH"]
            .iter()
            .zip(&s)
            .map(|(l, p)| Series {
                label: l,
                points: p,
            })
            .collect();
        for log_y in [false, true] {
            let opts = PlotOptions {
                width: 500,
                height: 350,
                title: "energy error".into(),
                x_label: "t".into(),
                y_label: "|dE/E|".into(),
                log_y,
                ..Default::default()
            };
            let img = render_time_series(&series, &opts).unwrap();
            assert_eq!((img.width(), img.height()), (500, 350));
            for k in 0..3 {
                assert!(
                    count(&img, series_colour(k)) > 100,
                    "series {k}, log {log_y}"
                );
            }
        }
    }

    #[test]
    fn time_series_reference_line_is_drawn_in_black_across_the_plot() {
        let p: Vec<(f64, f64)> = (0..50).map(|i| (i as f64 * 0.1, i as f64 * 0.01)).collect();
        let series = [Series {
            label: "SPH",
            points: &p,
        }];
        let r = [(0.0, 0.25), (4.9, 0.25)];
        let opts = PlotOptions {
            width: 500,
            height: 350,
            ..Default::default()
        };
        let with = render_time_series_with_reference(
            &series,
            Some(Series {
                label: "reference 0.25",
                points: &r,
            }),
            &opts,
        )
        .unwrap();
        let without = render_time_series(&series, &opts).unwrap();
        // A 2-px line across ~400 px of plot area (plus its legend sample), in black; the
        // plot without it has only text and the frame in black.
        let extra = count(&with, REFERENCE_COLOUR) - count(&without, REFERENCE_COLOUR);
        assert!(extra > 300, "{extra}");
        assert!(count(&with, series_colour(0)) > 100);
        assert!(
            render_time_series_with_reference(
                &series,
                Some(Series {
                    label: "bad",
                    points: &[(0.0, f64::NAN)],
                }),
                &opts,
            )
            .is_err()
        );
    }

    #[test]
    fn several_profiles_share_axes_with_the_exact_line() {
        let d = TestDir::new("profiles");
        let pts: Vec<Vec<(f64, f64)>> = (0..3)
            .map(|k| {
                (0..80)
                    .map(|i| {
                        let x = i as f64 / 79.0;
                        (x, k as f64 + x)
                    })
                    .collect()
            })
            .collect();
        let series: Vec<Series<'_>> = ["SPH", "PSPH", "FSISPH"]
            .iter()
            .zip(&pts)
            .map(|(l, p)| Series {
                label: l,
                points: p,
            })
            .collect();
        let exact = [(0.0, 0.5), (1.0, 3.5)];
        let e = Series {
            label: "exact",
            points: &exact,
        };
        let opts = PlotOptions {
            width: 600,
            height: 400,
            ..Default::default()
        };
        let p = d.path().join("profiles.png");
        plot_profiles(&p, &series, Some(e), &opts).unwrap();
        let img = decode(&std::fs::read(&p).unwrap());
        assert_eq!((img.width(), img.height()), (600, 400));
        for k in 0..3 {
            assert!(count(&img, series_colour(k)) > 100, "series {k}");
        }
        // The exact line: a 2-pixel black line across the plot, beyond the black text.
        let bare = render_profiles(&series, None, &opts).unwrap();
        let black = count(&img, REFERENCE_COLOUR);
        assert!(black > count(&bare, REFERENCE_COLOUR) + 500, "exact line");
        assert!(render_profiles(&[], Some(e), &opts).is_err());
        let bad = [(0.0, f64::NAN)];
        let err = render_profiles(
            &[Series {
                label: "nan",
                points: &bad,
            }],
            None,
            &opts,
        )
        .unwrap_err();
        assert!(err.to_string().contains("series `nan` point 0"), "{err}");
    }

    #[test]
    fn log_log_scatter_draws_every_series_and_checks_its_input() {
        // Three ladders on a log-log error-against-cost plot; a zero error cannot be placed
        // on the log axis and is left out, a NaN is an error naming the series and point.
        let ladders: Vec<Vec<(f64, f64)>> = (1..=3)
            .map(|k| {
                (0..4)
                    .map(|i| (0.1 * 4f64.powi(i), 0.02 * k as f64 / 2f64.powi(i)))
                    .collect()
            })
            .collect();
        let mut with_zero = ladders[2].clone();
        with_zero.push((10.0, 0.0));
        let series: Vec<Series<'_>> = [("SPH", &ladders[0]), ("PSPH", &ladders[1])]
            .into_iter()
            .map(|(label, p)| Series { label, points: p })
            .chain(std::iter::once(Series {
                label: "FSISPH",
                points: &with_zero,
            }))
            .collect();
        let opts = PlotOptions {
            width: 600,
            height: 400,
            log_x: true,
            log_y: true,
            ..Default::default()
        };
        let img = render_scatter(&series, &opts).unwrap();
        for k in 0..3 {
            assert!(count(&img, series_colour(k)) > 50, "series {k}");
        }
        let bad = [(1.0, f64::NAN)];
        let e = render_scatter(
            &[Series {
                label: "broken",
                points: &bad,
            }],
            &opts,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("series `broken` point 0"), "{e}");
        // A log axis needs a positive range.
        let e = render_scatter(
            &series,
            &PlotOptions {
                x_range: Some((0.0, 10.0)),
                ..opts.clone()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("x_range"), "{e}");
    }

    #[test]
    fn axis_labels_are_compact() {
        assert_eq!(axis_label(-0.0, 1.0), "0");
        assert_eq!(axis_label(-1e-17, 2.0), "0");
        assert_eq!(axis_label(-1e-17, 1e-16), "-1e-17");
        assert_eq!(axis_label(0.2, 1.0), "0.2");
        assert_eq!(axis_label(0.30000000000000004, 1.0), "0.3");
        assert_eq!(axis_label(1500.0, 1.0), "1500");
        assert_eq!(axis_label(9.99999999e-11, 0.0), "1e-10");
        assert_eq!(axis_label(2.5e7, 0.0), "2.5e7");
    }

    #[test]
    fn plot_inputs_are_checked() {
        let opts = PlotOptions::default();
        let e = render_profile(
            &ProfilePlot {
                x: &[0.0, 1.0],
                y: &[1.0],
                label: "p",
                exact: None,
            },
            &opts,
        )
        .unwrap_err();
        assert!(e.to_string().contains("ProfilePlot.y"), "{e}");
        let bad = [(0.0, 1.0), (1.0, f64::NAN)];
        let e = render_time_series(
            &[Series {
                label: "e",
                points: &bad,
            }],
            &opts,
        )
        .unwrap_err();
        assert!(e.to_string().contains("series `e` point 1"), "{e}");
        let tiny = PlotOptions {
            width: 10,
            ..Default::default()
        };
        let ok = [(0.0, 1.0), (1.0, 2.0)];
        assert!(
            render_time_series(
                &[Series {
                    label: "a",
                    points: &ok
                }],
                &tiny
            )
            .is_err()
        );
        let neg = [(0.0, -1.0), (1.0, 0.0)];
        let log = PlotOptions {
            log_y: true,
            ..Default::default()
        };
        assert!(
            render_time_series(
                &[Series {
                    label: "n",
                    points: &neg
                }],
                &log
            )
            .is_err()
        );
        assert!(render_time_series(&[], &opts).is_err());
        // A single point (degenerate ranges) still draws.
        let one = [(2.0, 3.0)];
        assert!(
            render_time_series(
                &[Series {
                    label: "1",
                    points: &one
                }],
                &opts
            )
            .is_ok()
        );
    }
}
