//! Computing the presets: a sweep's points in parallel (the kernel's SIMD batches on a rayon
//! pool), and single points with their trajectories.

use std::time::Instant;

use rayon::prelude::*;
use rayon::ThreadPool;
use rotorsweep_kernel::{
    compute_points_parallel, power_spectrum, trajectory, LyapunovOptions, Numerics, PointParams,
    PointResult, Spectrum, Trajectory,
};
use rotorsweep_plot::SPECTRUM_MAX_ORDER;
use rotorsweep_spec::{AxisParam, JobSpec, DEFAULT_MAX_POINTS};

use crate::error::ReproduceError;

/// How much computing a run does: the paper's resolution, or quick coarse steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Settings {
    /// Quick mode: coarse sweeps and short runs (the test suite's mode).
    pub quick: bool,
}

/// Points per sweep in quick mode.
pub const QUICK_SWEEP_POINTS: usize = 28;

impl Settings {
    /// The numerics a preset's point runs with: the preset's own at full resolution; in quick
    /// mode discard 20, keep 30 and two fifths of the steps per period (500 -> 200, fig. 2's
    /// 300 -> 120, so that fig. 1 and fig. 2 still differ by their time step).
    pub fn numerics(&self, n: Numerics) -> Numerics {
        if !self.quick {
            return n;
        }
        Numerics {
            steps_per_period: (n.steps_per_period * 2 / 5).max(8),
            discard: 20,
            keep: 30,
            ..n
        }
    }

    /// Adjusts one point to this run: its numerics, and the Lyapunov exponent switched on (the
    /// regime of a non-periodic point is then decided by the LLE, not by the Poincare-map
    /// heuristic).
    pub fn adjust(&self, mut p: PointParams) -> PointParams {
        p.numerics = self.numerics(p.numerics);
        p.lyapunov = Some(LyapunovOptions::default());
        p
    }
}

/// A computed sweep.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The swept parameter.
    pub param: AxisParam,
    /// The swept parameter's value at each point.
    pub xs: Vec<f64>,
    /// Each point's parameters.
    pub params: Vec<PointParams>,
    /// Each point's result.
    pub results: Vec<PointResult>,
    /// Wall time of the computation, seconds.
    pub seconds: f64,
}

impl Sweep {
    /// The regime of each point.
    pub fn kinds(&self) -> Vec<rotorsweep_kernel::RegimeKind> {
        self.results.iter().map(|r| r.regime.kind).collect()
    }

    /// Points that diverged.
    pub fn diverged(&self) -> usize {
        self.results
            .iter()
            .filter(|r| r.regime.kind == rotorsweep_kernel::RegimeKind::Diverged)
            .count()
    }
}

/// The validated spec of preset `name`.
pub fn preset_spec(name: &str) -> Result<JobSpec, ReproduceError> {
    let spec = rotorsweep_spec::presets::preset(name)
        .ok_or_else(|| ReproduceError::UnknownFigure(name.to_owned()))?;
    Ok(spec.validate(DEFAULT_MAX_POINTS)?)
}

/// The grid a sweep runs on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Grid {
    /// The preset's own grid (the paper's resolution).
    Preset,
    /// The preset's range at this step.
    Step(f64),
    /// About this many points evenly spaced over the preset's range.
    Count(usize),
}

/// The points of a sweep preset on `grid` under `settings`; in quick mode every grid becomes
/// [`QUICK_SWEEP_POINTS`] evenly spaced points over the same range.
pub fn sweep_points(
    name: &str,
    settings: Settings,
    grid: Grid,
) -> Result<(AxisParam, Vec<PointParams>), ReproduceError> {
    let mut spec = preset_spec(name)?;
    let Some(axis) = spec.sweep.first_mut() else {
        return Err(ReproduceError::NotASweep(name.to_owned()));
    };
    let param = axis.param;
    let grid = if settings.quick {
        Grid::Count(QUICK_SWEEP_POINTS)
    } else {
        grid
    };
    match grid {
        Grid::Preset => {}
        Grid::Step(step) => {
            axis.values = None;
            axis.step = Some(step);
        }
        Grid::Count(n) => coarsen(axis, n),
    }
    if grid != Grid::Preset {
        spec = spec.validate(DEFAULT_MAX_POINTS)?;
    }
    let points = spec.points().map(|p| settings.adjust(p)).collect();
    Ok((param, points))
}

/// Replaces an axis by about `n` points over the same range.
pub fn coarsen(axis: &mut rotorsweep_spec::Axis, n: usize) {
    if let Some(values) = axis.values.as_mut() {
        let stride = values.len().div_ceil(n).max(1);
        *values = values.iter().step_by(stride).copied().collect();
    } else if let (Some(start), Some(stop)) = (axis.start, axis.stop) {
        axis.step = Some((stop - start) / (n.max(2) - 1) as f64);
    }
}

/// The point of a single-point preset under `settings`.
pub fn single_point(name: &str, settings: Settings) -> Result<PointParams, ReproduceError> {
    let spec = preset_spec(name)?;
    if spec.point_count() == 0 {
        return Err(ReproduceError::NotASweep(name.to_owned()));
    }
    Ok(settings.adjust(spec.point(0)))
}

/// Computes `points` on `pool`, results in order: the kernel's parallel entry point, which
/// keeps every thread's SIMD lanes full from a shared queue and spreads the scalar points (the
/// GL reference: seconds each) over the threads one by one.
pub fn compute(pool: &ThreadPool, points: &[PointParams]) -> Vec<PointResult> {
    pool.install(|| compute_points_parallel(points))
}

/// Computes a sweep.
pub fn compute_sweep(pool: &ThreadPool, param: AxisParam, params: Vec<PointParams>) -> Sweep {
    let t = Instant::now();
    let results = compute(pool, &params);
    Sweep {
        param,
        xs: params.iter().map(|p| param.value(&p.model)).collect(),
        params,
        results,
        seconds: t.elapsed().as_secs_f64(),
    }
}

/// A computed single point with its trajectory over the kept window (every step).
#[derive(Clone, Debug)]
pub struct Single {
    /// The parameters.
    pub params: PointParams,
    /// The trajectory, one row per step.
    pub trajectory: Trajectory,
    /// The result (with the LLE).
    pub result: PointResult,
    /// The power spectrum of X over the kept window, up to [`SPECTRUM_MAX_ORDER`] (computed
    /// once: the figure draws it, the report lists its peaks).
    pub spectrum: Spectrum,
}

/// Computes single points with their trajectories, in parallel, in order.
pub fn compute_singles(pool: &ThreadPool, points: &[PointParams]) -> Vec<Single> {
    pool.install(|| {
        points
            .par_iter()
            .map(|p| {
                let (trajectory, result) = trajectory(p, 1);
                let spectrum = power_spectrum(
                    &trajectory.x,
                    p.numerics.steps_per_period,
                    SPECTRUM_MAX_ORDER,
                );
                Single {
                    params: *p,
                    trajectory,
                    result,
                    spectrum,
                }
            })
            .collect()
    })
}
