//! Computing the presets on a rotorsweep server (`--server`): each figure's points become one
//! job, submitted over the HTTP API (docs/api.md), polled until done, and read back page by page.
//!
//! The job spec is built from the points the local path would compute, with every model number
//! given explicitly, and checked to expand into exactly those points before it is sent; the
//! server's results are then bitwise the local ones (the API's floats round-trip).

use std::time::{Duration, Instant};

use rotorsweep_kernel::{DampingScale, Operator, PointParams, PointResult};
use rotorsweep_spec::{
    output, Axis, AxisParam, JobSpec, ModelSpec, NumericsSpec, OutputsSpec, DEFAULT_MAX_POINTS,
};
use serde_json::Value;

use crate::error::ReproduceError;

/// A client of one server.
#[derive(Debug)]
pub struct Server {
    client: reqwest::blocking::Client,
    base: String,
    token: String,
}

fn err(message: impl Into<String>) -> ReproduceError {
    ReproduceError::Server(message.into())
}

/// The job spec whose points are `params` (which differ only in `param`), or None when the
/// points cannot be one job (a damping scale or Lyapunov setting the spec cannot say).
pub fn spec_for(param: AxisParam, params: &[PointParams]) -> Option<JobSpec> {
    let p0 = params.first()?;
    let m = &p0.model;
    if m.damping != DampingScale::Paper {
        return None;
    }
    if p0
        .lyapunov
        .is_some_and(|o| o != rotorsweep_kernel::LyapunovOptions::default())
    {
        return None;
    }
    let n = &p0.numerics;
    let (operator, order, memory) = match n.operator {
        Operator::CfeEuler { order } => ("cfe-euler", Some(u32::try_from(order).ok()?), None),
        Operator::Gl { memory } => ("gl", None, memory.map(|m| m as u64)),
    };
    let spec = JobSpec {
        name: Some("rotorsweep reproduce".into()),
        model: ModelSpec {
            alpha: Some(m.alpha),
            s: Some(m.s),
            beta: Some(m.beta),
            zeta: Some(m.zeta),
            kappa: Some(m.kappa),
            G: Some(m.big_g),
            f: Some(m.f),
            damping_scale: Some("paper".into()),
            ..ModelSpec::default()
        },
        numerics: NumericsSpec {
            operator: Some(operator.into()),
            order,
            memory,
            steps_per_period: Some(u32::try_from(n.steps_per_period).ok()?),
            discard: Some(u32::try_from(n.discard).ok()?),
            keep: Some(u32::try_from(n.keep).ok()?),
            divergence_radius: Some(n.divergence_radius),
            // Stated either way: without it, a server would give a new analysis job the
            // mode by default, and the job would not be these points.
            converge: match n.converge {
                None => Some(rotorsweep_spec::Converge::Off),
                Some(c) => Some(rotorsweep_spec::Converge::On(
                    rotorsweep_spec::ConvergeSpec {
                        block: Some(u32::try_from(c.block).ok()?),
                        tolerance: Some(c.tolerance),
                        cap: Some(u32::try_from(c.cap).ok()?),
                    },
                )),
            },
        },
        outputs: OutputsSpec {
            lyapunov: Some(p0.lyapunov.is_some()),
        },
        sweep: vec![Axis::list(
            param,
            params.iter().map(|p| param.value(&p.model)).collect(),
        )],
        ..JobSpec::default()
    };
    // Only a spec that expands into exactly these points may stand for them.
    let parsed = JobSpec::parse_with_limit(&spec.to_json(), DEFAULT_MAX_POINTS).ok()?;
    let same = parsed.point_count() == params.len()
        && params
            .iter()
            .enumerate()
            .all(|(i, p)| parsed.point(i) == *p);
    same.then_some(spec)
}

impl Server {
    /// A client of the server at `base`, with an API token.
    pub fn new(base: &str, token: &str) -> Result<Server, ReproduceError> {
        let client = reqwest::blocking::Client::builder()
            .timeout(Duration::from_secs(120))
            .build()
            .map_err(|e| err(format!("cannot build the HTTP client: {e}")))?;
        Ok(Server {
            client,
            base: base.trim_end_matches('/').to_owned(),
            token: token.to_owned(),
        })
    }

    fn get(&self, path: &str) -> Result<Value, ReproduceError> {
        let resp = self
            .client
            .get(format!("{}{path}", self.base))
            .bearer_auth(&self.token)
            .send()
            .map_err(|e| err(format!("{}{path}: {e}", self.base)))?;
        Self::body(resp)
    }

    fn body(resp: reqwest::blocking::Response) -> Result<Value, ReproduceError> {
        let status = resp.status();
        let text = resp.text().map_err(|e| err(e.to_string()))?;
        if !status.is_success() {
            return Err(err(format!("server answered {status}: {text}")));
        }
        serde_json::from_str(&text).map_err(|e| err(format!("unexpected answer: {e}")))
    }

    /// Submits a spec as a job, waits for it, and returns its points' results in index order.
    pub fn compute(&self, spec: &JobSpec, label: &str) -> Result<Vec<PointResult>, ReproduceError> {
        let resp = self
            .client
            .post(format!("{}/api/v1/jobs", self.base))
            .bearer_auth(&self.token)
            .header(reqwest::header::CONTENT_TYPE, "application/json")
            .body(spec.to_json())
            .send()
            .map_err(|e| err(format!("{}: {e}", self.base)))?;
        let job = Self::body(resp)?;
        let id = job["id"]
            .as_str()
            .ok_or_else(|| err("the job has no id"))?
            .to_owned();
        let total = job["progress"]["total"].as_u64().unwrap_or(0);
        let started = Instant::now();
        loop {
            let job = self.get(&format!("/api/v1/jobs/{id}"))?;
            match job["state"].as_str() {
                Some("done") => break,
                Some("cancelled") | Some("paused") => {
                    return Err(err(format!("job {id} ({label}) was {}", job["state"])));
                }
                _ => {}
            }
            if started.elapsed() > Duration::from_secs(5) {
                eprint!(
                    "\rreproduce: {label} on the server: {}/{total} points",
                    job["progress"]["done"]
                );
            }
            std::thread::sleep(Duration::from_millis(250));
        }
        let mut results = Vec::with_capacity(total as usize);
        let mut offset = Some(0u64);
        while let Some(o) = offset {
            let page = self.get(&format!("/api/v1/jobs/{id}/points?offset={o}&limit=1000"))?;
            for p in page["points"].as_array().into_iter().flatten() {
                if p["index"].as_u64() != Some(results.len() as u64) {
                    return Err(err(format!("job {id}: point {} out of order", p["index"])));
                }
                if p["status"] == "failed" {
                    return Err(err(format!(
                        "job {id}: point {} failed: {}",
                        p["index"], p["error"]
                    )));
                }
                results.push(
                    output::point_result_from_json(p).map_err(|e| err(format!("job {id}: {e}")))?,
                );
            }
            offset = page["next_offset"].as_u64();
        }
        if results.len() as u64 != total {
            return Err(err(format!(
                "job {id}: {} of {total} points came back",
                results.len()
            )));
        }
        Ok(results)
    }
}
