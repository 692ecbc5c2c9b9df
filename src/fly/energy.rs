//! The flight's energy: what the vehicle says its battery gave from time zero to T, beside
//! what the plan predicts for the same span.
//!
//! Owns the three ways a vehicle reports consumption, best first ([`Source`]):
//! BATTERY_STATUS `energy_consumed` (a counter, ArduPilot), its `current_consumed` with the
//! voltage (PX4 sends `energy_consumed` = −1), and SYS_STATUS current and voltage integrated
//! over the vehicle's time; the plan's own cumulative energy ([`PlanEnergy`]) and the test
//! for consumption running ahead of it. Must not: know MAVLink's units or spelling (the
//! link decodes hJ, mAh, cA and mV into [`Report`]'s SI), read the clock, or print.

use crate::airframe::Propulsion;
use crate::plan::LoadedPlan;
use crate::system;

/// One battery report, in SI units; a field the vehicle marks unknown is `None`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Report {
    /// BATTERY_STATUS.
    Battery {
        /// The battery's voltage, V.
        voltage_v: Option<f64>,
        /// The current drawn, A.
        current_a: Option<f64>,
        /// Charge drawn since boot, mAh.
        consumed_mah: Option<f64>,
        /// Energy drawn since boot, J.
        consumed_j: Option<f64>,
    },
    /// SYS_STATUS.
    System {
        /// The battery's voltage, V.
        voltage_v: Option<f64>,
        /// The current drawn, A.
        current_a: Option<f64>,
    },
}

/// Where the consumed energy came from, best first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Source {
    /// BATTERY_STATUS `energy_consumed` (hJ), the vehicle's own energy counter.
    EnergyConsumed,
    /// BATTERY_STATUS `current_consumed` (mAh), each step times the voltage then.
    CurrentConsumed,
    /// SYS_STATUS `current_battery` (cA) times `voltage_battery` (mV), integrated.
    SysStatus,
}

impl Source {
    /// The name flight.json's `source` gives.
    pub fn name(self) -> &'static str {
        match self {
            Source::EnergyConsumed => "battery_status.energy_consumed",
            Source::CurrentConsumed => "battery_status.current_consumed",
            Source::SysStatus => "sys_status.current_battery",
        }
    }

    const ALL: [Source; 3] = [
        Source::EnergyConsumed,
        Source::CurrentConsumed,
        Source::SysStatus,
    ];
}

/// Cumulative energy against vehicle time, J, one source's.
#[derive(Debug, Clone, Default, PartialEq)]
struct Series {
    points: Vec<(f64, f64)>,
}

impl Series {
    fn push(&mut self, time_s: f64, cumulative_j: f64) {
        match self.points.last() {
            // Reports stamped at one vehicle time (between two position fixes): the latest.
            Some(&(t, _)) if time_s <= t => {
                if let Some(last) = self.points.last_mut() {
                    last.1 = cumulative_j;
                }
            }
            _ => self.points.push((time_s, cumulative_j)),
        }
    }

    fn last(&self) -> Option<(f64, f64)> {
        self.points.last().copied()
    }

    /// The cumulative energy at `time_s`, linear between reports; `None` outside them.
    fn at(&self, time_s: f64) -> Option<f64> {
        let i = self.points.partition_point(|&(t, _)| t < time_s);
        let &(t1, e1) = self.points.get(i)?;
        if t1 == time_s {
            return Some(e1);
        }
        let &(t0, e0) = self.points.get(i.checked_sub(1)?)?;
        Some(e0 + (e1 - e0) * (time_s - t0) / (t1 - t0))
    }
}

/// The vehicle's consumption, from every source it reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Meter {
    energy_consumed: Series,
    current_consumed: Series,
    sys_status: Series,
    /// The last BATTERY_STATUS charge and voltage, for the next mAh step.
    last_mah: Option<(f64, f64)>,
    /// The last SYS_STATUS (time, power), for the next integration step.
    last_power: Option<(f64, f64)>,
    voltage_v: Option<f64>,
    current_a: Option<f64>,
}

impl Meter {
    /// Takes a report that arrived at vehicle time `time_s` (the latest position fix's).
    pub fn report(&mut self, time_s: f64, report: &Report) {
        match *report {
            Report::Battery {
                voltage_v,
                current_a,
                consumed_mah,
                consumed_j,
            } => {
                self.note(voltage_v, current_a);
                if let Some(j) = consumed_j {
                    self.energy_consumed.push(time_s, j);
                }
                if let (Some(mah), Some(v)) = (consumed_mah, voltage_v) {
                    let base = self.current_consumed.last().map_or(0.0, |(_, e)| e);
                    // Each step of charge at the mean of its end voltages: 1 mAh = 3.6 C.
                    let step_j = match self.last_mah {
                        Some((mah0, v0)) => (mah - mah0) * 3.6 * 0.5 * (v + v0),
                        None => mah * 3.6 * v,
                    };
                    self.current_consumed.push(time_s, base + step_j);
                    self.last_mah = Some((mah, v));
                }
            }
            Report::System {
                voltage_v,
                current_a,
            } => {
                self.note(voltage_v, current_a);
                let (Some(v), Some(a)) = (voltage_v, current_a) else {
                    return;
                };
                let power_w = v * a;
                let base = self.sys_status.last().map_or(0.0, |(_, e)| e);
                let step_j = match self.last_power {
                    Some((t0, p0)) if time_s > t0 => 0.5 * (power_w + p0) * (time_s - t0),
                    _ => 0.0,
                };
                self.sys_status.push(time_s, base + step_j);
                self.last_power = Some((time_s, power_w));
            }
        }
    }

