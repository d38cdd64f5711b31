//! SVG figures with plotters: line charts of per-epoch or per-episode
//! series, and UAV trajectories over the area.

use std::path::Path;

use plotters::prelude::*;

/// A figure that could not be drawn or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {reason}")]
pub struct PlotError {
    /// The SVG file.
    pub file: String,
    /// What plotters reported.
    pub reason: String,
}

impl PlotError {
    fn new(path: &Path, e: impl std::fmt::Display) -> Self {
        Self {
            file: path.display().to_string(),
            reason: e.to_string(),
        }
    }
}

/// One named series of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Optional band (x, low, high), drawn shaded under the line.
    pub band: Vec<(f64, f64, f64)>,
}

impl Series {
    /// `value(n_t)` over epochs 1.. of a per-epoch count (epoch 0 left out,
    /// as the episode score leaves it out).
    pub fn per_epoch(label: &str, counts: &[usize], value: impl Fn(usize) -> f64) -> Self {
        Self {
            label: label.into(),
            points: counts
                .iter()
                .enumerate()
                .skip(1)
                .map(|(t, &n)| (t as f64, value(n)))
                .collect(),
            band: Vec::new(),
        }
    }
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// The span of the series along one axis: `f` picks a point's coordinate,
/// `fb` a band entry's (low, high) on that axis.
fn range(
    series: &[Series],
    f: impl Fn(&(f64, f64)) -> f64,
    fb: impl Fn(&(f64, f64, f64)) -> (f64, f64),
) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in series {
        for p in &s.points {
            lo = lo.min(f(p));
            hi = hi.max(f(p));
        }
        for b in &s.band {
            let (l, h) = fb(b);
            lo = lo.min(l);
            hi = hi.max(h);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 1.0, hi + 1.0);
    }
    (lo, hi)
}

/// A tick label in its shortest form: `80`, not `80.0`; `0.25`; at most 3
/// decimals. On an axis of whole numbers (epochs, served users) the ticks
/// plotters picks are whole and read as such.
fn tick(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// A line chart of `series` written to `path` (SVG).
pub fn lines(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    lines_marked(path, title, x_label, y_label, series, &[])
}

/// [`lines`] with a thin grey vertical line at each x of `marks` (events
/// such as a schedule's stage switches).
pub fn lines_marked(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    marks: &[f64],
) -> Result<(), PlotError> {
    let root = SVGBackend::new(path, (720, 380)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| PlotError::new(path, e))?;
    let (x0, x1) = range(series, |p| p.0, |b| (b.0, b.0));
    let (y0, y1) = range(series, |p| p.1, |b| (b.1, b.2));
    let pad = 0.05 * (y1 - y0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| PlotError::new(path, e))?;
    // Ticks in their shortest form; a light major grid under the data and
    // no minor one.
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .max_light_lines(0)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_label_formatter(&|x| tick(*x))
        .y_label_formatter(&|y| tick(*y))
        .draw()
        .map_err(|e| PlotError::new(path, e))?;
    for &x in marks {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x, y0 - pad), (x, y1 + pad)],
                RGBColor(150, 150, 150).stroke_width(1),
            )))
            .map_err(|e| PlotError::new(path, e))?;
    }
    for (i, s) in series.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        if !s.band.is_empty() {
            let mut poly: Vec<(f64, f64)> = s.band.iter().map(|b| (b.0, b.2)).collect();
            poly.extend(s.band.iter().rev().map(|b| (b.0, b.1)));
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2).filled())))
                .map_err(|e| PlotError::new(path, e))?;
        }
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
            .map_err(|e| PlotError::new(path, e))?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|e| PlotError::new(path, e))?;
    root.present().map_err(|e| PlotError::new(path, e))
}

/// What a trajectory figure draws under the UAVs: the users (grey dots) and
/// the hot-spot centres of each user snapshot (black crosses).
#[derive(Debug, Clone, Default)]
pub struct Ground {
    /// The users' positions at the start.
    pub users: Vec<(f64, f64)>,
    /// Each snapshot's hot-spot centres.
    pub centres: Vec<Vec<(f64, f64)>>,
}

