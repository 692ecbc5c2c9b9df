//! The link subcommands: `upload`, `download`, `clear`, `set-current` and `mock`, each
//! with MAVLink 2 signing when a key is given ([`super::signing`]).
//!
//! Owns their arguments, the mission files they read and write (atomically), the progress
//! bar (on a terminal only), Ctrl-C, and the final report line. The protocol, sockets and
//! mock live in [`mavplan::link`]; this module only wires them to files and the terminal.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::exit::{Interrupted, VehicleMission};
use super::io::{read_text, write_atomic};
use super::keys::SigningArgs;
use mavlink::dialects::common::MavMissionType;
use mavplan::formats::{self, Format};
use mavplan::geofence::{rally_from_items, Geofence};
use mavplan::link::client::Downloaded;
use mavplan::link::session::{Cancel, Session, SessionError, Verified};
use mavplan::link::zones::ListType;
use mavplan::mission::Mission;
use mavplan::wire::address::Address;
use mavplan::wire::connection::Signing;
use mavplan::wire::protocol::{Event, Peer, Settings};
use mavplan::wire::signing::Drops;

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
    /// Mission file: mission.json, .waypoints or .plan (a .plan also carries its fence and
    /// rally points, which are uploaded after the mission).
    pub file: PathBuf,
    /// A fence to upload after the mission: Mission Planner's fence file (QGC WPL 110,
    /// MAV_CMD_NAV_FENCE_* rows, no home row). Not with a .plan, which has its own.
    #[arg(long, value_name = "FILE")]
    pub fence: Option<PathBuf>,
    /// Rally points to upload after the mission: Mission Planner's rally file.
    #[arg(long, value_name = "FILE")]
    pub rally: Option<PathBuf>,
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
    /// The fence and rally points go into a .plan, else beside it (NAME.fence.waypoints,
    /// NAME.rally.waypoints); with `--type fence` or `rally` alone a .waypoints FILE is
    /// that fence or rally file.
    #[arg(short, long)]
    pub output: PathBuf,
    /// What to download: mission, fence, rally or all (three downloads).
    #[arg(long = "type", default_value = "mission")]
    pub list: ListType,
    #[command(flatten)]
    pub link: LinkArgs,
}

/// `mavplan clear`.
///
/// Fails when no vehicle answers or the vehicle refuses.
#[derive(Debug, Args)]
pub struct ClearArgs {
    /// What to clear: mission, fence, rally or all (PX4: one MAV_MISSION_TYPE_ALL clear;
    /// ArduPilot: three clears).
    #[arg(long = "type", default_value = "mission")]
    pub list: ListType,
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

pub(super) fn parse_address(text: &str) -> Result<Address, String> {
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
pub(super) fn dropped(drops: Drops) -> String {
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
    let mut doc = formats::import_document(format, &text, None)
        .with_context(|| format!("cannot read {}", args.file.display()))?;
    if args.fence.is_some() || args.rally.is_some() {
        if format == Format::QgcPlan {
            anyhow::bail!(
                "{} carries its own fence and rally points: --fence and --rally are for .waypoints and mission.json files",
                args.file.display()
            );
        }
        let read = |p: &Option<PathBuf>| p.as_deref().map(read_text).transpose();
        let (fence, rally) = (read(&args.fence)?, read(&args.rally)?);
        doc.zones = formats::read_side_files(fence.as_deref(), rally.as_deref())
            .context("cannot read the --fence or --rally file")?;
    }
    runtime()?.block_on(async {
        let cancel = ctrl_c_cancels();
        let mut vehicle = connect_signed(&args.link, &cancel).await?;
        if vehicle.found.armed && !doc.zones.fence.is_empty() {
            return Err(SessionError::Armed.into());
        }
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
        )?;
        if doc.zones.is_empty() {
            return Ok(());
        }
        let bar = progress_bar("fence and rally");
        let result = vehicle
            .upload_zones(&doc.zones, !args.no_verify, &mut observe(&bar), &cancel)
            .await;
        bar.finish_and_clear();
        let z = after_ctrl_c(result, &cancel)?;
        let ids: Vec<String> = z
            .opaque_ids
            .iter()
            .map(|(t, id)| format!("{} plan id {id:#010x}", type_name(*t)))
            .collect();
        outln!(
            "uploaded the fence ({} items) and {} rally points; {}{}",
            z.fence_items,
            z.rally_items,
            if z.verified {
                "verified by download (compared by meaning)"
            } else {
                "not verified"
            },
            if ids.is_empty() {
                String::new()
            } else {
                format!("; {}", ids.join(", "))
            }
        )
    })
}

/// The mission type as the command line names it.
fn type_name(t: MavMissionType) -> &'static str {
    match t {
        MavMissionType::MAV_MISSION_TYPE_FENCE => "fence",
        MavMissionType::MAV_MISSION_TYPE_RALLY => "rally",
        MavMissionType::MAV_MISSION_TYPE_ALL => "all",
        _ => "mission",
    }
}

