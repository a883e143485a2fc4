//! Figures of a bench run (SVG, plotters), from its per-cell statistics
//! and rows alone (so a merge draws the same):
//! * `outcomes.svg`: collision (a crash under `on_contact: Crash` is one) and
//!   stuck (only under `on_contact: Continue`) rates with 95 % Wilson intervals
//!   per dynamics × strategy, pooled over the families (trial-weighted,
//!   same starts for every strategy);
//! * `rates.svg`: each cell's median fitted decay rate of γ against the
//!   theory's over the same fit window, where a model applies (y = x drawn).

use super::report::{wilson, Report};
use super::trial::TrialRow;
use plotters::prelude::*;

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("bench figure: {e:?}")
}

/// (dynamics, strategy) pooled: (label, trials, collided, stuck), in first-seen order.
fn pooled(rows: &[TrialRow]) -> Vec<(String, usize, usize, usize)> {
    let mut sorted: Vec<&TrialRow> = rows.iter().collect();
    sorted.sort_by_key(|r| r.index);
    let mut out: Vec<(String, usize, usize, usize)> = Vec::new();
    for r in sorted {
        let label = format!("{} / {}", r.dynamics, r.strategy);
        let i = match out.iter().position(|c| c.0 == label) {
            Some(i) => i,
            None => {
                out.push((label, 0, 0, 0));
                out.len() - 1
            }
        };
        out[i].1 += 1;
        out[i].2 += usize::from(r.collided());
        out[i].3 += usize::from(r.stuck);
    }
    out
}

/// `outcomes.svg`.
pub fn outcomes(title: &str, rows: &[TrialRow]) -> Result<String, String> {
    let cells = pooled(rows);
    let n = cells.len().max(1);
    let mut svg = String::new();
    {
        let height = (120 + 22 * n) as u32;
        let root = SVGBackend::with_string(&mut svg, (1000, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let labels: Vec<String> = cells.iter().map(|c| c.0.clone()).collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{title}: collided or crashed (red), stuck (blue: touched, never converged; Continue only), 95 % CI"),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(260)
            .build_cartesian_2d(0.0f64..1.0, -0.5f64..(n as f64 - 0.5))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("fraction of trials")
            .y_labels(n)
            .y_label_formatter(&|y| {
                let i = y.round();
                if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                    labels[labels.len() - 1 - i as usize].clone()
                } else {
                    String::new()
                }
            })
            .draw()
            .map_err(err)?;
        // Top row first: the first cell at the top.
        let y_of = |k: usize| (n - 1 - k) as f64;
        for (colour, offset, pick) in [(RED, 0.15, 2usize), (BLUE, -0.15, 3usize)] {
            let pts: Vec<(f64, f64, [f64; 2])> = cells
                .iter()
                .enumerate()
                .map(|(k, c)| {
                    let hits = if pick == 2 { c.2 } else { c.3 };
                    (hits as f64 / c.1 as f64, y_of(k) + offset, wilson(hits, c.1))
                })
                .collect();
            chart
                .draw_series(
                    pts.iter()
                        .map(|(_, y, ci)| PathElement::new(vec![(ci[0], *y), (ci[1], *y)], colour.stroke_width(2))),
                )
                .map_err(err)?;
            chart
                .draw_series(pts.iter().map(|(x, y, _)| Circle::new((*x, *y), 4, colour.filled())))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// `rates.svg`, or `None` when no cell has both rates.
pub fn rates(title: &str, rep: &Report) -> Result<Option<String>, String> {
    let mut dynamics: Vec<&str> = Vec::new();
    let pts: Vec<(usize, f64, f64)> = rep
        .cells
        .iter()
        .filter_map(|c| {
            let (t, f) = (c.theory_rate_median?, c.fitted_rate_median?);
            // A non-finite rate has no place on the axes (plotters' tick
            // search never ends on an infinite range).
            if !(t.is_finite() && f.is_finite()) {
                return None;
            }
            let d = match dynamics.iter().position(|x| *x == c.dynamics) {
                Some(d) => d,
                None => {
                    dynamics.push(&c.dynamics);
                    dynamics.len() - 1
                }
            };
            Some((d, t, f))
        })
        .collect();
    if pts.is_empty() {
        return Ok(None);
    }
    let hi = pts.iter().map(|p| p.1.max(p.2)).fold(0.0, f64::max) * 1.1;
    let hi = if hi.is_finite() && hi > 0.0 { hi } else { 1.0 };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{title}: fitted decay rate of γ vs the theory's (median per cell)"),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..hi, 0.0..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("theory: rate over the fit window (1/s)")
            .y_desc("measured: fitted rate (1/s)")
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(vec![(0.0, 0.0), (hi, hi)], BLACK.mix(0.4)))
            .map_err(err)?
            .label("measured = theory")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.mix(0.4)));
        for (d, name) in dynamics.iter().enumerate() {
            let colour = Palette99::pick(d).to_rgba();
            chart
                .draw_series(
                    pts.iter()
                        .filter(|p| p.0 == d)
                        .map(|p| Circle::new((p.1, p.2), 4, colour.filled())),
                )
                .map_err(err)?
                .label(name.to_string())
                .legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(Some(svg))
}
