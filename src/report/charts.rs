//! Charts drawn with plotters: line charts, stacked time-history panels and heat maps.
//!
//! These functions know charts, not studies: they take plain series and write PNG (and SVG where
//! a vector file helps). Text uses DejaVu Sans embedded in the binary (the `dejavu` crate), so a
//! chart looks the same on every machine whatever fonts it has. Empty or one-point series draw
//! an empty or degenerate frame, never panic.

use std::borrow::Cow;
use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::FontResult;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The font family every chart uses (DejaVu Sans, registered on first use).
const FONT: &str = "sans-serif";

/// A chart that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("chart {file}: {message}")]
pub struct ChartError {
    pub file: String,
    pub message: String,
}

fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid TrueType; a failure here would be a broken dependency.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// The bold title font of a chart at `size` points, or smaller (down to 16) where the title
/// would be wider than `area` less its margins, so that a long study name never runs off the
/// picture.
fn title_font<B: DrawingBackend>(
    area: &DrawingArea<B, Shift>,
    title: &str,
    size: u32,
) -> TextStyle<'static> {
    let room = area.dim_in_pixel().0.saturating_sub(60);
    let mut size = size;
    loop {
        let font = (FONT, size).into_font().style(FontStyle::Bold);
        let fits = area
            .estimate_text_size(title, &font.clone().into())
            .is_ok_and(|(w, _)| w <= room);
        if fits || size <= 16 {
            return font.into();
        }
        size -= 1;
    }
}

/// How many lines [`palette`] tells apart by colour alone.
const COLOURS: usize = 8;

/// Distinct, colour-blind-friendly line colours (Okabe & Ito, 2008), then repeats; a line that
/// repeats a colour is told apart by the shape of its points.
pub fn palette(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(86, 180, 233),
        RGBColor(230, 159, 0),
        RGBColor(0, 0, 0),
        RGBColor(240, 228, 66),
    ];
    C[i % COLOURS]
}

/// The shape of a line's points, by its colour index: circles for the first [`COLOURS`] lines,
/// triangles for the next, so that two lines of one colour stay apart, in the legend too.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PointShape {
    Circle,
    Triangle,
}

fn point_shape(i: usize) -> PointShape {
    if (i / COLOURS).is_multiple_of(2) {
        PointShape::Circle
    } else {
        PointShape::Triangle
    }
}

fn err(file: &Path, e: impl std::fmt::Display) -> ChartError {
    ChartError {
        file: file.display().to_string(),
        message: e.to_string(),
    }
}

/// `[lo, hi]` of the finite values, padded by 5 %; a degenerate or empty range gets a width.
fn range(values: impl Iterator<Item = f64>, include_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if include_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * hi.abs().max(1.0) {
        let w = 0.5 * lo.abs().max(1.0);
        return (lo - w, hi + w);
    }
    let pad = 0.05 * (hi - lo);
    (
        if include_zero && lo == 0.0 {
            0.0
        } else {
            lo - pad
        },
        hi + pad,
    )
}

/// The corner of the plot whose quadrant (45 % of each axis) holds the fewest points: where the
/// legend hides the least.
fn emptiest_corner(
    points: impl Iterator<Item = (f64, f64)>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> SeriesLabelPosition {
    let mut count = [0usize; 4]; // upper left, upper right, lower left, lower right
    for (x, y) in points.filter(|p| p.1.is_finite()) {
        let u = (x - x0) / (x1 - x0);
        let v = (y - y0) / (y1 - y0);
        let (left, right, top, bottom) = (u < 0.45, u > 0.55, v > 0.55, v < 0.45);
        for (i, hit) in [left && top, right && top, left && bottom, right && bottom]
            .into_iter()
            .enumerate()
        {
            count[i] += usize::from(hit);
        }
    }
    let best = (0..4).min_by_key(|i| count[*i]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::LowerLeft,
        SeriesLabelPosition::LowerRight,
    ][best]
        .clone()
}

/// Points beyond which a line is drawn without a circle at each point.
const DENSE_LINE: usize = 40;

/// One line of a line chart. Points marked `flagged` are drawn as crosses: their figures come
/// from cases whose outcome is not `ok`.
#[derive(Debug, Clone, Default)]
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub flagged: Vec<bool>,
    /// Drawn dashed, with hollow points (a second measure of the line it shares a colour with).
    pub dashed: bool,
    /// Colour index in the palette; `None`: the line's position.
    pub color: Option<usize>,
    /// Drawn as its points alone, small, without the line through them (cases that vary in
    /// more than the x axis: a drawn study's).
    pub scatter: bool,
}

/// A reference point drawn as a labelled diamond (a published figure, say).
#[derive(Debug, Clone)]
pub struct Marker {
    pub label: String,
    pub x: f64,
    pub y: f64,
}

/// Axis titles and the chart title.
#[derive(Debug, Clone)]
pub struct Axes<'a> {
    pub title: &'a str,
    pub x: &'a str,
    pub y: &'a str,
}

