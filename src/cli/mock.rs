//! `mavplan mock`: the mock autopilot's arguments (faults, signing, the flying vehicle)
//! and its run until Ctrl-C. Must not: speak the protocol (that is `mavplan::link`).

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use clap::Args;
use mavlink::dialects::common::{MavCmd, MavMissionResult};
use mavlink::MavlinkVersion;

use super::exit::Interrupted;
use super::io::write_atomic;
use super::keys::{SigningArgError, SigningArgs};
use super::link::{dropped, parse_address, runtime};
use super::{parse_geodetic, parse_non_negative, parse_number, parse_positive};
use mavplan::formats::{self, Format};
use mavplan::geo::{deg_to_e7, Geodetic};
use mavplan::mission::{command_from_id, Autopilot, Home, Mission, MissionItem};
use mavplan::mock::faults::Faults;
use mavplan::mock::server::{Config, SITL_HOME};
use mavplan::mock::sim_vehicle::{default_params, set_param, BatteryConfig, Reported, SimConfig};
use mavplan::mock::{self, Flying, MockConfig};
use mavplan::wire::address::Address;
use mavplan::wire::protocol::{parse_mission_result, Peer};

/// `mavplan mock`: a mock autopilot (ArduCopter behaviour by default).
#[derive(Debug, Args)]
pub struct MockArgs {
    /// Where to listen (udpin:HOST:PORT; port 0 picks one and prints it).
    #[arg(long, default_value = "udpin:127.0.0.1:14550", value_parser = parse_address)]
    pub listen: Address,
    /// Fraction of messages lost, each direction.
    #[arg(long, default_value_t = 0.0, value_parser = parse_fraction)]
    pub loss: f64,
    /// Fraction of messages delivered twice, each direction.
    #[arg(long, default_value_t = 0.0, value_parser = parse_fraction)]
    pub duplicate: f64,
    /// Fraction of messages held back and overtaken, each direction.
    #[arg(long, default_value_t = 0.0, value_parser = parse_fraction)]
    pub reorder: f64,
    /// Delay added to everything the mock sends, in milliseconds.
    #[arg(long, default_value_t = 0)]
    pub delay_ms: u64,
    /// Seed of the fault RNG.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Most items a mission may have (NO_SPACE beyond); unlimited by default.
    #[arg(long)]
    pub capacity: Option<u16>,
    /// Reject item SEQ with CODE (a MAV_MISSION_RESULT name or number), e.g. 5:NO_SPACE.
    #[arg(long, value_parser = parse_nack)]
    pub nack_at: Option<(u16, MavMissionResult)>,
    /// Speak MAVLink 1 only, and request items with MISSION_REQUEST.
    #[arg(long)]
    pub mavlink1: bool,
    /// Behave like PX4 (no home row, plan ids, keeps the old mission on failure).
    #[arg(long)]
    pub px4: bool,
    /// Heartbeat but never answer the mission protocol.
    #[arg(long)]
    pub silent: bool,
    /// HEARTBEAT (and MISSION_CURRENT) period in ms; ArduPilot and PX4 stream once a second.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..))]
    pub heartbeat_ms: u64,
    /// Home as LAT,LON,ALT (degrees, degrees, metres AMSL), stored to the nearest degE7.
    /// Flying, the vehicle stays there; without it, it starts at ArduPilot SITL's home and
    /// moves to each uploaded mission's home (PX4: its first position).
    #[arg(long, value_name = "LAT,LON,ALT", value_parser = parse_geodetic, allow_hyphen_values = true)]
    pub home: Option<Geodetic>,
    /// Simulate the vehicle flying: modes, arming (after a simulated GPS fix), take-off,
    /// AUTO with the stored mission, position targets, and GLOBAL_POSITION_INT.
    #[arg(long)]
    pub fly: bool,
    /// Flying: the vehicle flies this many times each commanded ground speed.
    #[arg(long, default_value_t = 1.0, value_parser = parse_positive, requires = "fly")]
    pub speed_scale: f64,
    /// Flying: standard deviation of the reported position's noise, metres east and north
    /// (seeded by --seed).
    #[arg(long, default_value_t = 0.0, value_parser = parse_non_negative, requires = "fly")]
    pub gps_noise_m: f64,
    /// Flying: simulated seconds per wall-clock second (time_boot_ms is simulated time).
    #[arg(long, default_value_t = 1.0, value_parser = parse_positive, requires = "fly")]
    pub time_scale: f64,
    /// Flying: simulated seconds after start until the GPS fix (arming is refused before).
    #[arg(long, default_value_t = 3.0, value_parser = parse_non_negative, requires = "fly")]
    pub gps_fix_s: f64,
    /// Flying: answer this command (its MAV_CMD number, e.g. 178 for DO_CHANGE_SPEED) with
    /// MAV_RESULT_DENIED whatever the state; repeatable.
    #[arg(long, value_name = "ID", value_parser = parse_command, requires = "fly")]
    pub deny_command: Vec<MavCmd>,
    /// Flying: which battery consumption fields the vehicle reports: `autopilot` (as the
    /// persona does: ArduPilot's energy_consumed, PX4's mAh), `no-energy` (BATTERY_STATUS
    /// without energy_consumed) or `sys-status` (no BATTERY_STATUS, SYS_STATUS alone).
    #[arg(long, value_enum, default_value_t = BatteryReport::Autopilot, requires = "fly")]
    pub battery_report: BatteryReport,
    /// Flying: set a parameter PARAM_REQUEST_READ answers (NAME=VALUE in the vehicle's
    /// units, e.g. ANGLE_MAX=1000); repeatable. By default each firmware's defaults.
    #[arg(long, value_name = "NAME=VALUE", value_parser = parse_param, requires = "fly")]
    pub param: Vec<(String, f64)>,
    /// Flying (ArduCopter): answer PARAM_REQUEST_READ by ArduCopter 4.7's renamed
    /// parameters (ATC_ANGLE_MAX in degrees, PSC_JERK_NE, PSC_NE_POS_P, PSC_NE_VEL_P,
    /// PSC_NE_VEL_I), leaving the old names unanswered; `--param` takes the old names.
    #[arg(long, requires = "fly", conflicts_with = "px4")]
    pub renamed_params: bool,
    /// Write the stored mission as mission.json here after every change.
    #[arg(long)]
    pub dump: Option<PathBuf>,
    /// The mock's system id.
    #[arg(long, default_value_t = 1)]
    pub sysid: u8,
    #[command(flatten)]
    pub signing: SigningArgs,
    /// Refuse SETUP_SIGNING on the unsigned link (by default it is taken, as ArduPilot
    /// takes it on a port without a key).
    #[arg(long)]
    pub no_setup_signing: bool,
}

