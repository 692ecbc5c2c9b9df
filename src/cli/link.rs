//! The link subcommands: `upload`, `download`, `clear`, `set-current` and `mock`, each
//! with MAVLink 2 signing when a key is given ([`super::signing`]).
//!
//! Owns their arguments, the mission files they read and write (atomically), the progress
//! bar (on a terminal only), Ctrl-C, and the final report line. The protocol, sockets and
//! mock live in [`mavplan::link`]; this module only wires them to files and the terminal.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mavlink::dialects::common::{MavCmd, MavMissionResult};
use mavlink::MavlinkVersion;

use super::exit::{Interrupted, VehicleMission};
use super::io::{read_text, write_atomic};
use super::keys::{SigningArgError, SigningArgs};
use super::{parse_geodetic, parse_number};
use mavplan::formats::{self, Format};
use mavplan::geo::{deg_to_e7, Geodetic};
use mavplan::link::address::Address;
use mavplan::link::faults::Faults;
use mavplan::link::mock::{self, Flying, MockConfig};
use mavplan::link::proto::client::Downloaded;
use mavplan::link::proto::server::{Config, SITL_HOME};
use mavplan::link::proto::{parse_mission_result, Event, Peer, Settings};
use mavplan::link::session::{Cancel, Session, SessionError, Verified};
use mavplan::link::signing::Drops;
use mavplan::link::sim_vehicle::SimConfig;
use mavplan::link::transport::Signing;
use mavplan::mission::{command_from_id, Autopilot, Home, Mission, MissionItem};

/// How to reach the vehicle and pace the protocol (shared by the vehicle commands).
#[derive(Debug, Clone, Args)]
pub struct LinkArgs {
    /// Connection string: udpin:HOST:PORT, udpout:HOST:PORT, tcpout:HOST:PORT,
    /// serial:PATH:BAUD, or MAVProxy's udp:, tcp:, PATH,BAUD.
    #[arg(long, default_value = "udpin:0.0.0.0:14550", value_parser = parse_address)]
    pub url: Address,
    /// The vehicle as SYS:COMP; by default the first autopilot that heartbeats.
    #[arg(long, value_parser = parse_peer)]
    pub target: Option<Peer>,
    /// Our system id.
    #[arg(long, default_value_t = 255)]
    pub sysid: u8,
    /// Our component id (190 = MAV_COMP_ID_MISSIONPLANNER).
    #[arg(long, default_value_t = 190)]
    pub compid: u8,
    /// Protocol timeout: each this long without progress costs a retry.
    #[arg(long, default_value_t = 1500)]
    pub timeout_ms: u64,
    /// Timeouts in a row without progress before giving up.
    #[arg(long, default_value_t = 5)]
    pub retries: u32,
    /// Items streamed ahead of the vehicle's requests (0: only answer requests).
    #[arg(long, default_value_t = 32)]
    pub window: u16,
    /// Resend only on protocol timeouts, not after a few measured round trips.
    #[arg(long)]
    pub no_fast_resend: bool,
    /// How long to wait for the vehicle's HEARTBEAT.
    #[arg(long, default_value_t = 10_000)]
    pub heartbeat_wait_ms: u64,
    #[command(flatten)]
    pub signing: SigningArgs,
}

impl LinkArgs {
    fn me(&self) -> Peer {
        Peer {
            system: self.sysid,
            component: self.compid,
        }
    }

    fn settings(&self) -> Settings {
        Settings {
            timeout: Duration::from_millis(self.timeout_ms),
            retries: self.retries,
            window_items: self.window,
            fast_resend: !self.no_fast_resend,
            ..Settings::default()
        }
    }
}

/// `mavplan upload FILE`.
#[derive(Debug, Args)]
pub struct UploadArgs {
    /// Mission file: mission.json, .waypoints or .plan.
    pub file: PathBuf,
    #[command(flatten)]
    pub link: LinkArgs,
    /// Skip downloading the mission back and comparing it.
    #[arg(long)]
    pub no_verify: bool,
}

/// `mavplan download -o FILE`.
#[derive(Debug, Args)]
pub struct DownloadArgs {
    /// Where to write the mission; the extension picks the format (.json: mission.json).
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub link: LinkArgs,
}

/// `mavplan clear`.
///
/// Fails when no vehicle answers or the vehicle refuses.
#[derive(Debug, Args)]
pub struct ClearArgs {
    #[command(flatten)]
    pub link: LinkArgs,
}

/// `mavplan set-current SEQ`.
#[derive(Debug, Args)]
pub struct SetCurrentArgs {
    /// The item to make current.
    pub seq: u16,
    #[command(flatten)]
    pub link: LinkArgs,
}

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

fn parse_address(text: &str) -> Result<Address, String> {
    text.parse::<Address>().map_err(|e| e.to_string())
}

