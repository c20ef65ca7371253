//! Stop rules: how a checkpoint with goal heads plays End from its own "End would succeed"
//! head (`docs/policy-and-training.md#stop-head`).

use crate::env::Action;

/// How a checkpoint with goal heads plays End from its "End would succeed" head, whose
/// probability is `end_ok` in each step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopRule {
    /// `@end-gate=P`: End is sampled (with the actor's probability) only where `end_ok ≥ P`;
    /// elsewhere it is removed and the sampler renormalises the other actions.
    Gate(f32),
    /// `@end-head=P`: the head alone decides End: End is played exactly where `end_ok ≥ P`,
    /// and never elsewhere. The actor then only moves the robot (a learned stop classifier,
    /// as modular ObjectNav agents use).
    Head(f32),
    /// `@end-override=P`: two ways to End. The head's stop is played where `end_ok ≥ P`, as
    /// with [`StopRule::Head`]; elsewhere the actor's own distribution is left whole, End
    /// included, so a weighting that pays for stopping early can still do so.
    Override(f32),
}

impl StopRule {
    /// The `--policy` suffixes naming each rule, followed by the threshold.
    pub const SUFFIXES: [&'static str; 3] = ["@end-gate=", "@end-head=", "@end-override="];

    /// The rule a suffix from [`StopRule::SUFFIXES`] names, at threshold `p`.
    pub fn from_suffix(suffix: &str, p: f32) -> Option<StopRule> {
        match suffix {
            "@end-gate=" => Some(StopRule::Gate(p)),
            "@end-head=" => Some(StopRule::Head(p)),
            "@end-override=" => Some(StopRule::Override(p)),
            _ => None,
        }
    }

    /// The rule's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            StopRule::Gate(_) => "end gate",
            StopRule::Head(_) => "end head",
            StopRule::Override(_) => "end override",
        }
    }

    /// The threshold P.
    pub fn threshold(self) -> f32 {
        match self {
            StopRule::Gate(p) | StopRule::Head(p) | StopRule::Override(p) => p,
        }
    }

    /// Applies the rule to the action distribution `probs` (in [`Action::ALL`] order); the
    /// sampler renormalises.
    pub fn apply(self, probs: &mut [f32], end_ok: f64) {
        let open = end_ok >= f64::from(self.threshold());
        let end = Action::End as usize;
        match self {
            StopRule::Gate(_) if !open => probs[end] = 0.0,
            StopRule::Gate(_) => {}
            StopRule::Override(_) if !open => {}
            StopRule::Head(_) | StopRule::Override(_) => {
                for (i, p) in probs.iter_mut().enumerate() {
                    let keep = (i == end) == open;
                    if !keep {
                        *p = 0.0;
                    }
                }
                if open {
                    probs[end] = 1.0;
                }
            }
        }
    }

    /// [`StopRule::apply`] from the head's raw logit for "End would succeed" (its
    /// probability is the logistic of it).
    pub fn apply_to_logit(self, probs: &mut [f32], end_logit: f64) {
        self.apply(probs, 1.0 / (1.0 + (-end_logit).exp()));
    }
}

impl std::fmt::Display for StopRule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.name(), self.threshold())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_end_gate_removes_end_below_its_threshold_only() {
        let mut probs = [0.2, 0.2, 0.2, 0.3, 0.05, 0.05];
        StopRule::Gate(0.5).apply(&mut probs, 0.6);
        assert_eq!(probs[3], 0.3);
        StopRule::Gate(0.5).apply(&mut probs, 0.4);
        assert_eq!(probs, [0.2, 0.2, 0.2, 0.0, 0.05, 0.05]);
        assert_eq!(Action::ALL[3], Action::End);
    }

    #[test]
    fn the_end_head_plays_end_exactly_at_or_above_its_threshold() {
        let start = [0.2, 0.2, 0.2, 0.3, 0.05, 0.05];
        let mut probs = start;
        StopRule::Head(0.5).apply(&mut probs, 0.5);
        assert_eq!(probs, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let mut probs = start;
        StopRule::Head(0.5).apply(&mut probs, 0.49);
        assert_eq!(probs, [0.2, 0.2, 0.2, 0.0, 0.05, 0.05]);
        // an actor that gives End no mass still stops where the head says so
        let mut probs = [0.5, 0.5, 0.0, 0.0, 0.0, 0.0];
        StopRule::Head(0.3).apply(&mut probs, 0.9);
        assert_eq!(probs[Action::End as usize], 1.0);
        for (suffix, rule) in StopRule::SUFFIXES.iter().zip([
            StopRule::Gate(0.3),
            StopRule::Head(0.3),
            StopRule::Override(0.3),
        ]) {
            assert_eq!(StopRule::from_suffix(suffix, 0.3), Some(rule));
        }
    }

    #[test]
    fn the_end_override_stops_where_the_head_fires_and_leaves_the_actor_whole_elsewhere() {
        let start = [0.2, 0.2, 0.2, 0.3, 0.05, 0.05];
        let mut probs = start;
        StopRule::Override(0.5).apply(&mut probs, 0.7);
        assert_eq!(probs, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let mut probs = start;
        StopRule::Override(0.5).apply(&mut probs, 0.2);
        assert_eq!(probs, start, "the actor's own End stays");
    }
}
