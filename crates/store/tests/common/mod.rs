//! Helpers shared by the store's test files.

use rotorsweep_spec::JobSpec;

/// A spec of `n` points over s in [0.5, 2), with cheap numerics.
#[allow(dead_code)]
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

/// The [`rotorsweep_store::Reporter`] a remote worker with API token `token` reports as.
#[allow(dead_code)]
pub async fn reporter(store: &rotorsweep_store::Store, token: &str) -> rotorsweep_store::Reporter {
    let id = store.authenticate_token(token).await.unwrap().unwrap();
    rotorsweep_store::Reporter {
        user_id: id.user.id,
        user: id.user.name,
        verified: Default::default(),
    }
}

/// Reports `outcomes` of `lease` as the remote worker with API token `token` (unchecked).
#[allow(dead_code)]
pub async fn report(
    store: &rotorsweep_store::Store,
    lease: &rotorsweep_store::Lease,
    outcomes: &[(u64, rotorsweep_store::PointOutcome)],
    token: &str,
) -> usize {
    let who = reporter(store, token).await;
    store
        .complete_reported(lease, outcomes, Some(&who))
        .await
        .unwrap()
        .stored
}

/// Catches the user of API token `token` (`Store::reject_reporter`): the points requeued.
#[allow(dead_code)]
pub async fn reject(store: &rotorsweep_store::Store, token: &str) -> u64 {
    let id = store.authenticate_token(token).await.unwrap().unwrap();
    store
        .reject_reporter(id.user.id, &rotorsweep_store::token_hash(token))
        .await
        .unwrap()
        .requeued
}
