use super::*;
use crate::eval::record::fixtures::{fleenav, objectnav, outcome_of};
use crate::task::nav::Outcome;
use Objective::*;

/// Success values 1, 0, 1, 1 (mean 0.75); TE −0.1, −0.2, −0.3, −0.4 (mean −0.25); PE 1.0
/// throughout; HE 0, 1, 2, 3 (mean 1.5); S and OE −1 and 2 · TE.
fn four(policy: &str, config: &str) -> Vec<EpisodeRecord> {
    [1.0, 0.0, 1.0, 1.0]
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            let te = -0.1 * (i + 1) as f64;
            objectnav(
                policy,
                config,
                &format!("ep{i}"),
                s,
                [te, 1.0, i as f64, -1.0, 2.0 * te],
            )
        })
        .collect()
}

fn cell(t: &Table, row: usize, col: Column) -> Cell {
    *t.rows[row].cell(col).unwrap()
}

#[test]
fn means_are_exact_and_intervals_contain_them() {
    let t = aggregate(
        &four("pb", "uniform"),
        &MethodMap::new(),
        &TableOptions::default(),
    )
    .unwrap();
    assert_eq!(t.rows.len(), 1);
    assert_eq!(t.rows[0].episodes, 4);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(cell(&t, 0, Column::Success).raw.mean, 0.75));
    assert!(close(cell(&t, 0, Column::Spl).raw.mean, 0.375));
    assert!(close(
        cell(&t, 0, Column::SubReward(TimeEfficiency)).raw.mean,
        -0.25
    ));
    assert!(close(
        cell(&t, 0, Column::SubReward(HouseExploration)).raw.mean,
        1.5
    ));
    assert!(close(cell(&t, 0, Column::EpisodeLength).raw.mean, 2.0));
    for c in &t.rows[0].cells {
        assert!(
            c.raw.ci_low <= c.raw.mean && c.raw.mean <= c.raw.ci_high,
            "{c:?}"
        );
    }
    // success: resampled means are multiples of 1/4 in [0, 1]
    let s = cell(&t, 0, Column::Success).raw;
    assert!(s.ci_low >= 0.0 && s.ci_high <= 1.0 && s.ci_low < s.ci_high);
    // constant columns have zero-width intervals
    for col in [
        Column::SubReward(PathEfficiency),
        Column::SubReward(Safety),
        Column::EpisodeLength,
    ] {
        let e = cell(&t, 0, col).raw;
        assert_eq!((e.ci_low, e.ci_high), (e.mean, e.mean), "{col:?}");
    }
}

#[test]
fn intervals_shrink_with_more_data() {
    let base = four("pb", "uniform");
    let many: Vec<EpisodeRecord> = (0..25)
        .flat_map(|k| {
            base.iter().map(move |r| EpisodeRecord {
                episode_id: format!("{}-{k}", r.episode_id),
                ..r.clone()
            })
        })
        .collect();
    let opts = TableOptions::default();
    let small = aggregate(&base, &MethodMap::new(), &opts).unwrap();
    let large = aggregate(&many, &MethodMap::new(), &opts).unwrap();
    for col in [Column::Success, Column::SubReward(HouseExploration)] {
        let (a, b) = (cell(&small, 0, col).raw, cell(&large, 0, col).raw);
        assert!((a.mean - b.mean).abs() < 1e-12);
        let (wa, wb) = (a.ci_high - a.ci_low, b.ci_high - b.ci_low);
        // 25× the data: the width shrinks by about 5×
        assert!(wb < wa / 3.0, "{col:?}: {wa} → {wb}");
        assert!(b.ci_low <= b.mean && b.mean <= b.ci_high);
    }
}

/// Three rows with known HE means 1.5, 3.5 and 0.5 (min 0.5, max 3.5).
fn three_rows() -> Vec<EpisodeRecord> {
    let mut recs = four("pb", "uniform");
    let shift = |mut r: EpisodeRecord, config: &str, policy: &str, he: f64, o: Objective| {
        r.config = config.into();
        r.policy = policy.into();
        *r.sub_rewards.get_mut("house_exploration").unwrap() += he;
        r.prioritized(o, 10.0)
    };
    recs.extend(
        four("pb", "x")
            .into_iter()
            .map(|r| shift(r, "HE x10", "pb", 2.0, HouseExploration)),
    );
    recs.extend(
        four("b", "x")
            .into_iter()
            .map(|r| shift(r, "TE x10", "embclip-te", -1.0, TimeEfficiency)),
    );
    recs
}

fn methods() -> MethodMap {
    [
        ("pb", "Promptable Behaviors"),
        ("embclip-te", "Prioritized EmbCLIP"),
        ("embclip-he", "Prioritized EmbCLIP"),
    ]
    .into_iter()
    .collect()
}

