//! The shared result cache's key: a point's result is a pure function of its resolved
//! parameters and the kernel's version (results are bitwise deterministic), so two points with
//! equal keys have bitwise equal results and one may take the other's stored result.

use rotorsweep_kernel::{
    DampingScale, LyapunovOptions, Model, Numerics, Operator, PointParams, RESULT_VERSION,
};
use rotorsweep_spec::JobSpec;
use sha2::{Digest, Sha256};

/// The length of a key: 16 bytes of SHA-256, then alpha, s, beta and zeta, 8 bytes each.
pub const CACHE_KEY_LEN: usize = HASHED_LEN + 4 * 8;

/// The bytes of a key that hash the parameters other than the four sweepable model values.
const HASHED_LEN: usize = 16;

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

/// The cache key of a point computed by kernel result version `version` (the second format,
/// migration 0016): the first 16 bytes of the SHA-256 of a tagged, fixed-width encoding of
/// `version` and every field of `params` but alpha, s, beta and zeta (each f64 by its bits,
/// so -0.0 and 0.0 or two NaNs of different payloads differ), then those four values' bits in
/// an order-preserving big-endian form. Equal keys mean bitwise equal inputs: the four values
/// are in the key whole, the rest behind 128 bits of SHA-256 (a second preimage, not a
/// birthday bound, is what a forged key needs). The form keeps the keys of a job that sweeps
/// one of the four (every diagram of the paper, and a map whose last axis is the latest of
/// them) together and in order in `points_cache_key`, so that a report of hundreds of results
/// inserts its keys into a leaf or two instead of a leaf each (`src/rekey.rs` has the figures).
pub fn cache_key_with_version(params: &PointParams, version: u32) -> [u8; CACHE_KEY_LEN] {
    let mut h = Sha256::new();
    h.update(b"rotorsweep point key 2\0");
    encode(&mut h, params, version, false);
    let digest: [u8; 32] = h.finalize().into();
    let mut key = [0u8; CACHE_KEY_LEN];
    key[..HASHED_LEN].copy_from_slice(&digest[..HASHED_LEN]);
    let m = &params.model;
    for (slot, v) in key[HASHED_LEN..]
        .chunks_exact_mut(8)
        .zip([m.alpha, m.s, m.beta, m.zeta])
    {
        slot.copy_from_slice(&ordered_bits(v).to_be_bytes());
    }
    key
}

/// The length of a first-format key (SHA-256).
pub const LEGACY_CACHE_KEY_LEN: usize = 32;

/// The first format's key (result version 1): the SHA-256 of every field of `params`. Only
/// the rekeying of rows stored before migration 0016 uses it, to recognise a key as its
/// point's before replacing it.
pub fn legacy_cache_key(params: &PointParams) -> [u8; LEGACY_CACHE_KEY_LEN] {
    let mut h = Sha256::new();
    h.update(b"rotorsweep point key 1\0");
    encode(&mut h, params, 1, true);
    h.finalize().into()
}

/// An f64's bits mapped so that unsigned order is the order of the values (negative values
/// below positive ones, -0.0 just below 0.0); one to one, so no two inputs share it.
fn ordered_bits(v: f64) -> u64 {
    let b = v.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | 1 << 63
    }
}

/// Feeds `version` and `params` to `h` in the keys' encoding; alpha, s, beta and zeta only
/// `with_swept` (the first format hashed them, the second carries them beside the hash).
fn encode(h: &mut Sha256, params: &PointParams, version: u32, with_swept: bool) {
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
    if with_swept {
        for v in [alpha, s, beta, zeta, kappa, big_g, f] {
            h.update(v.to_bits().to_le_bytes());
        }
    } else {
        for v in [kappa, big_g, f] {
            h.update(v.to_bits().to_le_bytes());
        }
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordered_bits_keep_the_order_of_values_and_tell_every_value_apart() {
        let values = [
            f64::NEG_INFINITY,
            -1e300,
            -2.5,
            -1.0,
            -f64::MIN_POSITIVE,
            -5e-324,
            -0.0,
            0.0,
            5e-324,
            f64::MIN_POSITIVE,
            1.0,
            f64::from_bits(1.0f64.to_bits() + 1),
            2.5,
            1e300,
            f64::INFINITY,
        ];
        for w in values.windows(2) {
            assert!(ordered_bits(w[0]) < ordered_bits(w[1]), "{} {}", w[0], w[1]);
        }
    }

    #[test]
    fn the_keys_of_a_one_parameter_sweep_share_their_hash_and_sort_as_the_sweep() {
        for param in ["alpha", "s", "beta", "zeta"] {
            let spec = rotorsweep_spec::JobSpec::parse(&format!(
                r#"{{"sweep": [{{"param": "{param}", "values": [0.31, 0.3, 0.52, 0.7, 0.71]}}]}}"#
            ))
            .unwrap();
            let mut keys: Vec<[u8; CACHE_KEY_LEN]> = spec.points().map(|p| cache_key(&p)).collect();
            assert!(keys
                .iter()
                .all(|k| k[..HASHED_LEN] == keys[0][..HASHED_LEN]));
            let by_value = [1, 0, 2, 3, 4].map(|i| keys[i]);
            keys.sort();
            assert_eq!(keys, by_value, "{param}");
        }
    }

    /// The key a build of the first format stored for that point (read from its database).
    const LEGACY_KEY_OF_S_1_2: &str =
        "59327c014c3972efcc98d433f76c83bde227e2a7eb11b1c88b759b9cce8420e0";

    #[test]
    fn the_first_format_is_the_key_stored_before_migration_0016() {
        // Read from a database written by the build before the second format: point 0 of
        // `{"sweep": [{"param": "s", "values": [1.2]}]}`, the paper's defaults.
        let spec =
            rotorsweep_spec::JobSpec::parse(r#"{"sweep": [{"param": "s", "values": [1.2]}]}"#)
                .unwrap();
        let hex: String = legacy_cache_key(&spec.point(0))
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert_eq!(hex, LEGACY_KEY_OF_S_1_2);
    }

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
        let mut keys: Vec<[u8; CACHE_KEY_LEN]> = variants.iter().map(cache_key).collect();
        keys.push(k);
        let n = keys.len();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), n, "two different parameter sets share a key");
    }
}
