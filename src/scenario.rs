//! Scenarios: `missions/*.toml` parsed once into typed, validated SI values.
//!
//! Owns the scenario file format (every key carries its unit), its checks and the error
//! that names the offending key. Must not: solve anything, read files (it takes `&str`).

use serde::{Deserialize, Serialize};

use crate::airframe::{Airframe, BatteryError, VehicleError, VehicleFile};
use crate::fence::{self, AreaFile, Fence, FenceError, KeepOutFile};
use crate::geo::Geodetic;
use crate::plane::dist;
pub use rally::{FenceTableFile, Rally, RallyError, RallyFile};
use reach::{check_fence, limits_text};

mod rally;
mod reach;

/// The paper's scenario (its Table II), as bundled in `missions/paper.toml`.
pub const PAPER_TOML: &str = include_str!("../missions/paper.toml");

/// A scenario that cannot be used, naming the key and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// Malformed TOML, an unknown or missing key, or a value of the wrong type (the parser's
    /// message names the line and the key).
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// A value outside its range.
    #[error("`{key}` = {value}: expected {expected}")]
    Range {
        key: String,
        value: String,
        expected: &'static str,
    },
    /// Two users share a name.
    #[error(
        "`users[{index}].name` = {name:?}: duplicate of users[{first}]; user names must be unique"
    )]
    DuplicateUser {
        index: usize,
        first: usize,
        name: String,
    },
    /// The flight from start to end cannot be flown in the horizon at the speed limit.
    #[error(
        "`duration_s` = {duration_s}: flying {distance_m:.6} m from `start_m` to `end_m` at \
         `max_speed_mps` = {max_speed_mps} needs at least {shortest_s:.6} s"
    )]
    ImpossibleFlight {
        duration_s: f64,
        distance_m: f64,
        max_speed_mps: f64,
        shortest_s: f64,
    },
    /// The `[vehicle]` table is invalid (the error names the key).
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// No plan of this horizon can fit `vehicle.battery_wh`.
    #[error(transparent)]
    Battery(#[from] BatteryError),
    /// The end cannot be reached in the horizon under the acceleration limit and rest at
    /// the ends (C9, C10 with C6), each scaled by the tracking margin, counted on the slot
    /// clock as the checker does. C11 (jerk) is not counted: the reach is a relaxation.
    #[error(
        "`duration_s` = {duration_s}: flying {distance_m:.6} m from `start_m` to `end_m` in \
         {slots} slots under {limits} reaches at most {reach_m:.6} m; it needs at least \
         {shortest_s:.6} s"
    )]
    UnreachableEnd {
        duration_s: f64,
        distance_m: f64,
        slots: usize,
        /// The limits as the message spells them: speed, acceleration, rest, margin, and
        /// that C11 is not counted.
        limits: String,
        reach_m: f64,
        shortest_s: f64,
    },
    /// The `[area]` or a `[[keep_out]]` table is invalid, or q0 or qF is inside a zone's
    /// margin or outside the area less the margin (the error names the zone).
    #[error(transparent)]
    Fence(#[from] FenceError),
    /// A `[[rally]]` table or `[fence] return_m` is invalid (the error names the key).
    #[error(transparent)]
    Rally(#[from] RallyError),
    /// The zones inflated by the margin leave no way from q0 to qF inside the area.
    #[error(
        "`keep_out`: no path from `start_m` to `end_m` around {zones} inflated by \
         `fence_margin_m` = {margin_m} m{inside}"
    )]
    NoPath {
        /// The zones the straight line enters, as the message spells them.
        zones: String,
        margin_m: f64,
        /// " inside the area less the margin", or "".
        inside: &'static str,
    },
    /// The shortest path around the inflated zones is beyond the reach in T.
    #[error(
        "`duration_s` = {duration_s}: the shortest path from `start_m` to `end_m` around \
         {zones} inflated by `fence_margin_m` = {margin_m} m is {length_m:.3} m, beyond the \
         {reach_m:.3} m reachable in T under {limits}; it needs at least {shortest_s:.6} s"
    )]
    Detour {
        duration_s: f64,
        zones: String,
        margin_m: f64,
        length_m: f64,
        reach_m: f64,
        /// The limits as the message spells them (as in `UnreachableEnd`).
        limits: String,
        shortest_s: f64,
    },
    /// A user's workload exceeds what it could process even with the UAV above it throughout.
    #[error(
        "`users[{index}].bits` = {bits} ({name:?}): even with the UAV hovering above it for the \
         whole flight this user can process at most {max_bits:.6e} bits"
    )]
    Workload {
        index: usize,
        name: String,
        bits: f64,
        max_bits: f64,
    },
}

