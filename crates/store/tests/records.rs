//! Results stored as chunk records: a large report is cut into records of at most 16 KiB of
//! Poincare rows (or 256 points), every point reads back bitwise from its slot, alone or in a
//! page that spans records, and a damaged record is an error, not another point's result.

mod support;

use rotorsweep_kernel::compute_point;
use rotorsweep_store::{results_bitwise_eq, StoredOutcome};
use support::{computed, db};

#[tokio::test]
async fn a_large_report_is_cut_into_records_and_every_slot_reads_back_bitwise() {
    let db = db().await;
    let alice = db.store.add_user("alice", false).await.unwrap().0;
    // keep = 100: 3,200 bytes of Poincare rows a point, so 5 points fill a record.
    let spec = rotorsweep_spec::JobSpec::parse(
        r#"{"numerics": {"discard": 2, "keep": 100, "steps_per_period": 16},
            "sweep": [{"param": "s", "start": 0.5, "stop": 2.0, "step": 0.005}]}"#,
    )
    .unwrap();
    assert_eq!(spec.point_count(), 301);
    assert_eq!(spec.point(0).numerics.keep, 100);
    let job = db.store.create_job(&alice, &spec).await.unwrap().id;
    let lease = db.store.lease("w", 301, 60).await.unwrap().unwrap();
    assert_eq!(lease.indices.len(), 301);
    assert_eq!(
        db.store.complete(&lease, &computed(&lease)).await.unwrap(),
        301
    );

    let conn = sqlx::SqlitePool::connect(&format!("sqlite://{}?mode=ro", db.path.display()))
        .await
        .unwrap();
    let sizes: Vec<i64> = sqlx::query_scalar("SELECT points FROM records ORDER BY id")
        .fetch_all(&conn)
        .await
        .unwrap();
    let mut want = vec![5; 60];
    want.push(1);
    assert_eq!(sizes, want);

    // Pages that start and end inside records, and single points.
    for (offset, limit) in [(0, 301), (70, 30), (9, 2), (299, 5)] {
        let (page, _) = db.store.points(job, offset, limit).await.unwrap();
        assert_eq!(page.len() as u64, limit.min(301 - offset));
        for p in &page {
            let want = compute_point(&spec.point(p.index as usize));
            match &p.outcome {
                StoredOutcome::Result(r, _) => assert!(results_bitwise_eq(r, &want)),
                o => panic!("{o:?}"),
            }
        }
    }
    let one = db.store.point(job, 162).await.unwrap().unwrap();
    assert_eq!(one.index, 162);

    // A record whose slot holds another point than its row names is corrupt, not served.
    conn.close().await;
    let rw = sqlx::SqlitePool::connect(&format!("sqlite://{}", db.path.display()))
        .await
        .unwrap();
    sqlx::query("UPDATE points SET record_slot = record_slot + 1 WHERE job_id = ? AND idx = 5")
        .bind(job)
        .execute(&rw)
        .await
        .unwrap();
    rw.close().await;
    let e = db.store.point(job, 5).await.unwrap_err();
    assert!(e.to_string().contains("holds point 6"), "{e}");
}
