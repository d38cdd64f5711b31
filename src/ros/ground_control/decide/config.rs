//! ground_control's settings in model units, and the epoch of a stamp.

use crate::control::guard::GuardConfig;
use crate::ros::error::ArgsError;

/// The epoch of a stamp `s` seconds with epochs of `period` s:
/// floor(s / T + 1e-6) (docs/ros.md).
pub fn epoch_of(s: f64, period: f64) -> u32 {
    let e = (s / period + 1e-6).floor();
    if e.is_finite() && e >= 0.0 {
        e.min(f64::from(u32::MAX)) as u32
    } else {
        0
    }
}

/// ground_control's settings (its ROS parameters, in model units).
#[derive(Debug, Clone, PartialEq)]
pub struct DeciderConfig {
    /// The UAV names, policy order.
    pub uavs: Vec<String>,
    /// Epoch period T, s.
    pub epoch_period: f64,
    /// E_cap, unit·s: battery percentage × E_cap = E.
    pub battery_capacity: f64,
    /// Epochs without a good state after which a UAV is stale (hovers).
    pub stale_after: u32,
    /// Metres per unit.
    pub unit_m: f64,
    /// Area side L, units.
    pub area_side: f64,
    /// Highest altitude accepted, units (above: out of range).
    pub max_altitude: f64,
    /// Serving altitude H, units: a UAV there serves.
    pub altitude: f64,
    /// Ground altitude h_min, units: a UAV there has not launched.
    pub h_min: f64,
    /// E_Thre, unit·s: a UAV at or below it has quit.
    pub e_thre: f64,
    /// The epoch counted as the policy's t = 0; `None`: the run's first
    /// epoch heard.
    pub epoch_origin: Option<u32>,
    /// The runtime guard (docs/model.md): passive reaction takes over when
    /// the policy's moves predict fewer served users; `None`: no guard.
    pub guard: Option<GuardConfig>,
}

impl DeciderConfig {
    /// The model constants a residual policy's base plans with: the model's
    /// defaults with this node's area, altitudes, battery and epoch.
    pub fn params(&self, d_max: f64) -> crate::model::Params {
        crate::model::Params {
            unit_m: self.unit_m,
            area_side: self.area_side,
            altitude: self.altitude,
            h_min: self.h_min,
            e_thre: self.e_thre,
            e_cap: self.battery_capacity,
            slot_s: self.epoch_period,
            d_max,
            ..crate::model::Params::default()
        }
    }

    /// docs/ros.md's defaults for the UAVs `uavs` in docs/model.md's area: T = 10 s,
    /// E_cap = 2000 unit·s, stale after 3 epochs, altitudes up to 2H.
    pub fn defaults(uavs: Vec<String>) -> Self {
        let p = crate::model::Params::default();
        Self {
            uavs,
            epoch_period: p.slot_s,
            battery_capacity: p.e_cap,
            stale_after: 3,
            unit_m: p.unit_m,
            area_side: p.area_side,
            max_altitude: 2.0 * p.altitude,
            altitude: p.altitude,
            h_min: p.h_min,
            e_thre: p.e_thre,
            epoch_origin: None,
            guard: None,
        }
    }
}

/// A setting that must be a finite number > 0 (`epoch_period` in s,
/// `battery_capacity` in unit·s).
pub(super) fn check_positive(name: &str, unit: &str, v: f64) -> Result<(), ArgsError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ArgsError::new(
            name,
            format!("{name} must be > 0 {unit}, got {v}"),
        ))
    }
}

pub(super) fn check_epoch_period(t: f64) -> Result<(), ArgsError> {
    check_positive("epoch_period", "s", t)
}

pub(super) fn check_battery_capacity(e: f64) -> Result<(), ArgsError> {
    check_positive("battery_capacity", "unit·s", e)
}
