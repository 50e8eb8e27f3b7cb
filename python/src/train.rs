//! `train`: online LAWER ([`lawer_trainer::env::train_env`]) on a Python environment with
//! gymnasium's API (`reset(seed=...) -> (obs, info)`, `step(action) -> (obs, reward,
//! terminated, truncated, info)`). The GIL is released for the whole run and taken back for
//! each call of the environment, so fitting runs beside other Python threads.

use crate::policy::Policy;
use lawer_shared::TaskId;
use lawer_trainer::env::{train_env, Env, EnvCycle, EnvOutcome, EnvParams, EnvStep, Selection};
use lawer_trainer::params::{Forgetting, LawerParams};
use lawer_trainer::policy::LawerPolicy;
use lawer_trainer::problem::Problem;
use lawer_trainer::tasks::{dispatch_dims, DimsJob};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::json;

/// A gymnasium environment seen by the trainer.
struct PyEnv<'a, const S: usize> {
    env: &'a Py<PyAny>,
    /// The action space's dtype is `float32` (gymnasium's default): actions are passed so.
    f32_actions: bool,
}

impl<const S: usize> PyEnv<'_, S> {
    /// The first `S` values of `obs` as `f64`, checked finite.
    fn observation(obs: &Bound<'_, PyAny>) -> PyResult<[f64; S]> {
        let values: Vec<f64> = obs
            .extract()
            .map_err(|_| PyValueError::new_err("the observation is not a flat array of numbers"))?;
        if values.len() != S || values.iter().any(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "the environment gave the observation {values:?}: expected {S} finite values"
            )));
        }
        Ok(std::array::from_fn(|k| values[k]))
    }
}

impl<const S: usize, const A: usize> Env<S, A> for PyEnv<'_, S> {
    type Error = PyErr;

    fn reset(&mut self, seed: u64) -> PyResult<[f64; S]> {
        Python::attach(|py| {
            py.check_signals()?;
            let kwargs = PyDict::new(py);
            // gymnasium seeds with a non-negative int; keep it within numpy's 32-bit range.
            kwargs.set_item("seed", seed & 0x7FFF_FFFF)?;
            let out = self.env.call_method(py, "reset", (), Some(&kwargs))?;
            Self::observation(&out.bind(py).get_item(0)?)
        })
    }

    fn step(&mut self, action: &[f64; A]) -> PyResult<EnvStep<S>> {
        Python::attach(|py| {
            let action = if self.f32_actions {
                let a: Vec<f32> = action.iter().map(|&x| x as f32).collect();
                PyArray1::from_vec(py, a).into_any()
            } else {
                PyArray1::from_slice(py, action).into_any()
            };
            let out = self.env.call_method1(py, "step", (action,))?;
            let (obs, reward, terminated, truncated, _info): (
                Bound<'_, PyAny>,
                f64,
                bool,
                bool,
                Bound<'_, PyAny>,
            ) = out.bind(py).extract().map_err(|_| {
                PyValueError::new_err(
                    "step must return (observation, reward, terminated, truncated, info)",
                )
            })?;
            if !reward.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "the environment gave the reward {reward}"
                )));
            }
            Ok(EnvStep {
                observation: Self::observation(&obs)?,
                reward,
                terminated,
                truncated,
            })
        })
    }
}