    fn note(&mut self, voltage_v: Option<f64>, current_a: Option<f64>) {
        self.voltage_v = voltage_v.or(self.voltage_v);
        self.current_a = current_a.or(self.current_a);
    }

    /// The last voltage and current reported, by either message.
    pub fn latest(&self) -> (Option<f64>, Option<f64>) {
        (self.voltage_v, self.current_a)
    }

    fn series(&self, source: Source) -> &Series {
        match source {
            Source::EnergyConsumed => &self.energy_consumed,
            Source::CurrentConsumed => &self.current_consumed,
            Source::SysStatus => &self.sys_status,
        }
    }

    /// The best source whose reports cover `[from_s, to_s]`.
    pub fn source(&self, from_s: f64, to_s: f64) -> Option<Source> {
        Source::ALL.into_iter().find(|&s| {
            let series = self.series(s);
            series.at(from_s).is_some() && series.at(to_s).is_some()
        })
    }

    /// The energy drawn from `from_s` to its latest report, by the best source that
    /// covers `from_s`, J.
    pub fn consumed_since_j(&self, from_s: f64) -> Option<(f64, Source)> {
        Source::ALL.into_iter().find_map(|source| {
            let series = self.series(source);
            let (_, latest_j) = series.last()?;
            Some((latest_j - series.at(from_s)?, source))
        })
    }

    /// The energy drawn between two vehicle times by the best source covering both, J.
    pub fn consumed_j(&self, from_s: f64, to_s: f64) -> Option<(f64, Source)> {
        let source = self.source(from_s, to_s)?;
        let series = self.series(source);
        Some((series.at(to_s)? - series.at(from_s)?, source))
    }
}

/// The plan's cumulative energy (propulsion + UAV computing) at each slot boundary, J.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanEnergy {
    slot_s: f64,
    cumulative_j: Vec<f64>,
}

impl PlanEnergy {
    /// The profile of a plan whose propulsion is in joules (the rotary model); `None` for
    /// the paper model's κV², which is not an energy.
    pub fn of(plan: &LoadedPlan) -> Option<Self> {
        let s = &plan.scenario;
        matches!(s.airframe.propulsion, Propulsion::Rotary(_)).then(|| {
            let slots = system::slot_objective_j(s, &plan.trajectory(), &plan.allocation());
            Self::new(s.slot_s(), &slots)
        })
    }

    /// From the energy of each slot (`slot_j[n]` for slot n of length `slot_s`).
    pub fn new(slot_s: f64, slot_j: &[f64]) -> Self {
        let mut cumulative_j = Vec::with_capacity(slot_j.len() + 1);
        let mut sum = 0.0;
        cumulative_j.push(0.0);
        for e in slot_j {
            sum += e;
            cumulative_j.push(sum);
        }
        Self {
            slot_s,
            cumulative_j,
        }
    }

    /// The whole plan's energy, J.
    pub fn total_j(&self) -> f64 {
        self.cumulative_j.last().copied().unwrap_or(0.0)
    }

    /// The horizon T, s.
    pub fn duration_s(&self) -> f64 {
        self.slot_s * (self.cumulative_j.len() - 1) as f64
    }

    /// The plan's energy up to plan time `t_s` (linear within a slot), J.
    pub fn at(&self, t_s: f64) -> f64 {
        let slots = self.cumulative_j.len() - 1;
        let x = (t_s / self.slot_s).clamp(0.0, slots as f64);
        let n = (x.floor() as usize).min(slots.saturating_sub(1));
        let (e0, e1) = (self.cumulative_j[n], self.cumulative_j[n + 1]);
        e0 + (e1 - e0) * (x - n as f64)
    }
}

/// Consumption running this far ahead of the plan's own profile is warned of.
pub const AHEAD_WARNING: f64 = 1.2;

/// The least plan time before "running ahead" is judged, s: a few battery reports in, so
/// that one report's quantisation (1 mAh, 1 hJ) does not decide it.
pub const AHEAD_AFTER_S: f64 = 10.0;

