//! Every hyper-parameter of lawer's learners, in one place, each with the check that makes it
//! usable (linfa's split: these are the parameters; [`crate::lawer::fit`] fits with them and
//! [`crate::policy::LawerPolicy`] is the fitted model).
//!
//! A task's own settings (kernels `D`, `D_A`, `L`, episodes per collection, history cap) are
//! data beside its plant: [`lawer_shared::settings::TaskSettings`].

use std::fmt;

/// The largest history cap (`--max-transitions`) the command line accepts: an FQI run's time
/// and memory grow with the square of the history (docs/design-notes.md).
pub const MAX_HISTORY_CAP: usize = 16_384;

/// The settings of the LAWER regressors and policy (paper section 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawerParams {
    /// Greediness `tau` of the soft-max policy (eq. 11).
    pub tau: f64,
    /// Kernel weights below this are dropped (the fast path's cut-off, also CE-LWR's).
    pub cutoff: f64,
    /// Ridge of the Q smoother (eq. 13), relative to the local weight mass.
    pub ridge_q: f64,
    /// Ridge of the V regression (eq. 14), relative to the local weight mass.
    pub ridge_v: f64,
    /// Ridge of the policy mean (eq. 15), relative to the local weight mass.
    pub ridge_policy: f64,
    /// Normalised advantages are clamped to `[-max_abar, max_abar]` before `exp`.
    pub max_abar: f64,
    /// The kernel weight above which a neighbour bounds V (eq. 14's `w_i(s) > 0.001`).
    pub bound_weight: f64,
    /// `alpha_0` of eq. 15 (the paper uses 3 in every experiment).
    pub alpha0: f64,
}

impl Default for LawerParams {
    fn default() -> Self {
        LawerParams {
            tau: 4.0,
            cutoff: 1e-3,
            ridge_q: 1e-2,
            ridge_v: 1e-2,
            ridge_policy: 1e-2,
            max_abar: 10.0,
            bound_weight: 1e-3,
            alpha0: 3.0,
        }
    }
}

impl LawerParams {
    /// Checks that every value is usable.
    pub fn check(&self) -> Result<(), ParamsError> {
        positive("tau", self.tau)?;
        positive("ridge-q", self.ridge_q)?;
        positive("ridge-v", self.ridge_v)?;
        positive("ridge-policy", self.ridge_policy)?;
        positive("max-abar", self.max_abar)?;
        positive("alpha0", self.alpha0)?;
        if !(self.cutoff > 0.0 && self.cutoff < 1.0) {
            return Err(ParamsError::OutOfRange {
                name: "cutoff",
                value: self.cutoff,
                range: "(0, 1)",
            });
        }
        if !(self.bound_weight >= 0.0 && self.bound_weight < 1.0) {
            return Err(ParamsError::OutOfRange {
                name: "bound-weight",
                value: self.bound_weight,
                range: "[0, 1)",
            });
        }
        Ok(())
    }
}

/// Local forgetting (paper section 4.1): at most `per_cell` transitions in each cell of side
/// `cell` (in kernel-scaled state coordinates, so `cell = 0.5` is half a kernel width), and at
/// most `max_total` overall; the oldest go first. Bounding the samples per kernel-sized region
/// bounds the neighbour count of every local regression, which is what the cost depends on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forgetting {
    /// Cell side in scaled state units.
    pub cell: f64,
    /// Transitions kept per cell.
    pub per_cell: usize,
    /// Transitions kept in all.
    pub max_total: usize,
}

impl Default for Forgetting {
    fn default() -> Self {
        Forgetting {
            cell: 0.5,
            per_cell: 4,
            max_total: lawer_shared::settings::DEFAULT_MAX_TRANSITIONS,
        }
    }
}

impl Forgetting {
    /// The default rule with a task's history cap.
    pub fn with_cap(max_total: usize) -> Self {
        Forgetting {
            max_total,
            ..Forgetting::default()
        }
    }