/// The bar `train` shows on stderr, one step per collection.
fn progress_bar(collections: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(collections as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "lawer.train {bar:30} {pos}/{len} collections, {msg} [{elapsed}]",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// Everything `train` needs besides the dims.
struct TrainJob {
    env: Py<PyAny>,
    f32_actions: bool,
    low: Vec<f64>,
    high: Vec<f64>,
    angle_dims: Vec<usize>,
    gamma: f64,
    bandwidth: Option<Vec<f64>>,
    params: EnvParams,
    progress: bool,
}

impl DimsJob for TrainJob {
    type Output = PyResult<(Vec<u8>, serde_json::Value)>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let mut angle_mask = [false; S];
        self.angle_dims.iter().for_each(|&k| angle_mask[k] = true);
        let given = self.bandwidth.clone().unwrap_or_else(|| vec![1.0; S + A]);
        let problem = Problem::<S, A> {
            id: TaskId::Custom,
            angle_mask,
            state_bandwidth: std::array::from_fn(|k| given[k]),
            action_bandwidth: std::array::from_fn(|k| given[S + k]),
            action_low: std::array::from_fn(|k| self.low[k]),
            action_high: std::array::from_fn(|k| self.high[k]),
            gamma: self.gamma,
        };
        let mut env = PyEnv::<S> {
            env: &self.env,
            f32_actions: self.f32_actions,
        };
        let bar = self.progress.then(|| progress_bar(self.params.collections));
        let show = |c: &EnvCycle| {
            if let Some(bar) = &bar {
                bar.set_message(format!(
                    "{} transitions, exploring return {:.1}",
                    c.transitions, c.exploring_return
                ));
                bar.inc(1);
            }
        };
        let out = train_env::<_, S, A, SA>(&mut env, &problem, &self.params, show)?;
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        let mut policy = out.policy.clone();
        let p = &out.problem;
        policy.settings = format!(
            "train env collections={} episodes={} steps={} hold={} L={} tau={} {} gamma={} seed={}",
            self.params.collections,
            self.params.episodes,
            self.params.steps,
            self.params.hold,
            self.params.iterations,
            self.params.lawer.tau,
            p.kernels_setting(),
            p.gamma,
            self.params.seed
        );
        let bytes = policy
            .try_snapshot()
            .map_err(|e| PyValueError::new_err(format!("the policy has no valid snapshot: {e}")))?;
        let report = self.report(&out, &policy, bytes.len());
        Ok((bytes, report))
    }
}

impl TrainJob {
    /// The report `lawer.train` returns: settings, learning curve, plant steps, seconds.
    fn report<const S: usize, const A: usize>(
        &self,
        out: &EnvOutcome<S, A>,
        policy: &LawerPolicy<S, A>,
        snapshot_bytes: usize,
    ) -> serde_json::Value {
        let p = &out.problem;
        let plant_seconds: f64 = out.cycles.iter().map(|c| c.plant_seconds).sum();
        json!({
            "algorithm": "lawer",
            "collections": self.params.collections,
            "episodes_per_collection": self.params.episodes,
            "steps_per_episode": self.params.steps,
            "hold": self.params.hold,
            "iterations": self.params.iterations,
            "gamma": p.gamma,
            "seed": self.params.seed,
            "bandwidth": {
                "state": p.state_bandwidth.to_vec(),
                "action": p.action_bandwidth.to_vec(),
                "selection": self.params.select_kernels,
            },
            "export": if self.params.evaluation_episodes > 0 { "evaluated" } else if self.params.offline_choice { "offline" } else { "last" },
            "cycles": out.cycles,
            "exported_cycle": out.exported_cycle,
            "plant": out.plant,
            "plant_steps": out.plant.data + out.plant.evaluation,
            "seconds": out.seconds,
            "environment_seconds": plant_seconds,
            "transitions": out.data.len(),
            "terminal_transitions": out.data.transitions().filter(|t| t.terminal).count(),
            "snapshot_bytes": snapshot_bytes,
            "support_points": policy.support.len(),
        })
    }
}

/// Trains the paper's LAWER online on `env` (see `lawer.train`); returns the policy and the
/// report as JSON text.
#[pyfunction]
#[pyo3(signature = (env, *, state_dim, action_low, action_high, f32_actions, angle_dims,
    gamma, bandwidth, selection, collections, episodes, steps, iterations, tau, evaluation_episodes,
    offline_choice, per_cell, hold, seed, progress))]
