//! A rotorsweep Parquet file read back with the parquet crate's own reader (its record API,
//! which knows nothing of how the file was written), and compared value by value with the
//! point objects: every float by its bits. Shared by this crate's tests and the root
//! tests/parquet.rs (the server's downloads and `rotorsweep sweep --out`).
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::Path;

use parquet::basic::Repetition;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use rotorsweep_spec::output::{csv_header_for, tidy_header};
use rotorsweep_spec::JobSpec;
use serde_json::Value;

/// What a file holds.
pub struct ReadBack {
    /// The top-level columns in order: name and whether it may be null.
    pub columns: Vec<(String, bool)>,
    /// Every row's cells, in column order.
    pub rows: Vec<Vec<Field>>,
    /// The key/value metadata.
    pub metadata: HashMap<String, String>,
    /// The row groups' row counts.
    pub row_groups: Vec<i64>,
}

pub fn read(path: &Path) -> ReadBack {
    let file = std::fs::File::open(path).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let meta = reader.metadata();
    let schema = meta.file_metadata().schema_descr();
    let columns = schema
        .root_schema()
        .get_fields()
        .iter()
        .map(|f| {
            let info = f.get_basic_info();
            (
                info.name().to_owned(),
                info.repetition() == Repetition::OPTIONAL,
            )
        })
        .collect();
    let metadata = meta
        .file_metadata()
        .key_value_metadata()
        .into_iter()
        .flatten()
        .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
        .collect();
    let row_groups = meta.row_groups().iter().map(|g| g.num_rows()).collect();
    let rows = reader
        .get_row_iter(None)
        .unwrap()
        .map(|row| {
            row.unwrap()
                .get_column_iter()
                .map(|(_, cell)| cell.clone())
                .collect()
        })
        .collect();
    ReadBack {
        columns,
        rows,
        metadata,
        row_groups,
    }
}

fn f64_cell(cell: &Field, json: &Value, what: &str) {
    match (cell, json) {
        (Field::Null, Value::Null) => {}
        (Field::Double(v), j) if j.is_number() => assert_eq!(
            v.to_bits(),
            j.as_f64().unwrap().to_bits(),
            "{what}: {v:?} in the file, {j} in the JSON"
        ),
        _ => panic!("{what}: {cell:?} in the file, {json} in the JSON"),
    }
}

fn i64_cell(cell: &Field, json: &Value, what: &str) {
    match (cell, json) {
        (Field::Null, Value::Null) => {}
        (Field::Long(v), j) if j.is_u64() => {
            assert_eq!(Some(*v), j.as_i64(), "{what}")
        }
        _ => panic!("{what}: {cell:?} in the file (INT64), {json} in the JSON"),
    }
}

fn i32_cell(cell: &Field, json: &Value, what: &str) {
    match (cell, json) {
        (Field::Null, Value::Null) => {}
        (Field::Int(v), j) if j.is_u64() => {
            assert_eq!(Some(i64::from(*v)), j.as_i64(), "{what}")
        }
        _ => panic!("{what}: {cell:?} in the file (INT32), {json} in the JSON"),
    }
}

fn bool_cell(cell: &Field, json: &Value, what: &str) {
    match (cell, json) {
        (Field::Null, Value::Null) => {}
        (Field::Bool(v), Value::Bool(j)) => assert_eq!(v, j, "{what}"),
        _ => panic!("{what}: {cell:?} in the file, {json} in the JSON"),
    }
}

fn str_cell(cell: &Field, json: &Value, what: &str) {
    match (cell, json) {
        (Field::Null, Value::Null) => {}
        (Field::Str(v), Value::String(j)) => assert_eq!(v, j, "{what}"),
        _ => panic!("{what}: {cell:?} in the file, {json} in the JSON"),
    }
}

fn list_cell(cell: &Field, json: &Value, what: &str) {
    let Field::ListInternal(list) = cell else {
        panic!("{what}: {cell:?} is not a list");
    };
    let json = json.as_array().unwrap();
    assert_eq!(list.elements().len(), json.len(), "{what}: length");
    for (k, (c, j)) in list.elements().iter().zip(json).enumerate() {
        f64_cell(c, j, &format!("{what}[{k}]"));
    }
}

/// Checks the file's columns: `expected` names in order, and which may be null.
fn check_columns(file: &ReadBack, expected: &[String], nullable: &[&str]) {
    let names: Vec<&str> = file.columns.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, expected, "the columns");
    for (name, optional) in &file.columns {
        assert_eq!(
            *optional,
            nullable.contains(&name.as_str()),
            "{name}: nullable in the file?"
        );
    }
}

