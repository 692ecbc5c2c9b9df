//! Protocol core tests on a fake clock: client against server over an in-memory link,
//! and property tests of the client alone against arbitrary traffic.

use std::time::{Duration, Instant};

use mavlink::dialects::common::{
    MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA, MISSION_COUNT_DATA,
    MISSION_REQUEST_INT_DATA,
};
use mavlink::MavlinkVersion;
use proptest::prelude::*;

use crate::link::client::{Client, Downloaded, Operation, Upload, Uploaded};
use crate::mission::Autopilot;
use crate::mock::faults::Faults;
use crate::mock::server::Config;
use crate::pairs::sim::{mission, Sim, GCS, VEHICLE};
use crate::wire::protocol::{ProtoError, Settings};
use crate::wire::spelling::{compare, prepare};

const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;

/// The `n`-item test mission as the autopilot of `config` takes it.
fn sent(n: u16, config: &Config) -> crate::mission::Mission {
    prepare(
        &mission(n),
        Autopilot::ArduPilot,
        None,
        Some(config.autopilot),
    )
    .expect("valid")
}

/// What the autopilot of `config` holds compares equal to the `n`-item test mission as
/// it was sent to it.
fn holds(sim: &Sim<Upload>, n: u16, config: &Config) -> bool {
    let held = sim.server.mission(MISSION);
    compare(&sent(n, config), &held, Some(config.autopilot)).is_ok()
}

fn upload_sim(n: u16, config: Config, faults: Faults, settings: Settings) -> Sim<Upload> {
    let now = Instant::now();
    let client = Client::upload(
        GCS,
        VEHICLE,
        &sent(n, &config),
        settings,
        MavlinkVersion::V2,
        now,
    )
    .expect("fits");
    Sim::new(client, config, faults, now)
}

fn px4() -> Config {
    Config {
        autopilot: Autopilot::Px4,
        ..Config::default()
    }
}

#[test]
fn uploads_verify_against_both_autopilots_without_loss() {
    for n in [1, 10, 100, 1000] {
        let mut sim = upload_sim(n, Config::default(), Faults::default(), Settings::default());
        let outcome = sim.run(1_000_000);
        assert_eq!(outcome, Some(Ok(Uploaded::Accepted { opaque_id: None })));
        let held = sim.server.mission(MISSION);
        compare(&mission(n), &held, Some(Autopilot::ArduPilot)).unwrap();
    }
    let px4_sent = prepare(
        &mission(50),
        Autopilot::ArduPilot,
        None,
        Some(Autopilot::Px4),
    )
    .unwrap();
    let now = Instant::now();
    let client = Client::upload(
        GCS,
        VEHICLE,
        &px4_sent,
        Settings::default(),
        MavlinkVersion::V2,
        now,
    )
    .unwrap();
    let mut sim = Sim::new(client, px4(), Faults::default(), now);
    let Some(Ok(Uploaded::Accepted {
        opaque_id: Some(id),
    })) = sim.run(1_000_000)
    else {
        panic!("PX4 upload must succeed with a plan id");
    };
    assert_eq!(
        id,
        crate::mock::server::plan_id(&sim.server.mission(MISSION))
    );
    compare(
        &px4_sent,
        &sim.server.mission(MISSION),
        Some(Autopilot::Px4),
    )
    .unwrap();
}

#[test]
fn empty_mission_upload_clears() {
    let mut sim = upload_sim(0, Config::default(), Faults::default(), Settings::default());
    assert_eq!(
        sim.run(1000),
        Some(Ok(Uploaded::Accepted { opaque_id: None }))
    );
}

/// The settings the 40%-loss cases use: more retries, since six timeouts in a row without
/// progress are not rare when 64% of round trips fail.
pub fn lossy_settings() -> Settings {
    Settings {
        retries: 10,
        ..Settings::default()
    }
}

#[test]
fn lossy_links_complete_or_say_unknown_only_when_an_ack_was_lost() {
    for (loss, settings) in [(0.2, Settings::default()), (0.4, lossy_settings())] {
        for seed in 1..=20 {
            for config in [Config::default(), px4()] {
                let faults = Faults {
                    loss,
                    duplicate: 0.1,
                    reorder: 0.1,
                    delay: Duration::from_millis(5),
                    seed,
                };
                let mut sim = upload_sim(100, config.clone(), faults, settings);
                let outcome = sim.run(2_000_000).expect("bounded");
                match outcome {
                    Ok(Uploaded::Accepted { .. }) => assert!(holds(&sim, 100, &config)),
                    Ok(Uploaded::Unknown(_)) => assert!(sim.dropped_ack, "seed {seed}"),
                    other => panic!("loss {loss} seed {seed} {:?}: {other:?}", config.autopilot),
                }
            }
        }
    }
}