#[test]
fn normalised_view_and_best_marks() {
    let t = aggregate(&three_rows(), &methods(), &TableOptions::default()).unwrap();
    let order: Vec<(&str, &str)> = t
        .rows
        .iter()
        .map(|r| (r.method.as_str(), r.config.as_str()))
        .collect();
    assert_eq!(
        order,
        [
            ("Prioritized EmbCLIP", "TE x10"),
            ("Promptable Behaviors", "uniform"),
            ("Promptable Behaviors", "HE x10")
        ]
    );
    let he = Column::SubReward(HouseExploration);
    let r = t.normalisation.iter().find(|r| r.column == he).unwrap();
    assert_eq!((r.min, r.max), (0.5, 3.5));
    let norm: Vec<f64> = (0..3)
        .map(|i| cell(&t, i, he).normalised.unwrap().mean)
        .collect();
    assert_eq!(norm, [0.0, 1.0 / 3.0, 1.0]);
    let best: Vec<bool> = (0..3).map(|i| cell(&t, i, he).best.unwrap()).collect();
    assert_eq!(best, [false, false, true]);
    // the normalised interval is the same affine map of the raw one
    let c = cell(&t, 1, he);
    assert!((c.normalised.unwrap().ci_low - (c.raw.ci_low - 0.5) / 3.0).abs() < 1e-12);
    // PE is 1.0 in every row: all rows tie for best and normalise to 1
    let pe = Column::SubReward(PathEfficiency);
    for i in 0..3 {
        assert_eq!(cell(&t, i, pe).best, Some(true));
        assert_eq!(cell(&t, i, pe).normalised.unwrap().mean, 1.0);
    }
    // metrics are neither normalised nor marked
    assert_eq!(cell(&t, 0, Column::Success).best, None);
    assert_eq!(t.rows[0].prioritized, Some(TimeEfficiency));
    assert_eq!(t.rows[0].factor, Some(10.0));
    // Markdown: bold best, stated ranges, paper column order TE, PE, HE, OE, S
    let md = t.to_markdown();
    assert!(
        md.contains("**3.500 [") && md.contains("| **1.000** |"),
        "{md}"
    );
    assert!(md.contains("- HE: min 0.500, max 3.500"), "{md}");
    assert!(md.contains("| TE | PE | HE | OE | S |"), "{md}");
    let csv = t.to_csv();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("house_exploration_norm,") && header.contains("house_exploration_best")
    );
    assert!(csv.lines().nth(3).unwrap().contains(",true"));
}

#[test]
fn fleenav_tables_use_its_metrics() {
    let recs: Vec<EpisodeRecord> = (0..3)
        .map(|i| {
            fleenav(
                "pb",
                "uniform",
                &format!("e{i}"),
                0.8,
                [3.0, -0.5, 1.0, -0.2],
            )
        })
        .collect();
    let t = aggregate(&recs, &MethodMap::new(), &TableOptions::default()).unwrap();
    let keys: Vec<&str> = t.columns.iter().map(|c| c.key()).collect();
    assert_eq!(
        keys,
        [
            "success",
            "plopl",
            "distance_to_furthest",
            "episode_length",
            "time_efficiency",
            "house_exploration",
            "safety",
            "flee"
        ]
    );
    assert!((cell(&t, 0, Column::Plopl).raw.mean - 0.9).abs() < 1e-12);
    assert_eq!(t.summary().second, Column::Plopl);
    // no failure breakdown: FleeNav records have no flags
    assert_eq!(t.rows[0].failures, None);
    let md = t.to_markdown();
    assert!(
        !md.contains("Oracle") && !md.contains("Failure breakdown"),
        "{md}"
    );
    assert!(!t.to_csv().contains("oracle") && !t.to_csv().contains("share_"));
    let s = t.summary();
    assert_eq!(s.rows[0].oracle_stop_success, None);
    assert!(!s.to_markdown().contains("Oracle"));
    // (the per-step and prompt fields were added before the split later)
    assert_eq!(
        s.to_csv().lines().next().unwrap(),
        "method,configs,success_mean,success_std,plopl_mean,plopl_std,safety_per_step_mean,\
         safety_per_step_std,collisions_per_step_mean,collisions_per_step_std,\
         prompt_x3_best_or_tied,prompt_x3_configs,prompt_x10_best_or_tied,prompt_x10_configs,\
         split"
    );
}

#[test]
fn tables_name_their_split_and_refuse_two() {
    let o = TableOptions::default();
    let recs = four("pb", "uniform");
    let t = aggregate(&recs, &MethodMap::new(), &o).unwrap();
    assert_eq!(t.split, "val@1");
    assert!(t
        .to_markdown()
        .contains("\n\nEpisodes: `val@1`.\n\n## Raw values"));
    let csv = t.to_csv();
    assert!(csv.lines().next().unwrap().ends_with(",split"), "{csv}");
    assert!(csv.lines().skip(1).all(|l| l.ends_with(",val@1")), "{csv}");
    assert!(t.to_json().contains("\"split\": \"val@1\""));
    let s = t.summary();
    assert_eq!(s.split, "val@1");
    assert!(s.to_markdown().contains("Episodes: `val@1`."));
    assert!(s.to_csv().lines().nth(1).unwrap().ends_with(",val@1"));
    // one record of the next version of the split: refused, naming both
    let mut mixed = recs.clone();
    mixed[2].split = "val@2".into();
    let e = aggregate(&mixed, &MethodMap::new(), &o).unwrap_err();
    assert!(matches!(e, TableError::MixedSplits { .. }), "{e}");
    assert!(e.to_string().contains("'val@1'") && e.to_string().contains("'val@2'"));
    // nor with records from before split versions
    mixed[2].split.clear();
    let e = aggregate(&mixed, &MethodMap::new(), &o).unwrap_err();
    assert!(
        e.to_string().contains("written before split versions"),
        "{e}"
    );
}

