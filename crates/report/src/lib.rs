//! The report's SVG figures, drawn with `plotters` (SVG backend): task success per method and
//! task, and the per-frame AIRM before and after refinement of a representative trial (the
//! paper's Fig. `fig:smask_manip_refinement` a).

use plotters::prelude::*;

use physv2a_core::eval::report::Report;

const COLOURS: [RGBColor; 6] = [
    RGBColor(120, 120, 120),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
];

fn err(e: impl std::fmt::Display) -> physv2a_core::Error {
    physv2a_core::Error::Internal {
        what: "rendering a figure",
        message: e.to_string(),
    }
}

/// Grouped bars: task success rate per task (and over all tasks) for every method.
pub fn success_svg(r: &Report) -> physv2a_core::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1160, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        // The legend beside the plot, where it covers no bar.
        let (plot, side) = root.split_horizontally(820);
        let groups: Vec<String> = r.tasks.iter().cloned().chain(["all".to_owned()]).collect();
        let nm = r.method_order.len().max(1) as f64;
        let mut chart = ChartBuilder::on(&plot)
            .caption("Task success rate per method and task", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(0.0..groups.len() as f64, 0.0..100.0)
            .map_err(err)?;
        let g2 = groups.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            // Grid lines at the labelled values only (plotters' light mesh draws one every few
            // pixels, which renders as stripes).
            .light_line_style(TRANSPARENT)
            .bold_line_style(BLACK.mix(0.15))
            .x_labels(groups.len() * 2 + 1)
            .x_label_formatter(&move |x| {
                let i = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 0.26 && i < g2.len() {
                    g2[i].clone()
                } else {
                    String::new()
                }
            })
            .y_desc("task SR (%)")
            .y_labels(11)
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()
            .map_err(err)?;
        let mut legend = Vec::new();
        for (mi, m) in r.method_order.iter().enumerate() {
            let Some(mr) = r.methods.get(m) else { continue };
            let c = COLOURS[mi % COLOURS.len()];
            let bars: Vec<Rectangle<(f64, f64)>> = groups
                .iter()
                .enumerate()
                .map(|(gi, g)| {
                    let v = if g == "all" {
                        mr.all.task_sr
                    } else {
                        mr.per_task.get(g).map_or(0.0, |x| x.task_sr)
                    } * 100.0;
                    let w = 0.8 / nm;
                    let x0 = gi as f64 + 0.1 + mi as f64 * w;
                    Rectangle::new([(x0, 0.0), (x0 + w * 0.9, v)], c.filled())
                })
                .collect();
            chart.draw_series(bars).map_err(err)?;
            legend.push((mr.label.clone(), c));
        }
        draw_legend(&side, &legend, true)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A legend in its own area (`side`), one row per series: a swatch (`filled`: a box, else a
/// line) and the label.
fn draw_legend<DB: DrawingBackend>(
    side: &DrawingArea<DB, plotters::coord::Shift>,
    rows: &[(String, RGBColor)],
    filled: bool,
) -> physv2a_core::Result<()>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 15).into_font();
    for (k, (label, c)) in rows.iter().enumerate() {
        let y = 60 + 24 * k as i32;
        if filled {
            side.draw(&Rectangle::new([(8, y - 6), (22, y + 6)], c.filled()))
                .map_err(err)?;
        } else {
            side.draw(&PathElement::new(vec![(6, y), (24, y)], c.stroke_width(2)))
                .map_err(err)?;
        }
        side.draw(&Text::new(label.clone(), (30, y - 8), font.clone()))
            .map_err(err)?;
    }
    Ok(())
}

/// Per-frame AIRM to the target profile before and after refinement.
pub fn airm_svg(
    task: &str,
    trial: usize,
    before: &[f64],
    after: &[f64],
) -> physv2a_core::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 380)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (plot, side) = root.split_horizontally(800);
        let ymax = before
            .iter()
            .chain(after)
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
            .max(1e-3)
            * 1.1;
        let n = before.len().max(2);
        let mut chart = ChartBuilder::on(&plot)
            .caption(
                format!("SPD AIRM to the target profile per frame — {task}, trial {trial}"),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(52)
            .build_cartesian_2d(0.0..(n - 1) as f64, 0.0..ymax)
            .map_err(err)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .bold_line_style(BLACK.mix(0.15))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("frame")
            .y_desc("AIRM(M_t, M_c,t)")
            .draw()
            .map_err(err)?;
        let mut legend = Vec::new();
        for (label, v, c) in [
            ("before (gate)", before, COLOURS[2]),
            ("after (M3)", after, COLOURS[3]),
        ] {
            chart
                .draw_series(LineSeries::new(
                    v.iter().enumerate().map(|(i, y)| (i as f64, *y)),
                    c.stroke_width(2),
                ))
                .map_err(err)?;
            legend.push((label.to_owned(), c));
        }
        draw_legend(&side, &legend, false)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
