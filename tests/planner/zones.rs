//! Keep-out zones and the area: every bad zone named, the visibility-graph reach error,
//! the checker's corner case, and planned segments that keep the margin from random zones
//! with a monotone objective.
use mavplan::fence::KeepOutFile;
use mavplan::planner::job::{self, Algorithm, Init, JobSpec};
use mavplan::planner::RunOptions;
use mavplan::scenario::{Scenario, PAPER_TOML};
use mavplan::system::{self, Allocation};
use proptest::prelude::*;

use super::random_scenarios::{scenario, Shape};

/// The paper scenario (q0 = [0, 0], qF = [10, 0], Vmax = 10 m/s, T = 2 s) with `extra`
/// appended (top-level keys go before its first table).
fn paper_with(top: &str, tables: &str) -> String {
    let (head, users) = PAPER_TOML.split_once("[[users]]").expect("users");
    format!("{top}\n{head}{tables}\n[[users]]{users}")
}

fn err(top: &str, tables: &str) -> String {
    Scenario::from_toml(&paper_with(top, tables))
        .expect_err("a bad zone")
        .to_string()
}

#[test]
fn every_bad_zone_is_named() {
    let cases = [
        ("fence_margin_m = 0.0", "", "`fence_margin_m` = 0"),
        (
            "",
            "[area]\nvertices_m = [[-5.0, -5.0], [15.0, -5.0], [5.0, 0.0], [15.0, 5.0], [-5.0, 5.0]]",
            "must be a convex polygon",
        ),
        (
            "",
            "[[keep_out]]\nname = \"bow\"\nvertices_m = [[4.0, 3.0], [6.0, 5.0], [6.0, 3.0], [4.0, 5.0]]",
            "`keep_out[0].vertices_m` of keep_out 'bow': self-intersecting",
        ),
        (
            "",
            "[[keep_out]]\nvertices_m = [[4.0, 3.0], [6.0, 3.0], [6.0, 5.0], [4.0, 3.0]]",
            "of keep_out[0]: degenerate: vertices 3 and 0 coincide",
        ),
        (
            "",
            "[[keep_out]]\nvertices_m = [[4.0, 3.0], [6.0, 3.0]]",
            "`keep_out[0].vertices_m` of keep_out[0]: 2 vertices, expected at least 3",
        ),
        (
            "",
            "[[keep_out]]\nname = \"c\"\ncenter_m = [5.0, 4.0]\nradius_m = -1.0",
            "`keep_out[0]` (keep_out 'c'): `radius_m` must be a length > 0 m",
        ),
        (
            "",
            "[[keep_out]]\ncenter_m = [5.0, 4.0]\nradius_m = 1.0\nvertices_m = [[4.0, 3.0], [6.0, 3.0], [6.0, 5.0]]",
            "not both or neither",
        ),
        (
            "",
            "[[keep_out]]\nname = \"a\"\ncenter_m = [5.0, 40.0]\nradius_m = 1.0\n[[keep_out]]\nname = \"a\"\ncenter_m = [5.0, -40.0]\nradius_m = 1.0",
            "`keep_out[1].name` = \"a\": duplicate of keep_out[0]",
        ),
        (
            "",
            "[[keep_out]]\nname = \"near\"\ncenter_m = [0.0, 3.0]\nradius_m = 1.0",
            "`start_m` = [0.0, 0.0] is 2.000 m from keep_out 'near', inside its margin",
        ),
        (
            "",
            "[area]\nvertices_m = [[-10.0, -10.0], [12.0, -10.0], [12.0, 10.0], [-10.0, 10.0]]",
            "`end_m` = [10.0, 0.0] is 2.000 m inside the area's edges",
        ),
        (
            "fence_margin_m = 1.0",
            "[area]\nvertices_m = [[-10.0, -8.0], [20.0, -8.0], [20.0, 8.0], [-10.0, 8.0]]\n[[keep_out]]\nname = \"wall\"\nvertices_m = [[4.0, -20.0], [6.0, -20.0], [6.0, 20.0], [4.0, 20.0]]",
            "no path from `start_m` to `end_m` around keep_out 'wall' inflated by `fence_margin_m` = 1 m inside the area",
        ),
    ];
    for (top, tables, expected) in cases {
        let e = err(top, tables);
        assert!(e.contains(expected), "expected {expected:?} in: {e}");
    }
}

