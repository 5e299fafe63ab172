//! Plots of results, comparisons and histograms (a study's metrics), as PNG or SVG (chosen by the file extension), drawn with
//! `plotters`.
//!
//! Text is rendered with a TrueType font read from disk at run time — nothing is downloaded and
//! nothing is bundled: `$KIRCHHOFF_FONT` if set, else DejaVu Sans from Debian's `fonts-dejavu-core`
//! (`/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf`, installed by `scripts/setup`), else a few
//! other common sans-serif fonts. Without any, plotting fails with an error that says so.

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::compare::Comparison;
use crate::results::Results;
use crate::Error;

/// Font files tried in order after `$KIRCHHOFF_FONT`.
pub const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
];

/// Most points drawn per curve; longer series are reduced to the minimum and maximum of each of
/// `MAX_POINTS / 2` time buckets, which keeps every peak visible.
const MAX_POINTS: usize = 4000;

const COLOR_A: RGBColor = RGBColor(120, 170, 230);
const COLOR_SINGLE: RGBColor = RGBColor(31, 100, 170);
const COLOR_B: RGBColor = RGBColor(214, 39, 40);
const COLOR_DIFF: RGBColor = RGBColor(44, 120, 44);

/// Loads and registers the plots' font once (for every plot of the process: these and
/// `kirchhoff-linear`'s Bode plots); the error explains what to install.
pub fn ensure_font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let env = std::env::var("KIRCHHOFF_FONT").ok().filter(|s| !s.is_empty());
        let candidates: Vec<String> =
            env.iter().cloned().chain(FONT_PATHS.iter().map(|s| s.to_string())).collect();
        for path in &candidates {
            let Ok(bytes) = std::fs::read(path) else {
                if env.as_deref() == Some(path.as_str()) {
                    return Err(format!("KIRCHHOFF_FONT={path}: the file cannot be read"));
                }
                continue;
            };
            // The font registry keeps `&'static` data: the font is loaded once per process.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            return plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                .map_err(|_| format!("`{path}` is not a usable TrueType font"));
        }
        Err(format!(
            "no font for the plot's text: install Debian's fonts-dejavu-core (scripts/setup does), or set \
             KIRCHHOFF_FONT to a .ttf file; looked for {}",
            FONT_PATHS.join(", ")
        ))
    })
    .clone()
}

/// Axis label `name [unit]`, or `name` alone when the unit is unknown.
fn label(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// Tick label: plain for moderate magnitudes, scientific otherwise, with enough digits to tell
/// ticks `span` apart.
fn tick(v: f64, span: f64) -> String {
    if v == 0.0 || v.abs() < 1e-9 * span.abs() {
        return "0".into();
    }
    let a = v.abs().max(span.abs());
    if (1e-2..1e4).contains(&a) {
        let digits = (-(span.abs().max(1e-300)).log10().floor() + 1.0).clamp(0.0, 6.0) as usize;
        format!("{v:.digits$}")
    } else {
        let mantissa = (a.log10().floor() - span.abs().max(1e-300).log10().floor()).clamp(0.0, 8.0) as usize;
        format!("{v:.mantissa$e}")
    }
}

/// A round offset to subtract from an axis whose values vary by less than 1e-4 of their magnitude
/// (an accumulator's 2.50000006e6 Pa), so that its ticks show the variation; `0` otherwise.
fn axis_offset(lo: f64, hi: f64) -> f64 {
    let (span, mag) = (hi - lo, lo.abs().max(hi.abs()));
    if !span.is_finite() || span <= 0.0 || span > 1e-4 * mag {
        return 0.0;
    }
    let k = span.log10().ceil() as i32;
    ((lo + hi) / 2.0 / 10f64.powi(k)).round() * 10f64.powi(k)
}

/// The offset as a short decimal: `2.5e6`, not float noise such as `1.2345678900000001e3`.
fn offset_text(offset: f64) -> String {
    // Nine significant digits are more than an offset of at most 1e4 spans needs.
    let s = format!("{offset:.8e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
    format!("{m}e{e}")
}

/// `name [unit]` with ` − offset` after the name.
fn offset_label(label: &str, offset: f64) -> String {
    let off = offset_text(offset);
    match label.rfind(" [") {
        Some(k) => format!("{} − {off}{}", &label[..k], &label[k..]),
        None => format!("{label} − {off}"),
    }
}

/// Range of `ys` with a margin; a constant signal gets a band around its value.
fn y_range<'a>(series: impl IntoIterator<Item = &'a [f64]>) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &v in s {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return -1.0..1.0;
    }
    let span = hi - lo;
    if span <= 1e-12 * hi.abs().max(lo.abs()) || span == 0.0 {
        let pad = if hi == 0.0 { 1.0 } else { 0.05 * hi.abs() };
        return lo - pad..hi + pad;
    }
    lo - 0.05 * span..hi + 0.05 * span
}

