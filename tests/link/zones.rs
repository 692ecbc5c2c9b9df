//! Fence and rally points through a whole session over loopback UDP, against both
//! personas: upload verified by meaning, `download --type all` as three downloads,
//! `clear --type all` as one clear on PX4 and three on ArduPilot, and no fence for an
//! armed vehicle.

use mavlink::dialects::common::MavMissionType;
use mavlink::MavlinkVersion;
use mavplan::geofence::{self, FenceCircle, FencePolygon, Geofence, LatLon, Spot, Zones};
use mavplan::link::session::{never_cancel, SessionError};
use mavplan::link::zones::ListType;
use mavplan::mission::Autopilot;
use mavplan::mock::faults::Faults;
use mavplan::mock::server::Config;
use mavplan::wire::protocol::Settings;

use crate::common::{attach, bounded, start_mock};

const FENCE: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;
const RALLY: MavMissionType = MavMissionType::MAV_MISSION_TYPE_RALLY;

fn zones() -> Zones {
    let at = |k: i32| LatLon {
        lat_e7: -353_632_610 + 900 * k,
        lon_e7: 1_491_652_300 + 500 * (k % 3),
    };
    Zones {
        fence: Geofence {
            polygons: vec![FencePolygon {
                inclusion: true,
                vertices: (0..5).map(at).collect(),
                name: None,
            }],
            circles: vec![FenceCircle {
                inclusion: false,
                center: at(2),
                radius_m: 12.5,
                name: None,
            }],
            return_point: Some(Spot {
                at: at(1),
                alt_m: 20.0,
                name: None,
            }),
        },
        rally: vec![Spot {
            at: at(3),
            alt_m: 17.4,
            name: None,
        }],
    }
}

#[tokio::test]
async fn both_personas_take_verify_and_clear_the_fence_and_rally_points() {
    bounded(30, async {
        for autopilot in [Autopilot::ArduPilot, Autopilot::Px4] {
            let config = Config {
                autopilot,
                ..Config::default()
            };
            let mock = start_mock(config, MavlinkVersion::V2, Faults::default()).await;
            let mut gcs = attach(mock.local_addr(), Settings::default(), autopilot).await;
            let cancel = never_cancel();
            let report = gcs
                .upload_zones(&zones(), true, &mut |_| {}, &cancel)
                .await
                .expect("fence and rally verify");
            assert!(report.verified);
            assert_eq!((report.fence_items, report.rally_items), (7, 1));
            assert_eq!(
                report.opaque_ids.len(),
                if autopilot == Autopilot::Px4 { 2 } else { 0 }
            );
            // The mock's own store agrees, independently of our download.
            let fence = Geofence::from_items(&mock.mission(FENCE)).unwrap();
            assert_eq!(
                fence.polygons[0].vertices,
                zones().fence.polygons[0].vertices
            );
            let lists = gcs
                .download_lists(ListType::All, &mut |_| {}, &cancel)
                .await
                .expect("three downloads");
            let types: Vec<_> = lists.iter().map(|(t, _)| *t).collect();
            assert_eq!(types, ListType::All.types());
            let rally = geofence::rally_from_items(&lists[2].1.items).unwrap();
            assert_eq!(
                rally[0].alt_m,
                if autopilot == Autopilot::Px4 {
                    17.4
                } else {
                    17.0
                }
            );
            let clears = gcs
                .clear_lists(ListType::All, &mut |_| {}, &cancel)
                .await
                .expect("cleared");
            assert_eq!(clears, if autopilot == Autopilot::Px4 { 1 } else { 3 });
            assert!(mock.mission(FENCE).is_empty() && mock.mission(RALLY).is_empty());
            mock.stop().await.unwrap();
        }
    })
    .await;
}

#[tokio::test]
async fn no_fence_goes_to_an_armed_vehicle() {
    bounded(10, async {
        let mock = start_mock(Config::default(), MavlinkVersion::V2, Faults::default()).await;
        let mut gcs = attach(mock.local_addr(), Settings::default(), Autopilot::ArduPilot).await;
        gcs.found.armed = true;
        let err = gcs
            .upload_zones(&zones(), true, &mut |_| {}, &never_cancel())
            .await
            .unwrap_err();
        assert!(matches!(err, SessionError::Armed), "{err}");
        assert!(mock.mission(FENCE).is_empty(), "nothing was sent");
        // Rally points alone may still go.
        let rally_only = Zones {
            fence: Geofence::default(),
            ..zones()
        };
        let report = gcs
            .upload_zones(&rally_only, true, &mut |_| {}, &never_cancel())
            .await
            .expect("rally points go to an armed vehicle");
        assert_eq!((report.fence_items, report.rally_items), (0, 1));
        mock.stop().await.unwrap();
    })
    .await;
}

/// A flying mock of `autopilot` at 50× time (SYS_STATUS every 20 ms of wall time), with
/// `params` changed from the firmware's defaults.
async fn flying_mock(autopilot: Autopilot, params: &[(&str, f64)]) -> mavplan::mock::MockHandle {
    flying_mock_streaming(autopilot, params, true).await
}

