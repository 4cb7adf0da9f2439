//! The optimisation algorithms, on dense row-major data.
//!
//! Facts (problems, update rules, stopping rules, constants) follow LIBLINEAR 2.50's
//! `linear.cpp` (Fan et al., JMLR 9, 2008) and the papers it cites; the code is our own.
//! A sample is `x_i` with the constant feature `b` appended when a bias is used, so the bias
//! weight is regularised like every other weight, as in LIBLINEAR.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::linalg::{axpy, dot};

/// What one optimisation run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// Outer iterations (passes over the active samples) performed.
    pub iterations: usize,
    /// True when the run stopped because it reached the iteration cap rather than the
    /// tolerance; the weights are then the last iterate.
    pub hit_max_iter: bool,
    /// The solver's optimality measure at the last completed pass (the quantity compared with
    /// `eps`: projected-gradient range for the SVMs, largest |gradient| for logistic
    /// regression, largest gradient range over a sample's block for Crammer-Singer).
    pub violation: f64,
    /// The dual objective at the end of the dual solver (smaller is better; all solvers
    /// minimise their dual).
    pub dual_objective: f64,
    /// Primal Newton steps run after the dual solver reached its cap (LIBLINEAR's switch from
    /// `-s 1` to `-s 2` and from `-s 7` to `-s 0`, see [`crate::TrainParams::primal_fallback`]);
    /// 0 when it did not run.
    pub newton_iterations: usize,
    /// True when the final weights met a stopping rule: the dual's tolerance, or, after the
    /// fallback, the Newton method's.
    pub converged: bool,
}

/// Dense design matrix view with the optional appended bias feature.
#[derive(Clone, Copy)]
pub(crate) struct Design<'a> {
    pub x: &'a [f64],
    pub dim: usize,
    /// The appended constant, or `None`.
    pub bias: Option<f64>,
}

impl Design<'_> {
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.x[i * self.dim..(i + 1) * self.dim]
    }

    /// Length of a weight vector: `dim`, plus one for the bias.
    pub fn w_len(&self) -> usize {
        self.dim + usize::from(self.bias.is_some())
    }

    /// `w^T [x_i; b]`.
    #[inline]
    pub fn dot(&self, i: usize, w: &[f64]) -> f64 {
        let s = dot(self.row(i), &w[..self.dim]);
        match self.bias {
            Some(b) => s + b * w[self.dim],
            None => s,
        }
    }

    /// `w += a [x_i; b]`.
    #[inline]
    pub fn axpy(&self, i: usize, a: f64, w: &mut [f64]) {
        let (head, tail) = w.split_at_mut(self.dim);
        axpy(a, self.row(i), head);
        if let Some(b) = self.bias {
            tail[0] += a * b;
        }
    }

    /// `||[x_i; b]||^2`.
    pub fn sq_norm(&self, i: usize) -> f64 {
        let r = self.row(i);
        dot(r, r) + self.bias.map_or(0.0, |b| b * b)
    }
}

/// The non-zeros of the design rows (bias included as feature `dim`), for the solver whose
/// inner loops are per feature and per class (Crammer-Singer): it skips zeros without a
/// data-dependent branch in the hot loop.
struct Csr {
    start: Vec<usize>,
    idx: Vec<u32>,
    val: Vec<f64>,
}

impl Csr {
    fn new(design: Design<'_>) -> Self {
        let l = design.x.len() / design.dim.max(1);
        let mut start = Vec::with_capacity(l + 1);
        let mut idx = Vec::new();
        let mut val = Vec::new();
        start.push(0);
        for i in 0..l {
            for (j, &v) in design.row(i).iter().enumerate() {
                if v != 0.0 {
                    idx.push(j as u32);
                    val.push(v);
                }
            }
            if let Some(b) = design.bias
                && b != 0.0
            {
                idx.push(design.dim as u32);
                val.push(b);
            }
            start.push(idx.len());
        }
        Self { start, idx, val }
    }

    #[inline]
    fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let (a, b) = (self.start[i], self.start[i + 1]);
        (&self.idx[a..b], &self.val[a..b])
    }
}