#[test]
fn bad_inputs_are_errors() {
    let o = TableOptions::default();
    assert!(matches!(
        aggregate(&[], &MethodMap::new(), &o),
        Err(TableError::Empty)
    ));
    let mut recs = four("pb", "uniform");
    recs.push(recs[0].clone());
    assert!(matches!(
        aggregate(&recs, &MethodMap::new(), &o),
        Err(TableError::Duplicate { .. })
    ));
    // two baseline policies under one method for the same configuration
    let mut recs = four("embclip-te", "uniform");
    recs.extend(four("embclip-he", "uniform").into_iter().map(|mut r| {
        r.episode_id += "b";
        r
    }));
    let e = aggregate(&recs, &methods(), &o).unwrap_err();
    assert!(matches!(e, TableError::MixedPolicies { .. }), "{e}");
    let mut recs = four("pb", "uniform");
    recs[1] = recs[1].clone().prioritized(Safety, 4.0);
    assert!(matches!(
        aggregate(&recs, &MethodMap::new(), &o),
        Err(TableError::MixedWeights { .. })
    ));
    let mut recs = four("pb", "uniform");
    recs.push(fleenav("pb", "uniform", "f", 0.5, [0.0; 4]));
    assert!(matches!(
        aggregate(&recs, &MethodMap::new(), &o),
        Err(TableError::MixedTasks { .. })
    ));
    let mut recs = four("pb", "uniform");
    recs[2].spl = None;
    let e = aggregate(&recs, &MethodMap::new(), &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("ep2") && e.contains("`spl`"), "{e}");
    let bad = TableOptions {
        confidence: 1.0,
        ..o
    };
    assert!(matches!(
        aggregate(&four("pb", "u"), &MethodMap::new(), &bad),
        Err(TableError::Options(_))
    ));
}

#[test]
fn summary_is_mean_and_population_std_over_configurations() {
    // success means per configuration: 0.75 (uniform) and 0.25 (HE x10); oracle-stop
    // success the same (uniform's failures time out never seeing a goal, HE x10's stop
    // wrong without reaching one), stopped wrong 0 and 0.75
    let mut recs = four("pb", "uniform");
    recs.extend(four("pb", "x").into_iter().map(|r| {
        let s = 1.0 - r.success;
        let wrong = Outcome {
            goal_seen: true,
            goal_reached: false,
            stopped_wrong: true,
            timed_out: false,
        };
        EpisodeRecord {
            config: "HE x10".into(),
            success: s,
            spl: Some(0.5 * s),
            spl_geodesic: Some(0.4 * s),
            ..r
        }
        .prioritized(HouseExploration, 10.0)
        .with_outcome(Some(if s == 1.0 { outcome_of(s) } else { wrong }))
    }));
    let s = aggregate(&recs, &MethodMap::new(), &TableOptions::default())
        .unwrap()
        .summary();
    assert_eq!(s.rows.len(), 1);
    let r = &s.rows[0];
    assert_eq!(r.configs, 2);
    assert!((r.success.mean - 0.5).abs() < 1e-12 && (r.success.std - 0.25).abs() < 1e-12);
    assert!((r.second.mean - 0.25).abs() < 1e-12 && (r.second.std - 0.125).abs() < 1e-12);
    let (o, w) = (r.oracle_stop_success.unwrap(), r.stopped_wrong.unwrap());
    assert!((o.mean - 0.5).abs() < 1e-12 && (o.std - 0.25).abs() < 1e-12);
    assert!((w.mean - 0.375).abs() < 1e-12 && (w.std - 0.375).abs() < 1e-12);
    let md = s.to_markdown();
    assert!(
        md.contains(
            "| Method | Configurations | Success | SPL | Oracle-stop Success | Stopped wrong |"
        ),
        "{md}"
    );
    assert!(
        md.contains("| pb | 2 | 0.500 ± 0.250 | 0.250 ± 0.125 | 0.500 ± 0.250 | 0.375 ± 0.375 |"),
        "{md}"
    );
    // (the per-step, give-up and prompt fields were added before the split later: both
    // configurations have safety −1 and no collision in each 2-step episode, so −0.5 and 0
    // per step with no spread; nobody gives up (HE x10's wrong Ends had seen a goal); HE x10
    // ties uniform on HE (1.5 each), so it is best: 1 of its 1 ×10 configuration, no ×4)
    let csv = s.to_csv();
    assert_eq!(
        csv.lines().next().unwrap(),
        "method,configs,success_mean,success_std,spl_mean,spl_std,oracle_stop_success_mean,\
         oracle_stop_success_std,stopped_wrong_mean,stopped_wrong_std,safety_per_step_mean,\
         safety_per_step_std,collisions_per_step_mean,collisions_per_step_std,give_up_mean,\
         give_up_std,prompt_x4_best_or_tied,prompt_x4_configs,prompt_x10_best_or_tied,\
         prompt_x10_configs,split"
    );
    assert_eq!(
        csv.lines().nth(1).unwrap(),
        "pb,2,0.5,0.25,0.25,0.125,0.5,0.25,0.375,0.375,-0.5,0,0,0,0,0,,,1,1,val@1"
    );
    // a configuration of records from before the failure flags: no failure summary
    let old: Vec<EpisodeRecord> = recs
        .into_iter()
        .map(|r| {
            if r.config == "uniform" {
                r.with_outcome(None)
            } else {
                r
            }
        })
        .collect();
    let s = aggregate(&old, &MethodMap::new(), &TableOptions::default())
        .unwrap()
        .summary();
    assert_eq!(
        (s.rows[0].oracle_stop_success, s.rows[0].stopped_wrong),
        (None, None)
    );
    assert!(
        s.to_markdown()
            .contains("| pb | 2 | 0.500 ± 0.250 | 0.250 ± 0.125 | – | – |"),
        "{}",
        s.to_markdown()
    );
    assert_eq!(
        s.to_csv().lines().nth(1).unwrap(),
        "pb,2,0.5,0.25,0.25,0.125,,,,,-0.5,0,0,0,,,,,1,1,val@1"
    );
}