/// How far the vehicle's consumption from time zero runs ahead of the plan's at plan time
/// `t_s` (consumed / planned), when it is more than [`AHEAD_WARNING`]. The plan's profile,
/// not a straight pro rata of T: a rotary plan hovers at its ends at a third more power than
/// it cruises, which a pro rata would call running ahead on every rest start.
pub fn running_ahead(consumed_j: f64, plan: &PlanEnergy, t_s: f64) -> Option<f64> {
    if t_s < AHEAD_AFTER_S {
        return None;
    }
    let planned = plan.at(t_s);
    let ratio = consumed_j / planned;
    (planned > 0.0 && ratio > AHEAD_WARNING).then_some(ratio)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(found: f64, expected: f64, tol: f64) {
        assert!(
            (found - expected).abs() <= tol,
            "found {found}, expected {expected} ± {tol}"
        );
    }

    /// A steady 150 W at 15 V (10 A) for 100 s, reported every second by all three ways.
    fn steady() -> Meter {
        let mut m = Meter::default();
        for i in 0..=100 {
            let t = 50.0 + i as f64;
            let drawn_j = 150.0 * (t - 50.0) + 1000.0;
            m.report(
                t,
                &Report::Battery {
                    voltage_v: Some(15.0),
                    current_a: Some(10.0),
                    consumed_mah: Some(drawn_j / 15.0 / 3.6),
                    consumed_j: Some(drawn_j),
                },
            );
            m.report(
                t,
                &Report::System {
                    voltage_v: Some(15.0),
                    current_a: Some(10.0),
                },
            );
        }
        m
    }

    #[test]
    fn every_source_gives_the_energy_drawn_between_two_times() {
        let m = steady();
        let (j, source) = m.consumed_j(60.5, 140.5).unwrap();
        assert_eq!(source, Source::EnergyConsumed);
        close(j, 150.0 * 80.0, 1e-9);
        for source in [Source::CurrentConsumed, Source::SysStatus] {
            let s = m.series(source);
            close(s.at(140.5).unwrap() - s.at(60.5).unwrap(), 12_000.0, 1e-6);
        }
        assert_eq!(m.latest(), (Some(15.0), Some(10.0)));
        // Outside the reports there is no figure.
        assert_eq!(m.consumed_j(40.0, 140.0), None);
        assert_eq!(m.consumed_j(60.0, 151.0), None);
    }

    #[test]
    fn the_best_source_reported_is_used() {
        // PX4: energy_consumed unknown, so mAh with the voltage.
        let mut m = Meter::default();
        for (t, mah, v) in [(0.0, 0.0, 16.0), (10.0, 25.0, 15.0)] {
            m.report(
                t,
                &Report::Battery {
                    voltage_v: Some(v),
                    current_a: Some(9.0),
                    consumed_mah: Some(mah),
                    consumed_j: None,
                },
            );
        }
        let (j, source) = m.consumed_j(0.0, 10.0).unwrap();
        assert_eq!(source, Source::CurrentConsumed);
        // 25 mAh = 90 C at a mean 15.5 V.
        close(j, 90.0 * 15.5, 1e-9);
        // SYS_STATUS alone: the trapezoid of V·I.
        let mut m = Meter::default();
        for (t, a) in [(0.0, 10.0), (2.0, 12.0), (4.0, 12.0)] {
            m.report(
                t,
                &Report::System {
                    voltage_v: Some(15.0),
                    current_a: Some(a),
                },
            );
        }
        let (j, source) = m.consumed_j(0.0, 4.0).unwrap();
        assert_eq!(source, Source::SysStatus);
        close(j, 15.0 * (11.0 * 2.0 + 12.0 * 2.0), 1e-9);
        // A report without current adds nothing to integrate.
        m.report(
            5.0,
            &Report::System {
                voltage_v: Some(15.0),
                current_a: None,
            },
        );
        assert_eq!(m.consumed_j(0.0, 5.0), None);
    }

    #[test]
    fn the_plan_profile_is_cumulative_and_running_ahead_is_judged_on_it() {
        // Two slots of 10 s: 2000 J then 1000 J.
        let plan = PlanEnergy::new(10.0, &[2000.0, 1000.0]);
        assert_eq!(plan.total_j(), 3000.0);
        assert_eq!(plan.duration_s(), 20.0);
        close(plan.at(5.0), 1000.0, 1e-12);
        close(plan.at(15.0), 2500.0, 1e-12);
        close(plan.at(25.0), 3000.0, 1e-12);
        // 20% ahead of the profile, not of a pro rata (which would be 1500 J at 10 s).
        assert_eq!(running_ahead(2400.0, &plan, 10.0), None);
        let ratio = running_ahead(2401.0, &plan, 10.0).unwrap();
        close(ratio, 2401.0 / 2000.0, 1e-12);
        // Too early to judge.
        assert_eq!(running_ahead(5000.0, &plan, 9.9), None);
    }
}
