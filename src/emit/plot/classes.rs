//! What the cells show: the classes of a controller's allowed-mode sets, the panels (one, or one
//! per current mode and the lazy one with dwell time) and their cells.

use super::*;

/// The panels of a controller: one, or one per current mode plus the lazy one with dwell time.
pub(super) fn panels(ctl: &Controller) -> Vec<Panel> {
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
pub(super) fn finish_panels(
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
pub(super) enum Lazy {
    Uncontrollable,
    Keep,
    Mode(usize),
    Depends,
}

/// The lazy panel's class of lattice point `q` at counter `i` (see the module documentation).
pub(super) fn lazy_class(ctl: &Controller, q: usize, i: usize) -> Lazy {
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
pub(super) fn compact(
    caption: String,
    classes: &[Class],
    mut cells: Vec<u16>,
    used: &[bool],
) -> Panel {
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
