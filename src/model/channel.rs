//! Coverage disk, path loss and SINR (paper, section "Spectrum Access").

use super::params::Params;

/// Tolerance of the coverage test, units (docs/model.md: compare with 1e-9).
pub const COVERAGE_TOLERANCE: f64 = 1e-9;

/// Coverage radius r = H·tan(θ/2) of a UAV at altitude `altitude` with
/// aperture `aperture_deg` (paper, section "Network Environment").
pub fn coverage_radius(altitude: f64, aperture_deg: f64) -> f64 {
    altitude * (aperture_deg.to_radians() / 2.0).tan()
}

/// Whether a user at horizontal distance² `d2` (units²) lies in a disk of
/// radius `radius`, boundary included, with [`COVERAGE_TOLERANCE`].
#[inline]
pub fn covers(d2: f64, radius: f64) -> bool {
    d2.sqrt() <= radius + COVERAGE_TOLERANCE
}

/// 3-D distance d_iu in metres between a UAV at altitude `altitude` (units)
/// and a ground user `horizontal` units away.
pub fn distance_3d_m(horizontal: f64, altitude: f64, unit_m: f64) -> f64 {
    unit_m * (horizontal * horizontal + altitude * altitude).sqrt()
}

/// Path loss PL_iu = 20·log10(4π·f_c·d_iu / c) + η, in dB (paper Eq. PL).
pub fn path_loss_db(distance_m: f64, carrier_hz: f64, speed_of_light: f64, eta_db: f64) -> f64 {
    20.0 * (4.0 * std::f64::consts::PI * carrier_hz * distance_m / speed_of_light).log10() + eta_db
}

/// Channel gain G_iu = 10^(−PL_iu/20), exactly as the paper writes it
/// (paper Eq. sinr; an amplitude ratio, the paper's convention).
pub fn channel_gain(path_loss_db: f64) -> f64 {
    10f64.powf(-path_loss_db / 20.0)
}

/// SINR_iu = P_t·G_iu / (n_0 + Σ_{j≠i} P_t·G_ju) (paper Eq. sinr), with the
/// powers in linear mW/Hz.
#[inline]
pub fn sinr(tx_psd: f64, gain: f64, noise_psd: f64, interfering_gain_sum: f64) -> f64 {
    tx_psd * gain / (noise_psd + tx_psd * interfering_gain_sum)
}

/// Converts a power spectral density from dBm/Hz to linear mW/Hz.
pub fn dbm_to_mw(dbm: f64) -> f64 {
    10f64.powf(dbm / 10.0)
}

/// The channel constants of a parameter set, precomputed for the hot loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Radio {
    /// Coverage radius r, units.
    pub radius: f64,
    /// Largest covered squared horizontal distance, (r + tolerance)², units².
    pub radius2: f64,
    /// Serving altitude squared, units².
    pub altitude2: f64,
    /// Metres per unit.
    pub unit_m: f64,
    /// G·d: since G = 10^(−PL/20) = (c / (4π·f_c·d))·10^(−η/20), the gain of a
    /// link is `gain_metre / d` with d in metres.
    pub gain_metre: f64,
    /// P_t, mW/Hz.
    pub tx_psd: f64,
    /// n_0, mW/Hz.
    pub noise_psd: f64,
}

impl Radio {
    /// Precomputes the channel constants of `p`.
    pub fn new(p: &Params) -> Self {
        let radius = coverage_radius(p.altitude, p.aperture_deg);
        let r = radius + COVERAGE_TOLERANCE;
        Self {
            radius,
            radius2: r * r,
            altitude2: p.altitude * p.altitude,
            unit_m: p.unit_m,
            gain_metre: p.speed_of_light / (4.0 * std::f64::consts::PI * p.carrier_hz)
                * 10f64.powf(-p.los_excess_db / 20.0),
            tx_psd: dbm_to_mw(p.tx_psd_dbm_hz),
            noise_psd: dbm_to_mw(p.noise_psd_dbm_hz),
        }
    }

    /// Gain G of a link with horizontal distance² `d2` (units²); equal to
    /// `channel_gain(path_loss_db(..))` up to rounding.
    #[inline]
    pub fn gain(&self, d2: f64) -> f64 {
        self.gain_metre / (self.unit_m * (d2 + self.altitude2).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_gain_matches_the_paper_formula() {
        let radio = Radio::new(&Params::default());
        for &h in &[0.0, 0.5, 1.0, 1.7, 2.5] {
            let d = distance_3d_m(h, 3.0, 100.0);
            let literal = channel_gain(path_loss_db(d, 2.0e9, 299_792_458.0, 1.0));
            let fast = radio.gain(h * h);
            assert!((fast / literal - 1.0).abs() < 1e-12, "{fast} vs {literal}");
        }
    }

    #[test]
    fn boundary_is_covered_and_just_outside_is_not() {
        let r = coverage_radius(3.0, 60.0);
        assert!(covers(r * r, r));
        assert!(!covers((r + 1e-6) * (r + 1e-6), r));
    }
}
