//! `mavplan fly PLAN.json --url URL --out DIR`: flies a plan on time and records it.
//!
//! Owns the command's arguments, the files it reads (the plan, the mission) and writes
//! (flight.csv appended and flushed every second; flight.json and flight.svg at the end,
//! atomically), the live progress line and Ctrl-C. The flight itself is
//! [`mavplan::fly::flight`], driven over the link by [`mavplan::link::flying`].

use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;

use super::exit::Interrupted;
use super::io::{read_text, write_atomic};
use super::link::{connect_signed, ctrl_c_cancels, runtime, LinkArgs};
use super::parse_number;
use super::plots::{self, Chart, Series};
use mavplan::convert::figures::{figures_on, fitted_offset_s, Figures};
use mavplan::convert::{self, ConvertError, Options};
use mavplan::fly::energy::PlanEnergy;
use mavplan::fly::flight::{
    Config, EnergyRecord, Event, Flight, FlyError, How, LimitCheck, Sample,
};
use mavplan::fly::limits::{Peaks, DEFAULT_SHARE};
use mavplan::fly::mission::agree;
use mavplan::fly::pace::Gains;
use mavplan::fly::path::PlannedPath;
use mavplan::fly::pull::Pull;
use mavplan::formats::{self, Document, Format};
use mavplan::geo::LocalFrame;
use mavplan::link::flying::{self, Held};
use mavplan::plan::{parse_plan_json, LoadedPlan};
use mavplan::reference::Reference;
use mavplan::system::Timed;

/// The header of flight.csv.
pub const CSV_HEADER: &str = "t_s,lat_deg,lon_deg,alt_rel_m,east_m,north_m,plan_east_m,plan_north_m,along_error_m,cross_error_m,commanded_speed_mps,battery_v,battery_a,consumed_wh,fence_breached,fence_breaches";

/// `mavplan fly PLAN.json`.
///
/// Paced (the default) and `--no-pace` fly the mission in AUTO: if the link drops, the
/// vehicle flies the mission on, open loop. `--follow` streams setpoints and needs the
/// link for the whole flight: if it drops, the vehicle's own failsafe applies (it holds
/// the last position target; PX4 leaves OFFBOARD by its COM_OF_LOSS_T/COM_OBL_RC_ACT).
#[derive(Debug, Args)]
pub struct FlyArgs {
    /// A plan.json written by `mavplan plan`.
    pub plan: PathBuf,
    /// The mission to fly (.json, .waypoints or .plan); by default the converter's, with
    /// its default settings, from the plan.
    #[arg(long)]
    pub mission_file: Option<PathBuf>,
    /// Arm and start the vehicle (ArduPilot: GUIDED, arm, take off, AUTO; PX4: arm,
    /// MISSION_START); without it, wait for the pilot to.
    #[arg(long)]
    pub arm: bool,
    /// Fly the mission open loop: record only, no speed commands.
    #[arg(long, conflicts_with = "follow")]
    pub no_pace: bool,
    /// Stream the plan as position+velocity setpoints (ArduPilot GUIDED, PX4 OFFBOARD)
    /// instead of flying the mission. Needs the link throughout: on link loss the
    /// vehicle's failsafe applies; Ctrl-C switches it to LOITER/HOLD.
    #[arg(long)]
    pub follow: bool,
    /// With `--follow`: the airframe's linear drag per unit of mass, 1/s (at the plan's
    /// cruise speed). PX4: each target's acceleration gets this times its velocity added,
    /// the thrust the drag takes (SIH: SIH_KDV / SIH_MASS = 1.0). ArduCopter: the stream
    /// is offset by the lag GUIDED's velocity integral learns the drag with, predicted
    /// through the PSC_* gains read (ArduPilot SITL's quad: 0.445 at 8.5 m/s, 0.2 at
    /// 1.5 m/s). 0 sends the reference as it is.
    #[arg(long, default_value_t = 0.0, value_parser = parse_drag, requires = "follow")]
    pub drag_per_s: f64,
    /// With `--follow`: move each target on by this share of the vehicle's last reported
    /// error from the plan (at most 2 m): the autopilot's position gain raised by that
    /// share without setting a parameter (PX4 SIH: 2, its estimate wandering against
    /// MPC_XY_P 0.95 /s). 0 streams the reference alone.
    #[arg(long, default_value_t = 0.0, value_parser = parse_pull, requires = "follow")]
    pub pull: f64,
    /// How long to wait for the pilot to start (or for arming to be allowed), seconds.
    #[arg(long, default_value_t = 600.0, value_parser = parse_wait)]
    pub wait_s: f64,
    /// The fastest ground speed the pacing loop commands (default: the scenario's
    /// max_speed_mps).
    #[arg(long, value_parser = parse_speed)]
    pub max_speed_mps: Option<f64>,
    /// Before arming, refuse a plan whose peak speed, acceleration or jerk needs more than
    /// this share of a bound the vehicle's parameters set for the mode it will fly.
    #[arg(long, default_value_t = DEFAULT_SHARE, value_parser = parse_share)]
    pub limit_share: f64,
    /// Fly a plan beyond the vehicle's limits anyway (they are still read and what is
    /// exceeded is said).
    #[arg(long)]
    pub no_limit_check: bool,
    /// With a zoned plan, fly without checking that the vehicle holds the plan's fence and
    /// has it enabled (said on the terminal).
    #[arg(long)]
    pub no_fence_check: bool,
    /// Folder for flight.csv, flight.json and flight.svg.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub link: LinkArgs,
}

