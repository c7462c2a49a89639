//! The tables written from real kernel results and read back with the parquet crate's
//! reader: every value equal to the point objects (JSON) bit for bit, nulls where they have
//! null, row groups bounded, the metadata naming the job and its spec.

mod readback;

use rotorsweep_kernel::{compute_points_parallel, PointParams, PointResult};
use rotorsweep_parquet::{ComputedBy, Options, Point, Table, Writer, GROUP_POINTS, GROUP_ROWS};
use rotorsweep_spec::output::{failed_point_json_tagged, point_json_tagged};
use rotorsweep_spec::JobSpec;
use serde_json::{json, Value};
use sha2::{Digest, Sha256};

/// The spec's points computed by the kernel; every `failed_every`-th is written as a point
/// that used up its retries (no result), as the server stores one.
fn computed(spec: &JobSpec) -> Vec<(PointParams, PointResult)> {
    let params: Vec<PointParams> = spec.points().collect();
    let results = compute_points_parallel(&params);
    params.into_iter().zip(results).collect()
}

/// The worker of point i, as the server records one (a user for every other point).
fn worker(i: usize) -> (String, Option<String>) {
    (
        format!("remote:alice:w{}", i % 3),
        i.is_multiple_of(2).then(|| "alice".to_owned()),
    )
}

/// Writes `table` of the points (failing every `failed_every`-th) to a file and reads it
/// back; also returns the point objects of the same points.
fn write_and_read(
    spec: &JobSpec,
    points: &[(PointParams, PointResult)],
    table: Table,
    options: Options,
    failed_every: usize,
) -> (readback::ReadBack, Vec<Value>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.parquet");
    let file = std::fs::File::create(&path).unwrap();
    let mut w = Writer::new(file, table, spec, options).unwrap();
    let mut json = Vec::new();
    for (i, (p, r)) in points.iter().enumerate() {
        let tag = spec.point_tag(i as u64);
        let failed = failed_every > 0 && i % failed_every == failed_every - 1;
        let (name, user) = worker(i);
        w.push(&Point {
            index: i as u64,
            params: p,
            result: (!failed).then_some(r),
            tag,
            computed_by: Some(ComputedBy {
                worker: &name,
                user: user.as_deref(),
            }),
        })
        .unwrap();
        let mut v = if failed {
            failed_point_json_tagged(i, p, "worker lost", tag)
        } else {
            point_json_tagged(i, p, r, tag)
        };
        v["computed_by"] = json!({"worker": name, "user": user});
        json.push(v);
    }
    w.finish().unwrap();
    (readback::read(&path), json)
}

/// 60 x 80 grid points of a cheap sweep with Lyapunov exponents: more than a row group of
/// points, several of samples.
fn grid_spec() -> JobSpec {
    JobSpec::parse(
        r#"{"model": {"alpha": 0.5},
            "numerics": {"steps_per_period": 32, "discard": 4, "keep": 30},
            "outputs": {"lyapunov": true},
            "sweep": [{"param": "s", "start": 0.4, "stop": 3.35, "step": 0.05},
                      {"param": "beta", "start": 0.01, "stop": 0.8, "step": 0.01}]}"#,
    )
    .unwrap()
}

#[test]
fn points_read_back_bitwise_equal_to_the_point_objects_across_row_groups() {
    let spec = grid_spec();
    let points = computed(&spec);
    assert!(points.len() > GROUP_POINTS, "{} points", points.len());
    let options = Options {
        job: Some(42),
        provenance: true,
    };
    let (file, json) = write_and_read(&spec, &points, Table::Points, options, 7);
    readback::check_points(&file, &spec, &json, true);
    assert!(file.row_groups.len() >= 2, "{:?}", file.row_groups);
    assert!(file.row_groups.iter().all(|&n| n as usize <= GROUP_POINTS));
    // The results have what the columns are for: exponents, periods, and failed points' nulls.
    assert!(json.iter().any(|p| p["lle"].is_f64()));
    assert!(json.iter().any(|p| p["regime"]["period"].is_u64()));
    assert!(json.iter().any(|p| p["status"] == "failed"));
}

