//! The data as a model of the plant: at a query `(s, a)`, eq. 13's locally weighted linear
//! smoother over `[1, s, a]` (weights `w_j(s) w_j^a(a)`, the Q-function's kernels) applied to
//! the logged transitions' state changes, rewards and terminal flags instead of to Q targets. Where the
//! kernel mass of the data near the query is below [`MIN_SUPPORT`], the model refuses: the
//! regression would extrapolate, and an evaluation must not trust it there.

use crate::history::Transition;
use crate::lawer::{joint_input, q_smoother_row};
use crate::neighbours::{GridIndex, Neighbour};
use lawer_shared::angle::{wrap, wrap_difference};
use lawer_shared::kernel::Kernel;

/// The least joint kernel mass `sum_j w_j(s) w_j^a(a)` at which the model answers: one
/// datum's worth at the query itself. Below it the local regression rests on the tails of a
/// few kernels and extrapolates.
pub const MIN_SUPPORT: f64 = 1.0;

/// The model's answer at one query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction<const S: usize> {
    /// The predicted next state (angles wrapped).
    pub next: [f64; S],
    /// The predicted reward.
    pub reward: f64,
    /// The predicted chance that the step ends the episode: the logged terminal flags
    /// (gymnasium's `terminated`, not a time limit) smoothed as the rewards are, clamped to
    /// `[0, 1]`; exactly 0 where no neighbour is terminal.
    pub terminal: f64,
    /// The joint kernel mass behind it.
    pub support: f64,
    /// Whether no datum's joint weight reached the cut-off and the state neighbours answered
    /// ([`DataModel::with_state_fallback`]).
    pub extrapolated: bool,
}

/// The data's neighbours of one query `(s, a)`: `(index, joint weight, scaled [s, a]
/// difference)` for every transition at or above the cut-off, and their total weight.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Query<const SA: usize> {
    /// `(j, w_j(s) w_j^a(a), [s_j - s, a_j - a] scaled)`.
    pub rows: Vec<(u32, f64, [f64; SA])>,
    /// `sum_j w_j(s) w_j^a(a)`: the data's kernel mass at the query.
    pub support: f64,
    /// Whether the rows are the state neighbours' ([`DataModel::with_state_fallback`]).
    pub fallback: bool,
}

/// Logged transitions indexed as a model of the plant.
pub struct DataModel<'a, const S: usize, const A: usize> {
    data: &'a [Transition<S, A>],
    index: GridIndex<'a, S>,
    state_kernel: &'a Kernel<f64, S>,
    action_kernel: &'a Kernel<f64, A>,
    ridge: f64,
    cutoff: f64,
    worst_reward: f64,
    min_support: f64,
    state_fallback: bool,
    forbidden: Option<&'a Forbidden<'a, S>>,
}

/// The states a task says to avoid ([`lawer_shared::Task::forbidden`], a puddle): an offline
/// rollout that enters them fails there ([`crate::offline::rollout`]).
pub type Forbidden<'a, const S: usize> = dyn Fn(&[f64; S]) -> bool + Sync + 'a;

impl<'a, const S: usize, const A: usize> DataModel<'a, S, A> {
    /// The model of `data` (whose states are `points`, in order) with the Q-function's
    /// kernels, eq. 13's relative `ridge`, and weights below `cutoff` dropped.
    pub fn new(
        data: &'a [Transition<S, A>],
        points: &'a [[f64; S]],
        (state_kernel, action_kernel): (&'a Kernel<f64, S>, &'a Kernel<f64, A>),
        ridge: f64,
        cutoff: f64,
    ) -> Self {
        DataModel {
            data,
            index: GridIndex::new(state_kernel, points, (1.0 / cutoff).ln()),
            state_kernel,
            action_kernel,
            ridge,
            cutoff,
            worst_reward: data.iter().map(|t| t.r).fold(f64::INFINITY, f64::min),
            min_support: MIN_SUPPORT,
            state_fallback: false,
            forbidden: None,
        }
    }

    /// The same model with the task's forbidden states: a rollout that the model takes from
    /// an allowed state into a forbidden one ends there as a failure, every remaining step
    /// scored at the data's worst reward, as where the model refuses (one that starts inside
    /// them is not failed for being there). A constraint the return alone prices too cheaply
    /// (a puddle's edge costs little) is then one an offline choice will not trade for return.
    pub fn with_forbidden(mut self, forbidden: Option<&'a Forbidden<'a, S>>) -> Self {
        self.forbidden = forbidden;
        self
    }

