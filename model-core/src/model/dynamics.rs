//! The interface between derived mechanics and the numerical code.
//!
//! [`OdeSystem`] is the integrators' view: any first-order system x' = f(t, x).
//! [`Dynamics`] is the mechanics view that the `limb_model!` macro implements for a
//! planar chain of N segments: generalised coordinates q = (theta_1..theta_N) in rad,
//! measured from the downward vertical, positive forward, each segment's absolute angle;
//! velocities w = (omega_1..omega_N) in rad/s. The first-order state is
//! x = (q_1..q_N, w_1..w_N). SI units throughout.

/// A first-order ODE system x' = f(t, x) of fixed dimension.
pub trait OdeSystem {
    /// Dimension of the state vector.
    fn dim(&self) -> usize;
    /// Writes f(t, x) into `dx` (both of length [`OdeSystem::dim`]).
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]);
    /// Writes the Jacobian df/dx, row-major (`jac[i * dim + j] = d f_i / d x_j`).
    ///
    /// The default uses central finite differences; implementations with an exact
    /// Jacobian (the generated mechanics) override it.
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) {
        finite_difference_jacobian(self, t, x, jac)
    }
}

/// Central-difference Jacobian of any [`OdeSystem`], step scaled to each component.
pub fn finite_difference_jacobian<S: OdeSystem + ?Sized>(
    system: &S,
    t: f64,
    x: &[f64],
    jac: &mut [f64],
) {
    let n = system.dim();
    let mut xp = x.to_vec();
    let mut fp = vec![0.0; n];
    let mut fm = vec![0.0; n];
    for j in 0..n {
        let h = 1e-6 * x[j].abs().max(1.0);
        xp[j] = x[j] + h;
        system.rhs(t, &xp, &mut fp);
        xp[j] = x[j] - h;
        system.rhs(t, &xp, &mut fm);
        xp[j] = x[j];
        for i in 0..n {
            jac[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
}

/// The linearisation of a chain about the hanging equilibrium q = 0, w = 0:
/// M0 q'' + K0 q = 0, both N x N, row-major. M0 in kg m^2, K0 in N m / rad.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearisation {
    /// Number of degrees of freedom N.
    pub dof: usize,
    /// Mass matrix M(0), row-major, kg m^2.
    pub mass: Vec<f64>,
    /// Stiffness matrix d^2 V / dq^2 at q = 0, row-major, N m / rad.
    pub stiffness: Vec<f64>,
}

/// Mechanics of a planar open chain hanging from a fixed pivot, as derived by the
/// `limb_model!` macro. All slices have length [`Dynamics::dof`] (N) unless stated.
///
/// The equations of motion are M(q) q'' = f(q, w) (the Euler-Lagrange equations,
/// paper Eq. 28-29 for N = 2), with f holding the gravity and velocity-squared terms.
pub trait Dynamics {
    /// Number of segments N (degrees of freedom).
    fn dof(&self) -> usize;
    /// Explicit accelerations q'' (rad/s^2) at (q, w).
    fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]);
    /// Jacobian of the first-order system x' = (w, q''(q, w)), 2N x 2N row-major.
    fn state_jacobian(&self, q: &[f64], w: &[f64], jac: &mut [f64]);
    /// Mass matrix M(q), N x N row-major, kg m^2.
    fn mass_matrix(&self, q: &[f64], mass: &mut [f64]);
    /// Right-hand side f(q, w) of M(q) q'' = f, N m.
    fn forces(&self, q: &[f64], w: &[f64], forces: &mut [f64]);
    /// Kinetic energy K (J).
    fn kinetic_energy(&self, q: &[f64], w: &[f64]) -> f64;
    /// Potential energy V (J), zero level at the pivot (so V < 0 hanging at rest).
    fn potential_energy(&self, q: &[f64]) -> f64;
    /// Segment lengths L_1..L_N (m).
    fn segment_lengths(&self, lengths: &mut [f64]);
    /// Linearisation about the hanging equilibrium.
    fn linearisation(&self) -> Linearisation;
    /// Gravitational acceleration g (m/s^2).
    fn gravity(&self) -> f64;

    /// Total energy H = K + V (J), the conserved Hamiltonian (paper Eq. 23, 25).
    fn energy(&self, q: &[f64], w: &[f64]) -> f64 {
        self.kinetic_energy(q, w) + self.potential_energy(q)
    }
    /// Lagrangian L = K - V (J), paper Eq. 22.
    fn lagrangian(&self, q: &[f64], w: &[f64]) -> f64 {
        self.kinetic_energy(q, w) - self.potential_energy(q)
    }
}

/// Adapts a [`Dynamics`] to the integrators' [`OdeSystem`] with state x = (q, w).
#[derive(Clone, Copy, Debug)]
pub struct FirstOrder<'a, D: ?Sized>(pub &'a D);

impl<D: Dynamics + ?Sized> OdeSystem for FirstOrder<'_, D> {
    fn dim(&self) -> usize {
        2 * self.0.dof()
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let n = self.0.dof();
        let (q, w) = x.split_at(n);
        let (dq, dw) = dx.split_at_mut(n);
        dq.copy_from_slice(w);
        self.0.accelerations(q, w, dw);
    }
    fn jacobian(&self, _t: f64, x: &[f64], jac: &mut [f64]) {
        let n = self.0.dof();
        let (q, w) = x.split_at(n);
        self.0.state_jacobian(q, w, jac);
    }
}

