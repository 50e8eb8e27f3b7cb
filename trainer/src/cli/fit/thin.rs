//! What `lawer fit` keeps of the file: `--per-cell K`, `0` or `auto` (docs/batch.md).

use super::FitArgs;
use crate::thinning::budget::Budget;
use crate::thinning::Thinning;

/// `--per-cell`: a cap (0: none) or `auto` (the memory budget's rule).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PerCell {
    /// At most this many per cell; 0 keeps everything.
    Cap(usize),
    /// Everything within `--fqi-memory`, else the largest cap that fits.
    Auto,
}

/// Value parser of `--per-cell`: a whole number, or `auto`.
pub(super) fn per_cell(text: &str) -> Result<PerCell, String> {
    match text.trim() {
        "auto" => Ok(PerCell::Auto),
        t => t
            .parse::<usize>()
            .map(PerCell::Cap)
            .map_err(|_| format!("'{t}' is neither a whole number nor auto")),
    }
}

/// What `fit` keeps of the file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Thin {
    /// Every transition (`--per-cell 0`).
    All,
    /// At most a given number per cell (`--per-cell K`), thinned as the file streams.
    Cap(Thinning),
    /// Every transition within the FQI's memory budget, else the largest cap that fits.
    Budget(Budget),
}

impl Thin {
    pub(super) fn of(args: &FitArgs) -> Self {
        let rule = |per_cell| Thinning {
            cell: args.cell,
            per_cell,
            seed: args.seed,
            stratify: !args.no_strata,
        };
        match args.per_cell {
            PerCell::Cap(0) => Thin::All,
            PerCell::Cap(k) => Thin::Cap(rule(k)),
            PerCell::Auto => Thin::Budget(Budget {
                bytes: (args.fqi_memory as u64).saturating_mul(1 << 20),
                thinning: rule(Thinning::default().per_cell),
            }),
        }
    }

    /// The fixed cap, if one was given.
    pub(super) fn cap(&self) -> Option<Thinning> {
        match self {
            Thin::Cap(rule) => Some(*rule),
            _ => None,
        }
    }

    /// How the snapshot's settings string names this rule.
    pub(super) fn setting(&self) -> String {
        match self {
            Thin::All => "per-cell=all".to_string(),
            Thin::Cap(t) => format!(
                "cell={} per-cell={} seed={} strata={}",
                t.cell, t.per_cell, t.seed, t.stratify
            ),
            Thin::Budget(b) => format!(
                "per-cell=auto fqi-memory={}MiB cell={} seed={} strata={}",
                b.bytes >> 20,
                b.thinning.cell,
                b.thinning.seed,
                b.thinning.stratify
            ),
        }
    }
}
