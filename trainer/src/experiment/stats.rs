//! The statistics of the experiment (SPEC §4): per-trial curves over runs
//! and the headline figures of a mean curve.
//!
//! **Definitions.** Percentiles interpolate linearly between order
//! statistics (the "linear" rule of NumPy, R's type 7). The *mean curve*
//! `m_t` is the mean over runs of the steps of trial `t`. The *plateau* is
//! the mean of `m_t` over the last 50 trials (all trials if fewer). The
//! *moving average* is trailing: `a_t = (m_{t−9} + … + m_t) / 10`, defined
//! for `t ≥ 10`. The *convergence trial* is the first `t ≥ 10` such that
//! `a_u ≤ 1.2 × plateau` for every `u ≥ t`; `null` if `a_T` itself exceeds
//! that bound or `T < 10`.

/// Trailing moving-average window of the convergence criterion (10 trials).
pub const MA_WINDOW: usize = 10;
/// Convergence bound as a multiple of the plateau (1.2).
pub const CONVERGENCE_FACTOR: f64 = 1.2;
/// Trials at the end of the mean curve that define the plateau (50).
pub const PLATEAU_TRIALS: usize = 50;

/// Statistics of one trial over the runs of a method.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CurvePoint {
    /// Trial number, from 1.
    pub trial: u32,
    /// Mean steps.
    pub mean: f64,
    /// Median steps.
    pub median: f64,
    /// 25th percentile of the steps.
    pub p25: f64,
    /// 75th percentile of the steps.
    pub p75: f64,
    /// Fraction of runs that reached the goal in this trial.
    pub success_rate: f64,
}

/// Percentile `p` ∈ [0, 100] of ascending `sorted` values, interpolating
/// linearly between order statistics (NumPy's default, R type 7); NaN for
/// an empty slice.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * (p / 100.0).clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// Per-trial statistics over runs; `steps[r][t]` are the steps of run r in
/// trial t+1, `success[r][t]` likewise. All runs must have the same length.
pub fn curve_stats(steps: &[Vec<u32>], success: &[Vec<bool>]) -> Vec<CurvePoint> {
    // Runs cut by an environment-step budget may hold different numbers
    // of trials: the curve covers the trials every run has.
    let trials = steps
        .iter()
        .map(Vec::len)
        .chain(success.iter().map(Vec::len))
        .min()
        .unwrap_or(0);
    let runs = steps.len() as f64;
    (0..trials)
        .map(|t| {
            let mut v: Vec<f64> = steps.iter().map(|r| f64::from(r[t])).collect();
            v.sort_by(f64::total_cmp);
            let ok = success.iter().filter(|r| r[t]).count() as f64;
            CurvePoint {
                trial: t as u32 + 1,
                mean: v.iter().sum::<f64>() / runs,
                median: percentile(&v, 50.0),
                p25: percentile(&v, 25.0),
                p75: percentile(&v, 75.0),
                success_rate: ok / runs,
            }
        })
        .collect()
}

/// Mean of the last `min(50, len)` values of the mean curve (NaN if empty).
pub fn plateau(mean: &[f64]) -> f64 {
    let n = mean.len().min(PLATEAU_TRIALS);
    if n == 0 {
        return f64::NAN;
    }
    mean[mean.len() - n..].iter().sum::<f64>() / n as f64
}

/// Trailing moving average: element `i` is the mean of
/// `values[i + 1 − window ..= i]`, for `i ≥ window − 1` (so the result has
/// `len − window + 1` elements, none if `len < window`).
pub fn moving_average(values: &[f64], window: usize) -> Vec<f64> {
    if window == 0 {
        return Vec::new();
    }
    values
        .windows(window)
        .map(|w| w.iter().sum::<f64>() / window as f64)
        .collect()
}

/// The convergence trial of a mean curve (index 0 = trial 1): the first
/// trial `t ≥ window` whose trailing moving average, and every later one,
/// is ≤ `factor × plateau`; `None` if even the last one is above.
pub fn convergence_trial(mean: &[f64], window: usize, factor: f64, plateau: f64) -> Option<u32> {
    let ma = moving_average(mean, window);
    let bound = factor * plateau;
    // ma[i] ends at trial i + window.
    let last_above = ma.iter().rposition(|&a| a > bound || a.is_nan());
    let first_ok = last_above.map_or(0, |i| i + 1);
    (first_ok < ma.len()).then(|| (first_ok + window) as u32)
}

