//! The episodes of a log, recovered from its order: a transition continues the episode of the
//! one before it when its state is exactly the previous next state and that one was not
//! terminal; otherwise it starts an episode. The start states and the episodes' lengths are
//! what an offline estimate of "the return" needs when the data come without a task: where
//! episodes begin and how long they run.

/// Start states kept (the first ones of the file; the count goes on past it).
pub const MAX_STARTS: usize = 4096;

/// The episode structure of a log, built one transition at a time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Episodes<const S: usize> {
    /// The first [`MAX_STARTS`] start states, in file order.
    pub starts: Vec<[f64; S]>,
    /// Episodes in the file.
    pub count: usize,
    /// Episodes that ended on a terminal flag (the others ran on to the next start, or to
    /// the end of the file).
    pub terminated: usize,
    /// Lengths of the finished episodes (and of the last one), in file order, bounded like the
    /// starts; only for the median.
    lengths: Vec<usize>,
    /// The previous transition's next state and terminal flag, and the running length.
    last: Option<([f64; S], bool)>,
    running: usize,
}

impl<const S: usize> Episodes<S> {
    /// Takes the next transition of the file.
    pub fn push(&mut self, s: &[f64; S], next: &[f64; S], terminal: bool) {
        let continues = matches!(self.last, Some((prev, done)) if !done
            && prev.iter().zip(s).all(|(a, b)| a.to_bits() == b.to_bits()));
        if !continues {
            self.close();
            self.count += 1;
            if self.starts.len() < MAX_STARTS {
                self.starts.push(*s);
            }
        }
        self.running += 1;
        self.terminated += usize::from(terminal);
        self.last = Some((*next, terminal));
    }

    fn close(&mut self) {
        if self.running > 0 && self.lengths.len() < MAX_STARTS {
            self.lengths.push(self.running);
        }
        self.running = 0;
    }

    /// The median episode length (the lower middle of an even count; 0 without data).
    pub fn median_length(&self) -> usize {
        let mut v = self.lengths.clone();
        if self.running > 0 && v.len() < MAX_STARTS {
            v.push(self.running);
        }
        v.sort_unstable();
        v.get(v.len().saturating_sub(1) / 2).copied().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_terminals_and_jumps_split_episodes() {
        let mut e = Episodes::<1>::default();
        // 0 -> 1 -> 2 (three steps), then a jump to 5 -> 6 (terminal), then 6 -> 7 again
        // (after a terminal: a new episode even though the state chains).
        for (s, n, t) in [
            (0.0, 1.0, false),
            (1.0, 2.0, false),
            (2.0, 3.0, false),
            (5.0, 6.0, true),
            (6.0, 7.0, false),
        ] {
            e.push(&[s], &[n], t);
        }
        assert_eq!(e.count, 3);
        assert_eq!(e.starts, vec![[0.0], [5.0], [6.0]]);
        assert_eq!(e.median_length(), 1);
        let mut f = Episodes::<1>::default();
        for k in 0..10 {
            f.push(&[k as f64], &[(k + 1) as f64], false);
        }
        assert_eq!((f.count, f.median_length()), (1, 10));
    }
}
