//! From records to rows: grouping by method and configuration, the bootstrap per row, row
//! order and the per-column normalisation.

use super::*;

/// Sort key of a row within its method: uniform, then prioritised in table order by factor,
/// then the rest by name.
pub(super) fn row_rank(task: TaskKind, row: &Row) -> (u8, usize, f64) {
    match (row.is_uniform(), row.prioritized, row.factor) {
        (true, _, _) => (0, 0, 0.0),
        (false, Some(o), Some(f)) => {
            let order = table_objectives(task)
                .iter()
                .chain(task.objectives())
                .position(|&t| t == o)
                .unwrap_or(usize::MAX);
            (1, order, f)
        }
        _ => (2, 0, 0.0),
    }
}

/// Aggregates records into a table.
///
/// # Errors
/// No records, records of two tasks or two episode lists, an invalid record, a duplicate key, a row mixing two
/// policies of a method or two weight vectors, or bad options.
pub fn aggregate(
    records: &[EpisodeRecord],
    methods: &MethodMap,
    opts: &TableOptions,
) -> Result<Table, TableError> {
    check_options(opts)?;
    let (task, split) = check_records(records)?;
    let mut groups: Groups = BTreeMap::new();
    for r in records {
        let key = (methods.method(&r.policy).to_string(), r.config.clone());
        groups.entry(key).or_default().push(r);
    }
    groups
        .values_mut()
        .for_each(|recs| recs.sort_by(|a, b| a.episode_id.cmp(&b.episode_id)));
    let columns = Column::for_task(task);
    let mut rows = groups
        .iter()
        .map(|((method, config), recs)| row(method, config, recs, &columns, opts))
        .collect::<Result<Vec<Row>, TableError>>()?;
    rows.sort_by(|a, b| {
        let (ra, rb) = (row_rank(task, a), row_rank(task, b));
        a.method
            .cmp(&b.method)
            .then(ra.0.cmp(&rb.0))
            .then(ra.1.cmp(&rb.1))
            .then(ra.2.total_cmp(&rb.2))
            .then(a.config.cmp(&b.config))
    });
    let normalisation = normalise(&mut rows, &columns);
    let prompt_counts = prompt::fill(&mut rows, &groups, opts);
    Ok(Table {
        schema_version: 1,
        task,
        split,
        bootstrap: *opts,
        columns,
        rows,
        normalisation,
        prompt_counts,
    })
}

/// Refuses bootstrap settings without resamples or with a confidence outside (0, 1).
fn check_options(opts: &TableOptions) -> Result<(), TableError> {
    if opts.resamples == 0 {
        return Err(TableError::Options("resamples must be at least 1".into()));
    }
    if !(opts.confidence > 0.0 && opts.confidence < 1.0) {
        return Err(TableError::Options(format!(
            "confidence {} is not in (0, 1)",
            opts.confidence
        )));
    }
    Ok(())
}

/// The records' task and split, once every record is valid, of that task and split, and
/// unique.
fn check_records(records: &[EpisodeRecord]) -> Result<(TaskKind, String), TableError> {
    let first = records.first().ok_or(TableError::Empty)?;
    let (task, split) = (first.task, first.split.clone());
    for r in records {
        if r.task != task {
            return Err(TableError::MixedTasks {
                first: task.name(),
                other: r.task.name(),
            });
        }
        if r.split != split {
            return Err(TableError::MixedSplits {
                first: split,
                other: r.split.clone(),
            });
        }
        r.validate().map_err(|error| TableError::Invalid {
            key: r.key(),
            error,
        })?;
    }
    if let Some((_, second)) = first_duplicate(records) {
        return Err(TableError::Duplicate {
            key: records[second].key(),
        });
    }
    Ok((task, split))
}