#[test]
fn a_detour_beyond_reach_gives_its_length_and_the_shortest_horizon() {
    // A pole of radius 1 (2 with the margin) halfway: the way around is two tangents of
    // √(5² − 2²) and the arc between them, 10.811 m, beyond the 10.5 m of Vmax·T.
    let pole = "[[keep_out]]\nname = \"pole\"\ncenter_m = [5.0, 0.0]\nradius_m = 1.0";
    let text = |t: f64| {
        paper_with("fence_margin_m = 1.0", pole)
            .replace("duration_s = 2.0", &format!("duration_s = {t}"))
    };
    let e = Scenario::from_toml(&text(1.05))
        .expect_err("too far")
        .to_string();
    assert!(
        e.contains("around keep_out 'pole' inflated by `fence_margin_m` = 1 m"),
        "{e}"
    );
    let pick = |after: &str| -> f64 {
        let tail = &e[e.find(after).expect(after) + after.len()..];
        let number: String = tail
            .chars()
            .take_while(|c| c.is_ascii_digit() || *c == '.')
            .collect();
        number.parse().expect("a number")
    };
    let length_m = pick("= 1 m is ");
    let shortest_s = pick("needs at least ");
    let exact = 2.0 * 21f64.sqrt() + 2.0 * (std::f64::consts::PI - 2.0 * 0.4f64.acos());
    assert!(
        length_m >= exact - 1e-3 && length_m <= exact * 1.002,
        "{length_m} vs {exact}"
    );
    assert!((shortest_s - length_m / 10.0).abs() < 1e-4, "{e}");
    // At the horizon it names, the way around is within reach.
    let later = Scenario::from_toml(&text(shortest_s * 1.0001));
    assert!(later
        .as_ref()
        .map_or_else(|e| !e.to_string().contains("shortest path"), |_| true));
}

/// A 3-point plan whose middle segment cuts a square's corner between two points outside
/// it: the checker refuses it on the segment, where a check of the points passes.
#[test]
fn the_checker_refuses_a_segment_that_cuts_a_corner() {
    let square = "[[keep_out]]\nname = \"box\"\nvertices_m = [[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]]";
    let text = paper_with("fence_margin_m = 1.0", square).replace("slots = 50", "slots = 3");
    let s = Scenario::from_toml(&text).expect("the box is off the line");
    let q = vec![[0.0, 0.0], [2.5, 5.0], [6.0, 2.5], [10.0, 0.0]];
    let zone = &s.fence.zones[0];
    for p in &q {
        assert!(
            zone.clearance_m(*p, *p) >= 1.0,
            "{p:?} is outside the margin"
        );
    }
    let zeros = |n| vec![vec![0.0; n]; 4];
    let a = Allocation {
        offload_bits: zeros(3),
        user_cpu_hz: zeros(3),
        uav_cpu_hz: vec![0.0; 3],
    };
    let v = system::check(&s, &q, &a).expect("shapes");
    let worst = system::zone_clearance(&s, &q).expect("a zone");
    assert_eq!((worst.of.as_str(), worst.at), ("keep_out 'box'", 1));
    assert!(worst.clearance_m < 0.3, "{worst:?}");
    assert!(v.c12.expect("C12 with zones") > 0.7, "{v:?}");
    assert_eq!(v.c13, None);
}

/// Zone kinds the property test draws: a circle, a convex polygon, an L (not convex).
fn zone(kind: u8, c: [f64; 2], size: f64) -> KeepOutFile {
    let polygon = |pts: &[[f64; 2]]| KeepOutFile {
        vertices_m: Some(
            pts.iter()
                .map(|p| [c[0] + size * p[0], c[1] + size * p[1]])
                .collect(),
        ),
        ..KeepOutFile::default()
    };
    match kind {
        0 => KeepOutFile {
            center_m: Some(c),
            radius_m: Some(size),
            ..KeepOutFile::default()
        },
        1 => polygon(&[[-1.0, -0.8], [1.0, -1.0], [0.8, 1.0], [-0.9, 0.7]]),
        _ => polygon(&[
            [-1.0, -1.0],
            [1.0, -1.0],
            [1.0, 0.0],
            [0.0, 0.0],
            [0.0, 1.0],
            [-1.0, 1.0],
        ]),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]

    /// On small random scenarios with a random zone across the straight line, the plan's
    /// every segment keeps the margin (the checker's C12 at its tolerance), and the joint
    /// objective never rises.
    #[test]
    fn planned_segments_keep_out_of_random_zones(
        seed in 0u64..1000, kind in 0u8..3, across in -0.3f64..0.3, size in 0.08f64..0.18,
    ) {
        let base = scenario(&Shape { users: 3, slots: 24, mass_kg: 1.0, duration_s: 4.0, load: 0.5 }, seed);
        let mut f = base.file().clone();
        let span = f.end_m[0];
        let margin = 0.05 * span;
        f.fence_margin_m = Some(margin);
        f.keep_out = vec![zone(kind, [0.5 * span, across * size * span], size * span)];
        let s = Scenario::from_file(f);
        prop_assume!(s.is_ok());
        let s = s.expect("checked");
        prop_assume!(!mavplan::fence::visibility::blocking(&s.fence, s.start_m, s.end_m).is_empty());
        let spec = JobSpec {
            algorithm: Algorithm::Joint,
            init: Init::Straight,
            baselines: false,
            options: RunOptions { max_iterations: 12 },
        };
        let started = std::time::Instant::now();
        let result = job::run(&s, &spec, &mut ());
        eprintln!("zoned seed {seed} kind {kind}: {:?}", started.elapsed());
        prop_assume!(result.is_ok());
        let run = result.expect("planned").chosen;
        let worst = system::zone_clearance(&s, &run.trajectory).expect("zones");
        prop_assert!(worst.clearance_m >= margin * (1.0 - 1e-6), "{worst:?} below {margin}");
        let v = system::check(&s, &run.trajectory, &run.allocation).expect("shapes");
        prop_assert!(v.max() <= 1e-6, "{v:?}");
        for w in run.objectives_j.windows(2) {
            prop_assert!(w[1] <= w[0], "objective rose: {:?}", run.objectives_j);
        }
    }
}

