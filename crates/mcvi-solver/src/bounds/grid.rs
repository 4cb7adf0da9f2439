//! The grid bound: value iteration on a regular grid of the class simplex for the relaxed problem in
//! which every reading is always within reach (see [`GridBound`]).

use rayon::prelude::*;

use super::ReadingsBound;
use crate::{Error, Result};

/// An admissible upper bound on the label accuracy of any policy with at most n more readings,
/// computed by value iteration on the Freudenthal grid of the class simplex (Lovejoy 1991,
/// "Computationally feasible bounds for partially observed Markov decision processes").
///
/// # The relaxed problem
/// The hidden class c has belief b. At each of at most n steps the policy may take *any* reading r
/// of the model, again and again, each drawing a fresh symbol from p(o | c, r); then it labels. Its
/// best accuracy V_n(b) satisfies
///
/// ```text
/// V_0(b) = max_c b(c)
/// V_n(b) = max(V_0(b), γ max_r Σ_o p(o | b, r) V_{n-1}(b^{r,o}))      p(o | b, r) = Σ_c b(c) p(o | c, r)
/// ```
///
/// with γ the discount: label now, or take one more reading and decide again one step later (with
/// γ = 1 the first term never wins, since reading never lowers the Bayes accuracy). Every policy of
/// a recognition model with the same readings is a policy of this relaxed problem: travel budgets,
/// reachability and the rule that a repeated reading returns the same value only take choices away.
/// So r_c · V_n(b) bounds the value of every policy with at most n readings left (penalties, moves
/// and the steps they take only lower it).
///
/// # The grid
/// V_n is convex in b (a maximum of linear functions of the unnormalised belief). Let m be the
/// resolution; the grid points are the beliefs whose entries are multiples of 1/m. Any belief lies in
/// one simplex of Freudenthal's triangulation of that grid and is the convex combination
/// b = Σ_k λ_k g_k of its vertices; convexity gives V_n(b) ≤ Σ_k λ_k V_n(g_k). Given upper values
/// U_{n-1}(g) ≥ V_{n-1}(g) at the grid points, the interpolation Ũ_{n-1}(b) = Σ_k λ_k U_{n-1}(g_k)
/// bounds V_{n-1} everywhere, and
///
/// ```text
/// U_n(g) = max(V_0(g), γ max_r Σ_o p(o | g, r) Ũ_{n-1}(g^{r,o}))     (U_0 = V_0 exactly)
/// ```
///
/// bounds V_n at the grid points; by induction every level is admissible. The grid has
/// C(m + M - 1, M - 1) points for M classes; [`GridBound::resolution_for`] picks the finest
/// resolution within a work budget. Building costs points × readings × symbols × n interpolations,
/// run in parallel over the grid points (the result does not depend on the thread count).
///
/// The [`ReadingsBound`] of the same readings is admissible for the same problem, so the backups
/// use the smaller of the two at every successor, and [`GridBound::value`] returns the smaller of
/// the two: the grid is the tighter at broad beliefs, the readings bound at concentrated ones. With
/// `distinct` (each reading informs at most once, as the paper's real instances do) the readings
/// bound is the distinct one, and the grid's levels then bound that problem: by induction, a level
/// above every V_{n-1}(b, readings used) for every set of readings used stays above after the backup,
/// since both bounds ignore which readings were used.
///
/// The bound relaxes travel, so it is loose where travel is what binds; it is tight where the
/// readings are what binds and the beliefs are near grid points.
///
/// ```
/// use mcvi_solver::bounds::GridBound;
/// // Two classes, one reading that tells them apart 80% of the time.
/// let reading = vec![vec![0.8, 0.2], vec![0.2, 0.8]];
/// let bound = GridBound::new(10.0, 2, &[reading.clone()], false, 1.0, 3, 8).unwrap();
/// // Nothing read yet: the prior's larger mass.
/// assert!((bound.value(0, &[0.5, 0.5]) - 5.0).abs() < 1e-12);
/// // One reading: exactly 8.0 (the grid point 1/2 is on the grid).
/// assert!((bound.value(1, &[0.5, 0.5]) - 8.0).abs() < 1e-9);
/// // Three fresh readings with a majority vote reach 8.96; the bound is above and below 10.
/// let u = bound.value(3, &[0.5, 0.5]);
/// assert!(u >= 8.96 - 1e-9 && u < 10.0, "{u}");
/// // At γ = 0.5 no reading is worth its step: labelling now, 5.0, is the bound.
/// let impatient = GridBound::new(10.0, 2, &[reading], false, 0.5, 3, 8).unwrap();
/// assert!((impatient.value(3, &[0.5, 0.5]) - 5.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct GridBound {
    reward: f64,
    classes: usize,
    resolution: usize,
    /// `levels[n - 1][rank]`: U_n at the grid point of that rank, for n = 1..=max readings.
    levels: Vec<Vec<f64>>,
    ranker: Ranker,
    readings: ReadingsBound,
    /// The cheapest reading's cost: `units / cheapest` readings fit in `units`.
    cheapest: usize,
}

