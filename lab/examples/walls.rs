//! Do the walls beside the goal keep LAWER's puddle agents from it? (docs/results.md, "Why
//! the puddle agents rest short of the goal").
//!
//! The goal (0.9 on every axis) lies 0.1 from the walls at 1. For each seed this trains LAWER
//! with chosen kernels as `lawer experiment PUDDLE --algo lawer-auto --cycles C --iterations
//! 50` does, twice: on the task, and on one of two counterfactual plants, the task in every
//! other respect (dynamics, clipping and zeroed velocity at the walls, rewards, puddles):
//!
//! - `no-penalty`: a step that leaves the area pays no extra -5; both policies are run from
//!   the fixed start on the task itself;
//! - `goal G`: the goal moved to `G` on every axis (the reward's distance term and the success
//!   test follow it), e.g. 0.7, 0.3 from the walls; each policy is run on the plant it was
//!   trained on.
//!
//! Each run is judged by the experiment's success test (the last tenth of the episode within
//! 0.1 of the goal, no step in a puddle). The counterfactuals are diagnostics of why the
//! agents stop short, not results for the task.
//!
//! ```text
//! cargo run --release -p lawer-trainer --example walls -- [puddle-2d|puddle-3d] [TRIALS] [CYCLES] [no-penalty|G]
//! ```
//!
//! Defaults: 10 trials, 5 collections, `no-penalty`. Trials run in parallel
//! (`RAYON_NUM_THREADS`); seeds are 1..=TRIALS, as the experiment's.

use lawer_shared::puddle::{leaves_area, Puddle, GOAL, WALL_PENALTY};
use lawer_shared::settings::TaskSettings;
use lawer_shared::task::{Step, TaskId};
use lawer_shared::Task;
use lawer_trainer::bandwidth::select_for_task;
use lawer_trainer::collect::evaluation_episode;
use lawer_trainer::experiment::succeeded;
use lawer_trainer::params::{Export, Forgetting, LawerParams, TrainParams};
use lawer_trainer::problem::Problem;
use lawer_trainer::train::train_on;
use rayon::prelude::*;

/// How the counterfactual plant differs from the task.
#[derive(Clone, Copy, Debug)]
enum Change {
    /// Leaving the area costs nothing extra.
    NoPenalty,
    /// The goal moved here (its first `K` coordinates are used).
    Goal([f64; 3]),
}

/// The task `T` with one [`Change`].
#[derive(Clone, Copy, Debug)]
struct Variant<T> {
    task: T,
    change: Change,
}

impl<T: Task<S, A>, const S: usize, const A: usize> Task<S, A> for Variant<T> {
    fn id(&self) -> TaskId {
        self.task.id()
    }
    fn angle_mask(&self) -> [bool; S] {
        self.task.angle_mask()
    }
    fn action_low(&self) -> [f64; A] {
        self.task.action_low()
    }
    fn action_high(&self) -> [f64; A] {
        self.task.action_high()
    }
    fn episode_steps(&self) -> usize {
        self.task.episode_steps()
    }
    fn fixed_start(&self) -> [f64; S] {
        self.task.fixed_start()
    }
    fn random_start(&self, uniform: &[f64; S]) -> [f64; S] {
        self.task.random_start(uniform)
    }
    fn step(&self, s: &[f64; S], a: &[f64; A]) -> Step<S> {
        let mut step = self.task.step(s, a);
        let k = S / 2;
        match self.change {
            Change::NoPenalty => {
                if leaves_area(&s[..k], &s[k..], &self.clip_action(a)) {
                    step.reward -= WALL_PENALTY;
                }
            }
            // The task's reward has -|p - 0.9|^2 at the step's starting position.
            Change::Goal(g) => {
                step.reward += s[..k]
                    .iter()
                    .zip(g)
                    .map(|(p, g)| (p - GOAL).powi(2) - (p - g).powi(2))
                    .sum::<f64>();
            }
        }
        step
    }
    fn at_goal(&self, s: &[f64; S]) -> bool {
        distance(s, self.goal()) < 0.1
    }
    fn forbidden(&self, s: &[f64; S]) -> bool {
        self.task.forbidden(s)
    }
}

/// One trial's outcome on the task.
struct Outcome {
    success: bool,
    distance: f64,
    task_return: f64,
    wall_hits: usize,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let world = args.first().map_or("puddle-2d", String::as_str);
    let trials = number(&args, 1, "TRIALS").unwrap_or(10);
    let cycles = number(&args, 2, "CYCLES").unwrap_or(5);
    let change = match args.get(3).map(String::as_str) {
        None | Some("no-penalty") => Change::NoPenalty,
        Some(text) => match goal(text) {
            Some(g) => Change::Goal(g),
            None => fail(&format!(
                "the change is 'no-penalty' or a goal G or G1,G2[,G3] in (0.1, 0.9), got '{text}'"
            )),
        },
    };
    match world {
        "puddle-2d" => {
            compare::<_, 4, 2, 6>(Puddle::<2>, &Puddle::<2>::SETTINGS, change, trials, cycles)
        }
        "puddle-3d" => {
            compare::<_, 6, 3, 9>(Puddle::<3>, &Puddle::<3>::SETTINGS, change, trials, cycles)
        }
        other => fail(&format!("unknown world '{other}' (puddle-2d or puddle-3d)")),
    }
}