    /// Whether `s` is a forbidden state of the model's task (never, without one).
    pub fn forbids(&self, s: &[f64; S]) -> bool {
        self.forbidden.is_some_and(|f| f(s))
    }

    /// The same model answering wherever the data's kernel mass reaches `min_support`
    /// (default [`MIN_SUPPORT`]; 0: wherever the regression has any datum within the cut-off).
    pub fn with_min_support(mut self, min_support: f64) -> Self {
        self.min_support = min_support;
        self
    }

    /// The same model answering, where no datum's joint weight `w_j(s) w_j^a(a)` reaches
    /// the cut-off but some state weight `w_j(s)` does, from those state neighbours alone:
    /// eq. 13's regression over `[1, s, a]` with the weights `w_j(s)`, linear in the action
    /// beyond the logged ones. The query's support stays the joint mass (below the cut-off,
    /// so the step counts as low support). For an estimate of one policy: a policy that acts
    /// more decisively than the behaviour did (a log of random forces, a controller that
    /// pushes harder on the way to the goal) leaves the action kernel's reach where the
    /// states are well logged, and there the plant's response to the action is what the
    /// neighbours' regression on it says, not the data's worst reward. Not for ranking
    /// candidates, where leaving the data must not win.
    pub fn with_state_fallback(mut self) -> Self {
        self.state_fallback = true;
        self
    }

    /// The transitions behind the model.
    pub fn data(&self) -> &'a [Transition<S, A>] {
        self.data
    }

    /// The lowest reward in the data (what an evaluation assumes where the model refuses).
    pub fn worst_reward(&self) -> f64 {
        self.worst_reward
    }

    /// The data's neighbours of the query `(s, a)` (`SA = S + A`): every transition whose
    /// joint weight `w_j(s) w_j^a(a)` reaches the cut-off, with that weight and the scaled
    /// `[s, a]` difference, and the total weight (the support). `buf` is scratch space for
    /// the neighbour search.
    pub fn neighbours<const SA: usize>(
        &self,
        s: &[f64; S],
        a: &[f64; A],
        buf: &mut Vec<Neighbour<S>>,
    ) -> Query<SA> {
        let query = self.state_kernel.wrap_query(s);
        self.index.query(&query, buf);
        let mut support = 0.0;
        let mut rows = Vec::with_capacity(buf.len());
        for n in buf.iter() {
            let t = &self.data[n.index as usize];
            let (w, d) = joint_input::<S, A, SA>(self.action_kernel, n.weight, &n.z, &t.a, a);
            if w >= self.cutoff {
                support += w;
                rows.push((n.index, w, d));
            }
        }
        let fallback = rows.is_empty() && self.state_fallback;
        if fallback {
            for n in buf.iter() {
                let t = &self.data[n.index as usize];
                let (w, d) = joint_input::<S, A, SA>(self.action_kernel, n.weight, &n.z, &t.a, a);
                support += w;
                rows.push((n.index, n.weight, d));
            }
        }
        Query {
            rows,
            support,
            fallback,
        }
    }

    /// Eq. 13's smoother row over a query's neighbours, every weight multiplied by
    /// `multiplicity[j]` (a bootstrap replicate; `None`: all 1). Empty where the regression
    /// has no data. The cut-off chose the neighbours ([`DataModel::neighbours`]); it is not
    /// applied again to the multiplied weights: a replicate that drew a neighbour with a
    /// small multiplicity reweights it, it does not lose it (that made replicates refuse
    /// where the data's model answers, and put every replicate of a policy that just
    /// reaches a goal below the estimate).
    pub fn row<const SA: usize>(
        &self,
        query: &Query<SA>,
        multiplicity: Option<&[f64]>,
    ) -> Vec<(u32, f64)> {
        let weighted = query.rows.iter().filter_map(|&(j, w, d)| {
            let m = multiplicity.map_or(1.0, |m| m.get(j as usize).copied().unwrap_or(0.0));
            (m > 0.0).then_some((j, w * m, d))
        });
        q_smoother_row::<SA>(self.ridge, 0.0, weighted)
    }

    /// The model at `(s, a)` (`SA = S + A`), with every transition's weight in the regression
    /// multiplied by `multiplicity[j]` (a bootstrap replicate; `None`: all 1). `None` where
    /// the data's support (without the multiplicities: whether the model may answer is a
    /// property of the coverage) is below the model's least support ([`MIN_SUPPORT`] unless
    /// [`DataModel::with_min_support`] says otherwise). `buf` is scratch space for the
    /// neighbour search.
    pub fn predict<const SA: usize>(
        &self,
        s: &[f64; S],
        a: &[f64; A],
        multiplicity: Option<&[f64]>,
        buf: &mut Vec<Neighbour<S>>,
    ) -> Option<Prediction<S>> {
        let query = self.state_kernel.wrap_query(s);
        let found = self.neighbours::<SA>(s, a, buf);
        if found.support < self.min_support {
            return None;
        }
        let row = self.row(&found, multiplicity);
        if row.is_empty() {
            return None;
        }
        let (support, extrapolated) = (found.support, found.fallback);
        let mask = self.state_kernel.angle;
        // The rewards of the terminal neighbours apart: where the flags' smoother leaves
        // [0, 1] and is clamped, the reward follows the clamp (`consistent`).
        let (mut change, mut reward, mut ending, mut terminal) = ([0.0; S], 0.0, 0.0, 0.0);
        for (j, h) in row {
            let t = &self.data[j as usize];
            if t.terminal {
                ending += h * t.r;
                terminal += h;
            } else {
                reward += h * t.r;
            }
            for k in 0..S {
                let d = t.next[k] - t.s[k];
                change[k] += h * if mask[k] { wrap_difference(d) } else { d };
            }
        }
        let next = std::array::from_fn(|k| {
            let x = query[k] + change[k];
            if mask[k] {
                wrap(x)
            } else {
                x
            }
        });
        let (reward, terminal) = consistent(reward, ending, terminal);
        Some(Prediction {
            next,
            reward,
            terminal,
            support,
            extrapolated,
        })
    }
}

