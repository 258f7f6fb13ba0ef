//! Pictures of 2-D controllers (the paper's Figs. 2–4): the lattice cells colored by what the
//! controller allows there, optionally with a closed-loop trajectory on top, as PNG or SVG.
//!
//! **Cells.** Every lattice point is drawn as a square centered on it with side the lattice
//! spacing h, so the axes (in state coordinates, labelled with the state names) span the domain
//! widened by h/2. A cell's color is its allowed-mode set. With two modes these are the paper's
//! grays: mode 1 only dark gray, mode 2 only light gray, both modes medium gray, not winning
//! ("uncontrollable") white; with one mode the allowed cells are medium gray; with three or more
//! modes every set that occurs in the picture gets its own color (the same in every panel of one
//! picture) and a legend entry.
//!
//! **Panels.** Without dwell time there is one panel. With dwell time N the symbolic states are
//! (q, p, i) and there is one panel per current mode p showing the allowed set of (q, p, N−1),
//! "current mode p, dwell time elapsed" (the paper's Fig. 3), and one *lazy* panel (the left of
//! the paper's Fig. 4). The lazy controller keeps the current mode whenever it is allowed and
//! otherwise switches to the allowed mode with the smallest index (`simulate::Policy::Lazy`);
//! from (q, p, N−1) it applies L(q, p) = p if (q, p, N−1) allows p, else the smallest allowed
//! mode, and nothing if (q, p, N−1) is not winning. Let W(q) be the current modes p from which
//! (q, p, N−1) is winning (the closed loop is never at q in another mode). The lazy panel colors
//! lattice point q
//! - *keep current mode* (medium gray) if W(q) is every mode and L(q, p) = p for all p: for every
//!   current mode, (q, p, N−1) is winning and allows p;
//! - *mode k* (the color of "mode k only": dark gray for mode 1, light gray for mode 2) otherwise,
//!   if L(q, p) = k for every p in W(q): the controller must use mode k whatever the current
//!   mode it can be in at q (which includes q winning only in mode k, and keeping it);
//! - *uncontrollable* (white) if W(q) is empty;
//! - otherwise *switch mode* (two modes: L(q, 1) = 2 and L(q, 2) = 1), in general *depends on
//!   current mode*, in a distinct color, listed only if it occurs.
//!
//! **Goal.** A controller with a target outlines, in green, the lattice cells where its steps are
//! 0 (with dwell time: in some current mode and counter): the target for reach-avoid, the
//! target's invariant part for reach-and-stay, the target states from which a visit can be
//! repeated for recurrence; the legend names which. (The target box itself is not in ctrl.bin:
//! it is drawn from the spec, below.)
//!
//! **Boxes.** Given the spec ([`Overlay`], from `swc synth` or `swc plot --spec`), its safe boxes
//! are outlined in black, its avoid boxes hatched and outlined in purple (so that they differ
//! from the white of "uncontrollable"), its target in dark green.
//!
//! **Trajectory.** Given samples of a closed loop (`simulate::Sample`), the plant's states x are
//! drawn on every panel as a thin, slightly transparent polyline over a faint white halo, with
//! a small dot per point on a run of at most 400, an arrowhead at every tenth of the run (its
//! direction, towards the first point at least 6 px on) and a ring at the start; the segment
//! from sample k to k + 1 and the dot of sample k have the color of the mode applied in that
//! period (`Sample::mode`; mode 1 red, mode 2 blue, as the paper's transition arrows). Parts
//! outside the axes are clipped. The goal's outline (states with 0 steps) is dashed, the spec's
//! reach box solid.
//!
//! **Slices.** A controller with more than two state variables is drawn as the 2-D [`slice`] on
//! two of them, the others fixed at lattice indices ([`view`]). The title names the system, the
//! objective, the semantics and the slice (its font shrinks until the title fits).
//!
//! **Rendering.** The cells are first rasterized at the output resolution: every pixel of the
//! plotting area is mapped to the lattice cell under its center, so the cost is one lookup per
//! pixel whatever the lattice size (the boost example has 1601 × 401 cells). A PNG gets that
//! raster as one bitmap; an SVG gets it as rectangles, runs of equal pixels along a row merged
//! and equal runs on consecutive rows merged again, white (the background) omitted. When cells
//! are at least 6 pixels wide and high their outlines are drawn too (the paper's Fig. 2). Text
//! uses the vendored DejaVu Sans, registered with plotters once per process.
//!
//! The file is written atomically (a temporary file in the same directory, then renamed), by the
//! path's extension: `.png` or `.svg`. Anything else, a controller whose state space is not
//! 2-dimensional, or a trajectory whose samples are not 2-dimensional is an `Err` with a message.

