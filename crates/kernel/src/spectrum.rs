//! Power spectrum of X(T) over the kept window (docs/model.md section 5), with frequencies in
//! multiples of the rotation frequency.
//!
//! The kept window spans `keep` forcing periods, so FFT bin m is the frequency m / keep times
//! the rotation frequency (1x is bin `keep`). The mean is removed and a Hann window applied
//! before the real FFT; power is |X_m|^2 normalised so that the largest bin is 1.

use realfft::RealFftPlanner;

/// A one-sided power spectrum.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Spectrum {
    /// Frequency of each bin in multiples of the rotation frequency.
    pub order: Vec<f64>,
    /// Power of each bin, normalised to a maximum of 1.
    pub power: Vec<f64>,
    /// The peaks, strongest first.
    pub peaks: Vec<Peak>,
}

/// A local maximum of the spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// Frequency in multiples of the rotation frequency.
    pub order: f64,
    /// Normalised power.
    pub power: f64,
}

/// Peaks weaker than this fraction of the strongest are not reported (-30 dB).
pub const PEAK_FLOOR: f64 = 1e-3;
/// At most this many peaks are reported.
pub const MAX_PEAKS: usize = 12;

/// The spectrum of `samples` (one per step, `steps_per_period` a period), up to `max_order`
/// times the rotation frequency.
pub fn power_spectrum(samples: &[f64], steps_per_period: usize, max_order: f64) -> Spectrum {
    let len = samples.len();
    if len < 4 {
        return Spectrum::default();
    }
    let mean = samples.iter().sum::<f64>() / len as f64;
    let mut input: Vec<f64> = samples
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / len as f64).cos();
            (v - mean) * w
        })
        .collect();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(len);
    let mut output = fft.make_output_vec();
    fft.process(&mut input, &mut output)
        .expect("buffer lengths come from the planner");
    let periods = len as f64 / steps_per_period as f64;
    let mut order = Vec::new();
    let mut power = Vec::new();
    for (m, c) in output.iter().enumerate() {
        let o = m as f64 / periods;
        if o > max_order {
            break;
        }
        order.push(o);
        power.push(c.norm_sqr());
    }
    let max = power.iter().cloned().fold(0.0f64, f64::max);
    if max > 0.0 {
        for p in power.iter_mut() {
            *p /= max;
        }
    }
    let mut peaks: Vec<Peak> = (1..power.len().saturating_sub(1))
        .filter(|&m| power[m] > power[m - 1] && power[m] >= power[m + 1] && power[m] >= PEAK_FLOOR)
        .map(|m| Peak {
            order: order[m],
            power: power[m],
        })
        .collect();
    peaks.sort_by(|a, b| b.power.total_cmp(&a.power));
    peaks.truncate(MAX_PEAKS);
    Spectrum {
        order,
        power,
        peaks,
    }
}