/// Four episodes with known flags: a success; a timeout after reaching the goal; an End
/// away from the goal after reaching it; a timeout that never saw a goal.
fn four_outcomes() -> Vec<EpisodeRecord> {
    let o = |goal_seen, goal_reached, stopped_wrong, timed_out| Outcome {
        goal_seen,
        goal_reached,
        stopped_wrong,
        timed_out,
    };
    let flags = [
        (1.0, o(true, true, false, false)),
        (0.0, o(true, true, false, true)),
        (0.0, o(true, true, true, false)),
        (0.0, o(false, false, false, true)),
    ];
    flags
        .into_iter()
        .enumerate()
        .map(|(i, (s, f))| {
            objectnav(
                "pb",
                "uniform",
                &format!("ep{i}"),
                s,
                [-0.1 * i as f64, 1.0, i as f64, -1.0, 0.0],
            )
            .with_outcome(Some(f))
        })
        .collect()
}

#[test]
fn failure_breakdown_and_oracle_stop_success_are_exact() {
    let opts = TableOptions::default();
    let t = aggregate(&four_outcomes(), &MethodMap::new(), &opts).unwrap();
    let f = t.rows[0].failures.as_ref().unwrap();
    // goal_reached in three episodes of four
    assert_eq!(f.oracle_stop_success.mean, 0.75);
    let shares: Vec<(FailureMode, f64)> = f.shares.iter().map(|s| (s.mode, s.share.mean)).collect();
    assert_eq!(
        shares,
        [
            (FailureMode::Success, 0.25),
            (FailureMode::NeverSaw, 0.25),
            (FailureMode::SawNotReached, 0.0),
            (FailureMode::ReachedNotStopped, 0.25),
            (FailureMode::StoppedWrong, 0.25),
        ]
    );
    assert_eq!(shares.iter().map(|s| s.1).sum::<f64>(), 1.0);
    // the success share is the Success column, interval included (the same resamples)
    assert_eq!(
        f.share(FailureMode::Success),
        Some(cell(&t, 0, Column::Success).raw)
    );
    // an empty category has a zero-width interval; the others lie in [0, 1] around the mean
    assert_eq!(
        f.share(FailureMode::SawNotReached)
            .map(|e| (e.ci_low, e.ci_high)),
        Some((0.0, 0.0))
    );
    for e in f
        .shares
        .iter()
        .map(|s| s.share)
        .chain([f.oracle_stop_success])
    {
        assert!(
            0.0 <= e.ci_low && e.ci_low <= e.mean && e.mean <= e.ci_high && e.ci_high <= 1.0,
            "{e:?}"
        );
    }
    // the breakdown leaves the other cells as they were without it
    let old: Vec<EpisodeRecord> = four_outcomes()
        .into_iter()
        .map(|r| r.with_outcome(None))
        .collect();
    let without = aggregate(&old, &MethodMap::new(), &opts).unwrap();
    assert_eq!(without.rows[0].failures, None);
    assert_eq!(without.rows[0].cells, t.rows[0].cells);
    // Markdown: the oracle column after Success, and a breakdown section
    let md = t.to_markdown();
    assert!(
        md.contains("| Episodes | Success | Oracle-stop Success | SPL |"),
        "{md}"
    );
    let oracle = interval_text(Some(f.oracle_stop_success), 3);
    assert!(
        md.contains(&format!(
            "| 4 | 0.250 [{}",
            fixed(cell(&t, 0, Column::Success).raw.ci_low, 3)
        )),
        "{md}"
    );
    assert!(md.contains(&format!("] | {oracle} | 0.125 [")), "{md}");
    assert!(md.contains("| 4 | 0.250 | 0.750 | 0.125 |"), "{md}");
    let section = md
        .split("## Failure breakdown")
        .nth(1)
        .expect("a breakdown section");
    assert!(
        section.contains("| Method | Configuration | Prioritized | Episodes | Success | Never saw a goal | Saw, never reached | Reached, did not stop | Stopped wrong |"),
        "{section}"
    );
    assert!(
        section.contains("| 0.000 [0.000, 0.000] | 0.250 ["),
        "{section}"
    );
    // CSV: the oracle and share fields at the end of the line
    let csv = t.to_csv();
    let (head, line) = (csv.lines().next().unwrap(), csv.lines().nth(1).unwrap());
    let fields: BTreeMap<&str, &str> = head.split(',').zip(line.split(',')).collect();
    assert_eq!(fields["oracle_stop_success_mean"], "0.75");
    assert_eq!(fields["share_never_saw_mean"], "0.25");
    assert_eq!(fields["share_saw_not_reached_ci_high"], "0");
    assert_eq!(fields["share_success_ci_low"], fields["success_ci_low"]);
    // the failure fields, then (added later) the per-step ratios, the give-up share and
    // the prompt, then the split
    assert!(
        head.contains(
            ",share_stopped_wrong_mean,share_stopped_wrong_ci_low,share_stopped_wrong_ci_high,\
             safety_per_step_mean,"
        ),
        "{head}"
    );
    assert!(
        head.ends_with(
            ",give_up_ci_high,prompt_rank,prompt_configs,prompt_best_other,prompt_pairs,\
         prompt_difference_mean,prompt_difference_ci_low,prompt_difference_ci_high,\
         prompt_best_or_tied,prompt_wins,prompt_ties,prompt_losses,split"
        ),
        "{head}"
    );
    // JSON: the breakdown per row, categories by their names
    let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
    let fj = &json["rows"][0]["failures"];
    assert_eq!(fj["oracle_stop_success"]["mean"], 0.75);
    assert_eq!(fj["shares"][4]["mode"], "stopped_wrong");
    assert_eq!(fj["shares"][3]["mean"], 0.25);
}

