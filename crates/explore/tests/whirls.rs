//! Attractors of a case known in closed form: the circular whirls of the rotor with ordinary
//! viscous damping (alpha = 1), no friction (f = 0) and no gravity (G = 0), run through the
//! real kernel and grouped by `rotorsweep_explore` over a sweep of s through its bistable
//! interval, against the whirls' radii and Poincare states, the interval's ends (grazing and a
//! fold) and the births and vanishings they put where theory says.
//!
//! # The closed form
//!
//! With Z = X + iY, alpha = 1, f = 0 and G = 0 the model's equations (docs/model.md) are
//!
//! ```text
//! Z'' = beta e^{iT} - (2 zeta / s) D[Z] - Z / s^2 - (kappa / s^2) (1 - 1/R) Z [R >= 1],  R = |Z|
//! ```
//!
//! They are invariant under rotation (Z -> Z e^{i theta} with T -> T + theta), so they have
//! synchronous circular whirls Z = A e^{iT}, A complex, r = |A|: on such a whirl R = r is
//! constant and the contact force is linear in Z, k(r) = kappa (1 - 1/r) for r >= 1, 0 below.
//! For the continuous derivative D[e^{iT}] = i e^{iT}. The kernel's D at alpha = 1 is the
//! CFE operator, which at alpha = 1 is the backward difference (u_k - u_{k-1}) / h of the
//! samples, held over each RK4 step [T_k, T_k + h] (h = 2 pi / N): its response to e^{iT} is
//! (1 - e^{-ih}) / h at the samples, times the fundamental of the hold,
//! (1 / 2 pi) sum_k int_{T_k}^{T_k + h} e^{i(T_k - T)} dT = (1 - e^{-ih}) / (ih), so
//!
//! ```text
//! d = (1 - e^{-ih})^2 / (i h^2) = i e^{-ih} c,   c = sinc^2(h / 2) = (sin(h/2) / (h/2))^2.
//! ```
//!
//! (A damping term one step late acts as a stiffness 2 zeta s h: it moves the radii by about
//! 1e-3, so it belongs to the closed form.) Substituting, times s^2:
//!
//! ```text
//! A (1 - s^2 + k(r) + eps + i eta) = beta s^2,   eps = 2 zeta s c sin h,  eta = 2 zeta s c cos h.
//! ```
//!
//! Its modulus squared gives r:
//! - **free whirl** (no contact, r < 1): r^2 ((1 - s^2 + eps)^2 + eta^2) = beta^2 s^4, so
//!   r = beta s^2 / sqrt((1 - s^2 + eps)^2 + eta^2), valid where that is below 1;
//! - **contact whirls** (r >= 1): with a = 1 + kappa - s^2 + eps, r^2 |a - kappa / r + i eta|^2
//!   = beta^2 s^4 is the quadratic (a^2 + eta^2) r^2 - 2 a kappa r + kappa^2 - beta^2 s^4 = 0,
//!   whose roots of at least 1 are the whirls.
//!
//! Then A = beta s^2 / (1 - s^2 + k(r) + eps + i eta), and the Poincare sample at T = 2 pi m is
//! (X, X', Y, Y') = (Re A, -Im A, Im A, Re A) (Z' = i A e^{iT}).
//!
//! The contact stiffness hardens the spring, so the response curve bends to higher s: the
//! **grazing** speed s_g, where the free whirl's radius is 1, is where the free whirl appears
//! from above (below it, down to the lower grazing, its radius would be above 1 and only the
//! contact whirl exists); the **fold** s_f, where the quadratic's discriminant
//! a^2 kappa^2 - (a^2 + eta^2)(kappa^2 - beta^2 s^4) vanishes, is where the upper contact whirl
//! meets the middle one and both disappear (its zero between grazing and a = 0; a second zero
//! beyond a = 0 has both roots negative). On (s_g, s_f) there are three whirls: the free one
//! and the upper contact one are attractors (the forced response of a damped linear system, and
//! the resonant branch of a hardening spring), the middle contact one is the saddle between
//! their basins; outside, one attractor. With the paper's zeta, beta, kappa and N = 500 the
//! interval is about (1.3635, 3.3105). The test computes both ends from these formulas by
//! bisection and checks the stability claims itself: every attractor found must be one of the
//! two whirls named stable, and both must be found inside.
//!
//! # Tolerances
//!
//! - **Positions**: every Poincare row of an attractor lies within 1e-5 of its whirl's
//!   state, relative to the radius. What the closed form leaves out: the RK4 error (O(h^4):
//!   h times the fastest frequency sqrt(1 + kappa) / s is at most 0.045 here, to the fourth
//!   4e-6), the hold's harmonics (at N +- 1 times the forcing frequency, passed by the rotor at
//!   about 1/N^2 = 4e-6 of the damping force) and what 400 discarded periods have not settled.
//!   Measured: 3.5e-6 at worst; against the continuous closed form (d = i) about 1e-2, which
//!   the test also asserts (at least 100 times worse), so the tolerance tells the two apart.
//! - **Margin from the ends**: counts are checked at values at least 0.03 from either end. The
//!   ends of the continuous closed form (d = i) lie 0.0034 and 0.0019 from the corrected ones,
//!   a measure of how much the discretisation moves them; the margin is about ten times that,
//!   and also keeps the values away from the fold's critical slowing down (the upper whirl's
//!   contraction rate vanishes there like sqrt(s_f - s)).