impl<T> Variant<T> {
    /// The goal the plant rewards.
    fn goal(&self) -> [f64; 3] {
        match self.change {
            Change::NoPenalty => [GOAL; 3],
            Change::Goal(g) => g,
        }
    }
}

/// `G` on every axis, or `G1,G2[,G3]` (missing axes at the task's 0.9), each in (0.1, 0.9).
fn goal(text: &str) -> Option<[f64; 3]> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|t| t.parse().ok())
        .collect::<Option<_>>()?;
    if parts.is_empty() || parts.len() > 3 || parts.iter().any(|&g| !(g > 0.1 && g < 0.9)) {
        return None;
    }
    let mut g = [parts[0]; 3];
    if parts.len() > 1 {
        g = [GOAL; 3];
        g[..parts.len()].copy_from_slice(&parts);
    }
    Some(g)
}

/// Distance of the position part of `s` from `g`.
fn distance<const S: usize>(s: &[f64; S], g: [f64; 3]) -> f64 {
    s[..S / 2]
        .iter()
        .zip(g)
        .map(|(p, g)| (p - g).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn number(args: &[String], i: usize, name: &str) -> Option<usize> {
    let text = args.get(i)?;
    match text.parse::<usize>() {
        Ok(n) if n > 0 => Some(n),
        _ => fail(&format!(
            "{name} must be a positive whole number, got '{text}'"
        )),
    }
}

fn fail(message: &str) -> ! {
    eprintln!("walls: {message}");
    std::process::exit(2);
}

fn compare<T, const S: usize, const A: usize, const SA: usize>(
    task: T,
    settings: &TaskSettings<S, A>,
    change: Change,
    trials: usize,
    cycles: usize,
) where
    T: Task<S, A> + Copy,
{
    let same = Variant {
        task,
        change: Change::Goal([GOAL; 3]),
    };
    let variant = Variant { task, change };
    // Where the counterfactual policy is judged: on the task, unless the goal moved.
    let judge = match change {
        Change::NoPenalty => same,
        Change::Goal(_) => variant,
    };
    let runs: Vec<(Outcome, Outcome)> = (1..=trials as u64)
        .into_par_iter()
        .map(|seed| {
            (
                trial::<_, _, S, A, SA>(&task, settings, &same, seed, cycles),
                trial::<_, _, S, A, SA>(&variant, settings, &judge, seed, cycles),
            )
        })
        .collect();
    println!(
        "{}: LAWER with chosen kernels, {cycles} collections, L 50; counterfactual {change:?}",
        task.id().name()
    );
    println!("seed | on the task: success, distance, return, wall hits | counterfactual: the same");
    for (seed, (with, other)) in runs.iter().enumerate() {
        println!(
            "{:4} | {:5} {:.3} {:8.2} {:2} | {:5} {:.3} {:8.2} {:2}",
            seed + 1,
            with.success,
            with.distance,
            with.task_return,
            with.wall_hits,
            other.success,
            other.distance,
            other.task_return,
            other.wall_hits
        );
    }
    let count =
        |pick: fn(&(Outcome, Outcome)) -> &Outcome| runs.iter().filter(|r| pick(r).success).count();
    let mean = |pick: fn(&(Outcome, Outcome)) -> &Outcome| {
        runs.iter().map(|r| pick(r).task_return).sum::<f64>() / runs.len() as f64
    };
    println!(
        "success: {}/{trials} on the task, {}/{trials} counterfactual; mean return {:.2} and {:.2}",
        count(|r| &r.0),
        count(|r| &r.1),
        mean(|r| &r.0),
        mean(|r| &r.1)
    );
}

/// Trains on `plant` as the experiment's lawer-auto trial does and runs the exported policy
/// on `judge`.
fn trial<P, T, const S: usize, const A: usize, const SA: usize>(
    plant: &P,
    settings: &TaskSettings<S, A>,
    judge: &Variant<T>,
    seed: u64,
    cycles: usize,
) -> Outcome
where
    P: Task<S, A>,
    T: Task<S, A>,
{
    let config = TrainParams {
        seed,
        cycles,
        lawer: LawerParams::default(),
        forgetting: Forgetting::with_cap(settings.max_transitions),
        iterations: Some(50),
        export: Export::Best,
        variant: lawer_trainer::params::Variant::Paper,
        ..TrainParams::new(seed, cycles, settings.max_transitions)
    };
    let sel =
        select_for_task::<P, S, A, SA>(plant, settings, &config.lawer, seed, &config.forgetting);
    let mut problem = Problem::of(plant, settings);
    problem.state_bandwidth = sel.state;
    problem.action_bandwidth = sel.action;
    let out = train_on::<P, S, A, SA>(plant, settings, &problem, &config, |_| {});
    let ep = evaluation_episode(judge, &out.policy);
    let after: Vec<[f64; S]> = ep.iter().map(|t| t.next).collect();
    let k = S / 2;
    let end = after.last().copied().unwrap_or(judge.fixed_start());
    Outcome {
        success: succeeded(judge, &after),
        distance: distance(&end, judge.goal()),
        task_return: ep.iter().map(|t| t.r).sum(),
        wall_hits: ep
            .iter()
            .filter(|t| leaves_area(&t.s[..k], &t.s[k..], &t.a))
            .count(),
    }
}
