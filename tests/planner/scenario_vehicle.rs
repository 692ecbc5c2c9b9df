//! The scenario's `[vehicle]` table: defaults, the rotary-wing parameters, and an error
//! naming the key for every bad one (including an end the acceleration limit cannot reach).

use mavplan::airframe::{Airframe, Dynamics, Propulsion, RotaryWing, G0_MPS2};
use mavplan::scenario::{Scenario, ScenarioError, PAPER_TOML as PAPER};

use super::vehicle_support;

/// Every rotary-wing key with a valid value.
const ROTARY_KEYS: [(&str, &str); 8] = [
    ("rotor_radius_m", "0.4"),
    ("rotor_disc_area_m2", "0.503"),
    ("blade_angular_velocity_radps", "300.0"),
    ("profile_drag_coefficient", "0.012"),
    ("rotor_solidity", "0.05"),
    ("fuselage_drag_ratio", "0.6"),
    ("air_density_kgpm3", "1.225"),
    ("induced_power_correction", "0.1"),
];

/// The paper scenario with a `[vehicle]` table of these lines.
fn with_vehicle(lines: &[&str]) -> String {
    vehicle_support::with_vehicle("2.0", None, lines)
}

fn load(text: &str) -> Scenario {
    Scenario::from_toml(text).unwrap_or_else(|e| panic!("{e}"))
}

fn err(text: &str) -> (ScenarioError, String) {
    let e = Scenario::from_toml(text).expect_err("the scenario must be rejected");
    let message = e.to_string();
    (e, message)
}

#[test]
fn without_a_vehicle_table_the_airframe_is_the_papers_unlimited() {
    let s = load(PAPER);
    assert_eq!(s.airframe, Airframe::default());
    assert_eq!(s.airframe.propulsion, Propulsion::Paper);
    assert!(!s.airframe.dynamics.limited());
    assert!(s.file().vehicle.is_none());
    // An empty table is the same vehicle.
    assert_eq!(load(&with_vehicle(&[])).airframe, Airframe::default());
}

#[test]
fn rotary_defaults_are_table_i_at_the_scenarios_weight() {
    let s = load(&with_vehicle(&["model = \"rotary\""]));
    let Propulsion::Rotary(r) = s.airframe.propulsion else {
        panic!("rotary expected, got {:?}", s.airframe.propulsion);
    };
    assert_eq!(r, RotaryWing::table_i(9.65 * G0_MPS2));
    assert_eq!(r.weight_n, s.mass_kg * 9.80665);
}

#[test]
fn every_rotary_key_is_read() {
    let lines: Vec<String> = std::iter::once("model = \"rotary\"".to_string())
        .chain(ROTARY_KEYS.iter().map(|(k, _)| format!("{k} = 2.0")))
        .collect();
    let lines: Vec<&str> = lines.iter().map(String::as_str).collect();
    let Propulsion::Rotary(r) = load(&with_vehicle(&lines)).airframe.propulsion else {
        panic!("rotary expected");
    };
    let expected = RotaryWing {
        rotor_radius_m: 2.0,
        rotor_disc_area_m2: 2.0,
        blade_angular_velocity_radps: 2.0,
        profile_drag_coefficient: 2.0,
        rotor_solidity: 2.0,
        fuselage_drag_ratio: 2.0,
        air_density_kgpm3: 2.0,
        induced_power_correction: 2.0,
        weight_n: 9.65 * G0_MPS2,
    };
    assert_eq!(r, expected);
}

#[test]
fn dynamics_keys_are_read_for_either_model() {
    for model in ["paper", "rotary"] {
        let s = load(&with_vehicle(&[
            &format!("model = \"{model}\""),
            "max_acceleration_mps2 = 20.0",
            "start_at_rest = true",
        ]));
        assert_eq!(
            s.airframe.dynamics,
            Dynamics {
                max_acceleration_mps2: Some(20.0),
                start_at_rest: true,
                ..Dynamics::default()
            },
            "{model}"
        );
        assert_eq!(s.airframe.propulsion.name(), model);
    }
}

