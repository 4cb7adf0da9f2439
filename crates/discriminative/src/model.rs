//! Training ([`LinearModel::fit`]) and the trained linear model.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{Rng, RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::data::Dataset;
use crate::data::check_finite_row;
use crate::error::{Error, Result};
use crate::linalg::dot;
use crate::newton::{PrimalLoss, primal_newton};
use crate::params::{Solver, TrainParams};
use crate::scorer::{Scorer, check_score_lengths};
use crate::solvers::{Design, SolveReport, crammer_singer, logistic_dual, svm_dual};

/// What training did: one [`SolveReport`] per optimisation problem (one per class for
/// one-vs-rest with more than two classes, a single one for two classes or Crammer-Singer).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// The per-problem reports, in class order for one-vs-rest.
    pub problems: Vec<SolveReport>,
}

impl TrainReport {
    /// True if any problem stopped at the iteration cap instead of the tolerance.
    pub fn hit_max_iter(&self) -> bool {
        self.problems.iter().any(|p| p.hit_max_iter)
    }

    /// True if every problem's final weights met a stopping rule (the dual's tolerance, or the
    /// primal Newton fallback's).
    pub fn converged(&self) -> bool {
        self.problems.iter().all(|p| p.converged)
    }

    /// The largest iteration count over the problems.
    pub fn max_iterations(&self) -> usize {
        self.problems.iter().map(|p| p.iterations).max().unwrap_or(0)
    }
}

/// A trained linear multi-class model: class `c` scores `s_c(x) = w_c^T x + b w_{c,b}`.
///
/// With two classes and a one-vs-rest solver, LIBLINEAR trains a single vector `w` (class 0
/// positive); we store `w_0 = w`, `w_1 = -w`, so the scores are `(s, -s)` and the argmax,
/// the probabilities and the margin `s_0 - s_1 = 2s` are consistent with it.
///
/// Invariants: at least two classes, `dim >= 1`, a finite non-negative bias if any, and
/// `n_classes * (dim + 1 with a bias)` finite weights. [`LinearModel::fit`] guarantees them
/// (it refuses to return diverged weights) and deserialisation checks them, so scoring never
/// indexes out of bounds:
///
/// ```
/// use discriminative::LinearModel;
/// let json = r#"{"solver":"L2LossSvmDual","n_classes":2,"dim":3,"bias":null,
///               "weights":[1.0,2.0],"report":{"problems":[]}}"#;
/// let err = serde_json::from_str::<LinearModel>(json).unwrap_err().to_string();
/// assert!(err.contains("expected 6, got 2"), "{err}");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawLinearModel")]
pub struct LinearModel {
    solver: Solver,
    n_classes: usize,
    dim: usize,
    bias: Option<f64>,
    /// Class-major: row `c` is `w_c`, of length `dim` (+1 with a bias).
    weights: Vec<f64>,
    report: TrainReport,
}

/// The serialised fields of a [`LinearModel`], before validation.
#[derive(Deserialize)]
struct RawLinearModel {
    solver: Solver,
    n_classes: usize,
    dim: usize,
    bias: Option<f64>,
    weights: Vec<f64>,
    report: TrainReport,
}

impl TryFrom<RawLinearModel> for LinearModel {
    type Error = Error;
    fn try_from(r: RawLinearModel) -> Result<Self> {
        let m = LinearModel {
            solver: r.solver,
            n_classes: r.n_classes,
            dim: r.dim,
            bias: r.bias,
            weights: r.weights,
            report: r.report,
        };
        m.check()?;
        Ok(m)
    }
}

/// The first row whose squared norm `||[x_i; b]||^2` is not finite, as an error naming the
/// row and its largest entry.
fn check_norms(design: Design<'_>, sq_norm: &[f64]) -> Result<()> {
    let Some(row) = sq_norm.iter().position(|v| !v.is_finite()) else {
        return Ok(());
    };
    let mut x = design.row(row).to_vec();
    x.extend(design.bias);
    let column = (0..x.len()).max_by(|&a, &b| x[a].abs().total_cmp(&x[b].abs())).unwrap_or(0);
    Err(Error::FeatureOverflow { row, column, value: x.get(column).copied().unwrap_or(f64::NAN) })
}