use rayon::prelude::*;
use rotorsweep_explore::{basin_fractions, EventKind, Signature, Tolerance};
use rotorsweep_kernel::{
    compute_point, InitialState, PointParams, PointResult, RegimeKind, Status,
};
use rotorsweep_spec::JobSpec;
use serde_json::json;

/// A circular whirl of the closed form.
#[derive(Clone, Copy, Debug)]
struct Whirl {
    radius: f64,
    /// (X, X', Y, Y') at T = 2 pi m.
    state: [f64; 4],
    contact: bool,
}

/// The constants of the closed form at one value of s.
struct Closed {
    s: f64,
    beta: f64,
    kappa: f64,
    eps: f64,
    eta: f64,
}

impl Closed {
    fn of(p: &PointParams, corrected: bool) -> Closed {
        let m = &p.model;
        let h = std::f64::consts::TAU / p.numerics.steps_per_period as f64;
        let (eps, eta) = if corrected {
            let c = ((h / 2.0).sin() / (h / 2.0)).powi(2);
            (
                2.0 * m.zeta * m.s * c * h.sin(),
                2.0 * m.zeta * m.s * c * h.cos(),
            )
        } else {
            (0.0, 2.0 * m.zeta * m.s)
        };
        Closed {
            s: m.s,
            beta: m.beta,
            kappa: m.kappa,
            eps,
            eta,
        }
    }

    /// The free whirl's radius (whether or not it is below 1).
    fn free_radius(&self) -> f64 {
        let s2 = self.s * self.s;
        self.beta * s2 / ((1.0 - s2 + self.eps).powi(2) + self.eta.powi(2)).sqrt()
    }

    /// The contact quadratic's (a, a^2 + eta^2, discriminant / 4).
    fn quadratic(&self) -> (f64, f64, f64) {
        let a = 1.0 + self.kappa - self.s * self.s + self.eps;
        let q = a * a + self.eta * self.eta;
        let c = self.kappa * self.kappa - self.beta.powi(2) * self.s.powi(4);
        (a, q, a * a * self.kappa * self.kappa - q * c)
    }

    /// The whirl of radius r (its A from the complex equation).
    fn whirl(&self, r: f64) -> Whirl {
        let k = if r >= 1.0 {
            self.kappa * (1.0 - 1.0 / r)
        } else {
            0.0
        };
        let (re, im) = (1.0 - self.s * self.s + k + self.eps, self.eta);
        let n = re * re + im * im;
        let g = self.beta * self.s * self.s;
        let (ar, ai) = (g * re / n, -g * im / n);
        Whirl {
            radius: r,
            state: [ar, -ai, ai, ar],
            contact: r >= 1.0,
        }
    }

    /// Every whirl: the free one (radius below 1), then the contact ones, the upper first.
    fn whirls(&self) -> Vec<Whirl> {
        let mut w = Vec::new();
        let free = self.free_radius();
        if free < 1.0 {
            w.push(self.whirl(free));
        }
        let (a, q, disc) = self.quadratic();
        if disc >= 0.0 {
            for r in [
                (a * self.kappa + disc.sqrt()) / q,
                (a * self.kappa - disc.sqrt()) / q,
            ] {
                if r >= 1.0 {
                    w.push(self.whirl(r));
                }
            }
        }
        w
    }