#[test]
fn rows_of_records_without_failure_flags_show_dashes() {
    // HE x10: records from before the flags; TE x10: one such record among new ones
    let mut recs = four_outcomes();
    recs.extend(four_outcomes().into_iter().map(|r| {
        EpisodeRecord {
            config: "HE x10".into(),
            ..r
        }
        .prioritized(HouseExploration, 10.0)
        .with_outcome(None)
    }));
    recs.extend(four_outcomes().into_iter().enumerate().map(|(i, r)| {
        let r = EpisodeRecord {
            config: "TE x10".into(),
            ..r
        }
        .prioritized(TimeEfficiency, 10.0);
        if i == 2 {
            r.with_outcome(None)
        } else {
            r
        }
    }));
    let t = aggregate(&recs, &MethodMap::new(), &TableOptions::default()).unwrap();
    let configs: Vec<(&str, bool)> = t
        .rows
        .iter()
        .map(|r| (r.config.as_str(), r.failures.is_some()))
        .collect();
    assert_eq!(
        configs,
        [("uniform", true), ("TE x10", false), ("HE x10", false)]
    );
    let md = t.to_markdown();
    assert!(
        md.contains("| pb | HE x10 | HE ×10 | 4 | 0.250 | – | 0.125 |"),
        "{md}"
    );
    let section = md.split("## Failure breakdown").nth(1).unwrap();
    assert!(
        section.contains("| pb | TE x10 | TE ×10 | 4 | – | – | – | – | – |"),
        "{section}"
    );
    let csv = t.to_csv();
    // the TE x10 row: every failure field empty (oracle, five shares, give-up)
    let fields: BTreeMap<&str, &str> = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .zip(csv.lines().nth(2).unwrap().split(','))
        .collect();
    let failure_fields: Vec<&str> = fields
        .iter()
        .filter(|(k, _)| {
            k.starts_with("oracle_") || k.starts_with("share_") || k.starts_with("give_up_")
        })
        .map(|(_, v)| *v)
        .collect();
    assert_eq!(failure_fields, [""; 21], "{csv}");
    assert_eq!(fields["split"], "val@1");
    let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
    assert!(json["rows"][2]["failures"].is_null());
    assert!(json["rows"][0]["failures"].is_object());
}

#[test]
fn failure_categories_are_named_as_in_json() {
    for m in FailureMode::ALL {
        assert_eq!(serde_json::to_value(m).unwrap(), mode_key(m));
    }
    assert_eq!(
        mode_header(FailureMode::ReachedNotStopped),
        "Reached, did not stop"
    );
}

#[test]
fn output_is_deterministic_and_independent_of_record_order() {
    let dir = tempfile::tempdir().unwrap();
    let recs = three_rows();
    let mut shuffled = recs.clone();
    shuffled.reverse();
    shuffled.swap(1, 5);
    let o = TableOptions::default();
    let a = aggregate(&recs, &methods(), &o).unwrap();
    let b = aggregate(&shuffled, &methods(), &o).unwrap();
    let pa = a.write(dir.path(), "a").unwrap();
    let pb = b.write(dir.path(), "b").unwrap();
    assert_eq!(pa.len(), 3);
    for (x, y) in pa.iter().zip(&pb) {
        assert_eq!(
            std::fs::read(x).unwrap(),
            std::fs::read(y).unwrap(),
            "{}",
            x.display()
        );
    }
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&pa[2]).unwrap()).unwrap();
    assert_eq!(json["rows"][0]["cells"][0]["column"], "success");
    assert_eq!(json["normalisation"][2]["column"], "house_exploration");
    // another seed moves the intervals (of data with many distinct values), not the means
    let spread: Vec<EpisodeRecord> = (0..30)
        .map(|i| {
            objectnav(
                "pb",
                "uniform",
                &format!("e{i}"),
                1.0,
                [0.0, 0.0, (i * 7 % 11) as f64, 0.0, 0.0],
            )
        })
        .collect();
    let he = Column::SubReward(HouseExploration);
    let x = aggregate(&spread, &methods(), &o).unwrap();
    let y = aggregate(&spread, &methods(), &TableOptions { seed: 1, ..o }).unwrap();
    let (ex, ey) = (cell(&x, 0, he).raw, cell(&y, 0, he).raw);
    assert_eq!(ex.mean, ey.mean);
    assert_ne!((ex.ci_low, ex.ci_high), (ey.ci_low, ey.ci_high));
}

