//! Whether an error is the caller's fault (bad input: a malformed file, an unknown name, a
//! value out of range; the CLI exits 2) or a failure while working (a disk that is full, a
//! renderer that cannot start; exit 1).
//!
//! Each library error type answers for itself through [`Classify`], with a `match` over its
//! variants, so a new variant cannot be added without deciding which it is. The CLI turns a
//! library error into `anyhow` with [`ClassifyExt::classify`]: the error keeps its whole cause
//! chain (it prints exactly as before) and carries its class ([`Classified`]), which the exit
//! code reads. An error that reaches the CLI unclassified is a failure.

use std::error::Error as StdError;

/// Which side of the line an error falls on.
pub trait Classify {
    /// Whether the caller's input is wrong (as opposed to a failure while working).
    fn is_bad_input(&self) -> bool;
}

/// An error with its class: displays and chains exactly as the error it wraps.
#[derive(Debug)]
pub struct Classified {
    error: Box<dyn StdError + Send + Sync + 'static>,
    bad_input: bool,
}

impl Classified {
    /// Wraps `error` with its own class.
    pub fn new<E: Classify + StdError + Send + Sync + 'static>(error: E) -> Classified {
        Classified {
            bad_input: error.is_bad_input(),
            error: Box::new(error),
        }
    }

    /// Whether the wrapped error is bad input.
    pub fn is_bad_input(&self) -> bool {
        self.bad_input
    }
}

impl std::fmt::Display for Classified {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

impl StdError for Classified {
    fn source(&self) -> Option<&(dyn StdError + 'static)> {
        self.error.source()
    }
}

/// Bad input described in words, where no library error type says it (a flag's value, a
/// combination of flags).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Whether any error in `e`'s chain says the input was bad. The outermost classified error
/// decides; an error nobody classified is a failure.
pub fn is_bad_input(e: &anyhow::Error) -> bool {
    for c in e.chain() {
        if let Some(k) = c.downcast_ref::<Classified>() {
            return k.is_bad_input();
        }
        if c.is::<BadInput>() {
            return true;
        }
    }
    false
}

/// [`Classified`] conversion of a library `Result` into `anyhow`.
pub trait ClassifyExt<T> {
    /// The error, classified by its own type.
    ///
    /// # Errors
    /// The error, classified.
    fn classify(self) -> anyhow::Result<T>;

    /// The error, classified by its own type, under a context line (such as the flag it came
    /// from): prints as `context: error`.
    ///
    /// # Errors
    /// The error, classified, with context.
    fn classify_with<C: std::fmt::Display + Send + Sync + 'static>(
        self,
        context: impl FnOnce() -> C,
    ) -> anyhow::Result<T>;
}

impl<T, E: Classify + StdError + Send + Sync + 'static> ClassifyExt<T> for Result<T, E> {
    fn classify(self) -> anyhow::Result<T> {
        self.map_err(|e| anyhow::Error::new(Classified::new(e)))
    }

    fn classify_with<C: std::fmt::Display + Send + Sync + 'static>(
        self,
        context: impl FnOnce() -> C,
    ) -> anyhow::Result<T> {
        self.map_err(|e| anyhow::Error::new(Classified::new(e)).context(context()))
    }
}

/// Errors of one class whatever the variant: `true` bad input, `false` a failure.
macro_rules! one_class {
    ($bad:literal: $($t:ty),* $(,)?) => {
        $(impl Classify for $t {
            fn is_bad_input(&self) -> bool {
                $bad
            }
        })*
    };
}

one_class!(true:
    crate::house::io::SpecError,
    crate::house::assets::AssetError,
    crate::house::config::HouseError,
    crate::task::WeightsError,
    crate::task::episode::EpisodesFileError,
    crate::eval::configs::ConfigError,
    crate::prefs::language::answer::AnswerError,
);

#[cfg(feature = "mujoco")]
one_class!(true: crate::mjcf::robot::RobotError);

