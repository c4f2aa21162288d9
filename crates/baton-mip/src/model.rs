//! The formulation: a three-index pickup-and-delivery MIP with time windows, capacity and
//! optional items, written as a HiGHS row problem.
//!
//! Columns, for an [`Instance`] with nodes `i`, arcs `(i, j, k)` and items `j`:
//! - `x[i,j,k]` ∈ {0,1}: robot `k` drives from `i` straight to `j` (priced by distance);
//! - `y[j,k]` ∈ {0,1}: robot `k` carries item `j`; `u[j]` ∈ {0,1}: item `j` is rejected
//!   (optional items only);
//! - `T[i]` ∈ [lo, hi]: start time of node `i`'s action; `Q[i]` ∈ [0, C]: load after it;
//!   `o[i]` ∈ [0, N]: its position in its route (MTZ, so zero-length cycles between co-located
//!   nodes cannot form subtours); `L[i]` ≥ 0: lateness of a soft Dropoff.
//!
//! Rows: one route per robot from its Start to its End; flow in = flow out = `y[j,k]` at each
//! item node, so Pickup and Dropoff share their robot; `Σ_k y[j,k] + u[j] = 1`; aboard Dropoffs on
//! their robot's route; `T`, `Q` and `o` propagated along used arcs with big-M terms sized from
//! the windows; Pickup before Dropoff in time and position; capacity per robot;
//! `L ≥ T − due`.
//!
//! The objective is lexicographic, solved in two stages ([`Stage`]): fewest rejected items, then,
//! with that count fixed, least cost (distance, lateness, robots used). Transfer-free, so the
//! transfer price never enters.

use crate::instance::{Instance, NodeKind};
use baton::model::Scenario;
use highs::{Col, RowProblem};
use std::collections::HashMap;

/// Which objective a solve minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The number of rejected items.
    Served,
    /// The cost, with at most this many rejections.
    Cost(usize),
}

/// The built problem and where its columns are.
pub struct Built {
    /// The HiGHS problem.
    pub problem: RowProblem,
    /// The arc column of each [`Instance::arcs`] entry.
    pub x: Vec<Col>,
    /// The rejection column of each task, when optional.
    pub u: Vec<Option<Col>>,
    /// Constant added to the objective (robot fixed costs).
    pub offset: f64,
    t: Vec<Col>,
    o: Vec<Col>,
    q: Vec<Col>,
    late: Vec<Option<Col>>,
    y: HashMap<(usize, usize), Col>,
}

