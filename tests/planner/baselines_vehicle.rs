//! Schemes 1 and 2 under an acceleration limit: the same paths, re-timed with the fastest
//! trapezoidal speed profile, holding C6, C7, C9 and C10 in the checker; infeasible with a
//! reason when no profile flies them in T; unchanged without a limit.

use mavplan::plane::dist;
use mavplan::planner::baselines::{semicircle, straight};
use mavplan::planner::PlannerError;
use mavplan::scenario::Scenario;
use mavplan::system::{self, Trajectory};

use super::vehicle_support::{rotary, zero_allocation};

fn rest_to_rest(a: &str) -> [String; 3] {
    [
        format!("max_acceleration_mps2 = {a}"),
        "start_at_rest = true".into(),
        "end_at_rest = true".into(),
    ]
}

fn lines(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// C6, C7, C9, C10 of the checker (the allocation does not enter them).
fn dynamic_violations(s: &Scenario, q: &Trajectory) -> [f64; 4] {
    let v = system::check(s, q, &zero_allocation(s)).unwrap();
    [v.c6, v.c7, v.c9.unwrap(), v.c10.unwrap()]
}

fn speeds(s: &Scenario, q: &Trajectory) -> Vec<f64> {
    q.windows(2)
        .map(|w| dist(w[0], w[1]) / s.slot_s())
        .collect()
}

#[test]
fn without_a_limit_both_schemes_are_the_papers() {
    let paper = Scenario::paper();
    let plain_rotary = rotary("2.0", &[]);
    assert_eq!(straight(&plain_rotary), straight(&paper));
    assert_eq!(semicircle(&plain_rotary), semicircle(&paper));
    // Constant speed: every slot of the line is 0.2 m long.
    let q = straight(&paper).unwrap();
    assert!(speeds(&paper, &q).iter().all(|v| (v - 5.0).abs() < 1e-12));
}

#[test]
fn the_straight_line_is_re_timed_on_the_fastest_trapezoid() {
    let s = rotary("6.0", &lines(&rest_to_rest("2.5")));
    let q = straight(&s).unwrap();
    assert_eq!((q[0], q[s.slots]), (s.start_m, s.end_m));
    for (i, x) in dynamic_violations(&s, &q).iter().enumerate() {
        assert!(*x < 1e-9, "C{} = {x}", [6, 7, 9, 10][i]);
    }
    // The path stays on the line; the first and last slots are flown at a δ/2, the ramps
    // at the full a_max, and the cruise speed V_c solves V_c T − V_c²/a = d (continuous).
    assert!(q.iter().all(|p| p[1] == 0.0));
    let v = speeds(&s, &q);
    let half = 2.5 * s.slot_s() / 2.0;
    assert!((v[0] - half).abs() < 1e-12 && (v[s.slots - 1] - half).abs() < 1e-12);
    let a = system::max_acceleration_mps2(&s, &q);
    assert!((a - 2.5).abs() < 1e-9, "{a}");
    let cruise = v.iter().cloned().fold(0.0, f64::max);
    let continuous = (2.5 * 6.0 - ((2.5f64 * 6.0).powi(2) - 4.0 * 2.5 * 10.0).sqrt()) / 2.0;
    assert!(
        (cruise - continuous).abs() < 0.02,
        "{cruise} vs {continuous}"
    );
    // Its energy is the rotary model's.
    let e = system::propulsion_j(&s, &q);
    let mavplan::airframe::Propulsion::Rotary(r) = s.airframe.propulsion else {
        panic!("rotary expected");
    };
    let by_slot: f64 = v.iter().map(|&x| s.slot_s() * r.power_w(x)).sum();
    assert!((e - by_slot).abs() < 1e-9);
}

#[test]
fn at_the_shortest_horizon_the_line_is_the_full_triangle() {
    // 10 m from rest to rest at 2.5 m/s² needs exactly 4 s: no cruise at all.
    let s = rotary("4.0", &lines(&rest_to_rest("2.5")));
    let q = straight(&s).unwrap();
    for x in dynamic_violations(&s, &q) {
        assert!(x < 1e-9, "{x}");
    }
    let v = speeds(&s, &q);
    let peak = v.iter().cloned().fold(0.0, f64::max);
    assert!((peak - 2.5 * s.slot_s() * 24.5).abs() < 1e-9, "{peak}");
}

#[test]
fn the_half_circle_is_re_timed_when_its_turn_allows() {
    // r = 5 m: at 5 m/s² it may cruise at up to √(a r) = 5 m/s; 15.7 m in 8 s need ~2 m/s.
    let s = rotary("8.0", &lines(&rest_to_rest("5.0")));
    let q = semicircle(&s).unwrap();
    for (i, x) in dynamic_violations(&s, &q).iter().enumerate() {
        assert!(*x < 1e-9, "C{} = {x}", [6, 7, 9, 10][i]);
    }
    // Still the half circle: every point 5 m from the centre, on the users' side.
    assert!(q.iter().all(|p| (dist(*p, [5.0, 0.0]) - 5.0).abs() < 1e-9));
    assert!(q.iter().all(|p| p[1] >= -1e-12));
    // From rest to rest: at most a δ/2 = 0.4 m/s in the end slots, cruising in the middle;
    // the turn takes some of a_max, so the ramps are a little gentler than 5 m/s².
    let v = speeds(&s, &q);
    let half = 5.0 * s.slot_s() / 2.0;
    assert!(
        v[0] <= half + 1e-12 && v[s.slots - 1] <= half + 1e-12,
        "{v:?}"
    );
    assert!(v[0] > 0.9 * half && v[s.slots / 2] > 1.5, "{v:?}");
    let a = system::max_acceleration_mps2(&s, &q);
    assert!(a > 4.5 && a <= 5.0 * (1.0 + 1e-9), "{a}");
}

#[test]
fn a_half_circle_that_cannot_be_re_timed_is_infeasible_with_a_reason() {
    // Constant speed (no rest): 15.7 m in 2 s is 7.85 m/s, turning at about V²/r = 12 m/s².
    let s = rotary("2.0", &["max_acceleration_mps2 = 2.5"]);
    let Err(PlannerError::Infeasible { reason }) = semicircle(&s) else {
        panic!("infeasible expected");
    };
    assert!(
        reason.contains("half circle") && reason.contains("a_max = 2.5"),
        "{reason}"
    );
    // But the line at constant speed meets C9 and stays the paper's.
    assert_eq!(straight(&s), straight(&Scenario::paper()));
    // From rest to rest at 2.5 m/s² in 4 s the arc (15.7 m) is beyond reach (10 m).
    let s = rotary("4.0", &lines(&rest_to_rest("2.5")));
    let Err(PlannerError::Infeasible { reason }) = semicircle(&s) else {
        panic!("infeasible expected");
    };
    assert!(reason.contains("shortest feasible duration"), "{reason}");
}