/// At most [`MAX_POINTS`] points of `(t, y)`, keeping each bucket's extremes in time order.
fn decimate(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= MAX_POINTS {
        return t.iter().zip(y).map(|(&a, &b)| (a, b)).collect();
    }
    let buckets = MAX_POINTS / 2;
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for b in 0..buckets {
        let (s, e) = (b * n / buckets, ((b + 1) * n / buckets).max(b * n / buckets + 1));
        let (mut kmin, mut kmax) = (s, s);
        for k in s..e {
            if y[k] < y[kmin] {
                kmin = k;
            }
            if y[k] > y[kmax] {
                kmax = k;
            }
        }
        let (k1, k2) = if kmin <= kmax { (kmin, kmax) } else { (kmax, kmin) };
        out.push((t[k1], y[k1]));
        if k2 != k1 {
            out.push((t[k2], y[k2]));
        }
    }
    out.push((t[n - 1], y[n - 1]));
    out
}

/// One line chart into `area`. `curves`: (values, colour, legend label); the first is drawn wider
/// so that a second curve on top of it leaves it visible. Tick labels on the time axis only when
/// `x_label`.
#[allow(clippy::too_many_arguments)]
fn chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &[f64],
    caption: Option<&str>,
    y_label: &str,
    x_label: bool,
    curves: &[(&[f64], RGBColor, &str)],
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let (t0, t1) = (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(1.0));
    let x_range = if t1 > t0 { t0..t1 } else { t0 - 0.5..t0 + 0.5 };
    let y = y_range(curves.iter().map(|c| c.0));
    // A large value varying in its last digits is drawn relative to a round offset.
    let offset = axis_offset(y.start, y.end);
    let shifted: Vec<Vec<f64>> = if offset != 0.0 {
        curves.iter().map(|c| c.0.iter().map(|v| v - offset).collect()).collect()
    } else {
        Vec::new()
    };
    let y = y.start - offset..y.end - offset;
    let y_label = if offset != 0.0 { offset_label(y_label, offset) } else { y_label.to_string() };
    // Tick spacing is chosen by plotters; label digits are sized for a spacing of at most this.
    let (xs, ys) = ((x_range.end - x_range.start) / 16.0, (y.end - y.start) / 12.0);
    let x_fmt = |v: &f64| if x_label { tick(*v, xs) } else { String::new() };
    let y_fmt = |v: &f64| tick(*v, ys);
    let mut builder = ChartBuilder::on(area);
    builder.margin(8).margin_right(20).x_label_area_size(if x_label { 40 } else { 4 }).y_label_area_size(115);
    if let Some(c) = caption {
        builder.caption(c, ("sans-serif", 20));
    }
    let mut ch = builder.build_cartesian_2d(x_range, y).map_err(|e| err(&e))?;
    let mut mesh = ch.configure_mesh();
    mesh.y_desc(y_label.as_str())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .light_line_style(RGBColor(235, 235, 235));
    if x_label {
        mesh.x_desc("t [s]");
    }
    mesh.draw().map_err(|e| err(&e))?;
    let with_legend = curves.iter().any(|c| !c.2.is_empty());
    for (k, &(values, color, name)) in curves.iter().enumerate() {
        let values = shifted.get(k).map_or(values, Vec::as_slice);
        // Wider strokes grow spikes at the sharp joins of a ringing signal: 2 px at most.
        let width = if k == 0 { 2 } else { 1 };
        let s = ch
            .draw_series(LineSeries::new(decimate(t, values), color.stroke_width(width)))
            .map_err(|e| err(&e))?;
        if !name.is_empty() {
            s.label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3)));
        }
    }
    if with_legend {
        ch.configure_series_labels()
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| err(&e))?;
    }
    Ok(())
}

