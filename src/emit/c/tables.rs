//! The controller's data in C: the bit-packed allowed-mode table, or the decision trees that
//! replace it.

use super::*;

impl Gen<'_> {
    /// The bit-packed allowed-mode table.
    pub(super) fn table_section(&self, w: &mut String) {
        let m = self.m;
        let numbering = match self.dwell {
            None => "the flat lattice index q = sum_j (k_j - lo_j) * prod_{l<j} shape_l".to_string(),
            Some(_) => "(p*SWC_DWELL + i)*SWC_POINTS + q for the mode p, the periods i since the last switch\n   and the flat lattice index q = sum_j (k_j - lo_j) * prod_{l<j} shape_l".to_string(),
        };
        let _ = writeln!(
            w,
            "/* The allowed-mode sets: {} bytes ({} symbolic states x {} bits). State s is numbered\n   {};\n   mode p is allowed at s iff bit b = s*SWC_MODES + p is set (bit b % 8 of byte b / 8). No bit\n   set: s is not winning. */",
            self.table.len(),
            self.states,
            m,
            numbering
        );
        // A C array may not be empty; one padding byte for a controller without states.
        let table: &[u8] = if self.table.is_empty() {
            &[0]
        } else {
            &self.table
        };
        let _ = writeln!(
            w,
            "static const uint8_t swc_table[{}] = {{",
            if self.table.is_empty() {
                "1"
            } else {
                "SWC_TABLE_BYTES"
            }
        );
        for chunk in table.chunks(16) {
            let line = chunk
                .iter()
                .map(|b| format!("0x{b:02x}"))
                .collect::<Vec<_>>()
                .join(",");
            let _ = writeln!(w, "    {line},");
        }
        let _ = writeln!(w, "}};\n");
    }

    /// The trees as node arrays: a node tests `c[axis] <= value` (children `low`, `high`), or is
    /// a leaf (`axis` -1) whose `value` is its set (bit p: mode p; winning tree: 1 winning) or,
    /// in the steps tree, the steps.
    pub(super) fn tree_tables(&self, w: &mut String, t: &Trees) {
        tree_tables(w, self.ctl, self.steps_type.map_or(0, |(_, l)| l), t)
    }
}

/// The trees of `ctl` as C node arrays (see [`Gen::tree_tables`]); `losing` is the steps
/// value of a losing state. For the lattice's controller and the one on cells alike.
pub(super) fn tree_tables(w: &mut String, ctl: &Controller, losing: u64, t: &Trees) {
    {
        let dwell = ctl.dwell_steps;
        let axes = crate::closed_loop::tree::decision_axes(ctl, t.leaves);
        let _ = writeln!(
            w,
            "/* The decision trees (swc's src/closed_loop/tree/, docs/formats.md): the coordinates of a symbolic\n   state are its lattice indices k_0 .. k_{{SWC_DIM-1}}{}. */",
            if dwell.is_some() {
                ", then its mode p and its counter i"
            } else if axes > ctl.dimension() {
                ", and for the decision tree the current mode\n   (the one it is asked to keep: swc_allowed(s, p) walks it with p as c[SWC_DIM])"
            } else {
                ""
            }
        );
        let _ = writeln!(w, "#define SWC_AXES {axes}");
        let _ = writeln!(
            w,
            "#define SWC_MODE_AXIS {}",
            u8::from(dwell.is_none() && axes > ctl.dimension())
        );
        // Breadth-first numbering: a split's children are `low` and `low + 1`. The values are
        // 32-bit where every threshold and leaf set fits.
        let (decision, winning) = (t.decision.renumbered(), t.winning.renumbered());
        // A steps tree's don't-care leaves (losing states only) hold the steps type's value for
        // a losing state, as the table does.
        let steps = t.steps.as_ref().map(|st| {
            let mut st = st.renumbered();
            for n in &mut st.nodes {
                if let crate::closed_loop::tree::Node::Leaf(k) = n {
                    if *k == crate::closed_loop::controller::UNREACHABLE as u64 {
                        *k = losing;
                    }
                }
            }
            st
        });
        let mut trees = vec![
            ("swc_decision", &decision, "SWC_TREE_NODES"),
            ("swc_winning_tree", &winning, "SWC_WINNING_NODES"),
        ];
        if let Some(st) = &steps {
            trees.push(("swc_steps_tree", st, "SWC_STEPS_NODES"));
        }
        let narrow = trees.iter().all(|(_, tree, _)| {
            tree.nodes.iter().all(|n| match *n {
                crate::closed_loop::tree::Node::Split { le, .. } => i32::try_from(le).is_ok(),
                crate::closed_loop::tree::Node::Leaf(set) => set <= i32::MAX as u64,
            })
        });
        let value = if narrow { "int32_t" } else { "int64_t" };
        let _ = writeln!(
            w,
            "struct swc_node {{\n    {value} value;  /* the threshold (c[axis] <= value: child low, else low + 1), or the leaf's set */\n    uint32_t low;   /* the first child */\n    int16_t axis;   /* -1: a leaf */\n}};\n"
        );
        for (name, tree, count) in trees {
            let _ = writeln!(w, "static const struct swc_node {name}[{count}] = {{");
            for node in &tree.nodes {
                let _ = match *node {
                    crate::closed_loop::tree::Node::Split { axis, le, low, .. } => {
                        writeln!(w, "    {{{}, {low}, {axis}}},", int(le))
                    }
                    crate::closed_loop::tree::Node::Leaf(set) => {
                        writeln!(w, "    {{{}, 0, -1}},", int(set as i64))
                    }
                };
            }
            let _ = writeln!(w, "}};\n");
        }
    }
}