/// A line chart (PNG, and SVG beside it when `svg`), 1200 × 800 px. Its legend stands in a
/// corner of the plot, or the middle of an edge, where it covers no line or point; when every
/// such place would cover some, right of the plot, which widens the picture by the legend's
/// width.
pub fn line_chart(
    path: &Path,
    axes: &Axes<'_>,
    lines: &[Line],
    markers: &[Marker],
    svg: bool,
) -> Result<(), ChartError> {
    register_fonts();
    let place = legend_place(lines, markers).map_err(|e| err(path, e))?;
    let size = place.size();
    {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw_lines(&root, axes, (lines, markers), &place).map_err(|e| err(path, e))?;
        root.present().map_err(|e| err(path, e))?;
    }
    if svg {
        let svg_path = path.with_extension("svg");
        let root = SVGBackend::new(&svg_path, size).into_drawing_area();
        draw_lines(&root, axes, (lines, markers), &place).map_err(|e| err(&svg_path, e))?;
        root.present().map_err(|e| err(&svg_path, e))?;
    }
    Ok(())
}

/// Where a line chart's legend stands.
enum LegendPlace {
    /// At this place in the plot.
    Inside(SeriesLabelPosition),
    /// Right of the plot, in a strip this many px wide.
    Right(u32),
    /// Under the plot (a legend too wide to stand beside it), in a strip this many px high,
    /// its text this size (smaller than [`LINE_LEGEND_FONT`] where the picture's width needs).
    Below(u32, f64),
}

impl LegendPlace {
    /// The picture's size, px: 1200 × 800 and the legend's strip.
    fn size(&self) -> (u32, u32) {
        match self {
            LegendPlace::Inside(_) => (1200, 800),
            LegendPlace::Right(w) => (1200 + w, 800),
            LegendPlace::Below(h, _) => (1200, 800 + h),
        }
    }
}

/// The widest legend that stands right of a plot rather than under it, px.
const RIGHT_LEGEND: f64 = 480.0;

/// The plot of a 1200 × 800 line chart, px: the picture less its margins, axis labels and
/// title.
const PLOT: (f64, f64) = (1062.0, 645.0);
/// The legend's text size, and the height of one of its entries, px.
const LINE_LEGEND_FONT: f64 = 20.0;
const LINE_LEGEND_ROW: f64 = 24.0;

/// The corner [`emptiest_corner`] picks if the legend's box there covers no line and no point,
/// else the first corner where it covers none, else the first middle of an edge, else right of
/// the plot, or under it when wider than [`RIGHT_LEGEND`].
fn legend_place(lines: &[Line], markers: &[Marker]) -> FontResult<LegendPlace> {
    let flagged = lines
        .iter()
        .any(|l| l.flagged.iter().take(l.points.len()).any(|f| *f));
    let font = FontDesc::new(FontFamily::Name(FONT), LINE_LEGEND_FONT, FontStyle::Normal);
    let entries = lines.len() + markers.len() + usize::from(flagged);
    let mut widest = 0;
    let labels = lines
        .iter()
        .map(|l| l.label.as_str())
        .chain(markers.iter().map(|m| m.label.as_str()));
    for label in labels.chain(flagged.then_some(FLAGGED_LABEL)) {
        widest = widest.max(font.box_size(label)?.0);
    }
    // plotters' legend box: a 30 px sample and 10 px margins around its text.
    let (w, h) = (
        f64::from(widest) + 50.0,
        LINE_LEGEND_ROW * entries as f64 + 20.0,
    );
    let (x, y) = lines_extent(lines, markers);
    let pixel = |p: (f64, f64)| {
        (
            (p.0 - x.0) / (x.1 - x.0) * PLOT.0,
            (1.0 - (p.1 - y.0) / (y.1 - y.0)) * PLOT.1,
        )
    };
    let covers = |corner: &SeriesLabelPosition| {
        use SeriesLabelPosition as P;
        let (left, right, middle) = (5.0, PLOT.0 - w - 5.0, (PLOT.0 - w) / 2.0);
        let (top, bottom, centre) = (5.0, PLOT.1 - h - 5.0, (PLOT.1 - h) / 2.0);
        let (left, top) = match corner {
            P::UpperLeft => (left, top),
            P::UpperRight => (right, top),
            P::LowerLeft => (left, bottom),
            P::LowerRight => (right, bottom),
            P::MiddleLeft => (left, centre),
            P::MiddleRight => (right, centre),
            P::UpperMiddle => (middle, top),
            _ => (middle, bottom),
        };
        // A point's circle or a line's width reaches 6 px from its centre.
        let inside = |q: (f64, f64)| {
            q.0 > left - 6.0 && q.0 < left + w + 6.0 && q.1 > top - 6.0 && q.1 < top + h + 6.0
        };
        inks(lines, markers, &pixel, &inside)
    };
    let first = emptiest_corner(lines.iter().flat_map(|l| l.points.iter().copied()), x, y);
    let corners = [
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::LowerLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::MiddleLeft,
        SeriesLabelPosition::MiddleRight,
        SeriesLabelPosition::UpperMiddle,
        SeriesLabelPosition::LowerMiddle,
    ];
    let free = std::iter::once(first).chain(corners).find(|c| !covers(c));
    Ok(match free {
        Some(corner) => LegendPlace::Inside(corner),
        // The box, and a gap from the plot's edge.
        None if w <= RIGHT_LEGEND => LegendPlace::Right(w as u32 + 30),
        None => {
            // Text of 12 points at least, within the picture's width.
            let font = (LINE_LEGEND_FONT * 1150.0 / w).clamp(12.0, LINE_LEGEND_FONT);
            let rows = LINE_LEGEND_ROW / LINE_LEGEND_FONT * font * entries as f64;
            LegendPlace::Below(rows as u32 + 40, font)
        }
    })
}

