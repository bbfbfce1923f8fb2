//! The frame-to-frame association engine shared by [`crate::CentroidTracker`] and
//! [`crate::ShapeTracker`]: candidate bookkeeping (frame t−1, optional t−2 and coasting tracks),
//! the four association rules, and id issuing.
//!
//! Spec §1.9 (DEFAULT and the authors' port), §2.8 (DEFAULT), §6 items 11–12.

use ndarray::ArrayView2;
use rocktrack_assign::linear_sum_assignment;
use rocktrack_core::{Detection, Point, ShapeDescriptor, TrackId};

/// What the engine remembers of one track: its last observed detection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Entry {
    /// Track id.
    pub id: TrackId,
    /// The position compared by the spatial cost or gate.
    pub point: Point,
    /// The area compared by the area-ratio gate.
    pub area: f64,
    /// The shape compared by the shape cost.
    pub shape: Option<ShapeDescriptor>,
    /// Frames since the track was last observed (0 = observed in frame t−1).
    pub missed: usize,
}

/// How current detections are associated with candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Rule {
    /// Each current detection takes its nearest admissible candidate; no exclusivity.
    Nearest,
    /// Each current detection picks its nearest admissible candidate; when several pick the same
    /// one the closest keeps it and the others stay unmatched (not re-matched).
    NearestExclusive,
    /// One-to-one, pairs taken in increasing cost, ties by (current index, candidate index).
    Greedy,
    /// One-to-one, maximum number of admissible pairs, then minimum total cost.
    Optimal,
}

/// Per-frame scratch buffers, kept between frames so steady-state tracking does not allocate
/// (except inside the linear-sum-assignment solver).
#[derive(Debug, Default)]
struct Scratch {
    pairs: Vec<(f64, usize, usize)>,
    taken: Vec<bool>,
    best: Vec<Option<(f64, usize)>>,
    row_pos: Vec<usize>,
    col_pos: Vec<usize>,
    rows: Vec<usize>,
    cols: Vec<usize>,
    matrix: Vec<f64>,
    near: Vec<usize>,
}

/// Tracker state: at most the candidates of frame t−1 (plus coasting tracks) and, with the
/// fallback, the detections of frame t−2. Memory is bounded by the detections of the last
/// `max(2, max_missed + 1)` frames, whatever the sequence length.
#[derive(Debug)]
pub(crate) struct Engine {
    next_id: u64,
    /// Spatial gate radius in pixels (`+∞`: none). When finite, candidate pairs farther apart
    /// are never admissible, and a grid of cells this wide pre-selects the candidates near each
    /// detection (exactly those that can pass the gate, in index order, so results are the
    /// same as comparing every pair).
    gate_px: f64,
    /// Candidate pairs from which the grid is used ([`Near::MIN_PAIRS`]; tests compare with
    /// `usize::MAX`, every pair).
    grid_min_pairs: usize,
    fallback_t2: bool,
    max_missed: usize,
    prev: Vec<Entry>,
    prev2: Vec<Entry>,
    next: Vec<Entry>,
    matched: Vec<Option<usize>>,
    matched2: Vec<Option<usize>>,
    cur_active: Vec<bool>,
    cand_active: Vec<bool>,
    ids: Vec<TrackId>,
    scratch: Scratch,
}

impl Engine {
    pub(crate) fn new(fallback_t2: bool, max_missed: usize) -> Self {
        Self {
            next_id: 0,
            gate_px: f64::INFINITY,
            grid_min_pairs: Near::MIN_PAIRS,
            fallback_t2,
            max_missed,
            prev: Vec::new(),
            prev2: Vec::new(),
            next: Vec::new(),
            matched: Vec::new(),
            matched2: Vec::new(),
            cur_active: Vec::new(),
            cand_active: Vec::new(),
            ids: Vec::new(),
            scratch: Scratch::default(),
        }
    }

