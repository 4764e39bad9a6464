//! The sweep's summary: `summary.md` (outcome counts, the confusion matrices of predicted vs
//! measured stability, outcomes per axis value) and SVG plots in `figures/`:
//! - `outcome_<k>.svg`: per axis, the fraction of rows that passed, held, were measured stable
//!   and were predicted stable, against the axis' values (binned when drawn at random);
//! - `predicted_vs_measured.svg`: the smallest eigenvalue of K̃, measured against Nguyen's and
//!   the full model's prediction;
//! - `confusion.svg`: predicted-stable (Nguyen's K̃ ≻ 0) vs measured-stable;
//! - `map.svg` (two or more numeric axes): the points on the first two axes, by outcome.
//!
//! It keeps a few numbers per row (axis values, outcome flags), not the rows.

use super::SweepError;
use super::table::{Column, Row, Status};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Bins of a numeric axis with more distinct values than this.
const MAX_DISCRETE: usize = 24;

/// What the summary keeps of a row.
#[derive(Debug, Clone)]
struct Kept {
    numbers: Vec<Option<f64>>,
    labels: Vec<u32>,
    status: Status,
    held: Option<bool>,
    measured: Option<bool>,
    predicted: Option<bool>,
    model: Option<bool>,
    lambda: [Option<f64>; 3],
    /// The servo-limit protocol's factors: predicted, measured.
    servo: [Option<f64>; 2],
}

/// Accumulates the rows of a table.
#[derive(Debug)]
pub struct Summary {
    name: String,
    columns: Vec<Column>,
    /// Per axis, the distinct labels of a non-numeric axis in order of appearance.
    labels: Vec<Vec<String>>,
    rows: Vec<Kept>,
}

