//! `mavplan signing setup`: give the vehicle our signing key with SETUP_SIGNING (or turn
//! signing off), then confirm by an exchange. Where the key comes from is [`super::keys`].

use std::time::Duration;

use anyhow::Context;
use clap::{Args, Subcommand};
use mavplan::link::transport;
use mavplan::wire::connection;
use mavplan::wire::signing::SecretKey;

use super::keys::SigningArgError;
use super::link::{after_ctrl_c, connect, ctrl_c_cancels, drops_text, runtime, LinkArgs};

/// `mavplan signing …`.
#[derive(Debug, Subcommand)]
pub enum SigningCommand {
    /// Give the vehicle our key with SETUP_SIGNING, then confirm by a signed exchange. The
    /// key travels in the clear: do it over a link you trust, e.g. USB.
    Setup(SetupArgs),
}

/// `mavplan signing setup`.
#[derive(Debug, Args)]
pub struct SetupArgs {
    #[command(flatten)]
    pub link: LinkArgs,
    /// Turn signing off instead: an all-zero key and timestamp, signed with the key given
    /// (a vehicle with a key takes SETUP_SIGNING only signed with it).
    #[arg(long)]
    pub disable: bool,
}

/// Runs a `mavplan signing` command.
pub fn run(command: SigningCommand) -> anyhow::Result<()> {
    match command {
        SigningCommand::Setup(args) => setup(args),
    }
}

/// `mavplan signing setup`.
fn setup(args: SetupArgs) -> anyhow::Result<()> {
    let signing = args.link.signing.link_signing()?;
    if signing.is_none() && !args.disable {
        return Err(SigningArgError::NoKey.into());
    }
    let wait = Duration::from_millis(args.link.heartbeat_wait_ms);
    runtime()?.block_on(async {
        let cancel = ctrl_c_cancels();
        if args.disable {
            let mut vehicle = connect(&args.link, signing, &cancel).await?;
            vehicle.send_setup_signing(&SecretKey::DISABLED, 0).await?;
            vehicle.connection.set_signing(None);
            let result = vehicle.download(&mut |_| {}, &cancel).await;
            let items = after_ctrl_c(result, &cancel)
                .context("the vehicle does not answer unsigned requests: signing may still be on")?
                .items;
            return outln!(
                "signing turned off on {}: it answers unsigned requests ({} mission items)",
                vehicle.found.target,
                items.len()
            );
        }
        let mut vehicle = connect(&args.link, None, &cancel).await?;
        let Some(signing) = signing else {
            return Err(SigningArgError::NoKey.into());
        };
        let target = vehicle.found.target;
        let key = signing.key().clone();
        vehicle
            .send_setup_signing(&key, connection::clock_timestamp())
            .await?;
        vehicle.connection.set_signing(Some(signing));
        let not_taken = "the vehicle did not take the key (if it has another, turn that off first with --disable and that key)";
        transport::find_target(&mut vehicle.connection, Some(target), wait)
            .await
            .context(not_taken)?;
        let result = vehicle.download(&mut |_| {}, &cancel).await;
        let items = after_ctrl_c(result, &cancel).context(not_taken)?.items;
        outln!(
            "signing key set on {target}: a signed download answered ({} mission items){}",
            items.len(),
            drops_text(&vehicle)
        )
    })
}