/// Grid of `n` cells: (columns, rows).
fn grid(n: usize) -> (usize, usize) {
    let cols = if n > 3 { 2 } else { 1 };
    (cols, n.div_ceil(cols).max(1))
}

fn draw_results<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    r: &Results,
    title: &str,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(|e| err(&e))?;
    let (cols, rows) = grid(r.signals.len());
    for (cell, s) in root.split_evenly((rows, cols)).iter().zip(&r.signals) {
        chart(cell, &r.t, Some(&s.name), &label(&s.name, &s.unit), true, &[(&s.values, COLOR_SINGLE, "")])?;
    }
    root.present().map_err(|e| err(&e))
}

fn draw_comparison<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    c: &Comparison,
    label_a: &str,
    label_b: &str,
    title: &str,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(|e| err(&e))?;
    let (cols, rows) = grid(c.signals.len());
    for (cell, s) in root.split_evenly((rows, cols)).iter().zip(&c.signals) {
        let (_, h) = cell.dim_in_pixel();
        let (top, bottom) = cell.split_vertically((h * 62 / 100) as i32);
        let caption =
            if s.name_a == s.name_b { s.name_a.clone() } else { format!("{} vs {}", s.name_a, s.name_b) };
        let caption = format!("{caption}: max |Δ| = {:.3e} at t = {:.4} s", s.max_abs, s.t_max_abs);
        chart(
            &top,
            &c.t,
            Some(&caption),
            &label(&s.name_a, &s.unit),
            false,
            &[(&s.a, COLOR_A, label_a), (&s.b, COLOR_B, label_b)],
        )?;
        let d = s.difference();
        chart(
            &bottom,
            &c.t,
            None,
            &label(&format!("Δ{}", s.name_a), &s.unit),
            true,
            &[(&d, COLOR_DIFF, "A − B")],
        )?;
    }
    root.present().map_err(|e| err(&e))
}

/// Whether a plot can be written to `path`: its name ends in `.png` or `.svg` (any case). The
/// command line asks before a run, so that a wrong name does not cost the run.
pub fn check_path(path: &Path) -> Result<(), Error> {
    is_svg(path).map(|_| ())
}

/// `Ok(true)` for `.svg`, `Ok(false)` for `.png`.
fn is_svg(path: &Path) -> Result<bool, Error> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => Ok(false),
        Some("svg") => Ok(true),
        _ => Err(Error::Plot {
            path: path.display().to_string(),
            message: "the file name must end in .png or .svg".into(),
        }),
    }
}