impl GridBound {
    /// The bound for a label reward `reward`, `classes` classes, the readings `readings` (each a table
    /// `reading[class][symbol]` of p(symbol | class)), `distinct` whether each reading informs at
    /// most once (see [`ReadingsBound::new`]), the model's discount `discount` in (0, 1], up to
    /// `max_readings` readings left, on the grid of resolution `resolution`. Every reading costs one
    /// unit; [`GridBound::with_costs`] for readings of different costs.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for no class, a reward that is not finite and non-negative, a reading
    /// without a row per class or with rows of unequal length or entries that are not probabilities,
    /// a discount outside (0, 1], a resolution of 0, or a grid of more than 2^24 points.
    pub fn new(
        reward: f64,
        classes: usize,
        readings: &[Vec<Vec<f64>>],
        distinct: bool,
        discount: f64,
        max_readings: usize,
        resolution: usize,
    ) -> Result<Self> {
        let costs = vec![1; readings.len()];
        Self::with_costs(reward, classes, readings, &costs, distinct, discount, max_readings, resolution)
    }

    /// [`GridBound::new`] for readings of integer costs `costs` (one per reading, each at least 1) in
    /// a budget of `budget` units: the levels are the units left, and a reading of cost c backs up
    /// from the level c units lower (readings that cost more than the units left are not offered).
    /// This relaxes every budget but this one (and travel); the readings bound inside uses the most
    /// readings the units allow, `units / (cheapest cost)`.
    ///
    /// ```
    /// use mcvi_solver::bounds::GridBound;
    /// let sharp = vec![vec![0.95, 0.05], vec![0.05, 0.95]];
    /// let blunt = vec![vec![0.6, 0.4], vec![0.4, 0.6]];
    /// // The sharp reading costs 4 units, the blunt one 1; with 3 units only blunt readings fit.
    /// let costly = GridBound::with_costs(10.0, 2, &[sharp.clone(), blunt.clone()], &[4, 1], false, 1.0, 3, 16).unwrap();
    /// let free = GridBound::new(10.0, 2, &[sharp, blunt], false, 1.0, 3, 16).unwrap();
    /// assert!(costly.value(3, &[0.5, 0.5]) < 7.0 && free.value(3, &[0.5, 0.5]) > 9.5);
    /// ```
    ///
    /// # Errors
    /// As [`GridBound::new`], and for a cost of 0 or a cost list of the wrong length.
    #[allow(clippy::too_many_arguments)]
    pub fn with_costs(
        reward: f64,
        classes: usize,
        readings: &[Vec<Vec<f64>>],
        costs: &[usize],
        distinct: bool,
        discount: f64,
        budget: usize,
        resolution: usize,
    ) -> Result<Self> {
        let invalid = |reason: String| Err(Error::InvalidModel { reason });
        if classes == 0 || !(reward.is_finite() && reward >= 0.0) {
            return invalid(format!("a grid bound for {classes} classes and reward {reward}"));
        }
        if !(discount > 0.0 && discount <= 1.0) {
            return invalid(format!("a grid bound for discount {discount} (must be in (0, 1])"));
        }
        if resolution == 0 {
            return invalid("a grid bound needs a resolution of at least 1".into());
        }
        if costs.len() != readings.len() || costs.contains(&0) {
            return invalid(format!(
                "a grid bound needs one cost of at least 1 per reading ({} readings, costs {costs:?})",
                readings.len()
            ));
        }
        let points = grid_points(classes, resolution);
        if points > 1 << 24 {
            return invalid(format!(
                "a grid of resolution {resolution} over {classes} classes has {points} points (at most {})",
                1 << 24
            ));
        }
        // Per reading, its cost and the columns p(o | ·, r) of its symbols, without exact duplicates
        // and without readings that tell no class from another (they change no belief).
        let mut columns: Vec<(usize, Vec<Vec<f64>>)> = Vec::new();
        for (r, table) in readings.iter().enumerate() {
            if table.len() != classes || table.iter().any(|row| row.len() != table[0].len()) {
                return invalid(format!("reading {r} needs one row per class ({classes}) of equal length"));
            }
            if table.iter().flatten().any(|p| !(p.is_finite() && *p >= 0.0)) {
                return invalid(format!("reading {r} has an entry that is not a probability"));
            }
            let symbols = table[0].len();
            let cols: Vec<Vec<f64>> = (0..symbols).map(|o| table.iter().map(|row| row[o]).collect()).collect();
            let informative = cols.iter().any(|col| col.iter().any(|p| (p - col[0]).abs() > 1e-15));
            let entry = (costs[r], cols);
            if informative && !columns.contains(&entry) {
                columns.push(entry);
            }
        }
        let cheapest = columns.iter().map(|c| c.0).min().unwrap_or(1);
        let pairwise = ReadingsBound::new(1.0, classes, readings, distinct)?;
        let ranker = Ranker::new(classes, resolution);
        let beliefs: Vec<Vec<f64>> = (0..points).map(|rank| ranker.belief(rank)).collect();
        let mut levels: Vec<Vec<f64>> = Vec::with_capacity(budget);
        for units in 1..=budget {
            let done = &levels;
            let level: Vec<f64> = beliefs
                .par_iter()
                .map_init(
                    || (vec![0.0; classes], Scratch::new(classes)),
                    |(a, scratch), g| {
                        let now = g.iter().copied().fold(0.0, f64::max);
                        let mut best = 0.0f64;
                        for (cost, cols) in columns.iter().filter(|c| c.0 <= units) {
                            let left = units - cost;
                            let mut q = 0.0;
                            for col in cols {
                                let mut z = 0.0;
                                for ((x, p), b) in a.iter_mut().zip(col).zip(g) {
                                    *x = b * p;
                                    z += *x;
                                }
                                if z <= 0.0 {
                                    continue;
                                }
                                q += if left == 0 {
                                    a.iter().copied().fold(0.0, f64::max)
                                } else {
                                    let grid = z * ranker.interpolate(a, z, &done[left - 1], scratch);
                                    grid.min(pairwise.value_unnormalised(left / cheapest, a, z))
                                };
                            }
                            best = best.max(q);
                        }
                        now.max(discount * best).min(1.0)
                    },
                )
                .collect();
            levels.push(level);
        }
        Ok(GridBound { reward, classes, resolution, levels, ranker, readings: pairwise, cheapest })
    }

