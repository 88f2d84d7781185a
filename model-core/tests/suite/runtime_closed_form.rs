//! A chain derived at run time against the closed form of a planar chain in absolute
//! angles (issues 10 and 25), for random physical chains of 1 to 6 segments, some with
//! a centre of mass off the segment axis by D_i (`com_offset`, positive forward):
//!
//! sum_j M_ij(q) theta_j'' + sum_j dM_ij/dx_ij theta_j'^2
//!     + g (G_i sin(theta_i) + m_i D_i cos(theta_i)) = 0,
//!
//! where M_ij depends on x_ij = theta_j - theta_i alone. With a = min(i, j) and
//! b = max(i, j), mu_ij = L_a (m_b C_b + L_b sum_{k>b} m_k) and s_ij = L_a m_b D_b, the
//! coupling is M_ij = mu_ij cos(theta_b - theta_a) - s_ij sin(theta_b - theta_a)
//! = L_a m_b R_b cos(theta_b - theta_a + beta_b) + L_a L_b sum_{k>b} m_k cos(..) with
//! beta_b = atan2(D_b, C_b); M_ii = mu_ii = I_i + L_i^2 sum_{k>i} m_k with I_i about the
//! proximal joint, I_cm + m_i (C_i^2 + D_i^2); G_i = m_i C_i + L_i sum_{k>i} m_k. (The
//! velocity terms follow from K = 1/2 w^T M w when M_ij is a function of x_ij alone:
//! Christoffel's sum collapses to dM_ij/dx_ij w_j^2.) The linearisation about q = 0 is
//! M(0) = mu, K(0) = diag(g G_i), and the energies are K = 1/2 w^T M w and
//! V = -g sum_i (G_i cos(theta_i) - m_i D_i sin(theta_i)). Everything here is built
//! from the formula alone (nalgebra for its linear algebra); the model's numbers come
//! from the derivation.

use model_core::analysis::modes::normal_modes;
use model_core::model::runtime::RuntimeModel;
use model_core::Dynamics;
use model_symbolic::{ChainSpec, Expr, InertiaReference, Symbol};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// One segment: length L (m), mass m (kg), centre of mass C (m from the proximal
/// joint), moment of inertia about the centre of mass (kg m^2), and whether the model
/// is given that moment (`inertia_cm`) or the one about the proximal joint.
#[derive(Clone, Debug)]
struct Segment {
    length: f64,
    mass: f64,
    com: f64,
    /// D (m), off the axis, positive forward; zero is declared by leaving it out.
    offset: f64,
    inertia_cm: f64,
    declared_about_com: bool,
}

impl Segment {
    /// I about the proximal joint (parallel-axis theorem, the centre of mass at
    /// distance sqrt(C^2 + D^2)).
    fn inertia_joint(&self) -> f64 {
        self.inertia_cm + self.mass * (self.com * self.com + self.offset * self.offset)
    }
}

/// A chain and a state of it.
#[derive(Clone, Debug)]
struct Case {
    gravity: f64,
    segments: Vec<Segment>,
    q: Vec<f64>,
    w: Vec<f64>,
}

/// Limb-like segments: 0.2-0.6 m, 0.5-12 kg, the centre of mass at 30-70 % of the
/// length, in half the cases off the axis by up to 25 % of the length either way, a
/// radius of gyration about it of 15-35 % of the length.
fn segment() -> impl Strategy<Value = Segment> {
    (
        0.2f64..0.6,
        0.5f64..12.0,
        0.3f64..0.7,
        prop_oneof![Just(0.0), -0.25f64..0.25],
        0.15f64..0.35,
        any::<bool>(),
    )
        .prop_map(|(length, mass, at, off, gyration, about_com)| Segment {
            length,
            mass,
            com: at * length,
            offset: off * length,
            inertia_cm: mass * (gyration * length).powi(2),
            declared_about_com: about_com,
        })
}