/// Checks a points table against the point objects of the same job (every finished point,
/// in index order); `provenance`: the server's file, with the `computed_by_*` columns.
pub fn check_points(file: &ReadBack, spec: &JobSpec, points: &[Value], provenance: bool) {
    let mut expected: Vec<String> = csv_header_for(spec).split(',').map(str::to_owned).collect();
    // The convergence columns come last, after the server's provenance ones, as in its CSV.
    let convergence = match expected.iter().position(|c| c == "converge_periods") {
        Some(at) => expected.split_off(at),
        None => Vec::new(),
    };
    if provenance {
        expected.push("computed_by_worker".into());
        expected.push("computed_by_user".into());
    }
    expected.extend(convergence);
    let nullable = [
        "regime",
        "period",
        "lle",
        "max_r",
        "rub_fraction",
        "branch",
        "sample",
        "computed_by_worker",
        "computed_by_user",
        "converge_periods",
        "converge_residual",
        "converged",
    ];
    check_columns(file, &expected, &nullable);
    assert_eq!(file.metadata["rotorsweep.table"], "points");
    assert_eq!(file.rows.len(), points.len(), "one row per point");
    for (row, p) in file.rows.iter().zip(points) {
        let i = &p["index"];
        let cells: HashMap<&str, &Field> = expected
            .iter()
            .map(String::as_str)
            .zip(row.iter())
            .collect();
        let what = |c: &str| format!("point {i} {c}");
        i64_cell(cells["index"], i, &what("index"));
        str_cell(cells["status"], &p["status"], &what("status"));
        for name in ["s", "alpha", "beta", "zeta", "f"] {
            f64_cell(cells[name], &p["params"][name], &what(name));
        }
        str_cell(cells["regime"], &p["regime"]["label"], &what("regime"));
        i32_cell(cells["period"], &p["regime"]["period"], &what("period"));
        for name in ["lle", "max_r", "rub_fraction"] {
            f64_cell(cells[name], &p[name], &what(name));
        }
        list_cell(cells["x"], &p["poincare"]["x"], &what("x"));
        list_cell(cells["y"], &p["poincare"]["y"], &what("y"));
        if let Some(c) = cells.get("branch") {
            str_cell(c, &p["branch"], &what("branch"));
        }
        if let Some(c) = cells.get("sample") {
            i64_cell(c, &p["sample"], &what("sample"));
        }
        if let Some(c) = cells.get("converge_periods") {
            let conv = &p["convergence"];
            i64_cell(c, &conv["periods"], &what("converge_periods"));
            f64_cell(
                cells["converge_residual"],
                &conv["residual"],
                &what("converge_residual"),
            );
            bool_cell(cells["converged"], &conv["converged"], &what("converged"));
        }
        if provenance {
            let by = &p["computed_by"];
            str_cell(cells["computed_by_worker"], &by["worker"], &what("worker"));
            str_cell(cells["computed_by_user"], &by["user"], &what("user"));
        }
    }
}

/// Checks a samples (long) table against the point objects: one row per Poincare sample of
/// every point with a result, in index order.
pub fn check_samples(file: &ReadBack, points: &[Value]) {
    let expected: Vec<String> = tidy_header().split(',').map(str::to_owned).collect();
    check_columns(file, &expected, &[]);
    assert_eq!(file.metadata["rotorsweep.table"], "samples");
    let mut rows = file.rows.iter();
    for p in points.iter().filter(|p| p["status"] != "failed") {
        let i = &p["index"];
        let q = &p["poincare"];
        for k in 0..q["x"].as_array().unwrap().len() {
            let row = rows
                .next()
                .unwrap_or_else(|| panic!("point {i}: no row for sample {k}"));
            let what = |c: &str| format!("point {i} sample {k} {c}");
            i64_cell(&row[0], i, &what("index"));
            for (c, name) in ["s", "alpha", "beta", "zeta", "f"].iter().enumerate() {
                f64_cell(&row[1 + c], &p["params"][name], &what(name));
            }
            str_cell(&row[6], &p["regime"]["label"], &what("regime"));
            i32_cell(&row[7], &Value::from(k), &what("sample"));
            for (c, name) in ["x", "xdot", "y", "ydot"].iter().enumerate() {
                f64_cell(&row[8 + c], &q[name][k], &what(name));
            }
        }
    }
    assert!(rows.next().is_none(), "rows beyond the points' samples");
}