/// Mean and sample standard deviation (`None` for fewer than two values).
pub fn mean_std(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = (v.len() > 1)
        .then(|| (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt());
    (mean, sd)
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_linearly() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 100.0), 4.0);
        assert_eq!(percentile(&v, 50.0), 2.5);
        // NumPy: np.percentile([1, 2, 3, 4], 25) == 1.75, 75 → 3.25.
        assert_eq!(percentile(&v, 25.0), 1.75);
        assert_eq!(percentile(&v, 75.0), 3.25);
        assert_eq!(percentile(&[7.0], 25.0), 7.0);
        assert!(percentile(&[], 50.0).is_nan());
        // Odd length: the median is the middle element.
        assert_eq!(percentile(&[1.0, 10.0, 100.0], 50.0), 10.0);
    }

    #[test]
    fn curve_stats_over_runs() {
        let steps = vec![vec![10, 100], vec![20, 300], vec![30, 200], vec![40, 400]];
        let success = vec![
            vec![true, false],
            vec![true, true],
            vec![false, true],
            vec![true, true],
        ];
        let c = curve_stats(&steps, &success);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].trial, 1);
        assert_eq!(c[0].mean, 25.0);
        assert_eq!(c[0].median, 25.0);
        assert_eq!(c[0].p25, 17.5);
        assert_eq!(c[0].p75, 32.5);
        assert_eq!(c[0].success_rate, 0.75);
        assert_eq!(c[1].mean, 250.0);
        assert_eq!(c[1].success_rate, 0.75);
    }

    #[test]
    fn moving_average_is_trailing() {
        let ma = moving_average(&[1.0, 2.0, 3.0, 4.0, 5.0], 2);
        assert_eq!(ma, vec![1.5, 2.5, 3.5, 4.5]);
        assert!(moving_average(&[1.0], 2).is_empty());
    }

    #[test]
    fn convergence_trial_on_a_hand_made_curve() {
        // 30 trials at 1000 steps, then 70 at 50: the plateau is 50, the
        // bound 60. The trailing 10-window ending at trial t holds
        // (t − 30) trials at 50 and (40 − t) at 1000 for 31 ≤ t ≤ 39, so
        // trial 39 averages 145 > 60 and trial 40 is the first at 50.
        let mut mean = vec![1000.0; 30];
        mean.extend(std::iter::repeat_n(50.0, 70));
        let p = plateau(&mean);
        assert_eq!(p, 50.0);
        assert_eq!(convergence_trial(&mean, 10, 1.2, p), Some(40));

        // A spike of 200 steps at trial 70 (index 69): the plateau becomes
        // (49·50 + 200)/50 = 53, the bound 63.6; windows ending at trials
        // 70..=79 average 65 > 63.6, so convergence moves to trial 80.
        let mut spiky = mean.clone();
        spiky[69] = 200.0;
        let p = plateau(&spiky);
        assert_eq!(p, 53.0);
        assert_eq!(convergence_trial(&spiky, 10, 1.2, p), Some(80));

        // A flat curve has converged as soon as the first window is full.
        assert_eq!(convergence_trial(&[80.0; 60], 10, 1.2, 80.0), Some(10));
        // A curve whose last window is above the bound never converged.
        let mut late = vec![50.0; 60];
        late[59] = 1000.0;
        assert_eq!(convergence_trial(&late, 10, 1.2, 50.0), None);
        // Too short for one window.
        assert_eq!(convergence_trial(&[50.0; 5], 10, 1.2, 50.0), None);
    }

    #[test]
    fn plateau_uses_the_last_50_trials() {
        let mut mean = vec![1000.0; 150];
        mean.extend(std::iter::repeat_n(40.0, 50));
        assert_eq!(plateau(&mean), 40.0);
        assert_eq!(plateau(&[2.0, 4.0]), 3.0);
        assert!(plateau(&[]).is_nan());
    }

    #[test]
    fn sample_std() {
        let (m, sd) = mean_std(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(m, 5.0);
        assert!((sd.unwrap() - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(mean_std(&[3.0]).1, None);
    }
}
