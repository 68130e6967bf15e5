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
        let root = SVGBackend::with_string(&mut svg, (900, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let groups: Vec<String> = r.tasks.iter().cloned().chain(["all".to_owned()]).collect();
        let nm = r.method_order.len().max(1) as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption("Task success rate per method and task", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(0.0..groups.len() as f64, 0.0..130.0)
            .map_err(err)?;
        let g2 = groups.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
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
            .y_labels(14)
            .y_label_formatter(&|y| {
                if *y <= 100.0 {
                    format!("{y:.0}")
                } else {
                    String::new()
                }
            })
            .draw()
            .map_err(err)?;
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
            chart
                .draw_series(bars)
                .map_err(err)?
                .label(mr.label.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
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
        let root = SVGBackend::with_string(&mut svg, (900, 380)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let ymax = before
            .iter()
            .chain(after)
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
            .max(1e-3)
            * 1.1;
        let n = before.len().max(2);
        let mut chart = ChartBuilder::on(&root)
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
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("frame")
            .y_desc("AIRM(M_t, M_c,t)")
            .draw()
            .map_err(err)?;
        for (label, v, c) in [
            ("before (gate)", before, COLOURS[2]),
            ("after (M3)", after, COLOURS[3]),
        ] {
            chart
                .draw_series(LineSeries::new(
                    v.iter().enumerate().map(|(i, y)| (i as f64, *y)),
                    c.stroke_width(2),
                ))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
