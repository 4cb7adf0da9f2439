//! Primal Newton method for the L2-regularised squared-hinge SVM and logistic regression
//! (LIBLINEAR 2.50's `-s 2` and `-s 0`), used as LIBLINEAR uses it: as the fallback when the
//! dual coordinate descent of `-s 1` / `-s 7` reaches its iteration cap, and from w = 0 as the
//! solver [`crate::Solver::L2LossSvmPrimal`].
//!
//! Problem: `min_w f(w) = 1/2 w^T w + sum_i C_i xi(y_i w^T x_i)` with
//! `xi(m) = max(0, 1 - m)^2` (squared hinge) or `xi(m) = log(1 + exp(-m))` (logistic).
//!
//! Method (Galli and Lin, "A study on truncated Newton methods for linear classification",
//! IEEE TNNLS 2021, as implemented in LIBLINEAR 2.50): at each outer step, solve the Newton
//! system `H s = -g` approximately by preconditioned conjugate gradient, then back-track along
//! `s` from step 1, halving until the sufficient-decrease condition
//! `f(w + a s) - f(w) <= 0.01 a g^T s` holds (at most 20 halvings).
//! - Gradient: `g = w + X^T t` with `t_i = C_i (sigma_i - 1) y_i`, `sigma_i = 1 / (1 + exp(-y_i w^T x_i))`
//!   (logistic), or `g = w + 2 X_I^T t` with `t_i = C_i y_i (y_i w^T x_i - 1)` over the set
//!   `I = {i : y_i w^T x_i < 1}` (squared hinge).
//! - Hessian-vector product: `H v = v + X^T D X v`, `D_ii = C_i sigma_i (1 - sigma_i)`
//!   (logistic), or the generalised Hessian `v + 2 X_I^T C_I X_I v` (squared hinge).
//! - Preconditioner: `M = 0.99 + 0.01 diag(H)`.
//! - CG stops on the quadratic model `Q(s) = g^T s + s^T H s / 2`: when
//!   `k (Q_k - Q_{k-1}) >= min(0.5, sqrt(||g||_{M^-1})) Q_k`, or after `max(n, 5)` steps.
//! - Newton stops when `||g|| <= eps ||g(0)||`, when the line search fails, when the actual
//!   reduction is below `1e-12 |f|`, or after 1000 steps.

use crate::linalg::{axpy, dot};
use crate::solvers::Design;

/// The smooth loss of the primal problem.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum PrimalLoss {
    SquaredHinge,
    Logistic,
}

/// What the Newton run did.
pub(crate) struct NewtonOutcome {
    pub iterations: usize,
    pub converged: bool,
    /// |∇f(w)| / |∇f(0)| at the end.
    pub gradient_ratio: f64,
}

struct Problem<'a> {
    design: Design<'a>,
    y: &'a [f64],
    c: &'a [f64],
    loss: PrimalLoss,
    /// `X w` for the current `w`.
    wx: Vec<f64>,
    /// `C_i * curvature_i` of the last gradient (logistic: `C_i D_ii`, hinge: `2 C_i` on `I`, else 0).
    curv: Vec<f64>,
    w_sq: f64,
}