    /// Checks that every value is usable.
    pub fn check(&self) -> Result<(), ParamsError> {
        positive("cell", self.cell)?;
        at_least_one("per-cell", self.per_cell)?;
        at_least_one("max-transitions", self.max_total)
    }
}

/// Which policy a training run exports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Export {
    /// The policy with the best exploration-free return over all collections (ties: the
    /// later one). Online LAWER oscillates between collections (docs/design.md); keeping the
    /// best evaluated policy is the usual remedy, and the report says which collection it was.
    #[default]
    Best,
    /// The policy after the last collection.
    Last,
    /// The policy with the best mean exploration-free return over the task's fixed start and
    /// the other starts of [`crate::starts`] (ties: the later one): judged on every start.
    Robust,
}

impl Export {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Export::Best => "best",
            Export::Last => "last",
            Export::Robust => "robust",
        }
    }
}

/// The learner of the online loop: the paper's LAWER, or a named variant beyond it (the same
/// names for `lawer train --algo` and `lawer experiment --algo`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Variant {
    /// The paper's LAWER: every collection's FQI run gives the next policy.
    #[default]
    Paper,
    /// LAWER with safe policy improvement ([`crate::guard`]): a new policy replaces the held
    /// one only if it does better over the fixed set of starts.
    Guard,
    /// The guard with local linear-quadratic candidates ([`crate::lq`]): where the data fit a
    /// local linear plant and quadratic reward, the support actions are relabelled by the
    /// local LQR controller, and these candidates compete with the guard's own.
    GuardLq,
    /// The guard with local models and the balancing catch ([`crate::catch`]): at a
    /// task's unstable set point every candidate is also offered with each of 16 switched
    /// laws, the saturated LQR feedbacks of a plant model fitted to probes there (two
    /// costs, four boxes, gated or not to where the feedback is within the bounds).
    GuardCatch,
    /// LAWER with a policy-improvement step judged on the history alone ([`crate::safe`]):
    /// the guard's candidates scored offline, a new one held only when a bootstrap lower
    /// bound says it beats the held one. Its plant steps are the paper's.
    Safe,
    /// `lawer-safe` whose candidates include the local LQR relabelling of
    /// [`crate::lq`] (fitted to the history, as `lawer-guard-lq`'s), also scored offline.
    SafeLq,
    /// `lawer-safe-lq` whose candidates also come with the switched LQR catch of
    /// [`crate::catch`] at a task's set point, its model fitted to the history's
    /// transitions there instead of to probes: no reset, the paper's plant steps.
    SafeCatch,
}

impl Variant {
    /// Every variant.
    pub const ALL: [Variant; 7] = [
        Variant::Paper,
        Variant::Guard,
        Variant::GuardLq,
        Variant::GuardCatch,
        Variant::Safe,
        Variant::SafeLq,
        Variant::SafeCatch,
    ];

    /// The algorithm name (`lawer`, `lawer-guard`, `lawer-guard-lq`, `lawer-guard-catch`,
    /// `lawer-safe`, `lawer-safe-lq`, `lawer-safe-catch`).
    pub fn name(self) -> &'static str {
        match self {
            Variant::Paper => "lawer",
            Variant::Guard => "lawer-guard",
            Variant::GuardLq => "lawer-guard-lq",
            Variant::GuardCatch => "lawer-guard-catch",
            Variant::Safe => "lawer-safe",
            Variant::SafeLq => "lawer-safe-lq",
            Variant::SafeCatch => "lawer-safe-catch",
        }
    }

    /// The variant named `name`.
    pub fn parse(name: &str) -> Option<Variant> {
        Variant::ALL.into_iter().find(|v| v.name() == name)
    }

    /// The export a run of this variant makes unless told otherwise: the paper's best
    /// collection for LAWER; for the guard the policy it holds after the last collection,
    /// which passed its test on every start.
    pub fn default_export(self) -> Export {
        match self {
            Variant::Paper => Export::Best,
            _ => Export::Last,
        }
    }

    /// Whether the variant chooses its policies on the history alone (`lawer-safe`,
    /// `lawer-safe-lq`, `lawer-safe-catch`): its plant steps are the paper's.
    pub fn is_offline(self) -> bool {
        matches!(self, Variant::Safe | Variant::SafeLq | Variant::SafeCatch)
    }
}