use std::collections::HashMap;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::closed_loop::controller::{Controller, Problem};
use crate::closed_loop::simulate::Sample;

static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
const FONT: &str = "sans-serif";

/// Registers DejaVu Sans as plotters' "sans-serif" (once per process).
fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the vendored font DejaVuSans.ttf could not be loaded".to_string())
    }
}

// Layout, in pixels.
const PANEL_W: u32 = 680;
/// Height of a panel's chart (caption, plotting area, x axis) is the plotting area's plus this.
const CHART_EXTRA: u32 = 98;
/// Width of the plotting area (the panel less margins and the y axis).
const PLOT_W: u32 = 564;
/// The plotting area's height follows the domain's aspect ratio within these bounds.
const PLOT_H_MIN: u32 = 360;
const PLOT_H_MAX: u32 = 620;
const TITLE_H: u32 = 48;
const MAX_COLUMNS: usize = 3;
const LEGEND_ROW: u32 = 28;
const LEGEND_PAD: u32 = 14;
const LEGEND_MARGIN: u32 = 24;
const SWATCH: u32 = 18;
const LEGEND_FONT: f64 = 17.0;
/// Cells at least this many pixels wide and high get outlines.
const OUTLINE_MIN_PX: f64 = 6.0;

// The paper's grays.
const DARK_GRAY: RGBColor = RGBColor(85, 85, 85);
const MEDIUM_GRAY: RGBColor = RGBColor(150, 150, 150);
const LIGHT_GRAY: RGBColor = RGBColor(212, 212, 212);
const CELL_OUTLINE: RGBColor = RGBColor(60, 60, 60);
/// "Switch mode" in the lazy panel of a two-mode controller.
const DEPENDS: RGBColor = RGBColor(253, 180, 98);

/// Cell colors for sets with three or more modes (ColorBrewer Set3, gray and yellow moved last).
const QUALITATIVE: [RGBColor; 12] = [
    RGBColor(141, 211, 199),
    RGBColor(190, 186, 218),
    RGBColor(251, 128, 114),
    RGBColor(128, 177, 211),
    RGBColor(253, 180, 98),
    RGBColor(179, 222, 105),
    RGBColor(252, 205, 229),
    RGBColor(188, 128, 189),
    RGBColor(204, 235, 197),
    RGBColor(255, 237, 111),
    RGBColor(255, 255, 179),
    RGBColor(217, 217, 217),
];

/// Trajectory colors per mode (ColorBrewer Set1: red, blue, green, …).
const SATURATED: [RGBColor; 8] = [
    RGBColor(228, 26, 28),
    RGBColor(35, 95, 200),
    RGBColor(40, 150, 40),
    RGBColor(152, 78, 163),
    RGBColor(255, 127, 0),
    RGBColor(166, 86, 40),
    RGBColor(247, 129, 191),
    RGBColor(20, 20, 20),
];

fn palette(colors: &[RGBColor], k: usize) -> RGBColor {
    if k < colors.len() {
        colors[k]
    } else {
        // Golden-angle hues beyond the palette.
        let h = ((k - colors.len()) as f64 * 0.618_033_988_75).fract();
        let c = HSLColor(h, 0.55, 0.65).to_rgba();
        RGBColor(c.0, c.1, c.2)
    }
}

fn mode_color(p: usize) -> RGBColor {
    palette(&SATURATED, p)
}

/// One legend entry for cells.
#[derive(Clone, Debug)]
struct Class {
    label: String,
    color: RGBColor,
}

