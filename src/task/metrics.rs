//! Episode metrics: SPL (Anderson et al. 2018, AllenAct's edge cases), FleeNav's PLOPL and
//! normalised success (`docs/metrics.md#per-episode-metrics`).

/// SPL for one episode: `success · ℓ* / max(ℓ*, p)`; with ℓ* = 0 it is 1 only when p = 0;
/// an unreachable goal (ℓ* < 0 or not finite) counts as 0.
pub fn spl(success: bool, shortest: f64, path: f64) -> f64 {
    if !success || !shortest.is_finite() || shortest < 0.0 {
        return 0.0;
    }
    if shortest == 0.0 {
        return if path == 0.0 { 1.0 } else { 0.0 };
    }
    shortest / shortest.max(path)
}

/// PLOPL: `min(ℓ, F) / F` with ℓ the travelled distance and F the distance to the furthest
/// reachable point; 1 if F = 0 and ℓ = 0, 0 if F = 0 and ℓ > 0. Not multiplied by success.
pub fn plopl(path: f64, furthest: f64) -> f64 {
    if furthest <= 0.0 {
        return if path == 0.0 { 1.0 } else { 0.0 };
    }
    path.min(furthest) / furthest
}

/// FleeNav's normalised success: `e_T / F` when End was called, 0 on timeout (1 if F = 0).
pub fn flee_success(ended: bool, final_distance: f64, furthest: f64) -> f64 {
    if !ended {
        return 0.0;
    }
    if furthest <= 0.0 {
        return 1.0;
    }
    final_distance / furthest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spl_edge_cases() {
        assert_eq!(spl(true, 2.0, 4.0), 0.5);
        assert_eq!(spl(true, 2.0, 1.0), 1.0);
        assert_eq!(spl(false, 2.0, 2.0), 0.0);
        assert_eq!(spl(true, 0.0, 0.0), 1.0);
        assert_eq!(spl(true, 0.0, 0.5), 0.0);
        assert_eq!(spl(true, -1.0, 0.5), 0.0);
        assert_eq!(spl(true, f64::INFINITY, 0.5), 0.0);
    }

    #[test]
    fn plopl_and_flee_success() {
        assert_eq!(plopl(2.0, 4.0), 0.5);
        assert_eq!(plopl(6.0, 4.0), 1.0);
        assert_eq!(plopl(0.0, 0.0), 1.0);
        assert_eq!(plopl(1.0, 0.0), 0.0);
        assert_eq!(flee_success(true, 3.0, 4.0), 0.75);
        assert_eq!(flee_success(false, 3.0, 4.0), 0.0);
    }
}