/// `--battery-report`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BatteryReport {
    Autopilot,
    NoEnergy,
    SysStatus,
}

fn parse_fraction(text: &str) -> Result<f64, String> {
    parse_number(
        text,
        |p| (0.0..=1.0).contains(&p),
        "a fraction between 0 and 1",
    )
}

/// A MAV_CMD by number (178 is DO_CHANGE_SPEED).
fn parse_command(text: &str) -> Result<MavCmd, String> {
    let id = text
        .parse::<u32>()
        .map_err(|_| format!("{text:?} is not a MAV_CMD number (e.g. 178 for DO_CHANGE_SPEED)"))?;
    command_from_id(id).map_err(|e| format!("{text:?}: {e}"))
}

/// `NAME=VALUE`: a parameter's name and a finite value.
fn parse_param(text: &str) -> Result<(String, f64), String> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| format!("{text:?} is not NAME=VALUE (e.g. ANGLE_MAX=1000)"))?;
    let value =
        parse_number(value, f64::is_finite, "a number").map_err(|e| format!("{text:?}: {e}"))?;
    Ok((name.to_string(), value))
}

fn parse_nack(text: &str) -> Result<(u16, MavMissionResult), String> {
    let (seq, code) = text
        .split_once(':')
        .ok_or_else(|| format!("{text:?} is not SEQ:CODE (e.g. 5:NO_SPACE or 5:4)"))?;
    let seq = seq
        .parse::<u16>()
        .map_err(|_| format!("{text:?}: seq {seq:?} is not a number 0..=65535"))?;
    let code = parse_mission_result(code).map_err(|e| format!("{text:?}: {e}"))?;
    if code == MavMissionResult::MAV_MISSION_ACCEPTED {
        return Err(format!("{text:?}: ACCEPTED is not a rejection"));
    }
    Ok((seq, code))
}

/// Home at `g`, to the nearest degE7 as MISSION_ITEM_INT carries it (as MAVSDK and
/// QGroundControl round).
fn home_at(g: Geodetic) -> Home {
    Home {
        lat_e7: deg_to_e7(g.lat_deg),
        lon_e7: deg_to_e7(g.lon_deg),
        alt_amsl_m: g.alt_m as f32,
    }
}