/// Backend by extension: `.png` or `.svg`.
fn with_backend(
    path: &Path,
    size: (u32, u32),
    png: impl FnOnce(DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
    svg: impl FnOnce(DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), Error> {
    let fail = |message: String| Error::Plot { path: path.display().to_string(), message };
    let svg_file = is_svg(path)?;
    ensure_font().map_err(fail)?;
    if svg_file {
        svg(SVGBackend::new(path, size).into_drawing_area()).map_err(fail)
    } else {
        png(BitMapBackend::new(path, size).into_drawing_area()).map_err(fail)
    }
}

/// Plots every signal of `r` in its own panel, with its unit on the axis, to a PNG or SVG file.
pub fn plot_results(path: &Path, r: &Results, title: &str) -> Result<(), Error> {
    if r.signals.is_empty() {
        return Err(Error::Plot { path: path.display().to_string(), message: "no signals to plot".into() });
    }
    let (cols, rows) = grid(r.signals.len());
    let size = (cols as u32 * 820, rows as u32 * 300 + 40);
    with_backend(path, size, |a| draw_results(a, r, title), |a| draw_results(a, r, title))
}

/// Plots each compared signal of both runs overlaid, with the difference A − B underneath, to a
/// PNG or SVG file. `label_a`, `label_b` name the runs in the legends.
pub fn plot_comparison(
    path: &Path,
    c: &Comparison,
    label_a: &str,
    label_b: &str,
    title: &str,
) -> Result<(), Error> {
    if c.signals.is_empty() {
        return Err(Error::Plot { path: path.display().to_string(), message: "no compared signals".into() });
    }
    let (cols, rows) = grid(c.signals.len());
    let size = (cols as u32 * 820, rows as u32 * 470 + 40);
    with_backend(
        path,
        size,
        |a| draw_comparison(a, c, label_a, label_b, title),
        |a| draw_comparison(a, c, label_a, label_b, title),
    )
}

/// A sample to draw as a histogram: its name, unit and values (non-finite values are left out).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// What was measured (`x.rise_time`).
    pub name: String,
    /// Its unit (`s`), or empty.
    pub unit: String,
    /// The values.
    pub values: Vec<f64>,
}

/// The counts of `values` in `bins` equal bins from `lo` to `hi` (the last bin includes `hi`).
pub fn histogram(values: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<usize> {
    let mut counts = vec![0; bins.max(1)];
    let width = (hi - lo) / counts.len() as f64;
    for &v in values.iter().filter(|v| v.is_finite() && **v >= lo && **v <= hi) {
        let k = if width > 0.0 { ((v - lo) / width) as usize } else { 0 };
        counts[k.min(bins.max(1) - 1)] += 1;
    }
    counts
}

fn draw_histograms<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    samples: &[Sample],
    bins: usize,
    title: &str,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(|e| err(&e))?;
    let (cols, rows) = grid(samples.len());
    for (cell, s) in root.split_evenly((rows, cols)).iter().zip(samples) {
        let finite: Vec<f64> = s.values.iter().copied().filter(|v| v.is_finite()).collect();
        let x = y_range([finite.as_slice()]);
        let counts = histogram(&finite, x.start, x.end, bins);
        let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.08;
        let width = (x.end - x.start) / bins.max(1) as f64;
        let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
        let caption = format!("{}: {} cases, mean {}", s.name, finite.len(), tick(mean, width / 10.0));
        let mut ch = ChartBuilder::on(cell)
            .margin(8)
            .margin_right(20)
            .caption(caption, ("sans-serif", 18))
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x.clone(), 0.0..top)
            .map_err(|e| err(&e))?;
        let xs = (x.end - x.start) / 16.0;
        let x_fmt = |v: &f64| tick(*v, xs);
        ch.configure_mesh()
            .x_desc(label(&s.name, &s.unit))
            .y_desc("cases")
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_labels(6)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&|v: &f64| format!("{v:.0}"))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        ch.draw_series(counts.iter().enumerate().map(|(k, &n)| {
            let x0 = x.start + k as f64 * width;
            Rectangle::new([(x0, 0.0), (x0 + width, n as f64)], COLOR_SINGLE.mix(0.8).filled())
        }))
        .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))
}