fn parse_wait(text: &str) -> Result<f64, String> {
    parse_number(
        text,
        |v| (0.0..=86_400.0).contains(&v),
        "a wait of 0 to 86400 s",
    )
}

fn parse_share(text: &str) -> Result<f64, String> {
    parse_number(text, |v| v > 0.0 && v <= 1.0, "a share above 0, at most 1")
}

fn parse_drag(text: &str) -> Result<f64, String> {
    parse_number(
        text,
        |v| (0.0..=10.0).contains(&v),
        "a drag of 0 to 10 per second",
    )
}

fn parse_pull(text: &str) -> Result<f64, String> {
    parse_number(text, |v| (0.0..=3.0).contains(&v), "a share of 0 to 3")
}

fn parse_speed(text: &str) -> Result<f64, String> {
    parse_number(text, |v| v > 0.0, "a speed > 0 m/s")
}

/// flight.json.
#[derive(Debug, Serialize)]
struct FlightRecord {
    kind: &'static str,
    time_zero_s: Option<f64>,
    /// The clock offset that best fits the record, from the loop's own time zero (the
    /// clock flown).
    fitted_offset_s: Option<f64>,
    max_deviation_m: Option<f64>,
    rms_deviation_m: Option<f64>,
    path_deviation_m: Option<f64>,
    arrival_error_s: Option<f64>,
    samples: usize,
    speed_commands: u32,
    rejected_commands: u32,
    /// The vehicle's consumption from time zero to T, Wh.
    consumed_wh: Option<f64>,
    /// The plan's propulsion + UAV computing, Wh (rotary model only).
    plan_wh: Option<f64>,
    /// The report the consumption came from.
    source: Option<&'static str>,
    /// The fence's breaches (a zoned plan only).
    #[serde(skip_serializing_if = "Option::is_none")]
    fence: Option<super::fly_fence::FenceJson>,
}

/// The mission to fly and the conventions it is written in.
fn mission_for(loaded: &LoadedPlan, file: Option<&Path>) -> anyhow::Result<Document> {
    let Some(path) = file else {
        let exported = convert::export(loaded, None, &Options::default())
            .context("cannot convert the plan into a mission")?;
        let c = exported.converted;
        return Ok(Document {
            mission: c.mission,
            autopilot: c.autopilot,
            home: Some(c.home),
            zones: Default::default(),
        });
    };
    let format =
        Format::of_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let text = read_text(path)?;
    formats::import_document(format, &text, None)
        .with_context(|| format!("cannot read {}", path.display()))
}

/// The CSV row of `s`: empty fields for what is not known yet.
fn csv_row(s: &Sample) -> String {
    let opt =
        |v: Option<f64>, digits: usize| v.map_or_else(String::new, |v| format!("{v:.digits$}"));
    let plan = s.plan_m;
    format!(
        "{:.3},{:.7},{:.7},{:.2},{:.3},{:.3},{},{},{},{},{},{},{},{},{},{}",
        s.fix.time_s,
        s.fix.lat_deg,
        s.fix.lon_deg,
        s.fix.alt_rel_m,
        s.position_m[0],
        s.position_m[1],
        opt(plan.map(|p| p[0]), 3),
        opt(plan.map(|p| p[1]), 3),
        opt(s.along_error_m, 3),
        opt(s.cross_error_m, 3),
        opt(s.commanded_mps, 2),
        opt(s.battery_v, 3),
        opt(s.battery_a, 3),
        opt(s.consumed_wh, 4),
        s.fence_breached.map_or("", |b| if b { "1" } else { "0" }),
        s.fence_breaches.map_or_else(String::new, |n| n.to_string()),
    )
}