    /// The finest resolution whose grid over `classes` classes costs at most `work` interpolations to
    /// build for `readings` readings of `symbols` symbols each and `max_readings` levels (at least 1).
    pub fn resolution_for(classes: usize, readings: usize, symbols: usize, max_readings: usize, work: f64) -> usize {
        let per_point = (readings * symbols * max_readings.max(1)) as f64;
        let mut m = 1;
        while m < 64 && grid_points(classes, m + 1) as f64 * per_point <= work && grid_points(classes, m + 1) <= 1 << 22
        {
            m += 1;
        }
        m
    }

    /// The number of classes.
    pub fn classes(&self) -> usize {
        self.classes
    }

    /// The grid's resolution m.
    pub fn resolution(&self) -> usize {
        self.resolution
    }

    /// The number of grid points.
    pub fn points(&self) -> usize {
        self.ranker.points
    }

    /// The most readings left the bound was built for; beyond it [`GridBound::value`] is the reward.
    pub fn max_readings(&self) -> usize {
        self.levels.len()
    }

    /// r_c · min(U_n(b), readings bound): the bound at hidden belief `b` (length
    /// [`GridBound::classes`], normalised here) with `n` units left (readings, when every reading
    /// costs one unit). Above [`GridBound::max_readings`] it is the readings bound alone.
    pub fn value(&self, n: usize, b: &[f64]) -> f64 {
        let z: f64 = b.iter().take(self.classes).map(|x| x.max(0.0)).sum();
        if !(z > 0.0 && z.is_finite()) {
            return self.reward;
        }
        if n == 0 {
            return self.reward * b.iter().take(self.classes).copied().fold(0.0, f64::max) / z;
        }
        let mut a = vec![0.0; self.classes];
        for (x, y) in a.iter_mut().zip(b) {
            *x = y.max(0.0);
        }
        let pairwise = self.readings.value_unnormalised(n / self.cheapest, &a, z) / z;
        match self.levels.get(n - 1) {
            None => self.reward * pairwise,
            Some(u) => {
                let mut scratch = Scratch::new(self.classes);
                self.reward * self.ranker.interpolate(&a, z, u, &mut scratch).min(pairwise).min(1.0)
            }
        }
    }
}

