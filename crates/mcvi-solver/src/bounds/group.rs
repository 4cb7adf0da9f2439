//! The group bound: the class told up to a group of a partition, each group's problem bounded on its
//! own, finer grid (see [`GroupBound`]).

use super::GridBound;
use crate::{Error, Result};

/// An admissible upper bound on the label accuracy of any policy, from a relaxation in which the
/// hidden class is revealed up to its group of a fixed partition of the classes.
///
/// # Why it is admissible
/// Let the partition be G_1, ..., G_k. Suppose that before the first step the policy is told which
/// group holds the hidden class. It can ignore that and act as any policy of the original problem;
/// a label outside the group told is wrong anyway. So its best accuracy V^told is at least the
/// original best V, and V^told(b) = Σ_g b(G_g) V_g(b | G_g), where V_g is the best accuracy of the
/// problem with the classes of G_g only and the same readings (rows restricted to the group), and
/// b | G_g the belief restricted to the group and renormalised. Bounding each V_g by a
/// [`GridBound`] over |G_g| classes keeps every term admissible, so
///
/// ```text
/// U(b, n) = Σ_g b(G_g) · U_g(b | G_g, n)        (a group of one class: U_g = r_c)
/// ```
///
/// bounds the value of every policy with n units left.
///
/// # Why it can be tighter
/// The grid bound's error comes from interpolating between the points of its grid, which for many
/// classes is coarse: ten classes at resolution 6 have 5,005 points, and the uniform belief lies
/// among vertices with a sixth of the mass on each of six classes, an easier problem than the prior.
/// A group of 3 or 4 classes affords resolutions of 20-60 for the same work, where interpolation
/// costs little. The relaxation gives away what a policy would learn by telling the groups apart,
/// so the partition should put together the classes that are hardest to tell apart:
/// [`GroupBound::confusable`] groups them by their two-class bounds. Take the smaller of this bound
/// and the grid bound of all classes: both are admissible.
///
/// ```
/// use mcvi_solver::bounds::GroupBound;
/// // Four classes; one reading splits {0, 1} from {2, 3}, the other tells the classes within each
/// // half apart 70% of the time.
/// let halves = vec![vec![0.9, 0.1], vec![0.9, 0.1], vec![0.1, 0.9], vec![0.1, 0.9]];
/// let within = vec![vec![0.7, 0.3], vec![0.3, 0.7], vec![0.7, 0.3], vec![0.3, 0.7]];
/// let readings = [halves, within];
/// let groups = GroupBound::new(10.0, 4, &readings, &[1, 1], true, 1.0, 2, &[vec![0, 1], vec![2, 3]], 1e6).unwrap();
/// let uniform = [0.25; 4];
/// // Told the half, the best is one reading of `within` (it informs once): 7.0. Not told, a policy
/// // spends one of its two readings on `halves` and does worse; the bound is above it.
/// let u = groups.value(2, &uniform);
/// assert!((u - 7.0).abs() < 1e-9, "{u}");
/// // Told the class itself (groups of one), the bound is the reward.
/// let singles = GroupBound::new(10.0, 4, &readings, &[1, 1], true, 1.0, 2, &[vec![0], vec![1], vec![2], vec![3]], 1e6).unwrap();
/// assert_eq!(singles.value(2, &uniform), 10.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct GroupBound {
    reward: f64,
    classes: usize,
    /// The groups and the grid bound of each (none for a group of one class).
    groups: Vec<(Vec<usize>, Option<GridBound>)>,
}