/// One panel: a caption, its cell classes and the class of every lattice point.
struct Panel {
    caption: String,
    classes: Vec<Class>,
    /// Per lattice point (first axis fastest), an index into `classes`.
    cells: Vec<u16>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Format {
    Png,
    Svg,
}

/// Draws the controller map of a 2-D controller into `path` (`.png` or `.svg`), with the
/// closed-loop `trajectory` on every panel if given. See the module documentation.
/// What is drawn besides the controller: the spec's boxes (ctrl.bin does not hold them) and,
/// for a slice of a controller with more than two state variables, what the slice is.
#[derive(Clone, Debug, Default)]
pub struct Overlay {
    /// (kind, lo, hi) in the picture's two coordinates.
    pub boxes: Vec<(BoxKind, [f64; 2], [f64; 2])>,
    /// E.g. "slice t3 = 21", shown in the title.
    pub slice: Option<String>,
    /// The axis titles (x, y): the state variables' labels from the spec, or their names.
    pub axis_titles: Option<[String; 2]>,
}

/// Which of the spec's sets a box is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoxKind {
    Safe,
    Avoid,
    Target,
}

impl BoxKind {
    /// The box's outline colour, as RGB.
    pub fn rgb(self) -> [u8; 3] {
        let c = self.color();
        [c.0, c.1, c.2]
    }

    /// The box's legend entry for a controller of `problem`.
    pub fn legend(self, problem: crate::closed_loop::controller::Problem) -> String {
        self.label(problem)
    }

    fn color(self) -> RGBColor {
        match self {
            BoxKind::Safe => BLACK,
            BoxKind::Avoid => AVOID,
            BoxKind::Target => TARGET,
        }
    }

    fn label(self, problem: crate::closed_loop::controller::Problem) -> String {
        match self {
            BoxKind::Safe => "safe box".into(),
            BoxKind::Avoid => "avoid box".into(),
            BoxKind::Target => format!("{} box", problem.keyword()),
        }
    }
}

/// The avoid boxes' outline and hatching; the target box's outline.
const AVOID: RGBColor = RGBColor(150, 40, 160);
const TARGET: RGBColor = RGBColor(0, 110, 40);

/// The spec's boxes seen on the plane of state variables `a` and `b` at the coordinates `at`
/// of the others (a box that does not contain them is not on the slice).
pub fn overlay(sys: &crate::model::System, a: usize, b: usize, at: &[f64]) -> Overlay {
    let mut boxes = Vec::new();
    let on_slice = |bx: &crate::model::BoxSet| {
        (0..sys.dimension())
            .filter(|&j| j != a && j != b)
            .all(|j| bx.lo[j] <= at[j] && at[j] <= bx.hi[j])
    };
    let mut push = |kind, list: &[crate::model::BoxSet]| {
        for bx in list.iter().filter(|bx| on_slice(bx)) {
            boxes.push((kind, [bx.lo[a], bx.lo[b]], [bx.hi[a], bx.hi[b]]));
        }
    };
    if let Some(safe) = &sys.safe {
        push(BoxKind::Safe, safe);
    }
    push(BoxKind::Avoid, &sys.avoid);
    if let Some(t) = &sys.reach {
        push(BoxKind::Target, t);
    }
    let title = |j: usize| {
        let v = &sys.states[j];
        v.label.clone().unwrap_or_else(|| v.name.clone())
    };
    Overlay {
        boxes,
        slice: None,
        axis_titles: Some([title(a), title(b)]),
    }
}