    /// Sets the spatial gate used for candidate pre-selection (see the field's docs). The cost
    /// function must itself refuse pairs beyond it.
    pub(crate) fn with_gate(mut self, gate_px: f64) -> Self {
        self.gate_px = gate_px;
        self
    }

    /// Sets the number of candidate pairs from which the grid pre-selection is used (tests:
    /// `usize::MAX` compares every pair).
    #[cfg(test)]
    pub(crate) fn set_grid_min_pairs(&mut self, n: usize) {
        self.grid_min_pairs = n;
    }

    /// Issues a fresh id (for a detection kept out of association).
    pub(crate) fn issue(&mut self) -> TrackId {
        let id = TrackId(self.next_id);
        self.next_id += 1;
        id
    }

    /// Forgets every track; the id counter keeps counting.
    pub(crate) fn reset(&mut self) {
        self.prev.clear();
        self.prev2.clear();
    }

    /// Number of ids issued so far (the next fresh id).
    pub(crate) fn n_issued(&self) -> u64 {
        self.next_id
    }

    /// Number of tracks that can still be continued in the next frame.
    pub(crate) fn n_live(&self) -> usize {
        self.prev.len()
    }

    /// Associates `dets` with the remembered tracks, sets every `track_id`, and updates the state.
    ///
    /// `cost(det, entry)` is `Some(c)` for an admissible pair (`c` finite, `≥ 0`), `None`
    /// otherwise; `entry_of(det, id)` is what to remember of a detection.
    pub(crate) fn step<C, E>(
        &mut self,
        rule: Rule,
        mut dets: Vec<Detection>,
        cost: C,
        entry_of: E,
    ) -> Vec<Detection>
    where
        C: Fn(&Detection, &Entry) -> Option<f64>,
        E: Fn(&Detection, TrackId) -> Entry,
    {
        let gate = self.gate_px;
        // The point of a detection is what its entry would remember.
        let point_of = |d: &Detection| entry_of(d, TrackId(0)).point;
        let points: Vec<Point> = if gate.is_finite() && gate > 0.0 {
            dets.iter().map(point_of).collect()
        } else {
            Vec::new()
        };
        let n = dets.len();
        let cost = |d: &Detection, e: &Entry| {
            // Non-finite costs are never admissible; `+ 0.0` turns −0 into +0 so that
            // `total_cmp` orders equal costs as equal.
            cost(d, e).filter(|c| c.is_finite()).map(|c| c + 0.0)
        };

        // Stage 1: frame t−1 (and coasting tracks).
        reset_to(&mut self.matched, n, None);
        reset_to(&mut self.cur_active, n, true);
        reset_to(&mut self.cand_active, self.prev.len(), true);
        assign(
            rule,
            &dets,
            &self.cur_active,
            &self.prev,
            &self.cand_active,
            &cost,
            &Near::new(gate, &points, &self.prev, self.grid_min_pairs),
            &mut self.scratch,
            &mut self.matched,
        );
        for (det, m) in dets.iter_mut().zip(&self.matched) {
            det.track_id = m.map(|j| self.prev[j].id);
        }

        // Stage 2 (authors' port): unmatched detections against frame t−2, excluding ids
        // already taken in this frame.
        if self.fallback_t2 && !self.prev2.is_empty() && self.matched.iter().any(Option::is_none) {
            self.ids.clear();
            self.ids.extend(dets.iter().filter_map(|d| d.track_id));
            self.ids.sort_unstable();
            for (active, m) in self.cur_active.iter_mut().zip(&self.matched) {
                *active = m.is_none();
            }
            self.cand_active.clear();
            self.cand_active.extend(
                self.prev2
                    .iter()
                    .map(|e| self.ids.binary_search(&e.id).is_err()),
            );
            reset_to(&mut self.matched2, n, None);
            assign(
                rule,
                &dets,
                &self.cur_active,
                &self.prev2,
                &self.cand_active,
                &cost,
                &Near::new(gate, &points, &self.prev2, self.grid_min_pairs),
                &mut self.scratch,
                &mut self.matched2,
            );
            for (det, m) in dets.iter_mut().zip(&self.matched2) {
                if let Some(j) = *m {
                    det.track_id = Some(self.prev2[j].id);
                }
            }
        }

        // Births: fresh ids in increasing detection index.
        for det in dets.iter_mut() {
            if det.track_id.is_none() {
                det.track_id = Some(TrackId(self.next_id));
                self.next_id += 1;
            }
        }

        // New state.
        if self.fallback_t2 {
            self.prev2.clear();
            self.prev2
                .extend(self.prev.iter().filter(|e| e.missed == 0).copied());
        }
        self.next.clear();
        for det in &dets {
            // Invariant: every detection received an id above.
            let id = det.track_id.unwrap_or(TrackId(u64::MAX));
            self.next.push(entry_of(det, id));
        }
        if self.max_missed > 0 {
            self.ids.clear();
            self.ids.extend(dets.iter().filter_map(|d| d.track_id));
            self.ids.sort_unstable();
            for e in &self.prev {
                if e.missed < self.max_missed && self.ids.binary_search(&e.id).is_err() {
                    self.next.push(Entry {
                        missed: e.missed + 1,
                        ..*e
                    });
                }
            }
        }
        std::mem::swap(&mut self.prev, &mut self.next);
        dets
    }
}