/// Whether a line chart inks any place where `inside` holds, in the plot's pixels by `pixel`:
/// its points and markers, and each drawn line's course between its points every 4 px or less.
/// Nothing is gathered, so that a scatter of a million points costs no memory here.
fn inks(
    lines: &[Line],
    markers: &[Marker],
    pixel: &dyn Fn((f64, f64)) -> (f64, f64),
    inside: &dyn Fn((f64, f64)) -> bool,
) -> bool {
    if markers.iter().any(|m| inside(pixel((m.x, m.y)))) {
        return true;
    }
    lines.iter().any(|line| {
        let mut pts = line
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(|p| pixel(*p));
        let Some(mut a) = pts.next() else {
            return false;
        };
        if inside(a) {
            return true;
        }
        pts.any(|b| {
            let hit = inside(b)
                || !line.scatter && {
                    let steps = ((b.0 - a.0).hypot(b.1 - a.1) / 4.0).ceil().max(1.0);
                    (1..steps as usize).any(|k| {
                        let t = k as f64 / steps;
                        inside((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)))
                    })
                };
            a = b;
            hit
        })
    })
}

/// The legend entry of a line's flagged points.
const FLAGGED_LABEL: &str = "flagged case (lift-off, jump or not settled)";

type DrawError<B> = DrawingAreaErrorKind<<B as DrawingBackend>::ErrorType>;
type DrawResult<B> = Result<(), DrawError<B>>;
/// A chart with `f64` axes on a drawing area of backend `B`.
type Plot<'a, B> = ChartContext<'a, B, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The chart of [`line_chart`], its legend at `place`.
fn draw_lines<B: DrawingBackend>(
    root: &DrawingArea<B, Shift>,
    axes: &Axes<'_>,
    (lines, markers): (&[Line], &[Marker]),
    place: &LegendPlace,
) -> DrawResult<B> {
    root.fill(&WHITE)?;
    let (plot_area, legend_area) = match place {
        LegendPlace::Below(..) => root.split_vertically(800),
        _ => root.split_horizontally(1200),
    };
    let (x, y) = lines_extent(lines, markers);
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(axes.title, title_font(&plot_area, axes.title, 30))
        .margin(24)
        .x_label_area_size(70)
        .y_label_area_size(90)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    chart
        .configure_mesh()
        .x_desc(axes.x)
        .y_desc(axes.y)
        .axis_desc_style((FONT, 24))
        .label_style((FONT, 20))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let mut any_flagged = false;
    for (i, line) in lines.iter().enumerate() {
        let index = line.color.unwrap_or(i);
        let (color, shape) = (palette(index), point_shape(index));
        draw_trace(&mut chart, line, color, shape)?;
        any_flagged |= draw_points(&mut chart, line, color, shape)?;
    }
    draw_markers(&mut chart, markers, true)?;
    if any_flagged {
        flagged_entry(&mut chart)?;
    }
    if lines.is_empty() && markers.is_empty() {
        return root.draw(&Text::new("no data", (560, 400), (FONT, 28)));
    }
    let (top, corner, font) = match place {
        LegendPlace::Inside(corner) => {
            return draw_line_legend(&mut chart, corner.clone(), LINE_LEGEND_FONT);
        }
        // Level with the plot's top.
        LegendPlace::Right(_) => (
            chart.plotting_area().get_base_pixel().1 - 5,
            SeriesLabelPosition::UpperLeft,
            LINE_LEGEND_FONT,
        ),
        LegendPlace::Below(_, font) => (0, SeriesLabelPosition::UpperMiddle, *font),
    };
    // The same entries, listed on a chart of their own beside or under the plot.
    let mut side = ChartBuilder::on(&legend_area)
        .margin_top(top.max(0) as u32)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
    for (i, line) in lines.iter().enumerate() {
        let index = line.color.unwrap_or(i);
        let entry = Line {
            points: Vec::new(),
            ..line.clone()
        };
        draw_trace(&mut side, &entry, palette(index), point_shape(index))?;
    }
    draw_markers(&mut side, markers, false)?;
    if any_flagged {
        flagged_entry(&mut side)?;
    }
    draw_line_legend(&mut side, corner, font)
}

/// The legend entry of flagged points.
fn flagged_entry<'a, B: DrawingBackend + 'a>(chart: &mut Plot<'a, B>) -> DrawResult<B> {
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label(FLAGGED_LABEL)
        .legend(|(x, y)| Cross::new((x + 12, y), 8, BLACK.stroke_width(2)));
    Ok(())
}

/// A line chart's legend, at `corner` of `chart`'s plot, its text `font` points.
fn draw_line_legend<'a, B: DrawingBackend + 'a>(
    chart: &mut Plot<'a, B>,
    corner: SeriesLabelPosition,
    font: f64,
) -> DrawResult<B> {
    chart
        .configure_series_labels()
        .position(corner)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, font))
        .draw()
}

/// The `x` and `y` ranges of a line chart: every point and marker, `y` from zero.
fn lines_extent(lines: &[Line], markers: &[Marker]) -> ((f64, f64), (f64, f64)) {
    let xs = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.0))
        .chain(markers.iter().map(|m| m.x));
    let ys = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .chain(markers.iter().map(|m| m.y));
    (range(xs, false), range(ys, true))
}

