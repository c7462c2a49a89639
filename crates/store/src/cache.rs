//! The shared result cache's key: a point's result is a pure function of its resolved
//! parameters and the kernel's version (results are bitwise deterministic), so two points with
//! equal keys have bitwise equal results and one may take the other's stored result.

use rotorsweep_kernel::{
    DampingScale, LyapunovOptions, Model, Numerics, Operator, PointParams, RESULT_VERSION,
};
use rotorsweep_spec::JobSpec;
use sha2::{Digest, Sha256};

/// The length of a key (SHA-256).
pub const CACHE_KEY_LEN: usize = 32;

/// The cache keys of points `from..to` of `spec`, one after the other.
pub(crate) fn keys_of(spec: &JobSpec, from: u64, to: u64) -> Vec<u8> {
    let mut keys = Vec::with_capacity((to - from) as usize * CACHE_KEY_LEN);
    for i in from..to {
        keys.extend_from_slice(&cache_key(&spec.point(i as usize)));
    }
    keys
}

/// The cache key of a point under the current kernel ([`RESULT_VERSION`]).
pub fn cache_key(params: &PointParams) -> [u8; CACHE_KEY_LEN] {
    cache_key_with_version(params, RESULT_VERSION)
}

/// The cache key of a point computed by kernel result version `version`: SHA-256 of a tagged,
/// fixed-width encoding of every field of `params` (each f64 by its bits, so -0.0 and 0.0 or
/// two NaNs of different payloads differ: equal keys mean bitwise equal inputs) and `version`.
pub fn cache_key_with_version(params: &PointParams, version: u32) -> [u8; CACHE_KEY_LEN] {
    let mut h = Sha256::new();
    // A domain tag and the encoding's own version, in case the encoding ever changes.
    h.update(b"rotorsweep point key 1\0");
    h.update(version.to_le_bytes());
    // Destructured without `..`: a field added to any of these structs fails to compile here
    // until it is part of the key.
    let PointParams {
        model,
        numerics,
        lyapunov,
    } = params;
    let Model {
        alpha,
        s,
        beta,
        zeta,
        kappa,
        big_g,
        f,
        damping,
        initial,
    } = model;
    for v in [alpha, s, beta, zeta, kappa, big_g, f] {
        h.update(v.to_bits().to_le_bytes());
    }
    match damping {
        DampingScale::Paper => h.update([0u8]),
        DampingScale::Dimensional { omega_n } => {
            h.update([1u8]);
            h.update(omega_n.to_bits().to_le_bytes());
        }
    }
    // Rest adds nothing, so that the keys of results stored before initial conditions existed
    // (all at rest) stay valid; any other start is tagged and encoded by its bits.
    if !initial.is_rest() {
        h.update([b'i']);
        for v in initial.as_array() {
            h.update(v.to_bits().to_le_bytes());
        }
    }
    let Numerics {
        operator,
        steps_per_period,
        discard,
        keep,
        divergence_radius,
        converge,
    } = numerics;
    match operator {
        Operator::CfeEuler { order } => {
            h.update([0u8]);
            h.update((*order as u64).to_le_bytes());
        }
        Operator::Gl { memory: None } => h.update([1u8, 0u8]),
        Operator::Gl { memory: Some(m) } => {
            h.update([1u8, 1u8]);
            h.update((*m as u64).to_le_bytes());
        }
    }
    for v in [steps_per_period, discard, keep] {
        h.update((*v as u64).to_le_bytes());
    }
    h.update(divergence_radius.to_bits().to_le_bytes());
    // The fixed discard adds nothing, so that every key stored before the convergence mode
    // existed stays valid; the mode is tagged and encoded by its values.
    if let Some(c) = converge {
        h.update([b'c']);
        h.update((c.block as u64).to_le_bytes());
        h.update(c.tolerance.to_bits().to_le_bytes());
        h.update((c.cap as u64).to_le_bytes());
    }
    match lyapunov {
        None => h.update([0u8]),
        Some(LyapunovOptions {
            d0,
            renormalise_every,
        }) => {
            h.update([1u8]);
            h.update(d0.to_bits().to_le_bytes());
            h.update((*renormalise_every as u64).to_le_bytes());
        }
    }
    h.finalize().into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_and_the_version_change_the_key() {
        let base = PointParams::paper(0.5, 1.2);
        let k = cache_key(&base);
        assert_eq!(k, cache_key(&PointParams::paper(0.5, 1.2)));
        assert_eq!(k, cache_key_with_version(&base, RESULT_VERSION));
        assert_ne!(k, cache_key_with_version(&base, RESULT_VERSION + 1));
        let mut variants: Vec<PointParams> = Vec::new();
        let mut each = |change: &dyn Fn(&mut PointParams)| {
            let mut p = base;
            change(&mut p);
            variants.push(p);
        };
        each(&|p| p.model.alpha = 0.6);
        each(&|p| p.model.s = f64::from_bits(1.2f64.to_bits() + 1));
        each(&|p| p.model.beta += 1.0);
        each(&|p| p.model.zeta += 1e-3);
        each(&|p| p.model.kappa += 1.0);
        each(&|p| p.model.initial.x = 0.5);
        each(&|p| p.model.initial.ydot = -0.0);
        each(&|p| p.model.big_g += 1.0);
        each(&|p| p.model.f = 0.1);
        each(&|p| p.model.damping = DampingScale::Dimensional { omega_n: 1.0 });
        each(&|p| p.numerics.operator = Operator::CfeEuler { order: 9 });
        each(&|p| p.numerics.operator = Operator::Gl { memory: None });
        each(&|p| p.numerics.operator = Operator::Gl { memory: Some(10) });
        each(&|p| p.numerics.steps_per_period = 400);
        each(&|p| p.numerics.discard = 49);
        each(&|p| p.numerics.keep = 99);
        each(&|p| p.numerics.divergence_radius = 1e4);
        each(&|p| p.lyapunov = Some(LyapunovOptions::default()));
        each(&|p| {
            p.lyapunov = Some(LyapunovOptions {
                d0: 1e-9,
                ..LyapunovOptions::default()
            })
        });
        let converge = rotorsweep_kernel::ConvergeOptions::DEFAULT;
        each(&|p| p.numerics.converge = Some(converge));
        each(&|p| {
            p.numerics.converge = Some(rotorsweep_kernel::ConvergeOptions {
                block: 32,
                ..converge
            })
        });
        each(&|p| {
            p.numerics.converge = Some(rotorsweep_kernel::ConvergeOptions {
                tolerance: 1e-5,
                ..converge
            })
        });
        each(&|p| {
            p.numerics.converge = Some(rotorsweep_kernel::ConvergeOptions {
                cap: 1000,
                ..converge
            })
        });
        let mut keys: Vec<[u8; 32]> = variants.iter().map(cache_key).collect();
        keys.push(k);
        let n = keys.len();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), n, "two different parameter sets share a key");
    }
}