/// Builds the problem of one stage.
pub fn build(sc: &Scenario, inst: &Instance, stage: Stage) -> Built {
    let p = &sc.params;
    let mut pb = RowProblem::default();
    let n = inst.nodes.len();
    let nf = n as f64;
    let kk = inst.k();
    let cost_stage = matches!(stage, Stage::Cost(_));
    let cap_of = |k: usize| f64::from(sc.robots[inst.robots[k].robot].capacity);
    let cmax = (0..kk).map(cap_of).fold(0.0, f64::max);
    let smax = inst
        .nodes
        .iter()
        .map(|nd| nd.load.abs())
        .fold(0.0, f64::max);

    // Arcs.
    let mut offset = 0.0;
    let x: Vec<Col> = inst
        .arcs
        .iter()
        .map(|a| {
            let mut c = if cost_stage {
                p.distance_cost * a.dist
            } else {
                0.0
            };
            let start_to_end = matches!(inst.nodes[a.i].kind, NodeKind::Start(_))
                && matches!(inst.nodes[a.j].kind, NodeKind::End(_));
            if cost_stage && start_to_end {
                c -= p.robot_fixed_cost;
            }
            pb.add_integer_column(c, 0..=1)
        })
        .collect();
    if cost_stage {
        offset = p.robot_fixed_cost * kk as f64;
        // A robot with items aboard has no Start → End arc: it is used whatever the plan.
    }
    let mut out_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut into: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (ai, a) in inst.arcs.iter().enumerate() {
        out_of[a.i].push(ai);
        into[a.j].push(ai);
    }

    // Node columns.
    let t: Vec<Col> = inst
        .nodes
        .iter()
        .map(|nd| pb.add_column(0.0, nd.lo..=nd.hi.max(nd.lo)))
        .collect();
    let o: Vec<Col> = inst
        .nodes
        .iter()
        .map(|nd| match nd.kind {
            NodeKind::Start(_) => pb.add_column(0.0, 0.0..=0.0),
            _ => pb.add_column(0.0, 0.0..=nf),
        })
        .collect();
    let q: Vec<Col> = inst
        .nodes
        .iter()
        .map(|nd| match nd.kind {
            NodeKind::Start(k) => {
                let aboard: f64 = inst.robots[k]
                    .carried
                    .iter()
                    .map(|&m| f64::from(sc.items[m].size))
                    .sum();
                pb.add_column(0.0, aboard..=aboard)
            }
            NodeKind::Aboard(k, _) => pb.add_column(0.0, 0.0..=cap_of(k)),
            _ => pb.add_column(0.0, 0.0..=cmax),
        })
        .collect();
    let late: Vec<Option<Col>> = inst
        .nodes
        .iter()
        .map(|nd| {
            nd.soft_due.map(|_| {
                let c = if cost_stage { p.k_late } else { 0.0 };
                pb.add_column(c, 0.0..)
            })
        })
        .collect();

    // Item assignment.
    let mut y: HashMap<(usize, usize), Col> = HashMap::new();
    let pick_of = |j: usize| 2 * kk + 2 * j;
    for j in 0..inst.tasks.len() {
        for k in 0..kk {
            let touches = [pick_of(j), pick_of(j) + 1].iter().any(|&i| {
                out_of[i].iter().any(|&a| inst.arcs[a].k == k)
                    || into[i].iter().any(|&a| inst.arcs[a].k == k)
            });
            if touches {
                y.insert((j, k), pb.add_integer_column(0.0, 0..=1));
            }
        }
    }
    let u: Vec<Option<Col>> = inst
        .tasks
        .iter()
        .map(|task| {
            task.optional.then(|| {
                let c = if cost_stage { 0.0 } else { 1.0 };
                pb.add_integer_column(c, 0..=1)
            })
        })
        .collect();

    // Routes: out of every Start and into every End exactly once.
    for (i, nd) in inst.nodes.iter().enumerate() {
        match nd.kind {
            NodeKind::Start(_) => pb.add_row(1.0..=1.0, out_of[i].iter().map(|&a| (x[a], 1.0))),
            NodeKind::End(_) => pb.add_row(1.0..=1.0, into[i].iter().map(|&a| (x[a], 1.0))),
            NodeKind::Aboard(..) => {
                pb.add_row(1.0..=1.0, out_of[i].iter().map(|&a| (x[a], 1.0)));
                pb.add_row(1.0..=1.0, into[i].iter().map(|&a| (x[a], 1.0)));
            }
            NodeKind::Pickup(j) | NodeKind::Dropoff(j) => {
                for k in 0..kk {
                    let arcs_k = |v: &[usize]| -> Vec<(Col, f64)> {
                        v.iter()
                            .filter(|&&a| inst.arcs[a].k == k)
                            .map(|&a| (x[a], 1.0))
                            .collect()
                    };
                    let (mut outs, mut ins) = (arcs_k(&out_of[i]), arcs_k(&into[i]));
                    match y.get(&(j, k)) {
                        Some(&yc) => {
                            outs.push((yc, -1.0));
                            ins.push((yc, -1.0));
                            pb.add_row(0.0..=0.0, outs);
                            pb.add_row(0.0..=0.0, ins);
                        }
                        None => debug_assert!(outs.is_empty() && ins.is_empty()),
                    }
                }
            }
        }
    }
    // Each item served once, or rejected.
    for (j, uj) in u.iter().enumerate() {
        let mut row: Vec<(Col, f64)> = (0..kk)
            .filter_map(|k| y.get(&(j, k)))
            .map(|&c| (c, 1.0))
            .collect();
        if let Some(uc) = uj {
            row.push((*uc, 1.0));
        }
        pb.add_row(1.0..=1.0, row);
    }

    // Time, load and position along used arcs.
    let mut pair: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for (ai, a) in inst.arcs.iter().enumerate() {
        let (ni, nj) = (&inst.nodes[a.i], &inst.nodes[a.j]);
        let need = ni.dur + a.tt;
        let m = ni.hi + need - nj.lo;
        if m > 0.0 {
            // T_j ≥ T_i + dur_i + tt − M (1 − x)
            pb.add_row(need - m.., [(t[a.j], 1.0), (t[a.i], -1.0), (x[ai], -m)]);
        }
        if !matches!(nj.kind, NodeKind::End(_)) {
            let mq = cmax + smax;
            pb.add_row(
                nj.load - mq..,
                [(q[a.j], 1.0), (q[a.i], -1.0), (x[ai], -mq)],
            );
        }
        pair.entry((a.i, a.j)).or_default().push(ai);
    }
    // Valid without big-M: a node starts no earlier than its used incoming arc allows from the
    // earliest start of that arc's tail (exactly one incoming arc is used at a visited node).
    for (j, ins) in into.iter().enumerate() {
        if ins.is_empty() || matches!(inst.nodes[j].kind, NodeKind::End(_)) {
            continue;
        }
        let mut row = vec![(t[j], 1.0)];
        for &ai in ins {
            let a = &inst.arcs[ai];
            let ni = &inst.nodes[a.i];
            let reach = ni.lo + ni.dur + a.tt;
            if reach > inst.nodes[j].lo {
                row.push((x[ai], -reach));
            }
        }
        if row.len() > 1 {
            pb.add_row(0.0.., row);
        }
    }
    for ((i, j), arcs) in &pair {
        let mut row = vec![(o[*j], 1.0), (o[*i], -1.0)];
        row.extend(arcs.iter().map(|&a| (x[a], -nf)));
        pb.add_row(1.0 - nf.., row);
    }

    // Pickup before Dropoff; capacity; lateness.
    let vmax = inst
        .robots
        .iter()
        .map(|rv| sc.robots[rv.robot].speed)
        .fold(0.0, f64::max);
    let all_same_cap = (0..kk).all(|k| cap_of(k) == cmax);
    for (j, uj) in u.iter().enumerate() {
        let (pi, di) = (pick_of(j), pick_of(j) + 1);
        let (np, nd) = (&inst.nodes[pi], &inst.nodes[di]);
        // The map's distance: a lower bound on every robot's, zoned or not.
        let drive = baton::map::leg(&*sc.map, np.loc, nd.loc).0 / vmax;
        let need = np.dur + if drive.is_finite() { drive } else { 0.0 };
        let mt = (np.hi + need - nd.lo).max(0.0);
        let mut trow = vec![(t[di], 1.0), (t[pi], -1.0)];
        let mut orow = vec![(o[di], 1.0), (o[pi], -1.0)];
        if let Some(uc) = uj {
            trow.push((*uc, mt));
            orow.push((*uc, nf));
        }
        pb.add_row(need.., trow);
        pb.add_row(1.0.., orow);
        if !all_same_cap {
            for i in [pi, di] {
                let mut row = vec![(q[i], 1.0)];
                for k in 0..kk {
                    if let Some(&yc) = y.get(&(j, k)) {
                        row.push((yc, -cap_of(k)));
                    }
                }
                if let Some(uc) = uj {
                    row.push((*uc, -cmax));
                }
                pb.add_row(..=0.0, row);
            }
        }
    }
    for (i, nd) in inst.nodes.iter().enumerate() {
        if let (Some(due), Some(lc)) = (nd.soft_due, late[i]) {
            pb.add_row(-due.., [(lc, 1.0), (t[i], -1.0)]);
        }
    }
    if let Stage::Cost(max_rejected) = stage {
        let row: Vec<(Col, f64)> = u.iter().flatten().map(|&c| (c, 1.0)).collect();
        if !row.is_empty() {
            pb.add_row(..=max_rejected as f64, row);
        }
    }
    Built {
        problem: pb,
        x,
        u,
        offset,
        t,
        o,
        q,
        late,
        y,
    }
}