/// Writes the three-row table and its summary to `target/eval-table-sample.*` for looking at.
#[test]
#[ignore = "writes target/eval-table-sample.* for a person to look at"]
fn sample_table() {
    let t = aggregate(&three_rows(), &methods(), &TableOptions::default()).unwrap();
    t.write(Path::new("target"), "eval-table-sample").unwrap();
    t.summary()
        .write(Path::new("target"), "eval-summary-sample")
        .unwrap();
}

/// Three episodes with safety sums −1, −2, −6, lengths 2, 4, 10 and collisions 1, 0, 5.
fn per_step_records() -> Vec<EpisodeRecord> {
    [(-1.0, 2, 1), (-2.0, 4, 0), (-6.0, 10, 5)]
        .into_iter()
        .enumerate()
        .map(|(i, (safety, length, collisions))| EpisodeRecord {
            episode_length: length,
            collisions,
            trajectory: vec![],
            actions: vec![],
            ..objectnav(
                "pb",
                "uniform",
                &format!("ep{i}"),
                1.0,
                [0.0, 0.0, 0.0, safety, 0.0],
            )
        })
        .collect()
}

#[test]
fn per_step_ratios_are_ratios_of_sums_with_intervals_from_the_rows_resamples() {
    let opts = TableOptions::default();
    let t = aggregate(&per_step_records(), &MethodMap::new(), &opts).unwrap();
    let r = &t.rows[0];
    // −9 over 16 steps and 6 over 16 (the means of the per-episode ratios would be −0.533
    // and 0.333)
    assert_eq!(r.safety_per_step.mean, -0.5625);
    assert_eq!(r.collisions_per_step.mean, 0.375);
    // a resample's ratio lies between the smallest and largest per-episode ratio
    let (s, c) = (r.safety_per_step, r.collisions_per_step);
    assert!(
        -0.6 <= s.ci_low && s.ci_low < s.ci_high && s.ci_high <= -0.5,
        "{s:?}"
    );
    assert!(
        0.0 <= c.ci_low && c.ci_low < c.ci_high && c.ci_high <= 0.5,
        "{c:?}"
    );
    // the ratios ride on the row's resamples: the cells are those of a table of the same
    // records whose ratios are recomputed by hand from the same stream
    let mut rng = crate::seeding::rng(0, "eval/bootstrap/pb/uniform", 0);
    let cols = [
        vec![-1.0, -2.0, -6.0],
        vec![2.0, 4.0, 10.0],
        vec![1.0, 0.0, 5.0],
    ];
    let by_hand = bootstrap_statistics(
        &cols,
        &[Statistic::Ratio(0, 1), Statistic::Ratio(2, 1)],
        opts.resamples,
        opts.confidence,
        &mut rng,
    );
    assert_eq!(by_hand, [s, c]);
    let md = t.to_markdown();
    let section = md
        .split("## Safety and collisions per step")
        .nth(1)
        .unwrap();
    assert!(
        section.contains("| Method | Configuration | Prioritized | Episodes | Safety per step | Collisions per step |"),
        "{section}"
    );
    assert!(
        section.contains("| pb | uniform | – | 3 | -0.5625 ["),
        "{section}"
    );
    let csv = t.to_csv();
    let fields: BTreeMap<&str, &str> = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .zip(csv.lines().nth(1).unwrap().split(','))
        .collect();
    assert_eq!(fields["safety_per_step_mean"], "-0.5625");
    assert_eq!(fields["collisions_per_step_mean"], "0.375");
    assert_eq!(fields["collisions_per_step_ci_low"], c.ci_low.to_string());
    let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
    assert_eq!(json["rows"][0]["safety_per_step"]["mean"], -0.5625);
    assert_eq!(json["rows"][0]["collisions_per_step"]["mean"], 0.375);
    // the summary: one configuration, so no spread
    let sr = &t.summary().rows[0];
    assert_eq!(
        (sr.safety_per_step.mean, sr.safety_per_step.std),
        (-0.5625, 0.0)
    );
    assert!(t
        .summary()
        .to_markdown()
        .contains("| -0.5625 ± 0.0000 | 0.3750 ± 0.0000 |"));
}

#[test]
fn fleenav_rows_have_per_step_ratios_and_no_give_up_share() {
    let recs: Vec<EpisodeRecord> = [(-1.0, 1), (-3.0, 3)]
        .into_iter()
        .enumerate()
        .map(|(i, (s, collisions))| EpisodeRecord {
            collisions,
            ..fleenav("pb", "uniform", &format!("e{i}"), 0.8, [3.0, -0.5, 1.0, s])
        })
        .collect();
    let t = aggregate(&recs, &MethodMap::new(), &TableOptions::default()).unwrap();
    // −4 over 4 steps, 4 collisions over 4 steps
    assert_eq!(t.rows[0].safety_per_step.mean, -1.0);
    assert_eq!(t.rows[0].collisions_per_step.mean, 1.0);
    let csv = t.to_csv();
    assert!(csv.contains("safety_per_step_mean") && !csv.contains("give_up"));
    let s = t.summary();
    assert_eq!(s.rows[0].give_up, None);
    assert_eq!(
        s.to_csv().lines().next().unwrap(),
        "method,configs,success_mean,success_std,plopl_mean,plopl_std,safety_per_step_mean,\
         safety_per_step_std,collisions_per_step_mean,collisions_per_step_std,\
         prompt_x3_best_or_tied,prompt_x3_configs,prompt_x10_best_or_tied,prompt_x10_configs,\
         split"
    );
}

