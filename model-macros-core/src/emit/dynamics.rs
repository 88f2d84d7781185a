//! The right-hand side and the `Dynamics` and `Driven` impls: accelerations (explicit
//! for short chains, else solving M theta'' = f) under the torque inputs u, the state
//! and input Jacobians, M, f, the energies, the lengths, the linearisation, g and the
//! joint torques. The `Dynamics` methods are the motion with every input at zero.

use super::code::body;
use super::Model;
use model_symbolic::program::{ExplicitPrograms, JacobianPartsLayout, Program};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// The statements computing M and f, and the expressions of their entries (M row-major).
struct MassForces {
    stmts: TokenStream,
    mass: Vec<TokenStream>,
    forces: Vec<TokenStream>,
}

fn mass_forces(model: &Model) -> MassForces {
    let n = model.n;
    let p = &model.programs.mass_forces;
    let (stmts, out) = body(&p.function);
    let mass = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| out[p.layout.mass(i, j)].clone())
        .collect();
    let forces = (0..n).map(|i| out[p.layout.force(i)].clone()).collect();
    MassForces {
        stmts,
        mass,
        forces,
    }
}

/// The inherent `driven_accelerations_fixed(q, w, u)`: theta'' from the explicit
/// formulas, or by a Cholesky solve of M theta'' = f; and `accelerations_fixed(q, w)`,
/// the same with every input at zero; and `state_jacobian_with(q, w, u, jac)`.
pub fn accelerations_method(model: &Model) -> TokenStream {
    let n = model.n;
    let m = model.programs.inputs;
    let computation = match &model.programs.explicit {
        Some(ExplicitPrograms { accelerations, .. }) => {
            let (stmts, out) = body(&accelerations.function);
            let out = (0..n).map(|i| &out[accelerations.layout.segment(i)]);
            quote! {
                #stmts
                [#(#out),*]
            }
        }
        None => {
            let MassForces {
                stmts,
                mass,
                forces,
            } = mass_forces(model);
            let mass_rows = mass.chunks(n).map(|row| quote!([#(#row),*]));
            quote! {
                #stmts
                let m: [[f64; #n]; #n] = [#(#mass_rows),*];
                let f: [f64; #n] = [#(#forces),*];
                ::model_core::__private::Cholesky::factor(&m).solve(&f)
            }
        }
    };
    let rows = jacobian_rows(model);
    quote! {
        /// theta'' (rad/s^2) at (q, w) under the torque inputs `u` (N m).
        #[inline]
        pub fn driven_accelerations_fixed(&self, q: &[f64; #n], w: &[f64; #n], u: &[f64; #m]) -> [f64; #n] {
            let c = &self.consts;
            let _ = (c, u);
            #computation
        }

        /// theta'' (rad/s^2) at (q, w) with every torque input at zero.
        #[inline]
        pub fn accelerations_fixed(&self, q: &[f64; #n], w: &[f64; #n]) -> [f64; #n] {
            self.driven_accelerations_fixed(q, w, &[0.0; #m])
        }

        /// The 2N x 2N state Jacobian (row-major) under the torque inputs `u` (N m).
        #[doc(hidden)]
        pub fn state_jacobian_with(&self, q: &[f64; #n], w: &[f64; #n], u: &[f64; #m], jac: &mut [f64]) {
            let _ = (q, w, u);
            let jac = &mut jac[..4 * #n * #n];
            jac.fill(0.0);
            for i in 0..#n {
                jac[i * 2 * #n + #n + i] = 1.0;
            }
            #rows
        }
    }
}

/// The acceleration rows of the state Jacobian (the rows of theta'' in `jac`, 2N x 2N
/// row-major), from the explicit Jacobian or from its parts.
fn jacobian_rows(model: &Model) -> TokenStream {
    let n = model.n;
    let setup = quote! {
        let c = &self.consts;
        let _ = c;
    };
    match &model.programs.explicit {
        Some(ExplicitPrograms { jacobian, .. }) => {
            let (stmts, out) = body(&jacobian.function);
            let sets = (0..n).flat_map(|i| {
                let out = &out;
                (0..2 * n).map(move |k| {
                    let e = &out[jacobian.layout.entry(i, k)];
                    let at = (n + i) * 2 * n + k;
                    quote!(jac[#at] = #e;)
                })
            });
            quote! {
                #setup
                #stmts
                #(#sets)*
            }
        }
        None => {
            let rows = jacobian_from_parts(n, &model.programs.jacobian_parts);
            quote! {
                #setup
                #rows
            }
        }
    }
}

/// d theta'' / d theta_k = M^-1 (df/dtheta_k - dM/dtheta_k theta'') and
/// d theta'' / d omega_k = M^-1 df/domega_k, one Cholesky factorisation for all columns.
fn jacobian_from_parts(n: usize, parts: &Program<JacobianPartsLayout>) -> TokenStream {
    let (stmts, out) = body(&parts.function);
    let l = parts.layout;
    let idx: Vec<usize> = (0..n).collect();
    let m_rows = (0..n).map(|i| {
        let row = (0..n).map(|j| &out[l.mass(i, j)]);
        quote!([#(#row),*])
    });
    let f = (0..n).map(|i| &out[l.force(i)]);
    let mut cols = TokenStream::new();
    for k in 0..n {
        let rhs = (0..n).map(|i| {
            let dfi = &out[l.dforce_dq(i, k)];
            let terms = (0..n).map(|j| {
                let dm = &out[l.dmass_dq(k, i, j)];
                quote!(- #dm * a[#j])
            });
            quote!((#dfi #(#terms)*))
        });
        let rhs_w = (0..n).map(|i| {
            let e = &out[l.dforce_dw(i, k)];
            quote!(#e)
        });
        let col_q = format_ident!("col_q{}", k);
        let col_w = format_ident!("col_w{}", k);
        let kw = n + k;
        cols.extend(quote! {
            let #col_q = chol.solve(&[#(#rhs),*]);
            let #col_w = chol.solve(&[#(#rhs_w),*]);
            #( jac[(#n + #idx) * 2 * #n + #k] = #col_q[#idx]; )*
            #( jac[(#n + #idx) * 2 * #n + #kw] = #col_w[#idx]; )*
        });
    }
    quote! {
        #stmts
        let m: [[f64; #n]; #n] = [#(#m_rows),*];
        let chol = ::model_core::__private::Cholesky::factor(&m);
        let a = chol.solve(&[#(#f),*]);
        #cols
    }
}

/// The linearisation about the hanging rest position, parameter-only (all prelude).
fn linearisation_method(model: &Model) -> TokenStream {
    let n = model.n;
    let p = &model.programs.linearisation;
    let (_, out) = body(&p.function);
    let square = || (0..n).flat_map(|i| (0..n).map(move |j| (i, j)));
    let mass = square().map(|(i, j)| &out[p.layout.mass(i, j)]);
    let stiffness = square().map(|(i, j)| &out[p.layout.stiffness(i, j)]);
    quote! {
        fn linearisation(&self) -> ::model_core::__private::Linearisation {
            let c = &self.consts;
            let _ = c;
            ::model_core::__private::Linearisation {
                dof: #n,
                mass: vec![#(#mass),*],
                stiffness: vec![#(#stiffness),*],
            }
        }
    }
}

/// `impl Dynamics for <Name>`: each method from its program, `accelerations` through
/// the inherent [`accelerations_method`].
pub fn dynamics_impl(model: &Model) -> TokenStream {
    let n = model.n;
    let name = &model.name;
    let state_jacobian = state_jacobian_method(model);
    let mass_matrix = mass_matrix_method(model);
    let forces = forces_method(model);
    let kinetic_energy = kinetic_energy_method(model);
    let potential_energy = potential_energy_method(model);
    let energy = energy_method(model);
    let segment_lengths = segment_lengths_method(model);
    let linearisation = linearisation_method(model);
    let gravity = gravity_method(model);
    quote! {
        impl ::model_core::__private::Dynamics for #name {
            fn dof(&self) -> usize { #n }

            #[inline]
            fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]) {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
                acc[..#n].copy_from_slice(&self.accelerations_fixed(q, w));
            }

            #state_jacobian
            #mass_matrix
            #forces
            #kinetic_energy
            #potential_energy
            #energy
            #segment_lengths
            #linearisation
            #gravity
        }
    }
}

/// The 2N x 2N state Jacobian: d theta / d omega = I, then the acceleration rows, with
/// every input at zero.
fn state_jacobian_method(model: &Model) -> TokenStream {
    let n = model.n;
    let m = model.programs.inputs;
    quote! {
        fn state_jacobian(&self, q: &[f64], w: &[f64], jac: &mut [f64]) {
            let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
            let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
            self.state_jacobian_with(q, w, &[0.0; #m], jac);
        }
    }
}

/// M(q), row-major, from the mass-and-forces program at w = 0.
fn mass_matrix_method(model: &Model) -> TokenStream {
    let n = model.n;
    let m = model.programs.inputs;
    let MassForces { stmts, mass, .. } = mass_forces(model);
    quote! {
        fn mass_matrix(&self, q: &[f64], mass: &mut [f64]) {
            let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
            let w = [0.0f64; #n];
            let u = [0.0f64; #m];
            let _ = (q, w, u);
            let c = &self.consts;
            let _ = c;
            #stmts
            let entries: [f64; #n * #n] = [#(#mass),*];
            mass[..#n * #n].copy_from_slice(&entries);
        }
    }
}

/// f(q, w) with every input at zero, from the mass-and-forces program.
fn forces_method(model: &Model) -> TokenStream {
    let n = model.n;
    let m = model.programs.inputs;
    let MassForces { stmts, forces, .. } = mass_forces(model);
    quote! {
        fn forces(&self, q: &[f64], w: &[f64], forces: &mut [f64]) {
            let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
            let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
            let u = [0.0f64; #m];
            let _ = u;
            let c = &self.consts;
            let _ = c;
            #stmts
            let entries: [f64; #n] = [#(#forces),*];
            forces[..#n].copy_from_slice(&entries);
        }
    }
}

/// K(q, w) (J).
fn kinetic_energy_method(model: &Model) -> TokenStream {
    let n = model.n;
    let p = &model.programs.kinetic_energy;
    let (stmts, out) = body(&p.function);
    let value = &out[p.layout.value()];
    quote! {
        fn kinetic_energy(&self, q: &[f64], w: &[f64]) -> f64 {
            let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
            let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
            let _ = (q, w);
            let c = &self.consts;
            let _ = c;
            #stmts
            #value
        }
    }
}

/// V(q) (J).
fn potential_energy_method(model: &Model) -> TokenStream {
    let n = model.n;
    let p = &model.programs.potential_energy;
    let (stmts, out) = body(&p.function);
    let value = &out[p.layout.value()];
    quote! {
        fn potential_energy(&self, q: &[f64]) -> f64 {
            let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
            let _ = q;
            let c = &self.consts;
            let _ = c;
            #stmts
            #value
        }
    }
}

/// H = K + V (J), both programs in one body instead of the trait's two calls: the
/// simulation checks H at every step end. The same operations as K and V apart, so
/// the same bits.
fn energy_method(model: &Model) -> TokenStream {
    let n = model.n;
    let (k_stmts, k_out) = body(&model.programs.kinetic_energy.function);
    let k_value = &k_out[model.programs.kinetic_energy.layout.value()];
    let (v_stmts, v_out) = body(&model.programs.potential_energy.function);
    let v_value = &v_out[model.programs.potential_energy.layout.value()];
    quote! {
        fn energy(&self, q: &[f64], w: &[f64]) -> f64 {
            let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
            let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
            let _ = (q, w);
            let c = &self.consts;
            let _ = c;
            let kinetic: f64 = { #k_stmts #k_value };
            let potential: f64 = { #v_stmts #v_value };
            kinetic + potential
        }
    }
}

/// The segments' lengths (m), parameter-only (all prelude).
fn segment_lengths_method(model: &Model) -> TokenStream {
    let n = model.n;
    let p = &model.programs.lengths;
    let (_, out) = body(&p.function);
    let lengths = (0..n).map(|i| &out[p.layout.segment(i)]);
    quote! {
        fn segment_lengths(&self, lengths: &mut [f64]) {
            let c = &self.consts;
            let _ = c;
            lengths[..#n].copy_from_slice(&[#(#lengths),*]);
        }
    }
}

/// g (m/s^2), parameter-only (all prelude).
fn gravity_method(model: &Model) -> TokenStream {
    let p = &model.programs.gravity;
    let (_, out) = body(&p.function);
    let value = &out[p.layout.value()];
    quote! {
        fn gravity(&self) -> f64 {
            let c = &self.consts;
            let _ = c;
            #value
        }
    }
}

/// `impl Driven for <Name>`: the inputs, the joints' names, theta'' and the Jacobians
/// under the inputs, and the joint torques.
pub fn driven_impl(model: &Model) -> TokenStream {
    let n = model.n;
    let m = model.programs.inputs;
    let name = &model.name;
    let input_joints = &model.mech.input_joints;
    let mut joint_names: Vec<TokenStream> = (0..n).map(|_| quote!(None)).collect();
    for (joint, declared) in model.mech.spec.joints.iter().zip(&model.joint_names) {
        joint_names[joint.segment] = quote!(Some(#declared));
    }
    let input_rows = input_jacobian_rows(model);
    let torques = &model.programs.joint_torques;
    let (torque_stmts, torque_out) = body(&torques.function);
    let torque_out = (0..n).map(|j| &torque_out[torques.layout.segment(j)]);
    quote! {
        impl ::model_core::__private::Driven for #name {
            fn inputs(&self) -> usize { #m }

            fn input_joint(&self, k: usize) -> usize {
                const JOINTS: [usize; #m] = [#(#input_joints),*];
                JOINTS[k]
            }

            fn joint_name(&self, j: usize) -> ::core::option::Option<&str> {
                const NAMES: [::core::option::Option<&'static str>; #n] = [#(#joint_names),*];
                NAMES[j]
            }

            #[inline]
            fn driven_accelerations(&self, q: &[f64], w: &[f64], u: &[f64], acc: &mut [f64]) {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
                let u: &[f64; #m] = u.try_into().expect("u has one entry per input");
                acc[..#n].copy_from_slice(&self.driven_accelerations_fixed(q, w, u));
            }

            fn driven_jacobians(&self, q: &[f64], w: &[f64], u: &[f64], jac_x: &mut [f64], jac_u: &mut [f64]) {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
                let u: &[f64; #m] = u.try_into().expect("u has one entry per input");
                self.state_jacobian_with(q, w, u, jac_x);
                let jac_u = &mut jac_u[..2 * #n * #m];
                jac_u.fill(0.0);
                let c = &self.consts;
                let _ = c;
                #input_rows
            }

            fn joint_torques(&self, q: &[f64], w: &[f64], u: &[f64], tau: &mut [f64]) {
                let q: &[f64; #n] = q.try_into().expect("q has DOF entries");
                let w: &[f64; #n] = w.try_into().expect("w has DOF entries");
                let u: &[f64; #m] = u.try_into().expect("u has one entry per input");
                let _ = (q, w, u);
                let c = &self.consts;
                let _ = c;
                #torque_stmts
                tau[..#n].copy_from_slice(&[#(#torque_out),*]);
            }
        }
    }
}

/// The rows of theta'' in d x'/d u (2N x m, row-major): the explicit d theta''/d u, or
/// M^-1 df/du column by column.
fn input_jacobian_rows(model: &Model) -> TokenStream {
    let n = model.n;
    let m = model.programs.inputs;
    if m == 0 {
        return TokenStream::new();
    }
    let at = |i: usize, k: usize| (n + i) * m + k;
    match &model.programs.explicit {
        Some(ExplicitPrograms { input_jacobian, .. }) => {
            let (stmts, out) = body(&input_jacobian.function);
            let sets = (0..n).flat_map(|i| {
                let out = &out;
                (0..m).map(move |k| {
                    let e = &out[input_jacobian.layout.entry(i, k)];
                    let at = at(i, k);
                    quote!(jac_u[#at] = #e;)
                })
            });
            quote! {
                #stmts
                #(#sets)*
            }
        }
        None => {
            let MassForces { stmts, mass, .. } = mass_forces(model);
            let mass_rows = mass.chunks(n).map(|row| quote!([#(#row),*]));
            let du = &model.programs.dforces_du;
            let (du_stmts, du_out) = body(&du.function);
            let columns = (0..m).map(|k| {
                let col = (0..n).map(|i| &du_out[du.layout.entry(i, k)]);
                let targets = (0..n).map(|i| at(i, k));
                let idx = 0..n;
                quote! {
                    let column = chol.solve(&[#(#col),*]);
                    #( jac_u[#targets] = column[#idx]; )*
                }
            });
            quote! {
                let m: [[f64; #n]; #n] = {
                    #stmts
                    [#(#mass_rows),*]
                };
                let chol = ::model_core::__private::Cholesky::factor(&m);
                #du_stmts
                #(#columns)*
            }
        }
    }
}
