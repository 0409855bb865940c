//! Narration: what a solve says as it happens.

/// A line of narration, as it happens.
pub trait Narrator {
    /// Says `line`.
    fn say(&mut self, line: &str);
}

/// Narration that goes nowhere.
pub struct Silent;

impl Narrator for Silent {
    fn say(&mut self, _line: &str) {}
}