/// [`flying_mock`], streaming nothing until asked when `streams` is false (as ArduPilot
/// does on a port whose SRn_ rates are 0).
async fn flying_mock_streaming(
    autopilot: Autopilot,
    params: &[(&str, f64)],
    streams: bool,
) -> mavplan::mock::MockHandle {
    use mavplan::mock::sim_vehicle::{set_param, SimConfig};
    use mavplan::mock::{Flying, MockConfig};
    let config = Config {
        autopilot,
        stream_period: std::time::Duration::from_millis(100),
        ..Config::default()
    };
    let mut vehicle = SimConfig::new(autopilot, config.home);
    if !streams {
        vehicle.position_interval = None;
    }
    for (name, value) in params {
        set_param(&mut vehicle.params, autopilot, name, *value).unwrap();
    }
    mavplan::mock::start(MockConfig {
        listen: mavplan::wire::address::Address::UdpIn {
            host: "127.0.0.1".into(),
            port: 0,
        },
        fly: Some(Flying {
            vehicle,
            time_scale: 50.0,
        }),
        autopilot: config,
        version: MavlinkVersion::V2,
        faults: Faults::default(),
        signing: None,
        signing_link_id: 0,
        setup_signing: true,
    })
    .await
    .expect("mock starts on 127.0.0.1:0")
}

#[tokio::test]
async fn the_fence_check_enables_ardupilot_s_fence_and_refuses_what_would_not_hold() {
    use mavplan::fly::fence::FenceRefusal;
    use mavplan::link::fence_check::{check_fence, FenceCheckError};
    bounded(30, async {
        let cancel = never_cancel();
        let plan = zones().fence;
        // ArduPilot, fence configured but off: held, then enabled by DO_FENCE_ENABLE.
        let mock = flying_mock(Autopilot::ArduPilot, &[]).await;
        let mut gcs = attach(mock.local_addr(), Settings::default(), Autopilot::ArduPilot).await;
        let err = check_fence(&mut gcs, &plan, &cancel).await.unwrap_err();
        assert!(
            matches!(err, FenceCheckError::Refused(FenceRefusal::Differs(_))),
            "{err}"
        );
        gcs.upload_zones(&zones(), true, &mut |_| {}, &cancel)
            .await
            .unwrap();
        let check = check_fence(&mut gcs, &plan, &cancel).await.expect("passes");
        assert!(check.enabled_by_us);
        let again = check_fence(&mut gcs, &plan, &cancel).await.expect("passes");
        assert!(!again.enabled_by_us, "now SYS_STATUS says it is on");
        mock.stop().await.unwrap();
        // ArduPilot reporting only.
        let mock = flying_mock(Autopilot::ArduPilot, &[("FENCE_ACTION", 0.0)]).await;
        let mut gcs = attach(mock.local_addr(), Settings::default(), Autopilot::ArduPilot).await;
        gcs.upload_zones(&zones(), true, &mut |_| {}, &cancel)
            .await
            .unwrap();
        let err = check_fence(&mut gcs, &plan, &cancel).await.unwrap_err();
        assert!(
            matches!(err, FenceCheckError::Refused(FenceRefusal::ReportOnly)),
            "{err}"
        );
        mock.stop().await.unwrap();
        // PX4: GF_ACTION 1 (its default) only warns: refused naming the parameter; 3 flies.
        for (gf_action, ok) in [(1.0, false), (3.0, true)] {
            let mock = flying_mock(Autopilot::Px4, &[("GF_ACTION", gf_action)]).await;
            let mut gcs = attach(mock.local_addr(), Settings::default(), Autopilot::Px4).await;
            gcs.upload_zones(&zones(), true, &mut |_| {}, &cancel)
                .await
                .unwrap();
            let got = check_fence(&mut gcs, &plan, &cancel).await;
            match got {
                Ok(c) => assert!(ok && !c.enabled_by_us),
                Err(e) => {
                    assert!(!ok, "{e}");
                    assert!(e.to_string().contains("GF_ACTION = 1"), "{e}");
                }
            }
            mock.stop().await.unwrap();
        }
    })
    .await;
}

#[tokio::test]
async fn the_fence_check_asks_for_sys_status_where_nothing_streams() {
    use mavplan::link::fence_check::check_fence;
    bounded(30, async {
        let cancel = never_cancel();
        let plan = zones().fence;
        let mock = flying_mock_streaming(Autopilot::ArduPilot, &[], false).await;
        let mut gcs = attach(mock.local_addr(), Settings::default(), Autopilot::ArduPilot).await;
        gcs.upload_zones(&zones(), true, &mut |_| {}, &cancel)
            .await
            .unwrap();
        // Without SYS_STATUS the enabled fence could never be seen: the check must ask.
        let check = check_fence(&mut gcs, &plan, &cancel)
            .await
            .expect("SYS_STATUS asked for, the fence enabled and seen on");
        assert!(check.enabled_by_us);
        let again = check_fence(&mut gcs, &plan, &cancel).await.expect("passes");
        assert!(!again.enabled_by_us, "SYS_STATUS now says it is on");
        mock.stop().await.unwrap();
    })
    .await;
}