fn case() -> impl Strategy<Value = Case> {
    (1usize..=6).prop_flat_map(|n| {
        (
            9.0f64..10.0,
            prop::collection::vec(segment(), n),
            prop::collection::vec(-1.2f64..1.2, n),
            prop::collection::vec(-3.0f64..3.0, n),
        )
            .prop_map(|(gravity, segments, q, w)| Case {
                gravity,
                segments,
                q,
                w,
            })
    })
}

impl Case {
    fn n(&self) -> usize {
        self.segments.len()
    }

    /// sum_{k>i} m_k.
    fn mass_below(&self, i: usize) -> f64 {
        self.segments[i + 1..].iter().map(|s| s.mass).sum()
    }

    /// mu (the closed form's coefficients; M(0)).
    fn mu(&self) -> DMatrix<f64> {
        let n = self.n();
        DMatrix::from_fn(n, n, |i, j| {
            let (a, b) = (i.min(j), i.max(j));
            let s = &self.segments;
            if i == j {
                s[i].inertia_joint() + s[i].length.powi(2) * self.mass_below(i)
            } else {
                s[a].length * (s[b].mass * s[b].com + s[b].length * self.mass_below(b))
            }
        })
    }

    /// s_ij = L_a m_b D_b (a = min(i, j), b = max(i, j)), the coefficient of
    /// -sin(theta_b - theta_a) in M_ij; zero on the diagonal.
    fn offset_coupling(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (i.min(j), i.max(j));
        if a == b {
            return 0.0;
        }
        self.segments[a].length * self.segments[b].mass * self.segments[b].offset
    }

    /// M_ij as a function of x = theta_j - theta_i, and its derivative in x.
    fn coupling(&self, i: usize, j: usize, x: f64) -> (f64, f64) {
        let (mu, s) = (self.mu()[(i, j)], self.offset_coupling(i, j));
        // theta_b - theta_a is x when i < j and -x when i > j.
        let sign = if i < j { 1.0 } else { -1.0 };
        let value = mu * x.cos() - s * (sign * x).sin();
        let slope = -mu * x.sin() - s * sign * (sign * x).cos();
        (value, slope)
    }

    /// G_i.
    fn g_coefficients(&self) -> Vec<f64> {
        (0..self.n())
            .map(|i| {
                let s = &self.segments[i];
                s.mass * s.com + s.length * self.mass_below(i)
            })
            .collect()
    }

