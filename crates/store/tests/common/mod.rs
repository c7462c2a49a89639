//! Helpers shared by the store's test files.

use rotorsweep_spec::JobSpec;

/// A spec of `n` points over s in [0.5, 2), with cheap numerics.
pub fn spec(n: usize) -> JobSpec {
    let values: Vec<String> = (0..n)
        .map(|i| format!("{}", 0.5 + 1.5 * i as f64 / n as f64))
        .collect();
    JobSpec::parse(&format!(
        r#"{{"numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}},
            "sweep": [{{"param": "s", "values": [{}]}}]}}"#,
        values.join(", ")
    ))
    .unwrap()
}
