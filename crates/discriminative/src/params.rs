//! Solver choice and training settings, with LIBLINEAR's defaults.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The training algorithm. Each variant is one LIBLINEAR solver (`-s` option of its `train`),
/// solving the same optimisation problem with the same stopping rule, so the two can be
/// compared like for like.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Solver {
    /// L2-regularised L2-loss (squared hinge) SVM, dual coordinate descent with shrinking
    /// (Hsieh et al., ICML 2008). LIBLINEAR `-s 1`, its default. One-vs-rest.
    L2LossSvmDual,
    /// L2-regularised L2-loss SVM, primal trust-region Newton with conjugate gradients (Lin, Weng
    /// and Keerthi, JMLR 9, 2008; Hsia, Zhu and Lin's line-search variant, as LIBLINEAR 2.50), from
    /// w = 0. LIBLINEAR `-s 2`; same objective as [`Solver::L2LossSvmDual`]. One-vs-rest. `eps` is
    /// the relative gradient tolerance: stop at `|∇f(w)| <= eps * max(min(n_pos, n_neg), 1) / n *
    /// |∇f(0)|` (LIBLINEAR's default 0.01). Faster than the dual where the data has few
    /// dimensions for its samples and the dual would reach its cap (nearly separable data).
    L2LossSvmPrimal,
    /// L2-regularised L1-loss (hinge) SVM, dual coordinate descent with shrinking (Hsieh et
    /// al. 2008). LIBLINEAR `-s 3`. One-vs-rest.
    L1LossSvmDual,
    /// L2-regularised logistic regression, dual coordinate descent with an inner Newton
    /// step per coordinate (Yu, Huang and Lin, Machine Learning 85, 2011). LIBLINEAR `-s 7`.
    /// One-vs-rest. The only solver whose model gives probabilities.
    LogisticDual,
    /// Crammer-Singer multi-class SVM, dual coordinate descent over the per-sample blocks of
    /// dual variables (Keerthi et al., KDD 2008). LIBLINEAR `-s 4`. One joint problem.
    CrammerSinger,
}

impl Solver {
    /// LIBLINEAR's `-s` number for this solver.
    ///
    /// ```
    /// assert_eq!(discriminative::Solver::L2LossSvmDual.liblinear_id(), 1);
    /// ```
    pub fn liblinear_id(self) -> u8 {
        match self {
            Solver::L2LossSvmDual => 1,
            Solver::L2LossSvmPrimal => 2,
            Solver::L1LossSvmDual => 3,
            Solver::LogisticDual => 7,
            Solver::CrammerSinger => 4,
        }
    }

    /// The solver for a LIBLINEAR `-s` number, if we have it.
    ///
    /// ```
    /// use discriminative::Solver;
    /// assert_eq!(Solver::from_liblinear_id(4), Some(Solver::CrammerSinger));
    /// assert_eq!(Solver::from_liblinear_id(0), None);
    /// ```
    pub fn from_liblinear_id(id: u8) -> Option<Self> {
        [
            Solver::L2LossSvmDual,
            Solver::L2LossSvmPrimal,
            Solver::L1LossSvmDual,
            Solver::LogisticDual,
            Solver::CrammerSinger,
        ]
        .into_iter()
        .find(|s| s.liblinear_id() == id)
    }

    /// A short human-readable name.
    pub fn name(self) -> &'static str {
        match self {
            Solver::L2LossSvmDual => "L2-loss SVM (dual)",
            Solver::L2LossSvmPrimal => "L2-loss SVM (primal)",
            Solver::L1LossSvmDual => "L1-loss SVM (dual)",
            Solver::LogisticDual => "logistic regression (dual)",
            Solver::CrammerSinger => "Crammer-Singer SVM",
        }
    }

    /// LIBLINEAR 2.50's outer-iteration cap for this solver: 300 for the one-vs-rest dual
    /// solvers, 100000 for Crammer-Singer, 1000 Newton iterations for the primal solver.
    pub fn default_max_iter(self) -> usize {
        match self {
            Solver::CrammerSinger => 100_000,
            Solver::L2LossSvmPrimal => 1000,
            _ => 300,
        }
    }

    /// LIBLINEAR's default `-e` for this solver: 0.01 for the primal solver, 0.1 for the dual ones.
    ///
    /// ```
    /// use discriminative::Solver;
    /// assert_eq!(Solver::L2LossSvmPrimal.default_eps(), 0.01);
    /// assert_eq!(Solver::L2LossSvmDual.default_eps(), 0.1);
    /// ```
    pub fn default_eps(self) -> f64 {
        match self {
            Solver::L2LossSvmPrimal => 0.01,
            _ => 0.1,
        }
    }
}