/// The line through a line's finite points, solid or dashed, with its legend entry (a triangle
/// on it for a line whose points are triangles).
fn draw_trace<'a, B: DrawingBackend + 'a>(
    chart: &mut Plot<'a, B>,
    line: &Line,
    color: RGBColor,
    shape: PointShape,
) -> DrawResult<B> {
    let pts: Vec<(f64, f64)> = line
        .points
        .iter()
        .copied()
        .filter(|p| p.1.is_finite())
        .collect();
    let label = line.label.clone();
    if line.scatter {
        let series = chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(label);
        match shape {
            PointShape::Circle => {
                series.legend(move |(x, y)| Circle::new((x + 12, y), 4, color.filled()))
            }
            PointShape::Triangle => {
                series.legend(move |(x, y)| TriangleMarker::new((x + 12, y), 6, color.filled()))
            }
        };
    } else if line.dashed {
        let series = chart
            .draw_series(DashedLineSeries::new(pts, 12, 8, color.stroke_width(3)))?
            .label(label);
        let dash = move |(x, y): (i32, i32)| {
            DashedPathElement::new(vec![(x, y), (x + 24, y)], 7, 4, color.stroke_width(3))
        };
        match shape {
            PointShape::Circle => series.legend(dash),
            PointShape::Triangle => series.legend(move |(x, y)| {
                EmptyElement::at((0, 0))
                    + dash((x, y))
                    + TriangleMarker::new((x + 12, y), 7, color.stroke_width(2))
            }),
        };
    } else {
        let series = chart
            .draw_series(LineSeries::new(pts, color.stroke_width(3)))?
            .label(label);
        let solid = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
        };
        match shape {
            PointShape::Circle => series.legend(solid),
            PointShape::Triangle => series.legend(move |(x, y)| {
                EmptyElement::at((0, 0))
                    + solid((x, y))
                    + TriangleMarker::new((x + 12, y), 7, color.filled())
            }),
        };
    }
    Ok(())
}

/// A line's points: a circle at each valid one (unless the line is dense), a cross at each
/// flagged one. Returns whether any point is flagged.
fn draw_points<B: DrawingBackend>(
    chart: &mut Plot<'_, B>,
    line: &Line,
    color: RGBColor,
    shape: PointShape,
) -> Result<bool, DrawError<B>> {
    let flagged = |k: usize| line.flagged.get(k).copied().unwrap_or(false);
    let point_style = if line.dashed {
        color.stroke_width(2)
    } else {
        color.filled()
    };
    // A dense line (a fine sweep) is its own trace: circles would only blot it. A scatter is
    // its points, small.
    let dense = line.points.len() > DENSE_LINE && !line.scatter;
    let radius = if line.scatter { 3 } else { 5 };
    let shown = line
        .points
        .iter()
        .enumerate()
        .filter(|(k, p)| !dense && !flagged(*k) && p.1.is_finite())
        .map(|(_, p)| *p);
    match shape {
        PointShape::Circle => {
            chart.draw_series(shown.map(|p| Circle::new(p, radius, point_style)))?;
        }
        PointShape::Triangle => {
            chart.draw_series(shown.map(|p| TriangleMarker::new(p, radius + 2, point_style)))?;
        }
    }
    chart.draw_series(
        line.points
            .iter()
            .enumerate()
            .filter(|(k, p)| flagged(*k) && p.1.is_finite())
            .map(|(_, p)| Cross::new(*p, 9, color.stroke_width(3))),
    )?;
    Ok(line.points.iter().enumerate().any(|(k, _)| flagged(k)))
}

/// Reference points, alternately filled triangles and hollow squares, so that two references at
/// one speed stay apart, with their legend entries; without `drawn`, the entries alone.
fn draw_markers<'a, B: DrawingBackend + 'a>(
    chart: &mut Plot<'a, B>,
    markers: &[Marker],
    drawn: bool,
) -> DrawResult<B> {
    let n = usize::from(drawn);
    for (k, m) in markers.iter().enumerate() {
        if k % 2 == 0 {
            chart
                .draw_series(
                    std::iter::once(TriangleMarker::new((m.x, m.y), 10, BLACK.filled())).take(n),
                )?
                .label(m.label.clone())
                .legend(|(x, y)| TriangleMarker::new((x + 12, y), 8, BLACK.filled()));
        } else {
            let square = |at: (f64, f64), r: i32| {
                EmptyElement::at(at) + Rectangle::new([(-r, -r), (r, r)], BLACK.stroke_width(3))
            };
            chart
                .draw_series(std::iter::once(square((m.x, m.y), 8)).take(n))?
                .label(m.label.clone())
                .legend(|(x, y)| {
                    EmptyElement::at((x + 12, y))
                        + Rectangle::new([(-6, -6), (6, 6)], BLACK.stroke_width(2))
                });
        }
    }
    Ok(())
}

/// One panel of a stacked time-history chart.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub y: String,
    /// Named traces `(label, points)`.
    pub traces: Vec<(String, Vec<(f64, f64)>)>,
    /// Half-width of the settling band `±ε·P`, drawn shaded.
    pub band: Option<f64>,
    /// Legend text of the band (default: "±ε·peak").
    pub band_label: Option<String>,
    /// Decay time, drawn as a vertical line, or the reason it has none.
    pub decay: Option<Result<f64, String>>,
    /// Legend text of the vertical marker (default: "decay time {t} s").
    pub marker_label: Option<String>,
}

