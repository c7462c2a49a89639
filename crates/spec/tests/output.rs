//! The point object and the CSV row, on real kernel results.

use rotorsweep_kernel::{
    compute_point, DampingScale, Operator, Physical, PointParams, PointResult, RegimeKind, Status,
};
use rotorsweep_spec::output::{
    csv_header, csv_row, failed_point_json, params_json, point_json, point_params_from_json,
    point_result_from_json,
};
use rotorsweep_spec::JobSpec;
use serde_json::Value;

/// Cheap numerics: 25 periods of 100 steps.
fn cheap(alpha: f64, s: f64) -> PointParams {
    let mut p = PointParams::paper(alpha, s);
    p.numerics.steps_per_period = 100;
    p.numerics.discard = 5;
    p.numerics.keep = 20;
    p
}

/// A handful of points that cover every status and most regime fields.
fn cases() -> Vec<(PointParams, PointResult)> {
    // alpha = 1, s = 0.5 settles onto its period-1 orbit within 20 periods (alpha = 0.5 takes
    // far longer at N = 100).
    let mut periodic = cheap(1.0, 0.5);
    periodic.numerics.discard = 20;
    let mut ps = vec![periodic, cheap(0.5, 3.05), cheap(1.2, 1.68)];
    let mut with_lle = cheap(0.5, 3.05);
    with_lle.lyapunov = Some(Default::default());
    ps.push(with_lle);
    let mut dimensional = cheap(0.8, 2.0);
    dimensional.model.damping = DampingScale::Dimensional {
        omega_n: Physical::PAPER.omega_n(),
    };
    dimensional.numerics.operator = Operator::Gl { memory: Some(300) };
    ps.push(dimensional);
    // f = 0.3 at s = 2.1 diverges in period 7, after recording 3 Poincare rows.
    let mut diverging = cheap(0.5, 2.1);
    diverging.model.f = 0.3;
    ps.push(diverging);
    ps.into_iter().map(|p| (p, compute_point(&p))).collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn assert_bitwise(a: &PointResult, b: &PointResult) {
    assert_eq!(a.status, b.status);
    assert_eq!(bits(&a.poincare.x), bits(&b.poincare.x));
    assert_eq!(bits(&a.poincare.xdot), bits(&b.poincare.xdot));
    assert_eq!(bits(&a.poincare.y), bits(&b.poincare.y));
    assert_eq!(bits(&a.poincare.ydot), bits(&b.poincare.ydot));
    assert_eq!(a.regime.kind, b.regime.kind);
    assert_eq!(
        a.regime.best_period.map(|(p, r)| (p, r.to_bits())),
        b.regime.best_period.map(|(p, r)| (p, r.to_bits()))
    );
    assert_eq!(
        a.regime.stretching.map(f64::to_bits),
        b.regime.stretching.map(f64::to_bits)
    );
    assert_eq!(
        a.regime.lle.map(f64::to_bits),
        b.regime.lle.map(f64::to_bits)
    );
    assert_eq!(a.lle.map(f64::to_bits), b.lle.map(f64::to_bits));
    assert_eq!(a.max_r.to_bits(), b.max_r.to_bits());
    assert_eq!(a.rub_fraction.to_bits(), b.rub_fraction.to_bits());
}

#[test]
fn the_cases_cover_ok_diverged_and_lle() {
    let cases = cases();
    let statuses: Vec<Status> = cases.iter().map(|(_, r)| r.status).collect();
    assert!(statuses.contains(&Status::Ok));
    assert!(statuses.contains(&Status::Diverged { period: 7 }));
    let diverged = &cases.last().unwrap().1;
    assert_eq!(
        diverged.poincare.len(),
        3,
        "a diverged point keeps its rows"
    );
    assert!(cases.iter().any(|(_, r)| r.lle.is_some()));
    assert!(cases
        .iter()
        .any(|(_, r)| matches!(r.regime.kind, RegimeKind::Periodic(_))));
    assert!(cases.iter().any(|(_, r)| r.regime.stretching.is_some()));
}

#[test]
fn point_json_round_trips_bitwise_through_text() {
    for (i, (p, r)) in cases().iter().enumerate() {
        let text = serde_json::to_string(&point_json(i, p, r)).unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        let back = point_result_from_json(&v).unwrap_or_else(|e| panic!("{e}: {text}"));
        assert_bitwise(&back, r);
        assert_eq!(&back, r);
        let params = point_params_from_json(&v["params"]).unwrap();
        assert_eq!(&params, p);
        assert_eq!(
            params.model.zeta.to_bits(),
            p.model.zeta.to_bits(),
            "params round-trip bitwise too"
        );
    }
}

#[test]
fn point_json_has_the_api_shape() {
    let cases = cases();
    let (p, r) = &cases[0];
    let v = point_json(17, p, r);
    assert_eq!(v["index"], 17);
    assert_eq!(v["status"], "ok");
    assert_eq!(v["diverged_at_period"], Value::Null);
    for key in [
        "s",
        "alpha",
        "beta",
        "zeta",
        "f",
        "kappa",
        "G",
        "damping_scale",
        "operator",
        "order",
        "memory",
        "steps_per_period",
        "discard",
        "keep",
    ] {
        assert!(v["params"].get(key).is_some(), "params.{key}");
    }
    assert_eq!(v["params"]["s"], 0.5);
    assert_eq!(v["params"]["damping_scale"], "paper");
    assert_eq!(v["params"]["operator"], "cfe-euler");
    assert_eq!(v["params"]["order"], 10);
    assert_eq!(v["params"]["memory"], Value::Null);
    assert_eq!(v["poincare"]["x"].as_array().unwrap().len(), 20);
    assert_eq!(v["regime"]["kind"], "periodic");
    assert_eq!(v["regime"]["label"], "period-1");
    assert_eq!(v["regime"]["period"], 1);
    assert_eq!(v["lle"], Value::Null);
    assert!(v["max_r"].is_f64());
    assert!(v["rub_fraction"].is_f64());

    let (p, r) = cases.last().unwrap();
    let v = point_json(3, p, r);
    assert_eq!(v["status"], "diverged");
    assert_eq!(v["diverged_at_period"], 7);
    assert_eq!(v["regime"]["kind"], "diverged");
    assert_eq!(v["regime"]["period"], Value::Null);
    assert_eq!(v["poincare"]["ydot"].as_array().unwrap().len(), 3);

    let (p, r) = &cases[4];
    let v = point_json(4, p, r);
    assert_eq!(v["params"]["damping_scale"], "dimensional");
    assert_eq!(v["params"]["operator"], "gl");
    assert_eq!(v["params"]["order"], Value::Null);
    assert_eq!(v["params"]["memory"], 300);
}

#[test]
fn a_failed_point_has_no_result() {
    let p = cheap(0.5, 1.0);
    let v = failed_point_json(9, &p, "worker lost its lease three times");
    assert_eq!(v["index"], 9);
    assert_eq!(v["status"], "failed");
    assert_eq!(v["error"], "worker lost its lease three times");
    for key in ["x", "xdot", "y", "ydot"] {
        assert_eq!(v["poincare"][key], serde_json::json!([]));
    }
    for key in ["regime", "lle", "max_r", "rub_fraction"] {
        assert_eq!(v[key], Value::Null, "{key}");
    }
    assert_eq!(v["params"], params_json(&p));
    let e = point_result_from_json(&v).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("status"));
}

