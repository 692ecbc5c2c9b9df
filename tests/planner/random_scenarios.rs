//! Seeded random scenarios for the planner tests and benchmark, feasible by construction.
//!
//! Each user's workload is `load` times what it could compute locally, at one constant
//! frequency, from the energy it harvests while the UAV flies the straight line,
//! respecting energy causality in every slot (so with `load ≤ 1` the line with local
//! computing only is feasible). Above 1 the users must offload; the workload is then
//! scaled back by 0.9 until P2 on the straight line has an optimum, so every generated
//! scenario is feasible.
use mavplan::airframe::VehicleFile;
use mavplan::scenario::{Scenario, ScenarioFile, UserFile};

/// A small deterministic generator (SplitMix64), so that no dependency is needed.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// What kind of random scenario.
#[derive(Debug, Clone, Copy)]
pub struct Shape {
    pub users: usize,
    pub slots: usize,
    /// UAV mass, kg (light ones make UAV computing matter).
    pub mass_kg: f64,
    pub duration_s: f64,
    /// Workload as a multiple of each user's local-only capacity on the line.
    pub load: f64,
}

fn file(shape: &Shape, rng: &mut Rng) -> ScenarioFile {
    let span_m = rng.uniform(5.0, 20.0);
    ScenarioFile {
        name: Some("random".into()),
        altitude_m: 10.0,
        duration_s: shape.duration_s,
        slots: shape.slots,
        bandwidth_hz: 40e6,
        noise_w: 1e-9,
        gain_1m_db: -50.0,
        transmit_power_dbm: 100.0,
        mass_kg: shape.mass_kg,
        max_speed_mps: (span_m / shape.duration_s * rng.uniform(1.7, 3.0)).max(1.0),
        cycles_per_bit: 1e3,
        switched_capacitance: 1e-28,
        harvest_efficiency: 0.8,
        start_m: [0.0, 0.0],
        end_m: [span_m, 0.0],
        tolerance_m: 1e-4,
        tolerance_j: 1e-4,
        origin: None,
        vehicle: None,
        fence_margin_m: None,
        area: None,
        keep_out: Vec::new(),
        fence: None,
        rally: Vec::new(),
        users: (0..shape.users)
            .map(|k| UserFile {
                name: format!("u{k}"),
                position_m: [
                    rng.uniform(-0.2 * span_m, 1.2 * span_m),
                    rng.uniform(-0.6 * span_m, 0.6 * span_m),
                ],
                // Replaced below, once the scenario can evaluate harvests.
                bits: 1.0,
            })
            .collect(),
    }
}

/// A seeded random scenario of `shape`, feasible on the straight line.
pub fn scenario(shape: &Shape, seed: u64) -> Scenario {
    let mut rng = Rng::new(seed);
    calibrated(file(shape, &mut rng), shape.load)
}

/// `f` with each user's workload `load` times its local-only capacity on the line, scaled
/// back until P2 on the line has an optimum (see the module's notes).
fn calibrated(mut f: ScenarioFile, load: f64) -> Scenario {
    let probe = Scenario::from_file(f.clone()).expect("generated scenario is valid");
    let n = probe.slots;
    for (k, user) in f.users.iter_mut().enumerate() {
        let mut harvested_j = 0.0;
        let mut f_max_hz = f64::INFINITY;
        for i in 0..n {
            let t = i as f64 / n as f64;
            let q = [t * probe.end_m[0], t * probe.end_m[1]];
            let gain = probe.channel_gain(q, probe.users[k].position_m);
            harvested_j += probe.harvested_j(gain);
            // Constant f spends γc δ f³ per slot: causality through slot i.
            let per_slot_j = harvested_j / (i + 1) as f64;
            f_max_hz = f_max_hz.min((per_slot_j / probe.computing_j(1.0)).cbrt());
        }
        user.bits = load * n as f64 * probe.computed_bits(f_max_hz);
    }
    loop {
        let s = Scenario::from_file(f.clone()).expect("generated scenario is valid");
        let line = mavplan::planner::baselines::straight(&s).expect("the line is flyable");
        if mavplan::planner::allocate(&s, &line).is_ok() {
            return s;
        }
        for user in &mut f.users {
            user.bits *= 0.9;
        }
    }
}

/// A seeded random scenario of `shape` under the rotary-wing model (Table I) with an
/// acceleration limit of four times what the line needs to reach qF from rest: a rotary
/// vehicle with time to spare, the straight line at constant speed feasible.
pub fn rotary_scenario(shape: &Shape, seed: u64) -> Scenario {
    let base = scenario(shape, seed);
    let mut f = base.file().clone();
    let span_m = f.end_m[0] - f.start_m[0];
    f.max_speed_mps = f.max_speed_mps.max(12.0);
    f.vehicle = Some(VehicleFile {
        model: Some("rotary".into()),
        max_acceleration_mps2: Some(16.0 * span_m / (f.duration_s * f.duration_s)),
        ..VehicleFile::default()
    });
    Scenario::from_file(f).expect("the rotary variant is valid")
}

/// A seeded random survey the size of missions/field-rotary.toml flown under ArduPilot's
/// defaults (margin 0.85, from rest to rest) on `slots` slots: 8 users over a strip of
/// 150 to 250 m, 200 s at up to 10 m/s, 20 m up, each user's workload twice its
/// local-only capacity, stopping at 1 J and 1 m. A vehicle with room to loop, as on the
/// field, but users, span and workloads its own.
pub fn survey_scenario(seed: u64, slots: usize) -> Scenario {
    let mut rng = Rng::new(seed);
    let span_m = rng.uniform(150.0, 250.0);
    let mut f = file(
        &Shape {
            users: 8,
            slots,
            mass_kg: 2.0394324,
            duration_s: 200.0,
            load: 2.0,
        },
        &mut rng,
    );
    f.altitude_m = 20.0;
    f.max_speed_mps = 10.0;
    f.end_m = [span_m, 0.0];
    f.tolerance_m = 1.0;
    f.tolerance_j = 1.0;
    for user in &mut f.users {
        user.position_m = [rng.uniform(0.0, span_m), rng.uniform(-40.0, 40.0)];
    }
    let mut f = calibrated(f, 2.0).file().clone();
    f.vehicle = Some(VehicleFile {
        model: Some("rotary".into()),
        autopilot: Some("ardupilot".into()),
        start_at_rest: Some(true),
        end_at_rest: Some(true),
        ..VehicleFile::default()
    });
    Scenario::from_file(f).expect("the survey is valid")
}