/// Top left when the traces are quieter in the first third of the time axis than in the last,
/// else top right.
fn quiet_corner(p: &Panel, t0: f64, t1: f64) -> SeriesLabelPosition {
    let third = (t1 - t0) / 3.0;
    let loudest = |from: f64, to: f64| {
        p.traces
            .iter()
            .flat_map(|t| t.1.iter())
            .filter(|q| q.0 >= from && q.0 <= to)
            .fold(0.0f64, |a, q| a.max(q.1.abs()))
    };
    if loudest(t0, t0 + third) < loudest(t1 - third, t1) {
        SeriesLabelPosition::UpperLeft
    } else {
        SeriesLabelPosition::UpperRight
    }
}

/// Panels stacked vertically on a shared time axis, `width` × `panel_height` px each.
pub fn panels_chart(
    path: &Path,
    title: &str,
    x: &str,
    panels: &[Panel],
    width: u32,
    panel_height: u32,
) -> Result<(), ChartError> {
    let xs = panels
        .iter()
        .flat_map(|p| p.traces.iter().flat_map(|t| t.1.iter().map(|q| q.0)));
    let stack = Stack {
        title,
        x,
        legend: &[],
    };
    panels_chart_each(
        path,
        &stack,
        (panels.len(), xs),
        &|i| Cow::Borrowed(&panels[i]),
        (width, panel_height),
    )
}

/// What a stack of panels shares: its title, the shared axis's title and, for panels that show
/// the same traces, one legend for them all, set in columns under the title (each panel then
/// draws none, and a trace's entry takes its colour and dashes from its place in the list).
#[derive(Debug, Clone, Copy)]
pub struct Stack<'a> {
    pub title: &'a str,
    pub x: &'a str,
    pub legend: &'a [String],
}

/// [`panels_chart`] of `n` panels made one at a time by `panel(i)`, each dropped once it is
/// drawn, over the axis the values `xs` span (every point's abscissa, as [`panels_chart`]
/// takes them from its panels): what a chart of many points needs, so that it holds one panel
/// at a time. Without a shared legend the picture is the one [`panels_chart`] draws of the same
/// panels; with one, the picture is taller by the legend's rows.
pub fn panels_chart_each<'p>(
    path: &Path,
    stack: &Stack<'_>,
    (n, xs): (usize, impl Iterator<Item = f64>),
    panel: &dyn Fn(usize) -> Cow<'p, Panel>,
    (width, panel_height): (u32, u32),
) -> Result<(), ChartError> {
    register_fonts();
    let rows = n.max(1) as u32;
    let legend = SharedLegend::new(stack.legend, width).map_err(|e| err(path, e))?;
    let height = 60 + rows * panel_height + legend.height();
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    let time = range(xs, false);
    draw_panels(&root, stack, &legend, (n, time), panel).map_err(|e| err(path, e))?;
    root.present().map_err(|e| err(path, e))
}

/// The size of a legend's text.
const LEGEND_FONT: f64 = 17.0;
/// The height of one row of a shared legend, px.
const LEGEND_ROW: u32 = 26;

/// A legend shared by a stack's panels, laid out in as many columns as the width holds.
struct SharedLegend<'a> {
    labels: &'a [String],
    columns: usize,
    column_width: u32,
}

impl<'a> SharedLegend<'a> {
    fn new(labels: &'a [String], width: u32) -> FontResult<Self> {
        let font = FontDesc::new(FontFamily::Name(FONT), LEGEND_FONT, FontStyle::Normal);
        let mut widest = 0;
        for label in labels {
            widest = widest.max(font.box_size(label)?.0);
        }
        // A sample line of 24 px, 8 px to the text, 28 px to the next column.
        let column_width = widest + 60;
        let room = width.saturating_sub(2 * 40).max(column_width);
        let columns = ((room / column_width) as usize).clamp(1, labels.len().max(1));
        Ok(Self {
            labels,
            columns,
            column_width,
        })
    }

    fn rows(&self) -> u32 {
        self.labels.len().div_ceil(self.columns) as u32
    }

    /// The band's height, px: nothing without labels.
    fn height(&self) -> u32 {
        if self.labels.is_empty() {
            0
        } else {
            self.rows() * LEGEND_ROW + 12
        }
    }

    /// The entries, by rows, centred across `area`, with the lines' colours and dashes of
    /// [`draw_panel_traces`].
    fn draw<B: DrawingBackend>(&self, area: &DrawingArea<B, Shift>) -> DrawResult<B> {
        let width = area.dim_in_pixel().0;
        let used = self.columns as u32 * self.column_width - 28;
        let left = (width.saturating_sub(used) / 2) as i32;
        let style = TextStyle::from((FONT, LEGEND_FONT)).pos(Pos::new(HPos::Left, VPos::Center));
        for (k, label) in self.labels.iter().enumerate() {
            let (row, column) = ((k / self.columns) as i32, (k % self.columns) as i32);
            let x = left + column * self.column_width as i32;
            let y = 6 + row * LEGEND_ROW as i32 + LEGEND_ROW as i32 / 2;
            let line = palette(k).stroke_width(2);
            if point_shape(k) == PointShape::Circle {
                area.draw(&PathElement::new(vec![(x, y), (x + 24, y)], line))?;
            } else {
                area.draw(&DashedPathElement::new(
                    vec![(x, y), (x + 24, y)],
                    7,
                    4,
                    line,
                ))?;
            }
            area.draw(&Text::new(label.as_str(), (x + 32, y), style.clone()))?;
        }
        Ok(())
    }
}

