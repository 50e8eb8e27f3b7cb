//! The Q models of the CE baselines, scored at any `(s, a)`: extra-trees and the net over the
//! joined `[s, a]` input, and eq. 13's LWR (CE-LWR).

use super::extra_trees::ExtraTrees;
use super::net::Net;
use crate::history::Transition;
use crate::lawer::{join, joint_input};
use crate::neighbours::GridIndex;
use lawer_shared::kernel::Kernel;
use lawer_shared::ridge::LocalRidge;

/// `a -> Q(s, a)` at one state.
pub type ActionValue<'a, const A: usize> = Box<dyn Fn(&[f64; A]) -> f64 + 'a>;

/// `Q(s, .)` at one state: the state's share of the work is done once, then any number of
/// actions are scored.
pub trait QModel<const S: usize, const A: usize>: Sync {
    /// The function `a -> Q(s, a)`.
    fn at_state<'a>(&'a self, s: &[f64; S]) -> ActionValue<'a, A>;
}

/// A regressor over the joined `[s, a]` input.
pub struct Joined<F>(pub F);

impl<const S: usize, const A: usize, const SA: usize> QModel<S, A> for Joined<ExtraTrees<SA>> {
    fn at_state<'a>(&'a self, s: &[f64; S]) -> ActionValue<'a, A> {
        let s = *s;
        Box::new(move |a| self.0.predict(&join::<S, A, SA>(&s, a)))
    }
}

impl<const S: usize, const A: usize, const SA: usize> QModel<S, A> for Joined<Net<SA>> {
    fn at_state<'a>(&'a self, s: &[f64; S]) -> ActionValue<'a, A> {
        let s = *s;
        Box::new(move |a| self.0.predict(&join::<S, A, SA>(&s, a)))
    }
}

/// Eq. 13 at arbitrary `(s, a)`: the LWR over `[1, s, a]` with weights `w_j(s) w_j^a(a)`
/// ([`joint_input`], the inputs LAWER's hat matrix is built from), weights below `cutoff`
/// dropped, predicting the targets `y`.
pub struct LwrQ<'a, const S: usize, const A: usize, const SA: usize> {
    /// The state neighbour search over the data.
    pub index: &'a GridIndex<'a, S>,
    /// The data.
    pub data: &'a [Transition<S, A>],
    /// The action kernel `D_A`.
    pub action_kernel: &'a Kernel<f64, A>,
    /// Ridge, relative to the local weight mass.
    pub ridge: f64,
    /// Joint weights below this are dropped.
    pub cutoff: f64,
    /// The value where no neighbour has weight.
    pub fallback: f64,
    /// The regression targets.
    pub y: Vec<f64>,
}

impl<const S: usize, const A: usize, const SA: usize> QModel<S, A> for LwrQ<'_, S, A, SA> {
    fn at_state<'b>(&'b self, s: &[f64; S]) -> ActionValue<'b, A> {
        let mut nb = Vec::new();
        self.index.query(s, &mut nb);
        Box::new(move |a| {
            let mut reg = LocalRidge::<f64, SA, 1>::new();
            for n in &nb {
                let j = n.index as usize;
                let (w, d) =
                    joint_input::<S, A, SA>(self.action_kernel, n.weight, &n.z, &self.data[j].a, a);
                if w >= self.cutoff {
                    reg.push(w, &d, &[self.y[j]]);
                }
            }
            reg.solve(self.ridge)
                .map_or(self.fallback, |fit| fit.intercept[0])
        })
    }
}