impl Problem<'_> {
    fn c_times_loss(&self, i: usize, wx: f64) -> f64 {
        let m = self.y[i] * wx;
        match self.loss {
            PrimalLoss::SquaredHinge => {
                let d = 1.0 - m;
                if d > 0.0 { self.c[i] * d * d } else { 0.0 }
            }
            PrimalLoss::Logistic => {
                if m >= 0.0 {
                    self.c[i] * (-m).exp().ln_1p()
                } else {
                    self.c[i] * (-m + m.exp().ln_1p())
                }
            }
        }
    }

    /// `f(w)`; also sets `wx` and `w_sq`.
    fn fun(&mut self, w: &[f64]) -> f64 {
        for (i, v) in self.wx.iter_mut().enumerate() {
            *v = self.design.dot(i, w);
        }
        self.w_sq = dot(w, w);
        (0..self.y.len()).map(|i| self.c_times_loss(i, self.wx[i])).sum::<f64>() + 0.5 * self.w_sq
    }

    /// The gradient at the `w` whose `wx` is current; also sets the curvature weights.
    fn grad(&mut self, w: &[f64], g: &mut [f64]) {
        g.copy_from_slice(w);
        for i in 0..self.y.len() {
            let (yi, ci) = (self.y[i], self.c[i]);
            let t = match self.loss {
                PrimalLoss::Logistic => {
                    let s = 1.0 / (1.0 + (-yi * self.wx[i]).exp());
                    self.curv[i] = ci * s * (1.0 - s);
                    ci * (s - 1.0) * yi
                }
                PrimalLoss::SquaredHinge => {
                    let m = yi * self.wx[i];
                    if m < 1.0 {
                        self.curv[i] = 2.0 * ci;
                        2.0 * ci * yi * (m - 1.0)
                    } else {
                        self.curv[i] = 0.0;
                        0.0
                    }
                }
            };
            if t != 0.0 {
                self.design.axpy(i, t, g);
            }
        }
    }

    /// `H v = v + X^T diag(curv) X v`.
    fn hv(&self, v: &[f64], out: &mut [f64]) {
        out.copy_from_slice(v);
        for (i, &cv) in self.curv.iter().enumerate() {
            if cv != 0.0 {
                let t = cv * self.design.dot(i, v);
                self.design.axpy(i, t, out);
            }
        }
    }

    /// `M = 0.99 + 0.01 (1 + sum_i curv_i x_ij^2)`.
    fn preconditioner(&self, m: &mut [f64]) {
        m.iter_mut().for_each(|v| *v = 1.0);
        let dim = self.design.dim;
        for (i, &cv) in self.curv.iter().enumerate() {
            if cv != 0.0 {
                for (mj, &x) in m[..dim].iter_mut().zip(self.design.row(i)) {
                    *mj += cv * x * x;
                }
                if let Some(b) = self.design.bias {
                    m[dim] += cv * b * b;
                }
            }
        }
        m.iter_mut().for_each(|v| *v = 0.99 + 0.01 * *v);
    }
}

/// Preconditioned CG on `H s = -g`, stopped on the quadratic model (see the module docs).
fn pcg(p: &Problem<'_>, g: &[f64], m: &[f64], s: &mut [f64]) {
    let n = g.len();
    let eps_cg: f64 = 0.5;
    s.iter_mut().for_each(|v| *v = 0.0);
    let mut r: Vec<f64> = g.iter().map(|v| -v).collect();
    let mut z: Vec<f64> = r.iter().zip(m).map(|(a, b)| a / b).collect();
    let mut d = z.clone();
    let mut hd = vec![0.0; n];
    let mut z_r = dot(&z, &r);
    let cg_tol = eps_cg.min(z_r.sqrt().sqrt());
    let mut q = 0.0;
    let max_cg = n.max(5);
    for k in 1..=max_cg {
        p.hv(&d, &mut hd);
        let d_hd = dot(&d, &hd);
        if d_hd <= 1e-16 {
            break;
        }
        let alpha = z_r / d_hd;
        axpy(alpha, &d, s);
        axpy(-alpha, &hd, &mut r);
        let new_q = -0.5 * (dot(s, &r) - dot(s, g));
        let q_diff = new_q - q;
        if !(new_q <= 0.0 && q_diff <= 0.0) || k as f64 * q_diff >= cg_tol * new_q {
            break;
        }
        q = new_q;
        for ((zi, ri), mi) in z.iter_mut().zip(&r).zip(m) {
            *zi = ri / mi;
        }
        let new_z_r = dot(&z, &r);
        let beta = new_z_r / z_r;
        for (di, zi) in d.iter_mut().zip(&z) {
            *di = beta * *di + zi;
        }
        z_r = new_z_r;
    }
}