#[test]
fn malformed_results_name_the_field() {
    let cases = cases();
    let (p, r) = &cases[1];
    let good = point_json(0, p, r);
    let mut v = good.clone();
    v["poincare"]["y"][2] = Value::from("x");
    assert_eq!(
        point_result_from_json(&v).unwrap_err().field.as_deref(),
        Some("poincare.y[2]")
    );
    let mut v = good.clone();
    v["poincare"]["x"].as_array_mut().unwrap().pop();
    assert_eq!(
        point_result_from_json(&v).unwrap_err().field.as_deref(),
        Some("poincare")
    );
    let mut v = good.clone();
    v["regime"]["kind"] = Value::from("wobbly");
    assert_eq!(
        point_result_from_json(&v).unwrap_err().field.as_deref(),
        Some("regime.kind")
    );
    let mut v = good.clone();
    v.as_object_mut().unwrap().remove("max_r");
    assert_eq!(
        point_result_from_json(&v).unwrap_err().field.as_deref(),
        Some("max_r")
    );
    let mut v = good;
    v["params"]["alpha"] = Value::Null;
    assert_eq!(
        point_params_from_json(&v["params"])
            .unwrap_err()
            .field
            .as_deref(),
        Some("params.alpha")
    );
}

#[test]
fn non_finite_numbers_are_written_as_null() {
    let (p, mut r) = cases().swap_remove(0);
    r.max_r = f64::INFINITY;
    r.poincare.x[0] = f64::NAN;
    let v = point_json(0, &p, &r);
    assert_eq!(v["max_r"], Value::Null);
    assert_eq!(v["poincare"]["x"][0], Value::Null);
    let text = serde_json::to_string(&v).unwrap();
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    assert!(point_result_from_json(&v).is_err());
    let row = csv_row(0, &p, Some(&r));
    assert!(!row.contains("NaN") && !row.contains("inf"), "{row}");
}