impl Classify for crate::io::IoError {
    /// Reading or writing a file failed while working; a missing input file the caller named is
    /// reported by the error of the format it was to hold.
    fn is_bad_input(&self) -> bool {
        false
    }
}

// Errors of other crates that reach the CLI: failures while working. (Where they stand for
// bad input, the CLI says so in words.)
one_class!(false: std::io::Error, serde_json::Error, image::ImageError);

impl Classify for crate::task::splits::SplitError {
    fn is_bad_input(&self) -> bool {
        use crate::task::splits::SplitError as E;
        match self {
            E::Unknown { .. } | E::Version { .. } | E::Stale { .. } => true,
            E::Failed { .. } => false,
        }
    }
}

impl Classify for crate::task::episode_set::EpisodeSetError {
    fn is_bad_input(&self) -> bool {
        use crate::task::episode_set::EpisodeSetError as E;
        match self {
            E::Split(e) => e.is_bad_input(),
            E::File(e) => e.is_bad_input(),
            E::NotFound { .. } | E::WrongTask { .. } | E::MissingHouse { .. } => true,
        }
    }
}

impl Classify for crate::eval::record::RecordError {
    fn is_bad_input(&self) -> bool {
        use crate::eval::record::RecordError as E;
        match self {
            E::Io(e) => e.is_bad_input(),
            E::Bad { .. }
            | E::Duplicate { .. }
            | E::OtherSplit { .. }
            | E::InvalidAppend { .. } => true,
        }
    }
}

impl Classify for crate::eval::merge::MergeError {
    fn is_bad_input(&self) -> bool {
        use crate::eval::merge::MergeError as E;
        match self {
            E::Io(e) => e.is_bad_input(),
            E::Records(e) => e.is_bad_input(),
            E::Table(e) => e.is_bad_input(),
            E::BadSlice { .. }
            | E::Missing { .. }
            | E::Overlap { .. }
            | E::Foreign { .. }
            | E::NoShards
            | E::Meta { .. }
            | E::Mismatch { .. }
            | E::IndexOutOfRange { .. }
            | E::DuplicateShard { .. } => true,
        }
    }
}

impl Classify for crate::eval::tables::TableError {
    fn is_bad_input(&self) -> bool {
        use crate::eval::tables::TableError as E;
        match self {
            E::Io(e) => e.is_bad_input(),
            E::Empty
            | E::MixedTasks { .. }
            | E::Invalid { .. }
            | E::Duplicate { .. }
            | E::MixedPolicies { .. }
            | E::MixedWeights { .. }
            | E::MixedSplits { .. }
            | E::Options(_) => true,
        }
    }
}

impl Classify for crate::eval::pareto::ParetoError {
    fn is_bad_input(&self) -> bool {
        use crate::eval::pareto::ParetoError as E;
        match self {
            E::Io(e) => e.is_bad_input(),
            E::Dimension { .. }
            | E::NotFinite { .. }
            | E::Empty(_)
            | E::MissingSubReward { .. } => true,
        }
    }
}

impl Classify for crate::prefs::language::client::LlmError {
    fn is_bad_input(&self) -> bool {
        use crate::prefs::language::client::LlmError as E;
        match self {
            E::MissingKey { .. } => true,
            E::Status { .. } | E::Timeout { .. } | E::Transport { .. } | E::BadResponse { .. } => {
                false
            }
            // the model's answer is not a weight vector: the endpoint failed, not the caller
            E::Answer(_) | E::Weights(_) => false,
        }
    }
}

impl Classify for crate::eval::plots::PlotError {
    fn is_bad_input(&self) -> bool {
        use crate::eval::plots::PlotError as E;
        match self {
            E::Empty(_) | E::NotFinite { .. } => true,
            E::Draw(_) => false,
            E::Io(e) => e.is_bad_input(),
        }
    }
}