/// The default job (detours, baselines, the zone-free run and bound) on seeded random
/// scenarios with a zone of each kind across the line: its plan and every planned
/// baseline pass the checker, C12 included, and the price is reported.
#[test]
fn the_default_job_keeps_every_plan_out_of_random_zones() {
    for (seed, kind) in [(11u64, 0u8), (12, 1), (13, 2)] {
        let (s, job) = default_job_around_a_zone(3, 20, seed, kind, 0.02);
        let plans = job
            .baselines
            .iter()
            .flatten()
            .chain(&job.starts)
            .filter_map(|b| b.result.as_ref().ok())
            .chain([&job.chosen]);
        for run in plans {
            let v = system::check(&s, &run.trajectory, &run.allocation).expect("shapes");
            assert!(v.c12.expect("zones") <= 1e-6 && v.max() <= 1e-6, "{v:?}");
        }
        let file = job.plan_file(&s, &[]);
        let fence = file.fence.expect("a fence record");
        assert!(fence.price_j.is_some(), "{fence:?}");
        assert!(
            job.baselines.as_ref().expect("baselines")[0]
                .result
                .as_ref()
                .is_err_and(|e| e.to_string().contains("crosses keep_out[0]")),
            "Scheme 1 crosses the zone"
        );
    }
}

/// The default job at a size with a coarse grid (N = 120: 30 coarse slots) on a random
/// scenario with a zone across the line: every start is planned coarse to fine, the plan
/// and every start pass the checker, C12 included, the plan's trace is monotone, and it is
/// no worse (within ξ1) than joint run on the fine grid alone from the best detour. A
/// whole-size run, left out of `cargo test`'s budget and run by `.ci/run` (`--ignored`).
#[test]
#[ignore = "whole-size run: .ci/run runs it with --ignored"]
fn coarse_to_fine_plans_keep_out_and_match_the_fine_grid_alone() {
    let (s, job) = default_job_around_a_zone(4, 120, 21, 0, 0.03);
    assert!(mavplan::planner::refine::coarse(&s).is_some());
    for run in job
        .starts
        .iter()
        .filter_map(|b| b.result.as_ref().ok())
        .chain([&job.chosen])
    {
        let v = system::check(&s, &run.trajectory, &run.allocation).expect("shapes");
        assert!(v.c12.expect("zones") <= 1e-6 && v.max() <= 1e-6, "{v:?}");
    }
    for w in job.chosen.objectives_j.windows(2) {
        assert!(
            w[1] <= w[0],
            "objective rose: {:?}",
            job.chosen.objectives_j
        );
    }
    let fine_only = mavplan::planner::fence::detour_starts(&s)
        .into_iter()
        .filter_map(|(_, q)| q.ok())
        .filter_map(|q| mavplan::planner::joint(&s, &q, &RunOptions::default(), &mut ()).ok())
        .map(|r| r.energies.objective)
        .fold(f64::INFINITY, f64::min);
    eprintln!(
        "coarse to fine {} J, fine grid alone {fine_only} J",
        job.chosen.energies.objective
    );
    assert!(
        job.chosen.energies.objective <= fine_only + 10.0 * s.tolerance_j,
        "{} J against {fine_only} J",
        job.chosen.energies.objective
    );
}

/// The default job on a seeded random scenario (`users`, `slots`, T = 4 s) with a zone of
/// `kind` across the line, its centre `across` spans off it, a margin of 5% of the span.
fn default_job_around_a_zone(
    users: usize,
    slots: usize,
    seed: u64,
    kind: u8,
    across: f64,
) -> (Scenario, job::JobResult) {
    let shape = Shape {
        users,
        slots,
        mass_kg: 1.0,
        duration_s: 4.0,
        load: 0.5,
    };
    let mut f = scenario(&shape, seed).file().clone();
    let span = f.end_m[0];
    f.fence_margin_m = Some(0.05 * span);
    f.keep_out = vec![zone(kind, [0.5 * span, across * span], 0.12 * span)];
    let s = Scenario::from_file(f).expect("a way around");
    let spec = JobSpec {
        algorithm: Algorithm::Joint,
        init: Init::Straight,
        baselines: true,
        options: RunOptions::default(),
    };
    let started = std::time::Instant::now();
    let job = job::run(&s, &spec, &mut ()).expect("plans");
    eprintln!(
        "default zoned job, K = {users}, N = {slots}, seed {seed} kind {kind}: {:?}",
        started.elapsed()
    );
    (s, job)
}