/// Work space of one interpolation.
struct Scratch {
    x: Vec<f64>,
    base: Vec<i64>,
    order: Vec<usize>,
    counts: Vec<usize>,
}

impl Scratch {
    fn new(classes: usize) -> Self {
        Scratch {
            x: vec![0.0; classes],
            base: vec![0; classes],
            order: (0..classes).collect(),
            counts: vec![0; classes],
        }
    }
}

/// The number of compositions of `m` into `k` parts, C(m + k - 1, k - 1), saturating.
fn grid_points(k: usize, m: usize) -> usize {
    let mut c: u128 = 1;
    for i in 1..k as u128 {
        c = c * (m as u128 + i) / i;
        if c > u64::MAX as u128 {
            return usize::MAX;
        }
    }
    usize::try_from(c).unwrap_or(usize::MAX)
}

/// Ranks the grid points (compositions of m into M parts) in lexicographic order.
#[derive(Debug, Clone, PartialEq)]
struct Ranker {
    classes: usize,
    resolution: usize,
    points: usize,
    /// `count[k][s]`: compositions of s into k parts.
    count: Vec<Vec<usize>>,
}

impl Ranker {
    fn new(classes: usize, resolution: usize) -> Self {
        let count = (0..=classes)
            .map(|k| (0..=resolution).map(|s| if k == 0 { usize::from(s == 0) } else { grid_points(k, s) }).collect())
            .collect();
        Ranker { classes, resolution, points: grid_points(classes, resolution), count }
    }

    fn rank(&self, counts: &[usize]) -> usize {
        let mut rank = 0;
        let mut left = self.resolution;
        for (i, &c) in counts.iter().enumerate().take(self.classes - 1) {
            let parts = self.classes - i - 1;
            for v in 0..c {
                rank += self.count[parts][left - v];
            }
            left -= c;
        }
        rank
    }

