//! Walker files: a passive walker declared in TOML, checked by the rules and messages
//! of `limb_model!`'s walkers (`model_symbolic::declaration::validate_walker`), each
//! error at its line and column.
//!
//! ```toml
//! name = "compass"
//! gravity = 9.81              # m/s^2, or "9.81 m/s^2"
//!
//! [walker]
//! hip_mass = 10.0             # kg at the hip; zero when left out
//! foot_mass = 0.0             # kg at each foot; zero when left out
//! # dimensionless = true      # times in sqrt(L/g), lengths in L
//!
//! [[walker.segment]]          # one leg, from the hip down (both legs are the same)
//! name = "leg"
//! length = 1.0
//! mass = 5.0                  # zero allowed: a massless leg
//! com = 0.5                   # from the hip
//! inertia_cm = 0.0            # about the centre of mass, or inertia about the hip
//! ```
//!
//! One segment is a straight leg; two are a thigh and a shank with a knee that locks
//! when it straightens. The slope is not in the file: it is the parameter `gamma`,
//! given at run time (`limb walk --slope`). The numbers stay symbolic, named `g`,
//! `m_hip`, `m_foot` and, segment i from 1, `L{i}`, `m{i}`, `C{i}`, `I{i}`, with their
//! values in [`WalkerFile::values`]. The grammar is in `docs/conventions.md`
//! "Walkers".

use model_symbolic::calculus::substitute;
use model_symbolic::declaration;
use model_symbolic::walker::WalkerSpec;
use model_symbolic::{Expr, Symbol};
use std::collections::HashMap;
use std::path::Path;

use super::model_file::{file_errors, read, Declared, ModelFileError};

/// A walker read from a file.
#[derive(Clone, Debug)]
pub struct WalkerFile {
    /// `name = "..."`.
    pub name: String,
    /// The walker, its parameters symbolic (see the module documentation) and its slope
    /// the parameter `gamma`.
    pub spec: WalkerSpec,
    /// Every parameter's value (SI), in first-use order: g, m_hip, m_foot, then segment
    /// by segment L, m, C, I. The slope is not among them.
    pub values: Vec<(String, f64)>,
    /// The leg's segment names, from the hip down.
    pub segment_names: Vec<String>,
    /// True when times are in units of sqrt(L/g) and lengths of L.
    pub dimensionless: bool,
}

/// A walker that ships with limb, from `fixtures/models/`.
#[derive(Clone, Copy, Debug)]
pub struct ShippedWalker {
    /// The name `--model` accepts.
    pub name: &'static str,
    /// The file's name in `fixtures/models/`.
    pub file_name: &'static str,
    /// The file's text.
    pub text: &'static str,
}

const SHIPPED: [ShippedWalker; 2] = [
    ShippedWalker {
        name: "simplest",
        file_name: "simplest-walker.toml",
        text: include_str!("../../fixtures/models/simplest-walker.toml"),
    },
    ShippedWalker {
        name: "compass",
        file_name: "compass-walker.toml",
        text: include_str!("../../fixtures/models/compass-walker.toml"),
    },
];

/// The walker files that ship: the simplest walker (Garcia et al. 1998) and the compass
/// gait (Goswami et al. 1998), the numbers of `model_core::walk::builtin` as files.
pub fn shipped_walkers() -> &'static [ShippedWalker] {
    &SHIPPED
}

/// A path if the argument ends in `.toml` or contains a path separator.
fn is_path(argument: &str) -> bool {
    argument.ends_with(".toml") || argument.contains(['/', '\\'])
}