/// `sum_t w[idx[t] * k + a] * val[t]`: class `a`'s weights (feature-major storage with `k`
/// classes) against a sparse row, with four independent accumulators.
#[inline]
fn strided_dot(w: &[f64], k: usize, a: usize, idx: &[u32], val: &[f64]) -> f64 {
    let ci = idx.chunks_exact(4);
    let cv = val.chunks_exact(4);
    let (ri, rv) = (ci.remainder(), cv.remainder());
    let (mut s0, mut s1, mut s2, mut s3) = (0.0, 0.0, 0.0, 0.0);
    for (ji, xv) in ci.zip(cv) {
        s0 += w[ji[0] as usize * k + a] * xv[0];
        s1 += w[ji[1] as usize * k + a] * xv[1];
        s2 += w[ji[2] as usize * k + a] * xv[2];
        s3 += w[ji[3] as usize * k + a] * xv[3];
    }
    let mut s = (s0 + s2) + (s1 + s3);
    for (&j, &x) in ri.iter().zip(rv) {
        s += w[j as usize * k + a] * x;
    }
    s
}

/// Fisher-Yates shuffle of the first `n` entries, one draw per position as LIBLINEAR does
/// with `rand()`, but from the caller's seeded generator.
#[inline]
fn shuffle_prefix<R: Rng + ?Sized>(index: &mut [usize], n: usize, rng: &mut R) {
    for i in 0..n.saturating_sub(1) {
        let j = rng.random_range(i..n);
        index.swap(i, j);
    }
}

/// Binary L2-regularised SVM dual by coordinate descent with shrinking
/// (Hsieh, Chang, Lin, Keerthi, Sundararajan, ICML 2008; LIBLINEAR `-s 1` / `-s 3`).
///
/// Dual problem, with `Q_ij = y_i y_j x_i^T x_j` and `w = sum_i alpha_i y_i x_i`:
///
/// ```text
/// min_alpha  f(alpha) = 1/2 alpha^T (Q + D) alpha - e^T alpha,   0 <= alpha_i <= U_i
/// L1 loss: D_ii = 0,          U_i = C_i
/// L2 loss: D_ii = 1 / (2 C_i), U_i = infinity
/// ```
///
/// One coordinate step: `G = y_i w^T x_i - 1 + D_ii alpha_i` is the partial derivative, and
/// the exact one-variable minimiser is `alpha_i <- clip(alpha_i - G / (Q_ii + D_ii), 0, U_i)`
/// (followed by `w += (alpha_i' - alpha_i) y_i x_i`), so `f` never increases. The projected
/// gradient `PG` is `G` except at a bound where the move is infeasible (`min(G, 0)` at 0,
/// `max(G, 0)` at `U_i`). Shrinking: a variable at 0 with `G > max PG of the previous pass`
/// (or at `U_i` with `G < min PG`) is removed from the active set. Stop when
/// `max PG - min PG <= eps` and both `|max PG|, |min PG| <= eps` on the active set; if
/// variables were shrunk, re-activate all and continue (LIBLINEAR's rule).
///
/// `c_of[i]` is `C_i` (class-weighted), `y[i]` is +1 or -1, `sq_norm[i]` is `||x_i||^2`,
/// `order` the canonical start order of the coordinates.
#[allow(clippy::too_many_arguments)]
pub(crate) fn svm_dual<R: Rng + ?Sized>(
    design: Design<'_>,
    y: &[f64],
    c_of: &[f64],
    sq_norm: &[f64],
    l1_loss: bool,
    eps: f64,
    max_iter: usize,
    order: &[usize],
    rng: &mut R,
    mut trace: Option<&mut Vec<f64>>,
) -> (Vec<f64>, SolveReport) {
    let l = y.len();
    let mut w = vec![0.0; design.w_len()];
    let mut alpha = vec![0.0; l];
    let (diag, upper): (Vec<f64>, Vec<f64>) = if l1_loss {
        (vec![0.0; l], c_of.to_vec())
    } else {
        (c_of.iter().map(|c| 0.5 / c).collect(), vec![f64::INFINITY; l])
    };
    let qd: Vec<f64> = (0..l).map(|i| sq_norm[i] + diag[i]).collect();
    let mut index = order.to_vec();
    let mut active = l;
    let mut pg_max_old = f64::INFINITY;
    let mut pg_min_old = f64::NEG_INFINITY;
    let mut iter = 0;
    let mut violation = f64::INFINITY;
    let mut converged = false;
    let objective = |w: &[f64], alpha: &[f64]| {
        // summed in the canonical order, so the value does not depend on the row order
        0.5 * dot(w, w) + order.iter().map(|&i| 0.5 * diag[i] * alpha[i] * alpha[i] - alpha[i]).sum::<f64>()
    };
    while iter < max_iter {
        let mut pg_max_new = f64::NEG_INFINITY;
        let mut pg_min_new = f64::INFINITY;
        shuffle_prefix(&mut index, active, rng);
        let mut s = 0;
        while s < active {
            let i = index[s];
            let yi = y[i];
            let g = yi * design.dot(i, &w) - 1.0 + alpha[i] * diag[i];
            let ub = upper[i];
            let pg = if alpha[i] == 0.0 {
                if g > pg_max_old {
                    active -= 1;
                    index.swap(s, active);
                    continue;
                }
                g.min(0.0)
            } else if alpha[i] == ub {
                if g < pg_min_old {
                    active -= 1;
                    index.swap(s, active);
                    continue;
                }
                g.max(0.0)
            } else {
                g
            };
            pg_max_new = pg_max_new.max(pg);
            pg_min_new = pg_min_new.min(pg);
            if pg.abs() > 1e-12 {
                let old = alpha[i];
                alpha[i] = (old - g / qd[i]).max(0.0).min(ub);
                design.axpy(i, (alpha[i] - old) * yi, &mut w);
            }
            s += 1;
        }
        iter += 1;
        if let Some(t) = trace.as_deref_mut() {
            t.push(objective(&w, &alpha));
        }
        violation = pg_max_new - pg_min_new;
        if pg_max_new - pg_min_new <= eps && pg_max_new.abs() <= eps && pg_min_new.abs() <= eps {
            if active == l {
                converged = true;
                break;
            }
            active = l;
            pg_max_old = f64::INFINITY;
            pg_min_old = f64::NEG_INFINITY;
            continue;
        }
        pg_max_old = if pg_max_new <= 0.0 { f64::INFINITY } else { pg_max_new };
        pg_min_old = if pg_min_new >= 0.0 { f64::NEG_INFINITY } else { pg_min_new };
    }
    let report = SolveReport {
        iterations: iter,
        hit_max_iter: !converged,
        violation,
        dual_objective: objective(&w, &alpha),
        newton_iterations: 0,
        converged,
    };
    (w, report)
}

