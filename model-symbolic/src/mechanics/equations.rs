//! The derived equations as named, grouped text and LaTeX: what the CLI prints, the
//! macro embeds, and the snapshot tests pin.

use crate::algebra::expr::{Expr, Node};
use crate::algebra::print::{latex, text};
use crate::mechanics::Mechanics;

/// One printed equation: `name = text`.
#[derive(Clone, Debug, PartialEq)]
pub struct PrintedEquation {
    /// Left-hand side, e.g. `K`, `a1`, `M[1][2]`.
    pub name: String,
    /// Group: energy, momenta, euler_lagrange, mass_matrix, forces, accelerations,
    /// paper_form, jacobian, linearisation.
    pub group: &'static str,
    /// Canonical text of the right-hand side.
    pub text: String,
    /// LaTeX of the right-hand side.
    pub latex: String,
    /// LaTeX of the left-hand side.
    pub latex_name: String,
    /// The canonical text of each term of the right-hand side, as a sum (a product or
    /// a note is one term): what a diff of two derivations compares.
    pub terms: Vec<String>,
}

/// The terms of `e` as a canonical sum, each printed on its own (its sign leading):
/// the constant first, if any, then the terms in canonical order.
pub fn sum_terms(e: &Expr) -> Vec<String> {
    match e.node() {
        Node::Add(constant, terms) => {
            let constant = (!constant.is_zero()).then(|| constant.to_string());
            constant
                .into_iter()
                .chain(terms.iter().map(|(t, c)| text(&t.scale(*c))))
                .collect()
        }
        _ => vec![text(e)],
    }
}

fn eq(name: String, latex_name: String, group: &'static str, e: &Expr) -> PrintedEquation {
    PrintedEquation {
        name,
        group,
        text: text(e),
        latex: latex(e),
        latex_name,
        terms: sum_terms(e),
    }
}

fn note(
    name: String,
    latex_name: String,
    group: &'static str,
    text_form: &str,
    latex_form: &str,
) -> PrintedEquation {
    PrintedEquation {
        name,
        group,
        text: text_form.to_string(),
        latex: latex_form.to_string(),
        latex_name,
        terms: vec![text_form.to_string()],
    }
}

