//! Which part of the builds a scenario's disagreement points at. With the linear model, an exact
//! build with finite rotations and a build with a numerical error side by side, the build that is
//! in every failing pair and in no passing one is the one at fault, and its role names the cause.

use super::{ScenarioVerdict, Status};

/// What a build stands for in a comparison of three.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The linear model's equations (the analytic build).
    Equations,
    /// The exact rigid body with finite rotations (the nonlinear build).
    Geometry,
    /// A build with a numerical error (the multibody build, an external build).
    Numerics,
}

/// Where a scenario's disagreement comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Attribution {
    /// The cause.
    pub cause: Role,
    /// The sentence the verdict text gives.
    pub text: String,
}

impl Role {
    fn word(self) -> &'static str {
        match self {
            Role::Equations => "the equations",
            Role::Geometry => "the geometry",
            Role::Numerics => "the numerics",
        }
    }
}

/// The cause of the failing equation checks among one scenario's `verdicts`, each build given
/// its role by `role`: the build that every failing pair has and no passing pair has. Between a
/// linear and a numerical build that each agree with the exact build but not with each other,
/// it is the geometry: the finite-rotation floor and the numerical error together exceed the
/// budget. `None` when every pair passes, or no single build explains the failures (fewer than
/// three builds, or all pairs failing).
pub fn attribute(verdicts: &[ScenarioVerdict], role: impl Fn(&str) -> Role) -> Option<Attribution> {
    let fails = |v: &&ScenarioVerdict| v.gate() == Status::Fail;
    let failing: Vec<&ScenarioVerdict> = verdicts.iter().filter(fails).collect();
    let passing: Vec<&ScenarioVerdict> = verdicts
        .iter()
        .filter(|v| v.gate() == Status::Pass)
        .collect();
    if failing.is_empty() || passing.is_empty() {
        return None;
    }
    let has = |v: &ScenarioVerdict, b: &str| v.reference == b || v.candidate == b;
    let pair = |v: &ScenarioVerdict| format!("{} vs {}", v.reference, v.candidate);
    let agree: Vec<String> = passing.iter().map(|v| pair(v)).collect();
    let suspect = [&failing[0].reference, &failing[0].candidate]
        .into_iter()
        .find(|b| failing.iter().all(|v| has(v, b)) && !passing.iter().any(|v| has(v, b)));
    let (cause, why) = match suspect {
        Some(b) => {
            let others: Vec<String> = failing.iter().map(|v| pair(v)).collect();
            (
                role(b),
                format!(
                    "{b} departs ({}) while {} agree",
                    others.join(", "),
                    agree.join(", ")
                ),
            )
        }
        None if failing.len() == 1 => {
            let v = failing[0];
            let roles = [role(&v.reference), role(&v.candidate)];
            if !(roles.contains(&Role::Equations) && roles.contains(&Role::Numerics)) {
                return None;
            }
            (
                Role::Geometry,
                format!(
                    "{} fails while {} agree: the finite-rotation floor and the numerical error \
                     together exceed the budget",
                    pair(v),
                    agree.join(", ")
                ),
            )
        }
        None => return None,
    };
    Some(Attribution {
        text: format!("{}: {why}", cause.word()),
        cause,
    })
}
