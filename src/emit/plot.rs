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
//! drawn on every panel as a thin polyline with a small dot per sample, an arrowhead every tenth
//! of the run (its direction) and a ring at the start; the segment from sample k to k + 1 and
//! the dot of sample k have the color of the mode applied in that period (`Sample::mode`; mode 1
//! red, mode 2 blue, as the paper's transition arrows). Parts outside the axes are clipped.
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

static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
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
pub fn overlay(c: &crate::certify::Certified, a: usize, b: usize, at: &[f64]) -> Overlay {
    let sys = &c.system;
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
    c: Option<&crate::certify::Certified>,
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
    let mut k = vec![0i64; n];
    let mut x = vec![0.0; n];
    let mut fixed = Vec::new();
    for j in 0..n {
        k[j] = match at.get(j).copied().flatten() {
            Some(v) => {
                let kj = (v / h).round();
                if !(kj.is_finite()
                    && kj >= ctl.lo[j] as f64
                    && kj < (ctl.lo[j] + ctl.shape[j] as i64) as f64)
                {
                    return Err(format!(
                        "{} = {v} is outside the domain ({} to {})",
                        ctl.state_names[j],
                        crate::numfmt::num(ctl.lo[j] as f64 * h),
                        crate::numfmt::num((ctl.lo[j] + ctl.shape[j] as i64 - 1) as f64 * h)
                    ));
                }
                kj as i64
            }
            None => ctl.lo[j] + (ctl.shape[j] as i64 - 1) / 2,
        };
        x[j] = k[j] as f64 * h;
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
        || ctl.spacing.is_nan()
        || ctl.spacing <= 0.0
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

// ---------------------------------------------------------------------------------------------
// Classes

/// The panels of a controller: one, or one per current mode plus the lazy one with dwell time.
fn panels(ctl: &Controller) -> Vec<Panel> {
    let pts = ctl.points();
    let modes = ctl.modes();
    let b = ctl.mask_bytes();
    let planes: Vec<(String, usize)> = match ctl.dwell_steps {
        None => vec![("allowed modes".to_string(), 0)],
        Some(n) => (0..modes)
            .map(|p| {
                (
                    format!("current mode {}, dwell time elapsed", ctl.mode_names[p]),
                    ctl.state_index(0, p, n as usize - 1),
                )
            })
            .collect(),
    };
    // With at most two modes the legend is the paper's, complete.
    if modes <= 2 {
        let single = |p: usize| -> Vec<u8> {
            let mut m = vec![0u8; b];
            m[p / 8] |= 1 << (p % 8);
            m
        };
        let mut fixed: Vec<Vec<u8>> = (0..modes).map(single).collect();
        if modes == 2 {
            fixed.push(vec![0b11]);
        }
        fixed.push(vec![0u8; b]);
        return finish_panels(ctl, &planes, &fixed, true);
    }
    // The allowed sets that occur anywhere, ordered: fewer modes first, then by mode order, the
    // empty set (uncontrollable) last.
    let mut seen: std::collections::HashSet<Vec<u8>> = Default::default();
    for &(_, base) in &planes {
        for q in 0..pts {
            let set = ctl.mask(base + q);
            if !seen.contains(&set) {
                seen.insert(set);
            }
        }
    }
    let members = |m: &[u8]| -> Vec<usize> {
        (0..modes)
            .filter(|&p| m[p / 8] & (1 << (p % 8)) != 0)
            .collect()
    };
    let mut sets: Vec<Vec<u8>> = seen.into_iter().collect();
    let empty = vec![0u8; b];
    if !sets.contains(&empty) {
        sets.push(empty);
    }
    sets.sort_by_key(|m| {
        let ms = members(m);
        (ms.is_empty(), ms.len(), ms)
    });
    finish_panels(ctl, &planes, &sets, false)
}

/// Builds the allowed-set panels for the ordered `sets`, then the lazy panel with dwell time.
fn finish_panels(
    ctl: &Controller,
    planes: &[(String, usize)],
    sets: &[Vec<u8>],
    complete_legend: bool,
) -> Vec<Panel> {
    let pts = ctl.points();
    let modes = ctl.modes();
    let b = ctl.mask_bytes();
    let mask = |s: usize| ctl.mask(s);
    let members = |m: &[u8]| -> Vec<usize> {
        (0..modes)
            .filter(|&p| m[p / 8] & (1 << (p % 8)) != 0)
            .collect()
    };
    let name = |p: usize| ctl.mode_names[p].as_str();
    let mut colored = 0usize;
    let classes: Vec<Class> = sets
        .iter()
        .map(|m| {
            let ms = members(m);
            let (label, color) = if ms.is_empty() {
                ("uncontrollable".to_string(), WHITE)
            } else if modes <= 2 {
                let color = match (modes, ms.as_slice()) {
                    (1, _) => MEDIUM_GRAY,
                    (_, [0]) => DARK_GRAY,
                    (_, [1]) => LIGHT_GRAY,
                    _ => MEDIUM_GRAY,
                };
                let label = if ms.len() == 1 {
                    format!("mode {} only", name(ms[0]))
                } else {
                    format!("both modes ({} or {})", name(0), name(1))
                };
                (label, color)
            } else {
                let color = palette(&QUALITATIVE, colored);
                colored += 1;
                let label = if ms.len() == 1 {
                    format!("mode {} only", name(ms[0]))
                } else if ms.len() == modes {
                    "any mode".to_string()
                } else {
                    let names: Vec<&str> = ms.iter().map(|&p| name(p)).collect();
                    format!("modes {}", names.join(", "))
                };
                (label, color)
            };
            Class { label, color }
        })
        .collect();
    let index: HashMap<&[u8], u16> = sets
        .iter()
        .enumerate()
        .map(|(k, m)| (m.as_slice(), k as u16))
        .collect();

    let mut out = Vec::new();
    for (caption, base) in planes {
        let cells: Vec<u16> = (0..pts)
            .map(|q| {
                let m = mask(base + q);
                // Every set is one of `sets` (the sets that occur, or all of them for ≤ 2 modes).
                index.get(m.as_slice()).copied().unwrap_or(0)
            })
            .collect();
        let mut used = vec![complete_legend; classes.len()];
        for &c in &cells {
            used[c as usize] = true;
        }
        out.push(compact(caption.clone(), &classes, cells, &used));
    }

    if let Some(n) = ctl.dwell_steps {
        // The lazy panel. Classes: mode k (k < modes), keep, depends, uncontrollable.
        let keep = modes as u16;
        let depends = modes as u16 + 1;
        let white = modes as u16 + 2;
        let i = n as usize - 1;
        let cells: Vec<u16> = (0..pts)
            .map(|q| match lazy_class(ctl, q, i) {
                Lazy::Uncontrollable => white,
                Lazy::Keep => keep,
                Lazy::Mode(k) => k as u16,
                Lazy::Depends => depends,
            })
            .collect();
        let mut lazy: Vec<Class> = (0..modes)
            .map(|k| {
                let m = {
                    let mut m = vec![0u8; b];
                    m[k / 8] |= 1 << (k % 8);
                    m
                };
                let color = index
                    .get(m.as_slice())
                    .map(|&c| classes[c as usize].color)
                    .unwrap_or_else(|| match (modes, k) {
                        (2, 0) => DARK_GRAY,
                        (2, 1) => LIGHT_GRAY,
                        _ => palette(&QUALITATIVE, colored + k),
                    });
                Class {
                    label: format!("mode {}", name(k)),
                    color,
                }
            })
            .collect();
        lazy.push(Class {
            label: "keep current mode".to_string(),
            color: if modes <= 2 {
                MEDIUM_GRAY
            } else {
                RGBColor(170, 170, 170)
            },
        });
        lazy.push(Class {
            label: if modes == 2 {
                "switch mode".to_string()
            } else {
                "depends on current mode".to_string()
            },
            // Two modes: orange beside the grays; more: the first palette color not yet used.
            color: if modes <= 2 {
                DEPENDS
            } else {
                palette(&QUALITATIVE, colored + modes)
            },
        });
        lazy.push(Class {
            label: "uncontrollable".to_string(),
            color: WHITE,
        });
        let mut used = vec![false; lazy.len()];
        if modes <= 2 {
            for u in used.iter_mut().take(modes + 1) {
                *u = true;
            }
            used[white as usize] = true;
        }
        for &c in &cells {
            used[c as usize] = true;
        }
        out.push(compact("lazy controller".to_string(), &lazy, cells, &used));
    }
    out
}

/// What the lazy controller does at lattice point q once the dwell time has elapsed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Lazy {
    Uncontrollable,
    Keep,
    Mode(usize),
    Depends,
}

/// The lazy panel's class of lattice point `q` at counter `i` (see the module documentation).
fn lazy_class(ctl: &Controller, q: usize, i: usize) -> Lazy {
    let modes = ctl.modes();
    // L(q, p) for the current modes p from which q is winning.
    let applied: Vec<(usize, usize)> = (0..modes)
        .filter_map(|p| {
            let s = ctl.state_index(q, p, i);
            if ctl.is_allowed(s, p) {
                Some((p, p))
            } else {
                (0..modes).find(|&m| ctl.is_allowed(s, m)).map(|m| (p, m))
            }
        })
        .collect();
    match applied.first() {
        None => Lazy::Uncontrollable,
        Some(_) if applied.len() == modes && applied.iter().all(|&(p, l)| l == p) => Lazy::Keep,
        Some(&(_, k)) if applied.iter().all(|&(_, l)| l == k) => Lazy::Mode(k),
        Some(_) => Lazy::Depends,
    }
}

/// Keeps the classes marked used (in order) and renumbers the cells.
fn compact(caption: String, classes: &[Class], mut cells: Vec<u16>, used: &[bool]) -> Panel {
    let mut renumber = vec![u16::MAX; classes.len()];
    let mut kept = Vec::new();
    for (k, c) in classes.iter().enumerate() {
        if used[k] {
            renumber[k] = kept.len() as u16;
            kept.push(c.clone());
        }
    }
    for c in &mut cells {
        *c = renumber[*c as usize];
    }
    Panel {
        caption,
        classes: kept,
        cells,
    }
}

// ---------------------------------------------------------------------------------------------
// Layout

enum Swatch {
    Cell(RGBColor),
    Line(RGBColor),
    /// A hatched, outlined square: an avoid box.
    Hatched(RGBColor),
    /// The trajectory's start marker.
    Start,
    /// An outlined, unfilled square: the goal's outline.
    Outline(RGBColor),
}

/// The goal's outline.
const GOAL: RGBColor = RGBColor(0, 150, 60);

/// Per lattice point (flat index): whether some symbolic state there has 0 steps.
fn goal_points(ctl: &Controller) -> Option<Vec<bool>> {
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
fn goal_label(ctl: &Controller) -> &'static str {
    match ctl.problem {
        Problem::ReachStay => "target's invariant part (0 steps)",
        Problem::Recurrence => "target, visits that can repeat (0 steps)",
        _ => "target (0 steps)",
    }
}

struct Entry {
    swatch: Swatch,
    label: String,
    /// Offset in the panel's legend area.
    at: (i32, i32),
}

struct Figure {
    width: u32,
    height: u32,
    columns: usize,
    rows: usize,
    legend_h: u32,
    chart_h: u32,
    /// Per panel, the legend entries with their positions.
    legends: Vec<Vec<Entry>>,
    title: String,
}

impl Figure {
    fn new(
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
                items.push((Swatch::Outline(GOAL), goal_label(ctl).to_string()));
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
        let mut title = format!(
            "{}: {} controller, {} semantics",
            ctl.system,
            ctl.problem.name(),
            ctl.semantics.name()
        );
        if let Some(slice) = &overlay.slice {
            title.push_str(&format!(" — {slice}"));
        }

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
fn ticks(lo: f64, hi: f64, want: usize) -> (Vec<f64>, usize) {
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
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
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

fn tick_label(v: f64, decimals: usize) -> String {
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

// ---------------------------------------------------------------------------------------------
// Drawing

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn draw<DB: DrawingBackend>(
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

    let h = ctl.spacing;
    let (nx, ny) = (ctl.shape[0] as usize, ctl.shape[1] as usize);
    let xr = (
        (ctl.lo[0] as f64 - 0.5) * h,
        (ctl.lo[0] as f64 + nx as f64 - 0.5) * h,
    );
    let yr = (
        (ctl.lo[1] as f64 - 0.5) * h,
        (ctl.lo[1] as f64 + ny as f64 - 0.5) * h,
    );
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
            for [a, b] in segments {
                root.draw(&PathElement::new(vec![a, b], style))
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
            // Thin segments in the mode's color, small dots at the samples, an arrowhead
            // every tenth of the run (the direction), and a ring at the start.
            let every = (t.len() / 10).max(1);
            for (i, pair) in t.windows(2).enumerate() {
                let (a, b) = (to_px(&pair[0].x), to_px(&pair[1].x));
                if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
                    continue;
                }
                let color = mode_color(pair[0].mode);
                if let Some((a, b)) = clip(a, b, rect) {
                    root.draw(&PathElement::new(
                        vec![
                            (a.0.round() as i32, a.1.round() as i32),
                            (b.0.round() as i32, b.1.round() as i32),
                        ],
                        color.stroke_width(1),
                    ))
                    .map_err(err)?;
                    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                    if i % every == every / 2 && len >= 4.0 {
                        let (ux, uy) = ((b.0 - a.0) / len, (b.1 - a.1) / len);
                        let tip = ((a.0 + b.0) / 2.0 + 3.0 * ux, (a.1 + b.1) / 2.0 + 3.0 * uy);
                        let back = (tip.0 - 8.0 * ux, tip.1 - 8.0 * uy);
                        let head = vec![
                            (tip.0.round() as i32, tip.1.round() as i32),
                            (
                                (back.0 - 4.0 * uy).round() as i32,
                                (back.1 + 4.0 * ux).round() as i32,
                            ),
                            (
                                (back.0 + 4.0 * uy).round() as i32,
                                (back.1 - 4.0 * ux).round() as i32,
                            ),
                        ];
                        root.draw(&Polygon::new(head, color.filled()))
                            .map_err(err)?;
                    }
                }
            }
            let inside =
                |(x, y): (f64, f64)| x >= rect.0 && x < rect.2 && y >= rect.1 && y < rect.3;
            for s in t {
                let p = to_px(&s.x);
                if inside(p) {
                    root.draw(&Circle::new(
                        (p.0.round() as i32, p.1.round() as i32),
                        1,
                        mode_color(s.mode).filled(),
                    ))
                    .map_err(err)?;
                }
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
fn rasterize(panel: &Panel, nx: usize, ny: usize, w: usize, h: usize) -> Vec<u16> {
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
type PixelRect = (u16, (usize, usize), (usize, usize));

/// The raster as rectangles (class, [x0, x1), [y0, y1)): runs of equal pixels along each row,
/// and a run continued while the next row has the same run.
fn merge_rects(raster: &[u16], w: usize, h: usize) -> Vec<PixelRect> {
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
fn clip(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_rectangles_cover_the_raster() {
        let (w, h) = (7, 5);
        let raster: Vec<u16> = (0..w * h)
            .map(|k| ((k % w) / 3 + (k / w) / 2) as u16 % 3)
            .collect();
        let mut back = vec![u16::MAX; w * h];
        for (c, (xa, xb), (ya, yb)) in merge_rects(&raster, w, h) {
            for y in ya..yb {
                for x in xa..xb {
                    assert_eq!(back[y * w + x], u16::MAX, "overlap");
                    back[y * w + x] = c;
                }
            }
        }
        assert_eq!(back, raster);
    }

    #[test]
    fn ticks_near_the_float_limits_are_the_ends() {
        for (lo, hi) in [
            (0.0, 5e-324),
            (5e-324, 1e-323),
            (0.0, 1e-320),
            (-1e308, 1e308),
            (1e300, 1.0000001e300),
        ] {
            let (t, _) = super::ticks(lo, hi, 5);
            assert!(!t.is_empty() && t.len() <= 51, "{lo} {hi}: {t:?}");
        }
    }

    #[test]
    fn ticks_are_round() {
        let (t, d) = ticks(1.2996, 1.7004, 8);
        assert_eq!(d, 2);
        assert_eq!(tick_label(t[0], d), "1.30");
        let (t, d) = ticks(5.6998, 5.8002, 8);
        assert_eq!(d, 2);
        assert_eq!(tick_label(t[1], d), "5.72");
        let (t, d) = ticks(-6.01, 6.01, 6);
        assert_eq!(d, 0);
        assert_eq!(t.len(), 7);
        assert_eq!(tick_label(t[3], d), "0");
    }

    #[test]
    fn clipping() {
        let r = (0.0, 0.0, 10.0, 10.0);
        assert!(clip((-5.0, -5.0), (-1.0, 20.0), r).is_none());
        let (a, b) = clip((-5.0, 5.0), (15.0, 5.0), r).unwrap();
        assert_eq!((a.0, b.0), (0.0, 10.0));
    }
}