/// Column values of the plan given by `routes` (node indices, Start … End, one per robot),
/// timed at the earliest, for HiGHS to start from. `None` when the routes do not fit the
/// model (an arc it pruned, a window missed).
pub fn start_values(
    sc: &Scenario,
    inst: &Instance,
    built: &Built,
    routes: &[Vec<usize>],
) -> Option<Vec<f64>> {
    let mut v = vec![0.0; built.problem.num_cols()];
    for (i, nd) in inst.nodes.iter().enumerate() {
        v[built.t[i].index()] = nd.lo;
    }
    for (j, uc) in built.u.iter().enumerate() {
        if let Some(c) = uc {
            v[c.index()] = 1.0;
        } else if !routes.iter().flatten().any(|&i| i == 2 * inst.k() + 2 * j) {
            return None;
        }
    }
    let arc_of: HashMap<(usize, usize, usize), usize> = inst
        .arcs
        .iter()
        .enumerate()
        .map(|(ai, a)| ((a.i, a.j, a.k), ai))
        .collect();
    for (k, route) in routes.iter().enumerate() {
        let (mut t, mut load) = (inst.nodes[k].lo, 0.0);
        for &m in &inst.robots[k].carried {
            load += f64::from(sc.items[m].size);
        }
        v[built.q[k].index()] = load;
        for (pos, w) in route.windows(2).enumerate() {
            let ai = *arc_of.get(&(w[0], w[1], k))?;
            let a = &inst.arcs[ai];
            let (ni, nj) = (&inst.nodes[a.i], &inst.nodes[a.j]);
            v[built.x[ai].index()] = 1.0;
            t = (t + ni.dur + a.tt).max(nj.lo);
            if t > nj.hi {
                return None;
            }
            load += nj.load;
            v[built.t[a.j].index()] = t;
            v[built.o[a.j].index()] = (pos + 1) as f64;
            v[built.q[a.j].index()] = load.max(0.0);
            if let (Some(due), Some(lc)) = (nj.soft_due, built.late[a.j]) {
                v[lc.index()] = (t - due).max(0.0);
            }
            if let NodeKind::Pickup(j) = nj.kind {
                v[built.y.get(&(j, k))?.index()] = 1.0;
                if let Some(uc) = built.u[j] {
                    v[uc.index()] = 0.0;
                }
            }
        }
    }
    Some(v)
}