    fn belief(&self, mut rank: usize) -> Vec<f64> {
        let mut b = vec![0.0; self.classes];
        let mut left = self.resolution;
        for (i, x) in b.iter_mut().enumerate().take(self.classes - 1) {
            let parts = self.classes - i - 1;
            let mut v = 0;
            while rank >= self.count[parts][left - v] {
                rank -= self.count[parts][left - v];
                v += 1;
            }
            *x = v as f64 / self.resolution as f64;
            left -= v;
        }
        b[self.classes - 1] = left as f64 / self.resolution as f64;
        b
    }

    /// Σ_k λ_k u(g_k) over the vertices of the Freudenthal simplex holding the belief a / z.
    fn interpolate(&self, a: &[f64], z: f64, u: &[f64], s: &mut Scratch) -> f64 {
        let (nc, m) = (self.classes, self.resolution as f64);
        // x_i = m Σ_{j ≥ i} b_j (x_0 = m), its floor and fractional part.
        let mut tail = 0.0;
        for i in (0..nc).rev() {
            tail += a[i] / z;
            s.x[i] = if i == 0 { m } else { (m * tail).clamp(0.0, m) };
        }
        for i in 0..nc {
            let f = s.x[i].floor();
            s.base[i] = f as i64;
            s.x[i] -= f;
        }
        s.x[0] = 0.0;
        // Monotone floors: m = v_0 ≥ v_1 ≥ ... (rounding can break it only at ties).
        for i in 1..nc {
            if s.base[i] > s.base[i - 1] {
                s.base[i] = s.base[i - 1];
                s.x[i] = 0.0;
            }
            if s.base[i] == s.base[i - 1] && s.x[i] > s.x[i - 1] {
                s.x[i] = s.x[i - 1];
            }
        }
        for (k, o) in s.order.iter_mut().enumerate() {
            *o = k;
        }
        let d = &s.x;
        s.order.sort_by(|&p, &q| d[q].total_cmp(&d[p]).then(p.cmp(&q)));
        let mut value = 0.0;
        let mut previous = 1.0;
        // Vertex k adds one to the coordinates of the k largest fractional parts; its weight is
        // d_(k) - d_(k+1) (d_(0) = 1, and d_(M) = 0: the first coordinate has no fractional part).
        for k in 0..=nc {
            let next = if k < nc { s.x[s.order[k]] } else { 0.0 };
            let weight = previous - next;
            if k > 0 {
                s.base[s.order[k - 1]] += 1;
            }
            if weight > 1e-15 {
                for i in 0..nc {
                    let hi = s.base[i];
                    let lo = if i + 1 < nc { s.base[i + 1] } else { 0 };
                    s.counts[i] = (hi - lo).max(0) as usize;
                }
                value += weight * u[self.rank(&s.counts)];
            }
            previous = next;
            if k == nc {
                break;
            }
        }
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The exact V_n of the relaxed problem by recursion (small cases only).
    fn exact(n: usize, b: &[f64], readings: &[Vec<Vec<f64>>]) -> f64 {
        exact_discounted(n, b, readings, 1.0)
    }

    /// The exact discounted V_n by recursion.
    fn exact_discounted(n: usize, b: &[f64], readings: &[Vec<Vec<f64>>], gamma: f64) -> f64 {
        let now = b.iter().copied().fold(0.0, f64::max);
        if n == 0 {
            return now;
        }
        let mut best = 0.0f64;
        for t in readings {
            let mut q = 0.0;
            for o in 0..t[0].len() {
                let a: Vec<f64> = b.iter().zip(t).map(|(x, row)| x * row[o]).collect();
                let z: f64 = a.iter().sum();
                if z > 0.0 {
                    let post: Vec<f64> = a.iter().map(|x| x / z).collect();
                    q += z * exact_discounted(n - 1, &post, readings, gamma);
                }
            }
            best = best.max(q);
        }
        now.max(gamma * best)
    }

    #[test]
    fn ranks_and_beliefs_agree() {
        let r = Ranker::new(4, 5);
        assert_eq!(r.points, 56);
        for rank in 0..r.points {
            let b = r.belief(rank);
            let counts: Vec<usize> = b.iter().map(|x| (x * 5.0).round() as usize).collect();
            assert_eq!(r.rank(&counts), rank);
            assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn interpolation_reproduces_linear_functions() {
        // A linear function of the belief is reproduced exactly by barycentric interpolation.
        let r = Ranker::new(3, 4);
        let w = [0.3, -1.0, 2.0];
        let u: Vec<f64> = (0..r.points).map(|k| r.belief(k).iter().zip(&w).map(|(b, w)| b * w).sum()).collect();
        let mut s = Scratch::new(3);
        for b in [[0.2, 0.3, 0.5], [1.0, 0.0, 0.0], [0.05, 0.9, 0.05], [0.333, 0.333, 0.334]] {
            let v = r.interpolate(&b, 1.0, &u, &mut s);
            let want: f64 = b.iter().zip(&w).map(|(b, w)| b * w).sum();
            assert!((v - want).abs() < 1e-9, "{v} vs {want} at {b:?}");
        }
    }

    #[test]
    fn bad_input_is_refused() {
        let t = vec![vec![0.5, 0.5], vec![0.5, 0.5]];
        assert!(GridBound::new(1.0, 0, &[], false, 1.0, 1, 2).is_err());
        assert!(GridBound::new(f64::INFINITY, 2, std::slice::from_ref(&t), false, 1.0, 1, 2).is_err());
        assert!(GridBound::new(1.0, 2, std::slice::from_ref(&t), false, 1.0, 1, 0).is_err());
        assert!(GridBound::new(1.0, 3, &[t], false, 1.0, 1, 2).is_err());
        assert!(GridBound::new(1.0, 2, &[vec![vec![f64::NAN, 1.0], vec![0.5, 0.5]]], false, 1.0, 1, 2).is_err());
        assert!(GridBound::new(1.0, 30, &[], false, 1.0, 1, 40).is_err());
        assert!(GridBound::new(1.0, 2, &[], false, 0.0, 1, 2).is_err());
        assert!(GridBound::new(1.0, 2, &[], false, 1.5, 1, 2).is_err());
    }

    proptest! {
        #[test]
        fn the_bound_is_above_the_relaxed_optimum(
            raw in proptest::collection::vec(0.01f64..1.0, 2 * 3 * 3),
            prior in proptest::collection::vec(0.01f64..1.0, 3),
            n in 0usize..4,
            m in 1usize..7,
            gamma in prop_oneof![Just(1.0), 0.5f64..1.0],
        ) {
            // Two readings of three symbols for three classes.
            let readings: Vec<Vec<Vec<f64>>> = (0..2).map(|r| (0..3).map(|c| {
                let row = &raw[(r * 3 + c) * 3..(r * 3 + c) * 3 + 3];
                let total: f64 = row.iter().sum();
                row.iter().map(|x| x / total).collect()
            }).collect()).collect();
            let total: f64 = prior.iter().sum();
            let b: Vec<f64> = prior.iter().map(|x| x / total).collect();
            let bound = GridBound::new(1.0, 3, &readings, false, gamma, 3, m).unwrap();
            let u = bound.value(n, &b);
            let v = exact_discounted(n, &b, &readings, gamma);
            prop_assert!(u >= v - 1e-9, "U = {} below V = {} (n {}, m {})", u, v, n, m);
            prop_assert!(u <= 1.0 + 1e-12);
            // Above the levels built, the readings bound alone.
            let pairwise = ReadingsBound::new(1.0, 3, &readings, false).unwrap();
            prop_assert!((bound.value(4, &b) - pairwise.value(4, &b)).abs() < 1e-12);
        }
    }

    /// The exact value with integer reading costs in a budget of `units`, by recursion.
    fn exact_with_costs(units: usize, b: &[f64], readings: &[Vec<Vec<f64>>], costs: &[usize]) -> f64 {
        let mut best = b.iter().copied().fold(0.0, f64::max);
        for (t, &c) in readings.iter().zip(costs) {
            if c > units {
                continue;
            }
            let mut q = 0.0;
            for o in 0..t[0].len() {
                let a: Vec<f64> = b.iter().zip(t).map(|(x, row)| x * row[o]).collect();
                let z: f64 = a.iter().sum();
                if z > 0.0 {
                    let post: Vec<f64> = a.iter().map(|x| x / z).collect();
                    q += z * exact_with_costs(units - c, &post, readings, costs);
                }
            }
            best = best.max(q);
        }
        best
    }

    proptest! {
        #[test]
        fn the_costed_bound_is_above_the_costed_optimum(
            raw in proptest::collection::vec(0.01f64..1.0, 2 * 3 * 3),
            prior in proptest::collection::vec(0.01f64..1.0, 3),
            costs in proptest::collection::vec(1usize..4, 2),
            units in 0usize..5,
            m in 1usize..7,
        ) {
            let readings: Vec<Vec<Vec<f64>>> = (0..2).map(|r| (0..3).map(|c| {
                let row = &raw[(r * 3 + c) * 3..(r * 3 + c) * 3 + 3];
                let total: f64 = row.iter().sum();
                row.iter().map(|x| x / total).collect()
            }).collect()).collect();
            let total: f64 = prior.iter().sum();
            let b: Vec<f64> = prior.iter().map(|x| x / total).collect();
            let bound = GridBound::with_costs(1.0, 3, &readings, &costs, false, 1.0, 4, m).unwrap();
            let v = exact_with_costs(units, &b, &readings, &costs);
            prop_assert!(bound.value(units, &b) >= v - 1e-9, "U {} below V {}", bound.value(units, &b), v);
        }
    }

    #[test]
    fn unit_costs_are_the_plain_bound_and_bad_costs_are_refused() {
        let readings = vec![vec![vec![0.7, 0.3], vec![0.2, 0.8]], vec![vec![0.6, 0.4], vec![0.5, 0.5]]];
        let plain = GridBound::new(1.0, 2, &readings, false, 1.0, 3, 8).unwrap();
        let costed = GridBound::with_costs(1.0, 2, &readings, &[1, 1], false, 1.0, 3, 8).unwrap();
        assert_eq!(plain, costed);
        assert!(GridBound::with_costs(1.0, 2, &readings, &[1, 0], false, 1.0, 3, 8).is_err());
        assert!(GridBound::with_costs(1.0, 2, &readings, &[1], false, 1.0, 3, 8).is_err());
    }

    #[test]
    fn the_grid_tightens_with_resolution_and_meets_the_optimum_at_grid_points() {
        let readings = vec![vec![vec![0.7, 0.2, 0.1], vec![0.2, 0.6, 0.2], vec![0.1, 0.3, 0.6]]];
        let b = [0.5, 0.25, 0.25];
        let coarse = GridBound::new(1.0, 3, &readings, false, 1.0, 2, 2).unwrap().value(2, &b);
        let fine = GridBound::new(1.0, 3, &readings, false, 1.0, 2, 16).unwrap().value(2, &b);
        let v = exact(2, &b, &readings);
        assert!(fine <= coarse + 1e-12 && fine >= v - 1e-12, "coarse {coarse} fine {fine} exact {v}");
        // One reading at a grid point: the backup is exact.
        let one = GridBound::new(1.0, 3, &readings, false, 1.0, 1, 4).unwrap().value(1, &b);
        assert!((one - exact(1, &b, &readings)).abs() < 1e-12);
    }
}
