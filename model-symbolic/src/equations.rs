//! The derived equations as named, grouped text and LaTeX: what the CLI prints, the
//! macro embeds, and the snapshot tests pin.

use crate::expr::Expr;
use crate::mechanics::Mechanics;
use crate::print::{latex, text};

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
}

fn eq(name: String, latex_name: String, group: &'static str, e: &Expr) -> PrintedEquation {
    PrintedEquation {
        name,
        group,
        text: text(e),
        latex: latex(e),
        latex_name,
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
    }
}

/// All equations of a model in derivation order (1-based indices in names).
pub fn printed_equations(m: &Mechanics) -> Vec<PrintedEquation> {
    let n = m.dof;
    let mut out = Vec::new();
    out.push(eq("K".into(), "K".into(), "energy", &m.kinetic));
    out.push(eq("V".into(), "V".into(), "energy", &m.potential));
    out.push(eq(
        "L".into(),
        "\\mathcal{L}".into(),
        "energy",
        &m.lagrangian,
    ));
    out.push(eq("E".into(), "E = K + V".into(), "energy", &m.energy));
    match &m.hamiltonian {
        Some(h) => out.push(eq("H".into(), "H".into(), "energy", h)),
        None => out.push(note(
            "H".into(),
            "H".into(),
            "energy",
            "p^T M(q)^-1 p/2 + V (M(q) below; evaluated numerically)",
            "\\tfrac{1}{2} p^{T} M(q)^{-1} p + V",
        )),
    }
    for i in 0..n {
        out.push(eq(
            format!("p{}", i + 1),
            format!("p_{{{}}}", i + 1),
            "momenta",
            &m.momentum_defs[i],
        ));
    }
    for i in 0..n {
        out.push(eq(
            format!("EL{}", i + 1),
            format!("\\mathrm{{EL}}_{{{}}}", i + 1),
            "euler_lagrange",
            &m.euler_lagrange[i],
        ));
    }
    for i in 0..n {
        for j in 0..n {
            out.push(eq(
                format!("M[{}][{}]", i + 1, j + 1),
                format!("M_{{{}{}}}", i + 1, j + 1),
                "mass_matrix",
                &m.mass_matrix[i][j],
            ));
        }
    }
    for i in 0..n {
        out.push(eq(
            format!("f{}", i + 1),
            format!("f_{{{}}}", i + 1),
            "forces",
            &m.forces[i],
        ));
    }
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
    if let Some(pf) = &m.paper_form {
        out.push(note(
            "theta1''".into(),
            "\\ddot{\\theta}_{1}".into(),
            "paper_form",
            "a1 - a2*omega1^2 - a3*omega2^2",
            "a_{1} - a_{2} \\dot{\\theta}_{1}^{2} - a_{3} \\dot{\\theta}_{2}^{2}",
        ));
        out.push(note(
            "theta2''".into(),
            "\\ddot{\\theta}_{2}".into(),
            "paper_form",
            "a4 + a5*omega1^2 + a6*omega2^2",
            "a_{4} + a_{5} \\dot{\\theta}_{1}^{2} + a_{6} \\dot{\\theta}_{2}^{2}",
        ));
        for (k, a) in pf.a.iter().enumerate() {
            out.push(eq(
                format!("a{}", k + 1),
                format!("a_{{{}}}", k + 1),
                "paper_form",
                a,
            ));
        }
    }
    // The general form theta_i'' = a_i0 + sum_j a_ij w_j^2 through f = f0 + sum_j F_j w_j^2.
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
    let state_names: Vec<String> = (0..n)
        .map(|i| format!("theta{}", i + 1))
        .chain((0..n).map(|i| format!("omega{}", i + 1)))
        .collect();
    let state_latex: Vec<String> = (0..n)
        .map(|i| format!("\\theta_{{{}}}", i + 1))
        .chain((0..n).map(|i| format!("\\dot{{\\theta}}_{{{}}}", i + 1)))
        .collect();
    match &m.jacobian_explicit {
        Some(block) => {
            for (i, row) in block.iter().enumerate() {
                for (k, e) in row.iter().enumerate() {
                    out.push(eq(
                        format!("d(theta{}'')/d({})", i + 1, state_names[k]),
                        format!(
                            "\\partial \\ddot{{\\theta}}_{{{}}} / \\partial {}",
                            i + 1,
                            state_latex[k]
                        ),
                        "jacobian",
                        e,
                    ));
                }
            }
        }
        None => {
            out.push(note(
                "d(theta'')/dx".into(),
                "\\partial \\ddot{\\theta} / \\partial x".into(),
                "jacobian",
                "M^-1 (df/dx - (dM/dx) theta''), with df/dq, df/domega and dM/dq below",
                "M^{-1} \\left(\\partial f/\\partial x - (\\partial M/\\partial x) \\ddot{\\theta}\\right)",
            ));
            for i in 0..n {
                for k in 0..n {
                    out.push(eq(
                        format!("d(f{})/d({})", i + 1, state_names[k]),
                        format!("\\partial f_{{{}}} / \\partial {}", i + 1, state_latex[k]),
                        "jacobian",
                        &m.dforces_dq[i][k],
                    ));
                }
                for k in 0..n {
                    out.push(eq(
                        format!("d(f{})/d({})", i + 1, state_names[n + k]),
                        format!(
                            "\\partial f_{{{}}} / \\partial {}",
                            i + 1,
                            state_latex[n + k]
                        ),
                        "jacobian",
                        &m.dforces_dw[i][k],
                    ));
                }
            }
            for k in 0..n {
                for i in 0..n {
                    for j in i..n {
                        let e = &m.dmass_dq[k][i][j];
                        if !e.is_zero() {
                            out.push(eq(
                                format!("d(M[{}][{}])/d({})", i + 1, j + 1, state_names[k]),
                                format!(
                                    "\\partial M_{{{}{}}} / \\partial {}",
                                    i + 1,
                                    j + 1,
                                    state_latex[k]
                                ),
                                "jacobian",
                                e,
                            ));
                        }
                    }
                }
            }
        }
    }
    for i in 0..n {
        for j in 0..n {
            out.push(eq(
                format!("M0[{}][{}]", i + 1, j + 1),
                format!("M^{{(0)}}_{{{}{}}}", i + 1, j + 1),
                "linearisation",
                &m.linear_mass[i][j],
            ));
        }
    }
    for i in 0..n {
        for j in 0..n {
            out.push(eq(
                format!("K0[{}][{}]", i + 1, j + 1),
                format!("K^{{(0)}}_{{{}{}}}", i + 1, j + 1),
                "linearisation",
                &m.linear_stiffness[i][j],
            ));
        }
    }
    out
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