/// Plots each sample as a histogram of `bins` equal bins in its own panel, to a PNG or SVG file.
pub fn plot_histograms(path: &Path, samples: &[Sample], bins: usize, title: &str) -> Result<(), Error> {
    if samples.is_empty() {
        return Err(Error::Plot { path: path.display().to_string(), message: "no samples to plot".into() });
    }
    let (cols, rows) = grid(samples.len());
    let size = (cols as u32 * 620, rows as u32 * 380 + 40);
    with_backend(
        path,
        size,
        |a| draw_histograms(a, samples, bins, title),
        |a| draw_histograms(a, samples, bins, title),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short_and_distinguish_ticks() {
        assert_eq!(tick(0.5, 0.25), "0.50");
        assert_eq!(tick(2.5e6, 1e4), "2.50e6");
        assert_eq!(tick(3e-10, 1e-10), "3e-10");
        assert_eq!(tick(-1.5e-9, 5e-11), "-1.50e-9");
        assert_eq!(tick(0.0, 1.0), "0");
    }

    #[test]
    fn decimation_keeps_extremes_and_ends() {
        let t: Vec<f64> = (0..100_000).map(|k| k as f64).collect();
        let mut y = vec![0.0; t.len()];
        y[54_321] = 7.0;
        y[11] = -3.0;
        let d = decimate(&t, &y);
        assert!(d.len() <= MAX_POINTS + 1);
        assert!(d.contains(&(54_321.0, 7.0)) && d.contains(&(11.0, -3.0)));
        assert_eq!(d.last(), Some(&(99_999.0, 0.0)));
        assert!(d.windows(2).all(|w| w[1].0 >= w[0].0));
    }

    #[test]
    fn a_tiny_variation_on_a_large_value_is_drawn_from_an_offset() {
        // The accumulator: 2.5 MPa varying by 0.06 Pa.
        assert_eq!(axis_offset(2.499_999_995e6, 2.500_000_07e6), 2.5e6);
        assert_eq!(offset_label("Pac [Pa]", 2.5e6), "Pac − 2.5e6 [Pa]");
        assert_eq!(offset_label("x [a] [m]", 1234.56789), "x [a] − 1.23456789e3 [m]");
        assert_eq!(offset_text(1234.56789 + 1e-13), "1.23456789e3");
        assert_eq!(offset_text(-3.0e-7), "-3e-7");
        // P1: 2.498 to 2.5054 MPa, five digits tell the ticks apart; a signal around zero.
        assert_eq!(axis_offset(2.498e6, 2.5054e6), 0.0);
        assert_eq!(axis_offset(-1.0, 1.0), 0.0);
        assert_eq!(axis_offset(3.0, 3.0), 0.0);
    }

    #[test]
    fn histogram_counts_every_value_once() {
        // Bins [0,1), [1,2), [2,3]: the top edge belongs to the last bin.
        assert_eq!(histogram(&[0.0, 0.5, 1.0, 2.5, 3.0, f64::NAN, 4.0], 0.0, 3.0, 3), [2, 1, 2]);
    }

    #[test]
    fn constant_signal_gets_a_visible_range() {
        let r = y_range([&[2.0, 2.0][..]]);
        assert!(r.start < 2.0 && r.end > 2.0);
        let z = y_range([&[0.0][..]]);
        assert_eq!(z, -1.0..1.0);
    }
}

/// One signal of a fit: the data, the model with its initial and with its fitted parameters, all
/// at the same times.
#[derive(Clone, Debug, PartialEq)]
pub struct FitPanel {
    /// The signal's name.
    pub name: String,
    /// Its unit, or empty.
    pub unit: String,
    /// The data.
    pub data: Vec<f64>,
    /// The model before the fit.
    pub initial: Vec<f64>,
    /// The model after it.
    pub fitted: Vec<f64>,
}

fn draw_fit<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    t: &[f64],
    panels: &[FitPanel],
    title: &str,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(|e| err(&e))?;
    let (cols, rows) = grid(panels.len());
    for (cell, p) in root.split_evenly((rows, cols)).iter().zip(panels) {
        let (_, h) = cell.dim_in_pixel();
        let (top, bottom) = cell.split_vertically((h * 62 / 100) as i32);
        chart(
            &top,
            t,
            Some(&p.name),
            &label(&p.name, &p.unit),
            false,
            &[
                (&p.data, COLOR_A, "data"),
                (&p.initial, COLOR_DIFF, "initial"),
                (&p.fitted, COLOR_B, "fitted"),
            ],
        )?;
        let d0: Vec<f64> = p.initial.iter().zip(&p.data).map(|(f, d)| f - d).collect();
        let d: Vec<f64> = p.fitted.iter().zip(&p.data).map(|(f, d)| f - d).collect();
        chart(
            &bottom,
            t,
            None,
            &label(&format!("Δ{}", p.name), &p.unit),
            true,
            &[(&d0, COLOR_DIFF, "initial − data"), (&d, COLOR_B, "fitted − data")],
        )?;
    }
    root.present().map_err(|e| err(&e))
}

/// Plots each fitted signal: the data, the initial and the fitted model overlaid, and both
/// models' differences from the data underneath, to a PNG or SVG file.
pub fn plot_fit(path: &Path, t: &[f64], panels: &[FitPanel], title: &str) -> Result<(), Error> {
    if panels.is_empty() {
        return Err(Error::Plot { path: path.display().to_string(), message: "no fitted signals".into() });
    }
    let (cols, rows) = grid(panels.len());
    let size = (cols as u32 * 820, rows as u32 * 470 + 40);
    with_backend(path, size, |a| draw_fit(a, t, panels, title), |a| draw_fit(a, t, panels, title))
}