impl Classify for crate::prefs::PrefsError {
    fn is_bad_input(&self) -> bool {
        use crate::prefs::PrefsError as E;
        match self {
            E::Empty { .. }
            | E::Dimension { .. }
            | E::NotFinite { .. }
            | E::InvalidConfig { .. }
            | E::Replay { .. } => true,
            E::Weights(e) => e.is_bad_input(),
            E::Rollout { .. } | E::Labeler(_) | E::Log(_) | E::GroupSampling { .. } => false,
        }
    }
}

impl Classify for crate::env::EnvError {
    fn is_bad_input(&self) -> bool {
        use crate::env::EnvError as E;
        match self {
            E::BadEpisode { .. } | E::WrongTask { .. } => true,
            E::NeedsReset | E::Render(_) | E::Agent(_) => false,
        }
    }
}

impl Classify for crate::prefs::labels::LabelsError {
    fn is_bad_input(&self) -> bool {
        use crate::prefs::labels::LabelsError as E;
        match self {
            E::Io(e) => e.is_bad_input(),
            E::Bad { .. } | E::OtherRun { .. } => true,
        }
    }
}

#[cfg(feature = "mujoco")]
mod with_mujoco {
    use super::Classify;

    impl Classify for crate::sim::world::SimError {
        /// The MJCF did not compile: promptnav emitted it, so a failure.
        fn is_bad_input(&self) -> bool {
            false
        }
    }

    impl Classify for crate::render::camera::RenderError {
        fn is_bad_input(&self) -> bool {
            use crate::render::camera::RenderError as E;
            match self {
                E::Size { .. } | E::NoCamera(_) => true,
                E::NoEgl(_) | E::ReadPixels(_) => false,
            }
        }
    }

    impl Classify for crate::render::job::JobError {
        fn is_bad_input(&self) -> bool {
            use crate::render::job::JobError as E;
            match self {
                E::Spec(e) => e.is_bad_input(),
                E::Sim(e) => e.is_bad_input(),
                E::Render(e) => e.is_bad_input(),
                E::Io(e) => e.is_bad_input(),
                E::PoseOutside { .. } | E::Pitch { .. } | E::JobLine { .. } => true,
            }
        }
    }

    impl Classify for crate::env::bank::BankError {
        fn is_bad_input(&self) -> bool {
            use crate::env::bank::BankError as E;
            match self {
                E::Spec(e) => e.is_bad_input(),
                E::Sim(e) => e.is_bad_input(),
            }
        }
    }

    impl Classify for crate::dataset::DatasetError {
        fn is_bad_input(&self) -> bool {
            use crate::dataset::DatasetError as E;
            match self {
                E::Config { .. }
                | E::Mismatch { .. }
                | E::NotDataset { .. }
                | E::Category { .. }
                | E::NoPoses { .. }
                | E::Damaged { .. } => true,
                E::House(e) => e.is_bad_input(),
                E::Render(e) => e.is_bad_input(),
                E::Env { .. } => false,
                E::Io(e) => e.is_bad_input(),
            }
        }
    }

    impl Classify for crate::eval::run::RunError {
        fn is_bad_input(&self) -> bool {
            use crate::eval::run::RunError as E;
            match self {
                E::Env { error, .. } => error.is_bad_input(),
                E::Policy { .. } => false,
                E::Records(e) => e.is_bad_input(),
            }
        }
    }

    impl Classify for crate::eval::pictures::PictureError {
        fn is_bad_input(&self) -> bool {
            use crate::eval::pictures::PictureError as E;
            match self {
                E::House(e) => e.is_bad_input(),
                E::Render(e) => e.is_bad_input(),
                E::Encode(e) => e.is_bad_input(),
                E::Io(e) => e.is_bad_input(),
            }
        }
    }

    impl Classify for crate::eval::infer::SessionError {
        fn is_bad_input(&self) -> bool {
            self.is_input()
        }
    }
}

#[cfg(feature = "tch")]
mod with_tch {
    use super::Classify;

