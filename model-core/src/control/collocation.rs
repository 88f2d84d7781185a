//! The stride transcribed by Hermite-Simpson collocation (separated form): the
//! variables, the defects and their exact Jacobian, the effort and its derivatives, the
//! linear bounds.
//!
//! **Mesh.** K equal intervals of length h = T/K (K even, so that node K/2 falls on
//! T/2). Each interval [t_k, t_k+1] has three collocation points: its ends and its
//! midpoint t_k + h/2. Points are numbered p = 0..2K (even p = node p/2, odd p = the
//! midpoint of interval (p-1)/2), at t_p = p h/2; point 2K is the node one period after
//! node 0.
//!
//! **Variables.** At every point, the state x_p = (q, w) (2N entries: rad, rad/s) and
//! the actuated torques u_p (N m), laid out point after point.
//!
//! **Defects** (Hermite-Simpson, Betts, *Practical Methods for Optimal Control*, 2nd
//! ed., Section 4.6.4), for the interval with ends L, R and midpoint M, f = x':
//!
//! ```text
//! x_M - (x_L + x_R)/2 - h/8 (f_L - f_R) = 0     the state is the cubic Hermite
//!                                              interpolant of (x_L, f_L, x_R, f_R)
//! x_R - x_L - h/6 (f_L + 4 f_M + f_R) = 0       Simpson's rule for int f dt
//! ```
//!
//! The state is then a cubic on each interval (C^1 across nodes), and the torque the
//! quadratic through (u_L, u_M, u_R) (continuous across nodes): the motion and the
//! torque the re-simulation reproduces. The local error is O(h^5), the global O(h^4).
//!
//! **Effort** by Simpson's rule on the same points:
//! J = sum_k h/6 (|u_L|^2 + 4 |u_M|^2 + |u_R|^2), N^2 m^2 s.

use super::problem::JointRange;
use crate::model::driven::Driven;

/// The transcription of one stride of `model`.
pub(crate) struct Transcription<'a, D: ?Sized> {
    pub model: &'a D,
    /// Degrees of freedom N.
    pub dof: usize,
    /// State dimension 2N.
    pub n: usize,
    /// The model's inputs m.
    pub inputs: usize,
    /// The model inputs that are variables (indices into u), one per actuated joint.
    pub actuated: Vec<usize>,
    /// Intervals K.
    pub intervals: usize,
    /// Interval length h = T/K (s).
    pub h: f64,
    /// Amplitude A (rad).
    pub amplitude: f64,
    /// The joints' ranges of their relative angles (rad).
    pub ranges: Vec<JointRange>,
}

impl<D: ?Sized> Clone for Transcription<'_, D> {
    fn clone(&self) -> Self {
        Transcription {
            actuated: self.actuated.clone(),
            ranges: self.ranges.clone(),
            ..*self
        }
    }
}

/// What a linear bound row constrains, for reports of the blocking constraint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BoundKind {
    /// -A <= theta1 <= A.
    Thigh,
    /// The range of `ranges[r]`: lower <= theta_j - theta_{j-1} <= upper.
    Joint(usize),
}

/// The linear inequality rows G z <= g of the bounds, sparse by row.
pub(crate) struct Bounds {
    /// Per row: (variable, coefficient) pairs.
    pub rows: Vec<Vec<(usize, f64)>>,
    /// Right-hand sides.
    pub rhs: Vec<f64>,
    /// What each row bounds.
    pub kind: Vec<BoundKind>,
}