impl GroupBound {
    /// The bound for reward `reward`, `classes` classes, readings `readings` (each a table
    /// `reading[class][symbol]`) of integer costs `costs` in a budget of `budget` units (as
    /// [`GridBound::with_costs`]; `distinct` and `discount` as there), and the partition `groups`.
    /// Each group's grid gets the finest resolution whose build costs at most `work` interpolations
    /// ([`GridBound::resolution_for`]).
    ///
    /// # Errors
    /// [`Error::InvalidModel`] when `groups` is not a partition of `0..classes` (a class missing, out
    /// of range or in two groups, or an empty group), and as [`GridBound::with_costs`].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        reward: f64,
        classes: usize,
        readings: &[Vec<Vec<f64>>],
        costs: &[usize],
        distinct: bool,
        discount: f64,
        budget: usize,
        groups: &[Vec<usize>],
        work: f64,
    ) -> Result<Self> {
        let invalid = |reason: String| Err(Error::InvalidModel { reason });
        let mut owner = vec![None; classes];
        for (g, group) in groups.iter().enumerate() {
            if group.is_empty() {
                return invalid(format!("group {g} of the group bound is empty"));
            }
            for &c in group {
                match owner.get(c) {
                    None => return invalid(format!("group {g} names class {c}, but there are {classes} classes")),
                    Some(Some(h)) => return invalid(format!("class {c} is in groups {h} and {g}")),
                    Some(None) => owner[c] = Some(g),
                }
            }
        }
        if let Some(c) = owner.iter().position(Option::is_none) {
            return invalid(format!("class {c} is in no group of the group bound"));
        }
        if let Some(r) = readings.iter().position(|t| t.len() != classes) {
            return invalid(format!("reading {r} needs one row per class ({classes})"));
        }
        let symbols = readings.iter().flat_map(|t| t.first()).map(Vec::len).max().unwrap_or(1);
        let mut built = Vec::with_capacity(groups.len());
        for group in groups {
            if group.len() == 1 {
                built.push((group.clone(), None));
                continue;
            }
            let rows: Vec<Vec<Vec<f64>>> =
                readings.iter().map(|t| group.iter().map(|&c| t[c].clone()).collect()).collect();
            let m = GridBound::resolution_for(group.len(), rows.len(), symbols, budget, work);
            let grid = GridBound::with_costs(reward, group.len(), &rows, costs, distinct, discount, budget, m)?;
            built.push((group.clone(), Some(grid)));
        }
        Ok(GroupBound { reward, classes, groups: built })
    }

    /// [`GroupBound::new`] with a partition into groups of at most `size` classes that are hard to
    /// tell apart: each group starts from the remaining pair with the lowest two-class bound at even
    /// odds (a [`GridBound`] over the pair, built for `work / 100` interpolations: it only ranks) and grows by the
    /// remaining class whose pair bounds with the group's members sum lowest.
    ///
    /// ```
    /// use mcvi_solver::bounds::GroupBound;
    /// // Classes 0 and 2 look alike, as do 1 and 3; the reading tells the pairs apart.
    /// let reading = vec![vec![0.9, 0.1], vec![0.1, 0.9], vec![0.85, 0.15], vec![0.15, 0.85]];
    /// let b = GroupBound::confusable(10.0, 4, &[reading], &[1], true, 1.0, 3, 2, 1e5).unwrap();
    /// assert_eq!(b.groups(), vec![&[0, 2][..], &[1, 3][..]]);
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for a `size` of 0, and as [`GroupBound::new`].
    #[allow(clippy::too_many_arguments)]
    pub fn confusable(
        reward: f64,
        classes: usize,
        readings: &[Vec<Vec<f64>>],
        costs: &[usize],
        distinct: bool,
        discount: f64,
        budget: usize,
        size: usize,
        work: f64,
    ) -> Result<Self> {
        if size == 0 {
            return Err(Error::InvalidModel { reason: "a group bound needs groups of at least one class".into() });
        }
        if let Some(r) = readings.iter().position(|t| t.len() != classes) {
            return Err(Error::InvalidModel { reason: format!("reading {r} needs one row per class ({classes})") });
        }
        let symbols = readings.iter().flat_map(|t| t.first()).map(Vec::len).max().unwrap_or(1);
        let m = GridBound::resolution_for(2, readings.len(), symbols, budget, work / 100.0);
        let mut pair = vec![vec![reward; classes]; classes];
        if size > 1 {
            for i in 0..classes {
                for j in i + 1..classes {
                    let rows: Vec<Vec<Vec<f64>>> = readings.iter().map(|t| vec![t[i].clone(), t[j].clone()]).collect();
                    let grid = GridBound::with_costs(reward, 2, &rows, costs, distinct, discount, budget, m)?;
                    pair[i][j] = grid.value(budget, &[0.5, 0.5]);
                    pair[j][i] = pair[i][j];
                }
            }
        }
        let mut left: Vec<usize> = (0..classes).collect();
        let mut groups: Vec<Vec<usize>> = Vec::new();
        while !left.is_empty() {
            // The remaining pair hardest to tell apart (the first such pair on ties).
            let mut seed: Option<(f64, usize, usize)> = None;
            for (a, &i) in left.iter().enumerate() {
                for &j in &left[a + 1..] {
                    if seed.is_none_or(|(v, _, _)| pair[i][j] < v) {
                        seed = Some((pair[i][j], i, j));
                    }
                }
            }
            let mut group = match seed {
                Some((_, i, j)) if size > 1 => vec![i, j],
                _ => vec![left[0]],
            };
            left.retain(|c| !group.contains(c));
            while group.len() < size && !left.is_empty() {
                let score = |c: usize| group.iter().map(|&x| pair[x][c]).sum::<f64>();
                let mut best = 0;
                for p in 1..left.len() {
                    if score(left[p]) < score(left[best]) {
                        best = p;
                    }
                }
                group.push(left.remove(best));
            }
            group.sort_unstable();
            groups.push(group);
        }
        Self::new(reward, classes, readings, costs, distinct, discount, budget, &groups, work)
    }

    /// The groups, in order.
    pub fn groups(&self) -> Vec<&[usize]> {
        self.groups.iter().map(|(g, _)| g.as_slice()).collect()
    }

    /// The number of classes.
    pub fn classes(&self) -> usize {
        self.classes
    }

    /// U(b, n): the bound at hidden belief `b` (length [`GroupBound::classes`], normalised here) with
    /// `n` units left.
    pub fn value(&self, n: usize, b: &[f64]) -> f64 {
        let z: f64 = b.iter().take(self.classes).map(|x| x.max(0.0)).sum();
        if !(z > 0.0 && z.is_finite()) {
            return self.reward;
        }
        let mut total = 0.0;
        let mut part = Vec::new();
        for (group, grid) in &self.groups {
            part.clear();
            part.extend(group.iter().map(|&c| b.get(c).copied().unwrap_or(0.0).max(0.0)));
            let mass: f64 = part.iter().sum();
            if mass <= 0.0 {
                continue;
            }
            total += match grid {
                None => mass * self.reward,
                Some(grid) => mass * grid.value(n, &part),
            };
        }
        (total / z).min(self.reward)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn random_readings(classes: usize, readings: usize, symbols: usize, raw: &[f64]) -> Vec<Vec<Vec<f64>>> {
        let mut it = raw.iter().cycle();
        (0..readings)
            .map(|_| {
                (0..classes)
                    .map(|_| {
                        let row: Vec<f64> = (0..symbols).map(|_| 0.05 + it.next().unwrap()).collect();
                        let z: f64 = row.iter().sum();
                        row.into_iter().map(|x| x / z).collect()
                    })
                    .collect()
            })
            .collect()
    }

    /// The exact best accuracy of the relaxed problem (fresh draws of any reading, no travel) by
    /// enumerating every policy's belief tree.
    fn exact(readings: &[Vec<Vec<f64>>], b: &[f64], n: usize) -> f64 {
        let now = b.iter().copied().fold(0.0, f64::max);
        if n == 0 {
            return now;
        }
        let mut best = now;
        for t in readings {
            let mut q = 0.0;
            for o in 0..t[0].len() {
                let a: Vec<f64> = b.iter().zip(t).map(|(x, row)| x * row[o]).collect();
                let z: f64 = a.iter().sum();
                if z > 0.0 {
                    q += z * exact(readings, &a.iter().map(|x| x / z).collect::<Vec<_>>(), n - 1);
                }
            }
            best = best.max(q);
        }
        best
    }

    #[test]
    fn refuses_what_is_not_a_partition() {
        let r = vec![vec![vec![0.5, 0.5]; 3]];
        let new = |g: &[Vec<usize>]| GroupBound::new(1.0, 3, &r, &[1], false, 1.0, 2, g, 1e4).unwrap_err().to_string();
        assert!(new(&[vec![0, 1]]).contains("class 2 is in no group"));
        assert!(new(&[vec![0, 1], vec![1, 2]]).contains("class 1 is in groups 0 and 1"));
        assert!(new(&[vec![0, 1, 2], vec![]]).contains("group 1 of the group bound is empty"));
        assert!(new(&[vec![0, 1, 5]]).contains("names class 5"));
        let e = GroupBound::confusable(1.0, 3, &r, &[1], false, 1.0, 2, 0, 1e4).unwrap_err().to_string();
        assert!(e.contains("at least one class"), "{e}");
    }

    #[test]
    fn one_group_of_everything_is_the_grid_bound() {
        let r = random_readings(3, 2, 3, &[0.3, 0.9, 0.1, 0.5, 0.7, 0.2, 0.8]);
        let g = GroupBound::new(10.0, 3, &r, &[1, 1], false, 1.0, 3, &[vec![0, 1, 2]], 1e5).unwrap();
        let m = GridBound::resolution_for(3, 2, 3, 3, 1e5);
        let grid = GridBound::new(10.0, 3, &r, false, 1.0, 3, m).unwrap();
        for b in [[0.2, 0.3, 0.5], [1.0 / 3.0; 3], [0.9, 0.05, 0.05]] {
            assert!((g.value(3, &b) - grid.value(3, &b)).abs() < 1e-12);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Above the exact optimum of the relaxed problem for every partition, belief and number of
        /// readings left, and never above the reward.
        #[test]
        fn admissible(raw in proptest::collection::vec(0.0f64..1.0, 24), w in proptest::collection::vec(0.01f64..1.0, 4),
                      n in 0usize..3, split in 0usize..3) {
            let r = random_readings(4, 2, 3, &raw);
            let z: f64 = w.iter().sum();
            let b: Vec<f64> = w.iter().map(|x| x / z).collect();
            let partition = [vec![vec![0, 1], vec![2, 3]], vec![vec![0, 2, 3], vec![1]], vec![vec![0], vec![1], vec![2], vec![3]]];
            let g = GroupBound::new(1.0, 4, &r, &[1, 1], false, 1.0, 2, &partition[split], 1e5).unwrap();
            let u = g.value(n, &b);
            let v = exact(&r, &b, n);
            prop_assert!(u >= v - 1e-9, "bound {u} below the optimum {v}");
            prop_assert!(u <= 1.0 + 1e-12);
        }
    }
}
