use super::*;

#[test]
fn mixes_free_the_named_share_of_the_fleet() {
    assert_eq!(Mix::All.free(12), 12);
    assert_eq!(Mix::Quarter.free(12), 3);
    assert_eq!(Mix::Quarter.free(3), 1);
    assert_eq!(Mix::One.free(12), 1);
    assert_eq!(Mix::Zero.free(12), 0);
}

#[test]
fn floor_bound_fleets_need_hand_overs_for_cross_floor_items() {
    let study = Study {
        trials: 1,
        floors: 3,
        robots: 6,
        items: 30,
        ..Study::new()
    };
    let runs = study.runs();
    let at = |mix: Mix| {
        let spec = runs.iter().find(|r| r.cell.mix == mix).unwrap();
        handover_needs(&study.scenario(spec))
    };
    // Free robots can carry anything; with none, every cross-floor item needs a chain of
    // zones, and the floors share no node, so nobody can carry it.
    assert_eq!(at(Mix::All), (0, 0));
    assert_eq!(at(Mix::One), (0, 0));
    let (need, never) = at(Mix::Zero);
    assert!(need > 0 && need == never, "{need} {never}");
}

#[test]
fn a_tiny_study_is_paired_and_every_history_valid() {
    let study = Study {
        trials: 2,
        floors: 2,
        robots: 4,
        items: 8,
        mixes: vec![Mix::One],
        ..Study::new()
    };
    let (runs, _) = run_all(&study, 2, &|_| {}).unwrap();
    assert_eq!(runs.len(), 2 * 2 * 2);
    assert!(runs.iter().all(|r| r.valid && !r.timed_out), "{runs:?}");
    let s = summarize(&runs);
    assert_eq!(s.len(), 2);
    assert_eq!(s[0].with.cost.n, 2);
    assert_eq!(s[0].delivered_gain.n, 2);
    let t = table(&s);
    assert_eq!(t.lines().filter(|l| l.starts_with("| tower")).count(), 2);
    let text = csv(&runs);
    assert_eq!(text.lines().count(), 1 + runs.len());
    // The file reads back to the same summaries (violation messages are not written).
    let back = read_csv(&text).unwrap();
    assert_eq!(summarize(&back), s);
    assert!(read_csv("site\n").unwrap_err().contains("line 1"));
}
