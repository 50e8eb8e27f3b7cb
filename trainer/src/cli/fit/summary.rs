//! `lawer fit`'s summary in text: what was fitted, what the plant (for a built-in task) and
//! the offline estimate say of it, and where the snapshot went.

use serde_json::Value;

/// Prints the summary of `report` (the JSON that `report.json` holds).
pub(super) fn print_summary(report: &Value, snapshot: &std::path::Path) {
    let bw = &report["bandwidth"];
    let kept = kept_text(report);
    say!(
        "{}: fitted {} transitions{kept} in {} FQI iterations ({:.1} s); D = {} {}, D_A = {}",
        report["task"].as_str().unwrap_or("?"),
        report["transitions"],
        report["iterations"],
        report["fit_seconds"].as_f64().unwrap_or(f64::NAN),
        bw["state"],
        bw["source"].as_str().unwrap_or("?"),
        bw["action"],
    );
    match report["return"].as_f64() {
        Some(r) => say!(
            "  exploration-free return {r:.2} of the trainer's f64 policy on the task's plant (over it and {} other starts: mean {:.2}, worst {:.2}); the snapshot flown by the f32 runtime: {:.2}",
            report["returns_from_starts"]["others"].as_array().map_or(0, Vec::len),
            report["returns_from_starts"]["mean"].as_f64().unwrap_or(f64::NAN),
            report["returns_from_starts"]["worst"].as_f64().unwrap_or(f64::NAN),
            report["runtime_return"].as_f64().unwrap_or(f64::NAN),
        ),
        None => say!("  custom task: no built-in plant to evaluate on"),
    }
    let e = &report["offline_estimate"];
    if let Some(v) = e["value"].as_f64() {
        let truth = report["return_from_data_starts"]
            .as_f64()
            .map_or(String::new(), |t| {
                format!("; the plant from the same starts: {t:.2}")
            });
        // At most MAX_STARTS of the log's starts, evenly spaced: say so where there are more.
        let (flown, all) = (e["starts"].as_u64(), report["episodes"].as_u64());
        let starts = match (flown, all) {
            (Some(k), Some(n)) if n > k => format!("{k} of the data's {n} episode starts"),
            _ => format!("the data's {} episode starts", e["starts"]),
        };
        say!(
            "  offline estimate (rollouts in the data's model, no plant): mean return {v:.2} over {starts}, {} steps, {:.0}% interval [{:.2}, {:.2}] of {} bootstrap replicates; {}{truth}",
            e["horizon"],
            100.0 * e["level"].as_f64().unwrap_or(f64::NAN),
            e["interval"][0].as_f64().unwrap_or(f64::NAN),
            e["interval"][1].as_f64().unwrap_or(f64::NAN),
            e["replicates"],
            support_text(e),
        );
    }
    if let Some(why) = report["offline_estimate_withheld"].as_str() {
        say!("  no offline estimate: {why}");
    }
    print_choice(
        &report["offline_choice"],
        &report["offline_estimate_withheld"],
    );
    say!(
        "  {} bytes, {} support points -> {}",
        report["snapshot_bytes"],
        report["support_points"],
        snapshot.display()
    );
}

/// Where the estimate's steps stood on the data, in words: the low-support share, and of
/// it the steps answered from the state neighbours alone and those not answered, where any.
fn support_text(e: &Value) -> String {
    let pct = |k: &str| 100.0 * e[k].as_f64().unwrap_or(0.0);
    let mut text = format!(
        "{:.1}% of its steps on low support",
        pct("low_support_fraction")
    );
    let (beyond, lost) = (pct("extrapolated_fraction"), pct("unanswered_fraction"));
    if beyond > 0.0 || lost > 0.0 {
        text += &format!(
            " ({beyond:.1}% with no datum near the action, answered from the state's neighbours; {lost:.1}% with no datum near the state, scored at the data's worst reward)"
        );
    }
    text
}

/// What the thinning kept, in words: " (kept K in C cells, at most P per cell, ..)", or empty
/// where everything was kept without a budget.
fn kept_text(report: &Value) -> String {
    let thinning = &report["thinning"];
    let mib = |key: &str| thinning[key].as_f64().unwrap_or(f64::NAN) / f64::from(1 << 20);
    let budget = if thinning["rule"] == "budget" {
        format!(
            "; the FQI on all of them would need about {:.0} MiB of the {:.0} MiB budget",
            mib("fqi_memory_all"),
            mib("fqi_memory_budget")
        )
    } else {
        String::new()
    };
    let ends = match report["terminal_rows"].as_u64() {
        Some(n) if n > 0 => format!(
            ", {} of the file's {n} terminal rows",
            report["terminal_rows_kept"]
        ),
        _ => String::new(),
    };
    match thinning["cells"].as_u64() {
        Some(cells) => format!(
            " (kept {} in {cells} cells, at most {} per cell{ends}{budget})",
            report["transitions_kept"], thinning["per_cell"]
        ),
        None if !budget.is_empty() => format!(" (all kept{budget})"),
        None => String::new(),
    }
}

/// What `--choose offline` decided (`choice`: the report's `offline_choice`), in one line;
/// `said` is the reason the estimate was withheld, where the summary gave one.
fn print_choice(choice: &Value, said: &Value) {
    if choice.is_null() {
        return;
    }
    let num = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    let (kappa, beta) = (num(&choice["kappa"]), num(&choice["beta"]));
    let rated = |c: &Value| {
        format!(
            "rated {:.2} against the FQI run's {:.2} in the estimate's model, {:.0}% of its steps unanswered",
            num(&c["confirmation"][1]),
            num(&c["confirmation"][0]),
            100.0 * num(&c["unanswered"])
        )
    };
    if choice["withheld"].is_string() && choice["withheld"] == *said {
        say!("  export: the FQI run's policy, no choice on the data's model either");
    } else if let Some(why) = choice["withheld"].as_str() {
        say!("  export: the FQI run's policy, no choice on the data's model: {why}");
    } else if choice["confirmation"].is_null() {
        say!("  export: the FQI run's policy, rated best of the candidates on the data's model");
    } else if choice["exported"] == true {
        say!(
            "  export: eq. 15 with greediness x{kappa} and kernels x{beta} ({})",
            rated(choice)
        );
    } else {
        say!(
            "  export: the FQI run's policy; the best-scored candidate (greediness x{kappa}, kernels x{beta}) was refused: {} (exported only when rated higher with at most {:.0}% unanswered)",
            rated(choice),
            100.0 * super::estimate::MAX_UNANSWERED
        );
    }
}

/// The `--check` answer: the file `path` is valid, with `n` transitions.
pub(super) fn print_valid(name: &str, n: usize, json: bool) {
    let summary = serde_json::json!({"data": name, "transitions": n, "valid": true});
    if json {
        say!("{summary}");
    } else {
        say!("{name}: {n} valid transitions");
    }
}
