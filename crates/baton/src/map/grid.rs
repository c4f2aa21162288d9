//! A grid of city blocks: nodes are intersections `"x,y"`, distance is Manhattan.

use super::{Legs, Map, MapKind, NodeId};
use crate::units::Dist;

/// `width × height` blocks, so `(width + 1) × (height + 1)` intersections; each block is `block`
/// distance units long. Node id of `(x, y)` is `y * (width + 1) + x`.
///
/// Every monotone staircase between two nodes is a shortest path, so "the" shortest path is
/// ambiguous. Baton's convention: the nodes that lie on *some* shortest path from `a` to `b` are the
/// bounding box of `a` and `b`. [`Map::first_shared`] returns the node of the intersection of the
/// two legs' boxes nearest to `a` (the first place along `a → b` where the two robots' routes can
/// coincide, taking the staircases that meet soonest); [`Map::path`] is x first, then y.
#[derive(Clone, Debug)]
pub struct GridMap {
    width: u32,
    height: u32,
    block: f64,
    /// `(x, y)` of every node: distances are on the hot path, and a lookup beats two divisions.
    xy: Vec<(u32, u32)>,
}

/// Grid distance between two `(x, y)` corners, in blocks of length `block`.
#[inline]
pub(crate) fn manhattan((ax, ay): (u32, u32), (bx, by): (u32, u32), block: f64) -> Dist {
    Dist((ax.abs_diff(bx) + ay.abs_diff(by)) as f64 * block)
}

impl GridMap {
    /// A grid of `width × height` blocks of length `block`.
    pub fn new(width: u32, height: u32, block: f64) -> Self {
        let xy = (0..=height)
            .flat_map(|y| (0..=width).map(move |x| (x, y)))
            .collect();
        GridMap {
            width,
            height,
            block,
            xy,
        }
    }
    /// Blocks across.
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Blocks up.
    pub fn height(&self) -> u32 {
        self.height
    }
    /// Length of one block.
    pub fn block(&self) -> f64 {
        self.block
    }
    /// Node at intersection `(x, y)`.
    #[inline]
    pub fn at(&self, x: u32, y: u32) -> NodeId {
        y * (self.width + 1) + x
    }
    /// Intersection of a node.
    #[inline]
    pub fn xy(&self, n: NodeId) -> (u32, u32) {
        self.xy[n as usize]
    }
    fn fbox(&self, a: NodeId, b: NodeId) -> (u32, u32, u32, u32) {
        let (ax, ay) = self.xy(a);
        let (bx, by) = self.xy(b);
        (ax.min(bx), ax.max(bx), ay.min(by), ay.max(by))
    }
}

#[inline]
fn gap(v: u32, lo: u32, hi: u32) -> u32 {
    lo.saturating_sub(v) + v.saturating_sub(hi)
}

/// Grid distance from corner `p` to the box of corners `a` and `b` (which holds every shortest
/// path between them).
#[inline]
pub(crate) fn to_box(p: (u32, u32), a: (u32, u32), b: (u32, u32), block: f64) -> Dist {
    let (x0, x1) = (a.0.min(b.0), a.0.max(b.0));
    let (y0, y1) = (a.1.min(b.1), a.1.max(b.1));
    Dist((gap(p.0, x0, x1) + gap(p.1, y0, y1)) as f64 * block)
}

