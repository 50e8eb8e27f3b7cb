//! What `lawer fit` reads and which kernels it uses: the file, read and thinned as it
//! streams ([`crate::batch`]), the column names, and the kernels given, the task's or chosen
//! from the data.

use super::{FitJob, Thin};
use crate::bandwidth;
use crate::batch::{self, Batch, Format};
use crate::cli::plumbing::CliError;
use crate::cli::progress;
use crate::history::Transition;
use crate::npz;
use crate::problem::Problem;
use crate::thinning::{budget, Thinning};
use crate::transitions_file::{Columns, FileError};
use lawer_shared::kernel::Kernel;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader};
use std::path::PathBuf;

/// Where `lawer fit`'s transitions come from.
pub(super) enum Source {
    /// A CSV or `.npz` file.
    File {
        /// The open file.
        file: std::fs::File,
        /// Its path, for messages and the report.
        path: PathBuf,
    },
    /// Arrays in memory under the `.npz` names (the Python face).
    Arrays {
        /// The arrays.
        arrays: Vec<crate::npz::Array>,
        /// What the report and messages call them.
        name: String,
    },
}

impl Source {
    /// The data's name in messages and the report.
    pub(super) fn name(&self) -> String {
        match self {
            Source::File { path, .. } => path.display().to_string(),
            Source::Arrays { name, .. } => name.clone(),
        }
    }
}

impl FitJob {
    /// Sets the kernels of `problem` as `--bandwidth` says (choosing them on `data` for
    /// `auto`); returns the bandwidth report.
    pub(super) fn kernels<const S: usize, const A: usize, const SA: usize>(
        &self,
        problem: &mut Problem<S, A>,
        data: &[Transition<S, A>],
        iterations: usize,
    ) -> Result<Value, CliError> {
        let (angle_mask, gamma) = (problem.angle_mask, problem.gamma);
        self.bandwidth.apply(problem, || {
            let spinner = progress::spinner(format!(
                "{} transitions: choosing the kernels by leave-one-out error",
                data.len()
            ));
            let selected = bandwidth::select::<S, A, SA>(
                &self.config,
                data,
                angle_mask,
                gamma,
                iterations,
                bandwidth::ROUNDS,
            );
            spinner.finish_and_clear();
            selected
        })
    }

    /// Reads the file (a spinner meanwhile), thinning it as it streams with `thin`'s state
    /// kernel and rule.
    pub(super) fn read<const S: usize, const A: usize>(
        &self,
        problem: &Problem<S, A>,
        thin: Option<(Kernel<f64, S>, Thinning)>,
    ) -> Result<Batch<S, A>, CliError> {
        let columns = self.columns::<S, A>()?;
        let name = self.source.name();
        let bounds = (&problem.action_low, &problem.action_high);
        let angles = &problem.angle_mask;
        let batch = match &self.source {
            Source::File { file, .. } => {
                let reading = progress::spinner(format!("reading {name}"));
                let batch = reader(file)
                    .and_then(|r| batch::load::<S, A>(r, &columns, bounds, angles, thin));
                reading.finish_and_clear();
                batch
            }
            Source::Arrays { arrays, .. } => {
                batch::load_arrays::<S, A>(arrays, bounds, angles, thin)
            }
        };
        let batch = batch.map_err(|e| CliError::input(format!("{name}: {e}")))?;
        let named = !(self.state_columns.is_empty() && self.action_columns.is_empty());
        if batch.format == Format::Npz && named {
            return Err(CliError::input(format!(
                "{name}: --state and --action name CSV columns; an .npz file has the arrays {}",
                crate::npz::transitions::NPZ_ARRAYS.join(", ")
            )));
        }
        Ok(batch)
    }

