//! Exit codes, decided in this one place from the types of the error and its causes
//! (ripgrep's `main`), and how an error is printed.
//!
//! - 0: success, also when stdout is closed under us (`mavplan sweep … | head -1`).
//! - 1: the work failed (solver, converter, link, vehicle) or mavplan itself is at fault.
//! - 2: bad input: a scenario, plan.json or mission file that cannot be used, a start
//!   trajectory the scenario cannot fly, a file that cannot be read, a mission that does
//!   not fit the link, a signing key that cannot be used, a mission that does not fly the
//!   plan (`fly`), an argument (clap's own code).
//! - 130: Ctrl-C. During a link operation it cancels the operation (the vehicle is told)
//!   and the command ends with 130 and what the operation reached; elsewhere the default
//!   signal action ends the process, which the shell reports as 130 too.

use std::error::Error;
use std::process::ExitCode;

use mavplan::airframe::BatteryError;
use mavplan::convert::ConvertError;
use mavplan::fly::flight::FlyError;
use mavplan::fly::mission::MissionPlanError;
use mavplan::formats::FormatError;
use mavplan::mission::MissionError;
use mavplan::mock::sim_vehicle::UnknownParam;
use mavplan::plan::PlanError;
use mavplan::planner::job::StartError;
use mavplan::scenario::ScenarioError;
use mavplan::wire::protocol::ProtoError;

use super::io::ReadError;
use super::keys::SigningArgError;

/// The work failed.
pub const EXIT_FAILURE: u8 = 1;
/// The input is wrong.
pub const EXIT_INPUT: u8 = 2;
/// Ctrl-C (128 + SIGINT, as a shell reports a process the signal ended).
pub const EXIT_INTERRUPTED: u8 = 130;

/// Stdout was closed by its reader: the command ends quietly, with success.
#[derive(Debug, thiserror::Error)]
#[error("stdout is closed")]
pub struct StdoutClosed;

/// The vehicle's downloaded items break the mission rules: the vehicle's fault, not the
/// user's input (exit 1, though the [`MissionError`] it wraps is input anywhere else).
#[derive(Debug, thiserror::Error)]
#[error("the vehicle's mission breaks the mission rules")]
pub struct VehicleMission(#[source] pub MissionError);

/// Ctrl-C ended the command (the error it wraps, if any, says what was reached).
#[derive(Debug, thiserror::Error)]
#[error("interrupted (Ctrl-C)")]
pub struct Interrupted;

/// Prints a command-line parse error (or `--help`, `--version`) as clap does and returns
/// clap's code: 2 for bad arguments, 0 for help.
pub fn usage(err: &clap::Error) -> ExitCode {
    // Nothing is left to tell if the terminal itself cannot be written.
    let _ = err.print();
    ExitCode::from(if err.use_stderr() { EXIT_INPUT } else { 0 })
}

/// Prints `err` on stderr (nothing for a closed stdout) and returns its exit code.
pub fn report(err: &anyhow::Error) -> ExitCode {
    let code = code(err);
    match code {
        0 => {}
        EXIT_INTERRUPTED => eprintln!("{}", message(err)),
        _ => eprintln!("error: {}", message(err)),
    }
    ExitCode::from(code)
}

/// The exit code for `err`: Ctrl-C and a closed stdout wherever they are in it; otherwise
/// the outermost error of a known type decides, and an error of no known type is a failure.
fn code(err: &anyhow::Error) -> u8 {
    if err.downcast_ref::<Interrupted>().is_some() {
        return EXIT_INTERRUPTED;
    }
    if err.downcast_ref::<StdoutClosed>().is_some() {
        return 0;
    }
    err.chain().find_map(classify).unwrap_or(EXIT_FAILURE)
}

/// The exit code one cause decides, if its type is one that decides.
fn classify(e: &(dyn Error + 'static)) -> Option<u8> {
    let input = e.is::<ReadError>()
        || e.is::<ScenarioError>()
        || e.is::<PlanError>()
        || e.is::<FormatError>()
        || e.is::<MissionError>()
        || e.is::<MissionPlanError>()
        || e.is::<StartError>()
        || e.is::<SigningArgError>()
        || e.is::<BatteryError>()
        || e.is::<UnknownParam>()
        || e.is::<mavplan::fly::fence::FenceRefusal>();
    if input {
        return Some(EXIT_INPUT);
    }
    if let Some(FlyError::BeyondLimits { .. }) = e.downcast_ref::<FlyError>() {
        return Some(EXIT_INPUT);
    }
    if e.is::<VehicleMission>() {
        return Some(EXIT_FAILURE);
    }
    if let Some(e) = e.downcast_ref::<ConvertError>() {
        return Some(match e {
            ConvertError::TooFewPoints(_)
            | ConvertError::BadPoint { .. }
            | ConvertError::BadOption { .. }
            | ConvertError::MaxItemsTooSmall { .. }
            | ConvertError::FenceItems { .. }
            | ConvertError::Fence { .. }
            | ConvertError::NoOrigin => EXIT_INPUT,
            // The converter's own items: a fault of mavplan, not of the plan.
            ConvertError::Mission(_) | ConvertError::Replay(_) | ConvertError::Figures(_) => {
                EXIT_FAILURE
            }
        });
    }
    if let Some(e) = e.downcast_ref::<ProtoError>() {
        return Some(match e {
            ProtoError::DoesNotFit(_) => EXIT_INPUT,
            _ => EXIT_FAILURE,
        });
    }
    None
}

/// The error and its causes joined by ": ", as `{:#}` prints them, leaving out a cause
/// whose text the message already ends with (an `#[error("…: {0}")]` over its `#[source]`).
fn message(err: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in err.chain() {
        let part = cause.to_string();
        if text.ends_with(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn the_outermost_known_type_decides() {
        let format = anyhow::Error::new(FormatError::Extension("kml".into())).context("x.kml");
        assert_eq!(code(&format), EXIT_INPUT);
        // The converter's MissionError is its own fault, not the user's.
        let fault = anyhow::Error::new(ConvertError::Mission(MissionError::TooMany {
            count: 70_000,
        }));
        assert_eq!(code(&fault), EXIT_FAILURE);
        let bare = anyhow::Error::new(std::io::Error::other("disk full")).context("cannot write");
        assert_eq!(code(&bare), EXIT_FAILURE);
        let cancelled = Err::<(), _>(bare).context(Interrupted).unwrap_err();
        assert_eq!(code(&cancelled), EXIT_INTERRUPTED);
        let closed = anyhow::Error::new(StdoutClosed).context("printing the table");
        assert_eq!(code(&closed), 0);
    }

    #[test]
    fn a_cause_the_message_already_ends_with_is_printed_once() {
        let err = anyhow::Error::new(ConvertError::Mission(MissionError::TooMany {
            count: 70_000,
        }))
        .context("converting");
        let text = message(&err);
        let once = MissionError::TooMany { count: 70_000 }.to_string();
        assert_eq!(text, format!("converting: mission: {once}"));
    }
}