/// Minimise the primal from the starting point `w` (the dual solver's last iterate), to the
/// relative gradient tolerance `eps`.
pub(crate) fn primal_newton(
    design: Design<'_>,
    y: &[f64],
    c: &[f64],
    loss: PrimalLoss,
    eps: f64,
    max_iter: usize,
    w: &mut [f64],
) -> NewtonOutcome {
    let l = y.len();
    let n = w.len();
    let mut p = Problem { design, y, c, loss, wx: vec![0.0; l], curv: vec![0.0; l], w_sq: 0.0 };
    let mut g = vec![0.0; n];
    let zero = vec![0.0; n];
    p.fun(&zero);
    p.grad(&zero, &mut g);
    let g_norm0 = dot(&g, &g).sqrt();
    let mut f = p.fun(w);
    p.grad(w, &mut g);
    let ratio = |g: &[f64]| if g_norm0 > 0.0 { dot(g, g).sqrt() / g_norm0 } else { 0.0 };
    if dot(&g, &g).sqrt() <= eps * g_norm0 {
        return NewtonOutcome { iterations: 0, converged: true, gradient_ratio: ratio(&g) };
    }
    let mut m = vec![0.0; n];
    let mut s = vec![0.0; n];
    let mut xs = vec![0.0; l];
    let mut iter = 0;
    let mut converged = false;
    while iter < max_iter {
        iter += 1;
        p.preconditioner(&mut m);
        pcg(&p, &g, &m, &mut s);
        // Back-tracking line search on f(w + a s), with X s computed once.
        for (i, v) in xs.iter_mut().enumerate() {
            *v = design.dot(i, &s);
        }
        let (s_sq, w_s, g_s) = (dot(&s, &s), dot(w, &s), dot(&g, &s));
        let f_old = f;
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..20 {
            let loss_sum: f64 = (0..l).map(|i| p.c_times_loss(i, p.wx[i] + alpha * xs[i])).sum();
            f = loss_sum + 0.5 * (alpha * alpha * s_sq + p.w_sq) + alpha * w_s;
            if f - f_old <= 0.01 * alpha * g_s {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            // no sufficient decrease within 20 halvings: keep w (LIBLINEAR does the same)
            break;
        }
        axpy(alpha, &s, w);
        axpy(alpha, &xs, &mut p.wx);
        p.w_sq += alpha * alpha * s_sq + 2.0 * alpha * w_s;
        p.grad(w, &mut g);
        if dot(&g, &g).sqrt() <= eps * g_norm0 {
            converged = true;
            break;
        }
        if f < -1e32 || (f_old - f).abs() <= 1e-12 * f.abs() {
            converged = true;
            break;
        }
    }
    NewtonOutcome { iterations: iter, converged, gradient_ratio: ratio(&g) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Newton from zero reaches the optimum of both losses: the gradient vanishes.
    #[test]
    fn gradient_vanishes_at_the_end() {
        let x: Vec<f64> = (0..40).flat_map(|i| [(i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()]).collect();
        let y: Vec<f64> =
            (0..40).map(|i| if (i as f64 * 0.37).sin() + 0.3 * (i as f64).cos() > 0.0 { 1.0 } else { -1.0 }).collect();
        let c = vec![2.0; 40];
        let design = Design { x: &x, dim: 2, bias: Some(1.0) };
        for loss in [PrimalLoss::SquaredHinge, PrimalLoss::Logistic] {
            let mut w = vec![0.0; 3];
            let out = primal_newton(design, &y, &c, loss, 1e-10, 1000, &mut w);
            assert!(out.converged);
            let mut p = Problem { design, y: &y, c: &c, loss, wx: vec![0.0; 40], curv: vec![0.0; 40], w_sq: 0.0 };
            let mut g = vec![0.0; 3];
            p.fun(&w);
            p.grad(&w, &mut g);
            assert!(dot(&g, &g).sqrt() < 1e-6, "{loss:?} {g:?}", loss = loss as u8);
        }
    }
}