impl WalkerFile {
    /// Parses and checks a walker file's text; `origin` (a file name) starts each
    /// message. A chain file is [`ModelFileError::NotAWalker`].
    pub fn from_toml_str(text: &str, origin: &str) -> Result<WalkerFile, ModelFileError> {
        let invalid = |errors| ModelFileError::Invalid {
            origin: origin.to_string(),
            errors: file_errors(errors),
        };
        let read = read(text, origin)?;
        let decl = match read.declared {
            Declared::Walker { decl, .. } => decl,
            Declared::Chain(_) => {
                return Err(ModelFileError::NotAWalker {
                    origin: origin.to_string(),
                })
            }
        };
        let mut errors = read.errors;
        match declaration::validate_walker(&decl) {
            Ok(v) if errors.is_empty() => Ok(WalkerFile {
                name: read.name,
                spec: v.spec,
                values: v.values,
                segment_names: v.segment_names.into_iter().map(|n| n.text).collect(),
                dimensionless: v.dimensionless,
            }),
            Ok(_) => Err(invalid(errors)),
            Err(more) => {
                errors.extend(more);
                Err(invalid(errors))
            }
        }
    }

    /// Reads and checks the walker file at `path`; messages name the path as given.
    pub fn from_path(path: impl AsRef<Path>) -> Result<WalkerFile, ModelFileError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        if super::model_file::is_biomod(&origin) {
            // A bioMod declares a chain; limb reads no walkers from it.
            return Err(ModelFileError::NotAWalker { origin });
        }
        let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Read {
            path: origin.clone(),
            source,
        })?;
        Self::from_toml_str(&text, &origin)
    }

    /// The shipped walker file called `name`, if there is one.
    pub fn shipped(name: &str) -> Option<Result<WalkerFile, ModelFileError>> {
        let w = SHIPPED.iter().find(|w| w.name == name)?;
        Some(Self::from_toml_str(w.text, w.file_name))
    }

    /// The walker named on the command line, if it names one: Ok(None) for a name that
    /// is not a shipped walker and for a file that declares a chain, so that the caller
    /// can try a chain; a path that cannot be read, or a walker file with mistakes, is
    /// an error.
    pub fn load_if_walker(argument: &str) -> Result<Option<WalkerFile>, ModelFileError> {
        if !is_path(argument) {
            return Self::shipped(argument).transpose();
        }
        match Self::from_path(argument) {
            Ok(w) => Ok(Some(w)),
            Err(ModelFileError::NotAWalker { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// True when the leg has a knee (two segments).
    pub fn is_kneed(&self) -> bool {
        self.spec.leg.segments.len() > 1
    }

    /// The values as `RuntimeWalker::new` takes them, with the slope `gamma` (rad).
    pub fn values_at_slope(&self, slope: f64) -> Vec<(&str, f64)> {
        self.values
            .iter()
            .map(|(n, v)| (n.as_str(), *v))
            .chain([(declaration::SLOPE_PARAMETER, slope)])
            .collect()
    }

    /// The walker with its values folded in as numbers, the slope `gamma` left
    /// symbolic: the shipped walkers' equations as their papers write them. A whole
    /// number is folded in as an integer, so that a length of 1 or a mass of 0
    /// simplifies away exactly (as in `model_core::walk::builtin`).
    pub fn folded_spec(&self) -> WalkerSpec {
        let number = |x: f64| {
            if x.fract() == 0.0 && x.abs() < 1e15 {
                Expr::int(x as i64)
            } else {
                Expr::float(x)
            }
        };
        let values: HashMap<Symbol, Expr> = self
            .values
            .iter()
            .map(|(n, v)| (Symbol::param(n), number(*v)))
            .collect();
        let fold = |e: &Expr| substitute(e, &values);
        let mut spec = self.spec.clone();
        spec.gravity = fold(&spec.gravity);
        spec.hip_mass = fold(&spec.hip_mass);
        spec.leg.foot_mass = fold(&spec.leg.foot_mass);
        for s in &mut spec.leg.segments {
            s.length = fold(&s.length);
            s.mass = fold(&s.mass);
            s.com = fold(&s.com);
            s.inertia = fold(&s.inertia);
        }
        spec
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn errors(text: &str) -> Vec<String> {
        match WalkerFile::from_toml_str(text, "w.toml") {
            Ok(_) => Vec::new(),
            Err(e) => e.to_string().lines().map(String::from).collect(),
        }
    }

    const COMPASS: &str = "name = \"c\"\ngravity = 9.81\n[walker]\nhip_mass = 10\n[[walker.segment]]\nname = \"leg\"\nlength = 1.0\nmass = 5.0\ncom = 0.5\ninertia_cm = 0.0\n";

    #[test]
    fn a_walker_file_names_its_parameters_like_a_chain() {
        let w = WalkerFile::from_toml_str(COMPASS, "w.toml").unwrap();
        let names: Vec<&str> = w.values.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["g", "m_hip", "L1", "m1", "C1", "I1"]);
        assert!(w.spec.leg.foot_mass.is_zero());
        assert_eq!(w.spec.slope, Expr::sym(Symbol::param("gamma")));
        assert!(!w.dimensionless && !w.is_kneed());
        assert_eq!(w.values_at_slope(0.1).last(), Some(&("gamma", 0.1)));
    }

    #[test]
    fn every_mistake_is_listed_at_its_line_and_column() {
        let text = "name = \"c\"\ngravity = 9.81\n[walker]\nhip_mass = -1\nknee = 2\n[[walker.segment]]\nname = \"leg\"\nlength = 1.0\nmass = -5.0\ncom = 1.5\ninertia_cm = 0.0\n";
        assert_eq!(
            errors(text),
            [
                "w.toml:4:12: the hip mass (kg) of walker `c` must be zero or positive, got -1",
                "w.toml:5:1: unknown key `knee` in walker `c`; allowed: `hip_mass` (kg), `foot_mass` (kg), `dimensionless` and `[[walker.segment]]` tables (one or two, from the hip down); `name` and `gravity` go at the top of the file",
                "w.toml:9:8: the mass (kg) of segment `leg` must be zero or positive, got -5",
                "w.toml:10:7: the centre of mass of segment `leg` lies outside the segment: `com` is measured from the proximal joint and must be between 0 and the segment's length 1 m, got 1.5",
            ]
        );
    }

    #[test]
    fn a_walker_without_a_segment_has_no_contact_point() {
        let e = errors("name = \"c\"\ngravity = 9.81\n[walker]\nhip_mass = 10\n");
        assert_eq!(e.len(), 1, "{e:?}");
        assert!(
            e[0].starts_with("w.toml:3:2: walker `c` has no contact point"),
            "{e:?}"
        );
    }

    #[test]
    fn a_file_declares_a_chain_or_a_walker_not_both() {
        let text = format!(
            "{COMPASS}[[segment]]\nname = \"a\"\nlength = 1\nmass = 1\ncom = 0.5\ninertia = 1\n"
        );
        let e = errors(&text);
        assert_eq!(e.len(), 1, "{e:?}");
        assert!(
            e[0].starts_with("w.toml:11:3: a model file declares one model"),
            "{e:?}"
        );
        let chain = "name = \"a\"\ngravity = 9.81\n[[segment]]\nname = \"a\"\nlength = 1\nmass = 1\ncom = 0.5\ninertia = 1\n";
        assert!(matches!(
            WalkerFile::from_toml_str(chain, "a.toml"),
            Err(ModelFileError::NotAWalker { .. })
        ));
        assert!(matches!(
            super::super::model_file::ModelFile::from_toml_str(COMPASS, "w.toml"),
            Err(ModelFileError::IsAWalker { .. })
        ));
    }

    #[test]
    fn the_shipped_walker_files_read() {
        for w in shipped_walkers() {
            let file = WalkerFile::shipped(w.name).unwrap().unwrap();
            assert!(!file.is_kneed(), "{}", w.name);
        }
        assert!(
            WalkerFile::shipped("simplest")
                .unwrap()
                .unwrap()
                .dimensionless
        );
        assert!(WalkerFile::load_if_walker("paper-leg").unwrap().is_none());
    }
}