#[test]
fn nack_mid_transfer_is_its_mapped_error_at_the_item() {
    let config = Config {
        nack_at: Some((50, MavMissionResult::MAV_MISSION_INVALID_PARAM1)),
        ..Config::default()
    };
    let mut sim = upload_sim(100, config, Faults::default(), Settings::default());
    assert_eq!(
        sim.run(100_000),
        Some(Err(ProtoError::InvalidParam1 { at: Some(50) }))
    );
    // ArduPilot wrote items 0..50 in place: the vehicle now holds a mix.
    assert!(!sim.server.is_receiving());
}

#[test]
fn no_space_answers_the_count() {
    let config = Config {
        capacity: Some(10),
        ..Config::default()
    };
    let mut sim = upload_sim(11, config, Faults::default(), Settings::default());
    assert_eq!(sim.run(1000), Some(Err(ProtoError::NoSpace { at: None })));
}

#[test]
fn silent_autopilot_times_out_within_the_configured_bound() {
    let config = Config {
        silent: true,
        ..Config::default()
    };
    let settings = Settings {
        timeout: Duration::from_millis(200),
        retries: 3,
        ..Settings::default()
    };
    let mut sim = upload_sim(10, config, Faults::default(), settings);
    let start = sim.now;
    let outcome = sim.run(100_000);
    assert!(
        matches!(outcome, Some(Err(ProtoError::Timeout { tries: 4, .. }))),
        "{outcome:?}"
    );
    assert_eq!(sim.now - start, settings.give_up_after());
}

#[test]
fn lost_final_ack_is_unknown_on_ardupilot_and_reacked_by_px4() {
    let mut sim = upload_sim(
        20,
        Config::default(),
        Faults::default(),
        Settings::default(),
    );
    sim.drop_ack = Some(1);
    assert!(matches!(sim.run(100_000), Some(Ok(Uploaded::Unknown(_)))));
    // The vehicle does hold it: a download settles it.
    assert!(holds(&sim, 20, &Config::default()));

    let mut sim = upload_sim(20, px4(), Faults::default(), Settings::default());
    sim.drop_ack = Some(1);
    assert!(matches!(
        sim.run(100_000),
        Some(Ok(Uploaded::Accepted { opaque_id: Some(_) }))
    ));
}

#[test]
fn request_only_mode_still_works() {
    let settings = Settings {
        window_items: 0,
        ..Settings::default()
    };
    let mut sim = upload_sim(30, Config::default(), Faults::default(), settings);
    assert!(matches!(
        sim.run(100_000),
        Some(Ok(Uploaded::Accepted { .. }))
    ));
}

#[test]
fn download_clear_and_set_current_against_the_server() {
    let mut sim = upload_sim(
        12,
        Config::default(),
        Faults::default(),
        Settings::default(),
    );
    sim.run(100_000);
    let now = sim.now;
    let lossy = |seed| Faults {
        loss: 0.2,
        delay: Duration::from_millis(3),
        seed,
        ..Faults::default()
    };
    let mut down = Sim::new(
        Client::download(
            GCS,
            VEHICLE,
            MISSION,
            Some(Autopilot::ArduPilot),
            Settings::default(),
            now,
        ),
        Config::default(),
        lossy(3),
        now,
    );
    down.server = sim.server.clone();
    let Some(Ok(Downloaded { items, opaque_id })) = down.run(100_000) else {
        panic!("download");
    };
    assert_eq!(opaque_id, None);
    assert_eq!(items, sim.server.mission(MISSION));

    let mut set = Sim::new(
        Client::set_current(GCS, VEHICLE, 5, Settings::default(), now),
        Config::default(),
        Faults::default(),
        now,
    );
    set.server = sim.server.clone();
    assert_eq!(set.run(10_000), Some(Ok(5)));
    let mut bad = Sim::new(
        Client::set_current(GCS, VEHICLE, 500, Settings::default(), now),
        Config::default(),
        Faults::default(),
        now,
    );
    bad.server = sim.server.clone();
    assert!(matches!(
        bad.run(10_000),
        Some(Err(ProtoError::CommandRejected { .. }))
    ));

    let mut clear = Sim::new(
        Client::clear(GCS, VEHICLE, MISSION, Settings::default(), now),
        Config::default(),
        lossy(5),
        now,
    );
    clear.server = sim.server.clone();
    assert_eq!(clear.run(10_000), Some(Ok(())));
    assert_eq!(clear.server.mission(MISSION).len(), 1, "home only");
}