/// `mavplan download`.
///
/// Fails when no vehicle answers, the download fails, its mission breaks the mission
/// rules, or the file cannot be written.
pub fn download(args: DownloadArgs) -> anyhow::Result<()> {
    // An unknown extension fails before anything is asked of the vehicle.
    let format = Format::of_path(&args.output)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    let zones_only = matches!(args.list, ListType::Fence | ListType::Rally);
    if zones_only && format == Format::MissionJson {
        anyhow::bail!(
            "cannot write {}: a fence or rally download goes into a .plan or Mission Planner's .waypoints file",
            args.output.display()
        );
    }
    runtime()?.block_on(async {
        let cancel = ctrl_c_cancels();
        let mut vehicle = connect_signed(&args.link, &cancel).await?;
        let start = Instant::now();
        let bar = progress_bar("download");
        let result = vehicle
            .download_lists(args.list, &mut observe(&bar), &cancel)
            .await;
        bar.finish_and_clear();
        let lists = after_ctrl_c(result, &cancel)?;
        let mut items = Vec::new();
        let mut zones = mavplan::geofence::Zones::default();
        let mut summary = Vec::new();
        for (
            t,
            Downloaded {
                items: got,
                opaque_id,
            },
        ) in lists
        {
            summary.push(format!(
                "{} {} items, {}",
                type_name(t),
                got.len(),
                plan_id_text(opaque_id)
            ));
            let vehicle_items = |source| SessionError::Zones {
                what: type_name(t),
                source,
            };
            match t {
                MavMissionType::MAV_MISSION_TYPE_FENCE => {
                    if zones_only && format == Format::Waypoints {
                        items = got.clone();
                    }
                    zones.fence = Geofence::from_items(&got).map_err(vehicle_items)?;
                }
                MavMissionType::MAV_MISSION_TYPE_RALLY => {
                    if zones_only && format == Format::Waypoints {
                        items = got.clone();
                    }
                    zones.rally = rally_from_items(&got).map_err(vehicle_items)?;
                }
                _ => items = got,
            }
        }
        let mission = Mission::new(items).map_err(VehicleMission)?;
        if zones_only && format == Format::Waypoints {
            write_atomic(&args.output, formats::wpl::write_items(&mission).as_bytes())?;
        } else {
            // As the vehicle spells it: a PX4 mission has no home row.
            let doc = formats::Document {
                mission,
                autopilot: vehicle.found.autopilot.unwrap_or_default(),
                home: None,
                zones,
            };
            write_atomic(
                &args.output,
                formats::export_document(format, &doc).as_bytes(),
            )?;
            if format != Format::QgcPlan {
                for path in super::mission::write_side_files(&args.output, &doc.zones)? {
                    outln!("{} written", path.display())?;
                }
            }
        }
        outln!(
            "downloaded in {:.2} s to {}: {}{}",
            start.elapsed().as_secs_f64(),
            args.output.display(),
            summary.join("; "),
            drops_text(&vehicle),
        )
    })
}

/// `mavplan clear`.
pub fn clear(args: ClearArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let cancel = ctrl_c_cancels();
        let mut vehicle = connect_signed(&args.link, &cancel).await?;
        let clears = after_ctrl_c(
            vehicle.clear_lists(args.list, &mut |_| {}, &cancel).await,
            &cancel,
        )?;
        let what = match args.list {
            ListType::All => {
                format!("the mission, fence and rally points ({clears} MISSION_CLEAR_ALL)")
            }
            ListType::Mission => "the mission".into(),
            ListType::Fence => "the fence".into(),
            ListType::Rally => "the rally points".into(),
        };
        outln!(
            "cleared {what} of {}{}",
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_target_is_sys_colon_comp() {
        assert_eq!(
            parse_peer("1:190").unwrap(),
            Peer {
                system: 1,
                component: 190
            }
        );
        assert!(parse_peer("1").unwrap_err().contains("SYS:COMP"));
        assert!(parse_peer("1:300").unwrap_err().contains("SYS:COMP"));
    }
}