fn draw_panels<'p, B: DrawingBackend>(
    root: &DrawingArea<B, Shift>,
    stack: &Stack<'_>,
    legend: &SharedLegend<'_>,
    (n, time): (usize, (f64, f64)),
    panel: &dyn Fn(usize) -> Cow<'p, Panel>,
) -> DrawResult<B> {
    root.fill(&WHITE)?;
    let root = root.titled(stack.title, (FONT, 30).into_font().style(FontStyle::Bold))?;
    if n == 0 {
        return root.draw(&Text::new("no data", (40, 40), (FONT, 28)));
    }
    let (band, root) = root.split_vertically(legend.height());
    legend.draw(&band)?;
    let own_legends = legend.labels.is_empty();
    let areas = root.split_evenly((n, 1));
    for (i, area) in areas.iter().enumerate() {
        let bottom = i + 1 == n;
        draw_panel(
            area,
            &panel(i),
            time,
            (bottom.then_some(stack.x), own_legends),
        )?;
    }
    Ok(())
}

/// One panel over the shared time axis `(t0, t1)`; the bottom panel, given `x`, carries the
/// axis title and the tick labels' room; `legend`: whether it draws its own legend.
fn draw_panel<B: DrawingBackend>(
    area: &DrawingArea<B, Shift>,
    p: &Panel,
    (t0, t1): (f64, f64),
    (x, legend): (Option<&str>, bool),
) -> DrawResult<B> {
    let band = p.band.unwrap_or(0.0);
    let (y0, y1) = range(
        p.traces
            .iter()
            .flat_map(|t| t.1.iter().map(|q| q.1))
            .chain([band, -band]),
        false,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 22))
        .margin_left(16)
        .margin_right(24)
        .margin_top(4)
        .x_label_area_size(if x.is_some() { 60 } else { 28 })
        .y_label_area_size(100)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(p.y.as_str())
        .axis_desc_style((FONT, 20))
        .label_style((FONT, 17))
        .light_line_style(RGBColor(238, 238, 238));
    if let Some(x) = x {
        mesh.x_desc(x);
    }
    mesh.draw()?;
    if p.band.is_some() {
        draw_band(&mut chart, p, band, (t0, t1))?;
    }
    draw_panel_traces(&mut chart, p)?;
    draw_decay(&mut chart, p, (y0, y1))?;
    if !legend {
        return Ok(());
    }
    chart
        .configure_series_labels()
        .position(quiet_corner(p, t0, t1))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(170, 170, 170))
        .label_font((FONT, 17))
        .draw()
}

/// A panel's traces, each in the colour of its place among them, so that a trace keeps its
/// colour from panel to panel; one that repeats a colour (past the palette's [`COLOURS`]) is
/// dashed. A trace with no finite point (a signal its vehicle does not have, such as a fourth
/// axle of a two-axle truck) is neither drawn nor listed, and a non-finite point is left out.
fn draw_panel_traces<'a, B: DrawingBackend + 'a>(
    chart: &mut Plot<'a, B>,
    p: &Panel,
) -> DrawResult<B> {
    for (k, (label, pts)) in p.traces.iter().enumerate() {
        let pts: Vec<(f64, f64)> = pts.iter().copied().filter(|q| q.1.is_finite()).collect();
        if pts.is_empty() {
            continue;
        }
        let color = palette(k);
        let style = color.stroke_width(2);
        if point_shape(k) == PointShape::Circle {
            chart
                .draw_series(LineSeries::new(pts, style))?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        } else {
            chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, style))?
                .label(label.clone())
                .legend(move |(x, y)| {
                    DashedPathElement::new(vec![(x, y), (x + 24, y)], 7, 4, style)
                });
        }
    }
    Ok(())
}

/// The settling band `±band`, shaded across the time axis `(t0, t1)`.
fn draw_band<'a, B: DrawingBackend + 'a>(
    chart: &mut Plot<'a, B>,
    p: &Panel,
    band: f64,
    (t0, t1): (f64, f64),
) -> DrawResult<B> {
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(t0, -band), (t1, band)],
            RGBColor(0, 158, 115).mix(0.18).filled(),
        )))?
        .label(p.band_label.clone().unwrap_or_else(|| "±ε·peak".into()))
        .legend(|(x, y)| {
            Rectangle::new(
                [(x, y - 6), (x + 24, y + 6)],
                RGBColor(0, 158, 115).mix(0.3).filled(),
            )
        });
    Ok(())
}

/// The decay time as a red vertical line across `(y0, y1)`, or, for a signal that never
/// settles, a legend entry saying why.
fn draw_decay<'a, B: DrawingBackend + 'a>(
    chart: &mut Plot<'a, B>,
    p: &Panel,
    (y0, y1): (f64, f64),
) -> DrawResult<B> {
    let red = RGBColor(200, 30, 30);
    match &p.decay {
        Some(Ok(td)) if td.is_finite() => {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(*td, y0), (*td, y1)],
                    red.stroke_width(2),
                )))?
                .label(
                    p.marker_label
                        .clone()
                        .unwrap_or_else(|| format!("decay time {td:.2} s")),
                )
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x + 12, y - 8), (x + 12, y + 8)], red.stroke_width(2))
                });
        }
        Some(Err(why)) => {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                .label(format!("never settles: {why}"))
                .legend(move |(x, y)| Cross::new((x + 12, y), 6, red.stroke_width(2)));
        }
        _ => {}
    }
    Ok(())
}