fn parse_peer(text: &str) -> Result<Peer, String> {
    let bad = || format!("{text:?} is not SYS:COMP (two numbers 0..=255, e.g. 1:1)");
    let (s, c) = text.split_once(':').ok_or_else(bad)?;
    Ok(Peer {
        system: s.parse().map_err(|_| bad())?,
        component: c.parse().map_err(|_| bad())?,
    })
}

fn parse_fraction(text: &str) -> Result<f64, String> {
    parse_number(
        text,
        |p| (0.0..=1.0).contains(&p),
        "a fraction between 0 and 1",
    )
}

fn parse_positive(text: &str) -> Result<f64, String> {
    parse_number(text, |v| v > 0.0, "a positive number")
}

fn parse_non_negative(text: &str) -> Result<f64, String> {
    parse_number(text, |v| v >= 0.0, "a number of at least 0")
}

/// A MAV_CMD by number (178 is DO_CHANGE_SPEED).
fn parse_command(text: &str) -> Result<MavCmd, String> {
    let id = text
        .parse::<u32>()
        .map_err(|_| format!("{text:?} is not a MAV_CMD number (e.g. 178 for DO_CHANGE_SPEED)"))?;
    command_from_id(id).map_err(|e| format!("{text:?}: {e}"))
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

pub(super) fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")
}

/// A progress bar on a terminal, hidden otherwise.
fn progress_bar(what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    if !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    let style = ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} items {msg}")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_prefix(what.to_string());
    bar
}

fn observe(bar: &ProgressBar) -> impl FnMut(&Event) + '_ {
    move |event| match event {
        Event::Progress { done, total } => {
            bar.set_length(u64::from(*total));
            bar.set_position(u64::from(*done));
        }
        Event::Resent { resends, .. } => bar.set_message(format!("{resends} resends")),
        Event::VehicleText(text) => {
            tracing::info!("vehicle: {text}");
            bar.println(format!("vehicle: {text}"));
        }
    }
}

/// Sets up Ctrl-C to cancel: the operation in progress tells the vehicle and stops, and
/// [`after_ctrl_c`] marks its error for exit code 130.
pub(super) fn ctrl_c_cancels() -> Cancel {
    let (tx, rx) = tokio::sync::watch::channel(false);
    tokio::spawn(async move {
        if tokio::signal::ctrl_c().await.is_ok() {
            let _ = tx.send(true);
        }
    });
    rx
}

/// `result`, its error marked [`Interrupted`] when Ctrl-C was pressed (the error says what
/// the cancelled operation reached, e.g. that ArduPilot may hold a mix of missions).
pub(super) fn after_ctrl_c<T>(
    result: Result<T, SessionError>,
    cancel: &Cancel,
) -> anyhow::Result<T> {
    match result {
        Err(err) if *cancel.borrow() => Err(anyhow::Error::new(err).context(Interrupted)),
        other => Ok(other?),
    }
}

/// Opens the link, signed with `signing` if given, and finds the vehicle; Ctrl-C while
/// waiting ends the command.
pub(super) async fn connect(
    args: &LinkArgs,
    signing: Option<Signing>,
    cancel: &Cancel,
) -> anyhow::Result<Session> {
    let mut cancel = cancel.clone();
    tokio::select! {
        vehicle = Session::connect(
            &args.url,
            args.me(),
            args.target,
            Duration::from_millis(args.heartbeat_wait_ms),
            args.settings(),
            signing,
        ) => Ok(vehicle?),
        _ = cancel.wait_for(|c| *c) => {
            Err(anyhow::Error::new(Interrupted).context("waiting for the vehicle"))
        }
    }
}

/// Opens the link with the key the arguments give (checked before anything is sent).
pub(super) async fn connect_signed(args: &LinkArgs, cancel: &Cancel) -> anyhow::Result<Session> {
    let signing = args.signing.link_signing()?;
    connect(args, signing, cancel).await
}

/// What signing dropped on `vehicle`'s link, for the report line (empty without a key).
pub(super) fn drops_text(vehicle: &Session) -> String {
    match vehicle.connection.drops() {
        None => String::new(),
        Some(d) if d.total() == 0 => "; signed, no frame dropped".to_string(),
        Some(d) => format!("; {}", dropped(d)),
    }
}

/// What signing dropped, counted by reason.
fn dropped(drops: Drops) -> String {
    format!("signing dropped {} frames ({drops})", drops.total())
}

fn plan_id_text(opaque_id: Option<u32>) -> String {
    opaque_id.map_or_else(
        || "vehicle sends no plan id".to_string(),
        |id| format!("plan id {id:#010x}"),
    )
}

