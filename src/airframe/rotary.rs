//! The rotary-wing power model of Zeng, Xu and Zhang (2019): its parameters and P(V).

use serde::{Deserialize, Serialize};

/// Rotary-wing parameters (Zeng-Xu-Zhang 2019, eq. (12) and Table I), SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotaryWing {
    /// R, metres.
    pub rotor_radius_m: f64,
    /// A, m² (Table I gives 0.503; πR² = 0.5027).
    pub rotor_disc_area_m2: f64,
    /// Ω, rad/s.
    pub blade_angular_velocity_radps: f64,
    /// δ (the paper's symbol; not the slot length).
    pub profile_drag_coefficient: f64,
    /// s.
    pub rotor_solidity: f64,
    /// d0.
    pub fuselage_drag_ratio: f64,
    /// ρ, kg/m³.
    pub air_density_kgpm3: f64,
    /// k.
    pub induced_power_correction: f64,
    /// W, newtons (the scenario's `mass_kg · G0`).
    pub weight_n: f64,
}

impl RotaryWing {
    /// Table I of Zeng-Xu-Zhang 2019 for a vehicle of weight `weight_n` (Table I's is 20 N).
    pub fn table_i(weight_n: f64) -> Self {
        RotaryWing {
            rotor_radius_m: 0.4,
            rotor_disc_area_m2: 0.503,
            blade_angular_velocity_radps: 300.0,
            profile_drag_coefficient: 0.012,
            rotor_solidity: 0.05,
            fuselage_drag_ratio: 0.6,
            air_density_kgpm3: 1.225,
            induced_power_correction: 0.1,
            weight_n,
        }
    }

    /// P0 = (δ/8) ρ s A Ω³ R³: blade profile power in hover, watts.
    pub fn blade_profile_w(&self) -> f64 {
        self.profile_drag_coefficient / 8.0
            * self.air_density_kgpm3
            * self.rotor_solidity
            * self.rotor_disc_area_m2
            * self.blade_angular_velocity_radps.powi(3)
            * self.rotor_radius_m.powi(3)
    }

    /// Pi = (1 + k) W^{3/2} / √(2ρA): induced power in hover, watts.
    pub fn induced_w(&self) -> f64 {
        (1.0 + self.induced_power_correction) * self.weight_n.powf(1.5)
            / (2.0 * self.air_density_kgpm3 * self.rotor_disc_area_m2).sqrt()
    }

    /// U_tip = ΩR: rotor blade tip speed, m/s.
    pub fn tip_speed_mps(&self) -> f64 {
        self.blade_angular_velocity_radps * self.rotor_radius_m
    }

    /// v0 = √(W / (2ρA)): mean rotor induced velocity in hover, m/s.
    pub fn mean_induced_velocity_mps(&self) -> f64 {
        (self.weight_n / (2.0 * self.air_density_kgpm3 * self.rotor_disc_area_m2)).sqrt()
    }

    /// ½ d0 ρ s A: the parasite power is this times V³ (W per (m/s)³).
    pub fn parasite_coefficient(&self) -> f64 {
        0.5 * self.fuselage_drag_ratio
            * self.air_density_kgpm3
            * self.rotor_solidity
            * self.rotor_disc_area_m2
    }

    /// (√(1 + V⁴/(4v0⁴)) − V²/(2v0²))^{1/2}: induced power relative to hover, in (0, 1].
    /// Computed as (√(1 + u²) + u)^{−1/2} with u = V²/(2v0²), which has no cancellation.
    pub fn induced_factor(&self, speed_mps: f64) -> f64 {
        let v0 = self.mean_induced_velocity_mps();
        let u = speed_mps * speed_mps / (2.0 * v0 * v0);
        ((1.0 + u * u).sqrt() + u).sqrt().recip()
    }

    /// P(V) = P0 (1 + 3V²/U_tip²) + Pi · induced_factor(V) + ½ d0 ρ s A V³, watts: the
    /// exact power of level flight at speed V.
    pub fn power_w(&self, speed_mps: f64) -> f64 {
        let v = speed_mps;
        let u_tip = self.tip_speed_mps();
        self.blade_profile_w() * (1.0 + 3.0 * v * v / (u_tip * u_tip))
            + self.induced_w() * self.induced_factor(v)
            + self.parasite_coefficient() * v.powi(3)
    }

    /// The speed in [0, `max_speed_mps`] at which P is least, and that power, (m/s, W).
    ///
    /// No speed above (Pi / (½ d0 ρ s A))^{1/3} beats hovering (its parasite power alone
    /// exceeds Pi), so the search runs on [0, min(that, max)]: a 1024-cell grid, then a
    /// golden-section search on the two cells around the best grid point.
    pub fn min_power(&self, max_speed_mps: f64) -> (f64, f64) {
        let hi = (self.induced_w() / self.parasite_coefficient())
            .cbrt()
            .min(max_speed_mps.max(0.0));
        const CELLS: usize = 1024;
        let at = |i: usize| hi * i as f64 / CELLS as f64;
        let best = (0..=CELLS)
            .min_by(|&i, &j| self.power_w(at(i)).total_cmp(&self.power_w(at(j))))
            .unwrap_or(0); // the range 0..=CELLS is never empty
        let (mut lo, mut up) = (at(best.saturating_sub(1)), at((best + 1).min(CELLS)));
        let phi = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..100 {
            let a = up - phi * (up - lo);
            let b = lo + phi * (up - lo);
            if self.power_w(a) < self.power_w(b) {
                up = b;
            } else {
                lo = a;
            }
        }
        let v = 0.5 * (lo + up);
        let grid = at(best);
        if self.power_w(grid) < self.power_w(v) {
            (grid, self.power_w(grid))
        } else {
            (v, self.power_w(v))
        }
    }
}
