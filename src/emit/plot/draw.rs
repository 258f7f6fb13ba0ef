//! Rendering with plotters: the rasterized cells (one bitmap for PNG, merged rectangles for SVG),
//! outlines, boxes, the trajectory and the legend.

use super::*;
use plotters::element::DashedPathElement;

/// A trajectory's segment in pixels, clipped, with the mode applied along it.
type Segment = ((i32, i32), (i32, i32), usize);

/// Runs with at most this many points get a dot at each (a longer one is a line).
const MAX_DOTTED: usize = 400;

pub(super) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

pub(super) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    ctl: &Controller,
    panels: &[Panel],
    fig: &Figure,
    trajectory: Option<&[Sample]>,
    overlay: &Overlay,
    format: Format,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    // The title's font shrinks until it fits the width (a long system name).
    let mut size = 26.0;
    while size > 12.0 {
        let (tw, _) = (FONT, size)
            .into_font()
            .box_size(&fig.title)
            .map_err(|e| e.to_string())?;
        if tw + 24 <= fig.width {
            break;
        }
        size -= 1.0;
    }
    root.draw_text(
        &fig.title,
        &(FONT, size)
            .into_font()
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            )),
        (fig.width as i32 / 2, TITLE_H as i32 / 2 + 4),
    )
    .map_err(err)?;

    let (nx, ny) = (ctl.shape[0] as usize, ctl.shape[1] as usize);
    // Each state's square: a lattice point's cell of side h about it, or the cell itself.
    let (xr, yr) = (axis_range(ctl, 0), axis_range(ctl, 1));
    let (xt, xd) = ticks(xr.0, xr.1, 8);
    let (yt, yd) = ticks(yr.0, yr.1, 8);
    let block_h = fig.chart_h + fig.legend_h;
    let goal = goal_points(ctl);

    for (k, panel) in panels.iter().enumerate() {
        let (col, row) = (k % fig.columns, k / fig.columns);
        debug_assert!(row < fig.rows);
        let ox = (col as u32 * PANEL_W) as i32;
        let oy = (TITLE_H + row as u32 * block_h) as i32;
        let area = root.clone().shrink((ox, oy), (PANEL_W, fig.chart_h));
        let mut chart = ChartBuilder::on(&area)
            .caption(&panel.caption, (FONT, 21.0))
            .margin_top(8)
            .margin_left(12)
            .margin_right(28)
            .margin_bottom(8)
            .x_label_area_size(56)
            .y_label_area_size(76)
            .build_cartesian_2d(
                Axis {
                    lo: xr.0,
                    hi: xr.1,
                    ticks: xt.clone(),
                },
                Axis {
                    lo: yr.0,
                    hi: yr.1,
                    ticks: yt.clone(),
                },
            )
            .map_err(err)?;
        let fx = |v: &f64| tick_label(*v, xd);
        let fy = |v: &f64| tick_label(*v, yd);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(xt.len() + 1)
            .y_labels(yt.len() + 1)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc(
                overlay
                    .axis_titles
                    .as_ref()
                    .map_or(ctl.state_names[0].as_str(), |t| t[0].as_str()),
            )
            .y_desc(
                overlay
                    .axis_titles
                    .as_ref()
                    .map_or(ctl.state_names[1].as_str(), |t| t[1].as_str()),
            )
            .label_style((FONT, 16.0))
            .axis_desc_style((FONT, 19.0))
            .draw()
            .map_err(err)?;

        let (px, py) = chart.plotting_area().get_pixel_range();
        let (x0, y0) = (px.start, py.start);
        let (w, hh) = (
            (px.end - px.start).max(1) as usize,
            (py.end - py.start).max(1) as usize,
        );
        let raster = rasterize(panel, nx, ny, w, hh);
        match format {
            Format::Png => {
                let mut buf = vec![0u8; w * hh * 3];
                for (pix, &c) in buf.chunks_exact_mut(3).zip(&raster) {
                    let col = panel.classes[c as usize].color;
                    pix.copy_from_slice(&[col.0, col.1, col.2]);
                }
                let img = BitMapElement::with_owned_buffer((x0, y0), (w as u32, hh as u32), buf)
                    .ok_or("bitmap buffer size")?;
                root.draw(&img).map_err(err)?;
            }
            Format::Svg => {
                for (c, (xa, xb), (ya, yb)) in merge_rects(&raster, w, hh) {
                    let color = panel.classes[c as usize].color;
                    if color == WHITE {
                        continue;
                    }
                    root.draw(&Rectangle::new(
                        [
                            (x0 + xa as i32, y0 + ya as i32),
                            (x0 + xb as i32, y0 + yb as i32),
                        ],
                        color.filled(),
                    ))
                    .map_err(err)?;
                }
            }
        }
        // Cell outlines when the cells are large enough to see.
        let (cw, ch) = (w as f64 / nx as f64, hh as f64 / ny as f64);
        if cw >= OUTLINE_MIN_PX && ch >= OUTLINE_MIN_PX {
            let style = CELL_OUTLINE.stroke_width(1);
            for i in 1..nx {
                let x = x0 + (i as f64 * cw).round() as i32;
                root.draw(&PathElement::new(
                    vec![(x, y0), (x, y0 + hh as i32 - 1)],
                    style,
                ))
                .map_err(err)?;
            }
            for j in 1..ny {
                let y = y0 + (j as f64 * ch).round() as i32;
                root.draw(&PathElement::new(
                    vec![(x0, y), (x0 + w as i32 - 1, y)],
                    style,
                ))
                .map_err(err)?;
            }
        }
        // The goal's outline: the cell sides between a goal cell and a cell that is not (or the
        // edge), merged into runs.
        if let Some(goal) = &goal {
            let at = |ix: usize, iy: usize| ix < nx && iy < ny && goal[iy * nx + ix];
            let px = |ix: usize| x0 + (ix as f64 * cw).round() as i32;
            // Row iy (0 lowest) is drawn from the top: its upper side at pixel (ny − iy − 1)·ch.
            let py = |iy: usize| y0 + ((ny - iy) as f64 * ch).round() as i32;
            let style = GOAL.stroke_width(2);
            let mut segments: Vec<[(i32, i32); 2]> = Vec::new();
            // Vertical sides: between columns ix − 1 and ix, runs over iy.
            for ix in 0..=nx {
                let mut start = None;
                for iy in 0..=ny {
                    let edge = iy < ny && (ix > 0 && at(ix - 1, iy)) != at(ix, iy);
                    match (edge, start) {
                        (true, None) => start = Some(iy),
                        (false, Some(a)) => {
                            segments.push([(px(ix), py(a)), (px(ix), py(iy))]);
                            start = None;
                        }
                        _ => {}
                    }
                }
            }
            // Horizontal sides: between rows iy − 1 and iy, runs over ix.
            for iy in 0..=ny {
                let mut start = None;
                for ix in 0..=nx {
                    let edge = ix < nx && (iy > 0 && at(ix, iy - 1)) != at(ix, iy);
                    match (edge, start) {
                        (true, None) => start = Some(ix),
                        (false, Some(a)) => {
                            segments.push([(px(a), py(iy)), (px(ix), py(iy))]);
                            start = None;
                        }
                        _ => {}
                    }
                }
            }
            // Dashed, so that it is not read as the spec's reach box (a solid outline in a
            // green of its own).
            for [a, b] in segments {
                root.draw(&DashedPathElement::new(vec![a, b], 6, 4, style))
                    .map_err(err)?;
            }
        }
        // The spec's boxes: outlines (clipped to the plotting area), avoid boxes hatched.
        let to_px = |x: f64, y: f64| -> (f64, f64) {
            (
                x0 as f64 + (x - xr.0) / (xr.1 - xr.0) * w as f64,
                y0 as f64 + (yr.1 - y) / (yr.1 - yr.0) * hh as f64,
            )
        };
        let area_rect = (
            x0 as f64,
            y0 as f64,
            (x0 + w as i32) as f64,
            (y0 + hh as i32) as f64,
        );
        let line = |a: (f64, f64), b: (f64, f64), style: ShapeStyle| -> Result<(), String> {
            if let Some((a, b)) = clip(a, b, area_rect) {
                root.draw(&PathElement::new(
                    vec![
                        (a.0.round() as i32, a.1.round() as i32),
                        (b.0.round() as i32, b.1.round() as i32),
                    ],
                    style,
                ))
                .map_err(err)?;
            }
            Ok(())
        };
        for &(kind, lo, hi) in &overlay.boxes {
            let (p0, p1) = (to_px(lo[0], hi[1]), to_px(hi[0], lo[1]));
            if ![p0.0, p0.1, p1.0, p1.1].iter().all(|v| v.is_finite()) {
                continue;
            }
            let style = kind.color().stroke_width(2);
            if kind == BoxKind::Avoid {
                // Diagonal hatching every 10 pixels, clipped to the box.
                let hatch = kind.color().stroke_width(1);
                let (bw, bh) = (p1.0 - p0.0, p1.1 - p0.1);
                let mut t = 0.0;
                while t < bw + bh {
                    let a = (p0.0 + t.min(bw), p0.1 + (t - bw).max(0.0));
                    let b = (p0.0 + (t - bh).max(0.0), p0.1 + t.min(bh));
                    line(a, b, hatch)?;
                    t += 10.0;
                }
            }
            let corners = [p0, (p1.0, p0.1), p1, (p0.0, p1.1), p0];
            for pair in corners.windows(2) {
                line(pair[0], pair[1], style)?;
            }
        }
        // Frame.
        root.draw(&Rectangle::new(
            [(x0, y0), (x0 + w as i32 - 1, y0 + hh as i32 - 1)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;

        if let Some(t) = trajectory {
            let to_px = |x: &[f64]| -> (f64, f64) {
                (
                    x0 as f64 + (x[0] - xr.0) / (xr.1 - xr.0) * w as f64,
                    y0 as f64 + (yr.1 - x[1]) / (yr.1 - yr.0) * hh as f64,
                )
            };
            let rect = (
                x0 as f64,
                y0 as f64,
                (x0 + w as i32) as f64,
                (y0 + hh as i32) as f64,
            );
            // Thin segments in the mode's color over a white halo (legible on every class's
            // color: red on salmon, green on lime), a little transparent so that a run that
            // circles many times leaves the map visible under its bundle; small dots at the
            // points of a short run; an arrowhead at every tenth of the run (the direction); a
            // ring at the start.
            let px: Vec<Option<(f64, f64)>> = t
                .iter()
                .map(|s| {
                    let p = to_px(&s.x);
                    (p.0.is_finite() && p.1.is_finite()).then_some(p)
                })
                .collect();
            let segments: Vec<Segment> = (0..t.len().saturating_sub(1))
                .filter_map(|i| {
                    let (a, b) = (px[i]?, px[i + 1]?);
                    let (a, b) = clip(a, b, rect)?;
                    Some((
                        (a.0.round() as i32, a.1.round() as i32),
                        (b.0.round() as i32, b.1.round() as i32),
                        t[i].mode,
                    ))
                })
                .collect();
            for &(a, b, _) in &segments {
                root.draw(&PathElement::new(
                    vec![a, b],
                    WHITE.mix(0.4).stroke_width(3),
                ))
                .map_err(err)?;
            }
            for &(a, b, mode) in &segments {
                root.draw(&PathElement::new(
                    vec![a, b],
                    mode_color(mode).mix(0.85).stroke_width(1),
                ))
                .map_err(err)?;
            }
            let inside =
                |(x, y): (f64, f64)| x >= rect.0 && x < rect.2 && y >= rect.1 && y < rect.3;
            if t.len() <= MAX_DOTTED {
                for (s, p) in t.iter().zip(&px) {
                    let Some(p) = *p else { continue };
                    if inside(p) {
                        root.draw(&Circle::new(
                            (p.0.round() as i32, p.1.round() as i32),
                            1,
                            mode_color(s.mode).filled(),
                        ))
                        .map_err(err)?;
                    }
                }
            }
            // Arrowheads: at each tenth of the run, pointing to the first later point at least
            // 6 px away (on a dense run consecutive points are a pixel apart, and a direction
            // from them is noise).
            for k in 1..10 {
                let i = k * t.len() / 10;
                let Some(Some(a)) = px.get(i).copied() else {
                    continue;
                };
                let far = px[i..]
                    .iter()
                    .flatten()
                    .find(|b| ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt() >= 6.0);
                let Some(&b) = far else { continue };
                if !inside(a) {
                    continue;
                }
                let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                let (ux, uy) = ((b.0 - a.0) / len, (b.1 - a.1) / len);
                let tip = (a.0 + 5.0 * ux, a.1 + 5.0 * uy);
                let back = (tip.0 - 11.0 * ux, tip.1 - 11.0 * uy);
                let head = vec![
                    (tip.0.round() as i32, tip.1.round() as i32),
                    (
                        (back.0 - 5.0 * uy).round() as i32,
                        (back.1 + 5.0 * ux).round() as i32,
                    ),
                    (
                        (back.0 + 5.0 * uy).round() as i32,
                        (back.1 - 5.0 * ux).round() as i32,
                    ),
                ];
                root.draw(&Polygon::new(head.clone(), mode_color(t[i].mode).filled()))
                    .map_err(err)?;
                let mut outline = head.clone();
                outline.push(head[0]);
                root.draw(&PathElement::new(outline, WHITE.stroke_width(1)))
                    .map_err(err)?;
            }
            if let Some(first) = t.first() {
                let p = to_px(&first.x);
                if inside(p) {
                    let at = (p.0.round() as i32, p.1.round() as i32);
                    root.draw(&Circle::new(at, 6, WHITE.filled()))
                        .map_err(err)?;
                    root.draw(&Circle::new(at, 6, BLACK.stroke_width(2)))
                        .map_err(err)?;
                }
            }
        }

        // Legend.
        let ly = oy + fig.chart_h as i32;
        let text = (FONT, LEGEND_FONT).into_font().color(&BLACK);
        for e in &fig.legends[k] {
            let (ex, ey) = (ox + e.at.0, ly + e.at.1);
            let s = SWATCH as i32;
            match e.swatch {
                Swatch::Cell(c) => {
                    root.draw(&Rectangle::new([(ex, ey), (ex + s, ey + s)], c.filled()))
                        .map_err(err)?;
                    root.draw(&Rectangle::new(
                        [(ex, ey), (ex + s, ey + s)],
                        BLACK.stroke_width(1),
                    ))
                    .map_err(err)?;
                }
                Swatch::Outline(c) => {
                    root.draw(&Rectangle::new(
                        [(ex, ey), (ex + s, ey + s)],
                        c.stroke_width(2),
                    ))
                    .map_err(err)?;
                }
                Swatch::Dashed(c) => {
                    let corners = [
                        (ex, ey),
                        (ex + s, ey),
                        (ex + s, ey + s),
                        (ex, ey + s),
                        (ex, ey),
                    ];
                    for side in corners.windows(2) {
                        root.draw(&DashedPathElement::new(
                            vec![side[0], side[1]],
                            4,
                            3,
                            c.stroke_width(2),
                        ))
                        .map_err(err)?;
                    }
                }
                Swatch::Line(c) => {
                    root.draw(&PathElement::new(
                        vec![(ex, ey + s / 2), (ex + s, ey + s / 2)],
                        c.stroke_width(1),
                    ))
                    .map_err(err)?;
                    root.draw(&Circle::new((ex + s / 2, ey + s / 2), 1, c.filled()))
                        .map_err(err)?;
                }
                Swatch::Hatched(c) => {
                    for d in (4..2 * s).step_by(6) {
                        let (a, b) = (
                            (ex + d.min(s), ey + (d - s).max(0)),
                            (ex + (d - s).max(0), ey + d.min(s)),
                        );
                        root.draw(&PathElement::new(vec![a, b], c.stroke_width(1)))
                            .map_err(err)?;
                    }
                    root.draw(&Rectangle::new(
                        [(ex, ey), (ex + s, ey + s)],
                        c.stroke_width(2),
                    ))
                    .map_err(err)?;
                }
                Swatch::Start => {
                    let at = (ex + s / 2, ey + s / 2);
                    root.draw(&Circle::new(at, 6, WHITE.filled()))
                        .map_err(err)?;
                    root.draw(&Circle::new(at, 6, BLACK.stroke_width(2)))
                        .map_err(err)?;
                }
            }
            root.draw_text(&e.label, &text, (ex + s + 8, ey))
                .map_err(err)?;
        }
    }
    Ok(())
}

/// The class of the lattice cell under every pixel center of a `w` × `h` plotting area (row 0
/// at the top, i.e. the largest second coordinate).
pub(super) fn rasterize(panel: &Panel, nx: usize, ny: usize, w: usize, h: usize) -> Vec<u16> {
    let col: Vec<usize> = (0..w)
        .map(|px| (((px as f64 + 0.5) * nx as f64 / w as f64) as usize).min(nx - 1))
        .collect();
    let mut out = Vec::with_capacity(w * h);
    for py in 0..h {
        let from_bottom = (((py as f64 + 0.5) * ny as f64 / h as f64) as usize).min(ny - 1);
        let iy = ny - 1 - from_bottom;
        let row = &panel.cells[iy * nx..(iy + 1) * nx];
        out.extend(col.iter().map(|&ix| row[ix]));
    }
    out
}

/// A class over pixel columns [x0, x1) and rows [y0, y1).
pub(super) type PixelRect = (u16, (usize, usize), (usize, usize));

/// The raster as rectangles (class, [x0, x1), [y0, y1)): runs of equal pixels along each row,
/// and a run continued while the next row has the same run.
pub(super) fn merge_rects(raster: &[u16], w: usize, h: usize) -> Vec<PixelRect> {
    type Run = (usize, usize, u16);
    let runs = |y: usize| -> Vec<Run> {
        let row = &raster[y * w..(y + 1) * w];
        let mut v = Vec::new();
        let mut start = 0;
        for x in 1..=w {
            if x == w || row[x] != row[start] {
                v.push((start, x, row[start]));
                start = x;
            }
        }
        v
    };
    let mut out = Vec::new();
    // Open rectangles: (run, top row).
    let mut open: Vec<(Run, usize)> = Vec::new();
    for y in 0..h {
        let cur = runs(y);
        let mut next: Vec<(Run, usize)> = Vec::with_capacity(cur.len());
        let mut i = 0;
        for r in cur {
            while i < open.len() && open[i].0.0 < r.0 {
                let ((a, b, c), top) = open[i];
                out.push((c, (a, b), (top, y)));
                i += 1;
            }
            if i < open.len() && open[i].0 == r {
                next.push((r, open[i].1));
                i += 1;
            } else {
                next.push((r, y));
            }
        }
        for &((a, b, c), top) in &open[i..] {
            out.push((c, (a, b), (top, y)));
        }
        open = next;
    }
    for ((a, b, c), top) in open {
        out.push((c, (a, b), (top, h)));
    }
    out
}

/// The part of segment a–b inside [x0, x1] × [y0, y1] (Liang–Barsky).
pub(super) fn clip(
    a: (f64, f64),
    b: (f64, f64),
    (x0, y0, x1, y1): (f64, f64, f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 || !t0.is_finite() || !t1.is_finite() {
        return None;
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}
