//! The flight's energy record against the flying mock's battery, through each way a
//! vehicle reports consumption: BATTERY_STATUS `energy_consumed` (hJ, ArduPilot),
//! `current_consumed` (mAh) with the voltage (PX4, or ArduPilot without the energy
//! field), and SYS_STATUS current (cA) and voltage (mV) alone.

use super::flying::{fly, Faults, Run};
use crate::airframe::RotaryWing;
use crate::fly::energy::Source;
use crate::fly::flight::How;
use crate::mission::Autopilot;
use crate::mock::sim_vehicle::{BatteryConfig, Reported};

const FIELD_ROTARY_PLAN: &str = include_str!("../../missions/field-rotary/plan.json");

fn run(autopilot: Autopilot, reported: Reported) -> Run {
    Run {
        autopilot,
        faults: Faults {
            battery: BatteryConfig {
                reported,
                ..BatteryConfig::default()
            },
            ..Faults::default()
        },
        ..Run::new(How::Follow, Faults::default())
    }
}

/// Each source measures what the mock's battery gave from time zero to T, within its
/// units' resolution: 1 hJ; 1 mAh (3.6 C, about 60 J at 16.8 V) at each end; and the
/// trapezoid over half-second reports of a power that changes smoothly.
#[test]
fn every_source_measures_the_mocks_battery_in_its_units() {
    for (autopilot, reported, source, tolerance_j) in [
        (
            Autopilot::ArduPilot,
            Reported::AsAutopilot,
            Source::EnergyConsumed,
            200.0,
        ),
        (
            Autopilot::ArduPilot,
            Reported::NoEnergy,
            Source::CurrentConsumed,
            130.0,
        ),
        (
            Autopilot::Px4,
            Reported::AsAutopilot,
            Source::CurrentConsumed,
            130.0,
        ),
        (
            Autopilot::ArduPilot,
            Reported::SysStatusOnly,
            Source::SysStatus,
            100.0,
        ),
    ] {
        let flown = fly(run(autopilot, reported));
        assert_eq!(flown.outcome, Ok(()), "{autopilot:?} {reported:?}");
        let e = flown.energy;
        assert_eq!(e.source, Some(source), "{autopilot:?} {reported:?}");
        let (consumed, truth) = (e.consumed_wh.unwrap(), flown.truth_wh.unwrap());
        assert!(
            (consumed - truth).abs() * 3600.0 <= tolerance_j,
            "{autopilot:?} {reported:?}: {consumed} Wh, truly {truth} Wh"
        );
        // The field plan is the paper model's: no prediction in joules to compare with.
        assert_eq!(e.plan_wh, None);
        assert!(consumed > 1.0, "{consumed} Wh");
    }
}

/// A vehicle that is the planner's model (Table I at the plan's 20 N) and follows the
/// rotary plan draws what the plan predicts, within the few per cent the climb, the
/// run-up's hover and the tracking error add or take.
#[test]
fn following_the_rotary_plan_draws_what_the_plan_predicts() {
    let flown = fly(Run {
        plan: FIELD_ROTARY_PLAN,
        ..run(Autopilot::ArduPilot, Reported::AsAutopilot)
    });
    let e = flown.energy;
    let (consumed, plan) = (e.consumed_wh.unwrap(), e.plan_wh.unwrap());
    assert!(
        (consumed / plan - 1.0).abs() < 0.05,
        "{consumed} Wh against the plan's {plan} Wh ({:?})",
        flown.said
    );
    assert!(
        !flown.said.iter().any(|s| s.contains("more than the plan")),
        "{:?}",
        flown.said
    );
}

/// A vehicle half again as heavy as the plan's (30 N against 20 N: a third more hover
/// power) runs ahead of the plan's energy, and the flight says so once.
#[test]
fn a_heavier_vehicle_is_warned_of_running_ahead_of_the_plan() {
    let mut flown_run = run(Autopilot::ArduPilot, Reported::AsAutopilot);
    flown_run.plan = FIELD_ROTARY_PLAN;
    flown_run.faults.battery.rotary = RotaryWing::table_i(30.0);
    let flown = fly(flown_run);
    let warnings: Vec<&String> = flown
        .said
        .iter()
        .filter(|s| s.contains("more than the plan"))
        .collect();
    assert_eq!(warnings.len(), 1, "{:?}", flown.said);
    let e = flown.energy;
    assert!(e.consumed_wh.unwrap() > 1.2 * e.plan_wh.unwrap(), "{e:?}");
}
