//! petgraph's `visit` traits on [`Abstraction`], so petgraph's algorithms (DFS/BFS, SCCs,
//! reachability, …) and its DOT export run on the abstraction without copying it into a
//! `petgraph::Graph`. Nodes are lattice points (`u32`, flat index); there is one edge per
//! transition (q, p, q'), weighted by the mode index p, so two modes with the same successor give
//! two parallel edges. Edge ids pack (p, position in mode p's table) into a `u64`.

use super::Abstraction;
use fixedbitset::FixedBitSet;
use petgraph::visit::{
    Data, GraphBase, GraphProp, IntoEdgeReferences, IntoEdges, IntoNeighbors, IntoNodeIdentifiers,
    IntoNodeReferences, NodeCompactIndexable, NodeCount, NodeIndexable, Visitable,
};

/// Mode labels with a static lifetime, for the edge weights `&p` of [`Transition`].
static MODE_LABELS: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = i as u8;
        i += 1;
    }
    t
};

impl GraphBase for Abstraction {
    type NodeId = u32;
    type EdgeId = u64;
}

impl Data for Abstraction {
    type NodeWeight = ();
    /// The mode index p of the transition.
    type EdgeWeight = u8;
}

impl GraphProp for Abstraction {
    type EdgeType = petgraph::Directed;
}

impl NodeCount for Abstraction {
    fn node_count(&self) -> usize {
        self.points()
    }
}

impl NodeIndexable for Abstraction {
    fn node_bound(&self) -> usize {
        self.points()
    }
    fn to_index(&self, a: u32) -> usize {
        a as usize
    }
    fn from_index(&self, i: usize) -> u32 {
        i as u32
    }
}

impl NodeCompactIndexable for Abstraction {}

impl Visitable for Abstraction {
    type Map = FixedBitSet;
    fn visit_map(&self) -> FixedBitSet {
        FixedBitSet::with_capacity(self.points())
    }
    fn reset_map(&self, map: &mut FixedBitSet) {
        map.clear();
        map.grow(self.points());
    }
}

/// One transition (q, p, q') as petgraph sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Transition<'a> {
    pub source: u32,
    pub target: u32,
    pub mode: &'a u8,
    /// (p << 32) | position in mode p's table.
    pub id: u64,
}

impl petgraph::visit::EdgeRef for Transition<'_> {
    type NodeId = u32;
    type EdgeId = u64;
    type Weight = u8;
    fn source(&self) -> u32 {
        self.source
    }
    fn target(&self) -> u32 {
        self.target
    }
    fn weight(&self) -> &u8 {
        self.mode
    }
    fn id(&self) -> u64 {
        self.id
    }
}

/// The out-edges of one node, mode by mode.
#[derive(Clone)]
pub struct Edges<'a> {
    a: &'a Abstraction,
    q: u32,
    p: usize,
    i: usize,
}

impl<'a> Iterator for Edges<'a> {
    type Item = Transition<'a>;
    fn next(&mut self) -> Option<Self::Item> {
        while self.p < self.a.modes() {
            let row = self.a.post(self.q, self.p);
            if self.i < row.len() {
                let t = row[self.i];
                let position = self.a.posts[self.p].position(self.q as usize) + self.i as u64;
                self.i += 1;
                return Some(Transition {
                    source: self.q,
                    target: t,
                    mode: &MODE_LABELS[self.p],
                    id: (self.p as u64) << 32 | position,
                });
            }
            self.p += 1;
            self.i = 0;
        }
        None
    }
}

/// The successors of one node (with repetitions across modes).
#[derive(Clone)]
pub struct Neighbors<'a>(Edges<'a>);

impl Iterator for Neighbors<'_> {
    type Item = u32;
    fn next(&mut self) -> Option<u32> {
        self.0.next().map(|e| e.target)
    }
}

/// Every transition, by source node.
#[derive(Clone)]
pub struct EdgeReferences<'a> {
    a: &'a Abstraction,
    q: u32,
    edges: Edges<'a>,
}