#[test]
fn give_up_share_counts_ends_away_from_the_goal_without_a_goal_seen() {
    // four_outcomes (no give-up: its End away from the goal had seen one) and an End that
    // never saw a goal: 1 of 5, inside the stopped-wrong share of 2 of 5
    let mut recs = four_outcomes();
    recs.push(
        objectnav("pb", "uniform", "ep4", 0.0, [0.0; 5]).with_outcome(Some(Outcome {
            goal_seen: false,
            goal_reached: false,
            stopped_wrong: true,
            timed_out: false,
        })),
    );
    let t = aggregate(&recs, &MethodMap::new(), &TableOptions::default()).unwrap();
    let f = t.rows[0].failures.as_ref().unwrap();
    assert_eq!(f.give_up.mean, 0.2);
    let wrong = f.share(FailureMode::StoppedWrong).unwrap();
    assert_eq!(wrong.mean, 0.4);
    // on the row's resamples every give-up share is at most the stopped-wrong share, so are
    // the ends of its interval
    assert!(0.0 <= f.give_up.ci_low && f.give_up.ci_low < f.give_up.ci_high);
    assert!(f.give_up.ci_low <= wrong.ci_low && f.give_up.ci_high <= wrong.ci_high);
    // without the fifth episode nobody gives up: a zero-width interval at 0
    let none = aggregate(
        &four_outcomes(),
        &MethodMap::new(),
        &TableOptions::default(),
    )
    .unwrap();
    let g = none.rows[0].failures.as_ref().unwrap().give_up;
    assert_eq!((g.mean, g.ci_low, g.ci_high), (0.0, 0.0, 0.0));
    let md = t.to_markdown();
    let section = md.split("## Failure breakdown").nth(1).unwrap();
    assert!(section.contains("| Stopped wrong | Gave up |"), "{section}");
    assert!(
        section.contains("| 0.400 [") && section.contains("] | 0.200 ["),
        "{section}"
    );
    let csv = t.to_csv();
    let fields: BTreeMap<&str, &str> = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .zip(csv.lines().nth(1).unwrap().split(','))
        .collect();
    assert_eq!(fields["give_up_mean"], "0.2");
    let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
    assert_eq!(json["rows"][0]["failures"]["give_up"]["mean"], 0.2);
    let s = t.summary();
    assert_eq!(s.rows[0].give_up.map(|m| m.mean), Some(0.2));
    assert!(s.to_markdown().contains("| Stopped wrong | Gave up |"));
}

/// One method `pb` over three episodes, sub-rewards (TE, HE, S) per episode:
///
/// | config | TE | HE | S |
/// |---|---|---|---|
/// | uniform | −1, −1, −1 | 1, 2, 1.5 | −1, −3, −2 |
/// | TE x10 | −0.5, −0.5, −1 | 4, 3, 2 | −3 throughout |
/// | HE x10 | −1 throughout | 2, 2, 1 | −3 throughout |
/// | S x10 | −1 throughout | 0 throughout | −2, −2, −2.5 |
///
/// and a Prioritized set with TE x10 only (no uniform, so no prompt).
fn prompt_records() -> Vec<EpisodeRecord> {
    // (configuration, prioritised objective, TE, HE and S per episode)
    type Config<'a> = (&'a str, Option<Objective>, [f64; 3], [f64; 3], [f64; 3]);
    let rows: [Config; 4] = [
        (
            "uniform",
            None,
            [-1.0; 3],
            [1.0, 2.0, 1.5],
            [-1.0, -3.0, -2.0],
        ),
        (
            "TE x10",
            Some(TimeEfficiency),
            [-0.5, -0.5, -1.0],
            [4.0, 3.0, 2.0],
            [-3.0; 3],
        ),
        (
            "HE x10",
            Some(HouseExploration),
            [-1.0; 3],
            [2.0, 2.0, 1.0],
            [-3.0; 3],
        ),
        (
            "S x10",
            Some(Safety),
            [-1.0; 3],
            [0.0; 3],
            [-2.0, -2.0, -2.5],
        ),
    ];
    let mut recs = Vec::new();
    for (config, o, te, he, s) in rows {
        for i in 0..3 {
            let r = objectnav(
                "pb",
                config,
                &format!("ep{i}"),
                1.0,
                [te[i], 1.0, he[i], s[i], 0.0],
            );
            recs.push(match o {
                Some(o) => r.prioritized(o, 10.0),
                None => r,
            });
        }
    }
    recs.extend((0..3).map(|i| {
        objectnav("embclip-te", "TE x10", &format!("ep{i}"), 1.0, [0.0; 5])
            .prioritized(TimeEfficiency, 10.0)
    }));
    recs
}