    /// M(q).
    fn mass_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n(), self.n(), |i, j| {
            self.coupling(i, j, self.q[j] - self.q[i]).0
        })
    }

    /// theta'' from M theta'' = -sum_j dM_ij/dx_ij w_j^2
    /// - g (G_i sin theta_i + m_i D_i cos theta_i).
    fn accelerations(&self) -> DVector<f64> {
        let n = self.n();
        let g = self.g_coefficients();
        let f = DVector::from_fn(n, |i, _| {
            let s = &self.segments[i];
            -(0..n)
                .map(|j| self.coupling(i, j, self.q[j] - self.q[i]).1 * self.w[j].powi(2))
                .sum::<f64>()
                - self.gravity * (g[i] * self.q[i].sin() + s.mass * s.offset * self.q[i].cos())
        });
        self.mass_matrix().lu().solve(&f).expect("M(q) is regular")
    }

    /// K = 1/2 w^T M(q) w and V = -g sum (G_i cos theta_i - m_i D_i sin theta_i) (J).
    fn energies(&self) -> (f64, f64) {
        let w = DVector::from_column_slice(&self.w);
        let kinetic = 0.5 * (w.transpose() * self.mass_matrix() * &w)[(0, 0)];
        let potential = -self.gravity
            * self
                .g_coefficients()
                .iter()
                .zip(&self.segments)
                .zip(&self.q)
                .map(|((g, s), q)| g * q.cos() - s.mass * s.offset * q.sin())
                .sum::<f64>();
        (kinetic, potential)
    }

    /// The linear frequencies (rad/s), slow first: K v = omega^2 M(0) v by
    /// M(0) = L L^T and the symmetric eigenvalues of L^-1 K L^-T.
    fn frequencies(&self) -> Vec<f64> {
        let n = self.n();
        let g = self.g_coefficients();
        let stiffness =
            DMatrix::from_fn(n, n, |i, j| if i == j { self.gravity * g[i] } else { 0.0 });
        let l = self.mu().cholesky().expect("M(0) is positive definite").l();
        let l_inv = l.clone().try_inverse().expect("L is regular");
        let a = &l_inv * stiffness * l_inv.transpose();
        let mut omegas: Vec<f64> = a
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .map(|x| x.sqrt())
            .collect();
        omegas.sort_by(f64::total_cmp);
        omegas
    }

    /// The chain with parameters named g, L1.., m1.., C1.., D1.., I1.. (a model file's
    /// names), the moments declared about the centre of mass where the case says so and
    /// an offset declared only where it is not zero.
    fn model(&self) -> RuntimeModel {
        let mut spec = ChainSpec::generic(self.n());
        let mut values = vec![("g".to_string(), self.gravity)];
        for (i, s) in self.segments.iter().enumerate() {
            let k = i + 1;
            let inertia = if s.declared_about_com {
                spec.segments[i].inertia_reference = InertiaReference::CentreOfMass;
                s.inertia_cm
            } else {
                s.inertia_joint()
            };
            if s.offset != 0.0 {
                spec.segments[i].com_offset = Expr::sym(Symbol::param(&format!("D{k}")));
                values.push((format!("D{k}"), s.offset));
            }
            values.extend([
                (format!("L{k}"), s.length),
                (format!("m{k}"), s.mass),
                (format!("C{k}"), s.com),
                (format!("I{k}"), inertia),
            ]);
        }
        RuntimeModel::new(&spec, &values).expect("a physical chain")
    }
}

/// |got - want| <= tol * scale for each entry, the scale the largest |want| (or 1).
fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) -> Result<(), TestCaseError> {
    prop_assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(1.0f64, |s, x| s.max(x.abs()));
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        prop_assert!(
            (g - w).abs() <= tol * scale,
            "{} entry {}: {} vs the closed form {} (difference {:e}, scale {})",
            what,
            k,
            g,
            w,
            g - w,
            scale
        );
    }
    Ok(())
}

proptest! {
    // Each case derives a chain of up to six segments (tens of milliseconds in a test
    // build), so the count is kept small; the sizes are drawn uniformly.
    #![proptest_config(ProptestConfig::with_cases(if cfg!(debug_assertions) { 24 } else { 96 }))]

    #[test]
    fn the_runtime_model_is_the_closed_form_of_a_chain(case in case()) {
        let model = case.model();
        let n = case.n();
        prop_assert_eq!(model.dof(), n);

        let mut mass = vec![0.0; n * n];
        model.mass_matrix(&case.q, &mut mass);
        let want = case.mass_matrix();
        let want: Vec<f64> = (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| want[(i, j)]).collect();
        assert_close("M(q)", &mass, &want, 1e-12)?;

        let mut acc = vec![0.0; n];
        model.accelerations(&case.q, &case.w, &mut acc);
        assert_close("theta''", &acc, case.accelerations().as_slice(), 1e-12)?;

        let (kinetic, potential) = case.energies();
        assert_close("K", &[model.kinetic_energy(&case.q, &case.w)], &[kinetic], 1e-12)?;
        assert_close("V", &[model.potential_energy(&case.q)], &[potential], 1e-12)?;

        let lin = model.linearisation();
        let mu = case.mu();
        let mu: Vec<f64> = (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| mu[(i, j)]).collect();
        assert_close("M(0)", &lin.mass, &mu, 1e-12)?;
        let g = case.g_coefficients();
        let stiffness: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| if i == j { case.gravity * g[i] } else { 0.0 })
            .collect();
        assert_close("K(0)", &lin.stiffness, &stiffness, 1e-12)?;

        let modes = normal_modes(&lin).expect("a stable chain");
        let omegas: Vec<f64> = modes.iter().map(|m| m.omega).collect();
        let want = case.frequencies();
        for (k, (o, w)) in omegas.iter().zip(&want).enumerate() {
            prop_assert!((o - w).abs() <= 1e-12 * w, "mode {}: omega {} vs {} rad/s", k, o, w);
        }
        prop_assert_eq!(omegas.len(), n);

        let mut lengths = vec![0.0; n];
        model.segment_lengths(&mut lengths);
        let want: Vec<f64> = case.segments.iter().map(|s| s.length).collect();
        prop_assert_eq!(lengths, want);
        prop_assert_eq!(model.gravity(), case.gravity);
    }
}

