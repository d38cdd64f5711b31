//! The model's constants (docs/model.md): every value it uses, with its
//! default, overridable field by field from a scenario's `[params]` table.

use serde::{Deserialize, Serialize};

/// The constants of the network model (docs/model.md).
///
/// Lengths are in units (1 unit = [`Params::unit_m`] metres) unless a field's
/// name says otherwise; energies are in unit·s (1 power unit = the hover power).
/// The user count N_u is set by the scenario's `[users]` table and the UAV
/// count N_UAV by its `[[uavs]]` list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Metres per unit (100).
    pub unit_m: f64,
    /// Side L of the square target area, units (10).
    pub area_side: f64,
    /// Serving altitude H, units (3).
    pub altitude: f64,
    /// Antenna aperture θ, degrees (60).
    pub aperture_deg: f64,
    /// Largest horizontal move per slot d_max, units (1).
    pub d_max: f64,
    /// Level flight speed v, km/h (40).
    pub speed_kmh: f64,
    /// Climb per slot h of an ascending UAV, units (0.4).
    pub climb_per_slot: f64,
    /// Altitude of the charging point H_min, units (0).
    pub h_min: f64,
    /// Carrier frequency f_c, Hz (2 GHz).
    pub carrier_hz: f64,
    /// Speed of light c, m/s.
    pub speed_of_light: f64,
    /// LoS excess loss η, dB (1).
    pub los_excess_db: f64,
    /// Transmit power spectral density P_t, dBm/Hz (−49.5).
    pub tx_psd_dbm_hz: f64,
    /// Noise power spectral density n_0, dBm/Hz (−174).
    pub noise_psd_dbm_hz: f64,
    /// Resource blocks per UAV and slot (25, i.e. 4.5 MHz).
    pub rb_per_uav: u32,
    /// Bandwidth of one resource block, Hz (180 kHz).
    pub rb_bandwidth_hz: f64,
    /// Rate each user requires R_u, bit/s (250 kbit/s).
    pub rate_bps: f64,
    /// UAV weight W, newton (4 kg · 9.8 m/s²).
    pub weight_n: f64,
    /// Air density ρ, kg/m³ (1.225).
    pub air_density: f64,
    /// Total rotor disk area A, m² (0.18).
    pub rotor_area_m2: f64,
    /// Slot length T, seconds (10).
    pub slot_s: f64,
    /// Longest time a UAV may fly in a slot T_1, seconds (9); the rest serves.
    pub max_move_time_s: f64,
    /// Transmission energy E_TX per slot, unit·s (0: negligible, as the paper).
    pub e_tx: f64,
    /// Operating power c_op, power units: E_OP(T) = c_op·T (0).
    pub c_op: f64,
    /// Battery level at or below which a serving UAV quits E_Thre, unit·s (150).
    pub e_thre: f64,
    /// Battery capacity E_cap, unit·s (2000).
    pub e_cap: f64,
    /// Reward exponent β (2).
    pub beta: f64,
    /// Episode length N_T, slots (100).
    pub horizon: u32,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            unit_m: 100.0,
            area_side: 10.0,
            altitude: 3.0,
            aperture_deg: 60.0,
            d_max: 1.0,
            speed_kmh: 40.0,
            climb_per_slot: 0.4,
            h_min: 0.0,
            carrier_hz: 2.0e9,
            speed_of_light: 299_792_458.0,
            los_excess_db: 1.0,
            tx_psd_dbm_hz: -49.5,
            noise_psd_dbm_hz: -174.0,
            rb_per_uav: 25,
            rb_bandwidth_hz: 180.0e3,
            rate_bps: 250.0e3,
            weight_n: 4.0 * 9.8,
            air_density: 1.225,
            rotor_area_m2: 0.18,
            slot_s: 10.0,
            max_move_time_s: 9.0,
            e_tx: 0.0,
            c_op: 0.0,
            e_thre: 150.0,
            e_cap: 2000.0,
            beta: 2.0,
            horizon: 100,
        }
    }
}

/// A parameter that is out of its range: the field and what is wrong with it.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// The field's name as written in a scenario file.
    pub field: &'static str,
    /// What is wrong, e.g. "must be > 0 (got -1)".
    pub reason: String,
}

impl Params {
    /// Level speed v in metres per second.
    pub fn speed_ms(&self) -> f64 {
        self.speed_kmh / 3.6
    }