impl<'a, D: Driven + ?Sized> Transcription<'a, D> {
    /// Collocation points 2K + 1.
    pub fn points(&self) -> usize {
        2 * self.intervals + 1
    }
    /// Variables per point: 2N states and the actuated torques.
    pub fn block(&self) -> usize {
        self.n + self.actuated.len()
    }
    /// Number of variables.
    pub fn variables(&self) -> usize {
        self.points() * self.block()
    }
    /// Time of point p (s).
    pub fn time(&self, p: usize) -> f64 {
        p as f64 * 0.5 * self.h
    }
    /// Point of node K/2, at T/2.
    pub fn half_point(&self) -> usize {
        self.intervals
    }
    /// Number of equality rows: 2 * 2N per interval, 4 extremes, 2N state and the
    /// actuated torques' periodicity.
    pub fn equalities(&self) -> usize {
        2 * self.n * self.intervals + 4 + self.n + self.actuated.len()
    }
    /// The state at point p.
    pub fn state<'z>(&self, z: &'z [f64], p: usize) -> &'z [f64] {
        let b = self.block();
        &z[p * b..p * b + self.n]
    }
    /// The actuated torques at point p.
    pub fn torques<'z>(&self, z: &'z [f64], p: usize) -> &'z [f64] {
        let b = self.block();
        &z[p * b + self.n..(p + 1) * b]
    }
    /// Simpson weight of point p in the effort (s).
    pub fn weight(&self, p: usize) -> f64 {
        if p % 2 == 1 {
            4.0 * self.h / 6.0
        } else if p == 0 || p == 2 * self.intervals {
            self.h / 6.0
        } else {
            2.0 * self.h / 6.0
        }
    }

    /// The model's full input vector from the actuated torques `ua`.
    fn full_inputs(&self, ua: &[f64], u: &mut [f64]) {
        u.fill(0.0);
        for (k, &i) in self.actuated.iter().enumerate() {
            u[i] = ua[k];
        }
    }

    /// f = x' = (w, q''(q, w, u)) at point p of z.
    pub fn rate(&self, z: &[f64], p: usize, u: &mut [f64], f: &mut [f64]) {
        let x = self.state(z, p);
        self.full_inputs(self.torques(z, p), u);
        let (q, w) = x.split_at(self.dof);
        f[..self.dof].copy_from_slice(w);
        self.model.driven_accelerations(q, w, u, &mut f[self.dof..]);
    }

    /// df/d(x, u_actuated) at a state `x` and actuated torques `ua`: n x block,
    /// row-major, into `jac` (scratch `jx` n*n, `ju` n*m, `u` m).
    pub fn rate_jacobian_at(&self, x: &[f64], ua: &[f64], scratch: &mut Scratch, jac: &mut [f64]) {
        let (n, b) = (self.n, self.block());
        self.full_inputs(ua, &mut scratch.u);
        let (q, w) = x.split_at(self.dof);
        self.model
            .driven_jacobians(q, w, &scratch.u, &mut scratch.jx, &mut scratch.ju);
        for i in 0..n {
            jac[i * b..i * b + n].copy_from_slice(&scratch.jx[i * n..(i + 1) * n]);
            for (k, &a) in self.actuated.iter().enumerate() {
                jac[i * b + n + k] = scratch.ju[i * self.inputs + a];
            }
        }
    }

    /// The equality residuals c(z) (rad, rad/s, N m): per interval the 2N midpoint rows
    /// then the 2N Simpson rows; then theta1(0) - A, omega1(0), theta1(T/2) + A,
    /// omega1(T/2), x(T) - x(0), u(T) - u(0).
    pub fn defects(&self, z: &[f64], scratch: &mut Scratch, c: &mut Vec<f64>) {
        let n = self.n;
        c.clear();
        let np = self.points();
        scratch.f.resize(np * n, 0.0);
        for p in 0..np {
            let (u, f) = (&mut scratch.u, &mut scratch.f[p * n..(p + 1) * n]);
            self.rate(z, p, u, f);
        }
        let f = &scratch.f;
        for k in 0..self.intervals {
            let (l, m, r) = (2 * k, 2 * k + 1, 2 * k + 2);
            let (xl, xm, xr) = (self.state(z, l), self.state(z, m), self.state(z, r));
            let (fl, fm, fr) = (&f[l * n..][..n], &f[m * n..][..n], &f[r * n..][..n]);
            for i in 0..n {
                c.push(xm[i] - 0.5 * (xl[i] + xr[i]) - self.h / 8.0 * (fl[i] - fr[i]));
            }
            for i in 0..n {
                c.push(xr[i] - xl[i] - self.h / 6.0 * (fl[i] + 4.0 * fm[i] + fr[i]));
            }
        }
        let (x0, xh, xe) = (
            self.state(z, 0),
            self.state(z, self.half_point()),
            self.state(z, np - 1),
        );
        let d = self.dof;
        c.push(x0[0] - self.amplitude);
        c.push(x0[d]);
        c.push(xh[0] + self.amplitude);
        c.push(xh[d]);
        for i in 0..n {
            c.push(xe[i] - x0[i]);
        }
        let (u0, ue) = (self.torques(z, 0), self.torques(z, np - 1));
        for k in 0..self.actuated.len() {
            c.push(ue[k] - u0[k]);
        }
    }

    /// The Jacobian of [`Transcription::defects`] as (row, column, value) triplets.
    pub fn defect_jacobian(&self, z: &[f64], scratch: &mut Scratch, t: &mut Triplets) {
        let (n, b) = (self.n, self.block());
        t.clear();
        let np = self.points();
        scratch.jac.resize(np * n * b, 0.0);
        for p in 0..np {
            let mut jac = std::mem::take(&mut scratch.jac);
            self.rate_jacobian_at(
                self.state(z, p),
                self.torques(z, p),
                scratch,
                &mut jac[p * n * b..(p + 1) * n * b],
            );
            scratch.jac = jac;
        }
        let jac = &scratch.jac;
        let h = self.h;
        for k in 0..self.intervals {
            let (l, m, r) = (2 * k, 2 * k + 1, 2 * k + 2);
            let row_mid = 2 * n * k;
            let row_def = row_mid + n;
            // Midpoint rows: x_M - (x_L + x_R)/2 - h/8 f_L + h/8 f_R.
            for i in 0..n {
                t.push(row_mid + i, m * b + i, 1.0);
                t.push(row_mid + i, l * b + i, -0.5);
                t.push(row_mid + i, r * b + i, -0.5);
                for j in 0..b {
                    t.push(row_mid + i, l * b + j, -h / 8.0 * jac[(l * n + i) * b + j]);
                    t.push(row_mid + i, r * b + j, h / 8.0 * jac[(r * n + i) * b + j]);
                }
            }
            // Simpson rows: x_R - x_L - h/6 (f_L + 4 f_M + f_R).
            for i in 0..n {
                t.push(row_def + i, r * b + i, 1.0);
                t.push(row_def + i, l * b + i, -1.0);
                for j in 0..b {
                    t.push(row_def + i, l * b + j, -h / 6.0 * jac[(l * n + i) * b + j]);
                    t.push(
                        row_def + i,
                        m * b + j,
                        -4.0 * h / 6.0 * jac[(m * n + i) * b + j],
                    );
                    t.push(row_def + i, r * b + j, -h / 6.0 * jac[(r * n + i) * b + j]);
                }
            }
        }
        let mut row = 2 * n * self.intervals;
        let d = self.dof;
        let half = self.half_point();
        for (p, i) in [(0, 0), (0, d), (half, 0), (half, d)] {
            t.push(row, p * b + i, 1.0);
            row += 1;
        }
        for i in 0..n {
            t.push(row, (np - 1) * b + i, 1.0);
            t.push(row, i, -1.0);
            row += 1;
        }
        for k in 0..self.actuated.len() {
            t.push(row, (np - 1) * b + n + k, 1.0);
            t.push(row, n + k, -1.0);
            row += 1;
        }
    }

    /// The effort J (N^2 m^2 s).
    pub fn effort(&self, z: &[f64]) -> f64 {
        (0..self.points())
            .map(|p| self.weight(p) * self.torques(z, p).iter().map(|u| u * u).sum::<f64>())
            .sum()
    }

    /// The effort of each actuated joint (N^2 m^2 s).
    pub fn joint_efforts(&self, z: &[f64]) -> Vec<f64> {
        (0..self.actuated.len())
            .map(|k| {
                (0..self.points())
                    .map(|p| self.weight(p) * self.torques(z, p)[k].powi(2))
                    .sum()
            })
            .collect()
    }

    /// The gradient of J.
    pub fn effort_gradient(&self, z: &[f64], g: &mut [f64]) {
        g.fill(0.0);
        let (n, b) = (self.n, self.block());
        for p in 0..self.points() {
            for k in 0..self.actuated.len() {
                g[p * b + n + k] = 2.0 * self.weight(p) * z[p * b + n + k];
            }
        }
    }

    /// The linear bounds G z <= g: -A <= theta1 <= A at every point but the three
    /// where theta1 is fixed (0, T/2, T), and each joint's range at every point (for
    /// the knee the rows of its flexion theta1 - theta2 <= -lower, then
    /// theta2 - theta1 <= upper).
    pub fn bounds(&self) -> Bounds {
        let b = self.block();
        let mut rows = Vec::new();
        let mut rhs = Vec::new();
        let mut kind = Vec::new();
        let fixed = [0, self.half_point(), self.points() - 1];
        for p in 0..self.points() {
            let t1 = p * b;
            if !fixed.contains(&p) {
                rows.push(vec![(t1, 1.0)]);
                rhs.push(self.amplitude);
                kind.push(BoundKind::Thigh);
                rows.push(vec![(t1, -1.0)]);
                rhs.push(self.amplitude);
                kind.push(BoundKind::Thigh);
            }
            for (r, range) in self.ranges.iter().enumerate() {
                // phi_j = theta_j - theta_{j-1}, theta_{-1} = 0.
                let phi: Vec<(usize, f64)> = match range.joint {
                    0 => vec![(t1, 1.0)],
                    j => vec![(t1 + j - 1, -1.0), (t1 + j, 1.0)],
                };
                rows.push(phi.iter().map(|&(v, a)| (v, -a)).collect());
                rhs.push(-range.lower_rad);
                kind.push(BoundKind::Joint(r));
                rows.push(phi);
                rhs.push(range.upper_rad);
                kind.push(BoundKind::Joint(r));
            }
        }
        Bounds { rows, rhs, kind }
    }
}

/// Buffers reused across evaluations.
pub(crate) struct Scratch {
    pub u: Vec<f64>,
    pub jx: Vec<f64>,
    pub ju: Vec<f64>,
    pub f: Vec<f64>,
    pub jac: Vec<f64>,
}

impl Scratch {
    /// Buffers for a model with state dimension `n` and `m` inputs.
    pub fn new(n: usize, m: usize) -> Self {
        Scratch {
            u: vec![0.0; m],
            jx: vec![0.0; n * n],
            ju: vec![0.0; n * m],
            f: Vec::new(),
            jac: Vec::new(),
        }
    }
}

/// A sparse matrix as (row, column, value) triplets.
#[derive(Default)]
pub(crate) struct Triplets {
    pub rows: Vec<usize>,
    pub cols: Vec<usize>,
    pub vals: Vec<f64>,
}

impl Triplets {
    pub fn clear(&mut self) {
        self.rows.clear();
        self.cols.clear();
        self.vals.clear();
    }
    pub fn push(&mut self, row: usize, col: usize, val: f64) {
        if val != 0.0 {
            self.rows.push(row);
            self.cols.push(col);
            self.vals.push(val);
        }
    }
}