/// Training settings. [`TrainParams::new`] gives LIBLINEAR's defaults: `C = 1`, `eps = 0.1`
/// (the default of all its dual solvers), no bias (`-B -1`), unit class weights, and its
/// iteration caps.
///
/// ```
/// use discriminative::{Solver, TrainParams};
/// let p = TrainParams::new(Solver::L2LossSvmDual).with_c(10.0).with_bias(1.0);
/// assert_eq!(p.c, 10.0);
/// assert!(p.check().is_ok());
/// assert!(TrainParams::new(Solver::L2LossSvmDual).with_c(-1.0).check().is_err());
/// ```
///
/// Deserialisation runs [`TrainParams::check`], so settings read from a file are in their
/// domains (the fields stay public: code that sets them directly is checked when training).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawTrainParams")]
pub struct TrainParams {
    /// The algorithm.
    pub solver: Solver,
    /// The cost `C > 0` of the loss term (LIBLINEAR `-c`).
    pub c: f64,
    /// Stopping tolerance `eps > 0` (LIBLINEAR `-e`); its meaning per solver is documented
    /// beside each solver.
    pub eps: f64,
    /// Cap on outer iterations (passes over the data); hitting it is reported in the
    /// [`crate::TrainReport`], not an error.
    pub max_iter: usize,
    /// `Some(b)` appends the constant feature `b >= 0` to every vector, whose weight is the
    /// bias (LIBLINEAR `-B b`; it is regularised like every other weight). `None` is `-B -1`.
    pub bias: Option<f64>,
    /// Per-class multipliers of `C` (LIBLINEAR `-wi`); empty means all ones. Otherwise one
    /// positive entry per class. In one-vs-rest, class `k`'s own samples get `C * w_k` and the
    /// rest get `C`, as in LIBLINEAR; in Crammer-Singer sample `i` gets `C * w_{y_i}`.
    pub class_weights: Vec<f64>,
    /// When the dual solver of [`Solver::L2LossSvmDual`] or [`Solver::LogisticDual`] reaches
    /// `max_iter`, continue from its iterate with the primal Newton method on the same problem,
    /// to the tolerance `0.1 * eps * max(min(n_pos, n_neg), 1) / n`, as LIBLINEAR 2.50 does
    /// (switching `-s 1` to `-s 2`, `-s 7` to `-s 0`). Default `true`. With `false` the
    /// solver stops at the cap. Either way the report says the cap was reached.
    #[serde(default = "default_true")]
    pub primal_fallback: bool,
}

fn default_true() -> bool {
    true
}

/// The serialised fields of [`TrainParams`], before [`TrainParams::check`].
#[derive(Deserialize)]
struct RawTrainParams {
    solver: Solver,
    c: f64,
    eps: f64,
    max_iter: usize,
    bias: Option<f64>,
    class_weights: Vec<f64>,
    #[serde(default = "default_true")]
    primal_fallback: bool,
}

impl TryFrom<RawTrainParams> for TrainParams {
    type Error = Error;
    fn try_from(r: RawTrainParams) -> Result<Self> {
        let p = TrainParams {
            solver: r.solver,
            c: r.c,
            eps: r.eps,
            max_iter: r.max_iter,
            bias: r.bias,
            class_weights: r.class_weights,
            primal_fallback: r.primal_fallback,
        };
        p.check()?;
        Ok(p)
    }
}

impl TrainParams {
    /// LIBLINEAR's defaults for `solver`.
    pub fn new(solver: Solver) -> Self {
        Self {
            solver,
            c: 1.0,
            eps: solver.default_eps(),
            max_iter: solver.default_max_iter(),
            bias: None,
            class_weights: Vec::new(),
            primal_fallback: true,
        }
    }

    /// Set `C`.
    pub fn with_c(mut self, c: f64) -> Self {
        self.c = c;
        self
    }

    /// Set the stopping tolerance.
    pub fn with_eps(mut self, eps: f64) -> Self {
        self.eps = eps;
        self
    }

    /// Set the iteration cap.
    pub fn with_max_iter(mut self, max_iter: usize) -> Self {
        self.max_iter = max_iter;
        self
    }

    /// Append the constant feature `bias` (LIBLINEAR `-B bias`).
    pub fn with_bias(mut self, bias: f64) -> Self {
        self.bias = Some(bias);
        self
    }

    /// Set per-class weights of `C`.
    pub fn with_class_weights(mut self, weights: Vec<f64>) -> Self {
        self.class_weights = weights;
        self
    }

    /// Switch the primal Newton fallback on or off (see [`TrainParams::primal_fallback`]).
    pub fn with_primal_fallback(mut self, on: bool) -> Self {
        self.primal_fallback = on;
        self
    }

    /// Check the parameter domains (the class-weight count is checked against the data when
    /// training).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive or non-finite `C`, `eps` or class
    /// weight, a negative or non-finite bias (or one whose square overflows), or `max_iter == 0`.
    pub fn check(&self) -> Result<()> {
        let positive = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidParameter { name, value, reason: "must be finite and > 0" })
            }
        };
        positive("C", self.c)?;
        positive("eps", self.eps)?;
        if self.max_iter == 0 {
            return Err(Error::InvalidParameter { name: "max_iter", value: 0.0, reason: "must be >= 1" });
        }
        if let Some(b) = self.bias
            && !((b * b).is_finite() && b >= 0.0)
        {
            return Err(Error::InvalidParameter {
                name: "bias",
                value: b,
                reason: "must be finite, >= 0 and with a finite square (use None for no bias)",
            });
        }
        for &w in &self.class_weights {
            positive("class weight", w)?;
        }
        Ok(())
    }
}