#[test]
fn the_file_form_echoes_the_table_as_written() {
    let text = with_vehicle(&["model = \"rotary\"", "max_acceleration_mps2 = 30.0"]);
    let s = load(&text);
    let json = serde_json::to_value(s.file()).unwrap();
    // No defaults are filled in the echo: only the two keys written.
    let vehicle = json["vehicle"].as_object().unwrap();
    assert_eq!(vehicle.len(), 2, "{vehicle:?}");
    assert_eq!(vehicle["model"], "rotary");
    assert_eq!(vehicle["max_acceleration_mps2"], 30.0);
    // And the echo resolves to the same vehicle.
    let again = Scenario::from_file(serde_json::from_value(json).unwrap()).unwrap();
    assert_eq!(again.airframe, s.airframe);
    // Without the table the echo has no `vehicle` key.
    let paper = serde_json::to_value(load(PAPER).file()).unwrap();
    assert!(paper.get("vehicle").is_none());
}

#[test]
fn a_rotary_key_with_the_paper_model_is_named() {
    for (key, value) in ROTARY_KEYS {
        for model in [Some("model = \"paper\""), None] {
            let line = format!("{key} = {value}");
            let lines: Vec<&str> = model.into_iter().chain([line.as_str()]).collect();
            let (e, m) = err(&with_vehicle(&lines));
            assert!(matches!(e, ScenarioError::Vehicle(_)), "{key}: {e:?}");
            assert!(
                m.contains(&format!("`vehicle.{key}`")) && m.contains("\"paper\""),
                "{key}: {m}"
            );
        }
    }
}

#[test]
fn an_unknown_key_in_vehicle_is_named() {
    let (_, m) = err(&with_vehicle(&[
        "model = \"rotary\"",
        "rotor_radious_m = 0.4",
    ]));
    assert!(
        m.contains("rotor_radious_m") && m.contains("unknown field"),
        "{m}"
    );
    // The message lists the keys that exist.
    assert!(m.contains("rotor_radius_m"), "{m}");
}

#[test]
fn an_unknown_model_is_named() {
    let (e, m) = err(&with_vehicle(&["model = \"fixed-wing\""]));
    assert!(matches!(e, ScenarioError::Vehicle(_)), "{e:?}");
    assert!(
        m.contains("`vehicle.model` = \"fixed-wing\"") && m.contains("\"rotary\""),
        "{m}"
    );
}

#[test]
fn a_non_positive_value_is_named() {
    let keys = ROTARY_KEYS
        .iter()
        .map(|(k, _)| *k)
        .chain(["max_acceleration_mps2", "battery_wh"]);
    for key in keys {
        for bad in ["0.0", "-1.0", "nan", "inf"] {
            let line = format!("{key} = {bad}");
            let (e, m) = err(&with_vehicle(&["model = \"rotary\"", &line]));
            assert!(matches!(e, ScenarioError::Vehicle(_)), "{key}: {e:?}");
            assert!(
                m.contains(&format!("`vehicle.{key}`")) && m.contains("positive finite"),
                "{key} = {bad}: {m}"
            );
        }
    }
}

#[test]
fn rest_without_an_acceleration_limit_is_named() {
    for key in ["start_at_rest", "end_at_rest"] {
        let (e, m) = err(&with_vehicle(&[&format!("{key} = true")]));
        assert!(matches!(e, ScenarioError::Vehicle(_)), "{key}: {e:?}");
        assert!(
            m.contains(&format!("`vehicle.{key}` = true"))
                && m.contains("`vehicle.max_acceleration_mps2`"),
            "{key}: {m}"
        );
    }
    // `false` asks for nothing and needs no limit.
    load(&with_vehicle(&[
        "start_at_rest = false",
        "end_at_rest = false",
    ]));
}