impl<'a> Iterator for EdgeReferences<'a> {
    type Item = Transition<'a>;
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(e) = self.edges.next() {
                return Some(e);
            }
            self.q += 1;
            if self.q as usize >= self.a.points() {
                return None;
            }
            self.edges = self.a.edges(self.q);
        }
    }
}

impl<'a> IntoNeighbors for &'a Abstraction {
    type Neighbors = Neighbors<'a>;
    fn neighbors(self, q: u32) -> Neighbors<'a> {
        Neighbors(self.edges(q))
    }
}

impl<'a> IntoEdges for &'a Abstraction {
    type Edges = Edges<'a>;
    fn edges(self, q: u32) -> Edges<'a> {
        Edges {
            a: self,
            q,
            p: 0,
            i: 0,
        }
    }
}

impl<'a> IntoEdgeReferences for &'a Abstraction {
    type EdgeRef = Transition<'a>;
    type EdgeReferences = EdgeReferences<'a>;
    fn edge_references(self) -> EdgeReferences<'a> {
        EdgeReferences {
            a: self,
            q: 0,
            edges: self.edges(0),
        }
    }
}

impl IntoNodeIdentifiers for &Abstraction {
    type NodeIdentifiers = std::ops::Range<u32>;
    fn node_identifiers(self) -> Self::NodeIdentifiers {
        0..self.points() as u32
    }
}

impl IntoNodeReferences for &Abstraction {
    type NodeRef = (u32, ());
    type NodeReferences = std::iter::Map<std::ops::Range<u32>, fn(u32) -> (u32, ())>;
    fn node_references(self) -> Self::NodeReferences {
        (0..self.points() as u32).map(|q| (q, ()))
    }
}

#[cfg(test)]
mod tests {
    use crate::{abstraction, driver};
    use petgraph::visit::{Dfs, EdgeRef, IntoEdgeReferences};

    fn coarse() -> abstraction::Abstraction {
        let path = format!("{}/specs/boost_coarse.sw", env!("CARGO_MANIFEST_DIR"));
        abstraction::build(&driver::check(&std::fs::read_to_string(path).unwrap()).unwrap())
    }

    #[test]
    fn petgraph_sees_every_transition() {
        let a = coarse();
        let edges: Vec<(u32, u32, u8)> = (&a)
            .edge_references()
            .map(|e| (e.source(), e.target(), *e.weight()))
            .collect();
        assert_eq!(edges.len(), a.transitions());
        for &(q, t, p) in &edges {
            assert!(a.post(q, p as usize).contains(&t));
        }
        // The same graph copied into a petgraph::Graph gives the same strongly connected
        // components and the same reachability.
        let mut g = petgraph::Graph::<(), u8>::new();
        let nodes: Vec<_> = (0..a.points()).map(|_| g.add_node(())).collect();
        for &(q, t, p) in &edges {
            g.add_edge(nodes[q as usize], nodes[t as usize], p);
        }
        let mut ours: Vec<Vec<usize>> = petgraph::algo::tarjan_scc(&a)
            .into_iter()
            .map(|mut c| {
                c.sort();
                c.into_iter().map(|x| x as usize).collect()
            })
            .collect();
        let mut theirs: Vec<Vec<usize>> = petgraph::algo::tarjan_scc(&g)
            .into_iter()
            .map(|c| {
                let mut v: Vec<usize> = c.into_iter().map(|x| x.index()).collect();
                v.sort();
                v
            })
            .collect();
        ours.sort();
        theirs.sort();
        assert_eq!(ours, theirs);
        let mut dfs = Dfs::new(&a, 0);
        let mut reached = 0;
        while dfs.next(&a).is_some() {
            reached += 1;
        }
        let mut dfs = Dfs::new(&g, nodes[0]);
        let mut reached_g = 0;
        while dfs.next(&g).is_some() {
            reached_g += 1;
        }
        assert_eq!(reached, reached_g);
    }

    #[test]
    fn dot_export_lists_every_transition() {
        let a = coarse();
        let dot = format!(
            "{:?}",
            petgraph::dot::Dot::with_config(&a, &[petgraph::dot::Config::NodeNoLabel])
        );
        assert!(dot.starts_with("digraph {"));
        assert_eq!(dot.matches(" -> ").count(), a.transitions());
    }
}