/// Values over a grid, `values[iy][ix]` at `(xs[ix], ys[iy])`; `None` cells are drawn grey
/// (no figure there), `flagged` cells carry a cross (a figure from a flagged case).
#[derive(Debug, Clone, Default)]
pub struct HeatMap {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub values: Vec<Vec<Option<f64>>>,
    pub flagged: Vec<Vec<bool>>,
    /// Legend text for the crosses.
    pub flagged_label: String,
    /// A curve drawn over the map (a critical-speed contour), with its label.
    pub contour: Vec<(f64, f64)>,
    pub contour_label: String,
}

/// Cell edges around sorted centres: midpoints, and half a spacing beyond the ends.
fn edges(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => vec![0.0, 1.0],
        1 => vec![
            c[0] - 0.5 * c[0].abs().max(1e-3) * 0.1,
            c[0] + 0.5 * c[0].abs().max(1e-3) * 0.1,
        ],
        n => {
            let mut e = vec![c[0] - 0.5 * (c[1] - c[0])];
            e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
            e
        }
    }
}

/// A heat map with a colour bar (PNG, 1200 × 900 px).
pub fn heatmap_chart(
    path: &Path,
    axes: &Axes<'_>,
    z: &str,
    map: &HeatMap,
) -> Result<(), ChartError> {
    register_fonts();
    let root = BitMapBackend::new(path, (1200, 900)).into_drawing_area();
    draw_heatmap(&root, axes, z, map).map_err(|e| err(path, e))?;
    root.present().map_err(|e| err(path, e))
}

fn draw_heatmap<B: DrawingBackend>(
    root: &DrawingArea<B, Shift>,
    axes: &Axes<'_>,
    z: &str,
    map: &HeatMap,
) -> DrawResult<B> {
    root.fill(&WHITE)?;
    let (main, bar) = root.split_horizontally(990);
    let xe = edges(&map.xs);
    let ye = edges(&map.ys);
    let (x0, x1) = (xe[0], xe[xe.len() - 1]);
    let (y0, y1) = (ye[0], ye[ye.len() - 1]);
    let zs = range(map.values.iter().flatten().flatten().copied(), false);
    let mut chart = ChartBuilder::on(&main)
        .caption(axes.title, title_font(&main, axes.title, 28))
        .margin(24)
        .x_label_area_size(70)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(axes.x)
        .y_desc(axes.y)
        .axis_desc_style((FONT, 24))
        .label_style((FONT, 20))
        .draw()?;
    draw_cells(&mut chart, map, (&xe, &ye), zs)?;
    let crossed = draw_flagged_cells(&mut chart, map)?;
    draw_contour(&mut chart, map)?;
    if map.contour.len() > 1 || crossed {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, 20))
            .draw()?;
    }
    draw_colour_bar(&bar, z, zs)
}

/// The colour of `v` on the Viridis scale over `(z0, z1)`.
fn heat(v: f64, (z0, z1): (f64, f64)) -> RGBColor {
    ViridisRGB::get_color_normalized(v, z0, z1)
}

/// Each cell between its edges `(xe, ye)`, coloured by its value over `zs`, grey without one.
fn draw_cells<'a, B: DrawingBackend + 'a>(
    chart: &mut Plot<'a, B>,
    map: &HeatMap,
    (xe, ye): (&[f64], &[f64]),
    zs: (f64, f64),
) -> DrawResult<B> {
    for (iy, row) in map.values.iter().enumerate() {
        for (ix, v) in row.iter().enumerate() {
            let (Some(&xa), Some(&xb), Some(&ya), Some(&yb)) =
                (xe.get(ix), xe.get(ix + 1), ye.get(iy), ye.get(iy + 1))
            else {
                continue;
            };
            let fill = match v {
                Some(v) if v.is_finite() => heat(*v, zs).filled(),
                _ => RGBColor(200, 200, 200).filled(),
            };
            chart.draw_series(std::iter::once(Rectangle::new([(xa, ya), (xb, yb)], fill)))?;
        }
    }
    Ok(())
}

/// A white cross on each flagged cell, and their legend entry; returns whether there was any.
fn draw_flagged_cells<'a, B: DrawingBackend + 'a>(
    chart: &mut Plot<'a, B>,
    map: &HeatMap,
) -> Result<bool, DrawError<B>> {
    let mut crossed = false;
    for (iy, row) in map.flagged.iter().enumerate() {
        for (ix, f) in row.iter().enumerate() {
            if let (true, Some(&x), Some(&y)) = (*f, map.xs.get(ix), map.ys.get(iy)) {
                chart.draw_series(std::iter::once(Cross::new(
                    (x, y),
                    6,
                    WHITE.stroke_width(2),
                )))?;
                crossed = true;
            }
        }
    }
    if crossed {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(map.flagged_label.clone())
            .legend(|(x, y)| Cross::new((x + 12, y), 6, BLACK.stroke_width(2)));
    }
    Ok(crossed)
}

/// The map's contour, black on a white halo so that it reads on every colour.
fn draw_contour<'a, B: DrawingBackend + 'a>(
    chart: &mut Plot<'a, B>,
    map: &HeatMap,
) -> DrawResult<B> {
    if map.contour.len() > 1 {
        chart
            .draw_series(LineSeries::new(
                map.contour.iter().copied(),
                WHITE.stroke_width(5),
            ))?
            .label(map.contour_label.clone())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(3)));
        chart.draw_series(LineSeries::new(
            map.contour.iter().copied(),
            BLACK.stroke_width(3),
        ))?;
    }
    Ok(())
}