/// The expected reward and the terminal chance of a step from the smoother's sums over the
/// continuing neighbours' rewards (`going`), the terminal neighbours' rewards (`ending`) and
/// the terminal neighbours' weights (`terminal`; the row's weights sum to 1). Within [0, 1]
/// the chance is the smoother's and the reward its sum over all neighbours; beyond, the
/// chance is clamped and the reward is the mean over the side that the clamp keeps (an
/// episode certain to end pays what the ending steps pay, one certain to go on what the
/// continuing steps pay), not the sum that the unclamped weights gave.
fn consistent(going: f64, ending: f64, terminal: f64) -> (f64, f64) {
    if terminal > 1.0 {
        (ending / terminal, 1.0)
    } else if terminal < 0.0 {
        (going / (1.0 - terminal), 0.0)
    } else {
        (ending + going, terminal)
    }
}

#[cfg(test)]
mod tests {
    use super::{consistent, DataModel, MIN_SUPPORT};
    use crate::history::Transition;
    use lawer_shared::kernel::Kernel;

    /// `s' = s + 0.2 a`, reward `-s^2`, logged on [-1, 1] with small actions only
    /// (|a| <= 0.1): a policy pushing with a = 0.8 leaves the action kernel's reach
    /// everywhere. The state fallback answers from the state neighbours' regression on the
    /// action, linear beyond the logged ones (exact here: the plant is linear), and counts the
    /// step as low support; without it the model has no datum and refuses.
    #[test]
    fn the_state_fallback_answers_an_action_beyond_the_logged_ones() {
        let data: Vec<Transition<1, 1>> = (0..400)
            .map(|i| {
                let (s, a) = (
                    -1.0 + i as f64 / 200.0,
                    0.1 * ((i * 7) % 11) as f64 / 5.0 - 0.1,
                );
                Transition {
                    s: [s],
                    a: [a],
                    r: -s * s,
                    next: [s + 0.2 * a],
                    terminal: false,
                }
            })
            .collect();
        let points: Vec<[f64; 1]> = data.iter().map(|t| t.s).collect();
        let sk = Kernel::from_bandwidth(&[400.0], [false]);
        let ak = Kernel::from_bandwidth(&[400.0], [false]);
        let plain = DataModel::new(&data, &points, (&sk, &ak), 1e-2, 1e-3).with_min_support(0.0);
        let mut buf = Vec::new();
        assert!(plain.predict::<2>(&[0.3], &[0.8], None, &mut buf).is_none());
        // Within the logged actions both answer alike.
        let near = plain.predict::<2>(&[0.3], &[0.05], None, &mut buf).unwrap();
        let fallback = plain.with_state_fallback();
        let same = fallback
            .predict::<2>(&[0.3], &[0.05], None, &mut buf)
            .unwrap();
        assert_eq!(near.next[0].to_bits(), same.next[0].to_bits());
        assert_eq!(near.support.to_bits(), same.support.to_bits());
        let far = fallback
            .predict::<2>(&[0.3], &[0.8], None, &mut buf)
            .unwrap();
        assert!((far.next[0] - 0.46).abs() < 2e-3, "{far:?}");
        assert!((far.reward + 0.09).abs() < 2e-3, "{far:?}");
        assert!(far.support < MIN_SUPPORT, "{far:?}");
        // No state neighbour at all: refused still.
        assert!(fallback
            .predict::<2>(&[3.0], &[0.8], None, &mut buf)
            .is_none());
    }