/// One ground user as the file spells it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UserFile {
    pub name: String,
    pub position_m: [f64; 2],
    pub bits: f64,
}

/// The scenario file exactly as written (keys with units); plan.json echoes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub altitude_m: f64,
    pub duration_s: f64,
    pub slots: usize,
    pub bandwidth_hz: f64,
    pub noise_w: f64,
    pub gain_1m_db: f64,
    pub transmit_power_dbm: f64,
    pub mass_kg: f64,
    pub max_speed_mps: f64,
    pub cycles_per_bit: f64,
    pub switched_capacitance: f64,
    pub harvest_efficiency: f64,
    pub start_m: [f64; 2],
    pub end_m: [f64; 2],
    pub tolerance_m: f64,
    pub tolerance_j: f64,
    /// Geo-reference of the local frame: the WGS-84 point at local (0, 0), and its altitude
    /// above mean sea level (the ground level under the flight, from which `altitude_m` counts).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<Geodetic>,
    /// The vehicle (propulsion model and dynamic limits); absent = the paper's model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<VehicleFile>,
    /// d_f, kept from every keep-out zone and inside the area's edges, m (default 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fence_margin_m: Option<f64>,
    /// The operating area: a convex inclusion polygon.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area: Option<AreaFile>,
    /// Keep-out zones: circles and simple polygons.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub keep_out: Vec<KeepOutFile>,
    /// `[fence]`: the fence's return point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fence: Option<FenceTableFile>,
    /// Rally points: where the vehicle may return instead of home.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rally: Vec<RallyFile>,
    pub users: Vec<UserFile>,
}

/// A ground user: name, horizontal position (east, north) and bits to process.
#[derive(Debug, Clone, PartialEq)]
pub struct User {
    pub name: String,
    pub position_m: [f64; 2],
    pub bits: f64,
}

/// A validated scenario in SI units (MODEL.md's symbols in the comments).
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    /// H
    pub altitude_m: f64,
    /// T
    pub duration_s: f64,
    /// N
    pub slots: usize,
    /// B
    pub bandwidth_hz: f64,
    /// σ²
    pub noise_w: f64,
    /// β0, linear
    pub gain_1m: f64,
    /// Pu, watts
    pub transmit_power_w: f64,
    /// W
    pub mass_kg: f64,
    /// Vmax
    pub max_speed_mps: f64,
    /// M
    pub cycles_per_bit: f64,
    /// γc
    pub switched_capacitance: f64,
    /// η
    pub harvest_efficiency: f64,
    /// q0
    pub start_m: [f64; 2],
    /// qF
    pub end_m: [f64; 2],
    /// ξ, metres (SCA stop)
    pub tolerance_m: f64,
    /// ξ1, joules (outer stop)
    pub tolerance_j: f64,
    pub users: Vec<User>,
    pub origin: Option<Geodetic>,
    /// The vehicle: propulsion model and C9/C10 limits (the paper's, unlimited, by default).
    pub airframe: Airframe,
    /// The operating area and keep-out zones with their margin (C12, C13); empty by default.
    pub fence: Fence,
    /// Rally points, in file order.
    pub rally: Vec<Rally>,
    /// The fence's return point: `[fence] return_m`, else the first rally point.
    pub return_m: Option<[f64; 2]>,
    file: ScenarioFile,
}

impl Scenario {
    /// The paper's scenario: [`PAPER_TOML`], parsed and validated.
    pub fn paper() -> Self {
        // The bundled text is valid: `tests/scenario_errors.rs` loads it and checks its values.
        Self::from_toml(PAPER_TOML).expect("missions/paper.toml is a valid scenario")
    }