impl<D: Dynamics + ?Sized> Dynamics for &D {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]) {
        (**self).accelerations(q, w, acc)
    }
    fn state_jacobian(&self, q: &[f64], w: &[f64], jac: &mut [f64]) {
        (**self).state_jacobian(q, w, jac)
    }
    fn mass_matrix(&self, q: &[f64], mass: &mut [f64]) {
        (**self).mass_matrix(q, mass)
    }
    fn forces(&self, q: &[f64], w: &[f64], forces: &mut [f64]) {
        (**self).forces(q, w, forces)
    }
    fn kinetic_energy(&self, q: &[f64], w: &[f64]) -> f64 {
        (**self).kinetic_energy(q, w)
    }
    fn potential_energy(&self, q: &[f64]) -> f64 {
        (**self).potential_energy(q)
    }
    fn segment_lengths(&self, lengths: &mut [f64]) {
        (**self).segment_lengths(lengths)
    }
    fn linearisation(&self) -> Linearisation {
        (**self).linearisation()
    }
    fn gravity(&self) -> f64 {
        (**self).gravity()
    }
}

/// What a relative energy drift is measured against: the energy of the initial state
/// above the chain hanging at rest, H(x0) - V(q = 0) (J). Relative to |H| alone a
/// drift would hide behind the large constant in V (its zero level is at the pivot),
/// so the simulations and the chaos runs both divide by this scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyScale {
    /// H(x0) = K + V at the initial state (J).
    pub initial_j: f64,
    /// V(q = 0): the potential energy of the chain hanging at rest (J), the smallest
    /// energy the chain can have.
    pub hanging_potential_j: f64,
}

impl EnergyScale {
    /// The scale of a run of `model` from `x0` = (q, w) (rad, rad/s).
    pub fn of<D: Dynamics + ?Sized>(model: &D, x0: &[f64]) -> Self {
        let dof = model.dof();
        EnergyScale {
            initial_j: model.energy(&x0[..dof], &x0[dof..]),
            hanging_potential_j: model.potential_energy(&vec![0.0; dof]),
        }
    }

    /// H(x0) - V(q = 0) (J): zero only for the chain hanging at rest.
    pub fn scale_j(&self) -> f64 {
        self.initial_j - self.hanging_potential_j
    }

    /// An energy error (J) relative to the scale (dimensionless). At a zero scale (the
    /// chain at rest, nothing to be relative to) no error gives 0 and any error gives
    /// infinity, rather than a finite number that would read as a measurement.
    pub fn relative_drift(&self, error_j: f64) -> f64 {
        let scale = self.scale_j();
        if scale > 0.0 {
            error_j / scale
        } else if error_j == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point mass m = 2 kg on a massless rod L = 0.5 m, g = 10 m/s^2: K = m L^2 w^2 / 2,
    /// V = -m g L cos q.
    struct Pendulum;

    impl Dynamics for Pendulum {
        fn dof(&self) -> usize {
            1
        }
        fn accelerations(&self, q: &[f64], _w: &[f64], acc: &mut [f64]) {
            acc[0] = -20.0 * q[0].sin();
        }
        fn state_jacobian(&self, q: &[f64], _w: &[f64], jac: &mut [f64]) {
            jac.copy_from_slice(&[0.0, 1.0, -20.0 * q[0].cos(), 0.0]);
        }
        fn mass_matrix(&self, _q: &[f64], mass: &mut [f64]) {
            mass[0] = 0.5;
        }
        fn forces(&self, q: &[f64], _w: &[f64], forces: &mut [f64]) {
            forces[0] = -10.0 * q[0].sin();
        }
        fn kinetic_energy(&self, _q: &[f64], w: &[f64]) -> f64 {
            0.25 * w[0] * w[0]
        }
        fn potential_energy(&self, q: &[f64]) -> f64 {
            -10.0 * q[0].cos()
        }
        fn segment_lengths(&self, lengths: &mut [f64]) {
            lengths[0] = 0.5;
        }
        fn linearisation(&self) -> Linearisation {
            Linearisation {
                dof: 1,
                mass: vec![0.5],
                stiffness: vec![10.0],
            }
        }
        fn gravity(&self) -> f64 {
            10.0
        }
    }

    #[test]
    fn energy_scale_is_the_energy_above_hanging_rest() {
        // Released at rest from 60 deg: H - V(0) = m g L (1 - cos 60 deg) = 5 J.
        let scale = EnergyScale::of(&Pendulum, &[std::f64::consts::FRAC_PI_3, 0.0]);
        assert_eq!(scale.hanging_potential_j, -10.0);
        assert!((scale.scale_j() - 5.0).abs() < 1e-14);
        assert!((scale.relative_drift(1e-3) - 2e-4).abs() < 1e-18);
        // Through the bottom at 2 rad/s: K = 1 J above rest.
        let moving = EnergyScale::of(&Pendulum, &[0.0, 2.0]);
        assert_eq!(moving.scale_j(), 1.0);
    }

    #[test]
    fn drift_at_a_zero_scale_is_zero_or_infinite() {
        let rest = EnergyScale::of(&Pendulum, &[0.0, 0.0]);
        assert_eq!(rest.scale_j(), 0.0);
        assert_eq!(rest.relative_drift(0.0), 0.0);
        assert_eq!(rest.relative_drift(1e-300), f64::INFINITY);
        assert!(rest.relative_drift(f64::NAN).is_infinite());
    }
}
