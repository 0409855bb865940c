//! Narration: what a solve says as it happens.

/// A line of narration, as it happens.
pub trait Narrator: Send {
    /// Says `line`.
    fn say(&mut self, line: &str);
}

/// Narration that goes nowhere.
pub struct Silent;

impl Narrator for Silent {
    fn say(&mut self, _line: &str) {}
}

/// Says the three best of `order` (indices into `skeletons` and `estimates`): each one's
/// estimated total, outline and per-action costs.
pub fn say_best_skeletons(
    narrator: &mut dyn Narrator,
    skeletons: &[crate::evaluate::Skeleton],
    estimates: &[crate::evaluate::SkeletonEstimate],
    order: &[usize],
) {
    for &i in order.iter().take(3) {
        if let (Some(s), Some(e)) = (skeletons.get(i), estimates.get(i)) {
            let terms: Vec<String> = e.actions.iter().map(|a| format!("{:.3}", a.cost)).collect();
            narrator.say(&format!(
                "  {:>7.3}  {}  [{}]",
                e.total,
                s.outline(),
                terms.join(" + ")
            ));
        }
    }
}
