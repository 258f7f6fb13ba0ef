//! The shared vocabulary of the pipeline: what the spec asks for (the game's objective) and how
//! the abstraction's nondeterminism is resolved. A leaf module: the spec's syntax and model
//! produce these words, every later stage uses them (`syntax::ast` and `model` re-export them).

/// Who resolves the abstraction's nondeterminism (DESIGN.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Semantics {
    /// Every successor must be winning (the paper's).
    #[default]
    Adversarial,
    /// Some successor must be winning; the closed loop picks it.
    Choice,
}

impl Semantics {
    pub fn name(self) -> &'static str {
        match self {
            Semantics::Adversarial => "adversarial",
            Semantics::Choice => "choice",
        }
    }
}

/// What the spec's safe, avoid and target boxes mean (issue 30, item 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Guarantee {
    /// The paper's: the symbolic states respect the boxes; the plant is within ε of them at
    /// the sampling instants (and within ε + δ at every time), which `swc check` prints.
    #[default]
    Lattice,
    /// The plant respects the boxes as written at every time: synthesis runs on the safe boxes
    /// shrunk and the avoid boxes inflated by ε + δ, the targets shrunk by what their promise
    /// needs.
    Plant,
}

impl Guarantee {
    pub fn name(self) -> &'static str {
        match self {
            Guarantee::Lattice => "lattice",
            Guarantee::Plant => "plant",
        }
    }
}

/// The objective of the game, always within safe ∖ avoid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Problem {
    /// Stay in safe ∖ avoid forever.
    Safety,
    /// `reach T`: reach the target.
    ReachAvoid,
    /// `stay T`: reach the target and stay in it for ever.
    ReachStay,
    /// `recur T`: visit the target again and again.
    Recurrence,
}

impl Problem {
    /// Every objective.
    pub const ALL: [Problem; 4] = [
        Problem::Safety,
        Problem::ReachAvoid,
        Problem::ReachStay,
        Problem::Recurrence,
    ];

    /// The objective called `name` ([`Problem::name`]).
    pub fn from_name(name: &str) -> Option<Problem> {
        Problem::ALL.into_iter().find(|p| p.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Problem::Safety => "safety",
            Problem::ReachAvoid => "reach-avoid",
            Problem::ReachStay => "reach-and-stay",
            Problem::Recurrence => "recurrence",
        }
    }

    /// The spec keyword of the target.
    pub fn keyword(self) -> &'static str {
        match self {
            Problem::Safety => "safe",
            Problem::ReachAvoid => "reach",
            Problem::ReachStay => "stay",
            Problem::Recurrence => "recur",
        }
    }

    /// What the steps of a controller count down to (its states with 0 steps).
    pub fn goal(self) -> &'static str {
        match self {
            Problem::Safety => "",
            Problem::ReachAvoid => "the target",
            Problem::ReachStay => "the target's invariant part",
            Problem::Recurrence => "the next visit of the target",
        }
    }
}