impl Map for GridMap {
    fn kind(&self) -> MapKind {
        MapKind::Grid
    }
    fn len(&self) -> usize {
        ((self.width + 1) * (self.height + 1)) as usize
    }
    fn name(&self, n: NodeId) -> String {
        let (x, y) = self.xy(n);
        format!("{x},{y}")
    }
    fn node(&self, name: &str) -> Option<NodeId> {
        let (x, y) = name.split_once(',')?;
        let x: u32 = x.trim().parse().ok()?;
        let y: u32 = y.trim().parse().ok()?;
        (x <= self.width && y <= self.height).then(|| self.at(x, y))
    }
    fn lattice_edges(&self) -> Vec<super::GraphEdge> {
        let mut out = Vec::new();
        for y in 0..=self.height {
            for x in 0..=self.width {
                let a = self.at(x, y);
                let mut push = |b| {
                    out.push(super::GraphEdge {
                        from: a,
                        to: b,
                        length: self.block,
                        directed: false,
                    })
                };
                if x < self.width {
                    push(self.at(x + 1, y));
                }
                if y < self.height {
                    push(self.at(x, y + 1));
                }
            }
        }
        out
    }
    fn coords(&self, n: NodeId) -> (f64, f64) {
        let (x, y) = self.xy(n);
        (x as f64 * self.block, y as f64 * self.block)
    }
    #[inline]
    fn dist(&self, a: NodeId, b: NodeId) -> Dist {
        manhattan(self.xy(a), self.xy(b), self.block)
    }
    fn grid_table(&self) -> Option<(&[(u32, u32)], f64)> {
        Some((&self.xy, self.block))
    }
    fn path(&self, a: NodeId, b: NodeId) -> Vec<NodeId> {
        let (mut x, mut y) = self.xy(a);
        let (bx, by) = self.xy(b);
        let mut out = vec![a];
        while x != bx {
            x = if x < bx { x + 1 } else { x - 1 };
            out.push(self.at(x, y));
        }
        while y != by {
            y = if y < by { y + 1 } else { y - 1 };
            out.push(self.at(x, y));
        }
        out
    }
    fn on_shortest_path(&self, a: NodeId, b: NodeId, x: NodeId) -> bool {
        let (x0, x1, y0, y1) = self.fbox(a, b);
        let (px, py) = self.xy(x);
        (x0..=x1).contains(&px) && (y0..=y1).contains(&py)
    }
    fn dist_to_leg(&self, x: NodeId, a: NodeId, b: NodeId) -> Dist {
        to_box(self.xy(x), self.xy(a), self.xy(b), self.block)
    }
    fn first_shared(&self, legs: Legs, allowed: Option<&[NodeId]>) -> Option<NodeId> {
        let Legs { a, b, c, d } = legs;
        let (ax0, ax1, ay0, ay1) = self.fbox(a, b);
        let (cx0, cx1, cy0, cy1) = self.fbox(c, d);
        let (ix0, ix1, iy0, iy1) = (ax0.max(cx0), ax1.min(cx1), ay0.max(cy0), ay1.min(cy1));
        if ix0 > ix1 || iy0 > iy1 {
            return None;
        }
        match allowed {
            None => {
                // The nearest point of a box to `a` under L1 is `a` clamped into it.
                let (px, py) = self.xy(a);
                Some(self.at(px.clamp(ix0, ix1), py.clamp(iy0, iy1)))
            }
            Some(list) => super::nearest_to(
                self,
                a,
                list.iter().copied().filter(|&n| {
                    let (px, py) = self.xy(n);
                    (ix0..=ix1).contains(&px) && (iy0..=iy1).contains(&py)
                }),
            ),
        }
    }
    fn meeting_candidates(
        &self,
        legs: Legs,
        allowed: Option<&[NodeId]>,
        k: usize,
        out: &mut Vec<NodeId>,
    ) {
        if allowed.is_some() {
            // Fall back to the generic scan over the allowed list.
            return super::scan_meeting_candidates(self, legs, allowed, k, out);
        }
        let Legs { a, b, c, d } = legs;
        out.clear();
        // The combined detour 2·gap(x, box_r) + 2·gap(x, box_s) is least on the closest points
        // between the two boxes: each box's point nearest the other box, plus the paper's point.
        let (ax0, ax1, ay0, ay1) = self.fbox(a, b);
        let (cx0, cx1, cy0, cy1) = self.fbox(c, d);
        // Point of box `own` closest to box `other`, tie-broken towards `anchor`.
        type Bx = (u32, u32, u32, u32);
        let near = |own: Bx, other: Bx, anchor: NodeId| {
            let (qx, qy) = self.xy(anchor);
            let px = qx.clamp(other.0, other.1).clamp(own.0, own.1);
            let py = qy.clamp(other.2, other.3).clamp(own.2, own.3);
            self.at(px, py)
        };
        let (rb, sb) = ((ax0, ax1, ay0, ay1), (cx0, cx1, cy0, cy1));
        let p1 = near(rb, sb, a);
        let p2 = near(sb, rb, c);
        for p in [p1, p2] {
            if out.len() < k && !out.contains(&p) {
                out.push(p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_distances() {
        let g = GridMap::new(30, 30, 1.0);
        let a = g.node("2,3").unwrap();
        let b = g.node("5,1").unwrap();
        assert_eq!(g.name(a), "2,3");
        assert_eq!(g.dist(a, b), Dist(5.0));
        assert_eq!(g.path(a, b).len(), 6);
        assert!(g.node("31,0").is_none());
        assert!(g.node("a,b").is_none());
    }

    #[test]
    fn first_shared_is_nearest_common_node_to_a() {
        let g = GridMap::new(10, 10, 1.0);
        let (a, b) = (g.at(0, 0), g.at(6, 6));
        let (c, d) = (g.at(3, 8), g.at(3, 2));
        assert_eq!(g.first_shared(Legs { a, b, c, d }, None), Some(g.at(3, 2)));
        let (e, f) = (g.at(8, 0), g.at(9, 2));
        assert_eq!(g.first_shared(Legs { a, b, c: e, d: f }, None), None);
        assert_eq!(g.dist_to_leg(g.at(8, 1), a, b), Dist(2.0));
    }
}