/// Binary L2-regularised logistic regression, dual coordinate descent
/// (Yu, Huang, Lin, Machine Learning 85:41-75, 2011; LIBLINEAR `-s 7`).
///
/// Primal `min_w 1/2 w^T w + sum_i C_i log(1 + exp(-y_i w^T x_i))`; dual
///
/// ```text
/// min_alpha 1/2 alpha^T Q alpha + sum_i [alpha_i log alpha_i + (C_i - alpha_i) log(C_i - alpha_i)],
///           0 < alpha_i < C_i,     w = sum_i alpha_i y_i x_i.
/// ```
///
/// Each coordinate is minimised by a safeguarded Newton method on the one-variable function
/// `g(z) = z log z + (C - z) log(C - z) + a/2 (z - alpha_old)^2 + b (z - alpha_old)` with
/// `a = ||x_i||^2`, `b = y_i w^T x_i`, written in whichever of `z = alpha_i` or
/// `z = C_i - alpha_i` keeps `z` away from `C_i` (the paper's reformulation that avoids
/// cancellation); a Newton step leaving `(0, C)` is replaced by `z <- 0.1 z`. The inner
/// tolerance starts at 1e-2 and shrinks tenfold (down to `min(1e-8, eps)`) whenever a pass
/// took few Newton steps. Stop when `max_i |g'(alpha_i)| < eps` at the start of a pass's
/// coordinate updates. Starts from `alpha_i = min(0.001 C_i, 1e-8)`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn logistic_dual<R: Rng + ?Sized>(
    design: Design<'_>,
    y: &[f64],
    c_of: &[f64],
    sq_norm: &[f64],
    eps: f64,
    max_iter: usize,
    order: &[usize],
    rng: &mut R,
) -> (Vec<f64>, SolveReport) {
    let l = y.len();
    let mut w = vec![0.0; design.w_len()];
    // alpha[2i] = alpha_i, alpha[2i+1] = C_i - alpha_i
    let mut alpha = vec![0.0; 2 * l];
    for i in 0..l {
        alpha[2 * i] = (0.001 * c_of[i]).min(1e-8);
        alpha[2 * i + 1] = c_of[i] - alpha[2 * i];
    }
    for &i in order {
        design.axpy(i, y[i] * alpha[2 * i], &mut w);
    }
    let mut index = order.to_vec();
    let max_inner = 100;
    let mut inner_eps = 1e-2;
    let inner_eps_min = eps.min(1e-8);
    let mut iter = 0;
    let mut violation = f64::INFINITY;
    let mut converged = false;
    while iter < max_iter {
        shuffle_prefix(&mut index, l, rng);
        let mut newton_steps = 0usize;
        let mut gmax = 0.0f64;
        for &i in &index {
            let yi = y[i];
            let c = c_of[i];
            let a = sq_norm[i];
            let b = yi * design.dot(i, &w);
            let (mut i1, mut i2, mut sign) = (2 * i, 2 * i + 1, 1.0);
            if 0.5 * a * (alpha[i2] - alpha[i1]) + b < 0.0 {
                std::mem::swap(&mut i1, &mut i2);
                sign = -1.0;
            }
            let z_old = alpha[i1];
            let mut z = z_old;
            if c - z < 0.5 * c {
                z *= 0.1;
            }
            let mut gp = a * (z - z_old) + sign * b + (z / (c - z)).ln();
            gmax = gmax.max(gp.abs());
            let mut inner = 0;
            while inner <= max_inner {
                if gp.abs() < inner_eps {
                    break;
                }
                let gpp = a + c / ((c - z) * z);
                let tmp = z - gp / gpp;
                z = if tmp <= 0.0 { z * 0.1 } else { tmp };
                gp = a * (z - z_old) + sign * b + (z / (c - z)).ln();
                newton_steps += 1;
                inner += 1;
            }
            if inner > 0 {
                alpha[i1] = z;
                alpha[i2] = c - z;
                design.axpy(i, sign * (z - z_old) * yi, &mut w);
            }
        }
        iter += 1;
        violation = gmax;
        if gmax < eps {
            converged = true;
            break;
        }
        if newton_steps <= l / 10 {
            inner_eps = inner_eps_min.max(0.1 * inner_eps);
        }
    }
    let mut obj = 0.5 * dot(&w, &w);
    for &i in order {
        let (p, q) = (alpha[2 * i], alpha[2 * i + 1]);
        obj += p * p.ln() + q * q.ln() - c_of[i] * c_of[i].ln();
    }
    let report = SolveReport {
        iterations: iter,
        hit_max_iter: !converged,
        violation,
        dual_objective: obj,
        newton_iterations: 0,
        converged,
    };
    (w, report)
}