    /// The attractors: the free whirl and the upper contact one (not the middle, a saddle).
    fn stable(&self) -> Vec<Whirl> {
        let all = self.whirls();
        let mut out: Vec<Whirl> = all.iter().copied().filter(|w| !w.contact).collect();
        out.extend(all.iter().copied().find(|w| w.contact));
        out
    }
}

/// The root of `g` in [lo, hi] (a sign change), by bisection to rounding.
fn bisect(g: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let below = g(lo) < 0.0;
    assert_ne!(below, g(hi) < 0.0, "no sign change in [{lo}, {hi}]");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (g(mid) < 0.0) == below {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn job(values: &[f64]) -> JobSpec {
    let spec = json!({
        "model": {"alpha": 1.0, "f": 0.0, "G": 0.0},
        "numerics": {"discard": 400, "keep": 64},
        "sweep": [{"param": "s", "values": values}]
    });
    JobSpec::parse_with_limit(&spec.to_string(), 100_000_000).unwrap()
}

/// The model at `s` (the job's point at that value with s replaced: the same constants).
fn at(base: &PointParams, s: f64) -> PointParams {
    let mut p = *base;
    p.model.s = s;
    p
}

/// The ends of the bistable interval of `base`'s model: grazing, then the fold.
fn ends(base: &PointParams, corrected: bool) -> (f64, f64) {
    let c = |s| Closed::of(&at(base, s), corrected);
    let grazing = bisect(|s| c(s).free_radius() - 1.0, 1.1, 2.0);
    // The fold is the discriminant's zero between grazing (two contact roots, one of them 1)
    // and a = 0 (s^2 = 1 + kappa: there the discriminant is -eta^2 (kappa^2 - beta^2 s^4) < 0);
    // beyond, where it turns positive again, both roots are negative (a < 0).
    let a_zero = (1.0 + base.model.kappa).sqrt();
    let fold = bisect(|s| c(s).quadratic().2, grazing + 1e-9, a_zero);
    (grazing, fold)
}

/// The whirl's state times `scale` as a start, its velocity compensated for the damping
/// operator's empty history: the kernel's histories are zero before T = 0 (docs/model.md), so
/// its first backward difference is X(0) / h rather than about X'(0), a force (2 zeta / s)
/// X(0) / h too strong for one step h, an impulse of -(2 zeta / s) X(0) on X' (and so on Y').
fn state_of(p: &PointParams, w: &Whirl, scale: f64) -> InitialState {
    let kick = 2.0 * p.model.zeta / p.model.s;
    let (x, y) = (w.state[0] * scale, w.state[2] * scale);
    InitialState {
        x,
        xdot: w.state[1] * scale + kick * x,
        y,
        ydot: w.state[3] * scale + kick * y,
    }
}

/// The starts at one value: rest, two plain displacements, and near both branches (2% inside
/// and outside the whirl's state). Where a branch does not exist the start is where it would
/// be (the free formula's state, radius above 1) or where it was last (the upper whirl at
/// the fold), so that a second attractor there would be found.
fn starts(p: &PointParams, fold: f64) -> Vec<InitialState> {
    let c = Closed::of(p, true);
    let free = c.whirl(c.free_radius().min(0.999));
    let upper = c
        .whirls()
        .into_iter()
        .find(|w| w.contact)
        .unwrap_or_else(|| {
            let f = Closed::of(&at(p, fold), true);
            f.whirls().into_iter().find(|w| w.contact).unwrap()
        });
    let plain = |x: f64, y: f64| InitialState {
        x,
        xdot: 0.0,
        y,
        ydot: 0.0,
    };
    vec![
        InitialState::REST,
        plain(2.0, 0.0),
        plain(-4.0, 1.0),
        state_of(p, &free, 1.02),
        state_of(p, &upper, 0.98),
        state_of(p, &upper, 1.02),
    ]
}

/// The largest distance from a Poincare row to the whirl's state, relative to its radius.
fn off(rows: &[[f64; 4]], w: &Whirl) -> f64 {
    rows.iter()
        .map(|r| {
            r.iter()
                .zip(&w.state)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
        / w.radius
}

#[test]
fn the_attractors_are_the_closed_forms_stable_whirls_born_and_vanishing_at_its_ends() {
    let base = job(&[1.0]).point(0);
    assert_eq!(
        (base.model.alpha, base.model.f, base.model.big_g),
        (1.0, 0.0, 0.0)
    );
    let (grazing, fold) = ends(&base, true);
    let (g0, f0) = ends(&base, false);
    eprintln!("bistable interval ({grazing}, {fold}); continuous derivative ({g0}, {f0})");
    assert!(1.3 < grazing && grazing < fold && fold < 3.5);
    let margin = 0.03;
    assert!(
        (grazing - g0).abs() * 5.0 < margin && (fold - f0).abs() * 5.0 < margin,
        "the discretisation moves the ends by less than a fifth of the margin"
    );
    // s = 1.0 .. 4.0 step 0.1, away from the ends by the margin.
    let values: Vec<f64> = (0..=30)
        .map(|k| 1.0 + 0.1 * k as f64)
        .filter(|s| (s - grazing).abs() >= margin && (s - fold).abs() >= margin)
        .collect();
    let spec = job(&values);
    let points: Vec<Vec<PointParams>> = (0..values.len())
        .map(|v| {
            let p = spec.point(v);
            starts(&p, fold)
                .into_iter()
                .map(|ic| {
                    let mut q = p;
                    q.model.initial = ic;
                    q
                })
                .collect()
        })
        .collect();
    let results: Vec<Vec<PointResult>> = points
        .par_iter()
        .map(|ps| ps.iter().map(compute_point).collect())
        .collect();
    let tol = Tolerance::default();
    let mut worst: f64 = 0.0;
    let mut worst_uncorrected: f64 = 0.0;
    let per_value: Vec<(f64, Vec<Option<Signature>>)> = values
        .iter()
        .zip(&results)
        .map(|(&s, rs)| {
            for r in rs {
                assert_eq!(r.status, Status::Ok, "s = {s}: {:?}", r.status);
            }
            (s, rs.iter().map(|r| Some(Signature::of(r))).collect())
        })
        .collect();
    let f = basin_fractions(per_value, &tol);
    for (v, (fr, ps)) in f.values.iter().zip(&points).enumerate() {
        let s = values[v];
        let c = Closed::of(&ps[0], true);
        let stable = c.stable();
        let inside = grazing < s && s < fold;
        assert_eq!(
            stable.len(),
            if inside { 2 } else { 1 },
            "s = {s}: {stable:?}"
        );
        assert_eq!(
            fr.attractors.len(),
            stable.len(),
            "s = {s}: {} attractors found, the closed form has {}: {:?}",
            fr.attractors.len(),
            stable.len(),
            fr.attractors
        );
        // Each attractor is one of the stable whirls, a different one each, every row of its
        // representative within the tolerance of the whirl's state.
        let mut matched = vec![false; stable.len()];
        for a in &fr.attractors {
            let rows = a.representative.rows();
            assert_eq!(rows.len(), 64);
            let (i, d) = stable
                .iter()
                .enumerate()
                .map(|(i, w)| (i, off(rows, w)))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap();
            assert!(
                d < 1e-5,
                "s = {s}: attractor {} off its whirl {:?} by {d:e}",
                a.id,
                stable[i]
            );
            assert!(!matched[i], "s = {s}: two attractors on one whirl");
            matched[i] = true;
            worst = worst.max(d);
            let radius = (rows[63][0].powi(2) + rows[63][2].powi(2)).sqrt();
            assert!((radius - stable[i].radius).abs() <= 1e-5 * stable[i].radius);
            let plain = Closed::of(&ps[0], false).stable();
            let j = plain
                .iter()
                .position(|w| w.contact == stable[i].contact)
                .unwrap();
            worst_uncorrected = worst_uncorrected.max(off(rows, &plain[j]));
        }
    }
    eprintln!(
        "worst relative distance of a Poincare row from its whirl: {worst:e} (the continuous \
         closed form: {worst_uncorrected:e})"
    );
    assert!(worst_uncorrected > 100.0 * worst && worst_uncorrected > 1e-3);
    // Born where the free whirl appears (the first value past grazing), vanished where the
    // upper contact whirl goes (the first value past the fold), nothing else.
    let first_past = |end: f64| values.iter().copied().find(|&s| s > end).unwrap();
    assert_eq!(f.events.len(), 2, "{:?}", f.events);
    let born = f.events.iter().find(|e| e.kind == EventKind::Born).unwrap();
    assert_eq!(born.value, first_past(grazing));
    let gone = f
        .events
        .iter()
        .find(|e| {
            matches!(
                e.kind,
                EventKind::Vanished { .. } | EventKind::Merged { .. }
            )
        })
        .unwrap();
    assert_eq!(gone.value, first_past(fold));
    // The one that vanished is the contact whirl: at the last value before the fold it is
    // the attractor with the larger radius.
    let last = f.values.iter().rev().find(|v| v.value < fold).unwrap();
    let big = last
        .attractors
        .iter()
        .max_by(|a, b| {
            let r = |x: &rotorsweep_explore::fractions::ValueAttractor| {
                let row = x.representative.rows()[0];
                row[0].hypot(row[2])
            };
            r(a).total_cmp(&r(b))
        })
        .unwrap();
    assert_eq!(gone.attractor, big.id);
}

/// The basins job of this case at `values`, K = 64 starts drawn from `seed` over positions and
/// velocities in [-2, 2].
fn basins_job(values: &[f64], seed: u64) -> JobSpec {
    let range = json!([-2, 2]);
    let spec = json!({
        "model": {"alpha": 1.0, "f": 0.0, "G": 0.0},
        "numerics": {"discard": 400, "keep": 64},
        "basins": {"samples": 64, "seed": seed, "x0": range, "y0": range,
                   "xdot0": range, "ydot0": range},
        "sweep": [{"param": "s", "values": values}]
    });
    JobSpec::parse_with_limit(&spec.to_string(), 100_000_000).unwrap()
}

/// Two seeds of 64 starts each at three values inside the bistable interval: every attractor
/// either finds is one of the two stable whirls (nothing else), both whirls are found by the
/// two seeds together, and each whirl's share of the starts agrees between the seeds within
/// their sampling error: a difference of two binomial shares of K = 64 has a standard
/// deviation of sqrt(2 p (1 - p) / K) (at most 0.088), and the test allows three of them
/// around the pooled share p. (In [-2, 2]^4 the free whirl's basin is small, 3% to 19% of the
/// starts, so at s = 2 one seed may miss it; three deviations of a share that small are a
/// loose bound, the normal approximation being poor there.)
#[test]
fn two_seeds_share_the_basins_within_their_sampling_error() {
    let values = [2.0, 2.5, 3.0];
    let k = 64usize;
    let shares: Vec<Vec<Vec<f64>>> = [1u64, 2]
        .iter()
        .map(|&seed| {
            let job = basins_job(&values, seed);
            let results: Vec<PointResult> = (0..job.point_count())
                .into_par_iter()
                .map(|i| compute_point(&job.point(i)))
                .collect();
            let per_value = (0..values.len()).map(|v| {
                let sigs = results[v * k..(v + 1) * k]
                    .iter()
                    .map(|r| Some(Signature::of(r)))
                    .collect();
                (values[v], sigs)
            });
            let f = basin_fractions(per_value, &Tolerance::default());
            f.values
                .iter()
                .enumerate()
                .map(|(v, fr)| {
                    let stable = Closed::of(&job.point(v * k), true).stable();
                    assert_eq!(stable.len(), 2);
                    // Each attractor is a stable whirl; its share goes to that whirl.
                    let mut share = vec![0.0; stable.len()];
                    for a in &fr.attractors {
                        let (i, d) = stable
                            .iter()
                            .enumerate()
                            .map(|(i, w)| (i, off(a.representative.rows(), w)))
                            .min_by(|x, y| x.1.total_cmp(&y.1))
                            .unwrap();
                        assert!(d < 1e-5, "seed {seed}, s = {}: off by {d:e}", fr.value);
                        share[i] += a.share;
                    }
                    share
                })
                .collect()
        })
        .collect();
    for (v, &s) in values.iter().enumerate() {
        for (w, (&a, &b)) in shares[0][v].iter().zip(&shares[1][v]).enumerate() {
            let p = 0.5 * (a + b);
            let sd = (2.0 * p * (1.0 - p) / k as f64).sqrt();
            eprintln!(
                "s = {s}, whirl {w}: shares {a} and {b} (3 sd = {})",
                3.0 * sd
            );
            assert!(
                p > 0.0 && p < 1.0,
                "s = {s}: whirl {w} found by neither or by every start"
            );
            assert!(
                (a - b).abs() <= 3.0 * sd,
                "s = {s}, whirl {w}: {a} against {b}"
            );
        }
    }
}

// ---- refinement on a jump ---------------------------------------------------------------

/// The grid of the refine job around the fold: s = 2.75045 .. 3.75045 step 1/8, the tolerance
/// 1/1024 (M = 128 lattice steps a grid step). The start 2.75045 puts the two lattice values
/// next to the fold (3.31051) about half a lattice step (0.0005) either side of it, so that
/// neither sits on the fold's critical slowing down (the upper whirl's contraction rate
/// vanishes there like sqrt(s_f - s), and a value past the fold lingers near its ghost):
/// both ends of the bracket settle within the 400 discarded periods.
const FOLD_GRID: (f64, f64, f64) = (2.75045, 3.75045, 0.125);
const FOLD_TOLERANCE: f64 = 0.125 / 128.0;
/// The jump, relative to the orbits' size: far below the drop at the fold (from the contact
/// whirl's radius, about 5.6 clearances, to the free whirl's, 0.55) and above the motion of
/// either branch across the brackets that bisection leaves.
const FOLD_JUMP: f64 = 0.2;

/// The refine job from `start` (refining on jumps of `jump`, or on regime changes only).
fn fold_job(start: InitialState, jump: Option<f64>) -> JobSpec {
    let (lo, hi, step) = FOLD_GRID;
    let mut refine = json!({"tolerance": FOLD_TOLERANCE});
    if let Some(j) = jump {
        refine["jump"] = json!(j);
    }
    let spec = json!({
        "model": {"alpha": 1.0, "f": 0.0, "G": 0.0,
                  "initial": {"x": start.x, "xdot": start.xdot, "y": start.y, "ydot": start.ydot}},
        "numerics": {"discard": 400, "keep": 64},
        "sweep": [{"param": "s", "start": lo, "stop": hi, "step": step}],
        "refine": refine
    });
    JobSpec::parse_with_limit(&spec.to_string(), 100_000_000).unwrap()
}

/// The bits of what a point's orbit is (its Poincare rows and max R).
fn orbit_bits(r: &PointResult) -> Vec<u64> {
    (0..r.poincare.len())
        .flat_map(|i| r.poincare.row(i))
        .chain([r.max_r])
        .map(f64::to_bits)
        .collect()
}

/// A refine job whose start (the upper contact whirl's state at the fold, compensated for the
/// operator's empty history) stays on that whirl up to the fold and falls onto the free whirl
/// past it: every point is period-1, so refinement on regime changes adds nothing, while
/// refinement on jumps (`refine.jump`) brackets the drop of max R to one lattice step (the
/// tolerance). The references: the uniform sweep of every lattice value of the grid interval
/// holding the jump, computed point by point with the kernel, has its only jump exactly there,
/// with bitwise the refined job's results at the same values; the orbits at the bracket's ends
/// are the closed form's upper and free whirls; and the bracket holds the closed form's fold.
/// The same job through the store and through the server: `crates/store/tests/refine.rs`,
/// `tests/refine.rs` (which take this start, printed by this test).
#[test]
fn refinement_on_jumps_brackets_the_drop_at_the_fold_to_the_tolerance() {
    let base = fold_job(InitialState::REST, None).point(0);
    let (_, fold) = ends(&base, true);
    let at_fold = at(&base, fold);
    let upper = Closed::of(&at_fold, true)
        .whirls()
        .into_iter()
        .find(|w| w.contact)
        .unwrap();
    let start = state_of(&at_fold, &upper, 1.0);
    eprintln!("fold {fold}, start {start:?}");

    // Regime changes only: every grid point is period-1, nothing to refine.
    let plain = fold_job(start, None);
    let grid = rotorsweep_explore::local::run(&plain).unwrap();
    assert_eq!(grid.len(), plain.point_count());
    for (i, r) in &grid {
        assert_eq!(r.regime.kind, RegimeKind::Periodic(1), "grid point {i}");
    }

    // On jumps: still period-1 everywhere, one drop of max R, one lattice step wide.
    let spec = fold_job(start, Some(FOLD_JUMP));
    let m = spec.refine_steps().unwrap();
    assert_eq!(m, 128);
    let refined = rotorsweep_explore::local::run(&spec).unwrap();
    let mut by_axis: Vec<(u64, f64, &PointResult)> = refined
        .iter()
        .map(|(i, r)| (spec.axis_position(*i), spec.point(*i as usize).model.s, r))
        .collect();
    by_axis.sort_by_key(|p| p.0);
    for (q, s, r) in &by_axis {
        assert_eq!(r.regime.kind, RegimeKind::Periodic(1), "q = {q}, s = {s}");
    }
    let drops: Vec<_> = by_axis
        .windows(2)
        .filter(|w| (w[0].2.max_r - w[1].2.max_r).abs() > 1.0)
        .collect();
    assert_eq!(drops.len(), 1, "one jump");
    let (lo, hi) = (drops[0][0], drops[0][1]);
    eprintln!(
        "{} points ({} grid, {} lattice values); jump bracket [{}, {}], max R {} -> {}",
        refined.len(),
        spec.point_count(),
        (spec.point_count() as u64 - 1) * m + 1,
        lo.1,
        hi.1,
        lo.2.max_r,
        hi.2.max_r
    );
    assert_eq!(hi.0 - lo.0, 1, "one lattice step");
    assert!(hi.1 - lo.1 <= FOLD_TOLERANCE * (1.0 + 1e-9));
    assert!(
        lo.1 < fold && fold < hi.1,
        "the fold {fold} is in the bracket"
    );
    // Below: the closed form's upper contact whirl; above: its free whirl. Half a lattice step
    // below the fold the upper whirl contracts slowly, so its rows are still 3e-4 of its
    // radius off it after 400 periods (1e-6 for the free whirl above): 1e-3 allows that, and
    // is far below the distance between the two whirls.
    let below = Closed::of(&at(&base, lo.1), true)
        .whirls()
        .into_iter()
        .find(|w| w.contact)
        .unwrap();
    let above = Closed::of(&at(&base, hi.1), true).stable();
    assert_eq!(above.len(), 1);
    let rows = |r: &PointResult| -> Vec<[f64; 4]> {
        (0..r.poincare.len()).map(|i| r.poincare.row(i)).collect()
    };
    let (d_below, d_above) = (off(&rows(lo.2), &below), off(&rows(hi.2), &above[0]));
    eprintln!("off the whirls: {d_below:e} below, {d_above:e} above");
    assert!(d_below < 1e-3 && d_above < 1e-5, "{d_below:e} {d_above:e}");
    // Bisection, not a sweep: a small fraction of the lattice.
    assert!(
        refined.len() * 10 < ((spec.point_count() - 1) * m as usize),
        "{}",
        refined.len()
    );

    // The uniform sweep of the grid interval holding the jump: every lattice value computed.
    let first = lo.0 / m * m;
    let from_start = spec.point(0);
    let uniform: Vec<(u64, PointResult)> = (first..=first + m)
        .into_par_iter()
        .map(|q| (q, compute_point(&at(&from_start, spec.lattice_value(q)))))
        .collect();
    let uniform_drops: Vec<(u64, u64)> = uniform
        .windows(2)
        .filter(|w| (w[0].1.max_r - w[1].1.max_r).abs() > 1.0)
        .map(|w| (w[0].0, w[1].0))
        .collect();
    assert_eq!(uniform_drops, [(lo.0, hi.0)], "the uniform sweep's jump");
    for (q, s, r) in &by_axis {
        if let Some((_, u)) = uniform.iter().find(|(uq, _)| uq == q) {
            assert_eq!(orbit_bits(r), orbit_bits(u), "q = {q}, s = {s}");
        }
    }
}
