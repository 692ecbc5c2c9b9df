//! Download tests on a fake clock: the pipelined download against the server under
//! dropped, duplicated and reordered messages yields exactly the vehicle's items, and a
//! download from PX4 keeps to one request at a time, which PX4's transfer sequence needs,
//! and starts over when PX4 ends the transfer.

use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavMessage, MavMissionResult, MavMissionType};
use mavlink::MavlinkVersion;
use proptest::prelude::*;

use crate::link::client::{Client, Download, Downloaded, Upload};
use crate::mission::{Autopilot, MissionItem};
use crate::mock::faults::Faults;
use crate::mock::server::{Config, Server};
use crate::pairs::protocol::{faults, feed, input, lossy_settings, Input};
use crate::pairs::sim::{mission, Sim, GCS, VEHICLE};
use crate::wire::protocol::{ProtoError, Settings};

const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;

/// A server of `autopilot` holding the `n`-item test mission, uploaded over a clean link.
fn holding(n: u16, autopilot: Autopilot) -> (Server, Instant) {
    let config = Config {
        autopilot,
        ..Config::default()
    };
    let now = Instant::now();
    let prepared =
        crate::wire::spelling::prepare(&mission(n), Autopilot::ArduPilot, None, Some(autopilot))
            .expect("valid");
    let client = Client::upload(
        GCS,
        VEHICLE,
        &prepared,
        Settings::default(),
        MavlinkVersion::V2,
        now,
    )
    .expect("fits");
    let mut sim: Sim<Upload> = Sim::new(client, config, Faults::default(), now);
    assert!(matches!(sim.run(1_000_000), Some(Ok(_))), "clean upload");
    (sim.server, sim.now)
}

/// Downloads from `server` with `download` over a link with `faults`.
fn download_from(
    server: &Server,
    download: Download,
    faults: Faults,
    now: Instant,
) -> Option<Result<Downloaded, ProtoError>> {
    // 25 retries: at 40% loss each way a round trip fails 64% of the time, so 11 tries
    // all fail once in 140 downloads (a seed the property found); 26 once in 10^5.
    let settings = Settings {
        retries: 25,
        ..lossy_settings()
    };
    let client = Client::new(GCS, VEHICLE, settings, download, now);
    let mut sim = Sim::new(client, Config::default(), faults, now);
    sim.server = server.clone();
    sim.run(2_000_000)
}

/// Item lists equal field by field, NaN equal to NaN (PX4 keeps NaN params as sent).
fn same(a: &[MissionItem], b: &[MissionItem]) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn autopilot_window(autopilot: Autopilot) -> u16 {
    crate::link::client::download_window(Some(autopilot), &Settings::default())
}

#[test]
fn the_window_is_the_uploads_for_ardupilot_and_one_for_px4_and_unknown_autopilots() {
    let settings = Settings::default();
    assert_eq!(
        autopilot_window(Autopilot::ArduPilot),
        settings.window_items
    );
    assert_eq!(autopilot_window(Autopilot::Px4), 1);
    assert_eq!(crate::link::client::download_window(None, &settings), 1);
    let answer_only = Settings {
        window_items: 0,
        ..settings
    };
    assert_eq!(
        crate::link::client::download_window(Some(Autopilot::ArduPilot), &answer_only),
        1
    );
}

#[test]
fn a_pipelined_download_from_px4_is_aborted_where_one_at_a_time_completes() {
    let (server, now) = holding(60, Autopilot::Px4);
    let faults = |seed| Faults {
        loss: 0.2,
        delay: Duration::from_millis(4),
        seed,
        ..Faults::default()
    };
    let mut pipelined_failed = 0;
    for seed in 1..=5 {
        let one = download_from(&server, Download::new(MISSION, 1), faults(seed), now);
        let Some(Ok(Downloaded { items, .. })) = one else {
            panic!("seed {seed}: one at a time: {one:?}");
        };
        assert!(same(&items, &server.mission(MISSION)), "seed {seed}");
        let many = download_from(&server, Download::new(MISSION, 32), faults(seed), now);
        if !matches!(many, Some(Ok(_))) {
            pipelined_failed += 1;
        }
    }
    // A lost request followed by the next one is out of turn: PX4 ends the transfer.
    assert_eq!(pipelined_failed, 5);
}

#[test]
fn an_error_one_request_at_a_time_starts_the_download_over_from_the_list() {
    let now = Instant::now();
    let download = Download::new(MISSION, 1);
    let mut client = Client::new(GCS, VEHICLE, Settings::default(), download, now);
    let sent = |client: &mut Client<Download>| -> Vec<MavMessage> {
        std::iter::from_fn(|| client.poll_transmit()).collect()
    };
    let feed = |client: &mut Client<Download>, input: Input| {
        let msg = crate::pairs::protocol::message(&input).expect("a message");
        client.handle_message(VEHICLE, &msg, now);
    };
    sent(&mut client);
    feed(&mut client, Input::Count(3));
    feed(&mut client, Input::Item(0));
    sent(&mut client);
    feed(
        &mut client,
        Input::Ack(MavMissionResult::MAV_MISSION_ERROR as u8),
    );
    let again = sent(&mut client);
    assert!(
        matches!(again.as_slice(), [MavMessage::MISSION_REQUEST_LIST(_)]),
        "{again:?}"
    );
    feed(&mut client, Input::Count(3));
    for seq in 0..3 {
        let asked = sent(&mut client);
        assert!(
            matches!(asked.as_slice(), [MavMessage::MISSION_REQUEST_INT(r)] if r.seq == seq),
            "seq {seq} asked again from 0: {asked:?}"
        );
        feed(&mut client, Input::Item(seq));
    }
    let Some(Ok(Downloaded { items, .. })) = client.outcome() else {
        panic!("{:?}", client.outcome());
    };
    let seqs: Vec<u16> = items.iter().map(|i| i.seq).collect();
    assert_eq!(seqs, [0, 1, 2], "each item once");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn lossy_downloads_yield_exactly_the_vehicles_items(
        faults in faults(0.4),
        n in 1u16..80,
        px4_mode in any::<bool>(),
    ) {
        let autopilot = if px4_mode { Autopilot::Px4 } else { Autopilot::ArduPilot };
        let (server, now) = holding(n, autopilot);
        let download = Download::new(MISSION, autopilot_window(autopilot));
        match download_from(&server, download, faults, now) {
            Some(Ok(Downloaded { items, .. })) => {
                prop_assert!(same(&items, &server.mission(MISSION)), "{} items", items.len());
            }
            // PX4 ends its transfer when a reordered copy of an old request arrives out of
            // turn; ArduPilot answers every request, so its downloads complete.
            Some(Err(ProtoError::Timeout { .. })) if px4_mode && faults.reorder > 0.0 => {}
            other => prop_assert!(false, "{autopilot:?}: {other:?}"),
        }
    }

    #[test]
    fn download_never_panics_and_returns_only_what_came(
        inputs in proptest::collection::vec(input(), 0..120),
        window in 0u16..5,
    ) {
        let now = Instant::now();
        let client = Client::new(GCS, VEHICLE, Settings::default(), Download::new(MISSION, window), now);
        let (outcome, _) = feed(client, &inputs, now);
        if let Ok(Downloaded { items, .. }) = outcome {
            let came: Vec<MissionItem> = mission(12).items().to_vec();
            for (i, item) in items.iter().enumerate() {
                prop_assert_eq!(usize::from(item.seq), i);
                prop_assert!(inputs.contains(&Input::Item(item.seq)));
                prop_assert_eq!(item.x, came[i].x);
            }
        }
    }
}