/// The 2-D slice of a controller with more than two state variables: state variables `a` and
/// `b` (a < b or not: the picture's x and y), the others at the lattice indices `at` (one per
/// state variable; those of a and b ignored). The states of the slice keep their modes,
/// counters, allowed sets and steps. `None` if an index of `at` is outside the lattice.
pub fn slice(ctl: &Controller, a: usize, b: usize, at: &[i64]) -> Option<Controller> {
    let n = ctl.dimension();
    let mut base = 0usize;
    let mut stride = 1usize;
    let mut strides = vec![0usize; n];
    for j in 0..n {
        strides[j] = stride;
        if j != a && j != b {
            let d = at[j].checked_sub(ctl.lo[j])?;
            if d < 0 || d >= ctl.shape[j] as i64 {
                return None;
            }
            base += d as usize * stride;
        }
        stride *= ctl.shape[j] as usize;
    }
    let (na, nb) = (ctl.shape[a] as usize, ctl.shape[b] as usize);
    let planes = ctl.states() / ctl.points();
    let mut allowed =
        crate::closed_loop::controller::ModeSets::empty(ctl.modes(), planes * na * nb);
    let mut steps = ctl
        .steps
        .as_ref()
        .map(|_| Vec::with_capacity(planes * na * nb));
    for plane in 0..planes {
        for kb in 0..nb {
            for ka in 0..na {
                let s = plane * ctl.points() + base + ka * strides[a] + kb * strides[b];
                let t = (plane * nb + kb) * na + ka;
                for p in (0..ctl.modes()).filter(|&p| ctl.is_allowed(s, p)) {
                    allowed.insert(t, p);
                }
                if let (Some(out), Some(all)) = (steps.as_mut(), ctl.steps.as_ref()) {
                    out.push(all[s]);
                }
            }
        }
    }
    Some(Controller {
        state_names: vec![ctl.state_names[a].clone(), ctl.state_names[b].clone()],
        lo: vec![ctl.lo[a], ctl.lo[b]],
        shape: vec![na as u64, nb as u64],
        allowed,
        steps,
        spec_hash: ctl.spec_hash,
        system: ctl.system.clone(),
        mode_names: ctl.mode_names.clone(),
        cells: ctl.cells.as_ref().map(|g| crate::lattice::CellGrid {
            origin: vec![g.origin[a], g.origin[b]],
            widths: vec![g.widths[a], g.widths[b]],
            counts: vec![g.counts[a], g.counts[b]],
        }),
        spacing: ctl.spacing,
        eta: ctl.eta,
        epsilon: ctl.epsilon,
        tau_s: ctl.tau_s,
        dwell_steps: ctl.dwell_steps,
        semantics: ctl.semantics,
        problem: ctl.problem,
    })
}

/// The picture of `ctl` on state variables `axes` (x, y): the controller itself for a 2-D one
/// on its own axes, else the [`slice`] through the lattice points nearest to `at` (a value per
/// state variable; `None`: the middle of the domain), with what the slice is in the title; and
/// the spec's boxes when the certified spec is given. Errors name what to change.
pub fn view(
    ctl: &Controller,
    c: Option<&crate::model::System>,
    axes: (usize, usize),
    at: &[Option<f64>],
) -> Result<(Controller, Overlay), String> {
    let n = ctl.dimension();
    let (a, b) = axes;
    if n < 2 {
        return Err(format!(
            "a controller map needs 2 state variables; {} has {n}",
            ctl.system
        ));
    }
    if a >= n || b >= n || a == b {
        return Err("the two axes must be two different state variables".into());
    }
    let h = ctl.spacing;
    // The index of coordinate v on axis j, and the coordinate of index k: lattice points k·h,
    // or the cells' centres.
    let index = |j: usize, v: f64| match &ctl.cells {
        // As `CellGrid::cell_of`: the domain's upper face in the last cell, 10⁻⁹ of a width
        // outside the domain in the edge cell.
        Some(g) => {
            let t = (v - g.origin[j]) / g.widths[j];
            let (f, count) = (t.floor(), g.counts[j] as f64);
            if f == count && t <= count + crate::lattice::SNAP {
                count - 1.0
            } else if f == -1.0 && t >= -crate::lattice::SNAP {
                0.0
            } else {
                f
            }
        }
        None => (v / h).round(),
    };
    // The extent of axis j people read: the lattice points, or the cells' outer faces.
    let extent = |j: usize| match &ctl.cells {
        Some(g) => (g.origin[j], g.origin[j] + g.counts[j] as f64 * g.widths[j]),
        None => (
            ctl.lo[j] as f64 * h,
            (ctl.lo[j] + ctl.shape[j] as i64 - 1) as f64 * h,
        ),
    };
    let coordinate = |j: usize, k: i64| match &ctl.cells {
        Some(g) => g.centre(j, k),
        None => k as f64 * h,
    };
    let mut k = vec![0i64; n];
    let mut x = vec![0.0; n];
    let mut fixed = Vec::new();
    for j in 0..n {
        k[j] = match at.get(j).copied().flatten() {
            Some(v) => {
                let kj = index(j, v);
                if !(kj.is_finite()
                    && kj >= ctl.lo[j] as f64
                    && kj < (ctl.lo[j] + ctl.shape[j] as i64) as f64)
                {
                    return Err(format!(
                        "{} = {v} is outside the domain ({} to {})",
                        ctl.state_names[j],
                        crate::numfmt::num(extent(j).0),
                        crate::numfmt::num(extent(j).1)
                    ));
                }
                kj as i64
            }
            None => ctl.lo[j] + (ctl.shape[j] as i64 - 1) / 2,
        };
        x[j] = coordinate(j, k[j]);
        if j != a && j != b {
            fixed.push(format!(
                "{} = {}",
                ctl.state_names[j],
                crate::numfmt::num(x[j])
            ));
        }
    }
    let mut overlay = match c {
        Some(c) => overlay(c, a, b, &x),
        None => Overlay::default(),
    };
    if n == 2 && (a, b) == (0, 1) {
        return Ok((ctl.clone(), overlay));
    }
    let sliced = slice(ctl, a, b, &k).ok_or("the slice is outside the lattice")?;
    if !fixed.is_empty() {
        overlay.slice = Some(format!("slice {}", fixed.join(", ")));
    }
    Ok((sliced, overlay))
}

