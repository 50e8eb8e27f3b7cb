//! What `lawer fit` reads and which kernels it uses: the file, read and thinned as it
//! streams ([`crate::batch`]), the column names, and the kernels given, the task's or chosen
//! from the data.

use super::FitJob;
use crate::bandwidth;
use crate::batch::{self, Batch, Format};
use crate::cli::plumbing::CliError;
use crate::cli::progress;
use crate::history::Transition;
use crate::npz;
use crate::problem::Problem;
use crate::thinning::Thinning;
use crate::transitions_file::{Columns, FileError};
use lawer_shared::kernel::Kernel;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader};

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
        let reading = progress::spinner(format!("reading {}", self.path.display()));
        let reader = self.reader();
        let bounds = (&problem.action_low, &problem.action_high);
        let batch = reader
            .and_then(|r| batch::load::<S, A>(r, &columns, bounds, &problem.angle_mask, thin))
            .map_err(|e| CliError::input(format!("{}: {e}", self.path.display())));
        reading.finish_and_clear();
        let batch = batch?;
        let named = !(self.state_columns.is_empty() && self.action_columns.is_empty());
        if batch.format == Format::Npz && named {
            return Err(CliError::input(format!(
                "{}: --state and --action name CSV columns; an .npz file has the arrays {}",
                self.path.display(),
                crate::npz::transitions::NPZ_ARRAYS.join(", ")
            )));
        }
        Ok(batch)
    }

    /// The file, buffered. An `.npz` archive (read whole by [`batch::load`]) is bounded:
    /// more than [`npz::MAX_ARCHIVE_BYTES`] is refused, by its size where it has one, or as
    /// soon as a stream gives more; a CSV is read a line at a time, each line bounded
    /// ([`crate::transitions_file::MAX_LINE_BYTES`]).
    fn reader(&self) -> Result<Box<dyn BufRead + '_>, FileError> {
        let mut reader = BufReader::with_capacity(1 << 16, &self.file);
        let start = reader
            .fill_buf()
            .map_err(|e| FileError::whole(format!("cannot read: {e}")))?;
        if Format::sniff(start) == Format::Csv {
            return Ok(Box::new(reader));
        }
        let size = self
            .file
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

    /// `--bandwidth auto` on `data`: with thinning, the data are first thinned on a fine
    /// provisional grid (from the data's spread, [`bandwidth::PROVISIONAL_MULTIPLIER`]), the
    /// kernels are chosen on what is left, and `data` is then thinned with the chosen state
    /// kernel. Returns the transitions to fit, the cells visited and the bandwidth report.
    pub(super) fn choose_kernels<const S: usize, const A: usize, const SA: usize>(
        &self,
        problem: &mut Problem<S, A>,
        data: Vec<Transition<S, A>>,
        iterations: usize,
    ) -> Result<(Vec<Transition<S, A>>, Option<usize>, Value), CliError> {
        let Some(rule) = self.thinning else {
            let report = self.kernels::<S, A, SA>(problem, &data, iterations)?;
            return Ok((data, None, report));
        };
        let (base, _) = bandwidth::base(&data);
        let provisional = base.map(|d| d * bandwidth::PROVISIONAL_MULTIPLIER);
        let provisional = Kernel::from_bandwidth(&provisional, problem.angle_mask);
        let bounds = (problem.action_low, problem.action_high);
        let (pilot, _) = batch::thin(&data, provisional, bounds, rule);
        let mut report = self.kernels::<S, A, SA>(problem, &pilot, iterations)?;
        report["pilot_transitions"] = json!(pilot.len());
        let (kept, cells) = batch::thin(&data, problem.state_kernel(), bounds, rule);
        Ok((kept, Some(cells), report))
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
