//! Robustness suites (paper Table 5, Colosseum / RLBench-OG; reference note §3): `none` is the
//! clean benchmark; a factor name evaluates under that one perturbation; `og` evaluates under
//! each factor in turn (one condition per factor, as Colosseum reports them), occlusion
//! included. Scene seeds are the same under every condition, so conditions are paired.

use tvve_sim::Perturbation;

use crate::EvalError;

/// Which perturbations an evaluation runs under.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Suite {
    /// No perturbation.
    None,
    /// Every factor, one at a time.
    Og,
    /// One factor.
    Factor(Perturbation),
}

impl Suite {
    /// Parses `none`, `og` or a factor name.
    pub fn parse(name: &str) -> Result<Suite, EvalError> {
        match name {
            "none" => Ok(Suite::None),
            "og" => Ok(Suite::Og),
            other => Perturbation::from_name(other)
                .map(Suite::Factor)
                .ok_or_else(|| {
                    let names: Vec<_> = Perturbation::ALL.iter().map(|p| p.name()).collect();
                    EvalError::option(
                        "--suite",
                        format!(
                            "`{other}`: expected none, og or one of {}",
                            names.join(", ")
                        ),
                    )
                }),
        }
    }

    /// The name tables and JSON use.
    pub fn name(&self) -> String {
        match self {
            Suite::None => "none".into(),
            Suite::Og => "og".into(),
            Suite::Factor(p) => p.name().into(),
        }
    }

    /// The conditions evaluated: (label, factors applied).
    pub fn conditions(&self) -> Vec<(String, Vec<Perturbation>)> {
        match self {
            Suite::None => vec![("none".into(), Vec::new())],
            Suite::Og => Perturbation::ALL
                .iter()
                .map(|p| (p.name().to_string(), vec![*p]))
                .collect(),
            Suite::Factor(p) => vec![(p.name().into(), vec![*p])],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_og_has_every_factor() {
        for s in ["none", "og", "light_color", "occlusion"] {
            assert_eq!(Suite::parse(s).unwrap().name(), s);
        }
        assert_eq!(Suite::Og.conditions().len(), Perturbation::ALL.len());
        let err = Suite::parse("fog").unwrap_err().to_string();
        assert!(err.contains("--suite") && err.contains("fog") && err.contains("camera_pose"));
    }
}