/// `mavplan mock`.
///
/// Fails when the mock cannot start (a bad fault setting, an address it cannot bind) or
/// its loop fails.
pub fn mock(args: MockArgs) -> anyhow::Result<()> {
    let key = args.signing.key_from_env()?;
    if key.is_some() && args.mavlink1 {
        return Err(SigningArgError::MavlinkV1.into());
    }
    let autopilot = if args.px4 {
        Autopilot::Px4
    } else {
        Autopilot::ArduPilot
    };
    let me = Peer {
        system: args.sysid,
        component: 1,
    };
    let home = args.home.map_or(SITL_HOME, home_at);
    let mut params = default_params(autopilot);
    for (name, value) in &args.param {
        set_param(&mut params, autopilot, name, *value).context("mock --param")?;
    }
    let fly = args.fly.then(|| Flying {
        vehicle: SimConfig {
            me,
            stay_at_home: args.home.is_some(),
            speed_scale: args.speed_scale,
            gps_noise_m: args.gps_noise_m,
            seed: args.seed,
            gps_fix_after: Duration::from_secs_f64(args.gps_fix_s),
            denied: args.deny_command.clone(),
            params,
            renamed_params: args.renamed_params,
            battery: BatteryConfig {
                reported: match args.battery_report {
                    BatteryReport::Autopilot => Reported::AsAutopilot,
                    BatteryReport::NoEnergy => Reported::NoEnergy,
                    BatteryReport::SysStatus => Reported::SysStatusOnly,
                },
                ..BatteryConfig::default()
            },
            ..SimConfig::new(autopilot, home)
        },
        time_scale: args.time_scale,
    });
    let config = MockConfig {
        listen: args.listen.clone(),
        autopilot: Config {
            autopilot,
            me,
            home,
            capacity: args.capacity,
            nack_at: args.nack_at,
            request_with_v1_message: args.mavlink1,
            silent: args.silent,
            stream_period: Duration::from_millis(args.heartbeat_ms),
        },
        version: if args.mavlink1 {
            MavlinkVersion::V1
        } else {
            MavlinkVersion::V2
        },
        faults: Faults {
            loss: args.loss,
            duplicate: args.duplicate,
            reorder: args.reorder,
            delay: Duration::from_millis(args.delay_ms),
            seed: args.seed,
        },
        signing: key,
        signing_link_id: args.signing.signing_link_id,
        setup_signing: !args.no_setup_signing,
        fly,
    };
    runtime()?.block_on(async {
        let handle = mock::start(config).await?;
        outln!("mock autopilot listening on udpin:{}", handle.local_addr())?;
        if let Some(path) = args.dump.clone() {
            let mut changes = handle.changes();
            let convention = autopilot;
            tokio::spawn(async move {
                while changes.changed().await.is_ok() {
                    let items = changes.borrow_and_update().clone();
                    if let Err(err) = dump(&path, items, convention) {
                        tracing::error!("{err:#}");
                    }
                }
            });
        }
        let stop = async {
            if tokio::signal::ctrl_c().await.is_err() {
                std::future::pending::<()>().await;
            }
        };
        let drops = handle.watch_drops();
        handle.run_until(stop).await?;
        let drops = *drops.borrow();
        if drops.total() > 0 {
            outln!("{}", dropped(drops))?;
        }
        // Ctrl-C is how the mock ends.
        Err(Interrupted.into())
    })
}

fn dump(path: &Path, items: Vec<MissionItem>, autopilot: Autopilot) -> anyhow::Result<()> {
    let mission = Mission::new(items).context("the mock's mission breaks the mission rules")?;
    let doc = formats::Document {
        mission,
        autopilot,
        home: None,
        zones: Default::default(),
    };
    write_atomic(
        path,
        formats::export_document(Format::MissionJson, &doc).as_bytes(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn argument_parsers_name_the_value_and_what_was_expected() {
        assert_eq!(
            parse_nack("5:NO_SPACE").unwrap(),
            (5, MavMissionResult::MAV_MISSION_NO_SPACE)
        );
        assert_eq!(
            parse_nack("7:6").unwrap(),
            (7, MavMissionResult::MAV_MISSION_INVALID_PARAM1)
        );
        for bad in ["5", "x:NO_SPACE", "5:NOPE", "5:ACCEPTED", "5:99"] {
            let err = parse_nack(bad).unwrap_err();
            assert!(err.contains(bad), "{err}");
        }
        assert!(parse_fraction("1.5").unwrap_err().contains("1.5"));
        assert!(parse_positive("0").unwrap_err().contains("a number > 0"));
        let speed = parse_command("178").unwrap();
        assert_eq!(speed, MavCmd::MAV_CMD_DO_CHANGE_SPEED);
        assert!(parse_command("BOGUS").unwrap_err().contains("BOGUS"));
        assert!(parse_command("65000").unwrap_err().contains("65000"));
        assert!(parse_non_negative("-1").unwrap_err().contains("-1"));
        assert_eq!(
            parse_param("ANGLE_MAX=1000").unwrap(),
            ("ANGLE_MAX".into(), 1000.0)
        );
        for bad in ["ANGLE_MAX", "ANGLE_MAX=x", "ANGLE_MAX=inf"] {
            assert!(parse_param(bad).unwrap_err().contains(bad), "{bad}");
        }
        let home = home_at(parse_geodetic("-35.36326104,149.1652300,584").unwrap());
        assert_eq!((home.lat_e7, home.lon_e7), (-353_632_610, 1_491_652_300));
    }
}
