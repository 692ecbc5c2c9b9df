//! The flight's battery: the streams it asks for, the reports it meters, the fields each
//! sample carries, and the warning when consumption runs ahead of the plan's.

use super::{Command, Event, Flight, Sample, TELEMETRY_HZ};
use crate::fly::energy::{running_ahead, Meter, Report, Source};
use crate::fly::Stream;

/// BATTERY_STATUS and SYS_STATUS are asked for at this rate, Hz (ArduPilot's and PX4's
/// default for the extended status group is 1–2 Hz).
pub const POWER_HZ: f64 = 2.0;

/// The flight's metering of the battery.
#[derive(Debug, Clone, Default)]
pub(super) struct Power {
    meter: Meter,
    /// Consumption has been warned of as running ahead of the plan.
    warned: bool,
}

/// What flight.json says of the energy: the vehicle's consumption from the flight's time
/// zero to T beside the plan's prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyRecord {
    /// Drawn from `t0` to `t0 + T` by the vehicle's report, Wh (`None` when its reports do
    /// not cover that span).
    pub consumed_wh: Option<f64>,
    /// The plan's propulsion + UAV computing, Wh (`None` for the paper model).
    pub plan_wh: Option<f64>,
    /// Which report the consumption came from.
    pub source: Option<Source>,
}

impl Flight {
    /// Asks for position reports and for the battery's, and for FENCE_STATUS when the
    /// breaches are read from it.
    pub(super) fn ask_streams(&mut self) {
        let fence = self
            .asks_fence_status()
            .then_some((Stream::FenceStatus, super::FENCE_HZ));
        for (message, hz) in [
            (Stream::Positions, TELEMETRY_HZ),
            (Stream::Battery, POWER_HZ),
            (Stream::System, POWER_HZ),
        ]
        .into_iter()
        .chain(fence)
        {
            self.outbox.push_back(Command::Stream { message, hz });
        }
    }

    /// Meters a battery report at the vehicle time of the last position fix (the
    /// messages carry no time of their own).
    pub(super) fn on_power(&mut self, report: &Report) {
        let Some((fix, _)) = self.last_fix else {
            return;
        };
        self.power.meter.report(fix.time_s, report);
        let (Some(t0), Some(plan)) = (self.time_zero_s, &self.config.plan_energy) else {
            return;
        };
        let Some((consumed_j, _)) = self.power.meter.consumed_since_j(t0) else {
            return;
        };
        let t = fix.time_s - t0;
        if t > plan.duration_s() || self.power.warned {
            return;
        }
        if let Some(ratio) = running_ahead(consumed_j, plan, t) {
            self.power.warned = true;
            self.events.push_back(Event::Said(format!(
                "warning: the battery has given {:.2} Wh since q0, {:.0}% more than the plan's \
                 {:.2} Wh by plan time {t:.0} s",
                consumed_j / 3600.0,
                100.0 * (ratio - 1.0),
                plan.at(t) / 3600.0
            )));
        }
    }

    /// The battery's fields of a sample: the last voltage and current, and the energy
    /// drawn since time zero.
    pub(super) fn power_fields(&self, sample: &mut Sample) {
        let (v, a) = self.power.meter.latest();
        sample.battery_v = v;
        sample.battery_a = a;
        sample.consumed_wh = self
            .time_zero_s
            .and_then(|t0| self.power.meter.consumed_since_j(t0))
            .map(|(j, _)| j / 3600.0);
    }

    /// The energy from the flight's own time zero (the clock it flew on, which its end
    /// waits T and more past) to T after it.
    pub fn energy(&self) -> EnergyRecord {
        let plan = self.config.plan_energy.as_ref();
        let span = self.time_zero_s.and_then(|t0| {
            let end = t0 + self.config.path.duration_s();
            self.power.meter.consumed_j(t0, end)
        });
        EnergyRecord {
            consumed_wh: span.map(|(j, _)| j / 3600.0),
            plan_wh: plan.map(|p| p.total_j() / 3600.0),
            source: span.map(|(_, s)| s),
        }
    }
}