    /// Parses and validates a scenario TOML text.
    ///
    /// Fails with a [`ScenarioError`] that names the key: malformed TOML, an unknown or
    /// missing key, a value out of range, two users of one name, an invalid `[vehicle]`
    /// table, an end that cannot be reached in T (at Vmax, or under the acceleration limit
    /// and rest at the ends), or a workload no trajectory can serve.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text)?;
        Self::from_file(file)
    }

    /// Validates a scenario given as its file form (e.g. echoed in a plan.json).
    ///
    /// Fails as [`Scenario::from_toml`] does, bar the TOML syntax.
    pub fn from_file(file: ScenarioFile) -> Result<Self, ScenarioError> {
        let f = &file;
        positive("altitude_m", f.altitude_m, "a length > 0 m")?;
        positive("duration_s", f.duration_s, "a duration > 0 s")?;
        if f.slots < 2 {
            return Err(range("slots", f.slots, "an integer >= 2"));
        }
        positive("bandwidth_hz", f.bandwidth_hz, "a bandwidth > 0 Hz")?;
        positive("noise_w", f.noise_w, "a noise power > 0 W")?;
        finite("gain_1m_db", f.gain_1m_db, "a finite gain in dB")?;
        finite(
            "transmit_power_dbm",
            f.transmit_power_dbm,
            "a finite power in dBm",
        )?;
        positive("mass_kg", f.mass_kg, "a mass > 0 kg")?;
        positive("max_speed_mps", f.max_speed_mps, "a speed > 0 m/s")?;
        positive("cycles_per_bit", f.cycles_per_bit, "a cycle count > 0")?;
        positive(
            "switched_capacitance",
            f.switched_capacitance,
            "a capacitance > 0",
        )?;
        let eta = f.harvest_efficiency;
        if eta.is_nan() || eta <= 0.0 || eta > 1.0 {
            return Err(range("harvest_efficiency", eta, "0 < efficiency <= 1"));
        }
        point("start_m", f.start_m)?;
        point("end_m", f.end_m)?;
        positive("tolerance_m", f.tolerance_m, "a tolerance > 0 m")?;
        positive("tolerance_j", f.tolerance_j, "a tolerance > 0 J")?;
        if let Some(o) = &f.origin {
            if !(-90.0..=90.0).contains(&o.lat_deg) {
                return Err(range(
                    "origin.lat_deg",
                    o.lat_deg,
                    "a latitude in [-90, 90]",
                ));
            }
            if !(-180.0..=180.0).contains(&o.lon_deg) {
                return Err(range(
                    "origin.lon_deg",
                    o.lon_deg,
                    "a longitude in [-180, 180]",
                ));
            }
            finite("origin.alt_m", o.alt_m, "a finite altitude AMSL in m")?;
        }
        if f.users.is_empty() {
            return Err(range("users", "[]", "at least one [[users]] entry"));
        }
        for (i, u) in f.users.iter().enumerate() {
            if u.name.trim().is_empty() {
                return Err(range(
                    &format!("users[{i}].name"),
                    format!("{:?}", u.name),
                    "a non-empty name",
                ));
            }
            point(&format!("users[{i}].position_m"), u.position_m)?;
            positive(&format!("users[{i}].bits"), u.bits, "a bit count > 0")?;
            if let Some(first) = f.users[..i].iter().position(|v| v.name == u.name) {
                return Err(ScenarioError::DuplicateUser {
                    index: i,
                    first,
                    name: u.name.clone(),
                });
            }
        }
        let distance_m = dist(f.start_m, f.end_m);
        if distance_m > f.max_speed_mps * f.duration_s {
            return Err(ScenarioError::ImpossibleFlight {
                duration_s: f.duration_s,
                distance_m,
                max_speed_mps: f.max_speed_mps,
                shortest_s: distance_m / f.max_speed_mps,
            });
        }
        let airframe = match &f.vehicle {
            Some(v) => v.resolve(f.mass_kg)?,
            None => Airframe::default(),
        };
        airframe.check_battery_horizon(f.duration_s, f.max_speed_mps)?;
        let dynamics = airframe.dynamics;
        let speed_limit_mps = dynamics.speed_limit_mps(f.max_speed_mps);
        if (dynamics.max_acceleration_mps2.is_some() || dynamics.tracking_margin < 1.0)
            && !dynamics.reaches(distance_m, f.duration_s, f.slots, speed_limit_mps)
        {
            return Err(ScenarioError::UnreachableEnd {
                duration_s: f.duration_s,
                distance_m,
                slots: f.slots,
                limits: limits_text(&dynamics, f.max_speed_mps),
                reach_m: dynamics.reach_m(f.duration_s, f.slots, speed_limit_mps),
                shortest_s: dynamics.shortest_duration_s(distance_m, f.slots, speed_limit_mps),
            });
        }
        let fence = Fence::new(
            f.fence_margin_m.unwrap_or(fence::DEFAULT_MARGIN_M),
            f.area.as_ref(),
            &f.keep_out,
        )?;
        check_fence(f, &fence, &airframe)?;
        let rally = rally::resolve_rally(&fence, &f.rally)?;
        let return_m = rally::resolve_return(&fence, f.fence.as_ref(), &rally)?;
        let scenario = Self {
            name: f.name.clone().unwrap_or_else(|| "scenario".into()),
            altitude_m: f.altitude_m,
            duration_s: f.duration_s,
            slots: f.slots,
            bandwidth_hz: f.bandwidth_hz,
            noise_w: f.noise_w,
            gain_1m: 10f64.powf(f.gain_1m_db / 10.0),
            transmit_power_w: 10f64.powf((f.transmit_power_dbm - 30.0) / 10.0),
            mass_kg: f.mass_kg,
            max_speed_mps: f.max_speed_mps,
            cycles_per_bit: f.cycles_per_bit,
            switched_capacitance: f.switched_capacitance,
            harvest_efficiency: f.harvest_efficiency,
            start_m: f.start_m,
            end_m: f.end_m,
            tolerance_m: f.tolerance_m,
            tolerance_j: f.tolerance_j,
            users: f
                .users
                .iter()
                .map(|u| User {
                    name: u.name.clone(),
                    position_m: u.position_m,
                    bits: u.bits,
                })
                .collect(),
            origin: f.origin,
            airframe,
            fence,
            rally,
            return_m,
            file,
        };
        // Hovering straight above gives every user the same best gain β0/H².
        let max_bits = scenario.max_bits_hovering();
        for (index, user) in scenario.users.iter().enumerate() {
            if user.bits > max_bits {
                return Err(ScenarioError::Workload {
                    index,
                    name: user.name.clone(),
                    bits: user.bits,
                    max_bits,
                });
            }
        }
        Ok(scenario)
    }

    /// The scenario as its file spells it (what plan.json echoes).
    pub fn file(&self) -> &ScenarioFile {
        &self.file
    }

    /// The same scenario with another horizon T, validated again (for sweeps).
    ///
    /// Fails when the end cannot be reached in the new T, or a workload no longer fits it.
    pub fn with_duration(&self, duration_s: f64) -> Result<Self, ScenarioError> {
        let mut file = self.file.clone();
        file.duration_s = duration_s;
        Self::from_file(file)
    }

    /// The speed a plan may fly, m·Vmax (C6 with the tracking margin m; Vmax when m = 1).
    pub fn speed_limit_mps(&self) -> f64 {
        self.airframe.dynamics.speed_limit_mps(self.max_speed_mps)
    }

    /// The same scenario with every tracking margin at 1 (C11 kept): what `margin_cost_j`
    /// compares against.
    pub fn without_margin(&self) -> Self {
        let mut s = self.clone();
        s.airframe.dynamics.tracking_margin = 1.0;
        s
    }

    /// The same scenario without its area and keep-out zones: the zone-free problem whose
    /// optimum the zones' price is measured against.
    pub fn without_fence(&self) -> Self {
        let mut s = self.clone();
        s.fence.area = None;
        s.fence.zones.clear();
        s.file.area = None;
        s.file.keep_out.clear();
        s
    }

    /// The same mission on `slots` slots (a coarser or finer grid over the same T).
    pub fn with_slots(&self, slots: usize) -> Self {
        let mut s = self.clone();
        s.slots = slots;
        s.file.slots = slots;
        s
    }

    /// Number of users K.
    pub fn user_count(&self) -> usize {
        self.users.len()
    }

    /// Slot length δ = T/N in seconds.
    pub fn slot_s(&self) -> f64 {
        self.duration_s / self.slots as f64
    }

    /// TDMA sub-slot length λ = T/(N K) in seconds.
    pub fn subslot_s(&self) -> f64 {
        self.slot_s() / self.users.len() as f64
    }

    /// Propulsion coefficient κ = 0.5 W δ (the paper's; J·s, see MODEL.md on units).
    pub fn kappa(&self) -> f64 {
        0.5 * self.mass_kg * self.slot_s()
    }

    /// Total bits of all users, Σ R_k.
    pub fn total_bits(&self) -> f64 {
        self.users.iter().map(|u| u.bits).sum()
    }

    /// h_k = β0 / (H² + ‖q − q_k‖²): the channel power gain from a UAV at `q_m` to `user_m`.
    pub fn channel_gain(&self, q_m: [f64; 2], user_m: [f64; 2]) -> f64 {
        let d = dist(q_m, user_m);
        self.gain_1m / (self.altitude_m * self.altitude_m + d * d)
    }

    /// δ η Pu h: energy a user harvests in one slot at gain `gain`, joules.
    pub fn harvested_j(&self, gain: f64) -> f64 {
        self.slot_s() * self.harvest_efficiency * self.transmit_power_w * gain
    }

    /// δ f / M: bits computed in one slot at CPU frequency `f_hz` (users and UAV alike).
    pub fn computed_bits(&self, f_hz: f64) -> f64 {
        self.slot_s() * f_hz / self.cycles_per_bit
    }

    /// γc δ f³: energy of computing one slot at `f_hz`, joules (users and UAV alike).
    pub fn computing_j(&self, f_hz: f64) -> f64 {
        self.switched_capacitance * self.slot_s() * f_hz.powi(3)
    }

    /// λ σ² (2^(l/(Bλ)) − 1) / h: energy to offload `bits` in one sub-slot at gain `gain`.
    pub fn offload_j(&self, bits: f64, gain: f64) -> f64 {
        let lambda = self.subslot_s();
        let rate = bits / (self.bandwidth_hz * lambda);
        lambda * self.noise_w * (rate * std::f64::consts::LN_2).exp_m1() / gain
    }

    /// Upper bound on the bits any one user can process: it harvests at the best gain β0/H²
    /// in every slot, spends the total freely (causality relaxed), computes locally at a
    /// constant frequency over N slots and offloads evenly over the N−1 slots C5 leaves.
    /// A user whose workload exceeds this cannot be served by any trajectory.
    pub fn max_bits_hovering(&self) -> f64 {
        let gain = self.gain_1m / (self.altitude_m * self.altitude_m);
        let energy_j = self.slots as f64 * self.harvested_j(gain);
        let n = self.slots as f64;
        let lambda = self.subslot_s();
        // Bits computed locally with energy e: f = (e/(γc T))^(1/3) over T seconds.
        let local = |e: f64| {
            self.duration_s / self.cycles_per_bit
                * (e / (self.switched_capacitance * self.duration_s)).cbrt()
        };
        // Bits offloaded with energy e spread over N−1 sub-slots.
        let offload = |e: f64| {
            (n - 1.0)
                * self.bandwidth_hz
                * lambda
                * (1.0 + e / (n - 1.0) * gain / (lambda * self.noise_w)).log2()
        };
        // The split is a concave maximisation in one variable: golden-section search.
        let total = |x: f64| local(energy_j - x) + offload(x);
        let (mut lo, mut hi) = (0.0, energy_j);
        let phi = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..200 {
            let a = hi - phi * (hi - lo);
            let b = lo + phi * (hi - lo);
            if total(a) < total(b) {
                lo = a;
            } else {
                hi = b;
            }
        }
        total(0.5 * (lo + hi)).max(total(0.0)).max(total(energy_j))
    }
}

fn range(key: &str, value: impl std::fmt::Display, expected: &'static str) -> ScenarioError {
    ScenarioError::Range {
        key: key.to_string(),
        value: value.to_string(),
        expected,
    }
}

fn positive(key: &str, value: f64, expected: &'static str) -> Result<(), ScenarioError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(range(key, value, expected))
    }
}

fn finite(key: &str, value: f64, expected: &'static str) -> Result<(), ScenarioError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(range(key, value, expected))
    }
}

fn point(key: &str, p: [f64; 2]) -> Result<(), ScenarioError> {
    if p.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(range(key, format!("{p:?}"), "finite [east, north] metres"))
    }
}