#[allow(clippy::too_many_arguments)]
pub fn train(
    py: Python<'_>,
    env: Py<PyAny>,
    state_dim: usize,
    action_low: Vec<f64>,
    action_high: Vec<f64>,
    f32_actions: bool,
    angle_dims: Vec<usize>,
    gamma: f64,
    bandwidth: Option<Vec<f64>>,
    selection: String,
    collections: usize,
    episodes: usize,
    steps: usize,
    iterations: usize,
    tau: Option<f64>,
    evaluation_episodes: usize,
    offline_choice: bool,
    per_cell: usize,
    hold: usize,
    seed: u64,
    progress: bool,
) -> PyResult<(Policy, String)> {
    if hold == 0 {
        return Err(PyValueError::new_err(
            "hold must be at least 1 (steps an exploring action is held)",
        ));
    }
    let a = action_low.len();
    check_args(
        state_dim,
        (&action_low, &action_high),
        &angle_dims,
        gamma,
        bandwidth.as_deref(),
    )?;
    check_args_counts(collections, episodes, steps, iterations)?;
    let (lawer, forgetting) = learner_settings(tau, per_cell)?;
    let job = TrainJob {
        env,
        f32_actions,
        low: action_low,
        high: action_high,
        angle_dims,
        gamma,
        bandwidth: bandwidth.clone(),
        params: EnvParams {
            collections,
            episodes,
            steps,
            iterations,
            lawer,
            forgetting,
            select_kernels: kernel_selection(bandwidth.is_some(), &selection)?,
            evaluation_episodes,
            offline_choice,
            hold,
            seed,
        },
        progress,
    };
    let (bytes, report) = py.detach(|| {
        dispatch_dims(state_dim, a, job).unwrap_or_else(|_| {
            Err(PyValueError::new_err(format!(
                "{state_dim} observation and {a} action dims are not supported: 1-{} and 1-{}",
                lawer_trainer::tasks::MAX_CUSTOM_STATE_DIMS,
                lawer_trainer::tasks::MAX_CUSTOM_ACTION_DIMS
            )))
        })
    })?;
    Ok((Policy::from_snapshot(bytes)?, report.to_string()))
}

/// The regressor settings (`tau`, else the default) and the forgetting rule (`per_cell = 0`
/// keeps every transition up to the history cap, as for `lawer fit`), each checked.
fn learner_settings(tau: Option<f64>, per_cell: usize) -> PyResult<(LawerParams, Forgetting)> {
    let defaults = LawerParams::default();
    let lawer = LawerParams {
        tau: tau.unwrap_or(defaults.tau),
        ..defaults
    };
    lawer
        .check()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let forgetting = Forgetting {
        per_cell: if per_cell == 0 { usize::MAX } else { per_cell },
        ..Forgetting::default()
    };
    forgetting
        .check()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((lawer, forgetting))
}

/// `train`'s problem arguments, checked as `lawer fit` checks a custom problem's.
fn check_args(
    state_dim: usize,
    (low, high): (&[f64], &[f64]),
    angle_dims: &[usize],
    gamma: f64,
    bandwidth: Option<&[f64]>,
) -> PyResult<()> {
    let a = low.len();
    let check = |ok: bool, message: String| match ok {
        true => Ok(()),
        false => Err(PyValueError::new_err(message)),
    };
    check(
        a == high.len(),
        "action_low and action_high differ in length".into(),
    )?;
    check(
        low.iter()
            .zip(high)
            .all(|(l, h)| l.is_finite() && h.is_finite() && l < h),
        format!("the action bounds {low:?} to {high:?} must be finite with low < high"),
    )?;
    check(
        angle_dims.iter().all(|&k| k < state_dim),
        format!("angle_dims {angle_dims:?} must index the {state_dim} state dims"),
    )?;
    check(
        gamma > 0.0 && gamma < 1.0,
        format!("gamma must be in (0, 1), got {gamma}"),
    )?;
    if let Some(b) = bandwidth {
        check(
            b.len() == state_dim + a && b.iter().all(|x| x.is_finite() && *x > 0.0),
            format!(
                "bandwidth needs {} positive values (state then action dims), got {b:?}",
                state_dim + a
            ),
        )?;
    }
    Ok(())
}

/// `train`'s counts: each at least 1.
fn check_args_counts(
    collections: usize,
    episodes: usize,
    steps: usize,
    iterations: usize,
) -> PyResult<()> {
    if collections.min(episodes).min(steps).min(iterations) == 0 {
        return Err(PyValueError::new_err(
            "collections, episodes, steps and iterations must be at least 1",
        ));
    }
    Ok(())
}

/// When `train` chooses the kernels: never when they are given, else as `selection` says.
fn kernel_selection(given: bool, selection: &str) -> PyResult<Selection> {
    match (given, selection) {
        (true, _) => Ok(Selection::Given),
        (false, "first") => Ok(Selection::First),
        (false, "first-scaled") => Ok(Selection::FirstScaled),
        (false, "doubling") => Ok(Selection::Doubling),
        (false, other) => Err(PyValueError::new_err(format!(
            "kernel selection must be 'first', 'first-scaled' or 'doubling', got {other:?}"
        ))),
    }
}