#[test]
fn csv_rows_match_the_header_and_round_trip() {
    assert_eq!(
        csv_header(),
        "index,status,s,alpha,beta,zeta,f,regime,period,lle,max_r,rub_fraction,x,y"
    );
    let columns = csv_header().split(',').count();
    let cases = cases();
    for (i, (p, r)) in cases.iter().enumerate() {
        let row = csv_row(i, p, Some(r));
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), columns, "{row}");
        assert_eq!(cells[0], i.to_string());
        assert_eq!(
            cells[2].parse::<f64>().unwrap().to_bits(),
            p.model.s.to_bits()
        );
        assert_eq!(
            cells[5].parse::<f64>().unwrap().to_bits(),
            p.model.zeta.to_bits()
        );
        assert_eq!(cells[7], r.regime.kind.label());
        match r.regime.kind {
            RegimeKind::Periodic(n) => assert_eq!(cells[8], n.to_string()),
            _ => assert_eq!(cells[8], ""),
        }
        assert_eq!(cells[9].is_empty(), r.lle.is_none());
        assert_eq!(
            cells[10].parse::<f64>().unwrap().to_bits(),
            r.max_r.to_bits()
        );
        let xs: Vec<f64> = if cells[12].is_empty() {
            vec![]
        } else {
            cells[12].split(';').map(|c| c.parse().unwrap()).collect()
        };
        assert_eq!(bits(&xs), bits(&r.poincare.x));
        let ys: Vec<f64> = cells[13]
            .split(';')
            .filter(|c| !c.is_empty())
            .map(|c| c.parse().unwrap())
            .collect();
        assert_eq!(bits(&ys), bits(&r.poincare.y));
    }
    let (p, r) = cases.last().unwrap();
    assert!(csv_row(5, p, Some(r)).starts_with("5,diverged,2.1,0.5,"));
    assert_eq!(cases[0].1.status, Status::Ok);
    assert!(csv_row(0, &cases[0].0, Some(&cases[0].1)).starts_with("0,ok,0.5,1,0.5,"));
}

#[test]
fn a_failed_csv_row_has_empty_result_cells() {
    let p = cheap(0.5, 1.0);
    let row = csv_row(4, &p, None);
    let zeta = Physical::PAPER.zeta();
    assert_eq!(row, format!("4,failed,1,0.5,0.5,{zeta},0.05,,,,,,,"));
    assert_eq!(row.split(',').count(), csv_header().split(',').count());
}

#[test]
fn a_sweep_point_serialises_like_the_same_point_built_by_hand() {
    // docs/api.md: `point` and one point of a sweep with the same parameters agree bitwise; here at
    // the level of the parameters the spec hands the kernel.
    let spec = JobSpec::parse(
        r#"{"numerics": {"steps_per_period": 100, "discard": 5, "keep": 20},
            "sweep": [{"param": "s", "start": 0.5, "stop": 3.05, "step": 0.85}]}"#,
    )
    .unwrap();
    assert_eq!(spec.point_count(), 4);
    let p = spec.point(3);
    assert_eq!(p, cheap(0.5, 0.5 + 3.0 * 0.85));
    assert_eq!(params_json(&spec.point(0)), params_json(&cheap(0.5, 0.5)));
    let (p, r) = &cases()[1];
    assert_eq!(
        compute_point(&spec.point(3)).max_r.to_bits(),
        r.max_r.to_bits()
    );
    assert_eq!(spec.point(3).model.s.to_bits(), p.model.s.to_bits());
}