    /// Checks every field against its physical range.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_geometry()?;
        self.check_radio()?;
        self.check_flight_and_energy()?;
        self.check_episode()
    }

    /// The area, the serving altitude, the cone and the flight limits.
    fn check_geometry(&self) -> Result<(), ParamError> {
        positive("unit_m", self.unit_m)?;
        positive("area_side", self.area_side)?;
        positive("altitude", self.altitude)?;
        positive("aperture_deg", self.aperture_deg)?;
        if self.aperture_deg >= 180.0 {
            return Err(ParamError {
                field: "aperture_deg",
                reason: format!("must be < 180 (got {})", self.aperture_deg),
            });
        }
        positive("d_max", self.d_max)?;
        positive("speed_kmh", self.speed_kmh)?;
        positive("climb_per_slot", self.climb_per_slot)?;
        non_negative("h_min", self.h_min)?;
        if self.h_min >= self.altitude {
            return Err(ParamError {
                field: "h_min",
                reason: format!(
                    "must be below the serving altitude {} (got {})",
                    self.altitude, self.h_min
                ),
            });
        }
        Ok(())
    }

    /// The carrier, the link budget and the resource blocks.
    fn check_radio(&self) -> Result<(), ParamError> {
        positive("carrier_hz", self.carrier_hz)?;
        positive("speed_of_light", self.speed_of_light)?;
        finite("los_excess_db", self.los_excess_db)?;
        finite("tx_psd_dbm_hz", self.tx_psd_dbm_hz)?;
        finite("noise_psd_dbm_hz", self.noise_psd_dbm_hz)?;
        if self.rb_per_uav == 0 || self.rb_per_uav > 1000 {
            return Err(ParamError {
                field: "rb_per_uav",
                reason: format!("must be in 1..=1000 (got {})", self.rb_per_uav),
            });
        }
        positive("rb_bandwidth_hz", self.rb_bandwidth_hz)?;
        positive("rate_bps", self.rate_bps)?;
        Ok(())
    }

    /// The propulsion power's constants, the slot, the move time and the
    /// battery.
    fn check_flight_and_energy(&self) -> Result<(), ParamError> {
        positive("weight_n", self.weight_n)?;
        positive("air_density", self.air_density)?;
        positive("rotor_area_m2", self.rotor_area_m2)?;
        positive("slot_s", self.slot_s)?;
        positive("max_move_time_s", self.max_move_time_s)?;
        if self.max_move_time_s > self.slot_s {
            return Err(ParamError {
                field: "max_move_time_s",
                reason: format!(
                    "must not exceed the slot length {} s (got {})",
                    self.slot_s, self.max_move_time_s
                ),
            });
        }
        let full_move_s = self.d_max * self.unit_m / self.speed_ms();
        if full_move_s > self.max_move_time_s + 1e-9 {
            return Err(ParamError {
                field: "d_max",
                reason: format!(
                    "a full move takes {full_move_s:.3} s at {} km/h, more than max_move_time_s = {} s",
                    self.speed_kmh, self.max_move_time_s
                ),
            });
        }
        non_negative("e_tx", self.e_tx)?;
        non_negative("c_op", self.c_op)?;
        non_negative("e_thre", self.e_thre)?;
        positive("e_cap", self.e_cap)?;
        if self.e_thre >= self.e_cap {
            return Err(ParamError {
                field: "e_thre",
                reason: format!(
                    "must be below the battery capacity {} (got {})",
                    self.e_cap, self.e_thre
                ),
            });
        }
        Ok(())
    }

    /// The reward's exponent and the horizon.
    fn check_episode(&self) -> Result<(), ParamError> {
        positive("beta", self.beta)?;
        if self.horizon == 0 || self.horizon > 100_000 {
            return Err(ParamError {
                field: "horizon",
                reason: format!("must be in 1..=100000 (got {})", self.horizon),
            });
        }
        Ok(())
    }
}

/// `Ok` when `v` is finite and above zero; the error names `field`.
fn positive(field: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            field,
            reason: format!("must be a finite number > 0 (got {v})"),
        })
    }
}

/// `Ok` when `v` is finite and not below zero.
fn non_negative(field: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            field,
            reason: format!("must be a finite number >= 0 (got {v})"),
        })
    }
}

/// `Ok` when `v` is finite.
fn finite(field: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ParamError {
            field,
            reason: format!("must be finite (got {v})"),
        })
    }
}