/// Each robot's route (node indices from Start to End) read off a solution's arc values.
///
/// # Errors
/// A description when the arcs do not form one simple path per robot from its Start to its End
/// (which a solution within tolerances never gives).
pub fn routes(inst: &Instance, x: &[Col], cols: &[f64]) -> Result<Vec<Vec<usize>>, String> {
    let n = inst.nodes.len();
    let kk = inst.k();
    let mut next: Vec<Vec<Option<usize>>> = vec![vec![None; n]; kk];
    for (ai, a) in inst.arcs.iter().enumerate() {
        if cols[x[ai].index()] > 0.5 {
            if next[a.k][a.i].is_some() {
                return Err(format!("node {} left twice by robot {}", a.i, a.k));
            }
            next[a.k][a.i] = Some(a.j);
        }
    }
    let mut out = Vec::with_capacity(kk);
    let mut seen = vec![false; n];
    for (k, succ) in next.iter().enumerate() {
        let mut route = vec![k];
        let mut cur = k;
        while let Some(j) = succ[cur] {
            if seen[j] {
                return Err(format!("node {j} visited twice"));
            }
            seen[j] = true;
            route.push(j);
            cur = j;
        }
        if !matches!(inst.nodes[cur].kind, NodeKind::End(e) if e == k) {
            return Err(format!(
                "robot {k}'s route stops at node {cur}, not its End"
            ));
        }
        out.push(route);
    }
    Ok(out)
}