/// A plotted series: its name, colour and what it reads of an item.
type Series<T, V> = (&'static str, RGBColor, fn(&T) -> V);

/// A 2×2 confusion matrix: `[predicted][measured]`, false then true.
type Confusion = [[u64; 2]; 2];

impl Summary {
    /// An empty summary of a sweep's table.
    pub fn new(name: &str, columns: &[Column]) -> Self {
        Self {
            name: name.into(),
            columns: columns.to_vec(),
            labels: vec![Vec::new(); columns.len()],
            rows: Vec::new(),
        }
    }

    /// Adds a row.
    pub fn add(&mut self, r: &Row) {
        let labels = r
            .values
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let known = &mut self.labels[i];
                let k = known.iter().position(|x| x == l).unwrap_or_else(|| {
                    known.push(l.clone());
                    known.len() - 1
                });
                k as u32
            })
            .collect();
        self.rows.push(Kept {
            numbers: r.numbers.clone(),
            labels,
            status: r.status,
            held: r.held,
            measured: r.measured_stable,
            predicted: r.predicted_stable,
            model: r.model_stable,
            lambda: [
                r.lambda_min_thesis,
                r.lambda_min_model,
                r.lambda_min_measured,
            ],
            servo: [r.servo_limit_predicted, r.servo_limit_measured],
        });
    }

    /// Rows per status.
    pub fn statuses(&self) -> Vec<(Status, u64)> {
        [
            Status::Pass,
            Status::Fail,
            Status::Invalid,
            Status::Error,
            Status::Panic,
        ]
        .into_iter()
        .map(|s| (s, self.rows.iter().filter(|r| r.status == s).count() as u64))
        .collect()
    }

    fn confusion(&self, pred: impl Fn(&Kept) -> Option<bool>) -> Confusion {
        let mut m = [[0u64; 2]; 2];
        for r in &self.rows {
            if let (Some(p), Some(q)) = (pred(r), r.measured) {
                m[usize::from(p)][usize::from(q)] += 1;
            }
        }
        m
    }

    /// Writes `summary.md` and `figures/*.svg` into `dir`.
    pub fn write(&self, dir: &Path, missing: &[u64]) -> Result<(), SweepError> {
        let figs = dir.join("figures");
        std::fs::create_dir_all(&figs).map_err(|source| SweepError::Io {
            path: figs.clone(),
            source,
        })?;
        let mut md = String::new();
        let _ = writeln!(md, "# Sweep `{}`\n", self.name);
        let _ = writeln!(md, "{} rows.\n", self.rows.len());
        if !missing.is_empty() {
            let shown: Vec<String> = missing.iter().take(20).map(u64::to_string).collect();
            let _ = writeln!(
                md,
                "**{} points missing** (not run or not merged): {}{}\n",
                missing.len(),
                shown.join(", "),
                if missing.len() > 20 { ", …" } else { "" }
            );
        }
        let _ = writeln!(md, "| status | rows |\n|---|---|");
        for (s, n) in self.statuses() {
            let _ = writeln!(md, "| {} | {n} |", s.as_str());
        }
        let thesis = self.confusion(|r| r.predicted);
        let model = self.confusion(|r| r.model);
        for (what, m) in [
            ("Nguyen's K̃ ≻ 0", &thesis),
            ("the full model's K̃ ≻ 0", &model),
        ] {
            let _ = writeln!(
                md,
                "\nPredicted stable ({what}) vs measured stable:\n\n\
                 | predicted \\ measured | unstable | stable |\n|---|---|---|\n\
                 | unstable | {} | {} |\n| stable | {} | {} |",
                m[0][0], m[0][1], m[1][0], m[1][1]
            );
        }
        for (i, c) in self.columns.iter().enumerate() {
            let groups = self.groups(i);
            let _ = writeln!(
                md,
                "\n`{}`:\n\n| value | rows | pass | held | measured stable | predicted stable |\n|---|---|---|---|---|---|",
                c.path
            );
            for g in &groups {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {} |",
                    g.label, g.n, g.pass, g.held, g.measured, g.predicted
                );
            }
            self.outcome_plot(&figs.join(format!("outcome_{i}.svg")), c, &groups)
                .map_err(|e| plot_err(&figs, e))?;
        }
        self.scatter_plot(&figs.join("predicted_vs_measured.svg"))
            .map_err(|e| plot_err(&figs, e))?;
        confusion_plot(&figs.join("confusion.svg"), &thesis).map_err(|e| plot_err(&figs, e))?;
        let numeric: Vec<usize> = (0..self.columns.len())
            .filter(|&i| self.columns[i].numeric)
            .collect();
        if numeric.len() >= 2 {
            self.map_plot(&figs.join("map.svg"), numeric[0], numeric[1])
                .map_err(|e| plot_err(&figs, e))?;
        }
        let col = |name: &str| {
            self.columns
                .iter()
                .position(|c| c.numeric && c.path == name)
        };
        if let Some(rate) = col("control.servo_rate_hz")
            && self.rows.iter().any(|r| r.servo[0].is_some())
        {
            self.servo_plot(
                &figs.join("servo_limit.svg"),
                rate,
                col("control.stiffness_scale"),
            )
            .map_err(|e| plot_err(&figs, e))?;
        }
        let path = dir.join("summary.md");
        std::fs::write(&path, md).map_err(|source| SweepError::Io { path, source })
    }

    /// The rows grouped by axis `i`'s value (numbers binned past [`MAX_DISCRETE`] values).
    fn groups(&self, i: usize) -> Vec<Group> {
        let mut groups: Vec<Group> = Vec::new();
        let numeric = self.columns[i].numeric;
        let xs: Vec<f64> = if numeric {
            let mut v: Vec<f64> = self.rows.iter().filter_map(|r| r.numbers[i]).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        } else {
            Vec::new()
        };
        let binned = numeric && xs.len() > MAX_DISCRETE;
        let (lo, hi) = (
            xs.first().copied().unwrap_or(0.0),
            xs.last().copied().unwrap_or(0.0),
        );
        let bins = MAX_DISCRETE / 2;
        let key = |r: &Kept| -> (f64, String) {
            match r.numbers[i].filter(|_| numeric) {
                Some(x) if binned => {
                    let w = (hi - lo) / bins as f64;
                    let b = (((x - lo) / w) as usize).min(bins - 1);
                    let (a, z) = (lo + w * b as f64, lo + w * (b + 1) as f64);
                    ((a + z) / 2.0, format!("{a:.4} – {z:.4}"))
                }
                Some(x) => (x, format!("{x}")),
                None => {
                    let k = r.labels[i];
                    (f64::from(k), self.labels[i][k as usize].clone())
                }
            }
        };
        for r in &self.rows {
            let (x, label) = key(r);
            let g = match groups.iter_mut().position(|g| g.label == label) {
                Some(k) => &mut groups[k],
                None => {
                    groups.push(Group {
                        x,
                        label,
                        ..Group::default()
                    });
                    groups.last_mut().expect("pushed")
                }
            };
            g.n += 1;
            g.pass += u64::from(r.status == Status::Pass);
            g.held += u64::from(r.held == Some(true));
            g.measured += u64::from(r.measured == Some(true));
            g.predicted += u64::from(r.predicted == Some(true));
        }
        groups.sort_by(|a, b| a.x.total_cmp(&b.x));
        groups
    }

    fn outcome_plot(&self, path: &Path, c: &Column, groups: &[Group]) -> Result<(), String> {
        let root = SVGBackend::new(path, (720, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (x0, x1) = span(groups.iter().map(|g| g.x));
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}: outcomes vs {}", self.name, c.path),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, 0.0..1.05)
            .map_err(|e| e.to_string())?;
        let labels: Vec<(f64, String)> = groups.iter().map(|g| (g.x, g.label.clone())).collect();
        let numeric = c.numeric;
        chart
            .configure_mesh()
            .x_desc(c.path.as_str())
            .y_desc("fraction of rows")
            .x_label_formatter(&|x: &f64| {
                if numeric {
                    format!("{x:.3}")
                } else {
                    labels
                        .iter()
                        .find(|(v, _)| (v - x).abs() < 1e-9)
                        .map_or(String::new(), |(_, l)| l.clone())
                }
            })
            .draw()
            .map_err(|e| e.to_string())?;
        let series: [Series<Group, u64>; 4] = [
            ("pass", RGBColor(40, 110, 220), |g| g.pass),
            ("held", RGBColor(120, 120, 120), |g| g.held),
            ("measured stable", RGBColor(30, 160, 70), |g| g.measured),
            ("predicted stable", RGBColor(220, 120, 30), |g| g.predicted),
        ];
        // Widest first, so that coinciding lines stay visible.
        for (k, (name, color, f)) in series.into_iter().enumerate() {
            let pts: Vec<(f64, f64)> = groups
                .iter()
                .map(|g| (g.x, f(g) as f64 / g.n.max(1) as f64))
                .collect();
            chart
                .draw_series(LineSeries::new(
                    pts.clone(),
                    color.stroke_width(7 - 2 * k as u32),
                ))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| e.to_string())?;
        }
        finish(&mut chart, &root, SeriesLabelPosition::MiddleRight)
    }

    fn scatter_plot(&self, path: &Path) -> Result<(), String> {
        let root = SVGBackend::new(path, (560, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let pairs = |k: usize| -> Vec<(f64, f64)> {
            self.rows
                .iter()
                .filter_map(|r| Some((r.lambda[k]?, r.lambda[2]?)))
                .collect()
        };
        let (thesis, model) = (pairs(0), pairs(1));
        let (lo, hi) = span(thesis.iter().chain(&model).flat_map(|&(a, b)| [a, b]));
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}: smallest eigenvalue of K̃, N/m", self.name),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(lo..hi, lo..hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("predicted")
            .y_desc("measured")
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new([(lo, lo), (hi, hi)], BLACK.mix(0.4)))
            .map_err(|e| e.to_string())?;
        for (name, pts, color) in [
            ("Nguyen's model", &thesis, RGBColor(220, 120, 30)),
            ("full model", &model, RGBColor(40, 110, 220)),
        ] {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| Circle::new((x + 8, y), 3, color.filled()));
        }
        finish(&mut chart, &root, SeriesLabelPosition::UpperLeft)
    }

    /// The servo-limit protocol's boundary (thesis §3.4.2) against the servo rate: per
    /// stiffness scale, the predicted limit (line) and the measured one (dots), both as
    /// stiffness scale × factor.
    fn servo_plot(&self, path: &Path, rate: usize, scale: Option<usize>) -> Result<(), String> {
        let root = SVGBackend::new(path, (680, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let pts: Vec<(f64, f64, Option<f64>, Option<f64>)> = self
            .rows
            .iter()
            .filter_map(|r| {
                let s = scale.and_then(|k| r.numbers[k]).unwrap_or(1.0);
                Some((
                    r.numbers[rate]?,
                    s,
                    r.servo[0].map(|p| p * s),
                    r.servo[1].map(|m| m * s),
                ))
            })
            .collect();
        let ys = pts.iter().flat_map(|p| [p.2, p.3]).flatten();
        let (y0, y1) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
        let (x0, x1) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
        if !(y0.is_finite() && x0.is_finite() && y0 > 0.0 && x0 > 0.0) {
            return Ok(());
        }
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "{}: where the sampled stiffness loop loses stability",
                    self.name
                ),
                ("sans-serif", 17),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(
                (x0 / 1.2..x1 * 1.2).log_scale(),
                (y0 / 1.3..y1 * 1.3).log_scale(),
            )
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("servo rate, Hz")
            .y_desc("stiffness scale at the limit")
            .draw()
            .map_err(|e| e.to_string())?;
        let mut scales: Vec<f64> = pts.iter().map(|p| p.1).collect();
        scales.sort_by(f64::total_cmp);
        scales.dedup();
        let palette = [
            RGBColor(40, 110, 220),
            RGBColor(220, 120, 30),
            RGBColor(30, 160, 70),
            RGBColor(160, 60, 170),
            RGBColor(120, 120, 120),
        ];
        for (k, s) in scales.iter().enumerate() {
            let color = palette[k % palette.len()];
            let mut line: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.1 == *s)
                .filter_map(|p| Some((p.0, p.2?)))
                .collect();
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(line, color.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(format!("scale {s}: predicted"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
            chart
                .draw_series(
                    pts.iter()
                        .filter(|p| p.1 == *s)
                        .filter_map(|p| Some((p.0, p.3?)))
                        .map(|p| Circle::new(p, 5, color.filled())),
                )
                .map_err(|e| e.to_string())?
                .label(format!("scale {s}: measured"))
                .legend(move |(x, y)| Circle::new((x + 8, y), 5, color.filled()));
        }
        finish(&mut chart, &root, SeriesLabelPosition::UpperLeft)
    }

    fn map_plot(&self, path: &Path, a: usize, b: usize) -> Result<(), String> {
        let root = SVGBackend::new(path, (640, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (x0, x1) = span(self.rows.iter().filter_map(|r| r.numbers[a]));
        let (y0, y1) = span(self.rows.iter().filter_map(|r| r.numbers[b]));
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}: measured stability", self.name),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(self.columns[a].path.as_str())
            .y_desc(self.columns[b].path.as_str())
            .draw()
            .map_err(|e| e.to_string())?;
        let classes: [Series<Kept, bool>; 3] = [
            ("stable", RGBColor(30, 160, 70), |r| {
                r.measured == Some(true)
            }),
            ("unstable or lost", RGBColor(210, 40, 40), |r| {
                r.measured == Some(false)
            }),
            ("not measured", RGBColor(150, 150, 150), |r| {
                r.measured.is_none()
            }),
        ];
        for (name, color, pick) in classes {
            let pts: Vec<(f64, f64)> = self
                .rows
                .iter()
                .filter(|r| pick(r))
                .filter_map(|r| Some((r.numbers[a]?, r.numbers[b]?)))
                .collect();
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 5, color.filled())))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| Circle::new((x + 8, y), 5, color.filled()));
        }
        finish(&mut chart, &root, SeriesLabelPosition::MiddleRight)
    }
}

