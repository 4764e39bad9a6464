//! Figures of the peg-in-hole insertion protocol (`report::InsertionReport`, thesis Fig. 3.7):
//! the success map (each trial's outcome at its lateral and angular error, one panel per grasp:
//! where the RCC effect shows, the tip-centred grasp's region should contain the others') and
//! the force against depth of every trial.

use crate::report::{GraspReport, InsertionReport};
use plotters::prelude::*;
use std::path::Path;

/// An outcome's colour and legend name.
fn style(outcome: &str) -> (RGBColor, &'static str) {
    match outcome {
        "inserted" => (RGBColor(30, 160, 70), "inserted"),
        "jammed" => (RGBColor(210, 40, 40), "jammed"),
        "slipped" => (RGBColor(230, 140, 20), "slipped"),
        _ => (RGBColor(130, 130, 130), "stuck"),
    }
}

const OUTCOMES: [&str; 4] = ["inserted", "jammed", "slipped", "stuck"];

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;
type Chart<'a, 'b> = ChartContext<
    'b,
    SVGBackend<'a>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A white figure at `path` titled `title`, and its `n` panels side by side (300 px each).
fn panels<'a>(path: &'a Path, title: &str, n: usize) -> Result<(Area<'a>, Vec<Area<'a>>), String> {
    let w = 300 * n as u32;
    let root = SVGBackend::new(path, (w.max(400), 360)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(title, ("sans-serif", 18))
        .map_err(|e| e.to_string())?;
    let panels = root.split_evenly((1, n));
    Ok((root, panels))
}

/// A panel's chart: its grasp's label, the ranges, the axes' `(x, y)` descriptions, the mesh.
fn chart<'a, 'b>(
    panel: &'b Area<'a>,
    label: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    (x_desc, y_desc): (&str, &str),
) -> Result<Chart<'a, 'b>, String> {
    let mut chart = ChartBuilder::on(panel)
        .caption(label, ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(chart)
}

/// The grasps that ran the insertion protocol, with their reports.
fn with_insertion(grasps: &[GraspReport]) -> Vec<(&str, &InsertionReport)> {
    grasps
        .iter()
        .filter_map(|g| g.insertion.as_ref().map(|i| (g.label.as_str(), i)))
        .collect()
}

/// Writes the success map to `path`: one panel per grasp, lateral error (mm) across, angular
/// error (°) up, a disc per trial in its outcome's colour. Nothing when no grasp ran it.
pub fn write_success_map(
    path: &Path,
    scenario: &str,
    grasps: &[GraspReport],
) -> Result<bool, String> {
    let runs = with_insertion(grasps);
    if runs.is_empty() {
        return Ok(false);
    }
    // The range of a coordinate over every trial, padded; `top` more above (the legend's room).
    let e = |f: &dyn Fn(&crate::report::InsertionTrialReport) -> f64, top: f64| {
        let v: Vec<f64> = runs
            .iter()
            .flat_map(|(_, i)| i.trials.iter().map(f))
            .collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            });
        let pad = ((hi - lo) * 0.1).max(0.25);
        (lo - pad, hi + pad + top * (hi - lo).max(1.0))
    };
    let (x0, x1) = e(&|t| t.lateral_error_m * 1e3, 0.0);
    let (y0, y1) = e(&|t| t.angular_error_rad.to_degrees(), 0.35);
    let (root, panels) = panels(path, &format!("{scenario}: insertion outcomes"), runs.len())?;
    for (panel, (label, ins)) in panels.iter().zip(&runs) {
        let axes = ("lateral error, mm", "angular error, °");
        let mut chart = chart(panel, label, x0..x1, y0..y1, axes)?;
        for o in OUTCOMES {
            let (color, name) = style(o);
            let pts: Vec<(f64, f64)> = ins
                .trials
                .iter()
                .filter(|t| style(&t.outcome).1 == o)
                .map(|t| (t.lateral_error_m * 1e3, t.angular_error_rad.to_degrees()))
                .collect();
            if pts.is_empty() {
                continue;
            }
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 6, color.filled())))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| Circle::new((x + 8, y), 5, color.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(true)
}

/// Writes the force against the insertion vs the tip's depth of every trial to `path`, one
/// panel per grasp, each trial's line in its outcome's colour, the force axis up to twice the
/// jam limit (a peg landing on the block's top passes it within a step). Nothing when no
/// grasp ran it.
pub fn write_force_profile(
    path: &Path,
    scenario: &str,
    grasps: &[GraspReport],
) -> Result<bool, String> {
    let runs = with_insertion(grasps);
    if runs.is_empty() {
        return Ok(false);
    }
    let samples = runs
        .iter()
        .flat_map(|(_, i)| i.trials.iter().flat_map(|t| t.samples.iter()));
    let (mut d0, mut d1, mut f1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for s in samples {
        d0 = d0.min(s.depth_m * 1e3);
        d1 = d1.max(s.depth_m * 1e3);
        f1 = f1.max(s.insertion_force_n);
    }
    let limit = runs.iter().fold(0.0f64, |a, (_, i)| a.max(i.max_force_n));
    let f1 = (f1 * 1.1).min(2.0 * limit).max(0.1);
    let title = format!("{scenario}: force against the insertion");
    let (root, panels) = panels(path, &title, runs.len())?;
    for (panel, (label, ins)) in panels.iter().zip(&runs) {
        let axes = ("tip depth below the mouth, mm", "force, N");
        let mut chart = chart(panel, label, d0..d1, 0.0..f1, axes)?;
        for t in &ins.trials {
            let (color, _) = style(&t.outcome);
            chart
                .draw_series(LineSeries::new(
                    t.samples
                        .iter()
                        .map(|s| (s.depth_m * 1e3, s.insertion_force_n)),
                    color.stroke_width(1),
                ))
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(true)
}