/// Clears `v` and fills it with `n` copies of `value`, keeping its capacity.
fn reset_to<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    v.clear();
    v.resize(n, value);
}

/// Candidate pre-selection: every candidate (no gate, or few pairs), or those in the grid
/// cells (cells `gate` wide) that a disc of radius `gate` (widened by a relative 1e-6 against
/// rounding) around a detection's point touches: a superset of the candidates within `gate`,
/// listed in increasing index, so every rule sees the admissible pairs in the same order as
/// when comparing all pairs (the cost function refuses the others). A disc spanning more than
/// a few cells (huge or non-finite coordinates) falls back to every candidate.
struct Near<'a> {
    points: &'a [Point],
    /// Cell width and the candidate indices of each cell, increasing.
    grid: Option<(f64, CellMap)>,
    n_cands: usize,
}

impl<'a> Near<'a> {
    /// Pairs below which the grid does not pay for itself.
    const MIN_PAIRS: usize = 4096;

    fn new(gate: f64, points: &'a [Point], cands: &[Entry], min_pairs: usize) -> Self {
        let use_grid =
            gate.is_finite() && gate > 0.0 && points.len().saturating_mul(cands.len()) >= min_pairs;
        let grid = use_grid.then(|| {
            let mut map = CellMap::new();
            for (j, e) in cands.iter().enumerate() {
                map.entry(cell_of(e.point, gate)).or_default().push(j);
            }
            (gate, map)
        });
        Self {
            points,
            grid,
            n_cands: cands.len(),
        }
    }

    /// Calls `f` with the indices of the candidates of detection `i`, increasing.
    fn each(&self, i: usize, buf: &mut Vec<usize>, mut f: impl FnMut(usize)) {
        let Some((gate, map)) = &self.grid else {
            return (0..self.n_cands).for_each(f);
        };
        let p = self.points[i];
        let r = gate * (1.0 + 1e-6);
        let lo = cell_of(Point::new(p.x - r, p.y - r), *gate);
        let hi = cell_of(Point::new(p.x + r, p.y + r), *gate);
        let span = |a: i64, b: i64| b.checked_sub(a).filter(|d| (0..=4).contains(d));
        let (Some(_), Some(_)) = (span(lo.0, hi.0), span(lo.1, hi.1)) else {
            return (0..self.n_cands).for_each(f);
        };
        buf.clear();
        for cy in lo.1..=hi.1 {
            for cx in lo.0..=hi.0 {
                if let Some(js) = map.get(&(cx, cy)) {
                    buf.extend_from_slice(js);
                }
            }
        }
        buf.sort_unstable();
        buf.iter().for_each(|&j| f(j));
    }
}