/// flight.csv, flushed at most a second after each row.
struct Csv {
    file: BufWriter<File>,
    path: PathBuf,
    flushed: Instant,
}

impl Csv {
    fn create(path: PathBuf) -> anyhow::Result<Self> {
        let file =
            File::create(&path).with_context(|| format!("cannot write {}", path.display()))?;
        let mut csv = Self {
            file: BufWriter::new(file),
            path,
            flushed: Instant::now(),
        };
        csv.write(CSV_HEADER)?;
        csv.flush()?;
        Ok(csv)
    }

    fn write(&mut self, row: &str) -> anyhow::Result<()> {
        writeln!(self.file, "{row}")
            .with_context(|| format!("cannot write {}", self.path.display()))?;
        if self.flushed.elapsed() >= Duration::from_secs(1) {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        self.flushed = Instant::now();
        self.file
            .flush()
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

/// A live line on a terminal, hidden otherwise.
fn progress_line() -> ProgressBar {
    let bar = ProgressBar::new_spinner();
    if !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("fly {spinner} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

/// A line on stderr, above the progress line when there is one.
fn say(bar: &ProgressBar, text: &str) {
    if bar.is_hidden() {
        eprintln!("{text}");
    } else {
        bar.println(text);
    }
}

fn progress_text(s: &Sample, duration_s: f64) -> String {
    match (s.plan_t_s, s.along_error_m, s.cross_error_m) {
        (Some(t), Some(along), Some(cross)) => format!(
            "t {t:.1}/{duration_s:.0} s, behind {along:+.2} m, off path {cross:+.2} m{}",
            s.commanded_mps
                .map_or_else(String::new, |v| format!(", {v:.2} m/s"))
        ),
        _ => format!("before q0, {:.1} m up", s.fix.alt_rel_m),
    }
}

/// flight.svg: the planned and flown paths, and the distance from the plan against time.
fn flight_svg(plan: Timed<'_>, samples: &[Sample]) -> anyhow::Result<String> {
    let planned: Vec<(f64, f64)> = plan.points_m.iter().map(|p| (p[0], p[1])).collect();
    let flown: Vec<(f64, f64)> = samples
        .iter()
        .map(|s| (s.position_m[0], s.position_m[1]))
        .collect();
    let deviation: Vec<(f64, f64)> = samples
        .iter()
        .filter_map(|s| {
            let (t, p) = (s.plan_t_s?, s.plan_m?);
            let d = (s.position_m[0] - p[0]).hypot(s.position_m[1] - p[1]);
            (t >= 0.0 && t <= plan.end_s()).then_some((t, d))
        })
        .collect();
    let map = plots::render(&Chart {
        title: "Planned and flown path",
        x_label: "east (m)",
        y_label: "north (m)",
        series: vec![
            Series {
                name: "flown".into(),
                points: flown,
            },
            Series {
                name: "planned".into(),
                points: planned,
            },
        ],
        markers: Vec::new(),
        outlines: Vec::new(),
        equal_axes: true,
    })?;
    let against_time = plots::render(&Chart {
        title: "Distance from the plan at the same plan time",
        x_label: "plan time (s)",
        y_label: "deviation (m)",
        series: vec![Series {
            name: "deviation".into(),
            points: deviation,
        }],
        markers: Vec::new(),
        outlines: Vec::new(),
        equal_axes: false,
    })?;
    // Two charts stacked in one document.
    Ok(format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"1280\">\n<g>{map}</g>\n<g transform=\"translate(0,640)\">{against_time}</g>\n</svg>\n"
    ))
}

/// `mavplan fly`.
///
/// Fails with bad input when the plan or mission cannot be read or disagree; with a
/// vehicle or link failure when the vehicle cannot be found, will not start, is far from
/// the take-off point, stops reporting, or does not reach qF; interrupted on Ctrl-C. What
/// was recorded stays in `--out`.
pub fn run(args: FlyArgs) -> anyhow::Result<()> {
    let text = read_text(&args.plan)?;
    let loaded = parse_plan_json(&text)
        .with_context(|| format!("{} is not a usable plan.json", args.plan.display()))?;
    let origin = loaded.scenario.origin.ok_or(ConvertError::NoOrigin)?;
    let frame = LocalFrame::new(origin);
    let doc = mission_for(&loaded, args.mission_file.as_deref())?;
    let points = loaded.trajectory();
    let plan = Timed {
        points_m: &points,
        slot_s: loaded.scenario.slot_s(),
    };
    let (q0, qf) = (points[0], points[points.len() - 1]);
    let dynamics = loaded.scenario.airframe.dynamics;
    let agreed =
        agree(&doc.mission, &frame, q0, qf).context("the mission does not fly the plan")?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let how = if args.follow {
        How::Follow
    } else if args.no_pace {
        How::Record
    } else {
        How::Pace
    };
    runtime()?.block_on(async {
        let cancel = ctrl_c_cancels();
        let mut vehicle = connect_signed(&args.link, &cancel).await?;
        let status = flying::status(&mut vehicle, Duration::from_secs(3)).await?;
        if how != How::Follow {
            let held = flying::hold(
                &mut vehicle,
                &doc.mission,
                doc.autopilot,
                doc.home,
                status,
                &mut |_| {},
                &cancel,
            )
            .await;
            let held = match held {
                Err(err) if *cancel.borrow() => {
                    return Err(anyhow::Error::new(err).context(Interrupted))
                }
                other => other?,
            };
            match held {
                Held::Already => outln!("the vehicle already holds the mission")?,
                Held::Uploaded(r) => outln!("uploaded and verified {} items", r.items)?,
            }
        }
        super::fly_fence::check(
            &mut vehicle,
            &loaded,
            &frame,
            &doc,
            &points,
            args.no_fence_check,
            &cancel,
        )
        .await?;
        let config = Config {
            autopilot: vehicle.found.autopilot,
            how,
            arm: args.arm,
            wait: Duration::from_secs_f64(args.wait_s),
            max_speed_mps: args.max_speed_mps.unwrap_or(loaded.scenario.max_speed_mps),
            gains: Gains::default(),
            frame: frame.clone(),
            path: PlannedPath::new(plan),
            reference: Reference::new(plan, dynamics.start_at_rest, dynamics.end_at_rest),
            mission: agreed,
            plan_energy: PlanEnergy::of(&loaded),
            limits: LimitCheck {
                peaks: Peaks::of(&loaded.scenario, &points),
                share: args.limit_share,
                enforce: !args.no_limit_check,
            },
            watch_fence: !loaded.scenario.fence.is_empty(),
            drag_per_s: args.drag_per_s,
            pull: Pull { share: args.pull },
        };
        let mut flight = Flight::new(config, Instant::now());
        let mut csv = Csv::create(args.out.join("flight.csv"))?;
        let bar = progress_line();
        let mut samples: Vec<Sample> = Vec::new();
        let mut written: anyhow::Result<()> = Ok(());
        let mut shown = Instant::now();
        let mut last_text = String::new();
        let driven = flying::fly(
            &mut vehicle,
            &mut flight,
            &mut |event| match event {
                Event::Sample(s) => {
                    if written.is_ok() {
                        written = csv.write(&csv_row(s));
                    }
                    if shown.elapsed() >= Duration::from_millis(200) {
                        shown = Instant::now();
                        bar.set_message(progress_text(s, plan.end_s()));
                    }
                    samples.push(*s);
                }
                Event::Said(text) => say(&bar, text),
                Event::TimeZero(t) => say(&bar, &format!("passed q0 at vehicle time {t:.2} s")),
                // A text the vehicle repeats (PX4 says some 10 times a second) is shown once.
                Event::VehicleText(text) if *text == last_text => {
                    tracing::debug!("vehicle, again: {text}");
                }
                Event::VehicleText(text) => {
                    tracing::info!("vehicle: {text}");
                    say(&bar, &format!("vehicle: {text}"));
                    last_text.clone_from(text);
                }
            },
            &cancel,
        )
        .await;
        bar.finish_and_clear();
        let flushed = csv.flush();
        let record = finish(&args.out, plan, &samples, &flight);
        driven?;
        written?;
        flushed?;
        let (figures, fitted, energy) = record?;
        say(&bar, &energy_line(&energy));
        let report = figures.map_or_else(
            || "no figures (the flight did not pass q0 and reach qF)".to_string(),
            |f| {
                format!(
                    "max {:.2} m, rms {:.2} m, path {:.2} m, arrival {} on the clock flown \
                     (the record fits it best {})",
                    f.max_deviation_m,
                    f.rms_deviation_m,
                    f.path_deviation_m,
                    f.arrival_error_s
                        .map_or_else(|| "never within 2 m of qF".into(), |a| format!("{a:+.2} s")),
                    fitted.map_or_else(|| "at no offset".into(), |o| format!("{o:+.2} s off it"))
                )
            },
        );
        let counts = flight.counts();
        match flight.outcome().cloned() {
            Some(Ok(())) => outln!(
                "flown to qF: {report}; {} speed commands; recorded in {}",
                counts.speed_commands,
                args.out.display()
            ),
            Some(Err(FlyError::Interrupted)) => {
                Err(anyhow::Error::new(Interrupted).context(format!(
                    "flight stopped: {report}; recorded in {}",
                    args.out.display()
                )))
            }
            // Refused before arming: nothing was flown.
            Some(Err(
                err @ (FlyError::BeyondLimits { .. } | FlyError::ParamsUnanswered { .. }),
            )) => Err(anyhow::Error::new(err)),
            Some(Err(err)) => Err(anyhow::Error::new(err).context(format!(
                "flight failed ({report}; recorded in {})",
                args.out.display()
            ))),
            None => Err(anyhow::anyhow!("the flight loop ended without an outcome")),
        }
    })
}

/// How the vehicle's consumption compares with the plan's, in a line.
fn energy_line(e: &EnergyRecord) -> String {
    let Some(consumed) = e.consumed_wh else {
        return "energy from q0 to T: not measured (the vehicle reported no energy, charge with a \
                measured current, or current and voltage over the span)"
            .into();
    };
    let source = e.source.map_or("", |s| s.name());
    match e.plan_wh {
        Some(plan) => format!(
            "energy from q0 to T: the vehicle drew {consumed:.3} Wh ({source}), the plan \
             predicts {plan:.3} Wh ({:+.1}%)",
            100.0 * (consumed / plan - 1.0)
        ),
        None => format!("energy from q0 to T: the vehicle drew {consumed:.3} Wh ({source})"),
    }
}

/// Writes flight.json and flight.svg for what was recorded; the figures, when the record
/// has them, and the energy.
fn finish(
    out: &Path,
    plan: Timed<'_>,
    samples: &[Sample],
    flight: &Flight,
) -> anyhow::Result<(Option<Figures>, Option<f64>, EnergyRecord)> {
    let track: Vec<[f64; 3]> = samples
        .iter()
        .map(|s| [s.fix.time_s, s.position_m[0], s.position_m[1]])
        .collect();
    // The figures on the clock flown (the loop's time zero, the stream's plan time 0);
    // the offset that best fits the record beside it.
    let flown = flight.time_zero_s();
    let figures = flown.and_then(|t0| figures_on(&track, plan, t0).ok());
    let fitted = fitted_offset_s(&track, plan, flown);
    let counts = flight.counts();
    let energy = flight.energy();
    let record = FlightRecord {
        kind: "flight",
        time_zero_s: flown,
        fitted_offset_s: fitted,
        max_deviation_m: figures.map(|f| f.max_deviation_m),
        rms_deviation_m: figures.map(|f| f.rms_deviation_m),
        path_deviation_m: figures.map(|f| f.path_deviation_m),
        arrival_error_s: figures.and_then(|f| f.arrival_error_s),
        samples: samples.len(),
        speed_commands: counts.speed_commands,
        rejected_commands: counts.rejected_commands,
        consumed_wh: energy.consumed_wh,
        plan_wh: energy.plan_wh,
        source: energy.source.map(|s| s.name()),
        fence: super::fly_fence::record(flight),
    };
    write_atomic(
        &out.join("flight.json"),
        formats::to_pretty_json(&record).as_bytes(),
    )?;
    write_atomic(
        &out.join("flight.svg"),
        flight_svg(plan, samples)?.as_bytes(),
    )?;
    Ok((figures, fitted, energy))
}
