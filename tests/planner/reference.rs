//! The system model and checker against independently computed reference plans
//! (tests/data/reference, copied from the team's shared reproduction in CVXPY + Clarabel).

use mavplan::scenario::Scenario;
use mavplan::system::{self, Allocation};
use serde_json::Value;

const TIMES: [&str; 6] = ["2.0", "2.2", "2.4", "2.6", "2.8", "3.0"];
const PLANS: [&str; 4] = [
    "scheme1_line",
    "scheme2_semicircle_toward",
    "alg1_from_semicircle",
    "joint_sca_from_line",
];

fn load(t: &str) -> (Scenario, Value) {
    let base = Scenario::paper();
    let s = base.with_duration(t.parse().unwrap()).unwrap();
    let path = format!(
        "{}/tests/data/reference/paper_T{t}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    (s, v)
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|row| {
            row.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn plan(v: &Value) -> (Vec<[f64; 2]>, Allocation) {
    let q = matrix(&v["q"]).into_iter().map(|p| [p[0], p[1]]).collect();
    let alloc = Allocation {
        offload_bits: matrix(&v["l_bits"]),
        user_cpu_hz: matrix(&v["fk_Hz"]),
        uav_cpu_hz: v["fu_Hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect(),
    };
    (q, alloc)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn paper_toml_matches_the_reference_scenario() {
    for t in TIMES {
        let (s, v) = load(t);
        let r = &v["scenario"];
        let f = |k: &str| r[k].as_f64().unwrap();
        assert_eq!(s.altitude_m, f("H"));
        assert_eq!(s.duration_s, f("T"));
        assert_eq!(s.slots as f64, f("N"));
        assert!(rel(s.gain_1m, f("beta0")) < 1e-15);
        assert!(rel(s.transmit_power_w, f("Pu")) < 1e-15);
        assert_eq!(s.mass_kg, f("W"));
        assert_eq!(s.switched_capacitance, f("gamma_c"));
        for (u, b) in s.users.iter().zip(r["R_bits"].as_array().unwrap()) {
            assert_eq!(u.bits, b.as_f64().unwrap());
        }
    }
}

#[test]
fn every_reference_plan_passes_the_checker() {
    for t in TIMES {
        let (s, v) = load(t);
        for name in PLANS {
            let (q, alloc) = plan(&v["plans"][name]);
            let viol = system::check(&s, &q, &alloc).unwrap();
            assert!(viol.max() < 1e-6, "T={t} {name}: {viol:?}");
        }
    }
}

#[test]
fn energies_agree_with_the_reference_to_1e9() {
    for t in TIMES {
        let (s, v) = load(t);
        for name in PLANS {
            let p = &v["plans"][name];
            let (q, alloc) = plan(p);
            let e = system::energies(&s, &q, &alloc);
            for (got, key) in [
                (e.propulsion, "propulsion"),
                (e.uav_computing, "uav_computing"),
                (e.objective, "total"),
            ] {
                let want = p[key].as_f64().unwrap();
                assert!(rel(got, want) < 1e-9, "T={t} {name} {key}: {got} vs {want}");
            }
            assert_eq!(e.radiated, s.duration_s * 1e7);
        }
    }
}

#[test]
fn checker_catches_perturbed_plans() {
    let (s, v) = load("2.0");
    let (q, alloc) = plan(&v["plans"]["joint_sca_from_line"]);
    // C1: drop 1% of user 3's local computing.
    let mut a = alloc.clone();
    for f in &mut a.user_cpu_hz[2] {
        *f *= 0.99;
    }
    assert!(system::check(&s, &q, &a).unwrap().c1 > 1e-4);
    // C2: move the UAV far away: users cannot harvest what they spend.
    let far: Vec<[f64; 2]> = q.iter().map(|p| [p[0] + 500.0, p[1]]).collect();
    let viol = system::check(&s, &far, &alloc).unwrap();
    assert!(viol.c2 > 1.0 && viol.c7 > 1.0, "{viol:?}");
    // C3: the UAV computes before anything was offloaded.
    let mut a = alloc.clone();
    a.uav_cpu_hz[1] += 1e12;
    assert!(system::check(&s, &q, &a).unwrap().c3 > 1e-3);
    // C4/C5: bits offloaded in the last slot, UAV computing in the first.
    let mut a = alloc.clone();
    a.offload_bits[0][s.slots - 1] = 1e4;
    a.uav_cpu_hz[0] = 1e9;
    let viol = system::check(&s, &q, &a).unwrap();
    assert!(viol.c5 > 1e-3, "{viol:?}");
    // C6: a jump longer than Vmax·δ.
    let mut jumpy = q.clone();
    jumpy[10][1] += 1.0;
    assert!(system::check(&s, &jumpy, &alloc).unwrap().c6 > 0.1);
    // C8: negative offload (and NaN is an infinite violation).
    let mut a = alloc.clone();
    a.offload_bits[1][3] = -1e3;
    assert!(system::check(&s, &q, &a).unwrap().c8 > 1e-4);
    a.offload_bits[1][3] = f64::NAN;
    assert!(system::check(&s, &q, &a).unwrap().max().is_infinite());
    // Shapes: a short trajectory is an error naming the field.
    let err = system::check(&s, &q[..10], &alloc).unwrap_err();
    assert!(err.to_string().contains("trajectory"));
}