/// All equations of a model in derivation order (1-based indices in names), group by
/// group.
pub fn printed_equations(m: &Mechanics) -> Vec<PrintedEquation> {
    let state = StateNames::new(m.dof);
    [
        energy(m),
        momenta(m),
        euler_lagrange(m),
        generalised_forces(m),
        mass_matrix(m),
        forces(m),
        accelerations(m),
        paper_form(m),
        forces_split(m),
        jacobian(m, &state),
        input_jacobian(m),
        linearisation(m),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// The names of the state variables (theta1..thetaN, omega1..omegaN) in text and
/// LaTeX, the columns of the Jacobian.
struct StateNames {
    text: Vec<String>,
    latex: Vec<String>,
}

impl StateNames {
    fn new(n: usize) -> StateNames {
        StateNames {
            text: (0..n)
                .map(|i| format!("theta{}", i + 1))
                .chain((0..n).map(|i| format!("omega{}", i + 1)))
                .collect(),
            latex: (0..n)
                .map(|i| format!("\\theta_{{{}}}", i + 1))
                .chain((0..n).map(|i| format!("\\dot{{\\theta}}_{{{}}}", i + 1)))
                .collect(),
        }
    }
}

/// K, V, L, E and H; H as a formula where M has no explicit inverse (N >= 3).
fn energy(m: &Mechanics) -> Vec<PrintedEquation> {
    let hamiltonian = match &m.hamiltonian {
        Some(h) => eq("H".into(), "H".into(), "energy", h),
        None => note(
            "H".into(),
            "H".into(),
            "energy",
            "p^T M(q)^-1 p/2 + V (M(q) below; evaluated numerically)",
            "\\tfrac{1}{2} p^{T} M(q)^{-1} p + V",
        ),
    };
    vec![
        eq("K".into(), "K".into(), "energy", &m.kinetic),
        eq("V".into(), "V".into(), "energy", &m.potential),
        eq("L".into(), "\\mathcal{L}".into(), "energy", &m.lagrangian),
        eq("E".into(), "E = K + V".into(), "energy", &m.energy),
        hamiltonian,
    ]
}

/// p_i = dL/domega_i.
fn momenta(m: &Mechanics) -> Vec<PrintedEquation> {
    (0..m.dof)
        .map(|i| {
            eq(
                format!("p{}", i + 1),
                format!("p_{{{}}}", i + 1),
                "momenta",
                &m.momentum_defs[i],
            )
        })
        .collect()
}

/// EL_i = d/dt dL/domega_i - dL/dtheta_i.
fn euler_lagrange(m: &Mechanics) -> Vec<PrintedEquation> {
    (0..m.dof)
        .map(|i| {
            eq(
                format!("EL{}", i + 1),
                format!("\\mathrm{{EL}}_{{{}}}", i + 1),
                "euler_lagrange",
                &m.euler_lagrange[i],
            )
        })
        .collect()
}

/// With joint elements: each joint's total torque tau_<name> and the generalised
/// forces Q_i, the right-hand sides of EL_i = Q_i (none without elements).
fn generalised_forces(m: &Mechanics) -> Vec<PrintedEquation> {
    if m.spec.joints.is_empty() {
        return Vec::new();
    }
    let mut out: Vec<PrintedEquation> = m
        .spec
        .joints
        .iter()
        .map(|j| {
            eq(
                format!("tau_{}", j.name),
                format!("\\tau_{{\\mathrm{{{}}}}}", j.name),
                "generalised_forces",
                &m.joint_torques[j.segment],
            )
        })
        .collect();
    out.extend(m.generalised_forces.iter().enumerate().map(|(i, q)| {
        eq(
            format!("Q{}", i + 1),
            format!("Q_{{{}}}", i + 1),
            "generalised_forces",
            q,
        )
    }));
    out
}

/// With torque inputs: d theta''_i / d u_k (N <= 2), or d f_i / d u_k (N >= 3, the
/// columns being M^-1 df/du).
fn input_jacobian(m: &Mechanics) -> Vec<PrintedEquation> {
    let mut out = Vec::new();
    for (k, u) in m.inputs.iter().enumerate() {
        for i in 0..m.dof {
            let (name, latex_name, e) = match &m.input_jacobian_explicit {
                Some(block) => (
                    format!("d(theta{}'')/d({})", i + 1, u.name),
                    format!(
                        "\\partial \\ddot{{\\theta}}_{{{}}} / \\partial {}",
                        i + 1,
                        crate::algebra::print::symbol_latex(u)
                    ),
                    &block[i][k],
                ),
                None => (
                    format!("d(f{})/d({})", i + 1, u.name),
                    format!(
                        "\\partial f_{{{}}} / \\partial {}",
                        i + 1,
                        crate::algebra::print::symbol_latex(u)
                    ),
                    &m.dforces_du[i][k],
                ),
            };
            out.push(eq(name, latex_name, "input_jacobian", e));
        }
    }
    out
}

/// M[i][j], row by row.
fn mass_matrix(m: &Mechanics) -> Vec<PrintedEquation> {
    square(m.dof)
        .map(|(i, j)| {
            eq(
                format!("M[{}][{}]", i + 1, j + 1),
                format!("M_{{{}{}}}", i + 1, j + 1),
                "mass_matrix",
                &m.mass_matrix[i][j],
            )
        })
        .collect()
}

/// f_i.
fn forces(m: &Mechanics) -> Vec<PrintedEquation> {
    (0..m.dof)
        .map(|i| {
            eq(
                format!("f{}", i + 1),
                format!("f_{{{}}}", i + 1),
                "forces",
                &m.forces[i],
            )
        })
        .collect()
}

/// Delta0 (N = 2) and theta_i'' in explicit form, or how they are solved (N >= 3).
fn accelerations(m: &Mechanics) -> Vec<PrintedEquation> {
    let mut out = Vec::new();
    if let Some((sym, def)) = &m.delta0 {
        out.push(eq(
            sym.name.to_string(),
            "\\Delta_{0}".into(),
            "accelerations",
            def,
        ));
    }
    match &m.explicit_accelerations {
        Some(acc) => {
            for (i, a) in acc.iter().enumerate() {
                out.push(eq(
                    format!("theta{}''", i + 1),
                    format!("\\ddot{{\\theta}}_{{{}}}", i + 1),
                    "accelerations",
                    a,
                ));
            }
        }
        None => out.push(note(
            "theta''".into(),
            "\\ddot{\\theta}".into(),
            "accelerations",
            "M(q)^-1 f(q, omega), solved numerically (Cholesky) from M and f above",
            "M(q)^{-1} f(q, \\dot{\\theta})",
        )),
    }
    out
}

/// The paper's form of theta'' with a1..a6 (N = 2 only; Eq. 30-31).
fn paper_form(m: &Mechanics) -> Vec<PrintedEquation> {
    let Some(pf) = &m.paper_form else {
        return Vec::new();
    };
    let (text_b, latex_b) = match pf.sources {
        Some(_) => ([" + b1", " + b2"], [" + b_{1}", " + b_{2}"]),
        None => ([""; 2], [""; 2]),
    };
    let mut out = vec![
        note(
            "theta1''".into(),
            "\\ddot{\\theta}_{1}".into(),
            "paper_form",
            &format!("a1 - a2*omega1^2 - a3*omega2^2{}", text_b[0]),
            &format!("a_{{1}} - a_{{2}} \\dot{{\\theta}}_{{1}}^{{2}} - a_{{3}} \\dot{{\\theta}}_{{2}}^{{2}}{}", latex_b[0]),
        ),
        note(
            "theta2''".into(),
            "\\ddot{\\theta}_{2}".into(),
            "paper_form",
            &format!("a4 + a5*omega1^2 + a6*omega2^2{}", text_b[1]),
            &format!("a_{{4}} + a_{{5}} \\dot{{\\theta}}_{{1}}^{{2}} + a_{{6}} \\dot{{\\theta}}_{{2}}^{{2}}{}", latex_b[1]),
        ),
    ];
    for (k, a) in pf.a.iter().enumerate() {
        out.push(eq(
            format!("a{}", k + 1),
            format!("a_{{{}}}", k + 1),
            "paper_form",
            a,
        ));
    }
    for (k, b) in pf.sources.iter().flatten().enumerate() {
        out.push(eq(
            format!("b{}", k + 1),
            format!("b_{{{}}}", k + 1),
            "paper_form",
            b,
        ));
    }
    out
}

/// The general form theta_i'' = a_i0 + sum_j a_ij w_j^2 through
/// f = f0 + sum_j F_j w_j^2: f0[i] followed by its row F[i][..].
fn forces_split(m: &Mechanics) -> Vec<PrintedEquation> {
    let n = m.dof;
    let mut out = Vec::new();
    for i in 0..n {
        out.push(eq(
            format!("f0[{}]", i + 1),
            format!("f^{{(0)}}_{{{}}}", i + 1),
            "forces_split",
            &m.forces_gravity[i],
        ));
        for j in 0..n {
            out.push(eq(
                format!("F[{}][{}]", i + 1, j + 1),
                format!("F_{{{}{}}}", i + 1, j + 1),
                "forces_split",
                &m.forces_velocity_squared[i][j],
            ));
        }
    }
    out
}

/// The acceleration rows of the state Jacobian: explicit (N <= 2), or the formula and
/// the parts it is built from.
fn jacobian(m: &Mechanics, state: &StateNames) -> Vec<PrintedEquation> {
    match &m.jacobian_explicit {
        Some(block) => explicit_jacobian(block, state),
        None => jacobian_from_parts(m, state),
    }
}

/// d(theta_i'')/dx_k, row by row.
fn explicit_jacobian(block: &[Vec<Expr>], state: &StateNames) -> Vec<PrintedEquation> {
    let mut out = Vec::new();
    for (i, row) in block.iter().enumerate() {
        for (k, e) in row.iter().enumerate() {
            out.push(eq(
                format!("d(theta{}'')/d({})", i + 1, state.text[k]),
                format!(
                    "\\partial \\ddot{{\\theta}}_{{{}}} / \\partial {}",
                    i + 1,
                    state.latex[k]
                ),
                "jacobian",
                e,
            ));
        }
    }
    out
}

/// d theta''/dx = M^-1 (df/dx - (dM/dx) theta''), then df_i/dtheta_k and df_i/domega_k
/// row by row, then the non-zero dM_ij/dtheta_k of the upper triangle (M is symmetric).
fn jacobian_from_parts(m: &Mechanics, state: &StateNames) -> Vec<PrintedEquation> {
    let n = m.dof;
    let mut out = vec![note(
        "d(theta'')/dx".into(),
        "\\partial \\ddot{\\theta} / \\partial x".into(),
        "jacobian",
        "M^-1 (df/dx - (dM/dx) theta''), with df/dq, df/domega and dM/dq below",
        "M^{-1} \\left(\\partial f/\\partial x - (\\partial M/\\partial x) \\ddot{\\theta}\\right)",
    )];
    let dforce = |i: usize, x: usize, e: &Expr| {
        eq(
            format!("d(f{})/d({})", i + 1, state.text[x]),
            format!("\\partial f_{{{}}} / \\partial {}", i + 1, state.latex[x]),
            "jacobian",
            e,
        )
    };
    for i in 0..n {
        for k in 0..n {
            out.push(dforce(i, k, &m.dforces_dq[i][k]));
        }
        for k in 0..n {
            out.push(dforce(i, n + k, &m.dforces_dw[i][k]));
        }
    }
    for k in 0..n {
        for i in 0..n {
            for j in i..n {
                let e = &m.dmass_dq[k][i][j];
                if !e.is_zero() {
                    out.push(eq(
                        format!("d(M[{}][{}])/d({})", i + 1, j + 1, state.text[k]),
                        format!(
                            "\\partial M_{{{}{}}} / \\partial {}",
                            i + 1,
                            j + 1,
                            state.latex[k]
                        ),
                        "jacobian",
                        e,
                    ));
                }
            }
        }
    }
    out
}

/// M0[i][j] = M(0) and K0[i][j] = d^2 V/dq^2 at rest (Eq. 33-34), each row by row.
fn linearisation(m: &Mechanics) -> Vec<PrintedEquation> {
    let n = m.dof;
    let mass = square(n).map(|(i, j)| {
        eq(
            format!("M0[{}][{}]", i + 1, j + 1),
            format!("M^{{(0)}}_{{{}{}}}", i + 1, j + 1),
            "linearisation",
            &m.linear_mass[i][j],
        )
    });
    let stiffness = square(n).map(|(i, j)| {
        eq(
            format!("K0[{}][{}]", i + 1, j + 1),
            format!("K^{{(0)}}_{{{}{}}}", i + 1, j + 1),
            "linearisation",
            &m.linear_stiffness[i][j],
        )
    });
    mass.chain(stiffness).collect()
}

/// All (i, j) with i, j < n, row by row.
fn square(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n).flat_map(move |i| (0..n).map(move |j| (i, j)))
}

/// The equations as plain text, one `name = text` per line, grouped with headings.
pub fn render_text(eqs: &[PrintedEquation]) -> String {
    let mut s = String::new();
    let mut group = "";
    for e in eqs {
        if e.group != group {
            if !s.is_empty() {
                s.push('\n');
            }
            s.push_str(&format!("# {}\n", e.group));
            group = e.group;
        }
        s.push_str(&format!("{} = {}\n", e.name, e.text));
    }
    s
}
