//! The planar chain written out by hand for the chain tests of control and fit: its
//! segments in SI, the closed form of its accelerations (independent of limb's derived
//! equations), the same chain as a spec for limb, and the shipped leg with a foot.

use model_core::data::model_file::ModelFile;
use model_symbolic::{ChainSpec, Expr, InertiaReference, SegmentSpec};
use nalgebra::{DMatrix, DVector};

/// One segment in SI: length, mass, centre of mass from the proximal joint, moment of
/// inertia about the proximal joint.
#[derive(Clone, Copy, Debug)]
pub struct Seg {
    pub l: f64,
    pub m: f64,
    pub c: f64,
    pub i: f64,
}

/// theta'' of the planar chain in absolute angles with joint torques u_j on the
/// relative angles theta_j - theta_{j-1}, from the closed form alone:
/// sum_j mu_ij [cos(q_i - q_j) q_j'' + sin(q_i - q_j) w_j^2] + g G_i sin(q_i) = Q_i,
/// mu_ii = I_i + L_i^2 sum_{k>i} m_k, mu_ij = L_a (m_b C_b + L_b sum_{k>b} m_k) for
/// a = min(i, j), b = max(i, j), G_i = m_i C_i + L_i sum_{k>i} m_k, and by virtual work
/// Q_i = u_i - u_{i+1} (u_N = 0).
pub fn closed_form_acc(g: f64, s: &[Seg], q: &[f64], w: &[f64], u: &[f64]) -> Vec<f64> {
    let n = s.len();
    let beyond = |i: usize| s[i + 1..].iter().map(|x| x.m).sum::<f64>();
    let mu = |i: usize, j: usize| {
        if i == j {
            s[i].i + s[i].l * s[i].l * beyond(i)
        } else {
            let (a, b) = (i.min(j), i.max(j));
            s[a].l * (s[b].m * s[b].c + s[b].l * beyond(b))
        }
    };
    let mut m = DMatrix::zeros(n, n);
    let mut rhs = DVector::zeros(n);
    for i in 0..n {
        let mut r = u[i] - if i + 1 < n { u[i + 1] } else { 0.0 };
        r -= g * (s[i].m * s[i].c + s[i].l * beyond(i)) * q[i].sin();
        for j in 0..n {
            m[(i, j)] = mu(i, j) * (q[i] - q[j]).cos();
            r -= mu(i, j) * (q[i] - q[j]).sin() * w[j] * w[j];
        }
        rhs[i] = r;
    }
    m.lu()
        .solve(&rhs)
        .expect("M is positive definite")
        .iter()
        .copied()
        .collect()
}

/// A chain spec of numbers (inertia about the proximal joint).
pub fn spec(g: f64, s: &[Seg]) -> ChainSpec {
    ChainSpec {
        name: "chain".into(),
        gravity: Expr::float(g),
        segments: s
            .iter()
            .enumerate()
            .map(|(k, x)| SegmentSpec {
                name: format!("s{k}"),
                length: Expr::float(x.l),
                mass: Expr::float(x.m),
                com: Expr::float(x.c),
                com_offset: Expr::zero(),
                inertia: Expr::float(x.i),
                inertia_reference: InertiaReference::ProximalJoint,
            })
            .collect(),
        joints: Vec::new(),
    }
}

/// The shipped leg with a foot in SI (the numbers of `fixtures/models/leg-with-foot.toml`,
/// the foot's inertia moved to the ankle).
pub fn leg_with_foot() -> (f64, Vec<Seg>) {
    let file = ModelFile::shipped("leg-with-foot").unwrap();
    let v = |n: &str| file.value(n).unwrap();
    let foot_i = v("I3") + v("m3") * v("C3") * v("C3");
    (
        v("g"),
        vec![
            Seg {
                l: v("L1"),
                m: v("m1"),
                c: v("C1"),
                i: v("I1"),
            },
            Seg {
                l: v("L2"),
                m: v("m2"),
                c: v("C2"),
                i: v("I2"),
            },
            Seg {
                l: v("L3"),
                m: v("m3"),
                c: v("C3"),
                i: foot_i,
            },
        ],
    )
}