/// Rows sharing an axis value (or bin).
#[derive(Debug, Clone, Default)]
struct Group {
    x: f64,
    label: String,
    n: u64,
    pass: u64,
    held: u64,
    measured: u64,
    predicted: u64,
}

/// Draws a chart's legend at `position` and writes the file.
fn finish<'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, CT>,
    root: &DrawingArea<SVGBackend<'a>, plotters::coord::Shift>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// A plotting range covering `xs` with a margin (a unit range around a single value).
fn span(xs: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = xs
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

fn confusion_plot(path: &Path, m: &Confusion) -> Result<(), String> {
    let root = SVGBackend::new(path, (420, 380)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let total = m.iter().flatten().sum::<u64>().max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "predicted (Nguyen's K̃ ≻ 0) vs measured stable",
            ("sans-serif", 15),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..2.0, 0.0..2.0)
        .map_err(|e| e.to_string())?;
    let names = |v: &f64| match *v {
        x if (x - 0.5).abs() < 1e-9 => "unstable".to_string(),
        x if (x - 1.5).abs() < 1e-9 => "stable".to_string(),
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(5)
        .y_labels(5)
        .x_label_formatter(&names)
        .y_label_formatter(&names)
        .x_desc("measured")
        .y_desc("predicted")
        .draw()
        .map_err(|e| e.to_string())?;
    for (p, row) in m.iter().enumerate() {
        for (q, &n) in row.iter().enumerate() {
            let (x, y) = (q as f64, p as f64);
            let shade = 1.0 - 0.7 * n as f64 / total;
            let v = (255.0 * shade) as u8;
            let fill = if p == q {
                RGBColor(v, 255, v)
            } else {
                RGBColor(255, v, v)
            };
            chart
                .draw_series([Rectangle::new([(x, y), (x + 1.0, y + 1.0)], fill.filled())])
                .map_err(|e| e.to_string())?;
            chart
                .draw_series([Text::new(
                    n.to_string(),
                    (x + 0.45, y + 0.55),
                    ("sans-serif", 22).into_font(),
                )])
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

fn plot_err(dir: &Path, e: String) -> SweepError {
    SweepError::Io {
        path: dir.into(),
        source: std::io::Error::other(format!("plotting: {e}")),
    }
}