/// Seed of the generator of one-vs-rest problem `k`: fixed per problem, so the result does
/// not depend on how rayon schedules the problems.
fn problem_seed(base: u64, k: usize) -> u64 {
    base ^ (k as u64).wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// One binary one-vs-rest problem with a dual solver, and LIBLINEAR's primal Newton fallback
/// when the dual reaches its cap.
#[allow(clippy::too_many_arguments)]
fn solve_binary<R: Rng + ?Sized>(
    solver: Solver,
    design: Design<'_>,
    y: &[f64],
    c_of: &[f64],
    sq_norm: &[f64],
    params: &TrainParams,
    order: &[usize],
    rng: &mut R,
) -> (Vec<f64>, SolveReport) {
    if solver == Solver::L2LossSvmPrimal {
        // LIBLINEAR's `-s 2` tolerance, from w = 0.
        let l = y.len();
        let pos = y.iter().filter(|&&v| v > 0.0).count();
        let tol = params.eps * (pos.min(l - pos).max(1) as f64) / l as f64;
        let mut w = vec![0.0; design.w_len()];
        let out = primal_newton(design, y, c_of, PrimalLoss::SquaredHinge, tol, params.max_iter, &mut w);
        let rep = SolveReport {
            iterations: out.iterations,
            hit_max_iter: !out.converged,
            violation: out.gradient_ratio,
            dual_objective: f64::NAN,
            newton_iterations: out.iterations,
            converged: out.converged,
        };
        return (w, rep);
    }
    let (mut w, mut rep) = match solver {
        Solver::LogisticDual => logistic_dual(design, y, c_of, sq_norm, params.eps, params.max_iter, order, rng),
        _ => svm_dual(
            design,
            y,
            c_of,
            sq_norm,
            solver == Solver::L1LossSvmDual,
            params.eps,
            params.max_iter,
            order,
            rng,
            None,
        ),
    };
    let loss = match solver {
        Solver::L2LossSvmDual => Some(PrimalLoss::SquaredHinge),
        Solver::LogisticDual => Some(PrimalLoss::Logistic),
        _ => None,
    };
    if let Some(loss) = loss
        && rep.hit_max_iter
        && params.primal_fallback
    {
        // LIBLINEAR's primal tolerance, tightened tenfold because the dual's eps is loose.
        let l = y.len();
        let pos = y.iter().filter(|&&v| v > 0.0).count();
        let tol = 0.1 * params.eps * (pos.min(l - pos).max(1) as f64) / l as f64;
        let out = primal_newton(design, y, c_of, loss, tol, 1000, &mut w);
        rep.newton_iterations = out.iterations;
        rep.converged = out.converged;
    }
    (w, rep)
}

impl LinearModel {
    /// Train on `data` with `params`, drawing one `u64` from `rng` as the base seed of the
    /// coordinate permutations (LIBLINEAR uses the C library's `rand()`).
    ///
    /// Determinism: the same data, parameters and generator state give bit-identical
    /// weights, for any number of threads (each one-vs-rest problem `k` has its own generator
    /// seeded from the base seed and `k`), and for any order of the rows: the solvers start
    /// from a canonical row order (by label, then by the feature values).
    ///
    /// One-vs-rest problems are solved in parallel with rayon.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `params.check()` fails; [`Error::DimensionMismatch`] if
    /// `params.class_weights` is neither empty nor of length `n_classes`;
    /// [`Error::FeatureOverflow`] if a row is so large (about `1e154` and beyond) that its
    /// squared norm overflows, naming the row and the column of its largest value;
    /// [`Error::NonFiniteWeight`] if the solver nevertheless produced a NaN or infinite weight
    /// (never a model that would score NaN).
    ///
    /// ```
    /// use discriminative::{Dataset, LinearModel, Scorer, Solver, TrainParams};
    /// use rand::SeedableRng;
    /// // two well separated classes on a line
    /// let x = vec![-2.0, -1.5, -1.0, 1.0, 1.5, 2.0];
    /// let data = Dataset::new(x, 1, vec![0, 0, 0, 1, 1, 1], 2)?;
    /// let params = TrainParams::new(Solver::L2LossSvmDual).with_bias(1.0);
    /// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(7);
    /// let model = LinearModel::fit(&data, &params, &mut rng)?;
    /// assert_eq!(model.predict(&[-3.0])?, 0);
    /// assert_eq!(model.predict(&[3.0])?, 1);
    /// assert!(!model.report().hit_max_iter());
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn fit<R: Rng + ?Sized>(data: &Dataset, params: &TrainParams, rng: &mut R) -> Result<Self> {
        params.check()?;
        let k = data.n_classes();
        let class_c: Vec<f64> = if params.class_weights.is_empty() {
            vec![params.c; k]
        } else if params.class_weights.len() == k {
            params.class_weights.iter().map(|w| w * params.c).collect()
        } else {
            return Err(Error::DimensionMismatch {
                what: "class weights",
                expected: k,
                got: params.class_weights.len(),
            });
        };
        let design = Design { x: data.features(), dim: data.dim(), bias: params.bias };
        let labels = data.labels();
        let l = data.n_rows();
        let base: u64 = rng.random();
        let mut order: Vec<usize> = (0..l).collect();
        order.sort_by(|&a, &b| {
            labels[a].cmp(&labels[b]).then_with(|| {
                data.row(a)
                    .iter()
                    .zip(data.row(b))
                    .map(|(p, q)| p.total_cmp(q))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
        });
        let sq_norm: Vec<f64> = (0..l).map(|i| design.sq_norm(i)).collect();
        check_norms(design, &sq_norm)?;
        let wl = design.w_len();
        let (weights, problems) = match params.solver {
            Solver::CrammerSinger => {
                let mut r = Xoshiro256PlusPlus::seed_from_u64(problem_seed(base, 0));
                let (w, rep) = crammer_singer(
                    design,
                    labels,
                    k,
                    &class_c,
                    &sq_norm,
                    params.eps,
                    params.max_iter,
                    &order,
                    &mut r,
                    None,
                );
                // feature-major -> class-major
                let mut cm = vec![0.0; k * wl];
                for j in 0..wl {
                    for m in 0..k {
                        cm[m * wl + j] = w[j * k + m];
                    }
                }
                (cm, vec![rep])
            }
            solver => {
                let solve_one = |positive: usize| {
                    let y: Vec<f64> = labels.iter().map(|&c| if c == positive { 1.0 } else { -1.0 }).collect();
                    let c_of: Vec<f64> =
                        labels.iter().map(|&c| if c == positive { class_c[positive] } else { params.c }).collect();
                    let mut r = Xoshiro256PlusPlus::seed_from_u64(problem_seed(base, positive));
                    solve_binary(solver, design, &y, &c_of, &sq_norm, params, &order, &mut r)
                };
                if k == 2 {
                    // LIBLINEAR's binary case: class 0 positive, the negative class gets C
                    // weighted by its own class weight.
                    let y: Vec<f64> = labels.iter().map(|&c| if c == 0 { 1.0 } else { -1.0 }).collect();
                    let c_of: Vec<f64> = labels.iter().map(|&c| class_c[c]).collect();
                    let mut r = Xoshiro256PlusPlus::seed_from_u64(problem_seed(base, 0));
                    let (w, rep) = solve_binary(solver, design, &y, &c_of, &sq_norm, params, &order, &mut r);
                    let mut cm = w.clone();
                    cm.extend(w.iter().map(|v| -v));
                    (cm, vec![rep])
                } else {
                    let results: Vec<(Vec<f64>, SolveReport)> = (0..k).into_par_iter().map(solve_one).collect();
                    let mut cm = Vec::with_capacity(k * wl);
                    let mut reps = Vec::with_capacity(k);
                    for (w, rep) in results {
                        cm.extend_from_slice(&w);
                        reps.push(rep);
                    }
                    (cm, reps)
                }
            }
        };
        let model = Self {
            solver: params.solver,
            n_classes: k,
            dim: data.dim(),
            bias: params.bias,
            weights,
            report: TrainReport { problems },
        };
        model.check_weights()?;
        Ok(model)
    }

    /// Check every invariant (type docs): what deserialisation runs.
    fn check(&self) -> Result<()> {
        if self.n_classes < 2 {
            return Err(Error::SingleClass { n_classes: self.n_classes });
        }
        if self.dim == 0 {
            return Err(Error::Empty { what: "feature vector of a linear model (dim = 0)" });
        }
        if let Some(b) = self.bias
            && !(b.is_finite() && b >= 0.0)
        {
            return Err(Error::InvalidParameter { name: "bias", value: b, reason: "must be finite and >= 0" });
        }
        let wl = self.dim.checked_add(usize::from(self.bias.is_some()));
        let expected = wl.and_then(|wl| wl.checked_mul(self.n_classes)).ok_or(Error::DimensionMismatch {
            what: "weights of a linear model (n_classes * (dim + 1 with a bias))",
            expected: usize::MAX,
            got: self.weights.len(),
        })?;
        if self.weights.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "weights of a linear model (n_classes * (dim + 1 with a bias))",
                expected,
                got: self.weights.len(),
            });
        }
        self.check_weights()
    }

    /// Every weight finite, or [`Error::NonFiniteWeight`] naming the first that is not.
    fn check_weights(&self) -> Result<()> {
        let wl = self.dim + usize::from(self.bias.is_some());
        match self.weights.iter().position(|w| !w.is_finite()) {
            Some(i) => Err(Error::NonFiniteWeight { class: i / wl, index: i % wl, value: self.weights[i] }),
            None => Ok(()),
        }
    }

    /// The solver that trained this model.
    pub fn solver(&self) -> Solver {
        self.solver
    }

    /// The appended bias feature value, if any.
    pub fn bias(&self) -> Option<f64> {
        self.bias
    }

    /// Weight vector of `class`: `dim` feature weights, then the bias weight when a bias is
    /// used.
    ///
    /// # Errors
    /// [`Error::ClassOutOfRange`].
    pub fn weights(&self, class: usize) -> Result<&[f64]> {
        if class >= self.n_classes {
            return Err(Error::ClassOutOfRange { class, n_classes: self.n_classes });
        }
        let wl = self.dim + usize::from(self.bias.is_some());
        Ok(&self.weights[class * wl..(class + 1) * wl])
    }

    /// What training did (iterations, whether the cap was hit, final violation).
    pub fn report(&self) -> &TrainReport {
        &self.report
    }

    /// Class probabilities of a logistic-regression model, as LIBLINEAR computes them:
    /// `p_c = sigma(s_c) / sum_k sigma(s_k)` with `sigma(t) = 1 / (1 + exp(-t))` (for two
    /// classes this is exactly `sigma(s), 1 - sigma(s)`).
    ///
    /// # Errors
    /// [`Error::NotProbabilistic`] for an SVM model; otherwise as [`Scorer::scores`].
    ///
    /// ```
    /// use discriminative::{Dataset, LinearModel, Solver, TrainParams};
    /// use rand::SeedableRng;
    /// let data = Dataset::new(vec![-1.0, -0.5, 0.5, 1.0], 1, vec![0, 0, 1, 1], 2)?;
    /// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
    /// let lr = LinearModel::fit(&data, &TrainParams::new(Solver::LogisticDual), &mut rng)?;
    /// let mut p = [0.0; 2];
    /// lr.probabilities(&[2.0], &mut p)?;
    /// assert!((p[0] + p[1] - 1.0).abs() < 1e-12 && p[1] > 0.5);
    /// # Ok::<(), discriminative::Error>(())
    /// ```
    pub fn probabilities(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        if self.solver != Solver::LogisticDual {
            return Err(Error::NotProbabilistic { solver: self.solver.name() });
        }
        self.scores(x, out)?;
        let mut sum = 0.0;
        for v in out.iter_mut() {
            *v = 1.0 / (1.0 + (-*v).exp());
            sum += *v;
        }
        for v in out.iter_mut() {
            *v /= sum;
        }
        Ok(())
    }
}