/// Candidate indices by grid cell.
type CellMap = std::collections::HashMap<(i64, i64), Vec<usize>>;

/// The grid cell of `p` for cells `size` wide (`as` saturates, NaN lands in cell 0; such
/// points reach [`Near::each`]'s fallback or have no admissible pair anyway).
fn cell_of(p: Point, size: f64) -> (i64, i64) {
    ((p.x / size).floor() as i64, (p.y / size).floor() as i64)
}

/// Associates the active current detections with the active candidates under `rule`, writing
/// the chosen candidate index of each current detection into `out` (which starts all `None`).
#[allow(clippy::too_many_arguments)]
fn assign<C>(
    rule: Rule,
    cur: &[Detection],
    cur_active: &[bool],
    cands: &[Entry],
    cand_active: &[bool],
    cost: &C,
    near: &Near<'_>,
    s: &mut Scratch,
    out: &mut [Option<usize>],
) where
    C: Fn(&Detection, &Entry) -> Option<f64>,
{
    if cands.is_empty() || cur.is_empty() {
        return;
    }
    match rule {
        Rule::Nearest | Rule::NearestExclusive => {
            nearest(
                cur,
                cur_active,
                cands,
                cand_active,
                cost,
                near,
                out,
                &mut s.best,
                &mut s.near,
            );
            if rule == Rule::NearestExclusive {
                resolve_conflicts(out, &s.best, cands.len(), &mut s.pairs, &mut s.taken);
            }
        }
        Rule::Greedy => {
            collect_pairs(
                cur,
                cur_active,
                cands,
                cand_active,
                cost,
                near,
                &mut s.pairs,
                &mut s.near,
            );
            s.pairs.sort_unstable_by(|a, b| {
                a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2))
            });
            reset_to(&mut s.taken, cands.len(), false);
            for &(_, i, j) in &s.pairs {
                if out[i].is_none() && !s.taken[j] {
                    out[i] = Some(j);
                    s.taken[j] = true;
                }
            }
        }
        Rule::Optimal => {
            collect_pairs(
                cur,
                cur_active,
                cands,
                cand_active,
                cost,
                near,
                &mut s.pairs,
                &mut s.near,
            );
            optimal(s, cur.len(), cands.len(), out);
        }
    }
}

/// For each active current detection, its nearest admissible active candidate (ties: lower
/// candidate index), recorded in `out` and, with its cost, in `best`.
#[allow(clippy::too_many_arguments)]
fn nearest<C>(
    cur: &[Detection],
    cur_active: &[bool],
    cands: &[Entry],
    cand_active: &[bool],
    cost: &C,
    near: &Near<'_>,
    out: &mut [Option<usize>],
    best: &mut Vec<Option<(f64, usize)>>,
    buf: &mut Vec<usize>,
) where
    C: Fn(&Detection, &Entry) -> Option<f64>,
{
    reset_to(best, cur.len(), None);
    for (i, det) in cur.iter().enumerate() {
        if !cur_active[i] {
            continue;
        }
        let mut b: Option<(f64, usize)> = None;
        near.each(i, buf, |j| {
            if !cand_active[j] {
                return;
            }
            if let Some(c) = cost(det, &cands[j])
                && b.is_none_or(|(bc, _)| c < bc)
            {
                b = Some((c, j));
            }
        });
        best[i] = b;
        out[i] = b.map(|(_, j)| j);
    }
}

/// The authors' conflict rule: of the current detections that picked the same candidate, the
/// closest keeps it (ties: lower current index) and the others become unmatched.
fn resolve_conflicts(
    out: &mut [Option<usize>],
    best: &[Option<(f64, usize)>],
    n_cands: usize,
    winners: &mut Vec<(f64, usize, usize)>,
    has_winner: &mut Vec<bool>,
) {
    // `winners[j] = (cost, current index, _)` of candidate j's winner so far.
    winners.clear();
    winners.resize(n_cands, (f64::INFINITY, usize::MAX, 0));
    reset_to(has_winner, n_cands, false);
    for (i, b) in best.iter().enumerate() {
        if let Some((c, j)) = *b
            && (!has_winner[j] || c < winners[j].0)
        {
            winners[j] = (c, i, j);
            has_winner[j] = true;
        }
    }
    for (i, o) in out.iter_mut().enumerate() {
        if let Some(j) = *o
            && winners[j].1 != i
        {
            *o = None;
        }
    }
}

