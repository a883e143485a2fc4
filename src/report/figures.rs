//! Figures of a run as SVG (plotters), after the paper's: robot paths (Fig.
//! 1, 4, 5, 7, in two projections), the cost γ (Fig. 6), robot speeds
//! (Fig. 2) and inter-robot distances (Fig. 3). Built from the recorded
//! trajectory only.

use crate::record::Trajectory;
use nalgebra::Vector3;
use plotters::prelude::*;

/// Inter-robot distances are drawn only up to this many robots (the pair
/// count grows as N²).
pub const MAX_ROBOTS_FOR_DISTANCES: usize = 16;

type Result<T> = std::result::Result<T, String>;

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("figure: {e:?}")
}

/// Figures draw at most this many rows (evenly thinned, last row kept), so
/// a long run still gives small files.
pub const MAX_POINTS: usize = crate::record::MAX_FIGURE_ROWS;

/// (file name, SVG text) for every figure of this trajectory.
pub fn render(name: &str, full: &Trajectory) -> Result<Vec<(&'static str, String)>> {
    if full.rows.len() < 2 {
        return Ok(Vec::new());
    }
    let stride = full.rows.len().div_ceil(MAX_POINTS);
    let last = full.rows.len() - 1;
    let rows = full
        .rows
        .iter()
        .enumerate()
        .filter(|(k, _)| k % stride == 0 || *k == last)
        .map(|(_, r)| r.clone());
    render_thinned(name, &Trajectory { rows: rows.collect() })
}

/// The figures of rows already thinned by the same rule (a streamed run
/// keeps exactly those).
pub fn render_thinned(name: &str, t: &Trajectory) -> Result<Vec<(&'static str, String)>> {
    if t.rows.len() < 2 {
        return Ok(Vec::new());
    }
    let mut out = vec![
        ("paths.svg", paths(name, t)?),
        ("gamma.svg", gamma(name, t)?),
        ("speeds.svg", speeds(name, t)?),
    ];
    if t.rows[0].robots.len() <= MAX_ROBOTS_FOR_DISTANCES {
        out.push(("distances.svg", distances(name, t)?));
    }
    Ok(out)
}

fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad)..(hi + pad)
}

/// One line chart: series of (t, y) points, one colour each.
fn line_chart(caption: &str, y_desc: &str, series: &[Vec<(f64, f64)>]) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let xs = range(series.iter().flatten().map(|p| p.0));
        let ys = range(series.iter().flatten().map(|p| p.1));
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(xs, ys)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(y_desc)
            .draw()
            .map_err(err)?;
        for (i, s) in series.iter().enumerate() {
            chart
                .draw_series(LineSeries::new(s.iter().copied(), Palette99::pick(i).stroke_width(2)))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn gamma(name: &str, t: &Trajectory) -> Result<String> {
    let floor = t.rows[0].gamma * 1e-16;
    let s: Vec<(f64, f64)> = t
        .rows
        .iter()
        .map(|r| (r.t, r.gamma.max(floor).max(f64::MIN_POSITIVE).log10()))
        .collect();
    line_chart(&format!("{name}: cost γ"), "log10 γ", &[s])
}

/// Speeds by finite differences between recorded rows.
fn speeds(name: &str, t: &Trajectory) -> Result<String> {
    let n = t.rows[0].robots.len();
    let series: Vec<Vec<(f64, f64)>> = (0..n)
        .map(|i| {
            t.rows
                .windows(2)
                .filter(|w| w[1].t > w[0].t)
                .map(|w| (w[1].t, (w[1].robots[i] - w[0].robots[i]).norm() / (w[1].t - w[0].t)))
                .collect()
        })
        .collect();
    line_chart(&format!("{name}: robot speeds ‖q̇_i‖"), "m/s", &series)
}

fn distances(name: &str, t: &Trajectory) -> Result<String> {
    let n = t.rows[0].robots.len();
    let mut series = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            series.push(
                t.rows
                    .iter()
                    .map(|r| (r.t, (r.robots[i] - r.robots[j]).norm()))
                    .collect(),
            );
        }
    }
    line_chart(&format!("{name}: inter-robot distances ‖q_ij‖"), "m", &series)
}

/// Paths projected on x–y and x–z: circles at the start, crosses at the
/// end, the target in black.
fn paths(name: &str, t: &Trajectory) -> Result<String> {
    let n = t.rows[0].robots.len();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                &format!("{name}: robot paths (start ○, end ×, target black)"),
                ("sans-serif", 20),
            )
            .map_err(err)?;
        let (left, right) = root.split_horizontally(550);
        for (area, (axis, label)) in [(left, (1usize, "y (m)")), (right, (2usize, "z (m)"))] {
            let all = t.rows.iter().flat_map(|r| r.robots.iter().copied().chain(r.target));
            let pts: Vec<Vector3<f64>> = all.collect();
            let mut chart = ChartBuilder::on(&area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(range(pts.iter().map(|p| p.x)), range(pts.iter().map(|p| p[axis])))
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("x (m)")
                .y_desc(label)
                .draw()
                .map_err(err)?;
            let proj = |p: &Vector3<f64>| (p.x, p[axis]);
            for i in 0..n {
                let color = Palette99::pick(i);
                chart
                    .draw_series(LineSeries::new(
                        t.rows.iter().map(|r| proj(&r.robots[i])),
                        color.stroke_width(2),
                    ))
                    .map_err(err)?;
                let (first, last) = (&t.rows[0].robots[i], &t.rows[t.rows.len() - 1].robots[i]);
                chart
                    .draw_series(std::iter::once(Circle::new(proj(first), 5, color.stroke_width(2))))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Cross::new(proj(last), 6, color.stroke_width(2))))
                    .map_err(err)?;
            }
            let target: Vec<(f64, f64)> = t.rows.iter().filter_map(|r| r.target.map(|p| proj(&p))).collect();
            if let Some(&end) = target.last() {
                chart
                    .draw_series(LineSeries::new(target.iter().copied(), BLACK.stroke_width(3)))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Cross::new(end, 8, BLACK.stroke_width(3))))
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}