    /// A query whose few neighbours weigh just above the cut-off (about 0.002 against
    /// 0.001): a bootstrap replicate that draws them at 0.4 reweights them, it does not lose
    /// them, so it answers where the data's model answers (a replicate that refused there
    /// scored the worst reward for the rest of its episode).
    #[test]
    fn a_replicate_reweights_the_neighbours_the_cut_off_chose() {
        let data: Vec<Transition<1, 1>> = [-0.01, 0.0, 0.01]
            .iter()
            .enumerate()
            .map(|(i, &s)| Transition {
                s: [s],
                a: [0.1 * i as f64],
                r: -1.0,
                next: [s + 0.5],
                terminal: false,
            })
            .collect();
        let points: Vec<[f64; 1]> = data.iter().map(|t| t.s).collect();
        let sk = Kernel::from_bandwidth(&[1.0], [false]);
        let ak = Kernel::from_bandwidth(&[1.0], [false]);
        let model = DataModel::new(&data, &points, (&sk, &ak), 1e-2, 1e-3).with_min_support(0.0);
        let (mut buf, at) = (Vec::new(), [500f64.ln().sqrt()]);
        let plain = model.predict::<2>(&at, &[0.1], None, &mut buf).unwrap();
        assert!(plain.support < 0.01, "{plain:?}");
        let drawn = model
            .predict::<2>(&at, &[0.1], Some(&[0.4; 3]), &mut buf)
            .unwrap();
        // The same weights times a common factor: the same regression.
        assert!(
            (drawn.next[0] - plain.next[0]).abs() < 1e-9,
            "{drawn:?} {plain:?}"
        );
        assert_eq!(drawn.support.to_bits(), plain.support.to_bits());
    }

    /// A goal that pays 100 on its terminal step and -1 otherwise: where eq. 13's signed
    /// weights put more (or less) than all of the row's weight on terminal neighbours, the
    /// clamped chance keeps the reward of the side it keeps, never 130 or -30.
    #[test]
    fn the_reward_follows_the_clamped_terminal_chance() {
        // Within [0, 1]: the smoother's own sums, the chance as it is.
        assert_eq!(consistent(-0.7, 30.0, 0.3), (29.3, 0.3));
        // 1.3 of the weight on terminal neighbours paying 100 each: certain to end, paying 100.
        let (r, p) = consistent(0.3, 130.0, 1.3);
        assert_eq!(p, 1.0);
        assert!((r - 100.0).abs() < 1e-12, "{r}");
        // -0.3 on them: certain to go on, paying the continuing neighbours' -1.
        let (r, p) = consistent(-1.3, -30.0, -0.3);
        assert_eq!(p, 0.0);
        assert!((r + 1.0).abs() < 1e-12, "{r}");
        // No terminal neighbour: exactly the sum over the others, as before the flags.
        assert_eq!(consistent(-0.25, 0.0, 0.0), (-0.25, 0.0));
    }
}