/// `mavplan upload`.
///
/// Fails when the file cannot be used, no vehicle answers, the upload fails, or the
/// verifying download differs.
pub fn upload(args: UploadArgs) -> anyhow::Result<()> {
    let format = Format::of_path(&args.file)
        .with_context(|| format!("cannot read {}", args.file.display()))?;
    let text = read_text(&args.file)?;
    let doc = formats::import_document(format, &text, None)
        .with_context(|| format!("cannot read {}", args.file.display()))?;
    runtime()?.block_on(async {
        let cancel = ctrl_c_cancels();
        let mut vehicle = connect_signed(&args.link, &cancel).await?;
        let bar = progress_bar("upload");
        let result = vehicle
            .upload_written_for(
                &doc.mission,
                doc.autopilot,
                doc.home,
                !args.no_verify,
                &mut observe(&bar),
                &cancel,
            )
            .await;
        bar.finish_and_clear();
        let report = after_ctrl_c(result, &cancel)?;
        let how = match report.verified {
            Verified::AckOnly => "not verified",
            Verified::Downloaded => "verified by download",
            Verified::AckLostButDownloaded => {
                "the final ACK was lost; the download shows the vehicle holds it"
            }
        };
        outln!(
            "uploaded {} items in {:.2} s, {} resends, {}; {how}{}",
            report.items,
            report.elapsed.as_secs_f64(),
            report.resends,
            plan_id_text(report.opaque_id),
            drops_text(&vehicle),
        )
    })
}

/// `mavplan download`.
///
/// Fails when no vehicle answers, the download fails, its mission breaks the mission
/// rules, or the file cannot be written.
pub fn download(args: DownloadArgs) -> anyhow::Result<()> {
    // An unknown extension fails before anything is asked of the vehicle.
    let format = Format::of_path(&args.output)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    runtime()?.block_on(async {
        let cancel = ctrl_c_cancels();
        let mut vehicle = connect_signed(&args.link, &cancel).await?;
        let start = Instant::now();
        let bar = progress_bar("download");
        let result = vehicle.download(&mut observe(&bar), &cancel).await;
        bar.finish_and_clear();
        let Downloaded { items, opaque_id } = after_ctrl_c(result, &cancel)?;
        let n = items.len();
        let mission = Mission::new(items).map_err(VehicleMission)?;
        // As the vehicle spells it: a PX4 mission has no home row.
        let doc = formats::Document {
            mission,
            autopilot: vehicle.found.autopilot.unwrap_or_default(),
            home: None,
        };
        write_atomic(
            &args.output,
            formats::export_document(format, &doc).as_bytes(),
        )?;
        outln!(
            "downloaded {n} items in {:.2} s to {}, {}{}",
            start.elapsed().as_secs_f64(),
            args.output.display(),
            plan_id_text(opaque_id),
            drops_text(&vehicle),
        )
    })
}

/// `mavplan clear`.
pub fn clear(args: ClearArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let cancel = ctrl_c_cancels();
        let mut vehicle = connect_signed(&args.link, &cancel).await?;
        after_ctrl_c(vehicle.clear(&mut |_| {}, &cancel).await, &cancel)?;
        outln!(
            "cleared the mission of {}{}",
            vehicle.found.target,
            drops_text(&vehicle)
        )
    })
}

/// `mavplan set-current`.
///
/// Fails when no vehicle answers or the vehicle refuses the seq.
pub fn set_current(args: SetCurrentArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let cancel = ctrl_c_cancels();
        let mut vehicle = connect_signed(&args.link, &cancel).await?;
        after_ctrl_c(
            vehicle.set_current(args.seq, &mut |_| {}, &cancel).await,
            &cancel,
        )?;
        outln!(
            "item {} is now current on {}{}",
            args.seq,
            vehicle.found.target,
            drops_text(&vehicle)
        )
    })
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
    let fly = args.fly.then(|| Flying {
        vehicle: SimConfig {
            me,
            stay_at_home: args.home.is_some(),
            speed_scale: args.speed_scale,
            gps_noise_m: args.gps_noise_m,
            seed: args.seed,
            gps_fix_after: Duration::from_secs_f64(args.gps_fix_s),
            denied: args.deny_command.clone(),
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
        assert!(parse_positive("0").unwrap_err().contains("positive"));
        let speed = parse_command("178").unwrap();
        assert_eq!(speed, MavCmd::MAV_CMD_DO_CHANGE_SPEED);
        assert!(parse_command("BOGUS").unwrap_err().contains("BOGUS"));
        assert!(parse_command("65000").unwrap_err().contains("65000"));
        assert!(parse_non_negative("-1").unwrap_err().contains("-1"));
        assert!(parse_peer("1").unwrap_err().contains("SYS:COMP"));
        let home = home_at(parse_geodetic("-35.36326104,149.1652300,584").unwrap());
        assert_eq!((home.lat_e7, home.lon_e7), (-353_632_610, 1_491_652_300));
    }
}
