//! Propulsion power and slot energy (paper, section "Energy-Related
//! Considerations"; docs/model.md).

use super::params::Params;

/// Induced velocity in hover V_h = sqrt(W / (2ρA)), m/s.
pub fn hover_induced_velocity(weight_n: f64, air_density: f64, rotor_area_m2: f64) -> f64 {
    (weight_n / (2.0 * air_density * rotor_area_m2)).sqrt()
}

/// Level-flight power P_level(v) = W/(√2·ρ·A) / sqrt(v² + sqrt(v⁴ + 4·V_h⁴)),
/// watts (paper Eq. level).
pub fn level_flight_power(
    speed_ms: f64,
    weight_n: f64,
    air_density: f64,
    rotor_area_m2: f64,
) -> f64 {
    let vh = hover_induced_velocity(weight_n, air_density, rotor_area_m2);
    let v2 = speed_ms * speed_ms;
    weight_n
        / (std::f64::consts::SQRT_2 * air_density * rotor_area_m2)
        / (v2 + (v2 * v2 + 4.0 * vh.powi(4)).sqrt()).sqrt()
}

/// Slot energy EC = E_FLT(v, d, T) + E_TX + E_OP(T) in unit·s (paper Eq.
/// energy): the UAV flies `t_fly` seconds at `fly_power` (power units) and
/// hovers (1 power unit) for the rest of the slot.
pub fn slot_energy(t_fly: f64, fly_power: f64, slot_s: f64, e_tx: f64, c_op: f64) -> f64 {
    fly_power * t_fly + (slot_s - t_fly) + e_tx + c_op * slot_s
}

/// The energy constants of a parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyModel {
    /// The power unit PU = P_level(0), watts (9.428 W by default).
    pub power_unit_w: f64,
    /// P_level(v)/PU: level flight at speed v, in power units (0.72321).
    pub fly_power: f64,
    /// Seconds per unit of horizontal distance, 100 m / v.
    pub seconds_per_unit: f64,
    /// Slot length T, seconds.
    pub slot_s: f64,
    /// E_TX per slot, unit·s.
    pub e_tx: f64,
    /// Operating power c_op, power units.
    pub c_op: f64,
}

impl EnergyModel {
    /// Precomputes the energy constants of `p`.
    pub fn new(p: &Params) -> Self {
        let pu = level_flight_power(0.0, p.weight_n, p.air_density, p.rotor_area_m2);
        let fly = level_flight_power(p.speed_ms(), p.weight_n, p.air_density, p.rotor_area_m2);
        Self {
            power_unit_w: pu,
            fly_power: fly / pu,
            seconds_per_unit: p.unit_m / p.speed_ms(),
            slot_s: p.slot_s,
            e_tx: p.e_tx,
            c_op: p.c_op,
        }
    }

    /// Energy, unit·s, of a slot in which the UAV flew `distance` units.
    #[inline]
    pub fn slot(&self, distance: f64) -> f64 {
        let t_fly = (distance * self.seconds_per_unit).min(self.slot_s);
        slot_energy(t_fly, self.fly_power, self.slot_s, self.e_tx, self.c_op)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_power_is_the_power_unit() {
        let e = EnergyModel::new(&Params::default());
        assert!((e.power_unit_w - 9.428).abs() < 1e-3, "{}", e.power_unit_w);
        assert!((e.fly_power - 0.72321).abs() < 1e-5, "{}", e.fly_power);
    }
}
