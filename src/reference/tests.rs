//! The B-spline reference: its ends, its offset from the plan's points, and its speed and
//! acceleration within the plan's limits (property tests on random plans).
use super::*;
use crate::plane::{dist, norm};
use proptest::prelude::*;

/// A random plan of `2 · half` slots from rest to rest within speed `v_max` and
/// acceleration `a_max` (C6, C9, C10): a random walk of the velocity from rest, each
/// step in a disk of `a δ` and projected on the speed disk (which moves it no farther),
/// flown out and mirrored back, so the last slots brake as the first accelerate.
fn plan_within(steps: &[(f64, f64)], slot_s: f64, v_max: f64, a_max: f64) -> Vec<[f64; 2]> {
    let mut v = Vec::new();
    let mut last = [0.0, 0.0];
    for (i, &(r, heading)) in steps.iter().enumerate() {
        // The first slot averages at most a δ/2 from rest (C10).
        let reach = if i == 0 { 0.5 } else { 1.0 } * a_max * slot_s * r;
        let next = [
            last[0] + reach * heading.cos(),
            last[1] + reach * heading.sin(),
        ];
        let speed = norm(next);
        last = if speed > v_max {
            next.map(|c| c * v_max / speed)
        } else {
            next
        };
        v.push(last);
    }
    let mirrored: Vec<[f64; 2]> = v.iter().rev().copied().collect();
    v.extend(mirrored);
    let mut q = vec![[0.0, 0.0]];
    for w in &v {
        let p = q[q.len() - 1];
        q.push([p[0] + w[0] * slot_s, p[1] + w[1] * slot_s]);
    }
    q
}

fn samples(r: &Reference) -> impl Iterator<Item = State> + '_ {
    let (lo, hi) = r.domain_s();
    (0..=2000).filter_map(move |i| r.at(lo + (hi - lo) * i as f64 / 2000.0))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Within C6, C9, C10 at the margined limits m·Vmax and m·a_max, the reference's
    /// speed and acceleration stay within them everywhere, it misses each point by at
    /// most m·a_max·δ²/6, and it is at rest at q0 at −δ and at qF at T + δ.
    #[test]
    fn the_reference_stays_within_the_plans_limits(
        steps in prop::collection::vec((0.0f64..=1.0, 0.0f64..6.3), 1..20),
        slot_s in 0.2f64..1.5,
        margin in 0.5f64..=1.0,
    ) {
        let (v_max, a_max) = (margin * 10.0, margin * 2.5);
        let q = plan_within(&steps, slot_s, v_max, a_max);
        let r = Reference::new(Timed { points_m: &q, slot_s }, true, true);
        let tol = 1e-9;
        for st in samples(&r) {
            prop_assert!(norm(st.velocity_mps) <= v_max * (1.0 + tol) + tol);
            prop_assert!(norm(st.acceleration_mps2) <= a_max * (1.0 + tol) + tol);
        }
        let bound = knot_offset_bound_m(a_max, slot_s);
        for (n, p) in q.iter().enumerate() {
            let at = r.at(n as f64 * slot_s).expect("a knot is in the domain").position_m;
            prop_assert!(dist(at, *p) <= bound * (1.0 + tol) + 1e-12, "{n}: {} > {bound}", dist(at, *p));
        }
        let (lo, hi) = r.domain_s();
        let (first, last) = (r.at(lo).expect("start"), r.at(hi).expect("end"));
        prop_assert!(dist(first.position_m, q[0]) < 1e-9 && norm(first.velocity_mps) < 1e-9);
        let end = q[q.len() - 1];
        prop_assert!(dist(last.position_m, end) < 1e-9 && norm(last.velocity_mps) < 1e-9);
    }

    /// For any plan, the offset at knot n is exactly δ (v[n] − v[n−1])/6, and an end not
    /// at rest is passed exactly at its time, at its slot's velocity.
    #[test]
    fn the_offset_is_a_sixth_of_the_velocity_change(
        points in prop::collection::vec((-50.0f64..50.0, -50.0f64..50.0), 3..12),
        slot_s in 0.2f64..1.5,
    ) {
        let q: Vec<[f64; 2]> = points.iter().map(|&(x, y)| [x, y]).collect();
        let r = Reference::new(Timed { points_m: &q, slot_s }, false, false);
        let v = |n: usize| sub(q[n + 1], q[n]).map(|c| c / slot_s);
        for (n, p) in q.iter().enumerate().take(q.len() - 1).skip(1) {
            let at = r.at(n as f64 * slot_s).expect("knot").position_m;
            let expected = [0, 1].map(|c| p[c] + slot_s * (v(n)[c] - v(n - 1)[c]) / 6.0);
            prop_assert!(dist(at, expected) < 1e-9, "{n}");
        }
        let n = q.len() - 1;
        let start = r.at(0.0).expect("start");
        prop_assert!(dist(start.position_m, q[0]) < 1e-9);
        prop_assert!(dist(start.velocity_mps, v(0)) < 1e-9);
        let end = r.at(n as f64 * slot_s).expect("end");
        prop_assert!(dist(end.position_m, q[n]) < 1e-9);
        prop_assert!(dist(end.velocity_mps, v(n - 1)) < 1e-9);
    }
}

#[test]
fn outside_its_domain_it_has_no_state() {
    let q = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
    let r = Reference::new(
        Timed {
            points_m: &q,
            slot_s: 0.5,
        },
        true,
        true,
    );
    assert_eq!(r.domain_s(), (-0.5, 1.5));
    assert!(r.at(-0.5000001).is_none() && r.at(1.5000001).is_none() && r.at(f64::NAN).is_none());
    assert!(r.at(-0.5).is_some() && r.at(1.5).is_some());
}