#[test]
fn prompt_table_ranks_pairs_and_counts_by_hand() {
    let t = aggregate(&prompt_records(), &methods(), &TableOptions::default()).unwrap();
    let prompt = |config: &str| {
        t.rows
            .iter()
            .find(|r| r.method == "Promptable Behaviors" && r.config == config)
            .unwrap()
            .prompt
            .clone()
    };
    assert_eq!(prompt("uniform"), None);
    assert!(t
        .rows
        .iter()
        .all(|r| r.method != "Prioritized EmbCLIP" || r.prompt.is_none()));
    // TE x10: best on TE (−2/3 against −1 for the three others, the first of which in row
    // order, uniform, is the best other); differences 0.5, 0.5, 0: 2 wins, 1 tie
    let te = prompt("TE x10").unwrap();
    assert_eq!(
        (te.rank, te.configs, te.best_other.as_str()),
        (1, 4, "uniform")
    );
    assert!((te.difference.mean - 1.0 / 3.0).abs() < 1e-12);
    assert!(te.best_or_tied);
    assert_eq!(
        te.vs_uniform,
        WinTieLoss {
            wins: 2,
            ties: 1,
            losses: 0
        }
    );
    // HE x10: 5/3, behind TE x10's 3 (uniform 1.5, S x10 0): rank 2; the differences with
    // TE x10, −2, −1, −1, are all negative, so the interval stays below 0; against uniform
    // 1, 0, −0.5
    let he = prompt("HE x10").unwrap();
    assert_eq!(
        (he.rank, he.best_other.as_str(), he.pairs),
        (2, "TE x10", 3)
    );
    assert!((he.difference.mean + 4.0 / 3.0).abs() < 1e-12);
    assert!(he.difference.ci_high <= -1.0 && he.difference.ci_low >= -2.0);
    assert!(!he.best_or_tied);
    assert_eq!(
        he.vs_uniform,
        WinTieLoss {
            wins: 1,
            ties: 1,
            losses: 1
        }
    );
    // S x10: −13/6 behind uniform's −2: rank 2; the differences −1, 1, −0.5 have an
    // interval reaching above 0, so it is tied with the best
    let s = prompt("S x10").unwrap();
    assert_eq!((s.rank, s.best_other.as_str()), (2, "uniform"));
    assert!((s.difference.mean + 1.0 / 6.0).abs() < 1e-12);
    assert!(s.difference.ci_high >= 0.0 && s.best_or_tied);
    assert_eq!(
        s.vs_uniform,
        WinTieLoss {
            wins: 1,
            ties: 0,
            losses: 2
        }
    );
    assert_eq!(
        t.prompt_counts,
        [PromptCount {
            method: "Promptable Behaviors".into(),
            factor: 10.0,
            best_or_tied: 2,
            configs: 3
        }]
    );
    let md = t.to_markdown();
    let section = md
        .split("## Prompt table")
        .nth(1)
        .expect("a prompt section");
    assert!(
        section
            .contains("| Promptable Behaviors | HE x10 | HE ×10 | 3 | 2 of 4 | TE x10 | -1.333 ["),
        "{section}"
    );
    assert!(section.contains("| no | 1 / 1 / 1 |"), "{section}");
    assert!(
        section.contains("- Promptable Behaviors: ×10 best or tied on its own objective: 2 of 3"),
        "{section}"
    );
    let csv = t.to_csv();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let line = csv.lines().find(|l| l.contains(",HE x10,")).unwrap();
    let fields: BTreeMap<&str, &str> = head.iter().copied().zip(line.split(',')).collect();
    assert_eq!(
        PROMPT_KEYS.map(|k| fields[k])[..4],
        ["2", "4", "TE x10", "3"]
    );
    assert_eq!(
        PROMPT_KEYS.map(|k| fields[k])[7..],
        ["false", "1", "1", "1"]
    );
    let uniform = csv.lines().find(|l| l.contains(",uniform,")).unwrap();
    let fields: BTreeMap<&str, &str> = head.iter().copied().zip(uniform.split(',')).collect();
    assert!(PROMPT_KEYS.iter().all(|k| fields[k].is_empty()));
    let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
    assert_eq!(json["prompt_counts"][0]["best_or_tied"], 2);
    let summary = t.summary();
    let pb = summary
        .rows
        .iter()
        .find(|r| r.method == "Promptable Behaviors")
        .unwrap();
    assert_eq!(pb.prompt_counts, t.prompt_counts);
    assert!(
        summary.to_markdown().contains("| – | 2 of 3 |"),
        "{}",
        summary.to_markdown()
    );
    let scsv = summary.to_csv();
    assert!(scsv.lines().next().unwrap().ends_with(
        ",prompt_x4_best_or_tied,prompt_x4_configs,prompt_x10_best_or_tied,prompt_x10_configs,\
         split"
    ));
    assert!(scsv
        .lines()
        .any(|l| l.starts_with("Promptable Behaviors,") && l.ends_with(",,,2,3,val@1")));
}

#[test]
fn paired_differences_follow_episode_ids_and_ties_are_within_1e_9() {
    let rec = |ep: &str, he: f64| objectnav("pb", "c", ep, 1.0, [0.0, 0.0, he, 0.0, 0.0]);
    let a = [rec("e0", 1.0), rec("e1", 2.0)];
    let b = [rec("e2", 0.0), rec("e1", 5.0)];
    let (a, b): (Vec<&EpisodeRecord>, Vec<&EpisodeRecord>) =
        (a.iter().collect(), b.iter().collect());
    // only e1 is played by both
    assert_eq!(prompt::paired(&a, &b, HouseExploration), [-3.0]);
    assert_eq!(
        WinTieLoss::of(&[1e-10, -1e-10, 2e-9, -2e-9, 0.0]),
        WinTieLoss {
            wins: 1,
            ties: 3,
            losses: 1
        }
    );
}