/// Every admissible `(cost, current index, candidate index)` among the active ones, in
/// increasing `(current, candidate)` order.
#[allow(clippy::too_many_arguments)]
fn collect_pairs<C>(
    cur: &[Detection],
    cur_active: &[bool],
    cands: &[Entry],
    cand_active: &[bool],
    cost: &C,
    near: &Near<'_>,
    pairs: &mut Vec<(f64, usize, usize)>,
    buf: &mut Vec<usize>,
) where
    C: Fn(&Detection, &Entry) -> Option<f64>,
{
    pairs.clear();
    for (i, det) in cur.iter().enumerate() {
        if !cur_active[i] {
            continue;
        }
        near.each(i, buf, |j| {
            if cand_active[j]
                && let Some(c) = cost(det, &cands[j])
            {
                pairs.push((c, i, j));
            }
        });
    }
}

/// Optimal one-to-one assignment over the admissible pairs in `s.pairs`.
///
/// The objective is lexicographic: first the **largest number of admissible matches**, then the
/// **smallest total cost** among those matchings. (Minimising total cost alone would be won by
/// the empty matching, since every cost is ≥ 0.)
///
/// Only rows and columns with at least one admissible pair enter the matrix. Inadmissible cells
/// are `+∞`, which [`linear_sum_assignment`] treats as forbidden: it substitutes a prohibitive
/// cost `2·r·(max|c| + 1) + 1` (r = min side), solves, and drops pairs that landed on a
/// forbidden cell, which yields exactly the lexicographic optimum above. The "large constant"
/// pitfall is that a prohibitive cost far above the admissible costs swamps their differences
/// in floating point (the `+ 1` alone does so for costs ≪ 1, e.g. shape distances); therefore
/// the admissible costs are first divided by their maximum, so they lie in `[0, 1]` and the
/// prohibitive cost is at most `4·r + 1`. A prohibitive cost that is too *small* would instead
/// trade a match for a lower total; `2·r·(max + 1) + 1` exceeds any total of admissible costs.
fn optimal(s: &mut Scratch, n_cur: usize, n_cands: usize, out: &mut [Option<usize>]) {
    if s.pairs.is_empty() {
        return;
    }
    const UNUSED: usize = usize::MAX;
    reset_to(&mut s.row_pos, n_cur, UNUSED);
    reset_to(&mut s.col_pos, n_cands, UNUSED);
    s.rows.clear();
    s.cols.clear();
    let mut max_cost = 0.0f64;
    for &(c, i, j) in &s.pairs {
        if s.row_pos[i] == UNUSED {
            s.row_pos[i] = s.rows.len();
            s.rows.push(i);
        }
        if s.col_pos[j] == UNUSED {
            s.col_pos[j] = s.cols.len();
            s.cols.push(j);
        }
        max_cost = max_cost.max(c);
    }
    let (nr, nc) = (s.rows.len(), s.cols.len());
    let scale = if max_cost > 0.0 { 1.0 / max_cost } else { 1.0 };
    reset_to(&mut s.matrix, nr * nc, f64::INFINITY);
    for &(c, i, j) in &s.pairs {
        // `min(1)` guards against the product rounding just above 1.
        s.matrix[s.row_pos[i] * nc + s.col_pos[j]] = (c * scale).min(1.0);
    }
    let Ok(view) = ArrayView2::from_shape((nr, nc), &s.matrix[..]) else {
        // Invariant: the buffer holds exactly nr * nc entries.
        return;
    };
    for (r, k) in linear_sum_assignment(view) {
        out[s.rows[r]] = Some(s.cols[k]);
    }
}