/// Whether `ctl` can be drawn as a map: 2 state variables and a well-formed table.
fn drawable(ctl: &Controller) -> Result<(), String> {
    if ctl.dimension() != 2 {
        return Err(format!(
            "a controller map is drawn on 2 state variables; {} has {} ({}): draw a slice (`swc plot --axes`)",
            ctl.system,
            ctl.dimension(),
            ctl.state_names.join(", ")
        ));
    }
    if ctl.modes() == 0
        || ctl.shape.contains(&0)
        || ctl.allowed.states() != ctl.states()
        || ctl.allowed.modes() != ctl.modes()
        || ctl.state_names.len() != 2
        || ctl.dwell_steps == Some(0)
        || (ctl.cells.is_none() && (ctl.spacing.is_nan() || ctl.spacing <= 0.0))
    {
        return Err(format!(
            "the controller of {} is malformed (allowed-mode table, lattice or names)",
            ctl.system
        ));
    }
    if ctl.points() > u32::MAX as usize || ctl.modes() > u16::MAX as usize / 2 {
        return Err(format!(
            "the controller of {} is too large to draw",
            ctl.system
        ));
    }
    Ok(())
}

/// The title of a controller's map: the system, the objective, the semantics and the slice.
fn title(ctl: &Controller, overlay: &Overlay) -> String {
    let mut title = format!(
        "{}: {} controller, {} semantics",
        ctl.system,
        ctl.problem.name(),
        ctl.semantics.name()
    );
    if let Some(slice) = &overlay.slice {
        title.push_str(&format!(" — {slice}"));
    }
    title
}

/// The extent of axis `j` of a map: each state's square, a lattice point's cell of side h
/// about it, or the cell itself.
fn axis_range(ctl: &Controller, j: usize) -> (f64, f64) {
    let count = ctl.shape[j] as f64;
    match &ctl.cells {
        Some(g) => (g.origin[j], g.origin[j] + count * g.widths[j]),
        None => (
            (ctl.lo[j] as f64 - 0.5) * ctl.spacing,
            (ctl.lo[j] as f64 + count - 0.5) * ctl.spacing,
        ),
    }
}