/// The per-episode values of a row's estimates, one vector per value: the columns, the
/// failure breakdown's (if every record has the flags), then safety, episode length and
/// collisions for the per-step ratios; with the statistics to estimate from them: the mean of
/// each but the last three, then the two ratios. Returns whether the breakdown is there.
fn row_values(
    recs: &[&EpisodeRecord],
    columns: &[Column],
) -> (Vec<Vec<f64>>, Vec<Statistic>, bool) {
    let mut values: Vec<Vec<f64>> = columns
        .iter()
        .map(|&c| recs.iter().filter_map(|r| c.value(r)).collect())
        .collect();
    // the breakdown's values and the ratios ride on the same resamples (the resampled
    // episodes do not depend on the number of values, so the other cells are unchanged)
    let failure_values = Failures::values(recs);
    let with_failures = failure_values.is_some();
    values.extend(failure_values.into_iter().flatten());
    let means = values.len();
    let safety = Column::SubReward(Objective::Safety);
    values.push(recs.iter().filter_map(|r| safety.value(r)).collect());
    values.push(recs.iter().map(|r| f64::from(r.episode_length)).collect());
    values.push(recs.iter().map(|r| f64::from(r.collisions)).collect());
    let mut statistics: Vec<Statistic> = (0..means).map(Statistic::Mean).collect();
    statistics.extend([
        Statistic::Ratio(means, means + 1),
        Statistic::Ratio(means + 2, means + 1),
    ]);
    (values, statistics, with_failures)
}

/// One row from its records (episodes in id order); the normalised view, best marks and
/// prompt are filled in later.
fn row(
    method: &str,
    config: &str,
    recs: &[&EpisodeRecord],
    columns: &[Column],
    opts: &TableOptions,
) -> Result<Row, TableError> {
    let first = recs[0];
    if let Some(other) = recs.iter().find(|r| r.policy != first.policy) {
        return Err(TableError::MixedPolicies {
            method: method.into(),
            config: config.into(),
            a: first.policy.clone(),
            b: other.policy.clone(),
        });
    }
    let same_weights = |r: &&EpisodeRecord| {
        r.weights
            .iter()
            .zip(&first.weights)
            .all(|(a, b)| (a - b).abs() <= 1e-12)
    };
    if !recs.iter().all(same_weights) {
        return Err(TableError::MixedWeights {
            method: method.into(),
            config: config.into(),
        });
    }
    let (values, statistics, with_failures) = row_values(recs, columns);
    let mut rng = crate::seeding::rng(opts.seed, &format!("eval/bootstrap/{method}/{config}"), 0);
    let mut estimates = bootstrap_statistics(
        &values,
        &statistics,
        opts.resamples,
        opts.confidence,
        &mut rng,
    );
    let collisions_per_step = estimates.pop().expect("the ratios' estimates");
    let safety_per_step = estimates.pop().expect("the ratios' estimates");
    let failures =
        with_failures.then(|| Failures::from_estimates(&estimates.split_off(columns.len())));
    let priority = first
        .weights()
        .map_err(|error| TableError::Invalid {
            key: first.key(),
            error,
        })
        .map(|w| priority_of(&w))?;
    Ok(Row {
        method: method.into(),
        policy: first.policy.clone(),
        config: config.into(),
        prioritized: priority.map(|p| p.0),
        factor: priority.map(|p| p.1),
        weights: first.weights.clone(),
        episodes: recs.len(),
        cells: columns
            .iter()
            .zip(estimates)
            .map(|(&column, raw)| Cell {
                column,
                raw,
                normalised: None,
                best: None,
            })
            .collect(),
        failures,
        safety_per_step,
        collisions_per_step,
        prompt: None,
    })
}

/// Fills the normalised view and the best marks of the sub-reward columns; returns the ranges.
pub(super) fn normalise(rows: &mut [Row], columns: &[Column]) -> Vec<Range> {
    let mut ranges = Vec::new();
    for (c, &column) in columns.iter().enumerate() {
        if !column.is_sub_reward() {
            continue;
        }
        let means = rows.iter().map(|r| r.cells[c].raw.mean);
        let min = means.clone().fold(f64::INFINITY, f64::min);
        let max = means.fold(f64::NEG_INFINITY, f64::max);
        let span = max - min;
        for row in rows.iter_mut() {
            let cell = &mut row.cells[c];
            cell.normalised = Some(
                cell.raw
                    .map(|v| if span > 0.0 { (v - min) / span } else { 1.0 }),
            );
            cell.best = Some(cell.raw.mean == max);
        }
        ranges.push(Range { column, min, max });
    }
    ranges
}

/// The task's name as the paper writes it.
pub(in crate::eval) fn task_title(task: TaskKind) -> &'static str {
    match task {
        TaskKind::ObjectNav => "ObjectNav",
        TaskKind::FleeNav => "FleeNav",
    }
}

/// The Markdown line naming a table's episode list.
pub(in crate::eval) fn split_line(split: &str) -> String {
    if split.is_empty() {
        "Episodes: not recorded (records written before split versions).\n\n".into()
    } else {
        format!("Episodes: `{split}`.\n\n")
    }
}