#[test]
fn samples_read_back_bitwise_equal_to_the_point_objects_across_row_groups() {
    let spec = grid_spec();
    let points = computed(&spec);
    let (file, json) = write_and_read(&spec, &points, Table::Samples, Options::default(), 11);
    readback::check_samples(&file, &json);
    let rows: i64 = file.row_groups.iter().sum();
    assert!(rows as usize > GROUP_ROWS, "{rows} rows");
    assert!(file.row_groups.len() >= 2, "{:?}", file.row_groups);
    // A group closes after the point that fills it: never more than a point's rows beyond.
    let keep = 30;
    assert!(file
        .row_groups
        .iter()
        .all(|&n| n as usize <= GROUP_ROWS + keep));
}

#[test]
fn the_metadata_names_the_job_and_carries_its_spec_and_hash() {
    let spec = JobSpec::parse(r#"{"preset": "fig1"}"#).unwrap();
    let params = spec.point(0);
    let options = Options {
        job: Some(9),
        provenance: false,
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.parquet");
    let mut w = Writer::new(
        std::fs::File::create(&path).unwrap(),
        Table::Points,
        &spec,
        options,
    )
    .unwrap();
    w.push(&Point {
        index: 0,
        params: &params,
        result: None,
        tag: spec.point_tag(0),
        computed_by: None,
    })
    .unwrap();
    w.finish().unwrap();
    let file = readback::read(&path);
    assert_eq!(file.metadata["rotorsweep.job"], "9");
    let text = &file.metadata["rotorsweep.spec"];
    assert_eq!(JobSpec::parse(text).unwrap().to_json(), spec.to_json());
    assert_eq!(
        file.metadata["rotorsweep.spec_sha256"],
        hex::encode(Sha256::digest(text.as_bytes()))
    );
    // A local sweep's file (no job, no provenance) has neither the id nor the worker columns.
    let (local, _) = write_and_read(&spec, &[], Table::Points, Options::default(), 0);
    assert!(!local.metadata.contains_key("rotorsweep.job"));
    assert!(!local
        .columns
        .iter()
        .any(|(n, _)| n.starts_with("computed_by")));
}

#[test]
fn a_job_without_finished_points_is_a_file_with_the_columns_and_no_row() {
    let spec = grid_spec();
    for table in [Table::Points, Table::Samples] {
        let (file, json) = write_and_read(&spec, &[], table, Options::default(), 0);
        assert!(file.rows.is_empty() && file.row_groups.is_empty());
        match table {
            Table::Points => readback::check_points(&file, &spec, &json, false),
            Table::Samples => readback::check_samples(&file, &json),
        }
    }
}

#[test]
fn continuation_and_basin_points_carry_their_branch_and_sample() {
    for text in [
        r#"{"model": {"alpha": 0.5}, "numerics": {"steps_per_period": 32, "discard": 4, "keep": 8},
            "sweep": [{"param": "s", "start": 0.5, "stop": 1.5, "step": 0.25, "continuation": "both"}]}"#,
        r#"{"model": {"alpha": 0.5}, "numerics": {"steps_per_period": 32, "discard": 4, "keep": 8},
            "basins": {"samples": 4, "seed": 7, "x0": [-0.6, 0.6], "y0": [-0.6, 0.6]},
            "sweep": [{"param": "s", "values": [0.4, 0.5]}]}"#,
    ] {
        let spec = JobSpec::parse(text).unwrap();
        let params: Vec<PointParams> = (0..spec.max_index() as usize)
            .map(|i| spec.point(i))
            .collect();
        let results = compute_points_parallel(&params);
        let points: Vec<_> = params.into_iter().zip(results).collect();
        let (file, json) = write_and_read(&spec, &points, Table::Points, Options::default(), 3);
        readback::check_points(&file, &spec, &json, false);
        let tagged = json
            .iter()
            .all(|p| p.get("branch").is_some() || p.get("sample").is_some());
        assert!(tagged, "every point of {text} has its tag");
    }
}
