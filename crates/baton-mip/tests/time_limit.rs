//! Under a time limit the solve stops, says so, and still hands back a plan (HiGHS starts from
//! the auction's transfer-free plan) with its gap; that plan passes the checker. The instance is
//! far beyond what an exact solve closes in a fraction of a second (5 robots, 16 items on a
//! grid), and the limit is tiny, so the assertion is on behaviour, not on speed.

use baton::check::check;
use baton::format::{plan_file, read_scenario};
use baton_mip::{solve, MipOptions, Status};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn busy(windows: &str) -> baton::model::Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut node = || format!("{},{}", rng.gen_range(0..=10), rng.gen_range(0..=10));
    let robots: Vec<String> = (0..5)
        .map(|r| {
            format!(
                r#"{{ "id": "r{r}", "start": "{}", "capacity": 2, "speed": 1, "budget": 3 }}"#,
                node()
            )
        })
        .collect();
    let items: Vec<String> = (0..16)
        .map(|m| {
            format!(
                r#"{{ "id": "m{m}", "pickup": "{}", "dropoff": "{}", "earliest": {}, "latest": {}, "release": 0 }}"#,
                node(),
                node(),
                m * 2,
                m * 2 + 40
            )
        })
        .collect();
    let json = format!(
        r#"{{ "format": "baton-scenario/1",
  "map": {{ "kind": "grid", "width": 10, "height": 10, "block": 1 }},
  "params": {{ "windows": "{windows}", "k_late": 2 }},
  "robots": [{}], "items": [{}] }}"#,
        robots.join(", "),
        items.join(", ")
    );
    read_scenario(&json).expect("scenario")
}

#[test]
fn a_timeout_is_reported_with_its_incumbent_and_gap() {
    for windows in ["soft", "hard"] {
        let sc = busy(windows);
        let limit = 0.2;
        let out = solve(
            &sc,
            &MipOptions {
                time_limit: Some(limit),
                ..MipOptions::default()
            },
        )
        .expect("solve");
        let s = &out.solved;
        assert_eq!(s.status, Status::TimeLimit, "{windows}: {s:?}");
        let gap = s.gap.expect("an incumbent has a gap");
        assert!(
            gap > 0.0,
            "{windows}: a stopped solve with gap 0 would be optimal"
        );
        let obj = s.objective.expect("incumbent objective");
        assert!(
            s.bound <= obj + 1e-9 * obj.abs().max(1.0),
            "{windows}: bound above incumbent"
        );
        let sched = out.schedule.expect("the incumbent's plan");
        let rep = check(&sc, &plan_file(&sc, &sched));
        assert!(rep.is_valid(), "{windows}: {rep}");
        // The limit bounds the solve (with room for building the model and a slow machine).
        assert!(s.seconds < limit + 30.0, "{windows}: ran {} s", s.seconds);
    }
}