/// Crammer-Singer multi-class SVM by dual coordinate descent over sample blocks
/// (Keerthi, Sundararajan, Chang, Hsieh, Lin, KDD 2008; LIBLINEAR `-s 4`).
///
/// Primal `min_W 1/2 sum_m ||w_m||^2 + sum_i C_i max_m (e_im + w_m^T x_i - w_{y_i}^T x_i)`
/// with `e_im = 1 - [m == y_i]`. Dual, with `w_m = sum_i alpha_im x_i`:
///
/// ```text
/// min_alpha 1/2 sum_m ||w_m||^2 + sum_i sum_m e_im alpha_im
/// s.t. sum_m alpha_im = 0,  alpha_im <= 0 for m != y_i,  alpha_{i y_i} <= C_i.
/// ```
///
/// A step optimises sample `i`'s whole block exactly: with `A = ||x_i||^2`, gradient
/// `G_m = w_m^T x_i + e_im` and `B_m = G_m - A alpha_im`, the minimiser is
/// `alpha_im = min(U_im, (beta - B_m) / A)` where `U_im = C_i [m == y_i]` and `beta` comes
/// from sorting `D = B + A C_i e_{y_i}` in decreasing order and accumulating while
/// `beta < r D_r` (the closed form of the KKT conditions of the block problem). Shrinking
/// removes classes at their bound whose gradient is below the block's smallest free gradient,
/// and samples with at most one active class. A sample's violation is `max G - min G` over
/// its active (movable) classes; passes stop once the largest violation is below a shrinking
/// tolerance `max(10 eps, 1)` that is halved (down to `eps`) at every re-activation; the run
/// ends when it is below `eps` on a pass that started from all samples.
#[allow(clippy::too_many_arguments)]
pub(crate) fn crammer_singer<R: Rng + ?Sized>(
    design: Design<'_>,
    labels: &[usize],
    n_classes: usize,
    c_of_class: &[f64],
    sq_norm: &[f64],
    eps: f64,
    max_iter: usize,
    order: &[usize],
    rng: &mut R,
    mut trace: Option<&mut Vec<f64>>,
) -> (Vec<f64>, SolveReport) {
    let l = labels.len();
    let k = n_classes;
    let wl = design.w_len();
    // Feature-major: w[j * k + m] is the weight of feature j for class m.
    let mut w = vec![0.0; wl * k];
    let mut alpha = vec![0.0; l * k];
    let mut alpha_index: Vec<usize> = (0..l).flat_map(|_| 0..k).collect();
    let mut y_index: Vec<usize> = labels.to_vec();
    let mut active_i = vec![k; l];
    let mut index = order.to_vec();
    let mut active = l;
    let mut eps_shrink = (10.0 * eps).max(1.0);
    let mut start_from_all = true;
    let mut g = vec![0.0; k];
    let mut b = vec![0.0; k];
    let mut d_sorted = vec![0.0; k];
    let mut alpha_new = vec![0.0; k];
    let mut d_ind = vec![0usize; k];
    let mut d_val = vec![0.0; k];
    let csr = Csr::new(design);
    let mut iter = 0;
    let mut violation = f64::INFINITY;
    let mut converged = false;
    let objective = |w: &[f64], alpha: &[f64]| {
        let mut v = 0.5 * dot(w, w);
        for &i in order {
            let row = &alpha[i * k..(i + 1) * k];
            v += row.iter().sum::<f64>() - row[labels[i]];
        }
        v
    };
    while iter < max_iter {
        let mut stopping = f64::NEG_INFINITY;
        shuffle_prefix(&mut index, active, rng);
        let mut s = 0;
        while s < active {
            let i = index[s];
            let ai = sq_norm[i];
            if ai <= 0.0 {
                s += 1;
                continue;
            }
            let ci = c_of_class[labels[i]];
            let n_act = active_i[i];
            let aidx = &mut alpha_index[i * k..(i + 1) * k];
            let al = &mut alpha[i * k..(i + 1) * k];
            // g[m] = w_{aidx[m]}^T x_i + 1 over the active classes only (as LIBLINEAR), on the
            // row's non-zeros: one strided dot product per class with independent register
            // accumulators (w is feature-major, a few kB, so it stays in L1).
            let (nz_idx, nz_val) = csr.row(i);
            for (gv, &a) in g[..n_act].iter_mut().zip(&aidx[..n_act]) {
                *gv = 1.0 + strided_dot(&w, k, a, nz_idx, nz_val);
            }
            let yi = y_index[i];
            if yi < n_act {
                g[yi] -= 1.0;
            }
            let mut min_g = f64::INFINITY;
            let mut max_g = f64::NEG_INFINITY;
            for m in 0..n_act {
                if al[aidx[m]] < 0.0 && g[m] < min_g {
                    min_g = g[m];
                }
                if g[m] > max_g {
                    max_g = g[m];
                }
            }
            if yi < n_act && al[labels[i]] < ci && g[yi] < min_g {
                min_g = g[yi];
            }
            // Shrink classes at their bound whose gradient cannot move them.
            let mut yi = yi;
            let mut n_act = n_act;
            let shrinkable = |m: usize, yi: usize, a: f64, gm: f64| {
                let bound = if m == yi { ci } else { 0.0 };
                a == bound && gm < min_g
            };
            let mut m = 0;
            while m < n_act {
                if shrinkable(m, yi, al[aidx[m]], g[m]) {
                    n_act -= 1;
                    while n_act > m {
                        if !shrinkable(n_act, yi, al[aidx[n_act]], g[n_act]) {
                            aidx.swap(m, n_act);
                            g.swap(m, n_act);
                            if yi == n_act {
                                yi = m;
                            } else if yi == m {
                                yi = n_act;
                            }
                            break;
                        }
                        n_act -= 1;
                    }
                }
                m += 1;
            }
            active_i[i] = n_act;
            y_index[i] = yi;
            if n_act <= 1 {
                active -= 1;
                index.swap(s, active);
                continue;
            }
            s += 1;
            if max_g - min_g <= 1e-12 {
                continue;
            }
            stopping = stopping.max(max_g - min_g);
            for m in 0..n_act {
                b[m] = g[m] - ai * al[aidx[m]];
            }
            // Closed-form block minimiser.
            d_sorted[..n_act].copy_from_slice(&b[..n_act]);
            if yi < n_act {
                d_sorted[yi] += ai * ci;
            }
            d_sorted[..n_act].sort_unstable_by(|p, q| q.total_cmp(p));
            let mut beta = d_sorted[0] - ai * ci;
            let mut r = 1;
            while r < n_act && beta < r as f64 * d_sorted[r] {
                beta += d_sorted[r];
                r += 1;
            }
            beta /= r as f64;
            for m in 0..n_act {
                let bound = if m == yi { ci } else { 0.0 };
                alpha_new[m] = bound.min((beta - b[m]) / ai);
            }
            let mut nz = 0;
            for m in 0..n_act {
                let d = alpha_new[m] - al[aidx[m]];
                al[aidx[m]] = alpha_new[m];
                // LIBLINEAR skips |d| < 1e-12; that is absolute, so with ||x_i||^2 >= 1e12 every
                // step (of size about 1 / ||x_i||^2) was skipped and the model stayed all-zero.
                if d != 0.0 {
                    d_ind[nz] = aidx[m];
                    d_val[nz] = d;
                    nz += 1;
                }
            }
            // w_m += d_m x_i for the classes that moved: one strided axpy per class.
            for (&dm, &m) in d_val[..nz].iter().zip(&d_ind[..nz]) {
                for (&j, &xj) in nz_idx.iter().zip(nz_val) {
                    w[j as usize * k + m] += dm * xj;
                }
            }
        }
        iter += 1;
        if let Some(t) = trace.as_deref_mut() {
            t.push(objective(&w, &alpha));
        }
        violation = stopping;
        if stopping < eps_shrink {
            if stopping < eps && start_from_all {
                converged = true;
                break;
            }
            active = l;
            active_i.iter_mut().for_each(|a| *a = k);
            eps_shrink = (eps_shrink / 2.0).max(eps);
            start_from_all = true;
        } else {
            start_from_all = false;
        }
    }
    let report = SolveReport {
        iterations: iter,
        hit_max_iter: !converged,
        newton_iterations: 0,
        converged,
        violation: violation.max(0.0),
        dual_objective: objective(&w, &alpha),
    };
    (w, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    /// Random `l x d` data with labels in `0..k` (each class present), from a seed.
    fn blobs(seed: u64, l: usize, d: usize, k: usize) -> (Vec<f64>, Vec<usize>) {
        let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
        let labels: Vec<usize> = (0..l).map(|i| i % k).collect();
        let x = labels
            .iter()
            .flat_map(|&c| {
                (0..d).map(|j| if j % k == c { 1.0 } else { 0.0 } + r.random_range(-0.8..0.8)).collect::<Vec<_>>()
            })
            .collect();
        (x, labels)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Exact coordinate minimisation never increases the SVM dual objective.
        #[test]
        fn svm_dual_objective_never_increases(seed in 0u64..1000, l1 in any::<bool>(), c in 0.1f64..10.0) {
            let (x, labels) = blobs(seed, 40, 3, 2);
            let design = Design { x: &x, dim: 3, bias: Some(1.0) };
            let y: Vec<f64> = labels.iter().map(|&c| if c == 0 { 1.0 } else { -1.0 }).collect();
            let sq: Vec<f64> = (0..40).map(|i| design.sq_norm(i)).collect();
            let order: Vec<usize> = (0..40).collect();
            let mut trace = Vec::new();
            let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
            let (_, rep) = svm_dual(design, &y, &vec![c; 40], &sq, l1, 1e-6, 200, &order, &mut r, Some(&mut trace));
            prop_assert!(trace.len() == rep.iterations);
            for w in trace.windows(2) {
                prop_assert!(w[1] <= w[0] + 1e-9 * w[0].abs().max(1.0), "{} -> {}", w[0], w[1]);
            }
            prop_assert!(trace[0] <= 0.0);
        }

        /// Exact block minimisation never increases the Crammer-Singer dual objective.
        #[test]
        fn cs_dual_objective_never_increases(seed in 0u64..1000, c in 0.1f64..10.0) {
            let (x, labels) = blobs(seed, 45, 4, 3);
            let design = Design { x: &x, dim: 4, bias: Some(1.0) };
            let sq: Vec<f64> = (0..45).map(|i| design.sq_norm(i)).collect();
            let order: Vec<usize> = (0..45).collect();
            let mut trace = Vec::new();
            let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
            let (_, rep) = crammer_singer(design, &labels, 3, &[c; 3], &sq, 1e-4, 500, &order, &mut r, Some(&mut trace));
            prop_assert!(!trace.is_empty() && trace.len() == rep.iterations);
            for w in trace.windows(2) {
                prop_assert!(w[1] <= w[0] + 1e-9 * w[0].abs().max(1.0), "{} -> {}", w[0], w[1]);
            }
        }
    }

    /// At the optimum of the L1-loss dual, the KKT conditions hold: alpha = 0 where the
    /// margin exceeds 1, alpha = C where it is below 1 (checked through the primal:
    /// the reported violation is small and the primal-dual gap is small).
    #[test]
    fn l1_svm_reaches_small_duality_gap() {
        let (x, labels) = blobs(3, 60, 4, 2);
        let design = Design { x: &x, dim: 4, bias: None };
        let y: Vec<f64> = labels.iter().map(|&c| if c == 0 { 1.0 } else { -1.0 }).collect();
        let sq: Vec<f64> = (0..60).map(|i| design.sq_norm(i)).collect();
        let order: Vec<usize> = (0..60).collect();
        let c = 1.0;
        let mut r = Xoshiro256PlusPlus::seed_from_u64(1);
        let (w, rep) = svm_dual(design, &y, &[c; 60], &sq, true, 1e-8, 10_000, &order, &mut r, None);
        assert!(!rep.hit_max_iter);
        let primal: f64 =
            0.5 * dot(&w, &w) + (0..60).map(|i| c * (1.0 - y[i] * design.dot(i, &w)).max(0.0)).sum::<f64>();
        // strong duality: primal = -dual at the optimum
        assert!((primal + rep.dual_objective).abs() < 1e-5 * primal.abs().max(1.0), "{primal} {}", rep.dual_objective);
    }

    /// The logistic dual reaches the primal optimum: primal objective + dual objective ~ 0.
    #[test]
    fn logistic_dual_reaches_small_duality_gap() {
        let (x, labels) = blobs(5, 50, 3, 2);
        let design = Design { x: &x, dim: 3, bias: Some(1.0) };
        let y: Vec<f64> = labels.iter().map(|&c| if c == 0 { 1.0 } else { -1.0 }).collect();
        let sq: Vec<f64> = (0..50).map(|i| design.sq_norm(i)).collect();
        let order: Vec<usize> = (0..50).collect();
        let c = 2.0;
        let mut r = Xoshiro256PlusPlus::seed_from_u64(2);
        let (w, rep) = logistic_dual(design, &y, &[c; 50], &sq, 1e-10, 10_000, &order, &mut r);
        assert!(!rep.hit_max_iter);
        let primal: f64 =
            0.5 * dot(&w, &w) + (0..50).map(|i| c * (1.0 + (-y[i] * design.dot(i, &w)).exp()).ln()).sum::<f64>();
        assert!((primal + rep.dual_objective).abs() < 1e-6 * primal.abs().max(1.0), "{primal} {}", rep.dual_objective);
    }

    #[test]
    fn iteration_cap_is_reported() {
        let (x, labels) = blobs(9, 60, 4, 2);
        let design = Design { x: &x, dim: 4, bias: None };
        let y: Vec<f64> = labels.iter().map(|&c| if c == 0 { 1.0 } else { -1.0 }).collect();
        let sq: Vec<f64> = (0..60).map(|i| design.sq_norm(i)).collect();
        let order: Vec<usize> = (0..60).collect();
        let mut r = Xoshiro256PlusPlus::seed_from_u64(2);
        let (_, rep) = svm_dual(design, &y, &[100.0; 60], &sq, true, 1e-12, 2, &order, &mut r, None);
        assert!(rep.hit_max_iter);
        assert_eq!(rep.iterations, 2);
    }
}