/// The paper's leg with a foot: a thigh, a shank and a foot with adult numbers (lengths,
/// masses and centres of mass in the proportions of de Leva's tables; moments about the
/// proximal joints I1 = 0.446, I2 = 0.161, I3 = 0.0119 kg m^2), released from
/// theta = (20, 10, 0) deg with the shank and foot moving. Over 20 s with DOP853 at
/// rtol = atol = 1e-10 the energy of the closed form, K + V at the sampled states, stays
/// within 1e-9 of its start relative to the energy above hanging rest, and so does the
/// run's own energy check.
#[test]
fn a_three_segment_leg_conserves_the_closed_form_energy_over_20_s() {
    use model_core::integrate::Method;
    use model_core::simulate::{simulate, SimulationOptions};
    let segment = |length: f64, mass: f64, com: f64, inertia_joint: f64| Segment {
        length,
        mass,
        com,
        offset: 0.0,
        inertia_cm: inertia_joint - mass * com * com,
        declared_about_com: false,
    };
    let mut case = Case {
        gravity: 9.81,
        segments: vec![
            segment(0.42, 10.3, 0.172, 0.446),
            segment(0.44, 3.2, 0.193, 0.161),
            segment(0.2, 1.0, 0.089, 0.0119),
        ],
        q: vec![20f64.to_radians(), 10f64.to_radians(), 0.0],
        w: vec![0.0, 1.0, -2.0],
    };
    let model = case.model();
    let x0: Vec<f64> = case.q.iter().chain(&case.w).copied().collect();
    let options = SimulationOptions::default()
        .with_method(Method::Dop853 {
            rtol: 1e-10,
            atol: 1e-10,
        })
        .sample_every(0.01);
    let run = simulate(&model, &x0, 20.0, &options).expect("a run");
    let samples = run.samples.as_ref().expect("samples");
    assert!(samples.len() > 1900, "{} samples", samples.len());

    let energy = |case: &Case| {
        let (k, v) = case.energies();
        k + v
    };
    let h0 = energy(&case);
    let (q0, w0) = (case.q.clone(), case.w.clone());
    case.q = vec![0.0; 3];
    case.w = vec![0.0; 3];
    let scale = h0 - energy(&case);
    assert!(scale > 1.0, "{scale} J above hanging rest");
    let mut worst: f64 = 0.0;
    for k in 0..samples.len() {
        let x = samples.state(k).expect("a sample");
        case.q = x[..3].to_vec();
        case.w = x[3..].to_vec();
        worst = worst.max((energy(&case) - h0).abs() / scale);
    }
    assert!(worst <= 1e-9, "closed-form energy drift {worst:e}");
    assert!(run.energy.max_drift <= 1e-9, "{:?}", run.energy);
    // The motion is not trivial: the leg swings through the vertical many times.
    let (first, last) = (
        samples.state(0).unwrap(),
        samples.state(samples.len() - 1).unwrap(),
    );
    assert_eq!(&first[..3], &q0[..]);
    assert_eq!(&first[3..], &w0[..]);
    assert!(last.iter().zip(&first).any(|(a, b)| (a - b).abs() > 1e-3));
}