#[test]
fn set_current_falls_back_to_mission_set_current() {
    use mavlink::dialects::common::{MavCmd, MavResult, COMMAND_ACK_DATA, MISSION_CURRENT_DATA};
    let now = Instant::now();
    let mut client = Client::set_current(GCS, VEHICLE, 3, Settings::default(), now);
    assert!(matches!(
        client.poll_transmit(),
        Some(MavMessage::COMMAND_LONG(c)) if c.command == MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT && c.param1 == 3.0
    ));
    let unsupported = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command: MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
        result: MavResult::MAV_RESULT_UNSUPPORTED,
        progress: 0,
        result_param2: 0,
        target_system: GCS.system,
        target_component: GCS.component,
    });
    client.handle_message(VEHICLE, &unsupported, now);
    #[allow(deprecated)]
    let fallback = matches!(
        client.poll_transmit(),
        Some(MavMessage::MISSION_SET_CURRENT(m)) if m.seq == 3
    );
    assert!(fallback);
    let current = |seq| {
        MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
            seq,
            ..MISSION_CURRENT_DATA::DEFAULT
        })
    };
    client.handle_message(VEHICLE, &current(0), now);
    assert!(client.outcome().is_none(), "not yet the wanted item");
    client.handle_message(VEHICLE, &current(3), now);
    assert_eq!(client.outcome(), Some(&Ok(3)));
}

/// A client that has sent its MISSION_COUNT for an `n`-item mission.
fn started_upload(n: u16) -> (Client<Upload>, Instant) {
    let now = Instant::now();
    let mut client = Client::upload(
        GCS,
        VEHICLE,
        &mission(n),
        Settings::default(),
        MavlinkVersion::V2,
        now,
    )
    .expect("fits");
    while client.poll_transmit().is_some() {}
    (client, now)
}

#[test]
fn traffic_from_other_systems_changes_nothing() {
    let (mut client, now) = started_upload(5);
    let rogue = crate::wire::protocol::Peer {
        system: 42,
        component: 1,
    };
    let accepted = MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: GCS.system,
        target_component: GCS.component,
        mavtype: MavMissionResult::MAV_MISSION_ACCEPTED,
        mission_type: MISSION,
        opaque_id: 0,
    });
    let request = MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 0,
        target_system: GCS.system,
        target_component: GCS.component,
        mission_type: MISSION,
    });
    client.handle_message(rogue, &request, now);
    client.handle_message(rogue, &accepted, now);
    assert!(client.poll_transmit().is_none());
    assert!(client.outcome().is_none());
    // Addressed to another ground station: ignored too.
    let mut elsewhere = request.clone();
    if let MavMessage::MISSION_REQUEST_INT(r) = &mut elsewhere {
        r.target_system = 200;
    }
    client.handle_message(VEHICLE, &elsewhere, now);
    assert!(client.poll_transmit().is_none());
}

#[test]
fn mission_is_checked_before_the_first_byte() {
    let mut items = mission(3).into_items();
    items[1].x = 950_000_000;
    let bad = crate::mission::Mission::new(items).unwrap();
    let err = Client::upload(
        GCS,
        VEHICLE,
        &bad,
        Settings::default(),
        MavlinkVersion::V2,
        Instant::now(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("item 1"), "{err}");
    let mut fence = mission(2).into_items();
    for item in &mut fence {
        item.mission_type = MavMissionType::MAV_MISSION_TYPE_FENCE;
    }
    let fence = crate::mission::Mission::new(fence).unwrap();
    assert!(Client::upload(
        GCS,
        VEHICLE,
        &fence,
        Settings::default(),
        MavlinkVersion::V1,
        Instant::now()
    )
    .is_err());
}

#[test]
fn cancel_tells_the_vehicle() {
    let (mut client, _) = started_upload(5);
    client.cancel();
    assert!(matches!(
        client.poll_transmit(),
        Some(MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            mavtype: MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
            ..
        }))
    ));
    assert_eq!(client.outcome(), Some(&Err(ProtoError::Cancelled)));
}

/// One thing that can happen to a client: a message from the vehicle, or time passing.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Input {
    Request { seq: u16, int: bool },
    Ack(u8),
    Count(u16),
    Item(u16),
    Wait(u16),
}

pub(super) fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        (0u16..12, any::<bool>()).prop_map(|(seq, int)| Input::Request { seq, int }),
        (0u8..16).prop_map(Input::Ack),
        (0u16..12).prop_map(Input::Count),
        (0u16..12).prop_map(Input::Item),
        (0u16..3000).prop_map(Input::Wait),
    ]
}