#[test]
fn a_mistyped_vehicle_value_is_named() {
    let (_, m) = err(&with_vehicle(&["start_at_rest = \"yes\""]));
    assert!(m.contains("start_at_rest"), "{m}");
}

/// The paper's flight of 10 m in T = 2 s under a 2.5 m/s² limit with these rest lines.
fn limited_paper(rest: &[&str]) -> String {
    let mut lines = vec!["max_acceleration_mps2 = 2.5"];
    lines.extend_from_slice(rest);
    with_vehicle(&lines)
}

#[test]
fn an_unreachable_end_from_rest_to_rest_says_the_shortest_duration() {
    // From rest to rest at 2.5 m/s², 2 s reach a T²/4 = 2.5 m; 10 m need T ≥ 2√(d/a) = 4 s.
    let text = limited_paper(&["start_at_rest = true", "end_at_rest = true"]);
    let (e, m) = err(&text);
    let ScenarioError::UnreachableEnd {
        reach_m,
        shortest_s,
        ..
    } = e
    else {
        panic!("UnreachableEnd expected, got {e:?}");
    };
    assert!((reach_m - 2.5).abs() < 1e-12, "{m}");
    assert!((shortest_s - 4.0).abs() < 1e-9, "{m}");
    assert!(
        m.contains("`duration_s` = 2")
            && m.contains("from rest to rest")
            && m.contains("reaches at most 2.500000 m")
            && m.contains("at least 4.000000 s"),
        "{m}"
    );
    // The horizon the message gives is feasible.
    let at_4 = text.replacen("duration_s = 2.0", "duration_s = 4.0", 1);
    assert_eq!(load(&at_4).duration_s, 4.0);
}

#[test]
fn an_unreachable_end_from_rest_at_one_end_says_the_shortest_duration() {
    // One end at rest: a T²/2 on the slot clock, so 10 m need T ≥ √(2d/a) = 2√2 s.
    for rest in ["start_at_rest = true", "end_at_rest = true"] {
        let (e, m) = err(&limited_paper(&[rest]));
        let ScenarioError::UnreachableEnd { shortest_s, .. } = e else {
            panic!("{rest}: UnreachableEnd expected, got {e:?}");
        };
        assert!((shortest_s - 8f64.sqrt()).abs() < 1e-9, "{rest}: {m}");
        assert!(m.contains("at least 2.828427 s"), "{rest}: {m}");
    }
}

#[test]
fn without_rest_the_acceleration_limit_leaves_the_reach_at_vmax_t() {
    // C9 alone never shortens the reach: the constant speed ‖qF − q0‖/T meets it.
    assert_eq!(load(&limited_paper(&[])).duration_s, 2.0);
    // And the speed-limit error keeps its form.
    let (e, _) = err(&limited_paper(&[]).replacen("duration_s = 2.0", "duration_s = 0.5", 1));
    assert!(matches!(e, ScenarioError::ImpossibleFlight { .. }), "{e:?}");
}

#[test]
fn the_shortest_duration_accounts_for_the_speed_limit() {
    // At 20 m/s² from rest to rest the ramps are short and Vmax = 10 m/s binds: the
    // continuous bound would be d/Vmax + Vmax/a = 1.5 s; on the slot clock the shortest
    // T is where the discrete reach first covers 10 m, and just below it fails.
    let text = with_vehicle(&[
        "max_acceleration_mps2 = 20.0",
        "start_at_rest = true",
        "end_at_rest = true",
    ])
    .replacen("duration_s = 2.0", "duration_s = 1.0", 1);
    let (e, m) = err(&text);
    let ScenarioError::UnreachableEnd { shortest_s, .. } = e else {
        panic!("UnreachableEnd expected, got {e:?}");
    };
    assert!(shortest_s > 1.0 && shortest_s <= 1.5 + 1e-9, "{m}");
    let s = load(&text.replacen("duration_s = 1.0", "duration_s = 2.0", 1));
    assert!(s.with_duration(shortest_s).is_ok(), "{m}");
    assert!(s.with_duration(shortest_s * (1.0 - 1e-9)).is_err(), "{m}");
}