    impl Classify for crate::policy::PolicyError {
        fn is_bad_input(&self) -> bool {
            use crate::policy::PolicyError as E;
            match self {
                E::BadConfig { .. }
                | E::ConfigMismatch { .. }
                | E::WeightsLength { .. }
                | E::Json { .. } => true,
                E::BadObs { .. } | E::Torch { .. } => false,
                E::Io(e) => e.is_bad_input(),
            }
        }
    }

    impl Classify for crate::train::plot::CurveError {
        fn is_bad_input(&self) -> bool {
            false
        }
    }

    impl Classify for crate::train::TrainError {
        fn is_bad_input(&self) -> bool {
            use crate::train::TrainError as E;
            match self {
                E::Config(e) => e.is_bad_input(),
                E::ExistingRun(_) | E::Resume { .. } => true,
                E::Policy(e) => e.is_bad_input(),
                E::Env(e) => e.is_bad_input(),
                E::Episode { .. } | E::Setup(_) | E::Curves(_) => false,
                E::Io(e) => e.is_bad_input(),
            }
        }
    }

    impl Classify for crate::train::ConfigError {
        fn is_bad_input(&self) -> bool {
            use crate::train::ConfigError as E;
            match self {
                E::Parse { .. } | E::BadOverride(_) | E::OutOfRange { .. } => true,
                E::Io(e) => e.is_bad_input(),
            }
        }
    }
}

#[cfg(all(feature = "tch", feature = "mujoco"))]
mod with_both {
    use super::Classify;

    impl Classify for crate::pretrain::PretrainError {
        fn is_bad_input(&self) -> bool {
            use crate::pretrain::PretrainError as E;
            match self {
                E::Dataset(e) => e.is_bad_input(),
                E::Config { .. } | E::Shape { .. } | E::NotEncoder { .. } => true,
                E::Io(e) => e.is_bad_input(),
                E::Torch(_) => false,
            }
        }
    }

    impl Classify for crate::agents::PolicyAgentError {
        fn is_bad_input(&self) -> bool {
            use crate::agents::PolicyAgentError as E;
            match self {
                E::Policy(e) => e.is_bad_input(),
                E::Task { .. } | E::EndGate { .. } => true,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::IoError;

    fn io() -> IoError {
        IoError {
            path: "out/table.md".into(),
            error: std::io::Error::other("disk full"),
        }
    }

    #[test]
    fn a_classified_error_prints_and_chains_as_the_error_it_wraps() {
        let e = crate::eval::merge::MergeError::NoShards;
        let plain = e.to_string();
        let wrapped: anyhow::Error = Err::<(), _>(e).classify().unwrap_err();
        assert_eq!(format!("{wrapped:#}"), plain);
        assert!(is_bad_input(&wrapped));
        let ctx = Err::<(), _>(crate::eval::merge::MergeError::NoShards)
            .classify_with(|| "merge")
            .unwrap_err();
        assert_eq!(format!("{ctx:#}"), format!("merge: {plain}"));
        assert!(is_bad_input(&ctx), "context keeps the class");
    }

    #[test]
    fn an_io_failure_inside_merge_is_not_bad_input() {
        let e = Err::<(), _>(crate::eval::merge::MergeError::Io(io()))
            .classify()
            .unwrap_err();
        assert!(!is_bad_input(&e));
        assert!(format!("{e:#}").contains("disk full"));
    }

    #[test]
    fn the_outermost_class_decides_and_unclassified_errors_are_failures() {
        let inner = Err::<(), _>(crate::task::WeightsError::AllZero)
            .classify()
            .unwrap_err();
        assert!(is_bad_input(&inner));
        assert!(is_bad_input(&anyhow::Error::new(BadInput(
            "--flag: nonsense".into()
        ))));
        assert!(!is_bad_input(&anyhow::anyhow!("something broke")));
        let outer = Err::<(), _>(crate::eval::record::RecordError::Io(io()))
            .classify()
            .unwrap_err();
        assert!(!is_bad_input(&outer));
    }
}