/// Settings of an online training run (paper section 2, last paragraph).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrainParams {
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// Data collections.
    pub cycles: usize,
    /// LAWER regressor and policy settings.
    pub lawer: LawerParams,
    /// Local forgetting.
    pub forgetting: Forgetting,
    /// FQI iterations per collection; `None` uses the task's `L`.
    pub iterations: Option<usize>,
    /// Which collection's policy is kept for export.
    pub export: Export,
    /// The learner.
    pub variant: Variant,
    /// Noise of the plant (`--plant-noise`), none by default ([`crate::plant`]).
    pub noise: Option<crate::plant::PlantNoise>,
    /// Held-out starts per collection for reporting (`--held-out`; 0: none).
    pub held_out: usize,
    /// For `lawer-safe`: also run every candidate on the plant, for reporting only, to
    /// judge the offline scores (`--diagnose`; counted as report steps).
    pub diagnose: bool,
}

impl TrainParams {
    /// The defaults for a task whose history cap is `max_transitions`.
    pub fn new(seed: u64, cycles: usize, max_transitions: usize) -> Self {
        TrainParams {
            seed,
            cycles,
            lawer: LawerParams::default(),
            forgetting: Forgetting::with_cap(max_transitions),
            iterations: None,
            export: Export::Best,
            variant: Variant::Paper,
            noise: None,
            held_out: 0,
            diagnose: false,
        }
    }

    /// Checks that every value is usable.
    pub fn check(&self) -> Result<(), ParamsError> {
        at_least_one("cycles", self.cycles)?;
        if let Some(l) = self.iterations {
            at_least_one("iterations", l)?;
        }
        self.lawer.check()?;
        self.forgetting.check()
    }
}

/// Why a parameter cannot be used.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ParamsError {
    /// A value that must be positive and finite is not.
    NotPositive {
        /// The parameter (its command-line name).
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A count that must be at least 1 is 0.
    Zero {
        /// The parameter (its command-line name).
        name: &'static str,
    },
    /// A value outside its range.
    OutOfRange {
        /// The parameter (its command-line name).
        name: &'static str,
        /// The value given.
        value: f64,
        /// The range allowed.
        range: &'static str,
    },
}

impl fmt::Display for ParamsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamsError::NotPositive { name, value } => {
                write!(f, "--{name} must be positive, got {value}")
            }
            ParamsError::Zero { name } => write!(f, "--{name} must be at least 1"),
            ParamsError::OutOfRange { name, value, range } => {
                write!(f, "--{name} must be in {range}, got {value}")
            }
        }
    }
}

impl std::error::Error for ParamsError {}

fn positive(name: &'static str, value: f64) -> Result<(), ParamsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamsError::NotPositive { name, value })
    }
}

fn at_least_one(name: &'static str, value: usize) -> Result<(), ParamsError> {
    if value >= 1 {
        Ok(())
    } else {
        Err(ParamsError::Zero { name })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_pass_and_each_bad_value_is_named() {
        assert_eq!(TrainParams::new(1, 20, 12_000).check(), Ok(()));
        let mut p = TrainParams::new(1, 20, 12_000);
        p.lawer.tau = f64::NAN;
        assert_eq!(
            p.check().unwrap_err().to_string(),
            "--tau must be positive, got NaN"
        );
        p.lawer.tau = 4.0;
        p.cycles = 0;
        assert_eq!(p.check(), Err(ParamsError::Zero { name: "cycles" }));
        p.cycles = 1;
        p.forgetting.per_cell = 0;
        assert_eq!(p.check(), Err(ParamsError::Zero { name: "per-cell" }));
        p.forgetting.per_cell = 4;
        p.lawer.cutoff = 1.5;
        assert!(matches!(
            p.check(),
            Err(ParamsError::OutOfRange { name: "cutoff", .. })
        ));
    }
}
