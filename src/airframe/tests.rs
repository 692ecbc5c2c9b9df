//! The rotary-wing model's figures, the reach under C9 and C10, and the table's defaults.
use super::*;

/// Table I at W = 20 N (mass 2.0394324 kg).
fn table_i_20n() -> RotaryWing {
    RotaryWing::table_i(2.0394324 * G0_MPS2)
}

fn close(found: f64, expected: f64, tol: f64) {
    assert!(
        (found - expected).abs() <= tol,
        "found {found}, expected {expected} ± {tol}"
    );
}

#[test]
fn derived_quantities_match_the_hand_computed_values() {
    let r = table_i_20n();
    close(r.weight_n, 20.0, 1e-6);
    close(r.blade_profile_w(), 79.856, 5e-4);
    close(r.induced_w(), 88.628, 5e-4);
    close(r.tip_speed_mps(), 120.0, 1e-12);
    close(r.mean_induced_velocity_mps(), 4.029, 5e-4);
}

#[test]
fn power_matches_the_hand_computed_values() {
    let r = table_i_20n();
    close(r.power_w(0.0), 168.48, 5e-3);
    close(r.power_w(1.0), 167.16, 5e-3);
    close(r.power_w(10.0), 126.02, 5e-3);
    let (v, p) = r.min_power(f64::INFINITY);
    close(v, 10.21, 5e-3);
    close(p, 125.99, 5e-3);
    // A lower speed limit moves the minimum to the limit (P falls up to 10.21 m/s).
    let (v, p) = r.min_power(5.0);
    close(v, 5.0, 1e-9);
    close(p, r.power_w(5.0), 1e-12);
}

#[test]
fn induced_factor_is_the_printed_formula() {
    let r = table_i_20n();
    let v0 = r.mean_induced_velocity_mps();
    for v in [0.0f64, 0.5, 3.0, 10.0, 30.0] {
        let printed =
            ((1.0 + v.powi(4) / (4.0 * v0.powi(4))).sqrt() - v * v / (2.0 * v0 * v0)).sqrt();
        close(r.induced_factor(v), printed, 1e-9);
    }
    assert_eq!(r.induced_factor(0.0), 1.0);
}

#[test]
fn reach_from_rest_to_rest_is_a_t_squared_over_four() {
    let d = Dynamics::rest_to_rest(2.5);
    // The example: 2 s at 2.5 m/s² reach 2.5 m; the paper's 10 m needs 4 s.
    close(d.reach_m(2.0, 50, 10.0), 2.5, 1e-12);
    close(d.shortest_duration_s(10.0, 50, 10.0), 4.0, 1e-9);
    // One end at rest: a T²/2.
    let one = Dynamics {
        end_at_rest: false,
        ..d
    };
    close(one.reach_m(2.0, 50, 10.0), 5.0, 1e-12);
    // Without rest the limit does not shorten the reach: Vmax T.
    let none = Dynamics {
        start_at_rest: false,
        end_at_rest: false,
        ..d
    };
    close(none.reach_m(2.0, 50, 10.0), 20.0, 1e-12);
}

#[test]
fn reach_is_capped_by_the_speed_limit() {
    let d = Dynamics::rest_to_rest(1.0);
    // 1 s slots, a δ = 1: caps 0.5, 1.5, 2.5, … capped at Vmax = 2 → 0.5 + 1.5 + 2·6 +
    // 1.5 + 0.5 over 10 slots.
    close(d.reach_m(10.0, 10, 2.0), 16.0, 1e-12);
    close(d.shortest_duration_s(16.0, 10, 2.0), 10.0, 1e-9);
}

#[test]
fn defaults_resolve_to_the_paper_model_without_limits() {
    let a = VehicleFile::default().resolve(9.65).unwrap();
    assert_eq!(a, Airframe::default());
    let rotary = VehicleFile {
        model: Some("rotary".into()),
        rotor_radius_m: Some(0.3),
        ..VehicleFile::default()
    };
    let Propulsion::Rotary(r) = rotary.resolve(2.0394324).unwrap().propulsion else {
        panic!("rotary model expected");
    };
    assert_eq!(
        r,
        RotaryWing {
            rotor_radius_m: 0.3,
            ..RotaryWing::table_i(2.0394324 * G0_MPS2)
        }
    );
}
