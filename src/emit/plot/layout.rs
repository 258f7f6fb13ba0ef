//! The figure's layout: the legend entries and swatches, the panels' grid and sizes, the axes
//! and their ticks.

use super::*;

pub(super) enum Swatch {
    Cell(RGBColor),
    Line(RGBColor),
    /// A hatched, outlined square: an avoid box.
    Hatched(RGBColor),
    /// The trajectory's start marker.
    Start,
    /// An outlined, unfilled square: a spec's box.
    Outline(RGBColor),
    /// A square outlined with dashes: the goal's outline.
    Dashed(RGBColor),
}

/// The goal's outline (dashed).
pub(super) const GOAL: RGBColor = RGBColor(0, 150, 60);

/// Per lattice point (flat index): whether some symbolic state there has 0 steps.
pub(super) fn goal_points(ctl: &Controller) -> Option<Vec<bool>> {
    let steps = ctl.steps.as_ref()?;
    let points = ctl.points();
    let mut goal = vec![false; points];
    for (s, &k) in steps.iter().enumerate() {
        if k == 0 {
            goal[s % points] = true;
        }
    }
    goal.iter().any(|&g| g).then_some(goal)
}

/// The legend of the goal's outline.
pub(super) fn goal_label(ctl: &Controller) -> &'static str {
    match ctl.problem {
        Problem::ReachStay => "target's invariant part (0 steps)",
        Problem::Recurrence => "target, visits that can repeat (0 steps)",
        _ => "target (0 steps)",
    }
}

pub(super) struct Entry {
    pub(super) swatch: Swatch,
    pub(super) label: String,
    /// Offset in the panel's legend area.
    pub(super) at: (i32, i32),
}

pub(super) struct Figure {
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) columns: usize,
    pub(super) rows: usize,
    pub(super) legend_h: u32,
    pub(super) chart_h: u32,
    /// Per panel, the legend entries with their positions.
    pub(super) legends: Vec<Vec<Entry>>,
    pub(super) title: String,
}

impl Figure {
    pub(super) fn new(
        ctl: &Controller,
        panels: &[Panel],
        trajectory: Option<&[Sample]>,
        overlay: &Overlay,
    ) -> Result<Figure, String> {
        let font = (FONT, LEGEND_FONT).into_font();
        let mut traj_modes: Vec<usize> = trajectory
            .map(|t| t.iter().map(|s| s.mode).collect())
            .unwrap_or_default();
        traj_modes.sort_unstable();
        traj_modes.dedup();
        let mut legends = Vec::new();
        let mut max_rows = 1u32;
        for panel in panels {
            let mut items: Vec<(Swatch, String)> = panel
                .classes
                .iter()
                .map(|c| (Swatch::Cell(c.color), c.label.clone()))
                .collect();
            if goal_points(ctl).is_some() {
                items.push((Swatch::Dashed(GOAL), goal_label(ctl).to_string()));
            }
            for kind in [BoxKind::Safe, BoxKind::Avoid, BoxKind::Target] {
                if overlay.boxes.iter().any(|(k, ..)| *k == kind) {
                    let swatch = if kind == BoxKind::Avoid {
                        Swatch::Hatched(kind.color())
                    } else {
                        Swatch::Outline(kind.color())
                    };
                    items.push((swatch, kind.label(ctl.problem)));
                }
            }
            if trajectory.is_some_and(|t| !t.is_empty()) {
                items.push((Swatch::Start, "start".to_string()));
                for &p in &traj_modes {
                    items.push((
                        Swatch::Line(mode_color(p)),
                        format!("trajectory, mode {}", ctl.mode_names[p]),
                    ));
                }
            }
            let mut entries = Vec::new();
            let (mut x, mut row) = (LEGEND_MARGIN, 0u32);
            let right = PANEL_W - LEGEND_MARGIN;
            for (swatch, label) in items {
                let (tw, _) = font.box_size(&label).map_err(|e| e.to_string())?;
                let w = SWATCH + 8 + tw;
                if x > LEGEND_MARGIN && x + w > right {
                    x = LEGEND_MARGIN;
                    row += 1;
                }
                entries.push(Entry {
                    swatch,
                    label,
                    at: (x as i32, (LEGEND_PAD + row * LEGEND_ROW) as i32),
                });
                x += w + 22;
            }
            max_rows = max_rows.max(row + 1);
            legends.push(entries);
        }
        let columns = panels.len().clamp(1, MAX_COLUMNS);
        let rows = panels.len().div_ceil(columns);
        let legend_h = 2 * LEGEND_PAD + max_rows * LEGEND_ROW;
        // Equal scales on both axes when the domain is not too elongated.
        let (nx, ny) = (ctl.shape[0] as f64, ctl.shape[1] as f64);
        let plot_h = (PLOT_W as f64 * ny / nx)
            .round()
            .clamp(PLOT_H_MIN as f64, PLOT_H_MAX as f64);
        let chart_h = plot_h as u32 + CHART_EXTRA;
        let title = title(ctl, overlay);

        Ok(Figure {
            width: PANEL_W * columns as u32,
            height: TITLE_H + rows as u32 * (chart_h + legend_h),
            columns,
            rows,
            legend_h,
            chart_h,
            legends,
            title,
        })
    }
}

/// About `want` round tick positions in [lo, hi] and the decimals to print them with.
pub(super) fn ticks(lo: f64, hi: f64, want: usize) -> (Vec<f64>, usize) {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || span.is_infinite() {
        return (vec![lo], 3);
    }
    let raw = span / want as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let (step, extra) = [(1.0, 0), (2.0, 0), (2.5, 1), (5.0, 0), (10.0, 0)]
        .into_iter()
        .map(|(f, e)| (f * mag, e))
        .find(|(s, _)| *s >= raw * 0.8)
        .unwrap_or((10.0 * mag, 0));
    let decimals = ((-step.log10()).ceil().max(0.0) as usize + extra).min(12);
    let (first, last) = ((lo / step).ceil(), (hi / step).floor());
    // A span near the float limits (a subnormal spacing of a CRC-valid but absurd file, issue
    // 27) can give a step of 0 or ∞, or more ticks than fit: then the ends alone.
    if !(step > 0.0 && step.is_finite() && first.is_finite() && last.is_finite())
        || last - first > 10.0 * want as f64
    {
        return (vec![lo, hi], 3);
    }
    let v = (first as i64..=last as i64)
        .map(|k| k as f64 * step)
        .collect();
    (v, decimals)
}

/// A linear f64 axis with the given tick positions (plotters chooses its own otherwise).
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) ticks: Vec<f64>,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        (limit.0 as f64 + t * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, _hint: H) -> Vec<f64> {
        self.ticks.clone()
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

pub(super) fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    // No "-0".
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}