/// UAV trajectories (solid, one colour each; `climbing[i]` epochs drawn
/// thin, e.g. while climbing) over the users and the hot-spot centres of
/// `ground`, in the area [0, side]².
pub fn trajectories(
    path: &Path,
    title: &str,
    side: f64,
    uavs: &[Vec<(f64, f64)>],
    climbing: &[usize],
    ground: &Ground,
) -> Result<(), PlotError> {
    let root = SVGBackend::new(path, (460, 460)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| PlotError::new(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(30)
        .build_cartesian_2d(0.0..side, 0.0..side)
        .map_err(|e| PlotError::new(path, e))?;
    chart
        .configure_mesh()
        .max_light_lines(0)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_label_formatter(&|x| tick(*x))
        .y_label_formatter(&|y| tick(*y))
        .draw()
        .map_err(|e| PlotError::new(path, e))?;
    let grey = RGBColor(170, 170, 170);
    chart
        .draw_series(
            ground
                .users
                .iter()
                .map(|&p| Circle::new(p, 2, grey.filled())),
        )
        .map_err(|e| PlotError::new(path, e))?;
    for (k, snapshot) in ground.centres.iter().enumerate() {
        let shade = 0.35 + 0.65 * (k + 1) as f64 / ground.centres.len().max(1) as f64;
        chart
            .draw_series(
                snapshot
                    .iter()
                    .map(|&p| Cross::new(p, 5, BLACK.mix(shade).stroke_width(2))),
            )
            .map_err(|e| PlotError::new(path, e))?;
    }
    for (i, tr) in uavs.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        let k = climbing.get(i).copied().unwrap_or(0).min(tr.len());
        if k > 0 {
            chart
                .draw_series(LineSeries::new(tr[..k].iter().copied(), c.stroke_width(1)))
                .map_err(|e| PlotError::new(path, e))?;
        }
        chart
            .draw_series(LineSeries::new(
                tr[k.saturating_sub(1)..].iter().copied(),
                c.stroke_width(3),
            ))
            .map_err(|e| PlotError::new(path, e))?
            .label(format!("UAV {}", i + 1))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(3)));
        if let (Some(a), Some(b)) = (tr.first(), tr.last()) {
            chart
                .draw_series([
                    Circle::new(*a, 4, c.filled()),
                    Circle::new(*b, 6, c.stroke_width(2)),
                ])
                .map_err(|e| PlotError::new(path, e))?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| PlotError::new(path, e))?;
    root.present().map_err(|e| PlotError::new(path, e))
}

/// A point, metres.
pub type Xy = (f64, f64);
/// A colour: red, green, blue.
pub type Rgb = (u8, u8, u8);

/// A fleet drawn from above, metres, each element in its own colour (RGB)
/// and opacity: what `/fleet/markers` holds for one epoch.
#[derive(Debug, Clone, Default)]
pub struct FleetPicture {
    /// The area drawn: [0, side]².
    pub side: f64,
    /// Coverage disks: centre, radius, colour, opacity (0 = not drawn).
    pub disks: Vec<(Xy, f64, Rgb, f64)>,
    /// Tracks: points, colour.
    pub tracks: Vec<(Vec<Xy>, Rgb)>,
    /// Users: position, colour.
    pub users: Vec<(Xy, Rgb)>,
    /// UAVs: position, colour, label.
    pub uavs: Vec<(Xy, Rgb, String)>,
}

/// Draws `p` from above: the coverage disks, the tracks, the users and the
/// UAVs with their labels.
pub fn fleet_picture(path: &Path, title: &str, p: &FleetPicture) -> Result<(), PlotError> {
    let err = |e| PlotError::new(path, e);
    let root = SVGBackend::new(path, (520, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..p.side, 0.0..p.side)
        .map_err(err)?;
    chart
        .configure_mesh()
        .max_light_lines(0)
        .bold_line_style(RGBColor(230, 230, 230))
        .x_desc("x (m)")
        .y_desc("y (m)")
        .x_label_formatter(&|x| tick(*x))
        .y_label_formatter(&|y| tick(*y))
        .draw()
        .map_err(err)?;
    // A disk's radius in pixels: the plotting area's width over the side.
    let (w, _) = chart.plotting_area().dim_in_pixel();
    let px = f64::from(w) / p.side.max(1e-9);
    let rgb = |(r, g, b): Rgb| RGBColor(r, g, b);
    chart
        .draw_series(p.disks.iter().filter(|d| d.3 > 0.0).map(|&(c, r, col, a)| {
            Circle::new(
                c,
                (r * px).round() as i32,
                rgb(col).mix(a.max(0.15)).filled(),
            )
        }))
        .map_err(err)?;
    for (points, col) in &p.tracks {
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                rgb(*col).stroke_width(2),
            ))
            .map_err(err)?;
    }
    chart
        .draw_series(
            p.users
                .iter()
                .map(|&(u, col)| Circle::new(u, 2, rgb(col).filled())),
        )
        .map_err(err)?;
    for (at, col, label) in &p.uavs {
        chart
            .draw_series([
                Circle::new(*at, 6, rgb(*col).filled()),
                Circle::new(*at, 6, BLACK.stroke_width(1)),
            ])
            .map_err(err)?;
        chart
            .draw_series([Text::new(
                label.clone(),
                (at.0 + 0.015 * p.side, at.1 + 0.015 * p.side),
                ("sans-serif", 12),
            )])
            .map_err(err)?;
    }
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn ticks_read_as_numbers_do() {
        assert_eq!(tick(80.0), "80");
        assert_eq!(tick(1.0), "1");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(-0.0001), "0");
        assert_eq!(tick(99.5), "99.5");
    }
}
