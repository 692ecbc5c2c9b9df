//! Every class of bad scenario gets an error naming the key and what was expected.

use mavplan::scenario::Scenario;

use mavplan::scenario::PAPER_TOML as PAPER;

/// The paper scenario with one line `key = …` replaced (or removed when `value` is None).
fn with(key: &str, value: Option<&str>) -> String {
    let mut found = false;
    let text: Vec<String> = PAPER
        .lines()
        .filter_map(|line| {
            let is_key = line.split('=').next().map(str::trim) == Some(key) && !found;
            if is_key {
                found = true;
                value.map(|v| format!("{key} = {v}"))
            } else {
                Some(line.to_string())
            }
        })
        .collect();
    assert!(found, "test bug: no key {key}");
    text.join("\n")
}

fn err(text: &str) -> String {
    Scenario::from_toml(text).unwrap_err().to_string()
}

#[test]
fn paper_scenario_loads_with_si_values() {
    let s = Scenario::from_toml(PAPER).unwrap();
    assert_eq!(s.user_count(), 4);
    assert_eq!(s.transmit_power_w, 1e7);
    assert!((s.gain_1m - 1e-5).abs() < 1e-20);
    assert_eq!(s.slot_s(), 0.04);
    assert_eq!(s.subslot_s(), 0.01);
    assert_eq!(s.origin.unwrap().alt_m, 584.0);
}

#[test]
fn unknown_key_is_named() {
    let e = err(&format!("{PAPER}\nspeed_of_light = 3e8\n"));
    assert!(e.contains("speed_of_light"), "{e}");
}

#[test]
fn missing_key_is_named() {
    let e = err(&with("bandwidth_hz", None));
    assert!(e.contains("missing field `bandwidth_hz`"), "{e}");
}

#[test]
fn wrong_type_is_named_with_its_line() {
    let e = err(&with("slots", Some("\"fifty\"")));
    assert!(e.contains("slots") && e.contains("line"), "{e}");
}

#[test]
fn out_of_range_values_name_the_key_and_expectation() {
    for (key, value, expected) in [
        ("altitude_m", "0.0", "length > 0"),
        ("duration_s", "-2.0", "duration > 0"),
        ("mass_kg", "0", "mass > 0"),
        ("bandwidth_hz", "-1", "bandwidth > 0"),
        ("noise_w", "0", "noise power > 0"),
        ("cycles_per_bit", "0", "cycle count > 0"),
        ("switched_capacitance", "-1e-28", "capacitance > 0"),
        ("slots", "1", ">= 2"),
        ("harvest_efficiency", "1.5", "0 < efficiency <= 1"),
        ("harvest_efficiency", "0.0", "0 < efficiency <= 1"),
        ("gain_1m_db", "nan", "finite"),
        ("transmit_power_dbm", "inf", "finite"),
        ("start_m", "[nan, 0.0]", "finite"),
        ("max_speed_mps", "0", "speed > 0"),
        ("tolerance_m", "0", "tolerance > 0"),
    ] {
        let e = err(&with(key, Some(value)));
        assert!(e.contains(&format!("`{key}`")), "{key}: {e}");
        assert!(e.contains(expected), "{key}: {e}");
    }
}

#[test]
fn bad_user_fields_name_the_user() {
    let e = err(&PAPER.replacen("bits = 4e6", "bits = -4e6", 1));
    assert!(e.contains("`users[1].bits`") && e.contains("> 0"), "{e}");
    let e = err(&PAPER.replacen("position_m = [10.0, 0.0]", "position_m = [inf, 0.0]", 1));
    assert!(e.contains("`users[3].position_m`"), "{e}");
    let e = err(&PAPER.replacen("lat_deg = -35.363261", "lat_deg = -95.0", 1));
    assert!(e.contains("`origin.lat_deg`"), "{e}");
}

#[test]
fn duplicate_user_names_are_rejected() {
    let e = err(&PAPER.replacen("name = \"user3\"", "name = \"user1\"", 1));
    assert!(
        e.contains("`users[2].name`") && e.contains("duplicate of users[0]"),
        "{e}"
    );
}

#[test]
fn impossible_flight_says_the_shortest_duration() {
    let e = err(&with("duration_s", Some("0.5")));
    assert!(e.contains("`duration_s` = 0.5"), "{e}");
    assert!(e.contains("at least 1.000000 s"), "{e}");
}

#[test]
fn unservable_workload_names_the_user() {
    let e = err(&PAPER.replacen("bits = 6e6", "bits = 6e12", 1));
    assert!(e.contains("`users[2].bits`") && e.contains("user3"), "{e}");
    assert!(e.contains("at most"), "{e}");
}

#[test]
fn with_duration_revalidates() {
    let s = Scenario::from_toml(PAPER).unwrap();
    assert_eq!(s.with_duration(3.0).unwrap().duration_s, 3.0);
    assert!(s.with_duration(0.9).is_err());
}
