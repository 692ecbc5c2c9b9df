//! The checker and the energies under a `[vehicle]` table: rotary-wing propulsion by the
//! exact P(V), C9 and C10 on the scale a_max δ, and the paper model untouched without one.

use mavplan::airframe::Propulsion;
use mavplan::scenario::Scenario;
use mavplan::system;

use super::vehicle_support::{rotary, vehicle_scenario, zero_allocation, REST_TO_REST};

/// q0 → qF along x with slot lengths `steps_m` (N of them).
fn along_x(steps_m: &[f64]) -> Vec<[f64; 2]> {
    std::iter::once(0.0)
        .chain(steps_m.iter().scan(0.0, |x, d| {
            *x += d;
            Some(*x)
        }))
        .map(|x| [x, 0.0])
        .collect()
}

#[test]
fn rotary_propulsion_is_the_sum_of_slot_powers() {
    let s = rotary("2.0", &[]);
    let Propulsion::Rotary(r) = s.airframe.propulsion else {
        panic!("rotary expected");
    };
    // Constant 5 m/s: T·P(5).
    let line = along_x(&[0.2; 50]);
    let e = system::energies(&s, &line, &zero_allocation(&s));
    assert!((e.propulsion - 2.0 * r.power_w(5.0)).abs() < 1e-9, "{e:?}");
    // Hovering costs P(0) = P0 + Pi = 168.48 W, the paper's model nothing.
    let hover = vec![[0.0, 0.0]; 51];
    let p = system::propulsion_j(&s, &hover);
    assert!((p - 2.0 * 168.484).abs() < 1e-2, "{p}");
    assert_eq!(system::propulsion_j(&Scenario::paper(), &hover), 0.0);
    // Slot by slot: half the slots at 0, half at 10 m/s.
    let mixed: Vec<f64> = (0..50).map(|n| if n < 25 { 0.0 } else { 0.4 }).collect();
    let p = system::propulsion_j(&s, &along_x(&mixed));
    let expected = 25.0 * 0.04 * (r.power_w(0.0) + r.power_w(10.0));
    assert!((p - expected).abs() < 1e-9, "{p} vs {expected}");
    // The objective is propulsion + UAV computing, T·Pu beside it.
    assert_eq!(e.objective, e.propulsion + e.uav_computing);
    assert_eq!(e.radiated, 2.0 * s.transmit_power_w);
}

#[test]
fn the_paper_model_is_unchanged_with_or_without_the_table() {
    let paper = Scenario::paper();
    let limited = vehicle_scenario(
        "2.0",
        None,
        &["model = \"paper\"", "max_acceleration_mps2 = 2.5"],
    );
    let line = along_x(&[0.2; 50]);
    // κ v² per slot: 0.5 · 9.65 · 0.04 · 5² · 50 = 241.25 J, as the paper's Scheme 1.
    for s in [&paper, &limited] {
        let p = system::propulsion_j(s, &line);
        assert!((p - 241.25).abs() < 1e-9, "{p}");
    }
    // Without a limit the checker reports C1..C8 only, and plan.json's keys with them.
    let v = system::check(&paper, &line, &zero_allocation(&paper)).unwrap();
    assert_eq!(v.as_array().len(), 8);
    assert_eq!((v.c9, v.c10), (None, None));
    let json = serde_json::to_value(v).unwrap();
    assert_eq!(json.as_object().unwrap().len(), 8, "{json}");
    // With one, C9 and C10 are reported (C10 = 0: no end at rest).
    let v = system::check(&limited, &line, &zero_allocation(&limited)).unwrap();
    assert_eq!(v.as_array().len(), 10);
    assert_eq!((v.c9, v.c10), (Some(0.0), Some(0.0)));
}

#[test]
fn c9_is_the_velocity_change_over_a_max_delta() {
    // 2.5 m/s², δ = 0.04 s: a_max δ = 0.1 m/s. Speed 4 → 6 m/s in one slot is a change of
    // 2 m/s, a relative violation (2 − 0.1)/0.1 = 19.
    let s = vehicle_scenario("2.0", None, &["max_acceleration_mps2 = 2.5"]);
    let steps: Vec<f64> = (0..50).map(|n| if n < 25 { 0.16 } else { 0.24 }).collect();
    let v = system::check(&s, &along_x(&steps), &zero_allocation(&s)).unwrap();
    assert!((v.c9.unwrap() - 19.0).abs() < 1e-9, "{v:?}");
    assert!((system::max_acceleration_mps2(&s, &along_x(&steps)) - 50.0).abs() < 1e-9);
    // A turn at constant speed changes the velocity too: 5 m/s east, then 5 m/s north is
    // ‖Δv‖ = 5√2.
    let mut turn = along_x(&[0.2; 25]);
    for i in 1..=25 {
        turn.push([5.0, 0.2 * i as f64]);
    }
    let v = system::check(&s, &turn, &zero_allocation(&s)).unwrap();
    let expected = (5.0 * 2f64.sqrt() - 0.1) / 0.1;
    assert!((v.c9.unwrap() - expected).abs() < 1e-9, "{v:?}");
}

#[test]
fn c10_bounds_the_first_and_last_velocities_by_half_a_max_delta() {
    // T = 4 s (the shortest for 10 m from rest to rest at 2.5 m/s²), δ = 0.08 s,
    // a_max δ = 0.2 m/s. At a constant 2.5 m/s each end is (2.5 − 0.1)/0.2 = 12 over.
    let s = vehicle_scenario("4.0", None, &REST_TO_REST);
    let line = along_x(&[0.2; 50]);
    let v = system::check(&s, &line, &zero_allocation(&s)).unwrap();
    assert!((v.c10.unwrap() - 12.0).abs() < 1e-9, "{v:?}");
    assert_eq!(v.c9, Some(0.0));
    // Only the end asked for counts: a start at rest and a fast end.
    let start_only = vehicle_scenario(
        "4.0",
        None,
        &["max_acceleration_mps2 = 2.5", "start_at_rest = true"],
    );
    let mut steps = vec![0.2; 50];
    steps[0] = 0.008; // 0.1 m/s = a_max δ/2 in the first slot
    steps[49] = 0.392; // keeps the end at 10 m
    let v = system::check(&start_only, &along_x(&steps), &zero_allocation(&s)).unwrap();
    assert!(v.c10.unwrap() < 1e-12, "{v:?}");
}

#[test]
fn the_discrete_trapezoid_at_the_reach_meets_c9_and_c10_exactly() {
    // The cap profile of `Dynamics::reach_m` flown straight: it reaches qF exactly at the
    // shortest T and holds C6, C7, C9, C10 to rounding.
    let s = vehicle_scenario("4.0", None, &REST_TO_REST);
    let d = s.airframe.dynamics;
    let steps: Vec<f64> = (0..s.slots)
        .map(|n| d.speed_cap_mps(n, s.slots, s.slot_s()).min(s.max_speed_mps) * s.slot_s())
        .collect();
    let q = along_x(&steps);
    let v = system::check(&s, &q, &zero_allocation(&s)).unwrap();
    for (i, x) in v.as_array().iter().enumerate() {
        if [5, 6, 8, 9].contains(&i) {
            assert!(*x < 1e-12, "C{} = {x}", i + 1);
        }
    }
    let a = system::max_acceleration_mps2(&s, &q);
    assert!((a - 2.5).abs() < 1e-9, "{a}");
}