    /// `--bandwidth auto` on `data`: the data are first thinned on a fine provisional grid
    /// (from the data's spread, [`bandwidth::PROVISIONAL_MULTIPLIER`], 4 per cell, or the
    /// given cap), the kernels are chosen on what is left, and `data` is then kept whole,
    /// thinned with the chosen kernel to the cap, or to the budget. Why not choose on what the
    /// FQI uses: on a log whose density follows one behaviour's path, the leave-one-out
    /// error favours kernels fitted to that path (docs/batch.md measures what they lose).
    /// Returns the transitions to fit, the thinning report and the bandwidth report.
    pub(super) fn choose_kernels<const S: usize, const A: usize, const SA: usize>(
        &self,
        problem: &mut Problem<S, A>,
        data: Vec<Transition<S, A>>,
        iterations: usize,
    ) -> Result<(Vec<Transition<S, A>>, Value, Value), CliError> {
        let pilot_rule = match self.thinning {
            Thin::All => {
                let report = self.kernels::<S, A, SA>(problem, &data, iterations)?;
                return Ok((data, Value::Null, report));
            }
            Thin::Cap(rule) => rule,
            Thin::Budget(b) => b.thinning,
        };
        let (base, _) = bandwidth::base(&data);
        let provisional = base.map(|d| d * bandwidth::PROVISIONAL_MULTIPLIER);
        let provisional = Kernel::from_bandwidth(&provisional, problem.angle_mask);
        let bounds = (problem.action_low, problem.action_high);
        let (pilot, _) = batch::thin(&data, provisional, bounds, pilot_rule);
        let mut report = self.kernels::<S, A, SA>(problem, &pilot, iterations)?;
        report["pilot_transitions"] = json!(pilot.len());
        let (kept, thinning) = self.keep(problem, data, None);
        Ok((kept, thinning, report))
    }

    /// The transitions to fit with `problem`'s kernels set, and the `thinning` report:
    /// `data` whole (`--per-cell 0`, or within the budget), thinned to the fixed cap (`cells`
    /// counted while it streamed, or thinned now), or to the budget's largest cap.
    pub(super) fn keep<const S: usize, const A: usize>(
        &self,
        problem: &Problem<S, A>,
        data: Vec<Transition<S, A>>,
        cells: Option<usize>,
    ) -> (Vec<Transition<S, A>>, Value) {
        let bounds = (problem.action_low, problem.action_high);
        let rule_json = |t: &Thinning, cells: Option<usize>| json!({"cell": t.cell, "per_cell": t.per_cell, "seed": t.seed, "strata": t.stratify, "cells": cells});
        match self.thinning {
            Thin::All => (data, Value::Null),
            Thin::Cap(rule) => match cells {
                Some(c) => (data, rule_json(&rule, Some(c))),
                None => {
                    let (kept, c) = batch::thin(&data, problem.state_kernel(), bounds, rule);
                    (kept, rule_json(&rule, Some(c)))
                }
            },
            Thin::Budget(b) => {
                let d = budget::within(&data, &problem.state_kernel(), self.radius2(), bounds, &b);
                let mut report = match &d.thinning {
                    Some(rule) => rule_json(rule, d.cells),
                    None => json!({"per_cell": null}),
                };
                report["rule"] = json!("budget");
                report["fqi_memory_budget"] = json!(b.bytes);
                report["fqi_memory_all"] = json!(d.all_bytes);
                report["fqi_memory_kept"] = json!(d.kept_bytes);
                (d.kept, report)
            }
        }
    }

    /// The squared scaled distance of the kernel's weight cut-off.
    fn radius2(&self) -> f64 {
        (1.0 / self.config.cutoff).ln()
    }

    /// The column names for `S` x `A` dims: the given ones, or the standard `s0.., a0..`.
    pub(super) fn columns<const S: usize, const A: usize>(&self) -> Result<Columns, CliError> {
        let standard = Columns::standard(S, A);
        let pick = |given: &[String], n: usize, default: Vec<String>, flag: &str| match given.len()
        {
            0 => Ok(default),
            k if k == n => Ok(given.to_vec()),
            k => Err(CliError::input(format!(
                "--{flag} names {k} columns, the problem has {n}"
            ))),
        };
        Ok(Columns {
            state: pick(&self.state_columns, S, standard.state, "state")?,
            action: pick(&self.action_columns, A, standard.action, "action")?,
        })
    }
}

/// The file, buffered. An `.npz` archive (read whole by [`batch::load`]) is bounded:
/// more than [`npz::MAX_ARCHIVE_BYTES`] is refused, by its size where it has one, or as
/// soon as a stream gives more; a CSV is read a line at a time, each line bounded
/// ([`crate::transitions_file::MAX_LINE_BYTES`]).
fn reader(file: &std::fs::File) -> Result<Box<dyn BufRead + '_>, FileError> {
    let mut reader = BufReader::with_capacity(1 << 16, file);
    let start = reader
        .fill_buf()
        .map_err(|e| FileError::whole(format!("cannot read: {e}")))?;
    if Format::sniff(start) == Format::Csv {
        return Ok(Box::new(reader));
    }
    let size = file
        .metadata()
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.len());
    if size.is_some_and(|n| n > npz::MAX_ARCHIVE_BYTES) {
        return Err(FileError::whole(format!(
            "{} bytes: {}",
            size.unwrap_or(0),
            npz::too_large()
        )));
    }
    Ok(Box::new(BufReader::new(npz::bounded(reader))))
}