impl Scorer for LinearModel {
    fn n_classes(&self) -> usize {
        self.n_classes
    }

    fn dim(&self) -> usize {
        self.dim
    }

    /// `out[c] = w_c^T x (+ b w_{c,b})`. A NaN or infinite feature always makes some score
    /// non-finite (`inf * 0` is NaN), so finiteness is checked on the `n_classes` scores and
    /// the input is scanned only then, to name the offending column; a finite input whose score
    /// overflows is [`Error::NonFiniteScore`].
    fn scores(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        check_score_lengths(self.dim, self.n_classes, x, out)?;
        let wl = self.dim + usize::from(self.bias.is_some());
        for (c, o) in out.iter_mut().enumerate() {
            let w = &self.weights[c * wl..(c + 1) * wl];
            let mut s = dot(&w[..self.dim], x);
            if let Some(b) = self.bias {
                s += b * w[self.dim];
            }
            *o = s;
        }
        if let Some(class) = out.iter().position(|v| !v.is_finite()) {
            check_finite_row(x, 0)?;
            let column = (0..x.len()).max_by(|&a, &b| x[a].abs().total_cmp(&x[b].abs())).unwrap_or(0);
            return Err(Error::NonFiniteScore { class, value: out[class], column, max_abs: x[column] });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(weights: Vec<f64>, bias: Option<f64>) -> RawLinearModel {
        RawLinearModel {
            solver: Solver::L2LossSvmDual,
            n_classes: 2,
            dim: 2,
            bias,
            weights,
            report: TrainReport { problems: Vec::new() },
        }
    }

    /// Formats that can carry NaN (unlike JSON) are caught by the same check.
    #[test]
    fn deserialised_weights_must_be_finite_and_complete() {
        assert!(LinearModel::try_from(raw(vec![1.0, 2.0, -1.0, -2.0], None)).is_ok());
        assert_eq!(
            LinearModel::try_from(raw(vec![1.0, 2.0, f64::NAN, -2.0], None)).unwrap_err().to_string(),
            Error::NonFiniteWeight { class: 1, index: 0, value: f64::NAN }.to_string()
        );
        assert!(matches!(
            LinearModel::try_from(raw(vec![1.0, 2.0, 0.0, -1.0, -2.0, f64::INFINITY], Some(1.0))),
            Err(Error::NonFiniteWeight { class: 1, index: 2, .. })
        ));
        assert!(matches!(
            LinearModel::try_from(raw(vec![1.0; 4], Some(1.0))),
            Err(Error::DimensionMismatch { expected: 6, got: 4, .. })
        ));
        assert!(matches!(
            LinearModel::try_from(raw(vec![1.0; 6], Some(f64::NAN))),
            Err(Error::InvalidParameter { name: "bias", .. })
        ));
        let mut r = raw(vec![1.0; 4], None);
        r.n_classes = 1;
        assert_eq!(LinearModel::try_from(r).unwrap_err(), Error::SingleClass { n_classes: 1 });
        let mut r = raw(vec![], None);
        r.dim = usize::MAX;
        assert!(matches!(LinearModel::try_from(r), Err(Error::DimensionMismatch { .. })));
    }
}
