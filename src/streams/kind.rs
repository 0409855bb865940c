//! The four kinds of stream and the shape of their declarations.

/// What a stream produces for one input tuple.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StreamKind {
    /// Many output tuples, drawn lazily (`(:stream ...)` with `:outputs`): grasps,
    /// placements, viewpoints.
    Sampler,
    /// Exactly one output tuple, or failure (`(:stream ...)` with `:outputs`): inverse
    /// kinematics, motion planning.
    Function,
    /// No outputs: true or false (`(:stream ...)` without `:outputs`, or `(:predicate ...)`).
    Test,
    /// A number: the value of a `(:function ...)` cost term.
    Cost,
}

impl StreamKind {
    /// Lower-case name, as configs and listings write it.
    pub fn name(self) -> &'static str {
        match self {
            StreamKind::Sampler => "sampler",
            StreamKind::Function => "function",
            StreamKind::Test => "test",
            StreamKind::Cost => "cost",
        }
    }

    /// Whether a declaration with `outputs` outputs may be bound to a stream of this kind.
    pub fn fits_outputs(self, outputs: usize) -> bool {
        match self {
            StreamKind::Sampler | StreamKind::Function => outputs > 0,
            StreamKind::Test | StreamKind::Cost => outputs == 0,
        }
    }
}

/// How many inputs and outputs a stream takes, to check a binding against its declaration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamArity {
    /// Number of input values.
    pub inputs: usize,
    /// Number of output values per tuple (0 for tests and costs).
    pub outputs: usize,
}

impl StreamArity {
    /// `inputs` in, `outputs` out.
    pub const fn new(inputs: usize, outputs: usize) -> Self {
        StreamArity { inputs, outputs }
    }
}
