//! The derived equations as text, embedded by `limb_model!` at compile time.

use serde::Serialize;

/// One derived quantity: its name, canonical text and LaTeX.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Equation {
    /// Short name, e.g. `"K"`, `"a1"`, `"J[3][0]"`.
    pub name: &'static str,
    /// Which group it belongs to, e.g. `"energy"`, `"euler_lagrange"`, `"jacobian"`.
    pub group: &'static str,
    /// Canonical plain text of the right-hand side.
    pub text: &'static str,
    /// The same as LaTeX.
    pub latex: &'static str,
    /// The left-hand side as LaTeX.
    pub latex_name: &'static str,
}

/// All equations of one model, in derivation order.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct EquationSet {
    /// The model's name as declared.
    pub model: &'static str,
    /// Meaning of each symbol (coordinates and parameters), with units.
    pub symbols: &'static [(&'static str, &'static str)],
    /// The equations.
    pub equations: &'static [Equation],
}

impl EquationSet {
    /// The equation called `name`, if any.
    pub fn get(&self, name: &str) -> Option<&'static Equation> {
        self.equations.iter().find(|e| e.name == name)
    }
    /// All equations of one group, in order.
    pub fn group<'a>(&'a self, group: &'a str) -> impl Iterator<Item = &'static Equation> + 'a {
        self.equations.iter().filter(move |e| e.group == group)
    }
}

impl EquationSet {
    /// Plain text, grouped under `# group` headings, one `name = text` per line.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let mut group = "";
        for e in self.equations {
            if e.group != group {
                if !s.is_empty() {
                    s.push('\n');
                }
                s.push_str("# ");
                s.push_str(e.group);
                s.push('\n');
                group = e.group;
            }
            s.push_str(e.name);
            s.push_str(" = ");
            s.push_str(e.text);
            s.push('\n');
        }
        s
    }

    /// A LaTeX document body: one `align*` environment per group.
    pub fn to_latex(&self) -> String {
        let mut s = String::new();
        let mut group = "";
        for e in self.equations {
            if e.group != group {
                if !group.is_empty() {
                    s.push_str("\\end{align*}\n");
                }
                s.push_str(&format!("% {}\n\\begin{{align*}}\n", e.group));
                group = e.group;
            }
            s.push_str(&format!("{} &= {} \\\\\n", e.latex_name, e.latex));
        }
        if !group.is_empty() {
            s.push_str("\\end{align*}\n");
        }
        s
    }
}