/// What a controller map shows, without its rendering: for drawing it with another library
/// (the Python package's `Controller.plot` draws it with matplotlib, issue 33). The same
/// panels, classes, colours, goal and title as [`controller_map`] draws.
#[derive(Clone, Debug)]
pub struct MapContent {
    pub title: String,
    pub panels: Vec<MapPanel>,
    /// The axes' ranges (x, y): each state's square (side h about a lattice point) or cell.
    pub ranges: [(f64, f64); 2],
    /// Per point (first axis fastest), whether it is in the goal (0 steps), with the legend's
    /// words for it; `None` without a target (or an empty goal).
    pub goal: Option<(Vec<bool>, &'static str)>,
    /// The goal outline's colour (dashed).
    pub goal_rgb: [u8; 3],
}

/// One panel of a [`MapContent`].
#[derive(Clone, Debug)]
pub struct MapPanel {
    pub caption: String,
    /// The legend's classes: (label, RGB), in the legend's order.
    pub classes: Vec<(String, [u8; 3])>,
    /// Per point (first axis fastest), an index into `classes`.
    pub cells: Vec<u16>,
}

/// The content of the map of `ctl` (2-D: a controller or a [`slice`] from [`view`]) with
/// `overlay`'s slice in the title; errors as [`controller_map`]'s.
pub fn content(ctl: &Controller, overlay: &Overlay) -> Result<MapContent, String> {
    drawable(ctl)?;
    let rgb = |c: RGBColor| [c.0, c.1, c.2];
    let panels = panels(ctl)
        .into_iter()
        .map(|p| MapPanel {
            caption: p.caption,
            classes: p
                .classes
                .into_iter()
                .map(|c| (c.label, rgb(c.color)))
                .collect(),
            cells: p.cells,
        })
        .collect();
    Ok(MapContent {
        title: title(ctl, overlay),
        panels,
        ranges: [axis_range(ctl, 0), axis_range(ctl, 1)],
        goal: goal_points(ctl).map(|g| (g, goal_label(ctl))),
        goal_rgb: rgb(GOAL),
    })
}

/// The colour of mode `p` in a trajectory (and its legend), as RGB.
pub fn mode_rgb(p: usize) -> [u8; 3] {
    let c = mode_color(p);
    [c.0, c.1, c.2]
}

pub fn controller_map(
    ctl: &Controller,
    path: &Path,
    trajectory: Option<&[Sample]>,
    overlay: &Overlay,
) -> Result<(), String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let format = match ext.as_deref() {
        Some("png") => Format::Png,
        Some("svg") => Format::Svg,
        _ => {
            return Err(format!(
                "cannot draw a controller map to {}: the file name must end in .png or .svg",
                path.display()
            ));
        }
    };
    drawable(ctl)?;
    if let Some(t) = trajectory {
        if let Some(s) = t.iter().find(|s| s.x.len() != 2) {
            return Err(format!(
                "trajectory sample {} has {} coordinates, the controller 2",
                s.k,
                s.x.len()
            ));
        }
        if let Some(s) = t.iter().find(|s| s.mode >= ctl.modes()) {
            return Err(format!(
                "trajectory sample {} applies mode index {}, the controller has {} modes",
                s.k,
                s.mode,
                ctl.modes()
            ));
        }
    }
    ensure_font()?;

    let panels = panels(ctl);
    let fig = Figure::new(ctl, &panels, trajectory, overlay)?;
    match format {
        Format::Png => {
            // Drawn into memory and encoded here, then written like every artifact
            // (`write_atomic`: links followed, devices written through, exclusive temp files).
            let (w, h) = (fig.width, fig.height);
            let mut rgb = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                draw(&root, ctl, &panels, &fig, trajectory, overlay, format)?;
                root.present().map_err(|e| e.to_string())?;
            }
            let mut encoded = Vec::new();
            {
                let mut enc = png::Encoder::new(&mut encoded, w, h);
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                let mut writer = enc.write_header().map_err(|e| e.to_string())?;
                writer.write_image_data(&rgb).map_err(|e| e.to_string())?;
            }
            super::write_atomic(path, &encoded)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root =
                    SVGBackend::with_string(&mut svg, (fig.width, fig.height)).into_drawing_area();
                draw(&root, ctl, &panels, &fig, trajectory, overlay, format)?;
                root.present().map_err(|e| e.to_string())?;
            }
            super::write_atomic(path, svg.as_bytes())
                .map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
    }
}

mod classes;
mod draw;
mod layout;

use classes::*;
use draw::*;
use layout::*;

#[cfg(test)]
mod tests;