/// Euclidean distance `√(dx² + dy²)`.
///
/// Used instead of [`Point::distance`] (`f64::hypot`, which guards against overflow at a few
/// times the cost): the pairwise distance is the inner loop of every rule. Coordinates are
/// pixels, far from overflow; the two differ by at most an ulp or so.
#[inline]
pub(crate) fn euclidean(a: Point, b: Point) -> f64 {
    let (dx, dy) = (a.x - b.x, a.y - b.y);
    (dx * dx + dy * dy).sqrt()
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;
    use rocktrack_core::BBox;

    use super::*;

    fn det(x: f64, y: f64) -> Detection {
        let bbox = BBox {
            x: x - 1.0,
            y: y - 1.0,
            width: 2.0,
            height: 2.0,
        };
        Detection::new(bbox, Point::new(x, y), 4.0)
    }

    /// Ids of every frame under `rule` with a gate of `gate` px, the grid on (from 0 pairs)
    /// or off (every pair compared).
    fn ids(frames: &[Vec<Detection>], rule: Rule, gate: f64, grid: bool) -> Vec<Vec<u64>> {
        let mut e = Engine::new(rule == Rule::Nearest, 1).with_gate(gate);
        e.set_grid_min_pairs(if grid { 0 } else { usize::MAX });
        let cost = |d: &Detection, en: &Entry| {
            let dist = euclidean(d.centroid, en.point);
            (dist <= gate).then_some(dist)
        };
        let entry_of = |d: &Detection, id: TrackId| Entry {
            id,
            point: d.centroid,
            area: d.area,
            shape: None,
            missed: 0,
        };
        frames
            .iter()
            .map(|f| {
                e.step(rule, f.clone(), cost, entry_of)
                    .iter()
                    .map(|d| d.track_id.map_or(u64::MAX, |t| t.0))
                    .collect()
            })
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// The spatial pre-gate only skips pairs the gate refuses: ids are the same as when
        /// comparing every pair, for every rule, with points on cell borders (multiples of
        /// the gate) and clustered ones alike.
        #[test]
        fn the_grid_gives_the_same_ids_as_every_pair(
            frames in proptest::collection::vec(
                proptest::collection::vec((0u32..40, 0u32..40, 0u32..4), 0..60),
                1..5,
            ),
            gate_tenths in 5u32..80,
        ) {
            let gate = f64::from(gate_tenths) / 10.0;
            let frames: Vec<Vec<Detection>> = frames
                .iter()
                .map(|f| {
                    f.iter()
                        .map(|&(x, y, k)| {
                            // k = 0: exactly on a cell border; else quarter steps.
                            let (x, y) = (f64::from(x), f64::from(y));
                            if k == 0 {
                                det((x / 4.0).floor() * gate, y * gate / 8.0)
                            } else {
                                det(x * 0.25 * f64::from(k), y * 0.5)
                            }
                        })
                        .collect()
                })
                .collect();
            for rule in [Rule::Nearest, Rule::NearestExclusive, Rule::Greedy, Rule::Optimal] {
                prop_assert_eq!(
                    ids(&frames, rule, gate, true),
                    ids(&frames, rule, gate, false),
                    "{:?}", rule
                );
            }
        }
    }

    #[test]
    fn huge_and_non_finite_points_fall_back_or_never_match() {
        let frames = vec![
            vec![det(1e300, 0.0), det(f64::MAX, 1.0), det(5.0, 5.0)],
            vec![det(1e300, 0.0), det(f64::MAX, 1.0), det(5.5, 5.0)],
        ];
        for rule in [
            Rule::Nearest,
            Rule::NearestExclusive,
            Rule::Greedy,
            Rule::Optimal,
        ] {
            assert_eq!(
                ids(&frames, rule, 2.0, true),
                ids(&frames, rule, 2.0, false)
            );
        }
    }
}