/// The decimals of every label of a colour bar over `(z0, z1)`: those of the finest tick step
/// plotters may take for its ten labels (a power of ten times 1, 2 or 5, never below a tenth of
/// the range), at least one, so that the labels read "13.95" and "14.00", not "13.95" and "14.0".
pub fn colour_bar_decimals((z0, z1): (f64, f64)) -> usize {
    (-((z1 - z0) / 10.0).log10().floor()).max(1.0) as usize
}

/// The colour bar over `(z0, z1)`, titled `z`.
fn draw_colour_bar<B: DrawingBackend>(
    bar: &DrawingArea<B, Shift>,
    z: &str,
    (z0, z1): (f64, f64),
) -> DrawResult<B> {
    let mut cb = ChartBuilder::on(bar)
        .margin_top(80)
        .margin_bottom(94)
        .margin_right(30)
        .y_label_area_size(120)
        .build_cartesian_2d(0.0..1.0, z0..z1)?;
    let decimals = colour_bar_decimals((z0, z1));
    let label = |v: &f64| format!("{v:.decimals$}");
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(z)
        .y_label_formatter(&label)
        .axis_desc_style((FONT, 20))
        .label_style((FONT, 18))
        .draw()?;
    let steps = 100;
    cb.draw_series((0..steps).map(|i| {
        let a = z0 + (z1 - z0) * i as f64 / steps as f64;
        let b = z0 + (z1 - z0) * (i + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], heat(0.5 * (a + b), (z0, z1)).filled())
    }))?;
    Ok(())
}

/// One bar pair of a tornado chart: the output's relative change (%) with the parameter at
/// `-δ` and at `+δ`.
#[derive(Debug, Clone)]
pub struct TornadoBar {
    pub label: String,
    pub low: f64,
    pub high: f64,
    /// Drawn in grey, hollow: a parameter whose effect is not a derivative (non-smooth).
    pub marked: bool,
}

/// A tornado chart, in the order given, first on top (PNG, 1200 px wide, 40 px a bar): each
/// row's `low` in the upper half, its `high` in the lower, named in the legend by `legend`. The
/// axis is symmetric about 0 unless every value is >= 0 (then it starts at 0).
pub fn tornado_chart(
    path: &Path,
    axes: &Axes<'_>,
    bars: &[TornadoBar],
    legend: [&str; 2],
) -> Result<(), ChartError> {
    register_fonts();
    let h = 160 + 40 * bars.len().max(1) as u32;
    let root = BitMapBackend::new(path, (1200, h)).into_drawing_area();
    draw_tornado(&root, axes, bars, legend).map_err(|e| err(path, e))?;
    root.present().map_err(|e| err(path, e))
}

fn draw_tornado<B: DrawingBackend>(
    root: &DrawingArea<B, Shift>,
    axes: &Axes<'_>,
    bars: &[TornadoBar],
    legend: [&str; 2],
) -> DrawResult<B> {
    root.fill(&WHITE)?;
    let n = bars.len().max(1);
    let (x0, x1) = range(bars.iter().flat_map(|b| [b.low, b.high]), true);
    let m = x0.abs().max(x1.abs());
    let positive = bars.iter().all(|b| b.low >= 0.0 && b.high >= 0.0);
    let left = if positive { 0.0 } else { -m };
    let labels: Vec<String> = bars.iter().map(|b| b.label.clone()).collect();
    // About 9 px a character of the 18 px labels.
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as u32;
    let mut chart = ChartBuilder::on(root)
        .caption(axes.title, title_font(root, axes.title, 28))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size((9 * longest + 20).clamp(300, 560))
        .build_cartesian_2d(left..m, -0.5..(n as f64 - 0.5))?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n)
        .y_label_formatter(&|y| {
            let i = y.round();
            // Largest effect on top: bar k sits at y = n - 1 - k.
            let k = n as f64 - 1.0 - i;
            if (y - i).abs() < 1e-6 && k >= 0.0 {
                labels.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .x_desc(axes.x)
        .axis_desc_style((FONT, 22))
        .label_style((FONT, 18))
        .draw()?;
    let minus = RGBColor(0, 114, 178);
    let plus = RGBColor(213, 94, 0);
    let grey = RGBColor(150, 150, 150);
    for (k, b) in bars.iter().enumerate() {
        let y = (n - 1 - k) as f64;
        // -δ in the upper half of the row, +δ in the lower: both stay visible when they point
        // the same way.
        let (lo, hi) = if b.marked {
            (grey.stroke_width(2), grey.filled())
        } else {
            (minus.filled(), plus.filled())
        };
        chart.draw_series([
            Rectangle::new([(0.0, y), (b.low, y + 0.38)], lo),
            Rectangle::new([(0.0, y - 0.38), (b.high, y)], hi),
        ])?;
    }
    if bars.iter().any(|b| b.marked) {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("non-smooth: -δ hollow, +δ filled (a step, not a derivative)")
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 24, y + 6)], grey.filled()));
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label(legend[0])
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 24, y + 6)], minus.filled()));
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label(legend[1])
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 24, y + 6)], plus.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, 18))
        .draw()?;
    Ok(())
}