#[test]
fn a_battery_resolves_with_the_default_reserve_and_the_reserve_given() {
    let s = load(&with_vehicle(&["model = \"rotary\"", "battery_wh = 1e4"]));
    let b = s.airframe.battery.expect("a battery");
    assert_eq!((b.capacity_wh, b.reserve_fraction), (1e4, 0.2));
    assert!((b.usable_wh() - 8e3).abs() < 1e-9);
    for reserve in [0.0, 0.5, 0.999] {
        let line = format!("reserve_fraction = {reserve}");
        let s = load(&with_vehicle(&[
            "model = \"rotary\"",
            "battery_wh = 1e4",
            &line,
        ]));
        assert_eq!(s.airframe.battery.unwrap().reserve_fraction, reserve);
    }
    // Without the keys there is no battery, and the echo has no battery key.
    let s = load(&with_vehicle(&["model = \"rotary\""]));
    assert_eq!(s.airframe.battery, None);
    let json = serde_json::to_value(s.file()).unwrap();
    assert!(json["vehicle"].get("battery_wh").is_none());
}

#[test]
fn a_battery_with_the_paper_model_is_refused_saying_why() {
    for model in [Some("model = \"paper\""), None] {
        let lines: Vec<&str> = model.into_iter().chain(["battery_wh = 100.0"]).collect();
        let (e, m) = err(&with_vehicle(&lines));
        assert!(matches!(e, ScenarioError::Vehicle(_)), "{e:?}");
        assert!(
            m.contains("`vehicle.battery_wh`") && m.contains("J·s") && m.contains("rotary"),
            "{m}"
        );
    }
}

#[test]
fn a_reserve_outside_zero_to_one_or_without_a_battery_is_named() {
    for bad in ["1.0", "1.5", "-0.1", "nan"] {
        let line = format!("reserve_fraction = {bad}");
        let (e, m) = err(&with_vehicle(&[
            "model = \"rotary\"",
            "battery_wh = 100.0",
            &line,
        ]));
        assert!(matches!(e, ScenarioError::Vehicle(_)), "{bad}: {e:?}");
        assert!(
            m.contains("`vehicle.reserve_fraction`") && m.contains("[0, 1)"),
            "{bad}: {m}"
        );
    }
    let (e, m) = err(&with_vehicle(&[
        "model = \"rotary\"",
        "reserve_fraction = 0.2",
    ]));
    assert!(matches!(e, ScenarioError::Vehicle(_)), "{e:?}");
    assert!(m.contains("needs `vehicle.battery_wh`"), "{m}");
}

#[test]
fn a_horizon_longer_than_the_battery_can_hover_is_refused_at_load() {
    // Table I's 20 N quadrotor: least power P(10) = 126.02 W within Vmax = 10 m/s; 2 s of
    // it is 0.07001 Wh. A 0.087 Wh battery at 20% reserve holds 0.0696 Wh: refused; 0.088
    // holds 0.0704 Wh: loads.
    let lines = |wh: &'static str| ["model = \"rotary\"", wh];
    let text = vehicle_support::with_vehicle(
        "2.0",
        Some(vehicle_support::TABLE_I_MASS_KG),
        &lines("battery_wh = 0.087"),
    );
    let (e, m) = err(&text);
    assert!(matches!(e, ScenarioError::Battery(_)), "{e:?}");
    assert!(
        m.contains("`duration_s` = 2") && m.contains("no plan longer than 1.98"),
        "{m}"
    );
    let text = vehicle_support::with_vehicle(
        "2.0",
        Some(vehicle_support::TABLE_I_MASS_KG),
        &lines("battery_wh = 0.088"),
    );
    load(&text);
}