pub(super) fn message(input: &Input) -> Option<MavMessage> {
    use num_traits::FromPrimitive;
    let target_system = GCS.system;
    let target_component = GCS.component;
    Some(match *input {
        Input::Request { seq, int: true } => {
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system,
                target_component,
                mission_type: MISSION,
            })
        }
        Input::Request { seq, int: false } =>
        {
            #[allow(deprecated)]
            MavMessage::MISSION_REQUEST(mavlink::dialects::common::MISSION_REQUEST_DATA {
                seq,
                target_system,
                target_component,
                mission_type: MISSION,
            })
        }
        Input::Ack(code) => MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system,
            target_component,
            mavtype: MavMissionResult::from_u8(code)?,
            mission_type: MISSION,
            opaque_id: 0,
        }),
        Input::Count(count) => MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count,
            target_system,
            target_component,
            mission_type: MISSION,
            opaque_id: 0,
        }),
        Input::Item(seq) => {
            let mut item = mission(12).items()[usize::from(seq)];
            item.seq = seq;
            MavMessage::MISSION_ITEM_INT(item.to_mavlink(target_system, target_component))
        }
        Input::Wait(_) => return None,
    })
}

/// Feeds `inputs` to `client`, then lets time run out; returns the outcome and the seqs of
/// the items the client sent.
/// Faults on the simulated link: loss up to `max_loss`, up to 30% duplicates and
/// reordering, 4 ms each way.
pub(super) fn faults(max_loss: f64) -> impl Strategy<Value = Faults> {
    (1u64..10_000, 0.0..max_loss, 0.0f64..0.3, 0.0f64..0.3).prop_map(
        |(seed, loss, duplicate, reorder)| Faults {
            loss,
            duplicate,
            reorder,
            delay: Duration::from_millis(4),
            seed,
        },
    )
}

pub(super) fn feed<Op: Operation>(
    mut client: Client<Op>,
    inputs: &[Input],
    mut now: Instant,
) -> (Result<Op::Output, ProtoError>, Vec<u16>) {
    let mut sent = Vec::new();
    let drain = |client: &mut Client<Op>, sent: &mut Vec<u16>| {
        while let Some(msg) = client.poll_transmit() {
            if let MavMessage::MISSION_ITEM_INT(item) = msg {
                sent.push(item.seq);
            }
        }
        while client.poll_event().is_some() {}
    };
    for input in inputs {
        drain(&mut client, &mut sent);
        match input {
            Input::Wait(ms) => {
                now += Duration::from_millis(u64::from(*ms));
                client.handle_timeout(now);
            }
            other => {
                if let Some(msg) = message(other) {
                    client.handle_message(VEHICLE, &msg, now);
                }
            }
        }
    }
    // Bounded: with no more input every client ends by the give-up time, in few steps.
    let mut steps = 0;
    while client.outcome().is_none() {
        drain(&mut client, &mut sent);
        let deadline = client.deadline().expect("no outcome means a deadline");
        assert!(deadline >= now, "deadline in the past");
        now = deadline;
        client.handle_timeout(now);
        steps += 1;
        assert!(steps < 200, "no outcome after {steps} timeouts");
    }
    drain(&mut client, &mut sent);
    (client.outcome().cloned().expect("checked"), sent)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn upload_never_panics_nor_succeeds_before_every_item_went_out(
        inputs in proptest::collection::vec(input(), 0..120),
        n in 0u16..12,
        window in 0u16..5,
    ) {
        let now = Instant::now();
        let settings = Settings { window_items: window, ..Settings::default() };
        let client = Client::upload(GCS, VEHICLE, &mission(n), settings, MavlinkVersion::V2, now)
            .expect("fits");
        let (outcome, sent) = feed(client, &inputs, now);
        // Accepted or unknown only once every item went out.
        if let Ok(uploaded) = &outcome {
            for seq in 0..n {
                prop_assert!(sent.contains(&seq), "{uploaded:?} without item {seq}");
            }
        }
    }

    #[test]
    fn lossy_pairs_end_well_within_bounded_steps(
        faults in faults(0.35),
        n in 1u16..60,
        px4_mode in any::<bool>(),
    ) {
        let config = if px4_mode { px4() } else { Config::default() };
        let mut sim = upload_sim(n, config.clone(), faults, lossy_settings());
        let outcome = sim.run(500_000);
        prop_assert!(outcome.is_some(), "no outcome within the step bound");
        match outcome.expect("checked") {
            Ok(Uploaded::Accepted { .. }) => prop_assert!(holds(&sim, n, &config)),
            Ok(Uploaded::Unknown(_)) => prop_assert!(sim.dropped_ack),
            Err(ProtoError::Timeout { .. }) => {}
            Err(other) => prop_assert!(false, "unexpected {other:?}"),
        }
    }
}
